//! The histogram of the needed scale behind the narrowing of the adaptive σ: log-spaced bins
//! of `|e| / 2σ₀` and their quantile.

/// Bins of a lead's histogram of the needed scale, equal in log scale over
/// `[NEEDED_LO, NEEDED_HI]` (e^0.13 ≈ 14 % a bin; quantiles interpolate within a bin); a needed
/// scale beyond either end counts in the end's bin.
pub(super) const NEEDED_BINS: usize = 80;
pub(super) const NEEDED_LO: f64 = -2.772_588_722_239_781; // ln(1/16)
pub(super) const NEEDED_HI: f64 = 7.624_618_986_159_398; // ln 2048

/// The histogram bin of a needed scale whose log is `ln_a`.
pub(super) fn needed_bin(ln_a: f64) -> usize {
    let x = (ln_a - NEEDED_LO) / (NEEDED_HI - NEEDED_LO) * NEEDED_BINS as f64;
    if x.is_nan() {
        return NEEDED_BINS - 1;
    }
    (x.max(0.0) as usize).min(NEEDED_BINS - 1)
}

/// The log of the `q` quantile of a histogram of needed scales (linear within a bin), or none
/// while its total weight is under `min_weight`.
pub(super) fn needed_quantile(bins: &[f64], q: f64, min_weight: f64) -> Option<f64> {
    let total: f64 = bins.iter().sum();
    if !(total > 0.0 && total >= min_weight) {
        return None;
    }
    let width = (NEEDED_HI - NEEDED_LO) / NEEDED_BINS as f64;
    let want = q * total;
    let mut below = 0.0;
    for (b, &w) in bins.iter().enumerate() {
        if below + w >= want && w > 0.0 {
            return Some(NEEDED_LO + width * (b as f64 + (want - below) / w));
        }
        below += w;
    }
    Some(NEEDED_HI)
}
