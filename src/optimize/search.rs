//! The search driver: evaluation bookkeeping (history, memo, budget, pre-check), the first
//! simplex around the anchors, and the rounds of trust-region sub-steps with a Nelder–Mead phase
//! after every round that accepts no step (see the module doc of `optimize`).
//!
//! Every candidate is first mapped into the feasible set of the box and the linear constraints
//! (Euclidean projection, [`DesignSpace::project`]); Nelder–Mead sees the extended cost
//! `cost(P(u)) + λ‖u − P(u)‖²`, whose minimizers are those of `cost` on the feasible set. A
//! design that fails the geometric pre-check costs `failure_cost` and never reaches the
//! evaluator. The same candidate (bit-identical physical vector) is evaluated once. Every choice
//! depends only on the outcomes, in a fixed order, so a search is deterministic given them.

use std::collections::HashMap;

use serde::{Deserialize, Serialize};
use thiserror::Error;

use super::batch::{challenge_order, coincide, next_radius, radius_ladder};
use super::evaluator::{EvalError, Evaluator, Outcome, PenaltyError};
use super::history::{Comparison, History, Proposer, Record};
use super::nelder_mead::{run_phase, simplex_around, PhaseEnd};
use super::noise::{next_action, paired_gain, BedPair, NextAction, Scatter};
use super::settings::{SearchSettings, Strategy};
use super::space::{DesignSpace, SpaceError};
use super::trust_qp::{
    fit_linear_model, trust_step, LinearModel, TrustNorm, TrustProblem, TrustStep,
};

/// Geometric pre-check on a physical design vector: `Err(reason)` if it cannot be constructed.
pub type Precheck<'a> = &'a (dyn Fn(&[f64]) -> Result<(), String> + Sync);

/// What went wrong in a search.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SearchError {
    #[error("setting `{field}` = {value}: allowed {allowed}")]
    Setting {
        field: &'static str,
        value: f64,
        allowed: &'static str,
    },
    #[error(transparent)]
    Penalty(#[from] PenaltyError),
    #[error(transparent)]
    Space(#[from] SpaceError),
    #[error("anchor #{index}: {reason}")]
    Anchor { index: usize, reason: String },
    #[error("no anchor given: the first simplex is built around at least one")]
    NoAnchor,
    #[error("evaluation of design #{record} stopped the search: {source}")]
    Evaluation { record: usize, source: EvalError },
    #[error("evaluator returned an invalid outcome for design #{record}: {reason}")]
    InvalidOutcome { record: usize, reason: String },
}

/// Why a search ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// The evaluation budget is spent.
    Budget,
    /// Nelder–Mead converged and the trust radius reached its minimum (or a round found nothing new).
    Converged,
}

/// Summary of one search (its records are in the [`History`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SearchResult {
    /// Index of the best record (see [`History::best`]).
    pub best: Option<usize>,
    /// Whether the best satisfies every constraint.
    pub best_feasible: bool,
    /// Designs this search sent to the evaluator.
    pub evaluations: usize,
    /// Trust-region steps proposed / accepted.
    pub trust_steps: usize,
    /// Accepted trust-region steps.
    pub trust_accepted: usize,
    /// Final trust radius.
    pub trust_radius: f64,
    /// Why it ended.
    pub stop: StopReason,
}

/// A search problem: the space, the evaluator, the pre-check and the anchors (physical).
pub struct SearchProblem<'a, E: Evaluator> {
    /// Design space.
    pub space: &'a DesignSpace,
    /// Expensive evaluation.
    pub evaluator: &'a E,
    /// Geometric pre-check.
    pub precheck: Precheck<'a>,
    /// Anchor designs (physical vectors), e.g. the literature and modified ploughs.
    pub anchors: Vec<Vec<f64>>,
}

enum Stop {
    Budget,
    /// Nelder–Mead kept proposing known designs (more cost calls than `STALL_CALLS × budget`).
    Stalled,
    Error(SearchError),
}

