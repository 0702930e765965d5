//! Design search (DESIGN.md §8): Nelder–Mead (argmin) on the scaled design vector, started from a
//! simplex around the anchor designs, interleaved with clarabel trust-region sub-steps on local
//! linear models of the objective and constraints; Pareto front and ε-constraint sweep.
//!
//! The search sees the ploughing simulation only through [`Evaluator`]; it never touches files
//! (the evaluation cache lives in `crate::study::cache`).

pub mod evaluator;
mod nelder_mead;
pub mod pareto;
mod qp;
pub mod search;
pub mod space;
pub mod trust_qp;

pub use evaluator::{ConstraintValue, EvalError, Evaluator, Outcome, Penalty, PenaltyError};
pub use pareto::{epsilon_sweep, history_front, non_dominated, SweepLevel};
pub use search::{
    search, search_into, History, Precheck, Proposer, Record, SearchError, SearchProblem,
    SearchResult, SearchSettings, StopReason, Strategy, TrustSettings,
};
pub use space::{DesignSpace, LinearConstraint, SpaceError, Variable, LINEAR_TOL};
pub use trust_qp::TrustNorm;
