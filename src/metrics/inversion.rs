//! The paper's inversion index (docs/design.md §5; paper eq. "inversion index" and "mass_fraction_cal"):
//! I = H_T + H_B + V_T + V_B, H_T = M_T2f/M_T2i, H_B = M_B3f/M_B2i, V_T = M_TAf/M_TBi, V_B = M_BCf/M_BBi,
//! where M_XYf is the mass of traced layer X (T top, B bottom) in region Y after ploughing and i before.
//!
//! Geometry (paper's axes, X to the right where soil is thrown, Z up, heights absolute in the caller's datum):
//! the target slice PQRS spans x ∈ [x_left, x_left + W) with W the mean furrow width, and z from the furrow
//! bottom z_f = bed_top − a up to the bed top. The layer interface IJ lies at z_i = z_f + `layer_interface`·a.
//! Traced are only the inner parts of the two layers, next to IJ: top z ∈ [z_i, z_i + t_T), bottom
//! z ∈ [z_i − t_B, z_i), with t_T = `traced_fraction`·(1 − layer_interface)·a and t_B =
//! `traced_fraction`·layer_interface·a (defaults: quarters of a on either side of mid-depth).
//! Regions (by particle centre, half-open intervals so that an unmoved particle stays where it was):
//! horizontal 1 = x < x_left, 2 = [x_left, x_left + W), 3 = x ≥ x_left + W, over the whole height;
//! vertical A/B/C = below / within / above the layer's own traced band, over the whole width.
//!
//! Reading of "regions A, B and C are the regions on the bottom, middle and top of the target slice" (ours):
//! B is each layer's traced band. Had B been the whole slice, nothing could ever be below it (undisturbed soil
//! lies there) and V_T ≡ 0, which is what the paper's halving is said to avoid ("There is no space below the
//! bottom layer where we could trace the soil particles if the entire soil layer is taken into
//! consideration"); had B been the union of both traced bands, a perfectly flipped slice would keep both
//! bands inside it and score V_T = V_B = 0. With per-layer bands, the slice rotated by 180° gives
//! V_T = V_B = 1. An unmoved bed gives H_T = 1, H_B = V_T = V_B = 0, so I = 1.
//!
//! Tracers are assigned once, from the settled bed's positions ([`assign_tracers`]); all masses are summed
//! serially in particle order, so results do not depend on the thread count.

use serde::{Deserialize, Serialize};

use super::error::{all_finite3, in_range, same_len, MetricsError};

fn default_half() -> f64 {
    0.5
}

/// The named region boundaries, as fractions (defaults beside the paper's text they read).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InversionRegions {
    /// Height of the top/bottom interface IJ above the furrow bottom, as a fraction of the working depth a,
    /// in (0, 1). Default 0.5. Paper: "the target slice PQRS of the soil is divided into two vertical layers,
    /// that is, the top and bottom layers represented by PQJI and IJRS" (two layers, no thickness given:
    /// equal halves).
    #[serde(default = "default_half")]
    pub layer_interface: f64,
    /// Fraction of each layer's thickness that is traced, taken next to IJ, in (0, 1]. Default 0.5. Paper:
    /// "Only half of the top layer and bottom layer are considered ... because it allows the tracing of the
    /// particles more efficiently below the bottom as well as the top layer of the soil."
    #[serde(default = "default_half")]
    pub traced_fraction: f64,
}

impl Default for InversionRegions {
    fn default() -> Self {
        InversionRegions {
            layer_interface: 0.5,
            traced_fraction: 0.5,
        }
    }
}

