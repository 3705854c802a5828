//! The terrain's ink: a fine square raster of darkness over the world's bounding box,
//! shared by all robots of a trial.
//!
//! **Cell size** (default [`DEFAULT_CELL_SIZE_M`] = 5 mm): the pen's thick tip lays a line
//! of a few millimetres (default 8 mm, [`PenParams::width_m`](super::PenParams)), each
//! proximeter sees about 1 × 1 cm of floor (paper section IV: an array of four covers
//! about 4 × 1 cm). At 5 mm a line is one or two cells wide and a proximeter covers two
//! by two cells, which is the coarsest raster that still represents both; the 25 × 25 m
//! factory floor of section VIII is then 5 000 × 5 000 = 25 M cells.
//!
//! **Storage**: one `u16` per cell, row-major (row 0 at the bottom, `y` up; a row is
//! contiguous in `x`, so a shape is scanned as a few contiguous slices). Darkness `d` in
//! `[0, 1]` (0 white paper, 1 the darkest the ink gets) is stored as fixed point with
//! [`DARKNESS_SCALE`] = 32 767 per unit: 15 bits of resolution, enough for faint pens and
//! slow evaporation, and the 16th bit is headroom for evaporation (below). Two bytes per
//! cell make the factory floor 50 MB, under the 64 MiB budget per trial
//! ([`TrailRaster::memory_bytes_for`], tested).
//!
//! **Saturation**: deposits add up and clamp at darkness 1 — a cell can only get so dark.
//! Sensing compares darkness with a threshold below 1, so a saturated terrain reads as
//! trail everywhere, which is the paper's explanation of the growing cover times
//! (section VI-A) and of the random walk a saturated terrain degrades to (section VII).
//!
//! **Evaporation** (optional half-life `h`): decaying 25 M cells every step would cost
//! more than everything else, so decay is global and lazy. The raster keeps a gain
//! `g(t) = 2^-(t - t0)/h` in `(1/2, 1]`; the true darkness of a cell is
//! `stored · g / DARKNESS_SCALE`, deposits are divided by `g` before they are stored, and
//! once per half-life (`t - t0 = h`) every stored value is halved and `g` returns to 1.
//! That is one pass over the raster per half-life, at times fixed by `h` alone, so results
//! do not depend on which cells were read or recorded in between.
//!
//! **Occupancy**: beside the cells the raster keeps one bit per 2 × 2 cells saying
//! whether any of them holds ink (`occupancy`), exact at all times because every write
//! goes through one row-span writer. Sensing and cleaning skip what lies over white
//! blocks, which is most of a large terrain for a long time, without reading the cells.

use super::error::{TrailError, check_range, wide};
use super::occupancy::{BLOCK_CELLS, Occupancy};
use super::scan::{Grid, P2, Shape};
use super::written::Written;

/// Default cell size: 5 mm (see the module docs for the reason), the pen's.
pub const DEFAULT_CELL_SIZE_M: f32 = 0.005;

/// Default cell size under the drop model: 1 cm. The drops need no pen line one or two
/// cells wide: a 3 cm drop covers about 7 cells (7.07 cm² over 1 cm² a cell), and the
/// default sensor field's 480 pixels read one cell each, so a partition's count resolves
/// a seventh of a marking, against the steering rule's "about equal" of 2 markings. With
/// four times fewer cells than at 5 mm, and half the rows, the drops and cleaning touch
/// less of the raster, and the floor of the factory takes 12.5 MB. Measured on the arena
/// (2 × 2.5 m, seed 1, 40 trials of 8 000 s): first cover time 382 [357, 410] s, the
/// third 520 [464, 581] s, no stuck robot; at 5 mm, with a sensor field that counted
/// whole cells, 350 [328, 373] and 555 [499, 618] s.
pub const DEFAULT_DROP_CELL_SIZE_M: f32 = 0.01;

/// Stored value of darkness 1 (fixed point, 15 bits).
pub const DARKNESS_SCALE: f32 = 32_767.0;

/// The most cells a raster may have: 2^28, 512 MiB of `u16`. Beyond it the cell size is
/// surely a mistake (a 25 × 25 m floor at 1.5 mm).
pub const MAX_CELLS: u64 = 1 << 28;

/// Memory budget per trial the default cell size is chosen to meet on the factory floor:
/// 64 MiB (DESIGN section 3).
pub const MEMORY_BUDGET_BYTES: u64 = 64 << 20;

/// An axis-aligned world rectangle, metres: the extent of a raster.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    /// Lower-left corner `[x, y]`.
    pub min: [f32; 2],
    /// Upper-right corner `[x, y]`.
    pub max: [f32; 2],
}

impl Bounds {
    /// A rectangle from its corners.
    pub const fn new(min: [f32; 2], max: [f32; 2]) -> Self {
        Bounds { min, max }
    }
}

