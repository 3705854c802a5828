//! One steppable trial: `antcov.Simulation`, its numpy views and its external
//! controllers (a Python callable per robot, or actions set from Python each control
//! period for the step API).

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};

use ant_core::controller::{CONTROL_HZ, Command, Controller, Readings};
use ant_sim::command::{Applied, Command as SimCommand};
use ant_sim::sim::{RobotId, Simulation, StopReason, Until};
use ant_sim::vector::{Episode, OBS_DIM};
use numpy::ndarray::{Array1, Array2};
use numpy::{AllowTypeChange, IntoPyArray, PyArray1, PyArray2, PyArrayLike2, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::controller::{command_from, command_to, readings_to};
use crate::convert::{from_py, to_py};
use crate::errors::{Error, value_error};
use crate::interrupt::interruptible_with;
use crate::world::PyScenario;
use ant_log::writer::FileLog;
use ant_sim::sim::Recorder as _;
use std::path::PathBuf;

/// Steps above which `step` runs on a worker thread that Ctrl-C can stop.
const INLINE_STEPS: u64 = 2_000;

/// A controller that calls a Python callable `policy(readings) -> command` at each tick.
/// An exception is kept (the first one), the robot is given a stop command, and the run
/// is asked to stop; the call that stepped raises it.
struct Callback {
    policy: Py<PyAny>,
    error: Arc<Mutex<Option<PyErr>>>,
    abort: Arc<AtomicBool>,
}

impl Controller for Callback {
    fn tick(&mut self, readings: &Readings) -> Command {
        let out = Python::attach(|py| -> PyResult<Command> {
            let r = readings_to(py, readings)?;
            let c = self.policy.bind(py).call1((r,))?;
            command_from(&c)
        });
        match out {
            Ok(c) => c,
            Err(e) => {
                if let Ok(mut slot) = self.error.lock()
                    && slot.is_none()
                {
                    *slot = Some(e);
                }
                self.abort.store(true, Ordering::Relaxed);
                Command::default()
            }
        }
    }
    fn reset(&mut self) {}
}

/// One trial of the simulated robots, stepped from Python.
///
/// Built from a `Scenario`; change it while it runs only with `apply(command)` (a dict
/// shaped like the Rust `Command`'s JSON), `set_controller`, `take_control` and
/// `set_actions`: each is recorded as commands, so that the scenario plus the commands in
/// `events()` rebuild the run.
#[pyclass(name = "Simulation", module = "antcov._native")]
pub struct PySimulation {
    inner: Mutex<Simulation>,
    /// Robots driven by actions set from Python, in id order.
    external: Vec<RobotId>,
    error: Arc<Mutex<Option<PyErr>>>,
    abort: Arc<AtomicBool>,
    /// The MCAP log being written, if one was asked for.
    log: Mutex<Option<FileLog>>,
    /// The last actions `set_actions` recorded, per robot under external control.
    actions: Mutex<Vec<[f64; 3]>>,
    /// The episode of the step API (`begin_episode`), if one was begun.
    episode: Mutex<Option<Episode>>,
}

impl PySimulation {
    fn log(&self) -> PyResult<MutexGuard<'_, Option<FileLog>>> {
        self.log.try_lock().map_err(|_| {
            pyo3::exceptions::PyRuntimeError::new_err(
                "the simulation's log is busy in another call",
            )
        })
    }

    fn episode_slot(&self) -> PyResult<MutexGuard<'_, Option<Episode>>> {
        self.episode.try_lock().map_err(|_| {
            pyo3::exceptions::PyRuntimeError::new_err(
                "the simulation's episode is busy in another call",
            )
        })
    }

    fn sim(&self) -> PyResult<MutexGuard<'_, Simulation>> {
        self.inner.try_lock().map_err(|_| {
            pyo3::exceptions::PyRuntimeError::new_err(
                "the simulation is busy in another call (or a previous call panicked)",
            )
        })
    }

    /// Raises the error a Python controller raised while stepping, if any.
    fn raise_callback_error(&self) -> PyResult<()> {
        self.abort.store(false, Ordering::Relaxed);
        match self.error.lock().ok().and_then(|mut e| e.take()) {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }

    fn robot(&self, robot: i128) -> PyResult<RobotId> {
        u32::try_from(robot).map(RobotId).map_err(|_| {
            value_error(
                "robot",
                format!("{robot}: expected a robot id (0..=4294967295)"),
            )
        })
    }

    /// Physics steps per control period.
    fn control_every(sim: &Simulation) -> u64 {
        (1.0 / CONTROL_HZ / sim.dt()).round().max(1.0) as u64
    }
}

