//! Wave spectra `S(ω)` (m²·s/rad, one-sided, ω in rad/s): the two-parameter Bretschneider of
//! the paper and JONSWAP, their moments and the frequency band that holds most of their energy.
//!
//! Owns the spectral shapes only; cutting a spectrum into components is [`super::realise`]'s.

use std::f64::consts::PI;
use std::sync::OnceLock;

use super::WavesError;

/// A unidirectional (frequency) wave spectrum.
///
/// TOML, as a table with a `kind` key:
///
/// ```toml
/// spectrum = { kind = "bretschneider", hs = 7.5, tp = 15.0 }
/// spectrum = { kind = "jonswap", hs = 7.5, tp = 15.0, gamma = 3.3 }
/// ```
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Spectrum {
    /// The paper's two-parameter Bretschneider (the Pierson–Moskowitz form in Hs, Tp):
    /// `S(ω) = (1.25/4) (ωp⁴/ω⁵) Hs² exp(−1.25 (ωp/ω)⁴)`, `ωp = 2π/Tp`.
    Bretschneider {
        /// Significant wave height `Hs` (m), > 0.
        hs: f64,
        /// Peak period `Tp` (s), > 0.
        tp: f64,
    },
    /// JONSWAP: the Bretschneider shape times the peak enhancement `γ^r`,
    /// `r = exp(−(ω − ωp)² / (2 σ² ωp²))`, `σ = 0.07` for `ω ≤ ωp` and `0.09` above
    /// (Hasselmann et al. 1973; DNV-RP-C205 §3.5.5), scaled by a normalising factor `C(γ)`
    /// computed by quadrature so that `4 √m0 = Hs` exactly (to quadrature accuracy), instead of
    /// the approximation `1 − 0.287 ln γ`. With `γ = 1` it is the Bretschneider spectrum.
    Jonswap {
        /// Significant wave height `Hs` (m), > 0.
        hs: f64,
        /// Peak period `Tp` (s), > 0.
        tp: f64,
        /// Peak enhancement factor `γ` (-), in [1, 20]; default 3.3 (the JONSWAP mean).
        #[serde(default = "default_gamma")]
        gamma: f64,
    },
}

fn default_gamma() -> f64 {
    3.3
}

/// Largest accepted peak enhancement factor.
const GAMMA_MAX: f64 = 20.0;

