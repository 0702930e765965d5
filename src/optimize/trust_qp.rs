//! The constrained sub-step: local models fitted to the evaluations so far, and the
//! trust-region program solved with clarabel (sequential linear programming with a trust region
//! and a proximal term, Fletcher 1987 §14.4; ratio test and radius update of Conn, Gould & Toint
//! 2000, Algorithm 6.1.1).
//!
//! Around the centre `c` (scaled), with models `f(c + d) ≈ f(c) + gᵀd + ½κ_f‖d‖²` and, for each
//! constraint, `hᵢ(c + d) ≈ hᵢ(c) + aᵢᵀd + ½κᵢ‖d‖²` (`hᵢ = valueᵢ/limitᵢ − 1`; gradient and one
//! isotropic curvature fitted by weighted least squares), the step solves
//!
//! `min ½ μ ‖d‖² − gᵀd   s.t.  hᵢ(c) + aᵢᵀd + ½κᵢ⁺‖d‖² ≤ 0,  Â(c + d) ≤ b̂,  0 ≤ c + d ≤ 1,  ‖d‖ ≤ Δ`
//!
//! with `‖·‖` the ∞-norm (linear rows) or the 2-norm (a second-order cone), `μ = max(π‖g‖/Δ, −κ_f)`
//! (π small: the proximal term keeps the program strictly convex and lets the trust region bind
//! unless the fitted concavity of the objective says the optimum is nearer), and `κᵢ⁺ = max(κᵢ, 0)`
//! (a second-order cone per constraint; with κᵢ⁺ = 0 the row is the plain linearization), so
//! that a convex constraint such as draft is not overshot.

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use super::qp::ConvexProgram;

/// A local model `value + gradientᵀd + ½·curvature·‖d‖²`, `d = u − centre`, in scaled coordinates.
#[derive(Clone, Debug, PartialEq)]
pub struct LinearModel {
    /// Value at the centre (the evaluated value there, the model interpolates it).
    pub value: f64,
    /// Gradient with respect to the scaled vector.
    pub gradient: Vec<f64>,
    /// Fitted isotropic curvature κ of `value + gᵀd + ½κ‖d‖²` (0 when fitted without it).
    pub curvature: f64,
}

/// Weighted least-squares model through the centre value:
/// `min_{g,κ} Σⱼ wⱼ (gᵀδⱼ + ½κ‖δⱼ‖² − (fⱼ − f_c))²` (κ ≡ 0 unless `with_curvature` and at least
/// n + 2 points), `δⱼ = uⱼ − c`, weights `wⱼ = 1/(‖δⱼ‖² (1 + (‖δⱼ‖/ρ)²))` with
/// `ρ` the larger of `radius` and the n-th nearest distance: the 1/‖δ‖² makes each point a
/// directional-derivative sample of equal weight, the Cauchy factor favours points within ρ
/// while keeping far ones (which may be the only ones spanning some direction, e.g. when the
/// near points all lie along an active constraint).
/// `points` must be sorted nearest first. Directions the points resolve to worse than 1e-4 of
/// the best get a zero component (truncated SVD). Returns `None` with fewer than n points.
pub fn fit_linear_model(
    centre: &[f64],
    f_centre: f64,
    points: &[(Vec<f64>, f64)],
    radius: f64,
    with_curvature: bool,
) -> Option<LinearModel> {
    let n = centre.len();
    let pts: Vec<(Vec<f64>, f64, f64)> = points
        .iter()
        .map(|(u, f)| {
            let d: Vec<f64> = u.iter().zip(centre).map(|(a, b)| a - b).collect();
            let r = d.iter().map(|x| x * x).sum::<f64>().sqrt();
            (d, r, f - f_centre)
        })
        .filter(|p| p.1 > 1e-12)
        .collect();
    if pts.len() < n {
        return None;
    }
    let rho = radius.max(pts[n - 1].1);
    let m = pts.len();
    // The curvature needs one point more than the gradient, plus one of redundancy.
    let curv = with_curvature && m >= n + 2;
    let cols = n + usize::from(curv);
    let mut a = DMatrix::<f64>::zeros(m, cols);
    let mut b = DVector::<f64>::zeros(m);
    for (i, (d, r, df)) in pts.iter().enumerate() {
        let w = (1.0 / (1.0 + (r / rho).powi(2))).sqrt() / r;
        for j in 0..n {
            a[(i, j)] = w * d[j];
        }
        if curv {
            // Column ½‖δ‖²/ρ (unknown κρ): same magnitude as the δ columns near r ≈ ρ.
            a[(i, n)] = w * 0.5 * r * r / rho;
        }
        b[i] = w * df;
    }
    let svd = a.svd(true, true);
    let smax = svd.singular_values.max();
    let smin = svd.singular_values.min();
    if smax.is_nan() || smax <= 0.0 || smin.is_nan() {
        return None;
    }
    // Truncated SVD: directions the points resolve to worse than 1e-4 of the best get a zero
    // gradient component (minimum-norm solution) instead of noise amplified by 1/σ.
    let g = svd.solve(&b, 1e-4 * smax).ok()?;
    let gradient: Vec<f64> = g.iter().take(n).copied().collect();
    let curvature = if curv { g[n] / rho } else { 0.0 };
    if !curvature.is_finite() {
        return None;
    }
    gradient
        .iter()
        .all(|x| x.is_finite())
        .then_some(LinearModel {
            value: f_centre,
            gradient,
            curvature,
        })
}

