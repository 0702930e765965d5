//! Linear cohesion (EDEM linear cohesion / LIGGGHTS `sjkr`, docs/design.md §3): an attractive normal force
//! F = Γ A while the bodies overlap, with A the area of the overlap circle.

use std::f64::consts::PI;

/// Sphere–sphere contact area A = −π/4 (d−Ri−Rj)(d+Ri−Rj)(d−Ri+Rj)(d+Ri+Rj) / d² (LIGGGHTS `sjkr`).
#[inline(always)]
pub fn sphere_sphere_area(d: f64, ri: f64, rj: f64) -> f64 {
    let p = (d - ri - rj) * (d + ri - rj) * (d - ri + rj) * (d + ri + rj);
    (-0.25 * PI * p / (d * d)).max(0.0)
}

/// [`sphere_sphere_area`] with the reciprocal distance supplied (the pair kernel already has it).
/// Repeated lane by lane in `dem/simulation/pair_kernel.rs` (`lane_law`; see `dem::contact`).
#[inline(always)]
pub fn sphere_sphere_area_inv(d: f64, inv_d: f64, ri: f64, rj: f64) -> f64 {
    let p = (d - ri - rj) * (d + ri - rj) * (d - ri + rj) * (d + ri + rj);
    (-0.25 * PI * p * inv_d * inv_d).max(0.0)
}

/// Sphere–wall contact area A = π (R² − r²), r the centre–wall distance.
#[inline(always)]
pub fn sphere_wall_area(radius: f64, dist: f64) -> f64 {
    (PI * (radius * radius - dist * dist)).max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn area_is_the_lens_circle() {
        // The overlap circle of two spheres: a² = Ri² − x², x = (d² + Ri² − Rj²)/(2d) (plane of the lens).
        for &(d, ri, rj) in &[
            (0.0039, 0.002, 0.002),
            (0.0045, 0.003, 0.002),
            (0.0049, 0.002, 0.003),
        ] {
            let x: f64 = (d * d + ri * ri - rj * rj) / (2.0 * d);
            let a2 = ri * ri - x * x;
            let want = PI * a2;
            assert!(
                (sphere_sphere_area(d, ri, rj) - want).abs() < 1e-12 * want,
                "{d} {ri} {rj}"
            );
            let inv = sphere_sphere_area_inv(d, 1.0 / d, ri, rj);
            assert!((inv - want).abs() < 1e-12 * want);
        }
        assert_eq!(sphere_sphere_area(0.005, 0.002, 0.002), 0.0);
        // Wall: circle of radius sqrt(R² − r²).
        assert!((sphere_wall_area(0.002, 0.0019) - PI * (4e-6 - 3.61e-6)).abs() < 1e-18);
    }
}
