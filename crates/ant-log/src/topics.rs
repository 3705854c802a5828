//! The topics of a log, their default rates and the messages on them.
//!
//! | topic | message | default rate | what |
//! |---|---|---|---|
//! | `/scene` | `foxglove.SceneUpdate` | every 10 s, and when robots join or leave | walls as a line list; each robot's body (cube), heading (arrow), id (text), pen and cleaning areas, in its own frame |
//! | `/tf` | `foxglove.FrameTransforms` | 2 Hz | `world` → `robot_N` for every robot |
//! | `/trail` | `foxglove.Grid` | every 60 s | the trail raster's darkness (0-255), downsampled to at most 256 cells a side (the darkest fine cell of each block) |
//! | `/coverage` | `foxglove.Grid` | every 60 s | per block of patches: `covered` (share visited in the coverage in progress, 0-255) and `visits` (most visits of a patch, capped at 255) |
//! | `/robots/readings` | JSON (schema) | 5 Hz (every control tick) | one message per tick holding each robot's six IR ranges (null: nothing in range), proximeter counts, bump, sensor-field markings (drop model only) and motion command; plot one with a filter, e.g. `/robots/readings.robots[:]{robot==0}.speed` |
//! | `/coverage/fraction` | JSON (schema) | 1 Hz | covered fraction of the coverage in progress, coverages completed |
//! | `/events` | `foxglove.Log` | as they happen | every event in words |
//! | `/antcov/events` | JSON | as they happen | every event as data (commands with their steps: what replay reads) |
//!
//! An 85-hour factory log at these rates stays under 1 GiB (see the README's measurement).

use ant_sim::geometry::Segment;
use ant_sim::sim::{Event, Models, RobotId, Simulation};
use ant_sim::trail::TrailView;
use foxglove::messages::{
    ArrowPrimitive, Color, CubePrimitive, FrameTransform, FrameTransforms, Grid, LinePrimitive,
    Log, PackedElementField, Point3, Pose, Quaternion, SceneEntity, SceneEntityDeletion,
    SceneUpdate, TextPrimitive, Timestamp, Vector2, Vector3,
};
use serde::{Deserialize, Serialize};

use ant_sim::field::short;

use crate::error::{LogError, Result};

/// Largest side of a logged grid, cells: a 256 × 256 trail map is 64 KB before
/// compression, small enough to log every minute for 85 hours.
pub const GRID_MAX_SIDE: usize = 256;

/// Default pose rate, Hz: smooth enough to follow a robot moving at 0.2 m/s (10 cm per
/// pose) and slow enough that 85 hours of 10 robots stay under 1 GiB; `--log-rate
/// poses=5` gives every control tick.
pub const DEFAULT_POSES_HZ: f64 = 2.0;

/// Default interval of the trail and coverage grids, seconds: downsampling the factory
/// floor's 27 M-cell raster takes milliseconds, so a minute keeps its cost small.
pub const DEFAULT_GRID_EVERY: f64 = 60.0;

/// Default interval of the full scene (walls and robot shapes), seconds: it changes only
/// when robots join or leave (then it is logged at once), so this only helps a viewer
/// that starts in the middle of a file.
pub const DEFAULT_SCENE_EVERY: f64 = 10.0;

/// A topic a log can hold.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Topic {
    /// `/scene`.
    Scene,
    /// `/tf`.
    Tf,
    /// `/trail`.
    Trail,
    /// `/coverage`.
    Coverage,
    /// `/robots/readings`.
    Readings,
    /// `/coverage/fraction`.
    Fraction,
    /// `/events` (the words; the data on `/antcov/events` is always logged).
    Events,
}

impl Topic {
    /// Every topic.
    pub const ALL: [Topic; 7] = [
        Topic::Scene,
        Topic::Tf,
        Topic::Trail,
        Topic::Coverage,
        Topic::Readings,
        Topic::Fraction,
        Topic::Events,
    ];

