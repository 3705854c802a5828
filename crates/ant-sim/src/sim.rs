//! The runner: one trial of robots in a world, stepped in simulated time.
//!
//! Everything that drives a physics run — the CLI, MCAP logs, the Python wheel, the live
//! server, Monte Carlo — binds to [`Simulation`]: build it from a [`World`] and a seed,
//! then [`step`](Simulation::step) or [`run_until`](Simulation::run_until), read
//! [`time`](Simulation::time), [`poses`](Simulation::poses),
//! [`coverage`](Simulation::coverage), [`trail`](Simulation::trail) and
//! [`events`](Simulation::events), and change the run while it goes (inject a fault, add
//! or remove a robot, set a speed factor, swap a controller).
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
//! 6. the recorder sees the step.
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
use crate::physics::{BodyId, Physics};
use crate::robot::{RobotParams, TrackSlip, Tracks};
use crate::stuck::{StuckChange, StuckDetector};
use crate::trail::{Bounds, RobotPose, TrailError, TrailParams, TrailRaster, TrailRig};
use crate::world::World;
use crate::world::schema::{ControllerKind, FaultSpec, TrailSharing};
use ant_core::CoreError;
use ant_core::controller::drive::DriveParams;
use ant_core::controller::{
    Baseline, Bump, CONTROL_HZ, Command, Controller, Pebbles, PebblesParams, Readings,
};
use ant_core::coverage::Coverage;
use ant_core::rng::{self, Purpose, Rng};
use thiserror::Error;

/// Travel, in patches, after which a robot sweeps the patches it has moved onto.
pub const SWEEP_DISTANCE: f64 = 1.0;

/// Turn (radians) after which a robot sweeps its patches again even if it has not moved:
/// a corner 0.25 m from the centre moves 2.5 cm, half a default patch.
pub const SWEEP_TURN: f64 = 0.1;

/// How many random poses are tried when placing a robot added at run time.
const PLACEMENT_ATTEMPTS: u32 = 10_000;

/// Gap kept between a robot placed at run time and walls or other robots, metres.
const PLACEMENT_CLEARANCE: f64 = 0.05;

/// Everything that can go wrong setting up or changing a run.
#[derive(Debug, Error)]
pub enum SimError {
    /// A parameter of the robot, the controller or the run is out of range.
    #[error(transparent)]
    Params(#[from] CoreError),
    /// The trail parameters are out of range or the raster would be too large.
    #[error(transparent)]
    Trail(#[from] TrailError),
    /// The world could not place its robots.
    #[error(transparent)]
    World(#[from] crate::world::WorldError),
    /// The physics step does not divide the control period.
    #[error(
        "run.dt = {dt} does not divide the 0.2 s control period: expected 0.2 / n for a whole n from 1 to 1000 (e.g. 1/60, 0.05, 0.1)"
    )]
    Dt {
        /// The rejected step, seconds.
        dt: f64,
    },
    /// No robot has this id (never existed or was removed).
    #[error("no robot {0}: expected the id of a robot in the run")]
    UnknownRobot(u32),
    /// No free pose was found for a new robot.
    #[error(
        "no free pose for a new robot after {PLACEMENT_ATTEMPTS} attempts: the terrain is full"
    )]
    NoFreePose,
}

/// A robot's id in a run: its index in start order, then in order of addition. Ids of
/// removed robots are not reused.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize)]
pub struct RobotId(pub u32);

/// The models a run uses besides the world's geometry: the robot's body and sensors, the
/// controller's parameters and the trails.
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
    pub fn from_world(world: &World) -> Self {
        Self {
            robot: world.spec().robot,
            controller: world.spec().controller.clone(),
            trail: world.spec().trail.clone(),
        }
    }
}

