//! `node-counting` (paper section VII, Fig. 9): the modified node counting model of Pebbles
//! on an obstacle-free 15 x 15 grid over many coverages, beside node counting and a random
//! walk. The paper's claim: its cover time rises as the cells saturate, peaks (the peak
//! "is due to local minima in the trail density"), and then settles at the cover time of a
//! random walk; plain node counting stays small.

use ant_core::grid::{Connectivity, Grid};
use ant_core::grid_sim::GridConfig;
use ant_core::rules::{DEFAULT_K, Rule};

use super::bootstrap::{self, RESAMPLES};
use super::grid_part::{self, GridPart, MAX_STEPS};
use super::peak::Peak;
use super::report::{
    Check, Estimate, Figure, Parameter, Report, Row, equivalence, fmt_ci, fmt_num,
};
use super::{Context, ExperimentError, spec};

/// Side of the square grid, cells (paper VII: "an obstacle-free grid of size 15 by 15
/// cells").
pub const SIDE: usize = 15;

/// Coverages timed per trial: the peak with k = 170 comes near coverage 70, so 120 leaves
/// 50 coverages of the settled regime (the paper's Fig. 9 runs "a large number of
/// coverages" without saying how many).
pub const COVERAGES: usize = 120;

/// Coverages timed in `--quick`: still past the peak, with 25 settled coverages.
pub const QUICK_COVERAGES: usize = 100;

/// Trials per rule: the CI of the settled level is then about ±0.5 % of it, and the
/// whole experiment takes seconds in a release build.
pub const TRIALS: u64 = 1000;

/// Trials per rule in `--quick` (seconds in a debug build).
pub const QUICK_TRIALS: u64 = 16;

/// The settled level is the mean of the last this many coverages of each trial.
pub const SETTLE_WINDOW: usize = 20;

/// Equivalence margin of the "settles at the random-walk level" check, as a share of the
/// random-walk level: the settled level minus it must have its 95 % CI inside ±10 % of it
/// (two one-sided tests at 2.5 % each). The paper shows the levels on Fig. 9's log scale,
/// where a tenth is 0.04 decades, no wider than its lines; a larger gap would be visible.
/// Fixed before the check was first run with it.
pub const SETTLE_MARGIN: f64 = 0.1;

/// Runs the experiment.
pub fn run(ctx: &Context) -> Result<Report, ExperimentError> {
    let spec = spec("node-counting")?;
    let trials = ctx.trials_or(TRIALS, QUICK_TRIALS);
    let coverages = if ctx.quick {
        QUICK_COVERAGES
    } else {
        COVERAGES
    };
    let runs = parts(ctx, trials, coverages)?;
    let m = Measured::of(&runs, coverages, ctx.seed);
    let mut figure = Figure::bands(
        spec.name,
        caption(&m, trials),
        "coverage index",
        "cover time (rounds)",
    );
    figure.log_y = true;
    let mut r = grid_part::report(
        spec,
        format!("Modified node counting on a {SIDE} x {SIDE} grid over {coverages} coverages"),
        ctx,
        trials,
        figure,
        &runs,
    );
    r.parameters = parameters(coverages);
    r.rows = rows(&m, coverages);
    r.checks = checks(
        m.peak.as_ref(),
        m.first.as_ref(),
        m.diff.as_ref(),
        m.nc_late.as_ref(),
        m.rw_level.as_ref(),
        m.settle_from,
    );
    r.notes = notes(trials, runs.iter().map(|r| r.hit_cap).sum());
    let missing = std::mem::take(&mut r.missing);
    r.set_missing(missing);
    Ok(r)
}

/// The three rules on the open grid, `trials` trials of `coverages` coverages each:
/// modified node counting, node counting and a random walk, in that order.
fn parts(ctx: &Context, trials: u64, coverages: usize) -> Result<[GridPart; 3], ExperimentError> {
    let grid = Grid::open(SIDE, SIDE, Connectivity::Four)?;
    let k = DEFAULT_K;
    let part = |label: &str, rule| {
        let config = GridConfig::new(grid.clone(), rule);
        GridPart::run(ctx, label, &config, trials, coverages)
    };
    Ok([
        part(
            &format!("modified node counting (k = {k})"),
            Rule::ModifiedNodeCounting { k },
        )?,
        part("node counting", Rule::NodeCounting)?,
        part("random walk", Rule::RandomWalk)?,
    ])
}

/// What the three rules measured: modified node counting's first coverage, peak and
/// settled level against the random walk's level, and node counting's level.
struct Measured {
    /// First coverage of the settled window.
    settle_from: usize,
    /// Modified node counting's first cover time.
    first: Option<Estimate>,
    /// Its mean cover time over the settled window.
    settled: Option<Estimate>,
    /// The random walk's mean cover time over coverages 2 to the last.
    rw_level: Option<Estimate>,
    /// Node counting's mean cover time over the settled window.
    nc_late: Option<Estimate>,
    /// Settled level minus the random-walk level.
    diff: Option<Estimate>,
    /// Modified node counting's peak.
    peak: Option<Peak>,
    /// Its settled level over its first cover time, paired by trial.
    settled_over_first: Option<Estimate>,
}

