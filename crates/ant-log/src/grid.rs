//! MCAP logs of grid runs (`antcov grid --log`): one trial played round by round, read
//! back by `antcov info` and rebuilt by `antcov replay`.
//!
//! Round `r` is logged at `r` seconds of log time and a cell is 1 m, cell `(x, y)` the
//! square from `(x, y)` to `(x + 1, y + 1)` (row 0 of the map is at y = 0).
//!
//! | topic | message | default rate | what |
//! |---|---|---|---|
//! | `/grid/cells` | `foxglove.Grid` | every 10 rounds, and at the end | per cell: `markings` (uint32: the shared markings, or robot 0's private ones: count, u-value, time stamp or summed edge counts by rule), `visited` (1 if visited in the coverage in progress), `free` (1 free, 0 blocked) |
//! | `/grid/robots` | `foxglove.SceneUpdate` | every round | a cube and an id per live robot, at its cell |
//! | `/coverage/fraction` | JSON (schema) | every round | covered fraction of the coverage in progress, coverages completed |
//! | `/events` | `foxglove.Log` | as they happen | coverage completed (with its cover time), run finished |
//! | `/antcov/events` | JSON | as they happen | the same events as data |
//!
//! The file's `antcov.grid` metadata holds what rebuilds the run: the version, the map, the
//! rule, robots, markings, start, the trial's seed, the coverages asked for, the step cap
//! and the rates.

use std::collections::BTreeMap;
use std::io::{Seek, Write};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use ant_core::grid::{Connectivity, Grid};
use ant_core::grid_sim::{GridConfig, GridSim, Markings, Start};
use ant_core::rules::Rule;
use foxglove::messages::{
    Color, CubePrimitive, Grid as GridMsg, Log, PackedElementField, Pose, Quaternion, SceneEntity,
    SceneUpdate, TextPrimitive, Vector2, Vector3,
};
use foxglove::{Channel, Context, PartialMetadata, RawChannel};
use serde::{Deserialize, Serialize};

use super::publisher::json_channel;
use super::reader::{Records, Stored, counts};
use super::topics::{self, EVENTS, FRACTION_SCHEMA, FractionMsg, nanos, stamp};
use super::writer::{FirstError, write_options};
use crate::error::{LogError, Result};

/// Metadata record of a grid log: what rebuilds its run.
pub const META_GRID: &str = "antcov.grid";

/// Metadata record written when a grid run ends.
pub const META_GRID_END: &str = "antcov.grid.end";

/// The cell grids' topic.
pub const CELLS: &str = "/grid/cells";
/// The robots' topic.
pub const ROBOTS: &str = "/grid/robots";

/// Default rounds between cell grids: a 15 × 15 grid of markings is about 1 KB, so every
/// tenth round keeps a million-round run near 100 MB before compression, and a marking
/// changes visibly within ten rounds only near the robots, which `/grid/robots` shows
/// every round.
pub const DEFAULT_CELLS_EVERY: u64 = 10;

/// Default rounds between robot positions: every round, since a grid robot jumps a whole
/// cell per round and a coarser rate would show it teleporting.
pub const DEFAULT_ROBOTS_EVERY: u64 = 1;

/// A topic of a grid log, by the name users type.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GridTopic {
    /// `/grid/cells`.
    Cells,
    /// `/grid/robots`.
    Robots,
    /// `/coverage/fraction`.
    Fraction,
    /// `/events` (the words; the data on `/antcov/events` is always logged).
    Events,
}

impl GridTopic {
    /// Every topic.
    pub const ALL: [GridTopic; 4] = [
        GridTopic::Cells,
        GridTopic::Robots,
        GridTopic::Fraction,
        GridTopic::Events,
    ];

    /// The name users type.
    pub fn key(self) -> &'static str {
        match self {
            GridTopic::Cells => "cells",
            GridTopic::Robots => "robots",
            GridTopic::Fraction => "fraction",
            GridTopic::Events => "events",
        }
    }
}

/// What a grid log holds and how often; recorded in the file.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GridLogOptions {
    /// Topics logged (the event data always is).
    pub topics: Vec<GridTopic>,
    /// Rounds between cell grids (≥ 1).
    pub cells_every: u64,
    /// Rounds between robot positions and covered fractions (≥ 1).
    pub robots_every: u64,
}

