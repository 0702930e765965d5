//! The calibration solver, free of the DEM: find parameters p in a box where a noisy measured angle a(p)
//! (a mean over seeds with standard error σ_a) hits a target t within a tolerance τ.
//!
//! - One parameter: argmin's Brent root finder (Brent 1973) on a(p) − t over the box, after both ends are
//!   measured: a target outside [a(lo), a(hi)] (beyond the tolerance) is reported as out of reach, not
//!   as a failed fit. Its tolerance on p is the resolution the seed spread allows, σ_a / |s| with s the
//!   slope between the ends.
//! - Several parameters: argmin's Nelder–Mead on the box scaled to the unit cube (points clamped into it),
//!   minimizing ((a − t) / τ)², 0 at an accepted point; the simplex is converged when its costs spread less
//!   than (σ_a / 2τ)², σ_a of the centre point (every vertex within about σ_a of the target).
//!
//! Stopping rule (both): a point whose angle lies inside the band by more than its standard error,
//! |a − t| ≤ τ − σ_a, ends the search; so does the resolution limit above, or the budget of points.
//! The fitted point is the first accepted point; failing that, with one parameter, the root of the
//! least-squares line through the measured points (its angle the line's value ± its standard error), else
//! the measured point nearest the target. Its uncertainty is σ_p,i = σ_a / |∂a/∂p_i|, σ_a its angle's
//! standard error and the slope that of the least-squares line (plane) through the measured points: the
//! solver's points close in on the target, and a fit over all of them keeps out the seed noise of two
//! nearby points.

use argmin::core::{CostFunction, Error, Executor, State, TerminationReason};
use argmin::solver::brent::BrentRoot;
use argmin::solver::neldermead::NelderMead;
use serde::{Deserialize, Serialize};
use std::cell::RefCell;

/// A measured angle: mean over seeds and its standard error [deg].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Estimate {
    pub mean_deg: f64,
    pub se_deg: f64,
}

/// What the solver is asked.
#[derive(Clone, Debug, PartialEq)]
pub struct Problem {
    /// Lower and upper bounds of each parameter.
    pub lo: Vec<f64>,
    pub hi: Vec<f64>,
    /// Target angle t and tolerance τ [deg].
    pub target_deg: f64,
    pub tolerance_deg: f64,
    /// Most distinct points measured.
    pub max_points: usize,
}

/// One measured point of the solver's path.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PathPoint {
    /// Order of measurement (0-based).
    pub index: usize,
    pub params: Vec<f64>,
    pub angle: Estimate,
    /// Inside the band by more than its standard error (|a − t| ≤ τ − σ_a).
    pub accepted: bool,
}

/// How the search ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// A point inside the band by more than its standard error.
    Converged,
    /// The remaining interval (simplex) is below what the seed spread resolves.
    ResolutionLimit,
    /// The budget of points was spent first.
    Budget,
    /// The target band lies outside the angles the ends of the range give (one parameter).
    OutOfReach,
}

/// The solver's answer.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Fit {
    pub outcome: Outcome,
    /// The first accepted point; else, with one parameter, the root of the least-squares line through the
    /// path (clamped to the range); else the measured point nearest the target.
    pub params: Vec<f64>,
    /// The angle at `params`: measured there, or the line's prediction with its standard error.
    pub angle: Estimate,
    /// Whether `params` is the line's root rather than a measured point.
    pub from_line: bool,
    /// The measured point nearest the target.
    pub nearest: PathPoint,
    /// Slope ∂a/∂p_i of the least-squares plane through the path [deg per unit] (NaN if undetermined).
    pub slope: Vec<f64>,
    /// Uncertainty of each parameter from the angle's standard error: σ_a / |∂a/∂p_i|.
    pub sigma: Vec<f64>,
    /// Every distinct point measured, in order.
    pub path: Vec<PathPoint>,
}

fn accepted(a: &Estimate, p: &Problem) -> bool {
    (a.mean_deg - p.target_deg).abs() <= p.tolerance_deg - a.se_deg
}

/// Measured points, each measured once; the budget counts distinct points.
struct Memo<'f> {
    f: &'f mut dyn FnMut(&[f64]) -> anyhow::Result<Estimate>,
    path: Vec<PathPoint>,
    budget: usize,
    /// Why measuring stopped: the budget, or an error of the measurement.
    stop: Option<Stop>,
}

enum Stop {
    Budget,
    Failed(anyhow::Error),
}

