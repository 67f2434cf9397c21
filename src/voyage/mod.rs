//! Voyages: MCAP writing and reading.
//!
//! A voyage is an MCAP file (`docs/voyage-format.md`): JSON messages (`message_encoding =
//! "json"`) with a JSON Schema per channel (`encoding = "jsonschema"`), chunked, zstd, with
//! the summary and indexes, so that Foxglove and the Python `mcap` package open it without
//! plugins. Channels: [`SHIP_STATE_TOPIC`] every 0.5 s of data time, [`WAVE_FIELD_TOPIC`] at
//! the start and whenever the sea changes (the whole component list). MCAP metadata records
//! hold what the voyage is ([`VoyageMetadata`]: record `shipcast`, the scenario, free-form
//! records such as `config` or `model`). `log_time` is the data time `t` in nanoseconds, the
//! MCAP `sequence` the message's `seq` (low 32 bits).
//!
//! [`VoyageWriter`] writes a voyage and refuses what its reader would refuse (invalid values,
//! time going backwards, repeated sequence numbers). [`Voyage::read`] reads one back with
//! errors that say what failed and where ("reading voyage replay/ck-001.mcap: channel
//! /ship_state: message 17: roll is NaN"); it reads the file front to back without needing the
//! summary, so with [`ReadOptions::recover`] a torn file still yields what was complete.
//! [`Voyage::stats`] gives the figures `shipcast inspect` prints.
//!
//! This module owns the container; the messages themselves are [`crate::msg`]'s.

use std::collections::BTreeMap;
use std::fmt;
use std::fs::File;
use std::io::{BufWriter, Read};
use std::path::{Path, PathBuf};

use mcap::records::{MessageHeader, Metadata, Record};
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};
use serde::Serialize;
use serde::de::DeserializeOwned;

use crate::msg::{
    self, ForecastJson, SHIP_STATE_DOF_UNITS, SHIP_STATE_DOFS, ShipStateJson, StatusJson,
    ValidationError, WaveFieldJson, WaveRecordJson,
};

mod simulated;
pub use simulated::{ship_state_json, write_voyage};

/// Topic of the ship-state channel.
pub const SHIP_STATE_TOPIC: &str = "/ship_state";
/// Topic of the wave-field channel.
pub const WAVE_FIELD_TOPIC: &str = "/wave_field";
/// Topic of the wave-sensor channel (optional: voyages of a ship with a wave sensor).
pub const WAVE_RECORD_TOPIC: &str = "/wave_record";
/// Period of `/wave_record` batches in a simulated voyage (s of data time).
pub const WAVE_RECORD_PERIOD: f64 = 0.5;
/// Period of `/ship_state` in a simulated voyage (s of data time).
pub const SHIP_STATE_PERIOD: f64 = 0.5;
/// Version of the voyage layout (channels and metadata records) this build writes and reads;
/// stored as key `format` of the `shipcast` metadata record.
pub const FORMAT_VERSION: u32 = 1;
/// Name of the metadata record that says what wrote the file.
pub const SHIPCAST_RECORD: &str = "shipcast";
/// Name of the metadata record that holds the scenario of a simulated voyage.
pub const SCENARIO_RECORD: &str = "scenario";
/// Largest MCAP record the reader accepts (bytes, compressed or not): caps memory on a
/// corrupt length field. A 512-component wave field is about 70 kB of JSON.
pub const MAX_RECORD_BYTES: usize = 64 << 20;
/// How far `log_time` may be from `t` (ns) before the reader calls it a mismatch.
pub const LOG_TIME_TOLERANCE_NS: u64 = 1_000;

/// A channel of the voyage format: its topic and its schema. Every channel is registered from
/// one of these, so a new channel (`/forecast`, `/status`) is one more constant.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ChannelSpec {
    /// MCAP topic.
    pub topic: &'static str,
    /// MCAP schema name (also the schema's `title`).
    pub schema_name: &'static str,
    /// JSON Schema text.
    pub schema: &'static str,
}

/// The `/ship_state` channel.
pub const SHIP_STATE_CHANNEL: ChannelSpec = ChannelSpec {
    topic: SHIP_STATE_TOPIC,
    schema_name: msg::SHIP_STATE_SCHEMA_NAME,
    schema: msg::SHIP_STATE_SCHEMA,
};
/// The `/wave_field` channel.
pub const WAVE_FIELD_CHANNEL: ChannelSpec = ChannelSpec {
    topic: WAVE_FIELD_TOPIC,
    schema_name: msg::WAVE_FIELD_SCHEMA_NAME,
    schema: msg::WAVE_FIELD_SCHEMA,
};
/// Topic of the daemon's forecast channel.
pub const FORECAST_TOPIC: &str = "/forecast";
/// Topic of the daemon's status channel.
pub const STATUS_TOPIC: &str = "/status";
/// The `/forecast` channel (recordings of `shipcast serve`).
pub const FORECAST_CHANNEL: ChannelSpec = ChannelSpec {
    topic: FORECAST_TOPIC,
    schema_name: msg::FORECAST_SCHEMA_NAME,
    schema: msg::FORECAST_SCHEMA,
};
/// The `/status` channel (recordings of `shipcast serve`).
pub const STATUS_CHANNEL: ChannelSpec = ChannelSpec {
    topic: STATUS_TOPIC,
    schema_name: msg::STATUS_SCHEMA_NAME,
    schema: msg::STATUS_SCHEMA,
};
/// The channels every voyage (except a daemon's recording) has.
pub const REQUIRED_CHANNELS: [&str; 2] = [SHIP_STATE_TOPIC, WAVE_FIELD_TOPIC];
/// Every channel this build knows.
pub const CHANNELS: [ChannelSpec; 4] = [
    SHIP_STATE_CHANNEL,
    WAVE_FIELD_CHANNEL,
    FORECAST_CHANNEL,
    STATUS_CHANNEL,
];

/// The `/wave_record` channel.
pub const WAVE_RECORD_CHANNEL: ChannelSpec = ChannelSpec {
    topic: WAVE_RECORD_TOPIC,
    schema_name: msg::WAVE_RECORD_SCHEMA_NAME,
    schema: msg::WAVE_RECORD_SCHEMA,
};
/// Channels this build knows (checks and reads) that a voyage may leave out.
pub const OPTIONAL_CHANNELS: [ChannelSpec; 1] = [WAVE_RECORD_CHANNEL];

/// The known channel (required or optional) of `topic`.
fn known_channel(topic: &str) -> Option<&'static ChannelSpec> {
    CHANNELS
        .iter()
        .chain(OPTIONAL_CHANNELS.iter())
        .find(|k| k.topic == topic)
}

