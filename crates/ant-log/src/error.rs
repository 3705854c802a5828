//! [`LogError`]: what can go wrong writing, reading or replaying a log.

use std::path::PathBuf;

/// An error of this crate. [`LogError::Invalid`] is the caller's mistake (a topic, a rate
/// or an output path it asked for); the rest are failures of the file or the run.
#[derive(Debug, thiserror::Error)]
pub enum LogError {
    /// An option the caller gave is outside its range, or an output it named cannot be used.
    #[error("{0}")]
    Invalid(String),
    /// The bytes are not an antcov log, or a record in it is malformed.
    #[error("{0}")]
    Format(String),
    /// A replay does not reproduce the log.
    #[error("{0}")]
    Differs(String),
    /// A file could not be read, written or renamed.
    #[error("{}: {what}: {source}", path.display())]
    File {
        /// The file.
        path: PathBuf,
        /// What was being done.
        what: &'static str,
        /// The cause.
        source: std::io::Error,
    },
    /// The MCAP layer failed (writing, or reading a record).
    #[error("MCAP: {0}")]
    Mcap(String),
    /// Foxglove's SDK refused a channel, a schema or a write (a failed write is said
    /// once, with what the system said: `cannot write: File too large (os error 27)`).
    #[error("log: {0}")]
    Foxglove(String),
    /// A replayed run could not be rebuilt or stepped.
    #[error(transparent)]
    Sim(#[from] ant_sim::sim::SimError),
    /// A logged run could not be replayed.
    #[error(transparent)]
    Replay(#[from] ant_sim::sim::ReplayError),
    /// The embedded scenario could not be written or read.
    #[error(transparent)]
    Scenario(#[from] ant_sim::scenario::ScenarioError),
    /// A grid run could not be built or stepped.
    #[error(transparent)]
    Grid(#[from] ant_core::CoreError),
    /// A message or record could not be encoded or decoded as JSON.
    #[error("JSON: {0}")]
    Json(#[from] serde_json::Error),
    /// Writing into memory or a stream failed.
    #[error("write: {0}")]
    Io(#[from] std::io::Error),
}

impl From<mcap::McapError> for LogError {
    fn from(e: mcap::McapError) -> Self {
        Self::Mcap(e.to_string())
    }
}

impl From<foxglove::FoxgloveError> for LogError {
    fn from(e: foxglove::FoxgloveError) -> Self {
        // The SDK wraps the system's error in several layers that each repeat it.
        let mut cause: Option<&(dyn std::error::Error + 'static)> = Some(&e);
        while let Some(c) = cause {
            if let Some(io) = c.downcast_ref::<std::io::Error>() {
                return Self::Foxglove(format!("cannot write: {}", innermost_io(io)));
            }
            cause = c.source();
        }
        Self::Foxglove(e.to_string())
    }
}

/// The system's own error under any io::Error wrapping another.
fn innermost_io(io: &std::io::Error) -> &std::io::Error {
    match io
        .get_ref()
        .and_then(|inner| inner.downcast_ref::<std::io::Error>())
    {
        Some(inner) => innermost_io(inner),
        None => io,
    }
}

impl LogError {
    /// A [`LogError::File`] for `path`.
    pub fn file(path: impl Into<PathBuf>, what: &'static str, source: std::io::Error) -> Self {
        Self::File {
            path: path.into(),
            what,
            source,
        }
    }
}

/// This crate's result.
pub type Result<T, E = LogError> = std::result::Result<T, E>;
