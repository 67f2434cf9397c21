//! shipcast: real-time 6-DoF ship motion forecasting in waves.
//!
//! This package is the command line ([`cli`], `src/main.rs`: parse, call one library function,
//! print) and the one name under which every floor of the workspace is found. The floors, each
//! its own crate and depending only on those below it (the compiler holds the order; inside a
//! crate its `lib.rs` table does, checked by `tests/layers.rs`):
//!
//! | floor | crate | re-exported here as |
//! | --- | --- | --- |
//! | 0 | `shipcast-msg`: the messages (payloads, JSON twins, schemas, validation) | [`msg`] |
//! | 1 | `shipcast-core`: the physics and the model, no iceoryx2, MCAP or tokio | [`waves`], [`frame`], [`features`], [`probes`], [`vessel`], [`model`], [`operability`], [`plot`], [`normal`], [`stats`] |
//! | 1 | `shipcast-ingest`: the ship's sensors (NMEA 0183, telegrams) to ship states | [`ingest`] |
//! | 2 | `shipcast-voyage`: the MCAP voyage format | [`voyage`] |
//! | 3 | `shipcast-daemon`: the real-time service | [`daemon`] |
//! | 4 | `shipcast-offline`: training, evaluation, the study, the horizon evaluation, benches | [`train`], [`eval`], [`workflow`], [`study`], [`horizon`], [`bench`], [`fit`] |
//! | 5 | `shipcast` (this package): the command line | [`cli`] |
//!
//! The design and the method are in `docs/` (`docs/design.md`, `docs/method.md`).

pub mod cli;

pub use shipcast_core::{
    features, frame, model, normal, operability, plot, probes, stats, vessel, waves,
};
pub use shipcast_daemon as daemon;
pub use shipcast_ingest as ingest;
pub use shipcast_msg as msg;
pub use shipcast_offline::{bench, eval, fit, horizon, study, train, workflow};
pub use shipcast_voyage as voyage;
