//! A virtual wave sensor carried by the simulated ship: it samples the true elevation at its
//! moving earth position, with optional Gaussian noise.
//!
//! Owns the sensor's config (the scenario's `[sensor]` section) and the sampling. The ship's
//! pose between the simulator's output samples is interpolated linearly in `x`, `y` and yaw
//! (at 0.5 s and 20 kn the position error of that is under 1 cm); roll, pitch and heave do not
//! move the sensor (it reports the free surface below a mast-mounted radar or altimeter, not
//! its own height). Messages are not this module's: the CLI batches the samples into
//! `shipcast_msg::WaveRecordJson`.

use rand::SeedableRng;
use rand_chacha::ChaCha20Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

use super::sim::Sample;
use crate::waves::WaveField;

/// Largest sample rate accepted (Hz): 128 fills a 0.5 s wave-record batch.
pub const MAX_RATE_HZ: f64 = 128.0;

/// The scenario's `[sensor]` section.
///
/// ```toml
/// [sensor]
/// x = 150.0          # m forward of the CG (body x)
/// y = -60.0          # m to port (body y; negative: starboard)
/// rate_hz = 2.0      # Hz
/// noise_std = 0.0    # m
/// seed = 0
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorConfig {
    /// Position forward of the ship's CG along body x (m); required.
    pub x: f64,
    /// Position to port of the CG along body y (m); required.
    pub y: f64,
    /// Sample rate (Hz), > 0 and ≤ 128; default 2. Samples fall at whole multiples of
    /// `1 / rate_hz` from t = 0.
    #[serde(default = "default_rate")]
    pub rate_hz: f64,
    /// Standard deviation of white Gaussian noise added to every sample (m), ≥ 0; default 0.
    #[serde(default)]
    pub noise_std: f64,
    /// Seed of the noise, combined with the run's sea seed (so runs differ); default 0.
    #[serde(default)]
    pub seed: u64,
}

fn default_rate() -> f64 {
    2.0
}

impl SensorConfig {
    /// Checks every key; `Err((key, why))`.
    pub fn validate(&self) -> Result<(), (&'static str, String)> {
        for (key, v) in [("sensor.x", self.x), ("sensor.y", self.y)] {
            if !v.is_finite() {
                return Err((key, format!("must be finite, got {v}")));
            }
        }
        if !(self.rate_hz.is_finite() && self.rate_hz > 0.0 && self.rate_hz <= MAX_RATE_HZ) {
            return Err((
                "sensor.rate_hz",
                format!("must be in (0, {MAX_RATE_HZ}] Hz, got {}", self.rate_hz),
            ));
        }
        if !(self.noise_std.is_finite() && self.noise_std >= 0.0) {
            return Err((
                "sensor.noise_std",
                format!("must be finite and >= 0 m, got {}", self.noise_std),
            ));
        }
        Ok(())
    }
}

/// One sample of the sensor: data time (s), earth position (m), elevation (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorSample {
    pub t: f64,
    pub x: f64,
    pub y: f64,
    pub eta: f64,
}

impl From<&SensorSample> for shipcast_msg::WaveSampleJson {
    fn from(s: &SensorSample) -> Self {
        Self {
            t: s.t,
            x: s.x,
            y: s.y,
            eta: s.eta,
        }
    }
}

