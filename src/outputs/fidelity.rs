//! The fidelity study's outputs: `fidelity.md` (cost table and one table per catalogue metric),
//! `fidelity.csv` (every evaluation, one column per catalogue metric), `fidelity.json` and the plots of every
//! metric and its error against the wall time of one evaluation.

use crate::config::design::DesignFile;
use crate::config::fidelity_study::FidelityStudyFile;
use crate::config::soil::SoilFile;
use crate::objective::CATALOGUE;
use crate::pipeline::Provenance;
use crate::plot::panels::{panel_chart, ErrPoint, ErrSeries, Panel, PanelChart};
use crate::study::fidelity::{LevelSummary, Row};
use crate::study::stats::Stat;
use anyhow::Result;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;

/// What `fidelity.json` holds.
#[derive(Serialize)]
pub struct Saved<'a> {
    pub provenance: Provenance,
    pub machine: String,
    pub load_average_start: String,
    pub load_average_end: String,
    pub study_file: String,
    pub study: &'a FidelityStudyFile,
    /// The inputs every evaluation shared (each row's `request_key` is the hash of its full request).
    pub literature_design: DesignFile,
    pub modified_design: DesignFile,
    pub soil: SoilFile,
    pub reference_level: &'a str,
    pub wall_s: f64,
    pub levels: &'a [LevelSummary],
    pub rows: &'a [Row],
}

/// The machine's load average (1, 5, 15 min) for reports.
pub fn loadavg() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "unknown".into())
}

fn pm(s: Option<Stat>) -> String {
    match s {
        Some(s) if s.n > 1 => format!("{:.4} ± {:.4}", s.mean, s.std),
        Some(s) => format!("{:.4}", s.mean),
        None => "–".into(),
    }
}

/// A standard error with the mean tracer count behind it, where there is one.
fn se_n(x: Option<f64>, n: Option<f64>) -> String {
    match n {
        Some(n) => format!("{} (n = {n:.0})", se(x)),
        None => se(x),
    }
}

fn se(x: Option<f64>) -> String {
    x.map_or("–".into(), |x| format!("{x:.4}"))
}

fn pct(x: Option<f64>) -> String {
    x.map_or("–".into(), |x| format!("{x:+.1}"))
}

/// The level marked as the study's reference.
pub fn reference_of(levels: &[LevelSummary]) -> Option<&LevelSummary> {
    levels.iter().find(|l| l.is_reference)
}

/// The report (markdown).
pub fn report(levels: &[LevelSummary]) -> String {
    let mut s = String::new();
    let Some(reference) = reference_of(levels) else {
        return s;
    };
    let _ = writeln!(
        s,
        "Reference: `{}` (the study's `reference`, else its finest level). Cost = moving particle-steps of one evaluation (active particles × \
         steps, every speed: independent of what else the machine ran) and its ploughing wall time (metrics and \
         stress included; bed preparation, once per seed, listed apart). \
         Spread = sample standard deviation over seeds (each seed its own bed); SE of one evaluation = the root-mean-square standard error within one evaluation (tracer counting and slabs for inversion, batch means for forces; – where a metric has none), to set beside the spread; n = mean tracers (top + bottom) behind one evaluation's inversion index. Δ = modified − literature, \
         paired by seed, mean ± spread; Δ 95 % CI = mean ± t(0.975, n − 1) · spread / √n (Student's t over the \
         paired seeds); \"resolved\" = the interval excludes zero (a level with one seed cannot resolve).\n",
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
    for m in &CATALOGUE {
        let _ = writeln!(s, "\n### {}\n", m.label_with_unit());
        let _ = writeln!(
            s,
            "| level | literature | modified | SE of one evaluation lit / mod | Δ mod − lit | Δ 95 % CI | error lit [%] | error mod [%] | ranks as reference | Δ resolved |"
        );
        let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|");
        for l in levels {
            let Some(x) = l.metrics.get(m.key) else {
                continue;
            };
            let yn = |b: Option<bool>| b.map_or("–", |b| if b { "yes" } else { "no" });
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} / {} | {} | {} | {} | {} | {} | {} |",
                l.level,
                pm(x.literature),
                pm(x.modified),
                se_n(x.eval_std_error_literature, x.eval_tracers_literature),
                se_n(x.eval_std_error_modified, x.eval_tracers_modified),
                pm(x.delta),
                x.delta_ci95
                    .map_or("–".into(), |[lo, hi]| format!("{lo:.4} … {hi:.4}")),
                pct(x.error_literature_pct),
                pct(x.error_modified_pct),
                yn(x.ranks_as_reference),
                yn(x.delta_resolved)
            );
        }
    }
    s
}

