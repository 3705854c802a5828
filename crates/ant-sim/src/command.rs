//! Every run-time change as plain data: a [`Command`].
//! [`Simulation::apply`](crate::sim::Simulation::apply) is the only way
//! to change a running simulation; each applied command becomes an event
//! ([`EventKind::Command`](crate::sim::EventKind::Command)) with its step, so a run is its
//! [`Scenario`](crate::scenario::Scenario) plus the commands in its events, and replaying
//! them at their steps rebuilds it exactly.
//!
//! Commands are checked before anything changes, with the same ranges as the world file
//! ([`crate::fault::check`]); a refused command changes nothing and leaves no event.
//!
//! ```
//! use ant_sim::command::Command;
//! let c: Command = serde_json::from_str(r#"{"command": "set_speed_factor", "factor": 0.5}"#).unwrap();
//! assert_eq!(c, Command::SetSpeedFactor { factor: 0.5 });
//! ```

use ant_core::controller::PebblesParams;
use serde::{Deserialize, Serialize};

use crate::field::FieldError;
use crate::robot::RobotId;
use crate::schema::{ControllerKind, FaultSpec, RobotStart};

/// Fastest speed factor a command may set (robots 10 times as fast as commanded).
pub const MAX_SPEED_FACTOR: f64 = 10.0;

/// Largest weight, gain, speed or vector length a controller parameter may take: far
/// beyond any that steers a robot differently (the tracks' top speed clamps every
/// command), and small enough that the controller's sums and products of them stay
/// finite (two weights of 1e308 made the combined vector NaN).
pub const MAX_CONTROLLER_SCALE: f64 = 1e6;

/// The checks the controller's own `validate` leaves out, the same for a world file's
/// `[controller]` table and a command's `params` (`path`: `controller` or `params`):
/// `tick_hz` must be the rate the simulation runs the controller at
/// ([`CONTROL_HZ`](ant_core::controller::CONTROL_HZ)), as any other value would only
/// stretch the bump recovery; unbounded scales at most [`MAX_CONTROLLER_SCALE`].
pub fn check_controller(p: &PebblesParams, path: &str) -> Result<(), FieldError> {
    let hz = ant_core::controller::CONTROL_HZ;
    if p.tick_hz != hz {
        let f = format!("{path}.tick_hz");
        return Err(FieldError::new(
            &f,
            format!(
                "{f} = {} is out of range: the simulation runs the controller at {hz} Hz, \
                 so expected {hz} (or leave it out)",
                crate::field::short(p.tick_hz)
            ),
        ));
    }
    let w = &p.obstacle.weights;
    let scales = [
        ("obstacle_weight", p.obstacle_weight),
        ("trail_weight", p.trail_weight),
        ("speed_gain", p.speed_gain),
        ("max_speed", p.max_speed),
        ("obstacle.proportionality", p.obstacle.proportionality),
        ("obstacle.min_distance", p.obstacle.min_distance),
        ("trail.vector_length", p.trail.vector_length),
        ("bump.speed", p.bump.speed),
        ("drive.turn_gain", p.drive.turn_gain),
        ("drive.max_turn_rate", p.drive.max_turn_rate),
    ];
    for (name, v) in scales
        .into_iter()
        .chain(w.to_array().into_iter().enumerate().map(|(i, v)| {
            // Named as the controller's own checks name them.
            (IR_WEIGHTS[i], v)
        }))
    {
        crate::field::at_most(
            &format!("{path}.{name}"),
            v,
            MAX_CONTROLLER_SCALE,
            "MAX_CONTROLLER_SCALE",
        )?;
    }
    Ok(())
}

/// The IR weights' names, in `IrWeights::to_array` order.
const IR_WEIGHTS: [&str; 6] = [
    "obstacle.weights.front",
    "obstacle.weights.front_left",
    "obstacle.weights.front_right",
    "obstacle.weights.left",
    "obstacle.weights.right",
    "obstacle.weights.rear",
];

