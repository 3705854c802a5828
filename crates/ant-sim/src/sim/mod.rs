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

mod error;
mod event;

pub use error::SimError;
pub use event::{Event, Recorder, Stop, StopReason};

/// Travel, in patches, after which a robot sweeps the patches it has moved onto.
pub const SWEEP_DISTANCE: f64 = 1.0;

/// Turn (radians) after which a robot sweeps its patches again even if it has not moved:
/// a corner 0.25 m from the centre moves 2.5 cm, half a default patch.
pub const SWEEP_TURN: f64 = 0.1;

/// How many random poses are tried when placing a robot added at run time.
const PLACEMENT_ATTEMPTS: u32 = 10_000;

/// Gap kept between a robot placed at run time and walls or other robots, metres.
const PLACEMENT_CLEARANCE: f64 = 0.05;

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
mod tests;
