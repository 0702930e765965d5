//! The search on a synthetic noisy objective with known optimum and known noise: every accepted
//! step is a gain resolved at 95 % over shared beds, a real step ≫ noise is found, a fake one (pure
//! noise) is rejected at ≈ 95 %, the paired interval covers the true difference at ≈ 95 %, and a
//! killed noisy search resumes without redoing an evaluation.

use crate::batch_problem;

use std::sync::atomic::{AtomicUsize, Ordering};

use batch_problem::{gauss, key};

use mbopt::optimize::{
    paired_gain, search, BedPair, DesignSpace, EvalError, Evaluator, History, NoiseSettings,
    Outcome, Penalty, Scatter, SearchError, SearchProblem, SearchResult, SearchSettings, Strategy,
    Variable,
};
use mbopt::pipeline::EngineVersion;
use mbopt::store::{Cache, Lookup, Origin};

/// f(x, k) = μ(x) + c_k + τ·z(x, k) + se·z'(x, k): a bed effect c_k shared by every design (common
/// random numbers cancel it), the design-to-design scatter τ and the within-evaluation error se
/// (reported as the objective's standard error).
struct Noisy {
    mu: fn(&[f64]) -> f64,
    tau: f64,
    se: f64,
    seed: u64,
    calls: AtomicUsize,
}

impl Noisy {
    fn new(mu: fn(&[f64]) -> f64, tau: f64, se: f64, seed: u64) -> Self {
        Self {
            mu,
            tau,
            se,
            seed,
            calls: AtomicUsize::new(0),
        }
    }

    fn at(&self, x: &[f64], k: usize) -> Outcome {
        self.calls.fetch_add(1, Ordering::SeqCst);
        let k = k as u64;
        let bed = 0.2 * gauss(&[self.seed, k, 7]);
        let f = (self.mu)(x)
            + bed
            + self.tau * gauss(&[self.seed, k, key(x), 1])
            + self.se * gauss(&[self.seed, k, key(x), 2]);
        Outcome::Evaluated {
            objective: f,
            constraints: vec![],
            objective_se: Some(self.se),
        }
    }
}

impl Evaluator for Noisy {
    fn evaluate(&self, x: &[f64]) -> Result<Outcome, EvalError> {
        Ok(self.at(x, 0))
    }

    fn evaluate_on_beds(&self, xs: &[(Vec<f64>, usize)]) -> Vec<Result<Outcome, EvalError>> {
        xs.iter().map(|(x, k)| Ok(self.at(x, *k))).collect()
    }
}

fn space() -> DesignSpace {
    DesignSpace::new(
        vec![
            Variable::free("a", 0.0, 2.0),
            Variable::free("b", -1.0, 3.0),
        ],
        vec![],
    )
    .unwrap()
}

fn settings(budget: usize) -> SearchSettings {
    let mut s = SearchSettings::new(
        budget,
        Strategy::NelderMeadTrustRegion,
        Penalty::new(1000.0, 10.0).unwrap(),
    );
    s.noise = NoiseSettings {
        max_beds: 6,
        replicates: 6,
        jitter: 1e-3,
    };
    s
}

fn run(ev: &impl Evaluator, s: &SearchSettings) -> Result<(History, SearchResult), SearchError> {
    let pre = |_: &[f64]| Ok(());
    let space = space();
    search(
        &SearchProblem {
            space: &space,
            evaluator: ev,
            precheck: &pre,
            anchors: vec![vec![0.4, 0.0], vec![0.7, -0.4]],
        },
        s,
    )
}

/// μ with its optimum at (1.6, 2.4), 4.32 above the first anchor.
fn bowl(x: &[f64]) -> f64 {
    -(x[0] - 1.6).powi(2) - 0.5 * (x[1] - 2.4).powi(2)
}

