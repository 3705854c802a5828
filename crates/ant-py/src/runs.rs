//! `antcov.grid` and `antcov.sim`: the keywords become the library's run spec, the
//! library runs it, and its report comes back as the dict `--json` prints, with the
//! per-trial cover times as numpy arrays.

use std::path::PathBuf;
use std::sync::Mutex;
use std::sync::atomic::AtomicBool;

use ant_core::grid_sim::GridOutcome;
use ant_core::rules::DEFAULT_K;
use ant_log::writer::FileLog;
use ant_sim::runs::grid::{self as grid_run, GridSpec};
use ant_sim::runs::sim::{self as sim_run, SimSpec, TrialHooks};
use ant_sim::sim::{Simulation, TrialOutcome};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::convert::{from_py, in_range, to_py};
use crate::errors::{Error, value_error};
use crate::interrupt::interruptible;
use crate::world::{controller_kind, settings, trail_sharing, world_arg};

/// Cover times as a `(trials, coverages)` float64 array, NaN where a trial did not
/// complete a coverage.
fn cover_array<'py, V: AsRef<[f64]>>(
    py: Python<'py>,
    rows: &[V],
    coverages: usize,
) -> Bound<'py, numpy::PyArray2<f64>> {
    let mut a = Array2::from_elem((rows.len(), coverages), f64::NAN);
    for (i, r) in rows.iter().enumerate() {
        for (j, &t) in r.as_ref().iter().take(coverages).enumerate() {
            a[(i, j)] = t;
        }
    }
    a.into_pyarray(py)
}

/// The dict `antcov.grid` and `antcov.sim` hand to their result classes: the report,
/// the spec it ran and the trials' outcomes (as JSON, so that blocks of a run made in
/// other processes can be merged by [`merge`]).
fn result<'py>(
    py: Python<'py>,
    report: &impl serde::Serialize,
    spec: &impl serde::Serialize,
    outcomes: &impl serde::Serialize,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("report", to_py(py, report)?)?;
    d.set_item("spec", to_py(py, spec)?)?;
    let json = serde_json::to_string(outcomes).map_err(|e| value_error("outcomes", e))?;
    d.set_item("outcomes", json)?;
    Ok(d)
}

/// Runs trials of an ant coverage rule on a grid (the Python side of `antcov grid`).
#[pyfunction]
#[pyo3(signature = (
    rule = grid_run::DEFAULT_RULE, size = (grid_run::DEFAULT_SIZE[0] as i128, grid_run::DEFAULT_SIZE[1] as i128),
    world = None, robots = 1, markings = "shared", connectivity = 4, start = grid_run::DEFAULT_START,
    k = DEFAULT_K as i128, coverages = grid_run::DEFAULT_COVERAGES as i128,
    max_steps = grid_run::DEFAULT_MAX_STEPS as i128, trials = grid_run::DEFAULT_TRIALS as i128,
    seed = grid_run::DEFAULT_SEED as i128, threads = 0, first_trial = 0
))]
#[allow(clippy::too_many_arguments)]
pub fn grid<'py>(
    py: Python<'py>,
    rule: &str,
    size: (i128, i128),
    world: Option<PathBuf>,
    robots: i128,
    markings: &str,
    connectivity: i128,
    start: &str,
    k: i128,
    coverages: i128,
    max_steps: i128,
    trials: i128,
    seed: i128,
    threads: i128,
    first_trial: i128,
) -> PyResult<Bound<'py, PyDict>> {
    let side = |v| in_range("size", v, 1, usize::MAX as i128).map(|v| v as usize);
    let spec = GridSpec {
        rule: rule.into(),
        k: in_range("k", k, 1, i128::from(u32::MAX))? as u32,
        size: [side(size.0)?, side(size.1)?],
        world,
        robots: in_range("robots", robots, 1, i128::from(u32::MAX))? as usize,
        markings: markings.into(),
        connectivity: in_range("connectivity", connectivity, 0, 255)? as u8,
        start: start.into(),
        coverages: in_range("coverages", coverages, 1, grid_run::MAX_COVERAGES as i128)? as usize,
        max_steps: in_range("max_steps", max_steps, 1, i128::from(u64::MAX))?,
        trials: in_range("trials", trials, 1, i128::from(u64::MAX))?,
        seed: in_range("seed", seed, 0, i128::from(u64::MAX))?,
        first_trial: in_range("first_trial", first_trial, 0, i128::from(u64::MAX))?,
        threads: in_range("threads", threads, 0, ant_sim::runs::MAX_THREADS as i128)? as usize,
    };
    let prepared = spec.prepare().map_err(Error::from)?;
    let run = interruptible(py, |stop: &AtomicBool| prepared.run(Some(stop), &|| {}))?
        .map_err(Error::from)?;
    grid_result(py, &run.report, &spec, &run.outcomes)
}

