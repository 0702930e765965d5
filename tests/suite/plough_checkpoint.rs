//! Checkpoint and resume of the scene's long loops (docs/design.md §4.4). A ploughing run stopped after k
//! force samples and resumed from its checkpoint ends with the same bits as one never stopped: final
//! positions, force series, per-triangle wear and loads, cost counts and every metric, for k before the
//! first freeze and after freezing has begun, with the soil window on, and on another thread count. A
//! damaged or foreign checkpoint is refused, naming the file, and the run starts over. A bed stopped in
//! either settling phase resumes to the same bed.

use crate::common;
use crate::small_scene;

use mbopt::metrics::wear::ArchardParams;
use mbopt::scene::bed::{prepare, prepare_checkpointed, Bed, BedSpec, Prepared};
use mbopt::scene::checkpoint::Checkpointing;
use mbopt::scene::evaluate::bottom_loads;
use mbopt::scene::plough::{run_checkpointed, PloughRun, PloughSpec};
use mbopt::scene::SceneError;
use small_scene::{bed_spec, on_threads, windowed_reference};
use std::path::Path;
use std::time::Instant;

/// Plough with checkpoints at `path` under `key`, stopping after `stop_after` samples if given; the
/// notices it printed.
fn plough(
    bed: &Bed,
    spec: &PloughSpec,
    path: &Path,
    key: &str,
    stop_after: Option<u64>,
) -> (Result<PloughRun, SceneError>, Vec<String>) {
    let mut notes = Vec::new();
    let mut note = |m: &str| notes.push(m.to_string());
    let mut c = Checkpointing {
        path: path.to_path_buf(),
        key: key.into(),
        every_s: 0.0,
        stop_after,
        notify: &mut note,
    };
    let r = run_checkpointed(bed, spec, &mut |_| {}, None, Some(&mut c));
    (r, notes)
}

/// Every bit a result is made of, but the wall time.
fn assert_same(a: &PloughRun, b: &PloughRun, spec: &PloughSpec, what: &str) {
    assert_eq!(a.final_positions, b.final_positions, "{what}: positions");
    assert_eq!(a.steps, b.steps, "{what}: steps");
    assert_eq!(
        a.max_particle_speed_m_s.to_bits(),
        b.max_particle_speed_m_s.to_bits(),
        "{what}"
    );
    let (mut ca, mut cb) = (a.cost, b.cost);
    (ca.wall_s, cb.wall_s) = (0.0, 0.0);
    assert_eq!(ca, cb, "{what}: cost");
    for (x, y) in a.bottoms.iter().zip(&b.bottoms) {
        assert_eq!(x.travel_m, y.travel_m, "{what}: {} travel", x.name);
        assert_eq!(x.force_n, y.force_n, "{what}: {} forces", x.name);
        assert_eq!(x.tri_archard, y.tri_archard, "{what}: {} wear", x.name);
        assert_eq!(
            x.tri_force_window, y.tri_force_window,
            "{what}: {} loads",
            x.name
        );
    }
    let m = |r| serde_json::to_string(&bottom_loads(spec, r, &ArchardParams::default()).unwrap());
    assert_eq!(m(a).unwrap(), m(b).unwrap(), "{what}: metrics");
}

/// Size and write time of the checkpoint at `path` (`--nocapture` prints them: the numbers of
/// docs/design.md §4.4).
fn measure(path: &Path, bed_particles: usize) {
    let body = mbopt::scene::checkpoint::read(path, mbopt::scene::checkpoint::Kind::Plough, "run")
        .unwrap()
        .unwrap();
    let copy = path.with_extension("copy");
    let t = Instant::now();
    mbopt::scene::checkpoint::write(
        &copy,
        mbopt::scene::checkpoint::Kind::Plough,
        "run",
        &[&body],
    )
    .unwrap();
    let dt = t.elapsed().as_secs_f64();
    let bytes = std::fs::metadata(path).unwrap().len();
    let scene = u64::from_le_bytes(body[..8].try_into().unwrap());
    eprintln!(
        "checkpoint {bytes} bytes for a bed of {bed_particles} particles: scene part {scene} bytes ({:.1} per \
         bed particle), engine part {} bytes; written in {dt:.4} s ({:.0} MB/s)",
        scene as f64 / bed_particles as f64,
        body.len() as u64 - 8 - scene,
        bytes as f64 / dt / 1e6
    );
}

#[test]
fn a_stopped_run_resumed_from_its_checkpoint_ends_bit_identical() {
    let (bed, spec, reference) = windowed_reference();
    let samples = reference.bottoms[0].travel_m.len() as u64;
    assert!(reference.cost.frozen_particles > 0, "{:?}", reference.cost);
    let dir = tempfile::tempdir().unwrap();
    // Early (nothing frozen yet, one activation batch) and late (after freezing has begun); the late one
    // stops on one thread and resumes on two.
    for (k, threads, frozen_yet) in [(3, (2, 2), false), (samples * 4 / 5, (1, 2), true)] {
        let path = dir.path().join(format!("run-{k}.ckpt"));
        let (stopped, _) = on_threads(threads.0, || plough(bed, spec, &path, "run", Some(k)));
        match stopped {
            Err(SceneError::Stopped(m)) => assert!(m.contains(&format!("after {k} force samples"))),
            other => panic!("not stopped at {k}: {:?}", other.map(|r| r.steps)),
        }
        measure(&path, bed.positions.len());
        let (resumed, notes) = on_threads(threads.1, || plough(bed, spec, &path, "run", None));
        let resumed = resumed.unwrap();
        eprintln!("{notes:?}");
        assert_eq!(notes.len(), 1, "{notes:?}");
        assert!(
            notes[0].starts_with("resuming from checkpoint"),
            "{notes:?}"
        );
        assert_eq!(
            notes[0].contains(", 0 frozen"),
            !frozen_yet,
            "k = {k}: {notes:?}"
        );
        assert_same(reference, &resumed, spec, &format!("stopped at {k}"));
    }
}

