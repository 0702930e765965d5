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
    #[command(flatten)]
    pub pool: super::args::ThreadArgs,
    /// Design file (TOML), e.g. configs/modified.toml.
    pub design: PathBuf,
    /// Output directory [default: out/surface-<design name>].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Length unit of the STL and OBJ files: `m` (metres) or `mm` (millimetres, what CAD tools assume).
    /// The VTP for ParaView stays in metres at model scale, like every simulate output.
    #[arg(long, default_value = "m", value_parser = ["m", "mm"])]
    pub units: String,
    /// Write the STL and OBJ at full scale (the design file's lengths, model mesh ÷ `scale`) instead of the
    /// model scale the DEM ploughs with.
    #[arg(long)]
    pub full_scale: bool,
}

/// The STL/OBJ export frame: a factor on the model-scale mesh in metres and its description.
fn export_factor(args: &Args, scale: f64) -> (f64, String) {
    let (unit, f_unit) = if args.units == "mm" {
        ("millimetres", 1e3)
    } else {
        ("metres", 1.0)
    };
    if args.full_scale {
        (f_unit / scale, format!("{unit}, full scale"))
    } else {
        (f_unit, format!("{unit}, model scale {scale}"))
    }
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
    let mut summary = SurfaceSummary::new(design, &input, &spec, &surface);
    let name = &input.design.name;
    std::fs::create_dir_all(&out).with_context(|| format!("cannot create {}", out.display()))?;
    let mesh = &surface.mesh;
    let (factor, frame) = export_factor(args, input.design.scale);
    summary.mesh_files = Some(format!("{name}.stl, {name}.obj: {frame}"));
    let export = crate::mesh::TriMesh {
        vertices: mesh
            .vertices
            .iter()
            .map(|v| v.map(|c| c * factor))
            .collect(),
        triangles: mesh.triangles.clone(),
    };
    io::mesh_files::write_stl(&out.join(format!("{name}.stl")), &export)?;
    io::mesh_files::write_obj(
        &out.join(format!("{name}.obj")),
        &export,
        &format!(
            "{} surface `{name}` ({frame})",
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
    crate::outputs::pictures::surface3d::write_surface_3d(
        mesh,
        &surface.profile,
        &format!("`{name}` mouldboard, model scale {}", input.design.scale),
        &out.join("surface_3d"),
    )?;
    io::write_json(&out.join("summary.json"), &summary)?;
    print!("{}", summary.text());
    println!(
        "wrote {}/{{{name}.stl, {name}.obj ({frame}), {name}.vtp, profile.svg, profile.png, \
         surface_3d.svg, surface_3d.png, summary.json}}",
        out.display()
    );
    Ok(())
}
