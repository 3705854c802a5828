//! The simulated Pebbles III: its body, tracks and infrared rangers, as parameters.
//!
//! The paper (section IV) describes Pebbles III qualitatively — tracked, six infrared
//! obstacle sensors (front, front-left, front-right, left, right, rear), bump sensors, a
//! thick black pen under the front centre of the body — and gives almost no numbers. Every
//! number here is therefore a parameter with its value and the reason for it next to it;
//! the speed, the turn dynamics and the sensor range are the ones to calibrate against the
//! paper's cover times (`antcov experiment regular`), not constants to trust.
//!
//! Body frame: x forward, y left, origin at the centre of the footprint.
//!
//! One source for each number: the track gauge and top speed here are also what the
//! controller's drive mapping works with ([`RobotParams::chassis`]). Where the six rangers
//! sit belongs to the controller (`ant_core::controller`'s `SensorLayout`, which a real
//! robot's software would hold too); the simulator casts its rays from that layout, and a
//! world that resizes the body but keeps the default layout gets it moved onto the new
//! body. The pen and the trail proximeters are placed by the trail model's parameters
//! (`trail::PenParams`, `trail::ProximeterParams`), which are validated against this
//! body. What is here is the physical robot: its body, how fast its tracks can go, and
//! how its rangers measure.

use ant_core::CoreError;
use ant_core::controller::drive::Chassis;
use ant_core::rng::{self, Rng};
use serde::{Deserialize, Serialize};

/// Default body length along the heading, metres. The journal version of the paper gives
/// Pebbles' size as 41 cm; a tracked base is longer than wide, so that is the length.
pub const DEFAULT_LENGTH: f64 = 0.41;
/// Default body width across the tracks, metres: about 30 cm from the photographs
/// (paper Figure 2), which with the 41 cm length gives a 0.30 × 0.41 m footprint.
pub const DEFAULT_WIDTH: f64 = 0.30;
/// Default corner radius of the footprint, metres. Pebbles' corners are rounded; a sharp
/// rectangle pushed flat into a wall by the solver cannot turn away, a rounded one can.
pub const DEFAULT_CORNER_RADIUS: f64 = 0.04;
/// Default mass, kilograms: a small tracked base with two 7.2 V NiCd packs. Only matters
/// when robots push each other.
pub const DEFAULT_MASS: f64 = 3.0;
/// Default top speed of each track, m/s. The paper gives no speed. The controller cruises
/// at about 0.2 m/s (crossing the 2.5 m arena in about 12 s, typical of small tracked
/// bases of the time), which leaves a track 0.1 m/s to turn with at full speed; the
/// controller's drive mapping scales commands to this same limit. To be
/// calibrated, with the controller's speeds, against the paper's 320 s first cover time.
pub const DEFAULT_MAX_TRACK_SPEED: f64 = 0.3;
/// Default distance between the two tracks' centre lines, metres: the 0.30 m body less
/// one track width (about 5 cm); the controller's drive mapping uses the same number. With the
/// top track speed this allows an in-place turn of 2 · 0.3 / 0.25 = 2.4 rad/s.
pub const DEFAULT_TRACK_GAUGE: f64 = 0.25;
/// Default track acceleration limit, m/s²: a track reaches top speed from rest in 0.2 s,
/// one control period; it keeps the motion from jumping between control ticks.
pub const DEFAULT_MAX_ACCEL: f64 = 1.0;
/// Default track slip: the relative standard deviation of each track's ground speed about
/// its belt speed ([`TrackSlip`]). The paper gives none. Driving straight at 0.2 m/s, 0.03
/// spreads the heading by 2.3e-4 rad²/s (a robot runs a 2.5 m wall within about 3°),
/// little enough that the no-trail robot keeps moving along the walls as the paper's did
/// (64 % covered at 451 s with the forward-looking side rangers; 92 % at 0.2, the
/// previous default). What varies the heading on a saturated terrain is then the trail
/// proximeters' misses ([`crate::trail::ProximeterParams::miss`]), not the tracks.
/// Calibrated with them (seed 1, tables in worlds/README.md, "Calibration: track slip"
/// and "Calibration: side rangers, slip and misses"): at 0.2 every regular trial
/// finished but the no-trail robot wandered over the arena; at 0 with misses 0.1 the
/// no-trail share was the same as at 0.03 (62 %). Not 0, because a tracked base that
/// steers by skidding is never slip-free; 0.03 is about the most that keeps the heading
/// within 3° along the arena's 2.5 m wall.
pub const DEFAULT_TRACK_SLIP: f64 = 0.03;
/// Seconds between two draws of a track's slip: one control period (paper IV: about five
/// control ticks a second). What the heading feels is the product of the slip variance and
/// this interval ([`RobotParams::heading_diffusion`]); any interval short against the
/// controller's turns (seconds) behaves the same for the same product, so it is fixed here
/// rather than being a second knob, and only [`RobotParams::track_slip`] is calibrated.
pub const SLIP_INTERVAL: f64 = 0.2;
/// Largest valid [`RobotParams::track_slip`]: a track whose ground speed varies by more than
/// half its belt speed is skidding, not driving; beyond it the clamp of the slip factor to
/// `0..=2` (a track cannot be pushed backwards by slip) would change the distribution.
pub const MAX_TRACK_SLIP: f64 = 0.5;
/// Default track bias: how much faster the right track rolls than the left for the same
/// belt speed, relative to the belt speed ([`RobotParams::track_bias`]). The paper gives
/// none, and zero keeps the runs as calibrated. It was probed as the cause of the paper's
/// no-trail robot "moving along the walls" (table in worlds/README.md, "Track bias"): a
/// bias towards the wall does hold the robot to it, but only at 20 % (-0.2, with the
/// track slip of 0.2 then: no-trail coverage at 451 s 83 % instead of 92 %), and there
/// the regular arena's cover times stop rising over coverages (coverage 3 / coverage 1 =
/// 1.03, paper 1.53). So it stays a parameter for studies of mismatched tracks, not a
/// default.
pub const DEFAULT_TRACK_BIAS: f64 = 0.0;
/// Largest valid |[`RobotParams::track_bias`]|: a robot whose tracks differ by a fifth
/// drives in a circle of five gauges' radius, more a fault than a tolerance.
pub const MAX_TRACK_BIAS: f64 = 0.2;

