//! Tests of ant-core through its public API, one module per area; each module's own
//! overview says what it covers.

mod controller_figure4;
mod grid_batch;
mod grid_faults;
mod grid_properties;
mod grid_statistics;
