//! The grid and physics Monte Carlo runs, keyword for keyword like `antcov grid` and
//! `antcov sim`, returning cover times as numpy arrays and the per-coverage summary.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};

use ant_core::grid::{Connectivity, Grid, MAX_SIDE};
use ant_core::grid_batch;
use ant_core::grid_sim::{GridConfig, GridSim, Markings, Start};
use ant_core::rng::trial_seed;
use ant_core::rules::{DEFAULT_K, Rule};
use ant_sim::monte_carlo::{self, Plan};
use ant_sim::scenario::Scenario;
use ant_sim::sim::{Simulation, StopReason, Until};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::convert::to_py;
use crate::errors::{Error, value_error};
use crate::interrupt::interruptible;
use crate::world::configured;

/// Grid trials a worker runs between two looks at the stop flag, so that a Ctrl-C waits
/// for about as long as 256 trials on the 15x15 grid (a quarter of a second): one at a
/// time when trials run one by one; when they are batched, a part of 64 to 256 trials,
/// fewer on larger grids, since each part ends with its last trials in fewer lanes.
fn trials_between_stop_checks(config: &GridConfig) -> usize {
    if grid_batch::is_batched(config) {
        (256 * 225 / config.grid.free_cells().max(1)).clamp(64, 256)
    } else {
        1
    }
}

/// Checks that `v` is in `lo..=hi`, else a `ValueError` naming `arg` and the range.
pub(crate) fn in_range(arg: &str, v: i128, lo: i128, hi: i128) -> PyResult<u64> {
    if (lo..=hi).contains(&v) {
        u64::try_from(v).map_err(|e| value_error(arg, e))
    } else {
        Err(value_error(
            arg,
            format!("{v} is out of range: expected {lo}..={hi}"),
        ))
    }
}

/// Cover times as a `(trials, coverages)` float64 array, NaN where a trial did not
/// complete a coverage.
fn cover_array<'py>(
    py: Python<'py>,
    rows: &[Vec<f64>],
    coverages: usize,
) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
    let mut a = Array2::from_elem((rows.len(), coverages), f64::NAN);
    for (i, r) in rows.iter().enumerate() {
        for (j, &t) in r.iter().take(coverages).enumerate() {
            a[(i, j)] = t;
        }
    }
    Ok(a.into_pyarray(py))
}

/// The trials `first .. first + trials` of a plan with master seed `seed`.
fn plan(trials: u64, seed: u64, threads: usize) -> Plan {
    Plan {
        trials,
        seed,
        threads,
    }
}

