//! The encounter frame: estimated from training trajectories (the mean of x, y and yaw over all
//! runs at each time step, as the paper does), the actual frame (a voyage's own trajectory), and
//! the anchored frame for onboard use (the live ship pose now, predicted ahead with the mean
//! motion of the estimated frame); the rotation `R_E(ψ)`.
//!
//! Owns no I/O: trajectories come in as poses, from voyages read at the edges (the dataset
//! builds a [`Track`] from a voyage's ship states). Time on a [`Track`] is time since the start
//! of its voyage (simulated voyages start at data time 0, so the two agree there).
//!
//! Offline, the three [`FrameMode`]s give the probes these paths: `Estimated` the one mean
//! track for every voyage; `Actual` each voyage's own track; `Anchored` also each voyage's own
//! track, because for the nowcast the anchored frame at each step *is* the live pose at that
//! step (τ = 0 in [`anchored`]) — so training and evaluating with `Anchored` see exactly the
//! inputs the daemon computes for its nowcast. Only the forecast ahead of now (τ > 0) uses the
//! mean motion: the daemon's tick ([`shipcast_daemon::tick`]) measures the live ship's own
//! [`mean_motion`] and moves it on with [`mean_motion_path`], the manoeuvre's phase matched on
//! the estimated frame's [`MotionProfile`] — nothing is indexed by the time since the daemon
//! started. [`anchored`] and [`anchored_path`] (the estimated frame's mean motion at a given
//! voyage time, turned into the live heading) are the earlier form, kept for comparison.

use serde::{Deserialize, Serialize};

/// A horizontal pose in the earth frame: position (m) and yaw (rad, bow to port +, unwrapped).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Pose {
    pub x: f64,
    pub y: f64,
    pub yaw: f64,
}

/// Poses sampled every `dt` seconds from t = 0.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Track {
    pub dt: f64,
    pub poses: Vec<Pose>,
}

/// Which frame the probes move with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FrameMode {
    /// The paper's: the mean trajectory of the training runs, the same for every voyage.
    Estimated,
    /// Each voyage's own trajectory (the paper's "actual frame" comparison).
    Actual,
    /// Onboard: the live pose at each time (from `ship_state`); ahead of now, predicted from the
    /// live pose with the estimated frame's mean motion.
    Anchored,
}

/// Relative tolerance on equal `dt` of tracks averaged by [`Track::mean_of`].
pub const DT_RELATIVE_TOLERANCE: f64 = 1e-9;

/// What can be wrong with a track or a set of tracks.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FrameError {
    /// A track has no poses.
    #[error("track: no poses")]
    Empty,
    /// The sample interval is not a positive finite number.
    #[error("track: dt must be finite and > 0 s, got {dt}")]
    BadDt { dt: f64 },
    /// A pose holds NaN or infinity.
    #[error("track: pose {index} (t = {t} s): {field} is not finite ({value})")]
    NonFinite {
        index: usize,
        t: f64,
        field: &'static str,
        value: f64,
    },
    /// [`Track::mean_of`] was given no tracks.
    #[error("mean of tracks: no tracks given")]
    NoTracks,
    /// A track of [`Track::mean_of`] is invalid.
    #[error("mean of tracks: track {index}: {source}")]
    Track {
        index: usize,
        #[source]
        source: Box<FrameError>,
    },
    /// The tracks of [`Track::mean_of`] have different sample intervals.
    #[error("mean of tracks: track {index} has dt = {dt} s, track 0 has {expected} s")]
    DtMismatch {
        index: usize,
        dt: f64,
        expected: f64,
    },
    /// The tracks of [`Track::mean_of`] have different lengths.
    #[error("mean of tracks: track {index} has {len} poses, track 0 has {expected}")]
    LengthMismatch {
        index: usize,
        len: usize,
        expected: usize,
    },
}

