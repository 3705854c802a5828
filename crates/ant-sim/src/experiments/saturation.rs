//! `saturation` (paper VII, Fig. 9): the simulated Pebbles covering the obstacle-free 10 x
//! 10 m terrain again and again without cleaning. The terrain saturates with trails, the
//! cover time grows, peaks, and "the behavior of the simulated Pebbles degrades to a random
//! walk, resulting in a cover time that is 40 times larger than the initial cover time".
//! The paper "verified the cover time of a random walk by saturating the terrain with
//! trails": the second part here starts on a terrain filled with ink
//! ([`crate::command::Command::FillTrails`]).
//!
//! A physics coverage of 10 x 10 m takes hours of simulated time, so the trials run within
//! a simulated-time budget, and a trial whose coverage in progress has not gained a patch
//! for [`STALL_TIME`] stops early: that coverage has stalled, and where its remaining
//! patches lie says why. `--quick` runs the same on the small arena.
use crate::trail::TrailKind;

use super::bootstrap;
use super::peak::Peak;
use super::physics_part::{PhysicsPart, PhysicsTrial, RunOptions};
use super::report::{
    Check, Estimate, Figure, Findings, NOT_COMPARABLE, Parameter, Point, Reason, Reference, Report,
    Row, Series, Verdict, above, equivalence, fmt_ci, fmt_num,
};
use super::{Context, ExperimentError, spec, terrain};

/// Its findings, defined with the report that carries them.
pub use super::report::SaturationFindings;

/// How far the saturated level may lie from the paper's [`PAPER_GROWTH`] and still match:
/// a factor of 2 either way, fixed when the check was written and not to be widened after a
/// run. The paper reads its "40 times" off one curve of one simulated robot, so only the order of magnitude is a
/// claim; the check passes when the 95 % CI of the measured ratio lies inside
/// `[PAPER_GROWTH / 2, PAPER_GROWTH · 2]`, fails when it lies wholly outside, and is not
/// decided when it straddles an edge.
pub const GROWTH_TOLERANCE: f64 = 2.0;

/// The paper's settled cover time over the first (VII: "40 times larger").
pub const PAPER_GROWTH: f64 = 40.0;

/// How far the later coverages' level may lie from the random-walk level (the cover time
/// on a terrain saturated from the start) and still be "settled there": a factor of 1.5
/// either way, at both ends of the ratio's 95 % CI. The paper says the curve reduces to
/// the random walk's cover time "at which point the cover time does not change any
/// longer"; a level half as large again is a different level. A CI merely containing 1
/// would pass any run with a handful of trials, so the check asks the whole CI to lie
/// within the band.
pub const SETTLE_TOLERANCE: f64 = 1.5;

/// Trials of the run from a clean terrain: 20, so that every row rests on n ≥ 20; each
/// takes under a minute of CPU with drops.
pub const TRIALS: u64 = 20;

/// Trials of the reference run on a terrain saturated from the start: 20, as many as from
/// a clean terrain, since the settled level is measured against it.
pub const REFERENCE_TRIALS: u64 = 20;

/// Simulated time cap per trial, seconds: about 50 first cover times (~15 000 s), past
/// the paper's 40x level; trials that stall stop long before.
pub const MAX_TIME: f64 = 8.0e5;

/// Simulated time cap of a reference trial, seconds: 40 first cover times, the time one
/// coverage takes at the paper's random-walk level.
pub const REFERENCE_MAX_TIME: f64 = 6.0e5;

/// A coverage that has not gained a single patch for this long has stalled, seconds:
/// about 17 first cover times. Covering the last patches of a terrain the robot moves all
/// over takes nothing like it — the robot crosses the 10 m terrain in under a minute — so
/// a coverage that gets nowhere for this long is one the robot's motion cannot finish.
pub const STALL_TIME: f64 = 2.5e5;

/// [`STALL_TIME`] in `--quick`, seconds (about 8 first cover times of the arena).
pub const QUICK_STALL_TIME: f64 = 2000.0;

/// Coverages per trial in `--quick` (the full version runs until its time budget).
pub const QUICK_COVERAGES: usize = 8;

/// Runs the experiment.
pub fn run(ctx: &Context) -> Result<Report, ExperimentError> {
    let spec = spec("saturation")?;
    let budget = Budget::of(ctx);
    let stall = RunOptions {
        stall_time: Some(budget.stall_time),
        ..RunOptions::default()
    };
    let part = PhysicsPart::run_with(
        ctx,
        "simulated Pebbles, no cleaning",
        &terrain::setup(ctx, false, budget.coverages, budget.max_time)?,
        stall,
        budget.trials,
    )?;
    let reference = PhysicsPart::run_with(
        ctx,
        "terrain saturated from the start",
        &terrain::setup(ctx, false, 1, budget.ref_max_time)?,
        RunOptions {
            initial_darkness: Some(1.0),
            ..stall
        },
        budget.ref_trials,
    )?;
    let world = terrain::setup(ctx, false, 1, 1.0)?.world;
    let m = Measured::of(&part, &reference, Placement::of(world.patches()), ctx.seed);
    let mut r = Report::new(
        spec,
        format!(
            "Saturation without cleaning on the {}",
            terrain::described(ctx)
        ),
        ctx.settings(budget.trials),
        figure(spec.name, ctx, &m, part.trials.len(), budget.max_time),
    );
    r.parameters = parameters(ctx, &budget);
    r.parameters.push(ctx.trail_parameter());
    r.rows = growth_rows(&m, ctx.quick);
    r.rows.extend(stall_rows(&part, &m, budget.stall_time));
    r.rows
        .extend(reference_rows(&reference, &m, budget.ref_max_time));
    r.checks = checks(&m);
    r.checks.push(terrain::no_stuck_check(&[&part, &reference]));
    r.series = vec![part.cover_time_series()];
    r.series.extend(unfinished_series(&part));
    let kind = world.spec().trail.kind();
    r.notes = notes(&part, &reference, &m.place, budget.stall_time, kind);
    let square = terrain::stuck_square(ctx);
    r.notes.extend(terrain::stuck_summary(&part, square));
    r.notes.extend(terrain::stuck_summary(&reference, square));
    if let Some(note) = world
        .spec()
        .trail
        .proximeters()
        .and_then(|p| level_note(&m, world.spec().robot.track_slip, p.miss))
    {
        r.notes.push(note);
    }
    r.findings = Some(Findings::Saturation(SaturationFindings {
        saturation_index: m.onset.clone(),
        peaked: m.growth.peaked_before_end(),
        stalled: m.stalled.clone(),
    }));
    let mut missing: Vec<String> = part.missing().into_iter().collect();
    missing.extend(reference.missing());
    r.set_missing(missing);
    Ok(r)
}

