//! The tick: the pure core of `shipcast serve`.
//!
//! [`step`] is a function of (state, inputs, model, settings) with no clock, no I/O and no
//! global generator: the dropout masks come from the members' generators inside the
//! [`TickState`]. Every tick at data time `t` it
//! 1. places the frame from the live ship alone, never from when the daemon started: the ship's
//!    mean motion over the last [`MOTION_WINDOW_S`] of accepted ship states ([`LiveFrame`]:
//!    surge, sway, yaw rate, mean heading, and the manoeuvre's phase on the estimated frame
//!    matched by speed and yaw rate), the pose at `t` (the latest ship state, dead reckoned
//!    with that motion when older than `t`) and, over the horizon, the model's frame mode:
//!    *estimated* (the paper's mean track from the phase nearest the live position) or
//!    *anchored* (the live pose moved on with the live mean motion, changed as the estimated
//!    frame's motion changes from the matched phase on: [`frame::mean_motion_path`]; a model
//!    trained on the *actual* frame runs anchored too, the actual future track being unknown);
//! 2. evaluates the wave field at the probes now and at `t + h dt`, `h = 1..=H`, along it;
//! 3. steps the live ensemble once with the nowcast input, then rolls a copy forward H steps;
//! 4. writes the nowcast and per DoF and step the mean and std in SI units, with the quality
//!    flags, into a [`Forecast`]; for a reconstructed field ([`FieldSample::zone`]) the steps
//!    inside its prediction zone ([`valid_steps`]) and `outside_prediction_zone` if fewer than H.
//!
//! The nowcast path is exactly the offline one ([`crate::workflow::predict_voyages`]): the same
//! probe sampling, standardisation and ensemble step, so a replayed voyage gives the offline
//! nowcasts bit for bit.

use std::collections::VecDeque;

use serde::{Deserialize, Serialize};

use super::verify;
pub use super::verify::{Verification, VerifySettings};
use shipcast_core::features::{self, Outputs};
use shipcast_core::frame::{FrameMode, Pose};
use shipcast_core::model::ModelError;
use shipcast_core::model::ensemble::{self, EnsembleState, Prediction};
use shipcast_core::probes;
use shipcast_core::waves;
use shipcast_msg::{FORECAST_DOFS, FORECAST_VERSION, Forecast, MAX_HORIZON, quality};

mod calibration;
mod live;
mod model;
mod settings;
pub use calibration::{calibrate, masks_of_calibration, sigma_calibrated, standing_flags};
pub use live::{LiveFrame, Manoeuvre, frame_path, live_frame, valid_steps, valid_steps_upto};
pub use model::{MOTION_WINDOW_S, Model};
pub use settings::{HorizonFrame, TickSettings};

/// An accepted ship state as the tick uses it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ShipSample {
    /// Data time (s).
    pub t: f64,
    pub pose: Pose,
    /// The realised outputs in the model's order ([`Outputs::label`]), what the live
    /// verification scores the forecasts against; `None` when the state lacks one of them (its
    /// validity bits) or nothing is verified.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub y: Option<[f64; FORECAST_DOFS]>,
}

impl ShipSample {
    /// The sample of an accepted ship state for a model with `outputs`: the pose, and the
    /// realised outputs where the validity bits say every one of them was measured.
    pub fn of(m: &shipcast_msg::ShipState, outputs: Outputs) -> Self {
        use shipcast_msg::validity as v;
        let mut need = v::HEAVE | v::ROLL_PITCH | v::YAW | v::LINEAR_VELOCITY;
        if outputs == Outputs::Turning {
            need |= v::ANGULAR_VELOCITY;
        }
        Self {
            t: m.t,
            pose: Pose {
                x: m.x,
                y: m.y,
                yaw: m.yaw,
            },
            y: (m.validity & need == need)
                .then(|| outputs.label_of([m.u, m.v, m.z, m.roll, m.pitch, m.yaw, m.r])),
        }
    }
}

/// An accepted wave field as the tick uses it.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldSample {
    /// Data time from which it is in effect (s).
    pub t: f64,
    pub field: waves::WaveField,
    /// Where and until when the field is valid: `Some` for a field reconstructed from a wave
    /// sensor (a point sensor's or a radar's zone), `None` for a received field of components
    /// (valid everywhere, always).
    pub zone: Option<waves::Zone>,
}

