//! `antcov sim WORLD`: the simulated Pebbles robots in a world, over seeded trials: cover
//! times per coverage, covered fraction over time, stuck events.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::Instant;

use ant_sim::monte_carlo::{self, CoverageSummary, Plan};
use ant_sim::patches::PatchCounts;
use ant_sim::scenario::Scenario;
use ant_sim::sim::{Recorder, Simulation, StopReason, TrialOutcome, Until};
use ant_sim::world::schema::{ControllerKind, TrailSharing};
use ant_sim::world::{self, Setting, World};
use anyhow::Context;
use serde::Serialize;

use super::trace::Tracer;
use crate::cli::{ControllerArg, LogArgs, MarkingsArg, SimArgs};
use crate::error::Usage;
use crate::mcap_log::writer::LogFile;
use crate::mcap_log::{LogOptions, McapLog};
use crate::progress;

/// The `--log` file of the first trial, and its recorder.
type TrialLog = (LogFile, McapLog<BufWriter<File>>);

/// Set by Ctrl-C or SIGTERM while a `--log` is written: the run stops and the log is
/// finished.
static STOP: AtomicBool = AtomicBool::new(false);

/// Moves the progress bar in simulated seconds.
struct Progress<'a>(progress::SimTime<'a>);

impl Recorder for Progress<'_> {
    fn on_step(&mut self, sim: &Simulation) {
        self.0.at(sim.time());
    }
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
    sim_seconds: f64,
    timing: Timing,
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
            stop.max_time
        ))
        .into());
    }
    if !(args.sample_every.is_finite() && args.sample_every > 0.0) {
        return Err(Usage(format!(
            "--sample-every {} is out of range: expected > 0 seconds",
            args.sample_every
        ))
        .into());
    }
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
            let (file, writer) = LogFile::create(path, args.log.force)?;
            install_stop();
            Some((file, McapLog::create(writer, &scenario, &options)?))
        }
        None => None,
    };
    let logging = log.is_some();
    let log: Mutex<Option<TrialLog>> = Mutex::new(log);
    let stop = if logging { stop.interrupt(&STOP) } else { stop };

    let bar = progress::sim_time_bar(plan.trials, stop.max_time);
    let done = AtomicU64::new(0);
    let started = Instant::now();
    let results = monte_carlo::run_all(
        &plan,
        &|| {
            let n = done.fetch_add(1, Ordering::Relaxed) + 1;
            bar.set_message(format!("{n}/{} trials", plan.trials));
        },
        |trial| -> anyhow::Result<TrialOutcome> {
            let (trace, log) = if trial.index == 0 {
                (
                    tracer.lock().map_or(None, |mut t| t.take()),
                    log.lock().map_or(None, |mut l| l.take()),
                )
            } else {
                (None, None)
            };
            let (file, log) = log.unzip();
            let mut recorders = (trace, (log, Progress(progress::SimTime::new(&bar))));
            let begun = Instant::now();
            let (outcome, sim) = Simulation::trial(
                &scenario.with_trial(trial.index),
                &stop,
                args.sample_every,
                &mut recorders,
            )?;
            let (trace, (log, progress)) = recorders;
            let reason = outcome.stop;
            progress.0.finish(stop.max_time);
            if let (Some(file), Some(log)) = (file, log) {
                let interrupted = reason == StopReason::Interrupted;
                let spent = log.spent();
                let finishing = Instant::now();
                let writer = log.finish(&sim, &crate::mcap_log::writer::end_reason(reason))?;
                let path = file.commit(writer)?;
                let logging = (spent + finishing.elapsed()).as_secs_f64();
                let own = (begun.elapsed().as_secs_f64() - logging).max(1e-9);
                let bytes = std::fs::metadata(&path).map_or(0, |m| m.len());
                eprintln!(
                    "log {}: {:.1} MB; logging took {logging:.2} s on top of the simulation's \
                     own {own:.2} s (+{:.0} %)",
                    path.display(),
                    bytes as f64 / 1e6,
                    100.0 * logging / own
                );
                if interrupted {
                    anyhow::bail!(crate::error::Interrupted(format!(
                        "stopped at {:.1} simulated s; the log {} is complete up to there",
                        sim.time(),
                        path.display()
                    )));
                }
            }
            if let Some(t) = trace {
                t.finish()
                    .map_err(|e| anyhow::anyhow!("--trace: cannot write: {e}"))?;
            }
            Ok(outcome)
        },
    )?;
    let wall_seconds = started.elapsed().as_secs_f64();
    bar.finish_and_clear();
    let results = results.into_iter().collect::<anyhow::Result<Vec<_>>>()?;

    let cover_times: Vec<&[f64]> = results.iter().map(|r| r.cover_times.as_slice()).collect();
    let max_completed = cover_times.iter().map(|c| c.len()).max().unwrap_or(0);
    let coverages = args.coverages.unwrap_or(max_completed.max(1));
    let sim_seconds: f64 = results.iter().map(|r| r.sim_seconds).sum();
    let steps: u64 = results.iter().map(|r| r.steps).sum();
    let report = Report {
        antcov_version: env!("CARGO_PKG_VERSION"),
        world: world.origin().to_string(),
        controller: controller_name(world.spec().run.controller),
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
                r.stuck.iter().map(move |&(time, robot)| StuckEvent {
                    trial: i as u64,
                    robot: robot.0,
                    time,
                })
            })
            .collect(),
        sim_seconds,
        timing: Timing {
            wall_seconds,
            threads: if plan.threads == 0 {
                std::thread::available_parallelism().map_or(1, |n| n.get())
            } else {
                plan.threads
            },
            physics_steps_per_second: steps as f64 / wall_seconds.max(1e-9),
            sim_seconds_per_wall_second: sim_seconds / wall_seconds.max(1e-9),
        },
    };
    let mut out = std::io::stdout().lock();
    if args.trials.json {
        serde_json::to_writer_pretty(&mut out, &report)?;
        writeln!(out)?;
    } else {
        print_table(&mut out, &report)?;
    }
    Ok(())
}

