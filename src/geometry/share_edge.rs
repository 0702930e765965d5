//! A share with a real edge: a steel plate of finite thickness under the lowest strip of the working face.
//!
//! Without it the tool is one sheet of zero thickness, so the share's underside is the working face itself
//! and runs behind the cutting edge at the cutting angle α0 (≈ 22° for the paper's designs) to the travel
//! direction. With it, the strip of the working face from the cutting edge (z = 0) up to the share's top
//! line (z = h) becomes the top of a closed plate (model scale, SI; S(x, z) the working face, n its unit
//! normal toward the soil):
//!
//! - underside bevel: the plane Π through the cutting edge at the clearance angle c to the travel
//!   direction, f(P) = z + tan c · (y − Y(x, 0)) = 0 with Y(x, 0) = q²/(2p) − x / tan θ0 (the cutting edge,
//!   a straight line);
//! - plate underside: the working face offset by the thickness t along −n;
//! - the lower face point over (x, z) is L = S − d n, with d = d_Π = f(S) / (n_z + tan c (n_y + n_x / tan θ0))
//!   (the distance along −n from S to Π) on the bevel and d = t behind the crease d_Π = t, so the bevel is
//!   exactly plane and the plate exactly t thick;
//! - the edge is sharp, with the included angle α0 − c in the vertical plane along travel (tan α0 = p/q at
//!   z = 0), the bevel being the underside ground back from a plate whose faces run at α0;
//! - end faces along −n close the plate at the landside, at the wing and at the share's top line.
//!
//! The working face is meshed in two parts split along the share's top line, the lower face in two parts
//! split along the crease, and the end faces zip the chains of both, so every edge of the closed plate is
//! shared by exactly two of its triangles, oriented outward (the working face's triangles face +Y).

use super::directrix::Directrix;
use super::profile::{Profile, Segment, P2};
use super::surface_mesh::{mesh_parts, triangulate_parts};
use super::GeometryError;
use crate::mesh::TriMesh;
use serde::Serialize;
use std::collections::{HashMap, HashSet};

/// The share edge's inputs (SI, model scale).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ShareEdgeSpec {
    /// Plate thickness t, normal to the working face [m].
    pub thickness: f64,
    /// Clearance angle c of the underside bevel to the travel direction, in the vertical plane along travel
    /// [rad].
    pub clearance: f64,
    /// Height h of the share's top line above the cutting edge [m].
    pub height: f64,
}

/// What the share edge added to the tool mesh.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ShareEdge {
    pub spec: ShareEdgeSpec,
    /// Included angle of the edge in the vertical plane along travel, α0 − c [rad].
    pub edge_angle: f64,
    /// Height of the crease between bevel and plate underside at the landside and at the wing [m].
    pub crease_z: [f64; 2],
    /// Triangles of the working face inside the share region (the plate's top) [first, end).
    pub top_triangles: [usize; 2],
    /// Triangles added (lower face and end faces) [first, end).
    pub added_triangles: [usize; 2],
    /// Area of the added triangles [m²].
    pub added_area: f64,
    /// Steel volume enclosed by the plate's top and the added triangles (divergence theorem) [m³].
    pub volume: f64,
}

fn err(msg: String) -> GeometryError {
    GeometryError::ShareEdge(msg)
}

/// Unit normal of the working face toward the soil (+Y side).
fn normal(dir: &Directrix, x: f64, z: f64) -> [f64; 3] {
    let (yx, yz) = dir.gradient(x, z);
    let l = (yx * yx + 1.0 + yz * yz).sqrt();
    [-yx / l, 1.0 / l, -yz / l]
}

/// The lower-face geometry: working face, bevel plane and thickness.
struct Plate<'a> {
    dir: &'a Directrix,
    tan_c: f64,
    /// 1 / tan θ0: slope of the cutting edge, Y(x, 0) = y0 − k x.
    k: f64,
    y0: f64,
}

