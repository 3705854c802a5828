//! `factory` (paper VIII, Fig. 11, and the journal's figures): ten simulated ant robots
//! with the cleaning method on a 25 x 25 m factory floor with two production lines, office
//! rooms and narrow passages, for 85 hours. The paper: no robot got stuck; the journal: the
//! floor was covered 35 times, 146.9 minutes per coverage on average.

use super::bootstrap;
use super::common_slope::CommonSlope;
use super::physics_part::{PhysicsPart, PhysicsSetup, PhysicsTrial, TAIL_PLACE, TAIL_START};
use super::report::{
    Check, Estimate, Figure, NOT_COMPARABLE, Parameter, Point, Reason, Reference, Report, Row,
    Scale, Series, fmt_ci, fmt_num,
};
use super::{Context, ExperimentError, spec};

/// The bundled factory floor (ten robots, cleaning on).
pub const WORLD: &str = "factory-25x25";

/// The paper's duration, seconds (85 hours).
pub const DURATION: f64 = 85.0 * 3600.0;

/// The journal's number of coverages in 85 hours.
pub const PAPER_COVERAGES: f64 = 35.0;

/// The journal's mean cover time, minutes.
pub const PAPER_MEAN_MINUTES: f64 = 146.9;

/// How long the coverage still in progress at the end may have run, in units of the
/// trial's longest completed cover time, and still count as on its way rather than
/// stalled: 2. A coverage that takes twice the longest one before it has not merely been
/// slow; fixed before the check was first run.
pub const UNFINISHED_TOLERANCE: f64 = 2.0;

/// Fewest completed coverages a trial needs for its cover-time slope.
pub const SLOPE_COVERAGES: usize = 3;

/// Trials: one 85-hour trial of ten robots with drops takes about five minutes of CPU on
/// the 2-core reference machine (four took 10 min on two threads), so four keep the
/// experiment near ten minutes; more narrow the CI (`--trials`) at that cost each.
pub const TRIALS: u64 = 4;

/// A robot flagged stuck for longer than this, seconds, is stuck for good — far beyond a
/// corner it backs out of after a minute or two: 10 minutes.
pub const STUCK_LONG: f64 = 600.0;

/// How many of the 2.5 m squares that held most of the last 1 % of the floor the notes
/// list.
const TAIL_SQUARES: usize = 5;

/// Edge of the squares the last patches are counted in, metres.
const SQUARE: f64 = 2.5;

/// `--quick`: one trial of one simulated hour (no coverage completes in that time; it
/// checks that the team runs and nobody gets stuck).
pub const QUICK_TRIALS: u64 = 1;

/// Simulated time per trial in `--quick`, seconds.
pub const QUICK_DURATION: f64 = 3600.0;

/// Runs the experiment.
pub fn run(ctx: &Context) -> Result<Report, ExperimentError> {
    let spec = spec("factory")?;
    let trials = ctx.trials_or(TRIALS, QUICK_TRIALS);
    let duration = if ctx.quick { QUICK_DURATION } else { DURATION };
    let world = ctx.simulated_pebbles_world(WORLD)?;
    let robots = world.robot_count();
    let setup = PhysicsSetup {
        world,
        coverages: usize::MAX,
        max_time: duration,
        sample: None,
        stop_when: None,
    };
    let part = PhysicsPart::run(ctx, "ten robots with cleaning", &setup, trials)?;
    let m = Measured::of(&part);
    let ideal = IdealSweep::of(&setup.world);
    let hours = duration / 3600.0;
    let mut r = Report::new(
        spec,
        format!("Factory floor: {robots} robots with cleaning for {hours} h"),
        ctx.settings(trials),
        figure(spec.name, robots, hours, part.trials.len()),
    );
    r.parameters = parameters(robots, hours);
    r.parameters.push(ctx.trail_parameter());
    r.rows = rows(&part, &m, hours);
    r.rows.extend(clock_free_rows(&part));
    r.rows.insert(1, ideal.row(&m));
    r.checks = checks(&part, &m);
    if !ctx.quick {
        r.checks.extend(clock_free_checks(&part));
    }
    r.checks.extend(clock_bound_checks(&m, &ideal, hours));
    r.series = vec![minutes(&part)];
    r.notes = notes(&part, ctx.quick);
    r.notes.push(ideal.note());
    r.set_missing(part.missing().into_iter().collect());
    Ok(r)
}

