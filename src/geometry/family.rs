//! The profile family that contains both published profiles as distinct points (issue 21): the paper's
//! modification (§2.1.3) moves the turning point from O11 to the cutting edge at R and turns the circular tip
//! arc into a quarter ellipse; here both moves are continuous parameters.
//!
//! Construction (SI, XOZ plane): O = (0,0), R = (b,0), R1 = h + Δh, δ = asin(a/b); parameters the turning
//! point T, the polar angle φ1 of B1 about T, the tip extents (e_x, e_z) and the tip shape k ∈ [0, 1].
//! 1. Landside line from O at the clearance angle ε to A on the circle (T, R1); arc A B B1 about T, clockwise
//!    over the apex B to B1 at polar angle φ1 (as `literature.rs`).
//! 2. At B1, u = (cos φ1, sin φ1) is the outward normal and τ = (sin φ1, −cos φ1) the clockwise tangent. The
//!    tip ends at C = B1 + e_x τ − e_z u. Default extents: C is the image of O after tilting the slice about T
//!    by 180° − δ (both papers' C).
//! 3. Tip: the elliptical arc with axes along τ and u, tangent to arc AB at B1 (G1 for every k), through C,
//!    whose end parameter angle is s = (1 − k) s0, with s0 = π/2 − 2 atan(e_z / e_x) the end angle of the
//!    circle through C; its semi-axes are e_x / cos s (along τ) and e_z / (1 − sin s) (along u). k = 0 is the
//!    literature's circular arc about O12 (radius (e_x² + e_z²) / (2 e_z)), k = 1 the modified quarter
//!    ellipse with semi-axes (e_x, e_z), ending with its tangent along −u.
//! 4. Line C → E = R, then the cutting edge back to O.
//!
//! So T = O11, k = 0 with the through-C extents is the literature construction, and T = R, φ1 = 90°, k = 1
//! the modified one (with its semi-axes as the extents; through C by default).

use super::profile::{
    landside_point, polar, rotate, NamedPoint, Profile, ProfileError, ProfileKind, Segment, P2,
};
use std::f64::consts::PI;

/// Inputs of the family construction [m, rad].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FamilyInputs {
    pub a: f64,
    pub b: f64,
    pub dh: f64,
    pub eps: f64,
    /// Turning point T (literature O11, modified R).
    pub turning_point: P2,
    /// Polar angle φ1 of B1 about T, where the tip starts.
    pub tip_start: f64,
    /// Tip shape k ∈ [0, 1]: 0 circular arc, 1 quarter ellipse.
    pub tip_shape: f64,
    /// Extents (e_x, e_z) of the tip from B1 to C along τ and −u; `None` = through the image of O.
    pub extent_x: Option<f64>,
    pub extent_z: Option<f64>,
}

/// B1 and the frame (u, τ) at it. `exact_apex`: at φ1 = 90° exactly, u = (0, 1) and τ = (1, 0) without
/// the 6e-17 of cos(π/2), so the modified construction comes out bit for bit; otherwise the literature's
/// arithmetic.
fn tip_frame(turning_point: P2, r1: f64, tip_start: f64, exact_apex: bool) -> (P2, P2, P2) {
    let u = if exact_apex && tip_start == PI / 2.0 {
        [0.0, 1.0]
    } else {
        [tip_start.cos(), tip_start.sin()]
    };
    let b1 = [turning_point[0] + r1 * u[0], turning_point[1] + r1 * u[1]];
    (b1, u, [u[1], -u[0]])
}

/// The image of the share point O after tilting the slice about the turning point by 180° − δ.
fn image_of_o(turning_point: P2, a: f64, b: f64) -> P2 {
    rotate([0.0, 0.0], turning_point, -(PI - (a / b).asin()))
}

