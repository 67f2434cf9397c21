//! Horizon skill: `shipcast evaluate --horizon` and `shipcast calibrate`.
//!
//! Drives the daemon's own tick ([`tick::step`]) over held-out voyages exactly as
//! `serve --clock lockstep` does — one tick per ship state, the voyage's true sea as the
//! received wave field, no IPC — and scores every scored forecast against the realised motion,
//! per DoF and lead `h = 0..=H` (0 the nowcast): skill `1 − MSE/var`, correlation, RMS error,
//! the CRPS of the published Gaussian (mean, σ), and the share of the truth inside ±1σ and ±2σ.
//! The first [`HorizonOptions::warmup_s`] of each voyage (the daemon's warm-up) are not scored.
//! Beside it at the same leads:
//! - *persistence*: the nowcast's mean held over the horizon (a point forecast: its CRPS is the
//!   absolute error);
//! - *mean-motion frame*: the daemon's mean-motion frame ([`tick::frame_path`]) when the daemon
//!   runs another frame (`--frame closed_loop`; otherwise the main scores are the mean-motion
//!   frame's);
//! - *true-track frame*: the probes along the voyage's realised future track — no frame
//!   estimator can do better, so it bounds what any frame can reach with this network;
//! - *start-anchored frame*: the frame before issue 12 (the estimated frame's mean motion
//!   indexed by the time since the daemon — here the voyage — started, [`frame::anchored_path`]).
//!
//! The scoring ([`Acc`]) is plain arithmetic on numbers, unit-tested on hand-made inputs.

use std::path::Path;

use serde::Serialize;

use shipcast_core::frame::{self, Pose};
use shipcast_core::model::ModelError;
use shipcast_core::normal::erf;
use shipcast_core::waves::WaveField;
use shipcast_daemon::tick::{
    self, FieldSample, Model, ShipSample, TickInputs, TickSettings, TickState,
};
use shipcast_msg::{FORECAST_DOFS, Forecast, ShipStateJson};

/// Running sums for one (DoF, lead): enough for every score.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct Acc {
    pub n: u64,
    /// Σ (μ − y)², Σ y, Σ y², Σ μ, Σ μ², Σ μ y.
    pub e2: f64,
    pub y: f64,
    pub y2: f64,
    pub p: f64,
    pub p2: f64,
    pub py: f64,
    /// Σ CRPS of N(μ, σ²) at y.
    pub crps: f64,
    /// Truths with |y − μ| ≤ σ and ≤ 2σ.
    pub in1: u64,
    pub in2: u64,
}

/// Below this variance of the truth (units², an RMS of 30 µm, µm/s or µrad) skill is undefined
/// (the independent scorer, scripts/verification/score.py, uses the same floor).
pub const VAR_FLOOR: f64 = 1e-9;

/// `v` to two decimals, or "–" when undefined.
pub fn two_decimals(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.2}")
    } else {
        "–".to_owned()
    }
}

impl Acc {
    /// Adds one forecast (mean `mu`, published σ `sigma` ≥ 0) of the realised value `y`.
    pub fn add(&mut self, mu: f64, sigma: f64, y: f64) {
        self.n += 1;
        let e = mu - y;
        self.e2 += e * e;
        self.y += y;
        self.y2 += y * y;
        self.p += mu;
        self.p2 += mu * mu;
        self.py += mu * y;
        self.crps += gaussian_crps(mu, sigma, y);
        if e.abs() <= sigma {
            self.in1 += 1;
        }
        if e.abs() <= 2.0 * sigma {
            self.in2 += 1;
        }
    }

    fn n(&self) -> f64 {
        self.n as f64
    }

    /// Variance of the realised values (population).
    pub fn var_truth(&self) -> f64 {
        let n = self.n();
        (self.y2 / n - (self.y / n).powi(2)).max(0.0)
    }

    /// `1 − MSE / var(y)`: 1 perfect, 0 no better than the realised mean; NaN (undefined) when
    /// the truth barely moves (variance at most [`VAR_FLOOR`]: roll, sway and yaw in exactly head
    /// or following long-crested seas, where the ratio is rounding noise over rounding noise).
    pub fn skill(&self) -> f64 {
        let var = self.var_truth();
        if var <= VAR_FLOOR {
            return f64::NAN;
        }
        1.0 - self.mse() / var
    }

