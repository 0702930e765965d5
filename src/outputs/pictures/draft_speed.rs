//! Draft against speed, ours beside the paper's: one colour per bottom, one line style and marker per
//! design (literature solid ●, modified dashed ▲), error bars of ± one standard error on ours, the paper's
//! values (its Table 4) as open markers, and a note when the model scales or the magnitudes differ.

use super::{err, write, DrawResult, Picture, PictureFiles, BOTTOM_COLOURS, FONT};
use anyhow::Result;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// Pixel size of the picture.
pub const SIZE: (u32, u32) = (1000, 700);

/// One design's drafts: ours per speed and bottom (mean, standard error) and the paper's.
pub struct DesignDrafts {
    pub name: String,
    /// (speed [m/s], per bottom (mean [N], standard error [N])).
    pub ours: Vec<(f64, [(f64, f64); 3])>,
    /// (speed [m/s], per bottom [N]).
    pub paper: Vec<(f64, [f64; 3])>,
}

/// The picture: two designs (literature first, modified second).
pub struct DraftVsSpeed {
    pub title: String,
    pub designs: Vec<DesignDrafts>,
    /// Printed under the chart (empty: none).
    pub notes: Vec<String>,
}

impl DraftVsSpeed {
    /// The notes the data call for: a model scale other than the paper's 1/4, and drafts whose magnitude is
    /// off the paper's by more than a factor of two.
    pub fn notes_for(scales: &[f64], fidelity: &str, designs: &[DesignDrafts]) -> Vec<String> {
        let mut notes = Vec::new();
        if scales.iter().any(|s| (s - 0.25).abs() > 1e-9) {
            notes.push(format!(
                "Note: mbopt's designs are at model scale {scales:?}, the paper's at 1/4: the forces are not \
                 comparable one to one."
            ));
        }
        let mean_abs = |v: Vec<f64>| v.iter().map(|x| x.abs()).sum::<f64>() / v.len().max(1) as f64;
        let ours = mean_abs(
            designs
                .iter()
                .flat_map(|d| d.ours.iter().flat_map(|(_, b)| b.map(|x| x.0)))
                .collect(),
        );
        let paper = mean_abs(
            designs
                .iter()
                .flat_map(|d| d.paper.iter().flat_map(|(_, b)| *b))
                .collect(),
        );
        if paper > 0.0 && ours > 0.0 && !(0.5..=2.0).contains(&(ours / paper)) {
            notes.push(format!(
                "Note: mbopt's drafts are {:.2} × the paper's on average at fidelity `{fidelity}` (bed, particles \
                 and time step differ from the paper's); compare the trends and the design difference.",
                ours / paper
            ));
        }
        notes
    }
}

/// `text` broken into lines of at most `width` characters (at spaces).
fn wrap(text: &str, width: usize) -> Vec<String> {
    let mut lines = vec![String::new()];
    for word in text.split_whitespace() {
        let last = lines.last_mut().expect("one line at least");
        if !last.is_empty() && last.chars().count() + 1 + word.chars().count() > width {
            lines.push(word.to_string());
        } else {
            if !last.is_empty() {
                last.push(' ');
            }
            last.push_str(word);
        }
    }
    lines
}

/// An open triangle (plotters' `TriangleMarker` is always filled), pixel offsets around its point.
fn open_triangle(size: i32) -> Vec<(i32, i32)> {
    let h = size * 87 / 100;
    vec![(0, -size), (-h, size / 2), (h, size / 2), (0, -size)]
}

