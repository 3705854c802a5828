//! `cleaning` (paper VIII, Fig. 10): the simulated Pebbles removes trails itself in two
//! cleaning areas on its body, so the 10 x 10 m terrain never saturates and "the cover time
//! remains a small constant even after a large number of coverages".
//!
//! Beside the run with cleaning, a short run without it (the first coverages of
//! `saturation`) shows what cleaning changes: how much of the terrain reads as trail, and
//! how fast the cover time grows over the same coverages.

use super::bootstrap;
use super::physics_part::{PhysicsPart, RunOptions};
use super::report::{
    Check, Estimate, Figure, NOT_COMPARABLE, Parameter, Report, Row, below, equivalence, fmt_ci,
    fmt_num,
};
use super::saturation::STALL_TIME;
use super::terrain::{self, percent};
use super::{Context, ExperimentError, spec};

/// Coverages per trial: enough for a slope (the paper's Fig. 10 shows "a large number").
pub const COVERAGES: usize = 12;

/// Coverages per trial in `--quick`.
pub const QUICK_COVERAGES: usize = 6;

/// Coverages of the comparison run without cleaning: three, before the terrain saturates
/// enough for coverages to stall (see `saturation`).
pub const PLAIN_COVERAGES: usize = 3;

/// Trials per part: 20, so that the slopes rest on n ≥ 20; each takes under a minute of
/// CPU for 12 coverages of 10 x 10 m.
pub const TRIALS: u64 = 20;

/// Trials per part in `--quick`: on the arena 8 take about 3 s in a release build, and
/// with 4 the slope with cleaning minus the slope without had a 95 % CI of ±29 % per
/// coverage, too wide to test that cleaning keeps the growth down (with 8, ±12 %).
pub const QUICK_TRIALS: u64 = 8;

/// Simulated time cap per trial, seconds: 20 times the coverages' worth at our robot's
/// first cover time of the terrain (about 15 000 s).
pub const MAX_TIME: f64 = 3.6e6;

/// "Constant": the cover time changes by less than this share of its mean per coverage,
/// at both ends of the 95 % CI of the mean relative slope. Without cleaning the cover
/// time grows several times faster (the comparison run measures it).
pub const FLAT_SLOPE: f64 = 0.05;

/// Runs the experiment.
pub fn run(ctx: &Context) -> Result<Report, ExperimentError> {
    let spec = spec("cleaning")?;
    let trials = ctx.trials_or(TRIALS, QUICK_TRIALS);
    let (max_time, coverages, plain_coverages) = if ctx.quick {
        (terrain::QUICK_MAX_TIME, QUICK_COVERAGES, QUICK_COVERAGES)
    } else {
        (MAX_TIME, COVERAGES, PLAIN_COVERAGES)
    };
    let stall = RunOptions {
        stall_time: Some(STALL_TIME),
        ..RunOptions::default()
    };
    let part = PhysicsPart::run_with(
        ctx,
        "simulated Pebbles with cleaning",
        &terrain::setup(ctx, true, coverages, max_time)?,
        stall,
        trials,
    )?;
    let plain = PhysicsPart::run_with(
        ctx,
        "without cleaning",
        &terrain::setup(ctx, false, plain_coverages, max_time)?,
        stall,
        trials,
    )?;
    let m = Measured::of(&part, &plain, coverages, plain_coverages, ctx.seed);
    let mut r = Report::new(
        spec,
        format!(
            "Cleaning: cover time over {coverages} coverages of the {}",
            terrain::described(ctx)
        ),
        ctx.settings(trials),
        Figure::bands(
            spec.name,
            caption(&m, part.trials.len(), plain_coverages),
            "coverage index",
            "cover time (s)",
        ),
    );
    r.parameters = parameters(ctx, coverages, plain_coverages);
    r.parameters.push(ctx.trail_parameter());
    r.rows = rows(&part, &plain, &m, coverages, plain_coverages);
    r.checks = checks(&m);
    r.checks.push(terrain::no_stuck_check(&[&part, &plain]));
    r.series = vec![part.cover_time_series(), plain.cover_time_series()];
    r.notes = notes(&m, plain_coverages);
    let square = terrain::stuck_square(ctx);
    r.notes.extend(terrain::stuck_summary(&part, square));
    r.notes.extend(terrain::stuck_summary(&plain, square));
    let mut missing: Vec<String> = part.missing().into_iter().collect();
    missing.extend(plain.missing());
    r.set_missing(missing);
    Ok(r)
}

