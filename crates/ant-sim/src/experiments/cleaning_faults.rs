//! `cleaning-faults` (paper VIII): "We also confirmed that the simulated Pebbles with the
//! cleaning method continues to cover closed terrain robustly even in situations where it
//! is moved without realizing this and where some trails are destroyed." The simulated
//! Pebbles with cleaning on the 10 x 10 m terrain (the arena in `--quick`), first
//! coverage: undisturbed, kidnapped twice as in `kidnap`, and with three sheets laid at
//! 90 % as in `erase`. The paper gives no numbers for these runs.

use crate::schema::{
    DEFAULT_ERASE_COUNT, DEFAULT_ERASE_HEIGHT, DEFAULT_ERASE_WIDTH, DEFAULT_KIDNAP_DISTANCE,
    EraseOver, FaultSpec, TriggerSpec,
};
use crate::world::World;

use super::arena;
use super::bootstrap::{self, CensoredMedian};
use super::erase::{self, recovery};
use super::kidnap::{self, SMALL_SLOWDOWN, skipped_kidnaps, unless_skipped};
use super::physics_part::{PhysicsPart, PhysicsSetup};
use super::report::{Check, Figure, FigureStyle, NOT_COMPARABLE, Parameter, Report, Row};
use super::{Context, ExperimentError, spec, terrain};

/// Trials per part: 20, so that every row rests on n ≥ 20; a first coverage of the 10 x
/// 10 m terrain takes seconds of CPU.
pub const TRIALS: u64 = 20;

/// Simulated time cap per trial, seconds: many times a first coverage of the terrain
/// with cleaning, which does not saturate.
pub const MAX_TIME: f64 = 3.0e5;

/// Runs the experiment.
pub fn run(ctx: &Context) -> Result<Report, ExperimentError> {
    let spec = spec("cleaning-faults")?;
    let trials = ctx.trials_or(TRIALS, terrain::QUICK_TRIALS);
    let max_time = if ctx.quick {
        terrain::QUICK_MAX_TIME
    } else {
        MAX_TIME
    };
    let parts = Parts::run(ctx, trials, max_time)?;
    let m = Measured::of(ctx, &parts);
    let mut figure = Figure::bands(
        spec.name,
        format!(
            "First cover time of the {} by the simulated Pebbles with cleaning, undisturbed \
             and kidnapped twice, mean over {trials} trials with 95 % CI error bars.",
            terrain::described(ctx)
        ),
        "coverage index",
        "cover time (s)",
    );
    figure.style = FigureStyle::ErrorBars;
    let mut r = Report::new(
        spec,
        format!(
            "Cleaning and faults: kidnapped and erased on the {}",
            terrain::described(ctx)
        ),
        ctx.settings(trials),
        figure,
    );
    r.parameters = parameters(ctx, max_time);
    r.rows = rows(ctx, &parts, &m);
    r.checks = checks(&parts, &m);
    let Parts {
        regular,
        kidnapped,
        erased,
    } = &parts;
    r.series = vec![regular.cover_time_series(), kidnapped.cover_time_series()];
    r.notes = notes(&parts, &m);
    let square = terrain::stuck_square(ctx);
    for p in [regular, kidnapped, erased] {
        r.notes.extend(terrain::stuck_summary(p, square));
    }
    r.set_missing(
        [regular, kidnapped, erased]
            .into_iter()
            .filter_map(PhysicsPart::missing)
            .collect(),
    );
    Ok(r)
}

/// The three parts, each on the terrain with cleaning: undisturbed and kidnapped twice
/// (each trial until its first coverage), and erased at 90 % (a trial of which stops once
/// the erased areas are swept again).
struct Parts {
    regular: PhysicsPart,
    kidnapped: PhysicsPart,
    erased: PhysicsPart,
}

