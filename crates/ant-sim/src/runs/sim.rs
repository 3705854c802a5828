//! A physics run: seeded trials of the simulated robots in a world (`antcov sim`,
//! `antcov.sim`).

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::{MAX_THREADS, RunError, in_range, spec_error, worker_threads};
use crate::field::short;
use crate::monte_carlo::{self, CoverageSummary, Plan};
use crate::patches::PatchCounts;
use crate::scenario::Scenario;
use crate::sim::{Recorder, Simulation, StopReason, TrialOutcome, Until};
use crate::world::schema::{ControllerKind, TrailSharing};
use crate::world::{self, Setting, World};

/// Default interval of the covered-fraction samples: 5 simulated seconds.
pub const DEFAULT_SAMPLE_EVERY: f64 = 5.0;
/// Default trials: 1 (a physics trial is long; ask for more).
pub const DEFAULT_TRIALS: u64 = 1;
/// Longest simulated duration a trial may be given: 10⁸ s, over 300 times the paper's
/// longest run (85 h, 3.1 × 10⁵ s); without a bound a typo runs for good.
pub const MAX_DURATION: f64 = 1e8;
/// Most covered-fraction samples a trial may keep: 10⁷ (80 MB per trial).
pub const MAX_SAMPLES: f64 = 1e7;
/// Most coverages a trial may be asked to stop after.
pub const MAX_COVERAGES: usize = 1_000_000;

/// Every input of a physics run. The field names are the Python keywords; the CLI's
/// flags are the same names with dashes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SimSpec {
    /// A world file or a bundled world's name.
    pub world: String,
    /// Fields of the world file changed before running, in order (`key=value`).
    pub set: Vec<Setting>,
    /// Number of robots (overrides the world file; extra robots are placed at random).
    pub robots: Option<u32>,
    /// The controller (default: the world file's `run.controller`).
    pub controller: Option<ControllerKind>,
    /// Shared or private trails (default: the world file's `run.trails`).
    pub trails: Option<TrailSharing>,
    /// Each trial stops after this many coverages (default: at `duration` only).
    pub coverages: Option<usize>,
    /// Simulated seconds per trial at most (default: the world file's `run.duration`).
    pub duration: Option<f64>,
    /// Interval of the covered-fraction samples, simulated seconds.
    pub sample_every: f64,
    /// Number of trials.
    pub trials: u64,
    /// Master seed (default: the world file's `run.seed`).
    pub seed: Option<u64>,
    /// Index of the first trial: the run is trials `first_trial .. first_trial + trials`.
    pub first_trial: u64,
    /// Worker threads (0: one per core); results do not depend on it.
    pub threads: usize,
}

impl Default for SimSpec {
    fn default() -> Self {
        Self {
            world: String::new(),
            set: Vec::new(),
            robots: None,
            controller: None,
            trails: None,
            coverages: None,
            duration: None,
            sample_every: DEFAULT_SAMPLE_EVERY,
            trials: DEFAULT_TRIALS,
            seed: None,
            first_trial: 0,
            threads: 0,
        }
    }
}

