//! The simulation's configuration, [`SimConfig`]: the world (domain, gravity, walls and their
//! material, materials, rolling model) and the stepping settings (time step, Verlet skin, stable-dt
//! and blow-up limits), with its validation.

use crate::dem::error::{check_positive, DemError, DemResult};
use crate::dem::materials::{MaterialTable, STEEL};
use crate::dem::rolling::RollingModel;
use crate::dem::timestep::StabilityLimits;
use crate::dem::vec3::{is_finite, norm, V3};
use crate::dem::walls::AxisWall;

/// Every setting of a simulation.
#[derive(Clone, Debug, PartialEq)]
pub struct SimConfig {
    /// Time step [s].
    pub dt: f64,
    /// Gravity [m/s²].
    pub gravity: V3,
    /// Lower corner of the domain [m]; a particle leaving the domain is an error.
    pub domain_lo: V3,
    /// Upper corner of the domain [m].
    pub domain_hi: V3,
    /// Verlet skin [m]: pairs with a gap below it are listed; the list is rebuilt after skin/2 of motion.
    pub skin: f64,
    /// Plane walls.
    pub walls: Vec<AxisWall>,
    /// Material index of the walls.
    pub wall_material: usize,
    /// Materials and pair interactions.
    pub materials: MaterialTable,
    /// Rolling-resistance model.
    pub rolling: RollingModel,
    /// Stable-dt and blow-up limits.
    pub limits: StabilityLimits,
}

impl SimConfig {
    /// Paper materials, gravity −9.81 ez, skin 1 mm, no walls (wall material steel), EDEM `cdt` rolling.
    pub fn new(dt: f64, domain_lo: V3, domain_hi: V3) -> Self {
        Self {
            dt,
            gravity: [0.0, 0.0, -9.81],
            domain_lo,
            domain_hi,
            skin: 0.001,
            walls: Vec::new(),
            wall_material: STEEL,
            materials: MaterialTable::paper(),
            rolling: RollingModel::default(),
            limits: StabilityLimits::default(),
        }
    }

    pub(super) fn validate(&self) -> DemResult<()> {
        check_positive("dt", self.dt)?;
        check_positive("skin", self.skin)?;
        if !is_finite(self.gravity) {
            return Err(DemError::InvalidParameter {
                name: "gravity",
                value: norm(self.gravity),
                allowed: "finite".into(),
            });
        }
        for k in 0..3 {
            let ext = self.domain_hi[k] - self.domain_lo[k];
            if !(ext.is_finite() && ext > 0.0) {
                return Err(DemError::InvalidParameter {
                    name: "domain extent (hi − lo)",
                    value: ext,
                    allowed: "finite and > 0 on every axis".into(),
                });
            }
        }
        if self.walls.len() > 32 {
            return Err(DemError::InvalidParameter {
                name: "wall count",
                value: self.walls.len() as f64,
                allowed: "at most 32".into(),
            });
        }
        for w in &self.walls {
            w.validate()?;
        }
        self.materials.validate()?;
        self.materials.check_index(self.wall_material)?;
        self.limits.validate()
    }
}