/// Something that happened in a run, with its simulated time.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Event {
    /// Coverage `index` (1-based) completed.
    CoverageCompleted {
        /// When, seconds.
        time: f64,
        /// Which coverage, 1-based.
        index: usize,
    },
    /// A fault was applied.
    Fault {
        /// When, seconds.
        time: f64,
        /// The fault as scheduled or injected.
        fault: FaultSpec,
        /// What it did, in words (`robot 0 moved 2.00 m to (1.20, 0.80)`).
        detail: String,
    },
    /// A fault could not be applied (no free pose for a kidnap, nothing covered to erase).
    FaultSkipped {
        /// When, seconds.
        time: f64,
        /// The fault.
        fault: FaultSpec,
        /// Why.
        reason: String,
    },
    /// Every patch under the rectangles of an erase fault has been swept again.
    ErasedRecovered {
        /// When, seconds.
        time: f64,
        /// When the patches were erased, seconds.
        erased_at: f64,
    },
    /// A robot's net displacement over the stuck window fell below the stuck distance.
    Stuck {
        /// When it was noticed, seconds (the window ended).
        time: f64,
        /// Which robot.
        robot: RobotId,
    },
    /// A stuck robot moved far enough again.
    Unstuck {
        /// When, seconds.
        time: f64,
        /// Which robot.
        robot: RobotId,
    },
    /// A robot joined the run.
    RobotAdded {
        /// When, seconds.
        time: f64,
        /// Its id.
        robot: RobotId,
        /// Where.
        pose: Pose,
    },
    /// A robot left the run.
    RobotRemoved {
        /// When, seconds.
        time: f64,
        /// Its id.
        robot: RobotId,
    },
}

impl Event {
    /// When it happened, simulated seconds.
    pub fn time(&self) -> f64 {
        match self {
            Event::CoverageCompleted { time, .. }
            | Event::Fault { time, .. }
            | Event::FaultSkipped { time, .. }
            | Event::ErasedRecovered { time, .. }
            | Event::Stuck { time, .. }
            | Event::Unstuck { time, .. }
            | Event::RobotAdded { time, .. }
            | Event::RobotRemoved { time, .. } => *time,
        }
    }
}

/// Watches a run: called after every step and for every event. `()` records nothing and
/// costs nothing (the calls are inlined away).
pub trait Recorder {
    /// After each physics step.
    fn on_step(&mut self, _sim: &Simulation) {}
    /// When an event happens (also appended to [`Simulation::events`]).
    fn on_event(&mut self, _sim: &Simulation, _event: &Event) {}
}

impl Recorder for () {}

/// When [`Simulation::run_until`] stops.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stop {
    /// Simulated time at which the run stops in any case, seconds: runs never hang.
    pub max_time: f64,
    /// Stop once this many coverages have completed.
    pub coverages: Option<usize>,
}

impl Stop {
    /// The world file's `run.duration` and `run.coverages`.
    pub fn from_world(world: &World) -> Self {
        let run = &world.spec().run;
        Self {
            max_time: run.duration,
            coverages: run.coverages.map(|c| c as usize),
        }
    }
}

/// Why [`Simulation::run_until`] stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// The requested number of coverages completed.
    Coverages,
    /// The time cap was reached first.
    TimeCap,
}

/// What one robot is doing.
struct RobotState {
    id: RobotId,
    body: BodyId,
    controller: Box<dyn Controller + Send>,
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
    stuck: StuckDetector,
    /// What the controller saw and said at the last tick.
    last: Option<(Readings, Command)>,
}

/// One trial: the physics world, the robots with their controllers and trail rigs, the
/// shared trail raster and the coverage bookkeeping.
pub struct Simulation {
    world: World,
    seed: u64,
    models: Models,
    /// The six IR rays in body frame (origin, direction in radians) from the controller's
    /// layout, shared by every robot.
    rays: [(Point, f64); 6],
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
    events: Vec<Event>,
    /// Events of the current step not yet shown to the recorder.
    fresh_events: usize,
    /// Patches awaiting a sweep after an erase fault, and the erases they belong to.
    pub(crate) erased: fault::ErasedPatches,
    /// Every robot sweeps all the patches under it at the next step (after a coverage
    /// completed or patches were erased), not only those it moves onto.
    pub(crate) full_sweep: bool,
}

