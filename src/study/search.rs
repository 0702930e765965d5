//! The design search of a study (docs/design.md §8–9), as `mbopt search` runs it: (1) both anchors (the
//! literature and modified design files) on the study seed and on every spread seed (the pooled sample
//! standard deviation over those seeds is the seed spread σ, reported); (2) the optimizer
//! (`crate::optimize::search`) with the `[search]` noise settings: every design's k-th bed is the same seed
//! (bed 0 the study seed), candidates compared with the incumbent over shared beds, only resolved gains
//! accepted, the design-to-design scatter from jittered replicates; (3) the optional `[[promote]]` levels
//! (`super::promote`); (4) the final best on the spread seeds, so best, literature and modified are compared
//! on fresh beds (the verdict, `super::verdict`); (5) the finest level's verification (`super::verify`:
//! `[verify]`, else the last promotion level).
//!
//! Anchors in variable space: both published designs share Table 1's γ0, θ0, Δθ, q and Δh. With
//! `base = "modified"` the literature anchor takes the modified profile's tip-ellipse semi-axes from their
//! through-C defaults (`default_semi_axes`), which is what the modified design file itself uses, so with the
//! default files the two anchors are the same point of the search space; the optimizer then gets that point
//! once, and the literature design is still evaluated as itself (its own profile) as a reference. With
//! `base = "family"` (the profile family, `crate::geometry::family`) each anchor is its own point
//! (`DesignFile::family_point`: turning point, tip shape and tip extents differ) and `design_at` of its
//! vector draws its profile; `super::anchors` gives a vector's distance to either anchor per variable.

use super::anchors::{distance_to_literature, distance_to_modified, VariableDistance};
use super::evaluator::{history_rows, EvaluationRow, StudyEvaluator};
use super::plan::StudyPlan;
use super::promote::{promote, Promotion};
use super::stats::{pooled_std, sample_std, Stat};
use super::verdict::Verdict;
use super::verify::{verify, Verification};
use crate::config::design::DesignFile;
use crate::config::fidelity::FidelitySection;
use crate::config::study::StudyFile;
use crate::objective::objective_std_error;
use crate::optimize::{EvalError, History, NoiseSettings, Outcome, PairedGain, Proposer, Scatter};
use crate::pipeline::{EvalRequest, Provenance};
use serde::{Deserialize, Serialize};

/// Anchor reference evaluations: objective per seed (study seed first, then the spread seeds).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct AnchorStats {
    pub name: String,
    pub x: Vec<f64>,
    pub seeds: Vec<u64>,
    pub objective: Vec<Option<f64>>,
    /// Outcome on the study seed.
    pub outcome: Outcome,
    /// Standard error of the study-seed objective within its one evaluation (tracer counting and slabs).
    pub std_error: Option<f64>,
    /// Standard error of the objective per seed (aligned with `seeds`).
    #[serde(default)]
    pub std_errors: Vec<Option<f64>>,
    /// Mean and sample std of the objective over the fresh (spread) seeds.
    /// (`None` when no fresh seed gave an objective).
    pub fresh_mean: Option<f64>,
    pub fresh_std: f64,
}

/// A resolved gain: the search's incumbent moved to a new design.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Improvement {
    /// Search record number (1-based, in proposal order) of the new incumbent.
    pub evaluation: usize,
    /// Its mean objective over the beds it was evaluated on.
    pub objective: f64,
    /// Paired gain over the previous incumbent on their shared beds (lower 95 % bound > 0).
    pub gain: PairedGain,
}

/// Radius, in scaled units (each variable's range = 1), of the neighbourhood of the best design whose
/// study-seed objectives measure the local scatter (`SearchReport::local_scatter`).
pub const LOCAL_RADIUS: f64 = 0.05;

/// Sample spread of the study-seed objective over the evaluated designs within [`LOCAL_RADIUS`] of the
/// best one (itself included; `None` below three). On one bed a sub-degree change of the surface still
/// changes the particle trajectories, so this design-to-design scatter can exceed the seed spread at
/// the anchors: a gain smaller than it is noise, common random numbers or not.
pub fn local_scatter(history: &History, best: usize) -> Option<Stat> {
    let b = &history.records[best];
    let v: Vec<f64> = history
        .records
        .iter()
        .filter(|r| r.evaluated && r.stage == b.stage && r.proposer != Proposer::Replicate)
        .filter(|r| {
            r.u.iter()
                .zip(&b.u)
                .map(|(p, q)| (p - q).powi(2))
                .sum::<f64>()
                .sqrt()
                <= LOCAL_RADIUS
        })
        .filter_map(|r| r.outcome.objective())
        .collect();
    if v.len() < 3 {
        return None;
    }
    Stat::of(&v)
}

