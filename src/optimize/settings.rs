//! Search settings with their allowed ranges.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::evaluator::Penalty;
use super::noise::NoiseSettings;
use super::search::SearchError;
use super::trust_qp::TrustNorm;

/// Search strategy.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Strategy {
    /// One Nelder–Mead run on the penalty cost (the baseline).
    PenaltyNelderMead,
    /// Nelder–Mead phases interleaved with clarabel trust-region sub-steps.
    NelderMeadTrustRegion,
}

/// Trust-region settings (scaled units). The ratio test and radius update follow Conn, Gould &
/// Toint 2000, Algorithm 6.1.1; the defaults (η₁ = 0.1, η₂ = 0.75, ×½, ×2) are common choices
/// within the ranges given there.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrustSettings {
    /// Initial radius Δ₀.
    pub radius0: f64,
    /// Smallest radius; below it sub-steps stop.
    pub radius_min: f64,
    /// Largest radius.
    pub radius_max: f64,
    /// Accept when actual/predicted ≥ this (η₁).
    pub eta_accept: f64,
    /// Grow Δ when actual/predicted ≥ this and the step reached the boundary (η₂).
    pub eta_grow: f64,
    /// Factor on Δ after a rejected step.
    pub shrink: f64,
    /// Factor on Δ after a very successful step.
    pub grow: f64,
    /// Proximal factor κ (μ = κ‖g‖/Δ).
    pub proximal: f64,
    /// Trust-region norm.
    pub norm: TrustNorm,
    /// Nearest evaluations used per model fit (0: 3(n + 1)).
    pub model_points: usize,
    /// Smallest objective gain a step must show to be accepted (objective units, ≥ 0): set it
    /// to the measured seed-to-seed spread so that no step is taken on noise.
    pub min_gain: f64,
}

impl Default for TrustSettings {
    fn default() -> Self {
        Self {
            radius0: 0.1,
            radius_min: 1e-4,
            radius_max: 0.5,
            eta_accept: 0.1,
            eta_grow: 0.75,
            shrink: 0.5,
            grow: 2.0,
            proximal: 1e-3,
            norm: TrustNorm::Box,
            model_points: 0,
            min_gain: 0.0,
        }
    }
}

/// Search settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SearchSettings {
    /// Most designs sent to the evaluator by this search (cache hits count: the path must not
    /// depend on what was cached).
    pub budget: usize,
    /// Strategy.
    pub strategy: Strategy,
    /// Axis step of the first simplex (scaled), in (0, 0.5].
    pub initial_step: f64,
    /// Nelder–Mead iterations per round (interleaved strategy).
    pub nm_iters_per_round: usize,
    /// Trust-region sub-steps per round (interleaved strategy).
    pub trust_steps_per_round: usize,
    /// Trust-region settings.
    pub trust: TrustSettings,
    /// Penalty weights and failure cost.
    pub penalty: Penalty,
    /// λ of the projection term `λ‖u − P(u)‖²`.
    pub projection_weight: f64,
    /// argmin's standard-deviation tolerance on the vertex costs.
    pub nm_sd_tolerance: f64,
    /// Constraint limits replacing the evaluator's (ε-constraint sweeps); empty otherwise.
    pub limit_overrides: BTreeMap<String, f64>,
    /// Beds per comparison and the scatter estimate (`super::noise`); the default (one bed, no
    /// replicates) treats every evaluation as exact.
    #[serde(default)]
    pub noise: NoiseSettings,
    /// Candidates evaluated together per trust-region sub-step, q ≥ 1 (`super::batch`): set it to
    /// the task slots an executor runs at once (a cluster's job-array width). A property of the
    /// search, never read from the executor, so results do not depend on where they run.
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub batch_width: usize,
}

fn one() -> usize {
    1
}

fn is_one(q: &usize) -> bool {
    *q == 1
}

/// Largest batch width.
pub const MAX_BATCH_WIDTH: usize = 1024;

