//! PNG output of the RGB pixel buffers plotters draws into, and the embedded font.

use plotters::style::FontStyle;
use std::path::Path;

static FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

/// Write RGB pixels as an 8-bit PNG.
pub fn write_png(path: &Path, w: u32, h: u32, rgb: &[u8]) -> Result<(), String> {
    let f = std::fs::File::create(path).map_err(|e| format!("creating {}: {e}", path.display()))?;
    let mut enc = png::Encoder::new(std::io::BufWriter::new(f), w, h);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let mut wr = enc
        .write_header()
        .map_err(|e| format!("writing {}: {e}", path.display()))?;
    wr.write_image_data(rgb)
        .map_err(|e| format!("writing {}: {e}", path.display()))?;
    wr.finish()
        .map_err(|e| format!("writing {}: {e}", path.display()))
}

/// Register the embedded font for plotters' "sans-serif" (idempotent).
pub fn register_font() -> Result<(), String> {
    plotters::style::register_font("sans-serif", FontStyle::Normal, FONT)
        .map_err(|_| "the embedded font does not load".to_string())
}