/// Everything `mbopt search` reports.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct SearchReport {
    pub provenance: Provenance,
    pub study_file: String,
    pub study: StudyFile,
    pub fidelity: FidelitySection,
    pub variables: Vec<String>,
    pub backend: String,
    /// Where the evaluations ran (`local`, `slurm`); never changes a result.
    #[serde(default)]
    pub executor: String,
    /// Pooled sample std of the objective over the anchors' seeds (study seed + spread seeds).
    pub seed_spread: f64,
    /// Design-to-design scatter on the study seed's bed, from the replicates (`[search]`).
    #[serde(default)]
    pub scatter: Option<Scatter>,
    /// Seeds of the comparison beds 0, 1, … (`[search]`).
    #[serde(default)]
    pub bed_seeds: Vec<u64>,
    /// Best − modified and best − literature at the finest level compared (the verification if the study
    /// has one, else `screen_verdict`), with the detectable difference.
    #[serde(default)]
    pub verdict: Option<Verdict>,
    /// The same over the fresh (spread) seeds at the study fidelity.
    #[serde(default)]
    pub screen_verdict: Option<Verdict>,
    /// `[[promote]]`: the levels and the final best.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub promotion: Option<Promotion>,
    pub literature: AnchorStats,
    pub modified: AnchorStats,
    pub result: crate::optimize::SearchResult,
    pub best_x: Option<Vec<f64>>,
    /// Where the best design lies relative to each published design, per variable (`super::anchors`).
    #[serde(default)]
    pub best_minus_modified_x: Vec<VariableDistance>,
    #[serde(default)]
    pub best_minus_literature_x: Vec<VariableDistance>,
    pub best_outcome: Option<Outcome>,
    /// Standard error of the best design's study-seed objective within its one evaluation.
    pub best_std_error: Option<f64>,
    /// Best design on the spread seeds: objective per seed, mean, sample std.
    pub best_fresh: Vec<Option<f64>>,
    /// Standard error of each of `best_fresh`.
    #[serde(default)]
    pub best_fresh_se: Vec<Option<f64>>,
    pub best_fresh_mean: Option<f64>,
    pub best_fresh_std: f64,
    /// Best − modified on fresh seeds, and whether that exceeds the seed spread while feasible.
    pub gain_fresh_over_modified: Option<f64>,
    pub beats_modified_by_more_than_spread: bool,
    /// Best − modified paired by fresh seed (the same bed under both designs: common random numbers), with
    /// whether it differs from zero at 95 % confidence (Student's t; needs two fresh seeds or more).
    #[serde(default)]
    pub paired_gain_fresh: Option<Stat>,
    /// `[verify]`: best and both anchors at the finer fidelity.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub verification: Option<Verification>,
    /// Study-seed objective scatter around the best design ([`local_scatter`]).
    #[serde(default)]
    pub local_scatter: Option<Stat>,
    pub improvements: Vec<Improvement>,
    /// Best feasible objective after each search evaluation.
    pub convergence: Vec<(usize, f64)>,
    pub history: History,
    pub rows: Vec<EvaluationRow>,
    /// Evaluations computed in this run / read from the cache.
    pub computed: usize,
    pub from_cache: usize,
    /// Evaluations recomputed because the cache held them only from another engine version or backend.
    pub stale: usize,
    pub wall_s: f64,
}

pub(crate) fn mean(v: &[f64]) -> Option<f64> {
    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
}

pub(crate) fn stop(e: EvalError) -> anyhow::Error {
    anyhow::anyhow!("{e}; rerun the same command to resume from the cache")
}

