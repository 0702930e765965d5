//! Soil bed preparation: lattice fill with seeded jitter and radii, settle under gravity in an open box,
//! trim to the bed depth, settle again. The result (positions and radii) is what the bed cache stores: every
//! design and speed ploughs the same bed (common random numbers).

use super::checkpoint::{Checkpointing, Keeper, Kind};
use super::materials::material_table;
use super::SceneError;
use crate::config::fidelity::{check_bed_memory, MemoryLimit, BED_FILL_FRACTION};
use crate::config::soil::SoilFile;
use crate::dem::checkpoint::{Reader, Writer};
use crate::dem::{rayleigh_time, AxisWall, ParticleInit, SimConfig, Simulation, SOIL};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// Everything that makes a bed (its cache key is a hash of this).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BedSpec {
    /// Bed length along travel Y [m].
    pub length_m: f64,
    /// Bed width along X [m].
    pub width_m: f64,
    /// Bed depth [m]: particle tops are trimmed to it.
    pub depth_m: f64,
    /// Mean particle radius [m].
    pub radius_m: f64,
    /// Half-width of the uniform radius distribution, relative.
    pub radius_spread: f64,
    /// Random seed of jitter and radii.
    pub seed: u64,
    /// Time step as a fraction of the Rayleigh time of the smallest particle.
    pub dt_factor: f64,
    /// Soil and tool materials.
    pub soil: SoilFile,
    /// Bed-algorithm version: bump when the preparation or the engine changes the settled bed, so cached beds
    /// are rebuilt.
    pub algorithm: u32,
    /// Prepare the bed from one settled tile of at most this length, repeated along travel
    /// (`scene::bed_tiling`) [m]; `None`: settle the whole bed in one piece (and the key is as before).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tile_length_m: Option<f64>,
}

/// Current bed-preparation algorithm version.
pub const BED_ALGORITHM: u32 = 5;

/// A settled bed: particle centres and radii, at rest, tops at or below `depth_m`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Bed {
    pub spec: BedSpec,
    pub positions: Vec<[f64; 3]>,
    pub radii: Vec<f64>,
    /// Solid volume fraction of the bed below its depth.
    pub packing_fraction: f64,
    /// Steps the preparation took.
    pub steps: u64,
}

impl Bed {
    /// The bed of `spec` as the particles of `sim` lie now, after `steps` of preparation.
    pub(super) fn settled(spec: &BedSpec, sim: &Simulation, steps: u64) -> Bed {
        let snap = sim.snapshot();
        let packing_fraction = interior_packing(spec, &snap.position, &snap.radius);
        Bed {
            spec: spec.clone(),
            positions: snap.position,
            radii: snap.radius,
            packing_fraction,
            steps,
        }
    }

    /// Particle masses [kg] (soil density × sphere volume), in bed order.
    pub fn masses(&self) -> Vec<f64> {
        let rho = self.spec.soil.particles.density_kg_m3;
        self.radii
            .iter()
            .map(|r| rho * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3))
            .collect()
    }
}

impl BedSpec {
    /// Time step [s] of a run with this bed's particles.
    pub fn dt(&self) -> f64 {
        let p = &self.soil.particles;
        let g = p.youngs_modulus_pa / (2.0 * (1.0 + p.poisson_ratio));
        let rmin = self.radius_m * (1.0 - self.radius_spread);
        self.dt_factor * rayleigh_time(rmin, p.density_kg_m3, g, p.poisson_ratio)
    }

