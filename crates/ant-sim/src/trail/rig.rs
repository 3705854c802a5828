//! One robot's trail hardware together — pen and proximeters, or dropper and sensor
//! field, and cleaning areas — with the order of a step fixed in one place, so the
//! physics makes one call per robot per step.
//!
//! Every part sweeps exactly from where it was last applied, so applying them less often
//! gives the same terrain and readings. The rig therefore applies them only once some
//! point of the hardware has moved [`FLUSH_DISTANCE_M`] (or at a jump, or when the
//! proximeters are read): the work then follows distance driven rather than the physics
//! rate, and a physics step that moves the robot a few millimetres costs a comparison.

use super::pose::{Frame, wrap_angle};
use super::{
    Cleaner, Dropper, Pen, ProximeterBank, RobotPose, SensorField, TrailModel, TrailParams,
    TrailRaster,
};
use ant_core::rng::Rng;

/// How far any point of the pen, proximeter footprints or cleaning areas may move before
/// the rig applies them: 2 cm, four cells. A sweep then turns the hardware by at most
/// 2 cm / 0.25 m = 0.08 rad, so treating it as a translation at the current heading
/// misplaces a proximeter footprint's corner by under 0.6 mm and a cleaning area's by
/// under 2.5 mm (the default placements keep 3 mm and 8 mm from the fresh line); the pen
/// line and the cleaning lag the robot by at most this much plus one step. Reads are
/// never late: [`TrailRig::read`] brings the proximeters up to the current pose first.
/// Halving it roughly doubles the cost of trails per physics step.
pub const FLUSH_DISTANCE_M: f32 = 0.02;

/// The trail hardware of one model. Unboxed although the pen's variant is the larger:
/// a rig is built once per robot and never moved, and the hardware is reached at every
/// physics step, where a box would add a pointer to follow.
#[derive(Debug, Clone)]
#[allow(clippy::large_enum_variant)]
enum Hardware {
    /// The pen and the two proximeter arrays.
    Pen {
        pen: Pen,
        proximeters: ProximeterBank,
    },
    /// The dropper and the sensor field.
    Drops {
        dropper: Dropper,
        field: SensorField,
    },
}

/// A robot's pen and proximeters (or, with `kind = "drops"`, dropper and sensor field)
/// and, if enabled, cleaner.
#[derive(Debug, Clone)]
pub struct TrailRig {
    hardware: Hardware,
    /// The cleaning areas, if `cleaning.enabled`.
    pub cleaner: Option<Cleaner>,
    /// Distance from the body centre to the farthest point of the hardware, metres.
    reach: f32,
    /// Pose at which everything was last applied.
    applied: Option<RobotPose>,
    /// The latest pose, not yet applied. Its frame (a sine and cosine) is worked out only
    /// when the pose is applied or read, not at every physics step.
    pending: Option<RobotPose>,
    /// Time since the pen was last applied, for its speed.
    pending_dt: f32,
    /// `trail.enabled`: without the hardware a step does nothing, so nothing is drawn or
    /// cleaned and the proximeters, never sampled, read nothing.
    fitted: bool,
}

