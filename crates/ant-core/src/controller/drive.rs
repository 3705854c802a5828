//! From a [`Command`] to what a tracked (differential-drive) robot's motors need: a body
//! velocity or two track speeds. One mapping, shared by the simulator and a real robot,
//! so that a calibrated controller behaves the same on both.
//!
//! The paper says only that Pebbles "moves in the direction of the resulting vector with
//! a speed that is proportional to the length of this vector" (V-C); how a tracked robot
//! turns towards that direction is ours: a proportional turn, with forward speed scaled
//! by the cosine of the heading so that Pebbles turns on the spot towards a direction
//! behind it instead of driving into the wall it is avoiding.

use super::Command;
use super::check;
use crate::CoreError;
use serde::{Deserialize, Serialize};

/// Default turn rate per radian of heading, 1/s: a 34-degree heading turns at about
/// 0.6 rad/s, 7° per 5 Hz tick, so a turn stops within a few degrees of where the sensor
/// that caused it stops seeing (a tracked base skids when it turns and is slow to turn).
/// Calibrated in the 2 × 2.5 m arena with the obstacle `proportionality` (0.3), the
/// 0.2 m IR range, the forward-looking side rangers, track slip 0.03 and trail misses
/// 0.05 (worlds/README.md, "Calibration: side rangers, slip and misses"): 0.75 gave a
/// first cover time of 433 s, 1.0 gave 328 s (paper 320 s); with misses 0.1, 1.0 and 1.25
/// gave 327 and 299 s. A gain of 2.0 overshoots a wall's direction by up to 23° per tick
/// (the no-trail robot bounces across the arena) and 0.5 turns too slowly to steer by
/// trails.
pub const DEFAULT_TURN_GAIN: f64 = 1.0;
/// Default largest turn rate, rad/s (about 115 degrees/s). To be calibrated.
pub const DEFAULT_MAX_TURN_RATE: f64 = 2.0;

/// What the drive mapping must know of the robot it drives: the physical chassis. The
/// simulator builds it from its robot parameters (`robot.track_gauge`,
/// `robot.max_track_speed` in a world file), a real robot from its own measurements, so
/// that each number has one source.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Chassis {
    /// Distance between the two tracks' centre lines, metres; `> 0`.
    pub track_gauge: f64,
    /// Top speed of either track, m/s; `> 0`.
    pub max_track_speed: f64,
}

/// Parameters of the command-to-motors mapping.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DriveParams {
    /// Turn rate per radian of heading, 1/s ([`DEFAULT_TURN_GAIN`]); `>= 0`.
    pub turn_gain: f64,
    /// Turn-rate limit, rad/s ([`DEFAULT_MAX_TURN_RATE`]); `>= 0`.
    pub max_turn_rate: f64,
    /// Scale forward speed by `max(cos heading, 0)` (default `true`); if `false`, the
    /// robot drives at the commanded speed whatever its heading.
    pub cosine_slowdown: bool,
}

impl Default for DriveParams {
    fn default() -> Self {
        Self {
            turn_gain: DEFAULT_TURN_GAIN,
            max_turn_rate: DEFAULT_MAX_TURN_RATE,
            cosine_slowdown: true,
        }
    }
}

/// Body velocity: forward speed and turn rate.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct BodyVelocity {
    /// m/s along the robot's x axis; negative when backing away after a bump.
    pub forward: f64,
    /// rad/s, counter-clockwise positive.
    pub turn_rate: f64,
}

/// Ground speeds of the two tracks, m/s, positive forward.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct TrackSpeeds {
    /// Left track.
    pub left: f64,
    /// Right track.
    pub right: f64,
}

impl DriveParams {
    /// Checks every field against its documented range.
    pub fn validate(&self) -> Result<(), CoreError> {
        let g = self.turn_gain;
        check("drive.turn_gain", g, g >= 0.0, ">= 0")?;
        let r = self.max_turn_rate;
        check("drive.max_turn_rate", r, r >= 0.0, ">= 0")
    }

    /// Track speeds of `chassis` for `command`: turn rate `turn_gain × heading` (limited
    /// to `max_turn_rate`), forward speed `speed` (times `max(cos heading, 0)` with
    /// `cosine_slowdown`, negated when `reverse`), then both tracks scaled down together
    /// if either exceeds the chassis' top speed, which keeps the path's curvature.
    pub fn track_speeds(&self, command: &Command, chassis: &Chassis) -> TrackSpeeds {
        let turn_rate =
            (self.turn_gain * command.heading).clamp(-self.max_turn_rate, self.max_turn_rate);
        let forward = if command.reverse {
            -command.speed
        } else if self.cosine_slowdown {
            command.speed * command.heading.cos().max(0.0)
        } else {
            command.speed
        };
        let half = 0.5 * turn_rate * chassis.track_gauge;
        let (left, right) = (forward - half, forward + half);
        let fastest = left.abs().max(right.abs());
        let k = if fastest > chassis.max_track_speed {
            chassis.max_track_speed / fastest
        } else {
            1.0
        };
        TrackSpeeds {
            left: left * k,
            right: right * k,
        }
    }

