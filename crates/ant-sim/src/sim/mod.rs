//! The runner: one trial of robots in a world, stepped in simulated time.
//!
//! Everything that drives a physics run — the CLI, the experiments, logs, the Python
//! wheel, a server, Monte Carlo — binds to [`Simulation`]: build it from a [`Scenario`],
//! then [`step`](Simulation::step) or [`run`](Simulation::run) until a stop rule
//! ([`Until`]) says so, read [`time`](Simulation::time), [`poses`](Simulation::poses),
//! [`coverage`](Simulation::coverage), [`trail`](Simulation::trail) and
//! [`events`](Simulation::events), and change the run while it goes only through
//! [`apply`](Simulation::apply) and a [`Command`](crate::command::Command) (inject or
//! schedule a fault, add or remove a robot, set a speed factor or a controller, fill the
//! trails). Every applied command is an event with its step, so the scenario and the
//! commands in the events rebuild the run exactly.
//!
//! ```
//! use ant_sim::command::Command;
//! use ant_sim::scenario::Scenario;
//! use ant_sim::sim::{Simulation, Until};
//! use ant_sim::world::World;
//! let scenario = Scenario::new(World::bundled("arena-2x2.5").unwrap(), 1, 0);
//! let mut sim = Simulation::new(&scenario).unwrap();
//! sim.apply(Command::SetSpeedFactor { factor: 0.5 }).unwrap();
//! sim.run(&Until::time(2.0), &mut ());
//! assert_eq!(sim.steps(), 60);
//! ```
//!
//! # One step
//! Each physics step of `dt` seconds (the world's `run.dt`):
//! 1. each robot's tracks follow the last command within the robot's limits, and move
//!    it at their ground speed, which slips about the belt speed (`robot.track_slip`);
//! 2. rapier moves the bodies;
//! 3. per robot, in id order: the trail rig (unless `trail.enabled` is off) cleans,
//!    draws the swept pen stroke and max-holds its proximeters (paper IV: sampled far
//!    faster than read); a bump is latched; the body sweeps its coverage patches;
//! 4. every `0.2 s / dt` steps, a control tick (paper IV: "approximately every five times
//!    a second"): each robot casts its six IR rays — only here, because ray casts cost
//!    more than a physics step — reads and resets its proximeters, gets a command from
//!    its controller; stuck detection samples the positions;
//! 5. scheduled faults whose trigger has come are applied;
//! 6. at each whole simulated second, coverage progress is noted
//!    ([`Simulation::last_progress`]);
//! 7. the recorder sees the step's events, then the step.
//!
//! A robot sweeps its coverage patches when it has moved a patch
//! ([`SWEEP_DISTANCE`]) or turned [`SWEEP_TURN`] since its last sweep, and then visits
//! only the patches it has moved onto (`PatchGrid::for_each_entered`): a patch counts
//! when the body arrives on it. A patch centre that passes under the 41 cm body stays
//! under it for far more than a patch of travel; only patches grazed by a corner between
//! two sweeps can be missed.
//!
//! # Determinism
//! No wall clock, no hash iteration; robots are visited in id order; every random draw
//! comes from a stream of the trial seed: per robot for sensor noise, ink and track slip
//! (`Purpose::SensorNoise`, `Purpose::Ink`, `Purpose::TrackSlip`), one for fault
//! placement (`Purpose::Faults`) and one for placing robots added at run time
//! (`Purpose::Start`).

use crate::fault::{self, FaultSchedule};
use crate::geometry::{Point, Pose};
use crate::physics::{BodyId, Physics, RayFan};
use crate::robot::{RobotParams, TrackSlip, Tracks};
use crate::scenario::Scenario;
use crate::stuck::{StuckChange, StuckDetector};
use crate::trail::{Bounds, RobotPose, TrailError, TrailParams, TrailRaster, TrailRig};
use crate::world::World;
use crate::world::schema::{ControllerKind, TrailSharing};
use ant_core::CoreError;
use ant_core::controller::drive::{Chassis, DriveParams};
use ant_core::controller::{
    Baseline, Bump, CONTROL_HZ, Command, Controller, FieldReading, Pebbles, PebblesParams, Readings,
};
use ant_core::coverage::Coverage;
use ant_core::rng::{self, Purpose, Rng};

mod apply;
mod error;
mod event;
mod faults;
mod recorder;
mod replay;
mod run;
mod trial;