impl TrailRig {
    /// A rig as `params` say (validate them first); `ink_rng` drives the pen's
    /// unevenness, or places the drops (a `Purpose::Ink` stream of its own per robot).
    pub fn new(params: &TrailParams, ink_rng: Rng) -> Self {
        let norm = |x: f32, y: f32| (x * x + y * y).sqrt();
        let mut reach = 0.0f32;
        let hardware = match &params.model {
            TrailModel::Pen { pen, proximeters } => {
                let [px, py] = proximeters.footprint_m.map(|s| s / 2.0);
                reach = norm(pen.position_m[0].abs(), pen.position_m[1].abs());
                for [x, y] in proximeters.left_m.iter().chain(&proximeters.right_m) {
                    reach = reach.max(norm(x.abs() + px, y.abs() + py));
                }
                Hardware::Pen {
                    pen: Pen::new(pen, ink_rng),
                    proximeters: ProximeterBank::new(proximeters),
                }
            }
            TrailModel::Drops {
                drops,
                sensor_field,
            } => Hardware::Drops {
                dropper: Dropper::new(drops, ink_rng),
                field: SensorField::new(sensor_field, drops.drop_mass()),
            },
        };
        if params.cleaning.enabled {
            for a in &params.cleaning.areas {
                let far = |v: [f32; 2]| v[0].abs().max(v[1].abs());
                reach = reach.max(norm(far(a.x_m), far(a.y_m)));
            }
        }
        TrailRig {
            hardware,
            cleaner: params
                .cleaning
                .enabled
                .then(|| Cleaner::new(&params.cleaning)),
            reach,
            applied: None,
            pending: None,
            pending_dt: 0.0,
            fitted: params.enabled,
        }
    }

    /// The pen, when the pen runs (faint-pen fault: [`Pen::make_faint`]).
    pub fn pen(&self) -> Option<&Pen> {
        match &self.hardware {
            Hardware::Pen { pen, .. } => Some(pen),
            Hardware::Drops { .. } => None,
        }
    }

    /// [`Self::pen`], to change.
    pub fn pen_mut(&mut self) -> Option<&mut Pen> {
        match &mut self.hardware {
            Hardware::Pen { pen, .. } => Some(pen),
            Hardware::Drops { .. } => None,
        }
    }

    /// The proximeter arrays, when the pen runs.
    pub fn proximeters(&self) -> Option<&ProximeterBank> {
        match &self.hardware {
            Hardware::Pen { proximeters, .. } => Some(proximeters),
            Hardware::Drops { .. } => None,
        }
    }

    /// The dropper, when drops run.
    pub fn dropper(&self) -> Option<&Dropper> {
        match &self.hardware {
            Hardware::Drops { dropper, .. } => Some(dropper),
            Hardware::Pen { .. } => None,
        }
    }

    /// One physics step of `dt_s` seconds ending at `pose`. Once the hardware has moved
    /// [`FLUSH_DISTANCE_M`] since it was last applied (or the pose jumped): clean under the
    /// swept cleaning areas, max-hold the proximeters over their swept footprints, then
    /// draw the swept pen stroke. A non-finite pose is ignored, and so is every pose of a
    /// rig built with `enabled = false`.
    ///
    /// With drops: cleaning as above, and when a drop is due, cleaning is brought up to
    /// this pose first and the drop falls after it.
    ///
    /// The order is the physical one: a part sees the terrain as it was when the part
    /// passed, so ink the pen lays *later* in a step must not be read by a sensor that
    /// crossed that spot *earlier* in it. (On a tight turn the tip heads straight for where
    /// a sensor's corner was a few tens of milliseconds before; drawing first made the
    /// robot read its own line.) An area or sensor behind the pen still meets the line of
    /// earlier strokes.
    pub fn step(&mut self, raster: &mut TrailRaster, pose: RobotPose, dt_s: f32) {
        if !self.fitted || !pose.is_finite() {
            return;
        }
        self.pending_dt += dt_s.max(0.0);
        let drop_due = match &mut self.hardware {
            Hardware::Drops { dropper, .. } => dropper.tick(dt_s),
            Hardware::Pen { .. } => false,
        };
        let due = drop_due
            || self.applied.is_none_or(|a| {
                let (dx, dy) = (pose.x - a.x, pose.y - a.y);
                let turn = wrap_angle(pose.heading - a.heading).abs();
                let moved = (dx * dx + dy * dy).sqrt() + self.reach * turn;
                moved >= FLUSH_DISTANCE_M || !pose.follows(&a)
            });
        if due {
            let frame = pose.frame(); // one sine and cosine for all parts
            self.apply(raster, pose, frame);
            if drop_due && let Hardware::Drops { dropper, .. } = &mut self.hardware {
                dropper.drop_framed(raster, frame);
            }
        } else {
            self.pending = Some(pose);
        }
    }