/// Default tip extents (e_x, e_z): from B1 to the image of O along τ and −u, in any one length unit. The
/// image is T + v with v = (cos δ t_x − sin δ t_z, sin δ t_x + cos δ t_z), written with b cos δ = √(b² − a²)
/// and b sin δ = a, so that at T = R, φ1 = 90° they are the modified profile's √(b² − a²) and R1 − a bit
/// for bit.
pub fn through_c_extents(a: f64, b: f64, dh: f64, turning_point: P2, tip_start: f64) -> (f64, f64) {
    let r1 = a.hypot(b) + dh;
    let (_, u, tau) = tip_frame(turning_point, r1, tip_start, true);
    let cd = (b * b - a * a).max(0.0).sqrt();
    let (tx, tz) = (turning_point[0] / b, turning_point[1] / b);
    let v = [cd * tx - a * tz, a * tx + cd * tz];
    (
        v[0] * tau[0] + v[1] * tau[1],
        r1 - (v[0] * u[0] + v[1] * u[1]),
    )
}

/// Build a profile of the family.
pub fn family(inp: &FamilyInputs) -> Result<Profile, ProfileError> {
    let FamilyInputs {
        a,
        b,
        dh,
        eps,
        turning_point: t,
        tip_start,
        tip_shape: k,
        extent_x,
        extent_z,
    } = *inp;
    if !(0.0..=1.0).contains(&k) {
        return Err(ProfileError::NotConstructible(format!(
            "tip shape k = {k} lies outside 0 … 1"
        )));
    }
    let r1 = a.hypot(b) + dh;
    let o = [0.0, 0.0];
    let r = [b, 0.0];
    let pa = landside_point(t, r1, eps)?;
    let phi_a = polar(pa, t);
    if phi_a <= tip_start {
        return Err(ProfileError::NotConstructible(format!(
            "the landside point A (polar angle {:.2}° about the turning point) lies past the tip start B1 ({:.2}°)",
            phi_a.to_degrees(),
            tip_start.to_degrees()
        )));
    }
    let (b1, u, tau) = tip_frame(t, r1, tip_start, k > 0.0);
    let c = if k == 0.0 && extent_x.is_none() && extent_z.is_none() {
        // The literature's C, with its arithmetic.
        image_of_o(t, a, b)
    } else {
        let (dx, dz) = through_c_extents(a, b, dh, t, tip_start);
        let (ex, ez) = (extent_x.unwrap_or(dx), extent_z.unwrap_or(dz));
        [
            b1[0] + ex * tau[0] - ez * u[0],
            b1[1] + ex * tau[1] - ez * u[1],
        ]
    };
    let w = [b1[0] - c[0], b1[1] - c[1]];
    let (ex, ez) = (-(w[0] * tau[0] + w[1] * tau[1]), w[0] * u[0] + w[1] * u[1]);
    let tip_error = |what: &str| {
        ProfileError::NotConstructible(format!(
            "no tip arc tangent at B1 = ({:.1}, {:.1}) mm reaches C = ({:.1}, {:.1}) mm: {what}",
            b1[0] * 1e3,
            b1[1] * 1e3,
            c[0] * 1e3,
            c[1] * 1e3
        ))
    };
    let (tip, centre) = if k == 0.0 {
        // The literature's circle, with its arithmetic: O12 = B1 − ρ u, ρ = |w|² / (2 w·u).
        let wu = w[0] * u[0] + w[1] * u[1];
        let rho = (w[0] * w[0] + w[1] * w[1]) / (2.0 * wu);
        if wu <= 0.0 || !rho.is_finite() || rho <= 0.0 || rho > r1 {
            return Err(tip_error(&format!(
                "the circle's radius must lie in 0 … R1 = {:.2} mm",
                r1 * 1e3
            )));
        }
        let o12 = [b1[0] - rho * u[0], b1[1] - rho * u[1]];
        let mut phi_c = polar(c, o12);
        while phi_c >= tip_start {
            phi_c -= 2.0 * PI;
        }
        let arc = Segment::Arc {
            centre: o12,
            radius: rho,
            start: tip_start,
            end: phi_c,
        };
        (arc, o12)
    } else {
        if !(ex > 0.0 && ez > 0.0) {
            return Err(tip_error(&format!(
                "its extents along the tangent and the normal at B1 must be positive (got {:.2} × {:.2} mm)",
                ex * 1e3,
                ez * 1e3
            )));
        }
        let s0 = PI / 2.0 - 2.0 * ez.atan2(ex);
        let s = if k == 1.0 { 0.0 } else { (1.0 - k) * s0 };
        let (sx, sz) = (ex / s.cos(), ez / (1.0 - s.sin()));
        if sz > r1 {
            return Err(tip_error(&format!(
                "the tip's semi-axis along the normal at B1, {:.2} mm, exceeds R1 = {:.2} mm",
                sz * 1e3,
                r1 * 1e3
            )));
        }
        let centre = [b1[0] - sz * u[0], b1[1] - sz * u[1]];
        let ellipse = Segment::Ellipse {
            centre,
            semi_x: sx,
            semi_z: sz,
            start: PI / 2.0,
            end: s,
            tilt: tip_start - PI / 2.0,
        };
        (ellipse, centre)
    };
    let segments = vec![
        Segment::Line { from: o, to: pa },
        Segment::Arc {
            centre: t,
            radius: r1,
            start: phi_a,
            end: tip_start,
        },
        tip,
        Segment::Line { from: c, to: r },
        Segment::Line { from: r, to: o },
    ];
    let np = |n: &str, at: P2| NamedPoint { name: n.into(), at };
    let p = Profile {
        kind: ProfileKind::Family,
        segments,
        points: vec![
            np("O", o),
            np("A", pa),
            np("B", [t[0], t[1] + r1]),
            np("B1", b1),
            np("C", c),
            np("E", r),
            np("O11", t),
            np("O12", centre),
        ],
        slice: [o, [0.0, a], [b, a], r],
    };
    p.validate()?;
    Ok(p)
}

