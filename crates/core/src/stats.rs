//! Descriptive statistics shared by the daemon (its tick-time percentiles) and the offline
//! evaluation (`shipcast_offline::eval::metrics`).

/// Type-7 quantile of `values` at probability `p` ∈ [0, 1] (Hyndman & Fan's definition 7, R's
/// and NumPy's default: linear between the order statistics at `(n − 1) p`); NaN for empty
/// input or p outside [0, 1]. Non-finite values sort last.
pub fn quantile(values: &[f64], p: f64) -> f64 {
    if values.is_empty() || !(0.0..=1.0).contains(&p) {
        return f64::NAN;
    }
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let h = (v.len() - 1) as f64 * p;
    let lo = h.floor() as usize;
    let hi = (lo + 1).min(v.len() - 1);
    v[lo] + (h - lo as f64) * (v[hi] - v[lo])
}

#[cfg(test)]
mod tests {
    use super::quantile;

    #[test]
    fn type_7_between_order_statistics() {
        let v = [4.0, 1.0, 3.0, 2.0];
        assert_eq!(quantile(&v, 0.0), 1.0);
        assert_eq!(quantile(&v, 1.0), 4.0);
        assert_eq!(quantile(&v, 0.5), 2.5);
        assert!((quantile(&v, 0.99) - 3.97).abs() < 1e-12);
        assert!(quantile(&[], 0.5).is_nan());
        assert!(quantile(&v, 1.5).is_nan());
    }
}