impl Spectrum {
    /// The spectrum's name as in its TOML `kind`.
    pub fn kind(&self) -> &'static str {
        match self {
            Spectrum::Bretschneider { .. } => "bretschneider",
            Spectrum::Jonswap { .. } => "jonswap",
        }
    }

    /// Significant wave height `Hs` (m).
    pub fn hs(&self) -> f64 {
        match *self {
            Spectrum::Bretschneider { hs, .. } | Spectrum::Jonswap { hs, .. } => hs,
        }
    }

    /// Peak period `Tp` (s).
    pub fn tp(&self) -> f64 {
        match *self {
            Spectrum::Bretschneider { tp, .. } | Spectrum::Jonswap { tp, .. } => tp,
        }
    }

    /// Peak angular frequency `ωp = 2π/Tp` (rad/s).
    pub fn omega_peak(&self) -> f64 {
        2.0 * PI / self.tp()
    }

    /// Checks the parameters: `hs`, `tp` finite and > 0, `gamma` finite in [1, 20].
    pub fn validate(&self) -> Result<(), WavesError> {
        let err = |key: &'static str, reason: String| WavesError::Spectrum {
            kind: self.kind(),
            key,
            reason,
        };
        let hs = self.hs();
        if !(hs.is_finite() && hs > 0.0) {
            return Err(err("hs", format!("must be finite and > 0 m, got {hs}")));
        }
        let tp = self.tp();
        if !(tp.is_finite() && tp > 0.0) {
            return Err(err("tp", format!("must be finite and > 0 s, got {tp}")));
        }
        if let Spectrum::Jonswap { gamma, .. } = *self
            && !(gamma.is_finite() && (1.0..=GAMMA_MAX).contains(&gamma))
        {
            return Err(err(
                "gamma",
                format!("must be finite and in [1, {GAMMA_MAX}], got {gamma}"),
            ));
        }
        Ok(())
    }

    /// Spectral density `S(ω)` (m²·s/rad) at angular frequency `omega` (rad/s); 0 for `ω ≤ 0`.
    ///
    /// For JONSWAP each call computes the normalising factor (about a thousand evaluations);
    /// use [`Spectrum::densities`] for many frequencies.
    pub fn density(&self, omega: f64) -> f64 {
        self.shape().density(omega)
    }

    /// `S(ω)` at each of `omegas` (rad/s), computing the JONSWAP normalisation once.
    pub fn densities(&self, omegas: &[f64]) -> Vec<f64> {
        let shape = self.shape();
        omegas.iter().map(|&w| shape.density(w)).collect()
    }

    /// Spectral density per hertz, `S_f(f) = 2π S(2π f)` (m²/Hz), at frequency `f_hz` (Hz): the
    /// unit of MHKiT and most tables.
    pub fn density_hz(&self, f_hz: f64) -> f64 {
        2.0 * PI * self.density(2.0 * PI * f_hz)
    }

    /// Spectral moment `m_n = ∫₀^∞ ωⁿ S(ω) dω` (m²·(rad/s)ⁿ), for `n` in 0..=3 (the ω⁻⁵ tail
    /// makes `m4` diverge), by Gauss–Legendre quadrature in `s = (ωp/ω)⁴`, where the
    /// Bretschneider integrand becomes `(1.25/16) Hs² e^(−1.25 s) ωⁿ` (smooth, exponentially
    /// decaying); relative accuracy about 1e-13 for `m0`. NaN for other `n`.
    pub fn moment(&self, n: i32) -> f64 {
        if !(0..=3).contains(&n) {
            return f64::NAN;
        }
        let shape = self.shape();
        shape.integrate_s(0.0, S_MAX, |w| w.powi(n))
    }

    /// Zeroth moment `m0 = ∫ S dω` (m²), the variance of the elevation; `Hs = 4 √m0`.
    pub fn m0(&self) -> f64 {
        self.moment(0)
    }

    /// The variance `∫ S dω` (m²) the band `[lo, hi]` holds (rad/s, `0 < lo < hi`), by the same
    /// quadrature as [`Spectrum::moment`].
    pub fn m0_between(&self, lo: f64, hi: f64) -> f64 {
        let wp = self.omega_peak();
        let s = |w: f64| (wp / w).powi(4);
        self.shape().integrate_s(s(hi), s(lo).min(S_MAX), |_| 1.0)
    }

    /// The band `[ω_lo, ω_hi]` (rad/s) that holds the central `fraction` of `m0`, leaving
    /// `(1 − fraction)/2` of it below `ω_lo` and as much above `ω_hi`. `fraction` in (0, 1).
    ///
    /// For Bretschneider this is the closed form `ω = ωp (1.25 / −ln F)^(1/4)` with `F` the
    /// fraction of `m0` below `ω`; found here by bisection for any shape.
    pub fn band(&self, fraction: f64) -> (f64, f64) {
        let tail = 0.5 * (1.0 - fraction);
        let shape = self.shape();
        // Energy above ω is the integral over s in [0, s(ω)]: tabulate it at the panel edges,
        // then bisect inside the one panel that holds the target.
        let edges = panel_edges();
        let mut cumulative = Vec::with_capacity(edges.len());
        let mut sum = 0.0;
        cumulative.push(0.0);
        for pair in edges.windows(2) {
            sum += shape.integrate_s(pair[0], pair[1], |_| 1.0);
            cumulative.push(sum);
        }
        let total = sum;
        let s_of_fraction = |target: f64| {
            let goal = target * total;
            let j = cumulative
                .iter()
                .rposition(|&c| c <= goal)
                .unwrap_or(0)
                .min(edges.len() - 2);
            let (mut lo, mut hi) = (edges[j], edges[j + 1]);
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if cumulative[j] + shape.integrate_s(edges[j], mid, |_| 1.0) < goal {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            0.5 * (lo + hi)
        };
        let wp = self.omega_peak();
        let omega_of_s = |s: f64| wp * s.powf(-0.25);
        (
            omega_of_s(s_of_fraction(1.0 - tail)),
            omega_of_s(s_of_fraction(tail)),
        )
    }

    fn shape(&self) -> Shape {
        let wp = self.omega_peak();
        let gamma = match *self {
            Spectrum::Bretschneider { .. } => 1.0,
            Spectrum::Jonswap { gamma, .. } => gamma,
        };
        let mut shape = Shape {
            hs: self.hs(),
            wp,
            gamma,
            norm: 1.0,
        };
        if gamma != 1.0 {
            // C(γ) = ∫ S_PM dω / ∫ S_PM γ^r dω, both by the same quadrature, so γ = 1 gives 1.
            let pm = Shape {
                gamma: 1.0,
                ..shape
            };
            let unit = |_: f64| 1.0;
            shape.norm = pm.integrate_s(0.0, S_MAX, unit) / shape.integrate_s(0.0, S_MAX, unit);
        }
        shape
    }
}

