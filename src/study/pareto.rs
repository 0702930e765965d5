//! `mbopt pareto`: the ε-constraint sweep of a study — maximize the objective under each limit of a
//! ladder of draft limits — through the study's evaluation cache.

use super::evaluator::{history_rows, EvaluationRow, StudyEvaluator};
use super::search::{anchors, stop};
use crate::objective::catalogue::DRAFT_TOTAL;
use crate::objective::objective_std_error;
use crate::optimize::History;
use crate::pipeline::{EvalRequest, Provenance};
use serde::{Deserialize, Serialize};

/// What `mbopt pareto` reports.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ParetoReport {
    pub provenance: Provenance,
    pub study_file: String,
    pub backend: String,
    /// Where the evaluations ran (`local`, `slurm`); never changes a result.
    #[serde(default)]
    pub executor: String,
    pub seed: u64,
    pub variables: Vec<String>,
    pub levels: Vec<crate::optimize::SweepLevel>,
    /// Non-dominated (draft ↓, inversion ↑) records of the sweep, other limits met: (draft N, objective, x).
    pub front: Vec<(f64, f64, Vec<f64>)>,
    pub anchors: Vec<(String, Option<f64>, Option<f64>)>,
    /// Standard errors (total draft N, objective) of each anchor, in the order of `anchors`.
    #[serde(default)]
    pub anchor_std_errors: Vec<Option<(f64, f64)>>,
    pub history: History,
    pub rows: Vec<EvaluationRow>,
    pub computed: usize,
    pub from_cache: usize,
    /// Evaluations recomputed because the cache held them only from another engine version or backend.
    pub stale: usize,
    pub wall_s: f64,
}

/// ε-constraint sweep over the study's ladder of draft limits, through the same cache.
pub fn run_pareto(ev: &StudyEvaluator) -> anyhow::Result<ParetoReport> {
    let t0 = std::time::Instant::now();
    let plan = ev.plan;
    let (ladder, per) = plan.pareto_ladder()?;
    if plan.study.limits.draft_total_n.is_none() {
        anyhow::bail!(
            "{}: `mbopt pareto` sweeps the draft limit: add limits.draft_total_n (its weight is used)",
            plan.file.display()
        );
    }
    let an = anchors(plan);
    let mut anchor_x: Vec<Vec<f64>> = Vec::new();
    for (_, _, x) in an.iter().rev() {
        if !anchor_x.iter().any(|y| y == x) {
            anchor_x.push(x.clone());
        }
    }
    let reqs: Vec<EvalRequest> = an
        .iter()
        .map(|(_, d, _)| plan.request(d.clone(), ev.seed))
        .collect();
    let mut anchors_out = Vec::new();
    let mut anchor_std_errors = Vec::new();
    for ((n, _, _), r) in an.iter().zip(ev.summaries(&reqs)) {
        let s = r.map_err(stop)?;
        let o = plan.outcome(&s);
        anchor_std_errors.push(
            s.std_error(DRAFT_TOTAL)
                .zip(objective_std_error(&plan.study.objective, &s)),
        );
        anchors_out.push((
            n.clone(),
            o.constraint(DRAFT_TOTAL).map(|c| c.value),
            o.objective(),
        ));
    }
    let precheck = |x: &[f64]| plan.precheck(x);
    let problem = crate::optimize::SearchProblem {
        space: &plan.space,
        evaluator: ev,
        precheck: &precheck,
        anchors: anchor_x,
    };
    let settings = plan.settings(per, 0.0);
    let (history, levels) =
        crate::optimize::epsilon_sweep(&problem, &settings, DRAFT_TOTAL, &ladder)
            .map_err(|e| anyhow::anyhow!("{e}; rerun the same command to resume from the cache"))?;
    let front = crate::optimize::history_front(&history, DRAFT_TOTAL, true)
        .into_iter()
        .map(|i| {
            let r = &history.records[i];
            (
                r.outcome
                    .constraint(DRAFT_TOTAL)
                    .map_or(f64::NAN, |c| c.value),
                r.outcome.objective().unwrap_or(f64::NAN),
                r.x.clone(),
            )
        })
        .collect();
    let mut rows = history_rows(ev, &history, "sweep")?;
    for (i, r) in rows.iter_mut().enumerate() {
        r.n = i + 1;
    }
    let state = ev.state();
    Ok(ParetoReport {
        provenance: Provenance::current(),
        study_file: plan.file.display().to_string(),
        backend: ev.backend_name().into(),
        executor: ev.executor_name().into(),
        seed: ev.seed,
        variables: plan.names(),
        levels,
        front,
        anchors: anchors_out,
        anchor_std_errors,
        history,
        rows,
        computed: state.computed,
        from_cache: state.cached,
        stale: state.stale,
        wall_s: t0.elapsed().as_secs_f64(),
    })
}
