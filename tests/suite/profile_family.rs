//! The profile family (issue 21, items 1–4): both published profiles are distinct points of one continuous
//! family. At their parameters the family draws the literature and the modified constructions (segments to
//! 1e-9 m, the same meshed area) for the 1/4-scale design files, their full-scale versions and the 1/8-scale
//! copies; every point on the path between them and at the corners of the shipped study's bounds meshes
//! (checks inside `generate`: finite, no degenerate or flipped triangle, one boundary loop, area within
//! tolerance of the quadrature) or is refused with the broken constraint named; design and study files take
//! the new fields with range errors; `base = "family"` maps the two anchors to distinct vectors that rebuild
//! their profiles.

use mbopt::config::design::DesignFile;
use mbopt::config::study::StudyFile;
use mbopt::geometry::profile::{Profile, ProfileKind, Segment};
use mbopt::geometry::GeometryError;
use mbopt::study::anchors::{distance_to_literature, distance_to_modified, scaled_norm};
use mbopt::study::StudyPlan;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Canonical JSON of the existing design files, recorded before the family kind existed (cache keys).
const BEFORE: [(&str, &str); 4] = [
    (
        "configs/literature.toml",
        r#"{"design":{"name":"literature","gamma0_deg":30.0,"theta0_deg":45.0,"dtheta_deg":17.0,"q_mm":250.0,"a_mm":150.0,"b_mm":250.0,"dh_mm":9.42,"eps_deg":5.0,"scale":0.25},"profile":{"kind":"literature","turning_point_x_mm":225.6,"turning_point_z_mm":0.0,"tip_start_deg":90.0},"mesh":{"edge_mm":4.0,"area_tolerance":0.001}}"#,
    ),
    (
        "configs/modified.toml",
        r#"{"design":{"name":"modified","gamma0_deg":30.0,"theta0_deg":45.0,"dtheta_deg":17.0,"q_mm":250.0,"a_mm":150.0,"b_mm":250.0,"dh_mm":9.42,"eps_deg":5.0,"scale":0.25},"profile":{"kind":"modified"},"mesh":{"edge_mm":4.0,"area_tolerance":0.001}}"#,
    ),
    (
        "studies/literature-tiny.toml",
        r#"{"design":{"name":"literature-tiny","gamma0_deg":30.0,"theta0_deg":45.0,"dtheta_deg":17.0,"q_mm":250.0,"a_mm":150.0,"b_mm":250.0,"dh_mm":9.42,"eps_deg":5.0,"scale":0.12},"profile":{"kind":"literature","turning_point_x_mm":225.6,"turning_point_z_mm":0.0,"tip_start_deg":90.0},"mesh":{"edge_mm":4.0,"area_tolerance":0.001}}"#,
    ),
    (
        "studies/modified-tiny.toml",
        r#"{"design":{"name":"modified-tiny","gamma0_deg":30.0,"theta0_deg":45.0,"dtheta_deg":17.0,"q_mm":250.0,"a_mm":150.0,"b_mm":250.0,"dh_mm":9.42,"eps_deg":5.0,"scale":0.12},"profile":{"kind":"modified"},"mesh":{"edge_mm":4.0,"area_tolerance":0.001}}"#,
    ),
];

#[test]
fn existing_design_files_serialize_as_before() {
    for (f, json) in BEFORE {
        let d = DesignFile::load(&root().join(f)).unwrap();
        assert_eq!(serde_json::to_string(&d).unwrap(), json, "{f}");
    }
}

/// Largest distance between two segment lists, sampled at nine parameters per segment [m] (∞ if the lists
/// differ in length or segment type).
fn deviation(a: &Profile, b: &Profile) -> f64 {
    if a.segments.len() != b.segments.len() {
        return f64::INFINITY;
    }
    let mut worst: f64 = 0.0;
    for (s, t) in a.segments.iter().zip(&b.segments) {
        if std::mem::discriminant(s) != std::mem::discriminant(t) {
            return f64::INFINITY;
        }
        for i in 0..=8 {
            let (p, q) = (s.at(i as f64 / 8.0), t.at(i as f64 / 8.0));
            worst = worst.max((p[0] - q[0]).hypot(p[1] - q[1]));
        }
    }
    worst
}

