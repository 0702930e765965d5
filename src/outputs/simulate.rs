//! `mbopt simulate`'s outputs: result table text, CSV force series, pictures (`outputs::pictures`: the
//! mouldboard in 3-D, wear and stress maps, the bed's cross-section coloured by initial layer, forces vs
//! travel with the steady window), plots (layer histograms before/after, furrow profile, stress
//! distribution), ParaView files of the tools (wear, load, stress per triangle) and particle/tool frames
//! (with each particle's initial layer and height, added once the run has told which particles were traced).

use crate::io::{self, vtk};
use crate::metrics::furrow::{surface_profile, ProfileGrid};
use crate::metrics::inversion::{assign_tracers, InversionRegions, Layer, TargetSlice};
use crate::outputs::pictures::{
    cross_section::{write_cross_section, CrossSection, SliceBox},
    forces::{write_forces, BottomForces, Forces},
    maps::{write_stress_map, write_wear_map, StressPanel},
    surface3d::write_surface_3d,
};
use crate::pipeline::SpeedResult;
use crate::pipeline::{EvalDetail, EvalRequest, EvalResult};
use crate::plot::charts::{
    histogram_chart, line_chart, HistogramChart, HistogramData, LineChart, Series,
};
use anyhow::{Context, Result};
use std::path::Path;

/// The pictures `write_outputs` draws for each speed (stems; `<stem>.svg` and `<stem>.png`).
pub const PICTURES: [&str; 5] = [
    "surface_3d",
    "wear_map",
    "stress_map",
    "cross_section",
    "forces",
];

/// Who was traced in one run: per bed particle (index = bed order = a frame's `tag`) its initial layer
/// (0 not traced, 1 top traced layer, 2 bottom traced layer) and furrow (0 none, 1 left, 2 centre), and the
/// two target slices.
pub struct TracedLayers {
    pub layer: Vec<u8>,
    pub furrow: Vec<u8>,
    pub slices: Vec<SliceBox>,
}

/// The traced layers of the left and centre furrows of one speed's run, as the metrics assigned them
/// (`scene::evaluate`: slices from each bottom's landside, one mean furrow width wide).
pub fn traced_layers(req: &EvalRequest, sp: &SpeedResult, d: &EvalDetail) -> Result<TracedLayers> {
    let m = &sp.metrics;
    let bs = &d.bed.spec;
    let a = d.spec.working_depth_m;
    let regions: InversionRegions = req.fidelity.inversion.clone().unwrap_or_default();
    let masses = d.bed.masses();
    let n = d.bed.positions.len();
    let (mut layer, mut furrow) = (vec![0u8; n], vec![0u8; n]);
    let mut slices = Vec::new();
    for (f, name, k, width, y) in [
        (
            1u8,
            "left slice",
            2usize,
            m.slice_width_left_m,
            m.traced_y_m.left_y_m,
        ),
        (
            2,
            "centre slice",
            1,
            m.slice_width_centre_m,
            m.traced_y_m.centre_y_m,
        ),
    ] {
        let slice = TargetSlice {
            x_left_m: m.bottoms[k].landside_x_m,
            width_m: width,
            bed_top_z_m: bs.depth_m,
            working_depth_m: a,
            y_min_m: y.0,
            y_max_m: y.1,
        };
        let tracers = assign_tracers(&d.bed.positions, &masses, &slice, &regions)?;
        for t in &tracers.particles {
            layer[t.index] = match t.layer {
                Layer::Top => 1,
                Layer::Bottom => 2,
            };
            furrow[t.index] = f;
        }
        let (li, tf) = (regions.layer_interface, regions.traced_fraction);
        let z_f = bs.depth_m - a;
        let z_i = z_f + li * a;
        slices.push(SliceBox {
            name: name.into(),
            x_left_m: slice.x_left_m,
            width_m: width,
            z_bottom_m: z_f,
            z_top_m: bs.depth_m,
            z_interface_m: z_i,
            top_band_hi_m: z_i + tf * (1.0 - li) * a,
            bottom_band_lo_m: z_i - tf * li * a,
        });
    }
    Ok(TracedLayers {
        layer,
        furrow,
        slices,
    })
}

