//! Checkpoint encode/decode of the full engine state (`dem::checkpoint` holds the
//! byte format): f64 as raw little-endian bits so a restored run continues bit-identically.

use super::rebuild::near_walls;
use super::*;
use crate::dem::checkpoint::{Reader, Writer};
use crate::dem::materials::{Interaction, Material, MaterialTable};
use crate::dem::rolling::{LeverArm, RollingModel};
use crate::dem::timestep::StabilityLimits;
use crate::dem::walls::AxisWall;

const MAGIC: u64 = u64::from_le_bytes(*b"MBDEMv01");

fn put_hist(w: &mut Writer, h: &ContactHistory) {
    w.v3(h.xi);
    w.v3(h.mr);
}

fn get_hist(r: &mut Reader) -> DemResult<ContactHistory> {
    Ok(ContactHistory {
        xi: r.v3()?,
        mr: r.v3()?,
    })
}

impl Simulation {
    /// The full state (configuration, particles, contact histories, neighbour lists, tools with their
    /// accumulators) as bytes; [`Simulation::restore`] continues bit-identically.
    pub fn checkpoint(&self) -> Vec<u8> {
        let mut w = Writer::default();
        w.u64(MAGIC);
        let c = &self.cfg;
        w.f64(c.dt);
        w.v3(c.gravity);
        w.v3(c.domain_lo);
        w.v3(c.domain_hi);
        w.f64(c.skin);
        w.usize(c.walls.len());
        for wall in &c.walls {
            w.usize(wall.axis);
            w.f64(wall.position);
            w.f64(wall.side);
        }
        w.usize(c.wall_material);
        let n = c.materials.len();
        w.usize(n);
        for m in &c.materials.materials {
            w.f64(m.density);
            w.f64(m.youngs_modulus);
            w.f64(m.poisson_ratio);
        }
        for a in 0..n {
            for b in 0..n {
                let it = c.materials.interaction(a, b);
                w.f64(it.restitution);
                w.f64(it.friction);
                w.f64(it.rolling_friction);
                w.f64(it.cohesion_energy_density);
            }
        }
        w.u64(match c.rolling {
            RollingModel::None => 0,
            RollingModel::Cdt(LeverArm::ContactDistance) => 1,
            RollingModel::Cdt(LeverArm::EffectiveRadius) => 2,
            RollingModel::Epsd2 => 3,
        });
        let l = &c.limits;
        for v in [
            l.max_rayleigh_fraction,
            l.min_steps_per_contact,
            l.impact_speed,
            l.max_overlap_fraction,
            l.max_speed,
            l.ke_jump_factor,
            l.ke_floor_speed,
        ] {
            w.f64(v);
        }
        let p = &self.p;
        w.u32s(&p.id);
        w.v3s(&p.position);
        w.v3s(&p.velocity);
        w.v3s(&p.angular_velocity);
        w.f64s(&p.radius);
        w.f64s(&p.mass);
        w.f64s(&p.inertia);
        w.u32s(&p.material);
        w.u32s(&p.tag);
        w.bools(&p.active);
        w.v3s(&p.force);
        w.v3s(&p.torque);
        // Wall histories per particle (rows expanded; particles far from every wall hold none).
        let nw = self.nw();
        w.usize(p.len() * nw);
        let mut rows = self.wall_particles.iter().enumerate().peekable();
        for k in 0..p.len() {
            match rows.next_if(|(_, &a)| a as usize == k) {
                Some((row, _)) => self.wall_hist[row * nw..(row + 1) * nw]
                    .iter()
                    .for_each(|h| put_hist(&mut w, h)),
                None => (0..nw).for_each(|_| put_hist(&mut w, &ContactHistory::default())),
            }
        }
        w.usize(self.mesh_hist.len());
        for mh in &self.mesh_hist {
            w.usize(mh.len());
            for m in mh {
                w.u64(m.tool as u64);
                w.u64(m.key);
                put_hist(&mut w, &m.hist);
            }
        }
        w.usize(self.tools.len());
        for t in &self.tools {
            w.v3s(&t.mesh.vertices);
            let flat: Vec<u32> = t.mesh.triangles.iter().flatten().copied().collect();
            w.u32s(&flat);
            w.usize(t.material);
            w.v3(t.motion.velocity);
            w.v3(t.motion.angular_velocity);
            w.v3(t.motion.pivot);
            w.f64(t.t0);
            w.v3(t.force);
            w.v3(t.torque);
            w.v3s(&t.tri_force);
            w.v3s(&t.tri_force_sum);
            w.f64s(&t.tri_archard);
            w.u32s(&t.tri_contacts);
            w.u64s(&t.tri_contact_steps);
            w.u64(t.accumulated_steps);
        }
        w.u32s(&self.pairs.i);
        w.u32s(&self.pairs.j);
        (0..self.pairs.i.len()).for_each(|k| put_hist(&mut w, &self.pairs.hist(k)));
        w.v3s(&self.x_ref);
        w.f64(self.t_ref);
        w.u32s(&self.mesh_start);
        w.u32s(&self.mesh_tool);
        w.u32s(&self.mesh_tri);
        w.u32s(&self.mesh_particles);
        w.u32s(&self.index_of_id);
        w.bool(self.need_rebuild);
        w.u64(self.step);
        w.f64(self.ke_last);
        w.f64(self.r_max);
        w.u64(self.rebuilds);
        w.buf
    }

