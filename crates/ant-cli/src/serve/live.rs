//! What live clients see: the run's topics on the WebSocket's own context, thinned to
//! rates a viewer can use. Each periodic topic goes out on the steps the recording logs
//! it (so at real time a viewer sees what the file holds), but at most at its
//! wall-clock rate; a grid only when it changed. The recording, on a context of its
//! own, stays complete at its own rates whatever the simulation's speed.
//!
//! Events (`/antcov/events` and their `/events` lines) are never thinned, and a change of
//! robots re-sends the scene at once. The simulation clock goes to clients at its own
//! wall-clock rate through the protocol's `time` message.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use ant_core::controller::CONTROL_HZ;
use ant_log::LogOptions;
use ant_log::publisher::{Channels, Every};
use ant_log::topics;
use ant_sim::sim::{Event, EventKind, Recorder, RobotId, Simulation};
use ant_sim::trail::TrailView;
use foxglove::{Context, PartialMetadata, RawChannel, WebSocketServerHandle};
use serde::Serialize;

/// Default wall-clock rates, Hz: poses smooth enough to follow a robot, readings at the
/// controller's own tick, the rest a few times a second or less.
pub const DEFAULT_TF_HZ: f64 = 30.0;
/// See [`DEFAULT_TF_HZ`].
pub const DEFAULT_READINGS_HZ: f64 = CONTROL_HZ;
/// See [`DEFAULT_TF_HZ`].
pub const DEFAULT_SCENE_HZ: f64 = 1.0;
/// See [`DEFAULT_TF_HZ`].
pub const DEFAULT_GRIDS_HZ: f64 = 1.0;
/// See [`DEFAULT_TF_HZ`].
pub const DEFAULT_FRACTION_HZ: f64 = 4.0;
/// See [`DEFAULT_TF_HZ`].
pub const DEFAULT_TIME_HZ: f64 = 30.0;

/// Lowest and highest wall-clock rate `--live-rate` takes, Hz.
pub const LIVE_HZ_RANGE: (f64, f64) = (0.01, 1000.0);

/// Wall-clock rates of the live topics, Hz.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LiveRates {
    /// `/tf`.
    pub tf: f64,
    /// `/antcov/readings`.
    pub readings: f64,
    /// `/scene`.
    pub scene: f64,
    /// `/trail` and `/coverage`.
    pub grids: f64,
    /// `/antcov/covered_fraction`.
    pub fraction: f64,
    /// The simulation clock (the protocol's `time` message).
    pub time: f64,
}

impl Default for LiveRates {
    fn default() -> Self {
        Self {
            tf: DEFAULT_TF_HZ,
            readings: DEFAULT_READINGS_HZ,
            scene: DEFAULT_SCENE_HZ,
            grids: DEFAULT_GRIDS_HZ,
            fraction: DEFAULT_FRACTION_HZ,
            time: DEFAULT_TIME_HZ,
        }
    }
}

impl LiveRates {
    /// The rates `--live-rate KEY=HZ` flags give over the defaults, checked.
    pub fn from_flags(flags: &[String]) -> Result<Self, String> {
        let mut r = Self::default();
        for f in flags {
            let (key, value) = f
                .split_once('=')
                .ok_or_else(|| format!("--live-rate {f}: expected KEY=HZ"))?;
            let v: f64 = value
                .trim()
                .parse()
                .map_err(|_| format!("--live-rate {f}: {value} is not a number"))?;
            let field = match key.trim() {
                "tf" => &mut r.tf,
                "readings" => &mut r.readings,
                "scene" => &mut r.scene,
                "grids" => &mut r.grids,
                "fraction" => &mut r.fraction,
                "time" => &mut r.time,
                _ => {
                    return Err(format!(
                        "--live-rate {f}: unknown topic {key}: expected tf, readings, scene, \
                         grids, fraction or time"
                    ));
                }
            };
            let (lo, hi) = LIVE_HZ_RANGE;
            if !(v.is_finite() && (lo..=hi).contains(&v)) {
                return Err(format!(
                    "--live-rate {f}: {v} is out of range: expected {lo} to {hi} Hz"
                ));
            }
            *field = v;
        }
        Ok(r)
    }
}

/// Lets a topic through at most at a wall-clock rate, on average: it opens half a
/// period early, so a topic due at exactly its rate (a run at real time) jitters through
/// every time, and the next opening is counted from the last one, not from when it was
/// used, so a faster topic is not slowed below its rate.
#[derive(Debug, Clone, Copy)]
struct Gate {
    period: Duration,
    next: Option<Instant>,
}

