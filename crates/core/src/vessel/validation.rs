//! Validation of the simulator against physics and published figures: calm-water speed,
//! natural periods from decays, the calm turning circle, and a batch of SS7 seeds. The tests,
//! the `shipcast validate` report and docs/simulator.md all use these functions, so the numbers
//! on the page are the numbers the tests check.

use super::scenario::{KNOT, Scenario, ScenarioError};
use super::sim::{Offsets, Sample, SimError};

/// Turning-circle figures from a run with the rudder put over at t = 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TurningCircle {
    /// Advance (m): distance along the approach course at 90° change of heading.
    pub advance: f64,
    /// Transfer (m) at 90°.
    pub transfer: f64,
    /// Tactical diameter (m): lateral distance at 180° change of heading.
    pub tactical_diameter: f64,
    /// Speed at 180° (m/s).
    pub speed_at_180: f64,
}

impl TurningCircle {
    /// Measures the figures; `None` if the heading never changes by 180°.
    pub fn measure(samples: &[Sample]) -> Option<Self> {
        let first = samples.first()?;
        let psi0 = first.yaw;
        let (c, s) = (psi0.cos(), psi0.sin());
        let along = |p: &Sample| (p.x - first.x) * c + (p.y - first.y) * s;
        let across = |p: &Sample| -(p.x - first.x) * s + (p.y - first.y) * c;
        let at = |angle: f64| -> Option<(f64, f64, f64)> {
            for w in samples.windows(2) {
                let (a, b) = ((w[0].yaw - psi0).abs(), (w[1].yaw - psi0).abs());
                if a < angle && b >= angle {
                    let f = (angle - a) / (b - a);
                    let lerp = |x0: f64, x1: f64| x0 + f * (x1 - x0);
                    let sp0 = w[0].u.hypot(w[0].v);
                    let sp1 = w[1].u.hypot(w[1].v);
                    return Some((
                        lerp(along(&w[0]), along(&w[1])),
                        lerp(across(&w[0]), across(&w[1])),
                        lerp(sp0, sp1),
                    ));
                }
            }
            None
        };
        let (adv, tr, _) = at(std::f64::consts::FRAC_PI_2)?;
        let (_, td, sp) = at(std::f64::consts::PI)?;
        Some(Self {
            advance: adv,
            transfer: tr.abs(),
            tactical_diameter: td.abs(),
            speed_at_180: sp,
        })
    }
}

/// Mean interval between zero up-crossings of `x − mean(x)` over the record (s); `None` with
/// fewer than two crossings.
pub fn crossing_period(t: &[f64], x: &[f64]) -> Option<f64> {
    if t.len() != x.len() || x.len() < 3 {
        return None;
    }
    let tail = &x[x.len() / 2..];
    let mean = tail.iter().sum::<f64>() / tail.len() as f64;
    let mut ups = Vec::new();
    for i in 1..x.len() {
        let (a, b) = (x[i - 1] - mean, x[i] - mean);
        if a < 0.0 && b >= 0.0 {
            let f = a / (a - b);
            ups.push(t[i - 1] + f * (t[i] - t[i - 1]));
        }
    }
    if ups.len() < 2 {
        return None;
    }
    Some((ups[ups.len() - 1] - ups[0]) / (ups.len() - 1) as f64)
}

/// Equivalent damping ratio of a decay from the logarithmic decrement of its first
/// `cycles` successive positive peaks (`ζ = δ / √(4π² + δ²)`); `None` with fewer peaks.
pub fn decay_damping_ratio(x: &[f64], cycles: usize) -> Option<f64> {
    let peaks: Vec<f64> = (1..x.len().saturating_sub(1))
        .filter(|&i| x[i] > 0.0 && x[i] >= x[i - 1] && x[i] > x[i + 1])
        .map(|i| x[i])
        .take(cycles + 1)
        .collect();
    if peaks.len() < 2 {
        return None;
    }
    let n = peaks.len() - 1;
    let delta = (peaks[0] / peaks[n]).ln() / n as f64;
    Some(delta / (4.0 * std::f64::consts::PI.powi(2) + delta * delta).sqrt())
}

/// Which degree of freedom a decay releases.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Decay {
    Heave,
    Roll,
    Pitch,
}

