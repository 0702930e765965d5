//! Small convex programs solved with clarabel 0.11: `min ½ xᵀP x + qᵀx` with `P` diagonal,
//! subject to linear rows `a·x ≤ b` (NonnegativeConeT) and optionally one 2-norm ball
//! `‖x − c‖₂ ≤ r` (SecondOrderConeT). Clarabel's standard form is `A x + s = b, s ∈ K`; P is
//! passed upper triangular in CSC form (here diagonal, so it already is).

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
    SupportedConeT::NonnegativeConeT, SupportedConeT::SecondOrderConeT,
};

/// A QP/SOCP with diagonal Hessian.
#[derive(Clone, Debug)]
pub(crate) struct ConvexProgram {
    /// Diagonal of P (must be ≥ 0).
    pub p_diag: Vec<f64>,
    /// Linear term q.
    pub q: Vec<f64>,
    /// Rows (a, b) meaning a·x ≤ b.
    pub rows: Vec<(Vec<f64>, f64)>,
    /// Optional ball (centre, radius): ‖x − centre‖₂ ≤ radius.
    pub ball: Option<(Vec<f64>, f64)>,
    /// Convex quadratic rows (a, h, κ) meaning h + a·x + ½κ‖x‖² ≤ 0 (κ > 0).
    pub quad_rows: Vec<(Vec<f64>, f64, f64)>,
}

/// Column-compressed matrix from dense rows, dropping exact zeros.
fn csc_from_rows(rows: &[Vec<f64>], n: usize) -> CscMatrix<f64> {
    let (mut ii, mut jj, mut vv) = (Vec::new(), Vec::new(), Vec::new());
    for (i, row) in rows.iter().enumerate() {
        for (j, &a) in row.iter().enumerate() {
            if a != 0.0 {
                ii.push(i);
                jj.push(j);
                vv.push(a);
            }
        }
    }
    CscMatrix::new_from_triplets(rows.len(), n, ii, jj, vv)
}

impl ConvexProgram {
    /// Solves; returns the minimizer or the clarabel status (as text) when not solved.
    pub fn solve(&self) -> Result<Vec<f64>, String> {
        let n = self.q.len();
        let diag: Vec<Vec<f64>> = (0..n)
            .map(|i| {
                let mut r = vec![0.0; n];
                r[i] = self.p_diag[i];
                r
            })
            .collect();
        let p = csc_from_rows(&diag, n);
        let mut a_rows: Vec<Vec<f64>> = Vec::new();
        let mut b: Vec<f64> = Vec::new();
        let mut cones: Vec<SupportedConeT<f64>> = Vec::new();
        for (a, rhs) in &self.rows {
            a_rows.push(a.clone());
            b.push(*rhs);
        }
        if !self.rows.is_empty() {
            cones.push(NonnegativeConeT(self.rows.len()));
        }
        if let Some((c, r)) = &self.ball {
            // Rows A = [0; I], b = (r, c) give s = b − A x = (r, c − x) ∈ SOC ⇔ ‖c − x‖₂ ≤ r.
            a_rows.push(vec![0.0; n]);
            b.push(*r);
            for i in 0..n {
                let mut row = vec![0.0; n];
                row[i] = 1.0;
                a_rows.push(row);
                b.push(c[i]);
            }
            cones.push(SecondOrderConeT(n + 1));
        }
        for (a, h, kappa) in &self.quad_rows {
            // With β = −h − a·x, ½κ‖x‖² ≤ β ⇔ ‖(β − 1, √(2κ)·x)‖₂ ≤ β + 1 (expand the squares),
            // so s = (1 − h − a·x, −1 − h − a·x, √(2κ)·x) ∈ SOC(n + 2), s = b − A x.
            a_rows.push(a.clone());
            b.push(1.0 - h);
            a_rows.push(a.clone());
            b.push(-1.0 - h);
            let k = (2.0 * kappa).sqrt();
            for i in 0..n {
                let mut row = vec![0.0; n];
                row[i] = -k;
                a_rows.push(row);
                b.push(0.0);
            }
            cones.push(SecondOrderConeT(n + 2));
        }
        let a = csc_from_rows(&a_rows, n);
        let settings = DefaultSettings::<f64> {
            verbose: false,
            ..DefaultSettings::default()
        };
        let mut solver = DefaultSolver::new(&p, &self.q, &a, &b, &cones, settings)
            .map_err(|e| format!("setup failed: {e:?}"))?;
        solver.solve();
        match solver.solution.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => {
                let x = solver.solution.x.clone();
                if x.iter().all(|v| v.is_finite()) {
                    Ok(x)
                } else {
                    Err("non-finite solution".into())
                }
            }
            s => Err(format!("{s:?}")),
        }
    }
}

