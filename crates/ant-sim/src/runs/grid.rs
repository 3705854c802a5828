//! A grid run: trials of an ant coverage rule on a grid (`antcov grid`, `antcov.grid`).

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use ant_core::grid::{Connectivity, Grid, MAX_SIDE};
use ant_core::grid_batch;
use ant_core::grid_sim::{GridConfig, GridOutcome, GridSim, Markings, Start};
use ant_core::rng::trial_seed;
use ant_core::rules::{DEFAULT_K, Rule};
use serde::{Deserialize, Serialize};

use super::summary::{RunSummary, summarize};
use super::{MAX_THREADS, RunError, in_range, spec_error, worker_threads};
use crate::monte_carlo::{self, CoverageSummary, Plan};

/// Default rule: modified node counting, the paper's model of saturating trails.
pub const DEFAULT_RULE: &str = "modified-node-counting";
/// Default open grid: 15 × 15 cells, the paper's grid (section VII).
pub const DEFAULT_SIZE: [usize; 2] = [15, 15];
/// Default coverages per trial: 120, as the paper's figure of cover time against
/// coverage index.
pub const DEFAULT_COVERAGES: usize = 120;
/// Most coverages a trial may be asked for (each is a number per trial in the results).
pub const MAX_COVERAGES: usize = 100_000;
/// Default cap on rounds per trial: 50 million, far beyond any rule's cover time on the
/// default grid; a trial that reaches it is counted, not dropped.
pub const DEFAULT_MAX_STEPS: u64 = 50_000_000;
/// Default trials: 200, enough for 95 % confidence intervals of a few percent.
pub const DEFAULT_TRIALS: u64 = 200;
/// Default master seed.
pub const DEFAULT_SEED: u64 = 1;
/// Default start: the top-left free cell.
pub const DEFAULT_START: &str = "corner";

/// Every input of a grid run. The field names are the Python keywords; the CLI's flags
/// are the same names with dashes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GridSpec {
    /// node-counting, modified-node-counting, random-walk, lrta, edge-counting or
    /// vertex-ant-walk.
    pub rule: String,
    /// Modified node counting's k (ignored by the other rules).
    pub k: u32,
    /// Width and height of an open grid (when `world` is `None`).
    pub size: [usize; 2],
    /// An ASCII map file ('.' free, '#' blocked) instead of an open grid.
    pub world: Option<PathBuf>,
    /// Number of robots.
    pub robots: usize,
    /// `shared` or `private` markings.
    pub markings: String,
    /// 4 or 8 neighbours.
    pub connectivity: u8,
    /// `corner`, `random` or `X,Y`.
    pub start: String,
    /// Coverages per trial.
    pub coverages: usize,
    /// Rounds per trial at most.
    pub max_steps: u64,
    /// Number of trials.
    pub trials: u64,
    /// Master seed: trial `i` draws from streams derived from (seed, i).
    pub seed: u64,
    /// Index of the first trial: the run is trials `first_trial .. first_trial + trials`
    /// of `seed` (blocks of one run spread over processes give the run's own trials).
    pub first_trial: u64,
    /// Worker threads (0: one per core); results do not depend on it.
    pub threads: usize,
}

impl Default for GridSpec {
    fn default() -> Self {
        Self {
            rule: DEFAULT_RULE.into(),
            k: DEFAULT_K,
            size: DEFAULT_SIZE,
            world: None,
            robots: 1,
            markings: "shared".into(),
            connectivity: 4,
            start: DEFAULT_START.into(),
            coverages: DEFAULT_COVERAGES,
            max_steps: DEFAULT_MAX_STEPS,
            trials: DEFAULT_TRIALS,
            seed: DEFAULT_SEED,
            first_trial: 0,
            threads: 0,
        }
    }
}