/// `n` steps shown to `log`, stopping early once `abort` is set.
fn step_n(sim: &mut Simulation, n: u64, abort: &AtomicBool, log: &mut Option<FileLog>) {
    let at = sim.steps().saturating_add(n);
    sim.run(&Until::at_step(at).interrupt(abort), log);
}

#[pymethods]
impl PySimulation {
    /// A trial of `scenario`; with `log`, the run is logged to that MCAP file (refusing an
    /// existing file unless `force`; `log_topics` as `antcov sim --log-topics`, None = all)
    /// until `close_log()` or the end of a `with` block, and `antcov replay` rebuilds it.
    #[new]
    #[pyo3(signature = (scenario, log = None, force = false, log_topics = None))]
    fn new(
        scenario: &Bound<'_, PyScenario>,
        log: Option<PathBuf>,
        force: bool,
        log_topics: Option<Vec<String>>,
    ) -> PyResult<Self> {
        let scenario = &scenario.get().inner;
        let sim = Simulation::new(scenario).map_err(Error::from)?;
        let log = match log {
            Some(path) => {
                let mut log = crate::logs::create(&path, force, scenario, log_topics)?;
                log.on_begin(&sim);
                Some(log)
            }
            None => None,
        };
        Ok(Self {
            inner: Mutex::new(sim),
            external: Vec::new(),
            error: Arc::new(Mutex::new(None)),
            abort: Arc::new(AtomicBool::new(false)),
            log: Mutex::new(log),
            actions: Mutex::new(Vec::new()),
            episode: Mutex::new(None),
        })
    }

    /// Finishes the log (its end record says `reason`) and renames it into place; returns
    /// its path, or None when the run has no log (or it was closed already).
    #[pyo3(signature = (reason = "closed"))]
    fn close_log(&self, py: Python<'_>, reason: &str) -> PyResult<Option<PathBuf>> {
        let Some(log) = self.log()?.take() else {
            return Ok(None);
        };
        let mut guard = self.sim()?;
        let sim: &mut Simulation = &mut guard;
        let path = py.detach(|| log.finish(sim, reason)).map_err(Error::from)?;
        Ok(Some(path))
    }

    /// The file the log is written to (under a temporary name until closed), or None.
    #[getter]
    fn log_path(&self) -> PyResult<Option<PathBuf>> {
        Ok(self.log()?.as_ref().map(|l| l.path().to_owned()))
    }

    fn __enter__(slf: Py<Self>) -> Py<Self> {
        slf
    }

    #[pyo3(signature = (*_exc))]
    fn __exit__(&self, py: Python<'_>, _exc: &Bound<'_, pyo3::types::PyTuple>) -> PyResult<bool> {
        self.close_log(py, "closed")?;
        Ok(false)
    }

    /// Takes `n` physics steps (`dt` each) without the GIL; Ctrl-C stops a long call and
    /// raises KeyboardInterrupt.
    #[pyo3(signature = (n = 1))]
    fn step(&self, py: Python<'_>, n: i128) -> PyResult<()> {
        let n = crate::convert::in_range("n", n, 0, i128::from(u64::MAX))?;
        let mut guard = self.sim()?;
        let sim: &mut Simulation = &mut guard;
        let mut log = self.log()?;
        let log = &mut *log;
        self.abort.store(false, Ordering::Relaxed);
        let abort = &*self.abort;
        if n <= INLINE_STEPS {
            py.detach(|| step_n(sim, n, abort, log));
        } else {
            interruptible_with(py, abort, |stop| step_n(sim, n, stop, log))?;
        }
        self.raise_callback_error()
    }

