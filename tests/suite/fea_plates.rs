//! Verification of the shell FE model against closed-form plate and beam results.

use mbopt::fea::{
    analyse, FeaOptions, Fixity, ShellMaterial, ShellModel, ShellSection, StressResult,
    SupportSpec, Supports, TriangleLoads,
};
use mbopt::mesh::TriMesh;
use std::f64::consts::PI;

const STEEL: ShellMaterial = ShellMaterial {
    youngs_pa: 205.4e9,
    poisson: 0.3,
    yield_pa: 240e6,
};

fn section(t: f64) -> ShellSection {
    ShellSection {
        thickness_m: t,
        ..Default::default()
    }
}

/// Cantilever strip clamped at x = 0 with a transverse tip force P (total) spread over the tip
/// edge by the trapezoid rule.
fn cantilever(
    len: f64,
    width: f64,
    t: f64,
    nx: usize,
    ny: usize,
    p: f64,
) -> (TriMesh, StressResult) {
    let mesh = TriMesh::rectangle(0.0, len, 0.0, width, 0.0, nx, ny);
    let mut s = Supports::free(mesh.vertices.len());
    s.fix_where(&mesh, Fixity::Clamped, |x| x[0] == 0.0);
    let model = ShellModel::new(&mesh, STEEL, section(t), &s).unwrap();
    let mut f = vec![[0.0; 6]; mesh.vertices.len()];
    for j in 0..=ny {
        let w = if j == 0 || j == ny { 0.5 } else { 1.0 };
        f[j * (nx + 1) + nx][2] = p * w / ny as f64;
    }
    let r = model.solve_nodal(&f).unwrap();
    (mesh, r)
}

/// Tip deflection and root stress of a clamped strip against Euler–Bernoulli beam theory:
/// δ = P L³ / (3 E I), σ(x) = 6 P (L − x) / (b t²) at the surface (I = b t³/12).
///
/// Tolerances: Kirchhoff plate theory of a strip with free long edges is the beam (σyy = 0), except
/// in a boundary layer ~b long at the clamp where the anticlastic curvature is suppressed
/// (locally E/(1−ν²), +9.9 %); with b/L = 0.05 that stiffens the tip deflection by under 1 %,
/// so 1.5 % on δ. The width-averaged root moment is fixed by statics, but DKT moments are linear
/// per element and the clamp layer redistributes them across the width: 3 % on the width-mean
/// σxx of the first element column, evaluated at each triangle's centroid x.
#[test]
fn cantilever_strip_matches_beam_theory() {
    let (len, b, t, p) = (0.2, 0.01, 2e-3, 2.0);
    let (nx, ny) = (40, 2);
    let (mesh, r) = cantilever(len, b, t, nx, ny, p);
    let i = b * t.powi(3) / 12.0;
    let delta = p * len.powi(3) / (3.0 * STEEL.youngs_pa * i);
    let tip: Vec<f64> = (0..=ny)
        .map(|j| r.displacement[j * (nx + 1) + nx][2])
        .collect();
    let mean_tip = tip.iter().sum::<f64>() / tip.len() as f64;
    assert!(
        (mean_tip / delta - 1.0).abs() < 0.015,
        "tip {mean_tip:e} vs beam {delta:e}"
    );
    // root column: triangles whose centroid has x < h
    let h = len / nx as f64;
    let mut rel = Vec::new();
    for tri in 0..mesh.triangles.len() {
        let c = mesh.triangle_centroid(tri);
        if c[0] < h {
            let beam = -6.0 * p * (len - c[0]) / (b * t * t); // top fibre in compression
            rel.push(r.field.tensor_top_pa[tri][0] / beam);
        }
    }
    let mean = rel.iter().sum::<f64>() / rel.len() as f64;
    assert!(
        (mean - 1.0).abs() < 0.03,
        "root stress ratio {mean} ({rel:?})"
    );
    // the peak von Mises sits near the root (not exactly at it: the clamp's σyy = ν σxx lowers von
    // Mises there by up to 11 %, so it peaks one column out)
    let c = mesh.triangle_centroid(r.peak.triangle);
    assert!(c[0] < 3.0 * h, "peak at {c:?}");
    eprintln!(
        "cantilever: tip {:.5e} m vs beam {:.5e} m; root sigma_xx/beam {:.4}",
        mean_tip, delta, mean
    );
    // equilibrium: the clamp carries the whole tip load and its moment about the root
    assert!((r.reaction_force_n[2] + p).abs() < 1e-9 * p);
    assert!((r.reaction_moment_nm[1] - p * len).abs() < 1e-9 * p * len);
}