    /// The body velocity the [`track_speeds`](Self::track_speeds) produce.
    pub fn body_velocity(&self, command: &Command, chassis: &Chassis) -> BodyVelocity {
        let t = self.track_speeds(command, chassis);
        BodyVelocity {
            forward: 0.5 * (t.left + t.right),
            turn_rate: (t.right - t.left) / chassis.track_gauge,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// Pebbles' chassis as the simulator's defaults describe it.
    const PEBBLES: Chassis = Chassis {
        track_gauge: 0.25,
        max_track_speed: 0.3,
    };
    /// A chassis whose tracks never limit.
    const UNLIMITED: Chassis = Chassis {
        track_gauge: 0.25,
        max_track_speed: 10.0,
    };

    fn cmd(heading: f64, speed: f64, reverse: bool) -> Command {
        Command {
            heading,
            speed,
            reverse,
        }
    }

    #[test]
    fn straight_ahead_drives_both_tracks_equally() {
        let d = DriveParams::default();
        assert_eq!(
            d.track_speeds(&cmd(0.0, 0.2, false), &PEBBLES),
            TrackSpeeds {
                left: 0.2,
                right: 0.2
            }
        );
        assert_eq!(
            d.body_velocity(&cmd(0.0, 0.2, false), &PEBBLES),
            BodyVelocity {
                forward: 0.2,
                turn_rate: 0.0
            }
        );
    }

    #[test]
    fn a_left_heading_turns_left_and_slows_by_the_cosine() {
        let d = DriveParams::default();
        let h = 0.3;
        let b = d.body_velocity(&cmd(h, 0.1, false), &PEBBLES);
        assert!((b.turn_rate - DEFAULT_TURN_GAIN * h).abs() < 1e-12);
        assert!((b.forward - 0.1 * h.cos()).abs() < 1e-12);
        let t = d.track_speeds(&cmd(h, 0.1, false), &PEBBLES);
        assert!(t.right > t.left);
    }

    #[test]
    fn a_heading_behind_turns_on_the_spot_at_the_limit() {
        let d = DriveParams::default();
        let b = d.body_velocity(&cmd(PI, 0.2, false), &PEBBLES);
        assert_eq!(b.forward, 0.0);
        assert!((b.turn_rate - DEFAULT_MAX_TURN_RATE).abs() < 1e-12);
        let b = d.body_velocity(&cmd(-3.0, 0.2, false), &PEBBLES);
        assert!((b.turn_rate + DEFAULT_MAX_TURN_RATE).abs() < 1e-12);
    }

    #[test]
    fn reverse_backs_off() {
        let d = DriveParams::default();
        let b = d.body_velocity(&cmd(0.0, 0.1, true), &PEBBLES);
        assert_eq!(
            b,
            BodyVelocity {
                forward: -0.1,
                turn_rate: 0.0
            }
        );
        let without = DriveParams {
            cosine_slowdown: false,
            ..d
        };
        let b = without.body_velocity(&cmd(PI, 0.1, false), &UNLIMITED);
        assert!((b.forward - 0.1).abs() < 1e-15);
    }

    #[test]
    fn track_limit_keeps_the_curvature() {
        let d = DriveParams::default();
        let slow = Chassis {
            max_track_speed: 0.2,
            ..PEBBLES
        };
        let c = cmd(0.5, 0.25, false);
        let (t, u) = (d.track_speeds(&c, &slow), d.track_speeds(&c, &UNLIMITED));
        assert!((t.left.abs().max(t.right.abs()) - 0.2).abs() < 1e-12);
        assert!((t.left / t.right - u.left / u.right).abs() < 1e-12);
    }

    #[test]
    fn rejects_bad_parameters() {
        let d = DriveParams {
            max_turn_rate: -1.0,
            ..Default::default()
        };
        assert_eq!(
            d.validate().unwrap_err().to_string(),
            "drive.max_turn_rate = -1 is out of range: expected >= 0"
        );
        assert!(
            DriveParams {
                turn_gain: f64::INFINITY,
                ..Default::default()
            }
            .validate()
            .is_err()
        );
    }
}
