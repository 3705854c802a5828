//! `antcov sim WORLD`: the simulated Pebbles robots in a world, over seeded trials: cover
//! times per coverage, covered fraction over time, stuck events.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::Instant;

use ant_sim::field::short;
use ant_sim::runs::RunError;
use ant_sim::runs::sim::{Prepared, SimReport, SimSpec, TrialHooks};
use ant_sim::sim::{Recorder, Simulation, StopReason, TrialOutcome};
use ant_sim::world::schema::{ControllerKind, TrailSharing};

use anyhow::Context;

use super::trace::Tracer;
use crate::cli::{LogArgs, SimArgs};
use crate::error::Usage;
use crate::progress;
use ant_log::writer::LogFile;
use ant_log::{LogOptions, McapLog};

/// The recorder of the `--log` file.
type TrialLog = McapLog<BufWriter<File>>;

/// Set by Ctrl-C or SIGTERM: the trials stop, the finished ones are reported and
/// `--trace` and `--log` are closed.
static STOP: AtomicBool = AtomicBool::new(false);

/// Moves the progress bar in simulated seconds.
struct Progress(progress::SimTime);

impl Recorder for Progress {
    fn on_step(&mut self, sim: &Simulation) {
        self.0.at(sim.time());
    }
}

/// Runs `antcov sim`.
pub fn run(args: SimArgs) -> anyhow::Result<()> {
    let prepared = spec(&args)
        .prepare()
        .map_err(|e| sim_error(e, &args.world))?;
    if args.trace.is_some() {
        let dt = prepared.world().spec().run.dt;
        ant_sim::runs::sim::interval("trace_every", args.trace_every, dt)
            .map_err(crate::run_flags::run_error)?;
    }
    estimate(&prepared).check()?;
    let hooks = Outputs::open(&args, &prepared)?;
    crate::signals::install(
        &STOP,
        "the finished trials will be printed, --trace and --log closed",
    );
    let run = prepared
        .run(Some(&STOP), &hooks)
        .map_err(|e| sim_error(e, &args.world))?;
    hooks.bar.finish_and_clear();
    let mut out = crate::error::stdout();
    if args.trials.json {
        serde_json::to_writer_pretty(&mut out, &run.report)?;
        writeln!(out)?;
    } else {
        print_table(&mut out, &run.report)?;
    }
    drop(out);
    hooks.close(&run.report, &run.cut_short)
}

/// The spec of the command line's flags.
fn spec(args: &SimArgs) -> SimSpec {
    SimSpec {
        world: args.world.to_string_lossy().into_owned(),
        set: args.set.clone(),
        robots: args.robots,
        controller: args.controller.map(crate::run_flags::controller_kind),
        trails: args.trails.map(crate::run_flags::trail_sharing),
        coverages: args.coverages,
        duration: args.duration,
        sample_every: args.sample_every,
        trials: args.trials.trials,
        seed: args.trials.seed,
        first_trial: args.trials.first_trial,
        threads: args.trials.threads,
    }
}

/// A run's error as `antcov sim` says it: a world that builds no simulation is a usage
/// error naming the world.
fn sim_error(e: RunError, world: &Path) -> anyhow::Error {
    match e {
        RunError::Sim(e) => Usage(format!("{}: {e}", world.display())).into(),
        e => crate::run_flags::run_error(e),
    }
}

/// The first trial's `--trace` and `--log`, the progress bar, and what went wrong with
/// them (reported after the results, which they do not stop).
struct Outputs {
    tracer: Mutex<Option<Tracer>>,
    log: Mutex<Option<TrialLog>>,
    log_file: Mutex<Option<LogFile>>,
    bar: indicatif::ProgressBar,
    duration: f64,
    trials: u64,
    done: AtomicU64,
    /// Failed side outputs.
    errors: Mutex<Vec<anyhow::Error>>,
    /// Where an interrupted log ends.
    log_note: Mutex<Option<String>>,
    /// When the first trial began, for the log's share of its time.
    begun: Mutex<Option<Instant>>,
}

impl Outputs {
    /// Opens `--trace` and `--log` (refusing an existing log without --force).
    fn open(args: &SimArgs, p: &Prepared) -> anyhow::Result<Self> {
        let tracer = match &args.trace {
            Some(path) => Some(Tracer::create(path, args.trace_every)?),
            None => None,
        };
        let (log_file, log) = match &args.log.log {
            Some(path) => {
                let options = log_options(&args.log, p.world().spec().run.dt)?;
                crate::output_file::refuse_special_log("--log", path)?;
                let (file, writer) = LogFile::create(path, args.log.force).context("--log")?;
                (
                    Some(file),
                    Some(McapLog::create(writer, &p.scenario, &options)?),
                )
            }
            None => (None, None),
        };
        Ok(Self {
            tracer: Mutex::new(tracer),
            log: Mutex::new(log),
            log_file: Mutex::new(log_file),
            bar: progress::sim_time_bar(p.spec.trials, p.duration, "sim"),
            duration: p.duration,
            trials: p.spec.trials,
            done: AtomicU64::new(0),
            errors: Mutex::new(Vec::new()),
            log_note: Mutex::new(None),
            begun: Mutex::new(None),
        })
    }

