//! The daemon's health after every tick, as an iceoryx2 payload and its JSON twin: counters,
//! input ages, rejections by reason, the recorder's state, the live verification's series and
//! the envelope check.
//!
//! [`Status`] is `#[repr(C)]`, fixed-size, versioned by type name (`docs/payloads.md` gives the
//! C layout for clients in other languages), with one conversion each way to its JSON twin
//! ([`StatusJson`]) for MCAP.

#[cfg(feature = "iceoryx2")]
use iceoryx2::prelude::*;
use serde::{Deserialize, Serialize};

use super::forecast::{
    FORECAST_DOFS, MAX_HORIZON, OUTPUTS_COURSE_KEEPING, OUTPUTS_TURNING, dof_names, quality,
};
use super::{ConversionError, ValidationError};

/// Version of the status message this build writes.
pub const STATUS_VERSION: u32 = 6;
/// JSON Schema of the `/status` channel ([`StatusJson`]).
pub const STATUS_SCHEMA: &str = include_str!("../schemas/status.schema.json");
/// Schema name of [`STATUS_SCHEMA`].
pub const STATUS_SCHEMA_NAME: &str = "shipcast.Status.v6";
/// Leads per verification series in a [`Status`]: the nowcast and every horizon step.
pub const VERIFY_LEADS: usize = MAX_HORIZON + 1;
/// The quantities of a model's training envelope, in order, with their units
/// (`shipcast_core::model::envelope` measures them; `docs/verification.md` defines each).
pub const ENVELOPE_QUANTITIES: [(&str, &str); ENVELOPE_QUANTITY_COUNT] = [
    ("speed", "m/s"),
    ("wave_direction", "deg"),
    ("hs", "m"),
    ("mean_period", "s"),
    ("spreading", "deg"),
    ("probe_rms", "1"),
    ("encounter_period", "s"),
];
/// Number of [`ENVELOPE_QUANTITIES`].
pub const ENVELOPE_QUANTITY_COUNT: usize = 7;

/// Reasons an input message is rejected, counted per reason in [`Status`] (index = the
/// reason's position in [`REJECT_REASONS`]).
pub const REJECT_REASONS: [&str; 10] = [
    "not_finite",
    "unknown_version",
    "seq_repeated",
    "seq_backwards",
    "time_outlier",
    "no_components",
    "too_many_components",
    "invalid",
    "out_of_range",
    "implausible",
];
/// Number of [`REJECT_REASONS`].
pub const REJECT_REASON_COUNT: usize = REJECT_REASONS.len();

/// `recorder` of a [`Status`]: recording is off.
pub const RECORDER_OFF: u32 = 0;
/// `recorder` of a [`Status`]: recording.
pub const RECORDER_OK: u32 = 1;
/// `recorder` of a [`Status`]: the recorder failed (disk full, permission); the daemon goes on
/// forecasting and says so here.
pub const RECORDER_FAILED: u32 = 2;

