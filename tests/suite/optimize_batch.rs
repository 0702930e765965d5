//! Batch width q of the search (`SearchSettings::batch_width`, `mbopt::optimize` module doc) on the
//! synthetic noisy problem of `tests/suite/batch_problem.rs`: wider rounds reach the target in fewer rounds,
//! a batched search is deterministic and spends its budget exactly, and a bad width is refused with the
//! field named (in the settings and in a study file).

use crate::batch_problem;
use crate::common;

use batch_problem::{run, settings, target, to_target};
use mbopt::optimize::{NoiseSettings, StopReason, Strategy};
use mbopt::study::StudyPlan;

/// Mean rounds until the incumbent first reached fraction `p` of the gain, over noise seeds 0..24 of a
/// case of `examples/batch_width.rs` (`paired`: the study defaults, else one bed taken as exact); a seed
/// that never reaches it counts its search's total rounds (a lower bound). Also how many seeds reached it.
fn rounds_to_target(q: usize, tau: f64, se: f64, paired: bool, p: f64) -> (f64, usize) {
    let mut s = settings(150, q);
    if !paired {
        s.noise = NoiseSettings::default();
    }
    let m = target(p);
    let mut sum = 0.0;
    let mut reached = 0;
    for seed in 0..24 {
        let (h, _, log) = run(seed, tau, se, &s);
        match to_target(&h, &log, m) {
            Some((r, _)) => {
                sum += r as f64;
                reached += 1;
            }
            None => sum += log.len() as f64,
        }
    }
    (sum / 24.0, reached)
}

#[test]
fn wider_batches_reach_the_target_in_fewer_rounds() {
    // Low noise taken as exact, 99.5 % of the gain: every seed reaches it at q = 1, 2, 4
    // (results/batch-width: 11.2, 8.4, 5.2 rounds, SE ≤ 0.2).
    let low: Vec<(f64, usize)> = [1, 2, 4]
        .iter()
        .map(|&q| rounds_to_target(q, 0.002, 0.001, false, 0.995))
        .collect();
    // Noisy with the study defaults, 98 % of the gain (results/batch-width: q = 1 reaches it on half the
    // seeds, q = 4 on nearly all, in about a third of the rounds).
    let noisy: Vec<(f64, usize)> = [1, 4]
        .iter()
        .map(|&q| rounds_to_target(q, 0.02, 0.01, true, 0.98))
        .collect();
    eprintln!(
        "rounds (seeds reaching of 24): low noise q = 1, 2, 4 {low:?}; noisy q = 1, 4 {noisy:?}"
    );
    assert!(low.iter().all(|r| r.1 == 24), "{low:?}");
    assert!(low[1].0 < 0.85 * low[0].0, "q = 2 vs 1: {low:?}");
    assert!(low[2].0 < 0.7 * low[1].0, "q = 4 vs 2: {low:?}");
    assert!(
        noisy[1].0 < 0.5 * noisy[0].0 && noisy[1].1 > noisy[0].1,
        "{noisy:?}"
    );
}

#[test]
fn batched_search_is_deterministic_and_spends_the_budget_exactly() {
    for q in [2, 4] {
        let s = settings(40, q);
        let (h1, r1, log1) = run(3, 0.02, 0.01, &s);
        let (h2, r2, log2) = run(3, 0.02, 0.01, &s);
        assert_eq!(
            serde_json::to_string(&h1).unwrap(),
            serde_json::to_string(&h2).unwrap()
        );
        assert_eq!((r1.clone(), log1.clone()), (r2, log2));
        assert_eq!(r1.stop, StopReason::Budget, "q = {q}");
        assert_eq!(r1.evaluations, 40, "q = {q}");
        let calls: usize = log1.iter().map(|r| r.len()).sum();
        assert_eq!(calls, 40, "q = {q}: the evaluator saw exactly the budget");
        // After the anchor and simplex rounds, some round held several new designs (a trial batch).
        assert!(r1.trust_steps > r1.trust_accepted, "{r1:?}");
        assert!(
            log1.iter()
                .skip(2)
                .any(|r| (2..=q).contains(&r.iter().filter(|e| e.1 == 0).count())),
            "q = {q}"
        );
    }
}

#[test]
fn batch_width_zero_is_refused() {
    let mut s = settings(50, 0);
    s.strategy = Strategy::NelderMeadTrustRegion;
    let e = s.validate().unwrap_err().to_string();
    assert!(e.contains("batch_width") && e.contains("1 to 1024"), "{e}");
    // A study file: the message names the file, the field, the value and the range.
    let dir = tempfile::tempdir().unwrap();
    let r = common::root();
    let text = std::fs::read_to_string(r.join("studies/search.toml")).unwrap();
    let text = text
        .replace("\"../", &format!("\"{}/", r.display()))
        .replace(
            "\"literature-tiny",
            &format!("\"{}/studies/literature-tiny", r.display()),
        )
        .replace(
            "\"modified-tiny",
            &format!("\"{}/studies/modified-tiny", r.display()),
        );
    for (width, ok) in [("0", false), ("1025", false), ("4", true)] {
        let p = dir.path().join(format!("study-{width}.toml"));
        let t = text.replace("[search]\n", &format!("[search]\nbatch_width = {width}\n"));
        std::fs::write(&p, t).unwrap();
        match StudyPlan::load(&p) {
            Ok(plan) => {
                assert!(ok, "width {width} accepted");
                assert_eq!(plan.settings(10, 0.0).batch_width, 4);
            }
            Err(e) => {
                let m = e.to_string();
                assert!(!ok, "width {width}: {m}");
                for w in [
                    p.display().to_string().as_str(),
                    "search.batch_width",
                    width,
                    "1 … 1024",
                ] {
                    assert!(m.contains(w), "`{w}` missing in: {m}");
                }
            }
        }
    }
}