/// Where the target slice PQRS lies.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TargetSlice {
    /// Left (landside, −X) edge of the slice, the line PS [m].
    pub x_left_m: f64,
    /// Slice width W [m] > 0. Paper: "The width of the target slice is equal to the mean width of furrow formed
    /// W1 and W2 for furrow 1 and 2" (see `furrow::mean_furrow_width`; the nominal cut width b before that).
    pub width_m: f64,
    /// Surface of the settled bed, the line PQ [m].
    pub bed_top_z_m: f64,
    /// Working depth a [m] > 0: the slice's bottom RS is the furrow bottom bed_top − a.
    pub working_depth_m: f64,
    /// Start of the traced travel stretch [m] (use the steady stretch: the slice must be cut by a bottom
    /// that is fully in the soil).
    pub y_min_m: f64,
    /// End of the traced travel stretch [m] > y_min_m.
    pub y_max_m: f64,
}

impl TargetSlice {
    /// A slice of width `width_m` centred on lateral position `centre_x_m` (e.g. the mean furrow centre).
    pub fn centred(
        centre_x_m: f64,
        width_m: f64,
        bed_top_z_m: f64,
        working_depth_m: f64,
        y_min_m: f64,
        y_max_m: f64,
    ) -> Self {
        TargetSlice {
            x_left_m: centre_x_m - 0.5 * width_m,
            width_m,
            bed_top_z_m,
            working_depth_m,
            y_min_m,
            y_max_m,
        }
    }
}

/// Which traced layer a particle belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Layer {
    /// Inner part of the top layer PQJI.
    Top,
    /// Inner part of the bottom layer IJRS.
    Bottom,
}

/// One traced particle.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Tracer {
    /// Particle index in the DEM's particle order.
    pub index: usize,
    /// Its layer.
    pub layer: Layer,
    /// Its mass [kg].
    pub mass_kg: f64,
}

/// The tracer set of one target slice, assigned on the settled bed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Tracers {
    /// The slice.
    pub slice: TargetSlice,
    /// Region boundaries used.
    pub regions: InversionRegions,
    /// Number of particles in the bed (final positions must have this many).
    pub particle_count: usize,
    /// The traced particles, in particle order.
    pub particles: Vec<Tracer>,
}

/// Absolute boundaries derived from a slice and its regions.
#[derive(Clone, Copy, Debug)]
pub struct Bounds {
    x_left: f64,
    x_right: f64,
    z_interface: f64,
    top_band_hi: f64,
    bottom_band_lo: f64,
}

impl Bounds {
    fn new(slice: &TargetSlice, regions: &InversionRegions) -> Result<Self, MetricsError> {
        in_range("x_left_m", slice.x_left_m, f64::MIN, f64::MAX, "finite")?;
        in_range(
            "bed_top_z_m",
            slice.bed_top_z_m,
            f64::MIN,
            f64::MAX,
            "finite",
        )?;
        in_range("y_min_m", slice.y_min_m, f64::MIN, f64::MAX, "finite")?;
        if !(slice.width_m > 0.0 && slice.width_m.is_finite()) {
            return Err(MetricsError::OutOfRange {
                name: "width_m",
                value: slice.width_m,
                allowed: "(0, ∞) m",
            });
        }
        if !(slice.working_depth_m > 0.0 && slice.working_depth_m.is_finite()) {
            return Err(MetricsError::OutOfRange {
                name: "working_depth_m",
                value: slice.working_depth_m,
                allowed: "(0, ∞) m",
            });
        }
        if !(slice.y_max_m > slice.y_min_m && slice.y_max_m.is_finite()) {
            return Err(MetricsError::OutOfRange {
                name: "y_max_m",
                value: slice.y_max_m,
                allowed: "finite and greater than y_min_m",
            });
        }
        let li = regions.layer_interface;
        if !(li > 0.0 && li < 1.0) {
            return Err(MetricsError::OutOfRange {
                name: "layer_interface",
                value: li,
                allowed: "(0, 1)",
            });
        }
        let tf = regions.traced_fraction;
        if !(tf > 0.0 && tf <= 1.0) {
            return Err(MetricsError::OutOfRange {
                name: "traced_fraction",
                value: tf,
                allowed: "(0, 1]",
            });
        }
        let a = slice.working_depth_m;
        let z_f = slice.bed_top_z_m - a;
        let z_interface = z_f + li * a;
        Ok(Bounds {
            x_left: slice.x_left_m,
            x_right: slice.x_left_m + slice.width_m,
            z_interface,
            top_band_hi: z_interface + tf * (1.0 - li) * a,
            bottom_band_lo: z_interface - tf * li * a,
        })
    }