/// Runs trials of an ant coverage rule on a grid (the Python side of `antcov grid`).
#[pyfunction]
#[pyo3(signature = (
    rule = "modified-node-counting", size = (15, 15), world = None, robots = 1,
    markings = "shared", connectivity = 4, start = "corner", k = DEFAULT_K as i128,
    coverages = 120, max_steps = 50_000_000, trials = 200, seed = 1, threads = 0,
    first_trial = 0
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
    let k = in_range("k", k, 1, i128::from(u32::MAX))? as u32;
    let rule = match rule.parse::<Rule>() {
        Ok(Rule::ModifiedNodeCounting { .. }) => Rule::ModifiedNodeCounting { k },
        Ok(r) => r,
        Err(e) => return Err(value_error("rule", e)),
    };
    let connectivity = match connectivity {
        4 => Connectivity::Four,
        8 => Connectivity::Eight,
        c => return Err(value_error("connectivity", format!("{c}: expected 4 or 8"))),
    };
    let grid = match &world {
        Some(path) => {
            let text = std::fs::read_to_string(path).map_err(|e| {
                value_error("world", format!("cannot read {}: {e}", path.display()))
            })?;
            Grid::from_ascii(&text, connectivity)
                .map_err(|e| value_error("world", format!("{}: {e}", path.display())))?
        }
        None => {
            let side = MAX_SIDE as i128;
            let w = in_range("size", size.0, 1, side)? as usize;
            let h = in_range("size", size.1, 1, side)? as usize;
            Grid::open(w, h, connectivity).map_err(|e| value_error("size", e))?
        }
    };
    let start: Start = start.parse().map_err(|e| value_error("start", e))?;
    let markings_kind = match markings {
        "shared" => Markings::Shared,
        "private" => Markings::Private,
        m => {
            return Err(value_error(
                "markings",
                format!("{m:?}: expected \"shared\" or \"private\""),
            ));
        }
    };
    let config = GridConfig {
        grid,
        rule,
        robots: in_range("robots", robots, 1, i128::from(u32::MAX))? as usize,
        markings: markings_kind,
        start,
        faults: Vec::new(),
    };
    let coverages = in_range("coverages", coverages, 1, 100_000)? as usize;
    let max_steps = in_range("max_steps", max_steps, 1, i128::from(u64::MAX))?;
    let trials = in_range("trials", trials, 1, i128::from(u32::MAX))?;
    let seed = in_range("seed", seed, 0, i128::from(u64::MAX))?;
    let threads = in_range("threads", threads, 0, 4096)? as usize;
    let first = in_range("first_trial", first_trial, 0, i128::from(u32::MAX))?;

    let probe = GridSim::new(&config, trial_seed(seed, first))
        .map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))?;
    let excluded: Vec<[usize; 2]> = probe
        .excluded_cells()
        .iter()
        .map(|&(x, y)| [x, y])
        .collect();
    let coverable = probe.coverage().coverable_count();
    drop(probe);

    // The CLI's path: chunks of trials on the pool, each through the batched runner,
    // looking at the stop flag between parts of a chunk.
    let p = plan(trials, seed, threads);
    let per_part = trials_between_stop_checks(&config);
    let outcomes = interruptible(py, |stop: &AtomicBool| {
        monte_carlo::run_chunks(&p, |chunk| {
            let mut out = Vec::with_capacity(chunk.len());
            for part in chunk.chunks(per_part) {
                if stop.load(Ordering::Relaxed) {
                    return Err(None::<ant_core::CoreError>);
                }
                let seeds = part.iter().map(|t| trial_seed(seed, first + t.index));
                let done = grid_batch::run_trials(&config, seeds, coverages, max_steps, &|| {});
                out.extend(done.map_err(Some)?);
            }
            Ok(out)
        })
    })?
    .map_err(Error::from)?
    .map_err(|e| match e {
        Some(e) => pyo3::exceptions::PyValueError::new_err(e.to_string()),
        // The stop flag is set only when a signal handler raised, and then
        // `interruptible` has returned its exception already.
        None => pyo3::exceptions::PyKeyboardInterrupt::new_err("interrupted"),
    })?;
    let mut rows = Vec::with_capacity(outcomes.len());
    let (mut robot_steps, mut capped) = (0u64, 0usize);
    for o in outcomes {
        robot_steps += o.robot_steps;
        capped += usize::from(o.hit_step_cap);
        rows.push(o.cover_times);
    }
    let d = PyDict::new(py);
    d.set_item("rule", rule.name())?;
    d.set_item(
        "k",
        matches!(rule, Rule::ModifiedNodeCounting { .. }).then_some(k),
    )?;
    d.set_item("seed", seed)?;
    d.set_item("first_trial", first)?;
    d.set_item("trials", trials)?;
    d.set_item("robots", config.robots)?;
    d.set_item("markings", markings)?;
    d.set_item(
        "connectivity",
        if connectivity == Connectivity::Four {
            4
        } else {
            8
        },
    )?;
    let g = PyDict::new(py);
    g.set_item("width", config.grid.width())?;
    g.set_item("height", config.grid.height())?;
    g.set_item("free_cells", config.grid.free_cells())?;
    g.set_item("coverable_cells", coverable)?;
    g.set_item("excluded_cells", excluded)?;
    d.set_item("grid", g)?;
    d.set_item("max_steps", max_steps)?;
    d.set_item(
        "coverages",
        to_py(py, &monte_carlo::summarize_coverages(&rows, coverages))?,
    )?;
    d.set_item("trials_hitting_step_cap", capped)?;
    d.set_item("robot_steps", robot_steps)?;
    d.set_item("cover_times", cover_array(py, &rows, coverages)?)?;
    Ok(d)
}

