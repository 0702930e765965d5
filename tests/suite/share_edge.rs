//! The share edge (`geometry/share_edge.rs`): the plate's thickness and angles measured on the generated
//! mesh equal the inputs, the plate is closed and consistently oriented, its volume checks against an
//! independent integral of its thickness, bad values are refused naming file, field and range, and existing
//! designs (no `[share_edge]`) mesh and serialise exactly as before.

use mbopt::config::design::DesignFile;
use mbopt::geometry::{GeometryError, Surface};
use mbopt::mesh::TriMesh;
use mbopt::store::canonical::request_key;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn load(name: &str) -> DesignFile {
    DesignFile::load(&root().join("configs").join(name)).unwrap()
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// Angle of a face to the travel direction in the vertical plane along travel (x = const) [deg]: the line
/// n × x̂ = (0, n_z, −n_y) rises at atan(|n_y| / |n_z|).
fn travel_plane_angle_deg(n: [f64; 3]) -> f64 {
    n[1].abs().atan2(n[2].abs()).to_degrees()
}

/// Triangles with an edge on the cutting edge (both ends working-face vertices, index below
/// `top_vertices`, at z = 0).
fn edge_triangles(m: &TriMesh, range: std::ops::Range<usize>, top_vertices: usize) -> Vec<usize> {
    range
        .filter(|&t| {
            m.triangles[t]
                .iter()
                .filter(|&&v| (v as usize) < top_vertices && m.vertices[v as usize][2] == 0.0)
                .count()
                >= 2
        })
        .collect()
}

/// Number of working-face vertices (those used by the triangles before `first_added`).
fn top_vertex_count(m: &TriMesh, first_added: usize) -> usize {
    (0..first_added).flat_map(|k| m.triangles[k]).max().unwrap() as usize + 1
}

fn alpha0_deg(s: &Surface) -> f64 {
    s.wedge.alpha0.to_degrees()
}

#[test]
fn zero_thickness_underside_runs_at_the_cutting_angle() {
    // Today's tool: the share's underside is the working face itself, so behind the cutting edge it runs at
    // α0 ≈ 22.2° to the travel direction (γ0 = 30° to the horizontal normal to the edge).
    let s = load("literature.toml").surface_spec().generate().unwrap();
    assert!(s.share_edge.is_none());
    let tris = edge_triangles(&s.mesh, 0..s.mesh.triangles.len(), s.mesh.vertices.len());
    assert!(tris.len() > 10);
    let (mut lo, mut hi) = (f64::MAX, f64::MIN);
    for &t in &tris {
        let n = s.mesh.triangle_normal(t);
        let a = travel_plane_angle_deg(n);
        let tilt = n[2].abs().acos().to_degrees();
        lo = lo.min(a);
        hi = hi.max(a);
        // The face tilts at γ0 to the horizontal (to mesh tolerance: facets reach ~4 mm up the face).
        assert!((tilt - 30.0).abs() < 1.5, "tilt {tilt}");
    }
    eprintln!(
        "zero thickness: {} cutting-edge triangles, underside at {lo:.2}–{hi:.2}° to travel (α0 = {:.2}°)",
        tris.len(),
        alpha0_deg(&s)
    );
    assert!(lo > alpha0_deg(&s) - 0.05 && hi < alpha0_deg(&s) + 1.5);
}

#[test]
fn existing_designs_are_unchanged() {
    // README: literature 101.838 cm² in 1401 triangles; no `share_edge` key in the serialised design.
    let d = load("literature.toml");
    assert!(d.share_edge.is_none());
    let s = d.surface_spec().generate().unwrap();
    assert_eq!(s.mesh.triangles.len(), 1401);
    assert!((s.area_mesh * 1e4 - 101.838).abs() < 5e-4);
    for name in ["literature.toml", "modified.toml"] {
        let json = serde_json::to_string(&load(name)).unwrap();
        assert!(!json.contains("share_edge"), "{name}: {json}");
    }
    // A cached evaluation's stored request still hashes to its stored key (cache keys unchanged).
    let dir = root().join("results/fidelity/cache-r5");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .flat_map(|e| std::fs::read_dir(e.unwrap().path()).unwrap())
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    files.sort();
    assert!(!files.is_empty());
    for f in files.iter().take(4) {
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(f).unwrap()).unwrap();
        let req: mbopt::pipeline::EvalRequest =
            serde_json::from_value(v["request"].clone()).unwrap();
        assert_eq!(
            request_key(&req).unwrap().0,
            v["request_key"].as_str().unwrap(),
            "{}",
            f.display()
        );
    }
}

