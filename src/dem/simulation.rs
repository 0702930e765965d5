//! The engine loop (velocity Verlet, LIGGGHTS `nve/sphere` order): half kick + drift → tool poses →
//! neighbour rebuild if needed → pair forces (parallel over force blocks: reactions inside a block
//! added straight to the partner, block-crossing ones left in slots) → mesh contacts and tool
//! accumulators → one per-particle pass (parallel, fixed order): gather of the slots with gravity,
//! walls and meshes, final half kick and blow-up checks. Inside [`Simulation::run`] that pass also
//! does the next step's half kick and drift (same operations, one pass and one barrier less).
//! Every sum is taken in an order fixed by the data, never by the thread schedule, so results are
//! bit-identical on any rayon thread count.

use rayon::prelude::*;

mod f64x8;
mod pair_kernel;
mod state;
mod wall_contacts;

pub use pair_kernel::PairKernel;
use pair_kernel::{BlockMut, PairInputs, PairRows};
use wall_contacts::{WallChunk, WallInputs};

use super::cohesion::sphere_wall_area;
use super::contact::{resolve, ContactHistory, ContactIn};
use super::error::{check_positive, DemError, DemResult};
use super::materials::{Interaction, Material};
use super::materials::{MaterialTable, PairParams, STEEL};
use super::mesh_tool::{MeshContact, MeshHit, RigidMotion, Tool};
use super::neighbour::{Grid, PairList};
use super::particles::{ParticleInit, Particles};
use super::phase_times::{lap, PhaseTimes};
use super::rolling::LeverArm;
use super::rolling::RollingModel;
use super::timestep::{hertz_contact_time, rayleigh_time, StabilityLimits};
use super::vec3::{add, axpy, cross, is_finite, norm, norm2, scale, sub, V3};
use super::walls::AxisWall;
use crate::mesh::TriMesh;

/// Every setting of a simulation.
#[derive(Clone, Debug, PartialEq)]
pub struct SimConfig {
    /// Time step [s].
    pub dt: f64,
    /// Gravity [m/s²].
    pub gravity: V3,
    /// Lower corner of the domain [m]; a particle leaving the domain is an error.
    pub domain_lo: V3,
    /// Upper corner of the domain [m].
    pub domain_hi: V3,
    /// Verlet skin [m]: pairs with a gap below it are listed; the list is rebuilt after skin/2 of motion.
    pub skin: f64,
    /// Plane walls.
    pub walls: Vec<AxisWall>,
    /// Material index of the walls.
    pub wall_material: usize,
    /// Materials and pair interactions.
    pub materials: MaterialTable,
    /// Rolling-resistance model.
    pub rolling: RollingModel,
    /// Stable-dt and blow-up limits.
    pub limits: StabilityLimits,
}

impl SimConfig {
    /// Paper materials, gravity −9.81 ez, skin 1 mm, no walls (wall material steel), EDEM `cdt` rolling.
    pub fn new(dt: f64, domain_lo: V3, domain_hi: V3) -> Self {
        Self {
            dt,
            gravity: [0.0, 0.0, -9.81],
            domain_lo,
            domain_hi,
            skin: 0.001,
            walls: Vec::new(),
            wall_material: STEEL,
            materials: MaterialTable::paper(),
            rolling: RollingModel::default(),
            limits: StabilityLimits::default(),
        }
    }

    fn validate(&self) -> DemResult<()> {
        check_positive("dt", self.dt)?;
        check_positive("skin", self.skin)?;
        if !is_finite(self.gravity) {
            return Err(DemError::InvalidParameter {
                name: "gravity",
                value: norm(self.gravity),
                allowed: "finite".into(),
            });
        }
        for k in 0..3 {
            let ext = self.domain_hi[k] - self.domain_lo[k];
            if !(ext.is_finite() && ext > 0.0) {
                return Err(DemError::InvalidParameter {
                    name: "domain extent (hi − lo)",
                    value: ext,
                    allowed: "finite and > 0 on every axis".into(),
                });
            }
        }
        if self.walls.len() > 32 {
            return Err(DemError::InvalidParameter {
                name: "wall count",
                value: self.walls.len() as f64,
                allowed: "at most 32".into(),
            });
        }
        for w in &self.walls {
            w.validate()?;
        }
        self.materials.validate()?;
        self.materials.check_index(self.wall_material)?;
        self.limits.validate()
    }
}

/// Per-pair force slot (filled in parallel, gathered in a fixed order).
#[derive(Clone, Copy, Default)]
struct PairOut {
    /// Force on the first particle (the second gets −f) [N].
    f: V3,
    /// Torque on the second particle [N m].
    tj: V3,
}

/// Shared write access to the by-second-particle slots. Each block-crossing pair owns exactly one
/// slot (`PairList::second_pos` is a permutation of the slots), so concurrent writes never alias.
struct SlotWriter(*mut PairOut, usize);
// SAFETY: writes go through `SlotWriter::write` only, at distinct indices (one per pair).
unsafe impl Sync for SlotWriter {}
impl SlotWriter {
    #[inline(always)]
    fn write(&self, pos: usize, v: PairOut) {
        assert!(pos < self.1);
        // SAFETY: `pos` is in bounds (checked) and owned by the calling pair alone (permutation).
        unsafe { *self.0.add(pos) = v }
    }
}

/// One particle's contact with a tool triangle this step (booked into the tool accumulators).
#[derive(Clone, Copy)]
struct MeshRecord {
    tool: u32,
    tri: u32,
    /// Force of the particle on the tool [N].
    force: V3,
    point: V3,
    archard: f64,
}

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