/// Upper end of the quadrature in `s = (ωp/ω)⁴`: `e^(−1.25 · 64) ≈ 2e-35` of the peak.
const S_MAX: f64 = 64.0;

/// A spectrum ready to evaluate: Bretschneider × `γ^r` × `norm`.
#[derive(Debug, Clone, Copy)]
struct Shape {
    hs: f64,
    wp: f64,
    gamma: f64,
    norm: f64,
}

impl Shape {
    fn density(&self, omega: f64) -> f64 {
        if omega.is_nan() {
            return f64::NAN;
        }
        if omega <= 0.0 {
            return 0.0;
        }
        let ratio = self.wp / omega;
        let ratio4 = ratio.powi(4);
        let pm = 1.25 / 4.0 * ratio4 / omega * self.hs * self.hs * (-1.25 * ratio4).exp();
        if self.gamma == 1.0 {
            return pm;
        }
        let sigma = if omega <= self.wp { 0.07 } else { 0.09 };
        let x = (omega - self.wp) / (sigma * self.wp);
        let r = (-0.5 * x * x).exp();
        self.norm * pm * self.gamma.powf(r)
    }

    /// `∫ S(ω) f(ω) dω` over the ω range that `s = (ωp/ω)⁴ ∈ [a, b]` maps to, by 16-point
    /// Gauss–Legendre on panels that are fine near `s = 0` (ω → ∞, where ωⁿ weights grow) and
    /// near the peak `s = 1` (a panel edge, where JONSWAP's σ switches).
    fn integrate_s(&self, a: f64, b: f64, f: impl Fn(f64) -> f64) -> f64 {
        let (nodes, weights) = gauss_legendre_16();
        let mut sum = 0.0;
        let edges = panel_edges();
        for pair in edges.windows(2) {
            let lo = pair[0].max(a);
            let hi = pair[1].min(b);
            if hi <= lo {
                continue;
            }
            let half = 0.5 * (hi - lo);
            let mid = 0.5 * (hi + lo);
            for (x, wt) in nodes.iter().zip(weights) {
                let s = mid + half * x;
                let omega = self.wp * s.powf(-0.25);
                // |dω/ds| = (ωp/4) s^(−5/4)
                let jac = 0.25 * self.wp * s.powf(-1.25);
                sum += wt * half * self.density(omega) * f(omega) * jac;
            }
        }
        sum
    }
}

/// Panel edges in `s` on [0, S_MAX].
fn panel_edges() -> &'static [f64] {
    static EDGES: OnceLock<Vec<f64>> = OnceLock::new();
    EDGES.get_or_init(|| {
        let mut e = vec![0.0];
        // Geometric towards s = 0 (ω → ∞): 4^-40 … 4^-1, so the weak singularity s^(−n/4) of
        // the ωⁿ weight is integrated panel by panel; the part below 4^-40 is < 1e-6 of m3.
        e.extend((1..=40).rev().map(|p| 0.25_f64.powi(p)));
        // Fine around the peak: 0.25 … 4 in steps of 1/16 (includes s = 1).
        e.extend((5..=64).map(|i| f64::from(i) / 16.0));
        // Coarser in the exponential tail (low ω).
        e.extend((9..=32).map(|i| f64::from(i) * 0.5));
        e.extend((9..=S_MAX as i32 / 2).map(|i| f64::from(i) * 2.0));
        e
    })
}

