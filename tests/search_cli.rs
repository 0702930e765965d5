//! The `mbopt search` and `mbopt pareto` commands and the `mbopt eval` binary: every output file, resume
//! after a kill (SIGKILL of a process mid-run, rerun, same result, finished evaluations not recomputed), the
//! ε-sweep reusing the cache, and clear request errors. Searches run the commands' library entry points
//! (`mbopt::commands::search::execute`) with the analytic backend of `tests/common` injected, which
//! exercises the plumbing at a fraction of a second per evaluation; physics is not tested here. The killed
//! search is this test binary re-run as a child process on its ignored test `child_search_process`.

mod common;

use common::{root, SyntheticBackend};
use mbopt::study::StudyPlan;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Study file and delay of the child search process (read by this test binary only, never by mbopt).
const CHILD_STUDY: &str = "MBOPT_TEST_CHILD_STUDY";
const CHILD_DELAY_MS: &str = "MBOPT_TEST_CHILD_DELAY_MS";

fn study(dir: &Path, budget: u64) -> PathBuf {
    let text = format!(
        r#"{head}speeds_m_s = [1.0]
seed = 1
spread_seeds = [2, 3]
max_evaluations = {budget}
output_dir = "out"

[variables]
gamma0_deg = {{ min = 22.0, max = 40.0 }}
theta0_deg = {{ min = 38.0, max = 52.0 }}
dtheta_deg = {{ min = 8.0, max = 28.0 }}
q_mm = {{ min = 180.0, max = 320.0 }}

[objective]
furrows = ["left", "centre"]
combine_furrows = "mean"
combine_speeds = "mean"

[limits]
draft_total_n = {{ max = 230.0, weight = 10.0 }}

[pareto]
draft_limits_n = [200.0, 215.0, 230.0]
evaluations_per_level = 6
"#,
        head = common::study_head(
            "cli",
            "configs/literature.toml",
            "configs/modified.toml",
            "configs/fidelity/screening.toml"
        ),
    );
    common::write_study(dir, &text)
}

fn mbopt(args: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_mbopt"));
    c.args(args);
    c
}

fn synthetic(delay_ms: u64) -> SyntheticBackend {
    SyntheticBackend {
        delay: Duration::from_millis(delay_ms),
    }
}

/// `mbopt search` on the analytic backend.
fn search(study: &Path, delay_ms: u64) -> anyhow::Result<()> {
    let plan = StudyPlan::load(study)?;
    let dirs = plan.dirs(None, None);
    mbopt::commands::search::execute(&plan, &dirs, &synthetic(delay_ms))?;
    Ok(())
}

/// `mbopt pareto` on the analytic backend.
fn pareto(study: &Path) -> anyhow::Result<()> {
    let plan = StudyPlan::load(study)?;
    let dirs = plan.dirs(None, None);
    mbopt::commands::pareto::execute(&plan, &dirs, &synthetic(0))?;
    Ok(())
}

/// Cache entries (`<request key>/<key>.json`) below `dir`.
fn cache_entries(dir: &Path) -> usize {
    let Ok(d) = std::fs::read_dir(dir) else {
        return 0;
    };
    d.filter_map(|e| e.ok())
        .filter(|e| e.path().is_dir())
        .map(|e| {
            std::fs::read_dir(e.path()).map_or(0, |f| {
                f.filter_map(|x| x.ok())
                    .filter(|x| x.file_name().to_string_lossy().ends_with(".json"))
                    .count()
            })
        })
        .sum()
}

/// The child of `killed_search_resumes_without_recomputing_and_ends_the_same`: a slow search of the study
/// its parent names (does nothing when run on its own).
#[test]
#[ignore = "run by its parent test as a child process"]
fn child_search_process() {
    let Ok(study) = std::env::var(CHILD_STUDY) else {
        return;
    };
    let delay = std::env::var(CHILD_DELAY_MS).map_or(0, |v| v.parse().unwrap());
    search(Path::new(&study), delay).unwrap();
}

