//! The simulated Pebbles' trail sensor (paper sections VII–VIII, after the journal
//! version): a 2-D field of the floor below the robot, partitioned into front, rear, left
//! and right, read at the control rate. Each partition reports its markings — the
//! marking density summed over its cells, in units of one fresh drop on blank floor
//! ([`DropParams::drop_mass`](super::DropParams::drop_mass)) — and the controller steers
//! towards the partition with the fewest
//! ([`ant_core::controller::trail_field`]).
//!
//! **Pixels.** The field is a rectangle in the robot frame, divided into square-ish
//! pixels ([`SensorFieldParams::pixel_m`], 1 cm by default) as a camera under the body
//! sees the floor: each pixel reads the raster cell that holds its centre. The pixels are
//! fixed to the robot, so as the robot turns they sample other cells, as a real sensor's
//! would.
//!
//! **Partitions.** The field's two diagonals cut it into four triangles of equal area:
//! the front one (ahead of the centre), the rear one, and the left and right ones. A
//! pixel belongs to the partition its centre lies in (a centre on a front half-diagonal
//! goes to the front, on a rear one to that side), worked out once when the field is
//! built. A partition's markings are the mean of its pixels times its area, so every
//! partition of a uniformly marked floor reads the same.
//!
//! **Cost.** A read steps along each row of pixels in the raster's cell coordinates and
//! sums three runs (rear, side, front) of cell lookups: a few instructions a pixel and no
//! geometry per row. A field whose box holds no ink at all (the occupancy map says so)
//! reads no cells. The default field's 480 pixels cost about 8 600 instructions a read
//! (`trail_drops` bench, `field_read`), about 12 a pixel; counting whole cells by their
//! centres, with the diagonals' crossings worked out exactly on each raster row, cost
//! about 13 500. The pixels' sampling error is unbiased and a little larger than whole
//! cells' (a partition off the area integral by 4.5 % rms against 3 % on a floor half
//! covered by drops; see the tests).

use super::error::{TrailError, check_inside_body, check_range, wide};
use super::pose::{Frame, RobotPose};
use super::raster::{DARKNESS_SCALE, TrailRaster};
use super::scan::{Grid, Shape};
use ant_core::controller::trail_field::Partition;
use serde::{Deserialize, Serialize};

/// Default field size `[length, width]`, metres: `[0.30, 0.16]`. Long enough to see a
/// dotted line of drops along it as several drops (0.30 m holds seven at the default 4 cm
/// spacing) and to see trails ahead before the body is over them; 0.16 m wide so that it
/// stays inside the strips the default cleaning areas wipe (|y| ≥ 0.09 m): the robot does
/// not see the floor it has just cleaned as uncovered on both sides and turn into it
/// (the paper's warning against robots perceiving cleaned terrain as uncovered).
pub const DEFAULT_FIELD_SIZE_M: [f32; 2] = [0.30, 0.16];

/// Default field centre in the robot frame, metres: the body centre, so the field is
/// "the floor area below the robot" and its front and rear reach equally far.
pub const DEFAULT_FIELD_CENTER_M: [f32; 2] = [0.0, 0.0];

/// Default pixel size, metres: 1 cm, the drop raster's cell
/// ([`DEFAULT_DROP_CELL_SIZE_M`](super::raster::DEFAULT_DROP_CELL_SIZE_M)), so the field
/// samples the floor about once per cell: 30 × 16 pixels for the default field.
pub const DEFAULT_FIELD_PIXEL_M: f32 = 0.01;

/// The sensor field's parameters: a world file's `[trail.sensor_field]` table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SensorFieldParams {
    /// `[length along x, width along y]`, metres ([`DEFAULT_FIELD_SIZE_M`]); each at
    /// least two raster cells, and the field on the body.
    pub size_m: [f32; 2],
    /// Centre in the robot frame `[x, y]`, metres ([`DEFAULT_FIELD_CENTER_M`]).
    pub center_m: [f32; 2],
    /// Side of a pixel, metres ([`DEFAULT_FIELD_PIXEL_M`]): each side of the field is
    /// divided into the nearest whole number of pixels (at least two).
    pub pixel_m: f32,
}

