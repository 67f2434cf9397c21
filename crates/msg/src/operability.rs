//! The daemon's operability answers: per operation, go/no-go now, the probability that every
//! limit holds over the operation's window starting at each lead, each limit's exceedance
//! probability, the next quiescent window, and the operating point's forecast motion (mean and
//! calibrated spread) — as an iceoryx2 payload ([`Operability`]) and its JSON twin
//! ([`OperabilityJson`], the `/operability` channel, `schemas/operability.schema.json`).
//!
//! One message per forecast, with the forecast's `seq`, `t`, `dt` and quality flags. Sample
//! `i` of a series is lead `i · dt` (sample 0 the nowcast at `t`): `samples = horizon + 1`. A
//! window starting at sample `s` spans samples `s..=s + window`, so `starts = samples − window`
//! window starts fit in the horizon (0 when the window is longer than it).
//!
//! Sizes: at most [`MAX_OPERATIONS`] operations of [`MAX_LIMITS`] limits each, [`MAX_SAMPLES`]
//! samples. The decision series (`quiet`) is f64, the exceedances and the point's motion are
//! f32 (seven digits, far beyond what a forecast knows; the payload is 100 288 bytes, not
//! 160 kB). The codes of quantities and measures are positions in [`QUANTITIES`] and
//! [`MEASURES`]; `docs/payloads.md` gives the C layout.

#[cfg(feature = "iceoryx2")]
use iceoryx2::prelude::*;
use serde::{Deserialize, Serialize};

use super::check::{check_time, finite, positive, within};
use super::forecast::{MAX_HORIZON, hex, quality, unhex};
use super::{ConversionError, ValidationError};

/// Version of the operability message this build writes.
pub const OPERABILITY_VERSION: u32 = 1;
/// Operations a message holds (payload array length).
pub const MAX_OPERATIONS: usize = 6;
/// Limits per operation a message holds.
pub const MAX_LIMITS: usize = 6;
/// Samples per series: the nowcast and every horizon step.
pub const MAX_SAMPLES: usize = MAX_HORIZON + 1;
/// Bytes of a name (UTF-8, NUL-padded; at most `NAME_BYTES − 1` used, so a C string ends).
pub const NAME_BYTES: usize = 32;
/// The quantities of a point's forecast motion: the first four of [`QUANTITIES`].
pub const POINT_QUANTITIES: usize = 4;
/// JSON Schema of the `/operability` channel ([`OperabilityJson`]).
pub const OPERABILITY_SCHEMA: &str = include_str!("../schemas/operability.schema.json");
/// Schema name of [`OPERABILITY_SCHEMA`].
pub const OPERABILITY_SCHEMA_NAME: &str = "shipcast.Operability.v1";

/// Quantities at a point with the unit of their values and limits, by code (a limit's
/// `quantity`): `vertical_displacement` m (heave plus what roll and pitch add, up +),
/// `vertical_velocity` m/s, `vertical_acceleration` g, `lateral_acceleration` g (the specific
/// force across the deck, port +), `roll`, `pitch` deg, `inclination` deg (the deck's tilt).
/// `docs/operability.md` defines each.
pub const QUANTITIES: [(&str, &str); 7] = [
    ("vertical_displacement", "m"),
    ("vertical_velocity", "m/s"),
    ("vertical_acceleration", "g"),
    ("lateral_acceleration", "g"),
    ("roll", "deg"),
    ("pitch", "deg"),
    ("inclination", "deg"),
];
/// How a limit bounds its quantity over a window, by code: `amplitude` (`|q| ≤ value` at every
/// sample), `rms` (the RMS over the window ≤ value).
pub const MEASURES: [&str; 2] = ["amplitude", "rms"];
/// Code of [`MEASURES`]`[0]`.
pub const MEASURE_AMPLITUDE: u32 = 0;
/// Code of [`MEASURES`]`[1]`.
pub const MEASURE_RMS: u32 = 1;

