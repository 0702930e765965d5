//! The cylinder-lift scene (paper §"Model validation"): an open cylinder of inner diameter D and height H
//! stands on a steel floor; it is filled to the top with soil particles ([`FillProcedure`]: a lattice
//! dropped at once, or poured in layers as a laboratory fills it; either way settled under gravity, trimmed
//! to H, settled again), then lifted at constant speed v.
//! The run goes on until the cylinder's lower rim has cleared the fill height and the particles' RMS speed
//! is below `rest_speed_m_s` (or `max_rest_time_s` has passed), and the heap angle is fitted
//! ([`super::heap`]).
//!
//! The cylinder is steel with the soil–tool interaction of the soil file (the paper's Γ_sp = 0: no adhesion
//! to the wall); the floor is a steel plane with the same interaction. A far box (half-width 3 D) only
//! catches stray particles. The lift starts from the settled positions at rest in a fresh simulation, so
//! tangential contact springs start from zero (as when a cached soil bed is reused in the ploughing scene).

use super::heap::{heap_angle, HeapAngle, HeapFit};
use super::{check_range, cylinder::cylinder_mesh, ReposeError};
use crate::config::soil::SoilFile;
use crate::dem::{
    rayleigh_time, AxisWall, ParticleInit, RigidMotion, SimConfig, Simulation, SOIL, STEEL,
};
use crate::scene::materials::material_table;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// How the cylinder is filled before the lift (both overfill it, settle, trim to H and settle again).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FillProcedure {
    /// A simple-cubic lattice (spacing 2.2 r_max, seeded jitter and radii) over the whole overfill height,
    /// released at once: the column falls and settles as one block.
    #[default]
    Lattice,
    /// Rained in from above, one lattice layer at a time, as a laboratory pours soil into the cylinder
    /// until it overflows: each layer enters [`POUR_DROP_SPACINGS`] lattice spacings above the pile,
    /// moving down at [`POUR_SPEED_M_S`] (the speed of a free fall from about 5 cm), with seeded jitter and
    /// radii; the next follows once it has cleared the entry plane.
    Poured,
}

impl FillProcedure {
    /// The name used in files (`lattice`, `poured`).
    pub fn name(self) -> &'static str {
        match self {
            FillProcedure::Lattice => "lattice",
            FillProcedure::Poured => "poured",
        }
    }
}

/// Entry speed of a poured layer [m/s] (downward).
pub const POUR_SPEED_M_S: f64 = 1.0;
/// Height of a poured layer's entry plane above the pile top, in lattice spacings.
pub const POUR_DROP_SPACINGS: f64 = 2.0;

/// Everything that defines one lift test.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LiftSpec {
    /// Soil and tool materials (the soil–soil cohesion Γ is the swept parameter).
    pub soil: SoilFile,
    /// Mean particle radius [m] (may be coarser than the soil file's radius).
    pub radius_m: f64,
    /// Half-width of the uniform radius distribution, relative.
    pub radius_spread: f64,
    /// Cylinder inner diameter D [m].
    pub cylinder_diameter_m: f64,
    /// Cylinder height H [m] = fill height.
    pub cylinder_height_m: f64,
    /// Lift speed [m/s].
    pub lift_speed_m_s: f64,
    /// Time step as a fraction of the Rayleigh time of the smallest particle (capped at the engine limit).
    pub dt_factor: f64,
    /// RMS particle speed below which a pile is at rest [m/s].
    pub rest_speed_m_s: f64,
    /// Longest time allowed for each settling stage and for the heap to come to rest [s].
    pub max_rest_time_s: f64,
    /// Random seed of lattice jitter and radii.
    pub seed: u64,
    /// How the cylinder is filled (absent in older records: the lattice).
    #[serde(default)]
    pub fill: FillProcedure,
}

/// A filled, settled cylinder (positions and radii at rest); reusable for every lift speed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Filled {
    pub positions: Vec<[f64; 3]>,
    pub radii: Vec<f64>,
    /// Time step used [s].
    pub dt: f64,
    /// Steps the filling took.
    pub steps: u64,
}

impl Filled {
    /// Solid fraction of the trimmed fill: particle volume over the cylinder volume π D² H / 4 (every kept
    /// sphere lies below H; the wall's polygon circumscribes the circle of diameter D).
    pub fn packing_fraction(&self, spec: &LiftSpec) -> f64 {
        let solid: f64 = self
            .radii
            .iter()
            .map(|r| 4.0 / 3.0 * std::f64::consts::PI * r.powi(3))
            .sum();
        solid
            / (std::f64::consts::PI
                * (0.5 * spec.cylinder_diameter_m).powi(2)
                * spec.cylinder_height_m)
    }
}

