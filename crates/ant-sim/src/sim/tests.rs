//! Unit tests of the runner: sensors and bumps, stops, determinism and recorders, faults,
//! run-time changes.

use super::*;
use crate::world::schema::{RobotStart, TriggerSpec};
use std::f64::consts::FRAC_PI_2;

/// A bundled world with a 0.1 s physics step (tests run unoptimised) and its robots
/// replaced by `starts` (x, y, heading in degrees) when given.
fn world(name: &str, starts: Option<&[(f64, f64, f64)]>) -> World {
    let mut spec = World::bundled(name).unwrap().spec().clone();
    spec.run.dt = 0.1;
    if let Some(st) = starts {
        spec.robots = st
            .iter()
            .map(|&(x, y, heading)| RobotStart { x, y, heading })
            .collect();
        spec.random_robots = None;
    }
    World::from_spec(spec, "test").unwrap()
}

/// Models without noise: exact IR ranges and tracks that do not slip.
fn quiet() -> Models {
    let mut m = Models::default();
    m.robot.ir.noise_std = 0.0;
    m.robot.track_slip = 0.0;
    m.trail.proximeters.miss = 0.0;
    m
}

/// Always the same command.
struct Constant(Command);

impl Controller for Constant {
    fn tick(&mut self, _: &Readings) -> Command {
        self.0
    }
    fn reset(&mut self) {}
}

fn forward(speed: f64) -> Box<dyn Controller + Send> {
    Box::new(Constant(Command {
        heading: 0.0,
        speed,
        reverse: false,
    }))
}

fn run(sim: &mut Simulation, until: f64) -> StopReason {
    sim.run_until(
        Stop {
            max_time: until,
            coverages: None,
        },
        &mut (),
    )
}

/// One robot in the middle of the arena, on a floor filled with ink.
fn on_filled_floor(models: Models) -> Simulation {
    let w = world("arena-2x2.5", Some(&[(1.0, 1.25, 0.0)]));
    let mut sim = Simulation::with_models(&w, 1, models).unwrap();
    sim.fill_trails(1.0);
    sim
}

#[test]
fn proximeter_misses_thin_the_trail_counts_at_their_rate() {
    let mut models = quiet();
    models.trail.proximeters.miss = 0.25;
    let mut sim = on_filled_floor(models);
    // Wherever the robot drives on the filled floor, every read holds trail under all
    // eight proximeters, so what is missing is the misses.
    let (mut total, mut reads) = (0u32, 0u32);
    for k in 1..=400 {
        run(&mut sim, 0.2 * f64::from(k) + 0.01);
        let (r, _) = sim.last_tick(RobotId(0)).unwrap();
        total += u32::from(r.left_trail) + u32::from(r.right_trail);
        reads += 1;
    }
    // 3200 proximeter reads, each kept with probability 0.75: mean 0.75, standard
    // error sqrt(0.75 · 0.25 / 3200) = 0.0077; allow four.
    let kept = f64::from(total) / (8.0 * f64::from(reads));
    assert!((kept - 0.75).abs() < 4.0 * 0.0077, "{kept}");
}

#[test]
fn filled_trails_read_as_trail_under_every_proximeter() {
    let mut sim = on_filled_floor(quiet());
    assert_eq!(sim.trail().saturated_fraction(), 1.0);
    run(&mut sim, 0.4);
    let (r, _) = sim.last_tick(RobotId(0)).unwrap();
    assert_eq!((r.left_trail, r.right_trail), (4, 4));
    sim.fill_trails(0.0);
    assert_eq!(sim.trail().total_ink(), 0.0);
}