/// Trials, time caps, stall time and coverages of the two parts.
struct Budget {
    /// Trials from a clean terrain.
    trials: u64,
    /// Trials on a terrain saturated from the start.
    ref_trials: u64,
    /// Time cap of a trial from a clean terrain, seconds.
    max_time: f64,
    /// Time cap of a reference trial, seconds.
    ref_max_time: f64,
    /// A coverage without a new patch for this long has stalled, seconds.
    stall_time: f64,
    /// Coverages per trial from a clean terrain.
    coverages: usize,
}

impl Budget {
    fn of(ctx: &Context) -> Self {
        let (max_time, ref_max_time, stall_time, coverages) = if ctx.quick {
            let t = terrain::QUICK_MAX_TIME;
            (t, t, QUICK_STALL_TIME, QUICK_COVERAGES)
        } else {
            (MAX_TIME, REFERENCE_MAX_TIME, STALL_TIME, usize::MAX)
        };
        Self {
            trials: ctx.trials_or(TRIALS, terrain::QUICK_TRIALS),
            ref_trials: ctx.trials_or(REFERENCE_TRIALS, terrain::QUICK_TRIALS),
            max_time,
            ref_max_time,
            stall_time,
            coverages,
        }
    }
}

/// What the two parts measured.
struct Measured {
    /// How each trial's cover time grew.
    growth: Growth,
    /// Mean first cover time from a clean terrain, seconds.
    first: Option<Estimate>,
    /// Coverages completed, per trial.
    completed: Vec<f64>,
    /// Where the patches lie.
    place: Placement,
    /// Per trial with patches left, their mean distance from the centre, metres.
    hole: Vec<f64>,
    /// Reference trials that completed a coverage.
    ref_completed: usize,
    /// Their cover times, seconds.
    ref_cover: Vec<f64>,
    /// The reference cover time over the first from a clean terrain (only if every
    /// reference trial completed one).
    ref_over_first: Option<Estimate>,
    /// The peak of the mean cover-time curve.
    peak: Option<Peak>,
    /// Where the mean curve saturates (its peak if prominent, else where it reaches its
    /// settled level), coverage index.
    onset: Option<Estimate>,
    /// The later half's mean cover time over the random-walk level.
    late_over_rw: Option<Estimate>,
    /// The later half's mean cover time, seconds (per trial with enough coverages).
    late: Option<Estimate>,
    /// The random-walk level from below, when some reference trials did not finish.
    rw_floor: Option<Floor>,
    /// The settled level over the first cover time: per trial with four coverages, the
    /// mean cover time of the later half of its coverages over its first.
    settled_over_first: Option<Estimate>,
    /// Trials from a clean terrain whose coverage stalled, %.
    stalled: Option<Estimate>,
    /// Trials from a clean terrain cut short: fewer than [`SETTLED_COVERAGES`] coverages
    /// completed (their coverage in progress stalled or ran out of time), so they have no
    /// settled level and are left out of it, of the peak's curve beyond their last
    /// coverage and of the later half's mean. Their unfinished cover times are long, so
    /// leaving them out can only lower those levels.
    cut_short: usize,
}

impl Measured {
    fn of(part: &PhysicsPart, reference: &PhysicsPart, place: Placement, seed: u64) -> Self {
        let first = bootstrap::mean(&part.column(1), "s");
        let ref_completed = reference
            .trials
            .iter()
            .filter(|t| !t.cover_times.is_empty())
            .count();
        let all_completed = ref_completed == reference.trials.len();
        let ref_cover = reference.column(1);
        let ref_over_first = first
            .as_ref()
            .and_then(|_| {
                bootstrap::ratio_of_means(
                    &ref_cover,
                    &part.column(1),
                    &mut bootstrap::rng(seed, 1),
                    "x",
                )
            })
            .filter(|_| all_completed);
        // The random-walk level is the saturated-from-start cover time only if every
        // reference trial finished one; otherwise the peak has nothing to stand above.
        let rw_level: &[f64] = if all_completed { &ref_cover } else { &[] };
        let curve: Vec<&[f64]> = part
            .cover_times()
            .into_iter()
            .filter(|t| !t.is_empty())
            .collect();
        let late = later_half_means(&curve);
        Self {
            growth: Growth::of(part),
            completed: part
                .trials
                .iter()
                .map(|t| t.cover_times.len() as f64)
                .collect(),
            hole: place.hole_distances(part),
            place,
            ref_completed,
            ref_over_first,
            peak: Peak::of(&curve, rw_level, seed, "s"),
            onset: super::peak::saturation_estimate(&curve, seed),
            late_over_rw: bootstrap::ratio_of_means(
                &late,
                rw_level,
                &mut bootstrap::rng(seed, 2),
                "x",
            ),
            settled_over_first: bootstrap::mean(&settled_over_first(&curve), "x"),
            late: bootstrap::mean(&late, "s"),
            rw_floor: (!all_completed).then(|| Floor::of(reference)).flatten(),
            stalled: bootstrap::proportion(part.stalled(), part.trials.len()),
            cut_short: cut_short(part),
            first,
            ref_cover,
        }
    }
}

