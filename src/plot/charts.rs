//! Generic charts, each written as SVG and PNG: multi-series lines, overlaid histograms, and scatter plots with
//! labelled highlights (Pareto fronts with their anchors). Axis labels must carry a unit in square brackets
//! ("draft [N]", "fraction [-]"): a chart without units is refused.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;
use thiserror::Error;

use super::register_font;

pub(super) const FONT: &str = "sans-serif";

/// Why a chart could not be drawn.
#[derive(Debug, Error)]
pub enum ChartError {
    /// An axis label lacks a unit in square brackets.
    #[error("axis label {label:?} has no unit: write it as \"quantity [unit]\" (\"[-]\" if dimensionless)")]
    LabelWithoutUnit { label: String },
    /// Nothing finite to plot.
    #[error("{what}: no finite data to plot")]
    NoData { what: &'static str },
    /// A parameter outside its range.
    #[error("{name} = {value} is outside the allowed range {allowed}")]
    OutOfRange {
        name: &'static str,
        value: f64,
        allowed: &'static str,
    },
    /// plotters failed (usually writing the file: missing folder, no permission).
    #[error("drawing {path}: {message}")]
    Draw { path: PathBuf, message: String },
}

/// The two files a chart was written to.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ChartFiles {
    /// Vector version.
    pub svg: PathBuf,
    /// Raster version.
    pub png: PathBuf,
}

/// One named line or point set.
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    /// Legend entry.
    pub name: String,
    /// (x, y) points in plot order; non-finite points are skipped.
    pub points: Vec<(f64, f64)>,
}

/// Several lines sharing axes (e.g. draft vs distance per bottom).
#[derive(Clone, Debug, PartialEq)]
pub struct LineChart {
    /// Caption.
    pub title: String,
    /// X axis label with unit.
    pub x_label: String,
    /// Y axis label with unit.
    pub y_label: String,
    /// The lines.
    pub series: Vec<Series>,
}

/// One data set of a histogram.
#[derive(Clone, Debug, PartialEq)]
pub struct HistogramData {
    /// Legend entry.
    pub name: String,
    /// Samples (e.g. particle x positions); non-finite ones are skipped.
    pub values: Vec<f64>,
    /// Weight per sample (e.g. particle mass); `None` counts each sample once.
    pub weights: Option<Vec<f64>>,
}

/// Overlaid histograms on shared bins (e.g. a layer's particle positions before and after ploughing).
#[derive(Clone, Debug, PartialEq)]
pub struct HistogramChart {
    /// Caption.
    pub title: String,
    /// X axis label with unit.
    pub x_label: String,
    /// Y axis label with unit (e.g. "mass fraction [-]" when normalised).
    pub y_label: String,
    /// Number of bins, ≥ 1.
    pub bins: usize,
    /// Bin range; `None` spans all finite samples.
    pub range: Option<(f64, f64)>,
    /// Divide each data set by its total weight (bars become fractions).
    pub normalise: bool,
    /// The data sets.
    pub data: Vec<HistogramData>,
}

/// A point marked and labelled on a scatter chart.
#[derive(Clone, Debug, PartialEq)]
pub struct LabelledPoint {
    /// Position.
    pub x: f64,
    /// Position.
    pub y: f64,
    /// Text drawn beside it.
    pub label: String,
    /// Standard errors (x, y) drawn as ± bars; `None`: no bars.
    pub err: Option<(f64, f64)>,
}

/// Scatter of evaluated points with an optional front line and highlighted, labelled points.
#[derive(Clone, Debug, PartialEq)]
pub struct ScatterChart {
    /// Caption.
    pub title: String,
    /// X axis label with unit.
    pub x_label: String,
    /// Y axis label with unit.
    pub y_label: String,
    /// All points.
    pub points: Series,
    /// Standard errors (x, y) of `points`, same order, drawn as ± bars (empty, or `None` for a point: no
    /// bars).
    pub point_errors: Vec<Option<(f64, f64)>>,
    /// A line through these points, drawn in x order (e.g. the Pareto front).
    pub front: Option<Series>,
    /// Highlighted points (e.g. the literature and modified anchors).
    pub highlighted: Vec<LabelledPoint>,
}

/// Image size in pixels of every chart.
const SIZE: (u32, u32) = (900, 600);

