//! The trail model through its public API, as the physics uses it: a 2 × 2.5 m arena, two
//! robots sharing the raster, reads at 5 Hz, a kidnap, erased sheets, cleaning.

use ant_core::rng::{self, Purpose};
use ant_sim::trail::{
    Bounds, CleaningParams, PAPER_SHEET_SIZE_M, REFERENCE_BODY_M, RobotPose, TrailParams,
    TrailRaster, TrailRig, WorldRect,
};
use proptest::prelude::*;

use crate::pinned;

/// This module's committed reference (see `pinned`); the values are bit-reproducible, so
/// the tolerance is a float's last digits.
fn pin(name: &str, measured: f64) {
    let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/trail.json");
    pinned::pin(&file, name, measured, 1e-9);
}

const DT: f32 = 1.0 / 60.0;

fn arena(p: &TrailParams) -> TrailRaster {
    TrailRaster::from_params(Bounds::new([0.0, 0.0], [2.0, 2.5]), p).unwrap()
}

/// Drives `rig` from `pose` at 0.25 m/s turning at `w` rad/s for `secs`, reading at 5 Hz.
fn drive(
    rig: &mut TrailRig,
    r: &mut TrailRaster,
    pose: &mut RobotPose,
    w: f32,
    secs: f32,
    t: &mut f64,
) -> Vec<(u8, u8)> {
    let mut reads = Vec::new();
    for i in 0..(secs / DT) as usize {
        *t += f64::from(DT);
        r.set_time(*t);
        pose.heading += w * DT;
        pose.x += 0.25 * DT * pose.heading.cos();
        pose.y += 0.25 * DT * pose.heading.sin();
        rig.step(r, *pose, DT);
        if i % 12 == 11 {
            reads.push(rig.read(r));
        }
    }
    reads
}

#[test]
fn one_robot_senses_anothers_trail_and_not_its_own() {
    let p = TrailParams::default();
    let [l, w] = REFERENCE_BODY_M;
    p.validate_for_body(l, w).unwrap();
    let mut raster = arena(&p);
    let mut a = TrailRig::new(&p, rng::stream(rng::trial_seed(1, 0), Purpose::Ink));
    let mut b = TrailRig::new(&p, rng::stream(rng::trial_seed(1, 1), Purpose::Ink));
    let mut t = 0.0;
    // Robot a drives north along x = 1.0; robot b then drives east across its line.
    let mut pa = RobotPose::new(1.0, 0.3, std::f32::consts::FRAC_PI_2);
    let own = drive(&mut a, &mut raster, &mut pa, 0.0, 6.0, &mut t);
    // 6 s of 1/60 s steps is 359 steps in f32 (6 / DT falls just short of 360), a read
    // every 12th: 29 reads, all blank.
    assert_eq!(own.len(), 29);
    assert!(own.iter().all(|&r| r == (0, 0)), "{own:?}");
    let mut pb = RobotPose::new(0.4, 1.0, 0.0);
    let crossing = drive(&mut b, &mut raster, &mut pb, 0.0, 2.4, &mut t);
    assert!(crossing.contains(&(4, 4)), "{crossing:?}");
}

#[test]
fn kidnap_erase_and_cleaning_through_the_api() {
    let p = TrailParams {
        cleaning: CleaningParams {
            enabled: true,
            ..CleaningParams::default()
        },
        ..TrailParams::default()
    };
    let mut raster = arena(&p);
    let mut rig = TrailRig::new(&p, rng::stream(2, Purpose::Ink));
    let mut t = 0.0;
    let mut pose = RobotPose::new(0.5, 0.5, 0.0);
    drive(&mut rig, &mut raster, &mut pose, 0.3, 4.0, &mut t);
    let ink = raster.total_ink();
    // A closed-form ceiling: 4 s at 0.25 m/s is a 1 m line, and a pen of width w, drawn
    // on cells of side c, can blacken at most that line's 1 m × (w + 2c) plus a square
    // cap at each end (total_ink is in m² of full black). What the run laid is the
    // committed reference's.
    let pen = p.pen().unwrap();
    let w = f64::from(pen.width_m) + 2.0 * f64::from(p.cell_size_m);
    assert!(ink <= 1.0 * w + 2.0 * w * w, "{ink} m² under a {w} m band");
    // And about what one pass lays: width × deposit × the pen's pressure law
    // 1 / (1 + v / pressure_half_speed_mps) (2/3 at 0.25 m/s), the unevenness averaging
    // out over 1 m; within 3 % for the raster's edges and the curve.
    let pass = f64::from(pen.width_m) * f64::from(pen.deposit)
        / (1.0 + 0.25 / f64::from(pen.pressure_half_speed_mps));
    assert!(
        (ink - pass).abs() < 0.03 * pass,
        "{ink} m² vs {pass} m² for one pass"
    );
    pin("kidnap, erase, cleaning: ink after 4 s", ink);
    // Kidnapped 1.5 m: no line across the arena.
    pose.y += 1.5;
    rig.reset_path();
    rig.step(&mut raster, pose, DT);
    rig.flush(&mut raster);
    assert_eq!(raster.total_ink(), ink);
    // A sheet over the start of the trail erases it there.
    let sheet = WorldRect {
        center: [0.75, 0.5],
        size: PAPER_SHEET_SIZE_M,
        angle: 0.3,
    };
    raster.erase_rect(&sheet);
    assert_eq!(raster.intensity(0.75, 0.5), 0.0);
    assert!(raster.total_ink() < ink);
    pin(
        "kidnap, erase, cleaning: ink after the erase",
        raster.total_ink(),
    );
    // Recording views.
    let view = raster.downsampled(10);
    assert_eq!((view.cols, view.rows), (40, 50));
    // The view holds the darkest fine cell of each block on 0-255: a block with a fine
    // cell of at least 1/255 shows, a block with no ink does not. Checked against the
    // raster's own cells, then the count pinned.
    let mut darkest = vec![0.0f32; view.cols * view.rows];
    for r in 0..raster.rows() {
        for c in 0..raster.cols() {
            let b = (r / 10) * view.cols + c / 10;
            darkest[b] = darkest[b].max(raster.cell(r, c));
        }
    }
    for (b, (&d, &v)) in darkest.iter().zip(&view.data).enumerate() {
        assert!(d < 1.0 / 255.0 || v > 0, "block {b}: {d} shown as {v}");
        assert!(d > 0.0 || v == 0, "block {b}: no ink shown as {v}");
    }
    let inked = view.data.iter().filter(|&&d| d > 0).count();
    pin(
        "kidnap, erase, cleaning: inked 10 x 10 blocks",
        inked as f64,
    );
    assert!(raster.saturated_fraction() <= raster.fraction_at_least(0.25));
}