    pub(super) fn check(&self) -> Result<(), SceneError> {
        let bad = |what: &str, v: f64, allowed: &str| {
            Err(SceneError::Invalid(format!(
                "bed {what} = {v} is not allowed: {allowed}"
            )))
        };
        if !(self.radius_m > 0.0 && self.radius_m < self.depth_m / 3.0) {
            return bad("radius_m", self.radius_m, "0 < radius < depth / 3");
        }
        if !(0.0..=0.5).contains(&self.radius_spread) {
            return bad("radius_spread", self.radius_spread, "0 … 0.5");
        }
        for (n, v) in [
            ("length_m", self.length_m),
            ("width_m", self.width_m),
            ("depth_m", self.depth_m),
        ] {
            if !(v.is_finite() && v > 6.0 * self.radius_m) {
                return bad(n, v, "more than 6 particle radii");
            }
        }
        if let Some(t) = self.tile_length_m {
            let least = super::bed_tiling::MIN_TILE_RADII * self.radius_m;
            if !(t.is_finite() && t >= least) {
                return bad(
                    "tile_length_m",
                    t,
                    &format!(
                        "at least {} particle radii ({least} m)",
                        super::bed_tiling::MIN_TILE_RADII
                    ),
                );
            }
        }
        check_bed_memory(
            self.length_m,
            self.width_m,
            self.depth_m,
            self.radius_m,
            &MemoryLimit::machine(),
        )
        .map_err(|e| SceneError::Invalid(format!("bed preparation refused: {e}")))?;
        Ok(())
    }

    /// Simulation settings of a bed of this spec in its box, walls on the floor and all four sides, room
    /// above for `headroom_m`.
    pub fn sim_config(&self, headroom_m: f64) -> Result<SimConfig, SceneError> {
        let (materials, rolling) = material_table(&self.soil)?;
        let lo = [-0.5, -0.5, -0.05];
        let hi = [
            self.width_m + 0.5,
            self.length_m + 0.5,
            self.depth_m + headroom_m,
        ];
        let mut cfg = SimConfig::new(self.dt(), lo, hi);
        cfg.materials = materials;
        cfg.rolling = rolling;
        cfg.skin = 0.4 * self.radius_m;
        cfg.walls = AxisWall::open_box([0.0, 0.0, 0.0], [self.width_m, self.length_m, 0.0]);
        cfg.wall_material = crate::dem::STEEL;
        Ok(cfg)
    }
}

/// Lattice layers and fill height [m] so that the particles' solid volume is [`BED_FILL_FRACTION`] × the bed
/// volume.
fn fill_layers(spec: &BedSpec) -> (usize, usize, usize, f64) {
    let rmax = spec.radius_m * (1.0 + spec.radius_spread);
    let a = 2.2 * rmax;
    let nx = ((spec.width_m - 2.0 * rmax) / a).floor() as usize;
    let ny = ((spec.length_m - 2.0 * rmax) / a).floor() as usize;
    // Mean of r³ for r uniform in R(1 ± s): R³ (1 + s²).
    let v_mean = 4.0 / 3.0
        * std::f64::consts::PI
        * spec.radius_m.powi(3)
        * (1.0 + spec.radius_spread.powi(2));
    let needed = BED_FILL_FRACTION * spec.width_m * spec.length_m * spec.depth_m / v_mean;
    let nz = (needed / (nx * ny) as f64).ceil().max(1.0) as usize;
    (nx, ny, nz, 2.4 * rmax + nz as f64 * a)
}

/// Particles of the lattice fill of `spec` (the most a preparation holds at once).
pub fn lattice_particles(spec: &BedSpec) -> usize {
    let (nx, ny, nz, _) = fill_layers(spec);
    nx * ny * nz
}

/// Lattice fill of the box with jitter and radii drawn from the seed.
fn lattice(spec: &BedSpec) -> Vec<ParticleInit> {
    let mut rng = ChaCha8Rng::seed_from_u64(spec.seed);
    let rmax = spec.radius_m * (1.0 + spec.radius_spread);
    let a = 2.2 * rmax;
    let (nx, ny, nz, _) = fill_layers(spec);
    let jitter = 0.1 * spec.radius_m;
    let mut out = Vec::with_capacity(nx * ny * nz);
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let r = spec.radius_m * (1.0 + spec.radius_spread * rng.random_range(-1.0..=1.0));
                let mut x = [
                    1.2 * rmax + i as f64 * a,
                    1.2 * rmax + j as f64 * a,
                    1.2 * rmax + k as f64 * a,
                ];
                for c in x.iter_mut() {
                    *c += rng.random_range(-jitter..=jitter);
                }
                out.push(ParticleInit::at_rest(x, r, SOIL));
            }
        }
    }
    out
}

