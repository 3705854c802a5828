//! The obstacle-avoidance behaviour (paper section V-A): one vector per infrared ranger
//! that senses something, from the sensor towards the robot centre, as long as
//! `proportionality × weight / distance`; the behaviour's vector is their sum.
//!
//! Where the six rangers sit is a parameter ([`SensorLayout`]): the paper shows the
//! placement only in its Figure 4, whose drawing is not part of the text we have.

use super::check;
use super::vector::Vec2;
use crate::CoreError;
use serde::{Deserialize, Serialize};

/// Weight of the front ranger (paper V-A: "The weight of the front obstacle sensor is
/// 1/10").
pub const FRONT_WEIGHT: f64 = 1.0 / 10.0;
/// Weight of the rear ranger (paper V-A: "the weight of the rear obstacle sensor is
/// 1/20").
pub const REAR_WEIGHT: f64 = 1.0 / 20.0;
/// Weight of the front-left and front-right rangers (paper V-A: 1/40).
pub const FRONT_SIDE_WEIGHT: f64 = 1.0 / 40.0;
/// Weight of the left and right rangers (paper V-A: 1/55).
pub const SIDE_WEIGHT: f64 = 1.0 / 55.0;

/// Body length along x, metres. Not in the paper's text: the project's reading of the
/// journal version (Pebbles III is 41 cm long); an assumption used only to place the
/// default sensors.
pub const BODY_LENGTH: f64 = 0.41;
/// Body width along y, metres (about 30 cm; same source and status as [`BODY_LENGTH`]).
pub const BODY_WIDTH: f64 = 0.30;

/// Default looking direction of the left ranger, degrees left of straight ahead (the right
/// one mirrored). The paper names a left and a right sensor and shows their lines only in
/// its Figure 4; looking straight sideways (90) they kept pushing a robot that ran along a
/// wall off it until the gap passed their 0.2 m range, so the no-trail robot left every
/// wall at 10-20 degrees and crossed the arena (92 % covered at 451 s with track slip 0.2,
/// 76 % without; paper 50-60 %). Looking 45 degrees forward they see a wall the robot
/// turns towards, not one it runs beside, and the no-trail robot moves along the walls:
/// 64 % at 451 s, none of 100 trials complete in 3 200 s (calibration table in
/// worlds/README.md, "Calibration: side rangers, slip and misses"). 60 gave 69 %.
pub const SIDE_LOOK_DEGREES: f64 = 45.0;

/// Default `c` in `c × weight / distance`. The paper says only "inversely proportional".
/// 0.3, calibrated with the simulator's 0.2 m IR range and the drive's turn gain in the
/// 2 × 2.5 m arena (worlds/README.md has the table): the vector is linear in `c / d`, so
/// Figure 4's obstacle vector (0.1367) comes from walls 0.09–0.18 m away — inside the
/// rangers' reach, as the figure's sensing rangers must be (with c = 1 they had to be
/// 0.29–0.59 m, beyond a 0.2–0.3 m range). A ranger at the end of its range then turns
/// the robot by 15–22° (side, front-side), not 35–56° as with c = 1: the robot turns
/// away from a wall until its front sensors clear and runs on near it, where c = 1 threw
/// it back across the arena. With c = 1 the no-trail robot covered 95 % of the arena at
/// 451 s (paper: 50-60 %, "moved along the walls"); with 0.3, 76 %, its centre within
/// 0.4 m of a wall half of the time; at 0.1-0.15 it bumped into walls every 25-50 s,
/// which the paper calls rare.
pub const DEFAULT_PROPORTIONALITY: f64 = 0.3;

/// Default smallest distance used, metres: a reading at or below it (including 0 and
/// negative readings from a faulty sensor) counts as this, so a vector is never infinite.
/// 1 cm is below any real IR ranger's minimum range.
pub const DEFAULT_MIN_DISTANCE: f64 = 0.01;

/// The six infrared rangers, in the paper's order (section IV: "front, front-left,
/// front-right, left, right, and rear"); the discriminant is the index into
/// [`Readings::ir`](super::Readings::ir).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Ir {
    /// Straight ahead.
    Front = 0,
    /// 45 degrees to the left (default layout).
    FrontLeft = 1,
    /// 45 degrees to the right (default layout).
    FrontRight = 2,
    /// 90 degrees to the left.
    Left = 3,
    /// 90 degrees to the right.
    Right = 4,
    /// Straight back.
    Rear = 5,
}

