//! `antcov experiment --log-dir DIR`: an MCAP log of each physics trial (or of trial 0 of
//! each part), `DIR/NAME/PART-tNNNN.mcap`, each made by its trial alone, so the files do
//! not depend on the thread count.

use std::collections::BTreeSet;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, PoisonError};

use ant_sim::experiments::{TrialLog, TrialLogs};
use ant_sim::scenario::Scenario;
use ant_sim::sim::{Event, Recorder, Simulation, StopReason};

use crate::error::Usage;
use ant_log::writer::{LogFile, end_reason};
use ant_log::{LogOptions, McapLog};

/// Which trials `--log-dir` logs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum LogTrials {
    /// Every trial.
    All,
    /// Trial 0 of each part.
    First,
}

/// What the logs of an experiment were: files written and failures.
#[derive(Debug, Default)]
struct Written {
    files: Vec<PathBuf>,
    /// Paths handed out (a second part with the same name gets a suffix).
    taken: BTreeSet<PathBuf>,
    errors: Vec<String>,
}

/// The [`TrialLogs`] of one experiment.
#[derive(Debug)]
pub struct ExperimentLogs {
    dir: PathBuf,
    trials: LogTrials,
    topics: Vec<String>,
    rates: Vec<String>,
    force: bool,
    written: Arc<Mutex<Written>>,
}

/// Checks `--log-topics` and `--log-rate` before anything runs (each world's own time step
/// is checked again when its trials start).
pub fn check_flags(topics: &[String], rates: &[String]) -> anyhow::Result<()> {
    LogOptions::from_flags(topics, rates, ant_sim::world::schema::DEFAULT_DT)?;
    Ok(())
}

/// Creates `DIR/NAME`, refusing one that holds files unless `force`.
pub fn prepare(dir: &Path, name: &str, force: bool) -> anyhow::Result<PathBuf> {
    let d = dir.join(name);
    if !force
        && let Ok(mut entries) = std::fs::read_dir(&d)
        && entries.next().is_some()
    {
        return Err(Usage(format!(
            "--log-dir: {} holds files: pass --force to overwrite them, or choose another --log-dir",
            d.display()
        ))
        .into());
    }
    std::fs::create_dir_all(&d)
        .map_err(|e| anyhow::anyhow!("--log-dir: cannot create {}: {e}", d.display()))?;
    crate::output_file::check_writable(&d.join("probe"))
        .map_err(|e| anyhow::anyhow!("--log-dir: cannot write to {}: {e}", d.display()))?;
    Ok(d)
}

impl ExperimentLogs {
    /// Logs into `dir` (made by [`prepare`]).
    pub fn new(
        dir: PathBuf,
        trials: LogTrials,
        topics: &[String],
        rates: &[String],
        force: bool,
    ) -> Self {
        Self {
            dir,
            trials,
            topics: topics.to_vec(),
            rates: rates.to_vec(),
            force,
            written: Arc::default(),
        }
    }

    /// The files written, by name, and what failed.
    pub fn into_outcome(self) -> (Vec<PathBuf>, Vec<String>) {
        let mut w =
            std::mem::take(&mut *self.written.lock().unwrap_or_else(PoisonError::into_inner));
        w.files.sort();
        (w.files, w.errors)
    }

    fn open(&self, label: &str, scenario: &Scenario) -> anyhow::Result<Box<dyn TrialLog>> {
        let options =
            LogOptions::from_flags(&self.topics, &self.rates, scenario.world().spec().run.dt)?;
        let path = {
            let mut w = self.written.lock().unwrap_or_else(PoisonError::into_inner);
            let base = slug(label);
            let mut part = base.clone();
            let mut n = 2;
            let name = |part: &str| {
                self.dir
                    .join(format!("{part}-t{:04}.mcap", scenario.trial()))
            };
            // Another part of the same name already logged this trial index: number it.
            while w.taken.contains(&name(&part)) {
                part = format!("{base}-{n}");
                n += 1;
            }
            let p = name(&part);
            w.taken.insert(p.clone());
            p
        };
        crate::output_file::refuse_special_log("--log-dir", &path)?;
        let (file, writer) = LogFile::create(&path, self.force)?;
        let log = McapLog::create(writer, scenario, &options)?;
        Ok(Box::new(OneTrial {
            log,
            file,
            written: Arc::clone(&self.written),
        }))
    }
}

impl TrialLogs for ExperimentLogs {
    fn start(&self, label: &str, scenario: &Scenario) -> Option<Box<dyn TrialLog>> {
        if self.trials == LogTrials::First && scenario.trial() != 0 {
            return None;
        }
        match self.open(label, scenario) {
            Ok(log) => Some(log),
            Err(e) => {
                self.written
                    .lock()
                    .unwrap_or_else(PoisonError::into_inner)
                    .errors
                    .push(format!("{label}, trial {}: {e:#}", scenario.trial()));
                None
            }
        }
    }
}

/// `label` as a file name: lower case, letters and digits, runs of anything else one `-`.
fn slug(label: &str) -> String {
    let mut s = String::new();
    for c in label.chars().flat_map(char::to_lowercase) {
        if c.is_ascii_alphanumeric() {
            s.push(c);
        } else if !s.ends_with('-') {
            s.push('-');
        }
    }
    let s = s.trim_matches('-');
    if s.is_empty() {
        "part".to_owned()
    } else {
        s.to_owned()
    }
}

struct OneTrial {
    log: McapLog<BufWriter<File>>,
    file: LogFile,
    written: Arc<Mutex<Written>>,
}

impl Recorder for OneTrial {
    fn on_begin(&mut self, sim: &Simulation) {
        self.log.on_begin(sim);
    }
    fn on_step(&mut self, sim: &Simulation) {
        self.log.on_step(sim);
    }
    fn on_event(&mut self, sim: &Simulation, event: &Event) {
        self.log.on_event(sim, event);
    }
}

impl TrialLog for OneTrial {
    fn finish(self: Box<Self>, sim: &Simulation, reason: StopReason) {
        let Self { log, file, written } = *self;
        let path = file.path().to_owned();
        let done = log
            .finish(sim, &end_reason(reason))
            .and_then(|w| file.commit(w));
        let mut w = written.lock().unwrap_or_else(PoisonError::into_inner);
        match done {
            Ok(p) => w.files.push(p),
            Err(e) => w.errors.push(format!("{}: {e:#}", path.display())),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn part_labels_become_file_names() {
        assert_eq!(slug("pen, 1 robot"), "pen-1-robot");
        assert_eq!(slug("Kidnap (after 100 s)"), "kidnap-after-100-s");
        assert_eq!(slug("k = 170"), "k-170");
        assert_eq!(slug("—"), "part");
    }
}