/// Checks an evaporation half-life: omitted, or at least a millisecond.
pub(crate) fn check_half_life(half_life_s: Option<f64>) -> Result<(), TrailError> {
    match half_life_s {
        Some(h) => check_range(
            "evaporation_half_life_s",
            h,
            1e-3,
            1e12,
            "seconds, or omit it",
        ),
        None => Ok(()),
    }
}

/// A rectangle in world coordinates, possibly rotated: an erased sheet of paper.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorldRect {
    /// Centre `[x, y]`, metres.
    pub center: [f32; 2],
    /// Full size `[along the rotated x axis, along the rotated y axis]`, metres.
    pub size: [f32; 2],
    /// Rotation counter-clockwise from world `+x`, radians (0 for axis-aligned).
    pub angle: f32,
}

impl WorldRect {
    /// An axis-aligned rectangle from its corners.
    pub fn from_corners(min: [f32; 2], max: [f32; 2]) -> Self {
        WorldRect {
            center: [(min[0] + max[0]) / 2.0, (min[1] + max[1]) / 2.0],
            size: [max[0] - min[0], max[1] - min[1]],
            angle: 0.0,
        }
    }

    fn shape(&self) -> Shape {
        let (s, c) = self.angle.sin_cos();
        Shape::rect(
            self.center,
            [c, s],
            [-s, c],
            self.size[0] / 2.0,
            self.size[1] / 2.0,
        )
    }
}

/// A coarser copy of the raster as bytes, for plots and Foxglove grids.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct DownsampledView {
    /// Cells along `x`.
    pub cols: usize,
    /// Cells along `y`.
    pub rows: usize,
    /// Edge of one view cell, metres.
    pub cell_size_m: f32,
    /// Lower-left corner of the view, world metres.
    pub origin: [f32; 2],
    /// Row-major, row 0 at the bottom: the darkest fine cell of each block, `0..=255`
    /// for darkness 0 to 1. Max rather than mean, so a thin trail stays visible.
    pub data: Vec<u8>,
}

/// Ink darkness on a fine square raster; see the module docs.
#[derive(Debug, Clone)]
pub struct TrailRaster {
    grid: Grid,
    cells: Vec<u16>,
    /// Which blocks of cells hold ink; kept by [`Self::write_span`], the one writer.
    occupancy: Occupancy,
    /// Where the cells were last written, for views kept up to date.
    written: Written,
    time_s: f64,
    half_life_s: Option<f64>,
    /// Start of the current half-life epoch (when every cell was last halved).
    epoch_s: f64,
    /// `g(t)`: true darkness = stored · gain / DARKNESS_SCALE.
    gain: f32,
    inv_gain: f32,
}

impl TrailRaster {
    /// A white raster covering `bounds` with square cells of `cell_size_m`, without
    /// evaporation. The grid is anchored at `bounds.min` and rounded up to whole cells.
    pub fn new(bounds: Bounds, cell_size_m: f32) -> Result<Self, TrailError> {
        let (cols, rows) = Self::shape(bounds, cell_size_m)?;
        Ok(TrailRaster {
            grid: Grid {
                x0: bounds.min[0],
                y0: bounds.min[1],
                cell: cell_size_m,
                inv_cell: 1.0 / cell_size_m,
                cols,
                rows,
            },
            cells: vec![0; cols * rows],
            occupancy: Occupancy::new(cols, rows),
            written: Written::new(cols, rows),
            time_s: 0.0,
            half_life_s: None,
            epoch_s: 0.0,
            gain: 1.0,
            inv_gain: 1.0,
        })
    }

    /// The same raster with trails evaporating at `half_life_s` (`None`: never).
    pub fn with_evaporation(mut self, half_life_s: Option<f64>) -> Result<Self, TrailError> {
        check_half_life(half_life_s)?;
        self.half_life_s = half_life_s;
        self.epoch_s = self.time_s;
        Ok(self)
    }

    /// The raster a trial with `params` needs over `bounds` (cell size and evaporation).
    pub fn from_params(bounds: Bounds, params: &super::TrailParams) -> Result<Self, TrailError> {
        TrailRaster::new(bounds, params.cell_size_m)?
            .with_evaporation(params.evaporation_half_life_s)
    }

    fn shape(bounds: Bounds, cell: f32) -> Result<(usize, usize), TrailError> {
        check_range("cell_size_m", wide(cell), 1e-4, 1.0, "metres")?;
        let extent = |axis: usize, name: &str| -> Result<u64, TrailError> {
            let (lo, hi) = (bounds.min[axis], bounds.max[axis]);
            if !(lo.is_finite() && hi.is_finite() && hi > lo) {
                return Err(TrailError::OutOfRange {
                    field: format!("bounds.{name}"),
                    value: format!("[{lo}, {hi}]"),
                    range: "finite [min, max] with min < max".into(),
                });
            }
            // Whole cells, not counting a sliver below a thousandth of a cell that only
            // `f32` rounding of the cell size creates (25 m / 5 mm is 5 000 cells).
            let n = f64::from(hi - lo) / wide(cell);
            Ok((n - 1e-3).ceil().max(1.0) as u64)
        };
        let (cols, rows) = (extent(0, "x")?, extent(1, "y")?);
        if cols.saturating_mul(rows) > MAX_CELLS {
            return Err(TrailError::RasterTooLarge {
                cols,
                rows,
                max: MAX_CELLS,
            });
        }
        Ok((cols as usize, rows as usize))
    }