impl Ir {
    /// All six, in index order.
    pub const ALL: [Ir; 6] = [
        Ir::Front,
        Ir::FrontLeft,
        Ir::FrontRight,
        Ir::Left,
        Ir::Right,
        Ir::Rear,
    ];

    /// Index into a six-element reading array.
    pub const fn index(self) -> usize {
        self as usize
    }
}

/// One value per ranger, by name, so that world files read `front = …, rear = …`; a
/// sensor left out of a world file keeps its default.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
#[serde(bound(deserialize = "T: Deserialize<'de>, PerSensor<T>: Default"))]
pub struct PerSensor<T> {
    /// Front ranger.
    pub front: T,
    /// Front-left ranger.
    pub front_left: T,
    /// Front-right ranger.
    pub front_right: T,
    /// Left ranger.
    pub left: T,
    /// Right ranger.
    pub right: T,
    /// Rear ranger.
    pub rear: T,
}

impl<T: Copy> PerSensor<T> {
    /// The value for `ir`.
    pub fn get(&self, ir: Ir) -> T {
        self.to_array()[ir.index()]
    }

    /// The six values in [`Ir`] index order.
    pub fn to_array(&self) -> [T; 6] {
        [
            self.front,
            self.front_left,
            self.front_right,
            self.left,
            self.right,
            self.rear,
        ]
    }
}

/// Where a ranger sits and where it looks.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorPlacement {
    /// Position on the body, metres forward of the centre.
    pub x: f64,
    /// Position on the body, metres left of the centre.
    pub y: f64,
    /// Direction the ranger looks, degrees counter-clockwise from forward. The controller
    /// needs it only for a sensor at the centre; a simulator casts its ray along it.
    pub direction_degrees: f64,
}

impl SensorPlacement {
    /// A sensor where a ray from the body centre at `direction_degrees` leaves a
    /// `length` × `width` footprint (x along the length), looking outwards along that ray.
    pub fn on_footprint(direction_degrees: f64, length: f64, width: f64) -> Self {
        let (sin, cos) = direction_degrees.to_radians().sin_cos();
        // Distance along the ray to the nearer of the two rectangle sides it meets.
        let reach_x = if cos.abs() > 1e-12 {
            0.5 * length / cos.abs()
        } else {
            f64::INFINITY
        };
        let reach_y = if sin.abs() > 1e-12 {
            0.5 * width / sin.abs()
        } else {
            f64::INFINITY
        };
        let r = reach_x.min(reach_y);
        // Snap the rounding noise of sin/cos at multiples of 90 degrees to exact zeros.
        let snap = |v: f64| if v.abs() < 1e-12 { 0.0 } else { v };
        Self {
            x: snap(r * cos),
            y: snap(r * sin),
            direction_degrees,
        }
    }

    /// Unit vector from the sensor to the body centre; for a sensor at the centre, the
    /// opposite of its looking direction.
    pub fn towards_centre(&self) -> Vec2 {
        let p = Vec2::new(self.x, self.y);
        let r = p.length();
        if r > 1e-9 {
            // Divide (not multiply by 1/r) so that axis-aligned sensors give exact units.
            Vec2::new(-p.x / r, -p.y / r)
        } else {
            -Vec2::from_polar(1.0, self.direction_degrees.to_radians())
        }
    }
}

/// Placement of the six rangers.
pub type SensorLayout = PerSensor<SensorPlacement>;

/// The default layout. Pebbles' real sensor positions are not in the paper's text, so
/// each ranger sits where a ray at its nominal angle (0, ±45, ±90, 180 degrees) leaves a
/// 0.41 × 0.30 m footprint: front (0.205, 0), front-left (0.15, 0.15), left (0, 0.15),
/// rear (−0.205, 0) and mirror images. Each looks radially outwards from there except the
/// side rangers, which look [`SIDE_LOOK_DEGREES`] forward. Each vector still points from
/// its sensor to the body centre (paper V-A), e.g. the front-left one 135 degrees to the
/// right and the left one straight to the right.
impl Default for SensorLayout {
    fn default() -> Self {
        on_body(BODY_LENGTH, BODY_WIDTH)
    }
}

