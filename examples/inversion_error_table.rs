//! What sets the inversion index's standard error (issue 19 item 3): the modified design ploughed once at
//! each fidelity preset given (seed 1, 1 m/s, beds cached in out/beds), and a table of each furrow's traced
//! length, tracer counts and standard errors, with the 1/√(tracers) check and, for each preset, the bed
//! length at which the mean of the left and centre indices would reach a standard error of 0.02 if each
//! furrow's error keeps falling as 1/√(traced length) (an extrapolation, not a run). Plots
//! (`se_vs_tracers.svg/png`): the standard error against tracer count (log–log, with the counting floor's
//! c/√n line) and against traced length.
//!
//! `cargo run [--release] --example inversion_error_table -- OUT_DIR [--eval-cache DIR] PRESET...`
//! (e.g. `results/inversion-error micro tiny screening`; a preset is a name or a fidelity file); writes
//! OUT_DIR/table.md, OUT_DIR/table.csv and the plots. With `--eval-cache DIR` (repeatable) each run is read
//! from the first of those evaluation caches that holds it (e.g. the fidelity study's, whose seed-1 modified
//! runs are these), else computed into the first.
//! Rows of presets not given are kept from an existing OUT_DIR/table.csv, each with the engine that made it.

use mbopt::io;
use mbopt::pipeline::{DemBackend, EngineVersion, EvalRequest, Provenance};
use mbopt::plot::panels::{panel_chart, ErrPoint, ErrSeries, Panel, PanelChart};
use mbopt::store::Evaluations;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// One furrow of one run.
#[derive(Clone, Debug)]
struct Row {
    preset: String,
    engine: String,
    radius_mm: f64,
    bed_length_m: f64,
    furrow: String,
    traced_m: f64,
    tracers: usize,
    slabs: usize,
    se_batch: Option<f64>,
    se_counting: f64,
    se: f64,
    index: f64,
}

const HEADER: &str = "preset,engine,radius_mm,bed_length_m,furrow,traced_m,tracers,slabs,se_batch,se_counting,se,se_sqrt_n,index";

impl Row {
    fn csv(&self) -> String {
        format!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{}",
            self.preset,
            self.engine,
            self.radius_mm,
            self.bed_length_m,
            self.furrow,
            self.traced_m,
            self.tracers,
            self.slabs,
            self.se_batch.map_or(String::new(), |v| v.to_string()),
            self.se_counting,
            self.se,
            self.se * (self.tracers as f64).sqrt(),
            self.index
        )
    }
}

/// Rows of an existing table.csv (this format, or the earlier one without the engine column, whose rows
/// take `old_engine`).
fn read_rows(path: &Path, old_engine: &str) -> Vec<Row> {
    let Ok(text) = std::fs::read_to_string(path) else {
        return Vec::new();
    };
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name);
    let mut out = Vec::new();
    for l in lines {
        let f: Vec<&str> = l.split(',').collect();
        let get = |name: &str| col(name).and_then(|i| f.get(i).copied());
        let num = |name: &str| get(name).and_then(|v| v.parse::<f64>().ok());
        let (Some(preset), Some(furrow)) = (get("preset"), get("furrow")) else {
            continue;
        };
        let (Some(r), Some(len), Some(t), Some(n), Some(k), Some(sc), Some(se), Some(i)) = (
            num("radius_mm"),
            num("bed_length_m"),
            num("traced_m"),
            num("tracers"),
            num("slabs"),
            num("se_counting"),
            num("se"),
            num("index"),
        ) else {
            continue;
        };
        out.push(Row {
            preset: preset.into(),
            engine: get("engine").unwrap_or(old_engine).into(),
            radius_mm: r,
            bed_length_m: len,
            furrow: furrow.into(),
            traced_m: t,
            tracers: n as usize,
            slabs: k as usize,
            se_batch: num("se_batch"),
            se_counting: sc,
            se,
            index: i,
        });
    }
    out
}

/// The engine named in an existing table.md's provenance line (`engine X,`), else "earlier engine".
fn old_engine(md: &Path) -> String {
    std::fs::read_to_string(md)
        .ok()
        .and_then(|t| {
            let i = t.find("(engine ")? + "(engine ".len();
            let rest = &t[i..];
            let j = rest.find(',')?;
            Some(rest[..j].to_string())
        })
        .unwrap_or_else(|| "earlier engine".into())
}

