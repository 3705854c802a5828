//! Confidence intervals for figures that are not a plain mean (a ratio of two means, the
//! coverage index where a mean curve peaks): the percentile bootstrap over trials, from a
//! fixed seed so that the interval is as reproducible as the measurement.

use ant_core::rng::{self, Purpose, Rng};
use ant_core::stats::{Observed, Range, Summary, kaplan_meier_median};

use super::report::Estimate;

/// Resamples per bootstrap interval: enough for stable 2.5 / 97.5 % percentiles (the
/// Monte Carlo error of a percentile at 2000 resamples is a few tenths of a percent of
/// the spread).
pub const RESAMPLES: usize = 2000;

/// A seeded stream for the bootstrap of one figure (`salt` tells figures apart).
pub fn rng(seed: u64, salt: u64) -> Rng {
    rng::stream(rng::trial_seed(seed, u64::MAX - salt), Purpose::User)
}

/// The 2.5 % and 97.5 % percentiles of `values` (sorted in place; NaNs last, ignored).
pub fn percentile_ci(values: &mut [f64]) -> [f64; 2] {
    values.sort_by(f64::total_cmp);
    let finite = values.iter().take_while(|v| !v.is_nan()).count();
    if finite == 0 {
        return [f64::NAN; 2];
    }
    let at = |q: f64| values[((q * (finite - 1) as f64).round() as usize).min(finite - 1)];
    [at(0.025), at(0.975)]
}

/// Indices `0..n` drawn uniformly with replacement into `into`.
pub fn resample(rng: &mut Rng, n: usize, into: &mut Vec<usize>) {
    into.clear();
    // n is a trial count, far below u32::MAX.
    into.extend((0..n).map(|_| rng::below(rng, n as u32) as usize));
}

/// The mean of `a` divided by the mean of `b`, two independent samples, with a percentile
/// bootstrap interval (each sample resampled on its own).
pub fn ratio_of_means(a: &[f64], b: &[f64], rng: &mut Rng, unit: &str) -> Option<Estimate> {
    if a.is_empty() || b.is_empty() {
        return None;
    }
    let mean = |xs: &[f64]| xs.iter().sum::<f64>() / xs.len() as f64;
    let mut idx = Vec::new();
    let mut ratios: Vec<f64> = (0..RESAMPLES)
        .map(|_| {
            resample(rng, a.len(), &mut idx);
            let ma = idx.iter().map(|&i| a[i]).sum::<f64>() / a.len() as f64;
            resample(rng, b.len(), &mut idx);
            let mb = idx.iter().map(|&i| b[i]).sum::<f64>() / b.len() as f64;
            ma / mb
        })
        .collect();
    Some(Estimate {
        value: mean(a) / mean(b),
        ci95: percentile_ci(&mut ratios),
        n: a.len().min(b.len()),
        unit: unit.to_string(),
        method: format!(
            "ratio of means, percentile bootstrap over trials ({RESAMPLES} resamples, n = {} and {})",
            a.len(),
            b.len()
        ),
    })
}

/// The mean of `a` over the mean of `b` where `a[i]` and `b[i]` come from the same trial
/// `i`, with a percentile bootstrap interval (trials resampled, pairs kept together).
pub fn paired_ratio(a: &[f64], b: &[f64], rng: &mut Rng, unit: &str) -> Option<Estimate> {
    if a.is_empty() || a.len() != b.len() {
        return None;
    }
    let n = a.len();
    let mut idx = Vec::new();
    let mut ratios: Vec<f64> = (0..RESAMPLES)
        .map(|_| {
            resample(rng, n, &mut idx);
            idx.iter().map(|&i| a[i]).sum::<f64>() / idx.iter().map(|&i| b[i]).sum::<f64>()
        })
        .collect();
    Some(Estimate {
        value: a.iter().sum::<f64>() / b.iter().sum::<f64>(),
        ci95: percentile_ci(&mut ratios),
        n,
        unit: unit.to_string(),
        method: format!(
            "ratio of means of paired per-trial values, percentile bootstrap over trials ({RESAMPLES} resamples)"
        ),
    })
}

/// Fewest trials a median's interval is taken on: with 5 or fewer, even the range of the
/// sample covers the median with less than 95 % (1 − 2 · 0.5ⁿ < 0.95 for n ≤ 5), so no
/// 95 % interval of a median exists.
pub const MEDIAN_MIN_TRIALS: usize = 6;

