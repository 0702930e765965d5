//! Throughput benchmark (issue 3, item 8): the LIGGGHTS reference scene of `shared/liggghts-bench`.
//! A simple-cubic lattice (spacing 2.2 R, 13 layers, 0.1 R random jitter) of R = 5 mm paper soil
//! (E = 1e8 Pa) in a 1.0 × 0.5 m open box settles under gravity; then 2000 steps of the full model
//! (Hertz–Mindlin + history + cdt rolling + sjkr cohesion; walls without cohesion) are timed on each
//! requested thread count. The walls use the soil's elastic properties, as the LIGGGHTS scene does,
//! and cdt uses LIGGGHTS's R* lever so the two engines do the same work per contact.

use std::time::Instant;

use rand::{Rng, SeedableRng};

use super::error::DemResult;
use super::materials::{Interaction, Material, MaterialTable};
use super::particles::ParticleInit;
use super::phase_times::PhaseTimes;
use super::rolling::{LeverArm, RollingModel};
use super::simulation::{SimConfig, Simulation};
use super::walls::AxisWall;

/// The benchmark scene and what to time.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct BenchConfig {
    /// Particle radius [m].
    pub radius: f64,
    /// Box size x, y [m].
    pub box_xy: [f64; 2],
    /// Lattice layers.
    pub layers: usize,
    /// Lattice spacing / R.
    pub spacing_factor: f64,
    /// Time step [s] (LIGGGHTS scene: 2.7908e-5 = 0.2 T_R).
    pub dt: f64,
    /// Verlet skin [m].
    pub skin: f64,
    /// Settling steps before timing (LIGGGHTS scene: 12 541 + 3 583).
    pub settle_steps: u64,
    /// Untimed warm-up steps from the settled bed before each timing.
    pub warm_steps: u64,
    /// Timed steps.
    pub steps: u64,
    /// Rayon thread counts to time.
    pub threads: Vec<usize>,
    /// Seed of the lattice jitter.
    pub seed: u64,
}

impl Default for BenchConfig {
    fn default() -> Self {
        Self {
            radius: 0.005,
            box_xy: [1.0, 0.5],
            layers: 13,
            spacing_factor: 2.2,
            dt: 2.7908e-5,
            skin: 0.002,
            settle_steps: 12_541 + 3_583,
            warm_steps: 200,
            steps: 2000,
            threads: vec![1, 2],
            seed: 15_485_863,
        }
    }
}

/// One timing.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct BenchTiming {
    pub threads: usize,
    pub seconds: f64,
    pub particle_steps_per_second: f64,
    /// Neighbour rebuilds during the timed steps.
    pub rebuilds: u64,
    /// Listed pairs at the end of the timed steps, and of those the ones spanning two force blocks
    /// (reaction through a slot and the gather instead of straight into the partner's sums).
    pub pairs: usize,
    pub crossing_pairs: usize,
    /// Wall time per step phase over the timed steps.
    pub phases: PhaseTimes,
}

/// What the benchmark measured.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct BenchReport {
    pub particles: usize,
    /// Wall time of the settling phase [s] (on the ambient rayon pool).
    pub settle_seconds: f64,
    /// Highest particle centre after settling [m].
    pub bed_top: f64,
    /// Kinetic energy after settling [J].
    pub settled_kinetic_energy: f64,
    /// Contact pairs in the neighbour list after settling.
    pub pairs: usize,
    /// Engine memory per particle [bytes].
    pub bytes_per_particle: f64,
    pub timings: Vec<BenchTiming>,
}