/// One operation's answer (a slot of [`Operability::slots`], 16 704 bytes).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "iceoryx2", derive(ZeroCopySend))]
#[repr(C)]
pub struct OperationSlot {
    /// The quiet time the operation needs (s).
    pub window_s: f64,
    /// The probability with which every limit must hold over the window.
    pub probability_required: f64,
    /// `quiet[0]`: the probability that every limit holds over the window starting now (0
    /// when the window does not fit in the horizon).
    pub quiet_now: f64,
    /// The next quiescent window's start and end (data time, s) and the probability that
    /// every limit holds over all of it; meaningful when `has_next` is 1.
    pub next_start: f64,
    pub next_end: f64,
    pub next_probability: f64,
    /// The operating point's body offset from the CG (m; x forward, y to port, z up).
    pub offset: [f64; 3],
    /// Each limit's value, in its quantity's unit ([`QUANTITIES`]).
    pub limit_value: [f64; MAX_LIMITS],
    /// The operation's name (UTF-8, NUL-padded).
    pub name: [u8; NAME_BYTES],
    /// The point's name (UTF-8, NUL-padded).
    pub point: [u8; NAME_BYTES],
    /// 1: `quiet_now ≥ probability_required` (go); 0: no-go.
    pub go_now: u32,
    /// 1: a next quiescent window was found within the horizon; 0: none.
    pub has_next: u32,
    /// The window in samples (`round(window_s / dt)`).
    pub window: u32,
    /// Window starts in the horizon (`samples − window`, or 0): the length of `quiet` and of
    /// an RMS limit's `exceed`.
    pub starts: u32,
    /// Limits filled (1..=[`MAX_LIMITS`]).
    pub limits: u32,
    /// Padding, zero.
    pub reserved: u32,
    /// Each limit's quantity (a position in [`QUANTITIES`]).
    pub limit_quantity: [u32; MAX_LIMITS],
    /// Each limit's measure ([`MEASURE_AMPLITUDE`] or [`MEASURE_RMS`]).
    pub limit_measure: [u32; MAX_LIMITS],
    /// Per window start `s < starts`: the probability that every limit holds over samples
    /// `s..=s + window`.
    pub quiet: [f64; MAX_SAMPLES],
    /// Per limit: the probability that it is exceeded, per sample (amplitude: `samples`
    /// values) or per window start (RMS: `starts` values).
    pub exceed: [[f32; MAX_SAMPLES]; MAX_LIMITS],
    /// The point's motion per quantity (the first [`POINT_QUANTITIES`] of [`QUANTITIES`]) and
    /// sample: the members' mean.
    pub motion_mean: [[f32; MAX_SAMPLES]; POINT_QUANTITIES],
    /// The members' population standard deviation (the calibrated spread).
    pub motion_std: [[f32; MAX_SAMPLES]; POINT_QUANTITIES],
}

impl Default for OperationSlot {
    fn default() -> Self {
        Self {
            window_s: 0.0,
            probability_required: 0.0,
            quiet_now: 0.0,
            next_start: 0.0,
            next_end: 0.0,
            next_probability: 0.0,
            offset: [0.0; 3],
            limit_value: [0.0; MAX_LIMITS],
            name: [0; NAME_BYTES],
            point: [0; NAME_BYTES],
            go_now: 0,
            has_next: 0,
            window: 0,
            starts: 0,
            limits: 0,
            reserved: 0,
            limit_quantity: [0; MAX_LIMITS],
            limit_measure: [0; MAX_LIMITS],
            quiet: [0.0; MAX_SAMPLES],
            exceed: [[0.0; MAX_SAMPLES]; MAX_LIMITS],
            motion_mean: [[0.0; MAX_SAMPLES]; POINT_QUANTITIES],
            motion_std: [[0.0; MAX_SAMPLES]; POINT_QUANTITIES],
        }
    }
}