/// Fewest completed coverages a trial needs for its settled level (the mean of the later
/// half of them): four, so that the later half is not the last coverage alone.
pub const SETTLED_COVERAGES: usize = 4;

/// Trials of `part` with fewer than [`SETTLED_COVERAGES`] completed coverages, which
/// have no settled level.
pub(crate) fn cut_short(part: &PhysicsPart) -> usize {
    part.trials
        .iter()
        .filter(|t| t.cover_times.len() < SETTLED_COVERAGES)
        .count()
}

/// Per trial with at least [`SETTLED_COVERAGES`], the mean cover time of the later half
/// of them.
fn later_half_means(curve: &[&[f64]]) -> Vec<f64> {
    curve
        .iter()
        .filter(|t| t.len() >= SETTLED_COVERAGES)
        .map(|t| later_half_mean(t))
        .collect()
}

fn later_half_mean(t: &[f64]) -> f64 {
    let half = &t[t.len() / 2..];
    half.iter().sum::<f64>() / half.len() as f64
}

/// Per trial with at least [`SETTLED_COVERAGES`], the mean cover time of the later half
/// of them over its first: the settled level in units of the first cover time, the
/// paper's "40 times larger".
pub(crate) fn settled_over_first(curve: &[&[f64]]) -> Vec<f64> {
    curve
        .iter()
        .filter(|t| t.len() >= SETTLED_COVERAGES)
        .map(|t| later_half_mean(t) / t[0])
        .collect()
}

/// The growth of the cover time, its peak and where it settles (without the last cover
/// time in `--quick`, whose few coverages end anywhere).
fn growth_rows(m: &Measured, quick: bool) -> Vec<Row> {
    let mut rows = vec![
        Row {
            quantity: SETTLED_ROW.into(),
            paper: format!("~{PAPER_GROWTH}x (settled level / first)"),
            paper_value: Some(PAPER_GROWTH),
            measured: m.settled_over_first.clone(),
        },
        Row {
            quantity: "largest cover time / first cover time (per trial)".into(),
            paper: format!("~{PAPER_GROWTH}x (settled level / first)"),
            paper_value: Some(PAPER_GROWTH),
            measured: bootstrap::mean(&m.growth.max_over_first, "x"),
        },
        Row {
            quantity: "largest cover time / first, the unfinished coverage's time so far \
                       counted as a lower bound (per trial)"
                .into(),
            paper: format!("~{PAPER_GROWTH}x"),
            paper_value: Some(PAPER_GROWTH),
            measured: bootstrap::mean(&m.growth.bound_over_first, "x"),
        },
    ];
    if !quick {
        rows.push(Row {
            quantity: "last cover time / first cover time (per trial)".into(),
            paper: format!("~{PAPER_GROWTH}x"),
            paper_value: Some(PAPER_GROWTH),
            measured: bootstrap::mean(&m.growth.last_over_first, "x"),
        });
    }
    rows.extend([
        Row {
            quantity: "first cover time".into(),
            paper: NOT_COMPARABLE.into(),
            paper_value: None,
            measured: m.first.clone(),
        },
        Row {
            quantity: "coverage index of each trial's largest cover time".into(),
            paper: "a peak, then the random-walk level".into(),
            paper_value: None,
            measured: bootstrap::mean(&m.growth.peak_index, "coverage index"),
        },
        Row {
            quantity: PEAK_ROW.into(),
            paper: "the peak (modified node counting's comes there too)".into(),
            paper_value: None,
            measured: m.onset.clone(),
        },
        Row {
            quantity: "coverage index of the mean curve's peak (over the coverages every trial \
                       completed)"
                .into(),
            paper: "a peak, then the random-walk level".into(),
            paper_value: None,
            measured: m.peak.as_ref().map(|p| p.index.clone()),
        },
        Row {
            quantity: "the mean curve's peak / cover time on a terrain saturated from the start"
                .into(),
            paper: "> 1 (peaks above the random walk)".into(),
            paper_value: None,
            measured: m.peak.as_ref().and_then(|p| p.ratio.clone()),
        },
        Row {
            quantity: "mean cover time of the later half of the coverages / cover time on a \
                       terrain saturated from the start"
                .into(),
            paper: "1 (settles at the random-walk level)".into(),
            paper_value: Some(1.0),
            measured: m.late_over_rw.clone(),
        },
    ]);
    rows
}

