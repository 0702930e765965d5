//! Flat-shell triangle: CST membrane + drilling penalty ([`super::membrane`]) superposed on the DKT
//! plate ([`super::dkt`]) in the element plane, rotated to the global frame (Zienkiewicz & Taylor,
//! *The Finite Element Method for Solid and Structural Mechanics*, 6th ed., §9.2: flat facet shells).
//!
//! Local frame: e₁ along corner 1→2, e₃ the unit normal (right-hand corner order), e₂ = e₃ × e₁.
//! Nodal DOF order, local and global alike: (u, v, w, θx, θy, θz); local = R·global per 3-vector with
//! R = [e₁; e₂; e₃], so K_global = Tᵀ K_local T with T = diag(R, …, R) (6 blocks).

use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

use super::material::{ShellMaterial, ShellSection};
use super::{dkt, membrane};

/// 18 × 18 element matrix.
pub type Mat18 = SMatrix<f64, 18, 18>;
/// 18-vector of element DOFs (3 nodes × 6).
pub type Vec18 = SVector<f64, 18>;

/// Element plane: rotation to local axes and the local 2D corner coordinates.
#[derive(Clone, Copy, Debug)]
pub struct LocalFrame {
    /// Rows e₁, e₂, e₃ (local = r · global).
    pub r: Matrix3<f64>,
    /// Corner coordinates in the element plane, corner 1 at the origin [m].
    pub xy: [[f64; 2]; 3],
    /// Area [m²].
    pub area: f64,
}

impl LocalFrame {
    /// Frame of a triangle with corners `p`; `None` when it is degenerate (area ≤ 1e-14 × longest side²).
    pub fn new(p: &[[f64; 3]; 3]) -> Option<LocalFrame> {
        let x1 = Vector3::from(p[0]);
        let a = Vector3::from(p[1]) - x1;
        let b = Vector3::from(p[2]) - x1;
        let n = a.cross(&b);
        let longest = a.norm().max(b.norm()).max((b - a).norm());
        let area = 0.5 * n.norm();
        if area.is_nan() || area <= 1e-14 * longest * longest {
            return None;
        }
        let e1 = a / a.norm();
        let e3 = n / n.norm();
        let e2 = e3.cross(&e1);
        let r = Matrix3::from_rows(&[e1.transpose(), e2.transpose(), e3.transpose()]);
        let xy = [[0.0, 0.0], [a.dot(&e1), 0.0], [b.dot(&e1), b.dot(&e2)]];
        Some(LocalFrame { r, xy, area })
    }

    /// T: global element DOFs → local element DOFs.
    pub fn transform(&self) -> Mat18 {
        let mut t = Mat18::zeros();
        for blk in 0..6 {
            t.fixed_view_mut::<3, 3>(3 * blk, 3 * blk)
                .copy_from(&self.r);
        }
        t
    }
}

/// Local indices of the membrane (u, v, θz) and plate (w, θx, θy) DOFs of corner i.
const MEMBRANE: [usize; 3] = [0, 1, 5];
const PLATE: [usize; 3] = [2, 3, 4];

/// Bending constitutive matrix Db = D·[[1,ν,0],[ν,1,0],[0,0,(1−ν)/2]] [N·m].
pub fn bending_matrix(mat: &ShellMaterial, t: f64) -> SMatrix<f64, 3, 3> {
    let dm = mat.plane_stress();
    SMatrix::<f64, 3, 3>::from_fn(|i, j| dm[i][j] * t * t * t / 12.0)
}

/// Element stiffness in the local frame (18 × 18).
pub fn local_stiffness(frame: &LocalFrame, mat: &ShellMaterial, sec: &ShellSection) -> Mat18 {
    let t = sec.thickness_m;
    let km = membrane::stiffness_of(
        sec.membrane,
        &frame.xy,
        &mat.plane_stress(),
        t,
        sec.drilling_factor * mat.shear_modulus_pa(),
    );
    let kb = dkt::stiffness(&frame.xy, &bending_matrix(mat, t));
    let mut k = Mat18::zeros();
    for i in 0..3 {
        for j in 0..3 {
            for a in 0..3 {
                for b in 0..3 {
                    k[(6 * i + MEMBRANE[a], 6 * j + MEMBRANE[b])] = km[(3 * i + a, 3 * j + b)];
                    k[(6 * i + PLATE[a], 6 * j + PLATE[b])] = kb[(3 * i + a, 3 * j + b)];
                }
            }
        }
    }
    k
}

/// Element stiffness in the global frame (18 × 18), K = Tᵀ K_local T, computed block by block
/// (Rᵀ K_ij R for each 3 × 3 block, T being block-diagonal).
pub fn global_stiffness(frame: &LocalFrame, mat: &ShellMaterial, sec: &ShellSection) -> Mat18 {
    let kl = local_stiffness(frame, mat, sec);
    let (r, rt) = (frame.r, frame.r.transpose());
    let mut kg = Mat18::zeros();
    for bi in 0..6 {
        for bj in 0..6 {
            let blk: Matrix3<f64> = kl.fixed_view::<3, 3>(3 * bi, 3 * bj).into_owned();
            kg.fixed_view_mut::<3, 3>(3 * bi, 3 * bj)
                .copy_from(&(rt * blk * r));
        }
    }
    kg
}