impl<'a> Plate<'a> {
    fn new(dir: &'a Directrix, spec: &ShareEdgeSpec) -> Plate<'a> {
        Plate {
            dir,
            tan_c: spec.clearance.tan(),
            k: 1.0 / dir.theta(0.0).tan(),
            y0: dir.y(0.0, 0.0),
        }
    }

    /// Distance along −n from S(x, z) to the bevel plane Π.
    fn d_bevel(&self, x: f64, z: f64) -> f64 {
        let s = self.dir.point(x, z);
        let n = normal(self.dir, x, z);
        let f = s[2] + self.tan_c * (s[1] - self.y0 + self.k * s[0]);
        f / (n[2] + self.tan_c * (n[1] + self.k * n[0]))
    }

    /// Lower face point over (x, z) at depth d below the working face.
    fn lower(&self, x: f64, z: f64, d: f64) -> [f64; 3] {
        let s = self.dir.point(x, z);
        let n = normal(self.dir, x, z);
        [s[0] - d * n[0], s[1] - d * n[1], s[2] - d * n[2]]
    }
}

/// Points of `seg` on parameters [t0, t1) with spacing ≤ `h` (the end point excluded).
fn sample_piece(seg: &Segment, t0: f64, t1: f64, h: f64, out: &mut Vec<P2>) {
    let n = ((seg.length() * (t1 - t0) / h).ceil() as usize).max(1);
    for i in 0..n {
        out.push(seg.at(t0 + (t1 - t0) * i as f64 / n as f64));
    }
}

/// Parameter where `seg` crosses height `z` (its ends on either side of it).
fn crossing(seg: &Segment, z: f64) -> f64 {
    if let Segment::Line { from, to } = *seg {
        return (z - from[1]) / (to[1] - from[1]);
    }
    let (mut lo, mut hi) = (0.0, 1.0);
    let below_at_lo = seg.at(0.0)[1] < z;
    for _ in 0..100 {
        let m = 0.5 * (lo + hi);
        if (seg.at(m)[1] < z) == below_at_lo {
            lo = m;
        } else {
            hi = m;
        }
    }
    0.5 * (lo + hi)
}

/// The profile boundary split at the share's top line.
struct Split {
    /// The whole boundary (first point O, not repeated), with the top line's ends P_L and P_R inserted.
    outer: Vec<P2>,
    /// O ..= P_L up the landside.
    landside: Vec<P2>,
    /// P_L ..= P_R along the profile above the share.
    upper: Vec<P2>,
    /// P_R ..= E down the wing.
    wing: Vec<P2>,
    /// O ..= E along the cutting edge.
    edge: Vec<P2>,
    /// P_L ..= P_R along the top line.
    top_line: Vec<P2>,
}

fn split(profile: &Profile, h: f64, height: f64) -> Result<Split, GeometryError> {
    let segs = &profile.segments;
    let last = segs.len() - 1;
    match segs[last] {
        Segment::Line { from, to } if from[1] == 0.0 && to == [0.0, 0.0] => {}
        _ => {
            return Err(err(
                "the profile does not end with the cutting edge along z = 0 back to O".into(),
            ))
        }
    }
    let kl = (0..last)
        .find(|&k| segs[k].at(1.0)[1] >= height)
        .ok_or_else(|| err("the landside never reaches the share's top line".into()))?;
    let kw = (0..last)
        .rev()
        .find(|&k| segs[k].at(0.0)[1] >= height)
        .ok_or_else(|| err("the wing never reaches the share's top line".into()))?;
    let too_high = || {
        err(format!(
            "the share's top line z = {:.2} mm (model scale; share_edge.height_mm) does not cross the \
             profile once on the landside and once on the wing; lower share_edge.height_mm",
            height * 1e3
        ))
    };
    if kw <= kl {
        return Err(too_high());
    }
    let (tl, tw) = (crossing(&segs[kl], height), crossing(&segs[kw], height));
    let mut outer = Vec::new();
    for s in &segs[..kl] {
        s.sample(h, &mut outer);
    }
    sample_piece(&segs[kl], 0.0, tl, h, &mut outer);
    let il = outer.len();
    sample_piece(&segs[kl], tl, 1.0, h, &mut outer);
    for s in &segs[kl + 1..kw] {
        s.sample(h, &mut outer);
    }
    sample_piece(&segs[kw], 0.0, tw, h, &mut outer);
    let ir = outer.len();
    sample_piece(&segs[kw], tw, 1.0, h, &mut outer);
    for s in &segs[kw + 1..last] {
        s.sample(h, &mut outer);
    }
    let ie = outer.len();
    segs[last].sample(h, &mut outer);
    if outer[il + 1..ir].iter().any(|p| p[1] <= height) {
        return Err(too_high());
    }
    let (pl, pr) = (outer[il], outer[ir]);
    let n = (((pr[0] - pl[0]).hypot(pr[1] - pl[1]) / h).ceil() as usize).max(1);
    let top_line = (0..=n)
        .map(|i| {
            let f = i as f64 / n as f64;
            if i == n {
                pr
            } else {
                [pl[0] + (pr[0] - pl[0]) * f, pl[1] + (pr[1] - pl[1]) * f]
            }
        })
        .collect();
    let mut edge: Vec<P2> = outer[ie..].to_vec();
    edge.push(outer[0]);
    edge.reverse();
    Ok(Split {
        landside: outer[..=il].to_vec(),
        upper: outer[il..=ir].to_vec(),
        wing: outer[ir..=ie].to_vec(),
        edge,
        top_line,
        outer,
    })
}

/// The working face meshed with the share's top line as a chain of edges: the mesh (checked as
/// `surface_mesh::check_mesh` does), the 2D point of every vertex, the split boundary and the range of the
/// share region's triangles.
pub(super) struct TopMesh {
    pub mesh: TriMesh,
    points: Vec<P2>,
    split: Split,
    pub share_triangles: std::ops::Range<usize>,
}

/// Mesh the working face of `profile` on `dir` at target edge `edge`, split at the share's top line.
pub(super) fn top_mesh(
    dir: &Directrix,
    profile: &Profile,
    spec: &ShareEdgeSpec,
    edge: f64,
) -> Result<TopMesh, GeometryError> {
    let h = 0.5 * edge;
    let s = split(profile, h, spec.height)?;
    let inner = |c: &[P2]| c[1..c.len() - 1].to_vec();
    let mut share = s.landside.clone();
    share.extend(inner(&s.top_line));
    share.extend(s.wing.iter().copied());
    share.extend(inner(&s.edge).into_iter().rev());
    let mut upper = s.upper.clone();
    upper.extend(inner(&s.top_line).into_iter().rev());
    let (mesh, t) = mesh_parts(dir, &[share, upper], edge, s.outer.len())?;
    Ok(TopMesh {
        mesh,
        points: t.points,
        split: s,
        share_triangles: t.ranges[0].clone(),
    })
}

fn key(p: P2) -> [u64; 2] {
    [p[0].to_bits(), p[1].to_bits()]
}

/// Where `g` (increasing from below to above `t` along the chain) reaches `t` on the polyline `chain`.
fn chain_crossing(chain: &[P2], g: impl Fn(P2) -> f64, t: f64) -> Option<(usize, P2)> {
    for i in 0..chain.len() - 1 {
        let (a, b) = (chain[i], chain[i + 1]);
        if g(a) < t && g(b) >= t {
            let (mut lo, mut hi) = (0.0, 1.0);
            for _ in 0..100 {
                let m = 0.5 * (lo + hi);
                if g([a[0] + (b[0] - a[0]) * m, a[1] + (b[1] - a[1]) * m]) < t {
                    lo = m;
                } else {
                    hi = m;
                }
            }
            let m = 0.5 * (lo + hi);
            return Some((i, [a[0] + (b[0] - a[0]) * m, a[1] + (b[1] - a[1]) * m]));
        }
    }
    None
}

/// `chain` with the crease point `c` inserted after position `i`, dropping neighbours closer than
/// `gap` (they would make slivers); returns the chain and the crease point's index.
fn insert_crease(chain: &[P2], i: usize, c: P2, gap: f64) -> (Vec<P2>, usize) {
    let last = chain.len() - 1;
    let near =
        |k: usize| k != 0 && k != last && (chain[k][0] - c[0]).hypot(chain[k][1] - c[1]) < gap;
    let mut out: Vec<P2> = (0..=i).filter(|&k| !near(k)).map(|k| chain[k]).collect();
    let at = out.len();
    out.push(c);
    out.extend((i + 1..=last).filter(|&k| !near(k)).map(|k| chain[k]));
    (out, at)
}

/// Triangulate the strip between chains `a` and `b` (vertex indices, each with an increasing parameter
/// along the same curve), oriented so that it contains a[i+1]→a[i] and b[j]→b[j+1]. Chains may share their
/// first or last vertex (a sharp end).
fn zip(a: &[(u32, f64)], b: &[(u32, f64)], out: &mut Vec<[u32; 3]>) {
    let (mut i, mut j) = (0usize, 0usize);
    let (mut ma, mut mb) = (a.len() - 1, b.len() - 1);
    if a[0].0 == b[0].0 {
        out.push([a[1].0, a[0].0, b[1].0]);
        i = 1;
        j = 1;
    }
    let shared_end = a[ma].0 == b[mb].0;
    if shared_end {
        ma -= 1;
        mb -= 1;
    }
    while i < ma || j < mb {
        if j == mb || (i < ma && a[i + 1].1 <= b[j + 1].1) {
            out.push([a[i + 1].0, a[i].0, b[j].0]);
            i += 1;
        } else {
            out.push([b[j].0, b[j + 1].0, a[i].0]);
            j += 1;
        }
    }
    if shared_end {
        out.push([a[ma + 1].0, a[ma].0, b[mb].0]);
    }
}

/// Close the share region of `top` into a plate: append the lower face and the end faces to its mesh.
pub(super) fn build(
    dir: &Directrix,
    top: TopMesh,
    spec: &ShareEdgeSpec,
    edge: f64,
) -> Result<(TriMesh, ShareEdge), GeometryError> {
    let plate = Plate::new(dir, spec);
    let t = spec.thickness;
    let h = 0.5 * edge;
    let s = &top.split;
    let d = |p: P2| plate.d_bevel(p[0], p[1]);
    let thin = |what: &str| {
        err(format!(
            "the bevel at clearance {:.2}° does not reach the plate thickness {:.3} mm (model scale) below \
             the share's top line on the {what}; raise share_edge.height_mm or lower share_edge.thickness_mm \
             or share_edge.clearance_deg",
            spec.clearance.to_degrees(),
            t * 1e3
        ))
    };
    let (il, cl) = chain_crossing(&s.landside, d, t).ok_or_else(|| thin("landside"))?;
    let wing_up: Vec<P2> = s.wing.iter().rev().copied().collect();
    let (iw, cw) = chain_crossing(&wing_up, d, t).ok_or_else(|| thin("wing"))?;
    let gap = 0.25 * h;
    let (land_lo, kl) = insert_crease(&s.landside, il, cl, gap);
    let (wing_up_lo, kw) = insert_crease(&wing_up, iw, cw, gap);
    // The crease from the landside to the wing: d_Π(x, z) = t solved in z at stations along x.
    let n = (((cw[0] - cl[0]).hypot(cw[1] - cl[1]) / h).ceil() as usize).max(1);
    let mut crease = vec![cl];
    for i in 1..n {
        let x = cl[0] + (cw[0] - cl[0]) * i as f64 / n as f64;
        let (mut lo, mut hi) = (0.0, spec.height);
        if d([x, hi]) < t {
            return Err(thin("middle of the share"));
        }
        for _ in 0..100 {
            let m = 0.5 * (lo + hi);
            if d([x, m]) < t {
                lo = m;
            } else {
                hi = m;
            }
        }
        crease.push([x, 0.5 * (lo + hi)]);
    }
    crease.push(cw);
    let inner = |c: &[P2]| c[1..c.len() - 1].to_vec();
    // Bevel: cutting edge O → E, wing up to the crease, crease back, landside down to O.
    let mut bevel = s.edge.clone();
    bevel.extend(wing_up_lo[1..=kw].iter().copied());
    bevel.extend(inner(&crease).into_iter().rev());
    bevel.extend(land_lo[1..=kl].iter().rev().copied());
    // Plate underside: crease at the landside up to P_L, top line, wing down to the crease, crease back.
    let mut under = land_lo[kl..].to_vec();
    under.extend(inner(&s.top_line));
    under.extend(wing_up_lo[kw..].iter().rev().copied());
    under.extend(inner(&crease).into_iter().rev());
    let lower = triangulate_parts(&[bevel, under], edge)?;
    let (points, faces, ranges) = (lower.points, lower.faces, lower.ranges);
    let bevel_points = faces[ranges[0].clone()]
        .iter()
        .flatten()
        .map(|&v| v as usize + 1)
        .max()
        .unwrap_or(0);
    let top_index: HashMap<[u64; 2], u32> = top
        .points
        .iter()
        .enumerate()
        .map(|(i, p)| (key(*p), i as u32))
        .collect();
    let crease_keys: HashSet<[u64; 2]> = crease.iter().map(|p| key(*p)).collect();
    let mut mesh = top.mesh;
    let mut lower_index: HashMap<[u64; 2], u32> = HashMap::new();
    let mut ids = Vec::with_capacity(points.len());
    for (i, p) in points.iter().enumerate() {
        let id = if p[1] == 0.0 {
            *top_index.get(&key(*p)).ok_or_else(|| {
                err("a cutting-edge point of the plate is not on the working face".into())
            })?
        } else {
            let depth = if i < bevel_points && !crease_keys.contains(&key(*p)) {
                d(*p)
            } else {
                t
            };
            mesh.vertices.push(plate.lower(p[0], p[1], depth));
            (mesh.vertices.len() - 1) as u32
        };
        lower_index.insert(key(*p), id);
        ids.push(id);
    }
    let first = mesh.triangles.len();
    // Counter-clockwise in (x, z): outward (toward −Y) below the working face.
    mesh.triangles.extend(
        faces
            .iter()
            .map(|f| [ids[f[0] as usize], ids[f[1] as usize], ids[f[2] as usize]]),
    );
    let chain = |pts: &[P2], map: &HashMap<[u64; 2], u32>, par: &dyn Fn(P2) -> f64| {
        pts.iter()
            .map(|p| {
                Ok((
                    *map.get(&key(*p))
                        .ok_or_else(|| err("unmatched chain point".into()))?,
                    par(*p),
                ))
            })
            .collect::<Result<Vec<_>, GeometryError>>()
    };
    let by_z = |p: P2| p[1];
    let by_x = |p: P2| p[0];
    let by_down = |p: P2| -p[1];
    let wing_lo: Vec<P2> = wing_up_lo.iter().rev().copied().collect();
    let mut caps = Vec::new();
    zip(
        &chain(&s.landside, &top_index, &by_z)?,
        &chain(&land_lo, &lower_index, &by_z)?,
        &mut caps,
    );
    zip(
        &chain(&s.top_line, &top_index, &by_x)?,
        &chain(&s.top_line, &lower_index, &by_x)?,
        &mut caps,
    );
    zip(
        &chain(&s.wing, &top_index, &by_down)?,
        &chain(&wing_lo, &lower_index, &by_down)?,
        &mut caps,
    );
    mesh.triangles.extend(caps);
    let end = mesh.triangles.len();
    let added_area = (first..end).map(|k| mesh.triangle_area(k)).sum();
    let volume = top
        .share_triangles
        .clone()
        .chain(first..end)
        .map(|k| {
            let [a, b, c] = mesh.corners(k);
            let bc = crate::mesh::cross(b, c);
            (a[0] * bc[0] + a[1] * bc[1] + a[2] * bc[2]) / 6.0
        })
        .sum();
    let alpha0 = (dir.p / dir.q).atan();
    Ok((
        mesh,
        ShareEdge {
            spec: *spec,
            edge_angle: alpha0 - spec.clearance,
            crease_z: [cl[1], cw[1]],
            top_triangles: [top.share_triangles.start, top.share_triangles.end],
            added_triangles: [first, end],
            added_area,
            volume,
        },
    ))
}
