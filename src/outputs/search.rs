//! `mbopt search`'s outputs, every file written atomically into the study's output_dir:
//! `evaluations.csv` / `evaluations.json`, `best.toml`, `best_surface_3d.svg/png`, `convergence.svg/png`,
//! `pareto.svg/png`, `summary.md` / `summary.json`.

use crate::config::design::DesignFile;
use crate::objective::catalogue::{
    DRAFT_TOTAL, INVERSION_CENTRE, INVERSION_LEFT, STRESS_MAX, WEAR_TOTAL,
};
use crate::objective::{objective_std_error, CATALOGUE};
use crate::optimize::{history_front, History};
use crate::pipeline::Provenance;
use crate::plot::charts::{
    line_chart, scatter_chart, LabelledPoint, LineChart, ScatterChart, Series,
};
use crate::study::anchors::{markdown_table, scaled_norm};
use crate::study::promote::Promotion;
use crate::study::search::{SearchReport, LOCAL_RADIUS};
use crate::study::verdict::Verdict;
use crate::study::verify::Verification;
use crate::study::{EvaluationRow, StudyPlan};
use anyhow::{Context, Result};
use std::path::Path;

fn opt(v: Option<f64>) -> String {
    v.map_or(String::new(), |x| format!("{x}"))
}

/// `evaluations.csv`: one row per evaluation — the variables, the objective and every catalogue metric at
/// each speed with its standard error (`<key>@<speed>m_s`, `<key>_se@<speed>m_s`; empty where a metric has
/// none).
pub fn evaluations_csv(names: &[String], speeds: &[f64], rows: &[EvaluationRow]) -> String {
    let mut header: Vec<String> = ["n", "role", "label", "stage", "seed", "evaluated"]
        .map(String::from)
        .to_vec();
    header.extend(names.iter().cloned());
    header.extend(["objective".to_string(), "feasible".to_string()]);
    for v in speeds {
        for m in &CATALOGUE {
            header.push(format!("{k}@{v}m_s", k = m.key));
            header.push(format!("{k}_se@{v}m_s", k = m.key));
        }
    }
    header.push("failure".into());
    let mut t = crate::io::csv::CsvTable::new(&header);
    for r in rows {
        let mut f: Vec<String> = vec![
            r.n.to_string(),
            r.role.to_string(),
            r.label.to_string(),
            r.stage.to_string(),
            r.seed.to_string(),
            r.evaluated.to_string(),
        ];
        f.extend(r.x.iter().map(|x| format!("{x}")));
        f.push(opt(r.objective));
        f.push(r.feasible.to_string());
        for v in speeds {
            for m in &CATALOGUE {
                let x = r.summary.as_ref().and_then(|s| s.at_speed(m.key, *v));
                let e = r
                    .summary
                    .as_ref()
                    .and_then(|s| s.std_error_at_speed(m.key, *v));
                f.push(opt(x));
                f.push(opt(e));
            }
        }
        f.push(r.failure.clone().unwrap_or_default().replace('\n', " "));
        t.row(&f);
    }
    t.finish()
}

/// The design file of vector `x`, as TOML with a provenance header.
pub fn design_toml(plan: &StudyPlan, x: &[f64], name: &str, note: &str) -> Result<String> {
    let d: DesignFile = plan.design_at(x, name);
    let body = toml::to_string(&d).context("serialising the best design")?;
    Ok(format!(
        "# {note}\n# {} study {} (fidelity `{}`, bed seed {}); ready for `mbopt surface` and `mbopt simulate`.\n{body}",
        Provenance::current().line(),
        plan.file.display(),
        plan.fidelity.name,
        plan.study.study.seed
    ))
}

/// Standard errors (total draft, objective) of the evaluation at a design vector, if known.
pub type PointErrors<'a> = dyn Fn(&[f64]) -> Option<(f64, f64)> + 'a;

