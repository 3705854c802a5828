//! Unit tests of the runner: sensors and bumps, stops, determinism and recorders, faults,
//! run-time changes.

use super::*;
use crate::command::{Applied, Command as RunCommand, CommandError};
use crate::world::schema::{FaultSpec, RobotStart, TriggerSpec};
use std::f64::consts::FRAC_PI_2;

/// Trial 0 of `w` under master seed `seed`.
fn scenario(w: &World, seed: u64) -> Scenario {
    Scenario::new(w.clone(), seed, 0)
}

/// `w` with its `[robot]`, `[controller]` and `[trail]` tables replaced by `models`.
fn with_models(w: &World, models: Models) -> World {
    let mut spec = w.spec().clone();
    spec.robot = models.robot;
    spec.controller = models.controller;
    spec.trail = models.trail;
    World::from_spec(spec, w.origin()).unwrap()
}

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
    if let Some(p) = m.trail.proximeters_mut() {
        p.miss = 0.0;
    }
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
    sim.run(&Until::time(until), &mut ())
}

/// One robot in the middle of the arena, on a floor filled with ink.
fn on_filled_floor(models: Models) -> Simulation {
    let w = world("arena-2x2.5", Some(&[(1.0, 1.25, 0.0)]));
    let mut sim = Simulation::new(&scenario(&with_models(&w, models), 1)).unwrap();
    sim.apply(RunCommand::FillTrails { darkness: 1.0 }).unwrap();
    sim
}

