//! The fidelity study (docs/design.md §10): the literature and modified designs ploughed at every `[[level]]`
//! with that level's seeds (each seed its own settled bed, shared by both designs: common random numbers,
//! so the modified − literature difference Δ is paired); every catalogue metric as mean ± seed spread, its
//! error against the reference (last) level, whether the level ranks the two designs as the reference does,
//! and the cost of one evaluation (moving particle-steps and ploughing wall time).

use super::stats::Stat;
use crate::config::design::DesignFile;
use crate::config::fidelity::{self, FidelitySection};
use crate::config::fidelity_study::FidelityStudyFile;
use crate::objective::catalogue::{INVERSION_CENTRE, INVERSION_LEFT};
use crate::objective::CATALOGUE;
use crate::pipeline::EvalRequest;
use crate::store::Evaluations;
use anyhow::{Context, Result};
use serde::Serialize;
use std::collections::BTreeMap;

/// One evaluation of the study.
#[derive(Clone, Debug, Serialize)]
pub struct Row {
    pub level: String,
    pub seed: u64,
    pub design: String,
    pub particles: usize,
    /// Ploughing wall time of the evaluation (every speed, metrics and stress included; bed excluded) [s].
    pub wall_s: f64,
    /// Moving particle-steps of the evaluation (Σ over speeds of active particles × steps): a cost measure
    /// that, unlike wall time, does not depend on what else the machine was doing.
    pub particle_steps: u64,
    /// Time to prepare the bed when this evaluation prepared it (once per level and seed) [s].
    pub bed_prepare_s: Option<f64>,
    pub request_key: String,
    pub values: BTreeMap<String, f64>,
    /// Standard errors within the evaluation of the metrics that have one.
    pub std_errors: BTreeMap<String, f64>,
    /// Tracers (top + bottom) behind each inversion index, the fewest over the speeds.
    pub tracers: BTreeMap<String, usize>,
}

/// One metric at one level.
#[derive(Clone, Debug, Serialize)]
pub struct MetricAtLevel {
    pub literature: Option<Stat>,
    pub modified: Option<Stat>,
    /// Paired modified − literature over the level's seeds.
    pub delta: Option<Stat>,
    /// (level mean − reference mean) / |reference mean| [%].
    pub error_literature_pct: Option<f64>,
    pub error_modified_pct: Option<f64>,
    /// sign(Δ) equals the reference's sign(Δ).
    pub ranks_as_reference: Option<bool>,
    /// 95 % confidence interval of Δ [low, high] (paired seeds, Student's t; `None` for one seed).
    pub delta_ci95: Option<[f64; 2]>,
    /// Δ differs from zero at 95 % confidence (paired seeds, Student's t): the interval excludes zero.
    pub delta_resolved: Option<bool>,
    /// Root-mean-square standard error of one evaluation of each design (within-evaluation noise: tracer
    /// counting and slabs for inversion, batch means for forces), beside the seed spread.
    pub eval_std_error_literature: Option<f64>,
    pub eval_std_error_modified: Option<f64>,
    /// Mean tracer count of one evaluation of each design (inversion indices only).
    pub eval_tracers_literature: Option<f64>,
    pub eval_tracers_modified: Option<f64>,
}

/// One level's cost and metrics.
#[derive(Clone, Debug, Serialize)]
pub struct LevelSummary {
    pub level: String,
    pub fidelity: FidelitySection,
    pub seeds: Vec<u64>,
    pub particles: usize,
    /// Mean ploughing wall time of one evaluation [s].
    pub wall_s_per_evaluation: f64,
    /// Reference wall time / this level's.
    pub speedup_vs_reference: f64,
    /// Mean moving particle-steps of one evaluation, and the reference's over this level's.
    pub particle_steps_per_evaluation: f64,
    pub particle_steps_ratio_vs_reference: f64,
    pub bed_prepare_s: Option<f64>,
    /// This level is the study's reference.
    pub is_reference: bool,
    pub metrics: BTreeMap<String, MetricAtLevel>,
}