/// How far the trials got, why the unfinished coverage stopped, how saturated the
/// terrain is, and stuck robots.
fn stall_rows(part: &PhysicsPart, m: &Measured, stall_time: f64) -> Vec<Row> {
    vec![
        Row {
            quantity: "coverages completed per trial".into(),
            paper: "\"a large number\"".into(),
            paper_value: None,
            measured: bootstrap::mean(&m.completed, "coverages"),
        },
        Row {
            quantity: format!(
                "trials whose coverage in progress stalled (no new patch for {stall_time} s)"
            ),
            paper: "none (every coverage completes)".into(),
            paper_value: Some(0.0),
            measured: m.stalled.clone(),
        },
        Row {
            quantity: "covered share of the unfinished coverage at the end".into(),
            paper: "(every coverage completes)".into(),
            paper_value: None,
            measured: per(part, |t| 100.0 * t.final_fraction, "%"),
        },
        Row {
            quantity: "time since the unfinished coverage last gained a patch".into(),
            paper: "-".into(),
            paper_value: None,
            measured: per(part, |t| t.end_time - t.last_progress, "s"),
        },
        Row {
            quantity: "mean distance of its uncovered patches from the centre".into(),
            paper: "-".into(),
            paper_value: None,
            measured: bootstrap::mean(&m.hole, "m"),
        },
        Row {
            quantity: "mean distance of all coverable patches from the centre".into(),
            paper: "-".into(),
            paper_value: None,
            measured: Some(Estimate {
                value: m.place.all,
                ci95: [m.place.all, m.place.all],
                n: 1,
                unit: "m".into(),
                method: "exact, from the patch grid".into(),
            }),
        },
        Row {
            quantity: "terrain that reads as trail among its uncovered patches".into(),
            paper: "a local minimum of trail density (the peak's cause)".into(),
            paper_value: None,
            measured: bootstrap::mean(
                &part
                    .trials
                    .iter()
                    .filter(|t| !t.uncovered.is_empty())
                    .map(|t| 100.0 * t.uncovered_trail_share)
                    .collect::<Vec<_>>(),
                "%",
            ),
        },
        terrain::trail_share_row(part, "no cleaning", "saturates over time"),
        terrain::stuck_row(part),
    ]
}

/// The reference run on a terrain saturated from the start.
fn reference_rows(reference: &PhysicsPart, m: &Measured, ref_max_time: f64) -> Vec<Row> {
    vec![
        Row {
            quantity: format!(
                "saturated from the start: trials completing a coverage in {ref_max_time} s"
            ),
            paper: "all (the random walk's cover time)".into(),
            paper_value: Some(100.0),
            measured: bootstrap::proportion(m.ref_completed, reference.trials.len()),
        },
        Row {
            quantity: "saturated from the start: covered share at the end".into(),
            paper: "100 % (a coverage completes)".into(),
            paper_value: Some(100.0),
            measured: per(
                reference,
                |t| {
                    if t.cover_times.is_empty() {
                        100.0 * t.final_fraction
                    } else {
                        100.0
                    }
                },
                "%",
            ),
        },
        Row {
            quantity: "saturated from the start: cover time / first cover time".into(),
            paper: format!("~{PAPER_GROWTH}x"),
            paper_value: Some(PAPER_GROWTH),
            measured: m.ref_over_first.clone(),
        },
    ]
}

/// The mean over trials of `f` of each trial of `p`.
fn per(p: &PhysicsPart, f: fn(&PhysicsTrial) -> f64, unit: &str) -> Option<Estimate> {
    bootstrap::mean(&p.trials.iter().map(f).collect::<Vec<_>>(), unit)
}

/// Growth, the peak above the random-walk level, the later coverages at that level, and
/// the settled level's magnitude against the paper's, measured two ways. Where the
/// terrain saturated from the start was not covered in every reference trial, the level
/// is known only from below ([`Measured::rw_floor`]): a check it decides that way is
/// decided, the others are not decided for the unfinished trials; likewise for the
/// trials cut short ([`Measured::cut_short`]) wherever they could overturn a verdict.
fn checks(m: &Measured) -> Vec<Check> {
    let (lo, hi) = (
        PAPER_GROWTH / GROWTH_TOLERANCE,
        PAPER_GROWTH * GROWTH_TOLERANCE,
    );
    let x = |e: &&Estimate| format!("{}x", fmt_ci(e));
    // What stands whatever the cut-short trials' longer cover times would add: a level
    // shown above 1, and one shown above a band's top.
    let passed = |v: &Verdict| *v == Verdict::Pass;
    let above_top = |e: Option<&Estimate>, top: f64| {
        let low = e.map(|e| e.ci95[0]);
        move |v: &Verdict| *v == Verdict::Fail && low.is_some_and(|l| l > top)
    };
    vec![
        unless_cut_short(
            m,
            Check::decided(
                "the cover time grows as trails saturate: the settled level (later half of \
                 the coverages) over the first, CI above 1",
                m.settled_over_first.as_ref(),
                |e| above(e.ci95, 1.0, e.n),
                x,
            ),
            passed,
        ),
        unless_cut_short(m, peak_check(m), passed),
        unless_cut_short(
            m,
            match &m.late_over_rw {
                Some(r) => Check::decided(
                    &settle_claim(),
                    Some(r),
                    |e| equivalence(e.ci95, 1.0 / SETTLE_TOLERANCE, SETTLE_TOLERANCE, e.n),
                    x,
                ),
                None => on_floor(
                    &settle_claim(),
                    m.rw_floor,
                    m.late.as_ref(),
                    |top, floor| top / floor < 1.0 / SETTLE_TOLERANCE,
                ),
            },
            above_top(m.late_over_rw.as_ref(), SETTLE_TOLERANCE),
        ),
        unless_cut_short(
            m,
            Check::decided(
                &format!(
                    "the settled level is the paper's: later half of the coverages over the \
                     first, 95 % CI inside [{lo}, {hi}]x"
                ),
                m.settled_over_first.as_ref(),
                |e| equivalence(e.ci95, lo, hi, e.n),
                x,
            ),
            above_top(m.settled_over_first.as_ref(), hi),
        ),
        match &m.ref_over_first {
            Some(r) => Check::decided(
                &rw_claim(lo, hi),
                Some(r),
                |e| equivalence(e.ci95, lo, hi, e.n),
                x,
            ),
            // A level at least `floor` over a first cover time at most the CI's top.
            None => on_floor(
                &rw_claim(lo, hi),
                m.rw_floor,
                m.first.as_ref(),
                |top, floor| floor / top > hi,
            ),
        },
    ]
}

