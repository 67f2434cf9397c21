//! The live frame: where the ship is and how it moves from its recent track alone, the frame
//! along the horizon for the model's frame mode, how far that horizon stays inside a
//! reconstructed field's prediction zone, and whether the ship is turning.

use std::collections::VecDeque;

use shipcast_core::features::Outputs;
use shipcast_core::frame::{self, FrameMode, Motion, Pose};
use shipcast_core::probes;
use shipcast_core::waves;

use super::{MOTION_WINDOW_S, Model, ShipSample, TickState};

/// Where the live ship is and how it moves, from its recent track alone.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LiveFrame {
    /// The pose at the tick's time (dead reckoned when the ship state is older).
    pub pose: Pose,
    /// The mean motion over the last [`MOTION_WINDOW_S`].
    pub motion: Motion,
    /// The mean heading at the tick's time (rad): the yaw without its wave-induced oscillation.
    pub mean_yaw: f64,
    /// The manoeuvre's phase on the estimated frame (s since its start) matched by the live
    /// speed and yaw rate ([`MotionProfile::phase`]).
    pub phase: f64,
    /// The mean motion was measured (false: fewer than two ship states yet; the estimated
    /// frame's initial motion stands in, during the warm-up).
    pub measured: bool,
}

/// The live frame at data time `t` from the ship's recent `track` and its latest state `ship`
/// (`ship.t ≤ t`).
pub fn live_frame(
    model: &Model,
    track: &VecDeque<ShipSample>,
    ship: &ShipSample,
    t: f64,
) -> LiveFrame {
    let window: Vec<(f64, Pose)> = track
        .iter()
        .filter(|s| s.t <= ship.t)
        .map(|s| (s.t, s.pose))
        .collect();
    let (motion, mean_yaw, measured) = match frame::mean_motion(&window) {
        Some((m, yaw)) => (m, yaw, true),
        None => (model.profile.at(0.0), ship.pose.yaw, false),
    };
    let phase = if measured {
        model.profile.phase(motion)
    } else {
        0.0
    };
    let tau = t - ship.t;
    let (pose, mean_yaw) = if tau > 0.0 {
        (
            frame::advance(ship.pose, motion, tau),
            mean_yaw + motion.r * tau,
        )
    } else {
        (ship.pose, mean_yaw)
    };
    LiveFrame {
        pose,
        motion,
        mean_yaw,
        phase,
        measured,
    }
}

/// The frame at `t + h dt`, `h = 0..=horizon`, for the model's frame mode, from the live frame.
pub fn frame_path(model: &Model, live: &LiveFrame, horizon: usize) -> Vec<Pose> {
    let est = &model.meta.estimated_frame;
    let dt = model.dt();
    match model.meta.frame_mode {
        FrameMode::Estimated => {
            let t0 = frame::nearest_time(est, live.pose.x, live.pose.y);
            (0..=horizon)
                .map(|h| est.pose_at(t0 + h as f64 * dt))
                .collect()
        }
        FrameMode::Actual | FrameMode::Anchored => {
            let mut out = Vec::with_capacity(horizon + 1);
            frame::mean_motion_path(
                &model.profile,
                live.phase,
                live.pose,
                live.mean_yaw,
                live.motion,
                dt,
                horizon + 1,
                &mut out,
            );
            out
        }
    }
}

/// Horizon steps inside `zone` for probes `layout` along the frame `path` (`path[h]` at data
/// time `times[h]`, `h = 0..=H`): the largest `v ≤ H` such that at every step `h = 0..=v` (the
/// nowcast included) every probe's earth position lies inside the zone at that step's time.
/// 0 when the nowcast itself is outside. No zone (a received field): `H`.
pub fn valid_steps(
    zone: Option<&waves::Zone>,
    layout: &probes::ProbeLayout,
    path: &[Pose],
    times: &[f64],
) -> usize {
    let horizon = path.len().min(times.len()).saturating_sub(1);
    match zone {
        None => horizon,
        Some(zone) => valid_steps_upto(&mut zone.checker(), layout, path, times, horizon),
    }
}

/// [`valid_steps`] through a zone checker (kept across the members' tracks of one tick: it
/// remembers which sweep met the last probe), looking no further than `limit` steps: `min(limit,
/// valid_steps(…))`, so the minimum over tracks checks each track only as far as the shortest
/// so far.
pub fn valid_steps_upto(
    check: &mut waves::ZoneCheck<'_>,
    layout: &probes::ProbeLayout,
    path: &[Pose],
    times: &[f64],
    limit: usize,
) -> usize {
    let horizon = path.len().min(times.len()).saturating_sub(1).min(limit);
    let mut inside = |pose: &Pose, t: f64| {
        layout
            .earth_points(*pose)
            .all(|(x, y)| check.contains(x, y, t))
    };
    match path
        .iter()
        .zip(times)
        .take(horizon + 1)
        .position(|(p, &t)| !inside(p, t))
    {
        None => horizon,
        Some(0) => 0,
        Some(first_out) => first_out - 1,
    }
}

/// The rule that tells turning from course keeping by the live mean track's curvature in ship
/// lengths, `L/R = |r| L / U` ([`Manoeuvre::curvature`]; `r` and `U` the live frame's mean
/// yaw rate and speed over [`MOTION_WINDOW_S`]), with hysteresis: turning above `enter`,
/// course keeping again below `leave` (`[model] turn_enter`, `turn_leave`,
/// `ship_length_m`). Dimensionless, so one threshold holds at every speed: a turning circle's
/// radius scales with the ship, not with its speed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Manoeuvre {
    pub enter: f64,
    pub leave: f64,
    pub length_m: f64,
}

impl Manoeuvre {
    /// `L/R` of a mean motion (`U` floored at 0.1 m/s, so a ship at rest has a finite one).
    pub fn curvature(&self, m: &Motion) -> f64 {
        m.r.abs() * self.length_m / m.u.hypot(m.v).max(0.1)
    }

    /// Whether the ship is turning now, given whether it was and its live frame: unchanged
    /// until the mean motion is measured over a full window.
    pub fn turning(&self, was: bool, live: &LiveFrame, window_full: bool) -> bool {
        if !(live.measured && window_full) {
            return was;
        }
        let c = self.curvature(&live.motion);
        if was { c > self.leave } else { c > self.enter }
    }

    /// The judgement after a tick at `t` by `model` (the one forecasting: turning if its
    /// outputs are): whether the ship is turning now, and the curvature it was judged by, from
    /// the live frame over `state`'s track. `None` before the first ship state.
    pub fn judge(&self, state: &TickState, model: &Model, t: f64) -> Option<(bool, f64)> {
        let (first, last) = (state.track.front()?, state.track.back()?);
        let live = live_frame(model, &state.track, last, t);
        let full = last.t - first.t >= MOTION_WINDOW_S - model.dt() - 1e-9;
        let was = model.meta.outputs == Outputs::Turning;
        Some((self.turning(was, &live, full), self.curvature(&live.motion)))
    }
}