impl Default for SensorFieldParams {
    fn default() -> Self {
        SensorFieldParams {
            size_m: DEFAULT_FIELD_SIZE_M,
            center_m: DEFAULT_FIELD_CENTER_M,
            pixel_m: DEFAULT_FIELD_PIXEL_M,
        }
    }
}

impl SensorFieldParams {
    /// Whether these are the defaults (a world file that leaves the table out).
    pub fn is_default(&self) -> bool {
        *self == SensorFieldParams::default()
    }

    /// Checks every range that does not depend on the body; `cell_size_m` is the raster's.
    pub fn validate(&self, cell_size_m: f32) -> Result<(), TrailError> {
        for (i, s) in self.size_m.iter().enumerate() {
            check_range(
                &format!("sensor_field.size_m[{i}]"),
                wide(*s),
                2.0 * wide(cell_size_m),
                10.0,
                "metres, at least two cells",
            )?;
        }
        for (i, c) in self.center_m.iter().enumerate() {
            check_range(
                &format!("sensor_field.center_m[{i}]"),
                wide(*c),
                -10.0,
                10.0,
                "metres",
            )?;
        }
        check_range(
            "sensor_field.pixel_m",
            wide(self.pixel_m),
            1e-3,
            0.1,
            "metres",
        )
    }

    /// Checks that the field lies under a body `length_m` × `width_m`.
    pub fn validate_for_body(&self, length_m: f32, width_m: f32) -> Result<(), TrailError> {
        let ([l, w], [x, y]) = (self.size_m, self.center_m);
        check_inside_body(
            "sensor_field.size_m[0]",
            [x - l / 2.0, x + l / 2.0],
            -length_m / 2.0,
            length_m / 2.0,
        )?;
        check_inside_body(
            "sensor_field.size_m[1]",
            [y - w / 2.0, y + w / 2.0],
            -width_m / 2.0,
            width_m / 2.0,
        )
    }
}

/// One robot's sensor field: its pixels, fixed in the robot frame, as rows along the
/// robot's forward axis.
#[derive(Debug, Clone)]
pub struct SensorField {
    center: [f32; 2],
    half: [f32; 2],
    /// Distance from one pixel centre to the next along the field's length and width:
    /// the sizes divided into whole pixels.
    pitch: [f32; 2],
    /// Pixels in each row (along the length).
    across: usize,
    rows: Vec<PixelRow>,
    /// Markings per stored unit read at one pixel, by partition: a quarter of the field's
    /// area shared among the partition's pixels, over the stored scale and the drop mass.
    per_stored: [f64; 4],
}

/// One row of pixels at lateral offset `t` from the field centre. Along a row the
/// partitions come in the order rear, side, front (both diagonal functions grow with the
/// forward coordinate), so the row is three runs of pixel indices.
#[derive(Debug, Clone, Copy)]
struct PixelRow {
    t: f32,
    side: Partition,
    /// The first pixel of the side run and of the front run.
    breaks: [usize; 2],
}

impl SensorField {
    /// A field as `params` say, counting markings in units of `drop_mass` (darkness ×
    /// m², > 0).
    pub fn new(params: &SensorFieldParams, drop_mass: f64) -> Self {
        let half = params.size_m.map(|s| s / 2.0);
        let counts = pixel_counts(params);
        let pitch = [0, 1].map(|i| params.size_m[i] / counts[i] as f32);
        let mut rows = Vec::with_capacity(counts[1]);
        let mut in_part = [0usize; 4];
        for j in 0..counts[1] {
            let t = -half[1] + (j as f32 + 0.5) * pitch[1];
            let side = if t > 0.0 {
                Partition::Left
            } else {
                Partition::Right
            };
            let mut in_row = [0usize; 4];
            for i in 0..counts[0] {
                let s = -half[0] + (i as f32 + 0.5) * pitch[0];
                let p = partition_of(f64::from(s / half[0]), f64::from(t / half[1]));
                in_row[p.index()] += 1;
            }
            // The row's runs, in the order rear, side, front, are as long as its counts.
            let rear = in_row[Partition::Rear.index()];
            rows.push(PixelRow {
                t,
                side,
                breaks: [rear, rear + in_row[side.index()]],
            });
            for (n, k) in in_part.iter_mut().zip(in_row) {
                *n += k;
            }
        }
        let quarter = f64::from(params.size_m[0]) * f64::from(params.size_m[1]) / 4.0;
        let per_unit = quarter / (f64::from(DARKNESS_SCALE) * drop_mass.max(1e-12));
        SensorField {
            center: params.center_m,
            half,
            pitch,
            across: counts[0],
            rows,
            per_stored: in_part.map(|n| if n == 0 { 0.0 } else { per_unit / n as f64 }),
        }
    }

