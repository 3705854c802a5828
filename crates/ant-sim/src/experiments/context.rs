//! What an experiment is run with: how many trials from which seed on how many threads,
//! the `--set` settings of its worlds, whom to tell about progress, which trials to
//! record and when to stop.

use std::sync::atomic::{AtomicBool, Ordering};

use crate::monte_carlo::Plan;
use crate::scenario::Scenario;
use crate::sim::{Recorder, Simulation, StopReason};
use crate::world::{Setting, World, WorldError};

use super::report::Settings;

/// Told how an experiment advances, from worker threads: a progress bar, a log, a
/// server's status channel. Every method has an empty default, and `()` ignores all.
pub trait Observer: Sync {
    /// A part (one rule, variant or world of the experiment) starts `trials` trials.
    fn part_started(&self, _label: &str, _trials: u64) {}
    /// One trial of the running part finished (called from the thread that ran it).
    fn trial_finished(&self) {}
    /// The part `label` finished, or stopped after an interrupt.
    fn part_finished(&self, _label: &str) {}
}

impl Observer for () {}

/// Records the physics trials it chooses (an MCAP log per trial, say), from worker
/// threads. `()` records none.
pub trait TrialLogs: Sync {
    /// A recorder for the trial of part `label` that runs `scenario` (its trial index is
    /// `scenario.trial()`), or `None` to leave it unrecorded. Called on the trial's thread
    /// before its first step and before any command.
    fn start(&self, _label: &str, _scenario: &Scenario) -> Option<Box<dyn TrialLog>> {
        None
    }
}

impl TrialLogs for () {}

/// The recorder of one trial: it sees the trial's steps and events, and is finished after
/// its last step (also when an interrupt cut it short).
pub trait TrialLog: Recorder + Send {
    /// The trial stopped at `sim`'s step for `reason`.
    fn finish(self: Box<Self>, sim: &Simulation, reason: StopReason);
}

/// What an experiment is run with.
#[derive(Clone, Copy)]
pub struct Context<'a> {
    /// Trials per part, if given; each experiment has its own default.
    pub trials: Option<u64>,
    /// Master seed.
    pub seed: u64,
    /// Worker threads (0 = one per core). Results do not depend on it.
    pub threads: usize,
    /// The small version CI runs.
    pub quick: bool,
    /// Set to interrupt: trials that have not started are skipped, and the report says
    /// what is missing.
    pub stop: &'a AtomicBool,
    /// Told when parts start and trials finish.
    pub observer: &'a dyn Observer,
    /// Fields changed in every world the experiment loads (`--set`).
    pub settings: &'a [Setting],
    /// Which physics trials to record, and how.
    pub logs: &'a dyn TrialLogs,
}

impl<'a> Context<'a> {
    /// Seed `seed`, each experiment's own number of trials, one thread per core, the full
    /// version, no observer, no settings, no logs; `stop` interrupts.
    pub fn new(seed: u64, stop: &'a AtomicBool) -> Self {
        Self {
            trials: None,
            seed,
            threads: 0,
            quick: false,
            stop,
            observer: &(),
            settings: &[],
            logs: &(),
        }
    }

    /// The Monte Carlo plan for `trials` (the experiment's default, unless [`Self::trials`]).
    pub fn plan(&self, default_trials: u64) -> Plan {
        Plan {
            trials: self.trials.unwrap_or(default_trials),
            seed: self.seed,
            threads: self.threads,
        }
    }

    /// [`Self::trials`] if given, else `full`, or `quick` in the quick version.
    pub fn trials_or(&self, full: u64, quick: u64) -> u64 {
        self.trials.unwrap_or(if self.quick { quick } else { full })
    }

    /// The report's settings for `trials` trials per part.
    pub fn settings(&self, trials: u64) -> Settings {
        Settings {
            seed: self.seed,
            trials,
            quick: self.quick,
            set: self.settings.iter().map(Setting::to_string).collect(),
        }
    }

    /// The bundled world `name` with [`Self::settings`] applied.
    pub fn world(&self, name: &str) -> Result<World, WorldError> {
        World::bundled_with(name, self.settings)
    }

    /// Whether the run was interrupted.
    pub fn stopped(&self) -> bool {
        self.stop.load(Ordering::Relaxed)
    }
}
