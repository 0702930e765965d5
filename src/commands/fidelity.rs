//! `mbopt fidelity`: what each fidelity level costs and how far it is from the finest level run. The literature
//! and modified designs are ploughed at every `[[level]]` of the study with that level's seeds (each seed its
//! own settled bed, shared by both designs: common random numbers, so the modified − literature difference is
//! paired); every metric is reported as mean ± seed spread with its error against the reference (last)
//! level, the ranking of the two designs is compared with the reference's, and the cost is the ploughing wall
//! time of one evaluation. Evaluations are cached per speed (shared with `mbopt reproduce`), so an
//! interrupted study resumes and a finished one re-reports in seconds.

use super::progress::Progress;
use super::reproduce::machine;
use super::simulate::request;
use super::VERSION;
use crate::config::design::DesignFile;
use crate::config::fidelity::{self, FidelitySection};
use crate::config::fidelity_study::FidelityStudyFile;
use crate::config::soil::{load_or_paper, SoilFile};
use crate::io;
use crate::plot::charts::{line_chart, LineChart, Series};
use crate::plot::panels::{panel_chart, ErrPoint, ErrSeries, Panel, PanelChart};
use crate::study::evaluation::{cached_evaluation, EvalResult};
use crate::study::stats::Stat;
use anyhow::{Context, Result};
use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

/// A metric of the fidelity table: key, label with unit, extractor (mean over the result's speeds).
pub struct MetricDef {
    pub key: &'static str,
    pub label: &'static str,
    pub get: fn(&EvalResult) -> Option<f64>,
}

fn over_speeds(
    r: &EvalResult,
    f: impl Fn(&crate::study::evaluation::SpeedResult) -> Option<f64>,
) -> Option<f64> {
    let v: Option<Vec<f64>> = r.speeds.iter().map(f).collect();
    let v = v?;
    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
}

fn draft(r: &EvalResult, k: usize) -> Option<f64> {
    over_speeds(r, |s| {
        s.metrics.bottoms.get(k).map(|b| b.force.draft.mean.abs())
    })
}

/// The metrics every fidelity study reports.
pub const METRICS: [MetricDef; 9] = [
    MetricDef {
        key: "draft_right_n",
        label: "right bottom draft [N]",
        get: |r| draft(r, 0),
    },
    MetricDef {
        key: "draft_centre_n",
        label: "centre bottom draft [N]",
        get: |r| draft(r, 1),
    },
    MetricDef {
        key: "draft_left_n",
        label: "left bottom draft [N]",
        get: |r| draft(r, 2),
    },
    MetricDef {
        key: "draft_total_n",
        label: "total draft [N]",
        get: |r| over_speeds(r, |s| Some(s.metrics.draft_total_n)),
    },
    MetricDef {
        key: "inversion_left",
        label: "left furrow inversion index [-]",
        get: |r| over_speeds(r, |s| Some(s.metrics.inversion.left.index)),
    },
    MetricDef {
        key: "inversion_centre",
        label: "centre furrow inversion index [-]",
        get: |r| over_speeds(r, |s| Some(s.metrics.inversion.centre.index)),
    },
    MetricDef {
        key: "inversion_mean",
        label: "inversion index, mean of left and centre [-]",
        get: |r| {
            over_speeds(r, |s| {
                Some(0.5 * (s.metrics.inversion.left.index + s.metrics.inversion.centre.index))
            })
        },
    },
    MetricDef {
        key: "wear_total_mm",
        label: "total Archard wear depth, 3 bottoms [mm]",
        get: |r| over_speeds(r, |s| Some(s.metrics.wear_total_mm)),
    },
    MetricDef {
        key: "stress_max_mpa",
        label: "peak von Mises, worst bottom [MPa]",
        get: |r| {
            over_speeds(r, |s| {
                s.stress
                    .iter()
                    .filter_map(|b| b.design_peak_mpa)
                    .fold(None, |m: Option<f64>, x| Some(m.map_or(x, |m| m.max(x))))
            })
        },
    },
];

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
    /// Δ differs from zero at 95 % confidence (paired seeds, Student's t).
    pub delta_resolved: Option<bool>,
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
    pub metrics: BTreeMap<String, MetricAtLevel>,
}

