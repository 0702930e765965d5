//! Spherical particles in structure-of-arrays storage.
//!
//! Index order is internal (the engine re-sorts particles spatially when it rebuilds neighbour lists);
//! `id` is the stable identity a particle keeps for its whole life.

use super::vec3::V3;
use rayon::prelude::*;

/// One particle to add to a simulation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParticleInit {
    /// Centre position [m].
    pub position: V3,
    /// Velocity [m/s].
    pub velocity: V3,
    /// Angular velocity [rad/s].
    pub angular_velocity: V3,
    /// Radius [m].
    pub radius: f64,
    /// Material index into the simulation's [`super::MaterialTable`].
    pub material: usize,
    /// Free tag for the scene's use (layer, tracer group, ...).
    pub tag: u32,
    /// Integrated (true) or held fixed while still acting as a contact partner (false).
    pub active: bool,
}

impl ParticleInit {
    /// A particle at rest, active, tag 0.
    pub fn at_rest(position: V3, radius: f64, material: usize) -> Self {
        Self {
            position,
            velocity: [0.0; 3],
            angular_velocity: [0.0; 3],
            radius,
            material,
            tag: 0,
            active: true,
        }
    }
}

/// Per-particle arrays (SoA). All vectors have the same length.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Particles {
    /// Stable id (0, 1, 2, ... in order of addition).
    pub id: Vec<u32>,
    /// Centre position [m].
    pub position: Vec<V3>,
    /// Velocity [m/s].
    pub velocity: Vec<V3>,
    /// Angular velocity [rad/s].
    pub angular_velocity: Vec<V3>,
    /// Radius [m].
    pub radius: Vec<f64>,
    /// Mass [kg].
    pub mass: Vec<f64>,
    /// Moment of inertia 2/5 m R² [kg m²].
    pub inertia: Vec<f64>,
    /// Material index.
    pub material: Vec<u32>,
    /// Scene tag.
    pub tag: Vec<u32>,
    /// Integrated (true) or held fixed (false).
    pub active: Vec<bool>,
    /// Force of the last step [N] (contacts + gravity).
    pub force: Vec<V3>,
    /// Torque of the last step [N m].
    pub torque: Vec<V3>,
}

impl Particles {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.id.len()
    }
    /// True when there are no particles.
    pub fn is_empty(&self) -> bool {
        self.id.is_empty()
    }

    /// Reorders every array so that new index k holds old index `perm[k]`.
    pub(crate) fn permute(&mut self, perm: &[u32]) {
        fn p<T: Copy + Send + Sync>(v: &mut Vec<T>, perm: &[u32]) {
            let out: Vec<T> = perm.par_iter().map(|&k| v[k as usize]).collect();
            *v = out;
        }
        p(&mut self.id, perm);
        p(&mut self.position, perm);
        p(&mut self.velocity, perm);
        p(&mut self.angular_velocity, perm);
        p(&mut self.radius, perm);
        p(&mut self.mass, perm);
        p(&mut self.inertia, perm);
        p(&mut self.material, perm);
        p(&mut self.tag, perm);
        p(&mut self.active, perm);
        p(&mut self.force, perm);
        p(&mut self.torque, perm);
    }

    /// Bytes held by the arrays (capacity).
    pub fn memory_bytes(&self) -> usize {
        self.id.capacity() * 4
            + (self.position.capacity()
                + self.velocity.capacity()
                + self.angular_velocity.capacity()
                + self.force.capacity()
                + self.torque.capacity())
                * 24
            + (self.radius.capacity() + self.mass.capacity() + self.inertia.capacity()) * 8
            + (self.material.capacity() + self.tag.capacity()) * 4
            + self.active.capacity()
    }
}
