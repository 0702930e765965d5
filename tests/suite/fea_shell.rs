//! Shell model checks on irregular and curved meshes: membrane patch test, equilibrium of the
//! frog-mounted shell under a random DEM-like load, determinism across thread counts, errors.

use mbopt::fea::{
    analyse, FeaError, FeaOptions, Fixity, Membrane, ShellMaterial, ShellModel, ShellSection,
    SupportSpec, Supports, TriangleLoads,
};
use mbopt::mesh::TriMesh;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::HashMap;

/// Rectangle [0, lx] × [0, ly] with every node jittered (edge nodes along their edge only, corners
/// fixed), so no two triangles are alike.
fn irregular_rectangle(lx: f64, ly: f64, nx: usize, ny: usize, seed: u64) -> TriMesh {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut m = TriMesh::rectangle(0.0, lx, 0.0, ly, 0.0, nx, ny);
    let (hx, hy) = (lx / nx as f64, ly / ny as f64);
    for v in &mut m.vertices {
        let on_x = v[0] == 0.0 || v[0] == lx;
        let on_y = v[1] == 0.0 || v[1] == ly;
        if !on_x {
            v[0] += rng.random_range(-0.3..0.3) * hx;
        }
        if !on_y {
            v[1] += rng.random_range(-0.3..0.3) * hy;
        }
    }
    m
}

/// Boundary edges (a, b) of a mesh: edges used by one triangle, oriented as in that triangle.
fn boundary_edges(m: &TriMesh) -> Vec<(usize, usize)> {
    let mut count: HashMap<(u32, u32), usize> = HashMap::new();
    for t in &m.triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            *count.entry((a.min(b), a.max(b))).or_default() += 1;
        }
    }
    let mut out = Vec::new();
    for t in &m.triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            if count[&(a.min(b), a.max(b))] == 1 {
                out.push((a as usize, b as usize));
            }
        }
    }
    out
}

/// Membrane patch test (Irons): an irregular mesh loaded on its boundary by the tractions of a
/// constant stress state (σxx, σyy, τxy), statically determinate supports. The CST must reproduce
/// the constant stress in every triangle and the linear displacement field exactly, and the
/// drilling rotation must equal the rigid rotation; tolerance 1e-8 relative (rounding after
/// a sparse solve with condition number ~1e6). Both membrane elements; for Allman's the
/// consistent edge load of a uniform traction T includes corner moments ∓ t L² (T·n)/12
/// (Simpson's rule on its quadratic edge displacement).
#[test]
fn membrane_patch_test_is_passed_exactly() {
    for membrane in [Membrane::Cst, Membrane::Allman] {
        patch_test(membrane);
    }
}