struct Plate {
    s: Surface,
    /// Working-face triangles of the share region.
    top: std::ops::Range<usize>,
    added: std::ops::Range<usize>,
}

fn plate(d: &DesignFile) -> Plate {
    let s = d.surface_spec().generate().unwrap();
    let e = s.share_edge.clone().expect("share edge");
    Plate {
        top: e.top_triangles[0]..e.top_triangles[1],
        added: e.added_triangles[0]..e.added_triangles[1],
        s,
    }
}

/// Closed and consistently oriented: every directed edge of the plate's triangles appears exactly once and
/// its reverse exactly once.
fn assert_closed(m: &TriMesh, tris: impl Iterator<Item = usize>) {
    let mut directed: HashMap<(u32, u32), u32> = HashMap::new();
    for t in tris {
        let v = m.triangles[t];
        for k in 0..3 {
            *directed.entry((v[k], v[(k + 1) % 3])).or_insert(0) += 1;
        }
    }
    for (&(a, b), &n) in &directed {
        assert_eq!(n, 1, "directed edge {a}→{b} used {n} times");
        assert_eq!(
            directed.get(&(b, a)),
            Some(&1),
            "edge {a}→{b} has no opposite: a gap at {:?}–{:?}",
            m.vertices[a as usize],
            m.vertices[b as usize]
        );
    }
}

/// First hit of the ray o + s·dir (s > 0) on the triangles `tris`.
fn ray_hit(m: &TriMesh, tris: &[usize], o: [f64; 3], dir: [f64; 3]) -> Option<f64> {
    let mut best: Option<f64> = None;
    for &t in tris {
        let [a, b, c] = m.corners(t);
        let (e1, e2) = (sub(b, a), sub(c, a));
        let p = cross(dir, e2);
        let det = dot(e1, p);
        if det.abs() < 1e-30 {
            continue;
        }
        let s0 = sub(o, a);
        let u = dot(s0, p) / det;
        let q = cross(s0, e1);
        let v = dot(dir, q) / det;
        let s = dot(e2, q) / det;
        if u >= -1e-12 && v >= -1e-12 && u + v <= 1.0 + 1e-12 && s > 1e-12 {
            best = Some(best.map_or(s, |b: f64| b.min(s)));
        }
    }
    best
}

