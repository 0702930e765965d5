//! The study → optimizer glue without the DEM: study-file errors, the variable mapping and pre-check, the
//! objective and constraints, cache keys of requests, the seed spread, and thread-count independence (with
//! the analytic backend, which exercises the plumbing, not physics).

use crate::common;

use common::SyntheticBackend;
use mbopt::config::study::StudyFile;
use mbopt::objective::catalogue::{DRAFT_TOTAL as DRAFT, STRESS_MAX as STRESS, WEAR_TOTAL as WEAR};
use mbopt::objective::{EvalSummary, SpeedValues};
use mbopt::optimize::Outcome;
use mbopt::pipeline::{Backend, EvalRequest, EvalResult, Provenance};
use mbopt::store::canonical::request_key as cache_key;
use mbopt::study::search::{anchors, run_search};
use mbopt::study::stats::{pooled_std, sample_std};
use mbopt::study::{ProgressState, StudyEvaluator, StudyPlan};
use std::path::{Path, PathBuf};
use std::time::Duration;

/// A valid study in `dir` with `edit` applied to its text; returns its path.
fn study(dir: &Path, edit: &dyn Fn(String) -> String) -> PathBuf {
    let text = format!(
        r#"{head}speeds_m_s = [1.0, 1.5]
seed = 1
spread_seeds = [2, 3]
max_evaluations = 16
parallel_evaluations = 1
output_dir = "out"

[variables]
gamma0_deg = {{ min = 22.0, max = 40.0 }}
theta0_deg = {{ min = 38.0, max = 52.0 }}
dtheta_deg = {{ min = 8.0, max = 28.0 }}
q_mm = {{ fixed = 250.0 }}
ellipse_x_mm = {{ min = 140.0, max = 280.0 }}

[objective]
furrows = ["left", "centre"]
combine_furrows = "mean"
combine_speeds = "min"

[limits]
draft_total_n = {{ max = 320.0, weight = 10.0 }}
wear_total_mm = {{ max = 0.5, weight = 1.0 }}
stress_max_mpa = {{ max = 120.0, weight = 10.0 }}
"#,
        head = common::study_head(
            "t",
            "configs/literature.toml",
            "configs/modified.toml",
            "configs/fidelity/screening.toml"
        ),
    );
    common::write_study(dir, &edit(text))
}