/// Outcome of one lift test.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LiftResult {
    /// The fitted heap angle.
    pub heap: HeapAngle,
    /// Final particle centres and radii.
    pub positions: Vec<[f64; 3]>,
    pub radii: Vec<f64>,
    /// Steps of the lift stage.
    pub steps: u64,
    /// Simulated time of the lift stage [s].
    pub sim_time_s: f64,
    /// Whether the RMS speed fell below the rest speed (false: stopped at `max_rest_time_s`).
    pub at_rest: bool,
    /// RMS particle speed at the end [m/s].
    pub rms_speed_m_s: f64,
}

impl LiftSpec {
    /// Range checks (the config file checks the same with file and field names).
    pub fn validate(&self) -> Result<(), ReposeError> {
        check_range("radius_m", self.radius_m, 2e-4, 0.05)?;
        check_range("radius_spread", self.radius_spread, 0.0, 0.5)?;
        check_range(
            "cylinder_diameter_m",
            self.cylinder_diameter_m,
            12.0 * self.radius_m,
            2.0,
        )?;
        check_range(
            "cylinder_height_m",
            self.cylinder_height_m,
            6.0 * self.radius_m,
            4.0 * self.cylinder_diameter_m,
        )?;
        check_range("lift_speed_m_s", self.lift_speed_m_s, 0.01, 3.0)?;
        check_range("dt_factor", self.dt_factor, 1e-3, 0.5)?;
        check_range("rest_speed_m_s", self.rest_speed_m_s, 1e-5, 1.0)?;
        check_range("max_rest_time_s", self.max_rest_time_s, 0.01, 60.0)?;
        Ok(())
    }

    fn rmax(&self) -> f64 {
        self.radius_m * (1.0 + self.radius_spread)
    }

    /// Half-width of the catch box [m].
    pub fn box_half_width(&self) -> f64 {
        3.0 * self.cylinder_diameter_m
    }

    /// The cylinder mesh (axis at the origin, base on the floor) of height `h`: panels about one mean
    /// radius wide, rows about four panels tall.
    fn cylinder(&self, h: f64) -> Result<crate::mesh::TriMesh, ReposeError> {
        let d = self.cylinder_diameter_m;
        let segments = ((std::f64::consts::PI * d / self.radius_m).ceil() as usize).clamp(16, 512);
        let w = std::f64::consts::PI * d / segments as f64;
        let rings = ((h / (4.0 * w)).ceil() as usize).max(1);
        cylinder_mesh([0.0, 0.0], 0.5 * d, 0.0, h, segments, rings)
    }

    /// Engine settings: floor and catch box, domain up to `z_top`, time step capped at the stable limit.
    fn sim_config(&self, z_top: f64) -> Result<SimConfig, ReposeError> {
        let (materials, rolling) = material_table(&self.soil)?;
        let l = self.box_half_width();
        let p = &self.soil.particles;
        let g = p.youngs_modulus_pa / (2.0 * (1.0 + p.poisson_ratio));
        let rmin = self.radius_m * (1.0 - self.radius_spread);
        let dt = self.dt_factor * rayleigh_time(rmin, p.density_kg_m3, g, p.poisson_ratio);
        let mut cfg = SimConfig::new(
            dt,
            [-l - 0.01, -l - 0.01, -0.01],
            [l + 0.01, l + 0.01, z_top],
        );
        cfg.materials = materials;
        cfg.rolling = rolling;
        cfg.skin = 0.4 * self.radius_m;
        cfg.walls = AxisWall::open_box([-l, -l, 0.0], [l, l, 0.0]);
        cfg.wall_material = STEEL;
        let probe = Simulation::new(cfg.clone())?;
        let (limit, _) = probe.stable_dt(rmin, SOIL)?;
        cfg.dt = cfg.dt.min(0.999 * limit);
        Ok(cfg)
    }

    /// Lattice spacing 2.2 r_max [m].
    fn spacing(&self) -> f64 {
        2.2 * self.rmax()
    }

