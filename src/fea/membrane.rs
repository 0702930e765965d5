//! Membrane part of the flat shell: constant-strain triangle (CST; Turner et al. 1956) with a
//! drilling penalty that ties the normal rotation to the in-plane rotation (Hughes & Brezzi 1989).
//!
//! Local 2D corner coordinates (x, y) in the element plane. With bᵢ = yⱼ − yₖ, cᵢ = xₖ − xⱼ
//! (i, j, k cyclic) and 2A = b₁c₂ − b₂c₁: ε = [u,x; v,y; u,y + v,x] = Bm·[u₁ v₁ u₂ v₂ u₃ v₃],
//! Bm = 1/(2A)·[[bᵢ, 0], [0, cᵢ], [cᵢ, bᵢ]]; Km = t A Bmᵀ Dm Bm.
//! Drilling: ω = ½(v,x − u,y) (constant on a CST); energy ½ α G t Σᵢ (A/3)(θzᵢ − ω)².

use nalgebra::{SMatrix, SVector};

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
    }
}
