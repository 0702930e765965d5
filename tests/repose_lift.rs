//! A tiny real cylinder lift: the heap angle is finite and physical, and cohesion does not lower it.

use mbopt::config::soil::SoilFile;
use mbopt::repose::{fill, lift, HeapFit, LiftSpec};
use std::time::Instant;

fn spec(gamma: f64, v: f64) -> LiftSpec {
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
        seed: 11,
    }
}

#[test]
fn tiny_lift_gives_a_physical_heap_and_cohesion_does_not_flatten_it() {
    let mut angles = Vec::new();
    for gamma in [0.0, 50_000.0] {
        let s = spec(gamma, 0.5);
        let t = Instant::now();
        let filled = fill(&s, &mut |_| {}).unwrap();
        let t_fill = t.elapsed().as_secs_f64();
        if gamma == 0.0 {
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
            "Γ = {gamma}: {} particles, fill {} steps {t_fill:.1} s, lift {} steps {:.1} s wall, \
             rest {} ({:.4} m/s), angle {:.2}° ± {:.2}° over {} sectors, height {:.1} mm",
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
        let a = &r.heap;
        // A heap, not a column or a flat spill: the angle of a slumped granular pile lies between the
        // 5° of a near-frictionless flow and the 60° a strongly cohesive plug can stand at.
        assert!(
            a.mean_deg.is_finite() && (5.0..60.0).contains(&a.mean_deg),
            "{a:?}"
        );
        assert!(r.at_rest, "heap still moving at {} m/s", r.rms_speed_m_s);
        assert!(
            a.sectors.len() >= 6,
            "only {} sectors fitted",
            a.sectors.len()
        );
        angles.push(a.clone());
    }
    // Cohesion adds a tensile bond to friction, so the heap stands at least as steep (paper's surface plot:
    // the angle rises with Γ). The comparison allows the measured noise: two standard errors of the
    // difference of the two sector means (std / √sectors each). Measured here: 18.1° ± 4.9° (Γ = 0) and
    // 25.3° ± 7.0° (Γ = 50 000 J/m³) over 8 sectors.
    let se = |a: &mbopt::repose::HeapAngle| a.std_deg / (a.sectors.len() as f64).sqrt();
    let noise = 2.0 * (se(&angles[0]).powi(2) + se(&angles[1]).powi(2)).sqrt();
    assert!(
        angles[1].mean_deg >= angles[0].mean_deg - noise,
        "Γ = 50 000: {:.2}° < Γ = 0: {:.2}° − noise {noise:.2}°",
        angles[1].mean_deg,
        angles[0].mean_deg
    );
}
