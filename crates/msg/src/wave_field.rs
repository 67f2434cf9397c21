//! A phase-resolved sea: the `/wave_field` payload ([`WaveField`]) and its JSON twin
//! ([`WaveFieldJson`]), with one conversion each way, one to [`shipcast_core::waves::WaveField`] and the
//! twin's validation.

#[cfg(feature = "iceoryx2")]
use iceoryx2::prelude::*;
use serde::{Deserialize, Serialize};

use super::check::{
    ConversionError, MAX_DIRECTION, ValidationError, check_time, f64_or_null, finite, positive,
    within,
};

/// Physical bounds of a wave field, checked by [`WaveFieldJson::validate`] (and so by the
/// daemon's gate, `out_of_range`):
/// - a component's amplitude at most [`MAX_AMPLITUDE`], its steepness `a k` at most
///   [`MAX_STEEPNESS`] (linear waves break near `H/L = 1/7`), the field's significant height
///   `4 √(Σ a² / 2)` at most [`MAX_HS`];
/// - frequencies in [[`MIN_OMEGA`], [`MAX_OMEGA`]] (periods 0.3 s to 628 s), wavenumbers at
///   most [`MAX_K`] (deep water at `MAX_OMEGA`);
/// - directions and the display heading within ±[`MAX_DIRECTION`], phases within
///   ±[`MAX_PHASE`];
/// - depth at most [`MAX_DEPTH`], display `hs` at most [`MAX_HS`], `tp` at most [`MAX_TP`].
pub const MAX_AMPLITUDE: f64 = 30.0;
/// Largest component steepness `a k` (-).
pub const MAX_STEEPNESS: f64 = 0.45;
/// Largest significant wave height of a field and of the display `hs` (m).
pub const MAX_HS: f64 = 30.0;
/// Lowest component frequency (rad/s).
pub const MIN_OMEGA: f64 = 0.01;
/// Highest component frequency (rad/s).
pub const MAX_OMEGA: f64 = 20.0;
/// Largest wavenumber (rad/m).
pub const MAX_K: f64 = 50.0;
/// Largest phase magnitude (rad): phases may carry a publisher's `ω t₀`; beyond this `cos`
/// loses precision.
pub const MAX_PHASE: f64 = 1e6;
/// Deepest water (m).
pub const MAX_DEPTH: f64 = 11_000.0;
/// Longest display peak period (s).
pub const MAX_TP: f64 = 60.0;

/// Version of the wave-field message this build reads and writes.
pub const WAVE_FIELD_VERSION: u32 = 1;
/// Most components a wave-field message holds (payload array length; JSON `maxItems`).
pub const MAX_WAVE_COMPONENTS: usize = 512;
/// JSON Schema (draft 2020-12) of the `/wave_field` channel's messages ([`WaveFieldJson`]).
pub const WAVE_FIELD_SCHEMA: &str = include_str!("../schemas/wave_field.schema.json");
/// Schema name of [`WAVE_FIELD_SCHEMA`].
pub const WAVE_FIELD_SCHEMA_NAME: &str = "shipcast.WaveField.v1";

/// `depth_kind` of a [`WaveField`] payload: deep water, `k = ω² / g`.
pub const DEPTH_DEEP: u32 = 0;
/// `depth_kind` of a [`WaveField`] payload: finite depth `depth_h`, `ω² = g k tanh(k h)`.
pub const DEPTH_FINITE: u32 = 1;
/// One regular component in a [`WaveField`] payload; same meaning as [`waves::Component`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "iceoryx2",
    derive(ZeroCopySend),
    type_name("shipcast::WaveComponent.v1")
)]
#[repr(C)]
pub struct WaveComponent {
    /// Amplitude `a` (m).
    pub amplitude: f64,
    /// Angular frequency `ω` (rad/s).
    pub omega: f64,
    /// Wavenumber `|k|` (rad/m).
    pub k: f64,
    /// Direction of travel `θ` (rad), earth frame, counter-clockwise from earth x.
    pub direction: f64,
    /// Phase `φ` (rad) at data time 0 and the earth origin.
    pub phase: f64,
}

