//! The paper's experiments by name (`antcov.experiment`), returning the typed report as
//! a dict of its JSON shape — the same as `antcov experiment NAME` writes to NAME.json.

use ant_sim::experiments::{self as exp, Context, EXPERIMENTS, calibration};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::in_range;
use crate::convert::to_py;
use crate::errors::value_error;
use crate::interrupt::interruptible;
use crate::world::settings;

/// Runs experiment `name` (see `experiments()`) and returns its report as a dict.
/// `trials` per part (default: the experiment's own), master `seed`, `quick` for the
/// small version, `threads` (0 = one per core; results do not depend on it), `set` to
/// change a field of every world it loads. Ctrl-C raises KeyboardInterrupt.
#[pyfunction]
#[pyo3(signature = (name, trials = None, seed = 1, quick = false, threads = 0, set = None))]
pub fn experiment<'py>(
    py: Python<'py>,
    name: &str,
    trials: Option<i128>,
    seed: i128,
    quick: bool,
    threads: i128,
    set: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let spec = exp::find(name).ok_or_else(|| {
        value_error(
            "name",
            format!(
                "unknown experiment {name:?}: expected one of {}",
                exp::names()
            ),
        )
    })?;
    let trials = trials
        .map(|t| in_range("trials", t, 1, i128::from(u32::MAX)))
        .transpose()?;
    let seed = in_range("seed", seed, 0, i128::from(u64::MAX))?;
    let threads = in_range("threads", threads, 0, 4096)? as usize;
    let settings = settings(set)?;
    let report = interruptible(py, |stop| {
        let ctx = Context {
            trials,
            seed,
            threads,
            quick,
            settings: &settings,
            ..Context::new(seed, stop)
        };
        (spec.run)(&ctx)
    })?;
    let report = report.map_err(|e| match e {
        exp::ExperimentError::World(w) => crate::errors::Error::from(w).0,
        exp::ExperimentError::Invalid(i) => pyo3::exceptions::PyValueError::new_err(i.to_string()),
        other => crate::errors::SimError::new_err(other.to_string()),
    })?;
    to_py(py, &report)
}

/// Fits modified node counting's k to the saturation report at `path` (the
/// `saturation.json` of `antcov experiment saturation`), `trials` grid trials per k;
/// returns what `antcov calibrate --json` prints.
#[pyfunction]
#[pyo3(signature = (path, trials = calibration::DEFAULT_TRIALS as i128, seed = 1, threads = 0))]
pub fn calibrate<'py>(
    py: Python<'py>,
    path: std::path::PathBuf,
    trials: i128,
    seed: i128,
    threads: i128,
) -> PyResult<Bound<'py, PyAny>> {
    let trials = in_range("trials", trials, 2, i128::from(u64::MAX))?;
    let seed = in_range("seed", seed, 0, i128::from(u64::MAX))?;
    let threads = in_range("threads", threads, 0, ant_sim::runs::MAX_THREADS as i128)? as usize;
    let report =
        ant_sim::experiments::report::Report::read(&path).map_err(|e| value_error("path", e))?;
    let from = path.display().to_string();
    let fit = interruptible(py, |stop| {
        let ctx = Context {
            trials: Some(trials),
            threads,
            ..Context::new(seed, stop)
        };
        calibration::fit(&report, &from, &ctx, trials, &|_, _| {})
    })?;
    let fit = fit.map_err(|e| match e {
        calibration::CalibrationError::Report(m) => value_error("path", format!("{from}: {m}")),
        calibration::CalibrationError::Run(e) => crate::errors::SimError::new_err(e.to_string()),
    })?;
    to_py(py, &fit)
}

/// Every experiment: name, where the claim is in the paper, the claim, what is checked.
#[pyfunction]
pub fn experiments<'py>(py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
    EXPERIMENTS
        .iter()
        .map(|s| {
            let d = PyDict::new(py);
            d.set_item("name", s.name)?;
            d.set_item("source", s.source)?;
            d.set_item("claim", s.claim)?;
            d.set_item("checks", s.checks)?;
            Ok(d)
        })
        .collect()
}