#[test]
fn plate_geometry_matches_its_inputs() {
    // A finer mesh than the file's 4 mm: the working face's facets are chords L of a face curved at R ≈ 0.3–0.5 m
    // (L²/8R ≈ 35 µm, 1.4 % of t, at 4 mm; 0.2 % at 1.5 mm).
    let mut d = load("literature-share-edge.toml");
    d.mesh.edge_mm = 1.5;
    let se = d.share_edge.clone().unwrap();
    let scale = d.design.scale;
    let t = se.thickness_mm * scale * 1e-3;
    let p = plate(&d);
    let (m, e) = (&p.s.mesh, p.s.share_edge.as_ref().unwrap());
    // The working face is meshed as before to the area tolerance; the plate's triangles follow it.
    assert!((p.s.area_mesh / p.s.area_quadrature - 1.0).abs() < d.mesh.area_tolerance);
    assert_eq!(p.added.end, m.triangles.len());
    assert_closed(m, p.top.clone().chain(p.added.clone()));

    // Clearance: the lower triangles on the cutting edge are the bevel, at c to the travel direction.
    let top_vertices = top_vertex_count(m, p.added.start);
    let bevel = edge_triangles(m, p.added.clone(), top_vertices);
    assert!(bevel.len() > 10);
    for &b in &bevel {
        let n = m.triangle_normal(b);
        assert!(n[2] < 0.0 && n[1] < 0.0, "bevel faces down and back: {n:?}");
        let a = travel_plane_angle_deg(n);
        assert!((a - se.clearance_deg).abs() < 1e-7, "clearance {a}°");
    }
    // The whole bevel is one plane: every lower vertex below the crease lies on it.
    let n0 = m.triangle_normal(bevel[0]);
    let o = m.corners(bevel[0])[0];
    let zc = e.crease_z[0].min(e.crease_z[1]);
    // Every lower-face vertex lies on the bevel plane or inside it (none sticks out below the bevel).
    let mut on_bevel = 0;
    for v in &m.vertices[top_vertices..] {
        let h = dot(sub(*v, o), n0);
        assert!(h < 1e-12, "{v:?} is {h} m outside the bevel plane");
        if h.abs() < 1e-12 {
            on_bevel += 1;
        }
    }
    assert!(
        on_bevel > bevel.len() / 2,
        "{on_bevel} vertices on the bevel"
    );

    // Edge angle: the working face meets the bevel at α0 − c in the vertical plane along travel.
    let top_edge = edge_triangles(m, p.top.clone(), top_vertices);
    let face = top_edge
        .iter()
        .map(|&k| travel_plane_angle_deg(m.triangle_normal(k)))
        .sum::<f64>()
        / top_edge.len() as f64;
    let measured = face - se.clearance_deg;
    // The facets are chords of the curved face: compare them with the exact face at their centroids.
    let dir = &p.s.directrix;
    let exact = top_edge
        .iter()
        .map(|&k| {
            let g = m.triangle_centroid(k);
            let (_, yz) = dir.gradient(g[0], g[2]);
            (1.0 / yz.abs()).atan().to_degrees()
        })
        .sum::<f64>()
        / top_edge.len() as f64;
    assert!(
        (face - exact).abs() < 0.3,
        "facets at {face}° vs the face at {exact}°"
    );
    assert!((e.edge_angle.to_degrees() - (alpha0_deg(&p.s) - se.clearance_deg)).abs() < 1e-9);
    assert!(
        (measured - e.edge_angle.to_degrees()).abs() < 1.0,
        "edge angle {measured}° against {}°",
        e.edge_angle.to_degrees()
    );

    // Thickness and volume: rays from the share's working face along its inward normal hit the lower face
    // at t behind the crease; the integral of that distance is the volume the divergence theorem gives.
    let lower: Vec<usize> = p.added.clone().collect();
    let (mut vol, mut plate_hits) = (0.0, 0);
    for k in p.top.clone() {
        let [a, b, c] = m.corners(k);
        let n = m.triangle_normal(k);
        let area = m.triangle_area(k);
        // 6 interior sample points (barycentric, equal weights) per triangle.
        let pts = [
            [4.0, 1.0, 1.0],
            [1.0, 4.0, 1.0],
            [1.0, 1.0, 4.0],
            [2.5, 2.5, 1.0],
            [1.0, 2.5, 2.5],
            [2.5, 1.0, 2.5],
        ];
        for w in pts {
            let w = [w[0] / 6.0, w[1] / 6.0, w[2] / 6.0];
            let q = [0, 1, 2].map(|i| w[0] * a[i] + w[1] * b[i] + w[2] * c[i]);
            let s = ray_hit(m, &lower, q, [-n[0], -n[1], -n[2]])
                .unwrap_or_else(|| panic!("no lower face below {q:?}: a gap"));
            assert!(
                s <= t * (1.0 + 5e-3),
                "thickness {s} above t = {t} at {q:?}"
            );
            if q[2] > zc * 1.5 && q[2] < se.height_mm * scale * 1e-3 - 0.5 * t {
                assert!((s / t - 1.0).abs() < 5e-3, "thickness {s} vs {t} at {q:?}");
                plate_hits += 1;
            }
            vol += area * s / 6.0;
        }
    }
    assert!(plate_hits > 100);
    assert!(
        (vol / e.volume - 1.0).abs() < 0.01,
        "volume {} by rays vs {} by the divergence theorem",
        vol,
        e.volume
    );
    // The bevel's wedge is what is missing from t × area.
    let top_area: f64 = p.top.clone().map(|k| m.triangle_area(k)).sum();
    assert!(e.volume < t * top_area && e.volume > 0.8 * t * top_area);
    eprintln!(
        "share edge: t = {:.3} mm, c = {}°, edge angle {:.2}° (measured {measured:.2}°), crease at z = {:.2}/{:.2} mm, \
         {} added triangles ({:.2} cm²), volume {:.4} cm³ (rays {:.4}), top {:.2} cm²",
        t * 1e3,
        se.clearance_deg,
        e.edge_angle.to_degrees(),
        e.crease_z[0] * 1e3,
        e.crease_z[1] * 1e3,
        p.added.len(),
        e.added_area * 1e4,
        e.volume * 1e6,
        vol * 1e6,
        top_area * 1e4
    );
}

