//! Pareto front of (draft ↓, inversion ↑) and the ε-constraint sweep that refines it
//! (Haimes, Lasdon & Wismer 1971: maximize the objective for a ladder of limits on the other
//! criterion; every solution of an ε-constraint problem with an active limit is Pareto optimal).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::evaluator::Evaluator;
use super::history::History;
use super::search::{search_into, SearchError, SearchProblem, SearchResult};
use super::settings::SearchSettings;

/// Indices of the non-dominated points of `(cost, benefit)` pairs, cost minimized and benefit
/// maximized, sorted by increasing cost. A point is dominated when another has cost ≤ and
/// benefit ≥ with one strict; of exact duplicates only the first is kept. Non-finite points are
/// skipped.
pub fn non_dominated(points: &[(f64, f64)]) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..points.len())
        .filter(|&i| points[i].0.is_finite() && points[i].1.is_finite())
        .collect();
    idx.sort_by(|&a, &b| {
        points[a]
            .0
            .total_cmp(&points[b].0)
            .then(points[b].1.total_cmp(&points[a].1))
            .then(a.cmp(&b))
    });
    let mut front = Vec::new();
    let mut best = f64::NEG_INFINITY;
    for i in idx {
        if points[i].1 > best {
            best = points[i].1;
            front.push(i);
        }
    }
    front
}

/// Pareto front of (`constraint` value ↓, objective ↑) over the evaluated records of a history,
/// as record indices sorted by increasing constraint value. With `feasible_others`, records that
/// violate any other constraint are left out.
pub fn history_front(history: &History, constraint: &str, feasible_others: bool) -> Vec<usize> {
    let mut pts = Vec::new();
    let mut map = Vec::new();
    for (i, r) in history.records.iter().enumerate() {
        let (Some(f), Some(c)) = (r.outcome.objective(), r.outcome.constraint(constraint)) else {
            continue;
        };
        if !r.evaluated {
            continue;
        }
        if feasible_others
            && r.outcome
                .constraints()
                .iter()
                .any(|k| k.name != constraint && k.value > k.limit)
        {
            continue;
        }
        pts.push((c.value, f));
        map.push(i);
    }
    non_dominated(&pts).into_iter().map(|k| map[k]).collect()
}

/// One level of an ε-constraint sweep.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepLevel {
    /// Limit imposed on the swept constraint.
    pub limit: f64,
    /// The search at this level.
    pub result: SearchResult,
}

/// Maximizes the objective for each limit of `ladder` on `constraint`, in the order given
/// (ascending is the natural order: each level's optimum is feasible for the next). Each level is
/// a search of `settings` (its budget per level) whose anchor is the best design feasible under
/// the new limit among all evaluations so far (else the problem's anchors); all levels share one
/// history, so no design is evaluated twice. Level `k`'s records carry stage `k`.
pub fn epsilon_sweep<E: Evaluator>(
    problem: &SearchProblem<E>,
    settings: &SearchSettings,
    constraint: &str,
    ladder: &[f64],
) -> Result<(History, Vec<SweepLevel>), SearchError> {
    let mut history = History::default();
    let mut levels = Vec::new();
    for (k, &limit) in ladder.iter().enumerate() {
        let mut s = settings.clone();
        s.limit_overrides = BTreeMap::from([(constraint.to_string(), limit)]);
        s.validate()?;
        let anchors = match history.best(&s.penalty, &s.limit_overrides) {
            Some((i, true)) => vec![history.records[i].x.clone()],
            _ => problem.anchors.clone(),
        };
        let p = SearchProblem {
            space: problem.space,
            evaluator: problem.evaluator,
            precheck: problem.precheck,
            anchors,
        };
        let result = search_into(&p, &s, &mut history, k)?;
        levels.push(SweepLevel { limit, result });
    }
    Ok((history, levels))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_made_front() {
        // (draft, inversion): 0 (1, 0.2), 1 (2, 0.5), 2 (2, 0.4) dominated by 1, 3 (3, 0.5) dominated
        // by 1 (same benefit, more cost), 4 (0.5, 0.1), 5 (4, 0.9), 6 duplicate of 1, 7 NaN.
        let pts = [
            (1.0, 0.2),
            (2.0, 0.5),
            (2.0, 0.4),
            (3.0, 0.5),
            (0.5, 0.1),
            (4.0, 0.9),
            (2.0, 0.5),
            (f64::NAN, 1.0),
        ];
        assert_eq!(non_dominated(&pts), vec![4, 0, 1, 5]);
        assert!(non_dominated(&[]).is_empty());
        // Every kept point is dominated by none, every dropped finite point by some kept one.
        let front = non_dominated(&pts);
        let dominates =
            |a: (f64, f64), b: (f64, f64)| a.0 <= b.0 && a.1 >= b.1 && (a.0 < b.0 || a.1 > b.1);
        for (i, &p) in pts.iter().enumerate().take(7) {
            let dominated = pts.iter().any(|&q| dominates(q, p));
            assert_eq!(front.contains(&i), !dominated && i != 6, "point {i}");
        }
    }
}
