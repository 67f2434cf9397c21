//! What every message shares: why a message is not valid ([`ValidationError`]) or does not
//! convert ([`ConversionError`]), and the field checks that name the field in their errors.

use serde::{Deserialize, Deserializer};

/// Why a message is not valid. The display names the field: "roll is NaN".
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ValidationError {
    /// The message's version is not the one this build reads.
    #[error("version {found} is not supported (this build reads version {supported})")]
    UnknownVersion { found: u32, supported: u32 },
    /// A number is NaN or infinite (`null` in JSON reads as NaN).
    #[error("{field} is {value}")]
    NotFinite { field: String, value: f64 },
    /// A number that must be positive is not.
    #[error("{field} = {value} is not positive")]
    NotPositive { field: String, value: f64 },
    /// The data time is negative (MCAP log_time cannot hold it).
    #[error("t = {0} s is negative")]
    NegativeTime(f64),
    /// More components than a payload holds.
    #[error("{count} components exceed the maximum of {max}")]
    TooManyComponents { count: usize, max: usize },
    /// A payload's `depth_kind` is neither [`DEPTH_DEEP`] nor [`DEPTH_FINITE`].
    #[error("depth_kind {0} is unknown (0 deep, 1 finite)")]
    UnknownDepthKind(u32),
    /// More samples than a wave-record payload holds.
    #[error("{count} samples exceed the maximum of {max}")]
    TooManySamples { count: usize, max: usize },
    /// A wave-record sample's time is negative, not after the previous sample's, or after
    /// the batch's `t`.
    #[error(
        "samples[{index}].t = {t} s must be >= 0, after the previous sample ({previous} s) and \
         not after the batch t = {batch_t} s"
    )]
    SampleTime {
        index: usize,
        t: f64,
        previous: f64,
        batch_t: f64,
    },
    /// A finite number outside its physical bounds (`docs/serve.md`, "Input bounds"): an
    /// amplitude of 1e38 m, a roll of 4 rad, a speed of 1000 m/s.
    #[error("{field} = {value} {unit} is outside its physical bounds [{min}, {max}] {unit}")]
    OutOfRange {
        field: String,
        value: f64,
        min: f64,
        max: f64,
        unit: &'static str,
    },
    /// A message's shape is not what its own counts say (an array of the wrong length, a
    /// window that ends before it starts).
    #[error("{field}: {reason}")]
    Shape { field: String, reason: String },
}

/// Largest data time accepted (s): 1e10 s, year 2286 as Unix time; MCAP's `log_time` in ns
/// holds up to 1.8e10 s.
pub const MAX_T: f64 = 1e10;
/// Largest earth position accepted (m): 1e8 m, 2.5 times round the Earth.
pub const MAX_POSITION: f64 = 1e8;
/// Largest angle (rad) accepted for a direction or heading: a full turn either way (an angle in
/// degrees sent as radians is caught).
pub const MAX_DIRECTION: f64 = std::f64::consts::TAU;

impl ValidationError {
    /// Fails unless a message's version `found` is the one this build reads.
    pub fn check_version(found: u32, supported: u32) -> Result<(), Self> {
        if found == supported {
            return Ok(());
        }
        Err(Self::UnknownVersion { found, supported })
    }
}

/// Why a JSON twin does not convert to its payload.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConversionError {
    /// The twin's version is not the one this build knows.
    #[error("{message} version {found} is not supported (this build knows version {supported})")]
    UnknownVersion {
        message: &'static str,
        found: u32,
        supported: u32,
    },
    /// The twin holds more components than the payload's fixed array.
    #[error("wave_field has {count} components, a payload holds at most {max}")]
    TooManyComponents { count: usize, max: usize },
    /// The twin holds more samples than the payload's fixed array.
    #[error("wave_record has {count} samples, a payload holds at most {max}")]
    TooManySamples { count: usize, max: usize },
    /// The twin holds more of something than the payload's fixed capacity.
    #[error("{message}: {what} = {count}, a payload holds at most {max}")]
    Capacity {
        message: &'static str,
        what: String,
        count: usize,
        max: usize,
    },
}

impl ConversionError {
    /// Fails unless a twin's version `found` is the one this build knows for `message`.
    pub fn check_version(message: &'static str, found: u32, supported: u32) -> Result<(), Self> {
        if found == supported {
            return Ok(());
        }
        Err(Self::UnknownVersion {
            message,
            found,
            supported,
        })
    }
}

/// A field's name for an error message: a `&str`, or a closure that builds it only on error.
pub(super) trait FieldName {
    fn name(self) -> String;
}

impl FieldName for &str {
    fn name(self) -> String {
        self.to_string()
    }
}

impl<F: FnOnce() -> String> FieldName for F {
    fn name(self) -> String {
        self()
    }
}

pub(super) fn finite(field: impl FieldName, value: f64) -> Result<(), ValidationError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(ValidationError::NotFinite {
            field: field.name(),
            value,
        })
    }
}

pub(super) fn positive(field: impl FieldName, value: f64) -> Result<(), ValidationError> {
    if !value.is_finite() {
        return finite(field, value);
    }
    if value > 0.0 {
        Ok(())
    } else {
        Err(ValidationError::NotPositive {
            field: field.name(),
            value,
        })
    }
}

pub(super) fn check_time(t: f64) -> Result<(), ValidationError> {
    finite("t", t)?;
    if t < 0.0 {
        return Err(ValidationError::NegativeTime(t));
    }
    within("t", t, 0.0, MAX_T, "s")
}

/// `value` in `[min, max]` (and finite); the error names the field, the bounds and the unit.
pub(super) fn within(
    field: impl FieldName,
    value: f64,
    min: f64,
    max: f64,
    unit: &'static str,
) -> Result<(), ValidationError> {
    if !value.is_finite() {
        return finite(field, value);
    }
    if (min..=max).contains(&value) {
        Ok(())
    } else {
        Err(ValidationError::OutOfRange {
            field: field.name(),
            value,
            min,
            max,
            unit,
        })
    }
}

/// Reads a JSON number, or `null` as NaN (serde_json writes NaN and ±inf as `null`), so that
/// [`ShipStateJson::validate`] can name the field instead of a parse error.
pub(super) fn f64_or_null<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}