/// What the runs with and without cleaning measured.
struct Measured {
    /// Mean relative slope of the cover time over coverages 2 to the last, with cleaning.
    later: Option<Estimate>,
    /// The same over every coverage.
    overall: Option<Estimate>,
    /// Mean cover time of coverages 2- over the first, paired by trial.
    later_over_first: Option<Estimate>,
    /// Mean cover time of coverages 2- with cleaning over the first without.
    cost: Option<Estimate>,
    /// Share of the terrain that reads as trail at the end, with cleaning, %.
    share: Option<Estimate>,
    /// The same without cleaning.
    plain_share: Option<Estimate>,
    /// Relative slope over coverages 1 to `plain_coverages` with cleaning minus the same
    /// without, per-trial slopes of the two runs (independent samples).
    slope_gap: Option<Estimate>,
}

impl Measured {
    fn of(
        part: &PhysicsPart,
        plain: &PhysicsPart,
        coverages: usize,
        plain_coverages: usize,
        seed: u64,
    ) -> Self {
        // The first coverage starts on a clean terrain from the corner; the claim is about
        // the coverages after it, once trails are laid and cleaned.
        let later_means: Vec<f64> = part
            .trials
            .iter()
            .filter(|t| t.cover_times.len() >= 2)
            .map(|t| mean(&t.cover_times[1..]))
            .collect();
        let firsts: Vec<f64> = part
            .trials
            .iter()
            .filter(|t| t.cover_times.len() >= 2)
            .map(|t| t.cover_times[0])
            .collect();
        Self {
            later: slopes(part, 1, coverages),
            overall: slopes(part, 0, coverages),
            later_over_first: bootstrap::paired_ratio(
                &later_means,
                &firsts,
                &mut bootstrap::rng(seed, 1),
                "x",
            ),
            cost: bootstrap::ratio_of_means(
                &later_means,
                &plain.column(1),
                &mut bootstrap::rng(seed, 2),
                "x",
            ),
            share: terrain::trail_share(part),
            plain_share: terrain::trail_share(plain),
            slope_gap: bootstrap::difference(
                &trial_slopes(part, 0, plain_coverages),
                &trial_slopes(plain, 0, plain_coverages),
                "per coverage",
            ),
        }
    }
}

/// The figure's caption, with the measured slope after the first coverage.
fn caption(m: &Measured, n: usize, plain_coverages: usize) -> String {
    format!(
        "Cover time of each successive coverage with the robot-mounted cleaning areas, \
         mean over the {n} trials with a shaded 95 % CI band, beside the first \
         {plain_coverages} coverages without cleaning.{}",
        m.later
            .as_ref()
            .map(|e| format!(
                " With cleaning, change per coverage after the first: {} % of the mean \
                 cover time.",
                fmt_ci(&percent(e))
            ))
            .unwrap_or_default()
    )
}

fn parameters(ctx: &Context, coverages: usize, plain_coverages: usize) -> Vec<Parameter> {
    vec![
        Parameter::new(
            "world",
            terrain::world_name(ctx),
            "paper VIII: the 10 x 10 m terrain",
        ),
        Parameter::new(
            "cleaning",
            "trail.cleaning defaults, enabled",
            "two areas at the body's front corners remove all trail under them (paper VIII)",
        ),
        Parameter::new("coverages", coverages, "enough coverages for a slope"),
        Parameter::new(
            "plain_coverages",
            plain_coverages,
            "the comparison without cleaning, before its coverages stall",
        ),
        Parameter::new(
            "flat_slope",
            format!("{} % per coverage", FLAT_SLOPE * 100.0),
            "growth without cleaning is several times that",
        ),
        Parameter::new(
            "stall_time",
            format!("{STALL_TIME} s"),
            "no new patch for this long ends a trial (as in saturation)",
        ),
    ]
}

