//! Where the raster was written, and a downsampled view kept up to date from it: a log
//! or a live viewer that shows the trail every minute reads only the blocks written since
//! it last looked, not the whole raster (the factory floor's 25 M cells).
//!
//! The raster stamps each [`TILE_CELLS`] × [`TILE_CELLS`] tile with the number of the last
//! write to it (`written.rs`); [`TrailView`] remembers the number it has seen.

use super::raster::{DownsampledView, TrailRaster};
pub use super::written::TILE_CELLS;

/// A downsampled view of one raster, brought up to date by
/// [`TrailRaster::update_view`]: each view cell is the darkest of its `factor × factor`
/// block, as [`TrailRaster::downsampled`] gives, recomputed only where the raster was
/// written since the last update. Use one view per raster.
#[derive(Debug, Clone, Default)]
pub struct TrailView {
    factor: usize,
    /// The write number the view is up to date with; `None` before the first update.
    seen: Option<u64>,
    /// The darkest stored value of each block.
    max: Vec<u16>,
    dirty: Vec<bool>,
    /// The raster's evaporation gain when the bytes were last made from `max`.
    gain: f32,
    view: DownsampledView,
}

impl TrailRaster {
    /// Brings `view` up to date at `factor` (≥ 1) and returns it: equal to
    /// [`Self::downsampled`]`(factor)`, at the cost of the blocks written since the last
    /// update (all of them the first time, after a change of factor, and after a pass
    /// over the whole raster).
    pub fn update_view<'v>(&self, view: &'v mut TrailView, factor: usize) -> &'v DownsampledView {
        let f = factor.max(1);
        let (cols, rows) = (self.cols(), self.rows());
        let (vc, vr) = (cols.div_ceil(f), rows.div_ceil(f));
        let w = self.written();
        let stale = match view.seen {
            None => true,
            Some(seen) => view.factor != f || view.max.len() != vc * vr || w.whole > seen,
        };
        // Bytes follow the stored values through the gain, so a new gain (evaporation)
        // remakes them all; otherwise only the blocks recomputed change.
        let gain = self.gain();
        let all_bytes = stale || gain != view.gain || view.view.data.len() != vc * vr;
        if stale {
            view.factor = f;
            view.max = self.block_max(f);
            view.dirty = vec![false; vc * vr];
        } else if let Some(seen) = view.seen {
            let mut any = false;
            for (t, _) in w.tiles.iter().enumerate().filter(|(_, s)| **s > seen) {
                let (tr, tc) = (t / w.tile_cols, t % w.tile_cols);
                let (r0, c0) = (tr * TILE_CELLS, tc * TILE_CELLS);
                let r1 = (r0 + TILE_CELLS).min(rows) - 1;
                let c1 = (c0 + TILE_CELLS).min(cols) - 1;
                for br in r0 / f..=r1 / f {
                    for bc in c0 / f..=c1 / f {
                        view.dirty[br * vc + bc] = true;
                    }
                }
                any = true;
            }
            if any {
                for (b, d) in view.dirty.iter_mut().enumerate() {
                    if std::mem::take(d) {
                        view.max[b] = self.max_in_block(b / vc, b % vc, f);
                        if !all_bytes {
                            view.view.data[b] = self.darkness_byte(view.max[b]);
                        }
                    }
                }
            }
        }
        view.seen = Some(w.latest);
        view.gain = gain;
        view.view.cols = vc;
        view.view.rows = vr;
        view.view.cell_size_m = self.cell_size() * f as f32;
        view.view.origin = self.origin();
        if all_bytes {
            view.view.data.clear();
            view.view
                .data
                .extend(view.max.iter().map(|&s| self.darkness_byte(s)));
        }
        &view.view
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trail::Bounds;
    use crate::trail::raster::WorldRect;
    use proptest::prelude::*;

    fn rect(x: f32, y: f32, w: f32, h: f32) -> WorldRect {
        WorldRect::from_corners([x, y], [x + w, y + h])
    }

    proptest! {
        // Each case downsamples a whole raster a dozen times; 64 cases cover the
        // factors, edge blocks and passes well enough at test-profile speed.
        #![proptest_config(ProptestConfig::with_cases(64))]

        /// Whatever is written, erased, filled or evaporated between updates, the view
        /// equals a fresh downsampling.
        #[test]
        fn the_view_equals_a_fresh_downsampling(
            ops in prop::collection::vec((0u8..5, 0.0f32..1.9, 0.0f32..1.4, 0.0f32..0.6, 0.0f32..0.6), 1..40),
            factor in 1usize..40,
            evaporate in any::<bool>(),
        ) {
            let mut r = TrailRaster::new(Bounds::new([0.0, 0.0], [2.0, 1.5]), 0.01)
                .unwrap()
                .with_evaporation(evaporate.then_some(30.0))
                .unwrap();
            let mut view = TrailView::default();
            let mut t = 0.0;
            for (i, (op, x, y, w, h)) in ops.into_iter().enumerate() {
                match op {
                    0 | 1 => r.darken_rect(&rect(x, y, w, h), 0.4),
                    2 => r.erase_rect(&rect(x, y, w, h)),
                    3 if i % 7 == 0 => r.fill(0.3),
                    _ => {
                        t += f64::from(w) * 100.0;
                        r.set_time(t);
                    }
                }
                if i % 3 == 0 {
                    let fresh = r.downsampled(factor);
                    prop_assert_eq!(r.update_view(&mut view, factor), &fresh);
                }
            }
            let fresh = r.downsampled(factor);
            prop_assert_eq!(r.update_view(&mut view, factor), &fresh);
            // Another factor starts over, and is right too.
            let other = r.downsampled(factor + 1);
            prop_assert_eq!(r.update_view(&mut view, factor + 1), &other);
        }
    }
}
