//! The fuzzed edges of shipcast (issue 14, R10): each function takes arbitrary bytes, feeds
//! them to one input edge and returns; a panic is the bug. Shared by the cargo-fuzz targets
//! (`fuzz/fuzz_targets/`) and their proptest twin in CI (`tests/faults.rs`).
#![allow(dead_code)]

use std::io::Cursor;
use std::path::{Path, PathBuf};

use shipcast::daemon::config::ServeConfig;
use shipcast::daemon::gate::Gate;
use shipcast::msg::{ShipState, WaveField, WaveRecord};
use shipcast::voyage::{ReadOptions, Voyage};

/// The MCAP reader, strict and recovering, on `data` as a voyage file.
pub fn mcap_reader(data: &[u8]) {
    for recover in [false, true] {
        let r = Voyage::from_reader(
            "fuzz.mcap",
            Cursor::new(data),
            Some(data.len() as u64),
            ReadOptions { recover },
        );
        if let Err(e) = r {
            // The error must name the file.
            assert!(e.to_string().contains("fuzz.mcap"), "{e}");
        }
    }
}

/// A payload of type `T` (plain `repr(C)` numbers only: every bit pattern is a value) from
/// `bytes`, zero-padded.
fn payload<T: Copy>(bytes: &[u8]) -> T {
    let mut buf = vec![0u8; std::mem::size_of::<T>()];
    let n = bytes.len().min(buf.len());
    buf[..n].copy_from_slice(&bytes[..n]);
    // SAFETY: `buf` holds size_of::<T>() bytes; T is one of the iceoryx2 payloads, repr(C)
    // structs of u32, u64 and f64 only (no padding invariants, no references), for which every
    // bit pattern is valid; read_unaligned copes with the Vec's alignment.
    unsafe { std::ptr::read_unaligned(buf.as_ptr().cast::<T>()) }
}

/// The payload gate: `data` as a sequence of messages (a tag byte choosing the stream and the
/// publisher, then the payload's bytes up to the next length), through one [`Gate`].
pub fn gate(data: &[u8]) {
    let mut gate = Gate::new(10.0);
    let mut rest = data;
    while let [tag, len_lo, len_hi, tail @ ..] = rest {
        let len = (usize::from(*len_lo) | usize::from(*len_hi) << 8).min(tail.len());
        let (bytes, next) = tail.split_at(len);
        rest = next;
        let publisher = u128::from(tag >> 2);
        match tag & 3 {
            0 => {
                let _ = gate.ship_state(&payload::<ShipState>(bytes), publisher);
            }
            1 => {
                let _ = gate.wave_field(&payload::<WaveField>(bytes), publisher);
            }
            2 => {
                let _ = gate.wave_record(&payload::<WaveRecord>(bytes), publisher);
            }
            _ => {
                let _ = gate.take_rejected();
            }
        }
    }
}

/// The configuration parser (TOML, then the check of every key).
pub fn config(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Err(e) = ServeConfig::parse(text, Path::new("fuzz.toml")) {
        assert!(e.to_string().contains("fuzz.toml"), "{e}");
    }
}

/// A directory for the model loader's files, one per process.
fn model_dir() -> PathBuf {
    let dir = std::env::temp_dir().join(format!("shipcast-fuzz-model-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The model loader: `data` split (its first three bytes give the split point, little
/// endian) into `model.json` and `weights.safetensors`, loaded as a model directory.
pub fn model_loader(data: &[u8]) {
    let [a, b, c, rest @ ..] = data else { return };
    let split = (usize::from(*a) | usize::from(*b) << 8 | usize::from(*c) << 16).min(rest.len());
    let (meta, weights) = rest.split_at(split);
    let dir = model_dir();
    std::fs::write(dir.join(shipcast::model::dir::META_FILE), meta).unwrap();
    std::fs::write(dir.join(shipcast::model::dir::WEIGHTS_FILE), weights).unwrap();
    let _ = shipcast::model::dir::load(&dir);
}

/// The ship's sensors (`shipcast ingest`): `data` as a run of datagrams (a length byte pair,
/// then its bytes) through one [`shipcast::ingest::Ingest`] as UDP datagrams, and all of it as
/// one byte stream (a serial line) through another; every ship state that comes out must
/// hold the ship-state bounds.
pub fn ingest(data: &[u8]) {
    use shipcast::ingest::{Ingest, IngestSettings};
    let s = IngestSettings::default();
    let (mut datagrams, mut stream) = (Ingest::new(&s), Ingest::new(&s));
    let check = |out: shipcast::ingest::Outcome| {
        for st in &out.states {
            let j = shipcast::msg::ShipStateJson::from(st);
            assert!(j.validate().is_ok(), "{j:?}: {:?}", j.validate());
        }
    };
    let mut rest = data;
    let mut arrival = 1_798_070_400.0;
    while let [len_lo, len_hi, tail @ ..] = rest {
        let len = (usize::from(*len_lo) | usize::from(*len_hi) << 8).min(tail.len());
        let (bytes, next) = tail.split_at(len);
        rest = next;
        arrival += 0.01;
        check(datagrams.datagram(bytes, arrival));
        check(stream.stream(bytes, arrival, false));
    }
    check(stream.stream(&[], arrival, true));
}
