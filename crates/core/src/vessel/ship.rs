//! Ship particulars: mass properties, water, radiation coefficients, roll damping, manoeuvring
//! regression, resistance, propellers, rudders and autopilot gains — every number of the
//! simulated ship in one validated TOML file (`config/vessels/dtmb5415.toml`).
//!
//! This module parses and validates; it computes nothing dynamic. The forces live in
//! [`super::forces`], the hull geometry in [`super::hull`].

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

/// Errors reading or validating a ship file.
#[derive(Debug, thiserror::Error)]
pub enum ShipError {
    #[error("reading ship file {path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("ship file {path}: {source}")]
    Parse {
        path: PathBuf,
        source: Box<toml::de::Error>,
    },
    #[error("ship file {path}: key `{key}`: {why}")]
    Invalid {
        path: PathBuf,
        key: &'static str,
        why: String,
    },
}

/// The whole ship file.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShipConfig {
    /// A name for logs and metadata.
    pub name: String,
    /// Section table of the hull, relative to this file's directory.
    pub hull: PathBuf,
    pub water: Water,
    pub mass: Mass,
    pub radiation: Radiation,
    pub roll_damping: RollDamping,
    pub manoeuvring: Manoeuvring,
    pub resistance: Resistance,
    pub propeller: Propeller,
    pub rudder: Rudder,
    pub autopilot: Autopilot,
    /// How radiation and diffraction are modelled; default `[radiation]`'s constants.
    #[serde(default)]
    pub hydrodynamics: Hydrodynamics,
}

/// Which radiation and diffraction model the simulator uses.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Hydrodynamics {
    /// `"constant"`: `[radiation]`'s constant added mass and damping, the long-wave
    /// diffraction; `"bem"`: radiation with memory (Cummins: A(∞) and retardation kernels)
    /// and linear diffraction from the BEM database (`vessel::radiation`).
    #[serde(default)]
    pub model: HydroModel,
    /// The BEM database (`scripts/bem`'s JSON), relative to this file; required with `bem`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub database: Option<PathBuf>,
}

/// See [`Hydrodynamics::model`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HydroModel {
    #[default]
    Constant,
    Bem,
}

/// Water properties.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Water {
    /// Density ρ (kg/m³). Paper: 1024.81.
    pub rho: f64,
    /// Kinematic viscosity ν (m²/s). Paper: 1.0508e-6.
    pub nu: f64,
    /// Gravity g (m/s²). Paper: 9.80665.
    pub g: f64,
}

/// Mass properties (paper, Table 1).
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Mass {
    /// Displacement (t). Paper: 8431.8.
    pub displacement_t: f64,
    /// Longitudinal centre of gravity, m forward of the aft perpendicular. Paper: 70.317.
    pub lcg: f64,
    /// Transverse metacentric height GMt (m) the loading keeps; VCG follows from the hull's
    /// hydrostatics at equilibrium. Paper: 1.95 (with VCG 7.51 m; see docs/simulator.md).
    pub gmt: f64,
    /// Roll, pitch and yaw radii of gyration (m). Paper: 7.62, 35.50, 35.50.
    pub kxx: f64,
    pub kyy: f64,
    pub kzz: f64,
}

/// Radiation as constant added mass and linear damping (about the CG, body axes).
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Radiation {
    /// Added mass in surge, sway, heave (kg).
    pub a11: f64,
    pub a22: f64,
    pub a33: f64,
    /// Added inertia in roll, pitch, yaw (kg·m²).
    pub a44: f64,
    pub a55: f64,
    pub a66: f64,
    /// Linear heave damping (N·s/m), on the earth-vertical velocity.
    pub b33: f64,
    /// Linear pitch damping (N·m·s).
    pub b55: f64,
}

/// Viscous roll damping `K = −b_lin p − b_quad p |p|`.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RollDamping {
    /// Linear (N·m·s), radiation included.
    pub linear: f64,
    /// Quadratic (N·m·s²).
    pub quadratic: f64,
}

/// Horizontal-plane hull forces (MMG).
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manoeuvring {
    /// Which published regression gives the hull derivatives from L, B, d and Cb.
    pub regression: Regression,
    /// Height above baseline where the hull's lateral force acts (m), for the roll moment.
    pub z_lateral: f64,
}

/// Published regressions for MMG hull derivatives.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Regression {
    /// Yoshimura & Masumoto (2012), "Hydrodynamic database and manoeuvring prediction method
    /// with medium high-speed merchant ships and fishing vessels", MARSIM 2012: fitted to fine
    /// twin- and single-screw hulls with Cb down to 0.5.
    #[serde(rename = "yoshimura-masumoto-2012")]
    YoshimuraMasumoto2012,
}