/// The peak over the random-walk level; known only from below, failed if even the
/// peak's CI top is under that bound.
fn peak_check(m: &Measured) -> Check {
    match m
        .peak
        .as_ref()
        .and_then(|p| p.ratio.as_ref().map(|r| (p, r)))
    {
        Some((p, r)) => Check::decided(
            PEAK_CLAIM,
            Some(r),
            |e| above(e.ci95, 1.0, e.n),
            |e| format!("{}x at coverage {}", fmt_ci(e), fmt_ci(&p.index)),
        ),
        None => on_floor(
            PEAK_CLAIM,
            m.rw_floor,
            m.peak.as_ref().map(|p| &p.height),
            |top, floor| top / floor <= 1.0,
        ),
    }
}

/// `check` of a level the cut-short trials were left out of: its verdict stays when it
/// `stands` whatever their longer cover times would add (or when none was cut short),
/// else it is not decided for them, and its detail says how many there were.
fn unless_cut_short(
    m: &Measured,
    mut check: Check,
    stands: impl FnOnce(&Verdict) -> bool,
) -> Check {
    let trials = m.completed.len();
    if m.cut_short == 0 || matches!(check.verdict, Verdict::NotDecided { .. }) {
        return check;
    }
    check.detail.push_str(&format!(
        "; {} of {trials} trials from a clean terrain were cut short (fewer than \
         {SETTLED_COVERAGES} coverages: stalled or out of time) and left out, which can only \
         have lowered it",
        m.cut_short
    ));
    if !stands(&check.verdict) {
        check.verdict = Verdict::NotDecided {
            reason: Reason::Unfinished {
                unfinished: m.cut_short,
                n: trials,
            },
        };
    }
    check
}

const PEAK_CLAIM: &str = "the peak stands above the random-walk level: the mean curve's peak \
                          over the cover time on a terrain saturated from the start, CI above 1";

fn settle_claim() -> String {
    format!(
        "the later coverages settle at the random-walk level: their mean cover time over the \
         saturated terrain's, 95 % CI inside [{:.2}, {SETTLE_TOLERANCE}]x",
        1.0 / SETTLE_TOLERANCE
    )
}

fn rw_claim(lo: f64, hi: f64) -> String {
    format!(
        "the random-walk level is the paper's: cover time on a terrain saturated from the \
         start over the first cover time, 95 % CI inside [{lo}, {hi}]x"
    )
}

/// The random-walk level known from below: some reference trials did not finish a
/// coverage, and each such trial's cover time is at least the time it ran.
#[derive(Debug, Clone, Copy)]
struct Floor {
    /// The mean over the reference trials of their cover time, or of the time they ran
    /// without one, seconds.
    mean: f64,
    /// Reference trials that did not finish a coverage.
    unfinished: usize,
    /// Reference trials.
    trials: usize,
}

impl Floor {
    fn of(reference: &PhysicsPart) -> Option<Self> {
        let trials = reference.trials.len();
        let times = reference
            .trials
            .iter()
            .map(|t| t.cover_times.first().copied().unwrap_or(t.end_time));
        (trials > 0).then(|| Floor {
            mean: times.sum::<f64>() / trials as f64,
            unfinished: reference
                .trials
                .iter()
                .filter(|t| t.cover_times.is_empty())
                .count(),
            trials,
        })
    }
}

/// The check `claim` when the random-walk level is known only from below (`floor`):
/// failed when `fails(top, floor.mean)` holds for the top of `e`'s CI (seconds), else not
/// decided for the reference trials that did not finish; not measured without `e` or
/// `floor`.
fn on_floor(
    claim: &str,
    floor: Option<Floor>,
    e: Option<&Estimate>,
    fails: impl Fn(f64, f64) -> bool,
) -> Check {
    let (Some(e), Some(floor)) = (e, floor) else {
        return Check::not_decided(claim, Reason::NotMeasured, "not measured".into());
    };
    let detail = format!(
        "{} of {} trials on the terrain saturated from the start did not finish a coverage, \
         so its cover time is at least {} s on average (the time they ran); set against: {} {}",
        floor.unfinished,
        floor.trials,
        fmt_num(floor.mean),
        fmt_ci(e),
        e.unit
    );
    if fails(e.ci95[1], floor.mean) {
        return Check {
            claim: claim.to_string(),
            verdict: Verdict::Fail,
            detail,
        };
    }
    let reason = Reason::Unfinished {
        unfinished: floor.unfinished,
        n: floor.trials,
    };
    Check::not_decided(claim, reason, detail)
}

/// The cover time per coverage on a log scale, with the paper's 40x and the reference.
fn figure(name: &str, ctx: &Context, m: &Measured, n: usize, max_time: f64) -> Figure {
    let mut figure = Figure::bands(
        name,
        format!(
            "Cover time of each successive coverage of the {} without cleaning, mean over the \
             {n} trials that reached each coverage (n shrinks where a trial stalled or ran \
             out of its {max_time} s budget), shaded 95 % CI, log scale; dashed: \
             {PAPER_GROWTH}x the mean first cover time (the paper's settled level); the \
             unfinished line: how long the coverage in progress had run when its trial \
             ended, a lower bound of its cover time{}.",
            terrain::described(ctx),
            match m.ref_cover.is_empty() {
                true => String::new(),
                false => "; dotted: the cover time on a terrain saturated from the start".into(),
            }
        ),
        "coverage index",
        "cover time (s)",
    );
    figure.log_y = true;
    if let Some(f) = &m.first {
        figure.references = vec![Reference::horizontal(
            PAPER_GROWTH * f.value,
            "paper: 40x the first",
        )];
    }
    if let Some(r) = bootstrap::mean(&m.ref_cover, "s") {
        figure
            .references
            .push(Reference::horizontal(r.value, "saturated from the start"));
    }
    figure
}

