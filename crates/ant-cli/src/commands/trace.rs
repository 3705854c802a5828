//! `antcov sim --trace FILE`: the robots' poses of one trial as CSV, so a run can be
//! looked at (plotted with numpy, replayed) without writing code against the engine.
//!
//! Rows are written while the trial runs, a line at a time, so a run that is killed
//! leaves every row written so far readable. The file must not exist: antcov never
//! overwrites what the user has.

use std::fs::{File, OpenOptions};
use std::io::{BufWriter, Write};
use std::path::Path;

use ant_sim::sim::{Recorder, Simulation};

use crate::error::Usage;

/// The CSV header.
pub const HEADER: &str = "time,robot,x,y,heading_deg,covered,coverages";

/// Writes every robot's pose each `every` simulated seconds (the first row at `every`; at
/// most one row per robot and physics step when `every` is shorter than the step).
pub struct Tracer {
    every: f64,
    next: f64,
    out: BufWriter<File>,
    /// The first write error; the run goes on and it is reported at the end.
    error: Option<std::io::Error>,
}

impl Tracer {
    /// Creates `path` (an error if it exists or cannot be created) and writes the header.
    pub fn create(path: &Path, every: f64) -> anyhow::Result<Self> {
        if !(every.is_finite() && every > 0.0) {
            return Err(Usage(format!(
                "--trace-every {every} is out of range: expected > 0 seconds"
            ))
            .into());
        }
        let file = OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(path)
            .map_err(|e| match e.kind() {
                std::io::ErrorKind::AlreadyExists => anyhow::Error::from(Usage(format!(
                    "--trace {}: the file exists; antcov does not overwrite it (remove it or \
                     choose another name)",
                    path.display()
                ))),
                _ => anyhow::anyhow!("--trace {}: cannot create the file: {e}", path.display()),
            })?;
        let mut out = BufWriter::new(file);
        writeln!(out, "{HEADER}")?;
        Ok(Self {
            every,
            next: every,
            out,
            error: None,
        })
    }

    /// Flushes the file; the first error of the whole run, if any.
    pub fn finish(mut self) -> std::io::Result<()> {
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        self.out.flush()
    }

    fn write_rows(&mut self, sim: &Simulation) -> std::io::Result<()> {
        let coverage = sim.coverage();
        let (covered, done) = (coverage.covered_fraction(), coverage.completed());
        for (id, p) in sim.poses() {
            writeln!(
                self.out,
                "{:.3},{},{:.4},{:.4},{:.2},{:.5},{}",
                sim.time(),
                id.0,
                p.x,
                p.y,
                p.heading.to_degrees(),
                covered,
                done
            )?;
        }
        Ok(())
    }
}

impl Recorder for Tracer {
    fn on_step(&mut self, sim: &Simulation) {
        let now = sim.time() + 1e-9;
        if now < self.next {
            return;
        }
        while self.next <= now {
            self.next += self.every;
        }
        if self.error.is_none()
            && let Err(e) = self.write_rows(sim)
        {
            self.error = Some(e);
        }
    }
}
