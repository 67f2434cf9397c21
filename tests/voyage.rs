//! Voyage reader and writer against damaged and hand-made files: every error the reader
//! promises (truncation, corruption, missing channels, NaN, time going backwards, duplicate
//! seq, unknown schema or version) has a test, and the reader never panics on any bytes.

use std::collections::BTreeMap;
use std::io::Cursor;
use std::path::{Path, PathBuf};

use proptest::prelude::*;
use shipcast::msg::{
    self, DepthJson, ShipState, ShipStateJson, WaveComponentJson, WaveField, WaveFieldJson,
    validity,
};
use shipcast::voyage::{
    ReadErrorKind, ReadOptions, ScenarioRecord, Voyage, VoyageKind, VoyageMetadata, VoyageWriter,
};

fn ship_state(seq: u64) -> ShipStateJson {
    let t = seq as f64 * 0.5;
    ShipStateJson {
        seq,
        t,
        x: 7.5 * t,
        roll: 0.05 * (0.7 * t).sin(),
        pitch: 0.02 * (0.7 * t).cos(),
        u: 7.5,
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
            .map(|i| {
                let omega = 0.3 + 0.005 * i as f64;
                WaveComponentJson {
                    amplitude: 0.05,
                    omega,
                    k: omega * omega / 9.81,
                    direction: 0.1 * i as f64,
                    phase: 0.37 * i as f64,
                }
            })
            .collect(),
        ..WaveFieldJson::from(&WaveField::default())
    }
}

fn metadata() -> VoyageMetadata {
    VoyageMetadata::simulated(ScenarioRecord {
        name: "ck-135".into(),
        toml: "hs = 3.25\n".into(),
        seed: 7,
        run: 0,
    })
}

/// A voyage of `n` ship states at 0.5 s, a wave field at 0 and another at the middle.
fn write_voyage(path: &Path, n: u64, components: usize) {
    let mut w = VoyageWriter::create(path, &metadata()).unwrap();
    w.write_wave_field(&wave_field(0, 0.0, components)).unwrap();
    for i in 0..n {
        if i == n / 2 {
            w.write_wave_field(&wave_field(1, i as f64 * 0.5, components))
                .unwrap();
        }
        w.write_ship_state(&ship_state(i)).unwrap();
    }
    w.finish().unwrap();
}

fn voyage_bytes(n: u64, components: usize) -> Vec<u8> {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("v.mcap");
    write_voyage(&path, n, components);
    std::fs::read(&path).unwrap()
}

fn read_bytes(bytes: &[u8], options: ReadOptions) -> Result<Voyage, shipcast::voyage::ReadError> {
    Voyage::from_reader(
        "replay/ck-001.mcap",
        Cursor::new(bytes),
        Some(bytes.len() as u64),
        options,
    )
}

const RECOVER: ReadOptions = ReadOptions { recover: true };

/// Writes an MCAP file with the raw `mcap` writer: the `shipcast` record unless
/// `shipcast_record` is false, then `(topic, schema name, log_time, json)` messages.
struct Raw {
    path: PathBuf,
    _dir: tempfile::TempDir,
}

fn raw(shipcast_record: bool, messages: &[(&str, &str, u64, String)]) -> Raw {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("raw.mcap");
    let mut w = mcap::Writer::new(std::io::BufWriter::new(
        std::fs::File::create(&path).unwrap(),
    ))
    .unwrap();
    if shipcast_record {
        w.write_metadata(&mcap::records::Metadata {
            name: "shipcast".into(),
            metadata: BTreeMap::from([
                ("format".into(), "1".into()),
                ("version".into(), "0.0.0".into()),
                ("kind".into(), "converted".into()),
            ]),
        })
        .unwrap();
    }
    for (seq, (topic, schema, log_time, json)) in messages.iter().enumerate() {
        let text = if *topic == "/ship_state" {
            msg::SHIP_STATE_SCHEMA
        } else {
            msg::WAVE_FIELD_SCHEMA
        };
        let schema_id = w.add_schema(schema, "jsonschema", text.as_bytes()).unwrap();
        let channel = w
            .add_channel(schema_id, topic, "json", &BTreeMap::new())
            .unwrap();
        w.write_to_known_channel(
            &mcap::records::MessageHeader {
                channel_id: channel,
                sequence: seq as u32,
                log_time: *log_time,
                publish_time: *log_time,
            },
            json.as_bytes(),
        )
        .unwrap();
    }
    w.finish().unwrap();
    Raw { path, _dir: dir }
}

