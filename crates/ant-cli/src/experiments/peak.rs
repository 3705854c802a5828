//! Where a mean cover-time curve peaks (the maximum over coverage indices of the mean over
//! trials), its height against the first coverage and a random-walk level, with percentile
//! bootstrap intervals over trials: shared by the grid (`node-counting`) and the physics
//! (`saturation`) versions of the paper's Figure 9.

use super::bootstrap::{self, RESAMPLES};
use super::output::Estimate;

/// Where a mean cover-time curve peaks, with bootstrap CIs over trials.
pub struct Peak {
    /// Coverage index (1-based) of the maximum of the mean curve.
    pub index: Estimate,
    /// The maximum.
    pub height: Estimate,
    /// The maximum over the random-walk level.
    pub ratio: Option<Estimate>,
    /// The maximum over the mean first cover time.
    pub over_first: Estimate,
}

impl Peak {
    /// The peak of the mean over trials of `cover_times` (one slice per trial, in
    /// coverage order), over the coverages every trial completed so that each point of
    /// the curve is over the same trials; `rw_level` holds random-walk cover times to
    /// compare the peak with (empty: no ratio), `unit` the cover times' unit. `None`
    /// without a trial that completed a coverage.
    pub fn of(cover_times: &[&[f64]], rw_level: &[f64], seed: u64, unit: &str) -> Option<Self> {
        let c = cover_times.iter().map(|t| t.len()).min().unwrap_or(0);
        if c == 0 {
            return None;
        }
        let full: Vec<&[f64]> = cover_times.iter().map(|t| &t[..c]).collect();
        let mut curve = vec![0.0; c];
        let mut argmax = |picks: &mut dyn Iterator<Item = usize>| {
            curve.iter_mut().for_each(|v| *v = 0.0);
            let mut n = 0;
            for i in picks {
                n += 1;
                for (v, t) in curve.iter_mut().zip(full[i]) {
                    *v += t;
                }
            }
            let (at, max) = curve
                .iter()
                .enumerate()
                .fold((0, f64::MIN), |b, (i, &v)| if v > b.1 { (i, v) } else { b });
            (at + 1, max / n as f64)
        };
        let (index, height) = argmax(&mut (0..full.len()));
        let first_mean = full.iter().map(|t| t[0]).sum::<f64>() / full.len() as f64;
        let rw_mean = rw_level.iter().sum::<f64>() / rw_level.len() as f64;
        let mut rng = bootstrap::rng(seed, 1);
        let mut picks = Vec::new();
        let (mut indices, mut heights, mut ratios, mut over_first) =
            (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for _ in 0..RESAMPLES {
            bootstrap::resample(&mut rng, full.len(), &mut picks);
            // Peak and first coverage from the same resampled trials: the ratio is paired.
            let first = picks.iter().map(|&j| full[j][0]).sum::<f64>() / picks.len() as f64;
            let (i, h) = argmax(&mut picks.iter().copied());
            indices.push(i as f64);
            heights.push(h);
            over_first.push(h / first);
            if !rw_level.is_empty() {
                bootstrap::resample(&mut rng, rw_level.len(), &mut picks);
                let r = picks.iter().map(|&j| rw_level[j]).sum::<f64>() / rw_level.len() as f64;
                ratios.push(h / r);
            }
        }
        let method = format!(
            "maximum of the mean curve, percentile bootstrap over trials ({RESAMPLES} resamples)"
        );
        let est = |value: f64, ci95, unit: &str| Estimate {
            value,
            ci95,
            n: full.len(),
            unit: unit.to_string(),
            method: method.clone(),
        };
        Some(Self {
            index: est(
                index as f64,
                bootstrap::percentile_ci(&mut indices),
                "coverage index",
            ),
            height: est(height, bootstrap::percentile_ci(&mut heights), unit),
            over_first: est(
                height / first_mean,
                bootstrap::percentile_ci(&mut over_first),
                "x",
            ),
            ratio: (!rw_level.is_empty())
                .then(|| est(height / rw_mean, bootstrap::percentile_ci(&mut ratios), "x")),
        })
    }
}
