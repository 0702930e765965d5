//! A small ploughing run for development: `cargo run --example plough_small -- [scale] [R_mm] [L] [W] [D] [v] [margin]`.
use mbopt::config::soil::SoilFile;
use mbopt::geometry::paper;
use mbopt::metrics::wear::ArchardParams;
use mbopt::scene::{bed, evaluate, plough};
use std::time::Instant;

fn main() {
    let a: Vec<f64> = std::env::args()
        .skip(1)
        .map(|s| s.parse().unwrap())
        .collect();
    let g = |i: usize, d: f64| a.get(i).copied().unwrap_or(d);
    let (scale, r, l, w, d, v, margin) = (
        g(0, 0.15),
        g(1, 5.0),
        g(2, 0.5),
        g(3, 0.3),
        g(4, 0.05),
        g(5, 1.0),
        g(6, 0.0),
    );
    let spec = bed::BedSpec {
        length_m: l,
        width_m: w,
        depth_m: d,
        radius_m: r * 1e-3,
        radius_spread: 0.1,
        seed: 1,
        dt_factor: 0.2,
        soil: SoilFile::paper(),
        algorithm: bed::BED_ALGORITHM,
        tile_length_m: None,
    };
    let t = Instant::now();
    let bed = bed::prepare(&spec, &mut |_| {}).unwrap();
    println!(
        "bed: {} particles, packing {:.3}, {} steps, {:.1} s",
        bed.positions.len(),
        bed.packing_fraction,
        bed.steps,
        t.elapsed().as_secs_f64()
    );
    let surf = paper::modified(scale, 0.004 * scale / 0.25)
        .generate()
        .unwrap();
    let ps = plough::PloughSpec {
        tool: surf.mesh.clone(),
        working_depth_m: 0.150 * scale,
        cut_width_m: 0.250 * scale,
        speed_m_s: v,
        layout: plough::Layout {
            setback_m: 0.16 * scale / 0.25,
            active_margin_m: margin,
            ..Default::default()
        },
    };
    let t = Instant::now();
    let run = plough::run(&bed, &ps, &mut |_| {}).unwrap();
    let el = t.elapsed().as_secs_f64();
    println!(
        "plough: {} steps, {:.1} s, {:.3e} active particle-steps/s, max particle speed {:.2} m/s",
        run.steps,
        el,
        run.cost.moving_particle_steps as f64 / el,
        run.max_particle_speed_m_s
    );
    let m = evaluate::evaluate(&bed, &ps, &run, &ArchardParams::default()).unwrap();
    for b in &m.bottoms {
        println!(
            "{:>6}: Fx {:8.3} Fy {:8.3} ± {:.3} Fz {:8.3} N  wear {:.4} mm  furrow {:?}",
            b.name,
            b.force.lateral.mean,
            b.force.draft.mean,
            b.force.draft.std_error,
            b.force.vertical.mean,
            b.wear_total_depth_mm,
            b.furrow_width_m
        );
    }
    println!(
        "inversion left {:.3} (HT {:.2} HB {:.2} VT {:.2} VB {:.2}) centre {:.3}",
        m.inversion.left.index,
        m.inversion.left.h_t,
        m.inversion.left.h_b,
        m.inversion.left.v_t,
        m.inversion.left.v_b,
        m.inversion.centre.index
    );
}
