//! What a heave–pitch–roll buoy would report of a field: the significant wave height, the
//! peak period, the mean direction and the directional spread, estimated from the elevation and
//! the two surface slopes at one point (Longuet-Higgins, Cartwright & Smith 1963; the first-order
//! Fourier coefficients of the directional distribution as NDBC computes them, Kuik, van Vledder
//! & Holthuijsen 1988).
//!
//! This is the independent check of the short-crested sea the simulator realises
//! (`shipcast validate --sea`): it reads the field only through [`WaveField::elevation_series`]
//! (the path the probes and the hull see), estimates spectra by Welch's method, and compares
//! with what the [`SeaConfig`] asked for, not with the components' drawn directions.
//!
//! For a component travelling toward `θ` the slopes are `η_x = k cos θ · H[η]` and
//! `η_y = k sin θ · H[η]`, with `H` the quarter-period shift, so the quadrature spectra of
//! elevation and slopes carry `cos θ` and `sin θ` weighted by `k`. Summed over the band,
//! `a₁ = Σ Q₁₂ / Σ √(C₁₁ (C₂₂ + C₃₃))` and `b₁` alike are the `E·k`-weighted means of `cos θ`
//! and `sin θ` — unbiased at every frequency count, where the per-bin ratio of a single-direction
//! field (a few components per bin) is biased toward a long-crested 1. For `cos²ˢ(Δθ/2)`
//! spreading `r₁ = √(a₁² + b₁²) = s/(s + 1)` and the circular spread `σ₁ = √(2 (1 − r₁))`.

use std::f64::consts::TAU;

use rustfft::FftPlanner;
use rustfft::num_complex::Complex64;

use super::{SeaConfig, Spreading, WaveField, heading};

/// Half the distance over which the slopes are taken by central differences (m): the relative
/// error is `(k δ)² / 6`, 2e-3 at ω = 2 rad/s (k = 0.41 rad/m), far less in the energetic band.
const SLOPE_HALF_STEP: f64 = 0.25;

/// The record a buoy at one point takes: elevation and slopes every `dt`.
#[derive(Debug, Clone)]
pub struct Record {
    pub dt: f64,
    pub eta: Vec<f64>,
    pub slope_x: Vec<f64>,
    pub slope_y: Vec<f64>,
}

/// The record of `field` at earth point `(x, y)` over `[0, duration)` every `dt` (s).
pub fn record(field: &WaveField, x: f64, y: f64, duration: f64, dt: f64) -> Record {
    let n = (duration / dt).floor().max(0.0) as usize;
    let times: Vec<f64> = (0..n).map(|i| i as f64 * dt).collect();
    let at = |x: f64, y: f64| field.elevation_series(x, y, &times);
    let d = SLOPE_HALF_STEP;
    let diff = |a: Vec<f64>, b: Vec<f64>| -> Vec<f64> {
        a.iter().zip(&b).map(|(a, b)| (a - b) / (2.0 * d)).collect()
    };
    Record {
        dt,
        eta: at(x, y),
        slope_x: diff(at(x + d, y), at(x - d, y)),
        slope_y: diff(at(x, y + d), at(x, y - d)),
    }
}

/// The buoy's estimates from one record.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Estimate {
    /// `4 √m₀` from the elevation spectrum (m).
    pub hs: f64,
    /// Period of the elevation spectrum's peak bin (s).
    pub tp: f64,
    /// Mean direction of travel (rad, earth frame, counter-clockwise from x).
    pub mean_travel: f64,
    /// `√(a₁² + b₁²)`, 1 for a long-crested sea.
    pub r1: f64,
    /// Circular spread `√(2 (1 − r₁))` (rad).
    pub spread: f64,
}

/// The frequency (rad/s) and one-sided elevation spectral density (m²·s/rad) of Welch's
/// estimate (the sea's own spectrum is [`super::Spectrum`]).
#[derive(Debug, Clone)]
pub struct Welch {
    pub omega: Vec<f64>,
    pub density: Vec<f64>,
}

/// Welch's auto- and cross-spectra of a record on its frequency grid (rad/s): `C₁₁`,
/// `C₂₂ + C₃₃`, `Q₁₂`, `Q₁₃` (one-sided densities, m²·s/rad and the slopes' alike).
struct Cross {
    omega: Vec<f64>,
    c11: Vec<f64>,
    c_slopes: Vec<f64>,
    q12: Vec<f64>,
    q13: Vec<f64>,
}

