//! The traced stretch of each furrow (docs/design.md §5, "traced stretch"): every bed position y along travel
//! whose soil its bottom, and every bottom ahead of it, cut at steady state, and whose soil its bottom had
//! thrown and landed before the run stopped.
//!
//! Rule, for bottom k (0 right, 1 centre, 2 left) with front travel f_j at the end of the run, tool length ℓ
//! (share point to rearmost point), working depth a, tool height H and speed v:
//! y ∈ [ℓ + u_b, min_{j ≤ k} f_j − ℓ − u_l], with
//! - u_b = a (build-up): soil at y is cut at steady state once the bottom is wholly in the bed (share ≥ ℓ) and
//!   all the soil on its mouldboard, cut over the last ℓ of travel, lies farther than about one working depth
//!   from the free entry face, where the failure wedge ahead of the share (≈ a long) can break out;
//! - f_k − ℓ: soil stays on the mouldboard at most until the tool's rearmost point has passed it;
//! - u_l = v √(2H/g) (landing): it then falls at most the tool's height H to the furrow floor, during which
//!   the bottom travels v·t.
//!
//! The bottoms ahead of k start at the same bed face and stop farther on, so the minimum only matters for
//! layouts where they do not. The stretch grows one for one with the bed length.

use super::bed::BedSpec;
use super::plough::{Layout, PloughSpec};
use super::SceneError;
use serde::{Deserialize, Serialize};

/// Gravitational acceleration [m/s²] (the DEM's).
const G_M_S2: f64 = 9.81;

/// Fewest whole slabs of the batch-means error a traced stretch must hold (`metrics::inversion_error`).
pub const MIN_SLABS: i64 = 2;

/// The traced stretches of the left and centre furrows, with the allowances that set them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TracedStretch {
    /// Left furrow (cut by the left bottom): bed y from, to [m].
    pub left_y_m: (f64, f64),
    /// Centre furrow (cut by the centre bottom): bed y from, to [m].
    pub centre_y_m: (f64, f64),
    /// Build-up allowance u_b past full engagement [m].
    pub build_up_m: f64,
    /// Landing allowance u_l past the tool's rear [m].
    pub landing_m: f64,
}

impl TracedStretch {
    /// The stretch of furrow `k` (1 centre, 2 left).
    pub fn of(&self, k: usize) -> (f64, f64) {
        if k == 2 {
            self.left_y_m
        } else {
            self.centre_y_m
        }
    }
}

/// Landing allowance u_l = v √(2H/g) [m].
pub fn landing_m(speed_m_s: f64, tool_height_m: f64) -> f64 {
    speed_m_s * (2.0 * tool_height_m.max(0.0) / G_M_S2).sqrt()
}

/// The stretch of bottom `k`'s furrow given every bottom's final front travel (bed y, [m]).
pub fn furrow_stretch(
    final_travel_m: &[f64],
    k: usize,
    tool_length_m: f64,
    build_up_m: f64,
    landing_m: f64,
) -> (f64, f64) {
    let end = final_travel_m[..=k]
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min);
    (tool_length_m + build_up_m, end - tool_length_m - landing_m)
}

/// Length along travel and height of the tool mesh [m].
pub fn tool_extent_m(spec: &PloughSpec) -> (f64, f64) {
    let (lo, hi) = spec.tool.bounding_box().unwrap_or(([0.0; 3], [0.0; 3]));
    (hi[1] - lo[1], hi[2] - lo[2])
}

/// Final front travel of each bottom of `layout` on a bed `bed_length_m` long (`scene::plough`: the leading
/// front stops `end_clearance_m` before the far wall, each following one `setback_m` behind).
pub fn final_travels_m(bed_length_m: f64, layout: &Layout) -> [f64; 3] {
    [0, 1, 2].map(|k| bed_length_m - layout.end_clearance_m - k as f64 * layout.setback_m)
}

/// The stretches of a run whose bottoms stopped at `final_travel_m`.
pub fn stretches(spec: &PloughSpec, final_travel_m: &[f64]) -> TracedStretch {
    let (length, height) = tool_extent_m(spec);
    stretches_of(
        final_travel_m,
        length,
        spec.working_depth_m,
        landing_m(spec.speed_m_s, height),
    )
}

fn stretches_of(final_travel_m: &[f64], tool_length_m: f64, u_b: f64, u_l: f64) -> TracedStretch {
    TracedStretch {
        left_y_m: furrow_stretch(final_travel_m, 2, tool_length_m, u_b, u_l),
        centre_y_m: furrow_stretch(final_travel_m, 1, tool_length_m, u_b, u_l),
        build_up_m: u_b,
        landing_m: u_l,
    }
}

/// Whole slabs of length `slab_m` on the bed's grid inside `y` (`metrics::inversion_error`'s grid).
pub fn whole_slabs(y: (f64, f64), slab_m: f64) -> i64 {
    ((y.1 / slab_m).floor() as i64 - (y.0 / slab_m).ceil() as i64).max(0)
}