/// Calm-water resistance `R = ½ ρ S u|u| ((1 + k) C_F(Re) + C_R + C_A)`, C_F by ITTC-57.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Resistance {
    /// Wetted surface S (m²). Mesh: 2972.6.
    pub wetted_surface: f64,
    /// Form factor k.
    pub form_factor: f64,
    /// Residuary resistance coefficient C_R (held at its 20 kn value).
    pub c_r: f64,
    /// Correlation allowance C_A.
    pub c_a: f64,
}

/// Quasi-steady propellers (all identical, fixed RPM).
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Propeller {
    /// Number of propellers.
    pub count: u32,
    /// Diameter D (m). SIMMAN: 6.15.
    pub diameter: f64,
    /// Open-water thrust coefficient `K_T(J) = kt[0] + kt[1] J + kt[2] J²`.
    pub kt: [f64; 3],
    /// Effective wake fraction w_P.
    pub wake_fraction: f64,
    /// Thrust deduction t_P.
    pub thrust_deduction: f64,
    /// Shaft speed (rev/s). Absent: tuned so the calm-water speed is the scenario's speed.
    pub rps: Option<f64>,
}

/// Rudders (MMG rudder model, Yasukawa & Yoshimura 2015), all identical.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Rudder {
    /// Number of rudders.
    pub count: u32,
    /// Lateral area of one rudder A_R (m²). SIMMAN: 15.4.
    pub area: f64,
    /// Aspect ratio Λ (span²/area), for Fujii's lift slope `f_α = 6.13 Λ / (Λ + 2.25)`.
    pub aspect_ratio: f64,
    /// Longitudinal position, m forward of AP.
    pub x: f64,
    /// Height of the rudder's centre of pressure above baseline (m).
    pub z: f64,
    /// Deflection limit (deg). Paper: 35.
    pub max_deg: f64,
    /// Rate limit (deg/s). Paper: 35.
    pub rate_deg_s: f64,
    /// Time constant of the steering gear's approach to the command (s).
    pub time_constant: f64,
    /// Interaction coefficients: steering resistance deduction t_R, hull-force increase a_H,
    /// its position x'_H (fraction of Lpp from the CG, aft negative), flow straightening γ_R,
    /// effective position ℓ'_R, wake ratio ε and propeller-race factor κ.
    pub t_r: f64,
    pub a_h: f64,
    pub x_h_prime: f64,
    pub gamma_r: f64,
    pub l_r_prime: f64,
    pub epsilon: f64,
    pub kappa: f64,
}

/// Heading autopilot gains (paper, Table 1).
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Autopilot {
    /// Proportional gain Gp (rad of rudder per rad of heading error). Paper: 4.
    pub gp: f64,
    /// Integral gain Gi (1/s). Paper: 0.
    pub gi: f64,
    /// Derivative gain Gd (s). Paper: 1.
    pub gd: f64,
}

/// The built-in ship: the DTMB 5415 of the paper.
pub const DEFAULT_SHIP_TOML: &str = include_str!("../../../../config/vessels/dtmb5415.toml");

impl ShipConfig {
    /// Reads and validates a ship file; the hull path is made relative to its directory.
    pub fn load(path: &Path) -> Result<Self, ShipError> {
        let text = std::fs::read_to_string(path).map_err(|source| ShipError::Io {
            path: path.to_owned(),
            source,
        })?;
        let mut cfg = Self::parse(&text, path)?;
        let dir = path.parent().unwrap_or(Path::new("."));
        if cfg.hull.is_relative() {
            cfg.hull = dir.join(&cfg.hull);
        }
        if let Some(db) = cfg
            .hydrodynamics
            .database
            .as_mut()
            .filter(|d| d.is_relative())
        {
            *db = dir.join(&*db);
        }
        Ok(cfg)
    }

    /// Parses and validates ship TOML; `origin` names it in errors.
    pub fn parse(text: &str, origin: &Path) -> Result<Self, ShipError> {
        let cfg: Self = toml::from_str(text).map_err(|source| ShipError::Parse {
            path: origin.to_owned(),
            source: Box::new(source),
        })?;
        cfg.validate(origin)?;
        Ok(cfg)
    }

    /// Mass (kg).
    pub fn mass_kg(&self) -> f64 {
        self.mass.displacement_t * 1000.0
    }

