//! The linear baseline's predictions: the least-squares FIR model ([`Fir`], fitted in
//! `model::fir`, where the `lstm_fir` architecture and its training start from it too) turned
//! into a [`VoyagePrediction`] the reports score like the network's.

pub use shipcast_core::model::fir::{Fir, FirConfig, FitError};

use super::{EvalError, VoyagePrediction};

impl From<FitError> for EvalError {
    fn from(e: FitError) -> Self {
        EvalError::Fit(e.0)
    }
}

/// The baseline's [`VoyagePrediction`] for one voyage: mean from [`Fir::predict`], σ = 0.
pub fn prediction<X: Copy + Into<f64>>(
    fir: &Fir,
    name: &str,
    t: Vec<f64>,
    x: &[X],
    truth: Vec<f64>,
) -> Result<VoyagePrediction, EvalError> {
    let mean = fir.predict(x)?;
    Ok(VoyagePrediction {
        name: name.to_owned(),
        std: vec![0.0; mean.len()],
        t,
        truth,
        mean,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_prediction_is_the_fir_s_with_zero_spread() {
        // y(t) = 2·x(t − 1): one input, one output, one run.
        let x: Vec<f32> = (0..64).map(|i| ((i * 7919) % 13) as f32 - 6.0).collect();
        let y: Vec<f64> = (0..64)
            .map(|i| {
                if i == 0 {
                    0.0
                } else {
                    2.0 * f64::from(x[i - 1])
                }
            })
            .collect();
        let config = FirConfig {
            lags: 3,
            ridge: 0.0,
        };
        let fir = Fir::fit(&x, &y, 1, 64, 1, 1, &config).unwrap();
        let p = prediction(&fir, "v", vec![0.0; 64], &x, y.clone()).unwrap();
        assert_eq!(p.mean.len(), 64);
        assert!(p.mean.iter().zip(&y).all(|(a, b)| (a - b).abs() < 1e-6));
        assert!(p.std.iter().all(|&s| s == 0.0));
    }
}
