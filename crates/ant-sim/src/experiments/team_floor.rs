//! The physics half of `team`: ten simulated Pebbles on the factory floor, sharing their
//! trails (the paper's team) or each sensing only its own (`run.trails = "private"`),
//! timed to the team's first coverage, with the robots cleaning (the paper's factory,
//! section VIII) and without. The journal's 2.95x comes from its grid study, whose
//! markings are never removed; this part asks whether shared trails help a physical team
//! as much, and whether cleaning, which wipes team-mates' trails too, takes that away.

use crate::schema::TrailSharing;
use crate::world::World;

use super::bootstrap;
use super::physics_part::{PhysicsPart, PhysicsSetup, Sampling};
use super::report::{Check, Estimate, Parameter, Row, above, fmt_ci};
use super::{Context, ExperimentError};

/// The floor: the bundled factory with its ten robots (run with its cleaning and without).
pub const WORLD: &str = "factory-25x25";

/// `--quick`: three robots in the 3 x 4.5 m arena, small enough for a debug build.
pub const QUICK_WORLD: &str = "arena-3x4.5";

/// Robots in the `--quick` team.
pub const QUICK_ROBOTS: u32 = 3;

/// Trials per trail mode and cleaning setting: 20, so that every row rests on n ≥ 20 (16
/// put the private / shared ratio's 95 % CI at about ±20 % of it, enough to tell a ratio
/// of 0.7 or 1.3 from 1). A ten-robot first coverage of the floor with drops takes a few
/// seconds to half a minute of CPU.
pub const TRIALS: u64 = 20;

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

/// `world` with its trails set to `sharing` and its robots cleaning or not.
fn variant(world: &World, sharing: TrailSharing, cleaning: bool) -> Result<World, ExperimentError> {
    let mut spec = world.spec().clone();
    spec.run.trails = sharing;
    spec.trail.cleaning.enabled = cleaning;
    Ok(World::from_spec(spec, world.origin())?)
}

/// What a pair's notes read: its name and its two ratios.
struct Ratios<'a> {
    name: &'a str,
    ratio: Option<&'a Estimate>,
    mostly_ratio: Option<&'a Estimate>,
}

/// One floor, run with shared and with private trails, and what the pair measured.
struct Pair {
    /// How the rows and checks name this floor ("floor", "floor without cleaning").
    name: &'static str,
    shared: PhysicsPart,
    private: PhysicsPart,
    /// Private / shared, full first coverage.
    ratio: Option<Estimate>,
    /// Private / shared, time to [`MOSTLY_COVERED`].
    mostly_ratio: Option<Estimate>,
}

/// Minutes of each trial's first coverage.
fn minutes(p: &PhysicsPart) -> Vec<f64> {
    p.column(1).iter().map(|s| s / 60.0).collect()
}

/// Minutes until each trial's first coverage reached [`MOSTLY_COVERED`], from the samples
/// taken every `every` seconds.
fn mostly(p: &PhysicsPart, every: f64) -> Vec<f64> {
    p.trials
        .iter()
        .filter_map(|t| t.fraction.iter().position(|&f| f >= MOSTLY_COVERED))
        .map(|i| i as f64 * every / 60.0)
        .collect()
}

impl Pair {
    /// Runs `world` with both trail modes, `trials` each with the same seeds.
    fn run(
        ctx: &Context,
        name: &'static str,
        world: &World,
        cleaning: bool,
        trials: u64,
        every: f64,
        stream: u64,
    ) -> Result<Self, ExperimentError> {
        let part = |mode: &str, sharing| -> Result<PhysicsPart, ExperimentError> {
            let setup = PhysicsSetup {
                world: variant(world, sharing, cleaning)?,
                coverages: 1,
                max_time: MAX_TIME,
                sample: Some(Sampling {
                    every,
                    until: MAX_TIME,
                }),
                stop_when: None,
            };
            PhysicsPart::run(ctx, &format!("{name}, {mode}"), &setup, trials)
        };
        let shared = part("shared trails", TrailSharing::Shared)?;
        let private = part("private trails", TrailSharing::Private)?;
        let mut rng = bootstrap::rng(ctx.seed, stream);
        let ratio = bootstrap::ratio_of_means(&minutes(&private), &minutes(&shared), &mut rng, "x");
        let mostly_ratio = bootstrap::ratio_of_means(
            &mostly(&private, every),
            &mostly(&shared, every),
            &mut rng,
            "x",
        );
        Ok(Self {
            name,
            shared,
            private,
            ratio,
            mostly_ratio,
        })
    }