/// The published pairs: (literature, modified) design files at their own scale, and the 1/4-scale files at
/// full scale.
fn pairs() -> Vec<(DesignFile, DesignFile)> {
    let load = |f: &str| DesignFile::load(&root().join(f)).unwrap();
    let full = |mut d: DesignFile| {
        d.design.scale = 1.0;
        d
    };
    vec![
        (
            load("configs/literature.toml"),
            load("configs/modified.toml"),
        ),
        (
            full(load("configs/literature.toml")),
            full(load("configs/modified.toml")),
        ),
        (
            load("studies/literature-tiny.toml"),
            load("studies/modified-tiny.toml"),
        ),
    ]
}

/// `d` drawn as a family design with every field explicit (`family_point`).
fn explicit_family(d: &DesignFile) -> DesignFile {
    let mut f = d.clone();
    f.profile = d.family_point().section();
    f
}

#[test]
fn family_reproduces_both_published_designs() {
    for (lit, md) in pairs() {
        let scale = lit.design.scale;
        for d in [&lit, &md] {
            let own = d.surface_spec().generate().unwrap();
            for f in [d.as_family(), explicit_family(d)] {
                f.validate(Path::new("family")).unwrap();
                let fam = f.surface_spec().generate().unwrap();
                assert_eq!(fam.profile.kind, ProfileKind::Family);
                let dev = deviation(&own.profile, &fam.profile);
                assert!(dev < 1e-9, "{} at scale {scale}: {dev:e} m", d.design.name);
                let rel = |a: f64, b: f64| (a - b).abs() / b;
                assert!(rel(fam.area_quadrature, own.area_quadrature) < 1e-9);
                // The same segments give the same mesh; segments that differ by rounding (1e-16 m) can
                // flip spade's choice between cocircular boundary samples, which moves the mesh area
                // within its discretization error (≤ 3.2e-5 here, tolerance 1e-4).
                let r = rel(fam.area_mesh, own.area_mesh);
                let tol = if own.profile.segments == fam.profile.segments {
                    0.0
                } else {
                    1e-4
                };
                assert!(
                    r <= tol,
                    "{} at scale {scale}: mesh area {r:e}",
                    d.design.name
                );
            }
        }
        // `as_family` draws both constructions bit for bit (same segments, so the same mesh).
        for d in [&lit, &md] {
            let (a, b) = (
                d.surface_spec().profile().unwrap(),
                d.as_family().surface_spec().profile().unwrap(),
            );
            assert_eq!(a.segments, b.segments, "{}", d.design.name);
        }
        // Distinct points: turning point O11 vs R, circular vs elliptical tip, different extents.
        let (p, q) = (lit.family_point(), md.family_point());
        assert_eq!((p.turning_point_x_mm, q.turning_point_x_mm), (225.6, 250.0));
        assert_eq!((p.tip_shape, q.tip_shape), (0.0, 1.0));
        assert_eq!(q.ellipse_x_mm, 200.0);
        // Literature tip extents from B1 = (225.6, R1) to C = O11 + 225.6 (cos δ, sin δ) mm (full scale).
        let r1 = 150f64.hypot(250.0) + 9.42;
        assert!(
            (p.ellipse_x_mm - 225.6 * 0.8).abs() < 1e-9,
            "{}",
            p.ellipse_x_mm
        );
        assert!((p.ellipse_z_mm - (r1 - 225.6 * 0.6)).abs() < 1e-9);
    }
}