impl Default for GridLogOptions {
    fn default() -> Self {
        Self {
            topics: GridTopic::ALL.to_vec(),
            cells_every: DEFAULT_CELLS_EVERY,
            robots_every: DEFAULT_ROBOTS_EVERY,
        }
    }
}

/// Largest number of rounds between two messages of a topic a rate may ask for.
const MAX_EVERY: u64 = 1_000_000_000;

impl GridLogOptions {
    /// The options `--log-topics` and `--log-rate` give (`cells=ROUNDS`,
    /// `robots=ROUNDS`), checked.
    pub fn from_flags(topics: &[String], rates: &[String]) -> Result<Self> {
        let mut o = Self::default();
        if !topics.is_empty() {
            o.topics = topics
                .iter()
                .map(|t| {
                    GridTopic::ALL
                        .into_iter()
                        .find(|g| g.key() == t.trim())
                        .ok_or_else(|| {
                            LogError::Invalid(format!(
                                "--log-topics {t}: unknown topic: expected some of {}",
                                GridTopic::ALL.map(GridTopic::key).join(", ")
                            ))
                        })
                })
                .collect::<Result<_, _>>()?;
        }
        for r in rates {
            let (key, value) = r
                .split_once('=')
                .ok_or_else(|| LogError::Invalid(format!("--log-rate {r}: expected KEY=ROUNDS")))?;
            let field = match key.trim() {
                "cells" => &mut o.cells_every,
                "robots" => &mut o.robots_every,
                _ => {
                    return Err(LogError::Invalid(format!(
                        "--log-rate {r}: unknown rate {key}: expected cells or robots"
                    )));
                }
            };
            *field = match value.trim().parse::<u64>() {
                Ok(v) if (1..=MAX_EVERY).contains(&v) => v,
                _ => {
                    return Err(LogError::Invalid(format!(
                        "--log-rate {r}: expected a whole number of rounds in 1..={MAX_EVERY}"
                    )));
                }
            };
        }
        Ok(o)
    }

    fn has(&self, t: GridTopic) -> bool {
        self.topics.contains(&t)
    }
}

/// Everything that rebuilds a logged grid run, as the file's metadata holds it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GridRun {
    /// The rule as `--rule` spells it.
    pub rule: String,
    /// k of modified node counting (`None` for the other rules).
    pub k: Option<u32>,
    /// The map: '.' free, '#' blocked, one line per row.
    pub map: String,
    /// 4 or 8.
    pub connectivity: u8,
    /// Number of robots.
    pub robots: usize,
    /// Shared markings (else private).
    pub shared: bool,
    /// The start as `--start` spells it.
    pub start: String,
    /// The master seed of the command that logged it.
    pub seed: u64,
    /// The logged trial's own seed (trial 0 of `seed`).
    pub trial_seed: u64,
    /// Coverages asked for.
    pub coverages: usize,
    /// Round cap.
    pub max_steps: u64,
}

impl GridRun {
    /// The run's configuration as the engine takes it.
    pub fn config(&self) -> Result<GridConfig> {
        let connectivity = match self.connectivity {
            4 => Connectivity::Four,
            8 => Connectivity::Eight,
            c => {
                return Err(LogError::Format(format!(
                    "connectivity {c}: expected 4 or 8"
                )));
            }
        };
        let rule = match (self.rule.parse::<Rule>(), self.k) {
            (Ok(Rule::ModifiedNodeCounting { .. }), Some(k)) => Rule::ModifiedNodeCounting { k },
            (Ok(rule), _) => rule,
            (Err(e), _) => return Err(LogError::Format(format!("rule: {e}"))),
        };
        let start: Start = self
            .start
            .parse()
            .map_err(|e| LogError::Format(format!("start: {e}")))?;
        Ok(GridConfig {
            grid: Grid::from_ascii(&self.map, connectivity)?,
            rule,
            robots: self.robots,
            markings: if self.shared {
                Markings::Shared
            } else {
                Markings::Private
            },
            start,
            faults: Vec::new(),
        })
    }
}

/// An event of a grid run, as logged on [`EVENTS`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum GridEvent {
    /// Coverage `index` (from 1) completed at `round`, `cover_time` rounds after the last.
    #[allow(missing_docs)]
    CoverageCompleted {
        round: u64,
        index: usize,
        cover_time: f64,
    },
    /// The run stopped at `round`: `reason` is `coverages`, `step_cap`, `no_robots` or
    /// `interrupted`.
    #[allow(missing_docs)]
    Finished { round: u64, reason: String },
}

