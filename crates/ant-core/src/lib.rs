//! The deterministic heart of antcov: what an ant robot *decides*, and how coverage is
//! counted — with no physics, no IO and no threads, so that it runs the same on a real
//! robot, in the rapier2d simulator (`ant-sim`), in Python and in a user's own simulator.
//!
//! - [`rng`]: seeded portable random streams, one per (trial, purpose).
//! - [`controller`]: the Pebbles controller (paper V): readings in, motion command out.
//! - [`grid`]: grids of free and blocked cells, 4- or 8-connectivity, ASCII maps.
//! - [`rules`]: the grid coverage rules (node counting, the paper's modified node counting,
//!   random walk, LRTA*, edge counting, vertex ant walk).
//! - [`grid_sim`]: a multi-robot grid run with shared or private markings.
//! - [`grid_batch`]: many one-robot grid trials stepped together, results as one by one.
//! - [`grid_fault`]: kidnapping, destroyed markings and failing robots in a grid run.
//! - [`coverage`]: cover times of successive coverages, covered fraction, visits, idleness.
//! - [`stats`]: per-coverage summaries of repeated trials (n, mean, std, median, 95 % CI).
//!
//! ```
//! use ant_core::coverage::Coverage;
//! let mut c = Coverage::new(vec![true, true]).unwrap();
//! c.visit(0, 1.0);
//! assert!(c.visit(1, 2.0)); // the first coverage completes at t = 2
//! assert_eq!(c.cover_times(), vec![2.0]);
//! ```

// Shipped code reports bad input as an error, never a panic; unit tests may unwrap.
#![cfg_attr(not(test), deny(clippy::unwrap_used, clippy::expect_used))]

pub mod controller;
pub mod coverage;
pub mod error;
pub mod grid;
pub mod grid_batch;
pub mod grid_fault;
pub mod grid_sim;
pub mod rng;
pub mod rules;
pub mod stats;

pub use error::CoreError;
