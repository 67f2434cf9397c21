//! Derivatives of a uniformly sampled series by local least-squares polynomials (Savitzky &
//! Golay 1964): at every sample, a polynomial of order `p` is fitted to the `2k + 1` samples
//! around it (the first or last `2k + 1` at the ends, evaluated off-centre) and its value,
//! slope and curvature there are the smoothed value and the first and second derivatives.
//!
//! Why not plain finite differences: a forecast member's trajectory carries step-to-step
//! dropout noise (new masks every step), and a second difference at 0.5 s multiplies white
//! noise by `√6 / dt² ≈ 10`; the local fit keeps the wave-frequency motion (periods of 5 s and
//! more, ten samples and more) and rejects most of that noise. The weights are computed once
//! per (window, order, dt), so a derivative is a dot product per sample.

use nalgebra::{DMatrix, DVector};

/// Weights of the local fit: for each evaluation position `c` in the window (0..2k + 1; `k`
/// is the centre, used away from the ends) the weights giving value, first and second
/// derivative.
#[derive(Debug, Clone)]
pub struct Differentiator {
    half: usize,
    order: usize,
    dt: f64,
    /// `[position][0..3]`: weights (length 2k + 1) of value, d/dt, d²/dt².
    weights: Vec<[Vec<f64>; 3]>,
}

/// Value, first and second derivative of one series.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Derivatives {
    pub value: Vec<f64>,
    pub d1: Vec<f64>,
    pub d2: Vec<f64>,
}

impl Differentiator {
    /// `half` samples each side (window `2·half + 1`), polynomial `order` (≥ 2, < window),
    /// sample interval `dt` (s, > 0).
    pub fn new(half: usize, order: usize, dt: f64) -> Result<Self, String> {
        let m = 2 * half + 1;
        if order < 2 || order >= m {
            return Err(format!(
                "derivative: polynomial order {order} needs 2 ≤ order < window {m}"
            ));
        }
        if !(dt.is_finite() && dt > 0.0) {
            return Err(format!(
                "derivative: sample interval {dt} s is not positive"
            ));
        }
        let weights = (0..m).map(|c| fit_weights(m, c, order, dt)).collect();
        Ok(Differentiator {
            half,
            order,
            dt,
            weights,
        })
    }

    /// The window that spans about `window_s` seconds at `dt` (at least 5 samples), of order 6
    /// (lower for short windows). At 0.5 s and 4 s (9 samples) the first and second
    /// derivatives of a sinusoid are within 0.4 % down to a 5 s period and 0.02 % at 8 s, and
    /// white noise in the second derivative is half a plain second difference's.
    pub fn for_window(window_s: f64, dt: f64) -> Result<Self, String> {
        if !(window_s.is_finite() && window_s > 0.0) {
            return Err(format!("derivative: window {window_s} s is not positive"));
        }
        let half = ((window_s / dt / 2.0).round() as usize).max(2);
        let order = (2 * half - 1).min(6);
        Self::new(half, order, dt)
    }

    /// The sample interval (s).
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Samples each side of the centre.
    pub fn half(&self) -> usize {
        self.half
    }