/// MCAP schema encoding of every channel.
pub const SCHEMA_ENCODING: &str = "jsonschema";
/// MCAP message encoding of every channel.
pub const MESSAGE_ENCODING: &str = "json";

// ---------------------------------------------------------------------------------------------
// Metadata
// ---------------------------------------------------------------------------------------------

/// Where a voyage's data came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VoyageKind {
    /// Written by the simulator; `log_time` is data time.
    Simulated,
    /// Recorded live by the daemon; `log_time` may be receive time.
    Recorded,
    /// Recorded while replaying another voyage; `log_time` is data time.
    Replayed,
    /// Converted from other data (LAMP, CFD, model tests, full scale); `log_time` is data time.
    Converted,
}

impl VoyageKind {
    /// The name stored in the `shipcast` record (`simulated`, `recorded`, …).
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Simulated => "simulated",
            Self::Recorded => "recorded",
            Self::Replayed => "replayed",
            Self::Converted => "converted",
        }
    }

    fn parse(s: &str) -> Option<Self> {
        [
            Self::Simulated,
            Self::Recorded,
            Self::Replayed,
            Self::Converted,
        ]
        .into_iter()
        .find(|k| k.as_str() == s)
    }

    /// Whether `log_time` must equal the data time `t`.
    fn log_time_is_data_time(self) -> bool {
        self != Self::Recorded
    }
}

impl fmt::Display for VoyageKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// The scenario of a simulated voyage (metadata record `scenario`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ScenarioRecord {
    /// Scenario name (key `name`), e.g. `ck-135`.
    pub name: String,
    /// The scenario file's TOML text, as it was (key `toml`).
    pub toml: String,
    /// Seed of the run's random generator (key `seed`, decimal).
    pub seed: u64,
    /// Index of the run within the scenario (key `run`, decimal).
    pub run: u32,
}

/// What a voyage is: its kind, the scenario, and free-form metadata records.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct VoyageMetadata {
    /// Where the data came from.
    pub kind: VoyageKind,
    /// Version of shipcast that wrote the file (key `version` of record `shipcast`). The
    /// writer stores its own version whatever this says; the reader fills it from the file.
    pub writer_version: String,
    /// The scenario, for simulated voyages.
    pub scenario: Option<ScenarioRecord>,
    /// Other records by name, each a string map (e.g. `config`, `model`). The names
    /// `shipcast` and `scenario` are reserved.
    pub extra: BTreeMap<String, BTreeMap<String, String>>,
}

impl VoyageMetadata {
    /// Metadata of the given kind with no scenario and no extra records.
    pub fn new(kind: VoyageKind) -> Self {
        Self {
            kind,
            writer_version: env!("CARGO_PKG_VERSION").to_string(),
            scenario: None,
            extra: BTreeMap::new(),
        }
    }

    /// Metadata of a simulated voyage of `scenario`.
    pub fn simulated(scenario: ScenarioRecord) -> Self {
        Self {
            scenario: Some(scenario),
            ..Self::new(VoyageKind::Simulated)
        }
    }

    /// Adds (or replaces) a free-form record.
    pub fn with_record(
        mut self,
        name: impl Into<String>,
        record: BTreeMap<String, String>,
    ) -> Self {
        self.extra.insert(name.into(), record);
        self
    }

    fn records(&self) -> Vec<Metadata> {
        let mut out = vec![Metadata {
            name: SHIPCAST_RECORD.to_string(),
            metadata: BTreeMap::from([
                ("format".to_string(), FORMAT_VERSION.to_string()),
                ("version".to_string(), env!("CARGO_PKG_VERSION").to_string()),
                ("kind".to_string(), self.kind.as_str().to_string()),
            ]),
        }];
        if let Some(s) = &self.scenario {
            out.push(Metadata {
                name: SCENARIO_RECORD.to_string(),
                metadata: BTreeMap::from([
                    ("name".to_string(), s.name.clone()),
                    ("toml".to_string(), s.toml.clone()),
                    ("seed".to_string(), s.seed.to_string()),
                    ("run".to_string(), s.run.to_string()),
                ]),
            });
        }
        for (name, record) in &self.extra {
            out.push(Metadata {
                name: name.clone(),
                metadata: record.clone(),
            });
        }
        out
    }

    /// Builds the metadata from the records of a file.
    fn from_records(
        mut records: BTreeMap<String, BTreeMap<String, String>>,
    ) -> Result<Self, ReadErrorKind> {
        let bad = |record: &'static str, detail: String| ReadErrorKind::Metadata { record, detail };
        let mut shipcast = records
            .remove(SHIPCAST_RECORD)
            .ok_or(ReadErrorKind::NotShipcast)?;
        let take = |map: &mut BTreeMap<String, String>, rec: &'static str, key: &str| {
            map.remove(key)
                .ok_or_else(|| bad(rec, format!("key {key} is missing")))
        };
        let format = take(&mut shipcast, SHIPCAST_RECORD, "format")?;
        if format != FORMAT_VERSION.to_string() {
            return Err(bad(
                SHIPCAST_RECORD,
                format!("format {format:?} is not supported (this build reads {FORMAT_VERSION})"),
            ));
        }
        let writer_version = take(&mut shipcast, SHIPCAST_RECORD, "version")?;
        let kind_text = take(&mut shipcast, SHIPCAST_RECORD, "kind")?;
        let kind = VoyageKind::parse(&kind_text).ok_or_else(|| {
            bad(
                SHIPCAST_RECORD,
                format!(
                    "kind {kind_text:?} is unknown (simulated, recorded, replayed or converted)"
                ),
            )
        })?;
        if let Some(key) = shipcast.keys().next() {
            return Err(bad(SHIPCAST_RECORD, format!("key {key} is unknown")));
        }
        let scenario = match records.remove(SCENARIO_RECORD) {
            None => None,
            Some(mut s) => {
                let name = take(&mut s, SCENARIO_RECORD, "name")?;
                let toml = take(&mut s, SCENARIO_RECORD, "toml")?;
                let seed_text = take(&mut s, SCENARIO_RECORD, "seed")?;
                let run_text = take(&mut s, SCENARIO_RECORD, "run")?;
                let seed = seed_text.parse().map_err(|_| {
                    bad(
                        SCENARIO_RECORD,
                        format!("seed {seed_text:?} is not an unsigned integer"),
                    )
                })?;
                let run = run_text.parse().map_err(|_| {
                    bad(
                        SCENARIO_RECORD,
                        format!("run {run_text:?} is not an unsigned integer"),
                    )
                })?;
                if let Some(key) = s.keys().next() {
                    return Err(bad(SCENARIO_RECORD, format!("key {key} is unknown")));
                }
                Some(ScenarioRecord {
                    name,
                    toml,
                    seed,
                    run,
                })
            }
        };
        Ok(Self {
            kind,
            writer_version,
            scenario,
            extra: records,
        })
    }
}

