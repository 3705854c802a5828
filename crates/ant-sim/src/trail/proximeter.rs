//! The trail sensors (paper section IV): two one-dimensional arrays of four proximeters,
//! left and right of the pen, each array covering about 4 × 1 cm of floor. On Pebbles a
//! micro-controller samples every proximeter about [`SAMPLE_RATE_HZ`] times a second and
//! keeps the darkest value, the host reads it about [`READ_RATE_HZ`] times a second,
//! thresholds it, and the value is reset — "this allows Pebbles to move fast without
//! missing trails".
//!
//! [`ProximeterBank::sample`] is that max-hold, called every physics step. A physics step
//! (60-240 Hz) is 10-30 real samples, and at 0.25 m/s the real robot samples every
//! 0.125 mm, far below the 5 mm cell: its sampling is continuous at our resolution. So
//! each sample takes the darkest cell under the footprint's whole **swept** area since the
//! previous sample (the hexagon a rectangle sweeps when it translates; the footprint keeps
//! the current heading, and the eight share one sweep direction, errors below 0.3 mm at
//! 60 Hz, growing with the turn per step to about twice that at the default 30 Hz), and a
//! 2 mm line crossed between two physics steps is not missed (tested).
//! Each array first tests one box holding its four swept footprints against the raster's
//! occupancy map: over white floor there is nothing to hold, and nothing is read; and a
//! sensor whose held value already reaches the threshold reads nothing more until the
//! next read, which could not count it twice.
//! [`ProximeterBank::read`] thresholds the held values, counts the sensing proximeters per
//! side, and resets them.
//!
//! # Why the robot does not sense the line it is drawing
//!
//! The tip lays the line where it is *now*; every earlier bit of line lies on the path
//! the tip came along. In the robot frame that path leaves the tip backwards (driving
//! straight), backwards and to the outside of a curve (turning while driving), and — the
//! one hard case — sideways when the tracked robot spins on the spot, because the tip sits
//! ahead of the pivot and moves on a circle of radius `pen.x` through the places the
//! arrays beside it are about to occupy. With the pivot anywhere on the body's axis
//! behind the tip, every circle the tip can move on (forward motion, any turning radius)
//! keeps the freshly drawn part on the side of the tip away from the points strictly
//! ahead of the line's front edge: such points only meet the line after more than half a
//! turn. The paper's arrays sit "to the right and left of the pen"; the default footprints
//! therefore sit beside the tip and just ahead of it: their rear edges 3 mm ahead of the
//! line's front edge (centres 12 mm ahead of the tip), their inner edges 2 mm outside the
//! line, so a straight run, any curve and a spin on the spot never read the robot's own
//! fresh line (tested), while a trail crossing ahead is still read the moment the tip
//! reaches it. What remains — reversing over one's own line during a bump escape, or
//! circling back onto it — the real robot would sense too.
//!
//! On a tight turn the tip heads almost straight for the spot a sensor's inner corner
//! occupied some 30 ms earlier: the real sensor never sees that ink, because it is not
//! there yet when the sensor passes. A simulation step must keep that order, so
//! [`TrailRig`](super::TrailRig) samples the proximeters *before* the pen draws the step's
//! stroke (drawing first made the robot read its own line on 0.3 m turns).

use super::error::{TrailError, check_inside_body, check_range, wide};
use super::pose::{Frame, RobotPose};
use super::raster::TrailRaster;
use super::scan::SweepAxes;
use serde::{Deserialize, Serialize};

/// How often Pebbles' micro-controller samples each proximeter: "approximately 2000
/// times a second" (paper section IV). The simulation's sweep is the continuous limit of
/// it (module docs).
pub const SAMPLE_RATE_HZ: f64 = 2000.0;

/// How often the host reads, thresholds and resets the held values: "approximately every
/// five times a second" (paper section IV) — the controller's tick.
pub const READ_RATE_HZ: f64 = 5.0;

/// Proximeters per array: "each trail-sensor array consists of four Sharp 2L01
/// proximeters" (paper section IV).
pub const PROXIMETERS_PER_ARRAY: usize = 4;