impl FrameMode {
    /// The track the probes follow offline for a voyage whose own track is `own`: `estimated`
    /// for [`FrameMode::Estimated`], `own` for [`FrameMode::Actual`] and [`FrameMode::Anchored`]
    /// (the anchored nowcast frame is the live pose at each step; see the module docs).
    pub fn offline_track<'a>(self, estimated: &'a Track, own: &'a Track) -> &'a Track {
        match self {
            FrameMode::Estimated => estimated,
            FrameMode::Actual | FrameMode::Anchored => own,
        }
    }

    /// The name used in configs and `model.json`: `estimated`, `actual` or `anchored`.
    pub fn as_str(self) -> &'static str {
        match self {
            FrameMode::Estimated => "estimated",
            FrameMode::Actual => "actual",
            FrameMode::Anchored => "anchored",
        }
    }
}

impl Track {
    /// A validated track (see [`Track::validate`]).
    pub fn new(dt: f64, poses: Vec<Pose>) -> Result<Self, FrameError> {
        let track = Self { dt, poses };
        track.validate()?;
        Ok(track)
    }

    /// Checks the track: `dt` finite and > 0, at least one pose, every value finite.
    pub fn validate(&self) -> Result<(), FrameError> {
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return Err(FrameError::BadDt { dt: self.dt });
        }
        if self.poses.is_empty() {
            return Err(FrameError::Empty);
        }
        for (index, p) in self.poses.iter().enumerate() {
            for (field, value) in [("x", p.x), ("y", p.y), ("yaw", p.yaw)] {
                if !value.is_finite() {
                    return Err(FrameError::NonFinite {
                        index,
                        t: index as f64 * self.dt,
                        field,
                        value,
                    });
                }
            }
        }
        Ok(())
    }

    /// Number of poses.
    pub fn len(&self) -> usize {
        self.poses.len()
    }

    /// True when the track has no poses (never for a validated track).
    pub fn is_empty(&self) -> bool {
        self.poses.is_empty()
    }

    /// Time of the last pose (s): `(len − 1) dt`; 0 for a single pose.
    pub fn duration(&self) -> f64 {
        self.poses.len().saturating_sub(1) as f64 * self.dt
    }

    /// The pose at time `t` (s since the track's start), linearly interpolated between samples
    /// (yaw too: it is unwrapped, so no wrapping is needed).
    ///
    /// Outside `[0, duration]` the track is **extrapolated linearly** from its first or last
    /// segment (a ship keeps its last velocity and turn rate), which is what the anchored
    /// forecast needs near the end of the estimated frame. A single-pose track is constant.
    /// An empty track or a non-finite `t` gives a NaN pose; it never panics.
    pub fn pose_at(&self, t: f64) -> Pose {
        let n = self.poses.len();
        if n == 0 || !t.is_finite() || !(self.dt.is_finite() && self.dt > 0.0) {
            return Pose {
                x: f64::NAN,
                y: f64::NAN,
                yaw: f64::NAN,
            };
        }
        if n == 1 {
            return self.poses[0];
        }
        let s = t / self.dt;
        // The segment [i, i + 1] holding s, clamped to the first or last one (extrapolation).
        let i = if s <= 0.0 {
            0
        } else {
            (s.floor() as usize).min(n - 2)
        };
        let w = s - i as f64;
        let (a, b) = (self.poses[i], self.poses[i + 1]);
        if w == 0.0 {
            return a;
        }
        Pose {
            x: a.x + w * (b.x - a.x),
            y: a.y + w * (b.y - a.y),
            yaw: a.yaw + w * (b.yaw - a.yaw),
        }
    }

    /// The paper's estimated encounter frame: the mean of x, y and yaw over all `tracks` at each
    /// time step. Yaw is unwrapped (continuous), so its plain arithmetic mean is the mean
    /// heading; no circular mean is needed.
    ///
    /// Every track must be valid, share `dt` (within [`DT_RELATIVE_TOLERANCE`] relative) and
    /// have the **same length** — a differing length is an error naming the track, not a silent
    /// truncation (the dataset needs equal lengths anyway). The mean has the first track's `dt`.
    pub fn mean_of(tracks: &[Track]) -> Result<Track, FrameError> {
        let first = tracks.first().ok_or(FrameError::NoTracks)?;
        for (index, t) in tracks.iter().enumerate() {
            t.validate().map_err(|e| FrameError::Track {
                index,
                source: Box::new(e),
            })?;
            if (t.dt - first.dt).abs() > DT_RELATIVE_TOLERANCE * first.dt {
                return Err(FrameError::DtMismatch {
                    index,
                    dt: t.dt,
                    expected: first.dt,
                });
            }
            if t.len() != first.len() {
                return Err(FrameError::LengthMismatch {
                    index,
                    len: t.len(),
                    expected: first.len(),
                });
            }
        }
        let m = tracks.len() as f64;
        let poses = (0..first.len())
            .map(|i| {
                let (mut x, mut y, mut yaw) = (0.0, 0.0, 0.0);
                for t in tracks {
                    let p = t.poses[i];
                    x += p.x;
                    y += p.y;
                    yaw += p.yaw;
                }
                Pose {
                    x: x / m,
                    y: y / m,
                    yaw: yaw / m,
                }
            })
            .collect();
        Ok(Track {
            dt: first.dt,
            poses,
        })
    }
}