/// What `antcov sim --json` prints. Everything outside `timing` and `antcov_version` is
/// a function of the spec alone.
#[derive(Debug, Clone, Serialize)]
pub struct SimReport {
    /// The antcov release that made the report.
    pub antcov_version: &'static str,
    /// Where the world came from.
    pub world: String,
    /// The controller's name.
    pub controller: &'static str,
    /// `shared` or `private`.
    pub trails: &'static str,
    /// Number of robots.
    pub robots: usize,
    /// Master seed.
    pub seed: u64,
    /// Index of the first trial.
    pub first_trial: u64,
    /// Number of trials asked for.
    pub trials: u64,
    /// Simulated seconds per trial at most.
    pub duration: f64,
    /// Which patches count, in words.
    pub coverage_rule: String,
    /// `coverage_rule` as fields.
    pub coverage: CoverageInfo,
    /// The settings as given (`key=value`), applied in this order.
    pub set: Vec<String>,
    /// Each trial stops after this many coverages (`None`: at `duration` only).
    pub stop_after_coverages: Option<usize>,
    /// Interval of the covered-fraction samples.
    pub sample_every: f64,
    /// Where the robots start.
    pub start: StartInfo,
    /// What the first trial ran: the world with every setting applied and defaults filled
    /// in, the master seed and the trial index (trial `i` is the same with `i`);
    /// `antcov replay`-able input for any result here.
    pub scenario: Scenario,
    /// A short name of `scenario` (FNV-1a of its JSON).
    pub scenario_hash: String,
    /// Per-coverage cover-time statistics of the finished trials.
    pub coverages: Vec<CoverageSummary>,
    /// Finished trials stopped by `duration`.
    pub trials_hitting_time_cap: usize,
    /// Covered fraction of the coverage in progress over time, across the trials.
    pub covered_fraction: FractionSeries,
    /// When a robot became stuck.
    pub stuck_events: Vec<StuckEvent>,
    /// Faults that came due but could not be applied (present only if there were any).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub faults_skipped: Vec<SkippedFault>,
    /// Simulated seconds of the finished trials together.
    pub sim_seconds: f64,
    /// Present only when the stop flag ended the run: the summaries above are of the
    /// finished trials only.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub incomplete: Option<Incomplete>,
    /// Wall-clock figures: the only part that differs between runs of the same spec.
    pub timing: SimTiming,
}

/// A robot that became stuck.
#[derive(Debug, Clone, Serialize)]
pub struct StuckEvent {
    /// The trial's index.
    pub trial: u64,
    /// The robot.
    pub robot: u32,
    /// Simulated seconds.
    pub time: f64,
}

/// A fault that could not be applied when it came due.
#[derive(Debug, Clone, Serialize)]
pub struct SkippedFault {
    /// The trial's index.
    pub trial: u64,
    /// Simulated seconds.
    pub time: f64,
    /// The fault and why it was skipped.
    pub what: String,
}

/// What an interrupted run did not finish.
#[derive(Debug, Clone, Serialize)]
pub struct Incomplete {
    /// Trials that ran to their end (the ones summarised).
    pub finished: usize,
    /// Trials stopped part-way (not summarised).
    pub cut_short: Vec<u64>,
    /// Trials that never started.
    pub not_started: u64,
}

/// Which patches count for coverage.
#[derive(Debug, Clone, Serialize)]
pub struct CoverageInfo {
    /// Side of a square patch, metres.
    pub patch_size: f64,
    /// Patches whose centre is closer than this to a wall do not count, metres.
    pub wall_margin: f64,
    /// Whether patches the body cannot sweep from the start poses are excluded.
    pub excludes_unreachable: bool,
    /// The body's length, metres.
    pub body_length: f64,
    /// The body's width, metres.
    pub body_width: f64,
    /// How many patches there are and count.
    pub patches: PatchCounts,
}

/// Where the robots start: the world's listed poses, then `random` robots placed from
/// each trial's seed at least `clearance` metres from walls and from each other.
#[derive(Debug, Clone, Serialize)]
pub struct StartInfo {
    /// `[x, y, heading_deg]` of each listed robot.
    pub listed: Vec<[f64; 3]>,
    /// Robots placed at random.
    pub random: u32,
    /// Their clearance, metres.
    pub clearance: Option<f64>,
}

/// Covered fraction of the coverage in progress, across the trials still running, at
/// `times` (a trial stops when its coverages are done).
#[derive(Debug, Clone, Serialize)]
pub struct FractionSeries {
    /// Seconds between samples.
    pub interval: f64,
    /// Sample times, simulated seconds.
    pub times: Vec<f64>,
    /// Trials still running at each time.
    pub running: Vec<usize>,
    /// Mean over those trials.
    pub mean: Vec<f64>,
    /// Least of them.
    pub min: Vec<f64>,
    /// Most of them.
    pub max: Vec<f64>,
}

