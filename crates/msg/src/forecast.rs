//! The daemon's forecast, as an iceoryx2 payload and its JSON twin (the status is
//! [`super::status`]'s).
//!
//! [`Forecast`] carries, for one tick issued at data time `t`, the nowcast and per DoF and
//! horizon step `h = 1..=horizon` (data time `t + h dt`) the MC-dropout ensemble's mean and
//! standard deviation in SI units, the ensemble size, the model's identity and [`quality`]
//! flags. It is `#[repr(C)]`, fixed-size, versioned by type name (`docs/payloads.md` gives the C
//! layout for clients in other languages), with one conversion each way to its JSON twin
//! ([`ForecastJson`]) for MCAP.
//! DoF order is the model's: `u, v, heave, roll, pitch` and `yaw` (course-keeping) or
//! `yaw_rate` (turning), units `m/s, m/s, m, rad, rad, rad | rad/s`.

#[cfg(feature = "iceoryx2")]
use iceoryx2::prelude::*;
use serde::{Deserialize, Serialize};

use super::{ConversionError, ValidationError};

/// Version of the forecast message this build writes.
pub const FORECAST_VERSION: u32 = 1;
/// DoFs in a forecast.
pub const FORECAST_DOFS: usize = 6;
/// Most horizon steps a forecast holds (payload array length).
pub const MAX_HORIZON: usize = 256;
/// JSON Schema of the `/forecast` channel ([`ForecastJson`]).
pub const FORECAST_SCHEMA: &str = include_str!("../schemas/forecast.schema.json");
/// Schema name of [`FORECAST_SCHEMA`].
pub const FORECAST_SCHEMA_NAME: &str = "shipcast.Forecast.v1";
/// Bits of [`Forecast::quality`]. Zero means a good forecast.
pub mod quality {
    /// The LSTM state has not yet forgotten its initial zeros (first ticks after start or a
    /// resynchronisation).
    pub const WARMING_UP: u32 = 1 << 0;
    /// The latest accepted ship state is older than the configured age: the pose is dead
    /// reckoned from it.
    pub const STALE_SHIP_STATE: u32 = 1 << 1;
    /// The latest accepted wave field is older than the configured age.
    pub const STALE_WAVE_FIELD: u32 = 1 << 2;
    /// Inputs were rejected since the previous tick, or the tick ran late.
    pub const DEGRADED: u32 = 1 << 3;
    /// Part of the horizon lies outside the wave field's prediction zone (steps past
    /// `valid_steps`).
    pub const OUTSIDE_PREDICTION_ZONE: u32 = 1 << 4;
    /// The published σ is the raw MC-dropout spread: the model has no `calibration` block
    /// (`shipcast calibrate`), and that spread under-covers the truth ahead of the nowcast.
    /// Clear: σ is calibrated by DoF and lead so that ±2σ holds the truth about 95 % of the
    /// time on the calibration voyages.
    pub const UNCALIBRATED_SIGMA: u32 = 1 << 5;
    /// The live conditions (sea, heading, speed, what the probes see) lie outside the model's
    /// training envelope by more than the configured margin: the status names the quantity
    /// and how far (`[verification]`, `model.json`'s `envelope`).
    pub const OUTSIDE_ENVELOPE: u32 = 1 << 6;
    /// The daemon's own running nowcast skill (its forecasts scored against the ship states
    /// that came true, over the last minute or so) is below the configured threshold for at
    /// least one DoF: the model is wrong now, whatever its σ says.
    pub const LIVE_SKILL_LOW: u32 = 1 << 7;
    /// The online σ scale has moved far (beyond `[verification] adapted_factor`) from the
    /// offline calibration for at least one DoF and lead: the published σ holds, the model's
    /// own idea of its error did not.
    pub const SIGMA_ADAPTED: u32 = 1 << 8;
    /// The daemon was short of time (its ticks took more than `[shed] busy` of the wall
    /// clock, or it fell behind the data clock): this forecast was rolled out with fewer
    /// members (`members`) or a shorter horizon (`horizon`) than configured, to keep the
    /// deadline; `/status` says what was shed. The nowcast is from every member.
    pub const LOAD_SHED: u32 = 1 << 9;
    /// Every flag, with its name (for logs and the JSON twin).
    pub const NAMES: [(u32, &str); 10] = [
        (WARMING_UP, "warming_up"),
        (STALE_SHIP_STATE, "stale_ship_state"),
        (STALE_WAVE_FIELD, "stale_wave_field"),
        (DEGRADED, "degraded"),
        (OUTSIDE_PREDICTION_ZONE, "outside_prediction_zone"),
        (UNCALIBRATED_SIGMA, "uncalibrated_sigma"),
        (OUTSIDE_ENVELOPE, "outside_envelope"),
        (LIVE_SKILL_LOW, "live_skill_low"),
        (SIGMA_ADAPTED, "sigma_adapted"),
        (LOAD_SHED, "load_shed"),
    ];