#[derive(Serialize)]
struct Saved<'a> {
    mbopt_version: &'a str,
    machine: String,
    load_average_start: String,
    load_average_end: String,
    study_file: String,
    study: &'a FidelityStudyFile,
    /// The inputs every evaluation shared (each row's `request_key` is the hash of its full request).
    literature_design: DesignFile,
    modified_design: DesignFile,
    soil: SoilFile,
    reference_level: &'a str,
    wall_s: f64,
    levels: &'a [LevelSummary],
    rows: &'a [Row],
}

fn loadavg() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "unknown".into())
}

/// Summaries of every level from the rows, the last level being the reference.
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
    let reference = &sections
        .last()
        .context("a fidelity study needs at least one level")?
        .name;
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
        for m in &METRICS {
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
                    delta_resolved: delta.and_then(|d| d.resolved()),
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
            metrics,
        });
    }
    Ok(out)
}

fn pm(s: Option<Stat>) -> String {
    match s {
        Some(s) if s.n > 1 => format!("{:.4} ± {:.4}", s.mean, s.std),
        Some(s) => format!("{:.4}", s.mean),
        None => "–".into(),
    }
}

fn pct(x: Option<f64>) -> String {
    x.map_or("–".into(), |x| format!("{x:+.1}"))
}

/// The report (markdown).
pub fn report(levels: &[LevelSummary]) -> String {
    let mut s = String::new();
    let Some(reference) = levels.last() else {
        return s;
    };
    let _ = writeln!(
        s,
        "Reference (finest level run): `{}`. Cost = moving particle-steps of one evaluation (active particles × \
         steps, every speed: independent of what else the machine ran) and its ploughing wall time (metrics and \
         stress included; bed preparation, once per seed, listed apart). \
         Spread = sample standard deviation over seeds (each seed its own bed). Δ = modified − literature, \
         paired by seed; \"resolved\" = Δ differs from zero at 95 % confidence (Student's t over the paired \
         seeds; a level with one seed cannot resolve).\n",
        reference.level
    );
    let _ = writeln!(
        s,
        "| level | R [mm] | bed L×W×D [m] | dt [T_R] | active margin [m] | particles | seeds | moving particle-steps / evaluation | × fewer than reference | wall s / evaluation | × faster than reference | bed preparation [s] |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|---|---|");
    for l in levels {
        let f = &l.fidelity;
        let _ = writeln!(
            s,
            "| {} | {} | {}×{}×{} | {} | {} | {} | {:?} | {:.3e} | {:.1} | {:.1} | {:.1} | {} |",
            l.level,
            f.particle_radius_mm,
            f.bed_length_m,
            f.bed_width_m,
            f.bed_depth_m,
            f.dt_factor,
            f.active_margin_m,
            l.particles,
            l.seeds,
            l.particle_steps_per_evaluation,
            l.particle_steps_ratio_vs_reference,
            l.wall_s_per_evaluation,
            l.speedup_vs_reference,
            l.bed_prepare_s
                .map_or("cached".into(), |b| format!("{b:.0}"))
        );
    }
    for m in &METRICS {
        let _ = writeln!(s, "\n### {}\n", m.label);
        let _ = writeln!(
            s,
            "| level | literature | modified | Δ mod − lit | error lit [%] | error mod [%] | ranks as reference | Δ resolved |"
        );
        let _ = writeln!(s, "|---|---|---|---|---|---|---|---|");
        for l in levels {
            let Some(x) = l.metrics.get(m.key) else {
                continue;
            };
            let yn = |b: Option<bool>| b.map_or("–", |b| if b { "yes" } else { "no" });
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} | {} | {} |",
                l.level,
                pm(x.literature),
                pm(x.modified),
                pm(x.delta),
                pct(x.error_literature_pct),
                pct(x.error_modified_pct),
                yn(x.ranks_as_reference),
                yn(x.delta_resolved)
            );
        }
    }
    s
}