fn patch_test(membrane: Membrane) {
    let (lx, ly, t) = (0.1, 0.06, 2e-3);
    let mesh = irregular_rectangle(lx, ly, 6, 5, 3);
    let mat = ShellMaterial::default();
    let sig = [50e6, -20e6, 15e6];
    let mut f = vec![[0.0; 6]; mesh.vertices.len()];
    for (a, b) in boundary_edges(&mesh) {
        let (pa, pb) = (mesh.vertices[a], mesh.vertices[b]);
        // CCW boundary: outward normal of edge a→b is (dy, −dx)/len; traction σ·n·t·len/2 per end
        let (dx, dy) = (pb[0] - pa[0], pb[1] - pa[1]);
        let tr = [sig[0] * dy - sig[2] * dx, sig[2] * dy - sig[1] * dx];
        for node in [a, b] {
            f[node][0] += 0.5 * t * tr[0];
            f[node][1] += 0.5 * t * tr[1];
        }
        if membrane == Membrane::Allman {
            // T·n L = tr·(dy, −dx); moment t L² (T·n)/12 = t L (tr·(dy, −dx)) / 12
            let tn_l2 = tr[0] * dy - tr[1] * dx;
            f[b][5] += t * tn_l2 / 12.0;
            f[a][5] -= t * tn_l2 / 12.0;
        }
    }
    let mut s = Supports::free(mesh.vertices.len());
    s.fix_where(
        &mesh,
        Fixity::Mask([false, false, true, true, true, false]),
        |_| true,
    );
    s.fix_nodes(&[0], Fixity::Mask([true, true, false, false, false, false]))
        .unwrap();
    s.fix_nodes(
        &[6],
        Fixity::Mask([false, true, false, false, false, false]),
    )
    .unwrap(); // (lx, 0)
    let model = ShellModel::new(
        &mesh,
        mat,
        ShellSection {
            thickness_m: t,
            membrane,
            ..Default::default()
        },
        &s,
    )
    .unwrap();
    let r = model.solve_nodal(&f).unwrap();
    let scale = 50e6;
    for k in 0..mesh.triangles.len() {
        for st in [&r.field.tensor_top_pa[k], &r.field.tensor_bottom_pa[k]] {
            assert!((st[0] - sig[0]).abs() < 1e-8 * scale, "{st:?}");
            assert!((st[1] - sig[1]).abs() < 1e-8 * scale, "{st:?}");
            assert!((st[5] - sig[2]).abs() < 1e-8 * scale, "{st:?}");
        }
    }
    // displacement: ε = Dm⁻¹ σ, u = εxx x + (γ/2 − ω) y, v = (γ/2 + ω) x + εyy y, with ω fixed by v(lx, 0) = 0
    let (e, nu) = (mat.youngs_pa, mat.poisson);
    let exx = (sig[0] - nu * sig[1]) / e;
    let eyy = (sig[1] - nu * sig[0]) / e;
    let gam = sig[2] / mat.shear_modulus_pa();
    let omega = -0.5 * gam;
    let umax = r.max_displacement_m;
    for (p, d) in mesh.vertices.iter().zip(&r.displacement) {
        let u = exx * p[0] + (0.5 * gam - omega) * p[1];
        let v = (0.5 * gam + omega) * p[0] + eyy * p[1];
        assert!(
            (d[0] - u).abs() < 1e-8 * umax && (d[1] - v).abs() < 1e-8 * umax,
            "{d:?}"
        );
        assert!(
            (d[5] - omega).abs() < 1e-8 * omega.abs(),
            "θz {} vs ω {omega}",
            d[5]
        );
    }
    // statically determinate supports of a self-equilibrated load: zero reactions
    assert!(r.reaction_force_n.iter().all(|v| v.abs() < 1e-6));
}

/// A curved, mouldboard-like patch: x lateral, z up, the surface bent about the travel axis.
fn curved_patch(nx: usize, nz: usize, seed: u64) -> TriMesh {
    let mut m = irregular_rectangle(0.0625, 0.0375, nx, nz, seed);
    for v in &mut m.vertices {
        let (x, z) = (v[0], v[1]);
        // y(x, z): a twisted, curved sheet (not flat anywhere)
        *v = [
            x,
            0.3 * (z - 0.0625).powi(2) / 0.0625 - x * (0.8 + 4.0 * z),
            z,
        ];
    }
    m
}

