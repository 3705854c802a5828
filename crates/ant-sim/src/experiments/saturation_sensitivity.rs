//! `saturation-sensitivity`: where the paper's 40× lies for the simulated Pebbles. On a
//! terrain saturated with trails the drop rule points straight ahead, and what still varies
//! the robot's heading is its track slip (`robot.track_slip`): how slowly a robot that
//! barely turns covers the terrain — the random-walk level the cover time settles at —
//! depends steeply on it. The paper gives neither its robot's slip nor TeamBots' motion
//! noise, so this experiment sweeps the slip over a range that brackets the paper's 40×,
//! finds the slip at which the model gives 40× (interpolated), and reports how
//! saturation's peak and calibrate's k move with it. The defaults are not changed.
//!
//! Per slip, two parts of [`super::saturation`]'s runs: trials from a clean terrain (the
//! first cover time, the peak, and the later half's level as far as the time cap lets a
//! trial go) and trials from a terrain saturated from the start, the paper's own check of
//! the random-walk level (VII). The level is the Kaplan-Meier median of the
//! saturated-from-start cover time over that of the first cover time: a trial that does
//! not finish within its cap counts as censored at the cap, not dropped, and a median not
//! reached makes the level a lower bound. Every slip runs the same seeds.
//!
//! The checks are findings about the model's sweep, not claims of the paper, which has no
//! such sweep.

use ant_core::stats::Observed;

use super::bootstrap::{self, CensoredMedian};
use super::calibration;
use super::physics_part::{PhysicsPart, RunOptions};
use super::report::{
    Check, Corner, Estimate, Figure, NOT_COMPARABLE, Parameter, Point, Reason, Reference, Report,
    Row, Series, Verdict, fmt_num,
};
use super::saturation::{self, Growth, PAPER_GROWTH, SETTLED_COVERAGES};
use super::{Context, ExperimentError, spec, terrain};
use crate::world::Setting;

/// Track slips swept on the 10 x 10 m terrain, in increasing order: the default (0.03,
/// [`crate::robot::DEFAULT_TRACK_SLIP`]) and steps between 0.12 and 0.2, where the level
/// falls through 40×. On a uniform floor trail avoidance points straight ahead and only
/// the slip turns the robot. Measured with drops (seed 1, 20 trials per slip and part): at
/// 0.03 and 0.12 no terrain saturated from the start was covered in 10⁶ s (levels above
/// 63-65×), at 0.14 17 of 20 were (33×), at 0.16 all (13×), at 0.2 all (4.0×), so 40× lies
/// near 0.134; a sweep on the 5 mm raster covered none at 0.05 and 0.08 either. At 0.2 a
/// robot driving straight at 0.2 m/s drifts by a standard deviation of 58° in 100 s,
/// against 9° at the default (worlds/README.md).
pub const SLIPS: [f64; 6] = [0.03, 0.12, 0.14, 0.16, 0.18, 0.2];

/// Track slips of `--quick` on the small arena: far apart, so that two trials each show
/// the direction.
pub const QUICK_SLIPS: [f64; 3] = [0.01, 0.05, 0.3];

/// Trials per slip and part: 20, so that every slip's level rests on n ≥ 20. A trial
/// from the saturated start at the small slips runs to its cap of 10⁶ simulated seconds,
/// which makes this the longest experiment (about an hour on two cores), and it is not
/// part of `antcov experiment all`; `--trials 2` shows the direction in a tenth of that.
pub const TRIALS: u64 = 20;

/// Trials per slip and part in `--quick`.
pub const QUICK_TRIALS: u64 = 3;

/// Time cap of a trial from a clean terrain, seconds: about 7 first cover times, enough
/// for the first cover time and the rise; the peak at the default slip (coverage 10 or
/// so) lies beyond it, so the saturation index is mostly a lower bound (said in its row).
pub const MAX_TIME: f64 = 1.5e5;

/// Time cap of a trial from a terrain saturated from the start, seconds: about 45 first
/// cover times, so that a median not reached still says the level lies above 40×.
pub const REFERENCE_MAX_TIME: f64 = 1.0e6;

/// Time cap of a trial from a clean terrain in `--quick`, seconds.
pub const QUICK_MAX_TIME: f64 = terrain::QUICK_MAX_TIME;

/// Time cap of a trial from a saturated start in `--quick`, seconds: about 100 of the
/// arena's first cover times (at 16 000 s the terrain saturated from the start was not
/// covered at slips 0.01 and 0.05, two trials each), so that a median not reached lies
/// well above 40×.
pub const QUICK_REFERENCE_MAX_TIME: f64 = 40_000.0;