impl WaveComponent {
    /// A zero component (fills the unused slots of a payload).
    pub const ZERO: Self = Self {
        amplitude: 0.0,
        omega: 0.0,
        k: 0.0,
        direction: 0.0,
        phase: 0.0,
    };
}

/// A phase-resolved sea in effect from data time `t` (iceoryx2 payload, about 20 KiB).
///
/// The elevation is `Σ a cos(ω t' − k (x cos θ + y sin θ) + φ)` over the first `count`
/// components, `t'` the absolute data time. `depth_kind` is [`DEPTH_DEEP`] or [`DEPTH_FINITE`]
/// (then `depth_h` is the depth in m; for deep water it is 0). The display parameters `hs`,
/// `tp`, `heading` are NaN when unknown. Slots past `count` are zero.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "iceoryx2",
    derive(ZeroCopySend),
    type_name("shipcast::WaveField.v1")
)]
#[repr(C)]
pub struct WaveField {
    /// Message format version, [`WAVE_FIELD_VERSION`].
    pub version: u32,
    /// Wavenumber rule: [`DEPTH_DEEP`] or [`DEPTH_FINITE`].
    pub depth_kind: u32,
    /// Sequence number of the publisher.
    pub seq: u64,
    /// Data time from which this field is in effect (s).
    pub t: f64,
    /// Water depth (m) when `depth_kind` is [`DEPTH_FINITE`], else 0.
    pub depth_h: f64,
    /// Display only: significant wave height (m), NaN when unknown.
    pub hs: f64,
    /// Display only: peak period (s), NaN when unknown.
    pub tp: f64,
    /// Display only: wave heading (rad) relative to the nominal course, where the waves come
    /// from, positive toward starboard (0 head seas, π following); NaN when unknown.
    pub heading: f64,
    /// Number of valid entries in `components` (at most [`MAX_WAVE_COMPONENTS`]).
    pub count: u32,
    /// Padding, zero.
    pub reserved: u32,
    /// The components; the first `count` are valid.
    pub components: [WaveComponent; MAX_WAVE_COMPONENTS],
}

impl Default for WaveField {
    /// A calm deep sea: no components, display parameters unknown.
    fn default() -> Self {
        Self {
            version: WAVE_FIELD_VERSION,
            depth_kind: DEPTH_DEEP,
            seq: 0,
            t: 0.0,
            depth_h: 0.0,
            hs: f64::NAN,
            tp: f64::NAN,
            heading: f64::NAN,
            count: 0,
            reserved: 0,
            components: [WaveComponent::ZERO; MAX_WAVE_COMPONENTS],
        }
    }
}

impl WaveField {
    /// The valid components (the first `count`, clamped to [`MAX_WAVE_COMPONENTS`]).
    pub fn components(&self) -> &[WaveComponent] {
        let n = (self.count as usize).min(MAX_WAVE_COMPONENTS);
        &self.components[..n]
    }

    /// Checks a received payload: the header (`count`, `depth_kind`) and then everything
    /// [`WaveFieldJson::validate`] checks. Call it on data from shared memory before use.
    pub fn validate(&self) -> Result<(), ValidationError> {
        if self.count as usize > MAX_WAVE_COMPONENTS {
            return Err(ValidationError::TooManyComponents {
                count: self.count as usize,
                max: MAX_WAVE_COMPONENTS,
            });
        }
        if self.depth_kind != DEPTH_DEEP && self.depth_kind != DEPTH_FINITE {
            return Err(ValidationError::UnknownDepthKind(self.depth_kind));
        }
        WaveFieldJson::from(self).validate()
    }