/// One tick's inputs.
#[derive(Debug, Clone, Copy)]
pub struct TickInputs<'a> {
    /// The tick's data time (s).
    pub t: f64,
    /// The latest accepted ship state with `ship.t ≤ t`.
    pub ship: &'a ShipSample,
    /// The latest accepted wave field.
    pub field: &'a FieldSample,
    /// Inputs were rejected since the previous tick (flags the forecast degraded).
    pub degraded: bool,
    /// Less work than the settings' for this tick's rollout ([`Work`], the daemon shedding
    /// load: the forecast is flagged `load_shed`); `None`: all of it.
    pub work: Option<Work>,
}

/// What a tick's rollout computes: its members (the first of the ensemble's) and horizon
/// steps. The live ensemble always steps every member, so nothing is lost when the work
/// comes back; only the forecast ahead is thinner or shorter.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Work {
    pub members: usize,
    pub horizon: usize,
}

/// The daemon's state between ticks: the live ensemble and the ship's recent track.
/// Serialisable (keyframes: a restarted daemon resumes warm).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TickState {
    pub ensemble: EnsembleState,
    /// Data time of the first tick since the (re)start. Only informative: no frame depends on
    /// it (the frame comes from the live ship, [`LiveFrame`]).
    pub start: Option<f64>,
    /// The accepted ship states of the last [`MOTION_WINDOW_S`] (time ascending, distinct
    /// times): the live ship's mean motion. Absent in keyframes written before it existed.
    #[serde(default)]
    pub track: VecDeque<ShipSample>,
    /// Ticks stepped since the (re)start.
    pub ticks: u64,
    /// Forecasts issued since the daemon started (the forecast's `seq`; kept on restart).
    pub issued: u64,
    /// The live verification ([`verify`]): scores, adaptive σ, the envelope's window. Kept on
    /// restart but for the forecasts in flight. Absent in keyframes written before it existed.
    #[serde(default)]
    pub verify: Verification,
}

impl TickState {
    /// A zero state for `settings`.
    pub fn new(model: &Model, settings: &TickSettings) -> Result<Self, ModelError> {
        let mut ensemble = EnsembleState::new(
            &model.meta.spec,
            settings.members,
            settings.seed,
            settings.mode(),
        )?;
        ensemble.rollout_masks = settings.rollout_masks;
        Ok(Self {
            ensemble,
            start: None,
            track: VecDeque::new(),
            ticks: 0,
            issued: 0,
            verify: new_verification(model, settings),
        })
    }

    /// Starts over (a new time line): zero LSTM state, fresh generators, the next tick is the
    /// frame's origin and warms up again; the forecast numbering goes on, and so do the live
    /// verification's scores and adaptive σ (the sea did not change with the time line), but
    /// not its forecasts in flight.
    pub fn restart(&mut self, model: &Model, settings: &TickSettings) -> Result<(), ModelError> {
        let issued = self.issued;
        let mut verify = std::mem::take(&mut self.verify);
        *self = Self::new(model, settings)?;
        self.issued = issued;
        verify.forget_in_flight();
        if verify.leads == self.verify.leads {
            self.verify = verify;
        }
        Ok(())
    }
}

/// A verification state for the model and settings (empty when verification is off).
fn new_verification(model: &Model, settings: &TickSettings) -> Verification {
    if !settings.verification.enabled {
        return Verification::default();
    }
    let window = model
        .meta
        .envelope
        .as_ref()
        .map_or(shipcast_core::model::envelope::WINDOW_S, |e| e.window_s);
    Verification::new(settings.horizon, model.dt(), window)
}

/// The mean heading and speed the envelope check uses: the live frame's, once the track spans
/// the whole motion window (as the training envelope measured them); NaN (unknown) before.
fn envelope_motion(track: &VecDeque<ShipSample>, live: &LiveFrame) -> (f64, f64) {
    let span = match (track.front(), track.back()) {
        (Some(a), Some(b)) => b.t - a.t,
        _ => 0.0,
    };
    if live.measured && span >= MOTION_WINDOW_S - 1e-6 {
        (live.mean_yaw, live.motion.u)
    } else {
        (f64::NAN, f64::NAN)
    }
}

