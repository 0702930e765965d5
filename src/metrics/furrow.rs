//! Furrow and ridge profile across the bed and the mean furrow width (the paper's W1, W2).
//!
//! Surface height: the bed is cut into bins along X (and, for widths, slabs along Y); a bin's height is the top
//! of its highest particle, max(z + r). A max is independent of particle order, so the profile is
//! deterministic. Empty bins have no height (`None`): nothing above the bed floor there.
//!
//! Furrow width rule (ours; the paper only says "the width of the soil taken for the analysis of a particular
//! furrow is equal to the mean width of the respective furrow"): in each Y slab, a bin is *open* when its
//! surface lies below `bed_top − depth_fraction·a` (or is empty); the furrow is the run of consecutive open bins
//! that overlaps most with the strip its bottom cut (leftmost on ties; none if no open bin lies in the strip:
//! the furrow was filled, as the paper's centre bottom fills the right furrow), and its width is the whole run
//! length × bin width (it may extend beyond the strip; two furrows left open side by side merge into one run). With the default depth_fraction = 0.5 the width is read at half the working depth,
//! which for a trapezoidal furrow equals its cross-section area / depth, i.e. the width averaged over depth
//! ("the furrow formed is of variable width"). The mean furrow width averages these widths over the slabs
//! where a furrow is found (variation along travel). Resolution: each edge is found to within one bin.

use serde::{Deserialize, Serialize};

use super::error::{all_finite, all_finite3, in_range, same_len, MetricsError};

/// Most bins (or slabs) a profile may have: guards against a mistyped width allocating without bound.
const MAX_BINS: usize = 1_000_000;

fn default_bin() -> f64 {
    0.005
}
fn default_slab() -> f64 {
    0.05
}
fn default_depth_fraction() -> f64 {
    0.5
}

/// Where and how finely the surface is sampled.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProfileGrid {
    /// Lateral start of the profile [m] (the bed's left wall).
    pub x_min_m: f64,
    /// Lateral end of the profile [m] (the bed's right wall); > x_min_m.
    pub x_max_m: f64,
    /// Start of the travel stretch whose particles are used [m].
    pub y_min_m: f64,
    /// End of that stretch [m]; > y_min_m.
    pub y_max_m: f64,
    /// Bin width along X [m], > 0. Default 5 mm (1.25 particle diameters at the paper's R = 2 mm: finer
    /// bins start to see the gaps between particles).
    #[serde(default = "default_bin")]
    pub bin_width_m: f64,
}

impl ProfileGrid {
    fn check(&self) -> Result<usize, MetricsError> {
        in_range("x_min_m", self.x_min_m, f64::MIN, f64::MAX, "finite")?;
        in_range("y_min_m", self.y_min_m, f64::MIN, f64::MAX, "finite")?;
        if !(self.x_max_m > self.x_min_m && self.x_max_m.is_finite()) {
            return Err(MetricsError::OutOfRange {
                name: "x_max_m",
                value: self.x_max_m,
                allowed: "finite and greater than x_min_m",
            });
        }
        if !(self.y_max_m > self.y_min_m && self.y_max_m.is_finite()) {
            return Err(MetricsError::OutOfRange {
                name: "y_max_m",
                value: self.y_max_m,
                allowed: "finite and greater than y_min_m",
            });
        }
        let span = self.x_max_m - self.x_min_m;
        if !(self.bin_width_m > 0.0 && self.bin_width_m <= span) {
            return Err(MetricsError::OutOfRange {
                name: "bin_width_m",
                value: self.bin_width_m,
                allowed: "(0, x_max_m − x_min_m]",
            });
        }
        let bins = (span / self.bin_width_m).ceil();
        if bins > MAX_BINS as f64 {
            return Err(MetricsError::OutOfRange {
                name: "bin_width_m",
                value: self.bin_width_m,
                allowed: "at least (x_max_m − x_min_m) / 1e6 (at most a million bins)",
            });
        }
        Ok(bins as usize)
    }
}

/// Surface height across the bed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SurfaceProfile {
    /// Centre of each X bin [m].
    pub x_m: Vec<f64>,
    /// Top of the highest particle in each bin [m]; `None` where the bin holds no particle.
    pub height_m: Vec<Option<f64>>,
}

fn check_particles(positions: &[[f64; 3]], radii: &[f64]) -> Result<(), MetricsError> {
    same_len("furrow", "positions", positions.len(), "radii", radii.len())?;
    all_finite3("positions", positions)?;
    all_finite("radii", radii)
}