/// Bed length at which ½ √(Σ_f SE_f² t_f / (t_f + ΔL)) = 0.02 (bisection on ΔL ≥ 0), the traced length of
/// each furrow growing one for one with the bed (docs/design.md §5).
fn bed_for_se(rows: &[&Row], target: f64) -> Option<f64> {
    let l0 = rows.first()?.bed_length_m;
    let se = |dl: f64| {
        0.5 * rows
            .iter()
            .map(|r| r.se * r.se * r.traced_m / (r.traced_m + dl))
            .sum::<f64>()
            .sqrt()
    };
    if se(0.0) <= target {
        return Some(l0);
    }
    let (mut lo, mut hi) = (0.0, 1.0);
    while se(hi) > target {
        hi *= 2.0;
        if hi > 1e4 {
            return None;
        }
    }
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if se(mid) > target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some(l0 + hi)
}

fn plot(rows: &[Row], out: &Path) -> Result<(), String> {
    let pt = |x: f64, y: f64, label: String| ErrPoint {
        x,
        y,
        err: 0.0,
        label,
    };
    let sorted = |key: fn(&Row) -> f64, val: fn(&Row) -> Option<f64>, labels: bool| {
        let mut v: Vec<ErrPoint> = rows
            .iter()
            .filter_map(|r| {
                let l = if labels {
                    format!("{} {}", r.preset, r.furrow)
                } else {
                    String::new()
                };
                Some(pt(key(r), val(r)?, l))
            })
            .collect();
        v.sort_by(|a, b| a.x.total_cmp(&b.x));
        v
    };
    // Counting floor c/√n with c the median of SE_counting·√n.
    let mut c: Vec<f64> = rows
        .iter()
        .map(|r| r.se_counting * (r.tracers as f64).sqrt())
        .collect();
    c.sort_by(f64::total_cmp);
    let c = c.get(c.len() / 2).copied().unwrap_or(f64::NAN);
    let n_range = rows.iter().map(|r| r.tracers as f64);
    let (n0, n1) = n_range.fold((f64::INFINITY, 0.0f64), |(a, b), n| (a.min(n), b.max(n)));
    let floor_line: Vec<ErrPoint> = (0..=20)
        .map(|i| {
            let n = n0 * (n1 / n0).powf(i as f64 / 20.0);
            pt(n, c / n.sqrt(), String::new())
        })
        .collect();
    let n = |r: &Row| r.tracers as f64;
    let t = |r: &Row| r.traced_m;
    let panels = vec![
        Panel {
            title: "standard error against tracer count".into(),
            x_label: "tracers n (top + bottom) [-]".into(),
            y_label: "standard error of I [-]".into(),
            log_x: true,
            log_y: true,
            series: vec![
                ErrSeries {
                    name: "SE quoted".into(),
                    points: sorted(n, |r| Some(r.se), true),
                },
                ErrSeries {
                    name: "counting floor".into(),
                    points: sorted(n, |r| Some(r.se_counting), false),
                },
                ErrSeries {
                    name: "slab batch means".into(),
                    points: sorted(n, |r| r.se_batch, false),
                },
                ErrSeries {
                    name: format!("{c:.2}/√n"),
                    points: floor_line,
                },
            ],
        },
        Panel {
            title: "standard error against traced length".into(),
            x_label: "traced length [m]".into(),
            y_label: "standard error of I [-]".into(),
            log_x: true,
            log_y: true,
            series: vec![
                ErrSeries {
                    name: "SE quoted".into(),
                    points: sorted(t, |r| Some(r.se), true),
                },
                ErrSeries {
                    name: "counting floor".into(),
                    points: sorted(t, |r| Some(r.se_counting), false),
                },
            ],
        },
    ];
    panel_chart(
        &PanelChart {
            title: "inversion index: what sets its standard error (modified design, seed 1, 1 m/s)"
                .into(),
            panels,
        },
        &out.join("se_vs_tracers"),
    )
    .map(|_| ())
}

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let out = PathBuf::from(args.next().expect("OUT_DIR PRESET..."));
    let mut presets: Vec<String> = Vec::new();
    let mut eval_caches: Vec<PathBuf> = Vec::new();
    while let Some(a) = args.next() {
        if a == "--eval-cache" {
            eval_caches.push(PathBuf::from(args.next().expect("--eval-cache DIR")));
        } else {
            presets.push(a);
        }
    }
    let backend = DemBackend {
        bed_dir: Some(PathBuf::from("out/beds")),
        checkpoints: None,
    };
    let scratch = tempfile::tempdir()?;
    let caches = if eval_caches.is_empty() {
        vec![scratch.path().to_path_buf()]
    } else {
        eval_caches.clone()
    };
    let caches: Vec<Evaluations> = caches
        .iter()
        .map(|c| Evaluations::open(c, &backend))
        .collect::<Result<_, _>>()?;
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let earlier = old_engine(&out.join("table.md"));
    let engine = EngineVersion::current().to_string();
    let mut rows = Vec::new();
    for p in &presets {
        // micro beds take the 0.12-scale design of the default study; the others the 1/4-scale one.
        let design = if p == "micro" {
            root.join("studies/modified-tiny.toml")
        } else {
            root.join("configs/modified.toml")
        };
        let req = EvalRequest::from_files(&design, &[1.0], p, None, 1)?;
        eprintln!("{p}: ploughing (or reading the evaluation cache) …");
        let mut found = None;
        for c in &caches {
            if let Some(r) = c.lookup(&req)? {
                found = Some(r);
                break;
            }
        }
        let r = match found {
            Some(r) => r,
            None => caches[0].evaluate(&req, &mut |_, _| {})?.result,
        }
        .map_err(|e| anyhow::anyhow!("{p}: evaluation failed: {e}"))?;
        let preset = req.fidelity.name.clone();
        let m = &r.speeds[0].metrics;
        let st = &m.traced_y_m;
        let e = &m.inversion_error;
        for (name, i, err, y) in [
            ("left", &m.inversion.left, &e.left, st.left_y_m),
            ("centre", &m.inversion.centre, &e.centre, st.centre_y_m),
        ] {
            rows.push(Row {
                preset: preset.clone(),
                engine: engine.clone(),
                radius_mm: req.fidelity.particle_radius_mm,
                bed_length_m: req.fidelity.bed_length_m,
                furrow: name.into(),
                traced_m: y.1 - y.0,
                tracers: err.top_count + err.bottom_count,
                slabs: err.slabs.len(),
                se_batch: err.index_batch_se,
                se_counting: err.index_counting_se,
                se: err.std_error,
                index: i.index,
            });
        }
    }
    let kept = read_rows(&out.join("table.csv"), &earlier)
        .into_iter()
        .filter(|k| !rows.iter().any(|r| r.preset == k.preset))
        .collect::<Vec<_>>();
    rows.extend(kept);
    let mut md = format!(
        "# Inversion index standard error against traced length and particle size\n\n{}. Modified design, \
         seed 1, 1 m/s; `cargo run --example inversion_error_table -- {} {}` (rows of other \
         presets kept from the earlier table, with the engine that made them: `results2` traced the first \
         three quarters of the left bottom's steady window for both furrows; `results3` traces each furrow's \
         whole steady stretch, docs/design.md §5). SE = the larger of the slab batch-means and the counting \
         error; n = tracers (top + bottom); SE·√n should be roughly constant if counting sets the error. \
         L₀.₀₂ = bed length at which the mean of the two furrows' indices would have SE 0.02, extrapolated \
         as each furrow's SE ∝ 1/√(traced length), the traced lengths growing one for one with the bed \
         (the rule since results3). Plot: `se_vs_tracers.svg/png`.\n\n\
         | preset | engine | R [mm] | bed L [m] | furrow | traced [m] | n | slabs | SE batch | SE counting | SE \
         | SE·√n | index |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
        Provenance::current().line(),
        out.display(),
        eval_caches
            .iter()
            .map(|c| format!("--eval-cache {} ", c.display()))
            .chain([presets.join(" ")])
            .collect::<String>()
    );
    let mut csv = format!("{HEADER}\n");
    let mut groups: Vec<(String, String)> = Vec::new();
    for r in &rows {
        let g = (r.preset.clone(), r.engine.clone());
        if !groups.contains(&g) {
            groups.push(g);
        }
    }
    for (p, eng) in &groups {
        let g: Vec<&Row> = rows
            .iter()
            .filter(|r| &r.preset == p && &r.engine == eng)
            .collect();
        for r in &g {
            let f = |v: Option<f64>| v.map_or("–".into(), |v| format!("{v:.4}"));
            let _ = writeln!(
                md,
                "| {} | {} | {} | {} | {} | {:.3} | {} | {} | {} | {:.4} | {:.4} | {:.3} | {:.3} |",
                r.preset,
                r.engine,
                r.radius_mm,
                r.bed_length_m,
                r.furrow,
                r.traced_m,
                r.tracers,
                r.slabs,
                f(r.se_batch),
                r.se_counting,
                r.se,
                r.se * (r.tracers as f64).sqrt(),
                r.index
            );
            let _ = writeln!(csv, "{}", r.csv());
        }
        let mean_se = 0.5 * g.iter().map(|r| r.se * r.se).sum::<f64>().sqrt();
        let l = if eng.contains("results2") {
            "(results2 rule: not extrapolated here)".to_string()
        } else {
            bed_for_se(&g, 0.02).map_or("–".into(), |l| format!("L₀.₀₂ ≈ {l:.2} m"))
        };
        let _ = writeln!(
            md,
            "| {p} | {eng} | | | mean of both | | | | | | {mean_se:.4} | | {l} |"
        );
    }
    io::write_text(&out.join("table.md"), &md)?;
    io::write_text(&out.join("table.csv"), &csv)?;
    plot(&rows, &out).map_err(|e| anyhow::anyhow!("plot: {e}"))?;
    print!("{md}");
    Ok(())
}
