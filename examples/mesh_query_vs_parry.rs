//! The engine's hand-written mesh queries against parry3d-f64's (issue 18, item 6):
//! `cargo run --release --example mesh_query_vs_parry [-- --rounds 7 --near 20000 --far 10000]`.
//!
//! (a) Spheres against the tool mesh of `configs/modified.toml` at the DEM's scale (R = 5 mm ± 10 %, skin
//!     0.4 R as the bed uses), no centre deeper than 0.1 R into the tool, in two sets:
//!     1. `near` spheres 0.9–2 R from the surface on either side (a random point of a random triangle,
//!        area-weighted, moved along its normal and up to ±R/2 across it, so some lie beyond the mesh
//!        boundary) and `far` ones uniform in the tool's box grown by 3 R (most must be culled);
//!     2. the same box filled uniformly at a bed's number density (packing 0.6): what a rebuild sees.
//!     - per step: the engine's contacts from its rebuild's candidate lists; parry's closest point within R
//!       (`project_local_point_and_get_location_with_max_dist`); parry's `query::contact(Ball, TriMesh)`;
//!       parry's BVH as the broad phase feeding the engine's narrow phase.
//!     - per rebuild: the candidate lists by the hand-written broad phase (per triangle through the cell
//!       grid) against the engine's current one (per sphere through parry's BVH of the triangles).
//!     Checks: the candidate lists are identical; the BVH-fed contacts are bit-identical to the engine's;
//!     parry's single closest point matches the engine's nearest contact within 1e-12 m.
//! (b) The heap-angle height map (`repose::heap::ray_height`, every sphere per ray) against parry ray casts
//!     on a BVH of the balls, and against the BVH as a broad phase for the same height formula, on random
//!     cone heaps of the two repose configurations' particle counts and fit grids.
//!
//! Timings: single thread, best of `rounds` interleaved rounds, rates in queries per second.

use std::hint::black_box;
use std::time::Instant;

use mbopt::config::design::DesignFile;
use mbopt::dem::mesh_probe::{MeshProbe, ProbeGrid, Scratch};
use mbopt::repose::heap::ray_height;
use mbopt::repose::HeapFit;
use parry3d_f64::bounding_volume::Aabb;
use parry3d_f64::math::{Pose, Vector};
use parry3d_f64::partitioning::{Bvh, BvhBuildStrategy};
use parry3d_f64::query::{self, PointQuery, PointQueryWithLocation, Ray, RayCast};
use parry3d_f64::shape::{Ball, TriMesh as ParryMesh};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

type V3 = [f64; 3];

fn v(p: V3) -> Vector {
    Vector::new(p[0], p[1], p[2])
}

fn dist(a: V3, b: V3) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// Best wall time of each method over `rounds` interleaved rounds [s].
fn best_of(rounds: usize, methods: &mut [(&str, &mut dyn FnMut() -> f64)]) -> Vec<f64> {
    let mut best = vec![f64::INFINITY; methods.len()];
    for _ in 0..rounds {
        for (k, (_, f)) in methods.iter_mut().enumerate() {
            let t = Instant::now();
            black_box(f());
            best[k] = best[k].min(t.elapsed().as_secs_f64());
        }
    }
    best
}

fn report(what: &str, n: usize, names: &[&str], best: &[f64]) {
    println!("{what} ({n} queries each, best round):");
    for (name, t) in names.iter().zip(best) {
        println!(
            "      {name:<54} {:>9.3} ms  {:>9.3e} /s",
            t * 1e3,
            n as f64 / t
        );
    }
}