fn random_soil_load(mesh: &TriMesh, seed: u64) -> TriangleLoads {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let normal: Vec<[f64; 3]> = (0..mesh.triangles.len())
        .map(|t| {
            let n = mesh.triangle_normal(t);
            let p = rng.random_range(0.0..2e3) * mesh.triangle_area(t); // up to 2 kPa
            [-p * n[0], -p * n[1], -p * n[2]]
        })
        .collect();
    let tangential: Vec<[f64; 3]> = normal
        .iter()
        .map(|f| {
            let s = 0.5 * (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt();
            [0.0, s, 0.0] // friction along travel, roughly tangential
        })
        .collect();
    TriangleLoads::from_parts(&normal, &tangential).unwrap()
}

/// The frog-mounted curved shell under a random normal + friction load is in equilibrium:
/// support reactions = −(total force) and −(total moment about the origin), to 1e-8 of the load
/// scale (the reactions are recovered element by element from the solved displacements, so this
/// checks assembly, transformation, load transfer and solve together).
#[test]
fn frog_mounted_curved_shell_is_in_equilibrium() {
    let mesh = curved_patch(12, 8, 5);
    let loads = random_soil_load(&mesh, 11);
    let r = analyse(&mesh, &loads, &FeaOptions::default()).unwrap();
    let f = loads.total_force();
    let m = loads.total_moment(&mesh, [0.0; 3]);
    let fs = f.iter().map(|v| v.abs()).fold(0.0, f64::max);
    for k in 0..3 {
        assert!(
            (r.reaction_force_n[k] + f[k]).abs() < 1e-8 * fs,
            "{:?} {f:?}",
            r.reaction_force_n
        );
        assert!(
            (r.reaction_moment_nm[k] + m[k]).abs() < 1e-8 * fs * 0.1,
            "{:?} {m:?}",
            r.reaction_moment_nm
        );
    }
    assert!(r.relative_residual < 1e-9);
    assert!(r.peak.von_mises_pa > 0.0 && r.safety_factor.unwrap() > 1.0);
    // the peak is not inside the clamped region (the clamped nodes do not move)
    let clamp = SupportSpec::default().resolve(&mesh).unwrap();
    let tri = mesh.triangles[r.peak.triangle];
    assert!(tri.iter().any(|&v| !clamp.fixed[v as usize][0]));
    // serialisable
    let j = serde_json::to_string(&r).unwrap();
    let back: mbopt::fea::StressResult = serde_json::from_str(&j).unwrap();
    assert_eq!(back.peak, r.peak);
    let sum = r.summary();
    assert_eq!(sum.design_peak, r.design_peak);
    assert!(serde_json::to_string(&sum).unwrap().len() < 1000);
}

/// Same inputs, 1 and 3 rayon threads: bit-identical fields, displacements and reactions.
#[test]
fn results_do_not_depend_on_thread_count() {
    let mesh = curved_patch(14, 9, 8);
    let loads = random_soil_load(&mesh, 2);
    let run = |n| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
            .install(|| analyse(&mesh, &loads, &FeaOptions::default()).unwrap())
    };
    let (a, b) = (run(1), run(3));
    assert_eq!(a.field, b.field);
    assert_eq!(a.displacement, b.displacement);
    assert_eq!(a.reaction_force_n, b.reaction_force_n);
    assert_eq!(a.peak, b.peak);
}