/// How long the run took.
#[derive(Debug, Clone, Serialize)]
pub struct SimTiming {
    /// Wall-clock seconds of the trials.
    pub wall_seconds: f64,
    /// Worker threads.
    pub threads: usize,
    /// Physics steps per wall-clock second.
    pub physics_steps_per_second: f64,
    /// Simulated seconds per wall-clock second.
    pub sim_seconds_per_wall_second: f64,
}

/// A finished (or stopped) physics run.
#[derive(Debug, Clone)]
pub struct SimRun {
    /// What `--json` prints.
    pub report: SimReport,
    /// The finished trials in order: their index and outcome.
    pub finished: Vec<(u64, TrialOutcome)>,
    /// Trials the stop flag cut short, with the simulated time they reached.
    pub cut_short: Vec<(u64, f64)>,
}

/// What a caller adds to each trial: recorders (a log, a trace, a progress bar) and what
/// to do with them when the trial ends. The trials run on worker threads.
pub trait TrialHooks: Sync {
    /// What watches one trial.
    type Recorder: Recorder;
    /// The recorder of the trial at `index` in this run (0 is `first_trial`).
    fn begin(&self, index: u64) -> Self::Recorder;
    /// The trial at `index` ended with `outcome`; `sim` is its final state.
    fn end(
        &self,
        index: u64,
        recorder: Self::Recorder,
        sim: &mut Simulation,
        outcome: &TrialOutcome,
    );
}

/// No recorders.
impl TrialHooks for () {
    type Recorder = ();
    fn begin(&self, _index: u64) {}
    fn end(&self, _: u64, _: (), _: &mut Simulation, _: &TrialOutcome) {}
}

/// A spec checked and resolved: the first trial's scenario and the stop rule.
#[derive(Debug, Clone)]
pub struct Prepared {
    /// The spec it came from.
    pub spec: SimSpec,
    /// The first trial's scenario (trial `first_trial`); trial `i` is `with_trial(i)`.
    pub scenario: Scenario,
    /// Simulated seconds per trial at most.
    pub duration: f64,
}

impl SimSpec {
    /// Loads `world` with `set` and checks the spec.
    pub fn prepare(&self) -> Result<Prepared, RunError> {
        let world = world::resolve_with(&self.world, &self.set)?;
        self.prepare_with(Arc::new(world))
    }

    /// Loads `world` with `set` and applies the robot count, controller and trail
    /// sharing, checked: the world a run of this spec (or a server) runs in.
    pub fn load_world(&self) -> Result<Arc<World>, RunError> {
        let world = world::resolve_with(&self.world, &self.set)?;
        self.configure(Arc::new(world))
    }

    /// Checks the spec against a world already loaded (whose settings were applied when
    /// it was loaded, so `set` must be empty) and applies the overrides.
    pub fn prepare_with(&self, world: Arc<World>) -> Result<Prepared, RunError> {
        if !self.set.is_empty() && self.world.is_empty() {
            return Err(spec_error(
                "set",
                "settings apply when a world is loaded: give the world by name or path",
            ));
        }
        let world = self.configure(world)?;
        let run = &world.spec().run;
        let duration = self.duration.unwrap_or(run.duration);
        if !(duration.is_finite() && duration > 0.0 && duration <= MAX_DURATION) {
            return Err(spec_error(
                "duration",
                format!(
                    "{} is out of range: expected a number of seconds in (0, {}]",
                    short(duration),
                    short(MAX_DURATION)
                ),
            ));
        }
        interval("sample_every", self.sample_every, run.dt)?;
        let samples = duration / self.sample_every;
        if samples > MAX_SAMPLES {
            return Err(spec_error(
                "sample_every",
                format!(
                    "{}: {} samples of a {} s trial is too many: at most {} (a larger interval)",
                    short(self.sample_every),
                    short(samples.floor()),
                    short(duration),
                    short(MAX_SAMPLES)
                ),
            ));
        }
        if let Some(c) = self.coverages {
            in_range("coverages", c, 1, MAX_COVERAGES)?;
        }
        in_range("trials", self.trials, 1, u64::MAX)?;
        in_range("threads", self.threads, 0, MAX_THREADS)?;
        self.first_trial
            .checked_add(self.trials)
            .ok_or_else(|| spec_error("first_trial", "first_trial + trials overflows 2^64"))?;
        let seed = self.seed.unwrap_or(run.seed);
        let scenario = Scenario::new(world, seed, self.first_trial);
        // One simulation up front reports impossible parameters before any thread starts.
        Simulation::new(&scenario)?;
        Ok(Prepared {
            spec: self.clone(),
            scenario,
            duration,
        })
    }