pub use crate::robot::RobotId;
pub use error::SimError;
pub(crate) use event::EventLog;
pub use event::{Event, EventKind};
pub use recorder::{ChannelRecorder, FractionSampler, Recorder};
pub use replay::{ReplayError, recorded_commands};
pub use run::{StopReason, Until};
pub use trial::TrialOutcome;

/// Travel, in patches, after which a robot sweeps the patches it has moved onto.
pub const SWEEP_DISTANCE: f64 = 1.0;

/// Turn (radians) after which a robot sweeps its patches again even if it has not moved:
/// a corner 0.25 m from the centre moves 2.5 cm, half a default patch.
pub const SWEEP_TURN: f64 = 0.1;

/// How many random poses are tried when placing a robot added at run time.
const PLACEMENT_ATTEMPTS: u32 = 10_000;

/// Gap kept between a robot placed at run time and walls or other robots, metres.
const PLACEMENT_CLEARANCE: f64 = 0.05;

/// The models a run uses besides the world's geometry: the robot's body and sensors, the
/// controller's parameters and the trails — the world's `[robot]`, `[controller]` and
/// `[trail]` tables.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Models {
    /// Body, tracks, IR ranging.
    pub robot: RobotParams,
    /// Controller parameters (the IR layout and the command-to-tracks mapping are read
    /// from here for every controller, including ones set at run time).
    pub controller: PebblesParams,
    /// Pen, proximeters, raster, cleaning.
    pub trail: TrailParams,
}

impl Models {
    /// The world file's `[robot]`, `[controller]` and `[trail]` tables.
    pub fn of(world: &World) -> Self {
        Self {
            robot: world.spec().robot,
            controller: world.spec().controller.clone(),
            trail: world.spec().trail.clone(),
        }
    }
}

/// What decides a robot's command at each control tick.
enum Control {
    /// A controller of the run's inputs (the world's, or one a command set).
    Own(Box<dyn Controller + Send>),
    /// An external controller's last [`Drive`](crate::command::Command::Drive) command.
    Held(Command),
    /// A controller the caller attached ([`Simulation::attach_controller`]): not an input
    /// a scenario holds, so each new answer is recorded as a `Drive` command.
    Outside {
        controller: Box<dyn Controller + Send>,
        /// Its last recorded answer.
        last: Command,
    },
}

/// What one robot is doing.
struct RobotState {
    id: RobotId,
    body: BodyId,
    control: Control,
    rig: TrailRig,
    /// Index of the raster it draws on and senses in `Simulation::rasters`.
    raster: usize,
    tracks: Tracks,
    slip: TrackSlip,
    /// The current command as track speeds, m/s.
    target: (f64, f64),
    pose: Pose,
    swept_at: Pose,
    /// The deepest contact seen since the last control tick (body frame).
    bump: Option<Point>,
    failed: bool,
    noise_std: f64,
    dropout: f64,
    noise_rng: Rng,
    /// Tie breaking of the sensor field's steering rule (drawn only with drops).
    tie_rng: Rng,
    stuck: StuckDetector,
    /// What the controller saw and said at the last tick.
    last: Option<(Readings, Command)>,
}

/// One trial: the physics world, the robots with their controllers and trail rigs, the
/// shared trail raster and the coverage bookkeeping.
pub struct Simulation {
    scenario: Scenario,
    /// The trial seed every stream derives from.
    seed: u64,
    models: Models,
    /// The six IR rays in body frame from the controller's layout, shared by every robot.
    rays: RayFan,
    physics: Physics,
    /// The trail rasters: one shared by every robot, or with private trails one per robot
    /// ever added, indexed by its id (a removed robot's trails stay).
    rasters: Vec<TrailRaster>,
    coverage: Coverage,
    robots: Vec<RobotState>,
    next_id: u32,
    dt: f64,
    steps: u64,
    control_every: u64,
    speed_factor: f64,
    faults: FaultSchedule,
    fault_rng: Rng,
    place_rng: Rng,
    events: EventLog,
    /// Events ever recorded up to the last one shown to the recorder.
    shown_events: u64,
    /// Patches awaiting a sweep after an erase fault, and the erases they belong to.
    erased: fault::ErasedPatches,
    /// Every robot sweeps all the patches under it at the next step (after a coverage
    /// completed or patches were erased), not only those it moves onto.
    full_sweep: bool,
    /// Physics steps per simulated second (rounded), for the once-a-second checks.
    per_second: u64,
    /// (completed coverages, covered fraction) at the last whole second.
    progress: (usize, f64),
    /// When `progress` last changed, seconds.
    last_progress: f64,
    /// New answers of attached controllers at this step's ticks, recorded after the step.
    answers: Vec<(RobotId, Command)>,
}

