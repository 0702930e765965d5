//! The expensive evaluation behind the search, as a trait, its per-design outcome, and the
//! penalty objective the Nelder–Mead phase minimizes.
//!
//! Penalty objective (exterior quadratic penalty, Nocedal & Wright 2006 §17.1, with each
//! constraint normalized by its limit so that weights are dimensionless):
//!
//! `cost(x) = −f(x) + Σᵢ wᵢ · max(0, gᵢ(x)/Lᵢ − 1)²`
//!
//! where `f` is the objective to maximize (e.g. the inversion index), `gᵢ ≤ Lᵢ` the constraints
//! (draft ≤ D_max, wear ≤ W_max, stress ≤ S_max, limits `Lᵢ > 0`) and `wᵢ` the study's weights.
//! A failed evaluation costs the study's finite `failure_cost` (argmin's Nelder–Mead unwraps the
//! cost, so it must never be an error or NaN).

use std::collections::BTreeMap;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// One constraint value `value ≤ limit` reported by an evaluation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ConstraintValue {
    /// Name, e.g. `draft_N`.
    pub name: String,
    /// Evaluated value (SI units of the quantity).
    pub value: f64,
    /// Upper limit, > 0 (same units).
    pub limit: f64,
}

impl ConstraintValue {
    /// Normalized constraint `value/limit − 1` (≤ 0 when satisfied).
    pub fn normalized(&self) -> f64 {
        self.value / self.limit - 1.0
    }
}

/// Result of evaluating one design.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "status", rename_all = "snake_case")]
pub enum Outcome {
    /// The simulation ran: objective (to maximize) and constraint values.
    Evaluated {
        objective: f64,
        constraints: Vec<ConstraintValue>,
        /// Standard error of the objective within this evaluation (measurement), if known.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        objective_se: Option<f64>,
    },
    /// The design was evaluated but the evaluation failed (e.g. unstable simulation): penalized.
    Failed { reason: String },
}

impl Outcome {
    /// Objective if evaluated.
    pub fn objective(&self) -> Option<f64> {
        match self {
            Outcome::Evaluated { objective, .. } => Some(*objective),
            Outcome::Failed { .. } => None,
        }
    }

    /// Standard error of the objective within its evaluation (0 when unknown or failed).
    pub fn objective_se(&self) -> f64 {
        match self {
            Outcome::Evaluated { objective_se, .. } => objective_se.unwrap_or(0.0),
            Outcome::Failed { .. } => 0.0,
        }
    }

    /// Mean of several beds' outcomes of one design: objective, its standard error
    /// (√Σse²/n) and each constraint value averaged; `Failed` if any bed failed.
    pub fn mean_over(beds: &[&Outcome]) -> Outcome {
        let Some(first) = beds.first() else {
            return Outcome::Failed {
                reason: "no bed evaluated".into(),
            };
        };
        if beds.len() == 1 {
            return (*first).clone();
        }
        if let Some(f) = beds.iter().find(|o| matches!(o, Outcome::Failed { .. })) {
            return (*f).clone();
        }
        let n = beds.len() as f64;
        let objective = beds.iter().filter_map(|o| o.objective()).sum::<f64>() / n;
        let se = beds
            .iter()
            .map(|o| o.objective_se().powi(2))
            .sum::<f64>()
            .sqrt()
            / n;
        let mut constraints = first.constraints().to_vec();
        for c in constraints.iter_mut() {
            c.value = beds
                .iter()
                .filter_map(|o| o.constraint(&c.name).map(|k| k.value))
                .sum::<f64>()
                / n;
        }
        Outcome::Evaluated {
            objective,
            constraints,
            objective_se: beds
                .iter()
                .any(|o| {
                    matches!(
                        o,
                        Outcome::Evaluated {
                            objective_se: Some(_),
                            ..
                        }
                    )
                })
                .then_some(se),
        }
    }

    /// Constraint values if evaluated (empty otherwise).
    pub fn constraints(&self) -> &[ConstraintValue] {
        match self {
            Outcome::Evaluated { constraints, .. } => constraints,
            Outcome::Failed { .. } => &[],
        }
    }

