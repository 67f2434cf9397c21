//! What a training run is given and what it carries and reports: the `[training]` settings
//! ([`TrainConfig`]), each epoch's figures ([`EpochReport`]), the result ([`Fitted`]), the
//! errors ([`FitError`]) and the state carried from epoch to epoch ([`LoopState`], what a
//! checkpoint holds). The loop that uses them is [`crate::train::fit`]; the checkpoint files
//! are [`crate::train::checkpoint`]'s (both depend on this file, not on each other's types).

use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use shipcast_core::model::adam::Adam;
use shipcast_core::model::{Architecture, ModelError, Spec, Weights};

/// Training settings (the `[training]` table of a training config).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainConfig {
    /// Units of each LSTM layer. Default 250 (the paper's).
    #[serde(default = "d_hidden")]
    pub hidden: usize,
    /// LSTM layers. Default 3.
    #[serde(default = "d_layers")]
    pub layers: usize,
    /// Dropout probability after each LSTM layer, in [0, 1). Default 0.1.
    #[serde(default = "d_dropout")]
    pub dropout: f64,
    /// Adam's learning rate. Default 1e-3 (the CPU config; the paper uses 1e-5).
    #[serde(default = "d_lr")]
    pub learning_rate: f64,
    /// Maximum number of epochs. Default 100.
    #[serde(default = "d_epochs")]
    pub epochs: usize,
    /// Sequences per mini-batch. Default 8.
    #[serde(default = "d_batch")]
    pub batch_size: usize,
    /// Stop after this many epochs without a better validation loss; 0 = never. Default 20.
    #[serde(default = "d_patience")]
    pub patience: usize,
    /// Seed of initialisation, shuffling and dropout masks. Default 0.
    #[serde(default)]
    pub seed: u64,
    /// Shuffle the sequences every epoch. Default true.
    #[serde(default = "d_true")]
    pub shuffle: bool,
    /// Write a checkpoint every this many epochs (and at the end); 0 = only at the end.
    /// Default 10.
    #[serde(default = "d_ckpt")]
    pub checkpoint_every: usize,
    /// `lstm` (the paper's, default) or `lstm_fir` (plus a linear FIR path over the inputs,
    /// added to the head's outputs).
    #[serde(default)]
    pub architecture: Architecture,
    /// `lstm_fir`: the FIR's largest lag in steps (`fir_lags + 1` taps per probe). Default 40
    /// (20 s at 0.5 s, the baseline's).
    #[serde(default = "d_fir_lags")]
    pub fir_lags: usize,
    /// `lstm_fir`: the relative ridge λ of the initial least-squares fit
    /// ([`shipcast_core::model::fir`]). Default 1e-6.
    #[serde(default = "d_fir_ridge")]
    pub fir_ridge: f64,
    /// `lstm_fir`: the linear path's learning rate as a multiple of the LSTM's, in [0, 1]
    /// (0 keeps the least-squares fit). Default 0.1.
    #[serde(default = "d_linear_lr_scale")]
    pub linear_lr_scale: f64,
    /// `lstm_fir`: the outputs the linear path predicts, by name (`u`, `v`, `heave`, `roll`,
    /// `pitch`, `yaw` or `yaw_rate`); the others get no linear part (their rows stay zero,
    /// from the fit on). Default: all. A turning ship's surge, sway and yaw rate follow the
    /// manoeuvre, not the waves: a linear filter of the wave probes only adds noise there.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub linear_outputs: Vec<String>,
    /// Multiply the learning rate by `lr_factor` after this many epochs without a better
    /// validation loss (and again after as many more); 0 = a constant rate. Default 0.
    #[serde(default)]
    pub lr_patience: usize,
    /// The plateau's factor, in (0, 1). Default 0.5.
    #[serde(default = "d_lr_factor")]
    pub lr_factor: f64,
    /// The learning rate is never reduced below this (> 0). Default 1e-5.
    #[serde(default = "d_min_lr")]
    pub min_learning_rate: f64,
    /// Scale each mini-batch's gradient down to this global L2 norm when it is longer (Pascanu
    /// et al. 2013, the LSTM's exploding gradients); > 0. Default none: no clipping (every
    /// recipe from before it trains exactly as it did).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub clip_grad_norm: Option<f64>,
    /// Stop before an epoch that would end past this many seconds of training (the epochs'
    /// wall time, summed over resumes; the next epoch is expected to take as long as the
    /// last); > 0. Default none: `epochs` alone bounds it. `shipcast fit` sets it from its
    /// time budget.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time_limit_s: Option<f64>,
    /// With `time_limit_s`: over this last fraction of the time the learning rate decays
    /// linearly to `min_learning_rate` (never above the plateau schedule's), in [0, 1). A run
    /// stopped by its time limit then ends annealed instead of at its full rate. Default none
    /// (`shipcast fit` sets 0.2 when the recipe does not say).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub anneal_fraction: Option<f64>,
}

