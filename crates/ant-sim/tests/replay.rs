//! A run is its scenario plus its commands: a random scenario driven by a random sequence
//! of commands and outside actions (external controllers, drive commands, a controller
//! attached in the test whose answers depend on the readings) at random steps, rebuilt
//! from the scenario and the commands its events recorded, gives bit-identical poses,
//! coverage, trails and events. And every command
//! with a field out of range is refused, naming the field, without changing the run.

use ant_core::controller::{Command as Motion, Controller, Readings};
use ant_sim::command::{Command, CommandError};
use ant_sim::scenario::Scenario;
use ant_sim::sim::{RobotId, Simulation, recorded_commands};
use ant_sim::world::World;
use ant_sim::world::schema::{ControllerKind, EraseOver, FaultSpec, RobotStart, TriggerSpec};
use proptest::prelude::*;

/// A bundled world with a 0.1 s step (the tests run unoptimised) and `robots` robots.
fn world(name: &str, robots: u32) -> World {
    let w = World::bundled(name)
        .unwrap()
        .with_robot_count(robots)
        .unwrap();
    let mut spec = w.spec().clone();
    spec.run.dt = 0.1;
    World::from_spec(spec, name).unwrap()
}

/// Everything a run's state is compared on, as bits.
fn digest(sim: &Simulation) -> (Vec<[u64; 3]>, Vec<u32>, Vec<u64>, u64) {
    let poses = sim
        .poses()
        .map(|(_, p)| [p.x.to_bits(), p.y.to_bits(), p.heading.to_bits()])
        .collect();
    let t = sim.trail();
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for r in 0..t.rows() {
        for c in 0..t.cols() {
            h = (h ^ u64::from(t.cell(r, c).to_bits())).wrapping_mul(0x0100_0000_01b3);
        }
    }
    let times = sim
        .coverage()
        .cover_times()
        .iter()
        .map(|t| t.to_bits())
        .collect();
    (poses, sim.coverage().visits().to_vec(), times, h)
}

/// A controller outside the simulation whose answer depends on what it reads: it turns
/// away from the nearest obstacle and speeds up on trail, so a replay must give it the
/// same readings at the same ticks or its recorded answers would not be the ones given.
struct Wary(u32);

impl Controller for Wary {
    fn tick(&mut self, r: &Readings) -> Motion {
        self.0 += 1;
        let near = r.ir.iter().flatten().fold(f64::INFINITY, |a, &b| a.min(b));
        Motion {
            heading: if near < 0.15 {
                1.5
            } else {
                0.1 * f64::from(self.0 % 7) - 0.3
            },
            speed: 0.05 + 0.02 * f64::from(r.left_trail + r.right_trail),
            reverse: near < 0.05,
        }
    }
    fn reset(&mut self) {
        self.0 = 0;
    }
}

fn now() -> TriggerSpec {
    TriggerSpec::default()
}

