//! The wave-sensor record: batches of elevation samples `η(t)` at the sensor's earth position
//! (the `/wave_record` channel and its iceoryx2 payload). The rolling window that turns
//! received batches into a reconstruction's input is the physics' (`shipcast_core::waves::wire`).
//!
//! Payload [`WaveRecord`] (`#[repr(C)]`, `ZeroCopySend`, type name
//! `shipcast::WaveRecord.v1`, fixed array of [`MAX_WAVE_SAMPLES`] with a count); JSON twin
//! [`WaveRecordJson`] described by [`WAVE_RECORD_SCHEMA`]; one conversion each way. A batch
//! holds the samples with `t` in `(t_batch − period, t_batch]`; a missing sample is absent.
//! Owns no I/O.

#[cfg(feature = "iceoryx2")]
use iceoryx2::prelude::*;
use serde::{Deserialize, Serialize};

use super::check::{
    ConversionError, MAX_POSITION, ValidationError, check_time, f64_or_null, finite, within,
};

/// Largest elevation magnitude of a wave-record sample (m): the crest of a 30 m wave.
pub const MAX_ETA: f64 = 30.0;

/// Version of the wave-record message this build reads and writes.
pub const WAVE_RECORD_VERSION: u32 = 1;
/// Most samples a wave-record message holds (payload array length; JSON `maxItems`): 0.5 s at
/// up to 128 Hz.
pub const MAX_WAVE_SAMPLES: usize = 64;
/// JSON Schema (draft 2020-12) of the `/wave_record` channel's messages ([`WaveRecordJson`]).
pub const WAVE_RECORD_SCHEMA: &str = include_str!("../schemas/wave_record.schema.json");
/// Schema name of [`WAVE_RECORD_SCHEMA`].
pub const WAVE_RECORD_SCHEMA_NAME: &str = "shipcast.WaveRecord.v1";

/// One sensor sample (iceoryx2 payload element, 32 bytes).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "iceoryx2",
    derive(ZeroCopySend),
    type_name("shipcast::WaveSample.v1")
)]
#[repr(C)]
pub struct WaveSample {
    /// Data time (s).
    pub t: f64,
    /// Sensor position along earth x (m).
    pub x: f64,
    /// Sensor position along earth y (m).
    pub y: f64,
    /// Elevation (m, z up from the calm level).
    pub eta: f64,
}

impl WaveSample {
    /// A zero sample (fills the unused slots of a payload).
    pub const ZERO: Self = Self {
        t: 0.0,
        x: 0.0,
        y: 0.0,
        eta: 0.0,
    };
}

/// A batch of sensor samples at data time `t` (iceoryx2 payload, 2072 bytes).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "iceoryx2",
    derive(ZeroCopySend),
    type_name("shipcast::WaveRecord.v1")
)]
#[repr(C)]
pub struct WaveRecord {
    /// Message format version, [`WAVE_RECORD_VERSION`].
    pub version: u32,
    /// Number of valid entries in `samples` (at most [`MAX_WAVE_SAMPLES`]).
    pub count: u32,
    /// Sequence number of the publisher.
    pub seq: u64,
    /// Data time of the batch (s), not before its last sample.
    pub t: f64,
    /// The samples, time ascending; the first `count` are valid, the rest zero.
    pub samples: [WaveSample; MAX_WAVE_SAMPLES],
}

impl Default for WaveRecord {
    fn default() -> Self {
        Self {
            version: WAVE_RECORD_VERSION,
            count: 0,
            seq: 0,
            t: 0.0,
            samples: [WaveSample::ZERO; MAX_WAVE_SAMPLES],
        }
    }
}

impl WaveRecord {
    /// The valid samples (the first `count`, clamped to [`MAX_WAVE_SAMPLES`]).
    pub fn samples(&self) -> &[WaveSample] {
        &self.samples[..(self.count as usize).min(MAX_WAVE_SAMPLES)]
    }

    /// Checks a received payload: `count`, then everything [`WaveRecordJson::validate`] does.
    pub fn validate(&self) -> Result<(), ValidationError> {
        if self.count as usize > MAX_WAVE_SAMPLES {
            return Err(ValidationError::TooManySamples {
                count: self.count as usize,
                max: MAX_WAVE_SAMPLES,
            });
        }
        WaveRecordJson::from(self).validate()
    }
}