/// Grid trials per k of calibrate's k curve ([`calibration::DEFAULT_TRIALS`]).
pub const GRID_TRIALS: u64 = calibration::DEFAULT_TRIALS;

/// Grid trials per k in `--quick`.
pub const QUICK_GRID_TRIALS: u64 = 12;

/// How far the k at the 40× slip may lie from the paper's 170 and still count as "k ≈
/// 170": a factor of 1.5 either way, fixed before the run.
pub const K_TOLERANCE: f64 = 1.5;

/// The paper's k of modified node counting (VII).
pub const PAPER_K: f64 = 170.0;

/// The key of the swept setting.
const SLIP_KEY: &str = "robot.track_slip";

/// Runs the experiment.
pub fn run(ctx: &Context) -> Result<Report, ExperimentError> {
    let spec = spec("saturation-sensitivity")?;
    let budget = Budget::of(ctx);
    // The cheap large slips first, so that an interrupted run keeps the most values.
    let mut levels = Vec::with_capacity(budget.slips.len());
    for &slip in budget.slips.iter().rev() {
        levels.push(Level::run(ctx, &budget, slip)?);
    }
    levels.reverse();
    // Calibrate's g(k) does not depend on the slip: measured once, up to the largest
    // saturation index any slip gave, and inverted for each.
    let goal = levels
        .iter()
        .filter_map(|l| l.onset.as_ref())
        .map(|e| e.ci95[1].max(e.value))
        .fold(0.0, f64::max);
    let grid_ctx = Context {
        trials: None,
        ..*ctx
    };
    let curve = if goal > 0.0 {
        calibration::k_curve(&grid_ctx, budget.grid_trials, goal, &|_, _| {})?
    } else {
        Vec::new()
    };
    for l in &mut levels {
        l.k = l.onset.as_ref().and_then(|e| k_of(&curve, e, l.peaked));
    }
    let at = AtPaper::of(&levels);
    let mut r = Report::new(
        spec,
        format!(
            "Saturation's level against the track slip on the {}",
            terrain::described(ctx)
        ),
        ctx.settings(budget.trials),
        figure(spec.name, ctx, &at),
    );
    r.parameters = parameters(ctx, &budget, &curve);
    r.parameters.push(ctx.trail_parameter());
    r.rows = levels.iter().flat_map(|l| l.rows(&budget)).collect();
    r.rows.extend(at.rows(&levels));
    r.checks = checks(&levels);
    r.series = series(&levels);
    r.notes = notes(&at, &budget);
    let missing: Vec<String> = levels
        .iter()
        .flat_map(|l| [l.clean.missing(), l.reference.missing()])
        .flatten()
        .collect();
    r.set_missing(missing);
    Ok(r)
}

/// The slips, trials and caps of a run.
struct Budget {
    slips: &'static [f64],
    trials: u64,
    max_time: f64,
    ref_max_time: f64,
    stall_time: f64,
    coverages: usize,
    grid_trials: u64,
}

impl Budget {
    fn of(ctx: &Context) -> Self {
        if ctx.quick {
            Self {
                slips: &QUICK_SLIPS,
                trials: ctx.trials_or(TRIALS, QUICK_TRIALS),
                max_time: QUICK_MAX_TIME,
                ref_max_time: QUICK_REFERENCE_MAX_TIME,
                stall_time: saturation::QUICK_STALL_TIME,
                coverages: saturation::QUICK_COVERAGES,
                grid_trials: QUICK_GRID_TRIALS,
            }
        } else {
            Self {
                slips: &SLIPS,
                trials: ctx.trials_or(TRIALS, QUICK_TRIALS),
                max_time: MAX_TIME,
                ref_max_time: REFERENCE_MAX_TIME,
                stall_time: saturation::STALL_TIME,
                coverages: usize::MAX,
                grid_trials: GRID_TRIALS,
            }
        }
    }
}

/// What one slip measured.
struct Level {
    slip: f64,
    clean: PhysicsPart,
    reference: PhysicsPart,
    /// The saturated-from-start cover time over the first, Kaplan-Meier medians.
    level: Option<CensoredMedian>,
    /// Median first cover time, seconds (the level's denominator).
    first: Option<CensoredMedian>,
    /// Later half of the coverages over the first, per clean trial with
    /// [`SETTLED_COVERAGES`] or more.
    settled: Option<Estimate>,
    /// Clean trials with fewer coverages than that.
    unsettled: usize,
    /// Where the clean trials' mean curve saturates, coverage index.
    onset: Option<Estimate>,
    /// Whether every clean trial peaked before its last coverage.
    peaked: Option<bool>,
    /// Calibrate's k for [`Self::onset`].
    k: Option<Estimate>,
}

