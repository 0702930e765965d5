//! Three bottoms in series ploughing a settled bed (docs/design.md §4).
//!
//! Placement (model scale, bed frame: x across, y along travel, z up, floor z = 0, top z = depth):
//! the right bottom leads and throws its slice to +X; the centre and left bottoms follow, each one cut width
//! b to the left (−X) and `setback_m` behind, so each throws its slice into the furrow the one ahead opened.
//! By default the three cut strips are centred across the bed. Every bottom's cutting edge runs at the
//! working depth a below the bed top. The tools start with their front `start_gap_m` outside the bed and
//! stop when the leading front is `end_clearance_m` before the far wall. The inversion index is read where the
//! thrown soil has landed: at least one tool length and a fall behind where each bottom stops
//! (`scene::traced`).
//!
//! Active region (`active_margin_m` > 0): a particle outside every tool's lateral span ± margin, or more than
//! the margin ahead of the leading front, is held at rest (it still supports its neighbours). Once activated
//! it moves under physics until it has come to rest behind the last bottom, where it may freeze
//! (`scene::soil_window`, docs/design.md §4.3).

use super::bed::Bed;
use super::checkpoint::{Checkpointing, Keeper, Kind};
use super::soil_window::{FreezeRule, SoilWindow, WindowCounts};
use super::SceneError;
use crate::dem::checkpoint::{Reader, Writer};
use crate::dem::{AxisWall, RigidMotion, Simulation, Snapshot, STEEL};
use crate::mesh::TriMesh;
use serde::{Deserialize, Serialize};

/// Names of the three bottoms, in placement order.
pub const BOTTOMS: [&str; 3] = ["right", "centre", "left"];

/// Scene layout parameters (model scale, SI). Defaults are documented on each field.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Layout {
    /// Landside x of the left bottom's share point [m]; `None` centres the three strips on the bed.
    pub left_landside_x_m: Option<f64>,
    /// Distance along travel between consecutive bottoms [m] (default 0.16 m at 1/4 scale: just more than
    /// the 0.15 m length of one bottom, so consecutive bottoms do not overlap along travel).
    pub setback_m: f64,
    /// Gap between the leading front and the bed start at t = 0 [m] (default 0.02).
    pub start_gap_m: f64,
    /// The leading front stops this far before the far wall [m] (default 0.1).
    pub end_clearance_m: f64,
    /// Active-region margin [m]; 0 moves every particle.
    pub active_margin_m: f64,
    /// Force samples are means over this many steps (default 50).
    pub sample_steps: u64,
    /// When soil behind the last bottom freezes (default: [`FreezeRule::default`]).
    #[serde(default)]
    pub freeze: FreezeRule,
}

impl Default for Layout {
    fn default() -> Self {
        Layout {
            left_landside_x_m: None,
            setback_m: 0.16,
            start_gap_m: 0.02,
            end_clearance_m: 0.1,
            active_margin_m: 0.0,
            sample_steps: 50,
            freeze: FreezeRule::default(),
        }
    }
}

/// One ploughing run's inputs.
#[derive(Clone, Debug)]
pub struct PloughSpec {
    /// Mouldboard mesh in its design frame (share point O at x = 0, cutting edge at z = 0), model scale.
    pub tool: TriMesh,
    /// Working depth a [m] (model scale).
    pub working_depth_m: f64,
    /// Cut width b [m] (model scale).
    pub cut_width_m: f64,
    /// Travel speed [m/s].
    pub speed_m_s: f64,
    pub layout: Layout,
}

/// Probe record of one bottom.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct BottomTrace {
    pub name: String,
    /// Landside x of its share point [m] (its cut strip is [x, x + b)).
    pub landside_x_m: f64,
    /// Travel of its front into the bed (front y) at each sample [m].
    pub travel_m: Vec<f64>,
    /// Mean force of soil on the bottom over each sample [N].
    pub force_n: Vec<[f64; 3]>,
    /// Front y where it stopped [m].
    pub final_travel_m: f64,
    /// Per-triangle Archard sum Σ Fn |Δs_t| over the whole run [N m].
    pub tri_archard: Vec<f64>,
    /// Per-triangle mean force of soil on the tool over its steady window [N].
    pub tri_force_window: Vec<[f64; 3]>,
    /// Its mesh in the bed frame at the end of the run.
    #[serde(skip)]
    pub final_mesh: TriMesh,
}

