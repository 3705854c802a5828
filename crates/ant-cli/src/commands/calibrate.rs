//! `antcov calibrate`: the `k` of modified node counting whose cover-time peak comes at the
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

use std::io::Write;
use std::sync::atomic::AtomicBool;

use ant_core::grid::{Connectivity, Grid};
use ant_core::grid_sim::GridConfig;
use ant_core::rules::Rule;
use ant_sim::experiments::grid_part::GridPart;
use ant_sim::experiments::report::{
    Estimate, Figure, Findings, Point, Reference, Report, Series, fmt_num,
};
use ant_sim::experiments::saturation::{self, SaturationFindings};
use ant_sim::experiments::{Context, node_counting, peak};
use anyhow::Context as _;

use crate::cli::CalibrateArgs;
use crate::error::usage;
use crate::experiments::progress::Bars;
use crate::experiments::{output, plot};

/// k values tried, in order; the search stops at the first whose peak passes the target.
const K_GRID: [u32; 15] = [2, 4, 8, 12, 16, 24, 32, 48, 64, 96, 128, 170, 256, 384, 512];

/// Coverages timed for `k`: the peak comes near 0.4 k coverages (68 at k = 170); time well
/// past it, with ten settled coverages after.
fn coverages(k: u32) -> usize {
    k as usize * 6 / 10 + 20
}

/// Runs `antcov calibrate`.
pub fn run(args: CalibrateArgs) -> anyhow::Result<()> {
    if let Some(path) = &args.figure {
        crate::output_file::refuse_special_log("--figure", path)?;
    }
    let most = K_GRID.iter().map(|&k| coverages(k)).max().unwrap_or(0);
    crate::budget::Estimate::default()
        .add(
            format!("cover times of {} trial(s) × {most} coverages", args.trials),
            args.trials as f64 * (most as f64 * 8.0 + 256.0),
        )
        .check()
        .map_err(|e| e.context(format!("--trials {}", args.trials)))?;
    let from = &args.from;
    let report = if from.symlink_metadata().is_err() {
        output::read_json(from).with_context(|| {
            format!(
                "run `antcov experiment saturation` first (it writes {})",
                from.display()
            )
        })?
    } else {
        output::read_json(from).context("--from")?
    };
    if report.experiment != "saturation" {
        return usage(format!(
            "--from {}: a report of {:?}, expected one of saturation",
            args.from.display(),
            report.experiment
        ));
    }
    let Some(Findings::Saturation(findings)) = &report.findings else {
        anyhow::bail!(
            "--from {}: no saturation findings (written by an older antcov: rerun `antcov \
             experiment saturation`)",
            args.from.display()
        );
    };
    let Some(target) = findings.saturation_index.clone() else {
        anyhow::bail!(
            "--from {}: no measured saturation index (the run completed too few coverages)",
            args.from.display()
        );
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
        anyhow::bail!(
            "--from {}: saturation_index = {} [{}, {}] is not a coverage index: expected a \
             finite index ≥ 1 with its CI around it (rerun `antcov experiment saturation`)",
            from.display(),
            ant_sim::field::short(e.value),
            ant_sim::field::short(e.ci95[0]),
            ant_sim::field::short(e.ci95[1])
        );
    }
    let physics_peaked = findings.peaked;
    let stop = AtomicBool::new(false);
    let bars = Bars::new(&stop, None);
    let ctx = Context {
        trials: Some(args.trials),
        observer: &bars,
        threads: args.run.threads,
        ..Context::new(args.run.seed, &stop)
    };
    let grid = Grid::open(node_counting::SIDE, node_counting::SIDE, Connectivity::Four)?;
    let mut curve = Vec::new();
    let goal = target.ci95[1].max(target.value);
    for k in K_GRID {
        let coverages = coverages(k);
        let config = GridConfig::new(grid.clone(), Rule::ModifiedNodeCounting { k });
        let part = GridPart::run(&ctx, &format!("k = {k}"), &config, args.trials, coverages)?;
        let peak = peak_index(&part);
        crate::error::warn(format_args!("k = {k}: peak at coverage {peak}"));
        curve.push((k, peak));
        if peak > goal {
            break;
        }
    }
    let inv = |y: f64| invert(&curve, y);
    let peaked = physics_peaked == Some(true);
    let reason = if peaked {
        inv(target.value)
            .is_none()
            .then(|| "the physics peak index lies outside the measured k curve".to_string())
    } else {
        Some(no_peak_reason(&report, findings, &target))
    };
    let trail_model = report
        .parameters
        .iter()
        .find(|p| p.name == "trail model")
        .map(|p| p.value.clone());
    let fit = output::Calibration {
        antcov_version: env!("CARGO_PKG_VERSION").to_string(),
        from: args.from.display().to_string(),
        trail_model,
        k_physical: saturation::drops_per_cell(&report),
        k: inv(target.value).filter(|_| peaked),
        k_ci95: [inv(target.ci95[0]), inv(target.ci95[1])].map(|k| k.filter(|_| peaked)),
        k_lower_bound: (!peaked).then(|| inv(target.value)).flatten(),
        reason,
        target,
        physics_peaked,
        curve,
        trials: args.trials,
        seed: args.run.seed,
    };
    if let Some(path) = &args.figure {
        let (k, which) = match (fit.k, fit.k_lower_bound) {
            (Some(k), _) => (k, "fitted k"),
            (None, Some(k)) => (k, "lower bound of k (the physics did not peak)"),
            (None, None) => (
                f64::from(ant_core::rules::DEFAULT_K),
                "the paper's k (no fit)",
            ),
        };
        let k = (k.round() as u32).max(1);
        let config = GridConfig::new(grid.clone(), Rule::ModifiedNodeCounting { k });
        let part = GridPart::run(
            &ctx,
            &format!("k = {k}"),
            &config,
            args.trials,
            coverages(k),
        )?;
        let fig = fig9(&report, &part, k, which, &fit.target)?;
        plot::draw(&fig, path)?;
        crate::error::warn(format_args!("wrote {}", path.display()));
    }
    let mut out = crate::error::stdout();
    if args.run.json {
        serde_json::to_writer_pretty(&mut out, &fit)?;
        writeln!(out)?;
        return Ok(());
    }
    writeln!(
        out,
        "physics peak (saturation, {}): coverage {}",
        args.from.display(),
        output::fmt_estimate(Some(&fit.target))
    )?;
    writeln!(
        out,
        "modified node counting on 15 x 15, {} trials per k:",
        fit.trials
    )?;
    writeln!(out, "{:>6} {:>12}", "k", "peak index")?;
    for (k, p) in &fit.curve {
        writeln!(out, "{k:>6} {p:>12.0}")?;
    }
    if let Some(model) = &fit.trail_model {
        writeln!(out, "trail model of the saturation run: {model}")?;
    }
    if let Some(k) = fit.k_physical {
        writeln!(
            out,
            "physical estimate: terrain area per grid cell / drop area = {k:.0} (paper: 170)"
        )?;
    }
    match fit.fitted() {
        Some(k) => writeln!(out, "fitted k = {k} (paper: 170, chosen by hand)")?,
        None => {
            writeln!(
                out,
                "no k fitted: {}",
                fit.reason.as_deref().unwrap_or("no fit")
            )?;
            if let Some(lo) = fit.k_lower_bound {
                writeln!(
                    out,
                    "the run implies only k > {lo:.0} (paper: 170, chosen by hand)"
                )?;
            }
        }
    }
    Ok(())
}

