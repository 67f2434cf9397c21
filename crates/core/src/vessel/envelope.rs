//! The operating envelope as voyages: a sweep file names the conditions a ship meets — relative
//! wave direction, speed, sea state, crest length, manoeuvre — as a grid of cells (each scored
//! apart: where does the forecast hold?) and as ranges to draw from (training voyages, each its
//! own condition, so a network sees the envelope continuously rather than at the grid's nodes).
//!
//! ```toml
//! name = "envelope"
//! course_keeping = "../course-keeping.toml"   # base scenarios (timing, control, ship),
//! turning = "../turning-circle.toml"          # relative to this file
//!
//! [grid]
//! heading_deg = [0, 45, 90, 135, 180]
//! speed_kn = [5, 12.5, 20, 25]
//! seas = [{ hs = 2.0, tp = 7.0 }, { hs = 4.5, tp = 11.0 }, { hs = 7.5, tp = 15.0 }]
//! spreading_s = [0, 5, 30]                    # 0: long-crested
//! manoeuvres = ["course_keeping", "turning"]
//!
//! [draw]
//! heading_deg = [0, 180]
//! speed_kn = [5, 25]
//! hs = [2, 8]
//! tp_per_sqrt_hs = [4.5, 5.5]                 # Tp = c √Hs, c uniform (fully developed ≈ 5)
//! spreading_s = [5, 30]                       # log-uniform
//! long_crested_share = 0.25
//! turning_share = 0.3
//! ```
//!
//! A condition replaces the base scenario's speed (the propellers retuned), its sea (a
//! Bretschneider spectrum, the base's component count) and, for a turn, takes the turning base;
//! the voyage's metadata records the resulting scenario, so each voyage says what it was.

use std::path::{Path, PathBuf};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha20Rng;
use serde::{Deserialize, Serialize};

use super::scenario::{Scenario, ScenarioError};
use crate::waves::{SeaConfig, Spectrum, Spreading};

/// Which base scenario a condition runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Manoeuvre {
    CourseKeeping,
    Turning,
}

impl Manoeuvre {
    pub fn short(self) -> &'static str {
        match self {
            Self::CourseKeeping => "ck",
            Self::Turning => "tc",
        }
    }
}

/// A sea state of the grid.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SeaState {
    /// Significant wave height (m).
    pub hs: f64,
    /// Peak period (s).
    pub tp: f64,
}

/// The grid of cells.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Grid {
    /// Where the waves come from relative to the bow (deg: 0 head, 90 beam from starboard,
    /// 180 following).
    pub heading_deg: Vec<f64>,
    pub speed_kn: Vec<f64>,
    pub seas: Vec<SeaState>,
    /// cos-2s exponents; 0 is long-crested.
    pub spreading_s: Vec<f64>,
    pub manoeuvres: Vec<Manoeuvre>,
}

/// The ranges training voyages are drawn from (each `[lo, hi]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Draw {
    pub heading_deg: [f64; 2],
    pub speed_kn: [f64; 2],
    pub hs: [f64; 2],
    /// `Tp / √Hs` (s/√m), uniform: about 5 for a fully developed sea, less for a young one.
    pub tp_per_sqrt_hs: [f64; 2],
    /// cos-2s exponent, log-uniform.
    pub spreading_s: [f64; 2],
    /// Share of voyages that are long-crested instead.
    pub long_crested_share: f64,
    /// Share of voyages that are turning circles.
    pub turning_share: f64,
}

/// A sweep file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepConfig {
    pub name: String,
    #[serde(default)]
    pub description: String,
    /// The course-keeping base scenario, relative to this file.
    pub course_keeping: PathBuf,
    /// The turning base scenario, relative to this file.
    pub turning: PathBuf,
    pub grid: Grid,
    pub draw: Draw,
}

/// One condition of the envelope.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Condition {
    pub manoeuvre: Manoeuvre,
    pub heading_deg: f64,
    pub speed_kn: f64,
    pub hs: f64,
    pub tp: f64,
    /// cos-2s exponent; `None` long-crested.
    pub spreading_s: Option<f64>,
}