// ---------------------------------------------------------------------------------------------
// Writing
// ---------------------------------------------------------------------------------------------

/// Writes a voyage.
///
/// Messages go into zstd chunks of about 1 MiB (uncompressed); [`VoyageWriter::finish`]
/// writes the last chunk and the summary (schemas, channels, statistics, chunk and metadata
/// indexes). A writer dropped without `finish` still finishes the file (the `mcap` writer
/// does it on drop), but any error is lost; a process killed while writing leaves the chunks
/// completed so far (call [`VoyageWriter::flush`] to complete one), which
/// [`ReadOptions::recover`] reads back.
pub struct VoyageWriter {
    path: PathBuf,
    mcap: mcap::Writer<BufWriter<File>>,
    channels: Vec<WriterChannel>,
}

struct WriterChannel {
    topic: &'static str,
    id: u16,
    messages: u64,
    last: Option<(u64, f64)>,
}

/// What [`VoyageWriter::finish`] wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct WriteSummary {
    /// The file.
    pub path: PathBuf,
    /// Messages per topic, in registration order.
    pub messages: Vec<(String, u64)>,
    /// Size of the file (bytes).
    pub bytes: u64,
}

impl VoyageWriter {
    /// Creates (or truncates) `path` and writes the metadata records.
    pub fn create(path: impl AsRef<Path>, metadata: &VoyageMetadata) -> Result<Self, WriteError> {
        let path = path.as_ref().to_path_buf();
        let fail = |kind| WriteError {
            path: path.clone(),
            kind,
        };
        for reserved in [SHIPCAST_RECORD, SCENARIO_RECORD] {
            if metadata.extra.contains_key(reserved) {
                return Err(fail(WriteErrorKind::ReservedRecord(reserved)));
            }
        }
        let file = File::create(&path).map_err(|e| fail(WriteErrorKind::Io(e)))?;
        let options = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            // Chunks are small (≈1 MiB); zstd worker threads would only contend on 2 cores.
            .compression_threads(0)
            .library(format!(
                "shipcast/{} {}",
                env!("CARGO_PKG_VERSION"),
                mcap::LIBRARY_IDENTIFIER
            ));
        let mut mcap = options
            .create(BufWriter::new(file))
            .map_err(|e| fail(WriteErrorKind::Mcap(e)))?;
        for record in metadata.records() {
            mcap.write_metadata(&record)
                .map_err(|e| fail(WriteErrorKind::Mcap(e)))?;
        }
        Ok(Self {
            path,
            mcap,
            channels: Vec::new(),
        })
    }

    /// The file being written.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Appends a `/ship_state` message (validated; `seq` must increase and `t` must not go
    /// back with respect to the previous ship state).
    pub fn write_ship_state(&mut self, state: &ShipStateJson) -> Result<(), WriteError> {
        state
            .validate()
            .map_err(|e| self.invalid(SHIP_STATE_TOPIC, state.seq, e))?;
        self.write_message(&SHIP_STATE_CHANNEL, state, state.seq, state.t)
    }

    /// Appends a `/wave_field` message (validated; ordered as for ship states). Write one at
    /// the start and one whenever the sea changes.
    pub fn write_wave_field(&mut self, field: &WaveFieldJson) -> Result<(), WriteError> {
        field
            .validate()
            .map_err(|e| self.invalid(WAVE_FIELD_TOPIC, field.seq, e))?;
        self.write_message(&WAVE_FIELD_CHANNEL, field, field.seq, field.t)
    }

    /// Appends a `/wave_record` batch (validated; ordered as for ship states).
    pub fn write_wave_record(&mut self, record: &WaveRecordJson) -> Result<(), WriteError> {
        record
            .validate()
            .map_err(|e| self.invalid(WAVE_RECORD_TOPIC, record.seq, e))?;
        self.write_message(&WAVE_RECORD_CHANNEL, record, record.seq, record.t)
    }

    /// Appends a `/forecast` message (validated; ordered as for ship states).
    pub fn write_forecast(&mut self, forecast: &ForecastJson) -> Result<(), WriteError> {
        forecast
            .validate()
            .map_err(|e| self.invalid(FORECAST_TOPIC, forecast.seq, e))?;
        self.write_message(&FORECAST_CHANNEL, forecast, forecast.seq, forecast.t)
    }

    /// Appends a `/status` message (validated; ordered as for ship states).
    pub fn write_status(&mut self, status: &StatusJson) -> Result<(), WriteError> {
        status
            .validate()
            .map_err(|e| self.invalid(STATUS_TOPIC, status.seq, e))?;
        self.write_message(&STATUS_CHANNEL, status, status.seq, status.t)
    }

    /// Size of the file on disk so far (bytes; completed and flushed chunks), for rotation
    /// by size.
    pub fn bytes_on_disk(&self) -> u64 {
        std::fs::metadata(&self.path).map_or(0, |m| m.len())
    }

    /// Completes the current chunk and flushes it to the file, so that what was written so
    /// far survives a crash. Costs compression ratio if called often.
    pub fn flush(&mut self) -> Result<(), WriteError> {
        self.mcap
            .flush()
            .map_err(|e| self.error(WriteErrorKind::Mcap(e)))
    }

    /// Writes the last chunk and the summary, and closes the file.
    pub fn finish(mut self) -> Result<WriteSummary, WriteError> {
        self.mcap
            .finish()
            .map_err(|e| self.error(WriteErrorKind::Mcap(e)))?;
        let messages = self
            .channels
            .iter()
            .map(|c| (c.topic.to_string(), c.messages))
            .collect();
        let path = self.path.clone();
        let fail = |kind| WriteError {
            path: path.clone(),
            kind,
        };
        let file = self
            .mcap
            .into_inner()
            .into_inner()
            .map_err(|e| fail(WriteErrorKind::Io(e.into_error())))?;
        let bytes = file
            .metadata()
            .map_err(|e| fail(WriteErrorKind::Io(e)))?
            .len();
        Ok(WriteSummary {
            path,
            messages,
            bytes,
        })
    }