/// What `antcov grid --json` prints. Everything outside `timing` and `antcov_version` is
/// a function of the spec alone.
#[derive(Debug, Clone, Serialize)]
pub struct GridReport {
    /// The antcov release that made the report.
    pub antcov_version: &'static str,
    /// The rule's name.
    pub rule: String,
    /// Modified node counting's k; `None` for the other rules.
    pub k: Option<u32>,
    /// Master seed.
    pub seed: u64,
    /// Index of the first trial.
    pub first_trial: u64,
    /// Number of trials.
    pub trials: u64,
    /// Number of robots.
    pub robots: usize,
    /// `shared` or `private`.
    pub markings: String,
    /// 4 or 8.
    pub connectivity: u8,
    /// The grid and what of it counts.
    pub grid: GridInfo,
    /// The map file, or `None` for an open grid.
    pub world: Option<String>,
    /// Where the robots start.
    pub start: StartInfo,
    /// Rounds per trial at most.
    pub max_steps: u64,
    /// Per-coverage cover-time statistics.
    pub coverages: Vec<CoverageSummary>,
    /// Trials stopped by `max_steps` before their coverages.
    pub trials_hitting_step_cap: usize,
    /// The curve's first value, peak and settled level.
    pub summary: RunSummary,
    /// Wall-clock figures: the only part that differs between runs of the same spec.
    pub timing: GridTiming,
}

/// Where the robots start: the rule as given, and the cells it resolved to (`None` for
/// `random`, which draws each trial's own).
#[derive(Debug, Clone, Serialize)]
pub struct StartInfo {
    /// `corner`, `random` or `X,Y`.
    pub rule: String,
    /// `[x, y]` of each robot's start cell.
    pub cells: Option<Vec<[usize; 2]>>,
}

/// The grid's size and which of its cells count.
#[derive(Debug, Clone, Serialize)]
pub struct GridInfo {
    /// Cells across.
    pub width: usize,
    /// Cells down.
    pub height: usize,
    /// Cells not blocked.
    pub free_cells: usize,
    /// Free cells a robot can reach from the start: the ones coverage counts.
    pub coverable_cells: usize,
    /// Free cells that no robot can reach from the start, excluded from coverage.
    pub excluded_cells: Vec<[usize; 2]>,
}

/// How long the run took.
#[derive(Debug, Clone, Serialize)]
pub struct GridTiming {
    /// Wall-clock seconds of the trials.
    pub wall_seconds: f64,
    /// Worker threads.
    pub threads: usize,
    /// Moves of all robots in all trials.
    pub robot_steps: u64,
    /// `robot_steps` per wall-clock second.
    pub robot_steps_per_second: f64,
}

/// A finished grid run: the report and every trial's outcome in trial order.
#[derive(Debug, Clone)]
pub struct GridRun {
    /// What `--json` prints.
    pub report: GridReport,
    /// Trial `first_trial + i` at `i`.
    pub outcomes: Vec<GridOutcome>,
}

/// A spec checked and resolved: the engine's configuration and what the report says of
/// the grid before any trial runs.
#[derive(Debug, Clone)]
pub struct Prepared {
    /// The spec it came from.
    pub spec: GridSpec,
    /// The engine's configuration.
    pub config: GridConfig,
    grid: GridInfo,
    start_cells: Vec<[usize; 2]>,
}

impl GridSpec {
    /// Checks every field and builds the configuration and one trial of it; an error
    /// names the field.
    pub fn prepare(&self) -> Result<Prepared, RunError> {
        let config = self.config()?;
        // Building one trial reports what only the whole configuration can: a start cell
        // off the grid, too many robots for it, a grid with nothing to cover.
        let probe = GridSim::new(&config, trial_seed(self.seed, self.first_trial))
            .map_err(|e| self.probe_error(e))?;
        let grid = GridInfo {
            width: config.grid.width(),
            height: config.grid.height(),
            free_cells: config.grid.free_cells(),
            coverable_cells: probe.coverage().coverable_count(),
            excluded_cells: probe
                .excluded_cells()
                .iter()
                .map(|&(x, y)| [x, y])
                .collect(),
        };
        let start_cells = probe.positions_xy().iter().map(|&(x, y)| [x, y]).collect();
        Ok(Prepared {
            spec: self.clone(),
            config,
            grid,
            start_cells,
        })
    }