impl Memo<'_> {
    fn at(&mut self, p: &[f64], problem: &Problem) -> Option<Estimate> {
        if let Some(q) = self.path.iter().find(|q| q.params == p) {
            return Some(q.angle);
        }
        if self.stop.is_some() {
            return None;
        }
        if self.path.len() >= self.budget {
            self.stop = Some(Stop::Budget);
            return None;
        }
        match (self.f)(p) {
            Ok(a) => {
                self.path.push(PathPoint {
                    index: self.path.len(),
                    params: p.to_vec(),
                    angle: a,
                    accepted: accepted(&a, problem),
                });
                Some(a)
            }
            Err(e) => {
                self.stop = Some(Stop::Failed(e));
                None
            }
        }
    }
}

struct Cost<'m, 'f> {
    memo: &'m RefCell<Memo<'f>>,
    problem: &'m Problem,
    /// Scalar problem: a − t (0 when accepted); otherwise the shrunken-band distance on the unit cube.
    scalar: bool,
}

impl Cost<'_, '_> {
    fn point(&self, u: &[f64]) -> Vec<f64> {
        let p = self.problem;
        u.iter()
            .enumerate()
            .map(|(i, &x)| p.lo[i] + x.clamp(0.0, 1.0) * (p.hi[i] - p.lo[i]))
            .collect()
    }
}

impl CostFunction for Cost<'_, '_> {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, u: &Vec<f64>) -> Result<f64, Error> {
        let p = self.point(u);
        let a = self
            .memo
            .borrow_mut()
            .at(&p, self.problem)
            .ok_or_else(|| Error::msg("stop"))?;
        let (t, tol) = (self.problem.target_deg, self.problem.tolerance_deg);
        if self.scalar {
            return Ok(if accepted(&a, self.problem) {
                0.0
            } else {
                a.mean_deg - t
            });
        }
        // Outside the unit cube the clamped point is measured; the distance keeps the simplex inside.
        let outside: f64 = u.iter().map(|x| (x - x.clamp(0.0, 1.0)).abs()).sum();
        let miss = if accepted(&a, self.problem) {
            0.0
        } else {
            (a.mean_deg - t) / tol
        };
        Ok(miss * miss + 10.0 * outside)
    }
}

/// The scalar version of the Brent problem on u ∈ [0, 1].
struct Scalar<'c, 'm, 'f>(&'c Cost<'m, 'f>);

impl CostFunction for Scalar<'_, '_, '_> {
    type Param = f64;
    type Output = f64;
    fn cost(&self, u: &f64) -> Result<f64, Error> {
        self.0.cost(&vec![*u])
    }
}

/// Errors of the solver that are not an outcome.
#[derive(Debug, thiserror::Error)]
pub enum SolveError {
    #[error("calibration problem: {0}")]
    Invalid(String),
    #[error(transparent)]
    Measure(anyhow::Error),
}

/// Solve `problem` with the measurement `f` (mean and standard error of the angle at a parameter point).
pub fn solve(
    problem: &Problem,
    f: &mut dyn FnMut(&[f64]) -> anyhow::Result<Estimate>,
) -> Result<Fit, SolveError> {
    let n = problem.lo.len();
    if n == 0 || problem.hi.len() != n {
        return Err(SolveError::Invalid("one bound pair per parameter".into()));
    }
    if problem
        .lo
        .iter()
        .zip(&problem.hi)
        .any(|(a, b)| !a.is_finite() || !b.is_finite() || a >= b)
    {
        return Err(SolveError::Invalid(
            "every min must be below its max".into(),
        ));
    }
    if problem.tolerance_deg.is_nan() || problem.tolerance_deg <= 0.0 || problem.max_points < n + 1
    {
        return Err(SolveError::Invalid(format!(
            "tolerance must be positive and the budget at least {} points",
            n + 1
        )));
    }
    let memo = RefCell::new(Memo {
        f,
        path: Vec::new(),
        budget: problem.max_points,
        stop: None,
    });
    let cost = Cost {
        memo: &memo,
        problem,
        scalar: n == 1,
    };
    let mut outcome = if n == 1 {
        brent(&cost, problem)
    } else {
        nelder_mead(&cost, problem)
    };
    let memo = memo.into_inner();
    match memo.stop {
        Some(Stop::Failed(e)) => return Err(SolveError::Measure(e)),
        Some(Stop::Budget) if outcome.is_none() => outcome = Some(Outcome::Budget),
        _ => {}
    }
    let path = memo.path;
    let mut outcome = outcome.unwrap_or(Outcome::Budget);
    if path.iter().any(|q| q.accepted) {
        outcome = Outcome::Converged;
    }
    let d = |q: &PathPoint| (q.angle.mean_deg - problem.target_deg).abs();
    let nearest = path
        .iter()
        .min_by(|a, b| d(a).total_cmp(&d(b)))
        .expect("at least one point measured")
        .clone();
    let slope = plane_slope(&path);
    let accepted_point = path.iter().find(|q| q.accepted).cloned();
    let line = (n == 1 && accepted_point.is_none())
        .then(|| line_root(&path, problem))
        .flatten();
    let (params, angle, from_line) = match (accepted_point, line) {
        (Some(q), _) => (q.params, q.angle, false),
        (None, Some((p, a))) => (vec![p], a, true),
        (None, None) => (nearest.params.clone(), nearest.angle, false),
    };
    let sigma = slope.iter().map(|s| angle.se_deg / s.abs()).collect();
    Ok(Fit {
        outcome,
        params,
        angle,
        from_line,
        nearest,
        slope,
        sigma,
        path,
    })
}