/// Euclidean projection of `u` onto `{0 ≤ v ≤ 1, A v ≤ b}`: `min ½‖v‖² − uᵀv`.
pub(crate) fn project(u: &[f64], a: &[Vec<f64>], b: &[f64]) -> Result<Vec<f64>, String> {
    let n = u.len();
    let mut rows: Vec<(Vec<f64>, f64)> = a.iter().cloned().zip(b.iter().copied()).collect();
    for i in 0..n {
        let mut up = vec![0.0; n];
        up[i] = 1.0;
        rows.push((up, 1.0));
        let mut lo = vec![0.0; n];
        lo[i] = -1.0;
        rows.push((lo, 0.0));
    }
    ConvexProgram {
        p_diag: vec![1.0; n],
        q: u.iter().map(|x| -x).collect(),
        rows,
        ball: None,
        quad_rows: vec![],
    }
    .solve()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn socp_ball_maximizes_linear_function_on_circle() {
        // max x + y on ‖(x, y)‖ ≤ 1 → (1/√2, 1/√2). Tiny proximal keeps P definite; its effect on
        // the optimum is O(1e-8), far below the 1e-6 tolerance (clarabel tol 1e-8).
        let prog = ConvexProgram {
            p_diag: vec![1e-8; 2],
            q: vec![-1.0, -1.0],
            rows: vec![],
            ball: Some((vec![0.0, 0.0], 1.0)),
            quad_rows: vec![],
        };
        let x = prog.solve().unwrap();
        let h = std::f64::consts::FRAC_1_SQRT_2;
        assert!((x[0] - h).abs() < 1e-6 && (x[1] - h).abs() < 1e-6, "{x:?}");
    }

    #[test]
    fn quadratic_row_is_a_disc() {
        // max x₀ s.t. −1 + 0·x + ½·2‖x‖² ≤ 0, i.e. ‖x‖ ≤ 1, shifted: h = −1, a = (0.5, 0) →
        // x₀²+x₁² + 0.5x₀ ≤ 1: at x₁ = 0, x₀ = (−0.5 + √(0.25 + 4))/2 = 0.78078.
        let prog = ConvexProgram {
            p_diag: vec![1e-9; 2],
            q: vec![-1.0, 0.0],
            rows: vec![],
            ball: None,
            quad_rows: vec![(vec![0.5, 0.0], -1.0, 2.0)],
        };
        let x = prog.solve().unwrap();
        let expect = (-0.5 + (0.25f64 + 4.0).sqrt()) / 2.0;
        // clarabel tolerance 1e-8; the x₁ error is second order (flat boundary), 1e-4.
        assert!((x[0] - expect).abs() < 1e-6 && x[1].abs() < 1e-4, "{x:?}");
    }

    #[test]
    fn infeasible_program_reports_status() {
        // x ≤ −1 and −x ≤ −1 (x ≥ 1): empty.
        let prog = ConvexProgram {
            p_diag: vec![1.0],
            q: vec![0.0],
            rows: vec![(vec![1.0], -1.0), (vec![-1.0], -1.0)],
            ball: None,
            quad_rows: vec![],
        };
        let e = prog.solve().unwrap_err();
        assert!(e.contains("Infeasible"), "{e}");
    }
}
