//! `regular` (paper VI-A, Fig. 7): the simulated Pebbles in the paper's obstacle-free
//! 2 x 2.5 m arena. The paper's robot covered it in 320 s, then needed 329 s and 489 s for
//! the second and third coverages, slower "because the terrain gets saturated with
//! trails"; Fig. 7 shows the covered area rising fast at first and slowly at the end.
//!
//! The absolute seconds belong to the physical robot; they are the calibration target of
//! the default robot parameters (DESIGN section 7), reported here, never forced.

use super::arena::{self, CALIBRATION_BAND, MAX_TIME, SAMPLING, WORLD};
use super::bootstrap::{self, CensoredMedian};
use super::physics_part::{PhysicsPart, PhysicsSetup};
use super::report::{Check, Corner, Estimate, Figure, Parameter, Reference, Report, Row, fmt_ci};
use super::{Context, ExperimentError, spec};

/// The paper's cover times of coverages 1-3, seconds (VI-A).
pub const PAPER_COVER_TIMES: [f64; 3] = [320.0, 329.0, 489.0];

/// Trials: each is one seeded robot run (sensor noise and ink vary between trials, the
/// start pose does not); a few seconds of CPU each for three coverages.
pub const TRIALS: u64 = 200;

/// Time cap per trial in `--quick`, seconds: about ten times the paper's three coverages.
pub const QUICK_MAX_TIME: f64 = 3000.0;

/// Trials in `--quick`.
pub const QUICK_TRIALS: u64 = 6;

/// Coverages timed per trial (the paper times three).
pub const COVERAGES: usize = 3;

/// Runs the experiment.
pub fn run(ctx: &Context) -> Result<Report, ExperimentError> {
    let spec = spec("regular")?;
    let trials = ctx.trials_or(TRIALS, QUICK_TRIALS);
    // A robot that gets stuck runs to the cap; the quick version caps sooner.
    let max_time = if ctx.quick { QUICK_MAX_TIME } else { MAX_TIME };
    let setup = PhysicsSetup {
        world: ctx.world(WORLD)?,
        coverages: COVERAGES,
        max_time,
        sample: Some(SAMPLING),
        stop_when: None,
    };
    let part = PhysicsPart::run(ctx, "simulated Pebbles", &setup, trials)?;
    let m = Measured::of(&part, ctx.seed);
    let mut r = Report::new(
        spec,
        "Regular coverage of the 2 x 2.5 m arena".to_string(),
        ctx.settings(trials),
        figure(spec.name, &part, m.first().as_ref()),
    );
    r.parameters = vec![
        Parameter::new("world", WORLD, "the paper's arena (VI-A)"),
        Parameter::new(
            "coverages",
            COVERAGES,
            "the paper times three (one in --quick)",
        ),
        Parameter::new("max_time", format!("{max_time} s"), "cap per trial"),
    ];
    r.rows = rows(&part, &m, max_time);
    r.checks = checks(&part, &m);
    r.series = vec![part.fraction_series()];
    r.notes = notes(&part);
    r.set_missing(part.missing().into_iter().collect());
    Ok(r)
}

/// What the trials measured beyond their cover times.
struct Measured {
    /// Median cover time of each coverage the paper times, seconds, the trials that did
    /// not complete it counted as slower than the time they spent on it.
    covers: Vec<Option<CensoredMedian>>,
    /// Median coverage 3 over median coverage 1, paired by trial.
    ratio: Option<CensoredMedian>,
}

impl Measured {
    /// Median first cover time.
    fn first(&self) -> Option<Estimate> {
        self.covers
            .first()
            .and_then(Option::as_ref)
            .and_then(|m| m.estimate("s"))
    }

    fn cover(&self, i: usize) -> Option<&CensoredMedian> {
        self.covers.get(i).and_then(Option::as_ref)
    }

    fn of(part: &PhysicsPart, seed: u64) -> Self {
        Self {
            covers: (1..=COVERAGES)
                .map(|i| {
                    bootstrap::censored_median(
                        &part.observed(i),
                        &mut bootstrap::rng(seed, 10 + i as u64),
                    )
                })
                .collect(),
            ratio: paired(part, 3, 1, seed),
        }
    }
}