#[cfg(test)]
mod tests {
    use super::super::literature::{literature, LiteratureInputs};
    use super::super::modified::{modified, ModifiedInputs};
    use super::*;

    const A: f64 = 0.0375;
    const B: f64 = 0.0625;
    const DH: f64 = 0.00942 * 0.25;

    fn eps() -> f64 {
        5f64.to_radians()
    }

    fn inputs(t: P2, tip_start: f64, k: f64, e: Option<(f64, f64)>) -> FamilyInputs {
        FamilyInputs {
            a: A,
            b: B,
            dh: DH,
            eps: eps(),
            turning_point: t,
            tip_start,
            tip_shape: k,
            extent_x: e.map(|e| e.0),
            extent_z: e.map(|e| e.1),
        }
    }

    fn close(p: P2, q: P2, tol: f64) -> bool {
        (p[0] - q[0]).abs() < tol && (p[1] - q[1]).abs() < tol
    }

    #[test]
    fn literature_point_is_the_literature_construction_bit_for_bit() {
        for tip_start in [PI / 2.0, 70f64.to_radians()] {
            let o11 = [0.2256 * 0.25, 0.0];
            let lit = literature(&LiteratureInputs {
                a: A,
                b: B,
                dh: DH,
                eps: eps(),
                turning_point: o11,
                tip_start,
            })
            .unwrap();
            let fam = family(&inputs(o11, tip_start, 0.0, None)).unwrap();
            assert_eq!(lit.segments, fam.segments);
        }
    }

    #[test]
    fn modified_point_is_the_modified_construction() {
        // Through-C default and explicit semi-axes (the modified kind's design variables).
        for semi in [None, Some((0.05, 0.04))] {
            let md = modified(&ModifiedInputs {
                a: A,
                b: B,
                dh: DH,
                eps: eps(),
                semi_x: semi.map(|s| s.0),
                semi_z: semi.map(|s| s.1),
            })
            .unwrap();
            let fam = family(&inputs([B, 0.0], PI / 2.0, 1.0, semi)).unwrap();
            assert_eq!(md.segments, fam.segments, "bit for bit");
            assert_eq!(md.segments.len(), fam.segments.len());
            for (m, f) in md.segments.iter().zip(&fam.segments) {
                for i in 0..=8 {
                    let t = i as f64 / 8.0;
                    assert!(close(m.at(t), f.at(t), 1e-12), "{m:?} vs {f:?}");
                }
            }
            for n in ["O", "A", "B", "C", "E"] {
                assert!(
                    close(md.point(n).unwrap(), fam.point(n).unwrap(), 1e-12),
                    "{n}"
                );
            }
        }
    }