/// A command of each kind from a few drawn numbers (some refused at run time, e.g. a
/// removed robot's id, which the run then simply does not record).
fn command(kind: u8, robot: u32, x: f64, y: f64) -> Command {
    match kind % 12 {
        9 => Command::SetController {
            robot: Some(robot),
            controller: ControllerKind::External,
            params: None,
        },
        10 | 11 => Command::Drive {
            robot,
            heading: 3.0 * (x - 0.5),
            speed: 0.3 * y,
            reverse: x > 0.8,
            at_tick: kind % 12 == 11,
        },
        0 => Command::InjectFault {
            fault: FaultSpec::Kidnap {
                at: now(),
                robot,
                distance: 0.5 + x,
                direction: None,
            },
        },
        1 => Command::InjectFault {
            fault: FaultSpec::Erase {
                at: now(),
                count: 1 + robot,
                width: 0.15,
                height: 0.2,
                over: EraseOver::Anywhere,
            },
        },
        2 => Command::ScheduleFault {
            fault: FaultSpec::FaintPen {
                at: TriggerSpec {
                    time: Some(10.0 * x),
                    covered: None,
                    coverage: None,
                },
                robot: None,
                ink: Some(0.3),
            },
        },
        3 => Command::AddRobot { at: None },
        4 => Command::AddRobot {
            at: Some(RobotStart {
                x: 0.5 + 2.0 * x,
                y: 0.5 + 2.0 * y,
                heading: 90.0 * x,
            }),
        },
        5 => Command::RemoveRobot { robot },
        6 => Command::SetSpeedFactor { factor: 2.0 * x },
        7 => Command::SetController {
            robot: Some(robot),
            controller: if x < 0.5 {
                ControllerKind::NoTrails
            } else {
                ControllerKind::Pebbles
            },
            params: None,
        },
        _ => Command::FillTrails { darkness: y },
    }
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 24,
        rng_seed: proptest::test_runner::RngSeed::Fixed(0x7e91a),
        ..ProptestConfig::default()
    })]

    #[test]
    fn replaying_the_recorded_commands_rebuilds_the_run(
        which in 0usize..3,
        robots in 1u32..3,
        seed in 0u64..1_000_000,
        trial in 0u64..4,
        commands in proptest::collection::vec(
            (0u64..400, any::<u8>(), 0u32..3, 0.0f64..1.0, 0.0f64..1.0), 0..12),
        attach in proptest::option::of(0u64..300),
    ) {
        let name = ["arena-2x2.5", "arena-3x4.5", "l-room"][which];
        let scenario = Scenario::new(world(name, robots), seed, trial);
        let mut plan: Vec<(u64, Command)> = commands
            .iter()
            .map(|&(s, k, r, x, y)| (s, command(k, r, x, y)))
            .collect();
        plan.sort_by_key(|c| c.0);
        let steps = 450;
        let mut first = Simulation::new(&scenario).unwrap();
        let mut next = 0;
        let mut accepted: Vec<(u64, Command)> = Vec::new();
        let mut attached = false;
        while first.steps() < steps {
            if attach == Some(first.steps()) {
                // Refused only if robot 0 was removed.
                attached = first.attach_controller(RobotId(0), Box::new(Wary(0))).is_ok();
            }
            while next < plan.len() && plan[next].0 == first.steps() {
                // Refused commands leave no event and change nothing.
                if first.apply(plan[next].1.clone()).is_ok() {
                    accepted.push((first.steps(), plan[next].1.clone()));
                }
                next += 1;
            }
            first.step();
        }
        let recorded = recorded_commands(first.events());
        // The replay below relies on the events holding every command the run took: each
        // accepted one at its step, in order (as the same kind of command), and besides
        // them only what attaching a controller to robot 0 records: the switch to an
        // external controller and its answers, held drives.
        let mut pending = accepted.iter().peekable();
        let mut answers = 0usize;
        for (step, c) in &recorded {
            if pending.peek().is_some_and(|(s, a)| s == step && std::mem::discriminant(a) == std::mem::discriminant(c)) {
                pending.next();
            } else {
                let controller = matches!(
                    c,
                    Command::Drive { robot: 0, at_tick: true, .. }
                        | Command::SetController { robot: Some(0), controller: ControllerKind::External, .. }
                );
                prop_assert!(
                    attached && controller,
                    "step {}: {:?} recorded, not taken; taken {:?}", step, c, accepted
                );
                answers += 1;
            }
        }
        prop_assert!(pending.next().is_none(), "taken {:?}, recorded {:?}", accepted, recorded);
        prop_assert_eq!(recorded.len(), accepted.len() + answers);
        let again = Simulation::replay(&scenario, &recorded, steps, &mut ()).unwrap();
        prop_assert_eq!(digest(&first), digest(&again));
        prop_assert_eq!(first.events(), again.events());
        // And through the scenario's JSON, as a log would carry it.
        let read = Scenario::from_json(&scenario.to_json().unwrap()).unwrap();
        let third = Simulation::replay(&read, &recorded, steps, &mut ()).unwrap();
        prop_assert_eq!(digest(&first), digest(&third));
    }
}

/// An attached controller's answers are recorded as held drive commands, and its run
/// replays from them alone, with no controller attached.
#[test]
fn an_attached_controller_replays_from_its_recorded_answers() {
    let scenario = Scenario::new(world("arena-2x2.5", 2), 5, 0);
    let mut first = Simulation::new(&scenario).unwrap();
    for _ in 0..40 {
        first.step();
    }
    first
        .attach_controller(RobotId(1), Box::new(Wary(0)))
        .unwrap();
    for _ in 0..400 {
        first.step();
    }
    let recorded = recorded_commands(first.events());
    let held = recorded
        .iter()
        .filter(|(_, c)| {
            matches!(
                c,
                Command::Drive {
                    robot: 1,
                    at_tick: true,
                    ..
                }
            )
        })
        .count();
    assert!(held > 10, "{held} answers recorded");
    let again = Simulation::replay(&scenario, &recorded, 440, &mut ()).unwrap();
    assert_eq!(digest(&first), digest(&again));
    assert_eq!(first.events(), again.events());
}

#[test]
fn an_edited_scenario_does_not_replay_the_same() {
    let scenario = Scenario::new(world("arena-2x2.5", 1), 3, 0);
    let mut sim = Simulation::new(&scenario).unwrap();
    for _ in 0..100 {
        sim.step();
    }
    sim.apply(Command::SetSpeedFactor { factor: 0.5 }).unwrap();
    for _ in 0..100 {
        sim.step();
    }
    let recorded = recorded_commands(sim.events());
    let mut spec = scenario.world().spec().clone();
    spec.robot.track_slip = 0.1;
    let edited = Scenario::new(World::from_spec(spec, "edited").unwrap(), 3, 0);
    let other = Simulation::replay(&edited, &recorded, 200, &mut ()).unwrap();
    assert_ne!(digest(&sim), digest(&other));
    let late = vec![(5, recorded[0].1.clone()), (1, recorded[0].1.clone())];
    assert!(Simulation::replay(&scenario, &late, 10, &mut ()).is_err());
}