/// `R_E(ψ)`: the 2-D rotation by `yaw` (rad, counter-clockwise), taking body-axis vectors to
/// the earth frame: `[[cos ψ, −sin ψ], [sin ψ, cos ψ]]` (row-major).
pub fn rotation(yaw: f64) -> [[f64; 2]; 2] {
    let (s, c) = yaw.sin_cos();
    [[c, -s], [s, c]]
}

/// The 3-D rotation from body to earth axes for roll `φ`, pitch `θ` and yaw `ψ` (rad, z-y-x
/// order; body x forward, y to port, z up; roll starboard down +, pitch bow down +):
/// `R = R_z(ψ) R_y(θ) R_x(φ)`, row-major, so that `v_earth = R v_body`.
pub fn body_to_earth(roll: f64, pitch: f64, yaw: f64) -> [[f64; 3]; 3] {
    let (sf, cf) = roll.sin_cos();
    let (st, ct) = pitch.sin_cos();
    let (sp, cp) = yaw.sin_cos();
    [
        [cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf],
        [sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf],
        [-st, ct * sf, ct * cf],
    ]
}

/// `m v` for a 3 × 3 row-major matrix (with [`body_to_earth`]: a body vector in earth axes).
pub fn rotate(m: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    [
        m[0][0] * v[0] + m[0][1] * v[1] + m[0][2] * v[2],
        m[1][0] * v[0] + m[1][1] * v[1] + m[1][2] * v[2],
        m[2][0] * v[0] + m[2][1] * v[1] + m[2][2] * v[2],
    ]
}

/// The earth-frame position (m) of the point at body offset `(body_offset_x, body_offset_y)`
/// (m; x forward, y to port) from a frame at `pose`: `x_E + R_E(ψ) x_b`.
pub fn to_earth(pose: Pose, body_offset_x: f64, body_offset_y: f64) -> (f64, f64) {
    let (s, c) = pose.yaw.sin_cos();
    (
        pose.x + c * body_offset_x - s * body_offset_y,
        pose.y + s * body_offset_x + c * body_offset_y,
    )
}

