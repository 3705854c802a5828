//! `antcov sim WORLD`: the simulated Pebbles robots in a world, over seeded trials: cover
//! times per coverage, covered fraction over time, stuck events.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::Instant;

use ant_sim::field::short;
use ant_sim::monte_carlo::{self, CoverageSummary, Plan};
use ant_sim::patches::PatchCounts;
use ant_sim::scenario::Scenario;
use ant_sim::sim::{Event, EventKind, Recorder, Simulation, StopReason, TrialOutcome, Until};
use ant_sim::world::schema::{ControllerKind, TrailSharing};
use ant_sim::world::{self, Setting, World};
use anyhow::Context;
use serde::Serialize;

use super::trace::Tracer;
use crate::cli::{ControllerArg, LogArgs, MarkingsArg, SimArgs};
use crate::error::Usage;
use crate::progress;
use ant_log::writer::LogFile;
use ant_log::{LogOptions, McapLog};

/// The `--log` file of the first trial, and its recorder.
type TrialLog = (LogFile, McapLog<BufWriter<File>>);

/// Set by Ctrl-C or SIGTERM: the trials stop, the finished ones are reported and
/// `--trace` and `--log` are closed.
static STOP: AtomicBool = AtomicBool::new(false);

/// Moves the progress bar in simulated seconds.
struct Progress<'a>(progress::SimTime<'a>);

impl Recorder for Progress<'_> {
    fn on_step(&mut self, sim: &Simulation) {
        self.0.at(sim.time());
    }
}

/// Collects the faults that could not be applied, so that none is skipped silently.
#[derive(Default)]
struct SkippedFaults(Vec<(f64, String)>);

impl Recorder for SkippedFaults {
    fn on_event(&mut self, _sim: &Simulation, event: &Event) {
        if let EventKind::FaultSkipped { .. } = &event.kind {
            self.0.push((event.time, event.kind.to_string()));
        }
    }
}

/// A fault that could not be applied when it came due.
#[derive(Serialize)]
struct SkippedFault {
    trial: u64,
    time: f64,
    /// The fault and why it was skipped.
    what: String,
}

#[derive(Serialize, Clone)]
struct StuckEvent {
    trial: u64,
    robot: u32,
    time: f64,
}

#[derive(Serialize)]
struct Report<'a> {
    /// The antcov release that made the report.
    antcov_version: &'static str,
    world: String,
    controller: &'static str,
    /// `shared` or `private`.
    trails: &'static str,
    robots: usize,
    seed: u64,
    trials: u64,
    duration: f64,
    coverage_rule: String,
    /// `coverage_rule` as fields.
    coverage: CoverageInfo,
    /// `--set` settings as given (`key=value`), applied in this order.
    set: Vec<String>,
    /// `--coverages`: each trial stops after this many (`None`: at `duration` only).
    stop_after_coverages: Option<usize>,
    sample_every: f64,
    start: StartInfo,
    /// What trial 0 ran: the world with every `--set` and flag applied and defaults
    /// filled in, the master seed and the trial index (trial `i` is the same with `i`);
    /// `antcov replay`-able input for any result here.
    scenario: &'a Scenario,
    /// A short name of `scenario` (FNV-1a of its JSON).
    scenario_hash: String,
    coverages: Vec<CoverageSummary>,
    trials_hitting_time_cap: usize,
    covered_fraction: FractionSeries,
    stuck_events: Vec<StuckEvent>,
    /// Faults that came due but could not be applied (present only if there were any).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    faults_skipped: Vec<SkippedFault>,
    sim_seconds: f64,
    /// Present only when Ctrl-C or SIGTERM stopped the run: the summaries above are of
    /// the finished trials only.
    #[serde(skip_serializing_if = "Option::is_none")]
    incomplete: Option<Incomplete>,
    timing: Timing,
}

/// What an interrupted run did not finish.
#[derive(Serialize)]
struct Incomplete {
    /// Trials that ran to their end (the ones summarised).
    finished: usize,
    /// Trials stopped part-way (not summarised).
    cut_short: Vec<u64>,
    /// Trials that never started.
    not_started: u64,
}

/// Which patches count for coverage.
#[derive(Serialize)]
struct CoverageInfo {
    /// Side of a square patch, metres.
    patch_size: f64,
    /// Patches whose centre is closer than this to a wall do not count, metres.
    wall_margin: f64,
    /// Whether patches the body cannot sweep from the start poses are excluded.
    excludes_unreachable: bool,
    /// The body's footprint, metres.
    body_length: f64,
    body_width: f64,
    patches: PatchCounts,
}

