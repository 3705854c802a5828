//! Physics simulation of trail-laying ant robots and Monte Carlo over seeded trials.
//!
//! - [`scenario`]: the one serialisable run input — the resolved world, the seed and the
//!   trial index — from which every [`sim::Simulation`] is built.
//! - [`command`]: every run-time change as plain data, applied by
//!   [`sim::Simulation::apply`] and recorded as an event, so runs replay exactly.
//! - [`field`]: the range checks shared by world files, scenarios and commands.
//! - [`experiments`]: the paper's experiments by name, each returning a typed report.
//! - [`geometry`]: points, poses, wall segments in metres (world frame).
//! - [`monte_carlo`]: trials on rayon from per-trial seeds, identical for any thread
//!   count, and the per-coverage summary every command prints.
//! - [`physics`]: the rapier2d world of walls and velocity-driven robot bodies.
//! - [`wall_grid`]: the static walls in a grid of cells, built once per world, that the
//!   IR rays are cast against.
//! - [`runs`]: grid and physics Monte Carlo runs as values — a spec of every input, checked
//!   once, and the report every front door prints.
//! - [`robot`]: the simulated Pebbles III's body, tracks and rangers as parameters, its
//!   footprint and its id in a run.
//! - [`sim`]: the runner — one trial stepped in simulated time until a stop rule holds,
//!   its structured events and the recorders that watch it.
//! - [`fault`]: runtime faults (kidnap, erase, faint pen, failure, sensor noise).
//! - [`stuck`]: stuck detection: a robot that stays near one spot for a whole window.
//! - [`schema`]: the world file as written, serde types mirroring the TOML (also
//!   `world::schema`); with `terrain`, the resolved walls, the types the lower modules
//!   (faults, commands, patches) share with [`world`].
//! - [`world`]: world files (`worlds/*.toml`): terrain, start poses, coverage rule,
//!   faults, run parameters; loading, validation with file:line:field errors, `check`.
//! - [`patches`]: coverage patches, which count and why, and the per-step body sweep.
//! - [`trail`]: the trail raster, the pen that lays trails, the proximeters that sense
//!   them and the cleaning areas that remove them (paper sections IV, VI-B, VIII); pure,
//!   no physics.
//! - [`vector`]: the step API of learning code: one simulation driven by checked actions a
//!   control period at a time, and many stepped together on a thread pool.

// Shipped code reports bad input as an error, never a panic; unit tests may unwrap.
#![cfg_attr(not(test), deny(clippy::unwrap_used, clippy::expect_used))]

pub mod command;
pub mod experiments;
pub mod fault;
pub mod field;
pub mod geometry;
pub mod monte_carlo;
pub mod patches;
pub mod physics;
pub mod robot;
pub mod runs;
pub mod scenario;
pub mod schema;
pub mod sim;
pub mod stuck;
pub(crate) mod terrain;
pub mod trail;
pub mod vector;
pub mod wall_grid;
pub mod world;