/// Shape of the trust region.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TrustNorm {
    /// ‖d‖∞ ≤ Δ (box; the program is a QP).
    Box,
    /// ‖d‖₂ ≤ Δ (second-order cone; the program is an SOCP).
    Ball,
}

/// Inputs of one trust-region sub-step in scaled coordinates.
#[derive(Clone, Debug)]
pub struct TrustProblem<'a> {
    /// Centre (feasible for box and linear rows).
    pub centre: &'a [f64],
    /// Objective model (to maximize).
    pub objective: &'a LinearModel,
    /// Normalized constraint models (`h ≤ 0` is feasible) with their curvature bound κ ≥ 0:
    /// the step keeps `h(c) + aᵀd + ½κ‖d‖² ≤ 0` (a second-order cone when κ > 0).
    pub constraints: &'a [(LinearModel, f64)],
    /// Linear feasibility rows `Â u ≤ b̂`.
    pub a: &'a [Vec<f64>],
    /// Their right-hand sides.
    pub b: &'a [f64],
    /// Trust radius Δ.
    pub radius: f64,
    /// Trust-region norm.
    pub norm: TrustNorm,
    /// Proximal factor κ (μ = κ‖g‖/Δ).
    pub proximal: f64,
}

/// The step `d` and its predicted objective increase `gᵀd`.
#[derive(Clone, Debug, PartialEq)]
pub struct TrustStep {
    /// Step in scaled coordinates.
    pub step: Vec<f64>,
    /// Predicted increase of the objective, `gᵀd`.
    pub predicted: f64,
}