    /// Value, first and second derivative of `y` at every sample. A series shorter than the
    /// window is fitted over all its samples (order reduced to fit).
    pub fn apply(&self, y: &[f64], out: &mut Derivatives) {
        let n = y.len();
        let m = 2 * self.half + 1;
        out.value.resize(n, 0.0);
        out.d1.resize(n, 0.0);
        out.d2.resize(n, 0.0);
        if n < m {
            let order = self.order.min(n.saturating_sub(1));
            for i in 0..n {
                let w = fit_weights(n, i, order, self.dt);
                out.value[i] = dot(&w[0], y);
                out.d1[i] = dot(&w[1], y);
                out.d2[i] = dot(&w[2], y);
            }
            return;
        }
        for i in 0..n {
            let (start, c) = if i < self.half {
                (0, i)
            } else if i + self.half >= n {
                (n - m, i - (n - m))
            } else {
                (i - self.half, self.half)
            };
            let win = &y[start..start + m];
            let w = &self.weights[c];
            out.value[i] = dot(&w[0], win);
            out.d1[i] = dot(&w[1], win);
            out.d2[i] = dot(&w[2], win);
        }
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Least-squares weights of a polynomial of `order` over `m` samples evaluated at sample `c`:
/// rows of `(AᵀA)⁻¹Aᵀ` for the constant, linear and quadratic terms, scaled to value, d/dt and
/// d²/dt². Offsets are in samples (well conditioned); `order` 0 or 1 give zero curvature.
fn fit_weights(m: usize, c: usize, order: usize, dt: f64) -> [Vec<f64>; 3] {
    if m == 1 {
        return [vec![1.0], vec![0.0], vec![0.0]];
    }
    let cols = order + 1;
    let a = DMatrix::from_fn(m, cols, |j, p| (j as f64 - c as f64).powi(p as i32));
    let ata = a.transpose() * &a;
    let inv = ata
        .try_inverse()
        .expect("a polynomial basis over distinct points below their count is full rank");
    let pinv = inv * a.transpose();
    let row = |p: usize, scale: f64| -> Vec<f64> {
        if p >= cols {
            return vec![0.0; m];
        }
        let r: DVector<f64> = pinv.row(p).transpose();
        r.iter().map(|v| v * scale).collect()
    };
    [row(0, 1.0), row(1, 1.0 / dt), row(2, 2.0 / (dt * dt))]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_polynomial_of_the_fit_order_is_differentiated_exactly_everywhere() {
        let dt = 0.5;
        let d = Differentiator::new(4, 4, dt).unwrap();
        let f = |t: f64| 0.3 - 1.2 * t + 0.7 * t * t - 0.05 * t.powi(3) + 0.002 * t.powi(4);
        let f1 = |t: f64| -1.2 + 1.4 * t - 0.15 * t * t + 0.008 * t.powi(3);
        let f2 = |t: f64| 1.4 - 0.3 * t + 0.024 * t * t;
        let y: Vec<f64> = (0..40).map(|i| f(i as f64 * dt)).collect();
        let mut out = Derivatives::default();
        d.apply(&y, &mut out);
        for i in 0..40 {
            let t = i as f64 * dt;
            assert!((out.value[i] - f(t)).abs() < 1e-9, "value at {i}");
            assert!(
                (out.d1[i] - f1(t)).abs() < 1e-8,
                "d1 at {i}: {} vs {}",
                out.d1[i],
                f1(t)
            );
            assert!(
                (out.d2[i] - f2(t)).abs() < 1e-7,
                "d2 at {i}: {} vs {}",
                out.d2[i],
                f2(t)
            );
        }
    }

    #[test]
    fn a_wave_period_sinusoid_is_differentiated_within_half_a_percent_inside_the_series() {
        // 8 s period at 0.5 s: 16 samples a period, the short end of a ship's response.
        let dt = 0.5;
        let w = 2.0 * std::f64::consts::PI / 8.0;
        let d = Differentiator::for_window(4.0, dt).unwrap();
        let y: Vec<f64> = (0..100).map(|i| (w * i as f64 * dt).sin()).collect();
        let mut out = Derivatives::default();
        d.apply(&y, &mut out);
        for i in d.half()..100 - d.half() {
            let t = i as f64 * dt;
            assert!((out.d1[i] - w * (w * t).cos()).abs() < 0.005 * w);
            assert!((out.d2[i] + w * w * (w * t).sin()).abs() < 0.005 * w * w);
        }
    }

    #[test]
    fn white_noise_is_damped_in_the_second_derivative_against_a_plain_difference_by_half() {
        use rand::{Rng, SeedableRng};
        let dt = 0.5;
        let mut r = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let y: Vec<f64> = (0..400).map(|_| r.random_range(-1.0..1.0)).collect();
        let d = Differentiator::for_window(4.0, dt).unwrap();
        let mut out = Derivatives::default();
        d.apply(&y, &mut out);
        let rms = |v: &[f64]| (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt();
        let plain: Vec<f64> = (1..399)
            .map(|i| (y[i + 1] - 2.0 * y[i] + y[i - 1]) / (dt * dt))
            .collect();
        let fit = &out.d2[d.half()..400 - d.half()];
        assert!(
            rms(fit) < 0.6 * rms(&plain),
            "{} vs {}",
            rms(fit),
            rms(&plain)
        );
    }

    #[test]
    fn short_series_and_bad_settings() {
        let d = Differentiator::new(4, 4, 0.5).unwrap();
        let mut out = Derivatives::default();
        d.apply(&[1.0, 2.0, 3.0], &mut out);
        assert!((out.d1[1] - 2.0).abs() < 1e-9);
        d.apply(&[5.0], &mut out);
        assert_eq!((out.value[0], out.d1[0]), (5.0, 0.0));
        assert!(Differentiator::new(2, 5, 0.5).is_err());
        assert!(Differentiator::new(4, 1, 0.5).is_err());
        assert!(Differentiator::new(4, 4, 0.0).is_err());
        assert!(Differentiator::for_window(f64::NAN, 0.5).is_err());
    }
}
