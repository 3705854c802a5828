//! The paper's results as experiments that anyone can rerun by name: each one runs the
//! simulations behind one claim, compares what it measures with what the paper reports,
//! and hands back a typed [`Report`] (rows of paper value against measured value with
//! 95 % CIs, a check per claim, the plotted series and how to draw them). `antcov
//! experiment` renders reports as a table, JSON, CSV, PNG and Markdown; a notebook or a
//! server calls the same functions.
//!
//! [`EXPERIMENTS`] is the one list of them (name, the paper's claim, what is checked, the
//! function that runs it). An experiment is a plain function from a [`Context`] to a
//! [`Report`]: a new one is a file here and a line in the list. No experiment reports a
//! number it did not measure; a check it cannot decide is marked "not decided" with the
//! reason (too few trials, trials that did not finish, not measured, not applicable,
//! interrupted); a paper's number in TeamBots' clock, which "does not correspond to actual
//! time" (paper VII), is shown beside ours in a check "not comparable", which decides
//! nothing. The [`Context`] says how to run (trials, seed, threads,
//! `--set` settings), whom to tell about progress ([`Observer`]) and when to stop (an
//! interrupt flag: trials that have not started are skipped and the report says what is
//! missing).
//!
//! ```no_run
//! use std::sync::atomic::AtomicBool;
//! use ant_sim::experiments::{self, Context};
//!
//! let stop = AtomicBool::new(false);
//! let ctx = Context { quick: true, ..Context::new(1, &stop) };
//! let spec = experiments::find("kidnap").expect("a listed experiment");
//! let report = (spec.run)(&ctx)?;
//! for row in &report.rows {
//!     println!("{}: {:?}", row.quantity, row.measured.as_ref().map(|e| e.value));
//! }
//! # Ok::<(), ant_sim::experiments::ExperimentError>(())
//! ```
//!
//! The experiments of sections VII–VIII (`saturation`, `cleaning`, `cleaning-faults`,
//! `factory` and the floor part of `team`) run the simulated Pebbles the paper ran in TeamBots, with trails
//! of drops and a 2-D sensor field ([`Context::simulated_pebbles_world`]); `--set
//! trail.kind=pen` runs them with the physical Pebbles' pen, which stays the model of
//! sections IV–VI. Their reports name the model as the parameter "trail model".
//!
//! Shared parts: [`physics_part`] (seeded physics trials of one world), [`grid_part`]
//! (seeded grid trials of one rule), [`arena`] and [`terrain`] (the worlds several
//! experiments use), [`bootstrap`] (intervals), [`peak`] (where a cover-time curve peaks),
//! [`common_slope`] (a cover time's trend over the coverages of several trials).

pub mod arena;
pub mod blocks;
pub mod bootstrap;
pub mod calibration;
pub mod cleaning;
pub mod cleaning_faults;
pub mod common_slope;
mod context;
pub mod erase;
mod error;
pub mod factory;
pub mod faint_pen;
pub mod grid_part;
pub mod kidnap;
pub mod no_trails;
pub mod node_counting;
pub mod peak;
pub mod physics_part;
pub mod regular;
pub mod report;
pub mod saturation;
pub mod saturation_sensitivity;
pub mod shapes;
pub mod team;
pub mod team_floor;
pub mod terrain;
pub mod trial_source;

pub use context::{Context, Observer, SIMULATED_PEBBLES, TrialLog, TrialLogs};
pub use error::{ExperimentError, InvalidRun};
pub use report::Report;

/// What runs an experiment: everything it reports, it measures.
pub type Runner = fn(&Context) -> Result<Report, ExperimentError>;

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
    /// Whether `antcov experiment all` runs it: every reproduction of a result of the paper
    /// does; a sweep the paper does not have (hours at its defaults) runs when named.
    pub in_all: bool,
    /// Whether it loads worlds, which `--set` changes; an experiment of the grid model
    /// alone loads none, so settings would change nothing in it.
    pub loads_worlds: bool,
}

impl Spec {
    /// Refuses `settings` for an experiment that loads no world, where they would be
    /// reported as set yet change nothing.
    pub fn check_settings(&self, settings: &[crate::world::Setting]) -> Result<(), InvalidRun> {
        match settings.first() {
            Some(first) if !self.loads_worlds => Err(InvalidRun::NoWorld {
                experiment: self.name,
                setting: first.to_string(),
            }),
            _ => Ok(()),
        }
    }
}