/// The incumbent moved only through accepted comparisons, each resolved at 95 % (recomputed from the
/// stored beds and scatter), and the search's best is the last of them (or the first anchor).
fn check_every_gain_resolved(h: &History, r: &SearchResult) -> (usize, usize) {
    let tau = h.scatter.expect("scatter estimated");
    let mut incumbent = 0;
    let mut accepted = 0;
    for c in &h.comparisons {
        let (a, b) = (&h.records[c.candidate], &h.records[c.incumbent]);
        let beds: Vec<BedPair> = (0..c.gain.n)
            .map(|k| BedPair {
                a: a.bed(k).unwrap().objective().unwrap(),
                se_a: a.bed(k).unwrap().objective_se(),
                b: b.bed(k).unwrap().objective().unwrap(),
                se_b: b.bed(k).unwrap().objective_se(),
            })
            .collect();
        assert_eq!(paired_gain(&beds, &tau).unwrap(), c.gain);
        assert_eq!(
            c.incumbent, incumbent,
            "challenges are against the incumbent"
        );
        if c.accepted {
            assert!(c.gain.ci95_low > 0.0, "{c:?}");
            incumbent = c.candidate;
            accepted += 1;
        }
    }
    assert_eq!(r.best, Some(incumbent));
    (accepted, h.comparisons.len())
}

#[test]
fn real_steps_far_above_the_noise_are_found_and_every_gain_is_resolved() {
    // Pair noise: √(2(τ² + se²)) = 0.032 per bed; the optimum is 4.32 above the anchor.
    let ev = Noisy::new(bowl, 0.02, 0.01, 1);
    let (h, r) = run(&ev, &settings(150)).unwrap();
    let (accepted, challenges) = check_every_gain_resolved(&h, &r);
    let best = &h.records[r.best.unwrap()];
    let tau = h.scatter.unwrap();
    eprintln!(
        "bowl: τ̂ = {:.4} (true 0.02, {} dof), {accepted} of {challenges} challenges accepted, \
         {} evaluations ({} beds beyond the first), best {:?} μ = {:.4}",
        tau.std(),
        tau.dof,
        r.evaluations,
        h.records.iter().map(|r| r.beds.len()).sum::<usize>(),
        best.x,
        bowl(&best.x)
    );
    assert_eq!(ev.calls.load(Ordering::SeqCst), r.evaluations);
    // The true gain found is ≥ 4.2 of 4.32 (the last 0.1 is near the noise: 3 pair SDs).
    assert!(bowl(&best.x) - bowl(&[0.4, 0.0]) > 4.2, "{:?}", best.x);
    assert!(
        h.records.iter().any(|r| !r.beds.is_empty()),
        "extra beds were used"
    );
}

#[test]
fn fake_gains_of_pure_noise_are_rejected_at_95_percent() {
    // μ ≡ 0: every apparent gain is noise; over 24 searches count how often one is accepted.
    let (mut accepted, mut challenges) = (0, 0);
    for seed in 0..24 {
        let ev = Noisy::new(|_| 0.0, 0.03, 0.01, 100 + seed);
        let (h, r) = run(&ev, &settings(60)).unwrap();
        let (a, c) = check_every_gain_resolved(&h, &r);
        accepted += a;
        challenges += c;
    }
    let rate = accepted as f64 / challenges as f64;
    // Binomial SE of the rate at p = 0.05 over ≥ 200 challenges: ≤ 0.016.
    eprintln!("flat: {accepted} of {challenges} apparent gains accepted ({rate:.3})");
    assert!(challenges >= 200, "{challenges}");
    assert!(rate <= 0.08, "fake gains accepted at {rate:.3}");
}

#[test]
fn paired_interval_covers_the_true_difference() {
    // A − B = 0.05 on 3 shared beds, τ = 0.03 estimated each time from 6 replicates, se = 0.01:
    // the 95 % interval covers 0.05 in 95 % ± 1 % of 2000 trials (binomial SE 0.5 %).
    let (tau, se, delta) = (0.03, 0.01, 0.05);
    let mut covered = 0;
    let trials = 2000;
    for t in 0..trials as u64 {
        let reps: Vec<(f64, Option<f64>)> = (0..6)
            .map(|j| {
                let v = tau * gauss(&[t, j, 1]) + se * gauss(&[t, j, 2]);
                (v, Some(se))
            })
            .collect();
        let sc = Scatter::estimate(&reps).unwrap();
        let beds: Vec<BedPair> = (0..3u64)
            .map(|k| {
                let bed = gauss(&[t, k, 9]);
                BedPair {
                    a: delta + bed + tau * gauss(&[t, k, 3]) + se * gauss(&[t, k, 4]),
                    se_a: se,
                    b: bed + tau * gauss(&[t, k, 5]) + se * gauss(&[t, k, 6]),
                    se_b: se,
                }
            })
            .collect();
        let g = paired_gain(&beds, &sc).unwrap();
        if g.ci95_low <= delta && delta <= g.ci95_high {
            covered += 1;
        }
    }
    let c = covered as f64 / trials as f64;
    eprintln!("coverage {c:.3}");
    assert!((0.935..=0.99).contains(&c), "coverage {c}");
}

