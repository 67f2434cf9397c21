//! The paper's error metrics and the uncertainty quality, on validated predictions.
//!
//! Per voyage and DoF: `L2 = sqrt((1/T) Σ_t (y_t − ŷ_t)²)` (an RMS error) and
//! `L∞ = max_t |y_t − ŷ_t|`, with ŷ the ensemble mean. Over voyages: the median and the 25 % and
//! 75 % quantiles, by linear interpolation between order statistics (Hyndman & Fan type 7, the
//! default of R, NumPy and Excel's `PERCENTILE.INC`): for sorted `v[0..n]` and probability p,
//! `h = (n − 1) p`, `Q = v[⌊h⌋] + (h − ⌊h⌋) (v[⌊h⌋ + 1] − v[⌊h⌋])`. Best voyage = smallest
//! error, worst = largest; ties go to the earlier voyage in input order. Coverage: the fraction
//! of all samples (all voyages, all steps) with `|y − ŷ| ≤ kσ` for k = 2 and 5 (inclusive, so a
//! sample with zero error and σ = 0 counts as covered), and the mean σ over the same samples.
//! Does not validate: callers pass predictions checked by [`super::validate_all`].

use serde::{Deserialize, Serialize};

use super::{Dofs, EvalError, VoyagePrediction};

/// Name of the quantile definition, as written into the report.
pub const QUANTILE_DEFINITION: &str =
    "linear interpolation between order statistics (Hyndman & Fan type 7; NumPy's default)";

/// `sqrt((1/T) Σ (y − ŷ)²)`; NaN for empty input.
pub fn l2(truth: &[f64], mean: &[f64]) -> f64 {
    let n = truth.len().min(mean.len());
    if n == 0 {
        return f64::NAN;
    }
    let s: f64 = truth.iter().zip(mean).map(|(y, m)| (y - m) * (y - m)).sum();
    (s / n as f64).sqrt()
}

/// `max |y − ŷ|`; NaN for empty input.
pub fn linf(truth: &[f64], mean: &[f64]) -> f64 {
    truth
        .iter()
        .zip(mean)
        .map(|(y, m)| (y - m).abs())
        .fold(f64::NAN, f64::max)
}

pub use shipcast_core::stats::quantile;

/// The 25 %, 50 % and 75 % quantiles of a set of errors.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Quantiles {
    pub q25: f64,
    pub median: f64,
    pub q75: f64,
}

impl Quantiles {
    pub fn of(values: &[f64]) -> Self {
        Quantiles {
            q25: quantile(values, 0.25),
            median: quantile(values, 0.5),
            q75: quantile(values, 0.75),
        }
    }
}

/// L2 and L∞ of one voyage, one value per DoF (column order of [`Dofs`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VoyageErrors {
    pub voyage: String,
    pub l2: Vec<f64>,
    pub linf: Vec<f64>,
    /// L2 over the steps after the warm-up (`t ≥ t₀ + warm-up`): the error once the LSTM has
    /// forgotten its zero start, which the paper's L2 over the whole voyage includes. Only
    /// when a warm-up was given; NaN for a voyage no longer than its warm-up.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub l2_after_warmup: Option<Vec<f64>>,
}

/// The errors of one voyage's prediction; with `warmup_s`, also the L2 of the steps from
/// `warmup_s` after the voyage's first time on.
pub fn voyage_errors(p: &VoyagePrediction, dofs: usize, warmup_s: Option<f64>) -> VoyageErrors {
    let (mut l2s, mut linfs) = (Vec::with_capacity(dofs), Vec::with_capacity(dofs));
    let from = warmup_s.map(|w| {
        let t0 = p.t.first().copied().unwrap_or(0.0);
        p.t.iter()
            .position(|&t| t >= t0 + w - 1e-9)
            .unwrap_or(p.t.len())
    });
    let mut after = from.map(|_| Vec::with_capacity(dofs));
    for d in 0..dofs {
        let (y, m) = (p.truth_of(d, dofs), p.mean_of(d, dofs));
        l2s.push(l2(&y, &m));
        linfs.push(linf(&y, &m));
        if let (Some(a), Some(i)) = (after.as_mut(), from) {
            a.push(l2(&y[i..], &m[i..]));
        }
    }
    VoyageErrors {
        voyage: p.name.clone(),
        l2: l2s,
        linf: linfs,
        l2_after_warmup: after,
    }
}

/// A voyage picked by a ranking: its name, its index in the input and its error.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Ranked {
    pub voyage: String,
    pub index: usize,
    pub value: f64,
}

/// The summary of one DoF over all voyages.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DofSummary {
    pub dof: String,
    pub unit: String,
    pub l2: Quantiles,
    /// The quantiles of [`VoyageErrors::l2_after_warmup`], when it was computed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub l2_after_warmup: Option<Quantiles>,
    pub linf: Quantiles,
    pub best_l2: Ranked,
    pub worst_l2: Ranked,
    pub best_linf: Ranked,
    pub worst_linf: Ranked,
}