/// Heights of `nbins` bins over particles whose y lies in [y0, y1).
fn heights(
    grid: &ProfileGrid,
    nbins: usize,
    positions: &[[f64; 3]],
    radii: &[f64],
    y0: f64,
    y1: f64,
) -> Vec<Option<f64>> {
    let mut h: Vec<Option<f64>> = vec![None; nbins];
    for (p, r) in positions.iter().zip(radii) {
        if p[1] < y0 || p[1] >= y1 || p[0] < grid.x_min_m || p[0] >= grid.x_max_m {
            continue;
        }
        let i = (((p[0] - grid.x_min_m) / grid.bin_width_m) as usize).min(nbins - 1);
        let top = p[2] + r;
        h[i] = Some(h[i].map_or(top, |v: f64| v.max(top)));
    }
    h
}

/// Surface profile (max particle top per X bin) of the particles in the grid's travel stretch.
pub fn surface_profile(
    positions: &[[f64; 3]],
    radii: &[f64],
    grid: &ProfileGrid,
) -> Result<SurfaceProfile, MetricsError> {
    check_particles(positions, radii)?;
    let nbins = grid.check()?;
    Ok(SurfaceProfile {
        x_m: (0..nbins)
            .map(|i| grid.x_min_m + (i as f64 + 0.5) * grid.bin_width_m)
            .collect(),
        height_m: heights(grid, nbins, positions, radii, grid.y_min_m, grid.y_max_m),
    })
}

/// How a furrow is told apart from the surrounding surface.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FurrowRule {
    /// Open where the surface is below bed_top − depth_fraction·a; in (0, 1]. Default 0.5 (half depth).
    #[serde(default = "default_depth_fraction")]
    pub depth_fraction: f64,
    /// Length of the travel slabs in which widths are measured [m], > 0. Default 50 mm (≈ 12 particle
    /// diameters: enough particles per bin for a closed surface, short enough to see the width vary).
    #[serde(default = "default_slab")]
    pub slab_length_m: f64,
}

impl Default for FurrowRule {
    fn default() -> Self {
        FurrowRule {
            depth_fraction: default_depth_fraction(),
            slab_length_m: default_slab(),
        }
    }
}

/// Mean width of one furrow.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FurrowWidth {
    /// Mean over the slabs where the furrow was found [m]; `None` if it was found in none (filled furrow).
    pub mean_m: Option<f64>,
    /// Standard deviation of the slab widths [m] (0 with fewer than two).
    pub std_m: f64,
    /// Width per slab [m]; `None` where no open bin exists.
    pub per_slab_m: Vec<Option<f64>>,
    /// Centre of the furrow per slab [m], middle of its open run.
    pub centre_per_slab_m: Vec<Option<f64>>,
    /// Mean of the slab centres [m] (where to centre the inversion's target slice); `None` if never found.
    pub mean_centre_m: Option<f64>,
}

/// Width and centre of the run of open bins overlapping most with bins whose centres lie in `strip`.
fn run_width(
    h: &[Option<f64>],
    grid: &ProfileGrid,
    threshold: f64,
    strip: (f64, f64),
) -> Option<(f64, f64)> {
    let open = |i: usize| h[i].is_none_or(|v| v < threshold);
    let in_strip = |i: usize| {
        let x = grid.x_min_m + (i as f64 + 0.5) * grid.bin_width_m;
        x >= strip.0 && x < strip.1
    };
    // (overlap, lo, hi) of the best run so far; runs are visited left to right, so ties keep the leftmost.
    let mut best: Option<(usize, usize, usize)> = None;
    let mut i = 0;
    while i < h.len() {
        if !open(i) {
            i += 1;
            continue;
        }
        let lo = i;
        while i + 1 < h.len() && open(i + 1) {
            i += 1;
        }
        let overlap = (lo..=i).filter(|&k| in_strip(k)).count();
        if overlap > 0 && best.is_none_or(|b| overlap > b.0) {
            best = Some((overlap, lo, i));
        }
        i += 1;
    }
    let (_, lo, hi) = best?;
    let width = (hi - lo + 1) as f64 * grid.bin_width_m;
    let centre = grid.x_min_m + 0.5 * (lo + hi + 1) as f64 * grid.bin_width_m;
    Some((width, centre))
}

