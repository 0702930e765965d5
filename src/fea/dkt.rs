//! Discrete Kirchhoff Triangle plate-bending element (Batoz, Bathe & Ho 1980, "A study of
//! three-node triangular plate bending elements", IJNME 15:1771–1812, eqs. 4.27–4.30).
//!
//! Local DOF per corner: (w, θx, θy) with θx = ∂w/∂y, θy = −∂w/∂x (right-hand rotation vectors).
//! Normal rotations βx = −∂w/∂x = θy, βy = −∂w/∂y = −θx are interpolated as βx = Hxᵀ U,
//! βy = Hyᵀ U with the six quadratic shape functions N₁…N₆ (corners 1–3, mid-sides 4: 23, 5: 31,
//! 6: 12) and the side coefficients a, b, c, d, e of the paper. Curvature
//! κ = [βx,x; βy,y; βx,y + βy,x] = B(ξ, η) U; M = Db κ with Db = D·[[1,ν,0],[ν,1,0],[0,0,(1−ν)/2]].
//! B is linear in (ξ, η), so the 3-point rule integrates Kb = ∫ Bᵀ Db B dA exactly.

use nalgebra::{SMatrix, SVector};

/// Side coefficients (a, b, c, d, e) for sides k = 4 (23), 5 (31), 6 (12).
struct Sides {
    a: [f64; 3],
    b: [f64; 3],
    c: [f64; 3],
    d: [f64; 3],
    e: [f64; 3],
}

fn sides(xy: &[[f64; 2]; 3]) -> Sides {
    let pairs = [(1, 2), (2, 0), (0, 1)];
    let mut s = Sides {
        a: [0.0; 3],
        b: [0.0; 3],
        c: [0.0; 3],
        d: [0.0; 3],
        e: [0.0; 3],
    };
    for (k, &(i, j)) in pairs.iter().enumerate() {
        let x = xy[i][0] - xy[j][0];
        let y = xy[i][1] - xy[j][1];
        let l2 = x * x + y * y;
        s.a[k] = -x / l2;
        s.b[k] = 0.75 * x * y / l2;
        s.c[k] = (0.25 * x * x - 0.5 * y * y) / l2;
        s.d[k] = -y / l2;
        s.e[k] = (0.25 * y * y - 0.5 * x * x) / l2;
    }
    s
}

/// Hx and Hy for given values (or derivatives) of N₁…N₆; linear in `n`.
fn h_vectors(s: &Sides, n: [f64; 6]) -> (SVector<f64, 9>, SVector<f64, 9>) {
    let (a, b, c, d, e) = (&s.a, &s.b, &s.c, &s.d, &s.e);
    // index k-4 for mid-side k
    let (n4, n5, n6) = (n[3], n[4], n[5]);
    let hx = SVector::<f64, 9>::from([
        1.5 * (a[2] * n6 - a[1] * n5),
        b[1] * n5 + b[2] * n6,
        n[0] - c[1] * n5 - c[2] * n6,
        1.5 * (a[0] * n4 - a[2] * n6),
        b[2] * n6 + b[0] * n4,
        n[1] - c[2] * n6 - c[0] * n4,
        1.5 * (a[1] * n5 - a[0] * n4),
        b[0] * n4 + b[1] * n5,
        n[2] - c[0] * n4 - c[1] * n5,
    ]);
    let hy = SVector::<f64, 9>::from([
        1.5 * (d[2] * n6 - d[1] * n5),
        -n[0] + e[1] * n5 + e[2] * n6,
        -b[1] * n5 - b[2] * n6,
        1.5 * (d[0] * n4 - d[2] * n6),
        -n[1] + e[2] * n6 + e[0] * n4,
        -b[2] * n6 - b[0] * n4,
        1.5 * (d[1] * n5 - d[0] * n4),
        -n[2] + e[0] * n4 + e[1] * n5,
        -b[0] * n4 - b[1] * n5,
    ]);
    (hx, hy)
}

/// ∂N/∂ξ and ∂N/∂η of the six quadratic shape functions at (ξ, η).
fn shape_derivatives(xi: f64, eta: f64) -> ([f64; 6], [f64; 6]) {
    let l = 1.0 - xi - eta;
    let d_xi = [
        -3.0 + 4.0 * (xi + eta),
        4.0 * xi - 1.0,
        0.0,
        4.0 * eta,
        -4.0 * eta,
        4.0 * (l - xi),
    ];
    let d_eta = [
        -3.0 + 4.0 * (xi + eta),
        0.0,
        4.0 * eta - 1.0,
        4.0 * xi,
        4.0 * (l - eta),
        -4.0 * xi,
    ];
    (d_xi, d_eta)
}