/// Root p* of the least-squares line a = ā + s (p − p̄) through the measured points, clamped to the range,
/// and the line's value there with its standard error for per-point variances σ_k²:
/// SE² = σ̄² (1/m + (p* − p̄)² / Σ(p_k − p̄)²), σ̄² the mean of σ_k² (`None` under 2 points or no slope).
fn line_root(path: &[PathPoint], problem: &Problem) -> Option<(f64, Estimate)> {
    let m = path.len() as f64;
    if path.len() < 2 {
        return None;
    }
    let pm = path.iter().map(|q| q.params[0]).sum::<f64>() / m;
    let am = path.iter().map(|q| q.angle.mean_deg).sum::<f64>() / m;
    let sxx: f64 = path.iter().map(|q| (q.params[0] - pm).powi(2)).sum();
    let sxy: f64 = path
        .iter()
        .map(|q| (q.params[0] - pm) * (q.angle.mean_deg - am))
        .sum();
    let s = sxy / sxx;
    if !s.is_finite() || s == 0.0 {
        return None;
    }
    let p = (pm + (problem.target_deg - am) / s).clamp(problem.lo[0], problem.hi[0]);
    let var = path.iter().map(|q| q.angle.se_deg.powi(2)).sum::<f64>() / m;
    let se = (var * (1.0 / m + (p - pm).powi(2) / sxx)).sqrt();
    Some((
        p,
        Estimate {
            mean_deg: am + s * (p - pm),
            se_deg: se,
        },
    ))
}

/// One parameter: both ends, the reach check, then Brent. `None` if measuring stopped.
fn brent(cost: &Cost, problem: &Problem) -> Option<Outcome> {
    let ends = [0.0, 1.0].map(|u| cost.cost(&vec![u]));
    let [Ok(f0), Ok(f1)] = ends else {
        return None;
    };
    if f0 == 0.0 || f1 == 0.0 {
        return Some(Outcome::Converged);
    }
    if f0 * f1 > 0.0 {
        // Both ends on one side of the target by more than the tolerance allows: out of reach.
        let memo = cost.memo.borrow();
        let tol = problem.tolerance_deg;
        let beyond = memo
            .path
            .iter()
            .all(|q| (q.angle.mean_deg - problem.target_deg).abs() > tol);
        return Some(if beyond {
            Outcome::OutOfReach
        } else {
            Outcome::ResolutionLimit
        });
    }
    let resolution = {
        let memo = cost.memo.borrow();
        let (a, b) = (&memo.path[0].angle, &memo.path[1].angle);
        let s = (b.mean_deg - a.mean_deg).abs(); // per unit of u
        (a.se_deg.max(b.se_deg) / s).clamp(1e-6, 0.5)
    };
    let solver = BrentRoot::new(0.0, 1.0, resolution);
    let run = Executor::new(Scalar(cost), solver)
        .configure(|s| s.max_iters(problem.max_points as u64))
        .run();
    match run {
        Ok(r) => Some(match r.state.get_termination_reason() {
            Some(TerminationReason::SolverConverged) if r.state.get_cost() == 0.0 => {
                Outcome::Converged
            }
            Some(TerminationReason::SolverConverged) => Outcome::ResolutionLimit,
            _ => Outcome::Budget,
        }),
        Err(_) => None,
    }
}