    /// Paper-vs-measured rows; `paper_speedup` goes beside the headline ratio.
    fn rows(&self, robots: usize, every: f64, paper_speedup: Option<f64>) -> Vec<Row> {
        let name = self.name;
        let pct = MOSTLY_COVERED * 100.0;
        let not_given = |quantity: String, measured: Option<Estimate>| Row {
            quantity,
            paper: "not given".into(),
            paper_value: None,
            measured,
        };
        vec![
            not_given(
                format!("{name}: first cover time, {robots} robots, shared trails"),
                bootstrap::mean(&minutes(&self.shared), "min"),
            ),
            not_given(
                format!("{name}: first cover time, {robots} robots, private trails"),
                bootstrap::mean(&minutes(&self.private), "min"),
            ),
            Row {
                quantity: format!("{name}: speed-up private / shared"),
                paper: paper_speedup.map_or("not given".into(), |p| format!("{p}x (grid study)")),
                paper_value: paper_speedup,
                measured: self.ratio.clone(),
            },
            not_given(
                format!("{name}: time to {pct} % covered, shared trails"),
                bootstrap::mean(&mostly(&self.shared, every), "min"),
            ),
            not_given(
                format!("{name}: time to {pct} % covered, private trails"),
                bootstrap::mean(&mostly(&self.private, every), "min"),
            ),
            not_given(
                format!("{name}: time to {pct} % covered, private / shared"),
                self.mostly_ratio.clone(),
            ),
            Row {
                quantity: format!("{name}: trials not completing coverage 1"),
                paper: "none".into(),
                paper_value: None,
                measured: bootstrap::proportion(
                    self.shared.not_completed(1) + self.private.not_completed(1),
                    self.shared.trials.len() + self.private.trials.len(),
                ),
            },
        ]
    }

    /// What the notes read of this pair.
    fn ratios(&self) -> Ratios<'_> {
        Ratios {
            name: self.name,
            ratio: self.ratio.as_ref(),
            mostly_ratio: self.mostly_ratio.as_ref(),
        }
    }

    /// "Shared trails cover faster": the whole first coverage.
    fn faster_check(&self) -> Check {
        Check::decided(
            &format!(
                "{}: shared trails cover faster than private ones",
                self.name
            ),
            self.ratio.as_ref(),
            |r: &&Estimate| above(r.ci95, 1.0, r.n),
            |r: &&Estimate| format!("private / shared = {}", fmt_ci(r)),
        )
    }
}