    /// Every flag in words for the crew (the crew page's legend and its list of what is wrong
    /// now), in [`NAMES`]' order: what it means for trusting the forecast, not how it is made.
    pub const WORDS: [(u32, &str); 10] = [
        (
            WARMING_UP,
            "Warming up: the forecast has not settled since the start",
        ),
        (
            STALE_SHIP_STATE,
            "Stale ship state: the ship's own motion is not arriving",
        ),
        (
            STALE_WAVE_FIELD,
            "Stale wave field: the wave measurement is not arriving",
        ),
        (
            DEGRADED,
            "Degraded: inputs were refused or the forecast ran late",
        ),
        (
            OUTSIDE_PREDICTION_ZONE,
            "Waves beyond the horizon unmeasured: the later part of the forecast is a guess",
        ),
        (
            UNCALIBRATED_SIGMA,
            "Uncertainty not calibrated: the band is too narrow ahead",
        ),
        (
            OUTSIDE_ENVELOPE,
            "Forecast outside its training conditions: do not rely on it",
        ),
        (
            LIVE_SKILL_LOW,
            "The forecast has been wrong over the last minute: do not rely on it",
        ),
        (
            SIGMA_ADAPTED,
            "The band was widened: the forecast has been less accurate than it claimed",
        ),
        (
            LOAD_SHED,
            "Reduced forecast: fewer members or a shorter horizon to keep up",
        ),
    ];

    /// The crew's words for flag `bit` (one of [`NAMES`]), `None` for another value.
    pub fn words(bit: u32) -> Option<&'static str> {
        WORDS.iter().find(|(b, _)| *b == bit).map(|(_, w)| *w)
    }

    /// The names of the bits set in `bits`.
    pub fn names(bits: u32) -> Vec<String> {
        NAMES
            .iter()
            .filter(|(b, _)| bits & b != 0)
            .map(|(_, n)| (*n).to_owned())
            .collect()
    }

    /// The bits of the known names in `names`; an unknown name is dropped (a twin read with a
    /// flag this build does not know still converts).
    pub fn from_known_names(names: &[String]) -> u32 {
        names
            .iter()
            .filter_map(|n| from_names(std::slice::from_ref(n)).ok())
            .fold(0, |a, b| a | b)
    }

    /// The bits of `names`; an unknown name is returned as the error.
    pub fn from_names(names: &[String]) -> Result<u32, String> {
        names.iter().try_fold(0, |acc, n| {
            NAMES
                .iter()
                .find(|(_, m)| m == n)
                .map(|(b, _)| acc | b)
                .ok_or_else(|| n.clone())
        })
    }
}

/// `outputs` of a [`Forecast`]: the last DoF is yaw (rad).
pub const OUTPUTS_COURSE_KEEPING: u32 = 0;
/// `outputs` of a [`Forecast`]: the last DoF is the yaw rate (rad/s).
pub const OUTPUTS_TURNING: u32 = 1;

