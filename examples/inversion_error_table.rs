//! What sets the inversion index's standard error (issue 19 item 3): the modified design ploughed once at
//! each fidelity preset given (seed 1, 1 m/s, beds cached in out/beds), and a table of the traced length,
//! tracer counts and standard errors per furrow, with the 1/√(tracers) check and, for each preset, the
//! bed length at which the mean of the left and centre indices would reach a standard error of 0.02 if the
//! error keeps falling as 1/√(traced length) (an extrapolation, not a run).
//!
//! `cargo run --release --example inversion_error_table -- OUT_DIR PRESET...`
//! (e.g. `results/inversion-error micro tiny screening`); writes OUT_DIR/table.md and OUT_DIR/table.csv.

use mbopt::io;
use mbopt::pipeline::{run_evaluation, EvalRequest, Provenance};
use std::fmt::Write as _;
use std::path::PathBuf;

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let out = PathBuf::from(args.next().expect("OUT_DIR PRESET..."));
    let presets: Vec<String> = args.collect();
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let mut md = format!(
        "# Inversion index standard error against traced length and particle size\n\n{}. Modified design, \
         seed 1, 1 m/s; `cargo run --release --example inversion_error_table -- {} {}`. SE = the larger of \
         the slab batch-means and the counting error; n = tracers (top + bottom); SE·√n should be roughly \
         constant if counting sets the error. L₀.₀₂ = bed length at which the mean of the two furrows' \
         indices would have SE 0.02, extrapolated as SE ∝ 1/√(traced length) with the same layout \
         (the traced stretch is 0.375 × (the left bottom's travel − its length), and the travel grows one for one \
         with the bed length).\n\n\
         | preset | R [mm] | bed L [m] | traced [m] | furrow | n | slabs | SE batch | SE counting | SE | SE·√n | \
         index |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n",
        Provenance::current().line(),
        out.display(),
        presets.join(" ")
    );
    let mut csv = io::csv::CsvTable::new(&[
        "preset",
        "radius_mm",
        "bed_length_m",
        "traced_m",
        "furrow",
        "tracers",
        "slabs",
        "se_batch",
        "se_counting",
        "se",
        "se_sqrt_n",
        "index",
        "mean_se",
        "bed_length_for_se_0_02_m",
    ]);
    for p in &presets {
        // micro beds take the 0.12-scale design of the default study; the others the 1/4-scale one.
        let design = if p == "micro" {
            root.join("studies/modified-tiny.toml")
        } else {
            root.join("configs/modified.toml")
        };
        let req = EvalRequest::from_files(&design, &[1.0], p, None, 1)?;
        eprintln!("{p}: ploughing …");
        let (r, _) = run_evaluation(&req, Some(&PathBuf::from("out/beds")), &mut |_, _| {})?;
        let s = &r.speeds[0];
        let m = &s.metrics;
        let traced = m.traced_y_m.1 - m.traced_y_m.0;
        let e = &m.inversion_error;
        let mean_se = 0.5 * (e.left.std_error.powi(2) + e.centre.std_error.powi(2)).sqrt();
        // Traced length needed, then the bed length that gives it at this layout.
        let need = traced * (mean_se / 0.02).powi(2);
        let fixed = req.fidelity.bed_length_m - traced / 0.375;
        let bed_for = fixed + need / 0.375;
        for (name, i, err) in [
            ("left", &m.inversion.left, &e.left),
            ("centre", &m.inversion.centre, &e.centre),
        ] {
            let n = err.top_count + err.bottom_count;
            let f = |v: Option<f64>| v.map_or("–".into(), |v| format!("{v:.4}"));
            let _ = writeln!(
                md,
                "| {p} | {} | {} | {traced:.3} | {name} | {n} | {} | {} | {:.4} | {:.4} | {:.3} | {:.3} |",
                req.fidelity.particle_radius_mm,
                req.fidelity.bed_length_m,
                err.slabs.len(),
                f(err.index_batch_se),
                err.index_counting_se,
                err.std_error,
                err.std_error * (n as f64).sqrt(),
                i.index
            );
            csv.row(&[
                p.to_string(),
                req.fidelity.particle_radius_mm.to_string(),
                req.fidelity.bed_length_m.to_string(),
                traced.to_string(),
                name.to_string(),
                n.to_string(),
                err.slabs.len().to_string(),
                err.index_batch_se.map_or(String::new(), |v| v.to_string()),
                err.index_counting_se.to_string(),
                err.std_error.to_string(),
                (err.std_error * (n as f64).sqrt()).to_string(),
                i.index.to_string(),
                mean_se.to_string(),
                bed_for.to_string(),
            ]);
        }
        let _ = writeln!(
            md,
            "| {p} | | | | mean of both | | | | | {mean_se:.4} | | L₀.₀₂ ≈ {bed_for:.1} m |"
        );
    }
    io::write_text(&out.join("table.md"), &md)?;
    io::write_text(&out.join("table.csv"), &csv.finish())?;
    print!("{md}");
    Ok(())
}
