//! Design search on analytic problems with known constrained optima.

use std::sync::atomic::{AtomicUsize, Ordering};

use mbopt::optimize::{
    epsilon_sweep, history_front, search, ConstraintValue, DesignSpace, EvalError, Evaluator,
    History, LinearConstraint, Outcome, Penalty, SearchError, SearchProblem, SearchSettings,
    Strategy, Variable, LINEAR_TOL,
};

/// Deterministic pseudo-noise in [−1, 1] from the bits of x (splitmix64 finalizer).
fn noise(x: &[f64]) -> f64 {
    let mut h: u64 = 0x9e37_79b9_7f4a_7c15;
    for v in x {
        h ^= v.to_bits();
        h = (h ^ (h >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        h = (h ^ (h >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        h ^= h >> 31;
    }
    (h >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
}

/// A named analytic constraint g(x) ≤ limit.
type Constraint = (&'static str, fn(&[f64]) -> f64, f64);

/// Analytic evaluator: f(x) plus optional noise, constraints g(x) ≤ L; counts every call and
/// every call it should never have received.
struct Analytic {
    f: fn(&[f64]) -> f64,
    g: Vec<Constraint>,
    noise: f64,
    forbidden: fn(&[f64]) -> bool,
    calls: AtomicUsize,
    forbidden_calls: AtomicUsize,
}

impl Analytic {
    fn new(f: fn(&[f64]) -> f64, g: Vec<Constraint>) -> Self {
        Self {
            f,
            g,
            noise: 0.0,
            forbidden: |_| false,
            calls: AtomicUsize::new(0),
            forbidden_calls: AtomicUsize::new(0),
        }
    }
}

impl Evaluator for Analytic {
    fn evaluate(&self, x: &[f64]) -> Result<Outcome, EvalError> {
        self.calls.fetch_add(1, Ordering::SeqCst);
        if (self.forbidden)(x) {
            self.forbidden_calls.fetch_add(1, Ordering::SeqCst);
        }
        Ok(Outcome::Evaluated {
            objective: (self.f)(x) + self.noise * noise(x),
            constraints: self
                .g
                .iter()
                .map(|(n, g, l)| ConstraintValue {
                    name: n.to_string(),
                    value: g(x),
                    limit: *l,
                })
                .collect(),
            objective_se: None,
        })
    }
}

fn two_vars() -> Vec<Variable> {
    vec![
        Variable::free("a", 0.0, 2.0),
        Variable::free("b", -1.0, 3.0),
    ]
}

/// Problem L: max −(a − 1.6)² − ½(b − 2.4)² subject to a + b ≤ 3, reported by the evaluator
/// (the optimizer does not know it is linear). Lagrange: a = 1.6 + λ/2, b = 2.4 + λ, a + b = 3
/// → λ = −2/3: x* = (19/15, 26/15).
fn problem_linear() -> (DesignSpace, Analytic, [f64; 2]) {
    let space = DesignSpace::new(two_vars(), vec![]).unwrap();
    let ev = Analytic::new(
        |x| -(x[0] - 1.6).powi(2) - 0.5 * (x[1] - 2.4).powi(2),
        vec![("sum", |x| x[0] + x[1], 3.0)],
    );
    (space, ev, [19.0 / 15.0, 26.0 / 15.0])
}

/// Problem L with the constraint a + b ≤ 3 in the design space instead (known, never violated).
fn problem_linear_in_space() -> (DesignSpace, Analytic, [f64; 2]) {
    let space = DesignSpace::new(
        two_vars(),
        vec![LinearConstraint {
            name: "sum".into(),
            coeffs: vec![("a".into(), 1.0), ("b".into(), 1.0)],
            rhs: 3.0,
        }],
    )
    .unwrap();
    let ev = Analytic::new(
        |x| -(x[0] - 1.6).powi(2) - 0.5 * (x[1] - 2.4).powi(2),
        vec![],
    );
    (space, ev, [19.0 / 15.0, 26.0 / 15.0])
}

/// Problem N: max −(a − 2)² − (b − 2)² subject to a² + b² ≤ 2 (reported by the evaluator):
/// the projection of (2, 2) on the circle of radius √2, x* = (1, 1).
fn problem_nonlinear() -> (DesignSpace, Analytic, [f64; 2]) {
    let space = DesignSpace::new(two_vars(), vec![]).unwrap();
    let ev = Analytic::new(
        |x| -(x[0] - 2.0).powi(2) - (x[1] - 2.0).powi(2),
        vec![("g", |x| x[0] * x[0] + x[1] * x[1], 2.0)],
    );
    (space, ev, [1.0, 1.0])
}

fn settings(budget: usize, strategy: Strategy) -> SearchSettings {
    SearchSettings::new(budget, strategy, Penalty::new(1000.0, 10.0).unwrap())
}

fn anchors() -> Vec<Vec<f64>> {
    vec![vec![0.4, 0.0], vec![0.7, -0.4]]
}

/// Evaluations until the best feasible design so far is within `tol` (Euclidean, physical) of
/// `xstar`; `None` if never.
fn evals_to(history: &History, xstar: &[f64; 2], tol: f64) -> Option<usize> {
    let mut best = f64::NEG_INFINITY;
    let mut best_x = None;
    let mut k = 0;
    for r in &history.records {
        if !r.evaluated {
            continue;
        }
        k += 1;
        if r.outcome.is_feasible() && r.outcome.objective().unwrap() > best {
            best = r.outcome.objective().unwrap();
            best_x = Some(r.x.clone());
        }
        if let Some(x) = &best_x {
            if ((x[0] - xstar[0]).powi(2) + (x[1] - xstar[1]).powi(2)).sqrt() <= tol {
                return Some(k);
            }
        }
    }
    None
}

fn dist(x: &[f64], y: &[f64; 2]) -> f64 {
    ((x[0] - y[0]).powi(2) + (x[1] - y[1]).powi(2)).sqrt()
}

fn run(
    space: &DesignSpace,
    ev: &Analytic,
    s: &SearchSettings,
) -> (History, mbopt::optimize::SearchResult) {
    let pre = |_: &[f64]| Ok(());
    let p = SearchProblem {
        space,
        evaluator: ev,
        precheck: &pre,
        anchors: anchors(),
    };
    search(&p, s).unwrap()
}

/// 1 % of the smaller variable range (a ∈ [0, 2]): a design resolution finer than any plough
/// parameter needs.
const TOL: f64 = 0.02;

#[test]
fn trust_region_beats_penalty_nelder_mead_on_active_linear_constraint() {
    let (space, ev, xstar) = problem_linear();
    let (h_tr, r_tr) = run(&space, &ev, &settings(120, Strategy::NelderMeadTrustRegion));
    let (h_nm, _) = run(&space, &ev, &settings(120, Strategy::PenaltyNelderMead));
    let k_tr = evals_to(&h_tr, &xstar, TOL);
    let k_nm = evals_to(&h_nm, &xstar, TOL);
    eprintln!(
        "linear: trust {k_tr:?} (accepted {}/{}), NM {k_nm:?}",
        r_tr.trust_accepted, r_tr.trust_steps
    );
    let k_tr = k_tr.expect("trust-region search reaches x*");
    assert!(
        k_tr < k_nm.unwrap_or(usize::MAX),
        "trust {k_tr} vs NM {k_nm:?}"
    );
    let best = &h_tr.records[r_tr.best.unwrap()];
    assert!(dist(&best.x, &xstar) <= TOL, "{:?}", best.x);
}

#[test]
fn trust_region_beats_penalty_nelder_mead_on_active_nonlinear_constraint() {
    let (space, ev, xstar) = problem_nonlinear();
    let (h_tr, r_tr) = run(&space, &ev, &settings(120, Strategy::NelderMeadTrustRegion));
    let (h_nm, _) = run(&space, &ev, &settings(120, Strategy::PenaltyNelderMead));
    let k_tr = evals_to(&h_tr, &xstar, TOL);
    let k_nm = evals_to(&h_nm, &xstar, TOL);
    eprintln!(
        "nonlinear: trust {k_tr:?} (accepted {}/{}), NM {k_nm:?}",
        r_tr.trust_accepted, r_tr.trust_steps
    );
    let k_tr = k_tr.expect("trust-region search reaches x*");
    assert!(
        k_tr < k_nm.unwrap_or(usize::MAX),
        "trust {k_tr} vs NM {k_nm:?}"
    );
    let best = &h_tr.records[r_tr.best.unwrap()];
    assert!(
        best.outcome.is_feasible() && dist(&best.x, &xstar) <= TOL,
        "{:?}",
        best.x
    );
}

#[test]
fn noisy_objective_still_ends_near_optimum() {
    for (name, (space, mut ev, xstar)) in [
        ("linear", problem_linear()),
        ("nonlinear", problem_nonlinear()),
    ] {
        ev.noise = 1e-3;
        let (h, r) = run(&space, &ev, &settings(120, Strategy::NelderMeadTrustRegion));
        let best = &h.records[r.best.unwrap()];
        eprintln!(
            "noisy {name}: best {:?} dist {}",
            best.x,
            dist(&best.x, &xstar)
        );
        assert!(best.outcome.is_feasible());
        // Noise of amplitude ε hides objective differences below ~2ε: with curvatures ≥ 1 that is
        // a radius √(2·2e-3) ≈ 0.06 around x*; 2·TOL = 0.04 is tighter than that bound.
        assert!(dist(&best.x, &xstar) <= 2.0 * TOL, "{name}: {:?}", best.x);
    }
}

#[test]
fn unconstructible_and_linear_infeasible_designs_never_reach_the_evaluator() {
    // a + b ≤ 3 is a known linear constraint; b > 2 is "unconstructible" (pre-check), and the
    // unconstrained optimum (1.6, 2.4) lies in both forbidden regions, so the search pushes into
    // them. The evaluator counts every call it should never have received.
    for strategy in [Strategy::NelderMeadTrustRegion, Strategy::PenaltyNelderMead] {
        let (space, mut ev, xstar) = problem_linear_in_space();
        // LINEAR_TOL is in scaled units along the unit-normalized row; the physical row a + b
        // has scaled coefficients (2, 4), so the physical tolerance is √20·LINEAR_TOL < 5·LINEAR_TOL.
        ev.forbidden = |x| x[0] + x[1] > 3.0 + 5.0 * LINEAR_TOL || x[1] > 2.0;
        let pre = |x: &[f64]| {
            if x[1] > 2.0 {
                Err(format!("b = {} > 2", x[1]))
            } else {
                Ok(())
            }
        };
        let p = SearchProblem {
            space: &space,
            evaluator: &ev,
            precheck: &pre,
            anchors: anchors(),
        };
        let (h, r) = search(&p, &settings(120, strategy)).unwrap();
        assert_eq!(ev.forbidden_calls.load(Ordering::SeqCst), 0, "{strategy:?}");
        assert_eq!(ev.calls.load(Ordering::SeqCst), h.evaluations());
        // The pre-check was exercised (the test could fail), and rejected designs carry a reason.
        let rejected = h.records.iter().filter(|r| !r.evaluated).count();
        assert!(rejected > 0, "{strategy:?}: pre-check never triggered");
        assert!(h
            .records
            .iter()
            .filter(|r| !r.evaluated)
            .all(|r| r.x[1] > 2.0));
        let best = &h.records[r.best.unwrap()];
        eprintln!(
            "{strategy:?}: {} evaluations, {rejected} rejected, best {:?}",
            h.evaluations(),
            best.x
        );
        assert!(dist(&best.x, &xstar) <= TOL, "{strategy:?}: {:?}", best.x);
    }
}

/// Evaluator whose simulation "fails" (e.g. an unstable DEM run) for b > 1.5: the search
/// penalizes those designs and carries on.
struct FailsRight(Analytic);
impl Evaluator for FailsRight {
    fn evaluate(&self, x: &[f64]) -> Result<Outcome, EvalError> {
        if x[1] > 1.5 {
            return Ok(Outcome::Failed {
                reason: "unstable".into(),
            });
        }
        // Non-finite results are turned into failures by the search, never NaN costs.
        if x[1] > 1.4 {
            return Ok(Outcome::Evaluated {
                objective: f64::NAN,
                constraints: vec![],
                objective_se: None,
            });
        }
        self.0.evaluate(x)
    }
}

#[test]
fn failed_evaluations_are_penalized_not_fatal() {
    let (space, ev, xstar) = problem_nonlinear();
    let ev = FailsRight(ev);
    let pre = |_: &[f64]| Ok(());
    // The failing region b > 1.5 lies across the path from the anchors to x* = (1, 1).
    let p = SearchProblem {
        space: &space,
        evaluator: &ev,
        precheck: &pre,
        anchors: anchors(),
    };
    let (h, r) = search(&p, &settings(120, Strategy::NelderMeadTrustRegion)).unwrap();
    let failed = h
        .records
        .iter()
        .filter(|r| r.evaluated && matches!(r.outcome, Outcome::Failed { .. }))
        .count();
    eprintln!("failures: {failed} of {}", h.evaluations());
    assert!(
        failed > 0,
        "the failing region was never visited: the test would prove nothing"
    );
    let best = &h.records[r.best.unwrap()];
    assert!(dist(&best.x, &xstar) <= TOL, "{:?}", best.x);
}

#[test]
fn same_history_on_one_and_two_threads() {
    let (space, mut ev, _) = problem_nonlinear();
    ev.noise = 1e-3;
    let json = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let (h, r) =
            pool.install(|| run(&space, &ev, &settings(60, Strategy::NelderMeadTrustRegion)));
        // serde_json's shortest round-trip floats: equal text ⇔ bit-identical numbers.
        (
            serde_json::to_string(&h).unwrap(),
            serde_json::to_string(&r).unwrap(),
        )
    };
    assert_eq!(json(1), json(2));
}

/// Front problem: max I = a + b subject to draft D = a² + b² ≤ ε on [0, 1]²: by Cauchy–Schwarz
/// I ≤ √(2D), attained at a = b = √(ε/2), so the front is I*(ε) = √(2ε).
#[test]
fn epsilon_sweep_traces_known_front() {
    let space = DesignSpace::new(
        vec![Variable::free("a", 0.0, 1.0), Variable::free("b", 0.0, 1.0)],
        vec![],
    )
    .unwrap();
    let ev = Analytic::new(
        |x| x[0] + x[1],
        vec![("draft", |x| x[0] * x[0] + x[1] * x[1], 1.0)],
    );
    let pre = |_: &[f64]| Ok(());
    let p = SearchProblem {
        space: &space,
        evaluator: &ev,
        precheck: &pre,
        anchors: vec![vec![0.05, 0.05], vec![0.1, 0.0]],
    };
    let ladder = [0.1, 0.2, 0.4, 0.8];
    let (h, levels) = epsilon_sweep(
        &p,
        &settings(30, Strategy::NelderMeadTrustRegion),
        "draft",
        &ladder,
    )
    .unwrap();
    for lv in &levels {
        let best = &h.records[lv.result.best.unwrap()];
        let d = best.outcome.constraint("draft").unwrap().value;
        let i = best.outcome.objective().unwrap();
        let target = (2.0 * lv.limit).sqrt();
        eprintln!(
            "ε = {}: I = {i:.5} (I* = {target:.5}), D = {d:.5}, {} evals",
            lv.limit, lv.result.evaluations
        );
        assert!(lv.result.best_feasible && d <= lv.limit);
        // 0.5 % of I*: the front is flat to first order along the limit, so this is a tight test.
        assert!(
            i >= target * (1.0 - 5e-3),
            "ε = {}: I = {i} < {target}",
            lv.limit
        );
    }
    // Front of all evaluations: sorted by draft, strictly increasing inversion, every point
    // below the theoretical front, and the ladder optima on it.
    let front = history_front(&h, "draft", true);
    let pts: Vec<(f64, f64)> = front
        .iter()
        .map(|&i| {
            (
                h.records[i].outcome.constraint("draft").unwrap().value,
                h.records[i].outcome.objective().unwrap(),
            )
        })
        .collect();
    assert!(pts.windows(2).all(|w| w[0].0 < w[1].0 && w[0].1 < w[1].1));
    assert!(pts.iter().all(|(d, i)| *i <= (2.0 * d).sqrt() + 1e-12));
    for lv in &levels {
        let best = lv.result.best.unwrap();
        let on_front = front.contains(&best);
        let dominated_by = pts.iter().any(|&(d, i)| {
            let b = &h.records[best].outcome;
            d <= b.constraint("draft").unwrap().value && i >= b.objective().unwrap()
        });
        assert!(on_front || dominated_by);
    }
    // Shared history: no design evaluated twice across levels.
    let mut xs: Vec<Vec<u64>> = h
        .records
        .iter()
        .map(|r| r.x.iter().map(|v| v.to_bits()).collect())
        .collect();
    let n = xs.len();
    xs.sort();
    xs.dedup();
    assert_eq!(xs.len(), n);
}

#[test]
fn bad_settings_and_anchors_are_typed_errors() {
    let (space, ev, _) = problem_nonlinear();
    let pre = |_: &[f64]| Ok(());
    let mut s = settings(10, Strategy::NelderMeadTrustRegion);
    s.initial_step = 0.9;
    let p = SearchProblem {
        space: &space,
        evaluator: &ev,
        precheck: &pre,
        anchors: anchors(),
    };
    let e = search(&p, &s).unwrap_err();
    assert!(
        e.to_string().contains("initial_step") && e.to_string().contains("(0, 0.5]"),
        "{e}"
    );
    let p = SearchProblem {
        space: &space,
        evaluator: &ev,
        precheck: &pre,
        anchors: vec![vec![0.1]],
    };
    assert!(matches!(
        search(&p, &settings(10, Strategy::PenaltyNelderMead)),
        Err(SearchError::Anchor { index: 0, .. })
    ));
    let p = SearchProblem {
        space: &space,
        evaluator: &ev,
        precheck: &pre,
        anchors: vec![],
    };
    assert!(matches!(
        search(&p, &settings(10, Strategy::PenaltyNelderMead)),
        Err(SearchError::NoAnchor)
    ));
    assert_eq!(ev.calls.load(Ordering::SeqCst), 0);
}

#[test]
fn ball_trust_region_and_fixed_variables() {
    // Problem N with a third, fixed variable between a and b, and the 2-norm (SOCP) trust region.
    let space = DesignSpace::new(
        vec![
            Variable::free("a", 0.0, 2.0),
            Variable::fixed("q_mm", 0.0, 100.0, 40.0),
            Variable::free("b", -1.0, 3.0),
        ],
        vec![],
    )
    .unwrap();
    let mut ev = Analytic::new(
        |x| -(x[0] - 2.0).powi(2) - (x[2] - 2.0).powi(2),
        vec![("g", |x| x[0] * x[0] + x[2] * x[2], 2.0)],
    );
    ev.forbidden = |x| x.len() != 3 || x[1] != 40.0;
    let mut s = settings(120, Strategy::NelderMeadTrustRegion);
    s.trust.norm = mbopt::optimize::TrustNorm::Ball;
    let pre = |_: &[f64]| Ok(());
    let p = SearchProblem {
        space: &space,
        evaluator: &ev,
        precheck: &pre,
        anchors: vec![vec![0.4, 40.0, 0.0], vec![0.7, 40.0, -0.4]],
    };
    let (h, r) = search(&p, &s).unwrap();
    assert_eq!(ev.forbidden_calls.load(Ordering::SeqCst), 0);
    let best = &h.records[r.best.unwrap()];
    let k = {
        let h2 = History {
            records: h
                .records
                .iter()
                .map(|r| {
                    let mut r = r.clone();
                    r.x = vec![r.x[0], r.x[2]];
                    r
                })
                .collect(),
            ..Default::default()
        };
        evals_to(&h2, &[1.0, 1.0], TOL)
    };
    eprintln!("ball: {k:?} evaluations to x*, best {:?}", best.x);
    assert!(
        best.outcome.is_feasible() && dist(&[best.x[0], best.x[2]], &[1.0, 1.0]) <= TOL,
        "{:?}",
        best.x
    );
}

/// Seven variables like the plough (γ0, θ0, Δθ, q, Δh, two semi-axes), scaled alike:
/// max −Σ wᵢ(xᵢ − 0.9)² subject to Σ xᵢ² ≤ 7·0.5² (a sphere of radius r = 0.5√7 around 0).
/// KKT: xᵢ = 0.9 wᵢ/(wᵢ + λ) with λ > 0 set by Σ xᵢ² = r²; solved below by bisection on λ.
#[test]
fn seven_variables_with_active_nonlinear_constraint() {
    const W: [f64; 7] = [1.0, 2.0, 0.5, 1.5, 1.0, 3.0, 0.8];
    let r2 = 7.0 * 0.25;
    let x_of = |lam: f64| W.map(|w| 0.9 * w / (w + lam));
    let (mut lo, mut hi) = (0.0, 100.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if x_of(mid).iter().map(|x| x * x).sum::<f64>() > r2 {
            lo = mid
        } else {
            hi = mid
        }
    }
    let xstar = x_of(hi);
    let vars: Vec<Variable> = (0..7)
        .map(|i| Variable::free(&format!("x{i}"), 0.0, 1.0))
        .collect();
    let space = DesignSpace::new(vars, vec![]).unwrap();
    let ev = Analytic::new(
        |x| {
            -x.iter()
                .zip(W)
                .map(|(x, w)| w * (x - 0.9).powi(2))
                .sum::<f64>()
        },
        vec![("g", |x| x.iter().map(|x| x * x).sum::<f64>(), 7.0 * 0.25)],
    );
    let pre = |_: &[f64]| Ok(());
    let anchors = vec![vec![0.2; 7], vec![0.3, 0.1, 0.2, 0.25, 0.15, 0.2, 0.1]];
    let to_tol = |strategy| {
        let p = SearchProblem {
            space: &space,
            evaluator: &ev,
            precheck: &pre,
            anchors: anchors.clone(),
        };
        let (h, r) = search(&p, &settings(300, strategy)).unwrap();
        let mut k = 0;
        let mut best = f64::NEG_INFINITY;
        let mut hit = None;
        for rec in h.records.iter().filter(|r| r.evaluated) {
            k += 1;
            if rec.outcome.is_feasible() && rec.outcome.objective().unwrap() > best {
                best = rec.outcome.objective().unwrap();
                let d = rec
                    .x
                    .iter()
                    .zip(&xstar)
                    .map(|(a, b)| (a - b).powi(2))
                    .sum::<f64>()
                    .sqrt();
                if d <= TOL && hit.is_none() {
                    hit = Some(k);
                }
            }
        }
        let b = &h.records[r.best.unwrap()];
        let d =
            b.x.iter()
                .zip(&xstar)
                .map(|(a, b)| (a - b).powi(2))
                .sum::<f64>()
                .sqrt();
        (hit, d, h.evaluations())
    };
    let (k_tr, d_tr, n_tr) = to_tol(Strategy::NelderMeadTrustRegion);
    let (k_nm, d_nm, n_nm) = to_tol(Strategy::PenaltyNelderMead);
    eprintln!("7-D: trust {k_tr:?} (final dist {d_tr:.2e}, {n_tr} evals), NM {k_nm:?} (final dist {d_nm:.2e}, {n_nm} evals)");
    let k_tr = k_tr.expect("trust-region search reaches x*");
    assert!(k_tr < k_nm.unwrap_or(usize::MAX));
}

#[test]
fn min_gain_gates_trust_steps() {
    // On problem N no step can gain more than f* − f(first centre) = −2 − (−4.52) = 2.52 (the
    // best initial design is the axis step (0.4, 0.6)): a floor of 10 rejects every sub-step,
    // a zero floor accepts some.
    let (space, ev, _) = problem_nonlinear();
    let mut s = settings(40, Strategy::NelderMeadTrustRegion);
    let (_, r) = run(&space, &ev, &s);
    assert!(r.trust_accepted > 0);
    s.trust.min_gain = 10.0;
    let (_, r) = run(&space, &ev, &s);
    assert!(r.trust_steps > 0 && r.trust_accepted == 0, "{r:?}");
}
