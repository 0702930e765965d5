//! Verification of the DEM engine against theory (issue 3, item 7). Small systems, each well under 10 s
//! in the dev profile; every tolerance is justified where it is asserted.

use mbopt::dem::{
    hertz_contact_time, AxisWall, DemError, Interaction, LeverArm, Material, MaterialTable,
    ParticleInit, RigidMotion, RollingModel, SimConfig, Simulation,
};
use mbopt::mesh::TriMesh;
use std::f64::consts::PI;

const R: f64 = 0.002;

fn soil() -> Material {
    Material {
        density: 2600.0,
        youngs_modulus: 1e8,
        poisson_ratio: 0.3,
    }
}
fn steel() -> Material {
    Material {
        density: 7850.0,
        youngs_modulus: 205.4e9,
        poisson_ratio: 0.3,
    }
}
fn inter(e: f64, mu: f64, mur: f64, coh: f64) -> Interaction {
    Interaction {
        restitution: e,
        friction: mu,
        rolling_friction: mur,
        cohesion_energy_density: coh,
    }
}
/// Soil (0) and steel (1), every pair with the same interaction.
fn table(it: Interaction) -> MaterialTable {
    MaterialTable::new(vec![soil(), steel()], it).unwrap()
}
fn mass(r: f64) -> f64 {
    2600.0 * 4.0 / 3.0 * PI * r * r * r
}
fn estar(a: &Material, b: &Material) -> f64 {
    1.0 / ((1.0 - a.poisson_ratio.powi(2)) / a.youngs_modulus
        + (1.0 - b.poisson_ratio.powi(2)) / b.youngs_modulus)
}
fn moving(pos: [f64; 3], vel: [f64; 3]) -> ParticleInit {
    ParticleInit {
        velocity: vel,
        ..ParticleInit::at_rest(pos, R, 0)
    }
}
fn cfg(dt: f64, lo: [f64; 3], hi: [f64; 3], it: Interaction, g: [f64; 3]) -> SimConfig {
    let mut c = SimConfig::new(dt, lo, hi);
    c.materials = table(it);
    c.gravity = g;
    c.rolling = RollingModel::None;
    c
}

/// Two equal spheres, head-on at relative speed `v`: (contact duration, max overlap, restitution).
fn binary_impact(e: f64, v: f64, dt: f64) -> (f64, f64, f64) {
    let c = cfg(dt, [-0.01; 3], [0.01; 3], inter(e, 0.0, 0.0, 0.0), [0.0; 3]);
    let mut sim = Simulation::new(c).unwrap();
    sim.add_particles(&[
        moving([-R - 1e-5, 0.0, 0.0], [0.5 * v, 0.0, 0.0]),
        moving([R + 1e-5, 0.0, 0.0], [-0.5 * v, 0.0, 0.0]),
    ])
    .unwrap();
    let (mut steps_in_contact, mut dmax) = (0u32, 0.0f64);
    let mut was = false;
    for _ in 0..100_000 {
        sim.step().unwrap();
        let p = sim.particles();
        let (a, b) = (sim.index_of(0).unwrap(), sim.index_of(1).unwrap());
        let d = 2.0 * R - (p.position[b][0] - p.position[a][0]);
        if d > 0.0 {
            steps_in_contact += 1;
            dmax = dmax.max(d);
            was = true;
        } else if was {
            break;
        }
    }
    let p = sim.particles();
    let (a, b) = (sim.index_of(0).unwrap(), sim.index_of(1).unwrap());
    let vrel = p.velocity[b][0] - p.velocity[a][0];
    (steps_in_contact as f64 * dt, dmax, vrel / v)
}

