//! Materials and material-pair interaction parameters (docs/design.md §3, the paper's table as default).
//!
//! Effective values (docs/design.md §3): 1/E* = (1−νi²)/Ei + (1−νj²)/Ej,
//! G* = 1/((2−νi)/Gi + (2−νj)/Gj) with G = E/(2(1+ν)), β = ln e / sqrt(ln² e + π²).

use super::error::{check_positive, check_range, DemError, DemResult};

/// Index of the soil material in [`MaterialTable::paper`].
pub const SOIL: usize = 0;
/// Index of the steel (plough) material in [`MaterialTable::paper`].
pub const STEEL: usize = 1;

/// Bulk properties of one material.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    /// Density ρ [kg/m³].
    pub density: f64,
    /// Young's modulus E [Pa].
    pub youngs_modulus: f64,
    /// Poisson's ratio ν [-].
    pub poisson_ratio: f64,
}

impl Material {
    /// Shear modulus G = E / (2(1+ν)) [Pa].
    pub fn shear_modulus(&self) -> f64 {
        self.youngs_modulus / (2.0 * (1.0 + self.poisson_ratio))
    }
    fn validate(&self) -> DemResult<()> {
        check_positive("material density", self.density)?;
        check_positive("material youngs_modulus", self.youngs_modulus)?;
        check_range("material poisson_ratio", self.poisson_ratio, 0.0, 0.49)
    }
}

/// Interaction parameters of one (unordered) material pair.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Interaction {
    /// Coefficient of restitution e ∈ (0, 1].
    pub restitution: f64,
    /// Sliding (Coulomb) friction μs.
    pub friction: f64,
    /// Rolling friction μr.
    pub rolling_friction: f64,
    /// Cohesion energy density Γ [J/m³] of the linear (`sjkr`) cohesion.
    pub cohesion_energy_density: f64,
}

impl Interaction {
    fn validate(&self) -> DemResult<()> {
        check_range("interaction restitution", self.restitution, 1e-6, 1.0)?;
        check_range("interaction friction", self.friction, 0.0, 1e3)?;
        check_range(
            "interaction rolling_friction",
            self.rolling_friction,
            0.0,
            1e3,
        )?;
        check_range(
            "interaction cohesion_energy_density",
            self.cohesion_energy_density,
            0.0,
            1e12,
        )
    }
}

/// The materials of a simulation and the interaction of every pair.
#[derive(Clone, Debug, PartialEq)]
pub struct MaterialTable {
    /// Materials, addressed by index.
    pub materials: Vec<Material>,
    /// Row-major n×n symmetric interaction table.
    interactions: Vec<Interaction>,
}

impl MaterialTable {
    /// A table of `materials` where every pair uses `default`.
    pub fn new(materials: Vec<Material>, default: Interaction) -> DemResult<Self> {
        if materials.is_empty() {
            return Err(DemError::InvalidParameter {
                name: "material count",
                value: 0.0,
                allowed: ">= 1".into(),
            });
        }
        for m in &materials {
            m.validate()?;
        }
        default.validate()?;
        let n = materials.len();
        Ok(Self {
            materials,
            interactions: vec![default; n * n],
        })
    }

    /// The paper's table (soil index [`SOIL`], steel index [`STEEL`]): soil ρ=2600, ν=0.3, E=0.1 GPa;
    /// steel ρ=7850, ν=0.3, E=205.4 GPa; e=0.5, μ=0.5, μr=0.2 for both pairs; Γss=30 000 J/m³, Γsp=0.
    pub fn paper() -> Self {
        let soil = Material {
            density: 2600.0,
            youngs_modulus: 1.0e8,
            poisson_ratio: 0.3,
        };
        let steel = Material {
            density: 7850.0,
            youngs_modulus: 205.4e9,
            poisson_ratio: 0.3,
        };
        let base = Interaction {
            restitution: 0.5,
            friction: 0.5,
            rolling_friction: 0.2,
            cohesion_energy_density: 0.0,
        };
        let mut t = Self::new(vec![soil, steel], base).expect("paper table is valid");
        t.set_interaction(
            SOIL,
            SOIL,
            Interaction {
                cohesion_energy_density: 30_000.0,
                ..base
            },
        )
        .expect("indices valid");
        t
    }

    /// Number of materials.
    pub fn len(&self) -> usize {
        self.materials.len()
    }

    /// True when the table holds no material (never, after construction).
    pub fn is_empty(&self) -> bool {
        self.materials.is_empty()
    }

    /// Sets the interaction of the pair (a, b) (and (b, a)).
    pub fn set_interaction(&mut self, a: usize, b: usize, it: Interaction) -> DemResult<()> {
        self.check_index(a)?;
        self.check_index(b)?;
        it.validate()?;
        let n = self.len();
        self.interactions[a * n + b] = it;
        self.interactions[b * n + a] = it;
        Ok(())
    }

