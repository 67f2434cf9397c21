//! The wave radar as the daemon's reconstruction source (issue 16): the sweeps of the last
//! window, a cadence, and the inversion as a job off the tick's critical path.
//!
//! - [`RadarFeed`] (pure, no thread, no I/O): keeps the received [`Sweep`]s and says when an
//!   inversion is due ([`RadarFeed::due`]): every [`RadarFeedConfig::every_s`] of data time
//!   once the sweeps span the window. Only *complete* sweeps at or before the tick's time are
//!   used and the window ends at the newest one's last ray, so sweeps that arrived early (a
//!   full-speed replay) change nothing: a lockstep replay inverts the same windows at any
//!   speed, whatever the phase of the ticks against the rotation.
//! - [`radar_job`]: one inversion ([`radar::invert`]), with the mean direction given or
//!   estimated from the same sweeps ([`radar::estimate_direction`]), timed. The daemon runs it
//!   on its reconstruction thread (the job submitted at one tick is taken at the next, as
//!   [`super::reconstructor`]'s point-sensor `Feed` / `reconstruct_job`); the offline harness
//!   ([`super::horizon::radar`]) calls it in line with the same [`RadarFeed`], so it sees what
//!   the daemon sees.
//! - [`RadarFinished::into_sample`]: the tick's [`FieldSample`], with its [`waves::Zone::Radar`]
//!   (from which the forecast's `valid_steps` and `outside_prediction_zone` come).
//!
//! Owns no thread, no message and no recording (the `/wave_scan` message and `serve`'s wiring
//! are `msg::wave_scan` and the reconstructor's).

use std::collections::VecDeque;
use std::sync::Arc;
use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::tick::FieldSample;
use shipcast_core::waves::radar::{RadarConfig, Sweep};
use shipcast_core::waves::reconstruct::DirectionSetting;
use shipcast_core::waves::reconstruct::radar::{
    self, RadarInversionConfig, RadarInversionError, RadarReconstruction,
};
use shipcast_core::waves::{self, heading};

/// How the daemon inverts radar sweeps; every key has a default (`RadarFeedConfig::default()`).
///
/// ```toml
/// every_s = 2.0                                    # s of data time between inversions
/// direction = { kind = "estimate", step_deg = 10.0 }  # or { kind = "given", direction_deg = 45.0 }
/// [inversion]                                      # waves::reconstruct::radar's keys
/// window_s = 80.0
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RadarFeedConfig {
    /// Data time between inversions (s), > 0; default 2 (one rotation of the default radar;
    /// the inversion costs 0.3–0.7 s, docs/radar.md).
    pub every_s: f64,
    /// The waves' mean direction of travel (earth frame, counter-clockwise from earth x,
    /// where the waves go): given, or estimated from the window's sweeps by a coarse fan
    /// search minimising the least-squares residual ([`radar::estimate_direction`]; `step_deg`
    /// is the coarse grid, ≤ 30). Default estimate, 10°.
    pub direction: DirectionSetting,
    /// The inversion ([`RadarInversionConfig`]).
    pub inversion: RadarInversionConfig,
}

impl Default for RadarFeedConfig {
    fn default() -> Self {
        Self {
            every_s: 2.0,
            direction: DirectionSetting::Estimate { step_deg: 10.0 },
            inversion: RadarInversionConfig::default(),
        }
    }
}

impl RadarFeedConfig {
    /// Checks every key; the error names it (`inversion.…` for the inversion's).
    pub fn validate(&self) -> Result<(), (String, String)> {
        if !(self.every_s.is_finite() && self.every_s > 0.0) {
            return Err((
                "every_s".into(),
                format!("must be finite and > 0 s, got {}", self.every_s),
            ));
        }
        match self.direction {
            DirectionSetting::Given { direction_deg } if !direction_deg.is_finite() => {
                return Err((
                    "direction".into(),
                    format!("direction_deg must be finite, got {direction_deg}"),
                ));
            }
            DirectionSetting::Estimate { step_deg } if !(step_deg > 0.0 && step_deg <= 30.0) => {
                return Err((
                    "direction".into(),
                    format!("step_deg must be in (0, 30] degrees, got {step_deg}"),
                ));
            }
            _ => {}
        }
        self.inversion.validate().map_err(|e| match e {
            RadarInversionError::Config { key, reason } => (format!("inversion.{key}"), reason),
            other => ("inversion".into(), other.to_string()),
        })
    }
}