impl Measured {
    fn of([mnc, nc, rw]: &[GridPart; 3], coverages: usize, seed: u64) -> Self {
        let settle_from = coverages + 1 - SETTLE_WINDOW;
        // A random walk's coverages from the second on start wherever the previous one
        // ended, like the late coverages of modified node counting; its first starts in
        // the corner.
        let rw_level_values = rw.window_means(2, coverages);
        // Only trials that completed every coverage, so every curve point is over the
        // same trials.
        let full: Vec<&[f64]> = mnc
            .cover_times
            .iter()
            .filter(|t| t.len() == mnc.coverages)
            .map(Vec::as_slice)
            .collect();
        Self {
            settle_from,
            first: bootstrap::mean(&mnc.column(1), "rounds"),
            settled: bootstrap::mean(&mnc.window_means(settle_from, coverages), "rounds"),
            rw_level: bootstrap::mean(&rw_level_values, "rounds"),
            nc_late: bootstrap::mean(&nc.window_means(settle_from, coverages), "rounds"),
            diff: bootstrap::difference(
                &mnc.window_means(settle_from, coverages),
                &rw_level_values,
                "rounds",
            ),
            peak: Peak::of(&full, &rw_level_values, seed, "rounds"),
            settled_over_first: settled_over_first(mnc, settle_from, coverages, seed),
        }
    }
}

/// Per trial that completed every coverage, its mean cover time over the settled window
/// over its first cover time, as a paired ratio of means.
fn settled_over_first(
    mnc: &GridPart,
    settle_from: usize,
    coverages: usize,
    seed: u64,
) -> Option<Estimate> {
    bootstrap::paired_ratio(
        &mnc.cover_times
            .iter()
            .filter(|t| t.len() == coverages)
            .map(|t| t[settle_from - 1..].iter().sum::<f64>() / SETTLE_WINDOW as f64)
            .collect::<Vec<_>>(),
        &mnc.cover_times
            .iter()
            .filter(|t| t.len() == coverages)
            .map(|t| t[0])
            .collect::<Vec<_>>(),
        &mut bootstrap::rng(seed, 3),
        "x",
    )
}

/// The peak, the first and settled levels, the random-walk and node-counting levels.
fn rows(m: &Measured, coverages: usize) -> Vec<Row> {
    let (peak, settle_from) = (&m.peak, m.settle_from);
    vec![
        Row {
            quantity: "modified NC peak / random-walk level".into(),
            paper: "> 1 (peaks above the random walk)".into(),
            paper_value: None,
            measured: peak.as_ref().and_then(|p| p.ratio.clone()),
        },
        Row {
            quantity: "modified NC peak coverage index".into(),
            paper: "a peak (Fig. 9; index not given)".into(),
            paper_value: None,
            measured: peak.as_ref().map(|p| p.index.clone()),
        },
        Row {
            quantity: "modified NC peak cover time".into(),
            paper: "not given for the grid".into(),
            paper_value: None,
            measured: peak.as_ref().map(|p| p.height.clone()),
        },
        Row {
            quantity: "modified NC peak / first coverage".into(),
            paper: "not given for the grid".into(),
            paper_value: None,
            measured: peak.as_ref().map(|p| p.over_first.clone()),
        },
        Row {
            quantity: "modified NC first coverage".into(),
            paper: "not given".into(),
            paper_value: None,
            measured: m.first.clone(),
        },
        Row {
            quantity: format!("modified NC settled level (coverages {settle_from}-{coverages})"),
            paper: "the random-walk level".into(),
            paper_value: None,
            measured: m.settled.clone(),
        },
        Row {
            quantity: "modified NC settled level / first coverage".into(),
            paper: "~40x for simulated Pebbles, 10 x 10 m (VII)".into(),
            paper_value: None,
            measured: m.settled_over_first.clone(),
        },
        Row {
            quantity: format!("random-walk level (coverages 2-{coverages})"),
            paper: "(reference)".into(),
            paper_value: None,
            measured: m.rw_level.clone(),
        },
        Row {
            quantity: "settled level - random-walk level".into(),
            paper: "0 (settles at the random-walk level)".into(),
            paper_value: Some(0.0),
            measured: m.diff.clone(),
        },
        Row {
            quantity: format!("node counting level (coverages {settle_from}-{coverages})"),
            paper: "remains small over time".into(),
            paper_value: None,
            measured: m.nc_late.clone(),
        },
    ]
}

