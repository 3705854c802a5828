//! `GET /snapshot/trail.png`: the trail raster as a grayscale picture, north up, dark
//! where the trail is dark; and `GET /snapshot/view.png`, the page's picture: terrain,
//! walls, coverage in progress and trail, in colour.

use ant_sim::geometry::{Point, Segment};
use ant_sim::sim::Simulation;
use ant_sim::trail::{DownsampledView, TrailView};

/// Largest side of the picture, pixels: the factory floor's 5000 × 5000 raster comes out
/// at 1000 × 1000 (each pixel the darkest of its 5 × 5 block, so thin trails stay).
pub const PNG_MAX_SIDE: usize = 1024;

/// The trail raster of `sim` as a PNG.
pub fn trail_png(sim: &Simulation) -> Result<Vec<u8>, png::EncodingError> {
    let t = sim.trail();
    let factor = t.cols().max(t.rows()).div_ceil(PNG_MAX_SIDE).max(1);
    let v = t.downsampled(factor);
    // The view's row 0 is at the bottom; a picture's is at the top.
    let mut pixels = Vec::with_capacity(v.data.len());
    for row in v.data.chunks_exact(v.cols).rev() {
        pixels.extend(row.iter().map(|d| 255 - d));
    }
    let mut out = Vec::new();
    {
        let mut encoder = png::Encoder::new(&mut out, v.cols as u32, v.rows as u32);
        encoder.set_color(png::ColorType::Grayscale);
        encoder.set_depth(png::BitDepth::Eight);
        let mut writer = encoder.write_header()?;
        writer.write_image_data(&pixels)?;
    }
    Ok(out)
}

/// Largest side of the page's picture (`GET /snapshot/view.png`), pixels: enough for a
/// browser window, and a quarter of the trail picture's cost.
pub const VIEW_MAX_SIDE: usize = 512;

/// What a patch of the coverage in progress is, as the page's picture shows it.
const NOT_COVERABLE: u8 = 0;
const UNVISITED: u8 = 1;
const VISITED: u8 = 2;

/// The page's picture as copied off the simulation: the trail (through the engine's own
/// [`TrailView`], so only the blocks written since the last copy are read), the coverage
/// state of each patch and the walls. Drawing and encoding it happen off the simulation
/// thread ([`View::png`]).
#[derive(Debug, Clone)]
pub struct View {
    trail: DownsampledView,
    /// One of [`NOT_COVERABLE`], [`UNVISITED`], [`VISITED`] per patch.
    patches: Vec<u8>,
    patch_nx: usize,
    patch_origin: [f64; 2],
    patch_size: f64,
    walls: Vec<Segment>,
}

impl View {
    /// The picture's data of `sim`, `view` kept up to date with its trail.
    pub fn of(sim: &Simulation, view: &mut TrailView) -> Self {
        let t = sim.trail();
        let factor = t.cols().max(t.rows()).div_ceil(VIEW_MAX_SIDE).max(1);
        let trail = t.update_view(view, factor).clone();
        let grid = sim.world().patches();
        let cov = sim.coverage();
        let patches = cov
            .coverable()
            .iter()
            .enumerate()
            .map(|(p, &c)| match (c, cov.visited_in_current(p)) {
                (false, _) => NOT_COVERABLE,
                (true, false) => UNVISITED,
                (true, true) => VISITED,
            })
            .collect();
        let o = grid.origin();
        Self {
            trail,
            patches,
            patch_nx: grid.nx(),
            patch_origin: [o.x, o.y],
            patch_size: grid.patch_size(),
            walls: sim.world().terrain().walls().to_vec(),
        }
    }

    /// The world rectangle the picture shows, metres: `[x0, y0, x1, y1]`, lower left and
    /// upper right.
    pub fn extent(&self) -> [f64; 4] {
        let v = &self.trail;
        let cell = f64::from(v.cell_size_m);
        let [x0, y0] = v.origin.map(f64::from);
        [x0, y0, x0 + cell * v.cols as f64, y0 + cell * v.rows as f64]
    }

    /// The pixels, RGB, north up: patches not to cover grey, covered ones green, the
    /// trail dark over them, the walls red.
    fn pixels(&self) -> Vec<u8> {
        let v = &self.trail;
        let (cols, rows) = (v.cols, v.rows);
        let cell = f64::from(v.cell_size_m);
        let [x0, y0] = v.origin.map(f64::from);
        let ny = self.patches.len().checked_div(self.patch_nx).unwrap_or(0);
        let mut out = vec![0u8; 3 * cols * rows];
        for r in 0..rows {
            // The view's row 0 is at the bottom; a picture's is at the top.
            let line = rows - 1 - r;
            let y = y0 + (r as f64 + 0.5) * cell;
            let j = ((y - self.patch_origin[1]) / self.patch_size).floor();
            for c in 0..cols {
                let x = x0 + (c as f64 + 0.5) * cell;
                let i = ((x - self.patch_origin[0]) / self.patch_size).floor();
                let state =
                    if i >= 0.0 && j >= 0.0 && (i as usize) < self.patch_nx && (j as usize) < ny {
                        self.patches[j as usize * self.patch_nx + i as usize]
                    } else {
                        NOT_COVERABLE
                    };
                let base: [u8; 3] = match state {
                    VISITED => [196, 232, 196],
                    UNVISITED => [250, 250, 250],
                    _ => [205, 205, 210],
                };
                // The trail darkens towards a deep blue, as ink on paper.
                let d = u16::from(v.data[r * cols + c]);
                let ink = [20u16, 30, 80];
                let at = 3 * (line * cols + c);
                for k in 0..3 {
                    out[at + k] = ((u16::from(base[k]) * (255 - d) + ink[k] * d) / 255) as u8;
                }
            }
        }
        for w in &self.walls {
            let to_px = |p: &Point| ((p.x - x0) / cell, (rows as f64) - (p.y - y0) / cell);
            let (a, b) = (to_px(&w.a), to_px(&w.b));
            let n = (b.0 - a.0).abs().max((b.1 - a.1).abs()).ceil().max(1.0) as usize;
            for s in 0..=n {
                let f = s as f64 / n as f64;
                let (px, py) = (a.0 + f * (b.0 - a.0), a.1 + f * (b.1 - a.1));
                // Two pixels wide, so a wall stays visible at any scale.
                for (dx, dy) in [(0.0, 0.0), (-1.0, 0.0), (0.0, -1.0), (-1.0, -1.0)] {
                    let (cx, cy) = ((px + dx * 0.5).floor(), (py + dy * 0.5).floor());
                    if cx >= 0.0 && cy >= 0.0 && (cx as usize) < cols && (cy as usize) < rows {
                        let at = 3 * (cy as usize * cols + cx as usize);
                        out[at..at + 3].copy_from_slice(&[190, 30, 30]);
                    }
                }
            }
        }
        out
    }

    /// The picture as a PNG.
    pub fn png(&self) -> Result<Vec<u8>, png::EncodingError> {
        let pixels = self.pixels();
        let mut out = Vec::new();
        {
            let mut encoder =
                png::Encoder::new(&mut out, self.trail.cols as u32, self.trail.rows as u32);
            encoder.set_color(png::ColorType::Rgb);
            encoder.set_depth(png::BitDepth::Eight);
            let mut writer = encoder.write_header()?;
            writer.write_image_data(&pixels)?;
        }
        Ok(out)
    }
}