/// Evaluation bookkeeping shared by the phases.
struct Oracle<'a, 'h, E: Evaluator> {
    p: &'a SearchProblem<'a, E>,
    s: &'a SearchSettings,
    history: &'h mut History,
    memo: HashMap<Vec<u64>, usize>,
    stage: usize,
    used: usize,
    calls: usize,
    stop: Option<Stop>,
    /// The design the search stands on: moves only when a candidate's gain is resolved
    /// (`Self::challenge`).
    incumbent: Option<usize>,
    /// Design-to-design scatter on one bed.
    tau: Scatter,
}

/// Back-off of every linearized constraint (fraction of its limit), so that a step ending on a
/// linear constraint's boundary is feasible despite solver accuracy (clarabel: ~1e-8 relative)
/// and round-off; 1e-6 of a draft limit is far below any measurable force difference.
const CONSTRAINT_BACKOFF: f64 = 1e-6;

/// Cost calls allowed per unit of budget before a search counts as stalled (memo hits and
/// pre-check rejections cost no evaluation, so they need their own bound).
const STALL_CALLS: usize = 50;

fn bits(x: &[f64]) -> Vec<u64> {
    x.iter().map(|v| v.to_bits()).collect()
}

impl<E: Evaluator> Oracle<'_, '_, E> {
    /// Records for feasible scaled points (already projected) proposed by `proposers[k]`,
    /// evaluating the new ones as one batch. `None` entries: not evaluated because the budget
    /// ran out (then `self.stop` is set).
    fn evaluate(
        &mut self,
        us: &[Vec<f64>],
        proposers: &[Proposer],
    ) -> Result<Vec<Option<usize>>, Stop> {
        self.evaluate_in(us, proposers, false)
    }

    /// [`Self::evaluate`]; with `ranked` the new records challenge the incumbent best first
    /// ([`challenge_order`]) instead of in proposal order.
    fn evaluate_in(
        &mut self,
        us: &[Vec<f64>],
        proposers: &[Proposer],
        ranked: bool,
    ) -> Result<Vec<Option<usize>>, Stop> {
        let mut out = vec![None; us.len()];
        let mut pending: Vec<(usize, Vec<f64>, Vec<f64>)> = Vec::new();
        let mut pending_keys: HashMap<Vec<u64>, usize> = HashMap::new();
        let mut dup: Vec<(usize, usize)> = Vec::new();
        for (k, u) in us.iter().enumerate() {
            let x = self
                .p
                .space
                .to_physical(u)
                .map_err(|e| Stop::Error(e.into()))?;
            let key = bits(&x);
            if let Some(&i) = self.memo.get(&key) {
                out[k] = Some(i);
                continue;
            }
            if let Some(&j) = pending_keys.get(&key) {
                dup.push((k, j));
                continue;
            }
            if let Err(reason) = (self.p.precheck)(&x) {
                let i = self.push(
                    x.clone(),
                    u.clone(),
                    Outcome::Failed {
                        reason: format!("unconstructible: {reason}"),
                    },
                    false,
                    proposers[k],
                );
                self.memo.insert(key, i);
                out[k] = Some(i);
                continue;
            }
            if self.used + pending.len() >= self.s.budget {
                self.stop = Some(Stop::Budget);
                break;
            }
            pending_keys.insert(key, pending.len());
            pending.push((k, x, u.clone()));
        }
        let xs: Vec<Vec<f64>> = pending.iter().map(|p| p.1.clone()).collect();
        let results = if xs.is_empty() {
            vec![]
        } else {
            self.p.evaluator.evaluate_batch(&xs)
        };
        let mut first_err = None;
        let mut idx_of_pending = vec![None; pending.len()];
        for (j, ((k, x, u), r)) in pending.into_iter().zip(results).enumerate() {
            match r {
                Ok(o) => {
                    let record = self.history.records.len();
                    let o = o.sanitized().map_err(|reason| {
                        Stop::Error(SearchError::InvalidOutcome { record, reason })
                    })?;
                    let i = self.push(x.clone(), u, o, true, proposers[k]);
                    self.used += 1;
                    self.memo.insert(bits(&x), i);
                    out[k] = Some(i);
                    idx_of_pending[j] = Some(i);
                }
                Err(source) => {
                    if first_err.is_none() {
                        first_err = Some(SearchError::Evaluation {
                            record: self.history.records.len(),
                            source,
                        });
                    }
                }
            }
        }
        if let Some(e) = first_err {
            return Err(Stop::Error(e));
        }
        for (k, j) in dup {
            out[k] = idx_of_pending[j];
        }
        let mut order: Vec<usize> = idx_of_pending.into_iter().flatten().collect();
        if ranked {
            let new: Vec<(usize, Outcome)> = order.iter().map(|&i| (i, self.outcome(i))).collect();
            order = challenge_order(&new, &self.s.penalty);
        }
        for i in order {
            if self.history.records[i].proposer != Proposer::Replicate {
                let r = self.challenge(i);
                self.history.records[i].incumbent = self.incumbent;
                r?;
            } else {
                self.history.records[i].incumbent = self.incumbent;
            }
        }
        if let Some(Stop::Budget) = self.stop {
            return Err(Stop::Budget);
        }
        Ok(out)
    }