/// Reference anchors: (name, design file as evaluated, vector). The anchor of the base profile kind is
/// the base with its vector applied (so its request is the one the optimizer sends); the other is its
/// design file as itself.
pub fn anchors(plan: &StudyPlan) -> Vec<(String, DesignFile, Vec<f64>)> {
    let base_kind = plan.base.profile.kind;
    [
        ("literature", &plan.literature),
        ("modified", &plan.modified),
    ]
    .into_iter()
    .map(|(n, d)| {
        let x = plan.vector_of(d);
        let file = if d.profile.kind == base_kind {
            plan.design_at(&x, &plan.study.study.name)
        } else {
            d.clone()
        };
        (n.to_string(), file, x)
    })
    .collect()
}

/// Evaluates both anchors on the study seed and the spread seeds.
pub fn anchor_stats(ev: &StudyEvaluator) -> anyhow::Result<(Vec<AnchorStats>, Vec<EvaluationRow>)> {
    let plan = ev.plan;
    let st = &plan.study.study;
    let mut seeds = vec![st.seed];
    seeds.extend(st.spread_seeds.iter().copied());
    let an = anchors(plan);
    let reqs: Vec<EvalRequest> = an
        .iter()
        .flat_map(|(_, d, _)| seeds.iter().map(|&s| plan.request(d.clone(), s)))
        .collect();
    let res = ev.summaries(&reqs);
    let mut stats = Vec::new();
    let mut rows = Vec::new();
    let mut it = res.into_iter();
    for (name, _, x) in an {
        let mut obj = Vec::new();
        let mut std_errors = Vec::new();
        let mut outcome = None;
        let mut std_error = None;
        for &seed in &seeds {
            let s = it.next().expect("one result per request").map_err(stop)?;
            let o = plan.outcome(&s);
            std_errors.push(objective_std_error(&plan.study.objective, &s));
            if seed == st.seed && outcome.is_none() {
                outcome = Some(o.clone());
                std_error = objective_std_error(&plan.study.objective, &s);
            }
            obj.push(o.objective());
            rows.push(EvaluationRow {
                n: 0,
                role: "reference".into(),
                label: name.clone(),
                stage: 0,
                seed,
                x: x.clone(),
                evaluated: true,
                objective: o.objective(),
                feasible: o.is_feasible(),
                failure: s.failure.clone(),
                summary: Some(s),
            });
        }
        let fresh: Vec<f64> = obj[1..].iter().flatten().copied().collect();
        stats.push(AnchorStats {
            name,
            x,
            seeds: seeds.clone(),
            objective: obj,
            outcome: outcome.expect("study seed evaluated"),
            std_error,
            std_errors,
            fresh_mean: mean(&fresh),
            fresh_std: sample_std(&fresh),
        });
    }
    Ok((stats, rows))
}

