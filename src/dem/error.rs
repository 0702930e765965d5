//! Typed errors of the DEM engine: each says which value is wrong, what it was and what is allowed.

use thiserror::Error;

/// Everything the engine refuses or detects.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum DemError {
    /// A configuration or input value outside its allowed range.
    #[error("invalid {name} = {value}: allowed {allowed}")]
    InvalidParameter {
        name: &'static str,
        value: f64,
        allowed: String,
    },
    /// A material index that is not in the material table.
    #[error("material index {index} out of range: the table has {count} materials")]
    UnknownMaterial { index: usize, count: usize },
    /// The requested time step is above the stable limit.
    #[error("time step dt = {dt:.6e} s exceeds the stable limit {limit:.6e} s ({reason})")]
    TimeStepTooLarge { dt: f64, limit: f64, reason: String },
    /// A particle placed outside the simulation domain, or one that left it during the run.
    #[error(
        "step {step}: particle id {id} at ({x:.6e}, {y:.6e}, {z:.6e}) m is outside the domain"
    )]
    LeftDomain {
        step: u64,
        id: u32,
        x: f64,
        y: f64,
        z: f64,
    },
    /// A position, velocity or angular velocity became NaN or infinite.
    #[error("step {step}: particle id {id} has a non-finite {quantity}")]
    NonFinite {
        step: u64,
        id: u32,
        quantity: &'static str,
    },
    /// A particle moves faster than the configured blow-up speed.
    #[error("step {step}: particle id {id} speed {speed:.4e} m/s exceeds the blow-up limit {limit:.4e} m/s")]
    SpeedBlowUp {
        step: u64,
        id: u32,
        speed: f64,
        limit: f64,
    },
    /// A contact overlap beyond the allowed fraction of the smaller radius.
    #[error("step {step}: overlap {overlap:.4e} m of particle id {id} with {partner} exceeds {limit:.4e} m (max_overlap_fraction of its radius)")]
    OverlapBlowUp {
        step: u64,
        id: u32,
        partner: String,
        overlap: f64,
        limit: f64,
    },
    /// The kinetic energy jumped by more than the allowed factor within one step.
    #[error("step {step}: kinetic energy jumped from {before:.4e} J to {after:.4e} J (fastest particle id {id})")]
    EnergyBlowUp {
        step: u64,
        id: u32,
        before: f64,
        after: f64,
    },
    /// A mesh tool that cannot be used (empty, bad index, degenerate triangle).
    #[error("tool mesh invalid: {0}")]
    InvalidMesh(String),
    /// A checkpoint that cannot be decoded.
    #[error("checkpoint invalid: {0}")]
    Checkpoint(String),
    /// No particle with this stable id.
    #[error("no particle with id {0}")]
    UnknownParticle(u32),
}

/// Result alias of the engine.
pub type DemResult<T> = Result<T, DemError>;

/// Checks `lo <= value <= hi` (and finiteness), naming the parameter on failure.
pub(crate) fn check_range(name: &'static str, value: f64, lo: f64, hi: f64) -> DemResult<()> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(())
    } else {
        Err(DemError::InvalidParameter {
            name,
            value,
            allowed: format!("[{lo:e}, {hi:e}]"),
        })
    }
}

/// Checks `value > 0` and finite.
pub(crate) fn check_positive(name: &'static str, value: f64) -> DemResult<()> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(DemError::InvalidParameter {
            name,
            value,
            allowed: "finite and > 0".into(),
        })
    }
}