    /// One lattice layer's horizontal points inside the cylinder (1.2 r_max clear of the wall), and the
    /// number of layers for a solid volume 0.68 × the cylinder volume (above random close packing 0.64, so
    /// the trimmed fill reaches H).
    fn layer_plan(&self) -> (Vec<(f64, f64)>, usize) {
        let a = self.spacing();
        let r_in = 0.5 * self.cylinder_diameter_m - 1.2 * self.rmax();
        let n = (r_in / a).floor() as i64;
        let mut xy = Vec::new();
        for i in -n..=n {
            for j in -n..=n {
                let (x, y) = (i as f64 * a, j as f64 * a);
                if x.hypot(y) <= r_in {
                    xy.push((x, y));
                }
            }
        }
        let nz = (0.68 * self.cylinder_volume() / self.mean_volume() / xy.len() as f64)
            .ceil()
            .max(1.0) as usize;
        (xy, nz)
    }

    /// Mean particle volume: r uniform in R(1 ± s) has mean r³ = R³ (1 + s²).
    fn mean_volume(&self) -> f64 {
        4.0 / 3.0
            * std::f64::consts::PI
            * self.radius_m.powi(3)
            * (1.0 + self.radius_spread.powi(2))
    }

    fn cylinder_volume(&self) -> f64 {
        std::f64::consts::PI * (0.5 * self.cylinder_diameter_m).powi(2) * self.cylinder_height_m
    }

    /// One layer at height `z` with velocity `v`: seeded radii and jitter of ±0.1 R per coordinate.
    fn layer(
        &self,
        xy: &[(f64, f64)],
        z: f64,
        v: [f64; 3],
        rng: &mut ChaCha8Rng,
    ) -> Vec<ParticleInit> {
        let jitter = 0.1 * self.radius_m;
        xy.iter()
            .map(|&(x, y)| {
                let r = self.radius_m * (1.0 + self.radius_spread * rng.random_range(-1.0..=1.0));
                let mut p = [x, y, z];
                for c in p.iter_mut() {
                    *c += rng.random_range(-jitter..=jitter);
                }
                ParticleInit {
                    velocity: v,
                    ..ParticleInit::at_rest(p, r, SOIL)
                }
            })
            .collect()
    }

    /// The whole lattice of [`FillProcedure::Lattice`]. Returns the particles and the lattice top [m].
    fn lattice(&self) -> (Vec<ParticleInit>, f64) {
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        let (rmax, a) = (self.rmax(), self.spacing());
        let (xy, nz) = self.layer_plan();
        let mut out = Vec::with_capacity(nz * xy.len());
        for k in 0..nz {
            out.extend(self.layer(&xy, 1.2 * rmax + k as f64 * a, [0.0; 3], &mut rng));
        }
        (out, 1.2 * rmax + nz as f64 * a + rmax)
    }
}