impl Level {
    fn run(ctx: &Context, b: &Budget, slip: f64) -> Result<Self, ExperimentError> {
        let mut settings = ctx.settings.to_vec();
        settings.push(Setting {
            key: SLIP_KEY.to_string(),
            value: toml::Value::Float(slip),
        });
        let ctx = Context {
            settings: &settings,
            ..*ctx
        };
        let stall = RunOptions {
            stall_time: Some(b.stall_time),
            ..RunOptions::default()
        };
        let clean = PhysicsPart::run_with(
            &ctx,
            &format!("track slip {slip}, clean terrain"),
            &terrain::setup(&ctx, false, b.coverages, b.max_time)?,
            stall,
            b.trials,
        )?;
        let reference = PhysicsPart::run_with(
            &ctx,
            &format!("track slip {slip}, saturated from the start"),
            &terrain::setup(&ctx, false, 1, b.ref_max_time)?,
            RunOptions {
                initial_darkness: Some(1.0),
                ..stall
            },
            b.trials,
        )?;
        Ok(Self::of(slip, clean, reference, ctx.seed))
    }

    fn of(slip: f64, clean: PhysicsPart, reference: PhysicsPart, seed: u64) -> Self {
        let firsts = clean.observed(1);
        let saturated = reference.observed(1);
        let level =
            bootstrap::median_ratio(&saturated, &firsts, false, &mut bootstrap::rng(seed, 4));
        let first = bootstrap::censored_median(&firsts, &mut bootstrap::rng(seed, 5));
        let curve: Vec<&[f64]> = clean
            .cover_times()
            .into_iter()
            .filter(|t| !t.is_empty())
            .collect();
        let settled = bootstrap::mean(&saturation::settled_over_first(&curve), "x");
        let unsettled = saturation::cut_short(&clean);
        Self {
            slip,
            level,
            first,
            settled,
            unsettled,
            onset: super::peak::saturation_estimate(&curve, seed),
            peaked: Growth::of(&clean).peaked_before_end(),
            k: None,
            clean,
            reference,
        }
    }

    /// The level as `(value, lower bound)`: the Kaplan-Meier ratio, or, where the
    /// saturated-from-start median lies beyond the cap, the longest time watched over the
    /// first cover time, which the level exceeds.
    fn point(&self) -> Option<(f64, bool)> {
        let l = self.level.as_ref()?;
        match l.value {
            Some(v) => Some((v, false)),
            None => {
                let first = self.first.as_ref()?.value?;
                let watched = censored_at(&self.reference.observed(1))?;
                Some((watched / first, true))
            }
        }
    }

    /// The level's 95 % interval ends: a median beyond the watch has an infinite upper
    /// end, and, not reached at all, a lower end at the bound of [`Self::point`].
    fn interval(&self) -> Option<[f64; 2]> {
        let l = self.level.as_ref()?;
        let (v, bound) = self.point()?;
        Some(if bound {
            [v.min(l.ci95[0]), f64::INFINITY]
        } else {
            l.ci95
        })
    }

    /// The level as a table's estimate, its method saying whether it is a lower bound and
    /// whether its interval is open.
    fn level_estimate(&self, b: &Budget) -> Option<Estimate> {
        let n_ref = self.reference.trials.len();
        self.point().map(|(v, bound)| {
            // An open upper end is shown as the largest finite resampled level (or the
            // bound), as the censored medians elsewhere; the method says so.
            let mut ci = self.interval().unwrap_or([v, v]);
            let open = !ci[1].is_finite();
            if open {
                ci[1] = self.level.as_ref().map_or(v, |l| l.largest_finite).max(v);
            }
            if !ci[0].is_finite() {
                ci[0] = v;
            }
            Estimate {
                value: v,
                ci95: ci,
                n: n_ref,
                unit: "x".to_string(),
                method: format!(
                    "{}{}",
                    if bound {
                        format!(
                            "a lower bound: more than half the trials from the saturated start \
                             ran to the cap ({} s) without finishing; the longest watched over \
                             the median first cover time",
                            b.ref_max_time
                        )
                    } else {
                        self.level
                            .as_ref()
                            .map_or(String::new(), |l| l.method.clone())
                    },
                    if open {
                        "; the interval's upper end is open and shown at the largest finite \
                         resampled level or the bound"
                    } else {
                        ""
                    }
                ),
            }
        })
    }

