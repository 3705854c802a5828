//! Plain data across the boundary: engine values with serde shapes become Python dicts
//! and lists of the same JSON shape, and back.

use pyo3::prelude::*;
use pyo3::types::PyString;
use serde::Serialize;
use serde::de::DeserializeOwned;

/// `value` as the Python object of its JSON form.
pub fn to_py<'py>(
    py: Python<'py>,
    value: &(impl Serialize + ?Sized),
) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(value)
        .map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))?;
    py.import("json")?.call_method1("loads", (text,))
}

/// A value from a Python object of its JSON form; `what` names the argument in errors.
pub fn from_py<T: DeserializeOwned>(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<T> {
    let py = obj.py();
    let text = if obj.is_instance_of::<PyString>() {
        obj.extract::<String>()?
    } else {
        py.import("json")?
            .call_method1("dumps", (obj,))
            .map_err(|e| {
                pyo3::exceptions::PyTypeError::new_err(format!(
                    "{what}: expected a dict of JSON values: {e}"
                ))
            })?
            .extract::<String>()?
    };
    serde_json::from_str(&text).map_err(|e| crate::errors::value_error(what, e))
}

/// `v` if it is in `lo..=hi`, else a `ValueError` naming `arg` and the range: a Python
/// int checked before it becomes an engine integer.
pub(crate) fn in_range(arg: &str, v: i128, lo: i128, hi: i128) -> PyResult<u64> {
    if (lo..=hi).contains(&v) {
        u64::try_from(v).map_err(|e| crate::errors::value_error(arg, e))
    } else {
        Err(crate::errors::value_error(
            arg,
            format!("{v} is out of range: expected {lo}..={hi}"),
        ))
    }
}