    /// Serialises `message` to JSON and appends it to `spec`'s channel (registered on first
    /// use) with `log_time` = `t` in ns and `sequence` = the low 32 bits of `seq`. The one
    /// place every channel goes through.
    fn write_message<T: Serialize>(
        &mut self,
        spec: &'static ChannelSpec,
        message: &T,
        seq: u64,
        t: f64,
    ) -> Result<(), WriteError> {
        let log_time = t_to_ns(t).ok_or_else(|| {
            self.error(WriteErrorKind::TimeOutOfRange {
                topic: spec.topic,
                t,
            })
        })?;
        let index = self.channel(spec)?;
        let channel = &self.channels[index];
        if let Some((prev_seq, prev_t)) = channel.last {
            if seq <= prev_seq {
                return Err(self.error(WriteErrorKind::Order {
                    topic: spec.topic,
                    problem: MessageProblem::SeqNotIncreasing {
                        seq,
                        previous: prev_seq,
                    },
                }));
            }
            if t < prev_t {
                return Err(self.error(WriteErrorKind::Order {
                    topic: spec.topic,
                    problem: MessageProblem::TimeBackwards {
                        t,
                        previous: prev_t,
                    },
                }));
            }
        }
        let data = serde_json::to_vec(message)
            .map_err(|e| self.error(WriteErrorKind::Json(e.to_string())))?;
        let header = MessageHeader {
            channel_id: channel.id,
            sequence: seq as u32,
            log_time,
            publish_time: log_time,
        };
        self.mcap
            .write_to_known_channel(&header, &data)
            .map_err(|e| self.error(WriteErrorKind::Mcap(e)))?;
        let channel = &mut self.channels[index];
        channel.messages += 1;
        channel.last = Some((seq, t));
        Ok(())
    }

    /// Index into `self.channels` of `spec`'s channel, registering schema and channel first.
    fn channel(&mut self, spec: &'static ChannelSpec) -> Result<usize, WriteError> {
        if let Some(i) = self.channels.iter().position(|c| c.topic == spec.topic) {
            return Ok(i);
        }
        let schema_id = self
            .mcap
            .add_schema(spec.schema_name, SCHEMA_ENCODING, spec.schema.as_bytes())
            .map_err(|e| self.error(WriteErrorKind::Mcap(e)))?;
        let id = self
            .mcap
            .add_channel(schema_id, spec.topic, MESSAGE_ENCODING, &BTreeMap::new())
            .map_err(|e| self.error(WriteErrorKind::Mcap(e)))?;
        self.channels.push(WriterChannel {
            topic: spec.topic,
            id,
            messages: 0,
            last: None,
        });
        Ok(self.channels.len() - 1)
    }

    fn error(&self, kind: WriteErrorKind) -> WriteError {
        WriteError {
            path: self.path.clone(),
            kind,
        }
    }

    fn invalid(&self, topic: &'static str, seq: u64, error: ValidationError) -> WriteError {
        self.error(WriteErrorKind::Invalid { topic, seq, error })
    }
}

/// Data time (s) to MCAP log time (ns), `None` if negative, not finite or past u64.
pub fn t_to_ns(t: f64) -> Option<u64> {
    let ns = (t * 1e9).round();
    // u64::MAX as f64 rounds up to 2^64, which itself does not fit: compare with <.
    (t.is_finite() && ns >= 0.0 && ns < u64::MAX as f64).then_some(ns as u64)
}

/// A voyage could not be written.
#[derive(Debug, thiserror::Error)]
#[error("writing voyage {}: {kind}", path.display())]
pub struct WriteError {
    /// The file.
    pub path: PathBuf,
    /// What went wrong.
    pub kind: WriteErrorKind,
}

/// What went wrong writing a voyage.
#[derive(Debug, thiserror::Error)]
pub enum WriteErrorKind {
    #[error("{0}")]
    Io(std::io::Error),
    #[error("mcap: {0}")]
    Mcap(mcap::McapError),
    #[error("metadata record name {0:?} is reserved")]
    ReservedRecord(&'static str),
    #[error("channel {topic}: message seq {seq}: {error}")]
    Invalid {
        topic: &'static str,
        seq: u64,
        error: ValidationError,
    },
    #[error("channel {topic}: {problem}")]
    Order {
        topic: &'static str,
        problem: MessageProblem,
    },
    #[error("channel {topic}: t = {t} s does not fit MCAP log_time (0 to 584 years in ns)")]
    TimeOutOfRange { topic: &'static str, t: f64 },
    #[error("serialising JSON: {0}")]
    Json(String),
}

// ---------------------------------------------------------------------------------------------
// Reading
// ---------------------------------------------------------------------------------------------

/// How [`Voyage::read_with`] treats a damaged file.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ReadOptions {
    /// On a truncated or corrupt container (not on bad messages), keep what was read before
    /// the damage and describe it in [`Voyage::damage`] instead of failing.
    pub recover: bool,
}

/// A voyage read back: metadata and the messages of the known channels, in file order (which
/// the reader checks is time order per channel).
#[derive(Debug, Clone, PartialEq)]
pub struct Voyage {
    /// The file it came from.
    pub path: PathBuf,
    /// What the voyage is.
    pub metadata: VoyageMetadata,
    /// `/ship_state` messages, time ascending.
    pub ship_states: Vec<ShipStateJson>,
    /// `/wave_field` messages, time ascending.
    pub wave_fields: Vec<WaveFieldJson>,
    /// `/forecast` messages (recordings of `shipcast serve`), time ascending.
    pub forecasts: Vec<ForecastJson>,
    /// `/status` messages (recordings of `shipcast serve`), time ascending.
    pub statuses: Vec<StatusJson>,
    /// `/wave_record` batches, time ascending (empty when the voyage has no wave sensor).
    pub wave_records: Vec<WaveRecordJson>,
    /// Every channel in the file (known or not) with its message count, in channel-id order.
    pub channels: Vec<ChannelInfo>,
    /// With [`ReadOptions::recover`]: where and why reading stopped early, if it did.
    pub damage: Option<String>,
}

/// One channel of a voyage as found in the file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ChannelInfo {
    /// MCAP topic.
    pub topic: String,
    /// Schema name (empty when the channel has none).
    pub schema_name: String,
    /// Schema encoding (`jsonschema` for shipcast channels).
    pub schema_encoding: String,
    /// Message encoding (`json` for shipcast channels).
    pub message_encoding: String,
    /// Messages read.
    pub messages: u64,
    /// First and last `log_time` (ns), if any message.
    pub log_time_range: Option<(u64, u64)>,
}

impl Voyage {
    /// Reads the voyage at `path`; any damage or bad message is an error.
    pub fn read(path: impl AsRef<Path>) -> Result<Self, ReadError> {
        Self::read_with(path, ReadOptions::default())
    }

    /// Reads the voyage at `path` with `options`.
    pub fn read_with(path: impl AsRef<Path>, options: ReadOptions) -> Result<Self, ReadError> {
        let path = path.as_ref();
        let file = File::open(path).map_err(|e| ReadError {
            path: path.to_path_buf(),
            kind: Box::new(ReadErrorKind::Io(e)),
        })?;
        let len = file.metadata().ok().map(|m| m.len());
        Self::from_reader(path, file, len, options)
    }