/// Nodes and weights of the 16-point Gauss–Legendre rule on [−1, 1], by Newton's method on the
/// Legendre polynomial (Numerical Recipes `gauleg`).
fn gauss_legendre_16() -> (&'static [f64], &'static [f64]) {
    static RULE: OnceLock<(Vec<f64>, Vec<f64>)> = OnceLock::new();
    let (x, w) = RULE.get_or_init(|| {
        const N: usize = 16;
        let mut x = vec![0.0; N];
        let mut w = vec![0.0; N];
        for i in 0..N / 2 {
            let mut z = (PI * (i as f64 + 0.75) / (N as f64 + 0.5)).cos();
            let mut dp = 0.0;
            for _ in 0..100 {
                let (mut p1, mut p2) = (1.0, 0.0);
                for j in 0..N {
                    let p3 = p2;
                    p2 = p1;
                    p1 = ((2 * j + 1) as f64 * z * p2 - j as f64 * p3) / (j + 1) as f64;
                }
                dp = N as f64 * (z * p1 - p2) / (z * z - 1.0);
                let z1 = z;
                z = z1 - p1 / dp;
                if (z - z1).abs() < 1e-16 {
                    break;
                }
            }
            x[i] = -z;
            x[N - 1 - i] = z;
            w[i] = 2.0 / ((1.0 - z * z) * dp * dp);
            w[N - 1 - i] = w[i];
        }
        (x, w)
    });
    (x, w)
}

#[cfg(test)]
mod tests {
    use super::*;

    const SS7: Spectrum = Spectrum::Bretschneider { hs: 7.5, tp: 15.0 };

    #[test]
    fn bretschneider_is_the_papers_formula_and_matches_paper_md_values() {
        // PAPER.md: MHKiT 1.1.2 pierson_moskowitz_spectrum(f, Tp 15, Hs 7.5) in m²/Hz, which
        // equals the paper's S(ω)·2π, gives these at f = 0.05, 0.0667, 0.1, 0.2 Hz (printed to
        // 8 significant figures, so 1e-6 relative).
        for (f, expected) in [
            (0.05, 21.380911),
            (0.0667, 75.543068),
            (0.1, 27.125285),
            (0.2, 1.068453),
        ] {
            let got = SS7.density_hz(f);
            assert!(
                (got - expected).abs() / expected < 1e-6,
                "f {f} Hz: {got} vs {expected}"
            );
        }
    }

    #[test]
    fn four_sqrt_m0_is_hs() {
        // Closed form for the Bretschneider shape: m0 = Hs²/16 (∫ A ω⁻⁵ e^(−Bω⁻⁴) dω = A/4B).
        // Issue tolerance 0.5 %; the quadrature does far better.
        for spectrum in [
            SS7,
            Spectrum::Bretschneider { hs: 2.0, tp: 6.0 },
            Spectrum::Jonswap {
                hs: 7.5,
                tp: 15.0,
                gamma: 3.3,
            },
            Spectrum::Jonswap {
                hs: 3.0,
                tp: 9.0,
                gamma: 7.0,
            },
            Spectrum::Jonswap {
                hs: 3.0,
                tp: 9.0,
                gamma: 1.0,
            },
        ] {
            let hs4 = 4.0 * spectrum.m0().sqrt();
            let rel = (hs4 - spectrum.hs()).abs() / spectrum.hs();
            println!("{spectrum:?}: |4√m0 − Hs|/Hs = {rel:.2e}");
            assert!(rel < 5e-3, "{spectrum:?}: 4√m0 = {hs4}");
            assert!(rel < 1e-10, "{spectrum:?}: 4√m0 = {hs4}, rel {rel:e}");
        }
    }

