//! The ship's state: the `/ship_state` payload ([`ShipState`]) and its JSON twin
//! ([`ShipStateJson`]), with one conversion each way and the twin's validation.

#[cfg(feature = "iceoryx2")]
use iceoryx2::prelude::*;
use serde::{Deserialize, Serialize};

use super::check::{
    ConversionError, MAX_POSITION, ValidationError, check_time, f64_or_null, finite, within,
};

/// Version of the ship-state message this build reads and writes.
pub const SHIP_STATE_VERSION: u32 = 1;
/// JSON Schema (draft 2020-12) of the `/ship_state` channel's messages ([`ShipStateJson`]).
pub const SHIP_STATE_SCHEMA: &str = include_str!("../schemas/ship_state.schema.json");
/// Schema name of [`SHIP_STATE_SCHEMA`] (MCAP schema record name and the payload's type name
/// with `.` for `::`).
pub const SHIP_STATE_SCHEMA_NAME: &str = "shipcast.ShipState.v1";

/// Bits of [`ShipState::validity`]: a set bit says the quantities it names were measured or
/// computed; a clear bit says they are unknown (carried as 0, to be ignored).
pub mod validity {
    /// Horizontal position `x`, `y`.
    pub const POSITION_XY: u32 = 1 << 0;
    /// Vertical position `z` (heave).
    pub const HEAVE: u32 = 1 << 1;
    /// Roll and pitch angles.
    pub const ROLL_PITCH: u32 = 1 << 2;
    /// Yaw angle.
    pub const YAW: u32 = 1 << 3;
    /// Body linear velocities `u`, `v`, `w`.
    pub const LINEAR_VELOCITY: u32 = 1 << 4;
    /// Body angular velocities `p`, `q`, `r`.
    pub const ANGULAR_VELOCITY: u32 = 1 << 5;
    /// Rudder angle.
    pub const RUDDER: u32 = 1 << 6;
    /// Every quantity valid (a simulator sets this).
    pub const ALL: u32 = (1 << 7) - 1;
}
/// The ship's 6-DoF state at data time `t` (iceoryx2 payload, 128 bytes).
///
/// Earth frame right-handed with z up; body frame x forward, y to port, z up; Euler angles
/// z-y-x (yaw, pitch, roll); `yaw` is continuous (not wrapped). Every value is finite; a
/// quantity whose [`validity`] bit is clear carries 0.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "iceoryx2",
    derive(ZeroCopySend),
    type_name("shipcast::ShipState.v1")
)]
#[repr(C)]
pub struct ShipState {
    /// Message format version, [`SHIP_STATE_VERSION`].
    pub version: u32,
    /// Validity bitfield, see [`validity`].
    pub validity: u32,
    /// Sequence number of the publisher, increasing by one per message.
    pub seq: u64,
    /// Data time (s).
    pub t: f64,
    /// Position along earth x (m).
    pub x: f64,
    /// Position along earth y (m).
    pub y: f64,
    /// Position along earth z, up (m).
    pub z: f64,
    /// Roll angle (rad), about body x; positive starboard down.
    pub roll: f64,
    /// Pitch angle (rad), about body y (to port); positive bow down.
    pub pitch: f64,
    /// Yaw angle (rad), about earth z (up), counter-clockwise from earth x; continuous.
    pub yaw: f64,
    /// Surge velocity, body x (m/s).
    pub u: f64,
    /// Sway velocity, body y to port (m/s).
    pub v: f64,
    /// Heave velocity, body z up (m/s).
    pub w: f64,
    /// Roll rate, body x (rad/s).
    pub p: f64,
    /// Pitch rate, body y (rad/s).
    pub q: f64,
    /// Yaw rate, body z (rad/s).
    pub r: f64,
    /// Rudder angle (rad); positive turns the ship to port (trailing edge to port).
    pub rudder: f64,
}

impl Default for ShipState {
    /// All zero, current version, nothing valid.
    fn default() -> Self {
        Self {
            version: SHIP_STATE_VERSION,
            validity: 0,
            seq: 0,
            t: 0.0,
            x: 0.0,
            y: 0.0,
            z: 0.0,
            roll: 0.0,
            pitch: 0.0,
            yaw: 0.0,
            u: 0.0,
            v: 0.0,
            w: 0.0,
            p: 0.0,
            q: 0.0,
            r: 0.0,
            rudder: 0.0,
        }
    }
}

