//! The data edge of training end to end: simulate short course-keeping voyages, write them as
//! MCAP, read them back, estimate the frame, build `X`/`Y` and standardise; plus the errors a
//! user meets with bad voyage sets (they name the file or the voyage).

use std::path::{Path, PathBuf};

use shipcast::frame::{FrameMode, to_earth};
use shipcast::msg::{DepthJson, ShipState, ShipStateJson, WaveComponentJson, WaveFieldJson};
use shipcast::probes::ProbeLayout;
use shipcast::train::dataset::{
    DatasetError, DatasetSpec, Outputs, build, estimate_frame, load_voyages, voyages_hash,
};
use shipcast::vessel::scenario::Scenario;
use shipcast::voyage::{VoyageKind, VoyageMetadata, VoyageWriter};

const SEED: u64 = 7;

/// Three 20 s course-keeping voyages (41 steps at 0.5 s) in `dir`, named as the CLI names them.
fn simulate(dir: &Path) -> (Scenario, Vec<PathBuf>) {
    let mut scenario = Scenario::builtin("course-keeping").unwrap();
    scenario.config.duration = 20.0;
    let paths = (0..3)
        .map(|i| {
            let run = scenario.run(SEED, i).unwrap();
            let path = dir.join(format!("course-keeping-{i:04}.mcap"));
            shipcast::voyage::write_voyage(&path, &scenario, SEED, i, &run).unwrap();
            path
        })
        .collect();
    (scenario, paths)
}

#[test]
fn course_keeping_voyages_to_standardised_dataset() {
    let dir = tempfile::tempdir().unwrap();
    let (scenario, paths) = simulate(dir.path());
    let voyages = load_voyages(&[dir.path()]).unwrap();
    assert_eq!(voyages.len(), 3);
    let names: Vec<&str> = voyages.iter().map(|v| v.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "course-keeping-0000",
            "course-keeping-0001",
            "course-keeping-0002"
        ]
    );
    assert_eq!(voyages[0].scenario.as_deref(), Some("course-keeping"));
    assert_eq!(voyages[0].track.dt, 0.5);

    let estimated = estimate_frame(&voyages).unwrap();
    assert_eq!(estimated.len(), 41);
    // The mean frame is the mean of the three tracks at every step.
    for (i, p) in estimated.poses.iter().enumerate() {
        let mean_x = voyages.iter().map(|v| v.track.poses[i].x).sum::<f64>() / 3.0;
        assert!((p.x - mean_x).abs() < 1e-9);
    }

    let tp = scenario.config.sea.as_ref().unwrap().spectrum.tp();
    let layout = ProbeLayout::paper(9, tp, voyages[0].field.depth).unwrap();
    let mut spec = DatasetSpec {
        outputs: Outputs::CourseKeeping,
        probes: layout.clone(),
        conditions: Vec::new(),
        about: Default::default(),
        frame: FrameMode::Estimated,
    };
    let est = build(&voyages, &spec, &estimated).unwrap();
    spec.frame = FrameMode::Actual;
    let act = build(&voyages, &spec, &estimated).unwrap();
    spec.frame = FrameMode::Anchored;
    let anc = build(&voyages, &spec, &estimated).unwrap();

    for d in [&est, &act, &anc] {
        assert_eq!((d.runs, d.steps, d.features, d.outputs), (3, 41, 9, 6));
        assert_eq!(d.x.len(), 3 * 41 * 9);
        assert_eq!(d.y.len(), 3 * 41 * 6);
        assert!(!d.standardised);
    }
    // Labels do not depend on the frame; the offline anchored inputs are the actual frame's.
    assert_eq!(est.y, act.y);
    assert_eq!(anc.x, act.x);
    // The estimated frame is not any one voyage's track, so its inputs differ.
    let max_diff = est
        .x
        .iter()
        .zip(&act.x)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0f32, f32::max);
    println!("max |η_estimated − η_actual| = {max_diff} m");
    assert!(max_diff > 1e-3, "{max_diff}");

    // The first probe sample is the field's elevation at the aftmost probe, moved by the frame.
    for (d, pose) in [
        (&act, voyages[1].track.poses[5]),
        (&est, estimated.poses[5]),
    ] {
        let (x, y) = to_earth(pose, layout.offsets[0], 0.0);
        let want = voyages[1].field.elevation(x, y, voyages[1].times[5]);
        let got = d.x[(41 + 5) * 9];
        assert!((f64::from(got) - want).abs() < 1e-5, "{got} vs {want}");
    }
    let (x, y) = to_earth(voyages[0].track.poses[0], layout.offsets[0], 0.0);
    let want = voyages[0].field.elevation(x, y, 0.0);
    assert!((f64::from(act.x[0]) - want).abs() < 1e-5);

    // Labels: course-keeping [u, v, heave, roll, pitch, yaw] of the states.
    let s = &voyages[2].states[40];
    let row = &act.y[(2 * 41 + 40) * 6..(2 * 41 + 41) * 6];
    let want = [s.u, s.v, s.z, s.roll, s.pitch, s.yaw].map(|v| v as f32);
    assert_eq!(row, want);

    // Standardised with the statistics of a training subset.
    let train = act.subset(&[0, 1]).unwrap();
    let (sx, sy) = (train.scaler_x().unwrap(), train.scaler_y().unwrap());
    let z = train.standardised(&sx, &sy).unwrap();
    for c in 0..9 {
        let col: Vec<f64> = z.x.chunks_exact(9).map(|r| f64::from(r[c])).collect();
        let m = col.iter().sum::<f64>() / col.len() as f64;
        let sd = (col.iter().map(|v| (v - m).powi(2)).sum::<f64>() / col.len() as f64).sqrt();
        assert!(
            m.abs() < 1e-6 && (sd - 1.0).abs() < 1e-6,
            "probe {c}: {m} {sd}"
        );
    }

    // The hash follows the files' names and bytes, not their order or directory.
    let h = voyages_hash(&[dir.path()]).unwrap();
    assert_eq!(h.len(), 64);
    let reversed: Vec<&PathBuf> = paths.iter().rev().collect();
    assert_eq!(voyages_hash(&reversed).unwrap(), h);
    assert_ne!(voyages_hash(&paths[..2]).unwrap(), h);
}