/// RMS speed of the particles [m/s] (fixed-order sum).
fn rms_speed(sim: &Simulation) -> f64 {
    let v = &sim.particles().velocity;
    (v.iter()
        .map(|v| v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
        .sum::<f64>()
        / v.len().max(1) as f64)
        .sqrt()
}

/// Run in chunks of 200 steps until `t_min` has passed and the RMS speed is below `v_rest`, or until
/// `t_max`; returns (at rest, final RMS speed). `progress` gets the elapsed fraction of `t_max`.
fn run_to_rest(
    sim: &mut Simulation,
    v_rest: f64,
    t_min: f64,
    t_max: f64,
    progress: &mut dyn FnMut(f64),
) -> Result<(bool, f64), ReposeError> {
    let t0 = sim.time();
    loop {
        sim.run(200)?;
        let t = sim.time() - t0;
        let v = rms_speed(sim);
        progress((t / t_max).min(1.0));
        if t >= t_min && v < v_rest {
            return Ok((true, v));
        }
        if t >= t_max {
            return Ok((false, v));
        }
    }
}

/// Fill and settle the cylinder (module doc). `progress` gets 0…1.
pub fn fill(spec: &LiftSpec, progress: &mut dyn FnMut(f64)) -> Result<Filled, ReposeError> {
    spec.validate()?;
    let sim = match spec.fill {
        FillProcedure::Lattice => drop_lattice(spec, progress)?,
        FillProcedure::Poured => pour(spec, progress)?,
    };
    let snap = sim.snapshot();
    let keep: Vec<ParticleInit> = snap
        .position
        .iter()
        .zip(&snap.radius)
        .filter(|(x, r)| x[2] + **r <= spec.cylinder_height_m)
        .map(|(x, r)| ParticleInit::at_rest(*x, *r, SOIL))
        .collect();
    let h = spec.cylinder_height_m;
    let mut sim2 = Simulation::new(spec.sim_config(h + 0.05)?)?;
    sim2.add_tool(
        spec.cylinder(h + 2.0 * spec.rmax())?,
        STEEL,
        RigidMotion::default(),
    )?;
    sim2.add_particles(&keep)?;
    run_to_rest(&mut sim2, spec.rest_speed_m_s, 0.02, 0.3, &mut |f| {
        progress(0.7 + 0.3 * f)
    })?;
    let snap = sim2.snapshot();
    Ok(Filled {
        positions: snap.position,
        radii: snap.radius,
        dt: sim2.config().dt,
        steps: sim.step_count() + sim2.step_count(),
    })
}

/// [`FillProcedure::Lattice`]: the whole lattice released at once inside a wall taller than it, run to rest.
fn drop_lattice(spec: &LiftSpec, progress: &mut dyn FnMut(f64)) -> Result<Simulation, ReposeError> {
    let (lattice, top) = spec.lattice();
    let tall = top.max(spec.cylinder_height_m) + 2.0 * spec.rmax();
    let mut sim = Simulation::new(spec.sim_config(tall + 0.05)?)?;
    sim.add_tool(spec.cylinder(tall)?, STEEL, RigidMotion::default())?;
    sim.add_particles(&lattice)?;
    // Free fall of the lattice top takes √(2 top / g); allow the pile ample time to come to rest.
    let t_fall = (2.0 * top / 9.81).sqrt();
    let t_max = (3.0 * t_fall + 0.2).max(spec.max_rest_time_s);
    run_to_rest(&mut sim, spec.rest_speed_m_s, t_fall, t_max, &mut |f| {
        progress(0.7 * f)
    })?;
    Ok(sim)
}

/// [`FillProcedure::Poured`]: lattice layers rained in one after another until the cylinder is overfilled
/// (module doc). A layer enters [`POUR_DROP_SPACINGS`] spacings above the pile top (particles slower than
/// half the entry speed; the floor at first) and clear of every particle (in flight or bounced up); the
/// next follows when it has fallen 1.1 spacings (v t + g t²/2 = 1.1 a). Pouring stops once as many layers
/// as the lattice has are in and the pile top stands 2 spacings above H (a loose, cohesive pile takes more).
fn pour(spec: &LiftSpec, progress: &mut dyn FnMut(f64)) -> Result<Simulation, ReposeError> {
    let mut rng = ChaCha8Rng::seed_from_u64(spec.seed);
    let (a, rmax, g) = (spec.spacing(), spec.rmax(), 9.81);
    let (xy, nz) = spec.layer_plan();
    let h = spec.cylinder_height_m;
    // Room for a pile at solid fraction 0.68 / 2.2 ≈ 0.31 before the overfill check stops the pour.
    let tall = 2.2 * h + (POUR_DROP_SPACINGS + 4.0) * a;
    let mut sim = Simulation::new(spec.sim_config(tall + 0.05)?)?;
    sim.add_tool(spec.cylinder(tall)?, STEEL, RigidMotion::default())?;
    let v = POUR_SPEED_M_S;
    let t_layer = ((v * v + 2.0 * g * 1.1 * a).sqrt() - v) / g;
    let steps = (t_layer / sim.config().dt).ceil().max(1.0) as u64;
    let mut k = 0usize;
    let mut z = 0.0;
    loop {
        let snap = sim.particles();
        let (mut pile_top, mut any_top) = (0.0f64, 0.0f64);
        for ((x, u), r) in snap.position.iter().zip(&snap.velocity).zip(&snap.radius) {
            any_top = any_top.max(x[2] + r);
            if u[0] * u[0] + u[1] * u[1] + u[2] * u[2] < 0.25 * v * v {
                pile_top = pile_top.max(x[2] + r);
            }
        }
        if k >= nz && pile_top >= h + 2.0 * a {
            break;
        }
        // Never on top of a particle (layer jitter ±0.1 R, largest radius r_max).
        z = (pile_top + POUR_DROP_SPACINGS * a + rmax).max(any_top + 1.2 * rmax);
        if z + 2.0 * rmax > tall || k >= 3 * nz {
            return Err(ReposeError::Invalid {
                name: "poured fill: pile top [m]",
                value: pile_top,
                allowed: format!(
                    "reaching H + 2 spacings = {:.4} m within {} layers and below the fill wall top {tall:.4} m",
                    h + 2.0 * a,
                    3 * nz
                ),
            });
        }
        let layer = spec.layer(&xy, z, [0.0, 0.0, -v], &mut rng);
        sim.add_particles(&layer)?;
        sim.run(steps)?;
        k += 1;
        progress(0.5 * (k as f64 / nz as f64).min(1.0));
    }
    // The last layer lands within (√(v² + 2 g z) − v) / g.
    let t_land = ((v * v + 2.0 * g * z).sqrt() - v) / g;
    let t_max = (3.0 * t_land + 0.2).max(spec.max_rest_time_s);
    run_to_rest(&mut sim, spec.rest_speed_m_s, t_land, t_max, &mut |f| {
        progress(0.5 + 0.2 * f)
    })?;
    Ok(sim)
}

/// Lift the cylinder at `spec.lift_speed_m_s` from a filled state and fit the heap angle with `fit`
/// (module doc). `progress` gets 0…1.
pub fn lift(
    spec: &LiftSpec,
    filled: &Filled,
    fit: &HeapFit,
    progress: &mut dyn FnMut(f64),
) -> Result<LiftResult, ReposeError> {
    spec.validate()?;
    let h = spec.cylinder_height_m;
    let mut sim = Simulation::new(spec.sim_config(1.5 * h + 0.05)?)?;
    let init: Vec<ParticleInit> = filled
        .positions
        .iter()
        .zip(&filled.radii)
        .map(|(x, r)| ParticleInit::at_rest(*x, *r, SOIL))
        .collect();
    sim.add_particles(&init)?;
    let motion = RigidMotion {
        velocity: [0.0, 0.0, spec.lift_speed_m_s],
        ..RigidMotion::default()
    };
    sim.add_tool(spec.cylinder(h + 2.0 * spec.rmax())?, STEEL, motion)?;
    // The rim clears the fill top after (H + 2 r_max) / v.
    let t_clear = (h + 2.0 * spec.rmax()) / spec.lift_speed_m_s;
    let t_max = t_clear + spec.max_rest_time_s;
    let (at_rest, rms) = run_to_rest(&mut sim, spec.rest_speed_m_s, t_clear, t_max, progress)?;
    let snap = sim.snapshot();
    let heap = heap_angle(
        &snap.position,
        &snap.radius,
        [0.0, 0.0],
        0.0,
        &HeapFit {
            r_max: fit.r_max.min(spec.box_half_width()),
            ..fit.clone()
        },
    )?;
    Ok(LiftResult {
        heap,
        positions: snap.position,
        radii: snap.radius,
        steps: sim.step_count(),
        sim_time_s: sim.time(),
        at_rest,
        rms_speed_m_s: rms,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec() -> LiftSpec {
        LiftSpec {
            soil: SoilFile::paper(),
            radius_m: 0.004,
            radius_spread: 0.1,
            cylinder_diameter_m: 0.08,
            cylinder_height_m: 0.16,
            lift_speed_m_s: 0.1,
            dt_factor: 0.25,
            rest_speed_m_s: 0.01,
            max_rest_time_s: 0.6,
            seed: 1,
            fill: FillProcedure::Lattice,
        }
    }

    #[test]
    fn lattice_overfills_the_cylinder_inside_its_wall() {
        let s = spec();
        let (p, top) = s.lattice();
        // Solid volume ≥ 0.68 × cylinder volume, so the settled random packing (≤ 0.64) overfills it.
        let solid: f64 = p
            .iter()
            .map(|q| 4.0 / 3.0 * std::f64::consts::PI * q.radius.powi(3))
            .sum();
        let v = std::f64::consts::PI * 0.04f64.powi(2) * 0.16;
        assert!(solid >= 0.66 * v, "solid fraction {}", solid / v);
        for q in &p {
            let rho = q.position[0].hypot(q.position[1]);
            assert!(
                rho + q.radius < 0.04,
                "particle crosses the wall at ρ = {rho}"
            );
            assert!(q.position[2] - q.radius > 0.0 && q.position[2] + q.radius < top);
        }
    }

    #[test]
    fn bad_specs_are_refused_with_the_value() {
        let mut s = spec();
        s.lift_speed_m_s = 0.0;
        let e = s.validate().unwrap_err().to_string();
        assert!(e.contains("lift_speed_m_s") && e.contains("0.01"), "{e}");
        let mut s = spec();
        s.cylinder_diameter_m = 0.03; // under 6 particle diameters
        assert!(matches!(
            s.validate(),
            Err(ReposeError::Invalid {
                name: "cylinder_diameter_m",
                ..
            })
        ));
        let mut s = spec();
        s.dt_factor = f64::NAN;
        assert!(fill(&s, &mut |_| {}).is_err());
    }
}
