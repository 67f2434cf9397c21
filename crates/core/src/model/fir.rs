//! The linear baseline: a least-squares FIR model from the probe elevations to each DoF, the
//! classic system identification a naval architect would try first (the LSTM has to beat it).
//!
//! `ŷ_d(t) = b_d + Σ_k Σ_{l=0}^{L} w_{d,k,l} η_k(t − l)`, with samples before t = 0 taken as 0
//! (every sequence starts from rest, as the network's state does). The coefficients minimise
//! `Σ_runs Σ_t (y_d − ŷ_d)² + λ s Σ w²` over the training sequences, one DoF at a time but in
//! one solve: the normal equations `(ΦᵀΦ + λ s I_w) θ = Φᵀ y` by Cholesky (nalgebra). The ridge
//! λ is relative: `s` is the mean diagonal of ΦᵀΦ over the weights (≈ samples × mean input
//! variance), so λ = 1e-6 (the default) shrinks a weight by about one part in a million of the
//! input's own energy whatever the units or the amount of data; the bias is not penalised.
//!
//! ΦᵀΦ is not formed from the `[M·T × (1 + K(L+1))]` design matrix (that costs M·T·P², ~3e11
//! for 640 runs, 27 probes, 41 taps): its entries are lagged cross-products, and shifting both
//! lags by one only drops the last sample of the sum, so
//! `G[(k,l+1),(j,m+1)] = G[(k,l),(j,m)] − Σ_runs η_k(T−1−l) η_j(T−1−m)`. Only the first row and
//! column of each block are sums over time (M·K²(L+1)·T, ~1.4e10), parallel over probes in a
//! fixed order, so a fit is deterministic.
//!
//! Inputs are whatever the caller uses (standardised probe elevations are best conditioned);
//! outputs are in the units of `y`: fit with physical `y` and [`Fir::predict`] gives physical
//! units directly (with a bias in the model, standardising `y` changes nothing but λ's scale).
//! Owns the model only; its predictions as a baseline are `eval::baseline`'s (it lives here, in
//! `model`, because the `lstm_fir` architecture and training start from it too).

use nalgebra::DMatrix;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// A FIR fit or prediction that cannot be made (shapes, too few samples, a singular system).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("FIR fit: {0}")]
pub struct FitError(pub String);

/// Settings of the FIR baseline.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FirConfig {
    /// Largest lag L in steps (L + 1 taps per probe). Default 40: 20 s at 0.5 s, longer than the
    /// roll natural period and the peak wave period (15 s) of the reference case.
    pub lags: usize,
    /// Relative ridge λ (see the module docs), ≥ 0. Default 1e-6.
    pub ridge: f64,
}

impl Default for FirConfig {
    fn default() -> Self {
        FirConfig {
            lags: 40,
            ridge: 1e-6,
        }
    }
}

/// A fitted FIR model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Fir {
    /// Number of inputs K.
    pub inputs: usize,
    /// Number of outputs D.
    pub outputs: usize,
    /// Largest lag L (steps).
    pub lags: usize,
    /// The relative ridge λ it was fitted with.
    pub ridge: f64,
    /// `b_d`, D values.
    pub bias: Vec<f64>,
    /// `w_{d,k,l}` row-major `[D × K × (L + 1)]`.
    pub weights: Vec<f64>,
}

/// Sum of `a[i] * b[i]` with independent accumulators (vectorises).
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0f64; 8];
    let ca = a.chunks_exact(8);
    let cb = b.chunks_exact(8);
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for i in 0..8 {
            acc[i] += x[i] * y[i];
        }
    }
    let tail: f64 = ra.iter().zip(rb).map(|(x, y)| x * y).sum();
    acc.iter().sum::<f64>() + tail
}

