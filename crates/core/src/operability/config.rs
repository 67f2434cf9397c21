//! Named points and operations with their limits, as the onboard configuration gives them
//! (`[points]`, `[operations.<name>]`; the defaults with their sources are in
//! `config/operability.toml`), checked once at load with errors that name the key.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::kinematics::PointMotion;

/// A quantity at a point, in the unit a limit is written in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Quantity {
    /// m: heave plus what roll and pitch add at the point.
    VerticalDisplacement,
    /// m/s (the deck's heave rate).
    VerticalVelocity,
    /// g.
    VerticalAcceleration,
    /// g: the specific force across the deck (with the heel's share of gravity).
    LateralAcceleration,
    /// deg.
    Roll,
    /// deg.
    Pitch,
    /// deg: the deck's tilt from horizontal, `acos(cos φ cos θ)`.
    Inclination,
}

impl Quantity {
    pub const ALL: [Quantity; 7] = [
        Quantity::VerticalDisplacement,
        Quantity::VerticalVelocity,
        Quantity::VerticalAcceleration,
        Quantity::LateralAcceleration,
        Quantity::Roll,
        Quantity::Pitch,
        Quantity::Inclination,
    ];

    /// The name in configs, payloads and reports (`msg::QUANTITIES`, whose code is the
    /// position in [`Quantity::ALL`]).
    pub fn as_str(self) -> &'static str {
        shipcast_msg::QUANTITIES[self.code() as usize].0
    }

    /// The unit of a limit's `value`.
    pub fn unit(self) -> &'static str {
        shipcast_msg::QUANTITIES[self.code() as usize].1
    }

    /// The code in the `/operability` payload (its position in [`Quantity::ALL`] and in
    /// `msg::QUANTITIES`).
    pub fn code(self) -> u32 {
        self as u32
    }

    /// The quantity's series in a point's motion.
    pub fn series(self, m: &PointMotion) -> &[f64] {
        match self {
            Quantity::VerticalDisplacement => &m.vertical_displacement,
            Quantity::VerticalVelocity => &m.vertical_velocity,
            Quantity::VerticalAcceleration => &m.vertical_acceleration,
            Quantity::LateralAcceleration => &m.lateral_acceleration,
            Quantity::Roll => &m.roll,
            Quantity::Pitch => &m.pitch,
            Quantity::Inclination => &m.inclination,
        }
    }
}

/// How a limit bounds a quantity over the operation's window.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Measure {
    /// `|q(t)| ≤ value` at every sample of the window.
    Amplitude,
    /// The RMS of `q` over every window-long stretch (about zero, so a steady heel counts)
    /// `≤ value`.
    Rms,
}

impl Measure {
    /// The code in the `/operability` payload (`msg::MEASURE_AMPLITUDE`, `msg::MEASURE_RMS`).
    pub fn code(self) -> u32 {
        match self {
            Measure::Amplitude => shipcast_msg::MEASURE_AMPLITUDE,
            Measure::Rms => shipcast_msg::MEASURE_RMS,
        }
    }
}

/// One limit of an operation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Limit {
    pub quantity: Quantity,
    pub measure: Measure,
    /// In the quantity's unit ([`Quantity::unit`]), > 0.
    pub value: f64,
    /// Where the number comes from (shown in reports; free text).
    #[serde(default)]
    pub source: String,
}

/// An operation: where, how long, how sure, within which limits.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Operation {
    /// A key of `[points]`.
    pub point: String,
    /// The quiet time the operation needs (s), > 0 and within the forecast horizon.
    pub window_s: f64,
    /// The probability with which every limit must hold over the window, in (0, 1].
    pub probability: f64,
    pub limits: Vec<Limit>,
}

/// `[points]` and `[operations.<name>]` of the onboard configuration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OperabilityConfig {
    /// Body offsets from the CG (m; x forward, y to port, z up).
    #[serde(default)]
    pub points: BTreeMap<String, [f64; 3]>,
    #[serde(default)]
    pub operations: BTreeMap<String, Operation>,
    /// Span of the local polynomial fit that gives velocities and accelerations (s).
    #[serde(default = "default_derivative_window_s")]
    pub derivative_window_s: f64,
}

fn default_derivative_window_s() -> f64 {
    4.0
}

/// A configuration value that is wrong, with the key that holds it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{key}: {reason}")]
pub struct ConfigError {
    pub key: String,
    pub reason: String,
}

/// The defaults, with the source of every number in its comments.
pub const DEFAULTS_TOML: &str = include_str!("../../../../config/operability.toml");

impl OperabilityConfig {
    /// The built-in defaults (`config/operability.toml`).
    pub fn defaults() -> Self {
        let c: Self = toml::from_str(DEFAULTS_TOML).expect("config/operability.toml parses");
        c.check(f64::INFINITY)
            .expect("config/operability.toml is valid");
        c
    }

