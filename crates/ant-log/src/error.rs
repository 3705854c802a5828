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
    /// Foxglove's SDK refused a channel, a schema or a write.
    #[error("log: {0}")]
    Foxglove(#[from] foxglove::FoxgloveError),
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