    /// Horizontal region 0, 1, 2 (paper's 1, 2, 3).
    pub fn horizontal(&self, x: f64) -> usize {
        if x < self.x_left {
            0
        } else if x < self.x_right {
            1
        } else {
            2
        }
    }

    /// Vertical region 0, 1, 2 (paper's A, B, C) relative to `layer`'s traced band.
    pub fn vertical(&self, layer: Layer, z: f64) -> usize {
        let (lo, hi) = match layer {
            Layer::Top => (self.z_interface, self.top_band_hi),
            Layer::Bottom => (self.bottom_band_lo, self.z_interface),
        };
        if z < lo {
            0
        } else if z < hi {
            1
        } else {
            2
        }
    }
}

/// Tag the traced particles of `slice` from the settled bed's positions and masses (done once, before the
/// tools arrive).
pub fn assign_tracers(
    settled_positions: &[[f64; 3]],
    masses_kg: &[f64],
    slice: &TargetSlice,
    regions: &InversionRegions,
) -> Result<Tracers, MetricsError> {
    same_len(
        "assign_tracers",
        "settled_positions",
        settled_positions.len(),
        "masses_kg",
        masses_kg.len(),
    )?;
    all_finite3("settled_positions", settled_positions)?;
    if let Some(i) = masses_kg.iter().position(|m| !(*m > 0.0 && m.is_finite())) {
        return Err(MetricsError::OutOfRange {
            name: "masses_kg",
            value: masses_kg[i],
            allowed: "(0, ∞) kg for every particle",
        });
    }
    let b = Bounds::new(slice, regions)?;
    let particles = settled_positions
        .iter()
        .zip(masses_kg)
        .enumerate()
        .filter_map(|(index, (p, &mass_kg))| {
            let in_slice = b.horizontal(p[0]) == 1 && p[1] >= slice.y_min_m && p[1] < slice.y_max_m;
            let layer = if !in_slice {
                None
            } else if b.vertical(Layer::Top, p[2]) == 1 {
                Some(Layer::Top)
            } else if b.vertical(Layer::Bottom, p[2]) == 1 {
                Some(Layer::Bottom)
            } else {
                None
            };
            layer.map(|layer| Tracer {
                index,
                layer,
                mass_kg,
            })
        })
        .collect();
    Ok(Tracers {
        slice: slice.clone(),
        regions: regions.clone(),
        particle_count: settled_positions.len(),
        particles,
    })
}

impl Tracers {
    /// The absolute region boundaries of the tracers' slice.
    pub fn bounds(&self) -> Result<Bounds, MetricsError> {
        Bounds::new(&self.slice, &self.regions)
    }

    /// Coordinate `axis` (0 = x, 1 = y, 2 = z) [m] and mass [kg] of every tracer of `layer` at `positions`
    /// (settled or final, same particle order): the data of the paper's before/after layer histograms.
    pub fn layer_coordinates(
        &self,
        positions: &[[f64; 3]],
        layer: Layer,
        axis: usize,
    ) -> Result<(Vec<f64>, Vec<f64>), MetricsError> {
        same_len(
            "Tracers::layer_coordinates",
            "particle_count",
            self.particle_count,
            "positions",
            positions.len(),
        )?;
        if axis > 2 {
            return Err(MetricsError::OutOfRange {
                name: "axis",
                value: axis as f64,
                allowed: "0 (x), 1 (y) or 2 (z)",
            });
        }
        Ok(self
            .particles
            .iter()
            .filter(|t| t.layer == layer)
            .map(|t| (positions[t.index][axis], t.mass_kg))
            .unzip())
    }
}