/// The team's ideal sweep time of the floor: every robot sweeping new ground at its top
/// speed, never overlapping — the coverable area over robots × swept width × speed. A
/// cover time over it has no clock, so it compares across simulators.
struct IdealSweep {
    /// Coverable area, m².
    area: f64,
    robots: usize,
    /// The body's width, metres: coverage counts patches the body sweeps.
    width: f64,
    /// The controller's top speed, m/s.
    speed: f64,
}

impl IdealSweep {
    fn of(world: &crate::world::World) -> Self {
        let p = world.patches();
        let cells = p.coverable().iter().filter(|&&c| c).count();
        let spec = world.spec();
        Self {
            area: cells as f64 * p.patch_size() * p.patch_size(),
            robots: world.robot_count(),
            width: spec.robot.width,
            speed: spec.controller.max_speed,
        }
    }

    /// Minutes.
    fn minutes(&self) -> f64 {
        self.area / (self.robots as f64 * self.width * self.speed) / 60.0
    }

    /// The journal's mean cover time over the same ideal time: the simulated Pebbles of
    /// TeamBots taken to have our robot's width and speed in TeamBots' seconds (the paper
    /// gives neither), and the journal's floor our floor's area.
    fn paper_ratio(&self) -> f64 {
        PAPER_MEAN_MINUTES / self.minutes()
    }

    /// Cover time over the ideal sweep time, per coverage.
    fn ratios(&self, m: &Measured) -> Option<Estimate> {
        let r: Vec<f64> = m.cover_minutes.iter().map(|t| t / self.minutes()).collect();
        m.per_coverage(&r, "x")
    }

    fn row(&self, m: &Measured) -> Row {
        Row {
            quantity: "mean cover time / the team's ideal sweep time (area / (robots x width x \
                       speed))"
                .into(),
            paper: format!(
                "{} (journal's 146.9 min over the same ideal time; {NOT_COMPARABLE})",
                fmt_num(self.paper_ratio())
            ),
            paper_value: None,
            measured: self.ratios(m),
        }
    }

    fn note(&self) -> String {
        format!(
            "Clock-free ratio: the ideal sweep time is the coverable area ({:.0} m²) over \
             {} robots x {} m body width x {} m/s top speed = {:.1} min, every robot sweeping \
             new floor all the time. The journal's ratio takes the same ideal time, which \
             assumes TeamBots' Pebbles had our robot's width and speed in TeamBots' seconds and \
             a floor of our area (the paper gives none of these): it is the journal's \
             minutes rescaled, in TeamBots' clock like them, so it is shown and not checked.",
            self.area,
            self.robots,
            self.width,
            self.speed,
            self.minutes()
        )
    }
}

/// What the trials measured, one value per trial unless said.
struct Measured {
    /// Coverages completed.
    counts: Vec<f64>,
    /// Every completed coverage's cover time, minutes, over all trials.
    cover_minutes: Vec<f64>,
    /// Robots ever reported stuck.
    stuck: Vec<f64>,
    /// Robots still stuck at the end, and the longest stuck episode, seconds.
    episodes: Vec<(usize, f64)>,
    /// Trials with a robot stuck for over [`STUCK_LONG`].
    stuck_long: usize,
    /// Time to [`TAIL_START`] of the floor per coverage, minutes.
    to_95: Vec<f64>,
    /// Share of each cover time spent after [`TAIL_START`], %.
    tail_share: Vec<f64>,
}

