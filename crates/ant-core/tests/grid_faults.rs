//! Faults and teams in grid runs, through the public API.

use ant_core::CoreError;
use ant_core::grid::{Connectivity, Grid};
use ant_core::grid_fault::{GridFault, MarkingArea};
use ant_core::grid_sim::{GridConfig, GridSim, MAX_PER_ROBOT_ENTRIES, Markings, Start};
use ant_core::rules::{BLOCKED, Rule};

fn open(w: usize, h: usize, rule: Rule) -> GridConfig {
    GridConfig::new(Grid::open(w, h, Connectivity::Four).unwrap(), rule)
}

#[test]
fn kidnap_moves_the_robot_at_its_round_and_counts_a_visit() {
    let mut config = open(10, 10, Rule::NodeCounting);
    config.faults = vec![GridFault::Kidnap {
        robot: 0,
        to: Some((7, 8)),
        at_step: 5,
    }];
    let mut sim = GridSim::new(&config, 1).unwrap();
    for _ in 0..5 {
        sim.step();
    }
    assert_ne!(sim.positions_xy(), vec![(7, 8)]);
    let before = sim.coverage().visits()[sim.grid().index(7, 8).unwrap()];
    sim.step(); // the kidnap happens first, then round 6 moves the robot on
    let target = sim.grid().index(7, 8).unwrap();
    assert_eq!(sim.coverage().visits()[target], before + 1);
    let (x, y) = sim.positions_xy()[0];
    assert_eq!(
        x.abs_diff(7) + y.abs_diff(8),
        1,
        "one move away from the target"
    );
    // A random kidnap lands on a coverable cell.
    for _ in 0..50 {
        sim.apply(&GridFault::Kidnap {
            robot: 0,
            to: None,
            at_step: 0,
        })
        .unwrap();
        assert!(sim.coverage().coverable()[sim.positions()[0]]);
    }
}

#[test]
fn failed_robots_stop_and_a_run_without_robots_ends() {
    let mut config = open(12, 12, Rule::NodeCounting);
    config.robots = 3;
    config.faults = vec![
        GridFault::FailRobot {
            robot: 1,
            at_step: 4,
        },
        GridFault::FailRobot {
            robot: 0,
            at_step: 10,
        },
    ];
    let mut sim = GridSim::new(&config, 2).unwrap();
    sim.run(usize::MAX, 4);
    let parked = sim.positions()[1];
    sim.run(usize::MAX, 50);
    assert_eq!(sim.positions()[1], parked);
    assert!(!sim.is_alive(1).unwrap() && !sim.is_alive(0).unwrap() && sim.is_alive(2).unwrap());
    assert_eq!(sim.live_robots(), 1);
    assert_eq!(sim.robot_steps(), 3 * 4 + 2 * 6 + 40);
    sim.apply(&GridFault::FailRobot {
        robot: 2,
        at_step: 0,
    })
    .unwrap();
    let out = sim.run(usize::MAX, 1_000);
    assert_eq!(out.steps, 50, "no robot left: the run ends at once");
    assert_eq!(out.live_robots, 0);
    assert!(!out.hit_step_cap);
}