fn main() -> anyhow::Result<()> {
    let mut rounds = 7usize;
    let (mut n_near, mut n_far) = (20_000usize, 10_000usize);
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut it = args.iter();
    while let Some(a) = it.next() {
        let mut val = || {
            it.next()
                .ok_or_else(|| anyhow::anyhow!("{a} needs a value"))
        };
        match a.as_str() {
            "--rounds" => rounds = val()?.parse()?,
            "--near" => n_near = val()?.parse()?,
            "--far" => n_far = val()?.parse()?,
            other => anyhow::bail!("unknown argument {other}"),
        }
    }
    // Single thread: the engine's rebuild code is parallel.
    rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build_global()?;
    tool_mesh(rounds, n_near, n_far)?;
    for (name, r, d, h) in [
        ("configs/repose.toml", 0.004, 0.080, 0.160),
        ("configs/repose-paper.toml", 0.002, 0.050, 0.100),
    ] {
        heap_map(rounds, name, r, d, h);
    }
    Ok(())
}

fn tool_mesh(rounds: usize, n_near: usize, n_far: usize) -> anyhow::Result<()> {
    let design = DesignFile::load(std::path::Path::new("configs/modified.toml"))?;
    let mesh = design.surface_spec().generate()?.mesh;
    let nt = mesh.triangles.len();
    let (lo, hi) = mesh.bounding_box().expect("a mesh");
    let r0 = 0.005;
    println!(
        "(a) tool mesh of configs/modified.toml: {nt} triangles, {} vertices, area {:.4} m², box {:.0} × {:.0} × \
         {:.0} mm",
        mesh.vertices.len(),
        mesh.area(),
        (hi[0] - lo[0]) * 1e3,
        (hi[1] - lo[1]) * 1e3,
        (hi[2] - lo[2]) * 1e3
    );
    let probe = MeshProbe::new(mesh.clone())?;
    let t = Instant::now();
    let pm = ParryMesh::new(
        mesh.vertices.iter().map(|&p| v(p)).collect(),
        mesh.triangles.clone(),
    )?;
    println!(
        "  parry TriMesh + BVH built in {:.2} ms",
        t.elapsed().as_secs_f64() * 1e3
    );
    let mut rng = ChaCha8Rng::seed_from_u64(18);
    let radius = |rng: &mut ChaCha8Rng| r0 * (0.9 + 0.2 * rng.random::<f64>());
    let in_box = |rng: &mut ChaCha8Rng| -> V3 {
        [0, 1, 2].map(|k| lo[k] - 3.0 * r0 + rng.random::<f64>() * (hi[k] - lo[k] + 6.0 * r0))
    };
    // No centre deeper than 0.1 R into the tool (a DEM run stops at 0.25 R; soil against a tool overlaps it
    // by a few per cent).
    let not_inside = |c: V3, r: f64| {
        pm.project_local_point_with_max_dist(v(c), false, 0.9 * r)
            .is_none()
    };

    // Set 1: spheres 0.9–2 R from the surface on either side, and spheres anywhere in the box.
    let areas: Vec<f64> = (0..nt).map(|t| mesh.triangle_area(t)).collect();
    let total: f64 = areas.iter().sum();
    let (mut pos, mut rad) = (Vec::new(), Vec::new());
    while pos.len() < n_near {
        let mut a = rng.random::<f64>() * total;
        let t = areas
            .iter()
            .position(|&x| {
                a -= x;
                a < 0.0
            })
            .unwrap_or(nt - 1);
        let [c0, c1, c2] = mesh.corners(t);
        let (mut u, mut w) = (rng.random::<f64>(), rng.random::<f64>());
        if u + w > 1.0 {
            (u, w) = (1.0 - u, 1.0 - w);
        }
        let n = mesh.triangle_normal(t);
        let r = radius(&mut rng);
        let side = if rng.random::<bool>() { 1.0 } else { -1.0 };
        let h = side * r * (0.9 + 1.1 * rng.random::<f64>());
        let j: V3 = [0, 1, 2].map(|_| (rng.random::<f64>() - 0.5) * r0);
        let c =
            [0, 1, 2].map(|k| c0[k] + u * (c1[k] - c0[k]) + w * (c2[k] - c0[k]) + h * n[k] + j[k]);
        if not_inside(c, r) {
            pos.push(c);
            rad.push(r);
        }
    }
    while pos.len() < n_near + n_far {
        let (c, r) = (in_box(&mut rng), radius(&mut rng));
        if not_inside(c, r) {
            pos.push(c);
            rad.push(r);
        }
    }
    compare(
        &format!("set 1: {n_near} spheres 0.9–2 R from the surface (either side) + {n_far} in the box grown by 3 R"),
        rounds,
        1,
        &probe,
        &pm,
        &pos,
        &rad,
    )?;

    // Set 2: the box grown by 3 R at a bed's number density (packing 0.6 of R = 5 mm spheres).
    let vol: f64 = (0..3).map(|k| hi[k] - lo[k] + 6.0 * r0).product();
    let n_bed = (0.6 * vol / (4.0 / 3.0 * std::f64::consts::PI * r0.powi(3))) as usize;
    let (mut pos, mut rad) = (Vec::new(), Vec::new());
    while pos.len() < n_bed {
        let (c, r) = (in_box(&mut rng), radius(&mut rng));
        if not_inside(c, r) {
            pos.push(c);
            rad.push(r);
        }
    }
    compare(
        &format!(
            "set 2: {n_bed} spheres uniform in the box grown by 3 R at a bed's number density (packing 0.6)"
        ),
        rounds,
        20,
        &probe,
        &pm,
        &pos,
        &rad,
    )
}

