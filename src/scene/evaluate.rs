//! Reduce a ploughing run to the paper's metrics (docs/design.md §3–§5): forces per bottom over the steady window,
//! Archard wear per bottom, mean furrow widths, and the inversion index of the left and centre furrows.
//!
//! Rules (each a named value here, documented where the paper is silent):
//! - steady window: `metrics::steady::SteadyWindow` on each bottom's own front travel, the middle half of the
//!   stretch where it is fully in the soil (paper: "average forces are calculated for the middle region of the
//!   total travel");
//! - traced stretch of each furrow's inversion index: every bed y its bottom and those ahead cut at steady state
//!   and whose soil had landed when the run stopped (`scene::traced`, docs/design.md §5); furrow widths are
//!   read on the left furrow's stretch, where all three bottoms have passed and thrown their soil;
//! - target slice of a furrow: starts at the bottom's landside, width = its mean furrow width, or the cut width
//!   b when the next bottom's slice has filled it (paper: "the width of the target slice is equal to the mean
//!   width of furrow formed W1 and W2").

use super::bed::Bed;
use super::plough::{steady_window, PloughRun, PloughSpec};
use super::traced::{check, stretches, TracedStretch};
use super::SceneError;
use crate::metrics::forces::{ForceSeries, ForceSource, ForceStats};
use crate::metrics::furrow::{mean_furrow_width, FurrowRule, ProfileGrid};
use crate::metrics::inversion::{
    assign_tracers, inversion_index, plough_inversion, InversionRegions, PloughInversion,
    TargetSlice, Tracers,
};
use crate::metrics::inversion_error::{inversion_error, InversionError};
use crate::metrics::wear::{archard_wear, ArchardParams};
use serde::{Deserialize, Serialize};

/// Slab length of the inversion index's batch-means error, in particle diameters (`metrics::inversion_error`):
/// long enough that neighbouring slabs share few contacts (the result reports the residuals' lag-1
/// correlation to check it).
pub const SLAB_DIAMETERS: f64 = 4.0;

/// The standard errors of the two furrows' inversion indices.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct PloughInversionError {
    pub left: InversionError,
    pub centre: InversionError,
}

/// One bottom's metrics.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct BottomMetrics {
    pub name: String,
    pub landside_x_m: f64,
    /// Lateral, draft, vertical: mean ± std and batch-means standard error over the steady window [N].
    pub force: ForceStats,
    /// Σ Archard depth over triangles [mm] (the paper's "total wear").
    pub wear_total_depth_mm: f64,
    pub wear_volume_mm3: f64,
    pub wear_max_depth_mm: f64,
    /// Mean width of the furrow it leaves open [m]; `None` when the next bottom filled it.
    pub furrow_width_m: Option<f64>,
}

/// Everything one ploughing evaluation measures.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct PloughMetrics {
    /// Right, centre, left.
    pub bottoms: Vec<BottomMetrics>,
    pub inversion: PloughInversion,
    /// Standard errors, tracer counts and slabs of the inversion indices.
    pub inversion_error: PloughInversionError,
    /// Σ |mean draft| of the three bottoms [N].
    pub draft_total_n: f64,
    /// Σ wear depth of the three bottoms [mm].
    pub wear_total_mm: f64,
    /// Traced stretch of each furrow along travel (bed y) and its allowances [m].
    pub traced_y_m: TracedStretch,
    /// Target slice widths used for the left and centre furrows [m].
    pub slice_width_left_m: f64,
    pub slice_width_centre_m: f64,
}

/// Compute the metrics of `run` on `bed`.
pub fn evaluate(
    bed: &Bed,
    spec: &PloughSpec,
    run: &PloughRun,
    archard: &ArchardParams,
) -> Result<PloughMetrics, SceneError> {
    evaluate_with(bed, spec, run, archard, &InversionRegions::default())
}

/// Forces over each bottom's own steady window and Archard wear, without furrow widths (`None`): what needs
/// no traced stretch.
pub fn bottom_loads(
    spec: &PloughSpec,
    run: &PloughRun,
    archard: &ArchardParams,
) -> Result<Vec<BottomMetrics>, SceneError> {
    let mut bottoms = Vec::new();
    for t in &run.bottoms {
        let series = ForceSeries::from_vectors(&t.travel_m, &t.force_n, ForceSource::SoilOnTool)?;
        // Batch means need at least two samples a batch: short windows get fewer batches (≥ 2, ≤ 20).
        let mut window = steady_window(t.final_travel_m, run.tool_length_m);
        let (ws, we) = window.bounds()?;
        let n = t.travel_m.iter().filter(|&&y| y >= ws && y <= we).count();
        window.batches = (n / 4).clamp(2, 20);
        let force = series.steady(&window)?;
        let wear = archard_wear(&spec.tool, &t.tri_archard, archard)?;
        bottoms.push(BottomMetrics {
            name: t.name.clone(),
            landside_x_m: t.landside_x_m,
            force,
            wear_total_depth_mm: wear.total_depth_mm,
            wear_volume_mm3: wear.total_volume_mm3,
            wear_max_depth_mm: wear.max_depth_mm,
            furrow_width_m: None,
        });
    }
    Ok(bottoms)
}

