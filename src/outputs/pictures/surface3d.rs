//! The mouldboard in 3-D, shaded, seen from the soil side, with the cutting edge and the landside marked.
//!
//! Drawn as depth-sorted, Lambert-shaded polygons (painter's algorithm) rather than a z-buffer raster: the
//! surface is y = Y(x, z) over its XOZ profile (`geometry::surface_mesh`), a height field seen from the
//! soil side, so no triangle pair overlaps in both orders and far-to-near drawing is exact for this view;
//! and polygons keep the SVG a vector drawing (a raster would have to be embedded in it as a bitmap).

use super::{err, write, DrawResult, Picture, PictureFiles, FONT};
use crate::geometry::profile::Profile;
use crate::mesh::TriMesh;
use anyhow::Result;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::collections::HashMap;
use std::path::Path;

/// Pixel size of the picture.
pub const SIZE: (u32, u32) = (1000, 800);

/// Camera: azimuth from +Y (the soil side) toward +X (the wing) and elevation above the horizon [deg].
const AZIMUTH_DEG: f64 = 35.0;
const ELEVATION_DEG: f64 = 25.0;

type V = [f64; 3];
fn dot(a: V, b: V) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn cross(a: V, b: V) -> V {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
fn unit(a: V) -> V {
    let n = dot(a, a).sqrt().max(1e-300);
    a.map(|c| c / n)
}

/// The 3-D view of one mouldboard (design frame, metres).
pub struct Surface3d<'a> {
    pub title: String,
    pub mesh: &'a TriMesh,
    /// Its XOZ profile: the first segment (O → A, up from the share point) is the landside, the last (R → O,
    /// along z = 0) the cutting edge.
    pub profile: &'a Profile,
}

/// Boundary edges (used by one triangle) as vertex pairs.
fn boundary_edges(mesh: &TriMesh) -> Vec<(u32, u32)> {
    let mut count: HashMap<(u32, u32), usize> = HashMap::new();
    for t in &mesh.triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            *count.entry((a.min(b), a.max(b))).or_default() += 1;
        }
    }
    let mut e: Vec<(u32, u32)> = count
        .into_iter()
        .filter(|(_, n)| *n == 1)
        .map(|(e, _)| e)
        .collect();
    e.sort_unstable();
    e
}

