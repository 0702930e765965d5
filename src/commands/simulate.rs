//! `mbopt simulate`: plough one design at one speed and write everything a person wants to look at: result
//! JSON (every input, fidelity, seed, version, metrics, stresses), CSV force series, pictures (the mouldboard
//! in 3-D, wear and stress maps, the bed's cross-section by initial layer, forces vs travel), plots (layer
//! histograms before/after, furrow profile, stress distribution), ParaView files of the tools (wear, load,
//! stress per triangle) and, on request, particle and tool frames with a `.pvd` series (particles carry
//! their initial layer and height).

use super::progress::Progress;
use crate::io::{self, vtk};
use crate::outputs::simulate::{
    add_initial_fields, text_summary, traced_layers, write_outputs, write_particles,
    write_tool_frame,
};
use crate::pipeline::{run_evaluation_with_frames, EvalRequest, EvalResult, Frames, Provenance};
use anyhow::{Context, Result};
use serde::Serialize;
use std::cell::RefCell;
use std::path::PathBuf;

#[derive(Serialize)]
struct Output<'a> {
    provenance: Provenance,
    request: &'a EvalRequest,
    result: &'a EvalResult,
}

/// Plough a soil bed with three bottoms of one design (right bottom leading, centre and left following) and
/// write forces, wear, inversion index and stress: JSON, CSV, plots, ParaView files.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    pub pool: super::args::ThreadArgs,
    /// Design file (TOML).
    pub design: PathBuf,
    /// Travel speed(s) [m/s], 0.1 … 3; repeat or comma-separate for several.
    #[arg(long, value_delimiter = ',', default_value = "1.0")]
    pub speed: Vec<f64>,
    #[arg(long, default_value = "screening", help = super::args::fidelity_help())]
    pub fidelity: String,
    /// Soil and tool material file [default: the paper's table, configs/soil-paper.toml].
    #[arg(long)]
    pub soil: Option<PathBuf>,
    /// Seed of the soil bed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Write ParaView frames (particles and tools) with a .pvd series.
    #[arg(long)]
    pub frames: bool,
    /// Simulated time between frames [s].
    #[arg(long, default_value_t = 0.02)]
    pub frame_interval_s: f64,
    /// Output directory [default: out/simulate-<design>-<speed>ms-<fidelity>-seed<seed>].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Directory of cached settled beds.
    #[arg(long, default_value = "out/beds")]
    pub bed_cache: PathBuf,
}

/// Run `mbopt simulate`.
pub fn run(args: &Args) -> Result<()> {
    let req = EvalRequest::from_files(
        &args.design,
        &args.speed,
        &args.fidelity,
        args.soil.as_deref(),
        args.seed,
    )?;
    // At least 1 ms of simulated time between frames: a run then writes at most 1000 frames per simulated
    // second (one per time step would fill a disk).
    if args.frames && !(args.frame_interval_s >= 1e-3 && args.frame_interval_s <= 1.0) {
        anyhow::bail!(
            "--frame-interval-s {} is out of range; allowed: 0.001 … 1 s",
            args.frame_interval_s
        );
    }
    let name = &req.design.design.name;
    let speeds: Vec<String> = req.speeds_m_s.iter().map(|v| format!("{v}")).collect();
    let out: PathBuf = args.out.clone().unwrap_or_else(|| {
        PathBuf::from("out").join(format!(
            "simulate-{name}-{}ms-{}-seed{}",
            speeds.join("_"),
            req.fidelity.name,
            req.seed
        ))
    });
    std::fs::create_dir_all(&out).with_context(|| format!("cannot create {}", out.display()))?;
    let mut bar = Progress::new(&format!("simulate {name}"), 1000);
    let frames_dir = out.join("frames");
    let frame_log: RefCell<Vec<(usize, f64, String, String)>> = RefCell::new(Vec::new());
    let frame_err: RefCell<Option<std::io::Error>> = RefCell::new(None);
    let mut sink = |speed: usize, s: &crate::dem::Snapshot| {
        let k = frame_log.borrow().len();
        let (p, t) = (
            format!("particles_{speed}_{k:05}.vtp"),
            format!("tools_{speed}_{k:05}.vtp"),
        );
        let r = write_particles(&frames_dir.join(&p), s)
            .and_then(|_| write_tool_frame(&frames_dir.join(&t), s));
        if let Err(e) = r {
            frame_err.borrow_mut().get_or_insert(e);
        }
        frame_log.borrow_mut().push((speed, s.time, p, t));
    };
    let frames = args.frames.then_some(Frames {
        interval_s: args.frame_interval_s,
        sink: &mut sink,
    });
    let (result, detail) = run_evaluation_with_frames(
        &req,
        Some(&args.bed_cache),
        &mut |stage, f| bar.fraction(stage, f),
        frames,
    )?;
    bar.finish();
    if let Some(e) = frame_err.into_inner() {
        return Err(e).context("writing ParaView frames");
    }
    let log = frame_log.into_inner();
    if args.frames {
        for (k, _) in req.speeds_m_s.iter().enumerate() {
            for (what, idx) in [("particles", 2), ("tools", 3)] {
                let list: Vec<(f64, String)> = log
                    .iter()
                    .filter(|f| f.0 == k)
                    .map(|f| (f.1, if idx == 2 { f.2.clone() } else { f.3.clone() }))
                    .collect();
                vtk::write_pvd(&frames_dir.join(format!("{what}_{k}.pvd")), &list)?;
            }
        }
    }
    io::write_json(
        &out.join("result.json"),
        &Output {
            provenance: Provenance::current(),
            request: &req,
            result: &result,
        },
    )?;
    write_outputs(&out, &req, &result, &detail)?;
    // Which particles were traced is known only now (the slices are one mean furrow width wide).
    if args.frames {
        for (k, sp) in result.speeds.iter().enumerate() {
            let layers = traced_layers(&req, sp, &detail)?;
            for f in log.iter().filter(|f| f.0 == k) {
                let path = frames_dir.join(&f.2);
                add_initial_fields(&path, &detail.bed.positions, &layers)
                    .with_context(|| format!("adding the initial layers to {}", path.display()))?;
            }
        }
    }
    print!("{}", text_summary(&req, &result));
    println!("wrote {}", out.display());
    Ok(())
}
