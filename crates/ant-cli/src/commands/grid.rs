//! `antcov grid`: ant coverage rules on a grid, many seeded trials, cover time per
//! coverage index.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use ant_core::grid::Connectivity;
use ant_core::grid_sim::{GridConfig, Markings};
use ant_sim::runs::grid::{GridReport, GridSpec, Prepared};
use ant_sim::runs::summary;
use anyhow::Context;

use crate::cli::{ConnectivityArg, GridArgs, MarkingsArg};
use crate::progress;
use ant_log::grid::{GridLogOptions, GridRun, Logged, log_run};
use ant_log::writer::LogFile;

/// Runs `antcov grid`.
pub fn run(args: GridArgs) -> anyhow::Result<()> {
    let spec = spec(&args);
    // Checked before the trial `prepare` builds, which holds a whole trial's memory.
    let config = spec.config().map_err(crate::run_flags::run_error)?;
    estimate(&spec, &config).check()?;
    let prepared = spec.prepare().map_err(crate::run_flags::run_error)?;
    let logged = match &args.log.log {
        Some(path) => Some(GridTrialLog::start(&args, &prepared, path)?.write()?),
        None => None,
    };
    let bar = progress::bar(prepared.spec.trials, "grid");
    // With --log a signal handler is installed, so a signal is seen between parts of the
    // trials instead of ending the process.
    let run = prepared
        .run(Some(&STOP), &|| bar.inc(1))
        .map_err(crate::run_flags::run_error)?;
    bar.finish_and_clear();
    if let (Some(logged), Some(first)) = (&logged, run.outcomes.first())
        && logged.cover_times != first.cover_times
    {
        anyhow::bail!(
            "internal error: the logged trial's cover times differ from trial 0's: please report it"
        );
    }
    let mut out = crate::error::stdout();
    if args.trials.run.json {
        serde_json::to_writer_pretty(&mut out, &run.report)?;
        writeln!(out)?;
    } else {
        print_table(&mut out, &run.report)?;
    }
    Ok(())
}

/// The spec of the command line's flags.
fn spec(args: &GridArgs) -> GridSpec {
    GridSpec {
        rule: args.rule.clone(),
        k: args.k,
        size: args.size.0,
        world: args.world.clone(),
        robots: args.robots,
        markings: match args.markings {
            MarkingsArg::Shared => Markings::Shared,
            MarkingsArg::Private => Markings::Private,
        }
        .to_string(),
        connectivity: match args.connectivity {
            ConnectivityArg::Four => 4,
            ConnectivityArg::Eight => 8,
        },
        start: args.start.clone(),
        coverages: args.coverages,
        max_steps: args.max_steps,
        trials: args.trials.trials,
        seed: args.trials.run.seed,
        first_trial: args.first_trial,
        threads: args.trials.run.threads,
    }
}

/// What the run will allocate: the grid, and the markings, coverage and visits of the
/// trials running at once, and every trial's cover times.
fn estimate(spec: &GridSpec, config: &GridConfig) -> crate::budget::Estimate {
    let flight = crate::budget::in_flight(spec.threads, spec.trials);
    let cells = config.grid.width() as f64 * config.grid.height() as f64;
    let (markings, marking_sets) = match config.markings {
        Markings::Shared => (1.0, String::new()),
        Markings::Private => (
            spec.robots as f64,
            format!(" × --robots {} (private)", spec.robots),
        ),
    };
    let directions = if config.rule.marks_edges() {
        config.grid.connectivity().directions() as f64
    } else {
        1.0
    };
    crate::budget::grid_run(
        cells,
        cells * directions * markings,
        &marking_sets,
        spec.robots as f64,
        flight,
        spec.trials,
        spec.coverages,
    )
}

/// The `--log` file of trial 0, written before the trials run.
struct GridTrialLog {
    run: GridRun,
    options: GridLogOptions,
    file: LogFile,
    writer: BufWriter<File>,
}

/// Set by Ctrl-C or SIGTERM while the log is written.
static STOP: AtomicBool = AtomicBool::new(false);

impl GridTrialLog {
    /// Checks the log flags and opens the file (refusing an existing one without --force).
    fn start(args: &GridArgs, p: &Prepared, path: &Path) -> anyhow::Result<Self> {
        let options = GridLogOptions::from_flags(&args.log.log_topics, &args.log.log_rate)?;
        let config = &p.config;
        let run = GridRun {
            rule: config.rule.to_string(),
            k: config.rule.k(),
            map: config.grid.to_ascii(),
            connectivity: match config.grid.connectivity() {
                Connectivity::Four => 4,
                Connectivity::Eight => 8,
            },
            robots: config.robots,
            shared: config.markings == Markings::Shared,
            start: config.start.to_string(),
            seed: p.spec.seed,
            trial_seed: ant_core::rng::trial_seed(p.spec.seed, p.spec.first_trial),
            coverages: p.spec.coverages,
            max_steps: p.spec.max_steps,
        };
        crate::output_file::refuse_special_log("--log", path)?;
        let (file, writer) = LogFile::create(path, args.log.force).context("--log")?;
        Ok(Self {
            run,
            options,
            file,
            writer,
        })
    }