/// Several parameters: the centre first (its standard error sets the simplex tolerance), then
/// Nelder–Mead from the centre and steps of 0.3 along each axis of the unit cube.
fn nelder_mead(cost: &Cost, problem: &Problem) -> Option<Outcome> {
    let n = problem.lo.len();
    let centre = vec![0.5; n];
    let c0 = cost.cost(&centre).ok()?;
    if c0 == 0.0 && cost.memo.borrow().path[0].accepted {
        return Some(Outcome::Converged);
    }
    let se = cost.memo.borrow().path[0].angle.se_deg.max(1e-9);
    let sd_tolerance = (0.5 * se / problem.tolerance_deg).powi(2);
    let mut simplex = vec![centre.clone()];
    for i in 0..n {
        let mut v = centre.clone();
        v[i] += 0.3;
        simplex.push(v);
    }
    let solver = NelderMead::new(simplex)
        .with_sd_tolerance(sd_tolerance)
        .ok()?;
    let run = Executor::new(
        Cost {
            memo: cost.memo,
            problem,
            scalar: false,
        },
        solver,
    )
    .configure(|s| s.target_cost(0.0).max_iters(problem.max_points as u64))
    .run();
    match run {
        Ok(r) => Some(match r.state.get_termination_reason() {
            Some(TerminationReason::TargetCostReached) => Outcome::Converged,
            Some(TerminationReason::SolverConverged) => Outcome::ResolutionLimit,
            _ => Outcome::Budget,
        }),
        Err(_) => None,
    }
}

