//! The trail-avoidance behaviour (paper section V-B): a vector of fixed length whose
//! direction turns Pebbles away from the trails its two proximeter arrays sense, with a
//! memory that decays by half every control tick.
//!
//! The angle is kept in degrees, the paper's unit, so that the paper's table is
//! reproduced exactly (all its entries are binary fractions); it is stored
//! counter-clockwise positive like every internal angle (see [`super::angle`]).

use super::angle::to_paper_degrees;
use super::check;
use super::vector::Vec2;
use crate::CoreError;
use serde::{Deserialize, Serialize};

/// Length of the trail-avoidance vector: "Its vector points away from trails with a fixed
/// length of 0.1" (paper V-B).
pub const TRAIL_VECTOR_LENGTH: f64 = 0.1;

/// Each proximeter of the left (right) array that senses a trail turns the vector by 17
/// degrees to the right (left) (paper V-B).
pub const TRAIL_DEGREES_PER_PROXIMETER: f64 = 17.0;

/// Weight of the old angle in the new one: "a decay factor of 0.5 resulted in smooth
/// trajectories" (paper V-B).
pub const TRAIL_DECAY: f64 = 0.5;

/// "If the resulting angle is larger than 90 degrees to the left or right, it gets
/// reduced to 90 degrees" (paper V-B).
pub const TRAIL_CLAMP_DEGREES: f64 = 90.0;

/// Proximeters per trail-sensor array: "Each trail-sensor array consists of four Sharp
/// 2L01 proximeters" (paper IV). Counts above this are clamped to it.
pub const PROXIMETERS_PER_ARRAY: u8 = 4;

/// Parameters of the trail-avoidance behaviour; the defaults are the paper's.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrailParams {
    /// Length of the vector ([`TRAIL_VECTOR_LENGTH`]); `>= 0`.
    pub vector_length: f64,
    /// Turn per sensing proximeter, degrees ([`TRAIL_DEGREES_PER_PROXIMETER`]); `0..=180`.
    pub degrees_per_proximeter: f64,
    /// Weight of the previous angle ([`TRAIL_DECAY`]); `0 <= decay < 1` ("a decay factor
    /// smaller than one", paper V-B).
    pub decay: f64,
    /// Largest turn either way, degrees ([`TRAIL_CLAMP_DEGREES`]); `0..=180`.
    pub clamp_degrees: f64,
    /// With a trail-sensor field: how many markings two partitions may differ by and
    /// still count as about equal
    /// ([`DEFAULT_EQUAL_WITHIN`](super::trail_field::DEFAULT_EQUAL_WITHIN)); `0..=1000`.
    /// Unused with proximeters.
    #[serde(skip_serializing_if = "is_default_equal_within")]
    pub equal_within: f64,
}

fn is_default_equal_within(x: &f64) -> bool {
    *x == super::trail_field::DEFAULT_EQUAL_WITHIN
}

impl Default for TrailParams {
    fn default() -> Self {
        Self {
            vector_length: TRAIL_VECTOR_LENGTH,
            degrees_per_proximeter: TRAIL_DEGREES_PER_PROXIMETER,
            decay: TRAIL_DECAY,
            clamp_degrees: TRAIL_CLAMP_DEGREES,
            equal_within: super::trail_field::DEFAULT_EQUAL_WITHIN,
        }
    }
}

impl TrailParams {
    /// Checks every field against its documented range.
    pub fn validate(&self) -> Result<(), CoreError> {
        check(
            "trail.vector_length",
            self.vector_length,
            self.vector_length >= 0.0,
            ">= 0",
        )?;
        let d = self.degrees_per_proximeter;
        check(
            "trail.degrees_per_proximeter",
            d,
            (0.0..=180.0).contains(&d),
            "0..=180",
        )?;
        check(
            "trail.decay",
            self.decay,
            (0.0..1.0).contains(&self.decay),
            "0 <= decay < 1",
        )?;
        let c = self.clamp_degrees;
        check(
            "trail.clamp_degrees",
            c,
            (0.0..=180.0).contains(&c),
            "0..=180",
        )?;
        let e = self.equal_within;
        check(
            "trail.equal_within",
            e,
            (0.0..=1000.0).contains(&e),
            "0..=1000 (markings)",
        )
    }
}

/// How many of an array's proximeters sense a trail.
pub fn sensing(proximeters: &[bool; PROXIMETERS_PER_ARRAY as usize]) -> u8 {
    proximeters.iter().filter(|&&p| p).count() as u8
}

/// The trail-avoidance behaviour with its one piece of state, the current angle.
#[derive(Debug, Clone, PartialEq)]
pub struct TrailAvoidance {
    params: TrailParams,
    /// Counter-clockwise positive, degrees, within ±`clamp_degrees` (with a sensor
    /// field, one of its eight directions, up to 180).
    angle_degrees: f64,
}

