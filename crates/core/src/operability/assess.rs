//! From an ensemble of trajectories to the answers: per operation and lead, the probability
//! that each limit is exceeded; the probability that every limit holds over a window starting
//! at each lead; go/no-go now; the next quiescent window.
//!
//! Probabilities are shares of the members — each member's whole trajectory either holds a
//! limit over a stretch or not, so that an exceedance over a window is a property of whole
//! trajectories, not of a mean and a σ per lead. The members' spread is the calibrated one
//! ([`spread_members`]: each member's deviation from the ensemble mean scaled by the model's
//! calibration of that DoF at that lead). With N members a probability moves in steps of 1/N:
//! a required probability above (N − 1)/N needs every member.

use super::config::{Measure, OperabilityConfig, Quantity};
use super::derivative::Differentiator;
use super::kinematics::{PointMotion, Scratch, point_motion};
use crate::features::{OUTPUT_COUNT, Outputs};

/// The ensemble's trajectories in physical units: `[samples × members × 6]`, sample 0 the
/// nowcast, sample `i` at lead `i · dt`.
#[derive(Debug, Clone, Copy)]
pub struct Trajectories<'a> {
    pub members: usize,
    pub samples: usize,
    pub outputs: Outputs,
    pub y: &'a [f64],
}

/// Scales every member's deviation from the ensemble mean by `scale(dof, sample)` in place
/// (the calibration of σ by lead applied to the members, so that their spread is the published
/// one).
pub fn spread_members(
    y: &mut [f64],
    members: usize,
    samples: usize,
    scale: &dyn Fn(usize, usize) -> f64,
) {
    let o = OUTPUT_COUNT;
    for s in 0..samples {
        let block = &mut y[s * members * o..(s + 1) * members * o];
        for d in 0..o {
            let mean = (0..members).map(|m| block[m * o + d]).sum::<f64>() / members as f64;
            let k = scale(d, s);
            for m in 0..members {
                let v = &mut block[m * o + d];
                *v = mean + k * (*v - mean);
            }
        }
    }
}

/// A stretch of the horizon, in samples (inclusive), and the share of members quiet over it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Window {
    pub start: usize,
    pub end: usize,
    pub probability: f64,
}

/// One limit's exceedance probability: per sample (amplitude) or per window start (RMS).
#[derive(Debug, Clone, PartialEq)]
pub struct LimitExceedance {
    pub quantity: Quantity,
    pub measure: Measure,
    pub value: f64,
    pub exceed: Vec<f64>,
}

/// The point quantities whose members' mean and spread an answer carries (the first
/// [`shipcast_msg::POINT_QUANTITIES`] of [`Quantity::ALL`]: the point's own motion; roll, pitch
/// and inclination are the ship's and the forecast's already).
pub const POINT_QUANTITIES: [Quantity; shipcast_msg::POINT_QUANTITIES] = [
    Quantity::VerticalDisplacement,
    Quantity::VerticalVelocity,
    Quantity::VerticalAcceleration,
    Quantity::LateralAcceleration,
];

/// One operation's answer for one forecast.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct OperationAssessment {
    pub name: String,
    /// The window in samples (`window_s / dt`, rounded).
    pub window: usize,
    pub probability_required: f64,
    pub limits: Vec<LimitExceedance>,
    /// Per window start `s` (0..=samples − 1 − window): the share of members for which every
    /// limit holds over samples `s..=s + window`. Empty when the window does not fit.
    pub quiet: Vec<f64>,
    /// `quiet[0] ≥ probability_required`.
    pub go_now: bool,
    /// The first window start with `quiet ≥ required`, extended as long as the share of members
    /// quiet over the whole stretch stays at the required probability; none in the horizon if
    /// `None`.
    pub next_window: Option<Window>,
    /// Per [`POINT_QUANTITIES`] and sample: the members' mean of the point's motion.
    pub motion_mean: [Vec<f64>; shipcast_msg::POINT_QUANTITIES],
    /// The members' population standard deviation (the calibrated spread).
    pub motion_std: [Vec<f64>; shipcast_msg::POINT_QUANTITIES],
}