/// The tick's envelope check (full or caught up): the field's statistics, the ship's mean
/// heading and speed, and the nowcast's standardised probe inputs `x`.
fn check_envelope(
    state: &mut TickState,
    model: &Model,
    vs: &VerifySettings,
    inputs: &TickInputs<'_>,
    live: &LiveFrame,
    x: &[f32],
) {
    let field = shipcast_core::model::envelope::FieldStats::of(&inputs.field.field);
    let (yaw, speed) = envelope_motion(&state.track, live);
    let env = model.meta.envelope.as_ref();
    let v = &mut state.verify;
    v.check_envelope(vs, env, inputs.t, x, field.as_ref(), yaw, speed);
}

impl TickState {
    /// Adds an accepted ship state to the track (a repeat of the last one is not added) and
    /// drops what falls out of the window.
    pub fn observe(&mut self, ship: &ShipSample) {
        if self.track.back().is_none_or(|b| ship.t > b.t) {
            self.track.push_back(*ship);
        }
        while self
            .track
            .front()
            .is_some_and(|f| f.t < ship.t - MOTION_WINDOW_S - 1e-9)
        {
            self.track.pop_front();
        }
    }
}

/// The standardised network inputs `[step][input]` along `path` at `times`: the probes, then
/// the model's `conditions` (physical units, one value each), the same at every step (over a
/// horizon the nowcast's condition holds).
fn model_inputs(
    model: &Model,
    field: &waves::WaveField,
    path: &[Pose],
    times: &[f64],
    conditions: &[f64],
) -> Result<Vec<f32>, ModelError> {
    let raw = probes::elevations(field, &model.meta.probes, path, times)
        .map_err(|e| ModelError::Input(format!("probes: {e}")))?;
    let c = conditions.len();
    let held = conditions.repeat(path.len().min(times.len()));
    let raw = features::with_conditions(&raw, model.meta.probes.len(), &held, c);
    Ok(model.meta.scaler_x.apply_f32(&raw))
}

/// The model's condition inputs (physical units) from the live frame's mean motion (over the
/// accepted states of the last [`MOTION_WINDOW_S`]), as training measured them at each step
/// ([`features::trailing_conditions`]). Empty for a model without conditions.
pub fn live_conditions(model: &Model, live: &LiveFrame, ship: &ShipSample) -> Vec<f64> {
    features::condition_row(
        &model.meta.conditions,
        live.measured.then_some(&live.motion),
        ship.y.map(|y| y[0]),
    )
}

/// The forecast ahead (mean and published σ `[step][dof]`, steps `1..=H` with `H =
/// path.len() − 1`) that the state left by [`step`] at data time `t` gives along another frame
/// `path` (`path[0]`, the nowcast's frame, is not used): what the evaluation compares the
/// daemon's frame with (the voyage's true future track, the frame of the daemon's start). The
/// live state is not changed.
pub fn ahead_on_path(
    state: &TickState,
    model: &Model,
    field: &waves::WaveField,
    t: f64,
    path: &[Pose],
) -> Result<(Vec<f64>, Vec<f64>), ModelError> {
    let h = path.len().saturating_sub(1);
    if h == 0 {
        return Ok((vec![], vec![]));
    }
    let times: Vec<f64> = (0..=h).map(|i| t + i as f64 * model.dt()).collect();
    let conditions = match state.track.back() {
        Some(ship) => live_conditions(model, &live_frame(model, &state.track, ship, t), ship),
        None => features::condition_row(&model.meta.conditions, None, None),
    };
    let x = model_inputs(model, field, path, &times, &conditions)?;
    let n = model.meta.inputs();
    let ahead = ensemble::rollout(&state.ensemble, &model.prepared, &x[n..], h)?;
    let offsets = model.offsets.of(&conditions);
    let (mean, mut std) = ensemble::to_physical(&ahead, &model.meta.scaler_y, &offsets)?;
    calibrate(model, 1, &mut std);
    Ok((mean, std))
}