/// The configuration and particles of the scene, before settling.
pub fn scene(cfg: &BenchConfig) -> DemResult<Simulation> {
    let [lx, ly] = cfg.box_xy;
    let r = cfg.radius;
    let hi = [lx, ly, 0.3];
    let mut c = SimConfig::new(cfg.dt, [-0.01, -0.01, -0.01], [lx + 0.01, ly + 0.01, 0.3]);
    let soil = Material {
        density: 2600.0,
        youngs_modulus: 1e8,
        poisson_ratio: 0.3,
    };
    let wall = Interaction {
        restitution: 0.5,
        friction: 0.5,
        rolling_friction: 0.2,
        cohesion_energy_density: 0.0,
    };
    let mut mats = MaterialTable::new(vec![soil, soil], wall)?;
    mats.set_interaction(
        0,
        0,
        Interaction {
            cohesion_energy_density: 30_000.0,
            ..wall
        },
    )?;
    c.materials = mats;
    c.wall_material = 1;
    c.walls = AxisWall::open_box([0.0; 3], hi);
    c.skin = cfg.skin;
    c.rolling = RollingModel::Cdt(LeverArm::EffectiveRadius);

    let mut sim = Simulation::new(c)?;
    let a = cfg.spacing_factor * r;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(cfg.seed);
    let zt = (cfg.layers as f64 + 0.5) * a;
    let lo = 1.2 * r;
    let range = |lo: f64, hi: f64| ((lo / a).ceil() as i64)..=((hi / a).floor() as i64);
    let mut init = Vec::new();
    for iz in range(lo, zt) {
        for iy in range(lo, ly - lo) {
            for ix in range(lo, lx - lo) {
                let mut x = [ix as f64 * a, iy as f64 * a, iz as f64 * a];
                for v in &mut x {
                    *v += 0.1 * r * (2.0 * rng.random::<f64>() - 1.0);
                }
                init.push(ParticleInit::at_rest(x, r, 0));
            }
        }
    }
    sim.add_particles(&init)?;
    Ok(sim)
}

/// Times `steps` steps of `sim` (after `warm` untimed steps) on a pool of `threads`.
pub fn time_steps(
    sim: &Simulation,
    warm: u64,
    steps: u64,
    threads: usize,
) -> DemResult<BenchTiming> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| super::error::DemError::InvalidParameter {
            name: "threads",
            value: threads as f64,
            allowed: format!("a count rayon can start ({e})"),
        })?;
    pool.install(|| {
        let mut s = sim.clone();
        s.run(warm)?;
        let r0 = s.rebuild_count();
        s.set_phase_timing(true);
        let t = Instant::now();
        s.run(steps)?;
        let seconds = t.elapsed().as_secs_f64();
        let phases = s.phase_times().unwrap_or_default();
        Ok(BenchTiming {
            threads,
            seconds,
            particle_steps_per_second: s.particles().len() as f64 * steps as f64 / seconds,
            rebuilds: s.rebuild_count() - r0,
            pairs: s.pair_count(),
            crossing_pairs: s.crossing_pair_count(),
            phases,
        })
    })
}

/// Builds the scene and settles it for `cfg.settle_steps`; returns it and the wall time [s].
pub fn settle(cfg: &BenchConfig) -> DemResult<(Simulation, f64)> {
    let mut sim = scene(cfg)?;
    let t = Instant::now();
    sim.run(cfg.settle_steps)?;
    Ok((sim, t.elapsed().as_secs_f64()))
}

/// Times a settled bed on every thread count of `cfg`.
pub fn measure(sim: &Simulation, cfg: &BenchConfig, settle_seconds: f64) -> DemResult<BenchReport> {
    let timings = cfg
        .threads
        .iter()
        .map(|&n| time_steps(sim, cfg.warm_steps, cfg.steps, n))
        .collect::<DemResult<Vec<_>>>()?;
    let p = sim.particles();
    Ok(BenchReport {
        particles: p.len(),
        settle_seconds,
        bed_top: p.position.iter().map(|x| x[2]).fold(0.0, f64::max),
        settled_kinetic_energy: sim.kinetic_energy(),
        pairs: sim.pair_count(),
        bytes_per_particle: sim.memory_bytes() as f64 / p.len() as f64,
        timings,
    })
}

/// Builds and settles the bed, then times it on every thread count of `cfg`.
pub fn run(cfg: &BenchConfig) -> DemResult<BenchReport> {
    let (sim, secs) = settle(cfg)?;
    measure(&sim, cfg, secs)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scene_matches_the_liggghts_lattice() {
        // LIGGGHTS `create_atoms` on the sc lattice a = 2.2 R in the fill region gives 90 × 44 × 13 = 51 480.
        let sim = scene(&BenchConfig::default()).unwrap();
        assert_eq!(sim.particles().len(), 90 * 44 * 13);
    }
}
