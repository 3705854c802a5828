//! What the paper's arena experiments (VI-A, VI-B) share: the bundled 2 x 2.5 m arena, a
//! variant of it (another controller, a fault schedule), a regular run beside it from the
//! same seeds, and the rows and figure that compare the two first coverages.

use crate::world::{World, WorldSpec};

use super::bootstrap::{self, CensoredMedian, MEDIAN_MIN_TRIALS};
use super::physics_part::{PhysicsPart, PhysicsSetup, Sampling};
use super::report::{
    Check, Corner, Figure, Reason, Reference, Report, Row, Verdict, above, equivalence, fmt_ci,
    fmt_num,
};
use super::{Context, ExperimentError, Spec};

/// The bundled world of the paper's arena.
pub const WORLD: &str = "arena-2x2.5";

/// The paper's regular first cover time, seconds (VI-A): the reference of every
/// error-condition experiment.
pub const PAPER_REGULAR: f64 = 320.0;

/// Simulated time cap per trial, seconds: over 20 times the paper's slowest first
/// coverage (573 s with the faint pen).
pub const MAX_TIME: f64 = 12_000.0;

/// Covered-fraction samples every second for the first 900 s (Fig. 7's range and more).
pub const SAMPLING: Sampling = Sampling {
    every: 1.0,
    until: 900.0,
};

/// The calibration band around the paper's first cover time of `regular` (within ±25 %).
pub const CALIBRATION_BAND: f64 = 0.25;

/// How far a measured mean may lie from the paper's number for the same run and still
/// match it: ±25 %, the band the default robot is calibrated to on the regular 320 s
/// ([`CALIBRATION_BAND`]). The paper's times are single runs of one physical
/// robot and ours are means of a model calibrated only to that band, so no closer match
/// can be claimed; a mean outside it is a different magnitude. Fixed before the checks
/// were first run.
pub const MAGNITUDE_TOLERANCE: f64 = CALIBRATION_BAND;

/// The check that the median `m` (of a cover time, or a ratio of two) is the paper's
/// `paper` (in `unit`) within [`MAGNITUDE_TOLERANCE`]: an equivalence test, passed when
/// the median's 95 % CI lies inside the band, failed when it lies outside, else not
/// decided. `what` names the quantity.
pub fn magnitude_check(what: &str, paper: f64, unit: &str, m: Option<&CensoredMedian>) -> Check {
    let (lo, hi) = (
        paper * (1.0 - MAGNITUDE_TOLERANCE),
        paper * (1.0 + MAGNITUDE_TOLERANCE),
    );
    band_check(
        &format!(
            "{what}: the paper's {paper}{unit}, median's 95 % CI within ±{:.0} %",
            100.0 * MAGNITUDE_TOLERANCE
        ),
        m,
        [lo, hi],
        unit,
    )
}

/// The check that the median `m`'s 95 % CI lies inside `band` (in `unit`): pass inside,
/// fail wholly outside, else not decided (too few trials, or too many unfinished for the
/// interval to end).
pub fn band_check(claim: &str, m: Option<&CensoredMedian>, band: [f64; 2], unit: &str) -> Check {
    let [lo, hi] = band;
    let Some(m) = m else {
        return Check::not_decided(claim, Reason::NotMeasured, "not measured".into());
    };
    let detail = format!(
        "{}, band [{}, {}]{unit}",
        describe_median(m, unit),
        fmt_num(lo),
        fmt_num(hi)
    );
    if m.n < MEDIAN_MIN_TRIALS {
        let reason = Reason::TooFewTrials {
            n: m.n,
            needed: Some(MEDIAN_MIN_TRIALS),
        };
        return Check::not_decided(claim, reason, detail);
    }
    let verdict = match (m.value, equivalence(m.ci95, lo, hi, m.n)) {
        (_, Verdict::Fail) => Verdict::Fail,
        (Some(_), Verdict::Pass) => Verdict::Pass,
        _ if !m.ci95[1].is_finite() || m.value.is_none() => Verdict::NotDecided {
            reason: Reason::Unfinished {
                unfinished: m.unfinished,
                n: m.n,
            },
        },
        (_, v) => v,
    };
    Check {
        claim: claim.to_string(),
        verdict,
        detail,
    }
}