    fn validate(&self, origin: &Path) -> Result<(), ShipError> {
        let positive: [(&'static str, f64); 26] = [
            ("water.rho", self.water.rho),
            ("water.nu", self.water.nu),
            ("water.g", self.water.g),
            ("mass.displacement_t", self.mass.displacement_t),
            ("mass.gmt", self.mass.gmt),
            ("mass.kxx", self.mass.kxx),
            ("mass.kyy", self.mass.kyy),
            ("mass.kzz", self.mass.kzz),
            ("radiation.a22", self.radiation.a22),
            ("radiation.a33", self.radiation.a33),
            ("radiation.a44", self.radiation.a44),
            ("radiation.a55", self.radiation.a55),
            ("radiation.a66", self.radiation.a66),
            ("resistance.wetted_surface", self.resistance.wetted_surface),
            ("propeller.diameter", self.propeller.diameter),
            ("rudder.area", self.rudder.area),
            ("rudder.aspect_ratio", self.rudder.aspect_ratio),
            ("rudder.max_deg", self.rudder.max_deg),
            ("rudder.rate_deg_s", self.rudder.rate_deg_s),
            ("rudder.time_constant", self.rudder.time_constant),
            ("rudder.epsilon", self.rudder.epsilon),
            ("radiation.b33", self.radiation.b33),
            ("radiation.b55", self.radiation.b55),
            ("roll_damping.linear", self.roll_damping.linear),
            ("propeller.kt[0]", self.propeller.kt[0]),
            ("mass.lcg", self.mass.lcg),
        ];
        for (key, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(ShipError::Invalid {
                    path: origin.to_owned(),
                    key,
                    why: format!("must be a positive finite number, got {v}"),
                });
            }
        }
        let non_negative: [(&'static str, f64); 8] = [
            ("radiation.a11", self.radiation.a11),
            ("roll_damping.quadratic", self.roll_damping.quadratic),
            ("resistance.form_factor", self.resistance.form_factor),
            ("resistance.c_r", self.resistance.c_r),
            ("resistance.c_a", self.resistance.c_a),
            ("autopilot.gp", self.autopilot.gp),
            ("autopilot.gi", self.autopilot.gi),
            ("autopilot.gd", self.autopilot.gd),
        ];
        for (key, v) in non_negative {
            if !(v.is_finite() && v >= 0.0) {
                return Err(ShipError::Invalid {
                    path: origin.to_owned(),
                    key,
                    why: format!("must be a non-negative finite number, got {v}"),
                });
            }
        }
        let fractions: [(&'static str, f64); 3] = [
            ("propeller.wake_fraction", self.propeller.wake_fraction),
            (
                "propeller.thrust_deduction",
                self.propeller.thrust_deduction,
            ),
            ("rudder.t_r", self.rudder.t_r),
        ];
        for (key, v) in fractions {
            if !(v.is_finite() && (0.0..1.0).contains(&v)) {
                return Err(ShipError::Invalid {
                    path: origin.to_owned(),
                    key,
                    why: format!("must lie in [0, 1), got {v}"),
                });
            }
        }
        if self.propeller.count == 0 {
            return Err(ShipError::Invalid {
                path: origin.to_owned(),
                key: "propeller.count",
                why: "must be at least 1".into(),
            });
        }
        if self.rudder.count == 0 {
            return Err(ShipError::Invalid {
                path: origin.to_owned(),
                key: "rudder.count",
                why: "must be at least 1".into(),
            });
        }
        if let Some(n) = self.propeller.rps
            && !(n.is_finite() && n > 0.0)
        {
            return Err(ShipError::Invalid {
                path: origin.to_owned(),
                key: "propeller.rps",
                why: format!("must be a positive finite number, got {n}"),
            });
        }
        if self.rudder.max_deg > 90.0 {
            return Err(ShipError::Invalid {
                path: origin.to_owned(),
                key: "rudder.max_deg",
                why: format!("must be at most 90, got {}", self.rudder.max_deg),
            });
        }
        if self.hydrodynamics.model == HydroModel::Bem && self.hydrodynamics.database.is_none() {
            return Err(ShipError::Invalid {
                path: origin.to_owned(),
                key: "hydrodynamics.database",
                why: "model = \"bem\" needs the BEM database (scripts/bem's JSON)".into(),
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_built_in_ship_parses() {
        let cfg = ShipConfig::parse(DEFAULT_SHIP_TOML, Path::new("built-in")).unwrap();
        assert_eq!(cfg.propeller.count, 2);
        assert!((cfg.mass_kg() - 8.4318e6).abs() < 1.0);
    }

    #[test]
    fn a_bad_value_names_its_key() {
        let text = DEFAULT_SHIP_TOML.replace("gmt = 1.95", "gmt = -1.0");
        let err = ShipConfig::parse(&text, Path::new("x.toml")).unwrap_err();
        assert!(err.to_string().contains("mass.gmt"), "{err}");
    }

    #[test]
    fn the_bem_model_needs_its_database() {
        let text = DEFAULT_SHIP_TOML
            .replace("model = \"constant\"", "model = \"bem\"")
            .lines()
            .filter(|l| !l.starts_with("database"))
            .collect::<Vec<_>>()
            .join("\n");
        let err = ShipConfig::parse(&text, Path::new("x.toml"))
            .unwrap_err()
            .to_string();
        assert!(err.contains("`hydrodynamics.database`"), "{err}");
    }

    #[test]
    fn an_unknown_key_is_refused() {
        let text = DEFAULT_SHIP_TOML.replace("[mass]", "[mass]\nballast = 3");
        let err = ShipConfig::parse(&text, Path::new("x.toml")).unwrap_err();
        assert!(err.to_string().contains("ballast"), "{err}");
    }
}
