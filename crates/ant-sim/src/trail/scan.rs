//! Which raster cells a shape covers. Every trail operation reduces to "the cells whose
//! centre lies inside a convex polygon": the pen's swept stroke, a proximeter's footprint
//! swept between two samples, a cleaning area swept between two steps, an erased sheet.
//! A cell belongs to a shape when its **centre** does, so two shapes share a cell exactly
//! when they share a cell-centre point; that keeps the geometry of pen line, sensors and
//! cleaning areas exact at the lattice points whatever the cell size.
//!
//! The shapes are rectangles and rectangles swept along a segment (`R ⊕ [0, s]`, the
//! exact region a rectangle covers while it translates by `s`). Both are zonotopes, so each
//! is exactly the intersection of two or three slabs `lo <= n·p <= hi` (normals: the
//! rectangle's two axes and, when swept, the normal of `s`). Scanned row by row, each slab
//! bounds `x` by two linear functions of the row's `y`: a row costs a few multiply-adds
//! and yields one contiguous slice of cells, with no per-cell inside test, no vertex
//! sorting and no allocation. Everything that depends only on the orientation (normals,
//! their reciprocals, slopes, extents) is computed once per robot and step
//! ([`SweepAxes`]) and shared by all its footprints, which then cost three dot products
//! each.

/// A point or vector in world coordinates, metres.
pub(crate) type P2 = [f32; 2];

/// The raster's geometry: origin (lower-left corner of cell (0, 0)), cell size and shape.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Grid {
    pub x0: f32,
    pub y0: f32,
    pub cell: f32,
    pub inv_cell: f32,
    pub cols: usize,
    pub rows: usize,
}

impl Grid {
    /// The cell index range `[lo, hi]` (inclusive) whose centres `c(i) = (i + 1/2) · cell`
    /// lie in `[a, b]` (coordinates relative to the origin), clipped to `0..n`;
    /// `None` when empty.
    #[inline]
    fn centres_within(&self, a: f32, b: f32, n: usize) -> Option<(usize, usize)> {
        let lo = ceil_i(a * self.inv_cell - 0.5).max(0);
        let hi = floor_i(b * self.inv_cell - 0.5).min(n as i64 - 1);
        (lo <= hi).then_some((lo as usize, hi as usize))
    }

    /// The rows whose cell centres lie in `[y_lo, y_hi]` (world).
    #[inline]
    pub fn row_range(&self, y_lo: f32, y_hi: f32) -> Option<(usize, usize)> {
        self.centres_within(y_lo - self.y0, y_hi - self.y0, self.rows)
    }

    /// The columns whose cell centres lie in `[x_lo, x_hi]` (world).
    #[inline]
    pub fn col_range(&self, x_lo: f32, x_hi: f32) -> Option<(usize, usize)> {
        self.centres_within(x_lo - self.x0, x_hi - self.x0, self.cols)
    }

    /// World `y` of the centre of row `r`.
    #[inline]
    pub fn row_centre(&self, r: usize) -> f32 {
        self.y0 + (r as f32 + 0.5) * self.cell
    }

    /// World `x` of the centre of column `c`.
    #[inline]
    pub fn col_centre(&self, c: usize) -> f32 {
        self.x0 + (c as f32 + 0.5) * self.cell
    }
}

/// `floor(x)` as an integer without calling libm (baseline x86-64 has no rounding
/// instruction, and `f32::floor` there is a function call that dominated the scan).
/// `as i32` saturates (at ±2^31, beyond any raster's 2^28 cells) and maps NaN to 0, so
/// far-off shapes clip instead of wrapping, and the ±1 in `i64` cannot overflow.
#[inline(always)]
pub(crate) fn floor_i(x: f32) -> i64 {
    let t = x as i32;
    i64::from(t) - i64::from((t as f32) > x)
}

/// `ceil(x)` as an integer, like [`floor_i`].
#[inline(always)]
pub(crate) fn ceil_i(x: f32) -> i64 {
    let t = x as i32;
    i64::from(t) + i64::from((t as f32) < x)
}

/// `a.min(b)` without the NaN handling of `f32::min` (operands here are finite, and a
/// NaN pose never gets this far).
#[inline(always)]
fn fmin(a: f32, b: f32) -> f32 {
    if a < b { a } else { b }
}

/// `a.max(b)`, like [`fmin`].
#[inline(always)]
fn fmax(a: f32, b: f32) -> f32 {
    if a > b { a } else { b }
}

/// One slab direction of [`SweepAxes`].
#[derive(Debug, Clone, Copy)]
struct Axis {
    n: P2,
    /// Half extent of the rectangle along `n`.
    ext: f32,
    /// `1 / n.x`, or 0 for a horizontal slab (which bounds rows, not columns).
    inv: f32,
}

