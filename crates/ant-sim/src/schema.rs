//! The world file as written: serde types that mirror the TOML one to one, so that
//! `deny_unknown_fields` catches every typo and a loaded world can be written back out
//! (an MCAP log embeds it) and read again unchanged.
//!
//! Units in the file: metres, seconds, and **degrees** for angles (people write `90`, not
//! `1.5707963`); [`crate::world::World`] converts to radians. Points are `[x, y]` arrays. Every
//! default is a named constant below with the reason for its value; `worlds/README.md`
//! documents the same table for users.

use ant_core::controller::PebblesParams;
use serde::{Deserialize, Serialize};

use crate::robot::RobotParams;
use crate::trail::TrailParams;

/// The schema version this code reads. A file with any other `schema` is refused before
/// its fields are looked at, so that a newer file fails with "unsupported schema version"
/// instead of a confusing unknown-field error.
pub const SCHEMA_VERSION: u32 = 1;

/// Default coverage patch size, metres: 5 cm squares. The paper does not
/// say how it measured "swept at least once" (section VI-A); 5 cm is a sixth of the body's
/// width, fine enough that the covered fraction is not quantised visibly in Fig. 7's curve
/// and coarse enough (2 000 patches in the 2 × 2.5 m arena) to stay cheap.
pub const DEFAULT_PATCH: f64 = 0.05;

/// Default near-wall margin, metres: patches whose centre is closer than this to any wall
/// do not count for coverage. The paper excludes "patches close to walls" (section VI-A)
/// without a number; a quick kinematic model of Pebbles needed 0.3–0.4 m for its first
/// coverage to complete (obstacle avoidance keeps the body out of corners), so 0.30 m is
/// the starting point. A choice to calibrate; every cover time is reported with it.
pub const DEFAULT_WALL_MARGIN: f64 = 0.30;

/// Default kidnap distance, metres: the paper moved Pebbles "by a couple of meters in a
/// random direction" (section VI-B.2).
pub const DEFAULT_KIDNAP_DISTANCE: f64 = 2.0;

/// Default number of erased patches: "three sheets of paper" (paper section VI-B.3).
pub const DEFAULT_ERASE_COUNT: u32 = 3;

/// Default erased patch width, metres: sheets "of size 15 by 20 centimeters" (VI-B.3).
pub const DEFAULT_ERASE_WIDTH: f64 = 0.15;

/// Default erased patch height, metres: sheets "of size 15 by 20 centimeters" (VI-B.3).
pub const DEFAULT_ERASE_HEIGHT: f64 = 0.20;

/// Default simulated duration, seconds: an hour, several times the paper's 320–489 s
/// cover times in the 2 × 2.5 m arena, so three coverages fit with room to spare.
pub const DEFAULT_DURATION: f64 = 3600.0;

/// Default master seed of a world's runs.
pub const DEFAULT_SEED: u64 = 1;

/// Default physics step, seconds: 30 Hz. A 0.25 m/s robot moves about 8 mm per step;
/// the pen, the proximeters' max-hold, the cleaning areas and the coverage patches all
/// work on the area swept between two steps, so nothing is skipped, and 6 steps fall in
/// each 5 Hz control tick (paper section IV). Measured against 60 Hz (worlds/README.md,
/// `[run]`): the arena's cover times and the no-trail coverage agree within their CIs,
/// and the factory runs 1.25 times as fast.
pub const DEFAULT_DT: f64 = 1.0 / 30.0;

/// Default stuck distance, metres: a robot whose net displacement stays below this over
/// [`DEFAULT_STUCK_WINDOW`] counts as stuck (the paper reports none in 85 h, section VIII).
pub const DEFAULT_STUCK_DISTANCE: f64 = 0.1;

/// Default stuck window, seconds (see [`DEFAULT_STUCK_DISTANCE`]).
pub const DEFAULT_STUCK_WINDOW: f64 = 60.0;

/// Default gap kept between randomly placed robots and between them and walls, metres:
/// enough that no two bodies start in contact.
pub const DEFAULT_PLACEMENT_CLEARANCE: f64 = 0.05;