    /// Finishes the first trial's log and says what it cost.
    fn finish_log(&self, file: LogFile, log: TrialLog, sim: &Simulation, reason: StopReason) {
        let spent = log.spent();
        let finishing = Instant::now();
        let named = format!("--log {}", file.path().display());
        let committed = log
            .finish(sim, &ant_log::writer::end_reason(reason))
            .and_then(|writer| file.commit(writer));
        let path = match committed {
            Ok(path) => path,
            Err(e) => return self.failed(anyhow::Error::from(e).context(named)),
        };
        let logging = (spent + finishing.elapsed()).as_secs_f64();
        let begun = self.begun.lock().ok().and_then(|b| *b);
        let own = (begun.map_or(0.0, |b| b.elapsed().as_secs_f64()) - logging).max(1e-9);
        let bytes = std::fs::metadata(&path).map_or(0, |m| m.len());
        crate::error::warn(format_args!(
            "log {}: {:.1} MB; logging took {logging:.2} s on top of the simulation's own \
             {own:.2} s (+{:.0} %)",
            path.display(),
            bytes as f64 / 1e6,
            100.0 * logging / own
        ));
        if reason == StopReason::Interrupted
            && let Ok(mut note) = self.log_note.lock()
        {
            *note = Some(format!(
                "the log {} is complete up to there",
                path.display()
            ));
        }
    }

    fn failed(&self, e: anyhow::Error) {
        if let Ok(mut errors) = self.errors.lock() {
            errors.push(e);
        }
    }

    /// After the results: an interrupted run or a failed side output ends the command
    /// with an error.
    fn close(self, report: &SimReport, cut_short: &[(u64, f64)]) -> anyhow::Result<()> {
        let errors = self.errors.into_inner().unwrap_or_default();
        if let Some(i) = &report.incomplete {
            let mut msg = format!(
                "interrupted: {} of {} trial(s) finished and reported",
                i.finished, report.trials
            );
            if let Some(&(trial, t)) = cut_short.first() {
                msg += &format!("; trial {trial} stopped at {t:.1} simulated s");
            }
            if let Some(note) = self.log_note.into_inner().ok().flatten() {
                msg += &format!("; {note}");
            }
            for e in &errors {
                crate::error::warn(format_args!("antcov: {}", crate::error::one_line(e)));
            }
            return Err(crate::error::Interrupted(msg).into());
        }
        let mut errors = errors.into_iter();
        match errors.next() {
            None => Ok(()),
            Some(first) => {
                for e in errors {
                    crate::error::warn(format_args!("antcov: {}", crate::error::one_line(&e)));
                }
                Err(first.context("the results above are complete"))
            }
        }
    }
}

impl TrialHooks for Outputs {
    type Recorder = (Option<Tracer>, (Option<TrialLog>, Progress));

    fn begin(&self, index: u64) -> Self::Recorder {
        let (trace, log) = if index == 0 {
            if let Ok(mut b) = self.begun.lock() {
                *b = Some(Instant::now());
            }
            (
                self.tracer.lock().map_or(None, |mut t| t.take()),
                self.log.lock().map_or(None, |mut l| l.take()),
            )
        } else {
            (None, None)
        };
        (trace, (log, Progress(progress::SimTime::new(&self.bar))))
    }

    fn end(
        &self,
        index: u64,
        recorder: Self::Recorder,
        sim: &mut Simulation,
        outcome: &TrialOutcome,
    ) {
        let (trace, (log, progress)) = recorder;
        progress.0.finish(self.duration);
        let n = self.done.fetch_add(1, Ordering::Relaxed) + 1;
        self.bar.set_message(format!("{n}/{} trials", self.trials));
        if index != 0 {
            return;
        }
        let file = self.log_file.lock().ok().and_then(|mut f| f.take());
        if let (Some(file), Some(log)) = (file, log) {
            self.finish_log(file, log, sim, outcome.stop);
        }
        if let Some(t) = trace
            && let Err(e) = t.finish()
        {
            self.failed(e);
        }
    }
}

/// What the run will allocate: every trial's results, and the trail rasters, coverage
/// patches and robots of the trials running at once.
fn estimate(p: &Prepared) -> crate::budget::Estimate {
    let world = p.world();
    let spec = world.spec();
    let trials = p.spec.trials;
    let flight = crate::budget::in_flight(p.spec.threads, trials);
    let samples = (p.duration / p.spec.sample_every).floor() + 2.0;
    let b = world.terrain().bounds();
    let cell = f64::from(spec.trail.cell_size_m);
    let raster = (b.width() / cell).ceil() * (b.height() / cell).ceil() * 2.0;
    let robots = world.robot_count() as f64;
    let (rasters, private) = match spec.run.trails {
        TrailSharing::Shared => (1.0, String::new()),
        TrailSharing::Private => (robots, format!(" × {robots:.0} robots (private trails)")),
    };
    let patches = world.patches().counts().total as f64;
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

fn print_table(out: &mut impl Write, r: &SimReport) -> std::io::Result<()> {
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