/// The `--log-topics` and `--log-rate` flags as log options, checked.
fn log_options(args: &LogArgs, dt: f64) -> anyhow::Result<LogOptions> {
    LogOptions::from_flags(&args.log_topics, &args.log_rate, dt)
}

/// Ctrl-C and SIGTERM set [`STOP`]; a second one quits at once.
fn install_stop() {
    let installed = ctrlc::set_handler(|| {
        if STOP.swap(true, Ordering::SeqCst) {
            std::process::exit(130);
        }
        eprintln!("\nantcov: stopping; the log will be finished (again to quit at once)");
    });
    if let Err(e) = installed {
        eprintln!("antcov: Ctrl-C will not stop cleanly: {e}");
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

fn controller_name(kind: ControllerKind) -> &'static str {
    match kind {
        ControllerKind::Pebbles => "pebbles",
        ControllerKind::NoTrails => "no-trails",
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

/// The world `name` with the `--set`, `--robots`, `--controller` and `--trails` flags
/// applied, checked.
pub(crate) fn configure_world(
    name: &str,
    set: &[Setting],
    robots: Option<u32>,
    controller: Option<ControllerArg>,
    trails: Option<MarkingsArg>,
) -> anyhow::Result<World> {
    let mut world =
        world::resolve_with(name, set).with_context(|| "cannot load the world".to_string())?;
    if let Some(n) = robots {
        if n == 0 {
            return Err(Usage("--robots 0 is out of range: expected at least 1".into()).into());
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
    writeln!(
        out,
        "{} with {} robot(s), {} controller, {} trails, {} trial(s), seed {}, up to {} s simulated",
        r.world, r.robots, r.controller, r.trails, r.trials, r.seed, r.duration
    )?;
    writeln!(out, "coverage counts {}", r.coverage_rule)?;
    writeln!(out, "cover time in simulated seconds:")?;
    super::coverage_table::write(out, &r.coverages)?;
    let f = &r.covered_fraction;
    if let (Some(&last), Some(&t), Some(&n)) = (f.mean.last(), f.times.last(), f.running.last()) {
        writeln!(
            out,
            "covered fraction of the coverage in progress at {t:.0} s: {:.1} % (mean over the {n} trial(s) still running)",
            100.0 * last
        )?;
    }
    writeln!(out, "stuck events: {}", r.stuck_events.len())?;
    writeln!(
        out,
        "{:.1} s wall for {:.0} simulated s: {:.0}x real time on {} thread(s)",
        r.timing.wall_seconds,
        r.sim_seconds,
        r.timing.sim_seconds_per_wall_second,
        r.timing.threads
    )
}