/// The daemon's health after a tick (iceoryx2 payload).
///
/// Ages are in seconds of data time since the latest accepted message (NaN before the first).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "iceoryx2",
    derive(ZeroCopySend),
    type_name("shipcast::Status.v6")
)]
#[repr(C)]
pub struct Status {
    /// [`STATUS_VERSION`].
    pub version: u32,
    /// [`quality`] bits of the latest forecast.
    pub quality: u32,
    /// Status number (one per tick).
    pub seq: u64,
    /// Data time of the latest tick (s).
    pub t: f64,
    /// Ticks run.
    pub ticks: u64,
    /// Forecasts published (ticks with both inputs).
    pub forecasts: u64,
    /// Ticks whose compute ended after the next tick was due.
    pub late_ticks: u64,
    /// Times the data clock was reset by a new publisher far from the old time.
    pub resyncs: u64,
    /// Dead publisher nodes detected and cleaned up.
    pub dead_nodes: u64,
    /// Age of the latest ship state (s).
    pub ship_state_age: f64,
    /// Age of the latest wave field (s).
    pub wave_field_age: f64,
    /// Ship states accepted.
    pub ship_state_accepted: u64,
    /// Wave fields accepted.
    pub wave_field_accepted: u64,
    /// Ship states rejected, per [`REJECT_REASONS`].
    pub ship_state_rejected: [u64; REJECT_REASON_COUNT],
    /// Wave fields rejected, per [`REJECT_REASONS`].
    pub wave_field_rejected: [u64; REJECT_REASON_COUNT],
    /// Compute time of the latest tick (s, wall clock).
    pub tick_compute: f64,
    /// 99th percentile of the compute time over the recent ticks (s, wall clock).
    pub tick_compute_p99: f64,
    /// [`RECORDER_OFF`], [`RECORDER_OK`] or [`RECORDER_FAILED`].
    pub recorder: u32,
    /// Ensemble members.
    pub members: u32,
    /// Messages written to the recording.
    pub recorded: u64,
    /// Messages dropped because the recorder's queue was full.
    pub record_dropped: u64,
    /// Recording files opened (1 + rotations).
    pub record_files: u64,
    /// Wave-sensor records accepted.
    pub wave_record_accepted: u64,
    /// Wave-sensor records rejected, per [`REJECT_REASONS`].
    pub wave_record_rejected: [u64; REJECT_REASON_COUNT],
    /// Reconstructed wave fields taken into use (`[reconstruction]`).
    pub reconstructions: u64,
    /// Reconstructions that failed (a long gap in the records, a singular fit; logged).
    pub reconstruction_failures: u64,
    /// Compute time of the latest reconstruction (s, wall clock, on its own thread).
    pub reconstruction_compute: f64,
    /// Ticks that failed (an error of the model or its inputs): skipped, logged, nothing
    /// published.
    pub tick_failures: u64,
    /// Forecasts computed but not published because they failed the daemon's output check
    /// (not finite, negative std, outside physical bounds); logged.
    pub forecasts_withheld: u64,
    /// Accepted ship states whose `validity` has no position or no yaw: not used as the pose
    /// (the latest valid pose is dead reckoned instead).
    pub ship_state_pose_invalid: u64,
    /// Recorder write failures (disk full, I/O error); the recorder retries, the messages
    /// meanwhile are counted in `record_dropped`.
    pub record_errors: u64,
    /// Radar scans accepted (`/wave_scan`).
    pub wave_scan_accepted: u64,
    /// Radar scans rejected, per [`REJECT_REASONS`].
    pub wave_scan_rejected: [u64; REJECT_REASON_COUNT],
    /// Operability answers computed but not published because they failed their check
    /// (the forecast they answer was published); logged.
    pub operability_withheld: u64,
    /// Live ticks that came due while an earlier one was still running and were overtaken
    /// by a later due tick: the ensemble took their input step (its state misses no step),
    /// no forecast was computed or published, so the daemon catches up with the data clock
    /// instead of falling behind it.
    pub ticks_caught_up: u64,
    /// [`OUTPUTS_COURSE_KEEPING`] or [`OUTPUTS_TURNING`]: the DoFs of the verification.
    pub outputs: u32,
    /// Leads `0..verify_leads` of the verification series are filled (H + 1); 0: the live
    /// verification is off (`[verification] enabled = false`) and nothing below is set.
    pub verify_leads: u32,
    /// Leads scored since the start (one per forecast and lead that came true).
    pub verify_scored: u64,
    /// The scores' forgetting time constant (s of data time, `[verification] window_s`).
    pub verify_window_s: f64,
    /// Per DoF, the nowcast skill over the short window behind `live_skill_low` (NaN: nothing
    /// scored yet).
    pub nowcast_skill: [f64; FORECAST_DOFS],
    /// 1: the model has a training envelope; 0: none (nothing is checked).
    pub envelope_known: u32,
    /// Bit `q` set: [`ENVELOPE_QUANTITIES`]`[q]` is outside the envelope by more than its
    /// margin (the forecast's `outside_envelope`).
    pub envelope_outside: u32,
    /// Per quantity: the live value (NaN: not known yet).
    pub envelope_value: [f64; ENVELOPE_QUANTITY_COUNT],
    /// Per quantity: how far beyond the model's range (the quantity's unit; 0 inside, NaN
    /// unknown).
    pub envelope_outside_by: [f64; ENVELOPE_QUANTITY_COUNT],
    /// `[dof][lead]`, lead 0 the nowcast: the effective count of forecasts scored in the
    /// window, the running skill `1 − MSE/var`, the RMSE (the DoF's unit), the shares inside
    /// the published ±1σ and ±2σ (NaN: nothing scored), and the adaptive σ scale in effect
    /// (the published σ is the calibrated σ times it). `float`: seven digits, far beyond what a
    /// running score knows (a 38 kB payload rather than 75 kB, and half the recording).
    pub verify_count: [[f32; VERIFY_LEADS]; FORECAST_DOFS],
    pub verify_skill: [[f32; VERIFY_LEADS]; FORECAST_DOFS],
    pub verify_rmse: [[f32; VERIFY_LEADS]; FORECAST_DOFS],
    pub verify_within_1sigma: [[f32; VERIFY_LEADS]; FORECAST_DOFS],
    pub verify_within_2sigma: [[f32; VERIFY_LEADS]; FORECAST_DOFS],
    pub sigma_scale: [[f32; VERIFY_LEADS]; FORECAST_DOFS],
    /// Keeping the deadline (`[shed]`): the members and horizon steps the latest forecast was
    /// rolled out with (the configured `members` and horizon unless the daemon shed work; the
    /// forecast then carries `load_shed`).
    pub rollout_members: u32,
    pub rollout_horizon: u32,
    /// Ticks published with less work than configured (fewer members or a shorter horizon).
    pub ticks_shed: u64,
    /// The ticks' demand over the last `[shed] window_s`: the share of the wall clock they
    /// need at the rate the data arrive (live with `[shed]` on; 0 otherwise). Above `[shed]
    /// busy` the daemon sheds work.
    pub demand: f64,
}

