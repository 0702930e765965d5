//! Studies: a study file's plan, the evaluator in front of the evaluation cache, the design search and its
//! verification, the Pareto sweep, the fidelity study's analysis and the paper reproduction, with seed
//! statistics. No printing and no files here: commands pass callbacks and write the reports
//! (`crate::outputs`).

pub mod anchors;
pub mod evaluator;
pub mod executor;
pub mod fidelity;
pub mod paper_data;
pub mod pareto;
pub mod plan;
pub mod promote;
pub mod reproduce;
pub mod search;
pub mod stats;
pub mod verdict;
pub mod verify;

pub use evaluator::{EvaluationRow, ProgressState, StudyEvaluator};
pub use plan::{StudyError, StudyPlan};