impl Measured {
    fn of(part: &PhysicsPart) -> Self {
        let counts: Vec<f64> = part
            .trials
            .iter()
            .map(|t| t.cover_times.len() as f64)
            .collect();
        let cover_minutes: Vec<f64> = part
            .trials
            .iter()
            .flat_map(|t| t.cover_times.iter().map(|c| c / 60.0))
            .collect();
        let stuck: Vec<f64> = part
            .trials
            .iter()
            .map(|t| t.stuck_robots() as f64)
            .collect();
        let episodes: Vec<(usize, f64)> = part.trials.iter().map(|t| t.stuck_episodes()).collect();
        let stuck_long = episodes.iter().filter(|e| e.1 > STUCK_LONG).count();
        let (to_95, tail_share) = tails(part);
        Self {
            counts,
            cover_minutes,
            stuck,
            episodes,
            stuck_long,
            to_95,
            tail_share,
        }
    }

    /// The mean of `values`, one per completed coverage of every trial like
    /// [`Self::cover_minutes`], its method saying it rests on those coverages.
    fn per_coverage(&self, values: &[f64], unit: &str) -> Option<Estimate> {
        let trials = self.counts.iter().filter(|&&c| c > 0.0).count();
        let over = format!(
            "the {} coverages of {trials} trials",
            self.cover_minutes.len()
        );
        bootstrap::mean_over(values, unit, &over)
    }
}

/// Per completed coverage of every trial: the time to [`TAIL_START`] of the floor,
/// minutes, and the share of its cover time after it, %.
fn tails(part: &PhysicsPart) -> (Vec<f64>, Vec<f64>) {
    let (mut to_95, mut tail_share) = (Vec::new(), Vec::new());
    for t in &part.trials {
        for (reach, cover) in t.tail_start.iter().zip(&t.cover_times) {
            to_95.push(reach / 60.0);
            tail_share.push(100.0 * (1.0 - reach / cover));
        }
    }
    (to_95, tail_share)
}

/// The team cover time per coverage index, in minutes.
fn minutes(part: &PhysicsPart) -> Series {
    let s = part.cover_time_series();
    Series {
        name: s.name,
        points: s
            .points
            .into_iter()
            .map(|p| Point {
                mean: p.mean / 60.0,
                ci95: [p.ci95[0] / 60.0, p.ci95[1] / 60.0],
                ..p
            })
            .collect(),
    }
}

/// The team cover time per coverage, with the journal's 146.9 min.
fn figure(name: &str, robots: usize, hours: f64, n: usize) -> Figure {
    let mut figure = Figure::bands(
        name,
        format!(
            "Team cover time of each successive coverage of the 25 x 25 m factory floor by \
             {robots} robots with cleaning over {hours} simulated hours, mean over {n} trials \
             with a shaded 95 % CI band; dashed: the journal's 146.9 min average."
        ),
        "coverage index",
        "cover time (min)",
    );
    figure.references = vec![Reference::horizontal(
        PAPER_MEAN_MINUTES,
        "journal: 146.9 min",
    )];
    figure
}

fn parameters(robots: usize, hours: f64) -> Vec<Parameter> {
    vec![
        Parameter::new(
            "world",
            WORLD,
            "a reconstruction of Fig. 11's kind of layout (no dimensions given)",
        ),
        Parameter::new("robots", robots, "paper VIII: ten ant robots"),
        Parameter::new(
            "duration",
            format!("{hours} h"),
            "paper VIII: 85 hours (1 h in --quick)",
        ),
    ]
}