/// Distance in the XOZ plane from (x, z) to the segment p–q.
fn dist_to_segment(x: f64, z: f64, p: [f64; 2], q: [f64; 2]) -> f64 {
    let (dx, dz) = (q[0] - p[0], q[1] - p[1]);
    let l2 = dx * dx + dz * dz;
    let t = if l2 > 0.0 {
        (((x - p[0]) * dx + (z - p[1]) * dz) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (x - p[0] - t * dx).hypot(z - p[1] - t * dz)
}

/// Boundary edges lying on the straight profile segment `seg` (by index; negative from the end).
fn edges_on(mesh: &TriMesh, profile: &Profile, seg: isize) -> Vec<(u32, u32)> {
    use crate::geometry::profile::Segment;
    let n = profile.segments.len() as isize;
    let i = if seg < 0 { n + seg } else { seg };
    let Some(Segment::Line { from, to }) = profile.segments.get(i as usize) else {
        return Vec::new();
    };
    let tol = 1e-6_f64.max(1e-4 * (to[0] - from[0]).hypot(to[1] - from[1]));
    let on = |v: u32| {
        let p = mesh.vertices[v as usize];
        dist_to_segment(p[0], p[2], *from, *to) < tol
    };
    boundary_edges(mesh)
        .into_iter()
        .filter(|&(a, b)| on(a) && on(b))
        .collect()
}

impl Picture for Surface3d<'_> {
    fn size(&self) -> (u32, u32) {
        SIZE
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        let area = super::titled(root, &self.title)?;
        let (w, h) = area.dim_in_pixel();
        let (az, el) = (AZIMUTH_DEG.to_radians(), ELEVATION_DEG.to_radians());
        // Toward the camera; screen right and up.
        let c = [az.sin() * el.cos(), az.cos() * el.cos(), el.sin()];
        let f = c.map(|x| -x);
        let r = unit(cross(f, [0.0, 0.0, 1.0]));
        let u = cross(r, f);
        let m = self.mesh;
        if m.triangles.is_empty() {
            return Err("empty mesh".into());
        }
        let proj: Vec<(f64, f64)> = m.vertices.iter().map(|&p| (dot(p, r), dot(p, u))).collect();
        let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for &(x, y) in &proj {
            (x0, x1, y0, y1) = (x0.min(x), x1.max(x), y0.min(y), y1.max(y));
        }
        // Fit with room for the labels and the note below.
        let (pw, ph) = (w as f64 * 0.8, h as f64 * 0.78);
        let s = (pw / (x1 - x0).max(1e-12)).min(ph / (y1 - y0).max(1e-12));
        let (ox, oy) = (
            0.5 * w as f64 - s * 0.5 * (x0 + x1),
            0.46 * h as f64 + s * 0.5 * (y0 + y1),
        );
        let px = |v: usize| -> (i32, i32) {
            let (x, y) = proj[v];
            ((ox + s * x).round() as i32, (oy - s * y).round() as i32)
        };
        // Far to near.
        let mut order: Vec<(f64, usize)> = (0..m.triangles.len())
            .map(|t| (dot(m.triangle_centroid(t), c), t))
            .collect();
        order.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        // Light from the upper left of the viewer, grazing enough to show the twist.
        let light = unit([
            0.6 * c[0] + 0.7 * u[0] - 0.8 * r[0],
            0.6 * c[1] + 0.7 * u[1] - 0.8 * r[1],
            0.6 * c[2] + 0.7 * u[2] - 0.8 * r[2],
        ]);
        for &(_, t) in &order {
            let n = m.triangle_normal(t);
            let lambert = dot(n, light).abs();
            let shade = 0.22 + 0.78 * lambert;
            // Working face (normal toward the soil, +Y) steel blue-grey; the back face warm grey.
            let base = if dot(n, c) >= 0.0 {
                (170.0, 186.0, 206.0)
            } else {
                (160.0, 145.0, 130.0)
            };
            let col = RGBColor(
                (base.0 * shade) as u8,
                (base.1 * shade) as u8,
                (base.2 * shade) as u8,
            );
            let tri = m.triangles[t];
            let pts: Vec<(i32, i32)> = tri.iter().map(|&v| px(v as usize)).collect();
            area.draw(&Polygon::new(pts, col.filled())).map_err(err)?;
        }
        // Cutting edge and landside.
        let marks = [
            (-1isize, RGBColor(200, 30, 30), "cutting edge"),
            (0, RGBColor(20, 60, 200), "landside"),
        ];
        for (seg, col, label) in marks {
            let edges = edges_on(m, self.profile, seg);
            for &(a, b) in &edges {
                area.draw(&PathElement::new(
                    vec![px(a as usize), px(b as usize)],
                    col.stroke_width(4),
                ))
                .map_err(err)?;
            }
            if let Some(&(a, _)) = edges.get(edges.len() / 2) {
                let (x, y) = px(a as usize);
                area.draw(&Text::new(
                    label.to_string(),
                    (x + 8, y + 10),
                    TextStyle::from((FONT, 20).into_font()).color(&col),
                ))
                .map_err(err)?;
            }
        }
        // Axis triad (design frame) in the lower left corner.
        let (tx, ty) = (130, h as i32 - 110);
        for (axis, name) in [
            ([1.0, 0.0, 0.0], "x (wing)"),
            ([0.0, 1.0, 0.0], "y (travel)"),
            ([0.0, 0.0, 1.0], "z (up)"),
        ] {
            let (ex, ey) = (
                tx + (45.0 * dot(axis, r)).round() as i32,
                ty - (45.0 * dot(axis, u)).round() as i32,
            );
            area.draw(&PathElement::new(
                vec![(tx, ty), (ex, ey)],
                BLACK.stroke_width(2),
            ))
            .map_err(err)?;
            // Labels beyond the arrow's end, left of it when the arrow points left.
            let lx = if ex < tx {
                ex - 9 * name.len() as i32
            } else {
                ex + 4
            };
            area.draw(&Text::new(
                name.to_string(),
                (lx, ey - 8),
                TextStyle::from((FONT, 15).into_font()),
            ))
            .map_err(err)?;
        }
        let (bx, by) = (x1 - x0, y1 - y0);
        let note = format!(
            "seen from the soil side ({AZIMUTH_DEG:.0}° toward the wing, {ELEVATION_DEG:.0}° above the \
             horizon); Lambert shading; model scale, view {:.0} × {:.0} mm",
            bx * 1e3,
            by * 1e3
        );
        area.draw(&Text::new(
            note,
            (20, h as i32 - 30),
            TextStyle::from((FONT, 16).into_font()),
        ))
        .map_err(err)
    }
}

/// Write `<stem>.svg/png`: the 3-D view of `mesh` with its profile's cutting edge and landside.
pub fn write_surface_3d(
    mesh: &TriMesh,
    profile: &Profile,
    title: &str,
    stem: &Path,
) -> Result<PictureFiles> {
    write(
        &Surface3d {
            title: title.into(),
            mesh,
            profile,
        },
        stem,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_both_files_at_their_size_and_finds_both_edges() {
        let spec = crate::geometry::paper::modified(0.25, 0.004);
        let s = spec.generate().unwrap();
        assert!(
            !edges_on(&s.mesh, &s.profile, -1).is_empty(),
            "cutting edge"
        );
        assert!(!edges_on(&s.mesh, &s.profile, 0).is_empty(), "landside");
        let f = write_surface_3d(
            &s.mesh,
            &s.profile,
            "modified",
            &super::super::test_dir().join("s3d"),
        )
        .unwrap();
        assert_eq!(super::super::png_size(&f.png), Some(SIZE));
        assert!(std::fs::metadata(&f.svg).unwrap().len() > 10_000);
    }
}
