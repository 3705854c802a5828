//! Monte Carlo over seeded trials, in parallel on rayon, with results that do not depend
//! on the thread count.
//!
//! Trial `i` gets the seed [`ant_core::rng::trial_seed`]`(master, i)` and nothing else
//! from its surroundings: no thread index, no shared RNG, no wall clock. Results are
//! collected in trial order and reduced sequentially afterwards (rayon's own float
//! reductions depend on how the work was split), so 1 thread and 32 threads give
//! bit-identical summaries. Each trial itself is single-threaded.
//!
//! The runner is generic over what a trial returns, so the grid models and the physics
//! simulator share it; [`summarize_coverages`] turns per-trial cover times into the
//! per-coverage table every command prints.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use ant_core::rng::trial_seed;
use ant_core::stats::{Range, Summary};
use rayon::prelude::*;
use serde::Serialize;

/// Identity of one trial: its index in the run and the seed derived from it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Trial {
    /// 0-based index of the trial.
    pub index: u64,
    /// Seed of every random stream of this trial.
    pub seed: u64,
}

/// How many trials to run, from which master seed, on how many threads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Plan {
    /// Number of trials (≥ 1).
    pub trials: u64,
    /// Master seed; trial `i` uses `trial_seed(seed, i)`.
    pub seed: u64,
    /// Worker threads; 0 means one per available core.
    pub threads: usize,
}

/// Why a Monte Carlo run could not start.
#[derive(Debug, thiserror::Error)]
pub enum MonteCarloError {
    /// Zero trials requested.
    #[error("trials = 0 is out of range: expected at least 1")]
    NoTrials,
    /// The worker pool could not be built (e.g. the OS refused threads).
    #[error("cannot start {threads} worker threads: {message}")]
    ThreadPool {
        /// Requested thread count.
        threads: usize,
        /// What rayon said.
        message: String,
    },
}

/// The worker pool of `plan` (0 threads: one per core).
fn pool(plan: &Plan) -> Result<rayon::ThreadPool, MonteCarloError> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(plan.threads)
        .build()
        .map_err(|e| MonteCarloError::ThreadPool {
            threads: plan.threads,
            message: e.to_string(),
        })
}

impl Plan {
    /// The trials of this plan, in order.
    pub fn trial(&self, index: u64) -> Trial {
        Trial {
            index,
            seed: trial_seed(self.seed, index),
        }
    }
}

/// Runs every trial of `plan` and returns their results in trial order.
///
/// `on_done` is called once after each finished trial (from worker threads, so it must
/// be cheap and `Sync`: a progress bar's `inc`). Setting `stop` makes workers skip the
/// trials that have not started; those come back as `None`, so an interrupted run keeps
/// what finished and says what is missing.
pub fn run<T, F>(
    plan: &Plan,
    stop: Option<&AtomicBool>,
    on_done: &(dyn Fn() + Sync),
    trial: F,
) -> Result<Vec<Option<T>>, MonteCarloError>
where
    T: Send,
    F: Fn(Trial) -> T + Sync,
{
    run_range(plan, 0..plan.trials, stop, on_done, trial)
}

/// [`run`] for the trials of `plan` whose index is in `range` only (clipped to the plan),
/// in index order: a block of a run whose other trials run elsewhere. Trial `i` is
/// `plan.trial(i)` here too, so a block's trials are those of the whole run.
pub fn run_range<T, F>(
    plan: &Plan,
    range: std::ops::Range<u64>,
    stop: Option<&AtomicBool>,
    on_done: &(dyn Fn() + Sync),
    trial: F,
) -> Result<Vec<Option<T>>, MonteCarloError>
where
    T: Send,
    F: Fn(Trial) -> T + Sync,
{
    if plan.trials == 0 {
        return Err(MonteCarloError::NoTrials);
    }
    let end = range.end.min(plan.trials);
    let first = range.start.min(end);
    if first == end {
        return Ok(Vec::new());
    }
    let pool = pool(plan)?;
    let index = |i: u64| usize::try_from(i).unwrap_or(usize::MAX);
    Ok(pool.install(|| {
        (index(first)..index(end))
            .into_par_iter()
            // One trial per task: trials are long and uneven, so stealing must be fine-grained.
            .with_max_len(1)
            .map(|i| {
                let i = i as u64;
                if stop.is_some_and(|s| s.load(Ordering::Relaxed)) {
                    return None;
                }
                let out = trial(plan.trial(i));
                on_done();
                Some(out)
            })
            .collect()
    }))
}

