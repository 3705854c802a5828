//! The shape of a cover-time curve from one run's trials: the first cover time, the peak
//! (where the mean is highest, if strictly inside the run) and the level the curve settles
//! to over its last fifth.

use ant_core::stats::{Range, Summary};
use serde::Serialize;

use crate::monte_carlo::CoverageSummary;

/// The shape of the cover-time curve, from this run's trials alone.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunSummary {
    /// Mean cover time of the first coverage (NaN, printed `null`, if no trial completed it).
    pub first: f64,
    /// The coverage index with the highest mean cover time, when it lies strictly between
    /// the first and the last index (a curve that only rises or only falls has no peak).
    pub peak: Option<Peak>,
    /// The mean cover time of the last fifth of the coverages, per trial, summarised over
    /// the trials that completed all of them; `None` when that window starts at or before
    /// the peak, or no trial completed it.
    pub settled: Option<Settled>,
}

/// The coverage with the highest mean cover time.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Peak {
    /// 1-based coverage index.
    pub index: usize,
    /// Its mean cover time.
    pub mean: f64,
    /// 95 % confidence interval of that mean.
    pub ci95: [f64; 2],
}

/// The level of the last fifth of the coverages.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Settled {
    /// First coverage index of the window.
    pub from: usize,
    /// Last coverage index of the window.
    pub to: usize,
    /// The per-trial window means, summarised.
    #[serde(flatten)]
    pub level: Summary,
}

/// The coverage with the highest mean cover time among those some trial completed.
pub fn highest(coverages: &[CoverageSummary]) -> Option<&CoverageSummary> {
    coverages
        .iter()
        .filter(|c| c.n > 0)
        .max_by(|a, b| a.mean.total_cmp(&b.mean))
}

/// The first cover time, the peak and the level of the last fifth of `coverages`, whose
/// per-trial cover times are `cover_times`.
pub fn summarize<V: AsRef<[f64]>>(coverages: &[CoverageSummary], cover_times: &[V]) -> RunSummary {
    let last = coverages.len();
    let peak = highest(coverages)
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
                .filter_map(|t| t.as_ref().get(from - 1..last))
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::monte_carlo::summarize_coverages;

    #[test]
    fn a_curve_that_rises_then_settles_has_a_peak_and_a_level() {
        let trials: Vec<Vec<f64>> = (0..4)
            .map(|t| {
                [10.0, 30.0, 50.0, 20.0, 20.0, 20.0, 20.0, 20.0, 20.0, 20.0]
                    .iter()
                    .map(|v| v + f64::from(t))
                    .collect()
            })
            .collect();
        let c = summarize_coverages(&trials, 10);
        let s = summarize(&c, &trials);
        assert_eq!(s.peak.as_ref().map(|p| p.index), Some(3));
        let l = s.settled.as_ref().expect("settled");
        assert_eq!((l.from, l.to, l.level.n), (9, 10, 4));
        assert!((l.level.mean - 21.5).abs() < 1e-9);
        assert!((s.first - 11.5).abs() < 1e-9);
    }

    #[test]
    fn a_rising_curve_has_no_peak_and_no_trial_means_no_level() {
        let trials: Vec<Vec<f64>> = vec![vec![1.0, 2.0, 3.0, 4.0, 5.0]; 3];
        let s = summarize(&summarize_coverages(&trials, 5), &trials);
        assert!(s.peak.is_none());
        assert_eq!(s.settled.as_ref().map(|l| l.from), Some(5));
        let none: Vec<Vec<f64>> = vec![Vec::new(); 3];
        let s = summarize(&summarize_coverages(&none, 5), &none);
        assert!(s.first.is_nan() && s.peak.is_none() && s.settled.is_none());
    }
}
