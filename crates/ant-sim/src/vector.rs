//! Simulations driven by actions from outside, one control period per step, as learning
//! code expects from an environment; and many of them stepped together on a thread pool.
//!
//! - [`Episode`] is the step API of one [`Simulation`]: it puts every robot under
//!   external control, turns each step's actions (checked against the action space:
//!   non-finite values refused, out-of-range values clipped or refused by
//!   [`OutOfRange`]) into recorded [`Drive`](Command::Drive) commands, steps one control
//!   period, and says the reward, termination and truncation. The observations of the
//!   last tick are written into a caller's buffer in the layout of
//!   [`OBSERVATION_FIELDS`], always finite.
//! - [`Env`] is a stream of episodes of one world: episode `k` of an env of seed `s` is
//!   the scenario of master seed `s` and trial `k` (trial `k` of `antcov sim --seed s`).
//! - [`VectorEnv`] is `num_envs` envs of one world, env `i` of seed
//!   [`env_seed`]`(master, i)`, stepped together on a rayon pool into preallocated
//!   buffers, with an [`Autoreset`] rule. Each env runs on one thread, so its results
//!   do not depend on `num_envs`, the thread count or which thread ran it.
//!
//! The Python `ParallelEnv` steps one [`Episode`], and the Python `VectorEnv` one
//! [`VectorEnv`]: env `i` of a vector env is step for step the env of seed
//! `env_seed(master, i)`. Every action is a command in the simulation's events, so the
//! scenario and the events replay each episode exactly.

use std::sync::Arc;

use ant_core::controller::{Bump, CONTROL_HZ};
use ant_core::rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::command::{Command, CommandError};
use crate::scenario::Scenario;
use crate::sim::{Recorder, RobotId, SimError, Simulation, Until};
use crate::world::World;
use crate::world::schema::ControllerKind;

/// Values per robot in an observation.
pub const OBS_DIM: usize = 16;

/// Values per robot in an action.
pub const ACT_DIM: usize = 3;

/// What each value of a robot's observation is, in order: the six IR ranges in metres (the
/// controller's sensor layout; a ranger that sees nothing reads its maximum range), whether
/// each of them sees something (1) or not (0), the counts of the left and right
/// proximeter arrays that sensed a trail (0..=4 each), whether the robot bumped since the
/// last tick (1) or not (0), and where (radians in the body frame, 0 without a bump or
/// where it is not known).
pub const OBSERVATION_FIELDS: [&str; OBS_DIM] = [
    "ir_0",
    "ir_1",
    "ir_2",
    "ir_3",
    "ir_4",
    "ir_5",
    "ir_hit_0",
    "ir_hit_1",
    "ir_hit_2",
    "ir_hit_3",
    "ir_hit_4",
    "ir_hit_5",
    "trail_left",
    "trail_right",
    "bump",
    "bump_angle",
];

/// What each value of a robot's action is: the direction to turn towards (radians
/// relative to the robot, counter-clockwise, `-π..=π`), the speed (m/s,
/// `0..=controller.max_speed`) and whether to back off (`0..=1`, above 0.5 = yes).
pub const ACTION_FIELDS: [&str; ACT_DIM] = ["heading", "speed", "reverse"];

/// Proximeters per array: the largest trail count.
const PROXIMETERS: f32 = 4.0;

/// The salt of [`env_seed`], so that env seeds are not the trial seeds of the master.
const ENV_SALT: u64 = 0x7665_6374_6f72_0001;

/// The seed of env `index` of a vector env of master seed `master`: a function of the two
/// only, so env `i`'s episodes are the same whatever `num_envs` or the machine.
pub fn env_seed(master: u64, index: u64) -> u64 {
    rng::splitmix64(rng::trial_seed(master, index) ^ ENV_SALT)
}

/// What an out-of-range action value does.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OutOfRange {
    /// Clipped to the action space (the default): what Gymnasium's `ClipAction` does, so
    /// a policy with an unbounded output (a Gaussian head) trains without a wrapper.
    #[default]
    Clip,
    /// Refused with an error naming the robot and the field; nothing is driven.
    Refuse,
}

/// What a vector env does with an env whose episode ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Autoreset {
    /// At the next step, the env is reset instead of stepped (its actions are ignored):
    /// that step returns the new episode's first observations, reward 0 and no
    /// termination or truncation. Gymnasium's default.
    #[default]
    NextStep,
    /// In the step that ends it: the step returns the new episode's first observations,
    /// and the last ones of the ended episode as final observations.
    SameStep,
    /// Never: the caller resets ended envs (`reset` with a mask); stepping one is refused.
    Disabled,
}