/// Every command with an out-of-range or non-finite field is refused with the field's
/// name and its range, and nothing changes; huge counts allocate nothing.
#[test]
fn out_of_range_commands_are_refused_naming_the_field() {
    let scenario = Scenario::new(world("arena-2x2.5", 1), 1, 0);
    let mut sim = Simulation::new(&scenario).unwrap();
    for _ in 0..50 {
        sim.step();
    }
    let erase = |count, width, height| Command::InjectFault {
        fault: FaultSpec::Erase {
            at: now(),
            count,
            width,
            height,
            over: EraseOver::Covered,
        },
    };
    let kidnap = |distance, direction| Command::InjectFault {
        fault: FaultSpec::Kidnap {
            at: now(),
            robot: 0,
            distance,
            direction,
        },
    };
    let at = |time, covered| TriggerSpec {
        time,
        covered,
        coverage: None,
    };
    let cases: Vec<(Command, &str)> = vec![
        (erase(u32::MAX, 0.15, 0.2), "fault.count = 4294967295"),
        (erase(0, 0.15, 0.2), "fault.count = 0"),
        (erase(1000, 2.0, 2.0), "fault.count = 1000 sheets"),
        (erase(3, 1e9, 0.2), "fault.width = 1e9"),
        (erase(3, 0.15, f64::NAN), "fault.height = nan"),
        (erase(3, -0.15, 0.2), "fault.width = -0.15"),
        (kidnap(1e300, None), "fault.distance = 1e300"),
        (kidnap(f64::INFINITY, None), "fault.distance = inf"),
        (kidnap(1.0, Some(f64::NAN)), "fault.direction = nan"),
        (
            Command::InjectFault {
                fault: FaultSpec::Fail {
                    at: now(),
                    robot: 7,
                },
            },
            "fault.robot = 7",
        ),
        (
            Command::ScheduleFault {
                fault: FaultSpec::Fail {
                    at: at(Some(-1.0), None),
                    robot: 0,
                },
            },
            "fault.at.time = -1",
        ),
        (
            Command::ScheduleFault {
                fault: FaultSpec::Fail {
                    at: at(None, Some(1.5)),
                    robot: 0,
                },
            },
            "fault.at.covered = 1.5",
        ),
        (
            Command::InjectFault {
                fault: FaultSpec::SensorNoise {
                    at: now(),
                    robot: None,
                    sigma: 0.0,
                    dropout: 2.0,
                },
            },
            "fault.dropout = 2",
        ),
        (
            Command::InjectFault {
                fault: FaultSpec::FaintPen {
                    at: now(),
                    robot: None,
                    ink: Some(0.0),
                },
            },
            "fault.ink = 0",
        ),
        (
            Command::AddRobot {
                at: Some(RobotStart {
                    x: f64::NAN,
                    y: 1.0,
                    heading: 0.0,
                }),
            },
            "at.x = nan",
        ),
        (Command::RemoveRobot { robot: 3 }, "robot = 3"),
        (Command::SetSpeedFactor { factor: 11.0 }, "factor = 11"),
        (Command::SetSpeedFactor { factor: -0.1 }, "factor = -0.1"),
        (Command::FillTrails { darkness: 1.5 }, "darkness = 1.5"),
        (
            Command::FillTrails {
                darkness: f64::NEG_INFINITY,
            },
            "darkness = -inf",
        ),
    ];
    let before = digest(&sim);
    let events = sim.events().len();
    for (c, named) in cases {
        let e = sim.apply(c.clone()).unwrap_err();
        let text = e.to_string();
        assert!(text.starts_with(named), "{c:?}: {text}");
        assert!(
            matches!(e, CommandError::Field(_)) || text.contains("expected"),
            "{text}"
        );
        assert!(
            text.contains("expected") || text.contains("not a finite number"),
            "{text}"
        );
    }
    assert_eq!(digest(&sim), before);
    assert_eq!(sim.events().len(), events);
}

/// Commands read from JSON as a server or a log would get them.
#[test]
fn commands_read_from_json_and_unknown_fields_are_refused() {
    let c: Command = serde_json::from_str(
        r#"{"command": "inject_fault", "fault": {"kind": "erase", "count": 2}}"#,
    )
    .unwrap();
    assert!(matches!(
        c,
        Command::InjectFault {
            fault: FaultSpec::Erase { count: 2, .. }
        }
    ));
    assert!(
        serde_json::from_str::<Command>(r#"{"command": "set_speed_factor", "factr": 1}"#).is_err()
    );
    assert!(serde_json::from_str::<Command>(r#"{"command": "launch"}"#).is_err());
    let round = serde_json::to_string(&c).unwrap();
    assert_eq!(serde_json::from_str::<Command>(&round).unwrap(), c);
}