/// Curvature-displacement matrix B (3 × 9) at area coordinates (ξ, η).
pub fn curvature_matrix(xy: &[[f64; 2]; 3], xi: f64, eta: f64) -> SMatrix<f64, 3, 9> {
    let s = sides(xy);
    let (x21, y21) = (xy[1][0] - xy[0][0], xy[1][1] - xy[0][1]);
    let (x31, y31) = (xy[2][0] - xy[0][0], xy[2][1] - xy[0][1]);
    let det = x21 * y31 - x31 * y21;
    let (d_xi, d_eta) = shape_derivatives(xi, eta);
    let (hx_xi, hy_xi) = h_vectors(&s, d_xi);
    let (hx_eta, hy_eta) = h_vectors(&s, d_eta);
    let mut b = SMatrix::<f64, 3, 9>::zeros();
    for j in 0..9 {
        b[(0, j)] = (y31 * hx_xi[j] - y21 * hx_eta[j]) / det;
        b[(1, j)] = (-x31 * hy_xi[j] + x21 * hy_eta[j]) / det;
        b[(2, j)] = (-x31 * hx_xi[j] + x21 * hx_eta[j] + y31 * hy_xi[j] - y21 * hy_eta[j]) / det;
    }
    b
}

/// Bending stiffness (9 × 9) in local DOF order [w₁ θx₁ θy₁ w₂ θx₂ θy₂ w₃ θx₃ θy₃].
///
/// `db` is the bending constitutive matrix D·[[1,ν,0],[ν,1,0],[0,0,(1−ν)/2]] [N·m].
pub fn stiffness(xy: &[[f64; 2]; 3], db: &SMatrix<f64, 3, 3>) -> SMatrix<f64, 9, 9> {
    let (x21, y21) = (xy[1][0] - xy[0][0], xy[1][1] - xy[0][1]);
    let (x31, y31) = (xy[2][0] - xy[0][0], xy[2][1] - xy[0][1]);
    let det = x21 * y31 - x31 * y21;
    // Strang & Fix 3-point rule, degree 2, weights 1/6 in (ξ, η) (∫ dξ dη = 1/2), dA = det dξ dη.
    const GAUSS: [(f64, f64); 3] = [
        (1.0 / 6.0, 1.0 / 6.0),
        (2.0 / 3.0, 1.0 / 6.0),
        (1.0 / 6.0, 2.0 / 3.0),
    ];
    let mut k = SMatrix::<f64, 9, 9>::zeros();
    for &(xi, eta) in &GAUSS {
        let b = curvature_matrix(xy, xi, eta);
        k += b.transpose() * db * b * (det / 6.0);
    }
    k
}

#[cfg(test)]
mod tests {
    use super::*;

    /// DKT passes the constant-curvature patch test: a quadratic w is reproduced exactly
    /// (w along each side is cubic Hermite, βs and βn linear), so the tolerance is rounding.
    #[test]
    fn quadratic_deflection_gives_exact_constant_curvature() {
        let xy = [[0.1, -0.05], [0.9, 0.2], [0.3, 0.7]];
        let (a, b, c) = (0.8, -0.3, 0.45); // w = ½ a x² + ½ b y² + c x y
        let mut u = SVector::<f64, 9>::zeros();
        for (i, p) in xy.iter().enumerate() {
            let (x, y) = (p[0], p[1]);
            u[3 * i] = 0.5 * a * x * x + 0.5 * b * y * y + c * x * y;
            u[3 * i + 1] = b * y + c * x; // θx = ∂w/∂y
            u[3 * i + 2] = -(a * x + c * y); // θy = −∂w/∂x
        }
        for &(xi, eta) in &[(0.2, 0.3), (0.0, 0.0), (1.0, 0.0), (0.1, 0.85)] {
            let k = curvature_matrix(&xy, xi, eta) * u;
            // κ = [βx,x; βy,y; βx,y + βy,x] = [−w,xx; −w,yy; −2 w,xy]
            assert!((k[0] + a).abs() < 1e-12, "{k}");
            assert!((k[1] + b).abs() < 1e-12, "{k}");
            assert!((k[2] + 2.0 * c).abs() < 1e-12, "{k}");
        }
    }

    /// The plate has exactly three zero-energy modes (w translation, two tilts).
    #[test]
    fn three_rigid_modes() {
        let xy = [[0.0, 0.0], [1.0, 0.1], [0.4, 0.8]];
        let db = SMatrix::<f64, 3, 3>::new(1.0, 0.3, 0.0, 0.3, 1.0, 0.0, 0.0, 0.0, 0.35);
        let k = stiffness(&xy, &db);
        let eig = k.symmetric_eigen().eigenvalues;
        let max = eig.amax();
        // zero modes at rounding level (1e-12 relative), the rest clearly positive
        let zeros = eig.iter().filter(|&&e| e.abs() < 1e-12 * max).count();
        assert_eq!(zeros, 3, "{eig}");
        assert!(eig.iter().all(|&e| e > -1e-12 * max));
    }
}