/// One inversion to run: the complete sweeps of the window ending at `t_end`.
#[derive(Debug, Clone)]
pub struct RadarJob {
    /// Data time of the window's last ray (s): the field is in effect from there.
    pub t_end: f64,
    /// The sweeps overlapping `[t_end − window_s, t_end]`, oldest first (shared, not copied).
    pub sweeps: Vec<Arc<Sweep>>,
}

/// A finished inversion.
#[derive(Debug, Clone)]
pub struct RadarFinished {
    /// The job's window end (s).
    pub t_end: f64,
    /// The mean direction of travel used (rad; NaN if the estimate failed).
    pub direction: f64,
    /// The field, its zone and the fit's figures, or why it failed.
    pub result: Result<RadarReconstruction, RadarInversionError>,
    /// Wall-clock compute time (s), direction estimate included.
    pub compute_s: f64,
}

impl RadarFinished {
    /// The tick's field: in effect from `t_end`, with its radar zone.
    pub fn into_sample(self) -> Result<FieldSample, RadarInversionError> {
        self.result.map(|r| FieldSample {
            t: self.t_end,
            field: r.field,
            zone: Some(waves::Zone::Radar(r.zone)),
        })
    }
}

/// Runs one job (on whichever thread calls it): the direction (given or estimated from the
/// job's sweeps), then the inversion.
pub fn radar_job(job: &RadarJob, cfg: &RadarFeedConfig) -> RadarFinished {
    let started = Instant::now();
    let direction = match cfg.direction {
        DirectionSetting::Given { direction_deg } => Ok(direction_deg.to_radians()),
        DirectionSetting::Estimate { step_deg } => {
            radar::estimate_direction(&job.sweeps, job.t_end, &cfg.inversion, step_deg)
        }
    };
    let (direction, result) = match direction {
        Ok(d) => (
            heading::wrap_pi(d),
            radar::invert(&job.sweeps, d, job.t_end, &cfg.inversion),
        ),
        Err(e) => (f64::NAN, Err(e)),
    };
    RadarFinished {
        t_end: job.t_end,
        direction,
        result,
        compute_s: started.elapsed().as_secs_f64(),
    }
}

/// First and last ray time of a sweep (s), `None` without rays or with a non-finite time.
fn span(s: &Sweep) -> Option<(f64, f64)> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for r in &s.rays {
        if !r.t.is_finite() {
            return None;
        }
        lo = lo.min(r.t);
        hi = hi.max(r.t);
    }
    (lo <= hi).then_some((lo, hi))
}

/// Seconds of sweeps kept beyond the window, against the newest received (bounds the memory
/// when no tick asks).
const KEPT_BEYOND_WINDOW_S: f64 = 30.0;

/// The received sweeps and the cadence (pure).
#[derive(Debug, Clone)]
pub struct RadarFeed {
    cfg: RadarFeedConfig,
    /// `(first ray t, last ray t, sweep)`, ascending in first ray time, distinct.
    sweeps: VecDeque<(f64, f64, Arc<Sweep>)>,
    /// The earliest ray since the (re)start (s).
    first: Option<f64>,
    /// The last job's window end (s).
    last_job: Option<f64>,
}

impl RadarFeed {
    pub fn new(cfg: &RadarFeedConfig) -> Self {
        Self {
            cfg: *cfg,
            sweeps: VecDeque::new(),
            first: None,
            last_job: None,
        }
    }

