//! Trimmed triangle mesh of the directrix surface over a profile region.
//!
//! The profile boundary is sampled on the exact curves and inserted as constraint edges of a 2D constrained
//! Delaunay triangulation in the XOZ plane (spade), refined to a target edge length and a minimum angle; every
//! vertex is then lifted onto the surface, y = Y(x, z). So the mesh boundary follows the profile curves (no
//! staircase) and its triangles are well shaped. spade is used rather than our own mesher because robust
//! constrained Delaunay refinement is subtle and spade is maintained and exact-predicate based.

use super::directrix::Directrix;
use super::profile::P2;
use crate::mesh::TriMesh;
use spade::{
    AngleLimit, ConstrainedDelaunayTriangulation, Point2, RefinementParameters, Triangulation,
};
use std::collections::{HashMap, HashSet};

/// Why a mesh is not acceptable.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MeshError {
    #[error("mesh generation failed: {0}")]
    Failed(String),
    #[error("mesh check failed: {0}")]
    Invalid(String),
}

/// Triangulate the region bounded by `boundary` (closed, first point not repeated) with target edge `edge` [m]
/// and lift it onto `dir`. Triangles are oriented with normals toward +Y (the working face meets the soil
/// ahead of the tool).
pub fn mesh_region(dir: &Directrix, boundary: &[P2], edge: f64) -> Result<TriMesh, MeshError> {
    let (points, faces) = triangulate(boundary, edge)?;
    let mesh = TriMesh {
        vertices: points.iter().map(|p| dir.point(p[0], p[1])).collect(),
        // Counter-clockwise in (x, z) lifts to a normal toward −Y: swap to face +Y.
        triangles: faces.iter().map(|t| [t[0], t[2], t[1]]).collect(),
    };
    check_mesh(dir, &mesh, boundary.len())?;
    Ok(mesh)
}

/// A planar triangulation of several polygons joined at identical points.
#[derive(Clone, Debug)]
pub struct Parts {
    /// The points (x, z) [m].
    pub points: Vec<P2>,
    /// Triangles, counter-clockwise in (x, z).
    pub faces: Vec<[u32; 3]>,
    /// Each polygon's range of `faces`.
    pub ranges: Vec<std::ops::Range<usize>>,
}

/// As [`mesh_region`] for a region split into sub-regions along shared polylines: each of `parts` (closed
/// polygons, first point not repeated) is triangulated on its own and the parts are joined at identical
/// points, so every dividing polyline is a chain of mesh edges. `outer_points` is the number of points on the
/// outer boundary (checked as one closed loop). Also returns the planar triangulation (the mesh's vertices
/// and triangles in the same order).
pub fn mesh_parts(
    dir: &Directrix,
    parts: &[Vec<P2>],
    edge: f64,
    outer_points: usize,
) -> Result<(TriMesh, Parts), MeshError> {
    let t = triangulate_parts(parts, edge)?;
    let mesh = TriMesh {
        vertices: t.points.iter().map(|p| dir.point(p[0], p[1])).collect(),
        triangles: t.faces.iter().map(|f| [f[0], f[2], f[1]]).collect(),
    };
    check_mesh(dir, &mesh, outer_points)?;
    Ok((mesh, t))
}

/// Triangulate several polygons and join them at identical points.
pub fn triangulate_parts(parts: &[Vec<P2>], edge: f64) -> Result<Parts, MeshError> {
    let mut index: HashMap<[u64; 2], u32> = HashMap::new();
    let mut points = Vec::new();
    let mut faces = Vec::new();
    let mut ranges = Vec::new();
    for part in parts {
        let (p, f) = triangulate(part, edge)?;
        let ids: Vec<u32> = p
            .iter()
            .map(|q| {
                *index
                    .entry([q[0].to_bits(), q[1].to_bits()])
                    .or_insert_with(|| {
                        points.push(*q);
                        (points.len() - 1) as u32
                    })
            })
            .collect();
        let start = faces.len();
        faces.extend(
            f.iter()
                .map(|t| [ids[t[0] as usize], ids[t[1] as usize], ids[t[2] as usize]]),
        );
        ranges.push(start..faces.len());
    }
    Ok(Parts {
        points,
        faces,
        ranges,
    })
}

