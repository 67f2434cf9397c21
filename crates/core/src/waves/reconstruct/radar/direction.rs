//! The waves' mean direction estimated from the sweeps themselves: a fan search over reduced,
//! long-crested inversions.

use std::borrow::Borrow;

use super::{RadarInversionConfig, RadarInversionError, invert};
use crate::waves::heading;
use crate::waves::radar::Sweep;

/// The direction estimate's reduced problem: the last this many seconds of sweeps, …
const ESTIMATE_WINDOW_S: f64 = 10.0;
/// … cells out to this range (m), …
const ESTIMATE_RANGE_M: f64 = 700.0;
/// … this many wavenumbers (the `2π / L` resolution of the 1.4 km disc over 0.3–1.2 rad/s), …
const ESTIMATE_OMEGAS: usize = 32;
/// … over the fit's band up to at most this frequency (rad/s), each cell its own observation
/// (no `ray_average_m`): the reduced fit as it was measured before the defaults widened to
/// 1.6 rad/s with the average. With those in it too, on the turning circles the estimate went
/// astray (45° ± 0° before, 29° ± 51° over 600 updates), …
const ESTIMATE_OMEGA_MAX: f64 = 1.2;
/// … and at most this many observations.
const ESTIMATE_SAMPLES: usize = 1000;

/// Estimates the waves' mean direction of travel (rad, as [`crate::waves::Component::direction`]) from the
/// sweeps in `[t_now − window_s, t_now]`: a fan search minimising the least-squares residual of
/// a reduced, long-crested [`invert`] (one direction, [`ESTIMATE_OMEGAS`] wavenumbers over the
/// band of `cfg` up to [`ESTIMATE_OMEGA_MAX`], cells one by one out to 700 m of the last 10 s,
/// 1000 observations: the same
/// observations for every candidate) over the full circle every `step_deg` (degrees, in (0, 30]),
/// then refined by halving the step three times around the best (to `step_deg / 8`). A wave
/// going the other way fits neither the time evolution nor (with tilt) the slope's sign, so the
/// whole circle is searched. Costs about `(360 / step_deg + 6)` small fits (about 0.1–0.2 s at
/// 10°, docs/radar.md).
pub fn estimate_direction<S: Borrow<Sweep>>(
    sweeps: &[S],
    t_now: f64,
    cfg: &RadarInversionConfig,
    step_deg: f64,
) -> Result<f64, RadarInversionError> {
    if !(step_deg > 0.0 && step_deg <= 30.0) {
        return Err(RadarInversionError::Config {
            key: "step_deg",
            reason: format!("must be in (0, 30] degrees, got {step_deg}"),
        });
    }
    let probe = RadarInversionConfig {
        window_s: cfg.window_s.min(ESTIMATE_WINDOW_S),
        range_max_m: cfg.range_max_m.min(ESTIMATE_RANGE_M),
        omega_count: ESTIMATE_OMEGAS,
        omega_max: if cfg.omega_min < ESTIMATE_OMEGA_MAX {
            cfg.omega_max.min(ESTIMATE_OMEGA_MAX)
        } else {
            cfg.omega_max
        },
        ray_average_m: 0.0,
        direction_count: 1,
        direction_half_width_deg: 0.0,
        max_samples: cfg.max_samples.min(ESTIMATE_SAMPLES),
        ..*cfg
    };
    let residual = |d: f64| invert(sweeps, d, t_now, &probe).map(|r| r.residual_rms);
    let step = step_deg.to_radians();
    let n = (std::f64::consts::TAU / step).round().max(1.0) as usize;
    let (mut best, mut best_r) = (0.0, f64::INFINITY);
    for i in 0..n {
        let d = i as f64 * std::f64::consts::TAU / n as f64;
        let r = residual(d)?;
        if r < best_r {
            (best, best_r) = (d, r);
        }
    }
    let mut h = 0.5 * std::f64::consts::TAU / n as f64;
    for _ in 0..3 {
        let centre = best;
        for d in [centre - h, centre + h] {
            let r = residual(d)?;
            if r < best_r {
                (best, best_r) = (d, r);
            }
        }
        h *= 0.5;
    }
    Ok(heading::wrap_pi(best))
}

/// `[centre, half-width]` (rad) of the smallest arc holding every azimuth; half-width π when
/// the largest gap between neighbours is under 10° (the whole circle).
pub(super) fn azimuth_span(azimuths: &[f64]) -> [f64; 2] {
    let mut a: Vec<f64> = azimuths.iter().map(|&z| heading::wrap_pi(z)).collect();
    a.sort_by(f64::total_cmp);
    a.dedup();
    if a.len() < 2 {
        return [a.first().copied().unwrap_or(0.0), 0.0];
    }
    let tau = std::f64::consts::TAU;
    let (mut gap, mut after) = (a[0] + tau - a[a.len() - 1], 0);
    for i in 1..a.len() {
        if a[i] - a[i - 1] > gap {
            gap = a[i] - a[i - 1];
            after = i;
        }
    }
    if gap < 10f64.to_radians() {
        return [0.0, std::f64::consts::PI];
    }
    let start = a[after];
    let span = tau - gap;
    [heading::wrap_pi(start + 0.5 * span), 0.5 * span]
}
