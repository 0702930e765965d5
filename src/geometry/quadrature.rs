//! Independent surface-area quadrature: A = ∬_profile sqrt(1 + Y_x² + Y_z²) dx dz.
//!
//! Horizontal strips in z with Gauss–Legendre nodes; on each node line the profile's x-intervals are found by
//! intersecting the densely sampled exact boundary, and dS is integrated along x with composite Gauss–Legendre.
//! Shares only the profile curves and the surface equation with the mesh, not its triangulation.

use super::directrix::Directrix;
use super::profile::P2;

/// 5-point Gauss–Legendre nodes and weights on [−1, 1].
const GL5: [(f64, f64); 5] = [
    (0.0, 0.568_888_888_888_889),
    (-0.538_469_310_105_683, 0.478_628_670_499_366),
    (0.538_469_310_105_683, 0.478_628_670_499_366),
    (-0.906_179_845_938_664, 0.236_926_885_056_189),
    (0.906_179_845_938_664, 0.236_926_885_056_189),
];

/// x-intervals of the closed polygon on the horizontal line z (even–odd pairing of crossings).
fn intervals(poly: &[P2], z: f64, out: &mut Vec<f64>) {
    out.clear();
    let n = poly.len();
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + 1) % n]);
        if (a[1] > z) != (b[1] > z) {
            out.push(a[0] + (z - a[1]) * (b[0] - a[0]) / (b[1] - a[1]));
        }
    }
    out.sort_by(f64::total_cmp);
}

/// Surface area over the region bounded by `poly` (a dense sampling of the exact profile), with `strips`
/// z-strips and `xsub` x-sub-intervals per crossing interval.
pub fn surface_area(dir: &Directrix, poly: &[P2], strips: usize, xsub: usize) -> f64 {
    let (zlo, zhi) = poly
        .iter()
        .fold((f64::MAX, f64::MIN), |(l, h), p| (l.min(p[1]), h.max(p[1])));
    let dz = (zhi - zlo) / strips as f64;
    let mut xs = Vec::new();
    let mut total = 0.0;
    for s in 0..strips {
        let zc = zlo + (s as f64 + 0.5) * dz;
        for &(tz, wz) in &GL5 {
            let z = zc + 0.5 * dz * tz;
            intervals(poly, z, &mut xs);
            let mut line = 0.0;
            for pair in xs.chunks_exact(2) {
                let (x0, x1) = (pair[0], pair[1]);
                let dx = (x1 - x0) / xsub as f64;
                for k in 0..xsub {
                    let xc = x0 + (k as f64 + 0.5) * dx;
                    for &(tx, wx) in &GL5 {
                        line += 0.5 * dx * wx * dir.area_density(xc + 0.5 * dx * tx, z);
                    }
                }
            }
            total += 0.5 * dz * wz * line;
        }
    }
    total
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flat_plane_gives_projected_area() {
        // Δθ = 0, q → the parabola term vanishes only in slope if p → ∞; use a plane-like case instead:
        // θ = 45° constant, Y_x = −1, Y_z = (z − q)/p. On a unit square with q = 0.5, p large the density
        // is ≈ √2; with p = 1e9 exactly √2 to 1e-15.
        let d = Directrix {
            theta0: std::f64::consts::FRAC_PI_4,
            dtheta: 0.0,
            q: 0.5,
            p: 1e9,
            zmax: 1.0,
        };
        let sq = vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
        let a = surface_area(&d, &sq, 10, 2);
        assert!((a - 2f64.sqrt()).abs() < 1e-12, "{a}");
    }

    #[test]
    fn parabolic_cylinder_closed_form() {
        // θ constant 90° (Y_x = 0), Y_z = (z − q)/p: area over [0,1]×[0,L] = ∫ sqrt(1 + ((z−q)/p)²) dz
        // = p/2 [u√(1+u²) + asinh u] evaluated between u = −q/p and (L−q)/p.
        let (q, p, l) = (0.25, 0.1, 0.3);
        let d = Directrix {
            theta0: std::f64::consts::FRAC_PI_2,
            dtheta: 0.0,
            q,
            p,
            zmax: l,
        };
        let f = |u: f64| u * (1.0 + u * u).sqrt() + u.asinh();
        let exact = 0.5 * p * (f((l - q) / p) - f(-q / p));
        let rect = vec![[0.0, 0.0], [1.0, 0.0], [1.0, l], [0.0, l]];
        let a = surface_area(&d, &rect, 40, 1);
        assert!((a - exact).abs() < 1e-10 * exact, "{a} vs {exact}");
    }
}
