//! Scenarios: what a simulated voyage is (ship, sea, speed, rudder mode, timing), read from TOML
//! files in `config/scenarios/`, and how a run's seed follows from the study seed.
//!
//! The four reference scenarios are built in (the binary carries them, with the ship and its
//! hull table), so `shipcast simulate` works from any directory.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use serde::{Deserialize, Serialize};

use super::bem::BemDatabase;
use super::hull::{Hull, HullTable};
use super::hydrostatics;
use super::sensor::{self, SensorConfig, SensorSample};
use super::ship::{HydroModel, ShipConfig, ShipError};
use super::sim::{Control, Offsets, RunSpec, SimError, Simulator};
use crate::waves::radar::RadarConfig;
use crate::waves::{Depth, SeaConfig, WaveField, WavesError, realise};

/// Knots to m/s.
pub const KNOT: f64 = 1852.0 / 3600.0;

/// Errors reading or running a scenario.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    #[error("reading scenario {path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("scenario {path}: {source}")]
    Parse {
        path: PathBuf,
        source: Box<toml::de::Error>,
    },
    #[error("scenario {path}: key `{key}`: {why}")]
    Invalid {
        path: PathBuf,
        key: &'static str,
        why: String,
    },
    #[error("scenario {path}: sea: {source}")]
    Sea { path: PathBuf, source: WavesError },
    #[error("scenario {path}: {source}")]
    Ship { path: PathBuf, source: ShipError },
    #[error("scenario {path}: {source}")]
    Bem {
        path: PathBuf,
        source: super::bem::BemError,
    },
    #[error("scenario {path}: hull: {why}")]
    Hull { path: PathBuf, why: String },
    #[error("scenario {path}: {source}")]
    Sim { path: PathBuf, source: SimError },
    #[error(
        "unknown built-in scenario `{0}` (known: course-keeping, turning-circle, roll-decay, calm-turning-circle)"
    )]
    UnknownBuiltin(String),
}

/// How the rudder is commanded, as written in TOML.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ControlConfig {
    /// The paper's PID autopilot holding the initial heading; with `course_change_deg`, it
    /// orders that much more (degrees, positive to port, as yaw) from `course_change_at_s` on
    /// (a voyage whose ship turns into another relative sea mid-way).
    Autopilot {
        #[serde(default)]
        course_change_deg: f64,
        #[serde(default)]
        course_change_at_s: f64,
    },
    /// A fixed rudder angle from t = 0 (degrees; positive turns to port). Paper: 35.
    FixedRudder { rudder_deg: f64 },
}

/// Offsets from equilibrium at t = 0 (decay tests).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialConfig {
    /// Heave offset (m), default 0.
    #[serde(default)]
    pub heave: f64,
    /// Roll offset (deg, starboard down +), default 0.
    #[serde(default)]
    pub roll_deg: f64,
    /// Pitch offset (deg, bow down +), default 0.
    #[serde(default)]
    pub pitch_deg: f64,
}

/// One regular wave, `η = a cos(ω t − k·x + φ)` at the ship's initial position (earth
/// origin) at t = 0.
///
/// ```toml
/// [regular_wave]
/// amplitude_m = 0.5
/// omega_rad_s = 0.6
/// heading_deg = 90.0   # as [sea]: 0 head, 90 beam from starboard, 180 following
/// phase_deg = 0.0      # default 0
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RegularWave {
    /// Amplitude `a` (m), > 0.
    pub amplitude_m: f64,
    /// Angular frequency `ω` (rad/s), > 0.
    pub omega_rad_s: f64,
    /// Where the wave comes from relative to the initial heading (degrees, see
    /// [`SeaConfig::heading_deg`]).
    pub heading_deg: f64,
    /// Phase `φ` (degrees), default 0.
    #[serde(default)]
    pub phase_deg: f64,
}

