//! Voyages: MCAP writing and reading.
//!
//! A voyage is an MCAP file (`docs/voyage-format.md`): JSON messages (`message_encoding =
//! "json"`) with a JSON Schema per channel (`encoding = "jsonschema"`), chunked, zstd, with
//! the summary and indexes, so that Foxglove and the Python `mcap` package open it without
//! plugins. Channels: [`SHIP_STATE_TOPIC`] every 0.5 s of data time, [`WAVE_FIELD_TOPIC`] at
//! the start and whenever the sea changes (the whole component list); a daemon's recording adds
//! [`FORECAST_TOPIC`], [`STATUS_TOPIC`] and [`OPERABILITY_TOPIC`]; a ship with a wave sensor or
//! radar adds [`WAVE_RECORD_TOPIC`] or [`WAVE_SCAN_TOPIC`]. MCAP metadata records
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
//! This module owns the container; the messages themselves are [`shipcast_msg`]'s.

use shipcast_msg as msg;

mod metadata;
mod reader;
mod recover;
mod simulated;
mod writer;

pub use metadata::*;
pub use reader::*;
pub use recover::*;
pub use simulated::{radar_sweeps, ship_state_json, ship_states_json, write_voyage};
pub use writer::*;

/// Topic of the ship-state channel.
pub const SHIP_STATE_TOPIC: &str = "/ship_state";
/// Topic of the wave-field channel.
pub const WAVE_FIELD_TOPIC: &str = "/wave_field";
/// Topic of the wave-sensor channel (optional: voyages of a ship with a wave sensor).
pub const WAVE_RECORD_TOPIC: &str = "/wave_record";
/// Topic of the wave-radar channel (optional: voyages of a ship with a wave radar).
pub const WAVE_SCAN_TOPIC: &str = "/wave_scan";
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
/// Topic of the daemon's operability channel.
pub const OPERABILITY_TOPIC: &str = "/operability";
/// The `/operability` channel (recordings of `shipcast serve`: one per forecast).
pub const OPERABILITY_CHANNEL: ChannelSpec = ChannelSpec {
    topic: OPERABILITY_TOPIC,
    schema_name: msg::OPERABILITY_SCHEMA_NAME,
    schema: msg::OPERABILITY_SCHEMA,
};
/// The channels every voyage (except a daemon's recording) has.
pub const REQUIRED_CHANNELS: [&str; 2] = [SHIP_STATE_TOPIC, WAVE_FIELD_TOPIC];
/// Every channel this build knows.
pub const CHANNELS: [ChannelSpec; 5] = [
    SHIP_STATE_CHANNEL,
    WAVE_FIELD_CHANNEL,
    FORECAST_CHANNEL,
    STATUS_CHANNEL,
    OPERABILITY_CHANNEL,
];

/// The `/wave_record` channel.
pub const WAVE_RECORD_CHANNEL: ChannelSpec = ChannelSpec {
    topic: WAVE_RECORD_TOPIC,
    schema_name: msg::WAVE_RECORD_SCHEMA_NAME,
    schema: msg::WAVE_RECORD_SCHEMA,
};
/// The `/wave_scan` channel.
pub const WAVE_SCAN_CHANNEL: ChannelSpec = ChannelSpec {
    topic: WAVE_SCAN_TOPIC,
    schema_name: msg::WAVE_SCAN_SCHEMA_NAME,
    schema: msg::WAVE_SCAN_SCHEMA,
};
/// Channels this build knows (checks and reads) that a voyage may leave out.
pub const OPTIONAL_CHANNELS: [ChannelSpec; 2] = [WAVE_RECORD_CHANNEL, WAVE_SCAN_CHANNEL];

/// The known channel (required or optional) of `topic`.
pub(crate) fn known_channel(topic: &str) -> Option<&'static ChannelSpec> {
    CHANNELS
        .iter()
        .chain(OPTIONAL_CHANNELS.iter())
        .find(|k| k.topic == topic)
}

/// MCAP schema encoding of every channel.
pub const SCHEMA_ENCODING: &str = "jsonschema";
/// MCAP message encoding of every channel.
pub const MESSAGE_ENCODING: &str = "json";

#[cfg(test)]
mod tests;