    /// Reads a voyage from `source` (e.g. bytes in memory); `path` only labels errors and
    /// `len` (bytes, if known) makes them more precise.
    pub fn from_reader(
        path: impl AsRef<Path>,
        source: impl Read,
        len: Option<u64>,
        options: ReadOptions,
    ) -> Result<Self, ReadError> {
        let path = path.as_ref().to_path_buf();
        read_voyage(source, len, options).map_or_else(
            |kind| {
                Err(ReadError {
                    path: path.clone(),
                    kind: Box::new(kind),
                })
            },
            |parts| {
                Ok(Voyage {
                    path: path.clone(),
                    metadata: parts.metadata,
                    ship_states: parts.ship_states,
                    wave_fields: parts.wave_fields,
                    forecasts: parts.forecasts,
                    statuses: parts.statuses,
                    wave_records: parts.wave_records,
                    channels: parts.channels,
                    damage: parts.damage,
                })
            },
        )
    }

    /// The wave field in effect at data time `t` (s): the last one with `t_field ≤ t`, `None`
    /// before the first.
    pub fn wave_field_at(&self, t: f64) -> Option<&WaveFieldJson> {
        let n = self.wave_fields.partition_point(|w| w.t <= t);
        n.checked_sub(1).map(|i| &self.wave_fields[i])
    }

    /// Data time span of `/ship_state` (s): `(first t, last t)`, `None` if there is none.
    pub fn time_range(&self) -> Option<(f64, f64)> {
        Some((self.ship_states.first()?.t, self.ship_states.last()?.t))
    }

    /// Figures for `shipcast inspect`: channels with counts, duration and per-DoF statistics.
    pub fn stats(&self) -> VoyageStats {
        let mut acc = [Welford::default(); 13];
        for s in &self.ship_states {
            for (a, x) in acc.iter_mut().zip(s.dofs()) {
                a.push(x);
            }
        }
        let (start, end) = self.time_range().unwrap_or((f64::NAN, f64::NAN));
        VoyageStats {
            channels: self
                .channels
                .iter()
                .map(|c| (c.topic.clone(), c.messages))
                .collect(),
            start,
            end,
            duration: end - start,
            dofs: SHIP_STATE_DOFS
                .iter()
                .zip(SHIP_STATE_DOF_UNITS)
                .zip(acc)
                .map(|((name, unit), a)| a.finish(name, unit))
                .collect(),
        }
    }
}

/// Summary figures of a voyage ([`Voyage::stats`]); formatting is the CLI's.
#[derive(Debug, Clone, PartialEq)]
pub struct VoyageStats {
    /// Every channel's topic and message count.
    pub channels: Vec<(String, u64)>,
    /// First `/ship_state` time (s).
    pub start: f64,
    /// Last `/ship_state` time (s).
    pub end: f64,
    /// `end − start` (s).
    pub duration: f64,
    /// One entry per DoF in [`SHIP_STATE_DOFS`] order (x, y, z, roll, …, r, rudder).
    pub dofs: Vec<DofStats>,
}

/// Statistics of one degree of freedom over the `/ship_state` messages (NaN when there are
/// none). `std` is the population standard deviation (divides by n).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DofStats {
    /// Field name (`roll`).
    pub name: &'static str,
    /// SI unit (`rad`).
    pub unit: &'static str,
    pub min: f64,
    pub max: f64,
    pub mean: f64,
    pub std: f64,
}

/// Running mean and variance (Welford), min and max.
#[derive(Debug, Clone, Copy)]
struct Welford {
    n: u64,
    mean: f64,
    m2: f64,
    min: f64,
    max: f64,
}

impl Default for Welford {
    fn default() -> Self {
        Self {
            n: 0,
            mean: 0.0,
            m2: 0.0,
            min: f64::INFINITY,
            max: f64::NEG_INFINITY,
        }
    }
}

impl Welford {
    fn push(&mut self, x: f64) {
        self.n += 1;
        let d = x - self.mean;
        self.mean += d / self.n as f64;
        self.m2 += d * (x - self.mean);
        self.min = self.min.min(x);
        self.max = self.max.max(x);
    }

    fn finish(self, name: &'static str, unit: &'static str) -> DofStats {
        if self.n == 0 {
            return DofStats {
                name,
                unit,
                min: f64::NAN,
                max: f64::NAN,
                mean: f64::NAN,
                std: f64::NAN,
            };
        }
        DofStats {
            name,
            unit,
            min: self.min,
            max: self.max,
            mean: self.mean,
            std: (self.m2 / self.n as f64).max(0.0).sqrt(),
        }
    }
}

/// A voyage could not be read.
#[derive(Debug, thiserror::Error)]
#[error("reading voyage {}: {kind}", path.display())]
pub struct ReadError {
    /// The file.
    pub path: PathBuf,
    /// What went wrong (boxed: keeps `Result<_, ReadError>` small).
    pub kind: Box<ReadErrorKind>,
}

/// What went wrong reading a voyage.
#[derive(Debug, thiserror::Error)]
pub enum ReadErrorKind {
    #[error("{0}")]
    Io(std::io::Error),
    #[error("not an MCAP file (bad magic)")]
    NotMcap,
    /// The file ends inside a record (a writer that crashed, a copy cut short).
    #[error("file ends inside a record after {at} bytes (truncated?); {read}")]
    Truncated {
        /// Bytes read (the file's length).
        at: u64,
        read: ReadSoFar,
    },
    /// The container is damaged (bad CRC, bad length, bad compression stream, …).
    #[error("corrupt near byte {at}{}: {detail}; {read}", of_len(*.len))]
    Corrupt {
        /// Bytes read when the damage was found (it lies shortly before).
        at: u64,
        len: Option<u64>,
        detail: String,
        read: ReadSoFar,
    },
    #[error("no metadata record \"shipcast\": not a shipcast voyage")]
    NotShipcast,
    #[error("metadata record {record}: {detail}")]
    Metadata {
        record: &'static str,
        detail: String,
    },
    #[error("metadata record {0:?} appears twice")]
    DuplicateRecord(String),
    #[error("channel {0} appears twice")]
    DuplicateChannel(String),
    #[error("channel {0} is missing (a voyage needs /ship_state and /wave_field)")]
    MissingChannel(&'static str),
    #[error("channel {0} has no messages")]
    EmptyChannel(&'static str),
    #[error(
        "channel {topic}: schema {schema_name:?} ({schema_encoding}) with {message_encoding} \
         messages; this build reads schema {expected:?} (jsonschema) with json messages"
    )]
    UnknownSchema {
        topic: &'static str,
        schema_name: String,
        schema_encoding: String,
        message_encoding: String,
        expected: &'static str,
    },
    #[error("channel {topic}: message {index}: {problem}")]
    Message {
        topic: &'static str,
        /// Index of the message within its channel, from 0.
        index: u64,
        problem: MessageProblem,
    },
    #[error(
        "channel {topic}: the summary counts {summary} messages but the data section holds {read}"
    )]
    SummaryMismatch {
        topic: String,
        summary: u64,
        read: u64,
    },
}