/// Default shortest distance an infrared ranger reports, metres; nearer obstacles read as
/// this distance (triangulating IR rangers of the time were blind closer than ~5-10 cm).
pub const DEFAULT_IR_MIN_RANGE: f64 = 0.05;
/// Default longest distance an infrared ranger senses, metres; beyond it the ranger
/// reports nothing. Pebbles' "infrared proximeters" (paper IV) are short-range proximity
/// sensors, and the range sets how close obstacle avoidance lets the body come to walls.
/// 0.2 m is a calibration, not a number of the paper: in the 2 × 2.5 m arena a longer
/// range holds the body off the walls (at 0.6 m, 0.6-0.9 m off, and the first coverage
/// does not complete) and slows the first coverage (0.25 and 0.3 m: 389 and 374 s against
/// the paper's 320 s); the runs behind these numbers are tabled in worlds/README.md.
pub const DEFAULT_IR_MAX_RANGE: f64 = 0.2;
/// Default standard deviation of the ranging noise, metres (Gaussian, added to the true
/// distance and clamped to the range limits): a centimetre, a few per cent of the range.
pub const DEFAULT_IR_NOISE_STD: f64 = 0.01;
/// Default probability that a ranger misses an obstacle within range on a control tick.
/// Zero: dropout is a fault, switched on by a fault schedule.
pub const DEFAULT_IR_DROPOUT: f64 = 0.0;

/// How the infrared rangers measure (where they sit is the controller's `SensorLayout`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct IrParams {
    /// Nearest reported distance, metres ([`DEFAULT_IR_MIN_RANGE`]).
    pub min_range: f64,
    /// Farthest sensed distance, metres ([`DEFAULT_IR_MAX_RANGE`]).
    pub max_range: f64,
    /// Gaussian ranging noise, metres ([`DEFAULT_IR_NOISE_STD`]).
    pub noise_std: f64,
    /// Probability of missing an obstacle on a tick ([`DEFAULT_IR_DROPOUT`]).
    pub dropout: f64,
}