/// Runs every trial of `plan` to the end; a shorthand for [`run`] with no stop flag.
pub fn run_all<T, F>(
    plan: &Plan,
    on_done: &(dyn Fn() + Sync),
    trial: F,
) -> Result<Vec<T>, MonteCarloError>
where
    T: Send,
    F: Fn(Trial) -> T + Sync,
{
    Ok(run(plan, None, on_done, trial)?
        .into_iter()
        .flatten()
        .collect())
}

/// Runs every trial of `plan` in chunks of consecutive trials, one chunk per task:
/// `chunk` gets the trials of a chunk in order and returns their results in that order
/// (a batched runner that steps several trials together, such as
/// `ant_core::grid_batch::run_trials`). Results come back in trial order, so they do not
/// depend on the thread count or on how the trials were split; the first chunk error
/// (in trial order) is returned instead.
pub fn run_chunks<T, E, F>(plan: &Plan, chunk: F) -> Result<Result<Vec<T>, E>, MonteCarloError>
where
    T: Send,
    E: Send,
    F: Fn(&[Trial]) -> Result<Vec<T>, E> + Sync,
{
    if plan.trials == 0 {
        return Err(MonteCarloError::NoTrials);
    }
    let pool = pool(plan)?;
    let trials: Vec<Trial> = (0..plan.trials).map(|i| plan.trial(i)).collect();
    // A few chunks per thread, for balance between uneven chunks.
    let per_chunk = trials
        .len()
        .div_ceil(pool.current_num_threads() * 8)
        .clamp(1, 4096);
    let chunks: Vec<Result<Vec<T>, E>> =
        pool.install(|| trials.par_chunks(per_chunk).map(&chunk).collect());
    let mut out = Vec::with_capacity(trials.len());
    for c in chunks {
        match c {
            Ok(v) => out.extend(v),
            Err(e) => return Ok(Err(e)),
        }
    }
    Ok(Ok(out))
}

/// A counter that worker threads can bump, for callers that want a count, not a bar.
#[derive(Debug, Default)]
pub struct DoneCounter(AtomicU64);

impl DoneCounter {
    /// Adds one finished trial.
    pub fn bump(&self) {
        self.0.fetch_add(1, Ordering::Relaxed);
    }

    /// Finished trials so far.
    pub fn get(&self) -> u64 {
        self.0.load(Ordering::Relaxed)
    }
}

/// Statistics of the cover time of one coverage index across trials.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CoverageSummary {
    /// 1-based coverage index.
    pub index: usize,
    /// Trials that completed this coverage (the statistics are over these).
    pub n: usize,
    /// Trials that did not complete it before their cap: counted, never dropped silently.
    pub not_completed: usize,
    /// Mean cover time of the completed trials.
    pub mean: f64,
    /// Sample standard deviation.
    pub std: f64,
    /// Median.
    pub median: f64,
    /// 95 % confidence interval of the mean, `[low, high]`, taken on the log scale so
    /// that it stays above zero.
    pub ci95: [f64; 2],
}

