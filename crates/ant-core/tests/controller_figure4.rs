//! The paper's Figure 4 navigation example (section V), reproduced through the public
//! API as far as its text allows.
//!
//! The text gives three results but not the distances behind them:
//! - obstacle vector: length 0.1367, "about 137 degrees to the right"; the front,
//!   front-left, left and rear rangers sense walls;
//! - trail vector: length 0.1, "about 34 degrees to the left", the trail having been
//!   under the right array "for the last 10 to 15 centimeters";
//! - combined: length 0.0410, "about 114 degrees to the right", obstacle weight larger.
//!
//! Findings (arithmetic in the tests below):
//! 1. The combined vector is the *plain sum* of the other two: 0.1367 @ 137° right plus
//!    0.1 @ 34° left = 0.04103 @ 114.6° right. A weighted *average* (weights adding up
//!    to 1) cannot give it: matching its x component needs an obstacle share of 0.5445,
//!    its y component 0.6261. Solving `wo·O + wt·T = R` gives wo = 1.016, wt = 1.024;
//!    over the rounding of the printed numbers wo/wt stays in 0.953–1.035, so the text's
//!    "obstacle weight larger" holds, if at all, by at most 3.5 %.
//! 2. With the default sensor layout and c = 1, readings front 0.59 m, front-left
//!    0.58 m, left 0.29 m and rear 0.50 m (found by a search over whole centimetres)
//!    give the obstacle vector to the printed precision; the vector is linear in c / d,
//!    so with the default c = 0.3 the same vector comes from 0.3 × those distances
//!    (0.09–0.18 m, inside the simulated rangers' 0.2 m reach), which the tests use; one right proximeter sensing
//!    for nine ticks (1.8 s; 10–15 cm at 6–8 cm/s) gives the trail vector; and
//!    their equal-weight sum gives the combined vector to the printed precision.
//!    These distances are one fit among many, not the figure's.

use ant_core::controller::angle::to_paper_degrees;
use ant_core::controller::combination::weighted_average;
use ant_core::controller::obstacle_avoidance::{DEFAULT_PROPORTIONALITY, Ir};
use ant_core::controller::{Pebbles, PebblesParams, Readings, Vec2};

fn figure4_readings() -> Readings {
    let mut r = Readings {
        right_trail: 1,
        ..Default::default()
    };
    // The c = 1 fit, scaled to the default proportionality (module docs, finding 2).
    let c = DEFAULT_PROPORTIONALITY;
    r.ir[Ir::Front.index()] = Some(0.59 * c);
    r.ir[Ir::FrontLeft.index()] = Some(0.58 * c);
    r.ir[Ir::Left.index()] = Some(0.29 * c);
    r.ir[Ir::Rear.index()] = Some(0.50 * c);
    r
}

/// Rounds to `digits` decimals, as the paper prints.
fn round(x: f64, digits: i32) -> f64 {
    let k = 10f64.powi(digits);
    (x * k).round() / k
}

/// Runs `params` on the Figure 4 readings for nine ticks; returns the controller.
fn run(params: PebblesParams) -> (Pebbles, ant_core::controller::Command) {
    let mut p = Pebbles::new(params).unwrap();
    let r = figure4_readings();
    let mut command = p.tick(&r);
    for _ in 1..9 {
        command = p.tick(&r);
    }
    (p, command)
}

#[test]
fn obstacle_vector_is_0_1367_at_137_degrees_right() {
    let (p, _) = run(PebblesParams::default());
    let o = p.vectors().obstacle;
    assert_eq!(round(o.length(), 4), 0.1367, "{}", o.length());
    assert_eq!(to_paper_degrees(o.angle()).round(), 137.0);
}

#[test]
fn trail_vector_is_0_1_at_34_degrees_left() {
    let (p, _) = run(PebblesParams::default());
    let t = p.vectors().trail;
    assert!((t.length() - 0.1).abs() < 1e-15);
    // 34 × (1 − 0.5^9) = 33.93 degrees to the left: negative in the paper's convention.
    assert_eq!(
        p.trail().paper_angle_degrees(),
        -34.0 * (1.0 - 0.5f64.powi(9))
    );
    assert_eq!(to_paper_degrees(t.angle()).round(), -34.0);
}

#[test]
fn combined_vector_is_the_equal_weight_sum() {
    let equal = PebblesParams {
        obstacle_weight: 1.0,
        trail_weight: 1.0,
        ..Default::default()
    };
    let (p, command) = run(equal.clone());
    let v = p.vectors();
    let sum = v.obstacle + v.trail;
    assert_eq!(round(sum.length(), 4), 0.0410, "{}", sum.length());
    assert_eq!(to_paper_degrees(sum.angle()).round(), 114.0);
    // The controller's average has the same direction and half the length; the speed
    // gain absorbs the factor.
    assert_eq!(v.combined, weighted_average(v.obstacle, v.trail, 1.0, 1.0));
    assert!((v.combined.length() * 2.0 - sum.length()).abs() < 1e-15);
    assert!((command.heading - sum.angle()).abs() < 1e-12);
    // "This disagreement results in a short overall vector and thus a slow speed": 0.41
    // of the cruising speed (trail vector alone) under the same weights.
    let cruise = Pebbles::new(equal)
        .unwrap()
        .tick(&Readings::default())
        .speed;
    assert_eq!(
        round(command.speed / cruise, 2),
        0.41,
        "{} vs {cruise}",
        command.speed
    );
}

/// The arithmetic behind finding 1, on the printed numbers alone.
#[test]
fn the_printed_numbers_fit_a_sum_not_an_average() {
    let o = Vec2::from_polar(0.1367, (-137f64).to_radians());
    let t = Vec2::from_polar(0.1, 34f64.to_radians());
    let r = Vec2::from_polar(0.0410, (-114f64).to_radians());
    let sum = o + t;
    assert_eq!(round(sum.length(), 4), 0.0410);
    assert!((to_paper_degrees(sum.angle()) - 114.59).abs() < 0.01);
    // Weighted average a·O + (1 − a)·T = R, solved per component.
    let a_x = (t.x - r.x) / (t.x - o.x);
    let a_y = (t.y - r.y) / (t.y - o.y);
    assert_eq!((round(a_x, 4), round(a_y, 4)), (0.5445, 0.6261));
    // Free weights wo·O + wt·T = R (Cramer's rule).
    let det = o.x * t.y - t.x * o.y;
    let wo = (r.x * t.y - t.x * r.y) / det;
    let wt = (o.x * r.y - r.x * o.y) / det;
    assert_eq!((round(wo, 3), round(wt, 3)), (1.016, 1.024));
}

/// The defaults (obstacle weight 0.505, trail weight 0.495: larger, as the text says)
/// turn Pebbles a little further right than the figure, still within 2.5 degrees.
#[test]
fn defaults_stay_close_to_the_figure() {
    let (_, command) = run(PebblesParams::default());
    let heading = to_paper_degrees(command.heading);
    assert!(heading > 114.0 && heading < 116.5, "{heading}");
}