/// Where the robots start: the world's listed poses, then `random` robots placed from
/// each trial's seed at least `clearance` metres from walls and from each other.
#[derive(Serialize)]
struct StartInfo {
    /// `[x, y, heading_deg]` of each listed robot.
    listed: Vec<[f64; 3]>,
    random: u32,
    clearance: Option<f64>,
}

/// Covered fraction of the coverage in progress, across the trials still running, at
/// `times` (a trial stops when its coverages are done).
#[derive(Serialize)]
struct FractionSeries {
    interval: f64,
    times: Vec<f64>,
    running: Vec<usize>,
    mean: Vec<f64>,
    min: Vec<f64>,
    max: Vec<f64>,
}

#[derive(Serialize)]
struct Timing {
    wall_seconds: f64,
    threads: usize,
    physics_steps_per_second: f64,
    sim_seconds_per_wall_second: f64,
}

/// Runs `antcov sim`.
pub fn run(args: SimArgs) -> anyhow::Result<()> {
    let world = configure(&args)?;
    let stop =
        Until::time(args.duration.unwrap_or(world.spec().run.duration)).coverages(args.coverages);
    if !(stop.max_time.is_finite() && stop.max_time > 0.0) {
        return Err(Usage(format!(
            "--duration {} is out of range: expected a positive number of seconds",
            short(stop.max_time)
        ))
        .into());
    }
    let dt = world.spec().run.dt;
    interval("--sample-every", args.sample_every, dt)?;
    if args.trace.is_some() {
        interval("--trace-every", args.trace_every, dt)?;
    }
    estimate(&world, &args, stop.max_time).check()?;
    let seed = args.trials.seed.unwrap_or(world.spec().run.seed);
    let plan = Plan {
        trials: args.trials.trials,
        seed,
        threads: args.trials.threads,
    };
    let scenario = Scenario::new(world, seed, 0);
    let world = scenario.world();
    // One simulation up front reports impossible parameters before any thread starts.
    Simulation::new(&scenario).map_err(|e| Usage(format!("{}: {e}", world.origin())))?;

    // The first trial writes the trace and the log (a Mutex because trials run on worker
    // threads).
    let tracer = match &args.trace {
        Some(path) => Some(Tracer::create(path, args.trace_every)?),
        None => None,
    };
    let tracer = Mutex::new(tracer);
    let log = match &args.log.log {
        Some(path) => {
            let options = log_options(&args.log, scenario.world().spec().run.dt)?;
            crate::output_file::refuse_special_log("--log", path)?;
            let (file, writer) = LogFile::create(path, args.log.force).context("--log")?;
            Some((file, McapLog::create(writer, &scenario, &options)?))
        }
        None => None,
    };
    let log: Mutex<Option<TrialLog>> = Mutex::new(log);
    crate::signals::install(
        &STOP,
        "the finished trials will be printed, --trace and --log closed",
    );
    let stop = stop.interrupt(&STOP);
    // Failed side outputs (--trace, --log) and where an interrupted log ends: reported
    // after the results, which they do not stop.
    let side_errors: Mutex<Vec<anyhow::Error>> = Mutex::new(Vec::new());
    let log_note: Mutex<Option<String>> = Mutex::new(None);

    let bar = progress::sim_time_bar(plan.trials, stop.max_time, "sim");
    let done = AtomicU64::new(0);
    let started = Instant::now();
    let results = monte_carlo::run(
        &plan,
        Some(&STOP),
        &|| {
            let n = done.fetch_add(1, Ordering::Relaxed) + 1;
            bar.set_message(format!("{n}/{} trials", plan.trials));
        },
        |trial| -> anyhow::Result<(TrialOutcome, SkippedFaults)> {
            let (trace, log) = if trial.index == 0 {
                (
                    tracer.lock().map_or(None, |mut t| t.take()),
                    log.lock().map_or(None, |mut l| l.take()),
                )
            } else {
                (None, None)
            };
            let (file, log) = log.unzip();
            let mut recorders = (
                trace,
                (
                    log,
                    (
                        Progress(progress::SimTime::new(&bar)),
                        SkippedFaults::default(),
                    ),
                ),
            );
            let begun = Instant::now();
            let (outcome, sim) = Simulation::trial(
                &scenario.with_trial(trial.index),
                &stop,
                args.sample_every,
                &mut recorders,
            )?;
            let (trace, (log, (progress, skipped))) = recorders;
            let reason = outcome.stop;
            progress.0.finish(stop.max_time);
            let mut failed = Vec::new();
            if let (Some(file), Some(log)) = (file, log) {
                let spent = log.spent();
                let finishing = Instant::now();
                let named = format!("--log {}", file.path().display());
                let committed = log
                    .finish(&sim, &ant_log::writer::end_reason(reason))
                    .and_then(|writer| file.commit(writer));
                match committed {
                    Ok(path) => {
                        let logging = (spent + finishing.elapsed()).as_secs_f64();
                        let own = (begun.elapsed().as_secs_f64() - logging).max(1e-9);
                        let bytes = std::fs::metadata(&path).map_or(0, |m| m.len());
                        crate::error::warn(format_args!(
                            "log {}: {:.1} MB; logging took {logging:.2} s on top of the \
                             simulation's own {own:.2} s (+{:.0} %)",
                            path.display(),
                            bytes as f64 / 1e6,
                            100.0 * logging / own
                        ));
                        if reason == StopReason::Interrupted
                            && let Ok(mut note) = log_note.lock()
                        {
                            *note = Some(format!(
                                "the log {} is complete up to there",
                                path.display()
                            ));
                        }
                    }
                    Err(e) => failed.push(anyhow::Error::from(e).context(named)),
                }
            }
            if let Some(t) = trace
                && let Err(e) = t.finish()
            {
                failed.push(e);
            }
            if let Ok(mut errors) = side_errors.lock() {
                errors.extend(failed);
            }
            Ok((outcome, skipped))
        },
    )?;
    let wall_seconds = started.elapsed().as_secs_f64();
    bar.finish_and_clear();
    // Trials that ran to their end, with their index; those Ctrl-C cut short or kept from
    // starting are only counted.
    let mut finished = Vec::with_capacity(results.len());
    let (mut cut_short, mut not_started) = (Vec::new(), 0u64);
    let mut faults_skipped = Vec::new();
    for (i, r) in results.into_iter().enumerate() {
        match r {
            None => not_started += 1,
            Some(r) => {
                let (outcome, skipped) = r?;
                faults_skipped.extend(skipped.0.into_iter().map(|(time, what)| SkippedFault {
                    trial: i as u64,
                    time,
                    what,
                }));
                if outcome.stop == StopReason::Interrupted {
                    cut_short.push((i as u64, outcome.sim_seconds));
                } else {
                    finished.push((i as u64, outcome));
                }
            }
        }
    }
    let incomplete = STOP.load(Ordering::SeqCst).then(|| Incomplete {
        finished: finished.len(),
        cut_short: cut_short.iter().map(|&(i, _)| i).collect(),
        not_started,
    });
    let (indices, results): (Vec<u64>, Vec<TrialOutcome>) = finished.into_iter().unzip();

    let cover_times: Vec<&[f64]> = results.iter().map(|r| r.cover_times.as_slice()).collect();
    let max_completed = cover_times.iter().map(|c| c.len()).max().unwrap_or(0);
    let coverages = args.coverages.unwrap_or(max_completed.max(1));
    let sim_seconds: f64 = results.iter().map(|r| r.sim_seconds).sum();
    let steps: u64 = results.iter().map(|r| r.steps).sum();
    let report = Report {
        antcov_version: env!("CARGO_PKG_VERSION"),
        world: world.origin().to_string(),
        controller: world.spec().run.controller.name(),
        trails: match world.spec().run.trails {
            TrailSharing::Shared => "shared",
            TrailSharing::Private => "private",
        },
        robots: world.robot_count(),
        seed,
        trials: plan.trials,
        duration: stop.max_time,
        coverage_rule: world.patches().rule(),
        coverage: coverage_info(world),
        set: args.set.iter().map(ToString::to_string).collect(),
        stop_after_coverages: args.coverages,
        sample_every: args.sample_every,
        start: StartInfo {
            listed: world
                .listed_starts()
                .iter()
                .map(|p| [p.x, p.y, p.heading.to_degrees()])
                .collect(),
            random: world.spec().random_robots.as_ref().map_or(0, |r| r.count),
            clearance: world.spec().random_robots.as_ref().map(|r| r.clearance),
        },
        scenario: &scenario,
        scenario_hash: format!("{:016x}", scenario.hash()?),
        coverages: monte_carlo::summarize_coverages(&cover_times, coverages),
        trials_hitting_time_cap: results
            .iter()
            .filter(|r| r.stop == StopReason::TimeCap)
            .count(),
        covered_fraction: fraction_series(&results, args.sample_every),
        stuck_events: results
            .iter()
            .enumerate()
            .flat_map(|(i, r)| {
                let trial = indices[i];
                r.stuck.iter().map(move |&(time, robot)| StuckEvent {
                    trial,
                    robot: robot.0,
                    time,
                })
            })
            .collect(),
        faults_skipped,
        sim_seconds,
        incomplete,
        timing: Timing {
            wall_seconds,
            threads: crate::budget::worker_threads(plan.threads),
            physics_steps_per_second: steps as f64 / wall_seconds.max(1e-9),
            sim_seconds_per_wall_second: sim_seconds / wall_seconds.max(1e-9),
        },
    };
    let mut out = crate::error::stdout();
    if args.trials.json {
        serde_json::to_writer_pretty(&mut out, &report)?;
        writeln!(out)?;
    } else {
        print_table(&mut out, &report)?;
    }
    drop(out);
    let side_errors = side_errors.into_inner().unwrap_or_default();
    if let Some(i) = &report.incomplete {
        let mut msg = format!(
            "interrupted: {} of {} trial(s) finished and reported",
            i.finished, plan.trials
        );
        if let Some(&(trial, t)) = cut_short.first() {
            msg += &format!("; trial {trial} stopped at {t:.1} simulated s");
        }
        if let Some(note) = log_note.into_inner().ok().flatten() {
            msg += &format!("; {note}");
        }
        for e in &side_errors {
            crate::error::warn(format_args!("antcov: {}", crate::error::one_line(e)));
        }
        return Err(crate::error::Interrupted(msg).into());
    }
    let mut side_errors = side_errors.into_iter();
    match side_errors.next() {
        None => Ok(()),
        Some(first) => {
            for e in side_errors {
                crate::error::warn(format_args!("antcov: {}", crate::error::one_line(&e)));
            }
            Err(first.context("the results above are complete"))
        }
    }
}