/// One forecast's operability answers (iceoryx2 payload, 100 288 bytes).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "iceoryx2",
    derive(ZeroCopySend),
    type_name("shipcast::Operability.v1")
)]
#[repr(C)]
pub struct Operability {
    /// [`OPERABILITY_VERSION`].
    pub version: u32,
    /// The forecast's [`quality`] bits (a warming-up or stale forecast's answers are too).
    pub quality: u32,
    /// The forecast's `seq`.
    pub seq: u64,
    /// The forecast's issue time (s).
    pub t: f64,
    /// The sample step (s), the forecast's `dt`.
    pub dt: f64,
    /// Samples per series (`horizon + 1`, at most [`MAX_SAMPLES`]).
    pub samples: u32,
    /// Ensemble members the probabilities are shares of.
    pub members: u32,
    /// Slots filled (at most [`MAX_OPERATIONS`]), in the configuration's (name) order.
    pub operations: u32,
    /// Padding, zero.
    pub reserved: u32,
    /// The model's identity (as the forecast's).
    pub model_id: [u8; 16],
    pub slots: [OperationSlot; MAX_OPERATIONS],
}

impl Default for Operability {
    fn default() -> Self {
        Self {
            version: OPERABILITY_VERSION,
            quality: 0,
            seq: 0,
            t: 0.0,
            dt: 0.0,
            samples: 0,
            members: 0,
            operations: 0,
            reserved: 0,
            model_id: [0; 16],
            slots: [OperationSlot::default(); MAX_OPERATIONS],
        }
    }
}

/// Writes `s` into a NUL-padded name (cut at [`NAME_BYTES`] − 1 bytes, on a character
/// boundary).
pub fn put_name(dst: &mut [u8; NAME_BYTES], s: &str) {
    let mut n = s.len().min(NAME_BYTES - 1);
    while !s.is_char_boundary(n) {
        n -= 1;
    }
    dst.fill(0);
    dst[..n].copy_from_slice(&s.as_bytes()[..n]);
}

/// The name in a NUL-padded field (invalid UTF-8 replaced).
pub fn name_of(b: &[u8; NAME_BYTES]) -> String {
    let n = b.iter().position(|&c| c == 0).unwrap_or(NAME_BYTES);
    String::from_utf8_lossy(&b[..n]).into_owned()
}

// ---------------------------------------------------------------------------------------------
// JSON twin
// ---------------------------------------------------------------------------------------------

/// The next quiescent window (data times, s).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WindowJson {
    pub start: f64,
    pub end: f64,
    /// The probability that every limit holds over all of it.
    pub probability: f64,
}

/// One limit and its exceedance probabilities.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LimitJson {
    /// A name of [`QUANTITIES`].
    pub quantity: String,
    /// `amplitude` or `rms`.
    pub measure: String,
    pub value: f64,
    /// The quantity's unit.
    pub unit: String,
    /// Per sample (amplitude) or window start (RMS).
    pub exceed: Vec<f64>,
}

/// One quantity of the point's forecast motion.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotionJson {
    pub quantity: String,
    pub unit: String,
    /// Per sample: the members' mean and population standard deviation.
    pub mean: Vec<f64>,
    pub std: Vec<f64>,
}

/// One operation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OperationJson {
    pub name: String,
    pub point: String,
    /// Body offset of the point from the CG (m).
    pub offset: [f64; 3],
    pub window_s: f64,
    /// The window in samples.
    pub window: u32,
    pub probability_required: f64,
    pub go_now: bool,
    pub quiet_now: f64,
    /// Absent when no window in the horizon is quiet with the required probability.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub next_window: Option<WindowJson>,
    /// Per window start (lead `i · dt`).
    pub quiet: Vec<f64>,
    pub limits: Vec<LimitJson>,
    /// The first [`POINT_QUANTITIES`] quantities, in [`QUANTITIES`] order.
    pub motion: Vec<MotionJson>,
}

/// The JSON twin of [`Operability`] (`/operability` channel).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OperabilityJson {
    pub version: u32,
    pub seq: u64,
    pub t: f64,
    pub dt: f64,
    pub samples: u32,
    pub members: u32,
    /// Model identity (32 hex digits).
    pub model_id: String,
    /// Names of the forecast's [`quality`] flags.
    pub quality: Vec<String>,
    pub operations: Vec<OperationJson>,
}