#[test]
fn destroyed_markings_read_zero_in_every_array() {
    let grid = Grid::from_ascii("......\n..#...\n......\n", Connectivity::Four).unwrap();
    let mut config = GridConfig::new(grid, Rule::NodeCounting);
    config.robots = 2;
    config.markings = Markings::Private;
    let mut sim = GridSim::new(&config, 3).unwrap();
    sim.run(usize::MAX, 200);
    sim.apply(&GridFault::DestroyMarkings {
        area: MarkingArea::Rect {
            x: 1,
            y: 0,
            width: 3,
            height: 2,
        },
        at_step: 0,
    })
    .unwrap();
    for r in 0..2 {
        let field = sim.marking_field(r).unwrap();
        for y in 0..3 {
            for x in 0..6 {
                let inside = (1..4).contains(&x) && y < 2;
                let v = field[y * 6 + x];
                if inside || (x, y) == (2, 1) {
                    assert_eq!(v, 0, "robot {r} ({x}, {y})");
                } else {
                    assert!(v > 0, "robot {r} ({x}, {y})");
                }
            }
        }
        // The blocked cell stays blocked.
        assert_eq!(
            sim.markings(r).unwrap()[sim.grid().index(2, 1).unwrap()],
            BLOCKED
        );
    }
    // Random cells: exactly `count` cells read 0 afterwards (all were visited before).
    sim.run(usize::MAX, 600);
    assert!(
        sim.marking_field(0)
            .unwrap()
            .iter()
            .enumerate()
            .all(|(i, &v)| v > 0 || i == 8)
    );
    sim.apply(&GridFault::DestroyMarkings {
        area: MarkingArea::RandomCells { count: 4 },
        at_step: 0,
    })
    .unwrap();
    for r in 0..2 {
        let zeros = sim
            .marking_field(r)
            .unwrap()
            .iter()
            .filter(|&&v| v == 0)
            .count();
        assert_eq!(
            zeros,
            4 + 1,
            "robot {r}: four erased cells and the blocked one"
        );
    }
}

#[test]
fn erased_edge_markings_keep_their_blocked_edges() {
    let mut sim = GridSim::new(&open(4, 4, Rule::EdgeCounting), 5).unwrap();
    sim.run(usize::MAX, 300);
    sim.apply(&GridFault::DestroyMarkings {
        area: MarkingArea::Rect {
            x: 0,
            y: 0,
            width: 4,
            height: 4,
        },
        at_step: 0,
    })
    .unwrap();
    let corner = sim.grid().index(0, 0).unwrap();
    // North and west of the corner lead off the map.
    assert_eq!(
        &sim.markings(0).unwrap()[corner * 4..corner * 4 + 4],
        &[BLOCKED, 0, 0, BLOCKED]
    );
    assert!(sim.marking_field(0).unwrap().iter().all(|&v| v == 0));
}

/// Rounds until every cell of the 3 x 3 area at (5, 5) has been visited again, after
/// three coverages of a 15 x 15 grid, with or without erasing the area's markings first.
fn revisit_time(seed: u64, erase: bool) -> u64 {
    let mut sim = GridSim::new(&open(15, 15, Rule::NodeCounting), seed).unwrap();
    sim.run(3, 100_000);
    if erase {
        sim.apply(&GridFault::DestroyMarkings {
            area: MarkingArea::Rect {
                x: 5,
                y: 5,
                width: 3,
                height: 3,
            },
            at_step: 0,
        })
        .unwrap();
    }
    let cells: Vec<usize> = (5..8)
        .flat_map(|y| (5..8).map(move |x| (x, y)))
        .map(|(x, y)| sim.grid().index(x, y).unwrap())
        .collect();
    let before: Vec<u32> = cells.iter().map(|&c| sim.coverage().visits()[c]).collect();
    let start = sim.time();
    while cells
        .iter()
        .zip(&before)
        .any(|(&c, &b)| sim.coverage().visits()[c] == b)
    {
        sim.step();
    }
    sim.time() - start
}

#[test]
fn erased_trails_draw_the_robot_back() {
    // The grid counterpart of the paper's erased patches (section VI-B): node counting
    // heads for cells whose markings were destroyed, so they are revisited much sooner
    // than the same cells with their markings intact (same seeds).
    let trials = 20;
    let mean =
        |erase| (0..trials).map(|s| revisit_time(s, erase)).sum::<u64>() as f64 / trials as f64;
    let (erased, intact) = (mean(true), mean(false));
    eprintln!("3 x 3 area revisited after {erased} rounds when erased, {intact} when intact");
    assert!(2.0 * erased < intact, "erased {erased}, intact {intact}");
}

