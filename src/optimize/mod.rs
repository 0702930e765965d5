//! Design search (docs/design.md §8). The ploughing simulation is seen only through [`Evaluator`];
//! this module never touches files (the evaluation cache is `crate::store`).
//!
//! **Space.** Named variables with physical bounds, any of them fixed, mapped affinely to the
//! unit cube; linear feasibility constraints `A x ≤ b` (e.g. θ0 + Δθ ≤ 89°) in physical units.
//! Every candidate is projected onto the box ∩ linear set (a clarabel QP) before anything else,
//! then passed through the geometric pre-check: an unconstructible design gets the finite
//! `failure_cost` and never reaches the evaluator.
//!
//! **Start.** The first simplex is the anchors (the literature and modified designs) completed
//! by axis steps; it is evaluated as one parallel batch.
//!
//! **Trust-region sub-steps** (the main engine). Around the best feasible design so far, local
//! models of the objective and of each constraint `hᵢ = gᵢ/Lᵢ − 1` are fitted by weighted least
//! squares over the nearest evaluations: a gradient and one isotropic curvature each. Clarabel
//! then solves `max gᵀd − ½μ‖d‖²` subject to `hᵢ + aᵢᵀd + ½κᵢ‖d‖² ≤ 0` (second-order cones),
//! the linear constraints, the box and a trust region (∞-norm box or 2-norm ball); `μ` is the
//! objective's fitted concavity, at least a small proximal term. A step is accepted when the
//! evaluated design is feasible and its gain is at least η₁ of the predicted gain; the radius
//! shrinks after a rejection and grows after a very good step to the boundary. A failed solve
//! (status not `Solved`) is a rejected step.
//!
//! **Batch width** (`batch`). With `SearchSettings::batch_width` q > 1 a sub-step evaluates q
//! trials in one batch (one executor round): the model step at Δ and the same program's steps at
//! 2Δ, Δ/2, 4Δ, Δ/4, … (within the radius bounds), projected, duplicates dropped. They challenge
//! the incumbent best first; the radius follows the accepted trial's own radius and ratio, or
//! shrinks as after one rejection when none is accepted. Nelder–Mead stays sequential (argmin
//! asks for one point at a time). q = 1 is the one-trial sub-step.
//!
//! **Nelder–Mead** (argmin 0.11) on the penalty cost `−f + Σ wᵢ max(0, gᵢ/Lᵢ − 1)²` runs
//! whenever a round of sub-steps accepts nothing (a poor model, noise, a kink), restarted from a
//! simplex of the nearest evaluated designs around the best one, for a few iterations; then
//! sub-steps resume. `Strategy::PenaltyNelderMead` runs Nelder–Mead alone (the baseline).
//!
//! **Noise** (`noise`). Every design's k-th bed is the same (common random numbers). The search
//! stands on an incumbent that moves only on a resolved gain: a feasible candidate that looks
//! better is compared with it paired over shared beds, beds added to both while the 95 % interval
//! straddles 0 and could still resolve (up to `NoiseSettings::max_beds`); the design-to-design
//! scatter on one bed comes from jittered replicates of the first anchor. The trust region is
//! centred on the incumbent and accepts a step only if the trial became the incumbent;
//! Nelder–Mead sees each design's mean over its beds. Every bed evaluation counts against the
//! budget. With the default settings (one bed, no replicates) every evaluation is taken as exact
//! and the incumbent is the best design so far.
//!
//! **Bookkeeping.** Every proposal is a [`Record`] (physical and scaled vector, outcome, whether
//! it was evaluated, which step proposed it); a bit-identical design is never evaluated twice;
//! every choice depends only on outcomes in a fixed order, so a search is deterministic on any
//! thread count and a resumed search (outcomes from the cache) repeats the interrupted one.
//! [`epsilon_sweep`] maximizes the objective for a ladder of limits on one constraint (e.g.
//! draft), warm-starting each level from the best design feasible for it, over one shared history;
//! [`history_front`] is the non-dominated set of (constraint ↓, objective ↑) of all evaluations.

mod batch;
pub mod evaluator;
pub mod history;
mod nelder_mead;
pub mod noise;
pub mod pareto;
mod qp;
pub mod search;
pub mod settings;
pub mod space;
pub mod trust_qp;

pub use evaluator::{ConstraintValue, EvalError, Evaluator, Outcome, Penalty, PenaltyError};
pub use history::{Comparison, History, Proposer, Record};
pub use noise::{paired_gain, BedPair, NoiseSettings, PairedGain, Scatter};
pub use pareto::{epsilon_sweep, history_front, non_dominated, SweepLevel};
pub use search::{
    search, search_into, Precheck, SearchError, SearchProblem, SearchResult, StopReason,
};
pub use settings::{SearchSettings, Strategy, TrustSettings};
pub use space::{DesignSpace, LinearConstraint, SpaceError, Variable, LINEAR_TOL};
pub use trust_qp::TrustNorm;