    fn push(
        &mut self,
        x: Vec<f64>,
        u: Vec<f64>,
        outcome: Outcome,
        evaluated: bool,
        proposer: Proposer,
    ) -> usize {
        self.history.records.push(Record {
            x,
            u,
            outcome,
            evaluated,
            proposer,
            stage: self.stage,
            beds: vec![],
            incumbent: self.incumbent,
        });
        self.history.records.len() - 1
    }

    /// Mean outcome over the record's beds, under the limit overrides.
    fn outcome(&self, i: usize) -> Outcome {
        self.history.records[i]
            .mean_outcome()
            .with_limits(&self.s.limit_overrides)
    }

    /// Evaluates records `rs` on bed `k` (each has beds 0..k already) as one batch.
    fn add_bed(&mut self, rs: &[usize], k: usize) -> Result<(), Stop> {
        if self.used + rs.len() > self.s.budget {
            self.stop = Some(Stop::Budget);
            return Err(Stop::Budget);
        }
        let xs: Vec<(Vec<f64>, usize)> = rs
            .iter()
            .map(|&r| (self.history.records[r].x.clone(), k))
            .collect();
        let results = self.p.evaluator.evaluate_on_beds(&xs);
        for (&r, res) in rs.iter().zip(results) {
            let o =
                res.map_err(|source| Stop::Error(SearchError::Evaluation { record: r, source }))?;
            let o = o
                .sanitized()
                .map_err(|reason| Stop::Error(SearchError::InvalidOutcome { record: r, reason }))?;
            self.history.records[r].beds.push(o);
            self.used += 1;
        }
        Ok(())
    }

    /// Paired bed data of records `a` and `b` over their shared beds (`None` if a bed failed);
    /// standard errors 0 when the noise settings take evaluations as exact.
    fn pairs(&self, a: usize, b: usize) -> Option<Vec<BedPair>> {
        let (ra, rb) = (&self.history.records[a], &self.history.records[b]);
        let n = ra.bed_count().min(rb.bed_count());
        let se = |o: &Outcome| {
            if self.s.noise.is_exact() {
                0.0
            } else {
                o.objective_se()
            }
        };
        (0..n)
            .map(|k| {
                let (oa, ob) = (ra.bed(k)?, rb.bed(k)?);
                Some(BedPair {
                    a: oa.objective()?,
                    se_a: se(oa),
                    b: ob.objective()?,
                    se_b: se(ob),
                })
            })
            .collect()
    }

