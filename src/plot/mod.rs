//! Plots as SVG and PNG (plotters), with an embedded font so no system font is needed.
//!
//! `charts` holds generic chart kinds (lines, histograms, scatter/Pareto); domain plots (profile, furrow, forces)
//! build on them or on plotters directly.

pub mod profile;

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
