//! A phase of argmin 0.11's Nelder–Mead (Nelder & Mead 1965, the coefficients α = 1, γ = 2,
//! ρ = ½, σ = ½ of Gao & Han 2012's standard form) on the scaled design vector, and the choice of
//! the simplex a phase starts from.
//!
//! argmin's `init` unwraps the cost of every vertex, so callers evaluate the vertices first and
//! the cost closure answers them from memory; a closure error (budget spent, evaluation aborted)
//! ends the phase.

use std::cell::RefCell;

use argmin::core::{CostFunction, Error, Executor, State, TerminationReason};
use argmin::solver::neldermead::NelderMead;

/// How a phase ended.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum PhaseEnd {
    /// Ran its iterations.
    Iterations,
    /// Standard deviation of the vertex costs fell below the tolerance.
    Converged,
    /// The cost closure refused (budget or abort; the caller knows which).
    Stopped,
}

/// Cost closure of a phase: `None` stops it.
type CostFn<'f> = &'f mut dyn FnMut(&[f64]) -> Option<f64>;

struct Problem<'f> {
    f: RefCell<CostFn<'f>>,
}

impl CostFunction for Problem<'_> {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, u: &Self::Param) -> Result<f64, Error> {
        (self.f.borrow_mut())(u).ok_or_else(|| Error::msg("stop"))
    }
}

/// Runs up to `iters` Nelder–Mead iterations from `simplex` (n + 1 scaled vertices), minimizing
/// `cost` (which returns `None` to stop). Returns the best vertex argmin reports, if it finished.
pub(crate) fn run_phase(
    simplex: Vec<Vec<f64>>,
    iters: u64,
    sd_tolerance: f64,
    cost: &mut dyn FnMut(&[f64]) -> Option<f64>,
) -> (Option<Vec<f64>>, PhaseEnd) {
    let solver = match NelderMead::new(simplex).with_sd_tolerance(sd_tolerance) {
        Ok(s) => s,
        Err(_) => return (None, PhaseEnd::Stopped),
    };
    let problem = Problem {
        f: RefCell::new(cost),
    };
    match Executor::new(problem, solver)
        .configure(|s| s.max_iters(iters))
        .run()
    {
        Ok(res) => {
            let end = match res.state.get_termination_reason() {
                Some(TerminationReason::SolverConverged) => PhaseEnd::Converged,
                _ => PhaseEnd::Iterations,
            };
            (res.state.get_best_param().cloned(), end)
        }
        Err(_) => (None, PhaseEnd::Stopped),
    }
}

/// Direction residual of `v` after removing its components along the orthonormal `basis`.
fn residual(v: &[f64], basis: &[Vec<f64>]) -> Vec<f64> {
    let mut r = v.to_vec();
    for b in basis {
        let d: f64 = r.iter().zip(b).map(|(x, y)| x * y).sum();
        r.iter_mut().zip(b).for_each(|(x, y)| *x -= d * y);
    }
    r
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// Simplex around `centre`: vertices taken from `candidates` nearest first (ties by order) that
/// keep the edge directions well conditioned (each new edge keeps ≥ 30 % of its length outside
/// the span of the previous ones), then axis steps of length `step` along the least covered axes
/// (towards the inside of the unit cube). Returns the vertices, `centre` first, and how many are
/// new axis steps (the last ones).
pub(crate) fn simplex_around(
    centre: &[f64],
    candidates: &[Vec<f64>],
    step: f64,
) -> (Vec<Vec<f64>>, usize) {
    let n = centre.len();
    let mut order: Vec<(f64, usize)> = candidates
        .iter()
        .enumerate()
        .map(|(i, c)| (norm(&residual(&sub(c, centre), &[])), i))
        .filter(|(d, _)| *d > 1e-12)
        .collect();
    order.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let mut basis: Vec<Vec<f64>> = Vec::new();
    let mut verts = vec![centre.to_vec()];
    for (d, i) in order {
        if basis.len() == n {
            break;
        }
        let r = residual(&sub(&candidates[i], centre), &basis);
        let rn = norm(&r);
        if rn >= 0.3 * d {
            basis.push(r.iter().map(|x| x / rn).collect());
            verts.push(candidates[i].clone());
        }
    }
    let mut added = 0;
    while basis.len() < n {
        // Axis least represented in the current span.
        let mut best = (f64::NEG_INFINITY, 0, vec![]);
        for k in 0..n {
            let mut e = vec![0.0; n];
            e[k] = 1.0;
            let r = residual(&e, &basis);
            let rn = norm(&r);
            if rn > best.0 + 1e-12 {
                best = (rn, k, r);
            }
        }
        let (rn, k, r) = best;
        let mut v = centre.to_vec();
        v[k] += if centre[k] + step <= 1.0 { step } else { -step };
        basis.push(r.iter().map(|x| x / rn).collect());
        verts.push(v);
        added += 1;
    }
    (verts, added)
}

fn sub(a: &[f64], b: &[f64]) -> Vec<f64> {
    a.iter().zip(b).map(|(x, y)| x - y).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn phase_minimizes_rosenbrock_like_bowl() {
        // Smooth convex bowl with minimum at (0.3, 0.7): 200 iterations of standard NM reach it
        // to 1e-4 (NM converges linearly on a strictly convex quadratic in 2-D).
        let mut f = |u: &[f64]| Some((u[0] - 0.3).powi(2) + 3.0 * (u[1] - 0.7).powi(2));
        let (best, _) = run_phase(
            vec![vec![0.5, 0.5], vec![0.6, 0.5], vec![0.5, 0.6]],
            200,
            1e-14,
            &mut f,
        );
        let b = best.unwrap();
        assert!(
            (b[0] - 0.3).abs() < 1e-4 && (b[1] - 0.7).abs() < 1e-4,
            "{b:?}"
        );
    }

    #[test]
    fn phase_stops_when_cost_refuses() {
        let mut calls = 0;
        let mut f = |u: &[f64]| {
            calls += 1;
            (calls <= 5).then(|| u[0] * u[0])
        };
        let (best, end) = run_phase(vec![vec![0.5], vec![0.6]], 100, 0.0, &mut f);
        assert_eq!(end, PhaseEnd::Stopped);
        assert!(best.is_none());
    }

    #[test]
    fn simplex_prefers_near_independent_points_and_fills_axes() {
        let c = vec![0.5, 0.5, 0.5];
        let cands = vec![
            vec![0.6, 0.5, 0.5],  // near, along x
            vec![0.7, 0.5, 0.5],  // collinear with the first: skipped
            vec![0.5, 0.65, 0.5], // along y
            vec![0.9, 0.9, 0.9],  // far, but independent; 3rd pick after collinear skipped
        ];
        let (v, added) = simplex_around(&c, &cands, 0.1);
        assert_eq!(added, 0);
        assert_eq!(
            v,
            vec![
                c.clone(),
                cands[0].clone(),
                cands[2].clone(),
                cands[3].clone()
            ]
        );
        let (v, added) = simplex_around(&c, &cands[..2], 0.1);
        assert_eq!(added, 2);
        assert_eq!(v.len(), 4);
        // The fills are along y and z (x is covered), with +0.1 steps.
        assert!(
            v.contains(&vec![0.5, 0.6, 0.5]) && v.contains(&vec![0.5, 0.5, 0.6]),
            "{v:?}"
        );
    }
}