#[test]
fn binary_hertz_impact_duration_and_overlap() {
    // Elastic (e = 1) head-on impact at 1 m/s: duration vs Hertz T_h = 2.87 (m*²/(R* E*² v))^(1/5) and
    // peak overlap vs δmax = (15 m* v² / (16 E* sqrt(R*)))^(2/5) (Johnson 1985 §11.4).
    let v = 1.0;
    let (m_eff, r_eff, e_s) = (0.5 * mass(R), 0.5 * R, estar(&soil(), &soil()));
    let th = hertz_contact_time(m_eff, r_eff, e_s, v);
    let dt = th / 500.0;
    let (tc, dmax, cor) = binary_impact(1.0, v, dt);
    // Duration is counted in whole steps (±2 dt = 0.4 %) and 2.87 is the 3-digit rounding of 2.868
    // (0.07 %): 1 % bounds both.
    assert!(
        (tc / th - 1.0).abs() < 0.01,
        "contact time {tc:e} vs Hertz {th:e}"
    );
    let dth = (15.0 * m_eff * v * v / (16.0 * e_s * r_eff.sqrt())).powf(0.4);
    // Peak overlap sampled once per step near the turning point: error O((dt/T)²) ≪ 0.1 %.
    assert!(
        (dmax / dth - 1.0).abs() < 1e-3,
        "max overlap {dmax:e} vs {dth:e}"
    );
    // No damping: velocity Verlet returns the impact speed to O(dt²) (0.1 %).
    assert!((cor - 1.0).abs() < 1e-3, "elastic restitution {cor}");
}

#[test]
fn binary_impact_restitution_matches_input() {
    // The damping β = ln e / sqrt(ln²e + π²) with Fd = −2 sqrt(5/6) β sqrt(Sn m*) vn is the EDEM/LIGGGHTS
    // Hertz law; its restitution is velocity independent and reproduces the input e closely over
    // e = 0.1 … 0.9 (Thornton et al. 2013; Antypov & Elliott 2011). Measured here: within 7e-4.
    let (m_eff, r_eff, e_s) = (0.5 * mass(R), 0.5 * R, estar(&soil(), &soil()));
    let mut out = Vec::new();
    for &e in &[0.1, 0.3, 0.5, 0.7, 0.9] {
        let mut cors = Vec::new();
        for &v in &[0.2, 2.0] {
            let dt = hertz_contact_time(m_eff, r_eff, e_s, v) / 400.0;
            let (_, _, cor) = binary_impact(e, v, dt);
            cors.push(cor);
        }
        out.push((e, cors[0], cors[1]));
    }
    for &(e, c0, c1) in &out {
        // Velocity independence: the Hertz dashpot scales exactly with the impact speed (0.2 %: time
        // discretisation at 400 steps per contact).
        assert!(
            (c0 - c1).abs() < 2e-3,
            "e = {e}: {c0} at 0.2 m/s vs {c1} at 2 m/s; all {out:?}"
        );
        // Value: 0.005 absolute covers the model's residual bias and the 400-step discretisation.
        assert!(
            (c0 - e).abs() < 0.005,
            "e = {e}: measured {c0}; all {out:?}"
        );
    }
}