impl Parts {
    fn run(ctx: &Context, trials: u64, max_time: f64) -> Result<Self, ExperimentError> {
        let base = terrain::setup(ctx, true, 1, max_time)?;
        let with = |change: fn(&mut crate::world::WorldSpec)| -> Result<World, ExperimentError> {
            let mut w = base.world.spec().clone();
            change(&mut w);
            Ok(World::from_spec(w, "with cleaning and faults")?)
        };
        let setup = |world, coverages, stop_when| PhysicsSetup {
            world,
            coverages,
            max_time,
            sample: None,
            stop_when,
        };
        let regular = PhysicsPart::run(
            ctx,
            "with cleaning",
            &setup(base.world.clone(), 1, None),
            trials,
        )?;
        let kidnapped = PhysicsPart::run(
            ctx,
            "with cleaning, kidnapped twice",
            &setup(with(kidnap::add_kidnaps)?, 1, None),
            trials,
        )?;
        let erased = PhysicsPart::run(
            ctx,
            "with cleaning, erased at 90 %",
            // As in `erase`, an erased trial runs until its areas are swept again (or
            // the cap), not only until the first coverage completes: the erased patches
            // were covered before the erase, so that coverage can end without them.
            &setup(
                with(add_erase)?,
                usize::MAX,
                Some(|events: &[crate::sim::Event]| recovery(events).is_some()),
            ),
            trials,
        )?;
        Ok(Self {
            regular,
            kidnapped,
            erased,
        })
    }
}

/// What the rows, checks and notes read off the parts.
struct Measured {
    /// Kidnapped over undisturbed, median first cover time.
    slowdown: Option<CensoredMedian>,
    /// Kidnaps skipped for want of a free pose, and kidnaps scheduled.
    skipped: usize,
    scheduled: usize,
    /// Erased trials in which an erase was skipped.
    erases_skipped: usize,
    /// Per erased trial whose areas were swept again, the time from the erase to then.
    times: Vec<f64>,
}

impl Measured {
    fn of(ctx: &Context, parts: &Parts) -> Self {
        let Parts {
            regular,
            kidnapped,
            erased,
        } = parts;
        let slowdown = bootstrap::median_ratio(
            &kidnapped.observed(1),
            &regular.observed(1),
            false,
            &mut bootstrap::rng(ctx.seed, 30),
        );
        let (skipped, scheduled) = skipped_kidnaps(kidnapped);
        let erases_skipped = erased
            .trials
            .iter()
            .filter(|t| {
                t.events
                    .iter()
                    .any(|e| matches!(e.kind, crate::sim::EventKind::FaultSkipped { .. }))
            })
            .count();
        let times: Vec<f64> = erased
            .trials
            .iter()
            .filter_map(|t| recovery(&t.events))
            .collect();
        Self {
            slowdown,
            skipped,
            scheduled,
            erases_skipped,
            times,
        }
    }
}

/// The terrain, the faults as in `kidnap` and `erase`, the time cap, the trail model.
fn parameters(ctx: &Context, max_time: f64) -> Vec<Parameter> {
    vec![
        Parameter::new(
            "world",
            terrain::world_name(ctx),
            "paper VIII: the 10 x 10 m terrain with cleaning",
        ),
        Parameter::new(
            "kidnaps",
            format!("{DEFAULT_KIDNAP_DISTANCE} m at 1/3 and 2/3 covered"),
            "as in kidnap (VI-B2)",
        ),
        Parameter::new(
            "sheets",
            format!(
                "{DEFAULT_ERASE_COUNT} x {DEFAULT_ERASE_WIDTH} x {DEFAULT_ERASE_HEIGHT} m at 90 % covered"
            ),
            "as in erase (VI-B3)",
        ),
        Parameter::new("max_time", format!("{max_time} s"), "cap per trial"),
        ctx.trail_parameter(),
    ]
}