#[test]
fn other_designs_and_values_close_too() {
    // The modified and a family design, other thicknesses, clearances and heights, a finer mesh.
    for (file, t_mm, c_deg, h_mm, edge_mm) in [
        ("modified.toml", 8.0, 0.0, 40.0, 4.0),
        ("modified.toml", 12.0, 10.0, 100.0, 2.0),
        ("literature.toml", 4.0, 6.0, 30.0, 3.0),
    ] {
        let mut d = load(file);
        d.mesh.edge_mm = edge_mm;
        d.share_edge = Some(mbopt::config::design::ShareEdgeSection {
            thickness_mm: t_mm,
            clearance_deg: c_deg,
            height_mm: h_mm,
        });
        d.validate(Path::new(file)).unwrap();
        let p = plate(&d);
        assert_closed(&p.s.mesh, p.top.clone().chain(p.added.clone()));
        let tv = top_vertex_count(&p.s.mesh, p.added.start);
        for &b in &edge_triangles(&p.s.mesh, p.added.clone(), tv) {
            let a = travel_plane_angle_deg(p.s.mesh.triangle_normal(b));
            assert!((a - c_deg).abs() < 1e-7, "{file}: clearance {a}°");
        }
        let e = p.s.share_edge.unwrap();
        assert!(e.volume > 0.0 && e.crease_z.iter().all(|&z| z > 0.0 && z < h_mm * 0.25e-3));
    }
}

fn refused(d: &DesignFile) -> String {
    d.validate(Path::new("configs/x.toml"))
        .unwrap_err()
        .to_string()
}

#[test]
fn bad_values_are_refused() {
    let base = load("literature-share-edge.toml");
    let with = |f: &dyn Fn(&mut mbopt::config::design::ShareEdgeSection)| {
        let mut d = base.clone();
        f(d.share_edge.as_mut().unwrap());
        d
    };
    for (d, field, range) in [
        (
            with(&|s| s.thickness_mm = 0.0),
            "share_edge.thickness_mm",
            "greater than 0, at most 30 mm",
        ),
        (
            with(&|s| s.thickness_mm = -1.0),
            "share_edge.thickness_mm",
            "greater than 0",
        ),
        (
            with(&|s| s.clearance_deg = -1.0),
            "share_edge.clearance_deg",
            "0 … 20 deg",
        ),
        (
            with(&|s| s.clearance_deg = 25.0),
            "share_edge.clearance_deg",
            "0 … 20 deg",
        ),
        (
            with(&|s| s.height_mm = 5.0),
            "share_edge.height_mm",
            "10 … 200 mm",
        ),
        // α0 = 22.2°: a 15° clearance leaves a 7.2° edge, below the 10–60° allowed.
        (
            with(&|s| s.clearance_deg = 15.0),
            "share_edge.clearance_deg",
            "10 … 60 deg: clearance at most 12.21",
        ),
    ] {
        let msg = refused(&d);
        assert!(
            msg.contains("configs/x.toml") && msg.contains(field) && msg.contains(range),
            "{msg}"
        );
    }
    // Unknown fields are refused by the parser.
    let dir = std::env::temp_dir().join(format!("mbopt-share-edge-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("bad.toml");
    let text = std::fs::read_to_string(root().join("configs/literature-share-edge.toml")).unwrap();
    std::fs::write(&f, text.replace("height_mm = 60.0", "bevel_deg = 30.0")).unwrap();
    let msg = DesignFile::load(&f).unwrap_err().to_string();
    assert!(msg.contains("bevel_deg"), "{msg}");
    // A plate too thick for its share: the bevel never reaches t below the top line (geometry refuses,
    // naming the fields to change).
    let d = with(&|s| {
        s.thickness_mm = 30.0;
        s.clearance_deg = 12.0;
        s.height_mm = 10.0;
    });
    d.validate(Path::new("x")).unwrap();
    match d.surface_spec().generate() {
        Err(GeometryError::ShareEdge(m)) => {
            assert!(
                m.contains("share_edge.height_mm") && m.contains("share_edge.thickness_mm"),
                "{m}"
            )
        }
        other => panic!(
            "expected a share-edge error, got {:?}",
            other.map(|s| s.area_mesh)
        ),
    }
    std::fs::remove_dir_all(&dir).ok();
}