#[test]
fn proximeter_misses_thin_the_trail_counts_at_their_rate() {
    let mut models = quiet();
    models.trail.proximeters_mut().unwrap().miss = 0.25;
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
    sim.apply(RunCommand::FillTrails { darkness: 0.0 }).unwrap();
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
        let mut sim = Simulation::new(&scenario(&with_models(&w, m), 1)).unwrap();
        sim.attach_controller(RobotId(0), forward(0.0)).unwrap();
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
    let mut sim = Simulation::new(&scenario(&with_models(&w, quiet()), 1)).unwrap();
    sim.attach_controller(RobotId(0), forward(0.2)).unwrap();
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
    let mut sim = Simulation::new(&scenario(&w, 1)).unwrap();
    assert_eq!(run(&mut sim, 10.0), StopReason::TimeCap);
    assert!((sim.time() - 10.0).abs() < 1e-9);
    assert_eq!(sim.steps(), 100);
    let r = sim.run(&Until::time(3000.0).coverages(Some(1)), &mut ());
    assert_eq!(r, StopReason::Coverages);
    let t = sim.coverage().cover_times()[0];
    // The paper's Pebbles took 320 s; the default model is calibrated to that order.
    assert!(t > 60.0 && t < 1500.0, "first cover time {t}");
    assert!(matches!(
        sim.events().last(),
        Some(Event {
            kind: EventKind::CoverageCompleted { index: 1, .. },
            ..
        })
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
        let mut sim = Simulation::new(&scenario(&w, seed)).unwrap();
        let mut c = Count(0, 0);
        sim.run(&Until::time(120.0), &mut c);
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

fn inject(sim: &mut Simulation, fault: FaultSpec) -> Result<Applied, CommandError> {
    sim.apply(RunCommand::InjectFault { fault })
}

#[test]
fn faults_kidnap_fail_and_erase() {
    let w = world("arena-3x4.5", None);
    let mut sim = Simulation::new(&scenario(&w, 3)).unwrap();
    run(&mut sim, 30.0);
    let before = sim.pose(RobotId(0)).unwrap();
    let kidnap = FaultSpec::Kidnap {
        at: TriggerSpec::default(),
        robot: 0,
        distance: 2.0,
        direction: None,
    };
    assert_eq!(
        inject(&mut sim, kidnap.clone()),
        Ok(Applied::FaultApplied { skipped: false })
    );
    let after = sim.pose(RobotId(0)).unwrap();
    let d = (after.x - before.x).hypot(after.y - before.y);
    assert!(d > 0.99 && d < 2.0 + 1e-9, "moved {d}");
    // The command, then what the fault did, with its data.
    let n = sim.events().len();
    assert_eq!(
        sim.events()[n - 2].kind,
        EventKind::Command {
            command: RunCommand::InjectFault { fault: kidnap }
        }
    );
    match &sim.events()[n - 1].kind {
        EventKind::Fault {
            effect:
                fault::FaultEffect::Kidnapped {
                    robot, from, to, ..
                },
            ..
        } => assert_eq!((*robot, *from, *to), (RobotId(0), before, after)),
        other => panic!("{other:?}"),
    }
    assert!(sim.is_free(after, 0.0, Some(RobotId(0))));
    let refused = inject(
        &mut sim,
        FaultSpec::Fail {
            at: TriggerSpec::default(),
            robot: 5,
        },
    )
    .unwrap_err();
    assert!(refused.to_string().contains("fault.robot = 5"), "{refused}");
    assert_eq!(sim.events().len(), n, "a refused command leaves no event");
    // Erase three sheets over covered terrain; they are swept again later.
    inject(
        &mut sim,
        FaultSpec::Erase {
            at: TriggerSpec::default(),
            count: 3,
            width: 0.15,
            height: 0.2,
            over: crate::world::schema::EraseOver::Covered,
        },
    )
    .unwrap();
    match &sim.events().last().unwrap().kind {
        EventKind::Fault {
            effect: fault::FaultEffect::Erased { sheets, .. },
            ..
        } => assert_eq!(sheets.len(), 3),
        other => panic!("{other:?}"),
    }
    run(&mut sim, 2000.0);
    assert!(
        sim.events().iter().any(|e| matches!(e.kind, EventKind::ErasedRecovered { erased_at } if (erased_at - 30.0).abs() < 1e-9)),
        "{:?}",
        sim.events()
    );
    // A failed robot stays put.
    inject(
        &mut sim,
        FaultSpec::Fail {
            at: TriggerSpec::default(),
            robot: 0,
        },
    )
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
    let mut sim = Simulation::new(&scenario(&w, 1)).unwrap();
    // One more by command, for a time that comes later.
    let at = TriggerSpec {
        time: Some(20.0),
        covered: None,
        coverage: None,
    };
    let fail = FaultSpec::Fail { at, robot: 0 };
    assert_eq!(
        sim.apply(RunCommand::ScheduleFault { fault: fail }),
        Ok(Applied::Scheduled)
    );
    run(&mut sim, 300.0);
    let times: Vec<f64> = sim
        .events()
        .iter()
        .filter(|e| matches!(e.kind, EventKind::Fault { .. }))
        .map(|e| e.time)
        .collect();
    assert_eq!(times.len(), 3, "{:?}", sim.events());
    assert!((times[0] - 5.0).abs() < 1e-9);
    assert!(times[1] > 5.0);
    assert!(times.iter().any(|t| (t - 20.0).abs() < 1e-9), "{times:?}");
    assert_eq!(sim.has_failed(RobotId(0)), Some(true));
}

#[test]
fn robots_can_join_and_leave_and_the_speed_factor_scales_them() {
    let w = world("arena-3x4.5", None);
    let mut sim = Simulation::new(&scenario(&w, 1)).unwrap();
    let add = RunCommand::AddRobot { at: None };
    assert_eq!(sim.apply(add), Ok(Applied::RobotAdded(RobotId(1))));
    let id = RobotId(1);
    let in_wall = RunCommand::AddRobot {
        at: Some(RobotStart {
            x: 0.1,
            y: 0.1,
            heading: 0.0,
        }),
    };
    assert!(matches!(
        sim.apply(in_wall),
        Err(CommandError::NoFreePose(_))
    ));
    run(&mut sim, 20.0);
    assert_eq!(sim.robot_ids().count(), 2);
    sim.apply(RunCommand::RemoveRobot { robot: 0 }).unwrap();
    let again = sim.apply(RunCommand::RemoveRobot { robot: 0 }).unwrap_err();
    assert!(again.to_string().contains("expected one of 1"), "{again}");
    assert_eq!(sim.robot_ids().collect::<Vec<_>>(), vec![RobotId(1)]);
    sim.apply(RunCommand::SetSpeedFactor { factor: 0.0 })
        .unwrap();
    run(&mut sim, 21.0);
    let p = sim.pose(id).unwrap();
    run(&mut sim, 25.0);
    let q = sim.pose(id).unwrap();
    assert!((p.x - q.x).abs() < 1e-3 && (p.y - q.y).abs() < 1e-3);
    for factor in [f64::NAN, -1.0, 10.5] {
        let e = sim
            .apply(RunCommand::SetSpeedFactor { factor })
            .unwrap_err();
        assert!(e.to_string().starts_with("factor = "), "{e}");
    }
    assert_eq!(sim.speed_factor(), 0.0);
}

#[test]
fn a_robot_can_get_the_no_trails_controller_and_back() {
    let w = world("arena-2x2.5", None);
    let mut sim = Simulation::new(&scenario(&w, 2)).unwrap();
    run(&mut sim, 10.0);
    let set = |controller| RunCommand::SetController {
        robot: Some(0),
        controller,
        params: None,
    };
    sim.apply(set(ControllerKind::NoTrails)).unwrap();
    let ink = sim.trail().total_ink();
    run(&mut sim, 30.0);
    // The baseline's pen is lifted: nothing new is drawn.
    assert_eq!(sim.trail().total_ink(), ink);
    sim.apply(set(ControllerKind::Pebbles)).unwrap();
    run(&mut sim, 40.0);
    assert!(sim.trail().total_ink() > ink);
    let bad = PebblesParams {
        trail_weight: f64::NAN,
        ..PebblesParams::default()
    };
    let e = sim
        .apply(RunCommand::SetController {
            robot: None,
            controller: ControllerKind::Pebbles,
            params: Some(Box::new(bad)),
        })
        .unwrap_err();
    assert!(e.to_string().starts_with("params: "), "{e}");
}

/// The `drive` command of `command` for robot `robot`.
fn drive(robot: u32, command: Command) -> crate::command::Command {
    crate::command::Command::Drive {
        robot,
        heading: command.heading,
        speed: command.speed,
        reverse: command.reverse,
        at_tick: false,
    }
}

#[test]
fn a_command_set_from_outside_drives_the_robot_from_the_next_step() {
    let w = world("arena-2x2.5", Some(&[(1.0, 1.25, 0.0)]));
    let mut sim = Simulation::new(&scenario(&with_models(&w, quiet()), 1)).unwrap();
    sim.attach_controller(RobotId(0), forward(0.0)).unwrap();
    let start = sim.pose(RobotId(0)).unwrap();
    let go = Command {
        heading: 0.0,
        speed: 0.2,
        reverse: false,
    };
    sim.apply(drive(0, go)).unwrap();
    sim.step();
    assert!(sim.pose(RobotId(0)).unwrap().x > start.x);
    let e = sim.apply(drive(4, go)).unwrap_err();
    assert!(
        e.to_string()
            .contains("robot = 4 is not a robot in the run"),
        "{e}"
    );
    let nan = Command {
        heading: f64::NAN,
        ..go
    };
    let e = sim.apply(drive(0, nan)).unwrap_err();
    assert!(e.to_string().starts_with("heading"), "{e}");
}

#[test]
fn pebbles_answering_from_outside_at_each_tick_follows_the_built_in_run() {
    let w = world("arena-2x2.5", None);
    let s = scenario(&w, 3);
    let mut built_in = Simulation::new(&s).unwrap();
    let mut outside = Simulation::new(&s).unwrap();
    // The robot's own controller says stop; every tick's answer is replaced before a step.
    outside
        .apply(crate::command::Command::SetController {
            robot: Some(0),
            controller: ControllerKind::External,
            params: None,
        })
        .unwrap();
    let mut pebbles = Pebbles::new(w.spec().controller.clone()).unwrap();
    for _ in 0..600 {
        built_in.step();
        outside.step();
        if outside.steps().is_multiple_of(outside.control_every) {
            let (readings, _) = outside.last_tick(RobotId(0)).unwrap();
            outside.apply(drive(0, pebbles.tick(&readings))).unwrap();
        }
        assert_eq!(built_in.pose(RobotId(0)), outside.pose(RobotId(0)));
    }
    assert_eq!(
        built_in.last_tick(RobotId(0)),
        outside.last_tick(RobotId(0))
    );
    assert!(built_in.trail().total_ink() > 0.0);
    assert_eq!(built_in.trail().total_ink(), outside.trail().total_ink());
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
    // The world loader applies the simulation's rule, so check and sim agree.
    let e = World::from_spec(spec, "test").unwrap_err().to_string();
    assert!(e.contains("run.dt = 0.07"), "{e}");
}

#[test]
fn a_channel_recorder_forwards_every_event_or_counts_what_a_full_channel_drops() {
    let w = world("arena-2x2.5", None);
    let run_with = |rec: &mut ChannelRecorder| {
        let mut sim = Simulation::new(&scenario(&w, 1)).unwrap();
        for factor in [0.5, 1.0, 0.8] {
            sim.apply(RunCommand::SetSpeedFactor { factor }).unwrap();
            sim.step_with(rec);
        }
        sim.events().to_vec()
    };
    let (tx, rx) = std::sync::mpsc::channel();
    let mut all = ChannelRecorder::new(tx);
    let events = run_with(&mut all);
    assert_eq!(events.len(), 3);
    assert_eq!(rx.try_iter().collect::<Vec<_>>(), events);
    assert_eq!(all.dropped(), 0);
    let (tx, rx) = std::sync::mpsc::sync_channel(1);
    let mut bounded = ChannelRecorder::bounded(tx);
    let events = run_with(&mut bounded);
    assert_eq!(rx.try_iter().collect::<Vec<_>>(), events[..1]);
    assert_eq!(bounded.dropped(), 2);
    // A receiver that hung up stops nothing.
    drop(rx);
    run_with(&mut bounded);
}

#[test]
fn a_run_with_an_attached_controller_replays_from_its_recorded_commands() {
    let w = world("arena-2x2.5", None);
    let s = scenario(&w, 3);
    let mut sim = Simulation::new(&s).unwrap();
    sim.run(&Until::time(5.0), &mut ());
    let pebbles = Pebbles::new(w.spec().controller.clone()).unwrap();
    sim.attach_controller(RobotId(0), Box::new(pebbles))
        .unwrap();
    sim.run(&Until::time(60.0), &mut ());
    let commands = replay::recorded_commands(sim.events());
    // The attach, then one drive per new answer at 5 Hz over 55 s.
    assert!(matches!(
        commands[0].1,
        RunCommand::SetController {
            controller: ControllerKind::External,
            ..
        }
    ));
    let drives = commands
        .iter()
        .filter(|(_, c)| matches!(c, RunCommand::Drive { .. }))
        .count();
    assert!((100..=275).contains(&drives), "{drives} drives");
    let again = Simulation::replay(&s, &commands, sim.steps(), &mut ()).unwrap();
    assert_eq!(again.pose(RobotId(0)), sim.pose(RobotId(0)));
    assert_eq!(again.last_tick(RobotId(0)), sim.last_tick(RobotId(0)));
    assert_eq!(again.events(), sim.events());
    assert_eq!(again.trail().total_ink(), sim.trail().total_ink());
    assert!(sim.trail().total_ink() > 0.0);
}

#[test]
fn a_pen_only_fault_is_refused_under_drops_and_leaves_no_event() {
    let mut spec = world("arena-2x2.5", None).spec().clone();
    spec.trail.switch_to(crate::trail::TrailModel::drops());
    let drops = World::from_spec(spec.clone(), "test").unwrap();
    let mut sim = Simulation::new(&scenario(&drops, 1)).unwrap();
    let faint = FaultSpec::FaintPen {
        at: TriggerSpec::default(),
        robot: Some(0),
        ink: Some(0.5),
    };
    let before = sim.events().len();
    let e = sim
        .apply(RunCommand::InjectFault {
            fault: faint.clone(),
        })
        .unwrap_err();
    assert!(e.to_string().contains("needs the pen"), "{e}");
    assert_eq!(sim.events().len(), before);
    spec.faults.push(faint);
    let e = World::from_spec(spec, "test").unwrap_err().to_string();
    assert!(e.contains("faults[0].kind"), "{e}");
}
