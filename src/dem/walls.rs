//! Axis-aligned plane walls with the particle–wall contact law (R* = Ri, m* = mi; docs/design.md §3).

use super::error::{DemError, DemResult};

/// An infinite axis-aligned plane; particles live on the side its normal points to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AxisWall {
    /// 0 = x, 1 = y, 2 = z.
    pub axis: usize,
    /// Plane coordinate [m].
    pub position: f64,
    /// +1: particles live at coordinates above `position` (normal +axis); −1: below.
    pub side: f64,
}

impl AxisWall {
    /// A wall at `axis = position` with particles on the `+` side when `positive_side`.
    pub fn new(axis: usize, position: f64, positive_side: bool) -> Self {
        Self {
            axis,
            position,
            side: if positive_side { 1.0 } else { -1.0 },
        }
    }

    /// The five walls of an open-top box [lo, hi] (floor and four sides).
    pub fn open_box(lo: [f64; 3], hi: [f64; 3]) -> Vec<AxisWall> {
        vec![
            AxisWall::new(2, lo[2], true),
            AxisWall::new(0, lo[0], true),
            AxisWall::new(0, hi[0], false),
            AxisWall::new(1, lo[1], true),
            AxisWall::new(1, hi[1], false),
        ]
    }

    /// Signed centre–plane distance of a point (positive on the particle side).
    #[inline(always)]
    pub fn distance(&self, x: [f64; 3]) -> f64 {
        self.side * (x[self.axis] - self.position)
    }

    /// Unit normal from a particle toward the wall.
    #[inline(always)]
    pub fn toward(&self) -> [f64; 3] {
        let mut n = [0.0; 3];
        n[self.axis] = -self.side;
        n
    }

    pub(crate) fn validate(&self) -> DemResult<()> {
        if self.axis > 2 || !self.position.is_finite() || self.side.abs() != 1.0 {
            return Err(DemError::InvalidParameter {
                name: "wall axis/position/side",
                value: self.axis as f64,
                allowed: "axis 0..=2, finite position, side ±1".into(),
            });
        }
        Ok(())
    }
}