    /// Checks every value; `horizon_s` is the forecast's horizon (a window must fit in it).
    /// Keys in errors are as written in the file (`operations.crane_lift.limits[1].value`).
    pub fn check(&self, horizon_s: f64) -> Result<(), ConfigError> {
        use shipcast_msg::{MAX_LIMITS, MAX_OPERATIONS, NAME_BYTES};
        let err = |key: String, reason: String| Err(ConfigError { key, reason });
        // What the `/operability` payload holds.
        if self.operations.len() > MAX_OPERATIONS {
            return err(
                "operations".into(),
                format!(
                    "{} operations: /operability holds at most {MAX_OPERATIONS}",
                    self.operations.len()
                ),
            );
        }
        let long = |name: &str| name.len() >= NAME_BYTES;
        for (name, r) in &self.points {
            if name.is_empty() {
                return err("points".into(), "a point needs a name".into());
            }
            if long(name) {
                return err(
                    format!("points.{name}"),
                    format!("the name is longer than {} bytes", NAME_BYTES - 1),
                );
            }
            if let Some(i) = r.iter().position(|v| !v.is_finite() || v.abs() > 1000.0) {
                return err(
                    format!("points.{name}[{i}]"),
                    format!("{} m is not a body offset (finite, within ±1000 m)", r[i]),
                );
            }
        }
        if !(self.derivative_window_s.is_finite()
            && (1.0..=30.0).contains(&self.derivative_window_s))
        {
            return err(
                "derivative_window_s".into(),
                format!("{} s: must be within 1..=30 s", self.derivative_window_s),
            );
        }
        for (name, op) in &self.operations {
            let key = |k: &str| format!("operations.{name}.{k}");
            if long(name) {
                return err(
                    format!("operations.{name}"),
                    format!("the name is longer than {} bytes", NAME_BYTES - 1),
                );
            }
            if !self.points.contains_key(&op.point) {
                let known: Vec<&str> = self.points.keys().map(String::as_str).collect();
                return err(
                    key("point"),
                    format!("no point {:?} in [points] (known: {known:?})", op.point),
                );
            }
            if !(op.window_s.is_finite() && op.window_s > 0.0) {
                return err(
                    key("window_s"),
                    format!("{} s is not positive", op.window_s),
                );
            }
            if op.window_s > horizon_s {
                return err(
                    key("window_s"),
                    format!(
                        "{} s is longer than the forecast horizon ({horizon_s} s)",
                        op.window_s
                    ),
                );
            }
            if !(op.probability > 0.0 && op.probability <= 1.0) {
                return err(
                    key("probability"),
                    format!("{} is not a probability in (0, 1]", op.probability),
                );
            }
            if op.limits.is_empty() {
                return err(
                    key("limits"),
                    "an operation needs at least one limit".into(),
                );
            }
            if op.limits.len() > MAX_LIMITS {
                return err(
                    key("limits"),
                    format!(
                        "{} limits: /operability holds at most {MAX_LIMITS} per operation",
                        op.limits.len()
                    ),
                );
            }
            for (i, l) in op.limits.iter().enumerate() {
                if !(l.value.is_finite() && l.value > 0.0) {
                    return err(
                        key(&format!("limits[{i}].value")),
                        format!("{} {} is not a positive limit", l.value, l.quantity.unit()),
                    );
                }
            }
        }
        Ok(())
    }

    /// Parses and checks a TOML text with `[points]` and `[operations.*]` tables.
    pub fn from_toml(text: &str, horizon_s: f64) -> Result<Self, ConfigError> {
        let c: Self = toml::from_str(text).map_err(|e| ConfigError {
            key: e
                .span()
                .map(|s| format!("bytes {}..{}", s.start, s.end))
                .unwrap_or_else(|| "operability".into()),
            reason: e.message().to_string(),
        })?;
        c.check(horizon_s)?;
        Ok(c)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_defaults_parse_and_name_their_sources() {
        let c = OperabilityConfig::defaults();
        assert!(c.operations.contains_key("helicopter_landing"));
        assert!(c.operations.contains_key("crane_lift"));
        assert!(c.operations.contains_key("boat_launch"));
        for (name, op) in &c.operations {
            for l in &op.limits {
                assert!(
                    !l.source.is_empty(),
                    "{name}: {:?} has no source",
                    l.quantity
                );
            }
        }
    }

    #[test]
    fn errors_name_the_key() {
        let base = OperabilityConfig::defaults();
        let mut c = base.clone();
        c.operations.get_mut("crane_lift").unwrap().limits[0].value = -1.0;
        let e = c.check(60.0).unwrap_err();
        assert_eq!(e.key, "operations.crane_lift.limits[0].value");
        let mut c = base.clone();
        c.operations.get_mut("boat_launch").unwrap().point = "mast".into();
        assert_eq!(
            c.check(60.0).unwrap_err().key,
            "operations.boat_launch.point"
        );
        let mut c = base.clone();
        c.operations.get_mut("helicopter_landing").unwrap().window_s = 90.0;
        let e = c.check(60.0).unwrap_err();
        assert_eq!(e.key, "operations.helicopter_landing.window_s");
        assert!(e.reason.contains("horizon"), "{e}");
        let mut c = base.clone();
        c.operations
            .get_mut("helicopter_landing")
            .unwrap()
            .probability = 1.5;
        assert_eq!(
            c.check(60.0).unwrap_err().key,
            "operations.helicopter_landing.probability"
        );
        let mut c = base;
        c.points.insert("bad".into(), [f64::NAN, 0.0, 0.0]);
        assert_eq!(c.check(60.0).unwrap_err().key, "points.bad[0]");
        let e = OperabilityConfig::from_toml("[points]\nhelideck = [1, 2]\n", 60.0).unwrap_err();
        assert!(e.to_string().contains("bytes"), "{e}");
        let e = OperabilityConfig::from_toml(
            "[operations.x]\npoint = \"p\"\nwindow_s = 1\nprobability = 0.9\nlimits = [{ quantity = \"heave_rate\", measure = \"rms\", value = 1 }]\n",
            60.0,
        )
        .unwrap_err();
        assert!(e.reason.contains("heave_rate"), "{e}");
    }
}