/// A Kaplan-Meier median of times some trials did not reach (or a ratio of two), with a
/// percentile-bootstrap interval. An end of the interval is infinite where the resampled
/// median lies beyond every time watched (more than half its trials unfinished).
#[derive(Debug, Clone, PartialEq)]
pub struct CensoredMedian {
    /// The estimate; `None` if more than half the trials had not finished when they
    /// stopped (the median lies beyond what was watched).
    pub value: Option<f64>,
    /// 95 % interval (an end may be infinite, see above).
    pub ci95: [f64; 2],
    /// Trials it rests on.
    pub n: usize,
    /// Of those, trials that did not finish.
    pub unfinished: usize,
    /// What it is, for [`Estimate::method`].
    pub method: String,
    /// The largest finite resampled value: what a table shows for an infinite end.
    pub largest_finite: f64,
}

impl CensoredMedian {
    /// As a table's estimate (`None` when the median was not reached): an infinite end
    /// of the interval is shown as the longest value seen, which it lies beyond, and the
    /// method says so.
    pub fn estimate(&self, unit: &str) -> Option<Estimate> {
        let value = self.value?;
        let mut method = self.method.clone();
        let mut ci95 = self.ci95;
        if !ci95[1].is_finite() {
            ci95[1] = self.largest_finite.max(value);
            method += "; the interval's upper end lies beyond what the trials watched and \
                       is shown as the largest finite resampled value";
        }
        Some(Estimate {
            value,
            ci95,
            n: self.n,
            unit: unit.to_string(),
            method,
        })
    }
}

fn largest_finite(values: &[f64]) -> f64 {
    values
        .iter()
        .copied()
        .filter(|v| v.is_finite())
        .fold(f64::NAN, f64::max)
}

/// The Kaplan-Meier median of `obs` (a coverage's cover time, with the trials that did
/// not complete it censored at the time they spent on it), with a percentile-bootstrap
/// interval over trials. `None` for no trials.
pub fn censored_median(obs: &[Observed], rng: &mut Rng) -> Option<CensoredMedian> {
    if obs.is_empty() {
        return None;
    }
    let n = obs.len();
    let mut buf = obs.to_vec();
    let value = kaplan_meier_median(&mut buf);
    let mut idx = Vec::new();
    let mut medians: Vec<f64> = (0..RESAMPLES)
        .map(|_| {
            resample(rng, n, &mut idx);
            buf.clear();
            buf.extend(idx.iter().map(|&i| obs[i]));
            kaplan_meier_median(&mut buf).unwrap_or(f64::INFINITY)
        })
        .collect();
    let unfinished = obs.iter().filter(|o| !o.finished).count();
    let largest_finite = largest_finite(&medians);
    Some(CensoredMedian {
        value,
        largest_finite,
        ci95: percentile_ci(&mut medians),
        n,
        unfinished,
        method: format!(
            "Kaplan-Meier median over trials ({} of {n} finished; the rest counted as \
             taking longer than the time they ran), percentile bootstrap ({RESAMPLES} \
             resamples)",
            n - unfinished
        ),
    })
}

/// The Kaplan-Meier median of `a` over that of `b`, with a percentile-bootstrap interval:
/// `paired` when `a[i]` and `b[i]` are the same trial's (resampled together), else two
/// independent samples. A resample whose numerator median lies beyond the watch counts
/// as an infinite ratio; one whose denominator does is left out. `None` without trials or
/// if the denominator's median was not reached.
pub fn median_ratio(
    a: &[Observed],
    b: &[Observed],
    paired: bool,
    rng: &mut Rng,
) -> Option<CensoredMedian> {
    if a.is_empty() || b.is_empty() || (paired && a.len() != b.len()) {
        return None;
    }
    let ratio = |ma: Option<f64>, mb: Option<f64>| match (ma, mb) {
        (_, None) => f64::NAN,
        (None, Some(_)) => f64::INFINITY,
        (Some(x), Some(y)) => x / y,
    };
    let (mut ba, mut bb) = (a.to_vec(), b.to_vec());
    let mb = kaplan_meier_median(&mut bb)?;
    let value = kaplan_meier_median(&mut ba).map(|ma| ma / mb);
    let (mut ia, mut ib) = (Vec::new(), Vec::new());
    let mut ratios: Vec<f64> = (0..RESAMPLES)
        .map(|_| {
            resample(rng, a.len(), &mut ia);
            if paired {
                ib.clone_from(&ia);
            } else {
                resample(rng, b.len(), &mut ib);
            }
            ba.clear();
            ba.extend(ia.iter().map(|&i| a[i]));
            bb.clear();
            bb.extend(ib.iter().map(|&i| b[i]));
            ratio(kaplan_meier_median(&mut ba), kaplan_meier_median(&mut bb))
        })
        .collect();
    let unfinished = a.iter().chain(b).filter(|o| !o.finished).count();
    let n = a.len().min(b.len());
    let largest_finite = largest_finite(&ratios);
    Some(CensoredMedian {
        value,
        largest_finite,
        ci95: percentile_ci(&mut ratios),
        n,
        unfinished,
        method: format!(
            "ratio of Kaplan-Meier medians ({} of {} and {} of {} finished; the rest \
             counted as taking longer than the time they ran), percentile bootstrap over \
             trials{} ({RESAMPLES} resamples)",
            a.iter().filter(|o| o.finished).count(),
            a.len(),
            b.iter().filter(|o| o.finished).count(),
            b.len(),
            if paired { ", pairs kept together" } else { "" }
        ),
    })
}