    fn rows(&self, b: &Budget) -> Vec<Row> {
        let s = self.slip;
        let n_ref = self.reference.trials.len();
        let n_clean = self.clean.trials.len();
        let censored = self.reference.not_completed(1);
        let level = self.level_estimate(b);
        let stuck = self.clean.trials_with_stuck() + self.reference.trials_with_stuck();
        let onset_bound = match self.peaked {
            Some(true) => "",
            _ => ", a lower bound: not every trial peaked",
        };
        vec![
            Row {
                quantity: format!(
                    "track slip {s}: random-walk level / first cover time (saturated from the \
                     start over a clean terrain, Kaplan-Meier medians)"
                ),
                paper: format!("~{PAPER_GROWTH}x at the paper's heading noise (not given)"),
                paper_value: None,
                measured: level,
            },
            Row {
                quantity: format!(
                    "track slip {s}: trials from the saturated start censored (not covered in \
                     {} s)",
                    b.ref_max_time
                ),
                paper: "-".into(),
                paper_value: None,
                measured: bootstrap::proportion(censored, n_ref),
            },
            Row {
                quantity: format!(
                    "track slip {s}: settled level / first from a clean terrain (later half of \
                     the coverages, trials with {SETTLED_COVERAGES} or more)"
                ),
                paper: format!("~{PAPER_GROWTH}x"),
                paper_value: None,
                measured: self.settled.clone(),
            },
            Row {
                quantity: format!(
                    "track slip {s}: clean-terrain trials with fewer than {SETTLED_COVERAGES} \
                     coverages in {} s",
                    b.max_time
                ),
                paper: "-".into(),
                paper_value: None,
                measured: bootstrap::proportion(self.unsettled, n_clean),
            },
            Row {
                quantity: format!("track slip {s}: first cover time (median)"),
                paper: NOT_COMPARABLE.into(),
                paper_value: None,
                measured: self.first.as_ref().and_then(|m| m.estimate("s")),
            },
            Row {
                quantity: format!(
                    "track slip {s}: saturation index (the clean terrain's mean curve peaks, or \
                     reaches 90 % of its settled level){onset_bound}"
                ),
                paper: "the peak (modified node counting's comes there too)".into(),
                paper_value: None,
                measured: self.onset.clone(),
            },
            Row {
                quantity: format!("track slip {s}: calibrate's k for that index"),
                paper: format!("{PAPER_K} (chosen by hand)"),
                paper_value: Some(PAPER_K),
                measured: self.k.clone(),
            },
            Row {
                quantity: format!("track slip {s}: trials with a stuck robot, both parts"),
                paper: "none".into(),
                paper_value: Some(0.0),
                measured: bootstrap::proportion(stuck, n_clean + n_ref),
            },
        ]
    }
}

/// The time a censored trial of `obs` was watched, the longest if several: what a median
/// beyond the watch exceeds. `None` if every trial finished.
fn censored_at(obs: &[Observed]) -> Option<f64> {
    obs.iter()
        .filter(|o| !o.finished)
        .map(|o| o.time)
        .reduce(f64::max)
}

/// Calibrate's k for the saturation index `e` on the measured `curve`, its interval from
/// the index's; a lower bound (said in the method) when the trials did not peak.
fn k_of(curve: &[(u32, f64)], e: &Estimate, peaked: Option<bool>) -> Option<Estimate> {
    let inv = |y: f64| calibration::invert(curve, y);
    let k = inv(e.value)?;
    let [lo, hi] = [inv(e.ci95[0]), inv(e.ci95[1])];
    Some(Estimate {
        value: k,
        ci95: [lo.unwrap_or(k), hi.unwrap_or(k)],
        n: e.n,
        unit: "k".to_string(),
        method: format!(
            "calibrate's g(k) inverted by linear interpolation between the measured k \
             (antcov calibrate's rule); the interval is that of the index mapped through it{}{}",
            if lo.is_none() || hi.is_none() {
                " (an end beyond the measured curve is shown at the value)"
            } else {
                ""
            },
            if peaked == Some(true) {
                ""
            } else {
                "; a lower bound: the trials did not all peak, so the index is one"
            }
        ),
    })
}

