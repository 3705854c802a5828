//! Python bindings of antcov: the native module `antcov._native` of the wheel `antcov`.
//!
//! Thin wrappers over the engine: the grid and physics Monte Carlo runs
//! ([`runs`]), worlds and scenarios ([`world`]), one steppable simulation with its
//! numpy views and external controllers ([`simulation`]), many simulations stepped
//! together for learning code ([`vector`]), and the Pebbles controller on
//! its own ([`controller`]), the paper's experiments by name ([`experiment`]), and MCAP
//! logs read and replayed ([`logs`], over the `ant-log` library the CLI uses). Engine errors become the exception tree of [`errors`];
//! plain data crosses the boundary as JSON-shaped dicts ([`convert`]). Long calls release
//! the GIL and stop on Ctrl-C ([`interrupt`]).
//!
//! The Python package `antcov` (in `python/`) re-exports these with typing stubs.

// Shipped code reports bad input as an error, never a panic; unit tests may unwrap.
#![cfg_attr(not(test), deny(clippy::unwrap_used, clippy::expect_used))]

pub mod controller;
pub mod convert;
pub mod errors;
pub mod experiment;
pub mod interrupt;
pub mod logs;
pub mod runs;
pub mod simulation;
pub mod vector;
pub mod world;

use pyo3::prelude::*;

/// The native module.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    errors::register(m)?;
    m.add_class::<world::PyWorld>()?;
    m.add_class::<world::PyScenario>()?;
    m.add_class::<simulation::PySimulation>()?;
    m.add_class::<vector::PyVectorEnv>()?;
    m.add_class::<controller::PyController>()?;
    m.add_function(wrap_pyfunction!(runs::grid, m)?)?;
    m.add_function(wrap_pyfunction!(runs::sim, m)?)?;
    m.add_function(wrap_pyfunction!(runs::summarize, m)?)?;
    m.add_function(wrap_pyfunction!(runs::merge, m)?)?;
    m.add_function(wrap_pyfunction!(runs::defaults, m)?)?;
    m.add_function(wrap_pyfunction!(logs::info, m)?)?;
    m.add_function(wrap_pyfunction!(logs::replay, m)?)?;
    m.add_function(wrap_pyfunction!(world::bundled_worlds, m)?)?;
    m.add_function(wrap_pyfunction!(experiment::experiment, m)?)?;
    m.add_function(wrap_pyfunction!(experiment::experiments, m)?)?;
    m.add_function(wrap_pyfunction!(experiment::experiment_block, m)?)?;
    m.add_function(wrap_pyfunction!(experiment::assemble_experiment, m)?)?;
    m.add_function(wrap_pyfunction!(experiment::calibrate, m)?)?;
    Ok(())
}
