//! The profile path from the literature design to the modified one (issue 21): members of the profile family
//! (src/geometry/family.rs) on the straight line between the two designs' family points, t = 0 (literature)
//! … 1 (modified), each meshed; prints a Markdown table of their parameters and areas (quadrature, mesh and
//! their relative difference, the area's numerical error) and draws the XOZ outlines of the members.
//!
//! `cargo run --release --example profile_path -- [LITERATURE.toml MODIFIED.toml OUT_STEM MEMBERS]`
//! (defaults `configs/literature.toml configs/modified.toml docs/img/profile_path 5`); writes
//! OUT_STEM.svg and OUT_STEM.png.

use mbopt::config::design::DesignFile;
use mbopt::plot::profile::write_profile_path_plot;
use std::path::{Path, PathBuf};

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let arg = |i: usize, default: &str| args.get(i).cloned().unwrap_or_else(|| default.into());
    let lit = DesignFile::load(Path::new(&arg(0, "configs/literature.toml")))?;
    let md = DesignFile::load(Path::new(&arg(1, "configs/modified.toml")))?;
    let stem = PathBuf::from(arg(2, "docs/img/profile_path"));
    let members: usize = arg(3, "5").parse()?;
    anyhow::ensure!(members >= 2, "MEMBERS must be at least 2");
    let (mut a, mut b) = (lit.design.clone(), md.design.clone());
    a.name.clear();
    b.name.clear();
    anyhow::ensure!(
        a == b,
        "the two designs differ outside the profile: the path joins profiles of one [design] section"
    );
    let (p0, p1) = (lit.family_point(), md.family_point());
    println!(
        "| t | turning_point_x_mm | tip_shape | ellipse_x_mm | ellipse_z_mm | area quadrature [cm²] | area mesh [cm²] | mesh − quadrature | triangles |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    let mut drawn = Vec::new();
    for i in 0..members {
        let t = i as f64 / (members - 1) as f64;
        let p = p0.lerp(&p1, t);
        let mut d = lit.clone();
        d.design.name = format!("family-t{t:.2}");
        d.profile = p.section();
        d.validate(Path::new("(path member)"))?;
        let s = d.surface_spec().generate()?;
        println!(
            "| {t:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.3} | {:.3} | {:+.1e} | {} |",
            p.turning_point_x_mm,
            p.tip_shape,
            p.ellipse_x_mm,
            p.ellipse_z_mm,
            s.area_quadrature * 1e4,
            s.area_mesh * 1e4,
            (s.area_mesh - s.area_quadrature) / s.area_quadrature,
            s.mesh.triangles.len()
        );
        let label = match i {
            0 => format!("t = 0: {}", lit.design.name),
            _ if i == members - 1 => format!("t = 1: {}", md.design.name),
            _ => format!("t = {t:.2}"),
        };
        drawn.push((label, s.profile));
    }
    if let Some(dir) = stem.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)?;
    }
    write_profile_path_plot(
        &stem,
        &drawn,
        &format!(
            "Profile family, literature → modified (model scale {})",
            lit.design.scale
        ),
    )
    .map_err(|e| anyhow::anyhow!(e))?;
    println!("wrote {}.svg and {}.png", stem.display(), stem.display());
    Ok(())
}