/// Welch's method: Hann windows of `segment` samples overlapping by half; `None` when the record
/// is shorter than one segment.
fn welch(rec: &Record, segment: usize) -> Option<Cross> {
    let n = rec.eta.len();
    if segment < 8 || n < segment {
        return None;
    }
    let hop = segment / 2;
    let window: Vec<f64> = (0..segment)
        .map(|i| 0.5 - 0.5 * (TAU * i as f64 / segment as f64).cos())
        .collect();
    let power: f64 = window.iter().map(|w| w * w).sum();
    let fft = FftPlanner::<f64>::new().plan_fft_forward(segment);
    let bins = segment / 2 + 1;
    let mut cross = Cross {
        omega: (0..bins)
            .map(|b| TAU * b as f64 / (segment as f64 * rec.dt))
            .collect(),
        c11: vec![0.0; bins],
        c_slopes: vec![0.0; bins],
        q12: vec![0.0; bins],
        q13: vec![0.0; bins],
    };
    let spectrum_of = |x: &[f64]| -> Vec<Complex64> {
        let mean = x.iter().sum::<f64>() / x.len() as f64;
        let mut buf: Vec<Complex64> = x
            .iter()
            .zip(&window)
            .map(|(v, w)| Complex64::new((v - mean) * w, 0.0))
            .collect();
        fft.process(&mut buf);
        buf
    };
    let mut segments = 0usize;
    let mut start = 0;
    while start + segment <= n {
        let r = start..start + segment;
        let (e, sx, sy) = (
            spectrum_of(&rec.eta[r.clone()]),
            spectrum_of(&rec.slope_x[r.clone()]),
            spectrum_of(&rec.slope_y[r]),
        );
        for b in 0..bins {
            cross.c11[b] += e[b].norm_sqr();
            cross.c_slopes[b] += sx[b].norm_sqr() + sy[b].norm_sqr();
            // η = a cos(ωt + ψ) has the slope a k cos θ sin(ωt + ψ): the slope lags η by a
            // quarter period, so Im(conj(X_η) X_slope) = −|X_η| |X_slope| cos/sin θ with the
            // forward FFT's e^{−iωt}; the sign is taken here.
            cross.q12[b] -= (e[b].conj() * sx[b]).im;
            cross.q13[b] -= (e[b].conj() * sy[b]).im;
        }
        segments += 1;
        start += hop;
    }
    // One-sided density per rad/s: |X|² dt / (Σw² · 2π) doubled off DC and Nyquist.
    let scale = rec.dt / (power * segments as f64 * TAU);
    for b in 0..bins {
        let two = if b == 0 || 2 * b == segment { 1.0 } else { 2.0 };
        for v in [
            &mut cross.c11[b],
            &mut cross.c_slopes[b],
            &mut cross.q12[b],
            &mut cross.q13[b],
        ] {
            *v *= two * scale;
        }
    }
    Some(cross)
}

/// The elevation spectrum of a record (Welch, Hann windows of `segment` samples).
pub fn spectrum(rec: &Record, segment: usize) -> Option<Welch> {
    let c = welch(rec, segment)?;
    Some(Welch {
        omega: c.omega,
        density: c.c11,
    })
}

/// The buoy's estimates from `rec` with Welch segments of `segment` samples, over the
/// frequencies in `band` (rad/s; the sea's band, so that the slopes' noise far above it does
/// not weigh in). `None` when the record is shorter than one segment or holds no energy.
pub fn estimate(rec: &Record, segment: usize, band: (f64, f64)) -> Option<Estimate> {
    let c = welch(rec, segment)?;
    let dw = c.omega.get(1)?;
    let inside = |b: &usize| c.omega[*b] >= band.0 && c.omega[*b] <= band.1;
    let bins: Vec<usize> = (0..c.omega.len()).filter(inside).collect();
    let m0: f64 = bins.iter().map(|&b| c.c11[b]).sum::<f64>() * dw;
    let norm: f64 = bins
        .iter()
        .map(|&b| (c.c11[b] * c.c_slopes[b]).sqrt())
        .sum();
    if !(m0 > 0.0 && norm > 0.0) {
        return None;
    }
    let a1 = bins.iter().map(|&b| c.q12[b]).sum::<f64>() / norm;
    let b1 = bins.iter().map(|&b| c.q13[b]).sum::<f64>() / norm;
    let r1 = a1.hypot(b1);
    let peak = bins
        .iter()
        .copied()
        .max_by(|&a, &b| c.c11[a].total_cmp(&c.c11[b]))?;
    Some(Estimate {
        hs: 4.0 * m0.sqrt(),
        tp: TAU / c.omega[peak],
        mean_travel: b1.atan2(a1),
        r1,
        spread: (2.0 * (1.0 - r1).max(0.0)).sqrt(),
    })
}