fn ship(s: &ShipStateJson) -> (&'static str, &'static str, u64, String) {
    (
        "/ship_state",
        msg::SHIP_STATE_SCHEMA_NAME,
        (s.t * 1e9).round() as u64,
        serde_json::to_string(s).unwrap(),
    )
}

fn wave(w: &WaveFieldJson) -> (&'static str, &'static str, u64, String) {
    (
        "/wave_field",
        msg::WAVE_FIELD_SCHEMA_NAME,
        (w.t * 1e9).round() as u64,
        serde_json::to_string(w).unwrap(),
    )
}

/// A valid raw file's messages: one wave field, `n` ship states.
fn good_messages(n: u64) -> Vec<(&'static str, &'static str, u64, String)> {
    let mut m = vec![wave(&wave_field(0, 0.0, 3))];
    m.extend((0..n).map(|i| ship(&ship_state(i))));
    m
}

fn read_error(path: &Path) -> String {
    Voyage::read(path).unwrap_err().to_string()
}

#[test]
fn raw_file_with_good_messages_reads() {
    let f = raw(true, &good_messages(20));
    let v = Voyage::read(&f.path).unwrap();
    assert_eq!(v.ship_states.len(), 20);
    assert_eq!(v.metadata.kind, VoyageKind::Converted);
    assert_eq!(v.metadata.scenario, None);
}

#[test]
fn nan_is_named_with_channel_and_message_index() {
    let mut m = good_messages(20);
    // serde_json writes NaN as null: message 17 of /ship_state has a null roll.
    let mut bad = ship_state(17);
    bad.roll = f64::NAN;
    m[18] = ship(&bad);
    assert!(m[18].3.contains("\"roll\":null"));
    let f = raw(true, &m);
    let e = read_error(&f.path);
    assert!(
        e.starts_with("reading voyage ")
            && e.ends_with(": channel /ship_state: message 17: roll is NaN"),
        "{e}"
    );
    // A JSON NaN literal (as Python's json writes it) is not JSON: a parse error, still located.
    m[18].3 = m[18].3.replace("\"roll\":null", "\"roll\":NaN");
    let f = raw(true, &m);
    let e = read_error(&f.path);
    assert!(
        e.contains(
            "channel /ship_state: message 17: not a valid shipcast.ShipState.v1 JSON message"
        ),
        "{e}"
    );
}

#[test]
fn non_positive_wave_component_is_named() {
    let mut w = wave_field(0, 0.0, 5);
    w.components[3].amplitude = -0.5;
    let mut m = good_messages(3);
    m[0] = wave(&w);
    let f = raw(true, &m);
    let e = read_error(&f.path);
    assert!(
        e.ends_with(
            "channel /wave_field: message 0: components[3].amplitude = -0.5 is not positive"
        ),
        "{e}"
    );
}

#[test]
fn time_going_backwards_is_an_error() {
    let mut m = good_messages(10);
    let mut back = ship_state(6);
    back.t = 1.0; // message 5 had t = 2.5 s
    m[7] = ship(&back);
    let f = raw(true, &m);
    let e = read_error(&f.path);
    assert!(
        e.ends_with("channel /ship_state: message 6: t = 1 s is before the previous message's t = 2.5 s (time goes backwards)"),
        "{e}"
    );
}

#[test]
fn duplicate_seq_is_an_error() {
    let mut m = good_messages(10);
    let mut dup = ship_state(5);
    dup.seq = 4;
    m[6] = ship(&dup);
    let f = raw(true, &m);
    let e = read_error(&f.path);
    assert!(
        e.ends_with("channel /ship_state: message 5: seq 4 does not increase (previous 4): duplicate or out of order"),
        "{e}"
    );
}

#[test]
fn log_time_must_be_data_time() {
    let mut m = good_messages(10);
    m[4].2 += 5_000_000; // 5 ms off
    let f = raw(true, &m);
    let e = read_error(&f.path);
    assert!(
        e.ends_with(
            "channel /ship_state: message 3: log_time 1505000000 ns does not match t = 1.5 s"
        ),
        "{e}"
    );
}

#[test]
fn missing_channels_are_named() {
    let m = good_messages(10);
    let f = raw(true, &m[1..]);
    assert!(
        read_error(&f.path).ends_with(
            "channel /wave_field is missing (a voyage needs /ship_state and /wave_field)"
        )
    );
    let f = raw(true, &m[..1]);
    assert!(
        read_error(&f.path).ends_with(
            "channel /ship_state is missing (a voyage needs /ship_state and /wave_field)"
        )
    );

    // The writer registers a channel on first use: a voyage without wave fields lacks it too.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("no-waves.mcap");
    let mut w = VoyageWriter::create(&path, &metadata()).unwrap();
    w.write_ship_state(&ship_state(0)).unwrap();
    w.finish().unwrap();
    assert!(read_error(&path).contains("channel /wave_field is missing"));
}