/// A discrete-element simulation of spheres, plane walls and moving mesh tools.
///
/// ```
/// use mbopt::dem::{ParticleInit, SimConfig, Simulation, AxisWall, SOIL};
/// let mut cfg = SimConfig::new(2e-6, [0.0; 3], [0.02, 0.02, 0.02]);
/// cfg.walls = AxisWall::open_box([0.0; 3], [0.02, 0.02, 0.02]);
/// let mut sim = Simulation::new(cfg).unwrap();
/// sim.add_particles(&[ParticleInit::at_rest([0.01, 0.01, 0.005], 0.002, SOIL)]).unwrap();
/// sim.run(2000).unwrap(); // 4 ms of free fall onto the floor
/// let z = sim.particles().position[0][2];
/// assert!(z < 0.005 && z > 0.0019);
/// ```
#[derive(Clone, Debug)]
pub struct Simulation {
    cfg: SimConfig,
    params: Vec<PairParams>,
    nmat: usize,
    p: Particles,
    /// Particles within R + skin of some wall at the last rebuild, ascending: only these can touch a
    /// wall before the next rebuild, so only these have wall rows (the others skip the wall loop and
    /// hold no history: one that touched a wall is still near it at the next rebuild).
    wall_particles: Vec<u32>,
    /// Per (wall row, wall) history, `nw` slots per row (at least one), rows in `wall_particles`
    /// order: compact and streamed in particle order, where a slot for every particle was a cache
    /// miss per wall contact.
    wall_hist: Vec<ContactHistory>,
    /// Per wall row: bit w set when wall w touched it last step (its history may be non-zero).
    wall_touch: Vec<u32>,
    /// Walls each wall row was near at the last rebuild (bit per wall): the only ones it can touch
    /// before the next (it moves less than skin/2 in between).
    wall_near: Vec<u32>,
    mesh_hist: Vec<Vec<MeshContact>>,
    tools: Vec<Tool>,
    pairs: PairList,
    pair_out: Vec<PairOut>,
    /// How particle pairs are resolved (same bits whichever; not checkpointed).
    pair_kernel: PairKernel,
    x_ref: Vec<V3>,
    t_ref: f64,
    mesh_start: Vec<u32>,
    mesh_tool: Vec<u32>,
    mesh_tri: Vec<u32>,
    mesh_particles: Vec<u32>,
    index_of_id: Vec<u32>,
    need_rebuild: bool,
    step: u64,
    ke_last: f64,
    r_max: f64,
    rebuilds: u64,
    /// Σ m of all particles [kg] (kinetic-energy floor).
    total_mass: f64,
    /// Per particle, the kick factors (½dt/m, ½dt/I, ½dt·(1/m)), in the particles' current order
    /// ([`Simulation::set_kick_factors`]).
    kick: Vec<[f64; 3]>,
    /// Wall time per step phase, when switched on ([`Simulation::set_phase_timing`]).
    phase_times: Option<PhaseTimes>,
}

impl std::fmt::Debug for PairOut {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "PairOut")
    }
}
impl std::fmt::Debug for MeshRecord {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "MeshRecord")
    }
}

impl Simulation {
    /// A simulation with no particles and no tools.
    pub fn new(cfg: SimConfig) -> DemResult<Self> {
        cfg.validate()?;
        let params = cfg.materials.pair_params();
        let nmat = cfg.materials.len();
        Ok(Self {
            cfg,
            params,
            nmat,
            p: Particles::default(),
            wall_particles: Vec::new(),
            wall_hist: Vec::new(),
            wall_touch: Vec::new(),
            wall_near: Vec::new(),
            mesh_hist: Vec::new(),
            tools: Vec::new(),
            pairs: PairList::default(),
            pair_out: Vec::new(),
            pair_kernel: PairKernel::default(),
            x_ref: Vec::new(),
            t_ref: 0.0,
            mesh_start: vec![0],
            mesh_tool: Vec::new(),
            mesh_tri: Vec::new(),
            mesh_particles: Vec::new(),
            index_of_id: Vec::new(),
            need_rebuild: true,
            step: 0,
            ke_last: 0.0,
            r_max: 0.0,
            rebuilds: 0,
            total_mass: 0.0,
            kick: Vec::new(),
            phase_times: None,
        })
    }

    fn nw(&self) -> usize {
        self.cfg.walls.len().max(1)
    }

    /// The stable time-step limit for particles of radius `r` and material `m` against every material
    /// present (particles, walls, tools): min(max_rayleigh_fraction·T_R, T_h / min_steps_per_contact).
    pub fn stable_dt(&self, radius: f64, material: usize) -> DemResult<(f64, String)> {
        self.cfg.materials.check_index(material)?;
        let mats = &self.cfg.materials.materials;
        let m = &mats[material];
        let lim = &self.cfg.limits;
        let tr = rayleigh_time(radius, m.density, m.shear_modulus(), m.poisson_ratio);
        let mut best = (
            lim.max_rayleigh_fraction * tr,
            format!(
                "{} × Rayleigh time {tr:.4e} s of R = {radius:e} m",
                lim.max_rayleigh_fraction
            ),
        );
        let mass = m.density * 4.0 / 3.0 * std::f64::consts::PI * radius.powi(3);
        let mut partners: Vec<(usize, bool)> = self
            .p
            .material
            .iter()
            .map(|&k| (k as usize, true))
            .collect();
        partners.push((material, true));
        partners.push((self.cfg.wall_material, false));
        partners.extend(self.tools.iter().map(|t| (t.material, false)));
        partners.sort_unstable();
        partners.dedup();
        for (k, sphere) in partners {
            let pp = &self.params[material * self.nmat + k];
            let (m_eff, r_eff) = if sphere {
                (0.5 * mass, 0.5 * radius)
            } else {
                (mass, radius)
            };
            let th = hertz_contact_time(m_eff, r_eff, pp.e_star, lim.impact_speed)
                / lim.min_steps_per_contact;
            if th < best.0 {
                best = (
                    th,
                    format!(
                        "Hertz contact time / {} at {} m/s, materials {material}–{k}",
                        lim.min_steps_per_contact, lim.impact_speed
                    ),
                );
            }
        }
        Ok(best)
    }

    fn check_dt(&self, radius: f64, material: usize) -> DemResult<()> {
        let (limit, reason) = self.stable_dt(radius, material)?;
        if self.cfg.dt > limit {
            return Err(DemError::TimeStepTooLarge {
                dt: self.cfg.dt,
                limit,
                reason,
            });
        }
        Ok(())
    }

    fn in_domain(&self, x: V3) -> bool {
        (0..3).all(|k| x[k] >= self.cfg.domain_lo[k] && x[k] <= self.cfg.domain_hi[k])
    }

    /// Adds particles; returns the stable id of the first (ids are consecutive).
    pub fn add_particles(&mut self, init: &[ParticleInit]) -> DemResult<u32> {
        let first = self.p.len() as u32;
        if self.p.len() + init.len() > u32::MAX as usize / 2 {
            return Err(DemError::InvalidParameter {
                name: "particle count",
                value: (self.p.len() + init.len()) as f64,
                allowed: "< 2^31".into(),
            });
        }
        // Validate everything before changing anything.
        let mut checked: Vec<(f64, usize)> = Vec::new();
        for (k, q) in init.iter().enumerate() {
            check_positive("particle radius", q.radius)?;
            self.cfg.materials.check_index(q.material)?;
            for (name, v) in [
                ("particle position", q.position),
                ("particle velocity", q.velocity),
                ("particle angular_velocity", q.angular_velocity),
            ] {
                if !is_finite(v) {
                    return Err(DemError::InvalidParameter {
                        name,
                        value: f64::NAN,
                        allowed: "finite".into(),
                    });
                }
            }
            if !self.in_domain(q.position) {
                return Err(DemError::LeftDomain {
                    step: self.step,
                    id: first + k as u32,
                    x: q.position[0],
                    y: q.position[1],
                    z: q.position[2],
                });
            }
            if !checked.contains(&(q.radius, q.material)) {
                self.check_dt(q.radius, q.material)?;
                checked.push((q.radius, q.material));
            }
        }
        for (k, q) in init.iter().enumerate() {
            let m = &self.cfg.materials.materials[q.material];
            let mass = m.density * 4.0 / 3.0 * std::f64::consts::PI * q.radius.powi(3);
            let p = &mut self.p;
            p.id.push(first + k as u32);
            p.position.push(q.position);
            p.velocity
                .push(if q.active { q.velocity } else { [0.0; 3] });
            p.angular_velocity.push(if q.active {
                q.angular_velocity
            } else {
                [0.0; 3]
            });
            p.radius.push(q.radius);
            p.mass.push(mass);
            p.inertia.push(0.4 * mass * q.radius * q.radius);
            p.material.push(q.material as u32);
            p.tag.push(q.tag);
            p.active.push(q.active);
            p.force.push(scale(self.cfg.gravity, mass));
            p.torque.push([0.0; 3]);
            self.x_ref.push(q.position);
            self.mesh_hist.push(Vec::new());
            self.index_of_id.push(self.p.len() as u32 - 1);
            self.r_max = self.r_max.max(q.radius);
            self.total_mass += mass;
        }
        self.need_rebuild = true;
        self.set_kick_factors();
        self.ke_last = self.kinetic_energy();
        Ok(first)
    }

