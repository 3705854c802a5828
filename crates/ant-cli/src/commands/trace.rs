//! `antcov sim --trace FILE`: the robots' poses of one trial as CSV, so a run can be
//! looked at (plotted with numpy, replayed) without writing code against the engine.
//!
//! The file is written under a temporary name beside `FILE` (see [`crate::output_file`])
//! and renamed into place when the trial ends, also when Ctrl-C or SIGTERM stops it.
//! Rows go to disk in whole-row blocks, so after SIGKILL the temporary file holds only
//! complete rows; a failed write is cut back to the last complete row. `FILE` must not
//! exist: antcov never overwrites what the user has.

use std::fmt::Write as _;
use std::io::{Seek, Write};
use std::path::Path;

use ant_sim::sim::{Recorder, Simulation};

use crate::error::Usage;
use crate::output_file::OutputFile;

/// The CSV header.
pub const HEADER: &str = "time,robot,x,y,heading_deg,covered,coverages";

/// Rows are written to disk once this many bytes of them are pending.
const BLOCK: usize = 64 << 10;

/// Writes every robot's pose each `every` simulated seconds (the first row at `every`; at
/// most one row per robot and physics step when `every` is shorter than the step).
pub struct Tracer {
    every: f64,
    next: f64,
    out: OutputFile,
    /// Complete rows not yet written.
    pending: String,
    /// Bytes of complete rows in the file.
    written: u64,
    /// The first write error; the run goes on without the trace and it is reported at
    /// the end.
    error: Option<std::io::Error>,
}

impl Tracer {
    /// Starts writing `path` (an error if it exists or cannot be created there), a row
    /// per robot every `every` (> 0) seconds.
    pub fn create(path: &Path, every: f64) -> anyhow::Result<Self> {
        crate::output_file::refuse_special_log("--trace", path)?;
        if path.symlink_metadata().is_ok() {
            return Err(exists(path));
        }
        let out = OutputFile::create(path).map_err(|e| {
            anyhow::anyhow!("--trace {}: cannot create the file: {e}", path.display())
        })?;
        Ok(Self {
            every,
            next: every,
            out,
            pending: format!("{HEADER}\n"),
            written: 0,
            error: None,
        })
    }

    /// Writes the pending rows and renames the file into place; the first error of the
    /// whole run, if any (the file is then removed).
    pub fn finish(mut self) -> anyhow::Result<()> {
        let path = self.out.path().to_owned();
        let cannot =
            |e: std::io::Error| anyhow::anyhow!("--trace {}: cannot write: {e}", path.display());
        if self.error.is_none() {
            self.flush();
        }
        if let Some(e) = self.error.take() {
            return Err(cannot(e));
        }
        self.out.commit_new().map_err(|e| match e.kind() {
            std::io::ErrorKind::AlreadyExists => exists(&path),
            _ => cannot(e),
        })
    }

    /// Writes the pending rows; on an error, cuts the file back to its complete rows and
    /// keeps the error.
    fn flush(&mut self) {
        let file = self.out.file();
        match file.write_all(self.pending.as_bytes()) {
            Ok(()) => self.written += self.pending.len() as u64,
            Err(e) => {
                // A partial write may have left half a row: cut back to the last whole
                // one (best effort: the file is removed at the end anyway).
                let _ = file
                    .set_len(self.written)
                    .and_then(|()| file.seek(std::io::SeekFrom::Start(self.written)));
                self.error = Some(e);
            }
        }
        self.pending.clear();
    }

    fn push_rows(&mut self, sim: &Simulation) {
        let coverage = sim.coverage();
        let (covered, done) = (coverage.covered_fraction(), coverage.completed());
        for (id, p) in sim.poses() {
            let _ = writeln!(
                self.pending,
                "{:.3},{},{:.4},{:.4},{:.2},{:.5},{}",
                sim.time(),
                id.0,
                p.x,
                p.y,
                p.heading.to_degrees(),
                covered,
                done
            );
        }
    }
}

fn exists(path: &Path) -> anyhow::Error {
    Usage(format!(
        "--trace {}: the file exists; antcov does not overwrite it (remove it or choose \
         another name)",
        path.display()
    ))
    .into()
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
        if self.error.is_some() {
            return;
        }
        self.push_rows(sim);
        if self.pending.len() >= BLOCK {
            self.flush();
        }
    }
}