    /// Candidate `c` against the incumbent: feasibility first (a feasible design beats an
    /// infeasible one; two infeasible ones by penalty cost); two feasible ones by the paired gain
    /// over shared beds, adding beds to both while [`next_action`] asks for them. Only a resolved
    /// gain moves the incumbent; every apparent gain (positive mean on the first look) is logged
    /// in `history.comparisons`.
    fn challenge(&mut self, c: usize) -> Result<(), Stop> {
        let Some(i) = self.incumbent else {
            self.incumbent = Some(c);
            return Ok(());
        };
        let (oc, oi) = (self.outcome(c), self.outcome(i));
        match (oi.is_feasible(), oc.is_feasible()) {
            (true, false) => return Ok(()),
            (false, true) => {
                self.incumbent = Some(c);
                return Ok(());
            }
            (false, false) => {
                if self.s.penalty.cost(&oc) < self.s.penalty.cost(&oi) {
                    self.incumbent = Some(c);
                }
                return Ok(());
            }
            (true, true) => {}
        }
        let mut first = true;
        loop {
            let Some(g) = self.pairs(c, i).and_then(|p| paired_gain(&p, &self.tau)) else {
                return Ok(());
            };
            if first && g.mean <= 0.0 {
                return Ok(());
            }
            first = false;
            let log = |o: &mut Self, accepted: bool| {
                o.history.comparisons.push(Comparison {
                    candidate: c,
                    incumbent: i,
                    gain: g,
                    accepted,
                })
            };
            match next_action(&g, self.s.noise.max_beds) {
                NextAction::Gain => {
                    let feasible = self.outcome(c).is_feasible();
                    if feasible {
                        self.incumbent = Some(c);
                    }
                    log(self, feasible);
                    return Ok(());
                }
                NextAction::NoGain => {
                    log(self, false);
                    return Ok(());
                }
                NextAction::MoreBeds => {
                    let k = g.n;
                    let need: Vec<usize> = [c, i]
                        .into_iter()
                        .filter(|&r| self.history.records[r].bed_count() == k)
                        .collect();
                    if let Err(stop) = self.add_bed(&need, k) {
                        log(self, false);
                        return Err(stop);
                    }
                }
            }
        }
    }

    fn cost_of(&self, i: usize) -> f64 {
        self.s.penalty.cost(&self.outcome(i))
    }

    /// The incumbent and whether it is feasible.
    fn best(&self) -> Option<(usize, bool)> {
        self.incumbent.map(|i| (i, self.outcome(i).is_feasible()))
    }

    /// Extended Nelder–Mead cost of a raw scaled point.
    fn nm_cost(&mut self, u: &[f64]) -> Option<f64> {
        if self.stop.is_some() {
            return None;
        }
        self.calls += 1;
        if self.calls > STALL_CALLS * self.s.budget {
            self.stop = Some(Stop::Stalled);
            return None;
        }
        let p = match self.p.space.project(u) {
            Ok(p) => p,
            Err(e) => {
                self.stop = Some(Stop::Error(e.into()));
                return None;
            }
        };
        let d2: f64 = u.iter().zip(&p).map(|(a, b)| (a - b).powi(2)).sum();
        match self.evaluate(&[p], &[Proposer::NelderMead]) {
            Ok(ix) => ix[0].map(|i| self.cost_of(i) + self.s.projection_weight * d2),
            Err(stop) => {
                self.stop = Some(stop);
                None
            }
        }
    }
}

/// Runs a search, appending to a fresh history.
pub fn search<E: Evaluator>(
    p: &SearchProblem<E>,
    s: &SearchSettings,
) -> Result<(History, SearchResult), SearchError> {
    let mut h = History::default();
    let r = search_into(p, s, &mut h, 0)?;
    Ok((h, r))
}

