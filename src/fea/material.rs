//! Shell material and cross-section: linear-elastic isotropic plate of uniform thickness.
//!
//! Plane-stress constitutive matrix Dm = E/(1−ν²)·[[1,ν,0],[ν,1,0],[0,0,(1−ν)/2]] (Voigt xx, yy, xy
//! with engineering shear strain); bending rigidity D = E t³ / (12 (1−ν²)) (Timoshenko &
//! Woinowsky-Krieger, *Theory of Plates and Shells*, 1959, eq. 3).

use serde::{Deserialize, Serialize};

use super::membrane::Membrane;
use super::FeaError;

/// Isotropic linear-elastic material of the plate.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ShellMaterial {
    /// Young's modulus E [Pa].
    pub youngs_pa: f64,
    /// Poisson's ratio ν [-].
    pub poisson: f64,
    /// Yield strength used for the safety factor [Pa].
    pub yield_pa: f64,
}

impl Default for ShellMaterial {
    /// Structural steel as in the founding paper (E = 205.4 GPa, ν = 0.3, yield 240 MPa; docs/design.md §3, §6).
    fn default() -> Self {
        ShellMaterial {
            youngs_pa: 205.4e9,
            poisson: 0.3,
            yield_pa: 240e6,
        }
    }
}

/// Default plate thickness [m]: 2 mm.
///
/// Real mouldboards are pressed from 6–8 mm steel plate; the paper's DEM runs at 1/4 scale
/// (docs/design.md §2), which gives 1.5–2 mm. We take the 8 mm end (2 mm) because the paper's own FE model
/// is a solid meshed with 0.5 mm second-order tetrahedra, i.e. about four elements through a plate of
/// this thickness. A thinner plate raises bending stress roughly as 1/t², so this is a named field.
pub const DEFAULT_THICKNESS_M: f64 = 2.0e-3;

/// Default drilling-stiffness factor α (see [`ShellSection::drilling_factor`]).
pub const DEFAULT_DRILLING_FACTOR: f64 = 1.0e-3;

/// Cross-section of the shell: thickness, membrane element and the drilling penalty.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct ShellSection {
    /// Plate thickness t [m] (default [`DEFAULT_THICKNESS_M`]).
    pub thickness_m: f64,
    /// Membrane element (default Allman's triangle with vertex rotations).
    pub membrane: Membrane,
    /// Drilling penalty α: the rotation about the element normal is tied to the in-plane rotation
    /// ω = ½(∂v/∂x − ∂u/∂y) with energy ½ α G t Σᵢ (A/3)(θzᵢ − ω)² (CST, nodal quadrature) or
    /// ½ α G t A (θ̄ − ω_c)² (Allman, centroid) (Hughes & Brezzi 1989 penalty). Small α only
    /// removes the singular or spurious drilling mode; it must stay ≪ 1 to avoid membrane locking
    /// with the CST (default 1e-3).
    pub drilling_factor: f64,
}

impl Default for ShellSection {
    fn default() -> Self {
        ShellSection {
            thickness_m: DEFAULT_THICKNESS_M,
            membrane: Membrane::default(),
            drilling_factor: DEFAULT_DRILLING_FACTOR,
        }
    }
}

fn check(name: &'static str, value: f64, ok: bool, allowed: &'static str) -> Result<(), FeaError> {
    if ok && value.is_finite() {
        Ok(())
    } else {
        Err(FeaError::OutOfRange {
            name,
            value,
            allowed,
        })
    }
}

impl ShellMaterial {
    /// Checks every field against its physical range.
    pub fn validate(&self) -> Result<(), FeaError> {
        check("youngs_pa", self.youngs_pa, self.youngs_pa > 0.0, "> 0 Pa")?;
        check(
            "poisson",
            self.poisson,
            self.poisson > -1.0 && self.poisson < 0.5,
            "(-1, 0.5)",
        )?;
        check("yield_pa", self.yield_pa, self.yield_pa > 0.0, "> 0 Pa")
    }

    /// Shear modulus G = E / (2 (1+ν)) [Pa].
    pub fn shear_modulus_pa(&self) -> f64 {
        self.youngs_pa / (2.0 * (1.0 + self.poisson))
    }

    /// Plane-stress matrix Dm [Pa] (Voigt xx, yy, xy; engineering shear strain).
    pub fn plane_stress(&self) -> [[f64; 3]; 3] {
        let e = self.youngs_pa / (1.0 - self.poisson * self.poisson);
        let nu = self.poisson;
        [
            [e, e * nu, 0.0],
            [e * nu, e, 0.0],
            [0.0, 0.0, e * 0.5 * (1.0 - nu)],
        ]
    }

    /// Plate bending rigidity D = E t³ / (12 (1−ν²)) [N·m].
    pub fn bending_rigidity(&self, thickness_m: f64) -> f64 {
        self.youngs_pa * thickness_m.powi(3) / (12.0 * (1.0 - self.poisson * self.poisson))
    }
}

impl ShellSection {
    /// Checks every field against its allowed range.
    pub fn validate(&self) -> Result<(), FeaError> {
        check(
            "thickness_m",
            self.thickness_m,
            self.thickness_m > 0.0 && self.thickness_m < 1.0,
            "(0, 1) m",
        )?;
        check(
            "drilling_factor",
            self.drilling_factor,
            self.drilling_factor > 0.0 && self.drilling_factor <= 1.0,
            "(0, 1]",
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_bad_values_are_named() {
        ShellMaterial::default().validate().unwrap();
        ShellSection::default().validate().unwrap();
        let bad = ShellMaterial {
            poisson: 0.5,
            ..Default::default()
        };
        let msg = bad.validate().unwrap_err().to_string();
        assert!(msg.contains("poisson") && msg.contains("0.5"), "{msg}");
        let bad = ShellSection {
            thickness_m: f64::NAN,
            ..Default::default()
        };
        assert!(bad
            .validate()
            .unwrap_err()
            .to_string()
            .contains("thickness_m"));
    }
}
