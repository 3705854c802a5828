//! `no-trails` (paper VI-A): the paper's baseline, Pebbles moving forward with obstacle
//! avoidance only, laying and sensing no trails. It "moved along the walls and covered
//! about 50-60 percent of the terrain in 451 seconds but never covered the terrain
//! completely in a reasonable amount of time".

use crate::schema::ControllerKind;

use super::arena::{self, Comparison, PAPER_REGULAR, SAMPLING, WORLD};
use super::bootstrap;
use super::physics_part::{PhysicsPart, PhysicsSetup};
use super::report::{
    Check, Estimate, Parameter, Reference, Report, Row, above, equivalence, fmt_ci,
};
use super::{Context, ExperimentError, spec};

/// When the paper measured the baseline's coverage, seconds.
pub const PAPER_AT: f64 = 451.0;

/// The paper's covered share at that time, percent (a range).
pub const PAPER_COVERED: [f64; 2] = [50.0, 60.0];

/// "A reasonable amount of time": ten times the regular first cover time of the paper.
pub const REASONABLE: f64 = 10.0 * PAPER_REGULAR;

/// Wall margins the baseline's covered share at 451 s is reported over, metres. The paper
/// counts every patch "except for patches close to walls" without saying how close, and
/// a wall-following robot's share depends on it most: 0.2-0.4 m brackets our default
/// (0.3 m, about the body's width) by a third of it either way.
pub const WALL_MARGINS: [f64; 3] = [0.2, 0.3, 0.4];

/// Runs the experiment.
pub fn run(ctx: &Context) -> Result<Report, ExperimentError> {
    let spec = spec("no-trails")?;
    let cmp = Comparison::run(
        ctx,
        "no trails",
        |w| w.run.controller = ControllerKind::NoTrails,
        1,
        REASONABLE,
    )?;
    let margins = margin_parts(ctx, cmp.trials())?;
    let m = Measured::of(&cmp, &margins);
    let mut r = cmp.report(
        spec,
        ctx,
        "Without trails: coverage of the 2 x 2.5 m arena",
        "the no-trail baseline",
        vec![Reference::vertical(PAPER_AT, "paper: 50-60 % at 451 s")],
    );
    r.parameters = parameters();
    r.rows = rows(&cmp, &m);
    r.checks = checks(&m);
    r.notes = notes(&m);
    let mut missing = std::mem::take(&mut r.missing);
    missing.extend(margins.iter().filter_map(|(_, p)| p.missing()));
    r.set_missing(missing);
    Ok(r)
}

/// The no-trail baseline up to 451 s once per wall margin of [`WALL_MARGINS`], the same
/// trial seeds: the margin changes only which patches count, not how the robot moves.
fn margin_parts(ctx: &Context, trials: u64) -> Result<Vec<(f64, PhysicsPart)>, ExperimentError> {
    WALL_MARGINS
        .iter()
        .map(|&margin| {
            let world = arena::world(ctx, |w| {
                w.run.controller = ControllerKind::NoTrails;
                w.coverage.wall_margin = margin;
            })?;
            let setup = PhysicsSetup {
                world,
                coverages: 1,
                max_time: PAPER_AT + SAMPLING.every,
                sample: Some(SAMPLING),
                stop_when: None,
            };
            let label = format!("no trails, wall margin {margin} m");
            Ok((margin, PhysicsPart::run(ctx, &label, &setup, trials)?))
        })
        .collect()
}

/// The covered share (%) at [`PAPER_AT`] of each trial of `p`.
fn covered_at(p: &PhysicsPart) -> Vec<f64> {
    // Sample i is taken at (i + 1) · every seconds.
    let at = (PAPER_AT / SAMPLING.every).round() as usize - 1;
    p.trials
        .iter()
        .filter_map(|t| t.fraction.get(at).map(|f| 100.0 * f))
        .collect()
}