#[test]
fn bad_study_files_name_file_field_value_and_range() {
    let dir = tempfile::tempdir().unwrap();
    let ok = study(dir.path(), &|s| s);
    StudyPlan::load(&ok).expect("the template study is valid");
    // (edit, fragments the message must contain)
    type Edit = Box<dyn Fn(String) -> String>;
    let cases: Vec<(Edit, Vec<&str>)> = vec![
        (
            Box::new(|s: String| s.replace("min = 22.0, max = 40.0", "min = 10.0, max = 40.0")),
            vec!["variables.gamma0_deg.min", "10", "15 … 50"],
        ),
        (
            Box::new(|s: String| s.replace("min = 38.0, max = 52.0", "min = 52.0, max = 38.0")),
            vec!["variables.theta0_deg.min", "52", "min must be below max"],
        ),
        (
            Box::new(|s: String| s.replace("q_mm = { fixed", "qq_mm = { fixed")),
            vec!["variables.qq_mm", "unknown design variable", "gamma0_deg"],
        ),
        (
            Box::new(|s: String| s.replace("base = \"modified\"", "base = \"literature\"")),
            vec!["variables.ellipse_x_mm", "modified profile"],
        ),
        (
            Box::new(|s: String| s.replace("max_evaluations = 16", "max_evaluations = 2")),
            vec!["study.max_evaluations", "2", "3 … 100000"],
        ),
        // Fresh beds must be distinct and not the study's bed.
        (
            Box::new(|s: String| s.replace("spread_seeds = [2, 3]", "spread_seeds = [2, 2]")),
            vec!["study.spread_seeds", "seed 2 appears twice"],
        ),
        (
            Box::new(|s: String| s.replace("spread_seeds = [2, 3]", "spread_seeds = [2, 1]")),
            vec!["study.spread_seeds", "seed 1 is study.seed"],
        ),
        (
            Box::new(|s: String| s.replace("speeds_m_s = [1.0, 1.5]", "speeds_m_s = [1.0, 9.0]")),
            vec!["study.speeds_m_s[1]", "9", "0.1 … 3 m/s"],
        ),
        (
            Box::new(|s: String| {
                let i = s.find("fidelity = \"").unwrap();
                let j = s[i + 12..].find('"').unwrap() + i + 12;
                format!("{}fidelity = \"nosuchpreset\"{}", &s[..i], &s[j + 1..])
            }),
            vec!["study.fidelity", "nosuchpreset", "no preset file found"],
        ),
        (
            Box::new(|s: String| s + "\n[pareto]\ndraft_limits_n = [300.0, -1.0]\n"),
            vec!["pareto.draft_limits_n[1]", "-1", "greater than 0"],
        ),
        (
            Box::new(|s: String| s.replace("weight = 1.0", "weight = -1.0")),
            vec!["limits.wear_total_mm.weight", "-1"],
        ),
        (
            Box::new(|s: String| s.replace("combine_speeds = \"min\"", "combine_speeds = \"max\"")),
            vec!["study.toml", "combine_speeds"],
        ),
        (
            Box::new(|s: String| s + "\n[search]\nmax_beds_per_candidate = 0\n"),
            vec!["search.max_beds_per_candidate", "0", "1 … 64"],
        ),
        (
            Box::new(|s: String| s + "\n[search]\nnoise_replicates = 1\n"),
            vec![
                "search.noise_replicates",
                "1",
                "0 (no scatter estimate) or 2 … 64",
            ],
        ),
        (
            Box::new(|s: String| s + "\n[search]\njitter_fraction = 0.1\n"),
            vec!["search.jitter_fraction", "0.1", "(0, 0.05]"],
        ),
        (
            Box::new(|s: String| {
                s + "\n[search]\nmax_beds_per_candidate = 3\nbed_seeds = [40, 3]\n"
            }),
            vec![
                "search.bed_seeds",
                "3",
                "differ from study.seed, study.spread_seeds",
            ],
        ),
        (
            Box::new(|s: String| s + "\n[search]\nmax_beds_per_candidate = 3\nbed_seeds = [40]\n"),
            vec![
                "search.bed_seeds",
                "1 seeds",
                "at least max_beds_per_candidate − 1",
            ],
        ),
    ];
    // A promoted level must compute what the objective and the limits need.
    let forces_only = dir.path().join("forces-only.toml");
    let micro =
        std::fs::read_to_string(common::root().join("configs/fidelity/micro.toml")).unwrap();
    let all = "metrics = [\"forces\", \"inversion\", \"wear\", \"stress\"]";
    assert!(micro.contains(all));
    std::fs::write(&forces_only, micro.replace(all, "metrics = [\"forces\"]")).unwrap();
    let promote = format!(
        "\n[[promote]]\nfidelity = \"{}\"\ncandidates = 2\nseeds = [4]\n",
        forces_only.display()
    );
    let mut cases = cases;
    cases.push((
        Box::new(move |s: String| s + &promote),
        vec!["promote[0].fidelity", "does not compute"],
    ));
    for (k, (edit, want)) in cases.iter().enumerate() {
        let sub = dir.path().join(format!("case{k}"));
        std::fs::create_dir_all(&sub).unwrap();
        let p = study(&sub, edit.as_ref());
        let msg = StudyPlan::load(&p)
            .err()
            .unwrap_or_else(|| panic!("case {k} must be refused"))
            .to_string();
        assert!(
            msg.contains(&p.display().to_string()) || msg.contains("study.toml"),
            "case {k}: {msg}"
        );
        for w in want {
            assert!(msg.contains(w), "case {k}: `{w}` missing in: {msg}");
        }
    }
}