impl RegularWave {
    /// The one-component, deep-water field of this wave for a ship of initial yaw `ship_yaw0`.
    pub fn field(&self, ship_yaw0: f64) -> WaveField {
        let depth = Depth::Deep;
        WaveField {
            depth,
            components: vec![crate::waves::Component {
                amplitude: self.amplitude_m,
                omega: self.omega_rad_s,
                k: crate::waves::dispersion::wavenumber(self.omega_rad_s, depth),
                direction: crate::waves::heading::travel_direction(
                    ship_yaw0,
                    self.heading_deg.to_radians(),
                ),
                phase: self
                    .phase_deg
                    .to_radians()
                    .rem_euclid(std::f64::consts::TAU),
            }],
        }
    }

    /// The first key that is out of range, and why.
    fn invalid(&self) -> Option<(&'static str, String)> {
        let pos = |v: f64| v.is_finite() && v > 0.0;
        if !pos(self.amplitude_m) {
            return Some((
                "regular_wave.amplitude_m",
                format!("must be positive, got {}", self.amplitude_m),
            ));
        }
        if !pos(self.omega_rad_s) || self.omega_rad_s > 20.0 {
            return Some((
                "regular_wave.omega_rad_s",
                format!("must be in (0, 20] rad/s, got {}", self.omega_rad_s),
            ));
        }
        for (key, v) in [
            ("regular_wave.heading_deg", self.heading_deg),
            ("regular_wave.phase_deg", self.phase_deg),
        ] {
            if !v.is_finite() {
                return Some((key, format!("must be a finite angle, got {v}")));
            }
        }
        None
    }
}

/// A scenario file.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioConfig {
    /// Short name; voyages are named `{name}-{run:04}.mcap`.
    pub name: String,
    /// One line for people.
    #[serde(default)]
    pub description: String,
    /// Ship file, relative to this file's directory.
    pub ship: PathBuf,
    /// Approach speed (kn); the propellers are tuned to it in calm water. Paper: 20.
    pub speed_kn: f64,
    /// Recorded duration (s). Paper: 360.
    pub duration: f64,
    /// Output interval (s). Paper: 0.5.
    #[serde(default = "default_output_dt")]
    pub output_dt: f64,
    /// Integration step (s), a whole fraction of `output_dt`. Default 0.1.
    #[serde(default = "default_step")]
    pub step: f64,
    /// Simulated time before t = 0 (s), not recorded: the ship runs straight at speed while
    /// the waves ramp up and the transients die out. Default 60.
    #[serde(default = "default_preroll")]
    pub preroll: f64,
    /// The part of the pre-roll over which the wave amplitudes rise from 0 to 1 (s,
    /// half-cosine). Default 30.
    #[serde(default = "default_ramp")]
    pub ramp: f64,
    pub control: ControlConfig,
    /// The seaway; absent for calm water (and with `regular_wave`).
    #[serde(default)]
    pub sea: Option<SeaConfig>,
    /// One regular wave instead of a seaway (RAO measurement, `shipcast validate --rao`);
    /// not with `sea`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub regular_wave: Option<RegularWave>,
    /// Offsets at t = 0; default none.
    #[serde(default)]
    pub initial: InitialConfig,
    /// A virtual wave sensor on the ship (`/wave_record` in the voyage); default none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sensor: Option<SensorConfig>,
    /// A virtual wave radar on the ship (`/wave_scan` in the voyage: one sweep per rotation
    /// along the ship's simulated track, `waves::radar`); default none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radar: Option<RadarConfig>,
}

fn default_output_dt() -> f64 {
    0.5
}
fn default_step() -> f64 {
    0.1
}
fn default_preroll() -> f64 {
    60.0
}
fn default_ramp() -> f64 {
    30.0
}

/// The built-in files: scenarios by name, the ship and its hull.
const BUILTIN_SCENARIOS: [(&str, &str); 4] = [
    (
        "course-keeping",
        include_str!("../../../../config/scenarios/course-keeping.toml"),
    ),
    (
        "turning-circle",
        include_str!("../../../../config/scenarios/turning-circle.toml"),
    ),
    (
        "roll-decay",
        include_str!("../../../../config/scenarios/roll-decay.toml"),
    ),
    (
        "calm-turning-circle",
        include_str!("../../../../config/scenarios/calm-turning-circle.toml"),
    ),
];
const BUILTIN_HULL: &str = include_str!("../../../../config/hulls/dtmb5415.toml");
/// The built-in ship's BEM database (used when its `[hydrodynamics] model` is `bem`).
const BUILTIN_BEM: &str =
    include_str!("../../../../docs/simulator/bem/capytaine-5415-equilibrium.json");

