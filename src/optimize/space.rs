//! Design space: named variables with physical bounds, fixed values, the affine map to the unit
//! cube that the optimizers work in, and linear feasibility constraints `A x ≤ b` in physical units.
//!
//! Free variable `j` maps as `x_j = lo_j + (hi_j − lo_j) u_j`, `u_j ∈ [0, 1]`; fixed variables
//! are held at their value and take no part in the scaled vector. A physical row `a·x ≤ b`
//! becomes, in scaled coordinates, `Σ_free a_j (hi_j − lo_j) u_j ≤ b − Σ_free a_j lo_j − Σ_fixed a_j x_j`,
//! then divided by the 2-norm of its left-hand side so that a violation is measured in units
//! of "fraction of the variable ranges".

use serde::{Deserialize, Serialize};
use thiserror::Error;

use super::qp;

/// Scaled-space tolerance on a linear constraint (fraction of the variable range). Projections are
/// solved by clarabel to ~1e-9; 1e-7 leaves two orders of margin and is far below any design
/// resolution (1e-7 of a 60° range is 6e-6°).
pub const LINEAR_TOL: f64 = 1e-7;

/// One design variable.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Variable {
    /// Name, e.g. `theta0_deg`; unique within a space.
    pub name: String,
    /// Lower bound (physical units of the variable).
    pub lower: f64,
    /// Upper bound (physical units of the variable).
    pub upper: f64,
    /// Fixed value: the variable is held here and is not searched.
    pub fixed: Option<f64>,
}

impl Variable {
    /// A free variable searched over `[lower, upper]`.
    pub fn free(name: &str, lower: f64, upper: f64) -> Self {
        Self {
            name: name.to_string(),
            lower,
            upper,
            fixed: None,
        }
    }
    /// A variable held at `value` (still bounded by `[lower, upper]`).
    pub fn fixed(name: &str, lower: f64, upper: f64, value: f64) -> Self {
        Self {
            name: name.to_string(),
            lower,
            upper,
            fixed: Some(value),
        }
    }
}

/// A linear feasibility constraint `Σ coeffs[k].1 · x[coeffs[k].0] ≤ rhs` in physical units.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LinearConstraint {
    /// Name used in reports, e.g. `theta0_plus_dtheta_max`.
    pub name: String,
    /// (variable name, coefficient) pairs; variables not listed have coefficient 0.
    pub coeffs: Vec<(String, f64)>,
    /// Right-hand side.
    pub rhs: f64,
}

/// What is wrong with a design space or a vector given to it.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SpaceError {
    #[error("design space has no variables")]
    Empty,
    #[error("variable #{index} has an empty name")]
    EmptyName { index: usize },
    #[error("variable name `{name}` appears twice")]
    DuplicateName { name: String },
    #[error("variable `{name}`: bounds [{lower}, {upper}] must be finite with lower < upper")]
    BadBounds {
        name: String,
        lower: f64,
        upper: f64,
    },
    #[error("variable `{name}`: fixed value {value} is outside its bounds [{lower}, {upper}]")]
    FixedOutOfBounds {
        name: String,
        value: f64,
        lower: f64,
        upper: f64,
    },
    #[error("every variable is fixed: nothing to search")]
    NothingFree,
    #[error("linear constraint `{constraint}` names unknown variable `{variable}`")]
    UnknownVariable {
        constraint: String,
        variable: String,
    },
    #[error("linear constraint `{constraint}`: coefficients and rhs must be finite")]
    NonFiniteConstraint { constraint: String },
    #[error("linear constraint `{constraint}` has all free coefficients zero and is violated by the fixed values (slack {slack})")]
    ConstantViolated { constraint: String, slack: f64 },
    #[error("the linear constraints and bounds admit no design (clarabel status: {status})")]
    EmptyFeasibleSet { status: String },
    #[error("vector has {got} components, expected {expected}")]
    Dimension { got: usize, expected: usize },
    #[error("component {index} (`{name}`) is {value}: must be finite")]
    NonFinite {
        index: usize,
        name: String,
        value: f64,
    },
}