/// The anchored frame `tau` seconds after `t_now`: the `live` pose at `t_now`, predicted ahead
/// with the mean motion of the `estimated` frame `E` over `[t_now, t_now + τ]`, turned into the
/// live heading:
///
/// - position = live + R(ψ_live − ψ_E(t_now)) · (E.pos(t_now + τ) − E.pos(t_now)),
/// - yaw = ψ_live + ψ_E(t_now + τ) − ψ_E(t_now).
///
/// `τ = 0` gives the live pose exactly; `live = E(t_now)` gives `E(t_now + τ)`. Times are since
/// the voyage's start; beyond the estimated track's end [`Track::pose_at`] extrapolates linearly.
pub fn anchored(estimated: &Track, live: Pose, t_now: f64, tau: f64) -> Pose {
    if tau == 0.0 {
        return live;
    }
    let now = estimated.pose_at(t_now);
    let ahead = estimated.pose_at(t_now + tau);
    let (s, c) = (live.yaw - now.yaw).sin_cos();
    let (dx, dy) = (ahead.x - now.x, ahead.y - now.y);
    Pose {
        x: live.x + c * dx - s * dy,
        y: live.y + s * dx + c * dy,
        yaw: live.yaw + (ahead.yaw - now.yaw),
    }
}

/// The anchored frame at `t_now + h dt` for `h = 0..steps` (the forecast horizon, the first
/// entry the live pose), written into `out` (cleared first; no allocation once it has room).
pub fn anchored_path(
    estimated: &Track,
    live: Pose,
    t_now: f64,
    dt: f64,
    steps: usize,
    out: &mut Vec<Pose>,
) {
    out.clear();
    out.extend((0..steps).map(|h| anchored(estimated, live, t_now, h as f64 * dt)));
}

/// A ship's motion in its own axes: surge `u` and sway `v` velocity (m/s, body x forward, y to
/// port) and yaw rate `r` (rad/s, counter-clockwise).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Motion {
    pub u: f64,
    pub v: f64,
    pub r: f64,
}

impl std::ops::Add for Motion {
    type Output = Motion;
    fn add(self, o: Motion) -> Motion {
        Motion {
            u: self.u + o.u,
            v: self.v + o.v,
            r: self.r + o.r,
        }
    }
}

impl std::ops::Sub for Motion {
    type Output = Motion;
    fn sub(self, o: Motion) -> Motion {
        Motion {
            u: self.u - o.u,
            v: self.v - o.v,
            r: self.r - o.r,
        }
    }
}

/// `sin(a)/a`, 1 at 0.
fn sinc(a: f64) -> f64 {
    if a.abs() < 1e-6 {
        1.0 - a * a / 6.0
    } else {
        a.sin() / a
    }
}

/// The pose `tau` seconds after `pose` for a ship holding `m` (constant body velocities and
/// yaw rate): an exact circular arc (a straight line for `r = 0`). The chord of the arc is the
/// body velocity turned into the mid heading `ψ + r τ / 2`, times `τ sinc(r τ / 2)`.
pub fn advance(pose: Pose, m: Motion, tau: f64) -> Pose {
    let half = 0.5 * m.r * tau;
    let k = tau * sinc(half);
    let (s, c) = (pose.yaw + half).sin_cos();
    Pose {
        x: pose.x + k * (c * m.u - s * m.v),
        y: pose.y + k * (s * m.u + c * m.v),
        yaw: pose.yaw + m.r * tau,
    }
}

/// The constant motion that takes `a` to `b` in `tau` seconds along a circular arc (the inverse
/// of [`advance`]: `advance(a, chord_motion(a, b, τ), τ) == b`).
pub fn chord_motion(a: Pose, b: Pose, tau: f64) -> Motion {
    let r = (b.yaw - a.yaw) / tau;
    chord_motion_with_rate(a.yaw, b.x - a.x, b.y - a.y, r, tau)
}

/// The body velocities that move a ship at heading `yaw0` turning at `r` by `(dx, dy)` in `tau`.
fn chord_motion_with_rate(yaw0: f64, dx: f64, dy: f64, r: f64, tau: f64) -> Motion {
    let half = 0.5 * r * tau;
    let k = tau * sinc(half);
    let (s, c) = (yaw0 + half).sin_cos();
    Motion {
        u: (c * dx + s * dy) / k,
        v: (-s * dx + c * dy) / k,
        r,
    }
}

/// The window (s of data time) over which the live ship's mean motion is measured (the
/// daemon's tick, the training envelope): long enough to average several wave encounters out of
/// the surge, sway and yaw, short against a turn's build-up.
pub const LIVE_MOTION_WINDOW_S: f64 = 30.0;

