//! Determinism across thread counts and bit-identical checkpoint/restore (issue 3, items 5 and 6).

use mbopt::dem::{
    AxisWall, Interaction, LeverArm, MaterialTable, PairKernel, ParticleInit, RigidMotion,
    RollingModel, SimConfig, Simulation, SOIL, STEEL,
};
use mbopt::mesh::TriMesh;

/// A dense polydisperse block of paper soil (cohesion, cdt rolling) in an open box, with a tilted steel
/// plate moving through it and rotating slowly: every contact kind and the neighbour rebuild run.
fn scene(rolling: RollingModel) -> Simulation {
    scene_with(rolling, false)
}

/// [`scene`]; with `mixed`, every fifth sphere is a second soil whose pairs have other friction,
/// rolling friction and no cohesion, and one sphere is frozen.
fn scene_with(rolling: RollingModel, mixed: bool) -> Simulation {
    let hi = [0.06, 0.04, 0.06];
    let mut c = SimConfig::new(1e-5, [0.0; 3], hi);
    c.walls = AxisWall::open_box([0.0; 3], hi);
    c.rolling = rolling;
    const SOIL_B: usize = 2;
    if mixed {
        let mut m = c.materials.materials.clone();
        m.push(m[SOIL]);
        let base = *c.materials.interaction(SOIL, STEEL);
        let mut t = MaterialTable::new(m, base).unwrap();
        t.set_interaction(SOIL, SOIL, *c.materials.interaction(SOIL, SOIL))
            .unwrap();
        let other = Interaction {
            friction: 0.3,
            rolling_friction: 0.1,
            restitution: 0.4,
            cohesion_energy_density: 0.0,
        };
        t.set_interaction(SOIL, SOIL_B, other).unwrap();
        t.set_interaction(SOIL_B, SOIL_B, other).unwrap();
        c.materials = t;
    }
    let mut sim = Simulation::new(c).unwrap();
    let mut init = Vec::new();
    let mut k = 0u32;
    let h = |s: u32| ((s.wrapping_mul(2654435761) >> 8) % 10_000) as f64 / 10_000.0 - 0.5;
    for iz in 0..5 {
        for iy in 0..9 {
            for ix in 0..13 {
                k += 1;
                init.push(ParticleInit {
                    velocity: [0.2 * h(k), 0.2 * h(k + 1), 0.2 * h(k + 2)],
                    angular_velocity: [50.0 * h(k + 3), 50.0 * h(k + 4), 0.0],
                    tag: iz,
                    ..ParticleInit::at_rest(
                        [
                            0.0025 + 0.0042 * ix as f64,
                            0.0025 + 0.0042 * iy as f64,
                            0.0022 + 0.0041 * iz as f64,
                        ],
                        0.0019 + 0.0002 * (h(k + 5) + 0.5),
                        if mixed && k % 5 == 0 { SOIL_B } else { SOIL },
                    )
                });
            }
        }
    }
    sim.add_particles(&init).unwrap();
    if mixed {
        sim.set_active(40, false).unwrap();
    }
    // A 30 mm × 40 mm plate tilted 30° about y, entering the block from the −x side at 2 m/s.
    let mut plate = TriMesh::rectangle(-0.015, 0.015, 0.0, 0.04, 0.0, 6, 8);
    let (s, co) = (0.5f64, 0.75f64.sqrt());
    for v in &mut plate.vertices {
        let (x, z) = (v[0], v[2]);
        *v = [x * co - z * s - 0.0135, v[1], x * s + z * co + 0.012];
    }
    sim.add_tool(
        plate,
        STEEL,
        RigidMotion {
            velocity: [2.0, 0.0, 0.0],
            angular_velocity: [0.0, 0.5, 0.0],
            pivot: [-0.0135, 0.02, 0.012],
        },
    )
    .unwrap();
    sim
}

#[test]
fn bit_identical_on_one_and_two_threads() {
    for rolling in [RollingModel::default(), RollingModel::Epsd2] {
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| {
                let mut sim = scene(rolling);
                sim.run(600).unwrap();
                sim
            })
        };
        let (a, b) = (run(1), run(2));
        // The tool must have been touched, and the list rebuilt, for the comparison to mean something.
        assert!(a.tools()[0].tri_contact_steps.iter().sum::<u64>() > 100);
        assert!(a.rebuild_count() > 2);
        // Everything, histories and accumulators included, byte for byte.
        assert!(
            a.checkpoint() == b.checkpoint(),
            "{rolling:?}: 1- and 2-thread runs differ"
        );
    }
}

