//! The calibration of `antcov calibrate` and `antcov.calibrate`: the `k` of modified node counting whose cover-time peak comes at the
//! same coverage index as the simulated Pebbles' peak in a `saturation` run. The paper
//! chose k = 170 by hand "to make the peaks coincide" (section VII); this fits it.
//!
//! The peak index of modified node counting on the 15 x 15 grid, g(k), rises with k (a
//! cell saturates after about k marks; for small k, with no prominent peak, g is the
//! coverage where the curve reaches the settled level instead). g is measured on a grid of k values (many seeded
//! trials each) until it passes the physics peak's upper CI end; the fitted k and its
//! interval are g⁻¹ of the physics peak index and of its CI ends, by linear interpolation.
//!
//! Beside the fit it reports the physical estimate of k for a run of the drop model (the
//! default of `saturation`): the terrain's area per grid cell over one drop's area
//! ([`saturation::drops_per_cell`]), and the trail model the run used.
//!
//! A fit needs a physics run that peaks. When its trials did not (the largest cover time
//! was the last completed one, or the unfinished coverage had already run longer, as when
//! a coverage stalls), the peak index is only known to lie beyond the coverages the run
//! completed: no k is fitted, and the report says why and gives the lower bound on k that
//! the run does imply.

use ant_core::grid::{Connectivity, Grid};
use ant_core::grid_sim::GridConfig;
use ant_core::rules::Rule;

use super::grid_part::GridPart;
use super::report::{Estimate, Findings, Report, fmt_num};
use super::saturation::{self, SaturationFindings};
use super::{Context, ExperimentError, node_counting, peak};

/// Default grid trials per k value: 48, enough for the peak index of the mean curve to
/// move by less than one coverage between seeds at the paper's k.
pub const DEFAULT_TRIALS: u64 = 48;

/// k values tried, in order; the search stops at the first whose peak passes the target.
pub const K_GRID: [u32; 15] = [2, 4, 8, 12, 16, 24, 32, 48, 64, 96, 128, 170, 256, 384, 512];

/// Coverages timed for `k`: the peak comes near 0.4 k coverages (68 at k = 170); time well
/// past it, with ten settled coverages after.
pub fn coverages(k: u32) -> usize {
    k as usize * 6 / 10 + 20
}

/// A fit of `antcov calibrate`: what `--json` prints, and what the Markdown summary reads
/// back from a `calibrate.json` saved beside the reports.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Calibration {
    /// The antcov that fitted it.
    pub antcov_version: String,
    /// The `saturation.json` it read.
    pub from: String,
    /// The physics peak index the fit aims at (mean over trials, 95 % CI).
    pub target: Estimate,
    /// Whether the physics trials peaked before their last coverage (else the target is a
    /// lower bound of the peak, and so is the fitted k).
    pub physics_peaked: Option<bool>,
    /// `(k, peak index of the mean curve)` measured.
    pub curve: Vec<(u32, f64)>,
    /// The fitted k (None where the curve does not reach, or the physics did not peak;
    /// then [`Self::reason`] says why).
    pub k: Option<f64>,
    /// Interval of the fitted k.
    pub k_ci95: [Option<f64>; 2],
    /// When the physics did not peak: the k whose peak comes at the physics' largest cover
    /// time on average (the true k, if any, is larger).
    pub k_lower_bound: Option<f64>,
    /// Why no k was fitted, if none was.
    pub reason: Option<String>,
    /// The saturation run's trail model (its report's "trail model" parameter).
    pub trail_model: Option<String>,
    /// With drops: terrain area per grid cell over one drop's area, the physical estimate
    /// of k (a cell holds about this many drops side by side).
    pub k_physical: Option<f64>,
    /// Trials per k.
    pub trials: u64,
    /// Master seed.
    pub seed: u64,
}

impl Calibration {
    /// `22 [22, 35]`: the fitted k and its interval (an end beyond the measured k curve
    /// reads "out of range"), or `None` when no k was fitted.
    pub fn fitted(&self) -> Option<String> {
        let k = |v: Option<f64>| v.map_or("out of range".to_string(), |v| format!("{v:.0}"));
        self.k
            .map(|v| format!("{v:.0} [{}, {}]", k(self.k_ci95[0]), k(self.k_ci95[1])))
    }
}