    pub fn mse(&self) -> f64 {
        self.e2 / self.n()
    }

    pub fn rmse(&self) -> f64 {
        self.mse().sqrt()
    }

    /// Pearson correlation of the mean with the realised value.
    pub fn correlation(&self) -> f64 {
        let n = self.n();
        let cov = self.py / n - (self.p / n) * (self.y / n);
        let vp = (self.p2 / n - (self.p / n).powi(2)).max(0.0);
        cov / (vp * self.var_truth()).sqrt()
    }

    /// Mean CRPS (the DoF's unit).
    pub fn crps(&self) -> f64 {
        self.crps / self.n()
    }

    /// Share inside ±1σ and ±2σ.
    pub fn within_1sigma(&self) -> f64 {
        self.in1 as f64 / self.n()
    }

    pub fn within_2sigma(&self) -> f64 {
        self.in2 as f64 / self.n()
    }
}

/// CRPS of the Gaussian N(μ, σ²) at `y` (Gneiting & Raftery 2007):
/// `σ [z (2Φ(z) − 1) + 2φ(z) − 1/√π]`, `z = (y − μ)/σ`; `|y − μ|` for σ = 0 (a point forecast).
pub fn gaussian_crps(mu: f64, sigma: f64, y: f64) -> f64 {
    if sigma.is_nan() || sigma <= 0.0 {
        return (y - mu).abs();
    }
    let z = (y - mu) / sigma;
    let pdf = (-0.5 * z * z).exp() / (2.0 * std::f64::consts::PI).sqrt();
    let cdf2m1 = erf(z / std::f64::consts::SQRT_2);
    sigma * (z * cdf2m1 + 2.0 * pdf - 1.0 / std::f64::consts::PI.sqrt())
}

/// Scores `[dof][lead]`, lead `0..=H`.
pub type Scores = Vec<Vec<Acc>>;

fn empty(horizon: usize) -> Scores {
    vec![empty_leads(horizon); FORECAST_DOFS]
}

/// One empty score per lead `0..=H`.
fn empty_leads(horizon: usize) -> Vec<Acc> {
    vec![Acc::default(); horizon + 1]
}

/// What to run.
#[derive(Debug, Clone)]
pub struct HorizonOptions {
    /// As `[ensemble]`: members, horizon, seed, warm-up ticks (the daemon's settings).
    pub settings: TickSettings,
    /// Data time not scored at each voyage's start (s): the warm-up.
    pub warmup_s: f64,
    /// A forecast is scored every this many ticks (the ticks between still step the LSTM, as
    /// the daemon does, at horizon 0).
    pub score_every: usize,
    /// Also score the true-track and the start-anchored frames (two more rollouts per scored
    /// tick).
    pub baselines: bool,
    /// Keep the normalised errors `(y − μ)/σ_raw` per DoF and lead (for `calibrate`).
    pub keep_z: bool,
}

/// Scores over voyages.
#[derive(Debug, Clone, Serialize)]
pub struct HorizonReport {
    pub dt: f64,
    pub horizon: usize,
    pub members: usize,
    pub dof_names: Vec<String>,
    pub dof_units: Vec<String>,
    /// The daemon's horizon frame ([`tick::HorizonFrame::as_str`]).
    pub frame: String,
    /// The members' rollout masks ([`shipcast_core::model::ensemble::RolloutMasks::as_str`]).
    pub masks: String,
    /// Whether the published σ is calibrated (the model has a calibration block).
    pub calibrated: bool,
    /// The frame the calibration was fitted for (None without calibration); when it is not
    /// [`HorizonReport::frame`] the forecasts carry `uncalibrated_sigma`.
    pub calibration_frame: Option<String>,
    pub warmup_s: f64,
    pub voyages: usize,
    pub forecasts: u64,
    /// The published forecast.
    pub main: Scores,
    /// The same means with the raw MC-dropout σ (the calibration undone).
    pub raw: Scores,
    pub persistence: Scores,
    /// The mean-motion frame when the daemon runs another (with baselines).
    pub mean_motion: Option<Scores>,
    pub true_track: Option<Scores>,
    pub start_anchored: Option<Scores>,
    /// With a reconstructed input field ([`add_voyage_with`]): what the reconstruction gave.
    pub reconstruction: Option<reconstructed::Stats>,
    /// With a radar as the input field ([`Source::Radar`]): what only the radar gives.
    pub radar: Option<radar::Stats>,
    /// With the live verification on (`--verification`): what it flagged.
    pub flags: Option<FlagStats>,
    /// With [`HorizonOptions::keep_z`]: `[dof][lead]` normalised errors with the raw σ.
    #[serde(skip)]
    pub z: Vec<Vec<Vec<f64>>>,
    /// Seconds spent ticking.
    pub seconds: f64,
}

