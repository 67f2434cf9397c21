//! From a sea-state description ([`SeaConfig`]) and a seed to a phase-resolved [`WaveField`]:
//! the frequency band, the discretisation into components, random phases and directions.
//!
//! Owns the randomness of the seaway (one ChaCha20 stream per seed); the spectra are
//! [`Spectrum`]'s and the elevation is [`WaveField`]'s.

use std::f64::consts::TAU;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha20Rng;
use rand_distr::{Beta, Distribution};

use super::{Component, Depth, Spectrum, WaveField, WavesError, dispersion, heading};

/// Default number of components, [`SeaConfig::components`].
///
/// The record must not repeat within a 360 s run (the paper's run length). Equal bins of width
/// `Δω` repeat after `2π/Δω`, so `Δω ≤ 2π/360 s = 0.0175 rad/s`; the default band (99.5 % of
/// m0, [`DEFAULT_BAND_FRACTION`]) of a Bretschneider sea is `[0.676 ωp, 4.73 ωp]`, so that needs
/// `N ≥ 4.05 ωp · 360/2π = 1458 s / Tp`: 97 for the paper's Tp = 15 s, 200 down to
/// Tp = 7.3 s. On top of that each frequency is drawn at random inside its bin, which removes
/// the exact period altogether (the standard remedy; e.g. Jefferys 1987).
pub const DEFAULT_COMPONENTS: usize = 200;

/// Share of m0 that the default band `[ω_min, ω_max]` holds: 99.5 %, with 0.25 % left out
/// below and 0.25 % above (see [`Spectrum::band`]).
pub const DEFAULT_BAND_FRACTION: f64 = 0.995;

/// Most components a field may have (guards against a typo allocating gigabytes).
pub const MAX_COMPONENTS: usize = 100_000;

/// Largest accepted spreading exponent `s`.
const S_MAX: f64 = 1.0e4;

/// A sea state, as read from a scenario's TOML. Validated by [`SeaConfig::validate`]
/// (called by [`realise`]).
///
/// ```toml
/// [sea]
/// spectrum = { kind = "bretschneider", hs = 7.5, tp = 15.0 }
/// heading_deg = 135.0
/// # optional:
/// components = 200
/// omega_min = 0.25
/// omega_max = 2.5
/// spreading = { kind = "cos2s", s = 15.0 }   # default { kind = "long_crested" }
/// depth = { kind = "finite", h = 60.0 }      # default { kind = "deep" }
/// ```
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SeaConfig {
    /// The frequency spectrum (required).
    pub spectrum: Spectrum,
    /// Wave heading (degrees) relative to the ship's INITIAL heading: where the waves come
    /// from, positive toward starboard; 0 head, 90 beam from starboard, 135 stern-quartering
    /// from starboard (the paper), 180 following. See [`heading`](super::heading). Required.
    pub heading_deg: f64,
    /// Number of components `N` (-), 1..=100000; default [`DEFAULT_COMPONENTS`] (200).
    #[serde(default = "default_components")]
    pub components: usize,
    /// Lower end of the band (rad/s), > 0; default: the lower edge of the band holding
    /// 99.5 % of m0 (0.25 % of m0 lies below).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub omega_min: Option<f64>,
    /// Upper end of the band (rad/s), > `omega_min`; default: the upper edge of the band
    /// holding 99.5 % of m0 (0.25 % of m0 lies above).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub omega_max: Option<f64>,
    /// Directional spreading; default long-crested.
    #[serde(default)]
    pub spreading: Spreading,
    /// Wavenumber rule; default deep water (`{ kind = "deep" }`).
    #[serde(default = "default_depth")]
    pub depth: Depth,
}

fn default_components() -> usize {
    DEFAULT_COMPONENTS
}

fn default_depth() -> Depth {
    Depth::Deep
}

/// Directional spreading of the components about the mean direction.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Spreading {
    /// Every component travels in the mean direction.
    #[default]
    LongCrested,
    /// Short-crested, `D(Δθ) ∝ cos^(2s)(Δθ/2)` on (−π, π] (Longuet-Higgins et al. 1963). Each
    /// component gets its own direction, drawn from `D` (the "single direction per frequency"
    /// method: no direction grid, so each component keeps the full `S(ω_n) Δω_n` and the field
    /// stays ergodic). The draw is exact: `Δθ = 2 asin(2v − 1)` with
    /// `v ~ Beta(s + ½, s + ½)`. The mean of `cos Δθ` is `s/(s + 1)`.
    Cos2s {
        /// Spreading exponent `s` (-), > 0 and ≤ 10000; larger is narrower (≈ 15–75 for swell,
        /// 1–10 for wind sea).
        s: f64,
    },
}

