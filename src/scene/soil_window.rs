//! Model only the soil that can still move (docs/design.md §4.3).
//!
//! Every bed particle is in one of three states: *held* (at rest in the undisturbed bed, not yet reached by
//! the active region), *active* (integrated) or *frozen* (it moved, came to rest behind the last bottom and
//! will not be ploughed again, so it is held where it lies). Held and frozen particles exert contact forces on
//! active ones but never move, and two of them never interact; so one that no active particle can reach before
//! the next check has no effect on the run and is left out of the simulation altogether. Only soil within a
//! boundary layer of the active particles is *present*; the rest keeps its position here. That is exact:
//! leaving such a particle out changes nothing but the order of floating-point sums. Freezing is the one
//! approximation, and [`FreezeRule`]'s defaults were chosen so that it moves every metric by less than its
//! standard error (paired runs, docs/benchmarks.md).
//!
//! Presence: the reach d is the contact range (2 R_max + skin) plus the farthest an active particle may move
//! before the next check. At each check a particle that is not present is admitted when an active particle
//! lies within r = ⌈d / cell⌉ cells of its own along every axis (so every particle within d of an active one is
//! caught); a present held or frozen particle is removed when no active particle lies in its cell or the 26
//! around it on a grid of 2 r cells (so none within 2 d). The gap between the two is the hysteresis that keeps
//! particles from going in and out.
//!
//! Hand-written rather than parry's BVH: the sets change every check and only need "is any active particle in
//! the neighbouring cells", which a hash of occupied cells answers in one lookup per cell.

use std::collections::{HashMap, HashSet};

use serde::{Deserialize, Serialize};

use super::SceneError;
use crate::dem::checkpoint::{Reader, Writer};
use crate::dem::{DemError, DemResult, ParticleInit, Simulation, Snapshot, SOIL};

/// When soil behind the last bottom is frozen. A particle freezes when it lies more than `margin_m` behind
/// the rearmost point of the last bottom and its speed has stayed below `rest_speed_m_s` at every check for
/// `rest_time_s`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FreezeRule {
    /// false: nothing freezes (every activated particle moves until the run ends).
    #[serde(default = "yes")]
    pub enabled: bool,
    /// Distance behind the last bottom's rearmost point beyond which soil may freeze [m], ≥ 0.
    #[serde(default = "default_margin")]
    pub margin_m: f64,
    /// Speed below which a particle counts as at rest [m/s], > 0.
    #[serde(default = "default_rest_speed")]
    pub rest_speed_m_s: f64,
    /// Time a particle must stay at rest before it freezes [s], ≥ 0.
    #[serde(default = "default_rest_time")]
    pub rest_time_s: f64,
}

fn yes() -> bool {
    true
}
fn default_margin() -> f64 {
    0.05
}
fn default_rest_speed() -> f64 {
    0.02
}
fn default_rest_time() -> f64 {
    0.02
}

impl Default for FreezeRule {
    fn default() -> Self {
        FreezeRule {
            enabled: true,
            margin_m: default_margin(),
            rest_speed_m_s: default_rest_speed(),
            rest_time_s: default_rest_time(),
        }
    }
}

impl FreezeRule {
    /// Nothing freezes.
    pub fn off() -> Self {
        FreezeRule {
            enabled: false,
            ..FreezeRule::default()
        }
    }

    /// The first field out of range, with its allowed range.
    pub fn invalid_field(&self) -> Option<(&'static str, f64, &'static str)> {
        let ok = |v: f64, lo: f64, hi: f64| v.is_finite() && v >= lo && v <= hi;
        if !ok(self.margin_m, 0.0, 10.0) {
            return Some(("margin_m", self.margin_m, "0 … 10 m"));
        }
        if !(ok(self.rest_speed_m_s, 0.0, 10.0) && self.rest_speed_m_s > 0.0) {
            return Some((
                "rest_speed_m_s",
                self.rest_speed_m_s,
                "greater than 0, at most 10 m/s",
            ));
        }
        if !ok(self.rest_time_s, 0.0, 10.0) {
            return Some(("rest_time_s", self.rest_time_s, "0 … 10 s"));
        }
        None
    }
}

/// State of one bed particle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Soil {
    Held,
    Active,
    Frozen,
}