    /// The topic's name in the file.
    pub fn name(self) -> &'static str {
        match self {
            Topic::Scene => "/scene",
            Topic::Tf => "/tf",
            Topic::Trail => "/trail",
            Topic::Coverage => "/coverage",
            Topic::Readings => "/robots/readings",
            Topic::Fraction => "/coverage/fraction",
            Topic::Events => "/events",
        }
    }

    /// The topic by the name users type (`scene`, `tf`, `trail`, ...).
    pub fn parse(s: &str) -> Option<Topic> {
        Topic::ALL.into_iter().find(|t| t.key() == s)
    }

    /// The name users type.
    pub fn key(self) -> &'static str {
        match self {
            Topic::Scene => "scene",
            Topic::Tf => "tf",
            Topic::Trail => "trail",
            Topic::Coverage => "coverage",
            Topic::Readings => "readings",
            Topic::Fraction => "fraction",
            Topic::Events => "events",
        }
    }
}

/// The structured events: what `antcov info` and `antcov replay` read.
pub const EVENTS: &str = "/antcov/events";

/// What a log holds and how often; recorded in the file so a replay logs the same.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LogOptions {
    /// Topics logged (the event data on [`EVENTS`] always is).
    pub topics: Vec<Topic>,
    /// Poses per second on `/tf` (0 < hz ≤ the physics rate).
    pub poses_hz: f64,
    /// Seconds between trail and coverage grids.
    pub grid_every: f64,
    /// Seconds between full scenes.
    pub scene_every: f64,
}

impl Default for LogOptions {
    fn default() -> Self {
        Self {
            topics: Topic::ALL.to_vec(),
            poses_hz: DEFAULT_POSES_HZ,
            grid_every: DEFAULT_GRID_EVERY,
            scene_every: DEFAULT_SCENE_EVERY,
        }
    }
}

impl LogOptions {
    /// Whether `t` is logged.
    pub fn has(&self, t: Topic) -> bool {
        self.topics.contains(&t)
    }

    /// The options the `--log-topics` and `--log-rate` flags give, checked, for a run
    /// stepping `dt` seconds (poses at most once a step, grids and scenes at most every
    /// step).
    pub fn from_flags(topics: &[String], rates: &[String], dt: f64) -> Result<Self> {
        let mut o = Self::default();
        if !topics.is_empty() {
            o.topics = topics
                .iter()
                .map(|t| {
                    Topic::parse(t.trim()).ok_or_else(|| {
                        LogError::Invalid(format!(
                            "--log-topics {t}: unknown topic: expected some of {}",
                            Topic::ALL.map(Topic::key).join(", ")
                        ))
                    })
                })
                .collect::<Result<_, _>>()?;
        }
        for r in rates {
            let (key, value) = r
                .split_once('=')
                .ok_or_else(|| LogError::Invalid(format!("--log-rate {r}: expected KEY=VALUE")))?;
            let v: f64 = value.trim().parse().map_err(|_| {
                LogError::Invalid(format!("--log-rate {r}: {value} is not a number"))
            })?;
            let (field, lo, hi) = match key.trim() {
                "poses" => (&mut o.poses_hz, 1e-3, 1.0 / dt),
                "grids" => (&mut o.grid_every, dt, 1e6),
                "scene" => (&mut o.scene_every, dt, 1e6),
                _ => {
                    return Err(LogError::Invalid(format!(
                        "--log-rate {r}: unknown rate {key}: expected poses, grids or scene"
                    )));
                }
            };
            if !(v.is_finite() && v >= lo && v <= hi) {
                return Err(LogError::Invalid(format!(
                    "--log-rate {r}: {} is out of range: expected {} to {}",
                    short(v),
                    short(lo),
                    short(hi)
                )));
            }
            *field = v;
        }
        Ok(o)
    }
}

/// One robot's control tick in a [`TickMsg`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReadingsMsg {
    /// Robot id.
    pub robot: u32,
    /// Six IR ranges (front, front-left, front-right, left, right, rear), metres; null
    /// when nothing is in range.
    pub ir: [Option<f64>; 6],
    /// Left proximeters sensing a trail.
    pub left_trail: u8,
    /// Right proximeters sensing a trail.
    pub right_trail: u8,
    /// Whether a bump was felt since the last tick.
    pub bump: bool,
    /// With the drop model: the markings under the sensor field's front, rear, left and
    /// right partitions (1 is one fresh drop); absent with the pen.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub field: Option<[f64; 4]>,
    /// Commanded heading, radians (body frame, counter-clockwise).
    pub heading: f64,
    /// Commanded speed, m/s.
    pub speed: f64,
    /// Whether the command backs away.
    pub reverse: bool,
}