/// Mean width of the furrow cut by a bottom whose cut strip is `strip_x_m` = [landside x, landside x + b)
/// after ploughing, given the undisturbed bed top `bed_top_z_m` and working depth `working_depth_m`.
pub fn mean_furrow_width(
    positions: &[[f64; 3]],
    radii: &[f64],
    grid: &ProfileGrid,
    rule: &FurrowRule,
    bed_top_z_m: f64,
    working_depth_m: f64,
    strip_x_m: (f64, f64),
) -> Result<FurrowWidth, MetricsError> {
    check_particles(positions, radii)?;
    let nbins = grid.check()?;
    in_range("bed_top_z_m", bed_top_z_m, f64::MIN, f64::MAX, "finite")?;
    in_range("strip_x_m.0", strip_x_m.0, f64::MIN, f64::MAX, "finite")?;
    if !(strip_x_m.1 > strip_x_m.0 && strip_x_m.1.is_finite()) {
        return Err(MetricsError::OutOfRange {
            name: "strip_x_m.1",
            value: strip_x_m.1,
            allowed: "finite and greater than strip_x_m.0",
        });
    }
    if !(working_depth_m > 0.0 && working_depth_m.is_finite()) {
        return Err(MetricsError::OutOfRange {
            name: "working_depth_m",
            value: working_depth_m,
            allowed: "(0, ∞) m",
        });
    }
    if !(rule.depth_fraction > 0.0 && rule.depth_fraction <= 1.0) {
        return Err(MetricsError::OutOfRange {
            name: "depth_fraction",
            value: rule.depth_fraction,
            allowed: "(0, 1]",
        });
    }
    let span = grid.y_max_m - grid.y_min_m;
    if !(rule.slab_length_m > 0.0
        && rule.slab_length_m <= span
        && span / rule.slab_length_m <= MAX_BINS as f64)
    {
        return Err(MetricsError::OutOfRange {
            name: "slab_length_m",
            value: rule.slab_length_m,
            allowed: "[(y_max_m − y_min_m)/1e6, y_max_m − y_min_m]",
        });
    }
    let threshold = bed_top_z_m - rule.depth_fraction * working_depth_m;
    let slabs = (span / rule.slab_length_m).floor() as usize;
    let mut per_slab_m = Vec::with_capacity(slabs);
    let mut centre_per_slab_m = Vec::with_capacity(slabs);
    for k in 0..slabs {
        let y0 = grid.y_min_m + k as f64 * rule.slab_length_m;
        let h = heights(grid, nbins, positions, radii, y0, y0 + rule.slab_length_m);
        let found = run_width(&h, grid, threshold, strip_x_m);
        per_slab_m.push(found.map(|f| f.0));
        centre_per_slab_m.push(found.map(|f| f.1));
    }
    let found: Vec<f64> = per_slab_m.iter().flatten().copied().collect();
    let n = found.len() as f64;
    let mean_m = (!found.is_empty()).then(|| found.iter().sum::<f64>() / n);
    let std_m = match mean_m {
        Some(m) if found.len() > 1 => {
            (found.iter().map(|w| (w - m) * (w - m)).sum::<f64>() / (n - 1.0)).sqrt()
        }
        _ => 0.0,
    };
    let centres: Vec<f64> = centre_per_slab_m.iter().flatten().copied().collect();
    let mean_centre_m =
        (!centres.is_empty()).then(|| centres.iter().sum::<f64>() / centres.len() as f64);
    Ok(FurrowWidth {
        mean_m,
        std_m,
        per_slab_m,
        centre_per_slab_m,
        mean_centre_m,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const TOP: f64 = 0.1;
    const A: f64 = 0.0375;
    const R: f64 = 0.001;
    const LEN: f64 = 0.2;

    /// Trapezoidal trench whose top width grows linearly along travel: walls slope 0.4 (x per z), bottom at
    /// TOP − A; centred at x = 0.1. Top width w_top(y) = 0.08 + 0.02 y/LEN, so the width at half depth is
    /// w_mid(y) = w_top(y) − 2·0.4·A/2 = w_top(y) − 0.015.
    fn surface(x: f64, y: f64) -> f64 {
        let half_top = 0.5 * (0.08 + 0.02 * y / LEN);
        let d = (x - 0.1).abs();
        let depth_at = ((half_top - d) / 0.4).clamp(0.0, A);
        TOP - depth_at
    }

    /// Particles of radius R, centres on a fine lattice (dx 0.5 mm, dz 1 mm, dy 5 mm; overlaps do not matter
    /// for a surface reading) filling everything below `surface` from z = 0.05 up.
    fn trench_bed() -> (Vec<[f64; 3]>, Vec<f64>) {
        let mut pos = Vec::new();
        for iy in 0..40 {
            let y = (iy as f64 + 0.5) * 0.005;
            for ix in 0..400 {
                let x = (ix as f64 + 0.5) * 0.0005;
                let s = surface(x, y);
                for iz in 0..50 {
                    let z = 0.05 + iz as f64 * 0.001;
                    if z + R <= s {
                        pos.push([x, y, z]);
                    }
                }
            }
        }
        let n = pos.len();
        (pos, vec![R; n])
    }

    fn grid() -> ProfileGrid {
        ProfileGrid {
            x_min_m: 0.0,
            x_max_m: 0.2,
            y_min_m: 0.0,
            y_max_m: LEN,
            bin_width_m: 0.002,
        }
    }

    #[test]
    fn trench_width_at_half_depth() {
        let (pos, r) = trench_bed();
        let rule = FurrowRule {
            depth_fraction: 0.5,
            slab_length_m: 0.05,
        };
        let w = mean_furrow_width(&pos, &r, &grid(), &rule, TOP, A, (0.07, 0.13)).unwrap();
        assert_eq!(w.per_slab_m.len(), 4);
        // Expected per slab: mean of w_mid over the particle rows y in the slab. Each edge is rounded to the
        // bin grid (up to one 2 mm bin inward per edge), plus the lattice (0.5 mm in x, 1 mm in z × slope 0.4
        // = 0.4 mm): |error| ≤ 2·(2 + 0.5) mm. The narrowest row in a slab fixes the open run, so compare with
        // the slab's minimum width.
        for (k, wk) in w.per_slab_m.iter().enumerate() {
            let y_first = k as f64 * 0.05 + 0.0025;
            let w_min = 0.08 + 0.02 * y_first / LEN - 0.015;
            let got = wk.expect("furrow found");
            assert!((got - w_min).abs() <= 0.005, "slab {k}: {got} vs {w_min}");
            let c = w.centre_per_slab_m[k].unwrap();
            assert!((c - 0.1).abs() <= 0.002, "centre {c}"); // symmetric trench: centre within one bin
        }
        assert!((w.mean_centre_m.unwrap() - 0.1).abs() <= 0.002);
        // Widths grow along travel as built (+5 mm per slab in w_min, beyond the ±5 mm edge rounding only on
        // average): the mean over slabs is within the same bound of the mean of the slab minima.
        let mean_expected: f64 = (0..4)
            .map(|k| 0.08 + 0.02 * (k as f64 * 0.05 + 0.0025) / LEN - 0.015)
            .sum::<f64>()
            / 4.0;
        assert!((w.mean_m.unwrap() - mean_expected).abs() <= 0.005);
        assert!(w.per_slab_m[3].unwrap() > w.per_slab_m[0].unwrap());
    }

    #[test]
    fn profile_reads_bed_top_and_furrow_bottom() {
        let (pos, r) = trench_bed();
        let p = surface_profile(&pos, &r, &grid()).unwrap();
        assert_eq!(p.x_m.len(), 100);
        // Far from the trench the highest top is the bed top to within the z lattice (1 mm).
        for (x, h) in p.x_m.iter().zip(&p.height_m) {
            let h = h.unwrap();
            if (x - 0.1).abs() > 0.07 {
                assert!((h - TOP).abs() <= 0.001, "x {x} h {h}");
            }
            // Over the trench floor the surface is the floor (max over y ≥ floor; walls reach in at the edges).
            if (x - 0.1).abs() < 0.01 {
                assert!((h - (TOP - A)).abs() <= 0.001, "x {x} h {h}");
            }
        }
    }

    #[test]
    fn rule_defaults_match_documentation() {
        let r: FurrowRule = serde_json::from_str("{}").unwrap();
        assert_eq!((r.depth_fraction, r.slab_length_m), (0.5, 0.05));
        let g: ProfileGrid = serde_json::from_str(
            r#"{"x_min_m": 0.0, "x_max_m": 0.5, "y_min_m": 0.5, "y_max_m": 2.5}"#,
        )
        .unwrap();
        assert_eq!(g.bin_width_m, 0.005);
    }

    #[test]
    fn filled_furrow_has_no_width_and_bad_rules_are_errors() {
        // A flat bed: nothing is open.
        let pos: Vec<[f64; 3]> = (0..400 * 40)
            .map(|i| {
                let (ix, iy) = (i % 400, i / 400);
                [
                    (ix as f64 + 0.5) * 0.0005,
                    (iy as f64 + 0.5) * 0.005,
                    TOP - R,
                ]
            })
            .collect();
        let r = vec![R; pos.len()];
        let w = mean_furrow_width(
            &pos,
            &r,
            &grid(),
            &FurrowRule::default(),
            TOP,
            A,
            (0.07, 0.13),
        )
        .unwrap();
        assert_eq!(w.mean_m, None);
        let bad = FurrowRule {
            depth_fraction: 0.0,
            ..FurrowRule::default()
        };
        assert!(matches!(
            mean_furrow_width(&pos, &r, &grid(), &bad, TOP, A, (0.07, 0.13)),
            Err(MetricsError::OutOfRange {
                name: "depth_fraction",
                ..
            })
        ));
        assert!(matches!(
            surface_profile(&pos, &r[1..], &grid()),
            Err(MetricsError::LengthMismatch { .. })
        ));
        let mut g = grid();
        g.bin_width_m = -1.0;
        assert!(surface_profile(&pos, &r, &g).is_err());
    }
}