    /// The world with the robot count, controller and trail sharing of the spec, checked.
    pub fn configure(&self, world: Arc<World>) -> Result<Arc<World>, RunError> {
        let mut world = world;
        if let Some(n) = self.robots {
            in_range("robots", n, 1, u32::MAX)?;
            // Refused before any placement is tried: more bodies than the terrain's area holds.
            let b = world.terrain().bounds();
            let body = world.body();
            let fit = b.width() * b.height() / (4.0 * body.half_length * body.half_width);
            if f64::from(n) > fit {
                return Err(spec_error(
                    "robots",
                    format!(
                        "{n} is out of range: at most {:.0} bodies of {} × {} m fit in the \
                         terrain's {:.1} m²",
                        fit.floor(),
                        2.0 * body.half_length,
                        2.0 * body.half_width,
                        b.width() * b.height()
                    ),
                ));
            }
            world = Arc::new(
                world
                    .with_robot_count(n)
                    .map_err(|e| spec_error("robots", format!("{n}: {e}")))?,
            );
        }
        if self.controller.is_some() || self.trails.is_some() {
            world = Arc::new(world.with_run(self.controller, self.trails)?);
        }
        Ok(world)
    }
}

/// Refuses an interval `field` shorter than the physics step `dt` (nothing happens
/// between two steps) or not finite.
pub fn interval(field: &'static str, every: f64, dt: f64) -> Result<(), RunError> {
    if every.is_finite() && every >= dt * (1.0 - 1e-9) {
        return Ok(());
    }
    Err(spec_error(
        field,
        format!(
            "{} is out of range: expected at least the physics step run.dt = {dt:.6} s",
            short(every)
        ),
    ))
}

impl Prepared {
    /// The world every trial runs in.
    pub fn world(&self) -> &World {
        self.scenario.world()
    }

    /// Runs every trial with `hooks`; a raised `stop` ends the trials in progress where
    /// they are and starts no more, and the report says what finished.
    pub fn run<H: TrialHooks>(
        &self,
        stop: Option<&AtomicBool>,
        hooks: &H,
    ) -> Result<SimRun, RunError> {
        let spec = &self.spec;
        let plan = Plan {
            trials: spec.trials,
            seed: self.scenario.seed(),
            threads: spec.threads,
        };
        let until = Until::time(self.duration).coverages(spec.coverages);
        let until = match stop {
            Some(s) => until.interrupt(s),
            None => until,
        };
        let started = Instant::now();
        let results = monte_carlo::run(&plan, stop, &|| {}, |trial| {
            let scenario = self.scenario.with_trial(spec.first_trial + trial.index);
            let mut recorder = hooks.begin(trial.index);
            let (outcome, mut sim) =
                Simulation::trial(&scenario, &until, spec.sample_every, &mut recorder)?;
            hooks.end(trial.index, recorder, &mut sim, &outcome);
            Ok::<_, RunError>(outcome)
        })?;
        let wall_seconds = started.elapsed().as_secs_f64();
        let mut finished = Vec::with_capacity(results.len());
        let (mut cut_short, mut not_started) = (Vec::new(), 0u64);
        for (i, r) in results.into_iter().enumerate() {
            let trial = spec.first_trial + i as u64;
            match r.transpose()? {
                None => not_started += 1,
                Some(o) if o.stop == StopReason::Interrupted => {
                    cut_short.push((trial, o.sim_seconds))
                }
                Some(o) => finished.push((trial, o)),
            }
        }
        let incomplete = stop
            .is_some_and(|s| s.load(Ordering::SeqCst))
            .then(|| Incomplete {
                finished: finished.len(),
                cut_short: cut_short.iter().map(|&(i, _)| i).collect(),
                not_started,
            });
        let report = self.report(&finished, incomplete, wall_seconds)?;
        Ok(SimRun {
            report,
            finished,
            cut_short,
        })
    }