impl std::fmt::Debug for Simulation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Simulation")
            .field("world", &self.scenario.world().origin())
            .field("seed", &self.scenario.seed())
            .field("trial", &self.scenario.trial())
            .field("time", &self.time())
            .field("robots", &self.robots.len())
            .finish()
    }
}

/// A per-robot stream of `purpose`, so that adding a robot leaves the others' draws alone.
fn robot_stream(seed: u64, robot: u32, purpose: Purpose) -> Rng {
    rng::stream(rng::trial_seed(seed, u64::from(robot)), purpose)
}

/// An empty trail raster over `world`'s terrain.
fn new_raster(world: &World, trail: &TrailParams) -> Result<TrailRaster, TrailError> {
    let b = world.terrain().bounds();
    // Margin so that a pen or sensor just outside a wall segment still lands on cells.
    let m = 0.5;
    TrailRaster::from_params(
        Bounds::new(
            [(b.min.x - m) as f32, (b.min.y - m) as f32],
            [(b.max.x + m) as f32, (b.max.y + m) as f32],
        ),
        trail,
    )
}

fn robot_pose(p: Pose) -> RobotPose {
    RobotPose::new(p.x as f32, p.y as f32, p.heading as f32)
}

impl Simulation {
    /// The run `scenario` describes: its world with its models, its robots at their
    /// start poses for the trial's seed.
    pub fn new(scenario: &Scenario) -> Result<Self, SimError> {
        let world = scenario.world();
        let models = Models::of(world);
        let seed = scenario.trial_seed();
        models.robot.validate()?;
        models.controller.validate()?;
        models
            .trail
            .validate_for_body(models.robot.length as f32, models.robot.width as f32)?;
        let run = &world.spec().run;
        let dt = run.dt;
        let per_tick = 1.0 / CONTROL_HZ / dt;
        let control_every = per_tick.round();
        if !(dt.is_finite() && dt > 0.0 && (1.0..=1000.0).contains(&control_every))
            || (per_tick - control_every).abs() > 1e-6 * control_every
        {
            return Err(SimError::Dt { dt });
        }
        let physics = Physics::with_walls(std::sync::Arc::clone(world.wall_grid()), dt);
        let first = new_raster(world, &models.trail)?;
        let coverage = world.patches().coverage()?;
        let layout = models.controller.layout.to_array();
        let rays =
            RayFan::new(&layout.map(|s| (Point::new(s.x, s.y), s.direction_degrees.to_radians())));
        let mut sim = Self {
            scenario: scenario.clone(),
            seed,
            rays,
            physics,
            rasters: vec![first],
            coverage,
            robots: Vec::new(),
            next_id: 0,
            dt,
            steps: 0,
            control_every: control_every as u64,
            speed_factor: 1.0,
            faults: FaultSchedule::new(&world.spec().faults),
            fault_rng: rng::stream(seed, Purpose::Faults),
            place_rng: rng::stream(seed, Purpose::Start),
            events: EventLog::default(),
            shown_events: 0,
            erased: fault::ErasedPatches::new(world.patches().len()),
            full_sweep: false,
            per_second: (1.0 / dt).round().max(1.0) as u64,
            progress: (0, 0.0),
            last_progress: 0.0,
            answers: Vec::new(),
            models,
        };
        for pose in sim.scenario.world().start_poses(seed)? {
            sim.spawn(pose)?;
        }
        // The start poses count as swept at time 0.
        for i in 0..sim.robots.len() {
            sim.sweep(i, true);
        }
        sim.progress = (0, sim.coverage.covered_fraction());
        Ok(sim)
    }

    fn new_control(kind: ControllerKind, params: &PebblesParams) -> Result<Control, CoreError> {
        let p = params.clone();
        Ok(match kind {
            ControllerKind::Pebbles => Control::Own(Box::new(Pebbles::new(p)?)),
            ControllerKind::NoTrails => Control::Own(Box::new(Baseline::new(p)?)),
            ControllerKind::External => Control::Held(Command::default()),
        })
    }

