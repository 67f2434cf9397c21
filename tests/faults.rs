//! The fault campaign's short, in-CI part (issue 14, R3 and R4): a recording-like voyage (many
//! flushed chunks, as the recorder writes them) truncated at many offsets of its last 64 KiB
//! and hit by random bit flips. The reader, strict or recovering, and `recover` never panic;
//! every failure names what is wrong; every file `recover` writes is complete (the strict
//! reader and the independent Python `mcap` reader accept it). `scripts/faults/campaign.sh`
//! runs the long version (every offset, 100 000 flips) out of CI.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::Path;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use shipcast::msg::{
    DepthJson, ShipState, ShipStateJson, WaveComponentJson, WaveField, WaveFieldJson, validity,
};
use shipcast::voyage::{ReadOptions, Voyage, VoyageKind, VoyageMetadata, VoyageWriter, recover};

mod common;

/// Offsets tried per KiB of the tail (1 = every 1024th byte … 1024 = every byte);
/// `SHIPCAST_FAULT_DENSITY` overrides (the long run uses 1024).
fn density() -> usize {
    std::env::var("SHIPCAST_FAULT_DENSITY")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(16)
}

fn flips() -> usize {
    std::env::var("SHIPCAST_FAULT_FLIPS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1000)
}

fn field(seq: u64, t: f64, n: usize) -> WaveFieldJson {
    WaveFieldJson {
        seq,
        t,
        depth: DepthJson::Deep,
        components: (0..n)
            .map(|i| WaveComponentJson {
                amplitude: 0.1 + 0.001 * i as f64,
                omega: 0.3 + 0.002 * i as f64,
                k: (0.3 + 0.002 * i as f64).powi(2) / 9.81,
                direction: 2.356,
                phase: i as f64 * 0.37,
            })
            .collect(),
        hs: Some(3.25),
        tp: Some(9.7),
        heading: None,
        ..WaveFieldJson::from(&WaveField::default())
    }
}

/// A recorded-kind voyage of `states` ship states with a new 200-component field every 40 and
/// a chunk flushed every 10 messages: about 180 kB.
fn recording(path: &Path, states: u64) -> u64 {
    let meta = VoyageMetadata::new(VoyageKind::Recorded).with_record(
        "model",
        [("id".to_owned(), "00".repeat(16))].into_iter().collect(),
    );
    let mut w = VoyageWriter::create(path, &meta).unwrap();
    let mut messages = 0;
    for i in 0..states {
        let t = i as f64 * 0.5;
        if i % 40 == 0 {
            w.write_wave_field(&field(i / 40, t, 200)).unwrap();
            messages += 1;
        }
        w.write_ship_state(&ShipStateJson {
            seq: i,
            t,
            x: 7.0 * t,
            roll: 0.1 * (0.6 * t).sin(),
            u: 7.0,
            validity: validity::ALL,
            ..ShipStateJson::from(ShipState::default())
        })
        .unwrap();
        messages += 1;
        if i % 10 == 9 {
            w.flush().unwrap();
        }
    }
    w.finish().unwrap();
    messages
}

/// Reads `bytes` strictly and recovering, and recovers them to a file; panics only with the
/// case named. Returns the messages the recovering reader kept.
fn check(case: &str, bytes: &[u8], dir: &Path, write: bool) -> Option<u64> {
    let outcome = catch_unwind(AssertUnwindSafe(|| {
        let strict = Voyage::from_reader(
            "t.mcap",
            bytes,
            Some(bytes.len() as u64),
            ReadOptions::default(),
        );
        if let Err(e) = &strict {
            let msg = e.to_string();
            assert!(
                msg.len() > "reading voyage t.mcap: ".len(),
                "{case}: empty error"
            );
        }
        let rec = Voyage::from_reader(
            "t.mcap",
            bytes,
            Some(bytes.len() as u64),
            ReadOptions { recover: true },
        );
        let kept = rec.as_ref().ok().map(|v| {
            assert_eq!(
                v.damage.is_some(),
                strict.is_err(),
                "{case}: a recovering read names damage exactly when the strict read fails"
            );
            v.channels.iter().map(|c| c.messages).sum::<u64>()
        });
        if write {
            let input = dir.join("in.mcap");
            let output = dir.join("out.mcap");
            std::fs::write(&input, bytes).unwrap();
            let _ = std::fs::remove_file(&output);
            match recover(&input, &output) {
                Ok(r) => {
                    let v = Voyage::read(&output).unwrap_or_else(|e| {
                        panic!("{case}: recover wrote an unreadable file: {e}")
                    });
                    let n: u64 = v.channels.iter().map(|c| c.messages).sum();
                    assert_eq!(n, r.total(), "{case}");
                    assert!(r.to_string().contains("kept"), "{case}");
                }
                Err(e) => assert!(!e.to_string().is_empty(), "{case}"),
            }
        }
        kept
    }));
    outcome.unwrap_or_else(|_| panic!("{case}: panicked"))
}

/// R3: truncation anywhere in the last 64 KiB.
#[test]
fn truncated_recordings_are_read_and_recovered_to_the_last_complete_chunk() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("rec.mcap");
    let total = recording(&path, 400);
    let bytes = std::fs::read(&path).unwrap();
    let tail = bytes.len().min(64 * 1024);
    let step = (1024 / density()).max(1);
    let mut offsets: Vec<usize> = (bytes.len() - tail..bytes.len()).step_by(step).collect();
    // And every byte of the last 300 (the summary, footer and end magic).
    offsets.extend(bytes.len() - 300..bytes.len());
    offsets.sort_unstable();
    offsets.dedup();
    let mut previous = 0;
    let mut recovered = 0;
    for (i, &cut) in offsets.iter().enumerate() {
        let kept = check(
            &format!("truncated at {cut} of {}", bytes.len()),
            &bytes[..cut],
            dir.path(),
            i % 32 == 0,
        )
        .unwrap_or_else(|| panic!("truncated at {cut}: nothing recovered"));
        // Cutting later never keeps less, and never more than was written.
        assert!(
            kept >= previous && kept <= total,
            "cut {cut}: {kept} after {previous}"
        );
        previous = kept;
        recovered += 1;
    }
    assert_eq!(recovered, offsets.len());
    eprintln!(
        "R3: {} truncation offsets of the last {tail} bytes, 0 panics, every one recovered",
        offsets.len()
    );
    // The complete file is kept whole.
    let whole = check("whole", &bytes, dir.path(), true).unwrap();
    assert_eq!(whole, total);
}