/// Where `points` (`(slip, level)` in increasing slip) first cross `target` from above:
/// linear interpolation of the level's logarithm in the slip between the first
/// neighbouring pair with `level[i] >= target >= level[i + 1]`. Returns the slip and `i`.
/// An infinite level (an interval's open end) puts the crossing at the next slip.
pub fn crossing(points: &[(f64, f64)], target: f64) -> Option<(f64, usize)> {
    points.windows(2).enumerate().find_map(|(i, w)| {
        let ((s0, l0), (s1, l1)) = (w[0], w[1]);
        if !(l0 >= target && target >= l1) {
            return None;
        }
        if l0.is_infinite() {
            return Some((s1, i));
        }
        if l0 == l1 {
            return Some((s0, i));
        }
        let f = (target.ln() - l0.ln()) / (l1.ln() - l0.ln());
        Some((s0 + f * (s1 - s0), i))
    })
}

/// The slip at which the model gives the paper's 40×, and calibrate's k there.
struct AtPaper {
    /// The interpolated slip with the slips where the CI ends cross 40×.
    slip: Option<Estimate>,
    /// The two bracketing slips.
    bracket: Option<(f64, f64)>,
    /// Whether the lower slip's level is only a lower bound (then the crossing is at that
    /// slip or above).
    bound: bool,
    /// Calibrate's k at the slip, linear between the bracketing slips' k.
    k: Option<f64>,
}

impl AtPaper {
    fn of(levels: &[Level]) -> Self {
        let pts: Vec<(f64, f64)> = levels
            .iter()
            .filter_map(|l| l.point().map(|p| (l.slip, p.0)))
            .collect();
        let ends = |i: usize| -> Vec<(f64, f64)> {
            levels
                .iter()
                .filter_map(|l| l.interval().map(|c| (l.slip, c[i])))
                .collect()
        };
        let Some((s, i)) = crossing(&pts, PAPER_GROWTH) else {
            return Self {
                slip: None,
                bracket: None,
                bound: false,
                k: None,
            };
        };
        // Map the pair back to the levels (rows without a level were skipped).
        let with: Vec<&Level> = levels.iter().filter(|l| l.point().is_some()).collect();
        let (a, b) = (with[i], with[i + 1]);
        let first = levels.first().map_or(s, |l| l.slip);
        let last = levels.last().map_or(s, |l| l.slip);
        let lo = crossing(&ends(0), PAPER_GROWTH).map_or(first, |c| c.0);
        let hi = crossing(&ends(1), PAPER_GROWTH).map_or(last, |c| c.0);
        let bound = a.point().is_some_and(|p| p.1);
        let k = match (&a.k, &b.k) {
            (Some(ka), Some(kb)) => {
                Some(ka.value + (s - a.slip) / (b.slip - a.slip) * (kb.value - ka.value))
            }
            _ => None,
        };
        let n = a.reference.trials.len() + b.reference.trials.len();
        Self {
            slip: Some(Estimate {
                value: s,
                ci95: [lo.min(s), hi.max(s)],
                n,
                unit: "track slip".to_string(),
                method: format!(
                    "linear interpolation of log(level) in the slip between the bracketing \
                     slips {} and {}; the interval: where the levels' 95 % CI ends cross \
                     {PAPER_GROWTH}x (an end at the sweep's edge: the band reaches beyond it){}",
                    a.slip,
                    b.slip,
                    if bound {
                        "; the lower slip's level is a lower bound, so the crossing lies at \
                         this slip or above"
                    } else {
                        ""
                    }
                ),
            }),
            bracket: Some((a.slip, b.slip)),
            bound,
            k,
        }
    }

    /// Whether one slip gives both 40× and k within [`K_TOLERANCE`] of 170.
    fn both(&self) -> Option<bool> {
        let k = self.k?;
        Some((PAPER_K / K_TOLERANCE..=PAPER_K * K_TOLERANCE).contains(&k))
    }

    fn rows(&self, levels: &[Level]) -> Vec<Row> {
        let n: usize = levels.iter().map(|l| l.clean.trials.len()).sum();
        vec![
            Row {
                quantity: format!(
                    "track slip at which the level is {PAPER_GROWTH}x (interpolated between \
                     the bracketing slips)"
                ),
                paper: "not given (the paper gives no slip)".into(),
                paper_value: None,
                measured: self.slip.clone(),
            },
            Row {
                quantity: "calibrate's k at that slip (linear between the bracketing slips' k)"
                    .into(),
                paper: format!("{PAPER_K} (chosen by hand)"),
                paper_value: Some(PAPER_K),
                measured: self.k.map(|k| Estimate {
                    value: k,
                    ci95: [k, k],
                    n,
                    unit: "k".to_string(),
                    method: "linear interpolation of the bracketing slips' k (their intervals \
                             are in their rows)"
                        .to_string(),
                }),
            },
            Row {
                quantity: "trials with a stuck robot, every slip and part".into(),
                paper: "none".into(),
                paper_value: Some(0.0),
                measured: bootstrap::proportion(
                    levels
                        .iter()
                        .map(|l| l.clean.trials_with_stuck() + l.reference.trials_with_stuck())
                        .sum(),
                    levels
                        .iter()
                        .map(|l| l.clean.trials.len() + l.reference.trials.len())
                        .sum(),
                ),
            },
        ]
    }
}