/// A whole world file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorldSpec {
    /// Schema version; must be [`SCHEMA_VERSION`].
    pub schema: u32,
    /// Short name, shown in reports.
    pub name: String,
    /// What the world models and which experiment uses it.
    #[serde(default)]
    pub description: String,
    /// The outer walls: a closed shape that encloses the terrain.
    pub boundary: Boundary,
    /// Inner walls and obstacles.
    #[serde(default)]
    pub walls: Vec<Wall>,
    /// Robots at given start poses; robot `i` of a run is `robots[i]`.
    #[serde(default)]
    pub robots: Vec<RobotStart>,
    /// More robots at seeded random poses, numbered after the listed ones.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub random_robots: Option<RandomRobots>,
    /// How coverage is measured.
    #[serde(default)]
    pub coverage: CoverageSpec,
    /// Faults injected during a run.
    #[serde(default)]
    pub faults: Vec<FaultSpec>,
    /// Run control: seed, step, duration, controller.
    #[serde(default)]
    pub run: RunSpec,
    /// The simulated Pebbles III: body, drive, IR rangers, pen ([`crate::robot`]).
    #[serde(default)]
    pub robot: RobotParams,
    /// The Pebbles controller's parameters ([`ant_core::controller::pebbles`]).
    #[serde(default)]
    pub controller: PebblesParams,
    /// The trail model: raster, pen, proximeters, evaporation and cleaning
    /// (`[trail.cleaning]`, paper section VIII) ([`crate::trail`]).
    #[serde(default)]
    pub trail: TrailParams,
}

/// The outer boundary: it must close the terrain, so only closed shapes are allowed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Boundary {
    /// A rectangle; see [`Rect`].
    Rectangle(Rect),
    /// A simple polygon (edges do not cross), given by its corners in order.
    Polygon {
        /// Corners `[x, y]`, at least three; the last joins the first.
        points: Vec<[f64; 2]>,
    },
}

/// A rectangle `[min, min + (width, height)]`, rotated by `rotation` degrees
/// counter-clockwise about its centre.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Rect {
    /// Lower-left corner before rotation, `[x, y]`.
    pub min: [f64; 2],
    /// Extent along x before rotation, metres (> 0).
    pub width: f64,
    /// Extent along y before rotation, metres (> 0).
    pub height: f64,
    /// Rotation about the centre, degrees counter-clockwise.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub rotation: f64,
}

/// An inner wall or obstacle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Wall {
    /// A solid rectangular obstacle (a machine, a production line, a pillar).
    Rectangle(Rect),
    /// A solid polygonal obstacle.
    Polygon {
        /// Corners `[x, y]`, at least three; the last joins the first.
        points: Vec<[f64; 2]>,
    },
    /// A thin straight wall.
    Segment {
        /// One end `[x, y]`.
        a: [f64; 2],
        /// The other end `[x, y]`.
        b: [f64; 2],
    },
    /// A thin wall along a chain of points (open: the last does not join the first).
    Polyline {
        /// At least two points `[x, y]`.
        points: Vec<[f64; 2]>,
    },
}

/// A robot's start pose.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotStart {
    /// Centre, metres.
    pub x: f64,
    /// Centre, metres.
    pub y: f64,
    /// Heading, degrees counter-clockwise from +x.
    #[serde(default)]
    pub heading: f64,
}

/// Robots placed at seeded random poses in the reachable free space, without overlap.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RandomRobots {
    /// How many (≥ 1).
    pub count: u32,
    /// Gap kept to walls and to other robots, metres (≥ 0).
    #[serde(default = "default_placement_clearance")]
    pub clearance: f64,
}

/// How coverage is measured: patch size and which patches count (paper section VI-A).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CoverageSpec {
    /// Side of a square patch, metres.
    #[serde(default = "default_patch")]
    pub patch: f64,
    /// Patches whose centre is closer than this to a wall are excluded, metres (≥ 0).
    #[serde(default = "default_wall_margin")]
    pub wall_margin: f64,
    /// Exclude patches the robot body cannot sweep from the start poses (see
    /// [`crate::patches`]).
    #[serde(default = "yes")]
    pub exclude_unreachable: bool,
}

