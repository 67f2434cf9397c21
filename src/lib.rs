//! shipcast: real-time 6-DoF ship motion forecasting in waves.
//!
//! The library holds every concept once; the `shipcast` binary (`src/main.rs`, [`cli`]) is a
//! thin edge over it. Its rooms, from the bottom up — a module imports only from modules below
//! it in this list, never from one above (held by `tests/layers.rs`, which reads every
//! `crate::…` and `super::…` path in `src/`):
//!
//! | tier | module | what it owns |
//! | --- | --- | --- |
//! | 0 | [`plot`] | SVG charts (no physics, no I/O) |
//! | 0 | [`normal`] | the standard normal's special functions: erf, the inverse Mills ratio |
//! | 0 | [`waves`] | linear irregular seas: spectra, realisations, dispersion, reconstruction from records |
//! | 0 | [`msg`] | the messages: iceoryx2 payloads, their JSON twins, schemas, validation |
//! | 0 | [`frame`] | the encounter frame: poses, tracks, the estimated frame of a model |
//! | 1 | [`features`] | what a model sees and says: output sets and scalers |
//! | 1 | [`probes`] | wave probes moving with a frame: layouts and elevations |
//! | 1 | [`vessel`] | the 6-DoF DTMB 5415 simulator, its hull, scenarios and validation |
//! | 1 | [`model`] | the LSTM (and its least-squares FIR path): weights, the MC-dropout ensemble, kernels, the model directory, the training envelope |
//! | 1 | [`operability`] | motions at named points, limits, exceedance, go/no-go, quiet windows |
//! | 2 | [`voyage`] | the MCAP voyage format: reading, writing, simulated voyages |
//! | 2 | [`train`] | datasets from voyages and the training loop |
//! | 2 | [`eval`] | metrics, the linear baseline's predictions, reports, the reconstruction's skill |
//! | 3 | [`workflow`] | train and predict over voyage sets, as `train`/`evaluate` run them |
//! | 3 | [`study`] | the paper's convergence study |
//! | 3 | [`daemon`] | the real-time service: the pure tick with its live verification, the horizon evaluation, inputs, recording, IPC |
//! | 4 | [`cli`] | the command line: parse, call one library function, print |
//!
//! The physics never imports iceoryx2 or MCAP. See `../shared/DESIGN.md` for the architecture
//! and `docs/` for the pages of each part.

pub mod cli;
pub mod daemon;
pub mod eval;
pub mod features;
pub mod frame;
pub mod model;
pub mod msg;
pub mod normal;
pub mod operability;
pub mod plot;
pub mod probes;
pub mod study;
pub mod train;
pub mod vessel;
pub mod voyage;
pub mod waves;
pub mod workflow;