impl Default for IrParams {
    fn default() -> Self {
        Self {
            min_range: DEFAULT_IR_MIN_RANGE,
            max_range: DEFAULT_IR_MAX_RANGE,
            noise_std: DEFAULT_IR_NOISE_STD,
            dropout: DEFAULT_IR_DROPOUT,
        }
    }
}

/// Everything about the simulated robot's body, drive and obstacle sensors. A world file
/// embeds it as its `[robot]` table; every field has a default.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RobotParams {
    /// Body length along the heading, metres ([`DEFAULT_LENGTH`]).
    pub length: f64,
    /// Body width, metres ([`DEFAULT_WIDTH`]).
    pub width: f64,
    /// Corner radius of the footprint, metres ([`DEFAULT_CORNER_RADIUS`]).
    pub corner_radius: f64,
    /// Mass, kilograms ([`DEFAULT_MASS`]).
    pub mass: f64,
    /// Top speed of each track, m/s ([`DEFAULT_MAX_TRACK_SPEED`]); faster commands are
    /// scaled down on both tracks together, which keeps the curvature.
    pub max_track_speed: f64,
    /// Distance between the track centre lines, metres ([`DEFAULT_TRACK_GAUGE`]).
    pub track_gauge: f64,
    /// Track acceleration limit, m/s² ([`DEFAULT_MAX_ACCEL`]).
    pub max_accel: f64,
    /// Relative standard deviation of each track's ground speed about its belt speed,
    /// redrawn every [`SLIP_INTERVAL`] ([`DEFAULT_TRACK_SLIP`]; valid `0..=0.5`): the
    /// source of heading noise of a tracked robot ([`TrackSlip`]).
    pub track_slip: f64,
    /// How much faster the right track's ground speed is than the left's, relative to the
    /// belt speed, the same on every robot ([`DEFAULT_TRACK_BIAS`]; valid
    /// `-0.2..=0.2`): positive veers left. A robot driving straight at speed v turns at
    /// `v · bias / gauge` rad/s, a circle of radius `gauge / bias`.
    pub track_bias: f64,
    /// The infrared rangers.
    pub ir: IrParams,
}

impl Default for RobotParams {
    fn default() -> Self {
        Self {
            length: DEFAULT_LENGTH,
            width: DEFAULT_WIDTH,
            corner_radius: DEFAULT_CORNER_RADIUS,
            mass: DEFAULT_MASS,
            max_track_speed: DEFAULT_MAX_TRACK_SPEED,
            track_gauge: DEFAULT_TRACK_GAUGE,
            max_accel: DEFAULT_MAX_ACCEL,
            track_slip: DEFAULT_TRACK_SLIP,
            track_bias: DEFAULT_TRACK_BIAS,
            ir: IrParams::default(),
        }
    }
}

/// `Err(OutOfRange)` unless `lo <= value <= hi` (and finite).
fn check(
    name: &'static str,
    value: f64,
    lo: f64,
    hi: f64,
    range: &'static str,
) -> Result<(), CoreError> {
    if value.is_finite() && (lo..=hi).contains(&value) {
        Ok(())
    } else {
        Err(CoreError::OutOfRange {
            name,
            value: value.to_string(),
            range,
        })
    }
}

impl RobotParams {
    /// Half the length of the footprint's diagonal: the radius of the circle the body
    /// sweeps when turning in place.
    pub fn circumradius(&self) -> f64 {
        0.5 * self.length.hypot(self.width)
    }

    /// The chassis as the controller's drive mapping needs it: the same gauge and top
    /// speed the physics uses, so the two cannot disagree.
    pub fn chassis(&self) -> Chassis {
        Chassis {
            track_gauge: self.track_gauge,
            max_track_speed: self.max_track_speed,
        }
    }

    /// The fastest turn in place, rad/s: both tracks at top speed in opposite directions.
    pub fn max_turn_rate(&self) -> f64 {
        2.0 * self.max_track_speed / self.track_gauge
    }

