//! Particle–tool-triangle contacts of a step: each particle near a tool (its candidate triangles
//! are listed at every rebuild, `rebuild.rs`) finds its contacts, resolves them with the scalar law
//! (`dem::contact::resolve`) in parallel, then the results are booked in particle order into the
//! contact histories and the tools' per-triangle and total accumulators. The particles' mesh force
//! and torque are added by the per-particle pass (`integrate.rs`).

use rayon::prelude::*;

use super::Simulation;
use crate::dem::cohesion::sphere_wall_area;
use crate::dem::contact::{resolve, ContactIn};
use crate::dem::mesh_tool::{MeshContact, MeshHit};
use crate::dem::vec3::{add, cross, scale, sub, V3};

/// One particle's contact with a tool triangle this step (booked into the tool accumulators).
#[derive(Clone, Copy)]
pub(super) struct MeshRecord {
    tool: u32,
    tri: u32,
    /// Force of the particle on the tool [N].
    force: V3,
    point: V3,
    archard: f64,
}
impl std::fmt::Debug for MeshRecord {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "MeshRecord")
    }
}

impl Simulation {
    /// Per particle near a tool: new histories, force, torque, records, worst overlap.
    #[allow(clippy::type_complexity)]
    pub(super) fn mesh_forces(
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
    pub(super) fn apply_mesh(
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
}