impl Default for CoverageSpec {
    fn default() -> Self {
        Self {
            patch: DEFAULT_PATCH,
            wall_margin: DEFAULT_WALL_MARGIN,
            exclude_unreachable: true,
        }
    }
}

/// When a fault happens: exactly one of `time` and `covered`. Written as a table only
/// (`at = { time = 10.0 }`): serde would otherwise read an array as the fields in order,
/// so that `at = []` meant time 0 and `at = [5.0]` time 5.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, remote = "Self")]
pub struct TriggerSpec {
    /// At this simulated time, seconds (≥ 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time: Option<f64>,
    /// When this fraction of the coverable patches is covered (0 < f ≤ 1) ...
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub covered: Option<f64>,
    /// ... in this coverage (1-based; default 1, the first coverage).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coverage: Option<u32>,
}

impl<'de> Deserialize<'de> for TriggerSpec {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Table;
        impl<'de> serde::de::Visitor<'de> for Table {
            type Value = TriggerSpec;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a table such as { time = 10.0 } or { covered = 0.5, coverage = 2 }")
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                map: A,
            ) -> Result<TriggerSpec, A::Error> {
                TriggerSpec::deserialize(serde::de::value::MapAccessDeserializer::new(map))
            }
        }
        d.deserialize_map(Table)
    }
}

impl Serialize for TriggerSpec {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        TriggerSpec::serialize(self, s)
    }
}

/// Where erased patches may be placed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EraseOver {
    /// On terrain already covered in the current coverage (the paper's choice: "areas that
    /// it had already covered and that thus contained trails", VI-B.3).
    #[default]
    Covered,
    /// Anywhere in the coverable terrain.
    Anywhere,
}

/// A fault, scheduled by `at` (default: at time 0).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum FaultSpec {
    /// Move a robot without telling its controller (paper VI-B.2).
    Kidnap {
        /// When.
        #[serde(default)]
        at: TriggerSpec,
        /// Which robot (0-based).
        robot: u32,
        /// How far, metres.
        #[serde(default = "default_kidnap_distance")]
        distance: f64,
        /// Direction, degrees counter-clockwise from +x; omitted = uniformly random.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        direction: Option<f64>,
    },
    /// Remove the trails under rectangular sheets (paper VI-B.3).
    Erase {
        /// When.
        #[serde(default)]
        at: TriggerSpec,
        /// How many rectangles.
        #[serde(default = "default_erase_count")]
        count: u32,
        /// Rectangle width, metres.
        #[serde(default = "default_erase_width")]
        width: f64,
        /// Rectangle height, metres.
        #[serde(default = "default_erase_height")]
        height: f64,
        /// Where they may fall.
        #[serde(default)]
        over: EraseOver,
    },
    /// A nearly exhausted pen (paper VI-B.1): the pen's ink level drops to `ink`.
    FaintPen {
        /// When.
        #[serde(default)]
        at: TriggerSpec,
        /// Which robot; omitted = every robot.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        robot: Option<u32>,
        /// Ink level, 0 < ink ≤ 1; omitted = the trail model's `trail.pen.faint_ink_level`
        /// (one place for the number, calibrated with the pen and the proximeter threshold).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        ink: Option<f64>,
    },
    /// A robot stops for good.
    Fail {
        /// When.
        #[serde(default)]
        at: TriggerSpec,
        /// Which robot (0-based).
        robot: u32,
    },
    /// Noisy and lossy sensors.
    SensorNoise {
        /// When.
        #[serde(default)]
        at: TriggerSpec,
        /// Which robot; omitted = every robot.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        robot: Option<u32>,
        /// Standard deviation of Gaussian noise added to each IR range, metres (≥ 0).
        #[serde(default)]
        sigma: f64,
        /// Probability that a reading (IR or trail proximeter) is lost, 0 ≤ p ≤ 1.
        #[serde(default)]
        dropout: f64,
    },
}

/// Which controller drives the robots.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ControllerKind {
    /// Obstacle and trail avoidance (paper section V).
    #[default]
    Pebbles,
    /// The paper's baseline: forward motion with obstacle avoidance, no trails (VI-A).
    NoTrails,
    /// A controller outside the simulation (a learner, the step API, a network client):
    /// the robot follows the last [`Drive`](crate::command::Command::Drive) command it
    /// was given and stands still before the first. Its pen stays down.
    External,
}

