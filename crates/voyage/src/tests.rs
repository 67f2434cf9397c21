//! The voyage format: round trips, refusals, torn and damaged files, recovery.

use super::*;
use std::collections::BTreeMap;
use std::path::Path;

use shipcast_msg::{
    DepthJson, ShipState, ShipStateJson, WaveComponentJson, WaveField, WaveFieldJson, validity,
};

fn ship_state(seq: u64) -> ShipStateJson {
    let t = seq as f64 * SHIP_STATE_PERIOD;
    ShipStateJson {
        seq,
        t,
        x: 7.0 * t,
        roll: 0.1 * (0.6 * t).sin(),
        yaw: 0.3,
        u: 7.0,
        validity: validity::ALL,
        ..ShipStateJson::from(ShipState::default())
    }
}

fn wave_field(seq: u64, t: f64, n: usize) -> WaveFieldJson {
    WaveFieldJson {
        seq,
        t,
        depth: DepthJson::Deep,
        components: (0..n)
            .map(|i| WaveComponentJson {
                amplitude: 0.1 + 0.01 * i as f64,
                omega: 0.3 + 0.01 * i as f64,
                k: (0.3 + 0.01 * i as f64).powi(2) / 9.81,
                direction: 2.356,
                phase: i as f64,
            })
            .collect(),
        hs: Some(3.25),
        tp: Some(9.7),
        heading: Some(135f64.to_radians()),
        ..WaveFieldJson::from(&WaveField::default())
    }
}

fn metadata() -> VoyageMetadata {
    VoyageMetadata::simulated(ScenarioRecord {
        name: "ck-135".into(),
        toml: "[sea]\nhs = 3.25\n".into(),
        seed: 42,
        run: 3,
    })
    .with_record("config", BTreeMap::from([("dt".into(), "0.01".into())]))
}

fn write(path: &Path, states: u64) -> WriteSummary {
    let mut w = VoyageWriter::create(path, &metadata()).unwrap();
    w.write_wave_field(&wave_field(0, 0.0, 20)).unwrap();
    for i in 0..states {
        w.write_ship_state(&ship_state(i)).unwrap();
        if i == states / 2 {
            w.write_wave_field(&wave_field(1, ship_state(i).t, 30))
                .unwrap();
        }
    }
    w.finish().unwrap()
}

#[test]
fn writes_and_reads_back_what_was_written() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("v.mcap");
    let summary = write(&path, 40);
    assert_eq!(
        summary.messages,
        vec![
            ("/wave_field".to_string(), 2),
            ("/ship_state".to_string(), 40)
        ]
    );
    let v = Voyage::read(&path).unwrap();
    assert_eq!(v.metadata, metadata());
    assert_eq!(v.ship_states.len(), 40);
    assert_eq!(v.wave_fields.len(), 2);
    assert_eq!(v.ship_states[17].t, 8.5);
    assert_eq!(v.wave_fields[1].components.len(), 30);
    assert_eq!(v.damage, None);
    let ship = v
        .channels
        .iter()
        .find(|c| c.topic == "/ship_state")
        .unwrap();
    assert_eq!(ship.schema_name, "shipcast.ShipState.v1");
    assert_eq!(ship.schema_encoding, "jsonschema");
    assert_eq!(ship.message_encoding, "json");
    assert_eq!(ship.log_time_range, Some((0, 19_500_000_000)));
}

#[test]
fn wave_field_at_picks_the_field_in_effect() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("v.mcap");
    write(&path, 40); // second field at t = 10 s
    let v = Voyage::read(&path).unwrap();
    assert_eq!(v.wave_field_at(0.0).unwrap().seq, 0);
    assert_eq!(v.wave_field_at(9.99).unwrap().seq, 0);
    assert_eq!(v.wave_field_at(10.0).unwrap().seq, 1);
    assert_eq!(v.wave_field_at(1e6).unwrap().seq, 1);
    let mut early = v.clone();
    early.wave_fields[0].t = 1.0;
    assert!(early.wave_field_at(0.5).is_none());
}

#[test]
fn stats_match_closed_forms() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("v.mcap");
    write(&path, 5); // t = 0, 0.5, …, 2; x = 7 t
    let s = Voyage::read(&path).unwrap().stats();
    assert_eq!((s.start, s.end, s.duration), (0.0, 2.0, 2.0));
    assert_eq!(s.dofs.len(), 13);
    let x = &s.dofs[0];
    assert_eq!((x.name, x.unit), ("x", "m"));
    // x = 0, 3.5, 7, 10.5, 14: mean 7, population variance 3.5² · 2 = 24.5.
    assert!((x.mean - 7.0).abs() < 1e-12);
    assert!((x.std - 24.5f64.sqrt()).abs() < 1e-12);
    assert_eq!((x.min, x.max), (0.0, 14.0));
    let u = &s.dofs[6];
    assert_eq!((u.name, u.mean, u.std), ("u", 7.0, 0.0));
    assert!(s.channels.contains(&("/ship_state".to_string(), 5)));
}

