//! Where the raster holds ink, coarsely: one bit per square block of
//! [`BLOCK_CELLS`] × [`BLOCK_CELLS`] cells, set exactly when some cell of the block is
//! not white.
//!
//! Most of a large terrain is blank for a long time (ten robots need hours to cover the
//! 25 × 25 m factory floor once), and a proximeter or cleaning area over blank floor
//! computes nothing: the darkest cell under it is 0, and clearing white cells leaves them
//! white. So the sensors and cleaning areas ask [`Occupancy::any_in`] first and read the
//! fine cells only where a block under their bounding box holds ink. This is exact, not
//! a heuristic: every write to the cells goes through [`TrailRaster`]'s one row-span
//! writer, which keeps the bits (and the passes over the whole raster — fill, evaporation
//! — rebuild them).
//!
//! **Why small blocks, and bits.** Reading the raster is slow because it is large (50 MB
//! on the factory floor): nearly every row a footprint covers is a cache miss. The map
//! must fit in a core's cache to be cheaper than that, and it must be fine, because a
//! robot's own fresh line always runs a few millimetres behind and beside its sensors.
//! Measured on the factory floor after 300 s with ten robots, the share of footprint
//! sweeps whose box touches an inked block is 76 % with 16 × 16-cell blocks (8 cm), 53 %
//! with 8 × 8 (4 cm), 29 % with 4 × 4 and 13 % with 2 × 2 (1 cm). At 2 × 2 cells the map
//! of the factory floor is 2 500 × 2 500 bits, 780 kB.
//!
//! [`TrailRaster`]: super::TrailRaster

use super::scan::floor_i;

/// Edge of a block, in cells (see the module docs for the choice).
pub(crate) const BLOCK_CELLS: usize = 2;

/// One bit per block; see the module docs.
#[derive(Debug, Clone)]
pub(crate) struct Occupancy {
    /// Blocks along `x` and `y`.
    cols: usize,
    rows: usize,
    /// `u64` words per row of blocks.
    stride: usize,
    bits: Vec<u64>,
}

impl Occupancy {
    /// An empty map for a raster of `cols` × `rows` cells.
    pub fn new(cols: usize, rows: usize) -> Self {
        let (bc, br) = (cols.div_ceil(BLOCK_CELLS), rows.div_ceil(BLOCK_CELLS));
        let stride = bc.div_ceil(64);
        Occupancy {
            cols: bc,
            rows: br,
            stride,
            bits: vec![0; stride * br],
        }
    }

    /// Whether the block holding cell (`row`, `col`) holds ink.
    #[inline]
    #[cfg(test)]
    pub fn get(&self, row: usize, col: usize) -> bool {
        let (br, bc) = (row / BLOCK_CELLS, col / BLOCK_CELLS);
        self.bits[br * self.stride + bc / 64] >> (bc % 64) & 1 != 0
    }

    /// Marks the block holding cell (`row`, `col`) as holding ink or not.
    #[inline]
    pub fn set(&mut self, row: usize, col: usize, ink: bool) {
        let (br, bc) = (row / BLOCK_CELLS, col / BLOCK_CELLS);
        let w = &mut self.bits[br * self.stride + bc / 64];
        let m = 1u64 << (bc % 64);
        *w = if ink { *w | m } else { *w & !m };
    }

    /// Whether any block holding one of the cells `c0..=c1` of row `row` holds ink (the
    /// caller clips the span to the raster).
    #[inline]
    pub fn any_in_span(&self, row: usize, c0: usize, c1: usize) -> bool {
        let (bx0, bx1) = (c0 / BLOCK_CELLS, c1 / BLOCK_CELLS);
        self.any_in_blocks(row / BLOCK_CELLS, bx0, bx1)
    }

    /// Whether any of the blocks `bx0..=bx1` of block row `br` holds ink.
    #[inline]
    fn any_in_blocks(&self, br: usize, bx0: usize, bx1: usize) -> bool {
        let (w0, w1) = (bx0 / 64, bx1 / 64);
        // Bits bx0..=bx1 of the words w0..=w1 of the row.
        let lo_mask = !0u64 << (bx0 % 64);
        let hi_mask = !0u64 >> (63 - bx1 % 64);
        let row = &self.bits[br * self.stride..][..self.stride];
        if w0 == w1 {
            return row[w0] & lo_mask & hi_mask != 0;
        }
        row[w0] & lo_mask != 0 || row[w0 + 1..w1].iter().any(|&w| w != 0) || row[w1] & hi_mask != 0
    }

