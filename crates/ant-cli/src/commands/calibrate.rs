//! `antcov calibrate`: the `k` of modified node counting whose cover-time peak comes at the
//! same coverage index as the simulated Pebbles' peak in a `saturation` run (the fit is
//! [`ant_sim::experiments::calibration`]'s), printed, as JSON, and drawn as Fig. 9.

use std::io::Write;
use std::sync::atomic::AtomicBool;

use ant_sim::experiments::Context;
use ant_sim::experiments::calibration::{self, Calibration, CalibrationError, K_GRID, coverages};
use ant_sim::experiments::grid_part::GridPart;
use ant_sim::experiments::report::{Estimate, Figure, Point, Reference, Report, Series};
use anyhow::Context as _;

use crate::cli::CalibrateArgs;
use crate::error::usage;
use crate::experiments::progress::Bars;
use crate::experiments::{output, plot};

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
    let stop = AtomicBool::new(false);
    let bars = Bars::new(&stop, None);
    let ctx = Context {
        trials: Some(args.trials),
        observer: &bars,
        threads: args.run.threads,
        ..Context::new(args.run.seed, &stop)
    };
    let on_k =
        |k: u32, peak: f64| crate::error::warn(format_args!("k = {k}: peak at coverage {peak}"));
    let fit = match calibration::fit(
        &report,
        &from.display().to_string(),
        &ctx,
        args.trials,
        &on_k,
    ) {
        Ok(fit) => fit,
        Err(CalibrationError::Report(m)) if m.starts_with("a report of") => {
            return usage(format!("--from {}: {m}", from.display()));
        }
        Err(CalibrationError::Report(m)) => anyhow::bail!("--from {}: {m}", from.display()),
        Err(CalibrationError::Run(e)) => return Err(e.into()),
    };
    if let Some(path) = &args.figure {
        draw(&ctx, &report, &fit, args.trials, path)?;
    }
    let mut out = crate::error::stdout();
    if args.run.json {
        serde_json::to_writer_pretty(&mut out, &fit)?;
        writeln!(out)?;
        return Ok(());
    }
    print(&mut out, &fit, &args)
}

/// Fig. 9 at the fitted k (or the bound, or the paper's k) into `path`.
fn draw(
    ctx: &Context,
    report: &Report,
    fit: &Calibration,
    trials: u64,
    path: &std::path::Path,
) -> anyhow::Result<()> {
    let (k, which) = match (fit.k, fit.k_lower_bound) {
        (Some(k), _) => (k, "fitted k"),
        (None, Some(k)) => (k, "lower bound of k (the physics did not peak)"),
        (None, None) => (
            f64::from(ant_core::rules::DEFAULT_K),
            "the paper's k (no fit)",
        ),
    };
    let k = (k.round() as u32).max(1);
    let part = calibration::run_k(ctx, k, trials)?;
    let fig = fig9(report, &part, k, which, &fit.target)?;
    plot::draw(&fig, path)?;
    crate::error::warn(format_args!("wrote {}", path.display()));
    Ok(())
}

/// The fit as a table.
fn print(out: &mut impl Write, fit: &Calibration, args: &CalibrateArgs) -> anyhow::Result<()> {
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