fn csv(rows: &[Row]) -> String {
    let mut s =
        String::from("level,seed,design,particles,particle_steps,wall_s,bed_prepare_s,request_key");
    for m in &METRICS {
        s.push(',');
        s.push_str(m.key);
    }
    s.push('\n');
    for r in rows {
        let _ = write!(
            s,
            "{},{},{},{},{},{:.3},{},{}",
            r.level,
            r.seed,
            r.design,
            r.particles,
            r.particle_steps,
            r.wall_s,
            r.bed_prepare_s.map_or(String::new(), |b| format!("{b:.3}")),
            r.request_key
        );
        for m in &METRICS {
            s.push(',');
            if let Some(v) = r.values.get(m.key) {
                let _ = write!(s, "{v:.6e}");
            }
        }
        s.push('\n');
    }
    s
}

/// Plots: every metric against wall time (both designs, ± seed spread), and each level's error against the
/// reference.
fn plots(levels: &[LevelSummary], out: &Path) -> Result<()> {
    let mut panels = Vec::new();
    for m in &METRICS {
        let mut series = Vec::new();
        for design in ["literature", "modified"] {
            let points: Vec<ErrPoint> = levels
                .iter()
                .filter_map(|l| {
                    let x = l.metrics.get(m.key)?;
                    let s = if design == "literature" {
                        x.literature
                    } else {
                        x.modified
                    }?;
                    Some(ErrPoint {
                        x: l.wall_s_per_evaluation,
                        y: s.mean,
                        err: s.std,
                        label: l.level.clone(),
                    })
                })
                .collect();
            series.push(ErrSeries {
                name: design.into(),
                points,
            });
        }
        if series.iter().any(|s| !s.points.is_empty()) {
            panels.push(Panel {
                title: m.label.split(" [").next().unwrap_or(m.label).to_string(),
                x_label: "wall time per evaluation [s]".into(),
                y_label: m.label.into(),
                log_x: true,
                series,
            });
        }
    }
    panel_chart(
        &PanelChart {
            title: "metrics vs cost per fidelity level (mean ± seed spread)".into(),
            panels,
        },
        &out.join("metrics_vs_wall_time"),
    )
    .map_err(|e| anyhow::anyhow!("plot: {e}"))?;
    let mut series = Vec::new();
    for m in &METRICS {
        let points: Vec<(f64, f64)> = levels
            .iter()
            .filter_map(|l| {
                let x = l.metrics.get(m.key)?;
                let e = match (x.error_literature_pct, x.error_modified_pct) {
                    (Some(a), Some(b)) => 0.5 * (a.abs() + b.abs()),
                    _ => return None,
                };
                Some((l.wall_s_per_evaluation, e))
            })
            .collect();
        if !points.is_empty() {
            series.push(Series {
                name: m.key.into(),
                points,
            });
        }
    }
    if !series.is_empty() {
        line_chart(
            &LineChart {
                title: "error against the reference level (mean |error| of both designs)".into(),
                x_label: "wall time per evaluation [s]".into(),
                y_label: "|error| [%]".into(),
                series,
            },
            &out.join("error_vs_wall_time"),
        )
        .map_err(|e| anyhow::anyhow!("plot: {e}"))?;
    }
    Ok(())
}

/// Options of `mbopt fidelity`.
pub struct FidelityArgs<'a> {
    pub study: &'a Path,
    pub bed_cache: &'a Path,
    pub eval_cache: &'a Path,
    /// Output directory instead of the study's.
    pub out: Option<&'a Path>,
}