/// Slopes with and without cleaning, the cost of cleaning, trail shares, completion.
fn rows(
    part: &PhysicsPart,
    plain: &PhysicsPart,
    m: &Measured,
    coverages: usize,
    plain_coverages: usize,
) -> Vec<Row> {
    let n = part.trials.len();
    let mut rows = vec![
        Row {
            quantity: format!(
                "change of cover time per coverage / mean cover time, coverages 2-{coverages}"
            ),
            paper: "0 (\"remains a small constant\")".into(),
            paper_value: Some(0.0),
            measured: m.later.as_ref().map(percent),
        },
        Row {
            quantity: format!("the same over coverages 1-{coverages}"),
            paper: "0".into(),
            paper_value: Some(0.0),
            measured: m.overall.as_ref().map(percent),
        },
        Row {
            quantity: "mean cover time of coverages 2- / first cover time".into(),
            paper: "about 1".into(),
            paper_value: Some(1.0),
            measured: m.later_over_first.clone(),
        },
        Row {
            quantity: "first cover time".into(),
            paper: NOT_COMPARABLE.into(),
            paper_value: None,
            measured: bootstrap::mean(&part.column(1), "s"),
        },
        Row {
            quantity: "cover time with cleaning (coverages 2-) / first cover time without".into(),
            paper: "\"small\" (Fig. 10: near the first cover time)".into(),
            paper_value: None,
            measured: m.cost.clone(),
        },
    ];
    rows.extend(against_plain(part, plain, m, plain_coverages));
    rows.extend([
        terrain::trail_share_row(part, "with cleaning", "stays low"),
        terrain::trail_share_row(
            plain,
            &format!("without cleaning, after {plain_coverages} coverages"),
            "saturates over time",
        ),
        Row {
            quantity: format!("trials completing all {coverages} coverages"),
            paper: "all".into(),
            paper_value: Some(100.0),
            measured: bootstrap::proportion(n - part.not_completed(coverages), n),
        },
        terrain::stuck_row(part),
    ]);
    rows
}

/// The slope per coverage over the coverages the run without cleaning made: with cleaning,
/// without, and their difference.
fn against_plain(
    part: &PhysicsPart,
    plain: &PhysicsPart,
    m: &Measured,
    plain_coverages: usize,
) -> [Row; 3] {
    [
        Row {
            quantity: format!(
                "change per coverage / mean, coverages 1-{plain_coverages}, with cleaning"
            ),
            paper: "0".into(),
            paper_value: Some(0.0),
            measured: slopes(part, 0, plain_coverages).as_ref().map(percent),
        },
        Row {
            quantity: format!(
                "change per coverage / mean, coverages 1-{plain_coverages}, without cleaning"
            ),
            paper: "grows (Fig. 9)".into(),
            paper_value: None,
            measured: slopes(plain, 0, plain_coverages).as_ref().map(percent),
        },
        Row {
            quantity: format!(
                "change per coverage / mean, coverages 1-{plain_coverages}, with cleaning \
                 minus without"
            ),
            paper: "below 0 (Fig. 10 flat, Fig. 9 rising)".into(),
            paper_value: None,
            measured: m.slope_gap.as_ref().map(percent),
        },
    ]
}