    /// Adds a robot at `pose` with the run's controller.
    fn spawn(&mut self, pose: Pose) -> Result<RobotId, SimError> {
        let id = RobotId(self.next_id);
        let raster = match self.scenario.world().spec().run.trails {
            TrailSharing::Shared => 0,
            TrailSharing::Private => {
                // Robot 0 draws on the raster made with the run; each later one gets its own.
                if id.0 > 0 {
                    self.rasters
                        .push(new_raster(self.scenario.world(), &self.models.trail)?);
                }
                id.0 as usize
            }
        };
        self.next_id += 1;
        let body = self.physics.add_robot(&self.models.robot, pose);
        let mut rig = TrailRig::new(
            &self.models.trail,
            robot_stream(self.seed, id.0, Purpose::Ink),
        );
        if self.scenario.world().spec().run.controller == ControllerKind::NoTrails {
            // The paper's baseline moves "without laying trails" (VI-A).
            rig.lift();
        }
        let control = Self::new_control(
            self.scenario.world().spec().run.controller,
            &self.models.controller,
        )?;
        self.robots.push(RobotState {
            id,
            body,
            control,
            rig,
            raster,
            tracks: Tracks::default(),
            slip: TrackSlip::new(robot_stream(self.seed, id.0, Purpose::TrackSlip)),
            target: (0.0, 0.0),
            pose,
            swept_at: pose,
            bump: None,
            failed: false,
            noise_std: self.models.robot.ir.noise_std,
            dropout: self.models.robot.ir.dropout,
            noise_rng: robot_stream(self.seed, id.0, Purpose::SensorNoise),
            tie_rng: robot_stream(self.seed, id.0, Purpose::Ties),
            stuck: StuckDetector::new(
                self.scenario.world().spec().run.stuck_window,
                self.scenario.world().spec().run.stuck_distance,
            ),
            last: None,
        });
        Ok(id)
    }

    /// Simulated time, seconds.
    pub fn time(&self) -> f64 {
        self.steps as f64 * self.dt
    }

    /// Physics steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The physics step, seconds.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// The trial seed every random stream of the run derives from.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// What the run was built from.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The world.
    pub fn world(&self) -> &World {
        self.scenario.world()
    }

    /// The models in use.
    pub fn models(&self) -> &Models {
        &self.models
    }

