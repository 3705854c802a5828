//! Combining the two behaviours (paper section V-C): "Pebbles always calculates the
//! weighted average of the obstacle-avoidance and trail-avoidance vectors and moves in
//! the direction of the resulting vector with a speed that is proportional to the length
//! of this vector", the obstacle weight being the larger.
//!
//! The paper gives no weights. Its Figure 4 numbers pin their *ratio* and contradict
//! the word "average": the obstacle vector (0.1367, 137° right) and the trail vector
//! (0.1, 34° left) combine to (0.0410, about 114° right), which is their plain sum
//! (0.04103 at 114.6° right) — a weighted average with weights adding up to 1 is at most
//! half that long near that direction. Solving `wo·O + wt·T = R` gives wo = 1.016,
//! wt = 1.024, and over the rounding of the printed numbers the ratio wo/wt stays within
//! 0.953–1.035 (see `tests/controller_figure4.rs`). The defaults take a ratio inside the
//! part of that window that also satisfies the text (wo > wt). Since only the direction
//! and a speed *proportional* to the length matter, the factor two between "sum" and
//! "average" is absorbed by the speed gain.

use super::Command;
use super::vector::Vec2;

/// Default weight of the obstacle-avoidance vector. Not in the paper (see the module
/// docs): with [`DEFAULT_TRAIL_WEIGHT`] the ratio is 0.505/0.495 = 1.020, larger than
/// one as the text demands and inside the 0.953–1.035 window Figure 4 allows. The two add
/// up to 1, so the average equals the weighted sum. To be calibrated — together with the
/// obstacle behaviour's `proportionality`, with which it is interchangeable.
pub const DEFAULT_OBSTACLE_WEIGHT: f64 = 0.505;
/// Default weight of the trail-avoidance vector (see [`DEFAULT_OBSTACLE_WEIGHT`]).
pub const DEFAULT_TRAIL_WEIGHT: f64 = 0.495;

// "The weight of the obstacle-avoidance behavior is larger than the weight of the
// trail-avoidance behavior" (V-C), checked when compiling.
const _: () = assert!(DEFAULT_OBSTACLE_WEIGHT > DEFAULT_TRAIL_WEIGHT);

/// Default speed per unit of combined-vector length, m/s. With no obstacle and no trail
/// the combined vector is the trail vector times the trail weight, 0.1 × 0.495, so
/// Pebbles cruises at 4 × 0.0495 ≈ 0.2 m/s (a plausible Pebbles speed; the paper gives
/// none). To be calibrated against the paper's cover times.
pub const DEFAULT_SPEED_GAIN: f64 = 4.0;
/// Default top speed, m/s. To be calibrated.
pub const DEFAULT_MAX_SPEED: f64 = 0.25;
/// Default half-width of the band next to ±π in which the turn direction is held, rad
/// (90°: every heading behind the robot). Not in the paper. A combined vector behind the
/// robot makes it turn on the spot (the drive's cosine slowdown stops it), and in a corner
/// the small sideways part of that vector changes sign as the robot turns: with no hold it
/// flipped between about +179° and −179° and the robot dithered for good (2 × 2.5 m arena,
/// seed 3); with a 20° band it still swung between +130° and −157° for good, the walls
/// and its own fresh trail taking turns (arena, seed 1, trial 131 of 200: stuck from
/// 300 s, coverage 1 never completed in 12 000 s). Holding the direction while the target
/// stays behind — turn one way until the robot can move forward again — ends both: see
/// worlds/README.md for the measured stuck rates.
pub const DEFAULT_TURN_HOLD_BAND: f64 = std::f64::consts::FRAC_PI_2;

/// The weighted average `(wo·obstacle + wt·trail) / (wo + wt)`; the zero vector if both
/// weights are zero (which validation refuses).
pub fn weighted_average(
    obstacle: Vec2,
    trail: Vec2,
    obstacle_weight: f64,
    trail_weight: f64,
) -> Vec2 {
    let total = obstacle_weight + trail_weight;
    if total > 0.0 {
        (obstacle * obstacle_weight + trail * trail_weight) * (1.0 / total)
    } else {
        Vec2::ZERO
    }
}

/// The command to move along `combined`: its direction as the heading, and
/// `speed_gain × length` limited to `0..=max_speed` as the speed.
pub fn command(combined: Vec2, speed_gain: f64, max_speed: f64) -> Command {
    let speed = speed_gain * combined.length();
    Command {
        heading: combined.angle(),
        speed: if speed.is_finite() {
            speed.clamp(0.0, max_speed)
        } else {
            max_speed
        },
        reverse: false,
    }
}

