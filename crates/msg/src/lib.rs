//! Message types shared by every binary: iceoryx2 payloads and their JSON twins for MCAP.
//!
//! Each message exists twice. The payload ([`ShipState`], [`WaveField`], [`Forecast`],
//! [`Operability`], [`WaveRecord`]) is `#[repr(C)]`,
//! `ZeroCopySend`, fixed-size and carries an explicit, versioned `type_name` so that every
//! process (and the Python bindings, which match on type name, size and alignment only) agree on
//! it in shared memory. The JSON twin ([`ShipStateJson`], [`WaveFieldJson`]) is what a voyage
//! (MCAP) stores, described by a JSON Schema per channel ([`SHIP_STATE_SCHEMA`],
//! [`WAVE_FIELD_SCHEMA`], the files in `schemas/`). There is one conversion each way between a
//! payload and its twin; the conversions to the physics' own types are `shipcast_core::waves::wire`'s.
//!
//! The twins validate themselves ([`ShipStateJson::validate`], [`WaveFieldJson::validate`]) with
//! errors naming the field ("roll is NaN", "components[3].omega = -1 is not positive").
//! This crate owns no I/O: publishing is the daemon's, MCAP is `shipcast-voyage`'s. With the
//! default feature `iceoryx2` the payloads are `ZeroCopySend`; without it they are plain
//! `#[repr(C)]` types (what the physics uses).
//!
//! Conventions (`docs/voyage-format.md`): SI units, radians; earth frame right-handed with z up,
//! body frame x forward, y to port, z up; `t` is data time in seconds.
//!
//! One file per message type: [`ship_state`], [`wave_field`], [`wave_record`], [`wave_scan`]
//! (a wave radar's scan, by sector of a rotation), [`forecast`], [`status`], [`operability`];
//! [`check`] holds the errors and the field checks they share; [`service`] the iceoryx2 service
//! names and the settings every process opens them with.

mod check;
mod forecast;
mod operability;
pub mod service;
mod ship_state;
mod status;
mod wave_field;
mod wave_record;
mod wave_scan;

pub use check::{ConversionError, MAX_DIRECTION, MAX_POSITION, MAX_T, ValidationError};
pub use forecast::*;
pub use operability::*;
pub use ship_state::*;
pub use status::*;
pub use wave_field::*;
pub use wave_record::*;
pub use wave_scan::*;

#[cfg(test)]
mod tests;
