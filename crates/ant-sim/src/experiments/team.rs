//! `team` (journal version, grid study): 14 robots on a 25 x 25 grid cover it faster when
//! they share one set of markings than when each robot reads and writes only its own
//! (journal: 2.95 times faster). The trails coordinate the robots implicitly (paper VIII:
//! "the trails also coordinate the ant robots implicitly and allow them to cover terrain
//! faster than without any communication").
//!
//! The physics part, ten simulated Pebbles on the factory floor with shared or private
//! trails, with and without cleaning, is [`super::team_floor`].

use ant_core::grid::{Connectivity, Grid};
use ant_core::grid_sim::{GridConfig, Markings, Start};
use ant_core::rules::{DEFAULT_K, Rule};

use super::bootstrap;
use super::grid_part::{self, GridPart};
use super::report::{
    Check, Estimate, Figure, FigureStyle, Parameter, Report, Row, above, equivalence, fmt_ci,
    fmt_num,
};
use super::{Context, ExperimentError, spec};

/// Side of the square grid, cells (journal: 25 x 25).
pub const SIDE: usize = 25;

/// Robots in the team (journal: 14).
pub const ROBOTS: usize = 14;

/// The journal's speed-up of shared over private markings.
pub const PAPER_SPEEDUP: f64 = 2.95;

/// How far the measured speed-up may lie from the journal's and still match: ±20 %,
/// i.e. [2.36, 3.54]x; the check passes when the ratio's 95 % CI lies inside that band,
/// fails when it lies wholly outside and is not decided across an edge. The
/// journal's rule, start cells and connectivity are not in our copy (see the notes), so
/// only the effect's size compares, and ±20 % is a fifth of it either way. Fixed before the
/// check was first run.
pub const SPEEDUP_TOLERANCE: f64 = 0.2;

/// Coverages timed per trial: the first is the headline, the next four show whether the
/// advantage lasts.
pub const COVERAGES: usize = 5;

/// Trials per marking mode: the ratio's CI is then about ±2 %.
pub const TRIALS: u64 = 1000;

/// Trials per marking mode in `--quick`.
pub const QUICK_TRIALS: u64 = 40;

/// Runs the experiment.
pub fn run(ctx: &Context) -> Result<Report, ExperimentError> {
    let spec = spec("team")?;
    let trials = ctx.trials_or(TRIALS, QUICK_TRIALS);
    let coverages = COVERAGES;
    let runs = parts(ctx, trials, coverages, Connectivity::Four)?;
    let runs8 = parts(ctx, trials, coverages, Connectivity::Eight)?;
    let floor = super::team_floor::run(ctx, PAPER_SPEEDUP)?;
    let m = Measured::of(&runs, coverages, ctx.seed);
    let m8 = Measured::of(&runs8, coverages, ctx.seed);
    let mut figure = Figure::bands(
        spec.name,
        caption(&m, trials, coverages),
        "coverage index",
        "team cover time (rounds)",
    );
    figure.style = FigureStyle::ErrorBars;
    let all: Vec<GridPart> = runs.into_iter().chain(runs8).collect();
    let mut r = grid_part::report(
        spec,
        format!("{ROBOTS} robots on a {SIDE} x {SIDE} grid: shared vs private markings"),
        ctx,
        trials,
        figure,
        &all,
    );
    let [shared, private, shared8, private8] = &all[..] else {
        unreachable!("two marking modes at two connectivities")
    };
    r.parameters = parameters(coverages);
    r.parameters.push(ctx.trail_parameter());
    r.parameters.extend(floor.parameters);
    r.rows = rows(shared, private, &m, coverages, Connectivity::Four);
    r.rows
        .extend(rows(shared8, private8, &m8, coverages, Connectivity::Eight));
    r.rows.extend(floor.rows);
    r.checks = checks(&m, coverages, Connectivity::Four);
    r.checks.extend(checks(&m8, coverages, Connectivity::Eight));
    r.checks.extend(floor.checks);
    r.notes = notes(shared, &m, Connectivity::Four);
    r.notes.extend(
        notes(shared8, &m8, Connectivity::Eight)
            .into_iter()
            .skip(STANDING_NOTES),
    );
    r.notes.extend(floor.notes);
    let mut missing = std::mem::take(&mut r.missing);
    missing.extend(floor.missing);
    r.set_missing(missing);
    Ok(r)
}

