//! Where a design vector lies relative to a published design (issue 21, item 5): per study variable, the
//! difference to the anchor's vector, absolute (the variable's full-scale units) and as a fraction of the
//! variable's search range, and the scaled distance √Σ fraction².

use super::plan::StudyPlan;
use serde::{Deserialize, Serialize};

/// One variable's distance from a design to an anchor.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct VariableDistance {
    pub name: String,
    /// The design's value.
    pub value: f64,
    /// The anchor's value.
    pub anchor: f64,
    /// value − anchor.
    pub difference: f64,
    /// The variable's search range (upper − lower bound of the study's space).
    pub range: f64,
    /// difference / range.
    pub fraction: f64,
}

/// The distance from design vector `x` to `anchor` (a vector of the same plan) in every variable.
pub fn distance(plan: &StudyPlan, x: &[f64], anchor: &[f64]) -> Vec<VariableDistance> {
    plan.space
        .variables()
        .iter()
        .zip(x.iter().zip(anchor))
        .map(|(v, (&value, &anchor))| {
            let range = v.upper - v.lower;
            VariableDistance {
                name: v.name.clone(),
                value,
                anchor,
                difference: value - anchor,
                range,
                fraction: (value - anchor) / range,
            }
        })
        .collect()
}

/// The distance from design vector `x` to the modified design (`plan.vector_of(&plan.modified)`).
pub fn distance_to_modified(plan: &StudyPlan, x: &[f64]) -> Vec<VariableDistance> {
    distance(plan, x, &plan.vector_of(&plan.modified))
}

/// The distance from design vector `x` to the literature design.
pub fn distance_to_literature(plan: &StudyPlan, x: &[f64]) -> Vec<VariableDistance> {
    distance(plan, x, &plan.vector_of(&plan.literature))
}

/// Euclidean norm of the fractions: the distance in the unit cube the optimizer scales the space to.
pub fn scaled_norm(d: &[VariableDistance]) -> f64 {
    d.iter()
        .map(|v| v.fraction * v.fraction)
        .sum::<f64>()
        .sqrt()
}

/// A Markdown table of the distances (for summary.md), headed by the anchor's name.
pub fn markdown_table(d: &[VariableDistance], anchor_name: &str) -> String {
    let mut s = format!(
        "| variable | design | {anchor_name} | difference | fraction of range |\n|---|---|---|---|---|\n"
    );
    for v in d {
        s.push_str(&format!(
            "| `{}` | {:.4} | {:.4} | {:+.4} | {:+.3} |\n",
            v.name, v.value, v.anchor, v.difference, v.fraction
        ));
    }
    s.push_str(&format!(
        "| scaled distance √Σ fraction² | | | | {:.3} |\n",
        scaled_norm(d)
    ));
    s
}
