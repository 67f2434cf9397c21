//! The seaway: spectra, discretisation into components, the phase-resolved elevation
//! `η(x, y, t)` of the paper, dispersion and the wave-heading convention.
//!
//! Owns nothing of the ship: the vessel samples the field through [`WaveField`]. The pieces:
//! [`Spectrum`] (Bretschneider as in the paper, JONSWAP), [`dispersion`] (deep or finite
//! depth), [`heading`] (DESIGN.md's convention, once), [`SeaConfig`] + [`realise`] (a seeded,
//! reproducible field from a sea state), [`WaveField::elevation`] (the paper's `η`),
//! [`reconstruct`] (a field and its prediction zone from measured elevation records) and
//! [`buoy`] (what a heave-pitch-roll buoy would measure of a field: the check of the seas).

pub mod buoy;
pub mod dispersion;
pub mod heading;
pub mod radar;
pub mod reconstruct;
mod sea;
mod spectrum;
pub mod wire;

pub use heading::{heading_from_bow, travel_direction};
pub use reconstruct::{
    ElevationRecords, PointRecord, PredictionZone, ReconstructConfig, ReconstructError,
    Reconstruction, Zone, ZoneCheck, reconstruct,
};
pub use sea::{
    DEFAULT_BAND_FRACTION, DEFAULT_COMPONENTS, MAX_COMPONENTS, SeaConfig, Spreading, realise,
};
pub use spectrum::Spectrum;

/// Gravitational acceleration (m/s²), the paper's value (standard gravity).
pub const G: f64 = 9.80665;

/// Relative tolerance of [`WaveField::validate`]'s check that `k` follows from `ω`.
pub const K_RELATIVE_TOLERANCE: f64 = 1e-6;

/// What can be wrong with a spectrum, a sea config or a wave field.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WavesError {
    /// A spectrum parameter is out of range.
    #[error("spectrum {kind}: {key} {reason}")]
    Spectrum {
        kind: &'static str,
        key: &'static str,
        reason: String,
    },
    /// A key of a [`SeaConfig`] (or an argument of [`realise`]) is out of range.
    #[error("sea config: {key}: {reason}")]
    Config { key: &'static str, reason: String },
    /// The depth rule of a field is invalid.
    #[error("wave field: depth: {reason}")]
    Depth { reason: String },
    /// One component of a field is invalid.
    #[error("wave field: component {index}: {field} {reason}")]
    Component {
        index: usize,
        field: &'static str,
        reason: String,
    },
}

/// How wavenumber follows from frequency.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Depth {
    /// Deep water: `k = ω² / g`.
    Deep,
    /// Finite depth `h` (m): `ω² = g k tanh(k h)`.
    Finite { h: f64 },
}

/// One regular component of a phase-resolved sea, in the earth frame.
///
/// Its elevation is `a cos(ω t − k (x cos θ + y sin θ) + φ)` (the paper's `η` equation with the
/// wavenumber vector `k (cos θ, sin θ)`).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Component {
    /// Amplitude `a` (m).
    pub amplitude: f64,
    /// Angular frequency `ω` (rad/s).
    pub omega: f64,
    /// Wavenumber `|k|` (rad/m), from `omega` by the field's [`Depth`] rule.
    pub k: f64,
    /// Direction of travel `θ` in the earth frame (rad, counter-clockwise from earth x).
    pub direction: f64,
    /// Phase `φ` (rad).
    pub phase: f64,
}

/// A phase-resolved sea: a sum of regular components.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct WaveField {
    pub depth: Depth,
    pub components: Vec<Component>,
}

impl WaveField {
    /// The elevation `η` (m, z up) at earth-frame point `(x, y)` (m) and time `t` (s): the
    /// paper's equation `η = Σ a_n cos(ω_n t − k_n (x cos θ_n + y sin θ_n) + φ_n)`.
    pub fn elevation(&self, x: f64, y: f64, t: f64) -> f64 {
        self.components
            .iter()
            .map(|c| {
                let (sin, cos) = c.direction.sin_cos();
                c.amplitude * (c.omega * t - c.k * (x * cos + y * sin) + c.phase).cos()
            })
            .sum()
    }