    /// Steps until simulated time `until` (default: the world's `run.duration`), or until
    /// `coverages` coverages have completed, the coverage in progress has covered
    /// `covered` (0 < f <= 1), or no patch was gained for `stall` seconds; returns why
    /// it stopped (`"coverages"`, `"covered"`, `"time_cap"`, `"stalled"`). Ctrl-C raises
    /// KeyboardInterrupt.
    #[pyo3(signature = (until = None, coverages = None, covered = None, stall = None))]
    fn run(
        &self,
        py: Python<'_>,
        until: Option<f64>,
        coverages: Option<i128>,
        covered: Option<f64>,
        stall: Option<f64>,
    ) -> PyResult<String> {
        let mut guard = self.sim()?;
        let sim: &mut Simulation = &mut guard;
        self.abort.store(false, Ordering::Relaxed);
        let max_time = until.unwrap_or(sim.world().spec().run.duration);
        if !(max_time.is_finite() && max_time >= 0.0) {
            return Err(value_error(
                "until",
                format!("{max_time} is out of range: expected a finite time >= 0 seconds"),
            ));
        }
        let mut u = Until::time(max_time);
        if let Some(c) = coverages {
            u = u.coverages(Some(
                crate::convert::in_range("coverages", c, 1, 1_000_000)? as usize,
            ));
        }
        if let Some(f) = covered {
            if !(f > 0.0 && f <= 1.0) {
                return Err(value_error(
                    "covered",
                    format!("{f} is out of range: expected 0 < covered <= 1"),
                ));
            }
            u = u.covered(f);
        }
        if let Some(s) = stall
            && !(s.is_finite() && s > 0.0)
        {
            return Err(value_error(
                "stall",
                format!("{s} is out of range: expected > 0 seconds"),
            ));
        }
        u = u.stall(stall);
        let abort = &*self.abort;
        let mut log = self.log()?;
        let log = &mut *log;
        let reason = interruptible_with(py, abort, |stop| sim.run(&u.interrupt(stop), log))?;
        self.raise_callback_error()?;
        Ok(match to_py(py, &reason)?.extract::<String>() {
            Ok(s) => s,
            Err(_) => format!("{reason:?}"),
        })
    }

