//! The drop model of sections VII–VIII on the 25 × 25 m factory raster at its 1 cm
//! cells: one robot-step through `TrailRig` with drops, sensor field and two cleaning
//! areas at 60 Hz (the field read at the 5 Hz control rate), and each part alone — a
//! drop, a field read over marked floor. Throughput is robot-steps for the rig and
//! operations for the parts; the figure to read is the time per element.

use ant_core::rng::{self, Purpose};
use ant_sim::trail::{
    Bounds, CleaningParams, DropParams, Dropper, RobotPose, SensorField, SensorFieldParams,
    TrailKind, TrailModel, TrailParams, TrailRaster, TrailRig,
};
use criterion::{Criterion, Throughput, criterion_group};
use std::hint::black_box;

const STEPS: usize = 1_000;
const DT: f32 = 1.0 / 60.0;

/// A weaving loop in the middle of the floor at 0.25 m/s in 60 Hz steps, precomputed so
/// the bench measures only trail work (as in `trail_raster`).
fn path() -> Vec<RobotPose> {
    let mut pose = RobotPose::new(12.5, 7.5, 0.0);
    (0..STEPS * 8)
        .map(|i| {
            let w = 0.25 / 5.3 + 0.6 * (i as f32 * 0.01).sin();
            pose.heading += w * DT;
            pose.x += 0.25 * DT * pose.heading.cos();
            pose.y += 0.25 * DT * pose.heading.sin();
            pose
        })
        .collect()
}

fn cycle(poses: Vec<RobotPose>) -> impl FnMut() -> RobotPose {
    let mut k = 0usize;
    move || {
        k = (k + 1) % poses.len();
        if k == 0 {
            k = 1;
        }
        poses[k]
    }
}

fn drops(c: &mut Criterion) {
    let params = TrailParams {
        model: TrailModel::drops(),
        cell_size_m: TrailKind::Drops.default_cell_size_m(),
        cleaning: CleaningParams {
            enabled: true,
            ..CleaningParams::default()
        },
        ..TrailParams::default()
    };
    let mut raster =
        TrailRaster::from_params(Bounds::new([0.0, 0.0], [25.0, 25.0]), &params).unwrap();
    // Marked floor everywhere the robot goes, so field reads and cleaning do real work.
    raster.fill(0.5);
    let mut group = c.benchmark_group("trail_drops");

    group.throughput(Throughput::Elements(STEPS as u64));
    let mut next = cycle(path());
    let mut rig = TrailRig::new(&params, rng::stream(1, Purpose::Ink));
    group.bench_function("robot_step_60hz", |b| {
        b.iter(|| {
            for i in 0..STEPS {
                rig.step(&mut raster, next(), DT);
                if i % 12 == 0 {
                    black_box(rig.read_field(&raster));
                }
            }
        })
    });

    let mut next = cycle(path());
    let (drops, sensor_field) = (DropParams::default(), SensorFieldParams::default());
    let field = SensorField::new(&sensor_field, drops.drop_mass());
    group.bench_function("field_read", |b| {
        b.iter(|| {
            for _ in 0..STEPS {
                black_box(field.read(&raster, next()));
            }
        })
    });

    let mut next = cycle(path());
    let mut dropper = Dropper::new(&DropParams::default(), rng::stream(1, Purpose::Ink));
    group.bench_function("drop", |b| {
        b.iter(|| {
            for _ in 0..STEPS {
                dropper.drop_at(&mut raster, next());
            }
        })
    });
    group.finish();
}

criterion_group!(benches, drops);