/// The check `claim` that the median ratio `m` is above `threshold`: passed when its
/// 95 % CI lies above it, failed when the CI lies wholly at or below it, else not decided
/// (too few trials, or too many unfinished for the CI to end); not decided below
/// [`MEDIAN_MIN_TRIALS`] trials or if it was not measured.
pub fn above_check(
    claim: &str,
    m: Option<&CensoredMedian>,
    threshold: f64,
    detail: impl FnOnce(&str) -> String,
) -> Check {
    let Some(m) = m else {
        return Check::not_decided(claim, Reason::NotMeasured, "not measured".into());
    };
    let shown = detail(&describe_median(m, "x"));
    let verdict = if m.n < MEDIAN_MIN_TRIALS {
        Verdict::NotDecided {
            reason: Reason::TooFewTrials {
                n: m.n,
                needed: Some(MEDIAN_MIN_TRIALS),
            },
        }
    } else {
        match above(m.ci95, threshold, m.n) {
            // A CI without a top: too many trials unfinished for it to end.
            Verdict::NotDecided { .. } if !m.ci95[1].is_finite() => Verdict::NotDecided {
                reason: Reason::Unfinished {
                    unfinished: m.unfinished,
                    n: m.n,
                },
            },
            v => v,
        }
    };
    Check {
        claim: claim.to_string(),
        verdict,
        detail: shown,
    }
}

/// `median 330 [300, 360] s (5 of 6 finished)`, an end beyond the watch as `>`.
pub fn describe_median(m: &CensoredMedian, unit: &str) -> String {
    let end = |v: f64| {
        if v.is_finite() {
            fmt_num(v)
        } else {
            "beyond the watch".to_string()
        }
    };
    let value = m.value.map_or("beyond the watch".to_string(), |v| {
        format!("{}{unit}", fmt_num(v))
    });
    format!(
        "median {value} [{}, {}]{unit} ({} of {} trials unfinished)",
        end(m.ci95[0]),
        end(m.ci95[1]),
        m.unfinished,
        m.n
    )
}

/// Trials per part (regular and variant): physics trials in the arena take a fraction
/// of a second each in a release build.
pub const TRIALS: u64 = 100;

/// Trials per part in `--quick`.
pub const QUICK_TRIALS: u64 = 4;

/// The arena (with the `--set` settings) with `change` applied to its spec.
pub fn world(ctx: &Context, change: impl FnOnce(&mut WorldSpec)) -> Result<World, ExperimentError> {
    let base = ctx.world(WORLD)?;
    let mut spec = base.spec().clone();
    change(&mut spec);
    Ok(World::from_spec(spec, &format!("{WORLD} (modified)"))?)
}

/// A regular run and a variant, first coverage, the same trial seeds.
pub struct Comparison {
    /// The unchanged arena.
    pub regular: PhysicsPart,
    /// The arena with the variant's change.
    pub variant: PhysicsPart,
}

impl Comparison {
    /// Runs both parts for `coverages` coverages or `max_time` seconds (`trials` each
    /// unless `--trials`).
    pub fn run(
        ctx: &Context,
        variant_label: &str,
        change: impl FnOnce(&mut WorldSpec),
        coverages: usize,
        max_time: f64,
    ) -> Result<Self, ExperimentError> {
        let trials = ctx.trials_or(TRIALS, QUICK_TRIALS);
        let setup = |world| PhysicsSetup {
            world,
            coverages,
            max_time,
            sample: Some(SAMPLING),
            stop_when: None,
        };
        let regular = PhysicsPart::run(ctx, "regular", &setup(ctx.world(WORLD)?), trials)?;
        let variant = PhysicsPart::run(ctx, variant_label, &setup(world(ctx, change)?), trials)?;
        Ok(Self { regular, variant })
    }

    /// Trials planned per part.
    pub fn trials(&self) -> u64 {
        self.regular.planned
    }

    /// The variant's median first cover time over the regular one's, trials that did not
    /// finish counted (independent samples: the same seeds drive different runs once the
    /// variant changes anything).
    pub fn slowdown(&self, seed: u64) -> Option<CensoredMedian> {
        bootstrap::median_ratio(
            &self.variant.observed(1),
            &self.regular.observed(1),
            false,
            &mut bootstrap::rng(seed, 20),
        )
    }

    /// The median first cover time of `part` (one of the two), trials that did not finish
    /// counted.
    pub fn first_cover(part: &PhysicsPart, seed: u64) -> Option<CensoredMedian> {
        bootstrap::censored_median(&part.observed(1), &mut bootstrap::rng(seed, 21))
    }