/// Checks a row-major array's length and finiteness; `what` is "x" or "y".
fn check<V: Copy + Into<f64>>(
    v: &[V],
    what: &str,
    runs: usize,
    steps: usize,
    cols: usize,
) -> Result<(), FitError> {
    if v.len() != runs * steps * cols {
        return Err(FitError(format!(
            "{what} has {} values, expected {runs} runs × {steps} steps × {cols} = {}",
            v.len(),
            runs * steps * cols
        )));
    }
    if let Some(i) = v.iter().position(|&a| !a.into().is_finite()) {
        return Err(FitError(format!(
            "{what} is {} at run {}, step {}, column {}",
            v[i].into(),
            i / (steps * cols),
            (i / cols) % steps,
            i % cols
        )));
    }
    Ok(())
}

/// `[T × C]` rows of run `r` as C columns of T values (f64).
fn columns<V: Copy + Into<f64>>(v: &[V], r: usize, steps: usize, cols: usize) -> Vec<Vec<f64>> {
    let run = &v[r * steps * cols..(r + 1) * steps * cols];
    (0..cols)
        .map(|c| {
            run.iter()
                .skip(c)
                .step_by(cols)
                .map(|&a| a.into())
                .collect()
        })
        .collect()
}

/// The normal equations `(G, R)` without ridge: `G = ΦᵀΦ` `[P × P]`, `R = Φᵀ y` `[P × D]`,
/// parameters ordered `[b, w_{k=0,l=0..L}, w_{k=1,…}, …]`.
fn normal_equations<X, Y>(
    x: &[X],
    y: &[Y],
    runs: usize,
    steps: usize,
    k: usize,
    d: usize,
    lags: usize,
) -> (DMatrix<f64>, DMatrix<f64>)
where
    X: Copy + Into<f64> + Sync,
    Y: Copy + Into<f64> + Sync,
{
    let taps = lags + 1;
    let p = 1 + k * taps;
    // a[(kk * k + j) * taps + m] = Σ_runs Σ_{t=m}^{T-1} η_kk(t) η_j(t − m)
    let mut a = vec![0.0; k * k * taps];
    // s[kk * taps + l] = Σ_runs Σ_{s=0}^{T-1-l} η_kk(s)
    let mut s = vec![0.0; k * taps];
    // r[(kk * taps + l) * d + dd] = Σ_runs Σ_{t=l}^{T-1} η_kk(t − l) y_dd(t)
    let mut r = vec![0.0; k * taps * d];
    // tails[run, kk * taps + l] = η_kk(T − 1 − l) (0 before the start)
    let mut tails = DMatrix::<f64>::zeros(runs, k * taps);
    let mut rbias = vec![0.0; d];
    for run in 0..runs {
        let xc = columns(x, run, steps, k);
        let yc = columns(y, run, steps, d);
        a.par_chunks_mut(k * taps)
            .zip(s.par_chunks_mut(taps))
            .zip(r.par_chunks_mut(taps * d))
            .enumerate()
            .for_each(|(kk, ((arow, srow), rrow))| {
                let ek = &xc[kk];
                for (j, ej) in xc.iter().enumerate() {
                    for m in 0..taps.min(steps) {
                        arow[j * taps + m] += dot(&ek[m..], &ej[..steps - m]);
                    }
                }
                let mut prefix = 0.0;
                let mut cum = Vec::with_capacity(steps);
                for &v in ek {
                    prefix += v;
                    cum.push(prefix);
                }
                for l in 0..taps.min(steps) {
                    srow[l] += cum[steps - 1 - l];
                    for (dd, yd) in yc.iter().enumerate() {
                        rrow[l * d + dd] += dot(&ek[..steps - l], &yd[l..]);
                    }
                }
            });
        for kk in 0..k {
            for l in 0..taps.min(steps) {
                tails[(run, kk * taps + l)] = xc[kk][steps - 1 - l];
            }
        }
        for (dd, yd) in yc.iter().enumerate() {
            rbias[dd] += yd.iter().sum::<f64>();
        }
    }
    let c = tails.tr_mul(&tails);
    let mut g = DMatrix::<f64>::zeros(p, p);
    g[(0, 0)] = (runs * steps) as f64;
    for kk in 0..k {
        for l in 0..taps {
            g[(0, 1 + kk * taps + l)] = s[kk * taps + l];
            g[(1 + kk * taps + l, 0)] = s[kk * taps + l];
        }
    }
    for kk in 0..k {
        for j in 0..k {
            let (ri, ci) = (1 + kk * taps, 1 + j * taps);
            for l in 0..taps {
                for m in 0..taps {
                    g[(ri + l, ci + m)] = if l == 0 {
                        a[(kk * k + j) * taps + m]
                    } else if m == 0 {
                        a[(j * k + kk) * taps + l]
                    } else {
                        g[(ri + l - 1, ci + m - 1)] - c[(kk * taps + l - 1, j * taps + m - 1)]
                    };
                }
            }
        }
    }
    let mut rhs = DMatrix::<f64>::zeros(p, d);
    for dd in 0..d {
        rhs[(0, dd)] = rbias[dd];
        for kk in 0..k {
            for l in 0..taps {
                rhs[(1 + kk * taps + l, dd)] = r[(kk * taps + l) * d + dd];
            }
        }
    }
    (g, rhs)
}

