//! The statistics the study reports beside the paper's errors: rank correlation, tails.

use super::*;

pub(super) fn finite(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

pub(super) fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

pub(super) fn std_of(v: impl Iterator<Item = f64>) -> f64 {
    let v: Vec<f64> = v.collect();
    let m = mean(&v);
    (v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / v.len().max(1) as f64).sqrt()
}

/// Ranks (1-based, ties averaged).
pub(super) fn ranks(v: &[f64]) -> Vec<f64> {
    let mut idx: Vec<usize> = (0..v.len()).collect();
    idx.sort_by(|&a, &b| v[a].total_cmp(&v[b]));
    let mut r = vec![0.0; v.len()];
    let mut i = 0;
    while i < idx.len() {
        let mut j = i;
        while j + 1 < idx.len() && v[idx[j + 1]] == v[idx[i]] {
            j += 1;
        }
        let avg = (i + j) as f64 / 2.0 + 1.0;
        for &k in &idx[i..=j] {
            r[k] = avg;
        }
        i = j + 1;
    }
    r
}

/// Spearman's rank correlation (Pearson's of the ranks); NaN for fewer than 3 pairs or a
/// constant series.
pub fn spearman(a: &[f64], b: &[f64]) -> f64 {
    if a.len() != b.len() || a.len() < 3 {
        return f64::NAN;
    }
    let (ra, rb) = (ranks(a), ranks(b));
    let (ma, mb) = (mean(&ra), mean(&rb));
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in ra.iter().zip(&rb) {
        sab += (x - ma) * (y - mb);
        saa += (x - ma) * (x - ma);
        sbb += (y - mb) * (y - mb);
    }
    sab / (saa * sbb).sqrt()
}

/// Per DoF: the share of predicted samples outside the truth's 0.5 %/99.5 % quantiles, over
/// the truth's share there (≈ 1 %).
pub(super) fn tail_ratios(preds: &[VoyagePrediction], nd: usize) -> Vec<f64> {
    (0..nd)
        .map(|k| {
            let truth: Vec<f64> = preds.iter().flat_map(|p| p.truth_of(k, nd)).collect();
            let pred: Vec<f64> = preds.iter().flat_map(|p| p.mean_of(k, nd)).collect();
            let (lo, hi) = (quantile(&truth, 0.005), quantile(&truth, 0.995));
            let share =
                |v: &[f64]| v.iter().filter(|&&x| x < lo || x > hi).count() as f64 / v.len() as f64;
            let t = share(&truth);
            if t > 0.0 { share(&pred) / t } else { f64::NAN }
        })
        .collect()
}