impl SeaConfig {
    /// A long-crested, deep-water sea with the default band and component count.
    pub fn new(spectrum: Spectrum, heading_deg: f64) -> Self {
        Self {
            spectrum,
            heading_deg,
            components: DEFAULT_COMPONENTS,
            omega_min: None,
            omega_max: None,
            spreading: Spreading::LongCrested,
            depth: Depth::Deep,
        }
    }

    /// Checks every key; the error names the key and says why.
    pub fn validate(&self) -> Result<(), WavesError> {
        let err = |key: &'static str, reason: String| WavesError::Config { key, reason };
        self.spectrum.validate()?;
        if !self.heading_deg.is_finite() {
            return Err(err(
                "heading_deg",
                format!("must be finite, got {}", self.heading_deg),
            ));
        }
        if !(1..=MAX_COMPONENTS).contains(&self.components) {
            return Err(err(
                "components",
                format!("must be in 1..={MAX_COMPONENTS}, got {}", self.components),
            ));
        }
        for (key, value) in [("omega_min", self.omega_min), ("omega_max", self.omega_max)] {
            if let Some(w) = value
                && !(w.is_finite() && w > 0.0)
            {
                return Err(err(key, format!("must be finite and > 0 rad/s, got {w}")));
            }
        }
        let (lo, hi) = self.band();
        // Also rejects NaN ends.
        if hi.partial_cmp(&lo) != Some(std::cmp::Ordering::Greater) {
            return Err(err(
                "omega_max",
                format!("must exceed omega_min: band is [{lo}, {hi}] rad/s"),
            ));
        }
        if let Spreading::Cos2s { s } = self.spreading
            && !(s.is_finite() && s > 0.0 && s <= S_MAX)
        {
            return Err(err(
                "spreading",
                format!("cos2s exponent s must be finite, > 0 and <= {S_MAX}, got {s}"),
            ));
        }
        if let Depth::Finite { h } = self.depth
            && !(h.is_finite() && h > 0.0)
        {
            return Err(err("depth", format!("h must be finite and > 0 m, got {h}")));
        }
        Ok(())
    }

    /// The band `[ω_min, ω_max]` (rad/s) in effect: the configured ends, or else the edges of
    /// the band holding [`DEFAULT_BAND_FRACTION`] of m0. Meaningful once the spectrum is valid.
    pub fn band(&self) -> (f64, f64) {
        let needs_default = self.omega_min.is_none() || self.omega_max.is_none();
        let (lo, hi) = if needs_default {
            self.spectrum.band(DEFAULT_BAND_FRACTION)
        } else {
            (0.0, 0.0)
        };
        (self.omega_min.unwrap_or(lo), self.omega_max.unwrap_or(hi))
    }
}

