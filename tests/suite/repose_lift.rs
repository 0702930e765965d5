//! Tiny real cylinder lifts: the heap angle is the one this scene is measured to give, and cohesion does not
//! lower it.

use mbopt::config::soil::SoilFile;
use mbopt::repose::{fill, lift, FillProcedure, HeapFit, LiftSpec};
use std::time::Instant;

fn spec(gamma: f64, v: f64, seed: u64) -> LiftSpec {
    let mut soil = SoilFile::paper();
    soil.soil_soil.cohesion_energy_density_j_m3 = gamma;
    LiftSpec {
        soil,
        radius_m: 0.005,
        radius_spread: 0.1,
        cylinder_diameter_m: 0.06,
        cylinder_height_m: 0.06,
        lift_speed_m_s: v,
        dt_factor: 0.25,
        rest_speed_m_s: 0.01,
        max_rest_time_s: 0.4,
        seed,
        fill: FillProcedure::Lattice,
    }
}

/// Seeds per cohesion: a heap of ~135 particles varies a lot from bed to bed, their mean much less.
const SEEDS: [u64; 4] = [11, 12, 13, 14];

#[test]
fn tiny_lifts_give_the_measured_heap_angle_and_cohesion_does_not_flatten_it() {
    // Mean and standard error over the seeds, per cohesion.
    let mut stats = Vec::new();
    for gamma in [0.0, 50_000.0] {
        let mut angles = Vec::new();
        for seed in SEEDS {
            let s = spec(gamma, 0.5, seed);
            let t = Instant::now();
            let filled = fill(&s, &mut |_| {}).unwrap();
            let t_fill = t.elapsed().as_secs_f64();
            if gamma == 0.0 && seed == SEEDS[0] {
                // Determinism: the same fill, bit for bit, on one thread.
                let one = rayon::ThreadPoolBuilder::new()
                    .num_threads(1)
                    .build()
                    .unwrap()
                    .install(|| fill(&s, &mut |_| {}).unwrap());
                assert_eq!(one, filled);
            }
            let fit = HeapFit::for_radius(s.radius_m, 3.0 * s.cylinder_diameter_m);
            let r = lift(&s, &filled, &fit, &mut |_| {}).unwrap();
            eprintln!(
                "Γ = {gamma}, seed {seed}: {} particles, fill {} steps {t_fill:.1} s, lift {} steps {:.1} s \
                 wall, rest {} ({:.4} m/s), angle {:.2}° ± {:.2}° over {} sectors, height {:.1} mm",
                filled.positions.len(),
                filled.steps,
                r.steps,
                t.elapsed().as_secs_f64() - t_fill,
                r.at_rest,
                r.rms_speed_m_s,
                r.heap.mean_deg,
                r.heap.std_deg,
                r.heap.sectors.len(),
                r.heap.height_m * 1e3
            );
            assert!(r.heap.mean_deg.is_finite(), "{:?}", r.heap);
            assert!(r.at_rest, "heap still moving at {} m/s", r.rms_speed_m_s);
            assert!(
                r.heap.sectors.len() >= 6,
                "only {} sectors fitted",
                r.heap.sectors.len()
            );
            angles.push(r.heap.mean_deg);
        }
        let n = angles.len() as f64;
        let mean = angles.iter().sum::<f64>() / n;
        let sd = (angles.iter().map(|a| (a - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
        eprintln!("Γ = {gamma}: {mean:.2}° ± {sd:.2}° over seeds {SEEDS:?}");
        // The angle of this scene at 0.5 m/s, measured over seeds 1–20: 19.4° (seed spread 4.6°) at Γ = 0 and
        // 19.2° (5.0°) at Γ = 50 000 J/m³, as the README's sweep gives at this speed (18.8–19.3° ± 0.6° at
        // R = 4 mm, D = 80 mm; Γ moves it less than the seed spread). The mean of four seeds has a standard
        // error of 5° / √4 = 2.5°: three of them around 19.3° is 12–27°.
        assert!(
            (12.0..27.0).contains(&mean),
            "Γ = {gamma}: mean angle {mean:.2}° over seeds {SEEDS:?} ({angles:?}) outside 12–27°"
        );
        stats.push((mean, sd / n.sqrt()));
    }
    // Cohesion adds a tensile bond to friction, so the heap stands at least as steep (paper's surface plot:
    // the angle rises with Γ). The comparison allows the measured noise: two standard errors of the
    // difference of the two seed means.
    let noise = 2.0 * (stats[0].1.powi(2) + stats[1].1.powi(2)).sqrt();
    assert!(
        stats[1].0 >= stats[0].0 - noise,
        "Γ = 50 000: {:.2}° < Γ = 0: {:.2}° − noise {noise:.2}°",
        stats[1].0,
        stats[0].0
    );
}

#[test]
fn a_poured_fill_reaches_the_rim_inside_the_wall_at_a_random_packing() {
    let s = LiftSpec {
        fill: FillProcedure::Poured,
        ..spec(30_000.0, 0.5, 5)
    };
    let filled = fill(&s, &mut |_| {}).unwrap();
    let (r_cyl, h) = (0.5 * s.cylinder_diameter_m, s.cylinder_height_m);
    let top = filled
        .positions
        .iter()
        .zip(&filled.radii)
        .map(|(x, r)| x[2] + r)
        .fold(0.0, f64::max);
    for (x, r) in filled.positions.iter().zip(&filled.radii) {
        // Circumscribed wall polygon: no centre beyond the inner radius (a small overlap is a contact).
        assert!(
            x[0].hypot(x[1]) + r < r_cyl * 1.02,
            "particle outside the wall at {x:?}"
        );
        assert!(x[2] - r > -0.1 * r, "particle below the floor at {x:?}");
    }
    // Trimmed at H: the top layer lies within a diameter of the rim.
    assert!(
        top <= h && top > h - 2.2 * s.radius_m,
        "fill top {top} vs H = {h}"
    );
    // Random packings of monosized spheres: loose 0.55 … close 0.64; the wall and the cut top leave gaps
    // (a boundary layer of about half a diameter at the wall of a 6-diameter cylinder), so 0.40 … 0.64.
    let phi = filled.packing_fraction(&s);
    assert!((0.40..0.64).contains(&phi), "packing fraction {phi}");
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(|| fill(&s, &mut |_| {}).unwrap());
    assert_eq!(
        one, filled,
        "poured fill not deterministic across thread counts"
    );
}
