//! Summary statistics of repeated trials: n, mean, standard deviation, median and a 95 %
//! confidence interval of the mean (Student's t, on a scale that keeps it inside the
//! quantity's [`Range`]); and the Kaplan-Meier median of times that some trials did not
//! reach before they stopped ([`kaplan_meier_median`]).

use serde::Serialize;

/// Summary of a sample of cover times (or any other per-trial figure).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Sample size.
    pub n: usize,
    /// Arithmetic mean (`NaN` for an empty sample).
    pub mean: f64,
    /// Sample standard deviation with n − 1 in the denominator (0 for n = 1).
    pub std: f64,
    /// Median (mean of the two middle values for even n).
    pub median: f64,
    /// 95 % confidence interval of the mean, `[low, high]`, from Student's t with n − 1
    /// degrees of freedom on the scale of the summary's [`Range`]; both ends equal the mean
    /// for n = 1.
    pub ci95: [f64; 2],
}

/// The values a per-trial figure can take. Its interval is computed where that range is
/// the whole real line and mapped back, so it never leaves the range: a cover time's
/// interval cannot reach below zero, a covered share's cannot pass 100 %.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Range {
    /// Any real number (differences, slopes): the t interval of the mean itself.
    Real,
    /// Zero or more (times, counts, lengths, ratios): the t interval of the log of the mean,
    /// whose standard error is sem / mean (the delta method).
    Positive,
    /// A share from 0 to 100 %: the t interval of the logit of the mean share, whose
    /// standard error is sem / (p (1 − p)) (the delta method).
    Percent,
}

impl Range {
    /// The interval `mean` ± `half` taken on this range's scale, where `sem` is the
    /// standard error and `half` = t · `sem`. A mean on the range's edge (all values 0, or
    /// all 100 %) has no spread and its interval is the point itself.
    fn interval(self, mean: f64, sem: f64, t: f64) -> [f64; 2] {
        match self {
            Range::Real => [mean - t * sem, mean + t * sem],
            Range::Positive if mean > 0.0 => {
                let h = (t * sem / mean).exp();
                [mean / h, mean * h]
            }
            Range::Percent if mean > 0.0 && mean < 100.0 => {
                let p = mean / 100.0;
                let logit = (p / (1.0 - p)).ln();
                let h = t * (sem / 100.0) / (p * (1.0 - p));
                let back = |x: f64| 100.0 / (1.0 + (-x).exp());
                [back(logit - h), back(logit + h)]
            }
            Range::Positive | Range::Percent => [mean, mean],
        }
    }
}

impl Summary {
    /// Summarises `values` of a figure that may take any real value.
    pub fn of(values: &[f64]) -> Self {
        Self::within(values, Range::Real)
    }

    /// Summarises `values`, which lie in `range` (order does not matter; the result is
    /// computed in a fixed order so that it is bit-identical for the same multiset given in
    /// the same order).
    pub fn within(values: &[f64], range: Range) -> Self {
        let n = values.len();
        if n == 0 {
            return Self {
                n,
                mean: f64::NAN,
                std: f64::NAN,
                median: f64::NAN,
                ci95: [f64::NAN; 2],
            };
        }
        let mean = values.iter().sum::<f64>() / n as f64;
        let std = if n > 1 {
            (values.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / (n - 1) as f64).sqrt()
        } else {
            0.0
        };
        let mut sorted = values.to_vec();
        sorted.sort_by(f64::total_cmp);
        let median = if n % 2 == 1 {
            sorted[n / 2]
        } else {
            0.5 * (sorted[n / 2 - 1] + sorted[n / 2])
        };
        let ci95 = if n > 1 {
            range.interval(mean, std / (n as f64).sqrt(), t_975(n - 1))
        } else {
            [mean, mean]
        };
        Self {
            n,
            mean,
            std,
            median,
            ci95,
        }
    }

