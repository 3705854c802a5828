//! `erase` (paper VI-B3): after Pebbles had covered about 90 % of the arena, three 15 x 20
//! cm sheets of paper were laid on covered terrain, hiding its trails; Pebbles "covered the
//! three areas again only 103 seconds later since it was drawn to each area once it had
//! sensed part of it and noticed that it did not contain trails".

use crate::schema::{
    DEFAULT_ERASE_COUNT, DEFAULT_ERASE_HEIGHT, DEFAULT_ERASE_WIDTH, EraseOver, FaultSpec,
    TriggerSpec,
};
use crate::sim::{Event, EventKind};
use crate::world::World;

use super::arena::{self, MAX_TIME, QUICK_TRIALS, TRIALS, WORLD};
use super::bootstrap::{self, CensoredMedian};
use super::physics_part::{PhysicsPart, PhysicsSetup, PhysicsTrial};
use super::report::{
    Check, Corner, Figure, Parameter, Point, Reference, Report, Row, Series, fmt_ci,
};
use super::{Context, ExperimentError, spec};

/// The paper's time from erasing to re-covering the three areas, seconds.
pub const PAPER_RECOVERY: f64 = 103.0;

/// When the sheets are laid: at this covered fraction of the first coverage (paper:
/// "about 90 percent").
pub const AT_COVERED: f64 = 0.9;

/// The recovery curve's range, seconds after the erase.
pub const CURVE_UNTIL: f64 = 900.0;

/// Seconds from the erase until every erased patch was swept again, if that happened.
pub(crate) fn recovery(events: &[Event]) -> Option<f64> {
    events.iter().find_map(|e| match e.kind {
        EventKind::ErasedRecovered { erased_at } => Some(e.time - erased_at),
        _ => None,
    })
}

/// The time from the erase to the re-covering of `trial`'s erased patches if it got
/// there, else (censored) the time it ran after the erase; `None` if nothing was erased.
pub(crate) fn observed_recovery(trial: &PhysicsTrial) -> Option<ant_core::stats::Observed> {
    if let Some(time) = recovery(&trial.events) {
        return Some(ant_core::stats::Observed {
            time,
            finished: true,
        });
    }
    trial.events.iter().find_map(|e| match &e.kind {
        EventKind::Fault {
            fault: FaultSpec::Erase { .. },
            ..
        } => Some(ant_core::stats::Observed {
            time: trial.end_time - e.time,
            finished: false,
        }),
        _ => None,
    })
}

/// Runs the experiment.
pub fn run(ctx: &Context) -> Result<Report, ExperimentError> {
    let spec = spec("erase")?;
    let trials = ctx.trials_or(TRIALS, QUICK_TRIALS);
    let setup = PhysicsSetup {
        world: erased_arena(ctx)?,
        coverages: usize::MAX,
        max_time: MAX_TIME,
        sample: None,
        stop_when: Some(|events| recovery(events).is_some()),
    };
    let part = PhysicsPart::run(ctx, "erased at 90 %", &setup, trials)?;
    let m = Measured::of(&part, ctx.seed);
    let mut r = Report::new(
        spec,
        "Erased trails: time to re-cover three 15 x 20 cm areas".to_string(),
        ctx.settings(trials),
        figure(spec.name, &m),
    );
    r.parameters = parameters();
    r.rows = vec![
        Row {
            quantity: "time from erase to all three areas swept again".into(),
            paper: format!("{PAPER_RECOVERY} s"),
            paper_value: Some(PAPER_RECOVERY),
            measured: m.median.as_ref().and_then(|e| e.estimate("s")),
        },
        Row {
            quantity: "trials in which the areas were re-covered".into(),
            paper: "100 %".into(),
            paper_value: Some(100.0),
            measured: bootstrap::proportion(m.times.len(), m.n),
        },
    ];
    let (n, skipped) = (m.n, m.skipped);
    r.checks = vec![Check::on(
        "the erased areas are re-covered in every trial",
        (n > 0).then_some(m.times.len()),
        |&k| k == n,
        |k| format!("{k} of {n} trials ({skipped} erases skipped)"),
    )];
    r.checks.push(arena::magnitude_check(
        "time to re-cover the erased areas",
        PAPER_RECOVERY,
        " s",
        m.median.as_ref(),
    ));
    r.series = vec![recovery_curve(&m)];
    r.notes = vec![
        "Each sheet is centred on a random patch already covered in the first coverage and \
         turned by a random angle; it wipes the trail raster beneath it (ant_sim::fault). \
         Re-covered means every coverable patch under the sheets has been swept by the body \
         again; a trial runs until then or its cap."
            .to_string(),
    ];
    if let Some(spread) = spread_note(&m.times) {
        r.notes.push(spread);
    }
    r.set_missing(part.missing().into_iter().collect());
    Ok(r)
}