/// Samples `field` at the sensor's earth position over the time span of `samples` (the
/// simulator's output, time ascending), adding noise from a stream seeded with
/// `cfg.seed ^ sea_seed`. Empty if there are fewer than two samples or the config is invalid.
pub fn sample(
    cfg: &SensorConfig,
    field: &WaveField,
    samples: &[Sample],
    sea_seed: u64,
) -> Vec<SensorSample> {
    if cfg.validate().is_err() || samples.len() < 2 {
        return Vec::new();
    }
    let (t_first, t_last) = (samples[0].t, samples[samples.len() - 1].t);
    let period = 1.0 / cfg.rate_hz;
    let first = (t_first / period - 1e-9).ceil() as i64;
    let last = (t_last / period + 1e-9).floor() as i64;
    let mut rng = ChaCha20Rng::seed_from_u64(cfg.seed ^ sea_seed.rotate_left(17));
    let noise = Normal::new(0.0, cfg.noise_std).ok();
    let mut out = Vec::with_capacity((last - first + 1).max(0) as usize);
    let mut k = 0;
    for m in first..=last {
        let t = m as f64 * period;
        while k + 2 < samples.len() && samples[k + 1].t <= t {
            k += 1;
        }
        let (a, b) = (&samples[k], &samples[k + 1]);
        let u = if b.t > a.t {
            ((t - a.t) / (b.t - a.t)).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let lerp = |p: f64, q: f64| p + u * (q - p);
        let (x, y, yaw) = (lerp(a.x, b.x), lerp(a.y, b.y), lerp(a.yaw, b.yaw));
        let (sin, cos) = yaw.sin_cos();
        let (px, py) = (x + cos * cfg.x - sin * cfg.y, y + sin * cfg.x + cos * cfg.y);
        let mut eta = field.elevation(px, py, t);
        if cfg.noise_std > 0.0
            && let Some(n) = &noise
        {
            eta += n.sample(&mut rng);
        }
        out.push(SensorSample {
            t,
            x: px,
            y: py,
            eta,
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::waves::{Component, Depth, G};

    fn pose(t: f64, x: f64, y: f64, yaw: f64) -> Sample {
        Sample {
            t,
            x,
            y,
            z: 0.0,
            roll: 0.0,
            pitch: 0.0,
            yaw,
            u: 0.0,
            v: 0.0,
            w: 0.0,
            p: 0.0,
            q: 0.0,
            r: 0.0,
            rudder: 0.0,
        }
    }

    #[test]
    fn sensor_follows_the_ship_in_body_axes_and_samples_the_field() {
        // Ship at yaw 90° (pointing earth +y) moving along +y at 10 m/s; sensor 100 m
        // forward and 20 m to port: earth offset (−20, +100). 4 Hz over 0..1 s: 5 samples.
        let omega = 0.5;
        let field = WaveField {
            depth: Depth::Deep,
            components: vec![Component {
                amplitude: 2.0,
                omega,
                k: omega * omega / G,
                direction: 0.3,
                phase: 0.1,
            }],
        };
        let yaw = std::f64::consts::FRAC_PI_2;
        let poses = [
            pose(0.0, 5.0, 0.0, yaw),
            pose(0.5, 5.0, 5.0, yaw),
            pose(1.0, 5.0, 10.0, yaw),
        ];
        let cfg = SensorConfig {
            x: 100.0,
            y: 20.0,
            rate_hz: 4.0,
            noise_std: 0.0,
            seed: 0,
        };
        let s = sample(&cfg, &field, &poses, 9);
        assert_eq!(s.len(), 5);
        for (i, p) in s.iter().enumerate() {
            let t = 0.25 * i as f64;
            assert!((p.t - t).abs() < 1e-12);
            assert!((p.x - (5.0 - 20.0)).abs() < 1e-9, "x {}", p.x);
            assert!((p.y - (10.0 * t + 100.0)).abs() < 1e-9, "y {}", p.y);
            assert!((p.eta - field.elevation(p.x, p.y, t)).abs() < 1e-12);
        }
        // Noise: the residual's std is noise_std (2000 samples: within 5 %).
        let long: Vec<Sample> = (0..=1000)
            .map(|i| pose(f64::from(i), 0.0, 0.0, 0.0))
            .collect();
        let noisy = SensorConfig {
            noise_std: 0.3,
            rate_hz: 2.0,
            ..cfg
        };
        let s = sample(&noisy, &field, &long, 1);
        let var = s
            .iter()
            .map(|p| (p.eta - field.elevation(p.x, p.y, p.t)).powi(2))
            .sum::<f64>()
            / s.len() as f64;
        assert!((var.sqrt() - 0.3).abs() < 0.015, "noise std {}", var.sqrt());
        assert!(
            SensorConfig {
                rate_hz: 0.0,
                ..cfg
            }
            .validate()
            .is_err()
        );
        assert!(
            SensorConfig {
                noise_std: -1.0,
                ..cfg
            }
            .validate()
            .is_err()
        );
    }
}
