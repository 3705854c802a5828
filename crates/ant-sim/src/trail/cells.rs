//! The raster's stored values in tiles: [`TILE_COLS`] × [`TILE_ROWS`] cells (128 bytes,
//! two cache lines, aligned to both) stored together, tiles row-major from the bottom.
//!
//! **Why tiles.** Every trail operation touches a small patch of floor a few centimetres
//! across (a proximeter's swept footprint, a cleaning area, the pen's stroke), and on a
//! large terrain nearly every row of such a patch is a cache miss: stored row by row, the
//! factory floor's rows are 10 kB apart. A tile holds four rows of sixteen cells, so a
//! patch of a dozen rows is three or four tiles, and a robot moving along `y` reaches a
//! new tile every few of its steps rather than a new row at every step. Four rows of
//! sixteen keep a row span within one or two tiles (most spans here are under sixteen
//! cells), and an occupancy block of 2 × 2 cells within one tile.
//!
//! **Padding.** Columns and rows are rounded up to whole tiles. The padding cells are
//! never written (every writer clips to the raster), so they stay white and add nothing
//! to sums, counts of inked cells or maxima.

/// Cells of a tile along `x`.
pub(crate) const TILE_COLS: usize = 16;

/// Cells of a tile along `y`.
pub(crate) const TILE_ROWS: usize = 4;

const TILE_LEN: usize = TILE_COLS * TILE_ROWS;

/// One tile, row-major; aligned so that it is exactly two cache lines.
#[derive(Debug, Clone, Copy)]
#[repr(C, align(128))]
struct Tile([u16; TILE_LEN]);

/// The stored values of a `cols` × `rows` raster in tiles; see the module docs.
#[derive(Debug, Clone)]
pub(crate) struct Cells {
    cols: usize,
    rows: usize,
    /// Tiles along `x`.
    tiles_x: usize,
    tiles: Vec<Tile>,
}

impl Cells {
    /// White cells for a raster of `cols` × `rows`.
    pub fn new(cols: usize, rows: usize) -> Self {
        let tiles_x = cols.div_ceil(TILE_COLS);
        Cells {
            cols,
            rows,
            tiles_x,
            tiles: vec![Tile([0; TILE_LEN]); tiles_x * rows.div_ceil(TILE_ROWS)],
        }
    }

    /// Bytes the cells of a `cols` × `rows` raster occupy, padding included.
    pub fn bytes_for(cols: usize, rows: usize) -> usize {
        cols.div_ceil(TILE_COLS) * rows.div_ceil(TILE_ROWS) * std::mem::size_of::<Tile>()
    }

    /// Bytes these cells occupy.
    pub fn bytes(&self) -> usize {
        self.tiles.len() * std::mem::size_of::<Tile>()
    }

    /// Index of the tile holding row `r` and column `c`, and of the cell within it.
    #[inline(always)]
    fn at(&self, r: usize, c: usize) -> (usize, usize) {
        (
            (r / TILE_ROWS) * self.tiles_x + c / TILE_COLS,
            (r % TILE_ROWS) * TILE_COLS + c % TILE_COLS,
        )
    }

    /// The stored value of cell (`r`, `c`), which must lie on the raster.
    #[inline]
    pub fn get(&self, r: usize, c: usize) -> u16 {
        debug_assert!(r < self.rows && c < self.cols);
        let (t, k) = self.at(r, c);
        self.tiles[t].0[k]
    }

    /// Calls `f(first column, values)` for the pieces of cells `c0..=c1` of row `r`
    /// (clipped to the raster by the caller) that lie in one tile each, left to right.
    #[inline]
    pub fn for_each_piece(&self, r: usize, c0: usize, c1: usize, mut f: impl FnMut(usize, &[u16])) {
        let row_tiles = (r / TILE_ROWS) * self.tiles_x;
        let off = (r % TILE_ROWS) * TILE_COLS;
        for t in c0 / TILE_COLS..=c1 / TILE_COLS {
            let x0 = t * TILE_COLS;
            let (lo, hi) = (c0.max(x0), c1.min(x0 + TILE_COLS - 1));
            f(
                lo,
                &self.tiles[row_tiles + t].0[off + lo - x0..=off + hi - x0],
            );
        }
    }

