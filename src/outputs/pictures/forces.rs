//! Forces on the three bottoms against their travel (draft, lateral, vertical), each bottom's steady window
//! shaded and its mean ± standard error drawn over it (the numbers the result table reports).

use super::{err, write, DrawResult, Picture, PictureFiles, BOTTOM_COLOURS, FONT};
use crate::metrics::steady::SteadyStats;
use anyhow::Result;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// Pixel size of the picture.
pub const SIZE: (u32, u32) = (1100, 1150);

/// One bottom's force record and steady-window statistics.
pub struct BottomForces<'a> {
    pub name: String,
    /// Travel of its front into the bed per sample [m].
    pub travel_m: &'a [f64],
    /// Soil-on-tool force per sample (lateral, draft, vertical) [N].
    pub force_n: &'a [[f64; 3]],
    /// Steady-window statistics of lateral, draft and vertical.
    pub stats: [&'a SteadyStats; 3],
}

/// The picture.
pub struct Forces<'a> {
    pub title: String,
    pub bottoms: Vec<BottomForces<'a>>,
}

fn span(v: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = v
        .filter(|x| x.is_finite())
        .fold((f64::MAX, f64::MIN), |(a, b), x| (a.min(x), b.max(x)));
    if lo > hi {
        return (0.0, 1.0);
    }
    let pad = if hi > lo { 0.06 * (hi - lo) } else { 1.0 };
    (lo - pad, hi + pad)
}

impl Picture for Forces<'_> {
    fn size(&self) -> (u32, u32) {
        SIZE
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        let root = super::titled(root, &self.title)?;
        let rows = root.split_evenly((3, 1));
        let xr = span(self.bottoms.iter().flat_map(|b| b.travel_m.iter().copied()));
        for (area, (c, label)) in
            rows.iter()
                .zip([(1usize, "draft Fy"), (0, "lateral Fx"), (2, "vertical Fz")])
        {
            let yr = span(
                self.bottoms
                    .iter()
                    .flat_map(|b| b.force_n.iter().map(|f| f[c])),
            );
            let mut chart = ChartBuilder::on(area)
                .caption(format!("{label}, soil on tool"), (FONT, 19))
                .margin(10)
                .x_label_area_size(42)
                .y_label_area_size(65)
                .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
                .map_err(err)?;
            chart
                .configure_mesh()
                .x_desc("travel of the bottom's front into the bed [m]")
                .y_desc(format!("{label} [N]"))
                .label_style((FONT, 13))
                .axis_desc_style((FONT, 15))
                .draw()
                .map_err(err)?;
            for (k, b) in self.bottoms.iter().enumerate() {
                let col = BOTTOM_COLOURS[k % 3];
                let st = b.stats[c];
                chart
                    .draw_series([Rectangle::new(
                        [(st.start_m, yr.0), (st.end_m, yr.1)],
                        col.mix(0.08).filled(),
                    )])
                    .map_err(err)?;
            }
            for (k, b) in self.bottoms.iter().enumerate() {
                let col = BOTTOM_COLOURS[k % 3];
                let st = b.stats[c];
                chart
                    .draw_series(LineSeries::new(
                        b.travel_m
                            .iter()
                            .zip(b.force_n)
                            .map(|(t, f)| (*t, f[c]))
                            .filter(|p| p.0.is_finite() && p.1.is_finite()),
                        col.mix(0.75).stroke_width(1),
                    ))
                    .map_err(err)?
                    .label(format!(
                        "{}: {:.2} ± {:.2} N over {:.3} … {:.3} m",
                        b.name, st.mean, st.std_error, st.start_m, st.end_m
                    ))
                    .legend(move |(x, y)| {
                        Rectangle::new([(x, y - 5), (x + 20, y + 5)], col.filled())
                    });
                // Mean ± standard error over the window.
                chart
                    .draw_series([Rectangle::new(
                        [
                            (st.start_m, st.mean - st.std_error),
                            (st.end_m, st.mean + st.std_error),
                        ],
                        col.mix(0.35).filled(),
                    )])
                    .map_err(err)?;
                chart
                    .draw_series(LineSeries::new(
                        [(st.start_m, st.mean), (st.end_m, st.mean)],
                        col.stroke_width(3),
                    ))
                    .map_err(err)?;
            }
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::LowerLeft)
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font((FONT, 14))
                .draw()
                .map_err(err)?;
        }
        Ok(())
    }
}

/// Write `<stem>.svg/png`.
pub fn write_forces(f: &Forces, stem: &Path) -> Result<PictureFiles> {
    write(f, stem)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn forces_picture_is_written_at_its_size() {
        let travel: Vec<f64> = (0..200).map(|i| i as f64 * 0.002).collect();
        let force: Vec<[f64; 3]> = travel
            .iter()
            .map(|t| [-2.0 * t, -30.0 * t.min(0.1) - (t * 50.0).sin(), -5.0])
            .collect();
        let st = SteadyStats {
            start_m: 0.15,
            end_m: 0.3,
            samples: 75,
            mean: -3.0,
            std: 0.7,
            std_error: 0.2,
            naive_std_error: 0.1,
            autocorrelation_time: 1.0,
            batch_size: 5,
            batch_size_ok: true,
            drift: 0.0,
            drift_std_error: 0.1,
            steady: true,
        };
        let f = Forces {
            title: "forces".into(),
            bottoms: ["right", "centre", "left"]
                .iter()
                .map(|n| BottomForces {
                    name: n.to_string(),
                    travel_m: &travel,
                    force_n: &force,
                    stats: [&st, &st, &st],
                })
                .collect(),
        };
        let files = write_forces(&f, &super::super::test_dir().join("forces")).unwrap();
        assert_eq!(super::super::png_size(&files.png), Some(SIZE));
        assert!(std::fs::read_to_string(&files.svg)
            .unwrap()
            .contains("-3.00 ± 0.20 N"));
    }
}