/// Coverages in the time, cover times, the floor's tail, stuck robots.
fn rows(part: &PhysicsPart, m: &Measured, hours: f64) -> Vec<Row> {
    let n = part.trials.len();
    vec![
        Row {
            quantity: "mean cover time".into(),
            paper: format!("{PAPER_MEAN_MINUTES} min (journal; {NOT_COMPARABLE})"),
            paper_value: None,
            measured: m.per_coverage(&m.cover_minutes, "min"),
        },
        Row {
            quantity: format!("coverages completed in {hours} h"),
            paper: format!("{PAPER_COVERAGES} in 85 h (journal; {NOT_COMPARABLE})"),
            paper_value: None,
            measured: bootstrap::mean(&m.counts, "coverages"),
        },
        Row {
            quantity: "first cover time".into(),
            paper: "not given".into(),
            paper_value: None,
            measured: bootstrap::mean(&part.column(1), "min").map(|e| minutes_of(&e)),
        },
        Row {
            quantity: format!(
                "time to cover {:.0} % of the floor, per coverage",
                100.0 * TAIL_START
            ),
            paper: "not given".into(),
            paper_value: None,
            measured: m.per_coverage(&m.to_95, "min"),
        },
        Row {
            quantity: format!(
                "share of the cover time spent on the last {:.0} % of the floor",
                100.0 * (1.0 - TAIL_START)
            ),
            paper: "not given".into(),
            paper_value: None,
            measured: m.per_coverage(&m.tail_share, "%"),
        },
        Row {
            quantity: "robots that got stuck, per trial".into(),
            paper: "none".into(),
            paper_value: Some(0.0),
            measured: bootstrap::mean(&m.stuck, "robots"),
        },
        Row {
            quantity: "trials with a stuck robot".into(),
            paper: "none".into(),
            paper_value: Some(0.0),
            measured: bootstrap::proportion(part.trials_with_stuck(), n),
        },
        Row {
            quantity: format!("trials with a robot stuck for over {STUCK_LONG} s"),
            paper: "none".into(),
            paper_value: Some(0.0),
            measured: bootstrap::proportion(m.stuck_long, n),
        },
        Row {
            quantity: "longest time a robot stayed stuck, per trial".into(),
            paper: "none stuck".into(),
            paper_value: None,
            measured: bootstrap::mean(
                &m.episodes.iter().map(|e| e.1 / 60.0).collect::<Vec<_>>(),
                "min",
            ),
        },
    ]
}

/// Nobody gets stuck, and nobody stays stuck.
fn checks(part: &PhysicsPart, m: &Measured) -> Vec<Check> {
    let n = part.trials.len();
    vec![
        super::terrain::no_stuck_check(&[part]),
        Check::on(
            &format!("no robot stays stuck: none for over {STUCK_LONG} s"),
            (n > 0).then_some(m.stuck_long),
            |&k| k == 0,
            |k| {
                format!(
                    "{k} of {n} trials had a robot stuck for over {STUCK_LONG} s (longest {:.0} s)",
                    m.episodes.iter().map(|e| e.1).fold(0.0, f64::max)
                )
            },
        ),
    ]
}

/// The coverage still in progress at the end of `t`, in units of its longest completed
/// cover time; `None` without a completed coverage.
fn unfinished_over_longest(t: &PhysicsTrial) -> Option<f64> {
    let longest = t.cover_times.iter().copied().fold(0.0, f64::max);
    let done: f64 = t.cover_times.iter().sum();
    (longest > 0.0).then(|| (t.end_time - done).max(0.0) / longest)
}

/// The trials' common slope of their cover times over the coverages (the trials with
/// [`SLOPE_COVERAGES`] or more): the change per coverage as a share of the cover time,
/// free of any clock; `None` without a degree of freedom left.
fn slope(part: &PhysicsPart) -> Option<CommonSlope> {
    let series: Vec<&[f64]> = part
        .trials
        .iter()
        .map(|t| t.cover_times.as_slice())
        .collect();
    CommonSlope::fit(&series, SLOPE_COVERAGES)
}