impl Gate {
    fn new(hz: f64) -> Self {
        Self {
            period: Duration::from_secs_f64(1.0 / hz),
            next: None,
        }
    }

    /// Counts from a message sent now outside the gate (everything sent at once).
    fn sent(&mut self, now: Instant) {
        self.next = Some(now + self.period);
    }

    fn pass(&mut self, now: Instant) -> bool {
        let half = self.period / 2;
        if self.next.is_some_and(|n| now + half < n) {
            return false;
        }
        let base = self.next.unwrap_or(now);
        self.next = Some((base + self.period).max(now + half));
        true
    }
}

struct Gates {
    tf: Gate,
    readings: Gate,
    scene: Gate,
    grids: Gate,
    fraction: Gate,
    time: Gate,
}

impl Gates {
    fn sent(&mut self, now: Instant) {
        for g in [
            &mut self.tf,
            &mut self.readings,
            &mut self.scene,
            &mut self.grids,
            &mut self.fraction,
            &mut self.time,
        ] {
            g.sent(now);
        }
    }

    fn new(r: &LiveRates) -> Self {
        Self {
            tf: Gate::new(r.tf),
            readings: Gate::new(r.readings),
            scene: Gate::new(r.scene),
            grids: Gate::new(r.grids),
            fraction: Gate::new(r.fraction),
            time: Gate::new(r.time),
        }
    }
}

/// Messages of each topic sent to live clients so far (what `GET /status` shows).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct LiveCounts {
    /// `/tf`.
    pub tf: u64,
    /// `/antcov/readings`.
    pub readings: u64,
    /// `/scene`.
    pub scene: u64,
    /// `/trail`.
    pub trail: u64,
    /// `/coverage`.
    pub coverage: u64,
    /// `/antcov/covered_fraction`.
    pub fraction: u64,
    /// `/antcov/events`.
    pub events: u64,
    /// Grids not sent because they had not changed since the last one.
    pub grids_unchanged: u64,
}

/// The live side of the topics (see the module docs).
pub struct Live {
    ch: Channels,
    every: Every,
    rates: LiveRates,
    gates: Gates,
    ws: Option<Arc<WebSocketServerHandle>>,
    /// Set when a client subscribes: everything is sent again, so that it sees the grids
    /// and the scene without waiting for them to change.
    resend: Arc<AtomicBool>,
    started: bool,
    scene_due: bool,
    gone: Vec<RobotId>,
    trail_view: TrailView,
    trail_sent: Vec<u8>,
    coverage_sent: Vec<u8>,
    tick: topics::TickMsg,
    buf: Vec<u8>,
    counts: LiveCounts,
    /// The last simulated time sent as the clock, nanoseconds.
    clock_sent: Option<u64>,
}

impl std::fmt::Debug for Live {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Live")
            .field("rates", &self.rates)
            .field("counts", &self.counts)
            .finish_non_exhaustive()
    }
}

impl Live {
    /// The channels of `options`' topics on `ctx` (the WebSocket's context), for a run
    /// stepping `dt` seconds, sent at most at `rates`; `ws` takes the clock.
    pub fn new(
        ctx: &Arc<Context>,
        dt: f64,
        options: &LogOptions,
        rates: LiveRates,
        ws: Option<Arc<WebSocketServerHandle>>,
        resend: Arc<AtomicBool>,
    ) -> anyhow::Result<Self> {
        let ch = Channels::new(ctx, options)?;
        Ok(Self {
            ch,
            every: Every::new(options, dt),
            rates,
            gates: Gates::new(&rates),
            ws,
            resend,
            started: false,
            scene_due: true,
            gone: Vec::new(),
            trail_view: TrailView::default(),
            trail_sent: Vec::new(),
            coverage_sent: Vec::new(),
            tick: topics::TickMsg {
                time: 0.0,
                robots: Vec::new(),
            },
            buf: Vec::with_capacity(512),
            counts: LiveCounts::default(),
            clock_sent: None,
        })
    }

    /// The wall-clock rates.
    pub fn rates(&self) -> LiveRates {
        self.rates
    }

    /// Messages sent so far.
    pub fn counts(&self) -> LiveCounts {
        self.counts
    }

    /// Sends `parameters` to the clients subscribed to them.
    pub fn publish_parameters(&self, parameters: Vec<foxglove::websocket::Parameter>) {
        if let Some(ws) = &self.ws {
            ws.publish_parameter_values(parameters);
        }
    }

