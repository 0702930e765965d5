//! The pictures a plough engineer looks at first, each written as SVG and PNG at a fixed pixel size
//! (`Picture::size`): the mouldboard in 3-D (`surface3d`), wear and von Mises maps on the surface (`maps`),
//! the bed's cross-section before and after ploughing coloured by initial layer (`cross_section`), forces
//! against travel with the steady window (`forces`) and draft against speed beside the paper (`draft_speed`).
//! Pure Rust: plotters with the embedded font (`crate::plot::register_font`), no system library.

pub mod cross_section;
pub mod draft_speed;
pub mod forces;
pub mod maps;
pub mod surface3d;

use anyhow::Result;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// Font family registered by `crate::plot::register_font`.
pub(crate) const FONT: &str = "sans-serif";

/// One colour per bottom (right, centre, left), shared by every picture.
pub const BOTTOM_COLOURS: [RGBColor; 3] = [
    RGBColor(31, 119, 180),
    RGBColor(230, 120, 20),
    RGBColor(44, 150, 44),
];

pub(crate) type DrawResult = Result<(), String>;

/// Clears `root` to white and writes `title` across its top; returns the area below the title.
pub(crate) fn titled<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
) -> Result<DrawingArea<DB, Shift>, String> {
    root.fill(&WHITE).map_err(err)?;
    root.titled(title, TextStyle::from((FONT, 24).into_font()))
        .map_err(err)
}

pub(crate) fn err<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// A picture that draws itself on any plotters backend at its own pixel size.
pub(crate) trait Picture {
    /// Width and height [px] of both files (the SVG's user units are pixels too).
    fn size(&self) -> (u32, u32);
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult;
}

/// The two files of a picture and their pixel size.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PictureFiles {
    pub svg: PathBuf,
    pub png: PathBuf,
    pub size: (u32, u32),
}

/// `<stem>.svg` / `<stem>.png` (appended, so a stem with a dot such as `forces_0.5ms` keeps it).
pub fn with_ext(stem: &Path, ext: &str) -> PathBuf {
    let mut s = stem.as_os_str().to_owned();
    s.push(".");
    s.push(ext);
    PathBuf::from(s)
}

/// Draw `p` to `<stem>.svg` and `<stem>.png`, each atomically (`crate::plot::draw_atomic`).
pub(crate) fn write<P: Picture>(p: &P, stem: &Path) -> Result<PictureFiles> {
    crate::plot::register_font();
    let size = p.size();
    let (svg, png) = (with_ext(stem, "svg"), with_ext(stem, "png"));
    crate::plot::draw_atomic(&svg, |tmp| {
        let root = SVGBackend::new(tmp, size).into_drawing_area();
        p.draw(&root)?;
        root.present().map_err(err)
    })
    .map_err(|e| anyhow::anyhow!("drawing {}: {e}", svg.display()))?;
    crate::plot::draw_atomic(&png, |tmp| {
        let root = BitMapBackend::new(tmp, size).into_drawing_area();
        p.draw(&root)?;
        root.present().map_err(err)
    })
    .map_err(|e| anyhow::anyhow!("drawing {}: {e}", png.display()))?;
    Ok(PictureFiles { svg, png, size })
}

/// Width and height of a PNG file [px] from its IHDR chunk (`None` if it is not a PNG).
pub fn png_size(path: &Path) -> Option<(u32, u32)> {
    let b = std::fs::read(path).ok()?;
    if b.len() < 24 || &b[..8] != b"\x89PNG\r\n\x1a\n" || &b[12..16] != b"IHDR" {
        return None;
    }
    let be = |i: usize| u32::from_be_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]]);
    Some((be(16), be(20)))
}

