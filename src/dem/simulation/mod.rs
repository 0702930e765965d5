//! The engine loop (velocity Verlet, LIGGGHTS `nve/sphere` order). `Simulation::advance` is the one
//! place that knows the order of a step; each stage lives in its own file:
//!
//! 1. half kick + drift (`integrate.rs`; inside [`Simulation::run`] the previous step's final pass
//!    did it) → tool poses → neighbour rebuild if needed (`rebuild.rs`: cell sort, pair list, wall
//!    rows, tool-triangle candidates);
//! 2. pair forces (`pair_contacts.rs`, parallel over force blocks, `pair_kernel.rs` per block:
//!    reactions inside a block added straight to the partner, block-crossing ones left in slots);
//! 3. mesh contacts and tool accumulators (`mesh_contacts.rs`);
//! 4. one per-particle pass (`integrate.rs`, parallel, fixed order): gather of the slots with
//!    gravity, walls (`wall_contacts.rs`) and meshes, final half kick and blow-up checks. Inside
//!    [`Simulation::run`] that pass also does the next step's half kick and drift (same operations,
//!    one pass and one barrier less).
//!
//! Every sum is taken in an order fixed by the data, never by the thread schedule, so results are
//! bit-identical on any rayon thread count.
//!
//! Also here: `config.rs` ([`SimConfig`]), `snapshot.rs` ([`Snapshot`], ParaView frames),
//! `state.rs` (checkpoint and restore), `f64x8.rs` (the pair kernel's 8-lane vectors).
//!
//! The contact law is written twice. `dem::contact::resolve` (with `dem::hertz_mindlin`,
//! `dem::rolling` and `dem::cohesion`) serves walls, meshes and the scalar pair kernel;
//! `pair_kernel.rs` (`lane_law`) repeats it for 8 particle pairs at a time, the same operations in
//! the same order. `every_pair_kernel_gives_the_same_bits` (`tests/suite/dem_state.rs`) checks that the
//! two agree bit for bit: a change to the law is made in both.

mod config;
mod f64x8;
mod integrate;
mod mesh_contacts;
mod pair_contacts;
mod pair_kernel;
mod rebuild;
mod snapshot;
mod state;
mod wall_contacts;

pub use config::SimConfig;
pub use pair_kernel::PairKernel;
pub use snapshot::{Snapshot, ToolSnapshot};

use pair_contacts::PairOut;

use super::contact::ContactHistory;
use super::error::{check_positive, DemError, DemResult};
use super::materials::PairParams;
use super::mesh_tool::{MeshContact, RigidMotion, Tool};
use super::neighbour::PairList;
use super::particles::{ParticleInit, Particles};
use super::phase_times::{lap, PhaseTimes};
use super::timestep::{hertz_contact_time, rayleigh_time};
use super::vec3::{is_finite, norm, norm2, scale, sub, V3};
use crate::mesh::TriMesh;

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
        // Ids are never reused: removed particles keep theirs.
        let first = self.index_of_id.len() as u32;
        if self.index_of_id.len() + init.len() > u32::MAX as usize / 2 {
            return Err(DemError::InvalidParameter {
                name: "particle count",
                value: (self.index_of_id.len() + init.len()) as f64,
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
        self.index_of_id
            .get(id as usize)
            .filter(|&&k| k != u32::MAX)
            .map(|&k| k as usize)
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

    /// How particle pairs are resolved: in SIMD lanes (the default) or one at a time. Every kernel
    /// gives the same bits (tested); the choice is for tests and A/B runs.
    pub fn set_pair_kernel(&mut self, kernel: PairKernel) {
        self.pair_kernel = kernel;
    }

    /// One time step. `drifted` is `Some(max |x − x_ref|²)` when the previous step's final pass
    /// already did this step's half kick and drift; with `drift_next`, this step's final pass does
    /// the next one's and returns its `Some(max |x − x_ref|²)`.
    fn advance(&mut self, drifted: Option<f64>, drift_next: bool) -> DemResult<Option<f64>> {
        let mut clock = self.phase_times.is_some().then(std::time::Instant::now);
        // 1. Half kick + drift (unless the previous step's final pass did it: same operations).
        let max_d2 = if let Some(d2) = drifted {
            d2
        } else {
            self.drift()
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
}