/// The clock-free rows: how far along the unfinished coverage was, and the cover time's
/// slope over the run.
fn clock_free_rows(part: &PhysicsPart) -> Vec<Row> {
    let unfinished: Vec<f64> = part
        .trials
        .iter()
        .filter_map(unfinished_over_longest)
        .collect();
    vec![
        Row {
            quantity: "time the coverage in progress at the end had run / the trial's \
                       longest completed cover time"
                .into(),
            paper: "every coverage completes".into(),
            paper_value: None,
            measured: bootstrap::mean(&unfinished, "x"),
        },
        Row {
            quantity: "slope of the cover time over the coverages, per coverage as a share of \
                       the trial's mean cover time"
                .into(),
            paper: "constant with cleaning (Fig. 10's terrain)".into(),
            paper_value: Some(0.0),
            measured: slope(part).map(|f| super::terrain::percent(&f.estimate("per coverage"))),
        },
    ]
}

/// The factory's claims that need no clock, each with its tolerance: every coverage
/// completes (the one in progress at the end has run at most [`UNFINISHED_TOLERANCE`]
/// times the trial's longest, and every trial completed one), and the cover time does
/// not grow over the run (the 95 % CI of the mean relative slope reaches 0 or below).
fn clock_free_checks(part: &PhysicsPart) -> Vec<Check> {
    let n = part.trials.len();
    let stalled = (n > 0).then(|| {
        part.trials
            .iter()
            .filter(|t| unfinished_over_longest(t).is_none_or(|r| r > UNFINISHED_TOLERANCE))
            .count()
    });
    let worst = part
        .trials
        .iter()
        .filter_map(unfinished_over_longest)
        .fold(0.0, f64::max);
    vec![
        Check::on(
            &format!(
                "every coverage completes: in every trial the coverage in progress at the end \
                 has run at most {UNFINISHED_TOLERANCE}x the trial's longest cover time"
            ),
            stalled,
            |&k| k == 0,
            |&k| {
                format!(
                    "{k} of {n} trials with a coverage stalled or none completed (largest \
                     ratio {worst:.2}x)"
                )
            },
        ),
        not_growing(slope(part).as_ref()),
    ]
}

/// Significance level of the one-sided test that the cover time grows over the run:
/// 0.025, fixed before the check was first run. The test is Student's t on the trials'
/// common slope (H0: slope ≤ 0), whose critical value at this level is the t quantile of
/// the slope's two-sided 95 % interval, so the test rejects exactly when that interval
/// lies wholly above 0.
pub const GROWTH_ALPHA: f64 = 0.025;

/// Whether the cover time is not significantly growing: a one-sided t test of the
/// trials' common slope at [`GROWTH_ALPHA`]; without a fit (too few coverages for a
/// degree of freedom) the check is not decided.
fn not_growing(fit: Option<&CommonSlope>) -> Check {
    let claim = format!(
        "the cover time does not grow over the run: its slope per coverage not \
         significantly above 0 (one-sided t test of the trials' common slope, alpha = \
         {GROWTH_ALPHA})"
    );
    let Some(fit) = fit else {
        return Check::not_decided(
            &claim,
            Reason::TooFewTrials {
                n: 0,
                needed: Some(1),
            },
            format!("no trial with {SLOPE_COVERAGES} or more coverages"),
        );
    };
    let (t, critical) = (fit.t(), ant_core::stats::t_975(fit.df()));
    let lag1 = fit.lag1.map_or(String::new(), |r| {
        format!("; lag-1 autocorrelation of the deviations {}", fmt_num(r))
    });
    Check::on(
        &claim,
        Some(fit.estimate("per coverage")),
        |_| t <= critical,
        |e| {
            format!(
                "{} % of the cover time per coverage over {} coverages in {} trials; t = {} \
                 against {} (t quantile, {} degrees of freedom){lag1}",
                fmt_ci(&super::terrain::percent(e)),
                fit.coverages,
                fit.trials,
                if t.is_finite() {
                    fmt_num(t)
                } else {
                    format!("{t}")
                },
                fmt_num(critical),
                fit.df()
            )
        },
    )
}

