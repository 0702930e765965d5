//! The literature profile of Ibrahmi et al. (2017), as the founding paper describes it (§2.1.3, Fig. 3a).
//!
//! Construction (SI, XOZ plane): slice OPQR with O = (0,0), R = (b,0); h = √(a²+b²), R1 = h + Δh, δ = asin(a/b).
//! 1. Landside line from O at the clearance angle ε to A on the circle (O11, R1).
//! 2. Arc A B B1 about the turning point O11, clockwise over the apex B to B1 at polar angle `tip_start`.
//! 3. The slice is tilted about O11 by 180° − δ: the share point O lands at C (its image).
//! 4. Tip arc B1 C about O12, tangent to arc AB1 at B1 (O12 on the ray O11→B1) and passing through C.
//! 5. Line C → E (E = R, the wing end of the cutting edge), then the cutting edge back to O.
//!
//! The paper (its Fig. 3a is missing) does not fix where O11 is nor where the tip arc starts; both are named
//! construction parameters (see README, "Construction choices").

use super::profile::{
    landside_point, polar, rotate, NamedPoint, Profile, ProfileError, ProfileKind, Segment, P2,
};
use std::f64::consts::PI;

/// Inputs of the literature construction [m, rad].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LiteratureInputs {
    pub a: f64,
    pub b: f64,
    pub dh: f64,
    pub eps: f64,
    /// Turning point O11.
    pub turning_point: P2,
    /// Polar angle of B1 about O11, where the tip arc starts.
    pub tip_start: f64,
}

/// Build the literature profile.
pub fn literature(inp: &LiteratureInputs) -> Result<Profile, ProfileError> {
    let LiteratureInputs {
        a,
        b,
        dh,
        eps,
        turning_point: o11,
        tip_start,
    } = *inp;
    let h = a.hypot(b);
    let r1 = h + dh;
    let delta = (a / b).asin();
    let o = [0.0, 0.0];
    let r = [b, 0.0];
    let pa = landside_point(o11, r1, eps)?;
    let phi_a = polar(pa, o11);
    if phi_a <= tip_start {
        return Err(ProfileError::NotConstructible(format!(
            "the landside point A (polar angle {:.2}° about O11) lies past the tip start B1 ({:.2}°)",
            phi_a.to_degrees(),
            tip_start.to_degrees()
        )));
    }
    let b1 = [o11[0] + r1 * tip_start.cos(), o11[1] + r1 * tip_start.sin()];
    let c = rotate(o, o11, -(PI - delta));
    // O12 = B1 − ρ u, |O12 − C| = ρ  ⇒  ρ = |w|² / (2 w·u), w = B1 − C, u the unit ray O11→B1.
    let u = [tip_start.cos(), tip_start.sin()];
    let w = [b1[0] - c[0], b1[1] - c[1]];
    let wu = w[0] * u[0] + w[1] * u[1];
    let rho = (w[0] * w[0] + w[1] * w[1]) / (2.0 * wu);
    if wu <= 0.0 || !rho.is_finite() || rho <= 0.0 || rho > r1 {
        return Err(ProfileError::NotConstructible(format!(
            "no tip arc tangent at B1 = ({:.1}, {:.1}) mm passes through C = ({:.1}, {:.1}) mm",
            b1[0] * 1e3,
            b1[1] * 1e3,
            c[0] * 1e3,
            c[1] * 1e3
        )));
    }
    let o12 = [b1[0] - rho * u[0], b1[1] - rho * u[1]];
    let mut phi_c = polar(c, o12);
    while phi_c >= tip_start {
        phi_c -= 2.0 * PI;
    }
    let apex = [o11[0], o11[1] + r1];
    let segments = vec![
        Segment::Line { from: o, to: pa },
        Segment::Arc {
            centre: o11,
            radius: r1,
            start: phi_a,
            end: tip_start,
        },
        Segment::Arc {
            centre: o12,
            radius: rho,
            start: tip_start,
            end: phi_c,
        },
        Segment::Line { from: c, to: r },
        Segment::Line { from: r, to: o },
    ];
    let np = |n: &str, at: P2| NamedPoint { name: n.into(), at };
    let mut points = vec![np("O", o), np("A", pa), np("B", apex)];
    points.extend([
        np("B1", b1),
        np("C", c),
        np("E", r),
        np("O11", o11),
        np("O12", o12),
    ]);
    let p = Profile {
        kind: ProfileKind::Literature,
        segments,
        points,
        slice: [o, [0.0, a], [b, a], r],
    };
    p.validate()?;
    Ok(p)
}
