//! The calibration's outputs (`repose::calibrate`): the calibrated soil file `soil-calibrated.toml` (the
//! format of `configs/soil-paper.toml`), the solver path `path.csv` (one row per lift run) and `path.json`
//! (one entry per parameter point), the plot `angle_vs_<parameter>.{svg,png}` (angle against each
//! parameter with the seed standard error and the target band) and the report `calibration.{md,json}`.

use crate::config::soil::SoilFile;
use crate::io;
use crate::pipeline::Provenance;
use crate::plot::panels::{panel_chart, ErrPoint, ErrSeries, Panel, PanelChart};
use crate::repose::calibrate::{Calibration, CalibrationFile, Outcome, PathPoint, PointRuns};
use anyhow::{Context, Result};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;

/// One fitted parameter in the report.
#[derive(Serialize)]
pub struct FittedValue {
    pub name: &'static str,
    pub value: f64,
    /// σ_a / |∂a/∂p| [parameter unit].
    pub sigma: f64,
    /// Local slope ∂a/∂p [deg per parameter unit].
    pub slope_deg: f64,
    /// Base soil's value.
    pub base_value: f64,
    pub min: f64,
    pub max: f64,
}

/// What `calibration.json` holds.
#[derive(Serialize)]
pub struct Report<'a> {
    pub provenance: Provenance,
    pub input_file: String,
    pub input: &'a CalibrationFile,
    pub base_soil: &'a SoilFile,
    pub outcome: Outcome,
    pub fitted: Vec<FittedValue>,
    /// Angle at the fitted values: measured there, or the least-squares line's value (`from_line`).
    pub angle_deg: f64,
    pub angle_se_deg: f64,
    pub from_line: bool,
    /// The measured point nearest the target.
    pub nearest: &'a PathPoint,
    pub target_deg: f64,
    pub tolerance_deg: f64,
    pub lift_speed_m_s: f64,
    pub points: usize,
    /// `--max-points` of this invocation, when it overrode the file's `solver.max_points`.
    pub max_points_override: Option<u16>,
    pub computed_runs: usize,
    pub cached_runs: usize,
    pub calibrated_soil: &'a SoilFile,
    pub total_wall_s: f64,
}

/// The report's fitted values.
pub fn fitted(file: &CalibrationFile, base: &SoilFile, c: &Calibration) -> Vec<FittedValue> {
    file.parameters
        .iter()
        .enumerate()
        .map(|(i, p)| FittedValue {
            name: p.name.field(),
            value: c.fit.params[i],
            sigma: c.fit.sigma[i],
            slope_deg: c.fit.slope[i],
            base_value: p.name.get(base),
            min: p.min,
            max: p.max,
        })
        .collect()
}

/// `soil-calibrated.toml`: the soil file with a header saying where the values come from.
pub fn soil_toml(file: &CalibrationFile, c: &Calibration, prov: &Provenance) -> Result<String> {
    let body = toml::to_string(&c.soil).context("serialising the calibrated soil")?;
    let mut head = String::new();
    writeln!(
        head,
        "# Calibrated by `mbopt calibrate` ({}), scene `{}`: R = {} mm, D = {} mm, H = {} mm, fill {}, \
         lift {} m/s, seeds {:?}.",
        prov.line(),
        file.scene.name,
        file.scene.particle_radius_mm,
        file.scene.cylinder_diameter_mm,
        file.scene.cylinder_height_mm,
        file.scene.fill.name(),
        file.target.lift_speed_m_s,
        file.scene.seeds
    )?;
    writeln!(
        head,
        "# Target {}° ± {}°; {:.2}° ± {:.2}° at the fitted values ({}; outcome: {:?}).",
        file.target.angle_deg,
        file.target.tolerance_deg,
        c.fit.angle.mean_deg,
        c.fit.angle.se_deg,
        if c.fit.from_line {
            "the least-squares line through the measured points"
        } else {
            "measured"
        },
        c.fit.outcome
    )?;
    for (i, p) in file.parameters.iter().enumerate() {
        writeln!(
            head,
            "# {} = {:.5} ± {:.5} (fitted in {} … {})",
            p.name.field(),
            c.fit.params[i],
            c.fit.sigma[i],
            p.min,
            p.max
        )?;
    }
    Ok(format!("{head}\n{body}"))
}