fn of_len(len: Option<u64>) -> String {
    len.map(|l| format!(" of {l}")).unwrap_or_default()
}

/// How far reading got before it stopped (part of truncation and corruption errors).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ReadSoFar {
    /// Messages read on every channel.
    pub messages: u64,
    /// Largest data time (s) of a `/ship_state` message read.
    pub last_ship_state_t: Option<f64>,
}

impl fmt::Display for ReadSoFar {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} complete messages before it", self.messages)?;
        if let Some(t) = self.last_ship_state_t {
            write!(f, ", /ship_state up to t = {t} s")?;
        }
        Ok(())
    }
}

/// What is wrong with one message.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MessageProblem {
    #[error("not a valid {schema} JSON message: {detail}")]
    Json {
        schema: &'static str,
        detail: String,
    },
    #[error(transparent)]
    Invalid(#[from] ValidationError),
    #[error("t = {t} s is before the previous message's t = {previous} s (time goes backwards)")]
    TimeBackwards { t: f64, previous: f64 },
    #[error("seq {seq} does not increase (previous {previous}): duplicate or out of order")]
    SeqNotIncreasing { seq: u64, previous: u64 },
    #[error("log_time {log_time} ns does not match t = {t} s")]
    LogTime { log_time: u64, t: f64 },
}

/// What [`read_voyage`] collects.
struct Parts {
    metadata: VoyageMetadata,
    ship_states: Vec<ShipStateJson>,
    wave_fields: Vec<WaveFieldJson>,
    forecasts: Vec<ForecastJson>,
    statuses: Vec<StatusJson>,
    wave_records: Vec<WaveRecordJson>,
    channels: Vec<ChannelInfo>,
    damage: Option<String>,
}

/// A channel seen while reading.
struct ReadChannel {
    id: u16,
    info: ChannelInfo,
    /// Which known channel it is, if any ([`CHANNELS`] or [`OPTIONAL_CHANNELS`]).
    known: Option<&'static ChannelSpec>,
    last: Option<(u64, f64)>,
    /// First message whose log_time is not its t: (index, log_time, t).
    log_time_mismatch: Option<(u64, u64, f64)>,
}

#[derive(Default)]
struct Reader {
    schemas: BTreeMap<u16, (String, String)>,
    channels: Vec<ReadChannel>,
    metadata: BTreeMap<String, BTreeMap<String, String>>,
    ship_states: Vec<ShipStateJson>,
    wave_fields: Vec<WaveFieldJson>,
    forecasts: Vec<ForecastJson>,
    statuses: Vec<StatusJson>,
    wave_records: Vec<WaveRecordJson>,
    summary_counts: Option<BTreeMap<u16, u64>>,
    messages: u64,
}

impl Reader {
    fn so_far(&self) -> ReadSoFar {
        ReadSoFar {
            messages: self.messages,
            last_ship_state_t: self.ship_states.last().map(|s| s.t),
        }
    }

    /// Handles one record of the file (records inside chunks come one by one).
    fn record(&mut self, record: Record<'_>) -> Result<(), Damage> {
        match record {
            Record::Schema { header, .. } => {
                let entry = (header.name, header.encoding);
                match self.schemas.get(&header.id) {
                    Some(existing) if *existing != entry => {
                        return Err(Damage::Corrupt(format!(
                            "schema id {} is defined twice differently",
                            header.id
                        )));
                    }
                    Some(_) => {}
                    None => {
                        self.schemas.insert(header.id, entry);
                    }
                }
            }
            Record::Channel(c) => self.channel(c)?,
            Record::Message { header, data } => self.message(header, &data)?,
            Record::Metadata(m) => {
                if self.metadata.contains_key(&m.name) {
                    return Err(Damage::Content(ReadErrorKind::DuplicateRecord(m.name)));
                }
                self.metadata.insert(m.name, m.metadata);
            }
            Record::Statistics(s) => self.summary_counts = Some(s.channel_message_counts),
            _ => {}
        }
        Ok(())
    }

    fn channel(&mut self, c: mcap::records::Channel) -> Result<(), Damage> {
        if let Some(existing) = self.channels.iter().find(|x| x.id == c.id) {
            // The summary repeats every channel; a repeat must match.
            if existing.info.topic != c.topic
                || existing.info.message_encoding != c.message_encoding
            {
                return Err(Damage::Corrupt(format!(
                    "channel id {} is defined twice differently",
                    c.id
                )));
            }
            return Ok(());
        }
        if self.channels.iter().any(|x| x.info.topic == c.topic) {
            return Err(Damage::Content(ReadErrorKind::DuplicateChannel(c.topic)));
        }
        let (schema_name, schema_encoding) = if c.schema_id == 0 {
            (String::new(), String::new())
        } else {
            self.schemas.get(&c.schema_id).cloned().ok_or_else(|| {
                Damage::Corrupt(format!(
                    "channel {} refers to schema id {} that was not defined before it",
                    c.topic, c.schema_id
                ))
            })?
        };
        let known = known_channel(&c.topic);
        if let Some(spec) = known
            && (schema_name != spec.schema_name
                || schema_encoding != SCHEMA_ENCODING
                || c.message_encoding != MESSAGE_ENCODING)
        {
            return Err(Damage::Content(ReadErrorKind::UnknownSchema {
                topic: spec.topic,
                schema_name,
                schema_encoding,
                message_encoding: c.message_encoding,
                expected: spec.schema_name,
            }));
        }
        self.channels.push(ReadChannel {
            id: c.id,
            info: ChannelInfo {
                topic: c.topic,
                schema_name,
                schema_encoding,
                message_encoding: c.message_encoding,
                messages: 0,
                log_time_range: None,
            },
            known,
            last: None,
            log_time_mismatch: None,
        });
        Ok(())
    }