/// Runs both trail modes on the floor (or the `--quick` arena), as the world file has it
/// (with cleaning, the paper's factory) and with cleaning switched off.
pub fn run(ctx: &Context, paper_speedup: f64) -> Result<FloorTeam, ExperimentError> {
    let (name, world) = if ctx.quick {
        let w = ctx
            .simulated_pebbles_world(QUICK_WORLD)?
            .with_robot_count(QUICK_ROBOTS)?;
        (QUICK_WORLD, w)
    } else {
        (WORLD, ctx.simulated_pebbles_world(WORLD)?)
    };
    let robots = world.robot_count();
    let trials = ctx.trials_or(TRIALS, QUICK_TRIALS);
    let every = if ctx.quick {
        QUICK_SAMPLE_EVERY
    } else {
        SAMPLE_EVERY
    };
    // The quick arena has no cleaning of its own; it gets the factory's, so both
    // variants run there too.
    let cleaning = Pair::run(ctx, "floor", &world, true, trials, every, 3)?;
    let bare = Pair::run(
        ctx,
        "floor without cleaning",
        &world,
        false,
        trials,
        every,
        4,
    )?;
    let mut rows = cleaning.rows(robots, every, Some(paper_speedup));
    rows.extend(bare.rows(robots, every, None));
    let missing = [&cleaning, &bare]
        .into_iter()
        .flat_map(|p| [p.shared.missing(), p.private.missing()])
        .flatten()
        .collect();
    let parts = [
        &cleaning.shared,
        &cleaning.private,
        &bare.shared,
        &bare.private,
    ];
    let mut checks = checks(&cleaning, &bare);
    checks.push(super::terrain::no_stuck_check(&parts));
    let mut notes = notes(&cleaning.ratios(), &bare.ratios(), name, robots, trials);
    let square = if ctx.quick { 0.5 } else { 2.5 };
    notes.extend(
        parts
            .iter()
            .filter_map(|p| super::terrain::stuck_summary(p, square)),
    );
    Ok(FloorTeam {
        rows,
        checks,
        parameters: parameters(name, robots, trials),
        notes,
        missing,
    })
}

/// Shared trails cover faster (with cleaning and without), and reach
/// [`MOSTLY_COVERED`] sooner with cleaning.
fn checks(cleaning: &Pair, bare: &Pair) -> Vec<Check> {
    let pct = MOSTLY_COVERED * 100.0;
    vec![
        cleaning.faster_check(),
        Check::decided(
            &format!("floor: shared trails reach {pct} % covered sooner than private ones"),
            cleaning.mostly_ratio.as_ref(),
            |r: &&Estimate| above(r.ci95, 1.0, r.n),
            |r: &&Estimate| format!("private / shared = {}", fmt_ci(r)),
        ),
        bare.faster_check(),
    ]
}

/// What a private / shared time ratio says of sharing trails, by its 95 % CI; ordered
/// from worst to best.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Sharing {
    /// The CI lies below 1: private trails are faster.
    Slower,
    /// The CI contains 1.
    NoDifference,
    /// The CI lies above 1: shared trails are faster, the grid study's direction.
    Faster,
}

impl Sharing {
    fn of(ratio: &Estimate) -> Self {
        if ratio.ci95[0] > 1.0 {
            Sharing::Faster
        } else if ratio.ci95[1] < 1.0 {
            Sharing::Slower
        } else {
            Sharing::NoDifference
        }
    }

    fn says(self) -> &'static str {
        match self {
            Sharing::Faster => "shared trails are faster, the grid study's direction",
            Sharing::NoDifference => "not measurably different",
            Sharing::Slower => "shared trails are slower: the opposite of the grid study",
        }
    }
}

/// What the floor part runs, and what the two pairs' ratios say.
fn notes(cleaning: &Ratios, bare: &Ratios, name: &str, robots: usize, trials: u64) -> Vec<String> {
    let pct = MOSTLY_COVERED * 100.0;
    let mut notes = vec![format!(
        "Floor part: {robots} simulated Pebbles on {name} (its start poses), timed to the \
         team's first coverage, {trials} trials per trail mode with the same seeds, once \
         with the robots cleaning (the paper's factory, VIII) and once without. Private \
         trails give each robot its own raster: it draws on and senses only that one, so \
         the robots know of each other only by bumping and by their IR rangers."
    )];
    if let (Some(c), Some(b)) = (cleaning.ratio, bare.ratio) {
        notes.push(format!(
            "First coverage, private / shared: with cleaning {} ({}), without cleaning {} \
             ({}).",
            fmt_ci(c),
            Sharing::of(c).says(),
            fmt_ci(b),
            Sharing::of(b).says()
        ));
        if Sharing::of(c) < Sharing::of(b) {
            notes.push(
                "Sharing does worse with cleaning than without. The likely cause (not \
                 measured here): a cleaning robot wipes the trails under its cleaning areas, \
                 its team-mates' as much as its own, so with shared trails each robot erases \
                 what the others laid wherever it passes and what is left tells it little \
                 about where the team has been; with private trails it erases only its own. \
                 Reported, not tuned."
                    .to_string(),
            );
        }
    }
    for pair in [cleaning, bare] {
        if let Some(m) = pair.mostly_ratio {
            notes.push(format!(
                "{}: to {pct} % covered, private / shared = {}: {}.",
                pair.name,
                fmt_ci(m),
                Sharing::of(m).says()
            ));
        }
    }
    notes
}

