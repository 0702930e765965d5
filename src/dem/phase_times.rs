//! Wall time spent in each phase of [`super::Simulation::step`], for profiling a scene without a
//! profiler (`mbopt bench` prints it). Off by default; when on it costs six clock reads per step.

use std::time::Instant;

/// Seconds spent in each phase since timing was switched on.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct PhaseTimes {
    /// Half kick and drift (and tool poses).
    pub drift_s: f64,
    /// Neighbour-list rebuilds (spatial sort, pair list, history carry-over, mesh candidates).
    pub rebuild_s: f64,
    /// Particle–particle contact forces.
    pub pairs_s: f64,
    /// Mesh-tool contacts and the tool accumulators.
    pub mesh_s: f64,
    /// Per particle: gather of block-crossing pair forces, gravity, walls and meshes, final half kick
    /// and blow-up checks (one fused pass).
    pub finish_s: f64,
}

impl PhaseTimes {
    /// Sum of all phases [s].
    pub fn total_s(&self) -> f64 {
        self.drift_s + self.rebuild_s + self.pairs_s + self.mesh_s + self.finish_s
    }
}

/// Adds the time since `last` to `slot` and restarts `last` (no-op when timing is off: `last` is None).
#[inline]
pub(crate) fn lap(last: &mut Option<Instant>, slot: Option<&mut f64>) {
    if let (Some(t), Some(s)) = (last.as_mut(), slot) {
        let now = Instant::now();
        *s += (now - *t).as_secs_f64();
        *t = now;
    }
}