impl Default for LimitExceedance {
    fn default() -> Self {
        Self {
            quantity: Quantity::Roll,
            measure: Measure::Rms,
            value: 0.0,
            exceed: Vec::new(),
        }
    }
}

/// Reusable work space of [`assess`]: once warm (the first call at a configuration and
/// horizon), [`assess_into`] allocates nothing.
#[derive(Debug, Clone, Default)]
pub struct Workspace {
    rows: Vec<[f64; 6]>,
    motion: PointMotion,
    scratch: Scratch,
    /// Per member: prefix counts of samples violating an amplitude limit, and of window starts
    /// violating an RMS limit.
    bad_amp: Vec<Vec<u32>>,
    bad_rms: Vec<Vec<u32>>,
    /// One member's violations: per sample (amplitude) and per window start (RMS).
    amp_bad: Vec<bool>,
    rms_bad: Vec<bool>,
}

/// Every operation of `config` over `traj` sampled at `diff.dt()` (allocates the answers; the
/// daemon's tick uses [`assess_into`]).
pub fn assess(
    config: &OperabilityConfig,
    traj: &Trajectories<'_>,
    diff: &Differentiator,
    ws: &mut Workspace,
) -> Vec<OperationAssessment> {
    let mut out = Vec::new();
    assess_into(config, traj, diff, ws, &mut out);
    out
}

/// Clears `v` and fills it with `n` copies of `x`, in its own capacity.
fn refill<T: Clone>(v: &mut Vec<T>, n: usize, x: T) {
    v.clear();
    v.resize(n, x);
}