/// The share `k / n` in percent with a Wilson score 95 % interval (sound for k = 0 or
/// k = n, where the normal interval collapses).
pub fn proportion(k: usize, n: usize) -> Option<Estimate> {
    if n == 0 {
        return None;
    }
    let (k, nf) = (k as f64, n as f64);
    let z = 1.959_963_984_540_054_f64;
    let p = k / nf;
    let centre = (p + z * z / (2.0 * nf)) / (1.0 + z * z / nf);
    let half = z / (1.0 + z * z / nf) * (p * (1.0 - p) / nf + z * z / (4.0 * nf * nf)).sqrt();
    // At k = 0 (k = n) the end is exactly 0 (1); rounding would leave a speck.
    let low = if k == 0.0 {
        0.0
    } else {
        (centre - half).max(0.0)
    };
    let high = if k == nf {
        1.0
    } else {
        (centre + half).min(1.0)
    };
    Some(Estimate {
        value: 100.0 * p,
        ci95: [100.0 * low, 100.0 * high],
        n,
        unit: "%".to_string(),
        method: "share of trials, Wilson score interval".to_string(),
    })
}

/// Mean of `values` with its Student-t 95 % CI, for a figure that cannot be negative (a
/// time, count, length or ratio: the interval is taken on the log scale) or, when `unit`
/// is `%`, a share from 0 to 100 % (the interval is taken on the logit scale). Neither
/// interval can leave the figure's range.
pub fn mean(values: &[f64], unit: &str) -> Option<Estimate> {
    mean_over(values, unit, "trials")
}

/// [`mean`] of `values` that are not one per trial, `over` saying what they are (for
/// example "the 38 coverages of 4 trials"), as the estimate's method says.
pub fn mean_over(values: &[f64], unit: &str, over: &str) -> Option<Estimate> {
    let range = if unit == "%" {
        Range::Percent
    } else {
        Range::Positive
    };
    mean_within(values, unit, range, over)
}

/// Mean of `values`, a figure that may be negative (a slope, a difference), with its
/// Student-t 95 % CI.
pub fn signed_mean(values: &[f64], unit: &str) -> Option<Estimate> {
    mean_within(values, unit, Range::Real, "trials")
}

fn mean_within(values: &[f64], unit: &str, range: Range, over: &str) -> Option<Estimate> {
    if values.is_empty() {
        return None;
    }
    let s = Summary::within(values, range);
    let scale = match range {
        Range::Real => "",
        Range::Positive => " on the log scale",
        Range::Percent => " on the logit scale",
    };
    Some(Estimate {
        value: s.mean,
        ci95: s.ci95,
        n: s.n,
        unit: unit.to_string(),
        method: format!("mean over {over}, Student t{scale}"),
    })
}