/// Centre deflection and bending moment of a simply supported square plate under uniform
/// pressure q, Navier double series (Timoshenko & Woinowsky-Krieger 1959, §28–29):
/// w = 16 q/(π⁶ D) Σ_{m,n odd} sin(mπx/a) sin(nπy/a) / (m n (m²/a² + n²/a²)²),
/// Mx = 16 q/π⁴ Σ (m²/a² + ν n²/a²) / (m n (m²/a² + n²/a²)²) sin sin (values 0.00406 q a⁴/D and
/// 0.0479 q a² for ν = 0.3).
/// Also the corner twisting moment |Mxy| = (1−ν) D |w,xy(0,0)| = 16 (1−ν) q/π⁴ Σ 1/(m²/a²+n²/a²)²
/// /a² (0.0325 q a² for ν = 0.3), where the von Mises stress √3·6|Mxy|/t² is the plate's maximum.
fn navier_corner_twist(a: f64, q: f64, nu: f64) -> f64 {
    let mut s = 0.0;
    for mm in (1..2000).step_by(2) {
        for nn in (1..2000).step_by(2) {
            let (mf, nf) = (mm as f64, nn as f64);
            s += 1.0 / (mf * mf / (a * a) + nf * nf / (a * a)).powi(2);
        }
    }
    16.0 * (1.0 - nu) * q / (PI.powi(4) * a * a) * s
}

fn navier_centre(a: f64, q: f64, d: f64, nu: f64) -> (f64, f64) {
    let (mut w, mut m) = (0.0, 0.0);
    for mm in (1..400).step_by(2) {
        for nn in (1..400).step_by(2) {
            let (mf, nf) = (mm as f64, nn as f64);
            let s = (mf * PI / 2.0).sin() * (nf * PI / 2.0).sin();
            let den = mf * nf * (mf * mf / (a * a) + nf * nf / (a * a)).powi(2);
            w += s / den;
            m += s * (mf * mf / (a * a) + nu * nf * nf / (a * a)) / den;
        }
    }
    (16.0 * q / (PI.powi(6) * d) * w, 16.0 * q / PI.powi(4) * m)
}

/// Hard simple support on the four edges of the square [0, a]², membrane DOFs held (a flat plate
/// under pressure has no membrane action in linear theory).
fn simply_supported(mesh: &TriMesh, a: f64) -> Supports {
    let mut s = Supports::free(mesh.vertices.len());
    let eps = 1e-9 * a;
    s.fix_where(
        mesh,
        Fixity::Mask([true, true, false, false, false, true]),
        |_| true,
    );
    // edges x = 0, a: w = 0 and the tangential rotation θx = ∂w/∂y = 0
    s.fix_where(
        mesh,
        Fixity::Mask([false, false, true, true, false, false]),
        |p| p[0] < eps || p[0] > a - eps,
    );
    // edges y = 0, a: w = 0 and θy = −∂w/∂x = 0
    s.fix_where(
        mesh,
        Fixity::Mask([false, false, true, false, true, false]),
        |p| p[1] < eps || p[1] > a - eps,
    );
    s
}