    /// Markings under each partition at `pose`, indexed by [`Partition::index`]; zeros
    /// for a non-finite pose.
    pub fn read(&self, raster: &TrailRaster, pose: RobotPose) -> [f64; 4] {
        if !pose.is_finite() {
            return [0.0; 4];
        }
        self.read_framed(raster, pose.frame())
    }

    pub(crate) fn read_framed(&self, raster: &TrailRaster, frame: Frame) -> [f64; 4] {
        let sums = self.stored_sums(raster, frame);
        let gain = f64::from(raster.gain());
        let mut out = [0.0; 4];
        for (i, s) in sums.iter().enumerate() {
            out[i] = *s as f64 * self.per_stored[i] * gain;
        }
        out
    }

    /// Sums of the stored values under the pixels, per partition.
    fn stored_sums(&self, raster: &TrailRaster, frame: Frame) -> [u64; 4] {
        self.sums(raster, frame, false)
    }

    /// [`Self::stored_sums`], testing every pixel against the raster's edges when
    /// `always_check` is set or the field's box reaches past them.
    fn sums(&self, raster: &TrailRaster, frame: Frame, always_check: bool) -> [u64; 4] {
        let c = frame.to_world(self.center);
        let [a, b] = self.half;
        let mut sums = [0u64; 4];
        let g = *raster.grid();
        let [x_lo, y_lo, x_hi, y_hi] = Shape::rect_bounding_box(c, frame.u, frame.v, a, b);
        // A pixel reads the cell holding its centre, whose own centre is within half a
        // cell of it: a box one cell wider than the field holds all of those centres.
        let w = g.cell;
        if !raster.may_hold_ink_in_box(x_lo - w, y_lo - w, x_hi + w, y_hi + w) {
            return sums;
        }
        // Pixel positions in cell units, where cell (r, c) is [c, c + 1) × [r, r + 1).
        let to_cells = |p: [f32; 2]| [(p[0] - g.x0) * g.inv_cell, (p[1] - g.y0) * g.inv_cell];
        let unit = |d: [f32; 2], k: f32| [d[0] * k * g.inv_cell, d[1] * k * g.inv_cell];
        let step = unit(frame.u, self.pitch[0]).map(fixed);
        let lateral = unit(frame.v, 1.0);
        let first_s = -a + 0.5 * self.pitch[0];
        let origin = to_cells(frame.to_world([self.center[0] + first_s, self.center[1]]));
        // The field's box inside the raster: every pixel reads a cell of it, unchecked.
        let [bx0, by0] = to_cells([x_lo, y_lo]);
        let [bx1, by1] = to_cells([x_hi, y_hi]);
        let inside =
            !always_check && bx0 >= 0.0 && by0 >= 0.0 && bx1 < g.cols as f32 && by1 < g.rows as f32;
        let cells = raster.cells();
        for row in &self.rows {
            let start = [
                fixed(origin[0] + row.t * lateral[0]),
                fixed(origin[1] + row.t * lateral[1]),
            ];
            let [s1, s2] = row.breaks;
            let runs = [
                (0, s1, Partition::Rear),
                (s1, s2, row.side),
                (s2, self.across, Partition::Front),
            ];
            for (lo, hi, part) in runs {
                let sum = if inside {
                    sum_run::<false>(cells, &g, start, step, lo, hi)
                } else {
                    sum_run::<true>(cells, &g, start, step, lo, hi)
                };
                sums[part.index()] += u64::from(sum);
            }
        }
        sums
    }
}