/// In-plane stresses (σxx, σyy, τxy) [Pa] in the local frame at the top (+t/2 along e₃) and bottom
/// (−t/2) fibres at area coordinates (ξ, η), from global element displacements `d`:
/// σ = Dm (ε + z κ) with ε the CST strain and κ the DKT curvature.
pub fn fibre_stresses(
    frame: &LocalFrame,
    mat: &ShellMaterial,
    sec: &ShellSection,
    d: &Vec18,
    xi: f64,
    eta: f64,
) -> ([f64; 3], [f64; 3]) {
    let q = frame.transform() * d;
    let t = sec.thickness_m;
    let mut qm = SVector::<f64, 9>::zeros();
    let mut qb = SVector::<f64, 9>::zeros();
    for i in 0..3 {
        for a in 0..3 {
            qm[3 * i + a] = q[6 * i + MEMBRANE[a]];
            qb[3 * i + a] = q[6 * i + PLATE[a]];
        }
    }
    let eps = membrane::strain_rows(sec.membrane, &frame.xy, [1.0 - xi - eta, xi, eta]) * qm;
    let kappa = dkt::curvature_matrix(&frame.xy, xi, eta) * qb;
    let dm = mat.plane_stress();
    let sig = |z: f64| {
        let mut s = [0.0; 3];
        for (i, si) in s.iter_mut().enumerate() {
            for j in 0..3 {
                *si += dm[i][j] * (eps[j] + z * kappa[j]);
            }
        }
        s
    };
    (sig(0.5 * t), sig(-0.5 * t))
}

/// Plane-stress von Mises stress √(σx² − σxσy + σy² + 3τ²) [Pa].
pub fn von_mises(s: &[f64; 3]) -> f64 {
    (s[0] * s[0] - s[0] * s[1] + s[1] * s[1] + 3.0 * s[2] * s[2]).sqrt()
}

/// Local plane stress (σxx, σyy, τxy) as a global tensor in Voigt order (xx, yy, zz, yz, xz, xy).
pub fn to_global_tensor(frame: &LocalFrame, s: &[f64; 3]) -> [f64; 6] {
    let sl = Matrix3::new(s[0], s[2], 0.0, s[2], s[1], 0.0, 0.0, 0.0, 0.0);
    let g = frame.r.transpose() * sl * frame.r;
    [
        g[(0, 0)],
        g[(1, 1)],
        g[(2, 2)],
        g[(1, 2)],
        g[(0, 2)],
        g[(0, 1)],
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An unconstrained flat-shell element has exactly the six rigid-body modes of a 3D body:
    /// membrane (2 translations + in-plane rotation, with θz tied to ω by the drilling penalty)
    /// and plate (w + two tilts). Checked on a triangle in a general 3D orientation; the zero
    /// eigenvalues are at rounding level (< 1e-10 of the largest; the drilling penalty α = 1e-3 is
    /// the smallest physical scale, ~1e-4 of the largest), the other twelve clearly positive.
    #[test]
    fn element_has_six_rigid_body_modes() {
        let p = [[0.01, 0.02, -0.03], [0.05, 0.01, 0.02], [0.0, 0.06, 0.04]];
        let frame = LocalFrame::new(&p).unwrap();
        for membrane in [
            super::membrane::Membrane::Allman,
            super::membrane::Membrane::Cst,
        ] {
            let sec = ShellSection {
                membrane,
                ..Default::default()
            };
            rigid_modes(
                &p,
                &global_stiffness(&frame, &ShellMaterial::default(), &sec),
            );
        }
    }

    fn rigid_modes(p: &[[f64; 3]; 3], k: &Mat18) {
        assert!((k - k.transpose()).amax() < 1e-9 * k.amax());
        let eig = k.symmetric_eigen().eigenvalues;
        let max = eig.amax();
        let mut sorted: Vec<f64> = eig.iter().map(|e| e / max).collect();
        sorted.sort_by(|a, b| a.partial_cmp(b).unwrap());
        assert!(sorted[..6].iter().all(|e| e.abs() < 1e-10), "{sorted:?}");
        assert!(sorted[6] > 1e-7, "{sorted:?}");
        // and the six modes are the rigid motions: K·(translation or rotation field) = 0.
        let c = Vector3::new(0.3, -0.2, 0.5);
        let omega = Vector3::new(0.7, -0.4, 0.9);
        let mut d = Vec18::zeros();
        for (i, pi) in p.iter().enumerate() {
            let u = c + omega.cross(&(Vector3::from(*pi)));
            for a in 0..3 {
                d[6 * i + a] = u[a];
                d[6 * i + 3 + a] = omega[a];
            }
        }
        assert!((k * d).amax() < 1e-10 * max * d.amax());
    }

    #[test]
    fn blockwise_transform_equals_full_product() {
        let p = [[0.0, 0.0, 0.0], [0.03, 0.01, 0.02], [0.005, 0.04, -0.01]];
        let f = LocalFrame::new(&p).unwrap();
        let (m, s) = (ShellMaterial::default(), ShellSection::default());
        let t = f.transform();
        let full = t.transpose() * local_stiffness(&f, &m, &s) * t;
        let k = global_stiffness(&f, &m, &s);
        assert!((full - k).amax() < 1e-12 * k.amax());
    }

    #[test]
    fn degenerate_triangle_has_no_frame() {
        assert!(LocalFrame::new(&[[0.0; 3], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]]).is_none());
    }

    #[test]
    fn von_mises_is_frame_invariant() {
        let p = [[0.0, 0.0, 0.0], [1.0, 0.5, 0.2], [0.1, 0.9, -0.3]];
        let f = LocalFrame::new(&p).unwrap();
        let s = [120e6, -40e6, 35e6];
        let g = to_global_tensor(&f, &s);
        // 3D von Mises of the rotated tensor equals the plane-stress formula.
        let vm3 = (0.5 * ((g[0] - g[1]).powi(2) + (g[1] - g[2]).powi(2) + (g[2] - g[0]).powi(2))
            + 3.0 * (g[3] * g[3] + g[4] * g[4] + g[5] * g[5]))
            .sqrt();
        assert!((vm3 - von_mises(&s)).abs() < 1e-9 * vm3);
    }
}