/// Constrained Delaunay triangulation of the polygon `boundary`, refined to edge `edge` and a 25° minimum
/// angle without splitting the boundary: its points (numbered in order of first use) and triangles
/// (counter-clockwise in (x, z)).
pub fn triangulate(boundary: &[P2], edge: f64) -> Result<(Vec<P2>, Vec<[u32; 3]>), MeshError> {
    let mut cdt = ConstrainedDelaunayTriangulation::<Point2<f64>>::new();
    let mut handles = Vec::with_capacity(boundary.len());
    for p in boundary {
        let h = cdt
            .insert(Point2::new(p[0], p[1]))
            .map_err(|e| MeshError::Failed(format!("boundary point {p:?}: {e:?}")))?;
        handles.push(h);
    }
    for i in 0..handles.len() {
        let (a, b) = (handles[i], handles[(i + 1) % handles.len()]);
        if a != b && !cdt.add_constraint(a, b) && !cdt.exists_constraint(a, b) {
            return Err(MeshError::Failed(format!(
                "constraint edge {i} intersects another boundary edge"
            )));
        }
    }
    // Equilateral triangle of side `edge` has area √3/4 edge².
    let max_area = 3f64.sqrt() / 4.0 * edge * edge;
    let params = RefinementParameters::<f64>::new()
        .exclude_outer_faces(true)
        .keep_constraint_edges()
        .with_max_allowed_area(max_area)
        .with_angle_limit(AngleLimit::from_deg(25.0))
        .with_max_additional_vertices(2_000_000);
    let result = cdt.refine(params);
    if !result.refinement_complete {
        return Err(MeshError::Failed(
            "refinement ran out of vertices (edge length too small for the profile size)".into(),
        ));
    }
    let excluded: HashSet<_> = result.excluded_faces.iter().copied().collect();
    let mut index: HashMap<usize, u32> = HashMap::new();
    let mut points = Vec::new();
    let mut faces = Vec::new();
    for face in cdt.inner_faces() {
        if excluded.contains(&face.fix()) {
            continue;
        }
        let mut tri = [0u32; 3];
        for (k, v) in face.vertices().iter().enumerate() {
            let key = v.fix().index();
            let id = *index.entry(key).or_insert_with(|| {
                let p = v.position();
                points.push([p.x, p.y]);
                (points.len() - 1) as u32
            });
            tri[k] = id;
        }
        faces.push(tri);
    }
    Ok((points, faces))
}

/// Validity checks: finite coordinates, no degenerate or flipped triangle, and a single closed boundary loop
/// through every profile sample (watertight along the profile).
pub fn check_mesh(
    dir: &Directrix,
    mesh: &TriMesh,
    boundary_points: usize,
) -> Result<(), MeshError> {
    if mesh.triangles.is_empty() {
        return Err(MeshError::Invalid("no triangles".into()));
    }
    if let Some(v) = mesh
        .vertices
        .iter()
        .find(|v| v.iter().any(|c| !c.is_finite()))
    {
        return Err(MeshError::Invalid(format!("non-finite vertex {v:?}")));
    }
    let mut edges: HashMap<(u32, u32), u32> = HashMap::new();
    for t in 0..mesh.triangles.len() {
        let [a, b, c] = mesh.corners(t);
        let n = mesh.triangle_cross(t);
        let area2 = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        let longest = [
            (b[0] - a[0]).hypot(b[1] - a[1]).hypot(b[2] - a[2]),
            (c[0] - b[0]).hypot(c[1] - b[1]).hypot(c[2] - b[2]),
            (a[0] - c[0]).hypot(a[1] - c[1]).hypot(a[2] - c[2]),
        ]
        .into_iter()
        .fold(0.0, f64::max);
        // Height over the longest edge below 1 % of it means an angle under ~0.6°: degenerate.
        if area2 < 0.01 * longest * longest {
            return Err(MeshError::Invalid(format!("degenerate triangle {t}")));
        }
        let g = mesh.triangle_centroid(t);
        let (yx, yz) = dir.gradient(g[0], g[2]);
        if -yx * n[0] + n[1] - yz * n[2] <= 0.0 {
            return Err(MeshError::Invalid(format!("flipped triangle {t}")));
        }
        for (i, j) in [(0, 1), (1, 2), (2, 0)] {
            let (u, v) = (mesh.triangles[t][i], mesh.triangles[t][j]);
            *edges.entry((u.min(v), u.max(v))).or_insert(0) += 1;
        }
    }
    if let Some((e, n)) = edges.iter().find(|(_, &n)| n > 2) {
        return Err(MeshError::Invalid(format!(
            "edge {e:?} shared by {n} triangles"
        )));
    }
    let boundary: Vec<_> = edges
        .iter()
        .filter(|(_, &n)| n == 1)
        .map(|(e, _)| *e)
        .collect();
    let mut next: HashMap<u32, Vec<u32>> = HashMap::new();
    for &(u, v) in &boundary {
        next.entry(u).or_default().push(v);
        next.entry(v).or_default().push(u);
    }
    if next.values().any(|n| n.len() != 2) {
        return Err(MeshError::Invalid("boundary is not a simple loop".into()));
    }
    // Walk the loop from any boundary vertex and count its length.
    let start = boundary[0].0;
    let (mut prev, mut cur, mut len) = (start, next[&start][0], 1usize);
    while cur != start {
        let n = &next[&cur];
        let nxt = if n[0] == prev { n[1] } else { n[0] };
        prev = cur;
        cur = nxt;
        len += 1;
        if len > boundary.len() {
            break;
        }
    }
    if len != boundary.len() {
        return Err(MeshError::Invalid(format!(
            "boundary splits into several loops ({len} of {} edges in the first)",
            boundary.len()
        )));
    }
    if len < boundary_points {
        return Err(MeshError::Invalid(format!(
            "boundary loop has {len} edges, fewer than the {boundary_points} profile samples"
        )));
    }
    Ok(())
}