/// A validated design space.
#[derive(Clone, Debug, PartialEq)]
pub struct DesignSpace {
    vars: Vec<Variable>,
    free: Vec<usize>,
    linear: Vec<LinearConstraint>,
    /// Scaled rows (over free variables), unit 2-norm.
    a_scaled: Vec<Vec<f64>>,
    b_scaled: Vec<f64>,
}

impl DesignSpace {
    /// Validates variables and constraints; fails if the feasible set is empty.
    pub fn new(vars: Vec<Variable>, linear: Vec<LinearConstraint>) -> Result<Self, SpaceError> {
        if vars.is_empty() {
            return Err(SpaceError::Empty);
        }
        for (i, v) in vars.iter().enumerate() {
            if v.name.trim().is_empty() {
                return Err(SpaceError::EmptyName { index: i });
            }
            if vars[..i].iter().any(|w| w.name == v.name) {
                return Err(SpaceError::DuplicateName {
                    name: v.name.clone(),
                });
            }
            if !(v.lower.is_finite() && v.upper.is_finite() && v.lower < v.upper) {
                return Err(SpaceError::BadBounds {
                    name: v.name.clone(),
                    lower: v.lower,
                    upper: v.upper,
                });
            }
            if let Some(f) = v.fixed {
                if !(f.is_finite() && f >= v.lower && f <= v.upper) {
                    return Err(SpaceError::FixedOutOfBounds {
                        name: v.name.clone(),
                        value: f,
                        lower: v.lower,
                        upper: v.upper,
                    });
                }
            }
        }
        let free: Vec<usize> = (0..vars.len())
            .filter(|&i| vars[i].fixed.is_none())
            .collect();
        if free.is_empty() {
            return Err(SpaceError::NothingFree);
        }
        let mut a_scaled = Vec::new();
        let mut b_scaled = Vec::new();
        let mut kept = Vec::new();
        for c in &linear {
            if !c.rhs.is_finite() || c.coeffs.iter().any(|(_, a)| !a.is_finite()) {
                return Err(SpaceError::NonFiniteConstraint {
                    constraint: c.name.clone(),
                });
            }
            let mut dense = vec![0.0; vars.len()];
            for (name, a) in &c.coeffs {
                let j = vars.iter().position(|v| &v.name == name).ok_or_else(|| {
                    SpaceError::UnknownVariable {
                        constraint: c.name.clone(),
                        variable: name.clone(),
                    }
                })?;
                dense[j] += a;
            }
            let mut rhs = c.rhs;
            let mut row = Vec::with_capacity(free.len());
            for (j, v) in vars.iter().enumerate() {
                match v.fixed {
                    Some(f) => rhs -= dense[j] * f,
                    None => {
                        rhs -= dense[j] * v.lower;
                        row.push(dense[j] * (v.upper - v.lower));
                    }
                }
            }
            let norm = row.iter().map(|a| a * a).sum::<f64>().sqrt();
            if norm == 0.0 {
                if rhs < 0.0 {
                    return Err(SpaceError::ConstantViolated {
                        constraint: c.name.clone(),
                        slack: rhs,
                    });
                }
                kept.push(c.clone());
                continue; // always satisfied
            }
            a_scaled.push(row.iter().map(|a| a / norm).collect());
            b_scaled.push(rhs / norm);
            kept.push(c.clone());
        }
        let space = Self {
            vars,
            free,
            linear: kept,
            a_scaled,
            b_scaled,
        };
        if !space.a_scaled.is_empty() {
            // Non-empty feasible set: project the cube centre.
            let centre = vec![0.5; space.dim()];
            space.project(&centre)?;
        }
        Ok(space)
    }