fn check_label(label: &str) -> Result<(), ChartError> {
    match (label.find('['), label.rfind(']')) {
        (Some(a), Some(b)) if b > a + 1 => Ok(()),
        _ => Err(ChartError::LabelWithoutUnit {
            label: label.to_string(),
        }),
    }
}

/// A padded (lo, hi) range of `v`; a single value gets ±max(1 %·|v|, 1e-9).
fn span(v: impl Iterator<Item = f64>, what: &'static str) -> Result<(f64, f64), ChartError> {
    let (lo, hi) = v
        .filter(|x| x.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(x), b.max(x))
        });
    if lo > hi {
        return Err(ChartError::NoData { what });
    }
    let pad = if hi > lo {
        0.05 * (hi - lo)
    } else {
        (0.01 * lo.abs()).max(1e-9)
    };
    Ok((lo - pad, hi + pad))
}

type DrawResult = Result<(), String>;

pub(super) fn err<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// A chart that can draw itself on any plotters backend.
trait Drawable {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult;
}

/// Draw `chart` to `<stem>.svg` and `<stem>.png`.
fn write_both<C: Drawable>(chart: &C, stem: &Path) -> Result<ChartFiles, ChartError> {
    register_font();
    let svg = stem.with_extension("svg");
    let png = stem.with_extension("png");
    let wrap = |path: &Path| {
        let path = path.to_path_buf();
        move |message: String| ChartError::Draw { path, message }
    };
    super::draw_atomic(&svg, |tmp| {
        let root = SVGBackend::new(tmp, SIZE).into_drawing_area();
        chart.draw(&root)?;
        root.present().map_err(err)
    })
    .map_err(wrap(&svg))?;
    super::draw_atomic(&png, |tmp| {
        let root = BitMapBackend::new(tmp, SIZE).into_drawing_area();
        chart.draw(&root)?;
        root.present().map_err(err)
    })
    .map_err(wrap(&png))?;
    Ok(ChartFiles { svg, png })
}

fn finite(p: &(f64, f64)) -> bool {
    p.0.is_finite() && p.1.is_finite()
}

impl Drawable for LineChart {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        root.fill(&WHITE).map_err(err)?;
        let pts = || {
            self.series
                .iter()
                .flat_map(|s| s.points.iter())
                .filter(|p| finite(p))
        };
        let (x0, x1) = span(pts().map(|p| p.0), "line chart").map_err(err)?;
        let (y0, y1) = span(pts().map(|p| p.1), "line chart").map_err(err)?;
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, (FONT, 24))
            .margin(15)
            .x_label_area_size(50)
            .y_label_area_size(70)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc(&self.x_label)
            .y_desc(&self.y_label)
            .label_style((FONT, 15))
            .axis_desc_style((FONT, 18))
            .draw()
            .map_err(err)?;
        for (i, s) in self.series.iter().enumerate() {
            let color = Palette99::pick(i).to_rgba();
            chart
                .draw_series(LineSeries::new(
                    s.points.iter().copied().filter(finite),
                    color.stroke_width(2),
                ))
                .map_err(err)?
                .label(&s.name)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                });
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font((FONT, 15))
            .draw()
            .map_err(err)
    }
}

impl HistogramChart {
    /// Bin edges and per-data-set bar heights.
    fn bars(&self) -> Result<(Vec<f64>, Vec<Vec<f64>>), ChartError> {
        if self.bins == 0 || self.bins > 100_000 {
            return Err(ChartError::OutOfRange {
                name: "bins",
                value: self.bins as f64,
                allowed: "[1, 100000]",
            });
        }
        for d in &self.data {
            if let Some(w) = &d.weights {
                if w.len() != d.values.len() {
                    return Err(ChartError::OutOfRange {
                        name: "weights length",
                        value: w.len() as f64,
                        allowed: "equal to the number of values",
                    });
                }
            }
        }
        let (lo, hi) = match self.range {
            Some((lo, hi)) if lo < hi && lo.is_finite() && hi.is_finite() => (lo, hi),
            Some((lo, _)) => {
                return Err(ChartError::OutOfRange {
                    name: "range start",
                    value: lo,
                    allowed: "finite and below the range end",
                })
            }
            None => {
                let (a, b) = span(
                    self.data.iter().flat_map(|d| d.values.iter().copied()),
                    "histogram",
                )?;
                (a, b)
            }
        };
        let h = (hi - lo) / self.bins as f64;
        let edges = (0..=self.bins).map(|i| lo + i as f64 * h).collect();
        let heights = self
            .data
            .iter()
            .map(|d| {
                let mut bars = vec![0.0; self.bins];
                let mut total = 0.0;
                for (k, &v) in d.values.iter().enumerate() {
                    let w = d.weights.as_ref().map_or(1.0, |w| w[k]);
                    if !v.is_finite() || !w.is_finite() {
                        continue;
                    }
                    total += w;
                    if v >= lo && v <= hi {
                        bars[(((v - lo) / h) as usize).min(self.bins - 1)] += w;
                    }
                }
                if self.normalise && total > 0.0 {
                    bars.iter_mut().for_each(|b| *b /= total);
                }
                bars
            })
            .collect();
        Ok((edges, heights))
    }
}