    fn message(&mut self, header: MessageHeader, data: &[u8]) -> Result<(), Damage> {
        let channel = self
            .channels
            .iter_mut()
            .find(|c| c.id == header.channel_id)
            .ok_or_else(|| {
                Damage::Corrupt(format!(
                    "a message refers to channel id {} that was not defined before it",
                    header.channel_id
                ))
            })?;
        let index = channel.info.messages;
        channel.info.messages += 1;
        channel.info.log_time_range = Some(match channel.info.log_time_range {
            None => (header.log_time, header.log_time),
            Some((a, b)) => (a.min(header.log_time), b.max(header.log_time)),
        });
        self.messages += 1;
        let Some(spec) = channel.known else {
            return Ok(());
        };
        let fail = |problem| {
            Damage::Content(ReadErrorKind::Message {
                topic: spec.topic,
                index,
                problem,
            })
        };
        let (seq, t) = match spec.topic {
            SHIP_STATE_TOPIC => {
                let s: ShipStateJson = parse_json(spec, data).map_err(fail)?;
                s.validate().map_err(|e| fail(e.into()))?;
                self.ship_states.push(s);
                (s.seq, s.t)
            }
            WAVE_FIELD_TOPIC => {
                let w: WaveFieldJson = parse_json(spec, data).map_err(fail)?;
                w.validate().map_err(|e| fail(e.into()))?;
                let key = (w.seq, w.t);
                self.wave_fields.push(w);
                key
            }
            FORECAST_TOPIC => {
                let f: ForecastJson = parse_json(spec, data).map_err(fail)?;
                f.validate().map_err(|e| fail(e.into()))?;
                let key = (f.seq, f.t);
                self.forecasts.push(f);
                key
            }
            WAVE_RECORD_TOPIC => {
                let w: WaveRecordJson = parse_json(spec, data).map_err(fail)?;
                w.validate().map_err(|e| fail(e.into()))?;
                let key = (w.seq, w.t);
                self.wave_records.push(w);
                key
            }
            _ => {
                let s: StatusJson = parse_json(spec, data).map_err(fail)?;
                s.validate().map_err(|e| fail(e.into()))?;
                let key = (s.seq, s.t);
                self.statuses.push(s);
                key
            }
        };
        if let Some((prev_seq, prev_t)) = channel.last {
            if seq <= prev_seq {
                return Err(fail(MessageProblem::SeqNotIncreasing {
                    seq,
                    previous: prev_seq,
                }));
            }
            if t < prev_t {
                return Err(fail(MessageProblem::TimeBackwards {
                    t,
                    previous: prev_t,
                }));
            }
        }
        channel.last = Some((seq, t));
        let expected = t_to_ns(t).unwrap_or(u64::MAX);
        if channel.log_time_mismatch.is_none()
            && expected.abs_diff(header.log_time) > LOG_TIME_TOLERANCE_NS
        {
            channel.log_time_mismatch = Some((index, header.log_time, t));
        }
        Ok(())
    }

    /// Checks that need the whole file: metadata, required channels, log times, summary.
    fn finish(self, damage: Option<String>) -> Result<Parts, ReadErrorKind> {
        let metadata = VoyageMetadata::from_records(self.metadata)?;
        for spec in CHANNELS.iter().chain(OPTIONAL_CHANNELS.iter()) {
            // Voyages need their inputs; the daemon's outputs are optional, and a recording
            // holds what the daemon accepted (possibly no wave field yet).
            let required =
                REQUIRED_CHANNELS.contains(&spec.topic) && metadata.kind != VoyageKind::Recorded;
            let Some(channel) = self.channels.iter().find(|c| c.info.topic == spec.topic) else {
                if required {
                    return Err(ReadErrorKind::MissingChannel(spec.topic));
                }
                continue;
            };
            if channel.info.messages == 0 && required {
                return Err(ReadErrorKind::EmptyChannel(spec.topic));
            }
            if let Some((index, log_time, t)) = channel.log_time_mismatch
                && metadata.kind.log_time_is_data_time()
            {
                return Err(ReadErrorKind::Message {
                    topic: spec.topic,
                    index,
                    problem: MessageProblem::LogTime { log_time, t },
                });
            }
        }
        if damage.is_none()
            && let Some(counts) = &self.summary_counts
        {
            for c in &self.channels {
                let summary = counts.get(&c.id).copied().unwrap_or(0);
                if summary != c.info.messages {
                    return Err(ReadErrorKind::SummaryMismatch {
                        topic: c.info.topic.clone(),
                        summary,
                        read: c.info.messages,
                    });
                }
            }
        }
        let mut channels: Vec<_> = self.channels.into_iter().map(|c| (c.id, c.info)).collect();
        channels.sort_by_key(|(id, _)| *id);
        Ok(Parts {
            metadata,
            ship_states: self.ship_states,
            wave_fields: self.wave_fields,
            forecasts: self.forecasts,
            statuses: self.statuses,
            wave_records: self.wave_records,
            channels: channels.into_iter().map(|(_, info)| info).collect(),
            damage,
        })
    }
}

/// Why [`Reader::record`] stopped.
enum Damage {
    /// A content error: fatal in every mode.
    Content(ReadErrorKind),
    /// The container is inconsistent (recoverable).
    Corrupt(String),
}

fn parse_json<T: DeserializeOwned>(spec: &ChannelSpec, data: &[u8]) -> Result<T, MessageProblem> {
    serde_json::from_slice(data).map_err(|e| MessageProblem::Json {
        schema: spec.schema_name,
        detail: e.to_string(),
    })
}

/// Reads the file front to back through mcap's linear reader (no summary needed), checking
/// every CRC, and hands each record to a [`Reader`].
fn read_voyage(
    mut source: impl Read,
    len: Option<u64>,
    options: ReadOptions,
) -> Result<Parts, ReadErrorKind> {
    let mut linear = LinearReader::new_with_options(
        LinearReaderOptions::default()
            .with_validate_chunk_crcs(true)
            .with_validate_data_section_crc(true)
            .with_validate_summary_section_crc(true)
            .with_check_finishes_after_end_magic(true)
            .with_record_length_limit(MAX_RECORD_BYTES),
    );
    let mut reader = Reader::default();
    let mut at: u64 = 0;
    let mut damage: Option<ReadErrorKind> = None;
    while let Some(event) = linear.next_event() {
        match event {
            Ok(LinearReadEvent::ReadRequest(n)) => {
                let buf = linear.insert(n);
                let got = loop {
                    match source.read(buf) {
                        Ok(got) => break got,
                        Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                        Err(e) => return Err(ReadErrorKind::Io(e)),
                    }
                };
                linear.notify_read(got);
                at += got as u64;
            }
            Ok(LinearReadEvent::Record { opcode, data }) => {
                let outcome = match mcap::parse_record(opcode, data) {
                    Ok(record) => reader.record(record),
                    Err(e) => Err(Damage::Corrupt(e.to_string())),
                };
                match outcome {
                    Ok(()) => {}
                    Err(Damage::Content(kind)) => return Err(kind),
                    Err(Damage::Corrupt(detail)) => {
                        damage = Some(ReadErrorKind::Corrupt {
                            at,
                            len,
                            detail,
                            read: reader.so_far(),
                        });
                        break;
                    }
                }
            }
            Err(mcap::McapError::BadMagic) if at <= 8 => return Err(ReadErrorKind::NotMcap),
            Err(mcap::McapError::UnexpectedEof) => {
                damage = Some(ReadErrorKind::Truncated {
                    at,
                    read: reader.so_far(),
                });
                break;
            }
            Err(e) => {
                damage = Some(ReadErrorKind::Corrupt {
                    at,
                    len,
                    detail: e.to_string(),
                    read: reader.so_far(),
                });
                break;
            }
        }
    }
    match damage {
        // Shorter than the magic: an empty or foreign file, not a damaged voyage.
        Some(ReadErrorKind::Truncated { at, .. }) if at < 8 => Err(ReadErrorKind::NotMcap),
        Some(kind) if !options.recover => Err(kind),
        damage => reader.finish(damage.map(|d| d.to_string())),
    }
}

