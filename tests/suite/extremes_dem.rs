//! Stability at the extremes (issue 7, item 4, engine part): each physical and numerical parameter pushed to the
//! ends of its allowed range on a small cohesive bed ploughed by a moving share. Every in-range value must run
//! and stay bounded (no NaN, kinetic energy below the work the share can do, overlaps below the engine's
//! guard); a time step above the stable limit is refused before the first step with the limit in the message. A rigid tool
//! that crushes soil against the rigid floor (an overhanging plate whose edge runs 1.25 diameters above the
//! floor, μ = 1) is stopped by the overlap guard with a typed error naming the step and both particles — never a
//! panic, a NaN or a silent continuation.

use mbopt::dem::{
    rayleigh_time, AxisWall, DemError, Interaction, Material, MaterialTable, ParticleInit,
    RigidMotion, RollingModel, SimConfig, Simulation, SOIL, STEEL,
};
use mbopt::mesh::TriMesh;

#[derive(Clone, Copy, Debug)]
struct Case {
    e_soil: f64,
    restitution: f64,
    friction: f64,
    rolling: f64,
    cohesion: f64,
    speed: f64,
    radius: f64,
    dt_factor: f64,
}

const BASE: Case = Case {
    e_soil: 1e8,
    restitution: 0.5,
    friction: 0.5,
    rolling: 0.2,
    cohesion: 30_000.0,
    speed: 1.0,
    radius: 0.005,
    dt_factor: 0.2,
};

/// The tool of the scene.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Plate {
    /// A share: the lower edge leads, 4.5 R above the floor (under the top layer), the surface rises behind it
    /// at 45° so the cut soil rides up.
    Share,
    /// An overhanging plate: the lower edge trails 2.5 R above the floor and the plate leans forward at 45°, so
    /// it pushes the middle layer down onto the bottom one (a crushing jam when nothing can slide).
    Crusher,
}

/// Outcome: Ok(max kinetic energy per unit mass seen) or the engine's error.
fn run(c: Case) -> Result<f64, DemError> {
    run_with(c, Plate::Share)
}

fn run_with(c: Case, tool: Plate) -> Result<f64, DemError> {
    let soil = Material {
        density: 2600.0,
        youngs_modulus: c.e_soil,
        poisson_ratio: 0.3,
    };
    let steel = Material {
        density: 7850.0,
        youngs_modulus: 205.4e9,
        poisson_ratio: 0.3,
    };
    let it = Interaction {
        restitution: c.restitution,
        friction: c.friction,
        rolling_friction: c.rolling,
        cohesion_energy_density: c.cohesion,
    };
    let mut table = MaterialTable::new(vec![soil, steel], it)?;
    table.set_interaction(
        SOIL,
        STEEL,
        Interaction {
            cohesion_energy_density: 0.0,
            ..it
        },
    )?;
    let r = c.radius;
    let tr = rayleigh_time(r, soil.density, soil.shear_modulus(), 0.3);
    let (w, l) = (16.0 * r, 40.0 * r);
    let mut cfg = SimConfig::new(
        c.dt_factor * tr,
        [-0.1, -0.5, -0.01],
        [w + 0.1, l + 0.5, 0.5],
    );
    cfg.materials = table;
    cfg.rolling = RollingModel::default();
    cfg.walls = AxisWall::open_box([0.0, 0.0, 0.0], [w, l, 0.0]);
    let mut sim = Simulation::new(cfg)?;
    // Three loose layers on a lattice, then a plate half the bed width wide sweeping through them.
    let a = 2.05 * r;
    let mut ps = Vec::new();
    for k in 0..3 {
        for j in 0..((l - 2.0 * r) / a) as usize {
            for i in 0..((w - 2.0 * r) / a) as usize {
                let x = [
                    1.1 * r + i as f64 * a,
                    1.1 * r + j as f64 * a,
                    1.05 * r + k as f64 * a,
                ];
                ps.push(ParticleInit::at_rest(x, r, SOIL));
            }
        }
    }
    sim.add_particles(&ps)?;
    let plate = TriMesh::rectangle(0.25 * w, 0.75 * w, 0.0, 3.0 * r, 0.0, 2, 2);
    // Stand the plate up at 45° to the travel: share (x, y, 0) → (x, −R − y, 4.5 R + y) (edge ahead, top
    // behind); crusher (x, y, 0) → (x, −4 R + y, 2.5 R + y) (top ahead of the edge).
    let plate = TriMesh {
        vertices: plate
            .vertices
            .iter()
            .map(|v| match tool {
                Plate::Share => [v[0], -r - v[1], 4.5 * r + v[1]],
                Plate::Crusher => [v[0], -4.0 * r + v[1], 2.5 * r + v[1]],
            })
            .collect(),
        triangles: plate.triangles,
    };
    sim.add_tool(
        plate,
        STEEL,
        RigidMotion {
            velocity: [0.0, c.speed, 0.0],
            ..RigidMotion::default()
        },
    )?;
    let mass: f64 = sim.particles().mass.iter().sum();
    let travel = 0.5 * l;
    let steps = ((travel / c.speed / sim.config().dt) as u64).min(40_000);
    let mut ke_max = 0.0f64;
    for s in 0..steps {
        sim.step()?;
        if s % 100 == 0 {
            let ke = sim.kinetic_energy();
            assert!(ke.is_finite(), "{c:?}: kinetic energy {ke} at step {s}");
            ke_max = ke_max.max(ke / mass);
        }
    }
    Ok(ke_max)
}