/// Run `mbopt fidelity`.
pub fn run(args: &FidelityArgs) -> Result<()> {
    let t = Instant::now();
    let load_start = loadavg();
    let study = FidelityStudyFile::load(args.study)?;
    let s = &study.fidelity_study;
    let out = args
        .out
        .map_or_else(|| s.output_dir.clone(), Path::to_path_buf);
    let designs = [
        ("literature", &s.literature_design),
        ("modified", &s.modified_design),
    ];
    let mut jobs = Vec::new();
    for l in &study.level {
        let name = fidelity::resolve(&l.fidelity)?.fidelity.name;
        for &seed in &l.seeds {
            for (d, path) in designs {
                jobs.push((l.fidelity.clone(), name.clone(), seed, d, path.clone()));
            }
        }
    }
    let mut bar = Progress::new("fidelity", 1000);
    let mut rows = Vec::new();
    let n = jobs.len() as f64;
    for (i, (preset, level, seed, design, path)) in jobs.into_iter().enumerate() {
        let req = request(&path, &s.speeds_m_s, &preset, s.soil.as_deref(), seed)?;
        let label = format!("{level} seed {seed} {design}");
        let (r, _) = cached_evaluation(
            &req,
            args.eval_cache,
            Some(args.bed_cache),
            &mut |stage, f| bar.fraction(&format!("{label}: {stage}"), (i as f64 + f) / n),
        )?;
        let values = METRICS
            .iter()
            .filter_map(|m| (m.get)(&r).map(|v| (m.key.to_string(), v)))
            .collect();
        rows.push(Row {
            level,
            seed,
            design: design.into(),
            particles: r.particles,
            wall_s: r.speeds.iter().map(|x| x.wall_s).sum(),
            particle_steps: r.speeds.iter().map(|x| x.active_particle_steps).sum(),
            bed_prepare_s: (!r.bed_from_cache).then_some(r.bed_wall_s),
            request_key: r.request_key.clone(),
            values,
        });
    }
    bar.finish();
    let levels = summarise(&study, &rows)?;
    let wall = t.elapsed().as_secs_f64();
    let reference = levels.last().map_or("", |l| l.level.as_str());
    let mut text = format!(
        "# mbopt fidelity: `{}`\n\nmbopt {VERSION}, machine: {}, load average at start {load_start}, at end {}; \
         this command's wall time {wall:.0} s (cached evaluations are not rerun: their wall time is the one \
         measured when they ran). Speeds {:?} m/s; designs {} and {}.\n\n",
        s.name,
        machine(),
        loadavg(),
        s.speeds_m_s,
        s.literature_design.display(),
        s.modified_design.display()
    );
    text.push_str(&report(&levels));
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    io::write_text(&out.join("fidelity.md"), &text)?;
    io::write_text(&out.join("fidelity.csv"), &csv(&rows))?;
    io::write_json(
        &out.join("fidelity.json"),
        &Saved {
            mbopt_version: VERSION,
            machine: machine(),
            load_average_start: load_start,
            load_average_end: loadavg(),
            study_file: args.study.display().to_string(),
            study: &study,
            literature_design: DesignFile::load(&s.literature_design)?,
            modified_design: DesignFile::load(&s.modified_design)?,
            soil: load_or_paper(s.soil.as_deref())?,
            reference_level: reference,
            wall_s: wall,
            levels: &levels,
            rows: &rows,
        },
    )?;
    plots(&levels, &out)?;
    print!("{text}");
    println!("wrote {}", out.display());
    Ok(())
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
        }
    }

    #[test]
    fn stat_is_mean_and_sample_std() {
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
        let rows = vec![
            row("tiny", 1, "literature", 11.0, 1.0),
            row("tiny", 1, "modified", 10.0, 1.0),
            row("tiny", 2, "literature", 11.0, 3.0),
            row("tiny", 2, "modified", 10.5, 3.0),
            row("screening", 1, "literature", 9.0, 40.0),
            row("screening", 1, "modified", 11.0, 40.0),
            row("screening", 2, "literature", 11.0, 40.0),
            row("screening", 2, "modified", 13.2, 40.0),
        ];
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
        let text = report(&l);
        assert!(
            text.contains("| tiny |") && text.contains("+10.0"),
            "{text}"
        );
    }
}