/// Floor area one array covers, `[across the robot, along it]`: "about 4 by 1
/// centimeters" (paper section IV).
pub const ARRAY_SIZE_M: [f32; 2] = [0.04, 0.01];

/// Default [`ProximeterParams::miss`]: a proximeter that held a trail reports none at one
/// read in twenty. The paper gives no miss rate; its proximeters are analogue sensors
/// thresholded at a read (IV), and a trail of uneven darkness near the threshold is not
/// seen every time. It is the randomness that acts only where there are trails: with the
/// little track slip of [`crate::robot::DEFAULT_TRACK_SLIP`] a robot on a saturated
/// terrain, where all eight proximeters read trail and trail avoidance points straight
/// ahead, would otherwise run the same loop for ever. Calibrated (seed 1, worlds/README.md,
/// "Calibration: side rangers, slip and misses"): at turn gain 0.75, with 0 and 0.02,
/// 34 and 13 of 100 regular trials did not finish coverage 3 in 12 000 s, with 0.05, 1;
/// at the default turn gain 1.0, 1 of 200 with 0.02 and none with 0.05. The no-trail
/// robot is unaffected (it reads no trails).
pub const DEFAULT_MISS: f32 = 0.05;

/// Placement and threshold of the trail sensors.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ProximeterParams {
    /// Darkness at or above which a held value counts as a trail, `(0, 1]`. Default 0.25:
    /// one pass of a working pen (about 0.57 at cruising speed) is clearly above it, one
    /// pass of a nearly exhausted pen is below it (see `pen.faint_ink_level`), and a
    /// saturated cell (darkness 1) is always above it, so a saturated terrain reads as
    /// trail everywhere.
    pub threshold: f32,
    /// Floor area one proximeter sees, `[along x, across y]`, metres. Default
    /// `[0.01, 0.01]`: an array of four covers 4 × 1 cm ([`ARRAY_SIZE_M`]).
    pub footprint_m: [f32; 2],
    /// Footprint centres of the left array in the robot frame, `[x, y]` metres, from the
    /// pen outwards. Default x = 0.192 (12 mm ahead of the tip), y = 0.011 … 0.041: the
    /// array spans y = 6-46 mm, starting 2 mm outside the 8 mm line (module docs).
    pub left_m: [[f32; 2]; PROXIMETERS_PER_ARRAY],
    /// Footprint centres of the right array, from the pen outwards. Default: the left
    /// array mirrored.
    pub right_m: [[f32; 2]; PROXIMETERS_PER_ARRAY],
    /// Probability that a proximeter which held a trail reports none at a read, `[0, 1)`,
    /// drawn per proximeter and read from the robot's sensor-noise stream
    /// ([`DEFAULT_MISS`]).
    pub miss: f32,
}

impl Default for ProximeterParams {
    fn default() -> Self {
        let left = [0.011, 0.021, 0.031, 0.041].map(|y| [0.192, y]);
        ProximeterParams {
            threshold: 0.25,
            footprint_m: [0.01, 0.01],
            left_m: left,
            right_m: left.map(|[x, y]| [x, -y]),
            miss: DEFAULT_MISS,
        }
    }
}

impl ProximeterParams {
    /// Checks every field's range; `cell_size_m` is the raster's (a footprint must hold
    /// at least one cell centre).
    pub fn validate(&self, cell_size_m: f32) -> Result<(), TrailError> {
        check_range(
            "proximeters.threshold",
            wide(self.threshold),
            1e-3,
            1.0,
            "darkness; at most 1 so that saturated trails are sensed",
        )?;
        check_range(
            "proximeters.miss",
            wide(self.miss),
            0.0,
            0.999,
            "a probability below 1 (at 1 no trail would ever be sensed)",
        )?;
        for (i, s) in self.footprint_m.iter().enumerate() {
            check_range(
                &format!("proximeters.footprint_m[{i}]"),
                wide(*s),
                wide(cell_size_m),
                0.1,
                "at least cell_size_m",
            )?;
        }
        for (side, centres) in [("left_m", &self.left_m), ("right_m", &self.right_m)] {
            for (i, c) in centres.iter().enumerate() {
                for (k, v) in c.iter().enumerate() {
                    check_range(
                        &format!("proximeters.{side}[{i}][{k}]"),
                        wide(*v),
                        -10.0,
                        10.0,
                        "metres",
                    )?;
                }
            }
        }
        Ok(())
    }