    /// Applies a command: a dict shaped like the Rust `Command`'s JSON, e.g.
    /// `{"command": "set_speed_factor", "factor": 0.5}`. Returns what it did:
    /// `{"done": True}`, `{"robot_added": id}`, `{"scheduled": True}` or
    /// `{"fault_applied": True, "skipped": bool}`. Raises CommandError if refused
    /// (nothing changed).
    fn apply<'py>(
        &mut self,
        py: Python<'py>,
        command: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let command: SimCommand = from_py(command, "command").map_err(|e| {
            if e.is_instance_of::<pyo3::exceptions::PyValueError>(py) {
                crate::errors::CommandError::new_err(e.to_string())
            } else {
                e
            }
        })?;
        let applied = self.sim()?.apply(command).map_err(Error::from)?;
        let d = PyDict::new(py);
        match applied {
            Applied::Done => d.set_item("done", true)?,
            Applied::RobotAdded(id) => d.set_item("robot_added", id.0)?,
            Applied::Scheduled => d.set_item("scheduled", true)?,
            Applied::FaultApplied { skipped } => {
                d.set_item("fault_applied", true)?;
                d.set_item("skipped", skipped)?;
            }
        }
        Ok(d)
    }

    /// The events so far, from event number `start`: dicts shaped like the Rust
    /// `Event`'s JSON (`{"step", "time", "kind", ...}`).
    #[pyo3(signature = (start = 0))]
    fn events<'py>(&self, py: Python<'py>, start: usize) -> PyResult<Bound<'py, PyAny>> {
        let sim = self.sim()?;
        let events = sim.events();
        to_py(py, &events[start.min(events.len())..])
    }

    /// The shared trail raster's darkness (0..1) as a float32 array `(rows, cols)`, row
    /// 0 at the lowest y: a copy, taken now.
    #[getter]
    fn trail<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let sim = self.sim()?;
        let t = sim.trail();
        Ok(Array2::from_shape_fn((t.rows(), t.cols()), |(r, c)| t.cell(r, c)).into_pyarray(py))
    }

    /// Visits per coverage patch as a uint32 array `(ny, nx)`, row 0 at the lowest y: a
    /// copy, taken now.
    #[getter]
    fn coverage<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<u32>>> {
        let sim = self.sim()?;
        let p = sim.world().patches();
        let v = sim.coverage().visits().to_vec();
        Array2::from_shape_vec((p.ny(), p.nx()), v)
            .map(|a| a.into_pyarray(py))
            .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))
    }

    /// Patches swept in the coverage in progress, a bool array `(ny, nx)` (a copy).
    #[getter]
    fn covered<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<bool>>> {
        let sim = self.sim()?;
        let p = sim.world().patches();
        let c = sim.coverage();
        Ok(Array2::from_shape_fn((p.ny(), p.nx()), |(j, i)| {
            c.visited_in_current(j * p.nx() + i)
        })
        .into_pyarray(py))
    }

    /// Patches that count for coverage, a bool array `(ny, nx)` (a copy).
    #[getter]
    fn coverable<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<bool>>> {
        let sim = self.sim()?;
        let p = sim.world().patches();
        Array2::from_shape_vec((p.ny(), p.nx()), p.coverable().to_vec())
            .map(|a| a.into_pyarray(py))
            .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))
    }

    /// Where the arrays lie in the world: `{"trail_origin": [x, y], "trail_cell": m,
    /// "patch_origin": [x, y], "patch_size": m}` (metres; the lower-left corners of
    /// `trail`'s cell (0, 0) and of `coverage`'s patch (0, 0)).
    #[getter]
    fn geometry<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let sim = self.sim()?;
        let (t, p) = (sim.trail(), sim.world().patches());
        let d = PyDict::new(py);
        let o = t.origin();
        d.set_item("trail_origin", [f64::from(o[0]), f64::from(o[1])])?;
        d.set_item("trail_cell", f64::from(t.cell_size()))?;
        d.set_item("patch_origin", [p.origin().x, p.origin().y])?;
        d.set_item("patch_size", p.patch_size())?;
        Ok(d)
    }

    /// Every robot's pose as a float64 array `(N, 3)`: x, y (metres), heading (radians),
    /// in id order (see `robot_ids`).
    #[getter]
    fn poses<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let sim = self.sim()?;
        let v: Vec<f64> = sim
            .poses()
            .flat_map(|(_, p)| [p.x, p.y, p.heading])
            .collect();
        let n = v.len() / 3;
        Array2::from_shape_vec((n, 3), v)
            .map(|a| a.into_pyarray(py))
            .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))
    }

    /// The ids of the robots in the run, in order.
    #[getter]
    fn robot_ids(&self) -> PyResult<Vec<u32>> {
        Ok(self.sim()?.robot_ids().map(|r| r.0).collect())
    }

    /// What robot `robot`'s controller was given at the last control tick (a readings
    /// dict), or None before the first tick.
    fn readings<'py>(&self, py: Python<'py>, robot: i128) -> PyResult<Option<Bound<'py, PyDict>>> {
        let id = self.robot(robot)?;
        let sim = self.sim()?;
        if sim.pose(id).is_none() {
            return Err(crate::errors::SimError::new_err(format!(
                "no robot {}: expected the id of a robot in the run",
                id.0
            )));
        }
        sim.last_tick(id)
            .map(|(r, _)| readings_to(py, &r))
            .transpose()
    }

    /// The command robot `robot`'s controller gave at the last control tick, or None.
    fn command<'py>(&self, py: Python<'py>, robot: i128) -> PyResult<Option<Bound<'py, PyDict>>> {
        let id = self.robot(robot)?;
        let sim = self.sim()?;
        sim.last_tick(id)
            .map(|(_, c)| command_to(py, &c))
            .transpose()
    }

    /// Gives robot `robot` a controller written in Python: `policy(readings) -> command`
    /// is called at each control tick (readings and command dicts as for
    /// `antcov.Controller.tick`). An exception in it stops the call that was stepping
    /// and is raised from it.
    fn set_controller(&self, robot: i128, policy: Py<PyAny>) -> PyResult<()> {
        let id = self.robot(robot)?;
        let c = Callback {
            policy,
            error: Arc::clone(&self.error),
            abort: Arc::clone(&self.abort),
        };
        self.sim()?
            .attach_controller(id, Box::new(c))
            .map_err(Error::from)?;
        Ok(())
    }

    /// Puts every robot now in the run under external control (a recorded command that
    /// gives it the `external` controller): from then on each robot follows the last
    /// action given by `set_actions` (standing still until then).
    fn take_control(&mut self) -> PyResult<()> {
        let ids = ant_sim::vector::take_control(&mut *self.sim()?).map_err(Error::from)?;
        if let Ok(mut a) = self.actions.lock() {
            *a = vec![[0.0; 3]; ids.len()];
        }
        self.external = ids;
        Ok(())
    }

    /// Sets the actions of the robots under external control: a float64 array `(N, 3)`
    /// of heading (radians, relative to the robot), speed (m/s) and reverse (non-zero =
    /// back off), in the order of `take_control`'s robots. They drive the robots from the
    /// next physics step on, until the next `set_actions`: an answer to the readings of
    /// the last tick (`observations`) with no delay, as the built-in controller's is.
    /// Each is recorded as a `drive` command; a non-finite value is refused (CommandError)
    /// and no robot's action changes.
    fn set_actions(&self, actions: PyReadonlyArray2<'_, f64>) -> PyResult<()> {
        let mut sim = self.sim()?;
        let a = actions.as_array();
        if a.nrows() != self.external.len() || a.ncols() != 3 {
            return Err(value_error(
                "actions",
                format!(
                    "shape {:?}: expected ({}, 3) (heading, speed, reverse per robot)",
                    a.shape(),
                    self.external.len()
                ),
            ));
        }
        if let Some(v) = a.iter().find(|v| !v.is_finite()) {
            return Err(crate::errors::CommandError::new_err(format!(
                "actions: {v} is not a finite number"
            )));
        }
        let mut last = self.actions.lock().map_err(|_| {
            pyo3::exceptions::PyRuntimeError::new_err("the actions are busy in another call")
        })?;
        for ((id, row), held) in self.external.iter().zip(a.rows()).zip(last.iter_mut()) {
            let action = [row[0], row[1], if row[2] != 0.0 { 1.0 } else { 0.0 }];
            // An unchanged action is held already; a robot removed since `take_control`
            // has nothing to drive.
            if action == *held || sim.pose(*id).is_none() {
                continue;
            }
            sim.apply(SimCommand::Drive {
                robot: id.0,
                heading: action[0],
                speed: action[1],
                reverse: action[2] != 0.0,
                at_tick: false,
            })
            .map_err(Error::from)?;
            *held = action;
        }
        Ok(())
    }

    /// Steps to the end of the next control tick (one control period, 0.2 s, once
    /// aligned), without the GIL.
    fn control_step(&self, py: Python<'_>) -> PyResult<()> {
        let mut guard = self.sim()?;
        let sim: &mut Simulation = &mut guard;
        self.abort.store(false, Ordering::Relaxed);
        let every = Self::control_every(sim);
        let n = every - sim.steps() % every;
        let abort = &*self.abort;
        let mut log = self.log()?;
        let log = &mut *log;
        py.detach(|| step_n(sim, n, abort, log));
        self.raise_callback_error()
    }

    /// The last readings of the robots under external control, as arrays: IR ranges
    /// `(N, 6)` float64 (inf = nothing in range), trail counts `(N, 2)` int64 (left,
    /// right), bump angle `(N,)` float64 (NaN = no bump); zeros and no bump before the
    /// first tick; robots removed since read as nothing sensed.
    #[allow(clippy::type_complexity)]
    fn observations<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(
        Bound<'py, PyArray2<f64>>,
        Bound<'py, PyArray2<i64>>,
        Bound<'py, PyArray1<f64>>,
    )> {
        let sim = self.sim()?;
        let n = self.external.len();
        let mut ir = Array2::from_elem((n, 6), f64::INFINITY);
        let mut trail = Array2::zeros((n, 2));
        let mut bump = Array1::from_elem(n, f64::NAN);
        for (i, id) in self.external.iter().enumerate() {
            if let Some((r, _)) = sim.last_tick(*id) {
                for (j, d) in r.ir.iter().enumerate() {
                    ir[(i, j)] = d.unwrap_or(f64::INFINITY);
                }
                trail[(i, 0)] = i64::from(r.left_trail);
                trail[(i, 1)] = i64::from(r.right_trail);
                bump[i] = match r.bump {
                    None => f64::NAN,
                    Some(ant_core::controller::Bump::At(a)) => a,
                    Some(ant_core::controller::Bump::Unknown) => 0.0,
                };
            }
        }
        Ok((
            ir.into_pyarray(py),
            trail.into_pyarray(py),
            bump.into_pyarray(py),
        ))
    }

    /// Begins an episode of the step API (what `antcov.ParallelEnv` steps): every robot
    /// goes under external control (recorded commands) and the first control period is
    /// stepped with the robots standing still. It ends (terminated) once `coverages`
    /// coverages have completed, or (truncated) at simulated time `duration` (default:
    /// the world's `run.duration`) or after `max_cycles` steps. `out_of_range`: "clip"
    /// (the default) clips an action value out of the action space, "error" refuses it;
    /// `reward`: "team_area" (the team's newly covered area, m²), "own_area" (the area
    /// each robot newly covered, m²: each new patch credited to the nearest robot) or
    /// "idleness" (minus the mean time since each patch was visited, s).
    #[pyo3(signature = (coverages = 1, duration = None, max_cycles = None,
        out_of_range = "clip", reward = "team_area"))]
    fn begin_episode(
        &mut self,
        py: Python<'_>,
        coverages: i128,
        duration: Option<f64>,
        max_cycles: Option<i128>,
        out_of_range: &str,
        reward: &str,
    ) -> PyResult<()> {
        let episode = {
            let mut guard = self.sim()?;
            let sim: &mut Simulation = &mut guard;
            let spec = crate::vector::episode_spec(
                sim.world(),
                coverages,
                duration,
                max_cycles,
                out_of_range,
                reward,
            )?;
            let mut log = self.log()?;
            let log = &mut *log;
            py.detach(|| Episode::begin(sim, spec, log))
                .map_err(crate::vector::vector_error)?
        };
        self.external = episode.robots().to_vec();
        if let Ok(mut a) = self.actions.lock() {
            *a = vec![[0.0; 3]; self.external.len()];
        }
        *self.episode_slot()? = Some(episode);
        Ok(())
    }

    /// One step of the episode: `actions` `(N, 3)` (heading, speed, reverse per robot of
    /// `controlled`, any float dtype) drive the robots from the next physics step, one
    /// control period is stepped without the GIL; returns `(rewards, terminated,
    /// truncated)`, a reward per robot. A non-finite value (or, with `out_of_range="error"`, one out of the
    /// action space) raises ValueError naming the robot and field, and nothing moves.
    fn episode_step(
        &self,
        py: Python<'_>,
        actions: PyArrayLike2<'_, f64, AllowTypeChange>,
    ) -> PyResult<(Vec<f64>, bool, bool)> {
        let mut slot = self.episode_slot()?;
        let episode = slot.as_mut().ok_or_else(|| {
            pyo3::exceptions::PyRuntimeError::new_err("episode_step: call begin_episode() first")
        })?;
        let view = actions.as_array();
        let values: Vec<f64> = view.iter().copied().collect();
        if view.ncols() != ant_sim::vector::ACT_DIM || view.nrows() != episode.robots().len() {
            return Err(value_error(
                "actions",
                format!(
                    "shape {:?}: expected ({}, 3) (heading, speed, reverse per robot)",
                    view.shape(),
                    episode.robots().len()
                ),
            ));
        }
        let mut guard = self.sim()?;
        let sim: &mut Simulation = &mut guard;
        let mut log = self.log()?;
        let log = &mut *log;
        let out = py
            .detach(|| episode.step(sim, &values, log))
            .map_err(crate::vector::vector_error)?;
        Ok((episode.rewards().to_vec(), out.terminated, out.truncated))
    }

    /// Follows robots added or removed (with `apply`) since the last call: a new robot
    /// goes under external control (a recorded command) and stands still until driven, a
    /// removed one leaves. Returns the robots now controlled (`controlled`) if they
    /// changed, else None.
    fn episode_follow(&mut self) -> PyResult<Option<Vec<u32>>> {
        let changed = {
            let mut slot = self.episode_slot()?;
            let episode = slot.as_mut().ok_or_else(|| {
                pyo3::exceptions::PyRuntimeError::new_err(
                    "episode_follow: call begin_episode() first",
                )
            })?;
            let mut sim = self.sim()?;
            if episode
                .follow(&mut sim)
                .map_err(crate::vector::vector_error)?
            {
                Some(episode.robots().to_vec())
            } else {
                None
            }
        };
        let Some(robots) = changed else {
            return Ok(None);
        };
        if let Ok(mut a) = self.actions.lock() {
            *a = vec![[0.0; 3]; robots.len()];
        }
        self.external = robots;
        Ok(Some(self.external.iter().map(|r| r.0).collect()))
    }

    /// The episode's observations, float64 `(N, obs_dim)` in the layout of
    /// `VectorEnv.observation_fields` (every value finite).
    fn episode_observations<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let slot = self.episode_slot()?;
        let episode = slot.as_ref().ok_or_else(|| {
            pyo3::exceptions::PyRuntimeError::new_err(
                "episode_observations: call begin_episode() first",
            )
        })?;
        let n = episode.robots().len();
        let mut v = Array2::zeros((n, OBS_DIM));
        if let Some(out) = v.as_slice_mut() {
            episode.observe(&*self.sim()?, out);
        }
        Ok(v.into_pyarray(py))
    }

    /// The robots under external control, in order.
    #[getter]
    fn controlled(&self) -> Vec<u32> {
        self.external.iter().map(|id| id.0).collect()
    }

    /// Simulated time, seconds.
    #[getter]
    fn time(&self) -> PyResult<f64> {
        Ok(self.sim()?.time())
    }

    /// Physics steps taken.
    #[getter]
    fn steps(&self) -> PyResult<u64> {
        Ok(self.sim()?.steps())
    }

    /// The physics step, seconds.
    #[getter]
    fn dt(&self) -> PyResult<f64> {
        Ok(self.sim()?.dt())
    }

    /// Physics steps per control period (0.2 s).
    #[getter]
    fn steps_per_tick(&self) -> PyResult<u64> {
        Ok(Self::control_every(&*self.sim()?))
    }

    /// Cover time of each completed coverage, seconds.
    #[getter]
    fn cover_times(&self) -> PyResult<Vec<f64>> {
        Ok(self.sim()?.coverage().cover_times())
    }

    /// Coverages completed.
    #[getter]
    fn completed(&self) -> PyResult<usize> {
        Ok(self.sim()?.coverage().completed())
    }

    /// Covered fraction of the coverage in progress.
    #[getter]
    fn covered_fraction(&self) -> PyResult<f64> {
        Ok(self.sim()?.coverage().covered_fraction())
    }

    /// Area swept so far over every coverage, square metres: completed coverages count
    /// whole, the one in progress by its covered fraction.
    #[getter]
    fn covered_area(&self) -> PyResult<f64> {
        let sim = self.sim()?;
        let c = sim.coverage();
        let patch = sim.world().patches().patch_size();
        Ok((c.completed() as f64 + c.covered_fraction())
            * c.coverable_count() as f64
            * patch
            * patch)
    }

    /// What the run was built from.
    #[getter]
    fn scenario(&self) -> PyResult<PyScenario> {
        Ok(PyScenario {
            inner: self.sim()?.scenario().clone(),
        })
    }

    /// The world's spec as a dict.
    fn world_spec<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, self.sim()?.world().spec())
    }

    /// The robot ids and why the last `run` stopped are plain data; this lists the
    /// stop reasons `run` can return.
    #[staticmethod]
    fn stop_reasons<'py>(py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let all = [
            StopReason::Coverages,
            StopReason::Covered,
            StopReason::TimeCap,
            StopReason::Stalled,
        ];
        let items = all
            .iter()
            .map(|r| to_py(py, r))
            .collect::<PyResult<Vec<_>>>()?;
        PyList::new(py, items)
    }

    fn __repr__(&self) -> PyResult<String> {
        Ok(format!("{:?}", &*self.sim()?))
    }
}