/// Either a valid surface (`Ok(Some(area))`), or an error naming the broken constraint (`Ok(None)`).
fn check(d: &DesignFile) -> Result<Option<f64>, String> {
    if let Err(e) = d.validate(Path::new("member")) {
        let msg = e.to_string();
        return if msg.contains("profile.") || msg.contains("design.") {
            Ok(None)
        } else {
            Err(format!("unnamed file error: {msg}"))
        };
    }
    let s = d.surface_spec();
    match s.generate() {
        Ok(surf) => {
            let rel = (surf.area_mesh - surf.area_quadrature).abs() / surf.area_quadrature;
            if rel > s.area_tolerance {
                return Err(format!("area off by {rel}"));
            }
            Ok(Some(surf.area_mesh))
        }
        Err(e) => {
            let msg = e.to_string();
            let named = match &e {
                GeometryError::ThetaTooLarge(_) => msg.contains("90°"),
                GeometryError::Profile(_) => msg.contains("not constructible"),
                GeometryError::SliceShape { .. } => msg.contains("smaller than"),
                _ => false,
            };
            if named {
                Ok(None)
            } else {
                Err(format!("unexpected failure: {msg}"))
            }
        }
    }
}

/// G1 at B1 (the tip leaves along the main arc's tangent) and C0 at every joint.
fn assert_joints(p: &Profile, what: &str) {
    for w in p.segments.windows(2) {
        let (e, s) = (w[0].at(1.0), w[1].at(0.0));
        assert!(
            (e[0] - s[0]).hypot(e[1] - s[1]) < 1e-12,
            "{what}: gap at a joint"
        );
    }
    let dir = |s: &Segment, t0: f64, t1: f64| {
        let (a, b) = (s.at(t0), s.at(t1));
        let n = (b[0] - a[0]).hypot(b[1] - a[1]);
        [(b[0] - a[0]) / n, (b[1] - a[1]) / n]
    };
    let (d0, d1) = (
        dir(&p.segments[1], 1.0 - 1e-7, 1.0),
        dir(&p.segments[2], 0.0, 1e-7),
    );
    assert!(
        (d0[0] * d1[0] + d0[1] * d1[1] - 1.0).abs() < 1e-6,
        "{what}: tangent turns at B1"
    );
}

#[test]
fn every_member_on_the_path_meshes() {
    // Two paths per pair: the straight line between the family points (all fields explicit), and the
    // constructive one (turning point and shape moved, the tip kept through the image of O).
    for (lit, md) in pairs() {
        let (p0, p1) = (lit.family_point(), md.family_point());
        let mut areas = Vec::new();
        for i in 0..=10 {
            let t = i as f64 / 10.0;
            let p = p0.lerp(&p1, t);
            let mut d = lit.clone();
            d.profile = p.section();
            let mut c = d.clone();
            c.profile.ellipse_x_mm = None;
            c.profile.ellipse_z_mm = None;
            for (path, m) in [("straight", &d), ("through C", &c)] {
                let what = format!("{path} t = {t} scale {}", lit.design.scale);
                let area = check(m).unwrap_or_else(|e| panic!("{what}: {e}"));
                let area = area.unwrap_or_else(|| panic!("{what}: refused"));
                assert_joints(&m.surface_spec().profile().unwrap(), &what);
                if path == "straight" {
                    areas.push(area);
                }
            }
        }
        // Continuous: no step along the path changes the area by more than 2 %; the ends are the papers'.
        for w in areas.windows(2) {
            assert!((w[1] / w[0] - 1.0).abs() < 0.02, "{areas:?}");
        }
    }
}

