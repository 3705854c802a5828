//! [`Publisher`]: a run's topics on a Foxglove [`Context`], logged in simulated time at
//! their rates. Every sink of the context gets them: an MCAP file ([`super::McapLog`]),
//! the live server's WebSocket, or both at once. A message is built only when some sink
//! listens to its channel, so a topic nobody watches costs nothing.

use std::sync::Arc;
use std::time::{Duration, Instant};

use ant_core::controller::CONTROL_HZ;
use ant_sim::sim::{Event, EventKind, Recorder, RobotId, Simulation};
use ant_sim::trail::TrailView;
use foxglove::messages::{FrameTransforms, Grid, Log, SceneUpdate};
use foxglove::{Channel, Context, PartialMetadata, RawChannel, Schema};

use super::topics::{self, LogOptions, Topic};
use crate::error::Result;

/// The channels of a run; `None` for a topic not published. The log's publisher and the
/// live server's each open them on their own context.
pub struct Channels {
    /// `/scene`.
    pub scene: Option<Channel<SceneUpdate>>,
    /// `/tf`.
    pub tf: Option<Channel<FrameTransforms>>,
    /// `/trail`.
    pub trail: Option<Channel<Grid>>,
    /// `/coverage`.
    pub coverage: Option<Channel<Grid>>,
    /// `/antcov/readings` (JSON).
    pub readings: Option<Arc<RawChannel>>,
    /// `/coverage/fraction` (JSON).
    pub fraction: Option<Arc<RawChannel>>,
    /// `/log`, the events as Foxglove log lines.
    pub log: Option<Channel<Log>>,
    /// `/antcov/events` (JSON), always open.
    pub events: Arc<RawChannel>,
}

impl Channels {
    /// The channels of `options`' topics on `ctx`.
    pub fn new(ctx: &Arc<Context>, options: &LogOptions) -> Result<Self> {
        let has = |t| options.has(t);
        let json = |t: Topic, name, schema| -> Result<_> {
            has(t)
                .then(|| json_channel(ctx, t.name(), name, schema))
                .transpose()
        };
        Ok(Self {
            scene: has(Topic::Scene).then(|| ctx.channel_builder(Topic::Scene.name()).build()),
            tf: has(Topic::Tf).then(|| ctx.channel_builder(Topic::Tf.name()).build()),
            trail: has(Topic::Trail).then(|| ctx.channel_builder(Topic::Trail.name()).build()),
            coverage: has(Topic::Coverage)
                .then(|| ctx.channel_builder(Topic::Coverage.name()).build()),
            readings: json(Topic::Readings, "antcov.Readings", topics::READINGS_SCHEMA)?,
            fraction: json(
                Topic::Fraction,
                "antcov.CoveredFraction",
                topics::FRACTION_SCHEMA,
            )?,
            log: has(Topic::Events).then(|| ctx.channel_builder(Topic::Events.name()).build()),
            events: json_channel(ctx, topics::EVENTS, "antcov.Event", topics::EVENT_SCHEMA)?,
        })
    }
}

/// Steps between messages of each periodic topic.
#[derive(Debug, Clone, Copy)]
pub struct Every {
    /// `/tf`.
    pub poses: u64,
    /// `/trail` and `/coverage`.
    pub grids: u64,
    /// `/scene`.
    pub scene: u64,
    /// `/antcov/readings`.
    pub readings: u64,
    /// `/coverage/fraction`.
    pub fraction: u64,
}

impl Every {
    /// The steps of `options`' rates for a run stepping `dt` seconds.
    pub fn new(options: &LogOptions, dt: f64) -> Self {
        let steps = |seconds: f64| ((seconds / dt).round() as u64).max(1);
        Self {
            poses: steps(1.0 / options.poses_hz),
            grids: steps(options.grid_every),
            scene: steps(options.scene_every),
            readings: steps(1.0 / CONTROL_HZ),
            fraction: steps(1.0),
        }
    }
}

/// Publishes a run's topics as it goes (see the module docs).
pub struct Publisher {
    ch: Channels,
    every: Every,
    started: bool,
    scene_due: bool,
    /// The readings message, reused from tick to tick.
    tick: topics::TickMsg,
    gone: Vec<RobotId>,
    /// The trail grid, updated where the raster was written since the last one.
    trail_view: TrailView,
    /// The JSON of the message being logged (reused: no allocation per message).
    buf: Vec<u8>,
    spent: Duration,
    encode_error: Option<String>,
}

impl std::fmt::Debug for Publisher {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Publisher")
            .field("started", &self.started)
            .finish_non_exhaustive()
    }
}

/// A JSON channel on `ctx` with its JSON Schema.
pub(super) fn json_channel(
    ctx: &Arc<Context>,
    topic: &str,
    schema_name: &str,
    schema: &'static str,
) -> Result<Arc<RawChannel>> {
    Ok(ctx
        .channel_builder(topic)
        .message_encoding("json")
        .schema(Schema::new(schema_name, "jsonschema", schema.as_bytes()))
        .build_raw()?)
}

impl Publisher {
    /// The channels of `options`' topics on `ctx`, for a run stepping `dt` seconds.
    /// [`Recorder::on_begin`] (or [`Self::publish_all`]) logs the state first.
    pub fn new(ctx: &Arc<Context>, dt: f64, options: &LogOptions) -> Result<Self> {
        Ok(Self {
            ch: Channels::new(ctx, options)?,
            every: Every::new(options, dt),
            started: false,
            scene_due: true,
            tick: topics::TickMsg {
                time: 0.0,
                robots: Vec::new(),
            },
            gone: Vec::new(),
            trail_view: TrailView::default(),
            buf: Vec::with_capacity(512),
            spent: Duration::ZERO,
            encode_error: None,
        })
    }

