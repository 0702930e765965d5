//! The synthetic problem of the batch-width measurement (`examples/batch_width.rs`,
//! `tests/suite/optimize_batch.rs`): no DEM. Three free variables, a concave objective whose optimum lies
//! on a constraint the evaluator reports (the optimizer does not know it is linear), and Gaussian
//! noise per bed: a bed effect shared by every design (common random numbers cancel it), the
//! design-to-design scatter τ and the within-evaluation error se (reported as the objective's
//! standard error).
//!
//! μ(a, b, c) = −(a − 1.6)² − ½(b − 2.4)² − 2(c − 0.8)², subject to a + b ≤ 3. Lagrange:
//! a = 1.6 − λ/2, b = 2.4 − λ, a + b = 3 → λ = 2/3, x* = (19/15, 26/15, 0.8), μ* = −1/3.
//!
//! [`Rounds`] wraps the evaluator and logs every call that evaluates something as one round (what a
//! job-array executor submits), so the round and evaluation at which the search's incumbent first
//! reached a target can be read off the history ([`to_target`]).
#![allow(dead_code)]

use std::collections::HashMap;
use std::sync::Mutex;

use mbopt::optimize::{
    search, ConstraintValue, DesignSpace, EvalError, Evaluator, History, NoiseSettings, Outcome,
    Penalty, SearchProblem, SearchResult, SearchSettings, Strategy, Variable,
};

