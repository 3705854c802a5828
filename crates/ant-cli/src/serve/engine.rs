//! The simulation thread: it owns the run, steps it at its rate, publishes its topics,
//! records it, and carries out the requests the HTTP API passes it, between steps. Nothing
//! a client does can slow it except through requests, which are bounded in number.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{Receiver, RecvTimeoutError};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use ant_core::controller::PebblesParams;
use ant_sim::command::{Applied, Command, MAX_CONTROLLER_SCALE};
use ant_sim::field::short;
use ant_sim::scenario::Scenario;
use ant_sim::schema::ControllerKind;
use ant_sim::sim::{EventKind, Simulation, Until};
use ant_sim::trail::TrailView;
use foxglove::Context;
use foxglove::websocket::Parameter;
use serde_json::json;
use tokio::sync::oneshot;

use super::live::Live;
use super::pace::{Clock, Rate};
use super::params::{self, Change};
use super::record::Recording;
use super::snapshot::{self, View};
use super::state::{COMMAND_HISTORY, CommandHistory, EventLog, Status};
use ant_log::LogOptions;
use ant_log::publisher::Publisher;

/// Most physics steps one `POST /step` may ask for.
pub const MAX_STEP_REQUEST: u64 = 100_000;

/// Most commands one `POST /commands` may carry.
pub const MAX_COMMANDS: usize = 100;

/// Most faults scheduled through the API that may wait for their trigger at once.
pub const MAX_SCHEDULED: u64 = 1000;

/// Longest the thread steps before it looks at requests again: requests wait at most
/// about this long, and the status is at most about this old.
const BATCH: Duration = Duration::from_millis(20);

/// How often the status is refreshed while the run goes on.
const STATUS_EVERY: Duration = Duration::from_millis(100);

/// Requests taken between two batches of steps, at most.
const REQUESTS_PER_BATCH: usize = 64;

/// What a client asks the simulation thread for.
#[derive(Debug)]
pub enum Request {
    /// Apply commands in order, stopping at the first refused.
    Commands(Vec<Command>),
    /// Pause.
    Pause,
    /// Resume at the rate asked for.
    Resume,
    /// Take this many steps (paused runs only).
    Step(u64),
    /// Change the rate.
    SetRate(Rate),
    /// The trail raster as a PNG.
    TrailPng,
    /// The page's picture's data.
    View,
    /// The run's state: scenario, the newest commands, status.
    State,
    /// A new run in place of this one, from `scenario` (the run's own if `None`) with
    /// `seed` (the scenario's if `None`); the recording goes on in a new file.
    Reset {
        /// The new scenario.
        scenario: Option<Box<Scenario>>,
        /// The new seed.
        seed: Option<u64>,
    },
    /// The parameters named (all for none).
    GetParameters(Vec<String>),
    /// Set parameters: all checked first, then applied in order.
    SetParameters(Vec<Parameter>),
}

/// The answer to a [`Request`].
#[derive(Debug)]
pub enum Reply {
    /// The status after the request.
    Status(Box<Status>),
    /// Commands applied: one entry each.
    Applied(Vec<serde_json::Value>),
    /// Command `index` was refused (those before it were applied, listed in `applied`).
    Refused {
        /// Its index in the request.
        index: usize,
        /// Why.
        error: String,
        /// The commands applied before it.
        applied: Vec<serde_json::Value>,
    },
    /// The request does not fit the run's state (stepping a running run).
    Conflict(String),
    /// A PNG image.
    Png(Vec<u8>),
    /// The page's picture's data, to draw off the simulation thread.
    View(Box<View>),
    /// A JSON document.
    Json(serde_json::Value),
    /// Parameters' values.
    Parameters(Vec<Parameter>),
    /// The request is not valid for the run (a parameter of the wrong type, a reset to a
    /// world too large).
    Invalid(String),
    /// The request failed on the server's side.
    Failed(String),
}

