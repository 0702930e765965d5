//! Membrane part of the flat shell, two choices ([`Membrane`]):
//!
//! * CST (Turner et al. 1956) with a drilling penalty that ties the nodal normal rotation to the
//!   in-plane rotation (Hughes & Brezzi 1989);
//! * Allman's triangle with vertex rotations (Allman 1984, "A compatible triangular element
//!   including vertex rotations for plane elasticity analysis", Comput. Struct. 19:1–8): the
//!   6-node quadratic (LST) field with the mid-side displacements of side i→j condensed onto the
//!   corner rotations, u_m = (uᵢ+uⱼ)/2 + (yⱼ−yᵢ)(θⱼ−θᵢ)/8, v_m = (vᵢ+vⱼ)/2 − (xⱼ−xᵢ)(θⱼ−θᵢ)/8
//!   (the normal displacement of the side is quadratic with end slopes set by θ); its spurious
//!   mode (equal θ, no displacement) is removed by the penalty ½ α G t A (θ̄ − ω_c)² at the
//!   centroid. It is much less stiff than the CST in in-plane bending and on curved shells.
//!
//! Local 2D corner coordinates (x, y) in the element plane. With bᵢ = yⱼ − yₖ, cᵢ = xₖ − xⱼ
//! (i, j, k cyclic) and 2A = b₁c₂ − b₂c₁: ε = [u,x; v,y; u,y + v,x] = Bm·[u₁ v₁ u₂ v₂ u₃ v₃],
//! Bm = 1/(2A)·[[bᵢ, 0], [0, cᵢ], [cᵢ, bᵢ]]; Km = t A Bmᵀ Dm Bm.
//! Drilling: ω = ½(v,x − u,y) (constant on a CST); energy ½ α G t Σᵢ (A/3)(θzᵢ − ω)².

use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};

/// Which membrane element the flat shell uses.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default, schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum Membrane {
    /// Allman's triangle with vertex rotations (default: converges faster on curved shells).
    #[default]
    Allman,
    /// Constant-strain triangle with a drilling penalty.
    Cst,
}

/// Membrane strain-displacement matrix (3 × 6) of a CST with local corners `xy`.
pub fn strain_matrix(xy: &[[f64; 2]; 3]) -> SMatrix<f64, 3, 6> {
    let (b, c, two_a) = coefficients(xy);
    let mut bm = SMatrix::<f64, 3, 6>::zeros();
    for i in 0..3 {
        bm[(0, 2 * i)] = b[i] / two_a;
        bm[(1, 2 * i + 1)] = c[i] / two_a;
        bm[(2, 2 * i)] = c[i] / two_a;
        bm[(2, 2 * i + 1)] = b[i] / two_a;
    }
    bm
}

/// bᵢ, cᵢ and 2A of the linear shape functions Nᵢ = (aᵢ + bᵢ x + cᵢ y)/(2A).
fn coefficients(xy: &[[f64; 2]; 3]) -> ([f64; 3], [f64; 3], f64) {
    let mut b = [0.0; 3];
    let mut c = [0.0; 3];
    for i in 0..3 {
        let j = (i + 1) % 3;
        let k = (i + 2) % 3;
        b[i] = xy[j][1] - xy[k][1];
        c[i] = xy[k][0] - xy[j][0];
    }
    let two_a = b[0] * c[1] - b[1] * c[0];
    (b, c, two_a)
}

/// Row vector r with ω = r·[u₁ v₁ u₂ v₂ u₃ v₃] (in-plane rigid rotation of the CST).
fn rotation_row(xy: &[[f64; 2]; 3]) -> SVector<f64, 6> {
    let (b, c, two_a) = coefficients(xy);
    let mut r = SVector::<f64, 6>::zeros();
    for i in 0..3 {
        // v,x = Σ bᵢ vᵢ / 2A, u,y = Σ cᵢ uᵢ / 2A.
        r[2 * i] = -0.5 * c[i] / two_a;
        r[2 * i + 1] = 0.5 * b[i] / two_a;
    }
    r
}

/// Membrane + drilling stiffness (9 × 9) in local DOF order [u₁ v₁ θz₁ u₂ v₂ θz₂ u₃ v₃ θz₃].
///
/// `dm` is the plane-stress matrix [Pa], `t` the thickness [m], `g_drill` = α G [Pa].
pub fn stiffness(
    xy: &[[f64; 2]; 3],
    dm: &[[f64; 3]; 3],
    t: f64,
    g_drill: f64,
) -> SMatrix<f64, 9, 9> {
    let bm = strain_matrix(xy);
    let (_, _, two_a) = coefficients(xy);
    let area = 0.5 * two_a;
    let d = SMatrix::<f64, 3, 3>::from_fn(|i, j| dm[i][j]);
    let k6 = bm.transpose() * d * bm * (t * area);
    // Drilling: for each corner i, the constraint row gᵢ with gᵢ·q = θzᵢ − ω.
    let r = rotation_row(xy);
    let mut k = SMatrix::<f64, 9, 9>::zeros();
    let map = |a: usize| 3 * (a / 2) + a % 2; // (u,v) index 0..6 -> 0..9
    for a in 0..6 {
        for b in 0..6 {
            k[(map(a), map(b))] = k6[(a, b)];
        }
    }
    let w = g_drill * t * area / 3.0;
    for i in 0..3 {
        let mut g = SVector::<f64, 9>::zeros();
        for a in 0..6 {
            g[map(a)] = -r[a];
        }
        g[3 * i + 2] = 1.0;
        k += g * g.transpose() * w;
    }
    k
}