/// Add `initial_layer` (0 not traced, 1 top, 2 bottom; −1 for a tag outside the bed), `traced_furrow`
/// (0 none, 1 left, 2 centre; −1 outside) and `initial_z_m` (settled height [m]; NaN outside) to a
/// particle frame written by [`write_particles`], keyed by each particle's `tag` (its bed index): a frame
/// need not hold every bed particle nor hold them in bed order.
pub fn add_initial_fields(
    path: &Path,
    bed_positions: &[[f64; 3]],
    layers: &TracedLayers,
) -> std::io::Result<()> {
    let mut data = vtk::read_vtp(path)?;
    let tags: Vec<i64> = match data.point_data.iter().find(|f| f.name == "tag") {
        Some(vtk::Field {
            values: vtk::Values::I64(v),
            ..
        }) => v.clone(),
        _ => {
            return Err(std::io::Error::new(
                std::io::ErrorKind::InvalidData,
                format!("{}: no integer `tag` field", path.display()),
            ))
        }
    };
    let bed = |t: i64| usize::try_from(t).ok().filter(|&i| i < bed_positions.len());
    let pick = |v: &[u8]| -> Vec<i64> {
        tags.iter()
            .map(|&t| bed(t).map_or(-1, |i| i64::from(v[i])))
            .collect()
    };
    let z: Vec<f64> = tags
        .iter()
        .map(|&t| bed(t).map_or(f64::NAN, |i| bed_positions[i][2]))
        .collect();
    data.point_data
        .retain(|f| !["initial_layer", "traced_furrow", "initial_z_m"].contains(&f.name.as_str()));
    data.point_data
        .push(vtk::Field::int("initial_layer", pick(&layers.layer)));
    data.point_data
        .push(vtk::Field::int("traced_furrow", pick(&layers.furrow)));
    data.point_data.push(vtk::Field::scalar("initial_z_m", z));
    vtk::write_vtp(path, &data)
}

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
    let name = &req.design.design.name;
    let profile = req
        .design
        .surface_spec()
        .profile()
        .with_context(|| format!("profile of `{name}`"))?;
    write_surface_3d(
        &d.spec.tool,
        &profile,
        &format!(
            "`{name}` mouldboard, model scale {}",
            req.design.design.scale
        ),
        &out.join("surface_3d"),
    )?;
    for (k, (sp, run)) in r.speeds.iter().zip(&d.runs).enumerate() {
        // `_0_5ms`, not `_0.5ms`: the chart writers put the extension in place of anything after a dot.
        let tag = if r.speeds.len() > 1 {
            format!("_{}ms", sp.speed_m_s).replace('.', "_")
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
        let m = &sp.metrics;
        write_forces(
            &Forces {
                title: format!(
                    "forces per bottom against travel, v = {} m/s (shaded: steady window; bar: mean ± SE)",
                    sp.speed_m_s
                ),
                bottoms: run
                    .bottoms
                    .iter()
                    .zip(&m.bottoms)
                    .map(|(b, bm)| BottomForces {
                        name: b.name.clone(),
                        travel_m: &b.travel_m,
                        force_n: &b.force_n,
                        stats: [&bm.force.lateral, &bm.force.draft, &bm.force.vertical],
                    })
                    .collect(),
            },
            &out.join(format!("forces{tag}")),
        )?;
        let layers = traced_layers(req, sp, d)?;
        write_cross_section(
            &CrossSection {
                title: format!(
                    "`{}`: bed cross-section across the three furrows, v = {} m/s",
                    req.design.design.name, sp.speed_m_s
                ),
                before: &d.bed.positions,
                after: &run.final_positions,
                radii: &d.bed.radii,
                layer: &layers.layer,
                // The left furrow's stretch: all three bottoms passed it.
                y_range_m: m.traced_y_m.left_y_m,
                bed_width_m: d.bed.spec.width_m,
                bed_depth_m: d.bed.spec.depth_m,
                slices: layers.slices.clone(),
            },
            &out.join(format!("cross_section{tag}")),
        )?;
        // Layer histograms of the left furrow's traced slice, before and after (paper Fig. 9).
        let bs = &d.bed.spec;
        let slice = TargetSlice {
            x_left_m: m.bottoms[2].landside_x_m,
            width_m: m.slice_width_left_m,
            bed_top_z_m: bs.depth_m,
            working_depth_m: d.spec.working_depth_m,
            y_min_m: m.traced_y_m.left_y_m.0,
            y_max_m: m.traced_y_m.left_y_m.1,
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
            y_min_m: m.traced_y_m.left_y_m.0,
            y_max_m: m.traced_y_m.left_y_m.1,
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
        let tool = &d.spec.tool;
        let wear: Vec<(String, Vec<f64>)> = run
            .bottoms
            .iter()
            .map(|bt| {
                let depth = (0..tool.triangles.len())
                    .map(|t| w_archard * bt.tri_archard[t] / tool.triangle_area(t))
                    .collect();
                (bt.name.clone(), depth)
            })
            .collect();
        write_wear_map(
            tool,
            &wear,
            &format!(
                "`{}`: Archard wear depth per bottom, v = {} m/s",
                req.design.design.name, sp.speed_m_s
            ),
            &out.join(format!("wear_map{tag}")),
        )?;
        if let Some(stress) = d.stress.get(k).filter(|s| !s.is_empty()) {
            let margin_mm = req.stress_options().mount_margin_m * 1e3;
            write_stress_map(
                tool,
                &stress
                    .iter()
                    .zip(&run.bottoms)
                    .map(|(s, b)| StressPanel {
                        name: b.name.clone(),
                        von_mises_pa: s.field.von_mises_max_pa(),
                        peak: s.design_peak.as_ref().map(|p| (p.point_m, p.von_mises_pa)),
                    })
                    .collect::<Vec<_>>(),
                margin_mm,
                &format!(
                    "`{}`: von Mises stress per bottom, v = {} m/s",
                    req.design.design.name, sp.speed_m_s
                ),
                &out.join(format!("stress_map{tag}")),
            )?;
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