    #[test]
    fn jonswap_m0_by_an_independent_quadrature() {
        // m0() of JONSWAP is Hs²/16 by construction of C(γ) with the same quadrature, so check
        // it with another: the trapezoidal rule in ω on [0.2 ωp, 30 ωp] (below, S < 1e-200 of
        // the peak) plus the closed-form tail above 30 ωp, where γ^r = 1 to machine precision
        // and C·S_PM integrates to C (Hs²/16) (1 − exp(−1.25/30⁴)). Issue: 4√m0 = Hs within
        // 0.5 %.
        for (hs, tp, gamma) in [(7.5, 15.0, 3.3), (3.0, 9.0, 7.0), (2.0, 6.0, 20.0)] {
            let j = Spectrum::Jonswap { hs, tp, gamma };
            let wp = j.omega_peak();
            let (a, b, n) = (0.2 * wp, 30.0 * wp, 400_000);
            let h = (b - a) / f64::from(n);
            let omegas: Vec<f64> = (0..=n).map(|i| a + f64::from(i) * h).collect();
            let s = j.densities(&omegas);
            let trap = h * (s.iter().sum::<f64>() - 0.5 * (s[0] + s[s.len() - 1]));
            let c = j.density(wp) / (Spectrum::Bretschneider { hs, tp }.density(wp) * gamma);
            let tail = c * hs * hs / 16.0 * (1.0 - (-1.25 / 30.0_f64.powi(4)).exp());
            let hs4 = 4.0 * (trap + tail).sqrt();
            let rel = (hs4 - hs).abs() / hs;
            println!("JONSWAP γ {gamma}: independent 4√m0 vs Hs: rel {rel:.2e}");
            assert!(rel < 5e-3, "γ {gamma}: 4√m0 = {hs4}");
            assert!(rel < 1e-6, "γ {gamma}: 4√m0 = {hs4}, rel {rel:e}");
        }
    }

    #[test]
    fn moments_match_closed_forms() {
        // Bretschneider/PM: m_n = (Hs²/16) ωpⁿ (1.25)^(n/4) Γ(1 − n/4)  (substitute s = (ωp/ω)⁴).
        // Γ(3/4) = 1.2254167024651776, Γ(1/2) = √π, Γ(1/4) = 3.6256099082219083.
        let wp = SS7.omega_peak();
        let m0 = 7.5_f64.powi(2) / 16.0;
        let gammas = [1.0, 1.225_416_702_465_178, PI.sqrt(), 3.625_609_908_221_908];
        for (n, g) in gammas.iter().enumerate() {
            let expected = m0 * wp.powi(n as i32) * 1.25_f64.powf(n as f64 / 4.0) * g;
            let got = SS7.moment(n as i32);
            let tol = if n == 3 { 1e-3 } else { 1e-7 };
            assert!(
                (got - expected).abs() / expected < tol,
                "m{n}: {got} vs {expected}"
            );
        }
        assert!(SS7.moment(4).is_nan());
    }

    #[test]
    fn jonswap_with_gamma_one_is_bretschneider() {
        // Closed-form property: γ^r = 1 when γ = 1, and the normalisation is then exactly 1.
        let j = Spectrum::Jonswap {
            hs: 7.5,
            tp: 15.0,
            gamma: 1.0,
        };
        for i in 1..200 {
            let w = 0.01 * f64::from(i);
            assert_eq!(j.density(w), SS7.density(w), "ω {w}");
        }
    }

    #[test]
    fn jonswap_peak_is_enhanced_by_gamma_times_norm() {
        // At ω = ωp, r = 1, so S_J(ωp) / S_PM(ωp) = C(γ) γ; and C(γ) is close to DNV-RP-C205's
        // approximation 1 − 0.287 ln γ (stated there to be accurate within a few per cent).
        let gamma = 3.3;
        let j = Spectrum::Jonswap {
            hs: 7.5,
            tp: 15.0,
            gamma,
        };
        let wp = j.omega_peak();
        let c = j.density(wp) / (SS7.density(wp) * gamma);
        let goda = 1.0 - 0.287 * gamma.ln();
        assert!(
            (c - goda).abs() / goda < 0.03,
            "C(3.3) = {c}, approximation {goda}"
        );
    }