/// A grid run's result dict: the report, the spec, the outcomes and the cover times.
fn grid_result<'py>(
    py: Python<'py>,
    report: &grid_run::GridReport,
    spec: &GridSpec,
    outcomes: &[GridOutcome],
) -> PyResult<Bound<'py, PyDict>> {
    let d = result(py, report, spec, &outcomes)?;
    let rows: Vec<&[f64]> = outcomes.iter().map(|o| o.cover_times.as_slice()).collect();
    d.set_item("cover_times", cover_array(py, &rows, spec.coverages))?;
    Ok(d)
}

/// The first trial's log, as `antcov sim --log` writes it.
struct FirstLog {
    log: Mutex<Option<FileLog>>,
    error: Mutex<Option<ant_log::LogError>>,
}

impl TrialHooks for FirstLog {
    type Recorder = Option<FileLog>;

    fn begin(&self, index: u64) -> Option<FileLog> {
        (index == 0)
            .then(|| self.log.lock().ok().and_then(|mut l| l.take()))
            .flatten()
    }

    fn end(&self, _: u64, log: Option<FileLog>, sim: &mut Simulation, outcome: &TrialOutcome) {
        if let Some(log) = log {
            let reason = ant_log::writer::end_reason(outcome.stop);
            if let (Err(e), Ok(mut slot)) = (log.finish(sim, &reason), self.error.lock()) {
                *slot = Some(e);
            }
        }
    }
}

/// Runs trials of the simulated robots in a world (the Python side of `antcov sim`).
#[pyfunction]
#[pyo3(signature = (
    world, robots = None, controller = None, trails = None, coverages = None,
    duration = None, sample_every = sim_run::DEFAULT_SAMPLE_EVERY, set = None,
    trials = sim_run::DEFAULT_TRIALS as i128, seed = None, threads = 0, first_trial = 0,
    log = None, force = false, log_topics = None
))]
#[allow(clippy::too_many_arguments)]
pub fn sim<'py>(
    py: Python<'py>,
    world: &Bound<'py, PyAny>,
    robots: Option<i128>,
    controller: Option<&str>,
    trails: Option<&str>,
    coverages: Option<i128>,
    duration: Option<f64>,
    sample_every: f64,
    set: Option<&Bound<'py, PyAny>>,
    trials: i128,
    seed: Option<i128>,
    threads: i128,
    first_trial: i128,
    log: Option<PathBuf>,
    force: bool,
    log_topics: Option<Vec<String>>,
) -> PyResult<Bound<'py, PyDict>> {
    let loaded = world_arg(world, set)?;
    let spec = SimSpec {
        world: world.extract::<PathBuf>().map_or_else(
            |_| loaded.origin().to_string(),
            |p| p.to_string_lossy().into_owned(),
        ),
        set: settings(set.filter(|s| !s.is_none()))?,
        robots: robots
            .map(|n| in_range("robots", n, 1, i128::from(u32::MAX)).map(|n| n as u32))
            .transpose()?,
        controller: controller.map(controller_kind).transpose()?,
        trails: trails.map(trail_sharing).transpose()?,
        coverages: coverages
            .map(|c| {
                in_range("coverages", c, 1, sim_run::MAX_COVERAGES as i128).map(|c| c as usize)
            })
            .transpose()?,
        duration,
        sample_every,
        trials: in_range("trials", trials, 1, i128::from(u64::MAX))?,
        seed: seed
            .map(|s| in_range("seed", s, 0, i128::from(u64::MAX)))
            .transpose()?,
        first_trial: in_range("first_trial", first_trial, 0, i128::from(u64::MAX))?,
        threads: in_range("threads", threads, 0, ant_sim::runs::MAX_THREADS as i128)? as usize,
    };
    let prepared = spec.prepare_with(loaded).map_err(Error::from)?;
    let hooks = FirstLog {
        log: Mutex::new(
            log.as_deref()
                .map(|path| crate::logs::create(path, force, &prepared.scenario, log_topics))
                .transpose()?,
        ),
        error: Mutex::new(None),
    };
    let run = interruptible(py, |stop: &AtomicBool| prepared.run(Some(stop), &hooks))?
        .map_err(Error::from)?;
    if let Some(e) = hooks.error.into_inner().ok().flatten() {
        return Err(Error::from(e).into());
    }
    if run.report.incomplete.is_some() {
        return Err(pyo3::exceptions::PyKeyboardInterrupt::new_err(
            "interrupted",
        ));
    }
    sim_result(py, &run.report, &spec, &run.finished)
}

