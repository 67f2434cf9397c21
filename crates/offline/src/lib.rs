//! shipcast-offline: what the ship does not run in real time. Datasets and training, the
//! evaluation and its report, the paper's convergence study, and the horizon evaluation, which
//! drives the daemon's own pure tick over recorded voyages as `serve --clock lockstep` would
//! (so it depends on `shipcast-daemon`, never the other way round), with the benchmarks.
//!
//! Its rooms, from the bottom up — a module imports only from modules above it in this table
//! (held by `tests/layers.rs`):
//!
//! | tier | module | what it owns |
//! | --- | --- | --- |
//! | 0 | [`eval`] | metrics, the linear baseline's predictions, reports, the reconstruction's skill |
//! | 0 | [`train`] | datasets from voyages and the training loop, fine-tuning |
//! | 1 | [`workflow`] | train and predict over voyage sets, as `train`/`evaluate` run them |
//! | 1 | [`horizon`] | the forecast's skill and calibration by lead time over voyages (`evaluate --horizon`, `calibrate`, by condition, from a reconstruction or a radar), operability over the horizon |
//! | 2 | [`study`] | the paper's convergence study |
//! | 2 | [`bench`] | the tick's compute and the reconstruction's and radar's updates, measured |
//! | 3 | [`fit`] | one command from a scenario or recorded voyages to a calibrated, evaluated model and its card |

pub mod bench;
pub mod eval;
pub mod fit;
pub mod horizon;
pub mod study;
pub mod train;
pub mod workflow;
