//! Wear and von Mises maps on the mouldboard, one panel per bottom on one colour scale: every triangle
//! projected on the XOZ plane (the plane of `profile.svg`, x toward the wing, z up; the surface is
//! y = Y(x, z) over it, so the projection is one to one) and coloured by its value, with a colour bar.

use super::{
    colour_bar, equal_aspect, err, length_unit, viridis, write, DrawResult, Picture, PictureFiles,
    FONT,
};
use crate::mesh::TriMesh;
use anyhow::Result;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// Pixel size of a map with three panels.
pub const SIZE: (u32, u32) = (1500, 620);

/// One bottom's values.
pub struct MapPanel {
    pub name: String,
    /// One value per triangle, already in the colour bar's unit.
    pub values: Vec<f64>,
    /// A marked point (x, z) [m] with its label (e.g. the peak stress).
    pub marker: Option<([f64; 2], String)>,
}

/// Values on the surface, one panel per bottom.
pub struct SurfaceMap<'a> {
    pub title: String,
    /// The design-frame mesh [m] (the same triangles for every bottom).
    pub mesh: &'a TriMesh,
    pub panels: Vec<MapPanel>,
    /// Colour bar label with unit, e.g. "wear depth [µm]".
    pub label: String,
    /// Colour scale; values outside take the end colours.
    pub range: (f64, f64),
    pub note: String,
}

impl Picture for SurfaceMap<'_> {
    fn size(&self) -> (u32, u32) {
        SIZE
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        let root = super::titled(root, &self.title)?;
        let (w, h) = root.dim_in_pixel();
        let (main, foot) = root.split_vertically(h as i32 - 34);
        let (panels, bar) = main.split_horizontally(w as i32 - 190);
        let m = self.mesh;
        let bb = m.bounding_box().ok_or("empty mesh")?;
        let (x, z) = (
            (bb.0[0] * 1e3, bb.1[0] * 1e3),
            (bb.0[2] * 1e3, bb.1[2] * 1e3),
        );
        let n = self.panels.len().max(1);
        let (lo, hi) = self.range;
        let span = if hi > lo { hi - lo } else { 1.0 };
        for (area, p) in panels.split_evenly((1, n)).iter().zip(&self.panels) {
            let (aw, ah) = area.dim_in_pixel();
            // Plotting area: the panel less its caption, label areas and margins.
            let (xr, zr) = equal_aspect(x, z, aw as f64 - 80.0, ah as f64 - 100.0);
            let mut chart = ChartBuilder::on(area)
                .caption(&p.name, (FONT, 20))
                .margin(10)
                .x_label_area_size(45)
                .y_label_area_size(55)
                .build_cartesian_2d(xr.0..xr.1, zr.0..zr.1)
                .map_err(err)?;
            chart
                .configure_mesh()
                .disable_mesh()
                .x_desc("x, toward the wing [mm]")
                .y_desc("z, up [mm]")
                .label_style((FONT, 13))
                .axis_desc_style((FONT, 15))
                .draw()
                .map_err(err)?;
            chart
                .draw_series(m.triangles.iter().enumerate().map(|(t, tri)| {
                    let v = p.values.get(t).copied().unwrap_or(f64::NAN);
                    let pts: Vec<(f64, f64)> = tri
                        .iter()
                        .map(|&i| {
                            let q = m.vertices[i as usize];
                            (q[0] * 1e3, q[2] * 1e3)
                        })
                        .collect();
                    Polygon::new(pts, viridis((v - lo) / span).filled())
                }))
                .map_err(err)?;
            if let Some((at, label)) = &p.marker {
                let q = (at[0] * 1e3, at[1] * 1e3);
                chart
                    .draw_series([EmptyElement::at(q)
                        + Cross::new((0, 0), 7, RED.stroke_width(3))
                        + Text::new(label.clone(), (9, -18), (FONT, 14).into_font())])
                    .map_err(err)?;
            }
        }
        colour_bar(&bar, lo, hi, &self.label)?;
        foot.draw(&Text::new(
            self.note.clone(),
            (15, 8),
            TextStyle::from((FONT, 15).into_font()),
        ))
        .map_err(err)
    }
}