impl Default for Status {
    fn default() -> Self {
        Self {
            version: STATUS_VERSION,
            quality: 0,
            seq: 0,
            t: 0.0,
            ticks: 0,
            forecasts: 0,
            late_ticks: 0,
            resyncs: 0,
            dead_nodes: 0,
            ship_state_age: f64::NAN,
            wave_field_age: f64::NAN,
            ship_state_accepted: 0,
            wave_field_accepted: 0,
            ship_state_rejected: [0; REJECT_REASON_COUNT],
            wave_field_rejected: [0; REJECT_REASON_COUNT],
            tick_compute: 0.0,
            tick_compute_p99: 0.0,
            recorder: RECORDER_OFF,
            members: 0,
            recorded: 0,
            record_dropped: 0,
            record_files: 0,
            wave_record_accepted: 0,
            wave_record_rejected: [0; REJECT_REASON_COUNT],
            reconstructions: 0,
            reconstruction_failures: 0,
            reconstruction_compute: 0.0,
            tick_failures: 0,
            forecasts_withheld: 0,
            ship_state_pose_invalid: 0,
            record_errors: 0,
            wave_scan_accepted: 0,
            wave_scan_rejected: [0; REJECT_REASON_COUNT],
            operability_withheld: 0,
            ticks_caught_up: 0,
            outputs: OUTPUTS_COURSE_KEEPING,
            verify_leads: 0,
            verify_scored: 0,
            verify_window_s: 0.0,
            nowcast_skill: [f64::NAN; FORECAST_DOFS],
            envelope_known: 0,
            envelope_outside: 0,
            envelope_value: [f64::NAN; ENVELOPE_QUANTITY_COUNT],
            envelope_outside_by: [f64::NAN; ENVELOPE_QUANTITY_COUNT],
            verify_count: [[0.0; VERIFY_LEADS]; FORECAST_DOFS],
            verify_skill: [[f32::NAN; VERIFY_LEADS]; FORECAST_DOFS],
            verify_rmse: [[f32::NAN; VERIFY_LEADS]; FORECAST_DOFS],
            verify_within_1sigma: [[f32::NAN; VERIFY_LEADS]; FORECAST_DOFS],
            verify_within_2sigma: [[f32::NAN; VERIFY_LEADS]; FORECAST_DOFS],
            sigma_scale: [[1.0; VERIFY_LEADS]; FORECAST_DOFS],
            rollout_members: 0,
            rollout_horizon: 0,
            ticks_shed: 0,
            demand: 0.0,
        }
    }
}

// ---------------------------------------------------------------------------------------------
// JSON twins
// ---------------------------------------------------------------------------------------------

/// Rejections of one input per reason (JSON object `{"not_finite": 0, …}`).
pub type RejectCounts = std::collections::BTreeMap<String, u64>;

fn reject_map(counts: &[u64; REJECT_REASON_COUNT]) -> RejectCounts {
    REJECT_REASONS
        .iter()
        .zip(counts)
        .map(|(r, &c)| ((*r).to_owned(), c))
        .collect()
}