const ABSENT: u32 = u32::MAX;

type Cell = [i64; 3];

fn cell_of(x: [f64; 3], h: f64) -> Cell {
    x.map(|c| (c / h).floor() as i64)
}

/// The cells within `r` cells of `c` along every axis.
fn around(c: Cell, r: i64) -> impl Iterator<Item = Cell> {
    (-r..=r).flat_map(move |i| {
        (-r..=r).flat_map(move |j| (-r..=r).map(move |k| [c[0] + i, c[1] + j, c[2] + k]))
    })
}

/// Counts of a run, for the cost record.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WindowCounts {
    pub active: usize,
    pub present: usize,
    pub frozen: usize,
}

/// The bed's particles and which of them the simulation holds.
pub(super) struct SoilWindow {
    state: Vec<Soil>,
    /// Simulation id of each bed particle, or [`ABSENT`].
    sim_id: Vec<u32>,
    /// Position of each particle that is not present (bed position, or where it was removed) [m].
    position: Vec<[f64; 3]>,
    radius: Vec<f64>,
    /// Time since which an active particle has been below the rest speed at every check [s].
    rest_since: Vec<f64>,
    /// Particles not present, by cell (entries go stale when a particle is admitted or moved; skipped).
    absent: HashMap<Cell, Vec<u32>>,
    cell_m: f64,
    counts: WindowCounts,
}

impl SoilWindow {
    /// A window on the bed particles at `positions` with `radii` (tags are their indices) and presence cells
    /// of `cell_m`; `all_active`: every particle moves from the start (and so is present), otherwise every
    /// particle starts held and absent.
    pub fn new(
        sim: &mut Simulation,
        positions: &[[f64; 3]],
        radii: &[f64],
        all_active: bool,
        cell_m: f64,
    ) -> Result<Self, SceneError> {
        let n = positions.len();
        let mut w = SoilWindow {
            state: vec![if all_active { Soil::Active } else { Soil::Held }; n],
            sim_id: vec![ABSENT; n],
            position: positions.to_vec(),
            radius: radii.to_vec(),
            rest_since: vec![f64::INFINITY; n],
            absent: HashMap::new(),
            cell_m,
            counts: WindowCounts::default(),
        };
        if all_active {
            let all: Vec<u32> = (0..n as u32).collect();
            w.add(sim, &all)?;
        } else {
            for b in 0..n as u32 {
                let c = cell_of(w.position[b as usize], cell_m);
                w.absent.entry(c).or_default().push(b);
            }
        }
        w.count(sim);
        Ok(w)
    }

    pub fn counts(&self) -> WindowCounts {
        self.counts
    }

    fn count(&mut self, sim: &Simulation) {
        self.counts.present = sim.particles().len();
    }

    /// Adds the absent bed particles `beds` (ascending) to the simulation in their current state.
    fn add(&mut self, sim: &mut Simulation, beds: &[u32]) -> Result<(), SceneError> {
        if beds.is_empty() {
            return Ok(());
        }
        let init: Vec<ParticleInit> = beds
            .iter()
            .map(|&b| {
                let k = b as usize;
                ParticleInit {
                    tag: b,
                    active: self.state[k] == Soil::Active,
                    ..ParticleInit::at_rest(self.position[k], self.radius[k], SOIL)
                }
            })
            .collect();
        let first = sim.add_particles(&init)?;
        for (i, &b) in beds.iter().enumerate() {
            self.sim_id[b as usize] = first + i as u32;
            if self.state[b as usize] == Soil::Active {
                self.counts.active += 1;
            }
        }
        Ok(())
    }

    /// Activates the held bed particles `beds` (ascending), admitting those not present.
    pub fn activate(&mut self, sim: &mut Simulation, beds: &[u32]) -> Result<(), SceneError> {
        let mut absent = Vec::new();
        for &b in beds {
            let k = b as usize;
            if self.state[k] != Soil::Held {
                continue;
            }
            self.state[k] = Soil::Active;
            if self.sim_id[k] == ABSENT {
                absent.push(b);
            } else {
                sim.set_active(self.sim_id[k], true)?;
                self.counts.active += 1;
            }
        }
        self.add(sim, &absent)?;
        self.count(sim);
        Ok(())
    }