#[test]
fn study_bound_corners_mesh_or_are_refused_by_name() {
    // Corners of the profile variables of studies/from-literature.toml, at tip starts 90° and 60°, with the
    // wedge at its corners too, at 1/8 scale.
    let lit = DesignFile::load(&root().join("studies/literature-tiny.toml")).unwrap();
    // Meshed corners with B1 at the apex and at 60°.
    let mut valid = [0; 2];
    for mask in 0u32..(1 << 7) {
        let pick = |k: u32, lo: f64, hi: f64| if mask & (1 << k) != 0 { hi } else { lo };
        let mut d = lit.as_family();
        d.design.gamma0_deg = pick(0, 22.0, 40.0);
        d.design.theta0_deg = pick(1, 38.0, 52.0);
        let p = &mut d.profile;
        p.turning_point_x_mm = Some(pick(2, 215.0, 260.0));
        p.tip_shape = Some(pick(3, 0.0, 1.0));
        p.ellipse_x_mm = Some(pick(4, 160.0, 220.0));
        p.ellipse_z_mm = Some(pick(5, 130.0, 185.0));
        p.tip_start_deg = Some(pick(6, 90.0, 60.0));
        match check(&d) {
            Ok(Some(_)) => valid[(mask >> 6) as usize] += 1,
            Ok(None) => {}
            Err(e) => panic!("{:?}: {e}", d.profile),
        }
    }
    // Every corner with B1 at the apex meshes; at 60° the quarter with both extents at their maxima is
    // refused by name (C below the cutting edge: "the profile dips below the cutting edge").
    assert_eq!(valid, [64, 48], "meshed corners");
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig { cases: 32, .. Default::default() })]
    /// Random family members inside the shipped study's bounds, with the turning point also off the
    /// cutting-edge line and the tip start below the apex, at 1/4 scale: valid or refused by name.
    #[test]
    fn random_members_mesh_or_are_refused_by_name(t in proptest::array::uniform6(0.0f64..1.0)) {
        let lit = DesignFile::load(&root().join("configs/literature.toml")).unwrap();
        let mut d = lit.as_family();
        let l = |k: usize, lo: f64, hi: f64| lo + t[k] * (hi - lo);
        let p = &mut d.profile;
        p.turning_point_x_mm = Some(l(0, 215.0, 260.0));
        p.turning_point_z_mm = Some(l(1, -20.0, 20.0));
        p.tip_start_deg = Some(l(2, 60.0, 90.0));
        p.tip_shape = Some(t[3]);
        p.ellipse_x_mm = Some(l(4, 160.0, 220.0));
        p.ellipse_z_mm = Some(l(5, 130.0, 185.0));
        proptest::prop_assert!(check(&d).is_ok(), "{:?}: {:?}", d.profile, check(&d));
    }
}

#[test]
fn design_files_take_the_family_fields_with_range_errors() {
    let base = std::fs::read_to_string(root().join("configs/modified.toml")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let load = |profile: &str| {
        let text = base.replace("kind = \"modified\"", profile);
        let path = dir.path().join("d.toml");
        std::fs::write(&path, text).unwrap();
        DesignFile::load(&path)
    };
    // `kind = "family"` alone is the modified design.
    let d = load("kind = \"family\"").unwrap();
    let md = DesignFile::load(&root().join("configs/modified.toml")).unwrap();
    let (a, b) = (
        d.surface_spec().profile().unwrap(),
        md.surface_spec().profile().unwrap(),
    );
    assert!(deviation(&a, &b) < 1e-12);
    let d = load(
        "kind = \"family\"\nturning_point_x_mm = 230.0\ntip_shape = 0.4\nellipse_x_mm = 190.0",
    )
    .unwrap();
    assert_eq!(d.profile.tip_shape, Some(0.4));
    let e = load("kind = \"family\"\ntip_shape = 1.5")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("profile.tip_shape") && e.contains("0 … 1"),
        "{e}"
    );
    let e = load("kind = \"modified\"\ntip_shape = 0.5")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("profile.tip_shape") && e.contains("\"family\" only"),
        "{e}"
    );
    let e = load("kind = \"family\"\nturning_point_x_mm = 700.0")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("profile.turning_point_x_mm") && e.contains("0 … 600"),
        "{e}"
    );
    // Out of the family's constructible set: refused with the constraint named.
    let d = load("kind = \"family\"\nellipse_z_mm = 320.0").unwrap();
    let e = d.surface_spec().generate().unwrap_err().to_string();
    assert!(e.contains("exceeds R1"), "{e}");
}

