//! What can go wrong running an experiment.

use ant_core::CoreError;
use thiserror::Error;

use crate::monte_carlo::MonteCarloError;
use crate::sim::SimError;
use crate::world::WorldError;

/// Everything that can go wrong running an experiment.
#[derive(Debug, Error)]
pub enum ExperimentError {
    /// The caller's parameters (trials, `--set` settings) describe a run that the
    /// simulator refuses; found before any trial starts. A usage error: `antcov` exits
    /// with 2.
    #[error(transparent)]
    Invalid(InvalidRun),
    /// A world the experiment loads or builds is invalid (a `--set` setting out of range).
    #[error(transparent)]
    World(#[from] WorldError),
    /// A physics run failed once started.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// A grid or another core model refused its parameters once started.
    #[error(transparent)]
    Core(#[from] CoreError),
    /// The Monte Carlo runner could not start (no trials, no worker threads).
    #[error(transparent)]
    MonteCarlo(#[from] MonteCarloError),
    /// Blocks of trials run apart that cannot make this experiment's report.
    #[error(transparent)]
    Blocks(#[from] super::trial_source::BlockError),
    /// An experiment whose name is missing from [`super::EXPERIMENTS`].
    #[error("experiment {0} is missing from the table")]
    Unlisted(String),
}

/// A run refused before any trial started, by the model that refused it.
#[derive(Debug, Error)]
pub enum InvalidRun {
    /// The physics simulation of a world.
    #[error(transparent)]
    Physics(SimError),
    /// A grid model.
    #[error(transparent)]
    Grid(CoreError),
    /// A command the experiment gives its simulation.
    #[error(transparent)]
    Command(crate::command::CommandError),
    /// Settings given to an experiment that loads no world ([`super::Spec::loads_worlds`]).
    #[error(
        "{setting}: experiment {experiment} runs the grid model and loads no world, so a \
         setting would change nothing in it (settings change the worlds of the physics \
         experiments)"
    )]
    NoWorld {
        /// The experiment's name.
        experiment: &'static str,
        /// The first setting given, as typed.
        setting: String,
    },
}