/// What the sea `cfg` asks for, for a ship of initial yaw `ship_yaw0`: the same fields as an
/// [`Estimate`]. `hs` is the share of the spectrum's m₀ inside the realised band (99.5 % by
/// default: 0.25 % below the configured Hs).
pub fn expected(cfg: &SeaConfig, ship_yaw0: f64) -> Estimate {
    let (lo, hi) = cfg.band();
    let spectrum = &cfg.spectrum;
    let m0 = spectrum.m0_between(lo, hi);
    let r1 = match cfg.spreading {
        Spreading::LongCrested => 1.0,
        Spreading::Cos2s { s } => s / (s + 1.0),
    };
    Estimate {
        hs: 4.0 * m0.sqrt(),
        tp: spectrum.tp(),
        mean_travel: heading::travel_direction(ship_yaw0, cfg.heading_deg.to_radians()),
        r1,
        spread: (2.0 * (1.0 - r1)).sqrt(),
    }
}

/// The normalised directional distribution `D(Δθ)` of `spreading` (1/rad) at `dtheta` (rad
/// from the mean direction); `None` for a long-crested sea (a delta).
pub fn distribution(spreading: Spreading, dtheta: f64) -> Option<f64> {
    let Spreading::Cos2s { s } = spreading else {
        return None;
    };
    // ∫ cos^(2s)(θ/2) dθ over (−π, π] = 2√π Γ(s + ½) / Γ(s + 1).
    let norm =
        2.0 * std::f64::consts::PI.sqrt() * (libm::lgamma(s + 0.5) - libm::lgamma(s + 1.0)).exp();
    Some((dtheta / 2.0).cos().abs().powf(2.0 * s) / norm)
}

/// Record length (s) and sampling interval of [`check`]: an hour, as a buoy's analysis.
pub const RECORD_S: f64 = 3600.0;
pub const RECORD_DT: f64 = 0.5;
/// Welch segment of [`check`] (samples): 256 s, a frequency resolution of 0.025 rad/s.
pub const SEGMENT: usize = 512;

/// Tolerances of [`check`] on the mean over seeds: Hs within 3 %, `1 − r₁` (half the squared
/// spread) within 20 % (the neighbouring spreadings s/2 and 2s are 50 % and 100 % off), mean
/// direction within 2°.
pub const HS_TOLERANCE: f64 = 0.03;
pub const R1_TOLERANCE: f64 = 0.2;
pub const DIRECTION_TOLERANCE_DEG: f64 = 2.0;

/// Whether a measured `r₁` matches the wanted one within [`R1_TOLERANCE`] of `1 − r₁` (of 0.01
/// at least: a long-crested sea measures `r₁` about 1e-3 below 1).
pub fn r1_close(measured: f64, wanted: f64) -> bool {
    ((1.0 - measured) - (1.0 - wanted)).abs() <= R1_TOLERANCE * (1.0 - wanted).max(0.01)
}

/// One sea's check over seeds: what it asks for, the buoy's mean estimate and its scatter.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct SeaCheck {
    pub name: String,
    pub sea: SeaConfig,
    pub seeds: u64,
    pub expected: Estimate,
    /// Mean over seeds (the direction as the circular mean).
    pub mean: Estimate,
    /// Standard deviation over seeds of hs, tp, direction (rad), r1, spread (rad).
    pub scatter: Estimate,
    /// Mean Welch spectrum over seeds, for the figure.
    pub omega: Vec<f64>,
    pub density: Vec<f64>,
    /// Realised directions of travel relative to the mean (rad), every component of every seed,
    /// for the figure's histogram.
    pub dtheta: Vec<f64>,
    pub hs_ok: bool,
    pub r1_ok: bool,
    pub direction_ok: bool,
}

impl SeaCheck {
    pub fn passed(&self) -> bool {
        self.hs_ok && self.r1_ok && self.direction_ok
    }
}

