//! A linear hydrodynamic database from a boundary-element (BEM) solver: the JSON that
//! `scripts/bem/capytaine_5415.py` writes (conventions in `docs/simulator/bem/README.md`).
//!
//! Holds the frequency-domain coefficients about the CG in the project's axes (x forward,
//! y to port, z up; DoFs surge, sway, heave, roll, pitch, yaw), the headings in the project's
//! convention (where the waves come from, 0 head seas), and the zero-speed RAOs as phase leads
//! over the wave elevation at the CG. Rotations are in rad per metre of wave amplitude.

use std::path::Path;

use serde::Deserialize;

/// The DoF names in the database's order.
pub const DOFS: [&str; 6] = ["surge", "sway", "heave", "roll", "pitch", "yaw"];

/// Errors reading a database.
#[derive(Debug, thiserror::Error)]
pub enum BemError {
    #[error("reading the BEM database {path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error("BEM database {path}: {source}")]
    Parse {
        path: String,
        source: serde_json::Error,
    },
    #[error("BEM database {path}: {why}")]
    Invalid { path: String, why: String },
}

#[derive(Debug, Clone, Deserialize)]
struct Variant {
    amplitude: Vec<Vec<[f64; 6]>>,
    phase_deg: Vec<Vec<[f64; 6]>>,
}

#[derive(Debug, Clone, Deserialize)]
struct Raos {
    with_linear_roll_damping: Variant,
}

#[derive(Debug, Clone, Deserialize)]
struct Condition {
    draft_at_x_ref_m: f64,
    mode: String,
}

#[derive(Debug, Clone, Deserialize)]
struct Force {
    amplitude: Vec<Vec<[f64; 6]>>,
    phase_deg: Vec<Vec<[f64; 6]>>,
}

#[derive(Debug, Clone, Deserialize)]
struct Raw {
    capytaine_version: String,
    condition: Condition,
    omega_rad_s: Vec<f64>,
    headings_deg: Vec<f64>,
    added_mass: Vec<[[f64; 6]; 6]>,
    radiation_damping: Vec<[[f64; 6]; 6]>,
    added_mass_infinite: [[f64; 6]; 6],
    excitation: Force,
    froude_krylov: Force,
    rao: Raos,
}

/// A complex amplitude: `|X| e^{i lead}`, the lead over the wave elevation at the CG.
pub type Phasor = rustfft::num_complex::Complex64;

/// `a + f (b − a)`: linear interpolation between two phasors.
pub fn lerp(a: Phasor, b: Phasor, f: f64) -> Phasor {
    a + (b - a) * f
}

/// The database, checked for shape.
#[derive(Debug, Clone)]
pub struct BemDatabase {
    /// Where it was read from (for messages).
    pub origin: String,
    /// The solver's version and the loading condition, as the file states them.
    pub solver: String,
    pub condition: String,
    pub draft: f64,
    /// Frequencies (rad/s, increasing) and headings (degrees, project convention).
    pub omegas: Vec<f64>,
    pub headings_deg: Vec<f64>,
    /// A(ω) and B(ω), `[ω][influenced i][radiating j]`; A(∞).
    pub added_mass: Vec<[[f64; 6]; 6]>,
    pub damping: Vec<[[f64; 6]; 6]>,
    pub added_mass_infinite: [[f64; 6]; 6],
    /// The diffraction force per metre of wave amplitude (the total excitation less its
    /// Froude–Krylov part), `[ω][heading][dof]`, as phasors (lead over the elevation at the
    /// CG; N/m and N·m/m).
    pub diffraction: Vec<Vec<[Phasor; 6]>>,
    /// The Froude–Krylov force alone, the same layout.
    pub froude_krylov: Vec<Vec<[Phasor; 6]>>,
    /// Zero-speed RAOs with the potential damping plus the ship file's linear roll damping,
    /// `[ω][heading][dof]`, as phasors (lead over the elevation at the CG).
    raos: Vec<Vec<[Phasor; 6]>>,
}

