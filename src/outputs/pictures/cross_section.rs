//! Cross-section of the bed across the three furrows, before and after ploughing: the particles whose
//! settled position lies in the traced stretch, seen along travel, coloured by their initial layer (the
//! top and bottom traced layers of the inversion index, and the rest), with the target slices, the layer
//! interface and the traced bands drawn. The picture that shows inversion.

use super::{equal_aspect, err, write, DrawResult, Picture, PictureFiles, FONT};
use anyhow::Result;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// Pixel size of the picture.
pub const SIZE: (u32, u32) = (1500, 900);

/// Colours of the initial layers: other soil, top traced layer, bottom traced layer.
pub const LAYER_COLOURS: [RGBColor; 3] = [
    RGBColor(200, 200, 200),
    RGBColor(222, 88, 20),
    RGBColor(30, 90, 200),
];

/// A target slice and its bands (bed frame) [m].
#[derive(Clone, Debug)]
pub struct SliceBox {
    pub name: String,
    pub x_left_m: f64,
    pub width_m: f64,
    pub z_bottom_m: f64,
    pub z_top_m: f64,
    pub z_interface_m: f64,
    pub top_band_hi_m: f64,
    pub bottom_band_lo_m: f64,
}

/// Everything the picture needs, in bed order (index = bed particle = frame `tag`).
pub struct CrossSection<'a> {
    pub title: String,
    pub before: &'a [[f64; 3]],
    pub after: &'a [[f64; 3]],
    pub radii: &'a [f64],
    /// Initial layer per bed particle: 0 other, 1 top traced, 2 bottom traced.
    pub layer: &'a [u8],
    /// Travel stretch whose particles are shown (by settled y) [m].
    pub y_range_m: (f64, f64),
    pub bed_width_m: f64,
    pub bed_depth_m: f64,
    pub slices: Vec<SliceBox>,
}

impl CrossSection<'_> {
    fn shown(&self) -> Vec<usize> {
        let (y0, y1) = self.y_range_m;
        let mut idx: Vec<usize> = (0..self.before.len())
            .filter(|&i| self.before[i][1] >= y0 && self.before[i][1] < y1)
            .filter(|&i| i < self.after.len() && i < self.radii.len())
            .collect();
        // Other soil first, then the bottom layer, the top layer last (on top).
        let rank = |i: usize| match self.layer.get(i).copied().unwrap_or(0) {
            0 => 0,
            2 => 1,
            _ => 2,
        };
        idx.sort_by_key(|&i| (rank(i), i));
        idx
    }
}

