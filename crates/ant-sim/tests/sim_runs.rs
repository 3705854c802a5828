//! Whole runs through the public API: robots stay in free space, the paper's coverage
//! comparisons hold in shape, many robots share a floor.

use ant_sim::command::Command;
use ant_sim::geometry::{OrientedRect, Pose};
use ant_sim::scenario::Scenario;
use ant_sim::sim::{EventKind, RobotId, Simulation, Until};
use ant_sim::world::World;
use ant_sim::world::schema::{ControllerKind, TrailSharing};
use proptest::prelude::*;

use crate::pinned;

/// This module's committed reference (see `pinned`).
fn pin(name: &str, measured: f64, tolerance: f64) {
    let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/sim_runs.json");
    pinned::pin(&file, name, measured, tolerance);
}

/// Tolerance of a pinned fraction, ink total or time: the runs are seeded and
/// bit-reproducible in any build, so this only allows for the last digits of a float
/// summed in another order.
const EXACT: f64 = 1e-9;

/// A bundled world with a 0.1 s step (the tests run unoptimised), `n` robots if given,
/// and the controller `kind`.
fn world(name: &str, n: Option<u32>, kind: ControllerKind) -> World {
    let mut w = World::bundled(name).unwrap();
    if let Some(n) = n {
        w = w.with_robot_count(n).unwrap();
    }
    let mut spec = w.spec().clone();
    spec.run.dt = 0.1;
    spec.run.controller = kind;
    World::from_spec(spec, name).unwrap()
}

/// Trial 0 of `w` under master seed `seed`.
fn scenario(w: &World, seed: u64) -> Scenario {
    Scenario::new(w.clone(), seed, 0)
}

/// The first cover time within `cap` seconds, and the covered fraction at `at`.
fn first_cover(w: &World, seed: u64, at: f64, cap: f64) -> (Option<f64>, f64) {
    let mut sim = Simulation::new(&scenario(w, seed)).unwrap();
    sim.run(&Until::time(at).coverages(Some(1)), &mut ());
    let fraction = if sim.coverage().completed() > 0 {
        1.0
    } else {
        sim.coverage().covered_fraction()
    };
    sim.run(&Until::time(cap).coverages(Some(1)), &mut ());
    (sim.coverage().cover_times().first().copied(), fraction)
}

/// Paper VI-A: Pebbles covered the 2 × 2.5 m arena in 320 s; moving forward with
/// obstacle avoidance only it "covered about 50-60 percent of the terrain in 451 seconds
/// but never covered the terrain completely in a reasonable amount of time". Here, over
/// five seeds: Pebbles completes within 1500 s (some trials take longer than 451 s; the
/// regular experiment measures the cover time), the baseline does not complete by 451 s,
/// and it covers less by then. (How much the baseline covers at 451 s, against the
/// paper's 50-60 %, and whether some of its trials complete later, is the no-trails
/// experiment's to measure.)
#[test]
fn the_no_trail_baseline_covers_less_in_the_same_time() {
    let pebbles = world("arena-2x2.5", None, ControllerKind::Pebbles);
    let baseline = world("arena-2x2.5", None, ControllerKind::NoTrails);
    let (mut with, mut without) = (0.0, 0.0);
    for seed in 1..=5 {
        let (t, f) = first_cover(&pebbles, seed, 451.0, 1500.0);
        assert!(t.is_some(), "pebbles, seed {seed}: {f:.3} covered by 451 s");
        with += f / 5.0;
        let (t, f) = first_cover(&baseline, seed, 451.0, 451.0);
        assert_eq!(t, None, "baseline, seed {seed}");
        without += f / 5.0;
    }
    assert!(
        with - without > 0.02,
        "pebbles {with:.3}, baseline {without:.3}"
    );
    // The two means themselves, from the committed reference of this run.
    pin(
        "no-trail baseline: pebbles covered by 451 s, seeds 1-5",
        with,
        EXACT,
    );
    pin(
        "no-trail baseline: baseline covered by 451 s, seeds 1-5",
        without,
        EXACT,
    );
}