fn summary(out: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

/// The parts of a report that must repeat exactly (wall times and cache counts do not).
fn result_of(s: &Value) -> Value {
    serde_json::json!([
        s["history"],
        s["best_x"],
        s["best_fresh"],
        s["seed_spread"],
        s["result"]
    ])
}

#[test]
fn search_writes_every_output_and_best_toml_is_a_design_file() {
    let dir = tempfile::tempdir().unwrap();
    let p = study(dir.path(), 14);
    search(&p, 0).unwrap();
    let out = dir.path().join("out");
    for f in [
        "evaluations.csv",
        "evaluations.json",
        "best.toml",
        "convergence.svg",
        "convergence.png",
        "pareto.svg",
        "pareto.png",
        "summary.md",
        "summary.json",
    ] {
        let m = std::fs::metadata(out.join(f)).unwrap_or_else(|_| panic!("{f} missing"));
        assert!(m.len() > 0, "{f} empty");
    }
    let s = summary(&out);
    // Inputs, fidelity, seed and version are recorded.
    assert_eq!(s["provenance"]["mbopt_version"], env!("CARGO_PKG_VERSION"));
    assert_eq!(
        s["provenance"]["engine"],
        serde_json::to_value(mbopt::pipeline::EngineVersion::current()).unwrap()
    );
    assert!(s["provenance"]["git_commit"]
        .as_str()
        .is_some_and(|c| !c.is_empty()));
    assert_eq!(s["study"]["study"]["seed"], 1);
    assert_eq!(s["fidelity"]["name"], "screening");
    assert_eq!(s["backend"], "synthetic");
    let evals = s["result"]["evaluations"].as_u64().unwrap();
    assert!((5..=14).contains(&evals), "{evals}");
    // CSV: header + 2 anchors × 3 seeds + every search record on each of its beds + 2 fresh-seed
    // re-evaluations.
    let csv = std::fs::read_to_string(out.join("evaluations.csv")).unwrap();
    let records: usize = s["history"]["records"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| 1 + r["beds"].as_array().map_or(0, |b| b.len()))
        .sum();
    assert_eq!(csv.lines().count(), 1 + 6 + records + 2);
    // The verdict: both paired differences with their intervals, and the detectable difference.
    let v = &s["verdict"];
    for k in ["best_minus_modified", "best_minus_literature"] {
        for f in ["mean", "std_error", "ci95_low", "ci95_high", "resolved"] {
            assert!(!v[k][f].is_null(), "verdict.{k}.{f}");
        }
        let (lo, hi) = (
            v[k]["ci95_low"].as_f64().unwrap(),
            v[k]["ci95_high"].as_f64().unwrap(),
        );
        assert!(lo <= hi);
    }
    assert!(v["detectable_difference"].as_f64().unwrap() > 0.0);
    assert!(s["scatter"]["dof"].as_u64().unwrap() >= 1, "replicates ran");
    // best.toml is a valid, constructible design file with the reported variables.
    let best = mbopt::config::design::DesignFile::load(&out.join("best.toml")).unwrap();
    let bx = s["best_x"].as_array().unwrap();
    assert_eq!(best.design.gamma0_deg, bx[0].as_f64().unwrap());
    assert_eq!(best.design.q_mm, bx[3].as_f64().unwrap());
    let o = mbopt(&["check", out.join("best.toml").to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let md = std::fs::read_to_string(out.join("summary.md")).unwrap();
    for w in [
        "| best |",
        "| literature |",
        "| modified |",
        "Seed spread",
        "## Verdict",
    ] {
        assert!(md.contains(w), "summary.md lacks {w}");
    }
}

#[test]
fn killed_search_resumes_without_recomputing_and_ends_the_same() {
    let dir = tempfile::tempdir().unwrap();
    // Reference: one uninterrupted run.
    let clean = study(&dir.path().join("clean"), 16);
    search(&clean, 0).unwrap();
    let want = summary(&dir.path().join("clean/out"));
    let total = want["computed"].as_u64().unwrap() as usize;
    // A clean run also hits the cache: the modified reference on the study seed is the optimizer's anchor.
    let clean_hits = want["from_cache"].as_u64().unwrap() as usize;
    assert_eq!(clean_hits, 1);
    // Killed run: 60 ms per evaluation, SIGKILL once 8 evaluations are on disk.
    let p = study(&dir.path().join("killed"), 16);
    let cache = dir.path().join("killed/out/cache");
    let mut child = Command::new(std::env::current_exe().unwrap())
        .args([
            "--exact",
            "child_search_process",
            "--ignored",
            "--test-threads=1",
        ])
        .env(CHILD_STUDY, &p)
        .env(CHILD_DELAY_MS, "60")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let t = Instant::now();
    while cache_entries(&cache) < 8 {
        assert!(
            t.elapsed() < Duration::from_secs(60),
            "search made no progress"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let done = cache_entries(&cache);
    assert!(done < total, "killed before the end ({done} of {total})");
    assert!(!dir.path().join("killed/out/summary.json").exists());
    search(&p, 0).unwrap();
    let got = summary(&dir.path().join("killed/out"));
    assert_eq!(
        got["from_cache"].as_u64().unwrap() as usize,
        done + clean_hits,
        "every finished evaluation reused"
    );
    assert_eq!(
        got["computed"].as_u64().unwrap() as usize,
        total - done,
        "only the missing ones computed"
    );
    assert_eq!(
        result_of(&got),
        result_of(&want),
        "resumed search ends with the same result"
    );
    assert_eq!(cache_entries(&cache), total);
}

#[test]
fn pareto_sweep_reuses_the_search_cache() {
    let dir = tempfile::tempdir().unwrap();
    let p = study(dir.path(), 12);
    search(&p, 0).unwrap();
    let out = dir.path().join("out");
    let before = cache_entries(&out.join("cache"));
    pareto(&p).unwrap();
    let sweep: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("pareto_sweep.json")).unwrap())
            .unwrap();
    assert_eq!(sweep["levels"].as_array().unwrap().len(), 3);
    // The anchors (and the sweep's first designs) were already evaluated by the search.
    assert!(sweep["from_cache"].as_u64().unwrap() >= 2, "{sweep}");
    assert_eq!(
        cache_entries(&out.join("cache")),
        before + sweep["computed"].as_u64().unwrap() as usize
    );
    // The refined front is non-dominated and sorted by draft; every point meets the largest limit.
    let front = sweep["front"].as_array().unwrap();
    assert!(!front.is_empty());
    for w in front.windows(2) {
        assert!(w[0][0].as_f64() < w[1][0].as_f64() && w[0][1].as_f64() < w[1][1].as_f64());
    }
    for f in [
        "pareto_front.csv",
        "pareto_refined.svg",
        "pareto_refined.png",
    ] {
        assert!(out.join(f).exists(), "{f} missing");
    }
    // Error bars on both axes: every anchor carries its (draft, objective) standard errors, and the plot
    // draws two bars (draft and objective) for each evaluated design and anchor.
    let errs = sweep["anchor_std_errors"].as_array().unwrap();
    assert_eq!(errs.len(), sweep["anchors"].as_array().unwrap().len());
    for e in errs {
        let (d, o) = (e[0].as_f64().unwrap(), e[1].as_f64().unwrap());
        assert!(d > 0.0 && o > 0.0, "{e}");
    }
    let evaluated = sweep["history"]["records"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|r| r["evaluated"] == true)
        .count();
    let csv = std::fs::read_to_string(out.join("pareto_front.csv")).unwrap();
    assert!(
        csv.starts_with("draft_total_n,draft_total_n_se,objective,objective_se,"),
        "{csv}"
    );
    for line in csv.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        assert!(f[1].parse::<f64>().unwrap() > 0.0 && f[3].parse::<f64>().unwrap() > 0.0);
    }
    let svg = std::fs::read_to_string(out.join("pareto_refined.svg")).unwrap();
    let bars = svg.matches("<polyline").count();
    assert!(
        bars >= 2 * (evaluated + errs.len()),
        "{bars} lines for {evaluated} evaluations"
    );
}

#[test]
fn bad_requests_and_studies_fail_with_file_and_field() {
    let dir = tempfile::tempdir().unwrap();
    let req = dir.path().join("req.json");
    std::fs::write(&req, r#"{"design": {}, "seed": 1, "colour": 3}"#).unwrap();
    let o = mbopt(&["eval", req.to_str().unwrap()]).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(
        o.status.code(),
        Some(mbopt::commands::eval::exit::BAD_INPUT)
    );
    assert!(err.contains("req.json") && err.contains("line 1"), "{err}");
    // A study with an out-of-range bound.
    let p = study(dir.path(), 10);
    let text = std::fs::read_to_string(&p)
        .unwrap()
        .replace("min = 180.0, max = 320.0", "min = 180.0, max = 900.0");
    std::fs::write(&p, text).unwrap();
    let o = mbopt(&["search", p.to_str().unwrap()]).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1));
    for w in ["study.toml", "variables.q_mm.max", "900", "100 … 500"] {
        assert!(err.contains(w), "`{w}` missing in: {err}");
    }
    assert!(
        !dir.path().join("out").exists(),
        "nothing evaluated for a bad study"
    );
}

#[test]
fn verify_section_reevaluates_best_and_anchors_at_the_finer_fidelity() {
    let dir = tempfile::tempdir().unwrap();
    let p = study(dir.path(), 8);
    let micro = root().join("configs/fidelity/micro.toml");
    let text = std::fs::read_to_string(&p).unwrap()
        + &format!(
            "\n[verify]\nfidelity = \"{}\"\nseeds = [4, 5]\n",
            micro.display()
        );
    std::fs::write(&p, text).unwrap();
    search(&p, 0).unwrap();
    let out = dir.path().join("out");
    let s = summary(&out);
    let v = &s["verification"];
    assert_eq!(v["fidelity"]["name"], "micro");
    assert_eq!(v["seeds"], serde_json::json!([4, 5]));
    let designs = v["designs"].as_array().unwrap();
    let names: Vec<_> = designs
        .iter()
        .map(|d| d["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["best", "literature", "modified"]);
    for d in designs {
        assert_eq!(d["objective"].as_array().unwrap().len(), 2);
    }
    // The paired differences are the per-seed differences of the reported objectives.
    let obj = |i: usize, k: usize| designs[i]["objective"][k].as_f64().unwrap();
    let m = ((obj(0, 0) - obj(2, 0)) + (obj(0, 1) - obj(2, 1))) / 2.0;
    let got = v["best_minus_modified"]["mean"].as_f64().unwrap();
    assert!((got - m).abs() < 1e-12, "{got} vs {m}");
    assert_eq!(v["best_minus_modified"]["n"], 2);
    // Six verification rows in the CSV, at the verification seeds.
    let csv = std::fs::read_to_string(out.join("evaluations.csv")).unwrap();
    let rows: Vec<_> = csv.lines().filter(|l| l.contains(",verify,")).collect();
    assert_eq!(rows.len(), 6, "{csv}");
    let md = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(md.contains("Verification at fidelity `micro`"), "{md}");
    assert!(md.contains("best − modified"), "{md}");
    // Bad [verify] sections name the field.
    for (bad, field) in [
        ("seeds = [4, 5]", "seeds = []"),
        (micro.to_str().unwrap(), "no-such-level"),
    ] {
        let t = std::fs::read_to_string(&p).unwrap().replace(bad, field);
        let q = dir.path().join("bad.toml");
        std::fs::write(&q, t).unwrap();
        let o = mbopt(&["search", q.to_str().unwrap()]).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{err}");
        let want = if field.starts_with("seeds") {
            "verify.seeds"
        } else {
            "verify.fidelity"
        };
        assert!(err.contains(want) && err.contains("bad.toml"), "{err}");
    }
}

#[test]
fn promotion_levels_rank_the_best_candidates_at_finer_fidelities() {
    let dir = tempfile::tempdir().unwrap();
    let p = study(dir.path(), 14);
    let micro = root().join("configs/fidelity/micro.toml");
    let tiny = root().join("configs/fidelity/tiny.toml");
    let text = std::fs::read_to_string(&p).unwrap()
        + &format!(
            "\n[[promote]]\nfidelity = \"{}\"\ncandidates = 3\nseeds = [4, 5]\n\n[[promote]]\nfidelity = \"{}\"\ncandidates = 2\nseeds = [6, 7]\n",
            micro.display(),
            tiny.display()
        );
    std::fs::write(&p, text).unwrap();
    search(&p, 0).unwrap();
    let out = dir.path().join("out");
    let s = summary(&out);
    let pr = &s["promotion"];
    let levels = pr["levels"].as_array().unwrap();
    assert_eq!(levels.len(), 2);
    assert_eq!(levels[0]["designs"].as_array().unwrap().len(), 3);
    assert_eq!(levels[1]["designs"].as_array().unwrap().len(), 2);
    // Level 2 takes level 1's best two, in level 1's ranking order.
    let r0 = levels[0]["ranking"].as_array().unwrap();
    for k in 0..2 {
        let i = r0[k].as_u64().unwrap() as usize;
        assert_eq!(levels[1]["designs"][k]["x"], levels[0]["designs"][i]["x"]);
    }
    let tau = levels[0]["kendall_tau"].as_f64().unwrap();
    assert!((-1.0..=1.0).contains(&tau));
    // The final best is level 2's top, verified with both anchors at the finest level (tiny).
    let top = levels[1]["ranking"][0].as_u64().unwrap() as usize;
    assert_eq!(pr["final_best"], levels[1]["designs"][top]["x"]);
    assert_eq!(s["best_x"], pr["final_best"]);
    assert_eq!(s["verification"]["fidelity"]["name"], "tiny");
    assert_eq!(s["verdict"]["fidelity"], "tiny");
    assert_eq!(s["verdict"]["seeds"], serde_json::json!([6, 7]));
    let csv = std::fs::read_to_string(out.join("evaluations.csv")).unwrap();
    assert_eq!(
        csv.lines().filter(|l| l.contains(",promote,")).count(),
        3 * 2 + 2 * 2
    );
    let md = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(md.contains("## Promotion"), "{md}");
    // A level promoting more designs than the one before is refused with its field.
    let t = std::fs::read_to_string(&p)
        .unwrap()
        .replace("candidates = 2", "candidates = 5");
    let q = dir.path().join("bad.toml");
    std::fs::write(&q, t).unwrap();
    let o = mbopt(&["search", q.to_str().unwrap()]).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("promote[1].candidates") && err.contains("bad.toml"),
        "{err}"
    );
}