/// A scenario ready to run: the parsed file, its source text, the ship and the simulator.
#[derive(Debug, Clone)]
pub struct Scenario {
    pub config: ScenarioConfig,
    /// The scenario file as written (for the voyage metadata).
    pub source: String,
    /// Where it came from (a path, or `built-in:NAME`).
    pub origin: PathBuf,
    pub ship: ShipConfig,
    pub simulator: Simulator,
}

impl Scenario {
    /// Reads a scenario file and everything it refers to.
    pub fn load(path: &Path) -> Result<Self, ScenarioError> {
        let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Io {
            path: path.to_owned(),
            source,
        })?;
        let config = parse(&text, path)?;
        let dir = path.parent().unwrap_or(Path::new("."));
        let ship_path = dir.join(&config.ship);
        let ship = ShipConfig::load(&ship_path).map_err(|source| ScenarioError::Ship {
            path: path.to_owned(),
            source,
        })?;
        let hull = Hull::load(&ship.hull).map_err(|e| ScenarioError::Hull {
            path: path.to_owned(),
            why: e.to_string(),
        })?;
        let bem = match (&ship.hydrodynamics.model, &ship.hydrodynamics.database) {
            (HydroModel::Bem, Some(db)) => {
                Some(Arc::new(BemDatabase::load(db).map_err(|source| {
                    ScenarioError::Bem {
                        path: path.to_owned(),
                        source,
                    }
                })?))
            }
            _ => None,
        };
        Self::assemble(config, text, path.to_owned(), ship, hull, bem)
    }

    /// A built-in scenario by name (the files under `config/` compiled into the binary).
    pub fn builtin(name: &str) -> Result<Self, ScenarioError> {
        let text = BUILTIN_SCENARIOS
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, t)| *t)
            .ok_or_else(|| ScenarioError::UnknownBuiltin(name.to_owned()))?;
        let origin = PathBuf::from(format!("built-in:{name}"));
        let config = parse(text, &origin)?;
        let ship =
            ShipConfig::parse(super::ship::DEFAULT_SHIP_TOML, &origin).map_err(|source| {
                ScenarioError::Ship {
                    path: origin.clone(),
                    source,
                }
            })?;
        let hull_origin = Path::new("built-in:config/hulls/dtmb5415.toml");
        let hull = HullTable::from_toml_str(BUILTIN_HULL, hull_origin)
            .and_then(|t| Hull::from_table(&t, hull_origin))
            .map_err(|e| ScenarioError::Hull {
                path: origin.clone(),
                why: e.to_string(),
            })?;
        let bem = match ship.hydrodynamics.model {
            HydroModel::Bem => Some(Arc::new(builtin_bem(&origin)?)),
            HydroModel::Constant => None,
        };
        Self::assemble(config, text.to_owned(), origin, ship, hull, bem)
    }

    /// Names of the built-in scenarios.
    /// The same scenario with the ship's hydrodynamics model replaced by `model` (the BEM
    /// database from the ship file's `[hydrodynamics] database`, or the built-in ship's).
    pub fn with_hydrodynamics(&self, model: HydroModel) -> Result<Self, ScenarioError> {
        let mut ship = self.ship.clone();
        ship.hydrodynamics.model = model;
        let bem = match model {
            HydroModel::Constant => None,
            HydroModel::Bem => Some(match (self.simulator.bem(), &ship.hydrodynamics.database) {
                (Some(db), _) => db.clone(),
                // The built-in ship's database path is relative to a directory it was not
                // read from: its own copy is in the binary.
                (None, _) if self.origin.to_string_lossy().starts_with("built-in:") => {
                    Arc::new(builtin_bem(&self.origin)?)
                }
                (None, Some(path)) => {
                    Arc::new(
                        BemDatabase::load(path).map_err(|source| ScenarioError::Bem {
                            path: self.origin.clone(),
                            source,
                        })?,
                    )
                }
                (None, None) => Arc::new(builtin_bem(&self.origin)?),
            }),
        };
        Self::assemble(
            self.config.clone(),
            self.source.clone(),
            self.origin.clone(),
            ship,
            self.simulator.model().hull.clone(),
            bem,
        )
    }

    /// The same ship and hull with another scenario `config` (a condition of a sweep), checked
    /// as a file would be; its recorded source is `config` as TOML.
    pub fn with_config(&self, config: ScenarioConfig) -> Result<Self, ScenarioError> {
        let text = toml::to_string(&config).map_err(|e| ScenarioError::Invalid {
            path: self.origin.clone(),
            key: "scenario",
            why: format!("cannot be written as TOML: {e}"),
        })?;
        let config = parse(&text, &self.origin)?;
        Self::assemble(
            config,
            text,
            self.origin.clone(),
            self.ship.clone(),
            self.simulator.model().hull.clone(),
            self.simulator.bem().cloned(),
        )
    }

    /// The same scenario with the ship at `speed_kn` (the propellers tuned to it).
    pub fn at_speed(&self, speed_kn: f64) -> Result<Self, ScenarioError> {
        let mut config = self.config.clone();
        config.speed_kn = speed_kn;
        self.with_config(config)
    }

    pub fn builtin_names() -> impl Iterator<Item = &'static str> {
        BUILTIN_SCENARIOS.iter().map(|(n, _)| *n)
    }

    fn assemble(
        config: ScenarioConfig,
        source: String,
        origin: PathBuf,
        ship: ShipConfig,
        hull: Hull,
        bem: Option<Arc<BemDatabase>>,
    ) -> Result<Self, ScenarioError> {
        // MMG reference dimensions: Lpp, and Bwl and Cb at the loaded equilibrium.
        let eq = hydrostatics::equilibrium(&hull, ship.mass_kg(), ship.mass.lcg, ship.water.rho)
            .map_err(|e| ScenarioError::Hull {
                path: origin.clone(),
                why: e.to_string(),
            })?;
        let (lpp, beam, cb) = (hull.lpp, eq.hydrostatics.bwl, eq.hydrostatics.cb);
        let simulator = Simulator::new(&ship, &hull, config.speed_kn * KNOT, lpp, beam, cb, bem)
            .map_err(|source| ScenarioError::Sim {
                path: origin.clone(),
                source,
            })?;
        Ok(Self {
            config,
            source,
            origin,
            ship,
            simulator,
        })
    }

    /// The sea of run `run` of a study with seed `seed` (calm water if the scenario has none).
    pub fn field(&self, seed: u64, run: u64) -> Result<WaveField, ScenarioError> {
        if let Some(w) = &self.config.regular_wave {
            return Ok(w.field(0.0));
        }
        match &self.config.sea {
            None => Ok(WaveField {
                depth: Depth::Deep,
                components: Vec::new(),
            }),
            Some(sea) => {
                realise(sea, 0.0, run_seed(seed, run)).map_err(|source| ScenarioError::Sea {
                    path: self.origin.clone(),
                    source,
                })
            }
        }
    }

    /// The run specification for a given sea.
    pub fn spec(&self, field: WaveField) -> RunSpec {
        let c = &self.config;
        RunSpec {
            field,
            speed: c.speed_kn * KNOT,
            duration: c.duration,
            output_dt: c.output_dt,
            step: c.step,
            preroll: c.preroll,
            ramp: c.ramp,
            control: match c.control {
                ControlConfig::Autopilot {
                    course_change_deg,
                    course_change_at_s,
                } => Control::Autopilot {
                    heading: 0.0,
                    change: (course_change_deg != 0.0)
                        .then(|| (course_change_at_s, course_change_deg.to_radians())),
                },
                ControlConfig::FixedRudder { rudder_deg } => Control::FixedRudder {
                    angle: rudder_deg.to_radians(),
                },
            },
            offsets: Offsets {
                heave: c.initial.heave,
                roll: c.initial.roll_deg.to_radians(),
                pitch: c.initial.pitch_deg.to_radians(),
            },
            mooring: None,
        }
    }

    /// The wave-sensor samples of a simulated run (`run` index `run` of a study seeded
    /// `seed`), `None` if the scenario has no `[sensor]`.
    pub fn sensor_samples(
        &self,
        seed: u64,
        run: u64,
        result: &super::sim::Run,
    ) -> Option<Vec<SensorSample>> {
        let cfg = self.config.sensor.as_ref()?;
        Some(sensor::sample(
            cfg,
            &result.field,
            &result.samples,
            run_seed(seed, run),
        ))
    }

    /// Simulates run `run` of a study with seed `seed`.
    pub fn run(&self, seed: u64, run: u64) -> Result<super::sim::Run, ScenarioError> {
        let field = self.field(seed, run)?;
        self.simulator
            .run(&self.spec(field))
            .map_err(|source| ScenarioError::Sim {
                path: self.origin.clone(),
                source,
            })
    }
}

