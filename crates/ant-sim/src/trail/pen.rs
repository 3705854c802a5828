//! The trail-laying pen (paper section IV: "a black pen with a thick tip that is mounted
//! below the front center of its body"). Each physics step it inks the stroke its tip
//! swept since the previous step; how dark one pass is depends on the ink left in the pen,
//! on the pressure (lighter the faster the robot moves) and on a random unevenness, which
//! together give the "faint" and "uneven" trails of section VI-B-1.
//!
//! One pass darkens a cell by
//! `deposit · ink · pressure(speed) · unevenness`, with
//! `pressure(v) = 1 / (1 + v / pressure_half_speed_mps)` and `unevenness` a log-normal
//! factor of mean 1 that varies smoothly along the drawn line (knots every
//! `unevenness_length_m`, linear in between), so it does not depend on the physics step.
//! The stroke of a step is the rectangle of the tip's width from the previous to the
//! current tip position, half-open at its far end, so consecutive strokes of a straight
//! line tile it exactly: a pass darkens each cell once whatever the step length.

use super::error::{TrailError, check_range, wide};
use super::pose::{Frame, RobotPose};
use super::raster::TrailRaster;
use super::scan::{P2, Shape};
use ant_core::rng::{self, Rng};
use serde::{Deserialize, Serialize};

/// Parameters of the pen. Every default is a value with its reason; the paper gives none
/// of these numbers, so they are calibration targets (see worlds/README.md).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PenParams {
    /// Tip position in the robot frame `[x, y]`, metres. Default `[0.18, 0.0]`: "below
    /// the front center" (section IV) of a body 0.41 m long, 2.5 cm behind its front
    /// edge so that the holder fits under the body.
    pub position_m: [f32; 2],
    /// Width of the line the tip lays, metres. Default 0.008: a thick felt tip; it must
    /// be at least the raster's cell size so that a line has no gaps at any angle.
    pub width_m: f32,
    /// Darkness one pass of a full pen adds at walking pace (speed → 0), `(0, 1]`.
    /// Default 0.8: a fresh marker is nearly black in one pass, and a second pass still
    /// darkens it ("the intensity of the trails adds up", section VI-B-1).
    pub deposit: f32,
    /// Speed at which the pen pressure, and so the deposit, halves, m/s. Default 0.5:
    /// about twice Pebbles' cruising speed, so that at 0.2-0.25 m/s a pass is 30 %
    /// lighter than when creeping, and lines laid while accelerating out of a turn are
    /// darker than straight runs — the uneven quality of section VI-B-1.
    pub pressure_half_speed_mps: f32,
    /// Standard deviation of the log of the random unevenness factor, `[0, 1]`.
    /// Default 0.15: a fresh marker on paper is visibly but mildly patchy.
    pub unevenness: f32,
    /// Distance along the drawn line over which the unevenness changes, metres.
    /// Default 0.05: the body rocks on its tracks at a scale of centimetres.
    pub unevenness_length_m: f32,
    /// Ink level of the pen at the start, `[0, 1]` (1 is a fresh pen). Default 1.0.
    pub ink_initial: f32,
    /// Distance drawn over which the ink level halves, metres; omit for a pen that never
    /// runs dry. Default: omitted — the paper's regular runs use a working pen and blame
    /// the rising cover times on saturation, not exhaustion, and give no pen life.
    pub ink_half_distance_m: Option<f32>,
    /// Ink level of a "nearly exhausted" pen (section VI-B-1; the faint-pen fault sets
    /// it, [`Pen::make_faint`]), `[0, 1]`. Default 0.3: one pass at cruising speed
    /// (0.8 · 0.3 · 0.7 ≈ 0.17) stays below the default sensing threshold of 0.25 and two
    /// passes exceed it, so the robot misses fresh faint trails but finds them once they
    /// add up, which is how the paper explains 573 s instead of 320 s. Chosen by that
    /// rule, not fitted: in the 2 × 2.5 m arena (seed 1, 100 trials, before track slip)
    /// the faint pen senses trail in 9-13 % of the control ticks instead of 40 % and takes
    /// 1.28 [1.20, 1.37]× the regular first cover time (paper 1.79×; with the default slip
    /// 1.19 [1.11, 1.28]×); 0.2 (three passes needed) gave 570 s, 0.25 gave 452 s, against
    /// 339 s regular (worlds/README.md, Calibration).
    pub faint_ink_level: f32,
}

