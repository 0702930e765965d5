//! The paper's comparison: the literature and modified designs ploughed on the same bed (one seed) at the
//! same speeds, through the evaluation cache.

use crate::pipeline::{EvalRequest, EvalResult};
use crate::store::Evaluations;
use anyhow::Result;

/// Both designs' results, in the order literature, modified, and how many speed runs the cache answered;
/// `progress(label, fraction of the whole comparison)`, the label naming the design, its stage and the stage's
/// own fraction (a paper-scale bed alone takes hours).
pub fn run_reproduce(
    literature: &EvalRequest,
    modified: &EvalRequest,
    evaluations: &Evaluations,
    progress: &mut dyn FnMut(&str, f64),
) -> Result<(EvalResult, EvalResult, usize)> {
    let mut results = Vec::new();
    let mut cached = 0;
    for (i, req) in [literature, modified].into_iter().enumerate() {
        let name = req.design.design.name.clone();
        let answer = evaluations.evaluate(req, &mut |stage, f| {
            let label = format!("{name}: {stage} {:.1} %", 100.0 * f.clamp(0.0, 1.0));
            progress(&label, (i as f64 + f) / 2.0)
        })?;
        cached += answer.cached;
        results.push(answer.result.map_err(|reason| {
            anyhow::anyhow!("design `{name}`: the evaluation failed: {reason}")
        })?);
    }
    let md = results.pop().expect("two results");
    let lit = results.pop().expect("two results");
    Ok((lit, md, cached))
}
