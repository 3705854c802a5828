//! `factory` (paper VIII, Fig. 11, and the journal's figures): ten simulated ant robots
//! with the cleaning method on a 25 x 25 m factory floor with two production lines, office
//! rooms and narrow passages, for 85 hours. The paper: no robot got stuck; the journal: the
//! floor was covered 35 times, 146.9 minutes per coverage on average.

use super::bootstrap;
use super::physics_part::{PhysicsPart, PhysicsSetup, TAIL_PLACE, TAIL_START};
use super::report::Estimate;
use super::report::{Check, Figure, Parameter, Point, Reference, Report, Row, Series, fmt_ci};
use super::{Context, ExperimentError, spec};

/// The bundled factory floor (ten robots, cleaning on).
pub const WORLD: &str = "factory-25x25";

/// The paper's duration, seconds (85 hours).
pub const DURATION: f64 = 85.0 * 3600.0;

/// The journal's number of coverages in 85 hours.
pub const PAPER_COVERAGES: f64 = 35.0;

/// The journal's mean cover time, minutes.
pub const PAPER_MEAN_MINUTES: f64 = 146.9;

/// How far the coverages in 85 h, the mean cover time and the clock-free ratio may lie
/// from the journal's and still match: a factor of 2 either way (the CI of the mean
/// overlapping `[paper / 2, paper · 2]`). The floor plan is our reconstruction of Fig. 11
/// (the paper gives no dimensions) and the minutes are TeamBots' clock, so only the order
/// of magnitude is a claim. Fixed before the checks were first run.
pub const FACTORY_TOLERANCE: f64 = 2.0;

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
    r.rows = rows(&part, &m, hours, ctx.quick);
    r.rows.insert(2, ideal.row(&m));
    r.checks = checks(&m, part.trials.len(), part.trials_with_stuck());
    r.checks.extend(magnitude_checks(&m, &ideal, ctx.quick));
    r.series = vec![minutes(&part)];
    r.notes = notes(&part);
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

    /// Mean cover time over the ideal sweep time, per trial.
    fn ratios(&self, m: &Measured) -> Option<Estimate> {
        let r: Vec<f64> = m.means.iter().map(|t| t / self.minutes()).collect();
        bootstrap::mean(&r, "x")
    }

    fn row(&self, m: &Measured) -> Row {
        Row {
            quantity: "mean cover time / the team's ideal sweep time (area / (robots x width x \
                       speed))"
                .into(),
            paper: format!(
                "{} (journal's 146.9 min over the same ideal time)",
                super::report::fmt_num(self.paper_ratio())
            ),
            paper_value: Some(self.paper_ratio()),
            measured: self.ratios(m),
        }
    }

    fn note(&self) -> String {
        format!(
            "Clock-free ratio: the ideal sweep time is the coverable area ({:.0} m²) over \
             {} robots x {} m body width x {} m/s top speed = {:.1} min, every robot sweeping \
             new floor all the time. The journal's ratio takes the same ideal time, which \
             assumes TeamBots' Pebbles had our robot's width and speed in TeamBots' seconds and \
             a floor of our area (the paper gives none of these): with those assumptions it \
             is the journal's minutes rescaled, and its check agrees with the mean cover \
             time's.",
            self.area,
            self.robots,
            self.width,
            self.speed,
            self.minutes()
        )
    }
}

/// The journal's coverages in 85 h, its mean cover time and its clock-free ratio, each
/// within [`FACTORY_TOLERANCE`] (not in `--quick`, whose hour has no coverage).
fn magnitude_checks(m: &Measured, ideal: &IdealSweep, quick: bool) -> Vec<Check> {
    let t = FACTORY_TOLERANCE;
    let within = |what: &str, paper: f64, unit: &str, e: Option<Estimate>| {
        let (lo, hi) = (paper / t, paper * t);
        let claim = format!(
            "{what}: the journal's {}{unit}, CI overlapping [{}, {}]{unit}",
            super::report::fmt_num(paper),
            super::report::fmt_num(lo),
            super::report::fmt_num(hi)
        );
        if quick {
            return Check::not_decided(
                &claim,
                super::report::Reason::NotApplicable,
                "not evaluated in --quick: one hour is less than one coverage".into(),
            );
        }
        Check::on(
            &claim,
            e,
            |e| e.ci95[1] >= lo && e.ci95[0] <= hi,
            |e| format!("{}{unit}", fmt_ci(e)),
        )
    };
    vec![
        within(
            "coverages in 85 h",
            PAPER_COVERAGES,
            "",
            bootstrap::mean(&m.counts, "coverages"),
        ),
        within(
            "mean cover time",
            PAPER_MEAN_MINUTES,
            " min",
            bootstrap::mean(&m.means, "min"),
        ),
        within(
            "mean cover time / ideal sweep time",
            ideal.paper_ratio(),
            "x",
            ideal.ratios(m),
        ),
    ]
}

