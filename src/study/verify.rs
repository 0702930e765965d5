//! The `[verify]` step of a search: the best design and both published designs re-ploughed at a finer
//! fidelity on each verification seed, paired by bed, with the verdict at that fidelity
//! (`super::verdict`; the design-to-design scatter is measured at the study fidelity only, so here the
//! intervals rest on the standard errors and, from three seeds on, the spread of the differences).

use super::evaluator::{EvaluationRow, StudyEvaluator};
use super::search::stop;
use super::stats::Stat;
use super::verdict::Verdict;
use crate::config::fidelity::FidelitySection;
use crate::objective::catalogue::DRAFT_TOTAL;
use crate::objective::objective_std_error;
use crate::optimize::Scatter;
use serde::{Deserialize, Serialize};

/// One design of the verification: per verification seed, its objective and whether it met the limits.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct VerifiedDesign {
    pub name: String,
    pub objective: Vec<Option<f64>>,
    /// Standard error of each objective.
    #[serde(default)]
    pub std_error: Vec<Option<f64>>,
    pub feasible: Vec<bool>,
    pub draft_total_n: Vec<Option<f64>>,
}

/// The best design and both anchors re-evaluated at the `[verify]` fidelity, paired by seed.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Verification {
    pub fidelity: FidelitySection,
    pub seeds: Vec<u64>,
    /// Best, literature, modified.
    pub designs: Vec<VerifiedDesign>,
    /// Paired (same bed) differences of the objective over the seeds.
    pub best_minus_modified: Option<Stat>,
    pub best_minus_literature: Option<Stat>,
    pub modified_minus_literature: Option<Stat>,
    /// Best − modified and best − literature with their 95 % intervals at this fidelity.
    #[serde(default)]
    pub verdict: Option<Verdict>,
}

/// The `[verify]` step: the best design (`x`) and the two published designs as their files (so their
/// runs are the ones `mbopt fidelity` makes, shared through `--eval-cache`) on each verification seed at
/// the verification fidelity; rows appended to `rows` with role "verify".
pub fn verify(
    ev: &StudyEvaluator,
    fidelity: &FidelitySection,
    seeds: &[u64],
    x: &[f64],
    rows: &mut Vec<EvaluationRow>,
) -> anyhow::Result<Verification> {
    let plan = ev.plan;
    let designs = [
        ("best", plan.design_at(x, &plan.study.study.name)),
        ("literature", plan.literature.clone()),
        ("modified", plan.modified.clone()),
    ];
    let mut reqs = Vec::new();
    for &seed in seeds {
        for (_, d) in &designs {
            let mut r = plan.request(d.clone(), seed);
            r.fidelity = fidelity.clone();
            reqs.push(r);
        }
    }
    let mut out: Vec<VerifiedDesign> = designs
        .iter()
        .map(|(n, _)| VerifiedDesign {
            name: n.to_string(),
            objective: vec![],
            std_error: vec![],
            feasible: vec![],
            draft_total_n: vec![],
        })
        .collect();
    for (k, r) in ev.summaries(&reqs).into_iter().enumerate() {
        let sum = r.map_err(stop)?;
        let (seed, i) = (seeds[k / designs.len()], k % designs.len());
        let o = plan.outcome(&sum);
        let d = &mut out[i];
        d.objective.push(o.objective());
        d.std_error
            .push(objective_std_error(&plan.study.objective, &sum));
        d.feasible.push(o.is_feasible());
        d.draft_total_n
            .push(o.constraint(DRAFT_TOTAL).map(|c| c.value));
        rows.push(EvaluationRow {
            n: 0,
            role: "verify".into(),
            label: designs[i].0.into(),
            stage: 0,
            seed,
            x: plan.vector_of(&designs[i].1),
            evaluated: true,
            objective: o.objective(),
            feasible: o.is_feasible(),
            failure: sum.failure.clone(),
            summary: Some(sum),
        });
    }
    let diff = |a: usize, b: usize| Stat::paired(&out[a].objective, &out[b].objective);
    let vals = |d: &VerifiedDesign| -> Vec<Option<(f64, f64)>> {
        d.objective
            .iter()
            .zip(&d.std_error)
            .map(|(o, e)| o.map(|o| (o, e.unwrap_or(0.0))))
            .collect()
    };
    let verdict = Verdict::of(
        &fidelity.name,
        seeds,
        &vals(&out[0]),
        &vals(&out[2]),
        &vals(&out[1]),
        Scatter::none(),
        x.iter()
            .zip(&plan.vector_of(&plan.modified))
            .all(|(a, b)| a.to_bits() == b.to_bits()),
    );
    Ok(Verification {
        verdict: Some(verdict),
        fidelity: fidelity.clone(),
        seeds: seeds.to_vec(),
        best_minus_modified: diff(0, 2),
        best_minus_literature: diff(0, 1),
        modified_minus_literature: diff(2, 1),
        designs: out,
    })
}