    /// Freezes every active particle with y < `y_line` that has been slower than the rule's rest speed at
    /// every check for its rest time (speeds read now).
    pub fn freeze(
        &mut self,
        sim: &mut Simulation,
        rule: &FreezeRule,
        y_line: f64,
    ) -> Result<(), SceneError> {
        if !rule.enabled {
            return Ok(());
        }
        let t = sim.time();
        let p = sim.particles();
        let v2 = rule.rest_speed_m_s * rule.rest_speed_m_s;
        let mut freeze = Vec::new();
        for k in 0..p.len() {
            if !p.active[k] {
                continue;
            }
            let b = p.tag[k] as usize;
            let v = p.velocity[k];
            if v[0] * v[0] + v[1] * v[1] + v[2] * v[2] >= v2 {
                self.rest_since[b] = f64::INFINITY;
                continue;
            }
            if self.rest_since[b].is_infinite() {
                self.rest_since[b] = t;
            }
            if p.position[k][1] < y_line && t - self.rest_since[b] >= rule.rest_time_s {
                freeze.push(b as u32);
            }
        }
        freeze.sort_unstable();
        for b in freeze {
            self.state[b as usize] = Soil::Frozen;
            sim.set_active(self.sim_id[b as usize], false)?;
            self.counts.active -= 1;
            self.counts.frozen += 1;
        }
        Ok(())
    }

    /// Occupied cells of the active particles on a grid of `h`.
    fn active_cells(sim: &Simulation, h: f64) -> HashSet<Cell> {
        let p = sim.particles();
        (0..p.len())
            .filter(|&k| p.active[k])
            .map(|k| cell_of(p.position[k], h))
            .collect()
    }

    /// Admits every absent particle within `reach_m` of an active one (at least the window's cell), then
    /// removes every present held or frozen particle that no active one can reach within twice that (module
    /// docs). `reach_m` is the contact range plus the farthest an active particle may move before the next
    /// call.
    pub fn update_presence(
        &mut self,
        sim: &mut Simulation,
        reach_m: f64,
    ) -> Result<(), SceneError> {
        let r = ((reach_m / self.cell_m).ceil() as i64).max(1);
        let near = Self::active_cells(sim, self.cell_m);
        let mut admit = Vec::new();
        let mut cells: Vec<Cell> = near.iter().flat_map(|&c| around(c, r)).collect();
        cells.sort_unstable();
        cells.dedup();
        for c in cells {
            if let Some(list) = self.absent.get_mut(&c) {
                for &b in list.iter() {
                    if self.sim_id[b as usize] == ABSENT {
                        admit.push(b);
                    }
                }
                list.clear();
            }
        }
        admit.sort_unstable();
        admit.dedup();
        self.add(sim, &admit)?;
        let h = 2.0 * r as f64 * self.cell_m;
        let far = Self::active_cells(sim, h);
        let p = sim.particles();
        let mut remove: Vec<u32> = (0..p.len())
            .filter(|&k| !p.active[k])
            .filter(|&k| !around(cell_of(p.position[k], h), 1).any(|c| far.contains(&c)))
            .map(|k| p.tag[k])
            .collect();
        remove.sort_unstable();
        let ids: Vec<u32> = remove.iter().map(|&b| self.sim_id[b as usize]).collect();
        for &b in &remove {
            let k = sim.index_of(self.sim_id[b as usize]).expect("present");
            let x = sim.particles().position[k];
            self.position[b as usize] = x;
            self.sim_id[b as usize] = ABSENT;
            self.absent
                .entry(cell_of(x, self.cell_m))
                .or_default()
                .push(b);
        }
        sim.remove_particles(&ids)?;
        self.count(sim);
        Ok(())
    }

    /// Appends the window's whole state to a checkpoint (absent cells in sorted order, each list in its
    /// order).
    pub fn save(&self, w: &mut Writer) {
        let state: Vec<u64> = self.state.iter().map(|s| *s as u64).collect();
        w.u64s(&state);
        w.u32s(&self.sim_id);
        w.v3s(&self.position);
        w.f64s(&self.rest_since);
        let mut cells: Vec<(&Cell, &Vec<u32>)> = self.absent.iter().collect();
        cells.sort_unstable_by_key(|(c, _)| **c);
        w.usize(cells.len());
        for (c, list) in cells {
            c.iter().for_each(|&x| w.u64(x as u64));
            w.u32s(list);
        }
        w.f64(self.cell_m);
        for n in [self.counts.active, self.counts.present, self.counts.frozen] {
            w.usize(n);
        }
    }