impl std::fmt::Debug for Simulation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Simulation")
            .field("world", &self.world.origin())
            .field("seed", &self.seed)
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
    /// A run of `world` with the world file's models, its robots at their start poses
    /// for `seed`.
    pub fn new(world: &World, seed: u64) -> Result<Self, SimError> {
        Self::with_models(world, seed, Models::from_world(world))
    }

    /// A run of `world` with the given models.
    pub fn with_models(world: &World, seed: u64, models: Models) -> Result<Self, SimError> {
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
        let walls = world.terrain().walls();
        let physics = Physics::new(walls, dt);
        let first = new_raster(world, &models.trail)?;
        let coverage = world.patches().coverage()?;
        let layout = models.controller.layout.to_array();
        let rays = layout.map(|s| (Point::new(s.x, s.y), s.direction_degrees.to_radians()));
        let mut sim = Self {
            world: world.clone(),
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
            events: Vec::new(),
            fresh_events: 0,
            erased: fault::ErasedPatches::new(world.patches().len()),
            full_sweep: false,
            models,
        };
        for pose in world.start_poses(seed)? {
            sim.spawn(pose)?;
        }
        // The start poses count as swept at time 0.
        for i in 0..sim.robots.len() {
            sim.sweep(i, true);
        }
        Ok(sim)
    }

    fn new_controller(&self) -> Result<Box<dyn Controller + Send>, CoreError> {
        let p = self.models.controller.clone();
        Ok(match self.world.spec().run.controller {
            ControllerKind::Pebbles => Box::new(Pebbles::new(p)?),
            ControllerKind::NoTrails => Box::new(Baseline::new(p)?),
        })
    }

    /// Adds a robot at `pose` (validated parameters, so the controller cannot fail).
    fn spawn(&mut self, pose: Pose) -> Result<RobotId, SimError> {
        let id = RobotId(self.next_id);
        let raster = match self.world.spec().run.trails {
            TrailSharing::Shared => 0,
            TrailSharing::Private => {
                // Robot 0 draws on the raster made with the run; each later one gets its own.
                if id.0 > 0 {
                    self.rasters
                        .push(new_raster(&self.world, &self.models.trail)?);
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
        if self.world.spec().run.controller == ControllerKind::NoTrails {
            // The paper's baseline moves "without laying trails" (VI-A).
            rig.pen.lift();
        }
        let controller = self.new_controller().unwrap_or_else(|_| Box::new(Stopped));
        self.robots.push(RobotState {
            id,
            body,
            controller,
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
            stuck: StuckDetector::new(
                self.world.spec().run.stuck_window,
                self.world.spec().run.stuck_distance,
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

    /// The trial seed.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// The world.
    pub fn world(&self) -> &World {
        &self.world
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
        match self.world.spec().run.trails {
            TrailSharing::Shared => (id.0 < self.next_id).then(|| &self.rasters[0]),
            TrailSharing::Private => self.rasters.get(id.0 as usize),
        }
    }

    /// Sets every trail cell of every raster to `darkness` (clamped to `[0, 1]`) through
    /// the raster's own writer ([`TrailRaster::fill`], which keeps its occupancy map):
    /// `fill_trails(1.0)` saturates the terrain, as the paper did to measure the cover
    /// time of a random walk (section VII). Call it before stepping to start from a
    /// pre-filled terrain; a private raster made later for an added robot starts white.
    pub fn fill_trails(&mut self, darkness: f32) {
        for raster in &mut self.rasters {
            raster.fill(darkness);
        }
    }

    /// Everything that happened so far, in order.
    pub fn events(&self) -> &[Event] {
        &self.events
    }

    /// The stuck events so far (entering the stuck state), in order.
    pub fn stuck_events(&self) -> impl Iterator<Item = (f64, RobotId)> + '_ {
        self.events.iter().filter_map(|e| match e {
            Event::Stuck { time, robot } => Some((*time, *robot)),
            _ => None,
        })
    }

    /// The speed factor applied to every robot's tracks (1 = as commanded).
    pub fn speed_factor(&self) -> f64 {
        self.speed_factor
    }

    fn index(&self, id: RobotId) -> Option<usize> {
        // Robots stay in id order, so a binary search finds them.
        self.robots.binary_search_by_key(&id, |r| r.id).ok()
    }

    fn index_of(&self, id: RobotId) -> Result<usize, SimError> {
        self.index(id).ok_or(SimError::UnknownRobot(id.0))
    }

    pub(crate) fn push_event(&mut self, e: Event) {
        self.events.push(e);
    }

    /// One physics step (see the module docs for what it does).
    pub fn step(&mut self) {
        self.step_with(&mut ());
    }

    /// One physics step, shown to `recorder`.
    pub fn step_with<R: Recorder>(&mut self, recorder: &mut R) {
        let dt = self.dt;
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
        let sweep_distance2 = (SWEEP_DISTANCE * self.world.patches().patch_size()).powi(2);
        for i in 0..self.robots.len() {
            let r = &mut self.robots[i];
            if let Some(p) = self.physics.pose(r.body) {
                r.pose = p;
            }
            if self.models.trail.enabled {
                r.rig
                    .step(&mut self.rasters[r.raster], robot_pose(r.pose), dt as f32);
            }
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
            fault::fire_due(self);
        }
        while self.fresh_events < self.events.len() {
            let e = self.events[self.fresh_events].clone();
            self.fresh_events += 1;
            recorder.on_event(self, &e);
        }
        recorder.on_step(self);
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
        let patches = self.world.patches();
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
            self.events
                .push(Event::CoverageCompleted { time: now, index });
        }
        while let Some(erased_at) = self.erased.take_recovered() {
            self.events.push(Event::ErasedRecovered {
                time: now,
                erased_at,
            });
        }
    }

    /// The 5 Hz tick: sensors, controllers, stuck detection.
    fn control_tick(&mut self) {
        let now = self.time();
        let ir = self.models.robot.ir;
        let drive: DriveParams = self.models.controller.drive;
        let chassis = self.models.robot.chassis();
        let miss = f64::from(self.models.trail.proximeters.miss);
        for r in &mut self.robots {
            let bump = r.bump.take();
            let (left, right) = r.rig.read(&self.rasters[r.raster]);
            if r.failed {
                continue;
            }
            let mut dist = [None; 6];
            self.physics
                .cast_rays(r.body, &self.rays, ir.max_range, &mut dist);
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
            };
            let cmd = sanitize(r.controller.tick(&readings));
            r.last = Some((readings, cmd));
            let t = drive.track_speeds(&cmd, &chassis);
            r.target = (t.left, t.right);
            if let Some(change) = r.stuck.sample(Point::new(r.pose.x, r.pose.y), now) {
                self.events.push(match change {
                    StuckChange::Became => Event::Stuck {
                        time: now,
                        robot: r.id,
                    },
                    StuckChange::Cleared => Event::Unstuck {
                        time: now,
                        robot: r.id,
                    },
                });
            }
        }
    }

    /// Steps until `stop` says so; `recorder` sees every step and event.
    pub fn run_until<R: Recorder>(&mut self, stop: Stop, recorder: &mut R) -> StopReason {
        // Compare step counts, not accumulated floats, so the cap is exact.
        let max_steps = (stop.max_time / self.dt).round().max(0.0) as u64;
        loop {
            if stop
                .coverages
                .is_some_and(|n| self.coverage.completed() >= n)
            {
                return StopReason::Coverages;
            }
            if self.steps >= max_steps {
                return StopReason::TimeCap;
            }
            self.step_with(recorder);
        }
    }

    /// Applies `fault` now (as if scheduled for this moment); the outcome is an event.
    pub fn inject(&mut self, fault: &FaultSpec) -> Result<(), SimError> {
        fault::check_robot(self, fault)?;
        fault::apply(self, fault);
        Ok(())
    }

    /// Adds a robot at `pose`, or at a random free pose among the reachable ones when
    /// `None`. Fails if `pose` overlaps a wall or robot, or no free pose is found.
    pub fn add_robot(&mut self, pose: Option<Pose>) -> Result<RobotId, SimError> {
        let pose = match pose {
            Some(p) => {
                if !self.is_free(p, 0.0, None) {
                    return Err(SimError::NoFreePose);
                }
                p
            }
            None => self.random_free_pose()?,
        };
        let id = self.spawn(pose)?;
        let i = self.robots.len() - 1;
        self.sweep(i, true);
        self.events.push(Event::RobotAdded {
            time: self.time(),
            robot: id,
            pose,
        });
        Ok(id)
    }

    /// Removes a robot from the run; its trails stay.
    pub fn remove_robot(&mut self, id: RobotId) -> Result<(), SimError> {
        let i = self.index_of(id)?;
        let mut r = self.robots.remove(i);
        r.rig.flush(&mut self.rasters[r.raster]);
        self.physics.remove_robot(r.body);
        self.events.push(Event::RobotRemoved {
            time: self.time(),
            robot: id,
        });
        Ok(())
    }

    /// Scales every robot's track speeds by `factor` (0..=10; 1 = as commanded): slower
    /// or faster robots without touching their controllers.
    pub fn set_speed_factor(&mut self, factor: f64) -> Result<(), SimError> {
        if !(factor.is_finite() && (0.0..=10.0).contains(&factor)) {
            return Err(CoreError::OutOfRange {
                name: "speed_factor",
                value: factor.to_string(),
                range: "0..=10",
            }
            .into());
        }
        self.speed_factor = factor;
        Ok(())
    }

    /// Replaces one robot's controller (from its next control tick); the IR layout and
    /// the command-to-tracks mapping stay those of [`Models::controller`].
    pub fn set_controller(
        &mut self,
        id: RobotId,
        controller: Box<dyn Controller + Send>,
    ) -> Result<(), SimError> {
        let i = self.index_of(id)?;
        self.robots[i].controller = controller;
        Ok(())
    }

    /// Whether a body of the robot's footprint grown by `clearance` fits at `pose`: centre
    /// in free space, clear of every wall and of every robot but `skip`, and in a patch the
    /// body can reach from the start poses.
    pub(crate) fn is_free(&self, pose: Pose, clearance: f64, skip: Option<RobotId>) -> bool {
        let (hl, hw) = (
            0.5 * self.models.robot.length,
            0.5 * self.models.robot.width,
        );
        let terrain = self.world.terrain();
        let patches = self.world.patches();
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
        let cells = self.world.patches().reachable_cells();
        if cells.is_empty() {
            return Err(SimError::NoFreePose);
        }
        for _ in 0..PLACEMENT_ATTEMPTS {
            let p = cells[rng::below(&mut self.place_rng, cells.len() as u32) as usize] as usize;
            let c = self.world.patches().centre(p);
            let heading =
                std::f64::consts::TAU * rng::unit(&mut self.place_rng) - std::f64::consts::PI;
            let pose = Pose::new(c.x, c.y, heading);
            if self.is_free(pose, PLACEMENT_CLEARANCE, None) {
                return Ok(pose);
            }
        }
        Err(SimError::NoFreePose)
    }

    // --- hooks for fault.rs ---

    pub(crate) fn fault_rng(&mut self) -> &mut Rng {
        &mut self.fault_rng
    }

    pub(crate) fn faults_mut(&mut self) -> &mut FaultSchedule {
        &mut self.faults
    }

    pub(crate) fn robot_slots(&self) -> usize {
        self.robots.len()
    }

    pub(crate) fn robot_id_at(&self, i: usize) -> RobotId {
        self.robots[i].id
    }

    pub(crate) fn robot_index(&self, id: RobotId) -> Option<usize> {
        self.index(id)
    }

    /// Moves robot `i` to `pose` without telling its controller (a kidnap).
    pub(crate) fn teleport(&mut self, i: usize, pose: Pose) {
        let r = &mut self.robots[i];
        self.physics.set_pose(r.body, pose);
        r.pose = pose;
        r.tracks = Tracks::default();
        r.bump = None;
        // The stroke up to where it was lifted is drawn; nothing sweeps the jump.
        r.rig.flush(&mut self.rasters[r.raster]);
        r.rig.reset_path();
        r.stuck.reset();
        self.sweep(i, true);
    }

    pub(crate) fn fail_robot(&mut self, i: usize) {
        let r = &mut self.robots[i];
        r.failed = true;
        r.target = (0.0, 0.0);
        // A failed robot stands still by design: it is failed, not stuck.
        r.stuck.reset();
    }

    pub(crate) fn set_ink(&mut self, i: usize, ink: f64) {
        self.robots[i].rig.pen.set_ink_level(ink as f32);
    }

    pub(crate) fn set_sensor_noise(&mut self, i: usize, sigma: f64, dropout: f64) {
        let base = self.models.robot.ir;
        let r = &mut self.robots[i];
        r.noise_std = base.noise_std.hypot(sigma);
        r.dropout = 1.0 - (1.0 - base.dropout) * (1.0 - dropout);
    }

    /// Marks the coverable patches under a sheet centred at `sheet` as erased by `group`.
    pub(crate) fn mark_erased(&mut self, sheet: &Pose, half_w: f64, half_h: f64, group: u32) {
        let coverable = self.coverage.coverable();
        let erased = &mut self.erased;
        self.world
            .patches()
            .for_each_under(sheet, half_w, half_h, |p| {
                if coverable[p] {
                    erased.mark(p, group);
                }
            });
    }

    /// Every trail raster: faults that act on the floor (erasing) act on all of them.
    pub(crate) fn rasters_mut(&mut self) -> &mut [TrailRaster] {
        &mut self.rasters
    }
}

/// A controller that never moves: stands in if a controller cannot be built, which
/// validated parameters rule out.
struct Stopped;

impl Controller for Stopped {
    fn tick(&mut self, _readings: &Readings) -> Command {
        Command::default()
    }
    fn reset(&mut self) {}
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
mod tests {
    use super::*;
    use crate::world::schema::{RobotStart, TriggerSpec};
    use std::f64::consts::FRAC_PI_2;

    /// A bundled world with a 0.1 s physics step (tests run unoptimised) and its robots
    /// replaced by `starts` (x, y, heading in degrees) when given.
    fn world(name: &str, starts: Option<&[(f64, f64, f64)]>) -> World {
        let mut spec = World::bundled(name).unwrap().spec().clone();
        spec.run.dt = 0.1;
        if let Some(st) = starts {
            spec.robots = st
                .iter()
                .map(|&(x, y, heading)| RobotStart { x, y, heading })
                .collect();
            spec.random_robots = None;
        }
        World::from_spec(spec, "test").unwrap()
    }

    /// Models without noise: exact IR ranges and tracks that do not slip.
    fn quiet() -> Models {
        let mut m = Models::default();
        m.robot.ir.noise_std = 0.0;
        m.robot.track_slip = 0.0;
        m.trail.proximeters.miss = 0.0;
        m
    }

    /// Always the same command.
    struct Constant(Command);

    impl Controller for Constant {
        fn tick(&mut self, _: &Readings) -> Command {
            self.0
        }
        fn reset(&mut self) {}
    }

    fn forward(speed: f64) -> Box<dyn Controller + Send> {
        Box::new(Constant(Command {
            heading: 0.0,
            speed,
            reverse: false,
        }))
    }

    fn run(sim: &mut Simulation, until: f64) -> StopReason {
        sim.run_until(
            Stop {
                max_time: until,
                coverages: None,
            },
            &mut (),
        )
    }

    /// One robot in the middle of the arena, on a floor filled with ink.
    fn on_filled_floor(models: Models) -> Simulation {
        let w = world("arena-2x2.5", Some(&[(1.0, 1.25, 0.0)]));
        let mut sim = Simulation::with_models(&w, 1, models).unwrap();
        sim.fill_trails(1.0);
        sim
    }

    #[test]
    fn proximeter_misses_thin_the_trail_counts_at_their_rate() {
        let mut models = quiet();
        models.trail.proximeters.miss = 0.25;
        let mut sim = on_filled_floor(models);
        // Wherever the robot drives on the filled floor, every read holds trail under all
        // eight proximeters, so what is missing is the misses.
        let (mut total, mut reads) = (0u32, 0u32);
        for k in 1..=400 {
            run(&mut sim, 0.2 * f64::from(k) + 0.01);
            let (r, _) = sim.last_tick(RobotId(0)).unwrap();
            total += u32::from(r.left_trail) + u32::from(r.right_trail);
            reads += 1;
        }
        // 3200 proximeter reads, each kept with probability 0.75: mean 0.75, standard
        // error sqrt(0.75 · 0.25 / 3200) = 0.0077; allow four.
        let kept = f64::from(total) / (8.0 * f64::from(reads));
        assert!((kept - 0.75).abs() < 4.0 * 0.0077, "{kept}");
    }

    #[test]
    fn filled_trails_read_as_trail_under_every_proximeter() {
        let mut sim = on_filled_floor(quiet());
        assert_eq!(sim.trail().saturated_fraction(), 1.0);
        run(&mut sim, 0.4);
        let (r, _) = sim.last_tick(RobotId(0)).unwrap();
        assert_eq!((r.left_trail, r.right_trail), (4, 4));
        sim.fill_trails(0.0);
        assert_eq!(sim.trail().total_ink(), 0.0);
    }

    #[test]
    fn ir_readings_match_the_distances_to_the_walls() {
        // Facing +y in the 2 × 2.5 m arena at (0.8, 1.0), standing still.
        let w = world("arena-2x2.5", Some(&[(0.8, 1.0, 90.0)]));
        let mut m = quiet();
        m.robot.ir.max_range = 2.0;
        let mut sim = Simulation::with_models(&w, 1, m).unwrap();
        sim.set_controller(RobotId(0), forward(0.0)).unwrap();
        run(&mut sim, 0.2);
        let (r, _) = sim.last_tick(RobotId(0)).unwrap();
        let p = sim.pose(RobotId(0)).unwrap();
        assert!((p.heading - FRAC_PI_2).abs() < 1e-6 && (p.x - 0.8).abs() < 1e-6);
        // Default layout: front (0.205, 0) looking ahead = +y; front-left at (0.15, 0.15)
        // looking 45° left, i.e. towards -x +y; left (0, 0.15) looking 45° forward too
        // (SIDE_LOOK_DEGREES), so it meets the x = 0 wall 0.65 m away in x as well;
        // the right ones mirrored, towards +x +y; rear (-0.205, 0) looking -y.
        let want = [
            2.5 - (1.0 + 0.205),
            (0.8 - 0.15) * 2f64.sqrt(),
            (2.0 - 0.8 - 0.15) * 2f64.sqrt(),
            (0.8 - 0.15) * 2f64.sqrt(),
            (2.0 - 0.8 - 0.15) * 2f64.sqrt(),
            1.0 - 0.205,
        ];
        for (got, want) in r.ir.iter().zip(want) {
            let got = got.expect("in range");
            assert!((got - want).abs() < 2e-4, "{:?} vs {want}", r.ir);
        }
        // Out of range reads nothing; near reads the minimum.
        let mut m = quiet();
        m.robot.ir.max_range = 0.5;
        let mut sim = Simulation::with_models(&w, 1, m).unwrap();
        sim.set_controller(RobotId(0), forward(0.0)).unwrap();
        run(&mut sim, 0.2);
        let (r, _) = sim.last_tick(RobotId(0)).unwrap();
        assert_eq!(r.ir[0], None);
        assert!(r.ir[3].is_none() && r.ir[5].is_none());
    }

    #[test]
    fn a_robot_driving_into_a_wall_bumps_at_its_front() {
        let w = world("arena-2x2.5", Some(&[(1.0, 1.0, 0.0)]));
        let mut sim = Simulation::with_models(&w, 1, quiet()).unwrap();
        sim.set_controller(RobotId(0), forward(0.2)).unwrap();
        run(&mut sim, 8.0);
        let p = sim.pose(RobotId(0)).unwrap();
        assert!((p.x - (2.0 - 0.205)).abs() < 0.01, "{p:?}");
        let (r, _) = sim.last_tick(RobotId(0)).unwrap();
        match r.bump {
            Some(Bump::At(a)) => assert!(a.abs() < 0.6, "bump at {a}"),
            other => panic!("no bump: {other:?}"),
        }
        // Stuck against the wall: noticed after the window.
        run(&mut sim, 80.0);
        assert_eq!(sim.stuck_events().count(), 1);
        assert_eq!(sim.is_stuck(RobotId(0)), Some(true));
    }

    #[test]
    fn runs_stop_at_the_time_cap_or_the_coverage_count() {
        let w = world("arena-2x2.5", None);
        let mut sim = Simulation::new(&w, 1).unwrap();
        assert_eq!(run(&mut sim, 10.0), StopReason::TimeCap);
        assert!((sim.time() - 10.0).abs() < 1e-9);
        assert_eq!(sim.steps(), 100);
        let r = sim.run_until(
            Stop {
                max_time: 3000.0,
                coverages: Some(1),
            },
            &mut (),
        );
        assert_eq!(r, StopReason::Coverages);
        let t = sim.coverage().cover_times()[0];
        // The paper's Pebbles took 320 s; the default model is calibrated to that order.
        assert!(t > 60.0 && t < 1500.0, "first cover time {t}");
        assert!(matches!(
            sim.events().last(),
            Some(Event::CoverageCompleted { index: 1, .. })
        ));
    }

    #[test]
    fn same_seed_same_run_and_recorders_see_every_step() {
        struct Count(u64, usize);
        impl Recorder for Count {
            fn on_step(&mut self, _: &Simulation) {
                self.0 += 1;
            }
            fn on_event(&mut self, _: &Simulation, _: &Event) {
                self.1 += 1;
            }
        }
        let w = world("arena-2x2.5", None);
        let go = |seed| {
            let mut sim = Simulation::new(&w, seed).unwrap();
            let mut c = Count(0, 0);
            sim.run_until(
                Stop {
                    max_time: 120.0,
                    coverages: None,
                },
                &mut c,
            );
            assert_eq!(c.0, sim.steps());
            assert_eq!(c.1, sim.events().len());
            let poses: Vec<_> = sim.poses().collect();
            (
                poses,
                sim.coverage().visits().to_vec(),
                sim.trail().total_ink(),
            )
        };
        let (a, b) = (go(7), go(7));
        assert_eq!(a.0, b.0);
        assert_eq!(a.1, b.1);
        assert_eq!(a.2.to_bits(), b.2.to_bits());
        assert_ne!(go(8).0, a.0);
    }

    #[test]
    fn faults_kidnap_fail_and_erase() {
        let w = world("arena-3x4.5", None);
        let mut sim = Simulation::new(&w, 3).unwrap();
        run(&mut sim, 30.0);
        let before = sim.pose(RobotId(0)).unwrap();
        sim.inject(&FaultSpec::Kidnap {
            at: TriggerSpec::default(),
            robot: 0,
            distance: 2.0,
            direction: None,
        })
        .unwrap();
        let after = sim.pose(RobotId(0)).unwrap();
        let d = (after.x - before.x).hypot(after.y - before.y);
        assert!(d > 0.99 && d < 2.0 + 1e-9, "moved {d}");
        assert!(
            matches!(sim.events().last(), Some(Event::Fault { .. })),
            "{:?}",
            sim.events().last()
        );
        assert!(sim.is_free(after, 0.0, Some(RobotId(0))));
        assert!(matches!(
            sim.inject(&FaultSpec::Fail {
                at: TriggerSpec::default(),
                robot: 5
            }),
            Err(SimError::UnknownRobot(5))
        ));
        // Erase three sheets over covered terrain; they are swept again later.
        sim.inject(&FaultSpec::Erase {
            at: TriggerSpec::default(),
            count: 3,
            width: 0.15,
            height: 0.2,
            over: crate::world::schema::EraseOver::Covered,
        })
        .unwrap();
        run(&mut sim, 2000.0);
        assert!(
            sim.events().iter().any(|e| matches!(e, Event::ErasedRecovered { erased_at, .. } if (*erased_at - 30.0).abs() < 1e-9)),
            "{:?}",
            sim.events()
        );
        // A failed robot stays put.
        sim.inject(&FaultSpec::Fail {
            at: TriggerSpec::default(),
            robot: 0,
        })
        .unwrap();
        run(&mut sim, 2002.0);
        let p = sim.pose(RobotId(0)).unwrap();
        run(&mut sim, 2100.0);
        assert_eq!(sim.pose(RobotId(0)), Some(p));
        assert_eq!(sim.has_failed(RobotId(0)), Some(true));
        // A failed robot is not reported stuck.
        assert_eq!(sim.is_stuck(RobotId(0)), Some(false));
    }

    #[test]
    fn scheduled_faults_fire_at_their_trigger() {
        let mut spec = world("arena-2x2.5", None).spec().clone();
        spec.faults = vec![
            FaultSpec::FaintPen {
                at: TriggerSpec {
                    time: Some(5.0),
                    covered: None,
                    coverage: None,
                },
                robot: None,
                ink: Some(0.25),
            },
            FaultSpec::SensorNoise {
                at: TriggerSpec {
                    time: None,
                    covered: Some(0.3),
                    coverage: None,
                },
                robot: Some(0),
                sigma: 0.05,
                dropout: 0.5,
            },
        ];
        let w = World::from_spec(spec, "test").unwrap();
        let mut sim = Simulation::new(&w, 1).unwrap();
        run(&mut sim, 300.0);
        let times: Vec<f64> = sim
            .events()
            .iter()
            .filter(|e| matches!(e, Event::Fault { .. }))
            .map(Event::time)
            .collect();
        assert_eq!(times.len(), 2, "{:?}", sim.events());
        assert!((times[0] - 5.0).abs() < 1e-9);
        assert!(times[1] > 5.0);
    }

    #[test]
    fn robots_can_join_and_leave_and_the_speed_factor_scales_them() {
        let w = world("arena-3x4.5", None);
        let mut sim = Simulation::new(&w, 1).unwrap();
        let id = sim.add_robot(None).unwrap();
        assert_eq!(id, RobotId(1));
        assert!(sim.add_robot(Some(Pose::new(0.1, 0.1, 0.0))).is_err());
        run(&mut sim, 20.0);
        assert_eq!(sim.robot_ids().count(), 2);
        sim.remove_robot(RobotId(0)).unwrap();
        assert!(matches!(
            sim.remove_robot(RobotId(0)),
            Err(SimError::UnknownRobot(0))
        ));
        assert_eq!(sim.robot_ids().collect::<Vec<_>>(), vec![RobotId(1)]);
        sim.set_speed_factor(0.0).unwrap();
        run(&mut sim, 21.0);
        let p = sim.pose(id).unwrap();
        run(&mut sim, 25.0);
        let q = sim.pose(id).unwrap();
        assert!((p.x - q.x).abs() < 1e-3 && (p.y - q.y).abs() < 1e-3);
        assert!(sim.set_speed_factor(f64::NAN).is_err());
    }

    #[test]
    fn a_simulation_can_move_to_another_thread() {
        fn send<T: Send>() {}
        send::<Simulation>();
    }

    #[test]
    fn a_bad_dt_is_refused() {
        let mut spec = world("arena-2x2.5", None).spec().clone();
        spec.run.dt = 0.07;
        let w = World::from_spec(spec, "test").unwrap();
        let e = Simulation::new(&w, 1).unwrap_err().to_string();
        assert!(e.contains("run.dt = 0.07"), "{e}");
    }
}