/// The rows in TeamBots' clock as checks of their own: the journal's coverages in 85 h,
/// its mean cover time and that time over the ideal sweep, each beside ours and marked
/// [`NOT_COMPARABLE`], so they show in the checks without counting as passed or failed.
fn clock_bound_checks(m: &Measured, ideal: &IdealSweep, hours: f64) -> Vec<Check> {
    let ours = |e: Option<Estimate>, unit: &str| {
        e.map_or("not measured".to_string(), |e| {
            format!("{} {unit}", fmt_ci(&e))
        })
    };
    let clock =
        |claim: String, detail: String| Check::not_comparable(&claim, Scale::TeamBotsClock, detail);
    vec![
        clock(
            format!("coverages in {hours} h: the journal's {PAPER_COVERAGES} in 85 h"),
            format!(
                "ours {} in {hours} h of the physics' clock; the journal's in TeamBots' clock",
                ours(bootstrap::mean(&m.counts, "coverages"), "coverages")
            ),
        ),
        clock(
            format!("mean cover time: the journal's {PAPER_MEAN_MINUTES} min"),
            format!(
                "ours {} of the physics' clock; the journal's in TeamBots' clock",
                ours(m.per_coverage(&m.cover_minutes, "min"), "min")
            ),
        ),
        clock(
            format!(
                "mean cover time over the team's ideal sweep time ({:.1} min): the journal's {}",
                ideal.minutes(),
                fmt_num(ideal.paper_ratio())
            ),
            format!(
                "ours {}; the journal's is its minutes in TeamBots' clock over our ideal time",
                ours(ideal.ratios(m), "x")
            ),
        ),
    ]
}

/// What stuck means, how far the minutes compare, where the last of the floor lay, and
/// where robots got stuck.
fn notes(part: &PhysicsPart, quick: bool) -> Vec<String> {
    let mut notes = vec![
        format!(
            "Stuck: a robot whose net displacement over the world's stuck window stays below \
             the stuck distance (ant_sim::stuck); the count is of robots ever reported stuck, \
             and a robot stuck for good is one flagged for longer than {STUCK_LONG} s without \
             moving off."
        ),
        format!(
            "The journal's 35 coverages and 146.9 min are TeamBots' clock, which \"does not \
             correspond to actual time\" (paper VII), and the floor plan is ours: those rows \
             and their checks say \"{NOT_COMPARABLE}\", an outcome of their own that \
             neither passes nor fails. What is checked needs no clock, each with a tolerance \
             fixed before the run: no robot stuck in the whole run, every coverage completed \
             (the last one at most {UNFINISHED_TOLERANCE}x the longest before it when the run \
             ends), and the cover time's slope over the coverages not significantly above 0 \
             (one-sided t test, alpha = {GROWTH_ALPHA}). The slope is common to the trials \
             with {SLOPE_COVERAGES} or more coverages (each trial's cover times over their \
             mean, an intercept per trial), so it and the mean cover time rest on every \
             coverage, n counting coverages; the stuck and count rows rest on trials."
        ),
    ];
    if quick {
        notes.push(
            "--quick: one simulated hour completes no coverage, so only the stuck checks are \
             made."
                .to_string(),
        );
    }
    if let Some(tail) = tail_note(part) {
        notes.push(tail);
    }
    notes.extend(super::terrain::stuck_summary(part, SQUARE));
    notes
}

/// `e`, measured in seconds, in minutes.
fn minutes_of(e: &Estimate) -> Estimate {
    Estimate {
        value: e.value / 60.0,
        ci95: [e.ci95[0] / 60.0, e.ci95[1] / 60.0],
        ..e.clone()
    }
}

