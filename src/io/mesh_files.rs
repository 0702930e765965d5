//! Triangle mesh files: binary STL (via `stl_io`) and Wavefront OBJ.

use super::write_atomic;
use crate::mesh::TriMesh;
use std::path::Path;

/// Binary STL [units as stored: metres].
pub fn write_stl(path: &Path, mesh: &TriMesh) -> std::io::Result<()> {
    let tris: Vec<stl_io::Triangle> = (0..mesh.triangles.len())
        .map(|t| {
            let c = mesh.corners(t);
            let n = mesh.triangle_normal(t);
            let v = |p: [f64; 3]| stl_io::Vertex::new([p[0] as f32, p[1] as f32, p[2] as f32]);
            stl_io::Triangle {
                normal: stl_io::Normal::new([n[0] as f32, n[1] as f32, n[2] as f32]),
                vertices: [v(c[0]), v(c[1]), v(c[2])],
            }
        })
        .collect();
    write_atomic(path, |mut w| stl_io::write_stl(&mut w, tris.iter()))
}

/// Wavefront OBJ (full f64 precision).
pub fn write_obj(path: &Path, mesh: &TriMesh, comment: &str) -> std::io::Result<()> {
    write_atomic(path, |w| {
        for line in comment.lines() {
            writeln!(w, "# {line}")?;
        }
        for v in &mesh.vertices {
            writeln!(w, "v {:.12e} {:.12e} {:.12e}", v[0], v[1], v[2])?;
        }
        for t in &mesh.triangles {
            writeln!(w, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1)?;
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stl_round_trip() {
        let dir = tempfile::tempdir().unwrap();
        let m = TriMesh::rectangle(0.0, 0.1, 0.0, 0.2, 0.0, 3, 4);
        let p = dir.path().join("m.stl");
        write_stl(&p, &m).unwrap();
        // Binary STL: 80-byte header + u32 count + 50 bytes per triangle.
        assert_eq!(std::fs::metadata(&p).unwrap().len(), 84 + 50 * 24);
        // Read back with stl_io's reader (vertices merged, f32 coordinates): same triangles and area.
        let stl = stl_io::read_stl(&mut std::fs::File::open(&p).unwrap()).unwrap();
        let back = TriMesh {
            vertices: stl.vertices.iter().map(|v| v.0.map(f64::from)).collect(),
            triangles: stl
                .faces
                .iter()
                .map(|f| f.vertices.map(|v| v as u32))
                .collect(),
        };
        assert_eq!(back.triangles.len(), 24);
        assert!((back.area() - m.area()).abs() < 1e-7);
        let o = dir.path().join("m.obj");
        write_obj(&o, &m, "test").unwrap();
        let text = std::fs::read_to_string(&o).unwrap();
        assert_eq!(text.lines().filter(|l| l.starts_with("f ")).count(), 24);
    }
}
