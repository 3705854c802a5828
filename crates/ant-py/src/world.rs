//! Worlds and scenarios: `antcov.World` and `antcov.Scenario`.

use std::sync::Arc;

use ant_sim::scenario::Scenario;
use ant_sim::world::schema::{ControllerKind, TrailSharing};
use ant_sim::world::{self, BUNDLED, Setting, World, WorldSpec};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString, PyTuple};

use crate::convert::in_range;
use crate::convert::{from_py, to_py};
use crate::errors::{Error, value_error};

/// `set=`: a dict `{key: value}` (values as Python numbers, bools, strings, lists) or a
/// list of `"key=value"` strings, as `--set` takes them.
pub(crate) fn settings(set: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<Setting>> {
    let Some(set) = set else {
        return Ok(Vec::new());
    };
    if let Ok(d) = set.cast::<PyDict>() {
        let mut out = Vec::with_capacity(d.len());
        for (k, v) in d.iter() {
            let key: String = k
                .extract()
                .map_err(|_| value_error("set", "keys must be strings"))?;
            let mut s: Setting = format!("{key}=0")
                .parse()
                .map_err(|e: String| value_error("set", e))?;
            let json: serde_json::Value = from_py(&json_value(&v)?, "set")?;
            s.value = toml::Value::try_from(json)
                .map_err(|e| value_error("set", format!("{key}: {e}")))?;
            out.push(s);
        }
        return Ok(out);
    }
    if let Ok(l) = set.cast::<PyList>() {
        return l
            .iter()
            .map(|item| {
                let text: String = item
                    .extract()
                    .map_err(|_| value_error("set", "expected \"key=value\" strings"))?;
                text.parse().map_err(|e: String| value_error("set", e))
            })
            .collect();
    }
    Err(pyo3::exceptions::PyTypeError::new_err(
        "set: expected a dict {key: value} or a list of \"key=value\" strings",
    ))
}

/// A Python value wrapped so that [`from_py`] reads it as JSON even when it is a string.
fn json_value<'py>(v: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    if v.is_instance_of::<PyString>() {
        v.py().import("json")?.call_method1("dumps", (v,))
    } else {
        Ok(v.clone())
    }
}

/// A world given as a name or path (loaded with `set`) or as an `antcov.World`.
pub(crate) fn world_arg(
    obj: &Bound<'_, PyAny>,
    set: Option<&Bound<'_, PyAny>>,
) -> PyResult<Arc<World>> {
    if let Ok(w) = obj.cast::<PyWorld>() {
        if set.is_some_and(|s| !s.is_none()) {
            return Err(value_error(
                "set",
                "settings apply when loading: pass a world name or path, or use World.load(..., set=...)",
            ));
        }
        return Ok(Arc::clone(&w.get().inner));
    }
    let name: std::path::PathBuf = obj.extract().map_err(|_| {
        pyo3::exceptions::PyTypeError::new_err(
            "world: expected a bundled world's name, a path or an antcov.World",
        )
    })?;
    let settings = settings(set.filter(|s| !s.is_none()))?;
    let w = world::resolve_with(&name.to_string_lossy(), &settings).map_err(Error::from)?;
    Ok(Arc::new(w))
}

/// The world with `antcov sim`'s overrides: robot count, controller, trail sharing.
pub(crate) fn configured(
    obj: &Bound<'_, PyAny>,
    set: Option<&Bound<'_, PyAny>>,
    robots: Option<i128>,
    controller: Option<&str>,
    trails: Option<&str>,
) -> PyResult<Arc<World>> {
    let spec = ant_sim::runs::sim::SimSpec {
        robots: robots
            .map(|n| in_range("robots", n, 1, i128::from(u32::MAX)).map(|n| n as u32))
            .transpose()?,
        controller: controller.map(controller_kind).transpose()?,
        trails: trails.map(trail_sharing).transpose()?,
        ..Default::default()
    };
    Ok(spec.configure(world_arg(obj, set)?).map_err(Error::from)?)
}

/// `"shared"` or `"private"`.
pub(crate) fn trail_sharing(t: &str) -> PyResult<TrailSharing> {
    match t {
        "shared" => Ok(TrailSharing::Shared),
        "private" => Ok(TrailSharing::Private),
        t => Err(value_error(
            "trails",
            format!("{t:?}: expected \"shared\" or \"private\""),
        )),
    }
}

/// `"pebbles"`, `"no-trails"` or `"external"`.
pub(crate) fn controller_kind(c: &str) -> PyResult<ControllerKind> {
    match c {
        "pebbles" => Ok(ControllerKind::Pebbles),
        "no-trails" => Ok(ControllerKind::NoTrails),
        "external" => Ok(ControllerKind::External),
        c => Err(value_error(
            "controller",
            format!("{c:?}: expected \"pebbles\", \"no-trails\" or \"external\""),
        )),
    }
}

/// The names of the bundled worlds.
#[pyfunction]
pub fn bundled_worlds() -> Vec<&'static str> {
    BUNDLED.iter().map(|(name, _)| *name).collect()
}

/// A validated world: terrain, robots, coverage rule, faults, run parameters and models.
#[pyclass(name = "World", module = "antcov._native", frozen)]
pub struct PyWorld {
    pub(crate) inner: Arc<World>,
}

