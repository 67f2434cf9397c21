//! The paper's convergence study (`shipcast study`): simulate (or reuse) the training and
//! validation voyages, train the matrix of models — training runs × probe counts on the paper's
//! estimated frame, plus the comparison frame (actual) — evaluate each on the same held-out
//! validation voyages beside the FIR baseline, and write the report ([`report`]).
//!
//! One file per part: the configuration and the plan of models ([`plan`]: [`StudyConfig`],
//! `config/study/*.toml`), running it ([`run`]), the data cache and the resumption (`cache`),
//! the statistics of the report (`stats`) and the report ([`report`]). Everything lives everything lives under the study directory's data
//! directory (default `STUDY_DIR/data`, git-ignored by a `.gitignore` the study writes):
//! - `voyages/{scenario}-train-s{seed}/` and `voyages/{scenario}-validation-s{seed}/`: one MCAP
//!   file per run, named as `shipcast simulate` names them; a file is reused when its metadata
//!   say it is that run of that scenario text and seed (so `shipcast simulate` can fill the
//!   cache too), otherwise it is simulated again;
//! - `models/{scenario}/{frame}-k{K:02}-n{runs:04}/`: the model directory (`shipcast evaluate`
//!   reads it), `key.json` (hash of everything that defines the model), `checkpoint/`,
//!   `evaluation/` (`report.json` and SVGs of [`crate::eval::evaluate`]) and `entry.json` (this
//!   model's numbers for the study, [`ModelEntry`]). A model whose `entry.json` carries the
//!   current key is skipped; one with a matching `model.json` is only evaluated again; an
//!   interrupted training resumes from its checkpoint.
//!
//! **Subsets.** The training set of `n` runs is the first `n` training voyages in run order (runs
//! that capsize are skipped, so with `skip_diverged` the indices can have gaps): the 10-run set is
//! a prefix of the 20-run set, and so on up to the largest. Every model of a scenario is evaluated
//! on the same validation voyages (another seed, so other seas).
//!
//! Owns no training, prediction or metric code: it calls [`crate::workflow`] and [`crate::eval`],
//! and draws nothing itself but through [`report`]. No printing: progress and finished models go
//! to the caller's callback (the CLI draws one progress bar for the whole study).

mod cache;
pub mod claims;
mod plan;
pub mod report;
mod run;
mod stats;
mod view;

pub use cache::ensure_voyages;
pub(crate) use cache::sha;
pub use plan::*;
pub use run::*;
pub use stats::spearman;

use std::path::{Path, PathBuf};
use std::time::Instant;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::eval::baseline::FirConfig;
use crate::eval::metrics::{Coverage, Quantiles, quantile};
use crate::eval::{Dofs, VoyagePrediction};
use crate::train::dataset::{Outputs, VoyageData, voyages_hash};
use crate::train::fit::TrainConfig;
use crate::workflow::{
    DataConfig, EnsembleConfig, TrainFile, baseline_predictions, dofs, predict_voyages, train_on,
};
use shipcast_core::frame::FrameMode;
use shipcast_core::probes::{MAX_PROBES, ProbeConfig};
use shipcast_core::vessel::scenario::Scenario;
use shipcast_voyage::Voyage;

/// Version of the study's records (`entry.json`, `study.json`); part of every model's key.
pub const STUDY_VERSION: u32 = 1;

/// Errors of the study, naming the file, key or model at fault.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    #[error("study config {path}: {why}")]
    Config { path: PathBuf, why: String },
    #[error("{what} {}: {source}", path.display())]
    Io {
        what: &'static str,
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("scenario {scenario}: run {run}: {why}")]
    Simulate {
        scenario: String,
        run: u64,
        why: String,
    },
    #[error("scenario {scenario}: {why}")]
    Data { scenario: String, why: String },
    #[error("model {model}: {why}")]
    Model { model: String, why: String },
    #[error("{what}: {source}")]
    Json {
        what: String,
        source: serde_json::Error,
    },
}

fn io<'a>(what: &'static str, path: &'a Path) -> impl FnOnce(std::io::Error) -> StudyError + 'a {
    move |source| StudyError::Io {
        what,
        path: path.to_owned(),
        source,
    }
}

#[cfg(test)]
mod tests;
