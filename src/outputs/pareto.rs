//! `mbopt pareto`'s outputs in the study's output_dir: `pareto_front.csv`, `pareto_evaluations.csv`,
//! `pareto_sweep.json` and `pareto_refined.svg/png` (draft against objective, each evaluation and anchor with
//! ± standard-error bars on both axes).

use super::search::{evaluations_csv, pareto_chart, row_errors};
use crate::objective::catalogue::DRAFT_TOTAL;
use crate::plot::charts::LabelledPoint;
use crate::study::pareto::ParetoReport;
use crate::study::StudyPlan;
use anyhow::{Context, Result};
use std::path::Path;

/// `pareto_front.csv`: the refined non-dominated designs, by increasing draft, each with the standard errors
/// of its draft and objective (empty where unknown).
pub fn front_csv(plan: &StudyPlan, r: &ParetoReport) -> String {
    let mut header = vec![
        DRAFT_TOTAL.to_string(),
        format!("{DRAFT_TOTAL}_se"),
        "objective".to_string(),
        "objective_se".to_string(),
    ];
    header.extend(r.variables.iter().cloned());
    let mut t = crate::io::csv::CsvTable::new(&header);
    for (d, f, x) in &r.front {
        let e = row_errors(plan, &r.rows, x, r.seed);
        let se = |v: Option<f64>| v.map_or(String::new(), |v| v.to_string());
        let mut row = vec![
            format!("{d}"),
            se(e.map(|e| e.0)),
            format!("{f}"),
            se(e.map(|e| e.1)),
        ];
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
    w("pareto_front.csv", &front_csv(plan, report))?;
    w(
        "pareto_evaluations.csv",
        &evaluations_csv(
            &report.variables,
            &plan.study.study.speeds_m_s,
            &report.rows,
        ),
    )?;
    // The report's own fields stay at the top level; beside them the study and the fidelity it ran at.
    #[derive(serde::Serialize)]
    struct Sweep<'a> {
        study: &'a crate::config::study::StudyFile,
        fidelity: &'a crate::config::fidelity::FidelitySection,
        #[serde(flatten)]
        report: &'a ParetoReport,
    }
    crate::io::write_json(
        &out.join("pareto_sweep.json"),
        &Sweep {
            study: &plan.study,
            fidelity: &plan.fidelity,
            report,
        },
    )
    .with_context(|| format!("writing {}", out.join("pareto_sweep.json").display()))?;
    let hl = report
        .anchors
        .iter()
        .enumerate()
        .filter_map(|(i, (n, d, f))| {
            Some(LabelledPoint {
                x: (*d)?,
                y: (*f)?,
                label: n.clone(),
                err: report.anchor_std_errors.get(i).copied().flatten(),
            })
        })
        .collect();
    let errors = |x: &[f64]| row_errors(plan, &report.rows, x, report.seed);
    pareto_chart(
        &report.history,
        hl,
        &errors,
        &format!("ε-constraint sweep `{}`", plan.study.study.name),
        &out.join("pareto_refined"),
    )
}