impl Drawable for HistogramChart {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        root.fill(&WHITE).map_err(err)?;
        let (edges, heights) = self.bars().map_err(err)?;
        let top = heights.iter().flatten().fold(0.0f64, |a, &b| a.max(b));
        let top = if top > 0.0 { 1.08 * top } else { 1.0 };
        let (x0, x1) = (edges[0], edges[edges.len() - 1]);
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, (FONT, 24))
            .margin(15)
            .x_label_area_size(50)
            .y_label_area_size(70)
            .build_cartesian_2d(x0..x1, 0.0..top)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc(&self.x_label)
            .y_desc(&self.y_label)
            .label_style((FONT, 15))
            .axis_desc_style((FONT, 18))
            .draw()
            .map_err(err)?;
        for (i, (d, bars)) in self.data.iter().zip(&heights).enumerate() {
            let color = Palette99::pick(i).to_rgba();
            chart
                .draw_series(bars.iter().enumerate().map(|(k, &b)| {
                    Rectangle::new(
                        [(edges[k], 0.0), (edges[k + 1], b)],
                        color.mix(0.25).filled(),
                    )
                }))
                .map_err(err)?;
            // Step outline so overlapping sets stay readable.
            let outline = bars
                .iter()
                .enumerate()
                .flat_map(|(k, &b)| [(edges[k], b), (edges[k + 1], b)]);
            chart
                .draw_series(LineSeries::new(outline, color.stroke_width(2)))
                .map_err(err)?
                .label(&d.name)
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 6), (x + 20, y + 6)], color.mix(0.5).filled())
                });
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font((FONT, 15))
            .draw()
            .map_err(err)
    }
}

impl ScatterChart {
    /// Every finite point with finite error bars: ((x, y), (ex, ey)).
    fn error_bars(&self) -> Vec<((f64, f64), (f64, f64))> {
        let of_points = self
            .points
            .points
            .iter()
            .zip(&self.point_errors)
            .filter_map(|(p, e)| Some((*p, (*e)?)));
        let of_marked = self
            .highlighted
            .iter()
            .filter_map(|p| Some(((p.x, p.y), p.err?)));
        of_points
            .chain(of_marked)
            .filter(|(p, e)| finite(p) && finite(e) && e.0 >= 0.0 && e.1 >= 0.0)
            .collect()
    }
}