    /// [`Self::for_each_piece`] for writing: `f(first column, tile, piece)` with the whole
    /// tile, so that the writer can also read the rest of the tile (an occupancy block's
    /// other row), and where the piece lies in it.
    #[inline]
    pub fn for_each_piece_mut(
        &mut self,
        r: usize,
        c0: usize,
        c1: usize,
        mut f: impl FnMut(usize, &mut [u16; TILE_LEN], TilePiece),
    ) {
        let row_tiles = (r / TILE_ROWS) * self.tiles_x;
        let row = r % TILE_ROWS;
        for t in c0 / TILE_COLS..=c1 / TILE_COLS {
            let x0 = t * TILE_COLS;
            let (lo, hi) = (c0.max(x0), c1.min(x0 + TILE_COLS - 1));
            let piece = TilePiece {
                row,
                lo: lo - x0,
                hi: hi - x0,
                x0,
            };
            f(lo, &mut self.tiles[row_tiles + t].0, piece);
        }
    }

    /// Sets every cell of the raster (not the padding) to `s`.
    pub fn fill(&mut self, s: u16) {
        for r in 0..self.rows {
            for t in 0..self.tiles_x {
                let (lo, hi) = (t * TILE_COLS, ((t + 1) * TILE_COLS).min(self.cols));
                let (i, k) = self.at(r, lo);
                self.tiles[i].0[k..k + hi - lo].fill(s);
            }
        }
    }

    /// Every stored value, padding included (white), in no particular order.
    pub fn values(&self) -> impl Iterator<Item = u16> + '_ {
        self.tiles.iter().flat_map(|t| t.0.iter().copied())
    }

    /// Every stored value, padding included, for a pass that keeps white cells white.
    pub fn values_mut(&mut self) -> impl Iterator<Item = &mut u16> + '_ {
        self.tiles.iter_mut().flat_map(|t| t.0.iter_mut())
    }

    /// Calls `f(row, col)` with the lower-left cell of every block of `b` × `b` cells
    /// (`b` divides both tile edges) holding a cell that is not white.
    pub fn for_each_inked_block(&self, b: usize, mut f: impl FnMut(usize, usize)) {
        debug_assert!(TILE_COLS.is_multiple_of(b) && TILE_ROWS.is_multiple_of(b));
        for (i, tile) in self.tiles.iter().enumerate() {
            if tile.0.iter().all(|&v| v == 0) {
                continue;
            }
            let (r0, c0) = (
                (i / self.tiles_x) * TILE_ROWS,
                (i % self.tiles_x) * TILE_COLS,
            );
            for br in (0..TILE_ROWS).step_by(b) {
                for bc in (0..TILE_COLS).step_by(b) {
                    let inked = (br..br + b)
                        .any(|q| tile.0[q * TILE_COLS + bc..][..b].iter().any(|&v| v != 0));
                    if inked {
                        f(r0 + br, c0 + bc);
                    }
                }
            }
        }
    }
}

/// Where a piece of a row span lies in its tile (see [`Cells::for_each_piece_mut`]).
#[derive(Debug, Clone, Copy)]
pub(crate) struct TilePiece {
    /// Row within the tile.
    pub row: usize,
    /// First and last column within the tile.
    pub lo: usize,
    pub hi: usize,
    /// Raster column of the tile's column 0.
    pub x0: usize,
}

impl TilePiece {
    /// Index range of the piece in the tile's cells.
    #[inline]
    pub fn range(&self) -> std::ops::RangeInclusive<usize> {
        self.row * TILE_COLS + self.lo..=self.row * TILE_COLS + self.hi
    }

