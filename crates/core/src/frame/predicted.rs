//! A ship's own predicted track over the forecast horizon: the closed-loop frame. From the live
//! pose, each step integrates the motion the model predicted for the step before (surge and
//! sway velocity, and the heading or the yaw rate), so that the next step's probes sit where
//! the model says the ship will be.

use super::{Motion, Pose, advance};

/// How a model gives the heading: as yaw itself (course keeping) or as yaw rate (turning).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum YawForm {
    Heading,
    Rate,
}

/// One ship's predicted track, stepped by [`PredictedTrack::step`].
///
/// Over `[h, h + 1]` the body velocities are extrapolated to the step's middle from the
/// predictions at `h` and `h − 1` (`1.5 q_h − 0.5 q_{h−1}`; `q_0` alone at the first step), and
/// the heading at `h + 1` is
/// - [`YawForm::Heading`]: the predicted heading extrapolated one step, `2 ψ̂_h − ψ̂_{h−1}`
///   (tied to the prediction, so it does not drift by integration); at the first step the
///   live heading moved on with the live yaw rate;
/// - [`YawForm::Rate`]: integrated from the predicted rate, `ψ_h + dt (1.5 r_h − 0.5 r_{h−1})`.
///
/// The position follows the exact arc of those velocities and that heading change
/// ([`advance`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PredictedTrack {
    /// The pose at the current step.
    pub pose: Pose,
    form: YawForm,
    /// The live yaw rate (rad/s), for the first step of a [`YawForm::Heading`] track.
    live_rate: f64,
    /// The prediction `[u, v, yaw or r]` of the previous step (None before the first).
    prev: Option<[f64; 3]>,
    /// The predicted heading of the current step (`Heading`: the live heading at step 0).
    heading: f64,
}

impl PredictedTrack {
    /// A track at the live `pose` (its step 0) with the live yaw rate `live_rate` (rad/s).
    pub fn start(pose: Pose, form: YawForm, live_rate: f64) -> Self {
        Self {
            pose,
            form,
            live_rate,
            prev: None,
            heading: pose.yaw,
        }
    }

    /// Moves one step of `dt` on from the prediction `q = [u, v, yaw or r]` (m/s, m/s, rad or
    /// rad/s) for the current step; returns the new pose.
    pub fn step(&mut self, q: [f64; 3], dt: f64) -> Pose {
        let mid = |i: usize| match self.prev {
            Some(p) => 1.5 * q[i] - 0.5 * p[i],
            None => q[i],
        };
        let (u, v) = (mid(0), mid(1));
        let yaw_next = match self.form {
            YawForm::Heading => {
                let next = match self.prev {
                    // The first step: the live heading on with the live rate (q's yaw is
                    // the nowcast's, the live pose's is measured).
                    None => self.heading + self.live_rate * dt,
                    Some(p) => 2.0 * q[2] - p[2],
                };
                self.heading = q[2];
                next
            }
            YawForm::Rate => self.pose.yaw + dt * mid(2),
        };
        let r = (yaw_next - self.pose.yaw) / dt;
        let mut prev = q;
        if self.form == YawForm::Heading && self.prev.is_none() {
            // ψ̂_0 is the live heading, not the nowcast's.
            prev[2] = self.pose.yaw;
        }
        self.prev = Some(prev);
        self.pose = advance(self.pose, Motion { u, v, r }, dt);
        self.pose
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A ship predicted to hold 10 m/s, 1 m/s of sway and 0.02 rad/s of turn, in either yaw
    /// form, follows the exact circle of that motion.
    #[test]
    fn a_steady_prediction_gives_the_circle_of_its_motion() {
        let (dt, r) = (0.5, 0.02);
        let m = Motion { u: 10.0, v: 1.0, r };
        let start = Pose {
            x: 100.0,
            y: -50.0,
            yaw: 0.3,
        };
        let mut rate = PredictedTrack::start(start, YawForm::Rate, r);
        let mut heading = PredictedTrack::start(start, YawForm::Heading, r);
        for h in 0..120 {
            let want = advance(start, m, (h + 1) as f64 * dt);
            let a = rate.step([m.u, m.v, r], dt);
            // The heading form is given the predicted heading at step h.
            let b = heading.step([m.u, m.v, start.yaw + r * h as f64 * dt], dt);
            for p in [a, b] {
                assert!((p.x - want.x).abs() < 1e-9, "{h}: {p:?} {want:?}");
                assert!((p.y - want.y).abs() < 1e-9, "{h}: {p:?} {want:?}");
                assert!((p.yaw - want.yaw).abs() < 1e-12, "{h}: {p:?} {want:?}");
            }
        }
    }

    /// A heading that oscillates is followed (extrapolated one step), not integrated away;
    /// a changing speed enters at the step's middle.
    #[test]
    fn the_track_follows_the_predicted_heading_and_speed() {
        let dt = 0.5;
        let start = Pose::default();
        let psi = |h: usize| 0.05 * (0.6 * h as f64 * dt).sin();
        let u = |h: usize| 8.0 + 0.5 * h as f64 * dt;
        let mut turning = PredictedTrack::start(start, YawForm::Heading, 0.05 * 0.6);
        let mut straight = PredictedTrack::start(start, YawForm::Heading, 0.0);
        let mut x = 0.0;
        for h in 0..60 {
            let p = turning.step([8.0, 0.0, psi(h)], dt);
            // The exact 2ψ(h) − ψ(h − 1) from the second step on.
            if h > 0 {
                assert!((p.yaw - (2.0 * psi(h) - psi(h - 1))).abs() < 1e-12, "{h}");
            }
            // Linear speed: the midpoint rule is exact, ∫ u = dt (u(h) + u(h + 1)) / 2.
            let p = straight.step([u(h), 0.0, 0.0], dt);
            x += if h == 0 {
                u(0) * dt
            } else {
                dt * 0.5 * (u(h) + u(h + 1))
            };
            assert!((p.x - x).abs() < 1e-9, "{h}: {} vs {x}", p.x);
        }
    }
}