/// Every robot's control tick at one time, as logged on `/robots/readings`: one message
/// per tick rather than per robot, since each message also costs an index entry and a
/// record header, which for the factory's ten robots were a quarter of the log.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TickMsg {
    /// Simulated time, seconds.
    pub time: f64,
    /// Each robot's readings and command, by robot id.
    pub robots: Vec<ReadingsMsg>,
}

/// The JSON Schema of [`TickMsg`].
pub const READINGS_SCHEMA: &str = r#"{"type":"object","properties":{"time":{"type":"number"},"robots":{"type":"array","items":{"type":"object","properties":{"robot":{"type":"integer"},"ir":{"type":"array","items":{"type":["number","null"]},"minItems":6,"maxItems":6},"left_trail":{"type":"integer"},"right_trail":{"type":"integer"},"bump":{"type":"boolean"},"field":{"type":"array","items":{"type":"number"},"minItems":4,"maxItems":4},"heading":{"type":"number"},"speed":{"type":"number"},"reverse":{"type":"boolean"}},"required":["robot","ir","left_trail","right_trail","bump","heading","speed","reverse"]}}},"required":["time","robots"]}"#;

/// The covered fraction as logged on `/coverage/fraction`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FractionMsg {
    /// Simulated time, seconds.
    pub time: f64,
    /// Covered fraction of the coverage in progress.
    pub fraction: f64,
    /// Coverages completed.
    pub completed: usize,
}

/// The JSON Schema of [`FractionMsg`].
pub const FRACTION_SCHEMA: &str = r#"{"type":"object","properties":{"time":{"type":"number"},"fraction":{"type":"number"},"completed":{"type":"integer"}},"required":["time","fraction","completed"]}"#;

/// The JSON Schema of an event on [`EVENTS`] (its fields depend on `kind`).
pub const EVENT_SCHEMA: &str = r#"{"type":"object","properties":{"step":{"type":"integer"},"time":{"type":"number"},"kind":{"type":"string"}},"required":["step","time","kind"]}"#;

/// Simulated seconds as a Foxglove timestamp.
pub fn stamp(time: f64) -> Timestamp {
    let ns = nanos(time);
    Timestamp::new((ns / 1_000_000_000) as u32, (ns % 1_000_000_000) as u32)
}

/// Simulated seconds as log-time nanoseconds.
pub fn nanos(time: f64) -> u64 {
    (time.max(0.0) * 1e9).round() as u64
}

fn yaw(theta: f64) -> Quaternion {
    Quaternion {
        x: 0.0,
        y: 0.0,
        z: (0.5 * theta).sin(),
        w: (0.5 * theta).cos(),
    }
}

fn at(x: f64, y: f64, z: f64) -> Option<Pose> {
    Some(Pose {
        position: Some(Vector3 { x, y, z }),
        orientation: Some(yaw(0.0)),
    })
}

fn color(r: f64, g: f64, b: f64, a: f64) -> Option<Color> {
    Some(Color { r, g, b, a })
}

/// The frame of robot `id`.
pub fn robot_frame(id: RobotId) -> String {
    format!("robot_{}", id.0)
}

/// Every robot's transform from `world`.
pub fn transforms(sim: &Simulation) -> FrameTransforms {
    let ts = stamp(sim.time());
    FrameTransforms {
        transforms: sim
            .poses()
            .map(|(id, p)| FrameTransform {
                timestamp: Some(ts),
                parent_frame_id: "world".into(),
                child_frame_id: robot_frame(id),
                translation: Some(Vector3 {
                    x: p.x,
                    y: p.y,
                    z: 0.0,
                }),
                rotation: Some(yaw(p.heading)),
            })
            .collect(),
    }
}