/// Scatter of (draft, objective) of every evaluated search record with its non-dominated front, and the
/// anchors marked, each with ± standard-error bars on both axes where `errors` knows them.
pub fn pareto_chart(
    history: &History,
    highlighted: Vec<LabelledPoint>,
    errors: &PointErrors,
    title: &str,
    stem: &Path,
) -> Result<()> {
    type Bars = Vec<Option<(f64, f64)>>;
    let (pts, point_errors): (Vec<(f64, f64)>, Bars) = history
        .records
        .iter()
        .filter(|r| r.evaluated)
        .filter_map(|r| {
            let p = (
                r.outcome.constraint(DRAFT_TOTAL)?.value,
                r.outcome.objective()?,
            );
            Some((p, errors(&r.x)))
        })
        .unzip();
    if pts.is_empty() {
        return Ok(()); // nothing evaluated with a draft: no chart (summary says so)
    }
    let front: Vec<(f64, f64)> = history_front(history, DRAFT_TOTAL, true)
        .into_iter()
        .filter_map(|i| {
            let o = &history.records[i].outcome;
            Some((o.constraint(DRAFT_TOTAL)?.value, o.objective()?))
        })
        .collect();
    scatter_chart(
        &ScatterChart {
            title: title.into(),
            x_label: "total draft at the fastest speed [N]".into(),
            y_label: "objective: inversion index [-]".into(),
            points: Series {
                name: "evaluations (study seed), ± standard error".into(),
                points: pts,
            },
            point_errors,
            front: Some(Series {
                name: "non-dominated, other limits met".into(),
                points: front,
            }),
            highlighted,
        },
        stem,
    )?;
    Ok(())
}

/// Standard errors (total draft, objective) of the evaluation of `x` on `seed` among `rows`.
pub fn row_errors(
    plan: &StudyPlan,
    rows: &[EvaluationRow],
    x: &[f64],
    seed: u64,
) -> Option<(f64, f64)> {
    let s = rows
        .iter()
        .filter(|r| r.seed == seed && r.x == x)
        .find_map(|r| r.summary.as_ref())?;
    Some((
        s.std_error(DRAFT_TOTAL)?,
        objective_std_error(&plan.study.objective, s)?,
    ))
}

fn fmt(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.4}")
    } else {
        "–".into()
    }
}

/// The `[verify]` section of `summary.md`: objective per seed of the three designs at the finer fidelity
/// and the paired differences.
pub fn verification_text(v: &Verification) -> String {
    let mut s = format!(
        "\n## Verification at fidelity `{}` (R = {} mm, bed {} × {} × {} m), seeds {:?}\n\n| design |",
        v.fidelity.name,
        v.fidelity.particle_radius_mm,
        v.fidelity.bed_length_m,
        v.fidelity.bed_width_m,
        v.fidelity.bed_depth_m,
        v.seeds
    );
    for seed in &v.seeds {
        s += &format!(" objective seed {seed} | draft [N] seed {seed} |");
    }
    s += " feasible |\n|---|";
    s += &"---|---|".repeat(v.seeds.len());
    s += "---|\n";
    for d in &v.designs {
        s += &format!("| {} |", d.name);
        for (o, f) in d.objective.iter().zip(&d.draft_total_n) {
            s += &format!(
                " {} | {} |",
                o.map_or("failed".into(), fmt),
                f.map_or("–".into(), fmt)
            );
        }
        s += &format!(" {} |\n", d.feasible.iter().all(|f| *f));
    }
    s += "\nPaired by seed (the same bed under each design):\n\n";
    for (name, st) in [
        ("best − modified", &v.best_minus_modified),
        ("best − literature", &v.best_minus_literature),
        ("modified − literature", &v.modified_minus_literature),
    ] {
        if let Some(p) = st {
            s += &format!(
                "- {name}: {} ± {} over {} seed(s): {}\n",
                fmt(p.mean),
                fmt(p.std),
                p.n,
                p.verdict()
            );
        }
    }
    s
}

