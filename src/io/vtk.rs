//! ParaView output written directly (no libvtk): VTK XML PolyData (`.vtp`) with raw appended binary data,
//! and `.pvd` collections for time series.
//!
//! Format: VTK File Formats, "XML File Formats" (PolyData, AppendedData, header_type UInt64).

use super::write_atomic;
use std::path::Path;

/// Values of one data array.
#[derive(Clone, Debug, PartialEq)]
pub enum Values {
    F64(Vec<f64>),
    I64(Vec<i64>),
}

/// A named point or cell data array with `components` values per entry.
#[derive(Clone, Debug, PartialEq)]
pub struct Field {
    pub name: String,
    pub components: usize,
    pub values: Values,
}

impl Field {
    pub fn scalar(name: &str, v: Vec<f64>) -> Field {
        Field {
            name: name.into(),
            components: 1,
            values: Values::F64(v),
        }
    }
    pub fn vector(name: &str, v: &[[f64; 3]]) -> Field {
        Field {
            name: name.into(),
            components: 3,
            values: Values::F64(v.iter().flatten().copied().collect()),
        }
    }
    pub fn int(name: &str, v: Vec<i64>) -> Field {
        Field {
            name: name.into(),
            components: 1,
            values: Values::I64(v),
        }
    }
}

/// A polydata piece: points, optional vertex cells (one per point, for particles) and triangles.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PolyData {
    pub points: Vec<[f64; 3]>,
    /// Emit one vertex cell per point (particle clouds).
    pub verts: bool,
    pub triangles: Vec<[u32; 3]>,
    pub point_data: Vec<Field>,
    /// Per-cell data (per triangle, or per vertex cell when `verts`).
    pub cell_data: Vec<Field>,
}

impl PolyData {
    /// Several triangle meshes as one piece, with an integer cell field `part` (0, 1, …) telling them apart and
    /// the given per-triangle `cell_data` (concatenated in the same order).
    pub fn from_meshes(
        meshes: &[&crate::mesh::TriMesh],
        part: &str,
        mut cell_data: Vec<Field>,
    ) -> PolyData {
        let mut points = Vec::new();
        let mut triangles = Vec::new();
        let mut ids = Vec::new();
        for (k, m) in meshes.iter().enumerate() {
            let off = points.len() as u32;
            points.extend_from_slice(&m.vertices);
            triangles.extend(m.triangles.iter().map(|c| c.map(|i| i + off)));
            ids.extend(std::iter::repeat_n(k as i64, m.triangles.len()));
        }
        cell_data.push(Field::int(part, ids));
        PolyData {
            points,
            verts: false,
            triangles,
            point_data: vec![],
            cell_data,
        }
    }
}