/// The sweep's findings: it brackets 40×, and the level rises as the slip falls.
fn checks(levels: &[Level]) -> Vec<Check> {
    let (Some(low), Some(high)) = (levels.first(), levels.last()) else {
        return Vec::new();
    };
    let ends = low.interval().zip(high.interval());
    let points = low.point().zip(high.point());
    let n = low.reference.trials.len().min(high.reference.trials.len());
    let undecided = Verdict::NotDecided {
        reason: Reason::TooFewTrials { n, needed: None },
    };
    let describe = |l: &Level| {
        l.point().map_or("not measured".to_string(), |(v, bound)| {
            let ci = l.interval().unwrap_or([v, v]);
            format!(
                "{}{}x [{}, {}]",
                if bound { "above " } else { "" },
                fmt_num(v),
                fmt_num(ci[0]),
                fmt_num(ci[1])
            )
        })
    };
    let detail = |_: &([f64; 2], [f64; 2])| {
        format!(
            "track slip {}: {}; track slip {}: {}",
            low.slip,
            describe(low),
            high.slip,
            describe(high)
        )
    };
    vec![
        Check::decided(
            &format!(
                "finding: the sweep brackets the paper's {PAPER_GROWTH}x: the level's 95 % CI \
                 lies above it at the smallest slip and below it at the largest"
            ),
            ends,
            |&(lo, hi)| {
                if lo[0] > PAPER_GROWTH && hi[1] < PAPER_GROWTH {
                    Verdict::Pass
                } else if points
                    .is_some_and(|(a, b)| (a.0 < PAPER_GROWTH && !a.1) || b.0 > PAPER_GROWTH)
                {
                    Verdict::Fail
                } else {
                    undecided.clone()
                }
            },
            detail,
        ),
        Check::decided(
            "finding: the level rises as the slip falls: the 95 % CI at the smallest slip lies \
             wholly above the one at the largest",
            ends,
            |&(lo, hi)| {
                if lo[0] > hi[1] {
                    Verdict::Pass
                } else if points.is_some_and(|(a, b)| a.0 <= b.0 && !a.1) {
                    Verdict::Fail
                } else {
                    undecided.clone()
                }
            },
            detail,
        ),
    ]
}

/// The level and the clean terrain's settled level against the slip.
fn series(levels: &[Level]) -> Vec<Series> {
    let level = levels
        .iter()
        .map(|l| {
            let (mean, ci95) = l.point().map_or((f64::NAN, [f64::NAN; 2]), |p| {
                (p.0, l.interval().unwrap_or([p.0, p.0]))
            });
            // The level rests on every trial, the censored ones too.
            Point {
                x: l.slip,
                mean,
                ci95,
                n: l.reference.trials.len(),
                not_completed: l.reference.not_completed(1),
            }
        })
        .collect();
    let settled = levels
        .iter()
        .map(|l| {
            let (mean, ci95) = l
                .settled
                .as_ref()
                .map_or((f64::NAN, [f64::NAN; 2]), |e| (e.value, e.ci95));
            Point {
                x: l.slip,
                mean,
                ci95,
                n: l.clean.trials.len() - l.unsettled,
                not_completed: l.unsettled,
            }
        })
        .collect();
    vec![
        Series {
            name: "random-walk level / first (saturated from the start)".to_string(),
            points: level,
        },
        Series {
            name: "settled level / first (clean terrain, later half)".to_string(),
            points: settled,
        },
    ]
}