/// `trail.enabled = false`: robots without trail hardware draw, sense and clean nothing,
/// and the no-trail baseline, whose lifted pen leaves the floor white anyway, runs exactly
/// as with the hardware (the setting only saves its cost).
#[test]
fn robots_without_trail_hardware_leave_the_floor_alone() {
    let without = |kind: ControllerKind, cleaning: bool| {
        let mut spec = world("arena-2x2.5", None, kind).spec().clone();
        spec.trail.enabled = false;
        spec.trail.cleaning.enabled = cleaning;
        World::from_spec(spec, "bare").unwrap()
    };
    let run = |w: &World, before: fn(&mut Simulation)| {
        let mut sim = Simulation::new(&scenario(w, 3)).unwrap();
        before(&mut sim);
        sim.run(&Until::time(200.0), &mut ());
        sim
    };
    let nothing: fn(&mut Simulation) = |_| {};
    let bare = run(&without(ControllerKind::Pebbles, false), nothing);
    assert_eq!(bare.trail().total_ink(), 0.0);
    // Without trail hardware Pebbles senses no trail: it covers what the reference run
    // (seed 3, 200 s) covered.
    pin(
        "bare pebbles: covered at 200 s, seed 3",
        bare.coverage().covered_fraction(),
        EXACT,
    );
    // A saturated floor is neither cleaned nor sensed.
    let filled = run(&without(ControllerKind::Pebbles, true), |s| {
        s.apply(Command::FillTrails { darkness: 1.0 }).unwrap();
    });
    assert_eq!(filled.trail().saturated_fraction(), 1.0);
    let ticks: Vec<_> = filled
        .robot_ids()
        .filter_map(|id| filled.last_tick(id))
        .collect();
    // One last tick per robot: the arena's one robot ticked.
    assert_eq!(ticks.len(), filled.robot_ids().count());
    assert_eq!(ticks.len(), 1);
    for (readings, _) in ticks {
        assert_eq!((readings.left_trail, readings.right_trail), (0, 0));
    }

    let with = run(
        &world("arena-2x2.5", None, ControllerKind::NoTrails),
        nothing,
    );
    let bare = run(&without(ControllerKind::NoTrails, false), nothing);
    let poses = |s: &Simulation| s.poses().map(|(_, p)| p).collect::<Vec<_>>();
    assert_eq!(poses(&with), poses(&bare));
    assert_eq!(
        with.coverage().covered_fraction(),
        bare.coverage().covered_fraction()
    );
}

/// Every body is inside free space, clear of walls up to the solver's slack, and no two
/// bodies overlap: checked on poses sampled every second.
fn check_in_free_space(sim: &Simulation) -> Result<(), TestCaseError> {
    let r = sim.models().robot;
    let terrain = sim.world().terrain();
    let poses: Vec<(RobotId, Pose)> = sim.poses().collect();
    for &(id, p) in &poses {
        prop_assert!(
            p.x.is_finite() && p.y.is_finite() && p.heading.is_finite(),
            "robot {} at {p:?}",
            id.0
        );
        prop_assert!(
            terrain.is_free(ant_sim::geometry::Point::new(p.x, p.y)),
            "{p:?}"
        );
        // The body is a rounded rectangle: its core, shrunk by the corner radius, grown by
        // a disk of that radius. The contact solver lets a body sink into a wall while its
        // velocity is set into it every step, most at the tip of a door's wall segment:
        // the worst of 80 seeded runs (120 s each, 1-5 robots, the four worlds below,
        // measured at commit d801693) was 1.9 cm, against 15 cm the body would need to
        // cross a wall.
        let slack = 0.025;
        let radius = r.corner_radius;
        let core = OrientedRect::new(p, 0.5 * r.length - radius, 0.5 * r.width - radius);
        for (i, wall) in terrain.walls().iter().enumerate() {
            let d = core.distance_to_segment(wall);
            prop_assert!(
                d > radius - slack,
                "robot {} {:.4} m into wall {i} at {p:?}",
                id.0,
                radius - d
            );
        }
    }
    for (i, &(_, a)) in poses.iter().enumerate() {
        for &(_, b) in &poses[i + 1..] {
            // Two 0.41 × 0.30 bodies that do not overlap have centres at least 0.30 apart.
            prop_assert!((a.x - b.x).hypot(a.y - b.y) > r.width - 0.02, "{a:?} {b:?}");
        }
    }
    Ok(())
}

proptest! {
    // A fixed seed keeps CI deterministic.
    #![proptest_config(ProptestConfig {
        cases: 12,
        rng_seed: proptest::test_runner::RngSeed::Fixed(0x5eed),
        ..ProptestConfig::default()
    })]

    #[test]
    fn robots_never_leave_free_space(
        seed in 0u64..1_000_000,
        which in 0usize..4,
        robots in 1u32..6,
    ) {
        let name = ["arena-2x2.5", "l-room", "offices", "u-room"][which];
        let w = world(name, Some(robots), ControllerKind::Pebbles);
        let mut sim = Simulation::new(&scenario(&w, seed)).unwrap();
        for s in 1..=120 {
            sim.run(&Until::time(f64::from(s)), &mut ());
            check_in_free_space(&sim)?;
        }
    }
}

#[test]
fn ten_robots_share_the_factory_floor() {
    let w = world("factory-25x25", Some(10), ControllerKind::Pebbles);
    let mut sim = Simulation::new(&scenario(&w, 1)).unwrap();
    assert_eq!(sim.robot_ids().count(), 10);
    check_in_free_space(&sim).unwrap();
    let start: Vec<Pose> = sim.poses().map(|(_, p)| p).collect();
    sim.run(&Until::time(300.0), &mut ());
    check_in_free_space(&sim).unwrap();
    // Every robot got somewhere, and they share one coverage bookkeeping.
    for ((_, p), s) in sim.poses().zip(&start) {
        assert!((p.x - s.x).hypot(p.y - s.y) > 0.3, "{p:?} from {s:?}");
    }
    pin(
        "factory, 10 robots: covered at 300 s, seed 1",
        sim.coverage().covered_fraction(),
        EXACT,
    );
    assert!(
        !sim.events()
            .iter()
            .any(|e| matches!(e.kind, EventKind::FaultSkipped { .. }))
    );
}