    /// Overwrites `self` with `json` in place (for a loaned shared-memory sample, without a
    /// 20 KiB copy on the stack). Fails, leaving `self` unchanged, on an unknown version or too
    /// many components.
    pub fn fill_from(&mut self, json: &WaveFieldJson) -> Result<(), ConversionError> {
        ConversionError::check_version("wave_field", json.version, WAVE_FIELD_VERSION)?;
        if json.components.len() > MAX_WAVE_COMPONENTS {
            return Err(ConversionError::TooManyComponents {
                count: json.components.len(),
                max: MAX_WAVE_COMPONENTS,
            });
        }
        self.version = json.version;
        self.seq = json.seq;
        self.t = json.t;
        (self.depth_kind, self.depth_h) = match json.depth {
            DepthJson::Deep => (DEPTH_DEEP, 0.0),
            DepthJson::Finite { h } => (DEPTH_FINITE, h),
        };
        self.hs = json.hs.unwrap_or(f64::NAN);
        self.tp = json.tp.unwrap_or(f64::NAN);
        self.heading = json.heading.unwrap_or(f64::NAN);
        self.count = json.components.len() as u32;
        self.reserved = 0;
        for (slot, c) in self.components.iter_mut().zip(
            json.components
                .iter()
                .map(|c| WaveComponent {
                    amplitude: c.amplitude,
                    omega: c.omega,
                    k: c.k,
                    direction: c.direction,
                    phase: c.phase,
                })
                .chain(std::iter::repeat(WaveComponent::ZERO)),
        ) {
            *slot = c;
        }
        Ok(())
    }
}

/// Wavenumber rule in a [`WaveFieldJson`]: `{"kind": "deep"}` or `{"kind": "finite", "h": 30}`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum DepthJson {
    /// Deep water: `k = ω² / g`.
    Deep,
    /// Finite depth `h` (m): `ω² = g k tanh(k h)`.
    Finite {
        #[serde(deserialize_with = "f64_or_null")]
        h: f64,
    },
}

/// One component of a [`WaveFieldJson`]; same meaning as [`waves::Component`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WaveComponentJson {
    /// Amplitude `a` (m).
    #[serde(deserialize_with = "f64_or_null")]
    pub amplitude: f64,
    /// Angular frequency `ω` (rad/s).
    #[serde(deserialize_with = "f64_or_null")]
    pub omega: f64,
    /// Wavenumber `|k|` (rad/m).
    #[serde(deserialize_with = "f64_or_null")]
    pub k: f64,
    /// Direction of travel `θ` (rad), earth frame.
    #[serde(deserialize_with = "f64_or_null")]
    pub direction: f64,
    /// Phase `φ` (rad) at data time 0 and the earth origin.
    #[serde(deserialize_with = "f64_or_null")]
    pub phase: f64,
}

/// JSON twin of [`WaveField`]: a `/wave_field` message in a voyage ([`WAVE_FIELD_SCHEMA`]).
///
/// The display parameters are `None` (absent in JSON) when unknown.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WaveFieldJson {
    /// Message format version, [`WAVE_FIELD_VERSION`].
    pub version: u32,
    /// Sequence number.
    pub seq: u64,
    /// Data time from which this field is in effect (s).
    #[serde(deserialize_with = "f64_or_null")]
    pub t: f64,
    /// Wavenumber rule.
    pub depth: DepthJson,
    /// The components (at most [`MAX_WAVE_COMPONENTS`]).
    pub components: Vec<WaveComponentJson>,
    /// Display only: significant wave height (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hs: Option<f64>,
    /// Display only: peak period (s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tp: Option<f64>,
    /// Display only: wave heading (rad) relative to the nominal course, positive toward
    /// starboard (0 head seas, π following).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub heading: Option<f64>,
}