impl Default for PenParams {
    fn default() -> Self {
        PenParams {
            position_m: [0.18, 0.0],
            width_m: 0.008,
            deposit: 0.8,
            pressure_half_speed_mps: 0.5,
            unevenness: 0.15,
            unevenness_length_m: 0.05,
            ink_initial: 1.0,
            ink_half_distance_m: None,
            faint_ink_level: 0.3,
        }
    }
}

impl PenParams {
    /// Checks every field's range; `cell_size_m` is the raster's (the line must be at
    /// least one cell wide).
    pub fn validate(&self, cell_size_m: f32) -> Result<(), TrailError> {
        let f = wide;
        for (i, c) in self.position_m.iter().enumerate() {
            check_range(
                &format!("pen.position_m[{i}]"),
                f(*c),
                -10.0,
                10.0,
                "metres",
            )?;
        }
        check_range(
            "pen.width_m",
            f(self.width_m),
            f(cell_size_m),
            0.05,
            "at least cell_size_m, so lines have no gaps",
        )?;
        check_range(
            "pen.deposit",
            f(self.deposit),
            1e-4,
            1.0,
            "darkness per pass",
        )?;
        check_range(
            "pen.pressure_half_speed_mps",
            f(self.pressure_half_speed_mps),
            0.01,
            100.0,
            "m/s",
        )?;
        check_range("pen.unevenness", f(self.unevenness), 0.0, 1.0, "")?;
        check_range(
            "pen.unevenness_length_m",
            f(self.unevenness_length_m),
            1e-3,
            100.0,
            "metres",
        )?;
        check_range("pen.ink_initial", f(self.ink_initial), 0.0, 1.0, "")?;
        if let Some(d) = self.ink_half_distance_m {
            check_range(
                "pen.ink_half_distance_m",
                f(d),
                1.0,
                1e9,
                "metres, or omit it",
            )?;
        }
        check_range("pen.faint_ink_level", f(self.faint_ink_level), 0.0, 1.0, "")
    }
}

/// One robot's pen: parameters, ink level, where the tip was last step.
#[derive(Debug, Clone)]
pub struct Pen {
    params: PenParams,
    ink: f32,
    down: bool,
    last: Option<(RobotPose, Frame)>,
    drawn_m: f64,
    rng: Rng,
    /// Unevenness factor at the previous and the next knot along the line.
    knots: [f32; 2],
    since_knot_m: f32,
}

impl Pen {
    /// A pen with `params` (validated by the caller) drawing its unevenness from `rng`
    /// (use a stream of `Purpose::Ink`, one per robot, e.g.
    /// `rng::stream(rng::trial_seed(trial_seed, robot), Purpose::Ink)`).
    pub fn new(params: &PenParams, rng: Rng) -> Self {
        let mut pen = Pen {
            params: params.clone(),
            ink: params.ink_initial,
            down: true,
            last: None,
            drawn_m: 0.0,
            rng,
            knots: [1.0, 1.0],
            since_knot_m: 0.0,
        };
        pen.knots = [pen.draw_knot(), pen.draw_knot()];
        pen
    }

    fn draw_knot(&mut self) -> f32 {
        let s = f64::from(self.params.unevenness);
        if s == 0.0 {
            return 1.0;
        }
        (s * rng::normal(&mut self.rng) - s * s / 2.0).exp() as f32
    }

    /// Darkness one pass adds at `speed_mps` with the current ink, before unevenness.
    pub fn pass_darkness(&self, speed_mps: f32) -> f32 {
        let pressure = 1.0 / (1.0 + speed_mps.max(0.0) / self.params.pressure_half_speed_mps);
        (self.params.deposit * self.ink * pressure).min(1.0)
    }

    /// Inks the stroke from the tip's position at the previous call to its position at
    /// `pose`, `dt_s` seconds later (for the speed). The first call after construction or
    /// [`Pen::reset_path`], a jump ([`RobotPose::follows`]) or a non-finite pose draws
    /// nothing; parts off the raster are clipped.
    pub fn step(&mut self, raster: &mut TrailRaster, pose: RobotPose, dt_s: f32) {
        if pose.is_finite() {
            self.step_framed(raster, pose, pose.frame(), dt_s);
        }
    }

