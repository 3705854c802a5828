//! The physics half of `team`: ten simulated Pebbles on the factory floor, sharing their
//! trails (the paper's team) or each sensing only its own (`run.trails = "private"`),
//! timed to the team's first coverage. The journal's 2.95x comes from its grid study;
//! this part asks whether shared trails help a physical team as much.

use ant_sim::world::World;
use ant_sim::world::schema::TrailSharing;

use super::Context;
use super::bootstrap;
use super::output::{Check, Estimate, Parameter, Row, fmt_ci, fmt_num};
use super::physics_part::{PhysicsPart, PhysicsSetup, Sampling};

/// The floor: the bundled factory with its ten robots and cleaning.
pub const WORLD: &str = "factory-25x25";

/// `--quick`: three robots in the 3 x 4.5 m arena, small enough for a debug build.
pub const QUICK_WORLD: &str = "arena-3x4.5";

/// Robots in the `--quick` team.
pub const QUICK_ROBOTS: u32 = 3;

/// Trials per trail mode: a first coverage of the ten-robot floor takes about 35 s of
/// CPU at the physics speed measured when this was written, so 8 + 8 fit the ten-minute
/// budget on two cores with the grid part.
pub const TRIALS: u64 = 8;

/// Trials per trail mode in `--quick`.
pub const QUICK_TRIALS: u64 = 3;

/// Cap per trial, simulated seconds: 30 hours, several times the slowest first coverage
/// seen (about 8.4 hours).
pub const MAX_TIME: f64 = 30.0 * 3600.0;

/// Covered fraction whose time is reported beside the full first coverage: the last
/// few patches of the floor (in corners and beside machines) take most of a first
/// coverage (one trial of the ten robots: 94 % by 2 h, 99.5 % by 4.5 h, complete at
/// 14.5 h), so the time to 95 % compares how the two teams spread over the floor, and the
/// full cover time how they find the last patches.
pub const MOSTLY_COVERED: f64 = 0.95;

/// Interval of the covered-fraction samples, seconds (the resolution of the 95 % time).
pub const SAMPLE_EVERY: f64 = 30.0;

/// Sample interval in `--quick`, where 95 % comes within minutes, seconds.
pub const QUICK_SAMPLE_EVERY: f64 = 5.0;

/// What the floor part adds to the `team` report.
pub struct FloorTeam {
    /// Paper-vs-measured rows.
    pub rows: Vec<Row>,
    /// Direction checks.
    pub checks: Vec<Check>,
    /// Parameters of this part.
    pub parameters: Vec<Parameter>,
    /// Notes for the reader.
    pub notes: Vec<String>,
    /// What an interrupted run left out.
    pub missing: Vec<String>,
}

/// `world` with its trails set to `sharing`.
fn with_trails(world: &World, sharing: TrailSharing) -> anyhow::Result<World> {
    let mut spec = world.spec().clone();
    spec.run.trails = sharing;
    Ok(World::from_spec(spec, world.origin())?)
}