/// The reward of a step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Reward {
    /// The area the team newly covered in the step, square metres (completed coverages
    /// count whole, the one in progress by its covered fraction), the same for every
    /// robot.
    #[default]
    TeamArea,
    /// Minus the mean time since each coverable patch was last visited, seconds,
    /// averaged over the step (a patrolling reward: keep every patch recently visited),
    /// the same for every robot.
    Idleness,
    /// The area the robot itself newly covered in the step, square metres: each patch
    /// that became covered is credited to the robot whose centre is nearest to it (a
    /// completed coverage's remaining patches count too), so the robots' rewards add up
    /// to the team's newly covered area.
    OwnArea,
}

/// When an episode ends, how actions are checked and what the reward is.
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodeSpec {
    /// Terminated once this many coverages have completed (≥ 1).
    pub coverages: usize,
    /// Truncated once simulated time reaches this, seconds (> 0).
    pub duration: f64,
    /// Truncated after this many steps (control periods), if sooner (≥ 1).
    pub max_cycles: Option<u64>,
    /// What an out-of-range action value does.
    pub out_of_range: OutOfRange,
    /// The reward rule.
    pub reward: Reward,
}

impl EpisodeSpec {
    /// Episodes of `world` that end at its `run.duration` or at the first coverage.
    pub fn of(world: &World) -> Self {
        Self {
            coverages: 1,
            duration: world.spec().run.duration,
            max_cycles: None,
            out_of_range: OutOfRange::Clip,
            reward: Reward::TeamArea,
        }
    }

    /// Refuses a field out of its range, naming it.
    pub fn check(&self) -> Result<(), VectorError> {
        if self.coverages < 1 {
            return Err(VectorError::Spec {
                field: "coverages",
                message: format!("{}: expected an integer >= 1", self.coverages),
            });
        }
        if !(self.duration.is_finite() && self.duration > 0.0) {
            return Err(VectorError::Spec {
                field: "duration",
                message: format!("{}: expected a finite number of seconds > 0", self.duration),
            });
        }
        if self.max_cycles == Some(0) {
            return Err(VectorError::Spec {
                field: "max_cycles",
                message: "0: expected an integer >= 1 (or none)".into(),
            });
        }
        Ok(())
    }
}

/// An action value refused.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ActionError {
    /// NaN or infinite.
    #[error("robot_{robot}: {field} = {value} is not a finite number")]
    NotFinite {
        /// The robot's index among the controlled robots (its agent number).
        robot: usize,
        /// Which value of the action.
        field: &'static str,
        /// The value given.
        value: f64,
    },
    /// Out of the action space, with [`OutOfRange::Refuse`].
    #[error("robot_{robot}: {field} = {value} is out of range: expected {low}..={high}")]
    OutOfRange {
        /// The robot's index among the controlled robots (its agent number).
        robot: usize,
        /// Which value of the action.
        field: &'static str,
        /// The value given.
        value: f64,
        /// The lowest valid value.
        low: f64,
        /// The highest valid value.
        high: f64,
    },
    /// Not one action of [`ACT_DIM`] values per robot.
    #[error("{got} values: expected {robots} robots x {ACT_DIM} (heading, speed, reverse)")]
    Shape {
        /// Values given.
        got: usize,
        /// Robots under control.
        robots: usize,
    },
}

/// What can go wrong building or stepping an env.
#[derive(Debug, Error)]
pub enum VectorError {
    /// An action of one env refused; nothing was stepped.
    #[error("actions: {}{source}", env.map(|e| format!("env {e}, ")).unwrap_or_default())]
    Action {
        /// The env, in a vector env.
        env: Option<usize>,
        /// What is wrong with the action.
        source: ActionError,
    },
    /// A setting out of range.
    #[error("{field}: {message}")]
    Spec {
        /// The setting.
        field: &'static str,
        /// Why, with the valid range.
        message: String,
    },
    /// Stepped before the first reset, or after its episode ended with autoreset disabled.
    #[error("{0}")]
    NotReady(String),
    /// A simulation could not be built.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// A command the env gives was refused (a robot vanished under it).
    #[error(transparent)]
    Command(#[from] CommandError),
    /// The thread pool could not be built.
    #[error("threads: the thread pool could not be built: {0}")]
    ThreadPool(String),
}

/// What one step gave.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Outcome {
    /// The team's reward: every robot's with the shared rules, their sum with
    /// [`Reward::OwnArea`] (each robot's is [`Episode::rewards`]).
    pub reward: f64,
    /// The episode reached its goal (the coverages asked for).
    pub terminated: bool,
    /// The episode hit its time or step cap without reaching the goal.
    pub truncated: bool,
}