    /// The configuration (for [`radar_job`]).
    pub fn config(&self) -> &RadarFeedConfig {
        &self.cfg
    }

    /// Adds a received sweep (or a sector of one: any rays). A sweep without rays, with a
    /// non-finite time, or starting at the same time as one already held is ignored; one
    /// older than the window of the newest held is dropped.
    pub fn push(&mut self, sweep: impl Into<Arc<Sweep>>) {
        let sweep = sweep.into();
        let Some((lo, hi)) = span(&sweep) else {
            return;
        };
        let at = self.sweeps.partition_point(|s| s.0 < lo);
        if self.sweeps.get(at).is_some_and(|s| s.0 == lo) {
            return;
        }
        self.sweeps.insert(at, (lo, hi, sweep));
        self.first = Some(self.first.map_or(lo, |f| f.min(lo)));
        let newest = self.sweeps.iter().map(|s| s.1).fold(f64::MIN, f64::max);
        let keep_from = newest - self.cfg.inversion.window_s - KEPT_BEYOND_WINDOW_S;
        while self.sweeps.front().is_some_and(|s| s.1 < keep_from) {
            self.sweeps.pop_front();
        }
    }

    /// Forgets everything (a new time line).
    pub fn restart(&mut self) {
        self.sweeps.clear();
        self.first = None;
        self.last_job = None;
    }

    /// Sweeps held.
    pub fn len(&self) -> usize {
        self.sweeps.len()
    }

    pub fn is_empty(&self) -> bool {
        self.sweeps.is_empty()
    }

    /// Called once per tick at data time `t`: the job when an inversion is due, else `None`.
    /// The window ends at `t_end`, the last ray of the newest complete sweep at or before `t`;
    /// due when the sweeps since the (re)start span the window (`t_end − first ray ≥ window_s −
    /// every_s / 2`) and `t_end` is at least `every_s` after the previous job's.
    pub fn due(&mut self, t: f64) -> Option<RadarJob> {
        let t_end = self
            .sweeps
            .iter()
            .filter(|s| s.1 <= t + 1e-9)
            .map(|s| s.1)
            .fold(None, |m: Option<f64>, v| Some(m.map_or(v, |m| m.max(v))))?;
        let every = self.cfg.every_s;
        let window = self.cfg.inversion.window_s;
        if self.first.is_none_or(|f| t_end - f < window - 0.5 * every) {
            return None; // still filling the window
        }
        if self
            .last_job
            .is_some_and(|l| t_end < l + every - 1e-3 * every)
        {
            return None;
        }
        self.last_job = Some(t_end);
        let t_lo = t_end - window;
        let sweeps = self
            .sweeps
            .iter()
            .filter(|s| s.1 <= t_end && s.1 >= t_lo)
            .map(|s| Arc::clone(&s.2))
            .collect();
        while self.sweeps.front().is_some_and(|s| s.1 < t_lo - every) {
            self.sweeps.pop_front();
        }
        Some(RadarJob { t_end, sweeps })
    }
}

/// A coarse radar (15 m cells to 1200 m, a ray every 4°, every imperfection on) and a feed with
/// a 30 s window, 40 wavenumbers and 2000 observations: fast at opt-level 2. For tests (this
/// module's, the radar bench's in `shipcast-offline`); not a configuration to sail with.
pub fn coarse() -> (RadarConfig, RadarFeedConfig) {
    let radar = RadarConfig {
        range_cell_m: 15.0,
        azimuth_step_deg: 4.0,
        range_max_m: 1200.0,
        ..RadarConfig::default()
    };
    let cfg = RadarFeedConfig {
        inversion: RadarInversionConfig {
            window_s: 30.0,
            omega_max: 1.2,
            omega_count: 40,
            max_samples: 2000,
            ..RadarInversionConfig::default()
        },
        ..RadarFeedConfig::default()
    };
    (radar, cfg)
}

#[cfg(test)]
mod tests;
