//! What every chart of the reports shares: the shipped font, PNG encoding, and chart
//! errors naming their file.
//!
//! Both plotters backends lay text out with the DejaVu Sans shipped in `assets/`; the
//! bitmap backend also rasterises it (ab_glyph), so no system font is needed. The SVG
//! names the family `sans-serif`, which any viewer has.

use crate::error::ReportError;
use plotters::style::FontStyle;
use std::path::Path;
use std::sync::OnceLock;

const FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");
pub(crate) const FAMILY: &str = "sans-serif";

/// Register the shipped font with plotters (once per process); false if it does not
/// parse, which the tests would catch.
pub(crate) fn register_font() -> bool {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    *REGISTERED
        .get_or_init(|| plotters::style::register_font(FAMILY, FontStyle::Normal, FONT).is_ok())
}

pub(crate) type DrawResult = Result<(), Box<dyn std::error::Error>>;

/// Encode an 8-bit RGB buffer of `size` (width, height) as the PNG file `path`.
pub(crate) fn write_rgb_png(path: &Path, size: (u32, u32), rgb: &[u8]) -> Result<(), ReportError> {
    let io = |source| ReportError::Io {
        path: path.to_owned(),
        source,
    };
    let file = std::fs::File::create(path).map_err(io)?;
    let mut encoder = png::Encoder::new(std::io::BufWriter::new(file), size.0, size.1);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    encoder
        .write_header()
        .and_then(|mut writer| writer.write_image_data(rgb))
        .map_err(|e| chart_error(path, e.into()))
}

pub(crate) fn chart_error(path: &Path, e: Box<dyn std::error::Error>) -> ReportError {
    ReportError::Chart {
        path: path.to_owned(),
        reason: e.to_string(),
    }
}
