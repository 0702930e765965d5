//! Profile curves in the XOZ plane that trim the directrix surface (paper §2.1.3, Figs. 3a/3b).
//!
//! A profile is a closed chain of segments (lines, circular arcs, elliptical arcs) starting at the share point
//! O = (0, 0), running up the landside, over the top, down the wing and back along the cutting edge (z = 0).
//! The two constructions (literature, Ibrahmi et al. 2017; modified, the founding paper) live in
//! `literature.rs` and `modified.rs`, the continuous family that contains both in `family.rs`; this module
//! holds the shared pieces.

use serde::Serialize;
use std::f64::consts::PI;

/// A 2D point (x lateral, z up) [m].
pub type P2 = [f64; 2];

/// One piece of the profile boundary.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum Segment {
    Line {
        from: P2,
        to: P2,
    },
    /// Circular arc about `centre`, polar angle from `start` to `end` [rad] (end < start: clockwise).
    Arc {
        centre: P2,
        radius: f64,
        start: f64,
        end: f64,
    },
    /// Elliptical arc about `centre`, parameter angle from `start` to `end` [rad]; its first axis (semi-axis
    /// `semi_x`) is x turned counter-clockwise by `tilt` [rad], the second (`semi_z`) z turned likewise.
    Ellipse {
        centre: P2,
        semi_x: f64,
        semi_z: f64,
        start: f64,
        end: f64,
        #[serde(skip_serializing_if = "is_zero")]
        tilt: f64,
    },
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

impl Segment {
    /// Point at parameter t ∈ [0, 1].
    pub fn at(&self, t: f64) -> P2 {
        match *self {
            Segment::Line { from, to } => [
                from[0] + (to[0] - from[0]) * t,
                from[1] + (to[1] - from[1]) * t,
            ],
            Segment::Arc {
                centre,
                radius,
                start,
                end,
            } => {
                let u = start + (end - start) * t;
                [centre[0] + radius * u.cos(), centre[1] + radius * u.sin()]
            }
            Segment::Ellipse {
                centre,
                semi_x,
                semi_z,
                start,
                end,
                tilt,
            } => {
                let u = start + (end - start) * t;
                let (ex, ez) = (semi_x * u.cos(), semi_z * u.sin());
                if tilt == 0.0 {
                    [centre[0] + ex, centre[1] + ez]
                } else {
                    let (s, c) = tilt.sin_cos();
                    [centre[0] + c * ex - s * ez, centre[1] + s * ex + c * ez]
                }
            }
        }
    }

    /// Arc length [m] (elliptical arcs by 256-point composite midpoint rule, exact to ~1e-6 relative).
    pub fn length(&self) -> f64 {
        match *self {
            Segment::Line { from, to } => (to[0] - from[0]).hypot(to[1] - from[1]),
            Segment::Arc {
                radius, start, end, ..
            } => radius * (end - start).abs(),
            Segment::Ellipse { .. } => {
                let n = 256;
                let mut s = 0.0;
                let mut prev = self.at(0.0);
                for i in 1..=n {
                    let p = self.at(i as f64 / n as f64);
                    s += (p[0] - prev[0]).hypot(p[1] - prev[1]);
                    prev = p;
                }
                s
            }
        }
    }

    /// Points along the segment with spacing ≤ `h`, excluding the end point.
    pub fn sample(&self, h: f64, out: &mut Vec<P2>) {
        let n = ((self.length() / h).ceil() as usize).max(1);
        for i in 0..n {
            out.push(self.at(i as f64 / n as f64));
        }
    }
}

/// Which construction a profile follows.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, Serialize, serde::Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum ProfileKind {
    Literature,
    Modified,
    /// The continuous family between the two (`family.rs`).
    Family,
}

/// A labelled construction point (O, A, B, B1, C, E, O11, O12, …).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct NamedPoint {
    pub name: String,
    pub at: P2,
}