#[pymethods]
impl PyWorld {
    /// Loads a bundled world by name or a world file by path, with `set` applied
    /// (a dict `{key: value}` or a list of `"key=value"` strings).
    #[staticmethod]
    #[pyo3(signature = (name_or_path, set = None))]
    fn load(name_or_path: &Bound<'_, PyAny>, set: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        if name_or_path.cast::<PyWorld>().is_ok() {
            return Err(pyo3::exceptions::PyTypeError::new_err(
                "name_or_path: expected a name or a path",
            ));
        }
        Ok(Self {
            inner: world_arg(name_or_path, set)?,
        })
    }

    /// A world from its spec dict (the JSON shape of `spec()`).
    #[staticmethod]
    #[pyo3(signature = (spec, origin = "<python>"))]
    fn from_spec(spec: &Bound<'_, PyAny>, origin: &str) -> PyResult<Self> {
        let spec: WorldSpec = from_py(spec, "spec")?;
        Ok(Self {
            inner: Arc::new(World::from_spec(spec, origin).map_err(Error::from)?),
        })
    }

    /// Where the world came from: a path or `<bundled NAME>`.
    #[getter]
    fn origin(&self) -> &str {
        self.inner.origin()
    }

    /// Number of robots a run starts with.
    #[getter]
    fn robot_count(&self) -> usize {
        self.inner.robot_count()
    }

    /// The resolved world as a dict (every default filled in).
    fn spec<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, self.inner.spec())
    }

    /// The same world with `n` robots (extra ones placed at random), `controller`
    /// (`"pebbles"` or `"no-trails"`) and `trails` (`"shared"` or `"private"`), as
    /// `antcov sim --robots/--controller/--trails` do.
    #[pyo3(signature = (robots = None, controller = None, trails = None))]
    fn with_options(
        slf: &Bound<'_, Self>,
        robots: Option<i128>,
        controller: Option<&str>,
        trails: Option<&str>,
    ) -> PyResult<Self> {
        Ok(Self {
            inner: configured(slf.as_any(), None, robots, controller, trails)?,
        })
    }

    fn __repr__(&self) -> String {
        format!(
            "World({:?}, robots={})",
            self.inner.origin(),
            self.inner.robot_count()
        )
    }
}

/// What a run is: the resolved world, the master seed and the trial index.
#[pyclass(name = "Scenario", module = "antcov._native", frozen)]
pub struct PyScenario {
    pub(crate) inner: Scenario,
}

#[pymethods]
impl PyScenario {
    /// Trial `trial` of `world` (an `antcov.World`, a bundled name or a path) under
    /// master seed `seed` (default: the world's `run.seed`).
    #[new]
    #[pyo3(signature = (world, seed = None, trial = 0))]
    fn new(world: &Bound<'_, PyAny>, seed: Option<i128>, trial: i128) -> PyResult<Self> {
        let world = world_arg(world, None)?;
        let seed = match seed {
            Some(s) => in_range("seed", s, 0, i128::from(u64::MAX))?,
            None => world.spec().run.seed,
        };
        let trial = in_range("trial", trial, 0, i128::from(u64::MAX))?;
        Ok(Self {
            inner: Scenario::new(world, seed, trial),
        })
    }

    /// As JSON (the Rust `Scenario`'s serde form).
    fn to_json(&self) -> PyResult<String> {
        Ok(self.inner.to_json().map_err(Error::from)?)
    }

    /// From JSON written by `to_json` (here or by the Rust library), validated.
    #[staticmethod]
    fn from_json(text: &str) -> PyResult<Self> {
        Ok(Self {
            inner: Scenario::from_json(text).map_err(Error::from)?,
        })
    }

    /// As TOML.
    fn to_toml(&self) -> PyResult<String> {
        Ok(self.inner.to_toml().map_err(Error::from)?)
    }

    /// From TOML written by `to_toml`, validated.
    #[staticmethod]
    fn from_toml(text: &str) -> PyResult<Self> {
        Ok(Self {
            inner: Scenario::from_toml(text).map_err(Error::from)?,
        })
    }

    /// The same world and seed, trial `trial`.
    fn with_trial(&self, trial: i128) -> PyResult<Self> {
        let trial = in_range("trial", trial, 0, i128::from(u64::MAX))?;
        Ok(Self {
            inner: self.inner.with_trial(trial),
        })
    }

    /// The resolved world.
    #[getter]
    fn world(&self) -> PyWorld {
        PyWorld {
            inner: Arc::clone(self.inner.world_arc()),
        }
    }

    /// Master seed.
    #[getter]
    fn seed(&self) -> u64 {
        self.inner.seed()
    }

    /// Trial index.
    #[getter]
    fn trial(&self) -> u64 {
        self.inner.trial()
    }

    /// The seed every random stream of this trial derives from.
    #[getter]
    fn trial_seed(&self) -> u64 {
        self.inner.trial_seed()
    }

    /// A stable hash of the serialised scenario.
    fn hash(&self) -> PyResult<u64> {
        Ok(self.inner.hash().map_err(Error::from)?)
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
        let py = slf.py();
        let json = slf.get().to_json()?;
        let from_json = py.get_type::<PyScenario>().getattr("from_json")?;
        PyTuple::new(py, [from_json, PyTuple::new(py, [json])?.into_any()])
    }

    fn __repr__(&self) -> String {
        format!(
            "Scenario({:?}, seed={}, trial={})",
            self.inner.world().origin(),
            self.inner.seed(),
            self.inner.trial()
        )
    }
}
