//! Tests of ant-sim through its public API, one module per area; each module's own
//! overview says what it covers.

mod bundled_worlds;
mod pinned;
mod replay;
mod sim_runs;
mod track_slip;
mod trail;
mod world_errors;
