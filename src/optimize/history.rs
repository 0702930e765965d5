//! The record of a search: every proposed design, what proposed it and what became of it.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::evaluator::{Outcome, Penalty};
use super::noise::{PairedGain, Scatter};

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
    /// A tiny jitter of the first anchor, evaluated to estimate the design-to-design scatter
    /// (never a candidate, never in a model).
    Replicate,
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
    /// Outcomes on beds 1, 2, … (`outcome` is bed 0), added while a comparison needed them.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub beds: Vec<Outcome>,
    /// The search's incumbent once this record was judged (see `Comparison`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub incumbent: Option<usize>,
}

impl Record {
    /// Beds evaluated (1 + extra beds; 0 if never evaluated).
    pub fn bed_count(&self) -> usize {
        if self.evaluated {
            1 + self.beds.len()
        } else {
            0
        }
    }

    /// Outcome on bed `k` (0: `outcome`).
    pub fn bed(&self, k: usize) -> Option<&Outcome> {
        match k {
            0 => Some(&self.outcome),
            _ => self.beds.get(k - 1),
        }
    }

    /// Mean outcome over the beds evaluated ([`Outcome::mean_over`]).
    pub fn mean_outcome(&self) -> Outcome {
        let all: Vec<&Outcome> = std::iter::once(&self.outcome).chain(&self.beds).collect();
        Outcome::mean_over(&all)
    }
}

/// A candidate challenging the incumbent: the paired gain over their shared beds and whether the
/// candidate became the incumbent.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Comparison {
    pub candidate: usize,
    pub incumbent: usize,
    pub gain: PairedGain,
    pub accepted: bool,
}

/// Every design proposed, in order.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct History {
    /// Records in proposal order.
    pub records: Vec<Record>,
    /// Every challenge of the incumbent by an apparently better feasible candidate, in order.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub comparisons: Vec<Comparison>,
    /// The design-to-design scatter on one bed, from the replicates (None: not estimated).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scatter: Option<Scatter>,
}

impl History {
    /// Number of designs that reached the evaluator.
    pub fn evaluations(&self) -> usize {
        self.records.iter().filter(|r| r.evaluated).count()
    }

    /// Index of the best record under `limits` overrides, on the mean over each record's beds:
    /// the feasible one with the largest objective, else the evaluated one with the least penalty
    /// cost (first wins ties; replicates are never candidates). A search's own answer is its
    /// incumbent (`SearchResult::best`), which moves only on resolved gains.
    pub fn best(
        &self,
        penalty: &Penalty,
        overrides: &BTreeMap<String, f64>,
    ) -> Option<(usize, bool)> {
        let cands = || {
            self.records
                .iter()
                .enumerate()
                .filter(|(_, r)| r.evaluated && r.proposer != Proposer::Replicate)
                .map(|(i, r)| (i, r.mean_outcome().with_limits(overrides)))
        };
        let mut best: Option<(usize, f64)> = None;
        for (i, o) in cands() {
            if o.is_feasible() {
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
        for (i, o) in cands() {
            let c = penalty.cost(&o);
            if best.is_none_or(|(_, b)| c < b) {
                best = Some((i, c));
            }
        }
        best.map(|(i, _)| (i, false))
    }
}