/// The walls, and each robot's shapes in its own frame; `gone` are robots removed since.
pub fn scene(sim: &Simulation, gone: &[RobotId]) -> SceneUpdate {
    let ts = stamp(sim.time());
    let mut entities = vec![walls_entity(sim.world().terrain().walls(), ts)];
    let models = sim.models();
    for id in sim.robot_ids() {
        entities.push(robot_entity(id, models, ts));
    }
    SceneUpdate {
        deletions: gone
            .iter()
            .map(|&id| SceneEntityDeletion {
                timestamp: Some(ts),
                r#type: foxglove::messages::scene_entity_deletion::Type::MatchingId as i32,
                id: robot_frame(id),
            })
            .collect(),
        entities,
    }
}

/// The walls as one list of grey lines in the world frame.
fn walls_entity(walls: &[Segment], ts: Timestamp) -> SceneEntity {
    let mut points = Vec::with_capacity(2 * walls.len());
    for w in walls {
        points.push(Point3 {
            x: w.a.x,
            y: w.a.y,
            z: 0.0,
        });
        points.push(Point3 {
            x: w.b.x,
            y: w.b.y,
            z: 0.0,
        });
    }
    SceneEntity {
        timestamp: Some(ts),
        frame_id: "world".into(),
        id: "walls".into(),
        lines: vec![LinePrimitive {
            r#type: foxglove::messages::line_primitive::Type::LineList as i32,
            pose: at(0.0, 0.0, 0.0),
            thickness: 0.03,
            scale_invariant: false,
            points,
            color: color(0.2, 0.2, 0.2, 1.0),
            ..Default::default()
        }],
        ..Default::default()
    }
}

/// Robot `id`'s body, pen, cleaning areas (when on), heading arrow and label, locked to
/// its own frame.
fn robot_entity(id: RobotId, models: &Models, ts: Timestamp) -> SceneEntity {
    let (l, w) = (models.robot.length, models.robot.width);
    let pen = models
        .trail
        .pen()
        .map_or(ant_sim::trail::PenParams::default().position_m, |p| {
            p.position_m
        });
    let mut cubes = vec![
        CubePrimitive {
            pose: at(0.0, 0.0, 0.05),
            size: Some(Vector3 { x: l, y: w, z: 0.1 }),
            color: color(0.1, 0.45, 0.85, 0.8),
        },
        CubePrimitive {
            pose: at(f64::from(pen[0]), f64::from(pen[1]), 0.0),
            size: Some(Vector3 {
                x: 0.02,
                y: 0.02,
                z: 0.12,
            }),
            color: color(0.05, 0.05, 0.05, 1.0),
        },
    ];
    if models.trail.cleaning.enabled {
        for a in &models.trail.cleaning.areas {
            let (x0, x1) = (f64::from(a.x_m[0]), f64::from(a.x_m[1]));
            let (y0, y1) = (f64::from(a.y_m[0]), f64::from(a.y_m[1]));
            cubes.push(CubePrimitive {
                pose: at(0.5 * (x0 + x1), 0.5 * (y0 + y1), 0.0),
                size: Some(Vector3 {
                    x: (x1 - x0).abs(),
                    y: (y1 - y0).abs(),
                    z: 0.11,
                }),
                color: color(0.2, 0.8, 0.3, 0.7),
            });
        }
    }
    SceneEntity {
        timestamp: Some(ts),
        frame_id: robot_frame(id),
        id: robot_frame(id),
        frame_locked: true,
        cubes,
        arrows: vec![ArrowPrimitive {
            pose: at(0.0, 0.0, 0.12),
            shaft_length: 0.5 * l,
            shaft_diameter: 0.02,
            head_length: 0.08,
            head_diameter: 0.06,
            color: color(0.95, 0.6, 0.1, 1.0),
        }],
        texts: vec![TextPrimitive {
            pose: at(0.0, 0.0, 0.3),
            billboard: true,
            font_size: 14.0,
            scale_invariant: true,
            color: color(1.0, 1.0, 1.0, 1.0),
            text: format!("{}", id.0),
        }],
        ..Default::default()
    }
}