    /// Checks that every footprint lies on a body `length_m` × `width_m` centred on the
    /// robot frame's origin.
    pub fn validate_for_body(&self, length_m: f32, width_m: f32) -> Result<(), TrailError> {
        let [a, b] = self.footprint_m.map(|s| s / 2.0);
        for (side, centres) in [("left_m", &self.left_m), ("right_m", &self.right_m)] {
            for (i, [x, y]) in centres.iter().enumerate() {
                let field = format!("proximeters.{side}[{i}]");
                check_inside_body(
                    &format!("{field}[0]"),
                    [x - a, x + a],
                    -length_m / 2.0,
                    length_m / 2.0,
                )?;
                check_inside_body(
                    &format!("{field}[1]"),
                    [y - b, y + b],
                    -width_m / 2.0,
                    width_m / 2.0,
                )?;
            }
        }
        Ok(())
    }
}

/// One robot's eight trail sensors with their held values; index 0-3 the left array and
/// 4-7 the right one, each from the pen outwards.
#[derive(Debug, Clone)]
pub struct ProximeterBank {
    centres: [[f32; 2]; 2 * PROXIMETERS_PER_ARRAY],
    /// Mean of the centres: its shift sets the sweep direction shared by all eight.
    middle: [f32; 2],
    /// Per array, the box `(centre, half size)` in the robot frame that holds its
    /// footprints' centres, for one bounding test per array and sample.
    arrays: [([f32; 2], [f32; 2]); 2],
    half: [f32; 2],
    threshold: f32,
    held: [f32; 2 * PROXIMETERS_PER_ARRAY],
    last: Option<(RobotPose, Frame)>,
}

impl ProximeterBank {
    /// A bank placed as `params` says (validated by the caller), nothing held.
    pub fn new(params: &ProximeterParams) -> Self {
        let mut centres = [[0.0; 2]; 2 * PROXIMETERS_PER_ARRAY];
        centres[..PROXIMETERS_PER_ARRAY].copy_from_slice(&params.left_m);
        centres[PROXIMETERS_PER_ARRAY..].copy_from_slice(&params.right_m);
        let n = centres.len() as f32;
        let middle = centres
            .iter()
            .fold([0.0, 0.0], |m, c| [m[0] + c[0] / n, m[1] + c[1] / n]);
        let bounds = |cs: &[[f32; 2]; PROXIMETERS_PER_ARRAY]| {
            let lo = cs
                .iter()
                .fold([f32::MAX; 2], |m, c| [m[0].min(c[0]), m[1].min(c[1])]);
            let hi = cs
                .iter()
                .fold([f32::MIN; 2], |m, c| [m[0].max(c[0]), m[1].max(c[1])]);
            (
                [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0],
                [(hi[0] - lo[0]) / 2.0, (hi[1] - lo[1]) / 2.0],
            )
        };
        ProximeterBank {
            centres,
            middle,
            arrays: [bounds(&params.left_m), bounds(&params.right_m)],
            half: params.footprint_m.map(|s| s / 2.0),
            threshold: params.threshold,
            held: [0.0; 2 * PROXIMETERS_PER_ARRAY],
            last: None,
        }
    }

    /// Max-hold of every proximeter over the floor its footprint swept since the previous
    /// sample (or just under it, on the first sample, after [`Self::reset_path`] or a
    /// jump). Call every physics step, after the pen has drawn. A non-finite pose is
    /// ignored.
    pub fn sample(&mut self, raster: &TrailRaster, pose: RobotPose) {
        if pose.is_finite() {
            self.sample_framed(raster, pose, pose.frame());
        }
    }

