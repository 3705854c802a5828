//! The Pebbles controller: obstacle avoidance and trail avoidance combined (paper V),
//! with bump recovery taking over when a bump sensor fires.

use super::bump::{BumpParams, BumpRecovery};
use super::combination::{
    self, DEFAULT_MAX_SPEED, DEFAULT_OBSTACLE_WEIGHT, DEFAULT_SPEED_GAIN, DEFAULT_TRAIL_WEIGHT,
    DEFAULT_TURN_HOLD_BAND,
};
use super::drive::DriveParams;
use super::obstacle_avoidance::{ObstacleAvoidance, ObstacleParams, SensorLayout};
use super::trail_avoidance::{TrailAvoidance, TrailParams};
use super::vector::Vec2;
use super::{CONTROL_HZ, Command, Controller, Readings, check};
use crate::CoreError;
use serde::{Deserialize, Serialize};

/// Every parameter of the controller, with the paper's values where it gives them.
/// Embeddable in a world file: unknown keys are refused, missing ones take the default.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PebblesParams {
    /// Control ticks per second ([`CONTROL_HZ`]); `0 < tick_hz <= 1000`. Used to turn
    /// the bump recovery time into ticks.
    pub tick_hz: f64,
    /// Where the six IR rangers sit.
    pub layout: SensorLayout,
    /// Obstacle-avoidance behaviour (V-A).
    pub obstacle: ObstacleParams,
    /// Trail-avoidance behaviour (V-B).
    pub trail: TrailParams,
    /// Weight of the obstacle-avoidance vector in the average
    /// ([`DEFAULT_OBSTACLE_WEIGHT`]); `>= 0`. The paper wants it larger than
    /// `trail_weight`; that is not enforced, so that the balance can be explored.
    pub obstacle_weight: f64,
    /// Weight of the trail-avoidance vector ([`DEFAULT_TRAIL_WEIGHT`]); `>= 0`; the two
    /// weights must not both be 0.
    pub trail_weight: f64,
    /// Speed per unit of combined-vector length, m/s ([`DEFAULT_SPEED_GAIN`]); `>= 0`.
    pub speed_gain: f64,
    /// Top speed, m/s ([`DEFAULT_MAX_SPEED`]); `> 0`.
    pub max_speed: f64,
    /// Half-width of the band next to ±π in which the heading keeps the previous tick's
    /// turn direction, rad ([`DEFAULT_TURN_HOLD_BAND`], see
    /// [`combination::hold_turn`]); `0 <= turn_hold_band <= π/2`; 0 switches it off.
    pub turn_hold_band: f64,
    /// Bump recovery.
    pub bump: BumpParams,
    /// Mapping of commands to tracks (not used by the controller itself; kept here so
    /// that one parameter set describes the whole robot behaviour).
    pub drive: DriveParams,
}

impl Default for PebblesParams {
    fn default() -> Self {
        Self {
            tick_hz: CONTROL_HZ,
            layout: SensorLayout::default(),
            obstacle: ObstacleParams::default(),
            trail: TrailParams::default(),
            obstacle_weight: DEFAULT_OBSTACLE_WEIGHT,
            trail_weight: DEFAULT_TRAIL_WEIGHT,
            speed_gain: DEFAULT_SPEED_GAIN,
            max_speed: DEFAULT_MAX_SPEED,
            turn_hold_band: DEFAULT_TURN_HOLD_BAND,
            bump: BumpParams::default(),
            drive: DriveParams::default(),
        }
    }
}

