//! Horizon scoring and calibration on hand-made inputs with known answers.

use super::*;

#[test]
fn scores_of_a_hand_made_forecast() {
    // Truth 1, 2, 3, 4; mean 1, 2, 3, 6 (error 0, 0, 0, 2): MSE = 1, var(y) = 1.25, skill
    // = 0.2; σ = 1: |e| ≤ σ for 3 of 4, ≤ 2σ for 4 of 4.
    let mut a = Acc::default();
    for (m, y) in [(1.0, 1.0), (2.0, 2.0), (3.0, 3.0), (6.0, 4.0)] {
        a.add(m, 1.0, y);
    }
    assert!((a.mse() - 1.0).abs() < 1e-12);
    assert!((a.rmse() - 1.0).abs() < 1e-12);
    assert!((a.var_truth() - 1.25).abs() < 1e-12);
    assert!((a.skill() - 0.2).abs() < 1e-12);
    assert_eq!(a.within_1sigma(), 0.75);
    assert_eq!(a.within_2sigma(), 1.0);
    // Correlation of (1, 2, 3, 6) with (1, 2, 3, 4): cov 2 / sqrt(3.5 · 1.25).
    let want = 2.0 / (3.5f64 * 1.25).sqrt();
    assert!(
        (a.correlation() - want).abs() < 1e-12,
        "{}",
        a.correlation()
    );
    // A perfect forecast scores 1 and a constant one at the truth's mean 0.
    let mut p = Acc::default();
    let mut c = Acc::default();
    for y in [1.0, -1.0, 2.0, 0.5] {
        p.add(y, 0.0, y);
        c.add(0.625, 0.0, y);
    }
    assert_eq!(p.skill(), 1.0);
    assert!(c.skill().abs() < 1e-12);
    // A truth that does not move (roll in exactly head long-crested seas): undefined, not a
    // huge negative number.
    let mut still = Acc::default();
    for m in [0.1, -0.2, 0.3] {
        still.add(m, 0.1, 1e-7);
    }
    assert!(still.skill().is_nan());
    assert_eq!(two_decimals(still.skill()), "–");
}

#[test]
fn gaussian_crps_known_values() {
    // At the mean: σ (2φ(0) − 1/√π) = σ (√2 − 1)/√π.
    let want = (2f64.sqrt() - 1.0) / std::f64::consts::PI.sqrt();
    assert!((gaussian_crps(0.0, 1.0, 0.0) - want).abs() < 1e-7);
    assert!((gaussian_crps(3.0, 2.0, 3.0) - 2.0 * want).abs() < 1e-7);
    // One σ off: 1 (2Φ(1) − 1) + 2φ(1) − 1/√π = 0.682689 + 0.483941 − 0.564190.
    let want = 0.682_689_49 + 2.0 * 0.241_970_72 - 0.564_189_58;
    assert!((gaussian_crps(0.0, 1.0, 1.0) - want).abs() < 1e-6);
    // σ = 0 is the absolute error; far off, CRPS → |e| − σ/√π.
    assert_eq!(gaussian_crps(1.0, 0.0, -2.0), 3.0);
    let far = gaussian_crps(0.0, 1.0, 30.0);
    assert!((far - (30.0 - 1.0 / std::f64::consts::PI.sqrt())).abs() < 1e-6);
    assert!((erf(0.5) - 0.520_499_88).abs() < 2e-7);
    assert!((erf(-1.5) + 0.966_105_15).abs() < 2e-7);
}

#[test]
fn the_scale_is_smoothed_over_the_leads_without_bending_its_trend() {
    // A straight trend passes unchanged, at the ends too.
    let line: Vec<f64> = (0..20).map(|i| 1.0 + 0.1 * i as f64).collect();
    let s = smooth_over_leads(std::slice::from_ref(&line), 4);
    for (a, b) in s[0].iter().zip(&line) {
        assert!((a - b).abs() < 1e-12, "{a} against {b}");
    }
    // A spike of one lead is spread over its window: a ninth of it stays at its lead.
    let mut spiky = vec![2.0; 21];
    spiky[10] = 2.9;
    let s = smooth_over_leads(&[spiky], 4);
    assert!((s[0][10] - 2.1).abs() < 1e-12, "{}", s[0][10]);
    assert!((s[0][0] - 2.0).abs() < 1e-12);
    // Nothing to smooth with a window of one lead.
    assert_eq!(
        smooth_over_leads(&[vec![3.0, 1.0]], 0),
        vec![vec![3.0, 1.0]]
    );
}

#[test]
fn calibration_scales_by_quantile_or_rms() {
    // 19 errors |z| = 1..19 (both signs) and one of 100: the ⌈21 · 0.95⌉ = 20th smallest
    // |z| is 100 → scale 50; RMS is sqrt((Σ k², k = 1..19, + 100²) / 20).
    let mut zs: Vec<f64> = (1..=19)
        .map(|k| if k % 2 == 0 { k as f64 } else { -(k as f64) })
        .collect();
    zs.push(100.0);
    let z = vec![vec![zs.clone(), vec![]]];
    let q = fit_calibration(&z, CalibrationMethod::ConformalQ95);
    assert_eq!(q, vec![vec![50.0, 1.0]]);
    let r = fit_calibration(&z, CalibrationMethod::Rms);
    let want = ((2470.0 + 10_000.0) / 20.0f64).sqrt();
    assert!((r[0][0] - want).abs() < 1e-12);
    // With 39 values 1..=39 the 38th smallest, 38, gives 19.
    let z = vec![vec![(1..=39).map(f64::from).collect::<Vec<f64>>()]];
    assert_eq!(
        fit_calibration(&z, CalibrationMethod::ConformalQ95),
        vec![vec![19.0]]
    );
}
