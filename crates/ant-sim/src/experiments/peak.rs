//! Where a mean cover-time curve peaks (the maximum over coverage indices of the mean over
//! trials), its height against the first coverage and a random-walk level, with percentile
//! bootstrap intervals over trials: shared by the grid (`node-counting`) and the physics
//! (`saturation`) versions of the paper's Figure 9.

use super::bootstrap::{self, RESAMPLES};
use super::report::Estimate;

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
        let c = common_length(cover_times)?;
        let full: Vec<&[f64]> = cover_times.iter().map(|t| &t[..c]).collect();
        let mut curve = vec![0.0; c];
        let mut argmax = |picks: &mut dyn Iterator<Item = usize>| {
            let n = sum_curve(&mut curve, &full, picks);
            let (at, max) = argmax(&curve);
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

/// How many coverages every trial of `cover_times` completed; `None` if some trial
/// completed none.
fn common_length(cover_times: &[&[f64]]) -> Option<usize> {
    Some(cover_times.iter().map(|t| t.len()).min().unwrap_or(0)).filter(|&c| c > 0)
}

/// Sets `curve` to the sum over the trials `picks` of their first `curve.len()` cover
/// times; returns how many trials were summed.
fn sum_curve(
    curve: &mut [f64],
    cover_times: &[&[f64]],
    picks: &mut dyn Iterator<Item = usize>,
) -> usize {
    curve.iter_mut().for_each(|v| *v = 0.0);
    let mut n = 0;
    for i in picks {
        n += 1;
        for (v, t) in curve.iter_mut().zip(cover_times[i]) {
            *v += t;
        }
    }
    n
}

/// Index and value of the largest of `values` (the first, on a tie).
fn argmax(values: &[f64]) -> (usize, f64) {
    values
        .iter()
        .enumerate()
        .fold((0, f64::MIN), |b, (i, &v)| if v > b.1 { (i, v) } else { b })
}

/// A peak counts if the curve, smoothed over three coverages, stands this far above the
/// settled level (the median of the last ten coverages): below it, the "peak" of a curve
/// that just rises to the random-walk level is noise (k ≤ 8 on 15 x 15 has none; with 48
/// trials a smoothed point's noise is about 3 %).
pub const PROMINENCE: f64 = 1.25;

/// When a mean cover-time curve (`means[i]` for coverage `i + 1`) saturates: the coverage
/// index (1-based) of its peak if the peak is prominent, else the first index that
/// reaches 90 % of the settled level. Both say when the terrain fills up — for modified
/// node counting, what k sets — and the second does not pick a noise maximum out of a
/// curve that rises and stays flat. 0 for an empty curve.
pub fn saturation_index(raw: &[f64]) -> usize {
    if raw.is_empty() {
        return 0;
    }
    let means: Vec<f64> = (0..raw.len())
        .map(|i| {
            let w = &raw[i.saturating_sub(1)..(i + 2).min(raw.len())];
            w.iter().sum::<f64>() / w.len() as f64
        })
        .collect();
    let mut late: Vec<f64> = means[means.len().saturating_sub(10)..].to_vec();
    late.sort_by(f64::total_cmp);
    let settled = late[late.len() / 2];
    let (at, max) = argmax(&means);
    if max >= PROMINENCE * settled {
        at + 1
    } else {
        raw.iter().position(|&v| v >= 0.9 * settled).unwrap_or(at) + 1
    }
}

/// [`saturation_index`] of the mean over trials of `cover_times` (over the coverages every
/// trial completed), with a percentile bootstrap interval over trials.
pub fn saturation_estimate(cover_times: &[&[f64]], seed: u64) -> Option<Estimate> {
    let mut curve = vec![0.0; common_length(cover_times)?];
    let mut index_of = |picks: &mut dyn Iterator<Item = usize>| {
        // The index is the same for the sum over trials as for their mean.
        sum_curve(&mut curve, cover_times, picks);
        saturation_index(&curve) as f64
    };
    let value = index_of(&mut (0..cover_times.len()));
    let mut rng = bootstrap::rng(seed, 3);
    let (mut picks, mut indices) = (Vec::new(), Vec::new());
    for _ in 0..RESAMPLES {
        bootstrap::resample(&mut rng, cover_times.len(), &mut picks);
        indices.push(index_of(&mut picks.iter().copied()));
    }
    Some(Estimate {
        value,
        ci95: bootstrap::percentile_ci(&mut indices),
        n: cover_times.len(),
        unit: "coverage index".to_string(),
        method: format!(
            "peak of the mean curve smoothed over 3 coverages if {PROMINENCE}x its settled \
             level, else where it first reaches 90 % of that level; percentile bootstrap \
             over trials ({RESAMPLES} resamples)"
        ),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_prominent_peak_is_found_and_a_flat_rise_gives_its_onset() {
        let peaked = [
            1.0, 2.0, 8.0, 9.0, 8.0, 3.0, 3.0, 3.0, 3.0, 3.0, 3.0, 3.0, 3.0,
        ];
        assert_eq!(saturation_index(&peaked), 4);
        let flat = [1.0, 1.5, 2.5, 3.0, 3.1, 2.9, 3.0, 3.05, 2.95, 3.0, 3.0, 3.0];
        assert_eq!(saturation_index(&flat), 4);
        assert_eq!(saturation_index(&[]), 0);
    }
}