#[test]
fn faults_in_a_config_are_checked() {
    let mut config = open(5, 5, Rule::NodeCounting);
    config.faults = vec![GridFault::FailRobot {
        robot: 1,
        at_step: 0,
    }];
    let e = GridSim::new(&config, 0).unwrap_err().to_string();
    assert!(e.contains("robot = 1") && e.contains("0..=0"), "{e}");
    config.faults = vec![GridFault::DestroyMarkings {
        area: MarkingArea::RandomRect {
            width: 6,
            height: 1,
        },
        at_step: 0,
    }];
    assert!(GridSim::new(&config, 0).is_err());
    // Faults out of order are sorted by round; ties keep their order.
    config.faults = vec![
        GridFault::Kidnap {
            robot: 0,
            to: Some((4, 4)),
            at_step: 3,
        },
        GridFault::Kidnap {
            robot: 0,
            to: Some((0, 4)),
            at_step: 2,
        },
        GridFault::Kidnap {
            robot: 0,
            to: Some((4, 0)),
            at_step: 2,
        },
    ];
    let mut sim = GridSim::new(&config, 0).unwrap();
    sim.run(usize::MAX, 2);
    sim.apply(&GridFault::FailRobot {
        robot: 0,
        at_step: 0,
    })
    .unwrap();
    sim.step(); // the three kidnaps of rounds 2 and 3 happen; the robot no longer moves
    sim.step();
    assert_eq!(sim.positions_xy(), vec![(4, 4)]);
    assert!(
        sim.apply(&GridFault::FailRobot {
            robot: 3,
            at_step: 0
        })
        .is_err()
    );
}

#[test]
fn private_markings_are_private_and_shared_ones_shared() {
    let mut config = open(8, 8, Rule::NodeCounting);
    config.robots = 2;
    config.start = Start::Random;
    config.markings = Markings::Private;
    let mut sim = GridSim::new(&config, 11).unwrap();
    sim.run(usize::MAX, 100);
    // Each robot's counts are its own departures.
    for r in 0..2 {
        let total: u64 = sim
            .marking_field(r)
            .unwrap()
            .iter()
            .map(|&v| u64::from(v))
            .sum();
        assert_eq!(total, 100);
    }
    config.markings = Markings::Shared;
    let mut sim = GridSim::new(&config, 11).unwrap();
    sim.run(usize::MAX, 100);
    let total: u64 = sim
        .marking_field(0)
        .unwrap()
        .iter()
        .map(|&v| u64::from(v))
        .sum();
    assert_eq!(total, 200);
    assert_eq!(sim.markings(0).unwrap(), sim.markings(1).unwrap());
}

#[test]
fn sharing_markings_speeds_a_team_up() {
    // Paper section VIII: trails coordinate a team implicitly. Shared node-counting
    // markings must beat private ones for the first coverage of a 25 x 25 grid.
    let (mut shared, mut private) = (0.0, 0.0);
    for seed in 0..10 {
        for (markings, sum) in [
            (Markings::Shared, &mut shared),
            (Markings::Private, &mut private),
        ] {
            let mut config = open(25, 25, Rule::NodeCounting);
            config.robots = 14;
            config.markings = markings;
            let mut sim = GridSim::new(&config, seed).unwrap();
            *sum += sim.run(1, 1_000_000).cover_times[0];
        }
    }
    eprintln!(
        "14 robots, first coverage of 25 x 25: shared {shared} vs private {private} (sums of 10)"
    );
    assert!(shared < private, "shared {shared} vs private {private}");
}

#[test]
fn oversized_teams_are_errors() {
    let mut config = open(100, 100, Rule::NodeCounting);
    config.robots = MAX_PER_ROBOT_ENTRIES / (102 * 102) + 1;
    config.markings = Markings::Private;
    assert!(matches!(
        GridSim::new(&config, 0),
        Err(CoreError::TooLarge { .. })
    ));
}