/// The orientation-dependent part of rectangles swept by one robot in one step: the
/// rectangle's axes `u`, `v`, its half sizes, and the normal of the step's shift.
#[derive(Debug, Clone, Copy)]
pub(crate) struct SweepAxes {
    axes: [Axis; 3],
    /// Half extent of the rectangle along world `y`.
    ey: f32,
}

impl SweepAxes {
    /// Axes for rectangles with unit axes `u`, `v` (`v` is `u` turned left) and half sizes
    /// `a`, `b`, moving by about `s_ref` this step. Shapes built from it are exact for
    /// shifts parallel to `s_ref` and a tight superset otherwise (by at most half the
    /// shift's component across `s_ref`: a fraction of a millimetre for the footprints of
    /// one robot, whose shifts differ only by the step's small rotation).
    #[inline]
    pub fn new(u: P2, v: P2, a: f32, b: f32, s_ref: P2) -> Self {
        let len = (s_ref[0] * s_ref[0] + s_ref[1] * s_ref[1]).sqrt();
        // Without motion the third slab repeats the first; any unit normal will do.
        let n = if len > 1e-9 {
            [-s_ref[1] / len, s_ref[0] / len]
        } else {
            u
        };
        let axis = |n: P2| {
            let ext = a * (n[0] * u[0] + n[1] * u[1]).abs() + b * (n[0] * v[0] + n[1] * v[1]).abs();
            let inv = if n[0].abs() < 1e-6 { 0.0 } else { 1.0 / n[0] };
            Axis { n, ext, inv }
        };
        SweepAxes {
            axes: [axis(u), axis(v), axis(n)],
            ey: a * u[1].abs() + b * v[1].abs(),
        }
    }

    /// The rectangle centred at `c` swept from `c` to `c + s`.
    #[inline]
    pub fn shape(&self, c: P2, s: P2) -> Shape {
        let mut shape = Shape {
            cols: [ColumnSlab::NONE; 3],
            x_lo: 0.0,
            x_hi: 0.0,
            y_lo: c[1] - self.ey + fmin(s[1], 0.0),
            y_hi: c[1] + self.ey + fmax(s[1], 0.0),
            slabs: [([0.0; 2], 0.0, 0.0); 3],
        };
        for (k, ax) in self.axes.iter().enumerate() {
            let (d, ds) = (
                ax.n[0] * c[0] + ax.n[1] * c[1],
                ax.n[0] * s[0] + ax.n[1] * s[1],
            );
            let (lo, hi) = (d - ax.ext + fmin(ds, 0.0), d + ax.ext + fmax(ds, 0.0));
            shape.slabs[k] = (ax.n, lo, hi);
            if k < 2 {
                // The `u` and `v` slabs bound the shape by a rectangle (`p = (u·p) u +
                // (v·p) v`): its extent along world `x` bounds every row's cells.
                let (x0, x1) = (lo * ax.n[0], hi * ax.n[0]);
                shape.x_lo += fmin(x0, x1);
                shape.x_hi += fmax(x0, x1);
            }
            if ax.inv == 0.0 {
                // Horizontal slab: bounds the rows (n.y is ±1).
                let (y0, y1) = (lo * ax.n[1], hi * ax.n[1]);
                shape.y_lo = fmax(shape.y_lo, fmin(y0, y1));
                shape.y_hi = fmin(shape.y_hi, fmax(y0, y1));
            } else {
                let (x0, x1) = (lo * ax.inv, hi * ax.inv);
                shape.cols[k] = ColumnSlab {
                    lo0: fmin(x0, x1),
                    hi0: fmax(x0, x1),
                    slope: -ax.n[1] * ax.inv,
                };
            }
        }
        shape
    }
}

/// One slab of a [`Shape`] as bounds on `x` along a row: `x_lo = lo0 + slope·y`,
/// `x_hi = hi0 + slope·y`.
#[derive(Debug, Clone, Copy)]
struct ColumnSlab {
    lo0: f32,
    hi0: f32,
    slope: f32,
}

impl ColumnSlab {
    /// A slab that bounds nothing.
    const NONE: ColumnSlab = ColumnSlab {
        lo0: f32::MIN,
        hi0: f32::MAX,
        slope: 0.0,
    };
}

/// A convex shape as an intersection of three slabs; see the module docs.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Shape {
    /// The slabs as bounds on `x` per row ([`ColumnSlab::NONE`] for horizontal ones).
    cols: [ColumnSlab; 3],
    /// `x` range of the rectangle the `u` and `v` slabs bound (the third slab may cut
    /// the shape short of it).
    x_lo: f32,
    x_hi: f32,
    /// `y` range: the bounding box, narrowed by horizontal slabs.
    y_lo: f32,
    y_hi: f32,
    /// The slabs as normals and intervals, for [`Shape::contains`].
    slabs: [(P2, f32, f32); 3],
}