    /// Rows: the variant's and the regular first cover times and their ratio, each beside
    /// the paper's number, and the variant's trials that hit the cap `max_time`.
    pub fn rows(&self, seed: u64, paper_variant: f64, max_time: f64) -> Vec<Row> {
        vec![
            Row {
                quantity: format!("first cover time, {}", self.variant.label),
                paper: format!("{paper_variant} s"),
                paper_value: Some(paper_variant),
                measured: Self::first_cover(&self.variant, seed).and_then(|m| m.estimate("s")),
            },
            Row {
                quantity: "first cover time, regular".into(),
                paper: format!("{PAPER_REGULAR} s"),
                paper_value: Some(PAPER_REGULAR),
                measured: Self::first_cover(&self.regular, seed).and_then(|m| m.estimate("s")),
            },
            Row {
                quantity: format!("{} / regular", self.variant.label),
                paper: format!("{:.2}x", paper_variant / PAPER_REGULAR),
                paper_value: Some(paper_variant / PAPER_REGULAR),
                measured: self.slowdown(seed).and_then(|m| m.estimate("x")),
            },
            Row {
                quantity: format!(
                    "trials not completing coverage 1 in {max_time} s, {}",
                    self.variant.label
                ),
                paper: "none".into(),
                paper_value: Some(0.0),
                measured: bootstrap::proportion(
                    self.variant.not_completed(1),
                    self.variant.trials.len(),
                ),
            },
        ]
    }

    /// A report of experiment `spec` with both covered-fraction curves drawn (legend lower
    /// right, a dashed line at each of `references`), the run's settings and what an
    /// interruption left out. `what` says what the variant is, for the caption.
    pub fn report(
        &self,
        spec: &Spec,
        ctx: &Context,
        title: &str,
        what: &str,
        references: Vec<Reference>,
    ) -> Report {
        let slowdown = self.slowdown(ctx.seed).and_then(|m| m.estimate("x"));
        let mut figure = Figure::bands(
            spec.name,
            format!(
                "Covered fraction of the 2 x 2.5 m arena during the first coverage vs time, \
                 regular and {what}, mean over {} trials each with shaded 95 % CI bands; \
                 dashed: the paper's times.{}",
                self.trials(),
                slowdown
                    .as_ref()
                    .map(|r| format!(
                        " The {} runs take {}x as long (median).",
                        self.variant.label,
                        fmt_ci(r)
                    ))
                    .unwrap_or_default()
            ),
            "time (s)",
            "covered (%)",
        );
        figure.references = references;
        figure.legend = Corner::LowerRight;
        let mut r = Report::new(spec, title.to_string(), ctx.settings(self.trials()), figure);
        r.series = vec![
            self.regular.fraction_series(),
            self.variant.fraction_series(),
        ];
        r.set_missing(self.missing());
        r
    }

    /// The magnitude checks of the variant's first cover time against the paper's
    /// `paper_variant` seconds, and of its ratio to the regular one against the paper's
    /// ratio to 320 s.
    pub fn magnitude_checks(&self, seed: u64, paper_variant: f64) -> Vec<Check> {
        vec![
            magnitude_check(
                &format!("first cover time, {}", self.variant.label),
                paper_variant,
                " s",
                Self::first_cover(&self.variant, seed).as_ref(),
            ),
            magnitude_check(
                &format!("{} / regular", self.variant.label),
                (paper_variant / PAPER_REGULAR * 100.0).round() / 100.0,
                "x",
                self.slowdown(seed).as_ref(),
            ),
        ]
    }

    /// The check that every variant trial completed its first coverage.
    pub fn completes(&self, claim: &str) -> Check {
        let n = self.variant.trials.len();
        Check::on(
            claim,
            (n > 0).then(|| self.variant.not_completed(1)),
            |&k| k == 0,
            |k| format!("{k} of {n} did not"),
        )
    }

