//! `antcov grid`: ant coverage rules on a grid, many seeded trials, cover time per
//! coverage index.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use ant_core::grid::{Connectivity, Grid};
use ant_core::grid_batch;
use ant_core::grid_sim::{GridConfig, GridSim, Markings, Start};
use ant_core::rules::Rule;
use ant_core::stats::{Range, Summary};
use ant_sim::monte_carlo::{self, CoverageSummary, Plan};
use anyhow::Context;
use serde::Serialize;

use crate::cli::{ConnectivityArg, GridArgs, MarkingsArg};
use crate::error::usage;
use crate::progress;
use ant_log::grid::{GridLogOptions, GridRun, Logged, log_run};
use ant_log::writer::LogFile;

use ant_core::grid::MAX_SIDE;

/// What `--json` prints. Everything outside `timing` is a function of the inputs alone.
#[derive(Serialize)]
struct Report<'a> {
    /// The antcov release that made the report.
    antcov_version: &'static str,
    rule: &'a str,
    k: Option<u32>,
    seed: u64,
    trials: u64,
    robots: usize,
    markings: &'static str,
    connectivity: u8,
    grid: GridInfo,
    /// The `--world` map file, or `None` for an open `--size` grid.
    world: Option<String>,
    start: StartInfo,
    max_steps: u64,
    coverages: Vec<CoverageSummary>,
    trials_hitting_step_cap: usize,
    summary: RunSummary,
    timing: Timing,
}

/// Where the robots start: the rule as `--start` takes it, and the cells it resolved to
/// (`None` for `random`, which draws each trial's own).
#[derive(Serialize)]
struct StartInfo {
    rule: String,
    cells: Option<Vec<[usize; 2]>>,
}

/// The shape of the cover-time curve, from this run's trials alone.
#[derive(Serialize)]
struct RunSummary {
    /// Mean cover time of the first coverage.
    first: f64,
    /// The coverage index with the highest mean cover time, when it lies strictly between
    /// the first and the last index (a curve that only rises or only falls has no peak).
    peak: Option<Peak>,
    /// The mean cover time of the last fifth of the coverages, per trial, summarised over
    /// the trials that completed all of them; `None` when that window starts at or before
    /// the peak, or no trial completed it.
    settled: Option<Settled>,
}

#[derive(Serialize)]
struct Peak {
    index: usize,
    mean: f64,
    ci95: [f64; 2],
}

#[derive(Serialize)]
struct Settled {
    /// First and last coverage index of the window.
    from: usize,
    to: usize,
    #[serde(flatten)]
    level: Summary,
}

#[derive(Serialize)]
struct GridInfo {
    width: usize,
    height: usize,
    free_cells: usize,
    coverable_cells: usize,
    /// Free cells that no robot can reach from the start, excluded from coverage.
    excluded_cells: Vec<[usize; 2]>,
}

#[derive(Serialize)]
struct Timing {
    wall_seconds: f64,
    threads: usize,
    robot_steps: u64,
    robot_steps_per_second: f64,
}