/// How many pixels the field has along its length and width: the sizes over the pixel
/// size, rounded, at least two each.
fn pixel_counts(params: &SensorFieldParams) -> [usize; 2] {
    params
        .size_m
        .map(|s| ((s / params.pixel_m).round() as usize).max(2))
}

/// The partition of a point whose forward and left coordinates, scaled to the field's
/// half sizes, are `s` and `t`: with `g0 = s − t` and `g1 = s + t`, front where both are
/// ≥ 0, rear where both are negative, left where only `g1` is ≥ 0, right where only `g0`
/// is (a point on a front half-diagonal goes to the front, on a rear one to that side).
fn partition_of(s: f64, t: f64) -> Partition {
    match (s - t < 0.0, s + t < 0.0) {
        (false, false) => Partition::Front,
        (true, true) => Partition::Rear,
        (true, false) => Partition::Left,
        (false, true) => Partition::Right,
    }
}

/// Fractional bits of the fixed-point cell coordinates a read steps through: an integer
/// add and a shift per pixel and axis, where a float-to-integer conversion with Rust's
/// saturating semantics costs several instructions. 2^-32 of a cell is far below any
/// rounding that matters, and `i64` holds any raster's coordinates (under 2^28 cells).
const FRAC_BITS: u32 = 32;

/// A coordinate in cell units as fixed point.
#[inline]
fn fixed(x: f32) -> i64 {
    (f64::from(x) * (1u64 << FRAC_BITS) as f64) as i64
}