/// One sample of a [`WaveRecordJson`]; same meaning as [`WaveSample`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WaveSampleJson {
    /// Data time (s).
    #[serde(deserialize_with = "f64_or_null")]
    pub t: f64,
    /// Earth x (m).
    #[serde(deserialize_with = "f64_or_null")]
    pub x: f64,
    /// Earth y (m).
    #[serde(deserialize_with = "f64_or_null")]
    pub y: f64,
    /// Elevation (m).
    #[serde(deserialize_with = "f64_or_null")]
    pub eta: f64,
}

/// JSON twin of [`WaveRecord`]: a `/wave_record` message in a voyage ([`WAVE_RECORD_SCHEMA`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WaveRecordJson {
    /// Message format version, [`WAVE_RECORD_VERSION`].
    pub version: u32,
    /// Sequence number.
    pub seq: u64,
    /// Data time of the batch (s).
    #[serde(deserialize_with = "f64_or_null")]
    pub t: f64,
    /// The samples, time ascending (at most [`MAX_WAVE_SAMPLES`]).
    pub samples: Vec<WaveSampleJson>,
}

impl WaveRecordJson {
    /// Checks the version, the sample count, that every number is finite, sample times not
    /// negative, strictly ascending and not after `t`. The error names the field:
    /// "samples[3].eta is NaN".
    pub fn validate(&self) -> Result<(), ValidationError> {
        ValidationError::check_version(self.version, WAVE_RECORD_VERSION)?;
        check_time(self.t)?;
        if self.samples.len() > MAX_WAVE_SAMPLES {
            return Err(ValidationError::TooManySamples {
                count: self.samples.len(),
                max: MAX_WAVE_SAMPLES,
            });
        }
        let mut previous = f64::NEG_INFINITY;
        for (i, s) in self.samples.iter().enumerate() {
            let name = |f: &'static str| move || format!("samples[{i}].{f}");
            finite(name("t"), s.t)?;
            finite(name("x"), s.x)?;
            finite(name("y"), s.y)?;
            finite(name("eta"), s.eta)?;
            within(name("x"), s.x, -MAX_POSITION, MAX_POSITION, "m")?;
            within(name("y"), s.y, -MAX_POSITION, MAX_POSITION, "m")?;
            within(name("eta"), s.eta, -MAX_ETA, MAX_ETA, "m")?;
            if s.t < 0.0 || s.t <= previous || s.t > self.t {
                return Err(ValidationError::SampleTime {
                    index: i,
                    t: s.t,
                    previous,
                    batch_t: self.t,
                });
            }
            previous = s.t;
        }
        Ok(())
    }
}

impl From<&WaveRecord> for WaveRecordJson {
    /// Infallible: the first `count` samples (clamped). Call [`WaveRecord::validate`] on a
    /// received payload.
    fn from(w: &WaveRecord) -> Self {
        Self {
            version: w.version,
            seq: w.seq,
            t: w.t,
            samples: w
                .samples()
                .iter()
                .map(|s| WaveSampleJson {
                    t: s.t,
                    x: s.x,
                    y: s.y,
                    eta: s.eta,
                })
                .collect(),
        }
    }
}

impl TryFrom<&WaveRecordJson> for WaveRecord {
    type Error = ConversionError;

    /// Fails on an unknown version or more than [`MAX_WAVE_SAMPLES`] samples.
    fn try_from(json: &WaveRecordJson) -> Result<Self, ConversionError> {
        ConversionError::check_version("wave_record", json.version, WAVE_RECORD_VERSION)?;
        if json.samples.len() > MAX_WAVE_SAMPLES {
            return Err(ConversionError::TooManySamples {
                count: json.samples.len(),
                max: MAX_WAVE_SAMPLES,
            });
        }
        let mut out = WaveRecord {
            seq: json.seq,
            t: json.t,
            count: json.samples.len() as u32,
            ..WaveRecord::default()
        };
        for (slot, s) in out.samples.iter_mut().zip(&json.samples) {
            *slot = WaveSample {
                t: s.t,
                x: s.x,
                y: s.y,
                eta: s.eta,
            };
        }
        Ok(out)
    }
}