fn parameters(ctx: &Context, budget: &Budget) -> Vec<Parameter> {
    let Budget {
        max_time,
        stall_time,
        ref_trials,
        ref_max_time,
        ..
    } = *budget;
    vec![
        Parameter::new(
            "world",
            terrain::world_name(ctx),
            "paper VII: an obstacle-free 10 x 10 m terrain",
        ),
        Parameter::new(
            "max_time",
            format!("{max_time} s per trial"),
            "the simulated-time budget that fits the CPU budget",
        ),
        Parameter::new(
            "stall_time",
            format!("{stall_time} s"),
            "no new patch for this long ends a trial: the coverage has stalled",
        ),
        Parameter::new(
            "reference",
            format!(
                "{ref_trials} trials on a terrain filled with darkness 1, up to {ref_max_time} s"
            ),
            "paper VII: \"we verified the cover time of a random walk by saturating the terrain with trails\"",
        ),
    ]
}

/// At the index of each trial's unfinished coverage, the time it had run when the trial
/// ended (a lower bound of its cover time), mean and CI over the trials unfinished there.
fn unfinished_series(part: &PhysicsPart) -> Option<Series> {
    let mut at: std::collections::BTreeMap<usize, Vec<f64>> = Default::default();
    for t in &part.trials {
        let ran = t.end_time - t.cover_times.iter().sum::<f64>();
        if ran > 0.0 && t.final_fraction < 1.0 {
            at.entry(t.cover_times.len() + 1).or_default().push(ran);
        }
    }
    let points: Vec<Point> = at
        .into_iter()
        .map(|(i, v)| {
            let s = ant_core::stats::Summary::within(&v, ant_core::stats::Range::Positive);
            Point {
                x: i as f64,
                mean: s.mean,
                ci95: s.ci95,
                n: s.n,
                not_completed: 0,
            }
        })
        .collect();
    (!points.is_empty()).then(|| Series {
        name: "unfinished coverage, time so far".to_string(),
        points,
    })
}

/// The headline row: the paper's settled level against ours, both over the first cover
/// time.
const SETTLED_ROW: &str = "settled level / first cover time: mean cover time of the later \
                           half of the coverages over the first (per trial)";

/// The row of the physics peak index.
const PEAK_ROW: &str = "coverage index where the mean curve saturates (its peak if \
                              prominent, else where it reaches 90 % of its settled level)";

/// Why trail avoidance points straight ahead on a saturated terrain, in the terms of the
/// trail model `kind`.
fn straight_ahead(kind: TrailKind) -> &'static str {
    match kind {
        TrailKind::Pen => {
            "Where nearly every proximeter senses trail, trail avoidance points straight ahead \
             (the turns of the left and right proximeters cancel)"
        }
        TrailKind::Drops => {
            "Where the sensor field's four partitions read about the same markings, trail \
             avoidance points straight ahead (the rule's ties go forward)"
        }
    }
}

fn notes(
    part: &PhysicsPart,
    reference: &PhysicsPart,
    place: &Placement,
    stall_time: f64,
    kind: TrailKind,
) -> Vec<String> {
    let mut notes = vec![
        "The paper's seconds are TeamBots' own clock (\"does not correspond to actual time\"), \
         so only ratios to the first cover time compare. Ratios are per trial (largest or last \
         completed cover time over that trial's first), then averaged over trials."
            .to_string(),
        "A coverage still unfinished at the end is not a cover time; the covered share it \
         reached, how long it had gone without a new patch and where its remaining patches \
         lie say why it did not finish."
            .to_string(),
    ];
    let stalled = part.stalled() + reference.stalled();
    if stalled > 0 {
        let central = |p: &PhysicsPart| {
            p.trials
                .iter()
                .filter(|t| t.stalled && place.mean_distance(&t.uncovered) < 0.5 * place.all)
                .count()
        };
        let avg = |p: &PhysicsPart, f: &dyn Fn(&PhysicsTrial) -> f64| {
            let v: Vec<f64> = p.trials.iter().filter(|t| t.stalled).map(f).collect();
            v.iter().sum::<f64>() / v.len().max(1) as f64
        };
        let first = part.column(1);
        notes.push(format!(
            "Why coverages stall: {} of {} trials from a clean terrain and {} of {} saturated from the start stalled, each after {stall_time} s without a single new patch while the robot kept moving ({}). That is not a stuck robot, not an unreachable patch (patches no body pose reaches are excluded from coverage, and those left in the trials from a clean terrain had been covered in earlier coverages) and not a short cap (a coverage of this terrain takes ~{:.0} s). In {} of the stalled trials the patches left lie around the middle (mean distance from the centre under half that of all patches, {:.2} m). In the stalled trials from a clean terrain the patches left read as trail less often than the terrain as a whole ({:.0} % vs {:.0} %): a local minimum of trail density, the paper's explanation of its peak, except that our robot never gets into it. {}, and the controller's only source of varied headings is gone: the robot runs straight until obstacle avoidance turns it near a wall, in wall-to-wall loops that miss the middle. The terrain saturated from the start, with no trail structure at all, shows the same (its patches left lie {:.2} m from the centre on average). That is the motion of the no-trail baseline (see no-trails), not the random walk the paper's simulated Pebbles degraded to: the paper's peak ends, these loops do not.",
            part.stalled(),
            part.trials.len(),
            reference.stalled(),
            reference.trials.len(),
            if part.trials_with_stuck() + reference.trials_with_stuck() == 0 {
                "no robot was reported stuck"
            } else {
                "see the stuck row for the trials with a stuck report"
            },
            first.iter().sum::<f64>() / first.len().max(1) as f64,
            central(part) + central(reference),
            place.all,
            100.0 * avg(part, &|t| t.uncovered_trail_share),
            100.0 * avg(part, &|t| t.trail_share),
            straight_ahead(kind),
            {
                let d = place.hole_distances(reference);
                d.iter().sum::<f64>() / d.len().max(1) as f64
            },
        ));
    }
    notes
}

