//! Resume after a kill: a search driven through the evaluation cache, stopped after k
//! evaluations, restarted, ends with the same result computing only the missing evaluations.

use std::sync::atomic::{AtomicUsize, Ordering};

use mbopt::optimize::{
    search, ConstraintValue, DesignSpace, EvalError, Evaluator, Outcome, Penalty, SearchError,
    SearchProblem, SearchSettings, Strategy, Variable,
};
use mbopt::pipeline::EngineVersion;
use mbopt::store::{Cache, Lookup, Origin};

/// The optimizer's outcomes kept in the evaluation cache (`mbopt::store::Cache`) by design vector, as a
/// study keeps its evaluations: a stored outcome is read back, a new one stored at once.
struct Cached<'a> {
    inner: &'a Problem,
    cache: Cache,
}

impl Cached<'_> {
    fn origin() -> Origin {
        Origin {
            engine: EngineVersion::current(),
            backend: "disc".into(),
        }
    }
}

impl Evaluator for Cached<'_> {
    fn evaluate(&self, x: &[f64]) -> Result<Outcome, EvalError> {
        let err = |e: mbopt::store::CacheError| EvalError::Cache {
            path: self.cache.dir().display().to_string(),
            reason: e.to_string(),
        };
        match self.cache.get::<_, Outcome>(&x, &Self::origin()) {
            Ok(Lookup::Hit(o)) => return Ok(o),
            Ok(Lookup::Miss { .. }) | Err(mbopt::store::CacheError::Corrupt { .. }) => {}
            Err(e) => return Err(err(e)),
        }
        let o = self.inner.evaluate(x)?;
        self.cache.put(&x, &Self::origin(), &o).map_err(err)?;
        Ok(o)
    }
}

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
            objective_se: None,
        })
    }
}

/// Entries of a cache directory (one `<request key>/<key>.json` file each).
fn entries(dir: &std::path::Path) -> Vec<std::path::PathBuf> {
    let mut out = Vec::new();
    for sub in std::fs::read_dir(dir).unwrap() {
        let sub = sub.unwrap().path();
        if sub.is_dir() {
            for e in std::fs::read_dir(&sub).unwrap() {
                let e = e.unwrap().path();
                if e.extension().is_some_and(|x| x == "json") {
                    out.push(e);
                }
            }
        }
    }
    out
}

fn files(dir: &std::path::Path) -> usize {
    entries(dir).len()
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
        let cached = Cached {
            inner,
            cache: Cache::open(dir).unwrap(),
        };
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
fn damaged_cache_entry_is_recomputed() {
    let dir = tempfile::tempdir().unwrap();
    let inner = Problem::new(usize::MAX);
    let cached = Cached {
        inner: &inner,
        cache: Cache::open(dir.path()).unwrap(),
    };
    let first = cached.evaluate(&[0.5, 0.5]).unwrap();
    // Truncate the one entry (not something `put` can leave behind: e.g. disk damage).
    let entry = entries(dir.path()).pop().unwrap();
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
