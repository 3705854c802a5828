//! The determinism contract across crates: a grid Monte Carlo gives bit-identical
//! per-trial results and summaries for any thread count and on repetition.

use ant_core::grid::{Connectivity, Grid};
use ant_core::grid_sim::{GridConfig, GridSim, Markings, Start};
use ant_core::rules::Rule;
use ant_sim::monte_carlo::{Plan, run_all, summarize_coverages};

fn grid_trials(config: &GridConfig, threads: usize) -> Vec<Vec<f64>> {
    let plan = Plan {
        trials: 64,
        seed: 2024,
        threads,
    };
    run_all(&plan, &|| {}, |t| {
        let mut sim = GridSim::new(config, t.seed).expect("a valid config");
        sim.run(5, 1_000_000).cover_times
    })
    .expect("the pool starts")
}

#[test]
fn grid_monte_carlo_is_identical_for_1_2_and_4_threads() {
    for rule in [
        Rule::ModifiedNodeCounting { k: 170 },
        Rule::RandomWalk,
        Rule::VertexAntWalk,
    ] {
        let mut config =
            GridConfig::new(Grid::open(9, 7, Connectivity::Eight).expect("a grid"), rule);
        config.robots = 3;
        config.markings = Markings::Private;
        config.start = Start::Random;
        let one = grid_trials(&config, 1);
        let two = grid_trials(&config, 2);
        let four = grid_trials(&config, 4);
        assert_eq!(one, two, "{rule:?}");
        assert_eq!(one, four, "{rule:?}");
        assert_eq!(one, grid_trials(&config, 2), "{rule:?} repeated");
        let bits = |v: &[Vec<f64>]| format!("{:?}", summarize_coverages(v, 5));
        assert_eq!(bits(&one), bits(&four));
        // Different trials really differ (the streams are per trial).
        assert!(one.windows(2).any(|w| w[0] != w[1]), "{rule:?}");
    }
}

/// The drop model's runs (three robots sharing drops on the arena, with ties broken from
/// each robot's own stream) are bit-identical for 1, 2 and 4 threads and on repetition,
/// and differ between trials.
#[test]
fn drop_model_trials_are_identical_for_1_2_and_4_threads() {
    use ant_sim::scenario::Scenario;
    use ant_sim::sim::{Simulation, Until};
    use ant_sim::trail::TrailModel;
    use ant_sim::world::World;

    let mut spec = World::bundled("arena-2x2.5")
        .expect("a bundled world")
        .with_robot_count(3)
        .expect("room for three")
        .spec()
        .clone();
    spec.trail.switch_to(TrailModel::drops());
    spec.run.dt = 0.05;
    let world = World::from_spec(spec, "drops").expect("a valid world");
    let trials = |threads: usize| {
        let plan = Plan {
            trials: 6,
            seed: 11,
            threads,
        };
        run_all(&plan, &|| {}, |t| {
            let scenario = Scenario::new(world.clone(), 11, t.index);
            let mut sim = Simulation::new(&scenario).expect("a valid scenario");
            sim.run(&Until::time(150.0), &mut ());
            let poses: Vec<[u64; 3]> = sim
                .poses()
                .map(|(_, p)| [p.x.to_bits(), p.y.to_bits(), p.heading.to_bits()])
                .collect();
            (poses, sim.trail().total_ink().to_bits())
        })
        .expect("the pool starts")
    };
    let one = trials(1);
    assert_eq!(one, trials(2));
    assert_eq!(one, trials(4));
    assert_eq!(one, trials(1));
    assert!(one.windows(2).all(|w| w[0] != w[1]));
}