/// LST strain matrix (3 × 12, DOFs [u v] of corners 1–3 then mid-sides 12, 23, 31) at area
/// coordinates `l`; also the rotation row ω = ½(v,x − u,y) (12).
fn lst_strain(xy: &[[f64; 2]; 3], l: [f64; 3]) -> (SMatrix<f64, 3, 12>, SVector<f64, 12>) {
    let (b, c, two_a) = coefficients(xy);
    // derivatives of the six quadratic shape functions
    let mut dx = [0.0; 6];
    let mut dy = [0.0; 6];
    for i in 0..3 {
        dx[i] = (4.0 * l[i] - 1.0) * b[i] / two_a;
        dy[i] = (4.0 * l[i] - 1.0) * c[i] / two_a;
        let j = (i + 1) % 3;
        dx[3 + i] = 4.0 * (l[j] * b[i] + l[i] * b[j]) / two_a;
        dy[3 + i] = 4.0 * (l[j] * c[i] + l[i] * c[j]) / two_a;
    }
    let mut bm = SMatrix::<f64, 3, 12>::zeros();
    let mut w = SVector::<f64, 12>::zeros();
    for n in 0..6 {
        bm[(0, 2 * n)] = dx[n];
        bm[(1, 2 * n + 1)] = dy[n];
        bm[(2, 2 * n)] = dy[n];
        bm[(2, 2 * n + 1)] = dx[n];
        w[2 * n] = -0.5 * dy[n];
        w[2 * n + 1] = 0.5 * dx[n];
    }
    (bm, w)
}

/// Allman's map from [u₁ v₁ θ₁ u₂ v₂ θ₂ u₃ v₃ θ₃] to the 12 LST DOFs.
fn allman_map(xy: &[[f64; 2]; 3]) -> SMatrix<f64, 12, 9> {
    let mut t = SMatrix::<f64, 12, 9>::zeros();
    for i in 0..3 {
        t[(2 * i, 3 * i)] = 1.0;
        t[(2 * i + 1, 3 * i + 1)] = 1.0;
        let j = (i + 1) % 3;
        let (dxs, dys) = (xy[j][0] - xy[i][0], xy[j][1] - xy[i][1]);
        let (ru, rv) = (6 + 2 * i, 7 + 2 * i);
        t[(ru, 3 * i)] = 0.5;
        t[(ru, 3 * j)] = 0.5;
        t[(ru, 3 * i + 2)] = -dys / 8.0;
        t[(ru, 3 * j + 2)] = dys / 8.0;
        t[(rv, 3 * i + 1)] = 0.5;
        t[(rv, 3 * j + 1)] = 0.5;
        t[(rv, 3 * i + 2)] = dxs / 8.0;
        t[(rv, 3 * j + 2)] = -dxs / 8.0;
    }
    t
}

/// Membrane strain (3 × 9, DOFs [u v θz] per corner) at area coordinates `l`.
pub fn strain_rows(kind: Membrane, xy: &[[f64; 2]; 3], l: [f64; 3]) -> SMatrix<f64, 3, 9> {
    match kind {
        Membrane::Cst => {
            let b6 = strain_matrix(xy);
            let mut b = SMatrix::<f64, 3, 9>::zeros();
            for a in 0..6 {
                b.set_column(3 * (a / 2) + a % 2, &b6.column(a));
            }
            b
        }
        Membrane::Allman => lst_strain(xy, l).0 * allman_map(xy),
    }
}

/// Membrane + drilling stiffness (9 × 9) of the chosen element, DOF order as [`stiffness`].
pub fn stiffness_of(
    kind: Membrane,
    xy: &[[f64; 2]; 3],
    dm: &[[f64; 3]; 3],
    t: f64,
    g_drill: f64,
) -> SMatrix<f64, 9, 9> {
    match kind {
        Membrane::Cst => stiffness(xy, dm, t, g_drill),
        Membrane::Allman => allman_stiffness(xy, dm, t, g_drill),
    }
}

