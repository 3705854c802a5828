//! Track slip in whole runs: in free space a robot told to drive straight wanders off its
//! heading at the rate `RobotParams::heading_diffusion` states, and without slip it does
//! not wander at all; with a track bias it drives the circle the bias sets.

use ant_core::controller::{Command, Controller, Readings};
use ant_sim::geometry::Pose;
use ant_sim::scenario::Scenario;
use ant_sim::sim::{RobotId, Simulation, Until};
use ant_sim::world::World;
use ant_sim::world::schema::RobotStart;

/// Straight ahead at `0.2` m/s, whatever it senses.
struct Straight;

impl Controller for Straight {
    fn tick(&mut self, _: &Readings) -> Command {
        Command {
            heading: 0.0,
            speed: SPEED,
            reverse: false,
        }
    }
    fn reset(&mut self) {}
}

const SPEED: f64 = 0.2;

/// The 10 × 10 m terrain with one robot in its middle heading east, a 0.1 s step (the
/// tests run unoptimised): in 20 s at 0.2 m/s it stays metres from every wall.
fn open_world() -> World {
    let mut spec = World::bundled("terrain-10x10").unwrap().spec().clone();
    spec.run.dt = 0.1;
    spec.robots = vec![RobotStart {
        x: 3.0,
        y: 5.0,
        heading: 0.0,
    }];
    spec.random_robots = None;
    World::from_spec(spec, "open").unwrap()
}

/// The robot's heading after `time` seconds of driving straight with `slip`.
fn heading_after(world: &World, slip: f64, seed: u64, time: f64) -> Pose {
    biased_pose_after(world, slip, 0.0, seed, time)
}

/// The robot's pose after `time` seconds of driving straight with `slip` and `bias`.
fn biased_pose_after(world: &World, slip: f64, bias: f64, seed: u64, time: f64) -> Pose {
    let mut spec = world.spec().clone();
    spec.robot.track_slip = slip;
    spec.robot.track_bias = bias;
    spec.robot.ir.noise_std = 0.0;
    let world = World::from_spec(spec, "open").unwrap();
    let mut sim = Simulation::new(&Scenario::new(world, seed, 0)).unwrap();
    sim.attach_controller(RobotId(0), Box::new(Straight))
        .unwrap();
    sim.run(&Until::time(time), &mut ());
    sim.pose(RobotId(0)).unwrap()
}

#[test]
fn without_slip_the_robot_keeps_its_heading() {
    let w = open_world();
    let p = heading_after(&w, 0.0, 1, 10.0);
    assert!(p.heading.abs() < 1e-4 && (p.y - 5.0).abs() < 1e-3, "{p:?}");
}

#[test]
fn heading_variance_in_free_space_grows_at_the_configured_rate() {
    let w = open_world();
    let slip = 0.2;
    let time = 20.0;
    let n = 200;
    let headings: Vec<f64> = (0..n)
        .map(|seed| heading_after(&w, slip, seed, time).heading)
        .collect();
    let mean = headings.iter().sum::<f64>() / n as f64;
    let var = headings.iter().map(|h| (h - mean).powi(2)).sum::<f64>() / (n as f64 - 1.0);
    let mut robot = w.spec().robot;
    robot.track_slip = slip;
    // The tracks take 0.2 s to reach speed; the heading wanders only while they roll.
    let want = robot.heading_diffusion(SPEED) * (time - 0.2);
    // A normal sample variance has a relative standard error of sqrt(2 / (n - 1)) (10 %);
    // allow three of them.
    let tolerance = 3.0 * (2.0 / (n as f64 - 1.0)).sqrt();
    assert!(
        (var / want - 1.0).abs() < tolerance,
        "variance {var} rad² vs {want} rad² (mean {mean})"
    );
    // Mean zero: slip has no bias to one side (standard error sqrt(var / n)).
    assert!(mean.abs() < 3.0 * (var / n as f64).sqrt(), "{mean}");
}

#[test]
fn a_track_bias_drives_the_circle_it_states() {
    let w = open_world();
    for bias in [-0.05, 0.1] {
        let mut robot = w.spec().robot;
        robot.track_bias = bias;
        let p = biased_pose_after(&w, 0.0, bias, 1, 10.0);
        // The bias is relative, so the curvature is the same while the tracks speed up:
        // the radius follows from the chord from the start (3, 5) and the heading turned.
        let chord = (p.x - 3.0).hypot(p.y - 5.0);
        let radius = chord / (2.0 * (0.5 * p.heading.abs()).sin());
        let want = SPEED / robot.bias_turn_rate(SPEED).abs();
        assert!(
            (radius / want - 1.0).abs() < 0.01 && p.heading.signum() == bias.signum(),
            "bias {bias}: radius {radius} m, want {want} m ({p:?})"
        );
    }
}