    #[test]
    fn tip_is_tangent_at_b1_and_reaches_c_for_every_shape() {
        // G1 at B1: the tip's first chord leaves along the arc's clockwise tangent τ; C0 at every joint.
        for tip_start in [PI / 2.0, 75f64.to_radians()] {
            for i in 0..=10 {
                let k = i as f64 / 10.0;
                let p = family(&inputs([0.06, 0.0], tip_start, k, None)).unwrap();
                for w in p.segments.windows(2) {
                    assert!(close(w[0].at(1.0), w[1].at(0.0), 1e-12), "k = {k}");
                }
                let h = 1e-7;
                let (p0, p1) = (p.segments[2].at(0.0), p.segments[2].at(h));
                let d = [p1[0] - p0[0], p1[1] - p0[1]];
                let n = d[0].hypot(d[1]);
                let tau = [tip_start.sin(), -tip_start.cos()];
                assert!(
                    (d[0] / n * tau[0] + d[1] / n * tau[1] - 1.0).abs() < 1e-6,
                    "k = {k}"
                );
                let c = p.point("C").unwrap();
                assert!(close(p.segments[2].at(1.0), c, 1e-12));
                // Default extents: C is the image of O about T for every k.
                assert!(close(c, image_of_o([0.06, 0.0], A, B), 1e-15));
                let (ex, ez) = through_c_extents(A, B, DH, [0.06, 0.0], tip_start);
                let (b1, u, tau) = tip_frame([0.06, 0.0], A.hypot(B) + DH, tip_start, true);
                let w = [c[0] - b1[0], c[1] - b1[1]];
                assert!((w[0] * tau[0] + w[1] * tau[1] - ex).abs() < 1e-15);
                assert!((w[0] * u[0] + w[1] * u[1] + ez).abs() < 1e-15);
            }
        }
    }

    #[test]
    fn quarter_ellipse_ends_with_its_tangent_along_the_normal() {
        // k = 1 at φ1 = 90°: the tip ends vertically (the modified C); k = 0: the circle ends at s0 > 0.
        let p = family(&inputs([0.06, 0.0], PI / 2.0, 1.0, None)).unwrap();
        let (c, c1) = (p.segments[2].at(1.0), p.segments[2].at(1.0 - 1e-7));
        assert!((c[0] - c1[0]).abs() < 1e-6 * (c[1] - c1[1]).abs());
        let (ex, ez) = through_c_extents(A, B, DH, [0.06, 0.0], PI / 2.0);
        let Segment::Arc { radius, .. } = family(&inputs([0.06, 0.0], PI / 2.0, 0.0, None))
            .unwrap()
            .segments[2]
        else {
            panic!("k = 0 draws a circular arc")
        };
        assert!((radius - (ex * ex + ez * ez) / (2.0 * ez)).abs() < 1e-15);
    }

    #[test]
    fn bad_parameters_name_the_constraint() {
        let e = family(&inputs([B, 0.0], PI / 2.0, 1.5, None)).unwrap_err();
        assert!(e.to_string().contains("tip shape"), "{e}");
        let e = family(&inputs([B, 0.0], PI / 2.0, 0.5, Some((-0.01, 0.03)))).unwrap_err();
        assert!(e.to_string().contains("must be positive"), "{e}");
        let e = family(&inputs([B, 0.0], PI / 2.0, 1.0, Some((0.05, 0.09)))).unwrap_err();
        assert!(e.to_string().contains("exceeds R1"), "{e}");
    }
}