/// Where one traced layer's mass went [kg].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LayerFate {
    /// Traced mass (all of it starts in horizontal region 2 and vertical region B).
    pub initial_kg: f64,
    /// Mass in horizontal regions 1, 2, 3 after ploughing.
    pub horizontal_kg: [f64; 3],
    /// Mass in vertical regions A, B, C after ploughing.
    pub vertical_kg: [f64; 3],
    /// Traced particles (all start in region 2 and B).
    pub initial_count: usize,
    /// Particles in horizontal regions 1, 2, 3 and vertical regions A, B, C after ploughing.
    pub horizontal_count: [usize; 3],
    pub vertical_count: [usize; 3],
}

/// The inversion index of one furrow and the mass fractions it sums.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct InversionIndex {
    /// H_T = M_T2f / M_T2i: top layer still over the slice.
    pub h_t: f64,
    /// H_B = M_B3f / M_B2i: bottom layer moved right of the slice.
    pub h_b: f64,
    /// V_T = M_TAf / M_TBi: top layer moved below its band.
    pub v_t: f64,
    /// V_B = M_BCf / M_BBi: bottom layer moved above its band.
    pub v_b: f64,
    /// I = H_T + H_B + V_T + V_B.
    pub index: f64,
    /// Top layer masses.
    pub top: LayerFate,
    /// Bottom layer masses.
    pub bottom: LayerFate,
}

/// Inversion index of `tracers` given every particle's position after ploughing (same particle order).
pub fn inversion_index(
    tracers: &Tracers,
    final_positions: &[[f64; 3]],
) -> Result<InversionIndex, MetricsError> {
    same_len(
        "inversion_index",
        "tracers.particle_count",
        tracers.particle_count,
        "final_positions",
        final_positions.len(),
    )?;
    all_finite3("final_positions", final_positions)?;
    let b = Bounds::new(&tracers.slice, &tracers.regions)?;
    let empty = || LayerFate {
        initial_kg: 0.0,
        horizontal_kg: [0.0; 3],
        vertical_kg: [0.0; 3],
        initial_count: 0,
        horizontal_count: [0; 3],
        vertical_count: [0; 3],
    };
    let (mut top, mut bottom) = (empty(), empty());
    for t in &tracers.particles {
        let p = final_positions
            .get(t.index)
            .ok_or(MetricsError::OutOfRange {
                name: "tracer index",
                value: t.index as f64,
                allowed: "below the particle count",
            })?;
        let fate = match t.layer {
            Layer::Top => &mut top,
            Layer::Bottom => &mut bottom,
        };
        let (h, v) = (b.horizontal(p[0]), b.vertical(t.layer, p[2]));
        fate.initial_kg += t.mass_kg;
        fate.horizontal_kg[h] += t.mass_kg;
        fate.vertical_kg[v] += t.mass_kg;
        fate.initial_count += 1;
        fate.horizontal_count[h] += 1;
        fate.vertical_count[v] += 1;
    }
    if top.initial_count == 0 {
        return Err(MetricsError::TooFew {
            what: "traced particles in the top layer (slice empty or misplaced)",
            got: 0,
            need: 1,
        });
    }
    if bottom.initial_count == 0 {
        return Err(MetricsError::TooFew {
            what: "traced particles in the bottom layer (slice empty or misplaced)",
            got: 0,
            need: 1,
        });
    }
    let h_t = top.horizontal_kg[1] / top.initial_kg;
    let h_b = bottom.horizontal_kg[2] / bottom.initial_kg;
    let v_t = top.vertical_kg[0] / top.initial_kg;
    let v_b = bottom.vertical_kg[2] / bottom.initial_kg;
    Ok(InversionIndex {
        h_t,
        h_b,
        v_t,
        v_b,
        index: h_t + h_b + v_t + v_b,
        top,
        bottom,
    })
}

