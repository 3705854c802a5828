//! Invariants of the grid models over random maps, rules, teams and faults (proptest),
//! plus exact checks of what each rule writes.

use ant_core::grid::{Connectivity, Grid};
use ant_core::grid_fault::{GridFault, MarkingArea};
use ant_core::grid_sim::{GridConfig, GridSim, Markings, Start};
use ant_core::rules::{BLOCKED, Rule};
use proptest::prelude::*;

fn rule_strategy() -> impl Strategy<Value = Rule> {
    prop_oneof![
        Just(Rule::NodeCounting),
        (1u32..12).prop_map(|k| Rule::ModifiedNodeCounting { k }),
        Just(Rule::RandomWalk),
        Just(Rule::Lrta),
        Just(Rule::EdgeCounting),
        Just(Rule::VertexAntWalk),
    ]
}

/// A random map with at least one free cell.
fn grid_strategy() -> impl Strategy<Value = Grid> {
    (1usize..9, 1usize..9, any::<bool>())
        .prop_flat_map(|(w, h, eight)| {
            (
                Just((w, h, eight)),
                prop::collection::vec(prop::bool::weighted(0.75), w * h),
            )
        })
        .prop_filter_map("no free cell", |((w, h, eight), mut free)| {
            free[0] |= free.iter().all(|&f| !f);
            let conn = if eight {
                Connectivity::Eight
            } else {
                Connectivity::Four
            };
            Grid::from_free(w, h, &free, conn).ok()
        })
}

/// A valid config: a random map, rule, team and start, and faults at random rounds.
fn config_strategy() -> impl Strategy<Value = GridConfig> {
    (
        grid_strategy(),
        rule_strategy(),
        1usize..5,
        any::<bool>(),
        any::<bool>(),
        prop::collection::vec((0u8..4, any::<u16>(), 0u64..60), 0..4),
    )
        .prop_map(|(grid, rule, robots, private, random, faults)| {
            let robots = robots.min(grid.free_cells());
            let faults = faults
                .into_iter()
                .map(|(kind, n, at_step)| {
                    let n = usize::from(n);
                    match kind {
                        0 => GridFault::Kidnap {
                            robot: n % robots,
                            to: None,
                            at_step,
                        },
                        1 => GridFault::FailRobot {
                            robot: n % robots,
                            at_step,
                        },
                        2 => GridFault::DestroyMarkings {
                            area: MarkingArea::RandomCells { count: 1 },
                            at_step,
                        },
                        _ => GridFault::DestroyMarkings {
                            area: MarkingArea::RandomRect {
                                width: 1 + n % grid.width(),
                                height: 1 + (n / 7) % grid.height(),
                            },
                            at_step,
                        },
                    }
                })
                .collect();
            GridConfig {
                grid,
                rule,
                robots,
                markings: if private {
                    Markings::Private
                } else {
                    Markings::Shared
                },
                start: if random { Start::Random } else { Start::Corner },
                faults,
            }
        })
}

fn all_markings(sim: &GridSim) -> Vec<Vec<u32>> {
    (0..sim.robots())
        .map(|r| sim.markings(r).unwrap().to_vec())
        .collect()
}