/// The default layout's rule on another body: each ranger sits where a ray at its nominal
/// angle leaves a `length` × `width` footprint and looks as in the default layout. A simulator
/// uses it when a world gives its robot another size but leaves the layout alone, so the
/// rangers stay on the body.
pub fn on_body(length: f64, width: f64) -> SensorLayout {
    let at = |direction| SensorPlacement::on_footprint(direction, length, width);
    SensorLayout {
        front: at(0.0),
        front_left: at(45.0),
        front_right: at(-45.0),
        left: SensorPlacement {
            direction_degrees: SIDE_LOOK_DEGREES,
            ..at(90.0)
        },
        right: SensorPlacement {
            direction_degrees: -SIDE_LOOK_DEGREES,
            ..at(-90.0)
        },
        rear: at(180.0),
    }
}

/// Per-ranger weights.
pub type IrWeights = PerSensor<f64>;

/// The paper's weights: front 1/10, front-left/right 1/40, left/right 1/55, rear 1/20.
impl Default for IrWeights {
    fn default() -> Self {
        Self {
            front: FRONT_WEIGHT,
            front_left: FRONT_SIDE_WEIGHT,
            front_right: FRONT_SIDE_WEIGHT,
            left: SIDE_WEIGHT,
            right: SIDE_WEIGHT,
            rear: REAR_WEIGHT,
        }
    }
}

/// Parameters of the obstacle-avoidance behaviour.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ObstacleParams {
    /// `c` in `c × weight / distance` ([`DEFAULT_PROPORTIONALITY`]); `>= 0`.
    pub proportionality: f64,
    /// Per-ranger weights (the paper's, [`IrWeights::default`]); each `>= 0`.
    pub weights: IrWeights,
    /// Readings below this count as this ([`DEFAULT_MIN_DISTANCE`]); `> 0`.
    pub min_distance: f64,
}

impl Default for ObstacleParams {
    fn default() -> Self {
        Self {
            proportionality: DEFAULT_PROPORTIONALITY,
            weights: IrWeights::default(),
            min_distance: DEFAULT_MIN_DISTANCE,
        }
    }
}

const NAMES: [[&str; 4]; 6] = [
    [
        "obstacle.weights.front",
        "layout.front.x",
        "layout.front.y",
        "layout.front.direction_degrees",
    ],
    [
        "obstacle.weights.front_left",
        "layout.front_left.x",
        "layout.front_left.y",
        "layout.front_left.direction_degrees",
    ],
    [
        "obstacle.weights.front_right",
        "layout.front_right.x",
        "layout.front_right.y",
        "layout.front_right.direction_degrees",
    ],
    [
        "obstacle.weights.left",
        "layout.left.x",
        "layout.left.y",
        "layout.left.direction_degrees",
    ],
    [
        "obstacle.weights.right",
        "layout.right.x",
        "layout.right.y",
        "layout.right.direction_degrees",
    ],
    [
        "obstacle.weights.rear",
        "layout.rear.x",
        "layout.rear.y",
        "layout.rear.direction_degrees",
    ],
];

impl ObstacleParams {
    /// Checks every field against its documented range.
    pub fn validate(&self) -> Result<(), CoreError> {
        let c = self.proportionality;
        check("obstacle.proportionality", c, c >= 0.0, ">= 0")?;
        let m = self.min_distance;
        check("obstacle.min_distance", m, m > 0.0, "> 0")?;
        for (w, names) in self.weights.to_array().into_iter().zip(NAMES) {
            check(names[0], w, w >= 0.0, ">= 0")?;
        }
        Ok(())
    }
}

/// Checks that every coordinate of `layout` is finite (any placement is allowed).
pub fn validate_layout(layout: &SensorLayout) -> Result<(), CoreError> {
    for (s, names) in layout.to_array().into_iter().zip(NAMES) {
        check(names[1], s.x, true, "finite")?;
        check(names[2], s.y, true, "finite")?;
        check(names[3], s.direction_degrees, true, "finite")?;
    }
    Ok(())
}

/// The obstacle-avoidance behaviour, with per-ranger direction and gain precomputed.
#[derive(Debug, Clone, PartialEq)]
pub struct ObstacleAvoidance {
    towards_centre: [Vec2; 6],
    /// `proportionality × weight` per ranger.
    gain: [f64; 6],
    min_distance: f64,
}