impl BemDatabase {
    /// Reads the JSON at `path`.
    pub fn load(path: &Path) -> Result<Self, BemError> {
        let origin = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| BemError::Io {
            path: origin.clone(),
            source,
        })?;
        Self::parse(&text, &origin)
    }

    /// Parses a database; `origin` names it in errors.
    pub fn parse(text: &str, origin: &str) -> Result<Self, BemError> {
        let raw: Raw = serde_json::from_str(text).map_err(|source| BemError::Parse {
            path: origin.to_owned(),
            source,
        })?;
        let invalid = |why: String| BemError::Invalid {
            path: origin.to_owned(),
            why,
        };
        let (nw, nh) = (raw.omega_rad_s.len(), raw.headings_deg.len());
        if nw < 2 || nh < 1 {
            return Err(invalid(format!(
                "needs at least 2 frequencies and 1 heading, has {nw} and {nh}"
            )));
        }
        if raw.omega_rad_s.windows(2).any(|w| w[1] <= w[0]) || raw.omega_rad_s[0] <= 0.0 {
            return Err(invalid(
                "omega_rad_s must be positive and strictly increasing".into(),
            ));
        }
        let v = &raw.rao.with_linear_roll_damping;
        for (key, len) in [
            ("excitation.amplitude", raw.excitation.amplitude.len()),
            ("excitation.phase_deg", raw.excitation.phase_deg.len()),
            ("froude_krylov.amplitude", raw.froude_krylov.amplitude.len()),
            ("froude_krylov.phase_deg", raw.froude_krylov.phase_deg.len()),
            ("added_mass", raw.added_mass.len()),
            ("radiation_damping", raw.radiation_damping.len()),
            ("rao.with_linear_roll_damping.amplitude", v.amplitude.len()),
            ("rao.with_linear_roll_damping.phase_deg", v.phase_deg.len()),
        ] {
            if len != nw {
                return Err(invalid(format!(
                    "`{key}` has {len} frequencies, omega_rad_s {nw}"
                )));
            }
        }
        let short = |f: &Vec<Vec<[f64; 6]>>, i: usize| f[i].len() != nh;
        if let Some(i) = (0..nw).find(|&i| {
            short(&v.amplitude, i)
                || short(&v.phase_deg, i)
                || short(&raw.excitation.amplitude, i)
                || short(&raw.excitation.phase_deg, i)
                || short(&raw.froude_krylov.amplitude, i)
                || short(&raw.froude_krylov.phase_deg, i)
        }) {
            return Err(invalid(format!(
                "the RAOs or forces at omega {} have not {nh} headings",
                raw.omega_rad_s[i]
            )));
        }
        let all = raw
            .added_mass
            .iter()
            .chain(&raw.radiation_damping)
            .chain(std::iter::once(&raw.added_mass_infinite))
            .flat_map(|m| m.iter().flatten());
        if all.clone().any(|x| !x.is_finite()) {
            return Err(invalid("a coefficient is not finite".into()));
        }
        let raos = (0..nw)
            .map(|i| {
                (0..nh)
                    .map(|h| {
                        std::array::from_fn(|d| {
                            Phasor::from_polar(
                                v.amplitude[i][h][d],
                                v.phase_deg[i][h][d].to_radians(),
                            )
                        })
                    })
                    .collect()
            })
            .collect();
        let phasors = |f: &Force, i: usize, h: usize| -> [Phasor; 6] {
            std::array::from_fn(|d| {
                Phasor::from_polar(f.amplitude[i][h][d], f.phase_deg[i][h][d].to_radians())
            })
        };
        let froude_krylov = (0..nw)
            .map(|i| (0..nh).map(|h| phasors(&raw.froude_krylov, i, h)).collect())
            .collect();
        let diffraction = (0..nw)
            .map(|i| {
                (0..nh)
                    .map(|h| {
                        let (x, fk) = (
                            phasors(&raw.excitation, i, h),
                            phasors(&raw.froude_krylov, i, h),
                        );
                        std::array::from_fn(|d| Phasor {
                            re: x[d].re - fk[d].re,
                            im: x[d].im - fk[d].im,
                        })
                    })
                    .collect()
            })
            .collect();
        Ok(Self {
            origin: origin.to_owned(),
            diffraction,
            froude_krylov,
            solver: format!("Capytaine {}", raw.capytaine_version),
            condition: raw.condition.mode,
            draft: raw.condition.draft_at_x_ref_m,
            omegas: raw.omega_rad_s,
            headings_deg: raw.headings_deg,
            added_mass: raw.added_mass,
            damping: raw.radiation_damping,
            added_mass_infinite: raw.added_mass_infinite,
            raos,
        })
    }

    /// The index of `heading_deg` in the database's headings (within 1e-6°).
    pub fn heading_index(&self, heading_deg: f64) -> Option<usize> {
        self.headings_deg
            .iter()
            .position(|h| (h - heading_deg).abs() < 1e-6)
    }

    /// The zero-speed RAO of every DoF at `omega` (linear in ω between the database's
    /// frequencies, on the complex values) and at one of its headings; `None` outside the
    /// frequency range or off the heading grid.
    pub fn rao(&self, omega: f64, heading_deg: f64) -> Option<[Phasor; 6]> {
        let h = self.heading_index(heading_deg)?;
        let (lo, hi) = (self.omegas[0], *self.omegas.last()?);
        if !(lo - 1e-9..=hi + 1e-9).contains(&omega) {
            return None;
        }
        let j = self
            .omegas
            .partition_point(|w| *w <= omega)
            .clamp(1, self.omegas.len() - 1);
        let (w0, w1) = (self.omegas[j - 1], self.omegas[j]);
        let f = ((omega - w0) / (w1 - w0)).clamp(0.0, 1.0);
        let (a, b) = (&self.raos[j - 1][h], &self.raos[j][h]);
        Some(std::array::from_fn(|d| lerp(a[d], b[d], f)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tiny() -> String {
        let m =
            "[[1,0,0,0,0,0],[0,1,0,0,0,0],[0,0,1,0,0,0],[0,0,0,1,0,0],[0,0,0,0,1,0],[0,0,0,0,0,1]]";
        let row = |a: f64| format!("[[{a},0,0,0,0,0]]");
        format!(
            r#"{{"capytaine_version":"x","condition":{{"draft_at_x_ref_m":6.0,"mode":"m"}},
            "omega_rad_s":[0.5,1.0],"headings_deg":[0],
            "added_mass":[{m},{m}],"radiation_damping":[{m},{m}],"added_mass_infinite":{m},
            "excitation":{{"amplitude":[{z},{z}],"phase_deg":[{z},{z}]}},
            "froude_krylov":{{"amplitude":[{z},{z}],"phase_deg":[{z},{z}]}},
            "rao":{{"with_linear_roll_damping":{{"amplitude":[{},{}],"phase_deg":[{},{}]}}}}}}"#,
            row(1.0),
            row(3.0),
            row(0.0),
            row(0.0),
            z = row(0.0)
        )
    }

    #[test]
    fn raos_interpolate_between_frequencies_and_stop_at_the_ends() {
        let db = BemDatabase::parse(&tiny(), "tiny").unwrap();
        let r = db.rao(0.75, 0.0).unwrap();
        assert!((r[0].norm() - 2.0).abs() < 1e-12);
        assert!(db.rao(1.2, 0.0).is_none());
        assert!(db.rao(0.75, 45.0).is_none());
    }

    #[test]
    fn a_wrong_shape_is_named() {
        let text = tiny().replace("\"omega_rad_s\":[0.5,1.0]", "\"omega_rad_s\":[0.5,1.0,1.5]");
        let err = BemDatabase::parse(&text, "tiny").unwrap_err().to_string();
        assert!(err.contains("has 2 frequencies, omega_rad_s 3"), "{err}");
    }
}