impl Outcome {
    /// Whether the episode ended.
    pub fn ended(&self) -> bool {
        self.terminated || self.truncated
    }
}

/// A value an observation buffer can hold.
pub trait ObsValue: Copy {
    /// `v` in this type.
    fn from_f64(v: f64) -> Self;
}

impl ObsValue for f32 {
    fn from_f64(v: f64) -> Self {
        v as f32
    }
}

impl ObsValue for f64 {
    fn from_f64(v: f64) -> Self {
        v
    }
}

/// Physics steps per control period of `sim`.
pub fn control_every(sim: &Simulation) -> u64 {
    (1.0 / CONTROL_HZ / sim.dt()).round().max(1.0) as u64
}

/// Steps `sim` to the end of its next control tick, shown to `recorder`.
pub fn control_step<R: Recorder>(sim: &mut Simulation, recorder: &mut R) {
    let every = control_every(sim);
    let at = sim.steps() + (every - sim.steps() % every);
    sim.run(&Until::at_step(at), recorder);
}

/// Area swept so far over every coverage, square metres: completed coverages count
/// whole, the one in progress by its covered fraction.
pub fn covered_area(sim: &Simulation) -> f64 {
    let c = sim.coverage();
    let patch = sim.world().patches().patch_size();
    (c.completed() as f64 + c.covered_fraction()) * c.coverable_count() as f64 * patch * patch
}

/// Puts every robot now in `sim` under external control (a recorded `SetController`
/// command each), standing still until driven; returns them in id order.
pub fn take_control(sim: &mut Simulation) -> Result<Vec<RobotId>, CommandError> {
    let ids: Vec<RobotId> = sim.robot_ids().collect();
    for id in &ids {
        sim.apply(Command::SetController {
            robot: Some(id.0),
            controller: ControllerKind::External,
            params: None,
        })?;
    }
    Ok(ids)
}

/// Robot `robot`'s action `a` checked against the action space of top speed
/// `max_speed`: a non-finite value refused, an out-of-range one clipped or refused;
/// `reverse` becomes 0 or 1.
pub fn check_action(
    robot: usize,
    a: [f64; ACT_DIM],
    max_speed: f64,
    out_of_range: OutOfRange,
) -> Result<[f64; ACT_DIM], ActionError> {
    let pi = std::f64::consts::PI;
    let bounds = [(-pi, pi), (0.0, max_speed), (0.0, 1.0)];
    let mut out = [0.0; ACT_DIM];
    for k in 0..ACT_DIM {
        let (v, (low, high)) = (a[k], bounds[k]);
        let field = ACTION_FIELDS[k];
        if !v.is_finite() {
            return Err(ActionError::NotFinite {
                robot,
                field,
                value: v,
            });
        }
        out[k] = if (low..=high).contains(&v) {
            v
        } else {
            match out_of_range {
                OutOfRange::Clip => v.clamp(low, high),
                OutOfRange::Refuse => {
                    return Err(ActionError::OutOfRange {
                        robot,
                        field,
                        value: v,
                        low,
                        high,
                    });
                }
            }
        };
    }
    out[2] = if out[2] > 0.5 { 1.0 } else { 0.0 };
    Ok(out)
}

/// Robot `id`'s observation at the last tick of `sim` in the layout of
/// [`OBSERVATION_FIELDS`] (`out` holds [`OBS_DIM`] values); nothing sensed before the
/// first tick or for a robot no longer in the run.
pub fn observe<T: ObsValue>(sim: &Simulation, id: RobotId, out: &mut [T]) {
    let max_range = sim.models().robot.ir.max_range;
    let mut v = [0.0f64; OBS_DIM];
    v[..6].fill(max_range);
    if let Some((r, _)) = sim.last_tick(id) {
        for (j, d) in r.ir.iter().enumerate() {
            if let Some(d) = d {
                v[j] = d.clamp(0.0, max_range);
                v[6 + j] = 1.0;
            }
        }
        v[12] = f64::from(r.left_trail).min(f64::from(PROXIMETERS));
        v[13] = f64::from(r.right_trail).min(f64::from(PROXIMETERS));
        if let Some(b) = r.bump {
            v[14] = 1.0;
            v[15] = match b {
                Bump::At(a) if a.is_finite() => a,
                _ => 0.0,
            };
        }
    }
    for (o, x) in out.iter_mut().zip(v) {
        *o = T::from_f64(x);
    }
}