/// The `[[promote]]` section of `summary.md`: each level's designs, ranking and agreement with the
/// level before.
pub fn promotion_text(p: &Promotion, names: &[String]) -> String {
    let mut s = format!(
        "\n## Promotion\n\n{} screen candidates (study fidelity; the search's incumbent first).\n",
        p.screen.len()
    );
    let vars = |x: &[f64]| {
        names
            .iter()
            .zip(x)
            .map(|(n, v)| format!("{n} {v:.2}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    for (i, l) in p.levels.iter().enumerate() {
        s += &format!(
            "\n### Level {} — fidelity `{}`, seeds {:?}\n\n| rank | design | mean objective | previous rank | difference to the previous top here (95 % CI) | there | signs agree |\n|---|---|---|---|---|---|---|\n",
            i + 1,
            l.fidelity,
            l.seeds
        );
        for (rank, &j) in l.ranking.iter().enumerate() {
            let d = &l.designs[j];
            let diff = l.differences.iter().find(|x| x.design == j);
            let g = |g: Option<&crate::optimize::PairedGain>| {
                g.map_or("–".into(), |g| {
                    format!(
                        "{} ({} … {})",
                        fmt(g.mean),
                        fmt(g.ci95_low),
                        fmt(g.ci95_high)
                    )
                })
            };
            s += &format!(
                "| {} | {} | {} | {} | {} | {} | {} |\n",
                rank + 1,
                vars(&d.x),
                d.mean.map_or("–".into(), fmt),
                j + 1,
                g(diff.and_then(|x| x.this.as_ref())),
                g(diff.and_then(|x| x.previous.as_ref())),
                diff.and_then(|x| x.signs_agree)
                    .map_or("–".into(), |b| b.to_string())
            );
        }
        s += &format!(
            "\nKendall τ of the ranking against the previous level: {}; signs of the differences to the previous top agree in {} of {}.\n",
            l.kendall_tau.map_or("–".into(), |t| format!("{t:.3}")),
            l.sign_agreement.0,
            l.sign_agreement.1
        );
    }
    s
}

/// The verdict section of `summary.md`: the sentence, both paired differences and the noise behind them.
pub fn verdict_text(v: &Verdict, r: &SearchReport) -> String {
    let mut s = format!("\n## Verdict\n\n{}.\n\n", v.sentence("`best`"));
    if v.best_is_modified {
        s += "The best design is the modified anchor itself: no candidate's gain over it was resolved during the search.\n\n";
    }
    s += "| paired over fresh seeds | mean | SE | 95 % CI | beds | resolved |\n|---|---|---|---|---|---|\n";
    for (name, g) in [
        ("best − modified", &v.best_minus_modified),
        ("best − literature", &v.best_minus_literature),
    ] {
        if let Some(g) = g {
            s += &format!(
                "| {name} | {} | {} | {} … {} | {} | {} |\n",
                fmt(g.mean),
                fmt(g.std_error),
                fmt(g.ci95_low),
                fmt(g.ci95_high),
                g.n,
                g.resolved
            );
        }
    }
    s += &format!(
        "\nNoise: within-evaluation standard errors plus the design-to-design scatter on one bed τ̂ = {} \
         (replicates: sample variance {}, mean within-evaluation variance {}, {} dof); seed spread at the anchors σ = {}. \
         Detectable difference (t·SE of best − modified): {}.\n",
        fmt(v.scatter.std()),
        fmt(v.scatter.sample_variance),
        fmt(v.scatter.within_variance),
        v.scatter.dof,
        fmt(r.seed_spread),
        v.detectable_difference.map_or("–".into(), fmt)
    );
    s
}

/// `summary.md`: best vs literature vs modified with the seed spread.
pub fn summary_text(r: &SearchReport) -> String {
    let mut s = format!(
        "# Design search `{}`\n\n{} · study file `{}` · backend {} · fidelity `{}` · bed seed {} · spread seeds {:?} · {} search evaluations ({} computed now, {} from the cache) · {:.0} s\n\n",
        r.study.study.name,
        r.provenance.line(),
        r.study_file,
        r.backend,
        r.fidelity.name,
        r.study.study.seed,
        r.study.study.spread_seeds,
        r.result.evaluations,
        r.computed,
        r.from_cache,
        r.wall_s
    );
    if r.stale > 0 {
        s += &format!(
            "{} evaluations were recomputed: the cache held them only from another engine version or backend.\n\n",
            r.stale
        );
    }
    s += &format!(
        "Seed spread σ of the objective (pooled sample std at both anchors over the study seed and the spread seeds): {}\n\n",
        fmt(r.seed_spread)
    );
    s += "| design | objective (study seed) ± SE | tracers left / centre (fewest over speeds) | fresh seeds mean ± std | draft [N] | wear [mm] | stress [MPa] | feasible |\n|---|---|---|---|---|---|---|---|\n";
    let seed = r.study.study.seed;
    let tracers = |x: &[f64]| {
        let sm = r
            .rows
            .iter()
            .filter(|w| w.seed == seed && w.x == x)
            .find_map(|w| w.summary.as_ref());
        let n = |k: &str| {
            sm.and_then(|s| s.tracers(k))
                .map_or("–".into(), |n| n.to_string())
        };
        format!("{} / {}", n(INVERSION_LEFT), n(INVERSION_CENTRE))
    };
    let pm = |f: Option<f64>, e: Option<f64>| match (f, e) {
        (Some(f), Some(e)) => format!("{} ± {}", fmt(f), fmt(e)),
        (Some(f), None) => fmt(f),
        _ => "–".into(),
    };
    // One fresh seed has no spread: say so instead of printing ± 0.
    let one_seed = r.study.study.spread_seeds.len() < 2;
    let spread = |sd: f64| {
        if one_seed {
            " (1 seed)".to_string()
        } else {
            format!(" ± {}", fmt(sd))
        }
    };
    let c = |o: &crate::optimize::Outcome, n: &str| {
        o.constraint(n).map_or("–".into(), |c| fmt(c.value))
    };
    if let Some(o) = &r.best_outcome {
        s += &format!(
            "| best | {} | {} | {}{} | {} | {} | {} | {} |\n",
            pm(o.objective(), r.best_std_error),
            r.best_x.as_deref().map_or("–".into(), tracers),
            fmt(r.best_fresh_mean.unwrap_or(f64::NAN)),
            spread(r.best_fresh_std),
            c(o, DRAFT_TOTAL),
            c(o, WEAR_TOTAL),
            c(o, STRESS_MAX),
            o.is_feasible()
        );
    }
    for a in [&r.literature, &r.modified] {
        let o = &a.outcome;
        s += &format!(
            "| {} | {} | {} | {}{} | {} | {} | {} | {} |\n",
            a.name,
            pm(o.objective(), a.std_error),
            tracers(&a.x),
            fmt(a.fresh_mean.unwrap_or(f64::NAN)),
            spread(a.fresh_std),
            c(o, DRAFT_TOTAL),
            c(o, WEAR_TOTAL),
            c(o, STRESS_MAX),
            o.is_feasible()
        );
    }
    if let Some(v) = &r.verdict {
        s += &verdict_text(v, r);
    }
    if !r.best_minus_modified_x.is_empty() {
        s += &format!(
            "\n## Where the search went\n\nThe best design against the modified design (scaled distance {:.3}) \
             and the literature design (scaled distance {:.3}); the objectives with their intervals are in the \
             verdict above.\n\n{}\n{}",
            scaled_norm(&r.best_minus_modified_x),
            scaled_norm(&r.best_minus_literature_x),
            markdown_table(&r.best_minus_modified_x, "modified"),
            markdown_table(&r.best_minus_literature_x, "literature"),
        );
    }
    s += &format!(
        "\nBest − modified on the fresh seeds: {} (σ = {}): {}.\n",
        fmt(r.gain_fresh_over_modified.unwrap_or(f64::NAN)),
        fmt(r.seed_spread),
        if r.beats_modified_by_more_than_spread {
            "the best design beats the modified anchor by more than the seed spread and meets the limits"
        } else {
            "no design beats the modified anchor by more than the seed spread within the limits"
        }
    );
    if let Some(p) = &r.paired_gain_fresh {
        s += &format!(
            "Paired by fresh seed (same beds, common random numbers): best − modified = {} ± {} over {} \
             seed(s); {}.\n",
            fmt(p.mean),
            fmt(p.std),
            p.n,
            p.verdict()
        );
    }
    if let Some(l) = &r.local_scatter {
        s += &format!(
            "Local scatter: the study-seed objective of the {} evaluated designs within {} (scaled) of the best has \
             sample std {} ({}).\n",
            l.n,
            LOCAL_RADIUS,
            fmt(l.std),
            if l.std > r.seed_spread {
                "larger than the seed spread σ: on one bed, near-identical designs differ by this much, so a \
                 study-seed gain below it is noise"
            } else {
                "within the seed spread σ"
            }
        );
    }
    if let Some(p) = &r.promotion {
        s += &promotion_text(p, &r.variables);
    }
    if let Some(v) = &r.verification {
        s += &verification_text(v);
    }
    if let Some(x) = &r.best_x {
        s += "\nBest design variables: ";
        s += &r
            .variables
            .iter()
            .zip(x)
            .map(|(n, v)| format!("{n} = {v:.3}"))
            .collect::<Vec<_>>()
            .join(", ");
        s += "\n";
    }
    s += &format!(
        "\nStop: {:?}; trust-region steps {} proposed, {} accepted; final radius {:.3e}.\n\n## Improvements (resolved gains of the incumbent)\n\n\
         Each is a candidate whose paired gain over the incumbent on shared beds had its 95 % lower bound above 0.\n\n\
         | record | objective (mean over its beds) | gain over the incumbent | 95 % CI | beds |\n|---|---|---|---|---|\n",
        r.result.stop, r.result.trust_steps, r.result.trust_accepted, r.result.trust_radius
    );
    for i in &r.improvements {
        s += &format!(
            "| {} | {} | {} ± {} | {} … {} | {} |\n",
            i.evaluation,
            fmt(i.objective),
            fmt(i.gain.mean),
            fmt(i.gain.std_error),
            fmt(i.gain.ci95_low),
            fmt(i.gain.ci95_high),
            i.gain.n
        );
    }
    let challenges = r.history.comparisons.len();
    let extra: usize = r.history.records.iter().map(|x| x.beds.len()).sum();
    s += &format!(
        "\n{challenges} apparent gains challenged the incumbent, {} resolved; {extra} evaluations on extra beds (seeds {:?}).\n",
        r.improvements.len(),
        r.bed_seeds
    );
    s
}

/// Writes every output of a search report into `out`.
pub fn write_outputs(plan: &StudyPlan, r: &SearchReport, out: &Path) -> Result<()> {
    let w = |name: &str, text: &str| {
        crate::io::write_text(&out.join(name), text)
            .with_context(|| format!("writing {}", out.join(name).display()))
    };
    w(
        "evaluations.csv",
        &evaluations_csv(&r.variables, &plan.study.study.speeds_m_s, &r.rows),
    )?;
    let rows = serde_json::json!({
        "provenance": r.provenance,
        "study_file": r.study_file,
        "study": r.study,
        "fidelity": r.fidelity,
        "variables": r.variables,
        "backend": r.backend,
        "evaluations": r.rows,
    });
    crate::io::write_json(&out.join("evaluations.json"), &rows)
        .with_context(|| format!("writing {}", out.join("evaluations.json").display()))?;
    crate::io::write_json(&out.join("summary.json"), r)
        .with_context(|| format!("writing {}", out.join("summary.json").display()))?;
    w("summary.md", &summary_text(r))?;
    if let Some(x) = &r.best_x {
        let name = format!("{}-best", plan.study.study.name);
        w(
            "best.toml",
            &design_toml(plan, x, &name, "Best design of an mbopt design search.")?,
        )?;
        // The best design in 3-D (its geometry: the evaluations' wear and stress fields are not cached).
        let d: DesignFile = plan.design_at(x, &name);
        match d.surface_spec().generate() {
            Ok(surface) => {
                crate::outputs::pictures::surface3d::write_surface_3d(
                    &surface.mesh,
                    &surface.profile,
                    &format!("best design `{name}`, model scale {}", d.design.scale),
                    &out.join("best_surface_3d"),
                )?;
            }
            Err(e) => eprintln!("warning: no 3-D picture of the best design `{name}`: {e}"),
        }
    }
    let conv: Vec<(f64, f64)> = r.convergence.iter().map(|&(k, f)| (k as f64, f)).collect();
    if !conv.is_empty() {
        line_chart(
            &LineChart {
                title: format!(
                    "search `{}`: best feasible objective",
                    plan.study.study.name
                ),
                x_label: "evaluation [-]".into(),
                y_label: "best inversion index [-]".into(),
                series: vec![Series {
                    name: "best so far".into(),
                    points: conv,
                }],
            },
            &out.join("convergence"),
        )?;
    }
    let seed = plan.study.study.seed;
    let errors = |x: &[f64]| row_errors(plan, &r.rows, x, seed);
    let mut hl = Vec::new();
    for a in [&r.literature, &r.modified] {
        if let (Some(d), Some(f)) = (a.outcome.constraint(DRAFT_TOTAL), a.outcome.objective()) {
            hl.push(LabelledPoint {
                x: d.value,
                y: f,
                label: a.name.clone(),
                err: errors(&a.x),
            });
        }
    }
    if let (Some(o), Some(x)) = (&r.best_outcome, &r.best_x) {
        if let (Some(d), Some(f)) = (o.constraint(DRAFT_TOTAL), o.objective()) {
            hl.push(LabelledPoint {
                x: d.value,
                y: f,
                label: "best".into(),
                err: errors(x),
            });
        }
    }
    pareto_chart(
        &r.history,
        hl,
        &errors,
        &format!("search `{}`: draft vs inversion", plan.study.study.name),
        &out.join("pareto"),
    )?;
    Ok(())
}