/// Groups time-ascending `samples` into messages of one `period` (s) each: message `m` has
/// data time `m · period` and holds the samples with `t` in `((m − 1) period, m period]`
/// (message 0 those at `t ≤ 0`), from the first sample's period to the last's; `seq` = `m`
/// counted from the first message. A period with no sample gives an empty message (the
/// channel keeps its cadence). `period` must be > 0 and hold at most [`MAX_WAVE_SAMPLES`].
pub fn batch_samples(samples: &[WaveSampleJson], period: f64) -> Vec<WaveRecordJson> {
    let (Some(first), Some(last)) = (samples.first(), samples.last()) else {
        return Vec::new();
    };
    if !(period.is_finite() && period > 0.0) {
        return Vec::new();
    }
    let index = |t: f64| (t / period - 1e-9).ceil().max(0.0) as u64;
    let (m0, m1) = (index(first.t), index(last.t));
    let mut out: Vec<WaveRecordJson> = (m0..=m1)
        .map(|m| WaveRecordJson {
            version: WAVE_RECORD_VERSION,
            seq: m - m0,
            t: m as f64 * period,
            samples: Vec::new(),
        })
        .collect();
    for s in samples {
        let m = index(s.t).clamp(m0, m1);
        out[(m - m0) as usize].samples.push(*s);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(t: f64) -> WaveSampleJson {
        WaveSampleJson {
            t,
            x: 10.0 * t,
            y: -3.0,
            eta: (0.4 * t).sin(),
        }
    }

    #[test]
    fn payload_size_and_round_trip() {
        assert_eq!(std::mem::size_of::<WaveSample>(), 32);
        assert_eq!(
            std::mem::size_of::<WaveRecord>(),
            24 + 32 * MAX_WAVE_SAMPLES
        );
        let json = WaveRecordJson {
            version: WAVE_RECORD_VERSION,
            seq: 7,
            t: 3.5,
            samples: (0..2)
                .map(|i| sample(3.0 + 0.25 * f64::from(i + 1)))
                .collect(),
        };
        assert!(json.validate().is_ok());
        let payload = WaveRecord::try_from(&json).expect("converts");
        assert!(payload.validate().is_ok());
        assert_eq!(WaveRecordJson::from(&payload), json);
        let text = serde_json::to_string(&json).expect("serialises");
        let back: WaveRecordJson = serde_json::from_str(&text).expect("parses");
        assert_eq!(back, json);
    }

    #[test]
    fn validation_names_the_field() {
        let mut json = WaveRecordJson {
            version: WAVE_RECORD_VERSION,
            seq: 0,
            t: 1.0,
            samples: vec![sample(0.5), sample(1.0)],
        };
        json.samples[1].eta = f64::NAN;
        assert_eq!(
            json.validate().unwrap_err().to_string(),
            "samples[1].eta is NaN"
        );
        json.samples[1] = sample(0.5);
        assert!(
            json.validate()
                .unwrap_err()
                .to_string()
                .contains("samples[1]")
        );
        json.samples[1] = sample(1.5);
        assert!(
            json.validate()
                .unwrap_err()
                .to_string()
                .contains("not after the batch")
        );
        json.samples = vec![sample(0.0); MAX_WAVE_SAMPLES + 1];
        assert!(matches!(
            json.validate(),
            Err(ValidationError::TooManySamples { .. })
        ));
        assert!(WaveRecord::try_from(&json).is_err());
        let text = r#"{"version":1,"seq":0,"t":1,"samples":[{"t":1,"x":0,"y":0,"eta":null}]}"#;
        let parsed: WaveRecordJson = serde_json::from_str(text).expect("null reads as NaN");
        assert!(
            parsed
                .validate()
                .unwrap_err()
                .to_string()
                .contains("eta is NaN")
        );
    }

    #[test]
    fn batches_follow_the_period() {
        // 4 Hz from t = 0 to 2: message 0 holds t = 0, message m the four in ((m−1)/2, m/2].
        let samples: Vec<WaveSampleJson> = (0..=8).map(|i| sample(0.25 * f64::from(i))).collect();
        let batches = batch_samples(&samples, 0.5);
        assert_eq!(batches.len(), 5);
        assert_eq!(batches[0].samples.len(), 1);
        for (m, b) in batches.iter().enumerate().skip(1) {
            assert_eq!(b.t, 0.5 * m as f64);
            assert_eq!(b.seq, m as u64);
            assert_eq!(b.samples.len(), 2);
            assert!(b.validate().is_ok(), "{:?}", b.validate());
        }
    }
}