    /// How fast the heading of a robot driving straight at `speed` m/s spreads by track
    /// slip: the variance of its heading grows by this many rad² per second. Over one
    /// [`SLIP_INTERVAL`] τ the heading turns by `speed · (ε_r − ε_l) · τ / gauge`, with the
    /// two slips ε independent of standard deviation σ, so the variance grows at
    /// `2 (speed σ)² τ / gauge²`.
    pub fn heading_diffusion(&self, speed: f64) -> f64 {
        2.0 * (speed * self.track_slip).powi(2) * SLIP_INTERVAL / self.track_gauge.powi(2)
    }

    /// How fast a robot driving straight at `speed` m/s turns by its track bias, rad/s
    /// (counter-clockwise positive): the tracks differ by `speed · bias`.
    pub fn bias_turn_rate(&self, speed: f64) -> f64 {
        speed * self.track_bias / self.track_gauge
    }

    /// Checks every field against its valid range; the error names the field as a world
    /// file spells it (`robot.ir.max_range`).
    pub fn validate(&self) -> Result<(), CoreError> {
        check("robot.length", self.length, 0.05, 5.0, "0.05..=5 m")?;
        check("robot.width", self.width, 0.05, 5.0, "0.05..=5 m")?;
        let half_short = 0.5 * self.length.min(self.width);
        check(
            "robot.corner_radius",
            self.corner_radius,
            0.0,
            0.9 * half_short,
            "0 up to 0.9 × half the shorter side of the body",
        )?;
        check("robot.mass", self.mass, 0.01, 1000.0, "0.01..=1000 kg")?;
        check(
            "robot.max_track_speed",
            self.max_track_speed,
            0.001,
            5.0,
            "0.001..=5 m/s",
        )?;
        check(
            "robot.track_gauge",
            self.track_gauge,
            0.01,
            self.width,
            "0.01 m up to robot.width",
        )?;
        check(
            "robot.max_accel",
            self.max_accel,
            0.01,
            100.0,
            "0.01..=100 m/s²",
        )?;
        check(
            "robot.track_slip",
            self.track_slip,
            0.0,
            MAX_TRACK_SLIP,
            "0..=0.5 (relative standard deviation of a track's ground speed)",
        )?;
        check(
            "robot.track_bias",
            self.track_bias,
            -MAX_TRACK_BIAS,
            MAX_TRACK_BIAS,
            "-0.2..=0.2 (right track's ground speed over the left's, less one)",
        )?;
        let ir = &self.ir;
        check("robot.ir.min_range", ir.min_range, 0.0, 10.0, "0..=10 m")?;
        check(
            "robot.ir.max_range",
            ir.max_range,
            ir.min_range.max(0.01),
            10.0,
            "robot.ir.min_range (at least 0.01) up to 10 m",
        )?;
        check("robot.ir.noise_std", ir.noise_std, 0.0, 1.0, "0..=1 m")?;
        check("robot.ir.dropout", ir.dropout, 0.0, 1.0, "0..=1")?;
        Ok(())
    }
}

/// The two tracks' actual ground speeds, which follow the commanded ones within the
/// robot's acceleration and top-speed limits.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Tracks {
    /// Left track, m/s, positive forward.
    pub left: f64,
    /// Right track, m/s, positive forward.
    pub right: f64,
}

impl Tracks {
    /// Moves the track speeds towards `(left, right)` for `dt` seconds: first both are
    /// scaled down together to the top speed (keeping the commanded curvature), then
    /// each changes by at most `max_accel · dt`.
    pub fn follow(&mut self, robot: &RobotParams, left: f64, right: f64, dt: f64) {
        let fastest = left.abs().max(right.abs());
        let k = if fastest > robot.max_track_speed {
            robot.max_track_speed / fastest
        } else {
            1.0
        };
        let dv = robot.max_accel * dt;
        self.left += (left * k - self.left).clamp(-dv, dv);
        self.right += (right * k - self.right).clamp(-dv, dv);
    }

    /// Forward speed (m/s) and turn rate (rad/s, counter-clockwise) of the body.
    pub fn body_velocity(&self, robot: &RobotParams) -> (f64, f64) {
        (
            0.5 * (self.left + self.right),
            (self.right - self.left) / robot.track_gauge,
        )
    }
}