/// Refuses stretches with fewer than [`MIN_SLABS`] whole slabs of `slab_m`, naming the bed length that
/// gives every furrow at least `MIN_SLABS + 1` slab lengths (enough on any grid alignment).
pub fn check(s: &TracedStretch, slab_m: f64, bed_length_m: f64) -> Result<(), SceneError> {
    for (name, y) in [("left", s.left_y_m), ("centre", s.centre_y_m)] {
        if whole_slabs(y, slab_m) < MIN_SLABS {
            let need = bed_length_m + (MIN_SLABS + 1) as f64 * slab_m - (y.1 - y.0);
            return Err(SceneError::Invalid(format!(
                "the {name} furrow's traced stretch y = {:.3} … {:.3} m ({:.3} m) holds fewer than {MIN_SLABS} \
                 whole slabs of {slab_m:.3} m for the inversion index's standard error (docs/design.md §5: it \
                 starts the tool length + working depth {:.3} m into the bed and ends the tool length + \
                 landing allowance {:.3} m behind where its bottom stops); set fidelity.bed_length_m to at \
                 least {need:.2} m (now {bed_length_m} m), or plough slower",
                y.0,
                y.1,
                y.1 - y.0,
                s.build_up_m,
                s.landing_m
            )));
        }
    }
    Ok(())
}

/// [`check`] on the stretches `spec` would trace on a bed of `bed` before ploughing it.
pub fn check_planned(bed: &BedSpec, spec: &PloughSpec, slab_m: f64) -> Result<(), SceneError> {
    let s = stretches(spec, &final_travels_m(bed.length_m, &spec.layout));
    check(&s, slab_m, bed.length_m)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stretch_rule_by_hand() {
        // ℓ = 0.16, a = 0.04, H = 0.0625 at 1 m/s: u_l = √(0.125/9.81) = 0.112881 m. Bottoms stop at 0.9, 0.74
        // and 0.58: left [0.2, 0.58 − 0.16 − 0.11288], centre [0.2, 0.74 − 0.27288].
        let u_l = landing_m(1.0, 0.0625);
        assert!((u_l - 0.112_881).abs() < 1e-6, "{u_l}");
        let f = [0.9, 0.74, 0.58];
        let l = furrow_stretch(&f, 2, 0.16, 0.04, u_l);
        let c = furrow_stretch(&f, 1, 0.16, 0.04, u_l);
        assert!(
            (l.0 - 0.2).abs() < 1e-12 && (l.1 - 0.307_119).abs() < 1e-6,
            "{l:?}"
        );
        assert!(
            (c.0 - 0.2).abs() < 1e-12 && (c.1 - 0.467_119).abs() < 1e-6,
            "{c:?}"
        );
        // A bottom ahead that stopped earlier ends the stretch.
        let c = furrow_stretch(&[0.5, 0.74], 1, 0.16, 0.04, u_l);
        assert!((c.1 - (0.5 - 0.272_881)).abs() < 1e-6);
        // Grid slabs of 0.04 m wholly inside [0.2, 0.3071): k = 5, 6 (0.2–0.28).
        assert_eq!(whole_slabs(l, 0.04), 2);
        assert_eq!(whole_slabs((0.21, 0.2), 0.04), 0);
    }

    /// A synthetic tracer set: a lattice bed, one particle per 1 cm along y (centres at 0.005 + 0.01 j), one
    /// column inside each slice and one level in each traced band. The rule above gives left [0.2, 0.30712)
    /// and centre [0.2, 0.4671): rows y = 0.205 … 0.305 (11) and 0.205 … 0.465 (27) per layer.
    #[test]
    fn tracers_fill_each_furrows_stretch() {
        use crate::metrics::inversion::{assign_tracers, InversionRegions, Layer, TargetSlice};
        let (a, top) = (0.04, 0.1);
        let s = stretches_of(&[0.9, 0.74, 0.58], 0.16, a, landing_m(1.0, 0.0625));
        let mut pos = Vec::new();
        for j in 0..100 {
            let y = 0.005 + 0.01 * j as f64;
            for x in [0.105, 0.155] {
                // Top band [0.08, 0.09), bottom band [0.07, 0.08) for a = 0.04 below a 0.1 m top.
                for z in [0.085, 0.075] {
                    pos.push([x, y, z]);
                }
            }
        }
        let m = vec![1e-3; pos.len()];
        for (k, x_left, rows) in [(2, 0.1, 11), (1, 0.15, 27)] {
            let y = s.of(k);
            let slice = TargetSlice {
                x_left_m: x_left,
                width_m: 0.05,
                bed_top_z_m: top,
                working_depth_m: a,
                y_min_m: y.0,
                y_max_m: y.1,
            };
            let t = assign_tracers(&pos, &m, &slice, &InversionRegions::default()).unwrap();
            for layer in [Layer::Top, Layer::Bottom] {
                let n = t.particles.iter().filter(|p| p.layer == layer).count();
                assert_eq!(n, rows, "furrow {k} {layer:?}");
            }
        }
    }

    #[test]
    fn short_stretches_are_refused_with_the_bed_length_needed() {
        let s = TracedStretch {
            left_y_m: (0.2, 0.27),
            centre_y_m: (0.2, 0.5),
            build_up_m: 0.04,
            landing_m: 0.1,
        };
        let e = check(&s, 0.04, 1.0).unwrap_err().to_string();
        // Needs 3 × 0.04 = 0.12 m: 0.05 m more bed.
        assert!(
            e.contains("left furrow") && e.contains("fidelity.bed_length_m"),
            "{e}"
        );
        assert!(e.contains("at least 1.05 m"), "{e}");
        let ok = TracedStretch {
            left_y_m: (0.2, 0.32),
            ..s
        };
        assert!(check(&ok, 0.04, 1.0).is_ok());
    }

    #[test]
    fn final_travels_follow_the_layout() {
        let l = Layout::default();
        let f = final_travels_m(1.0, &l);
        assert!((f[0] - 0.9).abs() < 1e-12 && (f[2] - 0.58).abs() < 1e-12);
    }
}