/// Fig. 9 as a report to draw: the physics cover-time curve of the saturation `report`
/// and modified node counting's at `k` (`which` says where k came from), each over its own
/// first cover time so that seconds and rounds share one axis, with the physics peak
/// index `target` marked.
fn fig9(
    report: &Report,
    mnc: &GridPart,
    k: u32,
    which: &str,
    target: &Estimate,
) -> anyhow::Result<Report> {
    let spec = ant_sim::experiments::find("saturation")
        .context("the saturation experiment is not registered")?;
    let physics = report
        .series
        .first()
        .map(|s| relative(s, "simulated Pebbles (physics)"));
    let grid = relative(
        &mnc.series(),
        &format!("modified node counting (grid), k = {k}"),
    );
    let mut figure = Figure::bands(
        "fig9",
        format!(
            "Fig. 9: cover time over the first cover time vs coverage index, the simulated \
             Pebbles of {:?} and modified node counting on the 15 x 15 grid at {which} {k} \
             ({} grid trials), mean with 95 % CI bands, log scale; dashed: the physics \
             saturation index the fit aligns the peaks at.",
            report.title,
            mnc.cover_times.len()
        ),
        "coverage index",
        "cover time / first cover time",
    );
    figure.log_y = true;
    figure.references = vec![Reference::vertical(
        target.value,
        "physics saturation index",
    )];
    let mut r = Report::new(
        spec,
        format!("Fig. 9: physics and grid cover times, k = {k}"),
        report.settings.clone(),
        figure,
    );
    r.series = physics.into_iter().chain([grid]).collect();
    Ok(r)
}

/// `s` renamed `name` with every point divided by its first point's mean.
fn relative(s: &Series, name: &str) -> Series {
    let first = s.points.first().map_or(f64::NAN, |p| p.mean);
    Series {
        name: name.to_string(),
        points: s
            .points
            .iter()
            .map(|p| Point {
                mean: p.mean / first,
                ci95: [p.ci95[0] / first, p.ci95[1] / first],
                ..p.clone()
            })
            .collect(),
    }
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
fn peak_index(part: &GridPart) -> f64 {
    let means: Vec<f64> = part.summaries().iter().map(|c| c.mean).collect();
    peak::saturation_index(&means) as f64
}

/// The k at which the measured `curve` (increasing in k, roughly increasing in peak)
/// reaches peak index `y`, by linear interpolation between the neighbouring points.
fn invert(curve: &[(u32, f64)], y: f64) -> Option<f64> {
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