/// One robot's track slip: each track's ground speed is its belt speed times `1 + ε`, with
/// ε drawn from a normal distribution of standard deviation [`RobotParams::track_slip`]
/// every [`SLIP_INTERVAL`] seconds and held in between.
///
/// Why slip and not a heading diffusion: a tracked robot steers by skidding its tracks, so
/// its tracks never roll exactly at belt speed — how much they slip depends on the floor
/// under them (the paper's robots ran on paper laid on a floor), and it changes as they
/// roll on. Relative slip scales with speed as real slip does: a robot at rest does not
/// turn, one turning in place turns by a varying amount, one driving straight wanders.
/// A heading diffusion in rad/√s would rotate a robot at rest and leave its forward speed
/// exact. The paper's Pebbles, with nothing else to vary its heading on a terrain
/// saturated with trails, would otherwise run a deterministic orbit for ever, where the
/// paper's simulated Pebbles "degrades to a random walk" (VII).
///
/// Its draws come from the robot's own stream (`Purpose::TrackSlip`), so they do not shift
/// any other random draw; with zero slip nothing is drawn and the motion is exactly that of
/// slip-free tracks.
#[derive(Debug, Clone)]
pub struct TrackSlip {
    rng: Rng,
    /// Ground-speed factors `1 + ε` of the left and right track.
    left: f64,
    right: f64,
    /// Seconds since the last draw.
    since: f64,
}

impl TrackSlip {
    /// Slip-free tracks that draw their slip from `rng` once it is switched on.
    pub fn new(rng: Rng) -> Self {
        Self {
            rng,
            left: 1.0,
            right: 1.0,
            since: SLIP_INTERVAL,
        }
    }

    /// Advances `dt` seconds, redrawing both tracks' slip when [`SLIP_INTERVAL`] has
    /// passed (at once on the first call).
    pub fn advance(&mut self, robot: &RobotParams, dt: f64) {
        let sigma = robot.track_slip;
        if sigma == 0.0 {
            return;
        }
        self.since += dt;
        // The tolerance keeps an interval that is a whole number of steps from slipping
        // one step late by rounding.
        if self.since >= SLIP_INTERVAL - 1e-9 {
            self.since = 0.0;
            self.left = (1.0 + sigma * rng::normal(&mut self.rng)).clamp(0.0, 2.0);
            self.right = (1.0 + sigma * rng::normal(&mut self.rng)).clamp(0.0, 2.0);
        }
    }

    /// The tracks' ground speeds for belt speeds `belts`: the slip drawn last, and the
    /// robot's constant [`RobotParams::track_bias`] split evenly between the tracks.
    pub fn ground(&self, robot: &RobotParams, belts: &Tracks) -> Tracks {
        let half_bias = 0.5 * robot.track_bias;
        Tracks {
            left: belts.left * (self.left - half_bias),
            right: belts.right * (self.right + half_bias),
        }
    }
}

/// A robot's id in a run: its index in start order, then in order of addition. Ids of
/// removed robots are not reused.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize, serde::Deserialize,
)]
#[serde(transparent)]
pub struct RobotId(pub u32);

/// The robot body's footprint as a rectangle centred on the pose (the `[robot]` table's
/// `length` × `width`; coverage and placement ignore the rounded corners, which only
/// makes placement a little conservative).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Body {
    /// Half the length along the heading, metres.
    pub half_length: f64,
    /// Half the width across the heading, metres.
    pub half_width: f64,
}

impl Body {
    /// The footprint of `robot`.
    pub fn of(robot: &RobotParams) -> Self {
        Self {
            half_length: 0.5 * robot.length,
            half_width: 0.5 * robot.width,
        }
    }
}