/// Refuses an interval `flag` shorter than the physics step `dt` (nothing happens between
/// two steps) or not finite.
fn interval(flag: &str, every: f64, dt: f64) -> anyhow::Result<()> {
    if every.is_finite() && every >= dt * (1.0 - 1e-9) {
        return Ok(());
    }
    Err(Usage(format!(
        "{flag} {} is out of range: expected at least the physics step run.dt = {dt:.6} s",
        short(every)
    ))
    .into())
}

/// What the run will allocate: every trial's results, and the trail rasters, coverage
/// patches and robots of the trials running at once.
fn estimate(world: &World, args: &SimArgs, duration: f64) -> crate::budget::Estimate {
    let spec = world.spec();
    let trials = args.trials.trials;
    let flight = crate::budget::in_flight(args.trials.threads, trials);
    let samples = (duration / args.sample_every).floor() + 2.0;
    let b = world.terrain().bounds();
    let cell = f64::from(spec.trail.cell_size_m);
    let raster = (b.width() / cell).ceil() * (b.height() / cell).ceil() * 2.0;
    let robots = world.robot_count() as f64;
    let rasters = match spec.run.trails {
        TrailSharing::Shared => 1.0,
        TrailSharing::Private => robots,
    };
    let patches = world.patches().counts().total as f64;
    let private = match spec.run.trails {
        TrailSharing::Shared => String::new(),
        TrailSharing::Private => format!(" × {robots:.0} robots (private trails)"),
    };
    let mut e = crate::budget::Estimate::default();
    e.add(
        format!(
            "results of --trials {trials} × {} samples (--duration / --sample-every)",
            short(samples)
        ),
        trials as f64 * (samples * 8.0 + 4096.0) + samples * 48.0,
    )
    .add(
        format!(
            "trail rasters at trail.cell_size_m = {}{private} × {flight:.0} trial(s) at once",
            spec.trail.cell_size_m
        ),
        raster * rasters * flight,
    )
    .add(
        format!("coverage of {patches:.0} patches (coverage.patch)"),
        patches * 16.0 * (flight + 1.0),
    )
    .add(
        format!("{robots:.0} robots (--robots)"),
        robots * 64.0 * 1024.0 * flight,
    );
    e
}