/// [`assess`] into `out` (one answer per operation, in the configuration's order), reusing its
/// vectors and the workspace's.
pub fn assess_into(
    config: &OperabilityConfig,
    traj: &Trajectories<'_>,
    diff: &Differentiator,
    ws: &mut Workspace,
    out: &mut Vec<OperationAssessment>,
) {
    let dt = diff.dt();
    let (n, samples) = (traj.members, traj.samples);
    out.truncate(config.operations.len());
    out.resize_with(config.operations.len(), OperationAssessment::default);
    for ((name, op), a) in config.operations.iter().zip(out.iter_mut()) {
        let r = config.points[&op.point];
        let w = ((op.window_s / dt).round() as usize).max(1);
        let fits = samples > w;
        let starts = if fits { samples - w } else { 0 };
        ws.bad_amp.resize_with(n, Vec::new);
        ws.bad_rms.resize_with(n, Vec::new);
        a.limits.truncate(op.limits.len());
        a.limits
            .resize_with(op.limits.len(), LimitExceedance::default);
        for (l, e) in op.limits.iter().zip(a.limits.iter_mut()) {
            (e.quantity, e.measure, e.value) = (l.quantity, l.measure, l.value);
            let len = match l.measure {
                Measure::Amplitude => samples,
                Measure::Rms => starts,
            };
            // Counts of members first, shares at the end.
            refill(&mut e.exceed, len, 0.0);
        }
        // Sums and sums of squares first, mean and spread at the end.
        for k in 0..POINT_QUANTITIES.len() {
            refill(&mut a.motion_mean[k], samples, 0.0);
            refill(&mut a.motion_std[k], samples, 0.0);
        }
        for m in 0..n {
            ws.rows.clear();
            ws.rows.extend((0..samples).map(|s| {
                let b = (s * n + m) * OUTPUT_COUNT;
                let mut row = [0.0; 6];
                row.copy_from_slice(&traj.y[b..b + OUTPUT_COUNT]);
                row
            }));
            point_motion(
                &ws.rows,
                traj.outputs,
                r,
                diff,
                &mut ws.scratch,
                &mut ws.motion,
            );
            for (k, q) in POINT_QUANTITIES.iter().enumerate() {
                let series = q.series(&ws.motion);
                for (s, &v) in series.iter().enumerate() {
                    a.motion_mean[k][s] += v;
                    a.motion_std[k][s] += v * v;
                }
            }
            let (amp_bad, rms_bad) = (&mut ws.amp_bad, &mut ws.rms_bad);
            refill(amp_bad, samples, false);
            refill(rms_bad, starts, false);
            for (l, e) in op.limits.iter().zip(a.limits.iter_mut()) {
                let q = l.quantity.series(&ws.motion);
                match l.measure {
                    Measure::Amplitude => {
                        for s in 0..samples {
                            if q[s].abs() > l.value {
                                amp_bad[s] = true;
                                e.exceed[s] += 1.0;
                            }
                        }
                    }
                    Measure::Rms => {
                        // Sliding sum of squares over w + 1 samples.
                        let mut sum: f64 = q[..(w + 1).min(samples)].iter().map(|v| v * v).sum();
                        for s in 0..starts {
                            if s > 0 {
                                sum += q[s + w] * q[s + w] - q[s - 1] * q[s - 1];
                            }
                            let rms = (sum.max(0.0) / (w + 1) as f64).sqrt();
                            if rms > l.value {
                                rms_bad[s] = true;
                                e.exceed[s] += 1.0;
                            }
                        }
                    }
                }
            }
            prefix(amp_bad, &mut ws.bad_amp[m]);
            prefix(rms_bad, &mut ws.bad_rms[m]);
        }
        let per = 1.0 / n.max(1) as f64;
        for e in &mut a.limits {
            for c in &mut e.exceed {
                *c *= per;
            }
        }
        for k in 0..POINT_QUANTITIES.len() {
            for (mean, sq) in a.motion_mean[k].iter_mut().zip(a.motion_std[k].iter_mut()) {
                *mean *= per;
                *sq = (*sq * per - *mean * *mean).max(0.0).sqrt();
            }
        }
        let quiet_over = |from: usize, to: usize| -> f64 {
            // Members with no amplitude violation in from..=to and no RMS window violation in
            // starts from..=to − w.
            let ok = (0..n)
                .filter(|&m| {
                    let amp = ws.bad_amp[m][to + 1] - ws.bad_amp[m][from];
                    let rms = ws.bad_rms[m][to - w + 1] - ws.bad_rms[m][from];
                    amp == 0 && rms == 0
                })
                .count();
            ok as f64 / n as f64
        };
        a.quiet.clear();
        a.quiet.extend((0..starts).map(|s| quiet_over(s, s + w)));
        let p = op.probability;
        a.next_window = a.quiet.iter().position(|&q| q >= p).map(|s| {
            let mut end = s + w;
            let mut prob = a.quiet[s];
            while end + 1 < samples {
                let q = quiet_over(s, end + 1);
                if q < p {
                    break;
                }
                end += 1;
                prob = q;
            }
            Window {
                start: s,
                end,
                probability: prob,
            }
        });
        a.name.clone_from(name);
        a.window = w;
        a.probability_required = p;
        a.go_now = a.quiet.first().is_some_and(|&q| q >= p);
    }
}