/// The seed of run `run` in a study seeded `seed`: SplitMix64 of both, so neighbouring runs and
/// neighbouring study seeds give unrelated seas.
/// The built-in ship's BEM database.
fn builtin_bem(origin: &Path) -> Result<BemDatabase, ScenarioError> {
    BemDatabase::parse(
        BUILTIN_BEM,
        "built-in:docs/simulator/bem/capytaine-5415-equilibrium.json",
    )
    .map_err(|source| ScenarioError::Bem {
        path: origin.to_owned(),
        source,
    })
}

pub fn run_seed(seed: u64, run: u64) -> u64 {
    fn mix(mut z: u64) -> u64 {
        z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    mix(seed ^ mix(run))
}

/// `radar.KEY` of a [`RadarConfig`] key (the scenario error names the table).
fn radar_key(key: &'static str) -> &'static str {
    match key {
        "height_m" => "radar.height_m",
        "rotation_period_s" => "radar.rotation_period_s",
        "range_min_m" => "radar.range_min_m",
        "range_max_m" => "radar.range_max_m",
        "range_cell_m" => "radar.range_cell_m",
        "azimuth_step_deg" => "radar.azimuth_step_deg",
        "sector_center_deg" => "radar.sector_center_deg",
        "sector_width_deg" => "radar.sector_width_deg",
        "noise" => "radar.noise",
        _ => "radar",
    }
}

fn parse(text: &str, origin: &Path) -> Result<ScenarioConfig, ScenarioError> {
    let c: ScenarioConfig = toml::from_str(text).map_err(|source| ScenarioError::Parse {
        path: origin.to_owned(),
        source: Box::new(source),
    })?;
    let invalid = |key: &'static str, why: String| ScenarioError::Invalid {
        path: origin.to_owned(),
        key,
        why,
    };
    if c.name.is_empty() || c.name.contains(['/', '\\']) {
        return Err(invalid(
            "name",
            "must be non-empty and contain no slash".into(),
        ));
    }
    for (key, v) in [
        ("duration", c.duration),
        ("output_dt", c.output_dt),
        ("step", c.step),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(invalid(key, format!("must be positive, got {v}")));
        }
    }
    if !(c.speed_kn.is_finite() && c.speed_kn >= 0.0) {
        return Err(invalid(
            "speed_kn",
            format!("must be non-negative, got {}", c.speed_kn),
        ));
    }
    let ratio = c.output_dt / c.step;
    if (ratio - ratio.round()).abs() > 1e-9 {
        return Err(invalid(
            "step",
            format!(
                "output_dt {} must be a whole number of steps {}",
                c.output_dt, c.step
            ),
        ));
    }
    if !(c.preroll.is_finite() && c.preroll >= 0.0) {
        return Err(invalid(
            "preroll",
            format!("must be non-negative, got {}", c.preroll),
        ));
    }
    if !(c.ramp.is_finite() && c.ramp >= 0.0 && c.ramp <= c.preroll) {
        return Err(invalid(
            "ramp",
            format!("must lie in [0, preroll = {}], got {}", c.preroll, c.ramp),
        ));
    }
    if let ControlConfig::FixedRudder { rudder_deg } = c.control
        && !(rudder_deg.is_finite() && rudder_deg.abs() <= 35.0)
    {
        return Err(invalid(
            "control.rudder_deg",
            format!("must lie in [−35, 35], got {rudder_deg}"),
        ));
    }
    if let Some(sensor) = &c.sensor
        && let Err((key, why)) = sensor.validate()
    {
        return Err(invalid(key, why));
    }
    if let Some(radar) = &c.radar
        && let Err(crate::waves::radar::RadarError::Config { key, reason }) = radar.validate()
    {
        return Err(ScenarioError::Invalid {
            path: origin.to_owned(),
            key: radar_key(key),
            why: reason,
        });
    }
    if let Some(w) = &c.regular_wave {
        if c.sea.is_some() {
            return Err(invalid(
                "regular_wave",
                "a scenario has either [sea] or [regular_wave], not both".into(),
            ));
        }
        if let Some((key, why)) = w.invalid() {
            return Err(invalid(key, why));
        }
    }
    if let Some(sea) = &c.sea {
        sea.validate().map_err(|source| ScenarioError::Sea {
            path: origin.to_owned(),
            source,
        })?;
    }
    Ok(c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn run_seeds_differ_and_repeat() {
        assert_eq!(run_seed(1, 0), run_seed(1, 0));
        assert_ne!(run_seed(1, 0), run_seed(1, 1));
        assert_ne!(run_seed(1, 0), run_seed(2, 0));
    }

    #[test]
    fn every_builtin_scenario_parses() {
        for (name, text) in BUILTIN_SCENARIOS {
            let c = parse(text, Path::new(name)).unwrap();
            assert_eq!(c.name, name);
        }
    }

    #[test]
    fn a_regular_wave_is_one_component_and_excludes_a_sea() {
        let roll = BUILTIN_SCENARIOS
            .iter()
            .find(|(n, _)| *n == "roll-decay")
            .unwrap()
            .1;
        let text = format!(
            "{roll}\n[regular_wave]\namplitude_m = 0.5\nomega_rad_s = 0.6\nheading_deg = 90.0\n"
        );
        let c = parse(&text, Path::new("r.toml")).unwrap();
        let f = c.regular_wave.unwrap().field(0.0);
        assert_eq!(f.components.len(), 1);
        // From starboard abeam (90°) a wave travels to port: earth +y for a ship heading +x.
        assert!((f.components[0].direction - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        let bad = text.replace("amplitude_m = 0.5", "amplitude_m = -0.5");
        let err = parse(&bad, Path::new("r.toml")).unwrap_err().to_string();
        assert!(err.contains("`regular_wave.amplitude_m`"), "{err}");
        let course = BUILTIN_SCENARIOS[0].1;
        let both = format!(
            "{course}\n[regular_wave]\namplitude_m = 0.5\nomega_rad_s = 0.6\nheading_deg = 90.0\n"
        );
        let err = parse(&both, Path::new("r.toml")).unwrap_err().to_string();
        assert!(
            err.contains("`regular_wave`") && err.contains("not both"),
            "{err}"
        );
    }

    #[test]
    fn a_bad_key_is_named() {
        let text = BUILTIN_SCENARIOS[0]
            .1
            .replace("duration = 360.0", "duration = -1.0");
        let err = parse(&text, Path::new("x.toml")).unwrap_err().to_string();
        assert!(err.contains("`duration`"), "{err}");
        let text = BUILTIN_SCENARIOS[0].1.replace("speed_kn", "speed_knots");
        let err = parse(&text, Path::new("x.toml")).unwrap_err().to_string();
        assert!(err.contains("speed_knots"), "{err}");
    }
}