#[test]
fn faint_pen_trails_are_missed_once_and_found_twice() {
    let mut p = TrailParams::default();
    p.pen_mut().unwrap().unevenness = 0.0;
    let mut raster = arena(&p);
    let mut layer = TrailRig::new(&p, rng::stream(3, Purpose::Ink));
    layer.pen_mut().unwrap().make_faint();
    let mut t = 0.0;
    let mut pa = RobotPose::new(1.0, 0.3, std::f32::consts::FRAC_PI_2);
    drive(&mut layer, &mut raster, &mut pa, 0.0, 6.0, &mut t);
    let mut probe = TrailRig::new(&p, rng::stream(4, Purpose::Ink));
    probe.pen_mut().unwrap().lift();
    let mut pb = RobotPose::new(0.4, 1.0, 0.0);
    let once = drive(&mut probe, &mut raster, &mut pb, 0.0, 2.4, &mut t);
    // 2.4 s: 144 steps (2.4 / DT rounds the other way in f32), 12 reads, none a trail.
    assert_eq!(once.len(), 12);
    assert!(once.iter().all(|&r| r == (0, 0)), "{once:?}");
    // A second faint pass over the same line adds up above the threshold.
    let mut pa = RobotPose::new(1.0, 0.3, std::f32::consts::FRAC_PI_2);
    layer.reset_path();
    drive(&mut layer, &mut raster, &mut pa, 0.0, 6.0, &mut t);
    let mut pb = RobotPose::new(0.4, 1.0, 0.0);
    probe.reset_path();
    let twice = drive(&mut probe, &mut raster, &mut pb, 0.0, 2.4, &mut t);
    assert!(twice.contains(&(4, 4)), "{twice:?}");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// Any pose sequence — off the raster, jumping, spinning, NaN — keeps darkness in
    /// [0, 1], never panics, and reads at most four per side.
    #[test]
    fn any_motion_keeps_the_raster_sane(
        moves in prop::collection::vec((-3.0f32..5.0, -3.0f32..5.5, -10.0f32..10.0, any::<bool>()), 1..80),
        clean in any::<bool>(),
    ) {
        let mut p = TrailParams::default();
        p.cleaning.enabled = clean;
        p.evaporation_half_life_s = Some(30.0);
        let mut raster = arena(&p);
        let mut rig = TrailRig::new(&p, rng::stream(5, Purpose::Ink));
        let mut pose = RobotPose::new(1.0, 1.0, 0.0);
        for (k, (x, y, h, nan)) in moves.into_iter().enumerate() {
            // Mostly small moves towards the target, sometimes a jump or a NaN.
            pose = if k % 7 == 3 { RobotPose::new(x, y, h) } else {
                RobotPose::new(pose.x + (x - pose.x) * 0.01, pose.y + (y - pose.y) * 0.01, pose.heading + h * 0.01)
            };
            let stepped = if nan { RobotPose::new(f32::NAN, pose.y, pose.heading) } else { pose };
            raster.set_time(k as f64 * 0.5);
            rig.step(&mut raster, stepped, DT);
            let (l, r) = rig.read(&raster);
            prop_assert!(l <= 4 && r <= 4);
        }
        rig.flush(&mut raster);
        let v = raster.downsampled(1);
        prop_assert_eq!(v.data.len(), raster.cols() * raster.rows());
        prop_assert!(raster.total_ink() >= 0.0 && raster.total_ink() <= 5.0);
        prop_assert!((0.0..=1.0).contains(&raster.saturated_fraction()));
        prop_assert!((0.0..=1.0).contains(&raster.intensity(pose.x, pose.y)));
    }
}
