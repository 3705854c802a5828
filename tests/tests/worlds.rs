//! Every bundled world loads, runs with its own robots, keeps them in the terrain with
//! finite poses, and replays bit-identically from the same seed.

use ant_sim::scenario::Scenario;
use ant_sim::sim::{Simulation, Until};
use ant_sim::world::{BUNDLED, World};

fn poses_after(world: &World, seed: u64, seconds: f64) -> Vec<(u64, u64, u64)> {
    let mut sim =
        Simulation::new(&Scenario::new(world.clone(), seed, 0)).expect("a bundled world builds");
    sim.run(&Until::time(seconds), &mut ());
    sim.poses()
        .map(|(_, p)| (p.x.to_bits(), p.y.to_bits(), p.heading.to_bits()))
        .collect()
}

#[test]
fn every_bundled_world_runs_and_replays() {
    assert!(BUNDLED.len() >= 7);
    for (name, _) in BUNDLED {
        let world = World::bundled(name).expect("a bundled world parses");
        let a = poses_after(&world, 11, 20.0);
        assert_eq!(a.len(), world.robot_count(), "{name}");
        let bounds = world.terrain().bounds();
        for &(x, y, h) in &a {
            let (x, y, h) = (f64::from_bits(x), f64::from_bits(y), f64::from_bits(h));
            assert!(
                x.is_finite() && y.is_finite() && h.is_finite(),
                "{name}: NaN pose"
            );
            assert!(
                world.terrain().is_free(ant_sim::geometry::Point::new(x, y)),
                "{name}: robot left free space at ({x}, {y})"
            );
            assert!(
                bounds.min.x <= x && x <= bounds.max.x && bounds.min.y <= y && y <= bounds.max.y,
                "{name}"
            );
        }
        assert_eq!(
            a,
            poses_after(&world, 11, 20.0),
            "{name}: same seed, different run"
        );
    }
}