/// What the trials measured, one value per trial.
struct Measured {
    /// Coverages completed.
    counts: Vec<f64>,
    /// Mean cover time, minutes (trials with a coverage).
    means: Vec<f64>,
    /// Robots ever reported stuck.
    stuck: Vec<f64>,
    /// Robots still stuck at the end, and the longest stuck episode, seconds.
    episodes: Vec<(usize, f64)>,
    /// Trials with a robot stuck for over [`STUCK_LONG`].
    stuck_long: usize,
    /// Mean time to [`TAIL_START`] of the floor, minutes.
    to_95: Vec<f64>,
    /// Share of the cover time spent after [`TAIL_START`], %.
    tail_share: Vec<f64>,
}

impl Measured {
    fn of(part: &PhysicsPart) -> Self {
        let counts: Vec<f64> = part
            .trials
            .iter()
            .map(|t| t.cover_times.len() as f64)
            .collect();
        let means: Vec<f64> = part
            .trials
            .iter()
            .filter(|t| !t.cover_times.is_empty())
            .map(|t| t.cover_times.iter().sum::<f64>() / t.cover_times.len() as f64 / 60.0)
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
            means,
            stuck,
            episodes,
            stuck_long,
            to_95,
            tail_share,
        }
    }
}

/// Per trial with a coverage: the mean time to 95 % of the floor, minutes, and the share
/// of the cover time after it, %.
fn tails(part: &PhysicsPart) -> (Vec<f64>, Vec<f64>) {
    let (mut to_95, mut tail_share) = (Vec::new(), Vec::new());
    for t in part.trials.iter().filter(|t| !t.cover_times.is_empty()) {
        let k = t.cover_times.len();
        let reach: f64 = t.tail_start[..k].iter().sum::<f64>() / k as f64;
        let cover: f64 = t.cover_times.iter().sum::<f64>() / k as f64;
        to_95.push(reach / 60.0);
        tail_share.push(100.0 * (1.0 - reach / cover));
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
fn rows(part: &PhysicsPart, m: &Measured, hours: f64, quick: bool) -> Vec<Row> {
    let n = part.trials.len();
    vec![
        Row {
            quantity: format!("coverages completed in {hours} h"),
            paper: "35 (journal)".into(),
            paper_value: (!quick).then_some(PAPER_COVERAGES),
            measured: bootstrap::mean(&m.counts, "coverages"),
        },
        Row {
            quantity: "mean cover time".into(),
            paper: "146.9 min (journal)".into(),
            paper_value: Some(PAPER_MEAN_MINUTES),
            measured: bootstrap::mean(&m.means, "min"),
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
            measured: bootstrap::mean(&m.to_95, "min"),
        },
        Row {
            quantity: format!(
                "share of the cover time spent on the last {:.0} % of the floor",
                100.0 * (1.0 - TAIL_START)
            ),
            paper: "not given".into(),
            paper_value: None,
            measured: bootstrap::mean(&m.tail_share, "%"),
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
fn checks(m: &Measured, n: usize, with_stuck: usize) -> Vec<Check> {
    vec![
        Check::on(
            "no robot gets stuck",
            (n > 0).then_some(with_stuck),
            |&k| k == 0,
            |k| format!("{k} of {n} trials had a stuck robot"),
        ),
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

/// What stuck means, how far the minutes compare, where the last of the floor lay, and
/// where robots got stuck.
fn notes(part: &PhysicsPart) -> Vec<String> {
    let mut notes = vec![
        format!(
            "Stuck: a robot whose net displacement over the world's stuck window stays below \
             the stuck distance (ant_sim::stuck); the count is of robots ever reported stuck, \
             and a robot stuck for good is one flagged for longer than {STUCK_LONG} s without \
             moving off."
        ),
        "The journal's 146.9 min are TeamBots' clock, which \"does not correspond to actual \
         time\" (paper VII), and the floor plan is ours, so the minutes compare only roughly; \
         the number of coverages in 85 h scales with them."
            .to_string(),
    ];
    if let Some(tail) = tail_note(part) {
        notes.push(tail);
    }
    if let Some(stuck) = part.stuck_note() {
        notes.push(stuck);
    }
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
