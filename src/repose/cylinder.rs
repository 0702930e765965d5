//! The lifting cylinder: an open, zero-thickness tube as a triangle mesh. The engine's sphere–triangle
//! contact is two-sided, so a single surface is a wall of vanishing thickness (the paper's "thin-walled"
//! cylinder; its dimensions figure is missing, see README "Angle of repose").

use super::{check_range, ReposeError};
use crate::mesh::TriMesh;

/// A vertical open cylinder (no top, no bottom) around the axis through `centre` (x, y), from `z0` to
/// `z0 + height`, as `segments` flat panels × `rings` rows of triangles. The polygon is circumscribed: the
/// panel mid-lines lie on `radius`, so no panel intrudes into the inner radius. Normals point inward.
pub fn cylinder_mesh(
    centre: [f64; 2],
    radius: f64,
    z0: f64,
    height: f64,
    segments: usize,
    rings: usize,
) -> Result<TriMesh, ReposeError> {
    check_range("cylinder radius [m]", radius, 1e-4, 10.0)?;
    check_range("cylinder height [m]", height, 1e-4, 100.0)?;
    check_range("cylinder base z [m]", z0, -1e3, 1e3)?;
    if !(8..=4096).contains(&segments) || !(1..=4096).contains(&rings) {
        return Err(ReposeError::Invalid {
            name: "cylinder segments × rings",
            value: (segments * rings) as f64,
            allowed: "segments 8 … 4096, rings 1 … 4096".into(),
        });
    }
    let rv = radius / (std::f64::consts::PI / segments as f64).cos();
    let mut vertices = Vec::with_capacity(segments * (rings + 1));
    for j in 0..=rings {
        let z = z0 + height * j as f64 / rings as f64;
        for i in 0..segments {
            let phi = 2.0 * std::f64::consts::PI * i as f64 / segments as f64;
            vertices.push([centre[0] + rv * phi.cos(), centre[1] + rv * phi.sin(), z]);
        }
    }
    let id = |i: usize, j: usize| (j * segments + i % segments) as u32;
    let mut triangles = Vec::with_capacity(2 * segments * rings);
    for j in 0..rings {
        for i in 0..segments {
            // Counter-clockwise seen from the axis: inward normals.
            triangles.push([id(i, j), id(i, j + 1), id(i + 1, j)]);
            triangles.push([id(i + 1, j), id(i, j + 1), id(i + 1, j + 1)]);
        }
    }
    Ok(TriMesh {
        vertices,
        triangles,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn panels_touch_the_inner_radius_and_face_the_axis() {
        let (r, h, n) = (0.04, 0.08, 48);
        let m = cylinder_mesh([0.1, 0.2], r, 0.0, h, n, 4).unwrap();
        assert_eq!(m.triangles.len(), 2 * n * 4);
        // Lateral area of the circumscribed n-gon prism: n · 2 r tan(π/n) · h (exact up to rounding).
        let exact = n as f64 * 2.0 * r * (std::f64::consts::PI / n as f64).tan() * h;
        assert!(
            (m.area() - exact).abs() < 1e-12 * exact,
            "{} vs {exact}",
            m.area()
        );
        for t in 0..m.triangles.len() {
            let c = m.triangle_centroid(t);
            let nrm = m.triangle_normal(t);
            let radial = [c[0] - 0.1, c[1] - 0.2];
            let d = radial[0].hypot(radial[1]);
            // Centroids of panel triangles lie between the inner radius and the vertex radius.
            assert!(d >= r * (1.0 - 1e-12) && d <= r / (std::f64::consts::PI / n as f64).cos());
            assert!(nrm[2].abs() < 1e-12, "panels are vertical");
            assert!(
                nrm[0] * radial[0] + nrm[1] * radial[1] < 0.0,
                "normal points inward"
            );
        }
    }

    #[test]
    fn bad_dimensions_are_refused() {
        assert!(cylinder_mesh([0.0; 2], -1.0, 0.0, 0.1, 32, 1).is_err());
        assert!(cylinder_mesh([0.0; 2], 0.05, 0.0, f64::NAN, 32, 1).is_err());
        assert!(cylinder_mesh([0.0; 2], 0.05, 0.0, 0.1, 3, 1).is_err());
    }
}