#[test]
fn unknown_schema_or_version_is_an_error() {
    let mut m = good_messages(3);
    m[1].1 = "shipcast.ShipState.v2";
    let f = raw(true, &m);
    let e = read_error(&f.path);
    assert!(
        e.ends_with("channel /ship_state: schema \"shipcast.ShipState.v2\" (jsonschema) with json messages; this build reads schema \"shipcast.ShipState.v1\" (jsonschema) with json messages"),
        "{e}"
    );

    let mut m = good_messages(3);
    let mut v2 = ship_state(1);
    v2.version = 2;
    m[2] = ship(&v2);
    let f = raw(true, &m);
    let e = read_error(&f.path);
    assert!(
        e.ends_with("channel /ship_state: message 1: version 2 is not supported (this build reads version 1)"),
        "{e}"
    );
}

#[test]
fn file_without_shipcast_record_is_not_a_voyage() {
    let f = raw(false, &good_messages(3));
    assert!(
        read_error(&f.path).ends_with("no metadata record \"shipcast\": not a shipcast voyage")
    );
}

#[test]
fn unknown_channels_are_counted_and_skipped() {
    let mut m = good_messages(4);
    m.push((
        "/engine_rpm",
        "acme.EngineRpm.v3",
        1_000_000_000,
        "{}".into(),
    ));
    let f = raw(true, &m);
    let v = Voyage::read(&f.path).unwrap();
    let other = v
        .channels
        .iter()
        .find(|c| c.topic == "/engine_rpm")
        .unwrap();
    assert_eq!(other.messages, 1);
    assert_eq!(v.ship_states.len(), 4);
}

#[test]
fn not_mcap_and_empty_files_say_so() {
    for bytes in [
        &b""[..],
        b"hello, this is not an MCAP file at all",
        &[0x89, b'M'],
    ] {
        let e = read_bytes(bytes, ReadOptions::default()).unwrap_err();
        assert!(matches!(*e.kind, ReadErrorKind::NotMcap), "{e}");
        let e = read_bytes(bytes, RECOVER).unwrap_err();
        assert!(matches!(*e.kind, ReadErrorKind::NotMcap), "{e}");
    }
    let e = read_bytes(b"", ReadOptions::default())
        .unwrap_err()
        .to_string();
    assert_eq!(
        e,
        "reading voyage replay/ck-001.mcap: not an MCAP file (bad magic)"
    );
}

#[test]
fn missing_file_is_an_io_error_with_the_path() {
    let e = read_error(Path::new("/nonexistent/v.mcap"));
    assert!(e.starts_with("reading voyage /nonexistent/v.mcap: "), "{e}");
}

#[test]
fn truncated_file_is_an_error_saying_where_it_stopped() {
    let bytes = voyage_bytes(100, 40);
    // Cut inside the data section (well before the summary): every cut is an error.
    for cut in (9..bytes.len() - 1).step_by(211) {
        let e = read_bytes(&bytes[..cut], ReadOptions::default()).unwrap_err();
        let text = e.to_string();
        assert!(
            matches!(
                *e.kind,
                ReadErrorKind::Truncated { .. } | ReadErrorKind::Corrupt { .. }
            ),
            "cut {cut}: {text}"
        );
        assert!(
            text.contains(&format!("after {cut} bytes")) || text.contains(&format!(" of {cut}:")),
            "cut {cut}: {text}"
        );
    }
    let e = read_bytes(&bytes[..bytes.len() - 1], ReadOptions::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("file ends inside a record after")
            && e.contains(
                "(truncated?); 102 complete messages before it, /ship_state up to t = 49.5 s"
            ),
        "{e}"
    );
}