/// Runs a search appending to `history` (earlier records are reused: a design already in it is
/// not evaluated again, and models may use them). `stage` labels the new records.
pub fn search_into<E: Evaluator>(
    p: &SearchProblem<E>,
    s: &SearchSettings,
    history: &mut History,
    stage: usize,
) -> Result<SearchResult, SearchError> {
    s.validate()?;
    if p.anchors.is_empty() {
        return Err(SearchError::NoAnchor);
    }
    let n = p.space.dim();
    let mut anchors_u = Vec::new();
    for (index, a) in p.anchors.iter().enumerate() {
        let u = p.space.to_scaled(a).map_err(|e| SearchError::Anchor {
            index,
            reason: e.to_string(),
        })?;
        anchors_u.push(p.space.project(&u)?);
    }
    let mut memo = HashMap::new();
    for (i, r) in history.records.iter().enumerate() {
        memo.entry(bits(&r.x)).or_insert(i);
    }
    let incumbent = history.best(&s.penalty, &s.limit_overrides).map(|b| b.0);
    let tau = history.scatter.unwrap_or_else(Scatter::none);
    let mut o = Oracle {
        p,
        s,
        history,
        memo,
        stage,
        used: 0,
        calls: 0,
        stop: None,
        incumbent,
        tau,
    };
    let mut radius = s.trust.radius0;
    let mut counts = (0usize, 0usize);
    let result = drive(&mut o, &anchors_u, n, &mut radius, &mut counts);
    let stop = match result {
        Ok(()) => StopReason::Converged,
        Err(Stop::Budget) => StopReason::Budget,
        Err(Stop::Stalled) => StopReason::Converged,
        Err(Stop::Error(e)) => return Err(e),
    };
    let best = o.best();
    Ok(SearchResult {
        best: best.map(|b| b.0),
        best_feasible: best.is_some_and(|b| b.1),
        evaluations: o.used,
        trust_steps: counts.0,
        trust_accepted: counts.1,
        trust_radius: radius,
        stop,
    })
}

fn take_stop<E: Evaluator>(o: &mut Oracle<E>) -> Stop {
    o.stop.take().unwrap_or(Stop::Budget)
}

fn drive<E: Evaluator>(
    o: &mut Oracle<E>,
    anchors: &[Vec<f64>],
    n: usize,
    radius: &mut f64,
    counts: &mut (usize, usize),
) -> Result<(), Stop> {
    if o.s.noise.replicates >= 2 && o.history.scatter.is_none() {
        estimate_scatter(o, &anchors[0])?;
    }
    // First simplex: the anchors (up to n + 1), completed by axis steps from the first one.
    let given: Vec<Vec<f64>> = anchors.iter().skip(1).take(n).cloned().collect();
    let (verts, added) = simplex_around(&anchors[0], &given, o.s.initial_step);
    let mut simplex: Vec<Vec<f64>> = Vec::with_capacity(n + 1);
    for v in &verts {
        simplex.push(o.p.space.project(v).map_err(|e| Stop::Error(e.into()))?);
    }
    // One parallel batch: every anchor (also those left out of the simplex: they are reference
    // designs) and the axis steps.
    let mut batch: Vec<Vec<f64>> = anchors.to_vec();
    let mut proposers = vec![Proposer::Anchor; anchors.len()];
    batch.extend(simplex[verts.len() - added..].iter().cloned());
    proposers.extend(std::iter::repeat_n(Proposer::AxisStep, added));
    o.evaluate(&batch, &proposers)?;

    let interleave = o.s.strategy == Strategy::NelderMeadTrustRegion;
    let iters = if interleave {
        o.s.nm_iters_per_round as u64
    } else {
        u64::MAX
    };
    // Interleaving: trust-region sub-steps while they make progress; a Nelder–Mead phase
    // (restarted around the best design) whenever a sub-step phase accepts nothing.
    let mut progress = interleave;
    let mut first = true;
    loop {
        let before = o.history.records.len();
        let best_before = o.best().map(|b| b.0);
        let mut nm_end = None;
        if !progress {
            if !first {
                simplex = restart_simplex(o, *radius)?;
            }
            let tol = o.s.nm_sd_tolerance;
            let (_, end) = run_phase(simplex.clone(), iters, tol, &mut |u| o.nm_cost(u));
            if let Some(Stop::Stalled) = o.stop {
                return Ok(());
            }
            if end == PhaseEnd::Stopped {
                return Err(take_stop(o));
            }
            first = false;
            nm_end = Some(end);
            // A Nelder–Mead move of the best design re-opens the trust region to that distance.
            if let (Some(b0), Some((b1, _))) = (best_before, o.best()) {
                let d = o.history.records[b0]
                    .u
                    .iter()
                    .zip(&o.history.records[b1].u)
                    .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
                *radius = radius.max(d).min(o.s.trust.radius_max);
            }
        }
        if !interleave {
            return Ok(());
        }
        let accepted_before = counts.1;
        let at_min = trust_phase(o, n, radius, counts)?;
        progress = counts.1 > accepted_before;
        // Converged: Nelder–Mead ran and nothing new was evaluated, or Nelder–Mead converged /
        // left the best design where it was while the trust region is at its minimum.
        let nm_ran = nm_end.is_some();
        let best_same = o.best().map(|b| b.0) == best_before;
        if nm_ran
            && (o.history.records.len() == before
                || (at_min && (nm_end == Some(PhaseEnd::Converged) || best_same)))
        {
            return Ok(());
        }
        if first && !progress {
            // The first Nelder–Mead phase starts from the anchor simplex.
            continue;
        }
        first = false;
    }
}