/// The team on the open grid with shared markings, then with private ones, moving
/// between `connectivity` neighbours.
fn parts(
    ctx: &Context,
    trials: u64,
    coverages: usize,
    connectivity: Connectivity,
) -> Result<[GridPart; 2], ExperimentError> {
    let rule = Rule::ModifiedNodeCounting { k: DEFAULT_K };
    let grid = Grid::open(SIDE, SIDE, connectivity)?;
    let n = connectivity.directions();
    let part = |label: &str, markings| {
        let config = GridConfig {
            robots: ROBOTS,
            markings,
            start: Start::Corner,
            ..GridConfig::new(grid.clone(), rule)
        };
        GridPart::run(ctx, label, &config, trials, coverages)
    };
    Ok([
        part(
            &format!("shared markings, {n}-connectivity"),
            Markings::Shared,
        )?,
        part(
            &format!("private markings, {n}-connectivity"),
            Markings::Private,
        )?,
    ])
}

/// The speed-up of shared markings over private ones.
struct Measured {
    /// Private / shared, first cover time.
    first_ratio: Option<Estimate>,
    /// Private / shared, per-trial means over every coverage.
    window_ratio: Option<Estimate>,
}

impl Measured {
    fn of([shared, private]: &[GridPart; 2], coverages: usize, seed: u64) -> Self {
        // One stream for both ratios, in this order.
        let mut rng = bootstrap::rng(seed, 2);
        let first_ratio =
            bootstrap::ratio_of_means(&private.column(1), &shared.column(1), &mut rng, "x");
        let window_ratio = bootstrap::ratio_of_means(
            &private.window_means(1, coverages),
            &shared.window_means(1, coverages),
            &mut rng,
            "x",
        );
        Self {
            first_ratio,
            window_ratio,
        }
    }
}

/// The speed-up beside the journal's, and both first cover times, at `connectivity`.
fn rows(
    shared: &GridPart,
    private: &GridPart,
    m: &Measured,
    coverages: usize,
    connectivity: Connectivity,
) -> Vec<Row> {
    let c = format!("{}-connectivity", connectivity.directions());
    vec![
        Row {
            quantity: format!("speed-up: first cover time private / shared, {c}"),
            paper: format!("{PAPER_SPEEDUP}x"),
            paper_value: Some(PAPER_SPEEDUP),
            measured: m.first_ratio.clone(),
        },
        Row {
            quantity: format!("first cover time, shared markings, {c}"),
            paper: "not given".into(),
            paper_value: None,
            measured: bootstrap::mean(&shared.column(1), "rounds"),
        },
        Row {
            quantity: format!("first cover time, private markings, {c}"),
            paper: "not given".into(),
            paper_value: None,
            measured: bootstrap::mean(&private.column(1), "rounds"),
        },
        Row {
            quantity: format!("speed-up over coverages 1-{coverages} (per-trial means), {c}"),
            paper: "not given".into(),
            paper_value: None,
            measured: m.window_ratio.clone(),
        },
    ]
}

/// Shared markings are faster, on the first coverage and over all, by the journal's
/// factor, at `connectivity`.
fn checks(m: &Measured, coverages: usize, connectivity: Connectivity) -> Vec<Check> {
    let c = format!("{}-connectivity", connectivity.directions());
    let above_one = |r: &&Estimate| above(r.ci95, 1.0, r.n);
    let detail = |r: &&Estimate| format!("private / shared = {}", fmt_ci(r));
    let (lo, hi) = (
        PAPER_SPEEDUP * (1.0 - SPEEDUP_TOLERANCE),
        PAPER_SPEEDUP * (1.0 + SPEEDUP_TOLERANCE),
    );
    vec![
        Check::decided(
            &format!("shared markings cover faster than private ones, {c}"),
            m.first_ratio.as_ref(),
            above_one,
            detail,
        ),
        Check::decided(
            &format!("the advantage lasts over coverages 1-{coverages}, {c}"),
            m.window_ratio.as_ref(),
            above_one,
            detail,
        ),
        Check::decided(
            &format!(
                "the journal's {PAPER_SPEEDUP}x, {c}: private / shared 95 % CI inside [{}, {}]x",
                fmt_num(lo),
                fmt_num(hi)
            ),
            m.first_ratio.as_ref(),
            |r| equivalence(r.ci95, lo, hi, r.n),
            detail,
        ),
    ]
}