#[test]
fn recover_keeps_complete_chunks_of_a_torn_file() {
    // Small chunks: with 200 components a wave field is ~25 kB, so a 1 MiB chunk holds
    // everything; flush after every ship state of the first half to get many chunks.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("torn.mcap");
    let mut w = VoyageWriter::create(&path, &metadata()).unwrap();
    w.write_wave_field(&wave_field(0, 0.0, 10)).unwrap();
    for i in 0..60 {
        w.write_ship_state(&ship_state(i)).unwrap();
        if i % 10 == 9 {
            w.flush().unwrap();
        }
    }
    w.finish().unwrap();
    let bytes = std::fs::read(&path).unwrap();
    // Cut in the middle of the fourth chunk (found from the intact file's summary, so the cut
    // stays inside the data however large the summary's schemas grow): strict reading fails,
    // recovery keeps the first three chunks, in order.
    let summary = mcap::Summary::read(&bytes).unwrap().expect("summary");
    let mut chunks: Vec<(u64, u64)> = summary
        .chunk_indexes
        .iter()
        .map(|c| (c.chunk_start_offset, c.chunk_length))
        .collect();
    chunks.sort_unstable();
    assert!(chunks.len() >= 6, "{chunks:?}");
    let cut = (chunks[3].0 + chunks[3].1 / 2) as usize;
    assert!(read_bytes(&bytes[..cut], ReadOptions::default()).is_err());
    let v = read_bytes(&bytes[..cut], RECOVER).unwrap();
    let n = v.ship_states.len();
    assert_eq!(n, 30, "the three whole chunks before the cut");
    assert!(
        v.ship_states
            .iter()
            .enumerate()
            .all(|(i, s)| s.seq == i as u64)
    );
    let damage = v.damage.unwrap();
    assert!(damage.contains("file ends inside a record"), "{damage}");
    // An intact file has no damage.
    assert_eq!(read_bytes(&bytes, RECOVER).unwrap().damage, None);
}

#[test]
fn flipped_byte_in_a_chunk_is_caught_by_crc() {
    let bytes = voyage_bytes(100, 40);
    let mut bad = bytes.clone();
    let i = bytes.len() / 3;
    bad[i] ^= 0x5a;
    let e = read_bytes(&bad, ReadOptions::default()).unwrap_err();
    assert!(
        matches!(
            *e.kind,
            ReadErrorKind::Corrupt { .. } | ReadErrorKind::Truncated { .. }
        ),
        "{e}"
    );
}

#[test]
fn dropped_writer_leaves_a_readable_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("dropped.mcap");
    {
        let mut w = VoyageWriter::create(&path, &metadata()).unwrap();
        w.write_wave_field(&wave_field(0, 0.0, 3)).unwrap();
        for i in 0..10 {
            w.write_ship_state(&ship_state(i)).unwrap();
        }
        // no finish(): the mcap writer completes the file on drop, errors unseen
    }
    let v = Voyage::read(&path).unwrap();
    assert_eq!(v.ship_states.len(), 10);
}

#[test]
fn metadata_round_trips_with_extra_records() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("meta.mcap");
    let meta = metadata()
        .with_record(
            "config",
            BTreeMap::from([("toml".into(), "dt = 0.01".into())]),
        )
        .with_record("model", BTreeMap::from([("sha256".into(), "ab12".into())]));
    let mut w = VoyageWriter::create(&path, &meta).unwrap();
    w.write_wave_field(&wave_field(0, 0.0, 3)).unwrap();
    w.write_ship_state(&ship_state(0)).unwrap();
    w.finish().unwrap();
    let v = Voyage::read(&path).unwrap();
    assert_eq!(v.metadata, meta);
    assert_eq!(v.metadata.scenario.as_ref().unwrap().seed, 7);
    assert_eq!(v.metadata.extra["model"]["sha256"], "ab12");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// Arbitrary bytes, with or without the MCAP magic in front: an error, never a panic.
    #[test]
    fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..2000), magic in any::<bool>()) {
        let mut input = if magic { b"\x89MCAP0\r\n".to_vec() } else { Vec::new() };
        input.extend(bytes);
        prop_assert!(read_bytes(&input, ReadOptions::default()).is_err());
        let _ = read_bytes(&input, RECOVER);
    }

    /// A real voyage cut anywhere and with a few bytes changed: an error or a voyage whose
    /// messages all validate, never a panic.
    #[test]
    fn damaged_voyages_never_panic(cut in 0.0..1.0f64, flips in proptest::collection::vec((0.0..1.0f64, 1u8..), 0..4)) {
        let bytes = voyage_bytes(30, 8);
        let mut input = bytes[..(cut * bytes.len() as f64) as usize].to_vec();
        let n = input.len();
        for (at, x) in flips {
            if n > 0 {
                input[((at * n as f64) as usize).min(n - 1)] ^= x;
            }
        }
        for options in [ReadOptions::default(), RECOVER] {
            if let Ok(v) = read_bytes(&input, options) {
                prop_assert!(v.ship_states.iter().all(|s| s.validate().is_ok()));
                prop_assert!(v.wave_fields.iter().all(|w| w.validate().is_ok()));
            }
        }
    }
}
