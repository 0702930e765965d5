//! Freezing soil at rest behind the last bottom (docs/design.md §4.3) is an approximation whose effect must
//! stay below the measurement noise: the modified design at tiny fidelity on one bed, freezing on (the
//! default) and off. Each run is one realisation of a chaotic ploughing, so the two differ by their noise even
//! if freezing changed nothing; the test requires |Δ| < 3 √(SE_on² + SE_off²) for every metric that has a
//! standard error (a false alarm 0.3 % of the time per metric if freezing is harmless), that freezing did
//! freeze a sizeable part of the bed, and that it saved moving particle-steps.

use crate::small_scene;

use mbopt::objective::CATALOGUE;
use mbopt::pipeline::{run_evaluation, EvalRequest};
use mbopt::scene::soil_window::FreezeRule;
use std::path::Path;

#[test]
fn freezing_changes_no_metric_beyond_its_noise_at_tiny() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let beds = tempfile::tempdir().unwrap();
    let on = EvalRequest::from_files(&root.join("configs/modified.toml"), &[1.0], "tiny", None, 1)
        .unwrap();
    let mut off = on.clone();
    off.fidelity.freeze = Some(FreezeRule::off());
    let (a, _) = run_evaluation(&on, Some(beds.path()), &mut |_, _| {}).unwrap();
    let (b, _) = run_evaluation(&off, Some(beds.path()), &mut |_, _| {}).unwrap();
    let (ca, cb) = (&a.speeds[0].cost, &b.speeds[0].cost);
    assert_eq!(cb.frozen_particles, 0);
    assert!(
        ca.frozen_particles as f64 > 0.05 * a.particles as f64,
        "only {} of {} particles froze",
        ca.frozen_particles,
        a.particles
    );
    assert!(ca.moving_particle_steps < cb.moving_particle_steps);
    let mut checked = 0;
    for m in CATALOGUE {
        let (Some(x), Some(y)) = (m.of(&a.speeds), m.of(&b.speeds)) else {
            continue;
        };
        let (Some(ex), Some(ey)) = (m.std_error_of(&a.speeds), m.std_error_of(&b.speeds)) else {
            continue;
        };
        let se = (ex * ex + ey * ey).sqrt();
        assert!(
            (x - y).abs() < 3.0 * se,
            "{}: freezing on {x} ± {ex}, off {y} ± {ey} [{}]",
            m.key,
            m.unit
        );
        checked += 1;
    }
    assert!(checked >= 6, "only {checked} metrics had standard errors");
}

/// The soil window (admission, freezing, removal) keeps the engine's guarantee: the same bits on one
/// thread and on two. Small scene: the modified design at scale 0.15 on a 0.5 m bed, active margin 0.06 m;
/// its two-thread run is the one `plough_checkpoint.rs` resumes against.
#[test]
fn windowed_ploughing_is_bit_identical_on_one_and_two_threads() {
    use mbopt::scene::plough::run;
    let (bed, spec, b) = small_scene::windowed_reference();
    let a = small_scene::on_threads(1, || run(bed, spec, &mut |_| {}).unwrap());
    assert!(a.cost.frozen_particles > 0, "{:?}", a.cost);
    // Soil that no moving particle can reach was left out for part of the run.
    let all = bed.positions.len() as u64 * a.steps;
    assert!(a.cost.present_particle_steps < all, "{:?}", a.cost);
    assert_eq!(a.final_positions, b.final_positions);
    assert_eq!(a.cost.moving_particle_steps, b.cost.moving_particle_steps);
    for (x, y) in a.bottoms.iter().zip(&b.bottoms) {
        assert_eq!(x.force_n, y.force_n);
        assert_eq!(x.tri_archard, y.tri_archard);
    }
}