// ---------------------------------------------------------------------------------------------
// Recovery
// ---------------------------------------------------------------------------------------------

/// What [`recover`] kept.
#[derive(Debug, Clone, PartialEq)]
pub struct Recovered {
    /// The complete file written.
    pub output: PathBuf,
    /// Messages kept per known channel, in [`CHANNELS`] then [`OPTIONAL_CHANNELS`] order.
    pub messages: Vec<(String, u64)>,
    /// Data time of the last message kept (s), if any.
    pub last_t: Option<f64>,
    /// Where and why the input stopped being readable; `None` if it was complete.
    pub damage: Option<String>,
    /// Messages on channels this build does not know (not kept).
    pub unknown_messages: u64,
}

impl Recovered {
    /// Messages kept on every channel.
    pub fn total(&self) -> u64 {
        self.messages.iter().map(|(_, n)| n).sum()
    }
}

impl fmt::Display for Recovered {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}: kept {} messages (",
            self.output.display(),
            self.total()
        )?;
        let parts: Vec<String> = self
            .messages
            .iter()
            .filter(|(_, n)| *n > 0)
            .map(|(t, n)| format!("{t} {n}"))
            .collect();
        write!(f, "{})", parts.join(", "))?;
        if let Some(t) = self.last_t {
            write!(f, " up to t = {t} s")?;
        }
        match &self.damage {
            Some(d) => write!(f, "; the input stopped there: {d}")?,
            None => write!(f, "; the input was complete")?,
        }
        if self.unknown_messages > 0 {
            write!(
                f,
                "; {} messages on unknown channels not kept",
                self.unknown_messages
            )?;
        }
        Ok(())
    }
}

/// Why [`recover`] failed.
#[derive(Debug, thiserror::Error)]
pub enum RecoverError {
    /// Nothing readable: not MCAP, not a shipcast voyage, its metadata lost, a bad message.
    #[error(transparent)]
    Read(#[from] ReadError),
    /// The output could not be written.
    #[error(transparent)]
    Write(#[from] WriteError),
    /// The output would overwrite the input.
    #[error("{0}: the output must be another file than the input")]
    SameFile(PathBuf),
}

/// Writes a complete voyage at `output` (its summary, indexes and end magic) with every
/// message of `input` up to the last complete record, as `mcap recover` does for a file left
/// unfinished by `kill -9`, a power cut or a full disk. Messages are written in data-time order
/// (at equal times: wave field, wave record, ship state, forecast, status, as the daemon
/// records them) with the input's metadata. Fails if nothing can be kept (see
/// [`RecoverError`]); the input is never modified.
pub fn recover(input: &Path, output: &Path) -> Result<Recovered, RecoverError> {
    let same = std::fs::canonicalize(input)
        .ok()
        .is_some_and(|a| std::fs::canonicalize(output).ok().is_some_and(|b| a == b));
    if same || input == output {
        return Err(RecoverError::SameFile(output.to_path_buf()));
    }
    let v = Voyage::read_with(input, ReadOptions { recover: true })?;
    let known: u64 = [
        v.ship_states.len(),
        v.wave_fields.len(),
        v.forecasts.len(),
        v.statuses.len(),
        v.wave_records.len(),
    ]
    .iter()
    .map(|n| *n as u64)
    .sum();
    let unknown_messages = v
        .channels
        .iter()
        .map(|c| c.messages)
        .sum::<u64>()
        .saturating_sub(known);
    // One merged, time-ordered stream: (t, rank at equal t, channel, index).
    let mut order: Vec<(f64, u8, usize)> = Vec::with_capacity(known as usize);
    order.extend(v.wave_fields.iter().enumerate().map(|(i, m)| (m.t, 0, i)));
    order.extend(v.wave_records.iter().enumerate().map(|(i, m)| (m.t, 1, i)));
    order.extend(v.ship_states.iter().enumerate().map(|(i, m)| (m.t, 2, i)));
    order.extend(v.forecasts.iter().enumerate().map(|(i, m)| (m.t, 3, i)));
    order.extend(v.statuses.iter().enumerate().map(|(i, m)| (m.t, 4, i)));
    order.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
    let mut w = VoyageWriter::create(output, &v.metadata)?;
    for (_, rank, i) in &order {
        match rank {
            0 => w.write_wave_field(&v.wave_fields[*i])?,
            1 => w.write_wave_record(&v.wave_records[*i])?,
            2 => w.write_ship_state(&v.ship_states[*i])?,
            3 => w.write_forecast(&v.forecasts[*i])?,
            _ => w.write_status(&v.statuses[*i])?,
        }
    }
    w.finish()?;
    let messages = vec![
        (SHIP_STATE_TOPIC.to_owned(), v.ship_states.len() as u64),
        (WAVE_FIELD_TOPIC.to_owned(), v.wave_fields.len() as u64),
        (FORECAST_TOPIC.to_owned(), v.forecasts.len() as u64),
        (STATUS_TOPIC.to_owned(), v.statuses.len() as u64),
        (WAVE_RECORD_TOPIC.to_owned(), v.wave_records.len() as u64),
    ];
    Ok(Recovered {
        output: output.to_path_buf(),
        messages,
        last_t: order.last().map(|(t, _, _)| *t),
        damage: v.damage,
        unknown_messages,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msg::{DepthJson, ShipState, WaveComponentJson, WaveField, validity};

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
        assert!(e.ends_with("channel /ship_state: seq 3 does not increase (previous 3): duplicate or out of order"), "{e}");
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
}