/// Realises the sea `cfg` for a ship whose initial yaw is `ship_yaw0` (rad, counter-clockwise
/// from earth x), from `seed`. The same config, yaw and seed give the same field bit for bit.
///
/// The band `[ω_min, ω_max]` ([`SeaConfig::band`]) is cut into `N` equal bins; component `n`
/// gets a frequency `ω_n` drawn uniformly inside bin `n`, amplitude `a_n = √(2 S(ω_n) Δω_n)`
/// with `Δω_n` the width of the cell between the midpoints to its neighbours (on average the
/// bin width; this makes `Σ a²/2` the trapezoidal rule for the band's m0), a phase `φ_n`
/// uniform on [0, 2π), wavenumber `k_n` from `ω_n` by the depth rule, and direction of travel
/// `θ_n = θ0` (long-crested) or `θ0 + Δθ_n` with `Δθ_n` from the cos-2s distribution, where
/// `θ0 = heading::travel_direction(ship_yaw0, heading)`.
/// The draws come from one ChaCha20 stream seeded with `seed`, per component in the order
/// frequency, phase, direction.
pub fn realise(cfg: &SeaConfig, ship_yaw0: f64, seed: u64) -> Result<WaveField, WavesError> {
    cfg.validate()?;
    if !ship_yaw0.is_finite() {
        return Err(WavesError::Config {
            key: "ship_yaw0",
            reason: format!("initial ship yaw must be finite, got {ship_yaw0}"),
        });
    }
    let (lo, hi) = cfg.band();
    let n = cfg.components;
    let dw = (hi - lo) / n as f64;
    let theta0 = heading::travel_direction(ship_yaw0, cfg.heading_deg.to_radians());
    let spread = match cfg.spreading {
        Spreading::LongCrested => None,
        Spreading::Cos2s { s } => {
            Some(Beta::new(s + 0.5, s + 0.5).map_err(|e| WavesError::Config {
                key: "spreading",
                reason: format!("cos2s exponent s = {s}: {e}"),
            })?)
        }
    };
    let mut rng = ChaCha20Rng::seed_from_u64(seed);
    let mut omegas = Vec::with_capacity(n);
    let mut phases = Vec::with_capacity(n);
    let mut directions = Vec::with_capacity(n);
    for i in 0..n {
        let u: f64 = rng.random();
        omegas.push(lo + (i as f64 + u) * dw);
        phases.push(rng.random::<f64>() * TAU);
        let dtheta = match &spread {
            None => 0.0,
            Some(beta) => {
                let v: f64 = beta.sample(&mut rng);
                2.0 * (2.0 * v - 1.0).clamp(-1.0, 1.0).asin()
            }
        };
        directions.push(heading::wrap_pi(theta0 + dtheta));
    }
    let densities = cfg.spectrum.densities(&omegas);
    let widths = cell_widths(&omegas, lo, hi);
    let components = (0..n)
        .map(|i| Component {
            amplitude: (2.0 * densities[i] * widths[i]).sqrt(),
            omega: omegas[i],
            k: dispersion::wavenumber(omegas[i], cfg.depth),
            direction: directions[i],
            phase: phases[i],
        })
        .collect();
    let field = WaveField {
        depth: cfg.depth,
        components,
    };
    field.validate().map_err(|e| WavesError::Config {
        key: "omega_min/omega_max",
        reason: format!(
            "the band [{lo}, {hi}] rad/s gives an invalid component (is the spectrum zero \
             there?): {e}"
        ),
    })?;
    Ok(field)
}