    /// The elevation record (m) at a fixed point `(x, y)` (m) at each of `times` (s); the same
    /// values as [`WaveField::elevation`], with each component's spatial phase computed once.
    pub fn elevation_series(&self, x: f64, y: f64, times: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; times.len()];
        for c in &self.components {
            let (sin, cos) = c.direction.sin_cos();
            let spatial = c.k * (x * cos + y * sin);
            for (eta, &t) in out.iter_mut().zip(times) {
                *eta += c.amplitude * (c.omega * t - spatial + c.phase).cos();
            }
        }
        out
    }

    /// The elevations (m) at many earth-frame points `[x, y, t]` (m, m, s).
    pub fn elevations(&self, points: &[[f64; 3]]) -> Vec<f64> {
        points
            .iter()
            .map(|&[x, y, t]| self.elevation(x, y, t))
            .collect()
    }

    /// The variance of the elevation, `Σ a_n² / 2` (m²): the field's `m0`.
    pub fn variance(&self) -> f64 {
        self.components
            .iter()
            .map(|c| 0.5 * c.amplitude * c.amplitude)
            .sum()
    }

    /// Checks the field: a valid depth (`h` finite and > 0); for every component, finite values,
    /// `ω`, `k` and amplitude > 0, and `k` equal to [`dispersion::wavenumber`]`(ω, depth)`
    /// within [`K_RELATIVE_TOLERANCE`] (1e-6) relative. The error names the component index and
    /// field. An empty field (calm water) is valid.
    pub fn validate(&self) -> Result<(), WavesError> {
        if let Depth::Finite { h } = self.depth
            && !(h.is_finite() && h > 0.0)
        {
            return Err(WavesError::Depth {
                reason: format!("h must be finite and > 0 m, got {h}"),
            });
        }
        for (index, c) in self.components.iter().enumerate() {
            let bad = |field: &'static str, reason: String| WavesError::Component {
                index,
                field,
                reason,
            };
            for (field, value, unit) in [
                ("amplitude", c.amplitude, "m"),
                ("omega", c.omega, "rad/s"),
                ("k", c.k, "rad/m"),
            ] {
                if !(value.is_finite() && value > 0.0) {
                    return Err(bad(
                        field,
                        format!("must be finite and > 0 {unit}, got {value}"),
                    ));
                }
            }
            for (field, value) in [("direction", c.direction), ("phase", c.phase)] {
                if !value.is_finite() {
                    return Err(bad(field, format!("must be finite, got {value}")));
                }
            }
            let expected = dispersion::wavenumber(c.omega, self.depth);
            // Written so that a NaN anywhere fails the check.
            let consistent = (c.k - expected).abs() <= K_RELATIVE_TOLERANCE * expected;
            if !consistent {
                return Err(bad(
                    "k",
                    format!(
                        "{} rad/m does not follow from omega {} rad/s under {:?} (expected {} \
                         rad/m, tolerance {K_RELATIVE_TOLERANCE:e} relative)",
                        c.k, c.omega, self.depth, expected
                    ),
                ));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn one(c: Component) -> WaveField {
        WaveField {
            depth: Depth::Deep,
            components: vec![c],
        }
    }

    fn regular(direction: f64) -> Component {
        let omega = 0.5;
        Component {
            amplitude: 1.5,
            omega,
            k: omega * omega / G,
            direction,
            phase: 0.3,
        }
    }

    #[test]
    fn elevation_is_the_papers_equation_for_one_component() {
        // η = a cos(ω t − k (x cos θ + y sin θ) + φ), evaluated by hand.
        let c = regular(PI / 3.0);
        let field = one(c);
        let (x, y, t) = (12.0, -7.0, 4.5);
        let by_hand = c.amplitude
            * (c.omega * t - c.k * (x * 0.5 + y * (3.0_f64.sqrt() / 2.0)) + c.phase).cos();
        assert!((field.elevation(x, y, t) - by_hand).abs() < 1e-12);
    }

    #[test]
    fn crests_travel_in_the_component_direction_at_phase_speed() {
        // A crest at (x0, y0, t0) is found at (x0, y0) + c_p Δt (cos θ, sin θ) at t0 + Δt, with
        // c_p = ω/k (deep water: g/ω).
        let theta = 2.0;
        let field = one(regular(theta));
        let c = field.components[0];
        let cp = c.omega / c.k;
        let dt = 13.0;
        let (x1, y1) = (cp * dt * theta.cos(), cp * dt * theta.sin());
        assert!((field.elevation(0.0, 0.0, 0.0) - field.elevation(x1, y1, dt)).abs() < 1e-12);
        assert!((cp - G / c.omega).abs() < 1e-12);
    }

    #[test]
    fn series_and_points_agree_with_elevation() {
        let cfg = SeaConfig::new(Spectrum::Bretschneider { hs: 7.5, tp: 15.0 }, 135.0);
        let field = realise(&cfg, 0.2, 9).expect("valid");
        let times: Vec<f64> = (0..50).map(|i| f64::from(i) * 0.7).collect();
        let series = field.elevation_series(30.0, -4.0, &times);
        let points: Vec<[f64; 3]> = times.iter().map(|&t| [30.0, -4.0, t]).collect();
        let many = field.elevations(&points);
        for (i, &t) in times.iter().enumerate() {
            let e = field.elevation(30.0, -4.0, t);
            assert!((series[i] - e).abs() < 1e-12 && (many[i] - e).abs() < 1e-15);
        }
    }

    #[test]
    fn std_of_simulated_records_is_hs_over_4() {
        // Issue: the standard deviation of simulated elevation records over many seeds gives
        // Hs/4 within 3 %. 100 seeds × 360 s at 0.5 s (721 samples) at the origin; the
        // variance is pooled over all records. Expected bias: −0.25 % (the band holds 99.5 %
        // of m0). Scatter of the pooled estimate, measured over 30 disjoint batches of 60
        // seeds: sd 1.0 %, max 2.3 %; so about 0.8 % sd for 100 seeds.
        let cfg = SeaConfig::new(Spectrum::Bretschneider { hs: 7.5, tp: 15.0 }, 135.0);
        let times: Vec<f64> = (0..=720).map(|i| f64::from(i) * 0.5).collect();
        let (mut sum_sq, mut count) = (0.0, 0usize);
        for seed in 0..100 {
            let field = realise(&cfg, 0.0, seed).expect("valid");
            for eta in field.elevation_series(0.0, 0.0, &times) {
                sum_sq += eta * eta;
                count += 1;
            }
        }
        let std = (sum_sq / count as f64).sqrt();
        let rel = (std - 7.5 / 4.0).abs() / (7.5 / 4.0);
        println!("pooled std {std:.5} m vs Hs/4 = 1.875 m: rel {rel:.5}");
        assert!(rel < 0.03, "std {std} m vs Hs/4 = 1.875 m: rel {rel}");
    }

    #[test]
    fn validate_names_component_and_field() {
        let mut field = one(regular(0.0));
        assert!(field.validate().is_ok());
        assert!(
            WaveField {
                depth: Depth::Deep,
                components: vec![]
            }
            .validate()
            .is_ok()
        );
        field.components.push(regular(0.0));
        field.components[1].k *= 1.0 + 1e-5;
        let msg = field.validate().unwrap_err().to_string();
        assert!(msg.contains("component 1: k"), "{msg}");
        field.components[1] = regular(0.0);
        field.components[1].k *= 1.0 + 1e-7; // inside 1e-6
        assert!(field.validate().is_ok());
        for (setter, name) in [
            (
                (|c: &mut Component| c.amplitude = 0.0) as fn(&mut Component),
                "amplitude",
            ),
            (|c: &mut Component| c.omega = -1.0, "omega"),
            (|c: &mut Component| c.k = f64::NAN, "k"),
            (|c: &mut Component| c.direction = f64::INFINITY, "direction"),
            (|c: &mut Component| c.phase = f64::NAN, "phase"),
        ] {
            let mut f = one(regular(0.0));
            f.components.push(regular(0.0));
            setter(&mut f.components[1]);
            let err = f.validate().unwrap_err();
            assert!(
                matches!(err, WavesError::Component { index: 1, field, .. } if field == name),
                "{name}: {err}"
            );
        }
        let bad_depth = WaveField {
            depth: Depth::Finite { h: 0.0 },
            components: vec![],
        };
        assert!(
            bad_depth
                .validate()
                .unwrap_err()
                .to_string()
                .contains("depth")
        );
        // Finite depth: a deep-water k is not consistent.
        let mut f = one(regular(0.0));
        f.depth = Depth::Finite { h: 10.0 };
        assert!(
            f.validate()
                .unwrap_err()
                .to_string()
                .contains("component 0: k")
        );
    }

    #[test]
    fn field_serde_round_trip() {
        let mut cfg = SeaConfig::new(
            Spectrum::Jonswap {
                hs: 3.0,
                tp: 9.0,
                gamma: 3.3,
            },
            90.0,
        );
        cfg.depth = Depth::Finite { h: 50.0 };
        let field = realise(&cfg, 1.0, 11).expect("valid");
        let json = serde_json::to_string(&field).expect("serialise");
        let back: WaveField = serde_json::from_str(&json).expect("deserialise");
        // serde_json without its `float_roundtrip` feature may parse an f64 one ULP off, so
        // JSON is compared to 1e-15 relative here; TOML (below) round-trips exactly.
        assert_eq!(back.depth, field.depth);
        assert_eq!(back.components.len(), field.components.len());
        for (b, f) in back.components.iter().zip(&field.components) {
            for (x, y) in [
                (b.amplitude, f.amplitude),
                (b.omega, f.omega),
                (b.k, f.k),
                (b.direction, f.direction),
                (b.phase, f.phase),
            ] {
                assert!((x - y).abs() <= 1e-15 * y.abs(), "{x} vs {y}");
            }
        }
        let cfg_back: SeaConfig =
            toml::from_str(&toml::to_string(&cfg).expect("to toml")).expect("from toml");
        assert_eq!(cfg_back, cfg);
    }
}
