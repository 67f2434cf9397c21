//! Reading a voyage back ([`Voyage::read`]): front to back without needing the summary, errors
//! that say what failed and where, torn files read up to their last complete record with
//! [`ReadOptions::recover`], and the statistics `shipcast inspect` prints ([`Voyage::stats`]).

use mcap::records::{MessageHeader, Record};
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};
use serde::de::DeserializeOwned;
use std::collections::BTreeMap;
use std::fmt;
use std::fs::File;
use std::io::Read;
use std::path::{Path, PathBuf};

use shipcast_core::waves::radar::Sweep;
use shipcast_msg::{
    ForecastJson, OperabilityJson, SHIP_STATE_DOF_UNITS, SHIP_STATE_DOFS, ShipStateJson,
    StatusJson, ValidationError, WaveFieldJson, WaveRecordJson, WaveScanJson,
};

use super::*;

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
    /// `/operability` messages (recordings of `shipcast serve`: one per forecast), time
    /// ascending.
    pub operabilities: Vec<OperabilityJson>,
    /// `/wave_record` batches, time ascending (empty when the voyage has no wave sensor).
    pub wave_records: Vec<WaveRecordJson>,
    /// `/wave_scan` messages (sectors of radar rotations), time ascending (empty when the
    /// voyage has no wave radar).
    pub wave_scans: Vec<WaveScanJson>,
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
                    operabilities: parts.operabilities,
                    wave_records: parts.wave_records,
                    wave_scans: parts.wave_scans,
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

    /// The radar rotations of `/wave_scan`, reassembled from their sectors
    /// ([`SweepAssembler`]), in time order.
    pub fn sweeps(&self) -> Vec<Sweep> {
        let mut asm = shipcast_core::waves::wire::SweepAssembler::new();
        let mut out: Vec<Sweep> = self.wave_scans.iter().flat_map(|s| asm.push(s)).collect();
        out.extend(asm.finish());
        out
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
pub(super) struct Welford {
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
    pub(super) fn push(&mut self, x: f64) {
        self.n += 1;
        let d = x - self.mean;
        self.mean += d / self.n as f64;
        self.m2 += d * (x - self.mean);
        self.min = self.min.min(x);
        self.max = self.max.max(x);
    }

    pub(super) fn finish(self, name: &'static str, unit: &'static str) -> DofStats {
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

pub(super) fn of_len(len: Option<u64>) -> String {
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
pub(super) struct Parts {
    metadata: VoyageMetadata,
    ship_states: Vec<ShipStateJson>,
    wave_fields: Vec<WaveFieldJson>,
    forecasts: Vec<ForecastJson>,
    statuses: Vec<StatusJson>,
    operabilities: Vec<OperabilityJson>,
    wave_records: Vec<WaveRecordJson>,
    wave_scans: Vec<WaveScanJson>,
    channels: Vec<ChannelInfo>,
    damage: Option<String>,
}

/// A channel seen while reading.
pub(super) struct ReadChannel {
    id: u16,
    info: ChannelInfo,
    /// Which known channel it is, if any ([`CHANNELS`] or [`OPTIONAL_CHANNELS`]).
    known: Option<&'static ChannelSpec>,
    last: Option<(u64, f64)>,
    /// First message whose log_time is not its t: (index, log_time, t).
    log_time_mismatch: Option<(u64, u64, f64)>,
}

#[derive(Default)]
pub(super) struct Reader {
    schemas: BTreeMap<u16, (String, String)>,
    channels: Vec<ReadChannel>,
    metadata: BTreeMap<String, BTreeMap<String, String>>,
    ship_states: Vec<ShipStateJson>,
    wave_fields: Vec<WaveFieldJson>,
    forecasts: Vec<ForecastJson>,
    statuses: Vec<StatusJson>,
    operabilities: Vec<OperabilityJson>,
    wave_records: Vec<WaveRecordJson>,
    wave_scans: Vec<WaveScanJson>,
    summary_counts: Option<BTreeMap<u16, u64>>,
    messages: u64,
}

impl Reader {
    pub(super) fn so_far(&self) -> ReadSoFar {
        ReadSoFar {
            messages: self.messages,
            last_ship_state_t: self.ship_states.last().map(|s| s.t),
        }
    }

    /// Handles one record of the file (records inside chunks come one by one).
    pub(super) fn record(&mut self, record: Record<'_>) -> Result<(), Damage> {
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

    pub(super) fn channel(&mut self, c: mcap::records::Channel) -> Result<(), Damage> {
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

    pub(super) fn message(&mut self, header: MessageHeader, data: &[u8]) -> Result<(), Damage> {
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
            SHIP_STATE_TOPIC => take(spec, data, &mut self.ship_states),
            WAVE_FIELD_TOPIC => take(spec, data, &mut self.wave_fields),
            FORECAST_TOPIC => take(spec, data, &mut self.forecasts),
            OPERABILITY_TOPIC => take(spec, data, &mut self.operabilities),
            WAVE_RECORD_TOPIC => take(spec, data, &mut self.wave_records),
            WAVE_SCAN_TOPIC => take(spec, data, &mut self.wave_scans),
            _ => take(spec, data, &mut self.statuses),
        }
        .map_err(fail)?;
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
    pub(super) fn finish(self, damage: Option<String>) -> Result<Parts, ReadErrorKind> {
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
            operabilities: self.operabilities,
            wave_records: self.wave_records,
            wave_scans: self.wave_scans,
            channels: channels.into_iter().map(|(_, info)| info).collect(),
            damage,
        })
    }
}

/// Why [`Reader::record`] stopped.
pub(super) enum Damage {
    /// A content error: fatal in every mode.
    Content(ReadErrorKind),
    /// The container is inconsistent (recoverable).
    Corrupt(String),
}

/// A channel's JSON message as the reader takes it: checked, and stamped with its sequence
/// number and data time.
trait Message: DeserializeOwned {
    fn check(&self) -> Result<(), ValidationError>;
    fn key(&self) -> (u64, f64);
}

macro_rules! message {
    ($($t:ty),*) => {$(
        impl Message for $t {
            fn check(&self) -> Result<(), ValidationError> {
                self.validate()
            }
            fn key(&self) -> (u64, f64) {
                (self.seq, self.t)
            }
        }
    )*};
}

message!(
    ShipStateJson,
    WaveFieldJson,
    ForecastJson,
    OperabilityJson,
    WaveRecordJson,
    WaveScanJson,
    StatusJson
);

/// Parses and checks one message of `spec`'s channel into `into`: its `(seq, t)`.
fn take<T: Message>(
    spec: &ChannelSpec,
    data: &[u8],
    into: &mut Vec<T>,
) -> Result<(u64, f64), MessageProblem> {
    let m: T = parse_json(spec, data)?;
    m.check()?;
    let key = m.key();
    into.push(m);
    Ok(key)
}

pub(super) fn parse_json<T: DeserializeOwned>(
    spec: &ChannelSpec,
    data: &[u8],
) -> Result<T, MessageProblem> {
    serde_json::from_slice(data).map_err(|e| MessageProblem::Json {
        schema: spec.schema_name,
        detail: e.to_string(),
    })
}

/// Reads the file front to back through mcap's linear reader (no summary needed), checking
/// every CRC, and hands each record to a [`Reader`].
pub(super) fn read_voyage(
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
                // Attachments are no part of a voyage: skipped unparsed (mcap 0.26's
                // `parse_record` panics slicing an attachment whose record ends within its
                // CRC: found by cargo fuzz, issue 14 R10).
                let outcome = match opcode {
                    mcap::records::op::ATTACHMENT => Ok(()),
                    _ => match mcap::parse_record(opcode, data) {
                        Ok(record) => reader.record(record),
                        Err(e) => Err(Damage::Corrupt(e.to_string())),
                    },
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