/// Deterministic jitter factor in ±[½, 1] of component `i` of replicate `j` (splitmix64
/// finalizer): distinct replicates in any dimension.
fn jitter_factor(j: usize, i: usize) -> f64 {
    let mut h = (j as u64 + 1).wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ (i as u64 + 1);
    h = (h ^ (h >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    h = (h ^ (h >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    h ^= h >> 31;
    let m = 0.5 + 0.5 * ((h >> 11) as f64 / (1u64 << 53) as f64);
    if h & 1 == 0 {
        m
    } else {
        -m
    }
}

/// The anchor and `noise.replicates` jitters of it (every scaled coordinate moved by ½–1 ×
/// `jitter` either way, towards the inside of the cube) on bed 0, as one batch; their objectives give the scatter τ̂²
/// ([`Scatter::estimate`]).
fn estimate_scatter<E: Evaluator>(o: &mut Oracle<E>, anchor: &[f64]) -> Result<(), Stop> {
    let z = o.s.noise.clone();
    let mut batch = vec![anchor.to_vec()];
    let mut proposers = vec![Proposer::Anchor];
    for j in 0..z.replicates {
        let u: Vec<f64> = anchor
            .iter()
            .enumerate()
            .map(|(i, &a)| {
                let d = jitter_factor(j, i) * z.jitter;
                if (0.0..=1.0).contains(&(a + d)) {
                    a + d
                } else {
                    a - d
                }
            })
            .collect();
        batch.push(o.p.space.project(&u).map_err(|e| Stop::Error(e.into()))?);
        proposers.push(Proposer::Replicate);
    }
    let ix = o.evaluate(&batch, &proposers)?;
    let mut seen = std::collections::BTreeSet::new();
    let values: Vec<(f64, Option<f64>)> = ix
        .into_iter()
        .flatten()
        .filter(|i| seen.insert(*i))
        .filter_map(|i| {
            let r = &o.history.records[i];
            let f = r.outcome.objective().filter(|_| r.evaluated)?;
            Some((f, Some(r.outcome.objective_se())))
        })
        .collect();
    let tau = Scatter::estimate(&values).unwrap_or_else(Scatter::none);
    o.history.scatter = Some(tau);
    o.tau = tau;
    Ok(())
}

/// Simplex for the next phase: the best design and the nearest evaluated designs around it.
fn restart_simplex<E: Evaluator>(o: &mut Oracle<E>, radius: f64) -> Result<Vec<Vec<f64>>, Stop> {
    let (b, _) = o.best().ok_or(Stop::Budget)?;
    let centre = o.history.records[b].u.clone();
    let cands: Vec<Vec<f64>> = o
        .history
        .records
        .iter()
        .filter(|r| r.evaluated && r.proposer != Proposer::Replicate)
        .map(|r| r.u.clone())
        .collect();
    let (verts, added) = simplex_around(&centre, &cands, radius.max(o.s.trust.radius_min * 10.0));
    let mut simplex = Vec::with_capacity(verts.len());
    for v in verts {
        simplex.push(o.p.space.project(&v).map_err(|e| Stop::Error(e.into()))?);
    }
    if added > 0 {
        let k = simplex.len() - added;
        o.evaluate(&simplex[k..], &vec![Proposer::AxisStep; added])?;
    }
    Ok(simplex)
}

/// Up to `trust_steps_per_round` sub-steps. Returns whether the radius is at its minimum.
fn trust_phase<E: Evaluator>(
    o: &mut Oracle<E>,
    n: usize,
    radius: &mut f64,
    counts: &mut (usize, usize),
) -> Result<bool, Stop> {
    let t = o.s.trust.clone();
    let kmax = if t.model_points == 0 {
        3 * (n + 1)
    } else {
        t.model_points.max(n)
    };
    for _ in 0..o.s.trust_steps_per_round {
        if *radius <= t.radius_min {
            return Ok(true);
        }
        let Some((c, centre_feasible)) = o.best() else {
            return Ok(true);
        };
        let centre = o.history.records[c].u.clone();
        let oc = o.outcome(c);
        let Some(fc) = oc.objective() else {
            return Ok(true);
        };
        // Nearest evaluated designs (ties: earlier first), with their outcomes.
        let mut near: Vec<(f64, usize)> = o
            .history
            .records
            .iter()
            .enumerate()
            .filter(|(i, r)| {
                *i != c
                    && r.evaluated
                    && r.proposer != Proposer::Replicate
                    && matches!(r.outcome, Outcome::Evaluated { .. })
            })
            .map(|(i, r)| {
                (
                    r.u.iter()
                        .zip(&centre)
                        .map(|(a, b)| (a - b).powi(2))
                        .sum::<f64>(),
                    i,
                )
            })
            .collect();
        near.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        near.truncate(kmax);
        let fit = |val: &dyn Fn(&Outcome) -> Option<f64>, vc: f64| -> Option<LinearModel> {
            let pts: Vec<(Vec<f64>, f64)> = near
                .iter()
                .filter_map(|&(_, i)| {
                    val(&o.outcome(i)).map(|v| (o.history.records[i].u.clone(), v))
                })
                .collect();
            fit_linear_model(&centre, vc, &pts, *radius, true)
        };
        let Some(fmodel) = fit(&|x: &Outcome| x.objective(), fc) else {
            return Ok(false);
        };
        // Constraint models with their fitted isotropic curvature (kept when ≥ 0: a convex
        // bend the step must not overshoot), so the step keeps h(c) + aᵀd + ½κ‖d‖² ≤ −backoff.
        let mut cmodels = Vec::new();
        for cv in oc.constraints() {
            let name = cv.name.clone();
            let val = |x: &Outcome| x.constraint(&name).map(|c| c.normalized());
            let Some(mut m) = fit(&val, cv.normalized()) else {
                return Ok(false);
            };
            let kappa = m.curvature.max(0.0);
            m.value += CONSTRAINT_BACKOFF;
            cmodels.push((m, kappa));
        }
        let (a, b) = o.p.space.scaled_linear();
        let prob = TrustProblem {
            centre: &centre,
            objective: &fmodel,
            constraints: &cmodels,
            a,
            b,
            radius: *radius,
            norm: t.norm,
            proximal: t.proximal,
        };
        // The trials: the model step at Δ and, with q > 1, at the ladder's other radii
        // (`super::batch`), projected, coinciding ones once.
        let q = o.s.batch_width;
        let mut trials: Vec<(f64, TrustStep, Vec<f64>)> = Vec::new();
        for r in radius_ladder(*radius, q, &t) {
            if trials.len() == q {
                break;
            }
            let step = match trust_step(&TrustProblem { radius: r, ..prob }) {
                Ok(s) if s.predicted > 1e-12 * (1.0 + fc.abs()) => s,
                // Not solved, or no predicted gain (stationary for the model).
                _ => continue,
            };
            let trial: Vec<f64> = centre.iter().zip(&step.step).map(|(c, d)| c + d).collect();
            let trial =
                o.p.space
                    .project(&trial)
                    .map_err(|e| Stop::Error(e.into()))?;
            if q > 1
                && (coincide(&trial, &centre, r)
                    || trials.iter().any(|t| coincide(&trial, &t.2, r.min(t.0))))
            {
                continue;
            }
            trials.push((r, step, trial));
        }
        if trials.is_empty() {
            *radius = (*radius * t.shrink).max(t.radius_min);
            continue;
        }
        counts.0 += trials.len();
        let before = o.history.records.len();
        let us: Vec<Vec<f64>> = trials.iter().map(|t| t.2.clone()).collect();
        let ix = o.evaluate_in(&us, &vec![Proposer::TrustRegion; us.len()], true)?;
        // The accepted trial (radius, ratio, step reached its boundary): the one that moved the
        // incumbent by a resolved gain; from an infeasible centre, the first with a lower
        // penalty cost, preferring the new incumbent.
        let mut accepted: Option<(f64, f64, bool)> = None;
        let mut fallback: Option<(f64, f64, bool)> = None;
        for ((r, step, _), i) in trials.iter().zip(ix) {
            let i = i.ok_or(Stop::Budget)?;
            // A trial already in the history is no new information (with q = 1 it is judged as before).
            if !o.history.records[i].evaluated || (q > 1 && i < before) {
                continue;
            }
            let ot = o.outcome(i);
            let rho = if centre_feasible {
                // A gain only when the challenge resolved it (the trial is the incumbent now);
                // its size is the paired mean over the shared beds.
                let gain = o
                    .history
                    .comparisons
                    .iter()
                    .rev()
                    .find(|k| k.candidate == i && k.accepted)
                    .filter(|_| o.incumbent == Some(i))
                    .map_or(f64::NEG_INFINITY, |k| k.gain.mean);
                (ot.is_feasible() && gain >= t.min_gain)
                    .then_some(gain / step.predicted)
                    .filter(|rho| *rho >= t.eta_accept)
            } else {
                let (cc, ct) = (o.s.penalty.cost(&oc), o.s.penalty.cost(&ot));
                (ct < cc).then_some(t.eta_accept)
            };
            let Some(rho) = rho else { continue };
            let dn = match t.norm {
                TrustNorm::Box => step.step.iter().fold(0.0f64, |m, d| m.max(d.abs())),
                TrustNorm::Ball => step.step.iter().map(|d| d * d).sum::<f64>().sqrt(),
            };
            let a = (*r, rho, dn >= 0.99 * *r);
            if o.incumbent == Some(i) {
                accepted = Some(a);
            } else if fallback.is_none() {
                fallback = Some(a);
            }
        }
        let accepted = accepted.or(fallback);
        if accepted.is_some() {
            counts.1 += 1;
        }
        *radius = next_radius(*radius, accepted, &t);
    }
    Ok(*radius <= t.radius_min)
}
