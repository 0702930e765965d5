//! `mbopt pareto STUDY.toml`: the ε-constraint sweep of a study (maximize inversion for each limit of the
//! draft ladder, `study::search::run_pareto`) through the search's evaluation cache, writing the refined
//! front to `<output_dir>/pareto_front.csv`, `pareto_sweep.json` and `pareto_refined.svg/png`.

use crate::plot::charts::LabelledPoint;
use crate::study::search::{run_pareto, ParetoReport, StudyEvaluator, StudyPlan};
use anyhow::{Context, Result};
use std::path::Path;

use super::search::{backend, dirs, evaluations_csv, pareto_chart, with_progress};

/// `pareto_front.csv`: the refined non-dominated designs, by increasing draft.
pub fn front_csv(r: &ParetoReport) -> String {
    let mut s = String::from("draft_total_n,objective");
    for n in &r.variables {
        s += &format!(",{n}");
    }
    s += "\n";
    for (d, f, x) in &r.front {
        s += &format!("{d},{f}");
        for v in x {
            s += &format!(",{v}");
        }
        s += "\n";
    }
    s
}

/// Run `mbopt pareto`.
pub fn run(study: &Path, bed_cache: Option<&Path>, eval_cache: Option<&Path>) -> Result<()> {
    let plan = StudyPlan::load(study)?;
    let (out, cache_dir, beds) = dirs(&plan, bed_cache);
    let backend = backend(beds, eval_cache)?;
    let (ladder, per) = plan.pareto_ladder()?;
    let total = 2 + ladder.len() * per;
    let report = with_progress(&format!("pareto {}", plan.study.study.name), total, |cb| {
        let ev = StudyEvaluator::new(&plan, backend.as_ref(), &cache_dir, cb)?;
        run_pareto(&ev)
    })?;
    let w = |name: &str, text: &str| {
        crate::io::write_text(&out.join(name), text)
            .with_context(|| format!("writing {}", out.join(name).display()))
    };
    w("pareto_front.csv", &front_csv(&report))?;
    w(
        "pareto_evaluations.csv",
        &evaluations_csv(
            &report.variables,
            &plan.study.study.speeds_m_s,
            &report.rows,
        ),
    )?;
    crate::io::write_json(&out.join("pareto_sweep.json"), &report)
        .with_context(|| format!("writing {}", out.join("pareto_sweep.json").display()))?;
    let hl = report
        .anchors
        .iter()
        .filter_map(|(n, d, f)| {
            Some(LabelledPoint {
                x: (*d)?,
                y: (*f)?,
                label: n.clone(),
            })
        })
        .collect();
    pareto_chart(
        &report.history,
        hl,
        &format!("ε-constraint sweep `{}`", plan.study.study.name),
        &out.join("pareto_refined"),
    )?;
    eprintln!(
        "{} levels, {} evaluations ({} computed, {} from the cache), front of {} designs; outputs in {}",
        report.levels.len(),
        report.history.evaluations(),
        report.computed,
        report.from_cache,
        report.front.len(),
        out.display()
    );
    Ok(())
}