    /// Adds a rigid tool with prescribed motion (its pose at the current time is `mesh`); returns its index.
    pub fn add_tool(
        &mut self,
        mesh: TriMesh,
        material: usize,
        motion: RigidMotion,
    ) -> DemResult<usize> {
        self.cfg.materials.check_index(material)?;
        let tool = Tool::new(mesh, material, motion, self.time())?;
        let mut radii: Vec<(f64, usize)> = self
            .p
            .radius
            .iter()
            .zip(&self.p.material)
            .map(|(&r, &m)| (r, m as usize))
            .collect();
        radii.sort_by(|a, b| a.partial_cmp(b).expect("finite radii"));
        radii.dedup();
        self.tools.push(tool);
        for (r, m) in radii {
            if let Err(e) = self.check_dt(r, m) {
                self.tools.pop();
                return Err(e);
            }
        }
        self.need_rebuild = true;
        Ok(self.tools.len() - 1)
    }

    /// Current time [s] (step count × dt).
    pub fn time(&self) -> f64 {
        self.step as f64 * self.cfg.dt
    }
    /// Steps taken.
    pub fn step_count(&self) -> u64 {
        self.step
    }
    /// Pairs in the neighbour list (touching or within the skin).
    pub fn pair_count(&self) -> usize {
        self.pairs.i.len()
    }

    /// Listed pairs whose two particles lie in different force blocks (their reactions go through
    /// slots and the gather instead of straight into the partner's sums).
    pub fn crossing_pair_count(&self) -> usize {
        self.pairs.slots()
    }
    /// Neighbour-list rebuilds so far.
    pub fn rebuild_count(&self) -> u64 {
        self.rebuilds
    }
    /// The configuration.
    pub fn config(&self) -> &SimConfig {
        &self.cfg
    }
    /// Particle arrays (internal order, which changes at neighbour rebuilds; use `id` or [`Self::index_of`]).
    pub fn particles(&self) -> &Particles {
        &self.p
    }
    /// Internal index of the particle with stable id `id`.
    pub fn index_of(&self, id: u32) -> Option<usize> {
        self.index_of_id.get(id as usize).map(|&k| k as usize)
    }
    /// The tools.
    pub fn tools(&self) -> &[Tool] {
        &self.tools
    }
    /// Mutable tool access (e.g. to reset accumulators at the start of a measuring window).
    pub fn tool_mut(&mut self, k: usize) -> Option<&mut Tool> {
        self.tools.get_mut(k)
    }

    /// Activates (integrates) or freezes a particle; a frozen particle stops and holds its place.
    pub fn set_active(&mut self, id: u32, active: bool) -> DemResult<()> {
        let k = self.index_of(id).ok_or(DemError::UnknownParticle(id))?;
        if self.p.active[k] != active {
            self.p.active[k] = active;
            if !active {
                self.p.velocity[k] = [0.0; 3];
                self.p.angular_velocity[k] = [0.0; 3];
            }
            self.need_rebuild = true;
        }
        Ok(())
    }

    /// Sets velocity and angular velocity of an active particle.
    pub fn set_velocity(&mut self, id: u32, v: V3, w: V3) -> DemResult<()> {
        let k = self.index_of(id).ok_or(DemError::UnknownParticle(id))?;
        if !(is_finite(v) && is_finite(w)) {
            return Err(DemError::InvalidParameter {
                name: "velocity",
                value: f64::NAN,
                allowed: "finite".into(),
            });
        }
        if self.p.active[k] {
            self.p.velocity[k] = v;
            self.p.angular_velocity[k] = w;
            self.ke_last = self.kinetic_energy();
        }
        Ok(())
    }

    /// Translational + rotational kinetic energy of the active particles [J] (fixed-order sum).
    pub fn kinetic_energy(&self) -> f64 {
        let p = &self.p;
        (0..p.len())
            .map(|k| {
                0.5 * p.mass[k] * norm2(p.velocity[k])
                    + 0.5 * p.inertia[k] * norm2(p.angular_velocity[k])
            })
            .sum()
    }

    /// Bytes held by the engine's arrays per particle (particles, histories, pair list, candidates).
    pub fn memory_bytes(&self) -> usize {
        self.p.memory_bytes()
            + self.pairs.memory_bytes()
            + self.pair_out.capacity() * std::mem::size_of::<PairOut>()
            + self.wall_hist.capacity() * std::mem::size_of::<ContactHistory>()
            + self.wall_touch.capacity() * 4
            + self.wall_near.capacity() * 4
            + self.wall_particles.capacity() * 4
            + self.mesh_hist.capacity() * std::mem::size_of::<Vec<MeshContact>>()
            + self
                .mesh_hist
                .iter()
                .map(|v| v.capacity() * std::mem::size_of::<MeshContact>())
                .sum::<usize>()
            + (self.x_ref.capacity() + self.kick.capacity()) * 24
            + self.index_of_id.capacity() * 4
            + (self.mesh_start.capacity() + self.mesh_tool.capacity() + self.mesh_tri.capacity())
                * 4
            + self.tools.iter().map(|t| t.memory_bytes()).sum::<usize>()
    }

    /// Switches per-phase wall-time accounting on (from zero) or off.
    pub fn set_phase_timing(&mut self, on: bool) {
        self.phase_times = on.then(PhaseTimes::default);
    }

    /// Wall time per step phase since [`Simulation::set_phase_timing`] switched it on.
    pub fn phase_times(&self) -> Option<PhaseTimes> {
        self.phase_times
    }

    /// Changes the Verlet skin [m] (a pure performance knob: the next step rebuilds the list with it).
    pub fn set_skin(&mut self, skin: f64) -> DemResult<()> {
        check_positive("skin", skin)?;
        self.cfg.skin = skin;
        self.need_rebuild = true;
        Ok(())
    }

