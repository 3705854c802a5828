//! The batched runner gives every trial exactly the outcome of the one-trial runner.

use ant_core::grid::{Connectivity, Grid};
use ant_core::grid_batch::{self, run_trials};
use ant_core::grid_sim::{GridConfig, GridOutcome, GridSim, Start};
use ant_core::rng::trial_seed;
use ant_core::rules::Rule;
use std::cell::Cell;

fn one_by_one(
    config: &GridConfig,
    seeds: &[u64],
    coverages: usize,
    max_steps: u64,
) -> Vec<GridOutcome> {
    seeds
        .iter()
        .map(|&s| GridSim::new(config, s).unwrap().run(coverages, max_steps))
        .collect()
}

fn check(config: &GridConfig, trials: u64, coverages: usize, max_steps: u64) {
    let seeds: Vec<u64> = (0..trials).map(|i| trial_seed(11, i)).collect();
    let done = Cell::new(0);
    let batched = run_trials(config, seeds.iter().copied(), coverages, max_steps, &|| {
        done.set(done.get() + 1)
    })
    .unwrap();
    assert_eq!(done.get(), seeds.len());
    let alone = one_by_one(config, &seeds, coverages, max_steps);
    assert_eq!(batched.len(), alone.len());
    for (i, (b, a)) in batched.iter().zip(&alone).enumerate() {
        assert_eq!(
            b,
            a,
            "trial {i} of {} on {:?}",
            config.rule,
            config.grid.to_ascii()
        );
    }
}

#[test]
fn batched_trials_equal_single_trials() {
    let rules = [
        Rule::NodeCounting,
        Rule::ModifiedNodeCounting { k: 170 },
        Rule::ModifiedNodeCounting { k: 3 },
        Rule::ModifiedNodeCounting { k: 1 },
    ];
    let maps = [
        Grid::open(15, 15, Connectivity::Four).unwrap(),
        Grid::open(7, 3, Connectivity::Four).unwrap(),
        Grid::open(2, 1, Connectivity::Four).unwrap(),
        // Two rooms and a cell no robot at the corner can reach.
        Grid::from_ascii("...#..\n.#.#..\n...#.#\n", Connectivity::Four).unwrap(),
    ];
    for grid in &maps {
        for rule in rules {
            for start in [Start::Corner, Start::Random] {
                let mut config = GridConfig::new(grid.clone(), rule);
                config.start = start;
                assert!(grid_batch::is_batched(&config));
                // Trial counts below, at and above the lane count; caps that stop some
                // trials early.
                for (trials, coverages, max_steps) in [
                    (1, 3, 100_000),
                    (8, 5, 100_000),
                    (21, 12, 2_000),
                    (40, 2, 37),
                    (9, 4, u64::MAX),
                ] {
                    check(&config, trials, coverages, max_steps);
                }
            }
        }
    }
}

#[test]
fn other_configs_run_one_by_one_with_the_same_results() {
    let grid = Grid::open(6, 5, Connectivity::Four).unwrap();
    let mut team = GridConfig::new(grid.clone(), Rule::NodeCounting);
    team.robots = 3;
    let eight = GridConfig::new(
        Grid::open(6, 5, Connectivity::Eight).unwrap(),
        Rule::NodeCounting,
    );
    let lone = GridConfig::new(
        Grid::from_ascii(".#.\n", Connectivity::Four).unwrap(),
        Rule::NodeCounting,
    );
    let mut configs = vec![team, eight, lone];
    for rule in [
        Rule::RandomWalk,
        Rule::Lrta,
        Rule::EdgeCounting,
        Rule::VertexAntWalk,
    ] {
        configs.push(GridConfig::new(grid.clone(), rule));
    }
    for config in &configs {
        assert!(!grid_batch::is_batched(config));
        check(config, 10, 3, 5_000);
    }
    // No steps allowed, or no coverage asked for.
    let nc = GridConfig::new(grid, Rule::NodeCounting);
    check(&nc, 3, 0, 100);
    check(&nc, 3, 2, 0);
    // A bad config is the one-trial runner's error.
    let mut bad = nc.clone();
    bad.robots = 0;
    assert!(run_trials(&bad, [1], 1, 10, &|| {}).is_err());
    assert!(run_trials(&nc, [], 1, 10, &|| {}).unwrap().is_empty());
}
