//! The integration tests in one binary: one compile and link instead of one per file, and one pool of test
//! threads over all of them (`cargo test --test suite <module>` runs one file). `search_cli` and
//! `slurm_search` stay binaries of their own: they run their own ignored tests as child processes.

mod batch_problem;
mod bed_memory;
mod bed_tiling;
mod calibrate_cli;
mod cli_conventions;
mod cli_simulate;
mod cli_surface;
#[path = "../common/mod.rs"]
mod common;
mod cost_model;
mod dem_state;
mod dem_verification;
mod eval_contract;
mod executor_config;
mod extremes_dem;
mod fea_plates;
mod fea_roof;
mod fea_shell;
mod fidelity_cli;
mod geometry_extremes;
mod metric_catalogue;
mod metrics_pipeline;
mod optimize_batch;
mod optimize_noise;
mod optimize_resume;
mod optimize_search;
mod plough_checkpoint;
mod plough_extremes;
mod plough_freeze;
mod plough_sanity;
mod profile_family;
mod repose_cli;
mod repose_config;
mod repose_lift;
mod reproduce_report;
mod search_eval;
mod search_study;
mod share_edge;
mod small_scene;