/// The step API of one simulation: its robots under external control, one control
/// period per step.
#[derive(Debug, Clone)]
pub struct Episode {
    spec: EpisodeSpec,
    robots: Vec<RobotId>,
    /// The last action each robot was driven with (checked).
    held: Vec<[f64; ACT_DIM]>,
    /// Checked actions of the step in progress.
    checked: Vec<[f64; ACT_DIM]>,
    max_speed: f64,
    area: f64,
    /// [`idleness_integral`] and the time at the last step.
    idle: f64,
    idle_time: f64,
    cycles: u64,
    ended: bool,
    /// Each robot's reward at the last step.
    rewards: Vec<f64>,
    /// With [`Reward::OwnArea`]: which patches the coverage in progress had visited at
    /// the last step, and how many coverages had completed.
    visited: Vec<bool>,
    completed: usize,
}

impl Episode {
    /// Takes control of every robot of `sim` (just built) and steps its first control
    /// period with the robots standing still, as the built-in controller's do: that
    /// tick's readings are the first observations.
    pub fn begin<R: Recorder>(
        sim: &mut Simulation,
        spec: EpisodeSpec,
        recorder: &mut R,
    ) -> Result<Self, VectorError> {
        spec.check()?;
        let robots = take_control(sim)?;
        control_step(sim, recorder);
        let n = robots.len();
        let mut episode = Self {
            max_speed: sim.models().controller.max_speed,
            area: covered_area(sim),
            idle: idleness_integral(sim),
            idle_time: sim.time(),
            spec,
            robots,
            held: vec![[0.0; ACT_DIM]; n],
            checked: vec![[0.0; ACT_DIM]; n],
            cycles: 0,
            ended: false,
            rewards: vec![0.0; n],
            visited: Vec::new(),
            completed: 0,
        };
        if episode.spec.reward == Reward::OwnArea {
            let c = sim.coverage();
            episode.visited = (0..c.len()).map(|p| c.visited_in_current(p)).collect();
            episode.completed = c.completed();
        }
        Ok(episode)
    }

    /// The robots under control, in agent order.
    pub fn robots(&self) -> &[RobotId] {
        &self.robots
    }

    /// The settings.
    pub fn spec(&self) -> &EpisodeSpec {
        &self.spec
    }

    /// Steps taken.
    pub fn cycles(&self) -> u64 {
        self.cycles
    }

    /// Each robot's reward at the last step (zeros before the first).
    pub fn rewards(&self) -> &[f64] {
        &self.rewards
    }

    /// Whether the episode has ended (terminated or truncated).
    pub fn ended(&self) -> bool {
        self.ended
    }

    /// Follows robots added or removed since the last call (`Simulation::apply` of
    /// `add_robot` or `remove_robot`): a new robot goes under external control (a
    /// recorded command) and stands still until driven, a removed one leaves; the others
    /// keep their actions. Returns whether the robots changed (then [`Self::robots`] and
    /// the shape of the actions with them).
    pub fn follow(&mut self, sim: &mut Simulation) -> Result<bool, VectorError> {
        if self.robots.iter().copied().eq(sim.robot_ids()) {
            return Ok(false);
        }
        let now: Vec<RobotId> = sim.robot_ids().collect();
        let mut held = Vec::with_capacity(now.len());
        for id in &now {
            match self.robots.iter().position(|r| r == id) {
                Some(i) => held.push(self.held[i]),
                None => {
                    sim.apply(Command::SetController {
                        robot: Some(id.0),
                        controller: ControllerKind::External,
                        params: None,
                    })?;
                    held.push([0.0; ACT_DIM]);
                }
            }
        }
        self.checked = vec![[0.0; ACT_DIM]; now.len()];
        self.rewards = vec![0.0; now.len()];
        self.held = held;
        self.robots = now;
        Ok(true)
    }

    /// The actions (`robots × ACT_DIM` values, robot-major) checked against the action
    /// space, into `self.checked`; on an error nothing is kept.
    fn check(&mut self, actions: &[f64]) -> Result<(), ActionError> {
        if actions.len() != self.robots.len() * ACT_DIM {
            return Err(ActionError::Shape {
                got: actions.len(),
                robots: self.robots.len(),
            });
        }
        for (i, row) in actions.chunks_exact(ACT_DIM).enumerate() {
            let a = [row[0], row[1], row[2]];
            self.checked[i] = check_action(i, a, self.max_speed, self.spec.out_of_range)?;
        }
        Ok(())
    }