    /// Sets the per-particle kick factors from the masses and inertias, by the operations the kicks
    /// did per step before (the same bits): ½dt/m for the final half kick, ½dt/I for both angular
    /// ones, ½dt·(1/m) for the first half kick. Three divisions per particle and step were a tenth
    /// of the per-particle pass. Call when particles are added or reordered.
    pub(crate) fn set_kick_factors(&mut self) {
        let half = 0.5 * self.cfg.dt;
        self.kick = self
            .p
            .mass
            .par_iter()
            .zip(self.p.inertia.par_iter())
            .with_min_len(4096)
            .map(|(&m, &i)| [half / m, half / i, half * (1.0 / m)])
            .collect();
    }

    /// Runs `n` steps; the same bits as `n` calls of [`Simulation::step`], faster.
    pub fn run(&mut self, n: u64) -> DemResult<()> {
        self.run_observed(n, |_| ())
    }

    /// Runs `n` steps and shows the tools (their forces and accumulators) to `observe` after each.
    ///
    /// Inside the run, each step's final half kick is fused with the next step's half kick and
    /// drift into one per-particle pass (one read and write of the particle state and one parallel
    /// barrier less per step); that is why `observe` sees only the tools, whose state is that of
    /// the step just done, and not the particles, which are already half a step ahead. The last
    /// step is not fused, so the state between calls is that of [`Simulation::step`], bit for bit
    /// (tested). After an error the particle state is not meant to be continued from.
    ///
    /// Called from outside the rayon pool, the steps run on one of its workers: every step has
    /// several parallel loops, and each started from outside would hand its work over and sleep
    /// until it is done (wake-ups that cost a few percent of a step to a fifth of it).
    pub fn run_observed(
        &mut self,
        n: u64,
        mut observe: impl FnMut(&[Tool]) + Send,
    ) -> DemResult<()> {
        if rayon::current_thread_index().is_none() {
            return rayon::scope(|_| self.run_steps(n, &mut observe));
        }
        self.run_steps(n, &mut observe)
    }

    fn run_steps(&mut self, n: u64, observe: &mut impl FnMut(&[Tool])) -> DemResult<()> {
        let mut drifted = None;
        for k in 0..n {
            drifted = self.advance(drifted, k + 1 < n)?;
            observe(&self.tools);
        }
        Ok(())
    }