    /// Bytes a raster over `bounds` at `cell_size_m` occupies (its cells; the struct
    /// itself is a few dozen bytes more).
    pub fn memory_bytes_for(bounds: Bounds, cell_size_m: f32) -> Result<u64, TrailError> {
        let (c, r) = Self::shape(bounds, cell_size_m)?;
        Ok((c * r * std::mem::size_of::<u16>()) as u64)
    }

    /// Bytes this raster's cells occupy.
    pub fn memory_bytes(&self) -> u64 {
        (self.cells.len() * std::mem::size_of::<u16>()) as u64
    }

    /// Cells along `x`.
    pub fn cols(&self) -> usize {
        self.grid.cols
    }

    /// Cells along `y`.
    pub fn rows(&self) -> usize {
        self.grid.rows
    }

    /// Edge of a cell, metres.
    pub fn cell_size(&self) -> f32 {
        self.grid.cell
    }

    /// World position of the lower-left corner of cell (row 0, column 0).
    pub fn origin(&self) -> [f32; 2] {
        [self.grid.x0, self.grid.y0]
    }

    /// The simulated time the raster is at, seconds.
    pub fn time(&self) -> f64 {
        self.time_s
    }

    /// Advances simulated time to `t_s` (call once per physics step before the robots'
    /// trail steps; only evaporation uses it). Time never goes back: an earlier `t_s` is
    /// ignored.
    pub fn set_time(&mut self, t_s: f64) {
        // Also refuses NaN.
        if t_s.partial_cmp(&self.time_s) != Some(std::cmp::Ordering::Greater) {
            return;
        }
        self.time_s = t_s;
        let Some(h) = self.half_life_s else {
            return;
        };
        let halvings = ((t_s - self.epoch_s) / h).floor();
        if halvings >= 1.0 {
            let k = halvings.min(16.0) as u32;
            // One vectorised pass per half-life (see the module docs).
            for v in &mut self.cells {
                *v = v.checked_shr(k).unwrap_or(0);
            }
            self.occupancy.rebuild(&self.cells, self.grid.cols);
            self.written.all();
            self.epoch_s += halvings * h;
        }
        self.gain = (-(t_s - self.epoch_s) / h).exp2() as f32;
        self.inv_gain = 1.0 / self.gain;
    }

    /// Darkness in `[0, 1]` of the cell containing world point `(x, y)`; 0 off the raster.
    pub fn intensity(&self, x: f32, y: f32) -> f32 {
        let cx = ((x - self.grid.x0) * self.grid.inv_cell).floor();
        let cy = ((y - self.grid.y0) * self.grid.inv_cell).floor();
        if !(cx >= 0.0 && cy >= 0.0 && cx < self.grid.cols as f32 && cy < self.grid.rows as f32) {
            return 0.0;
        }
        let i = cy as usize * self.grid.cols + cx as usize;
        self.cells.get(i).map_or(0.0, |&s| self.to_darkness(s))
    }

    /// Darkness of the cell at (`row`, `col`); 0 outside the raster.
    pub fn cell(&self, row: usize, col: usize) -> f32 {
        if row >= self.grid.rows || col >= self.grid.cols {
            return 0.0;
        }
        self.to_darkness(self.cells[row * self.grid.cols + col])
    }

    /// World centre of the cell at (`row`, `col`).
    pub fn cell_centre(&self, row: usize, col: usize) -> [f32; 2] {
        [self.grid.col_centre(col), self.grid.row_centre(row)]
    }

    /// Darkness a stored value stands for now.
    #[inline]
    pub(crate) fn to_darkness(&self, stored: u16) -> f32 {
        f32::from(stored) * self.gain * (1.0 / DARKNESS_SCALE)
    }

    /// The stored value darkness `d` would have now (rounded), and the stored value of
    /// darkness 1 (the saturation cap).
    #[inline]
    pub(crate) fn to_stored(&self, d: f32) -> (u16, u16) {
        let k = DARKNESS_SCALE * self.inv_gain;
        (
            (d * k).round().clamp(0.0, 65_535.0) as u16,
            k.min(65_535.0) as u16,
        )
    }

    /// The stored values, row-major (row `r`, column `c` at `r · cols + c`).
    #[inline]
    pub(crate) fn cells(&self) -> &[u16] {
        &self.cells
    }

    pub(crate) fn grid(&self) -> &Grid {
        &self.grid
    }

