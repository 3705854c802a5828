//! `antcov._native.VectorEnv`: the engine's vector env ([`ant_sim::vector::VectorEnv`])
//! with numpy arrays in and out; stepping releases the GIL. The Python `antcov.VectorEnv`
//! wraps it with Gymnasium's vector conventions.

use std::path::PathBuf;
use std::sync::{Mutex, MutexGuard};

use ant_log::writer::FileLog;

use ant_sim::vector::{
    ACT_DIM, ACTION_FIELDS, Autoreset, Env, EpisodeSpec, OBS_DIM, OBSERVATION_FIELDS, OutOfRange,
    Reward, Seeds, VectorEnv, VectorError,
};
use numpy::ndarray::{ArrayView2, ArrayView3};
use numpy::{AllowTypeChange, PyArray1, PyArray2, PyArray3, PyArrayLike3, ToPyArray};
use pyo3::prelude::*;

use crate::convert::{in_range, to_py};
use crate::errors::{Error, value_error};
use crate::world::{PyScenario, PyWorld};

/// An engine error of a vector env or an episode as a Python exception: bad actions and
/// settings are ValueError, stepping out of turn RuntimeError, a run that cannot be set up
/// SimError.
pub(crate) fn vector_error(e: VectorError) -> PyErr {
    match e {
        VectorError::Action { .. } | VectorError::Spec { .. } | VectorError::ThreadPool(_) => {
            pyo3::exceptions::PyValueError::new_err(e.to_string())
        }
        VectorError::NotReady(m) => pyo3::exceptions::PyRuntimeError::new_err(m),
        VectorError::Sim(e) => crate::errors::Error::from(e).into(),
        VectorError::Command(e) => crate::errors::Error::from(e).into(),
    }
}

/// A choice among `names` (a Python keyword) as the engine's enum.
fn choice<T: Copy>(arg: &str, value: &str, names: &[(&str, T)]) -> PyResult<T> {
    names
        .iter()
        .find(|(n, _)| *n == value)
        .map(|(_, v)| *v)
        .ok_or_else(|| {
            let valid: Vec<&str> = names.iter().map(|(n, _)| *n).collect();
            value_error(
                arg,
                format!("{value:?}: expected one of {}", valid.join(", ")),
            )
        })
}

pub(crate) fn out_of_range(value: &str) -> PyResult<OutOfRange> {
    choice(
        "out_of_range",
        value,
        &[("clip", OutOfRange::Clip), ("error", OutOfRange::Refuse)],
    )
}

pub(crate) fn reward(value: &str) -> PyResult<Reward> {
    choice(
        "reward",
        value,
        &[
            ("team_area", Reward::TeamArea),
            ("own_area", Reward::OwnArea),
            ("idleness", Reward::Idleness),
        ],
    )
}

/// The episode settings from Python keywords (`duration` None: the world's).
pub(crate) fn episode_spec(
    world: &ant_sim::world::World,
    coverages: i128,
    duration: Option<f64>,
    max_cycles: Option<i128>,
    out_of_range_: &str,
    reward_: &str,
) -> PyResult<EpisodeSpec> {
    let spec = EpisodeSpec {
        coverages: in_range("coverages", coverages, 1, 1_000_000)? as usize,
        duration: duration.unwrap_or(world.spec().run.duration),
        max_cycles: max_cycles
            .map(|m| in_range("max_cycles", m, 1, i128::from(u64::MAX)))
            .transpose()?,
        out_of_range: out_of_range(out_of_range_)?,
        reward: reward(reward_)?,
    };
    spec.check().map_err(vector_error)?;
    Ok(spec)
}

/// Many simulations of one world stepped together in Rust (see `antcov.VectorEnv`).
#[pyclass(name = "VectorEnv", module = "antcov._native")]
pub struct PyVectorEnv {
    inner: Mutex<VectorEnv>,
    /// The actions of a step, copied out of the caller's array.
    actions: Mutex<Vec<f64>>,
}