    /// One step: the actions (`robots × ACT_DIM` values, robot-major: heading, speed,
    /// reverse per robot) drive the robots from the next physics step (each change is a
    /// recorded `Drive` command), the simulation steps to the end of the next control
    /// tick, and the outcome is measured. A refused action changes nothing.
    pub fn step<R: Recorder>(
        &mut self,
        sim: &mut Simulation,
        actions: &[f64],
        recorder: &mut R,
    ) -> Result<Outcome, VectorError> {
        if self.ended {
            return Err(VectorError::NotReady(
                "step: the episode has ended: reset first".into(),
            ));
        }
        self.check(actions)
            .map_err(|source| VectorError::Action { env: None, source })?;
        for i in 0..self.robots.len() {
            let (id, a) = (self.robots[i], self.checked[i]);
            // An unchanged action is held already; a robot removed has nothing to drive.
            if a == self.held[i] || sim.pose(id).is_none() {
                continue;
            }
            sim.apply(Command::Drive {
                robot: id.0,
                heading: a[0],
                speed: a[1],
                reverse: a[2] != 0.0,
                at_tick: false,
            })?;
            self.held[i] = a;
        }
        control_step(sim, recorder);
        self.cycles += 1;
        let area = covered_area(sim);
        let reward = match self.spec.reward {
            Reward::TeamArea => {
                let r = area - self.area;
                self.rewards.fill(r);
                r
            }
            Reward::Idleness => {
                let (t, idle) = (sim.time(), idleness_integral(sim));
                let r = -(idle - self.idle) / (t - self.idle_time).max(f64::MIN_POSITIVE);
                (self.idle, self.idle_time) = (idle, t);
                self.rewards.fill(r);
                r
            }
            Reward::OwnArea => {
                self.credit_own_area(sim);
                self.rewards.iter().sum()
            }
        };
        self.area = area;
        let terminated = sim.coverage().completed() >= self.spec.coverages;
        let capped = sim.time() >= self.spec.duration - 1e-9
            || self.spec.max_cycles.is_some_and(|m| self.cycles >= m);
        let out = Outcome {
            reward,
            terminated,
            truncated: capped && !terminated,
        };
        self.ended = out.ended();
        Ok(out)
    }

    /// Credits each patch newly covered since the last step to the nearest robot.
    fn credit_own_area(&mut self, sim: &Simulation) {
        self.rewards.fill(0.0);
        let c = sim.coverage();
        let patches = sim.world().patches();
        let area = patches.patch_size() * patches.patch_size();
        // A completed coverage's remaining patches were covered in this step too.
        let completed = c.completed() > self.completed;
        for (p, &coverable) in c.coverable().iter().enumerate() {
            let (before, now) = (self.visited[p], c.visited_in_current(p));
            self.visited[p] = now;
            let credit = if completed {
                u8::from(!before) + u8::from(now)
            } else {
                u8::from(now && !before)
            };
            if credit == 0 || !coverable {
                continue;
            }
            let centre = patches.centre(p);
            let nearest = self
                .robots
                .iter()
                .enumerate()
                .filter_map(|(i, id)| {
                    sim.pose(*id)
                        .map(|q| (i, (q.x - centre.x).powi(2) + (q.y - centre.y).powi(2)))
                })
                .min_by(|a, b| a.1.total_cmp(&b.1));
            if let Some((i, _)) = nearest {
                self.rewards[i] += f64::from(credit) * area;
            }
        }
        self.completed = c.completed();
    }

    /// Every controlled robot's observation, `robots × OBS_DIM` values into `out`.
    pub fn observe<T: ObsValue>(&self, sim: &Simulation, out: &mut [T]) {
        for (id, o) in self.robots.iter().zip(out.chunks_exact_mut(OBS_DIM)) {
            observe(sim, *id, o);
        }
    }
}

/// The integral over the run so far of the mean idleness of the coverable patches,
/// seconds²: its increase over a step divided by the step's length is the mean idleness
/// over the step.
fn idleness_integral(sim: &Simulation) -> f64 {
    let now = sim.time();
    sim.coverage().idleness(now).average * now
}

/// A stream of episodes of one world: episode `k` of seed `s` is the scenario of master
/// seed `s` and trial `first + k`.
#[derive(Debug)]
pub struct Env {
    world: Arc<World>,
    spec: EpisodeSpec,
    seed: u64,
    first: u64,
    /// The episode the next reset begins.
    next: u64,
    state: Option<(Simulation, Episode)>,
}

impl Env {
    /// An env of `world` whose episodes are the trials from `first` of master seed
    /// `seed`; not reset yet.
    pub fn new(
        world: Arc<World>,
        seed: u64,
        first: u64,
        spec: EpisodeSpec,
    ) -> Result<Self, VectorError> {
        spec.check()?;
        Ok(Self {
            world,
            spec,
            seed,
            first,
            next: 0,
            state: None,
        })
    }