/// The sum of the stored values under pixels `lo..hi` of a row that starts at `start`
/// and steps by `step` (fixed-point cell units). `CHECKED` skips pixels outside the
/// raster; without it the caller has made sure there are none. A row of a field under
/// 10 m has at most 10^4 pixels of values under 2^16, so `u32` cannot overflow.
#[inline(always)]
fn sum_run<const CHECKED: bool>(
    cells: &[u16],
    g: &Grid,
    start: [i64; 2],
    step: [i64; 2],
    lo: usize,
    hi: usize,
) -> u32 {
    let mut sum = 0u32;
    let k = lo as i64;
    let (mut x, mut y) = (start[0] + k * step[0], start[1] + k * step[1]);
    for _ in lo..hi {
        // The shift is the floor; a negative coordinate becomes a huge index.
        let (c, r) = ((x >> FRAC_BITS) as usize, (y >> FRAC_BITS) as usize);
        x += step[0];
        y += step[1];
        if CHECKED && (c >= g.cols || r >= g.rows) {
            continue;
        }
        sum += u32::from(cells[r * g.cols + c]);
    }
    sum
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trail::dropper::{DropParams, drop_disc};
    use crate::trail::raster::Bounds;

    const CELL: f32 = crate::trail::raster::DEFAULT_DROP_CELL_SIZE_M;

    /// The pen's raster cell, for the tests that count hand-placed drops: a default drop
    /// covers 28 of its cells give or take a few, against 4 to 9 of the drop raster's, so
    /// each drop reads as one marking to within a few percent.
    const FINE: f32 = crate::trail::raster::DEFAULT_CELL_SIZE_M;

    fn raster() -> TrailRaster {
        TrailRaster::new(Bounds::new([0.0, 0.0], [3.0, 3.0]), CELL).unwrap()
    }

    fn field() -> SensorField {
        SensorField::new(
            &SensorFieldParams::default(),
            DropParams::default().drop_mass(),
        )
    }

    /// A fine raster, and the default field with pixels of its cell size.
    fn fine() -> (TrailRaster, SensorField) {
        let r = TrailRaster::new(Bounds::new([0.0, 0.0], [3.0, 3.0]), FINE).unwrap();
        let params = SensorFieldParams {
            pixel_m: FINE,
            ..SensorFieldParams::default()
        };
        (
            r,
            SensorField::new(&params, DropParams::default().drop_mass()),
        )
    }

    /// A drop of the default size and amount with its centre at `local` in the frame of
    /// `pose`.
    fn drop(r: &mut TrailRaster, pose: RobotPose, local: [f32; 2]) {
        let amount_q16 = (DropParams::default().amount * 65_536.0).round() as u32;
        drop_disc(r, pose.to_world(local), DEFAULT_DIAMETER / 2.0, amount_q16);
    }

    const DEFAULT_DIAMETER: f32 = crate::trail::dropper::DEFAULT_DIAMETER_M;

    /// The markings over the field's area as the raster holds them: each cell's density
    /// times the share of its area in each partition, the shares from 8 × 8 points in
    /// the cell.
    fn area_reference(f: &SensorField, r: &TrailRaster, pose: RobotPose) -> [f64; 4] {
        let frame = pose.frame();
        let c = frame.to_world(f.center);
        let g = *r.grid();
        let per_point = f64::from(CELL * CELL) / 64.0 / DropParams::default().drop_mass();
        let reach = f.half[0].hypot(f.half[1]);
        let cols = g.col_range(c[0] - reach, c[0] + reach).unwrap();
        let rows = g.row_range(c[1] - reach, c[1] + reach).unwrap();
        let mut sums = [0.0; 4];
        for row in rows.0..=rows.1 {
            for col in cols.0..=cols.1 {
                let v = f64::from(r.cell(row, col)) * per_point;
                for k in 0..64 {
                    let d = [
                        g.col_centre(col) + ((k % 8) as f32 - 3.5) / 8.0 * CELL - c[0],
                        g.row_centre(row) + ((k / 8) as f32 - 3.5) / 8.0 * CELL - c[1],
                    ];
                    let s = (d[0] * frame.u[0] + d[1] * frame.u[1]) / f.half[0];
                    let t = (d[0] * frame.v[0] + d[1] * frame.v[1]) / f.half[1];
                    if s.abs() <= 1.0 && t.abs() <= 1.0 {
                        sums[partition_of(f64::from(s), f64::from(t)).index()] += v;
                    }
                }
            }
        }
        sums
    }

    /// A floor of drops 4 cm apart (jittered) on a square 0.52 m wide around `base`,
    /// covering about half of it, so every partition of a field there holds drop edges,
    /// turned any way.
    fn dotted_floor(base: RobotPose) -> TrailRaster {
        let mut r = raster();
        for i in 0..14 {
            for j in 0..14 {
                let jitter = 0.007 * ((i * 7 + j * 3) % 5) as f32;
                drop(
                    &mut r,
                    base,
                    [-0.26 + 0.04 * i as f32 + jitter, -0.26 + 0.04 * j as f32],
                );
            }
        }
        r
    }

    fn rounded(m: [f64; 4]) -> [i64; 4] {
        m.map(|x| x.round() as i64)
    }

    #[test]
    fn hand_placed_drops_count_in_their_partitions() {
        for heading in [0.0f32, 0.4, 1.2, 2.0, 3.0, -0.7, -2.5] {
            let pose = RobotPose::new(1.5, 1.5, heading);
            let (mut r, f) = fine();
            assert_eq!(f.read(&r, pose), [0.0; 4]);
            // Front: 2 drops, rear: 1, left: 3, right: none (robot frame, well inside).
            for p in [[0.10, 0.0], [0.06, -0.01], [-0.09, 0.0]] {
                drop(&mut r, pose, p);
            }
            for x in [-0.04, 0.0, 0.04] {
                drop(&mut r, pose, [x, 0.058]);
            }
            let m = f.read(&r, pose);
            assert_eq!(rounded(m), [2, 1, 3, 0], "heading {heading}: {m:?}");
            // Each drop counts as one marking to within the raster's rounding.
            for (got, want) in m.iter().zip([2.0, 1.0, 3.0, 0.0]) {
                assert!((got - want).abs() < 0.2 * want.max(1.0), "{m:?}");
            }
        }
    }

    #[test]
    fn a_turned_body_sees_the_same_drops_in_other_partitions() {
        let (mut r, f) = fine();
        let pose = RobotPose::new(1.5, 1.5, 0.0);
        drop(&mut r, pose, [0.10, 0.0]); // ahead of the body at heading 0
        let turned = |h: f32| rounded(f.read(&r, RobotPose::new(1.5, 1.5, h)));
        assert_eq!(turned(0.0), [1, 0, 0, 0]);
        assert_eq!(turned(std::f32::consts::PI), [0, 1, 0, 0]);
        // Turned left by 90°, the drop (east of the centre) is on the robot's right — but
        // 0.10 m to the side is outside the 0.16 m wide field.
        assert_eq!(turned(std::f32::consts::FRAC_PI_2), [0, 0, 0, 0]);
        let (mut r2, _) = fine();
        drop(&mut r2, pose, [0.045, 0.0]);
        let at = |h: f32| rounded(f.read(&r2, RobotPose::new(1.5, 1.5, h)));
        assert_eq!(at(std::f32::consts::FRAC_PI_2), [0, 0, 0, 1]);
        assert_eq!(at(-std::f32::consts::FRAC_PI_2), [0, 0, 1, 0]);
    }

    #[test]
    fn drops_outside_the_field_are_not_sensed() {
        let (mut r, f) = fine();
        let pose = RobotPose::new(1.5, 1.5, 0.7);
        for p in [
            [0.2, 0.0],
            [-0.2, 0.0],
            [0.0, 0.11],
            [0.0, -0.11],
            [-0.18, 0.0],
        ] {
            drop(&mut r, pose, p);
        }
        assert!(r.total_ink() > 0.0);
        assert_eq!(f.read(&r, pose), [0.0; 4]);
    }

    #[test]
    fn the_pixels_read_what_the_cells_under_the_field_hold() {
        // The pixels sample the floor about once per cell. On a floor half covered by
        // drops, a partition's reading (about 5 markings) differs from the area integral
        // of the raster under it by sampling alone: unbiased, a few percent typically
        // (whole cells counted by their centres differ by about 3 % of the integral
        // here; the pixels by about 4.5 %).
        let f = field();
        let r = dotted_floor(RobotPose::new(1.5, 1.5, 0.0));
        let mut errors = Vec::new();
        for k in 0..64 {
            let pose = RobotPose::new(1.5 + 0.001 * k as f32, 1.5, k as f32 * 0.098);
            let (got, want) = (f.read(&r, pose), area_reference(&f, &r, pose));
            for (g, w) in got.iter().zip(want) {
                assert!(w > 2.0, "pose {k}: {want:?}");
                errors.push((g - w) / w);
            }
        }
        let n = errors.len() as f64;
        let bias = errors.iter().sum::<f64>() / n;
        let rms = (errors.iter().map(|e| e * e).sum::<f64>() / n).sqrt();
        let worst = errors.iter().fold(0.0f64, |m, e| m.max(e.abs()));
        assert!(
            bias.abs() < 0.015 && rms < 0.06 && worst < 0.2,
            "bias {bias}, rms {rms}, worst {worst}"
        );
    }

    #[test]
    fn pixels_past_the_raster_edge_read_nothing() {
        let f = field();
        let mut r = raster();
        r.fill(1.0);
        // Inside the raster, checking every pixel changes nothing.
        let pose = RobotPose::new(1.5, 1.2, 0.4);
        let frame = pose.frame();
        assert_eq!(f.sums(&r, frame, true), f.stored_sums(&r, frame));
        // Centred 5 cm from the raster's left edge, heading south: the robot's right is
        // west. Of the 16 pixel rows across the field (1 cm apart, from 7.5 cm right to
        // 7.5 cm left), the 3 more than 5 cm to the right lie at x < 0 and read nothing;
        // they hold right, rear and front pixels, and the left rows are all inside.
        let edge = RobotPose::new(0.05, 1.5, -std::f32::consts::FRAC_PI_2);
        let centre = RobotPose::new(1.5, 1.5, 0.0);
        let (full, m) = (f.read(&r, centre), f.read(&r, edge));
        let left = Partition::Left.index();
        assert!((m[left] - full[left]).abs() < 1e-9, "{m:?} of {full:?}");
        for p in [Partition::Right, Partition::Rear, Partition::Front] {
            let share = m[p.index()] / full[p.index()];
            assert!(share > 0.0 && share < 1.0, "{p:?}: {m:?} of {full:?}");
        }
        let total = |sums: [u64; 4]| sums.iter().sum::<u64>();
        let inside = total(f.sums(&r, edge.frame(), false));
        assert_eq!(inside * 16, total(f.stored_sums(&r, centre.frame())) * 13);
    }

    #[test]
    fn each_pixel_lies_in_the_partition_of_its_run() {
        for params in [
            SensorFieldParams::default(),
            SensorFieldParams {
                size_m: [0.21, 0.13],
                pixel_m: 0.01,
                ..SensorFieldParams::default()
            },
        ] {
            let f = SensorField::new(&params, DropParams::default().drop_mass());
            for row in &f.rows {
                for i in 0..f.across {
                    let s = -f.half[0] + (i as f32 + 0.5) * f.pitch[0];
                    let want = partition_of(f64::from(s / f.half[0]), f64::from(row.t / f.half[1]));
                    let got = if i < row.breaks[0] {
                        Partition::Rear
                    } else if i < row.breaks[1] {
                        row.side
                    } else {
                        Partition::Front
                    };
                    assert_eq!(got, want, "{params:?}: row {}, pixel {i}", row.t);
                }
            }
        }
    }

    #[test]
    fn equal_partitions_on_uniform_floor() {
        // Four triangles of equal area: 0.012 m² each of full density, over 7.07 cm² a drop.
        // Each partition reads its pixels' mean times its area, so a uniform floor reads
        // the same in all four, turned any way (to the `f32` sizes' rounding against the
        // area worked out here).
        let f = field();
        let mut r = raster();
        r.fill(1.0);
        let each = 0.30 * 0.16 / 4.0 / DropParams::default().drop_mass();
        for k in 0..16 {
            let m = f.read(&r, RobotPose::new(1.5, 1.5, k as f32 * 0.41));
            assert!(m.iter().all(|&x| x == m[0]), "{k}: {m:?}");
            assert!((m[0] - each).abs() < 1e-6 * each, "{k}: {m:?} vs {each}");
        }
    }

    #[test]
    fn about_equal_is_a_partitions_chance_spread_at_half_saturation() {
        // The controller's default "about equal" is the standard deviation of a default
        // partition's count when each of its drop areas is marked with probability 1/2.
        let [l, w] = DEFAULT_FIELD_SIZE_M;
        let areas = f64::from(l) * f64::from(w) / 4.0 / DropParams::default().drop_mass();
        let sd = (areas * 0.5 * 0.5).sqrt();
        let default = ant_core::controller::trail_field::DEFAULT_EQUAL_WITHIN;
        assert!((default - sd).abs() < 0.1, "{default} vs {sd}");
    }

    #[test]
    fn invalid_params_name_the_field_and_the_range() {
        let p = SensorFieldParams {
            size_m: [0.005, 0.16],
            ..SensorFieldParams::default()
        };
        let e = p.validate(FINE).unwrap_err();
        assert_eq!(
            e.to_string(),
            "sensor_field.size_m[0] = 0.005 is out of range: expected [0.01, 10] (metres, at least two cells)"
        );
        let p = SensorFieldParams {
            size_m: [0.30, 0.40],
            ..SensorFieldParams::default()
        };
        let e = p.validate_for_body(0.41, 0.30).unwrap_err();
        assert_eq!(e.field(), Some("sensor_field.size_m[1]"));
        assert!(e.to_string().contains("outside the robot body"), "{e}");
        assert!(
            SensorFieldParams::default()
                .validate_for_body(0.41, 0.30)
                .is_ok()
        );
    }
}
