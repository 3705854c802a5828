//! The one step loop: [`Simulation::run`] steps until an [`Until`] says stop, and says
//! why ([`StopReason`]).
//!
//! Every way of advancing a simulation goes through it: trials, the step API, replays and
//! the server each build an [`Until`] (a step to reach, a time cap, coverages, a flag).
//!
//! Checked before every step, in this order: the coverages asked for, the covered
//! fraction asked for, the time cap and the step asked for. Checked after every step: the
//! interrupt flag (one relaxed load). Checked after every whole simulated second (these
//! cost more than they would save every step): the caller's predicate, and the stall rule
//! (no coverage progress, counted in whole seconds, see [`Simulation::last_progress`]).

use std::sync::atomic::{AtomicBool, Ordering};

use serde::{Deserialize, Serialize};

use super::{Recorder, Simulation};

/// When [`Simulation::run`] stops. Runs never hang: there is always a time cap.
#[derive(Clone, Copy)]
pub struct Until<'a> {
    /// Simulated time at which the run stops in any case, seconds.
    pub max_time: f64,
    /// Stop at this physics step (counted from the run's start), if sooner.
    pub at_step: Option<u64>,
    /// Stop once this many coverages have completed.
    pub coverages: Option<usize>,
    /// Stop once the coverage in progress has this covered fraction (0 < f ≤ 1).
    pub covered: Option<f64>,
    /// Stop once the coverage in progress has not gained a patch for this long, seconds.
    pub stall: Option<f64>,
    /// Stop once this holds (checked every simulated second).
    pub when: Option<&'a (dyn Fn(&Simulation) -> bool + Sync)>,
    /// Stop once this is set (checked after every step): Ctrl-C, an aborting caller.
    pub interrupt: Option<&'a AtomicBool>,
}

impl std::fmt::Debug for Until<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Until")
            .field("max_time", &self.max_time)
            .field("at_step", &self.at_step)
            .field("coverages", &self.coverages)
            .field("covered", &self.covered)
            .field("stall", &self.stall)
            .field("when", &self.when.is_some())
            .field("interrupt", &self.interrupt.is_some())
            .finish()
    }
}

impl<'a> Until<'a> {
    /// At simulated time `max_time` (seconds) and not before.
    pub fn time(max_time: f64) -> Self {
        Self {
            max_time,
            at_step: None,
            coverages: None,
            covered: None,
            stall: None,
            when: None,
            interrupt: None,
        }
    }

    /// At physics step `step` (counted from the run's start), with no time cap of its own.
    pub fn at_step(step: u64) -> Self {
        Self {
            at_step: Some(step),
            ..Self::time(f64::INFINITY)
        }
    }

    /// Also once `n` coverages have completed.
    pub fn coverages(mut self, n: Option<usize>) -> Self {
        self.coverages = n;
        self
    }

    /// Also once the coverage in progress has covered `fraction`.
    pub fn covered(mut self, fraction: f64) -> Self {
        self.covered = Some(fraction);
        self
    }

    /// Also once no patch has been gained for `seconds`.
    pub fn stall(mut self, seconds: Option<f64>) -> Self {
        self.stall = seconds;
        self
    }

    /// Also once `predicate` holds.
    pub fn when(mut self, predicate: &'a (dyn Fn(&Simulation) -> bool + Sync)) -> Self {
        self.when = Some(predicate);
        self
    }

    /// Also once `flag` is set.
    pub fn interrupt(mut self, flag: &'a AtomicBool) -> Self {
        self.interrupt = Some(flag);
        self
    }
}

/// Why [`Simulation::run`] stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// The requested number of coverages completed.
    Coverages,
    /// The coverage in progress reached the requested covered fraction.
    Covered,
    /// The time cap, or the step asked for, was reached first.
    TimeCap,
    /// No coverage progress for the stall time.
    Stalled,
    /// The caller's predicate held.
    Predicate,
    /// The interrupt flag was set.
    Interrupted,
}

impl Simulation {
    /// Steps until `until` says so; `recorder` sees every step and event.
    pub fn run<R: Recorder>(&mut self, until: &Until<'_>, recorder: &mut R) -> StopReason {
        // Compare step counts, not accumulated floats, so the cap is exact.
        let max_steps = ((until.max_time / self.dt).round().max(0.0) as u64)
            .min(until.at_step.unwrap_or(u64::MAX));
        let per_second = self.per_second;
        let covered = until.covered.unwrap_or(f64::INFINITY);
        loop {
            if until
                .coverages
                .is_some_and(|n| self.coverage.completed() >= n)
            {
                return StopReason::Coverages;
            }
            if self.coverage.covered_fraction() >= covered {
                return StopReason::Covered;
            }
            if self.steps >= max_steps {
                return StopReason::TimeCap;
            }
            self.step_with(recorder);
            if until.interrupt.is_some_and(|f| f.load(Ordering::Relaxed)) {
                return StopReason::Interrupted;
            }
            if self.steps.is_multiple_of(per_second) {
                if until.when.is_some_and(|p| p(self)) {
                    return StopReason::Predicate;
                }
                if until
                    .stall
                    .is_some_and(|t| self.time() - self.last_progress >= t)
                {
                    return StopReason::Stalled;
                }
            }
        }
    }
}