#[test]
fn variables_map_onto_design_fields_and_anchors_coincide() {
    let dir = tempfile::tempdir().unwrap();
    let plan = StudyPlan::load(&study(dir.path(), &|s| s)).unwrap();
    assert_eq!(
        plan.names(),
        [
            "gamma0_deg",
            "theta0_deg",
            "dtheta_deg",
            "q_mm",
            "ellipse_x_mm"
        ]
    );
    assert_eq!(plan.space.dim(), 4, "q_mm is fixed");
    let d = plan.design_at(&[33.0, 41.0, 12.0, 250.0, 190.0], "x");
    assert_eq!(
        (
            d.design.gamma0_deg,
            d.design.theta0_deg,
            d.design.dtheta_deg,
            d.design.q_mm
        ),
        (33.0, 41.0, 12.0, 250.0)
    );
    assert_eq!(d.profile.ellipse_x_mm, Some(190.0));
    // Not a study variable: stays at the base (modified) design's value, i.e. the through-C default.
    assert_eq!(d.profile.ellipse_z_mm, None);
    assert_eq!(d.design.dh_mm, plan.modified.design.dh_mm);
    // Through-C default semi-axis √(b² − a²) = √(250² − 150²) = 200 mm exactly.
    let an = anchors(&plan);
    assert_eq!(an[0].2, vec![30.0, 45.0, 17.0, 250.0, 200.0]);
    assert_eq!(an[0].2, an[1].2, "Table 1 anchors share every variable");
    assert_eq!(an[0].1.profile.kind, plan.literature.profile.kind);
    // Pre-check: the anchors are constructible; θ0 + Δθ ≥ 90° is not (design-file rule).
    assert!(plan.precheck(&an[1].2).is_ok());
    let e = plan
        .precheck(&[30.0, 52.0, 40.0, 250.0, 200.0])
        .unwrap_err();
    assert!(e.contains("theta0") || e.contains("θ"), "{e}");
    // Linear constraint θ0 + Δθ ≤ 89° is part of the space.
    assert_eq!(plan.space.linear_constraints().len(), 1);
}

fn summary(speeds: &[(f64, f64, f64, f64, f64, f64)]) -> EvalSummary {
    EvalSummary {
        provenance: Provenance::current(),
        request_key: "k".into(),
        backend: "t".into(),
        fidelity: "t".into(),
        seed: 1,
        particles: 0,
        speeds: speeds
            .iter()
            .map(|&(v, l, c, d, w, s)| SpeedValues {
                speed_m_s: v,
                values: [
                    ("inversion_left", l),
                    ("inversion_centre", c),
                    ("draft_total_n", d),
                    ("wear_total_mm", w),
                    ("stress_max_mpa", s),
                ]
                .into_iter()
                .map(|(k, v)| (k.to_string(), v))
                .collect(),
                std_errors: Default::default(),
                tracers: Default::default(),
            })
            .collect(),
        failure: None,
        wall_s: 0.0,
    }
}

#[test]
fn objective_and_constraints_combine_as_the_study_says() {
    let dir = tempfile::tempdir().unwrap();
    let mut plan = StudyPlan::load(&study(dir.path(), &|s| s)).unwrap();
    // Each limit's metric is combined over the speeds as the catalogue says (draft, wear, stress: the
    // largest, since a limit must hold at every speed), whatever order the speeds are listed in.
    let s = summary(&[
        (1.5, 1.0, 0.5, 300.0, 0.2, 90.0),
        (1.0, 1.2, 1.0, 250.0, 0.3, 80.0),
    ]);
    // mean over furrows then min over speeds: min(0.75, 1.1) = 0.75 (exact in binary).
    assert_eq!(plan.objective(&s), Some(0.75));
    let o = plan.outcome(&s);
    assert_eq!(
        o.constraint(DRAFT).unwrap().value,
        300.0,
        "largest draft over speeds"
    );
    assert_eq!(
        o.constraint(WEAR).unwrap().value,
        0.3,
        "largest wear over speeds"
    );
    assert_eq!(
        o.constraint(STRESS).unwrap().value,
        90.0,
        "largest stress over speeds"
    );
    assert!(o.is_feasible());
    plan.study.objective.combine_furrows = mbopt::config::study::Combine::Min;
    plan.study.objective.combine_speeds = mbopt::config::study::Combine::Mean;
    // min over furrows (0.5, 1.0) then mean = 0.75.
    assert_eq!(plan.objective(&s), Some(0.75));
    plan.study.objective.furrows = vec![mbopt::config::study::Furrow::Left];
    assert_eq!(plan.objective(&s), Some(1.1));
    let mut f = s.clone();
    f.failure = Some("unstable".into());
    assert!(matches!(plan.outcome(&f), Outcome::Failed { .. }));
    let over = summary(&[(1.0, 1.0, 1.0, 330.0, 0.1, 10.0)]);
    assert!(!plan.outcome(&over).is_feasible(), "330 N > 320 N limit");
    // The slower speed's larger draft binds too (max over speeds, not the fastest speed's).
    let slow = summary(&[
        (1.5, 1.0, 1.0, 300.0, 0.1, 10.0),
        (1.0, 1.0, 1.0, 330.0, 0.1, 10.0),
    ]);
    assert_eq!(plan.outcome(&slow).constraint(DRAFT).unwrap().value, 330.0);
    // A limit whose metric was not computed fails the evaluation instead of passing it.
    let mut no_stress = s.clone();
    for sp in &mut no_stress.speeds {
        sp.values.remove("stress_max_mpa");
    }
    assert!(
        matches!(plan.outcome(&no_stress), Outcome::Failed { ref reason } if reason.contains("stress_max_mpa"))
    );
}

