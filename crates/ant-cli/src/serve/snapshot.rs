//! `GET /snapshot/trail.png`: the trail raster as a grayscale picture, north up, dark
//! where the trail is dark.

use ant_sim::sim::Simulation;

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