    /// The report of the `finished` trials (index and outcome, in order), which took
    /// `wall_seconds`.
    pub fn report(
        &self,
        finished: &[(u64, TrialOutcome)],
        incomplete: Option<Incomplete>,
        wall_seconds: f64,
    ) -> Result<SimReport, RunError> {
        let spec = &self.spec;
        let world = self.world();
        let outcomes: Vec<&TrialOutcome> = finished.iter().map(|(_, o)| o).collect();
        let cover_times: Vec<&[f64]> = outcomes.iter().map(|r| r.cover_times.as_slice()).collect();
        let max_completed = cover_times.iter().map(|c| c.len()).max().unwrap_or(0);
        let coverages = spec.coverages.unwrap_or(max_completed.max(1));
        let sim_seconds: f64 = outcomes.iter().map(|r| r.sim_seconds).sum();
        let steps: u64 = outcomes.iter().map(|r| r.steps).sum();
        let wall = wall_seconds.max(1e-9);
        Ok(SimReport {
            antcov_version: env!("CARGO_PKG_VERSION"),
            world: world.origin().to_string(),
            controller: world.spec().run.controller.name(),
            trails: match world.spec().run.trails {
                TrailSharing::Shared => "shared",
                TrailSharing::Private => "private",
            },
            robots: world.robot_count(),
            seed: self.scenario.seed(),
            first_trial: spec.first_trial,
            trials: spec.trials,
            duration: self.duration,
            coverage_rule: world.patches().rule(),
            coverage: coverage_info(world),
            set: spec.set.iter().map(ToString::to_string).collect(),
            stop_after_coverages: spec.coverages,
            sample_every: spec.sample_every,
            start: start_info(world),
            scenario: self.scenario.clone(),
            scenario_hash: format!("{:016x}", self.scenario.hash()?),
            coverages: monte_carlo::summarize_coverages(&cover_times, coverages),
            trials_hitting_time_cap: outcomes
                .iter()
                .filter(|r| r.stop == StopReason::TimeCap)
                .count(),
            covered_fraction: fraction_series(&outcomes, spec.sample_every),
            stuck_events: stuck_events(finished),
            faults_skipped: faults_skipped(finished),
            sim_seconds,
            incomplete,
            timing: SimTiming {
                wall_seconds,
                threads: worker_threads(spec.threads),
                physics_steps_per_second: steps as f64 / wall,
                sim_seconds_per_wall_second: sim_seconds / wall,
            },
        })
    }
}

impl SimSpec {
    /// Checks the spec and runs it with no recorders.
    pub fn run(&self, stop: Option<&AtomicBool>) -> Result<SimRun, RunError> {
        self.prepare()?.run(stop, &())
    }
}

fn coverage_info(world: &World) -> CoverageInfo {
    let patches = world.patches();
    let body = world.body();
    CoverageInfo {
        patch_size: patches.patch_size(),
        wall_margin: patches.wall_margin(),
        excludes_unreachable: patches.excludes_unreachable(),
        body_length: 2.0 * body.half_length,
        body_width: 2.0 * body.half_width,
        patches: patches.counts(),
    }
}

fn start_info(world: &World) -> StartInfo {
    let random = world.spec().random_robots.as_ref();
    StartInfo {
        listed: world
            .listed_starts()
            .iter()
            .map(|p| [p.x, p.y, p.heading.to_degrees()])
            .collect(),
        random: random.map_or(0, |r| r.count),
        clearance: random.map(|r| r.clearance),
    }
}