impl Shape {
    /// The rectangle with centre `c`, unit axes `u` (half-length `a`) and `v` (half-width
    /// `b`), moved along the segment from `c` to `c + s`: the rectangle itself when `s` is
    /// zero, otherwise exactly the hexagon `R ⊕ [0, s]`.
    #[inline]
    pub fn swept_rect(c: P2, u: P2, v: P2, a: f32, b: f32, s: P2) -> Shape {
        SweepAxes::new(u, v, a, b, s).shape(c, s)
    }

    /// The rectangle with centre `c`, axes `u`, `v` and half sizes `a`, `b`.
    #[inline]
    pub fn rect(c: P2, u: P2, v: P2, a: f32, b: f32) -> Shape {
        Shape::swept_rect(c, u, v, a, b, [0.0, 0.0])
    }

    /// The box `[x_lo, y_lo, x_hi, y_hi]` (world) of the rectangle with centre `c`, axes
    /// `u`, `v` and half sizes `a`, `b`: [`Self::rect`]'s bounding box without building
    /// its slabs, for a caller that needs only the box.
    #[inline]
    pub fn rect_bounding_box(c: P2, u: P2, v: P2, a: f32, b: f32) -> [f32; 4] {
        let ex = a * u[0].abs() + b * v[0].abs();
        let ey = a * u[1].abs() + b * v[1].abs();
        [c[0] - ex, c[1] - ey, c[0] + ex, c[1] + ey]
    }

    /// A box `[x_lo, y_lo, x_hi, y_hi]` (world) holding the whole shape.
    #[inline]
    pub fn bounding_box(&self) -> [f32; 4] {
        [self.x_lo, self.y_lo, self.x_hi, self.y_hi]
    }

    /// Whether world point `p` lies in the shape (boundary included).
    #[inline]
    pub fn contains(&self, p: P2) -> bool {
        self.slabs.iter().all(|&(n, lo, hi)| {
            let d = n[0] * p[0] + n[1] * p[1];
            lo <= d && d <= hi
        })
    }

    /// Calls `f(row, col_lo, col_hi)` (inclusive, clipped to the grid) for every row with
    /// at least one cell centre inside the shape, bottom row first.
    #[inline]
    pub fn for_each_span(&self, g: &Grid, mut f: impl FnMut(usize, usize, usize)) {
        self.for_each_span_while(g, |r, c0, c1| {
            f(r, c0, c1);
            true
        });
    }

