//! shipcast-core: the physics and the model, with no iceoryx2, MCAP or async runtime (held by
//! this crate's `Cargo.toml`: it depends on the message types of `shipcast-msg` without that
//! crate's `iceoryx2` feature).
//!
//! Its rooms, from the bottom up — a module imports only from modules above it in this table
//! (held by `tests/layers.rs`):
//!
//! | tier | module | what it owns |
//! | --- | --- | --- |
//! | 0 | [`plot`] | SVG charts (no physics, no I/O) |
//! | 0 | [`normal`] | the standard normal's special functions: erf, the inverse Mills ratio |
//! | 0 | [`stats`] | descriptive statistics: the type-7 quantile |
//! | 0 | [`frame`] | the encounter frame: poses, tracks, the estimated frame of a model |
//! | 1 | [`waves`] | linear irregular seas: spectra, realisations, dispersion, reconstruction, the radar, their messages |
//! | 1 | [`features`] | what a model sees and says: output sets and scalers |
//! | 2 | [`probes`] | wave probes moving with a frame: layouts and elevations |
//! | 2 | [`vessel`] | the 6-DoF DTMB 5415 simulator, its hull, scenarios and validation |
//! | 3 | [`model`] | the LSTM (and its least-squares FIR path): weights, the MC-dropout ensemble, kernels, the model directory, the training envelope |
//! | 3 | [`operability`] | motions at named points, limits, exceedance, go/no-go, quiet windows |

pub mod features;
pub mod frame;
pub mod model;
pub mod normal;
pub mod operability;
pub mod plot;
pub mod probes;
pub mod stats;
pub mod vessel;
pub mod waves;