fn bytes_f64(v: &[f64]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}
fn bytes_i64(v: &[i64]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// Write `data` as a `.vtp` file (atomic).
pub fn write_vtp(path: &Path, data: &PolyData) -> std::io::Result<()> {
    let n = data.points.len();
    let mut blocks: Vec<Vec<u8>> = Vec::new();
    let mut xml = String::new();
    let mut offset = 0usize;
    let mut push = |blocks: &mut Vec<Vec<u8>>, bytes: Vec<u8>| -> usize {
        let at = offset;
        offset += 8 + bytes.len();
        blocks.push(bytes);
        at
    };
    let array = |xml: &mut String, ty: &str, name: &str, comps: usize, off: usize| {
        xml.push_str(&format!(
            "        <DataArray type=\"{ty}\" Name=\"{name}\" NumberOfComponents=\"{comps}\" format=\"appended\" offset=\"{off}\"/>\n"
        ));
    };
    let nverts = if data.verts { n } else { 0 };
    xml.push_str(&format!(
        "    <Piece NumberOfPoints=\"{n}\" NumberOfVerts=\"{nverts}\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"{}\">\n",
        data.triangles.len()
    ));
    for (tag, fields) in [
        ("PointData", &data.point_data),
        ("CellData", &data.cell_data),
    ] {
        xml.push_str(&format!("      <{tag}>\n"));
        for f in fields {
            let (ty, bytes) = match &f.values {
                Values::F64(v) => ("Float64", bytes_f64(v)),
                Values::I64(v) => ("Int64", bytes_i64(v)),
            };
            let off = push(&mut blocks, bytes);
            array(&mut xml, ty, &f.name, f.components, off);
        }
        xml.push_str(&format!("      </{tag}>\n"));
    }
    let pts: Vec<f64> = data.points.iter().flatten().copied().collect();
    let off = push(&mut blocks, bytes_f64(&pts));
    xml.push_str("      <Points>\n");
    array(&mut xml, "Float64", "Points", 3, off);
    xml.push_str("      </Points>\n");
    if data.verts {
        let conn: Vec<i64> = (0..n as i64).collect();
        let offs: Vec<i64> = (1..=n as i64).collect();
        let c = push(&mut blocks, bytes_i64(&conn));
        let o = push(&mut blocks, bytes_i64(&offs));
        xml.push_str("      <Verts>\n");
        array(&mut xml, "Int64", "connectivity", 1, c);
        array(&mut xml, "Int64", "offsets", 1, o);
        xml.push_str("      </Verts>\n");
    }
    if !data.triangles.is_empty() {
        let conn: Vec<i64> = data.triangles.iter().flatten().map(|&i| i as i64).collect();
        let offs: Vec<i64> = (1..=data.triangles.len() as i64).map(|k| 3 * k).collect();
        let c = push(&mut blocks, bytes_i64(&conn));
        let o = push(&mut blocks, bytes_i64(&offs));
        xml.push_str("      <Polys>\n");
        array(&mut xml, "Int64", "connectivity", 1, c);
        array(&mut xml, "Int64", "offsets", 1, o);
        xml.push_str("      </Polys>\n");
    }
    xml.push_str("    </Piece>\n");
    write_atomic(path, |w| {
        w.write_all(
            b"<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n  <PolyData>\n",
        )?;
        w.write_all(xml.as_bytes())?;
        w.write_all(b"  </PolyData>\n  <AppendedData encoding=\"raw\">\n   _")?;
        for b in &blocks {
            w.write_all(&(b.len() as u64).to_le_bytes())?;
            w.write_all(b)?;
        }
        w.write_all(b"\n  </AppendedData>\n</VTKFile>\n")
    })
}

/// Write a `.pvd` collection: (time [s], file name relative to the pvd's directory) per frame.
pub fn write_pvd(path: &Path, frames: &[(f64, String)]) -> std::io::Result<()> {
    write_atomic(path, |w| {
        writeln!(w, "<?xml version=\"1.0\"?>")?;
        writeln!(
            w,
            "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">"
        )?;
        writeln!(w, "  <Collection>")?;
        for (t, f) in frames {
            writeln!(
                w,
                "    <DataSet timestep=\"{t:.9e}\" group=\"\" part=\"0\" file=\"{f}\"/>"
            )?;
        }
        writeln!(w, "  </Collection>")?;
        writeln!(w, "</VTKFile>")
    })
}

/// Read back a `.vtp` file as [`write_vtp`] writes it (appended raw data, UInt64 headers, Float64/Int64
/// arrays, triangles only): used to add fields to frames once the run that wrote them has finished.
pub fn read_vtp(path: &Path) -> std::io::Result<PolyData> {
    let bad = |what: &str| {
        std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("{}: not a .vtp as mbopt writes it ({what})", path.display()),
        )
    };
    let bytes = std::fs::read(path)?;
    let start = bytes
        .windows(4)
        .position(|w| w == b"   _")
        .ok_or_else(|| bad("no appended data"))?
        + 4;
    let head = std::str::from_utf8(&bytes[..start]).map_err(|_| bad("header not UTF-8"))?;
    let attr = |line: &str, key: &str| -> Option<String> {
        let k = format!("{key}=\"");
        let i = line.find(&k)? + k.len();
        Some(line[i..].split('"').next()?.to_string())
    };
    let block = |offset: usize| -> std::io::Result<&[u8]> {
        let at = start + offset;
        let len = bytes
            .get(at..at + 8)
            .map(|b| u64::from_le_bytes(b.try_into().unwrap_or([0; 8])) as usize)
            .ok_or_else(|| bad("block header past the end"))?;
        bytes
            .get(at + 8..at + 8 + len)
            .ok_or_else(|| bad("block past the end"))
    };
    let mut data = PolyData::default();
    let mut section = "";
    let mut conn: Vec<i64> = Vec::new();
    for line in head.lines() {
        let t = line.trim();
        for s in ["PointData", "CellData", "Points", "Verts", "Polys"] {
            if t.starts_with(&format!("<{s}")) {
                section = s;
            }
        }
        if t.starts_with("<Piece") {
            let nv: usize = attr(t, "NumberOfVerts")
                .and_then(|v| v.parse().ok())
                .unwrap_or(0);
            data.verts = nv > 0;
        }
        if !t.starts_with("<DataArray") {
            continue;
        }
        let (ty, name, comps, off) = (
            attr(t, "type").ok_or_else(|| bad("DataArray without type"))?,
            attr(t, "Name").ok_or_else(|| bad("DataArray without Name"))?,
            attr(t, "NumberOfComponents")
                .and_then(|v| v.parse::<usize>().ok())
                .ok_or_else(|| bad("DataArray without NumberOfComponents"))?,
            attr(t, "offset")
                .and_then(|v| v.parse::<usize>().ok())
                .ok_or_else(|| bad("DataArray without offset"))?,
        );
        let b = block(off)?;
        let values = match ty.as_str() {
            "Float64" => Values::F64(
                b.chunks_exact(8)
                    .map(|c| f64::from_le_bytes(c.try_into().unwrap_or([0; 8])))
                    .collect(),
            ),
            "Int64" => Values::I64(
                b.chunks_exact(8)
                    .map(|c| i64::from_le_bytes(c.try_into().unwrap_or([0; 8])))
                    .collect(),
            ),
            _ => return Err(bad("array type other than Float64/Int64")),
        };
        let field = Field {
            name: name.clone(),
            components: comps,
            values,
        };
        match (section, field.values) {
            ("PointData", v) => data.point_data.push(Field { values: v, ..field }),
            ("CellData", v) => data.cell_data.push(Field { values: v, ..field }),
            ("Points", Values::F64(v)) => {
                data.points = v.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect()
            }
            ("Polys", Values::I64(v)) if name == "connectivity" => conn = v,
            _ => {}
        }
    }
    data.triangles = conn
        .chunks_exact(3)
        .map(|c| [c[0] as u32, c[1] as u32, c[2] as u32])
        .collect();
    Ok(data)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn read_back_gives_what_was_written() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.vtp");
        let data = PolyData {
            points: vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.5]],
            verts: false,
            triangles: vec![[0, 1, 2]],
            point_data: vec![Field::vector("v", &[[1.0, 2.0, 3.0]; 3])],
            cell_data: vec![Field::int("id", vec![7])],
        };
        write_vtp(&p, &data).unwrap();
        assert_eq!(read_vtp(&p).unwrap(), data);
        let cloud = PolyData {
            points: vec![[0.5, 0.25, 0.125]; 4],
            verts: true,
            triangles: vec![],
            point_data: vec![Field::int("tag", vec![3, 1, 2, 0])],
            cell_data: vec![],
        };
        write_vtp(&p, &cloud).unwrap();
        assert_eq!(read_vtp(&p).unwrap(), cloud);
    }

    /// Parse the appended block at `offset` back (u64 length header + payload).
    fn block(bytes: &[u8], offset: usize) -> &[u8] {
        let base = bytes.windows(4).position(|w| w == b"   _").unwrap() + 4;
        let len = u64::from_le_bytes(bytes[base + offset..base + offset + 8].try_into().unwrap())
            as usize;
        &bytes[base + offset + 8..base + offset + 8 + len]
    }

    #[test]
    fn vtp_layout_and_payload() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.vtp");
        let data = PolyData {
            points: vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.5]],
            verts: false,
            triangles: vec![[0, 1, 2]],
            point_data: vec![Field::scalar("radius", vec![0.1, 0.2, 0.3])],
            cell_data: vec![Field::int("id", vec![7])],
        };
        write_vtp(&p, &data).unwrap();
        let bytes = std::fs::read(&p).unwrap();
        let text = String::from_utf8_lossy(&bytes);
        assert!(text.contains("NumberOfPoints=\"3\"") && text.contains("NumberOfPolys=\"1\""));
        assert!(text.contains("Name=\"radius\"") && text.contains("Name=\"id\""));
        // First block is the radius array: 3 f64 values.
        let b = block(&bytes, 0);
        let v: Vec<f64> = b
            .chunks(8)
            .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
            .collect();
        assert_eq!(v, vec![0.1, 0.2, 0.3]);
        // Second block: cell id 7 as i64 (offset = 8 + 24).
        let b = block(&bytes, 32);
        assert_eq!(i64::from_le_bytes(b.try_into().unwrap()), 7);
        write_pvd(&dir.path().join("s.pvd"), &[(0.0, "a.vtp".into())]).unwrap();
    }
}