    /// [`Self::sample`] with the pose's frame already computed (finite pose).
    pub(crate) fn sample_framed(&mut self, raster: &TrailRaster, pose: RobotPose, now: Frame) {
        let before = self.last.filter(|(p, _)| pose.follows(p)).map(|(_, f)| f);
        self.last = Some((pose, now));
        let [a, b] = self.half;
        let shift = |local: [f32; 2], c: [f32; 2]| {
            before.map_or([0.0, 0.0], |f| {
                let c0 = f.to_world(local);
                [c0[0] - c[0], c0[1] - c[1]]
            })
        };
        let mut axes = None;
        // The read only asks whether a held value reaches the threshold: once it does,
        // nothing sampled later can change the read, and that sensor reads nothing more.
        let threshold = self.threshold;
        let enough = raster.stored_reaching(threshold);
        for (side, &(centre, spread)) in self.arrays.iter().enumerate() {
            let k = side * PROXIMETERS_PER_ARRAY..(side + 1) * PROXIMETERS_PER_ARRAY;
            if self.held[k.clone()].iter().all(|&h| h >= threshold) {
                continue;
            }
            // Over white floor the darkest cell is 0 and the held values stay as they are.
            let [x_lo, y_lo, x_hi, y_hi] = swept_box(now, before, centre, spread, [a, b]);
            if !raster.may_hold_ink_in_box(x_lo, y_lo, x_hi, y_hi) {
                continue;
            }

            let axes: &SweepAxes = axes.get_or_insert_with(|| {
                SweepAxes::new(
                    now.u,
                    now.v,
                    a,
                    b,
                    shift(self.middle, now.to_world(self.middle)),
                )
            });
            for (held, &local) in self.held[k.clone()].iter_mut().zip(&self.centres[k]) {
                if *held >= threshold {
                    continue;
                }
                let c = now.to_world(local);
                let swept = axes.shape(c, shift(local, c));
                *held = held.max(raster.to_darkness(raster.max_in_until(&swept, enough)));
            }
        }
    }

    /// The read command: thresholds the held values, resets them to zero and returns how
    /// many proximeters of the `(left, right)` array sensed a trail. Call at the control
    /// tick ([`READ_RATE_HZ`]).
    pub fn read(&mut self) -> (u8, u8) {
        let (l, r) = self.held.split_at(PROXIMETERS_PER_ARRAY);
        let count = |h: &[f32]| h.iter().filter(|&&d| d >= self.threshold).count() as u8;
        let out = (count(l), count(r));
        self.held = [0.0; 2 * PROXIMETERS_PER_ARRAY];
        out
    }

    /// The held darkness of each proximeter since the last read (left 0-3, right 4-7):
    /// the darkest floor it swept, except that a value at or above the threshold may stop
    /// short of that maximum (the read only compares it with the threshold).
    pub fn held(&self) -> &[f32; 2 * PROXIMETERS_PER_ARRAY] {
        &self.held
    }

    /// Forgets the previous pose (after the robot was moved by hand), so the next sample
    /// does not sweep across the terrain.
    pub fn reset_path(&mut self) {
        self.last = None;
    }
}

