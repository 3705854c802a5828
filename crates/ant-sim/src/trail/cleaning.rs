//! Cleaning (paper section VIII): "a cleaning method that removes all trails in two
//! cleaning areas" on the robot's body, so that the terrain never saturates and the cover
//! time stays small over many coverages.
//!
//! Each step a [`Cleaner`] removes trails under the region each area swept since the
//! previous step (the exact swept hexagon, as for the proximeters). With
//! `removal = 1` (the paper's "removes all trails") the cells are cleared; with a smaller
//! fraction only cells the area has newly moved onto are reduced, so a pass reduces a cell
//! once whatever the physics rate.
//!
//! # Where the areas go
//!
//! An area must not wipe the line the pen has just laid, or the robot leaves no trail at
//! all. The proximeter docs show which points of the body can lie on the fresh line: for
//! forward motion on any circle, exactly the points within the tip's distance from the
//! pivot (plus half the line width). So the default areas sit on the **front corners**,
//! beside the proximeter arrays and outside that radius: x = 0.17-0.20 m, |y| =
//! 0.09-0.145 m, every point at least 0.192 m from the body centre while the line reaches
//! 0.184 m. They clean the outer part of the strip the robot is about to drive over and
//! leave the middle, where the sensors read and the pen draws, alone; and because they lie
//! ahead of the pivot they stay clear of the fresh line even if the tracks slip and the
//! robot turns about a point a few centimetres off its centre. Any placement is
//! configurable: an area just behind the pen (`x_m = [0.10, 0.16], y_m = [-0.02, 0.02]`)
//! erases the robot's own trail as it is laid (tested: a straight run leaves no trail).

use super::error::{TrailError, check_inside_body, check_range, wide};
use super::pose::{Frame, RobotPose};
use super::raster::TrailRaster;
use super::scan::Shape;
use serde::{Deserialize, Serialize};

/// Number of cleaning areas the paper's simulated Pebbles uses (section VIII).
pub const PAPER_CLEANING_AREAS: usize = 2;

/// The most areas a robot may have.
pub const MAX_CLEANING_AREAS: usize = 8;

/// A rectangle in the robot frame (x forward, y left, origin at the body centre).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CleaningArea {
    /// Extent along the robot's forward axis `[min, max]`, metres.
    pub x_m: [f32; 2],
    /// Extent along the robot's left axis `[min, max]`, metres.
    pub y_m: [f32; 2],
}

/// Whether and where the robot cleans trails.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CleaningParams {
    /// Whether the robot cleans. Default `false`: the physical Pebbles has no cleaning
    /// hardware (its pen's ink cannot be removed); section VIII's simulations turn it on.
    pub enabled: bool,
    /// The areas, in the robot frame. Default: the front-left and front-right corners
    /// (`x_m = [0.17, 0.20]`, `y_m = ±[0.09, 0.145]`), see the module docs.
    pub areas: Vec<CleaningArea>,
    /// Fraction of the darkness one pass of an area removes, `(0, 1]`. Default 1.0:
    /// "removes all trails in two cleaning areas" (section VIII).
    pub removal: f32,
}

impl Default for CleaningParams {
    fn default() -> Self {
        CleaningParams {
            enabled: false,
            areas: vec![
                CleaningArea {
                    x_m: [0.17, 0.20],
                    y_m: [0.09, 0.145],
                },
                CleaningArea {
                    x_m: [0.17, 0.20],
                    y_m: [-0.145, -0.09],
                },
            ],
            removal: 1.0,
        }
    }
}

impl CleaningParams {
    /// Checks ranges and that each area is a proper rectangle.
    pub fn validate(&self) -> Result<(), TrailError> {
        check_range(
            "cleaning.removal",
            wide(self.removal),
            1e-3,
            1.0,
            "fraction per pass",
        )?;
        let n = self.areas.len();
        if n > MAX_CLEANING_AREAS || (self.enabled && n == 0) {
            return Err(TrailError::OutOfRange {
                field: "cleaning.areas".into(),
                value: format!("{n} areas"),
                range: format!("1 to {MAX_CLEANING_AREAS} areas (the paper uses 2)"),
            });
        }
        for (i, a) in self.areas.iter().enumerate() {
            for (axis, v) in [("x_m", a.x_m), ("y_m", a.y_m)] {
                check_inside_body(&format!("cleaning.areas[{i}].{axis}"), v, -10.0, 10.0)?;
            }
        }
        Ok(())
    }

    /// Checks that every area lies on a body `length_m` × `width_m` centred on the robot
    /// frame's origin.
    pub fn validate_for_body(&self, length_m: f32, width_m: f32) -> Result<(), TrailError> {
        for (i, a) in self.areas.iter().enumerate() {
            check_inside_body(
                &format!("cleaning.areas[{i}].x_m"),
                a.x_m,
                -length_m / 2.0,
                length_m / 2.0,
            )?;
            check_inside_body(
                &format!("cleaning.areas[{i}].y_m"),
                a.y_m,
                -width_m / 2.0,
                width_m / 2.0,
            )?;
        }
        Ok(())
    }
}

/// One robot's cleaning areas and where they were last step.
#[derive(Debug, Clone)]
pub struct Cleaner {
    /// Centre (robot frame) and half sizes of each area.
    areas: Vec<([f32; 2], [f32; 2])>,
    /// Fraction of darkness kept by a pass, in 1/65 536.
    keep_q16: u32,
    last: Option<(RobotPose, Frame)>,
}