const GRID_EVENT_SCHEMA: &str = r#"{"type":"object","properties":{"kind":{"type":"string"},"round":{"type":"integer"},"index":{"type":"integer"},"cover_time":{"type":"number"},"reason":{"type":"string"}},"required":["kind","round"]}"#;

/// How a logged grid run ended.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct GridEnd {
    /// Rounds played.
    pub rounds: u64,
    /// Moves of all robots together.
    pub robot_steps: u64,
    /// Why it stopped (as [`GridEvent::Finished`] says).
    pub reason: String,
}

/// What [`log_run`] played.
#[derive(Debug, Clone, PartialEq)]
pub struct Logged {
    /// Cover time of each completed coverage, rounds.
    pub cover_times: Vec<f64>,
    /// How the run ended.
    pub end: GridEnd,
}

/// Plays `run` round by round from its start, logging it into `writer`; stops early when
/// `stop` is set or at round `until` (the file is then finished with the reason
/// `interrupted`). Returns the writer and what was played.
pub fn log_run<W: Write + Seek + Send + 'static>(
    run: &GridRun,
    options: &GridLogOptions,
    writer: W,
    stop: &AtomicBool,
    until: u64,
) -> Result<(W, Logged)> {
    let config = run.config()?;
    let mut sim = GridSim::new(&config, run.trial_seed)?;
    let ctx = Context::new();
    let (writer, first) = FirstError::wrap(writer);
    let handle = ctx
        .mcap_writer_with_options(write_options())
        .create(writer)?;
    let mut meta = BTreeMap::new();
    meta.insert("antcov".to_owned(), env!("CARGO_PKG_VERSION").to_owned());
    meta.insert("run".to_owned(), serde_json::to_string(run)?);
    meta.insert("options".to_owned(), serde_json::to_string(options)?);
    handle
        .write_metadata(META_GRID, meta)
        .map_err(|e| first.explain(e.into()))?;

    let mut log = GridPublisher::new(&ctx, options)?;
    log.periodic(&sim, true);
    let reason = loop {
        if sim.coverage().completed() >= run.coverages {
            break "coverages";
        }
        if sim.time() >= run.max_steps {
            break "step_cap";
        }
        if sim.live_robots() == 0 {
            break "no_robots";
        }
        if sim.time() >= until || stop.load(Ordering::Relaxed) {
            break "interrupted";
        }
        let before = sim.coverage().completed();
        sim.step();
        let done = sim.coverage().completed();
        if done > before {
            let times = sim.coverage().completion_times();
            for index in before + 1..=done {
                let previous = if index >= 2 { times[index - 2] } else { 0.0 };
                log.event(&GridEvent::CoverageCompleted {
                    round: sim.time(),
                    index,
                    cover_time: times[index - 1] - previous,
                })?;
            }
        }
        log.periodic(&sim, false);
    };
    // The last state, unless it was just logged.
    if !sim.time().is_multiple_of(options.cells_every) && sim.time() > 0 {
        log.cells(&sim);
    }
    log.event(&GridEvent::Finished {
        round: sim.time(),
        reason: reason.to_owned(),
    })?;
    let mut end = BTreeMap::new();
    end.insert("rounds".to_owned(), sim.time().to_string());
    end.insert("robot_steps".to_owned(), sim.robot_steps().to_string());
    end.insert("reason".to_owned(), reason.to_owned());
    handle
        .write_metadata(META_GRID_END, end)
        .map_err(|e| first.explain(e.into()))?;
    let writer = handle
        .close()
        .map_err(|e| first.explain(e.into()))?
        .into_inner();
    drop(log);
    drop(ctx);
    let logged = Logged {
        cover_times: sim.coverage().cover_times(),
        end: GridEnd {
            rounds: sim.time(),
            robot_steps: sim.robot_steps(),
            reason: reason.to_owned(),
        },
    };
    Ok((writer, logged))
}

struct GridPublisher {
    cells: Option<Channel<GridMsg>>,
    robots: Option<Channel<SceneUpdate>>,
    fraction: Option<Arc<RawChannel>>,
    log: Option<Channel<Log>>,
    events: Arc<RawChannel>,
    options: GridLogOptions,
    buf: Vec<u8>,
}