#[test]
fn request_keys_change_with_every_input() {
    let dir = tempfile::tempdir().unwrap();
    let plan = StudyPlan::load(&study(dir.path(), &|s| s)).unwrap();
    let x = [30.0, 45.0, 17.0, 250.0, 200.0];
    let base = plan.request_at(&x, 1);
    let k0 = cache_key(&base).unwrap();
    assert_eq!(
        k0,
        cache_key(&plan.request_at(&x, 1)).unwrap(),
        "same input, same key"
    );
    type Edit = fn(&mut EvalRequest);
    let edits: Vec<(&str, Edit)> = vec![
        ("design γ0 by one ulp", |r| {
            r.design.design.gamma0_deg = f64::from_bits(r.design.design.gamma0_deg.to_bits() + 1)
        }),
        ("design name", |r| r.design.design.name.push('x')),
        ("mesh edge", |r| r.design.mesh.edge_mm = 3.0),
        ("profile ellipse", |r| {
            r.design.profile.ellipse_z_mm = Some(150.0)
        }),
        ("soil friction", |r| {
            r.soil.soil_soil.friction_coefficient = 0.51
        }),
        ("tool Archard", |r| r.soil.tool.archard_w_per_pa = 2e-8),
        ("fidelity radius", |r| r.fidelity.particle_radius_mm = 6.0),
        ("fidelity margin", |r| r.fidelity.active_margin_m = 0.2),
        ("speeds", |r| r.speeds_m_s.push(2.0)),
        ("seed", |r| r.seed = 2),
        ("layout", |r| r.layout = Some(Default::default())),
        ("stress options", |r| r.stress = Some(Default::default())),
    ];
    let mut keys = vec![k0];
    for (what, e) in edits {
        let mut r = base.clone();
        e(&mut r);
        let k = cache_key(&r).unwrap();
        assert!(!keys.contains(&k), "{what} did not change the key");
        keys.push(k);
    }
}

#[test]
fn seed_spread_statistics() {
    // Sample std of 1, 2, 3, 4: √(5/3).
    assert!((sample_std(&[1.0, 2.0, 3.0, 4.0]) - (5.0f64 / 3.0).sqrt()).abs() < 1e-15);
    assert_eq!(sample_std(&[7.0]), 0.0);
    // Pooled: (1·s₁² + 2·s₂²) / 3 with s₁² = 0.5 (1, 2) and s₂² = 1 (0, 1, 2) → √(2.5/3).
    let p = pooled_std(&[vec![1.0, 2.0], vec![0.0, 1.0, 2.0]]);
    assert!((p - (2.5f64 / 3.0).sqrt()).abs() < 1e-15);
}

fn search_with(parallel: u64, threads: usize) -> String {
    let dir = tempfile::tempdir().unwrap();
    let p = study(dir.path(), &|s| {
        s.replace(
            "parallel_evaluations = 1",
            &format!("parallel_evaluations = {parallel}"),
        )
    });
    let plan = StudyPlan::new(StudyFile::load(&p).unwrap(), &p).unwrap();
    let backend = SyntheticBackend {
        delay: Duration::ZERO,
    };
    let cb = |_: &ProgressState| {};
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let ev = StudyEvaluator::new(&plan, &backend, &dir.path().join("cache"), &cb).unwrap();
        let r = run_search(&ev).unwrap();
        assert_eq!(r.computed, ev.state().computed);
        assert!(r.result.evaluations <= 16);
        assert!(r.seed_spread > 0.0, "synthetic seeds differ");
        // Only the design vectors and outcomes: wall times differ between runs.
        serde_json::to_string(&(&r.history, &r.best_x, &r.best_fresh, r.seed_spread)).unwrap()
    })
}