    /// Standard error of the mean.
    pub fn sem(&self) -> f64 {
        self.std / (self.n as f64).sqrt()
    }
}

/// The 97.5 % quantile of Student's t with `df` degrees of freedom (two-sided 95 %).
pub fn t_975(df: usize) -> f64 {
    const TABLE: [f64; 30] = [
        12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160,
        2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056,
        2.052, 2.048, 2.045, 2.042,
    ];
    match df {
        0 => f64::INFINITY,
        1..=30 => TABLE[df - 1],
        // Cornish–Fisher expansion around the normal quantile; within 1e-4 for df > 30.
        _ => {
            let z: f64 = 1.959_963_984_540_054;
            let d = df as f64;
            z + (z.powi(3) + z) / (4.0 * d)
                + (5.0 * z.powi(5) + 16.0 * z.powi(3) + 3.0 * z) / (96.0 * d * d)
        }
    }
}

/// One trial's time to an event (a coverage completing), or, if the trial stopped first
/// (its time cap), how long it was watched without the event: a censored time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observed {
    /// Time to the event, or to the end of the watch.
    pub time: f64,
    /// Whether the event happened (false: censored at `time`).
    pub finished: bool,
}

/// The Kaplan-Meier median of `obs`: the first time at which the estimated share of
/// trials still without the event is at most one half. `None` if it never falls that far
/// (too many trials were censored before half had finished), or if `obs` is empty.
/// Without censoring it is the lower median (the `ceil(n / 2)`-th smallest time). `obs`
/// is sorted in place (events before censorings at the same time, the usual convention),
/// so that a caller looping over resamples reuses one buffer.
pub fn kaplan_meier_median(obs: &mut [Observed]) -> Option<f64> {
    obs.sort_by(|a, b| a.time.total_cmp(&b.time).then(b.finished.cmp(&a.finished)));
    let mut at_risk = obs.len() as f64;
    let mut surviving = 1.0_f64;
    let mut i = 0;
    while i < obs.len() {
        let t = obs[i].time;
        let (mut events, mut left) = (0.0, 0.0);
        while i < obs.len() && obs[i].time == t {
            events += f64::from(u8::from(obs[i].finished));
            left += 1.0;
            i += 1;
        }
        if events > 0.0 {
            surviving *= 1.0 - events / at_risk;
            // 1e-9: a product of fractions that is one half exactly in rational terms.
            if surviving <= 0.5 + 1e-9 {
                return Some(t);
            }
        }
        at_risk -= left;
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_checked_summary() {
        let s = Summary::of(&[4.0, 1.0, 3.0, 2.0]);
        assert_eq!(s.n, 4);
        assert_eq!(s.mean, 2.5);
        assert_eq!(s.median, 2.5);
        assert!((s.std - 1.290_994_448_7).abs() < 1e-9);
        let half = 3.182 * s.std / 2.0;
        assert!(
            (s.ci95[0] - (2.5 - half)).abs() < 1e-12 && (s.ci95[1] - (2.5 + half)).abs() < 1e-12
        );
    }

    #[test]
    fn bounded_ranges_keep_their_intervals_inside() {
        // Two very different times: the t interval of the mean reaches below zero.
        let times = [20.0, 330.0];
        let real = Summary::of(&times);
        assert!(real.ci95[0] < 0.0, "{real:?}");
        let pos = Summary::within(&times, Range::Positive);
        assert_eq!((pos.mean, pos.std), (real.mean, real.std));
        assert!(pos.ci95[0] > 0.0 && pos.ci95[0] < pos.mean && pos.ci95[1] > pos.mean);
        // Symmetric on the log scale: low · high = mean².
        assert!((pos.ci95[0] * pos.ci95[1] / (pos.mean * pos.mean) - 1.0).abs() < 1e-12);
        let h = (12.706 * pos.std / 2f64.sqrt() / pos.mean).exp();
        assert!((pos.ci95[1] / (pos.mean * h) - 1.0).abs() < 1e-12);

        let shares = [40.0, 99.0, 100.0];
        assert!(Summary::of(&shares).ci95[1] > 100.0);
        let pct = Summary::within(&shares, Range::Percent);
        assert!(pct.ci95[0] > 0.0 && pct.ci95[0] < pct.mean);
        assert!(pct.ci95[1] > pct.mean && pct.ci95[1] < 100.0, "{pct:?}");

        // On the range's edge there is no spread, and the interval is the point.
        assert_eq!(
            Summary::within(&[0.0, 0.0], Range::Positive).ci95,
            [0.0, 0.0]
        );
        assert_eq!(
            Summary::within(&[100.0; 3], Range::Percent).ci95,
            [100.0, 100.0]
        );
        assert_eq!(Summary::within(&[0.0; 3], Range::Percent).ci95, [0.0, 0.0]);
    }

    #[test]
    fn narrow_samples_give_nearly_the_t_interval_on_any_scale() {
        let times: Vec<f64> = (0..200).map(|i| 300.0 + (i % 10) as f64).collect();
        let real = Summary::of(&times);
        for range in [Range::Positive, Range::Percent] {
            let s = Summary::within(&times.iter().map(|t| t / 4.0).collect::<Vec<_>>(), range);
            for (a, b) in s.ci95.iter().zip(real.ci95) {
                assert!((a - b / 4.0).abs() < 0.01, "{range:?}: {s:?} vs {real:?}");
            }
        }
    }

    #[test]
    fn degenerate_samples() {
        let one = Summary::of(&[7.0]);
        assert_eq!(
            (one.mean, one.std, one.median, one.ci95),
            (7.0, 0.0, 7.0, [7.0, 7.0])
        );
        assert!(Summary::of(&[]).mean.is_nan());
    }

    #[test]
    fn t_quantile_joins_the_table_smoothly() {
        assert!((t_975(31) - 2.0395).abs() < 1e-3);
        assert!((t_975(120) - 1.9799).abs() < 1e-3);
        assert!((t_975(100_000) - 1.96).abs() < 1e-3);
    }

    fn obs(v: &[(f64, bool)]) -> Vec<Observed> {
        v.iter()
            .map(|&(time, finished)| Observed { time, finished })
            .collect()
    }

    #[test]
    fn kaplan_meier_median_by_hand() {
        // No censoring: the lower median.
        let mut o = obs(&[(4.0, true), (1.0, true), (3.0, true), (2.0, true)]);
        assert_eq!(kaplan_meier_median(&mut o), Some(2.0));
        let mut o = obs(&[(5.0, true), (1.0, true), (3.0, true)]);
        assert_eq!(kaplan_meier_median(&mut o), Some(3.0));
        // 1 finishes, 2 is censored, then 3 and 4 finish: S = 3/4 after 1, then
        // 3/4 · 1/2 = 3/8 after 3 (two at risk), so the median is 3.
        let mut o = obs(&[(1.0, true), (2.0, false), (3.0, true), (4.0, true)]);
        assert_eq!(kaplan_meier_median(&mut o), Some(3.0));
        // Two of four censored at the cap: S = 3/4 after 1, 3/4 · 2/3 = 1/2 after 2.
        let mut o = obs(&[(1.0, true), (2.0, true), (9.0, false), (9.0, false)]);
        assert_eq!(kaplan_meier_median(&mut o), Some(2.0));
        // Three of four censored: no median.
        let mut o = obs(&[(1.0, true), (9.0, false), (9.0, false), (9.0, false)]);
        assert_eq!(kaplan_meier_median(&mut o), None);
        assert_eq!(kaplan_meier_median(&mut []), None);
        // An event and a censoring at the same time: the event counts first.
        let mut o = obs(&[(2.0, false), (2.0, true)]);
        assert_eq!(kaplan_meier_median(&mut o), Some(2.0));
    }
}
