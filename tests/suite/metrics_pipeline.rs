//! End-to-end use of the metrics on a synthetic three-bottom ploughing: a lattice bed, each bottom's slice
//! inverted rigidly (rotated 180° about its centre line) and laid one cut width to the right, in the paper's
//! order (right bottom first, onto the unploughed surface; centre and left into the furrow opened ahead).
//! Checks that furrow width, tracer assignment and the inversion index compose as the scene will use them,
//! and that the paper's histograms and profile can be drawn from the results.

use mbopt::metrics::furrow::{mean_furrow_width, surface_profile, FurrowRule, ProfileGrid};
use mbopt::metrics::inversion::{
    assign_tracers, plough_inversion, InversionRegions, Layer, TargetSlice,
};
use mbopt::plot::charts::{
    histogram_chart, line_chart, HistogramChart, HistogramData, LineChart, Series,
};

/// Lattice spacing: b/16, so the cut strips and profile bins align with the particle columns.
const B: f64 = 0.0625;
const S: f64 = B / 16.0;
const A: f64 = 0.0375;
/// Settled bed: 128 × 25 columns/levels of particles (radius S/2), tops at 25 S.
const TOP: f64 = 25.0 * S;
const LEN: f64 = 0.3;

fn settled_bed() -> (Vec<[f64; 3]>, Vec<f64>) {
    let rows = (LEN / S) as usize;
    let mut pos = Vec::new();
    for iy in 0..rows {
        for ix in 0..128 {
            for iz in 0..25 {
                pos.push([
                    (ix as f64 + 0.5) * S,
                    (iy as f64 + 0.5) * S,
                    (iz as f64 + 0.5) * S,
                ]);
            }
        }
    }
    // Sphere masses at ρ = 2600 kg/m³ (paper's soil), identical here.
    let m = 2600.0 * 4.0 / 3.0 * std::f64::consts::PI * (S / 2.0).powi(3);
    let n = pos.len();
    (pos, vec![m; n])
}

/// Invert the strip [x0, x0 + B) above the furrow bottom rigidly and lay it B to the right, raised by `lift`.
fn plough_strip(pos: &mut [[f64; 3]], x0: f64, lift: f64) {
    let (xc, zc) = (x0 + 0.5 * B, TOP - 0.5 * A);
    for p in pos.iter_mut() {
        if p[0] >= x0 && p[0] < x0 + B && p[2] >= TOP - A {
            p[0] = 2.0 * xc - p[0] + B;
            p[2] = 2.0 * zc - p[2] + lift;
        }
    }
}

#[test]
fn synthetic_three_bottom_ploughing() {
    let (settled, masses) = settled_bed();
    let radii = vec![S / 2.0; settled.len()];
    let (left_x, centre_x, right_x) = (48.0 * S, 64.0 * S, 80.0 * S);
    let mut fin = settled.clone();
    plough_strip(&mut fin, right_x, A); // onto the unploughed surface
    plough_strip(&mut fin, centre_x, 0.0); // into the right furrow
    plough_strip(&mut fin, left_x, 0.0); // into the centre furrow

    let grid = ProfileGrid {
        x_min_m: 0.0,
        x_max_m: 128.0 * S,
        y_min_m: 0.05,
        y_max_m: 0.25,
        bin_width_m: S,
    };
    let rule = FurrowRule::default();
    let w_left =
        mean_furrow_width(&fin, &radii, &grid, &rule, TOP, A, (left_x, left_x + B)).unwrap();
    let w_centre =
        mean_furrow_width(&fin, &radii, &grid, &rule, TOP, A, (centre_x, centre_x + B)).unwrap();
    // Left furrow stays open: exactly the 16 cut columns (bins align with columns). The centre furrow holds
    // the left bottom's slice: closed, no width; the scene then falls back to the cut width b.
    assert!((w_left.mean_m.unwrap() - B).abs() < 1e-12);
    assert!(w_left.std_m < 1e-12);
    let c_left = w_left.mean_centre_m.unwrap();
    assert!((c_left - (left_x + 0.5 * B)).abs() < 1e-12);
    assert_eq!(w_centre.mean_m, None);

    let regions = InversionRegions::default();
    let slice = |cx: f64, w: f64| TargetSlice::centred(cx, w, TOP, A, 0.05, 0.25);
    let left = assign_tracers(
        &settled,
        &masses,
        &slice(c_left, w_left.mean_m.unwrap()),
        &regions,
    )
    .unwrap();
    let centre =
        assign_tracers(&settled, &masses, &slice(centre_x + 0.5 * B, B), &regions).unwrap();
    let r = plough_inversion(&left, &centre, &fin).unwrap();
    // A rigid flip laid into the next furrow: top band ends below its band, bottom band above, all of it
    // right of the slice: H_T = 0, H_B = V_T = V_B = 1, I = 3 for both furrows (exact: no particle sits on a
    // boundary, the lattice is offset by half a spacing from every one of them).
    for f in [&r.left, &r.centre] {
        assert_eq!((f.h_t, f.h_b, f.v_t, f.v_b), (0.0, 1.0, 1.0, 1.0));
        assert!((f.index - 3.0).abs() < 1e-15);
    }

    // Paper-style plots from the results: top-layer lateral distribution before/after, furrow profile.
    let dir = tempfile::tempdir().unwrap();
    let top: Vec<usize> = left
        .particles
        .iter()
        .filter(|p| p.layer == Layer::Top)
        .map(|p| p.index)
        .collect();
    let hist = HistogramChart {
        title: "Left furrow, top layer".into(),
        x_label: "x [m]".into(),
        y_label: "mass fraction [-]".into(),
        bins: 24,
        range: Some((0.15, 0.35)),
        normalise: true,
        data: vec![
            HistogramData {
                name: "before".into(),
                values: top.iter().map(|&i| settled[i][0]).collect(),
                weights: Some(top.iter().map(|&i| masses[i]).collect()),
            },
            HistogramData {
                name: "after".into(),
                values: top.iter().map(|&i| fin[i][0]).collect(),
                weights: Some(top.iter().map(|&i| masses[i]).collect()),
            },
        ],
    };
    let h = histogram_chart(&hist, &dir.path().join("top_layer_x")).unwrap();
    let before = surface_profile(&settled, &radii, &grid).unwrap();
    let after = surface_profile(&fin, &radii, &grid).unwrap();
    let line = |name: &str, p: &mbopt::metrics::furrow::SurfaceProfile| Series {
        name: name.into(),
        points: p
            .x_m
            .iter()
            .zip(&p.height_m)
            .filter_map(|(&x, h)| h.map(|h| (x, h)))
            .collect(),
    };
    let prof = LineChart {
        title: "Furrow and ridge profile".into(),
        x_label: "x [m]".into(),
        y_label: "surface height z [m]".into(),
        series: vec![line("before", &before), line("after", &after)],
    };
    let l = line_chart(&prof, &dir.path().join("profile")).unwrap();
    for f in [&h.svg, &h.png, &l.svg, &l.png] {
        assert!(
            std::fs::metadata(f).unwrap().len() > 1000,
            "{}",
            f.display()
        );
    }
    if let Ok(keep) = std::env::var("MBOPT_KEEP_CHARTS") {
        for f in [&h.svg, &h.png, &l.svg, &l.png] {
            std::fs::copy(f, std::path::Path::new(&keep).join(f.file_name().unwrap())).unwrap();
        }
    }
}