    /// Value of the named constraint, if evaluated and reported.
    pub fn constraint(&self, name: &str) -> Option<&ConstraintValue> {
        self.constraints().iter().find(|c| c.name == name)
    }

    /// Evaluated and every constraint within its limit.
    pub fn is_feasible(&self) -> bool {
        matches!(self, Outcome::Evaluated { .. })
            && self.constraints().iter().all(|c| c.value <= c.limit)
    }

    /// Copy with limits replaced for the constraints named in `overrides` (ε-constraint sweeps).
    pub fn with_limits(&self, overrides: &BTreeMap<String, f64>) -> Outcome {
        let mut o = self.clone();
        if let Outcome::Evaluated { constraints, .. } = &mut o {
            for c in constraints.iter_mut() {
                if let Some(&l) = overrides.get(&c.name) {
                    c.limit = l;
                }
            }
        }
        o
    }

    /// Turns non-finite objective or constraint values into a failure (they are a broken
    /// simulation, not a design property); a limit that is not finite and > 0 is an error.
    pub fn sanitized(self) -> Result<Outcome, String> {
        if let Outcome::Evaluated {
            objective,
            constraints,
            objective_se,
        } = &self
        {
            for c in constraints {
                if !(c.limit.is_finite() && c.limit > 0.0) {
                    return Err(format!(
                        "constraint `{}` has limit {}: must be finite and > 0",
                        c.name, c.limit
                    ));
                }
            }
            if !objective.is_finite() {
                return Ok(Outcome::Failed {
                    reason: format!("objective is {objective}"),
                });
            }
            if objective_se.is_some_and(|e| !(e.is_finite() && e >= 0.0)) {
                return Ok(Outcome::Failed {
                    reason: format!("objective standard error is {objective_se:?}"),
                });
            }
            if let Some(c) = constraints.iter().find(|c| !c.value.is_finite()) {
                return Ok(Outcome::Failed {
                    reason: format!("constraint `{}` is {}", c.name, c.value),
                });
            }
        }
        Ok(self)
    }
}

/// Why an evaluation produced no outcome at all (the search stops; a rerun resumes from the cache).
#[derive(Debug, Clone, PartialEq, Error)]
pub enum EvalError {
    #[error("evaluation interrupted: {reason}")]
    Interrupted { reason: String },
    #[error("evaluation backend failed: {reason}")]
    Backend { reason: String },
    #[error("evaluation cache at {path}: {reason}")]
    Cache { path: String, reason: String },
}

/// The expensive evaluation: physical design vectors (in [`super::DesignSpace`] order) → outcomes.
pub trait Evaluator: Sync {
    /// Evaluates one design.
    fn evaluate(&self, x: &[f64]) -> Result<Outcome, EvalError>;

    /// Evaluates a batch; results in input order. The default runs [`Self::evaluate`] on the
    /// rayon pool (order-independent, so deterministic on any thread count).
    fn evaluate_batch(&self, xs: &[Vec<f64>]) -> Vec<Result<Outcome, EvalError>> {
        xs.par_iter().map(|x| self.evaluate(x)).collect()
    }

    /// Evaluates designs on beds: `(x, k)` is design `x` on bed `k` (every design's k-th bed is
    /// the same: common random numbers); bed 0 is what [`Self::evaluate`] answers. The default
    /// is a design-only evaluator: every bed answers as bed 0.
    fn evaluate_on_beds(&self, xs: &[(Vec<f64>, usize)]) -> Vec<Result<Outcome, EvalError>> {
        let only: Vec<Vec<f64>> = xs.iter().map(|(x, _)| x.clone()).collect();
        self.evaluate_batch(&only)
    }
}

/// What is wrong with penalty settings.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PenaltyError {
    #[error("penalty weight for `{name}` is {value}: must be finite and ≥ 0")]
    BadWeight { name: String, value: f64 },
    #[error("failure_cost is {0}: must be finite")]
    BadFailureCost(f64),
}

/// Weights of the quadratic penalty (see the module doc) and the cost of a failed evaluation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Penalty {
    /// Weight for constraints not listed in `weights`.
    pub default_weight: f64,
    /// Per-constraint weights by name.
    pub weights: BTreeMap<String, f64>,
    /// Cost of a failed or unconstructible design; must exceed any cost a working design reaches.
    pub failure_cost: f64,
}

