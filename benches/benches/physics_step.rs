//! Physics: one rapier step with 1 and 10 robots in a 25 × 25 m hall of 50 walls, the
//! six IR ray casts of one control tick (against the wall grid, and through rapier's
//! query pipeline for comparison), patch bookkeeping, and the full simulation (the
//! bundled 10-robot factory floor and the 2 × 2.5 m arena) in simulated seconds per
//! wall-clock second — the target is 5 000 (the paper's 85 hours in a minute). The
//! factory also runs from 3 600 s on, when an hour of trails lies on the floor and the
//! sensors and cleaning areas have ink to read.
//!
//! Set `ANTCOV_BENCH_CPU_TIME=1` to measure the benchmark thread's CPU time (simulated
//! seconds per CPU-second) instead of wall-clock time, on a machine shared with other jobs.

use ant_sim::geometry::{Point, Pose, Segment};
use ant_sim::physics::{Physics, RayFan};
use ant_sim::robot::RobotParams;
use ant_sim::scenario::Scenario;
use ant_sim::sim::{Simulation, Until};
use ant_sim::world::World;
use ant_sim::world::schema::ControllerKind;
use criterion::measurement::Measurement;
use criterion::{Criterion, Throughput};
use std::hint::black_box;

/// A 25 × 25 m box and 46 interior 1.5 m walls on a grid (50 segments in all).
fn hall() -> Vec<Segment> {
    let s = 25.0;
    let c = [
        Point::new(0.0, 0.0),
        Point::new(s, 0.0),
        Point::new(s, s),
        Point::new(0.0, s),
    ];
    let mut w: Vec<Segment> = (0..4).map(|i| Segment::new(c[i], c[(i + 1) % 4])).collect();
    for i in 0..46 {
        let (x, y) = (2.5 + 4.0 * (i % 6) as f64, 2.0 + 3.0 * (i / 6) as f64);
        w.push(Segment::new(Point::new(x, y), Point::new(x + 1.5, y)));
    }
    w
}

fn world(robots: usize) -> (Physics, Vec<ant_sim::physics::BodyId>) {
    let mut p = Physics::new(&hall(), 1.0 / 60.0);
    let params = RobotParams::default();
    let ids = (0..robots)
        .map(|i| {
            let id = p.add_robot(
                &params,
                Pose::new(1.0 + 2.3 * i as f64, 1.0 + 0.1 * i as f64, 0.3 * i as f64),
            );
            p.set_drive(id, 0.2, 0.3);
            id
        })
        .collect();
    (p, ids)
}

fn physics_step<M: Measurement>(c: &mut Criterion<M>) {
    let mut group = c.benchmark_group("physics_step");
    for n in [1usize, 10] {
        group.throughput(Throughput::Elements(1));
        group.bench_function(format!("robots_{n}"), |b| {
            let (mut p, _) = world(n);
            b.iter(|| {
                p.step();
                black_box(&p);
            })
        });
    }
    // The wall grid's casts, and the same casts through rapier's query pipeline (its BVH
    // of every collider), which give the same distances.
    for (label, bvh) in [
        ("ir_rays_10_robots", false),
        ("ir_rays_10_robots_bvh", true),
    ] {
        group.bench_function(label, |b| {
            let (mut p, ids) = world(10);
            p.step();
            let rays: Vec<(Point, f64)> = (0..6)
                .map(|k| (Point::new(0.1, 0.0), f64::from(k) * 1.0))
                .collect();
            // Built once, as a run builds its rangers' fan.
            let fan = RayFan::new(&rays);
            let mut out = [None; 6];
            b.iter(|| {
                for &id in &ids {
                    if bvh {
                        p.cast_rays_bvh(id, &rays, 0.6, &mut out);
                    } else {
                        p.cast_fan(id, &fan, 0.6, &mut out);
                    }
                    black_box(&out);
                }
            })
        });
    }
    group.finish();
}

/// One simulated second (`1 / dt` steps) per iteration: the reported elements per second
/// are simulated seconds per wall-clock second.
fn full_sim<M: Measurement>(c: &mut Criterion<M>) {
    let mut group = c.benchmark_group("sim");
    group.throughput(Throughput::Elements(1));
    // The bundled worlds at their own step (the default 1/30 s), and the factory at 0.1 s:
    // the step decides the cost of everything done per step (rapier, contacts, control);
    // the trail work goes with the area swept and barely changes.
    // The factory with trails off (`--controller no-trails`) is the floor: physics, rays
    // and patches without any trail work.
    for (name, dt, from, trails) in [
        ("factory-25x25", None, 60.0, true),
        ("factory-25x25", None, 3600.0, true),
        ("factory-25x25", None, 60.0, false),
        ("factory-25x25", Some(0.1), 60.0, true),
        ("arena-2x2.5", None, 60.0, true),
    ] {
        let mut spec = World::bundled(name).expect("bundled world").spec().clone();
        if let Some(dt) = dt {
            spec.run.dt = dt;
        }
        if !trails {
            spec.run.controller = ControllerKind::NoTrails;
        }
        let world = World::from_spec(spec, name).expect("world");
        let mut sim = Simulation::new(&Scenario::new(world.clone(), 1, 0)).expect("simulation");
        let steps = (1.0 / sim.dt()).round() as u64;
        // Past the start, so the trails and patches are not blank.
        sim.run(&Until::time(from), &mut ());
        let label = format!(
            "{name}{}_dt{:.4}_from{from}s_sim_second",
            if trails { "" } else { "_no_trails" },
            sim.dt()
        );
        group.bench_function(label, |b| {
            b.iter(|| {
                for _ in 0..steps {
                    sim.step();
                }
                black_box(sim.time())
            })
        });
    }
    group.finish();
}

/// Sweeping the coverage patches under one body: what each robot does when it has moved
/// half a patch.
fn patch_bookkeeping<M: Measurement>(c: &mut Criterion<M>) {
    let world = World::bundled("factory-25x25").expect("bundled world");
    let patches = world.patches();
    let mut coverage = patches.coverage().expect("coverage");
    let mut group = c.benchmark_group("patches");
    group.throughput(Throughput::Elements(1));
    group.bench_function("sweep_body", |b| {
        let mut t = 0.0;
        b.iter(|| {
            t += 0.1;
            let x = 3.0 + (t * 0.2) % 18.0;
            black_box(patches.sweep(&Pose::new(x, 2.0, 0.3), 0.205, 0.15, t, &mut coverage))
        })
    });
    group.finish();
}

fn all<M: Measurement>(c: &mut Criterion<M>) {
    physics_step(c);
    patch_bookkeeping(c);
    full_sim(c);
}

antcov_benches::group_with_cpu_time_option!(benches, all);