/// Per-coverage summaries of `cover_times[trial][coverage]` for coverages `1..=coverages`.
/// A trial with fewer than `i` cover times did not complete coverage `i`.
pub fn summarize_coverages<V: AsRef<[f64]>>(
    cover_times: &[V],
    coverages: usize,
) -> Vec<CoverageSummary> {
    let mut column = Vec::with_capacity(cover_times.len());
    (0..coverages)
        .map(|i| {
            column.clear();
            column.extend(
                cover_times
                    .iter()
                    .filter_map(|t| t.as_ref().get(i).copied()),
            );
            let s = Summary::within(&column, Range::Positive);
            CoverageSummary {
                index: i + 1,
                n: s.n,
                not_completed: cover_times.len() - s.n,
                mean: s.mean,
                std: s.std,
                median: s.median,
                ci95: s.ci95,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use ant_core::rng::{Purpose, stream, unit};

    fn noisy_trial(t: Trial) -> Vec<f64> {
        let mut r = stream(t.seed, Purpose::User);
        // A variable amount of work per trial, so that scheduling differs between pools.
        let n = 1 + (t.index % 7) as usize * 50;
        (0..3)
            .map(|_| (0..n).map(|_| unit(&mut r)).sum::<f64>())
            .collect()
    }

    #[test]
    fn results_do_not_depend_on_thread_count() {
        let runs: Vec<Vec<Vec<f64>>> = [1, 2, 8]
            .iter()
            .map(|&threads| {
                run_all(
                    &Plan {
                        trials: 200,
                        seed: 9,
                        threads,
                    },
                    &|| {},
                    noisy_trial,
                )
                .unwrap()
            })
            .collect();
        assert_eq!(runs[0], runs[1]);
        assert_eq!(runs[0], runs[2]);
        let s1 = summarize_coverages(&runs[0], 3);
        let s2 = summarize_coverages(&runs[1], 3);
        assert_eq!(format!("{s1:?}"), format!("{s2:?}"));
    }

    #[test]
    fn chunked_results_do_not_depend_on_thread_count() {
        let plan = |threads| Plan {
            trials: 203,
            seed: 9,
            threads,
        };
        let one = run_all(&plan(1), &|| {}, noisy_trial).unwrap();
        for threads in [1, 2, 8] {
            let chunked = run_chunks(&plan(threads), |ts| {
                Ok::<_, ()>(ts.iter().map(|&t| noisy_trial(t)).collect())
            })
            .unwrap()
            .unwrap();
            assert_eq!(chunked, one);
        }
        let failing = run_chunks(&plan(2), |ts| {
            if ts.iter().any(|t| t.index >= 100) {
                Err(ts[0].index)
            } else {
                Ok(ts.to_vec())
            }
        })
        .unwrap();
        assert!(matches!(failing, Err(i) if i <= 100));
    }

    #[test]
    fn a_range_runs_the_same_trials_as_the_whole_run() {
        let plan = |threads| Plan {
            trials: 23,
            seed: 4,
            threads,
        };
        let whole = run_all(&plan(2), &|| {}, noisy_trial).unwrap();
        let mut joined = Vec::new();
        for first in (0..30).step_by(7) {
            let block = run_range(&plan(1), first..first + 7, None, &|| {}, noisy_trial).unwrap();
            joined.extend(block.into_iter().flatten());
        }
        assert_eq!(joined, whole);
        // Past the plan's end nothing runs.
        assert!(
            run_range(&plan(1), 40..50, None, &|| {}, noisy_trial)
                .unwrap()
                .is_empty()
        );
    }

    #[test]
    fn trial_seeds_follow_the_master_seed() {
        let a = run_all(
            &Plan {
                trials: 3,
                seed: 1,
                threads: 1,
            },
            &|| {},
            |t| t.seed,
        )
        .unwrap();
        let b = run_all(
            &Plan {
                trials: 3,
                seed: 2,
                threads: 1,
            },
            &|| {},
            |t| t.seed,
        )
        .unwrap();
        assert_eq!(a, (0..3).map(|i| trial_seed(1, i)).collect::<Vec<_>>());
        assert_ne!(a, b);
    }

    #[test]
    fn unfinished_coverages_are_counted() {
        let times = vec![vec![10.0, 20.0], vec![30.0], vec![]];
        let s = summarize_coverages(&times, 3);
        assert_eq!((s[0].n, s[0].not_completed, s[0].mean), (2, 1, 20.0));
        assert_eq!((s[1].n, s[1].not_completed, s[1].mean), (1, 2, 20.0));
        assert_eq!((s[2].n, s[2].not_completed), (0, 3));
        assert!(s[2].mean.is_nan());
    }

    #[test]
    fn progress_and_stop() {
        let done = DoneCounter::default();
        let out = run_all(
            &Plan {
                trials: 17,
                seed: 0,
                threads: 2,
            },
            &|| done.bump(),
            |t| t.index,
        )
        .unwrap();
        assert_eq!(out, (0..17).collect::<Vec<_>>());
        assert_eq!(done.get(), 17);
        let stop = AtomicBool::new(true);
        let skipped = run(
            &Plan {
                trials: 5,
                seed: 0,
                threads: 1,
            },
            Some(&stop),
            &|| {},
            |t| t.index,
        )
        .unwrap();
        assert!(skipped.iter().all(Option::is_none));
        assert!(matches!(
            run_all(
                &Plan {
                    trials: 0,
                    seed: 0,
                    threads: 1
                },
                &|| {},
                |t| t.index
            ),
            Err(MonteCarloError::NoTrials)
        ));
    }
}
