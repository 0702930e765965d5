//! Archard wear of a tool surface (docs/design.md §3; Archard 1953, J. Appl. Phys. 24, 981; EDEM's Archard model).
//!
//! Per tool triangle the DEM accumulates the wear work Σ F_n·|Δs_t| [N·m] over all contacts and steps
//! (normal force times tangential slip of each contact in that step). The removed volume is Q = W·Σ F_n|Δs_t|
//! with W = K/H [1/Pa] (K dimensionless, H the hardness of the softer surface); the paper's "K ≈ 1e-8" is this W
//! (it is used as a [1/Pa] constant). Depth of a triangle is Q/A. Reported per bottom as the paper does:
//! Σ depth over triangles [mm] (its "total wear"), total volume [mm³] and max depth [mm]; the per-triangle
//! field is kept for plots and ParaView.

use serde::{Deserialize, Serialize};

use super::error::{same_len, MetricsError};
use crate::mesh::TriMesh;

fn default_w() -> f64 {
    1e-8
}

/// Archard wear constant.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArchardParams {
    /// W = K/H [1/Pa], > 0. Default 1e-8: the paper's "the wear constant, K is taken as 1e-8 Pa approximately
    /// as mentioned by Napiorkowski 2019", read as W.
    #[serde(default = "default_w")]
    pub wear_constant_per_pa: f64,
}

impl Default for ArchardParams {
    fn default() -> Self {
        ArchardParams {
            wear_constant_per_pa: default_w(),
        }
    }
}

impl ArchardParams {
    /// W from a dimensionless coefficient K and the hardness H [Pa] of the softer surface.
    pub fn from_k_and_hardness(k: f64, hardness_pa: f64) -> Result<Self, MetricsError> {
        if !(k > 0.0 && k.is_finite()) {
            return Err(MetricsError::OutOfRange {
                name: "k",
                value: k,
                allowed: "(0, ∞)",
            });
        }
        if !(hardness_pa > 0.0 && hardness_pa.is_finite()) {
            return Err(MetricsError::OutOfRange {
                name: "hardness_pa",
                value: hardness_pa,
                allowed: "(0, ∞) Pa",
            });
        }
        Ok(ArchardParams {
            wear_constant_per_pa: k / hardness_pa,
        })
    }
}

/// Per-triangle accumulator of the wear work Σ F_n·|Δs_t| [N·m], for the DEM's probe.
///
/// Contributions are added in the order given; a DEM running contacts in parallel must add them in a fixed
/// order (e.g. per triangle, sorted by particle id) to stay bit-identical across thread counts.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct WearWork {
    /// Σ F_n·|Δs_t| per triangle [N·m].
    pub per_triangle_nm: Vec<f64>,
}

impl WearWork {
    /// Zero work on `triangles` triangles.
    pub fn new(triangles: usize) -> Self {
        WearWork {
            per_triangle_nm: vec![0.0; triangles],
        }
    }

    /// Add one contact step: normal force magnitude `normal_force_n` [N] ≥ 0 and tangential slip `slip_m` [m]
    /// (its absolute value is used) on triangle `triangle`.
    pub fn add(
        &mut self,
        triangle: usize,
        normal_force_n: f64,
        slip_m: f64,
    ) -> Result<(), MetricsError> {
        if triangle >= self.per_triangle_nm.len() {
            return Err(MetricsError::OutOfRange {
                name: "triangle",
                value: triangle as f64,
                allowed: "[0, number of triangles)",
            });
        }
        if !(normal_force_n >= 0.0 && normal_force_n.is_finite()) {
            return Err(MetricsError::OutOfRange {
                name: "normal_force_n",
                value: normal_force_n,
                allowed: "[0, ∞) N",
            });
        }
        if !slip_m.is_finite() {
            return Err(MetricsError::NonFinite {
                what: "slip_m",
                index: triangle,
                value: slip_m,
            });
        }
        self.per_triangle_nm[triangle] += normal_force_n * slip_m.abs();
        Ok(())
    }
}

/// Archard wear of one bottom.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WearReport {
    /// Removed volume per triangle [m³].
    pub volume_m3: Vec<f64>,
    /// Wear depth per triangle [m] (volume / triangle area).
    pub depth_m: Vec<f64>,
    /// Σ depth over all triangles [mm] (the paper's "total wear").
    pub total_depth_mm: f64,
    /// Total removed volume [mm³].
    pub total_volume_mm3: f64,
    /// Largest triangle depth [mm].
    pub max_depth_mm: f64,
    /// Triangle with the largest depth (first one on ties); `None` for an empty mesh.
    pub max_depth_triangle: Option<usize>,
}