impl Drawable for ScatterChart {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        root.fill(&WHITE).map_err(err)?;
        let front = self.front.iter().flat_map(|s| s.points.iter().copied());
        let marked = self.highlighted.iter().map(|p| (p.x, p.y));
        let bars = self.error_bars();
        let ends = bars
            .iter()
            .flat_map(|(p, (ex, ey))| [(p.0 - ex, p.1 - ey), (p.0 + ex, p.1 + ey)]);
        let all: Vec<(f64, f64)> = self
            .points
            .points
            .iter()
            .copied()
            .chain(front)
            .chain(marked)
            .chain(ends)
            .filter(finite)
            .collect();
        let (x0, x1) = span(all.iter().map(|p| p.0), "scatter chart").map_err(err)?;
        let (y0, y1) = span(all.iter().map(|p| p.1), "scatter chart").map_err(err)?;
        // Headroom above the highest point for the legend (upper right), so no marked point hides under it.
        let y1 = y1 + 0.25 * (y1 - y0);
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, (FONT, 24))
            .margin(15)
            .x_label_area_size(50)
            .y_label_area_size(70)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc(&self.x_label)
            .y_desc(&self.y_label)
            .label_style((FONT, 15))
            .axis_desc_style((FONT, 18))
            .draw()
            .map_err(err)?;
        let grey = RGBColor(110, 110, 110).to_rgba();
        let bar = |&((x, y), (ex, ey)): &((f64, f64), (f64, f64))| {
            [
                PathElement::new(vec![(x - ex, y), (x + ex, y)], grey.stroke_width(1)),
                PathElement::new(vec![(x, y - ey), (x, y + ey)], grey.stroke_width(1)),
            ]
        };
        chart.draw_series(bars.iter().flat_map(bar)).map_err(err)?;
        chart
            .draw_series(
                self.points
                    .points
                    .iter()
                    .copied()
                    .filter(finite)
                    .map(|p| Circle::new(p, 3, grey.filled())),
            )
            .map_err(err)?
            .label(&self.points.name)
            .legend(move |(x, y)| Circle::new((x + 10, y), 3, grey.filled()));
        if let Some(f) = &self.front {
            let mut pts: Vec<(f64, f64)> = f.points.iter().copied().filter(finite).collect();
            pts.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
            let blue = Palette99::pick(0).to_rgba();
            chart
                .draw_series(LineSeries::new(pts, blue.stroke_width(2)))
                .map_err(err)?
                .label(&f.name)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], blue.stroke_width(2))
                });
        }
        chart
            .draw_series(
                self.highlighted
                    .iter()
                    .filter(|p| finite(&(p.x, p.y)))
                    .map(|p| {
                        EmptyElement::at((p.x, p.y))
                            + Circle::new((0, 0), 7, RED.filled())
                            + Text::new(p.label.clone(), (10, -18), (FONT, 16).into_font())
                    }),
            )
            .map_err(err)?;
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font((FONT, 15))
            .draw()
            .map_err(err)
    }
}

/// Write a multi-series line chart to `<stem>.svg` and `<stem>.png`.
pub fn line_chart(chart: &LineChart, stem: &Path) -> Result<ChartFiles, ChartError> {
    check_label(&chart.x_label)?;
    check_label(&chart.y_label)?;
    let pts = chart.series.iter().flat_map(|s| s.points.iter());
    span(pts.filter(|p| finite(p)).map(|p| p.0), "line chart")?;
    write_both(chart, stem)
}

/// Write overlaid histograms to `<stem>.svg` and `<stem>.png`.
pub fn histogram_chart(chart: &HistogramChart, stem: &Path) -> Result<ChartFiles, ChartError> {
    check_label(&chart.x_label)?;
    check_label(&chart.y_label)?;
    chart.bars()?; // validate before touching files
    write_both(chart, stem)
}

