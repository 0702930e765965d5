//! Plots as SVG and PNG (plotters), with an embedded font so no system font is needed.
//!
//! `charts` holds generic chart kinds (lines, histograms, scatter/Pareto); domain plots (profile, furrow, forces)
//! build on them or on plotters directly.

pub mod profile;

use std::path::Path;
use std::sync::Once;

pub mod charts;
pub mod panels;

/// DejaVu Sans (Bitstream Vera licence, `assets/fonts/DejaVu-LICENSE`), embedded so PNG text renders anywhere.
static FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
static REGISTER: Once = Once::new();

/// Register the embedded font as "sans-serif" for plotters' ab_glyph backend. Idempotent; call before drawing.
pub fn register_font() {
    REGISTER.call_once(|| {
        // The font bytes are a committed, valid TTF: failure here is a build defect, not user input.
        plotters::style::register_font("sans-serif", plotters::style::FontStyle::Normal, FONT)
            .map_err(|_| "embedded font")
            .expect("embedded DejaVu Sans is a valid TTF");
        plotters::style::register_font("sans-serif", plotters::style::FontStyle::Bold, FONT)
            .map_err(|_| "embedded font")
            .expect("embedded DejaVu Sans is a valid TTF");
    });
}

/// Draw one plot file atomically through `crate::io::write_atomic_via_path` (temp file with the same
/// extension, mode 0644, renamed onto `path`); `draw` renders to the path it is given.
pub(crate) fn draw_atomic(
    path: &Path,
    draw: impl FnOnce(&Path) -> Result<(), String>,
) -> Result<(), String> {
    let mut failure = None;
    crate::io::write_atomic_via_path(path, |tmp| {
        draw(tmp).map_err(|m| {
            failure = Some(m);
            std::io::Error::other("drawing failed")
        })
    })
    .map_err(|e| failure.take().unwrap_or_else(|| e.to_string()))
}
