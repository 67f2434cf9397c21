//! An independent reader reads what the project writes: the Python `mcap` package
//! (`scripts/mcap_reader/read_voyage.py`) reads a voyage written by [`VoyageWriter`] and the
//! counts, times and fields it reports must be what was written.
//!
//! Needs `python3` with the `mcap` package, which `scripts/test` (the README's test command)
//! sets up in `.venv/`; without it the tests FAIL (saying so), they do not skip.

use std::path::Path;
use std::process::Command;

use serde_json::Value;
use shipcast::msg::{
    DepthJson, ShipState, ShipStateJson, WaveComponentJson, WaveField, WaveFieldJson,
    WaveSampleJson, batch_samples, validity,
};
use shipcast::voyage::{ScenarioRecord, VoyageMetadata, VoyageWriter};

/// Runs the Python reader on `file`: (exit code, parsed stdout, stderr).
fn python_reader(file: &Path) -> (i32, Value, String) {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/mcap_reader/read_voyage.py");
    let out = Command::new("python3")
        .arg(&script)
        .arg(file)
        .output()
        .unwrap_or_else(|e| {
            panic!(
                "cannot run python3 ({e}): the independent MCAP reader needs Python 3 \
                 with `mcap`: run the tests through scripts/test"
            )
        });
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    let code = out.status.code().unwrap_or(-1);
    assert_ne!(
        code,
        2,
        "{} could not run (missing `mcap` package? run the tests \
         through scripts/test): {stderr}",
        script.display()
    );
    let json = serde_json::from_slice(&out.stdout).unwrap_or_else(|e| {
        panic!(
            "read_voyage.py printed no JSON ({e}); stdout: {}; stderr: {stderr}",
            String::from_utf8_lossy(&out.stdout)
        )
    });
    (code, json, stderr)
}

fn ship_state(seq: u64) -> ShipStateJson {
    let t = seq as f64 * 0.5;
    ShipStateJson {
        seq,
        t,
        x: 7.71 * t,
        y: -0.25,
        z: 0.1 * (0.5 * t).sin(),
        roll: 0.087 * (0.6 * t).sin(),
        pitch: -0.02,
        yaw: std::f64::consts::FRAC_PI_4,
        u: 7.71,
        v: 0.01,
        w: -0.003,
        p: 0.05,
        q: -0.004,
        r: 0.0012,
        rudder: -0.035,
        validity: validity::ALL,
        ..ShipStateJson::from(ShipState::default())
    }
}

fn wave_field(seq: u64, t: f64, n: usize, hs: f64) -> WaveFieldJson {
    WaveFieldJson {
        seq,
        t,
        depth: DepthJson::Finite { h: 120.0 },
        components: (0..n)
            .map(|i| WaveComponentJson {
                amplitude: 0.02 + 1e-4 * i as f64,
                omega: 0.25 + 0.01 * i as f64,
                k: (0.25 + 0.01 * i as f64).powi(2) / 9.81,
                direction: 2.356194490192345,
                phase: 0.1 * i as f64,
            })
            .collect(),
        hs: Some(hs),
        tp: Some(9.7),
        heading: Some(2.356194490192345),
        ..WaveFieldJson::from(&WaveField::default())
    }
}