#[test]
fn ir_readings_match_the_distances_to_the_walls() {
    // Facing +y in the 2 × 2.5 m arena at (0.8, 1.0), standing still.
    let w = world("arena-2x2.5", Some(&[(0.8, 1.0, 90.0)]));
    // The first tick's readings and the pose then, with IR range `max_range`.
    let still = |max_range: f64| {
        let mut m = quiet();
        m.robot.ir.max_range = max_range;
        let mut sim = Simulation::with_models(&w, 1, m).unwrap();
        sim.set_controller(RobotId(0), forward(0.0)).unwrap();
        run(&mut sim, 0.2);
        (
            sim.last_tick(RobotId(0)).unwrap().0,
            sim.pose(RobotId(0)).unwrap(),
        )
    };
    let (r, p) = still(2.0);
    assert!((p.heading - FRAC_PI_2).abs() < 1e-6 && (p.x - 0.8).abs() < 1e-6);
    // Default layout: front (0.205, 0) looking ahead = +y; front-left at (0.15, 0.15)
    // looking 45° left, i.e. towards -x +y; left (0, 0.15) looking 45° forward too
    // (SIDE_LOOK_DEGREES), so it meets the x = 0 wall 0.65 m away in x as well;
    // the right ones mirrored, towards +x +y; rear (-0.205, 0) looking -y.
    let want = [
        2.5 - (1.0 + 0.205),
        (0.8 - 0.15) * 2f64.sqrt(),
        (2.0 - 0.8 - 0.15) * 2f64.sqrt(),
        (0.8 - 0.15) * 2f64.sqrt(),
        (2.0 - 0.8 - 0.15) * 2f64.sqrt(),
        1.0 - 0.205,
    ];
    for (got, want) in r.ir.iter().zip(want) {
        let got = got.expect("in range");
        assert!((got - want).abs() < 2e-4, "{:?} vs {want}", r.ir);
    }
    // Out of range reads nothing; near reads the minimum.
    let (r, _) = still(0.5);
    assert_eq!(r.ir[0], None);
    assert!(r.ir[3].is_none() && r.ir[5].is_none());
}

#[test]
fn a_robot_driving_into_a_wall_bumps_at_its_front() {
    let w = world("arena-2x2.5", Some(&[(1.0, 1.0, 0.0)]));
    let mut sim = Simulation::with_models(&w, 1, quiet()).unwrap();
    sim.set_controller(RobotId(0), forward(0.2)).unwrap();
    run(&mut sim, 8.0);
    let p = sim.pose(RobotId(0)).unwrap();
    assert!((p.x - (2.0 - 0.205)).abs() < 0.01, "{p:?}");
    let (r, _) = sim.last_tick(RobotId(0)).unwrap();
    match r.bump {
        Some(Bump::At(a)) => assert!(a.abs() < 0.6, "bump at {a}"),
        other => panic!("no bump: {other:?}"),
    }
    // Stuck against the wall: noticed after the window.
    run(&mut sim, 80.0);
    assert_eq!(sim.stuck_events().count(), 1);
    assert_eq!(sim.is_stuck(RobotId(0)), Some(true));
}

#[test]
fn runs_stop_at_the_time_cap_or_the_coverage_count() {
    let w = world("arena-2x2.5", None);
    let mut sim = Simulation::new(&w, 1).unwrap();
    assert_eq!(run(&mut sim, 10.0), StopReason::TimeCap);
    assert!((sim.time() - 10.0).abs() < 1e-9);
    assert_eq!(sim.steps(), 100);
    let r = sim.run_until(
        Stop {
            max_time: 3000.0,
            coverages: Some(1),
        },
        &mut (),
    );
    assert_eq!(r, StopReason::Coverages);
    let t = sim.coverage().cover_times()[0];
    // The paper's Pebbles took 320 s; the default model is calibrated to that order.
    assert!(t > 60.0 && t < 1500.0, "first cover time {t}");
    assert!(matches!(
        sim.events().last(),
        Some(Event::CoverageCompleted { index: 1, .. })
    ));
}

#[test]
fn same_seed_same_run_and_recorders_see_every_step() {
    struct Count(u64, usize);
    impl Recorder for Count {
        fn on_step(&mut self, _: &Simulation) {
            self.0 += 1;
        }
        fn on_event(&mut self, _: &Simulation, _: &Event) {
            self.1 += 1;
        }
    }
    let w = world("arena-2x2.5", None);
    let go = |seed| {
        let mut sim = Simulation::new(&w, seed).unwrap();
        let mut c = Count(0, 0);
        sim.run_until(
            Stop {
                max_time: 120.0,
                coverages: None,
            },
            &mut c,
        );
        assert_eq!(c.0, sim.steps());
        assert_eq!(c.1, sim.events().len());
        let poses: Vec<_> = sim.poses().collect();
        (
            poses,
            sim.coverage().visits().to_vec(),
            sim.trail().total_ink(),
        )
    };
    let (a, b) = (go(7), go(7));
    assert_eq!(a.0, b.0);
    assert_eq!(a.1, b.1);
    assert_eq!(a.2.to_bits(), b.2.to_bits());
    assert_ne!(go(8).0, a.0);
}