impl TrailAvoidance {
    /// A behaviour pointing straight ahead; fails if `params` is out of range.
    pub fn new(params: TrailParams) -> Result<Self, CoreError> {
        params.validate()?;
        Ok(Self {
            params,
            angle_degrees: 0.0,
        })
    }

    /// One control tick: `left` and `right` proximeters (each clamped to
    /// [`PROXIMETERS_PER_ARRAY`]) sense a trail. Returns the new vector.
    ///
    /// In the paper's convention (right positive) this is
    /// `new = 17 × (left − right) + 0.5 × old`, clamped to ±90: a trail on the left turns
    /// Pebbles right. Internally (left positive) the difference is `right − left`.
    pub fn update(&mut self, left: u8, right: u8) -> Vec2 {
        let left = f64::from(left.min(PROXIMETERS_PER_ARRAY));
        let right = f64::from(right.min(PROXIMETERS_PER_ARRAY));
        let p = &self.params;
        let turn = p.degrees_per_proximeter * (right - left);
        self.angle_degrees =
            (turn + p.decay * self.angle_degrees).clamp(-p.clamp_degrees, p.clamp_degrees);
        self.vector()
    }

    /// One control tick with a trail-sensor field: the vector points where
    /// [`trail_field::steer`](super::trail_field::steer) says, with no memory of earlier
    /// ticks (the field sees the whole floor below the robot at once, so there is nothing
    /// to smooth). Returns the new vector.
    pub fn steer(&mut self, reading: &super::trail_field::FieldReading) -> Vec2 {
        self.angle_degrees = super::trail_field::steer(reading, self.params.equal_within).degrees();
        self.vector()
    }

    /// The current vector: `vector_length` long, at [`Self::angle`].
    pub fn vector(&self) -> Vec2 {
        Vec2::from_polar(self.params.vector_length, self.angle())
    }

    /// The current angle, radians, counter-clockwise positive.
    pub fn angle(&self) -> f64 {
        self.angle_degrees.to_radians()
    }

    /// The current angle, degrees, counter-clockwise positive (exact: no radians involved).
    pub fn angle_degrees(&self) -> f64 {
        self.angle_degrees
    }

    /// The current angle in the paper's table convention: degrees to the right.
    pub fn paper_angle_degrees(&self) -> f64 {
        // Negating degrees is exact; going through radians would not be.
        let exact = -self.angle_degrees;
        debug_assert!((exact - to_paper_degrees(self.angle())).abs() < 1e-9);
        exact
    }

    /// The parameters in use.
    pub fn params(&self) -> &TrailParams {
        &self.params
    }

