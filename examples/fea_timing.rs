//! Cost of one shell FE stress analysis on a mouldboard-sized mesh.
//!
//! `cargo run --release --example fea_timing [n_triangles ...]` (default 2000 5000 8000): a curved,
//! twisted 62.5 × 37.5 mm sheet (1/4-scale bottom), frog mount, random normal + friction load;
//! prints the median of 5 runs of each phase.

use mbopt::fea::{analyse, FeaOptions, TriangleLoads};
use mbopt::mesh::TriMesh;

fn sheet(n_tri: usize) -> TriMesh {
    // nx × nz cells, 2 triangles each, aspect ≈ width/height
    let nz = ((n_tri as f64 / 2.0 * 0.6).sqrt()).round().max(1.0) as usize;
    let nx = (n_tri / (2 * nz)).max(1);
    let mut m = TriMesh::rectangle(0.0, 0.0625, 0.0, 0.0375, 0.0, nx, nz);
    for v in &mut m.vertices {
        let (x, z) = (v[0], v[1]);
        *v = [
            x,
            0.3 * (z - 0.0625).powi(2) / 0.0625 - x * (0.8 + 4.0 * z),
            z,
        ];
    }
    m
}

fn main() {
    let sizes: Vec<usize> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let sizes = if sizes.is_empty() {
        vec![2000, 5000, 8000]
    } else {
        sizes
    };
    println!("threads {}", rayon::current_num_threads());
    println!(
        "triangles  free_dofs  assembly_ms  factor_ms  solve_ms  stress_ms  total_ms  peak_MPa"
    );
    for n in sizes {
        let mesh = sheet(n);
        let loads = TriangleLoads::at_centroids(
            (0..mesh.triangles.len())
                .map(|t| {
                    let nn = mesh.triangle_normal(t);
                    let p = (1.0 + (t as f64 * 0.37).sin()) * 1e3 * mesh.triangle_area(t);
                    [-p * nn[0], -p * nn[1] + 0.5 * p, -p * nn[2]]
                })
                .collect(),
        );
        let mut runs: Vec<[f64; 4]> = Vec::new();
        let mut last = None;
        for _ in 0..5 {
            let r = analyse(&mesh, &loads, &FeaOptions::default()).expect("analysis");
            let t = r.timing;
            runs.push([t.assembly_s, t.factorisation_s, t.solve_s, t.stress_s]);
            last = Some(r);
        }
        let r = last.unwrap();
        let med = |k: usize| {
            let mut v: Vec<f64> = runs.iter().map(|x| x[k]).collect();
            v.sort_by(|a, b| a.partial_cmp(b).unwrap());
            v[v.len() / 2] * 1e3
        };
        let total: f64 = (0..4).map(med).sum();
        println!(
            "{:9}  {:9}  {:11.2}  {:9.2}  {:8.2}  {:9.2}  {:8.2}  {:8.3}  {:15.3}",
            mesh.triangles.len(),
            r.n_free_dofs,
            med(0),
            med(1),
            med(2),
            med(3),
            total,
            r.peak.von_mises_pa / 1e6,
            r.design_peak.map_or(f64::NAN, |p| p.von_mises_pa / 1e6)
        );
    }
}