impl PyVectorEnv {
    fn env(&self) -> PyResult<MutexGuard<'_, VectorEnv>> {
        self.inner.try_lock().map_err(|_| {
            pyo3::exceptions::PyRuntimeError::new_err(
                "the vector env is busy in another call (or a previous call panicked)",
            )
        })
    }

    /// `f` of each env, in env order.
    fn per_env<T>(&self, f: impl Fn(&Env) -> T) -> PyResult<Vec<T>> {
        let env = self.env()?;
        Ok((0..env.num_envs())
            .filter_map(|i| env.env(i).map(&f))
            .collect())
    }
}

/// A new array of `shape` holding a copy of `v` (one allocation, no reshape call).
fn array3<'py, T: numpy::Element + Copy>(
    py: Python<'py>,
    v: &[T],
    shape: [usize; 3],
) -> PyResult<Bound<'py, PyArray3<T>>> {
    ArrayView3::from_shape(shape, v)
        .map(|a| a.to_pyarray(py))
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))
}

fn array2<'py, T: numpy::Element + Copy>(
    py: Python<'py>,
    v: &[T],
    shape: [usize; 2],
) -> PyResult<Bound<'py, PyArray2<T>>> {
    ArrayView2::from_shape(shape, v)
        .map(|a| a.to_pyarray(py))
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))
}

/// What `step` returns: observations, rewards, terminations, truncations, the envs reset
/// in the step and the final observations (same-step autoreset).
type StepResult<'py> = (
    Bound<'py, PyArray3<f32>>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<bool>>,
    Bound<'py, PyArray2<bool>>,
    Bound<'py, PyArray1<bool>>,
    Bound<'py, PyArray3<f32>>,
);