/// A request and where its reply goes.
#[derive(Debug)]
pub struct Envelope {
    /// The request.
    pub request: Request,
    /// Where the reply goes.
    pub reply: oneshot::Sender<Reply>,
}

/// What the HTTP side reads without asking the simulation thread.
#[derive(Debug)]
pub struct Shared {
    /// The latest status.
    pub status: Mutex<Status>,
    /// The recent events.
    pub events: Mutex<EventLog>,
    /// Requests refused because the queue to the simulation thread was full.
    pub busy: AtomicU64,
}

/// The simulation thread's state (see the module docs).
pub struct Engine {
    sim: Simulation,
    ctx: Arc<Context>,
    /// The recording's topics, complete (on the recording's context); `None` unrecorded.
    publisher: Option<Publisher>,
    /// The live clients' topics, thinned (on the WebSocket's context).
    live: Live,
    recording: Option<Recording>,
    log_flags: LogFlags,
    /// The controller every robot was last given, and its parameters.
    controller: (ControllerKind, PebblesParams),
    /// The parameters as last sent to their subscribers; looked at again after requests.
    params_sent: Vec<Parameter>,
    params_dirty: bool,
    shared: Arc<Shared>,
    requests: Receiver<Envelope>,
    clock: Clock,
    paused: bool,
    pending: u64,
    waiting: Vec<(u64, oneshot::Sender<Reply>)>,
    commands: CommandHistory,
    /// Faults scheduled through the API and not applied yet, as far as the events tell.
    scheduled: u64,
    until: Option<f64>,
    started: Instant,
    meter: (Instant, f64),
    sim_speed: f64,
    clients: Box<dyn Fn() -> usize + Send>,
    status_at: Instant,
    /// The trail as the page's picture last showed it.
    page_view: TrailView,
}

impl std::fmt::Debug for Engine {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Engine")
            .field("steps", &self.sim.steps())
            .field("paused", &self.paused)
            .finish_non_exhaustive()
    }
}

/// The `--log-topics` and `--log-rate` flags, for the options of a run reset to another
/// scenario (whose step may differ).
#[derive(Debug, Clone, Default)]
pub struct LogFlags {
    /// `--log-topics`.
    pub topics: Vec<String>,
    /// `--log-rate`.
    pub rates: Vec<String>,
}

/// How an engine is set up.
pub struct Setup {
    /// The run, at its start.
    pub sim: Simulation,
    /// The recording's context.
    pub ctx: Arc<Context>,
    /// The recording's topics (`None` unrecorded).
    pub publisher: Option<Publisher>,
    /// The live topics.
    pub live: Live,
    /// The flags they came from.
    pub log_flags: LogFlags,
    /// The recording, not started yet.
    pub recording: Option<Recording>,
    /// The rate to start at.
    pub rate: Rate,
    /// Whether to start paused.
    pub paused: bool,
    /// Simulated seconds to stop at.
    pub until: Option<f64>,
    /// WebSocket clients connected now.
    pub clients: Box<dyn Fn() -> usize + Send>,
}

fn applied_json(step: u64, command: &Command, applied: Applied) -> serde_json::Value {
    let what = match applied {
        Applied::Done => json!({"result": "done"}),
        Applied::RobotAdded(id) => json!({"result": "robot_added", "robot": id.0}),
        Applied::Scheduled => json!({"result": "scheduled"}),
        Applied::FaultApplied { skipped } => {
            json!({"result": if skipped { "skipped" } else { "applied" }})
        }
    };
    let mut v = json!({"step": step, "command": command});
    if let (Some(v), serde_json::Value::Object(w)) = (v.as_object_mut(), what) {
        v.extend(w);
    }
    v
}