impl WaveFieldJson {
    /// Checks the version, the component count, and that every number is finite, amplitudes,
    /// frequencies, wavenumbers, the depth and the display `hs`, `tp` positive, `t` not
    /// negative. The error names the field: "components[3].omega = -1 is not positive".
    pub fn validate(&self) -> Result<(), ValidationError> {
        ValidationError::check_version(self.version, WAVE_FIELD_VERSION)?;
        check_time(self.t)?;
        if let DepthJson::Finite { h } = self.depth {
            positive("depth.h", h)?;
            within("depth.h", h, 0.0, MAX_DEPTH, "m")?;
        }
        if self.components.len() > MAX_WAVE_COMPONENTS {
            return Err(ValidationError::TooManyComponents {
                count: self.components.len(),
                max: MAX_WAVE_COMPONENTS,
            });
        }
        for (i, c) in self.components.iter().enumerate() {
            // Field names are built only on error: a field may hold 512 components.
            let name = |f: &'static str| move || format!("components[{i}].{f}");
            positive(name("amplitude"), c.amplitude)?;
            positive(name("omega"), c.omega)?;
            positive(name("k"), c.k)?;
            finite(name("direction"), c.direction)?;
            finite(name("phase"), c.phase)?;
            within(name("amplitude"), c.amplitude, 0.0, MAX_AMPLITUDE, "m")?;
            within(name("omega"), c.omega, MIN_OMEGA, MAX_OMEGA, "rad/s")?;
            within(name("k"), c.k, 0.0, MAX_K, "rad/m")?;
            within(
                name("steepness a k"),
                c.amplitude * c.k,
                0.0,
                MAX_STEEPNESS,
                "-",
            )?;
            let d = MAX_DIRECTION;
            within(name("direction"), c.direction, -d, d, "rad")?;
            within(name("phase"), c.phase, -MAX_PHASE, MAX_PHASE, "rad")?;
        }
        let hs = 4.0
            * (self
                .components
                .iter()
                .map(|c| c.amplitude.powi(2))
                .sum::<f64>()
                / 2.0)
                .sqrt();
        within("significant height 4 √(Σ a² / 2)", hs, 0.0, MAX_HS, "m")?;
        if let Some(hs) = self.hs {
            positive("hs", hs)?;
            within("hs", hs, 0.0, MAX_HS, "m")?;
        }
        if let Some(tp) = self.tp {
            positive("tp", tp)?;
            within("tp", tp, 0.0, MAX_TP, "s")?;
        }
        if let Some(heading) = self.heading {
            finite("heading", heading)?;
            within("heading", heading, -MAX_DIRECTION, MAX_DIRECTION, "rad")?;
        }
        Ok(())
    }
}

/// `Some(x)` for a finite display value, `None` for the NaN ("unknown") convention.
fn display(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

impl From<&WaveField> for WaveFieldJson {
    /// Infallible: the first `count` components (clamped to [`MAX_WAVE_COMPONENTS`]); an
    /// unknown `depth_kind` reads as deep and non-finite display values as unknown. Call
    /// [`WaveField::validate`] on a received payload to catch those.
    fn from(w: &WaveField) -> Self {
        Self {
            version: w.version,
            seq: w.seq,
            t: w.t,
            depth: if w.depth_kind == DEPTH_FINITE {
                DepthJson::Finite { h: w.depth_h }
            } else {
                DepthJson::Deep
            },
            components: w
                .components()
                .iter()
                .map(|c| WaveComponentJson {
                    amplitude: c.amplitude,
                    omega: c.omega,
                    k: c.k,
                    direction: c.direction,
                    phase: c.phase,
                })
                .collect(),
            hs: display(w.hs),
            tp: display(w.tp),
            heading: display(w.heading),
        }
    }
}

impl TryFrom<&WaveFieldJson> for WaveField {
    type Error = ConversionError;

    /// Fails on an unknown version or more than [`MAX_WAVE_COMPONENTS`] components.
    fn try_from(json: &WaveFieldJson) -> Result<Self, ConversionError> {
        let mut out = WaveField::default();
        out.fill_from(json)?;
        Ok(out)
    }
}
