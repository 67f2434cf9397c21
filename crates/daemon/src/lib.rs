//! shipcast-daemon: `shipcast serve`, the real-time forecasting daemon.
//!
//! Nothing offline lives here: the horizon evaluation and the benchmarks that drive this tick
//! over voyages are `shipcast-offline`'s. iceoryx2 is touched by [`ipc`], [`runtime`] and
//! [`clients`]; MCAP by [`recorder`] and [`foxglove`] (through `shipcast-voyage`); HTTP by [`crew`].
//!
//! Its rooms, from the bottom up — a module imports only from modules above it in this table
//! (held by `tests/layers.rs`):
//!
//! | tier | module | what it owns |
//! | --- | --- | --- |
//! | 0 | [`display`] | the terminal view of forecasts against the realised motion (pure) |
//! | 0 | [`gate`] | what inputs are accepted and why the rest is rejected (pure) |
//! | 0 | [`ipc`] | the iceoryx2 edge: every service opened the same way |
//! | 0 | [`output`] | the check of every forecast before it is published |
//! | 0 | [`recorder`] | the MCAP recorder thread behind a bounded queue |
//! | 0 | [`signals`] | SIGHUP stops the daemon and the demo cleanly |
//! | 0 | [`systemd`] | readiness, watchdog and status notifications (`Type=notify`) |
//! | 0 | [`verify`] | live verification and the adaptive σ (pure) |
//! | 1 | [`crew_view`] | what the crew's page shows: lights, charts, skill, flags in words (pure) |
//! | 1 | [`tick`] | the pure core: `step(state, inputs, model, settings) → forecast` |
//! | 2 | [`radar_feed`] | the radar's rotations inverted into wave fields |
//! | 2 | [`shed`] | keeping the deadline: how much work the next live tick may do (pure) |
//! | 3 | [`config`] | the TOML configuration, checked with errors that name the key |
//! | 4 | [`clients`] | `replay` and `watch` |
//! | 4 | [`crew`] | the crew's page over HTTP, each tick pushed as a server-sent event |
//! | 4 | [`foxglove`] | the live view over the Foxglove WebSocket protocol |
//! | 4 | [`keyframe`] | the tick's state saved atomically and resumed (warm restart) |
//! | 4 | [`reconstructor`] | the wave field reconstructed from a wave sensor, on its own thread |
//! | 5 | [`runtime`] | the loop around them (WaitSet, clock, signals, logging) |

pub mod clients;
pub mod config;
pub mod crew;
pub mod crew_view;
pub mod display;
pub mod foxglove;
pub mod gate;
pub mod ipc;
pub mod keyframe;
pub mod output;
pub mod radar_feed;
pub mod reconstructor;
pub mod recorder;
pub mod runtime;
pub mod shed;
pub mod signals;
pub mod systemd;
pub mod tick;
pub mod verify;
