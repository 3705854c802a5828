//! `antcov`: run trail-laying ant robots on grids and in physics, reproduce the paper's
//! experiments, check world files.
//!
//! This file is the one place that turns an outcome into an exit code:
//! 0 success, 1 runtime error (a file that cannot be read or is malformed, a run that
//! failed), 2 usage error (a flag or parameter outside its valid range; clap's own
//! parse errors exit 2 as well), 3 when a claim failed or was not decided under `experiment --check`,
//! 130 after Ctrl-C or SIGTERM stopped an experiment or a
//! simulation (what had finished is written). Output that cannot be written is a runtime
//! error, a closed stdout (`antcov grid --json | head`) included: the results did not all
//! reach their reader, so the command says so and exits 1 (every file it was asked to
//! write is still written). A closed stderr does not change the exit code.

// Shipped code reports bad input as an error, never a panic; unit tests may unwrap.
#![cfg_attr(not(test), deny(clippy::unwrap_used, clippy::expect_used))]

mod budget;
mod cli;
mod commands;
mod error;
mod experiments;
mod output_file;
mod progress;
mod run_flags;
mod serve;
mod signals;

use std::process::ExitCode;

use clap::Parser as _;

fn main() -> ExitCode {
    let outcome = match cli::Cli::try_parse() {
        Ok(cli) => commands::run(cli).map(|()| ExitCode::SUCCESS),
        Err(e) => parse_failure(&e),
    };
    // What is still buffered goes out now, so that its failure is reported too.
    let outcome = outcome.and_then(|code| {
        std::io::Write::flush(&mut error::stdout())?;
        Ok(code)
    });
    match outcome {
        Ok(code) => code,
        Err(e) => {
            error::warn(format_args!("antcov: {}", error::one_line(&e)));
            ExitCode::from(error::exit_code(&e))
        }
    }
}

/// `--help` and `--version` (printed on stdout, exit 0, or an error if stdout cannot
/// take them) and parse errors (printed on stderr, exit 2) as clap reports them.
fn parse_failure(e: &clap::Error) -> anyhow::Result<ExitCode> {
    use clap::error::ErrorKind;
    match e.kind() {
        ErrorKind::DisplayHelp | ErrorKind::DisplayVersion => {
            e.print()
                .and_then(|()| std::io::Write::flush(&mut std::io::stdout()))
                .map_err(|io| std::io::Error::new(io.kind(), error::StdoutFailed(io)))?;
            Ok(ExitCode::SUCCESS)
        }
        // A parse error goes to stderr, whose failure changes nothing.
        _ => {
            let _ = e.print();
            Ok(ExitCode::from(u8::try_from(e.exit_code()).unwrap_or(2)))
        }
    }
}
