//! The simulated Pebbles' trail sensor (paper sections VII–VIII, after the journal
//! version): a 2-D field of the floor below the robot, partitioned into front, rear, left
//! and right, read at the control rate. Each partition reports its markings — the
//! marking density summed over its cells, in units of one fresh drop on blank floor
//! ([`DropParams::drop_mass`](super::DropParams::drop_mass)) — and the controller steers
//! towards the partition with the fewest
//! ([`ant_core::controller::trail_field`]).
//!
//! **Partitions.** The field is a rectangle in the robot frame; its two diagonals cut it
//! into four triangles of equal area: the front one (ahead of the centre), the rear one,
//! and the left and right ones. A cell belongs to the field when its centre does, and to
//! the partition its centre lies in (a centre on a front half-diagonal goes to the front,
//! on a rear one to that side).
//!
//! **Cost.** The field is scanned as row spans of the raster (the crate's convex-shape scan);
//! along a row the two diagonals are crossed at most once each, found in closed form and
//! settled by the same arithmetic a per-cell test would use, so each span splits into at
//! most three slices summed in tight loops. A field whose box holds no ink at all (the
//! occupancy map says so) reads no cells. On the drop model's 1 cm raster the default field
//! covers 480 cells in about 30 rows, and the read costs about 13 500 instructions over
//! marked floor (`trail_drops` bench), most of them per row rather than per cell.

use super::error::{TrailError, check_inside_body, check_range, wide};
use super::pose::{Frame, RobotPose};
use super::raster::{DARKNESS_SCALE, TrailRaster};
use super::scan::Shape;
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

/// The sensor field's parameters: a world file's `[trail.sensor_field]` table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SensorFieldParams {
    /// `[length along x, width along y]`, metres ([`DEFAULT_FIELD_SIZE_M`]); each at
    /// least two raster cells, and the field on the body.
    pub size_m: [f32; 2],
    /// Centre in the robot frame `[x, y]`, metres ([`DEFAULT_FIELD_CENTER_M`]).
    pub center_m: [f32; 2],
}

