//! Resume after a kill: a search driven through the evaluation cache, stopped after k
//! evaluations, restarted, ends with the same result computing only the missing evaluations.

use std::sync::atomic::{AtomicUsize, Ordering};

use mbopt::optimize::{
    search, ConstraintValue, DesignSpace, EvalError, Evaluator, Outcome, Penalty, SearchError,
    SearchProblem, SearchSettings, Strategy, Variable,
};
use mbopt::study::cache::{Cache, CachedEvaluator};

/// max −(a − 2)² − (b − 2)² + noise subject to a² + b² ≤ 2; `abort_at`: the k-th call (0-based)
/// and every later one fail as if the process had been killed.
struct Problem {
    calls: AtomicUsize,
    abort_at: usize,
}

impl Problem {
    fn new(abort_at: usize) -> Self {
        Self {
            calls: AtomicUsize::new(0),
            abort_at,
        }
    }
}

impl Evaluator for Problem {
    fn fingerprint(&self) -> serde_json::Value {
        serde_json::json!({ "problem": "disc", "seed": 11 })
    }
    fn evaluate(&self, x: &[f64]) -> Result<Outcome, EvalError> {
        let k = self.calls.fetch_add(1, Ordering::SeqCst);
        if k >= self.abort_at {
            return Err(EvalError::Interrupted {
                reason: format!("killed at evaluation {k}"),
            });
        }
        // Deterministic pseudo-noise (a DEM result depends on the packing).
        let noise = ((x[0] * 1e4).sin() * (x[1] * 7e3).cos()) * 1e-3;
        Ok(Outcome::Evaluated {
            objective: -(x[0] - 2.0).powi(2) - (x[1] - 2.0).powi(2) + noise,
            constraints: vec![ConstraintValue {
                name: "g".into(),
                value: x[0] * x[0] + x[1] * x[1],
                limit: 2.0,
            }],
        })
    }
}

fn files(dir: &std::path::Path) -> usize {
    std::fs::read_dir(dir)
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .file_name()
                .to_string_lossy()
                .ends_with(".json")
        })
        .count()
}

#[test]
fn killed_search_resumes_to_the_same_result() {
    let space = DesignSpace::new(
        vec![
            Variable::free("a", 0.0, 2.0),
            Variable::free("b", -1.0, 3.0),
        ],
        vec![],
    )
    .unwrap();
    let s = SearchSettings::new(
        40,
        Strategy::NelderMeadTrustRegion,
        Penalty::new(1000.0, 10.0).unwrap(),
    );
    let pre = |_: &[f64]| Ok(());
    let anchors = vec![vec![0.4, 0.0], vec![0.7, -0.4]];
    let run = |inner: &Problem, dir: &std::path::Path| {
        let cached = CachedEvaluator::new(inner, Cache::open(dir).unwrap(), space.names());
        let p = SearchProblem {
            space: &space,
            evaluator: &cached,
            precheck: &pre,
            anchors: anchors.clone(),
        };
        search(&p, &s)
    };

    // Uninterrupted reference, through its own cache.
    let ref_dir = tempfile::tempdir().unwrap();
    let full = Problem::new(usize::MAX);
    let (h_ref, r_ref) = run(&full, ref_dir.path()).unwrap();
    let n = full.calls.load(Ordering::SeqCst);
    assert_eq!(n, h_ref.evaluations());
    assert!(n > 12, "the search must run past the kill point");

    // Killed after k evaluations: inside the first parallel batch (anchors and axis steps,
    // 3 designs) and later, in the sequential trust-region/Nelder–Mead steps.
    for k in [2, 9] {
        let dir = tempfile::tempdir().unwrap();
        let killed = Problem::new(k);
        let e = run(&killed, dir.path()).unwrap_err();
        assert!(
            matches!(
                e,
                SearchError::Evaluation {
                    source: EvalError::Interrupted { .. },
                    ..
                }
            ),
            "{e}"
        );
        assert_eq!(files(dir.path()), k, "every finished evaluation is on disk");

        // Restart: same history and result, only the missing evaluations computed.
        let resumed = Problem::new(usize::MAX);
        let (h, r) = run(&resumed, dir.path()).unwrap();
        assert_eq!(resumed.calls.load(Ordering::SeqCst), n - k);
        assert_eq!(
            serde_json::to_string(&h).unwrap(),
            serde_json::to_string(&h_ref).unwrap()
        );
        assert_eq!(r, r_ref);
        assert_eq!(files(dir.path()), n);
    }

    // A third run on a complete cache computes nothing.
    let dir = ref_dir;
    let again = Problem::new(0);
    let (h3, _) = run(&again, dir.path()).unwrap();
    assert_eq!(again.calls.load(Ordering::SeqCst), 0);
    assert_eq!(h3, h_ref);
}

#[test]
fn cache_key_separates_evaluator_inputs() {
    // Two evaluators that differ only in their fingerprint must not share cache entries.
    struct Seeded(u64, AtomicUsize);
    impl Evaluator for Seeded {
        fn fingerprint(&self) -> serde_json::Value {
            serde_json::json!({ "seed": self.0 })
        }
        fn evaluate(&self, x: &[f64]) -> Result<Outcome, EvalError> {
            self.1.fetch_add(1, Ordering::SeqCst);
            Ok(Outcome::Evaluated {
                objective: x[0] + self.0 as f64,
                constraints: vec![],
            })
        }
    }
    let dir = tempfile::tempdir().unwrap();
    let names = vec!["a".to_string()];
    let a = Seeded(1, AtomicUsize::new(0));
    let b = Seeded(2, AtomicUsize::new(0));
    let ca = CachedEvaluator::new(&a, Cache::open(dir.path()).unwrap(), names.clone());
    let cb = CachedEvaluator::new(&b, Cache::open(dir.path()).unwrap(), names.clone());
    assert_eq!(ca.evaluate(&[0.5]).unwrap().objective(), Some(1.5));
    assert_eq!(cb.evaluate(&[0.5]).unwrap().objective(), Some(2.5));
    assert_eq!(ca.evaluate(&[0.5]).unwrap().objective(), Some(1.5));
    assert_eq!(
        (a.1.load(Ordering::SeqCst), b.1.load(Ordering::SeqCst)),
        (1, 1)
    );
    // Non-finite designs are refused (they have no canonical form).
    assert!(matches!(
        ca.evaluate(&[f64::NAN]),
        Err(EvalError::Cache { .. })
    ));
}

#[test]
fn damaged_cache_entry_is_recomputed() {
    let dir = tempfile::tempdir().unwrap();
    let inner = Problem::new(usize::MAX);
    let cached = CachedEvaluator::new(
        &inner,
        Cache::open(dir.path()).unwrap(),
        vec!["a".into(), "b".into()],
    );
    let first = cached.evaluate(&[0.5, 0.5]).unwrap();
    // Truncate the one entry (not something `put` can leave behind: e.g. disk damage).
    let entry = std::fs::read_dir(dir.path())
        .unwrap()
        .next()
        .unwrap()
        .unwrap()
        .path();
    let text = std::fs::read_to_string(&entry).unwrap();
    std::fs::write(&entry, &text[..text.len() / 2]).unwrap();
    let again = cached.evaluate(&[0.5, 0.5]).unwrap();
    assert_eq!(
        inner.calls.load(Ordering::SeqCst),
        2,
        "recomputed, not read from the damaged file"
    );
    assert_eq!(again, first);
    assert_eq!(
        std::fs::read_to_string(&entry).unwrap(),
        text,
        "entry rewritten whole"
    );
}