/// The index for the two furrows the paper reports (the right furrow only opens space).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PloughInversion {
    /// Furrow 1, cut by the left bottom.
    pub left: InversionIndex,
    /// Furrow 2, cut by the centre bottom.
    pub centre: InversionIndex,
}

/// Inversion index of the left and centre furrows from their tracer sets and the final positions.
pub fn plough_inversion(
    left: &Tracers,
    centre: &Tracers,
    final_positions: &[[f64; 3]],
) -> Result<PloughInversion, MetricsError> {
    Ok(PloughInversion {
        left: inversion_index(left, final_positions)?,
        centre: inversion_index(centre, final_positions)?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    const TOP: f64 = 0.1;
    const A: f64 = 0.0375;
    const W: f64 = 0.0625;
    const X0: f64 = 0.2;

    fn slice() -> TargetSlice {
        TargetSlice {
            x_left_m: X0,
            width_m: W,
            bed_top_z_m: TOP,
            working_depth_m: A,
            y_min_m: 0.5,
            y_max_m: 1.0,
        }
    }

    /// A lattice bed 0.5 m wide, 0.1 m deep, y ∈ [0.4, 1.1], cell 5 mm × 10 mm × 2.5 mm (x, y, z), centres
    /// offset by 0.3, 0.5 and 0.2 cells so that none lies on a region boundary (x: 40 and 52.5 cells; y: 10 and
    /// 60 cells; z: 25, 28.75, 32.5 and 36.25 cells). Masses vary with the index so mass (not count) weighting
    /// is exercised.
    fn bed() -> (Vec<[f64; 3]>, Vec<f64>) {
        let mut pos = Vec::new();
        for iy in 0..70 {
            for ix in 0..100 {
                for iz in 0..40 {
                    pos.push([
                        (ix as f64 + 0.3) * 0.005,
                        0.4 + (iy as f64 + 0.5) * 0.01,
                        (iz as f64 + 0.2) * 0.0025,
                    ]);
                }
            }
        }
        let m = (0..pos.len())
            .map(|i| 1e-4 * (1.0 + (i % 7) as f64 / 7.0))
            .collect();
        (pos, m)
    }

    fn tracers(pos: &[[f64; 3]], m: &[f64]) -> Tracers {
        assign_tracers(pos, m, &slice(), &InversionRegions::default()).unwrap()
    }

    #[test]
    fn tracers_are_the_inner_quarters_of_the_slice() {
        let (pos, m) = bed();
        let t = tracers(&pos, &m);
        // Slice x ∈ [0.2, 0.2625) = cells [40, 52.5) → ix = 40…52, 13 columns; y ∈ [0.5, 1.0) → 50 rows;
        // z_f = 0.0625, IJ at 0.08125, top band [0.08125, 0.090625) = cells [32.5, 36.25) → iz = 33…36, and
        // bottom band [0.071875, 0.08125) = cells [28.75, 32.5) → iz = 29…32: 4 levels each.
        let n_top = t.particles.iter().filter(|p| p.layer == Layer::Top).count();
        let n_bot = t
            .particles
            .iter()
            .filter(|p| p.layer == Layer::Bottom)
            .count();
        assert_eq!((n_top, n_bot), (13 * 50 * 4, 13 * 50 * 4));
        for p in &t.particles {
            let z = pos[p.index][2];
            match p.layer {
                Layer::Top => assert!((0.08125..0.090625).contains(&z)),
                Layer::Bottom => assert!((0.071875..0.08125).contains(&z)),
            }
        }
    }

    #[test]
    fn no_movement_gives_index_one() {
        // Unmoved: all traced mass stays over the slice (H_T = 1) and in its own band; none is right of the
        // slice or outside the bands: H_B = V_T = V_B = 0. Sums of the same masses in the same order: exact.
        let (pos, m) = bed();
        let r = inversion_index(&tracers(&pos, &m), &pos).unwrap();
        assert_eq!(
            (r.h_t, r.h_b, r.v_t, r.v_b, r.index),
            (1.0, 0.0, 0.0, 0.0, 1.0)
        );
    }

    #[test]
    fn hand_built_moves_give_exact_fractions() {
        let (pos, m) = bed();
        let t = tracers(&pos, &m);
        // Top layer moved down a/2 (still over the slice), bottom layer moved right by W and up a/2: every
        // fraction is 1, I = 4 (the maximum).
        let mut fin = pos.clone();
        for p in &t.particles {
            let q = &mut fin[p.index];
            match p.layer {
                Layer::Top => q[2] -= 0.5 * A,
                Layer::Bottom => {
                    q[0] += W;
                    q[2] += 0.5 * A
                }
            }
        }
        let r = inversion_index(&t, &fin).unwrap();
        assert_eq!(
            (r.h_t, r.h_b, r.v_t, r.v_b, r.index),
            (1.0, 1.0, 1.0, 1.0, 4.0)
        );

        // An ideal mouldboard: the slice rotated by 180° about its centre line (x_c, z_c) and laid into the
        // neighbouring furrow (shifted right by W). Top band → below its band, bottom band → above, all of it
        // right of the slice: H_T = 0, H_B = 1, V_T = 1, V_B = 1, I = 3.
        let (xc, zc) = (X0 + 0.5 * W, TOP - 0.5 * A);
        let mut fin = pos.clone();
        for p in &t.particles {
            let q = &mut fin[p.index];
            q[0] = 2.0 * xc - q[0] + W;
            q[2] = 2.0 * zc - q[2];
        }
        let r = inversion_index(&t, &fin).unwrap();
        assert_eq!(
            (r.h_t, r.h_b, r.v_t, r.v_b, r.index),
            (0.0, 1.0, 1.0, 1.0, 3.0)
        );

        // Half-way: only tracers with an even particle index move as in the first case. The fractions are the
        // moved mass over the layer mass, summed independently here (same order, so equal to rounding).
        let mut fin = pos.clone();
        let (mut moved, mut total) = ([0.0; 2], [0.0; 2]);
        for p in &t.particles {
            let k = (p.layer == Layer::Bottom) as usize;
            total[k] += p.mass_kg;
            if p.index % 2 == 0 {
                moved[k] += p.mass_kg;
                let q = &mut fin[p.index];
                match p.layer {
                    Layer::Top => q[2] -= 0.5 * A,
                    Layer::Bottom => {
                        q[0] += W;
                        q[2] += 0.5 * A
                    }
                }
            }
        }
        let r = inversion_index(&t, &fin).unwrap();
        let (ft, fb) = (moved[0] / total[0], moved[1] / total[1]);
        assert!(ft > 0.3 && ft < 0.7 && fb > 0.3 && fb < 0.7);
        assert!((r.h_t - 1.0).abs() < 1e-12, "top stays over the slice");
        assert!(
            (r.v_t - ft).abs() < 1e-12 && (r.h_b - fb).abs() < 1e-12 && (r.v_b - fb).abs() < 1e-12
        );
        assert!((r.index - (1.0 + ft + 2.0 * fb)).abs() < 1e-12);
    }

    #[test]
    fn left_and_centre_reported_separately() {
        let (pos, m) = bed();
        let left = tracers(&pos, &m);
        let mut s = slice();
        s.x_left_m += W;
        let centre = assign_tracers(&pos, &m, &s, &InversionRegions::default()).unwrap();
        // Move the left slice's bottom tracers right by W: they land in the centre slice's columns, which does
        // not change the centre furrow's tracers (tracers are fixed at assignment).
        let mut fin = pos.clone();
        for p in left.particles.iter().filter(|p| p.layer == Layer::Bottom) {
            fin[p.index][0] += W;
        }
        let r = plough_inversion(&left, &centre, &fin).unwrap();
        assert_eq!(r.left.h_b, 1.0);
        assert_eq!(r.centre.index, 1.0);
    }

    #[test]
    fn bad_inputs_are_typed_errors() {
        let (pos, m) = bed();
        let t = tracers(&pos, &m);
        assert!(matches!(
            inversion_index(&t, &pos[1..]),
            Err(MetricsError::LengthMismatch { .. })
        ));
        let bad = InversionRegions {
            layer_interface: 1.0,
            ..Default::default()
        };
        assert!(matches!(
            assign_tracers(&pos, &m, &slice(), &bad),
            Err(MetricsError::OutOfRange {
                name: "layer_interface",
                ..
            })
        ));
        let mut m0 = m.clone();
        m0[3] = 0.0;
        assert!(assign_tracers(&pos, &m0, &slice(), &InversionRegions::default()).is_err());
        let mut far = slice();
        far.x_left_m = 5.0;
        let t = assign_tracers(&pos, &m, &far, &InversionRegions::default()).unwrap();
        assert!(matches!(
            inversion_index(&t, &pos),
            Err(MetricsError::TooFew { .. })
        ));
        let mut nanpos = pos.clone();
        nanpos[10][2] = f64::NAN;
        assert!(matches!(
            inversion_index(&tracers(&pos, &m), &nanpos),
            Err(MetricsError::NonFinite { index: 10, .. })
        ));
    }

    #[test]
    fn layer_coordinates_and_serde_defaults() {
        let (pos, m) = bed();
        let t = tracers(&pos, &m);
        let (z, w) = t.layer_coordinates(&pos, Layer::Bottom, 2).unwrap();
        assert_eq!(z.len(), 13 * 50 * 4);
        assert!(z.iter().all(|z| (0.071875..0.08125).contains(z)));
        let total: f64 = w.iter().sum();
        let r = inversion_index(&t, &pos).unwrap();
        assert!((total - r.bottom.initial_kg).abs() <= 1e-12 * total);
        assert!(t.layer_coordinates(&pos, Layer::Top, 3).is_err());
        // Every boundary has a default and unknown names are refused (config typos must not pass silently).
        let d: InversionRegions = serde_json::from_str("{}").unwrap();
        assert_eq!(d, InversionRegions::default());
        assert!(serde_json::from_str::<InversionRegions>(r#"{"layer_interfac": 0.4}"#).is_err());
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(32))]
        /// Whatever the final positions, each layer's mass is conserved across the three horizontal and across
        /// the three vertical regions (sums differ only by rounding: 1e-12 relative), and every fraction is in
        /// [0, 1] (so I ∈ [0, 4]).
        #[test]
        fn masses_are_conserved(seed in any::<u64>(), spread in 0.0f64..0.2) {
            use rand::{Rng, SeedableRng};
            let (pos, m) = bed();
            let t = tracers(&pos, &m);
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            let fin: Vec<[f64; 3]> = pos
                .iter()
                .map(|p| {
                    let mut q = *p;
                    q[0] += spread * (rng.random::<f64>() - 0.3);
                    q[2] += spread * (rng.random::<f64>() - 0.5);
                    q
                })
                .collect();
            let r = inversion_index(&t, &fin).unwrap();
            for f in [&r.top, &r.bottom] {
                let h: f64 = f.horizontal_kg.iter().sum();
                let v: f64 = f.vertical_kg.iter().sum();
                prop_assert!((h - f.initial_kg).abs() <= 1e-12 * f.initial_kg);
                prop_assert!((v - f.initial_kg).abs() <= 1e-12 * f.initial_kg);
            }
            for x in [r.h_t, r.h_b, r.v_t, r.v_b] {
                prop_assert!((0.0..=1.0).contains(&x));
            }
        }
    }
}
