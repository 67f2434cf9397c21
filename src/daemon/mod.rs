//! `shipcast serve`: the real-time forecasting daemon.
//!
//! - [`tick`]: the pure core, `step(state, inputs, model, settings) → forecast`;
//! - [`gate`]: what inputs are accepted and why the rest is rejected (pure);
//! - [`config`]: the TOML configuration, checked with errors that name the key;
//! - [`ipc`]: the iceoryx2 edge, one helper that opens every service the same way;
//! - [`recorder`]: the MCAP recorder thread behind a bounded queue;
//! - [`keyframe`]: the tick's state saved atomically and resumed at a restart (warm restart);
//! - [`reconstructor`]: the wave field reconstructed from a wave sensor, on its own thread;
//! - [`runtime`]: the loop around them (WaitSet, clock, signals, logging);
//! - [`systemd`]: readiness, watchdog and status notifications to systemd (`Type=notify`);
//! - [`bench`]: the tick's compute, measured;
//! - [`clients`]: `replay` and `watch`, the daemon's counterparts as separate processes;
//! - [`display`]: the terminal view of forecasts against the realised motion (pure);
//! - [`foxglove`]: the live view, the recording's channels over the Foxglove WebSocket protocol;
//! - [`horizon`]: the forecast's skill and calibration by lead time, the tick driven over
//!   voyages as `serve --clock lockstep` drives it (`evaluate --horizon`, `calibrate`, and with
//!   the field reconstructed from the wave sensor `reconstruct-check --forecast-skill`);
//! - [`output`]: the check of every forecast before it is published;
//! - [`signals`]: SIGHUP stops the daemon and the demo cleanly;
//!
//! The physics and the model never import iceoryx2 or MCAP; only `ipc`, `recorder` and
//! `runtime` do.

pub mod bench;
pub mod clients;
pub mod config;
pub mod display;
pub mod foxglove;
pub mod gate;
pub mod horizon;
pub mod ipc;
pub mod keyframe;
pub mod operability;
pub mod output;
pub mod radar_feed;
pub mod reconstructor;
pub mod recorder;
pub mod runtime;
pub mod signals;
pub mod systemd;
pub mod tick;
pub mod verify;