/// `fidelity.csv`: one row per evaluation, one column per catalogue metric.
pub fn csv(rows: &[Row]) -> String {
    let mut header: Vec<String> = [
        "level",
        "seed",
        "design",
        "particles",
        "particle_steps",
        "wall_s",
        "bed_prepare_s",
        "request_key",
    ]
    .map(String::from)
    .to_vec();
    header.extend(CATALOGUE.iter().map(|m| m.key.to_string()));
    let mut t = crate::io::csv::CsvTable::new(&header);
    for r in rows {
        let mut f = vec![
            r.level.to_string(),
            r.seed.to_string(),
            r.design.to_string(),
            r.particles.to_string(),
            r.particle_steps.to_string(),
            format!("{:.3}", r.wall_s),
            r.bed_prepare_s.map_or(String::new(), |b| format!("{b:.3}")),
            r.request_key.to_string(),
        ];
        f.extend(CATALOGUE.iter().map(|m| {
            r.values
                .get(m.key)
                .map_or(String::new(), |v| format!("{v:.6e}"))
        }));
        t.row(&f);
    }
    t.finish()
}

/// The mean |error| [%] of both designs' level means against the reference's, and its standard error from
/// the seed spreads of both levels: e_d = 100 (m_d − r_d)/|r_d|, SE(e_d) = 100 √(s_m²/n_m + s_r²/n_r)/|r_d|,
/// and the mean of the two |e_d| has SE ½ √(SE(e_lit)² + SE(e_mod)²).
fn mean_abs_error(level: &LevelSummary, reference: &LevelSummary, key: &str) -> Option<(f64, f64)> {
    let (l, r) = (level.metrics.get(key)?, reference.metrics.get(key)?);
    let one = |m: Option<Stat>, r: Option<Stat>| -> Option<(f64, f64)> {
        let (m, r) = (m?, r?);
        let var = |s: &Stat| s.std * s.std / s.n.max(1) as f64;
        let scale = 100.0 / r.mean.abs();
        Some((
            scale * (m.mean - r.mean),
            scale * (var(&m) + var(&r)).sqrt(),
        ))
    };
    let (a, b) = (
        one(l.literature, r.literature)?,
        one(l.modified, r.modified)?,
    );
    let e = 0.5 * (a.0.abs() + b.0.abs());
    let se = 0.5 * (a.1 * a.1 + b.1 * b.1).sqrt();
    (e.is_finite() && se.is_finite()).then_some((e, se))
}

/// Plots: every metric against wall time (both designs, ± seed spread), and each level's error against the
/// reference with its standard error.
pub fn plots(levels: &[LevelSummary], out: &Path) -> Result<()> {
    let mut panels = Vec::new();
    for m in &CATALOGUE {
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
                title: m.label.to_string(),
                x_label: "wall time per evaluation [s]".into(),
                y_label: m.label_with_unit(),
                log_x: true,
                log_y: false,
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
    let Some(reference) = reference_of(levels) else {
        return Ok(());
    };
    let mut series = Vec::new();
    for m in &CATALOGUE {
        let points: Vec<ErrPoint> = levels
            .iter()
            .filter_map(|l| {
                let (e, se) = mean_abs_error(l, reference, m.key)?;
                Some(ErrPoint {
                    x: l.wall_s_per_evaluation,
                    y: e,
                    err: se,
                    label: String::new(),
                })
            })
            .collect();
        if !points.is_empty() {
            series.push(ErrSeries {
                name: m.key.into(),
                points,
            });
        }
    }
    if !series.is_empty() {
        panel_chart(
            &PanelChart {
                title: "|error| against the reference level (mean of both designs ± its standard error)"
                    .into(),
                panels: vec![Panel {
                    title: String::new(),
                    x_label: "wall time per evaluation [s]".into(),
                    y_label: "|error| [%]".into(),
                    log_x: true,
                    log_y: false,
                    series,
                }],
            },
            &out.join("error_vs_wall_time"),
        )
        .map_err(|e| anyhow::anyhow!("plot: {e}"))?;
    }
    Ok(())
}
