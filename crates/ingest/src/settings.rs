//! `shipcast ingest`'s configuration (`config/ingest.toml` documents every key), checked with
//! errors that name the key.

use std::net::SocketAddr;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::clock::TimeSource;
use crate::fusion::FusionSettings;
use crate::sentence::Formats;

/// Where the sentences come from (`[input]`: exactly one of `udp`, `file`, `serial`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct InputSettings {
    /// UDP address to listen on, e.g. `"0.0.0.0:10110"`; a multicast group (IEC 61162-450:
    /// `"239.192.0.1:60001"`) is joined on every interface.
    pub udp: Option<String>,
    /// A file of recorded sentences and telegrams, read at `speed` times real time (by the
    /// data time of the states it makes).
    pub file: Option<PathBuf>,
    /// A serial device (`/dev/ttyUSB0`), read as it comes; set its line first, e.g.
    /// `stty -F /dev/ttyUSB0 38400 raw` (docs/sensors.md).
    pub serial: Option<PathBuf>,
    /// Replay factor of a `file` (1 = real time; 0 = as fast as it reads).
    pub speed: f64,
}

/// `[time]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TimeSettings {
    /// `"sensor"`: each reading's own time (resolved as `clock` says); `"arrival"`: the
    /// host's clock when it arrived.
    pub source: TimeSource,
    /// UTC (s since 1970) of data time 0: the wave sensors' and the daemon's time line must
    /// share it. 0 = data time is UNIX time.
    pub epoch_unix_s: f64,
}

impl Default for TimeSettings {
    fn default() -> Self {
        Self {
            source: TimeSource::Sensor,
            epoch_unix_s: 0.0,
        }
    }
}

/// `[frame]`: the datum of the earth frame (east-north-up; omit both for the first fix).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct FrameSettings {
    pub datum_lat_deg: Option<f64>,
    pub datum_lon_deg: Option<f64>,
}

/// The whole configuration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct IngestSettings {
    pub input: InputSettings,
    pub time: TimeSettings,
    pub frame: FrameSettings,
    pub fusion: FusionSettings,
    pub formats: Formats,
    /// iceoryx2 service prefix (as the daemon's `[services] prefix`).
    pub prefix: String,
    /// A summary of what arrived, what was refused and what was published, every this many
    /// seconds (0 = never).
    pub report_every_s: f64,
}

impl Default for IngestSettings {
    fn default() -> Self {
        Self {
            input: InputSettings {
                udp: Some("0.0.0.0:10110".into()),
                file: None,
                serial: None,
                speed: 1.0,
            },
            time: TimeSettings::default(),
            frame: FrameSettings::default(),
            fusion: FusionSettings::default(),
            formats: Formats::default(),
            prefix: shipcast_msg::service::DEFAULT_PREFIX.into(),
            report_every_s: 10.0,
        }
    }
}

/// A configuration that could not be used.
#[derive(Debug, thiserror::Error)]
pub enum SettingsError {
    #[error("{}: {source}", path.display())]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{}: {message}", path.display())]
    Parse { path: PathBuf, message: String },
    #[error("{}: {key}: {reason}", path.display())]
    Invalid {
        path: PathBuf,
        key: String,
        reason: String,
    },
}

impl IngestSettings {
    pub fn load(path: &Path) -> Result<Self, SettingsError> {
        let text = std::fs::read_to_string(path).map_err(|source| SettingsError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        Self::parse(&text, path)
    }

    /// Parses and checks TOML text; `path` labels errors.
    pub fn parse(text: &str, path: &Path) -> Result<Self, SettingsError> {
        let s: Self = toml::from_str(text).map_err(|e| SettingsError::Parse {
            path: path.to_path_buf(),
            message: e.to_string().trim_end().to_owned(),
        })?;
        s.check().map_err(|(key, reason)| SettingsError::Invalid {
            path: path.to_path_buf(),
            key,
            reason,
        })?;
        Ok(s)
    }

    /// The UDP address, parsed.
    pub fn udp_addr(&self) -> Option<Result<SocketAddr, String>> {
        self.input.udp.as_ref().map(|a| {
            a.parse::<SocketAddr>()
                .map_err(|e| format!("{a:?} is not an address:port ({e})"))
        })
    }

    /// Checks every value; the error is (key, reason).
    pub fn check(&self) -> Result<(), (String, String)> {
        let i = &self.input;
        let given = [i.udp.is_some(), i.file.is_some(), i.serial.is_some()];
        if given.iter().filter(|g| **g).count() != 1 {
            return Err((
                "input".into(),
                "name exactly one of udp, file and serial".into(),
            ));
        }
        if let Some(Err(e)) = self.udp_addr() {
            return Err(("input.udp".into(), e));
        }
        if !(i.speed.is_finite() && i.speed >= 0.0) {
            return Err((
                "input.speed".into(),
                format!("{} is not a factor ≥ 0", i.speed),
            ));
        }
        if !(self.time.epoch_unix_s.is_finite() && self.time.epoch_unix_s >= 0.0) {
            return Err((
                "time.epoch_unix_s".into(),
                format!("{} is not a UNIX time", self.time.epoch_unix_s),
            ));
        }
        match (self.frame.datum_lat_deg, self.frame.datum_lon_deg) {
            (Some(lat), Some(lon)) => {
                if !(-89.0..=89.0).contains(&lat) {
                    return Err((
                        "frame.datum_lat_deg".into(),
                        format!("{lat} is not a latitude within ±89°"),
                    ));
                }
                if !(-180.0..=180.0).contains(&lon) {
                    return Err((
                        "frame.datum_lon_deg".into(),
                        format!("{lon} is not a longitude"),
                    ));
                }
            }
            (None, None) => {}
            (Some(_), None) => {
                return Err((
                    "frame.datum_lon_deg".into(),
                    "missing: give both or neither".into(),
                ));
            }
            (None, Some(_)) => {
                return Err((
                    "frame.datum_lat_deg".into(),
                    "missing: give both or neither".into(),
                ));
            }
        }
        self.fusion.check()?;
        if !(self.report_every_s.is_finite() && self.report_every_s >= 0.0) {
            return Err((
                "report_every_s".into(),
                format!("{} is not a number of seconds ≥ 0", self.report_every_s),
            ));
        }
        Ok(())
    }
}
