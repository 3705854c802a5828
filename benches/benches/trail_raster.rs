//! Trail raster: one robot-step of trail work on the 25 × 25 m factory raster (5 mm
//! cells) — the pen's stroke, a max-hold sample of all eight proximeters and two cleaning
//! areas, through `TrailRig` at 60 and 240 Hz, and for ten robots across the floor stepped
//! in turn — plus each part alone at every 60 Hz step.
//! Throughput is robot-steps; the figure to read is the time per element (ns per
//! robot-step).

use ant_core::rng::{self, Purpose};
use ant_sim::trail::{
    Bounds, Cleaner, CleaningParams, Pen, PenParams, ProximeterBank, ProximeterParams, RobotPose,
    TrailParams, TrailRaster, TrailRig,
};
use criterion::{Criterion, Throughput, criterion_group};
use std::hint::black_box;

const STEPS: usize = 1_000;
const DT: f32 = 1.0 / 60.0;

/// A weaving loop of about 5 m radius at 0.25 m/s in the middle of the floor (all
/// headings, never off the raster) in physics steps of `dt`, precomputed so the bench
/// measures only trail work.
fn path(dt: f32) -> Vec<RobotPose> {
    let mut pose = RobotPose::new(12.5, 7.5, 0.0);
    let n = (STEPS as f32 * 8.0 * DT / dt) as usize;
    (0..n)
        .map(|i| {
            let w = 0.25 / 5.3 + 0.6 * (i as f32 * 0.01 * dt / DT).sin();
            pose.heading += w * dt;
            pose.x += 0.25 * dt * pose.heading.cos();
            pose.y += 0.25 * dt * pose.heading.sin();
            pose
        })
        .collect()
}

/// Cycles through `poses` (skipping the wrap-around jump's first pose).
fn cycle(poses: Vec<RobotPose>) -> impl FnMut() -> RobotPose {
    cycle_from(poses, 0)
}

/// [`cycle`] from pose `start` on.
fn cycle_from(poses: Vec<RobotPose>, start: usize) -> impl FnMut() -> RobotPose {
    let mut k = start;
    move || {
        k = (k + 1) % poses.len();
        if k == 0 {
            k = 1;
        }
        poses[k]
    }
}

fn factory(params: &TrailParams) -> TrailRaster {
    let mut r = TrailRaster::from_params(Bounds::new([0.0, 0.0], [25.0, 25.0]), params).unwrap();
    // Old trails everywhere the robot goes, so reads and cleaning do real work.
    r.fill(0.5);
    r
}

fn trail_step(c: &mut Criterion) {
    let params = TrailParams {
        cleaning: CleaningParams {
            enabled: true,
            ..CleaningParams::default()
        },
        ..TrailParams::default()
    };
    let mut raster = factory(&params);
    let mut group = c.benchmark_group("trail_raster");
    group.throughput(Throughput::Elements(STEPS as u64));

    // The figure that matters: one physics step of one robot through the rig, at 60 Hz
    // and at 240 Hz (the rig's work follows distance, so finer steps cost less each).
    for (name, hz, per_read) in [
        ("robot_step_60hz", 60.0, 12),
        ("robot_step_240hz", 240.0, 48),
    ] {
        let dt = 1.0 / hz;
        let mut next = cycle(path(dt));
        let mut rig = TrailRig::new(&params, rng::stream(1, Purpose::Ink));
        group.bench_function(name, |b| {
            b.iter(|| {
                for i in 0..STEPS {
                    rig.step(&mut raster, next(), dt);
                    if i % per_read == 0 {
                        black_box(rig.read(&raster));
                    }
                }
            })
        });
    }

    // Ten robots on their own loops across the floor, stepped in turn as the physics
    // does: each robot's part of the raster has left the cache by its next step, as in
    // the factory runs (one robot alone keeps its neighbourhood cached).
    let mut robots: Vec<(TrailRig, _)> = (0..10)
        .map(|k| {
            let (dx, dy) = (-4.0 + 2.0 * (k % 5) as f32, -3.0 + 6.0 * (k / 5) as f32);
            let poses: Vec<_> = path(DT)
                .into_iter()
                .map(|p| RobotPose::new(p.x + dx, p.y + dy, p.heading))
                .collect();
            let start = k * poses.len() / 10;
            let rig = TrailRig::new(&params, rng::stream(k as u64, Purpose::Ink));
            (rig, cycle_from(poses, start))
        })
        .collect();
    group.throughput(Throughput::Elements(10 * STEPS as u64));
    group.bench_function("ten_robots_step_60hz", |b| {
        b.iter(|| {
            for i in 0..STEPS {
                for (rig, next) in &mut robots {
                    rig.step(&mut raster, next(), DT);
                    if i % 12 == 0 {
                        black_box(rig.read(&raster));
                    }
                }
            }
        })
    });
    group.throughput(Throughput::Elements(STEPS as u64));

    // Each part applied at every 60 Hz step, without the rig's batching.
    let mut next = cycle(path(DT));

    let mut pen = Pen::new(&PenParams::default(), rng::stream(1, Purpose::Ink));
    group.bench_function("pen_stroke", |b| {
        b.iter(|| {
            for _ in 0..STEPS {
                pen.step(&mut raster, next(), DT);
            }
        })
    });

    let mut bank = ProximeterBank::new(&ProximeterParams::default());
    group.bench_function("proximeter_sample_8", |b| {
        b.iter(|| {
            for _ in 0..STEPS {
                bank.sample(&raster, next());
            }
            black_box(bank.read())
        })
    });

    let mut cleaner = Cleaner::new(&params.cleaning);
    group.bench_function("cleaning_2_areas", |b| {
        b.iter(|| {
            for _ in 0..STEPS {
                cleaner.step(&mut raster, next());
            }
        })
    });
    group.finish();
}

criterion_group!(benches, trail_step);
