//! MCAP logs from Python: `antcov.info` and `antcov.replay` over the same library the
//! `antcov` command uses, and the options of a log a run writes.

use std::path::{Path, PathBuf};

use ant_log::LogOptions;
use ant_log::writer::{FileLog, LogFile};
use ant_sim::scenario::Scenario;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::to_py;
use crate::errors::Error;

/// The summary `antcov info LOG --json` prints, as a dict.
#[pyfunction]
pub fn info<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyAny>> {
    let summary = py.detach(|| -> Result<_, ant_log::LogError> {
        let bytes = ant_log::reader::read_file(&path)?;
        ant_log::info::summarize(&path.display().to_string(), &bytes)
    });
    to_py(py, &summary.map_err(Error::from)?)
}

/// Rebuilds the run of the log `path` from what it embeds, like `antcov replay`: with
/// `verify`, raises `ReplayMismatch` naming the first difference; with `log`, writes the
/// rebuilt log there (refusing an existing file unless `force`). Returns the log's kind
/// (`"physics"` or `"grid"`), its messages and its last step (or round), and whether it
/// was verified.
#[pyfunction]
#[pyo3(signature = (path, verify = true, log = None, force = false))]
pub fn replay<'py>(
    py: Python<'py>,
    path: PathBuf,
    verify: bool,
    log: Option<PathBuf>,
    force: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let replayed = py
        .detach(|| -> Result<_, ant_log::LogError> {
            let bytes = ant_log::reader::read_file(&path)?;
            let out = log
                .as_deref()
                .map(|p| LogFile::create(p, force))
                .transpose()?;
            let replayed = ant_log::replay::replay(&bytes, verify)?;
            if let Some((file, mut writer)) = out {
                std::io::Write::write_all(&mut writer, &replayed.rebuilt)?;
                file.commit(writer)?;
            }
            Ok(replayed)
        })
        .map_err(Error::from)?;
    let d = PyDict::new(py);
    d.set_item("kind", replayed.kind)?;
    d.set_item("messages", replayed.messages)?;
    d.set_item("steps", replayed.steps)?;
    d.set_item("verified", verify)?;
    Ok(d)
}

/// The log options of `topics` (names as `--log-topics` takes them; None = every topic)
/// at the default rates.
pub(crate) fn options(topics: Option<Vec<String>>, dt: f64) -> PyResult<LogOptions> {
    let topics = topics.unwrap_or_default();
    Ok(LogOptions::from_flags(&topics, &[], dt).map_err(Error::from)?)
}

/// A log of `scenario`'s run started at `path`.
pub(crate) fn create(
    path: &Path,
    force: bool,
    scenario: &Scenario,
    topics: Option<Vec<String>>,
) -> PyResult<FileLog> {
    let options = options(topics, scenario.world().spec().run.dt)?;
    Ok(FileLog::create(path, force, scenario, &options).map_err(Error::from)?)
}