    /// The one writer of cells: sets each stored value `v` of cells `c0..=c1` (clipped
    /// by the caller) of row `r` to `f(col, v)` and keeps the occupancy map exact.
    #[inline]
    fn write_span(&mut self, r: usize, c0: usize, c1: usize, mut f: impl FnMut(usize, u16) -> u16) {
        const B: usize = BLOCK_CELLS;
        let (cols, rows) = (self.grid.cols, self.grid.rows);
        let row = &mut self.cells[r * cols..(r + 1) * cols];
        let mut cleared = false;
        self.written.span(r, c0, c1);
        for (k, v) in row[c0..=c1].iter_mut().enumerate() {
            let old = *v;
            *v = f(c0 + k, old);
            cleared |= old != 0 && *v == 0;
        }
        for b in c0 / B..=c1 / B {
            let part =
                &self.cells[r * cols..(r + 1) * cols][(b * B).max(c0)..=((b + 1) * B - 1).min(c1)];
            if part.iter().any(|&v| v != 0) {
                self.occupancy.set(r, b * B, true);
            } else if cleared {
                // This part is white now; the block is if its other cells are too.
                let (r0, x0) = (r / B * B, b * B);
                let (r1, x1) = ((r0 + B).min(rows), (x0 + B).min(cols));
                let cells = &self.cells;
                if (r0..r1).all(|q| cells[q * cols + x0..q * cols + x1].iter().all(|&v| v == 0)) {
                    self.occupancy.set(r, b * B, false);
                }
            }
        }
    }

    /// Sets every stored value `v` whose cell (`row`, `col`) has its centre in `shape`
    /// to `f(row, col, v)`.
    #[inline]
    pub(crate) fn update_in(&mut self, shape: &Shape, mut f: impl FnMut(usize, usize, u16) -> u16) {
        let g = self.grid;
        shape.for_each_span(&g, |r, c0, c1| {
            self.write_span(r, c0, c1, |c, v| f(r, c, v))
        });
    }

    /// [`Self::update_in`] for an `f` that keeps white cells white (`f(_, _, 0) == 0`:
    /// erasing, cleaning), which skips the shape when no ink lies under it.
    #[inline]
    pub(crate) fn reduce_in(&mut self, shape: &Shape, mut f: impl FnMut(usize, usize, u16) -> u16) {
        if !self.may_hold_ink(shape) {
            return;
        }
        let g = self.grid;
        shape.for_each_span(&g, |r, c0, c1| {
            // A white span stays white; skipping it also leaves its cache lines alone.
            if self.occupancy.any_in_span(r, c0, c1) {
                self.write_span(r, c0, c1, |c, v| f(r, c, v));
            }
        });
    }

    /// Sets every stored value `v` whose cell has its centre in the disc of `radius`
    /// about `centre` to `f(v)`: a drop of the trail-laying dropper.
    pub(crate) fn update_disc(&mut self, centre: P2, radius: f32, mut f: impl FnMut(u16) -> u16) {
        let g = self.grid;
        let Some((r0, r1)) = g.row_range(centre[1] - radius, centre[1] + radius) else {
            return;
        };
        for r in r0..=r1 {
            let dy = g.row_centre(r) - centre[1];
            let half = radius * radius - dy * dy;
            if half < 0.0 {
                continue;
            }
            let half = half.sqrt();
            if let Some((c0, c1)) = g.col_range(centre[0] - half, centre[0] + half) {
                self.write_span(r, c0, c1, |_, v| f(v));
            }
        }
    }

    /// Whether any cell near `shape` may hold ink: `false` means every cell whose centre
    /// lies in it is white.
    #[inline]
    pub(crate) fn may_hold_ink(&self, shape: &Shape) -> bool {
        let [x_lo, y_lo, x_hi, y_hi] = shape.bounding_box();
        self.may_hold_ink_in_box(x_lo, y_lo, x_hi, y_hi)
    }

    /// Whether any cell whose centre lies in the world box `[x_lo, x_hi] × [y_lo, y_hi]`
    /// may hold ink (`false`: all of them are white). The box is widened by half a
    /// cell, far more than the rounding of the shapes' own cell bounds (a few µm), so a
    /// shape inside the box never reaches a cell the test did not look at.
    #[inline]
    pub(crate) fn may_hold_ink_in_box(&self, x_lo: f32, y_lo: f32, x_hi: f32, y_hi: f32) -> bool {
        let g = &self.grid;
        // Centres of cell j lie at j + 1/2 in these units; -1 and +0 widen by 1/2.
        let to_x = |x: f32| (x - g.x0) * g.inv_cell;
        let to_y = |y: f32| (y - g.y0) * g.inv_cell;
        self.occupancy
            .any_in(to_x(x_lo) - 1.0, to_y(y_lo) - 1.0, to_x(x_hi), to_y(y_hi))
    }

    /// The darkest stored value among the cells whose centres lie in `shape`.
    #[cfg(test)]
    pub(crate) fn max_in(&self, shape: &Shape) -> u16 {
        self.max_in_until(shape, u16::MAX)
    }

