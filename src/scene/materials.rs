//! DEM material table from a soil file: soil = material 0, steel = material 1 (docs/design.md §3 table).

use super::SceneError;
use crate::config::soil::{LeverArm as CfgLever, RollingModel as CfgRolling, SoilFile};
use crate::dem::{Interaction, LeverArm, Material, MaterialTable, RollingModel, SOIL, STEEL};

/// Soil and steel materials and the soil–soil / soil–steel interactions of `soil`.
pub fn material_table(soil: &SoilFile) -> Result<(MaterialTable, RollingModel), SceneError> {
    let p = &soil.particles;
    let t = &soil.tool;
    let mats = vec![
        Material {
            density: p.density_kg_m3,
            youngs_modulus: p.youngs_modulus_pa,
            poisson_ratio: p.poisson_ratio,
        },
        Material {
            density: t.density_kg_m3,
            youngs_modulus: t.youngs_modulus_pa,
            poisson_ratio: t.poisson_ratio,
        },
    ];
    // Indices follow the engine's constants SOIL = 0, STEEL = 1.
    let _ = (SOIL, STEEL);
    let pair = |s: &crate::config::soil::PairSection| Interaction {
        restitution: s.restitution,
        friction: s.friction_coefficient,
        rolling_friction: s.rolling_friction_coefficient,
        cohesion_energy_density: s.cohesion_energy_density_j_m3,
    };
    let mut table = MaterialTable::new(mats, pair(&soil.soil_tool))?;
    table.set_interaction(SOIL, SOIL, pair(&soil.soil_soil))?;
    table.set_interaction(SOIL, STEEL, pair(&soil.soil_tool))?;
    // Steel–steel never touches (tools are rigid and do not collide); keep the soil–tool values.
    let rolling = match soil.models.rolling {
        CfgRolling::None => RollingModel::None,
        CfgRolling::Epsd2 => RollingModel::Epsd2,
        CfgRolling::Cdt => RollingModel::Cdt(match soil.models.rolling_lever_arm {
            CfgLever::ContactDistance => LeverArm::ContactDistance,
            CfgLever::EffectiveRadius => LeverArm::EffectiveRadius,
        }),
    };
    Ok((table, rolling))
}
