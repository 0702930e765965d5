//! Velocity Verlet: the first half kick and drift, the per-particle pass (forces gathered with
//! gravity, walls and meshes, then the final half kick and the blow-up checks, fused in
//! [`Simulation::run`] with the next step's half kick and drift), the kick factors, and the step
//! and run loops.

use rayon::prelude::*;

use super::wall_contacts::{self, WallChunk, WallInputs};
use super::Simulation;
use crate::dem::error::{DemError, DemResult};
use crate::dem::mesh_tool::Tool;
use crate::dem::vec3::{add, axpy, is_finite, norm, norm2, scale, sub, V3};

impl Simulation {
    /// Advances one time step.
    pub fn step(&mut self) -> DemResult<()> {
        self.advance(None, false).map(|_| ())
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

    /// The first half kick and drift of every active particle (stage 1 of a step); returns the
    /// largest |x − x_ref|².
    pub(super) fn drift(&mut self) -> f64 {
        let dt = self.cfg.dt;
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
    }

    /// Per particle, in one pass over fixed chunks: the force and torque (gravity + the in-block pair
    /// sums left by `pair_forces` + the slots of block-crossing pairs + walls + meshes, in that
    /// order), then the final half kick, the kinetic energy and the blow-up checks. One pass instead
    /// of a gather and a kick saves a read and write of every force and torque per step.
    /// `mesh_ft` holds the mesh force and torque of each particle in `mesh_particles` (ascending).
    /// Errors come in a fixed order: wall overlap, then mesh overlap (`mesh_bad`), then non-finite,
    /// out-of-domain and speed (lowest particle first within each), then the energy jump.
    /// With `drift_next`, each particle then also gets the next step's half kick and drift (the
    /// same operations as [`Simulation::drift`]), and the largest |x − x_ref|² is returned.
    pub(super) fn finish(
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
                        // The next step's half kick and drift, as in `drift`.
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