impl GridPublisher {
    fn new(ctx: &Arc<Context>, options: &GridLogOptions) -> Result<Self> {
        let has = |t| options.has(t);
        Ok(Self {
            cells: has(GridTopic::Cells).then(|| ctx.channel_builder(CELLS).build()),
            robots: has(GridTopic::Robots).then(|| ctx.channel_builder(ROBOTS).build()),
            fraction: has(GridTopic::Fraction)
                .then(|| {
                    json_channel(
                        ctx,
                        topics::Topic::Fraction.name(),
                        "antcov.CoveredFraction",
                        FRACTION_SCHEMA,
                    )
                })
                .transpose()?,
            log: has(GridTopic::Events)
                .then(|| ctx.channel_builder(topics::Topic::Events.name()).build()),
            events: json_channel(ctx, EVENTS, "antcov.GridEvent", GRID_EVENT_SCHEMA)?,
            options: options.clone(),
            buf: Vec::with_capacity(256),
        })
    }

    fn json(buf: &mut Vec<u8>, ch: &RawChannel, value: &impl Serialize, round: u64) -> Result<()> {
        buf.clear();
        serde_json::to_writer(&mut *buf, value)?;
        ch.log_with_meta(buf, PartialMetadata::with_log_time(nanos(round as f64)));
        Ok(())
    }

    fn event(&mut self, e: &GridEvent) -> Result<()> {
        let round = match e {
            GridEvent::CoverageCompleted { round, .. } | GridEvent::Finished { round, .. } => {
                *round
            }
        };
        Self::json(&mut self.buf, &self.events, e, round)?;
        if let Some(log) = &self.log {
            let message = match e {
                GridEvent::CoverageCompleted {
                    index, cover_time, ..
                } => format!("coverage {index} completed: cover time {cover_time} rounds"),
                GridEvent::Finished { reason, .. } => format!("run finished: {reason}"),
            };
            log.log_with_time(
                &Log {
                    timestamp: Some(stamp(round as f64)),
                    level: foxglove::messages::log::Level::Info as i32,
                    message,
                    name: "antcov".into(),
                    file: String::new(),
                    line: 0,
                },
                nanos(round as f64),
            );
        }
        Ok(())
    }

    fn periodic(&mut self, sim: &GridSim, all: bool) {
        let t = sim.time();
        if self.cells.is_some() && (all || t.is_multiple_of(self.options.cells_every)) {
            self.cells(sim);
        }
        if all || t.is_multiple_of(self.options.robots_every) {
            if let Some(ch) = &self.robots {
                ch.log_with_time(&robots_scene(sim), nanos(t as f64));
            }
            if let Some(ch) = &self.fraction {
                let m = FractionMsg {
                    time: t as f64,
                    fraction: sim.coverage().covered_fraction(),
                    completed: sim.coverage().completed(),
                };
                // A FractionMsg always encodes: three numbers.
                let _ = Self::json(&mut self.buf, ch, &m, t);
            }
        }
    }

    #[inline(never)]
    fn cells(&mut self, sim: &GridSim) {
        if let Some(ch) = &self.cells {
            ch.log_with_time(&cells_grid(sim), nanos(sim.time() as f64));
        }
    }
}

fn flat_pose(x: f64, y: f64, z: f64) -> Option<Pose> {
    Some(Pose {
        position: Some(Vector3 { x, y, z }),
        orientation: Some(Quaternion {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 1.0,
        }),
    })
}

/// The cells of `sim`: markings (uint32), visited in the coverage in progress and free.
fn cells_grid(sim: &GridSim) -> GridMsg {
    let grid = sim.grid();
    let (w, h) = (grid.width(), grid.height());
    let field = sim.marking_field(0).unwrap_or_default();
    let cov = sim.coverage();
    let mut data = Vec::with_capacity(6 * w * h);
    for y in 0..h {
        for x in 0..w {
            let marks = field.get(y * w + x).copied().unwrap_or(0);
            data.extend_from_slice(&marks.to_le_bytes());
            let (visited, free) = match grid.index(x, y) {
                Some(c) if grid.is_free_cell(c) => (u8::from(cov.visited_in_current(c)), 1),
                _ => (0, 0),
            };
            data.push(visited);
            data.push(free);
        }
    }
    use foxglove::messages::packed_element_field::NumericType;
    let field = |name: &str, offset: u32, t: NumericType| PackedElementField {
        name: name.into(),
        offset,
        r#type: t as i32,
    };
    GridMsg {
        timestamp: Some(stamp(sim.time() as f64)),
        frame_id: "world".into(),
        pose: flat_pose(0.0, 0.0, -0.01),
        column_count: w as u32,
        cell_size: Some(Vector2 { x: 1.0, y: 1.0 }),
        row_stride: (6 * w) as u32,
        cell_stride: 6,
        fields: vec![
            field("markings", 0, NumericType::Uint32),
            field("visited", 4, NumericType::Uint8),
            field("free", 5, NumericType::Uint8),
        ],
        data: data.into(),
    }
}