/// The levels against the slip on a log scale, with the paper's 40×, the slip that gives
/// it and the default slip.
fn figure(name: &str, ctx: &Context, at: &AtPaper) -> Figure {
    let mut figure = Figure::bands(
        name,
        format!(
            "Cover time on a terrain saturated from the start over the first cover time \
             (Kaplan-Meier medians; a level whose median was not reached is drawn at its lower \
             bound) and the clean terrain's later-half level over its first, against \
             robot.track_slip on the {}, shaded 95 % CI, log scale; dashed: the paper's \
             {PAPER_GROWTH}x, the slip that gives it (interpolated) and the default slip.",
            terrain::described(ctx)
        ),
        "robot.track_slip",
        "cover time / first cover time",
    );
    figure.log_y = true;
    figure.legend = Corner::UpperRight;
    figure.references = vec![
        Reference::horizontal(PAPER_GROWTH, "paper: 40x"),
        Reference::vertical(crate::robot::DEFAULT_TRACK_SLIP, "default track slip"),
    ];
    if let Some(s) = &at.slip {
        figure
            .references
            .push(Reference::vertical(s.value, "40x reached (interpolated)"));
    }
    figure
}

fn parameters(ctx: &Context, b: &Budget, curve: &[(u32, f64)]) -> Vec<Parameter> {
    vec![
        Parameter::new(
            "world",
            terrain::world_name(ctx),
            "paper VII: an obstacle-free 10 x 10 m terrain (the arena in --quick)",
        ),
        Parameter::new(
            SLIP_KEY,
            b.slips
                .iter()
                .map(|s| s.to_string())
                .collect::<Vec<_>>()
                .join(", "),
            "swept (it overrides a --set of the same key); the default is left at 0.03",
        ),
        Parameter::new(
            "max_time",
            format!(
                "{} s per clean-terrain trial, {} s per trial from the saturated start",
                b.max_time, b.ref_max_time
            ),
            "the simulated-time budget that fits the CPU budget; a trial that does not \
             finish is censored",
        ),
        Parameter::new(
            "stall_time",
            format!("{} s", b.stall_time),
            "as saturation: no new patch for this long ends a trial",
        ),
        Parameter::new(
            "k curve",
            curve
                .iter()
                .map(|(k, g)| format!("{k}: {}", fmt_num(*g)))
                .collect::<Vec<_>>()
                .join(", "),
            &format!(
                "calibrate's g(k) on the 15 x 15 grid, {} trials per k, measured once up to the \
                 largest saturation index of the sweep",
                b.grid_trials
            ),
        ),
    ]
}