    /// Back to straight ahead, as at start.
    pub fn reset(&mut self) {
        self.angle_degrees = 0.0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper() -> TrailAvoidance {
        TrailAvoidance::new(TrailParams::default()).unwrap()
    }

    /// The paper's table (section V-B), row by row, in its own convention (degrees, to
    /// the right positive; "trail on the right side" = one right proximeter sensing).
    #[test]
    fn reproduces_the_papers_table_exactly() {
        // (time, left, right, old angle, new angle) exactly as printed.
        let table: [(u32, u8, u8, f64, f64); 6] = [
            (1, 0, 0, 0.0, 0.0),
            (2, 0, 1, 0.0, -17.0),
            (3, 0, 0, -17.0, -8.5),
            (4, 0, 1, -8.5, -21.25),
            (5, 1, 0, -21.25, 6.375),
            (6, 0, 0, 6.375, 3.1875),
        ];
        let mut t = paper();
        for (time, left, right, old, new) in table {
            assert_eq!(t.paper_angle_degrees(), old, "old angle at time {time}");
            t.update(left, right);
            assert_eq!(t.paper_angle_degrees(), new, "new angle at time {time}");
        }
    }

    #[test]
    fn vector_has_the_fixed_length_and_points_away_from_the_trail() {
        let mut t = paper();
        let v = t.update(0, 1); // trail on the right: turn left
        assert!((v.length() - TRAIL_VECTOR_LENGTH).abs() < 1e-15);
        assert!(v.y > 0.0 && v.x > 0.0);
        assert!((v.angle() - 17f64.to_radians()).abs() < 1e-15);
        assert_eq!(paper().vector(), Vec2::new(TRAIL_VECTOR_LENGTH, 0.0));
    }

    /// "if Pebbles continuously senses a trail on its left (that is, exactly one
    /// proximeter of its left trail-sensor array always senses a trail), then Pebbles
    /// will eventually turn 34 degrees to the right" (V-B): 17 / (1 − 0.5) = 34.
    #[test]
    fn steady_state_is_34_degrees_right() {
        let mut t = paper();
        let mut previous = 0.0;
        for n in 1..=60 {
            t.update(1, 0);
            let a = t.paper_angle_degrees();
            assert!(a > previous || a == 34.0, "tick {n}: {a} after {previous}");
            assert!(a <= 34.0);
            // The closed form 34 (1 − 0.5^n); exact in binary while the bits fit.
            let closed = 34.0 * (1.0 - 0.5f64.powi(n));
            if n <= 30 {
                assert_eq!(a, closed);
            }
            assert!((a - closed).abs() < 1e-12);
            previous = a;
        }
        assert_eq!(t.paper_angle_degrees(), 34.0);
        // Mirror image: a trail on the right settles at 34 degrees to the left.
        let mut t = paper();
        (0..60).for_each(|_| _ = t.update(0, 1));
        assert_eq!(t.paper_angle_degrees(), -34.0);
        assert_eq!(t.angle_degrees(), 34.0);
    }

    /// "If all four proximeters of the left trail-sensor array sense trails but no
    /// proximeter of the right trail-sensor array senses a trail, then the vector points
    /// 68 degrees to the right"; "if all eight proximeters sense trails, then the vector
    /// points straight ahead" (V-B).
    #[test]
    fn four_left_is_68_right_and_eight_is_straight() {
        let mut t = paper();
        t.update(4, 0);
        assert_eq!(t.paper_angle_degrees(), 68.0);
        let mut t = paper();
        t.update(4, 4);
        assert_eq!(t.paper_angle_degrees(), 0.0);
        // With memory, all eight only let the old angle decay.
        let mut t = paper();
        t.update(0, 2);
        t.update(4, 4);
        assert_eq!(t.paper_angle_degrees(), -17.0);
        assert_eq!(sensing(&[true; 4]), 4);
        assert_eq!(sensing(&[true, false, false, true]), 2);
    }

    #[test]
    fn clamps_at_90_degrees_either_way() {
        let mut t = paper();
        let seen: Vec<f64> = (0..5)
            .map(|_| {
                t.update(4, 0);
                t.paper_angle_degrees()
            })
            .collect();
        // 68, then 68 + 34 = 102 → 90, then 68 + 45 = 113 → 90, ...
        assert_eq!(seen, [68.0, 90.0, 90.0, 90.0, 90.0]);
        let mut t = paper();
        (0..5).for_each(|_| _ = t.update(0, 4));
        assert_eq!(t.paper_angle_degrees(), -90.0);
        // Then it decays: −90 × 0.5.
        t.update(0, 0);
        assert_eq!(t.paper_angle_degrees(), -45.0);
    }

    #[test]
    fn counts_above_four_are_clamped() {
        let mut t = paper();
        t.update(200, 0);
        assert_eq!(t.paper_angle_degrees(), 68.0);
    }

    #[test]
    fn reset_points_straight_ahead_again() {
        let mut t = paper();
        t.update(3, 0);
        t.reset();
        assert_eq!(t.angle_degrees(), 0.0);
    }

    #[test]
    fn a_sensor_field_points_the_vector_without_memory() {
        use crate::controller::trail_field::FieldReading;
        let mut t = paper();
        t.update(4, 0); // 68 degrees right from the proximeters
        let left_fewest = FieldReading {
            markings: [3.0, 3.0, 0.0, 3.0],
            tie: 0,
        };
        let v = t.steer(&left_fewest);
        assert_eq!(t.angle_degrees(), 90.0);
        assert!((v.length() - TRAIL_VECTOR_LENGTH).abs() < 1e-15);
        assert!(v.x.abs() < 1e-15 && v.y > 0.0);
        let rear_fewest = FieldReading {
            markings: [3.0, 0.0, 3.0, 3.0],
            tie: 0,
        };
        t.steer(&rear_fewest);
        assert_eq!(t.angle_degrees(), 180.0);
        t.steer(&FieldReading::default());
        assert_eq!(t.angle_degrees(), 0.0);
    }

    #[test]
    fn rejects_out_of_range_parameters() {
        let bad = |f: fn(&mut TrailParams)| {
            let mut p = TrailParams::default();
            f(&mut p);
            TrailAvoidance::new(p).unwrap_err()
        };
        let e = bad(|p| p.decay = 1.0);
        assert_eq!(
            e.to_string(),
            "trail.decay = 1 is out of range: expected 0 <= decay < 1"
        );
        assert!(matches!(
            bad(|p| p.vector_length = -0.1),
            CoreError::OutOfRange {
                name: "trail.vector_length",
                ..
            }
        ));
        assert!(matches!(
            bad(|p| p.clamp_degrees = f64::NAN),
            CoreError::OutOfRange {
                name: "trail.clamp_degrees",
                ..
            }
        ));
        assert!(matches!(
            bad(|p| p.degrees_per_proximeter = 181.0),
            CoreError::OutOfRange { .. }
        ));
        assert_eq!(
            bad(|p| p.equal_within = -1.0).to_string(),
            "trail.equal_within = -1 is out of range: expected 0..=1000 (markings)"
        );
    }
}