#[pymethods]
impl PyVectorEnv {
    /// `num_envs` envs of `world`, env `i` of seed `env_seed(seed, i)`, on `threads`
    /// threads (None: one per core).
    #[new]
    #[pyo3(signature = (world, num_envs, seed = 0, coverages = 1, duration = None,
        max_cycles = None, autoreset = "next_step", out_of_range = "clip",
        reward = "team_area", threads = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        world: &Bound<'_, PyWorld>,
        num_envs: i128,
        seed: i128,
        coverages: i128,
        duration: Option<f64>,
        max_cycles: Option<i128>,
        autoreset: &str,
        out_of_range: &str,
        reward: &str,
        threads: Option<i128>,
    ) -> PyResult<Self> {
        let world = std::sync::Arc::clone(&world.get().inner);
        let num_envs = in_range("num_envs", num_envs, 1, 1_000_000)? as usize;
        let seed = in_range("seed", seed, 0, i128::from(u64::MAX))?;
        let spec = episode_spec(
            &world,
            coverages,
            duration,
            max_cycles,
            out_of_range,
            reward,
        )?;
        let autoreset = choice(
            "autoreset",
            autoreset,
            &[
                ("next_step", Autoreset::NextStep),
                ("same_step", Autoreset::SameStep),
                ("disabled", Autoreset::Disabled),
            ],
        )?;
        let threads = threads
            .map(|t| in_range("threads", t, 1, 4096).map(|t| t as usize))
            .transpose()?;
        let env = VectorEnv::new(world, num_envs, seed, spec, autoreset, threads)
            .map_err(vector_error)?;
        let n = env.num_envs() * env.robots() * ACT_DIM;
        Ok(Self {
            inner: Mutex::new(env),
            actions: Mutex::new(vec![0.0; n]),
        })
    }

    /// Resets the envs (those whose flag in `mask` is set, when given) and returns every
    /// env's observations `(num_envs, robots, obs_dim)` float32. `seed`: None draws each
    /// env's next episode; an int seeds env `i` with `env_seed(seed, i)`; a list gives one
    /// seed per env.
    #[pyo3(signature = (seed = None, mask = None))]
    fn reset<'py>(
        &self,
        py: Python<'py>,
        seed: Option<&Bound<'py, PyAny>>,
        mask: Option<Vec<bool>>,
    ) -> PyResult<Bound<'py, PyArray3<f32>>> {
        let seeds = match seed {
            None => Seeds::Next,
            Some(s) if s.is_none() => Seeds::Next,
            Some(s) => match s.extract::<i128>() {
                Ok(m) => Seeds::Master(in_range("seed", m, 0, i128::from(u64::MAX))?),
                Err(_) => {
                    let list: Vec<i128> = s.extract().map_err(|_| {
                        value_error(
                            "seed",
                            "expected None, an int or a list of ints (one per env)",
                        )
                    })?;
                    Seeds::PerEnv(
                        list.into_iter()
                            .map(|m| in_range("seed", m, 0, i128::from(u64::MAX)))
                            .collect::<PyResult<_>>()?,
                    )
                }
            },
        };
        let mut env = self.env()?;
        let env: &mut VectorEnv = &mut env;
        py.detach(|| env.reset(&seeds, mask.as_deref()))
            .map_err(vector_error)?;
        let shape = [env.num_envs(), env.robots(), OBS_DIM];
        array3(py, env.obs(), shape)
    }

    /// Steps every env with `actions` `(num_envs, robots, act_dim)` (any float dtype)
    /// without the GIL; returns `(obs, rewards, terminations, truncations, reset,
    /// final_obs)`: `reset[i]` says env `i` was reset in this step, and with same-step
    /// autoreset `final_obs[i]` holds its ended episode's last observations.
    fn step<'py>(
        &self,
        py: Python<'py>,
        actions: PyArrayLike3<'py, f64, AllowTypeChange>,
    ) -> PyResult<StepResult<'py>> {
        let mut env = self.env()?;
        let env: &mut VectorEnv = &mut env;
        let (n, r) = (env.num_envs(), env.robots());
        let view = actions.as_array();
        if view.shape() != [n, r, ACT_DIM] {
            return Err(value_error(
                "actions",
                format!(
                    "shape {:?}: expected (num_envs, robots, {ACT_DIM}) = ({n}, {r}, {ACT_DIM})",
                    view.shape()
                ),
            ));
        }
        let mut buf = self.actions.try_lock().map_err(|_| {
            pyo3::exceptions::PyRuntimeError::new_err("the vector env is busy in another call")
        })?;
        for (b, a) in buf.iter_mut().zip(view.iter()) {
            *b = *a;
        }
        let buf: &[f64] = &buf;
        py.detach(|| env.step(buf)).map_err(vector_error)?;
        let reset: Vec<bool> = env.reset_now().collect();
        Ok((
            array3(py, env.obs(), [n, r, OBS_DIM])?,
            array2(py, env.rewards(), [n, r])?,
            array2(py, env.terminated(), [n, r])?,
            array2(py, env.truncated(), [n, r])?,
            PyArray1::from_vec(py, reset),
            array3(py, env.final_obs(), [n, r, OBS_DIM])?,
        ))
    }

    /// Envs.
    #[getter]
    fn num_envs(&self) -> PyResult<usize> {
        Ok(self.env()?.num_envs())
    }

    /// Robots per env.
    #[getter]
    fn robots(&self) -> PyResult<usize> {
        Ok(self.env()?.robots())
    }

    /// Threads of the pool.
    #[getter]
    fn threads(&self) -> PyResult<usize> {
        Ok(self.env()?.threads())
    }

    /// The autoreset rule: "next_step", "same_step" or "disabled".
    #[getter]
    fn autoreset<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.env()?.autoreset())
    }

    /// Each env's master seed: episode `k` of env `i` is trial `k` of seed `seeds[i]`.
    #[getter]
    fn seeds(&self) -> PyResult<Vec<u64>> {
        self.per_env(Env::seed)
    }

    /// Each env's episodes begun since its seed was set.
    #[getter]
    fn episodes(&self) -> PyResult<Vec<u64>> {
        self.per_env(Env::episodes)
    }

    /// Each env's simulated time in its episode, seconds (0 before a reset).
    #[getter]
    fn times(&self) -> PyResult<Vec<f64>> {
        self.per_env(|e| e.sim().map_or(0.0, |s| s.time()))
    }

    /// Every robot's pose in every env, float64 `(num_envs, robots, 3)`: x, y (metres),
    /// heading (radians).
    fn poses<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray3<f64>>> {
        let env = self.env()?;
        let (n, r) = (env.num_envs(), env.robots());
        let mut v = vec![0.0; n * r * 3];
        for (i, chunk) in v.chunks_exact_mut(r * 3).enumerate() {
            if let Some(sim) = env.env(i).and_then(|e| e.sim()) {
                for (c, (_, p)) in chunk.chunks_exact_mut(3).zip(sim.poses()) {
                    c.copy_from_slice(&[p.x, p.y, p.heading]);
                }
            }
        }
        array3(py, &v, [n, r, 3])
    }

    /// The scenario of env `i`'s episode in progress: with `events(i)`, what replays it.
    fn scenario(&self, i: usize) -> PyResult<PyScenario> {
        let env = self.env()?;
        let sim = env.env(i).and_then(|e| e.sim()).ok_or_else(|| {
            value_error(
                "i",
                format!("{i}: expected a reset env of 0..{}", env.num_envs()),
            )
        })?;
        Ok(PyScenario {
            inner: sim.scenario().clone(),
        })
    }

    /// The events of env `i`'s episode in progress, from event number `start` (dicts as
    /// `Simulation.events`): its actions are the `drive` commands among them.
    #[pyo3(signature = (i, start = 0))]
    fn events<'py>(&self, py: Python<'py>, i: usize, start: usize) -> PyResult<Bound<'py, PyAny>> {
        let env = self.env()?;
        let sim = env.env(i).and_then(|e| e.sim()).ok_or_else(|| {
            value_error(
                "i",
                format!("{i}: expected a reset env of 0..{}", env.num_envs()),
            )
        })?;
        let events = sim.events();
        to_py(py, &events[start.min(events.len())..])
    }

    /// Writes env `i`'s episode so far to the MCAP log `path` (refusing an existing file
    /// unless `force`; `topics` as `antcov sim --log-topics`, None = all), rebuilt from
    /// its scenario and recorded actions, so `antcov replay --verify` checks it. Returns
    /// the path.
    #[pyo3(signature = (i, path, force = false, topics = None))]
    fn write_log(
        &self,
        py: Python<'_>,
        i: usize,
        path: PathBuf,
        force: bool,
        topics: Option<Vec<String>>,
    ) -> PyResult<PathBuf> {
        let mut env = self.env()?;
        let n = env.num_envs();
        let dt = env.env(i).and_then(|e| e.sim()).map(|s| s.dt());
        let dt =
            dt.ok_or_else(|| value_error("i", format!("{i}: expected a reset env of 0..{n}")))?;
        let options = crate::logs::options(topics, dt)?;
        // A `&mut` crosses to the thread without the GIL (a simulation is Send, not Sync).
        let env: &mut VectorEnv = &mut env;
        let (path, options) = (&path, &options);
        let written = py.detach(move || {
            let sim = env.env(i).and_then(|e| e.sim());
            sim.map(|s| FileLog::rebuild(path, force, s, options))
        });
        match written {
            Some(w) => Ok(w.map_err(Error::from)?),
            None => Err(value_error(
                "i",
                format!("{i}: expected a reset env of 0..{n}"),
            )),
        }
    }

    /// The seed of env `index` of a vector env of master seed `master`.
    #[staticmethod]
    fn env_seed(master: i128, index: i128) -> PyResult<u64> {
        let m = in_range("master", master, 0, i128::from(u64::MAX))?;
        let i = in_range("index", index, 0, i128::from(u64::MAX))?;
        Ok(ant_sim::vector::env_seed(m, i))
    }

    /// What each value of a robot's observation is, in order.
    #[classattr]
    fn observation_fields() -> Vec<&'static str> {
        OBSERVATION_FIELDS.to_vec()
    }

    /// What each value of a robot's action is, in order.
    #[classattr]
    fn action_fields() -> Vec<&'static str> {
        ACTION_FIELDS.to_vec()
    }

    fn __repr__(&self) -> PyResult<String> {
        Ok(format!("{:?}", &*self.env()?))
    }
}