    /// Publishes every periodic topic now, whatever its rate: what a file or a viewer
    /// that starts in the middle of a run needs first.
    pub fn publish_all(&mut self, sim: &Simulation) {
        self.started = true;
        self.periodic(sim, true);
    }

    /// Wall time spent building and logging messages so far (the sinks' work included:
    /// an MCAP file's encoding, compression and writing happen on this thread).
    pub fn spent(&self) -> Duration {
        self.spent
    }

    /// The first message that could not be encoded, if one could not (it was not logged).
    pub fn take_encode_error(&mut self) -> Option<String> {
        self.encode_error.take()
    }

    fn json(&mut self, ch: &RawChannel, value: &impl serde::Serialize, time: f64) {
        self.buf.clear();
        match serde_json::to_writer(&mut self.buf, value) {
            Ok(()) => {
                ch.log_with_meta(
                    &self.buf,
                    PartialMetadata::with_log_time(topics::nanos(time)),
                );
            }
            Err(e) => {
                self.encode_error.get_or_insert(e.to_string());
            }
        }
    }

    fn event(&mut self, e: &Event) {
        let begun = Instant::now();
        self.log_event(e);
        self.spent += begun.elapsed();
    }

    fn log_event(&mut self, e: &Event) {
        let events = Arc::clone(&self.ch.events);
        if events.has_sinks() {
            self.json(&events, e, e.time);
        }
        if let Some(log) = &self.ch.log
            && log.has_sinks()
        {
            log.log_with_time(&topics::log_line(e), topics::nanos(e.time));
        }
        if self.ch.scene.is_some() {
            match e.kind {
                EventKind::RobotRemoved { robot } => {
                    self.gone.push(robot);
                    self.scene_due = true;
                }
                EventKind::RobotAdded { .. } => self.scene_due = true,
                _ => {}
            }
        }
    }

    /// Logs what is due at `sim`'s step (everything when `all`). Runs every step, so it
    /// only decides; each topic is built in a function of its own, out of line, which
    /// keeps this one's stack frame small (a frame holding every message would be probed
    /// page by page on every call).
    fn periodic(&mut self, sim: &Simulation, all: bool) {
        let s = sim.steps();
        let due = |every: u64| all || s.is_multiple_of(every);
        let scene = self.ch.scene.is_some() && (self.scene_due || due(self.every.scene));
        let tf = self.ch.tf.is_some() && due(self.every.poses);
        let grids =
            due(self.every.grids) && (self.ch.trail.is_some() || self.ch.coverage.is_some());
        let readings = self.ch.readings.is_some() && due(self.every.readings);
        let fraction = self.ch.fraction.is_some() && due(self.every.fraction);
        if !(scene || tf || grids || readings || fraction) {
            return;
        }
        let begun = Instant::now();
        if scene {
            self.log_scene(sim);
        }
        if tf {
            self.log_tf(sim);
        }
        if grids {
            self.log_grids(sim);
        }
        if readings {
            self.log_readings(sim);
        }
        if fraction {
            self.log_fraction(sim);
        }
        self.spent += begun.elapsed();
    }

    #[inline(never)]
    fn log_scene(&mut self, sim: &Simulation) {
        if let Some(ch) = &self.ch.scene
            && ch.has_sinks()
        {
            ch.log_with_time(&topics::scene(sim, &self.gone), topics::nanos(sim.time()));
        }
        self.gone.clear();
        self.scene_due = false;
    }

    #[inline(never)]
    fn log_tf(&mut self, sim: &Simulation) {
        if let Some(ch) = &self.ch.tf
            && ch.has_sinks()
        {
            ch.log_with_time(&topics::transforms(sim), topics::nanos(sim.time()));
        }
    }

    #[inline(never)]
    fn log_grids(&mut self, sim: &Simulation) {
        let t = topics::nanos(sim.time());
        if let Some(ch) = &self.ch.trail
            && ch.has_sinks()
        {
            ch.log_with_time(&topics::trail_grid(sim, &mut self.trail_view), t);
        }
        if let Some(ch) = &self.ch.coverage
            && ch.has_sinks()
        {
            ch.log_with_time(&topics::coverage_grid(sim), t);
        }
    }

    #[inline(never)]
    fn log_readings(&mut self, sim: &Simulation) {
        let Some(ch) = self.ch.readings.clone() else {
            return;
        };
        if !ch.has_sinks() {
            return;
        }
        let mut tick = std::mem::take(&mut self.tick);
        tick.time = sim.time();
        tick.robots.clear();
        tick.robots
            .extend(sim.robot_ids().filter_map(|id| topics::readings(sim, id)));
        if !tick.robots.is_empty() {
            self.json(&ch, &tick, sim.time());
        }
        self.tick = tick;
    }

    #[inline(never)]
    fn log_fraction(&mut self, sim: &Simulation) {
        let Some(ch) = self.ch.fraction.clone() else {
            return;
        };
        if ch.has_sinks() {
            let m = topics::FractionMsg {
                time: sim.time(),
                fraction: sim.coverage().covered_fraction(),
                completed: sim.coverage().completed(),
            };
            self.json(&ch, &m, sim.time());
        }
    }
}

impl Recorder for Publisher {
    fn on_begin(&mut self, sim: &Simulation) {
        self.publish_all(sim);
    }

    fn on_step(&mut self, sim: &Simulation) {
        if !self.started {
            // Started without `on_begin`: the state published first is after one step.
            self.publish_all(sim);
            return;
        }
        self.periodic(sim, false);
    }

    fn on_event(&mut self, _sim: &Simulation, event: &Event) {
        self.event(event);
    }
}