    /// The window [`SoilWindow::save`] wrote, for the bed particles of `radii`.
    pub fn load(r: &mut Reader, radii: &[f64]) -> DemResult<Self> {
        let bad = |m: &str| DemError::Checkpoint(format!("soil window: {m}"));
        let n = radii.len();
        let state = (r.u64s()?.iter())
            .map(|&v| match v {
                0 => Ok(Soil::Held),
                1 => Ok(Soil::Active),
                2 => Ok(Soil::Frozen),
                _ => Err(bad("state code")),
            })
            .collect::<DemResult<Vec<_>>>()?;
        let sim_id = r.u32s()?;
        let position = r.v3s()?;
        let rest_since = r.f64s()?;
        if [state.len(), sim_id.len(), position.len(), rest_since.len()] != [n; 4] {
            return Err(bad("particle count differs from the bed's"));
        }
        let ncells = r.usize()?;
        let mut absent = HashMap::with_capacity(ncells);
        for _ in 0..ncells {
            let c = [r.u64()? as i64, r.u64()? as i64, r.u64()? as i64];
            let list = r.u32s()?;
            if list.iter().any(|&b| b as usize >= n) {
                return Err(bad("absent particle out of range"));
            }
            absent.insert(c, list);
        }
        let cell_m = r.f64()?;
        let counts = WindowCounts {
            active: r.usize()?,
            present: r.usize()?,
            frozen: r.usize()?,
        };
        Ok(SoilWindow {
            state,
            sim_id,
            position,
            radius: radii.to_vec(),
            rest_since,
            absent,
            cell_m,
            counts,
        })
    }

    /// Every bed particle's position now, in bed order.
    pub fn positions(&self, sim: &Simulation) -> Vec<[f64; 3]> {
        let mut x = self.position.clone();
        let p = sim.particles();
        for k in 0..p.len() {
            x[p.tag[k] as usize] = p.position[k];
        }
        x
    }

