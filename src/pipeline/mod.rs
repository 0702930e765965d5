//! The evaluation pipeline: the one place a request becomes a result (request → bed → plough → metrics →
//! stress → result), and the engine version and provenance every output records.

pub mod engine;
pub mod request;
pub mod request_file;
pub mod result;
pub mod run;
pub mod schema;

pub use engine::{EngineVersion, Provenance};
pub use request::EvalRequest;
pub use result::{BottomStress, EvalResult, SpeedResult};
pub use run::{
    run_evaluation, run_evaluation_checkpointed, run_evaluation_with_frames, Backend, Checkpoints,
    DemBackend, EvalDetail, Frames, DEFAULT_CHECKPOINT_EVERY_S,
};