/// A cube and an id per live robot at its cell.
fn robots_scene(sim: &GridSim) -> SceneUpdate {
    let ts = stamp(sim.time() as f64);
    let mut cubes = Vec::with_capacity(sim.robots());
    let mut texts = Vec::with_capacity(sim.robots());
    for (r, (x, y)) in sim.positions_xy().into_iter().enumerate() {
        if sim.is_alive(r) != Some(true) {
            continue;
        }
        let (cx, cy) = (x as f64 + 0.5, y as f64 + 0.5);
        cubes.push(CubePrimitive {
            pose: flat_pose(cx, cy, 0.2),
            size: Some(Vector3 {
                x: 0.6,
                y: 0.6,
                z: 0.4,
            }),
            color: Some(Color {
                r: 0.1,
                g: 0.45,
                b: 0.85,
                a: 0.9,
            }),
        });
        texts.push(TextPrimitive {
            pose: flat_pose(cx, cy, 0.6),
            billboard: true,
            font_size: 14.0,
            scale_invariant: true,
            color: Some(Color {
                r: 1.0,
                g: 1.0,
                b: 1.0,
                a: 1.0,
            }),
            text: r.to_string(),
        });
    }
    SceneUpdate {
        deletions: Vec::new(),
        entities: vec![SceneEntity {
            timestamp: Some(ts),
            frame_id: "world".into(),
            id: "robots".into(),
            cubes,
            texts,
            ..Default::default()
        }],
    }
}

/// Everything a grid log holds.
#[derive(Debug)]
pub struct GridLogContents {
    /// The antcov version that wrote it.
    pub version: String,
    /// What rebuilds the run.
    pub run: GridRun,
    /// What was logged and how often.
    pub options: GridLogOptions,
    /// How the run ended; `None` if the file was cut before it could say.
    pub end: Option<GridEnd>,
    /// The run's events, in order.
    pub events: Vec<GridEvent>,
    /// Every message, in file order.
    pub messages: Vec<Stored>,
    /// Why reading stopped before the end of the file, if it did.
    pub truncated: Option<String>,
    /// What stopped the reading, if anything did.
    pub damage: Option<crate::reader::Damage>,
}

impl GridLogContents {
    /// Whether `records` are those of a grid log.
    pub fn is_grid(records: &Records) -> bool {
        records.metadata.contains_key(META_GRID)
    }

    /// The grid log in `records`.
    pub fn from_records(records: Records) -> Result<Self> {
        let meta = records.metadata.get(META_GRID).ok_or_else(|| {
            LogError::Format(format!("not a grid log: no `{META_GRID}` metadata record"))
        })?;
        let field = |k: &str| {
            meta.get(k)
                .ok_or_else(|| LogError::Format(format!("the `{META_GRID}` record has no `{k}`")))
        };
        let run: GridRun = serde_json::from_str(field("run")?)?;
        let options: GridLogOptions = serde_json::from_str(field("options")?)?;
        let version = field("antcov")?.clone();
        let end = records
            .metadata
            .get(META_GRID_END)
            .map(|m| -> Result<GridEnd> {
                let get = |k: &str| {
                    m.get(k).ok_or_else(|| {
                        LogError::Format(format!("the `{META_GRID_END}` record has no `{k}`"))
                    })
                };
                Ok(GridEnd {
                    rounds: get("rounds")?.parse().map_err(|e| {
                        LogError::Format(format!("the `{META_GRID_END}` record's rounds: {e}"))
                    })?,
                    robot_steps: get("robot_steps")?.parse().map_err(|e| {
                        LogError::Format(format!("the `{META_GRID_END}` record's robot_steps: {e}"))
                    })?,
                    reason: get("reason")?.clone(),
                })
            })
            .transpose()?;
        let events = records
            .messages
            .iter()
            .filter(|m| m.topic == EVENTS)
            .map(|m| serde_json::from_slice(&m.data))
            .collect::<Result<_, _>>()?;
        Ok(Self {
            version,
            run,
            options,
            end,
            events,
            messages: records.messages,
            truncated: records.truncated,
            damage: records.damage,
        })
    }

