//! Peak memory of bed preparation per lattice particle (`config::fidelity::BED_BYTES_PER_PARTICLE`):
//! `cargo run --example bed_memory -- R_mm L W D` prepares a bed and prints its lattice count, the resident
//! memory before (VmRSS) and the peak after (VmHWM, /proc/self/status, Linux). The constant is the slope
//! between two beds: Δ peak / Δ lattice count.
use mbopt::config::soil::SoilFile;
use mbopt::scene::bed;

#[path = "common/proc_status.rs"]
mod proc_status;
use proc_status::status_kib;

fn main() {
    let a: Vec<f64> = std::env::args()
        .skip(1)
        .map(|s| s.parse().expect("numbers: R_mm L W D"))
        .collect();
    let g = |i: usize, d: f64| a.get(i).copied().unwrap_or(d);
    let spec = bed::BedSpec {
        length_m: g(1, 0.6),
        width_m: g(2, 0.25),
        depth_m: g(3, 0.04),
        radius_m: g(0, 5.0) * 1e-3,
        radius_spread: 0.0,
        seed: 1,
        dt_factor: 0.2,
        soil: SoilFile::paper(),
        algorithm: bed::BED_ALGORITHM,
        tile_length_m: None,
    };
    let before = status_kib("VmRSS:");
    let t = std::time::Instant::now();
    let b = bed::prepare(&spec, &mut |_| {}).expect("bed");
    let peak = status_kib("VmHWM:");
    let lattice = bed::lattice_particles(&spec);
    println!(
        "lattice {lattice} particles, bed {} particles, {:.1} s; VmRSS before {before} kB, VmHWM {peak} kB: \
         {:.0} B per lattice particle above the start",
        b.positions.len(),
        t.elapsed().as_secs_f64(),
        (peak - before) as f64 * 1024.0 / lattice as f64
    );
}