/// A closed profile with its construction points and the soil slice OPQR it is drawn for.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Profile {
    pub kind: ProfileKind,
    pub segments: Vec<Segment>,
    pub points: Vec<NamedPoint>,
    /// Soil slice corners O, P, Q, R [m].
    pub slice: [P2; 4],
}

/// Why a profile cannot be drawn.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ProfileError {
    #[error("profile not constructible: {0}")]
    NotConstructible(String),
}

impl Profile {
    /// Closed boundary polygon with spacing ≤ `h` (first point O, not repeated at the end).
    pub fn polygon(&self, h: f64) -> Vec<P2> {
        let mut pts = Vec::new();
        for s in &self.segments {
            s.sample(h, &mut pts);
        }
        pts
    }

    /// Named point lookup.
    pub fn point(&self, name: &str) -> Option<P2> {
        self.points.iter().find(|p| p.name == name).map(|p| p.at)
    }

    /// Highest z on the profile [m] (the default zmax of the directrix).
    pub fn top(&self) -> f64 {
        self.polygon(self.perimeter() / 4000.0)
            .iter()
            .fold(f64::MIN, |m, p| m.max(p[1]))
    }

    /// Perimeter [m].
    pub fn perimeter(&self) -> f64 {
        self.segments.iter().map(|s| s.length()).sum()
    }

    /// Check the drawn profile is a simple closed curve above the cutting edge; names what is broken.
    pub fn validate(&self) -> Result<(), ProfileError> {
        let per = self.perimeter();
        let poly = self.polygon(per / 1500.0);
        let tol = 1e-9 * per;
        if let Some(p) = poly.iter().find(|p| p[1] < -tol) {
            return Err(ProfileError::NotConstructible(format!(
                "the profile dips below the cutting edge (z = {:.2} mm at x = {:.2} mm)",
                p[1] * 1e3,
                p[0] * 1e3
            )));
        }
        if polygon_signed_area(&poly).abs() < 1e-6 * per * per {
            return Err(ProfileError::NotConstructible(
                "the profile encloses no area".into(),
            ));
        }
        if let Some((i, j)) = first_self_intersection(&poly) {
            return Err(ProfileError::NotConstructible(format!(
                "the profile crosses itself near ({:.1}, {:.1}) mm and ({:.1}, {:.1}) mm",
                poly[i][0] * 1e3,
                poly[i][1] * 1e3,
                poly[j][0] * 1e3,
                poly[j][1] * 1e3
            )));
        }
        Ok(())
    }
}

/// Shoelace signed area of a closed polygon (positive counter-clockwise).
pub fn polygon_signed_area(poly: &[P2]) -> f64 {
    let n = poly.len();
    (0..n)
        .map(|i| {
            let a = poly[i];
            let b = poly[(i + 1) % n];
            a[0] * b[1] - b[0] * a[1]
        })
        .sum::<f64>()
        * 0.5
}

fn orient(a: P2, b: P2, c: P2) -> f64 {
    (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
}

/// First pair of non-adjacent edges (i, i+1) and (j, j+1) of a closed polygon that properly intersect.
pub fn first_self_intersection(poly: &[P2]) -> Option<(usize, usize)> {
    let n = poly.len();
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + 1) % n]);
        for j in i + 2..n {
            if i == 0 && j == n - 1 {
                continue; // adjacent through the closing edge
            }
            let (c, d) = (poly[j], poly[(j + 1) % n]);
            if a[0].max(b[0]) < c[0].min(d[0])
                || c[0].max(d[0]) < a[0].min(b[0])
                || a[1].max(b[1]) < c[1].min(d[1])
                || c[1].max(d[1]) < a[1].min(b[1])
            {
                continue;
            }
            let o1 = orient(a, b, c);
            let o2 = orient(a, b, d);
            let o3 = orient(c, d, a);
            let o4 = orient(c, d, b);
            if o1 * o2 < 0.0 && o3 * o4 < 0.0 {
                return Some((i, j));
            }
        }
    }
    None
}