/// Index of the smallest (`best`) or largest value; ties to the earliest.
fn pick(values: &[f64], best: bool) -> usize {
    let mut k = 0;
    for (i, &v) in values.iter().enumerate() {
        if (best && v < values[k]) || (!best && v > values[k]) {
            k = i;
        }
    }
    k
}

/// Quantiles and best/worst voyages per DoF.
pub fn summarise(errors: &[VoyageErrors], dofs: &Dofs) -> Result<Vec<DofSummary>, EvalError> {
    if errors.is_empty() {
        return Err(EvalError::Empty);
    }
    let mut out = Vec::with_capacity(dofs.len());
    for d in 0..dofs.len() {
        let get = |f: fn(&VoyageErrors) -> &Vec<f64>| -> Vec<f64> {
            errors
                .iter()
                .map(|e| f(e).get(d).copied().unwrap_or(f64::NAN))
                .collect()
        };
        let l2s = get(|e| &e.l2);
        let linfs = get(|e| &e.linf);
        let ranked = |values: &[f64], best: bool| {
            let i = pick(values, best);
            Ranked {
                voyage: errors[i].voyage.clone(),
                index: i,
                value: values[i],
            }
        };
        out.push(DofSummary {
            dof: dofs.names[d].clone(),
            unit: dofs.units.get(d).cloned().unwrap_or_default(),
            l2: Quantiles::of(&l2s),
            l2_after_warmup: errors.iter().all(|e| e.l2_after_warmup.is_some()).then(|| {
                Quantiles::of(
                    &errors
                        .iter()
                        .map(|e| {
                            e.l2_after_warmup
                                .as_ref()
                                .and_then(|v| v.get(d).copied())
                                .unwrap_or(f64::NAN)
                        })
                        .collect::<Vec<f64>>(),
                )
            }),
            linf: Quantiles::of(&linfs),
            best_l2: ranked(&l2s, true),
            worst_l2: ranked(&l2s, false),
            best_linf: ranked(&linfs, true),
            worst_linf: ranked(&linfs, false),
        });
    }
    Ok(out)
}

/// How well σ describes the error of one DoF over all samples of all voyages.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Coverage {
    pub dof: String,
    pub unit: String,
    /// Fraction of samples with `|y − ŷ| ≤ 2σ` (a Gaussian would give 0.9545).
    pub within_2sigma: f64,
    /// Fraction of samples with `|y − ŷ| ≤ 5σ` (a Gaussian: 0.9999994).
    pub within_5sigma: f64,
    /// Mean of σ over the samples (unit of the DoF).
    pub mean_sigma: f64,
    /// Number of samples counted.
    pub samples: usize,
}