impl HorizonReport {
    pub fn new(model: &Model, opts: &HorizonOptions) -> Self {
        let h = opts.settings.horizon;
        Self {
            dt: model.dt(),
            horizon: h,
            members: opts.settings.members,
            dof_names: model.meta.dof_names.clone(),
            dof_units: model.meta.dof_units.clone(),
            frame: opts.settings.frame.as_str().into(),
            masks: opts.settings.rollout_masks.as_str().into(),
            calibrated: model.meta.calibration.is_some(),
            calibration_frame: model.meta.calibration.as_ref().map(|c| {
                tick::HorizonFrame::of_calibration(c)
                    .map_or_else(|| c.frame.clone(), |f| f.as_str().to_owned())
            }),
            warmup_s: opts.warmup_s,
            voyages: 0,
            forecasts: 0,
            main: empty(h),
            raw: empty(h),
            persistence: empty(h),
            mean_motion: (opts.baselines && opts.settings.frame != tick::HorizonFrame::MeanMotion)
                .then(|| empty(h)),
            true_track: opts.baselines.then(|| empty(h)),
            start_anchored: opts.baselines.then(|| empty(h)),
            z: if opts.keep_z {
                vec![vec![Vec::new(); h + 1]; FORECAST_DOFS]
            } else {
                Vec::new()
            },
            reconstruction: None,
            radar: None,
            flags: opts.settings.verification.enabled.then(FlagStats::default),
            seconds: 0.0,
        }
    }

    /// Lead times (s), `0..=H`.
    pub fn leads_s(&self) -> Vec<f64> {
        (0..=self.horizon).map(|h| h as f64 * self.dt).collect()
    }
}

/// What the live verification flagged over the voyages (`evaluate --horizon --verification`).
#[derive(Debug, Clone, Default, Serialize)]
pub struct FlagStats {
    /// Scored forecasts, and those carrying `outside_envelope` or `live_skill_low` (either),
    /// each of them, and `sigma_adapted`.
    pub scored: u64,
    pub flagged: u64,
    pub outside_envelope: u64,
    pub live_skill_low: u64,
    pub sigma_adapted: u64,
    /// Per voyage, the data times of every forecast (scored or not, after the warm-up) that
    /// carried `outside_envelope` or `live_skill_low`.
    pub flagged_at: Vec<Vec<f64>>,
}

impl FlagStats {
    /// Adds one forecast of the current voyage.
    fn add(&mut self, q: u32, t: f64, scored: bool) {
        use shipcast_msg::quality::{LIVE_SKILL_LOW, OUTSIDE_ENVELOPE, SIGMA_ADAPTED};
        let flagged = q & (OUTSIDE_ENVELOPE | LIVE_SKILL_LOW) != 0;
        if flagged && let Some(v) = self.flagged_at.last_mut() {
            v.push(t);
        }
        if !scored {
            return;
        }
        self.scored += 1;
        self.flagged += u64::from(flagged);
        self.outside_envelope += u64::from(q & OUTSIDE_ENVELOPE != 0);
        self.live_skill_low += u64::from(q & LIVE_SKILL_LOW != 0);
        self.sigma_adapted += u64::from(q & SIGMA_ADAPTED != 0);
    }

    /// Per voyage, how long after data time `change` the first flag came (`None`: never).
    pub fn first_flag_after(&self, change: f64) -> Vec<Option<f64>> {
        self.flagged_at
            .iter()
            .map(|v| v.iter().find(|&&t| t >= change).map(|t| t - change))
            .collect()
    }
}