/// Gradient of the least-squares plane a ≈ c + g · p through the measured points (normal equations,
/// centred; NaN if fewer than n + 1 points or singular).
fn plane_slope(path: &[PathPoint]) -> Vec<f64> {
    let n = path.first().map_or(0, |q| q.params.len());
    if path.len() < n + 1 {
        return vec![f64::NAN; n];
    }
    let m = path.len() as f64;
    let pm: Vec<f64> = (0..n)
        .map(|i| path.iter().map(|q| q.params[i]).sum::<f64>() / m)
        .collect();
    let am = path.iter().map(|q| q.angle.mean_deg).sum::<f64>() / m;
    let mut a = nalgebra::DMatrix::<f64>::zeros(n, n);
    let mut b = nalgebra::DVector::<f64>::zeros(n);
    for q in path {
        for i in 0..n {
            let di = q.params[i] - pm[i];
            b[i] += di * (q.angle.mean_deg - am);
            for j in 0..n {
                a[(i, j)] += di * (q.params[j] - pm[j]);
            }
        }
    }
    match a.lu().solve(&b) {
        Some(g) => g.iter().copied().collect(),
        None => vec![f64::NAN; n],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// A synthetic angle a(μr) = 18° + 40° μr (root of 28.5° at μr = 0.2625) measured as the mean of
    /// `seeds` draws with Gaussian-like noise of standard deviation `sd` (sum of 12 uniforms).
    fn noisy(sd: f64, seeds: usize, rng: &mut ChaCha8Rng, p: &[f64]) -> Estimate {
        let draws: Vec<f64> = (0..seeds)
            .map(|_| {
                let z: f64 = (0..12).map(|_| rng.random_range(0.0..1.0)).sum::<f64>() - 6.0;
                18.0 + 40.0 * p[0] + sd * z
            })
            .collect();
        let m = draws.iter().sum::<f64>() / seeds as f64;
        let s = (draws.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (seeds as f64 - 1.0)).sqrt();
        Estimate {
            mean_deg: m,
            se_deg: s / (seeds as f64).sqrt(),
        }
    }

    fn problem(lo: f64, hi: f64) -> Problem {
        Problem {
            lo: vec![lo],
            hi: vec![hi],
            target_deg: 28.5,
            tolerance_deg: 1.0,
            max_points: 12,
        }
    }

    #[test]
    fn brent_finds_the_known_root_of_a_noisy_angle_within_its_uncertainty() {
        let root = (28.5 - 18.0) / 40.0;
        let mut converged = 0;
        for seed in 0..20 {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let fit = solve(&problem(0.0, 0.8), &mut |p| Ok(noisy(1.0, 4, &mut rng, p))).unwrap();
            match fit.outcome {
                Outcome::Converged => {
                    converged += 1;
                    assert!(
                        (fit.angle.mean_deg - 28.5).abs() <= 1.0 - fit.angle.se_deg,
                        "seed {seed}: stopping rule violated by {:?}",
                        fit.angle
                    );
                }
                // A point near the root whose standard error overlaps the band's edge.
                Outcome::ResolutionLimit => {}
                o => panic!("seed {seed}: {o:?} in {fit:?}"),
            }
            // Within the band τ/slope plus three σ_p of the true root.
            let err = (fit.params[0] - root).abs();
            assert!(
                err <= 1.0 / 40.0 + 3.0 * fit.sigma[0],
                "seed {seed}: μr = {} vs {root}, σ = {}",
                fit.params[0],
                fit.sigma[0]
            );
            assert!(fit.path.len() <= 12 && fit.path.len() >= 2);
            // σ_p = σ_a / slope: the least-squares slope is near the true 40°.
            assert!((fit.slope[0] - 40.0).abs() < 8.0, "slope {}", fit.slope[0]);
        }
        // σ_a ≈ 0.5° against τ = 1°: most searches find a point inside the band by more than σ_a.
        assert!(converged >= 14, "{converged} of 20 converged");
    }

    #[test]
    fn a_target_beyond_the_range_is_out_of_reach_not_a_failed_fit() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        // a(0.5 … 0.9) = 38 … 54°: 28.5° is below the reach.
        let fit = solve(&problem(0.5, 0.9), &mut |p| Ok(noisy(0.5, 4, &mut rng, p))).unwrap();
        assert_eq!(fit.outcome, Outcome::OutOfReach);
        assert_eq!(fit.path.len(), 2, "only the ends are measured");
    }

    #[test]
    fn noise_larger_than_the_tolerance_stops_at_the_resolution_or_budget() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        // Standard error 4°/√2 ≈ 2.8° > τ = 1°: no point can be accepted.
        let fit = solve(&problem(0.0, 0.8), &mut |p| Ok(noisy(4.0, 2, &mut rng, p))).unwrap();
        assert!(
            matches!(fit.outcome, Outcome::ResolutionLimit | Outcome::Budget)
                || fit.angle.se_deg < 1.0,
            "{fit:?}"
        );
        assert!(fit.path.len() <= 12);
        if fit.outcome != Outcome::Converged {
            // No point accepted: the root of the line through the path, near the true 0.2625.
            assert!(fit.from_line, "{fit:?}");
            assert!((fit.params[0] - 0.2625).abs() < 0.1, "{fit:?}");
            assert!(
                (fit.angle.mean_deg - 28.5).abs() < 1e-9,
                "the line's value at its root"
            );
            assert!(
                fit.angle.se_deg > 0.0 && fit.angle.se_deg < 2.9,
                "{:?}",
                fit.angle
            );
        }
    }

    #[test]
    fn the_budget_is_a_count_of_distinct_points() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let mut calls = 0;
        // Standard error ≈ 0.006° > τ: no point can be accepted.
        let p = Problem {
            max_points: 3,
            tolerance_deg: 0.001,
            ..problem(0.0, 0.8)
        };
        let fit = solve(&p, &mut |q| {
            calls += 1;
            Ok(noisy(0.01, 3, &mut rng, q))
        })
        .unwrap();
        assert_eq!(calls, 3);
        assert_eq!(fit.path.len(), 3);
        assert_eq!(fit.outcome, Outcome::Budget);
    }

    #[test]
    fn nelder_mead_reaches_the_band_of_a_two_parameter_angle() {
        // a(μr, μ) = 10° + 40° μr + 20° μ: a line of roots; any point in the band is a fit.
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let p = Problem {
            lo: vec![0.0, 0.2],
            hi: vec![0.8, 0.8],
            target_deg: 28.5,
            tolerance_deg: 1.0,
            max_points: 30,
        };
        let fit = solve(&p, &mut |q| {
            let e = noisy(0.5, 4, &mut rng, &q[..1]);
            Ok(Estimate {
                mean_deg: e.mean_deg - 8.0 + 20.0 * q[1],
                ..e
            })
        })
        .unwrap();
        assert_eq!(fit.outcome, Outcome::Converged, "{fit:?}");
        assert!((fit.angle.mean_deg - 28.5).abs() <= 1.0);
        assert!(
            (fit.slope[0] - 40.0).abs() < 15.0 && (fit.slope[1] - 20.0).abs() < 15.0,
            "{:?}",
            fit.slope
        );
    }

    #[test]
    fn bad_problems_are_refused() {
        let mut f = |_: &[f64]| {
            Ok(Estimate {
                mean_deg: 0.0,
                se_deg: 0.0,
            })
        };
        assert!(solve(&problem(0.5, 0.5), &mut f).is_err());
        let p = Problem {
            max_points: 1,
            ..problem(0.0, 1.0)
        };
        assert!(solve(&p, &mut f).is_err());
    }
}