    fn apply(&mut self, raster: &mut TrailRaster, pose: RobotPose, frame: Frame) {
        if let Some(c) = &mut self.cleaner {
            c.step_framed(raster, pose, frame);
        }
        if let Hardware::Pen { pen, proximeters } = &mut self.hardware {
            proximeters.sample_framed(raster, pose, frame);
            pen.step_framed(raster, pose, frame, self.pending_dt);
        }
        self.applied = Some(pose);
        self.pending = None;
        self.pending_dt = 0.0;
    }

    /// Applies whatever is still pending (pen, cleaning, proximeters) at the latest pose.
    pub fn flush(&mut self, raster: &mut TrailRaster) {
        if let Some(pose) = self.pending {
            self.apply(raster, pose, pose.frame());
        }
    }

    /// The control tick's read: brings the proximeters up to the latest pose, then
    /// returns how many `(left, right)` proximeters sensed a trail and resets them.
    /// With drops there are no proximeters: `(0, 0)`, and [`Self::read_field`] reads.
    pub fn read(&mut self, raster: &TrailRaster) -> (u8, u8) {
        let Hardware::Pen { proximeters, .. } = &mut self.hardware else {
            return (0, 0);
        };
        if let Some(pose) = self.pending {
            // Only the sensors: pen and cleaning catch up at the next application, from
            // where each of them was.
            proximeters.sample_framed(raster, pose, pose.frame());
        }
        proximeters.read()
    }

    /// The control tick's read of the sensor field, with drops: markings under each
    /// partition at the latest pose (zeros before the first step). `None` without a
    /// field, and for a rig built with `enabled = false` (no hardware, nothing sensed).
    pub fn read_field(&self, raster: &TrailRaster) -> Option<[f64; 4]> {
        let Hardware::Drops { field, .. } = &self.hardware else {
            return None;
        };
        if !self.fitted {
            return None;
        }
        Some(
            self.pending
                .or(self.applied)
                .map_or([0.0; 4], |pose| field.read_framed(raster, pose.frame())),
        )
    }

    /// Lifts the pen and closes the dropper: the robot lays no trail (the no-trail
    /// baseline).
    pub fn lift(&mut self) {
        match &mut self.hardware {
            Hardware::Pen { pen, .. } => pen.lift(),
            Hardware::Drops { dropper, .. } => dropper.close(),
        }
    }

    /// Lowers the pen and opens the dropper again.
    pub fn lower(&mut self) {
        match &mut self.hardware {
            Hardware::Pen { pen, .. } => pen.lower(),
            Hardware::Drops { dropper, .. } => dropper.open(),
        }
    }