impl PebblesParams {
    /// Checks every field against its documented range; the error names the first bad
    /// one as a dotted path (`trail.decay`).
    pub fn validate(&self) -> Result<(), CoreError> {
        let hz = self.tick_hz;
        check(
            "tick_hz",
            hz,
            hz > 0.0 && hz <= 1000.0,
            "0 < tick_hz <= 1000",
        )?;
        super::obstacle_avoidance::validate_layout(&self.layout)?;
        self.obstacle.validate()?;
        self.trail.validate()?;
        let (wo, wt) = (self.obstacle_weight, self.trail_weight);
        check("obstacle_weight", wo, wo >= 0.0, ">= 0")?;
        check("trail_weight", wt, wt >= 0.0, ">= 0")?;
        check(
            "obstacle_weight + trail_weight",
            wo + wt,
            wo + wt > 0.0,
            "> 0",
        )?;
        check(
            "speed_gain",
            self.speed_gain,
            self.speed_gain >= 0.0,
            ">= 0",
        )?;
        check("max_speed", self.max_speed, self.max_speed > 0.0, "> 0")?;
        let band = self.turn_hold_band;
        check(
            "turn_hold_band",
            band,
            (0.0..=std::f64::consts::FRAC_PI_2).contains(&band),
            "0 <= turn_hold_band <= pi/2",
        )?;
        self.bump.validate()?;
        self.drive.validate()
    }
}

/// The vectors of the last navigation tick, for logs and plots.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Vectors {
    /// Obstacle-avoidance vector.
    pub obstacle: Vec2,
    /// Trail-avoidance vector.
    pub trail: Vec2,
    /// Their weighted average, which the command follows.
    pub combined: Vec2,
}

/// The Pebbles controller.
#[derive(Debug, Clone, PartialEq)]
pub struct Pebbles {
    params: PebblesParams,
    obstacle: ObstacleAvoidance,
    trail: TrailAvoidance,
    bump: BumpRecovery,
    last: Vectors,
    /// Heading of the last navigation tick (0 before the first and after a bump), whose
    /// sign [`combination::hold_turn`] keeps near ±π.
    heading: f64,
}

impl Default for Pebbles {
    /// The controller with the default parameters.
    fn default() -> Self {
        // The defaults are checked by a test, so this cannot fail.
        Self::new(PebblesParams::default())
            .unwrap_or_else(|e| unreachable!("default parameters: {e}"))
    }
}

impl Pebbles {
    /// A controller in its start state; fails if `params` is out of range.
    pub fn new(params: PebblesParams) -> Result<Self, CoreError> {
        params.validate()?;
        let trail = TrailAvoidance::new(params.trail)?;
        Ok(Self {
            obstacle: ObstacleAvoidance::new(&params.layout, &params.obstacle)?,
            last: Vectors {
                trail: trail.vector(),
                ..Vectors::default()
            },
            trail,
            bump: BumpRecovery::new(),
            heading: 0.0,
            params,
        })
    }

    /// One control tick. A bump in `readings` (re)starts recovery, which then replaces
    /// navigation for its duration; the behaviours are switched off meanwhile (their
    /// state, the trail angle, is frozen). Otherwise the two behaviour vectors are
    /// computed, averaged, and turned into a command.
    pub fn tick(&mut self, readings: &Readings) -> Command {
        if let Some(bump) = readings.bump {
            let p = &self.params;
            self.bump.start(bump, &p.bump, p.tick_hz, p.max_speed);
            // Recovery turns the robot: the old turn direction means nothing after it.
            self.heading = 0.0;
        }
        if let Some(command) = self.bump.step() {
            return command;
        }
        let p = &self.params;
        let obstacle = self.obstacle.vector(&readings.ir);
        let trail = match &readings.field {
            Some(field) => self.trail.steer(field),
            None => self.trail.update(readings.left_trail, readings.right_trail),
        };
        let combined =
            combination::weighted_average(obstacle, trail, p.obstacle_weight, p.trail_weight);
        self.last = Vectors {
            obstacle,
            trail,
            combined,
        };
        let mut command = combination::command(combined, p.speed_gain, p.max_speed);
        command.heading = combination::hold_turn(command.heading, self.heading, p.turn_hold_band);
        self.heading = command.heading;
        command
    }

    /// The parameters in use.
    pub fn params(&self) -> &PebblesParams {
        &self.params
    }

    /// The vectors of the last navigation tick (zero obstacle and straight-ahead trail
    /// vectors before the first).
    pub fn vectors(&self) -> Vectors {
        self.last
    }

    /// The trail-avoidance behaviour (its angle, in either convention).
    pub fn trail(&self) -> &TrailAvoidance {
        &self.trail
    }

