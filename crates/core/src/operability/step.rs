//! The operability step of a tick: from one forecast's member trajectories to the
//! `/operability` payload ([`shipcast_msg::Operability`]), written in place. Pure (no clock, no
//! I/O); once warm — after the first tick at a configuration and horizon — it allocates
//! nothing (the answers and every series live in [`OperabilityStep`]'s buffers and in the
//! payload).

use super::assess::{OperationAssessment, Trajectories, Workspace, assess_into};
use super::config::{ConfigError, OperabilityConfig};
use super::derivative::Differentiator;
use shipcast_msg::{Forecast, MAX_LIMITS, MAX_SAMPLES, OPERABILITY_VERSION, Operability, put_name};

/// What the answers carry of the forecast they answer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForecastHead {
    pub seq: u64,
    pub t: f64,
    pub dt: f64,
    pub quality: u32,
    pub members: u32,
    pub model_id: [u8; 16],
}

impl From<&Forecast> for ForecastHead {
    fn from(f: &Forecast) -> Self {
        Self {
            seq: f.seq,
            t: f.t,
            dt: f.dt,
            quality: f.quality,
            members: f.members,
            model_id: f.model_id,
        }
    }
}

/// The configured operations with their derivative weights and work space.
#[derive(Debug, Clone)]
pub struct OperabilityStep {
    pub config: OperabilityConfig,
    diff: Differentiator,
    ws: Workspace,
    answers: Vec<OperationAssessment>,
}

impl OperabilityStep {
    /// The step for `config` on a grid of `dt` (s). An operation whose window is longer than
    /// the forecast's horizon is answered (never go, no window): the daemon warns of it at
    /// start ([`OperabilityConfig::check`] with the horizon says which).
    pub fn new(config: OperabilityConfig, dt: f64) -> Result<Self, ConfigError> {
        config.check(f64::INFINITY)?;
        let diff =
            Differentiator::for_window(config.derivative_window_s, dt).map_err(|reason| {
                ConfigError {
                    key: "derivative_window_s".into(),
                    reason,
                }
            })?;
        Ok(Self {
            config,
            diff,
            ws: Workspace::default(),
            answers: Vec::new(),
        })
    }

    /// The answers of the latest [`OperabilityStep::run`].
    pub fn answers(&self) -> &[OperationAssessment] {
        &self.answers
    }

    /// Answers every operation over `traj` (the forecast `head`'s members, sample 0 the
    /// nowcast) into `out`, every field set (slots past the operations zeroed only where they
    /// were used).
    pub fn run(&mut self, traj: &Trajectories<'_>, head: &ForecastHead, out: &mut Operability) {
        let samples = traj.samples.min(MAX_SAMPLES);
        let traj = Trajectories { samples, ..*traj };
        assess_into(
            &self.config,
            &traj,
            &self.diff,
            &mut self.ws,
            &mut self.answers,
        );
        let used = (out.operations as usize).min(out.slots.len());
        out.version = OPERABILITY_VERSION;
        out.quality = head.quality;
        out.seq = head.seq;
        out.t = head.t;
        out.dt = head.dt;
        out.samples = samples as u32;
        out.members = traj.members as u32;
        out.operations = self.answers.len() as u32;
        out.reserved = 0;
        out.model_id = head.model_id;
        let t_of = |s: usize| head.t + s as f64 * head.dt;
        for ((a, (_, op)), slot) in self
            .answers
            .iter()
            .zip(&self.config.operations)
            .zip(out.slots.iter_mut())
        {
            put_name(&mut slot.name, &a.name);
            put_name(&mut slot.point, &op.point);
            slot.offset = self.config.points[&op.point];
            slot.window_s = op.window_s;
            slot.probability_required = a.probability_required;
            slot.window = a.window as u32;
            slot.starts = a.quiet.len() as u32;
            slot.quiet_now = a.quiet.first().copied().unwrap_or(0.0);
            slot.go_now = a.go_now as u32;
            match a.next_window {
                Some(w) => {
                    slot.has_next = 1;
                    slot.next_start = t_of(w.start);
                    slot.next_end = t_of(w.end);
                    slot.next_probability = w.probability;
                }
                None => {
                    slot.has_next = 0;
                    (slot.next_start, slot.next_end, slot.next_probability) = (0.0, 0.0, 0.0);
                }
            }
            slot.reserved = 0;
            fill(&mut slot.quiet, a.quiet.iter().copied());
            slot.limits = a.limits.len() as u32;
            for (i, l) in a.limits.iter().enumerate().take(MAX_LIMITS) {
                slot.limit_quantity[i] = l.quantity.code();
                slot.limit_measure[i] = l.measure.code();
                slot.limit_value[i] = l.value;
                fill(&mut slot.exceed[i], l.exceed.iter().map(|&v| v as f32));
            }
            for i in a.limits.len()..slot.limit_value.len() {
                slot.limit_quantity[i] = 0;
                slot.limit_measure[i] = 0;
                slot.limit_value[i] = 0.0;
                slot.exceed[i].fill(0.0);
            }
            for k in 0..a.motion_mean.len() {
                fill(
                    &mut slot.motion_mean[k],
                    a.motion_mean[k].iter().map(|&v| v as f32),
                );
                fill(
                    &mut slot.motion_std[k],
                    a.motion_std[k].iter().map(|&v| v as f32),
                );
            }
        }
        for slot in out.slots.iter_mut().take(used).skip(self.answers.len()) {
            *slot = Default::default();
        }
    }
}

