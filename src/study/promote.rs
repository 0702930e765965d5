//! `[[promote]]`: several fidelities in one study. The search screens at the study fidelity; the best
//! `candidates` designs (the search's incumbent first, then by mean objective over their beds) are
//! re-evaluated at the first promotion level on its seeds, ranked there by mean objective (designs
//! feasible on every seed first), the best of them promoted to the next level, and so on; the best of
//! the last level is the final best.
//!
//! Whether two levels rank alike: Kendall's τ_a = (concordant − discordant) / (n(n − 1)/2) of the
//! designs' means at both levels, and, for every design, the paired difference to the previous level's
//! top design at both levels (`crate::optimize::noise`: within-evaluation standard errors; the
//! design-to-design scatter is measured at the study fidelity only, so at a promotion level the
//! interval rests on the standard errors and, from three seeds on, the sample spread of the
//! differences) with whether the signs agree.

use super::evaluator::{EvaluationRow, StudyEvaluator};
use super::search::stop;
use crate::config::fidelity::{FidelityFile, FidelitySection};
use crate::objective::objective_std_error;
use crate::optimize::{paired_gain, BedPair, History, PairedGain, Proposer, Scatter};
use serde::{Deserialize, Serialize};

/// One design at one level: objective and its standard error per seed.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct LevelDesign {
    pub x: Vec<f64>,
    pub objective: Vec<Option<f64>>,
    pub std_error: Vec<Option<f64>>,
    pub feasible: Vec<bool>,
    /// Mean objective over the seeds with one.
    pub mean: Option<f64>,
}

impl LevelDesign {
    fn bed(&self, k: usize) -> Option<(f64, f64)> {
        Some((self.objective[k]?, self.std_error[k].unwrap_or(0.0)))
    }
}

/// A design's paired difference to the previous level's top design, at both levels.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct LevelDifference {
    /// Index into the level's designs.
    pub design: usize,
    pub previous: Option<PairedGain>,
    pub this: Option<PairedGain>,
    pub signs_agree: Option<bool>,
}

/// One level: its designs in the previous level's rank order (the previous top first).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Level {
    pub fidelity: String,
    pub seeds: Vec<u64>,
    pub designs: Vec<LevelDesign>,
    /// This level's ranking: indices into `designs`, best first.
    pub ranking: Vec<usize>,
    /// Kendall τ_a of the designs' means at the previous level and at this one (`None` below 2 designs).
    pub kendall_tau: Option<f64>,
    pub differences: Vec<LevelDifference>,
    /// Differences whose signs agree / differences judged.
    pub sign_agreement: (usize, usize),
}

/// The screen (search) candidates and every promotion level.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Promotion {
    /// Screen candidates (study fidelity, the search's beds): vector and mean objective.
    pub screen: Vec<LevelDesign>,
    pub levels: Vec<Level>,
    /// The best of the last level.
    pub final_best: Vec<f64>,
    /// The finest level's fidelity.
    pub finest: FidelitySection,
}

/// Kendall's τ_a of two rankings' values (pairs tied in either count as neither).
pub fn kendall_tau(a: &[f64], b: &[f64]) -> Option<f64> {
    let n = a.len().min(b.len());
    if n < 2 {
        return None;
    }
    let mut s = 0.0;
    for i in 0..n {
        for j in i + 1..n {
            s += ((a[i] - a[j]) * (b[i] - b[j])).signum()
                * f64::from(u8::from(a[i] != a[j] && b[i] != b[j]));
        }
    }
    Some(s / (n * (n - 1) / 2) as f64)
}

fn mean(v: &[Option<f64>]) -> Option<f64> {
    let f: Vec<f64> = v.iter().flatten().copied().collect();
    (!f.is_empty()).then(|| f.iter().sum::<f64>() / f.len() as f64)
}

fn diff(a: &LevelDesign, b: &LevelDesign, tau: &Scatter) -> Option<PairedGain> {
    let beds: Vec<BedPair> = (0..a.objective.len().min(b.objective.len()))
        .filter_map(|k| {
            let ((x, sx), (y, sy)) = (a.bed(k)?, b.bed(k)?);
            Some(BedPair {
                a: x,
                se_a: sx,
                b: y,
                se_b: sy,
            })
        })
        .collect();
    paired_gain(&beds, tau)
}

/// The screen candidates: the incumbent `best`, then the evaluated feasible designs by mean objective
/// over their beds (ties: earlier first), `k` in all, each with its bed values.
fn screen(history: &History, best: usize, k: usize) -> Vec<LevelDesign> {
    let mut order: Vec<(f64, usize)> = history
        .records
        .iter()
        .enumerate()
        .filter(|(i, r)| *i != best && r.evaluated && r.proposer != Proposer::Replicate)
        .filter_map(|(i, r)| {
            let o = r.mean_outcome();
            o.is_feasible()
                .then(|| (o.objective().unwrap_or(f64::NAN), i))
        })
        .collect();
    order.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    std::iter::once(best)
        .chain(order.into_iter().map(|p| p.1))
        .take(k)
        .map(|i| {
            let r = &history.records[i];
            let outs: Vec<_> = (0..r.bed_count()).filter_map(|b| r.bed(b)).collect();
            let objective: Vec<Option<f64>> = outs.iter().map(|o| o.objective()).collect();
            LevelDesign {
                x: r.x.clone(),
                mean: r.mean_outcome().objective(),
                std_error: outs.iter().map(|o| Some(o.objective_se())).collect(),
                feasible: outs.iter().map(|o| o.is_feasible()).collect(),
                objective,
            }
        })
        .collect()
}