#[test]
fn writer_refuses_what_the_reader_would_refuse() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("v.mcap");
    let mut w = VoyageWriter::create(&path, &metadata()).unwrap();
    w.write_ship_state(&ship_state(3)).unwrap();
    let e = w.write_ship_state(&ship_state(3)).unwrap_err().to_string();
    assert!(
        e.ends_with(
            "channel /ship_state: seq 3 does not increase (previous 3): duplicate or out of order"
        ),
        "{e}"
    );
    let mut back = ship_state(4);
    back.t = 1.0;
    let e = w.write_ship_state(&back).unwrap_err().to_string();
    assert!(
        e.contains("t = 1 s is before the previous message's t = 1.5 s"),
        "{e}"
    );
    let mut nan = ship_state(5);
    nan.roll = f64::NAN;
    let e = w.write_ship_state(&nan).unwrap_err().to_string();
    assert!(
        e.ends_with("channel /ship_state: message seq 5: roll is NaN"),
        "{e}"
    );
    let reserved = metadata().with_record("shipcast", BTreeMap::new());
    let e = VoyageWriter::create(dir.path().join("r.mcap"), &reserved)
        .err()
        .unwrap()
        .to_string();
    assert!(
        e.ends_with("metadata record name \"shipcast\" is reserved"),
        "{e}"
    );
}

#[test]
fn time_to_ns_is_checked() {
    assert_eq!(t_to_ns(0.5), Some(500_000_000));
    assert_eq!(t_to_ns(-1e-12), Some(0)); // rounds to 0 ns
    assert_eq!(t_to_ns(-1.0), None);
    assert_eq!(t_to_ns(f64::NAN), None);
    assert_eq!(t_to_ns(1e11), None); // 3169 years
}

/// A small tilt sweep every 2 s from t = 0 (40 cells, a ray every 4°: 90 rays, one message).
fn scans(rotations: u64) -> Vec<shipcast_msg::WaveScanJson> {
    use shipcast_core::waves::radar::{self, RadarConfig};
    let field = shipcast_core::waves::WaveField {
        depth: shipcast_core::waves::Depth::Deep,
        components: vec![shipcast_core::waves::Component {
            amplitude: 2.0,
            omega: 0.5,
            k: 0.25 / shipcast_core::waves::G,
            direction: 0.8,
            phase: 0.1,
        }],
    };
    let cfg = RadarConfig {
        range_max_m: 600.0,
        azimuth_step_deg: 4.0,
        ..RadarConfig::default()
    };
    (0..rotations)
        .flat_map(|k| {
            let s = radar::sweep(
                &field,
                &cfg,
                radar::straight_track(0.0, 0.0, 7.0, 0.0, 0.3),
                2.0 * k as f64,
            )
            .unwrap();
            shipcast_core::waves::wire::scan_messages(&s, k, k).unwrap()
        })
        .collect()
}

#[test]
fn wave_scans_are_written_read_back_and_recovered() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("radar.mcap");
    let all = scans(10);
    let mut w = VoyageWriter::create(&path, &metadata()).unwrap();
    w.write_wave_field(&wave_field(0, 0.0, 5)).unwrap();
    let mut pending = all.iter().peekable();
    for i in 0..=40 {
        let s = ship_state(i);
        while let Some(m) = pending.next_if(|m| m.t <= s.t) {
            w.write_wave_scan(m).unwrap();
        }
        w.write_ship_state(&s).unwrap();
        if i % 10 == 9 {
            w.flush().unwrap();
        }
    }
    // The writer refuses a scan the reader would refuse, naming the field.
    let mut bad = all[9].clone();
    bad.seq = 100;
    bad.rays[2].values[5] = f32::NAN;
    let e = w.write_wave_scan(&bad).unwrap_err().to_string();
    assert!(
        e.contains("/wave_scan") && e.contains("rays[2].values[5] is NaN"),
        "{e}"
    );
    w.finish().unwrap();
    let v = Voyage::read(&path).unwrap();
    assert_eq!(v.wave_scans, all);
    let sweeps = v.sweeps();
    assert_eq!(sweeps.len(), 10);
    assert!(sweeps.iter().all(|s| s.rays.len() == 90));
    assert!(
        v.channels
            .iter()
            .any(|c| c.topic == WAVE_SCAN_TOPIC && c.messages == 10)
    );

    // A torn copy: recover keeps the scans of the complete chunks, in order, with the rest.
    let bytes = std::fs::read(&path).unwrap();
    let torn = dir.path().join("torn.mcap");
    std::fs::write(&torn, &bytes[..bytes.len() * 2 / 3]).unwrap();
    let out = dir.path().join("recovered.mcap");
    let r = recover(&torn, &out).unwrap();
    let kept = r
        .messages
        .iter()
        .find(|(t, _)| t == WAVE_SCAN_TOPIC)
        .map(|(_, n)| *n)
        .unwrap();
    assert!(kept > 0 && kept < 10, "{r}");
    let back = Voyage::read(&out).unwrap();
    assert_eq!(back.wave_scans[..], all[..kept as usize]);
}