impl Picture for CrossSection<'_> {
    fn size(&self) -> (u32, u32) {
        SIZE
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        let root = super::titled(root, &self.title)?;
        let (w, h) = root.dim_in_pixel();
        let (main, foot) = root.split_vertically(h as i32 - 60);
        let shown = self.shown();
        let z_after = shown
            .iter()
            .map(|&i| self.after[i][2] + self.radii[i])
            .filter(|z| z.is_finite())
            .fold(0.0f64, f64::max);
        let z_max = (1.2 * self.bed_depth_m).max(z_after * 1.05) * 1e3;
        let rows = main.split_evenly((2, 1));
        for (k, (area, pos)) in rows.iter().zip([self.before, self.after]).enumerate() {
            let (aw, ah) = area.dim_in_pixel();
            let (xr, zr) = equal_aspect(
                (0.0, self.bed_width_m * 1e3),
                (0.0, z_max),
                aw as f64 - 90.0,
                ah as f64 - 90.0,
            );
            let zr = (0.0, zr.1 - zr.0);
            let caption = if k == 0 {
                "before: the settled bed"
            } else {
                "after ploughing (the same particles)"
            };
            let mut chart = ChartBuilder::on(area)
                .caption(caption, (FONT, 19))
                .margin(8)
                .x_label_area_size(42)
                .y_label_area_size(60)
                .build_cartesian_2d(xr.0..xr.1, zr.0..zr.1)
                .map_err(err)?;
            chart
                .configure_mesh()
                .disable_mesh()
                .x_desc("x, across the bed [mm]")
                .y_desc("z, height [mm]")
                .label_style((FONT, 13))
                .axis_desc_style((FONT, 15))
                .draw()
                .map_err(err)?;
            let (px, _) = chart.plotting_area().get_pixel_range();
            let px_per_mm = (px.end - px.start) as f64 / (xr.1 - xr.0);
            chart
                .draw_series(shown.iter().map(|&i| {
                    let p = pos[i];
                    let r = (self.radii[i] * 1e3 * px_per_mm).round().max(1.0) as i32;
                    let c = LAYER_COLOURS[self.layer.get(i).copied().unwrap_or(0).min(2) as usize];
                    Circle::new((p[0] * 1e3, p[2] * 1e3), r, c.filled())
                }))
                .map_err(err)?;
            for s in &self.slices {
                let (x0, x1) = (s.x_left_m * 1e3, (s.x_left_m + s.width_m) * 1e3);
                chart
                    .draw_series([Rectangle::new(
                        [(x0, s.z_bottom_m * 1e3), (x1, s.z_top_m * 1e3)],
                        BLACK.stroke_width(2),
                    )])
                    .map_err(err)?;
                chart
                    .draw_series(DashedLineSeries::new(
                        [(x0, s.z_interface_m * 1e3), (x1, s.z_interface_m * 1e3)],
                        8,
                        5,
                        BLACK.stroke_width(2),
                    ))
                    .map_err(err)?;
                for z in [s.top_band_hi_m, s.bottom_band_lo_m] {
                    chart
                        .draw_series(DashedLineSeries::new(
                            [(x0, z * 1e3), (x1, z * 1e3)],
                            3,
                            4,
                            RGBColor(70, 70, 70).stroke_width(1),
                        ))
                        .map_err(err)?;
                }
                chart
                    .draw_series([Text::new(
                        s.name.clone(),
                        (x0 + 1.0, s.z_top_m * 1e3 + 0.12 * self.bed_depth_m * 1e3),
                        (FONT, 15).into_font(),
                    )])
                    .map_err(err)?;
            }
        }
        // Legend.
        let mut x = 20;
        for (c, label) in LAYER_COLOURS.iter().zip([
            "other soil",
            "top traced layer (above IJ)",
            "bottom traced layer (below IJ)",
        ]) {
            foot.draw(&Circle::new((x, 14), 7, c.filled()))
                .map_err(err)?;
            foot.draw(&Text::new(
                label.to_string(),
                (x + 12, 5),
                TextStyle::from((FONT, 16).into_font()),
            ))
            .map_err(err)?;
            x += 60 + 9 * label.len() as i32;
        }
        let note = format!(
            "particles settled in y = {:.0} … {:.0} mm, seen along travel; boxes: target slices; dashed: the \
             layer interface IJ and the traced bands' outer limits",
            self.y_range_m.0 * 1e3,
            self.y_range_m.1 * 1e3
        );
        foot.draw(&Text::new(
            note,
            (20, 32),
            TextStyle::from((FONT, 15).into_font()),
        ))
        .map_err(err)?;
        let _ = w;
        Ok(())
    }
}

/// Write `<stem>.svg/png`.
pub fn write_cross_section(c: &CrossSection, stem: &Path) -> Result<PictureFiles> {
    write(c, stem)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cross_section_is_written_at_its_size() {
        let mut before = Vec::new();
        let mut layer = Vec::new();
        for i in 0..60 {
            for j in 0..10 {
                before.push([0.005 * i as f64 + 0.0025, 0.01, 0.005 * j as f64 + 0.0025]);
                layer.push(if (20..30).contains(&i) {
                    (j % 3) as u8
                } else {
                    0
                });
            }
        }
        let after: Vec<[f64; 3]> = before.iter().map(|p| [p[0], p[1], 0.05 - p[2]]).collect();
        let radii = vec![0.0025; before.len()];
        let c = CrossSection {
            title: "test".into(),
            before: &before,
            after: &after,
            radii: &radii,
            layer: &layer,
            y_range_m: (0.0, 0.02),
            bed_width_m: 0.3,
            bed_depth_m: 0.05,
            slices: vec![SliceBox {
                name: "left slice".into(),
                x_left_m: 0.1,
                width_m: 0.05,
                z_bottom_m: 0.01,
                z_top_m: 0.05,
                z_interface_m: 0.03,
                top_band_hi_m: 0.04,
                bottom_band_lo_m: 0.02,
            }],
        };
        let f = write_cross_section(&c, &super::super::test_dir().join("cs")).unwrap();
        assert_eq!(super::super::png_size(&f.png), Some(SIZE));
        assert!(std::fs::read_to_string(&f.svg).unwrap().contains("<circle"));
    }
}