/// The ranges a command's numbers must lie in beyond those the run itself checks: a
/// `drive`'s `heading` as the controller gives it (−π to π radians) and its `speed` at
/// most [`MAX_CONTROLLER_SCALE`], the bound of the controller's own `max_speed`; an
/// `add_robot`'s `at` inside the terrain's bounding box, as a world file's robots (its
/// heading, like theirs, only finite).
fn check_numbers(command: &Command, sim: &Simulation) -> Result<(), String> {
    match command {
        Command::Drive { heading, speed, .. } => {
            use std::f64::consts::PI;
            if !(-PI..=PI).contains(heading) {
                return Err(format!(
                    "heading = {} is out of range: expected -π to π radians (-3.1416 to 3.1416)",
                    short(*heading)
                ));
            }
            if !(0.0..=MAX_CONTROLLER_SCALE).contains(speed) {
                return Err(format!(
                    "speed = {} is out of range: expected 0 to {} m/s (MAX_CONTROLLER_SCALE; the \
                     tracks' top speed limits it further)",
                    short(*speed),
                    short(MAX_CONTROLLER_SCALE)
                ));
            }
        }
        Command::AddRobot { at: Some(p) } => {
            let b = sim.world().terrain().bounds();
            for (name, v, lo, hi) in [("x", p.x, b.min.x, b.max.x), ("y", p.y, b.min.y, b.max.y)] {
                if !(lo..=hi).contains(&v) {
                    return Err(format!(
                        "at.{name} = {} is out of range: expected {lo} to {hi} m (the terrain)",
                        short(v)
                    ));
                }
            }
        }
        _ => {}
    }
    Ok(())
}

impl Engine {
    /// What the request side shares with the engine of `sim`, made before either.
    pub fn shared(sim: &Simulation) -> Arc<Shared> {
        Arc::new(Shared {
            status: Mutex::new(Status::of(sim, 0, 0)),
            events: Mutex::new(EventLog::default()),
            busy: AtomicU64::new(0),
        })
    }

    /// An engine; requests come in on `requests`, `shared` is what the request side
    /// reads.
    pub fn new(setup: Setup, requests: Receiver<Envelope>, shared: Arc<Shared>) -> Self {
        let Setup {
            mut sim,
            ctx,
            publisher,
            live,
            log_flags,
            recording,
            rate,
            paused,
            until,
            clients,
        } = setup;
        // The engine keeps its own bounded history; the run's own list stays empty.
        sim.set_event_cap(Some(1024));
        let now = Instant::now();
        let spec = sim.world().spec();
        let controller = (spec.run.controller, spec.controller.clone());
        Self {
            clock: Clock::new(rate, sim.dt(), sim.time()),
            sim,
            ctx,
            publisher,
            live,
            log_flags,
            controller,
            params_sent: Vec::new(),
            params_dirty: true,
            recording,
            shared,
            requests,
            paused,
            pending: 0,
            waiting: Vec::new(),
            commands: CommandHistory::default(),
            scheduled: 0,
            until,
            started: now,
            meter: (now, 0.0),
            sim_speed: 0.0,
            clients,
            status_at: now,
            page_view: TrailView::default(),
        }
    }