impl SearchSettings {
    /// Defaults for a study with the given budget and penalty.
    pub fn new(budget: usize, strategy: Strategy, penalty: Penalty) -> Self {
        Self {
            budget,
            strategy,
            initial_step: 0.15,
            nm_iters_per_round: 6,
            trust_steps_per_round: 4,
            trust: TrustSettings::default(),
            penalty,
            projection_weight: 10.0,
            nm_sd_tolerance: 1e-12,
            limit_overrides: BTreeMap::new(),
            noise: NoiseSettings::default(),
            batch_width: 1,
        }
    }

    /// Checks every field against its allowed range.
    pub fn validate(&self) -> Result<(), SearchError> {
        let bad = |field: &'static str, value: f64, allowed: &'static str| {
            Err(SearchError::Setting {
                field,
                value,
                allowed,
            })
        };
        if self.budget == 0 {
            return bad("budget", 0.0, "≥ 1");
        }
        if !(self.initial_step > 0.0 && self.initial_step <= 0.5) {
            return bad("initial_step", self.initial_step, "(0, 0.5]");
        }
        if self.strategy == Strategy::NelderMeadTrustRegion && self.trust_steps_per_round == 0 {
            return bad(
                "trust_steps_per_round",
                0.0,
                "≥ 1 with the trust-region strategy",
            );
        }
        if self.nm_iters_per_round == 0 {
            return bad("nm_iters_per_round", 0.0, "≥ 1");
        }
        let t = &self.trust;
        if !(t.radius_min > 0.0
            && t.radius_min <= t.radius0
            && t.radius0 <= t.radius_max
            && t.radius_max <= 1.0)
        {
            return bad(
                "trust.radius0",
                t.radius0,
                "0 < radius_min ≤ radius0 ≤ radius_max ≤ 1",
            );
        }
        if !(t.eta_accept > 0.0 && t.eta_accept < t.eta_grow && t.eta_grow < 1.0) {
            return bad(
                "trust.eta_accept",
                t.eta_accept,
                "0 < eta_accept < eta_grow < 1",
            );
        }
        if !(t.shrink > 0.0 && t.shrink < 1.0) {
            return bad("trust.shrink", t.shrink, "(0, 1)");
        }
        if !(t.grow >= 1.0 && t.grow.is_finite()) {
            return bad("trust.grow", t.grow, "[1, ∞)");
        }
        if !(t.min_gain >= 0.0 && t.min_gain.is_finite()) {
            return bad("trust.min_gain", t.min_gain, "[0, ∞)");
        }
        if !(t.proximal > 0.0 && t.proximal.is_finite()) {
            return bad("trust.proximal", t.proximal, "(0, ∞)");
        }
        if !(self.projection_weight > 0.0 && self.projection_weight.is_finite()) {
            return bad("projection_weight", self.projection_weight, "(0, ∞)");
        }
        if !(self.nm_sd_tolerance >= 0.0 && self.nm_sd_tolerance.is_finite()) {
            return bad("nm_sd_tolerance", self.nm_sd_tolerance, "[0, ∞)");
        }
        for &l in self.limit_overrides.values() {
            if !(l > 0.0 && l.is_finite()) {
                return bad("limit_overrides", l, "(0, ∞)");
            }
        }
        if !(1..=MAX_BATCH_WIDTH).contains(&self.batch_width) {
            return bad("batch_width", self.batch_width as f64, "1 to 1024");
        }
        let z = &self.noise;
        if !(1..=64).contains(&z.max_beds) {
            return bad("noise.max_beds", z.max_beds as f64, "1 to 64");
        }
        if z.replicates == 1 || z.replicates > 64 {
            return bad(
                "noise.replicates",
                z.replicates as f64,
                "0 (no scatter estimate) or 2 to 64",
            );
        }
        if !(z.jitter > 0.0 && z.jitter <= 0.05) {
            return bad("noise.jitter", z.jitter, "(0, 0.05]");
        }
        self.penalty.validate()?;
        Ok(())
    }
}