#[test]
fn voyages_of_different_lengths_are_rejected_by_name() {
    let dir = tempfile::tempdir().unwrap();
    simulate(dir.path());
    let mut voyages = load_voyages(&[dir.path()]).unwrap();
    let v = &mut voyages[2];
    v.states.pop();
    v.times.pop();
    v.track.poses.pop();
    let e = estimate_frame(&voyages).unwrap_err();
    assert!(e.to_string().contains("course-keeping-0002"), "{e}");
    let spec = DatasetSpec {
        outputs: Outputs::CourseKeeping,
        probes: ProbeLayout::uniform(3, -50.0, 50.0).unwrap(),
        conditions: Vec::new(),
        about: Default::default(),
        frame: FrameMode::Actual,
    };
    let e = build(&voyages, &spec, &voyages[0].track.clone()).unwrap_err();
    assert!(matches!(e, DatasetError::StepsMismatch { .. }), "{e}");
    assert!(
        e.to_string()
            .contains("voyage course-keeping-0002 has 40 steps"),
        "{e}"
    );
}

fn field(seq: u64, t: f64, amplitude: f64) -> WaveFieldJson {
    WaveFieldJson {
        components: vec![WaveComponentJson {
            amplitude,
            omega: 0.5,
            k: 0.25 / 9.80665,
            direction: 1.0,
            phase: 0.2,
        }],
        depth: DepthJson::Deep,
        ..shipcast::waves::wire::field_json(
            &shipcast::waves::WaveField {
                depth: shipcast::waves::Depth::Deep,
                components: vec![],
            },
            seq,
            t,
        )
    }
}

fn write(path: &Path, fields: &[WaveFieldJson]) {
    let mut w = VoyageWriter::create(path, &VoyageMetadata::new(VoyageKind::Recorded)).unwrap();
    for f in fields {
        w.write_wave_field(f).unwrap();
    }
    for seq in 0..5u64 {
        let t = seq as f64 * 0.5;
        w.write_ship_state(&ShipStateJson {
            seq,
            t,
            x: 5.0 * t,
            ..ShipStateJson::from(ShipState::default())
        })
        .unwrap();
    }
    w.finish().unwrap();
}

#[test]
fn bad_voyage_sets_say_which_file() {
    let dir = tempfile::tempdir().unwrap();
    // A field that changes mid-voyage is not supported yet.
    let changing = dir.path().join("changing.mcap");
    write(&changing, &[field(0, 0.0, 1.0), field(1, 1.0, 2.0)]);
    let e = load_voyages(&[&changing]).unwrap_err();
    assert!(
        e.to_string().contains("changing.mcap") && e.to_string().contains("not supported yet"),
        "{e}"
    );
    // The same field repeated is fine.
    let repeated = dir.path().join("repeated.mcap");
    write(&repeated, &[field(0, 0.0, 1.0), field(1, 1.0, 1.0)]);
    let v = load_voyages(&[&repeated]).unwrap();
    assert_eq!(v[0].steps(), 5);
    assert_eq!(v[0].field.components.len(), 1);
    // No field at all.
    let calm = dir.path().join("nofield.mcap");
    write(&calm, &[]);
    let e = load_voyages(&[&calm]).unwrap_err();
    assert!(
        e.to_string().contains("nofield.mcap") && e.to_string().contains("/wave_field"),
        "{e}"
    );
    // Not an MCAP file.
    let junk = dir.path().join("junk.mcap");
    std::fs::write(&junk, b"not a voyage").unwrap();
    let e = load_voyages(&[&junk]).unwrap_err();
    assert!(e.to_string().contains("junk.mcap"), "{e}");
    // An empty directory.
    let empty = tempfile::tempdir().unwrap();
    let e = load_voyages(&[empty.path()]).unwrap_err();
    assert!(matches!(e, DatasetError::NoVoyages { .. }), "{e}");
}
