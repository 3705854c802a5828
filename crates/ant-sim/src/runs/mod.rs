//! Runs as values, shared by every front door (the CLI, the Python wheel, the server): a
//! spec holds every input of a grid or physics Monte Carlo run with its default and valid
//! range, checked once with the field named; running it gives the per-trial outcomes and
//! the report that `antcov grid --json` and `antcov sim --json` print.
//!
//! - [`grid`]: [`grid::GridSpec`] → [`grid::GridRun`] (ant coverage rules on a grid).
//! - [`sim`]: [`sim::SimSpec`] → [`sim::SimRun`] (the simulated robots in a world).
//! - [`summary`]: the shape of a cover-time curve (first, peak, settled level).

pub mod grid;
pub mod sim;
pub mod summary;

use crate::monte_carlo::MonteCarloError;
use crate::sim::SimError;
use crate::world::WorldError;

/// Why a run could not be built or did not finish.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// An input of the spec is out of its range; `field` is the spec's field name.
    #[error("{field}: {message}")]
    Spec {
        /// The spec's field, as Python's keyword spells it (`max_steps`).
        field: &'static str,
        /// What is wrong and what is valid.
        message: String,
    },
    /// A file the spec names (`field`) cannot be read or is malformed; `message` names
    /// the file.
    #[error("{message}")]
    File {
        /// The spec's field that names the file.
        field: &'static str,
        /// What is wrong, with the file's path (and line, where there is one).
        message: String,
    },
    /// The world could not be loaded or configured.
    #[error(transparent)]
    World(#[from] WorldError),
    /// A trial could not be built or run.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// The scenario could not be written (its hash).
    #[error(transparent)]
    Scenario(#[from] crate::scenario::ScenarioError),
    /// The worker pool could not start.
    #[error(transparent)]
    MonteCarlo(#[from] MonteCarloError),
    /// The stop flag was raised before every trial finished (a grid run reports none).
    #[error("stopped before the trials finished: none is reported")]
    Interrupted,
}

impl RunError {
    /// The spec field an error is about, if it is about one.
    pub fn field(&self) -> Option<&'static str> {
        match self {
            Self::Spec { field, .. } | Self::File { field, .. } => Some(field),
            _ => None,
        }
    }
}

/// An error about `field`.
pub(crate) fn spec_error(field: &'static str, message: impl std::fmt::Display) -> RunError {
    RunError::Spec {
        field,
        message: message.to_string(),
    }
}

/// Checks that `v` is in `lo..=hi`, else a spec error naming `field` and the range.
pub(crate) fn in_range<T>(field: &'static str, v: T, lo: T, hi: T) -> Result<T, RunError>
where
    T: PartialOrd + std::fmt::Display + Copy,
{
    if v >= lo && v <= hi {
        Ok(v)
    } else {
        Err(spec_error(
            field,
            format!("{v} is out of range: expected {lo}..={hi}"),
        ))
    }
}

/// The worker threads a run with `threads` (0: one per core, as the Monte Carlo pools
/// size themselves) starts.
pub fn worker_threads(threads: usize) -> usize {
    match threads {
        0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
        n => n,
    }
}

/// The most worker threads a run may ask for.
pub const MAX_THREADS: usize = 256;