impl Picture for DraftVsSpeed {
    fn size(&self) -> (u32, u32) {
        SIZE
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        root.fill(&WHITE).map_err(err)?;
        let (_, h) = root.dim_in_pixel();
        let lines: Vec<String> = self.notes.iter().flat_map(|n| wrap(n, 110)).collect();
        let foot_h = 22 * lines.len() as i32 + 8;
        let (main, foot) = root.split_vertically(h as i32 - foot_h);
        let xs: Vec<f64> = self
            .designs
            .iter()
            .flat_map(|d| {
                d.ours
                    .iter()
                    .map(|p| p.0)
                    .chain(d.paper.iter().map(|p| p.0))
            })
            .collect();
        let ys: Vec<f64> = self
            .designs
            .iter()
            .flat_map(|d| {
                d.ours
                    .iter()
                    .flat_map(|(_, b)| b.iter().flat_map(|(m, e)| [m - e, m + e]))
                    .chain(d.paper.iter().flat_map(|(_, b)| *b))
                    .collect::<Vec<_>>()
            })
            .filter(|v| v.is_finite())
            .collect();
        let fold = |v: &[f64]| {
            v.iter()
                .fold((f64::MAX, f64::MIN), |(a, b), &x| (a.min(x), b.max(x)))
        };
        let (x0, x1) = fold(&xs);
        let (y0, y1) = fold(&ys);
        if x0 > x1 || y0 > y1 {
            return Err("draft vs speed: no data".into());
        }
        let (px, py) = (0.1 * (x1 - x0).max(0.1), 0.08 * (y1 - y0).max(1e-6));
        // Room below for the legend (drafts are negative: the lowest values are the largest drafts).
        let mut chart = ChartBuilder::on(&main)
            .caption(&self.title, (FONT, 22))
            .margin(15)
            .x_label_area_size(48)
            .y_label_area_size(70)
            .build_cartesian_2d((x0 - px)..(x1 + px), (y0 - 5.0 * py)..(y1 + py))
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("travel speed [m/s]")
            .y_desc("draft Fy, soil on tool [N]")
            .label_style((FONT, 14))
            .axis_desc_style((FONT, 17))
            .draw()
            .map_err(err)?;
        for (k, col) in BOTTOM_COLOURS.iter().enumerate() {
            let col = *col;
            for (d, design) in self.designs.iter().enumerate() {
                let pts: Vec<(f64, f64)> = design.ours.iter().map(|(v, b)| (*v, b[k].0)).collect();
                let style = col.stroke_width(2);
                if d == 0 {
                    chart
                        .draw_series(LineSeries::new(pts.clone(), style))
                        .map_err(err)?;
                } else {
                    chart
                        .draw_series(DashedLineSeries::new(pts.clone(), 10, 6, style))
                        .map_err(err)?;
                }
                // Error bars with caps.
                let dx = 0.012 * (x1 - x0).max(0.1);
                for (v, b) in &design.ours {
                    let (m, e) = b[k];
                    chart
                        .draw_series([
                            PathElement::new(vec![(*v, m - e), (*v, m + e)], col.stroke_width(2)),
                            PathElement::new(
                                vec![(v - dx, m - e), (v + dx, m - e)],
                                col.stroke_width(2),
                            ),
                            PathElement::new(
                                vec![(v - dx, m + e), (v + dx, m + e)],
                                col.stroke_width(2),
                            ),
                        ])
                        .map_err(err)?;
                }
                let paper = design.paper.iter().map(|(v, b)| (*v, b[k]));
                if d == 0 {
                    chart
                        .draw_series(pts.iter().map(|p| Circle::new(*p, 6, col.filled())))
                        .map_err(err)?;
                    chart
                        .draw_series(paper.map(|p| Circle::new(p, 7, col.stroke_width(2))))
                        .map_err(err)?;
                } else {
                    chart
                        .draw_series(pts.iter().map(|p| TriangleMarker::new(*p, 8, col.filled())))
                        .map_err(err)?;
                    chart
                        .draw_series(paper.map(|p| {
                            EmptyElement::at(p)
                                + PathElement::new(open_triangle(9), col.stroke_width(2))
                        }))
                        .map_err(err)?;
                }
            }
        }
        // Legend: bottoms by colour, designs by line and marker, the paper by open markers.
        let names = ["right bottom", "centre bottom", "left bottom"];
        for (k, name) in names.iter().enumerate() {
            let col = BOTTOM_COLOURS[k];
            chart
                .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
                .map_err(err)?
                .label(*name)
                .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 20, y + 6)], col.filled()));
        }
        let grey = RGBColor(60, 60, 60);
        for (d, design) in self.designs.iter().enumerate() {
            let entry = chart
                .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
                .map_err(err)?;
            if d == 0 {
                entry
                    .label(format!("{}: solid line, ● mbopt ± SE", design.name))
                    .legend(move |(x, y)| {
                        EmptyElement::at((x, y))
                            + PathElement::new(vec![(0, 0), (20, 0)], grey.stroke_width(2))
                            + Circle::new((10, 0), 5, grey.filled())
                    });
            } else {
                entry
                    .label(format!("{}: dashed line, ▲ mbopt ± SE", design.name))
                    .legend(move |(x, y)| {
                        EmptyElement::at((x, y))
                            + PathElement::new(vec![(0, 0), (6, 0)], grey.stroke_width(2))
                            + PathElement::new(vec![(14, 0), (20, 0)], grey.stroke_width(2))
                            + TriangleMarker::new((10, 0), 6, grey.filled())
                    });
            }
        }
        chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
            .map_err(err)?
            .label("paper (Table 4): open ○ literature, △ modified")
            .legend(move |(x, y)| {
                EmptyElement::at((x, y))
                    + Circle::new((5, 0), 5, grey.stroke_width(2))
                    + PathElement::new(
                        open_triangle(6)
                            .into_iter()
                            .map(|(x, y)| (x + 16, y))
                            .collect::<Vec<_>>(),
                        grey.stroke_width(2),
                    )
            });
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .label_font((FONT, 14))
            .draw()
            .map_err(err)?;
        for (i, n) in lines.iter().enumerate() {
            foot.draw(&Text::new(
                n.clone(),
                (20, 4 + 22 * i as i32),
                TextStyle::from((FONT, 15).into_font()),
            ))
            .map_err(err)?;
        }
        Ok(())
    }
}

/// Write `<stem>.svg/png`.
pub fn write_draft_vs_speed(p: &DraftVsSpeed, stem: &Path) -> Result<PictureFiles> {
    write(p, stem)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn design(name: &str, f: f64) -> DesignDrafts {
        DesignDrafts {
            name: name.into(),
            ours: [0.5, 0.8, 1.0]
                .iter()
                .map(|v| {
                    (
                        *v,
                        [(-10.0 * f * v, 0.5), (-8.0 * f * v, 0.4), (-6.0 * f, 0.3)],
                    )
                })
                .collect(),
            paper: [0.5, 0.8, 1.0]
                .iter()
                .map(|v| (*v, [-100.0 * v, -80.0 * v, -60.0]))
                .collect(),
        }
    }

    #[test]
    fn draft_vs_speed_is_written_with_its_notes() {
        let designs = vec![design("literature", 1.0), design("modified", 1.1)];
        let notes = DraftVsSpeed::notes_for(&[0.25, 0.25], "tiny", &designs);
        assert_eq!(notes.len(), 1, "{notes:?}");
        assert!(notes[0].contains("× the paper's"));
        assert_eq!(DraftVsSpeed::notes_for(&[0.12], "micro", &designs).len(), 2);
        let p = DraftVsSpeed {
            title: "draft vs speed".into(),
            designs,
            notes,
        };
        let f = write_draft_vs_speed(&p, &super::super::test_dir().join("dvs")).unwrap();
        assert_eq!(super::super::png_size(&f.png), Some(SIZE));
        assert!(std::fs::read_to_string(&f.svg)
            .unwrap()
            .contains("paper (Table 4)"));
    }
}