    /// [`Self::for_each_span`] that stops after the first call of `f` returning `false`.
    #[inline]
    pub fn for_each_span_while(&self, g: &Grid, mut f: impl FnMut(usize, usize, usize) -> bool) {
        let Some((r0, r1)) = g.row_range(self.y_lo, self.y_hi) else {
            return;
        };
        // The slabs in cell units: column j's centre is at X = j and row r's at Y = r, so
        // a row's bounds are `A + slope·r` with no conversion per row.
        let y_mid = g.y0 + 0.5 * g.cell;
        let to_cells = |x: f32, slope: f32| (x + slope * y_mid - g.x0) * g.inv_cell - 0.5;
        let slabs = self
            .cols
            .map(|c| (to_cells(c.lo0, c.slope), to_cells(c.hi0, c.slope), c.slope));
        let [(a0, b0, k0), (a1, b1, k1), (a2, b2, k2)] = slabs;
        let last = (g.cols - 1) as f32;
        for r in r0..=r1 {
            let y = r as f32;
            let lo = fmax(fmax(fmax(a0 + k0 * y, a1 + k1 * y), a2 + k2 * y), 0.0);
            let hi = fmin(fmin(fmin(b0 + k0 * y, b1 + k1 * y), b2 + k2 * y), last);
            if lo <= hi {
                let (c0, c1) = (ceil_i(lo), floor_i(hi));
                if c0 <= c1 && !f(r, c0 as usize, c1 as usize) {
                    return;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(cols: usize, rows: usize) -> Grid {
        Grid {
            x0: 0.0,
            y0: 0.0,
            cell: 1.0,
            inv_cell: 1.0,
            cols,
            rows,
        }
    }

    /// Cells covered by a polygon according to the scan.
    fn scanned(p: &Shape, g: &Grid) -> Vec<(usize, usize)> {
        let mut out = Vec::new();
        p.for_each_span(g, |r, c0, c1| out.extend((c0..=c1).map(|c| (r, c))));
        out
    }

    /// Cells whose centre lies in the rectangle (centre `c`, axes `u`, `v`, half sizes
    /// `a`, `b`) swept by `s`, by brute force: one of 2 001 positions along the sweep
    /// holds the centre (with a tolerance of a thousandth of a cell).
    fn brute(c: P2, u: P2, v: P2, a: f32, b: f32, s: P2, g: &Grid) -> Vec<(usize, usize)> {
        let mut out = Vec::new();
        for r in 0..g.rows {
            for col in 0..g.cols {
                let (x, y) = (g.col_centre(col), g.row_centre(r));
                let inside = (0..=2000).any(|i| {
                    let t = i as f32 / 2000.0;
                    let (dx, dy) = (x - c[0] - t * s[0], y - c[1] - t * s[1]);
                    (dx * u[0] + dy * u[1]).abs() <= a + 1e-3
                        && (dx * v[0] + dy * v[1]).abs() <= b + 1e-3
                });
                if inside {
                    out.push((r, col));
                }
            }
        }
        out
    }

    #[test]
    fn axis_aligned_rect_covers_the_centres_inside() {
        let g = grid(10, 10);
        let (u, v) = ([1.0, 0.0], [0.0, 1.0]);
        let p = Shape::rect([5.0, 5.0], u, v, 2.0, 1.0);
        let cells = scanned(&p, &g);
        // Centres x in {3.5, 4.5, 5.5, 6.5}, y in {4.5, 5.5}.
        assert_eq!(cells.len(), 8);
        assert!(cells.contains(&(4, 3)) && cells.contains(&(5, 6)));
        assert_eq!(cells, brute([5.0, 5.0], u, v, 2.0, 1.0, [0.0, 0.0], &g));
    }

    #[test]
    fn a_rectangles_box_is_its_shapes_box() {
        for th in [0.0f32, 0.3, 1.1, std::f32::consts::FRAC_PI_2, 2.5, -0.8] {
            let (u, v) = ([th.cos(), th.sin()], [-th.sin(), th.cos()]);
            let c = [12.3, 4.5];
            let quick = Shape::rect_bounding_box(c, u, v, 0.15, 0.08);
            let full = Shape::rect(c, u, v, 0.15, 0.08).bounding_box();
            for (q, f) in quick.iter().zip(full) {
                assert!((q - f).abs() < 1e-5, "{th}: {quick:?} vs {full:?}");
            }
        }
    }

    #[test]
    fn swept_rect_is_the_swept_region_at_any_angle_and_shift() {
        let g = grid(40, 40);
        let shifts = [
            [6.0, 0.0],
            [0.0, -5.0],
            [4.0, 3.0],
            [-3.0, 7.0],
            [-5.0, -2.0],
            [0.0, 0.0],
            [0.3, -0.2],
        ];
        for (k, s) in shifts.into_iter().enumerate() {
            for th in [0.0f32, 0.3 + k as f32, std::f32::consts::FRAC_PI_2] {
                let (u, v) = ([th.cos(), th.sin()], [-th.sin(), th.cos()]);
                let c = [20.23, 19.87];
                let p = Shape::swept_rect(c, u, v, 3.0, 1.5, s);
                let cells = scanned(&p, &g);
                assert_eq!(
                    cells,
                    brute(c, u, v, 3.0, 1.5, s, &g),
                    "shift {s:?} angle {th}"
                );
                assert!(
                    cells
                        .iter()
                        .all(|&(r, col)| p.contains([g.col_centre(col), g.row_centre(r)]))
                );
            }
        }
    }

    #[test]
    fn integer_floor_and_ceil_agree_with_std() {
        for x in [
            -2.5f32,
            -2.0,
            -0.3,
            0.0,
            0.3,
            1.0,
            1.7,
            1e6 + 0.5,
            -1e6 - 0.5,
        ] {
            assert_eq!(floor_i(x), x.floor() as i64, "{x}");
            assert_eq!(ceil_i(x), x.ceil() as i64, "{x}");
        }
        assert_eq!(floor_i(f32::NAN), 0);
        assert!(ceil_i(1e30) > 1 << 30 && floor_i(-1e30) < -(1 << 30));
    }

    #[test]
    fn off_grid_shapes_clip_without_panicking() {
        let g = grid(10, 10);
        let p = Shape::rect([-1.0, 5.0], [1.0, 0.0], [0.0, 1.0], 2.0, 2.0);
        assert!(scanned(&p, &g).iter().all(|&(_, c)| c == 0));
        let far = Shape::rect([1e30, -1e30], [1.0, 0.0], [0.0, 1.0], 2.0, 2.0);
        assert!(scanned(&far, &g).is_empty());
        let nan = Shape::rect([f32::NAN, 5.0], [1.0, 0.0], [0.0, 1.0], 2.0, 2.0);
        assert!(scanned(&nan, &g).len() <= 100);
    }
}
