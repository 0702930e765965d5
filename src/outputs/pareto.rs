//! `mbopt pareto`'s outputs in the study's output_dir: `pareto_front.csv`, `pareto_evaluations.csv`,
//! `pareto_sweep.json` and `pareto_refined.svg/png`.

use super::search::{evaluations_csv, pareto_chart};
use crate::objective::catalogue::DRAFT_TOTAL;
use crate::plot::charts::LabelledPoint;
use crate::study::pareto::ParetoReport;
use crate::study::StudyPlan;
use anyhow::{Context, Result};
use std::path::Path;

/// `pareto_front.csv`: the refined non-dominated designs, by increasing draft.
pub fn front_csv(r: &ParetoReport) -> String {
    let mut header = vec![DRAFT_TOTAL.to_string(), "objective".to_string()];
    header.extend(r.variables.iter().cloned());
    let mut t = crate::io::csv::CsvTable::new(&header);
    for (d, f, x) in &r.front {
        let mut row = vec![format!("{d}"), format!("{f}")];
        row.extend(x.iter().map(|v| format!("{v}")));
        t.row(&row);
    }
    t.finish()
}

/// Writes every output of a sweep into `out`.
pub fn write_outputs(plan: &StudyPlan, report: &ParetoReport, out: &Path) -> Result<()> {
    let w = |name: &str, text: &str| {
        crate::io::write_text(&out.join(name), text)
            .with_context(|| format!("writing {}", out.join(name).display()))
    };
    w("pareto_front.csv", &front_csv(report))?;
    w(
        "pareto_evaluations.csv",
        &evaluations_csv(
            &report.variables,
            &plan.study.study.speeds_m_s,
            &report.rows,
        ),
    )?;
    crate::io::write_json(&out.join("pareto_sweep.json"), report)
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
    )
}
