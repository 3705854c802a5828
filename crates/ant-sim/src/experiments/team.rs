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
    Check, Estimate, Figure, FigureStyle, Parameter, Report, Row, fmt_ci, fmt_num,
};
use super::{Context, ExperimentError, spec};

/// Side of the square grid, cells (journal: 25 x 25).
pub const SIDE: usize = 25;

/// Robots in the team (journal: 14).
pub const ROBOTS: usize = 14;

/// The journal's speed-up of shared over private markings.
pub const PAPER_SPEEDUP: f64 = 2.95;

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
    let runs = parts(ctx, trials, coverages)?;
    let floor = super::team_floor::run(ctx, PAPER_SPEEDUP)?;
    let m = Measured::of(&runs, coverages, ctx.seed);
    let mut figure = Figure::bands(
        spec.name,
        caption(&m, trials, coverages),
        "coverage index",
        "team cover time (rounds)",
    );
    figure.style = FigureStyle::ErrorBars;
    let mut r = grid_part::report(
        spec,
        format!("{ROBOTS} robots on a {SIDE} x {SIDE} grid: shared vs private markings"),
        ctx,
        trials,
        figure,
        &runs,
    );
    let [shared, private] = &runs;
    r.parameters = parameters(coverages);
    r.parameters.push(ctx.trail_parameter());
    r.parameters.extend(floor.parameters);
    r.rows = rows(shared, private, &m, coverages);
    r.rows.extend(floor.rows);
    r.checks = checks(&m, coverages);
    r.checks.extend(floor.checks);
    r.notes = notes(shared, &m);
    r.notes.extend(floor.notes);
    let mut missing = std::mem::take(&mut r.missing);
    missing.extend(floor.missing);
    r.set_missing(missing);
    Ok(r)
}

/// The team on the open grid with shared markings, then with private ones.
fn parts(ctx: &Context, trials: u64, coverages: usize) -> Result<[GridPart; 2], ExperimentError> {
    let rule = Rule::ModifiedNodeCounting { k: DEFAULT_K };
    let grid = Grid::open(SIDE, SIDE, Connectivity::Four)?;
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
        part("shared markings", Markings::Shared)?,
        part("private markings", Markings::Private)?,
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

/// The speed-up beside the journal's, and both first cover times.
fn rows(shared: &GridPart, private: &GridPart, m: &Measured, coverages: usize) -> Vec<Row> {
    vec![
        Row {
            quantity: "speed-up: first cover time private / shared".into(),
            paper: format!("{PAPER_SPEEDUP}x"),
            paper_value: Some(PAPER_SPEEDUP),
            measured: m.first_ratio.clone(),
        },
        Row {
            quantity: "first cover time, shared markings".into(),
            paper: "not given".into(),
            paper_value: None,
            measured: bootstrap::mean(&shared.column(1), "rounds"),
        },
        Row {
            quantity: "first cover time, private markings".into(),
            paper: "not given".into(),
            paper_value: None,
            measured: bootstrap::mean(&private.column(1), "rounds"),
        },
        Row {
            quantity: format!("speed-up over coverages 1-{coverages} (per-trial means)"),
            paper: "not given".into(),
            paper_value: None,
            measured: m.window_ratio.clone(),
        },
    ]
}

/// Shared markings are faster, on the first coverage and over all.
fn checks(m: &Measured, coverages: usize) -> Vec<Check> {
    let above_one = |r: &&Estimate| r.ci95[0] > 1.0;
    let detail = |r: &&Estimate| format!("private / shared = {}", fmt_ci(r));
    vec![
        Check::on(
            "shared markings cover faster than private ones",
            m.first_ratio.as_ref(),
            above_one,
            detail,
        ),
        Check::on(
            &format!("the advantage lasts over coverages 1-{coverages}"),
            m.window_ratio.as_ref(),
            above_one,
            detail,
        ),
    ]
}

/// How the team is timed, which rule stands in for the journal's, what private means,
/// the second coverage's spike, and how our speed-up compares with the journal's.
fn notes(shared: &GridPart, m: &Measured) -> Vec<String> {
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
             corner cell, 4-neighbour moves."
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
            "With shared markings the second coverage ({} rounds) is slower than the first \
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
            format!("The journal's {PAPER_SPEEDUP}x lies inside our 95 % CI.")
        } else {
            format!(
                "The journal's {PAPER_SPEEDUP}x lies outside our 95 % CI [{}, {}]: the \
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
         trials with 95 % CI error bars, shared vs private markings.{}",
        m.first_ratio
            .as_ref()
            .map(|r: &Estimate| format!(
                " Private markings take {}x as long for the first coverage (journal: {PAPER_SPEEDUP}x).",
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
        Parameter::new("connectivity", 4, "the usual grid model; not given"),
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