/// The paper's cover times beside ours, the slowdown of coverage 3, stuck and unfinished
/// trials.
fn rows(part: &PhysicsPart, m: &Measured, max_time: f64) -> Vec<Row> {
    let mut rows = Vec::new();
    for (i, paper) in PAPER_COVER_TIMES.iter().enumerate().take(COVERAGES) {
        rows.push(Row {
            quantity: format!("cover time, coverage {}", i + 1),
            paper: format!("{paper} s"),
            paper_value: Some(*paper),
            measured: m.cover(i).and_then(|c| c.estimate("s")),
        });
        rows.push(Row {
            quantity: format!("trials completing coverage {}", i + 1),
            paper: "all".into(),
            paper_value: Some(100.0),
            measured: bootstrap::proportion(
                part.trials.len() - part.not_completed(i + 1),
                part.trials.len(),
            ),
        });
    }
    let n = part.trials.len();
    rows.extend([
        Row {
            quantity: "coverage 3 / coverage 1".into(),
            paper: format!("{:.2}x", PAPER_COVER_TIMES[2] / PAPER_COVER_TIMES[0]),
            paper_value: Some(PAPER_COVER_TIMES[2] / PAPER_COVER_TIMES[0]),
            measured: m.ratio.as_ref().and_then(|r| r.estimate("x")),
        },
        Row {
            quantity: "trials in which the robot got stuck".into(),
            paper: "none (it never got stuck)".into(),
            paper_value: Some(0.0),
            measured: bootstrap::proportion(part.trials_with_stuck(), n),
        },
        Row {
            quantity: format!("trials not completing coverage 1 in {max_time} s"),
            paper: "none".into(),
            paper_value: Some(0.0),
            measured: bootstrap::proportion(part.not_completed(1), n),
        },
    ]);
    rows
}

/// Every trial completes, the first cover time is in the calibration band, the third
/// coverage is slower than the first, and the paper's later cover times.
fn checks(part: &PhysicsPart, m: &Measured) -> Vec<Check> {
    let lo = PAPER_COVER_TIMES[0] * (1.0 - CALIBRATION_BAND);
    let hi = PAPER_COVER_TIMES[0] * (1.0 + CALIBRATION_BAND);
    vec![
        Check::on(
            "every trial completes the first coverage",
            (!part.trials.is_empty()).then_some(part.not_completed(1)),
            |&n| n == 0,
            |n| format!("{n} of {} trials did not", part.trials.len()),
        ),
        arena::band_check(
            &format!(
                "first cover time within ±{:.0} % of the paper's 320 s (calibration target): \
                 the median's 95 % CI inside the band",
                CALIBRATION_BAND * 100.0
            ),
            m.cover(0),
            [lo, hi],
            " s",
        ),
        arena::above_check(
            "trails saturate: coverage 3 slower than coverage 1 (median ratio's 95 % CI \
             above 1)",
            m.ratio.as_ref(),
            1.0,
            |r| format!("coverage 3 / coverage 1 = {r}"),
        ),
        arena::magnitude_check(
            "cover time, coverage 2",
            PAPER_COVER_TIMES[1],
            " s",
            m.cover(1),
        ),
        arena::magnitude_check(
            "cover time, coverage 3",
            PAPER_COVER_TIMES[2],
            " s",
            m.cover(2),
        ),
        arena::magnitude_check(
            "coverage 3 / coverage 1",
            (PAPER_COVER_TIMES[2] / PAPER_COVER_TIMES[0] * 100.0).round() / 100.0,
            "x",
            m.ratio.as_ref(),
        ),
    ]
}

/// The covered fraction of the first coverage against time, with the paper's 320 s.
fn figure(name: &str, part: &PhysicsPart, first: Option<&Estimate>) -> Figure {
    let caption = format!(
        "Covered fraction of the 2 x 2.5 m arena during the first coverage vs time, mean over \
         {} trials of the simulated Pebbles with a shaded 95 % CI band (a finished trial \
         counts as 100 %); the dashed line is the paper's 320 s.{}",
        part.trials.len(),
        first
            .map(|e| format!(" Measured first cover time: {} s.", fmt_ci(e)))
            .unwrap_or_default()
    );
    let mut figure = Figure::bands(name, caption, "time (s)", "covered (%)");
    figure.references = vec![Reference::vertical(PAPER_COVER_TIMES[0], "paper: 320 s")];
    figure.legend = Corner::LowerRight;
    figure
}

/// What coverage counts and whose seconds these are, and where robots got stuck.
fn notes(part: &PhysicsPart) -> Vec<String> {
    let mut notes = vec![
        "Coverage counts the patches swept by the robot's body (5 cm patches), except those \
         within the world's wall margin of a wall (the paper: \"except for patches close to \
         walls\"); see worlds/arena-2x2.5.toml."
            .to_string(),
        "Simulated seconds of our robot model, not the physical robot's: the paper's seconds \
         are the target the default robot parameters are calibrated to. Trials differ by \
         their seed (IR noise, ink), not by the start pose, which is the world's corner."
            .to_string(),
    ];
    notes.extend(super::terrain::stuck_summary(
        part,
        super::terrain::SMALL_ROOM_SQUARE,
    ));
    notes
}

/// Median cover time of coverage `a` over that of coverage `b` (`a` > `b`), paired by
/// trial, over the trials that began coverage `a` (and so completed `b`).
fn paired(part: &PhysicsPart, a: usize, b: usize, seed: u64) -> Option<CensoredMedian> {
    let began: Vec<usize> = (0..part.trials.len())
        .filter(|&i| part.trials[i].cover_times.len() + 1 >= a.max(b))
        .collect();
    let pick = |k: usize| -> Vec<ant_core::stats::Observed> {
        let all = part.observed_all(k);
        began.iter().filter_map(|&i| all[i]).collect()
    };
    bootstrap::median_ratio(&pick(a), &pick(b), true, &mut bootstrap::rng(seed, 10))
}