/// What the two parts measured at the paper's 451 s and within a reasonable time.
struct Measured {
    /// Covered share at 451 s with trails, per trial, %.
    regular: Vec<f64>,
    /// Mean covered share at 451 s without trails, %.
    base_est: Option<Estimate>,
    /// With trails minus without, percentage points.
    gap: Option<Estimate>,
    /// No-trail trials that ran.
    n: usize,
    /// No-trail trials that completed a coverage within [`REASONABLE`].
    completed_soon: usize,
    /// Mean covered share at 451 s without trails per wall margin of [`WALL_MARGINS`].
    by_margin: Vec<(f64, Option<Estimate>)>,
    /// The band the margins span: from the lowest lower CI bound to the highest upper
    /// one, around the middle margin's mean.
    band: Option<Estimate>,
}

impl Measured {
    fn of(cmp: &Comparison, margins: &[(f64, PhysicsPart)]) -> Self {
        let by_margin: Vec<(f64, Option<Estimate>)> = margins
            .iter()
            .map(|(m, p)| (*m, bootstrap::mean(&covered_at(p), "%")))
            .collect();
        let (base, regular) = (covered_at(&cmp.variant), covered_at(&cmp.regular));
        let completed_soon = cmp
            .variant
            .column(1)
            .iter()
            .filter(|&&t| t <= REASONABLE)
            .count();
        Self {
            base_est: bootstrap::mean(&base, "%"),
            gap: bootstrap::difference(&regular, &base, "percentage points"),
            n: cmp.variant.trials.len(),
            completed_soon,
            regular,
            band: band(&by_margin),
            by_margin,
        }
    }
}

/// The margins' CIs joined into one band around the middle margin's mean; `None` unless
/// every margin was measured.
fn band(by_margin: &[(f64, Option<Estimate>)]) -> Option<Estimate> {
    let all: Vec<&Estimate> = by_margin
        .iter()
        .map(|(_, e)| e.as_ref())
        .collect::<Option<_>>()?;
    let mid = all.get(all.len() / 2)?;
    Some(Estimate {
        value: mid.value,
        ci95: [
            all.iter().map(|e| e.ci95[0]).fold(f64::INFINITY, f64::min),
            all.iter()
                .map(|e| e.ci95[1])
                .fold(f64::NEG_INFINITY, f64::max),
        ],
        n: mid.n,
        unit: "%".into(),
        method: format!(
            "the 95 % CIs of the means at wall margins {WALL_MARGINS:?} m joined; value: the \
             middle margin's mean"
        ),
    })
}

fn parameters() -> Vec<Parameter> {
    vec![
        Parameter::new("world", WORLD, "the paper's arena (VI-A)"),
        Parameter::new(
            "controller",
            "no-trails",
            "the paper's forward-moving obstacle-avoidance baseline",
        ),
        Parameter::new(
            "reasonable",
            format!("{REASONABLE} s"),
            "ten times the paper's regular 320 s",
        ),
        Parameter::new(
            "max_time",
            format!("{REASONABLE} s"),
            "cap per trial: past it a coverage is not reasonable",
        ),
        Parameter::new(
            "wall_margins",
            format!("{WALL_MARGINS:?} m"),
            "the paper leaves out patches \"close to walls\" without saying how close",
        ),
    ]
}

