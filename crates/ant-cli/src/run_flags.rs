//! What the run commands share: the flags that choose a world and its robots, and how a
//! run's errors read on the command line.

use std::path::Path;
use std::sync::Arc;

use ant_sim::runs::RunError;
use ant_sim::runs::sim::SimSpec;
use ant_sim::world::schema::{ControllerKind, TrailSharing};
use ant_sim::world::{Setting, World};

use crate::cli::{ControllerArg, MarkingsArg};

/// A run's error as the command line says it: a bad spec field names its flag (the
/// field with dashes) and exits with the usage code.
pub(crate) fn run_error(e: RunError) -> anyhow::Error {
    match e {
        RunError::Spec { field, message } => {
            crate::error::Usage(format!("--{}: {message}", field.replace('_', "-"))).into()
        }
        RunError::Interrupted => crate::error::Interrupted(e.to_string()).into(),
        RunError::World(e) => anyhow::Error::from(e).context("cannot load the world"),
        RunError::Sim(e) => e.into(),
        RunError::Scenario(e) => e.into(),
        e => e.into(),
    }
}

/// `--controller`'s value.
pub(crate) fn controller_kind(c: ControllerArg) -> ControllerKind {
    match c {
        ControllerArg::Pebbles => ControllerKind::Pebbles,
        ControllerArg::NoTrails => ControllerKind::NoTrails,
    }
}

/// `--trails`' value.
pub(crate) fn trail_sharing(t: MarkingsArg) -> TrailSharing {
    match t {
        MarkingsArg::Shared => TrailSharing::Shared,
        MarkingsArg::Private => TrailSharing::Private,
    }
}

/// The world `path` (a file, or a bundled world's name) with the `--set`, `--robots`,
/// `--controller` and `--trails` flags applied, checked as `antcov sim` checks them.
pub(crate) fn configure_world(
    path: &Path,
    set: &[Setting],
    robots: Option<u32>,
    controller: Option<ControllerArg>,
    trails: Option<MarkingsArg>,
) -> anyhow::Result<Arc<World>> {
    SimSpec {
        world: path.to_string_lossy().into_owned(),
        set: set.to_vec(),
        robots,
        controller: controller.map(controller_kind),
        trails: trails.map(trail_sharing),
        ..SimSpec::default()
    }
    .load_world()
    .map_err(run_error)
}