    /// Checks every field and builds the configuration, without building a trial (which
    /// holds a trial's memory: check a memory budget between the two).
    pub fn config(&self) -> Result<GridConfig, RunError> {
        in_range("k", self.k, 1, u32::MAX)?;
        in_range("robots", self.robots, 1, u32::MAX as usize)?;
        in_range("coverages", self.coverages, 1, MAX_COVERAGES)?;
        in_range("max_steps", self.max_steps, 1, u64::MAX)?;
        in_range("trials", self.trials, 1, u64::MAX)?;
        in_range("threads", self.threads, 0, MAX_THREADS)?;
        self.first_trial
            .checked_add(self.trials)
            .ok_or_else(|| spec_error("first_trial", "first_trial + trials overflows 2^64"))?;
        let rule = match self.rule.parse::<Rule>() {
            Ok(Rule::ModifiedNodeCounting { .. }) => Rule::ModifiedNodeCounting { k: self.k },
            Ok(rule) => rule,
            Err(e) => return Err(spec_error("rule", e)),
        };
        let connectivity: Connectivity = self.connectivity.to_string().parse().map_err(|_| {
            spec_error(
                "connectivity",
                format!("{}: expected 4 or 8", self.connectivity),
            )
        })?;
        let grid = self.grid(connectivity)?;
        let markings: Markings = self.markings.parse().map_err(|_| {
            spec_error(
                "markings",
                format!("{:?}: expected shared or private", self.markings),
            )
        })?;
        let start: Start = self.start.parse().map_err(|e| spec_error("start", e))?;
        Ok(GridConfig {
            grid,
            rule,
            robots: self.robots,
            markings,
            start,
            faults: Vec::new(),
        })
    }

    /// The map file's grid, or the open one of `size`.
    fn grid(&self, connectivity: Connectivity) -> Result<Grid, RunError> {
        match &self.world {
            Some(path) => {
                let file = |message: String| RunError::File {
                    field: "world",
                    message,
                };
                let text = crate::world::read_text(path)
                    .map_err(|e| file(format!("cannot read {}: {e}", path.display())))?;
                Grid::from_ascii(&text, connectivity)
                    .map_err(|e| file(format!("{}: {e}", path.display())))
            }
            None => {
                let [w, h] = self.size;
                in_range("size", w, 1, MAX_SIDE)?;
                in_range("size", h, 1, MAX_SIDE)?;
                Grid::open(w, h, connectivity).map_err(|e| spec_error("size", e))
            }
        }
    }

    /// A failed trial build, attributed to the field its message is about: start, robots,
    /// k, else the grid (the map file or the open size).
    fn probe_error(&self, e: ant_core::CoreError) -> RunError {
        let message = e.to_string();
        let field = match message.split([' ', '=']).next() {
            Some("start") => "start",
            Some("robots") => "robots",
            Some("k") => "k",
            _ if self.world.is_some() => "world",
            _ => "size",
        };
        spec_error(field, message)
    }
}

/// Grid trials a worker runs between two looks at the stop flag, so that a stop waits for
/// about as long as 256 trials on the 15 × 15 grid (a quarter of a second): one at a time
/// when trials run one by one; when they are batched, a part of 64 to 256 trials, fewer on
/// larger grids, since each part ends with its last trials in fewer lanes.
fn trials_between_stop_checks(config: &GridConfig) -> usize {
    if grid_batch::is_batched(config) {
        (256 * 225 / config.grid.free_cells().max(1)).clamp(64, 256)
    } else {
        1
    }
}

impl Prepared {
    /// Runs every trial; `on_trial` is called after each (from worker threads), and a
    /// raised `stop` ends the run with [`RunError::Interrupted`].
    pub fn run(
        &self,
        stop: Option<&AtomicBool>,
        on_trial: &(dyn Fn() + Sync),
    ) -> Result<GridRun, RunError> {
        let spec = &self.spec;
        let plan = Plan {
            trials: spec.trials,
            seed: spec.seed,
            threads: spec.threads,
        };
        let per_part = trials_between_stop_checks(&self.config);
        let started = Instant::now();
        let outcomes = monte_carlo::run_chunks(&plan, |chunk| {
            let mut out = Vec::with_capacity(chunk.len());
            for part in chunk.chunks(per_part) {
                if stop.is_some_and(|s| s.load(Ordering::Relaxed)) {
                    return Err(None);
                }
                let seeds = part
                    .iter()
                    .map(|t| trial_seed(spec.seed, spec.first_trial + t.index));
                let done = grid_batch::run_trials(
                    &self.config,
                    seeds,
                    spec.coverages,
                    spec.max_steps,
                    on_trial,
                );
                out.extend(done.map_err(Some)?);
            }
            Ok(out)
        })?;
        let wall_seconds = started.elapsed().as_secs_f64();
        let outcomes = outcomes.map_err(|e| match e {
            Some(e) => self.spec.probe_error(e),
            None => RunError::Interrupted,
        })?;
        let report = self.report(&outcomes, wall_seconds);
        Ok(GridRun { report, outcomes })
    }