/// Archard wear from the per-triangle wear work `work_nm` (Σ F_n|Δs_t| [N·m], one entry per triangle of `mesh`).
pub fn archard_wear(
    mesh: &TriMesh,
    work_nm: &[f64],
    params: &ArchardParams,
) -> Result<WearReport, MetricsError> {
    same_len(
        "archard_wear",
        "mesh.triangles",
        mesh.triangles.len(),
        "work_nm",
        work_nm.len(),
    )?;
    let w = params.wear_constant_per_pa;
    if !(w > 0.0 && w.is_finite()) {
        return Err(MetricsError::OutOfRange {
            name: "wear_constant_per_pa",
            value: w,
            allowed: "(0, ∞) 1/Pa",
        });
    }
    let nv = mesh.vertices.len();
    let mut volume_m3 = Vec::with_capacity(work_nm.len());
    let mut depth_m = Vec::with_capacity(work_nm.len());
    let (mut total_depth, mut total_volume) = (0.0, 0.0);
    let mut max: Option<(usize, f64)> = None;
    for (t, &work) in work_nm.iter().enumerate() {
        if !(work >= 0.0 && work.is_finite()) {
            return Err(MetricsError::OutOfRange {
                name: "work_nm",
                value: work,
                allowed: "[0, ∞) N·m per triangle",
            });
        }
        if mesh.triangles[t].iter().any(|&v| v as usize >= nv) {
            return Err(MetricsError::OutOfRange {
                name: "triangle vertex index",
                value: t as f64,
                allowed: "indices below the vertex count (this value is the triangle number)",
            });
        }
        let area = mesh.triangle_area(t);
        let q = w * work;
        let depth = if q == 0.0 {
            0.0
        } else if area > 0.0 {
            q / area
        } else {
            return Err(MetricsError::OutOfRange {
                name: "triangle area (loaded triangle)",
                value: area,
                allowed: "(0, ∞) m²",
            });
        };
        total_depth += depth;
        total_volume += q;
        if max.is_none_or(|(_, d)| depth > d) {
            max = Some((t, depth));
        }
        volume_m3.push(q);
        depth_m.push(depth);
    }
    Ok(WearReport {
        volume_m3,
        depth_m,
        total_depth_mm: total_depth * 1e3,
        total_volume_mm3: total_volume * 1e9,
        max_depth_mm: max.map_or(0.0, |(_, d)| d * 1e3),
        max_depth_triangle: max.map(|(t, _)| t),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Index of the triangle of `mesh` (a z = const plate) containing (x, y), by barycentric signs.
    fn locate(mesh: &TriMesh, x: f64, y: f64) -> usize {
        (0..mesh.triangles.len())
            .find(|&t| {
                let [a, b, c] = mesh.corners(t);
                let s = |p: [f64; 3], q: [f64; 3]| {
                    (q[0] - p[0]) * (y - p[1]) - (q[1] - p[1]) * (x - p[0])
                };
                s(a, b) >= 0.0 && s(b, c) >= 0.0 && s(c, a) >= 0.0
            })
            .expect("point on the plate")
    }

    /// A sphere pressed on a plate with constant normal load F slides a distance s along y at x = x0 over a
    /// 4 × 10 cell plate (cells 0.05 × 0.1 m, each split by its diagonal). Stepped as a DEM would, each step's
    /// work is booked on the triangle under the step's midpoint. Theory: Q_total = W F s; in each cell the path
    /// spends a fraction f = (x0 − x_i)/dx of dy in the lower-right triangle and 1 − f in the upper-left one, so
    /// Q_tri = W F ℓ_tri and depth = Q_tri / A_tri with A_tri = dx dy / 2. Step ends fall on triangle borders
    /// exactly (f = 0.25, 100 steps per cell), so only float rounding remains: 1e-12 relative.
    #[test]
    fn sphere_on_plate_matches_archard() {
        let (nx, ny, dx, dy) = (4usize, 10usize, 0.05, 0.1);
        let plate = TriMesh::rectangle(0.0, nx as f64 * dx, 0.0, ny as f64 * dy, 0.0, nx, ny);
        let params = ArchardParams::from_k_and_hardness(2e-3, 2e5).unwrap(); // W = 1e-8 1/Pa
        assert!((params.wear_constant_per_pa - 1e-8).abs() < 1e-22);
        let (load, x0, steps_per_cell) = (50.0, 1.25 * dx, 100usize); // cell i = 1, f = 0.25
        let ds = dy / steps_per_cell as f64;
        let mut work = WearWork::new(plate.triangles.len());
        let steps = ny * steps_per_cell;
        for k in 0..steps {
            let y_mid = (k as f64 + 0.5) * ds;
            work.add(
                locate(&plate, x0, y_mid),
                load,
                if k % 2 == 0 { ds } else { -ds },
            )
            .unwrap();
        }
        let rep = archard_wear(&plate, &work.per_triangle_nm, &params).unwrap();
        let s = ny as f64 * dy;
        let w = params.wear_constant_per_pa;
        let q_total = w * load * s;
        assert!((rep.total_volume_mm3 * 1e-9 - q_total).abs() < 1e-12 * q_total);
        let area = dx * dy / 2.0;
        let f = 0.25;
        let (q_lower, q_upper) = (w * load * f * dy, w * load * (1.0 - f) * dy);
        let mut loaded = 0;
        for t in 0..plate.triangles.len() {
            let (i, j, upper) = ((t / 2) % nx, t / (2 * nx), t % 2 == 1);
            let expect = if i == 1 {
                if upper {
                    q_upper
                } else {
                    q_lower
                }
            } else {
                0.0
            };
            assert!(
                (rep.volume_m3[t] - expect).abs() <= 1e-12 * q_total,
                "tri {t} cell ({i},{j})"
            );
            assert!((rep.depth_m[t] - expect / area).abs() <= 1e-12 * q_total / area);
            loaded += (expect > 0.0) as usize;
        }
        assert_eq!(loaded, 2 * ny);
        // Σ depth = ny (q_lower + q_upper)/A = W F s / A; max depth on an upper-left triangle of cell 1.
        let depth_sum_mm = q_total / area * 1e3;
        assert!((rep.total_depth_mm - depth_sum_mm).abs() < 1e-12 * depth_sum_mm);
        // (Triangle areas differ in the last bits from cell to cell, so which upper triangle wins is rounding.)
        assert!((rep.max_depth_mm - q_upper / area * 1e3).abs() < 1e-12 * rep.max_depth_mm);
        let tmax = rep.max_depth_triangle.unwrap();
        assert!(
            tmax % 2 == 1 && (tmax / 2) % nx == 1,
            "max on triangle {tmax}"
        );
    }

    #[test]
    fn default_wear_constant_is_the_papers() {
        let p: ArchardParams = serde_json::from_str("{}").unwrap();
        assert_eq!(p.wear_constant_per_pa, 1e-8);
        // Units: 100 N pressed over 3 m of sliding removes W·F·s = 3e-6 m³ = 3000 mm³.
        let plate = TriMesh::rectangle(0.0, 0.1, 0.0, 0.1, 0.0, 1, 1);
        let rep = archard_wear(&plate, &[300.0, 0.0], &p).unwrap();
        assert!((rep.total_volume_mm3 - 3000.0).abs() < 1e-9);
        // Depth on a 0.005 m² triangle: 3e-6 / 5e-3 = 6e-4 m = 0.6 mm.
        assert!((rep.max_depth_mm - 0.6).abs() < 1e-12);
    }

    #[test]
    fn bad_inputs_are_typed_errors() {
        let plate = TriMesh::rectangle(0.0, 1.0, 0.0, 1.0, 0.0, 1, 1);
        let p = ArchardParams::default();
        assert!(matches!(
            archard_wear(&plate, &[1.0], &p),
            Err(MetricsError::LengthMismatch { .. })
        ));
        assert!(matches!(
            archard_wear(&plate, &[1.0, -1.0], &p),
            Err(MetricsError::OutOfRange {
                name: "work_nm",
                ..
            })
        ));
        let bad = ArchardParams {
            wear_constant_per_pa: 0.0,
        };
        assert!(archard_wear(&plate, &[1.0, 1.0], &bad).is_err());
        let mut degenerate = plate.clone();
        degenerate.vertices[2] = degenerate.vertices[1];
        degenerate.vertices[3] = degenerate.vertices[0];
        assert!(matches!(
            archard_wear(&degenerate, &[1.0, 0.0], &p),
            Err(MetricsError::OutOfRange { .. })
        ));
        let mut w = WearWork::new(2);
        assert!(w.add(2, 1.0, 1.0).is_err());
        assert!(w.add(0, -1.0, 1.0).is_err());
        assert!(w.add(0, 1.0, f64::INFINITY).is_err());
        assert!(ArchardParams::from_k_and_hardness(1e-3, 0.0).is_err());
    }
}