impl Fir {
    /// Fits on `runs` sequences of `steps` steps: `x` `[M × T × K]` and `y` `[M × T × D]`
    /// row-major (`f32` or `f64`). Refuses wrong lengths, non-finite values, a negative or
    /// non-finite ridge, and normal equations that are not positive definite (collinear inputs
    /// with λ = 0).
    pub fn fit<X, Y>(
        x: &[X],
        y: &[Y],
        runs: usize,
        steps: usize,
        k: usize,
        d: usize,
        config: &FirConfig,
    ) -> Result<Fir, FitError>
    where
        X: Copy + Into<f64> + Sync,
        Y: Copy + Into<f64> + Sync,
    {
        if runs == 0 || steps == 0 || k == 0 || d == 0 {
            return Err(FitError(format!(
                "empty data: {runs} runs, {steps} steps, {k} inputs, {d} outputs"
            )));
        }
        if !(config.ridge.is_finite() && config.ridge >= 0.0) {
            return Err(FitError(format!(
                "ridge is {}, must be finite and ≥ 0",
                config.ridge
            )));
        }
        check(x, "x", runs, steps, k)?;
        check(y, "y", runs, steps, d)?;
        let taps = config.lags + 1;
        let p = 1 + k * taps;
        let (mut g, rhs) = normal_equations(x, y, runs, steps, k, d, config.lags);
        let mean_diag = (1..p).map(|i| g[(i, i)]).sum::<f64>() / (p - 1) as f64;
        let scale = if mean_diag > 0.0 { mean_diag } else { 1.0 };
        for i in 1..p {
            g[(i, i)] += config.ridge * scale;
        }
        let chol = g.cholesky().ok_or_else(|| {
            FitError(format!(
                "normal equations ({p} × {p}) not positive definite: inputs collinear or \
                 fewer samples ({}) than parameters; raise the ridge (now {})",
                runs * steps,
                config.ridge
            ))
        })?;
        let theta = chol.solve(&rhs);
        if theta.iter().any(|v| !v.is_finite()) {
            return Err(FitError(
                "solution not finite (ill-conditioned normal equations); raise the ridge".into(),
            ));
        }
        let bias = (0..d).map(|dd| theta[(0, dd)]).collect();
        let mut weights = Vec::with_capacity(d * k * taps);
        for dd in 0..d {
            for i in 1..p {
                weights.push(theta[(i, dd)]);
            }
        }
        Ok(Fir {
            inputs: k,
            outputs: d,
            lags: config.lags,
            ridge: config.ridge,
            bias,
            weights,
        })
    }

    /// `w_{d,k,l}`.
    pub fn weight(&self, d: usize, k: usize, l: usize) -> f64 {
        let taps = self.lags + 1;
        self.weights
            .get((d * self.inputs + k) * taps + l)
            .copied()
            .unwrap_or(f64::NAN)
    }