/// `heading` with the turn direction held near ±π (hysteresis): if `heading` and
/// `previous` (the heading of the previous tick; 0 for none) are both within `band` of ±π
/// and point opposite ways round, `heading` is mirrored to the side of `previous`, so that
/// a robot turning on the spot towards a direction behind it keeps turning the same way
/// until that direction comes out of the band. The result is in (−π, π] like `heading`;
/// otherwise `heading` is returned unchanged.
pub fn hold_turn(heading: f64, previous: f64, band: f64) -> f64 {
    use std::f64::consts::PI;
    let behind = |h: f64| h.abs() > PI - band;
    if behind(heading) && behind(previous) && heading * previous < 0.0 {
        if previous > 0.0 {
            heading.abs()
        } else {
            // −π is outside (−π, π]: the nearest heading inside turns the same way.
            (-heading.abs()).max(-PI.next_down())
        }
    } else {
        heading
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn headings_alternating_around_pi_turn_one_way() {
        let band = DEFAULT_TURN_HOLD_BAND;
        // The flip-flop seen in the corner trap: ±179°, ±178°, ... alternating.
        let mut previous = 0.0;
        let mut signs = Vec::new();
        for i in 0..20 {
            let off = (1.0 + 0.5 * f64::from(i % 3)).to_radians();
            let raw = if i % 2 == 0 { PI - off } else { -(PI - off) };
            let held = hold_turn(raw, previous, band);
            assert_eq!(held.abs(), raw.abs(), "only the side changes");
            signs.push(held.signum());
            previous = held;
        }
        assert!(signs.iter().all(|&s| s == signs[0]), "{signs:?}");
        // The other way round when the first tick turned right.
        let first = hold_turn(-(PI - 0.01), 0.0, band);
        assert!(first < 0.0);
        assert!(hold_turn(PI - 0.02, first, band) < 0.0);
        // Exactly π after a right turn stays inside (−π, π].
        let h = hold_turn(PI, -3.0, band);
        assert!(h > -PI && h < -3.1, "{h}");
    }

    #[test]
    fn headings_outside_the_band_are_followed() {
        let band = 20f64.to_radians();
        // 150° left after a right turn: outside a 20° band, so it turns left.
        assert_eq!(
            hold_turn(150f64.to_radians(), -3.0, band),
            150f64.to_radians()
        );
        assert_eq!(hold_turn(-0.3, 0.5, band), -0.3);
        // Inside the band but on the same side as before: unchanged.
        assert_eq!(hold_turn(3.0, 2.9, band), 3.0);
        // No previous turn, or a previous one in front: unchanged; a zero band switches
        // the hold off.
        assert_eq!(hold_turn(-3.1, 0.0, band), -3.1);
        assert_eq!(hold_turn(-3.1, 0.3, DEFAULT_TURN_HOLD_BAND), -3.1);
        assert_eq!(hold_turn(-3.1, 3.1, 0.0), -3.1);
        assert_eq!(DEFAULT_TURN_HOLD_BAND, std::f64::consts::FRAC_PI_2);
    }

    /// The corner trap of the 2 × 2.5 m arena (seed 1, trial 131): turning left on the
    /// spot from 130°, the vector swung to −157° and back to +140° every six ticks. With
    /// the default band the robot keeps turning left while the target is behind it, and
    /// follows it again once it comes in front.
    #[test]
    fn a_turn_on_the_spot_keeps_its_direction_while_the_target_is_behind() {
        let band = DEFAULT_TURN_HOLD_BAND;
        let mut previous = 0.0;
        let mut out = Vec::new();
        for raw in [
            140.0, 144.0, -157.0, -180.0, -174.0, 144.0, -120.0, -60.0, 20.0f64,
        ] {
            previous = hold_turn(raw.to_radians(), previous, band);
            out.push(previous.to_degrees().round());
        }
        assert_eq!(
            out,
            [140.0, 144.0, 157.0, 180.0, 174.0, 144.0, 120.0, -60.0, 20.0]
        );
    }

    #[test]
    fn average_weights_the_two_vectors() {
        let o = Vec2::new(-1.0, 0.0);
        let t = Vec2::new(0.0, 1.0);
        assert_eq!(weighted_average(o, t, 1.0, 1.0), Vec2::new(-0.5, 0.5));
        assert_eq!(weighted_average(o, t, 3.0, 1.0), Vec2::new(-0.75, 0.25));
        // Only the ratio matters.
        assert_eq!(
            weighted_average(o, t, 6.0, 2.0),
            weighted_average(o, t, 3.0, 1.0)
        );
        assert_eq!(weighted_average(o, t, 1.0, 0.0), o);
        assert_eq!(weighted_average(o, t, 0.0, 0.0), Vec2::ZERO);
    }

    #[test]
    fn default_weights_sum_to_one_within_the_figure_4_window() {
        assert_eq!(DEFAULT_OBSTACLE_WEIGHT + DEFAULT_TRAIL_WEIGHT, 1.0);
        let ratio = DEFAULT_OBSTACLE_WEIGHT / DEFAULT_TRAIL_WEIGHT;
        assert!(ratio > 1.0 && ratio < 1.035, "{ratio}");
    }

    #[test]
    fn speed_is_proportional_to_length_and_limited() {
        let c = command(Vec2::new(0.0, 0.05), 4.0, 0.25);
        assert!((c.speed - 0.2).abs() < 1e-15);
        assert!((c.heading - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
        assert!(!c.reverse);
        assert_eq!(command(Vec2::new(1.0, 0.0), 4.0, 0.25).speed, 0.25);
        assert_eq!(
            command(Vec2::ZERO, 4.0, 0.25),
            Command {
                heading: 0.0,
                speed: 0.0,
                reverse: false
            }
        );
        // Cruising: no obstacle, no trail.
        let cruise = command(
            weighted_average(
                Vec2::ZERO,
                Vec2::new(0.1, 0.0),
                DEFAULT_OBSTACLE_WEIGHT,
                DEFAULT_TRAIL_WEIGHT,
            ),
            DEFAULT_SPEED_GAIN,
            DEFAULT_MAX_SPEED,
        );
        assert!((cruise.speed - 0.198).abs() < 1e-12);
    }
}