fn square_plate(n: usize, a: f64, t: f64, q: f64) -> (TriMesh, StressResult) {
    let mesh = TriMesh::rectangle(0.0, a, 0.0, a, 0.0, n, n);
    let s = simply_supported(&mesh, a);
    let model = ShellModel::new(&mesh, STEEL, section(t), &s).unwrap();
    // pressure on the top face pushes down (−z)
    let r = model
        .solve_loads(&TriangleLoads::uniform_pressure(&mesh, q))
        .unwrap();
    (mesh, r)
}

/// Tolerances: DKT converges as h² in deflection (Batoz et al. 1980 report < 1 % at 8×8 for
/// this case); with a 16×16 mesh and lumped loads we allow 1 % on the centre deflection. The
/// centre moment is a maximum (zero gradient), so the offset of the nearest triangle centroids
/// (h/3) costs O((h/a)²) ≈ 0.1 %; DKT moments converge slower than deflections: 3 %. The corner
/// twist is approached from below (see the convergence test): 5 % at 16×16.
#[test]
fn simply_supported_plate_matches_navier() {
    let (a, t, q) = (0.1, 1e-3, 1e3);
    let d = STEEL.bending_rigidity(t);
    let (w0, m0) = navier_centre(a, q, d, STEEL.poisson);
    // sanity of the series itself against the tabulated coefficients (3 digits given)
    assert!((w0 * d / (q * a.powi(4)) - 0.00406).abs() < 5e-6);
    assert!((m0 / (q * a * a) - 0.0479).abs() < 5e-5);
    let n = 16;
    let (mesh, r) = square_plate(n, a, t, q);
    let centre = (n / 2) * (n + 1) + n / 2;
    assert_eq!(mesh.vertices[centre], [a / 2.0, a / 2.0, 0.0]);
    let w = -r.displacement[centre][2];
    assert!((w / w0 - 1.0).abs() < 0.01, "w {w:e} vs Navier {w0:e}");
    // at the centre σxx = σyy = 6 M/t² (bottom fibre in tension under downward pressure): mean of
    // the triangles touching the centre node
    let s0 = 6.0 * m0 / (t * t);
    let around: Vec<usize> = (0..mesh.triangles.len())
        .filter(|&k| mesh.triangles[k].contains(&(centre as u32)))
        .collect();
    let mean =
        |f: &dyn Fn(usize) -> f64| around.iter().map(|&k| f(k)).sum::<f64>() / around.len() as f64;
    let sxx = mean(&|k| r.field.tensor_bottom_pa[k][0]);
    let syy = mean(&|k| r.field.tensor_bottom_pa[k][1]);
    assert!((sxx / s0 - 1.0).abs() < 0.03, "sxx {sxx} vs {s0}");
    assert!((syy / s0 - 1.0).abs() < 0.03, "syy {syy} vs {s0}");
    let top = mean(&|k| r.field.tensor_top_pa[k][0]);
    assert!(
        (top + sxx).abs() < 1e-6 * s0,
        "no membrane stress in a flat plate"
    );
    // the von Mises peak is the corner twist (pure shear there), 17.5 % above the centre value
    let sc = 3f64.sqrt() * 6.0 * navier_corner_twist(a, q, STEEL.poisson) / (t * t);
    let c = r.peak.point_m;
    let near_corner = |x: f64| x.min(a - x) < a / n as f64;
    assert!(near_corner(c[0]) && near_corner(c[1]), "peak at {c:?}");
    assert!(
        (r.peak.von_mises_pa / sc - 1.0).abs() < 0.05,
        "{} vs {sc}",
        r.peak.von_mises_pa
    );
    eprintln!(
        "navier 16x16: w {w:.5e} vs {w0:.5e}; centre sxx {sxx:.5e} syy {syy:.5e} vs {s0:.5e}; peak {:.5e} vs corner {sc:.5e}",
        r.peak.von_mises_pa
    );
    // reactions carry the total load q a² (exact equilibrium of the discrete model)
    assert!((r.reaction_force_n[2] - q * a * a).abs() < 1e-9 * q * a * a);
    let sf = r.safety_factor.unwrap();
    assert!((sf - STEEL.yield_pa / r.peak.von_mises_pa).abs() < 1e-12 * sf);
}