/// A ploughing run's outputs.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct PloughRun {
    pub bottoms: Vec<BottomTrace>,
    /// Particle positions after ploughing, in bed order (the same order as `Bed::positions`).
    pub final_positions: Vec<[f64; 3]>,
    pub steps: u64,
    pub dt_s: f64,
    /// What the run cost: moving and present particle-steps, peaks, wall time.
    pub cost: RunCost,
    /// Length of one bottom along travel [m].
    pub tool_length_m: f64,
    /// Largest particle speed seen at the force samples [m/s] (a sanity check: soil leaves a mouldboard at
    /// about the travel speed).
    pub max_particle_speed_m_s: f64,
}

fn bbox(m: &TriMesh) -> ([f64; 3], [f64; 3]) {
    m.bounding_box().unwrap_or(([0.0; 3], [0.0; 3]))
}

/// Steady window of one bottom (travel bounds of its front): used both for forces and for the per-triangle
/// load of the stress model.
pub fn steady_window(
    final_travel_m: f64,
    tool_length_m: f64,
) -> crate::metrics::steady::SteadyWindow {
    crate::metrics::steady::SteadyWindow::new(0.0, final_travel_m, tool_length_m)
}

/// What a ploughing run cost (issue: cost per metre of furrow). Particle-steps are deterministic; the wall
/// time is the machine's.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct RunCost {
    /// Σ over steps of the particles integrated.
    pub moving_particle_steps: u64,
    /// Σ over steps of the particles in the simulation (moving plus the held and frozen boundary layer).
    pub present_particle_steps: u64,
    /// Most particles integrated at once.
    pub peak_moving_particles: u64,
    /// Most particles in the simulation at once.
    pub peak_present_particles: u64,
    /// Particles frozen by the end of the run.
    pub frozen_particles: u64,
    /// Travel of each bottom [m].
    pub travel_m: f64,
    /// Wall time of the ploughing (bed preparation excluded) [s].
    pub wall_s: f64,
}

impl RunCost {
    fn observe(&mut self, c: WindowCounts) {
        self.peak_moving_particles = self.peak_moving_particles.max(c.active as u64);
        self.peak_present_particles = self.peak_present_particles.max(c.present as u64);
        self.frozen_particles = c.frozen as u64;
    }
}

/// Largest speed of a particle now [m/s].
fn max_speed_now(sim: &Simulation) -> f64 {
    let v2 = (sim.particles().velocity.iter())
        .map(|v| v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
        .fold(0.0, f64::max);
    v2.sqrt()
}

/// Receives a snapshot of the scene every `every_steps` steps (ParaView frames); costs nothing when absent.
pub struct FrameSink<'a> {
    pub every_steps: u64,
    pub sink: &'a mut dyn FnMut(&Snapshot),
}

/// Plough `bed` with three bottoms; `progress` gets the fraction done.
pub fn run(
    bed: &Bed,
    spec: &PloughSpec,
    progress: &mut dyn FnMut(f64),
) -> Result<PloughRun, SceneError> {
    run_observed(bed, spec, progress, None)
}

/// As [`run`], handing snapshots to `frames`.
pub fn run_observed(
    bed: &Bed,
    spec: &PloughSpec,
    progress: &mut dyn FnMut(f64),
    frames: Option<FrameSink>,
) -> Result<PloughRun, SceneError> {
    run_checkpointed(bed, spec, progress, frames, None)
}

/// Per-triangle force sums and accumulated steps at a steady window's start or end.
type WindowSnap = Option<(Vec<[f64; 3]>, u64)>;