/// How widely the recovery times spread, beside the paper's one run.
fn spread_note(times: &[f64]) -> Option<String> {
    let mut sorted = times.to_vec();
    sorted.sort_by(f64::total_cmp);
    let (first, last) = (sorted.first()?, sorted.last()?);
    let median = sorted[sorted.len() / 2];
    let within = times
        .iter()
        .filter(|&&t| (t - PAPER_RECOVERY).abs() <= arena::MAGNITUDE_TOLERANCE * PAPER_RECOVERY)
        .count();
    Some(format!(
        "The paper's {PAPER_RECOVERY} s is one run; ours spread from {first:.0} s to {last:.0} \
         s (median {median:.0} s), and {within} of {} trials re-covered within ±{:.0} % of \
         {PAPER_RECOVERY} s.",
        times.len(),
        100.0 * arena::MAGNITUDE_TOLERANCE
    ))
}

/// The arena with three sheets laid on covered terrain at [`AT_COVERED`] of the first
/// coverage.
fn erased_arena(ctx: &Context) -> Result<World, ExperimentError> {
    arena::world(ctx, |w| {
        w.faults.push(FaultSpec::Erase {
            at: TriggerSpec {
                time: None,
                covered: Some(AT_COVERED),
                coverage: Some(1),
            },
            count: DEFAULT_ERASE_COUNT,
            width: DEFAULT_ERASE_WIDTH,
            height: DEFAULT_ERASE_HEIGHT,
            over: EraseOver::Covered,
        })
    })
}

/// What the trials measured.
struct Measured {
    /// Trials that ran.
    n: usize,
    /// Seconds from the erase until every erased patch was swept again, per trial that
    /// got there.
    times: Vec<f64>,
    /// Trials whose erase was skipped.
    skipped: usize,
    /// Median time to re-cover, the trials that did not get there counted as slower than
    /// the time they ran after the erase.
    median: Option<CensoredMedian>,
}

impl Measured {
    fn of(part: &PhysicsPart, seed: u64) -> Self {
        let times: Vec<f64> = part
            .trials
            .iter()
            .filter_map(|t| recovery(&t.events))
            .collect();
        let skipped = part
            .trials
            .iter()
            .filter(|t| {
                t.events
                    .iter()
                    .any(|e| matches!(e.kind, EventKind::FaultSkipped { .. }))
            })
            .count();
        let observed: Vec<_> = part.trials.iter().filter_map(observed_recovery).collect();
        Self {
            n: part.trials.len(),
            median: bootstrap::censored_median(&observed, &mut bootstrap::rng(seed, 40)),
            times,
            skipped,
        }
    }
}

/// Share of trials re-covered by each second after the erase.
fn recovery_curve(m: &Measured) -> Series {
    let n = m.n;
    let points = (0..=CURVE_UNTIL as usize)
        .map(|s| {
            let k = m.times.iter().filter(|&&t| t <= s as f64).count();
            let e = bootstrap::proportion(k, n);
            Point {
                x: s as f64,
                mean: e.as_ref().map_or(f64::NAN, |e| e.value),
                ci95: e.as_ref().map_or([f64::NAN; 2], |e| e.ci95),
                n,
                not_completed: n - k,
            }
        })
        .collect();
    Series {
        name: "erased areas re-covered".to_string(),
        points,
    }
}

/// The recovery curve with the paper's 103 s.
fn figure(name: &str, m: &Measured) -> Figure {
    let mut figure = Figure::bands(
        name,
        format!(
            "Share of trials whose three erased 15 x 20 cm areas have all been swept again, vs \
             seconds since they were erased at 90 % of the first coverage, over {} trials \
             with a 95 % Wilson band; dashed: the paper's 103 s.{}",
            m.n,
            m.median
                .as_ref()
                .and_then(|e| e.estimate("s"))
                .map(|e| format!(" Median time to re-cover: {} s.", fmt_ci(&e)))
                .unwrap_or_default()
        ),
        "seconds since the erase",
        "trials re-covered (%)",
    );
    figure.references = vec![Reference::vertical(PAPER_RECOVERY, "paper: 103 s")];
    figure.legend = Corner::LowerRight;
    figure
}

fn parameters() -> Vec<Parameter> {
    vec![
        Parameter::new("world", WORLD, "the paper's arena (VI-A)"),
        Parameter::new(
            "sheets",
            format!(
                "{DEFAULT_ERASE_COUNT} x {DEFAULT_ERASE_WIDTH} x {DEFAULT_ERASE_HEIGHT} m on covered terrain"
            ),
            "paper VI-B3",
        ),
        Parameter::new(
            "at",
            "90 % of the first coverage",
            "paper: \"about 90 percent\"",
        ),
        Parameter::new("max_time", format!("{MAX_TIME} s"), "cap per trial"),
    ]
}