/// Runs trials of the simulated robots in a world (the Python side of `antcov sim`).
#[pyfunction]
#[pyo3(signature = (
    world, robots = None, controller = None, trails = None, coverages = None,
    duration = None, sample_every = 5.0, set = None, trials = 1, seed = None, threads = 0,
    first_trial = 0, log = None, force = false, log_topics = None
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
    let world = configured(world, set, robots, controller, trails)?;
    let coverages = coverages
        .map(|c| in_range("coverages", c, 1, 1_000_000).map(|c| c as usize))
        .transpose()?;
    let max_time = duration.unwrap_or(world.spec().run.duration);
    if !(max_time.is_finite() && max_time > 0.0) {
        return Err(value_error(
            "duration",
            format!("{max_time} is out of range: expected a positive number of seconds"),
        ));
    }
    if !(sample_every.is_finite() && sample_every > 0.0) {
        return Err(value_error(
            "sample_every",
            format!("{sample_every} is out of range: expected > 0 seconds"),
        ));
    }
    let trials = in_range("trials", trials, 1, i128::from(u32::MAX))?;
    let seed = match seed {
        Some(s) => in_range("seed", s, 0, i128::from(u64::MAX))?,
        None => world.spec().run.seed,
    };
    let threads = in_range("threads", threads, 0, 4096)? as usize;
    let first = in_range("first_trial", first_trial, 0, i128::from(u32::MAX))?;
    let scenario = Scenario::new(world, seed, first);
    Simulation::new(&scenario).map_err(Error::from)?;
    // The first trial's log, as `antcov sim --log` writes it.
    let first_log = log
        .as_deref()
        .map(|path| crate::logs::create(path, force, &scenario, log_topics))
        .transpose()?;
    let first_log = std::sync::Mutex::new(first_log);
    let log_error = std::sync::Mutex::new(None);

    let p = plan(trials, seed, threads);
    let results = interruptible(py, |stop: &AtomicBool| {
        let until = Until::time(max_time).coverages(coverages).interrupt(stop);
        monte_carlo::run(&p, Some(stop), &|| {}, |t| {
            let scenario = scenario.with_trial(first + t.index);
            let mut log = if t.index == 0 {
                first_log.lock().ok().and_then(|mut l| l.take())
            } else {
                None
            };
            let (outcome, mut sim) = Simulation::trial(&scenario, &until, sample_every, &mut log)?;
            if let Some(log) = log {
                let reason = ant_log::writer::end_reason(outcome.stop);
                if let (Err(e), Ok(mut slot)) = (log.finish(&mut sim, &reason), log_error.lock()) {
                    *slot = Some(e);
                }
            }
            Ok::<_, ant_sim::sim::SimError>(outcome)
        })
    })?
    .map_err(Error::from)?;
    if let Some(e) = log_error.into_inner().ok().flatten() {
        return Err(Error::from(e).into());
    }
    let mut done = Vec::with_capacity(results.len());
    for r in results {
        let r = r.ok_or_else(|| pyo3::exceptions::PyKeyboardInterrupt::new_err("interrupted"))?;
        let r = r.map_err(Error::from)?;
        if r.stop == StopReason::Interrupted {
            return Err(pyo3::exceptions::PyKeyboardInterrupt::new_err(
                "interrupted",
            ));
        }
        done.push(r);
    }
    let rows: Vec<Vec<f64>> = done.iter().map(|r| r.cover_times.clone()).collect();
    let max_completed = rows.iter().map(Vec::len).max().unwrap_or(0);
    let width = coverages.unwrap_or(max_completed.max(1));
    let world = scenario.world();
    let spec = &world.spec().run;
    let d = PyDict::new(py);
    d.set_item("world", world.origin())?;
    d.set_item("controller", to_py(py, &spec.controller)?)?;
    d.set_item("trails", to_py(py, &spec.trails)?)?;
    d.set_item("robots", world.robot_count())?;
    d.set_item("seed", seed)?;
    d.set_item("first_trial", first)?;
    d.set_item("trials", trials)?;
    d.set_item("duration", max_time)?;
    d.set_item("coverage_rule", world.patches().rule())?;
    d.set_item(
        "coverages",
        to_py(py, &monte_carlo::summarize_coverages(&rows, width))?,
    )?;
    d.set_item(
        "trials_hitting_time_cap",
        done.iter()
            .filter(|r| r.stop == StopReason::TimeCap)
            .count(),
    )?;
    d.set_item("cover_times", cover_array(py, &rows, width)?)?;
    let fractions = PyList::empty(py);
    for r in &done {
        fractions.append(PyArray1::from_slice(py, &r.fraction))?;
    }
    d.set_item("sample_every", sample_every)?;
    d.set_item("covered_fraction", fractions)?;
    d.set_item(
        "stop",
        done.iter()
            .map(|r| to_py(py, &r.stop))
            .collect::<PyResult<Vec<_>>>()?,
    )?;
    let stuck = PyList::empty(py);
    for (i, r) in done.iter().enumerate() {
        for &(time, robot) in &r.stuck {
            let e = PyDict::new(py);
            e.set_item("trial", first + i as u64)?;
            e.set_item("robot", robot.0)?;
            e.set_item("time", time)?;
            stuck.append(e)?;
        }
    }
    d.set_item("stuck_events", stuck)?;
    d.set_item(
        "sim_seconds",
        done.iter().map(|r| r.sim_seconds).sum::<f64>(),
    )?;
    d.set_item("steps", done.iter().map(|r| r.steps).sum::<u64>())?;
    Ok(d)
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
    to_py(py, &monte_carlo::summarize_coverages(&rows, width))
}