#[test]
fn a_damaged_or_foreign_checkpoint_is_refused_by_name_and_the_run_starts_over() {
    let (bed, spec, reference) = windowed_reference();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.ckpt");
    let (stopped, _) = plough(bed, spec, &path, "request A", Some(40));
    assert!(matches!(stopped, Err(SceneError::Stopped(_))));
    // Another run's checkpoint: refused, the run starts over and ends as an uninterrupted one.
    let (fresh, notes) = plough(bed, spec, &path, "request B", None);
    assert_eq!(notes.len(), 1, "{notes:?}");
    let n = &notes[0];
    assert!(
        n.contains(&path.display().to_string())
            && n.contains("another run")
            && n.contains("starting over"),
        "{n}"
    );
    assert_same(reference, &fresh.unwrap(), spec, "foreign checkpoint");
    // A damaged one (a flipped bit in the body, then a truncated file).
    let (_, _) = plough(bed, spec, &path, "request A", Some(40));
    let mut bytes = std::fs::read(&path).unwrap();
    let at = bytes.len() / 2;
    bytes[at] ^= 0x10;
    std::fs::write(&path, &bytes).unwrap();
    let (_, notes) = plough(bed, spec, &path, "request A", Some(1));
    assert!(
        notes[0].contains(&path.display().to_string()) && notes[0].contains("damaged"),
        "{notes:?}"
    );
    std::fs::write(&path, &bytes[..at]).unwrap();
    let (_, notes) = plough(bed, spec, &path, "request A", Some(1));
    assert!(notes[0].contains("truncated"), "{notes:?}");
    // Another scene under the same key (another speed): refused by the scene's fingerprint.
    let (_, _) = plough(bed, spec, &path, "request A", Some(2));
    let mut other = spec.clone();
    other.speed_m_s = 0.8;
    let (_, notes) = plough(bed, &other, &path, "request A", Some(1));
    assert!(notes[0].contains("another scene"), "{notes:?}");
}

#[test]
fn a_bed_stopped_in_either_settling_phase_resumes_to_the_same_bed() {
    let spec = bed_spec(0.12, 0.12, 0.06);
    let reference = prepare(&spec, &mut |_| {}).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let mut phases = Vec::new();
    // The last boundary but two lies in the second phase (which settles for at least 0.1 s).
    let late = reference.steps / 200 - 4;
    for k in [2u64, late] {
        let path = dir.path().join(format!("bed-{k}.ckpt"));
        let (stopped, _) = settle(&spec, &path, Some(k));
        assert!(matches!(stopped, Err(SceneError::Stopped(_))), "k = {k}");
        let t = Instant::now();
        let (resumed, notes) = settle(&spec, &path, None);
        let this_piece_s = t.elapsed().as_secs_f64();
        let resumed = resumed.unwrap();
        assert_eq!(resumed.bed, reference, "stopped after {k} checks");
        phases.push(notes[0].contains("phase 2"));
        // The preparation's wall time counts the piece before the stop too, as its checkpoint recorded.
        assert!(notes[0].contains("s of wall time so far"), "{notes:?}");
        if k == late {
            assert!(
                resumed.wall_s > this_piece_s,
                "{} s reported, {this_piece_s} s in the resumed piece alone",
                resumed.wall_s
            );
        }
    }
    assert_eq!(phases, [false, true], "one stop in each phase");
}

/// Prepare the bed of `spec` with checkpoints at `path`, stopping after `stop_after` checks if given.
fn settle(
    spec: &BedSpec,
    path: &Path,
    stop_after: Option<u64>,
) -> (Result<Prepared, SceneError>, Vec<String>) {
    let mut notes = Vec::new();
    let mut note = |m: &str| notes.push(m.to_string());
    let mut c = Checkpointing {
        path: path.to_path_buf(),
        key: "bed".into(),
        every_s: 0.0,
        stop_after,
        notify: &mut note,
    };
    let r = prepare_checkpointed(spec, &mut |_| {}, Some(&mut c));
    (r, notes)
}

/// The evaluation cache deletes a speed's checkpoint once it has stored that speed's result.
#[test]
fn the_cache_deletes_the_checkpoint_once_the_result_is_stored() {
    use mbopt::pipeline::{EngineVersion, EvalRequest};
    use mbopt::store::{Cache, Evaluations, Origin};
    let dir = tempfile::tempdir().unwrap();
    let req = EvalRequest::load(&common::root().join("docs/eval-request.example.json")).unwrap();
    let backend = common::SyntheticBackend {
        delay: std::time::Duration::ZERO,
    };
    let origin = Origin {
        engine: EngineVersion::current(),
        backend: "synthetic".into(),
    };
    let cache = Cache::open(dir.path()).unwrap();
    let paths: Vec<_> = (req.speeds_m_s.iter())
        .map(|&v| cache.checkpoint_path(&req.at_speed(v), &origin).unwrap().0)
        .collect();
    for p in &paths {
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(p, b"a run in progress").unwrap();
        assert_eq!(p.extension().unwrap(), "ckpt");
    }
    let evals = Evaluations::open(dir.path(), &backend).unwrap();
    assert!(evals.evaluate(&req, &mut |_, _| {}).unwrap().result.is_ok());
    for p in &paths {
        assert!(!p.exists(), "{} left behind", p.display());
        assert!(p.with_extension("json").exists());
    }
}
