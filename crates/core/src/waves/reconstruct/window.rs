//! The two stages of [`super::reconstruct`] on the checked window of every record: gaps filled
//! or refused, the FFT stage (bins ranked by power, the mean direction estimated from the beam
//! power when asked) and the weighted least-squares fit of the retained components.

use std::f64::consts::TAU;

use nalgebra::{DMatrix, DVector};
use rustfft::FftPlanner;
use rustfft::num_complex::Complex64;

use super::*;

/// The checked window of every record.
pub(super) struct Window<'a> {
    records: &'a ElevationRecords,
    /// First sample index of the window.
    first: usize,
    /// Samples in the window.
    pub(super) n: usize,
    /// Data time of the window's first sample (s).
    pub(super) t_start: f64,
    /// Per point: the window's elevations with short gaps interpolated (for the FFT).
    filled: Vec<Vec<f64>>,
}

impl<'a> Window<'a> {
    pub(super) fn new(
        records: &'a ElevationRecords,
        cfg: &ReconstructConfig,
    ) -> Result<Self, ReconstructError> {
        let (t0, dt) = (records.t0, records.dt);
        if !t0.is_finite() {
            return Err(ReconstructError::TimeGrid(format!(
                "t0 = {t0} s is not finite"
            )));
        }
        if !(dt.is_finite() && dt > 0.0) {
            return Err(ReconstructError::TimeGrid(format!(
                "dt = {dt} s must be finite and > 0"
            )));
        }
        let points = &records.points;
        if points.is_empty() || points.len() > MAX_POINTS {
            return Err(ReconstructError::PointCount(points.len()));
        }
        let len = points[0].eta.len();
        for (p, r) in points.iter().enumerate() {
            if r.eta.len() != len {
                return Err(ReconstructError::UnequalLengths {
                    point: p,
                    len: r.eta.len(),
                    expected: len,
                });
            }
            if r.positions.len() != 1 && r.positions.len() != len {
                return Err(ReconstructError::PositionCount {
                    point: p,
                    positions: r.positions.len(),
                    samples: len,
                });
            }
        }
        let need_f = (cfg.window_s / dt).round();
        let need = if need_f.is_finite() && need_f <= MAX_SAMPLES as f64 {
            (need_f as usize).max(8)
        } else {
            usize::MAX
        };
        if len < need || len > MAX_SAMPLES {
            return Err(ReconstructError::TooFewSamples {
                got: len,
                need,
                window_s: cfg.window_s,
                dt,
            });
        }
        let first = len - need;
        let n = need;
        let t_start = t0 + first as f64 * dt;
        let max_gap = (cfg.max_gap_s / dt + 1e-9).floor() as usize;
        let mut filled = Vec::with_capacity(points.len());
        for (p, r) in points.iter().enumerate() {
            for i in first..len {
                let [x, y] = r.position(i);
                if !(x.is_finite() && y.is_finite()) {
                    return Err(ReconstructError::NonFinitePosition {
                        point: p,
                        index: i,
                        x,
                        y,
                    });
                }
                let e = r.eta[i];
                if e.is_infinite() {
                    return Err(ReconstructError::InfiniteSample {
                        point: p,
                        index: i,
                        t: t0 + i as f64 * dt,
                        value: e,
                    });
                }
            }
            let eta = &r.eta[first..];
            filled.push(fill_gaps(eta, max_gap).map_err(|(start, samples)| {
                ReconstructError::Gap {
                    point: p,
                    t: t_start + start as f64 * dt,
                    samples,
                    duration: samples as f64 * dt,
                    max_gap_s: cfg.max_gap_s,
                }
            })?);
        }
        Ok(Self {
            records,
            first,
            n,
            t_start,
            filled,
        })
    }

    /// Complex amplitudes `C_pj` (m) of each point at bins `j_lo..=j_hi` of the tapered,
    /// demeaned, gap-filled record: `η ≈ Re[C e^{iω_j τ}]` for a component on bin `j`.
    pub(super) fn spectra(&self, weights: &[f64], j_lo: usize, j_hi: usize) -> Vec<Vec<Complex64>> {
        let n = self.n;
        let fft = FftPlanner::<f64>::new().plan_fft_forward(n);
        let wsum: f64 = weights.iter().sum();
        self.filled
            .iter()
            .map(|eta| {
                let mean = eta.iter().sum::<f64>() / n as f64;
                let mut buf: Vec<Complex64> = eta
                    .iter()
                    .zip(weights)
                    .map(|(e, w)| Complex64::new((e - mean) * w, 0.0))
                    .collect();
                fft.process(&mut buf);
                buf[j_lo..=j_hi].iter().map(|c| c * (2.0 / wsum)).collect()
            })
            .collect()
    }

