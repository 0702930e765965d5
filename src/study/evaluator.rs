//! The study's [`Evaluator`]: every request goes through the one evaluation cache
//! (`crate::store::Evaluations`) and comes back as an [`EvalSummary`] of the metric catalogue, turned into
//! the optimizer's outcome by the plan. Every batch (a round) goes to the evaluator's executor
//! (`super::executor`: by default local, `parallel` at a time on the rayon pool), results in input order.
//! Progress goes to a callback; nothing here prints.

use super::executor::{Executor, LocalExecutor};
use super::plan::StudyPlan;
use crate::objective::EvalSummary;
use crate::optimize::{EvalError, Evaluator, History, Outcome};
use crate::pipeline::{Backend, EvalRequest, EvalResult};
use crate::store::canonical::{request_key, CanonicalError};
use crate::store::{Answer, CacheError, Evaluations};
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::sync::Mutex;

/// Progress of a study: evaluations done (computed or read from the cache), how many were recomputed
/// because the cache held them only from another engine version or backend, and the best feasible
/// objective.
#[derive(Clone, Debug, Default)]
pub struct ProgressState {
    pub done: usize,
    pub computed: usize,
    pub cached: usize,
    pub stale: usize,
    pub best: Option<f64>,
}

/// Answers a plan's requests through the evaluation cache (see the module doc).
pub struct StudyEvaluator<'a> {
    pub plan: &'a StudyPlan,
    evaluations: Evaluations<'a>,
    /// Bed seed of the designs evaluated through [`Evaluator::evaluate`].
    pub seed: u64,
    executor: Box<dyn Executor + 'a>,
    state: Mutex<ProgressState>,
    on_progress: &'a (dyn Fn(&ProgressState) + Sync),
}

impl<'a> StudyEvaluator<'a> {
    /// The evaluator of `plan` with `backend` behind the cache in `cache_dir`.
    pub fn new(
        plan: &'a StudyPlan,
        backend: &'a dyn Backend,
        cache_dir: &Path,
        on_progress: &'a (dyn Fn(&ProgressState) + Sync),
    ) -> Result<Self, CacheError> {
        Ok(Self {
            plan,
            evaluations: Evaluations::open(cache_dir, backend)?,
            seed: plan.study.study.seed,
            executor: Box::new(LocalExecutor {
                parallel: plan.study.study.parallel_evaluations.max(1) as usize,
            }),
            state: Mutex::new(ProgressState::default()),
            on_progress,
        })
    }

    /// The same evaluator with its rounds run by `executor` (default: [`LocalExecutor`]).
    pub fn with_executor(mut self, executor: Box<dyn Executor + 'a>) -> Self {
        self.executor = executor;
        self
    }

    /// Name of the executor (`local`, `slurm`).
    pub fn executor_name(&self) -> &str {
        self.executor.name()
    }

    /// Name of the backend.
    pub fn backend_name(&self) -> &str {
        &self.evaluations.origin().backend
    }

    /// Progress so far.
    pub fn state(&self) -> ProgressState {
        self.state.lock().map(|s| s.clone()).unwrap_or_default()
    }

    /// The cached or freshly computed summary of one request.
    pub fn summary(&self, req: &EvalRequest) -> Result<EvalSummary, EvalError> {
        self.summaries(std::slice::from_ref(req))
            .pop()
            .expect("one answer per request")
    }

    /// Counts an answer and reports progress.
    fn count(&self, req: &EvalRequest, answer: &Answer) {
        let Ok(mut st) = self.state.lock() else {
            return;
        };
        st.done += 1;
        if answer.computed > 0 {
            st.computed += 1;
        } else {
            st.cached += 1;
        }
        if answer.stale > 0 {
            st.stale += 1;
        }
        if req.seed == self.seed && req.fidelity == self.plan.fidelity {
            if let Ok(s) = self.summary_of(req, &answer.result) {
                let o = self.plan.outcome(&s);
                if o.is_feasible() {
                    let f = o.objective().unwrap_or(f64::NEG_INFINITY);
                    st.best = Some(st.best.map_or(f, |b| b.max(f)));
                }
            }
        }
        (self.on_progress)(&st);
    }

    /// The summary of a request already in the cache (nothing computed, nothing counted).
    pub fn cached_summary(&self, req: &EvalRequest) -> Option<EvalSummary> {
        let result = self.evaluations.lookup(req).ok()??;
        self.summary_of(req, &result).ok()
    }