/// A world box `[x_lo, y_lo, x_hi, y_hi]` holding what footprints of half size `foot`
/// whose centres lie in the robot-frame box `centre ± spread` sweep from the pose
/// `before` (if any) to `now`, as [`SweepAxes`] shapes scan it.
///
/// It is built in the robot frame at `now` (axes `u`, `v`): a swept footprint lies in the
/// `u`-`v` rectangle holding its two ends (the shapes' `u` and `v` slabs), both ends have
/// the current heading, and the before-end's centre lies in the box `centre ± spread`
/// carried by the step's motion.
fn swept_box(
    now: Frame,
    before: Option<Frame>,
    centre: [f32; 2],
    spread: [f32; 2],
    foot: [f32; 2],
) -> [f32; 4] {
    let dot = |p: [f32; 2], q: [f32; 2]| p[0] * q[0] + p[1] * q[1];
    // Centre ranges [lo, hi] along u and v.
    let (mut ul, mut uh) = (centre[0] - spread[0], centre[0] + spread[0]);
    let (mut vl, mut vh) = (centre[1] - spread[1], centre[1] + spread[1]);
    if let Some(f) = before {
        let c = f.to_world(centre);
        let d = [c[0] - now.origin[0], c[1] - now.origin[1]];
        let (cu, cv) = (dot(d, now.u), dot(d, now.v));
        let eu = spread[0] * dot(f.u, now.u).abs() + spread[1] * dot(f.v, now.u).abs();
        let ev = spread[0] * dot(f.u, now.v).abs() + spread[1] * dot(f.v, now.v).abs();
        ul = ul.min(cu - eu);
        uh = uh.max(cu + eu);
        vl = vl.min(cv - ev);
        vh = vh.max(cv + ev);
    }
    let (hu, hv) = ((uh - ul) / 2.0 + foot[0], (vh - vl) / 2.0 + foot[1]);
    let o = now.to_world([(ul + uh) / 2.0, (vl + vh) / 2.0]);
    let ex = hu * now.u[0].abs() + hv * now.v[0].abs();
    let ey = hu * now.u[1].abs() + hv * now.v[1].abs();
    [o[0] - ex, o[1] - ey, o[0] + ex, o[1] + ey]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trail::raster::{Bounds, WorldRect};

    fn raster(cell: f32) -> TrailRaster {
        TrailRaster::new(Bounds::new([0.0, 0.0], [2.0, 2.0]), cell).unwrap()
    }

    /// A full-darkness line along world x at height `y`, `w` wide.
    fn line_along_x(r: &mut TrailRaster, y: f32, w: f32) {
        r.darken_rect(
            &WorldRect::from_corners([0.0, y - w / 2.0], [2.0, y + w / 2.0]),
            1.0,
        );
    }

    /// Drives east along y = 1 from body x = 0.5 to 1.0 at 0.25 m/s, 60 Hz, and reads.
    fn drive_and_read(bank: &mut ProximeterBank, r: &TrailRaster) -> (u8, u8) {
        for i in 0..=120 {
            bank.sample(r, RobotPose::new(0.5 + i as f32 * 0.25 / 60.0, 1.0, 0.0));
        }
        bank.read()
    }

    #[test]
    fn fires_on_trails_at_known_offsets_and_not_otherwise() {
        // (trail offset to the robot's left, expected (left, right) count); a 2 mm line
        // on a 1 mm raster, between or on footprints.
        let cases: [(f32, (u8, u8)); 8] = [
            (0.011, (1, 0)),  // under left proximeter 0
            (0.041, (1, 0)),  // under left proximeter 3
            (-0.031, (0, 1)), // under right proximeter 2
            (0.016, (2, 0)),  // on the border of left 0 and 1: both see it
            (0.0, (0, 0)),    // under the pen: no proximeter
            (0.003, (0, 0)),  // inside the pen line, short of the arrays
            (0.06, (0, 0)),   // beyond the arrays
            (-0.2, (0, 0)),   // far away
        ];
        for (offset, want) in cases {
            let mut r = raster(0.001);
            line_along_x(&mut r, 1.0 + offset, 0.002);
            let mut bank = ProximeterBank::new(&ProximeterParams::default());
            assert_eq!(drive_and_read(&mut bank, &r), want, "offset {offset}");
        }
        // A trail crossing the path is seen by all eight.
        let mut r = raster(0.005);
        r.darken_rect(&WorldRect::from_corners([0.9, 0.0], [0.908, 2.0]), 0.6);
        let mut bank = ProximeterBank::new(&ProximeterParams::default());
        assert_eq!(drive_and_read(&mut bank, &r), (4, 4));
        // A trail below the threshold is not.
        let mut r = raster(0.005);
        r.darken_rect(&WorldRect::from_corners([0.9, 0.0], [0.908, 2.0]), 0.2);
        assert_eq!(drive_and_read(&mut bank, &r), (0, 0));
        assert!(bank.held().iter().all(|&h| h == 0.0));
    }

    #[test]
    fn max_hold_catches_a_2mm_line_crossed_between_two_samples() {
        // 1 mm cells, a 2 mm line across the path at x = 1.000..1.002. The robot moves
        // 30 mm between samples (0.45 m/s at 15 Hz): the footprints (10 mm long, centres
        // at body x + 0.192) are at 0.962..0.972 + 0.192 before and 30 mm further after,
        // so neither sample *position* touches the line; only the sweep does.
        let mut r = raster(0.001);
        r.darken_rect(&WorldRect::from_corners([1.0, 0.0], [1.002, 2.0]), 1.0);
        let (before, after) = (
            RobotPose::new(1.0 - 0.192 - 0.021, 1.0, 0.0),
            RobotPose::new(1.0 - 0.192 + 0.009, 1.0, 0.0),
        );
        let mut bank = ProximeterBank::new(&ProximeterParams::default());
        // Point samples at the two poses alone see nothing…
        bank.sample(&r, before);
        assert_eq!(bank.read(), (0, 0));
        bank.reset_path();
        bank.sample(&r, after);
        assert_eq!(bank.read(), (0, 0));
        // …the swept sample between them sees the line under every proximeter.
        bank.reset_path();
        bank.sample(&r, before);
        bank.sample(&r, after);
        assert_eq!(bank.read(), (4, 4));
        // Also when crossing diagonally while turning.
        let mut bank = ProximeterBank::new(&ProximeterParams::default());
        bank.sample(&r, RobotPose::new(0.79, 1.0, 0.3));
        bank.sample(&r, RobotPose::new(0.82, 1.0, 0.25));
        assert_eq!(bank.read(), (4, 4));
    }

    #[test]
    fn read_resets_the_held_values() {
        let mut r = raster(0.005);
        line_along_x(&mut r, 1.011, 0.005);
        let mut bank = ProximeterBank::new(&ProximeterParams::default());
        assert_eq!(drive_and_read(&mut bank, &r), (1, 0));
        assert_eq!(bank.read(), (0, 0));
        // Max-hold: once seen, held until read even after the trail is left behind.
        bank.sample(&r, RobotPose::new(1.0, 1.0, 0.0));
        bank.reset_path();
        bank.sample(&r, RobotPose::new(1.0, 1.5, 0.0));
        assert_eq!(bank.read(), (1, 0));
    }

    #[test]
    fn a_saturated_terrain_reads_as_trail_everywhere() {
        let mut r = raster(0.005);
        r.fill(1.0);
        let mut bank = ProximeterBank::new(&ProximeterParams::default());
        bank.sample(&r, RobotPose::new(1.0, 1.0, 2.0));
        assert_eq!(bank.read(), (4, 4));
    }

    #[test]
    fn kidnaps_do_not_sweep_the_terrain() {
        let mut r = raster(0.005);
        line_along_x(&mut r, 1.0, 0.01);
        let mut bank = ProximeterBank::new(&ProximeterParams::default());
        bank.sample(&r, RobotPose::new(0.5, 0.5, std::f32::consts::FRAC_PI_2));
        bank.sample(&r, RobotPose::new(0.5, 1.5, std::f32::consts::FRAC_PI_2)); // moved 1 m
        assert_eq!(bank.read(), (0, 0));
        bank.sample(&r, RobotPose::new(f32::NAN, 1.5, 0.0));
        assert_eq!(bank.read(), (0, 0));
    }

    #[test]
    fn invalid_proximeter_params_are_errors() {
        let mut p = ProximeterParams {
            threshold: 1.5,
            ..ProximeterParams::default()
        };
        let e = p.validate(0.005).unwrap_err();
        assert_eq!(e.field(), Some("proximeters.threshold"));
        assert!(e.to_string().contains("[0.001, 1]"), "{e}");
        p.threshold = 0.25;
        p.footprint_m = [0.002, 0.01];
        assert_eq!(
            p.validate(0.005).unwrap_err().field(),
            Some("proximeters.footprint_m[0]")
        );
        p.footprint_m = [0.01, 0.01];
        p.right_m[3] = [0.192, -0.16];
        assert!(p.validate(0.005).is_ok());
        let e = p.validate_for_body(0.41, 0.30).unwrap_err();
        assert_eq!(e.field(), Some("proximeters.right_m[3][1]"));
        assert!(e.to_string().contains("within [-0.15, 0.15]"), "{e}");
        let d = ProximeterParams::default();
        assert!(d.validate(0.005).is_ok() && d.validate_for_body(0.41, 0.30).is_ok());
    }
}