    /// [`Self::step`] with the pose's frame already computed (finite pose).
    pub(crate) fn step_framed(
        &mut self,
        raster: &mut TrailRaster,
        pose: RobotPose,
        now: Frame,
        dt_s: f32,
    ) {
        let Some((prev, before)) = self.last.replace((pose, now)) else {
            return;
        };
        if !self.down || !pose.follows(&prev) {
            return;
        }
        let a = before.to_world(self.params.position_m);
        let b = now.to_world(self.params.position_m);
        let len = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
        if len <= 1e-7 {
            return;
        }
        let speed = if dt_s > 0.0 { len / dt_s } else { 0.0 };
        let amount = self.pass_darkness(speed) * self.unevenness_at(self.since_knot_m + len / 2.0);
        self.advance(len);
        stroke(raster, a, b, len, self.params.width_m, amount);
    }

    fn unevenness_at(&self, along_m: f32) -> f32 {
        let t = (along_m / self.params.unevenness_length_m).clamp(0.0, 1.0);
        self.knots[0] + t * (self.knots[1] - self.knots[0])
    }

    fn advance(&mut self, len: f32) {
        self.drawn_m += f64::from(len);
        if let Some(h) = self.params.ink_half_distance_m {
            self.ink *= (-len / h).exp2();
        }
        self.since_knot_m += len;
        while self.since_knot_m >= self.params.unevenness_length_m {
            self.since_knot_m -= self.params.unevenness_length_m;
            self.knots = [self.knots[1], self.draw_knot()];
        }
    }

    /// Forgets the previous tip position (after the robot was moved by hand), so the next
    /// step draws nothing.
    pub fn reset_path(&mut self) {
        self.last = None;
    }

    /// The ink level, `[0, 1]`.
    pub fn ink_level(&self) -> f32 {
        self.ink
    }

    /// Sets the ink level (clamped to `[0, 1]`).
    pub fn set_ink_level(&mut self, ink: f32) {
        self.ink = ink.clamp(0.0, 1.0);
    }

    /// The faint-pen fault (section VI-B-1): the pen is nearly exhausted from now on, its
    /// ink level `faint_ink_level` (or lower, if it already was).
    pub fn make_faint(&mut self) {
        self.ink = self.ink.min(self.params.faint_ink_level);
    }

    /// Lifts the pen: steps move the tip without drawing (the no-trail baseline).
    pub fn lift(&mut self) {
        self.down = false;
    }

    /// Puts the pen back down.
    pub fn lower(&mut self) {
        self.down = true;
    }

    /// Whether the pen draws.
    pub fn is_down(&self) -> bool {
        self.down
    }

    /// Length of line drawn so far, metres.
    pub fn distance_drawn(&self) -> f64 {
        self.drawn_m
    }

    /// The parameters.
    pub fn params(&self) -> &PenParams {
        &self.params
    }
}