    /// The summary of a result, or of the failure the cache holds for `req`.
    fn summary_of(
        &self,
        req: &EvalRequest,
        result: &Result<EvalResult, String>,
    ) -> Result<EvalSummary, CanonicalError> {
        Ok(match result {
            Ok(r) => EvalSummary::of(r),
            Err(reason) => EvalSummary::failed(
                self.backend_name(),
                request_key(req)?.0,
                &req.fidelity.name,
                req.seed,
                reason.clone(),
            ),
        })
    }

    /// Summaries of a batch of requests (one round for the executor), in input order.
    pub fn summaries(&self, reqs: &[EvalRequest]) -> Vec<Result<EvalSummary, EvalError>> {
        let answers = self
            .executor
            .answer(&self.evaluations, reqs, &|q, a| self.count(q, a));
        reqs.iter()
            .zip(answers)
            .map(|(q, a)| {
                let a = a?;
                self.summary_of(q, &a.result)
                    .map_err(|e| super::executor::cache_error(&self.evaluations, e.into()))
            })
            .collect()
    }
}

impl Evaluator for StudyEvaluator<'_> {
    fn evaluate(&self, x: &[f64]) -> Result<Outcome, EvalError> {
        let s = self.summary(&self.plan.request_at(x, self.seed))?;
        Ok(self.plan.outcome(&s))
    }

    fn evaluate_batch(&self, xs: &[Vec<f64>]) -> Vec<Result<Outcome, EvalError>> {
        let reqs: Vec<EvalRequest> = xs
            .iter()
            .map(|x| self.plan.request_at(x, self.seed))
            .collect();
        self.summaries(&reqs)
            .into_iter()
            .map(|r| r.map(|s| self.plan.outcome(&s)))
            .collect()
    }

    /// Bed k is the seed `[search]` names for it (`SearchSection::bed_seed`), the same for every
    /// design; bed 0 is [`Self::seed`].
    fn evaluate_on_beds(&self, xs: &[(Vec<f64>, usize)]) -> Vec<Result<Outcome, EvalError>> {
        let reqs: Vec<EvalRequest> = xs
            .iter()
            .map(|(x, k)| self.plan.request_at(x, self.bed_seed(*k)))
            .collect();
        self.summaries(&reqs)
            .into_iter()
            .map(|r| r.map(|s| self.plan.outcome(&s)))
            .collect()
    }
}

impl StudyEvaluator<'_> {
    /// Seed of comparison bed `k` (0: [`Self::seed`]).
    pub fn bed_seed(&self, k: usize) -> u64 {
        self.plan.study.search.bed_seed(self.seed, k)
    }
}

/// One evaluated design of a study report (a row of `evaluations.csv`).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct EvaluationRow {
    /// Running number within the report.
    pub n: usize,
    /// `reference` (an anchor design file as itself), `search` (an optimizer proposal), `final` (the best
    /// design on a fresh seed), `sweep` (ε-constraint level).
    pub role: String,
    /// Design label (`literature`, `modified`, `best`, or the proposer of a search record).
    pub label: String,
    pub stage: usize,
    pub seed: u64,
    /// Variable values (study order).
    pub x: Vec<f64>,
    /// Whether it reached the evaluator (false: rejected by the geometric pre-check).
    pub evaluated: bool,
    pub objective: Option<f64>,
    pub feasible: bool,
    pub summary: Option<EvalSummary>,
    pub failure: Option<String>,
}

/// Rows for the records of a history (cached summaries looked up again: cache hits, no recomputation).
pub fn history_rows(
    ev: &StudyEvaluator,
    history: &History,
    role: &str,
) -> anyhow::Result<Vec<EvaluationRow>> {
    let mut rows = Vec::new();
    for r in &history.records {
        for k in 0..r.bed_count().max(1) {
            let o = r.bed(k).expect("bed evaluated");
            let seed = ev.bed_seed(k);
            let summary = if r.evaluated {
                ev.cached_summary(&ev.plan.request_at(&r.x, seed))
            } else {
                None
            };
            rows.push(EvaluationRow {
                n: 0,
                role: role.into(),
                label: format!("{:?}", r.proposer).to_lowercase(),
                stage: r.stage,
                seed,
                x: r.x.clone(),
                evaluated: r.evaluated,
                objective: o.objective(),
                feasible: o.is_feasible(),
                failure: match o {
                    Outcome::Failed { reason } => Some(reason.clone()),
                    _ => None,
                },
                summary,
            });
        }
    }
    Ok(rows)
}