/// The width `Δω_n` of the frequency cell that component `n` stands for: from the midpoint
/// with its lower neighbour to the midpoint with its upper neighbour (the band's ends for the
/// first and last). The widths sum to `hi − lo`, and `Σ S(ω_n) Δω_n` is then the trapezoidal
/// rule on the (irregular) frequencies, so `Σ a²/2` matches the band's m0 to O(Δω²), where
/// plain bin widths would add the O(Δω) scatter of the random positions (over 1 % for a
/// peaked JONSWAP at N = 200).
fn cell_widths(omegas: &[f64], lo: f64, hi: f64) -> Vec<f64> {
    let n = omegas.len();
    (0..n)
        .map(|i| {
            let left = if i == 0 {
                lo
            } else {
                0.5 * (omegas[i - 1] + omegas[i])
            };
            let right = if i + 1 == n {
                hi
            } else {
                0.5 * (omegas[i] + omegas[i + 1])
            };
            right - left
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn ss7() -> SeaConfig {
        SeaConfig::new(Spectrum::Bretschneider { hs: 7.5, tp: 15.0 }, 135.0)
    }

    #[test]
    fn same_seed_same_field_bit_for_bit() {
        let mut cfg = ss7();
        cfg.spreading = Spreading::Cos2s { s: 10.0 };
        let a = realise(&cfg, 0.3, 42).expect("valid");
        let b = realise(&cfg, 0.3, 42).expect("valid");
        assert_eq!(a, b);
        let bits = |f: &WaveField| -> Vec<u64> {
            f.components
                .iter()
                .flat_map(|c| [c.amplitude, c.omega, c.k, c.direction, c.phase])
                .map(f64::to_bits)
                .collect()
        };
        assert_eq!(bits(&a), bits(&b));
        let c = realise(&cfg, 0.3, 43).expect("valid");
        assert_ne!(a, c, "another seed must give another sea");
    }

    #[test]
    fn discretised_variance_is_m0() {
        // Issue: Σ a²/2 = m0 within 1 %. The default band holds 99.5 % of m0, so the expected
        // shortfall is 0.5 %, plus the bin-sampling noise of random frequencies.
        for spectrum in [
            Spectrum::Bretschneider { hs: 7.5, tp: 15.0 },
            Spectrum::Jonswap {
                hs: 7.5,
                tp: 15.0,
                gamma: 3.3,
            },
            Spectrum::Bretschneider { hs: 2.0, tp: 6.0 },
        ] {
            let cfg = SeaConfig::new(spectrum, 135.0);
            let m0 = spectrum.m0();
            let mut worst: f64 = 0.0;
            for seed in 0..20 {
                let field = realise(&cfg, 0.0, seed).expect("valid");
                let rel = (field.variance() - m0).abs() / m0;
                worst = worst.max(rel);
                assert!(rel < 0.01, "{spectrum:?} seed {seed}: rel {rel}");
            }
            println!("{spectrum:?}: worst |Σa²/2 − m0|/m0 over 20 seeds = {worst:.5}");
            // Against the band's own m0 (99.5 % of m0) the cell widths make the sum a
            // trapezoidal rule: much closer than the 1 % above.
            let band_m0 = DEFAULT_BAND_FRACTION * m0;
            let mut worst_band: f64 = 0.0;
            for seed in 0..20 {
                let field = realise(&cfg, 0.0, seed).expect("valid");
                worst_band = worst_band.max((field.variance() - band_m0).abs() / band_m0);
            }
            println!("{spectrum:?}: worst |Σa²/2 − m0(band)|/m0(band) = {worst_band:.5}");
            assert!(worst_band < 2e-3, "{spectrum:?}: {worst_band}");
        }
    }

    #[test]
    fn frequencies_fill_their_bins_and_all_in_band() {
        let cfg = ss7();
        let (lo, hi) = cfg.band();
        let field = realise(&cfg, 0.0, 7).expect("valid");
        let dw = (hi - lo) / cfg.components as f64;
        for (i, c) in field.components.iter().enumerate() {
            let bin_lo = lo + i as f64 * dw;
            assert!(c.omega >= bin_lo && c.omega <= bin_lo + dw, "component {i}");
        }
        // Not on a regular grid: offsets inside the bins differ.
        let offsets: Vec<f64> = field
            .components
            .iter()
            .enumerate()
            .map(|(i, c)| (c.omega - lo) / dw - i as f64)
            .collect();
        let mean = offsets.iter().sum::<f64>() / offsets.len() as f64;
        assert!(
            (mean - 0.5).abs() < 0.1,
            "offsets look uniform: mean {mean}"
        );
    }

    #[test]
    fn long_crested_components_travel_the_convention_direction() {
        // Paper case, β = 135°, initial yaw 0: travel direction θ = ψ + π − β = 45°.
        let field = realise(&ss7(), 0.0, 1).expect("valid");
        for c in &field.components {
            assert!((c.direction - PI / 4.0).abs() < 1e-15);
        }
        // Ship initially heading along +y: θ = 90° + 45° = 135°.
        let field = realise(&ss7(), PI / 2.0, 1).expect("valid");
        assert!((field.components[0].direction - 3.0 * PI / 4.0).abs() < 1e-15);
    }

    #[test]
    fn cos2s_directions_have_the_closed_form_mean_cosine() {
        // For D ∝ cos^(2s)(Δθ/2), E[cos Δθ] = s/(s + 1) (Longuet-Higgins et al. 1963; e.g.
        // Goda, Random Seas and Design of Maritime Structures, §2.3). 20000 draws: standard
        // error of the mean ≈ 0.005 for s = 1, less for larger s; tolerance 0.02.
        for s in [1.0, 5.0, 25.0] {
            let mut cfg = ss7();
            cfg.heading_deg = 180.0; // θ0 = 0 with yaw 0
            cfg.components = 20_000;
            cfg.spreading = Spreading::Cos2s { s };
            let field = realise(&cfg, 0.0, 3).expect("valid");
            let mean_cos = field
                .components
                .iter()
                .map(|c| c.direction.cos())
                .sum::<f64>()
                / field.components.len() as f64;
            let mean_sin = field
                .components
                .iter()
                .map(|c| c.direction.sin())
                .sum::<f64>()
                / field.components.len() as f64;
            let expected = s / (s + 1.0);
            assert!(
                (mean_cos - expected).abs() < 0.02,
                "s {s}: {mean_cos} vs {expected}"
            );
            assert!(
                mean_sin.abs() < 0.02,
                "s {s}: symmetric, mean sin {mean_sin}"
            );
        }
    }

    #[test]
    fn finite_depth_components_obey_their_dispersion() {
        let mut cfg = ss7();
        cfg.depth = Depth::Finite { h: 40.0 };
        let field = realise(&cfg, 0.0, 5).expect("valid");
        for c in &field.components {
            let lhs = c.omega * c.omega;
            let rhs = super::super::G * c.k * (c.k * 40.0).tanh();
            assert!((lhs - rhs).abs() / lhs < 1e-12);
        }
        // At finite depth a wave of the same ω is shorter: k > ω²/g (tanh(kh) < 1).
        let deep = realise(&ss7(), 0.0, 5).expect("valid");
        assert!(field.components[0].k > deep.components[0].k);
    }

    #[test]
    fn config_toml_defaults_and_rejections() {
        let cfg: SeaConfig = toml::from_str(
            "spectrum = { kind = \"bretschneider\", hs = 7.5, tp = 15.0 }\nheading_deg = 135.0\n",
        )
        .expect("valid TOML");
        assert_eq!(cfg, ss7());
        let cfg: SeaConfig = toml::from_str(
            "spectrum = { kind = \"jonswap\", hs = 3.0, tp = 9.0, gamma = 2.0 }\n\
             heading_deg = 90.0\ncomponents = 300\nomega_min = 0.3\nomega_max = 3.0\n\
             spreading = { kind = \"cos2s\", s = 15.0 }\ndepth = { kind = \"finite\", h = 60.0 }\n",
        )
        .expect("valid TOML");
        assert_eq!(cfg.spreading, Spreading::Cos2s { s: 15.0 });
        assert_eq!(cfg.depth, Depth::Finite { h: 60.0 });
        assert_eq!(cfg.band(), (0.3, 3.0));
        assert!(
            toml::from_str::<SeaConfig>(
                "spectrum = { kind = \"bretschneider\", hs = 7.5, tp = 15.0 }\n\
                 heading_deg = 135.0\nheadings_deg = 1.0\n"
            )
            .is_err(),
            "unknown key"
        );
    }

    #[test]
    fn invalid_configs_name_the_key() {
        let cases: Vec<(SeaConfig, &str)> = vec![
            (
                SeaConfig {
                    components: 0,
                    ..ss7()
                },
                "components",
            ),
            (
                SeaConfig {
                    heading_deg: f64::NAN,
                    ..ss7()
                },
                "heading_deg",
            ),
            (
                SeaConfig {
                    omega_min: Some(-1.0),
                    ..ss7()
                },
                "omega_min",
            ),
            (
                SeaConfig {
                    omega_min: Some(2.0),
                    omega_max: Some(1.0),
                    ..ss7()
                },
                "omega_max",
            ),
            (
                SeaConfig {
                    spreading: Spreading::Cos2s { s: 0.0 },
                    ..ss7()
                },
                "spreading",
            ),
            (
                SeaConfig {
                    depth: Depth::Finite { h: -3.0 },
                    ..ss7()
                },
                "depth",
            ),
            (
                SeaConfig {
                    spectrum: Spectrum::Bretschneider { hs: 0.0, tp: 15.0 },
                    ..ss7()
                },
                "hs",
            ),
            // A band where the spectrum underflows to zero: amplitudes would be 0.
            (
                SeaConfig {
                    omega_min: Some(1e-3),
                    omega_max: Some(2e-3),
                    ..ss7()
                },
                "amplitude",
            ),
        ];
        for (cfg, key) in cases {
            let msg = realise(&cfg, 0.0, 0).unwrap_err().to_string();
            assert!(msg.contains(key), "expected {key} in: {msg}");
        }
        let msg = realise(&ss7(), f64::INFINITY, 0).unwrap_err().to_string();
        assert!(msg.contains("yaw"), "{msg}");
    }
}
