//! Linear dispersion: the wavenumber `k` of a regular wave of angular frequency `ω`, in deep
//! water (`ω² = g k`) or at finite depth (`ω² = g k tanh(k h)`).
//!
//! Owns only the relation; which rule a sea uses is its [`Depth`].

use super::{Depth, G};

/// Wavenumber `k` (rad/m) of angular frequency `omega` (rad/s) under the `depth` rule.
///
/// Deep water is the closed form `k = ω²/g`. Finite depth solves `ω² = g k tanh(k h)` by a
/// Newton iteration on `x tanh x = ω² h / g` (`x = k h`), started from Guo's (2002) explicit
/// approximation and safeguarded by a bracket, so it converges for every `ω > 0`, `h > 0`
/// (to about 1e-15 relative in 2–4 steps).
///
/// `omega = 0` gives `k = 0`. Invalid input (negative or non-finite `omega`, non-positive or
/// non-finite `h`) gives NaN; it never panics. [`WaveField::validate`](super::WaveField::validate)
/// and [`SeaConfig`](super::SeaConfig) reject such values with a named error before they get here.
pub fn wavenumber(omega: f64, depth: Depth) -> f64 {
    if !omega.is_finite() || omega < 0.0 {
        return f64::NAN;
    }
    match depth {
        Depth::Deep => omega * omega / G,
        Depth::Finite { h } => {
            if !h.is_finite() || h <= 0.0 {
                return f64::NAN;
            }
            if omega == 0.0 {
                return 0.0;
            }
            solve_kh(omega * omega * h / G) / h
        }
    }
}

/// Angular frequency `ω` (rad/s) of wavenumber `k` (rad/m) under the `depth` rule: the inverse
/// of [`wavenumber`]. NaN for invalid input.
pub fn angular_frequency(k: f64, depth: Depth) -> f64 {
    if !k.is_finite() || k < 0.0 {
        return f64::NAN;
    }
    match depth {
        Depth::Deep => (G * k).sqrt(),
        Depth::Finite { h } => {
            if !h.is_finite() || h <= 0.0 {
                return f64::NAN;
            }
            (G * k * (k * h).tanh()).sqrt()
        }
    }
}

/// Solves `x tanh x = y` for `x > 0`, given `y > 0`.
fn solve_kh(y: f64) -> f64 {
    let residual = |x: f64| x * x.tanh() - y;
    // x tanh x ≤ x² and ≤ x, so the root is ≥ max(y, √y); at x = y + √y the residual is ≥ 0
    // (x tanh x ≥ x²/(1 + x) for x ≥ 0); grow the upper end anyway in case of rounding.
    let mut lo = y.max(y.sqrt());
    let mut hi = y + y.sqrt();
    while residual(hi) < 0.0 {
        hi *= 2.0;
    }
    // Guo (2002), J. Hydraul. Res. 40(4): k h ≈ y (1 − exp(−y^(5/4)))^(−2/5), within 0.75 %.
    let mut x = y * (1.0 - (-y.powf(1.25)).exp()).powf(-0.4);
    if !(x > lo && x < hi) {
        x = 0.5 * (lo + hi);
    }
    for _ in 0..100 {
        let t = x.tanh();
        let f = x * t - y;
        if f == 0.0 {
            return x;
        }
        if f < 0.0 {
            lo = x;
        } else {
            hi = x;
        }
        let slope = t + x * (1.0 - t * t);
        let mut next = x - f / slope;
        if !(next > lo && next < hi) {
            next = 0.5 * (lo + hi);
        }
        if (next - x).abs() <= 1e-15 * x {
            return next;
        }
        x = next;
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Residual of the finite-depth relation, relative to ω².
    fn relative_residual(omega: f64, k: f64, h: f64) -> f64 {
        (G * k * (k * h).tanh() - omega * omega).abs() / (omega * omega)
    }

    #[test]
    fn deep_water_is_omega_squared_over_g() {
        // Closed form k = ω²/g; ω = 2π/15 s gives λ = g T²/2π = 351.3 m.
        let omega = 2.0 * std::f64::consts::PI / 15.0;
        let k = wavenumber(omega, Depth::Deep);
        let lambda = 2.0 * std::f64::consts::PI / k;
        assert!((lambda - G * 225.0 / (2.0 * std::f64::consts::PI)).abs() < 1e-9);
        assert!((angular_frequency(k, Depth::Deep) - omega).abs() < 1e-15);
    }

    #[test]
    fn finite_depth_satisfies_dispersion_relation_everywhere() {
        // ω² = g k tanh(k h) to 1e-13 relative, from very shallow (kh ~ 1e-4) to very deep
        // (kh ~ 1e4), including the regime where Newton's start matters most (kh ~ 1).
        let mut worst: f64 = 0.0;
        for &h in &[0.5, 5.0, 20.0, 100.0, 1000.0, 5000.0] {
            for i in 0..400 {
                let omega = 1e-3 * 1.03_f64.powi(i);
                let k = wavenumber(omega, Depth::Finite { h });
                assert!(k.is_finite() && k > 0.0, "h {h}, omega {omega}: k {k}");
                worst = worst.max(relative_residual(omega, k, h));
            }
        }
        println!("finite depth: worst |g k tanh(kh) − ω²|/ω² = {worst:.2e}");
        assert!(worst < 1e-13, "worst relative residual {worst:e}");
    }

    #[test]
    fn finite_depth_tends_to_the_deep_and_shallow_limits() {
        // Deep limit: kh ≫ 1 → k = ω²/g (tanh(kh) = 1 to machine precision at kh > 20).
        let omega = 1.0;
        let k_deep = omega * omega / G;
        let k = wavenumber(omega, Depth::Finite { h: 1000.0 });
        assert!(
            (k - k_deep).abs() / k_deep < 1e-14,
            "deep limit: {k} vs {k_deep}"
        );
        // Shallow limit: kh ≪ 1 → ω = k √(g h); first correction is (kh)²/6 in k.
        let h = 1.0;
        let omega = 0.001;
        let k = wavenumber(omega, Depth::Finite { h });
        let k_shallow = omega / (G * h).sqrt();
        assert!(k * h < 1e-3);
        assert!(
            (k - k_shallow).abs() / k_shallow < 1e-6,
            "shallow: {k} vs {k_shallow}"
        );
        // Round trip through the inverse.
        for &omega in &[0.05, 0.4, 1.3, 4.0] {
            let d = Depth::Finite { h: 30.0 };
            let back = angular_frequency(wavenumber(omega, d), d);
            assert!((back - omega).abs() / omega < 1e-14);
        }
    }

    #[test]
    fn invalid_input_gives_nan_not_panic() {
        assert!(wavenumber(-1.0, Depth::Deep).is_nan());
        assert!(wavenumber(f64::NAN, Depth::Deep).is_nan());
        assert!(wavenumber(1.0, Depth::Finite { h: 0.0 }).is_nan());
        assert!(wavenumber(1.0, Depth::Finite { h: f64::INFINITY }).is_nan());
        assert_eq!(wavenumber(0.0, Depth::Finite { h: 10.0 }), 0.0);
        assert!(angular_frequency(-1.0, Depth::Deep).is_nan());
    }
}