/// A decay run of the roll-decay scenario with the offset moved to `dof`.
pub fn decay(scenario: &Scenario, dof: Decay) -> Result<(Vec<Sample>, Option<f64>), ScenarioError> {
    let mut spec = scenario.spec(scenario.field(0, 0)?);
    spec.offsets = match dof {
        Decay::Heave => Offsets {
            heave: 0.5,
            ..Default::default()
        },
        Decay::Roll => Offsets {
            roll: 10f64.to_radians(),
            ..Default::default()
        },
        Decay::Pitch => Offsets {
            pitch: 1f64.to_radians(),
            ..Default::default()
        },
    };
    let run = scenario
        .simulator
        .run(&spec)
        .map_err(|source| ScenarioError::Sim {
            path: scenario.origin.clone(),
            source,
        })?;
    let t: Vec<f64> = run.samples.iter().map(|s| s.t).collect();
    let x: Vec<f64> = run
        .samples
        .iter()
        .map(|s| match dof {
            Decay::Heave => s.z,
            Decay::Roll => s.roll,
            Decay::Pitch => s.pitch,
        })
        .collect();
    // Only while the motion is above 2 % of the offset: a heavily damped heave is gone
    // within two periods, and the crossings of what is left would measure nothing.
    let x0 = x.first().map_or(0.0, |v| v.abs());
    let end = x
        .iter()
        .rposition(|v| v.abs() > 0.02 * x0)
        .map_or(x.len(), |i| i + 2);
    let end = end.min(x.len());
    let period = crossing_period(&t[..end], &x[..end]);
    Ok((run.samples, period))
}

/// The validation figures of one ship.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Report {
    /// Steady calm-water speed (kn) at the tuned RPM, and the target.
    pub calm_speed_kn: f64,
    pub target_speed_kn: f64,
    pub rps: f64,
    /// Equilibrium: draft at the CG (m), trim (deg, bow down +), volume (m³), VCG and KM (m).
    pub draft: f64,
    pub trim_deg: f64,
    pub volume: f64,
    pub vcg: f64,
    pub km: f64,
    /// Natural periods from decays (s).
    pub roll_period: Option<f64>,
    /// Equivalent damping ratio of the roll decay from 10° over its first four cycles.
    pub roll_damping_ratio: Option<f64>,
    pub heave_period: Option<f64>,
    pub pitch_period: Option<f64>,
    /// Calm turning circle (in ship lengths).
    pub advance_l: Option<f64>,
    pub tactical_diameter_l: Option<f64>,
    pub turning_speed_loss: Option<f64>,
    /// Calm-water resistance at the target speed (kN).
    pub resistance_kn: f64,
    /// The MMG linear hull derivatives in use: Y'v, Y'r, N'v, N'r.
    pub linear_derivatives: [f64; 4],
}

/// Runs the calm-water validation of the built-in ship, with its hydrodynamics model or
/// `hydrodynamics`.
pub fn report(
    hydrodynamics: Option<super::ship::HydroModel>,
) -> Result<(Report, ReportRuns), ScenarioError> {
    let builtin = |name: &str| -> Result<Scenario, ScenarioError> {
        let s = Scenario::builtin(name)?;
        match hydrodynamics {
            Some(h) => s.with_hydrodynamics(h),
            None => Ok(s),
        }
    };
    let decay_sc = builtin("roll-decay")?;
    let turn_sc = builtin("calm-turning-circle")?;
    let (roll, roll_period) = decay(&decay_sc, Decay::Roll)?;
    let (heave, heave_period) = decay(&decay_sc, Decay::Heave)?;
    let (pitch, pitch_period) = decay(&decay_sc, Decay::Pitch)?;
    let turn = turn_sc.run(0, 0)?;
    let lpp = turn_sc.simulator.model().lpp;
    let tc = TurningCircle::measure(&turn.samples);
    // Calm speed: the last 20 s of the straight decay run after the roll has died out.
    let tail = &roll[roll.len().saturating_sub(40)..];
    let calm_speed = tail.iter().map(|s| s.u.hypot(s.v)).sum::<f64>() / tail.len() as f64;
    let eq = decay_sc.simulator.equilibrium();
    let approach = turn_sc.config.speed_kn * KNOT;
    Ok((
        Report {
            calm_speed_kn: calm_speed / KNOT,
            target_speed_kn: decay_sc.config.speed_kn,
            rps: decay_sc.simulator.model().rps,
            draft: eq.draft,
            trim_deg: eq.pitch.to_degrees(),
            volume: eq.volume,
            vcg: eq.vcg,
            km: eq.km,
            roll_period,
            roll_damping_ratio: decay_damping_ratio(
                &roll.iter().map(|s| s.roll).collect::<Vec<_>>(),
                4,
            ),
            heave_period,
            pitch_period,
            advance_l: tc.map(|c| c.advance / lpp),
            tactical_diameter_l: tc.map(|c| c.tactical_diameter / lpp),
            turning_speed_loss: tc.map(|c| 1.0 - c.speed_at_180 / approach),
            resistance_kn: decay_sc.simulator.model().resistance(approach) / 1e3,
            linear_derivatives: {
                let d = &decay_sc.simulator.model().derivatives;
                [d.y_v, d.y_r, d.n_v, d.n_r]
            },
        },
        ReportRuns {
            roll,
            heave,
            pitch,
            turn: turn.samples,
        },
    ))
}