    /// Predicts one voyage from its inputs `x` `[T × K]` row-major: `[T × D]` row-major.
    pub fn predict<X: Copy + Into<f64>>(&self, x: &[X]) -> Result<Vec<f64>, FitError> {
        let k = self.inputs;
        let taps = self.lags + 1;
        if self.weights.len() != self.outputs * k * taps || self.bias.len() != self.outputs {
            return Err(FitError(format!(
                "predict: the model has {} weights and {} biases, expected {} outputs × {k} \
                 inputs × {taps} taps and {} biases",
                self.weights.len(),
                self.bias.len(),
                self.outputs,
                self.outputs
            )));
        }
        if k == 0 || !x.len().is_multiple_of(k) {
            return Err(FitError(format!(
                "predict: {} input values is not a whole number of steps of {k} inputs",
                x.len()
            )));
        }
        let steps = x.len() / k;
        check(x, "x", 1, steps, k)?;
        let xc = columns(x, 0, steps, k);
        let d = self.outputs;
        let mut out = vec![0.0; steps * d];
        for dd in 0..d {
            for t in 0..steps {
                out[t * d + dd] = self.bias[dd];
            }
            for (kk, xk) in xc.iter().enumerate() {
                let w = &self.weights[(dd * k + kk) * taps..(dd * k + kk + 1) * taps];
                for (l, &wl) in w.iter().enumerate() {
                    for t in l..steps {
                        out[t * d + dd] += wl * xk[t - l];
                    }
                }
            }
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, StandardNormal};

    fn noise(n: usize, seed: u64) -> Vec<f64> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        (0..n).map(|_| StandardNormal.sample(&mut rng)).collect()
    }

    /// The design matrix Φ row by row, to check the structured normal equations against ΦᵀΦ.
    fn naive(
        x: &[f64],
        y: &[f64],
        runs: usize,
        steps: usize,
        k: usize,
        d: usize,
        lags: usize,
    ) -> (DMatrix<f64>, DMatrix<f64>) {
        let p = 1 + k * (lags + 1);
        let mut phi = DMatrix::<f64>::zeros(runs * steps, p);
        let mut yy = DMatrix::<f64>::zeros(runs * steps, d);
        for r in 0..runs {
            for t in 0..steps {
                let row = r * steps + t;
                phi[(row, 0)] = 1.0;
                for kk in 0..k {
                    for l in 0..=lags.min(t) {
                        phi[(row, 1 + kk * (lags + 1) + l)] = x[(r * steps + t - l) * k + kk];
                    }
                }
                for dd in 0..d {
                    yy[(row, dd)] = y[(r * steps + t) * d + dd];
                }
            }
        }
        (phi.tr_mul(&phi), phi.tr_mul(&yy))
    }

    #[test]
    fn structured_normal_equations_equal_the_design_matrix_products() {
        // Lags longer than a run (9 > 7 steps) included: those taps see only zeros.
        for (runs, steps, k, d, lags) in [(3, 30, 2, 2, 4), (2, 7, 3, 1, 9)] {
            let x = noise(runs * steps * k, 1);
            let y = noise(runs * steps * d, 2);
            let (g, r) = normal_equations(&x, &y, runs, steps, k, d, lags);
            let (g0, r0) = naive(&x, &y, runs, steps, k, d, lags);
            let scale = g0.amax();
            assert!(
                (&g - &g0).amax() < 1e-12 * scale,
                "G differs by {}",
                (&g - &g0).amax()
            );
            assert!((&r - &r0).amax() < 1e-12 * r0.amax().max(1.0));
        }
    }