/// Where the last hundredth of the floor lay: the [`SQUARE`] m squares holding most of the
/// patches still uncovered when a coverage reached [`TAIL_PLACE`], over all trials.
fn tail_note(part: &PhysicsPart) -> Option<String> {
    let mut counts: std::collections::BTreeMap<(i64, i64), usize> = Default::default();
    let mut total = 0;
    for p in part.trials.iter().flat_map(|t| &t.tail_patches) {
        *counts
            .entry(((p[0] / SQUARE) as i64, (p[1] / SQUARE) as i64))
            .or_default() += 1;
        total += 1;
    }
    if total == 0 {
        return None;
    }
    let mut top: Vec<((i64, i64), usize)> = counts.into_iter().collect();
    top.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
    let listed: Vec<String> = top
        .iter()
        .take(TAIL_SQUARES)
        .map(|&((x, y), k)| {
            format!(
                "x {}-{} m, y {}-{} m: {:.0} %",
                x as f64 * SQUARE,
                (x + 1) as f64 * SQUARE,
                y as f64 * SQUARE,
                (y + 1) as f64 * SQUARE,
                100.0 * k as f64 / total as f64
            )
        })
        .collect();
    let share: usize = top.iter().take(TAIL_SQUARES).map(|e| e.1).sum();
    Some(format!(
        "Where the cover time goes: the patches still uncovered when a coverage reached {:.0} % \
         lay mostly in a few {SQUARE} m squares ({} of the {} squares with any hold {:.0} % of \
         them): {}. Compare them with the floor plan (worlds/factory-25x25.toml): its storage \
         room and offices lie behind narrow doors, the corridor between the production \
         lines is long and narrow.",
        100.0 * TAIL_PLACE,
        TAIL_SQUARES.min(top.len()),
        top.len(),
        100.0 * share as f64 / total as f64,
        listed.join("; ")
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn trial(cover_times: &[f64], end_time: f64) -> PhysicsTrial {
        let mut t = crate::experiments::terrain::tests::trial(&[], &[], end_time);
        t.cover_times = cover_times.to_vec();
        t
    }

    fn fit(series: &[&[f64]]) -> Option<CommonSlope> {
        CommonSlope::fit(series, SLOPE_COVERAGES)
    }

    #[test]
    fn no_trial_long_enough_leaves_the_growth_check_undecided() {
        let none = not_growing(fit(&[&[100.0, 120.0]]).as_ref());
        assert!(matches!(
            none.verdict,
            super::super::report::Verdict::NotDecided { .. }
        ));
        let flat =
            not_growing(fit(&[&[100.0, 110.0, 90.0, 100.0], &[95.0, 105.0, 100.0]]).as_ref());
        assert_eq!(flat.passed(), Some(true), "{}", flat.detail);
    }

    #[test]
    fn the_growth_test_is_one_sided_at_its_alpha() {
        // Common slope 1/22 of the mean per coverage, t = √3 = 1.73 at 3 degrees of
        // freedom: below t(0.975, 3) = 3.182, so not significantly growing.
        let gentle = fit(&[&[10.0, 11.0, 12.0], &[12.0, 12.0, 12.0]]);
        let c = not_growing(gentle.as_ref());
        assert_eq!(c.passed(), Some(true));
        assert!(
            c.detail
                .contains("t = 1.73 against 3.18 (t quantile, 3 degrees of freedom)"),
            "{}",
            c.detail
        );
        assert!(
            c.detail.contains("over 6 coverages in 2 trials"),
            "{}",
            c.detail
        );
        // A clear rise fails, a fall of the same size passes (one-sided: only growth fails).
        let rise: [&[f64]; 3] = [
            &[100.0, 120.0, 140.0, 165.0],
            &[90.0, 115.0, 130.0, 150.0],
            &[110.0, 125.0, 150.0, 170.0],
        ];
        let fall: Vec<Vec<f64>> = rise
            .iter()
            .map(|y| y.iter().rev().copied().collect())
            .collect();
        let fall: Vec<&[f64]> = fall.iter().map(Vec::as_slice).collect();
        assert_eq!(not_growing(fit(&rise).as_ref()).passed(), Some(false));
        assert_eq!(not_growing(fit(&fall).as_ref()).passed(), Some(true));
        // Exact lines have no spread: the sign alone decides.
        assert_eq!(
            not_growing(fit(&[&[10.0, 11.0, 12.0]]).as_ref()).passed(),
            Some(false)
        );
        assert_eq!(
            not_growing(fit(&[&[5.0, 5.0, 5.0]]).as_ref()).passed(),
            Some(true)
        );
    }

    #[test]
    fn clock_bound_rows_are_checks_that_neither_pass_nor_fail() {
        let timed = |cover: &[f64], end| {
            let mut t = trial(cover, end);
            t.tail_start = cover.iter().map(|c| 0.9 * c).collect();
            t
        };
        let part = crate::experiments::terrain::tests::part(
            "f",
            vec![
                timed(&[6000.0, 6600.0], 13_000.0),
                timed(&[5400.0, 6000.0, 6600.0], 19_000.0),
            ],
        );
        let m = Measured::of(&part);
        let ideal = IdealSweep {
            area: 500.0,
            robots: 10,
            width: 0.4,
            speed: 0.25,
        };
        let c = clock_bound_checks(&m, &ideal, 85.0);
        assert_eq!(c.len(), 3);
        for check in &c {
            assert_eq!(
                check.verdict,
                super::super::report::Verdict::NotComparable {
                    scale: Scale::TeamBotsClock
                }
            );
            assert_eq!(check.passed(), None);
            assert_eq!(check.reason(), None);
        }
        // Ours beside the journal's: 2.5 coverages, 102.5 min, over the 8.33 min ideal time.
        assert!(
            c[0].claim.contains("the journal's 35 in 85 h"),
            "{}",
            c[0].claim
        );
        assert!(c[0].detail.starts_with("ours 2.50 ["), "{}", c[0].detail);
        // The mean cover time is over the five coverages: 6120 s.
        assert!(c[1].detail.starts_with("ours 102.0 ["), "{}", c[1].detail);
        assert!(
            c[2].claim.contains("(8.3 min): the journal's 17.63"),
            "{}",
            c[2].claim
        );
        let text = serde_json::to_string(&c[0]).unwrap();
        assert!(
            text.contains(
                r#""verdict":{"outcome":"not-comparable","scale":{"kind":"teambots-clock"}}"#
            ),
            "{text}"
        );
        let back: Check = serde_json::from_str(&text).unwrap();
        assert_eq!(back, c[0]);
    }

    #[test]
    fn clock_free_checks_catch_a_stalled_coverage_and_a_growing_cover_time() {
        let part = |trials| crate::experiments::terrain::tests::part("f", trials);
        // Flat cover times, the last coverage well under way: both pass.
        let flat = part(vec![
            trial(&[100.0, 110.0, 90.0, 100.0], 450.0),
            trial(&[95.0, 105.0, 100.0, 100.0], 420.0),
            trial(&[105.0, 95.0, 100.0, 100.0], 480.0),
        ]);
        let c = clock_free_checks(&flat);
        assert_eq!(
            [c[0].passed(), c[1].passed()],
            [Some(true), Some(true)],
            "{c:?}"
        );
        // A coverage in progress for 3x the longest one: stalled.
        let stalled = part(vec![
            trial(&[100.0, 110.0, 90.0, 100.0], 450.0),
            trial(&[100.0, 100.0, 100.0], 300.0 + 330.0),
        ]);
        let c = clock_free_checks(&stalled);
        assert_eq!(c[0].passed(), Some(false));
        assert!(c[0].detail.starts_with("1 of 2 trials"), "{}", c[0].detail);
        // No coverage at all fails too.
        assert_eq!(
            clock_free_checks(&part(vec![trial(&[], 100.0)]))[0].passed(),
            Some(false)
        );
        // Cover times growing in every trial: the slope's CI lies above 0.
        let growing = part(vec![
            trial(&[100.0, 120.0, 140.0, 160.0], 600.0),
            trial(&[90.0, 115.0, 130.0, 150.0], 560.0),
            trial(&[110.0, 125.0, 150.0, 170.0], 630.0),
        ]);
        let c = clock_free_checks(&growing);
        assert_eq!(c[1].passed(), Some(false), "{}", c[1].detail);
    }
}