    /// The state for a ParaView frame (particles in stable-id order, tools in their current pose).
    pub fn snapshot(&self) -> Snapshot {
        let order: Vec<usize> = self.index_of_id.iter().map(|&k| k as usize).collect();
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

    /// Sorts particles by cell, rebuilds the pair list (carrying contact histories over) and
    /// the particle–triangle candidate lists.
    fn rebuild(&mut self) {
        let h = 2.0 * self.r_max + self.cfg.skin;
        let mut grid = Grid::new(self.cfg.domain_lo, self.cfg.domain_hi, h);
        let perm = grid.sort_order(&self.p.position);
        self.p.permute(&perm);
        self.set_kick_factors();
        let mut mh = std::mem::take(&mut self.mesh_hist);
        self.mesh_hist = perm
            .iter()
            .map(|&k| std::mem::take(&mut mh[k as usize]))
            .collect();
        for (k, &id) in self.p.id.iter().enumerate() {
            self.index_of_id[id as usize] = k as u32;
        }
        let old = std::mem::take(&mut self.pairs);
        self.pairs = PairList::build(
            &grid,
            &self.p.position,
            &self.p.radius,
            &self.p.active,
            self.cfg.skin,
            self.cfg.rolling == RollingModel::Epsd2,
        );
        self.pairs.carry_history(&old, &perm);
        self.pairs.set_effective(&self.p.radius, &self.p.mass);
        drop(old);
        self.pair_out.clear();
        self.pair_out.resize(self.pairs.slots(), PairOut::default());
        self.x_ref.clone_from(&self.p.position);
        self.carry_wall_rows(&perm);
        self.t_ref = self.time();
        self.build_mesh_candidates(&grid);
        self.need_rebuild = false;
        self.rebuilds += 1;
    }

    /// New wall rows for the particles near a wall at `x_ref` (after the permutation `perm`, new k ←
    /// old perm[k]), with the histories of rows that stay near carried over.
    fn carry_wall_rows(&mut self, perm: &[u32]) {
        let nw = self.nw();
        let n = self.p.len();
        let mut old_row = vec![u32::MAX; n];
        for (row, &a) in self.wall_particles.iter().enumerate() {
            old_row[a as usize] = row as u32;
        }
        (self.wall_particles, self.wall_near) =
            near_walls(&self.cfg.walls, &self.x_ref, &self.p.radius, self.cfg.skin);
        let rows = self.wall_particles.len();
        let mut hist = vec![ContactHistory::default(); rows * nw];
        let mut touch = vec![0u32; rows];
        for (row, &k) in self.wall_particles.iter().enumerate() {
            let o = old_row
                .get(perm[k as usize] as usize)
                .copied()
                .unwrap_or(u32::MAX);
            if o != u32::MAX {
                let o = o as usize;
                hist[row * nw..(row + 1) * nw]
                    .copy_from_slice(&self.wall_hist[o * nw..(o + 1) * nw]);
                touch[row] = self.wall_touch[o];
            }
        }
        self.wall_hist = hist;
        self.wall_touch = touch;
    }

    fn build_mesh_candidates(&mut self, grid: &Grid) {
        let particles = (&self.p.position[..], &self.p.radius[..], &self.p.active[..]);
        let domain = (self.cfg.domain_lo, self.cfg.domain_hi);
        let mut cand: Vec<(u32, u32, u32)> = Vec::new();
        for (ti, tool) in self.tools.iter().enumerate() {
            cand.extend(tool.candidates(
                ti as u32,
                grid,
                particles,
                self.r_max,
                self.cfg.skin,
                domain,
            ));
        }
        cand.sort_unstable();
        let n = self.p.len();
        self.mesh_start = vec![0u32; n + 1];
        self.mesh_tool = cand.iter().map(|c| c.1).collect();
        self.mesh_tri = cand.iter().map(|c| c.2).collect();
        for c in &cand {
            self.mesh_start[c.0 as usize + 1] += 1;
        }
        for k in 0..n {
            self.mesh_start[k + 1] += self.mesh_start[k];
        }
        self.mesh_particles = (0..n as u32)
            .filter(|&k| self.mesh_start[k as usize + 1] > self.mesh_start[k as usize])
            .collect();
        for k in 0..n {
            if self.mesh_start[k + 1] == self.mesh_start[k] {
                self.mesh_hist[k].clear();
            }
        }
    }

    /// How particle pairs are resolved: in SIMD lanes (the default) or one at a time. Every kernel
    /// gives the same bits (tested); the choice is for tests and A/B runs.
    pub fn set_pair_kernel(&mut self, kernel: PairKernel) {
        self.pair_kernel = kernel;
    }

    /// Advances one time step.
    pub fn step(&mut self) -> DemResult<()> {
        self.advance(None, false).map(|_| ())
    }

    /// One time step. `drifted` is `Some(max |x − x_ref|²)` when the previous step's final pass
    /// already did this step's half kick and drift; with `drift_next`, this step's final pass does
    /// the next one's and returns its `Some(max |x − x_ref|²)`.
    fn advance(&mut self, drifted: Option<f64>, drift_next: bool) -> DemResult<Option<f64>> {
        let mut clock = self.phase_times.is_some().then(std::time::Instant::now);
        let dt = self.cfg.dt;
        // 1. Half kick + drift (unless the previous step's final pass did it: same operations).
        let max_d2 = if let Some(d2) = drifted {
            d2
        } else {
            let p = &mut self.p;
            let x_ref = &self.x_ref;
            let kick = &self.kick;
            p.position
                .par_iter_mut()
                .zip(p.velocity.par_iter_mut())
                .zip(p.angular_velocity.par_iter_mut())
                .enumerate()
                .with_min_len(1024)
                .map(|(k, ((x, v), w))| {
                    if !p.active[k] {
                        return 0.0;
                    }
                    (*x, *v, *w) = kick_drift(*x, *v, *w, p.force[k], p.torque[k], kick[k], dt);
                    norm2(sub(*x, x_ref[k]))
                })
                .reduce(|| 0.0, f64::max)
        };
        self.step += 1;
        let t = self.time();
        let mut tool_disp: f64 = 0.0;
        for tool in &mut self.tools {
            tool.set_time(t);
            tool_disp = tool_disp.max(tool.displacement_bound(t - self.t_ref));
        }
        let max_d = max_d2.sqrt();
        lap(
            &mut clock,
            self.phase_times.as_mut().map(|p| &mut p.drift_s),
        );
        if self.need_rebuild || 2.0 * max_d > self.cfg.skin || max_d + tool_disp > self.cfg.skin {
            self.rebuild();
        }
        lap(
            &mut clock,
            self.phase_times.as_mut().map(|p| &mut p.rebuild_s),
        );
        // 2. Pair forces into per-pair slots.
        let frac = self.cfg.limits.max_overlap_fraction;
        // After a fused pass the sums are already zero (it cleared them as it used them).
        let bad_pair = self.pair_forces(frac, drifted.is_some());
        if let Some(k) = bad_pair {
            let (i, j) = (self.pairs.i[k] as usize, self.pairs.j[k] as usize);
            let d = self.p.radius[i] + self.p.radius[j]
                - norm(sub(self.p.position[j], self.p.position[i]));
            return Err(DemError::OverlapBlowUp {
                step: self.step,
                id: self.p.id[i],
                partner: format!("particle id {}", self.p.id[j]),
                overlap: d,
                limit: frac * self.p.radius[i].min(self.p.radius[j]),
            });
        }
        lap(
            &mut clock,
            self.phase_times.as_mut().map(|p| &mut p.pairs_s),
        );
        // 3. Mesh contacts (parallel over the particles near tools), then their histories and the
        // tool accumulators (in particle order).
        let mesh_results = self.mesh_forces();
        let (mesh_ft, mesh_bad) = self.apply_mesh(mesh_results);
        lap(&mut clock, self.phase_times.as_mut().map(|p| &mut p.mesh_s));
        // 4. Per particle: pair slots, gravity, walls and mesh forces, then the half kick and checks
        // (and, with `drift_next`, the next step's half kick and drift).
        let checked = self.finish(frac, &mesh_ft, mesh_bad, drift_next);
        lap(
            &mut clock,
            self.phase_times.as_mut().map(|p| &mut p.finish_s),
        );
        checked
    }

    /// Pair forces, parallel over force blocks of first particles (`neighbour::FORCE_BLOCKS`),
    /// [`pair_kernel::block`] per block. Each particle sums its shares of the block's contacts in
    /// list order, and a pair whose second particle is in a later block leaves that share in the
    /// pair's slot, so every particle's `force`/`torque` is the same on any thread count; the gather
    /// adds the slots.
    /// Returns the lowest pair index with an overlap beyond the blow-up limit.
    /// `zeroed`: every particle's `force` and `torque` is already zero.
    fn pair_forces(&mut self, frac: f64, zeroed: bool) -> Option<usize> {
        let p = &mut self.p;
        let (force, torque) = (&mut p.force, &mut p.torque);
        let inp = PairInputs {
            position: &p.position,
            velocity: &p.velocity,
            angular_velocity: &p.angular_velocity,
            radius: &p.radius,
            mass: &p.mass,
            material: &p.material,
            active: &p.active,
            params: &self.params,
            nmat: self.nmat,
            dt: self.cfg.dt,
            rolling: self.cfg.rolling,
        };
        let slots = SlotWriter(self.pair_out.as_mut_ptr(), self.pair_out.len());
        let rows = PairRows {
            first_start: &self.pairs.first_start,
            i: &self.pairs.i,
            j: &self.pairs.j,
            second_pos: &self.pairs.second_pos,
            eff: &self.pairs.eff,
            slots: &slots,
            frac,
        };
        let fs = &self.pairs.first_start;
        // The list's force blocks (set when it was built for these particles).
        let bounds = &self.pairs.block_start;
        let mut blocks = Vec::with_capacity(bounds.len());
        {
            let spring = !self.pairs.mr.is_empty();
            let mut x_rest = &mut self.pairs.xi[..];
            let mut m_rest = &mut self.pairs.mr[..];
            let mut t_rest = &mut self.pairs.touch[..];
            let mut f_rest = &mut force[..];
            let mut q_rest = &mut torque[..];
            for w in bounds.windows(2) {
                let (b, e) = (w[0] as usize, w[1] as usize);
                let len = (fs[e] - fs[b]) as usize;
                let (x1, x2) = std::mem::take(&mut x_rest).split_at_mut(len);
                let (m1, m2) =
                    std::mem::take(&mut m_rest).split_at_mut(if spring { len } else { 0 });
                let (t1, t2) = std::mem::take(&mut t_rest).split_at_mut(len);
                let (f1, f2) = std::mem::take(&mut f_rest).split_at_mut(e - b);
                let (q1, q2) = std::mem::take(&mut q_rest).split_at_mut(e - b);
                x_rest = x2;
                m_rest = m2;
                t_rest = t2;
                f_rest = f2;
                q_rest = q2;
                blocks.push(BlockMut {
                    first: b,
                    xi: x1,
                    mr: m1,
                    touch: t1,
                    force: f1,
                    torque: q1,
                    zeroed,
                });
            }
        }
        let kernel = self.pair_kernel;
        blocks
            .into_par_iter()
            .filter_map(|blk| pair_kernel::block(&inp, &rows, blk, kernel))
            .min()
    }

    /// Per particle near a tool: new histories, force, torque, records, worst overlap.
    #[allow(clippy::type_complexity)]
    fn mesh_forces(
        &mut self,
    ) -> Vec<(
        Vec<MeshContact>,
        V3,
        V3,
        Vec<MeshRecord>,
        Option<(u32, u32, f64)>,
    )> {
        if self.mesh_particles.is_empty() {
            return Vec::new();
        }
        let dt = self.cfg.dt;
        let rolling = self.cfg.rolling;
        let frac = self.cfg.limits.max_overlap_fraction;
        let nmat = self.nmat;
        let params = &self.params;
        let p = &self.p;
        let tools = &self.tools;
        let (ms, mtool, mtri) = (&self.mesh_start, &self.mesh_tool, &self.mesh_tri);
        let hist = &self.mesh_hist;
        self.mesh_particles
            .par_iter()
            .with_min_len(16)
            .map_init(
                || {
                    (
                        Vec::<MeshHit>::new(),
                        Vec::<(u32, MeshHit)>::new(),
                        Vec::<MeshHit>::new(),
                    )
                },
                |(raw, hits, tmp), &a| {
                    let a = a as usize;
                    let c = p.position[a];
                    let r = p.radius[a];
                    hits.clear();
                    let (s, e) = (ms[a] as usize, ms[a + 1] as usize);
                    let mut k = s;
                    while k < e {
                        let tl = mtool[k];
                        let mut m = k;
                        while m < e && mtool[m] == tl {
                            m += 1;
                        }
                        tmp.clear();
                        tools[tl as usize].detect(c, r, &mtri[k..m], raw, tmp);
                        hits.extend(tmp.iter().map(|h| (tl, *h)));
                        k = m;
                    }
                    let mut new_hist = Vec::with_capacity(hits.len());
                    let mut records = Vec::with_capacity(hits.len());
                    let (mut fa, mut ta) = ([0.0; 3], [0.0; 3]);
                    let mut bad = None;
                    for &(tl, h) in hits.iter() {
                        let tool = &tools[tl as usize];
                        let mut hh = hist[a]
                            .iter()
                            .find(|m| m.tool == tl && m.key == h.key)
                            .map(|m| m.hist)
                            .unwrap_or_default();
                        let n = scale(sub(h.q, c), 1.0 / h.dist);
                        let delta = r - h.dist;
                        let ci = r - 0.5 * delta;
                        let vci = add(p.velocity[a], cross(p.angular_velocity[a], scale(n, ci)));
                        let vt = tool.point_velocity(h.q);
                        let pp = &params[p.material[a] as usize * nmat + tool.material];
                        let cin = ContactIn {
                            n,
                            delta,
                            r_eff: r,
                            m_eff: p.mass[a],
                            ci,
                            cj: 0.0,
                            v_rel: sub(vt, vci),
                            w_rel: sub(p.angular_velocity[a], tool.motion.angular_velocity),
                            area: if pp.cohesion > 0.0 {
                                sphere_wall_area(r, h.dist)
                            } else {
                                0.0
                            },
                        };
                        let o = resolve(pp, rolling, dt, &cin, &mut hh.xi, &mut hh.mr);
                        fa = add(fa, o.f);
                        ta = add(ta, o.t_self);
                        new_hist.push(MeshContact {
                            tool: tl,
                            key: h.key,
                            hist: hh,
                        });
                        records.push(MeshRecord {
                            tool: tl,
                            tri: h.tri,
                            force: scale(o.f, -1.0),
                            point: h.q,
                            archard: o.fn_abs * o.slide,
                        });
                        if bad.is_none() && delta > frac * r {
                            bad = Some((tl, h.tri, delta));
                        }
                    }
                    (new_hist, fa, ta, records, bad)
                },
            )
            .collect()
    }

    /// Mesh contact results in particle order: new histories, per-triangle and per-tool
    /// accumulators. Returns each mesh particle's force and torque (in `mesh_particles` order) and
    /// the first mesh overlap blow-up (particle, (tool, triangle, overlap)).
    #[allow(clippy::type_complexity)]
    fn apply_mesh(
        &mut self,
        results: Vec<(
            Vec<MeshContact>,
            V3,
            V3,
            Vec<MeshRecord>,
            Option<(u32, u32, f64)>,
        )>,
    ) -> (Vec<(V3, V3)>, Option<(usize, (u32, u32, f64))>) {
        for tool in &mut self.tools {
            tool.force = [0.0; 3];
            tool.torque = [0.0; 3];
            tool.tri_force.iter_mut().for_each(|f| *f = [0.0; 3]);
            tool.tri_contacts.iter_mut().for_each(|c| *c = 0);
        }
        let mut first_bad = None;
        let mut ft = Vec::with_capacity(results.len());
        for (&a, (nh, fa, ta, recs, bad)) in self.mesh_particles.iter().zip(results) {
            let a = a as usize;
            self.mesh_hist[a] = nh;
            ft.push((fa, ta));
            for r in &recs {
                let tool = &mut self.tools[r.tool as usize];
                let tri = r.tri as usize;
                tool.tri_force[tri] = add(tool.tri_force[tri], r.force);
                tool.tri_contacts[tri] += 1;
                tool.tri_archard[tri] += r.archard;
                tool.force = add(tool.force, r.force);
                tool.torque = add(tool.torque, cross(sub(r.point, tool.pivot_now), r.force));
            }
            if first_bad.is_none() {
                if let Some(b) = bad {
                    first_bad = Some((a, b));
                }
            }
        }
        for tool in &mut self.tools {
            for (s, f) in tool.tri_force_sum.iter_mut().zip(&tool.tri_force) {
                *s = add(*s, *f);
            }
            for (s, &c) in tool.tri_contact_steps.iter_mut().zip(&tool.tri_contacts) {
                *s += c as u64;
            }
            tool.accumulated_steps += 1;
        }
        (ft, first_bad)
    }

    /// Per particle, in one pass over fixed chunks: the force and torque (gravity + the in-block pair
    /// sums left by `pair_forces` + the slots of block-crossing pairs + walls + meshes, in that
    /// order), then the final half kick, the kinetic energy and the blow-up checks. One pass instead
    /// of a gather and a kick saves a read and write of every force and torque per step.
    /// `mesh_ft` holds the mesh force and torque of each particle in `mesh_particles` (ascending).
    /// Errors come in a fixed order: wall overlap, then mesh overlap (`mesh_bad`), then non-finite,
    /// out-of-domain and speed (lowest particle first within each), then the energy jump.
    /// With `drift_next`, each particle then also gets the next step's half kick and drift (the
    /// same operations as the drift pass of `advance`), and the largest |x − x_ref|² is returned.
    fn finish(
        &mut self,
        frac: f64,
        mesh_ft: &[(V3, V3)],
        mesh_bad: Option<(usize, (u32, u32, f64))>,
        drift_next: bool,
    ) -> DemResult<Option<f64>> {
        let dt = self.cfg.dt;
        let rolling = self.cfg.rolling;
        let g = self.cfg.gravity;
        let nw = self.nw();
        let walls = &self.cfg.walls;
        let wall_mat = self.cfg.wall_material;
        let nmat = self.nmat;
        let params = &self.params;
        let pairs = &self.pairs;
        let out = &self.pair_out;
        let lim = self.cfg.limits;
        let (lo, hi) = (self.cfg.domain_lo, self.cfg.domain_hi);
        let mesh_particles = &self.mesh_particles;
        let wall_particles = &self.wall_particles;
        let wall_near = &self.wall_near;
        let p = &mut self.p;
        // Kinetic energy is summed in fixed chunks (independent of the thread count).
        const CHUNK: usize = 2048;
        let x_ref = &self.x_ref;
        let kick = &self.kick;
        let (rad, mass, inertia, mat, act) =
            (&p.radius, &p.mass, &p.inertia, &p.material, &p.active);
        // Per chunk: kinetic energy, first wall blow-up (particle, wall, overlap), first kick check
        // failure (particle, code: 0 position non-finite, 1 velocity, 2 angular velocity, 3 outside,
        // 4 speed; its position or velocity), the fastest particle (lowest first among equals; its
        // |v|²) and, with `drift_next`, the largest |x − x_ref|² after the drift. The failure data
        // is taken here because with `drift_next` the state moves on.
        struct ChunkOut {
            ke: f64,
            wall_bad: Option<(usize, usize, f64)>,
            bad: Option<(usize, u8, V3)>,
            fastest: (usize, f64),
            max_d2: f64,
        }
        // Each chunk's share of the wall rows: (first row, histories, touch masks).
        let mut wall_parts = Vec::with_capacity(p.len().div_ceil(CHUNK));
        {
            let (mut h_rest, mut t_rest) = (&mut self.wall_hist[..], &mut self.wall_touch[..]);
            let mut row = 0;
            for c in 0..p.len().div_ceil(CHUNK) {
                let end = wall_particles.partition_point(|&a| (a as usize) < (c + 1) * CHUNK);
                let (h1, h2) = std::mem::take(&mut h_rest).split_at_mut((end - row) * nw);
                let (t1, t2) = std::mem::take(&mut t_rest).split_at_mut(end - row);
                (h_rest, t_rest) = (h2, t2);
                wall_parts.push((row, h1, t1));
                row = end;
            }
        }
        let wall_inp = WallInputs {
            walls,
            wall_mat,
            radius: rad,
            mass,
            material: mat,
            params,
            nmat,
            dt,
            rolling,
            frac,
        };
        let chunks: Vec<ChunkOut> = p
            .force
            .par_chunks_mut(CHUNK)
            .zip(p.torque.par_chunks_mut(CHUNK))
            .zip(p.velocity.par_chunks_mut(CHUNK))
            .zip(p.angular_velocity.par_chunks_mut(CHUNK))
            .zip(p.position.par_chunks_mut(CHUNK))
            .zip(wall_parts)
            .enumerate()
            .map(|(c, (((((fs, ts), vs), ws), xs), (row0, whs, masks)))| {
                let first = c * CHUNK;
                let acts = &act[first..first + fs.len()];
                // Each sum below is taken in the order gravity, in-block pair sums, slots, walls,
                // meshes, as one loop did before; separate loops over the chunk (in L2) keep the
                // common path short, and the walls and meshes visit only their own particles.
                // (a) Gravity + the in-block pair sums left by `pair_forces` in `f`, `t`, then the
                // second-side shares of block-crossing pairs (contiguous; slots of separated pairs
                // hold zeros).
                for (off, (f, t)) in fs.iter_mut().zip(ts.iter_mut()).enumerate() {
                    let a = first + off;
                    if !acts[off] {
                        *f = [0.0; 3];
                        *t = [0.0; 3];
                        continue;
                    }
                    let mut fa = add(scale(g, mass[a]), *f);
                    let mut ta = *t;
                    let (s, e) = (pairs.second_start[a], pairs.second_start[a + 1]);
                    for o in &out[s as usize..e as usize] {
                        fa = sub(fa, o.f);
                        ta = add(ta, o.tj);
                    }
                    *f = fa;
                    *t = ta;
                }
                // (b) Walls, over this chunk's wall rows.
                let wall_bad = wall_contacts::chunk(
                    &wall_inp,
                    &mut WallChunk {
                        first,
                        active: acts,
                        rows: &wall_particles[row0..row0 + masks.len()],
                        near: &wall_near[row0..row0 + masks.len()],
                        hist: whs,
                        touch: masks,
                        position: xs,
                        velocity: vs,
                        angular_velocity: ws,
                        force: fs,
                        torque: ts,
                    },
                );
                // (c) Meshes, over this chunk's mesh particles (all active: the candidate lists
                // hold active particles only and are rebuilt when one is frozen).
                let m0 = mesh_particles.partition_point(|&a| (a as usize) < first);
                let m1 = mesh_particles.partition_point(|&a| (a as usize) < first + fs.len());
                for (&a, ft) in mesh_particles[m0..m1].iter().zip(&mesh_ft[m0..m1]) {
                    let off = a as usize - first;
                    fs[off] = add(fs[off], ft.0);
                    ts[off] = add(ts[off], ft.1);
                }
                // (d) Final half kick, kinetic energy, checks and (with `drift_next`) the next
                // step's half kick and drift.
                let mut ke = 0.0;
                let mut bad = None;
                let mut fastest = (first, -1.0);
                let mut max_d2: f64 = 0.0;
                let rows = fs.iter_mut().zip(ts.iter_mut()).zip(vs.iter_mut());
                let rows = rows.zip(ws.iter_mut()).zip(xs.iter_mut());
                for (off, ((((f, t), v), w), x)) in rows.enumerate() {
                    let (fa, ta) = (*f, *t);
                    let a = first + off;
                    if !acts[off] {
                        let v2 = norm2(*v);
                        if v2 > fastest.1 {
                            fastest = (a, v2);
                        }
                        continue;
                    }
                    let [kv, kw, _] = kick[a];
                    *v = axpy(*v, kv, fa);
                    *w = axpy(*w, kw, ta);
                    let v2 = norm2(*v);
                    ke += 0.5 * mass[a] * v2 + 0.5 * inertia[a] * norm2(*w);
                    if v2 > fastest.1 {
                        fastest = (a, v2);
                    }
                    if bad.is_none() {
                        let xa = *x;
                        bad = if !is_finite(xa) {
                            Some((a, 0u8, xa))
                        } else if !is_finite(*v) {
                            Some((a, 1, *v))
                        } else if !is_finite(*w) {
                            Some((a, 2, *w))
                        } else if (0..3).any(|d| xa[d] < lo[d] || xa[d] > hi[d]) {
                            Some((a, 3, xa))
                        } else if v2 > lim.max_speed * lim.max_speed {
                            Some((a, 4, *v))
                        } else {
                            None
                        };
                    }
                    if drift_next {
                        // The next step's half kick and drift, as in `advance`.
                        (*x, *v, *w) = kick_drift(*x, *v, *w, fa, ta, kick[a], dt);
                        // The sums are used up: cleared here, where their lines are in cache,
                        // instead of by the next step's pair kernel.
                        *f = [0.0; 3];
                        *t = [0.0; 3];
                        max_d2 = max_d2.max(norm2(sub(*x, x_ref[a])));
                    }
                }
                ChunkOut {
                    ke,
                    wall_bad,
                    bad,
                    fastest,
                    max_d2,
                }
            })
            .collect();
        let step = self.step;
        let wall_bad = chunks.iter().find_map(|c| c.wall_bad);
        let overlap = (wall_bad.map(|(k, w, d)| (k, format!("wall {w}"), d))).or_else(|| {
            mesh_bad.map(|(a, (tl, tri, d))| (a, format!("tool {tl} triangle {tri}"), d))
        });
        if let Some((k, partner, overlap)) = overlap {
            return Err(DemError::OverlapBlowUp {
                step,
                id: p.id[k],
                partner,
                overlap,
                limit: frac * p.radius[k],
            });
        }
        let ke: f64 = chunks.iter().map(|c| c.ke).sum();
        if let Some((k, code, x)) = chunks.iter().find_map(|c| c.bad) {
            let id = p.id[k];
            return Err(match code {
                0 => DemError::NonFinite {
                    step,
                    id,
                    quantity: "position",
                },
                1 => DemError::NonFinite {
                    step,
                    id,
                    quantity: "velocity",
                },
                2 => DemError::NonFinite {
                    step,
                    id,
                    quantity: "angular velocity",
                },
                3 => DemError::LeftDomain {
                    step,
                    id,
                    x: x[0],
                    y: x[1],
                    z: x[2],
                },
                _ => DemError::SpeedBlowUp {
                    step,
                    id,
                    speed: norm(x),
                    limit: lim.max_speed,
                },
            });
        }
        let floor = 0.5 * self.total_mass * lim.ke_floor_speed * lim.ke_floor_speed;
        if ke > lim.ke_jump_factor * self.ke_last + floor {
            // The first chunk holding the largest |v|² (lowest index among equals).
            let mut fastest = (0, -1.0);
            for c in &chunks {
                if c.fastest.1 > fastest.1 {
                    fastest = c.fastest;
                }
            }
            return Err(DemError::EnergyBlowUp {
                step,
                id: p.id[fastest.0],
                before: self.ke_last,
                after: ke,
            });
        }
        self.ke_last = ke;
        Ok(drift_next.then(|| chunks.iter().map(|c| c.max_d2).fold(0.0, f64::max)))
    }
}

/// The first half kick and drift of velocity Verlet (v += ½dt·F/m, ω += ½dt·T/I, x += dt·v) with
/// a particle's kick factors ([`Simulation::set_kick_factors`]); returns the new (x, v, ω). The one
/// definition for the drift pass and the fused pass, which must agree bit for bit.
#[inline(always)]
fn kick_drift(x: V3, v: V3, w: V3, f: V3, t: V3, kick: [f64; 3], dt: f64) -> (V3, V3, V3) {
    let [_, kw, kd] = kick;
    let v = axpy(v, kd, f);
    (axpy(x, dt, v), v, axpy(w, kw, t))
}

/// The particles (at positions `x`, ascending) within R + skin of a wall; only these can touch one
/// before the next rebuild (a rebuild comes after skin/2 of motion).
fn near_walls(walls: &[AxisWall], x: &[V3], r: &[f64], skin: f64) -> (Vec<u32>, Vec<u32>) {
    (0..x.len() as u32)
        .filter_map(|k| {
            let a = k as usize;
            let near = (walls.iter().enumerate())
                .filter(|(_, w)| w.distance(x[a]) < r[a] + skin)
                .fold(0u32, |m, (wi, _)| m | 1 << wi);
            (near != 0).then_some((k, near))
        })
        .unzip()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dem::SOIL;

    /// Wall histories by particle id: (id, floor spring ξ, touch mask) of each wall row.
    fn wall_rows_by_id(sim: &Simulation) -> Vec<(u32, V3, u32)> {
        let mut rows: Vec<_> = (sim.wall_particles.iter().enumerate())
            .map(|(row, &k)| {
                let xi = sim.wall_hist[row * sim.nw()].xi;
                (sim.p.id[k as usize], xi, sim.wall_touch[row])
            })
            .collect();
        rows.sort_by_key(|r| r.0);
        rows
    }

    /// Wall rows are compact (near-wall particles only) and renumbered at every rebuild: a sticking
    /// particle's tangential spring must come through a reordering of the particles unchanged.
    #[test]
    fn wall_histories_survive_a_reordering() {
        let hi = [0.04, 0.02, 0.04];
        let mut c = SimConfig::new(1e-5, [0.0; 3], hi);
        c.walls = AxisWall::open_box([0.0; 3], hi);
        let mut sim = Simulation::new(c).unwrap();
        // Two spheres creeping on the floor (sticking: non-zero springs) and one floating far from
        // every wall (no wall row).
        let mut a = ParticleInit::at_rest([0.03, 0.01, 0.002], 0.002, SOIL);
        a.velocity = [1e-3, 0.0, 0.0];
        let mut b = ParticleInit::at_rest([0.01, 0.01, 0.002], 0.002, SOIL);
        b.velocity = [0.0, -2e-3, 0.0];
        let f = ParticleInit::at_rest([0.02, 0.01, 0.02], 0.002, SOIL);
        sim.add_particles(&[a, b, f]).unwrap();
        sim.run(200).unwrap();
        let before = wall_rows_by_id(&sim);
        assert_eq!(before.iter().map(|r| r.0).collect::<Vec<_>>(), [0, 1]);
        assert!(
            before.iter().all(|r| norm(r.1) > 0.0 && r.2 == 1),
            "{before:?}"
        );
        // Reverse the particle order (new k ← old perm[k]) and carry the wall rows over.
        let n = sim.p.len() as u32;
        let perm: Vec<u32> = (0..n).rev().collect();
        sim.p.permute(&perm);
        sim.x_ref.clone_from(&sim.p.position);
        sim.carry_wall_rows(&perm);
        assert_eq!(wall_rows_by_id(&sim), before);
        assert!(sim.wall_particles.windows(2).all(|w| w[0] < w[1]));
        // A checkpoint keeps them too (rows expanded per particle on write, compacted on read).
        let back = Simulation::restore(&sim.checkpoint()).unwrap();
        assert_eq!(wall_rows_by_id(&back), before);
    }
}
