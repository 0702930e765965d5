//! Heap angle of a particle pile, measured as a laser scan would.
//!
//! 1. Height map: the surface height at a horizontal point is the top of the highest sphere a vertical ray
//!    through it hits, z_i + √(r_i² − d²) (d = horizontal distance to the centre), or the floor if none.
//! 2. Profiles: the plan is split into `sectors` equal angular sectors around the heap axis; in each, rays
//!    on `rays_per_sector` evenly spaced azimuths are sampled every `dr` in radius and averaged per radius.
//! 3. Flank: going outward from the profile's highest point, the flank runs from the first radius whose
//!    height is at or below `band.1` × top to the first radius after it below `band.0` × top (heights above
//!    the floor). A straight line is fitted by least squares to the flank points inside the band, and the
//!    sector angle is atan(−slope). This is the usual image-analysis definition of the angle of repose
//!    (e.g. 20–80 % of the heap height, which keeps the rounded apex and the toe out of the fit).
//!    A profile that never descends through the band within `r_max` (a flat layer) is fitted whole.
//! 4. The heap angle is the mean over sectors, with the sample standard deviation as its spread.

use rayon::prelude::*;

use super::{check_range, ReposeError};

/// Settings of the fit.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct HeapFit {
    /// Angular sectors (≥ 3).
    pub sectors: usize,
    /// Ray azimuths per sector (≥ 1).
    pub rays_per_sector: usize,
    /// Radial sample spacing [m].
    pub dr: f64,
    /// Outermost sampled radius [m].
    pub r_max: f64,
    /// Flank band as fractions of the heap height: (low, high), 0 ≤ low < high ≤ 1.
    pub band: (f64, f64),
}

impl HeapFit {
    /// Defaults for mean particle radius `r` and outer radius `r_max`: 8 sectors of 5 rays, dr = r/2, band
    /// 20–80 %.
    pub fn for_radius(r: f64, r_max: f64) -> Self {
        Self {
            sectors: 8,
            rays_per_sector: 5,
            dr: 0.5 * r,
            r_max,
            band: (0.2, 0.8),
        }
    }

    fn validate(&self) -> Result<(), ReposeError> {
        check_range("heap fit sectors", self.sectors as f64, 3.0, 360.0)?;
        check_range(
            "heap fit rays_per_sector",
            self.rays_per_sector as f64,
            1.0,
            100.0,
        )?;
        check_range("heap fit dr [m]", self.dr, 1e-6, 1.0)?;
        check_range("heap fit r_max [m]", self.r_max, 3.0 * self.dr, 100.0)?;
        check_range("heap fit band low", self.band.0, 0.0, 1.0)?;
        check_range("heap fit band high", self.band.1, self.band.0 + 0.05, 1.0)?;
        if self.r_max / self.dr > 1e5 {
            return Err(ReposeError::Invalid {
                name: "heap fit r_max / dr",
                value: self.r_max / self.dr,
                allowed: "at most 1e5 samples per ray line".into(),
            });
        }
        Ok(())
    }
}

/// One sector's line fit.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SectorFit {
    /// Flank angle atan(−slope) [deg].
    pub angle_deg: f64,
    /// Points in the fit.
    pub points: usize,
    /// Radii [m] of the first and last fitted point.
    pub r_from_m: f64,
    pub r_to_m: f64,
    /// Highest profile height above the floor [m].
    pub top_m: f64,
    /// Whether the profile descended through the whole band inside `r_max` (false: fitted whole).
    pub flank_complete: bool,
}

/// The heap angle and its spread over sectors.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct HeapAngle {
    /// Mean over sectors [deg].
    pub mean_deg: f64,
    /// Sample standard deviation over sectors [deg].
    pub std_deg: f64,
    /// Heap height above the floor: the highest profile point over all sectors [m].
    pub height_m: f64,
    /// Per-sector fits.
    pub sectors: Vec<SectorFit>,
}

/// Surface height above `floor_z` at the horizontal point (x, y): top of the highest sphere hit by a
/// vertical ray, or 0 (floor). Every sphere is tested (a max, so the order does not matter).
pub fn ray_height(x: f64, y: f64, positions: &[[f64; 3]], radii: &[f64], floor_z: f64) -> f64 {
    let mut h: f64 = 0.0;
    for (p, &r) in positions.iter().zip(radii) {
        let (dx, dy) = (p[0] - x, p[1] - y);
        let d2 = dx * dx + dy * dy;
        if d2 < r * r {
            h = h.max(p[2] + (r * r - d2).sqrt() - floor_z);
        }
    }
    h
}