/// The notes of [`notes`] that do not depend on the measurements (the first three).
const STANDING_NOTES: usize = 3;

/// How the team is timed, which rule stands in for the journal's, what private means,
/// the second coverage's spike, and how our speed-up compares with the journal's, at
/// `connectivity`.
fn notes(shared: &GridPart, m: &Measured, connectivity: Connectivity) -> Vec<String> {
    let c = format!("{}-connectivity", connectivity.directions());
    let k = DEFAULT_K;
    let mut notes = vec![
        "Cover time is the team's: coverage i completes when every cell has been visited by \
         some robot since coverage i-1 completed; time is in rounds (every robot moves once \
         per round, in robot order, so with shared markings a robot sees the markings of the \
         robots before it in the same round). The headline is the first coverage."
            .to_string(),
        format!(
            "The rule: the journal's grid study is not in our copy of the paper, so its rule, \
             start cells and connectivity are not known to us. We use the paper's model of \
             Pebbles, modified node counting with k = {k} (for a first coverage it behaves \
             almost like node counting: counts stay far below k), all robots starting on the \
             corner cell, and report both 4- and 8-neighbour moves."
        ),
        "Private markings: each robot reads and writes only its own counts, so the robots \
         know nothing of each other; they still share the coverage count."
            .to_string(),
    ];
    let (s1, s2) = (
        bootstrap::mean(&shared.column(1), "rounds"),
        bootstrap::mean(&shared.column(2), "rounds"),
    );
    if let (Some(s1), Some(s2)) = (s1, s2)
        && s2.ci95[0] > s1.ci95[1]
    {
        notes.push(format!(
            "{c}: with shared markings the second coverage ({} rounds) is slower than the first \
                 ({}): every robot starts on the corner cell, so the corner's neighbourhood \
                 carries the highest counts and is left for last. With random start cells the \
                 spike goes away (`antcov grid --size 25x25 --robots 14 --start random \
                 --coverages 5`).",
            fmt_num(s2.value),
            fmt_num(s1.value)
        ));
    }
    if let Some(r) = &m.first_ratio {
        let inside = r.ci95[0] <= PAPER_SPEEDUP && PAPER_SPEEDUP <= r.ci95[1];
        notes.push(if inside {
            format!("{c}: the journal's {PAPER_SPEEDUP}x lies inside our 95 % CI.")
        } else {
            format!(
                "{c}: the journal's {PAPER_SPEEDUP}x lies outside our 95 % CI [{}, {}]: the \
                 direction agrees, the size differs. Likely causes are the unknown details \
                 above (rule, start cells, connectivity, how the journal timed a team); we \
                 report our number rather than tune those to match.",
                fmt_num(r.ci95[0]),
                fmt_num(r.ci95[1])
            )
        });
    }
    notes
}

/// The figure's caption, with the measured speed-up.
fn caption(m: &Measured, trials: u64, coverages: usize) -> String {
    let k = DEFAULT_K;
    format!(
        "Team cover time of {ROBOTS} robots (modified node counting, k = {k}) on an open \
         {SIDE} x {SIDE} grid, each of the first {coverages} coverages, mean over {trials} \
         trials with 95 % CI error bars, shared vs private markings, with 4- and 8-neighbour \
         moves.{}",
        m.first_ratio
            .as_ref()
            .map(|r: &Estimate| format!(
                " With 4-neighbour moves private markings take {}x as long for the first coverage (journal: {PAPER_SPEEDUP}x).",
                fmt_num(r.value)
            ))
            .unwrap_or_default()
    )
}

fn parameters(coverages: usize) -> Vec<Parameter> {
    let k = DEFAULT_K;
    vec![
        Parameter::new(
            "grid",
            format!("{SIDE} x {SIDE}, open"),
            "journal grid study",
        ),
        Parameter::new("robots", ROBOTS, "journal grid study"),
        Parameter::new(
            "rule",
            format!("modified node counting, k = {k}"),
            "the paper's model of Pebbles (VII); the journal's rule is not in our copy",
        ),
        Parameter::new(
            "connectivity",
            "4 and 8, each reported",
            "not given by the journal",
        ),
        Parameter::new(
            "start",
            "all robots on the corner cell (0, 0)",
            "not given; the paper's runs start in a corner",
        ),
        Parameter::new(
            "coverages",
            coverages,
            "the first is the headline; four more show whether the advantage lasts",
        ),
    ]
}