/// Adds `amount` of darkness to the cells whose centre lies in the rectangle of width
/// `width` from `a` (included) to `b` (excluded), `len` apart.
fn stroke(raster: &mut TrailRaster, a: P2, b: P2, len: f32, width: f32, amount: f32) {
    let (add, cap) = raster.to_stored(amount);
    if add == 0 {
        return;
    }
    let d = [(b[0] - a[0]) / len, (b[1] - a[1]) / len];
    let mid = [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0];
    // The scan's rectangle is padded along the stroke; the one test of `along` below
    // decides the ends, so consecutive strokes agree on every cell (a cell at the joint
    // is inked by exactly one of them, whatever the rounding).
    let g = *raster.grid();
    let shape = Shape::rect(mid, d, [-d[1], d[0]], len / 2.0 + g.cell, width / 2.0);
    raster.update_in(&shape, |r, c, v| {
        let y = g.row_centre(r) - a[1];
        let along = (g.col_centre(c) - a[0]) * d[0] + y * d[1];
        if (0.0..len).contains(&along) {
            v.saturating_add(add).min(cap)
        } else {
            v
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trail::raster::Bounds;
    use ant_core::rng::Purpose;

    fn even() -> PenParams {
        PenParams {
            unevenness: 0.0,
            ..PenParams::default()
        }
    }

    fn raster() -> TrailRaster {
        TrailRaster::new(Bounds::new([0.0, 0.0], [3.0, 3.0]), 0.005).unwrap()
    }

    /// Drives east along y = 1 from x = 0.5 (body centre) for `dist` at `speed`.
    fn drive(pen: &mut Pen, r: &mut TrailRaster, dist: f32, speed: f32, dt: f32) {
        let steps = (dist / (speed * dt)).round() as usize;
        for i in 0..=steps {
            pen.step(r, RobotPose::new(0.5 + i as f32 * speed * dt, 1.0, 0.0), dt);
        }
    }

    #[test]
    fn deposit_lands_where_drawn() {
        let mut r = raster();
        let mut pen = Pen::new(&even(), rng::stream(1, Purpose::Ink));
        drive(&mut pen, &mut r, 1.0, 0.25, 1.0 / 60.0);
        let expect = 0.8 / (1.0 + 0.25 / 0.5);
        // Tip went from x = 0.68 to 1.68 along y = 1.0; the line is 8 mm wide.
        for x in [0.70f32, 1.0, 1.3, 1.66] {
            for dy in [-0.0025f32, 0.0025] {
                let d = r.intensity(x, 1.0 + dy);
                assert!((d - expect).abs() < 1e-3, "x {x} dy {dy}: {d} vs {expect}");
            }
            assert_eq!(r.intensity(x, 1.0075), 0.0);
            assert_eq!(r.intensity(x, 0.9925), 0.0);
        }
        assert_eq!(r.intensity(0.66, 1.0), 0.0);
        assert_eq!(r.intensity(1.70, 1.0), 0.0);
        // One pass of 1 m × 8 mm at that darkness (two 5 mm rows of cell centres).
        assert!(
            (r.total_ink() - 1.0 * 0.010 * f64::from(expect)).abs() < 2e-4,
            "{}",
            r.total_ink()
        );
        assert!((pen.distance_drawn() - 1.0).abs() < 1e-3);
    }

    #[test]
    fn one_pass_is_the_same_at_any_physics_rate() {
        let mut ink = Vec::new();
        for hz in [30.0f32, 60.0, 240.0] {
            let mut r = raster();
            let mut pen = Pen::new(&even(), rng::stream(1, Purpose::Ink));
            drive(&mut pen, &mut r, 1.0, 0.25, 1.0 / hz);
            ink.push(r.total_ink());
        }
        assert!(
            ink.iter().all(|&i| (i - ink[0]).abs() < 0.002 * ink[0]),
            "{ink:?}"
        );
    }

    #[test]
    fn passes_add_up_and_saturate() {
        let mut r = raster();
        let light = PenParams {
            deposit: 0.3,
            ..even()
        };
        let mut pen = Pen::new(&light, rng::stream(1, Purpose::Ink));
        let one = pen.pass_darkness(0.25);
        drive(&mut pen, &mut r, 1.0, 0.25, 1.0 / 60.0);
        pen.reset_path();
        drive(&mut pen, &mut r, 1.0, 0.25, 1.0 / 60.0);
        assert!((r.intensity(1.0, 1.0) - 2.0 * one).abs() < 1e-3);
        for _ in 0..5 {
            pen.reset_path();
            drive(&mut pen, &mut r, 1.0, 0.25, 1.0 / 60.0);
        }
        assert_eq!(r.intensity(1.0, 1.0), 1.0);
        assert!(r.saturated_fraction() > 0.0);
    }

    #[test]
    fn faster_is_lighter_and_faint_pen_deposits_less() {
        let pen = Pen::new(&even(), rng::stream(1, Purpose::Ink));
        assert!(pen.pass_darkness(0.4) < pen.pass_darkness(0.1));
        assert!((pen.pass_darkness(0.5) - 0.4).abs() < 1e-6);
        let mut faint = pen.clone();
        faint.make_faint();
        assert!((faint.pass_darkness(0.25) - 0.3 * pen.pass_darkness(0.25)).abs() < 1e-6);
        // The default faint pen is missed in one pass and found in two (threshold 0.25).
        assert!(faint.pass_darkness(0.25) < 0.25 && 2.0 * faint.pass_darkness(0.25) > 0.25);
        // And on the terrain.
        let (mut r1, mut r2) = (raster(), raster());
        let (mut p1, mut p2) = (pen.clone(), faint);
        drive(&mut p1, &mut r1, 1.0, 0.25, 1.0 / 60.0);
        drive(&mut p2, &mut r2, 1.0, 0.25, 1.0 / 60.0);
        assert!((r2.total_ink() - 0.3 * r1.total_ink()).abs() < 1e-3 * r1.total_ink());
    }

    #[test]
    fn ink_runs_out_with_distance() {
        let params = PenParams {
            ink_half_distance_m: Some(2.0),
            ..even()
        };
        let mut r = raster();
        let mut pen = Pen::new(&params, rng::stream(1, Purpose::Ink));
        drive(&mut pen, &mut r, 2.0, 0.25, 1.0 / 60.0);
        assert!((pen.ink_level() - 0.5).abs() < 0.01, "{}", pen.ink_level());
        assert!(r.intensity(2.6, 1.0) < 0.6 * r.intensity(0.75, 1.0));
    }

    #[test]
    fn unevenness_varies_along_the_line_with_mean_one() {
        let mut r = raster();
        let mut pen = Pen::new(&PenParams::default(), rng::stream(9, Purpose::Ink));
        drive(&mut pen, &mut r, 2.0, 0.25, 1.0 / 60.0);
        let expect = pen.pass_darkness(0.25);
        let xs: Vec<f32> = (0..400).map(|i| 0.7 + i as f32 * 0.005).collect();
        let ds: Vec<f32> = xs.iter().map(|&x| r.intensity(x, 1.0)).collect();
        let mean = ds.iter().sum::<f32>() / ds.len() as f32;
        let (lo, hi) = ds
            .iter()
            .fold((1.0f32, 0.0f32), |(l, h), &d| (l.min(d), h.max(d)));
        assert!(hi - lo > 0.1 * expect, "not uneven: {lo}..{hi}");
        // 40 knots of sd 0.15: the mean is within a few standard errors of 1.
        assert!(
            (mean / expect - 1.0).abs() < 4.0 * 0.15 / 40f32.sqrt(),
            "{mean} vs {expect}"
        );
        // Same seed, same line.
        let mut r2 = raster();
        let mut pen2 = Pen::new(&PenParams::default(), rng::stream(9, Purpose::Ink));
        drive(&mut pen2, &mut r2, 2.0, 0.25, 1.0 / 60.0);
        assert!(
            xs.iter()
                .all(|&x| r.intensity(x, 1.0) == r2.intensity(x, 1.0))
        );
    }

    #[test]
    fn jumps_lifted_pens_and_bad_poses_draw_nothing() {
        let mut r = raster();
        let mut pen = Pen::new(&even(), rng::stream(1, Purpose::Ink));
        pen.step(&mut r, RobotPose::new(0.5, 0.5, 0.0), 0.1);
        pen.step(&mut r, RobotPose::new(2.5, 2.5, 0.0), 0.1); // kidnapped
        pen.step(&mut r, RobotPose::new(f32::NAN, 2.5, 0.0), 0.1);
        pen.lift();
        pen.step(&mut r, RobotPose::new(2.52, 2.5, 0.0), 0.1);
        assert_eq!(r.total_ink(), 0.0);
        pen.lower();
        pen.step(&mut r, RobotPose::new(2.54, 2.5, 0.0), 0.0); // dt 0: creeping speed
        assert!(r.total_ink() > 0.0);
        // Far off the raster: clipped.
        pen.step(&mut r, RobotPose::new(-5.0, -5.0, 0.0), 0.1);
        pen.step(&mut r, RobotPose::new(-4.9, -5.0, 0.0), 0.1);
    }

    #[test]
    fn invalid_pen_params_are_errors() {
        let cases: [(PenParams, &str, &str); 4] = [
            (
                PenParams {
                    width_m: 0.003,
                    ..even()
                },
                "pen.width_m",
                "[0.005, 0.05]",
            ),
            (
                PenParams {
                    deposit: 0.0,
                    ..even()
                },
                "pen.deposit",
                "[0.0001, 1]",
            ),
            (
                PenParams {
                    unevenness: f32::NAN,
                    ..even()
                },
                "pen.unevenness",
                "[0, 1]",
            ),
            (
                PenParams {
                    ink_half_distance_m: Some(0.0),
                    ..even()
                },
                "pen.ink_half_distance_m",
                "omit",
            ),
        ];
        for (p, field, range) in cases {
            let e = p.validate(0.005).unwrap_err();
            assert_eq!(e.field(), Some(field));
            assert!(e.to_string().contains(range), "{e}");
        }
        assert!(PenParams::default().validate(0.005).is_ok());
    }
}