    /// Lets go of the WebSocket handle (so the server can be stopped).
    pub fn release(&mut self) {
        self.ws = None;
    }

    /// A new run in place of the old (a reset): the old run's robots are deleted from the
    /// scene, everything of the new one is sent next.
    pub fn restart(&mut self, old: &Simulation, new: &Simulation, options: &LogOptions) {
        self.gone.clear();
        self.gone.extend(old.robot_ids());
        self.every = Every::new(options, new.dt());
        self.trail_view = TrailView::default();
        self.trail_sent.clear();
        self.coverage_sent.clear();
        self.clock_sent = None;
        self.publish_all(new);
    }

    /// Sends every topic now, gates or not.
    pub fn publish_all(&mut self, sim: &Simulation) {
        self.started = true;
        self.trail_sent.clear();
        self.coverage_sent.clear();
        self.periodic(sim, true);
        let now = Instant::now();
        self.clock(sim, now, true);
        self.gates.sent(now);
    }

    /// Between batches of steps (and while paused): sends everything again when a client
    /// subscribed, and the clock when its time has come.
    pub fn tick(&mut self, sim: &Simulation) {
        if self.resend.swap(false, Ordering::Relaxed) {
            self.publish_all(sim);
            return;
        }
        self.clock(sim, Instant::now(), false);
    }

    fn clock(&mut self, sim: &Simulation, now: Instant, force: bool) {
        let Some(ws) = &self.ws else { return };
        let t = topics::nanos(sim.time());
        if self.clock_sent == Some(t) && !force {
            return;
        }
        if force || self.gates.time.pass(now) {
            ws.broadcast_time(t);
            self.clock_sent = Some(t);
        }
    }

    fn json(&mut self, ch: &RawChannel, value: &impl Serialize, time: f64) -> bool {
        self.buf.clear();
        if serde_json::to_writer(&mut self.buf, value).is_err() {
            return false;
        }
        ch.log_with_meta(
            &self.buf,
            PartialMetadata::with_log_time(topics::nanos(time)),
        );
        true
    }

    /// Sends what is due at `sim`'s step (everything when `all`). Runs every step, so it
    /// only decides; the messages are built out of line.
    fn periodic(&mut self, sim: &Simulation, all: bool) {
        let s = sim.steps();
        let on = |every: u64| all || s.is_multiple_of(every);
        let scene_step = self.ch.scene.is_some() && (self.scene_due || on(self.every.scene));
        let tf_step = self.ch.tf.is_some() && on(self.every.poses);
        let grid_step =
            on(self.every.grids) && (self.ch.trail.is_some() || self.ch.coverage.is_some());
        let readings_step = self.ch.readings.is_some() && on(self.every.readings);
        let fraction_step = self.ch.fraction.is_some() && on(self.every.fraction);
        if !(scene_step || tf_step || grid_step || readings_step || fraction_step) {
            return;
        }
        let now = Instant::now();
        // A change of robots goes out at once; the periodic scene waits for its gate.
        if scene_step && (all || self.scene_due || self.gates.scene.pass(now)) {
            self.send_scene(sim);
        }
        if tf_step && (all || self.gates.tf.pass(now)) {
            self.send_tf(sim);
        }
        if grid_step && (all || self.gates.grids.pass(now)) {
            self.send_grids(sim);
        }
        if readings_step && (all || self.gates.readings.pass(now)) {
            self.send_readings(sim);
        }
        if fraction_step && (all || self.gates.fraction.pass(now)) {
            self.send_fraction(sim);
        }
        self.clock(sim, now, false);
    }

    #[inline(never)]
    fn send_scene(&mut self, sim: &Simulation) {
        if let Some(ch) = &self.ch.scene
            && ch.has_sinks()
        {
            ch.log_with_time(&topics::scene(sim, &self.gone), topics::nanos(sim.time()));
            self.counts.scene += 1;
        }
        self.gone.clear();
        self.scene_due = false;
    }

    #[inline(never)]
    fn send_tf(&mut self, sim: &Simulation) {
        if let Some(ch) = &self.ch.tf
            && ch.has_sinks()
        {
            ch.log_with_time(&topics::transforms(sim), topics::nanos(sim.time()));
            self.counts.tf += 1;
        }
    }