/// `out[i]` = number of `true` in `bad[..i]` (length `bad.len() + 1`).
fn prefix(bad: &[bool], out: &mut Vec<u32>) {
    out.clear();
    out.push(0);
    let mut c = 0;
    for &b in bad {
        c += b as u32;
        out.push(c);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::operability::config::{Limit, Operation};
    use std::collections::BTreeMap;

    fn one_op(limits: Vec<Limit>, window_s: f64, probability: f64) -> OperabilityConfig {
        let mut points = BTreeMap::new();
        points.insert("cg".to_string(), [0.0, 0.0, 0.0]);
        let mut operations = BTreeMap::new();
        operations.insert(
            "op".to_string(),
            Operation {
                point: "cg".into(),
                window_s,
                probability,
                limits,
            },
        );
        OperabilityConfig {
            points,
            operations,
            derivative_window_s: 4.0,
        }
    }

    /// Members whose heave is a sinusoid of amplitude `a_m` that dies out at `calm_from` s.
    fn heave_members(amps: &[f64], samples: usize, dt: f64, calm_from: f64) -> Vec<f64> {
        let n = amps.len();
        let mut y = vec![0.0; samples * n * 6];
        for s in 0..samples {
            let t = s as f64 * dt;
            for (m, &a) in amps.iter().enumerate() {
                let env = if t < calm_from { 1.0 } else { 0.0 };
                y[(s * n + m) * 6 + 2] = env * a * (0.7 * t).sin();
                y[(s * n + m) * 6] = 10.0;
            }
        }
        y
    }

    #[test]
    fn the_next_window_opens_where_enough_members_are_calm() {
        let dt = 0.5;
        let samples = 121;
        // 4 members: 3 calm from 20 s, one heaved up 1 m throughout.
        let mut y = heave_members(&[1.0, 1.0, 1.0, 1.0], samples, dt, 20.0);
        for s in 0..samples {
            y[(s * 4 + 3) * 6 + 2] = 1.0;
        }
        let limit = Limit {
            quantity: Quantity::VerticalDisplacement,
            measure: Measure::Amplitude,
            value: 0.5,
            source: String::new(),
        };
        let diff = Differentiator::for_window(4.0, dt).unwrap();
        let traj = Trajectories {
            members: 4,
            samples,
            outputs: Outputs::CourseKeeping,
            y: &y,
        };
        let mut ws = Workspace::default();
        let c = one_op(vec![limit.clone()], 10.0, 0.75);
        let a = &assess(&c, &traj, &diff, &mut ws)[0];
        assert!(!a.go_now);
        let win = a.next_window.unwrap();
        // Calm from 20 s (sample 40; |sin| > 0.5 just before).
        assert_eq!(win.start, 40, "{win:?}");
        assert_eq!(
            win.end,
            samples - 1,
            "the calm lasts to the horizon: {win:?}"
        );
        assert_eq!(win.probability, 0.75);
        // Exceedance per lead: 1.0 or 0.25 once calm.
        assert_eq!(a.limits[0].exceed[100], 0.25);
        // Asking for all four members: never.
        let c = one_op(vec![limit], 10.0, 1.0);
        assert_eq!(assess(&c, &traj, &diff, &mut ws)[0].next_window, None);
    }

    #[test]
    fn an_rms_limit_is_judged_over_the_window() {
        let dt = 0.5;
        let samples = 121;
        // A sinusoid of amplitude 1 has RMS 0.707: inside 0.8, outside 0.6.
        let y = heave_members(&[1.0, 1.0], samples, dt, 1e9);
        let traj = Trajectories {
            members: 2,
            samples,
            outputs: Outputs::CourseKeeping,
            y: &y,
        };
        let diff = Differentiator::for_window(4.0, dt).unwrap();
        let mut ws = Workspace::default();
        for (value, go) in [(0.8, true), (0.6, false)] {
            let c = one_op(
                vec![Limit {
                    quantity: Quantity::VerticalDisplacement,
                    measure: Measure::Rms,
                    value,
                    source: String::new(),
                }],
                30.0,
                0.95,
            );
            let a = &assess(&c, &traj, &diff, &mut ws)[0];
            assert_eq!(a.go_now, go, "limit {value}");
            assert_eq!(a.quiet.len(), samples - 60);
            assert_eq!(a.limits[0].exceed.len(), samples - 60);
        }
    }

    #[test]
    fn the_calibrated_spread_scales_deviations_about_the_mean() {
        let mut y = vec![1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 3.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        spread_members(&mut y, 2, 1, &|d, _| if d == 0 { 2.0 } else { 1.0 });
        assert_eq!((y[0], y[6]), (0.0, 4.0));
    }

    #[test]
    fn a_window_longer_than_the_horizon_gives_no_answer() {
        let dt = 0.5;
        let y = heave_members(&[0.0], 21, dt, 0.0);
        let traj = Trajectories {
            members: 1,
            samples: 21,
            outputs: Outputs::CourseKeeping,
            y: &y,
        };
        let c = one_op(
            vec![Limit {
                quantity: Quantity::Roll,
                measure: Measure::Amplitude,
                value: 1.0,
                source: String::new(),
            }],
            30.0,
            0.5,
        );
        let diff = Differentiator::for_window(4.0, dt).unwrap();
        let a = &assess(&c, &traj, &diff, &mut Workspace::default())[0];
        assert!(a.quiet.is_empty() && !a.go_now && a.next_window.is_none());
    }
}