/// One tick's forecast (iceoryx2 payload, 24 744 bytes).
///
/// `mean[d][h - 1]` and `std[d][h - 1]` are DoF `d` at data time `t + h dt`, `h = 1..=horizon`;
/// slots past `horizon` are zero. The standard deviation is the ensemble's (population, over
/// `members`); with one member or dropout off it is 0.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "iceoryx2",
    derive(ZeroCopySend),
    type_name("shipcast::Forecast.v1")
)]
#[repr(C)]
pub struct Forecast {
    /// [`FORECAST_VERSION`].
    pub version: u32,
    /// [`quality`] bits; 0 is a good forecast.
    pub quality: u32,
    /// Tick number since the daemon started (also the MCAP sequence).
    pub seq: u64,
    /// Issue time: the tick's data time (s).
    pub t: f64,
    /// Horizon step (s), the model's sample period.
    pub dt: f64,
    /// Number of horizon steps filled (at most [`MAX_HORIZON`]).
    pub horizon: u32,
    /// Ensemble members.
    pub members: u32,
    /// [`OUTPUTS_COURSE_KEEPING`] or [`OUTPUTS_TURNING`].
    pub outputs: u32,
    /// Ticks left until the warm-up ends (0 once warm).
    pub warmup_remaining: u32,
    /// Horizon steps inside the wave field's prediction zone: steps `1..=valid_steps` (and the
    /// nowcast) have every probe inside it at their time; 0 if the nowcast is outside. Equal to
    /// `horizon` for a received field of components (no zone); a field reconstructed from a
    /// wave sensor carries its zone (`daemon::tick::valid_steps`).
    pub valid_steps: u32,
    /// Padding, zero.
    pub reserved: u32,
    /// The model's identity: the first 16 bytes of the SHA-256 of its `model.json` and weights.
    pub model_id: [u8; 16],
    /// Nowcast mean per DoF at `t`.
    pub nowcast_mean: [f64; FORECAST_DOFS],
    /// Nowcast standard deviation per DoF at `t`.
    pub nowcast_std: [f64; FORECAST_DOFS],
    /// Ensemble mean per DoF and horizon step.
    pub mean: [[f64; MAX_HORIZON]; FORECAST_DOFS],
    /// Ensemble standard deviation per DoF and horizon step.
    pub std: [[f64; MAX_HORIZON]; FORECAST_DOFS],
}

impl Default for Forecast {
    fn default() -> Self {
        Self {
            version: FORECAST_VERSION,
            quality: 0,
            seq: 0,
            t: 0.0,
            dt: 0.0,
            horizon: 0,
            members: 0,
            outputs: OUTPUTS_COURSE_KEEPING,
            warmup_remaining: 0,
            valid_steps: 0,
            reserved: 0,
            model_id: [0; 16],
            nowcast_mean: [0.0; FORECAST_DOFS],
            nowcast_std: [0.0; FORECAST_DOFS],
            mean: [[0.0; MAX_HORIZON]; FORECAST_DOFS],
            std: [[0.0; MAX_HORIZON]; FORECAST_DOFS],
        }
    }
}

/// Mean and standard deviation of one DoF over the horizon.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DofForecastJson {
    /// DoF name (`heave`, …).
    pub name: String,
    /// SI unit (`m`, `rad`, …).
    pub unit: String,
    /// Nowcast mean at `t`.
    pub nowcast_mean: f64,
    /// Nowcast standard deviation at `t`.
    pub nowcast_std: f64,
    /// Mean at `t + h dt`, `h = 1..=horizon`.
    pub mean: Vec<f64>,
    /// Standard deviation at `t + h dt`.
    pub std: Vec<f64>,
}