/// The mean motion of a ship over a window of its poses `(t, pose)` (time ascending, at least
/// two distinct times): the yaw rate is the least-squares slope of yaw against time (the
/// wave-induced yaw oscillation averages out instead of entering through the end points), the
/// body velocities those of the constant-turn arc from the first to the last position with the
/// fitted heading. Returns the motion and the fitted heading at the last time (the ship's mean
/// heading now, free of the wave-induced oscillation). `None` for fewer than two distinct times.
pub fn mean_motion(window: &[(f64, Pose)]) -> Option<(Motion, f64)> {
    let (first, last) = (window.first()?, window.last()?);
    let span = last.0 - first.0;
    if span.is_nan() || span <= 0.0 {
        return None;
    }
    let n = window.len() as f64;
    let tm = window.iter().map(|w| w.0).sum::<f64>() / n;
    let ym = window.iter().map(|w| w.1.yaw).sum::<f64>() / n;
    let (mut sty, mut stt) = (0.0, 0.0);
    for (t, p) in window {
        sty += (t - tm) * (p.yaw - ym);
        stt += (t - tm) * (t - tm);
    }
    let r = if stt > 0.0 { sty / stt } else { 0.0 };
    let yaw_first = ym + r * (first.0 - tm);
    let m = chord_motion_with_rate(
        yaw_first,
        last.1.x - first.1.x,
        last.1.y - first.1.y,
        r,
        span,
    );
    Some((m, ym + r * (last.0 - tm)))
}

/// At each state of `states` (`(t, pose)`, time ascending) the [`mean_motion`] over the states
/// of the last `window_s` seconds up to and including it, as the daemon keeps its live track
/// ([`LIVE_MOTION_WINDOW_S`]): what training's condition inputs and the training envelope
/// measure step by step.
pub fn trailing_mean_motions(states: &[(f64, Pose)], window_s: f64) -> Vec<Option<(Motion, f64)>> {
    let mut first = 0;
    states
        .iter()
        .enumerate()
        .map(|(i, &(t, _))| {
            while states[first].0 < t - window_s - 1e-9 {
                first += 1;
            }
            mean_motion(&states[first..=i])
        })
        .collect()
}

/// A track's mean motion against time: at each pose of the track the [`mean_motion`] over the
/// window of `window_s` seconds centred on it (shortened at the ends), so that the wave-induced
/// oscillation left in a mean of few runs does not enter. Beyond the ends the end values hold: a
/// ship keeps its last speed and turn rate (a circle, not the straight line that linear
/// extrapolation of x, y and yaw would give).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct MotionProfile {
    pub dt: f64,
    pub motion: Vec<Motion>,
}

impl MotionProfile {
    /// The profile of `track` with windows of `window_s` seconds.
    pub fn of(track: &Track, window_s: f64) -> Self {
        let n = track.len();
        let half = ((0.5 * window_s / track.dt).round() as usize).max(1);
        let motion = (0..n)
            .map(|i| {
                let (a, b) = (i.saturating_sub(half), (i + half).min(n.saturating_sub(1)));
                let w: Vec<(f64, Pose)> = (a..=b)
                    .map(|j| (j as f64 * track.dt, track.poses[j]))
                    .collect();
                mean_motion(&w).map(|m| m.0).unwrap_or_default()
            })
            .collect();
        Self {
            dt: track.dt,
            motion,
        }
    }

    /// The motion at `t` (s since the track's start), linearly interpolated; the end values
    /// beyond the ends.
    pub fn at(&self, t: f64) -> Motion {
        let n = self.motion.len();
        if n == 0 {
            return Motion::default();
        }
        let s = (t / self.dt).clamp(0.0, (n - 1) as f64);
        let i = (s.floor() as usize).min(n - 1);
        let j = (i + 1).min(n - 1);
        let w = s - i as f64;
        let (a, b) = (self.motion[i], self.motion[j]);
        Motion {
            u: a.u + w * (b.u - a.u),
            v: a.v + w * (b.v - a.v),
            r: a.r + w * (b.r - a.r),
        }
    }