/// Runs the `[[promote]]` levels from the search's history (incumbent `best`); rows appended with role
/// "promote".
pub fn promote(
    ev: &StudyEvaluator,
    history: &History,
    best: usize,
    rows: &mut Vec<EvaluationRow>,
) -> anyhow::Result<Option<Promotion>> {
    let plan = ev.plan;
    let levels = &plan.study.promote;
    if levels.is_empty() {
        return Ok(None);
    }
    let paths = plan.study.promote_fidelity_paths(&plan.file)?;
    let tau = history.scatter.unwrap_or_else(Scatter::none);
    let mut prev = screen(history, best, levels[0].candidates as usize);
    let screen_designs = prev.clone();
    let mut prev_tau = tau;
    let mut out = Vec::new();
    let mut finest = plan.fidelity.clone();
    for (li, (lvl, path)) in levels.iter().zip(&paths).enumerate() {
        let fidelity = FidelityFile::load(path)?.fidelity;
        let cands: Vec<&LevelDesign> = prev.iter().take(lvl.candidates as usize).collect();
        let mut reqs = Vec::new();
        for d in &cands {
            for &seed in &lvl.seeds {
                let mut r = plan.request_at(&d.x, seed);
                r.fidelity = fidelity.clone();
                reqs.push(r);
            }
        }
        let mut res = ev.summaries(&reqs).into_iter();
        let mut designs = Vec::new();
        for d in &cands {
            let mut ld = LevelDesign {
                x: d.x.clone(),
                objective: vec![],
                std_error: vec![],
                feasible: vec![],
                mean: None,
            };
            for &seed in &lvl.seeds {
                let s = res.next().expect("one result per request").map_err(stop)?;
                let o = plan.outcome(&s);
                ld.objective.push(o.objective());
                ld.std_error
                    .push(objective_std_error(&plan.study.objective, &s));
                ld.feasible.push(o.is_feasible());
                rows.push(EvaluationRow {
                    n: 0,
                    role: "promote".into(),
                    label: format!("level{}", li + 1),
                    stage: 0,
                    seed,
                    x: d.x.clone(),
                    evaluated: true,
                    objective: o.objective(),
                    feasible: o.is_feasible(),
                    failure: s.failure.clone(),
                    summary: Some(s),
                });
            }
            ld.mean = mean(&ld.objective);
            designs.push(ld);
        }
        let mut ranking: Vec<usize> = (0..designs.len()).collect();
        let key = |d: &LevelDesign| {
            (
                d.feasible.iter().all(|f| *f),
                d.mean.unwrap_or(f64::NEG_INFINITY),
            )
        };
        ranking.sort_by(|&a, &b| {
            let (ka, kb) = (key(&designs[a]), key(&designs[b]));
            kb.0.cmp(&ka.0).then(kb.1.total_cmp(&ka.1)).then(a.cmp(&b))
        });
        let m = |v: &[&LevelDesign]| -> Vec<f64> {
            v.iter().map(|d| d.mean.unwrap_or(f64::NAN)).collect()
        };
        let kendall = kendall_tau(&m(&cands), &m(&designs.iter().collect::<Vec<_>>()));
        let none = Scatter::none();
        let differences: Vec<LevelDifference> = (1..designs.len())
            .map(|j| {
                let previous = diff(cands[j], cands[0], &prev_tau);
                let this = diff(&designs[j], &designs[0], &none);
                LevelDifference {
                    design: j,
                    signs_agree: previous
                        .zip(this)
                        .map(|(p, t)| p.mean.signum() == t.mean.signum()),
                    previous,
                    this,
                }
            })
            .collect();
        let judged = differences
            .iter()
            .filter(|d| d.signs_agree.is_some())
            .count();
        let agree = differences
            .iter()
            .filter(|d| d.signs_agree == Some(true))
            .count();
        prev = ranking.iter().map(|&i| designs[i].clone()).collect();
        prev_tau = none;
        finest = fidelity.clone();
        out.push(Level {
            fidelity: fidelity.name.clone(),
            seeds: lvl.seeds.clone(),
            designs,
            ranking,
            kendall_tau: kendall,
            differences,
            sign_agreement: (agree, judged),
        });
    }
    Ok(Some(Promotion {
        screen: screen_designs,
        final_best: prev[0].x.clone(),
        levels: out,
        finest,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kendall_tau_by_hand() {
        // Same order: 1; reversed: −1; one swap of three (pairs: 3, one discordant): (2 − 1)/3.
        assert_eq!(
            kendall_tau(&[3.0, 2.0, 1.0], &[30.0, 20.0, 10.0]),
            Some(1.0)
        );
        assert_eq!(kendall_tau(&[3.0, 2.0, 1.0], &[1.0, 2.0, 3.0]), Some(-1.0));
        let t = kendall_tau(&[3.0, 2.0, 1.0], &[2.0, 3.0, 1.0]).unwrap();
        assert!((t - 1.0 / 3.0).abs() < 1e-12);
        assert_eq!(kendall_tau(&[1.0], &[1.0]), None);
    }
}
