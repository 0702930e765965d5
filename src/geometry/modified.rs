//! The modified profile of the founding paper (§2.1.3, Fig. 3b): turning point moved to the cutting edge at R,
//! elliptical tip.
//!
//! Construction (SI, XOZ plane): O = (0,0), R = (b,0), R1 = h + Δh, δ = asin(a/b).
//! 1. Landside line from O at the clearance angle ε to A on the circle (R, R1).
//! 2. Arc A B of radius R1 about R, clockwise to the apex B = (b, R1).
//! 3. Quarter ellipse B B1 C: centre (b, R1 − s_z), semi-axes s_x (lateral) and s_z (vertical), from the apex
//!    (tangent to arc AB there) to its lateral extreme C = (b + s_x, R1 − s_z). By default it ends at the image of
//!    O after tilting the slice about R by 180° − δ: C = (b + √(b² − a²), a), i.e. s_x = √(b² − a²), s_z = R1 − a.
//! 4. Line C → E (E = R), then the cutting edge back to O.

use super::profile::{
    landside_point, polar, NamedPoint, Profile, ProfileError, ProfileKind, Segment,
};
use std::f64::consts::PI;

/// Inputs of the modified construction [m, rad]. `None` semi-axes take the defaults through C.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModifiedInputs {
    pub a: f64,
    pub b: f64,
    pub dh: f64,
    pub eps: f64,
    pub semi_x: Option<f64>,
    pub semi_z: Option<f64>,
}

/// Default ellipse semi-axes (s_x, s_z) through the image of O [m].
pub fn default_semi_axes(a: f64, b: f64, dh: f64) -> (f64, f64) {
    ((b * b - a * a).max(0.0).sqrt(), a.hypot(b) + dh - a)
}

/// Build the modified profile.
pub fn modified(inp: &ModifiedInputs) -> Result<Profile, ProfileError> {
    let ModifiedInputs {
        a,
        b,
        dh,
        eps,
        semi_x,
        semi_z,
    } = *inp;
    let r1 = a.hypot(b) + dh;
    let (dx, dz) = default_semi_axes(a, b, dh);
    let sx = semi_x.unwrap_or(dx);
    let sz = semi_z.unwrap_or(dz);
    let o = [0.0, 0.0];
    let r = [b, 0.0];
    if sx <= 0.0 || sz <= 0.0 {
        return Err(ProfileError::NotConstructible(format!(
            "ellipse semi-axes must be positive (got {:.2} × {:.2} mm)",
            sx * 1e3,
            sz * 1e3
        )));
    }
    if sz > r1 {
        return Err(ProfileError::NotConstructible(format!(
            "the ellipse leaves the surface: vertical semi-axis {:.2} mm exceeds R1 = {:.2} mm, \
             so its end point C would lie below the cutting edge",
            sz * 1e3,
            r1 * 1e3
        )));
    }
    let pa = landside_point(r, r1, eps)?;
    let phi_a = polar(pa, r);
    let apex = [b, r1];
    let centre = [b, r1 - sz];
    let c = [b + sx, r1 - sz];
    let segments = vec![
        Segment::Line { from: o, to: pa },
        Segment::Arc {
            centre: r,
            radius: r1,
            start: phi_a,
            end: PI / 2.0,
        },
        Segment::Ellipse {
            centre,
            semi_x: sx,
            semi_z: sz,
            start: PI / 2.0,
            end: 0.0,
            tilt: 0.0,
        },
        Segment::Line { from: c, to: r },
        Segment::Line { from: r, to: o },
    ];
    let b1 = [
        centre[0] + sx * (PI / 4.0).cos(),
        centre[1] + sz * (PI / 4.0).sin(),
    ];
    let np = |n: &str, at| NamedPoint { name: n.into(), at };
    let p = Profile {
        kind: ProfileKind::Modified,
        segments,
        points: vec![
            np("O", o),
            np("A", pa),
            np("B", apex),
            np("B1", b1),
            np("C", c),
            np("E", r),
        ],
        slice: [o, [0.0, a], [b, a], r],
    };
    p.validate()?;
    Ok(p)
}