impl Condition {
    /// A name for a directory or a voyage: `ck-h135-v20-hs7.5-tp15-lc` (`-s10` short-crested).
    pub fn name(&self) -> String {
        let crest = match self.spreading_s {
            None => "lc".to_owned(),
            Some(s) => format!("s{}", trim(s)),
        };
        format!(
            "{}-h{}-v{}-hs{}-tp{}-{crest}",
            self.manoeuvre.short(),
            trim(self.heading_deg),
            trim(self.speed_kn),
            trim(self.hs),
            trim(self.tp)
        )
    }

    /// One line for people.
    pub fn describe(&self) -> String {
        let crest = match self.spreading_s {
            None => "long-crested".to_owned(),
            Some(s) => format!("cos-2s s = {s:.3}"),
        };
        format!(
            "{}: Bretschneider Hs {:.2} m, Tp {:.2} s, {crest}, waves from {:.1}°, {:.1} kn",
            match self.manoeuvre {
                Manoeuvre::CourseKeeping => "course keeping",
                Manoeuvre::Turning => "turning circle",
            },
            self.hs,
            self.tp,
            self.heading_deg,
            self.speed_kn
        )
    }

    /// The condition's sea, with `components` components.
    pub fn sea(&self, components: usize) -> SeaConfig {
        let mut sea = SeaConfig::new(
            Spectrum::Bretschneider {
                hs: self.hs,
                tp: self.tp,
            },
            self.heading_deg,
        );
        sea.components = components;
        sea.spreading = match self.spreading_s {
            None => Spreading::LongCrested,
            Some(s) => Spreading::Cos2s { s },
        };
        sea
    }
}

/// `v` without trailing zeros (`7.5`, `15`).
fn trim(v: f64) -> String {
    let s = format!("{v:.2}");
    s.trim_end_matches('0').trim_end_matches('.').to_owned()
}

/// A loaded sweep: the file and its two base scenarios.
#[derive(Debug, Clone)]
pub struct Sweep {
    pub config: SweepConfig,
    pub path: PathBuf,
    pub course_keeping: Scenario,
    pub turning: Scenario,
}

impl Sweep {
    /// Reads and checks a sweep file; errors name the key.
    pub fn load(path: &Path) -> Result<Self, ScenarioError> {
        let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Io {
            path: path.to_owned(),
            source,
        })?;
        let config: SweepConfig = toml::from_str(&text).map_err(|e| ScenarioError::Parse {
            path: path.to_owned(),
            source: Box::new(e),
        })?;
        validate(&config, path)?;
        let dir = path.parent().unwrap_or(Path::new("."));
        let course_keeping = Scenario::load(&dir.join(&config.course_keeping))?;
        let turning = Scenario::load(&dir.join(&config.turning))?;
        Ok(Self {
            config,
            path: path.to_owned(),
            course_keeping,
            turning,
        })
    }

    /// Every cell of the grid, manoeuvre outermost, then sea, crest, heading, speed.
    pub fn cells(&self) -> Vec<Condition> {
        let g = &self.config.grid;
        let mut out = Vec::new();
        for &manoeuvre in &g.manoeuvres {
            for sea in &g.seas {
                for &s in &g.spreading_s {
                    for &heading_deg in &g.heading_deg {
                        for &speed_kn in &g.speed_kn {
                            out.push(Condition {
                                manoeuvre,
                                heading_deg,
                                speed_kn,
                                hs: sea.hs,
                                tp: sea.tp,
                                spreading_s: (s > 0.0).then_some(s),
                            });
                        }
                    }
                }
            }
        }
        out
    }

    /// The condition of training voyage `run` of a set seeded `seed`: its own ChaCha20 stream
    /// (apart from the sea's), so a voyage's condition does not depend on how many were drawn.
    pub fn draw(&self, seed: u64, run: u64) -> Condition {
        let d = &self.config.draw;
        let mut rng = ChaCha20Rng::seed_from_u64(super::scenario::run_seed(seed ^ DRAW_SALT, run));
        let mut uniform = |r: [f64; 2]| r[0] + (r[1] - r[0]) * rng.random::<f64>();
        let manoeuvre = if uniform([0.0, 1.0]) < d.turning_share {
            Manoeuvre::Turning
        } else {
            Manoeuvre::CourseKeeping
        };
        let heading_deg = uniform(d.heading_deg);
        let speed_kn = uniform(d.speed_kn);
        let hs = uniform(d.hs);
        let tp = uniform(d.tp_per_sqrt_hs) * hs.sqrt();
        let long = uniform([0.0, 1.0]) < d.long_crested_share;
        let log_s = uniform([d.spreading_s[0].ln(), d.spreading_s[1].ln()]);
        Condition {
            manoeuvre,
            heading_deg,
            speed_kn,
            hs,
            tp,
            spreading_s: (!long).then(|| log_s.exp()),
        }
    }

    /// The scenario of `condition`: the manoeuvre's base at the condition's speed with its
    /// sea, named `name`; its recorded source is the resulting scenario.
    pub fn scenario(&self, condition: &Condition, name: &str) -> Result<Scenario, ScenarioError> {
        let base = match condition.manoeuvre {
            Manoeuvre::CourseKeeping => &self.course_keeping,
            Manoeuvre::Turning => &self.turning,
        };
        let components = base
            .config
            .sea
            .as_ref()
            .map_or(crate::waves::DEFAULT_COMPONENTS, |s| s.components);
        let mut config = base.config.clone();
        config.name = name.to_owned();
        config.description = condition.describe();
        config.speed_kn = condition.speed_kn;
        config.sea = Some(condition.sea(components));
        config.regular_wave = None;
        base.with_config(config)
    }
}