/// The JSON twin of [`Forecast`] (`/forecast` channel).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ForecastJson {
    pub version: u32,
    pub seq: u64,
    /// Issue time (s).
    pub t: f64,
    /// Horizon step (s).
    pub dt: f64,
    pub horizon: u32,
    pub members: u32,
    /// `course_keeping` or `turning`.
    pub outputs: String,
    /// Model identity (32 hex digits).
    pub model_id: String,
    /// Names of the [`quality`] flags set; empty for a good forecast.
    pub quality: Vec<String>,
    pub warmup_remaining: u32,
    /// Horizon steps inside the field's prediction zone (as [`Forecast::valid_steps`]).
    pub valid_steps: u32,
    /// The DoFs in model order.
    pub dofs: Vec<DofForecastJson>,
}

/// DoF names of a forecast with `outputs`.
pub fn dof_names(outputs: u32) -> [&'static str; FORECAST_DOFS] {
    let last = if outputs == OUTPUTS_TURNING {
        "yaw_rate"
    } else {
        "yaw"
    };
    ["u", "v", "heave", "roll", "pitch", last]
}

/// SI units of [`dof_names`].
pub fn dof_units(outputs: u32) -> [&'static str; FORECAST_DOFS] {
    let last = if outputs == OUTPUTS_TURNING {
        "rad/s"
    } else {
        "rad"
    };
    ["m/s", "m/s", "m", "rad", "rad", last]
}

/// Lower-case hex of `bytes` (model identities).
pub(super) fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// The 16 bytes of 32 hex digits.
pub(super) fn unhex(s: &str) -> Option<[u8; 16]> {
    if s.len() != 32 || !s.is_ascii() {
        return None;
    }
    let mut out = [0u8; 16];
    for (i, o) in out.iter_mut().enumerate() {
        *o = u8::from_str_radix(&s[2 * i..2 * i + 2], 16).ok()?;
    }
    Some(out)
}

impl From<&Forecast> for ForecastJson {
    fn from(f: &Forecast) -> Self {
        let h = (f.horizon as usize).min(MAX_HORIZON);
        let (names, units) = (dof_names(f.outputs), dof_units(f.outputs));
        Self {
            version: f.version,
            seq: f.seq,
            t: f.t,
            dt: f.dt,
            horizon: h as u32,
            members: f.members,
            outputs: if f.outputs == OUTPUTS_TURNING {
                "turning"
            } else {
                "course_keeping"
            }
            .to_owned(),
            model_id: hex(&f.model_id),
            quality: quality::names(f.quality),
            warmup_remaining: f.warmup_remaining,
            valid_steps: f.valid_steps,
            dofs: (0..FORECAST_DOFS)
                .map(|d| DofForecastJson {
                    name: names[d].to_owned(),
                    unit: units[d].to_owned(),
                    nowcast_mean: f.nowcast_mean[d],
                    nowcast_std: f.nowcast_std[d],
                    mean: f.mean[d][..h].to_vec(),
                    std: f.std[d][..h].to_vec(),
                })
                .collect(),
        }
    }
}

impl ForecastJson {
    /// Checks the shape (six DoFs, `horizon` values each) and that every number is finite.
    pub fn validate(&self) -> Result<(), ValidationError> {
        ValidationError::check_version(self.version, FORECAST_VERSION)?;
        let bad = |field: String, value: f64| ValidationError::NotFinite { field, value };
        for (name, v) in [("t", self.t), ("dt", self.dt)] {
            if !v.is_finite() {
                return Err(bad(name.to_owned(), v));
            }
        }
        if self.dofs.len() != FORECAST_DOFS || self.horizon as usize > MAX_HORIZON {
            return Err(ValidationError::TooManyComponents {
                count: self.dofs.len().max(self.horizon as usize),
                max: FORECAST_DOFS.max(MAX_HORIZON),
            });
        }
        for d in &self.dofs {
            if d.mean.len() != self.horizon as usize || d.std.len() != self.horizon as usize {
                return Err(ValidationError::TooManyComponents {
                    count: d.mean.len().max(d.std.len()),
                    max: self.horizon as usize,
                });
            }
            let all = [d.nowcast_mean, d.nowcast_std]
                .into_iter()
                .chain(d.mean.iter().copied())
                .chain(d.std.iter().copied());
            for (i, v) in all.enumerate() {
                if !v.is_finite() {
                    return Err(bad(format!("dofs[{}] value {i}", d.name), v));
                }
            }
        }
        Ok(())
    }
}