/// Every experiment, in the order of the paper's results.
pub const EXPERIMENTS: &[Spec] = &[
    Spec {
        name: "regular",
        source: "paper VI-A, Fig. 7",
        claim: "2 x 2.5 m arena covered in 320 s, then 329 s and 489 s for coverages 2 and 3",
        checks: "covered fraction vs time; coverage 3 slower than coverage 1; median cover times (unfinished trials counted, Kaplan-Meier) of coverages 1-3 and their ratio 1.53x, 95 % CI inside ±25 % of the paper's",
        run: regular::run,
        in_all: true,
        loads_worlds: true,
    },
    Spec {
        name: "shapes",
        source: "paper VI-A, Fig. 3",
        claim: "Pebbles covers terrain of different shapes multiple times without getting stuck",
        checks: "L-shaped room, U-shaped room and office floor: every trial completes 3 coverages; no robot stuck",
        run: shapes::run,
        in_all: true,
        loads_worlds: true,
    },
    Spec {
        name: "no-trails",
        source: "paper VI-A",
        claim: "without trails (forward motion with obstacle avoidance) 50-60 % covered in 451 s, never complete",
        checks: "covered fraction at 451 s at the world's wall margin, 95 % CI inside 50-60 % (margins 0.2-0.4 m reported as a sensitivity); trails help; most trials do not complete within the time cap",
        run: no_trails::run,
        in_all: true,
        loads_worlds: true,
    },
    Spec {
        name: "faint-pen",
        source: "paper VI-B1",
        claim: "with a nearly exhausted pen the cover time is 573 s instead of 320 s",
        checks: "faint, uneven trails: still completes, slower than regular; median 573 s and 1.79x, 95 % CI inside ±25 %",
        run: faint_pen::run,
        in_all: true,
        loads_worlds: true,
    },
    Spec {
        name: "kidnap",
        source: "paper VI-B2",
        claim: "moved twice by a couple of metres: 385 s instead of 320 s, not significant",
        checks: "completes; median ratio to regular, 95 % CI below 1.5x; median 385 s and 1.20x, CI inside ±25 %; each fails if over a tenth of the kidnaps were skipped",
        run: kidnap::run,
        in_all: true,
        loads_worlds: true,
    },
    Spec {
        name: "erase",
        source: "paper VI-B3",
        claim: "three 15 x 20 cm patches erased at 90 % coverage are re-covered 103 s later",
        checks: "every erased patch swept again; median time from erasure to then (unfinished counted), 95 % CI inside ±25 % of 103 s",
        run: erase::run,
        in_all: true,
        loads_worlds: true,
    },
    Spec {
        name: "saturation",
        source: "paper VII, Fig. 9",
        claim: "simulated Pebbles on 10 x 10 m: cover time grows to about 40x the first, peaks, settles at the random-walk level",
        checks: "settled level (later half of the coverages) over the first: above 1 and within 2x of 40x; the saturated-from-start level within 2x of 40x; the peak above that level; the later coverages within 1.5x of it; stalled coverages and where their patches lie",
        run: saturation::run,
        in_all: true,
        loads_worlds: true,
    },
    Spec {
        name: "saturation-sensitivity",
        source: "paper VII, Fig. 9 (a sweep the paper does not have)",
        claim: "the saturated terrain's cover time settles at about 40x the first; the paper gives no heading noise, which sets that level",
        checks: "findings, not the paper's claims: the random-walk level over the first cover time (saturated from the start, Kaplan-Meier medians, censored trials counted) against robot.track_slip; the sweep brackets 40x and the level rises as the slip falls; the slip that gives 40x (log-linear interpolation), saturation's peak index and calibrate's k at each slip and at that one",
        run: saturation_sensitivity::run,
        in_all: false,
        loads_worlds: true,
    },
    Spec {
        name: "node-counting",
        source: "paper VII, Fig. 9",
        claim: "modified node counting (k = 170) on a 15 x 15 grid: cover time rises, peaks, then settles at the random-walk level; node counting stays small",
        checks: "peak above the first coverage and above random walk; settled minus random-walk level, 95 % CI inside ±10 % of that level; node counting below random walk",
        run: node_counting::run,
        in_all: true,
        loads_worlds: false,
    },
    Spec {
        name: "cleaning",
        source: "paper VIII, Fig. 10",
        claim: "with robot-mounted cleaning areas the cover time on 10 x 10 m stays small and constant over many coverages",
        checks: "relative slope of cover time over coverages 2-, 95 % CI inside ±5 % per coverage; the slope with cleaning below the slope without over the same coverages (CI of the difference below 0); no trial with a robot stuck",
        run: cleaning::run,
        in_all: true,
        loads_worlds: true,
    },
    Spec {
        name: "cleaning-faults",
        source: "paper VIII",
        claim: "with cleaning the simulated Pebbles still covers robustly when moved without realizing it and when trails are destroyed",
        checks: "10 x 10 m with cleaning: kidnapped twice, every trial completes and the median slowdown's 95 % CI is below 1.5x (each fails if over a tenth of the kidnaps were skipped); erased at 90 %, the areas are re-covered in every trial",
        run: cleaning_faults::run,
        in_all: true,
        loads_worlds: true,
    },
    Spec {
        name: "team",
        source: "journal version, grid study",
        claim: "14 robots on a 25 x 25 grid cover 2.95x faster when they share markings than when each keeps its own",
        checks: "first cover time private / shared with a bootstrap CI, on the grid with 4- and 8-connectivity (each vs 2.95x within ±20 %) and for ten simulated Pebbles on the factory floor with and without cleaning; shared faster",
        run: team::run,
        in_all: true,
        loads_worlds: true,
    },
    Spec {
        name: "factory",
        source: "paper VIII, Fig. 11; journal",
        claim: "10 robots with cleaning on a 25 x 25 m factory floor for 85 h: covered 35 times, 146.9 min average, none stuck",
        checks: "no trial with a robot stuck, none stuck for good; every coverage completes (the one in progress at the end has run at most 2x the longest); the cover time's slope over the run not significantly above 0 (one-sided t test, alpha 0.025); coverages in 85 h, mean cover time and its ratio over the ideal sweep time shown beside the journal's as checks \"not comparable: TeamBots' clock\", which neither pass nor fail; time to 95 % and where the last 1 % lies",
        run: factory::run,
        in_all: true,
        loads_worlds: true,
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
pub fn spec(name: &str) -> Result<&'static Spec, ExperimentError> {
    find(name).ok_or_else(|| ExperimentError::Unlisted(name.to_string()))
}

/// The names of every experiment, comma-separated, for error messages.
pub fn names() -> String {
    EXPERIMENTS
        .iter()
        .map(|s| s.name)
        .collect::<Vec<_>>()
        .join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `all` reproduces the paper: it runs each experiment of a paper's result and leaves
    /// out the sweeps that go beyond the paper, which say so in their source.
    #[test]
    fn all_runs_the_reproductions_and_leaves_out_the_sweeps() {
        for s in EXPERIMENTS {
            let sweep = s.source.contains("a sweep the paper does not have");
            assert_eq!(s.in_all, !sweep, "{}", s.name);
        }
        assert_eq!(EXPERIMENTS.iter().filter(|s| !s.in_all).count(), 1);
    }

    /// A setting is refused where no world would take it, and the refusal names it.
    #[test]
    fn settings_are_refused_only_by_an_experiment_without_worlds() {
        let set: Vec<crate::world::Setting> = vec!["faults=nan".parse().expect("a setting")];
        let grid = find("node-counting").expect("listed");
        let e = grid
            .check_settings(&set)
            .expect_err("node-counting loads no world");
        let e = e.to_string();
        assert!(
            e.starts_with("faults=")
                && e.contains(": experiment node-counting runs the grid model"),
            "{e}"
        );
        assert!(grid.check_settings(&[]).is_ok());
        for s in EXPERIMENTS.iter().filter(|s| s.name != "node-counting") {
            assert!(s.loads_worlds, "{}", s.name);
            assert!(s.check_settings(&set).is_ok(), "{}", s.name);
        }
    }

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
