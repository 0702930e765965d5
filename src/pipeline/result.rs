//! An evaluation result: per speed the ploughing metrics and the stresses, with the provenance of the
//! build and the backend that computed it (the evaluation contract's output).

use super::engine::Provenance;
use crate::fea::StressSummary;
use crate::scene::evaluate::PloughMetrics;
use serde::{Deserialize, Serialize};

/// Stress of one bottom under its steady-window load.
#[derive(Clone, Debug, Serialize, Deserialize, schemars::JsonSchema)]
pub struct BottomStress {
    pub name: String,
    pub summary: StressSummary,
    /// Design peak von Mises (outside the mount margin) [MPa].
    pub design_peak_mpa: Option<f64>,
    pub solve_s: f64,
}

/// Result at one speed.
#[derive(Clone, Debug, Serialize, Deserialize, schemars::JsonSchema)]
pub struct SpeedResult {
    pub speed_m_s: f64,
    #[schemars(with = "super::schema::PloughMetricsSchema")]
    pub metrics: PloughMetrics,
    pub stress: Vec<BottomStress>,
    pub steps: u64,
    /// What the ploughing cost: moving particle-steps, peaks, travel and wall time.
    pub cost: crate::scene::plough::RunCost,
    pub wall_s: f64,
}

/// A whole evaluation result (what `mbopt eval` writes and the evaluation cache stores per speed).
#[derive(Clone, Debug, Serialize, Deserialize, schemars::JsonSchema)]
pub struct EvalResult {
    pub provenance: Provenance,
    /// What computed it (`dem`, or a test backend).
    pub backend: String,
    /// SHA-256 of the canonical request.
    pub request_key: String,
    pub fidelity: String,
    pub seed: u64,
    pub particles: usize,
    pub bed_packing_fraction: f64,
    pub bed_from_cache: bool,
    /// Wall time of the bed's preparation, every piece of one resumed from checkpoints included (the time to
    /// read it when it came from the cache) [s].
    pub bed_wall_s: f64,
    pub design_area_cm2: f64,
    pub speeds: Vec<SpeedResult>,
    pub wall_s: f64,
}

impl EvalResult {
    /// Joins results of the same request at different speeds (in the given order) into one, keyed by
    /// `request_key`; `None` for no parts.
    pub fn merge(parts: Vec<EvalResult>, request_key: String) -> Option<EvalResult> {
        let mut it = parts.into_iter();
        let mut merged = it.next()?;
        for p in it {
            merged.bed_from_cache &= p.bed_from_cache;
            merged.bed_wall_s += p.bed_wall_s;
            merged.wall_s += p.wall_s;
            merged.speeds.extend(p.speeds);
        }
        merged.request_key = request_key;
        Some(merged)
    }
}