/// `path.csv`: one row per lift run, in the solver's order.
pub fn path_csv(file: &CalibrationFile, points: &[PointRuns]) -> String {
    let mut cols: Vec<String> = vec!["point".into()];
    cols.extend(file.parameters.iter().map(|p| p.name.field().to_string()));
    cols.extend(
        [
            "seed",
            "angle_deg",
            "sector_std_deg",
            "point_angle_deg",
            "point_se_deg",
            "packing_fraction",
            "particles",
            "heap_height_m",
            "at_rest",
            "fill_wall_s",
            "lift_wall_s",
        ]
        .map(String::from),
    );
    let refs: Vec<&str> = cols.iter().map(String::as_str).collect();
    let mut t = crate::io::csv::CsvTable::new(&refs);
    for (k, p) in points.iter().enumerate() {
        for r in &p.runs {
            let mut row = vec![k.to_string()];
            row.extend(p.params.iter().map(|v| format!("{v}")));
            row.extend([
                r.seed.to_string(),
                format!("{:.4}", r.angle_deg),
                format!("{:.4}", r.sector_std_deg),
                format!("{:.4}", p.angle.mean_deg),
                format!("{:.4}", p.angle.se_deg),
                format!("{:.4}", r.packing_fraction),
                r.particles.to_string(),
                format!("{:.5}", r.heap_height_m),
                r.at_rest.to_string(),
                format!("{:.2}", r.fill_wall_s),
                format!("{:.2}", r.lift_wall_s),
            ]);
            t.row(&row);
        }
    }
    t.finish()
}

/// The plot `<out>/angle_vs_parameters.{svg,png}`: one panel per parameter, the measured points (mean ±
/// standard error over seeds, labelled by solver order) and the target band.
pub fn plot(file: &CalibrationFile, c: &Calibration, out: &Path) -> Result<()> {
    let (t, tol) = (file.target.angle_deg, file.target.tolerance_deg);
    let panels = file
        .parameters
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let mut pts: Vec<ErrPoint> = c
                .points
                .iter()
                .enumerate()
                .map(|(k, q)| ErrPoint {
                    x: q.params[i],
                    y: q.angle.mean_deg,
                    err: q.angle.se_deg,
                    label: format!("{}", k + 1),
                })
                .collect();
            pts.sort_by(|a, b| a.x.total_cmp(&b.x));
            let flat = |name: &str, y: f64| ErrSeries {
                name: name.into(),
                points: [p.min, p.max]
                    .iter()
                    .map(|&x| ErrPoint {
                        x,
                        y,
                        err: 0.0,
                        label: String::new(),
                    })
                    .collect(),
            };
            Panel {
                title: format!(
                    "R = {} mm, D = {} mm, lift {} m/s",
                    file.scene.particle_radius_mm,
                    file.scene.cylinder_diameter_mm,
                    file.target.lift_speed_m_s
                ),
                x_label: format!("{} ({})", p.name.symbol(), p.name.field()),
                y_label: "angle of repose [°]".into(),
                log_x: false,
                log_y: false,
                series: vec![
                    ErrSeries {
                        name: "measured (mean ± SE over seeds; label = solver order)".into(),
                        points: pts,
                    },
                    flat(&format!("target {t}°"), t),
                    flat(&format!("band − {tol}°"), t - tol),
                    flat(&format!("band + {tol}°"), t + tol),
                ],
            }
        })
        .collect();
    panel_chart(
        &PanelChart {
            title: format!(
                "Calibration {}: {} seeds, fill {}",
                file.scene.name,
                file.scene.seeds.len(),
                file.scene.fill.name()
            ),
            panels,
        },
        &out.join("angle_vs_parameters"),
    )
    .map_err(|e| anyhow::anyhow!("plot: {e}"))?;
    Ok(())
}