/// Keeps the draws' stream apart from the seas' (which use `run_seed(seed, run)` itself).
const DRAW_SALT: u64 = 0x656e_7665_6c6f_7065; // "envelope"

fn validate(c: &SweepConfig, path: &Path) -> Result<(), ScenarioError> {
    let err = |key: &'static str, why: String| {
        Err(ScenarioError::Invalid {
            path: path.to_owned(),
            key,
            why,
        })
    };
    let g = &c.grid;
    for (key, values, lo, hi) in [
        ("grid.heading_deg", &g.heading_deg, 0.0, 180.0),
        ("grid.speed_kn", &g.speed_kn, 0.5, 40.0),
        ("grid.spreading_s", &g.spreading_s, 0.0, 1.0e4),
    ] {
        if values.is_empty() {
            return err(key, "must list at least one value".into());
        }
        if let Some(v) = values
            .iter()
            .find(|v| !(v.is_finite() && **v >= lo && **v <= hi))
        {
            return err(key, format!("{v} is outside [{lo}, {hi}]"));
        }
    }
    if g.seas.is_empty() {
        return err("grid.seas", "must list at least one sea state".into());
    }
    if let Some(s) = g
        .seas
        .iter()
        .find(|s| !(s.hs.is_finite() && s.hs > 0.0 && s.tp.is_finite() && s.tp > 0.0))
    {
        return err(
            "grid.seas",
            format!("hs {} m, tp {} s: both must be > 0", s.hs, s.tp),
        );
    }
    if g.manoeuvres.is_empty() {
        return err("grid.manoeuvres", "must list at least one manoeuvre".into());
    }
    let d = &c.draw;
    for (key, r, lo, hi) in [
        ("draw.heading_deg", d.heading_deg, 0.0, 180.0),
        ("draw.speed_kn", d.speed_kn, 0.5, 40.0),
        ("draw.hs", d.hs, 0.1, 20.0),
        ("draw.tp_per_sqrt_hs", d.tp_per_sqrt_hs, 1.0, 20.0),
        ("draw.spreading_s", d.spreading_s, 0.1, 1.0e4),
    ] {
        if !(r.iter().all(|v| v.is_finite() && *v >= lo && *v <= hi) && r[0] <= r[1]) {
            return err(
                key,
                format!(
                    "[{}, {}] must be an increasing range inside [{lo}, {hi}]",
                    r[0], r[1]
                ),
            );
        }
    }
    for (key, v) in [
        ("draw.long_crested_share", d.long_crested_share),
        ("draw.turning_share", d.turning_share),
    ] {
        if !(0.0..=1.0).contains(&v) {
            return err(key, format!("{v} is not a share in [0, 1]"));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const FILE: &str = "../../config/scenarios/envelope/sweep.toml";

    fn sweep() -> Sweep {
        Sweep::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join(FILE)).expect("the sweep loads")
    }

    #[test]
    fn the_grid_crosses_every_axis_and_names_are_unique() {
        let s = sweep();
        let g = &s.config.grid;
        let cells = s.cells();
        assert_eq!(
            cells.len(),
            g.heading_deg.len()
                * g.speed_kn.len()
                * g.seas.len()
                * g.spreading_s.len()
                * g.manoeuvres.len()
        );
        let mut names: Vec<String> = cells.iter().map(Condition::name).collect();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), cells.len());
        assert!(
            names.contains(&"ck-h135-v20-hs7.5-tp15-lc".to_owned()),
            "{names:?}"
        );
    }

    #[test]
    fn draws_stay_in_their_ranges_and_repeat() {
        let s = sweep();
        let d = &s.config.draw;
        let draws: Vec<Condition> = (0..400).map(|r| s.draw(7, r)).collect();
        assert_eq!(
            draws[17],
            s.draw(7, 17),
            "the same seed and run, another condition"
        );
        assert_ne!(draws[17], s.draw(8, 17));
        let inside = |v: f64, r: [f64; 2]| v >= r[0] && v <= r[1];
        for c in &draws {
            assert!(inside(c.heading_deg, d.heading_deg) && inside(c.speed_kn, d.speed_kn));
            assert!(inside(c.hs, d.hs));
            let c_tp = c.tp / c.hs.sqrt();
            assert!(inside(c_tp, d.tp_per_sqrt_hs), "{c:?}");
            if let Some(x) = c.spreading_s {
                assert!(inside(x, d.spreading_s));
            }
        }
        let share = |f: &dyn Fn(&Condition) -> bool| {
            draws.iter().filter(|c| f(c)).count() as f64 / draws.len() as f64
        };
        let turning = share(&|c| c.manoeuvre == Manoeuvre::Turning);
        let long = share(&|c| c.spreading_s.is_none());
        assert!(
            (turning - d.turning_share).abs() < 0.07,
            "turning {turning}"
        );
        assert!(
            (long - d.long_crested_share).abs() < 0.07,
            "long-crested {long}"
        );
        let head = share(&|c| c.heading_deg < 45.0);
        assert!((head - 0.25).abs() < 0.07, "head seas {head}");
    }

    #[test]
    fn a_conditions_scenario_has_its_speed_sea_and_manoeuvre() {
        let s = sweep();
        let c = Condition {
            manoeuvre: Manoeuvre::Turning,
            heading_deg: 60.0,
            speed_kn: 12.0,
            hs: 3.0,
            tp: 8.5,
            spreading_s: Some(10.0),
        };
        let sc = s.scenario(&c, "x").expect("runs");
        assert_eq!(sc.config.speed_kn, 12.0);
        assert!(matches!(
            sc.config.control,
            super::super::scenario::ControlConfig::FixedRudder { .. }
        ));
        let sea = sc.config.sea.as_ref().expect("a sea");
        assert_eq!(sea.heading_deg, 60.0);
        assert_eq!(sea.spreading, Spreading::Cos2s { s: 10.0 });
        assert!(sc.source.contains("speed_kn = 12.0"), "{}", sc.source);
        // The propellers were retuned to the speed: slower than the 20 kn base's.
        assert!(sc.simulator.model().rps < s.turning.simulator.model().rps);
    }

    #[test]
    fn a_bad_range_is_named() {
        let dir = tempfile::tempdir().expect("tmp");
        let text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join(FILE))
            .expect("sweep")
            .replace("hs = [2.0, 8.0]", "hs = [8.0, 2.0]")
            .replace(
                "\"../",
                &format!("\"{}/../../config/scenarios/", env!("CARGO_MANIFEST_DIR")),
            );
        let p = dir.path().join("sweep.toml");
        std::fs::write(&p, text).expect("write");
        let e = Sweep::load(&p).expect_err("a decreasing range");
        assert!(e.to_string().contains("draw.hs"), "{e}");
    }
}