/// The members' physical trajectories from their standardised nowcast (`[members × o]`) and
/// rollout (`[h × members × o]`) outputs (each output about its `offsets`), each member's
/// deviation from the mean scaled by the model's calibration at that lead (the published σ's
/// spread).
fn member_trajectories(
    model: &Model,
    offsets: &[f64],
    now_y: &[f32],
    ahead_y: &[f32],
    n: usize,
    h: usize,
    out: &mut Members,
) {
    let o = model.meta.spec.outputs;
    let sc = &model.meta.scaler_y;
    out.members = n;
    out.samples = 1 + h.min(ahead_y.len() / (n * o).max(1));
    out.y.clear();
    out.y.extend(
        now_y
            .iter()
            .chain(ahead_y)
            .take(out.samples * n * o)
            .enumerate()
            .map(|(i, &v)| v as f64 * sc.std[i % o] + sc.mean[i % o] + offsets[i % o]),
    );
    if let Some(c) = &model.meta.calibration {
        shipcast_core::operability::spread_members(&mut out.y, n, out.samples, &|d, s| {
            c.scale(d, s)
        });
    }
}

/// The live yaw rate (rad/s) from the last two ship states of the track (the mean motion's
/// rate when there are fewer).
fn live_yaw_rate(track: &VecDeque<ShipSample>, live: &LiveFrame) -> f64 {
    let mut last = track.iter().rev();
    match (last.next(), last.next()) {
        (Some(b), Some(a)) if b.t > a.t => (b.pose.yaw - a.pose.yaw) / (b.t - a.t),
        _ => live.motion.r,
    }
}

/// Every member's trajectory of one tick in physical units with the published (calibrated)
/// spread: `y` is `[samples × members × outputs]`, sample 0 the nowcast, sample `i` at lead
/// `i · dt` (what [`shipcast_core::operability`] turns into point motions and exceedances).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Members {
    pub members: usize,
    pub samples: usize,
    pub y: Vec<f64>,
}

/// Runs one tick: steps `state` and writes the forecast into `out` (every field set).
pub fn step(
    state: &mut TickState,
    inputs: &TickInputs<'_>,
    model: &Model,
    settings: &TickSettings,
    out: &mut Forecast,
) -> Result<(), ModelError> {
    step_with_members(state, inputs, model, settings, out, None)
}

/// Whether the horizon rolls forward in closed loop (each member's probes along its own
/// predicted track) rather than along the mean-motion path.
fn rolls_closed(model: &Model, settings: &TickSettings) -> bool {
    settings.frame != HorizonFrame::MeanMotion
        && model.meta.frame_mode != FrameMode::Estimated
        && settings.horizon > 0
}

/// A tick overtaken by a later due one (the live daemon fell behind the data clock): the
/// ensemble takes the nowcast input [`step`] would have given it, so that the LSTM's state
/// misses no step, but no rollout runs and no forecast is written. Costs one ensemble step
/// (about a hundredth of a tick), which is how a daemon that fell behind catches up.
pub fn catch_up(
    state: &mut TickState,
    inputs: &TickInputs<'_>,
    model: &Model,
    settings: &TickSettings,
) -> Result<(), ModelError> {
    let t = inputs.t;
    state.start.get_or_insert(t);
    state.observe(inputs.ship);
    let live = live_frame(model, &state.track, inputs.ship, t);
    let pose = if rolls_closed(model, settings) {
        live.pose
    } else {
        frame_path(model, &live, 0)[0]
    };
    let conditions = live_conditions(model, &live, inputs.ship);
    let x = model_inputs(model, &inputs.field.field, &[pose], &[t], &conditions)?;
    ensemble::step(&mut state.ensemble, &model.prepared, &x)?;
    state.ticks += 1;
    let vs = &settings.verification;
    if vs.enabled {
        let k = model.meta.probes.len();
        check_envelope(state, model, vs, inputs, &live, &x[..k]);
        let v = &mut state.verify;
        if let Some(y) = &inputs.ship.y {
            v.observe(vs, model.dt(), inputs.ship.t, y);
        }
    }
    Ok(())
}