    /// Plays trial 0 into the file and renames it into place; a signal while it plays
    /// finishes the file where the run got to and stops the command.
    fn write(self) -> anyhow::Result<Logged> {
        crate::signals::install(
            &STOP,
            "a log being written is finished where its run got to; no trials are reported",
        );
        let started = Instant::now();
        let named = format!("--log {}", self.file.path().display());
        let (writer, logged) = log_run(&self.run, &self.options, self.writer, &STOP, u64::MAX)
            .with_context(|| named.clone())?;
        let path = self.file.commit(writer).context("--log")?;
        let size = std::fs::metadata(&path).map_or(0, |m| m.len());
        crate::error::warn(format_args!(
            "log {}: trial 0, {} rounds, {} coverage(s), {:.1} MB in {:.2} s",
            path.display(),
            logged.end.rounds,
            logged.cover_times.len(),
            size as f64 / 1e6,
            started.elapsed().as_secs_f64()
        ));
        if logged.end.reason == "interrupted" {
            return Err(crate::error::Interrupted(format!(
                "stopped while writing the log: {} holds the first {} rounds; no trials were run",
                path.display(),
                logged.end.rounds
            ))
            .into());
        }
        Ok(logged)
    }
}

/// The summary lines under the table: only what this run measured.
fn print_summary(out: &mut impl Write, r: &GridReport) -> std::io::Result<()> {
    let s = &r.summary;
    let Some(first) = r.coverages.first().filter(|c| c.n > 0) else {
        return Ok(());
    };
    writeln!(out, "summary of the {} trials:", r.trials)?;
    writeln!(
        out,
        "  first cover time: {:.0} rounds [{:.0}, {:.0}]",
        first.mean, first.ci95[0], first.ci95[1]
    )?;
    match &s.peak {
        Some(p) => writeln!(
            out,
            "  peak (highest mean): coverage {} of {}, {:.0} rounds [{:.0}, {:.0}], {:.1}x the first",
            p.index,
            r.coverages.len(),
            p.mean,
            p.ci95[0],
            p.ci95[1],
            p.mean / s.first
        )?,
        None => {
            if let Some(top) = summary::highest(&r.coverages).filter(|_| r.coverages.len() > 2) {
                let end = if top.index == 1 { "first" } else { "last" };
                writeln!(
                    out,
                    "  peak (highest mean): none inside the run (the mean is highest at coverage {}, the {end})",
                    top.index
                )?;
            }
        }
    }
    if let Some(l) = &s.settled {
        let against_peak = s
            .peak
            .as_ref()
            .map(|p| format!("; the peak is {:.1}x the level", p.mean / l.level.mean))
            .unwrap_or_default();
        let partial = if (l.level.n as u64) < r.trials {
            format!(" over the {} trials that completed them", l.level.n)
        } else {
            String::new()
        };
        writeln!(
            out,
            "  level of the last fifth (mean of coverages {}-{}{partial}): {:.0} rounds [{:.0}, {:.0}], {:.1}x the first{against_peak}",
            l.from,
            l.to,
            l.level.mean,
            l.level.ci95[0],
            l.level.ci95[1],
            l.level.mean / s.first
        )?;
    }
    if r.rule != "random-walk" {
        writeln!(
            out,
            "  the random walk's level on this grid: the same command with --rule random-walk"
        )?;
    }
    Ok(())
}

fn print_table(out: &mut impl Write, r: &GridReport) -> std::io::Result<()> {
    let k = r.k.map(|k| format!(", k = {k}")).unwrap_or_default();
    writeln!(
        out,
        "{} on {}x{} ({} coverable cells{}), {} robot(s), {} markings, {} trials, seed {}",
        r.rule,
        r.grid.width,
        r.grid.height,
        r.grid.coverable_cells,
        k,
        r.robots,
        r.markings,
        r.trials,
        r.seed
    )?;
    if !r.grid.excluded_cells.is_empty() {
        writeln!(
            out,
            "excluded from coverage (unreachable): {} cells",
            r.grid.excluded_cells.len()
        )?;
    }
    writeln!(
        out,
        "cover time in rounds (every robot moves once per round):"
    )?;
    super::coverage_table::write(out, &r.coverages)?;
    print_summary(out, r)?;
    writeln!(
        out,
        "{:.3} s wall, {:.0} million robot-steps/s on {} thread(s)",
        r.timing.wall_seconds,
        r.timing.robot_steps_per_second / 1e6,
        r.timing.threads
    )
}