/// What an outcome means, for the report.
fn outcome_text(o: Outcome) -> &'static str {
    match o {
        Outcome::Converged => "converged: the angle lies inside the target band by more than its standard error",
        Outcome::ResolutionLimit => {
            "resolution limit: the remaining interval is below what the seed spread resolves (add seeds or widen the tolerance)"
        }
        Outcome::Budget => "budget spent before the stopping rule held (raise solver.max_points or rerun: runs are cached)",
        Outcome::OutOfReach => {
            "target out of reach: the angles at the ends of the range do not bracket the target band (widen the range)"
        }
    }
}

/// `calibration.md`.
pub fn markdown(r: &Report, c: &Calibration) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# Calibration `{}`\n", r.input.scene.name);
    let _ = writeln!(
        s,
        "{} · calibration file `{}`\n",
        r.provenance.line(),
        r.input_file
    );
    let sc = &r.input.scene;
    let _ = writeln!(
        s,
        "Scene: cylinder lift at {} m/s, R = {} mm (±{}), D = {} mm, H = {} mm, fill `{}`, seeds {:?}; base \
         soil `{}`.\n",
        r.lift_speed_m_s,
        sc.particle_radius_mm,
        sc.radius_spread,
        sc.cylinder_diameter_mm,
        sc.cylinder_height_mm,
        sc.fill.name(),
        sc.seeds,
        r.base_soil.name
    );
    let _ = writeln!(
        s,
        "Target {}° ± {}°. Result: **{:.2}° ± {:.2}°** at the fitted values ({}) — {}.\n",
        r.target_deg,
        r.tolerance_deg,
        r.angle_deg,
        r.angle_se_deg,
        if r.from_line {
            "the root of the least-squares line through the measured points; its value ± standard error there"
        } else {
            "measured there; standard error over seeds"
        },
        outcome_text(r.outcome)
    );
    let _ = writeln!(
        s,
        "Nearest measured point: {:?} → {:.2}° ± {:.2}°.\n",
        r.nearest.params, r.nearest.angle.mean_deg, r.nearest.angle.se_deg
    );
    let _ = writeln!(
        s,
        "| parameter | fitted | ± σ (SE / local slope) | local slope [°/unit] | base soil | range |\n|---|---|---|---|---|---|"
    );
    for f in &r.fitted {
        let _ = writeln!(
            s,
            "| `{}` | {:.5} | {:.5} | {:.3} | {} | {} … {} |",
            f.name, f.value, f.sigma, f.slope_deg, f.base_value, f.min, f.max
        );
    }
    let _ = writeln!(
        s,
        "\nSolver path ({} points; {} lift runs computed now, {} from the cache):\n",
        r.points, r.computed_runs, r.cached_runs
    );
    let names: Vec<&str> = r.fitted.iter().map(|f| f.name).collect();
    let _ = writeln!(
        s,
        "| # | {} | angle [°] | SE [°] | packing fraction | in band |\n|---|{}---|---|---|---|",
        names.join(" | "),
        "---|".repeat(names.len())
    );
    for (k, (p, q)) in c.points.iter().zip(&c.fit.path).enumerate() {
        let vals: Vec<String> = p.params.iter().map(|v| format!("{v:.5}")).collect();
        let _ = writeln!(
            s,
            "| {} | {} | {:.2} | {:.2} | {:.3} | {} |",
            k + 1,
            vals.join(" | "),
            p.angle.mean_deg,
            p.angle.se_deg,
            p.packing_fraction,
            if q.accepted { "yes" } else { "no" }
        );
    }
    s
}

/// Write every output into `out`.
pub fn write_all(out: &Path, r: &Report, c: &Calibration) -> Result<()> {
    io::write_text(
        &out.join("soil-calibrated.toml"),
        &soil_toml(r.input, c, &r.provenance)?,
    )?;
    io::write_text(&out.join("path.csv"), &path_csv(r.input, &c.points))?;
    #[derive(serde::Serialize)]
    struct PathFile<'a, P> {
        provenance: &'a Provenance,
        input: &'a CalibrationFile,
        points: &'a [P],
    }
    io::write_json(
        &out.join("path.json"),
        &PathFile {
            provenance: &r.provenance,
            input: r.input,
            points: &c.points,
        },
    )?;
    plot(r.input, c, out)?;
    io::write_json(&out.join("calibration.json"), r)?;
    io::write_text(&out.join("calibration.md"), &markdown(r, c))?;
    Ok(())
}