#[test]
fn results_do_not_depend_on_parallel_evaluations_or_threads() {
    let a = search_with(1, 1);
    assert_eq!(a, search_with(3, 2));
    assert_eq!(a, search_with(8, 4));
}

/// A backend whose result has a NaN metric (a broken simulation).
struct NanBackend;

impl Backend for NanBackend {
    fn name(&self) -> &str {
        "nan"
    }
    fn run(&self, req: &EvalRequest, p: &mut dyn FnMut(&str, f64)) -> anyhow::Result<EvalResult> {
        let mut r = SyntheticBackend {
            delay: Duration::ZERO,
        }
        .run(req, p)?;
        r.speeds[0].metrics.inversion.left.index = f64::NAN;
        Ok(r)
    }
}

#[test]
fn non_finite_results_are_cached_failures() {
    let dir = tempfile::tempdir().unwrap();
    let plan = StudyPlan::load(&study(dir.path(), &|s| s)).unwrap();
    let cb = |_: &ProgressState| {};
    let ev = StudyEvaluator::new(&plan, &NanBackend, &dir.path().join("cache"), &cb).unwrap();
    let req = plan.request_at(&[30.0, 45.0, 17.0, 250.0, 200.0], 1);
    let s = ev.summary(&req).unwrap();
    let why = s.failure.clone().expect("NaN inversion is a failure");
    assert!(why.contains("inversion.left.index"), "{why}");
    assert!(matches!(plan.outcome(&s), Outcome::Failed { .. }));
    // Stored and read back, not recomputed.
    assert_eq!(ev.summary(&req).unwrap(), s);
    assert_eq!(ev.state().computed, 1);
    assert_eq!(ev.state().cached, 1);
}

/// A cache entry of another engine version or backend is never served: the request is recomputed, and
/// the evaluator says so (`stale`).
#[test]
fn entries_of_another_engine_or_backend_are_recomputed_and_reported() {
    use mbopt::pipeline::EngineVersion;
    use mbopt::store::{Cache, Origin, Stored};
    let dir = tempfile::tempdir().unwrap();
    let plan = StudyPlan::load(&study(dir.path(), &|s| {
        s.replace("speeds_m_s = [1.0, 1.5]", "speeds_m_s = [1.0]")
    }))
    .unwrap();
    let req = plan.request_at(&[30.0, 45.0, 17.0, 250.0, 200.0], 1);
    let cache_dir = dir.path().join("cache");
    let synthetic = SyntheticBackend {
        delay: Duration::ZERO,
    };
    // Plant a result from an older engine with a wrong objective, under this backend's name.
    let mut planted = synthetic.run(&req, &mut |_, _| {}).unwrap();
    planted.speeds[0].metrics.inversion.left.index = 99.0;
    let mut old = EngineVersion::current();
    old.results_version -= 1;
    let cache = Cache::open(&cache_dir).unwrap();
    let origin = |engine: EngineVersion, backend: &str| Origin {
        engine,
        backend: backend.into(),
    };
    cache
        .put(
            &req.at_speed(1.0),
            &origin(old, "synthetic"),
            &Stored::Done(Box::new(planted.clone())),
        )
        .unwrap();
    // And one from another backend at the current engine.
    cache
        .put(
            &req.at_speed(1.0),
            &origin(EngineVersion::current(), "dem"),
            &Stored::Done(Box::new(planted)),
        )
        .unwrap();
    let cb = |_: &ProgressState| {};
    let ev = StudyEvaluator::new(&plan, &synthetic, &cache_dir, &cb).unwrap();
    let s = ev.summary(&req).unwrap();
    assert_ne!(
        s.at_speed("inversion_left", 1.0),
        Some(99.0),
        "served a foreign entry"
    );
    assert_eq!(
        s.at_speed("inversion_left", 1.0),
        Some(common::synthetic_base(&req.at_speed(1.0)))
    );
    assert_eq!(s.backend, "synthetic");
    assert_eq!(s.provenance.engine, EngineVersion::current());
    let st = ev.state();
    assert_eq!((st.computed, st.cached, st.stale), (1, 0, 1));
    // Now it is cached under its own engine and backend.
    ev.summary(&req).unwrap();
    assert_eq!(ev.state().cached, 1);
}