/// The time histories behind a [`Report`], for plots.
#[derive(Debug, Clone)]
pub struct ReportRuns {
    pub roll: Vec<Sample>,
    pub heave: Vec<Sample>,
    pub pitch: Vec<Sample>,
    pub turn: Vec<Sample>,
}

/// Outcome of a batch of seeds in waves.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct BatchStats {
    pub runs: usize,
    pub diverged: usize,
    /// Largest |yaw − initial| over all runs (deg) and largest |roll| (deg).
    pub max_heading_error_deg: f64,
    pub max_roll_deg: f64,
    /// Mean over runs of the standard deviation of roll (deg).
    pub mean_roll_std_deg: f64,
    /// Messages of the first few failures.
    pub failures: Vec<String>,
}

/// Runs seeds `0..runs` of `scenario` (in parallel) and summarises them; `done` is called after
/// each run (progress display).
pub fn batch(scenario: &Scenario, seed: u64, runs: u64, done: &(dyn Fn() + Sync)) -> BatchStats {
    use rayon::prelude::*;
    let results: Vec<Result<Vec<Sample>, ScenarioError>> = (0..runs)
        .into_par_iter()
        .map(|r| {
            let out = scenario.run(seed, r).map(|run| run.samples);
            done();
            out
        })
        .collect();
    let mut st = BatchStats {
        runs: runs as usize,
        ..Default::default()
    };
    let mut roll_std_sum = 0.0;
    for r in results {
        match r {
            Ok(s) => {
                let yaw0 = s.first().map(|x| x.yaw).unwrap_or(0.0);
                for x in &s {
                    st.max_heading_error_deg = st
                        .max_heading_error_deg
                        .max((x.yaw - yaw0).abs().to_degrees());
                    st.max_roll_deg = st.max_roll_deg.max(x.roll.abs().to_degrees());
                }
                let n = s.len() as f64;
                let m = s.iter().map(|x| x.roll).sum::<f64>() / n;
                let v = s.iter().map(|x| (x.roll - m).powi(2)).sum::<f64>() / n;
                roll_std_sum += v.sqrt().to_degrees();
            }
            Err(e) => {
                st.diverged += 1;
                if st.failures.len() < 5 {
                    st.failures.push(e.to_string());
                }
            }
        }
    }
    let ok = st.runs - st.diverged;
    if ok > 0 {
        st.mean_roll_std_deg = roll_std_sum / ok as f64;
    }
    st
}

/// Whether a scenario error is a divergence (capsize) rather than a setup or I/O failure.
pub fn is_divergence(e: &ScenarioError) -> bool {
    matches!(
        e,
        ScenarioError::Sim {
            source: SimError::Diverged { .. },
            ..
        }
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_damped_sine_gives_back_its_damping_ratio() {
        let (zeta, wn) = (0.05f64, 0.55f64);
        let wd = wn * (1.0 - zeta * zeta).sqrt();
        let x: Vec<f64> = (0..4000)
            .map(|i| {
                let t = i as f64 * 0.05;
                (-zeta * wn * t).exp() * (wd * t).cos()
            })
            .collect();
        let z = decay_damping_ratio(&x, 4).unwrap();
        assert!((z - zeta).abs() < 1e-3, "{z}");
    }

    #[test]
    fn crossing_period_of_a_sine_is_its_period() {
        let t: Vec<f64> = (0..2000).map(|i| i as f64 * 0.05).collect();
        let x: Vec<f64> = t
            .iter()
            .map(|t| (std::f64::consts::TAU * t / 7.3).sin())
            .collect();
        let p = crossing_period(&t, &x).unwrap();
        assert!((p - 7.3).abs() < 1e-3, "{p}");
    }
}