/// Bounded: the soil cannot gain more specific kinetic energy than a few times what the share imposes
/// (½ (2v)² for a particle thrown at twice the share speed) plus free fall from the top of the bed. An
/// in-range case must run: a refusal is a failure like a blow-up.
fn check(c: Case) {
    match run(c) {
        Ok(ke) => {
            let bound = 4.0 * 0.5 * (2.0 * c.speed).powi(2) + 9.81 * 0.5;
            assert!(ke < bound, "{c:?}: specific KE {ke} J/kg above {bound}");
        }
        Err(e) => panic!("{c:?}: in-range parameters refused or blew up: {e}"),
    }
}

/// Above the stable limit: refused before the first step with `TimeStepTooLarge`, the limit and its
/// criterion (`reason`) named.
fn refused(c: Case, reason: &str) {
    match run(c) {
        Err(e @ DemError::TimeStepTooLarge { dt, limit, .. }) => {
            assert!(dt > limit, "{c:?}: dt {dt} ≤ limit {limit}");
            let msg = e.to_string();
            assert!(
                msg.contains("stable limit") && msg.contains(reason),
                "{c:?}: unclear refusal: {msg}"
            );
        }
        other => panic!("{c:?}: dt above the stable limit accepted: {other:?}"),
    }
}

#[test]
fn contact_parameters_at_the_ends_of_their_ranges() {
    for e in [0.05, 1.0] {
        check(Case {
            restitution: e,
            ..BASE
        });
    }
    for mu in [0.0, 1.0] {
        check(Case {
            friction: mu,
            ..BASE
        });
        check(Case {
            rolling: mu,
            ..BASE
        });
    }
    for g in [0.0, 1e5] {
        check(Case {
            cohesion: g,
            ..BASE
        });
    }
}

#[test]
fn stiffness_speed_size_and_time_step_at_the_ends_of_their_ranges() {
    // The stable step is min(0.4 T_R, T_h(5 m/s) / 8) (README "Allowed ranges"); the Hertz term binds for
    // soft soil: against the steel share it is 0.147 T_R at E = 1e6 Pa, 0.233 T_R at 1e8 and 0.294 T_R at
    // 1e9, whatever R (T_h and T_R both scale with R). So each stiffness runs at a step it allows.
    check(Case {
        e_soil: 1e6,
        dt_factor: 0.12,
        ..BASE
    });
    check(Case {
        e_soil: 1e9,
        ..BASE
    });
    for v in [0.1, 3.0] {
        check(Case { speed: v, ..BASE });
    }
    for r in [0.003, 0.01] {
        check(Case { radius: r, ..BASE });
    }
    // dt from 0.05 T_R to just below the limit at E = 1e8 Pa.
    for f in [0.05, 0.23] {
        check(Case {
            dt_factor: f,
            ..BASE
        });
    }
    // Above the limit the engine refuses, naming it: the Hertz criterion for soft soil and for 0.4 T_R at
    // E = 1e8, the Rayleigh fraction for 0.9 T_R.
    refused(
        Case {
            e_soil: 1e6,
            ..BASE
        },
        "Hertz contact time",
    );
    refused(
        Case {
            dt_factor: 0.4,
            ..BASE
        },
        "Hertz contact time",
    );
    refused(
        Case {
            e_soil: 1e11,
            dt_factor: 0.9,
            ..BASE
        },
        "Rayleigh time",
    );
}

/// A crushing jam (rigid overhanging plate, rigid floor, μ = 1: nothing can slide out of the wedge) is what the
/// overlap guard is for: the run stops with `OverlapBlowUp` naming the step and both particles.
#[test]
fn crushing_jam_is_stopped_by_the_overlap_guard() {
    let c = Case {
        friction: 1.0,
        ..BASE
    };
    match run_with(c, Plate::Crusher) {
        Err(e @ DemError::OverlapBlowUp { .. }) => {
            let msg = e.to_string();
            assert!(
                msg.contains("step") && msg.matches("particle id").count() == 2,
                "{msg}"
            );
        }
        other => panic!("crushing jam not stopped by the overlap guard: {other:?}"),
    }
    // The same plate with frictionless soil lets the wedge slide apart: bounded.
    let free = run_with(
        Case {
            friction: 0.0,
            ..BASE
        },
        Plate::Crusher,
    );
    assert!(free.is_ok(), "{free:?}");
}