/// Realises `sea` for seeds `0..seeds` (ship yaw 0), records an hour at the origin, and
/// compares the buoy's estimates with [`expected`].
pub fn check(name: &str, sea: &SeaConfig, seeds: u64) -> Result<SeaCheck, super::WavesError> {
    let want = expected(sea, 0.0);
    let mut estimates = Vec::new();
    let mut spectra: Vec<Welch> = Vec::new();
    let mut dtheta = Vec::new();
    for seed in 0..seeds {
        let field = super::realise(sea, 0.0, seed)?;
        dtheta.extend(
            field
                .components
                .iter()
                .map(|c| heading::wrap_pi(c.direction - want.mean_travel)),
        );
        let rec = record(&field, 0.0, 0.0, RECORD_S, RECORD_DT);
        if let Some(e) = estimate(&rec, SEGMENT, sea.band()) {
            estimates.push(e);
        }
        if let Some(sp) = spectrum(&rec, SEGMENT) {
            spectra.push(sp);
        }
    }
    let n = estimates.len().max(1) as f64;
    let stat = |f: &dyn Fn(&Estimate) -> f64| -> (f64, f64) {
        let m = estimates.iter().map(f).sum::<f64>() / n;
        let v = estimates.iter().map(|e| (f(e) - m).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
        (m, v.sqrt())
    };
    let (hs, hs_sd) = stat(&|e| e.hs);
    let (tp, tp_sd) = stat(&|e| e.tp);
    let (r1, r1_sd) = stat(&|e| e.r1);
    let (spread, spread_sd) = stat(&|e| e.spread);
    let off = |e: &Estimate| heading::wrap_pi(e.mean_travel - want.mean_travel);
    let (dir_off, dir_sd) = stat(&off);
    let mean = Estimate {
        hs,
        tp,
        mean_travel: heading::wrap_pi(want.mean_travel + dir_off),
        r1,
        spread,
    };
    let (omega, density) = match spectra.first() {
        Some(first) => {
            let m = spectra.len() as f64;
            let density = (0..first.omega.len())
                .map(|b| spectra.iter().map(|s| s.density[b]).sum::<f64>() / m)
                .collect();
            (first.omega.clone(), density)
        }
        None => (Vec::new(), Vec::new()),
    };
    Ok(SeaCheck {
        name: name.to_owned(),
        sea: sea.clone(),
        seeds,
        expected: want,
        hs_ok: !estimates.is_empty() && (hs / want.hs - 1.0).abs() <= HS_TOLERANCE,
        r1_ok: !estimates.is_empty() && r1_close(r1, want.r1),
        direction_ok: !estimates.is_empty()
            && dir_off.abs().to_degrees() <= DIRECTION_TOLERANCE_DEG,
        mean,
        scatter: Estimate {
            hs: hs_sd,
            tp: tp_sd,
            mean_travel: dir_sd,
            r1: r1_sd,
            spread: spread_sd,
        },
        omega,
        density,
        dtheta,
    })
}

/// The table of checks, in Markdown.
pub fn markdown(checks: &[SeaCheck]) -> String {
    let mut md = String::from(
        "| sea | seeds | Hs asked (band) | Hs measured | Tp asked / peak bin | r1 asked | r1 measured | spread asked | spread measured | direction off | verdict |\n\
         | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- |\n",
    );
    for c in checks {
        let (w, m, sd) = (&c.expected, &c.mean, &c.scatter);
        md.push_str(&format!(
            "| {} | {} | {:.3} m | {:.3} ± {:.3} m ({:+.1} %) | {:.1} / {:.1} s | {:.4} | {:.4} ± {:.4} | {:.1}° | {:.1}° ± {:.1}° | {:+.2}° ± {:.2}° | {} |\n",
            c.name,
            c.seeds,
            w.hs,
            m.hs,
            sd.hs,
            100.0 * (m.hs / w.hs - 1.0),
            w.tp,
            m.tp,
            w.r1,
            m.r1,
            sd.r1,
            w.spread.to_degrees(),
            m.spread.to_degrees(),
            sd.spread.to_degrees(),
            heading::wrap_pi(m.mean_travel - w.mean_travel).to_degrees(),
            sd.mean_travel.to_degrees(),
            if c.passed() { "ok" } else { "**fails**" }
        ));
    }
    md
}

/// The seas `shipcast validate --sea` checks by default: the training sea long- and
/// short-crested over the envelope's spreading range, and two other sea states.
pub fn default_seas() -> Vec<(String, SeaConfig)> {
    use super::Spectrum as Sp;
    let mk = |hs: f64, tp: f64, heading: f64, spreading: Spreading| {
        let mut c = SeaConfig::new(Sp::Bretschneider { hs, tp }, heading);
        c.spreading = spreading;
        c
    };
    let mut out = vec![(
        "SS7 Hs 7.5 m Tp 15 s, long-crested".to_owned(),
        mk(7.5, 15.0, 135.0, Spreading::LongCrested),
    )];
    for s in [5.0, 10.0, 30.0] {
        out.push((
            format!("SS7 Hs 7.5 m Tp 15 s, cos-2s s = {s}"),
            mk(7.5, 15.0, 135.0, Spreading::Cos2s { s }),
        ));
    }
    out.push((
        "SS6 Hs 4.5 m Tp 11 s, cos-2s s = 10, from 160°".to_owned(),
        mk(4.5, 11.0, 160.0, Spreading::Cos2s { s: 10.0 }),
    ));
    out.push((
        "Hs 2 m Tp 7 s, cos-2s s = 5, from 45°".to_owned(),
        mk(2.0, 7.0, 45.0, Spreading::Cos2s { s: 5.0 }),
    ));
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::waves::{Spectrum, realise};

    fn sea(heading_deg: f64, spreading: Spreading) -> SeaConfig {
        let mut cfg = SeaConfig::new(Spectrum::Bretschneider { hs: 7.5, tp: 15.0 }, heading_deg);
        cfg.spreading = spreading;
        cfg
    }

    fn estimate_of(cfg: &SeaConfig, seed: u64) -> Estimate {
        let field = realise(cfg, 0.0, seed).expect("valid sea");
        let rec = record(&field, 0.0, 0.0, 3600.0, 0.5);
        estimate(&rec, 512, cfg.band()).expect("energy")
    }

    #[test]
    fn long_crested_is_one_direction_and_its_hs() {
        for heading_deg in [0.0, 90.0, 135.0] {
            let cfg = sea(heading_deg, Spreading::LongCrested);
            let want = expected(&cfg, 0.0);
            let got = estimate_of(&cfg, 3);
            // Below 1 by the Cauchy–Schwarz gap of components of unequal k sharing a bin.
            assert!((got.r1 - 1.0).abs() < 3e-3, "{heading_deg}°: r1 {}", got.r1);
            let off = heading::wrap_pi(got.mean_travel - want.mean_travel).abs();
            assert!(off < 1e-3, "{heading_deg}°: direction off by {off} rad");
            // One hour of a 15 s sea: the estimate of m0 scatters by about 1/√(n segments).
            assert!((got.hs / want.hs - 1.0).abs() < 0.08, "{got:?} vs {want:?}");
        }
    }

    #[test]
    fn cos2s_spread_is_the_closed_form_and_a_wrong_one_fails() {
        for s in [5.0, 10.0, 30.0] {
            let cfg = sea(135.0, Spreading::Cos2s { s });
            let want = expected(&cfg, 0.0);
            let n = 12;
            let r1: f64 = (0..n).map(|seed| estimate_of(&cfg, seed).r1).sum::<f64>() / n as f64;
            println!("s {s}: r1 {r1:.4} against {:.4}", want.r1);
            assert!(r1_close(r1, want.r1), "s {s}: r1 {r1} vs {}", want.r1);
            // The neighbouring spreadings are told apart: s/2 and 2s fail the same check.
            for other in [s / 2.0, 2.0 * s] {
                assert!(
                    !r1_close(r1, other / (other + 1.0)),
                    "s {s} passes as {other}"
                );
            }
        }
    }

    #[test]
    fn distribution_integrates_to_one() {
        for s in [1.0, 10.0, 75.0] {
            let n = 20_000;
            let h = TAU / n as f64;
            let total: f64 = (0..n)
                .map(|i| {
                    distribution(
                        Spreading::Cos2s { s },
                        -std::f64::consts::PI + (i as f64 + 0.5) * h,
                    )
                    .expect("short-crested")
                })
                .sum::<f64>()
                * h;
            assert!((total - 1.0).abs() < 1e-6, "s {s}: {total}");
        }
        assert!(distribution(Spreading::LongCrested, 0.0).is_none());
    }

    #[test]
    fn short_records_give_none() {
        let rec = Record {
            dt: 0.5,
            eta: vec![0.0; 100],
            slope_x: vec![0.0; 100],
            slope_y: vec![0.0; 100],
        };
        assert!(estimate(&rec, 512, (0.1, 2.0)).is_none());
        assert!(estimate(&rec, 64, (0.1, 2.0)).is_none(), "no energy");
    }
}