impl Default for SensorFieldParams {
    fn default() -> Self {
        SensorFieldParams {
            size_m: DEFAULT_FIELD_SIZE_M,
            center_m: DEFAULT_FIELD_CENTER_M,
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
        Ok(())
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

/// One robot's sensor field.
#[derive(Debug, Clone)]
pub struct SensorField {
    center: [f32; 2],
    half: [f32; 2],
    /// Markings per unit of stored density sum: cell area / (scale · drop mass).
    per_stored: f64,
}

impl SensorField {
    /// A field as `params` say, counting markings in units of `drop_mass` (darkness ×
    /// m², > 0) on a raster of cells `cell_size_m` wide.
    pub fn new(params: &SensorFieldParams, drop_mass: f64, cell_size_m: f32) -> Self {
        let cell = f64::from(cell_size_m);
        SensorField {
            center: params.center_m,
            half: params.size_m.map(|s| s / 2.0),
            per_stored: cell * cell / (f64::from(DARKNESS_SCALE) * drop_mass.max(1e-12)),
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
        let k = self.per_stored * f64::from(raster.gain());
        sums.map(|s| s as f64 * k)
    }

    /// Sums of stored values per partition.
    fn stored_sums(&self, raster: &TrailRaster, frame: Frame) -> [u64; 4] {
        let c = frame.to_world(self.center);
        let [a, b] = self.half;
        let shape = Shape::rect(c, frame.u, frame.v, a, b);
        let mut sums = [0u64; 4];
        if !raster.may_hold_ink(&shape) {
            return sums;
        }
        let g = *raster.grid();
        let classes = Classes::new(c, frame, self.half, g.x0, g.cell);
        let cells = raster.cells();
        // Every row is read: a span of white cells adds 0, and on floor with drops the
        // occupancy test per row costs more than the few cells it would skip.
        shape.for_each_span(&g, |r, c0, c1| {
            let row = classes.row(g.row_centre(r));
            let start = [row.negative(0, c0), row.negative(1, c0)];
            let k = [
                row.first_change(0, c0, c1, start[0]),
                row.first_change(1, c0, c1, start[1]),
            ];
            let (s1, s2) = (k[0].min(k[1]), k[0].max(k[1]));
            let span = &cells[r * g.cols + c0..=r * g.cols + c1];
            for (lo, hi) in [(c0, s1), (s1, s2), (s2, c1 + 1)] {
                if lo < hi {
                    // Each sign has flipped from its start once its first change is passed.
                    let part =
                        RowClasses::class_of(start[0] ^ (k[0] <= lo), start[1] ^ (k[1] <= lo));
                    sums[part.index()] += u64::from(sum_cells(&span[lo - c0..hi - c0]));
                }
            }
        });
        sums
    }
}

/// The sum of a row slice's stored values. A field's slices are short (a few to a few
/// dozen cells), where a plain iterator sum runs its scalar tail for most of them; eight
/// lanes, then four, then single cells keep most of the work in vector adds. A row of a
/// field under 10 m holds under 2^16 cells, so `u32` cannot overflow.
#[inline(always)]
fn sum_cells(slice: &[u16]) -> u32 {
    let mut eights = slice.chunks_exact(8);
    let mut lanes = [0u32; 8];
    for chunk in &mut eights {
        for (lane, &v) in lanes.iter_mut().zip(chunk) {
            *lane += u32::from(v);
        }
    }
    let mut fours = eights.remainder().chunks_exact(4);
    for chunk in &mut fours {
        for (lane, &v) in lanes.iter_mut().zip(chunk) {
            *lane += u32::from(v);
        }
    }
    let tail: u32 = fours.remainder().iter().map(|&v| u32::from(v)).sum();
    lanes.iter().sum::<u32>() + tail
}

/// Which partition a cell centre lies in, as linear functions along a row.
#[derive(Debug, Clone, Copy)]
struct Classes {
    centre: [f32; 2],
    /// `u / a` and `v / b`: the robot axes scaled to the field's half sizes.
    su: [f32; 2],
    sv: [f32; 2],
    /// World `x` of column 0's centre.
    x_first: f32,
    /// The diagonal functions' change from one column to the next, and its inverse
    /// ([`RowClasses`]), the same on every row.
    slope: [f32; 2],
    inv_slope: [f32; 2],
}

/// [`Classes`] along one row: the two diagonal functions `g(c) = base + slope · c` of
/// the column index `c`.
#[derive(Debug, Clone, Copy)]
struct RowClasses {
    base: [f32; 2],
    slope: [f32; 2],
    /// `1 / slope`, or a huge value for a slope of 0 (a diagonal along the row, which
    /// [`Self::first_change`] never needs to cross).
    inv_slope: [f32; 2],
}

impl Classes {
    fn new(centre: [f32; 2], frame: Frame, half: [f32; 2], x0: f32, cell: f32) -> Self {
        let [a, b] = half;
        let (su, sv) = (
            [frame.u[0] / a, frame.u[1] / a],
            [frame.v[0] / b, frame.v[1] / b],
        );
        let (ds, dt) = (cell * su[0], cell * sv[0]);
        let slope = [ds - dt, ds + dt];
        Classes {
            centre,
            su,
            sv,
            x_first: x0 + 0.5 * cell,
            slope,
            inv_slope: slope.map(|k| if k == 0.0 { f32::MAX } else { 1.0 / k }),
        }
    }

    /// With `s`, `t` the cell centre's forward and left coordinates scaled to the half
    /// sizes, `g0 = s − t` and `g1 = s + t`: front where both are ≥ 0, rear where both are
    /// negative, left where only `g0` is, right where only `g1` is.
    fn row(&self, y: f32) -> RowClasses {
        let dx = self.x_first - self.centre[0];
        let dy = y - self.centre[1];
        let s0 = dx * self.su[0] + dy * self.su[1];
        let t0 = dx * self.sv[0] + dy * self.sv[1];
        RowClasses {
            base: [s0 - t0, s0 + t0],
            slope: self.slope,
            inv_slope: self.inv_slope,
        }
    }
}

impl RowClasses {
    #[inline(always)]
    fn negative(&self, which: usize, c: usize) -> bool {
        // A raster has fewer than 2^28 columns, so `u32` holds `c` exactly, and its
        // conversion gives the same `f32` as the `usize` one in one instruction.
        self.base[which] + self.slope[which] * (c as u32 as f32) < 0.0
    }

    /// The partition of column `c`'s centre.
    #[cfg(test)]
    fn class(&self, c: usize) -> Partition {
        Self::class_of(self.negative(0, c), self.negative(1, c))
    }

    /// The partition of a cell centre whose diagonal functions have these signs.
    #[inline]
    fn class_of(negative0: bool, negative1: bool) -> Partition {
        match (negative0, negative1) {
            (false, false) => Partition::Front,
            (true, true) => Partition::Rear,
            (true, false) => Partition::Left,
            (false, true) => Partition::Right,
        }
    }

    /// The first column in `c0..=c1` where diagonal `which`'s sign differs from `start`,
    /// its sign at `c0`, or `c1 + 1`. The sign is monotone along the row (a linear function
    /// evaluated with monotone rounding), so when the ends agree nothing between them
    /// differs, and otherwise the crossing worked out in closed form is off by rounding
    /// only, and a step or two of the exact test settles it.
    #[inline]
    fn first_change(&self, which: usize, c0: usize, c1: usize, start: bool) -> usize {
        if self.negative(which, c1) == start {
            // Also the case of a crossing left of the span, where the walk below would
            // step through every column.
            return c1 + 1;
        }
        let (lo, hi) = (c0 + 1, c1 + 1);
        // The guess only shortens the walk below, which settles the same column from any
        // start; the saturating cast turns NaN into 0 and clips huge values.
        let x = -self.base[which] * self.inv_slope[which];
        // The first column past the crossing `x`, floor(x) + 1, is where the sign has
        // changed unless rounding says otherwise. A raster has fewer than 2^28 columns:
        // `i32` holds every column, and converting to it is one instruction where `usize`
        // takes several.
        let guess = (x as i32).saturating_add(1).clamp(lo as i32, hi as i32) as usize;
        let mut k = guess;
        while k > lo && self.negative(which, k - 1) != start {
            k -= 1;
        }
        while k < hi && self.negative(which, k) == start {
            k += 1;
        }
        k
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trail::dropper::{DropParams, drop_disc};
    use crate::trail::raster::Bounds;

    const CELL: f32 = 0.005;

    fn raster() -> TrailRaster {
        TrailRaster::new(Bounds::new([0.0, 0.0], [3.0, 3.0]), CELL).unwrap()
    }

    fn field() -> SensorField {
        SensorField::new(
            &SensorFieldParams::default(),
            DropParams::default().drop_mass(),
            CELL,
        )
    }

    /// A drop of the default size and amount with its centre at `local` in the frame of
    /// `pose`.
    fn drop(r: &mut TrailRaster, pose: RobotPose, local: [f32; 2]) {
        let amount_q16 = (DropParams::default().amount * 65_536.0).round() as u32;
        drop_disc(r, pose.to_world(local), DEFAULT_DIAMETER / 2.0, amount_q16);
    }

    const DEFAULT_DIAMETER: f32 = crate::trail::dropper::DEFAULT_DIAMETER_M;

    /// The per-cell reference: every cell centre tested on its own.
    fn reference(f: &SensorField, r: &TrailRaster, pose: RobotPose) -> [u64; 4] {
        let frame = pose.frame();
        let c = frame.to_world(f.center);
        let g = *r.grid();
        let classes = Classes::new(c, frame, f.half, g.x0, g.cell);
        let shape = Shape::rect(c, frame.u, frame.v, f.half[0], f.half[1]);
        let mut sums = [0u64; 4];
        shape.for_each_span(&g, |row, c0, c1| {
            let rc = classes.row(g.row_centre(row));
            for col in c0..=c1 {
                let v = (r.cell(row, col) * DARKNESS_SCALE).round() as u64;
                sums[rc.class(col).index()] += v;
            }
        });
        sums
    }

    fn rounded(m: [f64; 4]) -> [i64; 4] {
        m.map(|x| x.round() as i64)
    }

    #[test]
    fn hand_placed_drops_count_in_their_partitions() {
        let f = field();
        for heading in [0.0f32, 0.4, 1.2, 2.0, 3.0, -0.7, -2.5] {
            let pose = RobotPose::new(1.5, 1.5, heading);
            let mut r = raster();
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
        let f = field();
        let mut r = raster();
        let pose = RobotPose::new(1.5, 1.5, 0.0);
        drop(&mut r, pose, [0.10, 0.0]); // ahead of the body at heading 0
        let turned = |h: f32| rounded(f.read(&r, RobotPose::new(1.5, 1.5, h)));
        assert_eq!(turned(0.0), [1, 0, 0, 0]);
        assert_eq!(turned(std::f32::consts::PI), [0, 1, 0, 0]);
        // Turned left by 90°, the drop (east of the centre) is on the robot's right — but
        // 0.10 m to the side is outside the 0.16 m wide field.
        assert_eq!(turned(std::f32::consts::FRAC_PI_2), [0, 0, 0, 0]);
        let mut r2 = raster();
        drop(&mut r2, pose, [0.045, 0.0]);
        let at = |h: f32| rounded(f.read(&r2, RobotPose::new(1.5, 1.5, h)));
        assert_eq!(at(std::f32::consts::FRAC_PI_2), [0, 0, 0, 1]);
        assert_eq!(at(-std::f32::consts::FRAC_PI_2), [0, 0, 1, 0]);
    }

    #[test]
    fn drops_outside_the_field_are_not_sensed() {
        let f = field();
        let mut r = raster();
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
    fn the_span_scan_equals_the_per_cell_reference() {
        let f = field();
        let mut r = raster();
        // A floor of many overlapping drops, so every partition boundary has ink on it.
        let base = RobotPose::new(1.5, 1.5, 0.0);
        for i in 0..19 {
            for j in 0..11 {
                let jitter = 0.003 * ((i * 7 + j * 3) % 5) as f32;
                drop(
                    &mut r,
                    base,
                    [-0.18 + 0.02 * i as f32 + jitter, -0.10 + 0.02 * j as f32],
                );
            }
        }
        for k in 0..64 {
            let pose = RobotPose::new(1.5 + 0.003 * k as f32, 1.5, k as f32 * 0.098);
            let sums = f.stored_sums(&r, pose.frame());
            assert_eq!(sums, reference(&f, &r, pose), "pose {k}");
            assert!(sums.iter().all(|&s| s > 0));
        }
    }

    #[test]
    fn equal_partitions_on_uniform_floor() {
        let f = field();
        let mut r = raster();
        r.fill(1.0);
        let m = f.read(&r, RobotPose::new(1.5, 1.5, 0.0));
        // Four triangles of equal area: 0.012 m² each of full density, over 7.07 cm² a drop.
        let each = 0.30 * 0.16 / 4.0 / DropParams::default().drop_mass();
        for x in m {
            assert!((x - each).abs() < 0.03 * each, "{m:?} vs {each}");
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
        let e = p.validate(CELL).unwrap_err();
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
