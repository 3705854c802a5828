//! The Pebbles controller on its own (`antcov.Controller`): readings in, a command out,
//! for a Python loop, another simulator or a real robot.

use ant_core::controller::{Baseline, Bump, Command, Controller, Pebbles, PebblesParams, Readings};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{from_py, to_py};
use crate::errors::value_error;
use crate::world::controller_kind;

/// Readings from a dict `{"ir": [6 × float | None], "left_trail": int, "right_trail": int,
/// "bump": None | float (radians, counter-clockwise from forward) | "unknown"}`; missing
/// keys read as nothing sensed.
pub(crate) fn readings_from(d: &Bound<'_, PyAny>) -> PyResult<Readings> {
    let d = d.cast::<PyDict>().map_err(|_| {
        pyo3::exceptions::PyTypeError::new_err(
            "readings: expected a dict with ir, left_trail, right_trail, bump",
        )
    })?;
    let mut r = Readings::default();
    if let Some(ir) = d.get_item("ir")? {
        let ir: Vec<Option<f64>> = ir
            .extract()
            .map_err(|_| value_error("readings[\"ir\"]", "expected 6 floats or None"))?;
        if ir.len() != 6 {
            return Err(value_error(
                "readings[\"ir\"]",
                format!("{} ranges: expected 6", ir.len()),
            ));
        }
        for (slot, v) in r.ir.iter_mut().zip(ir) {
            *slot = v.filter(|x| !x.is_nan());
        }
    }
    let count = |key: &str| -> PyResult<u8> {
        match d.get_item(key)? {
            None => Ok(0),
            Some(v) => {
                let n: i64 = v
                    .extract()
                    .map_err(|_| value_error(&format!("readings[{key:?}]"), "expected an int"))?;
                if (0..=4).contains(&n) {
                    Ok(n as u8)
                } else {
                    Err(value_error(
                        &format!("readings[{key:?}]"),
                        format!("{n} is out of range: expected 0..=4"),
                    ))
                }
            }
        }
    };
    r.left_trail = count("left_trail")?;
    r.right_trail = count("right_trail")?;
    r.bump = match d.get_item("bump")? {
        None => None,
        Some(b) if b.is_none() => None,
        Some(b) => match b.extract::<f64>() {
            Ok(a) => Some(Bump::At(a)),
            Err(_) if b.extract::<String>().is_ok_and(|s| s == "unknown") => Some(Bump::Unknown),
            Err(_) => {
                return Err(value_error(
                    "readings[\"bump\"]",
                    "expected None, an angle in radians or \"unknown\"",
                ));
            }
        },
    };
    Ok(r)
}

/// Readings as the dict [`readings_from`] reads.
pub(crate) fn readings_to<'py>(py: Python<'py>, r: &Readings) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("ir", r.ir.to_vec())?;
    d.set_item("left_trail", r.left_trail)?;
    d.set_item("right_trail", r.right_trail)?;
    match r.bump {
        None => d.set_item("bump", py.None())?,
        Some(Bump::At(a)) => d.set_item("bump", a)?,
        Some(Bump::Unknown) => d.set_item("bump", "unknown")?,
    }
    Ok(d)
}

/// A command as `{"heading": float, "speed": float, "reverse": bool}`.
pub(crate) fn command_to<'py>(py: Python<'py>, c: &Command) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("heading", c.heading)?;
    d.set_item("speed", c.speed)?;
    d.set_item("reverse", c.reverse)?;
    Ok(d)
}

/// A command from a dict `{"heading", "speed", "reverse"}` or a tuple
/// `(heading, speed, reverse)`.
pub(crate) fn command_from(obj: &Bound<'_, PyAny>) -> PyResult<Command> {
    if let Ok(d) = obj.cast::<PyDict>() {
        let get = |k: &str| d.get_item(k);
        let heading: f64 = get("heading")?.map_or(Ok(0.0), |v| v.extract())?;
        let speed: f64 = get("speed")?.map_or(Ok(0.0), |v| v.extract())?;
        let reverse: bool = get("reverse")?.map_or(Ok(false), |v| v.is_truthy())?;
        return Ok(Command {
            heading,
            speed,
            reverse,
        });
    }
    let (heading, speed, reverse): (f64, f64, Bound<'_, PyAny>) = obj.extract().map_err(|_| {
        pyo3::exceptions::PyTypeError::new_err(
            "command: expected {\"heading\", \"speed\", \"reverse\"} or (heading, speed, reverse)",
        )
    })?;
    Ok(Command {
        heading,
        speed,
        reverse: reverse.is_truthy()?,
    })
}

/// The Pebbles controller (or the no-trails baseline): one `tick` per control period
/// (0.2 s), readings in, command out. `params` is the world file's `[controller]`
/// table as a dict (missing keys take the paper's values).
#[pyclass(name = "Controller", module = "antcov._native")]
pub struct PyController {
    inner: Box<dyn Controller + Send + Sync>,
    params: PebblesParams,
}

#[pymethods]
impl PyController {
    #[new]
    #[pyo3(signature = (params = None, kind = "pebbles"))]
    fn new(params: Option<&Bound<'_, PyAny>>, kind: &str) -> PyResult<Self> {
        let params: PebblesParams = match params {
            Some(p) => from_py(p, "params")?,
            None => PebblesParams::default(),
        };
        let bad = |e: ant_core::CoreError| value_error("params", e);
        let inner: Box<dyn Controller + Send + Sync> = match controller_kind(kind)? {
            ant_sim::world::schema::ControllerKind::Pebbles => {
                Box::new(Pebbles::new(params.clone()).map_err(bad)?)
            }
            ant_sim::world::schema::ControllerKind::NoTrails => {
                Box::new(Baseline::new(params.clone()).map_err(bad)?)
            }
            ant_sim::world::schema::ControllerKind::External => {
                return Err(value_error(
                    "kind",
                    "\"external\": a Controller runs \"pebbles\" or \"no-trails\"",
                ));
            }
        };
        Ok(Self { inner, params })
    }

    /// The command for this tick's readings (see `Readings` in the stubs).
    fn tick<'py>(
        &mut self,
        py: Python<'py>,
        readings: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let r = readings_from(readings)?;
        let c = self.inner.tick(&r);
        command_to(py, &c)
    }

    /// Back to the start state.
    fn reset(&mut self) {
        self.inner.reset();
    }

    /// The parameters in use, as a dict.
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.params)
    }
}
