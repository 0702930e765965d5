//! `mbopt check`: validate any mbopt file and print what it resolves to, with units.

use crate::config::{self, design::DesignFile, fidelity::FidelityFile, soil::SoilFile, FileKind};
use crate::outputs::surface::SurfaceSummary;
use anyhow::{Context, Result};
use std::path::PathBuf;

/// Validate a config or study file and print what it resolves to, with units. Exit code 1 on any error.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    pub pool: super::args::ThreadArgs,
    /// A design, soil, fidelity, study, fidelity-study or repose file (TOML).
    pub file: PathBuf,
}

/// Run `mbopt check`.
pub fn run(args: &Args) -> Result<()> {
    let file = args.file.as_path();
    match config::detect_kind(file)? {
        FileKind::Design => {
            let input = DesignFile::load(file)?;
            let spec = input.surface_spec();
            let surface = spec
                .generate()
                .with_context(|| {
                    format!(
                        "{}: design is not constructible (lengths below are model scale = {} × full scale)",
                        file.display(),
                        input.design.scale
                    )
                })?;
            print!(
                "{}",
                SurfaceSummary::new(file, &input, &spec, &surface).text()
            );
        }
        FileKind::Soil => {
            let s = SoilFile::load(file)?;
            let p = &s.particles;
            let g = p.youngs_modulus_pa / (2.0 * (1.0 + p.poisson_ratio));
            let r = p.radius_mm * 1e-3;
            // Rayleigh time T_R = π R sqrt(ρ/G) / (0.1631 ν + 0.8766) (docs/design.md §3).
            let t_r = std::f64::consts::PI * r * (p.density_kg_m3 / g).sqrt()
                / (0.1631 * p.poisson_ratio + 0.8766);
            println!("soil `{}`", s.name);
            println!(
                "particles:  R = {} mm (±{} %)  ρ = {} kg/m³  E = {:e} Pa  ν = {}  → G = {:e} Pa, Rayleigh time T_R = {:.4e} s",
                p.radius_mm,
                p.radius_spread * 100.0,
                p.density_kg_m3,
                p.youngs_modulus_pa,
                p.poisson_ratio,
                g,
                t_r
            );
            let t = &s.tool;
            println!(
                "tool:       ρ = {} kg/m³  E = {:e} Pa  ν = {}  yield = {:e} Pa  Archard W = {:e} 1/Pa",
                t.density_kg_m3, t.youngs_modulus_pa, t.poisson_ratio, t.yield_strength_pa, t.archard_w_per_pa
            );
            for (n, pr) in [("soil–soil", &s.soil_soil), ("soil–tool", &s.soil_tool)] {
                println!(
                    "{n}:  e = {}  μ = {}  μr = {}  Γ = {} J/m³",
                    pr.restitution,
                    pr.friction_coefficient,
                    pr.rolling_friction_coefficient,
                    pr.cohesion_energy_density_j_m3
                );
            }
            println!(
                "models:     rolling = {:?}, lever arm = {:?}",
                s.models.rolling, s.models.rolling_lever_arm
            );
        }
        FileKind::Fidelity => {
            let f = FidelityFile::load(file)?.fidelity;
            println!(
                "fidelity `{}`: particle radius {} mm, bed {} × {} × {} m, dt = {} T_R, active margin {} m, metrics {:?}",
                f.name,
                f.particle_radius_mm,
                f.bed_length_m,
                f.bed_width_m,
                f.bed_depth_m,
                f.dt_factor,
                f.active_margin_m,
                f.metrics
            );
        }
        FileKind::FidelityStudy => {
            let f = config::fidelity_study::FidelityStudyFile::load(file)?;
            let s = &f.fidelity_study;
            // The files it names, as `mbopt fidelity` will read them.
            crate::study::fidelity::designs(&f)?;
            config::soil::load_or_paper(s.soil.as_deref())?;
            println!(
                "fidelity study `{}`: {} vs {} at {:?} m/s, output {}",
                s.name,
                s.literature_design.display(),
                s.modified_design.display(),
                s.speeds_m_s,
                s.output_dir.display()
            );
            for (i, l) in f.level.iter().enumerate() {
                let p = config::fidelity::resolve(&l.fidelity)?.fidelity;
                let role = if i + 1 == f.level.len() {
                    " (reference)"
                } else {
                    ""
                };
                println!(
                    "  level `{}`{role}: R = {} mm, bed {} × {} × {} m, seeds {:?}",
                    p.name,
                    p.particle_radius_mm,
                    p.bed_length_m,
                    p.bed_width_m,
                    p.bed_depth_m,
                    l.seeds
                );
            }
        }
        FileKind::Repose => {
            let (f, soil) = crate::repose::config::ReposeFile::load(file)?;
            println!("angle-of-repose sweep with soil `{}`:", soil.name);
            println!("{}", toml::to_string_pretty(&f).unwrap_or_default());
        }
        FileKind::Calibration => {
            let (f, soil) = crate::repose::calibrate::config::CalibrationFile::load(file)?;
            println!(
                "calibration of soil `{}` to {}° ± {}° at {} m/s, {} parameters:",
                soil.name,
                f.target.angle_deg,
                f.target.tolerance_deg,
                f.target.lift_speed_m_s,
                f.parameters.len()
            );
            println!("{}", toml::to_string_pretty(&f).unwrap_or_default());
        }
        FileKind::Study => {
            let s = config::study::StudyFile::load(file)?;
            let st = &s.study;
            println!(
                "study `{}`: base {} design, anchors {} and {}, soil {}, fidelity `{}`",
                st.name,
                st.base,
                st.literature_design.display(),
                st.modified_design.display(),
                st.soil.display(),
                st.fidelity
            );
            println!(
                "speeds {:?} m/s, bed seed {}, spread seeds {:?}, budget {} evaluations ({} at once), output {}",
                st.speeds_m_s,
                st.seed,
                st.spread_seeds,
                st.max_evaluations,
                st.parallel_evaluations,
                st.output_dir.display()
            );
            for (name, v) in &s.variables {
                match v.fixed {
                    Some(x) => println!("  {name} fixed at {x}"),
                    None => println!(
                        "  {name} in [{}, {}]",
                        v.min.unwrap_or(0.0),
                        v.max.unwrap_or(0.0)
                    ),
                }
            }
            println!(
                "objective: inversion index of {:?}, furrows combined by {:?}, speeds by {:?}",
                s.objective.furrows, s.objective.combine_furrows, s.objective.combine_speeds
            );
            for (n, l) in [
                ("total draft [N]", &s.limits.draft_total_n),
                ("total wear [mm]", &s.limits.wear_total_mm),
                ("max von Mises [MPa]", &s.limits.stress_max_mpa),
            ] {
                if let Some(l) = l {
                    println!("limit: {n} ≤ {} (penalty weight {})", l.max, l.weight);
                }
            }
            // The anchors as points of the search space, each pre-checked as the search builds it.
            let plan = crate::study::StudyPlan::new(s.clone(), file)?;
            for (n, d) in [
                ("literature", &plan.literature),
                ("modified", &plan.modified),
            ] {
                let x = plan.vector_of(d);
                let at: Vec<String> = plan
                    .names()
                    .iter()
                    .zip(&x)
                    .map(|(v, x)| format!("{v} = {x:.4}"))
                    .collect();
                let pre = plan
                    .precheck(&x)
                    .map_or_else(|e| format!("refused: {e}"), |()| "constructible".into());
                println!("anchor {n}: {} ({pre})", at.join(", "));
            }
        }
    }
    println!("{}: ok", file.display());
    Ok(())
}