    #[test]
    fn recovers_an_exact_fir_system() {
        // y_d(t) = b_d + Σ_k Σ_l w_{d,k,l} x_k(t − l) with random b and w, no noise: the fit
        // returns the coefficients (tolerance 1e-6, ridge 0).
        let (runs, steps, k, d, lags) = (4, 300, 3, 2, 6);
        let x = noise(runs * steps * k, 3);
        let truth = Fir {
            inputs: k,
            outputs: d,
            lags,
            ridge: 0.0,
            bias: vec![0.7, -1.3],
            weights: noise(d * k * (lags + 1), 4),
        };
        let mut y = Vec::new();
        for r in 0..runs {
            y.extend(
                truth
                    .predict(&x[r * steps * k..(r + 1) * steps * k])
                    .unwrap(),
            );
        }
        let config = FirConfig { lags, ridge: 0.0 };
        let fit = Fir::fit(&x, &y, runs, steps, k, d, &config).unwrap();
        for (a, b) in fit.bias.iter().zip(&truth.bias) {
            assert!((a - b).abs() < 1e-6, "bias {a} vs {b}");
        }
        for (a, b) in fit.weights.iter().zip(&truth.weights) {
            assert!((a - b).abs() < 1e-6, "weight {a} vs {b}");
        }
        // The default tiny ridge changes them by far less than the tolerance of a baseline.
        let ridged = Fir::fit(&x, &y, runs, steps, k, d, &FirConfig { lags, ridge: 1e-6 }).unwrap();
        let worst = ridged
            .weights
            .iter()
            .zip(&truth.weights)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(worst < 1e-4, "ridge 1e-6 moved a weight by {worst}");
    }

    #[test]
    fn finds_a_pure_delay() {
        // y(t) = 2 x(t − 7) from f32 inputs: the 8th tap is 2, the others and the bias 0.
        let (runs, steps) = (2, 400);
        let x64 = noise(runs * steps, 5);
        let x: Vec<f32> = x64.iter().map(|&v| v as f32).collect();
        let mut y = vec![0.0f64; runs * steps];
        for r in 0..runs {
            for t in 7..steps {
                y[r * steps + t] = 2.0 * f64::from(x[r * steps + t - 7]);
            }
        }
        let fit = Fir::fit(
            &x,
            &y,
            runs,
            steps,
            1,
            1,
            &FirConfig {
                lags: 12,
                ridge: 0.0,
            },
        )
        .unwrap();
        for l in 0..=12 {
            let want = if l == 7 { 2.0 } else { 0.0 };
            assert!(
                (fit.weight(0, 0, l) - want).abs() < 1e-6,
                "tap {l}: {}",
                fit.weight(0, 0, l)
            );
        }
        assert!(fit.bias[0].abs() < 1e-6);
        let mean = fit.predict(&x[..steps]).unwrap();
        assert!(
            mean.iter()
                .zip(&y[..steps])
                .all(|(a, b)| (a - b).abs() < 1e-5)
        );
    }

    #[test]
    fn bad_data_is_refused_with_where() {
        let x = vec![0.0f32; 20];
        let y = vec![0.0f64; 10];
        let c = FirConfig::default();
        let e = Fir::fit(&x, &y, 2, 5, 2, 2, &c).unwrap_err().to_string();
        assert!(
            e.contains("y has 10 values, expected 2 runs × 5 steps × 2 = 20"),
            "{e}"
        );
        let mut x = vec![1.0f32; 20];
        x[13] = f32::NAN;
        let y = vec![0.0f64; 20];
        let e = Fir::fit(&x, &y, 2, 5, 2, 2, &c).unwrap_err().to_string();
        assert!(e.contains("x is NaN at run 1, step 1, column 1"), "{e}");
        // Collinear inputs (two equal probes) with no ridge: not positive definite.
        let x: Vec<f64> = noise(50, 6).into_iter().flat_map(|v| [v, v]).collect();
        let y = noise(50, 7);
        let e = Fir::fit(
            &x,
            &y,
            1,
            50,
            2,
            1,
            &FirConfig {
                lags: 2,
                ridge: 0.0,
            },
        );
        assert!(matches!(e, Err(FitError(_))), "{e:?}");
        // The same with the default ridge is fine.
        assert!(
            Fir::fit(
                &x,
                &y,
                1,
                50,
                2,
                1,
                &FirConfig {
                    lags: 2,
                    ridge: 1e-6
                }
            )
            .is_ok()
        );
        let bad = FirConfig {
            lags: 2,
            ridge: -1.0,
        };
        assert!(Fir::fit(&x, &y, 1, 50, 2, 1, &bad).is_err());
        let fit = Fir::fit(&x, &y, 1, 50, 2, 1, &c).unwrap();
        assert!(fit.predict(&[1.0f64, 2.0, 3.0]).is_err());
    }
}
