//! What an experiment is run with: how many trials from which seed on how many threads,
//! the `--set` settings of its worlds, whom to tell about progress, which trials to
//! record and when to stop.

use std::sync::atomic::{AtomicBool, Ordering};

use crate::monte_carlo::Plan;
use crate::scenario::Scenario;
use crate::sim::{Recorder, Simulation, StopReason};
use crate::world::{Setting, World, WorldError};

use super::report::{Parameter, Settings};
use super::trial_source::TrialSource;

/// Told how an experiment advances, from worker threads: a progress bar, a log, a
/// server's status channel. Every method has an empty default, and `()` ignores all.
pub trait Observer: Sync {
    /// A part (one rule, variant or world of the experiment) starts `trials` trials.
    fn part_started(&self, _label: &str, _trials: u64) {}
    /// A physics part starts `trials` trials of at most `seconds` simulated seconds each;
    /// [`Observer::simulated`] then tells how far they are. By default, `part_started`.
    fn physics_part_started(&self, label: &str, trials: u64, _seconds: f64) {
        self.part_started(label, trials);
    }
    /// A physics trial of the running part advanced by `seconds` whole simulated seconds
    /// (from the thread that runs it); a trial that ends before its cap reports the rest
    /// of it as it ends, so each trial adds up to its cap, rounded up.
    fn simulated(&self, _seconds: u64) {}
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

/// The setting (`key`, `value`) with which the experiments of sections VII–VIII run the
/// simulated Pebbles the paper ran in TeamBots: trails of drops sensed by a 2-D field
/// (section VIII: "drops of a fluorescence or phosphorescence substance"). The pen stays
/// the default of every world file and of sections IV–VI.
pub const SIMULATED_PEBBLES: [&str; 2] = ["trail.kind", "drops"];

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
    /// Where the trials' outcomes come from: simulated here (the default), or a block of
    /// them simulated and kept, or all taken from blocks run apart ([`super::blocks`]).
    pub source: TrialSource<'a>,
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
            source: TrialSource::Local,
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

    /// The bundled world `name` as the simulated Pebbles of sections VII–VIII sees it:
    /// with the drop trail model ([`SIMULATED_PEBBLES`]) unless the settings say otherwise
    /// (`--set trail.kind=pen` runs the physical Pebbles' pen and proximeters instead),
    /// then [`Self::settings`].
    pub fn simulated_pebbles_world(&self, name: &str) -> Result<World, WorldError> {
        let mut settings = Vec::with_capacity(self.settings.len() + 1);
        settings.push(Setting {
            key: SIMULATED_PEBBLES[0].to_owned(),
            value: toml::Value::String(SIMULATED_PEBBLES[1].to_owned()),
        });
        settings.extend_from_slice(self.settings);
        World::bundled_with(name, &settings)
    }

    /// The trail model of [`Self::simulated_pebbles_world`]: `"drops"`, or what the
    /// settings chose, for reports.
    pub fn simulated_pebbles_trail(&self) -> String {
        self.settings
            .iter()
            .rev()
            .find(|s| s.key == SIMULATED_PEBBLES[0])
            .map_or_else(
                || SIMULATED_PEBBLES[1].to_owned(),
                |s| {
                    s.value
                        .as_str()
                        .map_or_else(|| s.value.to_string(), str::to_owned)
                },
            )
    }

    /// The report parameter naming the trail model of [`Self::simulated_pebbles_world`].
    pub fn trail_parameter(&self) -> Parameter {
        Parameter::new(
            "trail model",
            self.simulated_pebbles_trail(),
            "paper VII-VIII ran a simulated Pebbles whose trails are drops sensed by a 2-D \
             field; --set trail.kind=pen runs the physical Pebbles' pen instead",
        )
    }

    /// Whether the run was interrupted.
    pub fn stopped(&self) -> bool {
        self.stop.load(Ordering::Relaxed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trail::TrailKind;

    #[test]
    fn sections_vii_viii_run_drops_unless_set_and_the_rest_keep_the_pen() {
        let stop = AtomicBool::new(false);
        let ctx = Context::new(1, &stop);
        let kind = |w: World| w.spec().trail.kind();
        assert_eq!(
            kind(ctx.simulated_pebbles_world("arena-2x2.5").unwrap()),
            TrailKind::Drops
        );
        assert_eq!(kind(ctx.world("arena-2x2.5").unwrap()), TrailKind::Pen);
        assert_eq!(ctx.simulated_pebbles_trail(), "drops");
        let pen: [Setting; 1] = ["trail.kind=pen".parse().unwrap()];
        let ctx = Context {
            settings: &pen,
            ..Context::new(1, &stop)
        };
        assert_eq!(
            kind(ctx.simulated_pebbles_world("terrain-10x10").unwrap()),
            TrailKind::Pen
        );
        assert_eq!(ctx.simulated_pebbles_trail(), "pen");
        assert_eq!(ctx.trail_parameter().value, "pen");
        // A bad kind is refused with the setting named.
        let ink: [Setting; 1] = ["trail.kind=ink".parse().unwrap()];
        let ctx = Context {
            settings: &ink,
            ..Context::new(1, &stop)
        };
        let e = ctx.simulated_pebbles_world("arena-2x2.5").unwrap_err();
        assert!(e.to_string().contains("trail.kind"), "{e}");
    }
}