    /// A snapshot of the whole bed (present particles as the simulation has them, the others at rest where
    /// they lie), in bed order; `id` and `tag` are the bed index.
    pub fn snapshot(&self, sim: &Simulation) -> Snapshot {
        let mut s = sim.snapshot();
        let n = self.state.len();
        let mut velocity = vec![[0.0; 3]; n];
        let mut active = vec![false; n];
        for (k, &b) in s.tag.iter().enumerate() {
            velocity[b as usize] = s.velocity[k];
            active[b as usize] = s.active[k];
        }
        s.position = self.positions(sim);
        s.velocity = velocity;
        s.active = active;
        s.radius.clone_from(&self.radius);
        s.id = (0..n as u32).collect();
        s.tag = (0..n as u32).collect();
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dem::{AxisWall, SimConfig};

    /// A resting lattice block 0.1 m long (held) with a few particles dropped on one end.
    fn scene() -> (SimConfig, Vec<[f64; 3]>, Vec<f64>) {
        let hi = [0.03, 0.12, 0.06];
        let mut c = SimConfig::new(1e-5, [0.0; 3], hi);
        c.walls = AxisWall::open_box([0.0; 3], hi);
        let r = 0.002;
        let mut x = Vec::new();
        for j in 0..25 {
            for i in 0..7 {
                for k in 0..2 {
                    x.push([
                        0.003 + 0.004 * i as f64,
                        0.003 + 0.004 * j as f64,
                        r + 0.004 * k as f64,
                    ]);
                }
            }
        }
        let n = x.len();
        (c, x, vec![r; n])
    }

    fn dropped() -> Vec<[f64; 3]> {
        vec![
            [0.011, 0.011, 0.0125],
            [0.015, 0.013, 0.016],
            [0.013, 0.015, 0.021],
        ]
    }

    /// The held soil that no active particle can reach is left out, and that changes nothing: the
    /// dropped particles land on the block exactly as when every held particle is simulated.
    #[test]
    fn leaving_out_unreachable_held_soil_is_exact() {
        let (c, x, r) = scene();
        let drop = dropped();
        // Reference: the whole block present and held.
        let mut full = Simulation::new(c.clone()).unwrap();
        let held: Vec<ParticleInit> = (x.iter().zip(&r))
            .map(|(&p, &r)| ParticleInit {
                active: false,
                ..ParticleInit::at_rest(p, r, SOIL)
            })
            .collect();
        full.add_particles(&held).unwrap();
        // Windowed: only what the dropped particles reach.
        let mut all_x = x.clone();
        all_x.extend(&drop);
        let all_r = vec![0.002; all_x.len()];
        let mut sim = Simulation::new(c).unwrap();
        let mut w = SoilWindow::new(&mut sim, &all_x, &all_r, false, 0.006).unwrap();
        let dropped_ids: Vec<u32> = (x.len() as u32..all_x.len() as u32).collect();
        w.activate(&mut sim, &dropped_ids).unwrap();
        full.add_particles(
            &drop
                .iter()
                .map(|&p| ParticleInit::at_rest(p, 0.002, SOIL))
                .collect::<Vec<_>>(),
        )
        .unwrap();
        // 2.5 ms between checks: the reach is the contact range plus what 1 m/s crosses in that time.
        for _ in 0..40 {
            w.update_presence(&mut sim, 0.0045 + 0.0025).unwrap();
            sim.run(250).unwrap();
            full.run(250).unwrap();
        }
        assert!(w.counts().present < x.len() / 2, "{:?}", w.counts());
        let xs = w.positions(&sim);
        let fs = full.snapshot();
        let mut moved = 0.0f64;
        for (k, &b) in dropped_ids.iter().enumerate() {
            let (a, f) = (xs[b as usize], fs.position[x.len() + k]);
            moved = moved.max((a[2] - drop[k][2]).abs());
            for d in 0..3 {
                assert!(
                    (a[d] - f[d]).abs() < 1e-9,
                    "particle {k} axis {d}: {} vs {}",
                    a[d],
                    f[d]
                );
            }
        }
        assert!(
            moved > 0.003,
            "the dropped particles fell and landed ({moved} m)"
        );
        // Held soil never moved, present or not.
        assert!(xs[..x.len()].iter().zip(&x).all(|(a, b)| a == b));
    }

    /// Soil freezes only behind the line and only after it has been at rest for the rest time.
    #[test]
    fn freezing_waits_for_rest_behind_the_line() {
        let (c, x, r) = scene();
        let mut sim = Simulation::new(c).unwrap();
        let mut w = SoilWindow::new(&mut sim, &x, &r, true, 0.006).unwrap();
        let rule = FreezeRule {
            rest_time_s: 0.001,
            ..FreezeRule::default()
        };
        let line = 0.05;
        let n_behind = x.iter().filter(|p| p[1] < line).count();
        w.freeze(&mut sim, &rule, line).unwrap();
        assert_eq!(
            w.counts().frozen,
            0,
            "at rest, but not yet for the rest time"
        );
        sim.run(200).unwrap();
        w.freeze(&mut sim, &rule, line).unwrap();
        assert_eq!(w.counts().frozen, n_behind);
        assert_eq!(w.counts().active, x.len() - n_behind);
        let off = FreezeRule::off();
        let mut sim2 = Simulation::new(scene().0).unwrap();
        let mut w2 = SoilWindow::new(&mut sim2, &x, &r, true, 0.006).unwrap();
        sim2.run(200).unwrap();
        w2.freeze(&mut sim2, &off, line).unwrap();
        w2.freeze(&mut sim2, &off, line).unwrap();
        assert_eq!(w2.counts().frozen, 0);
    }

    #[test]
    fn rule_out_of_range_is_named() {
        let bad = FreezeRule {
            rest_speed_m_s: 0.0,
            ..FreezeRule::default()
        };
        assert_eq!(bad.invalid_field().map(|f| f.0), Some("rest_speed_m_s"));
        let bad = FreezeRule {
            margin_m: -1.0,
            ..FreezeRule::default()
        };
        assert_eq!(bad.invalid_field().map(|f| f.0), Some("margin_m"));
        assert_eq!(FreezeRule::default().invalid_field(), None);
    }
}