/// Why the growth stops short of the paper's 40x, when it does: the level a saturated
/// terrain settles at is the random walk's, and how slow that walk is depends on how fast
/// the robot's heading decorrelates there — its track slip and its proximeters' misses,
/// neither of which the paper gives.
fn level_note(m: &Measured, slip: f64, miss: f32) -> Option<String> {
    let settled = m.settled_over_first.as_ref()?;
    // With trials cut short the level is a lower bound, and not shown to fall short.
    if settled.ci95[1] >= PAPER_GROWTH / GROWTH_TOLERANCE || m.cut_short > 0 {
        return None;
    }
    Some(format!(
        "Level, not 40x: the later half of the coverages took {}x the first{}. On a terrain \
         that reads as trail everywhere trail avoidance points straight ahead, and what \
         varies the robot's heading is its proximeters' misses (trail.proximeters.miss, \
         here {miss}: an unbalanced read turns it) and its track slip (robot.track_slip, \
         here {slip}), so the random walk's cover time is set by them. The defaults are the \
         ones that let the no-trail robot move along the walls and every arena trial \
         finish (worlds/README.md); the paper gives neither (nor TeamBots' motion noise), \
         so the 40x is not fitted.",
        fmt_ci(settled),
        m.ref_over_first.as_ref().map_or(String::new(), |e| format!(
            "; the terrain saturated from the start took {}x",
            fmt_ci(e)
        )),
    ))
}

/// Where patches lie relative to the middle of the coverable area.
struct Placement {
    centre: [f64; 2],
    /// Mean distance of all coverable patches from the centre, metres.
    all: f64,
}

impl Placement {
    fn of(patches: &crate::patches::PatchGrid) -> Self {
        let pts: Vec<[f64; 2]> = (0..patches.len())
            .filter(|&p| patches.coverable()[p])
            .map(|p| {
                let c = patches.centre(p);
                [c.x, c.y]
            })
            .collect();
        let n = pts.len().max(1) as f64;
        let centre = [
            pts.iter().map(|p| p[0]).sum::<f64>() / n,
            pts.iter().map(|p| p[1]).sum::<f64>() / n,
        ];
        let mut p = Placement { centre, all: 0.0 };
        p.all = p.mean_distance(&pts);
        p
    }

    /// Per trial of `part` that ended with patches left, their mean distance from the
    /// centre.
    fn hole_distances(&self, part: &PhysicsPart) -> Vec<f64> {
        part.trials
            .iter()
            .filter(|t| !t.uncovered.is_empty())
            .map(|t| self.mean_distance(&t.uncovered))
            .collect()
    }

    fn mean_distance(&self, pts: &[[f64; 2]]) -> f64 {
        let [cx, cy] = self.centre;
        pts.iter()
            .map(|p| (p[0] - cx).hypot(p[1] - cy))
            .sum::<f64>()
            / pts.len().max(1) as f64
    }
}

/// How each trial's cover time grew.
pub(crate) struct Growth {
    /// Largest over first cover time, per trial with at least two coverages.
    max_over_first: Vec<f64>,
    /// Last completed over first cover time.
    last_over_first: Vec<f64>,
    /// The largest cover time over the first, counting the unfinished coverage's time so
    /// far (a lower bound of its cover time) as one, per trial with a first coverage.
    pub(crate) bound_over_first: Vec<f64>,
    /// 1-based index of the largest cover time.
    peak_index: Vec<f64>,
    /// Trials whose largest cover time came before their last completed coverage, with
    /// the unfinished coverage (a lower bound of its cover time) shorter than it.
    peaked: usize,
}

impl Growth {
    /// Whether every trial with two coverages peaked before its last one; `None` without
    /// such a trial.
    pub(crate) fn peaked_before_end(&self) -> Option<bool> {
        (!self.peak_index.is_empty()).then_some(self.peaked == self.peak_index.len())
    }

    pub(crate) fn of(part: &PhysicsPart) -> Self {
        let mut g = Growth {
            max_over_first: Vec::new(),
            last_over_first: Vec::new(),
            bound_over_first: Vec::new(),
            peak_index: Vec::new(),
            peaked: 0,
        };
        for t in part.trials.iter().filter(|t| !t.cover_times.is_empty()) {
            let c = &t.cover_times;
            let unfinished = t.end_time - c.iter().sum::<f64>();
            let max = c.iter().copied().fold(unfinished, f64::max);
            g.bound_over_first.push(max / c[0]);
        }
        for t in part.trials.iter().filter(|t| t.cover_times.len() >= 2) {
            let c = &t.cover_times;
            let (at, max) = c
                .iter()
                .enumerate()
                .fold((0, f64::MIN), |b, (i, &v)| if v > b.1 { (i, v) } else { b });
            let unfinished = t.end_time - c.iter().sum::<f64>();
            g.max_over_first.push(max / c[0]);
            g.last_over_first.push(c[c.len() - 1] / c[0]);
            g.peak_index.push((at + 1) as f64);
            g.peaked += usize::from(at + 1 < c.len() && unfinished < max);
        }
        g
    }
}

