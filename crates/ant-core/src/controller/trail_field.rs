//! Trail avoidance of the simulated Pebbles of paper sections VII–VIII: instead of two
//! proximeter arrays it senses the floor area below it (a 2-D trail-sensor field)
//! partitioned into front, rear, left and right, and its trail-avoidance vector points to
//! the partition with the fewest markings.
//!
//! The rule ([`steer`]), with "about equal" meaning within `equal_within` markings:
//! - the front has fewest: straight ahead when left and right are about equal, else
//!   the front diagonal towards the side with fewer markings;
//! - otherwise a side has fewest: that side; both sides tied: left or right at random;
//! - otherwise the rear has fewest: straight back when left and right are about equal,
//!   else the rear diagonal towards the side with fewer markings.
//!
//! The order of the cases avoids turning the robot unnecessarily: when several partitions
//! are tied for fewest, the one needing the smallest turn wins (front before the sides,
//! the sides before the rear), so a robot on blank (or uniformly marked) floor drives on
//! straight. The one symmetric tie, left against right, is broken by a random draw the
//! caller supplies ([`FieldReading::tie`], from a seeded stream), so the controller keeps
//! no random state of its own.

use serde::{Deserialize, Serialize};

/// The four partitions of the sensor field, in the order of [`FieldReading::markings`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Partition {
    /// Ahead of the field's centre (between its two diagonals).
    Front = 0,
    /// Behind it.
    Rear = 1,
    /// To its left.
    Left = 2,
    /// To its right.
    Right = 3,
}

impl Partition {
    /// All four, in index order.
    pub const ALL: [Partition; 4] = [
        Partition::Front,
        Partition::Rear,
        Partition::Left,
        Partition::Right,
    ];

    /// Index into [`FieldReading::markings`].
    pub const fn index(self) -> usize {
        self as usize
    }
}

/// Default of `equal_within`: 2 markings, about one standard deviation of a partition's
/// count on floor marked at random to half its saturation, so that partitions differing
/// by chance count as equal and only trail makes them differ. A default partition (a
/// quarter of ant-sim's 0.30 × 0.16 m field, 0.012 m²) holds about 17 drop areas (3 cm
/// drops, 7.07 cm² each); each marked or not with probability ½, the count's standard
/// deviation is √(17 / 4) ≈ 2.06 (ant-sim's sensor-field tests recompute it from its
/// defaults).
///
/// With half a marking, where a single drop decides, a robot on a nearly saturated floor
/// turned at every chance difference: it turned on the spot by the wall strips that
/// saturate last and stayed there for over a minute. Measured on the 2 × 2.5 m arena with
/// drops (seed 1, 40 trials of 8 000 s; trials with a stuck robot, first cover time's mean):
/// 0.5: 5 of 40, 414 s; 1: 1, 368 s; 1.5: 1, 350 s; 2: 0, 350 s; 2.5: 0, 364 s; 3: 0,
/// 422 s; 4: 0, 480 s. The value is the noise figure above, not the scan's best, but the
/// scan was seen before it was chosen: that no robot gets stuck at it is in part a
/// calibration.
pub const DEFAULT_EQUAL_WITHIN: f64 = 2.0;

/// What the sensor field read at one control tick.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct FieldReading {
    /// Markings under each partition, indexed by [`Partition::index`], in units of one
    /// fresh drop on blank floor (so 1.0 is one drop), `>= 0`.
    pub markings: [f64; 4],
    /// A uniform random draw for tie breaking (the low bit picks left or right).
    pub tie: u32,
}

/// Where the trail-avoidance vector points.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Steer {
    /// Straight ahead (no turn).
    Forward,
    /// Ahead and to the left, 45°.
    FrontLeft,
    /// Ahead and to the right, 45°.
    FrontRight,
    /// To the left, 90°.
    Left,
    /// To the right, 90°.
    Right,
    /// Behind and to the left, 135°.
    RearLeft,
    /// Behind and to the right, 135°.
    RearRight,
    /// Straight back, 180°.
    Backward,
}