    /// The manoeuvre's phase that matches a live ship's mean motion `live`: the time on the
    /// profile whose speed and yaw rate are nearest, each scaled by its spread over the profile
    /// (for a turning circle, the yaw rate builds up and the speed falls: the phase says how
    /// far into the turn the ship is, whenever the daemon started). A steady profile (course
    /// keeping) has no phase to find; any time then gives the same (constant) motion. The
    /// earliest of equally near times wins.
    pub fn phase(&self, live: Motion) -> f64 {
        let n = self.motion.len();
        if n < 2 {
            return 0.0;
        }
        let spread = |f: fn(&Motion) -> f64| {
            let m = self.motion.iter().map(f).sum::<f64>() / n as f64;
            let var = self.motion.iter().map(|x| (f(x) - m).powi(2)).sum::<f64>() / n as f64;
            var.sqrt().max(1e-9)
        };
        let (su, sr) = (spread(|m| m.u), spread(|m| m.r));
        let mut best = (f64::INFINITY, 0usize);
        for (i, m) in self.motion.iter().enumerate() {
            let d = ((m.u - live.u) / su).powi(2) + ((m.r - live.r) / sr).powi(2);
            if d < best.0 {
                best = (d, i);
            }
        }
        best.1 as f64 * self.dt
    }
}

/// The mean-motion frame ahead of a live ship at `t + h dt`, `h = 0..steps`, into `out`
/// (cleared first): `h = 0` is the `live` pose itself (the nowcast's frame); ahead, the path
/// starts from the live position with the ship's mean heading `mean_yaw` and integrates, step
/// by step along arcs, the live mean motion `live_motion` changed as the manoeuvre's
/// `profile` changes from the matched `phase` on (`profile.at(phase + τ) − profile.at(phase)`;
/// nothing for a steady manoeuvre). Nothing depends on when the daemon started.
#[allow(clippy::too_many_arguments)]
pub fn mean_motion_path(
    profile: &MotionProfile,
    phase: f64,
    live: Pose,
    mean_yaw: f64,
    live_motion: Motion,
    dt: f64,
    steps: usize,
    out: &mut Vec<Pose>,
) {
    out.clear();
    if steps == 0 {
        return;
    }
    out.push(live);
    let base = profile.at(phase);
    let mut pose = Pose {
        yaw: mean_yaw,
        ..live
    };
    for h in 1..steps {
        let mid = phase + (h as f64 - 0.5) * dt;
        let m = live_motion + (profile.at(mid) - base);
        pose = advance(pose, m, dt);
        out.push(pose);
    }
}

/// The phase on the estimated frame `estimated` nearest the live position (s since its start):
/// where along the paper's mean track a ship at `(x, y)` is (projected onto the nearest
/// segment). Used for [`FrameMode::Estimated`], whose probes follow the mean track itself.
pub fn nearest_time(estimated: &Track, x: f64, y: f64) -> f64 {
    let p = &estimated.poses;
    if p.len() < 2 {
        return 0.0;
    }
    let mut best = (f64::INFINITY, 0.0);
    for (i, w) in p.windows(2).enumerate() {
        let (ax, ay, bx, by) = (w[0].x, w[0].y, w[1].x, w[1].y);
        let (ex, ey) = (bx - ax, by - ay);
        let l2 = ex * ex + ey * ey;
        let s = if l2 > 0.0 {
            (((x - ax) * ex + (y - ay) * ey) / l2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let d = (ax + s * ex - x).powi(2) + (ay + s * ey - y).powi(2);
        if d < best.0 {
            best = (d, (i as f64 + s) * estimated.dt);
        }
    }
    best.1
}

mod predicted;
pub use predicted::{PredictedTrack, YawForm};

#[cfg(test)]
mod tests;