/// Writes `values` at the front of `dst` and zeros after them.
fn fill<T: Copy + Default>(dst: &mut [T], values: impl Iterator<Item = T>) {
    let mut n = 0;
    for (d, v) in dst.iter_mut().zip(values) {
        *d = v;
        n += 1;
    }
    dst[n..].fill(T::default());
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::features::Outputs;
    use shipcast_msg::OperabilityJson;

    /// Members heaving 0.2 m at the CG with a small spread, course keeping: every default
    /// operation answered, the payload valid and its JSON shaped as the counts say.
    #[test]
    fn the_defaults_fill_a_valid_payload() {
        let (n, samples, dt) = (4, 121, 0.5);
        let mut y = vec![0.0; samples * n * 6];
        for s in 0..samples {
            for m in 0..n {
                let t = s as f64 * dt;
                let row = &mut y[(s * n + m) * 6..(s * n + m + 1) * 6];
                row[0] = 10.0;
                row[2] = (0.2 + 0.01 * m as f64) * (0.6 * t).sin();
                row[3] = 0.01 * (0.5 * t).cos();
            }
        }
        let traj = Trajectories {
            members: n,
            samples,
            outputs: Outputs::CourseKeeping,
            y: &y,
        };
        let mut step = OperabilityStep::new(OperabilityConfig::defaults(), dt).unwrap();
        let head = ForecastHead {
            seq: 3,
            t: 20.0,
            dt,
            quality: 0,
            members: n as u32,
            model_id: [1; 16],
        };
        let mut out = Box::<Operability>::default();
        step.run(&traj, &head, &mut out);
        assert_eq!(out.operations, 3);
        let j = OperabilityJson::from(&*out);
        j.validate().unwrap();
        let heli = j
            .operations
            .iter()
            .find(|o| o.name == "helicopter_landing")
            .unwrap();
        assert!(heli.go_now, "a calm sea: {heli:?}");
        assert_eq!(heli.quiet.len(), samples - 60);
        let w = heli.next_window.unwrap();
        assert_eq!(
            (w.start, w.end),
            (20.0, 80.0),
            "quiet over the whole horizon"
        );
        // The members' mean heave at the helideck is about the CG's (roll is small).
        let disp = &heli.motion[0];
        assert!(
            (disp.mean[10] - 0.215 * (0.6 * 5.0f64).sin()).abs() < 0.05,
            "{disp:?}"
        );
        assert!(disp.std[10] > 0.0);
        // Re-running with fewer operations clears the slots left over.
        let mut fewer = OperabilityConfig::defaults();
        fewer.operations.retain(|k, _| k == "crane_lift");
        let mut step = OperabilityStep::new(fewer, dt).unwrap();
        step.run(&traj, &head, &mut out);
        assert_eq!(out.operations, 1);
        assert_eq!(out.slots[2], Default::default());
        OperabilityJson::from(&*out).validate().unwrap();
    }

    #[test]
    fn a_window_longer_than_the_horizon_is_never_go() {
        let (n, samples, dt) = (2, 21, 0.5);
        let y = vec![0.0; samples * n * 6];
        let traj = Trajectories {
            members: n,
            samples,
            outputs: Outputs::CourseKeeping,
            y: &y,
        };
        let mut step = OperabilityStep::new(OperabilityConfig::defaults(), dt).unwrap();
        let head = ForecastHead {
            seq: 0,
            t: 0.0,
            dt,
            quality: 0,
            members: n as u32,
            model_id: [0; 16],
        };
        let mut out = Box::<Operability>::default();
        step.run(&traj, &head, &mut out);
        let j = OperabilityJson::from(&*out);
        j.validate().unwrap();
        for op in &j.operations {
            assert!(
                op.quiet.is_empty() && !op.go_now && op.next_window.is_none(),
                "{op:?}"
            );
        }
        assert!(OperabilityConfig::defaults().check(10.0).is_err());
    }
}