    #[inline(never)]
    fn send_grids(&mut self, sim: &Simulation) {
        let t = topics::nanos(sim.time());
        if let Some(ch) = &self.ch.trail
            && ch.has_sinks()
        {
            let grid = topics::trail_grid(sim, &mut self.trail_view);
            if grid.data.as_ref() == self.trail_sent.as_slice() {
                self.counts.grids_unchanged += 1;
            } else {
                self.trail_sent.clear();
                self.trail_sent.extend_from_slice(&grid.data);
                ch.log_with_time(&grid, t);
                self.counts.trail += 1;
            }
        }
        if let Some(ch) = &self.ch.coverage
            && ch.has_sinks()
        {
            let grid = topics::coverage_grid(sim);
            if grid.data.as_ref() == self.coverage_sent.as_slice() {
                self.counts.grids_unchanged += 1;
            } else {
                self.coverage_sent.clear();
                self.coverage_sent.extend_from_slice(&grid.data);
                ch.log_with_time(&grid, t);
                self.counts.coverage += 1;
            }
        }
    }

    #[inline(never)]
    fn send_readings(&mut self, sim: &Simulation) {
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
        if !tick.robots.is_empty() && self.json(&ch, &tick, sim.time()) {
            self.counts.readings += 1;
        }
        self.tick = tick;
    }

    #[inline(never)]
    fn send_fraction(&mut self, sim: &Simulation) {
        let Some(ch) = self.ch.fraction.clone() else {
            return;
        };
        if ch.has_sinks() {
            let m = topics::FractionMsg {
                time: sim.time(),
                fraction: sim.coverage().covered_fraction(),
                completed: sim.coverage().completed(),
            };
            if self.json(&ch, &m, sim.time()) {
                self.counts.fraction += 1;
            }
        }
    }
}

impl Recorder for Live {
    fn on_begin(&mut self, sim: &Simulation) {
        self.publish_all(sim);
    }

    fn on_step(&mut self, sim: &Simulation) {
        if !self.started {
            self.publish_all(sim);
            return;
        }
        self.periodic(sim, false);
    }

    fn on_event(&mut self, _sim: &Simulation, e: &Event) {
        let events = Arc::clone(&self.ch.events);
        if events.has_sinks() && self.json(&events, e, e.time) {
            self.counts.events += 1;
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
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_gate_keeps_its_average_rate_and_lets_a_real_time_topic_through() {
        let start = Instant::now();
        let period = Duration::from_millis(100);
        // Asked for as often as possible, for 10 s: 100 openings, give or take one.
        let mut g = Gate::new(10.0);
        let opened = (0..10_000)
            .filter(|i| g.pass(start + Duration::from_millis(*i)))
            .count();
        assert!((100..=101).contains(&opened), "{opened}");
        // Asked for at its own rate, each time a little early or late: always open.
        let mut g = Gate::new(10.0);
        for i in 0..100u32 {
            let jitter = if i % 2 == 0 {
                Duration::ZERO
            } else {
                Duration::from_millis(30)
            };
            let at = start + period * i + Duration::from_millis(30) - jitter;
            assert!(g.pass(at), "asked at {i}");
        }
    }

    #[test]
    fn at_real_time_the_default_live_rates_let_every_recorded_message_through() {
        use ant_log::topics::{DEFAULT_GRID_EVERY, DEFAULT_POSES_HZ, DEFAULT_SCENE_EVERY};
        let r = LiveRates::default();
        // The recording's default rates, per simulated second, against the live ones per
        // wall second: at --speed 1 the same.
        for (recorded, live) in [
            (DEFAULT_POSES_HZ, r.tf),
            (CONTROL_HZ, r.readings),
            (1.0 / DEFAULT_SCENE_EVERY, r.scene),
            (1.0 / DEFAULT_GRID_EVERY, r.grids),
            (1.0, r.fraction),
        ] {
            assert!(recorded <= live, "{recorded} Hz recorded, {live} Hz live");
        }
    }

    #[test]
    fn live_rate_flags_are_checked() {
        let r = LiveRates::from_flags(&["tf=5".into(), " grids = 0.5".into()]).unwrap();
        assert_eq!((r.tf, r.grids), (5.0, 0.5));
        assert_eq!(r.readings, DEFAULT_READINGS_HZ);
        let e = LiveRates::from_flags(&["tf=0".into()]).unwrap_err();
        assert!(e.contains("0.01 to 1000"), "{e}");
        let e = LiveRates::from_flags(&["poses=3".into()]).unwrap_err();
        assert!(e.contains("unknown topic poses"), "{e}");
        assert!(LiveRates::from_flags(&["tf".into()]).is_err());
    }
}