/// Run until the RMS particle speed is below `v_rest` (checked every `every` steps) once `t_min` has passed, or
/// until `t_max` passes, both since the simulation's start; `boundary` runs after every check that goes on
/// (where a checkpoint may be taken).
fn settle(
    sim: &mut Simulation,
    v_rest: f64,
    t_min: f64,
    t_max: f64,
    progress: &mut dyn FnMut(f64),
    boundary: &mut dyn FnMut(&Simulation) -> Result<(), SceneError>,
) -> Result<(), SceneError> {
    let every = 200u64;
    loop {
        sim.run(every)?;
        let v = &sim.particles().velocity;
        let vrms = (v
            .iter()
            .map(|v| v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
            .sum::<f64>()
            / v.len().max(1) as f64)
            .sqrt();
        let t = sim.time();
        progress((t / t_max).min(1.0));
        if (t > t_min && vrms < v_rest) || t > t_max {
            return Ok(());
        }
        boundary(sim)?;
    }
}

/// RMS speed below which a trimmed (or joined) bed counts as settled [m/s].
const V_SETTLED: f64 = 0.002;

/// Let the bed in `sim` come to rest: at least `t_min`, then until its RMS speed is below [`V_SETTLED`], at
/// most `t_max`.
pub(super) fn relax(
    sim: &mut Simulation,
    t_min: f64,
    t_max: f64,
    progress: &mut dyn FnMut(f64),
) -> Result<(), SceneError> {
    settle(sim, V_SETTLED, t_min, t_max, progress, &mut |_| Ok(()))
}

/// Prepare a bed: fill a 2.2 R simple-cubic lattice with more solid than the bed holds, settle, trim every
/// particle whose top is above the depth, settle again. `progress` gets 0…1.
pub fn prepare(spec: &BedSpec, progress: &mut dyn FnMut(f64)) -> Result<Bed, SceneError> {
    Ok(prepare_checkpointed(spec, progress, None)?.bed)
}

/// A prepared bed and the wall time its preparation took [s], summed over the pieces of a preparation
/// resumed from checkpoints: a stopped piece's time after its last checkpoint is lost with it, and the next
/// piece counts the redone work once, so the sum is about an uninterrupted preparation's.
#[derive(Clone, Debug)]
pub struct Prepared {
    pub bed: Bed,
    pub wall_s: f64,
}

/// A bed checkpoint's scene part: the phase (1: first settling, 2: after the trim), the steps of phase 1,
/// the lattice size and the wall time of the preparation so far [s] (f64 bits; absent in checkpoints of
/// builds before it was recorded).
fn bed_state(phase: u64, steps_1: u64, lattice: u64, wall_s: f64) -> Vec<u8> {
    let mut w = Writer::default();
    w.u64s(&[phase, steps_1, lattice, wall_s.to_bits()]);
    w.buf
}

/// As [`prepare`], restoring from `checkpoint`'s file when it holds a checkpoint of this bed and writing one
/// there between settling checks (docs/design.md §4.4): the bed is bit-identical to one prepared in one go.
pub fn prepare_checkpointed(
    spec: &BedSpec,
    progress: &mut dyn FnMut(f64),
    checkpoint: Option<&mut Checkpointing>,
) -> Result<Prepared, SceneError> {
    spec.check()?;
    let clock = Instant::now();
    if let Some((tile, n)) = super::bed_tiling::tile_of(spec) {
        let tile = prepare_checkpointed(&tile, &mut |f| progress(0.9 * f), checkpoint)?;
        let repeated = Instant::now();
        let bed =
            super::bed_tiling::repeat_tile(spec, &tile.bed, n, &mut |f| progress(0.9 + 0.1 * f))?;
        return Ok(Prepared {
            bed,
            wall_s: tile.wall_s + repeated.elapsed().as_secs_f64(),
        });
    }
    let fill = fill_layers(spec).3;
    let lattice_n = lattice_particles(spec) as u64;
    let mut keeper = checkpoint.map(|c| Keeper::new(c, Kind::Bed));
    let restored = keeper.as_mut().and_then(|k| {
        let got = k.restore(|scene, engine| {
            let mut r = Reader::new(scene);
            let v = r.u64s().map_err(|e| e.to_string())?;
            if !(3..=4).contains(&v.len())
                || !(1..=2).contains(&v[0])
                || v[2] != lattice_n
                || !r.finished()
            {
                return Err("made for another bed (phase or lattice size)".into());
            }
            let sim = Simulation::restore(engine).map_err(|e| e.to_string())?;
            Ok((v[0], v[1], sim, v.get(3).map(|b| f64::from_bits(*b))))
        })?;
        k.resumed(&format!(
            "bed settling phase {} of 2 at t = {:.4} s, {}",
            got.0,
            got.2.time(),
            got.3.map_or(
                "the earlier pieces' wall time not recorded".to_string(),
                |w| { format!("{w:.0} s of wall time so far") }
            )
        ));
        Some(got)
    });
    let earlier_s = restored.as_ref().and_then(|r| r.3).unwrap_or(0.0);
    let wall_s = || earlier_s + clock.elapsed().as_secs_f64();
    let restored = restored.map(|(phase, steps_1, sim, _)| (phase, steps_1, sim));
    // Free fall of the fill takes sqrt(2 · 0.6 fill / g); allow ample time for the pile to come to rest.
    let t_fall = (2.0 * fill / 9.81).sqrt();
    let (mut sim2, steps_1) = match restored {
        Some((2, steps_1, sim2)) => (sim2, steps_1),
        first => {
            let mut sim = match first {
                Some((_, _, sim)) => sim,
                None => {
                    let mut sim = Simulation::new(spec.sim_config(fill + 0.2)?)?;
                    sim.add_particles(&lattice(spec))?;
                    sim
                }
            };
            settle(
                &mut sim,
                0.005,
                0.1,
                3.0 * t_fall + 0.2,
                &mut |f| progress(0.7 * f),
                &mut |sim| match keeper.as_mut() {
                    Some(k) => {
                        k.boundary(|| (bed_state(1, 0, lattice_n, wall_s()), sim.checkpoint()))
                    }
                    None => Ok(()),
                },
            )?;
            let snap = sim.snapshot();
            let keep: Vec<ParticleInit> = snap
                .position
                .iter()
                .zip(&snap.radius)
                .filter(|(x, r)| x[2] + **r <= spec.depth_m)
                .map(|(x, r)| ParticleInit::at_rest(*x, *r, SOIL))
                .collect();
            let mut sim2 = Simulation::new(spec.sim_config(0.2)?)?;
            sim2.add_particles(&keep)?;
            (sim2, sim.step_count())
        }
    };
    settle(
        &mut sim2,
        V_SETTLED,
        0.1,
        0.3,
        &mut |f| progress(0.7 + 0.3 * f),
        &mut |sim| match keeper.as_mut() {
            Some(k) => {
                k.boundary(|| (bed_state(2, steps_1, lattice_n, wall_s()), sim.checkpoint()))
            }
            None => Ok(()),
        },
    )?;
    Ok(Prepared {
        bed: Bed::settled(spec, &sim2, steps_1 + sim2.step_count()),
        wall_s: wall_s(),
    })
}

/// Solid fraction of the bed interior, two mean diameters away from the walls, the floor and the top: the
/// volume of every sphere centred there over the interior volume (unbiased for a homogeneous packing).
pub fn interior_packing(spec: &BedSpec, positions: &[[f64; 3]], radii: &[f64]) -> f64 {
    // One margin for every side: two mean diameters, or a quarter of the depth for beds shallower than five
    // diameters. An axis shorter than five diameters takes a quarter of its own extent instead, so the
    // interior is never empty: every extent is more than six radii (`BedSpec::check`).
    let five_diameters = 10.0 * spec.radius_m;
    let m = if spec.depth_m > five_diameters {
        4.0 * spec.radius_m
    } else {
        0.25 * spec.depth_m
    };
    let extent = [spec.width_m, spec.length_m, spec.depth_m];
    let lo = extent.map(|e| if e > five_diameters { m } else { 0.25 * e });
    let hi = [0, 1, 2].map(|k| extent[k] - lo[k]);
    let vol: f64 = positions
        .iter()
        .zip(radii)
        .filter(|(x, _)| (0..3).all(|k| x[k] >= lo[k] && x[k] < hi[k]))
        .map(|(_, r)| 4.0 / 3.0 * std::f64::consts::PI * r.powi(3))
        .sum();
    vol / ((hi[0] - lo[0]) * (hi[1] - lo[1]) * (hi[2] - lo[2]))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 0.12 × 0.12 × 0.06 m box of R = 5 mm spheres (±10 %), about 300 particles.
    fn small_box(seed: u64) -> BedSpec {
        BedSpec {
            length_m: 0.12,
            width_m: 0.12,
            depth_m: 0.06,
            radius_m: 0.005,
            radius_spread: 0.1,
            seed,
            dt_factor: 0.2,
            soil: SoilFile::paper(),
            algorithm: BED_ALGORITHM,
            tile_length_m: None,
        }
    }

    /// A bed checkpoint written before the preparation's wall time was recorded (three entries in its scene
    /// state) still resumes to the same bed, and says that the earlier pieces' time is unknown.
    #[test]
    fn a_checkpoint_without_the_wall_time_resumes_to_the_same_bed() {
        use super::super::checkpoint::{read, split, two_parts, write};
        let spec = small_box(3);
        let reference = prepare(&spec, &mut |_| {}).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("bed.ckpt");
        let mut notes = Vec::new();
        let mut run = |stop_after: Option<u64>| {
            let mut note = |m: &str| notes.push(m.to_string());
            let mut c = Checkpointing {
                path: path.clone(),
                key: "bed".into(),
                every_s: 0.0,
                stop_after,
                notify: &mut note,
            };
            prepare_checkpointed(&spec, &mut |_| {}, Some(&mut c))
        };
        assert!(matches!(run(Some(3)), Err(SceneError::Stopped(_))));
        let body = read(&path, Kind::Bed, "bed").unwrap().unwrap();
        let (scene, engine) = split(&body).unwrap();
        let state = Reader::new(scene).u64s().unwrap();
        assert_eq!(state.len(), 4, "{state:?}");
        assert!(f64::from_bits(state[3]) > 0.0, "wall time so far");
        let mut old = Writer::default();
        old.u64s(&state[..3]);
        write(&path, Kind::Bed, "bed", &[&two_parts(old.buf), engine]).unwrap();
        let resumed = run(None).unwrap();
        assert_eq!(resumed.bed, reference);
        assert!(notes[0].contains("not recorded"), "{notes:?}");
    }

    #[test]
    fn small_bed_settles_to_a_random_packing() {
        // 0.12 × 0.12 × 0.06 m of R = 5 mm spheres (~300 particles): the settled solid fraction of a
        // poured, frictional, cohesive monodisperse packing lies in the loose-to-random range 0.5–0.64
        // (walls lower it a few per cent in a box only 12 diameters wide).
        let spec = small_box(7);
        let bed = prepare(&spec, &mut |_| {}).unwrap();
        eprintln!(
            "{} particles, interior packing {:.4}, {} steps",
            bed.positions.len(),
            bed.packing_fraction,
            bed.steps
        );
        assert!(
            bed.positions.len() > 150,
            "{} particles",
            bed.positions.len()
        );
        assert!(
            (0.5..0.66).contains(&bed.packing_fraction),
            "packing {}",
            bed.packing_fraction
        );
        for (x, r) in bed.positions.iter().zip(&bed.radii) {
            assert!(x[2] + r <= spec.depth_m + 1e-3 && x[2] - r >= -1e-3);
        }
        // Same seed, same bed, bit for bit.
        let again = prepare(&spec, &mut |_| {}).unwrap();
        assert_eq!(again.positions, bed.positions);
    }

    #[test]
    fn memory_estimate_covers_the_lattice_of_every_preset() {
        for (name, _) in crate::config::fidelity::EMBEDDED {
            let f = crate::config::fidelity::resolve(name).unwrap().fidelity;
            for spread in [0.0, 0.1, 0.5] {
                let spec = BedSpec {
                    length_m: f.bed_length_m,
                    width_m: f.bed_width_m,
                    depth_m: f.bed_depth_m,
                    radius_m: f.particle_radius_mm * 1e-3,
                    radius_spread: spread,
                    seed: 1,
                    dt_factor: f.dt_factor,
                    soil: SoilFile::paper(),
                    algorithm: BED_ALGORITHM,
                    tile_length_m: None,
                };
                let n = lattice_particles(&spec) as f64;
                let est = crate::config::fidelity::bed_memory(
                    spec.length_m,
                    spec.width_m,
                    spec.depth_m,
                    spec.radius_m,
                )
                .particles;
                // An upper bound, tight for a monodisperse bed: at most one lattice layer above the count.
                assert!(est >= n, "{name}, spread {spread}: {est} < {n}");
                if spread == 0.0 {
                    let pitch = 2.2 * spec.radius_m;
                    let layer = (spec.length_m / pitch) * (spec.width_m / pitch);
                    assert!(est <= n + layer, "{name}: {est} vs {n} + {layer}");
                }
            }
        }
    }

    /// A simple-cubic lattice of pitch 2R filling the bed: solid fraction π/6.
    fn cubic(spec: &BedSpec) -> (Vec<[f64; 3]>, Vec<f64>) {
        let r = spec.radius_m;
        let n = |e: f64| (e / (2.0 * r)).round() as usize;
        let mut x = Vec::new();
        for k in 0..n(spec.depth_m) {
            for j in 0..n(spec.length_m) {
                for i in 0..n(spec.width_m) {
                    x.push([i, j, k].map(|c| r + 2.0 * r * c as f64));
                }
            }
        }
        let radii = vec![r; x.len()];
        (x, radii)
    }

    #[test]
    fn interior_packing_exists_for_every_allowed_bed() {
        let spec = |width_m: f64, depth_m: f64, radius_m: f64| BedSpec {
            length_m: 0.2,
            width_m,
            depth_m,
            radius_m,
            radius_spread: 0.0,
            seed: 1,
            dt_factor: 0.2,
            soil: SoilFile::paper(),
            algorithm: BED_ALGORITHM,
            tile_length_m: None,
        };
        let sc = std::f64::consts::PI / 6.0;
        // A wide bed, a shallow one, and the narrowest allowed width (0.1 m) with R = 12.5 mm in a deep bed:
        // a margin of two diameters on both sides left no interior across the width (0/0 = NaN).
        for s in [
            spec(0.1, 0.1, 0.005),
            spec(0.1, 0.04, 0.005),
            spec(0.1, 0.2, 0.0125),
        ] {
            assert!(s.check().is_ok(), "{s:?}");
            let (x, r) = cubic(&s);
            let phi = interior_packing(&s, &x, &r);
            assert!((phi - sc).abs() < 1e-9, "{phi} for {s:?}");
        }
    }
}