/// Checks and times the mesh queries on the spheres (`pos`, `rad`); each timed round runs `passes` passes.
fn compare(
    label: &str,
    rounds: usize,
    passes: usize,
    probe: &MeshProbe,
    pm: &ParryMesh,
    pos: &[V3],
    rad: &[f64],
) -> anyhow::Result<()> {
    let n = pos.len();
    let skin = 0.4 * 0.005;
    println!("  {label}; R = 5 mm ± 10 %, skin {:.0} mm", skin * 1e3);
    let grid = ProbeGrid::new(pos, rad, skin);

    // Rebuild: candidate lists.
    let cand = probe.candidates(&grid);
    let near = (0..n).filter(|&p| !cand.of(p).is_empty()).count();
    println!(
        "    {near} spheres have candidates ({} pairs, {:.1} per sphere with any); lists of the BVH and of the \
         per-triangle grid scan identical: {}",
        cand.tris.len(),
        cand.tris.len() as f64 / near.max(1) as f64,
        cand == probe.candidates_per_triangle(&grid)
    );

    // Step: contacts. Engine from its lists; parry's BVH feeding the engine's narrow phase.
    let mut s = Scratch::default();
    let mut engine: Vec<Vec<_>> = Vec::with_capacity(n);
    let mut bvh_fed_same = true;
    let mut tris = Vec::new();
    for p in 0..n {
        let e = probe.contacts(pos[p], rad[p], cand.of(p), &mut s).to_vec();
        let r = rad[p];
        let bx = Aabb::new(v(pos[p]) - Vector::splat(r), v(pos[p]) + Vector::splat(r));
        tris.clear();
        tris.extend(pm.bvh().intersect_aabb(&bx));
        tris.sort_unstable();
        let b = probe.contacts(pos[p], r, &tris, &mut s);
        bvh_fed_same &= b.len() == e.len()
            && b.iter().zip(&e).all(|(x, y)| {
                x.tri == y.tri
                    && x.feature == y.feature
                    && x.dist.to_bits() == y.dist.to_bits()
                    && (0..3).all(|k| x.point[k].to_bits() == y.point[k].to_bits())
            });
        engine.push(e);
    }
    let touching = engine.iter().filter(|e| !e.is_empty()).count();
    let multi = engine.iter().filter(|e| e.len() > 1).count();
    let contacts: usize = engine.iter().map(|e| e.len()).sum();
    println!(
        "    engine contacts: {contacts} on {touching} spheres, {multi} with more than one feature (a crease, or a \
         boundary edge and a face); parry BVH broad phase + engine narrow phase bit-identical: {bvh_fed_same}"
    );

    // Parry's single closest point / contact against the engine's nearest contact.
    let (mut presence, mut worst_pt, mut worst_d, mut tri_same, mut faces) =
        (0usize, 0.0f64, 0.0f64, 0, 0);
    let (mut c_presence, mut c_worst) = (0usize, 0.0f64);
    for p in 0..n {
        let (c, r) = (pos[p], rad[p]);
        let nearest = engine[p]
            .iter()
            .min_by(|a, b| a.dist.total_cmp(&b.dist))
            .copied();
        let proj = pm.project_local_point_and_get_location_with_max_dist(v(c), false, r);
        match (nearest, proj) {
            (None, None) => {}
            (Some(h), Some((pp, (tri, _)))) => {
                let q = [pp.point.x, pp.point.y, pp.point.z];
                worst_pt = worst_pt.max(dist(q, h.point));
                worst_d = worst_d.max((dist(q, c) - h.dist).abs());
                if h.feature >> 32 == 0 {
                    faces += 1;
                    tri_same += usize::from(tri == h.tri);
                }
            }
            _ => presence += 1,
        }
        let ct = query::contact(
            &Pose::from_translation(v(c)),
            &Ball::new(r),
            &Pose::IDENTITY,
            pm,
            0.0,
        )?;
        match (nearest, ct) {
            (None, None) => {}
            (Some(h), Some(k)) => {
                let q = [k.point2.x, k.point2.y, k.point2.z];
                c_worst = c_worst.max(dist(q, h.point));
            }
            _ => c_presence += 1,
        }
    }
    println!(
        "    parry closest point within R vs the engine's nearest contact: {presence} spheres disagree on \
         touching, worst point difference {worst_pt:.1e} m, distance {worst_d:.1e} m, same triangle on \
         {tri_same} of {faces} face contacts"
    );
    println!(
        "    parry query::contact(Ball, TriMesh) vs the engine's nearest contact: {c_presence} disagree on \
         touching, worst point difference {c_worst:.1e} m"
    );

    // Timings.
    let mut s1 = Scratch::default();
    let mut s2 = Scratch::default();
    let mut tris2 = Vec::new();
    let mut m_engine = || {
        let mut acc = 0.0;
        for _ in 0..passes {
            for p in 0..n {
                let c = cand.of(p);
                if c.is_empty() {
                    continue;
                }
                for h in probe.contacts(pos[p], rad[p], c, &mut s1) {
                    acc += h.dist;
                }
            }
        }
        acc
    };
    let mut m_project = || {
        let mut acc = 0.0;
        for _ in 0..passes {
            for p in 0..n {
                if let Some((pp, _)) =
                    pm.project_local_point_and_get_location_with_max_dist(v(pos[p]), false, rad[p])
                {
                    acc += pp.point.x;
                }
            }
        }
        acc
    };
    let ball_pose: Vec<(Pose, Ball)> = pos
        .iter()
        .zip(rad)
        .map(|(&c, &r)| (Pose::from_translation(v(c)), Ball::new(r)))
        .collect();
    let mut m_contact = || {
        let mut acc = 0.0;
        for _ in 0..passes {
            for (pose, ball) in &ball_pose {
                if let Ok(Some(k)) = query::contact(pose, ball, &Pose::IDENTITY, pm, 0.0) {
                    acc += k.dist;
                }
            }
        }
        acc
    };
    let mut m_bvh_fed = || {
        let mut acc = 0.0;
        for _ in 0..passes {
            for p in 0..n {
                let r = rad[p];
                let bx = Aabb::new(v(pos[p]) - Vector::splat(r), v(pos[p]) + Vector::splat(r));
                tris2.clear();
                tris2.extend(pm.bvh().intersect_aabb(&bx));
                if tris2.is_empty() {
                    continue;
                }
                tris2.sort_unstable();
                for h in probe.contacts(pos[p], r, &tris2, &mut s2) {
                    acc += h.dist;
                }
            }
        }
        acc
    };
    let names = [
        "engine: contacts from the rebuild's lists",
        "parry: closest point within R (one per sphere)",
        "parry: query::contact(Ball, TriMesh) (one per sphere)",
        "parry BVH broad phase + engine narrow phase",
    ];
    let best = best_of(
        rounds,
        &mut [
            (names[0], &mut m_engine),
            (names[1], &mut m_project),
            (names[2], &mut m_contact),
            (names[3], &mut m_bvh_fed),
        ],
    );
    report(
        &format!("    per step, {rounds} rounds"),
        n * passes,
        &names,
        &best,
    );
    let mut r_grid = || {
        (0..passes)
            .map(|_| probe.candidates_per_triangle(&grid).tris.len() as f64)
            .sum::<f64>()
    };
    let mut r_bvh = || {
        (0..passes)
            .map(|_| probe.candidates(&grid).tris.len() as f64)
            .sum::<f64>()
    };
    let rnames = [
        "hand-written: per triangle through the cell grid",
        "parry: per sphere through the triangle BVH",
    ];
    let rbest = best_of(
        rounds,
        &mut [(rnames[0], &mut r_grid), (rnames[1], &mut r_bvh)],
    );
    report(
        &format!("    per rebuild (candidate lists), {rounds} rounds"),
        n * passes,
        &rnames,
        &rbest,
    );
    // A ploughing run rebuilds every ~31 steps (README): per-step cost with the rebuild's share.
    let every = 31.0;
    let per = |t: f64| t / passes as f64 * 1e6;
    println!(
        "    per step with a rebuild every {every} steps [µs]: contacts from lists + grid-scan lists {:.1}, \
         + BVH lists {:.1}; BVH + engine narrow phase every step (no lists) {:.1}",
        per(best[0] + rbest[0] / every),
        per(best[0] + rbest[1] / every),
        per(best[3])
    );
    Ok(())
}

