//! The paper's results as experiments that anyone can rerun by name
//! (`antcov experiment NAME`): each one runs the simulations behind one claim, compares
//! what it measures with what the paper reports, and hands back a [`Report`] that
//! [`output`] turns into a table, JSON, CSV and Markdown and [`plot`] into a PNG.
//!
//! [`EXPERIMENTS`] is the one list of them (name, the paper's claim, what is checked),
//! read by `--list`, by `all` and by the Markdown summary. An experiment is a plain
//! function from a [`Context`] to a [`Report`]: a new one is a file here and a line in
//! the list. No experiment prints a number it did not measure; a claim it cannot check
//! yet is a check marked "not evaluated" with the reason.

pub mod arena;
pub mod bootstrap;
pub mod cleaning;
pub mod erase;
pub mod factory;
pub mod faint_pen;
pub mod grid_part;
pub mod kidnap;
pub mod no_trails;
pub mod node_counting;
pub mod output;
pub mod peak;
pub mod physics_part;
pub mod plot;
pub mod regular;
pub mod saturation;
pub mod team;
pub mod team_floor;
pub mod terrain;

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use ant_sim::monte_carlo::Plan;
use ant_sim::world::{Setting, World, WorldError};

pub use output::Report;

/// What runs an experiment: everything it reports, it measures.
pub type Runner = fn(&Context) -> anyhow::Result<Report>;

/// One experiment: a claim of the paper and how we check it.
#[derive(Clone, Copy)]
pub struct Spec {
    /// The name users type (`antcov experiment node-counting`).
    pub name: &'static str,
    /// Where the claim is in the paper.
    pub source: &'static str,
    /// What the paper reports.
    pub claim: &'static str,
    /// What the experiment measures and checks.
    pub checks: &'static str,
    /// Runs it.
    pub run: Runner,
}

/// Every experiment, in the order of the paper's results (DESIGN.md section 7).
pub const EXPERIMENTS: &[Spec] = &[
    Spec {
        name: "regular",
        source: "paper VI-A, Fig. 7",
        claim: "2 x 2.5 m arena covered in 320 s, then 329 s and 489 s for coverages 2 and 3",
        checks: "covered fraction vs time; coverage 3 slower than coverage 1; first cover time vs the calibration band",
        run: regular::run,
    },
    Spec {
        name: "no-trails",
        source: "paper VI-A",
        claim: "without trails (forward motion with obstacle avoidance) 50-60 % covered in 451 s, never complete",
        checks: "covered fraction at 451 s; no complete coverage within the time cap",
        run: no_trails::run,
    },
    Spec {
        name: "faint-pen",
        source: "paper VI-B1",
        claim: "with a nearly exhausted pen the cover time is 573 s instead of 320 s",
        checks: "faint, uneven trails: slower than regular, still completes",
        run: faint_pen::run,
    },
    Spec {
        name: "kidnap",
        source: "paper VI-B2",
        claim: "moved twice by a couple of metres: 385 s instead of 320 s, not significant",
        checks: "completes; difference to regular with a CI",
        run: kidnap::run,
    },
    Spec {
        name: "erase",
        source: "paper VI-B3",
        claim: "three 15 x 20 cm patches erased at 90 % coverage are re-covered 103 s later",
        checks: "time from erasure until every erased patch is swept again",
        run: erase::run,
    },
    Spec {
        name: "saturation",
        source: "paper VII, Fig. 9",
        claim: "simulated Pebbles on 10 x 10 m: cover time grows to about 40x the first, peaks, settles at the random-walk level",
        checks: "largest and last cover time over the first vs 40x; a peak before the end; stalled coverages and where their patches lie; the random-walk reference on a terrain saturated from the start",
        run: saturation::run,
    },
    Spec {
        name: "node-counting",
        source: "paper VII, Fig. 9",
        claim: "modified node counting (k = 170) on a 15 x 15 grid: cover time rises, peaks, then settles at the random-walk level; node counting stays small",
        checks: "peak above the first coverage and above random walk; late coverages within error of random walk; node counting flat",
        run: node_counting::run,
    },
    Spec {
        name: "cleaning",
        source: "paper VIII, Fig. 10",
        claim: "with robot-mounted cleaning areas the cover time on 10 x 10 m stays small and constant over many coverages",
        checks: "relative slope of cover time over coverages 2- within 5 % per coverage; less of the terrain reads as trail than without cleaning",
        run: cleaning::run,
    },
    Spec {
        name: "team",
        source: "journal version, grid study",
        claim: "14 robots on a 25 x 25 grid cover 2.95x faster when they share markings than when each keeps its own",
        checks: "first cover time private / shared with a bootstrap CI, on the grid and for ten simulated Pebbles on the factory floor with and without cleaning; shared faster",
        run: team::run,
    },
    Spec {
        name: "factory",
        source: "paper VIII, Fig. 11; journal",
        claim: "10 robots with cleaning on a 25 x 25 m factory floor for 85 h: covered 35 times, 146.9 min average, none stuck",
        checks: "coverages in 85 h, mean cover time, time to 95 % and where the last 1 % lies, robots stuck (at all and for good)",
        run: factory::run,
    },
];

