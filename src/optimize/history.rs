//! The record of a search: every proposed design, what proposed it and what became of it.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::evaluator::{Outcome, Penalty};

/// Which step proposed a design.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Proposer {
    /// A given anchor (literature or modified design, or a warm start).
    Anchor,
    /// An axis step completing a simplex.
    AxisStep,
    /// A Nelder–Mead reflection, expansion, contraction or shrink.
    NelderMead,
    /// A clarabel trust-region sub-step.
    TrustRegion,
}

/// One proposed design and what became of it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Record {
    /// Physical design vector (space order).
    pub x: Vec<f64>,
    /// Scaled free components.
    pub u: Vec<f64>,
    /// Outcome as the evaluator reported it (sanitized); for a pre-check rejection, `Failed`.
    pub outcome: Outcome,
    /// False when the geometric pre-check rejected it (it never reached the evaluator).
    pub evaluated: bool,
    /// What proposed it.
    pub proposer: Proposer,
    /// Search number within a sweep (0 for a single search).
    pub stage: usize,
}

/// Every design proposed, in order.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct History {
    /// Records in proposal order.
    pub records: Vec<Record>,
}

impl History {
    /// Number of designs that reached the evaluator.
    pub fn evaluations(&self) -> usize {
        self.records.iter().filter(|r| r.evaluated).count()
    }

    /// Index of the best record under `limits` overrides: the feasible one with the largest
    /// objective, else the evaluated one with the least penalty cost (first wins ties).
    pub fn best(
        &self,
        penalty: &Penalty,
        overrides: &BTreeMap<String, f64>,
    ) -> Option<(usize, bool)> {
        let mut best: Option<(usize, f64)> = None;
        for (i, r) in self.records.iter().enumerate() {
            let o = r.outcome.with_limits(overrides);
            if r.evaluated && o.is_feasible() {
                let f = o.objective().unwrap_or(f64::NEG_INFINITY);
                if best.is_none_or(|(_, b)| f > b) {
                    best = Some((i, f));
                }
            }
        }
        if let Some((i, _)) = best {
            return Some((i, true));
        }
        let mut best: Option<(usize, f64)> = None;
        for (i, r) in self.records.iter().enumerate() {
            if r.evaluated {
                let c = penalty.cost(&r.outcome.with_limits(overrides));
                if best.is_none_or(|(_, b)| c < b) {
                    best = Some((i, c));
                }
            }
        }
        best.map(|(i, _)| (i, false))
    }
}