/// Write a scatter chart with front and labelled highlights to `<stem>.svg` and `<stem>.png`.
pub fn scatter_chart(chart: &ScatterChart, stem: &Path) -> Result<ChartFiles, ChartError> {
    check_label(&chart.x_label)?;
    check_label(&chart.y_label)?;
    let pts = chart.points.points.iter();
    span(pts.filter(|p| finite(p)).map(|p| p.0), "scatter chart")?;
    write_both(chart, stem)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check_files(f: &ChartFiles, texts: &[&str]) {
        let svg = std::fs::read_to_string(&f.svg).unwrap();
        for t in texts {
            assert!(svg.contains(t), "SVG lacks {t:?}");
        }
        let png = std::fs::read(&f.png).unwrap();
        assert!(
            png.len() > 1000 && png.starts_with(b"\x89PNG"),
            "PNG size {}",
            png.len()
        );
        // For a look at the images: MBOPT_KEEP_CHARTS=DIR cargo test --lib plot::charts
        if let Ok(keep) = std::env::var("MBOPT_KEEP_CHARTS") {
            for p in [&f.svg, &f.png] {
                std::fs::copy(p, Path::new(&keep).join(p.file_name().unwrap())).unwrap();
            }
        }
    }

    #[test]
    fn line_chart_writes_svg_and_png_with_labels() {
        let dir = tempfile::tempdir().unwrap();
        let series = ["right", "centre", "left"]
            .iter()
            .enumerate()
            .map(|(k, n)| Series {
                name: format!("{n} bottom"),
                points: (0..200)
                    .map(|i| {
                        (
                            i as f64 * 0.015,
                            -(100.0 - 20.0 * k as f64) * (1.0 - (-(i as f64) / 30.0).exp()),
                        )
                    })
                    .collect(),
            })
            .collect();
        let c = LineChart {
            title: "Draft vs travel".into(),
            x_label: "travel [m]".into(),
            y_label: "draft F_y [N]".into(),
            series,
        };
        let f = line_chart(&c, &dir.path().join("draft")).unwrap();
        check_files(
            &f,
            &[
                "travel [m]",
                "draft F_y [N]",
                "centre bottom",
                "Draft vs travel",
            ],
        );
    }

    #[test]
    fn histogram_overlay_writes_both_and_normalises() {
        let dir = tempfile::tempdir().unwrap();
        let before: Vec<f64> = (0..1000)
            .map(|i| 0.2 + 0.0625 * (i as f64 / 1000.0))
            .collect();
        let after: Vec<f64> = before.iter().map(|x| x + 0.05).collect();
        let c = HistogramChart {
            title: "Top layer, lateral".into(),
            x_label: "x [m]".into(),
            y_label: "mass fraction [-]".into(),
            bins: 20,
            range: None,
            normalise: true,
            data: vec![
                HistogramData {
                    name: "before".into(),
                    values: before,
                    weights: Some(vec![2e-4; 1000]),
                },
                HistogramData {
                    name: "after".into(),
                    values: after,
                    weights: None,
                },
            ],
        };
        // Normalised bars of each set sum to 1 (all samples inside the automatic range).
        let (_, bars) = c.bars().unwrap();
        for b in &bars {
            assert!((b.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        }
        let f = histogram_chart(&c, &dir.path().join("hist")).unwrap();
        check_files(&f, &["x [m]", "mass fraction [-]", "before", "after"]);
    }

    #[test]
    fn scatter_marks_and_labels_anchors() {
        let dir = tempfile::tempdir().unwrap();
        let pts: Vec<(f64, f64)> = (0..50)
            .map(|i| (60.0 + i as f64, 0.6 + 0.02 * ((i * 7) % 13) as f64))
            .collect();
        let c = ScatterChart {
            title: "Pareto front".into(),
            x_label: "|draft| [N]".into(),
            y_label: "inversion index [-]".into(),
            points: Series {
                name: "evaluated".into(),
                points: pts.clone(),
            },
            point_errors: Vec::new(),
            front: Some(Series {
                name: "front".into(),
                points: pts[..5].to_vec(),
            }),
            highlighted: vec![
                LabelledPoint {
                    x: 72.2,
                    y: 0.65,
                    label: "literature".into(),
                    err: None,
                },
                LabelledPoint {
                    x: 74.3,
                    y: 0.80,
                    label: "modified".into(),
                    err: None,
                },
            ],
        };
        let f = scatter_chart(&c, &dir.path().join("pareto")).unwrap();
        check_files(
            &f,
            &[
                "|draft| [N]",
                "inversion index [-]",
                "literature",
                "modified",
            ],
        );
        // With standard errors on every point but one (None) and on both anchors: two bars (x and y) each,
        // and the axes widened to hold the bars' ends.
        let mut e = c.clone();
        e.point_errors = (0..50).map(|i| (i != 3).then_some((1.5, 0.1))).collect();
        for p in &mut e.highlighted {
            p.err = Some((2.0, 0.2));
        }
        assert_eq!(e.error_bars().len(), 49 + 2);
        let g = scatter_chart(&e, &dir.path().join("pareto_err")).unwrap();
        let lines = |p: &std::path::Path| {
            std::fs::read_to_string(p)
                .unwrap()
                .matches("<polyline")
                .count()
        };
        assert_eq!(lines(&g.svg) - lines(&f.svg), 2 * 51);
    }

    #[test]
    fn refuses_unitless_labels_and_empty_data() {
        let dir = tempfile::tempdir().unwrap();
        let mut c = LineChart {
            title: "t".into(),
            x_label: "travel".into(),
            y_label: "draft [N]".into(),
            series: vec![],
        };
        assert!(matches!(
            line_chart(&c, &dir.path().join("a")),
            Err(ChartError::LabelWithoutUnit { .. })
        ));
        c.x_label = "travel [m]".into();
        assert!(matches!(
            line_chart(&c, &dir.path().join("b")),
            Err(ChartError::NoData { .. })
        ));
        // Missing folders are created; a folder that cannot be (its parent is a file) is a draw error.
        let blocker = dir.path().join("file");
        std::fs::write(&blocker, "").unwrap();
        let missing = blocker.join("c");
        c.series = vec![Series {
            name: "s".into(),
            points: vec![(0.0, 1.0), (1.0, 2.0)],
        }];
        assert!(matches!(
            line_chart(&c, &missing),
            Err(ChartError::Draw { .. })
        ));
    }
}