#[test]
fn python_mcap_reads_what_the_rust_writer_writes() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("ck-001.mcap");
    let meta = VoyageMetadata::simulated(ScenarioRecord {
        name: "ck-135".into(),
        toml: "[sea]\nhs = 3.25\ntp = 9.7\n".into(),
        seed: 1234,
        run: 1,
    });
    let mut w = VoyageWriter::create(&path, &meta).unwrap();
    w.write_wave_field(&wave_field(0, 0.0, 200, 3.25)).unwrap();
    for i in 0..100 {
        if i == 60 {
            w.write_wave_field(&wave_field(1, 30.0, 150, 4.0)).unwrap();
        }
        w.write_ship_state(&ship_state(i)).unwrap();
    }
    w.finish().unwrap();

    let (code, out, stderr) = python_reader(&path);
    assert_eq!(code, 0, "python reader found problems: {stderr}\n{out:#}");
    assert_eq!(out["errors"], Value::Array(vec![]));

    let ship = &out["channels"]["/ship_state"];
    assert_eq!(ship["messages"], 100);
    assert_eq!(ship["schema_name"], "shipcast.ShipState.v1");
    assert_eq!(ship["schema_encoding"], "jsonschema");
    assert_eq!(ship["message_encoding"], "json");
    assert_eq!(ship["first_log_time"], 0);
    assert_eq!(ship["last_log_time"], 49_500_000_000u64);
    assert_eq!(ship["last_t"], 49.5);
    let first = &ship["first_message"];
    let expected = serde_json::to_value(ship_state(0)).unwrap();
    assert_eq!(first, &expected);
    assert_eq!(first["yaw"], std::f64::consts::FRAC_PI_4);
    assert_eq!(first["rudder"], -0.035);
    assert_eq!(first["validity"], 127);

    let wave = &out["channels"]["/wave_field"];
    assert_eq!(wave["messages"], 2);
    assert_eq!(wave["schema_name"], "shipcast.WaveField.v1");
    assert_eq!(wave["first_log_time"], 0);
    assert_eq!(wave["last_log_time"], 30_000_000_000u64);
    let field = &wave["first_message"];
    assert_eq!(field["components"].as_array().unwrap().len(), 200);
    assert_eq!(field["depth"]["kind"], "finite");
    assert_eq!(field["depth"]["h"], 120.0);
    assert_eq!(field["hs"], 3.25);
    assert_eq!(field["components"][7]["phase"], 0.7000000000000001);

    let meta = &out["metadata"];
    assert_eq!(meta["shipcast"]["format"], "1");
    assert_eq!(meta["shipcast"]["kind"], "simulated");
    assert_eq!(meta["shipcast"]["version"], env!("CARGO_PKG_VERSION"));
    assert_eq!(meta["scenario"]["seed"], "1234");
    assert_eq!(meta["scenario"]["run"], "1");
    assert_eq!(meta["scenario"]["toml"], "[sea]\nhs = 3.25\ntp = 9.7\n");
    assert_eq!(out["chunk_compression"], serde_json::json!(["zstd"]));
}

/// The Python reader is a check, not a printer: it fails on a damaged file.
#[test]
fn python_reader_fails_on_a_truncated_voyage() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("torn.mcap");
    let mut w = VoyageWriter::create(
        &path,
        &VoyageMetadata::new(shipcast::voyage::VoyageKind::Converted),
    )
    .unwrap();
    w.write_wave_field(&wave_field(0, 0.0, 10, 2.0)).unwrap();
    for i in 0..20 {
        w.write_ship_state(&ship_state(i)).unwrap();
    }
    w.finish().unwrap();
    let bytes = std::fs::read(&path).unwrap();
    std::fs::write(&path, &bytes[..bytes.len() - 100]).unwrap();
    let (code, out, _) = python_reader(&path);
    assert_eq!(code, 1, "{out:#}");
    assert!(!out["errors"].as_array().unwrap().is_empty());
}

/// The optional `/wave_record` channel: the Python reader finds it, validates every batch
/// against the stored schema, and reads the samples (time, earth position, elevation) that
/// were written; the Rust reader reads the same back.
#[test]
fn python_mcap_reads_the_wave_record_channel() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("sensor.mcap");
    let mut w = VoyageWriter::create(
        &path,
        &VoyageMetadata::new(shipcast::voyage::VoyageKind::Converted),
    )
    .unwrap();
    w.write_wave_field(&wave_field(0, 0.0, 10, 2.0)).unwrap();
    // 4 Hz for 10 s: 41 samples in 21 batches of 0.5 s.
    let samples: Vec<WaveSampleJson> = (0..=40)
        .map(|i| {
            let t = 0.25 * f64::from(i);
            WaveSampleJson {
                t,
                x: 150.0 + 10.0 * t,
                y: -100.0,
                eta: 1.5 * (0.4 * t).sin(),
            }
        })
        .collect();
    let batches = batch_samples(&samples, 0.5);
    assert_eq!(batches.len(), 21);
    for (i, b) in batches.iter().enumerate() {
        w.write_ship_state(&ship_state(i as u64)).unwrap();
        w.write_wave_record(b).unwrap();
    }
    w.finish().unwrap();

    let (code, out, stderr) = python_reader(&path);
    assert_eq!(code, 0, "python reader found problems: {stderr}\n{out:#}");
    let rec = &out["channels"]["/wave_record"];
    assert_eq!(rec["messages"], 21);
    assert_eq!(rec["schema_name"], "shipcast.WaveRecord.v1");
    assert_eq!(rec["schema_encoding"], "jsonschema");
    assert_eq!(rec["last_log_time"], 10_000_000_000u64);
    assert_eq!(rec["last_t"], 10.0);
    assert_eq!(
        rec["first_message"],
        serde_json::to_value(&batches[0]).unwrap()
    );

    let v = shipcast::voyage::Voyage::read(&path).unwrap();
    assert_eq!(v.wave_records, batches);
    let read: Vec<WaveSampleJson> = v
        .wave_records
        .iter()
        .flat_map(|b| b.samples.clone())
        .collect();
    assert_eq!(read, samples);
}