/// Runs `antcov grid`.
pub fn run(args: GridArgs) -> anyhow::Result<()> {
    let config = config(&args)?;
    let plan = Plan {
        trials: args.trials.trials,
        seed: args.trials.run.seed,
        threads: args.trials.run.threads,
    };
    // Building one simulation up front reports bad parameters before any thread starts.
    let probe = GridSim::new(&config, plan.trial(0).seed).map_err(|e| {
        // Name the flag the message is about: --start, --robots, --k, else the grid
        // (the map file or the --size one).
        let message = e.to_string();
        let flag = match message.split([' ', '=']).next() {
            Some("start") => format!("--start {}", args.start),
            Some("robots") => format!("--robots {}", args.robots),
            Some("k") => format!("--k {}", args.k),
            _ => match &args.world {
                Some(path) => format!("--world {}", path.display()),
                None => format!("--size {}", args.size),
            },
        };
        crate::error::Usage(format!("{flag}: {message}"))
    })?;
    let excluded: Vec<[usize; 2]> = probe
        .excluded_cells()
        .iter()
        .map(|&(x, y)| [x, y])
        .collect();
    let coverable_cells = probe.coverage().coverable_count();
    let start_cells = probe.positions_xy();
    drop(probe);

    let flight = crate::budget::in_flight(plan.threads, plan.trials);
    let cells = config.grid.width() as f64 * config.grid.height() as f64;
    let markings = match config.markings {
        Markings::Shared => 1.0,
        Markings::Private => args.robots as f64,
    };
    let marking_sets = match config.markings {
        Markings::Shared => String::new(),
        Markings::Private => format!(" × --robots {} (private)", args.robots),
    };
    crate::budget::Estimate::default()
        .add(
            format!(
                "cover times of --trials {} × --coverages {}",
                plan.trials, args.coverages
            ),
            plan.trials as f64 * (args.coverages as f64 * 8.0 + 256.0),
        )
        .add(
            format!("markings of {cells:.0} cells{marking_sets} × {flight:.0} trial(s) at once"),
            cells * markings * 8.0 * flight,
        )
        .check()?;
    let log = match &args.log.log {
        Some(path) => Some(GridTrialLog::start(&args, &config, &plan, path)?),
        None => None,
    };
    let logged = match log {
        Some(l) => Some(l.write()?),
        None => None,
    };
    let bar = progress::bar(plan.trials, "grid");
    let started = Instant::now();
    let outcomes = monte_carlo::run_chunks(&plan, |trials| -> anyhow::Result<_> {
        // With --log a signal handler is installed, so a signal is seen here, between
        // chunks of trials, instead of ending the process.
        if STOP.load(Ordering::Relaxed) {
            return Err(crate::error::Interrupted(
                "stopped before the trials finished: none is reported".into(),
            )
            .into());
        }
        let seeds = trials.iter().map(|t| t.seed);
        Ok(grid_batch::run_trials(
            &config,
            seeds,
            args.coverages,
            args.max_steps,
            &|| bar.inc(1),
        )?)
    })?;
    let wall_seconds = started.elapsed().as_secs_f64();
    bar.finish_and_clear();
    let outcomes = outcomes?;

    let cover_times: Vec<&[f64]> = outcomes.iter().map(|o| o.cover_times.as_slice()).collect();
    let robot_steps: u64 = outcomes.iter().map(|o| o.robot_steps).sum();
    let threads = crate::budget::worker_threads(plan.threads);
    let coverages = monte_carlo::summarize_coverages(&cover_times, args.coverages);
    let summary = summarize(&coverages, &cover_times);
    let report = Report {
        antcov_version: env!("CARGO_PKG_VERSION"),
        rule: &args.rule,
        k: matches!(config.rule, Rule::ModifiedNodeCounting { .. }).then_some(args.k),
        seed: plan.seed,
        trials: plan.trials,
        robots: args.robots,
        markings: match args.markings {
            MarkingsArg::Shared => "shared",
            MarkingsArg::Private => "private",
        },
        connectivity: match args.connectivity {
            ConnectivityArg::Four => 4,
            ConnectivityArg::Eight => 8,
        },
        grid: GridInfo {
            width: config.grid.width(),
            height: config.grid.height(),
            free_cells: config.grid.free_cells(),
            coverable_cells,
            excluded_cells: excluded,
        },
        world: args.world.as_ref().map(|p| p.display().to_string()),
        start: StartInfo {
            rule: config.start.to_string(),
            cells: (config.start != Start::Random)
                .then(|| start_cells.iter().map(|&(x, y)| [x, y]).collect()),
        },
        max_steps: args.max_steps,
        coverages,
        trials_hitting_step_cap: outcomes.iter().filter(|o| o.hit_step_cap).count(),
        summary,
        timing: Timing {
            wall_seconds,
            threads,
            robot_steps,
            robot_steps_per_second: robot_steps as f64 / wall_seconds.max(1e-9),
        },
    };
    if let (Some(logged), Some(first)) = (&logged, outcomes.first())
        && logged.cover_times != first.cover_times
    {
        anyhow::bail!(
            "internal error: the logged trial's cover times differ from trial 0's: please report it"
        );
    }
    let mut out = crate::error::stdout();
    if args.trials.run.json {
        serde_json::to_writer_pretty(&mut out, &report)?;
        writeln!(out)?;
    } else {
        print_table(&mut out, &report)?;
    }
    Ok(())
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
    fn start(
        args: &GridArgs,
        config: &GridConfig,
        plan: &Plan,
        path: &Path,
    ) -> anyhow::Result<Self> {
        let options = GridLogOptions::from_flags(&args.log.log_topics, &args.log.log_rate)?;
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
            seed: plan.seed,
            trial_seed: plan.trial(0).seed,
            coverages: args.coverages,
            max_steps: args.max_steps,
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

fn config(args: &GridArgs) -> anyhow::Result<GridConfig> {
    let rule: Rule = match args.rule.parse() {
        Ok(Rule::ModifiedNodeCounting { .. }) => Rule::ModifiedNodeCounting { k: args.k },
        Ok(rule) => rule,
        Err(e) => return usage(format!("--rule: {e}")),
    };
    let connectivity = match args.connectivity {
        ConnectivityArg::Four => Connectivity::Four,
        ConnectivityArg::Eight => Connectivity::Eight,
    };
    let grid = match &args.world {
        Some(path) => {
            let text = ant_sim::world::read_text(path)
                .with_context(|| format!("cannot read {}", path.display()))?;
            Grid::from_ascii(&text, connectivity).with_context(|| format!("{}", path.display()))?
        }
        None => {
            let (w, h) = parse_size(&args.size)?;
            Grid::open(w, h, connectivity)
                .map_err(|e| crate::error::Usage(format!("--size: {e}")))?
        }
    };
    let start: Start = args
        .start
        .parse()
        .or_else(|e| usage(format!("--start: {e}")))?;
    Ok(GridConfig {
        grid,
        rule,
        robots: args.robots,
        markings: match args.markings {
            MarkingsArg::Shared => Markings::Shared,
            MarkingsArg::Private => Markings::Private,
        },
        start,
        faults: Vec::new(),
    })
}

fn parse_size(size: &str) -> anyhow::Result<(usize, usize)> {
    let bad = || {
        usage(format!(
            "--size {size:?}: expected WIDTHxHEIGHT with each side in 1..={MAX_SIDE}, e.g. 15x15"
        ))
    };
    let Some((w, h)) = size.split_once(['x', 'X']) else {
        return bad();
    };
    match (w.trim().parse::<usize>(), h.trim().parse::<usize>()) {
        (Ok(w), Ok(h)) if (1..=MAX_SIDE).contains(&w) && (1..=MAX_SIDE).contains(&h) => Ok((w, h)),
        _ => bad(),
    }
}

/// The first cover time, the peak and the level of the last fifth of `coverages`, whose
/// per-trial cover times are `cover_times`.
fn summarize(coverages: &[CoverageSummary], cover_times: &[&[f64]]) -> RunSummary {
    let last = coverages.len();
    let peak = coverages
        .iter()
        .filter(|c| c.n > 0)
        .max_by(|a, b| a.mean.total_cmp(&b.mean))
        .filter(|c| c.index > 1 && c.index < last)
        .map(|c| Peak {
            index: c.index,
            mean: c.mean,
            ci95: c.ci95,
        });
    let from = last - last / 5 + 1;
    let settled = (last >= 5 && peak.as_ref().is_none_or(|p| p.index < from))
        .then(|| {
            let levels: Vec<f64> = cover_times
                .iter()
                .filter_map(|t| t.get(from - 1..last))
                .map(|w| w.iter().sum::<f64>() / w.len() as f64)
                .collect();
            (!levels.is_empty()).then(|| Settled {
                from,
                to: last,
                level: Summary::within(&levels, Range::Positive),
            })
        })
        .flatten();
    RunSummary {
        first: coverages.first().map_or(f64::NAN, |c| c.mean),
        peak,
        settled,
    }
}

/// The summary lines under the table: only what this run measured.
fn print_summary(out: &mut impl Write, r: &Report) -> std::io::Result<()> {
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
            if let Some(top) = r
                .coverages
                .iter()
                .filter(|c| c.n > 0)
                .max_by(|a, b| a.mean.total_cmp(&b.mean))
                .filter(|_| r.coverages.len() > 2)
            {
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

fn print_table(out: &mut impl Write, r: &Report) -> std::io::Result<()> {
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