    /// Whether the `b` × `b` block (`b` divides both tile edges) holding tile column
    /// `col` of this piece's row has a cell that is not white. Padding cells are white,
    /// so a block at the raster's edge needs no clipping.
    #[inline]
    pub fn block_inked(tile: &[u16; TILE_LEN], row: usize, col: usize, b: usize) -> bool {
        let (r0, c0) = (row / b * b, col / b * b);
        (r0..r0 + b).any(|q| tile[q * TILE_COLS + c0..][..b].iter().any(|&v| v != 0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_cell_has_its_own_place_and_pieces_round_trip() {
        // Partial tiles at the far edges in both directions.
        let (cols, rows) = (37, 10);
        let mut cells = Cells::new(cols, rows);
        assert_eq!(cells.bytes(), 3 * 3 * 128);
        assert_eq!(Cells::bytes_for(cols, rows), cells.bytes());
        let value = |r: usize, c: usize| (r * cols + c + 1) as u16;
        for r in 0..rows {
            cells.for_each_piece_mut(r, 0, cols - 1, |lo, tile, p| {
                for (k, v) in tile[p.range()].iter_mut().enumerate() {
                    *v = value(r, lo + k);
                }
                assert_eq!(p.x0 + p.lo, lo);
            });
        }
        // Each cell kept its own value: no two cells share a place.
        for r in 0..rows {
            for c in 0..cols {
                assert_eq!(cells.get(r, c), value(r, c), "{r} {c}");
            }
        }
        // Pieces read back exactly the span, in order, each within one tile.
        for (r, c0, c1) in [(0, 0, 36), (3, 5, 5), (9, 14, 33), (4, 16, 31)] {
            let mut got = Vec::new();
            let mut pieces = 0;
            cells.for_each_piece(r, c0, c1, |lo, vals| {
                assert!(lo / TILE_COLS == (lo + vals.len() - 1) / TILE_COLS);
                assert_eq!(got.len(), lo - c0);
                got.extend_from_slice(vals);
                pieces += 1;
            });
            let want: Vec<u16> = (c0..=c1).map(|c| value(r, c)).collect();
            assert_eq!(got, want);
            assert_eq!(pieces, c1 / TILE_COLS - c0 / TILE_COLS + 1);
        }
        // The padding stayed white: the values are exactly the cells'.
        let sum: u64 = cells.values().map(u64::from).sum();
        let want: u64 = (0..rows * cols).map(|i| i as u64 + 1).sum();
        assert_eq!(sum, want);
        assert_eq!(cells.values().filter(|&v| v != 0).count(), rows * cols);
    }

    #[test]
    fn fill_leaves_the_padding_white_and_inked_blocks_are_found() {
        let (cols, rows) = (21, 6);
        let mut cells = Cells::new(cols, rows);
        cells.fill(9);
        assert_eq!(cells.values().filter(|&v| v == 9).count(), cols * rows);
        assert_eq!(cells.values().filter(|&v| v != 0).count(), cols * rows);
        let mut blocks = Vec::new();
        cells.for_each_inked_block(2, |r, c| blocks.push((r, c)));
        // 11 blocks across (the last half padding) by 3 up.
        assert_eq!(blocks.len(), 11 * 3);
        assert!(blocks.contains(&(4, 20)) && !blocks.contains(&(6, 0)));

        let mut cells = Cells::new(cols, rows);
        cells.for_each_piece_mut(5, 17, 17, |_, tile, p| tile[p.range()][0] = 1);
        let mut blocks = Vec::new();
        cells.for_each_inked_block(2, |r, c| blocks.push((r, c)));
        assert_eq!(blocks, vec![(4, 16)]);
        cells.for_each_piece_mut(4, 16, 16, |_, tile, p| {
            assert!(TilePiece::block_inked(tile, p.row, p.lo, 2));
            assert!(!TilePiece::block_inked(tile, p.row, p.lo + 2, 2));
            assert!(!TilePiece::block_inked(tile, p.row + 2, p.lo, 2));
        });
    }
}
