//! Grid coverage rules: robot-steps per second on 15×15 and 200×200 grids.
//!
//! Each rule runs one robot on an open grid (the paper's 15 × 15, and a large 200 × 200
//! one whose markings no longer fit the L1 cache), continuing the same run from one
//! iteration to the next, so the figures include the coverage bookkeeping and describe
//! the long runs of repeated coverage the paper studies. The team bench is the paper's
//! sharing experiment: 14 robots with shared markings on a 25 × 25 grid.
//!
//! The trials benches run whole Monte Carlo workloads on one thread — 64 trials of 10
//! coverages each, from fixed seeds, so every iteration makes the same robot-steps — once
//! trial by trial through `GridSim` and once through the batched runner
//! (`ant_core::grid_batch`), which steps several trials interleaved.
//!
//! Set `ANTCOV_BENCH_CPU_TIME=1` to measure the benchmark thread's CPU time instead of
//! wall-clock time: on a machine shared with other jobs, wall-clock throughput mostly
//! measures their load.

use ant_core::coverage::Coverage;
use ant_core::grid::{Connectivity, Grid};
use ant_core::grid_batch;
use ant_core::grid_sim::{GridConfig, GridSim};
use ant_core::rng::trial_seed;
use ant_core::rules::Rule;
use criterion::measurement::Measurement;
use criterion::{BenchmarkGroup, Criterion, Throughput};
use std::hint::black_box;

/// Robot-steps per iteration: large enough that the per-call overhead vanishes.
const STEPS: u64 = 100_000;

fn coverage_visit<M: Measurement>(c: &mut Criterion<M>) {
    let n = 225;
    let mut group = c.benchmark_group("coverage");
    group.throughput(Throughput::Elements(1_000));
    group.bench_function("visit_15x15", |b| {
        let mut cov = Coverage::new(vec![true; n]).unwrap();
        let mut t = 0.0;
        let mut p = 0usize;
        b.iter(|| {
            for _ in 0..1_000 {
                p = (p * 7 + 3) % n;
                t += 1.0;
                black_box(cov.visit(p, t));
            }
        })
    });
    group.finish();
}

/// Benches one run of `config`, continued from iteration to iteration: `STEPS`
/// robot-steps (`STEPS / robots` rounds) per iteration.
fn bench_run<M: Measurement>(group: &mut BenchmarkGroup<'_, M>, name: &str, config: GridConfig) {
    let rounds = STEPS / config.robots as u64;
    let mut sim = GridSim::new(&config, 7).unwrap();
    group.bench_function(name, |b| {
        b.iter(|| {
            sim.play(black_box(rounds));
            black_box(sim.positions()[0])
        })
    });
}

fn rules<M: Measurement>(c: &mut Criterion<M>) {
    let rules = Rule::NAMES.map(|n| n.parse::<Rule>().unwrap());
    for size in [15, 200] {
        let mut group = c.benchmark_group(format!("grid_{size}x{size}"));
        group.throughput(Throughput::Elements(STEPS));
        for rule in rules {
            let grid = Grid::open(size, size, Connectivity::Four).unwrap();
            bench_run(&mut group, rule.name(), GridConfig::new(grid, rule));
        }
        group.finish();
    }
}

fn eight_connected<M: Measurement>(c: &mut Criterion<M>) {
    let mut group = c.benchmark_group("grid_15x15_8conn");
    group.throughput(Throughput::Elements(STEPS));
    for rule in [Rule::NodeCounting, Rule::ModifiedNodeCounting { k: 170 }] {
        let grid = Grid::open(15, 15, Connectivity::Eight).unwrap();
        bench_run(&mut group, rule.name(), GridConfig::new(grid, rule));
    }
    group.finish();
}

fn team<M: Measurement>(c: &mut Criterion<M>) {
    let mut group = c.benchmark_group("team_25x25_14_robots");
    group.throughput(Throughput::Elements(STEPS));
    let grid = Grid::open(25, 25, Connectivity::Four).unwrap();
    let mut config = GridConfig::new(grid, Rule::ModifiedNodeCounting { k: 170 });
    config.robots = 14;
    bench_run(&mut group, "modified-node-counting-shared", config);
    group.finish();
}

/// Whole workloads of many trials, one by one and batched (see the module docs).
fn trials<M: Measurement>(c: &mut Criterion<M>) {
    const TRIALS: u64 = 64;
    const COVERAGES: usize = 10;
    let seeds: Vec<u64> = (0..TRIALS).map(|i| trial_seed(7, i)).collect();
    for size in [15, 50] {
        let mut group = c.benchmark_group(format!("grid_trials_{size}x{size}"));
        for rule in [Rule::NodeCounting, Rule::ModifiedNodeCounting { k: 170 }] {
            let grid = Grid::open(size, size, Connectivity::Four).unwrap();
            let config = GridConfig::new(grid, rule);
            let one_by_one = || -> u64 {
                seeds
                    .iter()
                    .map(|&s| {
                        GridSim::new(&config, s)
                            .unwrap()
                            .run(COVERAGES, u64::MAX)
                            .robot_steps
                    })
                    .sum()
            };
            let batched = || -> u64 {
                grid_batch::run_trials(&config, seeds.iter().copied(), COVERAGES, u64::MAX, &|| {})
                    .unwrap()
                    .iter()
                    .map(|o| o.robot_steps)
                    .sum()
            };
            let steps = one_by_one();
            assert_eq!(steps, batched());
            group.throughput(Throughput::Elements(steps));
            group.bench_function(format!("{}/one-by-one", rule.name()), |b| {
                b.iter(|| black_box(one_by_one()))
            });
            group.bench_function(format!("{}/batched", rule.name()), |b| {
                b.iter(|| black_box(batched()))
            });
        }
        group.finish();
    }
}

fn all<M: Measurement>(c: &mut Criterion<M>) {
    coverage_visit(c);
    trials(c);
    rules(c);
    eight_connected(c);
    team(c);
}

antcov_benches::group_with_cpu_time_option!(benches, all);