impl Default for Body {
    fn default() -> Self {
        Self::of(&RobotParams::default())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_documented_values() {
        let p = RobotParams::default();
        p.validate().unwrap();
        assert_eq!((p.length, p.width), (0.41, 0.30));
        assert!((p.max_turn_rate() - 2.4).abs() < 1e-12);
        assert_eq!(p.ir.max_range, 0.2);
        assert_eq!(p.track_slip, 0.03);
    }

    #[test]
    fn bad_values_name_the_field_and_range() {
        let mut p = RobotParams {
            max_track_speed: 0.0,
            ..RobotParams::default()
        };
        let e = p.validate().unwrap_err().to_string();
        assert!(
            e.contains("robot.max_track_speed") && e.contains("0.001..=5 m/s"),
            "{e}"
        );
        p.max_track_speed = f64::NAN;
        assert!(p.validate().is_err());
        p = RobotParams::default();
        p.corner_radius = 0.2;
        let e = p.validate().unwrap_err().to_string();
        assert!(e.contains("robot.corner_radius"), "{e}");
        p = RobotParams::default();
        p.ir.max_range = 0.01;
        let e = p.validate().unwrap_err().to_string();
        assert!(e.contains("robot.ir.max_range"), "{e}");
        p = RobotParams::default();
        p.track_gauge = 0.31;
        assert!(
            p.validate()
                .unwrap_err()
                .to_string()
                .contains("robot.track_gauge")
        );
    }

    #[test]
    fn toml_round_trip_defaults_and_unknown_fields() {
        let p: RobotParams =
            toml::from_str("max_track_speed = 0.25\n[ir]\nmax_range = 0.8\n").unwrap();
        assert_eq!(p.max_track_speed, 0.25);
        assert_eq!(p.ir.max_range, 0.8);
        assert_eq!(p.ir.min_range, DEFAULT_IR_MIN_RANGE);
        assert_eq!(p.length, DEFAULT_LENGTH);
        let back: RobotParams = toml::from_str(&toml::to_string(&p).unwrap()).unwrap();
        assert_eq!(back, p);
        let err = toml::from_str::<RobotParams>("max_speed = 0.25\n").unwrap_err();
        assert!(err.to_string().contains("max_speed"), "{err}");
    }

    #[test]
    fn tracks_follow_within_the_limits() {
        let p = RobotParams::default();
        let mut t = Tracks::default();
        t.follow(&p, 0.2, 0.2, 0.05);
        assert!((t.left - 0.05).abs() < 1e-12 && (t.right - 0.05).abs() < 1e-12);
        for _ in 0..10 {
            t.follow(&p, 0.6, 0.3, 0.05);
        }
        // Scaled to the 0.3 m/s top speed with the 2:1 ratio kept.
        assert!((t.left - 0.3).abs() < 1e-12 && (t.right - 0.15).abs() < 1e-12);
        let (v, w) = t.body_velocity(&p);
        assert!((v - 0.225).abs() < 1e-12 && (w + 0.6).abs() < 1e-12);
    }

    #[test]
    fn track_slip_is_validated_with_its_range() {
        for bad in [-0.01, 0.51, f64::INFINITY, f64::NAN] {
            let p = RobotParams {
                track_slip: bad,
                ..RobotParams::default()
            };
            let e = p.validate().unwrap_err().to_string();
            assert!(
                e.contains("robot.track_slip") && e.contains("0..=0.5"),
                "{e}"
            );
        }
        let p = RobotParams {
            track_slip: MAX_TRACK_SLIP,
            ..RobotParams::default()
        };
        p.validate().unwrap();
    }

    #[test]
    fn track_bias_is_validated_with_its_range() {
        for bad in [-0.21, 0.21, f64::NEG_INFINITY, f64::NAN] {
            let p = RobotParams {
                track_bias: bad,
                ..RobotParams::default()
            };
            let e = p.validate().unwrap_err().to_string();
            assert!(
                e.contains("robot.track_bias") && e.contains("-0.2..=0.2"),
                "{e}"
            );
        }
        for ok in [-MAX_TRACK_BIAS, 0.0, MAX_TRACK_BIAS] {
            let p = RobotParams {
                track_bias: ok,
                ..RobotParams::default()
            };
            p.validate().unwrap();
        }
    }

    #[test]
    fn bias_speeds_up_the_right_track_and_slows_the_left_by_half_each() {
        let p = RobotParams {
            track_slip: 0.0,
            track_bias: 0.1,
            ..RobotParams::default()
        };
        let mut slip = TrackSlip::new(rng::stream(1, rng::Purpose::TrackSlip));
        slip.advance(&p, 1.0 / 60.0);
        let g = slip.ground(
            &p,
            &Tracks {
                left: 0.2,
                right: 0.2,
            },
        );
        assert!(
            (g.left - 0.19).abs() < 1e-12 && (g.right - 0.21).abs() < 1e-12,
            "{g:?}"
        );
        let (v, w) = g.body_velocity(&p);
        assert!((v - 0.2).abs() < 1e-12, "forward speed kept: {v}");
        assert!((w - p.bias_turn_rate(0.2)).abs() < 1e-12, "{w}");
    }

    #[test]
    fn zero_slip_draws_nothing_and_changes_nothing() {
        let p = RobotParams {
            track_slip: 0.0,
            ..RobotParams::default()
        };
        let mut slip = TrackSlip::new(rng::stream(1, rng::Purpose::TrackSlip));
        let belts = Tracks {
            left: 0.123_456_789,
            right: -0.2,
        };
        for _ in 0..100 {
            slip.advance(&p, 1.0 / 60.0);
            assert_eq!(slip.ground(&p, &belts), belts);
        }
        let mut fresh = rng::stream(1, rng::Purpose::TrackSlip);
        assert_eq!(rng::bits(&mut slip.rng), rng::bits(&mut fresh));
    }

    /// Integrates the heading of `n` robots driving straight at `speed` for `steps` steps
    /// of `dt`, each with its own slip stream; returns the variance of the final headings
    /// at each of the `marks` step counts.
    fn heading_variances(p: &RobotParams, n: u64, dt: f64, marks: &[usize]) -> Vec<f64> {
        let speed = 0.2;
        let belts = Tracks {
            left: speed,
            right: speed,
        };
        let mut sums = vec![(0.0, 0.0); marks.len()];
        for robot in 0..n {
            let mut slip = TrackSlip::new(rng::stream(
                rng::trial_seed(99, robot),
                rng::Purpose::TrackSlip,
            ));
            let mut heading = 0.0;
            let mut next = 0;
            for step in 1..=marks[marks.len() - 1] {
                slip.advance(p, dt);
                heading += slip.ground(p, &belts).body_velocity(p).1 * dt;
                if step == marks[next] {
                    sums[next].0 += heading;
                    sums[next].1 += heading * heading;
                    next += 1;
                }
            }
        }
        let n = n as f64;
        sums.iter()
            .map(|&(s, s2)| (s2 - s * s / n) / (n - 1.0))
            .collect()
    }

    #[test]
    fn heading_variance_grows_at_the_configured_rate() {
        // 2000 robots for 60 s and 30 s at 60 Hz: the heading after T is a sum of
        // T / SLIP_INTERVAL independent normal turns, so its sample variance has a
        // relative standard error of sqrt(2 / (n - 1)) = 3.2 %; allow four of them.
        let n = 2000;
        let tolerance = 4.0 * (2.0 / (n as f64 - 1.0)).sqrt();
        for slip in [0.05, 0.2] {
            let p = RobotParams {
                track_slip: slip,
                ..RobotParams::default()
            };
            let d = p.heading_diffusion(0.2);
            let vars = heading_variances(&p, n, 1.0 / 60.0, &[1800, 3600]);
            for (var, t) in vars.iter().zip([30.0, 60.0]) {
                let ratio = var / (d * t);
                assert!(
                    (ratio - 1.0).abs() < tolerance,
                    "slip {slip}, {t} s: variance {var} vs {} (ratio {ratio})",
                    d * t
                );
            }
        }
        // The documented example: 0.1 at 0.2 m/s is 0.0026 rad²/s.
        let p = RobotParams {
            track_slip: 0.1,
            ..RobotParams::default()
        };
        assert!((p.heading_diffusion(0.2) - 0.00256).abs() < 1e-12);
    }

    #[test]
    fn slip_does_not_depend_on_the_step() {
        // Redrawn per interval, not per step: dt = 0.1 s and 1/60 s give the same rate.
        let p = RobotParams {
            track_slip: 0.1,
            ..RobotParams::default()
        };
        let n = 2000;
        let tolerance = 4.0 * (2.0 / (n as f64 - 1.0)).sqrt();
        let coarse = heading_variances(&p, n, 0.1, &[600])[0];
        let ratio = coarse / (p.heading_diffusion(0.2) * 60.0);
        assert!((ratio - 1.0).abs() < tolerance, "{ratio}");
    }
}
