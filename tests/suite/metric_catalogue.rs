//! The metric catalogue is the only definition of each metric: every metric column of every report, every
//! study limit and the objective's furrows are catalogue keys, and every catalogue metric appears in each
//! report that lists metrics.

use crate::common;

use mbopt::config::study::{Furrow, Limit, Limits};
use mbopt::objective::{self, furrow_key, metric, CATALOGUE};
use mbopt::pipeline::{Backend, EvalRequest};
use std::collections::BTreeSet;
use std::time::Duration;

fn keys() -> BTreeSet<String> {
    CATALOGUE.iter().map(|m| m.key.to_string()).collect()
}

/// Metric columns of a CSV header: everything after the `fixed` leading columns, less trailing `tail`.
fn metric_columns(header: &str, fixed: usize, tail: usize) -> Vec<String> {
    let cols: Vec<&str> = header.trim_end().split(',').collect();
    cols[fixed..cols.len() - tail]
        .iter()
        .map(|s| s.to_string())
        .collect()
}

#[test]
fn search_evaluations_csv_has_one_column_per_catalogue_metric_and_speed() {
    let names = vec!["gamma0_deg".to_string(), "q_mm".to_string()];
    let speeds = [0.5, 1.0];
    let csv = mbopt::outputs::search::evaluations_csv(&names, &speeds, &[]);
    let header = csv.lines().next().unwrap();
    // n, role, label, stage, seed, evaluated, the variables, objective, feasible … failure.
    let cols = metric_columns(header, 6 + names.len() + 2, 1);
    let mut want = Vec::new();
    for v in speeds {
        for k in keys_in_order() {
            want.push(format!("{k}@{v}m_s"));
            want.push(format!("{k}_se@{v}m_s"));
        }
    }
    assert_eq!(cols, want);
}

fn keys_in_order() -> Vec<&'static str> {
    CATALOGUE.iter().map(|m| m.key).collect()
}

#[test]
fn fidelity_csv_and_report_list_every_catalogue_metric() {
    let csv = mbopt::outputs::fidelity::csv(&[]);
    let header = csv.lines().next().unwrap();
    // level, seed, design, particles, particle_steps, wall_s, bed_prepare_s, request_key.
    assert_eq!(metric_columns(header, 8, 0), keys_in_order());
}

#[test]
fn limits_and_objective_furrows_are_catalogue_metrics() {
    let lim = Limit {
        max: 1.0,
        weight: 1.0,
    };
    let all = Limits {
        draft_total_n: Some(lim.clone()),
        wear_total_mm: Some(lim.clone()),
        stress_max_mpa: Some(lim),
    };
    // The study file's `[limits]` field names are the catalogue keys (serde names = keys).
    let fields: BTreeSet<String> = serde_json::to_value(&all)
        .unwrap()
        .as_object()
        .unwrap()
        .keys()
        .cloned()
        .collect();
    let from_objective: BTreeSet<String> = objective::limits(&all)
        .iter()
        .map(|(k, _)| k.to_string())
        .collect();
    assert_eq!(fields, from_objective);
    assert!(fields.is_subset(&keys()), "{fields:?}");
    for f in [Furrow::Left, Furrow::Centre] {
        assert!(metric(furrow_key(f)).is_some());
    }
}

#[test]
fn summaries_and_the_reproduce_table_carry_exactly_the_catalogue() {
    let root = common::root();
    let req = EvalRequest::from_files(
        &root.join("configs/modified.toml"),
        &[0.5, 1.0],
        "tiny",
        None,
        1,
    )
    .unwrap();
    let b = common::SyntheticBackend {
        delay: Duration::ZERO,
    };
    let r = b.run(&req, &mut |_, _| {}).unwrap();
    let s = mbopt::objective::EvalSummary::of(&r);
    for sp in &s.speeds {
        let got: BTreeSet<String> = sp.values.keys().cloned().collect();
        assert_eq!(
            got,
            keys(),
            "every catalogue metric at {} m/s",
            sp.speed_m_s
        );
    }
    // Combined over speeds as the catalogue says: the draft limit takes the larger (faster) speed.
    let d = s.value("draft_total_n").unwrap();
    assert_eq!(d, s.at_speed("draft_total_n", 1.0).unwrap());
    assert!(d > s.at_speed("draft_total_n", 0.5).unwrap());
    let md = mbopt::outputs::reproduce::tables(&r, &r);
    for m in &CATALOGUE {
        assert!(
            md.contains(&format!("`{}`", m.key)),
            "reproduce.md lacks {}",
            m.key
        );
    }
}

#[test]
fn the_fidelity_report_has_one_table_per_catalogue_metric() {
    use mbopt::config::fidelity_study::{FidelityStudyFile, FidelityStudySection, Level};
    use mbopt::study::fidelity::{summarise, Row};
    let study = FidelityStudyFile {
        fidelity_study: FidelityStudySection {
            name: "t".into(),
            literature_design: "l.toml".into(),
            modified_design: "m.toml".into(),
            soil: None,
            speeds_m_s: vec![1.0],
            output_dir: "o".into(),
            reference: None,
        },
        level: vec![Level {
            fidelity: "tiny".into(),
            seeds: vec![1],
        }],
    };
    let rows: Vec<Row> = ["literature", "modified"]
        .iter()
        .map(|d| Row {
            level: "tiny".into(),
            seed: 1,
            design: d.to_string(),
            particles: 1,
            wall_s: 1.0,
            particle_steps: 1,
            bed_prepare_s: None,
            request_key: String::new(),
            values: CATALOGUE.iter().map(|m| (m.key.to_string(), 1.0)).collect(),
            std_errors: Default::default(),
            tracers: [("inversion_left".to_string(), 100)].into_iter().collect(),
        })
        .collect();
    let levels = summarise(&study, &rows).unwrap();
    let md = mbopt::outputs::fidelity::report(&levels);
    let sections: Vec<&str> = md.lines().filter(|l| l.starts_with("### ")).collect();
    let want: Vec<String> = CATALOGUE
        .iter()
        .map(|m| format!("### {}", m.label_with_unit()))
        .collect();
    assert_eq!(sections, want);
    // The inversion index's SE column carries the tracer count behind it.
    assert!(md.contains("(n = 100)"), "{md}");
    let keys_in_levels: BTreeSet<String> = levels[0].metrics.keys().cloned().collect();
    assert_eq!(keys_in_levels, keys());
}