/// Coverage per DoF over all voyages.
pub fn coverage(predictions: &[VoyagePrediction], dofs: &Dofs) -> Vec<Coverage> {
    let nd = dofs.len();
    (0..nd)
        .map(|d| {
            let (mut n, mut c2, mut c5, mut s) = (0usize, 0usize, 0usize, 0.0);
            for p in predictions {
                let rows = p.truth.len().min(p.mean.len()).min(p.std.len()) / nd.max(1);
                for i in 0..rows {
                    let k = i * nd + d;
                    let e = (p.truth[k] - p.mean[k]).abs();
                    let sigma = p.std[k];
                    n += 1;
                    c2 += usize::from(e <= 2.0 * sigma);
                    c5 += usize::from(e <= 5.0 * sigma);
                    s += sigma;
                }
            }
            let frac = |c: usize| {
                if n == 0 {
                    f64::NAN
                } else {
                    c as f64 / n as f64
                }
            };
            Coverage {
                dof: dofs.names[d].clone(),
                unit: dofs.units.get(d).cloned().unwrap_or_default(),
                within_2sigma: frac(c2),
                within_5sigma: frac(c5),
                mean_sigma: if n == 0 { f64::NAN } else { s / n as f64 },
                samples: n,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn l2_and_linf_by_hand() {
        // errors 1, −2, 2: L2 = sqrt((1 + 4 + 4)/3) = sqrt(3), L∞ = 2.
        let y = [1.0, 0.0, 3.0];
        let m = [0.0, 2.0, 1.0];
        assert!((l2(&y, &m) - 3f64.sqrt()).abs() < 1e-15);
        assert_eq!(linf(&y, &m), 2.0);
        assert!(l2(&[], &[]).is_nan() && linf(&[], &[]).is_nan());
    }

    #[test]
    fn quantiles_are_type_7() {
        // numpy.quantile([1, 2, 3, 4], [0.25, 0.5, 0.75]) = [1.75, 2.5, 3.25]
        let v = [4.0, 1.0, 3.0, 2.0];
        assert_eq!(
            Quantiles::of(&v),
            Quantiles {
                q25: 1.75,
                median: 2.5,
                q75: 3.25
            }
        );
        // numpy.quantile([10, 20, 30, 40, 50], 0.25) = 20; an odd count's median is the middle.
        let v = [50.0, 10.0, 40.0, 20.0, 30.0];
        assert_eq!(quantile(&v, 0.25), 20.0);
        assert_eq!(quantile(&v, 0.5), 30.0);
        assert_eq!(quantile(&[7.0], 0.75), 7.0);
        assert_eq!(quantile(&v, 0.0), 10.0);
        assert_eq!(quantile(&v, 1.0), 50.0);
        assert!(quantile(&[], 0.5).is_nan() && quantile(&v, 1.5).is_nan());
    }

    fn dofs() -> Dofs {
        Dofs {
            names: vec!["heave".into(), "roll".into()],
            units: vec!["m".into(), "rad".into()],
        }
    }

    fn errors(name: &str, l2: [f64; 2], linf: [f64; 2]) -> VoyageErrors {
        VoyageErrors {
            voyage: name.into(),
            l2: l2.to_vec(),
            linf: linf.to_vec(),
            l2_after_warmup: None,
        }
    }

    #[test]
    fn l2_after_the_warm_up_leaves_the_first_seconds_out() {
        // One DoF, t = 10, 10.5, …, 12: errors 4, 4, 1, −1, 1. Warm-up 1 s: from t = 11 on,
        // L2 = 1; the paper's L2 over all = sqrt((16 + 16 + 3) / 5) = sqrt(7).
        let p = VoyagePrediction {
            name: "v".into(),
            t: vec![10.0, 10.5, 11.0, 11.5, 12.0],
            truth: vec![4.0, 4.0, 1.0, -1.0, 1.0],
            mean: vec![0.0; 5],
            std: vec![0.0; 5],
        };
        let e = voyage_errors(&p, 1, Some(1.0));
        assert!((e.l2[0] - 7f64.sqrt()).abs() < 1e-15);
        assert_eq!(e.l2_after_warmup, Some(vec![1.0]));
        assert_eq!(voyage_errors(&p, 1, None).l2_after_warmup, None);
        // A warm-up longer than the voyage leaves nothing: NaN, not the whole voyage's L2.
        assert!(voyage_errors(&p, 1, Some(5.0)).l2_after_warmup.unwrap()[0].is_nan());
        let d = Dofs {
            names: vec!["heave".into()],
            units: vec!["m".into()],
        };
        let s = summarise(&[e.clone(), e], &d).unwrap();
        assert_eq!(s[0].l2_after_warmup.as_ref().map(|q| q.median), Some(1.0));
    }

    #[test]
    fn best_and_worst_per_dof_with_ties_to_the_first() {
        let e = [
            errors("a", [0.3, 0.1], [1.0, 5.0]),
            errors("b", [0.1, 0.1], [3.0, 2.0]),
            errors("c", [0.2, 0.4], [3.0, 1.0]),
        ];
        let s = summarise(&e, &dofs()).unwrap();
        assert_eq!(s[0].best_l2.voyage, "b");
        assert_eq!(s[0].worst_l2.voyage, "a");
        assert_eq!(s[0].best_linf.voyage, "a");
        assert_eq!(s[0].worst_linf.voyage, "b"); // tie 3.0 with c: the first
        assert_eq!(s[1].best_l2.voyage, "a"); // tie 0.1 with b: the first
        assert_eq!(
            (s[1].worst_l2.voyage.as_str(), s[1].worst_l2.index),
            ("c", 2)
        );
        assert_eq!(s[1].worst_linf.value, 5.0);
        assert_eq!(s[0].l2.median, 0.2);
        assert_eq!(s[1].linf.q75, 3.5);
        assert!(summarise(&[], &dofs()).is_err());
    }

    #[test]
    fn coverage_counts_inclusive_bounds() {
        // heave errors 0, 1, 3, 6 with σ = 1: ≤ 2σ: 0 and 1 → 0.5; ≤ 5σ: three of four.
        // roll: σ = 0 and zero error: covered.
        let p = VoyagePrediction {
            name: "v".into(),
            t: vec![0.0, 0.5, 1.0, 1.5],
            truth: vec![0.0, 0.0, 1.0, 0.0, 3.0, 0.0, 6.0, 0.0],
            mean: vec![0.0; 8],
            std: vec![1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 1.0, 0.0],
        };
        let c = coverage(&[p], &dofs());
        assert_eq!(c[0].within_2sigma, 0.5);
        assert_eq!(c[0].within_5sigma, 0.75);
        assert_eq!(c[0].mean_sigma, 1.0);
        assert_eq!(c[0].samples, 4);
        assert_eq!((c[1].within_2sigma, c[1].mean_sigma), (1.0, 0.0));
    }
}
