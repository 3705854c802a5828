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

use crate::cli::{Cli, Command};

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
