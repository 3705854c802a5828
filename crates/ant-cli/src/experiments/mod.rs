//! How `antcov experiment` renders what [`ant_sim::experiments`] measures: [`output`]
//! turns a report into a table, JSON, CSV and Markdown, [`plot`] into a PNG, and
//! [`progress`] draws the progress bars of a running experiment.

pub mod logs;
pub mod output;
pub mod plot;
pub mod progress;