/// Which ticks a harness scores: from data time `from` on, while the truth reaches the
/// horizon, every `every`-th of those (the ticks between still step the LSTM).
pub(super) struct ScoredTicks {
    from: f64,
    every: usize,
    candidates: usize,
}

impl ScoredTicks {
    pub(super) fn new(from: f64, every: usize) -> Self {
        Self {
            from,
            every: every.max(1),
            candidates: 0,
        }
    }

    /// Whether the tick of state `i` (of `states`, at data time `t`) with horizon `h` is scored.
    pub(super) fn score(&mut self, i: usize, t: f64, h: usize, states: usize) -> bool {
        i + h < states && t >= self.from - 1e-9 && {
            self.candidates += 1;
            (self.candidates - 1).is_multiple_of(self.every)
        }
    }
}

/// The tick's sample of a voyage's ship state, with its realised outputs for the model's
/// `outputs` (the live verification's truth).
pub(super) fn sample(s: &ShipStateJson, outputs: shipcast_core::features::Outputs) -> ShipSample {
    ShipSample {
        t: s.t,
        pose: Pose {
            x: s.x,
            y: s.y,
            yaw: s.yaw,
        },
        y: Some(outputs.label(s)),
    }
}

/// Adds one voyage to `report`: the daemon's tick started at `states[0]`, ticking once per
/// ship state with `field` (the voyage's true sea) as the received wave field; forecasts are
/// scored from data time `score_from` (default: the first state's time plus the warm-up) while
/// the truth reaches the horizon.
pub fn add_voyage(
    report: &mut HorizonReport,
    model: &Model,
    opts: &HorizonOptions,
    states: &[ShipStateJson],
    field: &WaveField,
    score_from: Option<f64>,
) -> Result<(), ModelError> {
    add_voyage_with(report, model, opts, states, field, None, score_from)
}

