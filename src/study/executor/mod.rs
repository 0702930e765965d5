//! Executors: where a round's evaluations run (argmin's executor idea, `../shared/STYLE.md`). A study
//! hands its executor one batch of requests at a time (a round: the anchors, a simplex, a trust-region
//! step's candidates) and gets the answers back in input order. The answers always come from the one
//! evaluation cache (`crate::store::Evaluations`), whoever computed them, so results never depend on the
//! executor: [`LocalExecutor`] computes in this process, [`slurm::SlurmExecutor`] submits a SLURM job
//! array whose tasks run `mbopt eval … --eval-cache` into the same cache.

pub mod rounds;
pub mod slurm;

use crate::optimize::EvalError;
use crate::pipeline::EvalRequest;
use crate::store::{Answer, CacheError, Evaluations};
use rayon::prelude::*;

/// Called once per answered request of a round (progress; any order).
pub type OnAnswer<'a> = &'a (dyn Fn(&EvalRequest, &Answer) + Sync);

/// Runs the evaluations of a round (see the module doc).
pub trait Executor: Sync {
    /// `local` or `slurm` (recorded in reports).
    fn name(&self) -> &str;
    /// The answers of `reqs`, in input order: read from `evaluations`' cache or computed into it.
    fn answer(
        &self,
        evaluations: &Evaluations,
        reqs: &[EvalRequest],
        on_answer: OnAnswer,
    ) -> Vec<Result<Answer, EvalError>>;
}

/// A cache error as the optimizer's evaluation error.
pub fn cache_error(evaluations: &Evaluations, e: CacheError) -> EvalError {
    EvalError::Cache {
        path: evaluations.dir().display().to_string(),
        reason: e.to_string(),
    }
}

/// Evaluates in this process, `parallel` requests at a time on the rayon pool.
pub struct LocalExecutor {
    pub parallel: usize,
}

impl LocalExecutor {
    /// The study's own width: `parallel_evaluations` at a time.
    pub fn for_plan(plan: &crate::study::StudyPlan) -> Self {
        Self {
            parallel: plan.study.study.parallel_evaluations.max(1) as usize,
        }
    }
}

impl Executor for LocalExecutor {
    fn name(&self) -> &str {
        "local"
    }

    fn answer(
        &self,
        evaluations: &Evaluations,
        reqs: &[EvalRequest],
        on_answer: OnAnswer,
    ) -> Vec<Result<Answer, EvalError>> {
        let mut out = Vec::with_capacity(reqs.len());
        for chunk in reqs.chunks(self.parallel.max(1)) {
            let r: Vec<_> = chunk
                .par_iter()
                .map(|q| {
                    let a = evaluations
                        .evaluate(q, &mut |_, _| {})
                        .map_err(|e| cache_error(evaluations, e))?;
                    on_answer(q, &a);
                    Ok(a)
                })
                .collect();
            out.extend(r);
        }
        out
    }
}

/// Runs `reqs` as one round of `executor`, so that a study that then asks for them one at a time
/// (`fidelity`, `reproduce`) finds every answer in the cache.
pub fn prefetch(
    executor: &dyn Executor,
    evaluations: &Evaluations,
    reqs: &[EvalRequest],
) -> anyhow::Result<()> {
    for r in executor.answer(evaluations, reqs, &|_, _| {}) {
        r.map_err(|e| anyhow::anyhow!("{e}; rerun the same command to resume from the cache"))?;
    }
    Ok(())
}