/// `"LABEL: K of N trials"` if only `done` of `planned` trials of part `label` ran.
pub fn missing_trials(label: &str, planned: u64, done: u64) -> Option<String> {
    (done < planned).then(|| format!("{label}: {} of {planned} trials", planned - done))
}

/// The experiment called `name`.
pub fn find(name: &str) -> Option<&'static Spec> {
    EXPERIMENTS.iter().find(|s| s.name == name)
}

/// The table entry of a running experiment: an error, not a panic, if a module's name
/// and the table ever disagree.
pub fn spec(name: &str) -> anyhow::Result<&'static Spec> {
    find(name).ok_or_else(|| anyhow::anyhow!("experiment {name} is missing from the table"))
}

/// The names of every experiment, comma-separated, for error messages.
pub fn names() -> String {
    EXPERIMENTS
        .iter()
        .map(|s| s.name)
        .collect::<Vec<_>>()
        .join(", ")
}

/// What an experiment is run with.
pub struct Context<'a> {
    /// `--trials`, if given; each experiment has its own default.
    pub trials: Option<u64>,
    /// Master seed.
    pub seed: u64,
    /// Worker threads (0 = one per core).
    pub threads: usize,
    /// The small version CI runs.
    pub quick: bool,
    /// Set by Ctrl-C: trials that have not started are skipped.
    pub stop: &'a AtomicBool,
    /// Test hook: set `stop` once this many trials have finished (counted over the
    /// whole experiment), as if the user pressed Ctrl-C.
    pub stop_after: Option<u64>,
    /// Trials finished so far (for `stop_after`).
    pub done: &'a AtomicU64,
    /// `--set`: fields changed in every world the experiment loads.
    pub settings: &'a [Setting],
}

impl Context<'_> {
    /// The Monte Carlo plan for `trials` (the experiment's default, unless `--trials`).
    pub fn plan(&self, default_trials: u64) -> Plan {
        Plan {
            trials: self.trials.unwrap_or(default_trials),
            seed: self.seed,
            threads: self.threads,
        }
    }

    /// `--trials` if given, else `full`, or `quick` with `--quick`.
    pub fn trials_or(&self, full: u64, quick: u64) -> u64 {
        self.trials.unwrap_or(if self.quick { quick } else { full })
    }

    /// The report's settings for `trials` trials per part.
    pub fn settings(&self, trials: u64) -> output::Settings {
        output::Settings {
            seed: self.seed,
            trials,
            quick: self.quick,
            set: self.settings.iter().map(Setting::to_string).collect(),
        }
    }

    /// The bundled world `name` with the `--set` settings applied.
    pub fn world(&self, name: &str) -> Result<World, WorldError> {
        World::bundled_with(name, self.settings)
    }

    /// Whether the run was interrupted.
    pub fn stopped(&self) -> bool {
        self.stop.load(Ordering::Relaxed)
    }

    /// Call once per finished trial: moves the progress bar and applies `stop_after`.
    pub fn trial_done(&self, bar: &indicatif::ProgressBar) {
        bar.inc(1);
        let done = self.done.fetch_add(1, Ordering::Relaxed) + 1;
        if self.stop_after.is_some_and(|n| done >= n) {
            self.stop.store(true, Ordering::Relaxed);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_and_listed_in_the_design_order() {
        let names: Vec<&str> = EXPERIMENTS.iter().map(|s| s.name).collect();
        let mut sorted = names.clone();
        sorted.sort_unstable();
        sorted.dedup();
        assert_eq!(sorted.len(), names.len());
        assert_eq!(names.first(), Some(&"regular"));
        assert!(find("team").is_some());
        assert!(
            find("all").is_none(),
            "`all` is reserved for running every experiment"
        );
    }
}