    /// Each point's mean position over the window (m).
    pub(super) fn mean_positions(&self) -> Vec<[f64; 2]> {
        self.records
            .points
            .iter()
            .map(|r| {
                if r.positions.len() == 1 {
                    return r.positions[0];
                }
                let s = r.positions[self.first..]
                    .iter()
                    .fold([0.0, 0.0], |a, p| [a[0] + p[0], a[1] + p[1]]);
                [s[0] / self.n as f64, s[1] / self.n as f64]
            })
            .collect()
    }

    pub(super) fn tracks(&self) -> Vec<SensorTrack> {
        let last = self.first + self.n - 1;
        self.records
            .points
            .iter()
            .map(|r| SensorTrack {
                start: r.position(self.first),
                end: r.position(last),
            })
            .collect()
    }

    /// The weighted least-squares fit of the module doc, step 3.
    pub(super) fn fit(
        &self,
        weights: &[f64],
        omegas: &[f64],
        ks: &[f64],
        direction: f64,
        regularisation: f64,
    ) -> Result<Fit, ReconstructError> {
        let nb = omegas.len();
        let m = 2 * nb + 1; // [cos_j, sin_j]..., constant
        let mut normal = DMatrix::<f64>::zeros(m, m);
        let mut rhs = DVector::<f64>::zeros(m);
        let (sin_d, cos_d) = direction.sin_cos();
        let dt = self.records.dt;
        let mut phi = vec![0.0; m];
        for r in &self.records.points {
            for (i, &w) in weights.iter().enumerate() {
                let e = r.eta[self.first + i];
                if e.is_nan() || w <= 0.0 {
                    continue;
                }
                let [x, y] = r.position(self.first + i);
                let (tau, s) = (i as f64 * dt, x * cos_d + y * sin_d);
                basis(&mut phi, omegas, ks, tau, s);
                // Upper triangle of the rank-1 update.
                for a in 0..m {
                    let wa = w * phi[a];
                    rhs[a] += wa * e;
                    for b in a..m {
                        normal[(a, b)] += wa * phi[b];
                    }
                }
            }
        }
        for a in 0..m {
            for b in 0..a {
                normal[(a, b)] = normal[(b, a)];
            }
        }
        let mean_diag = normal.diagonal().sum() / m as f64;
        if !(mean_diag.is_finite() && mean_diag > 0.0) {
            return Err(ReconstructError::Singular(format!(
                "no usable sample (mean diagonal {mean_diag})"
            )));
        }
        let ridge = (regularisation + 1e-14) * mean_diag;
        for a in 0..m - 1 {
            normal[(a, a)] += ridge;
        }
        let chol = normal
            .cholesky()
            .ok_or_else(|| ReconstructError::Singular(format!("{m} unknowns")))?;
        let coef = chol.solve(&rhs);
        // Residual over the valid samples (unweighted).
        let (mut ss, mut count) = (0.0, 0usize);
        for r in &self.records.points {
            for i in 0..self.n {
                let e = r.eta[self.first + i];
                if e.is_nan() {
                    continue;
                }
                let [x, y] = r.position(self.first + i);
                basis(&mut phi, omegas, ks, i as f64 * dt, x * cos_d + y * sin_d);
                let model: f64 = phi.iter().zip(coef.iter()).map(|(p, c)| p * c).sum();
                ss += (e - model).powi(2);
                count += 1;
            }
        }
        // η = A cos(ωτ − ks) + B sin(ωτ − ks) = Re[(A − iB) e^{i(ωτ − ks)}].
        let z = (0..nb)
            .map(|j| Complex64::new(coef[2 * j], -coef[2 * j + 1]))
            .collect();
        Ok(Fit {
            z,
            residual_rms: (ss / count.max(1) as f64).sqrt(),
            samples: count,
        })
    }
}

pub(super) struct Fit {
    /// Complex amplitude per bin at `τ = 0` (window start) and `s = 0`.
    pub(super) z: Vec<Complex64>,
    pub(super) residual_rms: f64,
    pub(super) samples: usize,
}

