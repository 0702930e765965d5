//! A tool's force series split into lateral (X), draft (Y) and vertical (Z) components, paper's signs.
//!
//! Sign convention (the paper's Table "Average Draft, Lateral and Vertical force on ploughs"): components of the
//! force the **soil exerts on the tool**, in the paper's axes (X lateral, + toward the thrown soil; Y travel,
//! the tool moves toward +Y; Z up). Soil resists the motion, so the draft F_y is negative (Lit, 1 m/s: −114.87,
//! −91.84, −72.24 N); soil thrown to +X pushes the tool toward −X (F_x < 0); soil lifted by the mouldboard
//! presses it down (F_z < 0, the paper's "vertical downward force" is reported negative). A DEM probe that
//! records the force the tool exerts on the soil is negated by [`ForceSource::ToolOnSoil`].

use serde::{Deserialize, Serialize};

use super::error::{all_finite3, same_len, MetricsError};
use super::steady::{steady_stats, SteadyStats, SteadyWindow};

/// What the recorded force vectors are.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ForceSource {
    /// Sum of contact forces acting on the tool's triangles (the paper's convention, kept as is).
    SoilOnTool,
    /// Force applied by the tool to the soil (negated: Newton's third law).
    ToolOnSoil,
}

/// One bottom's force series in the paper's sign convention [N], sampled at share-point travel `travel_m`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ForceSeries {
    /// Share-point travel coordinate of each sample [m].
    pub travel_m: Vec<f64>,
    /// Lateral force F_x [N] (soil on tool; negative when soil is thrown to +X).
    pub lateral_n: Vec<f64>,
    /// Draft force F_y [N] (soil on tool; negative while the tool advances toward +Y).
    pub draft_n: Vec<f64>,
    /// Vertical force F_z [N] (soil on tool; negative when pressed down).
    pub vertical_n: Vec<f64>,
}

impl ForceSeries {
    /// Split force vectors `[Fx, Fy, Fz]` recorded at `travel_m` into components with the paper's signs.
    pub fn from_vectors(
        travel_m: &[f64],
        force_n: &[[f64; 3]],
        source: ForceSource,
    ) -> Result<Self, MetricsError> {
        same_len(
            "ForceSeries::from_vectors",
            "travel_m",
            travel_m.len(),
            "force_n",
            force_n.len(),
        )?;
        all_finite3("force_n", force_n)?;
        let sign = match source {
            ForceSource::SoilOnTool => 1.0,
            ForceSource::ToolOnSoil => -1.0,
        };
        let comp = |k: usize| force_n.iter().map(|f| sign * f[k]).collect::<Vec<f64>>();
        Ok(ForceSeries {
            travel_m: travel_m.to_vec(),
            lateral_n: comp(0),
            draft_n: comp(1),
            vertical_n: comp(2),
        })
    }

    /// Steady-window statistics of each component under `rule`.
    pub fn steady(&self, rule: &SteadyWindow) -> Result<ForceStats, MetricsError> {
        Ok(ForceStats {
            lateral: steady_stats(&self.travel_m, &self.lateral_n, rule)?,
            draft: steady_stats(&self.travel_m, &self.draft_n, rule)?,
            vertical: steady_stats(&self.travel_m, &self.vertical_n, rule)?,
        })
    }
}

/// Steady-window statistics of one bottom's force components [N], paper's signs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ForceStats {
    /// Lateral F_x.
    pub lateral: SteadyStats,
    /// Draft F_y.
    pub draft: SteadyStats,
    /// Vertical F_z.
    pub vertical: SteadyStats,
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A block dragged toward +Y over a Coulomb floor while its curved face throws soil to +X: the soil on the
    /// block pushes back (−Y: friction μN plus a cutting term), sideways (−X) and down (−Z). Whatever the
    /// magnitudes, the paper's convention must give all three negative, and the tool-on-soil record must map to
    /// the same numbers. Values are exact (a sign flip), so the comparison is exact.
    #[test]
    fn paper_signs_from_either_record() {
        let (mu, normal, cut, side, down) = (0.5, 40.0, 60.0, 10.0, 20.0);
        let soil_on_tool = [-side, -(mu * normal + cut), -down];
        let travel: Vec<f64> = (0..1000).map(|i| i as f64 * 0.004).collect();
        let f_st = vec![soil_on_tool; travel.len()];
        let f_ts = vec![soil_on_tool.map(|c| -c); travel.len()];
        let a = ForceSeries::from_vectors(&travel, &f_st, ForceSource::SoilOnTool).unwrap();
        let b = ForceSeries::from_vectors(&travel, &f_ts, ForceSource::ToolOnSoil).unwrap();
        assert_eq!(a, b);
        assert!(a.draft_n.iter().all(|&d| d == -80.0));
        assert!(a.lateral_n.iter().all(|&d| d == -10.0));
        assert!(a.vertical_n.iter().all(|&d| d == -20.0));
        let st = a.steady(&SteadyWindow::new(0.0, 3.0, 0.3)).unwrap();
        // A constant series: the mean is the value to rounding, the spread and error vanish.
        assert!((st.draft.mean + 80.0).abs() < 1e-12);
        assert!(st.draft.std < 1e-12 && st.draft.std_error < 1e-12);
    }

    #[test]
    fn mismatch_and_nan_are_errors() {
        let t = [0.0, 1.0];
        assert!(matches!(
            ForceSeries::from_vectors(&t, &[[0.0; 3]], ForceSource::SoilOnTool),
            Err(MetricsError::LengthMismatch { .. })
        ));
        assert!(matches!(
            ForceSeries::from_vectors(
                &t,
                &[[0.0; 3], [0.0, f64::NAN, 0.0]],
                ForceSource::SoilOnTool
            ),
            Err(MetricsError::NonFinite { index: 1, .. })
        ));
    }
}