/// Solves the sub-step program with clarabel; `Err(status)` when it is not solved (the caller
/// rejects the step).
pub fn trust_step(p: &TrustProblem) -> Result<TrustStep, String> {
    let n = p.centre.len();
    let g = &p.objective.gradient;
    let gnorm = g.iter().map(|x| x * x).sum::<f64>().sqrt();
    // Proximal weight π‖g‖/Δ, or the model's own concavity −κ when that is larger.
    let mu = (p.proximal * gnorm.max(1e-12) / p.radius).max(-p.objective.curvature);
    let mut rows: Vec<(Vec<f64>, f64)> = Vec::new();
    let mut quad_rows = Vec::new();
    for (c, kappa) in p.constraints {
        if *kappa > 0.0 {
            quad_rows.push((c.gradient.clone(), c.value, *kappa));
        } else {
            rows.push((c.gradient.clone(), -c.value));
        }
    }
    for (a, b) in p.a.iter().zip(p.b) {
        let ac: f64 = a.iter().zip(p.centre).map(|(x, y)| x * y).sum();
        rows.push((a.clone(), b - ac));
    }
    let inf = p.norm == TrustNorm::Box;
    for i in 0..n {
        let mut e = vec![0.0; n];
        e[i] = 1.0;
        let up = 1.0 - p.centre[i];
        let down = p.centre[i];
        rows.push((e.clone(), if inf { up.min(p.radius) } else { up }));
        e[i] = -1.0;
        rows.push((e, if inf { down.min(p.radius) } else { down }));
    }
    let prog = ConvexProgram {
        p_diag: vec![mu; n],
        q: g.iter().map(|x| -x).collect(),
        rows,
        ball: (!inf).then(|| (vec![0.0; n], p.radius)),
        quad_rows,
    };
    let step = prog.solve()?;
    let predicted = g.iter().zip(&step).map(|(a, b)| a * b).sum();
    Ok(TrustStep { step, predicted })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fit_recovers_exact_gradient_of_affine_function() {
        // f = 1 + 2u₀ − 3u₁: the fit is exact for an affine function (to SVD round-off, 1e-10).
        let c = [0.4, 0.6];
        let f = |u: &[f64]| 1.0 + 2.0 * u[0] - 3.0 * u[1];
        let pts: Vec<(Vec<f64>, f64)> = [[0.45, 0.6], [0.4, 0.7], [0.3, 0.5], [0.6, 0.9]]
            .iter()
            .map(|u| (u.to_vec(), f(u)))
            .collect();
        let m = fit_linear_model(&c, f(&c), &pts, 0.1, false).unwrap();
        assert!(
            (m.gradient[0] - 2.0).abs() < 1e-10 && (m.gradient[1] + 3.0).abs() < 1e-10,
            "{m:?}"
        );
        // Points along u₀ only resolve ∂f/∂u₀; the unresolved ∂f/∂u₁ is set to 0 (minimum norm).
        let line: Vec<(Vec<f64>, f64)> = [[0.5, 0.6], [0.6, 0.6]]
            .iter()
            .map(|u| (u.to_vec(), f(u)))
            .collect();
        let m = fit_linear_model(&c, f(&c), &line, 0.1, false).unwrap();
        assert!(
            (m.gradient[0] - 2.0).abs() < 1e-10 && m.gradient[1].abs() < 1e-10,
            "{m:?}"
        );
        // Fewer points than dimensions: no model.
        assert!(fit_linear_model(&c, f(&c), &line[..1], 0.1, false).is_none());
    }

    #[test]
    fn fit_recovers_isotropic_curvature() {
        // f = 1 + 2δ₀ − 3δ₁ + ½·4‖δ‖² around c: exact with ≥ n + 2 points (SVD round-off 1e-9).
        let c = [0.4, 0.6];
        let f = |u: &[f64]| {
            let d = [u[0] - c[0], u[1] - c[1]];
            1.0 + 2.0 * d[0] - 3.0 * d[1] + 2.0 * (d[0] * d[0] + d[1] * d[1])
        };
        let pts: Vec<(Vec<f64>, f64)> =
            [[0.45, 0.6], [0.4, 0.7], [0.3, 0.5], [0.6, 0.9], [0.5, 0.55]]
                .iter()
                .map(|u| (u.to_vec(), f(u)))
                .collect();
        let m = fit_linear_model(&c, f(&c), &pts, 0.1, true).unwrap();
        assert!(
            (m.gradient[0] - 2.0).abs() < 1e-9 && (m.gradient[1] + 3.0).abs() < 1e-9,
            "{m:?}"
        );
        assert!((m.curvature - 4.0).abs() < 1e-9, "{m:?}");
    }

    #[test]
    fn box_step_stops_at_linearized_constraint() {
        // Maximize u₀ + u₁ from c = (0.2, 0.2) with h = u₀ + u₁ − 0.5 ≤ 0, Δ = 0.3 (box):
        // the step moves along (1, 1) until h = 0: predicted gain 0.1, each coordinate +0.05
        // (equal split by the proximal term). clarabel accuracy 1e-8 → 1e-6 tolerance.
        let c = [0.2, 0.2];
        let obj = LinearModel {
            value: 0.4,
            gradient: vec![1.0, 1.0],
            curvature: 0.0,
        };
        let h = LinearModel {
            value: -0.1,
            gradient: vec![1.0, 1.0],
            curvature: 0.0,
        };
        let step = trust_step(&TrustProblem {
            centre: &c,
            objective: &obj,
            constraints: &[(h, 0.0)],
            a: &[],
            b: &[],
            radius: 0.3,
            norm: TrustNorm::Box,
            proximal: 1e-3,
        })
        .unwrap();
        assert!((step.predicted - 0.1).abs() < 1e-6, "{step:?}");
        assert!(
            (step.step[0] - 0.05).abs() < 1e-6 && (step.step[1] - 0.05).abs() < 1e-6,
            "{step:?}"
        );
    }

    #[test]
    fn ball_step_follows_gradient_to_radius() {
        // Unconstrained in a 2-norm ball of 0.1: d = 0.1·g/‖g‖ with g = (3, 4) → (0.06, 0.08);
        // μ = 1e-3·5/0.1 shortens an interior step only if ‖g‖/μ < Δ (here 100 ≫ 0.1).
        let c = [0.5, 0.5];
        let obj = LinearModel {
            value: 0.0,
            gradient: vec![3.0, 4.0],
            curvature: 0.0,
        };
        let step = trust_step(&TrustProblem {
            centre: &c,
            objective: &obj,
            constraints: &[],
            a: &[],
            b: &[],
            radius: 0.1,
            norm: TrustNorm::Ball,
            proximal: 1e-3,
        })
        .unwrap();
        // The objective is flat to second order along the sphere: an angle error θ costs ‖g‖Δθ²/2,
        // so clarabel's 1e-8 objective accuracy allows θ ≈ 2e-4, i.e. 2e-5 on a 0.1 step. The gain
        // itself (0.5 = ‖g‖Δ) is first-order accurate: 1e-6.
        assert!(
            (step.step[0] - 0.06).abs() < 2e-5 && (step.step[1] - 0.08).abs() < 2e-5,
            "{step:?}"
        );
        assert!((step.predicted - 0.5).abs() < 1e-6, "{step:?}");
    }

    #[test]
    fn infeasible_linearization_is_an_error() {
        // h = 1 at the centre with gradient (1, 0): needs d₀ ≤ −1, outside Δ = 0.1.
        let c = [0.5, 0.5];
        let obj = LinearModel {
            value: 0.0,
            gradient: vec![1.0, 0.0],
            curvature: 0.0,
        };
        let h = LinearModel {
            value: 1.0,
            gradient: vec![1.0, 0.0],
            curvature: 0.0,
        };
        let r = trust_step(&TrustProblem {
            centre: &c,
            objective: &obj,
            constraints: &[(h, 0.0)],
            a: &[],
            b: &[],
            radius: 0.1,
            norm: TrustNorm::Box,
            proximal: 1e-3,
        });
        assert!(r.is_err());
    }
}