    /// Runs until `stop` is set or the time asked for is reached; says why it stopped.
    /// The recording is finished either way.
    pub fn run(&mut self, stop: &AtomicBool) -> anyhow::Result<&'static str> {
        if let Some(r) = &mut self.recording {
            r.start(&self.ctx, &self.sim)?;
        }
        use ant_sim::sim::Recorder as _;
        self.publisher.on_begin(&self.sim);
        self.live.on_begin(&self.sim);
        self.refresh_status();
        let reason = loop {
            if stop.load(Ordering::SeqCst) {
                break "interrupted";
            }
            if self.remaining() == 0 {
                break "time";
            }
            let (due, wait) = self.due();
            if due == 0
                && let Some(env) = self.wait_for_request(wait)
            {
                self.handle(env);
            }
            for _ in 0..REQUESTS_PER_BATCH {
                match self.requests.try_recv() {
                    Ok(env) => self.handle(env),
                    Err(_) => break,
                }
            }
            if self.params_dirty {
                self.publish_parameters();
            }
            let (due, _) = self.due();
            let taken = self.take_steps(due.min(self.remaining()));
            self.live.tick(&self.sim);
            self.after_steps(taken)?;
        };
        self.close(reason)?;
        Ok(reason)
    }

    /// The run, for the final report.
    pub fn sim(&self) -> &Simulation {
        &self.sim
    }

    /// Files the recording finished.
    pub fn recorded(&self) -> Vec<std::path::PathBuf> {
        self.recording
            .as_ref()
            .map(|r| r.finished().to_vec())
            .unwrap_or_default()
    }

    /// The WebSocket client count it reads, handed back (the engine reports none after).
    pub fn take_clients(&mut self) -> Box<dyn Fn() -> usize + Send> {
        self.live.release();
        std::mem::replace(&mut self.clients, Box::new(|| 0))
    }

    /// Wall-clock seconds since the engine was made.
    pub fn wall_seconds(&self) -> f64 {
        self.started.elapsed().as_secs_f64()
    }

    /// The next request, waiting for it at most `wait`.
    fn wait_for_request(&self, wait: Duration) -> Option<Envelope> {
        match self.requests.recv_timeout(wait) {
            Ok(env) => Some(env),
            Err(RecvTimeoutError::Timeout) => None,
            Err(RecvTimeoutError::Disconnected) => {
                // No HTTP side any more: wait all the same, to keep the rate.
                std::thread::sleep(wait);
                None
            }
        }
    }

    /// Steps left before `--until` or the next rotation by time, whichever is first
    /// (`u64::MAX` without either).
    fn remaining(&self) -> u64 {
        let until = self.until.map_or(u64::MAX, |u| {
            let last = (u / self.sim.dt()).round() as u64;
            last.saturating_sub(self.sim.steps())
        });
        let rotation = self
            .recording
            .as_ref()
            .map_or(u64::MAX, |r| r.steps_to_rotation(&self.sim));
        until.min(rotation.max(1))
    }

    /// Steps due now, and how long to wait if none is.
    fn due(&mut self) -> (u64, Duration) {
        if self.paused {
            let wait = if self.pending > 0 {
                Duration::ZERO
            } else {
                STATUS_EVERY
            };
            (self.pending, wait)
        } else {
            self.clock.due(self.sim.time())
        }
    }

    /// Takes up to `n` steps, for at most about [`BATCH`] of wall time.
    fn take_steps(&mut self, n: u64) -> u64 {
        let begun = Instant::now();
        let from = self.sim.steps();
        let end = from.saturating_add(n);
        // Sixteen steps at a time, so that a slow world still answers within a batch.
        while self.sim.steps() < end && begun.elapsed() < BATCH {
            let next = end.min(self.sim.steps() + 16);
            self.sim.run(
                &Until::at_step(next),
                &mut (&mut self.live, &mut self.publisher),
            );
        }
        let taken = self.sim.steps() - from;
        if self.paused {
            self.pending -= taken.min(self.pending);
        }
        taken
    }

    fn after_steps(&mut self, taken: u64) -> anyhow::Result<()> {
        // Faults that come up while stepping are scheduled ones (or the world file's).
        let fired = self.collect_events();
        self.scheduled = self.scheduled.saturating_sub(fired);
        if taken > 0
            && let Some(r) = &mut self.recording
            && r.is_due(&self.sim)
        {
            r.finish(&self.sim, "rotated")?;
            r.start(&self.ctx, &self.sim)?;
            if let Some(p) = &mut self.publisher {
                p.publish_all(&self.sim);
            }
        }
        if !self.waiting.is_empty() {
            let now = self.sim.steps();
            let (done, waiting): (Vec<_>, Vec<_>) =
                self.waiting.drain(..).partition(|(at, _)| *at <= now);
            self.waiting = waiting;
            if !done.is_empty() {
                self.refresh_status();
                for (_, reply) in done {
                    let _ = reply.send(Reply::Status(Box::new(self.status())));
                }
            }
        }
        if self.status_at.elapsed() >= STATUS_EVERY {
            self.refresh_status();
        }
        Ok(())
    }

    /// Moves the run's new events into the shared history; says how many were faults
    /// applied or skipped (what a step does to a scheduled fault).
    fn collect_events(&mut self) -> u64 {
        let events = self.sim.drain_events();
        let faults = events
            .iter()
            .filter(|e| {
                matches!(
                    e.kind,
                    EventKind::Fault { .. } | EventKind::FaultSkipped { .. }
                )
            })
            .count() as u64;
        if events.is_empty() {
            return 0;
        }
        if let Ok(mut log) = self.shared.events.lock() {
            for e in events {
                log.push(e);
            }
        }
        faults
    }

    fn status(&self) -> Status {
        self.shared
            .status
            .lock()
            .map(|s| s.clone())
            .unwrap_or_else(|e| e.into_inner().clone())
    }

    fn refresh_status(&mut self) {
        let now = Instant::now();
        let (at, time) = self.meter;
        let span = now.duration_since(at).as_secs_f64();
        if span >= 1.0 {
            self.sim_speed = (self.sim.time() - time) / span;
            self.meter = (now, self.sim.time());
        }
        let (stuck, total) = self
            .shared
            .events
            .lock()
            .map(|l| (l.stuck(), l.total()))
            .unwrap_or((0, 0));
        let mut s = Status::of(&self.sim, stuck, total);
        s.paused = self.paused;
        s.rate = self.clock.rate();
        s.sim_speed = if self.paused { 0.0 } else { self.sim_speed };
        s.clients = (self.clients)();
        s.busy_refusals = self.shared.busy.load(Ordering::Relaxed);
        s.recording = self.recording.as_ref().and_then(Recording::status);
        s.wall_seconds = self.started.elapsed().as_secs_f64();
        s.live_rates = Some(self.live.rates());
        s.live_sent = Some(self.live.counts());
        if let Ok(mut status) = self.shared.status.lock() {
            *status = s;
        }
        self.status_at = now;
    }

    fn handle(&mut self, env: Envelope) {
        self.params_dirty = true;
        let reply = match env.request {
            Request::Commands(commands) => self.apply(commands),
            Request::Pause => {
                self.paused = true;
                self.pending = 0;
                self.status_reply()
            }
            Request::Resume => {
                self.paused = false;
                self.clock.restart(self.clock.rate(), self.sim.time());
                self.status_reply()
            }
            Request::Step(n) => {
                if !self.paused {
                    Reply::Conflict(
                        "the run is not paused: pause it first (POST /pause or /antcov/pause)"
                            .into(),
                    )
                } else {
                    self.pending += n;
                    self.waiting
                        .push((self.sim.steps() + self.pending, env.reply));
                    return;
                }
            }
            Request::SetRate(rate) => {
                self.clock.restart(rate, self.sim.time());
                self.status_reply()
            }
            Request::TrailPng => match snapshot::trail_png(&self.sim) {
                Ok(png) => Reply::Png(png),
                Err(e) => Reply::Failed(format!("cannot draw the trail: {e}")),
            },
            Request::View => Reply::View(Box::new(View::of(&self.sim, &mut self.page_view))),
            Request::State => self.state(),
            Request::Reset { scenario, seed } => self.reset(scenario, seed),
            Request::GetParameters(names) => match params::named(self.parameters(), &names) {
                Ok(p) => Reply::Parameters(p),
                Err(e) => Reply::Invalid(e),
            },
            Request::SetParameters(p) => self.set_parameters(&p),
        };
        let _ = env.reply.send(reply);
    }

    fn status_reply(&mut self) -> Reply {
        self.refresh_status();
        Reply::Status(Box::new(self.status()))
    }

    fn apply(&mut self, commands: Vec<Command>) -> Reply {
        let mut applied = Vec::with_capacity(commands.len());
        let mut refused = None;
        for (index, c) in commands.into_iter().enumerate() {
            let step = self.sim.steps();
            if let Err(e) = check_numbers(&c, &self.sim).and_then(|()| self.check_schedule(&c)) {
                refused = Some((index, e));
                break;
            }
            match self.sim.apply(c.clone()) {
                Ok(a) => {
                    if a == Applied::Scheduled {
                        self.scheduled += 1;
                    }
                    applied.push(applied_json(step, &c, a));
                    if let Some(r) = &mut self.recording {
                        r.push_command(step, &c);
                    }
                    if let Command::SetController {
                        robot: None,
                        controller,
                        params,
                    } = &c
                    {
                        let p = params.as_deref().cloned();
                        self.controller = (
                            *controller,
                            p.unwrap_or_else(|| self.sim.world().spec().controller.clone()),
                        );
                    }
                    self.commands.push(step, c);
                }
                Err(e) => {
                    refused = Some((index, e.to_string()));
                    break;
                }
            }
        }
        // Clients see the commands' events now, even while paused.
        self.sim
            .show_events(&mut (&mut self.live, &mut self.publisher));
        self.collect_events();
        self.refresh_status();
        match refused {
            None => Reply::Applied(applied),
            Some((index, error)) => Reply::Refused {
                index,
                error,
                applied,
            },
        }
    }

    /// Refuses a `schedule_fault` while [`MAX_SCHEDULED`] scheduled faults wait: each is
    /// held, and looked at every step, until its trigger comes.
    fn check_schedule(&self, command: &Command) -> Result<(), String> {
        if matches!(command, Command::ScheduleFault { .. }) && self.scheduled >= MAX_SCHEDULED {
            return Err(format!(
                "{} scheduled faults are waiting for their trigger, the most a run may hold \
                 (MAX_SCHEDULED = {MAX_SCHEDULED}): inject it, or wait for some to apply",
                self.scheduled
            ));
        }
        Ok(())
    }

    fn state(&mut self) -> Reply {
        self.refresh_status();
        let scenario = match self.sim.scenario().to_json() {
            Ok(s) => serde_json::from_str::<serde_json::Value>(&s).unwrap_or_default(),
            Err(e) => return Reply::Failed(format!("cannot write the scenario: {e}")),
        };
        let commands: Vec<&(u64, Command)> = self.commands.kept().collect();
        Reply::Json(json!({
            "antcov": env!("CARGO_PKG_VERSION"),
            "scenario": scenario,
            "commands": commands,
            "commands_total": self.commands.total(),
            "commands_dropped": self.commands.dropped(),
            "commands_kept_max": COMMAND_HISTORY,
            "status": self.status(),
        }))
    }

    /// Sends the parameters that changed since last time to their subscribers.
    fn publish_parameters(&mut self) {
        self.params_dirty = false;
        let now = self.parameters();
        let changed: Vec<Parameter> = now
            .iter()
            .filter(|p| !self.params_sent.contains(p))
            .cloned()
            .collect();
        if !changed.is_empty() {
            self.live.publish_parameters(changed);
        }
        self.params_sent = now;
    }

    fn parameters(&self) -> Vec<Parameter> {
        params::all(
            &self.sim,
            self.clock.rate(),
            self.controller.0,
            &self.controller.1,
        )
    }

    /// Checks every parameter first (name, type, range); then changes the rate and
    /// applies the commands, stopping at the first the run refuses.
    fn set_parameters(&mut self, set: &[Parameter]) -> Reply {
        let changes = match params::plan(set, self.controller.0, &self.controller.1) {
            Ok(c) => c,
            Err(e) => return Reply::Invalid(e),
        };
        for change in changes {
            match change {
                Change::Rate(rate) => self.clock.restart(rate, self.sim.time()),
                Change::Command(c) => {
                    if let Reply::Refused { error, .. } = self.apply(vec![c]) {
                        return Reply::Invalid(error);
                    }
                }
            }
        }
        self.refresh_status();
        let names: Vec<String> = set.iter().map(|p| p.name.clone()).collect();
        match params::named(self.parameters(), &names) {
            Ok(p) => Reply::Parameters(p),
            Err(e) => Reply::Invalid(e),
        }
    }

    /// A new run in place of this one (see [`Request::Reset`]): the recording's file is
    /// finished and the next starts with the new run, which the live clients see at
    /// once.
    fn reset(&mut self, scenario: Option<Box<Scenario>>, seed: Option<u64>) -> Reply {
        let base = scenario.map_or_else(|| self.sim.scenario().clone(), |s| *s);
        let seed = seed.unwrap_or(base.seed());
        if let Err(e) = crate::budget::world_estimate(base.world()).check() {
            return Reply::Invalid(format!("scenario: {e:#}"));
        }
        let scenario = Scenario::new(base.world_arc().clone(), seed, base.trial());
        let options = match LogOptions::from_flags(
            &self.log_flags.topics,
            &self.log_flags.rates,
            scenario.world().spec().run.dt,
        ) {
            Ok(o) => o,
            Err(e) => return Reply::Invalid(format!("scenario: {e}")),
        };
        let mut sim = match Simulation::new(&scenario) {
            Ok(s) => s,
            Err(e) => return Reply::Invalid(format!("scenario: {e}")),
        };
        sim.set_event_cap(Some(1024));
        if let Some(r) = &self.recording
            && let Err(e) = r.check_next(&scenario)
        {
            return Reply::Invalid(format!("{e:#}"));
        }
        // The old run's last events and its file's end, then the new run.
        self.sim
            .show_events(&mut (&mut self.live, &mut self.publisher));
        self.collect_events();
        let publisher = match &self.publisher {
            Some(_) => match Publisher::new(&self.ctx, scenario.world().spec().run.dt, &options) {
                Ok(p) => Some(p),
                Err(e) => return Reply::Failed(format!("cannot publish the new run: {e}")),
            },
            None => None,
        };
        if let Some(r) = &mut self.recording {
            let next = r
                .finish(&self.sim, "reset")
                .and_then(|_| r.restart(&scenario, &options))
                .and_then(|()| r.start(&self.ctx, &sim));
            if let Err(e) = next {
                return Reply::Failed(format!("{e:#}"));
            }
        }
        let old = std::mem::replace(&mut self.sim, sim);
        self.publisher = publisher;
        use ant_sim::sim::Recorder as _;
        self.publisher.on_begin(&self.sim);
        self.live.restart(&old, &self.sim, &options);
        self.page_view = TrailView::default();
        drop(old);
        let spec = self.sim.world().spec();
        self.controller = (spec.run.controller, spec.controller.clone());
        self.commands = CommandHistory::default();
        self.scheduled = 0;
        self.pending = 0;
        let waiting = std::mem::take(&mut self.waiting);
        self.clock.restart(self.clock.rate(), self.sim.time());
        self.meter = (Instant::now(), self.sim.time());
        self.refresh_status();
        for (_, reply) in waiting {
            let _ = reply.send(Reply::Conflict(
                "the run was reset before the steps asked for were taken".into(),
            ));
        }
        Reply::Status(Box::new(self.status()))
    }

    fn close(&mut self, reason: &str) -> anyhow::Result<()> {
        self.sim
            .show_events(&mut (&mut self.live, &mut self.publisher));
        self.collect_events();
        if let Some(r) = &mut self.recording {
            r.finish(&self.sim, reason)?;
        }
        self.refresh_status();
        Ok(())
    }
}