fn notes(at: &AtPaper, b: &Budget) -> Vec<String> {
    let mut notes = vec![
        "These checks are findings about the model, not the paper's claims: the paper reports \
         one level (40x) at a heading noise it does not give, and no sweep. The defaults are \
         not changed to the slip found here."
            .to_string(),
        format!(
            "The level is the cover time of a terrain saturated from the start over the first \
             cover time of a clean one (Kaplan-Meier medians, trials that do not finish within \
             their cap counted as taking longer): the paper's own check of the random-walk \
             level (VII), which saturation shows the later coverages settle at. A clean \
             terrain's later-half level is reported too, but within {} s a trial at a small \
             slip completes too few coverages to settle (its level then mixes coverages \
             before the peak), so the sweep locates 40x on the saturated start.",
            b.max_time
        ),
    ];
    if let (Some(s), Some((below, above))) = (&at.slip, at.bracket) {
        let answer = match at.both() {
            Some(true) => "yes: the k there is within a factor of 1.5 of 170".to_string(),
            Some(false) => format!(
                "no: the k there is {:.0}, outside a factor of {K_TOLERANCE} of 170",
                at.k.unwrap_or(f64::NAN)
            ),
            None => "not known: a bracketing slip has no k".to_string(),
        };
        notes.push(format!(
            "The model gives the paper's 40x at track slip {} (between {} and {}, the \
             interval [{}, {}]){}. One slip for both 40x and k ≈ 170: {answer}.",
            fmt_num(s.value),
            below,
            above,
            fmt_num(s.ci95[0]),
            fmt_num(s.ci95[1]),
            if at.bound { ", at least" } else { "" }
        ));
    } else {
        notes.push(
            "The sweep did not bracket 40x: no pair of neighbouring slips has levels on either \
             side of it (a level that is only a lower bound below 40x, its median beyond the \
             cap, says nothing about which side it lies on: a longer cap would)."
                .to_string(),
        );
    }
    notes
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiments::physics_part::PhysicsTrial;
    use crate::experiments::terrain::tests::{part, trial};

    /// A trial with `cover_times`, ending `tail` seconds after its last coverage.
    fn timed(cover_times: &[f64], tail: f64) -> PhysicsTrial {
        let mut t = trial(&[], &[], cover_times.iter().sum::<f64>() + tail);
        t.cover_times = cover_times.to_vec();
        t
    }

    /// A slip whose six clean trials take 1000 s for the first coverage, and whose six
    /// trials from the saturated start take about `level` times that (or run to `cap`
    /// unfinished, where `level` is infinite).
    fn level(slip: f64, level: f64, cap: f64) -> Level {
        let clean = part(
            "clean",
            (0..6)
                .map(|i| timed(&[950.0 + 20.0 * i as f64, 1500.0, 1800.0, 1700.0], 10.0))
                .collect(),
        );
        let reference = part(
            "saturated",
            (0..6)
                .map(|i| {
                    let t = level * (900.0 + 40.0 * i as f64);
                    if t < cap {
                        timed(&[t], 0.0)
                    } else {
                        timed(&[], cap)
                    }
                })
                .collect(),
        );
        Level::of(slip, clean, reference, 1)
    }

    #[test]
    fn a_sweep_across_40x_is_bracketed_rises_and_is_interpolated_between_its_rows() {
        let levels = [
            level(0.01, 80.0, 1e6),
            level(0.02, 20.0, 1e6),
            level(0.03, 5.0, 1e6),
        ];
        let at = AtPaper::of(&levels);
        let s = at.slip.as_ref().unwrap();
        assert_eq!(at.bracket, Some((0.01, 0.02)));
        assert!(0.01 < s.value && s.value < 0.02, "{s:?}");
        assert!(s.ci95[0] <= s.value && s.value <= s.ci95[1], "{s:?}");
        let c = checks(&levels);
        assert_eq!(c[0].passed(), Some(true), "{c:?}");
        assert_eq!(c[1].passed(), Some(true), "{c:?}");
        // The median first cover time is 990 s (the lower median of six), so the level
        // at slip 0.01 is about 80 x 980 / 990.
        let (v, bound) = levels[0].point().unwrap();
        assert!(!bound && (v - 80.0 * 980.0 / 990.0).abs() < 1e-9, "{v}");
    }

    #[test]
    fn a_sweep_below_40x_fails_to_bracket_and_a_flat_one_does_not_rise() {
        let flat = [level(0.01, 5.0, 1e6), level(0.03, 5.0, 1e6)];
        let c = checks(&flat);
        assert_eq!(c[0].passed(), Some(false), "{c:?}");
        assert_eq!(c[1].passed(), Some(false), "{c:?}");
        assert!(AtPaper::of(&flat).slip.is_none());
    }

    #[test]
    fn a_median_beyond_the_cap_is_a_lower_bound() {
        // Every trial from the saturated start runs to the cap: the level exceeds the
        // cap over the median first cover time, and brackets 40x when that is above it.
        let levels = [level(0.01, f64::INFINITY, 60_000.0), level(0.03, 5.0, 1e6)];
        let (v, bound) = levels[0].point().unwrap();
        assert!(bound && (v - 60_000.0 / 990.0).abs() < 1e-9, "{v}");
        assert_eq!(levels[0].interval().map(|c| c[1]), Some(f64::INFINITY));
        let at = AtPaper::of(&levels);
        assert!(at.bound, "the crossing is then a lower bound");
        assert_eq!(checks(&levels)[0].passed(), Some(true));
        let rows = levels[0].rows(&Budget::of(&Context::new(
            1,
            &std::sync::atomic::AtomicBool::new(false),
        )));
        let e = rows[0].measured.as_ref().unwrap();
        assert!(e.ci95.iter().all(|v| v.is_finite()), "{e:?}");
        assert!(e.method.starts_with("a lower bound"), "{}", e.method);
        // A bound below 40x decides nothing about the bracket.
        let short = [level(0.01, f64::INFINITY, 20_000.0), level(0.03, 5.0, 1e6)];
        assert_eq!(checks(&short)[0].passed(), None);
    }

    #[test]
    fn the_crossing_is_between_the_bracketing_slips_on_a_log_scale() {
        let pts = [(0.01, 80.0), (0.02, 20.0), (0.03, 5.0)];
        let (s, i) = crossing(&pts, 40.0).unwrap();
        // log 40 lies half-way between log 80 and log 20.
        assert_eq!(i, 0);
        assert!((s - 0.015).abs() < 1e-12, "{s}");
        let (s, i) = crossing(&pts, 10.0).unwrap();
        assert_eq!(i, 1);
        assert!((s - 0.025).abs() < 1e-12, "{s}");
        assert!(crossing(&pts, 100.0).is_none());
        assert!(crossing(&pts, 2.0).is_none());
        // An open upper end puts the crossing at the next slip.
        assert_eq!(
            crossing(&[(0.01, f64::INFINITY), (0.02, 20.0)], 40.0),
            Some((0.02, 0))
        );
    }
}