/// Everything the ploughing loop changes: what a checkpoint holds.
struct LoopState {
    sim: Simulation,
    window: SoilWindow,
    /// Activation candidates taken so far.
    next_pending: usize,
    /// Per bottom: travel and mean force of each sample so far.
    travel_m: Vec<Vec<f64>>,
    force_n: Vec<Vec<[f64; 3]>>,
    win_start: Vec<WindowSnap>,
    win_end: Vec<WindowSnap>,
    cost: RunCost,
    step: u64,
    max_speed: f64,
    /// Fastest particle in the current state (read once per sample; the checks reuse it).
    v_now: f64,
    next_check: u64,
}

impl LoopState {
    /// The scene's part of a checkpoint (the engine's is `sim.checkpoint()`), after `fingerprint`.
    fn encode(&self, fingerprint: &[u64]) -> Vec<u8> {
        let mut w = Writer::default();
        w.u64s(fingerprint);
        self.window.save(&mut w);
        w.usize(self.next_pending);
        for k in 0..3 {
            w.f64s(&self.travel_m[k]);
            w.v3s(&self.force_n[k]);
        }
        for snap in self.win_start.iter().chain(&self.win_end) {
            w.bool(snap.is_some());
            if let Some((f, n)) = snap {
                w.v3s(f);
                w.u64(*n);
            }
        }
        let c = &self.cost;
        for v in [
            c.moving_particle_steps,
            c.present_particle_steps,
            c.peak_moving_particles,
            c.peak_present_particles,
            c.frozen_particles,
        ] {
            w.u64(v);
        }
        w.f64(c.travel_m);
        w.f64(c.wall_s);
        w.u64(self.step);
        w.f64(self.max_speed);
        w.f64(self.v_now);
        w.u64(self.next_check);
        w.buf
    }

    /// The state [`LoopState::encode`] wrote, if it was written with the same `fingerprint`.
    fn decode(
        scene: &[u8],
        engine: &[u8],
        fingerprint: &[u64],
        radii: &[f64],
    ) -> Result<LoopState, String> {
        let mut r = Reader::new(scene);
        let inner = |r: &mut Reader| -> crate::dem::DemResult<Result<LoopState, String>> {
            if r.u64s()? != fingerprint {
                return Ok(Err(
                    "made for another scene (steps, sampling or bed size differ)".into(),
                ));
            }
            let window = SoilWindow::load(r, radii)?;
            let next_pending = r.usize()?;
            let (mut travel_m, mut force_n) = (Vec::new(), Vec::new());
            for _ in 0..3 {
                travel_m.push(r.f64s()?);
                force_n.push(r.v3s()?);
            }
            let mut snaps = Vec::new();
            for _ in 0..6 {
                snaps.push(if r.bool()? {
                    Some((r.v3s()?, r.u64()?))
                } else {
                    None
                });
            }
            let win_end = snaps.split_off(3);
            let cost = RunCost {
                moving_particle_steps: r.u64()?,
                present_particle_steps: r.u64()?,
                peak_moving_particles: r.u64()?,
                peak_present_particles: r.u64()?,
                frozen_particles: r.u64()?,
                travel_m: r.f64()?,
                wall_s: r.f64()?,
            };
            let state = LoopState {
                sim: Simulation::restore(engine)?,
                window,
                next_pending,
                travel_m,
                force_n,
                win_start: snaps,
                win_end,
                cost,
                step: r.u64()?,
                max_speed: r.f64()?,
                v_now: r.f64()?,
                next_check: r.u64()?,
            };
            if !r.finished() {
                return Ok(Err("trailing bytes after the scene state".into()));
            }
            Ok(Ok(state))
        };
        inner(&mut r).map_err(|e| e.to_string())?
    }
}