/// A physics run's result dict: the report, the spec, the outcomes, and per trial its
/// cover times, covered-fraction samples and why it stopped.
fn sim_result<'py>(
    py: Python<'py>,
    report: &sim_run::SimReport,
    spec: &SimSpec,
    finished: &[(u64, TrialOutcome)],
) -> PyResult<Bound<'py, PyDict>> {
    let d = result(py, report, spec, &finished)?;
    let rows: Vec<&[f64]> = finished
        .iter()
        .map(|(_, o)| o.cover_times.as_slice())
        .collect();
    d.set_item(
        "cover_times",
        cover_array(py, &rows, report.coverages.len()),
    )?;
    let fractions = PyList::empty(py);
    for (_, o) in finished {
        fractions.append(PyArray1::from_slice(py, &o.fraction))?;
    }
    d.set_item("covered_fraction", fractions)?;
    let stops = finished
        .iter()
        .map(|(_, o)| to_py(py, &o.stop))
        .collect::<PyResult<Vec<_>>>()?;
    d.set_item("stop", stops)?;
    Ok(d)
}

/// The result of blocks of one run made apart (trials `first_trial ..` of each, in
/// order, together the trials `0 .. n` of `spec`): the outcomes joined and the report
/// made once, as one run of them all would have made it (outside `timing`).
#[pyfunction]
#[pyo3(signature = (kind, spec, outcomes, wall_seconds = 0.0))]
pub fn merge<'py>(
    py: Python<'py>,
    kind: &str,
    spec: &Bound<'py, PyAny>,
    outcomes: Vec<String>,
    wall_seconds: f64,
) -> PyResult<Bound<'py, PyDict>> {
    match kind {
        "grid" => {
            let mut all: Vec<GridOutcome> = Vec::new();
            for o in &outcomes {
                all.extend(parse::<Vec<GridOutcome>>(o)?);
            }
            let spec = GridSpec {
                first_trial: 0,
                trials: all.len() as u64,
                ..from_py(spec, "spec")?
            };
            let report = spec
                .prepare()
                .map_err(Error::from)?
                .report(&all, wall_seconds);
            grid_result(py, &report, &spec, &all)
        }
        "sim" => {
            let mut all: Vec<(u64, TrialOutcome)> = Vec::new();
            for o in &outcomes {
                all.extend(parse::<Vec<(u64, TrialOutcome)>>(o)?);
            }
            let spec = SimSpec {
                first_trial: 0,
                trials: all.len() as u64,
                ..from_py(spec, "spec")?
            };
            let prepared = spec.prepare().map_err(Error::from)?;
            let report = prepared
                .report(&all, None, wall_seconds)
                .map_err(Error::from)?;
            sim_result(py, &report, &spec, &all)
        }
        k => Err(value_error(
            "kind",
            format!("{k:?}: expected \"grid\" or \"sim\""),
        )),
    }
}

/// Every input of a `"grid"` or `"sim"` run with its default, as the engine's spec has it.
#[pyfunction]
pub fn defaults<'py>(py: Python<'py>, kind: &str) -> PyResult<Bound<'py, PyAny>> {
    match kind {
        "grid" => to_py(py, &GridSpec::default()),
        "sim" => to_py(py, &SimSpec::default()),
        k => Err(value_error(
            "kind",
            format!("{k:?}: expected \"grid\" or \"sim\""),
        )),
    }
}

/// Outcomes from their JSON.
fn parse<T: serde::de::DeserializeOwned>(json: &str) -> PyResult<T> {
    serde_json::from_str(json).map_err(|e| value_error("outcomes", e))
}

/// The per-coverage summary (as `--json` prints it) of a `(trials, coverages)` array of
/// cover times, NaN where a trial did not complete a coverage.
#[pyfunction]
#[pyo3(signature = (cover_times, coverages = None))]
pub fn summarize<'py>(
    py: Python<'py>,
    cover_times: PyReadonlyArray2<'py, f64>,
    coverages: Option<i128>,
) -> PyResult<Bound<'py, PyAny>> {
    let a = cover_times.as_array();
    let width = match coverages {
        Some(c) => in_range("coverages", c, 1, 1_000_000)? as usize,
        None => a.ncols().max(1),
    };
    let rows: Vec<Vec<f64>> = a
        .rows()
        .into_iter()
        .map(|r| r.iter().copied().take_while(|t| !t.is_nan()).collect())
        .collect();
    to_py(py, &ant_sim::monte_carlo::summarize_coverages(&rows, width))
}