/// [`step`], and with `members` every member's trajectory ([`Members`]).
pub fn step_with_members(
    state: &mut TickState,
    inputs: &TickInputs<'_>,
    model: &Model,
    settings: &TickSettings,
    out: &mut Forecast,
    members: Option<&mut Members>,
) -> Result<(), ModelError> {
    let t = inputs.t;
    state.start.get_or_insert(t);
    state.observe(inputs.ship);
    let live = live_frame(model, &state.track, inputs.ship, t);
    let all = state.ensemble.members;
    let (rolled, h) = inputs.work.map_or((all, settings.horizon), |w| {
        (w.members.clamp(1, all), w.horizon.min(settings.horizon))
    });
    let shed = rolled < all || h < settings.horizon;
    let times: Vec<f64> = (0..=h).map(|i| t + i as f64 * model.dt()).collect();
    let layout = &model.meta.probes;
    let k = layout.len();
    let n = model.meta.inputs();
    let field = &inputs.field.field;
    let conditions = live_conditions(model, &live, inputs.ship);
    let offsets = model.offsets.of(&conditions);
    let closed = rolls_closed(model, settings);
    // The mean-motion path (the nowcast's frame, its first pose, in every mode).
    let path = if closed {
        vec![live.pose]
    } else {
        frame_path(model, &live, h)
    };
    let x = model_inputs(model, field, &path, &times[..path.len()], &conditions)?;

    let y_now = ensemble::step(&mut state.ensemble, &model.prepared, &x[..n])?;
    let o = model.meta.spec.outputs;
    // Shedding: the rollout from the first members only (exactly their part of the whole).
    let subset;
    let ahead_of = if rolled < all {
        subset = state.ensemble.first(rolled);
        &subset
    } else {
        &state.ensemble
    };
    let y_rolled = &y_now[..rolled * o];
    let mut now = Prediction {
        steps: 1,
        outputs: o,
        mean: vec![0.0; o],
        std: vec![0.0; o],
    };
    ensemble::summarise(&y_now, state.ensemble.members, &mut now.mean, &mut now.std);
    let mut ahead_y = Vec::new();
    let (ahead, tracks) = if h == 0 {
        let none = Prediction {
            steps: 0,
            outputs: FORECAST_DOFS,
            mean: vec![],
            std: vec![],
        };
        (none, vec![path])
    } else if closed {
        let start = closed_loop::LiveStart {
            pose: live.pose,
            yaw_rate: live_yaw_rate(&state.track, &live),
            t,
            conditions: &x[k..n],
            offsets: &offsets,
        };
        let own = closed_loop::rollout(ahead_of, model, field, start, h, y_rolled, settings.frame)?;
        ahead_y = own.members_y;
        (own.prediction, own.tracks)
    } else if members.is_some() {
        let xs = &x[n..];
        let mut feed = |s: usize, _: &[f32], xi: &mut [f32]| {
            xi.copy_from_slice(&xs[s * n..(s + 1) * n]);
            Ok(())
        };
        let own = ensemble::rollout_closed(ahead_of, &model.prepared, h, false, &mut feed)?;
        ahead_y = own.y;
        (own.summary, vec![path])
    } else {
        let ahead = ensemble::rollout(ahead_of, &model.prepared, &x[n..], h)?;
        (ahead, vec![path])
    };
    if let Some(m) = members {
        member_trajectories(model, &offsets, y_rolled, &ahead_y, rolled, h, m);
    }
    state.ticks += 1;
    state.issued += 1;
    let scaler = &model.meta.scaler_y;
    let (now_mean, mut now_std) = ensemble::to_physical(&now, scaler, &offsets)?;
    let (mean, mut std) = ensemble::to_physical(&ahead, scaler, &offsets)?;
    calibrate(model, 0, &mut now_std);
    calibrate(model, 1, &mut std);
    let vs = &settings.verification;
    let verdict = if vs.enabled {
        let caps = super::output::sigma_caps(model.meta.outputs);
        state.verify.apply_scale(vs, &caps, &mut now_std, &mut std);
        check_envelope(state, model, vs, inputs, &live, &x[..k]);
        let v = &mut state.verify;
        if state.ticks > settings.warmup_ticks {
            v.keep(vs, t, &now_mean, &now_std, &mean, &std);
        }
        if let Some(y) = &inputs.ship.y {
            v.observe(vs, model.dt(), inputs.ship.t, y);
        }
        v.verdict(vs, &verify::var_floor(&model.meta.scaler_y.std))
    } else {
        verify::Verdict::default()
    };

    let mut q = quality_bits(&verdict, model, settings, state, inputs, shed);
    let valid = steps_in_zone(inputs.field.zone.as_ref(), layout, &tracks, &times);
    if valid < h {
        q |= quality::OUTSIDE_PREDICTION_ZONE;
    }
    let seq = state.issued - 1;
    let warmup_remaining = settings.warmup_ticks.saturating_sub(state.ticks) as u32;
    let published = Published {
        q,
        seq,
        t,
        h,
        rolled,
        valid,
        warmup_remaining,
    };
    write_forecast(out, model, &published, (&now_mean, &now_std), (&mean, &std));
    Ok(())
}

