//! `antcov`: run trail-laying ant robots on grids and in physics, reproduce the paper's
//! experiments, check world files.
//!
//! This file is the one place that turns an outcome into an exit code:
//! 0 success, 1 runtime error (a file that cannot be read or is malformed, a run that
//! failed), 2 usage error (a flag or parameter outside its valid range; clap's own
//! parse errors exit 2 as well), 3 when a claim failed or was not decided under `experiment --check`,
//! 130 after Ctrl-C or SIGTERM stopped an experiment or a
//! simulation (what had finished is written). A closed stdout (`antcov grid --json |
//! head`) is not an error, and a closed stderr does not change the exit code.

// Shipped code reports bad input as an error, never a panic; unit tests may unwrap.
#![cfg_attr(not(test), deny(clippy::unwrap_used, clippy::expect_used))]

mod budget;
mod cli;
mod commands;
mod error;
mod experiments;
mod output_file;
mod progress;
mod serve;
mod signals;

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let cli = cli::Cli::parse();
    match commands::run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            if error::is_broken_pipe(&e) {
                return ExitCode::SUCCESS;
            }
            error::warn(format_args!("antcov: {}", error::one_line(&e)));
            ExitCode::from(error::exit_code(&e))
        }
    }
}