    /// Rebuilds every bit from the cells (`cols` per row, row-major), after a pass that
    /// rewrote the whole raster.
    pub fn rebuild(&mut self, cells: &[u16], cols: usize) {
        self.bits.fill(0);
        for (r, row) in cells.chunks_exact(cols).enumerate() {
            let words = &mut self.bits[(r / BLOCK_CELLS) * self.stride..][..self.stride];
            for (bc, block) in row.chunks(BLOCK_CELLS).enumerate() {
                if block.iter().any(|&v| v != 0) {
                    words[bc / 64] |= 1 << (bc % 64);
                }
            }
        }
    }

    /// Whether any block overlapping the cell range `[x_lo, x_hi] × [y_lo, y_hi]` holds
    /// ink. The range is in cell units (cell `j` spans `[j, j + 1)`) and may be
    /// fractional or reach off the raster (clipped); a NaN range answers `true`, so that
    /// the caller does the exact work.
    #[inline]
    pub fn any_in(&self, x_lo: f32, y_lo: f32, x_hi: f32, y_hi: f32) -> bool {
        if !(x_lo <= x_hi && y_lo <= y_hi) {
            // An empty range holds nothing; NaN must not skip.
            return x_lo.is_nan() || x_hi.is_nan() || y_lo.is_nan() || y_hi.is_nan();
        }
        let block = |v: f32, n: usize| {
            (floor_i(v).clamp(0, (n * BLOCK_CELLS) as i64 - 1) as usize) / BLOCK_CELLS
        };
        let (bx0, bx1) = (block(x_lo, self.cols), block(x_hi, self.cols));
        let (by0, by1) = (block(y_lo, self.rows), block(y_hi, self.rows));
        (by0..=by1).any(|br| self.any_in_blocks(br, bx0, bx1))
    }

    /// Blocks along `x` and `y`.
    #[cfg(test)]
    pub fn size(&self) -> (usize, usize) {
        (self.cols, self.rows)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bits_cover_their_blocks_and_ranges_clip() {
        let mut m = Occupancy::new(301, 7);
        assert_eq!(m.size(), (151, 4));
        m.set(5, 299, true); // block (2, 149), the second word of its row
        assert!(m.get(4, 298) && m.get(5, 299) && !m.get(3, 299) && !m.get(5, 297));
        assert!(m.any_in(298.0, 4.0, 298.5, 4.5));
        assert!(m.any_in(0.0, 0.0, 1e9, 1e9));
        assert!(m.any_in(290.0, 5.9, 1e9, 6.0));
        assert!(!m.any_in(0.0, 0.0, 297.9, 1e9)); // up to block 148
        assert!(!m.any_in(0.0, 0.0, 1e9, 3.9)); // block rows 0 and 1
        assert!(!m.any_in(-1e9, -1e9, -5.0, -5.0)); // clipped to block (0, 0)
        assert!(!m.any_in(3.0, 3.0, 2.0, 4.0)); // empty
        assert!(m.any_in(f32::NAN, 0.0, 1.0, 1.0));
        m.set(4, 298, false);
        assert!(!m.any_in(0.0, 0.0, 1e9, 1e9));
        // Ranges spanning whole words in between.
        m.set(0, 140, true); // block 70: word 1
        assert!(m.any_in(0.0, 0.0, 299.0, 0.0));
        assert!(m.any_in(100.0, 0.0, 150.0, 1.0));
        assert!(!m.any_in(0.0, 0.0, 139.9, 1.0) && !m.any_in(142.0, 0.0, 300.0, 1.0));
    }

    #[test]
    fn rebuild_reads_the_cells() {
        let (cols, rows) = (131, 5);
        let mut cells = vec![0u16; cols * rows];
        cells[4 * cols + 130] = 7; // block (2, 65)
        cells[cols + 2] = 1; // block (0, 1)
        let mut m = Occupancy::new(cols, rows);
        m.set(3, 3, true);
        m.rebuild(&cells, cols);
        for r in 0..rows {
            for c in 0..cols {
                let want = (r / 2, c / 2) == (2, 65) || (r / 2, c / 2) == (0, 1);
                assert_eq!(m.get(r, c), want, "{r} {c}");
            }
        }
    }
}