    /// The report of `outcomes`, trials `first_trial ..` of this spec in order, which
    /// took `wall_seconds`.
    pub fn report(&self, outcomes: &[GridOutcome], wall_seconds: f64) -> GridReport {
        let spec = &self.spec;
        let cover_times: Vec<&[f64]> = outcomes.iter().map(|o| o.cover_times.as_slice()).collect();
        let coverages = monte_carlo::summarize_coverages(&cover_times, spec.coverages);
        let summary = summarize(&coverages, &cover_times);
        let robot_steps: u64 = outcomes.iter().map(|o| o.robot_steps).sum();
        let config = &self.config;
        GridReport {
            antcov_version: env!("CARGO_PKG_VERSION"),
            rule: config.rule.name().to_string(),
            k: matches!(config.rule, Rule::ModifiedNodeCounting { .. }).then_some(spec.k),
            seed: spec.seed,
            first_trial: spec.first_trial,
            trials: outcomes.len() as u64,
            robots: spec.robots,
            markings: config.markings.to_string(),
            connectivity: spec.connectivity,
            grid: self.grid.clone(),
            world: spec.world.as_ref().map(|p| p.display().to_string()),
            start: StartInfo {
                rule: config.start.to_string(),
                cells: (config.start != Start::Random).then(|| self.start_cells.clone()),
            },
            max_steps: spec.max_steps,
            coverages,
            trials_hitting_step_cap: outcomes.iter().filter(|o| o.hit_step_cap).count(),
            summary,
            timing: GridTiming {
                wall_seconds,
                threads: worker_threads(spec.threads),
                robot_steps,
                robot_steps_per_second: robot_steps as f64 / wall_seconds.max(1e-9),
            },
        }
    }
}

impl GridSpec {
    /// Checks the spec and runs it.
    pub fn run(
        &self,
        stop: Option<&AtomicBool>,
        on_trial: &(dyn Fn() + Sync),
    ) -> Result<GridRun, RunError> {
        self.prepare()?.run(stop, on_trial)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn small() -> GridSpec {
        GridSpec {
            size: [5, 5],
            trials: 12,
            coverages: 6,
            ..GridSpec::default()
        }
    }

    #[test]
    fn a_bad_field_is_named_with_its_range() {
        let cases: [(GridSpec, &str); 7] = [
            (GridSpec { k: 0, ..small() }, "k"),
            (
                GridSpec {
                    size: [0, 5],
                    ..small()
                },
                "size",
            ),
            (
                GridSpec {
                    rule: "nope".into(),
                    ..small()
                },
                "rule",
            ),
            (
                GridSpec {
                    markings: "mine".into(),
                    ..small()
                },
                "markings",
            ),
            (
                GridSpec {
                    connectivity: 6,
                    ..small()
                },
                "connectivity",
            ),
            (
                GridSpec {
                    start: "99,99".into(),
                    ..small()
                },
                "start",
            ),
            (
                GridSpec {
                    threads: 10_000,
                    ..small()
                },
                "threads",
            ),
        ];
        for (spec, field) in cases {
            let e = spec.prepare().err().map(|e| (e.field(), e.to_string()));
            assert_eq!(e.as_ref().and_then(|e| e.0), Some(field), "{e:?}");
        }
    }

    #[test]
    fn blocks_of_a_run_are_the_runs_own_trials() {
        let whole = small().run(None, &|| {}).expect("run");
        let tail = GridSpec {
            first_trial: 5,
            trials: 7,
            ..small()
        }
        .run(None, &|| {})
        .expect("run");
        assert_eq!(whole.outcomes[5..], tail.outcomes[..]);
        assert_eq!(whole.report.trials, 12);
        assert_eq!(tail.report.first_trial, 5);
    }

    #[test]
    fn a_raised_stop_reports_no_trial() {
        let stop = AtomicBool::new(true);
        let e = small().run(Some(&stop), &|| {}).err();
        assert!(matches!(e, Some(RunError::Interrupted)), "{e:?}");
    }

    #[test]
    fn the_spec_reads_with_defaults_and_refuses_unknown_fields() {
        let s: GridSpec = serde_json::from_str(r#"{"k": 10, "size": [6, 7]}"#).expect("spec");
        assert_eq!((s.k, s.size, s.trials), (10, [6, 7], DEFAULT_TRIALS));
        assert!(serde_json::from_str::<GridSpec>(r#"{"kk": 10}"#).is_err());
    }
}