fn parameters(name: &str, robots: usize, trials: u64) -> Vec<Parameter> {
    vec![
        Parameter::new("floor world", name, "the paper's factory floor (VIII)"),
        Parameter::new("floor robots", robots, "the world file's team"),
        Parameter::new(
            "floor trials",
            trials,
            "per trail mode and cleaning setting, as many as the CPU budget allows",
        ),
        Parameter::new(
            "floor cleaning",
            "on (default areas), then off",
            "on: the paper's factory; off: trails stay, as the grid study's markings do",
        ),
        Parameter::new(
            "floor max_time",
            format!("{MAX_TIME} s"),
            "cap per trial, several times the slowest first coverage seen",
        ),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ratio(lo: f64, hi: f64) -> Estimate {
        Estimate {
            value: (lo + hi) / 2.0,
            ci95: [lo, hi],
            n: 16,
            unit: "x".into(),
            method: "test".into(),
        }
    }

    #[test]
    fn a_ratio_says_faster_slower_or_neither_by_its_interval() {
        assert_eq!(Sharing::of(&ratio(1.1, 1.5)), Sharing::Faster);
        assert_eq!(Sharing::of(&ratio(0.57, 0.86)), Sharing::Slower);
        assert_eq!(Sharing::of(&ratio(0.89, 1.15)), Sharing::NoDifference);
        // An interval touching 1 does not decide.
        assert_eq!(Sharing::of(&ratio(1.0, 1.3)), Sharing::NoDifference);
        assert_eq!(Sharing::of(&ratio(0.7, 1.0)), Sharing::NoDifference);
        assert!(Sharing::Slower < Sharing::NoDifference && Sharing::NoDifference < Sharing::Faster);
    }

    fn pair<'a>(name: &'a str, ratio: &'a Estimate, mostly: Option<&'a Estimate>) -> Ratios<'a> {
        Ratios {
            name,
            ratio: Some(ratio),
            mostly_ratio: mostly,
        }
    }

    #[test]
    fn notes_say_which_way_each_ratio_points() {
        // The drop model's factory floor: slower with cleaning, no difference without.
        let (r, m) = (ratio(0.57, 0.86), ratio(0.67, 0.98));
        let c = pair("floor", &r, Some(&m));
        let (r2, m2) = (ratio(0.89, 1.15), ratio(1.1, 1.3));
        let b = pair("floor without cleaning", &r2, Some(&m2));
        let n = notes(&c, &b, "factory-25x25", 10, 16).join("\n");
        assert!(
            n.contains("with cleaning 0.715 [0.570, 0.860] (shared trails are slower"),
            "{n}"
        );
        assert!(
            n.contains("without cleaning 1.02 [0.890, 1.15] (not measurably different)"),
            "{n}"
        );
        assert!(
            n.contains("Sharing does worse with cleaning than without"),
            "{n}"
        );
        assert!(n.contains("floor: to 95 % covered, private / shared = 0.825 [0.670, 0.980]: shared trails are slower"), "{n}");
        assert!(n.contains("floor without cleaning: to 95 % covered, private / shared = 1.20 [1.10, 1.30]: shared trails are faster"), "{n}");
        // Sharing that helps as much with cleaning as without needs no explanation.
        let (r, r2) = (ratio(1.2, 1.6), ratio(1.1, 1.5));
        let c = pair("floor", &r, None);
        let b = pair("floor without cleaning", &r2, None);
        let n = notes(&c, &b, "factory-25x25", 10, 16).join("\n");
        assert!(!n.contains("Sharing does worse"), "{n}");
    }
}