impl ControllerKind {
    /// The name world files and commands use.
    pub fn name(self) -> &'static str {
        match self {
            Self::Pebbles => "pebbles",
            Self::NoTrails => "no-trails",
            Self::External => "external",
        }
    }
}

/// Whose trails a robot senses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TrailSharing {
    /// One trail raster that every robot draws on and senses (the paper's team).
    #[default]
    Shared,
    /// Each robot draws on and senses a raster of its own: the journal's comparison of
    /// a team that does not share its markings. Memory grows with the robots (one raster
    /// each, e.g. 8 MB for 10 × 10 m at 5 mm).
    Private,
}

/// Run control.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunSpec {
    /// Master seed.
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// Physics step, seconds.
    #[serde(default = "default_dt")]
    pub dt: f64,
    /// Simulated duration cap, seconds.
    #[serde(default = "default_duration")]
    pub duration: f64,
    /// Stop after this many completed coverages (omitted = run for `duration`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coverages: Option<u32>,
    /// Which controller.
    #[serde(default)]
    pub controller: ControllerKind,
    /// Whether robots share their trails (`shared`, the default) or each senses only its
    /// own (`private`).
    #[serde(default)]
    pub trails: TrailSharing,
    /// Stuck rule: net displacement below this, metres ...
    #[serde(default = "default_stuck_distance")]
    pub stuck_distance: f64,
    /// ... over this window, seconds.
    #[serde(default = "default_stuck_window")]
    pub stuck_window: f64,
}

impl Default for RunSpec {
    fn default() -> Self {
        Self {
            seed: DEFAULT_SEED,
            dt: DEFAULT_DT,
            duration: DEFAULT_DURATION,
            coverages: None,
            controller: ControllerKind::Pebbles,
            trails: TrailSharing::Shared,
            stuck_distance: DEFAULT_STUCK_DISTANCE,
            stuck_window: DEFAULT_STUCK_WINDOW,
        }
    }
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}
fn yes() -> bool {
    true
}
fn default_patch() -> f64 {
    DEFAULT_PATCH
}
fn default_wall_margin() -> f64 {
    DEFAULT_WALL_MARGIN
}
fn default_kidnap_distance() -> f64 {
    DEFAULT_KIDNAP_DISTANCE
}
fn default_erase_count() -> u32 {
    DEFAULT_ERASE_COUNT
}
fn default_erase_width() -> f64 {
    DEFAULT_ERASE_WIDTH
}
fn default_erase_height() -> f64 {
    DEFAULT_ERASE_HEIGHT
}
fn default_seed() -> u64 {
    DEFAULT_SEED
}
fn default_dt() -> f64 {
    DEFAULT_DT
}
fn default_duration() -> f64 {
    DEFAULT_DURATION
}
fn default_stuck_distance() -> f64 {
    DEFAULT_STUCK_DISTANCE
}
fn default_stuck_window() -> f64 {
    DEFAULT_STUCK_WINDOW
}
fn default_placement_clearance() -> f64 {
    DEFAULT_PLACEMENT_CLEARANCE
}

/// The fault's kind as the world file spells it.
pub(crate) fn fault_name(fault: &FaultSpec) -> &'static str {
    match fault {
        FaultSpec::Kidnap { .. } => "kidnap",
        FaultSpec::Erase { .. } => "erase",
        FaultSpec::FaintPen { .. } => "faint_pen",
        FaultSpec::Fail { .. } => "fail",
        FaultSpec::SensorNoise { .. } => "sensor_noise",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn erase_defaults_are_the_papers_sheets_as_the_trail_model_has_them() {
        assert_eq!(
            DEFAULT_ERASE_COUNT as usize,
            crate::trail::PAPER_SHEET_COUNT
        );
        let [w, h] = crate::trail::PAPER_SHEET_SIZE_M;
        assert_eq!(
            (DEFAULT_ERASE_WIDTH as f32, DEFAULT_ERASE_HEIGHT as f32),
            (w, h)
        );
        assert_eq!(DEFAULT_KIDNAP_DISTANCE, 2.0);
    }
}