/// The `--log-topics` and `--log-rate` flags as log options, checked.
fn log_options(args: &LogArgs, dt: f64) -> anyhow::Result<LogOptions> {
    Ok(LogOptions::from_flags(
        &args.log_topics,
        &args.log_rate,
        dt,
    )?)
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

/// The world with the command line's overrides applied.
fn configure(args: &SimArgs) -> anyhow::Result<World> {
    configure_world(
        &args.world,
        &args.set,
        args.robots,
        args.controller,
        args.trails,
    )
}

/// The world `path` (a file, or a bundled world's name) with the `--set`, `--robots`,
/// `--controller` and `--trails` flags applied, checked.
pub(crate) fn configure_world(
    path: &Path,
    set: &[Setting],
    robots: Option<u32>,
    controller: Option<ControllerArg>,
    trails: Option<MarkingsArg>,
) -> anyhow::Result<World> {
    let mut world =
        world::resolve_path(path, set).with_context(|| "cannot load the world".to_string())?;
    if let Some(n) = robots {
        if n == 0 {
            return Err(Usage("--robots 0 is out of range: expected at least 1".into()).into());
        }
        // Refused before any placement is tried: more bodies than the terrain's area holds.
        let b = world.terrain().bounds();
        let body = world.body();
        let fit = b.width() * b.height() / (4.0 * body.half_length * body.half_width);
        if f64::from(n) > fit {
            return Err(Usage(format!(
                "--robots {n} is out of range: at most {:.0} bodies of {} × {} m fit in the \
                 terrain's {:.1} m²",
                fit.floor(),
                2.0 * body.half_length,
                2.0 * body.half_width,
                b.width() * b.height()
            ))
            .into());
        }
        world = world
            .with_robot_count(n)
            .map_err(|e| Usage(format!("--robots {n}: {e}")))?;
    }
    let controller = controller.map(|c| match c {
        ControllerArg::Pebbles => ControllerKind::Pebbles,
        ControllerArg::NoTrails => ControllerKind::NoTrails,
    });
    let trails = trails.map(|t| match t {
        MarkingsArg::Shared => TrailSharing::Shared,
        MarkingsArg::Private => TrailSharing::Private,
    });
    Ok(world.with_run(controller, trails)?)
}

fn fraction_series(results: &[TrialOutcome], every: f64) -> FractionSeries {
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

fn print_table(out: &mut impl Write, r: &Report) -> std::io::Result<()> {
    // The no-trails controller senses no trails, so whose trails it senses does not apply.
    let trails = if r.controller == ControllerKind::NoTrails.name() {
        String::new()
    } else {
        format!(", {} trails", r.trails)
    };
    writeln!(
        out,
        "{} with {} robot(s), {} controller{trails}, {} trial(s), seed {}, up to {} s simulated",
        r.world, r.robots, r.controller, r.trials, r.seed, r.duration
    )?;
    writeln!(out, "coverage counts {}", r.coverage_rule)?;
    writeln!(out, "cover time in simulated seconds:")?;
    super::coverage_table::write(out, &r.coverages)?;
    let f = &r.covered_fraction;
    // Only trials the time cap stopped have a coverage in progress at the end; the others
    // stopped when their last coverage completed.
    if let (Some(&last), Some(&t), Some(&n)) = (f.mean.last(), f.times.last(), f.running.last())
        && r.trials_hitting_time_cap > 0
    {
        writeln!(
            out,
            "covered fraction of the coverage in progress at {t:.0} s: {:.1} % (mean over the {n} trial(s) the {} s cap stopped)",
            100.0 * last,
            r.duration
        )?;
    }
    writeln!(out, "stuck events: {}", r.stuck_events.len())?;
    if let Some(first) = r.faults_skipped.first() {
        writeln!(
            out,
            "faults skipped: {} (the first in trial {} at {:.1} s: {})",
            r.faults_skipped.len(),
            first.trial,
            first.time,
            first.what
        )?;
    }
    if let Some(i) = &r.incomplete {
        writeln!(
            out,
            "INTERRUPTED: {} of {} trial(s) finished (summarised above), {} cut short, {} not started",
            i.finished,
            r.trials,
            i.cut_short.len(),
            i.not_started
        )?;
    }
    writeln!(
        out,
        "{:.1} s wall for {:.0} simulated s: {:.0}x real time on {} thread(s)",
        r.timing.wall_seconds,
        r.sim_seconds,
        r.timing.sim_seconds_per_wall_second,
        r.timing.threads
    )
}