/// Summaries of every level from the rows, errors against the study's reference level (by default the last).
pub fn summarise(study: &FidelityStudyFile, rows: &[Row]) -> Result<Vec<LevelSummary>> {
    let stat = |level: &str, design: &str, key: &str| {
        let v: Vec<f64> = rows
            .iter()
            .filter(|r| r.level == level && r.design == design)
            .filter_map(|r| r.values.get(key).copied())
            .collect();
        Stat::of(&v)
    };
    let sections: Vec<FidelitySection> = study
        .level
        .iter()
        .map(|l| fidelity::resolve(&l.fidelity).map(|f| f.fidelity))
        .collect::<Result<_, _>>()?;
    let paired = |level: &str, key: &str| {
        let seeds = study
            .level
            .iter()
            .zip(&sections)
            .find(|(_, f)| f.name == level)
            .map(|(l, _)| l.seeds.clone())
            .unwrap_or_default();
        let v: Vec<f64> = seeds
            .iter()
            .filter_map(|s| {
                let get = |d: &str| {
                    rows.iter()
                        .find(|r| r.level == level && r.seed == *s && r.design == d)
                        .and_then(|r| r.values.get(key).copied())
                };
                Some(get("modified")? - get("literature")?)
            })
            .collect();
        Stat::of(&v)
    };
    let rms_se = |level: &str, design: &str, key: &str| {
        let v: Vec<f64> = rows
            .iter()
            .filter(|r| r.level == level && r.design == design)
            .filter_map(|r| r.std_errors.get(key).copied())
            .collect();
        (!v.is_empty()).then(|| (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt())
    };
    let mean_tracers = |level: &str, design: &str, key: &str| {
        let v: Vec<f64> = rows
            .iter()
            .filter(|r| r.level == level && r.design == design)
            .filter_map(|r| r.tracers.get(key).map(|&n| n as f64))
            .collect();
        (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
    };
    let last = &sections
        .last()
        .context("a fidelity study needs at least one level")?
        .name;
    let reference = study.fidelity_study.reference.as_ref().unwrap_or(last);
    // Mean over a level's evaluations of one cost measure.
    let level_mean = |level: &str, cost: fn(&Row) -> f64| {
        let v: Vec<f64> = rows.iter().filter(|r| r.level == level).map(cost).collect();
        v.iter().sum::<f64>() / v.len().max(1) as f64
    };
    let wall = |level: &str| level_mean(level, |r| r.wall_s);
    let psteps = |level: &str| level_mean(level, |r| r.particle_steps as f64);
    let ref_wall = wall(reference);
    let ref_psteps = psteps(reference);
    let err = |x: Option<Stat>, r: Option<Stat>| match (x, r) {
        (Some(x), Some(r)) if r.mean != 0.0 => Some(100.0 * (x.mean - r.mean) / r.mean.abs()),
        _ => None,
    };
    let mut out = Vec::new();
    for (l, section) in study.level.iter().zip(&sections) {
        let name = &section.name;
        let mut metrics = BTreeMap::new();
        for m in &CATALOGUE {
            let (lit, md, delta) = (
                stat(name, "literature", m.key),
                stat(name, "modified", m.key),
                paired(name, m.key),
            );
            let ref_delta = paired(reference, m.key);
            metrics.insert(
                m.key.to_string(),
                MetricAtLevel {
                    literature: lit,
                    modified: md,
                    delta,
                    error_literature_pct: err(lit, stat(reference, "literature", m.key)),
                    error_modified_pct: err(md, stat(reference, "modified", m.key)),
                    ranks_as_reference: match (delta, ref_delta) {
                        (Some(d), Some(r)) => Some(d.mean.signum() == r.mean.signum()),
                        _ => None,
                    },
                    delta_ci95: delta.and_then(|d| d.ci95()),
                    delta_resolved: delta.and_then(|d| d.resolved()),
                    eval_std_error_literature: rms_se(name, "literature", m.key),
                    eval_std_error_modified: rms_se(name, "modified", m.key),
                    eval_tracers_literature: mean_tracers(name, "literature", m.key),
                    eval_tracers_modified: mean_tracers(name, "modified", m.key),
                },
            );
        }
        let level_rows: Vec<&Row> = rows.iter().filter(|r| &r.level == name).collect();
        let preps: Vec<f64> = level_rows.iter().filter_map(|r| r.bed_prepare_s).collect();
        out.push(LevelSummary {
            level: name.clone(),
            fidelity: section.clone(),
            seeds: l.seeds.clone(),
            particles: level_rows.first().map_or(0, |r| r.particles),
            wall_s_per_evaluation: wall(name),
            speedup_vs_reference: ref_wall / wall(name),
            particle_steps_per_evaluation: psteps(name),
            particle_steps_ratio_vs_reference: ref_psteps / psteps(name),
            bed_prepare_s: (!preps.is_empty())
                .then(|| preps.iter().sum::<f64>() / preps.len() as f64),
            is_reference: name == reference,
            metrics,
        });
    }
    Ok(out)
}

/// (level name, seed, design, request) of every evaluation of a study.
type Job = (String, u64, &'static str, EvalRequest);

fn jobs(study: &FidelityStudyFile) -> Result<Vec<Job>> {
    let s = &study.fidelity_study;
    let designs = [
        ("literature", &s.literature_design),
        ("modified", &s.modified_design),
    ];
    let mut jobs = Vec::new();
    for l in &study.level {
        let name = fidelity::resolve(&l.fidelity)?.fidelity.name;
        for &seed in &l.seeds {
            for (d, path) in designs {
                let req = EvalRequest::from_files(
                    path,
                    &s.speeds_m_s,
                    &l.fidelity,
                    s.soil.as_deref(),
                    seed,
                )?;
                jobs.push((name.clone(), seed, d, req));
            }
        }
    }
    Ok(jobs)
}

/// Every request of a fidelity study, in the order [`run_fidelity`] evaluates them.
pub fn requests(study: &FidelityStudyFile) -> Result<Vec<EvalRequest>> {
    Ok(jobs(study)?.into_iter().map(|j| j.3).collect())
}

/// Every evaluation of a fidelity study through `evaluations` (cached per speed, so an interrupted study
/// resumes); `progress(label, fraction of the study)`. Returns the rows and how many speed runs the cache
/// answered.
pub fn run_fidelity(
    study: &FidelityStudyFile,
    evaluations: &Evaluations,
    progress: &mut dyn FnMut(&str, f64),
) -> Result<(Vec<Row>, usize)> {
    let jobs = jobs(study)?;
    let mut rows = Vec::new();
    let mut cached = 0;
    let n = jobs.len() as f64;
    for (i, (level, seed, design, req)) in jobs.into_iter().enumerate() {
        let label = format!("{level} seed {seed} {design}");
        let answer = evaluations.evaluate(&req, &mut |stage, f| {
            progress(&format!("{label}: {stage}"), (i as f64 + f) / n)
        })?;
        cached += answer.cached;
        let r = answer
            .result
            .map_err(|reason| anyhow::anyhow!("{label}: the evaluation failed: {reason}"))?;
        let values = CATALOGUE
            .iter()
            .filter_map(|m| m.of(&r.speeds).map(|v| (m.key.to_string(), v)))
            .collect();
        let std_errors = CATALOGUE
            .iter()
            .filter_map(|m| m.std_error_of(&r.speeds).map(|v| (m.key.to_string(), v)))
            .collect();
        let summary = crate::objective::EvalSummary::of(&r);
        let tracers = [INVERSION_LEFT, INVERSION_CENTRE]
            .into_iter()
            .filter_map(|k| Some((k.to_string(), summary.tracers(k)?)))
            .collect();
        rows.push(Row {
            tracers,
            level,
            seed,
            design: design.into(),
            particles: r.particles,
            wall_s: r.speeds.iter().map(|x| x.wall_s).sum(),
            particle_steps: r.speeds.iter().map(|x| x.cost.moving_particle_steps).sum(),
            bed_prepare_s: (!r.bed_from_cache).then_some(r.bed_wall_s),
            request_key: r.request_key.clone(),
            values,
            std_errors,
        });
    }
    Ok((rows, cached))
}

/// The design files a study names, loaded (recorded beside the rows).
pub fn designs(study: &FidelityStudyFile) -> Result<(DesignFile, DesignFile)> {
    let s = &study.fidelity_study;
    Ok((
        DesignFile::load(&s.literature_design)
            .with_context(|| format!("{}", s.literature_design.display()))?,
        DesignFile::load(&s.modified_design)
            .with_context(|| format!("{}", s.modified_design.display()))?,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::fidelity_study::{FidelityStudySection, Level};

    fn study() -> FidelityStudyFile {
        FidelityStudyFile {
            fidelity_study: FidelityStudySection {
                name: "t".into(),
                literature_design: "l.toml".into(),
                modified_design: "m.toml".into(),
                soil: None,
                speeds_m_s: vec![1.0],
                output_dir: "o".into(),
                reference: None,
            },
            level: vec![
                Level {
                    fidelity: "tiny".into(),
                    seeds: vec![1, 2],
                },
                Level {
                    fidelity: "screening".into(),
                    seeds: vec![1, 2],
                },
            ],
        }
    }

    fn row(level: &str, seed: u64, design: &str, draft: f64, wall: f64) -> Row {
        Row {
            level: level.into(),
            seed,
            design: design.into(),
            particles: 10,
            particle_steps: (wall * 100.0) as u64,
            wall_s: wall,
            bed_prepare_s: None,
            request_key: String::new(),
            values: [("draft_total_n".to_string(), draft)].into_iter().collect(),
            std_errors: Default::default(),
            tracers: Default::default(),
        }
    }

    /// Total draft of both designs at tiny and screening, two seeds each.
    fn two_levels() -> Vec<Row> {
        vec![
            row("tiny", 1, "literature", 11.0, 1.0),
            row("tiny", 1, "modified", 10.0, 1.0),
            row("tiny", 2, "literature", 11.0, 3.0),
            row("tiny", 2, "modified", 10.5, 3.0),
            row("screening", 1, "literature", 9.0, 40.0),
            row("screening", 1, "modified", 11.0, 40.0),
            row("screening", 2, "literature", 11.0, 40.0),
            row("screening", 2, "modified", 13.2, 40.0),
        ]
    }

    #[test]
    fn stat_is_mean_and_sample_std_and_one_value_cannot_resolve() {
        let s = Stat::of(&[1.0, 2.0, 3.0]).unwrap();
        assert_eq!((s.mean, s.n), (2.0, 3));
        assert!((s.std - 1.0).abs() < 1e-15);
        assert_eq!(Stat::of(&[4.0]).unwrap().std, 0.0);
        assert_eq!(Stat::of(&[4.0]).unwrap().resolved(), None);
        assert!(Stat::of(&[]).is_none());
    }

    /// Hand-computed summary: tiny over-predicts the literature draft by 10 % and reverses the ranking, the
    /// reference resolves its Δ (paired Δ = +2, +2.2: t(0.975, 1) · SE = 12.706 · 0.1 = 1.27 < 2.1).
    #[test]
    fn summary_errors_ranking_and_cost() {
        let rows = two_levels();
        let l = summarise(&study(), &rows).unwrap();
        assert_eq!(l.len(), 2);
        assert!((l[0].wall_s_per_evaluation - 2.0).abs() < 1e-12);
        assert!((l[0].speedup_vs_reference - 20.0).abs() < 1e-12);
        assert!((l[1].speedup_vs_reference - 1.0).abs() < 1e-12);
        assert!((l[0].particle_steps_ratio_vs_reference - 20.0).abs() < 1e-12);
        let t = &l[0].metrics["draft_total_n"];
        assert!((t.error_literature_pct.unwrap() - 10.0).abs() < 1e-9);
        assert!((t.error_modified_pct.unwrap() - 100.0 * (10.25 - 12.1) / 12.1).abs() < 1e-9);
        assert_eq!(t.ranks_as_reference, Some(false));
        let d = t.delta.unwrap();
        assert!((d.mean + 0.75).abs() < 1e-12);
        let r = &l[1].metrics["draft_total_n"];
        assert_eq!(r.ranks_as_reference, Some(true));
        assert_eq!(r.delta_resolved, Some(true));
        assert_eq!(r.error_literature_pct, Some(0.0));
        // A metric no row carries has no statistics.
        assert!(l[0].metrics["inversion_left"].literature.is_none());
        let text = crate::outputs::fidelity::report(&l);
        assert!(
            text.contains("| tiny |") && text.contains("+10.0"),
            "{text}"
        );
        assert!(!l[0].is_reference && l[1].is_reference);
    }

    /// An explicit reference that is not the last level: errors and ranking are measured against it, and the
    /// finer level after it gets its own error (tiny's literature draft 11 against screening's mean of 10: the
    /// last level is 10 % below tiny's 11).
    #[test]
    fn an_explicit_reference_need_not_be_the_last_level() {
        let mut s = study();
        s.fidelity_study.reference = Some("tiny".into());
        let rows = two_levels();
        let l = summarise(&s, &rows).unwrap();
        assert!(l[0].is_reference && !l[1].is_reference);
        assert!((l[1].speedup_vs_reference - 0.05).abs() < 1e-12);
        let t = &l[1].metrics["draft_total_n"];
        assert!((t.error_literature_pct.unwrap() - 100.0 * (10.0 - 11.0) / 11.0).abs() < 1e-9);
        assert_eq!(t.ranks_as_reference, Some(false));
        assert_eq!(
            l[0].metrics["draft_total_n"].error_literature_pct,
            Some(0.0)
        );
        let text = crate::outputs::fidelity::report(&l);
        assert!(text.contains("Reference: `tiny`"), "{text}");
    }
}
