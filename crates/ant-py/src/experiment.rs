//! The paper's experiments by name (`antcov.experiment`), returning the typed report as
//! a dict of its JSON shape — the same as `antcov experiment NAME` writes to NAME.json.

use ant_sim::experiments::{self as exp, Context, EXPERIMENTS};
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
