//! The round log and cost model a search writes (`rounds.json`, `cost_model.json`): on the analytic
//! backend with a known time per evaluation, the one-slot prediction is the sum of the distinct
//! evaluations' times, more slots never cost more, and a rerun served entirely by the cache logs the same
//! rounds and predicts the same times.

use crate::common;

use common::{synthetic_study, SyntheticBackend};
use mbopt::study::executor::rounds::{predict_wall_s, RoundLog};
use mbopt::study::StudyPlan;
use serde_json::Value;
use std::collections::BTreeSet;
use std::time::Duration;

const DELAY_S: f64 = 0.01;

fn run(study: &std::path::Path) -> (RoundLog, Value) {
    let plan = StudyPlan::load(study).unwrap();
    let dirs = plan.dirs(None, None);
    let backend = SyntheticBackend {
        delay: Duration::from_secs_f64(DELAY_S),
    };
    mbopt::commands::search::execute(&plan, &dirs, &backend).unwrap();
    let log: RoundLog =
        serde_json::from_str(&std::fs::read_to_string(dirs.out.join("rounds.json")).unwrap())
            .unwrap();
    let model: Value =
        serde_json::from_str(&std::fs::read_to_string(dirs.out.join("cost_model.json")).unwrap())
            .unwrap();
    (log, model)
}

#[test]
fn search_logs_its_rounds_and_predicts_wall_time_by_slots() {
    let dir = tempfile::tempdir().unwrap();
    let study = synthetic_study(dir.path(), 8);
    let (log, model) = run(&study);

    let distinct: BTreeSet<&str> = log
        .rounds
        .iter()
        .flat_map(|r| r.tasks.iter().map(|t| t.request_key.as_str()))
        .collect();
    assert_eq!(
        model["evaluations"].as_u64().unwrap() as usize,
        distinct.len()
    );
    assert!(
        log.rounds.iter().all(|r| r
            .tasks
            .iter()
            .all(|t| t.computed || distinct.contains(t.request_key.as_str()))),
        "every task is a logged request"
    );
    // One slot: every distinct evaluation once, at the backend's time per speed.
    let work = model["work_s"].as_f64().unwrap();
    assert!(
        (work - DELAY_S * distinct.len() as f64).abs() < 1e-9,
        "{work} vs {} × {DELAY_S}",
        distinct.len()
    );
    let p = model["predictions"].as_array().unwrap();
    let local: Vec<f64> = p
        .iter()
        .map(|r| r["local_wall_s"].as_f64().unwrap())
        .collect();
    let slurm: Vec<f64> = p
        .iter()
        .map(|r| r["slurm_wall_s"].as_f64().unwrap())
        .collect();
    assert!(local.windows(2).all(|w| w[1] <= w[0] + 1e-12), "{local:?}");
    assert!(
        slurm.iter().zip(&local).all(|(s, l)| s > l),
        "overhead per round"
    );
    // The anchors' round (both designs on three seeds) runs in parallel: two slots save time.
    let widest = model["widest_round"].as_u64().unwrap();
    assert!(widest >= 2, "widest round {widest}");
    assert!(local[1] < local[0]);

    // Rerun: everything from the cache, the same rounds and the same model.
    let (again, model2) = run(&study);
    let keys = |l: &RoundLog| -> Vec<Vec<String>> {
        l.rounds
            .iter()
            .map(|r| r.tasks.iter().map(|t| t.request_key.clone()).collect())
            .collect()
    };
    assert_eq!(keys(&log), keys(&again));
    assert!(again
        .rounds
        .iter()
        .all(|r| r.tasks.iter().all(|t| !t.computed)));
    assert_eq!(predict_wall_s(&log, 4, 3.0), predict_wall_s(&again, 4, 3.0));
    assert_eq!(model["predictions"], model2["predictions"]);
}
