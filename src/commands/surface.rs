//! `mbopt surface`: generate a mouldboard and write mesh files, a profile plot and a JSON summary.

use crate::config::design::DesignFile;
use crate::io::{self, vtk};
use crate::outputs::surface::SurfaceSummary;
use crate::pipeline::Provenance;
use anyhow::{Context, Result};
use std::path::PathBuf;

/// Generate a mouldboard surface from a design file: mesh (STL, OBJ, VTP for ParaView), profile plot
/// (SVG, PNG) and a JSON summary with angles, construction points and areas.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Design file (TOML), e.g. configs/modified.toml.
    pub design: PathBuf,
    /// Output directory [default: out/surface-<design name>].
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Run `mbopt surface`.
pub fn run(args: &Args) -> Result<()> {
    let design = &args.design;
    let input = DesignFile::load(design)?;
    let spec = input.surface_spec();
    let surface = spec.generate().with_context(|| {
        format!(
            "{}: cannot generate the surface (lengths below are model scale = {} × full scale)",
            design.display(),
            input.design.scale
        )
    })?;
    let out: PathBuf = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out").join(format!("surface-{}", input.design.name)));
    let summary = SurfaceSummary::new(design, &input, &spec, &surface);
    let name = &input.design.name;
    std::fs::create_dir_all(&out).with_context(|| format!("cannot create {}", out.display()))?;
    let mesh = &surface.mesh;
    io::mesh_files::write_stl(&out.join(format!("{name}.stl")), mesh)?;
    io::mesh_files::write_obj(
        &out.join(format!("{name}.obj")),
        mesh,
        &format!(
            "{} surface `{name}` (metres, model scale)",
            Provenance::current().line()
        ),
    )?;
    let areas: Vec<f64> = (0..mesh.triangles.len())
        .map(|t| mesh.triangle_area(t))
        .collect();
    let normals: Vec<[f64; 3]> = (0..mesh.triangles.len())
        .map(|t| mesh.triangle_normal(t))
        .collect();
    vtk::write_vtp(
        &out.join(format!("{name}.vtp")),
        &vtk::PolyData {
            points: mesh.vertices.clone(),
            verts: false,
            triangles: mesh.triangles.clone(),
            point_data: vec![],
            cell_data: vec![
                vtk::Field::scalar("area_m2", areas),
                vtk::Field::vector("normal", &normals),
            ],
        },
    )?;
    crate::plot::profile::write_profile_plot(
        &out.join("profile"),
        &surface.profile,
        &format!(
            "{name}: profile in XOZ (model scale {})",
            input.design.scale
        ),
    )
    .map_err(|e| anyhow::anyhow!("profile plot: {e}"))?;
    io::write_json(&out.join("summary.json"), &summary)?;
    print!("{}", summary.text());
    println!(
        "wrote {}/{{{name}.stl, {name}.obj, {name}.vtp, profile.svg, profile.png, summary.json}}",
        out.display()
    );
    Ok(())
}