/// As [`run_observed`], restoring the run from `checkpoint`'s file when it holds a checkpoint of this run
/// and writing one there at force-sample boundaries (docs/design.md §4.4). A restored run ends bit-identical
/// to one never stopped; only `cost.wall_s` (the sum of the pieces' wall times) depends on the stops.
pub fn run_checkpointed(
    bed: &Bed,
    spec: &PloughSpec,
    progress: &mut dyn FnMut(f64),
    mut frames: Option<FrameSink>,
    checkpoint: Option<&mut Checkpointing>,
) -> Result<PloughRun, SceneError> {
    let b = spec.cut_width_m;
    let lay = &spec.layout;
    let bs = &bed.spec;
    if !(spec.speed_m_s > 0.0 && spec.speed_m_s.is_finite()) {
        return Err(SceneError::Invalid(format!(
            "speed {} m/s must be positive",
            spec.speed_m_s
        )));
    }
    if spec.working_depth_m >= bs.depth_m {
        return Err(SceneError::Invalid(format!(
            "working depth {:.4} m must be less than the bed depth {:.4} m",
            spec.working_depth_m, bs.depth_m
        )));
    }
    let (lo, hi) = bbox(&spec.tool);
    let tool_length = hi[1] - lo[1];
    let left_x = lay.left_landside_x_m.unwrap_or(0.5 * bs.width_m - 1.5 * b);
    let z_edge = bs.depth_m - spec.working_depth_m;
    // Bottom k (0 right, 1 centre, 2 left): landside x, front y at t = 0.
    let place: Vec<(f64, f64)> = (0..3)
        .map(|k| {
            let x = left_x + (2 - k) as f64 * b;
            let y_front = -lay.start_gap_m - k as f64 * lay.setback_m;
            (x, y_front)
        })
        .collect();
    // A bottom must stay clear of the side walls by a few particle diameters, or it crushes the particles
    // between its wing and the wall.
    let clear = 6.0 * bs.radius_m * (1.0 + bs.radius_spread);
    for (k, &(x, _)) in place.iter().enumerate() {
        if x + lo[0] < clear || x + hi[0] > bs.width_m - clear {
            return Err(SceneError::Invalid(format!(
                "the {} bottom spans x = {:.3} … {:.3} m: it must stay {:.3} m (3 particle diameters) clear of \
                 the walls of the {:.3} m wide bed; widen the bed or move the bottoms (left_landside_x_m)",
                BOTTOMS[k],
                x + lo[0],
                x + hi[0],
                clear,
                bs.width_m
            )));
        }
    }
    // Likewise below the share: with less than two particle diameters between the lowest point of the tool and
    // the rigid floor, the share presses soil onto the floor and jams it (R = 7 mm under a 1/4-scale share on a
    // 0.06 m bed, 1.6 diameters: the overlap guard stopped 2 of 3 seeds; 2.25 diameters ran clean).
    let floor_gap = z_edge + lo[2];
    let need = 4.0 * bs.radius_m;
    if floor_gap < need {
        return Err(SceneError::Invalid(format!(
            "the bottoms' lowest point runs {floor_gap:.4} m above the bed floor (bed depth {:.3} m − working \
             depth {:.4} m): it must stay {need:.4} m (2 mean particle diameters) clear of the floor, or the share \
             crushes the soil onto it; deepen the bed (at least {:.3} m) or use smaller particles",
            bs.depth_m,
            spec.working_depth_m,
            spec.working_depth_m - lo[2] + need
        )));
    }
    let travel_total = bs.length_m - lay.end_clearance_m + lay.start_gap_m;
    let dt = bs.dt();
    let steps_move = (travel_total / spec.speed_m_s / dt).ceil() as u64;
    // Ploughing box: no wall at the start face (the tools enter there), headroom for thrown soil.
    let mut cfg = bs.sim_config(0.35)?;
    cfg.walls.retain(|w| !(w.axis == 1 && w.position == 0.0));
    cfg.domain_lo[1] = -lay.start_gap_m - 2.0 * lay.setback_m - tool_length - 0.1;
    cfg.walls.push(AxisWall::new(2, 0.0, true));
    cfg.walls.dedup();
    let margin = lay.active_margin_m;
    let tools_x = (left_x + lo[0] - margin, left_x + 2.0 * b + hi[0] + margin);
    // Checks (activation, freezing, presence) come every time the tools travel one particle radius; the
    // presence cells hold the contact range plus a diameter (what soil at 4× the travel speed crosses in
    // between).
    let r_max = bed.radii.iter().copied().fold(0.0, f64::max);
    let contact_range = 2.0 * r_max + cfg.skin;
    // Candidates for activation: inside the lateral span, ordered by y (bed indices).
    let mut pending: Vec<(f64, u32)> = if margin > 0.0 {
        bed.positions
            .iter()
            .enumerate()
            .filter(|(_, x)| x[0] >= tools_x.0 && x[0] <= tools_x.1)
            .map(|(i, x)| (x[1], i as u32))
            .collect()
    } else {
        Vec::new()
    };
    pending.sort_by(|a, c| a.0.total_cmp(&c.0).then(a.1.cmp(&c.1)));
    let ntri = spec.tool.triangles.len();
    let mut traces: Vec<BottomTrace> = (0..3)
        .map(|k| BottomTrace {
            name: BOTTOMS[k].into(),
            landside_x_m: place[k].0,
            final_travel_m: place[k].1 + travel_total,
            ..BottomTrace::default()
        })
        .collect();
    // Steady windows in each bottom's own travel; snapshot the per-triangle force sums at their ends.
    let windows: Vec<(f64, f64)> = traces
        .iter()
        .map(|t| {
            steady_window(t.final_travel_m, tool_length)
                .bounds()
                .unwrap_or((f64::INFINITY, f64::INFINITY))
        })
        .collect();
    // At least ~100 force samples in the shortest (the left bottom's) steady window.
    let (lw0, lw1) = windows[2];
    let window_steps = if lw1.is_finite() {
        (lw1 - lw0) / spec.speed_m_s / dt
    } else {
        0.0
    };
    let sample = lay.sample_steps.min((window_steps / 100.0) as u64).max(5);
    let check_every = ((r_max / spec.speed_m_s / dt).ceil() as u64).max(sample);
    let total = steps_move;
    // What a checkpoint must have been made with besides the caller's key.
    let fingerprint = [
        steps_move,
        sample,
        check_every,
        bed.positions.len() as u64,
        dt.to_bits(),
        pending.len() as u64,
    ];
    let mut keeper = checkpoint.map(|c| Keeper::new(c, Kind::Plough));
    let restored = keeper.as_mut().and_then(|k| {
        let st =
            k.restore(|scene, engine| LoopState::decode(scene, engine, &fingerprint, &bed.radii))?;
        let c = st.window.counts();
        k.resumed(&format!(
            "step {} of {steps_move} ({:.1} %; {} present, {} moving, {} frozen particles)",
            st.step,
            100.0 * st.step as f64 / steps_move.max(1) as f64,
            c.present,
            c.active,
            c.frozen
        ));
        Some(st)
    });
    let mut st = match restored {
        Some(st) => st,
        None => {
            let mut sim = Simulation::new(cfg)?;
            let window = SoilWindow::new(
                &mut sim,
                &bed.positions,
                &bed.radii,
                margin <= 0.0,
                contact_range + 2.0 * r_max,
            )?;
            for &(x, y_front) in &place {
                let mesh = spec.tool.translated([x, y_front - hi[1], z_edge]);
                sim.add_tool(
                    mesh,
                    STEEL,
                    RigidMotion {
                        velocity: [0.0, spec.speed_m_s, 0.0],
                        ..RigidMotion::default()
                    },
                )?;
            }
            let v_now = max_speed_now(&sim);
            LoopState {
                sim,
                window,
                next_pending: 0,
                travel_m: vec![Vec::new(); 3],
                force_n: vec![Vec::new(); 3],
                win_start: vec![None; 3],
                win_end: vec![None; 3],
                cost: RunCost::default(),
                step: 0,
                max_speed: 0.0,
                v_now,
                next_check: 0,
            }
        }
    };
    let clock = std::time::Instant::now();
    let wall_before = st.cost.wall_s;
    while st.step < steps_move {
        let step0 = st.step;
        let (sim, window) = (&mut st.sim, &mut st.window);
        if step0 >= st.next_check {
            st.next_check += check_every;
            let t = sim.time();
            if margin > 0.0 {
                // Activate everything that the leading front will reach before the next check.
                let front = place[0].1 + t * spec.speed_m_s;
                let reach = front + margin + check_every as f64 * dt * spec.speed_m_s;
                let from = st.next_pending;
                while st.next_pending < pending.len() && pending[st.next_pending].0 <= reach {
                    st.next_pending += 1;
                }
                let mut batch: Vec<u32> =
                    pending[from..st.next_pending].iter().map(|p| p.1).collect();
                batch.sort_unstable();
                window.activate(sim, &batch)?;
            }
            // Soil more than the margin behind the last bottom's rearmost point may freeze.
            let rear = place[2].1 + t * spec.speed_m_s - tool_length;
            window.freeze(sim, &lay.freeze, rear - lay.freeze.margin_m)?;
            let v_bound = (4.0 * spec.speed_m_s).max(2.0 * st.v_now);
            let reach = contact_range + v_bound * check_every as f64 * dt;
            window.update_presence(sim, reach)?;
            st.cost.observe(window.counts());
        }
        let mut n = sample.min(steps_move - step0).min(st.next_check - step0);
        if let Some(f) = frames.as_mut() {
            let every = f.every_steps.max(1);
            if step0 % every == 0 {
                (f.sink)(&window.snapshot(sim));
            }
            // Keep frame steps on sample boundaries.
            n = n.min(every - step0 % every);
        }
        let mut fsum = [[0.0f64; 3]; 3];
        sim.run_observed(n, |tools| {
            for (acc, t) in fsum.iter_mut().zip(tools) {
                for (a, f) in acc.iter_mut().zip(t.force) {
                    *a += f;
                }
            }
        })?;
        st.step += n;
        st.cost.moving_particle_steps += n * window.counts().active as u64;
        st.cost.present_particle_steps += n * window.counts().present as u64;
        st.v_now = max_speed_now(sim);
        st.max_speed = st.max_speed.max(st.v_now);
        let t_mid = sim.time() - 0.5 * n as f64 * dt;
        for k in 0..3 {
            let travel = place[k].1 + t_mid * spec.speed_m_s;
            st.travel_m[k].push(travel);
            st.force_n[k].push(fsum[k].map(|f| f / n as f64));
            let now = place[k].1 + sim.time() * spec.speed_m_s;
            let tool = &sim.tools()[k];
            let snap = || (tool.tri_force_sum.clone(), tool.accumulated_steps);
            if st.win_start[k].is_none() && now >= windows[k].0 {
                st.win_start[k] = Some(snap());
            }
            if st.win_end[k].is_none() && now >= windows[k].1 {
                st.win_end[k] = Some(snap());
            }
        }
        progress(st.step as f64 / total as f64);
        if let Some(k) = keeper.as_mut() {
            k.boundary(|| {
                st.cost.wall_s = wall_before + clock.elapsed().as_secs_f64();
                (st.encode(&fingerprint), st.sim.checkpoint())
            })?;
        }
    }
    let LoopState {
        sim,
        window,
        travel_m,
        force_n,
        mut win_start,
        mut win_end,
        mut cost,
        max_speed,
        ..
    } = st;
    for k in 0..3 {
        let tool = &sim.tools()[k];
        let end = win_end[k]
            .take()
            .unwrap_or_else(|| (tool.tri_force_sum.clone(), tool.accumulated_steps));
        let start = win_start[k].take().unwrap_or((vec![[0.0; 3]; ntri], 0));
        let steps = (end.1 - start.1).max(1) as f64;
        traces[k].tri_force_window = (0..ntri)
            .map(|t| [0, 1, 2].map(|c| (end.0[t][c] - start.0[t][c]) / steps))
            .collect();
    }
    for (((trace, tool), travel), force) in traces
        .iter_mut()
        .zip(sim.tools())
        .zip(travel_m)
        .zip(force_n)
    {
        trace.travel_m = travel;
        trace.force_n = force;
        trace.tri_archard = tool.tri_archard.clone();
        trace.final_mesh = tool.current_mesh();
    }
    cost.observe(window.counts());
    cost.wall_s = wall_before + clock.elapsed().as_secs_f64();
    cost.travel_m = travel_total;
    Ok(PloughRun {
        bottoms: traces,
        final_positions: window.positions(&sim),
        steps: sim.step_count(),
        dt_s: dt,
        cost,
        tool_length_m: tool_length,
        max_particle_speed_m_s: max_speed,
    })
}