/// The physical estimate of modified node counting's `k` for the drop model a saturation
/// `report` ran: the terrain's area per cell of the paper's 15 × 15 grid over the area of
/// one drop, i.e. about how many drops side by side fill a cell. `None` when the report
/// ran the pen, or when its world no longer loads with its recorded settings.
pub fn drops_per_cell(report: &Report) -> Option<f64> {
    let settings: Vec<crate::world::Setting> = report
        .settings
        .set
        .iter()
        .map(|s| s.parse())
        .collect::<Result<_, _>>()
        .ok()?;
    let stop = std::sync::atomic::AtomicBool::new(false);
    let ctx = Context {
        quick: report.settings.quick,
        settings: &settings,
        ..Context::new(report.settings.seed, &stop)
    };
    let world = ctx
        .simulated_pebbles_world(terrain::world_name(&ctx))
        .ok()?;
    let drops = world.spec().trail.drops()?;
    let b = world.terrain().bounds();
    let side = super::node_counting::SIDE as f64;
    let cell = b.width() * b.height() / (side * side);
    let r = f64::from(drops.diameter_m) / 2.0;
    Some(cell / (std::f64::consts::PI * r * r))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn seconds(ci: [f64; 2]) -> Estimate {
        Estimate {
            value: (ci[0] + ci[1]) / 2.0,
            ci95: ci,
            n: 6,
            unit: "s".into(),
            method: "test".into(),
        }
    }

    /// A level known only from below fails the peak when even the peak's CI top is under
    /// it, and otherwise waits for the unfinished trials.
    #[test]
    fn a_level_known_from_below_fails_what_it_can_and_waits_on_the_rest() {
        let floor = Some(Floor {
            mean: 6.0e5,
            unfinished: 4,
            trials: 4,
        });
        let peak_fails = |top: f64, floor: f64| top / floor <= 1.0;
        let low = on_floor(
            PEAK_CLAIM,
            floor,
            Some(&seconds([3.0e4, 5.0e4])),
            peak_fails,
        );
        assert_eq!(low.verdict, Verdict::Fail, "{low:?}");
        assert!(
            low.detail.starts_with("4 of 4 trials on the terrain"),
            "{}",
            low.detail
        );
        let high = on_floor(
            PEAK_CLAIM,
            floor,
            Some(&seconds([3.0e4, 7.0e5])),
            peak_fails,
        );
        assert_eq!(
            high.verdict,
            Verdict::NotDecided {
                reason: Reason::Unfinished {
                    unfinished: 4,
                    n: 4
                }
            }
        );
        let none = on_floor(PEAK_CLAIM, None, Some(&seconds([3.0e4, 5.0e4])), peak_fails);
        assert_eq!(
            none.verdict,
            Verdict::NotDecided {
                reason: Reason::NotMeasured
            }
        );
        // The level over the first cover time: at least 6e5 / 2.5e4 = 24x, inside the
        // paper's [20, 80]x band, so the bound decides nothing; over a first cover time
        // of at most 5e3 s it is at least 120x, outside the band.
        let rw_fails = |top: f64, floor: f64| floor / top > 80.0;
        let wait = on_floor("rw", floor, Some(&seconds([2.0e4, 2.5e4])), rw_fails);
        assert!(
            matches!(wait.verdict, Verdict::NotDecided { .. }),
            "{wait:?}"
        );
        let out = on_floor("rw", floor, Some(&seconds([4.0e3, 5.0e3])), rw_fails);
        assert_eq!(out.verdict, Verdict::Fail);
    }

    fn checks_of(clean: &[&[f64]], reference: &[&[f64]]) -> Vec<Check> {
        let part = |trials: &[&[f64]]| {
            let trials = trials
                .iter()
                .map(|c| {
                    let mut t = terrain::tests::trial(&[], &[], c.iter().sum::<f64>() + 50.0);
                    t.cover_times = c.to_vec();
                    t
                })
                .collect();
            terrain::tests::part("p", trials)
        };
        let place = Placement {
            centre: [5.0, 5.0],
            all: 3.6,
        };
        checks(&Measured::of(&part(clean), &part(reference), place, 1))
    }

    /// Trials cut short (fewer than four coverages) have no settled level: a level shown
    /// too low without them is not decided, one shown high enough stands.
    #[test]
    fn trials_cut_short_leave_undecided_what_they_could_raise() {
        let long: &[f64] = &[100.0, 200.0, 250.0, 260.0, 255.0, 258.0];
        let long2: &[f64] = &[110.0, 190.0, 240.0, 270.0, 250.0, 262.0];
        let short: &[f64] = &[100.0, 150.0];
        let reference: [&[f64]; 3] = [&[260.0], &[250.0], &[270.0]];
        let paper = |c: &[Check]| c[3].verdict.clone();
        // Every trial settled: growth passes and the paper's 40x fails (about 2.5x).
        let all = checks_of(&[long, long2, long, long2], &reference);
        assert_eq!(all[0].verdict, Verdict::Pass, "{:?}", all[0]);
        assert_eq!(paper(&all), Verdict::Fail, "{:?}", all[3]);
        // Two of six cut short: growth still passes, the fail is not decided for them.
        let cut = checks_of(&[long, long2, long, long2, short, short], &reference);
        assert_eq!(cut[0].verdict, Verdict::Pass, "{:?}", cut[0]);
        assert!(
            cut[0]
                .detail
                .contains("2 of 6 trials from a clean terrain were cut short")
        );
        assert_eq!(
            paper(&cut),
            Verdict::NotDecided {
                reason: Reason::Unfinished {
                    unfinished: 2,
                    n: 6
                }
            }
        );
        // A level above the band's top fails whatever the cut-short trials would add.
        let steep: &[f64] = &[1.0, 100.0, 110.0, 105.0, 100.0, 108.0];
        let steep2: &[f64] = &[1.1, 95.0, 100.0, 110.0, 104.0, 101.0];
        let high = checks_of(&[steep, steep2, steep, steep2, short], &reference);
        assert_eq!(paper(&high), Verdict::Fail, "{:?}", high[3]);
    }
}