/// Least-squares slope of y on x (centred sums; `None` for fewer than 3 points or no x spread).
fn slope(pts: &[(f64, f64)]) -> Option<f64> {
    if pts.len() < 3 {
        return None;
    }
    let n = pts.len() as f64;
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / n;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / n;
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

/// Fit one sector profile `h[k]` at radii `k·dr` (step 3 of the module doc).
fn fit_profile(h: &[f64], dr: f64, band: (f64, f64)) -> Option<SectorFit> {
    let (k_top, top) = h
        .iter()
        .copied()
        .enumerate()
        .fold(
            (0, f64::NEG_INFINITY),
            |a, (k, v)| if v > a.1 { (k, v) } else { a },
        );
    // Heights are ≥ 0 by construction; a profile with no sphere at all (top 0) has nothing to fit.
    if top <= 0.0 {
        return None;
    }
    let (lo, hi) = (band.0 * top, band.1 * top);
    let i_hi = (k_top..h.len()).find(|&k| h[k] <= hi);
    let i_lo = i_hi.and_then(|s| (s..h.len()).find(|&k| h[k] < lo));
    let (pts, complete): (Vec<(f64, f64)>, bool) = match (i_hi, i_lo) {
        (Some(a), Some(b)) => (
            (a..b)
                .filter(|&k| h[k] >= lo && h[k] <= hi)
                .map(|k| (k as f64 * dr, h[k]))
                .collect(),
            true,
        ),
        _ => (
            (k_top..h.len()).map(|k| (k as f64 * dr, h[k])).collect(),
            false,
        ),
    };
    let s = slope(&pts)?;
    Some(SectorFit {
        angle_deg: (-s).atan().to_degrees(),
        points: pts.len(),
        r_from_m: pts[0].0,
        r_to_m: pts[pts.len() - 1].0,
        top_m: top,
        flank_complete: complete,
    })
}

/// The heap angle of the spheres (`positions`, `radii`) on a floor at `floor_z`, around the vertical axis
/// through `centre` (module doc). Sectors with fewer than 3 fit points are dropped; if none is left the
/// result is [`ReposeError::NoHeap`]. Deterministic: every reduction runs in a fixed order.
pub fn heap_angle(
    positions: &[[f64; 3]],
    radii: &[f64],
    centre: [f64; 2],
    floor_z: f64,
    fit: &HeapFit,
) -> Result<HeapAngle, ReposeError> {
    fit.validate()?;
    if positions.len() != radii.len() {
        return Err(ReposeError::Invalid {
            name: "radii count",
            value: radii.len() as f64,
            allowed: format!("one per position ({})", positions.len()),
        });
    }
    if positions.is_empty() {
        return Err(ReposeError::NoHeap("no particles".into()));
    }
    let nr = (fit.r_max / fit.dr).floor() as usize + 1;
    let tau = std::f64::consts::TAU;
    let sectors: Vec<Option<SectorFit>> = (0..fit.sectors)
        .into_par_iter()
        .map(|s| {
            let profile: Vec<f64> = (0..nr)
                .map(|k| {
                    let r = k as f64 * fit.dr;
                    let sum: f64 = (0..fit.rays_per_sector)
                        .map(|j| {
                            let phi = tau
                                * (s as f64 + (j as f64 + 0.5) / fit.rays_per_sector as f64)
                                / fit.sectors as f64;
                            ray_height(
                                centre[0] + r * phi.cos(),
                                centre[1] + r * phi.sin(),
                                positions,
                                radii,
                                floor_z,
                            )
                        })
                        .sum();
                    sum / fit.rays_per_sector as f64
                })
                .collect();
            fit_profile(&profile, fit.dr, fit.band)
        })
        .collect();
    let sectors: Vec<SectorFit> = sectors.into_iter().flatten().collect();
    if sectors.is_empty() {
        return Err(ReposeError::NoHeap(
            "no sector has 3 or more surface points to fit".into(),
        ));
    }
    let n = sectors.len() as f64;
    let mean = sectors.iter().map(|s| s.angle_deg).sum::<f64>() / n;
    let var = if sectors.len() > 1 {
        sectors
            .iter()
            .map(|s| (s.angle_deg - mean).powi(2))
            .sum::<f64>()
            / (n - 1.0)
    } else {
        0.0
    };
    let height = sectors.iter().map(|s| s.top_m).fold(0.0, f64::max);
    Ok(HeapAngle {
        mean_deg: mean,
        std_deg: var.sqrt(),
        height_m: height,
        sectors,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Spheres of radius `r` whose tops form a cone of angle `theta` and height `h` around the origin (each
    /// top at h − ρ tanθ): two square grids of spacing 2r offset by (r, r), so every vertical ray inside the
    /// cone's base hits a sphere (the spheres below the surface layer do not change the height map).
    fn cone_tops(theta_deg: f64, h: f64, r: f64, extent: f64) -> (Vec<[f64; 3]>, Vec<f64>) {
        let t = theta_deg.to_radians().tan();
        let n = (extent / (2.0 * r)).ceil() as i64;
        let mut pos = Vec::new();
        for off in [0.0, r] {
            for i in -n..=n {
                for j in -n..=n {
                    let (x, y) = (i as f64 * 2.0 * r + off, j as f64 * 2.0 * r + off);
                    let top = h - x.hypot(y) * t;
                    if top > r {
                        pos.push([x, y, top - r]);
                    }
                }
            }
        }
        let radii = vec![r; pos.len()];
        (pos, radii)
    }

    #[test]
    fn synthetic_cones_give_their_angle() {
        // Coarse spheres (r = 4 mm, heap 0.1 m high ≈ 25 r): the height map is the cone plus sphere-cap
        // bumps of amplitude ≤ r that are periodic along each ray, so a fit over ≥ 12 r of flank removes
        // them to well under a degree. Measured errors: −0.01° (15°), −0.05° (28.5°), −0.06° (40°),
        // −0.15° (50°; fewer flank points as the flank shortens); tolerance 0.3° = 2× the worst. The bump
        // residual shrinks with r/h: the fine-sphere test below is exact to 0.05°.
        for theta in [15.0, 28.5, 40.0, 50.0] {
            let (p, r) = cone_tops(theta, 0.1, 0.004, 0.45);
            let fit = HeapFit::for_radius(0.004, 0.45);
            let a = heap_angle(&p, &r, [0.0, 0.0], 0.0, &fit).unwrap();
            eprintln!(
                "cone {theta}°: fitted {:.3}° ± {:.3}°",
                a.mean_deg, a.std_deg
            );
            assert!((a.mean_deg - theta).abs() < 0.3, "{theta}: {a:?}");
            assert!(a.std_deg < 1.0, "{theta}: spread {}", a.std_deg);
            assert!(a.sectors.iter().all(|s| s.flank_complete));
        }
    }

    #[test]
    fn fine_cone_is_exact() {
        // r = 0.5 mm on a 50 mm high cone: bumps are 1 % of the height; the fit is exact to 0.05°.
        let (p, r) = cone_tops(30.0, 0.05, 0.0005, 0.1);
        let fit = HeapFit::for_radius(0.0005, 0.1);
        let a = heap_angle(&p, &r, [0.0, 0.0], 0.0, &fit).unwrap();
        eprintln!("fine cone 30°: fitted {:.4}°", a.mean_deg);
        assert!((a.mean_deg - 30.0).abs() < 0.05, "{a:?}");
    }

    #[test]
    fn flat_rough_layer_is_level() {
        // Three jittered layers of r = 4 mm spheres covering the whole sampled disc: no flank; the whole
        // profile is fitted; ±0.5 r roughness over 0.2 m bounds the slope by ≈ r / 0.2 m = 0.02 → 1.1°;
        // measured 0.07° ± 0.14°, tolerance 0.5°.
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let r = 0.004;
        let mut p = Vec::new();
        for k in 0..3 {
            // Alternate layers offset by half a spacing cover each other's holes.
            let off = (k % 2) as f64 * 1.05 * r;
            for i in -35..=35 {
                for j in -35..=35 {
                    p.push([
                        i as f64 * 2.1 * r + off + rng.random_range(-0.3..0.3) * r,
                        j as f64 * 2.1 * r + off + rng.random_range(-0.3..0.3) * r,
                        r + k as f64 * 2.0 * r + rng.random_range(-0.5..0.5) * r,
                    ]);
                }
            }
        }
        let radii = vec![r; p.len()];
        let a = heap_angle(&p, &radii, [0.0, 0.0], 0.0, &HeapFit::for_radius(r, 0.2)).unwrap();
        eprintln!("flat layer: {:.3}° ± {:.3}°", a.mean_deg, a.std_deg);
        assert!(a.mean_deg.abs() < 0.5, "{a:?}");
        assert!(a.sectors.iter().all(|s| !s.flank_complete));
    }

    #[test]
    fn same_result_on_one_and_two_threads() {
        let (p, r) = cone_tops(28.5, 0.06, 0.003, 0.2);
        let fit = HeapFit::for_radius(0.003, 0.2);
        let run = |n| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .unwrap()
                .install(|| heap_angle(&p, &r, [0.0, 0.0], 0.0, &fit).unwrap())
        };
        assert_eq!(run(1), run(2));
    }

    #[test]
    fn off_centre_axis_and_bad_input() {
        // The same cone shifted: the fit uses the given axis.
        let (mut p, r) = cone_tops(35.0, 0.08, 0.002, 0.2);
        p.iter_mut().for_each(|x| {
            x[0] += 0.3;
            x[1] -= 0.1;
            x[2] += 0.02;
        });
        let fit = HeapFit::for_radius(0.002, 0.2);
        let a = heap_angle(&p, &r, [0.3, -0.1], 0.02, &fit).unwrap();
        assert!((a.mean_deg - 35.0).abs() < 0.6, "{a:?}");
        assert!(matches!(
            heap_angle(&[], &[], [0.0; 2], 0.0, &fit),
            Err(ReposeError::NoHeap(_))
        ));
        let mut bad = fit.clone();
        bad.band = (0.8, 0.2);
        assert!(matches!(
            heap_angle(&p, &r, [0.0; 2], 0.0, &bad),
            Err(ReposeError::Invalid { .. })
        ));
    }
}