#[test]
fn faults_kidnap_fail_and_erase() {
    let w = world("arena-3x4.5", None);
    let mut sim = Simulation::new(&w, 3).unwrap();
    run(&mut sim, 30.0);
    let before = sim.pose(RobotId(0)).unwrap();
    sim.inject(&FaultSpec::Kidnap {
        at: TriggerSpec::default(),
        robot: 0,
        distance: 2.0,
        direction: None,
    })
    .unwrap();
    let after = sim.pose(RobotId(0)).unwrap();
    let d = (after.x - before.x).hypot(after.y - before.y);
    assert!(d > 0.99 && d < 2.0 + 1e-9, "moved {d}");
    assert!(
        matches!(sim.events().last(), Some(Event::Fault { .. })),
        "{:?}",
        sim.events().last()
    );
    assert!(sim.is_free(after, 0.0, Some(RobotId(0))));
    assert!(matches!(
        sim.inject(&FaultSpec::Fail {
            at: TriggerSpec::default(),
            robot: 5
        }),
        Err(SimError::UnknownRobot(5))
    ));
    // Erase three sheets over covered terrain; they are swept again later.
    sim.inject(&FaultSpec::Erase {
        at: TriggerSpec::default(),
        count: 3,
        width: 0.15,
        height: 0.2,
        over: crate::world::schema::EraseOver::Covered,
    })
    .unwrap();
    run(&mut sim, 2000.0);
    assert!(
        sim.events().iter().any(|e| matches!(e, Event::ErasedRecovered { erased_at, .. } if (*erased_at - 30.0).abs() < 1e-9)),
        "{:?}",
        sim.events()
    );
    // A failed robot stays put.
    sim.inject(&FaultSpec::Fail {
        at: TriggerSpec::default(),
        robot: 0,
    })
    .unwrap();
    run(&mut sim, 2002.0);
    let p = sim.pose(RobotId(0)).unwrap();
    run(&mut sim, 2100.0);
    assert_eq!(sim.pose(RobotId(0)), Some(p));
    assert_eq!(sim.has_failed(RobotId(0)), Some(true));
    // A failed robot is not reported stuck.
    assert_eq!(sim.is_stuck(RobotId(0)), Some(false));
}

#[test]
fn scheduled_faults_fire_at_their_trigger() {
    let mut spec = world("arena-2x2.5", None).spec().clone();
    spec.faults = vec![
        FaultSpec::FaintPen {
            at: TriggerSpec {
                time: Some(5.0),
                covered: None,
                coverage: None,
            },
            robot: None,
            ink: Some(0.25),
        },
        FaultSpec::SensorNoise {
            at: TriggerSpec {
                time: None,
                covered: Some(0.3),
                coverage: None,
            },
            robot: Some(0),
            sigma: 0.05,
            dropout: 0.5,
        },
    ];
    let w = World::from_spec(spec, "test").unwrap();
    let mut sim = Simulation::new(&w, 1).unwrap();
    run(&mut sim, 300.0);
    let times: Vec<f64> = sim
        .events()
        .iter()
        .filter(|e| matches!(e, Event::Fault { .. }))
        .map(Event::time)
        .collect();
    assert_eq!(times.len(), 2, "{:?}", sim.events());
    assert!((times[0] - 5.0).abs() < 1e-9);
    assert!(times[1] > 5.0);
}

#[test]
fn robots_can_join_and_leave_and_the_speed_factor_scales_them() {
    let w = world("arena-3x4.5", None);
    let mut sim = Simulation::new(&w, 1).unwrap();
    let id = sim.add_robot(None).unwrap();
    assert_eq!(id, RobotId(1));
    assert!(sim.add_robot(Some(Pose::new(0.1, 0.1, 0.0))).is_err());
    run(&mut sim, 20.0);
    assert_eq!(sim.robot_ids().count(), 2);
    sim.remove_robot(RobotId(0)).unwrap();
    assert!(matches!(
        sim.remove_robot(RobotId(0)),
        Err(SimError::UnknownRobot(0))
    ));
    assert_eq!(sim.robot_ids().collect::<Vec<_>>(), vec![RobotId(1)]);
    sim.set_speed_factor(0.0).unwrap();
    run(&mut sim, 21.0);
    let p = sim.pose(id).unwrap();
    run(&mut sim, 25.0);
    let q = sim.pose(id).unwrap();
    assert!((p.x - q.x).abs() < 1e-3 && (p.y - q.y).abs() < 1e-3);
    assert!(sim.set_speed_factor(f64::NAN).is_err());
}

#[test]
fn a_simulation_can_move_to_another_thread() {
    fn send<T: Send>() {}
    send::<Simulation>();
}

#[test]
fn a_bad_dt_is_refused() {
    let mut spec = world("arena-2x2.5", None).spec().clone();
    spec.run.dt = 0.07;
    let w = World::from_spec(spec, "test").unwrap();
    let e = Simulation::new(&w, 1).unwrap_err().to_string();
    assert!(e.contains("run.dt = 0.07"), "{e}");
}