    /// The interaction of the pair (a, b).
    pub fn interaction(&self, a: usize, b: usize) -> &Interaction {
        &self.interactions[a * self.len() + b]
    }

    /// Error unless `i` is a material index of this table.
    pub fn check_index(&self, i: usize) -> DemResult<()> {
        if i < self.len() {
            Ok(())
        } else {
            Err(DemError::UnknownMaterial {
                index: i,
                count: self.len(),
            })
        }
    }

    /// Validates every material and interaction.
    pub fn validate(&self) -> DemResult<()> {
        for m in &self.materials {
            m.validate()?;
        }
        for it in &self.interactions {
            it.validate()?;
        }
        Ok(())
    }

    /// Precomputed contact parameters of every pair, row-major.
    pub(crate) fn pair_params(&self) -> Vec<PairParams> {
        let n = self.len();
        let mut out = Vec::with_capacity(n * n);
        for a in 0..n {
            for b in 0..n {
                out.push(PairParams::new(
                    &self.materials[a],
                    &self.materials[b],
                    self.interaction(a, b),
                ));
            }
        }
        out
    }
}

impl Default for MaterialTable {
    fn default() -> Self {
        Self::paper()
    }
}

/// Effective Young's modulus E* of two materials (docs/design.md §3).
pub fn effective_youngs(a: &Material, b: &Material) -> f64 {
    1.0 / ((1.0 - a.poisson_ratio * a.poisson_ratio) / a.youngs_modulus
        + (1.0 - b.poisson_ratio * b.poisson_ratio) / b.youngs_modulus)
}

/// Effective shear modulus G* of two materials (docs/design.md §3).
pub fn effective_shear(a: &Material, b: &Material) -> f64 {
    1.0 / ((2.0 - a.poisson_ratio) / a.shear_modulus()
        + (2.0 - b.poisson_ratio) / b.shear_modulus())
}

/// Damping ratio β = ln e / sqrt(ln² e + π²) (≤ 0; 0 for e = 1).
pub fn damping_beta(restitution: f64) -> f64 {
    let l = restitution.ln();
    l / (l * l + std::f64::consts::PI * std::f64::consts::PI).sqrt()
}

/// Contact constants of one material pair, precomputed once.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct PairParams {
    pub e_star: f64,
    pub g_star: f64,
    /// −2 sqrt(5/6) β ≥ 0: the damping coefficient is `damp · sqrt(S · m*)`.
    pub damp: f64,
    pub mu: f64,
    pub mu_r: f64,
    pub cohesion: f64,
    /// St / Sn = 4 G* / E*.
    pub t_ratio: f64,
    /// sqrt(4 G* / E*).
    pub sqrt_t_ratio: f64,
}

impl PairParams {
    fn new(a: &Material, b: &Material, it: &Interaction) -> Self {
        let (e_star, g_star) = (effective_youngs(a, b), effective_shear(a, b));
        Self {
            e_star,
            g_star,
            t_ratio: 4.0 * g_star / e_star,
            sqrt_t_ratio: (4.0 * g_star / e_star).sqrt(),
            damp: -2.0 * (5.0f64 / 6.0).sqrt() * damping_beta(it.restitution),
            mu: it.friction,
            mu_r: it.rolling_friction,
            cohesion: it.cohesion_energy_density,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn effective_values_of_identical_materials() {
        // Two equal materials: E* = E / (2(1−ν²)) and G* = G / (2(2−ν)) exactly (algebra of docs/design.md §3).
        let t = MaterialTable::paper();
        let s = t.materials[SOIL];
        let e = effective_youngs(&s, &s);
        assert!((e - 1e8 / (2.0 * 0.91)).abs() < 1e-6 * e);
        let g = effective_shear(&s, &s);
        assert!((g - s.shear_modulus() / (2.0 * 1.7)).abs() < 1e-6 * g);
        // β(1) = 0 (no damping), β(0.5) = ln 0.5 / sqrt(ln²0.5 + π²) = −0.21545 (hand value, 5 digits).
        assert_eq!(damping_beta(1.0), 0.0);
        assert!((damping_beta(0.5) + 0.21545).abs() < 1e-5);
    }

    #[test]
    fn paper_table_values() {
        let t = MaterialTable::paper();
        assert_eq!(t.interaction(SOIL, SOIL).cohesion_energy_density, 30_000.0);
        assert_eq!(t.interaction(SOIL, STEEL).cohesion_energy_density, 0.0);
        assert_eq!(t.interaction(STEEL, SOIL).rolling_friction, 0.2);
        assert_eq!(t.materials[STEEL].youngs_modulus, 205.4e9);
        assert!(t.check_index(2).is_err());
        let bad = Interaction {
            restitution: 1.5,
            friction: 0.5,
            rolling_friction: 0.1,
            cohesion_energy_density: 0.0,
        };
        assert!(matches!(
            MaterialTable::new(vec![t.materials[SOIL]], bad),
            Err(DemError::InvalidParameter { .. })
        ));
    }
}