/// One run-time change.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "command", rename_all = "snake_case", deny_unknown_fields)]
pub enum Command {
    /// Apply a fault now (its trigger is ignored).
    InjectFault {
        /// The fault.
        fault: FaultSpec,
    },
    /// Schedule a fault for its own trigger (a time or a covered fraction).
    ScheduleFault {
        /// The fault.
        fault: FaultSpec,
    },
    /// Add a robot at a pose (heading in degrees, as in world files), or at a random
    /// free pose among the reachable ones when `at` is omitted.
    AddRobot {
        /// Where; omitted = a random free pose.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        at: Option<RobotStart>,
    },
    /// Remove a robot; its trails stay.
    RemoveRobot {
        /// Which robot.
        robot: u32,
    },
    /// Scale every robot's track speeds (0 ..= [`MAX_SPEED_FACTOR`]; 1 = as commanded).
    SetSpeedFactor {
        /// The factor.
        factor: f64,
    },
    /// Give one robot (or every robot) another controller from its next control tick,
    /// with the run's controller parameters or with `params`. The IR layout and the
    /// command-to-tracks mapping stay the run's.
    SetController {
        /// Which robot; omitted = every robot in the run.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        robot: Option<u32>,
        /// The controller.
        controller: ControllerKind,
        /// Its parameters; omitted = the run's `[controller]` table.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        params: Option<Box<PebblesParams>>,
    },
    /// Drive one robot with a motion command from the next physics step on, as if its
    /// controller had just answered: the action of a controller outside the simulation.
    /// A robot under an [`External`](ControllerKind::External) controller keeps it until
    /// the next; any other controller's next tick replaces it.
    Drive {
        /// Which robot.
        robot: u32,
        /// Direction to turn the nose towards, radians relative to the robot.
        heading: f64,
        /// Speed, m/s (the tracks' limits apply).
        speed: f64,
        /// Back off instead of going forward.
        #[serde(default, skip_serializing_if = "std::ops::Not::not")]
        reverse: bool,
        /// Held for the robot's next control tick instead of driving it from the next
        /// step: how an attached controller's answer at a tick is recorded (at the step
        /// before that tick's step), so a replay's external controller gives it there.
        /// A robot under its own controller ignores it.
        #[serde(default, skip_serializing_if = "std::ops::Not::not")]
        at_tick: bool,
    },
    /// Set every trail cell of every raster to `darkness` (0 ..= 1): 1 saturates the
    /// terrain, as the paper did to measure a random walk's cover time; 0 clears it.
    FillTrails {
        /// The darkness.
        darkness: f64,
    },
}

impl std::fmt::Display for Command {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::InjectFault { fault } => {
                write!(f, "inject {}", crate::schema::fault_name(fault))
            }
            Self::ScheduleFault { fault } => {
                write!(f, "schedule {}", crate::schema::fault_name(fault))
            }
            Self::AddRobot { at: Some(p) } => {
                write!(
                    f,
                    "add a robot at ({}, {}), heading {}°",
                    p.x, p.y, p.heading
                )
            }
            Self::AddRobot { at: None } => write!(f, "add a robot at a random free pose"),
            Self::RemoveRobot { robot } => write!(f, "remove robot {robot}"),
            Self::SetSpeedFactor { factor } => write!(f, "speed factor {factor}"),
            Self::SetController {
                robot, controller, ..
            } => {
                let kind = controller.name();
                match robot {
                    Some(r) => write!(f, "robot {r} controller {kind}"),
                    None => write!(f, "every robot's controller {kind}"),
                }
            }
            Self::Drive {
                robot,
                heading,
                speed,
                reverse,
                at_tick,
            } => write!(
                f,
                "drive robot {robot}: heading {heading} rad, speed {speed} m/s{}{}",
                if *reverse { ", reverse" } else { "" },
                if *at_tick { ", at its next tick" } else { "" }
            ),
            Self::FillTrails { darkness } => write!(f, "fill trails to darkness {darkness}"),
        }
    }
}

/// What an applied command did, beyond its event.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Applied {
    /// The change is made.
    Done,
    /// A robot was added, with this id.
    RobotAdded(RobotId),
    /// The fault waits for its trigger.
    Scheduled,
    /// The fault was applied now, or skipped (see its event).
    FaultApplied {
        /// Whether it was skipped (no free pose for a kidnap, nothing to erase).
        skipped: bool,
    },
}

/// Why a command was refused (nothing changed).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CommandError {
    /// A field is out of its range.
    #[error("{0}")]
    Field(#[from] FieldError),
    /// No robot has this id (never existed or was removed).
    #[error("no robot {0}: expected the id of a robot in the run")]
    UnknownRobot(u32),
    /// A pose given for a new robot is not free, or no free pose was found.
    #[error("{0}")]
    NoFreePose(String),
    /// Controller parameters out of range.
    #[error("{0}")]
    Params(String),
}