/// Rebound of a sphere of radius R hitting something along `dir` at 1 m/s with e = 0.5, μ = 0.5:
/// (rebound speed along −dir, peak contact force). `setup` adds the target.
fn rebound(
    start: [f64; 3],
    dir: [f64; 3],
    setup: impl FnOnce(&mut SimConfig) -> Option<TriMesh>,
) -> (f64, f64) {
    let mut c = cfg(
        2e-7,
        [-0.05; 3],
        [0.05; 3],
        inter(0.5, 0.5, 0.2, 0.0),
        [0.0; 3],
    );
    c.rolling = RollingModel::Cdt(LeverArm::ContactDistance);
    let mesh = setup(&mut c);
    let mut sim = Simulation::new(c).unwrap();
    if let Some(m) = mesh {
        sim.add_tool(m, 1, RigidMotion::default()).unwrap();
    }
    sim.add_particles(&[moving(start, dir)]).unwrap();
    let mut dmax: f64 = 0.0;
    let mut touched = false;
    for _ in 0..20_000 {
        sim.step().unwrap();
        let f = sim.particles().force[0];
        let fmag = (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt();
        if fmag > 0.0 {
            touched = true;
            dmax = dmax.max(fmag);
        } else if touched {
            break;
        }
    }
    let v = sim.particles().velocity[0];
    (-(v[0] * dir[0] + v[1] * dir[1] + v[2] * dir[2]), dmax)
}

#[test]
fn wall_face_edge_vertex_rebound_the_same() {
    // The same contact law with R* = R, m* = m and the same E* (soil–steel) must give the same rebound
    // and the same peak force whether the target is a box wall, a face, an interior edge or vertex of a
    // flat mesh (one contact, not two or six), a free edge or a free corner. What may differ is the phase
    // of the first touch within a step (the start gap is rounded differently), which moves the Verlet
    // error O((dt/T_h)²) ≈ 4e-6: tolerance 2e-5. A doubled contact would change the peak force by 60 %.
    let gap = 1e-5;
    let down = [0.0, 0.0, -1.0];
    let plate = || TriMesh::rectangle(-0.02, 0.02, -0.02, 0.02, 0.0, 4, 4);
    let wall = rebound([0.0, 0.0, R + gap], down, |c| {
        c.walls = vec![AxisWall::new(2, 0.0, true)];
        c.wall_material = 1;
        None
    });
    let cases = [
        ("face", [0.003, 0.001, R + gap], down),
        ("interior edge", [0.005, 0.0, R + gap], down),
        ("interior vertex", [0.0, 0.0, R + gap], down),
        ("diagonal edge", [0.005, 0.005, R + gap], down),
        ("free edge", [0.02 + R + gap, 0.003, 0.0], [-1.0, 0.0, 0.0]),
        (
            "free corner",
            [
                0.02 + (R + gap) / 2f64.sqrt(),
                0.02 + (R + gap) / 2f64.sqrt(),
                0.0,
            ],
            [-1.0 / 2f64.sqrt(), -1.0 / 2f64.sqrt(), 0.0],
        ),
    ];
    assert!((wall.0 - 0.5).abs() < 0.01, "wall rebound {}", wall.0);
    for (name, start, dir) in cases {
        let r = rebound(start, dir, |_| Some(plate()));
        assert!(
            (r.0 / wall.0 - 1.0).abs() < 2e-5,
            "{name}: rebound {} vs wall {}",
            r.0,
            wall.0
        );
        assert!(
            (r.1 / wall.1 - 1.0).abs() < 2e-5,
            "{name}: peak force {} vs wall {}",
            r.1,
            wall.1
        );
    }
}

/// A sphere resting on the floor (wall or tool plate) at its static Hertz overlap.
fn resting(
    v0: [f64; 3],
    w0: [f64; 3],
    it: Interaction,
    rolling: RollingModel,
    on_mesh: bool,
) -> Simulation {
    let g = 9.81;
    let m = mass(R);
    let e_s = estar(&soil(), &steel());
    let d0 = (3.0 * m * g / (4.0 * e_s * R.sqrt())).powf(2.0 / 3.0);
    let mut c = cfg(
        1e-5,
        [-0.5, -0.1, -0.01],
        [0.5, 0.1, 0.05],
        it,
        [0.0, 0.0, -g],
    );
    c.rolling = rolling;
    if !on_mesh {
        c.walls = vec![AxisWall::new(2, 0.0, true)];
        c.wall_material = 1;
    }
    let mut sim = Simulation::new(c).unwrap();
    if on_mesh {
        sim.add_tool(
            TriMesh::rectangle(-0.5, 0.5, -0.1, 0.1, 0.0, 20, 4),
            1,
            RigidMotion::default(),
        )
        .unwrap();
    }
    sim.add_particles(&[ParticleInit {
        velocity: v0,
        angular_velocity: w0,
        ..ParticleInit::at_rest([0.0, 0.0, R - d0], R, 0)
    }])
    .unwrap();
    sim
}

#[test]
fn sliding_friction_decelerates_at_mu_g_and_wears_the_tool() {
    // A sphere launched without spin slides with deceleration μg until it rolls at 5/7 v0 (t* = 2v0/(7μg)).
    // On a tool plate the Archard sum Σ Fn|Δs| = mg × slip distance = m v0² / (7μ).
    let (mu, g, v0) = (0.5, 9.81, 0.5);
    for on_mesh in [false, true] {
        let mut sim = resting(
            [v0, 0.0, 0.0],
            [0.0; 3],
            inter(0.5, mu, 0.0, 0.0),
            RollingModel::None,
            on_mesh,
        );
        let t1 = 0.01;
        sim.run((t1 / 1e-5) as u64).unwrap();
        let v1 = sim.particles().velocity[0][0];
        let a = (v0 - v1) / t1;
        // Fn = mg to the static-overlap precision (no bouncing: started at rest at δ0) → 0.5 %.
        assert!(
            (a / (mu * g) - 1.0).abs() < 5e-3,
            "mesh {on_mesh}: deceleration {a} vs μg {}",
            mu * g
        );
        if on_mesh {
            // Soil on tool during slip: friction pushes the plate along +x (μmg), weight presses it down.
            let f = sim.tools()[0].force;
            let mg = mass(R) * g;
            assert!(
                (f[0] / (mu * mg) - 1.0).abs() < 5e-3 && (f[2] / -mg - 1.0).abs() < 5e-3,
                "{f:?}"
            );
            // Torque about the (static) pivot at the origin: (q − 0) × F with q = (x, 0, 0) the contact point.
            let (t, x) = (sim.tools()[0].torque, sim.particles().position[0][0]);
            assert!(
                (t[1] - x * (-f[2])).abs() < 1e-3 * mg * x && t[0].abs() < 1e-12,
                "{t:?}"
            );
        }
        sim.run((0.05 / 1e-5) as u64).unwrap();
        let v2 = sim.particles().velocity[0][0];
        // Rolling speed 5/7 v0 (angular momentum about the contact point is conserved): 0.5 %.
        assert!(
            (v2 / (5.0 / 7.0 * v0) - 1.0).abs() < 5e-3,
            "mesh {on_mesh}: rolling speed {v2}"
        );
        if on_mesh {
            let w: f64 = sim.tools()[0].tri_archard.iter().sum();
            let want = mass(R) * v0 * v0 / (7.0 * mu);
            // Slip distance integrates a linear slip velocity; Fn = mg ± 0.5 %: 1 %.
            assert!((w / want - 1.0).abs() < 1e-2, "Archard {w:e} vs {want:e}");
        }
    }
}

#[test]
fn rolling_friction_decay_under_both_models() {
    // Rolling without slip under a resisting torque M = μr Fn L: a = 5 M / (7 m R) → for L = R (wall R* and
    // to δ/R ≈ 1e-3 the contact distance) a = 5/7 μr g; the sphere stops at t = v0/a.
    let (mur, g, v0) = (0.2, 9.81, 0.1);
    let a_th = 5.0 / 7.0 * mur * g;
    for model in [
        RollingModel::Cdt(LeverArm::ContactDistance),
        RollingModel::Cdt(LeverArm::EffectiveRadius),
        RollingModel::Epsd2,
    ] {
        let mut sim = resting(
            [v0, 0.0, 0.0],
            [0.0, v0 / R, 0.0],
            inter(0.5, 0.5, mur, 0.0),
            model,
            false,
        );
        let t1 = 0.03;
        sim.run((t1 / 1e-5) as u64).unwrap();
        let v1 = sim.particles().velocity[0][0];
        let a = (v0 - v1) / t1;
        // Lever R − δ/2 vs R (δ/R ~ 1e-4) and the epsd2 spring's initial loading (~kr⁻¹ μr Fn R, a few
        // steps): 1 %.
        assert!(
            (a / a_th - 1.0).abs() < 1e-2,
            "{model:?}: deceleration {a} vs {a_th}"
        );
        sim.run((0.1 / 1e-5) as u64).unwrap();
        let p = sim.particles();
        let (v, w) = (p.velocity[0][0], p.angular_velocity[0][1]);
        // Stopped (t_stop = v0/a = 0.073 s): cdt chatters at the Δω = μr Fn L dt / I level, the epsd2
        // spring holds the sphere still.
        let tol = if model == RollingModel::Epsd2 {
            1e-6
        } else {
            1e-3
        };
        assert!(
            v.abs() < tol && (w * R).abs() < tol,
            "{model:?}: still moving v = {v}, ωR = {}",
            w * R
        );
    }
}

/// Elastic energy of all contacts (pairs and walls) of a frictionless, undamped sphere set.
fn elastic_energy(sim: &Simulation, e_pp: f64, e_pw: f64, walls: &[AxisWall]) -> f64 {
    let p = sim.particles();
    let mut u = 0.0;
    let hz = |e: f64, r: f64, d: f64| 8.0 / 15.0 * e * r.sqrt() * d.powf(2.5);
    for a in 0..p.len() {
        for b in a + 1..p.len() {
            let d = p.radius[a] + p.radius[b]
                - ((0..3)
                    .map(|k| (p.position[b][k] - p.position[a][k]).powi(2))
                    .sum::<f64>())
                .sqrt();
            if d > 0.0 {
                u += hz(
                    e_pp,
                    p.radius[a] * p.radius[b] / (p.radius[a] + p.radius[b]),
                    d,
                );
            }
        }
        for w in walls {
            let d = p.radius[a] - w.distance(p.position[a]);
            if d > 0.0 {
                u += hz(e_pw, p.radius[a], d);
            }
        }
    }
    u
}

#[test]
fn energy_is_conserved_without_damping_and_friction() {
    // e = 1, μ = 0, μr = 0: kinetic + gravitational + Hertz elastic energy is constant. Velocity Verlet
    // keeps it to O((dt/T_h)²) with bounded drift; dt = T_R/20 at 2 m/s gives T_h/dt ≈ 60 → 1e-3.
    let lo = [0.0; 3];
    let hi = [0.02, 0.02, 0.04];
    let walls = vec![
        AxisWall::new(0, 0.0, true),
        AxisWall::new(0, 0.02, false),
        AxisWall::new(1, 0.0, true),
        AxisWall::new(1, 0.02, false),
        AxisWall::new(2, 0.0, true),
        AxisWall::new(2, 0.04, false),
    ];
    let g = 9.81;
    let mut c = cfg(2e-6, lo, hi, inter(1.0, 0.0, 0.0, 0.0), [0.0, 0.0, -g]);
    c.walls = walls.clone();
    c.wall_material = 1;
    let mut sim = Simulation::new(c).unwrap();
    let mut init = Vec::new();
    let mut k = 0u32;
    for ix in 0..3 {
        for iy in 0..3 {
            for iz in 0..4 {
                k += 1;
                let h = |s: u32| ((s.wrapping_mul(2654435761) >> 8) % 1000) as f64 / 1000.0 - 0.5;
                init.push(ParticleInit {
                    velocity: [2.0 * h(k), 2.0 * h(k + 100), 2.0 * h(k + 200)],
                    radius: R * (0.9 + 0.2 * (h(k + 300) + 0.5)),
                    ..ParticleInit::at_rest(
                        [
                            0.004 + 0.006 * ix as f64,
                            0.004 + 0.006 * iy as f64,
                            0.004 + 0.008 * iz as f64,
                        ],
                        R,
                        0,
                    )
                });
            }
        }
    }
    sim.add_particles(&init).unwrap();
    let (e_pp, e_pw) = (estar(&soil(), &soil()), estar(&soil(), &steel()));
    let total = |s: &Simulation| {
        let p = s.particles();
        let pe: f64 = (0..p.len()).map(|k| p.mass[k] * g * p.position[k][2]).sum();
        s.kinetic_energy() + pe + elastic_energy(s, e_pp, e_pw, &walls)
    };
    let e0 = total(&sim);
    let ke0 = sim.kinetic_energy();
    let mut worst: f64 = 0.0;
    for _ in 0..50 {
        sim.run(200).unwrap();
        worst = worst.max((total(&sim) - e0).abs());
    }
    assert!(
        sim.rebuild_count() > 1,
        "the scene should exercise neighbour rebuilds"
    );
    assert!(
        worst / ke0 < 1e-3,
        "energy error {worst:e} J vs kinetic {ke0:e} J"
    );
}

#[test]
fn cohesive_pull_off_from_a_ceiling() {
    // sjkr on a wall: attraction Γ π (R² − r²) = Γ π (2Rδ − δ²) against Hertz 4/3 E* sqrt(R) δ^1.5.
    // A sphere hanging under a ceiling holds if its weight is below the maximum net attraction F_max and
    // then sits at the stable overlap where the net attraction equals its weight; above F_max it drops.
    let gam = 2.5e6;
    let e_s = estar(&soil(), &steel());
    let f = |d: f64| gam * PI * (2.0 * R * d - d * d) - 4.0 / 3.0 * e_s * R.sqrt() * d.powf(1.5);
    let df = |d: f64| gam * PI * (2.0 * R - 2.0 * d) - 2.0 * e_s * R.sqrt() * d.sqrt();
    let bisect = |g: &dyn Fn(f64) -> f64, mut a: f64, mut b: f64| {
        for _ in 0..200 {
            let m = 0.5 * (a + b);
            if (g(a) > 0.0) == (g(m) > 0.0) {
                a = m
            } else {
                b = m
            }
        }
        0.5 * (a + b)
    };
    let d_star = bisect(&df, 1e-12, 0.5 * R);
    let f_max = f(d_star);
    let d_zero = bisect(&f, d_star, 0.5 * R);
    let m = mass(R);
    let run = |weight: f64, d_start: f64| {
        let g = weight / m;
        let mut c = cfg(
            2e-7,
            [-0.01, -0.01, -0.2],
            [0.01, 0.01, 0.0],
            inter(0.5, 0.5, 0.0, gam),
            [0.0, 0.0, -g],
        );
        c.walls = vec![AxisWall::new(2, 0.0, false)];
        c.wall_material = 1;
        let mut sim = Simulation::new(c).unwrap();
        sim.add_particles(&[ParticleInit::at_rest([0.0, 0.0, -(R - d_start)], R, 0)])
            .unwrap();
        sim.run(20_000).unwrap();
        R + sim.particles().position[0][2]
    };
    // Holding at 0.7 F_max, started 5 % off the equilibrium: settles to it (e = 0.5 damps in a few
    // oscillations); 1 % on the overlap covers the residual oscillation.
    let w = 0.7 * f_max;
    let d_eq = bisect(&|d| f(d) - w, d_star, d_zero);
    let d = run(w, 1.05 * d_eq);
    assert!(
        (d / d_eq - 1.0).abs() < 1e-2,
        "hanging overlap {d:e} vs {d_eq:e}"
    );
    // 1.3 F_max from the point of strongest attraction: it must leave the ceiling (overlap < 0).
    let d = run(1.3 * f_max, d_star);
    assert!(d < -1e-4, "should have dropped, overlap {d:e}");
}

#[test]
fn refuses_unstable_dt_and_reports_blow_ups() {
    // dt above the limit: refused, and the message carries the limit.
    let mut sim = Simulation::new(cfg(
        1e-4,
        [-0.1; 3],
        [0.1; 3],
        inter(0.5, 0.5, 0.2, 0.0),
        [0.0; 3],
    ))
    .unwrap();
    let err = sim
        .add_particles(&[ParticleInit::at_rest([0.0; 3], R, 0)])
        .unwrap_err();
    match &err {
        DemError::TimeStepTooLarge { dt, limit, .. } => {
            assert_eq!(*dt, 1e-4);
            assert!(*limit < 1e-4 && *limit > 1e-6);
            assert!(err.to_string().contains(&format!("{limit:.6e}")));
        }
        e => panic!("wrong error {e:?}"),
    }
    // Two spheres placed deeply overlapping: the overlap check names the step and both particles.
    let mut sim = Simulation::new(cfg(
        1e-6,
        [-0.1; 3],
        [0.1; 3],
        inter(0.5, 0.5, 0.2, 0.0),
        [0.0; 3],
    ))
    .unwrap();
    sim.add_particles(&[
        ParticleInit::at_rest([0.0; 3], R, 0),
        ParticleInit::at_rest([R, 0.0, 0.0], R, 0),
    ])
    .unwrap();
    match sim.step().unwrap_err() {
        DemError::OverlapBlowUp {
            step, id, partner, ..
        } => {
            assert_eq!((step, id), (1, 0));
            assert_eq!(partner, "particle id 1");
        }
        e => panic!("wrong error {e:?}"),
    }
    // A particle flying out of the domain.
    let mut sim = Simulation::new(cfg(
        1e-5,
        [-0.01; 3],
        [0.01; 3],
        inter(0.5, 0.5, 0.2, 0.0),
        [0.0; 3],
    ))
    .unwrap();
    sim.add_particles(&[moving([0.0; 3], [5.0, 0.0, 0.0])])
        .unwrap();
    match sim.run(1000).unwrap_err() {
        DemError::LeftDomain { step, id, .. } => assert_eq!((step, id), (201, 0)),
        e => panic!("wrong error {e:?}"),
    }
    // Bad inputs are typed errors, not panics.
    assert!(matches!(
        Simulation::new(cfg(
            -1.0,
            [0.0; 3],
            [1.0; 3],
            inter(0.5, 0.5, 0.2, 0.0),
            [0.0; 3]
        )),
        Err(DemError::InvalidParameter { name: "dt", .. })
    ));
    let mut sim = Simulation::new(cfg(
        1e-6,
        [-0.1; 3],
        [0.1; 3],
        inter(0.5, 0.5, 0.2, 0.0),
        [0.0; 3],
    ))
    .unwrap();
    assert!(matches!(
        sim.add_particles(&[ParticleInit::at_rest([0.0; 3], R, 7)]),
        Err(DemError::UnknownMaterial { index: 7, count: 2 })
    ));
}

/// Volume of the part of a sphere (centre height z, radius r) between heights a < b.
fn sphere_slab_volume(z: f64, r: f64, a: f64, b: f64) -> f64 {
    // Volume below height h of a sphere: π (h−z+r)² (3r − (h−z+r)) / 3, clamped to [0, 4/3 π r³].
    let below = |h: f64| {
        let t = (h - z + r).clamp(0.0, 2.0 * r);
        PI * t * t * (3.0 * r - t) / 3.0
    };
    below(b) - below(a)
}

#[test]
fn settled_bed_packing_fraction_in_published_range() {
    // ~900 polydisperse soil spheres (R 4.5–5.5 mm, paper soil, E = 1e8, cohesion and cdt rolling, as in
    // the benchmark) poured from a loose lattice into a 0.1 × 0.1 m box and settled. Random packings of
    // frictional spheres lie between random loose (~0.55) and random close (~0.64) packing
    // (Onoda & Liniger 1990; Song, Wang & Makse 2008): the bulk fraction, measured exactly in a slab
    // away from the floor and the free surface, must be in that range.
    let (lx, ly) = (0.1, 0.1);
    let rmax = 0.0055;
    let mut c = SimConfig::new(2.4e-5, [0.0; 3], [lx, ly, 0.3]);
    c.walls = AxisWall::open_box([0.0; 3], [lx, ly, 0.3]);
    c.wall_material = 1;
    c.skin = 0.002;
    let mut sim = Simulation::new(c).unwrap();
    let a = 2.2 * rmax;
    let n = ((lx - 2.0 * rmax) / a) as usize + 1;
    let mut init = Vec::new();
    let mut k = 0u32;
    // Alternate layers shifted by half a spacing so that no sphere lands exactly on the one below: a
    // plain cubic lattice dropped straight down stacks into columns that μr = 0.2 can hold for a while.
    for iz in 0..16 {
        let (m, sh) = if iz % 2 == 1 {
            (n - 1, 0.5 * a)
        } else {
            (n, 0.0)
        };
        for iy in 0..m {
            for ix in 0..m {
                k += 1;
                let h = |s: u32| ((s.wrapping_mul(2654435761) >> 8) % 10_000) as f64 / 10_000.0;
                init.push(ParticleInit::at_rest(
                    [
                        sh + 1.2 * rmax + a * ix as f64 + 0.1 * rmax * h(k),
                        sh + 1.2 * rmax + a * iy as f64 + 0.1 * rmax * h(k + 7),
                        1.2 * rmax + a * iz as f64,
                    ],
                    0.0045 + 0.001 * h(k + 13),
                    0,
                ));
            }
        }
    }
    sim.add_particles(&init).unwrap();
    sim.run((0.3 / 2.4e-5) as u64).unwrap();
    let p = sim.particles();
    let ke = sim.kinetic_energy();
    let m: f64 = p.mass.iter().sum();
    // Settled: mean speed below 1 cm/s.
    assert!(ke < 0.5 * m * 1e-4, "bed still moving: KE {ke:e} J");
    let top = p.position.iter().map(|x| x[2]).fold(0.0, f64::max);
    let (za, zb) = (2.0 * rmax, top - 3.0 * rmax);
    assert!(zb - za > 0.04, "slab too thin: {za}..{zb}");
    let v: f64 = (0..p.len())
        .map(|k| sphere_slab_volume(p.position[k][2], p.radius[k], za, zb))
        .sum();
    let phi = v / (lx * ly * (zb - za));
    assert!((0.55..=0.64).contains(&phi), "packing fraction {phi}");
    eprintln!("packing fraction {phi:.4} in z {za:.4}..{zb:.4} m, KE {ke:.3e} J");
}

#[test]
fn moving_tool_hits_a_free_sphere_at_one_plus_e_times_its_speed() {
    // A massive plate moving at V into a free sphere at rest: in the plate frame the sphere arrives at V
    // and leaves at eV, so in the lab it leaves at (1 + e) V (the tool's point velocity enters v_rel).
    // Same 2e-5 discretisation tolerance as the rebound test, ×10 for the moving contact point.
    for e in [1.0, 0.5] {
        let mut c = cfg(
            2e-7,
            [-0.05; 3],
            [0.05; 3],
            inter(e, 0.0, 0.0, 0.0),
            [0.0; 3],
        );
        c.skin = 0.002;
        let mut sim = Simulation::new(c).unwrap();
        let v = 0.5;
        sim.add_tool(
            TriMesh::rectangle(-0.01, 0.01, -0.01, 0.01, -1e-5, 4, 4),
            1,
            RigidMotion {
                velocity: [0.0, 0.0, v],
                ..RigidMotion::default()
            },
        )
        .unwrap();
        sim.add_particles(&[ParticleInit::at_rest([0.001, 0.002, R], R, 0)])
            .unwrap();
        sim.run(5000).unwrap();
        let u = sim.particles().velocity[0];
        assert!(sim.tools()[0].accumulated_steps == 5000);
        assert!(
            (u[2] / ((1.0 + e) * v) - 1.0).abs() < 2e-4,
            "e = {e}: sphere leaves at {u:?}"
        );
        assert!(u[0].abs() < 1e-9 && u[1].abs() < 1e-9);
    }
}
