//! Coverage patches: the per-step body sweep and the load-time coverage rule.
//!
//! The sweep runs every physics step for every robot, so it must cost far less than the
//! step itself (about 14 µs for ten robots): the bench moves the 0.41 × 0.30 m body 1 cm
//! per step on a curving path over the factory floor, as a robot does, and records each
//! patch visit into the coverage bookkeeping (`sweep`), or only the patches it has just
//! moved onto (`sweep_entered`, a few instead of about 50). The rule bench builds the factory's patch
//! grid with its reachability fill, which `antcov check` and every run pay once.

use ant_sim::geometry::Pose;
use ant_sim::patches::PatchGrid;
use ant_sim::world::World;
use criterion::{Criterion, Throughput, criterion_group};
use std::hint::black_box;

/// Robot-steps per iteration.
const STEPS: u64 = 10_000;

/// A robot-like path: 1 cm per 1/60 s step, turning slowly, turning back at the edges.
struct Wander {
    x: f64,
    y: f64,
    heading: f64,
    time: f64,
}

impl Wander {
    fn new() -> Self {
        Self {
            x: 2.0,
            y: 2.0,
            heading: 0.3,
            time: 0.0,
        }
    }

    fn step(&mut self) -> Pose {
        self.heading += 0.01;
        self.x += 0.01 * self.heading.cos();
        self.y += 0.01 * self.heading.sin();
        if !(1.0..24.0).contains(&self.x) || !(1.0..24.0).contains(&self.y) {
            self.heading += std::f64::consts::PI;
            self.x = self.x.clamp(1.0, 24.0);
            self.y = self.y.clamp(1.0, 24.0);
        }
        self.time += 1.0 / 60.0;
        Pose::new(self.x, self.y, self.heading)
    }
}

fn sweep(c: &mut Criterion) {
    let world = World::bundled("factory-25x25").expect("bundled world");
    let grid = world.patches();
    let body = world.body();
    let (l, w) = (body.half_length, body.half_width);
    let mut group = c.benchmark_group("patches");
    group.throughput(Throughput::Elements(STEPS));
    group.bench_function("sweep_body_factory", |b| {
        let mut coverage = grid.coverage().expect("coverable patches");
        let mut path = Wander::new();
        b.iter(|| {
            for _ in 0..STEPS {
                let pose = path.step();
                black_box(grid.sweep(&pose, l, w, path.time, &mut coverage));
            }
        })
    });
    group.bench_function("sweep_entered_factory", |b| {
        let mut coverage = grid.coverage().expect("coverable patches");
        let mut path = Wander::new();
        let mut previous = path.step();
        b.iter(|| {
            for _ in 0..STEPS {
                let pose = path.step();
                black_box(grid.sweep_entered(&previous, &pose, l, w, path.time, &mut coverage));
                previous = pose;
            }
        })
    });
    group.bench_function("patches_under_body", |b| {
        let mut out = Vec::with_capacity(128);
        let mut path = Wander::new();
        b.iter(|| {
            for _ in 0..STEPS {
                grid.patches_under(&path.step(), l, w, &mut out);
                black_box(out.len());
            }
        })
    });
    group.finish();
}

fn rule(c: &mut Criterion) {
    let world = World::bundled("factory-25x25").expect("bundled world");
    let mut group = c.benchmark_group("patches");
    group.sample_size(10);
    group.bench_function("rule_factory_25x25", |b| {
        b.iter(|| {
            black_box(PatchGrid::new(
                world.terrain(),
                &world.spec().coverage,
                world.body(),
                world.listed_starts(),
            ))
        })
    });
    group.finish();
}

criterion_group!(benches, sweep, rule);
