//! `mbopt simulate`'s outputs: result table text, CSV force series, plots (forces vs distance, layer
//! histograms before/after, furrow profile, stress distribution), ParaView files of the tools (wear, load,
//! stress per triangle) and particle/tool frames.

use crate::io::{self, vtk};
use crate::metrics::furrow::{surface_profile, ProfileGrid};
use crate::metrics::inversion::{assign_tracers, InversionRegions, Layer, TargetSlice};
use crate::pipeline::{EvalDetail, EvalRequest, EvalResult};
use crate::plot::charts::{
    histogram_chart, line_chart, HistogramChart, HistogramData, LineChart, Series,
};
use anyhow::Result;
use std::path::Path;

/// A table of the result, shaped like the paper's.
pub fn text_summary(req: &EvalRequest, r: &EvalResult) -> String {
    let mut s = format!(
        "design `{}`, fidelity `{}`, seed {}, {} particles (bed {}), {:.1} s\n",
        req.design.design.name,
        r.fidelity,
        r.seed,
        r.particles,
        if r.bed_from_cache {
            "cached"
        } else {
            "prepared"
        },
        r.wall_s
    );
    for sp in &r.speeds {
        s.push_str(&format!(
            "v = {} m/s ({} steps, {:.1} s)\n  bottom   lateral Fx [N]     draft Fy [N]       vertical Fz [N]   wear Σ [mm]  stress [MPa]\n",
            sp.speed_m_s, sp.steps, sp.wall_s
        ));
        for (k, b) in sp.metrics.bottoms.iter().enumerate() {
            let st = sp
                .stress
                .get(k)
                .and_then(|x| x.design_peak_mpa)
                .map(|v| format!("{v:.2}"))
                .unwrap_or_else(|| "-".into());
            s.push_str(&format!(
                "  {:7} {:7.2} ± {:5.2}   {:7.2} ± {:5.2}   {:7.2} ± {:5.2}   {:9.3}   {st}\n",
                b.name,
                b.force.lateral.mean,
                b.force.lateral.std_error,
                b.force.draft.mean,
                b.force.draft.std_error,
                b.force.vertical.mean,
                b.force.vertical.std_error,
                b.wear_total_depth_mm
            ));
        }
        let e = &sp.metrics.inversion_error;
        for (n, i, e) in [
            ("left", &sp.metrics.inversion.left, &e.left),
            ("centre", &sp.metrics.inversion.centre, &e.centre),
        ] {
            s.push_str(&format!(
                "  {n:6} furrow: H_T {:.2}  H_B {:.2}  V_T {:.2}  V_B {:.2}  inversion index {:.3} ± {:.3} \
                 ({} + {} tracers, {} slabs; counting error {:.3})\n",
                i.h_t,
                i.h_b,
                i.v_t,
                i.v_b,
                i.index,
                e.std_error,
                e.top_count,
                e.bottom_count,
                e.slabs.len(),
                e.index_counting_se
            ));
        }
    }
    s
}

pub fn write_particles(path: &Path, s: &crate::dem::Snapshot) -> std::io::Result<()> {
    vtk::write_vtp(
        path,
        &vtk::PolyData {
            points: s.position.clone(),
            verts: true,
            triangles: vec![],
            point_data: vec![
                vtk::Field::scalar("radius", s.radius.clone()),
                vtk::Field::vector("velocity", &s.velocity),
                vtk::Field::int("id", s.id.iter().map(|&v| v as i64).collect()),
                vtk::Field::int("tag", s.tag.iter().map(|&v| v as i64).collect()),
                vtk::Field::int("active", s.active.iter().map(|&v| v as i64).collect()),
            ],
            cell_data: vec![],
        },
    )
}