    /// The obstacle-avoidance behaviour (for per-sensor contributions).
    pub fn obstacle(&self) -> &ObstacleAvoidance {
        &self.obstacle
    }

    /// Bump-recovery ticks still to come (0 when navigating).
    pub fn recovery_ticks(&self) -> u32 {
        self.bump.remaining_ticks()
    }

    /// Back to the start state.
    pub fn reset(&mut self) {
        self.trail.reset();
        self.bump.reset();
        self.heading = 0.0;
        self.last = Vectors {
            trail: self.trail.vector(),
            ..Vectors::default()
        };
    }
}

impl Controller for Pebbles {
    fn tick(&mut self, readings: &Readings) -> Command {
        Pebbles::tick(self, readings)
    }

    fn reset(&mut self) {
        Pebbles::reset(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::controller::Bump;
    use crate::controller::drive::Chassis;
    use crate::controller::obstacle_avoidance::Ir;
    use proptest::prelude::*;
    use std::f64::consts::PI;

    #[test]
    fn defaults_are_valid() {
        assert_eq!(PebblesParams::default().validate(), Ok(()));
        assert_eq!(Pebbles::default().params(), &PebblesParams::default());
    }

    #[test]
    fn nothing_sensed_cruises_straight_ahead() {
        let mut p = Pebbles::default();
        let c = p.tick(&Readings::default());
        assert_eq!(c.heading, 0.0);
        assert!((c.speed - 0.198).abs() < 1e-12);
        assert!(!c.reverse);
    }

    #[test]
    fn combines_with_the_weights() {
        let mut params = PebblesParams {
            obstacle_weight: 3.0,
            trail_weight: 1.0,
            speed_gain: 1.0,
            max_speed: 10.0,
            ..Default::default()
        };
        params.obstacle.proportionality = 1.0;
        let mut p = Pebbles::new(params).unwrap();
        let mut r = Readings::default();
        r.ir[Ir::Front.index()] = Some(0.2); // (-0.5, 0) from the wall
        let c = p.tick(&r);
        let v = p.vectors();
        assert_eq!(v.obstacle, Vec2::new(-0.5, 0.0));
        assert_eq!(v.trail, Vec2::new(0.1, 0.0));
        // (3 × −0.5 + 1 × 0.1) / 4 = −0.35: straight back, 0.35 long.
        assert!((v.combined.x + 0.35).abs() < 1e-15 && v.combined.y.abs() < 1e-15);
        assert_eq!(c.heading, PI);
        assert!((c.speed - 0.35).abs() < 1e-15);
    }

    #[test]
    fn trail_on_the_right_turns_left() {
        let mut p = Pebbles::default();
        let r = Readings {
            right_trail: 1,
            ..Default::default()
        };
        let c = p.tick(&r);
        assert!((c.heading - 17f64.to_radians()).abs() < 1e-12);
        assert_eq!(p.trail().paper_angle_degrees(), -17.0);
    }

    #[test]
    fn a_sensor_field_overrides_the_proximeters() {
        use crate::controller::FieldReading;
        let mut p = Pebbles::default();
        let r = Readings {
            right_trail: 4, // ignored: the field decides
            field: Some(FieldReading {
                markings: [5.0, 5.0, 5.0, 0.0],
                tie: 0,
            }),
            ..Default::default()
        };
        let c = p.tick(&r);
        assert!((c.heading + PI / 2.0).abs() < 1e-12, "{}", c.heading);
        let r = Readings {
            field: Some(FieldReading {
                markings: [0.0, 5.0, 2.0, 5.0],
                tie: 0,
            }),
            ..Default::default()
        };
        let c = p.tick(&r);
        assert!((c.heading - PI / 4.0).abs() < 1e-12, "{}", c.heading);
        // The same readings without a field follow the proximeters.
        let c = p.tick(&Readings {
            right_trail: 1,
            ..Default::default()
        });
        assert!(c.heading > 0.0);
    }

    /// Bump on tick 1 → ticks 1..=5 recover (default 1 s at 5 Hz), tick 6 navigates.
    #[test]
    fn bump_takes_over_for_exactly_the_recovery_ticks() {
        let mut p = Pebbles::default();
        let bumped = Readings {
            bump: Some(Bump::At(0.0)),
            right_trail: 4,
            ..Default::default()
        };
        let quiet = Readings {
            right_trail: 4,
            ..Default::default()
        };
        let mut modes = vec![p.tick(&bumped).reverse];
        modes.extend((0..6).map(|_| p.tick(&quiet).reverse));
        assert_eq!(modes, [true, true, true, true, true, false, false]);
        // The trail angle was frozen during recovery: two navigation ticks saw the trail.
        assert_eq!(
            p.trail().paper_angle_degrees(),
            -f64::min(68.0 + 34.0, 90.0)
        );
        // A bump held down keeps recovering; recovery lasts 5 ticks after release.
        let mut p = Pebbles::default();
        (0..10).for_each(|_| assert!(p.tick(&bumped).reverse));
        assert_eq!(p.recovery_ticks(), 4);
        let after: Vec<bool> = (0..6).map(|_| p.tick(&quiet).reverse).collect();
        assert_eq!(after, [true, true, true, true, false, false]);
    }

    #[test]
    fn reset_restores_the_start_state() {
        let mut p = Pebbles::default();
        p.tick(&Readings {
            left_trail: 2,
            bump: Some(Bump::Unknown),
            ..Default::default()
        });
        p.tick(&Readings {
            left_trail: 2,
            ..Default::default()
        });
        p.reset();
        assert_eq!(p, Pebbles::default());
    }

    #[test]
    fn refuses_bad_parameters() {
        let bad = |f: fn(&mut PebblesParams)| {
            let mut params = PebblesParams::default();
            f(&mut params);
            Pebbles::new(params).unwrap_err()
        };
        assert_eq!(
            bad(|p| p.obstacle_weight = -1.0).to_string(),
            "obstacle_weight = -1 is out of range: expected >= 0"
        );
        assert!(matches!(
            bad(|p| p.trail_weight = f64::NAN),
            CoreError::OutOfRange {
                name: "trail_weight",
                ..
            }
        ));
        assert!(matches!(
            bad(|p| {
                p.trail_weight = 0.0;
                p.obstacle_weight = 0.0
            }),
            CoreError::OutOfRange {
                name: "obstacle_weight + trail_weight",
                ..
            }
        ));
        assert!(matches!(
            bad(|p| p.max_speed = 0.0),
            CoreError::OutOfRange {
                name: "max_speed",
                ..
            }
        ));
        assert!(matches!(
            bad(|p| p.tick_hz = 0.0),
            CoreError::OutOfRange {
                name: "tick_hz",
                ..
            }
        ));
        assert!(matches!(
            bad(|p| p.trail.decay = 2.0),
            CoreError::OutOfRange {
                name: "trail.decay",
                ..
            }
        ));
        assert!(matches!(
            bad(|p| p.bump.speed = -1.0),
            CoreError::OutOfRange {
                name: "bump.speed",
                ..
            }
        ));
        // Obstacle weight below trail weight is allowed (to explore the balance).
        let params = PebblesParams {
            obstacle_weight: 0.1,
            trail_weight: 0.9,
            ..Default::default()
        };
        assert!(Pebbles::new(params).is_ok());
    }

    /// World files embed the parameters as TOML: partial tables take defaults, unknown
    /// keys are refused with their name, and a full dump reads back identically.
    #[test]
    fn params_embed_in_toml() {
        let text = "obstacle_weight = 0.7\n[trail]\ndecay = 0.25\n[layout.rear]\nx = -0.2\ny = 0.0\ndirection_degrees = 180.0\n";
        let p: PebblesParams = toml::from_str(text).unwrap();
        assert_eq!(p.obstacle_weight, 0.7);
        assert_eq!(p.trail.decay, 0.25);
        assert_eq!(p.trail.degrees_per_proximeter, 17.0);
        assert_eq!(p.layout.rear.x, -0.2);
        assert_eq!(p.layout.front, SensorLayout::default().front);
        assert_eq!(p.validate(), Ok(()));
        let p: PebblesParams = toml::from_str("[obstacle.weights]\nrear = 0.0\n").unwrap();
        assert_eq!(p.obstacle.weights.rear, 0.0);
        assert_eq!(p.obstacle.weights.front, 0.1);
        let e = toml::from_str::<PebblesParams>("[trail]\ndecai = 0.5\n").unwrap_err();
        assert!(e.to_string().contains("unknown field `decai`"), "{e}");
        let e = toml::from_str::<PebblesParams>("speed = 1.0\n").unwrap_err();
        assert!(e.to_string().contains("unknown field `speed`"), "{e}");
        let full = toml::to_string(&PebblesParams::default()).unwrap();
        assert_eq!(
            toml::from_str::<PebblesParams>(&full).unwrap(),
            PebblesParams::default()
        );
    }

    fn reading() -> impl Strategy<Value = Option<f64>> {
        prop_oneof![
            Just(None),
            any::<f64>().prop_map(Some),
            (0.0..2.0f64).prop_map(Some)
        ]
    }

    fn bump() -> impl Strategy<Value = Option<Bump>> {
        prop_oneof![4 => Just(None), 1 => Just(Some(Bump::Unknown)), 1 => any::<f64>().prop_map(|a| Some(Bump::At(a)))]
    }

    fn readings() -> impl Strategy<Value = Readings> {
        (
            proptest::array::uniform6(reading()),
            any::<u8>(),
            any::<u8>(),
            bump(),
            proptest::option::of((proptest::array::uniform4(0.0..50.0f64), any::<u32>())),
        )
            .prop_map(|(ir, left_trail, right_trail, bump, field)| Readings {
                ir,
                left_trail,
                right_trail,
                bump,
                field: field
                    .map(|(markings, tie)| crate::controller::FieldReading { markings, tie }),
            })
    }

    fn params() -> impl Strategy<Value = PebblesParams> {
        (
            0.0..10.0f64,
            0.0..10.0f64,
            1e-3..10.0f64,
            0.0..100.0f64,
            0.01..5.0f64,
            0.0..0.99f64,
            0.0..5.0f64,
        )
            .prop_filter("weights not both zero", |(wo, wt, ..)| wo + wt > 0.0)
            .prop_map(|(wo, wt, c, gain, max_speed, decay, duration)| {
                let mut p = PebblesParams {
                    obstacle_weight: wo,
                    trail_weight: wt,
                    speed_gain: gain,
                    max_speed,
                    ..Default::default()
                };
                p.obstacle.proportionality = c;
                p.trail.decay = decay;
                p.bump.duration = duration;
                p
            })
    }

    proptest! {
        /// Whatever the readings (NaN, infinities, negative distances, any counts, any bump
        /// angle, with or without a sensor field) and valid parameters: a finite command, heading in (−π, π], speed in
        /// [0, max_speed], and finite track speeds.
        #[test]
        fn commands_are_always_in_range(params in params(), ticks in proptest::collection::vec(readings(), 1..30)) {
            let max_speed = params.max_speed;
            let drive = params.drive;
            let mut p = Pebbles::new(params).unwrap();
            let mut seen_field = false;
            for r in &ticks {
                seen_field |= r.field.is_some();
                let c = p.tick(r);
                prop_assert!(c.heading.is_finite() && c.heading > -PI && c.heading <= PI, "{c:?}");
                prop_assert!(c.speed.is_finite() && (0.0..=max_speed).contains(&c.speed), "{c:?}");
                let chassis = Chassis { track_gauge: 0.25, max_track_speed: 0.3 };
                let t = drive.track_speeds(&c, &chassis);
                prop_assert!(t.left.is_finite() && t.right.is_finite());
                // The proximeters' angle is clamped; a sensor field points anywhere (and a
                // bump may freeze that angle for later ticks).
                let limit = if seen_field { 180.0 } else { 90.0 };
                prop_assert!(p.trail().angle_degrees().abs() <= limit);
            }
        }
    }
}
