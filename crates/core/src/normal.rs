//! The standard normal distribution's special functions, one implementation for every user:
//! the error function (the horizon's CRPS: `libm`'s, within about an ulp) and the inverse
//! Mills ratio (the radar inversion's censored fit), on Numerical Recipes' `erfcc` Chebyshev fit
//! (fractional error below 1.2e-7 everywhere), whose terms let it cancel `exp(−z²)` where
//! `Φ` itself underflows. Owns no statistics of its own.

/// `erfc(z) = t·exp(−z² − 1.26551223 + q)` for `z ≥ 0`, with `t = 1/(1 + z/2)`: returns
/// `(t, q)`, so a caller can cancel the `exp(−z²)` instead of underflowing.
fn erfcc_terms(z: f64) -> (f64, f64) {
    let t = 1.0 / (1.0 + 0.5 * z);
    let q = t
        * (1.000_023_68
            + t * (0.374_091_96
                + t * (0.096_784_18
                    + t * (-0.186_288_06
                        + t * (0.278_868_07
                            + t * (-1.135_203_98
                                + t * (1.488_515_87 + t * (-0.822_152_23 + t * 0.170_872_77))))))));
    (t, q)
}

/// The error function (`libm::erf`).
pub fn erf(x: f64) -> f64 {
    libm::erf(x)
}

/// `φ(a) / Φ(a)` for the standard normal, stable for large negative `a` (where it tends to
/// `−a`): `Φ(a) = erfc(−a/√2)/2`, whose `exp(−a²/2)` cancels against `φ`'s for `a ≤ 0`, so
/// nothing underflows.
pub fn inverse_mills(a: f64) -> f64 {
    let sqrt_2pi = (2.0 * std::f64::consts::PI).sqrt();
    let z = -a / std::f64::consts::SQRT_2;
    let (t, q) = erfcc_terms(z.abs());
    let p = -1.265_512_23 + q;
    if z >= 0.0 {
        // Φ(a) = t·exp(−a²/2 + p)/2, φ(a) = exp(−a²/2)/√(2π).
        2.0 / (sqrt_2pi * t * p.exp())
    } else {
        let cdf = 1.0 - 0.5 * t * (p - z * z).exp();
        (-0.5 * a * a).exp() / sqrt_2pi / cdf
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_inverse_mills_ratio_matches_the_normal_distribution() {
        // φ(a)/Φ(a): 0 → √(2/π); −10 → 10.0981; 3 → 0.0044378 (Python math.erfc); −40 →
        // 40.025 (the asymptote −a + 1/(−a), where Φ itself underflows).
        let cases = [
            (0.0, 0.797_884_56),
            (-10.0, 10.098_093),
            (3.0, 0.004_437_8),
            (-40.0, 40.025),
        ];
        for (a, want) in cases {
            let got = inverse_mills(a);
            assert!(
                (got - want).abs() <= 1e-4 * want.max(1.0),
                "a = {a}: {got} vs {want}"
            );
        }
    }
}
