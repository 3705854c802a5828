//! How errors reach the user: one line on stderr, and an exit code that tells a usage
//! mistake (2) and a failed claim under `experiment --check` (3) from a failure (1).

use std::fmt;

use ant_log::LogError;
use ant_sim::experiments::ExperimentError;
use ant_sim::world::WorldError;

/// A mistake in how antcov was called: a flag value or a parameter outside its range.
/// Wrapping an error in it makes `main` exit with 2 instead of 1.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct Usage(pub String);

/// A run stopped by Ctrl-C after writing what it had finished. `main` exits with 130,
/// the shell's code for a process ended by SIGINT.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct Interrupted(pub String);

/// A claim's check failed, or a complete run could not decide it, under `antcov
/// experiment --check`; everything was written.
/// `main` exits with 3, so that a pipeline can tell it from a run that failed (1).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct ClaimsFailed(pub String);

/// `Err(Usage(..))` from anything printable.
pub fn usage<T>(message: impl fmt::Display) -> anyhow::Result<T> {
    Err(Usage(message.to_string()).into())
}

/// The exit code for `e`: 130 if interrupted, 2 if any cause is a usage error (ours, a log
/// option or output refused, an experiment refusing the run its parameters describe, or a `--set` setting that does
/// not fit the world, like the flags it mirrors), 3 if a claim failed under
/// `experiment --check`, 1 otherwise.
pub fn exit_code(e: &anyhow::Error) -> u8 {
    let setting = |w: &WorldError| matches!(w, WorldError::Setting { .. });
    let refused = |c: &(dyn std::error::Error + 'static)| {
        c.downcast_ref::<WorldError>().is_some_and(setting)
            || matches!(c.downcast_ref::<LogError>(), Some(LogError::Invalid(_)))
            || match c.downcast_ref::<ExperimentError>() {
                Some(ExperimentError::Invalid(_)) => true,
                Some(ExperimentError::World(w)) => setting(w),
                _ => false,
            }
    };
    if e.chain().any(|c| c.is::<Interrupted>()) {
        130
    } else if e.chain().any(|c| c.is::<Usage>() || refused(c)) {
        2
    } else if e.chain().any(|c| c.is::<ClaimsFailed>()) {
        3
    } else {
        1
    }
}

/// The error and its causes on one line, outermost first.
pub fn one_line(e: &anyhow::Error) -> String {
    e.chain()
        .map(|c| c.to_string())
        .collect::<Vec<_>>()
        .join(": ")
}

/// Prints `message` and a newline on stderr, ignoring errors: a closed or full stderr
/// must not turn into a panic (`eprintln!` panics) nor change the exit code.
pub fn warn(message: impl fmt::Display) {
    use std::io::Write as _;
    let _ = writeln!(std::io::stderr().lock(), "{message}");
}

/// A write to stdout that failed, named as such; the `io::Error` around it keeps the
/// kind, so that a closed pipe is still told from a full disk.
#[derive(Debug, thiserror::Error)]
#[error("cannot write to stdout: {0}")]
pub struct StdoutFailed(pub std::io::Error);

/// Standard output for results: its write errors say it was stdout that failed.
#[derive(Debug)]
pub struct Stdout(std::io::StdoutLock<'static>);

/// Locks standard output for results (see [`Stdout`]).
pub fn stdout() -> Stdout {
    Stdout(std::io::stdout().lock())
}

fn stdout_failed(e: std::io::Error) -> std::io::Error {
    std::io::Error::new(e.kind(), StdoutFailed(e))
}

impl std::io::Write for Stdout {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0.write(buf).map_err(stdout_failed)
    }

    fn write_all(&mut self, buf: &[u8]) -> std::io::Result<()> {
        self.0.write_all(buf).map_err(stdout_failed)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.0.flush().map_err(stdout_failed)
    }
}