/// The label index of an output name of either kind (`yaw` and `yaw_rate` are both the last).
fn output_index(name: &str) -> Option<usize> {
    use shipcast_core::features::Outputs;
    [Outputs::CourseKeeping, Outputs::Turning]
        .iter()
        .find_map(|o| o.names().iter().position(|n| *n == name))
}

fn d_fir_lags() -> usize {
    40
}
fn d_fir_ridge() -> f64 {
    1e-6
}
fn d_linear_lr_scale() -> f64 {
    0.1
}
fn d_lr_factor() -> f64 {
    0.5
}
fn d_min_lr() -> f64 {
    1e-5
}

fn d_hidden() -> usize {
    250
}
fn d_layers() -> usize {
    3
}
fn d_dropout() -> f64 {
    0.1
}
fn d_lr() -> f64 {
    1e-3
}
fn d_epochs() -> usize {
    100
}
fn d_batch() -> usize {
    8
}
fn d_patience() -> usize {
    20
}
fn d_true() -> bool {
    true
}
fn d_ckpt() -> usize {
    10
}

impl Default for TrainConfig {
    fn default() -> Self {
        TrainConfig {
            hidden: d_hidden(),
            layers: d_layers(),
            dropout: d_dropout(),
            learning_rate: d_lr(),
            epochs: d_epochs(),
            batch_size: d_batch(),
            patience: d_patience(),
            seed: 0,
            shuffle: true,
            checkpoint_every: d_ckpt(),
            architecture: Architecture::Lstm,
            fir_lags: d_fir_lags(),
            fir_ridge: d_fir_ridge(),
            linear_lr_scale: d_linear_lr_scale(),
            linear_outputs: Vec::new(),
            lr_patience: 0,
            lr_factor: d_lr_factor(),
            min_learning_rate: d_min_lr(),
            clip_grad_norm: None,
            time_limit_s: None,
            anneal_fraction: None,
        }
    }
}

impl TrainConfig {
    /// The network for `input` features and `outputs` labels.
    pub fn spec(&self, input: usize, outputs: usize) -> Spec {
        Spec {
            input,
            hidden: self.hidden,
            layers: self.layers,
            dropout: self.dropout,
            outputs,
        }
    }

    /// Per output (label order), whether the linear path predicts it ([`Self::linear_outputs`]).
    pub fn linear_kept(&self, outputs: usize) -> Vec<bool> {
        if self.linear_outputs.is_empty() {
            return vec![true; outputs];
        }
        (0..outputs)
            .map(|d| {
                self.linear_outputs
                    .iter()
                    .any(|n| output_index(n) == Some(d))
            })
            .collect()
    }

    /// Checks every key (the spec's keys are checked with the data's sizes in [`fit`]).
    pub fn validate(&self) -> Result<(), FitError> {
        let bad = |m: String| Err(FitError::Config(m));
        if !(self.learning_rate.is_finite() && self.learning_rate > 0.0) {
            return bad(format!(
                "learning_rate = {}, expected > 0",
                self.learning_rate
            ));
        }
        if self.epochs == 0 {
            return bad("epochs = 0, expected at least 1".into());
        }
        if let Some(c) = self.clip_grad_norm
            && !(c.is_finite() && c > 0.0)
        {
            return bad(format!("clip_grad_norm = {c}, expected finite and > 0"));
        }
        if let Some(t) = self.time_limit_s
            && !(t.is_finite() && t > 0.0)
        {
            return bad(format!("time_limit_s = {t}, expected finite and > 0"));
        }
        if let Some(f) = self.anneal_fraction
            && !(0.0..1.0).contains(&f)
        {
            return bad(format!("anneal_fraction = {f}, expected in [0, 1)"));
        }
        if self.batch_size == 0 || self.batch_size > 65536 {
            return bad(format!(
                "batch_size = {}, expected 1..=65536",
                self.batch_size
            ));
        }
        if self.fir_lags >= shipcast_core::model::linear::MAX_TAPS {
            return bad(format!(
                "fir_lags = {}, expected below {}",
                self.fir_lags,
                shipcast_core::model::linear::MAX_TAPS
            ));
        }
        if !(self.fir_ridge.is_finite() && self.fir_ridge >= 0.0) {
            return bad(format!("fir_ridge = {}, expected ≥ 0", self.fir_ridge));
        }
        if !(0.0..=1.0).contains(&self.linear_lr_scale) {
            return bad(format!(
                "linear_lr_scale = {}, expected in [0, 1]",
                self.linear_lr_scale
            ));
        }
        for name in &self.linear_outputs {
            if output_index(name).is_none() {
                return bad(format!(
                    "linear_outputs: unknown output {name:?}, expected u, v, heave, roll, pitch, yaw or yaw_rate"
                ));
            }
        }
        if !(self.lr_factor > 0.0 && self.lr_factor < 1.0) {
            return bad(format!(
                "lr_factor = {}, expected in (0, 1)",
                self.lr_factor
            ));
        }
        if !(self.min_learning_rate.is_finite() && self.min_learning_rate > 0.0) {
            return bad(format!(
                "min_learning_rate = {}, expected > 0",
                self.min_learning_rate
            ));
        }
        self.spec(1, 1)
            .validate()
            .map_err(|e| FitError::Config(e.to_string()))
    }
}