    #[test]
    fn peak_sits_at_tp() {
        // dS/dω = 0 at ωp for both shapes. Golden-section search for the maximum.
        for spectrum in [
            SS7,
            Spectrum::Bretschneider { hs: 1.0, tp: 5.0 },
            Spectrum::Jonswap {
                hs: 7.5,
                tp: 15.0,
                gamma: 3.3,
            },
        ] {
            let wp = spectrum.omega_peak();
            let (mut a, mut b) = (0.5 * wp, 2.0 * wp);
            let phi = 0.5 * (5.0_f64.sqrt() - 1.0);
            for _ in 0..200 {
                let c = b - phi * (b - a);
                let d = a + phi * (b - a);
                if spectrum.density(c) > spectrum.density(d) {
                    b = d;
                } else {
                    a = c;
                }
            }
            let peak = 0.5 * (a + b);
            let tp = 2.0 * PI / peak;
            println!("{spectrum:?}: peak period {tp:.9} s");
            assert!(
                (tp - spectrum.tp()).abs() / spectrum.tp() < 1e-6,
                "{spectrum:?}: peak period {tp}"
            );
        }
    }

    #[test]
    fn band_matches_closed_form_for_bretschneider() {
        // Fraction of m0 below ω is F(ω) = exp(−1.25 (ωp/ω)⁴), so ω(F) = ωp (1.25/−ln F)^(1/4).
        let (lo, hi) = SS7.band(0.995);
        let wp = SS7.omega_peak();
        let lo_exact = wp * (1.25 / -(0.0025_f64.ln())).powf(0.25);
        let hi_exact = wp * (1.25 / -(0.9975_f64.ln())).powf(0.25);
        assert!(
            (lo - lo_exact).abs() / lo_exact < 1e-9,
            "{lo} vs {lo_exact}"
        );
        assert!(
            (hi - hi_exact).abs() / hi_exact < 1e-9,
            "{hi} vs {hi_exact}"
        );
    }

    #[test]
    fn a_band_holds_its_share_of_m0() {
        // Bretschneider's energy below ω is m0 · exp(−1.25 (ωp/ω)⁴), in closed form.
        let wp = SS7.omega_peak();
        let below = |w: f64| SS7.m0() * (-1.25 * (wp / w).powi(4)).exp();
        for (lo, hi) in [(0.3, 0.5), (0.4, 2.0), (0.6, 1.1)] {
            let got = SS7.m0_between(lo, hi);
            let want = below(hi) - below(lo);
            assert!(
                (got / want - 1.0).abs() < 1e-9,
                "[{lo}, {hi}]: {got} vs {want}"
            );
        }
        let jonswap = Spectrum::Jonswap {
            hs: 7.5,
            tp: 15.0,
            gamma: 3.3,
        };
        let (lo, hi) = jonswap.band(0.995);
        let share = jonswap.m0_between(lo, hi) / jonswap.m0();
        assert!((share - 0.995).abs() < 1e-9, "{share}");
    }

    #[test]
    fn validation_names_the_bad_key() {
        let bad = Spectrum::Jonswap {
            hs: 1.0,
            tp: 8.0,
            gamma: 0.5,
        };
        let msg = bad.validate().unwrap_err().to_string();
        assert!(msg.contains("jonswap") && msg.contains("gamma"), "{msg}");
        let bad = Spectrum::Bretschneider {
            hs: f64::NAN,
            tp: 8.0,
        };
        assert!(bad.validate().unwrap_err().to_string().contains("hs"));
        let bad = Spectrum::Bretschneider { hs: 1.0, tp: -8.0 };
        assert!(bad.validate().unwrap_err().to_string().contains("tp"));
        assert!(SS7.validate().is_ok());
    }

    #[test]
    fn toml_form() {
        #[derive(serde::Deserialize)]
        struct Wrap {
            spectrum: Spectrum,
        }
        let w: Wrap = toml::from_str("spectrum = { kind = \"jonswap\", hs = 2.0, tp = 8.0 }")
            .expect("valid TOML");
        assert_eq!(
            w.spectrum,
            Spectrum::Jonswap {
                hs: 2.0,
                tp: 8.0,
                gamma: 3.3
            }
        );
        let err = toml::from_str::<Wrap>(
            "spectrum = { kind = \"bretschneider\", hs = 2.0, tp = 8.0, gamma = 2.0 }",
        );
        assert!(err.is_err(), "unknown key must be rejected");
    }
}