#[test]
fn bad_inputs_give_typed_errors() {
    let mesh = curved_patch(4, 3, 1);
    let loads = random_soil_load(&mesh, 1);
    // a single pinned node leaves rotations free
    let pinned = FeaOptions {
        supports: SupportSpec::Nodes {
            nodes: vec![0],
            fixity: Fixity::Pinned,
        },
        ..Default::default()
    };
    assert!(matches!(
        analyse(&mesh, &loads, &pinned),
        Err(FeaError::Unsupported { free_modes: 3, .. })
    ));
    let thin = FeaOptions {
        section: ShellSection {
            thickness_m: -1e-3,
            ..Default::default()
        },
        ..Default::default()
    };
    let e = analyse(&mesh, &loads, &thin).unwrap_err();
    assert!(e.to_string().contains("thickness_m = -0.001"), "{e}");
    let mut bad = mesh.clone();
    bad.triangles[2] = [0, 1, 999];
    assert!(matches!(
        analyse(&bad, &loads, &FeaOptions::default()),
        Err(FeaError::BadIndex {
            triangle: 2,
            vertex: 999,
            ..
        })
    ));
    let short = TriangleLoads::at_centroids(vec![[0.0; 3]; 3]);
    assert!(matches!(
        analyse(&mesh, &short, &FeaOptions::default()),
        Err(FeaError::LoadCount { .. })
    ));
    // options deserialise with defaults and reject unknown fields
    let o: FeaOptions =
        serde_json::from_str(r#"{"section": {"thickness_m": 0.003, "drilling_factor": 0.001}}"#)
            .unwrap();
    assert_eq!(o.section.thickness_m, 0.003);
    assert_eq!(o.supports, SupportSpec::default());
    assert!(serde_json::from_str::<FeaOptions>(r#"{"thickness": 0.003}"#).is_err());
}

/// Mesh convergence of the design peak (outside the mount margin) on the frog-mounted curved
/// sheet under uniform pressure (a load independent of the mesh): successive differences on
/// 8×5 … 128×80 cells must shrink and the last step change by under 5 % (measured 2.9 %: 13.29 →
/// 13.68 MPa). The raw peak is not required to converge: it sits on a corner of the rigid clamp,
/// where plate theory is singular (measured 12.7 → 37.3 MPa over the same meshes).
#[test]
fn design_peak_converges_on_the_curved_sheet() {
    let peaks: Vec<(f64, f64)> = [1, 2, 4, 8, 16]
        .iter()
        .map(|&k| {
            let mut m = TriMesh::rectangle(0.0, 0.0625, 0.0, 0.0375, 0.0, 8 * k, 5 * k);
            for v in &mut m.vertices {
                let (x, z) = (v[0], v[1]);
                *v = [
                    x,
                    0.3 * (z - 0.0625).powi(2) / 0.0625 - x * (0.8 + 4.0 * z),
                    z,
                ];
            }
            let r = analyse(
                &m,
                &TriangleLoads::uniform_pressure(&m, 5e3),
                &FeaOptions::default(),
            )
            .unwrap();
            (r.design_peak.unwrap().von_mises_pa, r.peak.von_mises_pa)
        })
        .collect();
    eprintln!("curved sheet (design, raw) peaks: {peaks:?}");
    let d: Vec<f64> = peaks.windows(2).map(|w| (w[1].0 - w[0].0).abs()).collect();
    for k in 1..d.len() {
        assert!(d[k] < d[k - 1], "{peaks:?}");
    }
    let last = peaks[peaks.len() - 1].0;
    assert!(d[d.len() - 1] < 0.05 * last, "{peaks:?}");
}

fn curved_sheet(k: usize) -> TriMesh {
    let mut m = TriMesh::rectangle(0.0, 0.0625, 0.0, 0.0375, 0.0, 8 * k, 5 * k);
    for v in &mut m.vertices {
        let (x, z) = (v[0], v[1]);
        *v = [
            x,
            0.3 * (z - 0.0625).powi(2) / 0.0625 - x * (0.8 + 4.0 * z),
            z,
        ];
    }
    m
}

/// The drilling penalty only removes a spurious mode: on the curved sheet the design peak and
/// the largest displacement change by under 0.5 % for α from 1e-4 to 1e-2 (measured 0.1 %).
#[test]
fn drilling_penalty_does_not_change_the_answer() {
    let m = curved_sheet(3);
    let loads = TriangleLoads::uniform_pressure(&m, 5e3);
    let run = |a: f64| {
        let o = FeaOptions {
            section: ShellSection {
                drilling_factor: a,
                ..Default::default()
            },
            ..Default::default()
        };
        let r = analyse(&m, &loads, &o).unwrap();
        (r.design_peak.unwrap().von_mises_pa, r.max_displacement_m)
    };
    let base = run(1e-3);
    for a in [1e-4, 1e-2] {
        let r = run(a);
        assert!((r.0 / base.0 - 1.0).abs() < 5e-3, "{a}: {r:?} vs {base:?}");
        assert!((r.1 / base.1 - 1.0).abs() < 5e-3, "{a}: {r:?} vs {base:?}");
    }
}

/// Changing the thickness of an assembled model (numeric refactorisation on the kept symbolic
/// one) gives bit-for-bit the result of a fresh model; and halving the thickness raises the peak
/// by a factor between the pure-membrane 2 (σ ∝ 1/t) and the pure-bending 4 (σ ∝ 1/t²), the
/// curved sheet carrying the pressure partly by membrane action (measured 2.85).
#[test]
fn section_update_reuses_the_factorisation() {
    let m = curved_sheet(2);
    let loads = TriangleLoads::uniform_pressure(&m, 5e3);
    let supports = SupportSpec::default().resolve(&m).unwrap();
    let thin = ShellSection {
        thickness_m: 1e-3,
        ..Default::default()
    };
    let mut model = ShellModel::new(
        &m,
        ShellMaterial::default(),
        ShellSection::default(),
        &supports,
    )
    .unwrap();
    let thick = model.solve_loads(&loads).unwrap();
    model.set_section(thin).unwrap();
    let updated = model.solve_loads(&loads).unwrap();
    let fresh = ShellModel::new(&m, ShellMaterial::default(), thin, &supports)
        .unwrap()
        .solve_loads(&loads)
        .unwrap();
    assert_eq!(updated.field, fresh.field);
    assert_eq!(updated.displacement, fresh.displacement);
    let ratio = updated.design_peak.unwrap().von_mises_pa / thick.design_peak.unwrap().von_mises_pa;
    assert!(ratio > 2.0 && ratio < 4.0, "{ratio}");
}