/// One epoch's figures, for progress display and the training record.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpochReport {
    /// 1-based epoch number.
    pub epoch: usize,
    /// Mean training loss over the epoch's batches (dropout on), weighted by batch size.
    pub train_loss: f64,
    /// Validation loss (dropout off); `None` without validation data.
    pub val_loss: Option<f64>,
    /// Wall seconds of the epoch.
    pub seconds: f64,
    /// The learning rate the epoch ran at (0 in records from before the schedule).
    #[serde(default)]
    pub learning_rate: f64,
}

/// The result of training.
#[derive(Debug, Clone)]
pub struct Fitted {
    /// The weights with the best validation loss (the best training loss without validation).
    pub weights: Weights,
    /// The weights after the last epoch run.
    pub last: Weights,
    pub best_epoch: usize,
    pub best_loss: f64,
    pub epochs_run: usize,
    pub stopped_early: bool,
    /// Stopped by [`TrainConfig::time_limit_s`] before `epochs` (and before patience ran out).
    #[doc(alias = "time_limit_s")]
    pub stopped_by_time: bool,
    pub history: Vec<EpochReport>,
    /// Wall seconds of all epochs, including those before a resume.
    pub seconds: f64,
}

impl Fitted {
    /// [`still_falling`] of this training.
    pub fn still_falling(&self) -> Option<String> {
        still_falling(&self.history, self.best_epoch, self.stopped_early)
    }
}

/// When training ended on its epoch budget while the validation loss was still falling: the
/// best epoch (1-based) is among the last fifth of the epochs run (at least the last 3), and
/// the best loss there is more than 1 % below the best before. The warning says so and what to
/// do; `None` when training stopped early (the loss flattened) or it had flattened.
pub fn still_falling(
    history: &[EpochReport],
    best_epoch: usize,
    stopped_early: bool,
) -> Option<String> {
    let run = history.len();
    if stopped_early || run < 4 {
        return None;
    }
    let start = run - (run / 5).max(3);
    let loss = |r: &EpochReport| r.val_loss.unwrap_or(r.train_loss);
    let best = |rs: &[EpochReport]| rs.iter().map(loss).fold(f64::INFINITY, f64::min);
    let (before, late) = (best(&history[..start]), best(&history[start..]));
    (best_epoch > start && late < 0.99 * before).then(|| {
        format!(
            "training ended on its epoch or time budget ({run} epochs) while the validation loss was still \
             falling ({before:.4} at best before epoch {}, {late:.4} at epoch {best_epoch}): more \
             epochs would likely give a better model (`shipcast train --resume` with a larger \
             `epochs`)",
            start + 1
        )
    })
}

/// Errors of training.
#[derive(Debug, thiserror::Error)]
pub enum FitError {
    #[error("training config: {0}")]
    Config(String),
    #[error("training data: {0}")]
    Data(String),
    #[error("checkpoint {path}: {msg}")]
    Checkpoint { path: String, msg: String },
    #[error(transparent)]
    Model(#[from] ModelError),
}

pub(crate) fn candle(what: &str) -> impl FnOnce(candle_core::Error) -> FitError + '_ {
    move |e| {
        FitError::Model(ModelError::Candle {
            what: what.to_string(),
            source: e,
        })
    }
}

/// Everything the loop carries from epoch to epoch (what a checkpoint holds).
pub(crate) struct LoopState {
    pub(crate) epoch: usize,
    pub(crate) adam: Adam,
    pub(crate) rng: ChaCha8Rng,
    pub(crate) best: Weights,
    pub(crate) best_loss: f64,
    pub(crate) best_epoch: usize,
    pub(crate) since_best: usize,
    pub(crate) history: Vec<EpochReport>,
    pub(crate) seconds: f64,
}
