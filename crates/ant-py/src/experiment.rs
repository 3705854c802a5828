//! The paper's experiments by name (`antcov.experiment`), returning the typed report as
//! a dict of its JSON shape — the same as `antcov experiment NAME` writes to NAME.json —
//! and in blocks of trials run apart whose outcomes the engine assembles into that
//! report (`antcov.distributed.experiment`).

use ant_sim::experiments::{self as exp, Context, EXPERIMENTS, blocks, calibration, trial_source};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};

use crate::convert::in_range;
use crate::convert::to_py;
use crate::errors::value_error;
use crate::interrupt::interruptible;
use crate::world::settings;

/// The experiment called `name`, or a ValueError listing the valid names.
fn find(name: &str) -> PyResult<&'static exp::Spec> {
    exp::find(name).ok_or_else(|| {
        value_error(
            "name",
            format!(
                "unknown experiment {name:?}: expected one of {}",
                exp::names()
            ),
        )
    })
}

/// The arguments every form of an experiment run takes, checked.
struct RunArgs {
    trials: Option<u64>,
    seed: u64,
    threads: usize,
    quick: bool,
    settings: Vec<ant_sim::world::Setting>,
}

impl RunArgs {
    /// The arguments for experiment `spec`; settings are refused by one that loads no
    /// world, where they would change nothing.
    fn new(
        spec: &exp::Spec,
        trials: Option<i128>,
        seed: i128,
        quick: bool,
        threads: i128,
        set: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        Ok(Self {
            trials: trials
                .map(|t| in_range("trials", t, 1, i128::from(u32::MAX)))
                .transpose()?,
            seed: in_range("seed", seed, 0, i128::from(u64::MAX))?,
            threads: in_range("threads", threads, 0, 4096)? as usize,
            quick,
            settings: {
                let settings = settings(set)?;
                spec.check_settings(&settings)
                    .map_err(|e| value_error("set", e))?;
                settings
            },
        })
    }

    /// Runs `body` with the context these arguments give, without the GIL; Ctrl-C raises
    /// KeyboardInterrupt, and an engine error becomes the Python exception it maps to.
    fn run<T: Send>(
        &self,
        py: Python<'_>,
        body: impl FnOnce(&Context) -> Result<T, exp::ExperimentError> + Send,
    ) -> PyResult<T> {
        let out = interruptible(py, |stop| {
            let ctx = Context {
                trials: self.trials,
                seed: self.seed,
                threads: self.threads,
                quick: self.quick,
                settings: &self.settings,
                ..Context::new(self.seed, stop)
            };
            body(&ctx)
        })?;
        out.map_err(|e| match e {
            exp::ExperimentError::World(w) => crate::errors::Error::from(w).0,
            exp::ExperimentError::Invalid(i) => {
                pyo3::exceptions::PyValueError::new_err(i.to_string())
            }
            exp::ExperimentError::Blocks(b) => value_error("blocks", b),
            other => crate::errors::SimError::new_err(other.to_string()),
        })
    }
}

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
    let spec = find(name)?;
    let args = RunArgs::new(spec, trials, seed, quick, threads, set)?;
    let report = args.run(py, |ctx| (spec.run)(ctx))?;
    to_py(py, &report)
}

/// Runs the trials `first .. first + count` of every part of experiment `name` (the
/// other arguments as for `experiment`) and returns `(block, needed)`: the block's
/// outcomes as bytes for `assemble_experiment`, and how many trial indices the run's
/// blocks must cover (the most trials any part plans).
#[pyfunction]
#[pyo3(signature = (name, first, count, trials = None, seed = 1, quick = false, threads = 1, set = None))]
#[allow(clippy::too_many_arguments)]
pub fn experiment_block<'py>(
    py: Python<'py>,
    name: &str,
    first: i128,
    count: i128,
    trials: Option<i128>,
    seed: i128,
    quick: bool,
    threads: i128,
    set: Option<&Bound<'py, PyAny>>,
) -> PyResult<(Bound<'py, PyBytes>, u64)> {
    let spec = find(name)?;
    let first = in_range("first", first, 0, i128::from(u64::MAX))?;
    let count = in_range("count", count, 1, i128::from(u64::MAX))?;
    let args = RunArgs::new(spec, trials, seed, quick, threads, set)?;
    let block = args.run(py, |ctx| blocks::run_block(spec, ctx, first, count))?;
    let bytes = block.to_bytes().map_err(|e| value_error("blocks", e))?;
    Ok((PyBytes::new(py, &bytes), block.trials_needed()))
}

/// The report of experiment `name` (the other arguments as for `experiment`) made by
/// the engine from `blocks` (of `experiment_block`, together covering every trial)
/// without simulating: the report `experiment` gives for the same arguments.
#[pyfunction]
#[pyo3(signature = (name, blocks, trials = None, seed = 1, quick = false, threads = 0, set = None))]
#[allow(clippy::too_many_arguments)]
pub fn assemble_experiment<'py>(
    py: Python<'py>,
    name: &str,
    blocks: Vec<Bound<'py, PyBytes>>,
    trials: Option<i128>,
    seed: i128,
    quick: bool,
    threads: i128,
    set: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let spec = find(name)?;
    let args = RunArgs::new(spec, trials, seed, quick, threads, set)?;
    let parsed = blocks
        .iter()
        .map(|b| trial_source::Block::from_bytes(b.as_bytes()))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| value_error("blocks", e))?;
    let report = args.run(py, |ctx| blocks::assemble(spec, ctx, parsed))?;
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