fn stuck_events(finished: &[(u64, TrialOutcome)]) -> Vec<StuckEvent> {
    finished
        .iter()
        .flat_map(|(trial, r)| {
            r.stuck.iter().map(move |&(time, robot)| StuckEvent {
                trial: *trial,
                robot: robot.0,
                time,
            })
        })
        .collect()
}

fn faults_skipped(finished: &[(u64, TrialOutcome)]) -> Vec<SkippedFault> {
    finished
        .iter()
        .flat_map(|(trial, r)| {
            r.faults_skipped
                .iter()
                .map(move |(time, what)| SkippedFault {
                    trial: *trial,
                    time: *time,
                    what: what.clone(),
                })
        })
        .collect()
}

fn fraction_series(results: &[&TrialOutcome], every: f64) -> FractionSeries {
    let len = results.iter().map(|r| r.fraction.len()).max().unwrap_or(0);
    let mut s = FractionSeries {
        interval: every,
        times: Vec::with_capacity(len),
        running: Vec::with_capacity(len),
        mean: Vec::with_capacity(len),
        min: Vec::with_capacity(len),
        max: Vec::with_capacity(len),
    };
    let mut column = Vec::with_capacity(results.len());
    for i in 0..len {
        // Trials that already stopped (their coverages done) have no sample here.
        column.clear();
        column.extend(results.iter().filter_map(|r| r.fraction.get(i).copied()));
        s.times.push(i as f64 * every);
        s.running.push(column.len());
        s.mean
            .push(column.iter().sum::<f64>() / column.len() as f64);
        s.min
            .push(column.iter().copied().fold(f64::INFINITY, f64::min));
        s.max
            .push(column.iter().copied().fold(f64::NEG_INFINITY, f64::max));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn arena() -> SimSpec {
        SimSpec {
            world: "arena-2x2.5".into(),
            duration: Some(20.0),
            trials: 3,
            ..SimSpec::default()
        }
    }

    #[test]
    fn a_bad_field_is_named_with_its_range() {
        let cases: [(SimSpec, &str); 6] = [
            (
                SimSpec {
                    duration: Some(0.0),
                    ..arena()
                },
                "duration",
            ),
            (
                SimSpec {
                    duration: Some(1e300),
                    ..arena()
                },
                "duration",
            ),
            (
                SimSpec {
                    sample_every: 1e-6,
                    ..arena()
                },
                "sample_every",
            ),
            (
                SimSpec {
                    duration: Some(1e8),
                    sample_every: 1.0,
                    ..arena()
                },
                "sample_every",
            ),
            (
                SimSpec {
                    robots: Some(100_000),
                    ..arena()
                },
                "robots",
            ),
            (
                SimSpec {
                    coverages: Some(0),
                    ..arena()
                },
                "coverages",
            ),
        ];
        for (spec, field) in cases {
            let e = spec.prepare().err().map(|e| (e.field(), e.to_string()));
            assert_eq!(e.as_ref().and_then(|e| e.0), Some(field), "{e:?}");
        }
    }

    #[test]
    fn blocks_of_a_run_are_the_runs_own_trials() {
        let whole = arena().run(None).expect("run");
        let tail = SimSpec {
            first_trial: 1,
            trials: 2,
            ..arena()
        }
        .run(None)
        .expect("run");
        assert_eq!(whole.finished[1..], tail.finished[..]);
        assert_eq!(tail.report.first_trial, 1);
        assert_eq!(tail.report.scenario.trial(), 1);
    }

    #[test]
    fn the_spec_reads_settings_as_text() {
        let s: SimSpec =
            serde_json::from_str(r#"{"world": "arena-2x2.5", "set": ["robot.track_slip=0.1"]}"#)
                .expect("spec");
        assert_eq!(s.set[0].to_string(), "robot.track_slip=0.1");
        let back: SimSpec =
            serde_json::from_value(serde_json::to_value(&s).expect("json")).expect("spec");
        assert_eq!(back, s);
    }
}
