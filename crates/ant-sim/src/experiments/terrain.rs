//! What `saturation` and `cleaning` share: the paper's obstacle-free 10 x 10 m terrain of
//! section VII (the small arena in `--quick`), one robot covering it again and again, and
//! the measures both report of such a long run — how saturated the terrain got, and
//! whether the robot got stuck.

use crate::world::World;

use super::bootstrap;
use super::physics_part::{PhysicsPart, PhysicsSetup};
use super::report::{Estimate, Row};
use super::{Context, ExperimentError};

/// The paper's terrain.
pub const WORLD: &str = "terrain-10x10";

/// The small world of `--quick`.
pub const QUICK_WORLD: &str = "arena-2x2.5";

/// Trials per part in `--quick`.
pub const QUICK_TRIALS: u64 = 4;

/// Simulated time cap per trial in `--quick`, seconds: about 15 first cover times of the
/// arena.
pub const QUICK_MAX_TIME: f64 = 4000.0;

/// The bundled world's name for `ctx` (the terrain, or the arena in `--quick`).
pub fn world_name(ctx: &Context) -> &'static str {
    if ctx.quick { QUICK_WORLD } else { WORLD }
}

/// What the runs cover, for titles and captions.
pub fn described(ctx: &Context) -> &'static str {
    if ctx.quick {
        "2 x 2.5 m arena (quick)"
    } else {
        "10 x 10 m terrain"
    }
}

/// A long run of the world for `ctx`, with the robot's cleaning areas on or off, until
/// `coverages` coverages or `max_time` seconds.
pub fn setup(
    ctx: &Context,
    cleaning: bool,
    coverages: usize,
    max_time: f64,
) -> Result<PhysicsSetup, ExperimentError> {
    let name = world_name(ctx);
    let mut spec = ctx.simulated_pebbles_world(name)?.spec().clone();
    spec.trail.cleaning.enabled = cleaning;
    let origin = if cleaning {
        format!("{name} with cleaning")
    } else {
        name.to_string()
    };
    Ok(PhysicsSetup {
        world: World::from_spec(spec, &origin)?,
        coverages,
        max_time,
        sample: None,
        stop_when: None,
    })
}

/// The share of the terrain that reads as trail at the end of each trial of `part`, %.
pub fn trail_share(part: &PhysicsPart) -> Option<Estimate> {
    let shares: Vec<f64> = part.trials.iter().map(|t| 100.0 * t.trail_share).collect();
    bootstrap::mean(&shares, "%")
}

/// The row of [`trail_share`] for `part`, labelled `what`.
pub fn trail_share_row(part: &PhysicsPart, what: &str, paper: &str) -> Row {
    Row {
        quantity: format!("terrain that reads as trail at the end, {what}"),
        paper: paper.into(),
        paper_value: None,
        measured: trail_share(part),
    }
}

/// The row "trials in which the robot got stuck" of `part`.
pub fn stuck_row(part: &PhysicsPart) -> Row {
    Row {
        quantity: "trials in which the robot got stuck".into(),
        paper: "none".into(),
        paper_value: Some(0.0),
        measured: bootstrap::proportion(part.trials_with_stuck(), part.trials.len()),
    }
}

/// `e` with value and interval multiplied by 100 (a share as a percentage).
pub fn percent(e: &Estimate) -> Estimate {
    Estimate {
        value: e.value * 100.0,
        ci95: [e.ci95[0] * 100.0, e.ci95[1] * 100.0],
        unit: "%".to_string(),
        ..e.clone()
    }
}