    /// [`Self::max_in`], except that it may stop at the first row where the darkest value
    /// so far reaches `enough` (and then answers that value): a caller that only asks
    /// whether the darkest cell reaches `enough` reads no further rows.
    #[inline]
    pub(crate) fn max_in_until(&self, shape: &Shape, enough: u16) -> u16 {
        if !self.may_hold_ink(shape) {
            return 0;
        }
        let (cells, cols) = (&self.cells, self.grid.cols);
        let mut m = 0u16;
        shape.for_each_span_while(&self.grid, |r, c0, c1| {
            // Rows of white blocks are not read: reading the raster is what costs.
            if self.occupancy.any_in_span(r, c0, c1) {
                m = cells[r * cols + c0..=r * cols + c1]
                    .iter()
                    .copied()
                    .fold(m, u16::max);
            }
            m < enough
        });
        m
    }

    /// The smallest stored value whose darkness ([`Self::to_darkness`]) is at least `d`
    /// now, or `u16::MAX` when none is.
    pub(crate) fn stored_reaching(&self, d: f32) -> u16 {
        let guess = (d * DARKNESS_SCALE * self.inv_gain).clamp(0.0, 65_535.0) as u16;
        // The guess is within a unit or two of the answer; settle it with the exact test.
        let mut s = guess.saturating_sub(2);
        while s > 0 && self.to_darkness(s - 1) >= d {
            s -= 1;
        }
        while s < u16::MAX && self.to_darkness(s) < d {
            s += 1;
        }
        s
    }

    /// Clears every cell whose centre lies in `rect` (paper section VI-B-3: sheets of
    /// white paper laid over trails). Parts off the raster are ignored.
    pub fn erase_rect(&mut self, rect: &WorldRect) {
        self.reduce_in(&rect.shape(), |_, _, _| 0);
    }

    /// Adds darkness `amount` (clamped at 1) to every cell whose centre lies in `rect`:
    /// paints trails directly, to set up experiments (a pre-saturated terrain, a line at
    /// a known place).
    pub fn darken_rect(&mut self, rect: &WorldRect, amount: f32) {
        let (add, cap) = self.to_stored(amount.clamp(0.0, 1.0));
        self.update_in(&rect.shape(), |_, _, v| v.saturating_add(add).min(cap));
    }

    /// Sets every cell to darkness `d` (clamped to `[0, 1]`); `fill(1.0)` saturates the
    /// terrain, as the paper did to measure the random walk's cover time (section VII).
    pub fn fill(&mut self, d: f32) {
        let (s, _) = self.to_stored(d.clamp(0.0, 1.0));
        self.cells.fill(s);
        self.occupancy.rebuild(&self.cells, self.grid.cols);
        self.written.all();
    }

    /// Total ink on the terrain: the sum of darkness times cell area, m² of full black.
    pub fn total_ink(&self) -> f64 {
        let sum: u64 = self.cells.iter().map(|&v| u64::from(v)).sum();
        sum as f64 * f64::from(self.gain) / f64::from(DARKNESS_SCALE)
            * f64::from(self.grid.cell).powi(2)
    }

    /// Fraction of cells at darkness 1 (saturated).
    pub fn saturated_fraction(&self) -> f64 {
        let (_, cap) = self.to_stored(1.0);
        self.count_at_least(cap.max(1))
    }

    /// Fraction of cells at least as dark as `d`: with the proximeters' threshold, the
    /// part of the terrain that reads as trail.
    pub fn fraction_at_least(&self, d: f32) -> f64 {
        let (s, _) = self.to_stored(d.max(0.0));
        self.count_at_least(s.max(1))
    }

    fn count_at_least(&self, s: u16) -> f64 {
        let n = self.cells.iter().filter(|&&v| v >= s).count();
        n as f64 / self.cells.len() as f64
    }

    /// A copy coarsened by `factor` (≥ 1) in both directions, each view cell holding the
    /// darkest of its `factor × factor` block (edge blocks may be partial).
    /// [`Self::update_view`] gives the same, reading only what changed since last time.
    pub fn downsampled(&self, factor: usize) -> DownsampledView {
        let f = factor.max(1);
        DownsampledView {
            cols: self.grid.cols.div_ceil(f),
            rows: self.grid.rows.div_ceil(f),
            cell_size_m: self.grid.cell * f as f32,
            origin: self.origin(),
            data: self
                .block_max(f)
                .into_iter()
                .map(|s| self.darkness_byte(s))
                .collect(),
        }
    }

    /// The darkest stored value of each `f × f` block, row-major from the bottom.
    pub(crate) fn block_max(&self, f: usize) -> Vec<u16> {
        let (cols, rows) = (self.grid.cols.div_ceil(f), self.grid.rows.div_ceil(f));
        let mut max = vec![0u16; cols * rows];
        for (r, row) in self.cells.chunks_exact(self.grid.cols).enumerate() {
            let out = &mut max[(r / f) * cols..(r / f + 1) * cols];
            for (o, block) in out.iter_mut().zip(row.chunks(f)) {
                *o = block.iter().copied().fold(*o, u16::max);
            }
        }
        max
    }

