//! Monte Carlo over trials on 1 and 2 threads: the speed-up is the ratio of the two
//! throughputs (≥ 1.9× from 1 to 2 threads is expected on an otherwise idle machine).

use ant_core::grid::{Connectivity, Grid};
use ant_core::grid_sim::{GridConfig, GridSim};
use ant_core::rules::Rule;
use ant_sim::monte_carlo::{Plan, run_all};
use criterion::{Criterion, Throughput, criterion_group};
use std::hint::black_box;

const TRIALS: u64 = 64;

fn trials_on_threads(c: &mut Criterion) {
    let config = GridConfig::new(
        Grid::open(15, 15, Connectivity::Four).expect("15x15 is a valid grid"),
        Rule::ModifiedNodeCounting { k: 170 },
    );
    let mut group = c.benchmark_group("monte_carlo_modified_node_counting_15x15");
    group.throughput(Throughput::Elements(TRIALS));
    group.sample_size(10);
    for threads in [1, 2] {
        group.bench_function(format!("{threads}_threads"), |b| {
            b.iter(|| {
                let plan = Plan {
                    trials: TRIALS,
                    seed: 7,
                    threads,
                };
                let out = run_all(&plan, &|| {}, |t| {
                    GridSim::new(&config, t.seed).map(|mut sim| sim.run(20, 10_000_000).robot_steps)
                })
                .expect("the pool starts");
                black_box(out)
            })
        });
    }
    group.finish();
}

criterion_group!(benches, trials_on_threads);