    /// Every robot's id and pose, in id order.
    pub fn poses(&self) -> impl Iterator<Item = (RobotId, Pose)> + '_ {
        self.robots.iter().map(|r| (r.id, r.pose))
    }

    /// The ids of the robots in the run, in order.
    pub fn robot_ids(&self) -> impl Iterator<Item = RobotId> + '_ {
        self.robots.iter().map(|r| r.id)
    }

    /// The pose of one robot.
    pub fn pose(&self, id: RobotId) -> Option<Pose> {
        self.index(id).map(|i| self.robots[i].pose)
    }

    /// What robot `id`'s controller was given and answered at the last control tick
    /// (`None` before the first tick, or for an unknown id).
    pub fn last_tick(&self, id: RobotId) -> Option<(Readings, Command)> {
        self.index(id).and_then(|i| self.robots[i].last)
    }

    /// Whether a robot has failed (a fault stopped it for good).
    pub fn has_failed(&self, id: RobotId) -> Option<bool> {
        self.index(id).map(|i| self.robots[i].failed)
    }

    /// Whether a robot is stuck now.
    pub fn is_stuck(&self, id: RobotId) -> Option<bool> {
        self.index(id).map(|i| self.robots[i].stuck.is_stuck())
    }

    /// The coverage bookkeeping: cover times, covered fraction, visits, idleness.
    pub fn coverage(&self) -> &Coverage {
        &self.coverage
    }

    /// The shared trail raster; with private trails (`run.trails = "private"`), robot 0's.
    pub fn trail(&self) -> &TrailRaster {
        &self.rasters[0]
    }

    /// The raster robot `id` draws on and senses: the shared one, or its own with
    /// private trails; `None` for an id never used.
    pub fn trail_of(&self, id: RobotId) -> Option<&TrailRaster> {
        match self.scenario.world().spec().run.trails {
            TrailSharing::Shared => (id.0 < self.next_id).then(|| &self.rasters[0]),
            TrailSharing::Private => self.rasters.get(id.0 as usize),
        }
    }

    /// The events kept so far, in order: all of them, unless a cap
    /// ([`Self::set_event_cap`]) or [`Self::drain_events`] removed older ones.
    pub fn events(&self) -> &[Event] {
        self.events.kept()
    }

    /// How many events were removed from the front of [`Self::events`] (by the cap or by
    /// draining): event `i` of `events()` is the run's event number `events_dropped() + i`.
    pub fn events_dropped(&self) -> u64 {
        self.events.dropped()
    }

    /// Removes and returns the events kept so far, for a consumer that keeps its own
    /// history (a server, a log): memory stays flat however long the run.
    pub fn drain_events(&mut self) -> Vec<Event> {
        self.events.drain()
    }

    /// Keeps at most about `cap` recent events (between `cap` and `2 · cap`; older ones
    /// are dropped and counted); `None` keeps every event (the default).
    pub fn set_event_cap(&mut self, cap: Option<usize>) {
        self.events.set_cap(cap);
    }

    /// The stuck events kept so far (entering the stuck state), in order.
    pub fn stuck_events(&self) -> impl Iterator<Item = (f64, RobotId)> + '_ {
        self.events().iter().filter_map(|e| match e.kind {
            EventKind::Stuck { robot, .. } => Some((e.time, robot)),
            _ => None,
        })
    }

    /// When the coverage in progress last gained a patch (or one completed), seconds, to
    /// the whole simulated second at which that was noticed.
    pub fn last_progress(&self) -> f64 {
        self.last_progress
    }

    /// The speed factor applied to every robot's tracks (1 = as commanded).
    pub fn speed_factor(&self) -> f64 {
        self.speed_factor
    }

    fn index(&self, id: RobotId) -> Option<usize> {
        // Robots stay in id order, so a binary search finds them.
        self.robots.binary_search_by_key(&id, |r| r.id).ok()
    }

    /// Records `kind` at the current step.
    fn push(&mut self, kind: EventKind) {
        self.events.push(Event {
            step: self.steps,
            time: self.time(),
            kind,
        });
    }

    /// One physics step (see the module docs for what it does), through
    /// [`run`](Self::run).
    pub fn step(&mut self) {
        self.run(&Until::at_step(self.steps + 1), &mut ());
    }

    /// One physics step, shown to `recorder`: the body of [`run`](Self::run)'s loop.
    pub(crate) fn step_with<R: Recorder>(&mut self, recorder: &mut R) {
        let dt = self.dt;
        let (first_event, dropped) = (self.events.len(), self.events.dropped());
        for r in &mut self.robots {
            let k = if r.failed { 0.0 } else { self.speed_factor };
            r.tracks
                .follow(&self.models.robot, r.target.0 * k, r.target.1 * k, dt);
            r.slip.advance(&self.models.robot, dt);
            let robot = &self.models.robot;
            let (v, w) = r.slip.ground(robot, &r.tracks).body_velocity(robot);
            self.physics.set_drive(r.body, v, w);
        }
        self.physics.step();
        self.steps += 1;
        let now = self.time();
        for raster in &mut self.rasters {
            raster.set_time(now);
        }
        let full = std::mem::take(&mut self.full_sweep);
        let sweep_distance2 =
            (SWEEP_DISTANCE * self.scenario.world().patches().patch_size()).powi(2);
        for i in 0..self.robots.len() {
            let r = &mut self.robots[i];
            if let Some(p) = self.physics.pose(r.body) {
                r.pose = p;
            }
            r.rig
                .step(&mut self.rasters[r.raster], robot_pose(r.pose), dt as f32);
            if r.bump.is_none() {
                r.bump = self.physics.contact(r.body);
            }
            let (dx, dy) = (r.pose.x - r.swept_at.x, r.pose.y - r.swept_at.y);
            let moved = dx * dx + dy * dy >= sweep_distance2
                || angle_between(r.pose.heading, r.swept_at.heading) >= SWEEP_TURN;
            if full || moved {
                self.sweep(i, full);
            }
        }
        if self.steps.is_multiple_of(self.control_every) {
            self.control_tick();
        }
        if self.faults.has_pending() {
            self.fire_due_faults();
        }
        if self.steps.is_multiple_of(self.per_second) {
            let now = (self.coverage.completed(), self.coverage.covered_fraction());
            if now != self.progress {
                self.progress = now;
                self.last_progress = self.time();
            }
        }
        if !self.answers.is_empty() {
            // Events a cap dropped during the step shift where this step's begin.
            let shift = (self.events.dropped() - dropped) as usize;
            self.record_answers(first_event.saturating_sub(shift));
        }
        self.show_events(recorder);
        recorder.on_step(self);
    }

    /// Shows `recorder` the events it has not seen: those of commands applied since the
    /// last step, which the next step would show first anyway. A server calls it after
    /// applying commands so its clients see them at once, even while paused.
    pub fn show_events<R: Recorder>(&mut self, recorder: &mut R) {
        let total = self.events.dropped() + self.events.len() as u64;
        // Events a tiny cap dropped before any recorder saw them are skipped.
        self.shown_events = self.shown_events.max(self.events.dropped());
        while self.shown_events < total {
            let i = (self.shown_events - self.events.dropped()) as usize;
            self.shown_events += 1;
            if let Some(e) = self.events.get(i).cloned() {
                recorder.on_event(self, &e);
            }
        }
    }

    /// Sweeps robot `i`'s coverage patches at its pose: all patches under it when `full`,
    /// else only those it has moved onto since its last sweep.
    fn sweep(&mut self, i: usize, full: bool) {
        let now = self.time();
        let r = &mut self.robots[i];
        let previous = std::mem::replace(&mut r.swept_at, r.pose);
        let (hl, hw) = (
            0.5 * self.models.robot.length,
            0.5 * self.models.robot.width,
        );
        let before = self.coverage.completed();
        let erased = &mut self.erased;
        let coverage = &mut self.coverage;
        let visit = |p| {
            coverage.visit(p, now);
            erased.visit(p);
        };
        let patches = self.scenario.world().patches();
        if full {
            patches.for_each_under(&r.pose, hl, hw, visit);
        } else {
            patches.for_each_entered(&previous, &r.pose, hl, hw, visit);
        }
        let after = self.coverage.completed();
        if after > before {
            // The patches under every body when a coverage completes count for the next
            // one once swept again: at the next step (see `PatchGrid::sweep_entered`).
            self.full_sweep = true;
        }
        for index in before + 1..=after {
            let cover_time = self.coverage.cover_times()[index - 1];
            self.push(EventKind::CoverageCompleted { index, cover_time });
        }
        while let Some(erased_at) = self.erased.take_recovered() {
            self.push(EventKind::ErasedRecovered { erased_at });
        }
    }

    /// The 5 Hz tick: sensors, controllers, stuck detection.
    fn control_tick(&mut self) {
        let now = self.time();
        let ir = self.models.robot.ir;
        let drive: DriveParams = self.models.controller.drive;
        let chassis = self.models.robot.chassis();
        // Drops read no proximeters, so nothing is thinned.
        let miss = self
            .models
            .trail
            .proximeters()
            .map_or(0.0, |p| f64::from(p.miss));
        for r in &mut self.robots {
            let bump = r.bump.take();
            let (left, right) = r.rig.read(&self.rasters[r.raster]);
            let field = r.rig.read_field(&self.rasters[r.raster]);
            if r.failed {
                continue;
            }
            let mut dist = [None; 6];
            self.physics
                .cast_fan(r.body, &self.rays, ir.max_range, &mut dist);
            for d in &mut dist {
                if let Some(x) = *d {
                    *d = if r.dropout > 0.0 && rng::unit(&mut r.noise_rng) < r.dropout {
                        None
                    } else {
                        let noisy = x + r.noise_std * rng::normal(&mut r.noise_rng);
                        Some(noisy.clamp(ir.min_range, ir.max_range))
                    };
                }
            }
            // Misses first, then the dropout fault, each drawing only when switched on.
            let counts = thin_arrays((left, right), miss, &mut r.noise_rng);
            let (left, right) = thin_arrays(counts, r.dropout, &mut r.noise_rng);
            let readings = Readings {
                ir: dist,
                left_trail: left,
                right_trail: right,
                bump: bump.map(|p| Bump::At(p.y.atan2(p.x))),
                field: field.map(|markings| FieldReading {
                    markings,
                    tie: (rng::bits(&mut r.tie_rng) >> 32) as u32,
                }),
            };
            let cmd = match &mut r.control {
                Control::Own(c) => c.tick(&readings),
                Control::Held(c) => *c,
                Control::Outside { controller, last } => {
                    let c = sanitize(controller.tick(&readings));
                    if c != *last {
                        *last = c;
                        self.answers.push((r.id, c));
                    }
                    c
                }
            };
            r.last = Some((readings, cmd));
            r.drive(cmd, &drive, &chassis);
            if let Some(change) = r.stuck.sample(Point::new(r.pose.x, r.pose.y), now) {
                self.events.push(Event {
                    step: self.steps,
                    time: now,
                    kind: match change {
                        StuckChange::Became => EventKind::Stuck {
                            robot: r.id,
                            at: [r.pose.x, r.pose.y],
                        },
                        StuckChange::Cleared => EventKind::Unstuck { robot: r.id },
                    },
                });
            }
        }
    }

    /// Sweeps the patches under robot `id`, just spawned at `pose`, and records its
    /// arrival.
    fn robot_added(&mut self, id: RobotId, pose: Pose) {
        let i = self.robots.len() - 1;
        self.sweep(i, true);
        let at = crate::world::schema::RobotStart {
            x: pose.x,
            y: pose.y,
            heading: pose.heading.to_degrees(),
        };
        self.push(EventKind::RobotAdded { robot: id, at });
    }

    /// Removes a robot (checked to be in the run) and records it; its trails stay.
    fn remove_robot(&mut self, id: RobotId) {
        if let Some(i) = self.index(id) {
            let mut r = self.robots.remove(i);
            r.rig.flush(&mut self.rasters[r.raster]);
            self.physics.remove_robot(r.body);
            self.push(EventKind::RobotRemoved { robot: id });
        }
    }

    /// Gives robot `id` (or every robot) a `kind` controller with `params`; the pen is
    /// lifted for the no-trails baseline and lowered for the others.
    fn set_controllers(
        &mut self,
        id: Option<RobotId>,
        kind: ControllerKind,
        params: &PebblesParams,
    ) -> Result<(), CoreError> {
        for r in &mut self.robots {
            if id.is_none_or(|id| r.id == id) {
                r.control = Self::new_control(kind, params)?;
                if kind == ControllerKind::NoTrails {
                    r.rig.lift();
                } else {
                    r.rig.lower();
                }
            }
        }
        Ok(())
    }

    /// Gives robot `id` a controller written by the caller (a test, a user's own rule, a
    /// Python policy) from its next control tick. It is recorded as the command that
    /// makes the robot's controller [`External`](ControllerKind::External), and each new
    /// answer of the controller as a [`Drive`](crate::command::Command::Drive) command at
    /// its step, so the scenario and the recorded commands still rebuild the run.
    pub fn attach_controller(
        &mut self,
        id: RobotId,
        controller: Box<dyn Controller + Send>,
    ) -> Result<(), crate::command::CommandError> {
        self.apply(crate::command::Command::SetController {
            robot: Some(id.0),
            controller: ControllerKind::External,
            params: None,
        })?;
        if let Some(i) = self.index(id) {
            self.robots[i].control = Control::Outside {
                controller,
                last: Command::default(),
            };
        }
        Ok(())
    }

    /// Drives robot `id` (checked to be in the run) with `command` from the next physics
    /// step, as if its controller had just returned it.
    fn drive(&mut self, id: RobotId, command: Command) {
        let (drive, chassis) = (self.models.controller.drive, self.models.robot.chassis());
        if let Some(i) = self.index(id) {
            let r = &mut self.robots[i];
            let cmd = sanitize(command);
            match &mut r.control {
                Control::Own(_) => {}
                Control::Held(c) => *c = cmd,
                Control::Outside { last, .. } => *last = cmd,
            }
            r.drive(cmd, &drive, &chassis);
        }
    }

    /// Holds `command` for robot `id`'s next control tick (an external controller's
    /// answer there); a robot under its own controller ignores it.
    fn hold(&mut self, id: RobotId, command: Command) {
        if let Some(i) = self.index(id) {
            let cmd = sanitize(command);
            match &mut self.robots[i].control {
                Control::Own(_) => {}
                Control::Held(c) => *c = cmd,
                Control::Outside { last, .. } => *last = cmd,
            }
        }
    }

    /// Records the answers attached controllers gave at this step's ticks as `Drive`
    /// commands held for the tick, at the step before, ahead of this step's events
    /// (`first` is where they begin): where and in what order a replay applies them.
    fn record_answers(&mut self, first: usize) {
        let (step, time) = (self.steps - 1, (self.steps - 1) as f64 * self.dt);
        for k in 0..self.answers.len() {
            let (id, c) = self.answers[k];
            let event = Event {
                step,
                time,
                kind: EventKind::Command {
                    command: crate::command::Command::Drive {
                        robot: id.0,
                        heading: c.heading,
                        speed: c.speed,
                        reverse: c.reverse,
                        at_tick: true,
                    },
                },
            };
            self.events.insert(first + k, event);
        }
        self.answers.clear();
    }

    /// Whether a body of the robot's footprint grown by `clearance` fits at `pose`: centre
    /// in free space, clear of every wall and of every robot but `skip`, and in a patch the
    /// body can reach from the start poses.
    fn is_free(&self, pose: Pose, clearance: f64, skip: Option<RobotId>) -> bool {
        let (hl, hw) = (
            0.5 * self.models.robot.length,
            0.5 * self.models.robot.width,
        );
        let terrain = self.scenario.world().terrain();
        let patches = self.scenario.world().patches();
        let centre = Point::new(pose.x, pose.y);
        let finite = pose.x.is_finite() && pose.y.is_finite() && pose.heading.is_finite();
        if !finite
            || !terrain.is_free(centre)
            || terrain
                .body_hits(pose, hl + clearance, hw + clearance)
                .is_some()
            || patches
                .index(centre)
                .is_none_or(|p| patches.reach()[p] == 0)
        {
            return false;
        }
        match skip.and_then(|id| self.index(id)) {
            Some(i) => !self.physics.overlaps(self.robots[i].body, pose, clearance),
            None => !self
                .physics
                .shape_overlaps(&self.models.robot, pose, clearance),
        }
    }

    fn random_free_pose(&mut self) -> Result<Pose, SimError> {
        let cells = self.scenario.world().patches().reachable_cells();
        if cells.is_empty() {
            return Err(SimError::NoFreePose);
        }
        for _ in 0..PLACEMENT_ATTEMPTS {
            let p = cells[rng::below(&mut self.place_rng, cells.len() as u32) as usize] as usize;
            let c = self.scenario.world().patches().centre(p);
            let heading =
                std::f64::consts::TAU * rng::unit(&mut self.place_rng) - std::f64::consts::PI;
            let pose = Pose::new(c.x, c.y, heading);
            if self.is_free(pose, PLACEMENT_CLEARANCE, None) {
                return Ok(pose);
            }
        }
        Err(SimError::NoFreePose)
    }
}