    /// The darkest stored value of block (`br`, `bc`) of `f × f` cells.
    pub(crate) fn max_in_block(&self, br: usize, bc: usize, f: usize) -> u16 {
        let cols = self.grid.cols;
        let (c0, c1) = (bc * f, ((bc + 1) * f).min(cols));
        (br * f..((br + 1) * f).min(self.grid.rows))
            .map(|r| {
                self.cells[r * cols + c0..r * cols + c1]
                    .iter()
                    .copied()
                    .fold(0, u16::max)
            })
            .fold(0, u16::max)
    }

    /// A stored value as a view byte: darkness 0 to 1 as 0 to 255.
    pub(crate) fn darkness_byte(&self, s: u16) -> u8 {
        (self.to_darkness(s).min(1.0) * 255.0).round() as u8
    }

    /// The evaporation gain: true darkness = stored · gain / scale (1 without
    /// evaporation).
    pub(crate) fn gain(&self) -> f32 {
        self.gain
    }

    /// Where the cells were last written.
    pub(crate) fn written(&self) -> &Written {
        &self.written
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn raster(w: f32, h: f32, cell: f32) -> TrailRaster {
        TrailRaster::new(Bounds::new([0.0, 0.0], [w, h]), cell).unwrap()
    }

    #[test]
    fn factory_floor_fits_the_memory_budget() {
        let floor = Bounds::new([0.0, 0.0], [25.0, 25.0]);
        let bytes = TrailRaster::memory_bytes_for(floor, DEFAULT_CELL_SIZE_M).unwrap();
        assert_eq!(bytes, 5_000 * 5_000 * 2);
        assert!(bytes <= MEMORY_BUDGET_BYTES, "{bytes} > 64 MiB");
        // Allocating it for real gives the same figure (and a zeroed raster).
        let r = TrailRaster::new(floor, DEFAULT_CELL_SIZE_M).unwrap();
        assert_eq!((r.cols(), r.rows()), (5_000, 5_000));
        assert_eq!(r.memory_bytes(), bytes);
        assert_eq!(r.total_ink(), 0.0);
    }

    #[test]
    fn bad_extents_and_cell_sizes_are_errors() {
        let b = Bounds::new([0.0, 0.0], [25.0, 25.0]);
        let e = TrailRaster::new(b, 0.0).unwrap_err();
        assert_eq!(e.field(), Some("cell_size_m"));
        assert!(e.to_string().contains("[0.0001, 1]"), "{e}");
        let e = TrailRaster::new(Bounds::new([1.0, 0.0], [1.0, 2.0]), 0.005).unwrap_err();
        assert_eq!(e.field(), Some("bounds.x"));
        let e = TrailRaster::new(Bounds::new([0.0, 0.0], [1000.0, 1000.0]), 0.005).unwrap_err();
        assert!(matches!(e, TrailError::RasterTooLarge { .. }), "{e}");
        assert!(e.to_string().contains("raise cell_size_m"));
        let e = raster(1.0, 1.0, 0.01)
            .with_evaporation(Some(-1.0))
            .unwrap_err();
        assert_eq!(e.field(), Some("evaporation_half_life_s"));
    }

    #[test]
    fn intensity_reads_cells_and_is_zero_off_the_raster() {
        let mut r = raster(1.0, 1.0, 0.01);
        r.darken_rect(&WorldRect::from_corners([0.2, 0.3], [0.25, 0.35]), 0.5);
        assert!((r.intensity(0.22, 0.31) - 0.5).abs() < 1e-4);
        assert_eq!(r.intensity(0.26, 0.31), 0.0);
        for (x, y) in [(-0.1, 0.5), (0.5, 1.2), (f32::NAN, 0.5), (1e30, 1e30)] {
            assert_eq!(r.intensity(x, y), 0.0);
        }
    }

    #[test]
    fn darkness_adds_up_and_saturates_at_one() {
        let mut r = raster(1.0, 1.0, 0.01);
        let sheet = WorldRect::from_corners([0.0, 0.0], [0.5, 1.0]);
        r.darken_rect(&sheet, 0.4);
        r.darken_rect(&sheet, 0.4);
        assert!((r.intensity(0.1, 0.1) - 0.8).abs() < 1e-4);
        assert_eq!(r.saturated_fraction(), 0.0);
        for _ in 0..5 {
            r.darken_rect(&sheet, 0.4);
        }
        assert_eq!(r.intensity(0.1, 0.1), 1.0);
        assert!((r.saturated_fraction() - 0.5).abs() < 1e-9);
        assert!((r.fraction_at_least(0.25) - 0.5).abs() < 1e-9);
        assert!((r.total_ink() - 0.5).abs() < 1e-6);
    }

    #[test]
    fn erase_clears_exactly_the_rectangle() {
        for angle in [0.0f32, 0.6] {
            let mut r = raster(1.0, 1.0, 0.005);
            r.fill(1.0);
            // The paper's sheet: 15 x 20 cm (section VI-B-3).
            let sheet = WorldRect {
                center: [0.4, 0.5],
                size: [0.15, 0.2],
                angle,
            };
            r.erase_rect(&sheet);
            let (s, c) = angle.sin_cos();
            let mut cleared = 0;
            for row in 0..r.rows() {
                for col in 0..r.cols() {
                    let [x, y] = r.cell_centre(row, col);
                    let (dx, dy) = (x - 0.4, y - 0.5);
                    let (u, v) = (dx * c + dy * s, -dx * s + dy * c);
                    let inside = u.abs() <= 0.075 && v.abs() <= 0.1;
                    let near_edge = (u.abs() - 0.075).abs() < 1e-4 || (v.abs() - 0.1).abs() < 1e-4;
                    if !near_edge {
                        assert_eq!(
                            r.cell(row, col) == 0.0,
                            inside,
                            "cell {row},{col} angle {angle}"
                        );
                    }
                    cleared += usize::from(r.cell(row, col) == 0.0);
                }
            }
            // 0.03 m² of 25 mm² cells.
            assert!((cleared as f32 - 1200.0).abs() <= 40.0, "{cleared}");
        }
    }

    #[test]
    fn evaporation_halves_at_the_half_life() {
        let mut r = raster(1.0, 1.0, 0.01)
            .with_evaporation(Some(100.0))
            .unwrap();
        let spot = WorldRect::from_corners([0.0, 0.0], [0.1, 0.1]);
        r.darken_rect(&spot, 0.8);
        r.set_time(50.0);
        assert!((r.intensity(0.05, 0.05) - 0.8 / 2f32.sqrt()).abs() < 1e-3);
        r.set_time(100.0);
        assert!((r.intensity(0.05, 0.05) - 0.4).abs() < 1e-3);
        // Deposits made mid-epoch decay from when they were made.
        r.set_time(150.0);
        r.darken_rect(&WorldRect::from_corners([0.5, 0.5], [0.6, 0.6]), 0.8);
        assert!((r.intensity(0.55, 0.55) - 0.8).abs() < 1e-3);
        r.set_time(250.0);
        assert!((r.intensity(0.55, 0.55) - 0.4).abs() < 1e-3);
        assert!((r.intensity(0.05, 0.05) - 0.8 * 2f32.powf(-2.5)).abs() < 1e-3);
        // Saturation still means darkness 1 at any gain.
        r.darken_rect(&spot, 1.0);
        r.darken_rect(&spot, 1.0);
        assert!((r.intensity(0.05, 0.05) - 1.0).abs() < 1e-4);
        assert!(r.saturated_fraction() > 0.0);
        // A long jump empties the raster; time never goes back.
        r.set_time(1e6);
        assert_eq!(r.total_ink(), 0.0);
        r.set_time(10.0);
        assert_eq!(r.time(), 1e6);
    }

    /// One write to a raster, for the occupancy property below.
    #[derive(Debug, Clone)]
    enum Op {
        Darken(WorldRect, f32),
        Erase(WorldRect),
        Fill(f32),
        /// A drop of the drop model: a disc of graded density.
        Drop([f32; 2], f32),
        /// A pen and a cleaner (full or partial removal) driven from a pose by a step.
        Drive {
            from: [f32; 3],
            step: [f32; 3],
            steps: usize,
            removal: f32,
        },
        Time(f64),
    }

    fn rect() -> impl Strategy<Value = WorldRect> {
        (
            -0.1f32..0.7,
            -0.1f32..0.6,
            0.0f32..0.3,
            0.0f32..0.2,
            -3.2f32..3.2,
        )
            .prop_map(|(x, y, w, h, angle)| WorldRect {
                center: [x, y],
                size: [w, h],
                angle,
            })
    }

    fn op() -> impl Strategy<Value = Op> {
        prop_oneof![
            4 => (rect(), 0.0f32..1.0).prop_map(|(r, d)| Op::Darken(r, d)),
            2 => rect().prop_map(Op::Erase),
            1 => prop_oneof![Just(0.0f32), 0.0f32..1.0].prop_map(Op::Fill),
            2 => ((-0.05f32..0.65, -0.05f32..0.55), 0.002f32..0.03)
                .prop_map(|((x, y), radius)| Op::Drop([x, y], radius)),
            4 => (
                (0.0f32..0.6, 0.0f32..0.5, -3.2f32..3.2),
                (-0.02f32..0.02, -0.02f32..0.02, -0.1f32..0.1),
                1usize..40,
                prop_oneof![Just(1.0f32), 0.1f32..1.0],
            )
                .prop_map(|(f, s, steps, removal)| Op::Drive {
                    from: [f.0, f.1, f.2],
                    step: [s.0, s.1, s.2],
                    steps,
                    removal,
                }),
            2 => (1.0f64..600.0).prop_map(Op::Time),
        ]
    }

    /// Whether the occupancy bit of every block is exactly "some cell is not white".
    fn occupancy_is_exact(r: &TrailRaster) -> Result<(), TestCaseError> {
        use crate::trail::occupancy::BLOCK_CELLS as B;
        for row in 0..r.rows() {
            for col in 0..r.cols() {
                let (r0, c0) = (row / B * B, col / B * B);
                let inked = (r0..(r0 + B).min(r.rows()))
                    .any(|q| (c0..(c0 + B).min(r.cols())).any(|c| r.cells[q * r.cols() + c] != 0));
                prop_assert_eq!(r.occupancy.get(row, col), inked, "cell {} {}", row, col);
            }
        }
        Ok(())
    }

    /// The darkest cell under `shape`, scanning every span (no occupancy test).
    fn max_by_scan(r: &TrailRaster, shape: &Shape) -> u16 {
        let mut m = 0;
        shape.for_each_span(&r.grid, |row, c0, c1| {
            m = r.cells[row * r.cols() + c0..=row * r.cols() + c1]
                .iter()
                .fold(m, |a, &v| a.max(v));
        });
        m
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        /// After any sequence of writes — deposits, erasures, fills, drops, a pen and
        /// cleaning areas driving about, evaporation — the occupancy map agrees with a
        /// scan of every cell, and sampling with it finds the same darkest cell as without
        /// it.
        #[test]
        fn occupancy_agrees_with_the_cells(ops in prop::collection::vec(op(), 1..12), probes in prop::collection::vec(rect(), 8)) {
            use crate::trail::{Cleaner, CleaningParams, Pen, PenParams, RobotPose};
            use ant_core::rng::{self, Purpose};
            // 121 x 101 cells: partial blocks at the far edges.
            let mut r = TrailRaster::new(Bounds::new([0.0, 0.0], [0.605, 0.505]), 0.005)
                .unwrap()
                .with_evaporation(Some(30.0))
                .unwrap();
            for op in &ops {
                match op {
                    Op::Darken(rect, d) => r.darken_rect(rect, *d),
                    Op::Erase(rect) => r.erase_rect(rect),
                    Op::Fill(d) => r.fill(*d),
                    Op::Drop(centre, radius) => {
                        crate::trail::dropper::drop_disc(&mut r, *centre, *radius, 40_000)
                    }
                    Op::Time(dt) => r.set_time(r.time() + dt),
                    Op::Drive { from, step, steps, removal } => {
                        let mut pen = Pen::new(&PenParams::default(), rng::stream(1, Purpose::Ink));
                        let mut cleaner = Cleaner::new(&CleaningParams {
                            enabled: true,
                            removal: *removal,
                            ..CleaningParams::default()
                        });
                        for i in 0..*steps {
                            let k = i as f32;
                            let pose = RobotPose::new(from[0] + k * step[0], from[1] + k * step[1], from[2] + k * step[2]);
                            cleaner.step(&mut r, pose);
                            pen.step(&mut r, pose, 1.0 / 60.0);
                        }
                    }
                }
                occupancy_is_exact(&r)?;
            }
            for p in probes.iter().map(WorldRect::shape) {
                let max = max_by_scan(&r, &p);
                prop_assert_eq!(r.max_in(&p), max);
                // Stopping early answers the same whether the darkest cell reaches a level.
                for enough in [1, 9_000, 20_000, 32_767] {
                    let m = r.max_in_until(&p, enough);
                    prop_assert!(m <= max && (m >= enough) == (max >= enough));
                }
                if !r.may_hold_ink(&p) {
                    prop_assert_eq!(max_by_scan(&r, &p), 0);
                }
            }
        }
    }

    #[test]
    fn stored_reaching_is_the_first_stored_value_at_the_darkness() {
        let mut r = raster(1.0, 1.0, 0.01)
            .with_evaporation(Some(100.0))
            .unwrap();
        for t in [0.0, 37.0, 99.9] {
            r.set_time(t);
            for d in [0.001f32, 0.25, 0.5, 0.999, 1.0] {
                let s = r.stored_reaching(d);
                assert!(
                    r.to_darkness(s) >= d && r.to_darkness(s - 1) < d,
                    "{t} {d} {s}"
                );
            }
            assert_eq!(r.stored_reaching(0.0), 0);
        }
        assert_eq!(r.stored_reaching(3.0), u16::MAX);
    }

    #[test]
    fn downsampling_keeps_thin_trails_visible() {
        let mut r = raster(1.0, 1.0, 0.005);
        r.darken_rect(&WorldRect::from_corners([0.0, 0.5], [1.0, 0.505]), 1.0);
        let v = r.downsampled(10);
        assert_eq!((v.cols, v.rows), (20, 20));
        assert!((v.cell_size_m - 0.05).abs() < 1e-6);
        assert!(v.data[10 * 20..11 * 20].iter().all(|&b| b == 255));
        assert_eq!(v.data.iter().filter(|&&b| b > 0).count(), 20);
        assert_eq!(r.downsampled(0).data.len(), 200 * 200);
    }
}