impl From<&Operability> for OperabilityJson {
    fn from(o: &Operability) -> Self {
        let samples = (o.samples as usize).min(MAX_SAMPLES);
        let ops = (o.operations as usize).min(MAX_OPERATIONS);
        Self {
            version: o.version,
            seq: o.seq,
            t: o.t,
            dt: o.dt,
            samples: samples as u32,
            members: o.members,
            model_id: hex(&o.model_id),
            quality: quality::names(o.quality),
            operations: o.slots[..ops]
                .iter()
                .map(|s| slot_json(s, samples))
                .collect(),
        }
    }
}

fn slot_json(s: &OperationSlot, samples: usize) -> OperationJson {
    let starts = (s.starts as usize).min(samples);
    let limits = (s.limits as usize).min(MAX_LIMITS);
    let wide = |v: &[f32]| v.iter().map(|&x| f64::from(x)).collect::<Vec<f64>>();
    OperationJson {
        name: name_of(&s.name),
        point: name_of(&s.point),
        offset: s.offset,
        window_s: s.window_s,
        window: s.window,
        probability_required: s.probability_required,
        go_now: s.go_now != 0,
        quiet_now: s.quiet_now,
        next_window: (s.has_next != 0).then_some(WindowJson {
            start: s.next_start,
            end: s.next_end,
            probability: s.next_probability,
        }),
        quiet: s.quiet[..starts].to_vec(),
        limits: (0..limits)
            .map(|i| {
                let q = QUANTITIES.get(s.limit_quantity[i] as usize);
                let rms = s.limit_measure[i] == MEASURE_RMS;
                LimitJson {
                    quantity: q.map_or("unknown", |q| q.0).to_owned(),
                    measure: MEASURES[rms as usize].to_owned(),
                    value: s.limit_value[i],
                    unit: q.map_or("", |q| q.1).to_owned(),
                    exceed: wide(&s.exceed[i][..if rms { starts } else { samples }]),
                }
            })
            .collect(),
        motion: (0..POINT_QUANTITIES)
            .map(|k| MotionJson {
                quantity: QUANTITIES[k].0.to_owned(),
                unit: QUANTITIES[k].1.to_owned(),
                mean: wide(&s.motion_mean[k][..samples]),
                std: wide(&s.motion_std[k][..samples]),
            })
            .collect(),
    }
}

fn shape(field: String, reason: String) -> ValidationError {
    ValidationError::Shape { field, reason }
}

/// `values` has `len` probabilities in [0, 1].
fn probabilities(field: &str, values: &[f64], len: usize) -> Result<(), ValidationError> {
    if values.len() != len {
        return Err(shape(
            field.to_owned(),
            format!("{} values, expected {len}", values.len()),
        ));
    }
    for (i, &v) in values.iter().enumerate() {
        within(|| format!("{field}[{i}]"), v, 0.0, 1.0, "")?;
    }
    Ok(())
}

fn check_name(field: String, name: &str) -> Result<(), ValidationError> {
    if name.is_empty() || name.len() >= NAME_BYTES || name.contains('\0') {
        return Err(shape(
            field,
            format!("{name:?} must be 1 to {} bytes without NUL", NAME_BYTES - 1),
        ));
    }
    Ok(())
}