impl Steer {
    /// The direction, degrees counter-clockwise from straight ahead (backward is +180).
    pub const fn degrees(self) -> f64 {
        match self {
            Steer::Forward => 0.0,
            Steer::FrontLeft => 45.0,
            Steer::FrontRight => -45.0,
            Steer::Left => 90.0,
            Steer::Right => -90.0,
            Steer::RearLeft => 135.0,
            Steer::RearRight => -135.0,
            Steer::Backward => 180.0,
        }
    }
}

/// The direction to the partition with the fewest markings (see the module docs);
/// `equal_within >= 0` is how many markings two partitions may differ by and still count
/// as about equal. A NaN count counts as very many markings.
pub fn steer(reading: &FieldReading, equal_within: f64) -> Steer {
    let m = reading
        .markings
        .map(|x| if x.is_nan() { f64::INFINITY } else { x });
    let [front, _, left, right] = m;
    let fewest = m.iter().copied().fold(f64::INFINITY, f64::min);
    let tied = |x: f64| x <= fewest + equal_within;
    let sides_equal = (left - right).abs() <= equal_within
        || (left.is_infinite() && right.is_infinite() && left == right);
    if tied(front) {
        if sides_equal {
            Steer::Forward
        } else if left < right {
            Steer::FrontLeft
        } else {
            Steer::FrontRight
        }
    } else if tied(left) && tied(right) {
        if reading.tie & 1 == 0 {
            Steer::Left
        } else {
            Steer::Right
        }
    } else if tied(left) {
        Steer::Left
    } else if tied(right) {
        Steer::Right
    } else if sides_equal {
        Steer::Backward
    } else if left < right {
        Steer::RearLeft
    } else {
        Steer::RearRight
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The rule's cases below are spelt out for half a marking of "about equal".
    const HALF: f64 = 0.5;

    fn at(front: f64, rear: f64, left: f64, right: f64, tie: u32) -> Steer {
        steer(
            &FieldReading {
                markings: [front, rear, left, right],
                tie,
            },
            HALF,
        )
    }

    #[test]
    fn blank_or_uniform_floor_drives_on() {
        for tie in [0, 1] {
            assert_eq!(at(0.0, 0.0, 0.0, 0.0, tie), Steer::Forward);
            assert_eq!(at(7.0, 7.0, 7.0, 7.0, tie), Steer::Forward);
            // Differences within half a marking are ties too.
            assert_eq!(at(7.4, 7.0, 7.0, 7.3, tie), Steer::Forward);
        }
    }

    #[test]
    fn front_fewest_with_equal_sides_is_forward() {
        assert_eq!(at(0.0, 5.0, 3.0, 3.0, 0), Steer::Forward);
        assert_eq!(at(1.0, 5.0, 3.0, 3.4, 1), Steer::Forward);
    }

    #[test]
    fn rear_fewest_with_equal_sides_is_backward() {
        assert_eq!(at(5.0, 0.0, 3.0, 3.0, 0), Steer::Backward);
        assert_eq!(at(5.0, 1.0, 3.4, 3.0, 1), Steer::Backward);
    }

    #[test]
    fn a_side_with_fewest_is_that_side() {
        assert_eq!(at(4.0, 4.0, 1.0, 3.0, 0), Steer::Left);
        assert_eq!(at(4.0, 4.0, 3.0, 1.0, 1), Steer::Right);
        // Whatever the tie draw: only one side is fewest.
        assert_eq!(at(4.0, 4.0, 1.0, 3.0, 1), Steer::Left);
        assert_eq!(at(4.0, 4.0, 3.0, 1.0, 0), Steer::Right);
    }

    #[test]
    fn front_or_rear_fewest_with_one_side_fewer_is_a_diagonal() {
        assert_eq!(at(0.0, 5.0, 2.0, 4.0, 0), Steer::FrontLeft);
        assert_eq!(at(0.0, 5.0, 4.0, 2.0, 0), Steer::FrontRight);
        assert_eq!(at(5.0, 0.0, 2.0, 4.0, 1), Steer::RearLeft);
        assert_eq!(at(5.0, 0.0, 4.0, 2.0, 1), Steer::RearRight);
        // Just beyond "about equal" already turns.
        assert_eq!(at(0.0, 5.0, 3.0, 3.6, 0), Steer::FrontLeft);
    }

    #[test]
    fn left_and_right_tied_for_fewest_are_broken_by_the_draw() {
        assert_eq!(at(5.0, 5.0, 1.0, 1.0, 0), Steer::Left);
        assert_eq!(at(5.0, 5.0, 1.0, 1.0, 1), Steer::Right);
        assert_eq!(at(5.0, 5.0, 1.0, 1.2, 2), Steer::Left);
        assert_eq!(at(5.0, 5.0, 1.0, 1.2, 3), Steer::Right);
        // Only the low bit counts, so a uniform draw gives each side half the time.
        let lefts = (0..1000u32)
            .filter(|&t| at(5.0, 5.0, 1.0, 1.0, t.wrapping_mul(2_654_435_761)) == Steer::Left)
            .count();
        assert_eq!(lefts, 500);
    }

    #[test]
    fn ties_prefer_the_smallest_turn() {
        // Front tied with a side for fewest: the front case (a diagonal, not a side).
        assert_eq!(at(1.0, 5.0, 1.0, 4.0, 1), Steer::FrontLeft);
        // Front tied with the rear: straight on, never a U-turn.
        assert_eq!(at(1.0, 1.0, 4.0, 4.0, 1), Steer::Forward);
        // Rear tied with a side: the side (90°) rather than the rear diagonal (135°).
        assert_eq!(at(5.0, 1.0, 1.0, 4.0, 0), Steer::Left);
        assert_eq!(at(5.0, 1.0, 4.0, 1.0, 0), Steer::Right);
        // Rear tied with both sides: a side, drawn.
        assert_eq!(at(5.0, 1.0, 1.0, 1.0, 0), Steer::Left);
        assert_eq!(at(5.0, 1.0, 1.0, 1.0, 1), Steer::Right);
    }

    #[test]
    fn equal_within_zero_is_exact_and_nan_counts_as_many() {
        let r = FieldReading {
            markings: [1.0, 5.0, 2.0, 2.0 + 1e-9],
            tie: 0,
        };
        assert_eq!(steer(&r, 0.0), Steer::FrontLeft);
        assert_eq!(steer(&r, HALF), Steer::Forward);
        assert_eq!(at(f64::NAN, 5.0, 1.0, 3.0, 0), Steer::Left);
        assert_eq!(
            at(f64::NAN, f64::NAN, f64::NAN, f64::NAN, 0),
            Steer::Forward
        );
    }

    #[test]
    fn by_default_two_markings_are_about_equal_and_three_are_not() {
        let with = |m: [f64; 4]| {
            steer(
                &FieldReading {
                    markings: m,
                    tie: 0,
                },
                DEFAULT_EQUAL_WITHIN,
            )
        };
        // A nearly saturated floor: chance differences of up to two drops drive on.
        assert_eq!(with([17.0, 15.5, 16.0, 17.0]), Steer::Forward);
        assert_eq!(with([16.9, 15.0, 17.0, 15.0]), Steer::Forward);
        // A side three drops under the front and the other side turns the robot.
        assert_eq!(with([17.0, 17.0, 14.0, 17.0]), Steer::Left);
        assert_eq!(with([3.0, 9.0, 6.5, 9.0]), Steer::FrontLeft);
    }

    #[test]
    fn directions_are_the_eight_compass_points() {
        let all = [
            Steer::Forward,
            Steer::FrontLeft,
            Steer::Left,
            Steer::RearLeft,
            Steer::Backward,
            Steer::RearRight,
            Steer::Right,
            Steer::FrontRight,
        ];
        let deg: Vec<f64> = all.iter().map(|s| s.degrees()).collect();
        assert_eq!(deg, [0.0, 45.0, 90.0, 135.0, 180.0, -135.0, -90.0, -45.0]);
        assert_eq!(Partition::ALL.map(Partition::index), [0, 1, 2, 3]);
    }
}