    /// The cover times of the coverages the log completed.
    pub fn cover_times(&self) -> Vec<f64> {
        self.events
            .iter()
            .filter_map(|e| match e {
                GridEvent::CoverageCompleted { cover_time, .. } => Some(*cover_time),
                GridEvent::Finished { .. } => None,
            })
            .collect()
    }

    /// The last round the log covers.
    pub fn last_round(&self) -> u64 {
        match &self.end {
            Some(e) => e.rounds,
            None => {
                let last = self.messages.iter().map(|m| m.log_time).max().unwrap_or(0);
                last / 1_000_000_000
            }
        }
    }

    /// Messages per topic.
    pub fn counts(&self) -> BTreeMap<&str, u64> {
        counts(&self.messages)
    }
}

#[cfg(test)]
mod tests {
    use std::io::Cursor;

    use super::*;

    pub(crate) fn run(seed: u64) -> GridRun {
        GridRun {
            rule: "node-counting".into(),
            k: None,
            map: "....\n.#..\n....\n".into(),
            connectivity: 4,
            robots: 2,
            shared: true,
            start: "corner".into(),
            seed: 1,
            trial_seed: seed,
            coverages: 3,
            max_steps: 10_000,
        }
    }

    pub(crate) fn logged(run: &GridRun, until: u64) -> (Vec<u8>, Logged) {
        let never = AtomicBool::new(false);
        let (w, l) = log_run(
            run,
            &GridLogOptions::default(),
            Cursor::new(Vec::new()),
            &never,
            until,
        )
        .unwrap();
        (w.into_inner(), l)
    }

    #[test]
    fn a_grid_log_reads_back_with_its_run_and_the_engines_cover_times() {
        let r = run(7);
        let (bytes, played) = logged(&r, u64::MAX);
        let mut sim = GridSim::new(&r.config().unwrap(), 7).unwrap();
        let outcome = sim.run(3, 10_000);
        assert_eq!(played.cover_times, outcome.cover_times);
        let log = GridLogContents::from_records(Records::read(&bytes).unwrap()).unwrap();
        assert_eq!(log.run, r);
        assert_eq!(log.cover_times(), outcome.cover_times);
        assert_eq!(
            log.end.as_ref().map(|e| e.reason.as_str()),
            Some("coverages")
        );
        assert_eq!(log.last_round(), outcome.steps);
        let counts = log.counts();
        assert_eq!(counts[ROBOTS], outcome.steps + 1);
        assert_eq!(counts[EVENTS], 4, "three coverages and the end");
        crate::tests::assert_ordered_with_schemas(&log.messages, &bytes);
        // The same run gives the same bytes; another seed other bytes.
        assert_eq!(logged(&r, u64::MAX).0, bytes);
        assert_ne!(logged(&run(8), u64::MAX).0, bytes);
    }

    #[test]
    fn a_stopped_grid_log_ends_where_it_stopped() {
        let (bytes, played) = logged(&run(7), 12);
        assert_eq!(played.end.rounds, 12);
        assert_eq!(played.end.reason, "interrupted");
        let log = GridLogContents::from_records(Records::read(&bytes).unwrap()).unwrap();
        assert_eq!(log.last_round(), 12);
        // A file cut in the middle still reads up to the cut.
        let cut = Records::read(&bytes[..bytes.len() / 2]).unwrap();
        assert!(cut.truncated.is_some() || !cut.metadata.contains_key(META_GRID_END));
    }

    #[test]
    fn grid_log_flags_are_checked() {
        let o =
            GridLogOptions::from_flags(&["robots".into(), "events".into()], &["cells=3".into()])
                .unwrap();
        assert_eq!(o.topics, vec![GridTopic::Robots, GridTopic::Events]);
        assert_eq!(o.cells_every, 3);
        for bad in ["cells=0", "cells=-1", "cells=x", "robots", "tf=1"] {
            let e = GridLogOptions::from_flags(&[], &[bad.into()]).unwrap_err();
            assert!(e.to_string().starts_with("--log-rate"), "{bad}: {e}");
        }
        assert!(GridLogOptions::from_flags(&["poses".into()], &[]).is_err());
    }
}