    /// Rebuilds a simulation from [`Simulation::checkpoint`] bytes.
    pub fn restore(bytes: &[u8]) -> DemResult<Simulation> {
        let bad = |m: &str| DemError::Checkpoint(m.to_string());
        let mut r = Reader::new(bytes);
        if r.u64()? != MAGIC {
            return Err(bad("not an mbopt DEM checkpoint (magic)"));
        }
        let dt = r.f64()?;
        let gravity = r.v3()?;
        let domain_lo = r.v3()?;
        let domain_hi = r.v3()?;
        let skin = r.f64()?;
        let nwall = r.usize()?;
        let mut walls = Vec::with_capacity(nwall);
        for _ in 0..nwall {
            walls.push(AxisWall {
                axis: r.usize()?,
                position: r.f64()?,
                side: r.f64()?,
            });
        }
        let wall_material = r.usize()?;
        let nm = r.usize()?;
        let mut mats = Vec::with_capacity(nm);
        for _ in 0..nm {
            mats.push(Material {
                density: r.f64()?,
                youngs_modulus: r.f64()?,
                poisson_ratio: r.f64()?,
            });
        }
        let mut its = Vec::with_capacity(nm * nm);
        for _ in 0..nm * nm {
            its.push(Interaction {
                restitution: r.f64()?,
                friction: r.f64()?,
                rolling_friction: r.f64()?,
                cohesion_energy_density: r.f64()?,
            });
        }
        let first = *its.first().ok_or_else(|| bad("no materials"))?;
        let mut materials = MaterialTable::new(mats, first)?;
        for a in 0..nm {
            for b in 0..nm {
                materials.set_interaction(a, b, its[a * nm + b])?;
            }
        }
        let rolling = match r.u64()? {
            0 => RollingModel::None,
            1 => RollingModel::Cdt(LeverArm::ContactDistance),
            2 => RollingModel::Cdt(LeverArm::EffectiveRadius),
            3 => RollingModel::Epsd2,
            v => return Err(DemError::Checkpoint(format!("rolling model code {v}"))),
        };
        let limits = StabilityLimits {
            max_rayleigh_fraction: r.f64()?,
            min_steps_per_contact: r.f64()?,
            impact_speed: r.f64()?,
            max_overlap_fraction: r.f64()?,
            max_speed: r.f64()?,
            ke_jump_factor: r.f64()?,
            ke_floor_speed: r.f64()?,
        };
        let cfg = SimConfig {
            dt,
            gravity,
            domain_lo,
            domain_hi,
            skin,
            walls,
            wall_material,
            materials,
            rolling,
            limits,
        };
        let mut sim = Simulation::new(cfg)?;
        let p = Particles {
            id: r.u32s()?,
            position: r.v3s()?,
            velocity: r.v3s()?,
            angular_velocity: r.v3s()?,
            radius: r.f64s()?,
            mass: r.f64s()?,
            inertia: r.f64s()?,
            material: r.u32s()?,
            tag: r.u32s()?,
            active: r.bools()?,
            force: r.v3s()?,
            torque: r.v3s()?,
        };
        let n = p.len();
        let lens = [
            p.position.len(),
            p.velocity.len(),
            p.angular_velocity.len(),
            p.radius.len(),
            p.mass.len(),
            p.inertia.len(),
            p.material.len(),
            p.tag.len(),
            p.active.len(),
            p.force.len(),
            p.torque.len(),
        ];
        if lens.iter().any(|&l| l != n) {
            return Err(bad("particle arrays of different lengths"));
        }
        if p.material.iter().any(|&m| m as usize >= nm) {
            return Err(bad("particle material out of range"));
        }
        sim.p = p;
        let nwh = r.usize()?;
        if nwh != n * sim.nw() {
            return Err(bad("wall history length"));
        }
        let full_wall: Vec<ContactHistory> = (0..nwh)
            .map(|_| get_hist(&mut r))
            .collect::<DemResult<_>>()?;
        let nmh = r.usize()?;
        if nmh != n {
            return Err(bad("mesh history length"));
        }
        for _ in 0..nmh {
            let k = r.usize()?;
            let mut v = Vec::with_capacity(k);
            for _ in 0..k {
                v.push(MeshContact {
                    tool: r.u32()?,
                    key: r.u64()?,
                    hist: get_hist(&mut r)?,
                });
            }
            sim.mesh_hist.push(v);
        }
        let ntools = r.usize()?;
        for _ in 0..ntools {
            let vertices = r.v3s()?;
            let flat = r.u32s()?;
            if flat.len() % 3 != 0 {
                return Err(bad("triangle list"));
            }
            let triangles = flat.chunks(3).map(|c| [c[0], c[1], c[2]]).collect();
            let material = r.usize()?;
            sim.cfg.materials.check_index(material)?;
            let motion = RigidMotion {
                velocity: r.v3()?,
                angular_velocity: r.v3()?,
                pivot: r.v3()?,
            };
            let t0 = r.f64()?;
            let mut t = Tool::new(
                TriMesh {
                    vertices,
                    triangles,
                },
                material,
                motion,
                t0,
            )?;
            t.force = r.v3()?;
            t.torque = r.v3()?;
            t.tri_force = r.v3s()?;
            t.tri_force_sum = r.v3s()?;
            t.tri_archard = r.f64s()?;
            t.tri_contacts = r.u32s()?;
            t.tri_contact_steps = r.u64s()?;
            t.accumulated_steps = r.u64()?;
            let nt = t.mesh.triangles.len();
            if [
                t.tri_force.len(),
                t.tri_force_sum.len(),
                t.tri_archard.len(),
                t.tri_contacts.len(),
                t.tri_contact_steps.len(),
            ]
            .iter()
            .any(|&l| l != nt)
            {
                return Err(bad("tool accumulator length"));
            }
            sim.tools.push(t);
        }
        let pi = r.u32s()?;
        let pj = r.u32s()?;
        if pi.len() != pj.len()
            || pi.iter().chain(&pj).any(|&k| k as usize >= n)
            || pi.windows(2).any(|w| w[0] > w[1])
            || pi.iter().zip(&pj).any(|(&a, &b)| b <= a)
        {
            return Err(bad("pair list"));
        }
        let hist = (0..pi.len())
            .map(|_| get_hist(&mut r))
            .collect::<DemResult<Vec<_>>>()?;
        let xi = hist.iter().map(|h| h.xi).collect();
        let mr = if sim.cfg.rolling == RollingModel::Epsd2 {
            hist.iter().map(|h| h.mr).collect()
        } else {
            Vec::new()
        };
        sim.pairs = PairList::from_parts(n, pi, pj, xi, mr);
        sim.pairs.set_effective(&sim.p.radius, &sim.p.mass);
        sim.pair_out = vec![PairOut::default(); sim.pairs.slots()];
        sim.x_ref = r.v3s()?;
        sim.t_ref = r.f64()?;
        sim.mesh_start = r.u32s()?;
        sim.mesh_tool = r.u32s()?;
        sim.mesh_tri = r.u32s()?;
        sim.mesh_particles = r.u32s()?;
        sim.index_of_id = r.u32s()?;
        sim.need_rebuild = r.bool()?;
        sim.step = r.u64()?;
        sim.ke_last = r.f64()?;
        sim.r_max = r.f64()?;
        sim.rebuilds = r.u64()?;
        sim.total_mass = sim.p.mass.iter().sum();
        sim.set_kick_factors();
        // Wall rows for the particles near a wall at x_ref, as the last rebuild made them.
        (sim.wall_particles, sim.wall_near) =
            near_walls(&sim.cfg.walls, &sim.x_ref, &sim.p.radius, sim.cfg.skin);
        let nwl = sim.nw();
        sim.wall_hist = sim
            .wall_particles
            .iter()
            .flat_map(|&k| {
                full_wall[k as usize * nwl..(k as usize + 1) * nwl]
                    .iter()
                    .copied()
            })
            .collect();
        sim.wall_touch = sim
            .wall_hist
            .chunks(nwl)
            .map(|c| {
                c.iter()
                    .enumerate()
                    .filter(|(_, h)| **h != ContactHistory::default())
                    .fold(0u32, |m, (w, _)| m | (1 << w))
            })
            .collect();
        let ok_mesh = sim.mesh_start.len() == n + 1
            && sim.mesh_start.windows(2).all(|w| w[0] <= w[1])
            && *sim.mesh_start.last().unwrap_or(&0) as usize == sim.mesh_tri.len()
            && sim.mesh_tool.len() == sim.mesh_tri.len()
            && sim
                .mesh_tool
                .iter()
                .all(|&t| (t as usize) < sim.tools.len())
            && sim
                .mesh_tool
                .iter()
                .zip(&sim.mesh_tri)
                .all(|(&t, &k)| (k as usize) < sim.tools[t as usize].mesh.triangles.len())
            && sim.mesh_particles.iter().all(|&k| (k as usize) < n);
        if !ok_mesh || sim.x_ref.len() != n || !ids_consistent(&sim.index_of_id, &sim.p.id) {
            return Err(bad(
                "neighbour or candidate lists inconsistent with the particles",
            ));
        }
        if !r.finished() {
            return Err(bad("trailing bytes"));
        }
        let t = sim.time();
        for tool in &mut sim.tools {
            tool.set_time(t);
        }
        Ok(sim)
    }
}

/// Every present particle's id maps to its index and every other id is marked removed.
fn ids_consistent(index_of_id: &[u32], id: &[u32]) -> bool {
    let present = index_of_id.iter().filter(|&&k| k != u32::MAX).count();
    present == id.len()
        && id.iter().enumerate().all(|(k, &i)| {
            index_of_id
                .get(i as usize)
                .is_some_and(|&m| m as usize == k)
        })
}