/// The quality bits of a forecast at `inputs.t` (but `outside_prediction_zone`, which needs its
/// valid steps): the verification's verdict, the calibration, the warm-up, the inputs' age and
/// state, and whether the work was shed.
fn quality_bits(
    verdict: &verify::Verdict,
    model: &Model,
    settings: &TickSettings,
    state: &TickState,
    inputs: &TickInputs<'_>,
    shed: bool,
) -> u32 {
    let t = inputs.t;
    let mut q = 0;
    if verdict.outside_envelope {
        q |= quality::OUTSIDE_ENVELOPE;
    }
    if verdict.skill_low {
        q |= quality::LIVE_SKILL_LOW;
    }
    if verdict.sigma_adapted {
        q |= quality::SIGMA_ADAPTED;
    }
    if !sigma_calibrated(model, settings) {
        q |= quality::UNCALIBRATED_SIGMA;
    }
    if state.ticks <= settings.warmup_ticks {
        q |= quality::WARMING_UP;
    }
    if t - inputs.ship.t > settings.ship_state_max_age {
        q |= quality::STALE_SHIP_STATE;
    }
    if settings.wave_field_max_age > 0.0 && t - inputs.field.t > settings.wave_field_max_age {
        q |= quality::STALE_WAVE_FIELD;
    }
    if inputs.degraded {
        q |= quality::DEGRADED;
    }
    if shed {
        q |= quality::LOAD_SHED;
    }
    q
}

/// The steps of the horizon (of `times`) at which every track's probes (`layout` along each of
/// `tracks`; the closed loop has one per member) are inside the field's prediction `zone`; a
/// field without a zone is valid along the whole horizon. 0 without tracks.
fn steps_in_zone(
    zone: Option<&waves::Zone>,
    layout: &probes::ProbeLayout,
    tracks: &[Vec<Pose>],
    times: &[f64],
) -> usize {
    let valid = match zone {
        None => tracks
            .iter()
            .map(|p| valid_steps(None, layout, p, times))
            .min()
            .unwrap_or(0),
        Some(zone) => {
            let mut check = zone.checker();
            tracks.iter().fold(usize::MAX, |limit, p| {
                valid_steps_upto(&mut check, layout, p, times, limit)
            })
        }
    };
    if tracks.is_empty() { 0 } else { valid }
}

/// What a forecast says of itself beside its numbers.
struct Published {
    q: u32,
    seq: u64,
    t: f64,
    h: usize,
    rolled: usize,
    valid: usize,
    warmup_remaining: u32,
}

/// Writes the forecast `out`: its header from `p` and `model`, the nowcast's and the horizon's
/// mean and σ (`[step][dof]`; the steps beyond `p.h` zero).
fn write_forecast(
    out: &mut Forecast,
    model: &Model,
    p: &Published,
    (now_mean, now_std): (&[f64], &[f64]),
    (mean, std): (&[f64], &[f64]),
) {
    *out = Forecast {
        version: FORECAST_VERSION,
        quality: p.q,
        seq: p.seq,
        t: p.t,
        dt: model.dt(),
        horizon: p.h as u32,
        members: p.rolled as u32,
        outputs: model.outputs_code(),
        warmup_remaining: p.warmup_remaining,
        valid_steps: p.valid as u32,
        reserved: 0,
        model_id: model.id,
        ..*out
    };
    for d in 0..FORECAST_DOFS {
        out.nowcast_mean[d] = now_mean[d];
        out.nowcast_std[d] = now_std[d];
        for s in 0..MAX_HORIZON {
            let (m, sd) = if s < p.h {
                (mean[s * FORECAST_DOFS + d], std[s * FORECAST_DOFS + d])
            } else {
                (0.0, 0.0)
            };
            out.mean[d][s] = m;
            out.std[d][s] = sd;
        }
    }
}

pub mod closed_loop;
mod synthetic;
pub use synthetic::{synthetic_envelope_model, synthetic_model};

#[cfg(test)]
mod tests;
