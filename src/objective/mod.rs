//! What a study optimizes: the metric catalogue (every metric defined once), evaluations reduced to it,
//! and the objective and limits of a study file turned into the optimizer's outcome.

pub mod catalogue;
pub mod summary;

pub use catalogue::{known, metric, Better, MetricDef, OverSpeeds, CATALOGUE};
pub use summary::{EvalSummary, SpeedValues};

use crate::config::study::{Combine, Furrow, Limit, Limits, Objective};
use crate::optimize::{ConstraintValue, Outcome, Penalty};
use catalogue::{DRAFT_TOTAL, INVERSION_CENTRE, INVERSION_LEFT, STRESS_MAX, WEAR_TOTAL};

/// Cost of a failed or unconstructible design: the inversion index is at most 4 (four mass fractions,
/// docs/design.md §5), and a working design violating a limit by 100 % at the largest allowed weight (1e6)
/// costs 1e6, so 1e7 exceeds the cost of any working design a study can describe.
pub const FAILURE_COST: f64 = 1e7;

/// The catalogue key of a furrow's inversion index.
pub fn furrow_key(f: Furrow) -> &'static str {
    match f {
        Furrow::Left => INVERSION_LEFT,
        Furrow::Centre => INVERSION_CENTRE,
    }
}

fn combine(c: Combine, v: &[f64]) -> f64 {
    match c {
        Combine::Mean => v.iter().sum::<f64>() / v.len() as f64,
        Combine::Min => v.iter().copied().fold(f64::INFINITY, f64::min),
    }
}

/// The limits of a study, each with its catalogue key.
pub fn limits(l: &Limits) -> [(&'static str, Option<&Limit>); 3] {
    [
        (DRAFT_TOTAL, l.draft_total_n.as_ref()),
        (WEAR_TOTAL, l.wear_total_mm.as_ref()),
        (STRESS_MAX, l.stress_max_mpa.as_ref()),
    ]
}

/// Objective: inversion index of the study's furrows, combined over furrows, then over speeds.
pub fn objective(o: &Objective, s: &EvalSummary) -> Option<f64> {
    let per_speed: Option<Vec<f64>> = s
        .speeds
        .iter()
        .map(|m| {
            let v: Option<Vec<f64>> = o
                .furrows
                .iter()
                .map(|f| m.values.get(furrow_key(*f)).copied())
                .collect();
            Some(combine(o.combine_furrows, &v?))
        })
        .collect();
    let per_speed = per_speed?;
    (!per_speed.is_empty()).then(|| combine(o.combine_speeds, &per_speed))
}

/// Standard error of [`objective`]: furrows and speeds measured independently, so the mean's error is
/// √(Σ se²)/n and the minimum's the error of the term that is the minimum.
pub fn objective_std_error(o: &Objective, s: &EvalSummary) -> Option<f64> {
    let pick = |c: Combine, v: &[(f64, f64)]| -> Option<f64> {
        match c {
            Combine::Mean => {
                Some(v.iter().map(|(_, e)| e * e).sum::<f64>().sqrt() / v.len() as f64)
            }
            Combine::Min => v.iter().min_by(|a, b| a.0.total_cmp(&b.0)).map(|&(_, e)| e),
        }
    };
    let per_speed: Option<Vec<(f64, f64)>> = s
        .speeds
        .iter()
        .map(|m| {
            let v: Option<Vec<(f64, f64)>> = o
                .furrows
                .iter()
                .map(|f| {
                    let k = furrow_key(*f);
                    Some((*m.values.get(k)?, *m.std_errors.get(k)?))
                })
                .collect();
            let v = v?;
            let value = combine(
                o.combine_furrows,
                &v.iter().map(|x| x.0).collect::<Vec<_>>(),
            );
            Some((value, pick(o.combine_furrows, &v)?))
        })
        .collect();
    let per_speed = per_speed.filter(|p| !p.is_empty())?;
    pick(o.combine_speeds, &per_speed)
}

/// The optimizer's outcome: the objective and each set limit's metric (combined over speeds as the
/// catalogue says) against its maximum. A limit whose metric was not computed fails the evaluation.
pub fn outcome(o: &Objective, l: &Limits, s: &EvalSummary) -> Outcome {
    if let Some(reason) = &s.failure {
        return Outcome::Failed {
            reason: reason.clone(),
        };
    }
    let Some(objective) = objective(o, s) else {
        return Outcome::Failed {
            reason: "no inversion index evaluated".into(),
        };
    };
    let mut constraints = Vec::new();
    for (key, lim) in limits(l) {
        let Some(lim) = lim else { continue };
        let Some(value) = s.value(key) else {
            return Outcome::Failed {
                reason: format!("the limit's metric {key} was not computed"),
            };
        };
        constraints.push(ConstraintValue {
            name: key.into(),
            value,
            limit: lim.max,
        });
    }
    Outcome::Evaluated {
        objective,
        constraints,
        objective_se: objective_std_error(o, s),
    }
}

/// Penalty weights of the limits.
pub fn penalty(l: &Limits) -> Penalty {
    let mut p = Penalty {
        default_weight: 0.0,
        weights: Default::default(),
        failure_cost: FAILURE_COST,
    };
    for (key, lim) in limits(l) {
        if let Some(lim) = lim {
            p.weights.insert(key.into(), lim.weight);
        }
    }
    p
}