impl RobotState {
    /// Follows `command` from the next step: its track speeds become the target, and it is
    /// the command of the last tick.
    fn drive(&mut self, command: Command, drive: &DriveParams, chassis: &Chassis) {
        let cmd = sanitize(command);
        if let Some((_, c)) = &mut self.last {
            *c = cmd;
        }
        let t = drive.track_speeds(&cmd, chassis);
        self.target = (t.left, t.right);
    }
}

/// A user controller's command with non-finite parts replaced, so the physics never sees
/// a NaN.
fn sanitize(c: Command) -> Command {
    Command {
        heading: if c.heading.is_finite() {
            c.heading
        } else {
            0.0
        },
        speed: if c.speed.is_finite() { c.speed } else { 0.0 },
        reverse: c.reverse,
    }
}

/// Each of `count` sensing proximeters lost with probability `p`.
fn thin(count: u8, p: f64, rng: &mut Rng) -> u8 {
    (0..count).filter(|_| rng::unit(rng) >= p).count() as u8
}

/// Both arrays' counts [`thin`]ned with probability `p`; with `p` zero nothing is drawn,
/// so switching a loss off leaves every other random draw where it was.
fn thin_arrays((left, right): (u8, u8), p: f64, rng: &mut Rng) -> (u8, u8) {
    if p > 0.0 {
        (thin(left, p, rng), thin(right, p, rng))
    } else {
        (left, right)
    }
}

/// The absolute difference of two headings, in `[0, π]`.
fn angle_between(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(std::f64::consts::TAU);
    d.min(std::f64::consts::TAU - d)
}

#[cfg(test)]
mod tests;