/// The cover time stays constant, and grows more slowly than without cleaning. (How
/// much of the terrain reads as trail with and without cleaning is a row, not a check:
/// cleaning removes ink, so less reads as trail by construction.)
fn checks(m: &Measured) -> Vec<Check> {
    vec![
        Check::decided(
            &format!(
                "the cover time stays constant: after the first coverage it changes by less \
                 than {} % per coverage (95 % CI inside ±{} %)",
                FLAT_SLOPE * 100.0,
                FLAT_SLOPE * 100.0
            ),
            m.later.as_ref(),
            |e| equivalence(e.ci95, -FLAT_SLOPE, FLAT_SLOPE, e.n),
            |e| format!("{} % per coverage", fmt_ci(&percent(e))),
        ),
        Check::decided(
            "cleaning's constant is below the growth without it: over the same coverages \
             the slope with cleaning minus the slope without, 95 % CI below 0",
            m.slope_gap.as_ref(),
            |e| below(e.ci95, 0.0, e.n),
            |e| format!("{} % per coverage", fmt_ci(&percent(e))),
        ),
    ]
}

/// How slopes are fitted, why the first coverage is left out, what the trail share is,
/// and why the constant is not small, when it is not.
fn notes(m: &Measured, plain_coverages: usize) -> Vec<String> {
    let mut notes = vec![
        "Slopes are fitted per trial (least squares of cover time on coverage index, divided \
         by that trial's mean cover time over the same coverages) and averaged over trials, \
         so one trial's slow coverage does not weigh more than another's."
            .to_string(),
        "The check leaves out the first coverage: it starts on a clean terrain from the \
         start corner, unlike every later one, which starts where the last ended on a \
         terrain with trails (and cleaned patches) on it. Its ratio to the later coverages \
         is reported above; the slope over all coverages is reported too."
            .to_string(),
        "The trail share is the share of coverable patches whose centre reads as trail \
         (darkness at or above the proximeters' threshold) at the end of a trial."
            .to_string(),
    ];
    if let (Some(c), Some(a), Some(b)) = (&m.cost, &m.share, &m.plain_share)
        && c.ci95[0] > 1.0
    {
        notes.push(format!(
            "Constant, but not small: with cleaning the coverages after the first take {}x \
             the first cover time without cleaning. The cleaning areas keep {} % of the \
             terrain reading as trail, against {} % after {plain_coverages} coverages without \
             them. Our reading (not measured further): they remove most of the record of where \
             the robot has been, so later coverages revisit more. The paper's Fig. 10 \
             shows a small constant; ours is constant at {}x the level without cleaning.",
            fmt_ci(c),
            fmt_num(a.value),
            fmt_num(b.value),
            fmt_num(c.value)
        ));
    }
    notes
}

/// Mean over trials of the relative slope of cover times `from..to` (0-based, end
/// exclusive), for the trials with at least three of them.
fn slopes(part: &PhysicsPart, from: usize, to: usize) -> Option<Estimate> {
    bootstrap::signed_mean(&trial_slopes(part, from, to), "per coverage")
}

/// The relative slope of cover times `from..to` of each trial with at least three.
fn trial_slopes(part: &PhysicsPart, from: usize, to: usize) -> Vec<f64> {
    part.trials
        .iter()
        .filter(|t| t.cover_times.len() >= to.min(from + 3))
        .map(|t| relative_slope(&t.cover_times[from..to.min(t.cover_times.len())]))
        .collect()
}

fn mean(y: &[f64]) -> f64 {
    y.iter().sum::<f64>() / y.len() as f64
}

/// Least-squares slope of `y` on its index, divided by the mean of `y`.
fn relative_slope(y: &[f64]) -> f64 {
    let n = y.len() as f64;
    let mx = (n - 1.0) / 2.0;
    let my = mean(y);
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for (i, v) in y.iter().enumerate() {
        let dx = i as f64 - mx;
        sxy += dx * (v - my);
        sxx += dx * dx;
    }
    sxy / sxx / my
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relative_slope_of_lines() {
        assert_eq!(relative_slope(&[5.0, 5.0, 5.0]), 0.0);
        // 10, 11, 12: slope 1, mean 11.
        assert!((relative_slope(&[10.0, 11.0, 12.0]) - 1.0 / 11.0).abs() < 1e-12);
    }
}