    /// All variables, in physical-vector order.
    pub fn variables(&self) -> &[Variable] {
        &self.vars
    }
    /// Names of all variables, in physical-vector order.
    pub fn names(&self) -> Vec<String> {
        self.vars.iter().map(|v| v.name.clone()).collect()
    }
    /// Index of a variable by name.
    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.vars.iter().position(|v| v.name == name)
    }
    /// Number of free (searched) variables: the dimension of the scaled vector.
    pub fn dim(&self) -> usize {
        self.free.len()
    }
    /// Number of variables in a physical vector (free and fixed).
    pub fn n_physical(&self) -> usize {
        self.vars.len()
    }
    /// The linear constraints as given.
    pub fn linear_constraints(&self) -> &[LinearConstraint] {
        &self.linear
    }
    /// Scaled rows `Â u ≤ b̂` (unit-norm rows over the free variables).
    pub fn scaled_linear(&self) -> (&[Vec<f64>], &[f64]) {
        (&self.a_scaled, &self.b_scaled)
    }

    fn check(
        &self,
        v: &[f64],
        expected: usize,
        names: impl Fn(usize) -> usize,
    ) -> Result<(), SpaceError> {
        if v.len() != expected {
            return Err(SpaceError::Dimension {
                got: v.len(),
                expected,
            });
        }
        for (i, &x) in v.iter().enumerate() {
            if !x.is_finite() {
                return Err(SpaceError::NonFinite {
                    index: i,
                    name: self.vars[names(i)].name.clone(),
                    value: x,
                });
            }
        }
        Ok(())
    }

    /// Scaled vector (free variables) → physical vector (all variables). No clamping.
    pub fn to_physical(&self, u: &[f64]) -> Result<Vec<f64>, SpaceError> {
        self.check(u, self.dim(), |i| self.free[i])?;
        let mut x: Vec<f64> = self
            .vars
            .iter()
            .map(|v| v.fixed.unwrap_or(v.lower))
            .collect();
        for (k, &j) in self.free.iter().enumerate() {
            let v = &self.vars[j];
            x[j] = v.lower + (v.upper - v.lower) * u[k];
        }
        Ok(x)
    }

    /// Physical vector → scaled vector of its free components. No clamping.
    pub fn to_scaled(&self, x: &[f64]) -> Result<Vec<f64>, SpaceError> {
        self.check(x, self.n_physical(), |i| i)?;
        Ok(self
            .free
            .iter()
            .map(|&j| {
                let v = &self.vars[j];
                (x[j] - v.lower) / (v.upper - v.lower)
            })
            .collect())
    }

    /// Largest scaled violation of the box and the linear rows (0 when feasible).
    pub fn violation(&self, u: &[f64]) -> f64 {
        let mut worst: f64 = 0.0;
        for &ui in u {
            worst = worst.max(-ui).max(ui - 1.0);
        }
        for (row, b) in self.a_scaled.iter().zip(&self.b_scaled) {
            let lhs: f64 = row.iter().zip(u).map(|(a, x)| a * x).sum();
            worst = worst.max(lhs - b);
        }
        worst
    }

    /// Whether `u` satisfies the box and the linear constraints within [`LINEAR_TOL`].
    pub fn is_feasible(&self, u: &[f64]) -> bool {
        self.violation(u) <= LINEAR_TOL
    }

    /// Euclidean projection of `u` onto `{0 ≤ u ≤ 1, Â u ≤ b̂}`: clamping when there are no linear
    /// rows, otherwise the QP `min ½‖v − u‖²` solved by clarabel.
    pub fn project(&self, u: &[f64]) -> Result<Vec<f64>, SpaceError> {
        self.check(u, self.dim(), |i| self.free[i])?;
        let clamped: Vec<f64> = u.iter().map(|x| x.clamp(0.0, 1.0)).collect();
        // The clamp is the projection onto the box; if it already satisfies the rows it is also the
        // projection onto the (smaller) feasible set.
        if self.a_scaled.is_empty() || self.is_feasible(&clamped) {
            return Ok(clamped);
        }
        let v = qp::project(u, &self.a_scaled, &self.b_scaled)
            .map_err(|status| SpaceError::EmptyFeasibleSet { status })?;
        // Clamp away round-off at the box faces; linear rows hold to solver accuracy.
        Ok(v.into_iter().map(|x| x.clamp(0.0, 1.0)).collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plough_space() -> DesignSpace {
        DesignSpace::new(
            vec![
                Variable::free("theta0_deg", 20.0, 60.0),
                Variable::free("dtheta_deg", 0.0, 60.0),
                Variable::fixed("q_mm", 0.0, 100.0, 40.0),
            ],
            vec![LinearConstraint {
                name: "theta_max".into(),
                coeffs: vec![("theta0_deg".into(), 1.0), ("dtheta_deg".into(), 1.0)],
                rhs: 89.0,
            }],
        )
        .unwrap()
    }

    #[test]
    fn scaling_round_trips_and_skips_fixed() {
        let s = plough_space();
        assert_eq!(s.dim(), 2);
        let x = s.to_physical(&[0.25, 0.5]).unwrap();
        // Exact affine map: 20 + 40·0.25 = 30, 0 + 60·0.5 = 30, fixed 40.
        assert_eq!(x, vec![30.0, 30.0, 40.0]);
        let u = s.to_scaled(&x).unwrap();
        assert_eq!(u, vec![0.25, 0.5]);
    }

    #[test]
    fn linear_constraint_in_scaled_units() {
        let s = plough_space();
        // θ0 + Δθ = 60 + 29 = 89 on the boundary: u = (1, 29/60).
        let on = [1.0, 29.0 / 60.0];
        assert!(s.violation(&on).abs() < 1e-12);
        let x = s.to_physical(&[1.0, 0.6]).unwrap();
        assert!(x[0] + x[1] > 89.0);
        assert!(!s.is_feasible(&[1.0, 0.6]));
        assert!(s.is_feasible(&[0.5, 0.5]));
    }

    #[test]
    fn projection_lands_on_nearest_feasible_point() {
        let s = plough_space();
        // Row in scaled units: 40 u0 + 60 u1 ≤ 69. Project u = (1, 1): the nearest point of the
        // half-plane (inside the box) is u − t·(40, 60) with t = (100 − 69)/(40² + 60²).
        let p = s.project(&[1.0, 1.0]).unwrap();
        let t = 31.0 / 5200.0;
        let expect = [1.0 - 40.0 * t, 1.0 - 60.0 * t];
        // clarabel's default tolerances are 1e-8 relative; 1e-6 is a safe bound on the vertex.
        assert!(
            (p[0] - expect[0]).abs() < 1e-6 && (p[1] - expect[1]).abs() < 1e-6,
            "{p:?}"
        );
        assert!(s.is_feasible(&p));
        // Outside the box only: plain clamping.
        assert_eq!(s.project(&[-0.5, 0.2]).unwrap(), vec![0.0, 0.2]);
    }

    #[test]
    fn bad_spaces_are_reported() {
        assert!(matches!(
            DesignSpace::new(vec![Variable::free("a", 1.0, 1.0)], vec![]),
            Err(SpaceError::BadBounds { .. })
        ));
        assert!(matches!(
            DesignSpace::new(vec![Variable::fixed("a", 0.0, 1.0, 2.0)], vec![]),
            Err(SpaceError::FixedOutOfBounds { .. })
        ));
        assert!(matches!(
            DesignSpace::new(
                vec![Variable::free("a", 0.0, 1.0), Variable::free("a", 0.0, 1.0)],
                vec![]
            ),
            Err(SpaceError::DuplicateName { .. })
        ));
        assert!(matches!(
            DesignSpace::new(vec![Variable::fixed("a", 0.0, 1.0, 0.5)], vec![]),
            Err(SpaceError::NothingFree)
        ));
        let c = LinearConstraint {
            name: "c".into(),
            coeffs: vec![("b".into(), 1.0)],
            rhs: 0.0,
        };
        assert!(matches!(
            DesignSpace::new(vec![Variable::free("a", 0.0, 1.0)], vec![c]),
            Err(SpaceError::UnknownVariable { .. })
        ));
        // a ≥ 2 with a ∈ [0, 1]: empty.
        let c = LinearConstraint {
            name: "c".into(),
            coeffs: vec![("a".into(), -1.0)],
            rhs: -2.0,
        };
        let e = DesignSpace::new(vec![Variable::free("a", 0.0, 1.0)], vec![c]).unwrap_err();
        assert!(matches!(e, SpaceError::EmptyFeasibleSet { .. }), "{e:?}");
        let s = plough_space();
        assert!(matches!(
            s.to_physical(&[0.1]),
            Err(SpaceError::Dimension {
                got: 1,
                expected: 2
            })
        ));
        assert!(matches!(
            s.to_physical(&[0.1, f64::NAN]),
            Err(SpaceError::NonFinite { index: 1, .. })
        ));
    }
}
