//! One part of a grid experiment (one rule, or one marking mode): many seeded trials of a
//! [`GridConfig`] on the Monte Carlo runner, stopping cleanly on Ctrl-C.

use ant_core::grid_sim::{GridConfig, GridOutcome, GridSim};

use super::report::{Figure, Point, Report, Series};
use super::trial_source::{self, TrialSource};
use super::{Context, ExperimentError, InvalidRun, Spec};
use crate::monte_carlo::{self, CoverageSummary};

/// Step cap per trial (rounds): far above every cover time these experiments see (the
/// modified-node-counting peak on 15 x 15 is about 3·10⁴ rounds per coverage), so only a
/// broken rule would hit it; trials that do are counted, never dropped.
pub const MAX_STEPS: u64 = 50_000_000;

/// The cover times of the trials of one part that ran.
pub struct GridPart {
    /// Legend / table label.
    pub label: String,
    /// Trials planned.
    pub planned: u64,
    /// `cover_times[trial][coverage]` of the trials that ran, in trial order (a trial that
    /// hit the step cap has fewer than the requested coverages).
    pub cover_times: Vec<Vec<f64>>,
    /// Trials that hit [`MAX_STEPS`].
    pub hit_cap: usize,
    /// Coverages requested per trial.
    pub coverages: usize,
}

impl GridPart {
    /// Runs `plan.trials` trials of `config` for `coverages` coverages. Skips everything
    /// if the run is already stopped.
    pub fn run(
        ctx: &Context,
        label: &str,
        config: &GridConfig,
        trials: u64,
        coverages: usize,
    ) -> Result<Self, ExperimentError> {
        let plan = ctx.plan(trials);
        // Report bad parameters before any thread starts.
        GridSim::new(config, plan.trial(0).seed)
            .map_err(|e| ExperimentError::Invalid(InvalidRun::Grid(e)))?;
        let fingerprint =
            trial_source::fingerprint(&format!("grid {config:?} {coverages} {MAX_STEPS}"));
        ctx.observer.part_started(label, plan.trials);
        let outcomes: Vec<GridOutcome> = match ctx.source {
            TrialSource::Assemble(assembly) => {
                let out = assembly.take::<GridOutcome>(label, fingerprint, plan.trials)?;
                for _ in &out {
                    ctx.observer.trial_finished();
                }
                out
            }
            source => {
                let range = source.range(plan.trials);
                let ran = monte_carlo::run_range(
                    &plan,
                    range.clone(),
                    Some(ctx.stop),
                    &|| ctx.observer.trial_finished(),
                    |t| GridSim::new(config, t.seed).map(|mut sim| sim.run(coverages, MAX_STEPS)),
                )?;
                let mut done = Vec::new();
                for (o, trial) in ran.into_iter().zip(range) {
                    if let Some(o) = o.transpose()? {
                        done.push((trial, o));
                    }
                }
                source.keep(label, fingerprint, plan.trials, done)?
            }
        };
        ctx.observer.part_finished(label);
        let mut cover_times = Vec::new();
        let mut hit_cap = 0;
        for o in outcomes {
            hit_cap += usize::from(o.hit_step_cap);
            cover_times.push(o.cover_times);
        }
        Ok(Self {
            label: label.to_string(),
            planned: plan.trials,
            cover_times,
            hit_cap,
            coverages,
        })
    }

    /// Trials that ran.
    pub fn finished(&self) -> usize {
        self.cover_times.len()
    }

    /// What an interrupted run left out of this part, if anything.
    pub fn missing(&self) -> Option<String> {
        super::missing_trials(&self.label, self.planned, self.finished() as u64)
    }

    /// Per-coverage summaries over the trials that ran.
    pub fn summaries(&self) -> Vec<CoverageSummary> {
        monte_carlo::summarize_coverages(&self.cover_times, self.coverages)
    }

    /// The cover time of coverage `index` (1-based) of every trial that completed it.
    pub fn column(&self, index: usize) -> Vec<f64> {
        self.cover_times
            .iter()
            .filter_map(|t| t.get(index - 1).copied())
            .collect()
    }

    /// Per trial, the mean cover time of coverages `from..=to` (trials that completed
    /// them all): one independent number per trial, unlike the coverages of one trial.
    pub fn window_means(&self, from: usize, to: usize) -> Vec<f64> {
        self.cover_times
            .iter()
            .filter(|t| t.len() >= to)
            .map(|t| t[from - 1..to].iter().sum::<f64>() / (to + 1 - from) as f64)
            .collect()
    }

    /// The plotted series: mean and CI per coverage index.
    pub fn series(&self) -> Series {
        Series {
            name: self.label.clone(),
            points: self.summaries().into_iter().map(Point::from).collect(),
        }
    }
}

/// The report of grid experiment `spec` whose parts are `runs` (`trials` each): their
/// series, and what an interrupted run did not finish; rows, checks, parameters and notes
/// to be filled in.
pub fn report(
    spec: &Spec,
    title: String,
    ctx: &Context,
    trials: u64,
    figure: Figure,
    runs: &[GridPart],
) -> Report {
    let mut r = Report::new(spec, title, ctx.settings(trials), figure);
    r.series = runs.iter().map(GridPart::series).collect();
    r.set_missing(runs.iter().filter_map(GridPart::missing).collect());
    r
}