/// The figure's caption: what is drawn, and the peak and levels it shows.
fn caption(m: &Measured, trials: u64) -> String {
    let k = DEFAULT_K;
    format!(
        "Cover time of each successive coverage of an open {SIDE} x {SIDE} grid by one robot \
         starting in a corner (4-neighbour moves), mean over {trials} trials per rule with \
         shaded 95 % CI bands, log scale.{}",
        match (&m.peak, &m.settled, &m.rw_level) {
            (Some(p), Some(s), Some(r)) => format!(
                " Modified node counting (k = {k}) rises to a peak of {} rounds at coverage {} \
                 ({}x the random-walk level) and settles at {} rounds, beside {} for the random \
                 walk; node counting stays near its first cover time.",
                fmt_num(p.height.value),
                p.index.value,
                fmt_num(p.ratio.as_ref().map_or(f64::NAN, |r| r.value)),
                fmt_num(s.value),
                fmt_num(r.value)
            ),
            _ => String::new(),
        }
    )
}

/// How cover time is counted, how the peak is estimated, and the trials that hit the cap.
fn notes(trials: u64, hit_cap: usize) -> Vec<String> {
    let mut notes = vec![
        "Cover time is counted in moves of the robot (rounds); coverage i completes when every \
         cell has been visited since coverage i-1 completed, so coverages of one trial are \
         consecutive and not independent. CIs are therefore taken over trials: of a \
         coverage's cover time, or of each trial's mean over a window of coverages."
            .to_string(),
        format!(
            "The peak is the maximum over coverage indices of the mean curve; its index, height \
             and ratio to the random-walk level have percentile-bootstrap CIs over trials \
             ({RESAMPLES} resamples, fixed seed). The maximum of a noisy curve is biased up a \
             little; with {trials} trials the bias is well inside the CI."
        ),
        "The paper gives no numbers for the grid model (only Fig. 9's curves), so the check \
         is the shape: rise, peak above the random walk, settle at the random-walk level."
            .to_string(),
    ];
    if hit_cap > 0 {
        notes.push(format!(
            "{hit_cap} trials hit the step cap of {MAX_STEPS} rounds: their missing coverages \
             are counted as not completed."
        ));
    }
    notes
}

fn parameters(coverages: usize) -> Vec<Parameter> {
    let k = DEFAULT_K;
    vec![
        Parameter::new("grid", format!("{SIDE} x {SIDE}, open"), "paper VII"),
        Parameter::new("k", k, "paper VII: \"we use k = 170\""),
        Parameter::new(
            "connectivity",
            4,
            "the paper's grid moves to neighbouring cells; 4-neighbour is the usual reading",
        ),
        Parameter::new(
            "start",
            "corner cell (0, 0)",
            "the physical runs start in a corner (paper VI-B2 \"the start corner\")",
        ),
        Parameter::new("coverages", coverages, "past the peak with room to settle"),
        Parameter::new(
            "settle_window",
            SETTLE_WINDOW,
            "the last coverages of each trial, averaged per trial",
        ),
        Parameter::new(
            "settle_margin",
            format!("±{:.0} % of the random-walk level", 100.0 * SETTLE_MARGIN),
            "equivalence margin: on Fig. 9's log scale no wider than a line",
        ),
        Parameter::new(
            "max_steps",
            MAX_STEPS,
            "safety cap per trial, never reached",
        ),
    ]
}

fn checks(
    peak: Option<&Peak>,
    first: Option<&Estimate>,
    diff: Option<&Estimate>,
    nc_late: Option<&Estimate>,
    rw: Option<&Estimate>,
    settle_from: usize,
) -> Vec<Check> {
    vec![
        Check::on(
            "the cover time rises: peak above the first coverage",
            peak.zip(first),
            |(p, f)| p.height.ci95[0] > f.ci95[1],
            |(p, f)| format!("peak {} vs first {} rounds", fmt_ci(&p.height), fmt_ci(f)),
        ),
        Check::on(
            "the peak is above the random-walk level",
            peak.and_then(|p| p.ratio.as_ref()),
            |r| r.ci95[0] > 1.0,
            |r| format!("peak / random walk = {}", fmt_ci(r)),
        ),
        Check::on(
            "the peak comes before the settled window",
            peak,
            |p| p.index.ci95[1] < settle_from as f64,
            |p| {
                format!(
                    "peak at coverage {} [{}, {}], window from {settle_from}",
                    p.index.value, p.index.ci95[0], p.index.ci95[1]
                )
            },
        ),
        Check::decided(
            &format!(
                "it settles at the random-walk level: settled minus random-walk level, 95 % \
                 CI inside ±{:.0} % of that level",
                100.0 * SETTLE_MARGIN
            ),
            diff.zip(rw),
            |(d, r)| {
                let m = SETTLE_MARGIN * r.value;
                equivalence(d.ci95, -m, m, d.n)
            },
            |(d, r)| {
                format!(
                    "settled - random walk = {} rounds, margin ±{} rounds",
                    fmt_ci(d),
                    fmt_num(SETTLE_MARGIN * r.value)
                )
            },
        ),
        Check::on(
            "node counting stays small: below the random-walk level",
            nc_late.zip(rw),
            |(n, r)| n.ci95[1] < r.ci95[0],
            |(n, r)| {
                format!(
                    "node counting {} vs random walk {} rounds",
                    fmt_ci(n),
                    fmt_ci(r)
                )
            },
        ),
    ]
}