/// Allman triangle stiffness: Tᵀ K_LST T (K_LST by the 3 mid-side point rule, exact for its
/// quadratic integrand) plus the centroid drilling penalty.
pub fn allman_stiffness(
    xy: &[[f64; 2]; 3],
    dm: &[[f64; 3]; 3],
    t: f64,
    g_drill: f64,
) -> SMatrix<f64, 9, 9> {
    let (_, _, two_a) = coefficients(xy);
    let area = 0.5 * two_a;
    let d = SMatrix::<f64, 3, 3>::from_fn(|i, j| dm[i][j]);
    let tm = allman_map(xy);
    let mut k12 = SMatrix::<f64, 12, 12>::zeros();
    for l in [[0.5, 0.5, 0.0], [0.0, 0.5, 0.5], [0.5, 0.0, 0.5]] {
        let (b, _) = lst_strain(xy, l);
        k12 += b.transpose() * d * b * (t * area / 3.0);
    }
    let mut k = tm.transpose() * k12 * tm;
    let (_, w) = lst_strain(xy, [1.0 / 3.0; 3]);
    let mut g = -(tm.transpose() * w);
    for i in 0..3 {
        g[3 * i + 2] += 1.0 / 3.0;
    }
    k += g * g.transpose() * (g_drill * t * area);
    k
}

#[cfg(test)]
mod tests {
    use super::*;

    const XY: [[f64; 2]; 3] = [[0.0, 0.0], [0.7, 0.1], [0.2, 0.5]];

    #[test]
    fn strain_of_linear_field_is_exact() {
        // u = 1e-3 x + 2e-3 y, v = -4e-3 x + 3e-3 y: ε = (1e-3, 3e-3, -2e-3); a CST reproduces any
        // linear field exactly, so the tolerance is rounding (1e-15 relative).
        let bm = strain_matrix(&XY);
        let mut q = SVector::<f64, 6>::zeros();
        for (i, p) in XY.iter().enumerate() {
            q[2 * i] = 1e-3 * p[0] + 2e-3 * p[1];
            q[2 * i + 1] = -4e-3 * p[0] + 3e-3 * p[1];
        }
        let e = bm * q;
        assert!((e[0] - 1e-3).abs() < 1e-15 && (e[1] - 3e-3).abs() < 1e-15);
        assert!((e[2] + 2e-3).abs() < 1e-15);
        // ω = ½(v,x − u,y) = ½(−4e-3 − 2e-3) = −3e-3.
        let w = rotation_row(&XY).dot(&q);
        assert!((w + 3e-3).abs() < 1e-15);
        // Allman: the same linear field with θ = ω at every corner gives the same strain anywhere
        let mut q9 = SVector::<f64, 9>::zeros();
        for i in 0..3 {
            q9[3 * i] = q[2 * i];
            q9[3 * i + 1] = q[2 * i + 1];
            q9[3 * i + 2] = -3e-3;
        }
        for l in [[1.0 / 3.0; 3], [1.0, 0.0, 0.0], [0.2, 0.5, 0.3]] {
            let e = strain_rows(Membrane::Allman, &XY, l) * q9;
            assert!(
                (e[0] - 1e-3).abs() < 1e-15 && (e[1] - 3e-3).abs() < 1e-15,
                "{e}"
            );
            assert!((e[2] + 2e-3).abs() < 1e-15, "{e}");
        }
        // and no drilling energy
        let dm = [[1.0, 0.3, 0.0], [0.3, 1.0, 0.0], [0.0, 0.0, 0.35]];
        let k = allman_stiffness(&XY, &dm, 1.0, 1.0);
        let e_lin = (q9.transpose() * k * q9)[0];
        let e_ref = {
            let s = SMatrix::<f64, 3, 3>::from_fn(|i, j| dm[i][j]);
            let eps = SVector::<f64, 3>::new(1e-3, 3e-3, -2e-3);
            (eps.transpose() * s * eps)[0] * 0.5 * (XY[1][0] * XY[2][1] - XY[2][0] * XY[1][1])
        };
        assert!((e_lin - e_ref).abs() < 1e-12 * e_ref, "{e_lin} {e_ref}");
    }

    /// Allman + centroid penalty: exactly three zero-energy modes (2 translations, rotation with
    /// θ = ω); the element's own spurious mode (equal θ, no displacement) is gone.
    #[test]
    fn allman_has_three_rigid_modes() {
        let dm = [[1.0, 0.3, 0.0], [0.3, 1.0, 0.0], [0.0, 0.0, 0.35]];
        let k = allman_stiffness(&XY, &dm, 1.0, 1e-3);
        let eig = k.symmetric_eigen().eigenvalues;
        let max = eig.amax();
        let zeros = eig.iter().filter(|&&e| e.abs() < 1e-12 * max).count();
        assert_eq!(zeros, 3, "{eig}");
        assert!(eig.iter().all(|&e| e > -1e-12 * max));
    }
}