pub fn write_tool_frame(path: &Path, s: &crate::dem::Snapshot) -> std::io::Result<()> {
    let meshes: Vec<&crate::mesh::TriMesh> = s.tools.iter().map(|t| &t.mesh).collect();
    let archard: Vec<f64> = s
        .tools
        .iter()
        .flat_map(|t| t.archard.iter().copied())
        .collect();
    let load: Vec<[f64; 3]> = s
        .tools
        .iter()
        .flat_map(|t| t.mean_force.iter().copied())
        .collect();
    vtk::write_vtp(
        path,
        &vtk::PolyData::from_meshes(
            &meshes,
            "bottom",
            vec![
                vtk::Field::scalar("archard_work_nm", archard),
                vtk::Field::vector("mean_force_n", &load),
            ],
        ),
    )
}

fn chart_err(e: crate::plot::charts::ChartError) -> anyhow::Error {
    anyhow::anyhow!("plot: {e}")
}

/// CSV, plots and tool VTP of a finished evaluation.
pub fn write_outputs(out: &Path, req: &EvalRequest, r: &EvalResult, d: &EvalDetail) -> Result<()> {
    let w_archard = req.soil.tool.archard_w_per_pa;
    for (k, (sp, run)) in r.speeds.iter().zip(&d.runs).enumerate() {
        let tag = if r.speeds.len() > 1 {
            format!("_{}ms", sp.speed_m_s)
        } else {
            String::new()
        };
        // Forces CSV (soil on tool, N; travel of each bottom's front into the bed, m).
        let mut csv =
            io::csv::CsvTable::new(&["bottom", "travel_m", "lateral_n", "draft_n", "vertical_n"]);
        for b in &run.bottoms {
            for (t, f) in b.travel_m.iter().zip(&b.force_n) {
                csv.row(&[
                    b.name.clone(),
                    format!("{t:.6}"),
                    format!("{:.6}", f[0]),
                    format!("{:.6}", f[1]),
                    format!("{:.6}", f[2]),
                ]);
            }
        }
        io::write_text(&out.join(format!("forces{tag}.csv")), &csv.finish())?;
        for (c, label) in [(1usize, "draft"), (0, "lateral"), (2, "vertical")] {
            line_chart(
                &LineChart {
                    title: format!("{label} force per bottom, v = {} m/s", sp.speed_m_s),
                    x_label: "travel of the bottom into the bed [m]".into(),
                    y_label: format!("{label} force, soil on tool [N]"),
                    series: run
                        .bottoms
                        .iter()
                        .map(|b| Series {
                            name: b.name.clone(),
                            points: b
                                .travel_m
                                .iter()
                                .zip(&b.force_n)
                                .map(|(t, f)| (*t, f[c]))
                                .collect(),
                        })
                        .collect(),
                },
                &out.join(format!("{label}{tag}")),
            )
            .map_err(chart_err)?;
        }
        // Layer histograms of the left furrow's traced slice, before and after (paper Fig. 9).
        let m = &sp.metrics;
        let bs = &d.bed.spec;
        let slice = TargetSlice {
            x_left_m: m.bottoms[2].landside_x_m,
            width_m: m.slice_width_left_m,
            bed_top_z_m: bs.depth_m,
            working_depth_m: d.spec.working_depth_m,
            y_min_m: m.traced_y_m.0,
            y_max_m: m.traced_y_m.1,
        };
        let masses = d.bed.masses();
        let regions: InversionRegions = req.fidelity.inversion.clone().unwrap_or_default();
        let tracers = assign_tracers(&d.bed.positions, &masses, &slice, &regions)?;
        for (layer, lname) in [(Layer::Top, "top"), (Layer::Bottom, "bottom")] {
            for (axis, aname) in [(0usize, "x, lateral"), (2, "z, height")] {
                let (b0, w0) = tracers.layer_coordinates(&d.bed.positions, layer, axis)?;
                let (b1, w1) = tracers.layer_coordinates(&run.final_positions, layer, axis)?;
                histogram_chart(
                    &HistogramChart {
                        title: format!("left furrow, {lname} layer: {aname} before and after"),
                        x_label: format!("{aname} [m]"),
                        y_label: "mass fraction [-]".into(),
                        bins: 30,
                        range: None,
                        normalise: true,
                        data: vec![
                            HistogramData {
                                name: "before".into(),
                                values: b0,
                                weights: Some(w0),
                            },
                            HistogramData {
                                name: "after".into(),
                                values: b1,
                                weights: Some(w1),
                            },
                        ],
                    },
                    &out.join(format!(
                        "layer_{lname}_{}{tag}",
                        if axis == 0 { "x" } else { "z" }
                    )),
                )
                .map_err(chart_err)?;
            }
        }
        // Furrow profile across the bed over the traced stretch.
        let grid = ProfileGrid {
            x_min_m: 0.0,
            x_max_m: bs.width_m,
            y_min_m: m.traced_y_m.0,
            y_max_m: m.traced_y_m.1,
            bin_width_m: (2.5 * bs.radius_m).max(0.005),
        };
        let before = surface_profile(&d.bed.positions, &d.bed.radii, &grid)?;
        let after = surface_profile(&run.final_positions, &d.bed.radii, &grid)?;
        let pts = |p: &crate::metrics::furrow::SurfaceProfile| {
            p.x_m
                .iter()
                .zip(&p.height_m)
                .filter_map(|(x, h)| h.map(|h| (*x, h)))
                .collect()
        };
        line_chart(
            &LineChart {
                title: format!("furrow and ridge profile, v = {} m/s", sp.speed_m_s),
                x_label: "x, lateral [m]".into(),
                y_label: "surface height [m]".into(),
                series: vec![
                    Series {
                        name: "before".into(),
                        points: pts(&before),
                    },
                    Series {
                        name: "after".into(),
                        points: pts(&after),
                    },
                ],
            },
            &out.join(format!("furrow{tag}")),
        )
        .map_err(chart_err)?;
        // Tools with per-triangle wear, load and stress, in their final pose.
        let (mut depth, mut load, mut vm_top, mut vm_bot) =
            (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for (b, bt) in run.bottoms.iter().enumerate() {
            let mesh = &bt.final_mesh;
            let n = mesh.triangles.len();
            depth.extend((0..n).map(|t| w_archard * bt.tri_archard[t] / mesh.triangle_area(t)));
            load.extend_from_slice(&bt.tri_force_window);
            match d.stress.get(k).and_then(|s| s.get(b)) {
                Some(s) => {
                    vm_top.extend_from_slice(&s.field.von_mises_top_pa);
                    vm_bot.extend_from_slice(&s.field.von_mises_bottom_pa);
                }
                None => {
                    vm_top.extend(std::iter::repeat_n(0.0, n));
                    vm_bot.extend(std::iter::repeat_n(0.0, n));
                }
            }
        }
        let meshes: Vec<&crate::mesh::TriMesh> =
            run.bottoms.iter().map(|b| &b.final_mesh).collect();
        vtk::write_vtp(
            &out.join(format!("tools{tag}.vtp")),
            &vtk::PolyData::from_meshes(
                &meshes,
                "bottom",
                vec![
                    vtk::Field::scalar("wear_depth_m", depth),
                    vtk::Field::vector("steady_load_n", &load),
                    vtk::Field::scalar("von_mises_top_pa", vm_top),
                    vtk::Field::scalar("von_mises_bottom_pa", vm_bot),
                ],
            ),
        )?;
        if let Some(stress) = d.stress.get(k).filter(|s| !s.is_empty()) {
            histogram_chart(
                &HistogramChart {
                    title: format!("von Mises stress per triangle, v = {} m/s", sp.speed_m_s),
                    x_label: "von Mises, max of top and bottom fibre [MPa]".into(),
                    y_label: "area-unweighted count [-]".into(),
                    bins: 40,
                    range: None,
                    normalise: false,
                    data: stress
                        .iter()
                        .zip(&run.bottoms)
                        .map(|(s, b)| HistogramData {
                            name: b.name.clone(),
                            values: s
                                .field
                                .von_mises_max_pa()
                                .iter()
                                .map(|v| v * 1e-6)
                                .collect(),
                            weights: None,
                        })
                        .collect(),
                },
                &out.join(format!("stress{tag}")),
            )
            .map_err(chart_err)?;
        }
    }
    Ok(())
}