/// Difference of the means of two independent samples, `a − b`, with a 95 % CI from the
/// Welch standard error and Student's t quantile at the smaller sample's n − 1 degrees of
/// freedom (conservative against Welch–Satterthwaite's, which lie between that and the
/// pooled n − 2).
pub fn difference(a: &[f64], b: &[f64], unit: &str) -> Option<Estimate> {
    if a.len() < 2 || b.len() < 2 {
        return None;
    }
    let (sa, sb) = (Summary::of(a), Summary::of(b));
    let se = sa.sem().hypot(sb.sem());
    let d = sa.mean - sb.mean;
    let half = ant_core::stats::t_975(a.len().min(b.len()) - 1) * se;
    Some(Estimate {
        value: d,
        ci95: [d - half, d + half],
        n: a.len().min(b.len()),
        unit: unit.to_string(),
        method: "difference of means, Welch standard error, t quantile at the smaller n"
            .to_string(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_of_a_known_sample() {
        let mut v: Vec<f64> = (0..=1000).rev().map(f64::from).collect();
        assert_eq!(percentile_ci(&mut v), [25.0, 975.0]);
        assert!(percentile_ci(&mut []).iter().all(|x| x.is_nan()));
    }

    #[test]
    fn ratio_interval_covers_the_true_ratio_and_is_reproducible() {
        // Two samples with means 20 and 10 (uniform noise): the ratio is 2.
        let mut r = rng::stream(3, Purpose::User);
        let a: Vec<f64> = (0..400)
            .map(|_| 20.0 + 10.0 * (rng::unit(&mut r) - 0.5))
            .collect();
        let b: Vec<f64> = (0..400)
            .map(|_| 10.0 + 10.0 * (rng::unit(&mut r) - 0.5))
            .collect();
        let e = ratio_of_means(&a, &b, &mut rng(1, 0), "x").unwrap();
        assert!(e.ci95[0] < 2.0 && 2.0 < e.ci95[1], "{e:?}");
        assert!(e.ci95[1] - e.ci95[0] < 0.2, "{e:?}");
        assert_eq!(Some(e), ratio_of_means(&a, &b, &mut rng(1, 0), "x"));
    }

    #[test]
    fn paired_ratio_of_proportional_samples_is_exact() {
        let b: Vec<f64> = (1..50).map(f64::from).collect();
        let a: Vec<f64> = b.iter().map(|x| 3.0 * x).collect();
        let e = paired_ratio(&a, &b, &mut rng(1, 0), "x").unwrap();
        assert!((e.value - 3.0).abs() < 1e-12);
        assert!((e.ci95[0] - 3.0).abs() < 1e-12 && (e.ci95[1] - 3.0).abs() < 1e-12);
        assert!(paired_ratio(&a, &b[1..], &mut rng(1, 0), "x").is_none());
    }

    #[test]
    fn wilson_interval() {
        // 0 of 100: the upper end is about 3.7 % (the "rule of three" gives 3 %).
        let e = proportion(0, 100).unwrap();
        assert_eq!(e.value, 0.0);
        assert!(e.ci95[0] == 0.0 && (e.ci95[1] - 3.7).abs() < 0.1, "{e:?}");
        let half = proportion(50, 100).unwrap();
        assert!((half.ci95[0] - 40.4).abs() < 0.1 && (half.ci95[1] - 59.6).abs() < 0.1);
        assert!(proportion(0, 0).is_none());
    }

    fn finished(v: &[f64]) -> Vec<Observed> {
        v.iter()
            .map(|&time| Observed {
                time,
                finished: true,
            })
            .collect()
    }

    #[test]
    fn censored_median_counts_the_trials_that_did_not_finish() {
        // Nine trials: four finish in 100-130 s, five run to the 1000 s cap. The mean of
        // the finished ones says 115 s; the median lies among the unfinished: not reached.
        let mut obs = finished(&[100.0, 110.0, 120.0, 130.0]);
        obs.extend((0..5).map(|_| Observed {
            time: 1000.0,
            finished: false,
        }));
        let m = censored_median(&obs, &mut rng(1, 0)).unwrap();
        assert_eq!((m.value, m.n, m.unfinished), (None, 9, 5));
        assert_eq!(m.ci95[1], f64::INFINITY);
        assert!(m.estimate("s").is_none());
        // One unfinished of seven: the median is the fourth time, 130 s.
        let mut obs = finished(&[100.0, 110.0, 120.0, 130.0, 140.0, 150.0]);
        obs.push(Observed {
            time: 1000.0,
            finished: false,
        });
        let m = censored_median(&obs, &mut rng(1, 0)).unwrap();
        assert_eq!(m.value, Some(130.0));
        assert!(m.ci95[0] >= 100.0 && m.ci95[0] <= 130.0, "{m:?}");
        let e = m.estimate("s").unwrap();
        assert!(e.ci95.iter().all(|v| v.is_finite()), "{e:?}");
        assert!(e.method.contains("6 of 7 finished"), "{}", e.method);
    }

    #[test]
    fn median_ratio_of_scaled_samples() {
        let b = finished(&[10.0, 20.0, 30.0, 40.0, 50.0, 60.0, 70.0]);
        let a: Vec<Observed> = b
            .iter()
            .map(|o| Observed {
                time: 2.0 * o.time,
                ..*o
            })
            .collect();
        let m = median_ratio(&a, &b, true, &mut rng(1, 0)).unwrap();
        assert_eq!(m.value, Some(2.0));
        assert_eq!(m.ci95, [2.0, 2.0]);
        let m = median_ratio(&a, &b, false, &mut rng(1, 0)).unwrap();
        assert_eq!(m.value, Some(2.0));
        assert!(m.ci95[0] < 2.0 && m.ci95[1] > 2.0, "{m:?}");
        assert!(median_ratio(&a, &b[1..], true, &mut rng(1, 0)).is_none());
    }

    #[test]
    fn welch_difference() {
        let a = [1.0, 2.0, 3.0, 4.0];
        let b = [1.0, 2.0, 3.0];
        let d = difference(&a, &b, "u").unwrap();
        assert_eq!(d.value, 0.5);
        assert!(d.ci95[0] < 0.0 && d.ci95[1] > 1.0);
        assert!(difference(&a, &[1.0], "u").is_none());
    }
}