fn reject_array(map: &RejectCounts) -> [u64; REJECT_REASON_COUNT] {
    let mut out = [0; REJECT_REASON_COUNT];
    for (o, r) in out.iter_mut().zip(REJECT_REASONS) {
        *o = map.get(r).copied().unwrap_or(0);
    }
    out
}

/// The JSON twin of [`Status`] (`/status` channel). Unknown ages are absent.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StatusJson {
    pub version: u32,
    pub seq: u64,
    pub t: f64,
    pub quality: Vec<String>,
    pub ticks: u64,
    pub forecasts: u64,
    pub late_ticks: u64,
    pub resyncs: u64,
    pub dead_nodes: u64,
    /// Absent (not `null`) before the first accepted ship state: a Foxglove-family viewer
    /// parses no `["number", "null"]` type, so the schema says `number` and leaves it out of
    /// `required`. Reads `null` too (recordings made before).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ship_state_age: Option<f64>,
    /// As `ship_state_age`, for the wave field.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wave_field_age: Option<f64>,
    pub ship_state_accepted: u64,
    pub wave_field_accepted: u64,
    pub ship_state_rejected: RejectCounts,
    pub wave_field_rejected: RejectCounts,
    pub tick_compute: f64,
    pub tick_compute_p99: f64,
    /// `off`, `ok` or `failed`.
    pub recorder: String,
    pub members: u32,
    pub recorded: u64,
    pub record_dropped: u64,
    pub record_files: u64,
    pub wave_record_accepted: u64,
    pub wave_record_rejected: RejectCounts,
    pub reconstructions: u64,
    pub reconstruction_failures: u64,
    pub reconstruction_compute: f64,
    pub tick_failures: u64,
    pub forecasts_withheld: u64,
    pub ship_state_pose_invalid: u64,
    pub record_errors: u64,
    pub wave_scan_accepted: u64,
    pub wave_scan_rejected: RejectCounts,
    pub operability_withheld: u64,
    pub ticks_caught_up: u64,
    /// Default 0 in recordings made before v6 (as the other v6 fields).
    #[serde(default)]
    pub rollout_members: u32,
    #[serde(default)]
    pub rollout_horizon: u32,
    #[serde(default)]
    pub ticks_shed: u64,
    #[serde(default)]
    pub demand: f64,
    /// The live verification (absent: off).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub verification: Option<VerificationJson>,
    /// The envelope check (absent: verification off).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub envelope: Option<EnvelopeJson>,
}

/// The live verification in [`StatusJson`]: per DoF, series over the leads (lead 0 the
/// nowcast). The scores cover the leads scored so far, `0..scored_leads` (leads are first
/// scored in order, one more per tick after the warm-up); counts and scales every lead
/// `0..leads`. JSON has no NaN and the viewers' parser no `null`: unknown values are left out.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VerificationJson {
    pub window_s: f64,
    pub scored: u64,
    pub leads: u32,
    pub scored_leads: u32,
    pub dofs: Vec<DofVerificationJson>,
}

/// One DoF's verification series.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DofVerificationJson {
    pub name: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nowcast_skill: Option<f64>,
    pub count: Vec<f32>,
    pub skill: Vec<f32>,
    pub rmse: Vec<f32>,
    pub within_1sigma: Vec<f32>,
    pub within_2sigma: Vec<f32>,
    pub sigma_scale: Vec<f32>,
}

/// The envelope check in [`StatusJson`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnvelopeJson {
    /// The model has an envelope.
    pub known: bool,
    /// Names of the quantities outside it by more than their margin.
    pub outside: Vec<String>,
    pub quantities: Vec<EnvelopeQuantityJson>,
}

/// One quantity of the envelope check (`value`, `outside_by` absent: unknown).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnvelopeQuantityJson {
    pub name: String,
    pub unit: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub value: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub outside_by: Option<f64>,
}

