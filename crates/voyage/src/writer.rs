//! Writing a voyage ([`VoyageWriter`]): chunked zstd MCAP with the summary and indexes,
//! refusing what the reader would refuse.

use mcap::records::MessageHeader;
use serde::Serialize;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use shipcast_msg::{
    ForecastJson, OperabilityJson, ShipStateJson, StatusJson, ValidationError, WaveFieldJson,
    WaveRecordJson, WaveScanJson,
};

use super::*;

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

pub(super) struct WriterChannel {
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

    /// Appends a `/wave_scan` message (validated; ordered as for ship states).
    pub fn write_wave_scan(&mut self, scan: &WaveScanJson) -> Result<(), WriteError> {
        scan.validate()
            .map_err(|e| self.invalid(WAVE_SCAN_TOPIC, scan.seq, e))?;
        self.write_message(&WAVE_SCAN_CHANNEL, scan, scan.seq, scan.t)
    }

    /// Appends a `/forecast` message (validated; ordered as for ship states).
    pub fn write_forecast(&mut self, forecast: &ForecastJson) -> Result<(), WriteError> {
        forecast
            .validate()
            .map_err(|e| self.invalid(FORECAST_TOPIC, forecast.seq, e))?;
        self.write_message(&FORECAST_CHANNEL, forecast, forecast.seq, forecast.t)
    }

    /// Appends an `/operability` message (validated; ordered as for ship states).
    pub fn write_operability(&mut self, o: &OperabilityJson) -> Result<(), WriteError> {
        o.validate()
            .map_err(|e| self.invalid(OPERABILITY_TOPIC, o.seq, e))?;
        self.write_message(&OPERABILITY_CHANNEL, o, o.seq, o.t)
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
    pub(super) fn write_message<T: Serialize>(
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
    pub(super) fn channel(&mut self, spec: &'static ChannelSpec) -> Result<usize, WriteError> {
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

    pub(super) fn error(&self, kind: WriteErrorKind) -> WriteError {
        WriteError {
            path: self.path.clone(),
            kind,
        }
    }

    pub(super) fn invalid(
        &self,
        topic: &'static str,
        seq: u64,
        error: ValidationError,
    ) -> WriteError {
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