    /// Begins the next episode of the stream; with `seed`, the stream of that seed from
    /// its first episode.
    pub fn reset(&mut self, seed: Option<u64>) -> Result<(), VectorError> {
        if let Some(s) = seed {
            self.seed = s;
            self.next = 0;
        }
        let scenario = Scenario::new(Arc::clone(&self.world), self.seed, self.first + self.next);
        let mut sim = Simulation::new(&scenario)?;
        let episode = Episode::begin(&mut sim, self.spec.clone(), &mut ())?;
        self.next += 1;
        self.state = Some((sim, episode));
        Ok(())
    }

    /// One step of the episode in progress (see [`Episode::step`]).
    pub fn step(&mut self, actions: &[f64]) -> Result<Outcome, VectorError> {
        match &mut self.state {
            Some((sim, episode)) => episode.step(sim, actions, &mut ()),
            None => Err(VectorError::NotReady("step: call reset() first".into())),
        }
    }

    /// The observations of the episode in progress into `out` (zeros before a reset).
    pub fn observe<T: ObsValue>(&self, out: &mut [T]) {
        match &self.state {
            Some((sim, episode)) => episode.observe(sim, out),
            None => out.fill(T::from_f64(0.0)),
        }
    }

    /// The simulation of the episode in progress.
    pub fn sim(&self) -> Option<&Simulation> {
        self.state.as_ref().map(|(s, _)| s)
    }

    /// The episode in progress.
    pub fn episode(&self) -> Option<&Episode> {
        self.state.as_ref().map(|(_, e)| e)
    }

    /// The master seed of the stream.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// Episodes begun since the stream's seed was set.
    pub fn episodes(&self) -> u64 {
        self.next
    }
}

/// How a vector env's envs are seeded at a reset.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Seeds {
    /// Each env draws the next episode of its stream.
    Next,
    /// Env `i` gets seed [`env_seed`]`(master, i)`, from its first episode.
    Master(u64),
    /// Env `i` gets seed `seeds[i]`, from its first episode (one per env).
    PerEnv(Vec<u64>),
}

/// One env of a vector env and what its last step said.
#[derive(Debug)]
struct Slot {
    env: Env,
    outcome: Outcome,
    /// Each robot's reward at the last step.
    rewards: Vec<f64>,
    /// Its episode ended at the last step and it has not been reset since.
    ended: bool,
    /// It was reset in the last step (the final observations are the ended episode's).
    reset_now: bool,
}

/// `num_envs` envs of one world stepped together on a thread pool, their observations,
/// rewards and flags in preallocated buffers.
pub struct VectorEnv {
    slots: Vec<Slot>,
    pool: rayon::ThreadPool,
    autoreset: Autoreset,
    robots: usize,
    actions: Vec<f64>,
    obs: Vec<f32>,
    final_obs: Vec<f32>,
    rewards: Vec<f64>,
    terminated: Vec<bool>,
    truncated: Vec<bool>,
}

impl std::fmt::Debug for VectorEnv {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("VectorEnv")
            .field("num_envs", &self.slots.len())
            .field("robots", &self.robots)
            .field("autoreset", &self.autoreset)
            .field("threads", &self.pool.current_num_threads())
            .finish()
    }
}