/// Runs both trail modes on the floor (or the `--quick` arena).
pub fn run(ctx: &Context, paper_speedup: f64) -> anyhow::Result<FloorTeam> {
    let (name, world) = if ctx.quick {
        let w = World::bundled(QUICK_WORLD)?.with_robot_count(QUICK_ROBOTS)?;
        (QUICK_WORLD, w)
    } else {
        (WORLD, World::bundled(WORLD)?)
    };
    let robots = world.robot_count();
    let trials = ctx.trials_or(TRIALS, QUICK_TRIALS);
    let every = if ctx.quick {
        QUICK_SAMPLE_EVERY
    } else {
        SAMPLE_EVERY
    };
    let mut parts = Vec::new();
    for (label, sharing) in [
        ("floor, shared trails", TrailSharing::Shared),
        ("floor, private trails", TrailSharing::Private),
    ] {
        let setup = PhysicsSetup {
            world: with_trails(&world, sharing)?,
            coverages: 1,
            max_time: MAX_TIME,
            sample: Some(Sampling {
                every,
                until: MAX_TIME,
            }),
            stop_when: None,
        };
        parts.push(PhysicsPart::run(ctx, label, &setup, trials)?);
    }
    let [shared, private] = &parts[..] else {
        unreachable!("two parts")
    };
    let minutes = |p: &PhysicsPart| -> Vec<f64> { p.column(1).iter().map(|s| s / 60.0).collect() };
    // Minutes until the first coverage reached MOSTLY_COVERED, from the samples.
    let mostly = |p: &PhysicsPart| -> Vec<f64> {
        p.trials
            .iter()
            .filter_map(|t| t.fraction.iter().position(|&f| f >= MOSTLY_COVERED))
            .map(|i| i as f64 * every / 60.0)
            .collect()
    };
    let mut rng = bootstrap::rng(ctx.seed, 3);
    let ratio = bootstrap::ratio_of_means(&minutes(private), &minutes(shared), &mut rng, "x");
    let mostly_ratio = bootstrap::ratio_of_means(&mostly(private), &mostly(shared), &mut rng, "x");
    let pct = MOSTLY_COVERED * 100.0;
    let rows = vec![
        Row {
            quantity: format!("floor: first cover time, {robots} robots, shared trails"),
            paper: "not given".into(),
            paper_value: None,
            measured: bootstrap::mean(&minutes(shared), "min"),
        },
        Row {
            quantity: format!("floor: first cover time, {robots} robots, private trails"),
            paper: "not given".into(),
            paper_value: None,
            measured: bootstrap::mean(&minutes(private), "min"),
        },
        Row {
            quantity: "floor: speed-up private / shared".into(),
            paper: format!("{paper_speedup}x (grid study)"),
            paper_value: Some(paper_speedup),
            measured: ratio.clone(),
        },
        Row {
            quantity: format!("floor: time to {pct} % covered, shared trails"),
            paper: "not given".into(),
            paper_value: None,
            measured: bootstrap::mean(&mostly(shared), "min"),
        },
        Row {
            quantity: format!("floor: time to {pct} % covered, private trails"),
            paper: "not given".into(),
            paper_value: None,
            measured: bootstrap::mean(&mostly(private), "min"),
        },
        Row {
            quantity: format!("floor: time to {pct} % covered, private / shared"),
            paper: "not given".into(),
            paper_value: None,
            measured: mostly_ratio.clone(),
        },
        Row {
            quantity: "floor: trials not completing coverage 1".into(),
            paper: "none".into(),
            paper_value: None,
            measured: bootstrap::proportion(
                shared.not_completed(1) + private.not_completed(1),
                shared.trials.len() + private.trials.len(),
            ),
        },
    ];
    let checks = vec![
        Check::on(
            "floor: shared trails cover faster than private ones",
            ratio.as_ref(),
            |r: &&Estimate| r.ci95[0] > 1.0,
            |r: &&Estimate| format!("private / shared = {}", fmt_ci(r)),
        ),
        Check::on(
            &format!("floor: shared trails reach {pct} % covered sooner than private ones"),
            mostly_ratio.as_ref(),
            |r: &&Estimate| r.ci95[0] > 1.0,
            |r: &&Estimate| format!("private / shared = {}", fmt_ci(r)),
        ),
    ];
    let mut notes = vec![format!(
        "Floor part: {robots} simulated Pebbles on {name} (its start poses, cleaning as the \
         world file sets it), timed to the team's first coverage, {trials} trials per trail \
         mode with the same seeds. Private trails give each robot its own raster: it draws \
         on and senses only that one, so the robots know of each other only by bumping and \
         by their IR rangers."
    )];
    if let Some(r) = &ratio {
        notes.push(if r.ci95[0] > 1.0 {
            format!(
                "On the floor, private trails take {}x as long as shared ones for the whole \
                 first coverage.",
                fmt_num(r.value)
            )
        } else {
            format!(
                "On the floor, shared trails are not measurably faster than private ones for \
                 the whole first coverage (private / shared = {}): its length is set by the \
                 last few patches, which the teams find as slowly with or without each \
                 other's trails. Reported, not tuned.",
                fmt_ci(r)
            )
        });
    }
    if let Some(m) = &mostly_ratio {
        notes.push(format!(
            "To {pct} % covered, private / shared = {}: {}.",
            fmt_ci(m),
            if m.ci95[0] > 1.0 {
                "sharing trails spreads the team over the floor faster, the grid study's \
                 direction, smaller than its 2.95x"
            } else {
                "not measurably different either"
            }
        ));
    }
    Ok(FloorTeam {
        rows,
        checks,
        parameters: vec![
            Parameter::new("floor world", name, "the paper's factory floor (VIII)"),
            Parameter::new("floor robots", robots, "the world file's team"),
            Parameter::new(
                "floor trials",
                trials,
                "per trail mode; a ten-robot first coverage costs ~35 s of CPU",
            ),
            Parameter::new(
                "floor max_time",
                format!("{MAX_TIME} s"),
                "cap per trial, several times the slowest first coverage seen",
            ),
        ],
        notes,
        missing: parts.iter().filter_map(PhysicsPart::missing).collect(),
    })
}