/// Runs the whole search of a plan (see the module doc).
pub fn run_search(ev: &StudyEvaluator) -> anyhow::Result<SearchReport> {
    let t0 = std::time::Instant::now();
    let plan = ev.plan;
    let st = &plan.study.study;
    let (stats, mut rows) = anchor_stats(ev)?;
    let groups: Vec<Vec<f64>> = stats
        .iter()
        .map(|a| a.objective.iter().flatten().copied().collect())
        .collect();
    let spread = pooled_std(&groups);
    let mut settings = plan.settings(st.max_evaluations as usize, spread);
    // Gains are judged by the paired test over shared beds (`[search]`), not by a fixed threshold.
    let q = &plan.study.search;
    settings.trust.min_gain = 0.0;
    settings.noise = NoiseSettings {
        max_beds: q.max_beds_per_candidate as usize,
        replicates: q.noise_replicates as usize,
        jitter: q.jitter_fraction,
    };
    // Anchor vectors, base kind first, bit-identical duplicates once.
    let mut anchor_x: Vec<Vec<f64>> = Vec::new();
    let base_first = if st.base == "modified" {
        [1, 0]
    } else {
        [0, 1]
    };
    for i in base_first {
        let x = &stats[i].x;
        if !anchor_x
            .iter()
            .any(|y| y.iter().zip(x).all(|(a, b)| a.to_bits() == b.to_bits()))
        {
            anchor_x.push(x.clone());
        }
    }
    let precheck = |x: &[f64]| plan.precheck(x);
    let problem = crate::optimize::SearchProblem {
        space: &plan.space,
        evaluator: ev,
        precheck: &precheck,
        anchors: anchor_x,
    };
    let mut history = History::default();
    let result = crate::optimize::search_into(&problem, &settings, &mut history, 0)
        .map_err(|e| anyhow::anyhow!("{e}; rerun the same command to resume from the cache"))?;
    // Convergence: the incumbent's mean objective after each evaluated record; improvements: the
    // resolved gains that moved it.
    let mut convergence = Vec::new();
    let mut k = 0;
    for r in history.records.iter().filter(|r| r.evaluated) {
        k += 1;
        if let Some(i) = r.incumbent {
            let o = history.records[i].mean_outcome();
            if o.is_feasible() {
                convergence.push((k, o.objective().unwrap_or(f64::NAN)));
            }
        }
    }
    let improvements: Vec<Improvement> = history
        .comparisons
        .iter()
        .filter(|c| c.accepted)
        .map(|c| Improvement {
            evaluation: c.candidate + 1,
            objective: history.records[c.candidate]
                .mean_outcome()
                .objective()
                .unwrap_or(f64::NAN),
            gain: c.gain,
        })
        .collect();
    rows.extend(history_rows(ev, &history, "search")?);
    let promotion = match result.best {
        Some(b) => promote(ev, &history, b, &mut rows)?,
        None => None,
    };
    // The final best: the last promotion level's, else the search's incumbent.
    let best_rec = match &promotion {
        Some(p) => history.records.iter().position(|r| r.x == p.final_best),
        None => result.best,
    };
    let best_x = best_rec.map(|i| history.records[i].x.clone());
    let best_outcome = best_rec.map(|i| history.records[i].mean_outcome());
    let best_std_error = best_x.as_ref().and_then(|x| {
        let s = ev.cached_summary(&plan.request_at(x, ev.seed))?;
        objective_std_error(&plan.study.objective, &s)
    });
    let local_scatter = best_rec.and_then(|i| local_scatter(&history, i));
    let mut best_fresh = Vec::new();
    let mut best_fresh_se = Vec::new();
    if let Some(x) = &best_x {
        let reqs: Vec<EvalRequest> = st
            .spread_seeds
            .iter()
            .map(|&s| plan.request_at(x, s))
            .collect();
        for (s, r) in st.spread_seeds.iter().zip(ev.summaries(&reqs)) {
            let sum = r.map_err(stop)?;
            let o = plan.outcome(&sum);
            best_fresh.push(o.objective());
            best_fresh_se.push(objective_std_error(&plan.study.objective, &sum));
            rows.push(EvaluationRow {
                n: 0,
                role: "final".into(),
                label: "best".into(),
                stage: 0,
                seed: *s,
                x: x.clone(),
                evaluated: true,
                objective: o.objective(),
                feasible: o.is_feasible(),
                failure: sum.failure.clone(),
                summary: Some(sum),
            });
        }
    }
    let fresh: Vec<f64> = best_fresh.iter().flatten().copied().collect();
    let best_fresh_mean = mean(&fresh);
    let gain = best_fresh_mean.zip(stats[1].fresh_mean).map(|(b, m)| b - m);
    // stats[1].objective: study seed first, then the spread seeds, aligned with `best_fresh`.
    let paired_gain_fresh = Stat::paired(&best_fresh, stats[1].objective.get(1..).unwrap_or(&[]));
    let with_se = |v: &[Option<f64>], e: &[Option<f64>]| -> Vec<Option<(f64, f64)>> {
        v.iter()
            .zip(e)
            .map(|(v, e)| v.map(|v| (v, e.unwrap_or(0.0))))
            .collect()
    };
    let scatter = history.scatter;
    let screen_verdict = best_x.as_ref().map(|x| {
        let fresh = |a: &AnchorStats| with_se(&a.objective[1..], &a.std_errors[1..]);
        Verdict::of(
            &plan.fidelity.name,
            &st.spread_seeds,
            &with_se(&best_fresh, &best_fresh_se),
            &fresh(&stats[1]),
            &fresh(&stats[0]),
            scatter.unwrap_or_else(Scatter::none),
            x.iter()
                .zip(&stats[1].x)
                .all(|(a, b)| a.to_bits() == b.to_bits()),
        )
    });
    let bed_seeds: Vec<u64> = (0..settings.noise.max_beds)
        .map(|k| ev.bed_seed(k))
        .collect();
    // The finest level: `[verify]`, else the last promotion level.
    let finest = match (&plan.verify_fidelity, &plan.study.verify, &promotion) {
        (Some(f), Some(v), _) => Some((f.clone(), v.seeds.clone())),
        (_, _, Some(p)) => Some((
            p.finest.clone(),
            plan.study
                .promote
                .last()
                .map(|l| l.seeds.clone())
                .unwrap_or_default(),
        )),
        _ => None,
    };
    let verification = match (&finest, &best_x) {
        (Some((fidelity, seeds)), Some(x)) => Some(verify(ev, fidelity, seeds, x, &mut rows)?),
        _ => None,
    };
    let verdict = verification
        .as_ref()
        .and_then(|v| v.verdict.clone())
        .or_else(|| screen_verdict.clone());
    for (i, r) in rows.iter_mut().enumerate() {
        r.n = i + 1;
    }
    let state = ev.state();
    let mut stats = stats.into_iter();
    let literature = stats.next().expect("two anchors");
    let modified = stats.next().expect("two anchors");
    Ok(SearchReport {
        provenance: Provenance::current(),
        study_file: plan.file.display().to_string(),
        study: plan.study.clone(),
        fidelity: plan.fidelity.clone(),
        variables: plan.names(),
        backend: ev.backend_name().into(),
        executor: ev.executor_name().into(),
        seed_spread: spread,
        scatter,
        bed_seeds,
        verdict,
        screen_verdict,
        promotion,
        literature,
        modified,
        beats_modified_by_more_than_spread: result.best_feasible
            && gain.is_some_and(|g| g > spread),
        gain_fresh_over_modified: gain,
        paired_gain_fresh,
        verification,
        local_scatter,
        best_fresh_std: sample_std(&fresh),
        best_fresh_mean,
        best_fresh,
        best_fresh_se,
        best_minus_modified_x: best_x
            .as_deref()
            .map(|x| distance_to_modified(plan, x))
            .unwrap_or_default(),
        best_minus_literature_x: best_x
            .as_deref()
            .map(|x| distance_to_literature(plan, x))
            .unwrap_or_default(),
        best_x,
        best_outcome,
        best_std_error,
        result,
        improvements,
        convergence,
        history,
        rows,
        computed: state.computed,
        from_cache: state.cached,
        stale: state.stale,
        wall_s: t0.elapsed().as_secs_f64(),
    })
}