impl VectorEnv {
    /// `num_envs` (≥ 1) envs of `world`, env `i` of seed [`env_seed`]`(master, i)`,
    /// stepped on `threads` threads (`None`: one per core); not reset yet.
    pub fn new(
        world: Arc<World>,
        num_envs: usize,
        master: u64,
        spec: EpisodeSpec,
        autoreset: Autoreset,
        threads: Option<usize>,
    ) -> Result<Self, VectorError> {
        spec.check()?;
        if num_envs == 0 {
            return Err(VectorError::Spec {
                field: "num_envs",
                message: "0: expected an integer >= 1".into(),
            });
        }
        if threads == Some(0) {
            return Err(VectorError::Spec {
                field: "threads",
                message: "0: expected an integer >= 1 (or none: one per core)".into(),
            });
        }
        let robots = world.robot_count();
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads.unwrap_or(0))
            .build()
            .map_err(|e| VectorError::ThreadPool(e.to_string()))?;
        let slots = (0..num_envs)
            .map(|i| {
                Ok(Slot {
                    env: Env::new(
                        Arc::clone(&world),
                        env_seed(master, i as u64),
                        0,
                        spec.clone(),
                    )?,
                    outcome: Outcome::default(),
                    rewards: vec![0.0; robots],
                    ended: false,
                    reset_now: false,
                })
            })
            .collect::<Result<Vec<_>, VectorError>>()?;
        let (no, na, nr) = (
            num_envs * robots * OBS_DIM,
            num_envs * robots * ACT_DIM,
            num_envs * robots,
        );
        Ok(Self {
            slots,
            pool,
            autoreset,
            robots,
            actions: vec![0.0; na],
            obs: vec![0.0; no],
            final_obs: vec![0.0; no],
            rewards: vec![0.0; nr],
            terminated: vec![false; nr],
            truncated: vec![false; nr],
        })
    }

    /// Envs.
    pub fn num_envs(&self) -> usize {
        self.slots.len()
    }

    /// Robots per env.
    pub fn robots(&self) -> usize {
        self.robots
    }

    /// The autoreset rule.
    pub fn autoreset(&self) -> Autoreset {
        self.autoreset
    }

    /// Threads of the pool.
    pub fn threads(&self) -> usize {
        self.pool.current_num_threads()
    }

    /// Env `i`.
    pub fn env(&self, i: usize) -> Option<&Env> {
        self.slots.get(i).map(|s| &s.env)
    }

    /// Observations after the last reset or step, `(num_envs, robots, OBS_DIM)`
    /// row-major.
    pub fn obs(&self) -> &[f32] {
        &self.obs
    }

    /// With [`Autoreset::SameStep`], the last observations of the envs whose episode the
    /// last step ended (see [`Self::reset_now`]); zeros for the others.
    pub fn final_obs(&self) -> &[f32] {
        &self.final_obs
    }

    /// Rewards of the last step, `(num_envs, robots)`.
    pub fn rewards(&self) -> &[f64] {
        &self.rewards
    }

    /// Terminations of the last step, `(num_envs, robots)`.
    pub fn terminated(&self) -> &[bool] {
        &self.terminated
    }

    /// Truncations of the last step, `(num_envs, robots)`.
    pub fn truncated(&self) -> &[bool] {
        &self.truncated
    }

    /// Per env, whether the last call reset it (at a step: next-step autoreset of an env
    /// ended before, or same-step autoreset of one ended in it).
    pub fn reset_now(&self) -> impl Iterator<Item = bool> + '_ {
        self.slots.iter().map(|s| s.reset_now)
    }

    /// Per env, whether its episode has ended and it has not been reset since.
    pub fn ended(&self) -> impl Iterator<Item = bool> + '_ {
        self.slots.iter().map(|s| s.ended)
    }

    /// Resets the envs (those of `mask` when given, one flag per env) with `seeds`, on
    /// the pool; the observations of the others stay.
    pub fn reset(&mut self, seeds: &Seeds, mask: Option<&[bool]>) -> Result<(), VectorError> {
        let n = self.slots.len();
        if let Some(m) = mask
            && m.len() != n
        {
            return Err(VectorError::Spec {
                field: "reset_mask",
                message: format!("{} flags: expected one per env ({n})", m.len()),
            });
        }
        if let Seeds::PerEnv(s) = seeds
            && s.len() != n
        {
            return Err(VectorError::Spec {
                field: "seed",
                message: format!("{} seeds: expected one per env ({n})", s.len()),
            });
        }
        let per_obs = self.robots * OBS_DIM;
        let (slots, obs) = (&mut self.slots, &mut self.obs);
        self.pool.install(|| {
            slots
                .par_iter_mut()
                .zip(obs.par_chunks_mut(per_obs))
                .enumerate()
                .try_for_each(|(i, (slot, o))| {
                    slot.reset_now = false;
                    if mask.is_some_and(|m| !m[i]) {
                        return Ok::<(), VectorError>(());
                    }
                    let seed = match seeds {
                        Seeds::Next => None,
                        Seeds::Master(m) => Some(env_seed(*m, i as u64)),
                        Seeds::PerEnv(s) => Some(s[i]),
                    };
                    slot.env.reset(seed)?;
                    slot.env.observe(o);
                    slot.outcome = Outcome::default();
                    slot.rewards.fill(0.0);
                    slot.ended = false;
                    Ok(())
                })
        })?;
        self.fill_outcomes();
        Ok(())
    }

    /// One step of every env with `actions`, `(num_envs, robots, ACT_DIM)` row-major,
    /// on the pool. Every action is checked first: a refused one (or, with autoreset
    /// disabled, an env whose episode has ended) steps no env.
    pub fn step(&mut self, actions: &[f64]) -> Result<(), VectorError> {
        self.check_actions(actions)?;
        let per_act = self.robots * ACT_DIM;
        let per_obs = self.robots * OBS_DIM;
        let mode = self.autoreset;
        let (slots, acts, obs, fin) = (
            &mut self.slots,
            &self.actions,
            &mut self.obs,
            &mut self.final_obs,
        );
        if slots.len() == 1 || self.pool.current_num_threads() == 1 {
            // Nothing to share out: handing the work to a pool thread and waiting for it
            // would cost more than a small env's step.
            slots
                .iter_mut()
                .zip(acts.chunks(per_act))
                .zip(obs.chunks_mut(per_obs).zip(fin.chunks_mut(per_obs)))
                .try_for_each(|((slot, a), (o, f))| step_slot(slot, mode, a, o, f))?;
        } else {
            self.pool.install(|| {
                slots
                    .par_iter_mut()
                    .zip(acts.par_chunks(per_act))
                    .zip(obs.par_chunks_mut(per_obs).zip(fin.par_chunks_mut(per_obs)))
                    .try_for_each(|((slot, a), (o, f))| step_slot(slot, mode, a, o, f))
            })?;
        }
        self.fill_outcomes();
        Ok(())
    }

    /// Checks that every env may step and copies `actions` into the action buffer, each
    /// checked (and clipped) before anything moves, so a refused one steps nothing.
    fn check_actions(&mut self, actions: &[f64]) -> Result<(), VectorError> {
        let n = self.slots.len();
        let per_act = self.robots * ACT_DIM;
        if actions.len() != n * per_act {
            return Err(VectorError::Spec {
                field: "actions",
                message: format!(
                    "{} values: expected num_envs x robots x {ACT_DIM} = {n} x {} x {ACT_DIM}",
                    actions.len(),
                    self.robots
                ),
            });
        }
        for (i, slot) in self.slots.iter().enumerate() {
            if slot.env.episode().is_none() {
                return Err(VectorError::NotReady(format!(
                    "step: env {i} has not been reset: call reset() first"
                )));
            }
            if self.autoreset == Autoreset::Disabled && slot.ended {
                return Err(VectorError::NotReady(format!(
                    "step: env {i}'s episode has ended and autoreset is disabled: reset it \
                     (reset with a mask) first"
                )));
            }
        }
        for (i, (slot, (row, out))) in self
            .slots
            .iter()
            .zip(
                actions
                    .chunks_exact(per_act)
                    .zip(self.actions.chunks_exact_mut(per_act)),
            )
            .enumerate()
        {
            let Some(e) = slot.env.episode() else {
                continue;
            };
            if self.autoreset == Autoreset::NextStep && slot.ended {
                // Reset instead of stepped: its actions are not used.
                continue;
            }
            for (r, (a, o)) in row
                .chunks_exact(ACT_DIM)
                .zip(out.chunks_exact_mut(ACT_DIM))
                .enumerate()
            {
                let c = check_action(r, [a[0], a[1], a[2]], e.max_speed, e.spec.out_of_range)
                    .map_err(|source| VectorError::Action {
                        env: Some(i),
                        source,
                    })?;
                o.copy_from_slice(&c);
            }
        }
        Ok(())
    }

    /// The per-robot reward and flag buffers from each env's outcome.
    fn fill_outcomes(&mut self) {
        let r = self.robots;
        for (i, slot) in self.slots.iter().enumerate() {
            let span = i * r..(i + 1) * r;
            self.rewards[span.clone()].copy_from_slice(&slot.rewards);
            self.terminated[span.clone()].fill(slot.outcome.terminated);
            self.truncated[span].fill(slot.outcome.truncated);
        }
    }
}

/// One env's part of [`VectorEnv::step`].
fn step_slot(
    slot: &mut Slot,
    mode: Autoreset,
    actions: &[f64],
    obs: &mut [f32],
    final_obs: &mut [f32],
) -> Result<(), VectorError> {
    slot.reset_now = false;
    if mode == Autoreset::NextStep && slot.ended {
        slot.env.reset(None)?;
        slot.env.observe(obs);
        slot.outcome = Outcome::default();
        slot.rewards.fill(0.0);
        slot.ended = false;
        slot.reset_now = true;
        return Ok(());
    }
    slot.outcome = slot.env.step(actions)?;
    if let Some(e) = slot.env.episode() {
        slot.rewards.copy_from_slice(e.rewards());
    }
    slot.ended = slot.outcome.ended();
    if mode == Autoreset::SameStep && slot.ended {
        slot.env.observe(final_obs);
        slot.env.reset(None)?;
        slot.ended = false;
        slot.reset_now = true;
    }
    slot.env.observe(obs);
    Ok(())
}

#[cfg(test)]
mod tests;