/// Runs `steps` rounds and calls `check(before, after)` for every marking entry of every
/// robot after every round.
fn each_step_markings(
    config: &GridConfig,
    seed: u64,
    steps: usize,
    mut check: impl FnMut(u32, u32) -> Result<(), TestCaseError>,
) -> Result<(), TestCaseError> {
    let mut sim = GridSim::new(config, seed).unwrap();
    let mut before = all_markings(&sim);
    for _ in 0..steps {
        sim.step();
        let after = all_markings(&sim);
        for (a, b) in after.iter().zip(&before) {
            for (&x, &y) in a.iter().zip(b) {
                check(y, x)?;
            }
        }
        before = after;
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    #[test]
    fn robots_stay_on_coverable_cells(config in config_strategy(), seed in any::<u64>(), steps in 0usize..120) {
        let mut sim = GridSim::new(&config, seed).unwrap();
        for _ in 0..steps {
            sim.step();
            for &p in sim.positions() {
                prop_assert!(sim.grid().is_free_cell(p));
                prop_assert!(sim.coverage().coverable()[p]);
            }
        }
    }

    #[test]
    fn visits_add_up_to_robot_steps_plus_starts(mut config in config_strategy(), seed in any::<u64>(), steps in 0u64..200) {
        config.faults.clear();
        let mut sim = GridSim::new(&config, seed).unwrap();
        let out = sim.run(usize::MAX, steps);
        let total: u64 = sim.coverage().visits().iter().map(|&v| u64::from(v)).sum();
        prop_assert_eq!(out.robot_steps, steps * config.robots as u64);
        prop_assert_eq!(total, out.robot_steps + config.robots as u64);
        for r in 0..config.robots {
            let own: u64 = sim.robot_visits(r).unwrap().iter().map(|&v| u64::from(v)).sum();
            prop_assert_eq!(own, steps + 1);
        }
        // Visits of blocked cells: none.
        for (c, &v) in sim.coverage().visits().iter().enumerate() {
            prop_assert!(v == 0 || sim.grid().is_free_cell(c));
        }
    }

    #[test]
    fn counts_never_decrease_under_node_and_edge_counting(
        mut config in config_strategy(),
        seed in any::<u64>(),
        steps in 0usize..120,
        edges in any::<bool>(),
    ) {
        config.rule = if edges { Rule::EdgeCounting } else { Rule::NodeCounting };
        config.faults.clear();
        each_step_markings(&config, seed, steps, |before, after| {
            prop_assert!(after >= before);
            Ok(())
        })?;
    }

    #[test]
    fn modified_counts_never_exceed_k_nor_decrease(
        mut config in config_strategy(),
        seed in any::<u64>(),
        k in 1u32..6,
        steps in 0usize..200,
    ) {
        config.rule = Rule::ModifiedNodeCounting { k };
        config.faults.clear();
        each_step_markings(&config, seed, steps, |before, after| {
            prop_assert!(after == BLOCKED || after <= k);
            prop_assert!(after >= before);
            Ok(())
        })?;
    }

    #[test]
    fn same_seed_same_trajectory(config in config_strategy(), seed in any::<u64>(), steps in 1usize..100) {
        let mut a = GridSim::new(&config, seed).unwrap();
        let mut b = GridSim::new(&config, seed).unwrap();
        for _ in 0..steps {
            a.step();
            b.step();
            prop_assert_eq!(a.positions(), b.positions());
        }
        prop_assert_eq!(all_markings(&a), all_markings(&b));
        prop_assert_eq!(a.coverage().completion_times(), b.coverage().completion_times());
        // Stepping round by round and running in one go give the same run (unless every
        // robot failed: then `run` stops early, by design).
        let mut c = GridSim::new(&config, seed).unwrap();
        c.run(usize::MAX, steps as u64);
        prop_assume!(c.time() == steps as u64);
        prop_assert_eq!(a.positions(), c.positions());
        prop_assert_eq!(all_markings(&a), all_markings(&c));
        prop_assert_eq!(a.coverage().visits(), c.coverage().visits());
    }

    #[test]
    fn faults_applied_by_hand_keep_the_books(
        mut config in config_strategy(),
        seed in any::<u64>(),
        plan in prop::collection::vec((0u8..3, any::<u16>()), 0..6),
    ) {
        config.faults.clear();
        let robots = config.robots;
        let mut sim = GridSim::new(&config, seed).unwrap();
        let mut landings = 0u64;
        for (kind, n) in plan {
            sim.play(7);
            let robot = usize::from(n) % robots;
            let fault = match kind {
                0 => GridFault::Kidnap { robot, to: None, at_step: 0 },
                1 => GridFault::FailRobot { robot, at_step: 0 },
                _ => GridFault::DestroyMarkings { area: MarkingArea::RandomCells { count: 1 }, at_step: 0 },
            };
            if kind == 0 && sim.is_alive(robot).unwrap() {
                landings += 1;
            }
            sim.apply(&fault).unwrap();
            for &p in sim.positions() {
                prop_assert!(sim.coverage().coverable()[p]);
            }
        }
        let total: u64 = sim.coverage().visits().iter().map(|&v| u64::from(v)).sum();
        prop_assert_eq!(total, sim.robot_steps() + robots as u64 + landings);
        prop_assert_eq!(sim.live_robots(), (0..robots).filter(|&r| sim.is_alive(r).unwrap()).count());
    }
}

/// Runs `test` on `cases` values of `strategy` from a fixed seed, counting the values it
/// calls accepted: a test of "accepted or a clean error" must see both, or it could pass
/// with every value rejected.
fn accepted_and_rejected<S: Strategy>(
    strategy: S,
    cases: u32,
    test: impl Fn(S::Value) -> Result<bool, TestCaseError>,
) -> (usize, usize) {
    use proptest::test_runner::{RngAlgorithm, TestRng, TestRunner};
    use std::cell::Cell;
    let (ok, err) = (Cell::new(0), Cell::new(0));
    let mut runner = TestRunner::new_with_rng(
        ProptestConfig::with_cases(cases),
        TestRng::deterministic_rng(RngAlgorithm::ChaCha),
    );
    runner
        .run(&strategy, |v| {
            let c = if test(v)? { &ok } else { &err };
            c.set(c.get() + 1);
            Ok(())
        })
        .unwrap();
    (ok.get(), err.get())
}

#[test]
fn malformed_maps_are_errors_not_panics() {
    // Half of the strings from any of the characters, half rectangular maps of '.' and
    // '#' rows, so both outcomes are exercised.
    let text = prop_oneof![
        "[.#x \\n\\r]{0,40}",
        prop::collection::vec("[.#]{5}", 1..5).prop_map(|rows| rows.join("\n")),
    ];
    let (ok, err) = accepted_and_rejected(text, 256, |text: String| {
        match Grid::from_ascii(&text, Connectivity::Four) {
            // Accepted: no character but '.', '#' and line ends, one free cell per '.'.
            Ok(g) => {
                prop_assert!(!text.contains(['x', ' ']), "{:?}", text);
                prop_assert_eq!(g.free_cells(), text.matches('.').count());
                Ok(true)
            }
            Err(e) => {
                prop_assert!(!e.to_string().is_empty());
                Ok(false)
            }
        }
    });
    // From the fixed seed: 142 accepted, 114 rejected.
    assert!(ok >= 50 && err >= 50, "{ok} accepted, {err} rejected");
}

#[test]
fn arbitrary_configs_are_errors_not_panics() {
    // Teams and starts anywhere in range, or small ones on the first cells, which a
    // map more often takes.
    let strategy = (
        grid_strategy(),
        rule_strategy(),
        0u32..3,
        prop_oneof![0usize..70, 1usize..3],
        prop_oneof![(0usize..10, 0usize..10), (0usize..2, 0usize..2)],
        prop_oneof![
            (0u8..5, 0usize..6, 0usize..10, 0usize..10, 0usize..10),
            (0u8..5, 0usize..1, 1usize..3, 1usize..3, 1usize..3),
        ],
    );
    let (ok, err) =
        accepted_and_rejected(strategy, 256, |(grid, rule, k, robots, (x, y), fault)| {
            let rule = match rule {
                Rule::ModifiedNodeCounting { .. } => Rule::ModifiedNodeCounting { k },
                r => r,
            };
            let (kind, robot, a, b, c) = fault;
            let fault = match kind {
                0 => GridFault::Kidnap {
                    robot,
                    to: Some((a, b)),
                    at_step: c as u64,
                },
                1 => GridFault::FailRobot { robot, at_step: 3 },
                2 => GridFault::DestroyMarkings {
                    area: MarkingArea::RandomCells { count: a },
                    at_step: 1,
                },
                3 => GridFault::DestroyMarkings {
                    area: MarkingArea::Rect {
                        x: a,
                        y: b,
                        width: c,
                        height: robot,
                    },
                    at_step: 1,
                },
                _ => GridFault::DestroyMarkings {
                    area: MarkingArea::RandomRect {
                        width: a,
                        height: b,
                    },
                    at_step: 1,
                },
            };
            let config = GridConfig {
                grid,
                rule,
                robots,
                markings: Markings::Private,
                start: Start::Cell { x, y },
                faults: vec![fault],
            };
            match GridSim::new(&config, 1) {
                // Accepted: it runs, and every robot stays on a coverable cell.
                Ok(mut sim) => {
                    sim.run(2, 20);
                    let _ = sim.apply(&fault);
                    sim.step();
                    for &p in sim.positions() {
                        prop_assert!(sim.coverage().coverable()[p]);
                    }
                    Ok(true)
                }
                Err(e) => {
                    prop_assert!(!e.to_string().is_empty());
                    Ok(false)
                }
            }
        });
    // From the fixed seed: 29 accepted, 227 rejected (most draws put a fault or the
    // start out of the map, or k at 0).
    assert!(ok >= 20 && err >= 20, "{ok} accepted, {err} rejected");
}

/// A single robot's node counting: each cell's count is the number of times the robot
/// left it, i.e. its visits minus one for the cell the robot stands on.
#[test]
fn node_counts_are_departures() {
    for seed in 0..20 {
        let grid = Grid::from_ascii("....#\n.#...\n...#.\n#....\n", Connectivity::Four).unwrap();
        let mut sim = GridSim::new(&GridConfig::new(grid, Rule::NodeCounting), seed).unwrap();
        sim.run(usize::MAX, 500);
        let pos = sim.positions()[0];
        for c in 0..sim.grid().len() {
            if sim.grid().is_free_cell(c) {
                let visits = sim.coverage().visits()[c];
                assert_eq!(sim.markings(0).unwrap()[c], visits - u32::from(c == pos));
            } else {
                assert_eq!(sim.markings(0).unwrap()[c], BLOCKED);
            }
        }
    }
}

/// Edge counting: each cell's outgoing counts add up to its departures, and all counts to
/// the robot's steps.
#[test]
fn edge_counts_are_departures() {
    let grid = Grid::open(6, 5, Connectivity::Eight).unwrap();
    let mut sim = GridSim::new(&GridConfig::new(grid, Rule::EdgeCounting), 4).unwrap();
    sim.run(usize::MAX, 777);
    let field = sim.marking_field(0).unwrap();
    let visits = sim.grid().to_row_major(sim.coverage().visits());
    let (x, y) = sim.positions_xy()[0];
    for (i, (&f, &v)) in field.iter().zip(&visits).enumerate() {
        assert_eq!(f, v - u32::from(i == y * 6 + x));
    }
    assert_eq!(field.iter().map(|&f| u64::from(f)).sum::<u64>(), 777);
}

/// Vertex ant walk: each cell holds the round in which the robot last left it.
#[test]
fn vertex_ant_walk_stamps_departure_times() {
    let grid = Grid::open(5, 4, Connectivity::Four).unwrap();
    let mut sim = GridSim::new(&GridConfig::new(grid, Rule::VertexAntWalk), 9).unwrap();
    let mut last_left = vec![0u32; sim.grid().len()];
    for t in 1..=300u32 {
        let from = sim.positions()[0];
        sim.step();
        last_left[from] = t;
        for (c, &left) in last_left.iter().enumerate() {
            if sim.grid().is_free_cell(c) {
                assert_eq!(sim.markings(0).unwrap()[c], left, "round {t}");
            }
        }
    }
}

/// Wagner, Lindenbaum & Bruckstein (1998): a single vertex-ant-walk ant covers a
/// connected graph of n vertices and diameter d within n·d steps.
#[test]
fn vertex_ant_walk_covers_within_n_times_diameter() {
    let maps = [
        "........\n........\n........\n",
        "..#.....\n..#.##..\n....#...\n.##...#.\n",
        ".#.#.#.\n.......\n#.#.#.#\n.......\n",
    ];
    for map in maps {
        for conn in [Connectivity::Four, Connectivity::Eight] {
            let grid = Grid::from_ascii(map, conn).unwrap();
            let n = grid.free_cells() as f64;
            let d = diameter(&grid) as f64;
            for seed in 0..30 {
                let mut sim =
                    GridSim::new(&GridConfig::new(grid.clone(), Rule::VertexAntWalk), seed)
                        .unwrap();
                let out = sim.run(5, 1_000_000);
                assert_eq!(out.cover_times.len(), 5, "{map:?} {conn}: {out:?}");
                for &c in &out.cover_times {
                    assert!(
                        c <= n * d,
                        "{map:?} {conn}: cover time {c} > n·d = {}",
                        n * d
                    );
                }
            }
        }
    }
}

fn diameter(grid: &Grid) -> usize {
    let cells = grid.free_cell_indices();
    let mut best = 0;
    for &s in &cells {
        let mut dist = vec![usize::MAX; grid.len()];
        dist[s] = 0;
        let mut queue = std::collections::VecDeque::from([s]);
        while let Some(c) = queue.pop_front() {
            for n in grid.neighbours(c) {
                if dist[n] == usize::MAX {
                    dist[n] = dist[c] + 1;
                    queue.push_back(n);
                }
            }
        }
        best = best.max(
            cells
                .iter()
                .map(|&c| dist[c])
                .filter(|&d| d != usize::MAX)
                .max()
                .unwrap_or(0),
        );
    }
    best
}

/// In a corridor the cell-marking rules sweep straight to the far end: a neighbour never
/// visited (count, u-value or stamp 0) beats the one just left. (Edge counting does not:
/// on arrival, the way back is an unused outgoing edge too.)
#[test]
fn cell_marking_rules_sweep_a_corridor_straight() {
    for name in [
        "node-counting",
        "modified-node-counting",
        "lrta",
        "vertex-ant-walk",
    ] {
        let grid = Grid::open(9, 1, Connectivity::Four).unwrap();
        let mut sim = GridSim::new(&GridConfig::new(grid, name.parse().unwrap()), 5).unwrap();
        let out = sim.run(1, 100);
        assert_eq!(out.cover_times, vec![8.0], "{name}");
    }
}

/// LRTA*: the u-value written is one more than the smallest neighbour's.
#[test]
fn lrta_writes_one_plus_the_smallest_neighbour() {
    let grid = Grid::from_ascii("....\n.#..\n....\n", Connectivity::Four).unwrap();
    let mut sim = GridSim::new(&GridConfig::new(grid, Rule::Lrta), 3).unwrap();
    for _ in 0..200 {
        let from = sim.positions()[0];
        let before = sim.markings(0).unwrap().to_vec();
        sim.step();
        let min = sim
            .grid()
            .neighbours(from)
            .map(|n| before[n])
            .min()
            .unwrap();
        assert_eq!(sim.markings(0).unwrap()[from], min + 1);
        assert_eq!(before[sim.positions()[0]], min);
    }
}