impl Penalty {
    /// Validated penalty with one weight for every constraint.
    pub fn new(default_weight: f64, failure_cost: f64) -> Result<Self, PenaltyError> {
        let p = Self {
            default_weight,
            weights: BTreeMap::new(),
            failure_cost,
        };
        p.validate()?;
        Ok(p)
    }

    /// Sets the weight of one constraint.
    pub fn with_weight(mut self, name: &str, w: f64) -> Result<Self, PenaltyError> {
        self.weights.insert(name.to_string(), w);
        self.validate()?;
        Ok(self)
    }

    /// Checks every weight and the failure cost.
    pub fn validate(&self) -> Result<(), PenaltyError> {
        let bad = |name: &str, v: f64| PenaltyError::BadWeight {
            name: name.to_string(),
            value: v,
        };
        if !(self.default_weight.is_finite() && self.default_weight >= 0.0) {
            return Err(bad("default", self.default_weight));
        }
        for (n, &w) in &self.weights {
            if !(w.is_finite() && w >= 0.0) {
                return Err(bad(n, w));
            }
        }
        if !self.failure_cost.is_finite() {
            return Err(PenaltyError::BadFailureCost(self.failure_cost));
        }
        Ok(())
    }

    /// Weight of a constraint.
    pub fn weight(&self, name: &str) -> f64 {
        self.weights
            .get(name)
            .copied()
            .unwrap_or(self.default_weight)
    }

    /// `−f + Σ wᵢ max(0, gᵢ/Lᵢ − 1)²`, or `failure_cost` for a failed evaluation. Always finite
    /// for a sanitized outcome.
    pub fn cost(&self, outcome: &Outcome) -> f64 {
        match outcome {
            Outcome::Failed { .. } => self.failure_cost,
            Outcome::Evaluated {
                objective,
                constraints,
                ..
            } => {
                -objective
                    + constraints
                        .iter()
                        .map(|c| self.weight(&c.name) * c.normalized().max(0.0).powi(2))
                        .sum::<f64>()
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn out(obj: f64, draft: f64) -> Outcome {
        Outcome::Evaluated {
            objective: obj,
            constraints: vec![ConstraintValue {
                name: "draft_N".into(),
                value: draft,
                limit: 1000.0,
            }],
            objective_se: None,
        }
    }

    #[test]
    fn penalty_is_quadratic_in_relative_excess() {
        let p = Penalty::new(10.0, 5.0)
            .unwrap()
            .with_weight("draft_N", 100.0)
            .unwrap();
        // Within the limit: cost is −objective exactly.
        assert_eq!(p.cost(&out(0.7, 999.0)), -0.7);
        // 10 % over the limit: 100 · 0.1² = 1 (to round-off of 1100/1000 − 1).
        assert!((p.cost(&out(0.7, 1100.0)) - (-0.7 + 1.0)).abs() < 1e-12);
        assert_eq!(p.cost(&Outcome::Failed { reason: "x".into() }), 5.0);
        assert!(Penalty::new(-1.0, 1.0).is_err());
        assert!(Penalty::new(1.0, f64::INFINITY).is_err());
    }

    #[test]
    fn sanitize_and_overrides() {
        assert!(matches!(
            out(f64::NAN, 1.0).sanitized(),
            Ok(Outcome::Failed { .. })
        ));
        assert!(matches!(
            out(1.0, f64::INFINITY).sanitized(),
            Ok(Outcome::Failed { .. })
        ));
        let bad = Outcome::Evaluated {
            objective: 1.0,
            constraints: vec![ConstraintValue {
                name: "d".into(),
                value: 1.0,
                limit: 0.0,
            }],
            objective_se: None,
        };
        assert!(bad.sanitized().is_err());
        let o = out(0.5, 900.0);
        assert!(o.is_feasible());
        let tight = o.with_limits(&BTreeMap::from([("draft_N".to_string(), 800.0)]));
        assert!(!tight.is_feasible());
        assert_eq!(tight.constraint("draft_N").unwrap().limit, 800.0);
    }
}