/// Covered at 451 s with and without trails, and how many no-trail trials complete.
fn rows(cmp: &Comparison, m: &Measured) -> Vec<Row> {
    let mut rows = vec![
        Row {
            quantity: format!(
                "covered at 451 s, no trails, band over wall margins {}-{} m",
                WALL_MARGINS[0],
                WALL_MARGINS[WALL_MARGINS.len() - 1]
            ),
            paper: "50-60 %".into(),
            paper_value: Some(0.5 * (PAPER_COVERED[0] + PAPER_COVERED[1])),
            measured: m.band.clone(),
        },
        Row {
            quantity: "covered at 451 s, no trails".into(),
            paper: "50-60 %".into(),
            paper_value: Some(0.5 * (PAPER_COVERED[0] + PAPER_COVERED[1])),
            measured: m.base_est.clone(),
        },
        Row {
            quantity: "covered at 451 s, with trails".into(),
            paper: "100 % (done at 320 s)".into(),
            paper_value: Some(100.0),
            measured: bootstrap::mean(&m.regular, "%"),
        },
        Row {
            quantity: format!("no-trail trials completing coverage 1 within {REASONABLE} s"),
            paper: "none (\"never ... in a reasonable amount of time\")".into(),
            paper_value: Some(0.0),
            measured: bootstrap::proportion(m.completed_soon, m.n),
        },
        Row {
            quantity: "first cover time of those that complete, no trails".into(),
            paper: "never complete".into(),
            paper_value: None,
            measured: bootstrap::mean(&cmp.variant.column(1), "s"),
        },
    ];
    rows.extend(m.by_margin.iter().map(|(margin, e)| Row {
        quantity: format!("covered at 451 s, no trails, wall margin {margin} m"),
        paper: "50-60 % (margin not given)".into(),
        paper_value: Some(0.5 * (PAPER_COVERED[0] + PAPER_COVERED[1])),
        measured: e.clone(),
    }));
    rows
}

/// Trails help, the baseline rarely completes, and the paper's 50-60 % at the world's own
/// wall margin (the other margins are reported as rows: how much the share depends on
/// the margin, which the paper does not give, is a sensitivity, not a claim).
fn checks(m: &Measured) -> Vec<Check> {
    let n = m.n;
    vec![
        Check::decided(
            "trails help: less covered at 451 s without them",
            m.gap.as_ref(),
            |g| above(g.ci95, 0.0, g.n),
            |g| {
                format!(
                    "with trails minus without = {} percentage points",
                    fmt_ci(g)
                )
            },
        ),
        Check::on(
            &format!("without trails most trials do not complete within {REASONABLE} s"),
            (n > 0).then_some(m.completed_soon),
            |&k| 2 * k < n,
            |k| format!("{k} of {n} completed"),
        ),
        Check::decided(
            "the paper's 50-60 % at 451 s, at the world's wall margin: the mean's 95 % CI \
             inside 50-60 %",
            m.base_est.as_ref(),
            |e| equivalence(e.ci95, PAPER_COVERED[0], PAPER_COVERED[1], e.n),
            |e| {
                format!(
                    "{} %; other wall margins (a sensitivity, not a check): {}",
                    fmt_ci(e),
                    m.by_margin
                        .iter()
                        .map(|(g, e)| format!("{g} m: {}", e.as_ref().map_or("-".into(), fmt_ci)))
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            },
        ),
    ]
}

/// What the baseline is, and why it covers more than the paper's, when it does.
fn notes(m: &Measured) -> Vec<String> {
    let mut notes = vec![
        "The baseline is ant_core's Baseline controller: the same obstacle avoidance and \
         bump handling, no trail avoidance; the pen still draws but nothing reads it."
            .to_string(),
    ];
    if let Some(e) = m.base_est.as_ref().filter(|e| e.value > PAPER_COVERED[1]) {
        notes.push(format!(
            "Why {:.0} % and not 50-60 %: the paper's robot \"moved along the walls\", and so \
             does ours: its side rangers look 45 degrees forward (a reading of the paper's \
             Figure 4), so they see a wall it turns towards rather than one it runs beside, \
             and its tracks slip little (robot.track_slip of the world). `antcov sim arena-2x2.5 --controller no-trails \
             --trace` shows one such run: the robot keeps near the walls and its covered \
             share barely grows after its first lap. What such a loop sweeps depends on \
             which patches count, and our wall margin (coverage.wall_margin) is a choice: \
             the paper gives none (the rows per wall margin show how much it matters). With the rangers looking sideways (the layout before the \
             calibration, worlds/README.md) the side rangers pushed a wall-running robot \
             off the wall and it crossed the arena, covering more. The number is reported, not tuned.",
            e.value
        ));
    }
    notes
}
