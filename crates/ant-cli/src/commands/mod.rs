//! One module per subcommand, each with a `run(args)`.

pub mod calibrate;
pub mod check;
mod coverage_table;
pub mod experiment;
pub mod grid;
pub mod info;
pub mod replay;
pub mod sim;
mod trace;

use ant_sim::runs::RunError;

use crate::cli::{Cli, Command};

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

/// Runs the command the user chose.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Grid(args) => grid::run(args),
        Command::Sim(args) => sim::run(args),
        Command::Check(args) => check::run(args),
        Command::Experiment(args) => experiment::run(args),
        Command::Calibrate(args) => calibrate::run(args),
        Command::Info(args) => info::run(args),
        Command::Replay(args) => replay::run(args),
        Command::Serve(args) => crate::serve::run(args),
    }
}
