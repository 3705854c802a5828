//! `shapes` (paper VI-A, Fig. 3): "We first verified that Pebbles indeed covers terrain of
//! different shapes multiple times without getting stuck, including the one shown in
//! Figure 3 (left)." The paper gives no cover times for these; the claim is that every
//! coverage completes and the robot never gets stuck. The bundled L-shaped and U-shaped
//! rooms and the office floor (six rooms off a corridor, two robots) stand in for its
//! terrains, run with the physical Pebbles' pen.

use super::bootstrap;
use super::physics_part::{PhysicsPart, PhysicsSetup};
use super::report::{Check, Figure, FigureStyle, Parameter, Report, Row};
use super::terrain::{SMALL_ROOM_SQUARE, stuck_summary};
use super::{Context, ExperimentError, spec};

/// The bundled worlds of other shapes (see worlds/README.md).
pub const WORLDS: [&str; 3] = ["l-room", "u-room", "offices"];

/// Coverages per trial: "multiple times", as many as the paper timed in its arena.
pub const COVERAGES: usize = 3;

/// Coverages per trial in `--quick`.
pub const QUICK_COVERAGES: usize = 1;

/// Trials per world.
pub const TRIALS: u64 = 20;

/// Trials per world in `--quick`.
pub const QUICK_TRIALS: u64 = 2;

/// Simulated time cap per trial, seconds: five times the arena's cap, since the office
/// floor (12 x 8 m, two robots, narrow doors) is nearly twenty times the arena's area.
pub const MAX_TIME: f64 = 5.0 * super::arena::MAX_TIME;

/// Runs the experiment.
pub fn run(ctx: &Context) -> Result<Report, ExperimentError> {
    let spec = spec("shapes")?;
    let trials = ctx.trials_or(TRIALS, QUICK_TRIALS);
    let coverages = if ctx.quick {
        QUICK_COVERAGES
    } else {
        COVERAGES
    };
    let parts = WORLDS
        .iter()
        .map(|&name| {
            let setup = PhysicsSetup {
                world: ctx.world(name)?,
                coverages,
                max_time: MAX_TIME,
                sample: None,
                stop_when: None,
            };
            PhysicsPart::run(ctx, name, &setup, trials)
        })
        .collect::<Result<Vec<_>, _>>()?;
    let mut figure = Figure::bands(
        spec.name,
        format!(
            "Cover time of each of the first {coverages} coverages of the L-shaped room, the \
             U-shaped room and the office floor by the simulated Pebbles with a pen, mean over \
             {trials} trials per world with 95 % CI error bars."
        ),
        "coverage index",
        "cover time (s)",
    );
    figure.style = FigureStyle::ErrorBars;
    let mut r = Report::new(
        spec,
        "Terrain of different shapes: repeated coverage".to_string(),
        ctx.settings(trials),
        figure,
    );
    r.parameters = vec![
        Parameter::new(
            "worlds",
            WORLDS.join(", "),
            "paper VI-A: \"terrain of different shapes\" (Fig. 3)",
        ),
        Parameter::new(
            "coverages",
            coverages,
            "paper: \"multiple times\" (one in --quick)",
        ),
        Parameter::new("max_time", format!("{MAX_TIME} s"), "cap per trial"),
    ];
    r.rows = rows(&parts, coverages);
    r.checks = checks(&parts, coverages);
    r.series = parts.iter().map(PhysicsPart::cover_time_series).collect();
    r.notes = vec![
        "The paper's own shapes are not given beyond Fig. 3's photograph; the L and U rooms \
         and the office floor are ours (worlds/l-room.toml, u-room.toml, offices.toml). Stuck \
         is the stuck detector's report (ant_sim::stuck)."
            .to_string(),
    ];
    r.notes
        .extend(parts.iter().filter_map(|p| unfinished_note(p, coverages)));
    r.notes.extend(
        parts
            .iter()
            .filter_map(|p| stuck_summary(p, SMALL_ROOM_SQUARE)),
    );
    r.set_missing(parts.iter().filter_map(PhysicsPart::missing).collect());
    Ok(r)
}

/// Per world: the trials completing every coverage, each coverage's cover time, and the
/// trials with a stuck robot.
fn rows(parts: &[PhysicsPart], coverages: usize) -> Vec<Row> {
    let mut rows = Vec::new();
    for p in parts {
        let n = p.trials.len();
        rows.push(Row {
            quantity: format!("{}: trials completing {coverages} coverages", p.label),
            paper: "all".into(),
            paper_value: Some(100.0),
            measured: bootstrap::proportion(n - p.not_completed(coverages), n),
        });
        for i in 1..=coverages {
            rows.push(Row {
                quantity: format!("{}: cover time, coverage {i}", p.label),
                paper: "not given".into(),
                paper_value: None,
                measured: bootstrap::mean(&p.column(i), "s"),
            });
        }
        rows.push(Row {
            quantity: format!("{}: trials in which a robot got stuck", p.label),
            paper: "none (\"without getting stuck\")".into(),
            paper_value: Some(0.0),
            measured: bootstrap::proportion(p.trials_with_stuck(), n),
        });
    }
    rows
}

/// Per world: every trial completes its coverages, and no robot gets stuck.
fn checks(parts: &[PhysicsPart], coverages: usize) -> Vec<Check> {
    let mut checks = Vec::new();
    for p in parts {
        let n = p.trials.len();
        checks.push(Check::on(
            &format!("{}: every trial completes {coverages} coverages", p.label),
            (n > 0).then(|| p.not_completed(coverages)),
            |&k| k == 0,
            |k| format!("{k} of {n} trials did not within {MAX_TIME} s"),
        ));
        checks.push(Check::on(
            &format!("{}: no robot gets stuck", p.label),
            (n > 0).then(|| p.trials_with_stuck()),
            |&k| k == 0,
            |k| format!("{k} of {n} trials had a stuck robot"),
        ));
    }
    checks
}

/// What the trials of `part` that did not complete `coverages` coverages got to: how many
/// coverages, how much of the next one, and how long it had gone without a new patch.
fn unfinished_note(part: &PhysicsPart, coverages: usize) -> Option<String> {
    let listed: Vec<String> = part
        .trials
        .iter()
        .enumerate()
        .filter(|(_, t)| t.cover_times.len() < coverages)
        .map(|(i, t)| {
            format!(
                "trial {} completed {} coverages and had covered {:.1} % of the next when \
                 the cap came at {:.0} s, {:.0} s after its last new patch",
                i + 1,
                t.cover_times.len(),
                100.0 * t.final_fraction,
                t.end_time,
                t.end_time - t.last_progress
            )
        })
        .collect();
    (!listed.is_empty()).then(|| {
        format!(
            "{}: not every trial completed {coverages} coverages within {MAX_TIME} s: {}.",
            part.label,
            listed.join("; ")
        )
    })
}
