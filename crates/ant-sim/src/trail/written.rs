//! Where a raster was written: each [`TILE_CELLS`] × [`TILE_CELLS`] tile is stamped with
//! the number of the last write to it, so that a [`TrailView`](super::TrailView) recomputes
//! only the blocks written since it last looked. The raster keeps the stamps; the view
//! reads them.

/// Edge of a tile, in cells: 8 cm at 5 mm cells. The factory floor has 313 × 313 tiles,
/// whose stamps (0.8 MB) are scanned in well under a millisecond.
pub const TILE_CELLS: usize = 16;

/// The last write to each tile of a raster (see the module docs).
#[derive(Debug, Clone)]
pub(crate) struct Written {
    pub(super) tile_cols: usize,
    /// Number of the latest write; every write takes the next one.
    pub(super) latest: u64,
    /// Number of the latest write that changed the whole raster (filling, halving).
    pub(super) whole: u64,
    pub(super) tiles: Vec<u64>,
}

impl Written {
    /// Nothing written yet, for a raster of `cols` × `rows` cells.
    pub(crate) fn new(cols: usize, rows: usize) -> Self {
        let tile_cols = cols.div_ceil(TILE_CELLS);
        Self {
            tile_cols,
            latest: 0,
            whole: 0,
            tiles: vec![0; tile_cols * rows.div_ceil(TILE_CELLS)],
        }
    }

    /// Cells `c0..=c1` of row `r` were written.
    #[inline]
    pub(crate) fn span(&mut self, r: usize, c0: usize, c1: usize) {
        self.latest += 1;
        let base = (r / TILE_CELLS) * self.tile_cols;
        for t in &mut self.tiles[base + c0 / TILE_CELLS..=base + c1 / TILE_CELLS] {
            *t = self.latest;
        }
    }

    /// Every cell was written.
    pub(crate) fn all(&mut self) {
        self.latest += 1;
        self.whole = self.latest;
    }
}
