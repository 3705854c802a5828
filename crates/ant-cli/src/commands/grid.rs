//! `antcov grid`: ant coverage rules on a grid, many seeded trials, cover time per
//! coverage index.

use std::io::Write;
use std::time::Instant;

use ant_core::grid::{Connectivity, Grid};
use ant_core::grid_batch;
use ant_core::grid_sim::{GridConfig, GridSim, Markings, Start};
use ant_core::rules::Rule;
use ant_sim::monte_carlo::{self, CoverageSummary, Plan};
use anyhow::Context;
use serde::Serialize;

use crate::cli::{ConnectivityArg, GridArgs, MarkingsArg};
use crate::error::usage;
use crate::progress;

use ant_core::grid::MAX_SIDE;

/// What `--json` prints. Everything outside `timing` is a function of the inputs alone.
#[derive(Serialize)]
struct Report<'a> {
    rule: &'a str,
    k: Option<u32>,
    seed: u64,
    trials: u64,
    robots: usize,
    markings: &'static str,
    connectivity: u8,
    grid: GridInfo,
    max_steps: u64,
    coverages: Vec<CoverageSummary>,
    trials_hitting_step_cap: usize,
    timing: Timing,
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
    let probe = GridSim::new(&config, plan.trial(0).seed)
        .map_err(|e| crate::error::Usage(e.to_string()))?;
    let excluded: Vec<[usize; 2]> = probe
        .excluded_cells()
        .iter()
        .map(|&(x, y)| [x, y])
        .collect();
    let coverable_cells = probe.coverage().coverable_count();
    drop(probe);

    let bar = progress::bar(plan.trials, "grid");
    let started = Instant::now();
    let outcomes = monte_carlo::run_chunks(&plan, |trials| {
        let seeds = trials.iter().map(|t| t.seed);
        grid_batch::run_trials(&config, seeds, args.coverages, args.max_steps, &|| {
            bar.inc(1)
        })
    })?;
    let wall_seconds = started.elapsed().as_secs_f64();
    bar.finish_and_clear();
    let outcomes = outcomes?;

    let cover_times: Vec<&[f64]> = outcomes.iter().map(|o| o.cover_times.as_slice()).collect();
    let robot_steps: u64 = outcomes.iter().map(|o| o.robot_steps).sum();
    let threads = if plan.threads == 0 {
        rayon_threads()
    } else {
        plan.threads
    };
    let report = Report {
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
        max_steps: args.max_steps,
        coverages: monte_carlo::summarize_coverages(&cover_times, args.coverages),
        trials_hitting_step_cap: outcomes.iter().filter(|o| o.hit_step_cap).count(),
        timing: Timing {
            wall_seconds,
            threads,
            robot_steps,
            robot_steps_per_second: robot_steps as f64 / wall_seconds.max(1e-9),
        },
    };
    let mut out = std::io::stdout().lock();
    if args.trials.run.json {
        serde_json::to_writer_pretty(&mut out, &report)?;
        writeln!(out)?;
    } else {
        print_table(&mut out, &report)?;
    }
    Ok(())
}

fn rayon_threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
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
            let text = std::fs::read_to_string(path)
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
    writeln!(
        out,
        "{:.3} s wall, {:.0} million robot-steps/s on {} thread(s)",
        r.timing.wall_seconds,
        r.timing.robot_steps_per_second / 1e6,
        r.timing.threads
    )
}