/// Point-in-polygon by the even–odd rule.
pub fn contains(poly: &[P2], p: P2) -> bool {
    let n = poly.len();
    let mut inside = false;
    let mut j = n - 1;
    for i in 0..n {
        let (a, b) = (poly[i], poly[j]);
        if (a[1] > p[1]) != (b[1] > p[1]) {
            let x = a[0] + (p[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1]);
            if p[0] < x {
                inside = !inside;
            }
        }
        j = i;
    }
    inside
}

/// Landside point A: where the line from O at the clearance angle ε (measured from OZ) meets the circle of
/// radius `r1` about `centre`. O must lie inside that circle.
pub fn landside_point(centre: P2, r1: f64, eps: f64) -> Result<P2, ProfileError> {
    let d = [eps.sin(), eps.cos()];
    let dist_o = centre[0].hypot(centre[1]);
    if dist_o >= r1 {
        return Err(ProfileError::NotConstructible(format!(
            "the arc radius R1 = h + Δh = {:.2} mm does not reach past the share point O \
             (|O − turning point| = {:.2} mm); increase Δh or move the turning point",
            r1 * 1e3,
            dist_o * 1e3
        )));
    }
    // |s d − c|² = r1²  →  s² − 2 s (d·c) + |c|² − r1² = 0, take the positive root.
    let dc = d[0] * centre[0] + d[1] * centre[1];
    let s = dc + (dc * dc - dist_o * dist_o + r1 * r1).sqrt();
    Ok([s * d[0], s * d[1]])
}

/// Rotate point `p` about `c` by angle `phi` [rad] (counter-clockwise positive).
pub fn rotate(p: P2, c: P2, phi: f64) -> P2 {
    let (s, co) = phi.sin_cos();
    let v = [p[0] - c[0], p[1] - c[1]];
    [c[0] + co * v[0] - s * v[1], c[1] + s * v[0] + co * v[1]]
}

/// Polar angle of `p` about `c`, in (−π, π].
pub fn polar(p: P2, c: P2) -> f64 {
    (p[1] - c[1]).atan2(p[0] - c[0])
}

/// Normalise an angle to (−π, π].
pub fn wrap(a: f64) -> f64 {
    let mut a = a % (2.0 * PI);
    if a <= -PI {
        a += 2.0 * PI;
    }
    if a > PI {
        a -= 2.0 * PI;
    }
    a
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn landside_point_design_numbers() {
        // docs/design.md §2: modified, R1 = h = 291.548 mm about R = (250, 0), ε = 5° → A = (15.11, 172.70) mm.
        let h = 0.150f64.hypot(0.250);
        let a = landside_point([0.25, 0.0], h, 5f64.to_radians()).unwrap();
        assert!((a[0] - 0.01511).abs() < 1e-5 && (a[1] - 0.17270).abs() < 1e-5);
        assert!(landside_point([0.25, 0.0], 0.2, 0.1).is_err());
    }

    #[test]
    fn rotation_of_the_share_point() {
        // O rotated about R = (250, 0) clockwise by 180° − δ, δ = asin(150/250): C = (450, 150) mm.
        let delta = (0.6f64).asin();
        let c = rotate([0.0, 0.0], [0.25, 0.0], -(PI - delta));
        assert!((c[0] - 0.45).abs() < 1e-12 && (c[1] - 0.15).abs() < 1e-12);
    }

    #[test]
    fn polygon_helpers() {
        let sq = vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
        assert!((polygon_signed_area(&sq) - 1.0).abs() < 1e-15);
        assert!(contains(&sq, [0.5, 0.5]) && !contains(&sq, [1.5, 0.5]));
        assert!(first_self_intersection(&sq).is_none());
        let bow = vec![[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]];
        assert!(first_self_intersection(&bow).is_some());
    }

    #[test]
    fn ellipse_length() {
        // Circle as an ellipse: quarter length π r / 2.
        let e = Segment::Ellipse {
            centre: [0.0, 0.0],
            semi_x: 1.0,
            semi_z: 1.0,
            start: PI / 2.0,
            end: 0.0,
            tilt: 0.0,
        };
        assert!((e.length() - PI / 2.0).abs() < 1e-5);
    }
}