impl OperationJson {
    fn validate(&self, samples: usize, t: f64, dt: f64) -> Result<(), ValidationError> {
        let at = |f: &str| format!("operations[{}].{f}", self.name);
        check_name("operations[].name".to_owned(), &self.name)?;
        check_name(at("point"), &self.point)?;
        for (i, &v) in self.offset.iter().enumerate() {
            finite(|| at(&format!("offset[{i}]")), v)?;
        }
        positive(|| at("window_s"), self.window_s)?;
        within(
            || at("probability_required"),
            self.probability_required,
            f64::MIN_POSITIVE,
            1.0,
            "",
        )?;
        let starts = samples.saturating_sub(self.window as usize);
        probabilities(&at("quiet"), &self.quiet, starts)?;
        within(|| at("quiet_now"), self.quiet_now, 0.0, 1.0, "")?;
        let first = self.quiet.first().copied().unwrap_or(0.0);
        if self.quiet_now != first {
            return Err(shape(
                at("quiet_now"),
                format!("{} is not quiet[0] = {first}", self.quiet_now),
            ));
        }
        let go = !self.quiet.is_empty() && first >= self.probability_required;
        if self.go_now != go {
            return Err(shape(
                at("go_now"),
                format!(
                    "{} with quiet_now {} against the required {}",
                    self.go_now, self.quiet_now, self.probability_required
                ),
            ));
        }
        if let Some(w) = &self.next_window {
            let last = t + samples.saturating_sub(1) as f64 * dt;
            within(
                || at("next_window.start"),
                w.start,
                t - 1e-9,
                last + 1e-9,
                "s",
            )?;
            within(|| at("next_window.end"), w.end, w.start, last + 1e-9, "s")?;
            within(
                || at("next_window.probability"),
                w.probability,
                self.probability_required,
                1.0,
                "",
            )?;
        }
        if self.limits.is_empty() || self.limits.len() > MAX_LIMITS {
            return Err(shape(
                at("limits"),
                format!("{} limits, expected 1..={MAX_LIMITS}", self.limits.len()),
            ));
        }
        for (i, l) in self.limits.iter().enumerate() {
            let field = |f: &str| at(&format!("limits[{i}].{f}"));
            let Some((_, unit)) = QUANTITIES.iter().find(|(n, _)| *n == l.quantity) else {
                return Err(shape(
                    field("quantity"),
                    format!("{:?} is not a known quantity", l.quantity),
                ));
            };
            if l.unit != *unit {
                return Err(shape(
                    field("unit"),
                    format!("{:?} is not {}'s unit {unit:?}", l.unit, l.quantity),
                ));
            }
            let len = match l.measure.as_str() {
                "amplitude" => samples,
                "rms" => starts,
                m => {
                    return Err(shape(
                        field("measure"),
                        format!("{m:?} is not amplitude or rms"),
                    ));
                }
            };
            positive(|| field("value"), l.value)?;
            probabilities(&field("exceed"), &l.exceed, len)?;
        }
        if self.motion.len() != POINT_QUANTITIES {
            return Err(shape(
                at("motion"),
                format!(
                    "{} quantities, expected {POINT_QUANTITIES}",
                    self.motion.len()
                ),
            ));
        }
        for (k, m) in self.motion.iter().enumerate() {
            let field = |f: &str| at(&format!("motion[{k}].{f}"));
            if (m.quantity.as_str(), m.unit.as_str()) != QUANTITIES[k] {
                return Err(shape(
                    field("quantity"),
                    format!(
                        "{} {} is not {} {}",
                        m.quantity, m.unit, QUANTITIES[k].0, QUANTITIES[k].1
                    ),
                ));
            }
            if m.mean.len() != samples || m.std.len() != samples {
                return Err(shape(
                    field("mean"),
                    format!(
                        "{} means and {} stds, expected {samples}",
                        m.mean.len(),
                        m.std.len()
                    ),
                ));
            }
            for (i, &v) in m.mean.iter().enumerate() {
                finite(|| field(&format!("mean[{i}]")), v)?;
            }
            for (i, &v) in m.std.iter().enumerate() {
                within(|| field(&format!("std[{i}]")), v, 0.0, f64::MAX, "")?;
            }
        }
        Ok(())
    }
}

impl OperabilityJson {
    /// Checks the version, the times, the shapes (every series as long as its counts say),
    /// that probabilities are in [0, 1] and spreads ≥ 0, that go-now agrees with the quiet
    /// probability and the next window lies in the horizon. The error names the field
    /// ("operations[crane_lift].limits[1].exceed[3] = 1.5 …").
    pub fn validate(&self) -> Result<(), ValidationError> {
        ValidationError::check_version(self.version, OPERABILITY_VERSION)?;
        check_time(self.t)?;
        positive("dt", self.dt)?;
        let samples = self.samples as usize;
        if samples > MAX_SAMPLES {
            return Err(shape(
                "samples".to_owned(),
                format!("{samples} exceed the maximum of {MAX_SAMPLES}"),
            ));
        }
        if self.operations.len() > MAX_OPERATIONS {
            return Err(shape(
                "operations".to_owned(),
                format!(
                    "{} operations exceed the maximum of {MAX_OPERATIONS}",
                    self.operations.len()
                ),
            ));
        }
        for op in &self.operations {
            op.validate(samples, self.t, self.dt)?;
        }
        Ok(())
    }
}

