//! What a ParaView frame needs: [`Snapshot`] of the particles present (stable-id order; removed ones are absent) and the tools in
//! their current pose with their per-triangle fields. The study layer writes them.

use super::Simulation;
use crate::dem::vec3::{scale, V3};
use crate::mesh::TriMesh;

/// What a ParaView frame needs; particles in stable-id order.
#[derive(Clone, Debug, PartialEq)]
pub struct Snapshot {
    pub time: f64,
    pub step: u64,
    pub id: Vec<u32>,
    pub position: Vec<V3>,
    pub velocity: Vec<V3>,
    pub radius: Vec<f64>,
    pub tag: Vec<u32>,
    pub active: Vec<bool>,
    pub tools: Vec<ToolSnapshot>,
}

/// One tool in its current pose with its per-triangle fields.
#[derive(Clone, Debug, PartialEq)]
pub struct ToolSnapshot {
    pub mesh: TriMesh,
    /// Σ Fn |Δs_t| per triangle [N m].
    pub archard: Vec<f64>,
    /// Mean force per triangle over the accumulated steps [N].
    pub mean_force: Vec<V3>,
    /// Contacts per triangle, last step.
    pub contacts: Vec<u32>,
}

impl Simulation {
    /// The state for a ParaView frame (particles in stable-id order, tools in their current pose).
    pub fn snapshot(&self) -> Snapshot {
        let order: Vec<usize> = (self.index_of_id.iter())
            .filter(|&&k| k != u32::MAX)
            .map(|&k| k as usize)
            .collect();
        let p = &self.p;
        Snapshot {
            time: self.time(),
            step: self.step,
            id: order.iter().map(|&k| p.id[k]).collect(),
            position: order.iter().map(|&k| p.position[k]).collect(),
            velocity: order.iter().map(|&k| p.velocity[k]).collect(),
            radius: order.iter().map(|&k| p.radius[k]).collect(),
            tag: order.iter().map(|&k| p.tag[k]).collect(),
            active: order.iter().map(|&k| p.active[k]).collect(),
            tools: self
                .tools
                .iter()
                .map(|t| {
                    let s = t.accumulated_steps.max(1) as f64;
                    ToolSnapshot {
                        mesh: t.current_mesh(),
                        archard: t.tri_archard.clone(),
                        mean_force: t.tri_force_sum.iter().map(|&f| scale(f, 1.0 / s)).collect(),
                        contacts: t.tri_contacts.clone(),
                    }
                })
                .collect(),
        }
    }
}