/// Viridis colour map (perceptually uniform, readable in grey and by most colour-blind readers), t in [0, 1];
/// non-finite t is grey.
pub fn viridis(t: f64) -> RGBColor {
    const STOPS: [(f64, f64, f64); 9] = [
        (68.0, 1.0, 84.0),
        (71.0, 44.0, 122.0),
        (59.0, 81.0, 139.0),
        (44.0, 113.0, 142.0),
        (33.0, 144.0, 141.0),
        (39.0, 173.0, 129.0),
        (92.0, 200.0, 99.0),
        (170.0, 220.0, 50.0),
        (253.0, 231.0, 37.0),
    ];
    if !t.is_finite() {
        return RGBColor(160, 160, 160);
    }
    let x = t.clamp(0.0, 1.0) * (STOPS.len() - 1) as f64;
    let i = (x.floor() as usize).min(STOPS.len() - 2);
    let f = x - i as f64;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    let m = |p: f64, q: f64| (p + f * (q - p)).round().clamp(0.0, 255.0) as u8;
    RGBColor(m(a.0, b.0), m(a.1, b.1), m(a.2, b.2))
}

/// A vertical colour bar for values `lo..hi` with its label (quantity and unit) on the right.
pub(crate) fn colour_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    lo: f64,
    hi: f64,
    label: &str,
) -> DrawResult {
    let (lo, hi) = if hi > lo { (lo, hi) } else { (lo, lo + 1.0) };
    let mut chart = ChartBuilder::on(area)
        .margin_top(45)
        .margin_bottom(55)
        .margin_left(8)
        .margin_right(30)
        .set_label_area_size(LabelAreaPosition::Right, 90)
        .build_cartesian_2d(0.0..1.0, lo..hi)
        .map_err(err)?;
    let n = 128;
    chart
        .draw_series((0..n).map(|i| {
            let a = lo + (hi - lo) * i as f64 / n as f64;
            let b = lo + (hi - lo) * (i + 1) as f64 / n as f64;
            Rectangle::new(
                [(0.0, a), (1.0, b)],
                viridis((i as f64 + 0.5) / n as f64).filled(),
            )
        }))
        .map_err(err)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_labels(6)
        .y_desc(label)
        .label_style((FONT, 14))
        .axis_desc_style((FONT, 16))
        .draw()
        .map_err(err)
}

/// A length unit that puts `max_m` between 1 and 1000: (name, factor from metres).
pub fn length_unit(max_m: f64) -> (&'static str, f64) {
    for (u, f) in [("m", 1.0), ("mm", 1e3), ("µm", 1e6), ("nm", 1e9)] {
        if max_m * f >= 1.0 {
            return (u, f);
        }
    }
    ("pm", 1e12)
}

/// Ranges around `x` and `y` with equal units per pixel on a `w` × `h` px plotting area.
pub(crate) fn equal_aspect(
    x: (f64, f64),
    y: (f64, f64),
    w: f64,
    h: f64,
) -> ((f64, f64), (f64, f64)) {
    let (dx, dy) = ((x.1 - x.0).max(1e-12), (y.1 - y.0).max(1e-12));
    let s = (dx / w).max(dy / h);
    let (cx, cy) = (0.5 * (x.0 + x.1), 0.5 * (y.0 + y.1));
    (
        (cx - 0.5 * s * w, cx + 0.5 * s * w),
        (cy - 0.5 * s * h, cy + 0.5 * s * h),
    )
}

/// Where the picture tests write, so their output can be looked at after `cargo test`
/// (`target/test-pictures/`).
#[cfg(test)]
pub(crate) fn test_dir() -> PathBuf {
    let d = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/test-pictures");
    let _ = std::fs::create_dir_all(&d);
    d
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn units_colours_and_extensions() {
        assert_eq!(length_unit(2e-4).0, "µm");
        assert_eq!(length_unit(0.02).0, "mm");
        assert_eq!(viridis(0.0), RGBColor(68, 1, 84));
        assert_eq!(viridis(1.0), RGBColor(253, 231, 37));
        assert_eq!(viridis(f64::NAN), RGBColor(160, 160, 160));
        assert_eq!(
            with_ext(Path::new("o/forces_0.5ms"), "png"),
            PathBuf::from("o/forces_0.5ms.png")
        );
        let ((x0, x1), (y0, y1)) = equal_aspect((0.0, 2.0), (0.0, 0.5), 400.0, 200.0);
        assert!(((x1 - x0) / 400.0 - (y1 - y0) / 200.0).abs() < 1e-12);
    }
}