impl ObstacleAvoidance {
    /// The behaviour for `layout` and `params`; fails if either is out of range.
    pub fn new(layout: &SensorLayout, params: &ObstacleParams) -> Result<Self, CoreError> {
        validate_layout(layout)?;
        params.validate()?;
        Ok(Self {
            towards_centre: layout.to_array().map(|s| s.towards_centre()),
            gain: params
                .weights
                .to_array()
                .map(|w| params.proportionality * w),
            min_distance: params.min_distance,
        })
    }

    /// The vector one ranger contributes for an obstacle `distance` metres away: from the
    /// sensor towards the centre, `c × weight / distance` long. A distance that is NaN
    /// contributes nothing; one at or below `min_distance` counts as `min_distance`.
    pub fn contribution(&self, ir: Ir, distance: f64) -> Vec2 {
        if distance.is_nan() {
            return Vec2::ZERO;
        }
        let i = ir.index();
        // +inf gives an exact zero vector, which is right: nothing is near.
        self.towards_centre[i] * (self.gain[i] / distance.max(self.min_distance))
    }

    /// The behaviour's vector: the sum over the rangers that sense something (`Some`).
    pub fn vector(&self, ir: &[Option<f64>; 6]) -> Vec2 {
        Ir::ALL
            .iter()
            .zip(ir)
            .fold(Vec2::ZERO, |sum, (&s, d)| match d {
                Some(d) => sum + self.contribution(s, *d),
                None => sum,
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// The paper's weights with c = 1, so that a vector's length is `weight / distance`.
    fn paper() -> ObstacleAvoidance {
        let p = ObstacleParams {
            proportionality: 1.0,
            ..Default::default()
        };
        ObstacleAvoidance::new(&SensorLayout::default(), &p).unwrap()
    }

    fn only(ir: Ir, d: f64) -> [Option<f64>; 6] {
        let mut r = [None; 6];
        r[ir.index()] = Some(d);
        r
    }

    #[test]
    fn default_layout_sits_on_the_footprint() {
        let l = SensorLayout::default();
        assert_eq!((l.front.x, l.front.y), (0.205, 0.0));
        assert_eq!((l.rear.x, l.rear.y), (-0.205, 0.0));
        assert_eq!((l.left.x, l.left.y), (0.0, 0.15));
        assert_eq!((l.right.x, l.right.y), (0.0, -0.15));
        assert!((l.front_left.x - 0.15).abs() < 1e-12 && (l.front_left.y - 0.15).abs() < 1e-12);
        assert!((l.front_right.x - 0.15).abs() < 1e-12 && (l.front_right.y + 0.15).abs() < 1e-12);
        // Radial looks, except the side rangers, which look 45 degrees forward.
        assert_eq!(SIDE_LOOK_DEGREES, 45.0);
        let looks = l.to_array().map(|p| p.direction_degrees);
        assert_eq!(looks, [0.0, 45.0, -45.0, 45.0, -45.0, 180.0]);
        // Their vectors still point from the sensor to the centre: straight sideways.
        assert_eq!(l.left.towards_centre(), Vec2::new(0.0, -1.0));
        assert_eq!(l.right.towards_centre(), Vec2::new(0.0, 1.0));
        // A larger body keeps the rule.
        let big = on_body(0.6, 0.4);
        assert_eq!(
            (big.left.x, big.left.y, big.left.direction_degrees),
            (0.0, 0.2, 45.0)
        );
    }

    #[test]
    fn weights_are_the_papers() {
        let w = IrWeights::default().to_array();
        assert_eq!(w, [0.1, 0.025, 0.025, 1.0 / 55.0, 1.0 / 55.0, 0.05]);
        assert_eq!(IrWeights::default().get(Ir::Rear), 1.0 / 20.0);
    }

    /// A wall straight ahead at 0.2 m: a vector pointing straight back, c × w / d long.
    #[test]
    fn wall_ahead_pushes_straight_back() {
        let v = paper().vector(&only(Ir::Front, 0.2));
        assert_eq!(v, Vec2::new(-0.1 / 0.2, 0.0));
        assert!((v.length() - 0.5).abs() < 1e-15);
        assert_eq!(v.angle(), PI);
        // c scales it linearly.
        let p = ObstacleParams {
            proportionality: 2.0,
            ..Default::default()
        };
        let twice = ObstacleAvoidance::new(&SensorLayout::default(), &p).unwrap();
        assert_eq!(twice.vector(&only(Ir::Front, 0.2)), v * 2.0);
        let default = ObstacleAvoidance::new(&SensorLayout::default(), &Default::default());
        let d = default.unwrap().vector(&only(Ir::Front, 0.2));
        assert!((d.x - v.x * DEFAULT_PROPORTIONALITY).abs() < 1e-15 && d.y == 0.0);
    }

    #[test]
    fn each_sensor_points_to_the_centre_with_its_weight() {
        let o = paper();
        let cases = [
            (Ir::Rear, 0.0, 0.05),
            (Ir::Left, -90.0, 1.0 / 55.0),
            (Ir::Right, 90.0, 1.0 / 55.0),
            (Ir::FrontLeft, -135.0, 0.025),
            (Ir::FrontRight, 135.0, 0.025),
        ];
        for (ir, degrees, w) in cases {
            let v = o.vector(&only(ir, 0.5));
            assert!((v.length() - w / 0.5).abs() < 1e-15, "{ir:?}");
            assert!(
                (v.angle() - f64::to_radians(degrees)).abs() < 1e-12,
                "{ir:?}: {}",
                v.angle()
            );
        }
    }

    #[test]
    fn symmetric_sides_cancel_laterally() {
        let o = paper();
        let mut r = [None; 6];
        r[Ir::Left.index()] = Some(0.3);
        r[Ir::Right.index()] = Some(0.3);
        assert_eq!(o.vector(&r), Vec2::ZERO);
        r[Ir::FrontLeft.index()] = Some(0.4);
        r[Ir::FrontRight.index()] = Some(0.4);
        let v = o.vector(&r);
        assert!(v.y.abs() < 1e-15);
        assert!((v.x + 2.0 * 0.025 / 0.4 * (PI / 4.0).cos()).abs() < 1e-15);
        // Front and rear at distances in the ratio of their weights cancel too.
        let v = o.vector(&[Some(0.4), None, None, None, None, Some(0.2)]);
        assert!(v.length() < 1e-15);
    }

    #[test]
    fn nothing_sensed_is_zero() {
        assert_eq!(paper().vector(&[None; 6]), Vec2::ZERO);
        assert_eq!(paper().vector(&only(Ir::Front, f64::INFINITY)), Vec2::ZERO);
        assert_eq!(paper().vector(&only(Ir::Front, f64::NAN)), Vec2::ZERO);
    }

    #[test]
    fn zero_and_negative_distances_are_clamped() {
        let o = paper();
        let expected = Vec2::new(-0.1 / DEFAULT_MIN_DISTANCE, 0.0);
        for d in [
            0.0,
            -0.0,
            -3.0,
            1e-300,
            DEFAULT_MIN_DISTANCE,
            f64::NEG_INFINITY,
        ] {
            assert_eq!(o.vector(&only(Ir::Front, d)), expected, "{d}");
        }
    }

    #[test]
    fn sensor_at_the_centre_uses_its_direction() {
        let s = SensorPlacement {
            x: 0.0,
            y: 0.0,
            direction_degrees: 90.0,
        };
        let u = s.towards_centre();
        assert!(u.x.abs() < 1e-15 && (u.y + 1.0).abs() < 1e-15);
    }

    #[test]
    fn rejects_bad_parameters() {
        let mut p = ObstacleParams::default();
        p.weights.left = -1.0;
        let e = ObstacleAvoidance::new(&SensorLayout::default(), &p).unwrap_err();
        assert_eq!(
            e.to_string(),
            "obstacle.weights.left = -1 is out of range: expected >= 0"
        );
        let p = ObstacleParams {
            min_distance: 0.0,
            ..Default::default()
        };
        assert!(ObstacleAvoidance::new(&SensorLayout::default(), &p).is_err());
        let mut l = SensorLayout::default();
        l.rear.y = f64::NAN;
        let e = ObstacleAvoidance::new(&l, &ObstacleParams::default()).unwrap_err();
        assert!(matches!(
            e,
            CoreError::OutOfRange {
                name: "layout.rear.y",
                ..
            }
        ));
    }
}