impl TryFrom<&OperabilityJson> for Operability {
    type Error = ConversionError;

    fn try_from(j: &OperabilityJson) -> Result<Self, ConversionError> {
        ConversionError::check_version("operability", j.version, OPERABILITY_VERSION)?;
        let cap = |what: String, count: usize, max: usize| {
            if count > max {
                Err(ConversionError::Capacity {
                    message: "operability",
                    what,
                    count,
                    max,
                })
            } else {
                Ok(())
            }
        };
        let samples = j.samples as usize;
        cap("samples".into(), samples, MAX_SAMPLES)?;
        cap("operations".into(), j.operations.len(), MAX_OPERATIONS)?;
        let mut o = Operability {
            quality: quality::from_known_names(&j.quality),
            seq: j.seq,
            t: j.t,
            dt: j.dt,
            samples: j.samples,
            members: j.members,
            operations: j.operations.len() as u32,
            model_id: unhex(&j.model_id).unwrap_or([0; 16]),
            ..Operability::default()
        };
        for (op, s) in j.operations.iter().zip(o.slots.iter_mut()) {
            let field = |f: &str| format!("operations[{}].{f}", op.name);
            cap(field("limits"), op.limits.len(), MAX_LIMITS)?;
            cap(field("quiet"), op.quiet.len(), samples)?;
            put_name(&mut s.name, &op.name);
            put_name(&mut s.point, &op.point);
            s.offset = op.offset;
            s.window_s = op.window_s;
            s.window = op.window;
            s.probability_required = op.probability_required;
            s.go_now = op.go_now as u32;
            s.quiet_now = op.quiet_now;
            if let Some(w) = &op.next_window {
                s.has_next = 1;
                (s.next_start, s.next_end, s.next_probability) = (w.start, w.end, w.probability);
            }
            s.starts = op.quiet.len() as u32;
            s.quiet[..op.quiet.len()].copy_from_slice(&op.quiet);
            s.limits = op.limits.len() as u32;
            for (i, l) in op.limits.iter().enumerate() {
                cap(
                    field(&format!("limits[{i}].exceed")),
                    l.exceed.len(),
                    samples,
                )?;
                s.limit_quantity[i] = QUANTITIES
                    .iter()
                    .position(|(n, _)| *n == l.quantity)
                    .unwrap_or(QUANTITIES.len()) as u32;
                s.limit_measure[i] = (l.measure == MEASURES[1]) as u32;
                s.limit_value[i] = l.value;
                for (d, &v) in s.exceed[i].iter_mut().zip(&l.exceed) {
                    *d = v as f32;
                }
            }
            for (k, m) in op.motion.iter().take(POINT_QUANTITIES).enumerate() {
                cap(
                    field(&format!("motion[{k}]")),
                    m.mean.len().max(m.std.len()),
                    samples,
                )?;
                for (d, &v) in s.motion_mean[k].iter_mut().zip(&m.mean) {
                    *d = v as f32;
                }
                for (d, &v) in s.motion_std[k].iter_mut().zip(&m.std) {
                    *d = v as f32;
                }
            }
        }
        Ok(o)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A filled payload: two operations, one with a next window, 5 samples, window 2.
    pub(crate) fn sample() -> Operability {
        let mut o = Operability {
            quality: quality::WARMING_UP,
            seq: 9,
            t: 100.0,
            dt: 0.5,
            samples: 5,
            members: 4,
            operations: 2,
            model_id: [0x5a; 16],
            ..Operability::default()
        };
        for (i, s) in o.slots[..2].iter_mut().enumerate() {
            put_name(&mut s.name, ["crane_lift", "helicopter_landing"][i]);
            put_name(&mut s.point, ["crane_tip", "helideck"][i]);
            s.offset = [-55.0, 0.0, 4.5];
            s.window_s = 1.0;
            s.window = 2;
            s.starts = 3;
            s.probability_required = 0.75;
            s.quiet[..3].copy_from_slice(&[0.5, 0.75, 1.0]);
            s.quiet_now = 0.5;
            s.limits = 2;
            s.limit_quantity[..2].copy_from_slice(&[4, 1]);
            s.limit_measure[..2].copy_from_slice(&[MEASURE_RMS, MEASURE_AMPLITUDE]);
            s.limit_value[..2].copy_from_slice(&[2.5, 1.0]);
            s.exceed[0][..3].copy_from_slice(&[0.25, 0.0, 0.0]);
            s.exceed[1][..5].copy_from_slice(&[0.5, 0.25, 0.0, 0.0, 0.0]);
            for k in 0..POINT_QUANTITIES {
                for j in 0..5 {
                    s.motion_mean[k][j] = (k * 10 + j) as f32 * 0.125;
                    s.motion_std[k][j] = 0.0625 * j as f32;
                }
            }
        }
        let s = &mut o.slots[1];
        s.has_next = 1;
        (s.next_start, s.next_end, s.next_probability) = (100.5, 102.0, 0.75);
        o
    }

    #[test]
    fn operability_round_trips_through_json() {
        let o = sample();
        let j = OperabilityJson::from(&o);
        j.validate().unwrap();
        assert_eq!(j.operations[0].limits[0].quantity, "roll");
        assert_eq!(j.operations[0].limits[0].exceed.len(), 3, "RMS: per start");
        assert_eq!(
            j.operations[0].limits[1].exceed.len(),
            5,
            "amplitude: per sample"
        );
        assert_eq!(j.operations[0].next_window, None);
        let text = serde_json::to_string(&j).unwrap();
        assert!(!text.contains("null"), "no nulls for the viewers: {text}");
        let back: OperabilityJson = serde_json::from_str(&text).unwrap();
        assert_eq!(Operability::try_from(&back).unwrap(), o);
    }

    #[test]
    fn validation_names_the_field() {
        let good = OperabilityJson::from(&sample());
        let e = |f: &dyn Fn(&mut OperabilityJson)| {
            let mut j = good.clone();
            f(&mut j);
            j.validate().unwrap_err().to_string()
        };
        let m = e(&|j| j.operations[1].limits[0].exceed[2] = 1.5);
        assert!(
            m.contains("operations[helicopter_landing].limits[0].exceed[2]"),
            "{m}"
        );
        let m = e(&|j| j.operations[0].go_now = true);
        assert!(m.contains("operations[crane_lift].go_now"), "{m}");
        let m = e(&|j| j.operations[0].motion[2].std[1] = -0.1);
        assert!(m.contains("motion[2].std[1]"), "{m}");
        let m = e(&|j| {
            j.operations[0].quiet.pop();
        });
        assert!(m.contains("quiet"), "{m}");
        let m = e(&|j| {
            j.operations[1].next_window = Some(WindowJson {
                start: 101.0,
                end: 100.5,
                probability: 0.8,
            })
        });
        assert!(m.contains("next_window.end"), "{m}");
        let m = e(&|j| j.operations[0].limits[1].unit = "m".into());
        assert!(m.contains("limits[1].unit"), "{m}");
        let m = e(&|j| j.operations[0].motion[0].mean[0] = f64::NAN);
        assert!(m.contains("motion[0].mean[0]"), "{m}");
        let m = e(&|j| j.version = 2);
        assert!(m.contains("version 2"), "{m}");
    }

    #[test]
    fn names_are_cut_on_a_character_boundary() {
        let mut b = [0u8; NAME_BYTES];
        put_name(&mut b, &"é".repeat(20));
        assert_eq!(name_of(&b), "é".repeat(15));
        put_name(&mut b, "deck");
        assert_eq!(name_of(&b), "deck");
    }

    #[test]
    fn payload_size_is_the_documented_one() {
        // docs/payloads.md gives these to clients in other languages.
        assert_eq!(std::mem::size_of::<OperationSlot>(), 16_704);
        assert_eq!(std::mem::size_of::<Operability>(), 100_288);
        assert_eq!(std::mem::align_of::<Operability>(), 8);
    }
}