/// Wear depth per triangle of each bottom [m] as `<stem>.svg/png`, in a unit chosen for its size.
pub fn write_wear_map(
    mesh: &TriMesh,
    bottoms: &[(String, Vec<f64>)],
    title: &str,
    stem: &Path,
) -> Result<PictureFiles> {
    let mut all: Vec<f64> = bottoms
        .iter()
        .flat_map(|b| b.1.iter().copied())
        .filter(|v| v.is_finite())
        .collect();
    all.sort_by(f64::total_cmp);
    let max = all.last().copied().unwrap_or(0.0);
    // The share's corner triangles wear far more than the rest: end the scale at the 98th percentile so
    // the pattern over the face stays readable (the note gives the maximum).
    let top = all
        .get(((all.len() as f64 * 0.98) as usize).min(all.len().saturating_sub(1)))
        .copied()
        .filter(|&v| v > 0.0)
        .unwrap_or(max);
    let (unit, f) = length_unit(top.max(1e-15));
    write(
        &SurfaceMap {
            title: title.into(),
            mesh,
            panels: bottoms
                .iter()
                .map(|(name, v)| MapPanel {
                    name: format!("{name} bottom"),
                    values: v.iter().map(|x| x * f).collect(),
                    marker: None,
                })
                .collect(),
            label: format!("Archard wear depth [{unit}]"),
            range: (0.0, top * f),
            note: format!(
                "Archard wear depth W·Σ Fn |Δs| / area per triangle over the whole run; projection on XOZ, as \
                 profile.svg; one scale for the three bottoms, ending at the 98th percentile (max {:.3} {unit})",
                max * f
            ),
        },
        stem,
    )
}

/// One bottom's von Mises field for [`write_stress_map`].
pub struct StressPanel {
    pub name: String,
    /// Max of the top and bottom fibre per triangle [Pa].
    pub von_mises_pa: Vec<f64>,
    /// The design peak (outside the mount margin): where [m, design frame] and how much [Pa].
    pub peak: Option<([f64; 3], f64)>,
}

/// von Mises stress per triangle of each bottom as `<stem>.svg/png` [MPa]; the colour scale ends at the
/// largest design peak (outside the clamp margin), so the clamp's local peaks do not wash the map out.
pub fn write_stress_map(
    mesh: &TriMesh,
    bottoms: &[StressPanel],
    margin_mm: f64,
    title: &str,
    stem: &Path,
) -> Result<PictureFiles> {
    let all_max = bottoms
        .iter()
        .flat_map(|b| b.von_mises_pa.iter().copied())
        .filter(|v| v.is_finite())
        .fold(0.0f64, f64::max);
    let peak_max = bottoms
        .iter()
        .filter_map(|b| b.peak.map(|p| p.1))
        .fold(0.0f64, f64::max);
    let top = if peak_max > 0.0 { peak_max } else { all_max };
    write(
        &SurfaceMap {
            title: title.into(),
            mesh,
            panels: bottoms
                .iter()
                .map(|b| MapPanel {
                    name: format!("{} bottom", b.name),
                    values: b.von_mises_pa.iter().map(|v| v * 1e-6).collect(),
                    marker: b
                        .peak
                        .map(|(p, v)| ([p[0], p[2]], format!("peak {:.2} MPa", v * 1e-6))),
                })
                .collect(),
            label: "von Mises stress [MPa]".into(),
            range: (0.0, top * 1e-6),
            note: format!(
                "max of top and bottom fibre per triangle under the steady-window load; scale ends at the \
                 largest peak outside the {margin_mm:.0} mm clamp margin (max anywhere {:.2} MPa)",
                all_max * 1e-6
            ),
        },
        stem,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wear_and_stress_maps_are_written_at_their_size() {
        let m = TriMesh::rectangle(0.0, 0.1, 0.0, 0.08, 0.0, 6, 5);
        // A vertical mesh in XOZ: swap y and z of the flat rectangle.
        let m = TriMesh {
            vertices: m.vertices.iter().map(|v| [v[0], v[2], v[1]]).collect(),
            triangles: m.triangles,
        };
        let n = m.triangles.len();
        let vals: Vec<f64> = (0..n).map(|t| t as f64 * 1e-7).collect();
        let b: Vec<(String, Vec<f64>)> = ["right", "centre", "left"]
            .iter()
            .map(|s| (s.to_string(), vals.clone()))
            .collect();
        let f = write_wear_map(&m, &b, "wear", &super::super::test_dir().join("wear")).unwrap();
        assert_eq!(super::super::png_size(&f.png), Some(SIZE));
        assert!(std::fs::read_to_string(&f.svg).unwrap().contains("µm"));
        let s: Vec<StressPanel> = ["right", "centre", "left"]
            .iter()
            .map(|s| StressPanel {
                name: s.to_string(),
                von_mises_pa: vals.iter().map(|v| v * 1e13).collect(),
                peak: Some(([0.05, 0.0, 0.04], 2e6)),
            })
            .collect();
        let f = write_stress_map(
            &m,
            &s,
            4.0,
            "stress",
            &super::super::test_dir().join("stress"),
        )
        .unwrap();
        assert_eq!(super::super::png_size(&f.png), Some(SIZE));
        assert!(std::fs::metadata(&f.svg).unwrap().len() > 1000);
    }
}