impl TryFrom<&ForecastJson> for Forecast {
    type Error = ConversionError;

    fn try_from(j: &ForecastJson) -> Result<Self, ConversionError> {
        let unknown = |found| ConversionError::UnknownVersion {
            message: "forecast",
            found,
            supported: FORECAST_VERSION,
        };
        if j.version != FORECAST_VERSION {
            return Err(unknown(j.version));
        }
        let h = j.horizon as usize;
        if h > MAX_HORIZON
            || j.dofs.len() != FORECAST_DOFS
            || j.dofs.iter().any(|d| d.mean.len() != h || d.std.len() != h)
        {
            return Err(ConversionError::TooManyComponents {
                count: h,
                max: MAX_HORIZON,
            });
        }
        let mut f = Forecast {
            seq: j.seq,
            t: j.t,
            dt: j.dt,
            horizon: j.horizon,
            members: j.members,
            outputs: if j.outputs == "turning" {
                OUTPUTS_TURNING
            } else {
                OUTPUTS_COURSE_KEEPING
            },
            // An unknown flag name is dropped rather than failing the whole forecast.
            quality: quality::from_known_names(&j.quality),
            warmup_remaining: j.warmup_remaining,
            valid_steps: j.valid_steps,
            model_id: unhex(&j.model_id).unwrap_or([0; 16]),
            ..Forecast::default()
        };
        for (d, dof) in j.dofs.iter().enumerate() {
            f.nowcast_mean[d] = dof.nowcast_mean;
            f.nowcast_std[d] = dof.nowcast_std;
            f.mean[d][..h].copy_from_slice(&dof.mean);
            f.std[d][..h].copy_from_slice(&dof.std);
        }
        Ok(f)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample_forecast() -> Forecast {
        let mut f = Forecast {
            seq: 7,
            t: 12.5,
            dt: 0.5,
            horizon: 3,
            members: 16,
            outputs: OUTPUTS_TURNING,
            quality: quality::WARMING_UP | quality::DEGRADED,
            warmup_remaining: 4,
            valid_steps: 3,
            model_id: [0xab; 16],
            ..Forecast::default()
        };
        for d in 0..FORECAST_DOFS {
            f.nowcast_mean[d] = d as f64 * 0.1;
            f.nowcast_std[d] = 0.01;
            for h in 0..3 {
                f.mean[d][h] = (d * 10 + h) as f64 / 7.0;
                f.std[d][h] = h as f64 / 3.0;
            }
        }
        f
    }

    #[test]
    fn forecast_round_trips_through_json() {
        let f = sample_forecast();
        let j = ForecastJson::from(&f);
        j.validate().unwrap();
        assert_eq!(j.dofs[5].name, "yaw_rate");
        assert_eq!(j.quality, ["warming_up", "degraded"]);
        let text = serde_json::to_string(&j).unwrap();
        let back: ForecastJson = serde_json::from_str(&text).unwrap();
        assert_eq!(Forecast::try_from(&back).unwrap(), f);
    }

    #[test]
    fn forecast_validation_names_the_value() {
        let mut j = ForecastJson::from(&sample_forecast());
        j.dofs[2].mean[1] = f64::NAN;
        let e = j.validate().unwrap_err().to_string();
        assert!(e.contains("dofs[heave]"), "{e}");
    }

    #[test]
    fn payload_sizes_are_the_documented_ones() {
        // docs/payloads.md gives these sizes to clients in other languages.
        assert_eq!(std::mem::size_of::<Forecast>(), 24_744);
        assert_eq!(std::mem::align_of::<Forecast>(), 8);
    }
}
