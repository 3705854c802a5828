//! The common slope of several trials' cover times over their coverages: each trial's
//! cover times over their own mean (so a slow trial and a fast one weigh alike and the
//! slope needs no clock), regressed on the coverage index with an intercept per trial
//! (within-trial least squares). It rests on every coverage rather than on one slope per
//! trial, so a few long trials of many coverages still give a test with many degrees of
//! freedom; it takes the coverages' deviations from their trial's line as independent,
//! and [`CommonSlope::lag1`] measures how far successive ones are not.

use ant_core::stats::t_975;

use super::report::Estimate;

/// The fit: the slope per coverage as a share of the trial's mean cover time, its
/// standard error, and what it rests on.
#[derive(Debug, Clone, PartialEq)]
pub struct CommonSlope {
    /// Change per coverage, as a share of the trial's mean cover time.
    pub slope: f64,
    /// Standard error of [`Self::slope`] (0 when every point lies on its trial's line).
    pub se: f64,
    /// Coverages over all trials fitted.
    pub coverages: usize,
    /// Trials fitted.
    pub trials: usize,
    /// Lag-1 autocorrelation of the deviations from the fit, successive coverages of one
    /// trial pooled over trials; `None` without deviations.
    pub lag1: Option<f64>,
}

impl CommonSlope {
    /// The fit over `series` (each trial's cover times in order; trials with fewer than
    /// `min_coverages`, or fewer than two, are left out); `None` when fewer than one
    /// degree of freedom is left (coverages − trials − 1).
    pub fn fit(series: &[&[f64]], min_coverages: usize) -> Option<Self> {
        let used: Vec<&[f64]> = series
            .iter()
            .copied()
            .filter(|y| y.len() >= min_coverages.max(2))
            .collect();
        let coverages: usize = used.iter().map(|y| y.len()).sum();
        if coverages < used.len() + 2 {
            return None;
        }
        let (mut sxy, mut sxx) = (0.0, 0.0);
        for y in &used {
            let mean = y.iter().sum::<f64>() / y.len() as f64;
            let mx = (y.len() as f64 - 1.0) / 2.0;
            for (i, v) in y.iter().enumerate() {
                let dx = i as f64 - mx;
                sxy += dx * (v / mean - 1.0);
                sxx += dx * dx;
            }
        }
        let slope = sxy / sxx;
        let (mut sse, mut lagged) = (0.0, 0.0);
        for y in &used {
            let mean = y.iter().sum::<f64>() / y.len() as f64;
            let mx = (y.len() as f64 - 1.0) / 2.0;
            let residual = |i: usize| y[i] / mean - 1.0 - slope * (i as f64 - mx);
            for i in 0..y.len() {
                sse += residual(i).powi(2);
                if i + 1 < y.len() {
                    lagged += residual(i) * residual(i + 1);
                }
            }
        }
        let df = (coverages - used.len() - 1) as f64;
        Some(Self {
            slope,
            se: (sse / df / sxx).sqrt(),
            coverages,
            trials: used.len(),
            lag1: (sse > 0.0).then(|| lagged / sse),
        })
    }

    /// Degrees of freedom of the fit's t: coverages − trials − 1.
    pub fn df(&self) -> usize {
        self.coverages - self.trials - 1
    }

    /// The t statistic of the slope; without spread the sign of the slope decides alone
    /// (±∞, or 0 for a flat fit).
    pub fn t(&self) -> f64 {
        if self.se > 0.0 {
            self.slope / self.se
        } else if self.slope > 0.0 {
            f64::INFINITY
        } else if self.slope < 0.0 {
            f64::NEG_INFINITY
        } else {
            0.0
        }
    }

    /// The slope with its Student-t 95 % CI, its n the coverages it rests on.
    pub fn estimate(&self, unit: &str) -> Estimate {
        let half = t_975(self.df()) * self.se;
        Estimate {
            value: self.slope,
            ci95: [self.slope - half, self.slope + half],
            n: self.coverages,
            unit: unit.to_string(),
            method: format!(
                "common slope of the trials' cover times over their means on the coverage \
                 index (least squares with an intercept per trial, {} coverages in {} \
                 trials), Student t with {} degrees of freedom",
                self.coverages,
                self.trials,
                self.df()
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_hand_worked_fit() {
        // 10, 11, 12 over their mean 11 rise by 1/11 a coverage; 12, 12, 12 not at all.
        // Common slope (2/11) / 4 = 1/22, each deviation ±1/22, sse = 1/121, df = 6 − 2 −
        // 1 = 3, se = sqrt(1/121 / 3 / 4): t = √3.
        let f = CommonSlope::fit(&[&[10.0, 11.0, 12.0], &[12.0, 12.0, 12.0]], 3).unwrap();
        assert!((f.slope - 1.0 / 22.0).abs() < 1e-12, "{f:?}");
        assert_eq!((f.coverages, f.trials, f.df()), (6, 2, 3));
        assert!((f.t() - 3f64.sqrt()).abs() < 1e-9, "{}", f.t());
        // Deviations −a, 0, a and a, 0, −a: no product of neighbours.
        assert_eq!(f.lag1, Some(0.0));
        let e = f.estimate("per coverage");
        assert_eq!(e.n, 6);
        let half = 3.182 * f.se;
        assert!((e.ci95[1] - (f.slope + half)).abs() < 1e-12, "{e:?}");
        assert!(e.method.contains("6 coverages in 2 trials"), "{}", e.method);
    }

    #[test]
    fn short_trials_are_left_out_and_too_few_points_give_no_fit() {
        let f = CommonSlope::fit(&[&[10.0, 11.0, 12.0], &[1.0, 9.0]], 3).unwrap();
        assert_eq!((f.coverages, f.trials), (3, 1));
        // Two trials of two: four points, two intercepts and a slope leave one degree of
        // freedom; one trial of two leaves none.
        assert_eq!(
            CommonSlope::fit(&[&[10.0, 11.0], &[5.0, 6.0]], 2)
                .unwrap()
                .df(),
            1
        );
        assert!(CommonSlope::fit(&[&[10.0, 11.0]], 2).is_none());
        assert!(CommonSlope::fit(&[], 3).is_none());
    }

    #[test]
    fn exact_lines_let_the_sign_decide() {
        // 1, 2, 3 and 2, 4, 6 over their means are both 0.5, 1, 1.5, exactly.
        let rise = CommonSlope::fit(&[&[1.0, 2.0, 3.0], &[2.0, 4.0, 6.0]], 3).unwrap();
        assert_eq!(rise.slope, 0.5);
        assert_eq!(rise.se, 0.0);
        assert_eq!(rise.t(), f64::INFINITY);
        assert_eq!(rise.lag1, None);
        let flat = CommonSlope::fit(&[&[5.0, 5.0, 5.0]], 3).unwrap();
        assert_eq!(flat.t(), 0.0);
    }

    #[test]
    fn alternating_deviations_correlate_negatively() {
        let f = CommonSlope::fit(&[&[10.0, 12.0, 10.0, 12.0, 10.0, 12.0]], 3).unwrap();
        assert!(f.lag1.unwrap() < -0.5, "{f:?}");
    }
}