/// The slowdown, each part's first cover time, how many kidnapped and erased trials
/// recovered, and the time to re-cover the erased areas.
fn rows(ctx: &Context, parts: &Parts, m: &Measured) -> Vec<Row> {
    let Parts {
        regular,
        kidnapped,
        erased,
    } = parts;
    let (nk, ne) = (kidnapped.trials.len(), erased.trials.len());
    let (slowdown, times) = (&m.slowdown, &m.times);
    vec![
        Row {
            quantity: "kidnapped / undisturbed, first cover time, with cleaning".into(),
            paper: "robust (no number)".into(),
            paper_value: None,
            measured: slowdown.as_ref().and_then(|e| e.estimate("x")),
        },
        Row {
            quantity: "first cover time, with cleaning".into(),
            paper: NOT_COMPARABLE.into(),
            paper_value: None,
            measured: arena::Comparison::first_cover(regular, ctx.seed)
                .and_then(|e| e.estimate("s")),
        },
        Row {
            quantity: "first cover time, with cleaning, kidnapped twice".into(),
            paper: NOT_COMPARABLE.into(),
            paper_value: None,
            measured: arena::Comparison::first_cover(kidnapped, ctx.seed)
                .and_then(|e| e.estimate("s")),
        },
        Row {
            quantity: "kidnapped trials completing the first coverage".into(),
            paper: "all".into(),
            paper_value: Some(100.0),
            measured: bootstrap::proportion(nk - kidnapped.not_completed(1), nk),
        },
        Row {
            quantity: "trials whose erased areas were re-covered".into(),
            paper: "all".into(),
            paper_value: Some(100.0),
            measured: bootstrap::proportion(times.len(), ne),
        },
        Row {
            quantity: "time from erase to all three areas swept again, with cleaning".into(),
            paper: "not given".into(),
            paper_value: None,
            measured: bootstrap::mean(times, "s"),
        },
    ]
}

/// Kidnapped: every trial completes and the slowdown is small (each unless too many
/// kidnaps were skipped); erased: the areas are re-covered in every trial.
fn checks(parts: &Parts, m: &Measured) -> Vec<Check> {
    let (nk, ne) = (parts.kidnapped.trials.len(), parts.erased.trials.len());
    let kidnapped = &parts.kidnapped;
    let Measured {
        slowdown,
        skipped,
        scheduled,
        erases_skipped,
        times,
    } = m;
    let (skipped, scheduled) = (*skipped, *scheduled);
    vec![
        unless_skipped(
            Check::on(
                "kidnapped with cleaning: every trial completes the first coverage",
                (nk > 0).then(|| kidnapped.not_completed(1)),
                |&k| k == 0,
                |k| format!("{k} of {nk} did not"),
            ),
            skipped,
            scheduled,
        ),
        unless_skipped(
            arena::band_check(
                &format!(
                    "kidnapped with cleaning: the difference is small, kidnapped / \
                     undisturbed median's 95 % CI below {SMALL_SLOWDOWN}x"
                ),
                slowdown.as_ref(),
                [0.0, SMALL_SLOWDOWN],
                "x",
            ),
            skipped,
            scheduled,
        ),
        Check::on(
            "erased with cleaning: the areas are re-covered in every trial",
            (ne > 0).then_some(times.len()),
            |&k| k == ne,
            |k| format!("{k} of {ne} trials ({erases_skipped} erases skipped)"),
        ),
    ]
}

/// What re-covered means with cleaning, and how many faults were skipped.
fn notes(parts: &Parts, m: &Measured) -> Vec<String> {
    let (skipped, scheduled, erases_skipped) = (m.skipped, m.scheduled, m.erases_skipped);
    let ne = parts.erased.trials.len();
    vec![
        "The faults are those of kidnap and erase, on the simulated Pebbles' drop trails with \
         its cleaning areas on. A cleaning robot wipes trails as it goes, so an erased sheet \
         is not the only unmarked ground; re-covered means every coverable patch under the \
         sheets has been swept by the body again."
            .to_string(),
        format!(
            "Kidnaps skipped for want of a free pose: {skipped} of {scheduled} (the kidnap \
             checks fail if more than {:.0} % are); erases skipped: {erases_skipped} of {ne}.",
            100.0 * kidnap::MAX_SKIPPED_SHARE
        ),
    ]
}

fn add_erase(w: &mut crate::world::WorldSpec) {
    w.faults.push(FaultSpec::Erase {
        at: TriggerSpec {
            time: None,
            covered: Some(erase::AT_COVERED),
            coverage: Some(1),
        },
        count: DEFAULT_ERASE_COUNT,
        width: DEFAULT_ERASE_WIDTH,
        height: DEFAULT_ERASE_HEIGHT,
        over: EraseOver::Covered,
    });
}