impl Cleaner {
    /// A cleaner with `params`' areas (validated by the caller); `enabled` is the
    /// caller's business ([`super::TrailRig`] builds none when it is off).
    pub fn new(params: &CleaningParams) -> Self {
        Cleaner {
            areas: params
                .areas
                .iter()
                .map(|a| {
                    let c = [(a.x_m[0] + a.x_m[1]) / 2.0, (a.y_m[0] + a.y_m[1]) / 2.0];
                    let h = [(a.x_m[1] - a.x_m[0]) / 2.0, (a.y_m[1] - a.y_m[0]) / 2.0];
                    (c, h)
                })
                .collect(),
            keep_q16: ((1.0 - params.removal.clamp(0.0, 1.0)) * 65_536.0).round() as u32,
            last: None,
        }
    }

    /// Removes trails under the region every area swept since the previous step (just
    /// under the areas on the first step, after [`Self::reset_path`] or a jump). Call every
    /// physics step, before the pen draws. A non-finite pose is ignored.
    pub fn step(&mut self, raster: &mut TrailRaster, pose: RobotPose) {
        if pose.is_finite() {
            self.step_framed(raster, pose, pose.frame());
        }
    }

    /// [`Self::step`] with the pose's frame already computed (finite pose).
    pub(crate) fn step_framed(&mut self, raster: &mut TrailRaster, pose: RobotPose, now: Frame) {
        let before = self.last.filter(|(p, _)| pose.follows(p)).map(|(_, f)| f);
        let keep = self.keep_q16;
        for &(local, [a, b]) in &self.areas {
            let c = now.to_world(local);
            let s = before.map_or([0.0, 0.0], |f| {
                let c0 = f.to_world(local);
                [c0[0] - c[0], c0[1] - c[1]]
            });
            let swept = Shape::swept_rect(c, now.u, now.v, a, b, s);
            let reduce = |v: u16| ((u32::from(v) * keep) >> 16) as u16;
            if keep == 0 || before.is_none() {
                raster.reduce_in(&swept, |_, _, v| reduce(v));
                continue;
            }
            // Partial removal reduces only cells the area has newly moved onto (not in
            // the start rectangle, centre c + s), so a cell is reduced once per pass.
            let start = Shape::rect([c[0] + s[0], c[1] + s[1]], now.u, now.v, a, b);
            let g = *raster.grid();
            raster.reduce_in(&swept, |r, c, v| {
                if start.contains([g.col_centre(c), g.row_centre(r)]) {
                    v
                } else {
                    reduce(v)
                }
            });
        }
        self.last = Some((pose, now));
    }

    /// Forgets the previous pose (after the robot was moved by hand).
    pub fn reset_path(&mut self) {
        self.last = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trail::raster::Bounds;

    fn raster() -> TrailRaster {
        TrailRaster::new(Bounds::new([0.0, 0.0], [2.0, 2.0]), 0.005).unwrap()
    }

    #[test]
    fn clears_exactly_the_swept_strips() {
        let mut r = raster();
        r.fill(1.0);
        let mut cl = Cleaner::new(&CleaningParams::default());
        for i in 0..=60 {
            cl.step(&mut r, RobotPose::new(0.5 + i as f32 * 0.005, 1.0, 0.0));
        }
        // The front corners swept x = 0.67..0.99, |y - 1| = 0.09..0.145.
        for x in [0.68f32, 0.8, 0.98] {
            assert_eq!(r.intensity(x, 1.1), 0.0);
            assert_eq!(r.intensity(x, 0.88), 0.0);
            assert_eq!(r.intensity(x, 1.0), 1.0); // the middle is left alone
            assert_eq!(r.intensity(x, 1.16), 1.0);
        }
        assert_eq!(r.intensity(0.66, 1.1), 1.0);
        assert_eq!(r.intensity(1.0, 1.1), 1.0);
    }

    #[test]
    fn partial_removal_reduces_each_cell_once_per_pass() {
        for hz in [30.0f32, 240.0] {
            let mut r = raster();
            r.fill(1.0);
            let params = CleaningParams {
                removal: 0.5,
                ..CleaningParams::default()
            };
            let mut cl = Cleaner::new(&params);
            let steps = (0.3 * hz) as usize;
            for i in 0..=steps {
                cl.step(&mut r, RobotPose::new(0.5 + i as f32 * 1.0 / hz, 1.0, 0.0));
            }
            let d = r.intensity(0.9, 1.1);
            assert!((d - 0.5).abs() < 1e-3, "{hz} Hz: {d}");
        }
    }

    #[test]
    fn invalid_cleaning_params_are_errors() {
        let mut p = CleaningParams::default();
        p.areas[1].y_m = [-0.16, -0.09];
        assert!(p.validate().is_ok());
        let e = p.validate_for_body(0.41, 0.30).unwrap_err();
        assert_eq!(e.field(), Some("cleaning.areas[1].y_m"));
        assert_eq!(
            e.to_string(),
            "cleaning.areas[1].y_m = [-0.16, -0.09] lies outside the robot body: expected within [-0.15, 0.15]"
        );
        p.areas[1].y_m = [-0.09, -0.1];
        assert_eq!(
            p.validate().unwrap_err().field(),
            Some("cleaning.areas[1].y_m")
        );
        let p = CleaningParams {
            enabled: true,
            areas: vec![],
            ..CleaningParams::default()
        };
        assert!(
            p.validate()
                .unwrap_err()
                .to_string()
                .contains("1 to 8 areas")
        );
        let p = CleaningParams {
            removal: 0.0,
            ..CleaningParams::default()
        };
        assert_eq!(p.validate().unwrap_err().field(), Some("cleaning.removal"));
        let d = CleaningParams::default();
        assert!(d.validate().is_ok() && d.validate_for_body(0.41, 0.30).is_ok());
    }
}
