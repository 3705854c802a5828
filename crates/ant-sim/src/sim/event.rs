//! What a run reports while it goes — events, the recorder that watches every step —
//! and when [`Simulation::run_until`] stops.

use super::{RobotId, Simulation};
use crate::geometry::Pose;
use crate::world::World;
use crate::world::schema::FaultSpec;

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