#[test]
fn family_study_maps_both_anchors_to_distinct_points_that_rebuild_them() {
    let path = root().join("studies/from-literature.toml");
    let plan = StudyPlan::load(&path).unwrap();
    assert!(plan.is_family());
    assert_eq!(
        plan.names(),
        [
            "gamma0_deg",
            "theta0_deg",
            "dtheta_deg",
            "ellipse_x_mm",
            "ellipse_z_mm",
            "turning_point_x_mm",
            "tip_shape"
        ]
    );
    let (xl, xm) = (
        plan.vector_of(&plan.literature),
        plan.vector_of(&plan.modified),
    );
    assert_eq!(&xl[..3], &xm[..3], "Table 1 wedge and directrix");
    assert_ne!(xl[3..], xm[3..], "the profile variables differ");
    assert_eq!((xl[5], xm[5]), (225.6, 250.0));
    assert_eq!((xl[6], xm[6]), (0.0, 1.0));
    for (anchor, x) in [(&plan.literature, &xl), (&plan.modified, &xm)] {
        plan.precheck(x).unwrap();
        let own = anchor.surface_spec().profile().unwrap();
        let rebuilt = plan.design_at(x, "x");
        assert_eq!(rebuilt.profile.kind, ProfileKind::Family);
        let dev = deviation(&own, &rebuilt.surface_spec().profile().unwrap());
        assert!(dev < 1e-9, "{}: {dev:e} m", anchor.design.name);
        assert_eq!(plan.vector_of(&rebuilt), *x, "vector_of ∘ design_at");
    }
    // Every variable's bounds contain both anchors.
    for (v, (l, m)) in plan.space.variables().iter().zip(xl.iter().zip(&xm)) {
        for x in [l, m] {
            assert!(v.lower <= *x && *x <= v.upper, "{} = {x}", v.name);
        }
    }
    // Distances: zero to itself; literature − modified per variable, as a fraction of the range.
    assert!(distance_to_modified(&plan, &xm)
        .iter()
        .all(|d| d.difference == 0.0));
    assert!(scaled_norm(&distance_to_literature(&plan, &xl)) == 0.0);
    let d = distance_to_modified(&plan, &xl);
    assert_eq!(d[5].name, "turning_point_x_mm");
    assert!((d[5].difference + 24.4).abs() < 1e-12 && (d[5].fraction + 24.4 / 45.0).abs() < 1e-12);
    assert_eq!((d[6].difference, d[6].fraction), (-1.0, -1.0));
    assert!((d[3].difference + 19.52).abs() < 1e-9, "{:?}", d[3]);
    assert!(scaled_norm(&d) > 1.0);
}

#[test]
fn profile_variables_need_a_base_that_has_them() {
    let path = root().join("studies/from-literature.toml");
    let mut s = StudyFile::load(&path).unwrap();
    s.study.base = "literature".into();
    let e = s.validate(&path).unwrap_err().to_string();
    assert!(
        e.contains("variables.ellipse_x_mm") && e.contains("\"family\""),
        "{e}"
    );
    s.study.base = "modified".into();
    let e = s.validate(&path).unwrap_err().to_string();
    assert!(e.contains("variables.tip_shape"), "{e}");
    s.study.base = "other".into();
    let e = s.validate(&path).unwrap_err().to_string();
    assert!(e.contains("study.base") && e.contains("\"family\""), "{e}");
    // With base = "modified" the anchors stay one point, as before.
    let plan = StudyPlan::load(&root().join("studies/search.toml")).unwrap();
    assert_eq!(
        plan.vector_of(&plan.literature),
        plan.vector_of(&plan.modified)
    );
}

#[test]
fn profile_path_plot_is_written() {
    let lit = DesignFile::load(&root().join("configs/literature.toml")).unwrap();
    let md = DesignFile::load(&root().join("configs/modified.toml")).unwrap();
    let (p0, p1) = (lit.family_point(), md.family_point());
    let members: Vec<(String, Profile)> = (0..5)
        .map(|i| {
            let mut d = lit.clone();
            d.profile = p0.lerp(&p1, i as f64 / 4.0).section();
            (
                format!("t = {}", i as f64 / 4.0),
                d.surface_spec().profile().unwrap(),
            )
        })
        .collect();
    let dir = tempfile::tempdir().unwrap();
    let stem = dir.path().join("path");
    mbopt::plot::profile::write_profile_path_plot(&stem, &members, "path").unwrap();
    let svg = std::fs::read_to_string(stem.with_extension("svg")).unwrap();
    assert!(
        svg.contains("t = 0.5") && svg.contains("<polyline"),
        "svg content"
    );
    assert!(std::fs::metadata(stem.with_extension("png")).unwrap().len() > 1000);
}
