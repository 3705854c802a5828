//! The exception tree: `AntcovError` and one subclass per kind of engine error.

use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;

create_exception!(
    antcov,
    AntcovError,
    PyException,
    "Base class of every antcov error."
);
create_exception!(
    antcov,
    WorldError,
    AntcovError,
    "A world file or setting is invalid."
);
create_exception!(
    antcov,
    ScenarioError,
    AntcovError,
    "A scenario could not be read."
);
create_exception!(
    antcov,
    CommandError,
    AntcovError,
    "A command was refused; nothing changed."
);
create_exception!(antcov, SimError, AntcovError, "A run could not be set up.");
create_exception!(
    antcov,
    LogError,
    AntcovError,
    "An MCAP log could not be written, read or replayed."
);
create_exception!(
    antcov,
    ReplayMismatch,
    LogError,
    "A replay does not reproduce its log; the message names the first difference."
);

/// Adds the exception classes to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("AntcovError", py.get_type::<AntcovError>())?;
    m.add("WorldError", py.get_type::<WorldError>())?;
    m.add("ScenarioError", py.get_type::<ScenarioError>())?;
    m.add("CommandError", py.get_type::<CommandError>())?;
    m.add("SimError", py.get_type::<SimError>())?;
    m.add("LogError", py.get_type::<LogError>())?;
    m.add("ReplayMismatch", py.get_type::<ReplayMismatch>())?;
    Ok(())
}

/// An engine error as the Python exception of its kind (the orphan rule forbids
/// `From<engine error> for PyErr` here, so conversions go through this newtype).
pub struct Error(pub PyErr);

impl From<Error> for PyErr {
    fn from(e: Error) -> Self {
        e.0
    }
}

impl From<ant_sim::world::WorldError> for Error {
    fn from(e: ant_sim::world::WorldError) -> Self {
        Self(WorldError::new_err(e.to_string()))
    }
}

impl From<ant_sim::scenario::ScenarioError> for Error {
    fn from(e: ant_sim::scenario::ScenarioError) -> Self {
        Self(ScenarioError::new_err(e.to_string()))
    }
}

impl From<ant_sim::command::CommandError> for Error {
    fn from(e: ant_sim::command::CommandError) -> Self {
        Self(CommandError::new_err(e.to_string()))
    }
}

impl From<ant_sim::sim::SimError> for Error {
    fn from(e: ant_sim::sim::SimError) -> Self {
        match e {
            ant_sim::sim::SimError::World(w) => w.into(),
            other => Self(SimError::new_err(other.to_string())),
        }
    }
}

impl From<ant_sim::monte_carlo::MonteCarloError> for Error {
    fn from(e: ant_sim::monte_carlo::MonteCarloError) -> Self {
        Self(SimError::new_err(e.to_string()))
    }
}

impl From<ant_sim::runs::RunError> for Error {
    fn from(e: ant_sim::runs::RunError) -> Self {
        use ant_sim::runs::RunError as E;
        match e {
            E::Spec { field, message } | E::File { field, message } => {
                Self(value_error(field, message))
            }
            E::World(e) => e.into(),
            E::Sim(e) => e.into(),
            E::Scenario(e) => e.into(),
            E::MonteCarlo(e) => e.into(),
            E::Interrupted => Self(pyo3::exceptions::PyKeyboardInterrupt::new_err(
                "interrupted",
            )),
        }
    }
}

impl From<ant_log::LogError> for Error {
    fn from(e: ant_log::LogError) -> Self {
        match e {
            ant_log::LogError::Differs(m) => Self(ReplayMismatch::new_err(m)),
            other => Self(LogError::new_err(other.to_string())),
        }
    }
}

/// A `ValueError` naming the argument: `"{arg}: {message}"`.
pub fn value_error(arg: &str, message: impl std::fmt::Display) -> PyErr {
    pyo3::exceptions::PyValueError::new_err(format!("{arg}: {message}"))
}