/// A number, or `None` for NaN (JSON has no NaN).
fn known(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

fn verification_json(s: &Status) -> Option<VerificationJson> {
    let n = (s.verify_leads as usize).min(VERIFY_LEADS);
    if n == 0 {
        return None;
    }
    let names = dof_names(s.outputs);
    // The leads every score is known for: a prefix (leads come true in order).
    let m = (0..n)
        .take_while(|&h| {
            (0..FORECAST_DOFS).all(|d| {
                [
                    s.verify_skill[d][h],
                    s.verify_rmse[d][h],
                    s.verify_within_1sigma[d][h],
                    s.verify_within_2sigma[d][h],
                ]
                .iter()
                .all(|v| v.is_finite())
            })
        })
        .count();
    Some(VerificationJson {
        window_s: s.verify_window_s,
        scored: s.verify_scored,
        leads: n as u32,
        scored_leads: m as u32,
        dofs: (0..FORECAST_DOFS)
            .map(|d| DofVerificationJson {
                name: names[d].to_owned(),
                nowcast_skill: known(s.nowcast_skill[d]),
                count: s.verify_count[d][..n].to_vec(),
                skill: s.verify_skill[d][..m].to_vec(),
                rmse: s.verify_rmse[d][..m].to_vec(),
                within_1sigma: s.verify_within_1sigma[d][..m].to_vec(),
                within_2sigma: s.verify_within_2sigma[d][..m].to_vec(),
                sigma_scale: s.sigma_scale[d][..n].to_vec(),
            })
            .collect(),
    })
}

fn envelope_json(s: &Status) -> Option<EnvelopeJson> {
    if s.verify_leads == 0 {
        return None;
    }
    Some(EnvelopeJson {
        known: s.envelope_known != 0,
        outside: ENVELOPE_QUANTITIES
            .iter()
            .enumerate()
            .filter(|(q, _)| s.envelope_outside & (1 << q) != 0)
            .map(|(_, (n, _))| (*n).to_owned())
            .collect(),
        quantities: ENVELOPE_QUANTITIES
            .iter()
            .enumerate()
            .map(|(q, (name, unit))| EnvelopeQuantityJson {
                name: (*name).to_owned(),
                unit: (*unit).to_owned(),
                value: known(s.envelope_value[q]),
                outside_by: known(s.envelope_outside_by[q]),
            })
            .collect(),
    })
}

/// Fills the status's verification and envelope from their twins (the inverse of
/// [`verification_json`] and [`envelope_json`]).
fn verification_from_json(
    out: &mut Status,
    v: Option<&VerificationJson>,
    e: Option<&EnvelopeJson>,
) -> Result<(), ConversionError> {
    if let Some(v) = v {
        let n = v.leads as usize;
        let bad = || ConversionError::TooManyComponents {
            count: n,
            max: VERIFY_LEADS,
        };
        if n > VERIFY_LEADS || v.dofs.len() != FORECAST_DOFS {
            return Err(bad());
        }
        out.verify_leads = n as u32;
        out.verify_scored = v.scored;
        out.verify_window_s = v.window_s;
        let m = v.scored_leads as usize;
        for (d, j) in v.dofs.iter().enumerate() {
            let series = [&j.skill, &j.rmse, &j.within_1sigma, &j.within_2sigma];
            if m > n
                || j.count.len() != n
                || j.sigma_scale.len() != n
                || series.iter().any(|s| s.len() != m)
            {
                return Err(bad());
            }
            out.nowcast_skill[d] = j.nowcast_skill.unwrap_or(f64::NAN);
            out.verify_count[d][..n].copy_from_slice(&j.count);
            out.sigma_scale[d][..n].copy_from_slice(&j.sigma_scale);
            for (dst, src) in [
                (&mut out.verify_skill[d], &j.skill),
                (&mut out.verify_rmse[d], &j.rmse),
                (&mut out.verify_within_1sigma[d], &j.within_1sigma),
                (&mut out.verify_within_2sigma[d], &j.within_2sigma),
            ] {
                dst[..m].copy_from_slice(src);
            }
        }
    }
    if let Some(e) = e {
        out.envelope_known = u32::from(e.known);
        out.envelope_outside = 0;
        for (q, (name, _)) in ENVELOPE_QUANTITIES.iter().enumerate() {
            if e.outside.iter().any(|o| o == name) {
                out.envelope_outside |= 1 << q;
            }
            if let Some(j) = e.quantities.iter().find(|j| j.name == *name) {
                out.envelope_value[q] = j.value.unwrap_or(f64::NAN);
                out.envelope_outside_by[q] = j.outside_by.unwrap_or(f64::NAN);
            }
        }
    }
    Ok(())
}

const RECORDER_STATES: [&str; 3] = ["off", "ok", "failed"];

impl From<&Status> for StatusJson {
    fn from(s: &Status) -> Self {
        let age = |a: f64| a.is_finite().then_some(a);
        Self {
            version: s.version,
            seq: s.seq,
            t: s.t,
            quality: quality::names(s.quality),
            ticks: s.ticks,
            forecasts: s.forecasts,
            late_ticks: s.late_ticks,
            resyncs: s.resyncs,
            dead_nodes: s.dead_nodes,
            ship_state_age: age(s.ship_state_age),
            wave_field_age: age(s.wave_field_age),
            ship_state_accepted: s.ship_state_accepted,
            wave_field_accepted: s.wave_field_accepted,
            ship_state_rejected: reject_map(&s.ship_state_rejected),
            wave_field_rejected: reject_map(&s.wave_field_rejected),
            tick_compute: s.tick_compute,
            tick_compute_p99: s.tick_compute_p99,
            recorder: RECORDER_STATES
                .get(s.recorder as usize)
                .copied()
                .unwrap_or("failed")
                .to_owned(),
            members: s.members,
            recorded: s.recorded,
            record_dropped: s.record_dropped,
            record_files: s.record_files,
            wave_record_accepted: s.wave_record_accepted,
            wave_record_rejected: reject_map(&s.wave_record_rejected),
            reconstructions: s.reconstructions,
            reconstruction_failures: s.reconstruction_failures,
            reconstruction_compute: s.reconstruction_compute,
            tick_failures: s.tick_failures,
            forecasts_withheld: s.forecasts_withheld,
            ship_state_pose_invalid: s.ship_state_pose_invalid,
            record_errors: s.record_errors,
            wave_scan_accepted: s.wave_scan_accepted,
            wave_scan_rejected: reject_map(&s.wave_scan_rejected),
            operability_withheld: s.operability_withheld,
            ticks_caught_up: s.ticks_caught_up,
            rollout_members: s.rollout_members,
            rollout_horizon: s.rollout_horizon,
            ticks_shed: s.ticks_shed,
            demand: s.demand,
            verification: verification_json(s),
            envelope: envelope_json(s),
        }
    }
}

impl StatusJson {
    /// Checks the version and that the times are finite.
    pub fn validate(&self) -> Result<(), ValidationError> {
        ValidationError::check_version(self.version, STATUS_VERSION)?;
        for (field, v) in [
            ("t", self.t),
            ("tick_compute", self.tick_compute),
            ("tick_compute_p99", self.tick_compute_p99),
            ("reconstruction_compute", self.reconstruction_compute),
        ] {
            if !v.is_finite() {
                return Err(ValidationError::NotFinite {
                    field: field.to_owned(),
                    value: v,
                });
            }
        }
        Ok(())
    }
}

impl TryFrom<&StatusJson> for Status {
    type Error = ConversionError;

    fn try_from(j: &StatusJson) -> Result<Self, ConversionError> {
        ConversionError::check_version("status", j.version, STATUS_VERSION)?;
        let mut out = Self {
            version: j.version,
            quality: quality::from_known_names(&j.quality),
            seq: j.seq,
            t: j.t,
            ticks: j.ticks,
            forecasts: j.forecasts,
            late_ticks: j.late_ticks,
            resyncs: j.resyncs,
            dead_nodes: j.dead_nodes,
            ship_state_age: j.ship_state_age.unwrap_or(f64::NAN),
            wave_field_age: j.wave_field_age.unwrap_or(f64::NAN),
            ship_state_accepted: j.ship_state_accepted,
            wave_field_accepted: j.wave_field_accepted,
            ship_state_rejected: reject_array(&j.ship_state_rejected),
            wave_field_rejected: reject_array(&j.wave_field_rejected),
            tick_compute: j.tick_compute,
            tick_compute_p99: j.tick_compute_p99,
            recorder: RECORDER_STATES
                .iter()
                .position(|s| *s == j.recorder)
                .unwrap_or(RECORDER_FAILED as usize) as u32,
            members: j.members,
            recorded: j.recorded,
            record_dropped: j.record_dropped,
            record_files: j.record_files,
            wave_record_accepted: j.wave_record_accepted,
            wave_record_rejected: reject_array(&j.wave_record_rejected),
            reconstructions: j.reconstructions,
            reconstruction_failures: j.reconstruction_failures,
            reconstruction_compute: j.reconstruction_compute,
            tick_failures: j.tick_failures,
            forecasts_withheld: j.forecasts_withheld,
            ship_state_pose_invalid: j.ship_state_pose_invalid,
            record_errors: j.record_errors,
            wave_scan_accepted: j.wave_scan_accepted,
            wave_scan_rejected: reject_array(&j.wave_scan_rejected),
            operability_withheld: j.operability_withheld,
            ticks_caught_up: j.ticks_caught_up,
            rollout_members: j.rollout_members,
            rollout_horizon: j.rollout_horizon,
            ticks_shed: j.ticks_shed,
            demand: j.demand,
            outputs: match j.verification.as_ref().and_then(|v| v.dofs.last()) {
                Some(d) if d.name == "yaw_rate" => OUTPUTS_TURNING,
                _ => OUTPUTS_COURSE_KEEPING,
            },
            ..Self::default()
        };
        verification_from_json(&mut out, j.verification.as_ref(), j.envelope.as_ref())?;
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn status_round_trips_through_json() {
        let mut s = Status {
            seq: 3,
            t: 1.5,
            ticks: 4,
            ship_state_age: 0.25,
            recorder: RECORDER_OK,
            ..Status::default()
        };
        s.wave_field_rejected[2] = 5;
        let j = StatusJson::from(&s);
        j.validate().unwrap();
        assert_eq!(j.wave_field_rejected["seq_repeated"], 5);
        assert_eq!(j.wave_field_age, None);
        let back: StatusJson = serde_json::from_str(&serde_json::to_string(&j).unwrap()).unwrap();
        let s2 = Status::try_from(&back).unwrap();
        assert!(s2.wave_field_age.is_nan());
        // NaN (unknown) is null in the twin: compare through it.
        assert_eq!(StatusJson::from(&s2), j);
        assert!(j.verification.is_none() && j.envelope.is_none());
        assert_eq!(s2.ticks, s.ticks);

        // With the live verification: series over the leads, NaN as null, both ways.
        s.outputs = OUTPUTS_TURNING;
        s.verify_leads = 3;
        s.verify_scored = 42;
        s.verify_window_s = 600.0;
        s.nowcast_skill[3] = 0.25;
        s.envelope_known = 1;
        s.envelope_outside = 1 << 2;
        s.envelope_value[2] = 4.5;
        s.envelope_outside_by[2] = 2.98;
        s.verify_count[1][..3].copy_from_slice(&[3.0, 2.5, 2.0]);
        // Leads 0 and 1 scored for every DoF, lead 2 not yet.
        for d in 0..FORECAST_DOFS {
            for row in [
                &mut s.verify_skill,
                &mut s.verify_rmse,
                &mut s.verify_within_1sigma,
                &mut s.verify_within_2sigma,
            ] {
                row[d][..2].copy_from_slice(&[0.5, 0.5]);
            }
        }
        s.verify_skill[1][..2].copy_from_slice(&[0.9, 0.8]);
        s.sigma_scale[5][2] = 1.7;
        let j = StatusJson::from(&s);
        j.validate().unwrap();
        let v = j.verification.as_ref().unwrap();
        assert_eq!(v.dofs[5].name, "yaw_rate");
        assert_eq!(v.scored_leads, 2);
        assert_eq!(v.dofs[1].skill, vec![0.9, 0.8]);
        assert_eq!(v.dofs[0].nowcast_skill, None);
        assert!(!serde_json::to_string(&j).unwrap().contains("null"));
        assert_eq!(v.dofs[5].sigma_scale, vec![1.0, 1.0, 1.7]);
        let e = j.envelope.as_ref().unwrap();
        assert_eq!(e.outside, vec!["hs".to_owned()]);
        assert_eq!(e.quantities[2].outside_by, Some(2.98));
        assert_eq!(e.quantities[0].value, None);
        let back: StatusJson = serde_json::from_str(&serde_json::to_string(&j).unwrap()).unwrap();
        assert_eq!(StatusJson::from(&Status::try_from(&back).unwrap()), j);
    }

    #[test]
    fn payload_size_is_the_documented_one() {
        // docs/payloads.md gives it to clients in other languages.
        assert_eq!(std::mem::size_of::<Status>(), 37_776);
    }
}
