//! Discrete-element engine (docs/design.md §3): spheres with Hertz–Mindlin + tangential history, rolling
//! friction (`cdt` / `epsd2`) and linear (`sjkr`) cohesion; plane walls; rigid mesh tools with
//! prescribed motion and per-triangle load/wear accumulators. No file I/O: checkpoints are bytes and
//! frames are [`Snapshot`]s; the study layer writes them.

pub mod bench;
pub(crate) mod checkpoint;
pub mod cohesion;
pub mod contact;
pub mod error;
pub mod hertz_mindlin;
pub mod materials;
pub mod mesh_probe;
pub mod mesh_tool;
mod neighbour;
pub mod particles;
pub mod phase_times;
pub mod rolling;
pub mod simulation;
pub mod timestep;
pub mod vec3;
pub mod walls;

pub use contact::ContactHistory;
pub use error::{DemError, DemResult};
pub use materials::{Interaction, Material, MaterialTable, SOIL, STEEL};
pub use mesh_tool::{RigidMotion, Tool};
pub use particles::{ParticleInit, Particles};
pub use phase_times::PhaseTimes;
pub use rolling::{LeverArm, RollingModel};
pub use simulation::{PairKernel, SimConfig, Simulation, Snapshot, ToolSnapshot};
pub use timestep::{hertz_contact_time, rayleigh_time, StabilityLimits};
pub use walls::AxisWall;
