//! Numerical stability of the surface generator at the extremes of the design bounds (issue 2, item 6):
//! every corner and random interior points give either a valid mesh (checked inside `generate`: finite,
//! no degenerate or flipped triangle, one boundary loop, area within tolerance of the quadrature) or a
//! clear error naming the broken constraint.

use mbopt::config::design::bounds;
use mbopt::geometry::{paper, GeometryError, ProfileSpec, SurfaceSpec};
use proptest::prelude::*;

/// Design variables the search moves, full scale: (γ0°, θ0°, Δθ°, q mm, Δh mm, ellipse x mm, ellipse z mm).
fn spec(v: [f64; 7], modified: bool) -> SurfaceSpec {
    let s = 0.25e-3;
    let base = if modified {
        paper::modified(0.25, 0.004)
    } else {
        paper::literature(0.25, 0.004)
    };
    SurfaceSpec {
        gamma0: v[0].to_radians(),
        theta0: v[1].to_radians(),
        dtheta: v[2].to_radians(),
        q: v[3] * s,
        dh: v[4] * s,
        profile: if modified {
            ProfileSpec::Modified {
                semi_x: Some(v[5] * s),
                semi_z: Some(v[6] * s),
            }
        } else {
            base.profile
        },
        ..base
    }
}

/// Either a valid surface with the area checks (`Ok(true)`), or an error whose message names the cause
/// (`Ok(false)`).
fn check(s: &SurfaceSpec) -> Result<bool, String> {
    match s.generate() {
        Ok(surf) => {
            let rel = (surf.area_mesh - surf.area_quadrature).abs() / surf.area_quadrature;
            if rel > s.area_tolerance {
                return Err(format!("area off by {rel}"));
            }
            if surf.mesh.vertices.iter().flatten().any(|c| !c.is_finite()) {
                return Err("non-finite vertex".into());
            }
            Ok(true)
        }
        Err(e) => {
            let msg = e.to_string();
            let named = match &e {
                GeometryError::ThetaTooLarge(_) => msg.contains("90°"),
                GeometryError::Profile(_) => msg.contains("not constructible"),
                GeometryError::SliceShape { .. } => msg.contains("smaller than"),
                _ => false,
            };
            if named {
                Ok(false)
            } else {
                Err(format!("unexpected failure: {msg}"))
            }
        }
    }
}

/// Search bounds of the design study (inside the config's allowed ranges): ellipse semi-axes from half to
/// twice the through-C defaults (200 mm and R1 − a ≈ 150 mm).
const LO: [f64; 7] = [
    bounds::GAMMA0_DEG.0,
    bounds::THETA0_DEG.0,
    bounds::DTHETA_DEG.0,
    bounds::Q_MM.0,
    bounds::DH_MM.0,
    100.0,
    75.0,
];
const HI: [f64; 7] = [
    bounds::GAMMA0_DEG.1,
    bounds::THETA0_DEG.1,
    bounds::DTHETA_DEG.1,
    bounds::Q_MM.1,
    bounds::DH_MM.1,
    400.0,
    300.0,
];

#[test]
fn every_corner_is_valid_or_refused_clearly() {
    // Meshes per design: [literature (5 variables, 32 corners), modified (7 variables, 128 corners)].
    let mut valid = [0; 2];
    for modified in [false, true] {
        let dims = if modified { 7 } else { 5 };
        for mask in 0..(1u32 << dims) {
            let mut v = [0.0; 7];
            for k in 0..7 {
                v[k] = if k < dims && mask & (1 << k) != 0 {
                    HI[k]
                } else {
                    LO[k]
                };
            }
            match check(&spec(v, modified)) {
                Ok(true) => valid[modified as usize] += 1,
                Ok(false) => {}
                Err(e) => panic!("corner {v:?} (modified: {modified}): {e}"),
            }
        }
    }
    // A quarter of the corners have θ0 + Δθ = 65° + 40° = 105° and are refused (8 of 32, 32 of 128). Of the
    // other 96 modified corners, the quarter with Δh = −25 mm and the vertical semi-axis at 300 mm (75 mm at
    // 1/4 scale, above R1 = 66.6 mm) are refused as not constructible (24). The remaining 24 + 72 = 96 of the
    // 160 corners mesh.
    assert_eq!(valid, [24, 72], "corners that produced a mesh");
}

#[test]
fn area_converges_under_refinement() {
    for s in [paper::literature(0.25, 0.008), paper::modified(0.25, 0.008)] {
        let mut areas = Vec::new();
        for edge in [0.008, 0.004, 0.002] {
            let mut t = s;
            t.edge = edge;
            t.area_tolerance = 0.05; // measure the raw mesh, no automatic refinement
            areas.push(t.generate().unwrap().area_mesh);
        }
        let quad = s.quadrature_area().unwrap();
        let errs: Vec<f64> = areas.iter().map(|a| (a - quad).abs()).collect();
        // Linear triangles: error O(h²), so halving the edge cuts it ~4×; demand at least 2×.
        assert!(
            errs[1] < errs[0] / 2.0 && errs[2] < errs[1] / 2.0,
            "{errs:?}"
        );
        assert!(
            errs[2] / quad < 1e-4,
            "finest mesh off by {}",
            errs[2] / quad
        );
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, .. ProptestConfig::default() })]
    #[test]
    fn random_designs_are_valid_or_refused(
        t in proptest::array::uniform7(0.0f64..1.0),
        modified in proptest::bool::ANY,
    ) {
        let mut v = [0.0; 7];
        for k in 0..7 {
            v[k] = LO[k] + t[k] * (HI[k] - LO[k]);
        }
        let s = spec(v, modified);
        prop_assert!(check(&s).is_ok(), "{:?}: {:?}", v, check(&s));
    }
}