    /// The robot was moved without driving there (kidnap, placement): nothing sweeps
    /// from the old pose to the next one.
    pub fn reset_path(&mut self) {
        if let Hardware::Pen { pen, proximeters } = &mut self.hardware {
            pen.reset_path();
            proximeters.reset_path();
        }
        if let Some(c) = &mut self.cleaner {
            c.reset_path();
        }
        self.applied = None;
        self.pending = None;
        self.pending_dt = 0.0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trail::{Bounds, CleaningArea, CleaningParams, PenParams};
    use ant_core::rng::{self, Purpose};

    const DT: f32 = 1.0 / 60.0;

    /// A motion: forward speed (m/s) and turn rate (rad/s) for a duration (s).
    type Motion = (f32, f32, f32);

    /// Straight runs, curves of several radii both ways (at most about half a turn) and
    /// spins on the spot both ways.
    const MOTIONS: [Motion; 9] = [
        (0.25, 0.0, 4.0),
        (0.25, 0.25, 4.0), // radius 1 m
        (0.25, -0.8, 3.0), // radius 0.31 m
        (0.2, 2.0, 1.5),   // radius 0.1 m, inside the body
        (0.2, -2.0, 1.5),
        (0.05, 1.0, 3.0), // creeping turn, radius 5 cm
        (0.0, 1.5, 6.0),  // spin left, more than a full turn
        (0.0, -1.5, 6.0), // spin right
        (0.3, 0.0, 2.0),
    ];

    fn params(cleaning: Option<CleaningParams>) -> TrailParams {
        TrailParams {
            model: TrailModel::Pen {
                pen: PenParams {
                    unevenness: 0.0,
                    ..PenParams::default()
                },
                proximeters: Default::default(),
            },
            cleaning: cleaning.unwrap_or_default(),
            ..TrailParams::default()
        }
    }

    /// Runs `m` from the middle of a clean 4 × 4 m raster with physics steps of `dt`,
    /// reading at 5 Hz; returns the raster, the reads and the tip positions.
    fn run_at(p: &TrailParams, m: Motion, dt: f32) -> (TrailRaster, Vec<(u8, u8)>, Vec<[f32; 2]>) {
        let mut raster = TrailRaster::from_params(Bounds::new([0.0, 0.0], [4.0, 4.0]), p).unwrap();
        let mut rig = TrailRig::new(p, rng::stream(3, Purpose::Ink));
        let (v, w, secs) = m;
        let mut pose = RobotPose::new(2.0, 2.0, 0.3);
        let (mut reads, mut tips) = (Vec::new(), Vec::new());
        let steps = (secs / dt).round() as usize;
        let per_read = (0.2 / dt).round() as usize;
        for i in 0..=steps {
            rig.step(&mut raster, pose, dt);
            if i == steps {
                rig.flush(&mut raster);
            }
            tips.push(pose.to_world(p.pen().unwrap().position_m));
            if i % per_read == 0 {
                reads.push(rig.read(&raster));
            }
            pose.x += v * dt * (pose.heading + w * dt / 2.0).cos();
            pose.y += v * dt * (pose.heading + w * dt / 2.0).sin();
            pose.heading += w * dt;
        }
        (raster, reads, tips)
    }

    fn run(p: &TrailParams, m: Motion) -> (TrailRaster, Vec<(u8, u8)>, Vec<[f32; 2]>) {
        run_at(p, m, DT)
    }

    #[test]
    fn the_robot_never_senses_its_own_fresh_line() {
        let p = params(None);
        // Also with coarse physics steps: sensing before drawing keeps it true however
        // long a step is.
        for dt in [DT, 1.0 / 15.0] {
            for m in MOTIONS {
                let (raster, reads, _) = run_at(&p, m, dt);
                assert!(raster.total_ink() > 0.0);
                assert!(
                    reads.iter().all(|&r| r == (0, 0)),
                    "motion {m:?} dt {dt}: {reads:?}"
                );
            }
        }
    }

    #[test]
    fn batching_steps_changes_neither_ink_nor_reads() {
        // The rig applies its parts every two centimetres; stepping the parts themselves at
        // every physics step gives the same terrain and the same reads.
        let p = params(None);
        let mut r1 = TrailRaster::from_params(Bounds::new([0.0, 0.0], [4.0, 4.0]), &p).unwrap();
        let mut r2 = r1.clone();
        for r in [&mut r1, &mut r2] {
            // Old trails across the path, so there is something to read.
            for k in 0..8 {
                let x = 1.2 + 0.2 * k as f32;
                r.darken_rect(
                    &crate::trail::WorldRect::from_corners([x, 0.0], [x + 0.008, 4.0]),
                    0.6,
                );
            }
        }
        let mut rig = TrailRig::new(&p, rng::stream(3, Purpose::Ink));
        let (mut pen, mut bank) = (
            rig.pen().unwrap().clone(),
            rig.proximeters().unwrap().clone(),
        );
        let mut pose = RobotPose::new(1.0, 2.0, 0.2);
        let (mut reads1, mut reads2) = (Vec::new(), Vec::new());
        for i in 0..=600 {
            rig.step(&mut r1, pose, DT);
            bank.sample(&r2, pose);
            pen.step(&mut r2, pose, DT);
            if i % 12 == 0 {
                reads1.push(rig.read(&r1));
                reads2.push(bank.read());
            }
            let w = 0.8 * (i as f32 * 0.02).sin();
            pose.heading += w * DT;
            pose.x += 0.25 * DT * pose.heading.cos();
            pose.y += 0.25 * DT * pose.heading.sin();
        }
        rig.flush(&mut r1);
        assert_eq!(reads1, reads2);
        assert!(reads1.iter().any(|&r| r != (0, 0)));
        let (i1, i2) = (r1.total_ink(), r2.total_ink());
        assert!((i1 - i2).abs() < 0.01 * i2, "{i1} vs {i2}");
    }

    #[test]
    fn a_sensor_on_the_pen_line_would_sense_it() {
        // The control case: footprints straddling the line behind the tip read it.
        let mut p = params(None);
        p.proximeters_mut().unwrap().left_m = [0.10, 0.12, 0.14, 0.16].map(|x| [x, 0.0]);
        let (_, reads, _) = run(&p, MOTIONS[0]);
        assert!(reads[2..].iter().all(|&r| r == (4, 0)), "{reads:?}");
    }

    #[test]
    fn default_cleaning_keeps_the_fresh_trail() {
        let on = CleaningParams {
            enabled: true,
            ..CleaningParams::default()
        };
        for dt in [DT, 1.0 / 15.0] {
            for m in MOTIONS {
                let (plain, _, _) = run_at(&params(None), m, dt);
                let (cleaned, reads, _) = run_at(&params(Some(on.clone())), m, dt);
                assert!(cleaned.total_ink() > 0.0);
                assert_eq!(
                    plain.total_ink(),
                    cleaned.total_ink(),
                    "motion {m:?} dt {dt}"
                );
                assert!(reads.iter().all(|&r| r == (0, 0)));
            }
        }
    }

    #[test]
    fn cleaning_behind_the_pen_wipes_the_trail_as_it_is_laid() {
        let bad = CleaningParams {
            enabled: true,
            areas: vec![CleaningArea {
                x_m: [0.10, 0.16],
                y_m: [-0.02, 0.02],
            }],
            removal: 1.0,
        };
        let (raster, _, tips) = run(&params(Some(bad)), MOTIONS[0]);
        let end = *tips.last().unwrap();
        // Everything but the last 2 cm between the area's front edge and the tip is gone.
        let gone = tips
            .iter()
            .filter(|t| (t[0] - end[0]).hypot(t[1] - end[1]) > 0.025);
        assert!(gone.clone().count() > 200);
        assert!(
            gone.into_iter()
                .all(|t| raster.intensity(t[0], t[1]) == 0.0)
        );
        let (plain, _, _) = run(&params(None), MOTIONS[0]);
        assert!(
            raster.total_ink() < 0.03 * plain.total_ink(),
            "{} vs {}",
            raster.total_ink(),
            plain.total_ink()
        );
    }

    /// Drives 1 m east at 0.25 m/s from (1, 2) over a saturated 4 × 4 m floor with a
    /// cleaning rig (`enabled` says whether the rig is fitted at all); returns the floor
    /// and the rig, flushed.
    fn clean_over_filled_floor(enabled: bool) -> (TrailRaster, TrailRig) {
        let mut p = params(Some(CleaningParams {
            enabled: true,
            ..CleaningParams::default()
        }));
        p.enabled = enabled;
        let mut raster = TrailRaster::from_params(Bounds::new([0.0, 0.0], [4.0, 4.0]), &p).unwrap();
        raster.fill(1.0);
        let mut rig = TrailRig::new(&p, rng::stream(3, Purpose::Ink));
        for i in 0..=240 {
            rig.step(
                &mut raster,
                RobotPose::new(1.0 + i as f32 * 0.25 * DT, 2.0, 0.0),
                DT,
            );
        }
        rig.flush(&mut raster);
        (raster, rig)
    }

    #[test]
    fn cleaning_removes_old_trails_the_robot_drives_over() {
        let (raster, _) = clean_over_filled_floor(true);
        // Two strips of about 5.5 cm cleared over 1 m of travel.
        let cleared = 1.0 - raster.fraction_at_least(0.99);
        assert!(
            (cleared * 16.0 - 2.0 * 0.055 * 1.0).abs() < 0.01,
            "{}",
            cleared * 16.0
        );
        assert_eq!(raster.intensity(2.0, 2.1), 0.0);
        assert_eq!(raster.intensity(2.0, 2.0), 1.0);
    }

    #[test]
    fn same_seed_same_terrain() {
        let p = TrailParams::default();
        let draw = |seed| {
            let mut raster =
                TrailRaster::from_params(Bounds::new([0.0, 0.0], [4.0, 4.0]), &p).unwrap();
            let mut rig = TrailRig::new(&p, rng::stream(seed, Purpose::Ink));
            for i in 0..600 {
                let t = i as f32 * DT;
                rig.step(
                    &mut raster,
                    RobotPose::new(2.0 + t.cos(), 2.0 + t.sin(), t + 1.57),
                    DT,
                );
            }
            raster.downsampled(1).data
        };
        assert_eq!(draw(5), draw(5));
        assert_ne!(draw(5), draw(6));
    }

    #[test]
    fn reset_path_after_a_kidnap_draws_no_line_across() {
        let p = params(None);
        let mut raster = TrailRaster::from_params(Bounds::new([0.0, 0.0], [4.0, 4.0]), &p).unwrap();
        let mut rig = TrailRig::new(&p, rng::stream(3, Purpose::Ink));
        rig.step(&mut raster, RobotPose::new(1.0, 1.0, 0.0), DT);
        rig.reset_path();
        rig.step(&mut raster, RobotPose::new(1.1, 1.0, 0.0), DT); // within the jump limit
        assert_eq!(raster.total_ink(), 0.0);
    }

    fn drops(cleaning: bool) -> TrailParams {
        TrailParams {
            model: TrailModel::drops(),
            cleaning: CleaningParams {
                enabled: cleaning,
                ..CleaningParams::default()
            },
            ..TrailParams::default()
        }
    }

    /// Drives 1 m east at 0.25 m/s from (1, 2) over a floor of density `fill` with a
    /// drop rig; returns the floor and the rig, flushed.
    fn drive_drops(p: &TrailParams, fill: f32) -> (TrailRaster, TrailRig) {
        let mut raster = TrailRaster::from_params(Bounds::new([0.0, 0.0], [4.0, 4.0]), p).unwrap();
        raster.fill(fill);
        let mut rig = TrailRig::new(p, rng::stream(3, Purpose::Ink));
        for i in 0..=240 {
            rig.step(
                &mut raster,
                RobotPose::new(1.0 + i as f32 * 0.25 * DT, 2.0, 0.0),
                DT,
            );
        }
        rig.flush(&mut raster);
        (raster, rig)
    }

    #[test]
    fn drops_fall_at_the_frequency_under_the_field_and_the_pen_stays_up() {
        let p = drops(false);
        let (raster, mut rig) = drive_drops(&p, 0.0);
        // 4 s at 5 drops per second, 5 cm apart: separate discs of one drop's mass each.
        let dropper = rig.dropper().unwrap();
        assert_eq!(dropper.dropped(), 20);
        let mass = 20.0 * p.drops().unwrap().drop_mass();
        assert!(
            (raster.total_ink() - mass).abs() < 0.1 * mass,
            "{}",
            raster.total_ink()
        );
        assert!(rig.pen().is_none());
        // Driving straight, the drops fall all over the field's rectangle, but the floor
        // behind has had them for longer: the rear holds more than the front; no
        // proximeters.
        let m = rig.read_field(&raster).unwrap();
        assert!(m[0] < 0.5 * m[1] && m[1] > 1.0, "{m:?}");
        assert_eq!(rig.read(&raster), (0, 0));
        // The drops lie on the strip the drop rectangle swept, 7.5 cm and a radius either
        // side, from 10 cm and a radius behind the start to as far ahead of the end.
        let strip = (0..raster.rows()).flat_map(|r| (0..raster.cols()).map(move |c| (r, c)));
        for (r, c) in strip {
            if raster.cell(r, c) > 0.0 {
                let [x, y] = raster.cell_centre(r, c);
                assert!(
                    (y - 2.0).abs() < 0.0905 && (0.88..2.12).contains(&x),
                    "({x}, {y})"
                );
            }
        }
        // Backing up 15 cm over them, the field sees some ahead too.
        let mut back = rig.clone();
        let mut r2 = raster.clone();
        back.lift();
        back.step(&mut r2, RobotPose::new(1.85, 2.0, 0.0), DT);
        let ahead = back.read_field(&r2).unwrap();
        assert!(ahead[0] > 0.5 && ahead[1] > 0.5, "{ahead:?}");
    }

    #[test]
    fn a_lifted_or_unfitted_drop_rig_lays_nothing() {
        let p = drops(false);
        let mut raster = TrailRaster::from_params(Bounds::new([0.0, 0.0], [4.0, 4.0]), &p).unwrap();
        let mut rig = TrailRig::new(&p, rng::stream(3, Purpose::Ink));
        rig.lift();
        for i in 0..600 {
            rig.step(
                &mut raster,
                RobotPose::new(1.0 + i as f32 * 0.001, 2.0, 0.0),
                DT,
            );
        }
        assert_eq!(raster.total_ink(), 0.0);
        rig.lower();
        for i in 600..700 {
            rig.step(
                &mut raster,
                RobotPose::new(1.0 + i as f32 * 0.001, 2.0, 0.0),
                DT,
            );
        }
        assert!(raster.total_ink() > 0.0);
        let off = TrailParams {
            enabled: false,
            ..drops(false)
        };
        let (raster, rig) = drive_drops(&off, 0.0);
        assert_eq!(raster.total_ink(), 0.0);
        assert_eq!(rig.read_field(&raster), None);
    }

    #[test]
    fn cleaning_removes_markings_under_the_areas_and_none_elsewhere() {
        let p = drops(true);
        let (raster, _) = drive_drops(&p, 0.5);
        // The areas (x 0.17-0.20 m ahead, |y| 0.09-0.145 m) swept from x = 1.17 to 2.20.
        let swept = |x: f32, y: f32| {
            (1.17..=2.20).contains(&x) && (0.09..=0.145).contains(&(y - 2.0).abs())
        };
        // The drops fall within 7.5 cm and their radius of y = 2.
        let dropped = |y: f32| (y - 2.0).abs() <= 0.0905;
        let (mut cleared, mut kept, mut marked) = (0, 0, 0);
        for row in 0..raster.rows() {
            for col in 0..raster.cols() {
                let [x, y] = raster.cell_centre(row, col);
                let d = raster.cell(row, col);
                if swept(x, y) {
                    assert_eq!(d, 0.0, "({x}, {y})");
                    cleared += 1;
                } else if dropped(y) && d > 0.5 {
                    marked += 1;
                } else {
                    assert_eq!(d, raster.cell(0, 0), "({x}, {y})");
                    kept += 1;
                }
            }
        }
        assert!(
            cleared == 2 * 206 * 11 && marked > 300 && kept > 600_000,
            "{cleared} {marked} {kept}"
        );
    }

    #[test]
    fn a_rig_without_hardware_neither_draws_nor_cleans_nor_senses() {
        let (raster, mut rig) = clean_over_filled_floor(false);
        assert_eq!(rig.read(&raster), (0, 0));
        assert_eq!(raster.saturated_fraction(), 1.0);
    }
}