/// splitmix64 finalizer (also the draws of `tests/suite/optimize_noise.rs`).
pub fn mix(mut h: u64) -> u64 {
    h = (h ^ (h >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    h = (h ^ (h >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    h ^ (h >> 31)
}

/// Standard normal draw from a hash of `parts` (Box–Muller on two splitmix64 uniforms).
pub fn gauss(parts: &[u64]) -> f64 {
    let mut h: u64 = 0x9e37_79b9_7f4a_7c15;
    for p in parts {
        h = mix(h ^ p.wrapping_add(0x632b_e59b_d9b4_e019));
    }
    let u1 = ((mix(h ^ 1) >> 11) as f64 + 0.5) / (1u64 << 53) as f64;
    let u2 = ((mix(h ^ 2) >> 11) as f64 + 0.5) / (1u64 << 53) as f64;
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

/// Hash of a design vector's bits.
pub fn key(x: &[f64]) -> u64 {
    x.iter().fold(0u64, |h, v| mix(h ^ v.to_bits()))
}

/// True objective μ.
pub fn mu(x: &[f64]) -> f64 {
    -(x[0] - 1.6).powi(2) - 0.5 * (x[1] - 2.4).powi(2) - 2.0 * (x[2] - 0.8).powi(2)
}

/// Constrained optimum x* and μ*.
pub const X_STAR: [f64; 3] = [19.0 / 15.0, 26.0 / 15.0, 0.8];
pub const MU_STAR: f64 = -1.0 / 3.0;
/// The anchors; the first is the base (μ = −4.82).
pub const ANCHORS: [[f64; 3]; 2] = [[0.4, 0.0, 0.3], [0.7, -0.4, 0.5]];

/// μ at a fraction `p` of the way from the base anchor to μ*.
pub fn target(p: f64) -> f64 {
    let m0 = mu(&ANCHORS[0]);
    m0 + p * (MU_STAR - m0)
}

/// The noisy evaluator: f(x, k) = μ(x) + 0.2 z_k + τ z(x, k) + se z'(x, k); constraint a + b ≤ 3.
pub struct Noisy {
    pub tau: f64,
    pub se: f64,
    pub seed: u64,
}

impl Noisy {
    pub fn at(&self, x: &[f64], k: usize) -> Outcome {
        let k = k as u64;
        let f = mu(x)
            + 0.2 * gauss(&[self.seed, k, 7])
            + self.tau * gauss(&[self.seed, k, key(x), 1])
            + self.se * gauss(&[self.seed, k, key(x), 2]);
        Outcome::Evaluated {
            objective: f,
            constraints: vec![ConstraintValue {
                name: "sum".into(),
                value: x[0] + x[1],
                limit: 3.0,
            }],
            objective_se: Some(self.se),
        }
    }
}

/// One round: the (design key, bed) pairs it evaluated.
pub type Round = Vec<(u64, usize)>;

/// [`Noisy`] with a round log.
pub struct Rounds {
    pub inner: Noisy,
    pub log: Mutex<Vec<Round>>,
}

impl Rounds {
    pub fn new(inner: Noisy) -> Self {
        Self {
            inner,
            log: Mutex::new(Vec::new()),
        }
    }

    fn round(&self, xs: &[(Vec<f64>, usize)]) -> Vec<Result<Outcome, EvalError>> {
        if !xs.is_empty() {
            let r = xs.iter().map(|(x, k)| (key(x), *k)).collect();
            self.log.lock().unwrap().push(r);
        }
        xs.iter().map(|(x, k)| Ok(self.inner.at(x, *k))).collect()
    }
}

impl Evaluator for Rounds {
    fn evaluate(&self, x: &[f64]) -> Result<Outcome, EvalError> {
        self.round(&[(x.to_vec(), 0)]).remove(0)
    }

    fn evaluate_batch(&self, xs: &[Vec<f64>]) -> Vec<Result<Outcome, EvalError>> {
        let b: Vec<(Vec<f64>, usize)> = xs.iter().map(|x| (x.clone(), 0)).collect();
        self.round(&b)
    }

    fn evaluate_on_beds(&self, xs: &[(Vec<f64>, usize)]) -> Vec<Result<Outcome, EvalError>> {
        self.round(xs)
    }
}

pub fn space() -> DesignSpace {
    DesignSpace::new(
        vec![
            Variable::free("a", 0.0, 2.0),
            Variable::free("b", -1.0, 3.0),
            Variable::free("c", 0.0, 1.0),
        ],
        vec![],
    )
    .unwrap()
}

/// The study defaults of `[search]` (4 beds, 4 replicates) with budget and batch width q.
pub fn settings(budget: usize, q: usize) -> SearchSettings {
    let mut s = SearchSettings::new(
        budget,
        Strategy::NelderMeadTrustRegion,
        Penalty::new(1000.0, 10.0).unwrap(),
    );
    s.noise = NoiseSettings {
        max_beds: 4,
        replicates: 4,
        jitter: 1e-3,
    };
    s.batch_width = q;
    s
}

/// One search on noise seed `seed`; returns its history, result and round log.
pub fn run(
    seed: u64,
    tau: f64,
    se: f64,
    s: &SearchSettings,
) -> (History, SearchResult, Vec<Round>) {
    let ev = Rounds::new(Noisy { tau, se, seed });
    let pre = |_: &[f64]| Ok(());
    let space = space();
    let (h, r) = search(
        &SearchProblem {
            space: &space,
            evaluator: &ev,
            precheck: &pre,
            anchors: ANCHORS.iter().map(|a| a.to_vec()).collect(),
        },
        s,
    )
    .unwrap();
    (h, r, ev.log.into_inner().unwrap())
}

/// (rounds, evaluations) until the incumbent's true μ first reached `target`, counting the round
/// that resolved the move (its extra beds included) and every evaluation up to its end; `None` if
/// it never did. The incumbent moves through the logged accepted comparisons (or is the first record
/// when that one reaches the target).
pub fn to_target(h: &History, rounds: &[Round], target: f64) -> Option<(usize, usize)> {
    let mut at: HashMap<(u64, usize), usize> = HashMap::new();
    for (j, r) in rounds.iter().enumerate() {
        for e in r {
            at.entry(*e).or_insert(j);
        }
    }
    let upto = |j: usize| (j + 1, rounds[..=j].iter().map(|r| r.len()).sum::<usize>());
    let first = h.records.iter().position(|r| r.evaluated)?;
    if mu(&h.records[first].x) >= target {
        return Some(upto(at[&(key(&h.records[first].x), 0)]));
    }
    let c = h
        .comparisons
        .iter()
        .find(|c| c.accepted && mu(&h.records[c.candidate].x) >= target)?;
    let x = &h.records[c.candidate].x;
    Some(upto(at[&(key(x), c.gain.n - 1)]))
}