/// Where the wave field a harness's tick receives comes from, instead of the true sea.
#[derive(Debug, Clone, Copy)]
pub enum Source<'a> {
    /// The point sensor's wave records ([`reconstructed`]).
    Sensor(reconstructed::Input<'a>),
    /// The wave radar's sweeps ([`radar`]).
    Radar(radar::Input<'a>),
}

/// A [`Source`]'s lockstep reconstruction over one voyage.
enum Feeding<'a> {
    Sensor(reconstructed::Feeder<'a>),
    Radar(radar::Feeder<'a>),
}

impl<'a> Feeding<'a> {
    fn new(source: &Source<'a>) -> Self {
        match source {
            Source::Sensor(i) => Feeding::Sensor(reconstructed::Feeder::new(i)),
            Source::Radar(i) => Feeding::Radar(radar::Feeder::new(i)),
        }
    }

    fn at(&mut self, t: f64, report: &mut HorizonReport) -> Option<&FieldSample> {
        match self {
            Feeding::Sensor(f) => f.at(t, report),
            Feeding::Radar(f) => f.at(t, report),
        }
    }
}

/// [`add_voyage`] with the wave field the tick receives reconstructed from the voyage's wave
/// records or radar sweeps (`input`: as the lockstep daemon's reconstruction thread gives it, from the tick
/// after each window ends, with its prediction zone) instead of the true sea `field`; the tick
/// runs from the first reconstructed field on, and `report.reconstruction` gathers the zone's
/// reach and the reconstructed elevation's own skill. `None`: [`add_voyage`].
pub fn add_voyage_with(
    report: &mut HorizonReport,
    model: &Model,
    opts: &HorizonOptions,
    states: &[ShipStateJson],
    field: &WaveField,
    input: Option<&Source<'_>>,
    score_from: Option<f64>,
) -> Result<(), ModelError> {
    let started = std::time::Instant::now();
    let Some(first) = states.first() else {
        return Ok(());
    };
    let h = opts.settings.horizon;
    let outputs = model.meta.outputs;
    let labels: Vec<[f64; FORECAST_DOFS]> = states.iter().map(|s| outputs.label(s)).collect();
    let mut quiet = opts.settings.clone();
    quiet.horizon = 0;
    let truth = FieldSample {
        t: first.t,
        field: field.clone(),
        zone: None,
    };
    let from = score_from.unwrap_or(first.t + opts.warmup_s);
    let mut state = TickState::new(model, &opts.settings)?;
    let mut feed = input.map(Feeding::new);
    let mut out = Box::<Forecast>::default();
    let mut scored = ScoredTicks::new(from, opts.score_every);
    if let Some(f) = report.flags.as_mut() {
        f.flagged_at.push(Vec::new());
    }
    for (i, s) in states.iter().enumerate() {
        let t = s.t;
        let score = scored.score(i, t, h, states.len());
        let ship = sample(s, outputs);
        let received = match feed.as_mut() {
            None => &truth,
            Some(f) => match f.at(t, report) {
                Some(r) => r,
                // No field yet: the daemon does not step the model.
                None if score => {
                    return Err(ModelError::Input(format!(
                        "horizon: no reconstructed field at the scored tick t = {t} s (score_from too early?)"
                    )));
                }
                None => continue,
            },
        };
        let inputs = TickInputs {
            t,
            ship: &ship,
            field: received,
            degraded: false,
            work: None,
        };
        // With the live verification on, every tick is the daemon's full tick (its forecasts
        // are what it scores and adapts to); otherwise the ticks between scored ones only
        // step the LSTM.
        let settings = if score || opts.settings.verification.enabled {
            &opts.settings
        } else {
            &quiet
        };
        tick::step(&mut state, &inputs, model, settings, &mut out)?;
        if let Some(f) = report.flags.as_mut()
            && t >= first.t + opts.warmup_s - 1e-9
        {
            f.add(out.quality, t, score);
        }
        if !score {
            continue;
        }
        if input.is_some() {
            reconstructed::score(
                report,
                model,
                &state,
                &ship,
                received,
                field,
                &states[i..=i + h],
                &out,
            );
        }
        if let Some(Source::Radar(_)) = input {
            radar::score(report, model, received, field, &states[i..=i + h]);
        }
        report.forecasts += 1;
        score_forecast(report, model, &out, &labels[i..=i + h]);
        if opts.baselines {
            let (ahead, labels) = (&states[i..=i + h], &labels[i..=i + h]);
            score_other_frames(
                report, model, &state, &out, &ship, received, ahead, labels, first.t,
            )?;
        }
    }
    report.voyages += 1;
    report.seconds += started.elapsed().as_secs_f64();
    Ok(())
}

/// Scores one forecast `out` against the truth `labels[lead]` (`lead = 0..=H`): the published
/// σ, the raw MC-dropout σ (the calibration's scale taken out), persistence, and the z-scores.
fn score_forecast(
    report: &mut HorizonReport,
    model: &Model,
    out: &Forecast,
    labels: &[[f64; FORECAST_DOFS]],
) {
    let scale = |d: usize, lead: usize| {
        model
            .meta
            .calibration
            .as_ref()
            .map_or(1.0, |c| c.scale(d, lead))
    };
    for d in 0..FORECAST_DOFS {
        let (m0, s0) = (out.nowcast_mean[d], out.nowcast_std[d]);
        for (lead, truth) in labels.iter().enumerate() {
            let (m, sd) = if lead == 0 {
                (m0, s0)
            } else {
                (out.mean[d][lead - 1], out.std[d][lead - 1])
            };
            let y = truth[d];
            report.main[d][lead].add(m, sd, y);
            let raw = sd / scale(d, lead);
            report.raw[d][lead].add(m, raw, y);
            report.persistence[d][lead].add(m0, 0.0, y);
            if let Some(z) = report.z.get_mut(d) {
                z[lead].push((y - m) / raw.max(1e-12));
            }
        }
    }
}

/// Scores the forecast (its nowcast `out`'s) the tick's state gives along the other frames the report compares
/// (the voyage's true future track `ahead`, the frame of the daemon's start at `t0`, the live
/// mean motion's), against `labels` (`ahead`'s outputs), for those the report keeps.
#[allow(clippy::too_many_arguments)]
fn score_other_frames(
    report: &mut HorizonReport,
    model: &Model,
    state: &TickState,
    out: &Forecast,
    ship: &ShipSample,
    received: &FieldSample,
    ahead: &[ShipStateJson],
    labels: &[[f64; FORECAST_DOFS]],
    t0: f64,
) -> Result<(), ModelError> {
    let (h, dt, t) = (ahead.len() - 1, model.dt(), ship.t);
    let outputs = model.meta.outputs;
    let true_path: Vec<Pose> = ahead.iter().map(|s| sample(s, outputs).pose).collect();
    let mut start_path = Vec::with_capacity(h + 1);
    frame::anchored_path(
        &model.meta.estimated_frame,
        ship.pose,
        t - t0,
        dt,
        h + 1,
        &mut start_path,
    );
    let mean_motion_path = if report.mean_motion.is_some() {
        let live = tick::live_frame(model, &state.track, ship, t);
        tick::frame_path(model, &live, h)
    } else {
        Vec::new()
    };
    for (path, scores) in [
        (&true_path, report.true_track.as_mut()),
        (&start_path, report.start_anchored.as_mut()),
        (&mean_motion_path, report.mean_motion.as_mut()),
    ] {
        let Some(scores) = scores else { continue };
        let (mean, std) = tick::ahead_on_path(state, model, &received.field, t, path)?;
        for (d, row) in scores.iter_mut().enumerate() {
            row[0].add(out.nowcast_mean[d], out.nowcast_std[d], labels[0][d]);
            for (lead, cell) in row.iter_mut().enumerate().skip(1) {
                let k = (lead - 1) * FORECAST_DOFS + d;
                cell.add(mean[k], std[k], labels[lead][d]);
            }
        }
    }
    Ok(())
}

/// Scores `model` over `voyages` (each ticked from its first ship state with its own true sea).
pub fn run(
    model: &Model,
    voyages: &[crate::train::dataset::VoyageData],
    opts: &HorizonOptions,
) -> Result<HorizonReport, ModelError> {
    let mut report = HorizonReport::new(model, opts);
    for v in voyages {
        add_voyage(&mut report, model, opts, &v.states, &v.field, None)?;
        tracing::info!(
            voyage = %v.name,
            forecasts = report.forecasts,
            seconds = report.seconds,
            "voyage scored"
        );
    }
    Ok(report)
}

mod calibration;
pub use calibration::{
    CalibrationMethod, CalibrationSource, SMOOTH_S, calibrate_dir, calibration, fit_calibration,
    smooth_over_leads,
};
pub mod operability;
pub mod overview;
pub mod radar;
pub mod reconstructed;
mod report;
pub use report::{TABLE_LEADS_S, flags_line, markdown, to_json, write};

/// What `evaluate --horizon` and `calibrate` run: the daemon's defaults unless given.
#[derive(Debug, Clone)]
pub struct RunConfig {
    pub members: usize,
    pub horizon: usize,
    pub seed: u64,
    /// Data time not scored at each voyage's start (s); also the tick's warm-up.
    pub warmup_s: f64,
    pub score_every: usize,
    pub baselines: bool,
    /// The horizon frame (`[ensemble] frame`).
    pub frame: tick::HorizonFrame,
    /// The members' rollout masks (`[ensemble] rollout_masks`).
    pub rollout_masks: shipcast_core::model::ensemble::RolloutMasks,
    /// The daemon's live verification, adaptive σ and envelope check (`[verification]`);
    /// off, the published σ is the offline calibration's alone, as `calibrate` needs it.
    pub verification: bool,
}

impl RunConfig {
    /// The daemon's `[ensemble]` defaults (N = 16, H = 120, warm-up 90 s), every 4th tick
    /// scored, baselines on.
    pub fn daemon_defaults() -> Self {
        let e = shipcast_daemon::config::EnsembleSection::default();
        Self {
            members: e.members,
            horizon: e.horizon,
            seed: e.seed,
            warmup_s: e.warmup_s,
            score_every: 4,
            baselines: true,
            frame: e.frame,
            rollout_masks: e.rollout_masks,
            verification: false,
        }
    }

    /// The model in `model_dir` and the options for it, checked (the error names the key).
    pub fn load(&self, model_dir: &Path) -> anyhow::Result<(Model, HorizonOptions)> {
        use anyhow::Context;
        let model = Model::load(model_dir).with_context(|| model_dir.display().to_string())?;
        let opts = self.options(&model, false);
        opts.settings
            .check(&model)
            .map_err(|(k, m)| anyhow::anyhow!("{k}: {m}"))?;
        Ok((model, opts))
    }

    /// The options for `model`, as the daemon's [`shipcast_daemon::config::ServeConfig`] would
    /// set them.
    pub fn options(&self, model: &Model, keep_z: bool) -> HorizonOptions {
        let mut serve = shipcast_daemon::config::ServeConfig::default();
        serve.ensemble.members = self.members;
        serve.ensemble.horizon = self.horizon;
        serve.ensemble.seed = self.seed;
        serve.ensemble.warmup_s = self.warmup_s;
        serve.ensemble.frame = self.frame;
        serve.ensemble.rollout_masks = self.rollout_masks;
        serve.verification.enabled = self.verification;
        HorizonOptions {
            settings: serve.tick_settings(model.dt()),
            warmup_s: self.warmup_s,
            score_every: self.score_every,
            baselines: self.baselines,
            keep_z,
        }
    }
}

/// `shipcast evaluate --horizon`: scores the model in `model_dir` on the voyages in `voyages`
/// and writes the report into `out`; returns the Markdown table.
pub fn evaluate_dir(
    model_dir: &Path,
    voyages: &Path,
    out: &Path,
    cfg: &RunConfig,
) -> anyhow::Result<String> {
    let (model, opts) = cfg.load(model_dir)?;
    let data = crate::train::dataset::load_voyages(&[voyages])?;
    let report = run(&model, &data, &opts)?;
    write(&report, out)?;
    Ok(markdown(&report))
}

/// `shipcast evaluate --horizon --conditions NAME=DIR …`: scores the model on each voyage set
/// (a condition) into `out/NAME/` and returns a Markdown summary, one row per condition: the
/// forecasts, the share flagged, the first flag after `change` (s of data time, if given), and
/// per DoF the skill at +0 / +30 / +60 s and the least share inside ±2σ over the leads.
pub fn evaluate_conditions(
    model_dir: &Path,
    sets: &[(String, std::path::PathBuf)],
    out: &Path,
    cfg: &RunConfig,
    change: Option<f64>,
) -> anyhow::Result<String> {
    use anyhow::Context;
    let (model, opts) = cfg.load(model_dir)?;
    let lead = |s: f64| ((s / model.dt()).round() as usize).min(opts.settings.horizon);
    let mut md = String::from(
        "| condition | voyages | forecasts | flagged | DoF: skill +0 / +30 / +60 s, least ±2σ over 0–60 s |\n| --- | ---: | ---: | --- | --- |\n",
    );
    let mut verdicts = Vec::with_capacity(sets.len());
    for (name, dir) in sets {
        let data = crate::train::dataset::load_voyages(&[dir])
            .with_context(|| format!("--conditions {name}={}", dir.display()))?;
        let report = run(&model, &data, &opts)?;
        write(&report, &out.join(name))?;
        let flagged = report
            .flags
            .as_ref()
            .map_or("(verification off)".to_owned(), |f| flags_line(f, change));
        let dofs: Vec<String> = report
            .dof_names
            .iter()
            .enumerate()
            .map(|(d, n)| {
                let row = &report.main[d];
                let least = row[..=lead(60.0)]
                    .iter()
                    .map(Acc::within_2sigma)
                    .fold(f64::INFINITY, f64::min);
                format!(
                    "{n} {} / {} / {}, {:.0} %",
                    two_decimals(row[0].skill()),
                    two_decimals(row[lead(30.0)].skill()),
                    two_decimals(row[lead(60.0)].skill()),
                    100.0 * least
                )
            })
            .collect();
        md.push_str(&format!(
            "| {name} | {} | {} | {flagged} | {} |\n",
            report.voyages,
            report.forecasts,
            dofs.join("; ")
        ));
        tracing::info!(condition = %name, forecasts = report.forecasts, "condition scored");
        verdicts.push(overview::CellVerdict::of(name, &report));
    }
    std::fs::create_dir_all(out).with_context(|| out.display().to_string())?;
    std::fs::write(out.join("conditions.md"), &md)
        .with_context(|| format!("writing {}", out.join("conditions.md").display()))?;
    let title = format!("{} over {} cells", model_dir.display(), verdicts.len());
    if let Some(svg) = overview::svg(&title, &verdicts) {
        let path = out.join("overview.svg");
        std::fs::write(&path, svg).with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(md)
}

#[cfg(test)]
mod tests;