/// As [`evaluate`] with the inversion index's region boundaries `regions`. Refuses a run whose traced
/// stretches are too short for the inversion index's error (`scene::traced::check`).
pub fn evaluate_with(
    bed: &Bed,
    spec: &PloughSpec,
    run: &PloughRun,
    archard: &ArchardParams,
    regions: &InversionRegions,
) -> Result<PloughMetrics, SceneError> {
    let bs = &bed.spec;
    let a = spec.working_depth_m;
    let b = spec.cut_width_m;
    let finals: Vec<f64> = run.bottoms.iter().map(|t| t.final_travel_m).collect();
    let stretch = stretches(spec, &finals);
    let slab = SLAB_DIAMETERS * 2.0 * bs.radius_m;
    check(&stretch, slab, bs.length_m)?;
    let traced = stretch.left_y_m;
    let grid = ProfileGrid {
        x_min_m: 0.0,
        x_max_m: bs.width_m,
        y_min_m: traced.0,
        y_max_m: traced.1,
        // At least 1.25 particle diameters (finer bins see the gaps between particles).
        bin_width_m: (2.5 * bs.radius_m).max(0.005),
    };
    // Furrow widths are read on slabs along travel; at least two slabs in the traced stretch.
    let mut rule = FurrowRule::default();
    rule.slab_length_m = rule.slab_length_m.min(0.5 * (traced.1 - traced.0));
    let mut bottoms = bottom_loads(spec, run, archard)?;
    for (m, t) in bottoms.iter_mut().zip(&run.bottoms) {
        let furrow = mean_furrow_width(
            &run.final_positions,
            &bed.radii,
            &grid,
            &rule,
            bs.depth_m,
            a,
            (t.landside_x_m, t.landside_x_m + b),
        )?;
        m.furrow_width_m = furrow.mean_m;
    }
    let masses = bed.masses();
    let slice = |k: usize| -> (TargetSlice, f64) {
        let w = bottoms[k].furrow_width_m.unwrap_or(b);
        let y = stretch.of(k);
        (
            TargetSlice {
                x_left_m: run.bottoms[k].landside_x_m,
                width_m: w,
                bed_top_z_m: bs.depth_m,
                working_depth_m: a,
                y_min_m: y.0,
                y_max_m: y.1,
            },
            w,
        )
    };
    let (sl, wl) = slice(2);
    let (sc, wc) = slice(1);
    let tl = assign_tracers(&bed.positions, &masses, &sl, regions)?;
    let tc = assign_tracers(&bed.positions, &masses, &sc, regions)?;
    // A slice without tracers is named with its bounds (and the furrow width that sized it).
    let named = |e: crate::metrics::MetricsError, furrow: &str, s: &TargetSlice, t: &Tracers| {
        SceneError::Invalid(format!(
            "{furrow} furrow: {e}; slice x {:.4} + {:.4} m (measured furrow width), y {:.4} … {:.4} m, {} tracers",
            s.x_left_m,
            s.width_m,
            s.y_min_m,
            s.y_max_m,
            t.particles.len()
        ))
    };
    inversion_index(&tl, &run.final_positions).map_err(|e| named(e, "left", &sl, &tl))?;
    inversion_index(&tc, &run.final_positions).map_err(|e| named(e, "centre", &sc, &tc))?;
    let inversion = plough_inversion(&tl, &tc, &run.final_positions)?;
    let error = |t, i| inversion_error(t, &bed.positions, &run.final_positions, i, slab);
    let inversion_error = PloughInversionError {
        left: error(&tl, &inversion.left)?,
        centre: error(&tc, &inversion.centre)?,
    };
    Ok(PloughMetrics {
        inversion_error,
        draft_total_n: bottoms.iter().map(|m| m.force.draft.mean.abs()).sum(),
        wear_total_mm: bottoms.iter().map(|m| m.wear_total_depth_mm).sum(),
        bottoms,
        inversion,
        traced_y_m: stretch,
        slice_width_left_m: wl,
        slice_width_centre_m: wc,
    })
}