/// Why a saturation report cannot be calibrated against.
#[derive(Debug, thiserror::Error)]
pub enum CalibrationError {
    /// The report is not a saturation run's, or lacks what a fit needs.
    #[error("{0}")]
    Report(String),
    /// A grid run failed.
    #[error(transparent)]
    Run(#[from] ExperimentError),
}

/// The physics peak index of a saturation `report` and its findings, checked.
fn target(report: &Report) -> Result<(&SaturationFindings, Estimate), CalibrationError> {
    let bad = |m: String| Err(CalibrationError::Report(m));
    if report.experiment != "saturation" {
        return bad(format!(
            "a report of {:?}, expected one of saturation",
            report.experiment
        ));
    }
    let Some(Findings::Saturation(findings)) = &report.findings else {
        return bad("no saturation findings (rerun `antcov experiment saturation`)".into());
    };
    let Some(target) = findings.saturation_index.clone() else {
        return bad("no measured saturation index (the run completed too few coverages)".into());
    };
    // The fit searches k up to the grid's end for the peak's upper CI end; a value a
    // saturation run cannot have produced is a damaged file.
    let e = &target;
    let plausible = |v: f64| v.is_finite() && (1.0..=1e6).contains(&v);
    if !(plausible(e.value)
        && plausible(e.ci95[1])
        && e.ci95[0].is_finite()
        && e.ci95[0] <= e.ci95[1])
    {
        return bad(format!(
            "saturation_index = {} [{}, {}] is not a coverage index: expected a finite index \
             ≥ 1 with its CI around it (rerun `antcov experiment saturation`)",
            crate::field::short(e.value),
            crate::field::short(e.ci95[0]),
            crate::field::short(e.ci95[1])
        ));
    }
    Ok((findings, target))
}

/// The grid modified node counting is calibrated on: the paper's 15 × 15.
pub fn grid() -> Result<Grid, ExperimentError> {
    Ok(Grid::open(
        node_counting::SIDE,
        node_counting::SIDE,
        Connectivity::Four,
    )?)
}

/// Modified node counting at `k` on the calibration grid, `trials` trials.
pub fn run_k(ctx: &Context, k: u32, trials: u64) -> Result<GridPart, ExperimentError> {
    let config = GridConfig::new(grid()?, Rule::ModifiedNodeCounting { k });
    GridPart::run(ctx, &format!("k = {k}"), &config, trials, coverages(k))
}

/// Fits k to the saturation `report` (read from `from`, named in the result) with
/// `trials` grid trials per k of `ctx`'s seed; `on_k` is told each k's peak index.
pub fn fit(
    report: &Report,
    from: &str,
    ctx: &Context,
    trials: u64,
    on_k: &dyn Fn(u32, f64),
) -> Result<Calibration, CalibrationError> {
    let (findings, target) = target(report)?;
    let curve = k_curve(ctx, trials, target.ci95[1].max(target.value), on_k)?;
    let inv = |y: f64| invert(&curve, y);
    let physics_peaked = findings.peaked;
    let peaked = physics_peaked == Some(true);
    let reason = if peaked {
        inv(target.value)
            .is_none()
            .then(|| "the physics peak index lies outside the measured k curve".to_string())
    } else {
        Some(no_peak_reason(report, findings, &target))
    };
    let trail_model = report
        .parameters
        .iter()
        .find(|p| p.name == "trail model")
        .map(|p| p.value.clone());
    Ok(Calibration {
        antcov_version: env!("CARGO_PKG_VERSION").to_string(),
        from: from.to_string(),
        trail_model,
        k_physical: saturation::drops_per_cell(report),
        k: inv(target.value).filter(|_| peaked),
        k_ci95: [inv(target.ci95[0]), inv(target.ci95[1])].map(|k| k.filter(|_| peaked)),
        k_lower_bound: (!peaked).then(|| inv(target.value)).flatten(),
        reason,
        target,
        physics_peaked,
        curve,
        trials,
        seed: ctx.seed,
    })
}

/// The measured g(k): `(k, peak index of the mean curve)` for the k of [`K_GRID`] in
/// order, `trials` grid trials each, until a peak index passes `goal` (or the grid ends);
/// `on_k` is told each point as it is measured.
pub fn k_curve(
    ctx: &Context,
    trials: u64,
    goal: f64,
    on_k: &dyn Fn(u32, f64),
) -> Result<Vec<(u32, f64)>, ExperimentError> {
    let mut curve = Vec::new();
    for k in K_GRID {
        let peak = peak_index(&run_k(ctx, k, trials)?);
        on_k(k, peak);
        curve.push((k, peak));
        if peak > goal {
            break;
        }
    }
    Ok(curve)
}

/// Why a saturation report whose trials did not peak cannot fix k.
fn no_peak_reason(report: &Report, findings: &SaturationFindings, target: &Estimate) -> String {
    let stalled = findings
        .stalled
        .as_ref()
        .filter(|e| e.value > 0.0)
        .map(|e| {
            format!(
                "; {:.0} % of them stalled (a coverage gained no patch for the run's stall \
                 time), so their cover time grows without bound instead of peaking and \
                 settling",
                e.value
            )
        })
        .unwrap_or_default();
    format!(
        "the physics trials of {:?} did not peak: in each, the largest completed cover time \
         was the last one, or the unfinished coverage had already run longer{stalled}, so \
         the saturation index measured (coverage {}) is only a lower bound. Modified node \
         counting peaks and settles at the random-walk level, so only a physics peak can \
         fix k; this run bounds the peak index, and k, from below",
        report.title,
        fmt_num(target.value)
    )
}

/// When the mean cover-time curve of `part` saturates ([`peak::saturation_index`]).
pub fn peak_index(part: &GridPart) -> f64 {
    let means: Vec<f64> = part.summaries().iter().map(|c| c.mean).collect();
    peak::saturation_index(&means) as f64
}

/// The k at which the measured `curve` (increasing in k, roughly increasing in peak)
/// reaches peak index `y`, by linear interpolation between the neighbouring points.
pub fn invert(curve: &[(u32, f64)], y: f64) -> Option<f64> {
    curve
        .windows(2)
        .find_map(|w| {
            let ((k0, p0), (k1, p1)) = ((f64::from(w[0].0), w[0].1), (f64::from(w[1].0), w[1].1));
            (p0 <= y && y <= p1 && p1 > p0).then(|| k0 + (y - p0) / (p1 - p0) * (k1 - k0))
        })
        .or_else(|| {
            curve
                .first()
                .filter(|&&(_, p)| p == y)
                .map(|&(k, _)| f64::from(k))
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inversion_interpolates_and_refuses_outside() {
        let curve = [(10, 4.0), (20, 8.0), (40, 16.0)];
        assert_eq!(invert(&curve, 6.0), Some(15.0));
        assert_eq!(invert(&curve, 16.0), Some(40.0));
        assert_eq!(invert(&curve, 4.0), Some(10.0));
        assert_eq!(invert(&curve, 20.0), None);
        assert_eq!(invert(&curve, 1.0), None);
    }
}