fn grid_message(
    time: f64,
    origin: [f64; 2],
    cell: f64,
    cols: usize,
    fields: &[&str],
    data: Vec<u8>,
) -> Grid {
    let n = fields.len();
    Grid {
        timestamp: Some(stamp(time)),
        frame_id: "world".into(),
        pose: at(origin[0], origin[1], -0.01),
        column_count: cols as u32,
        cell_size: Some(Vector2 { x: cell, y: cell }),
        row_stride: (cols * n) as u32,
        cell_stride: n as u32,
        fields: fields
            .iter()
            .enumerate()
            .map(|(i, name)| PackedElementField {
                name: (*name).into(),
                offset: i as u32,
                r#type: foxglove::messages::packed_element_field::NumericType::Uint8 as i32,
            })
            .collect(),
        data: data.into(),
    }
}

/// The shared trail raster's darkness, downsampled to at most [`GRID_MAX_SIDE`] a side.
pub fn trail_grid(sim: &Simulation, view: &mut TrailView) -> Grid {
    let t = sim.trail();
    let factor = t.cols().max(t.rows()).div_ceil(GRID_MAX_SIDE).max(1);
    let v = t.update_view(view, factor);
    grid_message(
        sim.time(),
        [f64::from(v.origin[0]), f64::from(v.origin[1])],
        f64::from(v.cell_size_m),
        v.cols,
        &["darkness"],
        v.data.clone(),
    )
}

/// The coverage state per block of patches (at most [`GRID_MAX_SIDE`] blocks a side):
/// `covered`, the share of its coverable patches visited in the coverage in progress, and
/// `visits`, the most visits of any of its patches (both 0-255).
pub fn coverage_grid(sim: &Simulation) -> Grid {
    let patches = sim.world().patches();
    let cov = sim.coverage();
    let (nx, ny) = (patches.nx(), patches.ny());
    let f = nx.max(ny).div_ceil(GRID_MAX_SIDE).max(1);
    let (cols, rows) = (nx.div_ceil(f), ny.div_ceil(f));
    let mut data = vec![0u8; 2 * cols * rows];
    for by in 0..rows {
        for bx in 0..cols {
            let (mut coverable, mut covered, mut most) = (0u32, 0u32, 0u32);
            for y in by * f..((by + 1) * f).min(ny) {
                for x in bx * f..((bx + 1) * f).min(nx) {
                    let p = y * nx + x;
                    if cov.coverable()[p] {
                        coverable += 1;
                        covered += u32::from(cov.visited_in_current(p));
                    }
                    most = most.max(cov.visits()[p]);
                }
            }
            let i = 2 * (by * cols + bx);
            data[i] = (255 * covered).checked_div(coverable).unwrap_or(0) as u8;
            data[i + 1] = most.min(255) as u8;
        }
    }
    let o = patches.origin();
    grid_message(
        sim.time(),
        [o.x, o.y],
        patches.patch_size() * f as f64,
        cols,
        &["covered", "visits"],
        data,
    )
}

/// `v` to 0.1 mm (or 10^-4 rad, m/s): finer than any sensor or command resolves, and
/// short in JSON, which keeps long logs small.
fn tenth_mm(v: f64) -> f64 {
    (v * 1e4).round() / 1e4
}

/// One robot's last control tick (values to 10^-4).
pub fn readings(sim: &Simulation, id: RobotId) -> Option<ReadingsMsg> {
    let (r, c) = sim.last_tick(id)?;
    Some(ReadingsMsg {
        robot: id.0,
        ir: r.ir.map(|d| d.map(tenth_mm)),
        left_trail: r.left_trail,
        right_trail: r.right_trail,
        bump: r.bump.is_some(),
        field: r.field.map(|f| f.markings.map(tenth_mm)),
        heading: tenth_mm(c.heading),
        speed: tenth_mm(c.speed),
        reverse: c.reverse,
    })
}

/// An event in words, at a level that says how much it matters.
pub fn log_line(event: &Event) -> Log {
    use ant_sim::sim::EventKind;
    use foxglove::messages::log::Level;
    let level = match event.kind {
        EventKind::FaultSkipped { .. } | EventKind::Stuck { .. } => Level::Warning,
        _ => Level::Info,
    };
    Log {
        timestamp: Some(stamp(event.time)),
        level: level as i32,
        message: event.kind.to_string(),
        name: "antcov".into(),
        file: String::new(),
        line: 0,
    }
}