/// Mesh convergence of the peak stress (the corner twist): on 4, 8, 16, 32 elements per side the
/// differences between successive peaks must shrink (by at least 1.5×; DKT moments converge
/// ~O(h)–O(h²)) and the finest must be within 2 % of the Navier corner value.
#[test]
fn peak_stress_converges_with_refinement() {
    let (a, t, q) = (0.1, 1e-3, 1e3);
    let s0 = 3f64.sqrt() * 6.0 * navier_corner_twist(a, q, STEEL.poisson) / (t * t);
    let peaks: Vec<f64> = [4, 8, 16, 32]
        .iter()
        .map(|&n| square_plate(n, a, t, q).1.peak.von_mises_pa)
        .collect();
    let diffs: Vec<f64> = peaks.windows(2).map(|w| (w[1] - w[0]).abs()).collect();
    for k in 1..diffs.len() {
        assert!(diffs[k] * 1.5 < diffs[k - 1], "peaks {peaks:?}");
    }
    assert!(
        (peaks[3] / s0 - 1.0).abs() < 0.01,
        "peaks {peaks:?} vs {s0}"
    );
}

/// Rotating the whole problem (mesh, loads) by a rotation R rotates the answer: von Mises fields
/// and displacement magnitudes are unchanged (rounding: 1e-9 relative), which checks the
/// local-to-global transform of every DOF type.
#[test]
fn results_are_invariant_under_rotation() {
    let mesh = TriMesh::rectangle(0.0, 0.1, 0.0, 0.04, 0.0, 10, 4);
    let n = mesh.triangles.len();
    let forces: Vec<[f64; 3]> = (0..n)
        .map(|t| {
            [
                0.3 * (t as f64).sin(),
                -0.2,
                1.0 + 0.5 * (t as f64 * 0.7).cos(),
            ]
        })
        .collect();
    let clamp = SupportSpec::NearPlane {
        point_m: [0.0; 3],
        normal: [1.0, 0.0, 0.0],
        distance_m: 1e-9,
        fixity: Fixity::Clamped,
    };
    let opts = FeaOptions {
        supports: clamp,
        ..Default::default()
    };
    let r0 = analyse(&mesh, &TriangleLoads::at_centroids(forces.clone()), &opts).unwrap();
    let rot = nalgebra::Rotation3::from_euler_angles(0.4, -1.1, 2.3);
    let rv = |v: [f64; 3]| -> [f64; 3] { (rot * nalgebra::Vector3::from(v)).into() };
    let mesh_r = TriMesh {
        vertices: mesh.vertices.iter().map(|&v| rv(v)).collect(),
        triangles: mesh.triangles.clone(),
    };
    let clamp_r = SupportSpec::NearPlane {
        point_m: [0.0; 3],
        normal: rv([1.0, 0.0, 0.0]),
        distance_m: 1e-9,
        fixity: Fixity::Clamped,
    };
    let opts_r = FeaOptions {
        supports: clamp_r,
        ..Default::default()
    };
    let loads_r = TriangleLoads::at_centroids(forces.iter().map(|&f| rv(f)).collect());
    let r1 = analyse(&mesh_r, &loads_r, &opts_r).unwrap();
    assert_eq!(r0.n_free_dofs, r1.n_free_dofs);
    let vmax = r0.peak.von_mises_pa;
    for t in 0..n {
        assert!((r0.field.von_mises_top_pa[t] - r1.field.von_mises_top_pa[t]).abs() < 1e-9 * vmax);
        assert!(
            (r0.field.von_mises_bottom_pa[t] - r1.field.von_mises_bottom_pa[t]).abs() < 1e-9 * vmax
        );
    }
    let norm = |d: &[f64; 6]| (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    for (a, b) in r0.displacement.iter().zip(&r1.displacement) {
        assert!((norm(a) - norm(b)).abs() < 1e-9 * r0.max_displacement_m);
    }
}