/// With private trails each robot draws on and senses a raster of its own; shared, they
/// all use one. Two robots in the 3 x 4.5 m arena for 120 s.
#[test]
fn private_trails_are_each_robots_own() {
    let mut w = world("arena-3x4.5", Some(2), ControllerKind::Pebbles);
    let run = |w: &World| {
        let mut sim = Simulation::new(&scenario(w, 7)).unwrap();
        sim.run(&Until::time(120.0), &mut ());
        sim
    };
    let shared = run(&w);
    let (a, b) = (RobotId(0), RobotId(1));
    assert!(std::ptr::eq(
        shared.trail_of(a).unwrap(),
        shared.trail_of(b).unwrap()
    ));
    assert!(shared.trail_of(RobotId(2)).is_none());
    let together = shared.trail().total_ink();

    let mut spec = w.spec().clone();
    spec.run.trails = TrailSharing::Private;
    w = World::from_spec(spec, "private").unwrap();
    let private = run(&w);
    let (ta, tb) = (private.trail_of(a).unwrap(), private.trail_of(b).unwrap());
    assert!(!std::ptr::eq(ta, tb));
    assert!(std::ptr::eq(private.trail(), ta));
    let (ia, ib) = (ta.total_ink(), tb.total_ink());
    pin("private trails: robot 0's ink at 120 s, seed 7", ia, EXACT);
    pin("private trails: robot 1's ink at 120 s, seed 7", ib, EXACT);
    pin("shared trail: ink at 120 s, seed 7", together, EXACT);
    // Each raster holds one robot's trail: about half of what two robots draw together.
    let each = (ia + ib) / 2.0;
    assert!(
        each > 0.3 * together && each < 0.7 * together,
        "{ia} {ib} vs {together}"
    );
    assert!(private.trail_of(RobotId(2)).is_none());
}

/// The simulated Pebbles of sections VII-VIII (`trail.kind = "drops"`): it covers the
/// arena, lays drops and senses them with its field (every control tick carries a field
/// reading; its own drops fall under its centre, so it always senses some, and some
/// ticks, not all, see markings ahead), the same seed gives the same run, and the no-trail
/// baseline with drops leaves the floor white.
#[test]
fn the_drop_model_covers_the_arena_and_senses_its_drops() {
    let drops = |kind: ControllerKind| {
        let mut spec = world("arena-2x2.5", None, kind).spec().clone();
        spec.trail.switch_to(ant_sim::trail::TrailModel::drops());
        World::from_spec(spec, "drops").unwrap()
    };
    let w = drops(ControllerKind::Pebbles);
    let mut sim = Simulation::new(&scenario(&w, 2)).unwrap();
    let (mut ticks, mut sensing) = (0, 0);
    for k in 1..=6000 {
        sim.run(&Until::time(0.2 * f64::from(k) + 0.01), &mut ());
        if let Some((r, _)) = sim.last_tick(RobotId(0)) {
            let field = r.field.expect("a field reading at every tick");
            ticks += 1;
            sensing += usize::from(field.markings[0] > 0.5);
            assert_eq!((r.left_trail, r.right_trail), (0, 0));
        }
        if sim.coverage().completed() > 0 {
            break;
        }
    }
    assert_eq!(
        sim.coverage().completed(),
        1,
        "not covered by {} s: {} covered, {ticks} ticks",
        sim.time(),
        sim.coverage().covered_fraction()
    );
    pin(
        "drops, seed 2: first cover time",
        sim.coverage().cover_times()[0],
        EXACT,
    );
    pin(
        "drops, seed 2: ink at the first cover",
        sim.trail().total_ink(),
        EXACT,
    );
    pin("drops, seed 2: ticks to the first cover", ticks as f64, 0.0);
    pin(
        "drops, seed 2: ticks sensing markings ahead",
        sensing as f64,
        0.0,
    );
    assert!(
        sensing > 10 && sensing < ticks,
        "{sensing} of {ticks} ticks"
    );
    let again = |seed| {
        let mut s = Simulation::new(&scenario(&w, seed)).unwrap();
        s.run(&Until::time(120.0), &mut ());
        s.poses().map(|(_, p)| p).collect::<Vec<_>>()
    };
    assert_eq!(again(4), again(4));
    assert_ne!(again(4), again(5));
    let mut base = Simulation::new(&scenario(&drops(ControllerKind::NoTrails), 2)).unwrap();
    base.run(&Until::time(100.0), &mut ());
    assert_eq!(base.trail().total_ink(), 0.0);
}