/// The noisy objective through the evaluation cache, keyed by (design, bed); `abort_at`: the k-th
/// computed evaluation and every later one fail as if the process had been killed.
struct Cached<'a> {
    inner: &'a Noisy,
    cache: Cache,
    abort_at: usize,
    computed: AtomicUsize,
}

impl Cached<'_> {
    fn one(&self, x: &[f64], k: usize) -> Result<Outcome, EvalError> {
        let origin = Origin {
            engine: EngineVersion::current(),
            backend: "noisy".into(),
        };
        let err = |e: mbopt::store::CacheError| EvalError::Cache {
            path: self.cache.dir().display().to_string(),
            reason: e.to_string(),
        };
        let key = (x.to_vec(), k);
        if let Lookup::Hit(o) = self.cache.get::<_, Outcome>(&key, &origin).map_err(err)? {
            return Ok(o);
        }
        if self.computed.fetch_add(1, Ordering::SeqCst) >= self.abort_at {
            return Err(EvalError::Interrupted {
                reason: "killed".into(),
            });
        }
        let o = self.inner.at(x, k);
        self.cache.put(&key, &origin, &o).map_err(err)?;
        Ok(o)
    }
}

impl Evaluator for Cached<'_> {
    fn evaluate(&self, x: &[f64]) -> Result<Outcome, EvalError> {
        self.one(x, 0)
    }

    fn evaluate_on_beds(&self, xs: &[(Vec<f64>, usize)]) -> Vec<Result<Outcome, EvalError>> {
        xs.iter().map(|(x, k)| self.one(x, *k)).collect()
    }
}

#[test]
fn killed_noisy_search_resumes_without_redoing_evaluations() {
    let inner = Noisy::new(bowl, 0.02, 0.01, 5);
    let s = settings(60);
    let go = |dir: &std::path::Path, abort_at: usize| {
        let c = Cached {
            inner: &inner,
            cache: Cache::open(dir).unwrap(),
            abort_at,
            computed: AtomicUsize::new(0),
        };
        let r = run(&c, &s);
        (r, c.computed.load(Ordering::SeqCst).min(abort_at))
    };
    let ref_dir = tempfile::tempdir().unwrap();
    let ((h_ref, r_ref), n) = match go(ref_dir.path(), usize::MAX) {
        (Ok(hr), n) => (hr, n),
        (Err(e), _) => panic!("{e}"),
    };
    assert_eq!(n, r_ref.evaluations);
    assert!(h_ref.records.iter().any(|r| !r.beds.is_empty()));
    // Killed in the replicate batch and later, during a comparison's extra beds.
    for k in [3, 30] {
        let dir = tempfile::tempdir().unwrap();
        let (r, done) = go(dir.path(), k);
        assert!(r.is_err());
        assert_eq!(done, k);
        let (r, computed) = go(dir.path(), usize::MAX);
        let (h, r) = r.unwrap();
        assert_eq!(computed, n - k, "nothing redone");
        assert_eq!(
            serde_json::to_string(&h).unwrap(),
            serde_json::to_string(&h_ref).unwrap()
        );
        assert_eq!(r, r_ref);
    }
}

#[test]
fn exact_settings_ignore_standard_errors() {
    // One bed, no replicates: the incumbent is the best so far even when every evaluation reports a
    // standard error far above the differences (as a deterministic search, e.g. `mbopt pareto`).
    let ev = Noisy::new(bowl, 0.0, 0.0, 3);
    struct Loud<'a>(&'a Noisy);
    impl Evaluator for Loud<'_> {
        fn evaluate(&self, x: &[f64]) -> Result<Outcome, EvalError> {
            let mut o = self.0.at(x, 0);
            if let Outcome::Evaluated { objective_se, .. } = &mut o {
                *objective_se = Some(100.0);
            }
            Ok(o)
        }
    }
    let mut s = settings(40);
    s.noise = NoiseSettings::default();
    let (h, r) = run(&Loud(&ev), &s).unwrap();
    let best = h.best(&s.penalty, &s.limit_overrides).unwrap().0;
    assert_eq!(r.best, Some(best));
    assert!(r.trust_accepted > 0 && h.comparisons.iter().any(|c| c.accepted));
}