/// The fit's basis at time `tau` (s from the window start) and projected position `s` (m):
/// `[cos θ_j, sin θ_j]` per bin with `θ_j = ω_j τ − k_j s`, then the constant 1.
pub(super) fn basis(phi: &mut [f64], omegas: &[f64], ks: &[f64], tau: f64, s: f64) {
    for (j, (&w, &k)) in omegas.iter().zip(ks).enumerate() {
        let (sin, cos) = (w * tau - k * s).sin_cos();
        phi[2 * j] = cos;
        phi[2 * j + 1] = sin;
    }
    if let Some(last) = phi.last_mut() {
        *last = 1.0;
    }
}

/// Linearly interpolates runs of NaN of at most `max_gap` samples (runs at an end take the
/// nearest value); `Err((start, length))` for the first longer run (or an all-NaN record).
pub(super) fn fill_gaps(eta: &[f64], max_gap: usize) -> Result<Vec<f64>, (usize, usize)> {
    let mut out = eta.to_vec();
    let n = eta.len();
    let mut i = 0;
    while i < n {
        if !eta[i].is_nan() {
            i += 1;
            continue;
        }
        let start = i;
        while i < n && eta[i].is_nan() {
            i += 1;
        }
        let len = i - start;
        if len > max_gap || len == n {
            return Err((start, len));
        }
        let before = start.checked_sub(1).map(|b| eta[b]);
        let after = (i < n).then(|| eta[i]);
        for (o, slot) in out[start..i].iter_mut().enumerate() {
            *slot = match (before, after) {
                (Some(a), Some(b)) => a + (b - a) * (o + 1) as f64 / (len + 1) as f64,
                (Some(a), None) => a,
                (None, Some(b)) => b,
                (None, None) => 0.0,
            };
        }
    }
    Ok(out)
}

/// Needs ≥ 3 points whose positions span a plane (not all on one line).
pub(super) fn check_geometry(means: &[[f64; 2]]) -> Result<(), ReconstructError> {
    if means.len() < 3 {
        return Err(ReconstructError::DirectionNeeded(format!(
            "{} point(s) cannot tell the direction of travel (a record at one point is the same \
             for every direction; estimating needs >= 3 points not on one line)",
            means.len()
        )));
    }
    let n = means.len() as f64;
    let c = means
        .iter()
        .fold([0.0, 0.0], |a, p| [a[0] + p[0] / n, a[1] + p[1] / n]);
    let (mut sxx, mut syy, mut sxy) = (0.0, 0.0, 0.0);
    for p in means {
        let (dx, dy) = (p[0] - c[0], p[1] - c[1]);
        sxx += dx * dx;
        syy += dy * dy;
        sxy += dx * dy;
    }
    // Smallest eigenvalue of the 2×2 scatter matrix: the spread across the best-fit line.
    let tr = sxx + syy;
    let det = sxx * syy - sxy * sxy;
    let small = 0.5 * (tr - (tr * tr - 4.0 * det).max(0.0).sqrt());
    if !(small > 1e-6 * tr && small > 1e-4) {
        return Err(ReconstructError::DirectionNeeded(format!(
            "the {} points lie on one line (spread across it {:.3e} m): a line of points cannot \
             tell a direction from its mirror image",
            means.len(),
            (small / n).sqrt()
        )));
    }
    Ok(())
}

/// Direction of travel (rad) maximising the beam power of the spectra at the mean positions.
pub(super) fn estimate_direction(
    spectra: &[Vec<Complex64>],
    means: &[[f64; 2]],
    ks: &[f64],
    step_deg: f64,
) -> f64 {
    let power = |theta: f64| -> f64 {
        let (sin, cos) = theta.sin_cos();
        (0..ks.len())
            .map(|j| {
                spectra
                    .iter()
                    .zip(means)
                    .map(|(s, p)| {
                        s[j] * Complex64::from_polar(1.0, ks[j] * (p[0] * cos + p[1] * sin))
                    })
                    .sum::<Complex64>()
                    .norm_sqr()
            })
            .sum()
    };
    let steps = (360.0 / step_deg).ceil() as usize;
    let step = TAU / steps as f64;
    let values: Vec<f64> = (0..steps).map(|i| power(i as f64 * step)).collect();
    let best = (0..steps)
        .max_by(|&a, &b| values[a].total_cmp(&values[b]))
        .unwrap_or(0);
    let (l, c, r) = (
        values[(best + steps - 1) % steps],
        values[best],
        values[(best + 1) % steps],
    );
    let denom = l - 2.0 * c + r;
    let shift = if denom < 0.0 {
        (0.5 * (l - r) / denom).clamp(-0.5, 0.5)
    } else {
        0.0
    };
    heading::wrap_pi((best as f64 + shift) * step)
}
