//! Probability densities of each DoF over all voyages, as histograms: truth, the model's mean
//! and (optionally) the baseline, on one set of bins per DoF so the curves compare bin by bin.
//!
//! Bins: [`PDF_BINS`] equal bins spanning the smallest to the largest value of all the curves
//! of that DoF (the last bin includes its right edge); density = count / (n × bin width), so
//! each curve integrates to 1. Owns the numbers only; [`super::plots`] draws them.

use serde::Serialize;

use super::{Dofs, VoyagePrediction};

/// Number of histogram bins per DoF.
pub const PDF_BINS: usize = 50;

/// The histogram densities of one DoF (unit of the DoF; densities in 1/unit).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DofPdf {
    pub dof: String,
    pub unit: String,
    /// Left edge of the first bin and right edge of the last.
    pub lo: f64,
    pub hi: f64,
    /// Bin centres.
    pub centres: Vec<f64>,
    pub truth: Vec<f64>,
    /// Of the model's ensemble mean.
    pub model: Vec<f64>,
    /// Of the baseline's prediction, when there is one.
    pub baseline: Option<Vec<f64>>,
}

/// Histogram density of `values` on `bins` equal bins over `[lo, hi]`; values outside are
/// left out (but count in n), non-finite ones ignored.
pub fn density(values: &[f64], lo: f64, hi: f64, bins: usize) -> Vec<f64> {
    let mut c = vec![0usize; bins];
    let width = (hi - lo) / bins as f64;
    let mut n = 0usize;
    for &v in values.iter().filter(|v| v.is_finite()) {
        n += 1;
        if bins == 0 || width.is_nan() || width <= 0.0 || v < lo || v > hi {
            continue;
        }
        let i = (((v - lo) / width) as usize).min(bins - 1);
        c[i] += 1;
    }
    c.iter()
        .map(|&k| {
            if n == 0 {
                0.0
            } else {
                k as f64 / (n as f64 * width)
            }
        })
        .collect()
}

/// The PDFs of every DoF. `baseline`, if given, holds the baseline's predictions (any order).
pub fn pdfs(
    predictions: &[VoyagePrediction],
    baseline: Option<&[VoyagePrediction]>,
    dofs: &Dofs,
) -> Vec<DofPdf> {
    let nd = dofs.len();
    (0..nd)
        .map(|d| {
            let gather = |ps: &[VoyagePrediction], mean: bool| -> Vec<f64> {
                ps.iter()
                    .flat_map(|p| {
                        if mean {
                            p.mean_of(d, nd)
                        } else {
                            p.truth_of(d, nd)
                        }
                    })
                    .collect()
            };
            let truth = gather(predictions, false);
            let model = gather(predictions, true);
            let base = baseline.map(|b| gather(b, true));
            let all = truth
                .iter()
                .chain(&model)
                .chain(base.iter().flatten())
                .filter(|v| v.is_finite());
            let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
            for &v in all {
                lo = lo.min(v);
                hi = hi.max(v);
            }
            if !lo.is_finite() {
                (lo, hi) = (0.0, 1.0);
            } else if hi - lo <= 1e-12 * hi.abs().max(lo.abs()).max(1e-300) {
                (lo, hi) = (lo - 0.5 * lo.abs().max(1.0), hi + 0.5 * hi.abs().max(1.0));
            }
            let width = (hi - lo) / PDF_BINS as f64;
            DofPdf {
                dof: dofs.names[d].clone(),
                unit: dofs.units.get(d).cloned().unwrap_or_default(),
                lo,
                hi,
                centres: (0..PDF_BINS)
                    .map(|i| lo + (i as f64 + 0.5) * width)
                    .collect(),
                truth: density(&truth, lo, hi, PDF_BINS),
                model: density(&model, lo, hi, PDF_BINS),
                baseline: base.map(|b| density(&b, lo, hi, PDF_BINS)),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn density_by_hand_integrates_to_one() {
        // 4 bins of width 0.5 over [0, 2]; values 0, 0.1, 0.6, 2.0 (right edge in the last bin).
        let d = density(&[0.0, 0.1, 0.6, 2.0], 0.0, 2.0, 4);
        assert_eq!(d, vec![1.0, 0.5, 0.0, 0.5]);
        assert!((d.iter().sum::<f64>() * 0.5 - 1.0).abs() < 1e-15);
    }

    #[test]
    fn one_set_of_bins_covers_all_curves() {
        let p = VoyagePrediction {
            name: "v".into(),
            t: vec![0.0, 0.5, 1.0],
            truth: vec![-1.0, 0.0, 1.0],
            mean: vec![0.0, 0.0, 3.0],
            std: vec![0.0; 3],
        };
        let dofs = Dofs {
            names: vec!["heave".into()],
            units: vec!["m".into()],
        };
        let pdf = &pdfs(&[p], None, &dofs)[0];
        assert_eq!((pdf.lo, pdf.hi), (-1.0, 3.0));
        let w = (pdf.hi - pdf.lo) / PDF_BINS as f64;
        for c in [&pdf.truth, &pdf.model] {
            assert!((c.iter().sum::<f64>() * w - 1.0).abs() < 1e-12);
        }
        assert!(pdf.baseline.is_none());
        // A constant signal still gets a non-degenerate range.
        let q = VoyagePrediction {
            name: "c".into(),
            t: vec![0.0],
            truth: vec![2.0],
            mean: vec![2.0],
            std: vec![0.0],
        };
        let pdf = &pdfs(&[q], None, &dofs)[0];
        assert!(pdf.hi > pdf.lo && pdf.truth.iter().all(|v| v.is_finite()));
    }
}
