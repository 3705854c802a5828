//! The Pebbles controller (paper section V): sensor readings in, a motion command out,
//! one call per control tick (5 Hz), with no simulator attached — so the same code can
//! drive a real robot, a user's simulator, ant-sim's physics or a Python loop.
//!
//! # Frame and angles
//! Robot frame: x forward, y to the left, origin at the body centre, lengths in metres.
//! Every angle is in radians, counter-clockwise positive (to the left), wrapped into
//! (−π, π] — except where a name ends in `_degrees` (still counter-clockwise positive).
//! The paper counts angles "to the right" as positive in its table; [`angle`] converts.
//!
//! # Pieces
//! - [`obstacle_avoidance`]: six IR rangers, one weighted vector each (V-A), and the
//!   [`SensorLayout`](obstacle_avoidance::SensorLayout) saying where they sit.
//! - [`trail_avoidance`]: the trail-avoidance vector and its decaying angle (V-B).
//! - [`trail_field`]: the simulated Pebbles' 2-D trail-sensor field and its steering rule
//!   (VII–VIII).
//! - [`combination`]: the weighted average and the command it gives (V-C).
//! - [`bump`]: backing away after a bump (V).
//! - [`pebbles`]: the controller that puts them together, and its parameters.
//! - [`baseline`]: the no-trail comparison of section VI-A.
//! - [`drive`]: command to track speeds, shared by simulator and robot.
//! - [`vector`], [`angle`]: the tiny [`Vec2`] and the angle conventions.
//!
//! # One tick
//! ```
//! use ant_core::controller::{Controller, Pebbles, PebblesParams, Readings};
//! use ant_core::controller::drive::Chassis;
//! use ant_core::controller::obstacle_avoidance::Ir;
//!
//! let mut pebbles = Pebbles::new(PebblesParams::default())?;
//! let mut readings = Readings::default();
//! readings.ir[Ir::Left.index()] = Some(0.1); // a wall 10 cm to the left
//! readings.right_trail = 1; // and an old trail under the right proximeters
//! let command = pebbles.tick(&readings);
//! assert!(command.heading < 0.0); // the wall wins: turn right
//! assert!(command.speed > 0.0 && !command.reverse);
//! // The chassis is the robot's own: the simulator takes it from its robot parameters.
//! let chassis = Chassis { track_gauge: 0.25, max_track_speed: 0.3 };
//! let tracks = pebbles.params().drive.track_speeds(&command, &chassis);
//! assert!(tracks.left > tracks.right);
//! # Ok::<(), ant_core::CoreError>(())
//! ```

pub mod angle;
pub mod baseline;
pub mod bump;
pub mod combination;
pub mod drive;
pub mod obstacle_avoidance;
pub mod pebbles;
pub mod trail_avoidance;
pub mod trail_field;
pub mod vector;

pub use baseline::Baseline;
pub use bump::Bump;
pub use pebbles::{Pebbles, PebblesParams, Vectors};
pub use trail_field::FieldReading;
pub use vector::Vec2;

use crate::CoreError;
use serde::{Deserialize, Serialize};

/// Control ticks per second: Pebbles reads its trail sensors "approximately every five
/// times a second" (paper IV), and the controller runs at that rate.
pub const CONTROL_HZ: f64 = 5.0;

/// What the robot senses in one control tick.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Readings {
    /// Distance to the obstacle each IR ranger senses, metres from the sensor, indexed by
    /// [`Ir`](obstacle_avoidance::Ir); `None` if nothing is within range. NaN counts as
    /// `None`; zero and negative values count as the minimum distance.
    pub ir: [Option<f64>; 6],
    /// Left-array proximeters that sensed a trail since the last tick (0..=4; more counts
    /// as 4).
    pub left_trail: u8,
    /// Right-array proximeters that sensed a trail since the last tick (0..=4).
    pub right_trail: u8,
    /// A bump since the last tick, if any.
    pub bump: Option<Bump>,
    /// What a trail-sensor field read instead of proximeters (the simulated Pebbles of
    /// sections VII–VIII), if the robot has one: trail avoidance then follows
    /// [`trail_field::steer`] and ignores `left_trail` and `right_trail`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub field: Option<FieldReading>,
}

impl Readings {
    /// These readings with the trail counts taken from the eight proximeters.
    pub fn with_proximeters(self, left: [bool; 4], right: [bool; 4]) -> Self {
        Self {
            left_trail: trail_avoidance::sensing(&left),
            right_trail: trail_avoidance::sensing(&right),
            ..self
        }
    }
}

/// What the controller asks the robot to do until the next tick.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Command {
    /// Direction to turn the nose towards, radians relative to the robot,
    /// counter-clockwise positive, in (−π, π].
    pub heading: f64,
    /// Speed, m/s, in `[0, max_speed]`.
    pub speed: f64,
    /// Move backwards (bump recovery): the robot backs off at `speed` while turning
    /// towards `heading`. Navigation commands are always forward.
    pub reverse: bool,
}

/// A controller: one call per control tick. Implemented by [`Pebbles`] and
/// [`Baseline`], so that a simulator can hold either as `Box<dyn Controller>`.
pub trait Controller {
    /// The command for this tick's `readings`.
    fn tick(&mut self, readings: &Readings) -> Command;
    /// Back to the start state (as after construction).
    fn reset(&mut self);
}

/// `Ok` if `value` is finite and `ok`, else the out-of-range error naming `name`.
pub(crate) fn check(
    name: &'static str,
    value: f64,
    ok: bool,
    range: &'static str,
) -> Result<(), CoreError> {
    if ok && value.is_finite() {
        Ok(())
    } else {
        Err(CoreError::OutOfRange {
            name,
            value: value.to_string(),
            range,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn proximeter_booleans_count() {
        let r = Readings::default()
            .with_proximeters([true, true, false, false], [false, false, false, true]);
        assert_eq!((r.left_trail, r.right_trail), (2, 1));
    }

    #[test]
    fn either_controller_behind_the_trait() {
        let mut controllers: Vec<Box<dyn Controller>> =
            vec![Box::new(Pebbles::default()), Box::new(Baseline::default())];
        let r = Readings {
            left_trail: 1,
            ..Default::default()
        };
        let headings: Vec<f64> = controllers.iter_mut().map(|c| c.tick(&r).heading).collect();
        assert!(headings[0] < 0.0); // Pebbles turns right, away from the left trail
        assert_eq!(headings[1], 0.0); // the baseline ignores trails
    }
}