/// Random cone heap of the particle count a repose cylinder (`d` × `h`, packing 0.6) holds, radius r ± 10 %,
/// flank 30°; the height map on the fit's ray grid (`HeapFit::for_radius`, r_max = 3 d as the repose files).
fn heap_map(rounds: usize, name: &str, r: f64, d: f64, h: f64) {
    let n = (0.6 * std::f64::consts::PI * 0.25 * d * d * h
        / (4.0 / 3.0 * std::f64::consts::PI * r.powi(3))) as usize;
    let tan = 30f64.to_radians().tan();
    // The heap holds the cylinder's volume (same packing): π ρ³ tan30° / 3 = π d² h / 4.
    let rho = (0.75 * d * d * h / tan).cbrt();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut pos: Vec<V3> = Vec::with_capacity(n);
    while pos.len() < n {
        let (x, y) = (
            (2.0 * rng.random::<f64>() - 1.0) * rho,
            (2.0 * rng.random::<f64>() - 1.0) * rho,
        );
        let top = (rho - x.hypot(y)) * tan;
        if top <= 0.0 {
            continue;
        }
        pos.push([x, y, rng.random::<f64>() * top + r]);
    }
    let rad: Vec<f64> = pos
        .iter()
        .map(|_| r * (0.9 + 0.2 * rng.random::<f64>()))
        .collect();
    let fit = HeapFit::for_radius(r, 3.0 * d);
    let nr = (fit.r_max / fit.dr).floor() as usize + 1;
    let tau = std::f64::consts::TAU;
    let mut rays: Vec<[f64; 2]> = Vec::new();
    for s in 0..fit.sectors {
        for k in 0..nr {
            let rr = k as f64 * fit.dr;
            for j in 0..fit.rays_per_sector {
                let phi = tau * (s as f64 + (j as f64 + 0.5) / fit.rays_per_sector as f64)
                    / fit.sectors as f64;
                rays.push([rr * phi.cos(), rr * phi.sin()]);
            }
        }
    }
    let floor = 0.0;
    // Ball BVH: boxes grown by 1e-9 m so that the broad phase is a superset of the spheres a ray hits.
    let t = Instant::now();
    let aabbs: Vec<Aabb> = pos
        .iter()
        .zip(&rad)
        .map(|(&c, &r)| {
            Aabb::new(
                v(c) - Vector::splat(r + 1e-9),
                v(c) + Vector::splat(r + 1e-9),
            )
        })
        .collect();
    let bvh = Bvh::from_leaves(BvhBuildStrategy::Binned, &aabbs);
    let build = t.elapsed().as_secs_f64();
    let z_top = pos
        .iter()
        .zip(&rad)
        .map(|(p, r)| p[2] + r)
        .fold(floor, f64::max)
        + 1.0;
    let balls: Vec<(Pose, Ball)> = pos
        .iter()
        .zip(&rad)
        .map(|(&c, &r)| (Pose::from_translation(v(c)), Ball::new(r)))
        .collect();
    let hand = |xy: [f64; 2]| ray_height(xy[0], xy[1], &pos, &rad, floor);
    let cast = |xy: [f64; 2]| {
        let ray = Ray::new(
            Vector::new(xy[0], xy[1], z_top),
            Vector::new(0.0, 0.0, -1.0),
        );
        bvh.cast_ray(&ray, z_top - floor, |i, best| {
            let (pose, ball) = &balls[i as usize];
            ball.cast_ray(pose, &ray, best, true)
        })
        .map_or(0.0, |(_, toi)| (z_top - toi - floor).max(0.0))
    };
    let broad = |xy: [f64; 2]| {
        let col = Aabb::new(
            Vector::new(xy[0], xy[1], floor - 1.0),
            Vector::new(xy[0], xy[1], z_top),
        );
        let mut hh: f64 = 0.0;
        for i in bvh.intersect_aabb(&col) {
            let (p, r) = (pos[i as usize], rad[i as usize]);
            let (dx, dy) = (p[0] - xy[0], p[1] - xy[1]);
            let d2 = dx * dx + dy * dy;
            if d2 < r * r {
                hh = hh.max(p[2] + (r * r - d2).sqrt() - floor);
            }
        }
        hh
    };
    let (mut worst, mut bits_cast, mut bits_broad) = (0.0f64, 0usize, 0usize);
    for &xy in &rays {
        let (a, b, c) = (hand(xy), cast(xy), broad(xy));
        worst = worst.max((a - b).abs());
        bits_cast += usize::from(a.to_bits() != b.to_bits());
        bits_broad += usize::from(a.to_bits() != c.to_bits());
    }
    println!(
        "(b) heap height map, {name}: {n} spheres (r = {:.0} mm ± 10 %), {} rays; ball BVH built in {:.2} ms",
        r * 1e3,
        rays.len(),
        build * 1e3
    );
    println!(
        "  parry ray cast vs ray_height: {bits_cast} of {} heights differ in bits (worst {worst:.1e} m); \
         BVH broad phase + the same formula: {bits_broad} differ",
        rays.len()
    );
    let mut m_hand = || rays.iter().map(|&xy| hand(xy)).sum::<f64>();
    let mut m_cast = || rays.iter().map(|&xy| cast(xy)).sum::<f64>();
    let mut m_broad = || rays.iter().map(|&xy| broad(xy)).sum::<f64>();
    let names = [
        "ray_height: every sphere per ray",
        "parry: ray cast on the ball BVH",
        "parry: ball BVH broad phase + ray_height's formula",
    ];
    let best = best_of(
        rounds,
        &mut [
            (names[0], &mut m_hand),
            (names[1], &mut m_cast),
            (names[2], &mut m_broad),
        ],
    );
    report(&format!("  {rounds} rounds"), rays.len(), &names, &best);
}