/// R4: random bit flips anywhere in the file.
#[test]
fn bit_flips_never_panic_and_are_named() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("rec.mcap");
    recording(&path, 200);
    let bytes = std::fs::read(&path).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(14);
    let (mut strict_err, mut recovered) = (0, 0);
    let n = flips();
    for i in 0..n {
        let mut b = bytes.clone();
        let at = rng.random_range(0..b.len());
        let bit = rng.random_range(0..8);
        b[at] ^= 1 << bit;
        let strict = Voyage::from_reader("t.mcap", &b[..], None, ReadOptions::default());
        strict_err += usize::from(strict.is_err());
        if check(
            &format!("bit {bit} of byte {at} flipped"),
            &b,
            dir.path(),
            i % 20 == 0,
        )
        .is_some()
        {
            recovered += 1;
        }
    }
    eprintln!(
        "R4: {n} bit flips, 0 panics; the strict reader refused {strict_err}, the recovering one read {recovered}"
    );
    // Chunk CRCs and JSON checks catch nearly every flip.
    assert!(
        strict_err * 10 >= n * 9,
        "only {strict_err} of {n} flips detected"
    );
}

/// R10's proptest twin in CI: the cargo-fuzz targets' harness (`fuzz/harness.rs`, the same
/// functions) on arbitrary bytes and on mutated valid inputs (a recording, the shipped
/// configuration, the bundled model's `model.json`). Never a panic; errors name the input.
#[path = "../fuzz/harness.rs"]
mod harness;

mod fuzz_twin {
    use super::harness;
    use proptest::prelude::*;

    /// `base` with up to 8 bytes overwritten and a cut at `cut` (as a fraction).
    fn mutate(base: &[u8], edits: &[(usize, u8)], cut: f64) -> Vec<u8> {
        let mut b = base.to_vec();
        for (at, v) in edits {
            if !b.is_empty() {
                let i = at % b.len();
                b[i] = *v;
            }
        }
        b.truncate((b.len() as f64 * cut).ceil() as usize);
        b
    }