    /// What an interrupted run did not measure.
    pub fn missing(&self) -> Vec<String> {
        [self.regular.missing(), self.variant.missing()]
            .into_iter()
            .flatten()
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ant_core::stats::Observed;

    fn times(v: &[f64], unfinished: usize, cap: f64) -> Vec<Observed> {
        let mut o: Vec<Observed> = v
            .iter()
            .map(|&time| Observed {
                time,
                finished: true,
            })
            .collect();
        o.extend((0..unfinished).map(|_| Observed {
            time: cap,
            finished: false,
        }));
        o
    }

    fn median(o: &[Observed]) -> CensoredMedian {
        bootstrap::censored_median(o, &mut bootstrap::rng(1, 0)).unwrap()
    }

    #[test]
    fn magnitude_checks_pass_inside_the_band_fail_outside_and_say_why_not_otherwise() {
        // 320 s ± 25 %: [240, 400] s.
        let tight: Vec<f64> = (0..40).map(|i| 310.0 + f64::from(i % 5)).collect();
        let c = magnitude_check("t", 320.0, " s", Some(&median(&times(&tight, 0, 1e4))));
        assert_eq!(c.verdict, Verdict::Pass, "{c:?}");
        let slow: Vec<f64> = tight.iter().map(|t| t + 200.0).collect();
        let c = magnitude_check("t", 320.0, " s", Some(&median(&times(&slow, 0, 1e4))));
        assert_eq!(c.verdict, Verdict::Fail, "{c:?}");
        // Ten fast trials and thirty that never finished: the mean of the finished ones
        // would pass; the median and its whole interval lie beyond the cap, and it fails.
        let c = magnitude_check(
            "t",
            320.0,
            " s",
            Some(&median(&times(&tight[..10], 30, 1e4))),
        );
        assert_eq!(c.verdict, Verdict::Fail, "{c:?}");
        assert!(
            c.detail.contains("30 of 40 trials unfinished"),
            "{}",
            c.detail
        );
        // Just over half unfinished: the median is beyond the cap, but resamples with
        // fewer unfinished reach into the band, so the check waits for more trials.
        let c = magnitude_check("t", 320.0, " s", Some(&median(&times(&tight, 41, 1e4))));
        assert_eq!(
            c.reason(),
            Some(&Reason::Unfinished {
                unfinished: 41,
                n: 81
            }),
            "{c:?}"
        );
        // A third unfinished (20 of 60): well below half, so every resample keeps its
        // median among the finished trials, and it passes.
        let c = magnitude_check("t", 320.0, " s", Some(&median(&times(&tight, 20, 1e4))));
        assert_eq!(c.verdict, Verdict::Pass, "{c:?}");
        // Just under half unfinished: resamples often lose the median, so the interval
        // runs past the cap and the check waits for more trials.
        let c = magnitude_check("t", 320.0, " s", Some(&median(&times(&tight[..8], 7, 1e4))));
        assert_eq!(
            c.verdict,
            Verdict::NotDecided {
                reason: Reason::Unfinished {
                    unfinished: 7,
                    n: 15
                }
            },
            "{c:?}"
        );
        // Four trials are too few for any 95 % interval of a median.
        let c = magnitude_check("t", 320.0, " s", Some(&median(&times(&tight[..4], 0, 1e4))));
        assert_eq!(
            c.reason(),
            Some(&Reason::TooFewTrials {
                n: 4,
                needed: Some(MEDIAN_MIN_TRIALS)
            })
        );
        let c = magnitude_check("t", 320.0, " s", None);
        assert_eq!(c.reason(), Some(&Reason::NotMeasured));
    }

    #[test]
    fn above_checks_pass_above_fail_below_and_wait_across() {
        let b = times(&(1..=30).map(f64::from).collect::<Vec<_>>(), 0, 1e4);
        let scaled = |k: f64| -> Vec<Observed> {
            b.iter()
                .map(|o| Observed {
                    time: k * o.time,
                    ..*o
                })
                .collect()
        };
        let ratio = |a: &[Observed]| {
            bootstrap::median_ratio(a, &b, true, &mut bootstrap::rng(1, 0)).unwrap()
        };
        let d = |s: &str| s.to_string();
        assert_eq!(
            above_check("c", Some(&ratio(&scaled(1.5))), 1.0, d).verdict,
            Verdict::Pass
        );
        assert_eq!(
            above_check("c", Some(&ratio(&scaled(0.7))), 1.0, d).verdict,
            Verdict::Fail
        );
        // Independent halves of one sample: a ratio near 1 with a CI across it.
        let m = bootstrap::median_ratio(&b[..15], &b[15..], false, &mut bootstrap::rng(1, 0));
        let m = m.unwrap();
        let c = above_check("c", Some(&m), m.ci95[0].midpoint(m.ci95[1]), d);
        assert_eq!(
            c.reason(),
            Some(&Reason::TooFewTrials {
                n: 15,
                needed: None
            }),
            "{c:?}"
        );
    }
}
