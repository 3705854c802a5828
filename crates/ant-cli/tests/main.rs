//! Process tests of the `antcov` binary, one module per area; each module's own overview
//! says what it covers.

mod bad_inputs;
mod cli;
mod damaged_logs;
mod estimates;
mod experiments;
mod logs;
mod memory_guard;
mod serve;
mod serve_foxglove;
mod serve_page;
mod signals;
mod support;
mod write_failures;