#[cfg(test)]
mod local_scatter_tests {
    use super::*;
    use crate::optimize::{Outcome, Proposer, Record};

    fn rec(u: [f64; 2], f: Option<f64>, evaluated: bool) -> Record {
        Record {
            x: u.to_vec(),
            u: u.to_vec(),
            outcome: match f {
                Some(objective) => Outcome::Evaluated {
                    objective,
                    constraints: vec![],
                    objective_se: None,
                },
                None => Outcome::Failed { reason: "x".into() },
            },
            evaluated,
            proposer: Proposer::Anchor,
            stage: 0,
            beds: vec![],
            incumbent: None,
        }
    }

    /// The scatter is the sample std of the objectives within LOCAL_RADIUS of the best (best included),
    /// leaving out designs farther away, failed ones and pre-check rejections; None below three values.
    #[test]
    fn local_scatter_takes_the_neighbourhood_of_the_best() {
        let h = History {
            records: vec![
                rec([0.5, 0.5], Some(2.0), true),
                rec([0.52, 0.5], Some(1.8), true),
                rec([0.5, 0.53], Some(1.9), true),
                rec([0.6, 0.5], Some(0.0), true),   // 0.1 away: out
                rec([0.5, 0.51], None, true),       // failed: no objective
                rec([0.51, 0.5], Some(9.0), false), // never evaluated
            ],
            ..Default::default()
        };
        let s = local_scatter(&h, 0).unwrap();
        assert_eq!(s.n, 3);
        assert!((s.mean - 1.9).abs() < 1e-12);
        assert!((s.std - 0.1).abs() < 1e-12, "{}", s.std);
        let few = History {
            records: h.records[..2].to_vec(),
            ..Default::default()
        };
        assert!(local_scatter(&few, 0).is_none());
    }
}
