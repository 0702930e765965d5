//! A grid of small charts sharing one image: points with error bars joined by lines, optional log axes.
//! Used for "each metric against wall time" (`mbopt fidelity`), where one chart per metric would scatter the
//! picture over many files.

use super::charts::{err, FONT};
use super::register_font;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// A point with a symmetric error bar and a label drawn beside it.
#[derive(Clone, Debug)]
pub struct ErrPoint {
    pub x: f64,
    pub y: f64,
    pub err: f64,
    pub label: String,
}

/// A named series of points (joined in the given order).
#[derive(Clone, Debug)]
pub struct ErrSeries {
    pub name: String,
    pub points: Vec<ErrPoint>,
}

/// One small chart.
#[derive(Clone, Debug)]
pub struct Panel {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub log_x: bool,
    /// Log y axis (points and bar ends ≤ 0 are left out of its range).
    pub log_y: bool,
    pub series: Vec<ErrSeries>,
}

/// The whole grid.
#[derive(Clone, Debug)]
pub struct PanelChart {
    pub title: String,
    pub panels: Vec<Panel>,
}

fn finite(p: &ErrPoint) -> bool {
    p.x.is_finite() && p.y.is_finite() && p.err.is_finite()
}

/// Padded (lo, hi) of values; log axes pad by a factor.
fn span(v: &[f64], log: bool) -> Option<(f64, f64)> {
    let (lo, hi) = v
        .iter()
        .filter(|x| x.is_finite() && (!log || **x > 0.0))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    if lo > hi {
        return None;
    }
    if log {
        return Some((lo / 1.5, hi * 1.5));
    }
    let pad = if hi > lo {
        0.08 * (hi - lo)
    } else {
        (0.05 * lo.abs()).max(1e-9)
    };
    Some((lo - pad, hi + pad))
}

/// A tick label with at most 3 decimals, or 3 significant digits beyond [1e-3, 1e4) (log axes otherwise
/// print float noise).
fn tick(v: f64) -> String {
    if v != 0.0 && !(1e-3..1e4).contains(&v.abs()) {
        return format!("{v:.2e}");
    }
    let t = format!("{v:.3}");
    let t = t.trim_end_matches('0').trim_end_matches('.');
    if t.is_empty() || t == "-" {
        "0".into()
    } else {
        t.into()
    }
}

fn draw_panel<DB: DrawingBackend>(p: &Panel, area: &DrawingArea<DB, Shift>) -> Result<(), String> {
    let pts: Vec<&ErrPoint> = p
        .series
        .iter()
        .flat_map(|s| s.points.iter())
        .filter(|q| finite(q))
        .collect();
    let xs: Vec<f64> = pts.iter().map(|q| q.x).collect();
    let ys: Vec<f64> = pts
        .iter()
        .flat_map(|q| [q.y - q.err, q.y + q.err])
        .collect();
    let (Some((x0, x1)), Some((y0, y1))) = (span(&xs, p.log_x), span(&ys, p.log_y)) else {
        return Ok(());
    };
    let mut b = ChartBuilder::on(area);
    b.caption(&p.title, (FONT, 16))
        .margin(8)
        .x_label_area_size(35)
        .y_label_area_size(55);
    macro_rules! body {
        ($chart:expr) => {{
            let mut chart = $chart;
            chart
                .configure_mesh()
                .x_labels(4)
                .y_label_formatter(&|v: &f64| tick(*v))
                .x_desc(&p.x_label)
                .y_desc(&p.y_label)
                .label_style((FONT, 11))
                .axis_desc_style((FONT, 12))
                .draw()
                .map_err(err)?;
            for (i, s) in p.series.iter().enumerate() {
                let color = Palette99::pick(i).to_rgba();
                let good: Vec<&ErrPoint> = s.points.iter().filter(|q| finite(q)).collect();
                chart
                    .draw_series(LineSeries::new(
                        good.iter().map(|q| (q.x, q.y)),
                        color.stroke_width(2),
                    ))
                    .map_err(err)?
                    .label(&s.name)
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                    });
                chart
                    .draw_series(good.iter().map(|q| {
                        PathElement::new(
                            vec![(q.x, q.y - q.err), (q.x, q.y + q.err)],
                            color.stroke_width(2),
                        )
                    }))
                    .map_err(err)?;
                chart
                    .draw_series(
                        good.iter()
                            .map(|q| Circle::new((q.x, q.y), 4, color.filled())),
                    )
                    .map_err(err)?;
                if i == 0 {
                    chart
                        .draw_series(good.iter().map(|q| {
                            EmptyElement::at((q.x, q.y))
                                + Text::new(q.label.clone(), (6, -14), (FONT, 11).into_font())
                        }))
                        .map_err(err)?;
                }
            }
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .background_style(WHITE.mix(0.6))
                .border_style(BLACK)
                .label_font((FONT, 11))
                .draw()
                .map_err(err)?;
        }};
    }
    match (p.log_x, p.log_y) {
        (true, true) => body!(b
            .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
            .map_err(err)?),
        (true, false) => body!(b
            .build_cartesian_2d((x0..x1).log_scale(), y0..y1)
            .map_err(err)?),
        (false, true) => body!(b
            .build_cartesian_2d(x0..x1, (y0..y1).log_scale())
            .map_err(err)?),
        (false, false) => body!(b.build_cartesian_2d(x0..x1, y0..y1).map_err(err)?),
    }
    Ok(())
}

fn draw<DB: DrawingBackend>(c: &PanelChart, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
    root.fill(&WHITE).map_err(err)?;
    let root = root.titled(&c.title, (FONT, 22)).map_err(err)?;
    let n = c.panels.len().max(1);
    let cols = (n as f64).sqrt().ceil() as usize;
    let rows = n.div_ceil(cols);
    let areas = root.split_evenly((rows, cols));
    for (p, a) in c.panels.iter().zip(areas.iter()) {
        draw_panel(p, a)?;
    }
    Ok(())
}

/// Write the grid to `<stem>.svg` and `<stem>.png`; returns both paths.
pub fn panel_chart(c: &PanelChart, stem: &Path) -> Result<(PathBuf, PathBuf), String> {
    for p in &c.panels {
        for l in [&p.x_label, &p.y_label] {
            if !(l.contains('[') && l.contains(']')) {
                return Err(format!("axis label {l:?} has no unit in [brackets]"));
            }
        }
    }
    register_font();
    let n = c.panels.len().max(1);
    let cols = (n as f64).sqrt().ceil() as u32;
    let rows = (n as u32).div_ceil(cols);
    // A lone panel gets a figure's size, so that it and the chart's title are readable.
    let size = if n == 1 {
        (960, 600)
    } else {
        (420 * cols, 320 * rows + 40)
    };
    let svg = stem.with_extension("svg");
    let png = stem.with_extension("png");
    super::draw_atomic(&svg, |tmp| {
        let root = SVGBackend::new(tmp, size).into_drawing_area();
        draw(c, &root)?;
        root.present().map_err(err)
    })
    .map_err(|e| format!("{}: {e}", svg.display()))?;
    super::draw_atomic(&png, |tmp| {
        let root = BitMapBackend::new(tmp, size).into_drawing_area();
        draw(c, &root)?;
        root.present().map_err(err)
    })
    .map_err(|e| format!("{}: {e}", png.display()))?;
    Ok((svg, png))
}