    fn recording() -> &'static [u8] {
        static BYTES: std::sync::OnceLock<Vec<u8>> = std::sync::OnceLock::new();
        BYTES.get_or_init(|| {
            let dir = tempfile::tempdir().unwrap();
            let path = dir.path().join("rec.mcap");
            super::recording(&path, 20);
            std::fs::read(&path).unwrap()
        })
    }

    /// The simulated sensors' datagrams for the first second of a recorded voyage, every
    /// suite, each behind its length (two bytes, little endian) as [`harness::ingest`] reads.
    fn sensors() -> &'static [u8] {
        use shipcast::ingest::emit::{EmitSettings, Emitter, Framing, Suite};
        static BYTES: std::sync::OnceLock<Vec<u8>> = std::sync::OnceLock::new();
        BYTES.get_or_init(|| {
            let path = concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/replay/course-keeping-0000.mcap"
            );
            let v = shipcast::voyage::Voyage::read(path).unwrap();
            let mut out = Vec::new();
            for (suite, framing) in [
                (Suite::Nmea, Framing::Iec450),
                (Suite::Seapath23, Framing::Plain),
                (Suite::Em3000, Framing::Plain),
            ] {
                let mut e = Emitter::new(EmitSettings {
                    suite,
                    framing,
                    epoch_unix_ms: 1_798_070_400_000,
                    datum: shipcast::ingest::geo::Datum::new(43.4, -5.2),
                    attitude_hz: 25,
                    gnss_hz: 2,
                });
                for w in v.ship_states[..3].windows(2) {
                    for (_, d) in e.between(&w[0], Some(&w[1])) {
                        out.extend_from_slice(&(d.len() as u16).to_le_bytes());
                        out.extend_from_slice(&d);
                    }
                }
            }
            out
        })
    }

    const CONFIG: &str = include_str!("../config/shipcast.toml");
    const MODEL_JSON: &str = include_str!("../config/models/course-keeping/model.json");

    /// What cargo fuzz found (R10): a 97-byte MCAP file whose attachment record ends within
    /// its CRC made mcap 0.26's `parse_record` panic slicing it; the reader now skips
    /// attachments (no part of a voyage) and names the damage.
    #[test]
    fn a_short_attachment_record_is_not_a_panic() {
        let bytes = include_bytes!("../fuzz/corpus/mcap_reader/regression-attachment-short");
        harness::mcap_reader(bytes);
        let e = shipcast::voyage::Voyage::from_reader(
            "short.mcap",
            &bytes[..],
            None,
            shipcast::voyage::ReadOptions::default(),
        )
        .unwrap_err();
        assert!(e.to_string().contains("short.mcap"), "{e}");
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        #[test]
        fn mcap_reader(bytes in proptest::collection::vec(any::<u8>(), 0..512),
                       edits in proptest::collection::vec((any::<usize>(), any::<u8>()), 0..8),
                       cut in 0.0f64..=1.0) {
            harness::mcap_reader(&bytes);
            harness::mcap_reader(&mutate(recording(), &edits, cut));
        }

        #[test]
        fn gate(bytes in proptest::collection::vec(any::<u8>(), 0..4096)) {
            harness::gate(&bytes);
        }

        #[test]
        fn ingest(bytes in proptest::collection::vec(any::<u8>(), 0..1024),
                  edits in proptest::collection::vec((any::<usize>(), any::<u8>()), 0..8),
                  cut in 0.0f64..=1.0) {
            harness::ingest(&bytes);
            harness::ingest(&mutate(sensors(), &edits, cut));
        }

        #[test]
        fn config(edits in proptest::collection::vec((any::<usize>(), 32u8..127), 0..8),
                  cut in 0.0f64..=1.0) {
            harness::config(&mutate(CONFIG.as_bytes(), &edits, cut));
        }

        #[test]
        fn model_loader(edits in proptest::collection::vec((any::<usize>(), any::<u8>()), 0..8),
                        cut in 0.0f64..=1.0, weights in proptest::collection::vec(any::<u8>(), 0..256)) {
            let meta = mutate(MODEL_JSON.as_bytes(), &edits, cut);
            let n = meta.len();
            let mut data = vec![n as u8, (n >> 8) as u8, (n >> 16) as u8];
            data.extend_from_slice(&meta);
            data.extend_from_slice(&weights);
            harness::model_loader(&data);
        }
    }
}
