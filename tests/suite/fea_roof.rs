//! Curved-shell benchmark: the Scordelis–Lo roof (MacNeal & Harder 1985, "A proposed standard set
//! of problems to test finite element accuracy", Finite Elem. Anal. Des. 1:3–20).
//!
//! Cylindrical roof, radius R = 25, length L = 50, thickness 0.25, half-angle 40°, E = 4.32e8,
//! ν = 0, self-weight 90 per unit area (consistent units); the curved ends rest on rigid
//! diaphragms (translations in the end plane held), the straight edges are free. Reference:
//! vertical deflection 0.3024 at the middle of a free edge (MacNeal & Harder's value; the deep
//! shell solution is 0.3086). Membrane and bending act together here, as on a mouldboard.

use mbopt::fea::{
    Fixity, Membrane, ShellMaterial, ShellModel, ShellSection, Supports, TriangleLoads,
};
use mbopt::mesh::TriMesh;

fn roof(n: usize) -> (TriMesh, f64) {
    let (r, l, half) = (25.0, 50.0, 40f64.to_radians());
    let mut m = TriMesh::rectangle(-half, half, 0.0, l, 0.0, n, n);
    for v in &mut m.vertices {
        let (phi, y) = (v[0], v[1]);
        *v = [r * phi.sin(), y, r * phi.cos()];
    }
    (m, r * half.sin())
}

fn free_edge_deflection(n: usize, membrane: Membrane) -> f64 {
    let (mesh, x_edge) = roof(n);
    let mut s = Supports::free(mesh.vertices.len());
    // diaphragms at y = 0 and y = L: u_x = u_z = 0
    s.fix_where(
        &mesh,
        Fixity::Mask([true, false, true, false, false, false]),
        |p| p[1].abs() < 1e-9 || (p[1] - 50.0).abs() < 1e-9,
    );
    // axial rigid translation: u_y = 0 at the crown of the mid-section (zero there by symmetry)
    s.fix_where(
        &mesh,
        Fixity::Mask([false, true, false, false, false, false]),
        |p| p[0].abs() < 1e-9 && (p[1] - 25.0).abs() < 1e-9,
    );
    let mat = ShellMaterial {
        youngs_pa: 4.32e8,
        poisson: 0.0,
        yield_pa: 1e9,
    };
    let sec = ShellSection {
        thickness_m: 0.25,
        membrane,
        ..Default::default()
    };
    let model = ShellModel::new(&mesh, mat, sec, &s).unwrap();
    let loads = TriangleLoads::at_centroids(
        (0..mesh.triangles.len())
            .map(|t| [0.0, 0.0, -90.0 * mesh.triangle_area(t)])
            .collect(),
    );
    let r = model.solve_loads(&loads).unwrap();
    let mid = (0..mesh.vertices.len())
        .find(|&v| {
            let p = mesh.vertices[v];
            (p[0] - x_edge).abs() < 1e-9 && (p[1] - 25.0).abs() < 1e-9
        })
        .unwrap();
    -r.displacement[mid][2]
}

/// Both membranes converge monotonically from below (flat facets with a stiff membrane). Measured
/// on n × n meshes of the whole roof: Allman 0.2922, 0.2959, 0.2992 (n = 8, 16, 32); CST 0.2105,
/// 0.2608, 0.2887, 0.2974 (n = 8 … 64). Tolerances: 2 % for Allman at n = 32 and 3 % for the CST at
/// n = 64 (the discretisation errors, with margin); and Allman at n = 16 must beat the CST at n = 32.
#[test]
fn scordelis_lo_roof_deflection() {
    const REF: f64 = 0.3024;
    let allman: Vec<f64> = [8, 16, 32]
        .iter()
        .map(|&n| free_edge_deflection(n, Membrane::Allman))
        .collect();
    let cst: Vec<f64> = [8, 16, 32, 64]
        .iter()
        .map(|&n| free_edge_deflection(n, Membrane::Cst))
        .collect();
    eprintln!(
        "Scordelis-Lo free-edge deflection: Allman {allman:?}, CST {cst:?} (reference {REF})"
    );
    for w in [&allman, &cst] {
        assert!(w.windows(2).all(|p| p[0] < p[1] && p[1] < REF), "{w:?}");
    }
    assert!((allman[2] / REF - 1.0).abs() < 0.02, "{allman:?}");
    assert!((cst[3] / REF - 1.0).abs() < 0.03, "{cst:?}");
    assert!(REF - allman[1] < REF - cst[2]);
}