/// The lane kernel (8 contacts at a time) must do exactly the scalar law's operations on every
/// instruction set: same bits for every rolling model it serves, with mixed pair parameters in one
/// lane group and a frozen partner. (AVX-512 and AVX2 are compared where this CPU has them; a CPU
/// without them runs the baseline code under those names.)
#[test]
fn every_pair_kernel_gives_the_same_bits() {
    for rolling in [
        RollingModel::Cdt(LeverArm::ContactDistance),
        RollingModel::Cdt(LeverArm::EffectiveRadius),
        RollingModel::None,
    ] {
        let run = |kernel: PairKernel| {
            let mut sim = scene_with(rolling, true);
            sim.set_pair_kernel(kernel);
            sim.run(400).unwrap();
            sim
        };
        let lanes = run(PairKernel::Lanes);
        assert!(lanes.rebuild_count() > 1 && lanes.pair_count() > 500);
        let e = lanes.kinetic_energy();
        assert!(e > 0.0 && e.is_finite());
        let want = lanes.checkpoint();
        for other in [
            PairKernel::LanesAvx2,
            PairKernel::LanesBaseline,
            PairKernel::Scalar,
        ] {
            assert!(
                run(other).checkpoint() == want,
                "{rolling:?}: {other:?} differs from the widest lanes"
            );
        }
    }
}

/// `run` fuses each step's final half kick with the next step's half kick and drift; it must
/// leave exactly the state of as many single `step` calls, with every contact kind, rebuilds, a
/// frozen sphere and both rolling models, and show `run_observed`'s observer each step's tool force.
#[test]
fn fused_run_equals_single_steps() {
    for rolling in [RollingModel::default(), RollingModel::Epsd2] {
        let mut fused = scene_with(rolling, true);
        let mut seen = Vec::new();
        fused
            .run_observed(350, |tools| seen.push(tools[0].force))
            .unwrap();
        fused.run(1).unwrap();
        fused.run(49).unwrap();
        let mut single = scene_with(rolling, true);
        let mut want = Vec::new();
        for _ in 0..350 {
            single.step().unwrap();
            want.push(single.tools()[0].force);
        }
        for _ in 0..50 {
            single.step().unwrap();
        }
        assert!(single.rebuild_count() > 1);
        assert!(want.iter().filter(|f| f[0] != 0.0).count() > 100);
        assert_eq!(seen, want, "{rolling:?}: observed tool forces differ");
        assert!(
            fused.checkpoint() == single.checkpoint(),
            "{rolling:?}: fused run differs from single steps"
        );
    }
}

#[test]
fn checkpoint_restore_continues_bit_identically() {
    let mut a = scene(RollingModel::Epsd2);
    a.run(300).unwrap();
    let bytes = a.checkpoint();
    let mut b = Simulation::restore(&bytes).unwrap();
    assert!(
        b.checkpoint() == bytes,
        "restore → checkpoint must round-trip"
    );
    a.run(300).unwrap();
    b.run(300).unwrap();
    assert!(
        a.checkpoint() == b.checkpoint(),
        "continuation after restore differs"
    );
    assert_eq!(a.snapshot(), b.snapshot());
    let tool = &a.tools()[0];
    assert!(tool.tri_archard.iter().sum::<f64>() > 0.0);
    // Corrupted input is a typed error, not a panic.
    assert!(Simulation::restore(&bytes[..bytes.len() / 2]).is_err());
    assert!(Simulation::restore(b"not a checkpoint").is_err());
}

#[test]
fn inactive_particles_are_fixed_partners() {
    // Freeze the bottom layer: it must not move at all, while the layers above still rest on it.
    let mut sim = scene(RollingModel::default());
    for id in 0..(13 * 9) as u32 {
        let k = sim.index_of(id).unwrap();
        if sim.particles().tag[k] == 0 {
            sim.set_active(id, false).unwrap();
        }
    }
    let before: Vec<[f64; 3]> = (0..117u32)
        .map(|id| sim.particles().position[sim.index_of(id).unwrap()])
        .collect();
    sim.run(300).unwrap();
    for id in 0..117u32 {
        let k = sim.index_of(id).unwrap();
        assert_eq!(sim.particles().position[k], before[id as usize]);
        assert_eq!(sim.particles().velocity[k], [0.0; 3]);
    }
    // Layer 1 sits on the frozen layer: no particle of it fell through (centre above one diameter).
    let p = sim.particles();
    for k in 0..p.len() {
        if p.tag[k] == 1 {
            assert!(
                p.position[k][2] > 0.0035,
                "layer-1 particle fell to {}",
                p.position[k][2]
            );
        }
    }
}