/// JSON twin of [`ShipState`]: a `/ship_state` message in a voyage
/// ([`SHIP_STATE_SCHEMA`] describes every field with its unit).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShipStateJson {
    /// Message format version, [`SHIP_STATE_VERSION`].
    pub version: u32,
    /// Sequence number.
    pub seq: u64,
    /// Data time (s).
    #[serde(deserialize_with = "f64_or_null")]
    pub t: f64,
    /// Earth x (m).
    #[serde(deserialize_with = "f64_or_null")]
    pub x: f64,
    /// Earth y (m).
    #[serde(deserialize_with = "f64_or_null")]
    pub y: f64,
    /// Earth z, up (m).
    #[serde(deserialize_with = "f64_or_null")]
    pub z: f64,
    /// Roll (rad).
    #[serde(deserialize_with = "f64_or_null")]
    pub roll: f64,
    /// Pitch (rad).
    #[serde(deserialize_with = "f64_or_null")]
    pub pitch: f64,
    /// Yaw (rad), continuous.
    #[serde(deserialize_with = "f64_or_null")]
    pub yaw: f64,
    /// Surge (m/s).
    #[serde(deserialize_with = "f64_or_null")]
    pub u: f64,
    /// Sway (m/s).
    #[serde(deserialize_with = "f64_or_null")]
    pub v: f64,
    /// Heave velocity (m/s).
    #[serde(deserialize_with = "f64_or_null")]
    pub w: f64,
    /// Roll rate (rad/s).
    #[serde(deserialize_with = "f64_or_null")]
    pub p: f64,
    /// Pitch rate (rad/s).
    #[serde(deserialize_with = "f64_or_null")]
    pub q: f64,
    /// Yaw rate (rad/s).
    #[serde(deserialize_with = "f64_or_null")]
    pub r: f64,
    /// Rudder angle (rad).
    #[serde(deserialize_with = "f64_or_null")]
    pub rudder: f64,
    /// Validity bitfield, see [`validity`].
    pub validity: u32,
}

/// Names of the 13 degrees of freedom (and the rudder) of a ship state, in field order.
pub const SHIP_STATE_DOFS: [&str; 13] = [
    "x", "y", "z", "roll", "pitch", "yaw", "u", "v", "w", "p", "q", "r", "rudder",
];
/// Units of [`SHIP_STATE_DOFS`], in the same order.
pub const SHIP_STATE_DOF_UNITS: [&str; 13] = [
    "m", "m", "m", "rad", "rad", "rad", "m/s", "m/s", "m/s", "rad/s", "rad/s", "rad/s", "rad",
];

/// Physical bounds (largest magnitude) of [`SHIP_STATE_DOFS`], in the same order and units:
/// positions within [`MAX_POSITION`], heave 100 m, roll and pitch ±π/2 (a ship past 90° has
/// capsized), yaw ±1e6 rad (unwrapped headings of a long turning voyage), speeds 50 m/s
/// (97 kn), rates 10 rad/s, rudder ±π/2.
pub const SHIP_STATE_BOUNDS: [f64; 13] = [
    MAX_POSITION,
    MAX_POSITION,
    100.0,
    std::f64::consts::FRAC_PI_2,
    std::f64::consts::FRAC_PI_2,
    1e6,
    50.0,
    50.0,
    50.0,
    10.0,
    10.0,
    10.0,
    std::f64::consts::FRAC_PI_2,
];

impl ShipStateJson {
    /// The values of [`SHIP_STATE_DOFS`], in the same order.
    pub fn dofs(&self) -> [f64; 13] {
        [
            self.x,
            self.y,
            self.z,
            self.roll,
            self.pitch,
            self.yaw,
            self.u,
            self.v,
            self.w,
            self.p,
            self.q,
            self.r,
            self.rudder,
        ]
    }

    /// Checks the version, that every number is finite and that `t` is not negative.
    /// The error names the field: "roll is NaN".
    pub fn validate(&self) -> Result<(), ValidationError> {
        ValidationError::check_version(self.version, SHIP_STATE_VERSION)?;
        check_time(self.t)?;
        let dofs = self.dofs();
        for (name, value) in SHIP_STATE_DOFS.into_iter().zip(dofs) {
            finite(name, value)?;
        }
        for i in 0..dofs.len() {
            let b = SHIP_STATE_BOUNDS[i];
            within(SHIP_STATE_DOFS[i], dofs[i], -b, b, SHIP_STATE_DOF_UNITS[i])?;
        }
        Ok(())
    }
}

/// A ship-state struct `$ty` (the payload, its JSON twin) from any value `$s` with the fields
/// `t` and [`SHIP_STATE_DOFS`] by those names (the other twin, a simulator sample), the rest
/// (`version`, `seq`, `validity`) given.
#[macro_export]
macro_rules! ship_state_from {
    ($ty:ident, $s:expr, $($field:ident: $value:expr),* $(,)?) => {{
        let s = $s;
        $ty {
            t: s.t,
            x: s.x,
            y: s.y,
            z: s.z,
            roll: s.roll,
            pitch: s.pitch,
            yaw: s.yaw,
            u: s.u,
            v: s.v,
            w: s.w,
            p: s.p,
            q: s.q,
            r: s.r,
            rudder: s.rudder,
            $($field: $value),*
        }
    }};
}

impl From<&ShipState> for ShipStateJson {
    fn from(s: &ShipState) -> Self {
        crate::ship_state_from!(
            ShipStateJson,
            s,
            version: s.version,
            seq: s.seq,
            validity: s.validity
        )
    }
}

impl From<ShipState> for ShipStateJson {
    fn from(s: ShipState) -> Self {
        Self::from(&s)
    }
}

impl TryFrom<&ShipStateJson> for ShipState {
    type Error = ConversionError;

    /// Fails on an unknown version; values are copied as they are (see
    /// [`ShipStateJson::validate`]).
    fn try_from(s: &ShipStateJson) -> Result<Self, ConversionError> {
        ConversionError::check_version("ship_state", s.version, SHIP_STATE_VERSION)?;
        Ok(crate::ship_state_from!(
            ShipState,
            s,
            version: s.version,
            seq: s.seq,
            validity: s.validity
        ))
    }
}
