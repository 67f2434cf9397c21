//! Onboard model update (the paper's future work): fine-tunes a model on the ship's own
//! recordings — the daemon's MCAP files are voyages, and `/ship_state` with `/wave_field` is all
//! this needs — and keeps the update only if it predicts the ship's latest data better.
//!
//! The recordings are ordered by their first data time; the latest `holdout_fraction` of them
//! (at least one) is held out. Every recording is cut into windows of equal length (the model
//! starts each from rest, as in training), the model's own probes, frame and scalers give the
//! inputs, and [`fit_from`] trains from the model's weights at a small learning rate with the
//! held-out windows as its validation set (its best epoch is kept). The score is the
//! deterministic MSE on the held-out windows (standardised, as the training's validation loss),
//! with the RMS error per DoF in physical units beside it; both are reported for the model
//! before and after. Owns no I/O beyond what its caller passes in (the CLI reads and writes).

use serde::{Deserialize, Serialize};

use crate::train::dataset::{Dataset, DatasetSpec, Scaler, VoyageData, build};
use crate::train::fit::{EpochReport, FitError, Fitted, TrainConfig, evaluate_loss, fit_from};
use crate::train::hybrid::Hybrid;
use shipcast_core::frame::{FrameMode, Track};
use shipcast_core::model::dir::ModelFiles;

/// Settings of a fine-tuning (the flags of `shipcast train --from`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FineTuneConfig {
    /// Epochs at most (the early stop usually ends it sooner). Default 40.
    pub epochs: usize,
    /// Adam's learning rate (below the training's: the model is close already; at 1e-4 the
    /// bundled model's held-out loss rises after one epoch on a few recordings, docs/hybrid.md).
    /// Default 3e-5.
    pub learning_rate: f64,
    /// Share of the recordings, the latest by data time, held out to score on. Default 0.25.
    pub holdout_fraction: f64,
    /// Length of the windows the recordings are cut into (s); the shortest recording's when
    /// longer. Default 360 (the training voyages').
    pub window_s: f64,
    /// Windows per mini-batch. Default 8.
    pub batch_size: usize,
    /// Early stop after this many epochs without a better held-out loss. Default 5.
    pub patience: usize,
    /// Seed of shuffling and dropout masks. Default 0.
    pub seed: u64,
}

impl Default for FineTuneConfig {
    fn default() -> Self {
        FineTuneConfig {
            epochs: 40,
            learning_rate: 3e-5,
            holdout_fraction: 0.25,
            window_s: 360.0,
            batch_size: 8,
            patience: 5,
            seed: 0,
        }
    }
}

/// A model's score on the held-out windows.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Score {
    /// Deterministic MSE, standardised outputs (the validation loss of training).
    pub loss: f64,
    /// RMS error per DoF in the model's units.
    pub rms: Vec<f64>,
}

/// The outcome: both scores, and the updated model (written by the caller only if `improved`).
#[derive(Debug, Clone)]
pub struct FineTuned {
    pub before: Score,
    pub after: Score,
    /// `after.loss < before.loss`.
    pub improved: bool,
    /// The fine-tuned model (its calibration dropped: it was fitted for the old weights).
    pub files: ModelFiles,
    pub fitted: Fitted,
    /// Windows trained on and held out, and the held-out recordings' names.
    pub fit_windows: usize,
    pub held_windows: usize,
    pub held_out: Vec<String>,
    pub window_steps: usize,
}

fn data_err(m: impl Into<String>) -> FitError {
    FitError::Data(m.into())
}

/// `v`'s steps `start..start + len` as a voyage of its own.
fn window(v: &VoyageData, start: usize, len: usize) -> Result<VoyageData, FitError> {
    let r = start..start + len;
    let track = Track::new(v.track.dt, v.track.poses[r.clone()].to_vec())
        .map_err(|e| data_err(format!("{}: window at step {start}: {e}", v.name)))?;
    Ok(VoyageData {
        name: format!("{}@{start}", v.name),
        track,
        times: v.times[r.clone()].to_vec(),
        states: v.states[r].to_vec(),
        ..v.clone()
    })
}

/// Windows of `len` steps, one after the other, of every voyage (a shorter tail is dropped).
fn windows(voyages: &[VoyageData], len: usize) -> Result<Vec<VoyageData>, FitError> {
    let mut out = Vec::new();
    for v in voyages {
        for w in 0..v.steps() / len {
            out.push(window(v, w * len, len)?);
        }
    }
    Ok(out)
}

/// The model's standardised dataset of `voyages` (its probes, frame and scalers).
fn dataset(model: &ModelFiles, voyages: &[VoyageData]) -> Result<Dataset, FitError> {
    let m = &model.meta;
    build(voyages, &DatasetSpec::of(m), &m.estimated_frame)
        .and_then(|d| d.standardised(&m.scaler_x, &m.scaler_y))
        .map_err(|e| data_err(e.to_string()))
}

/// The score of `net` on `ds`: MSE and the per-DoF RMS error in physical units.
pub fn score(net: &Hybrid, ds: &Dataset, scaler_y: &Scaler) -> Result<Score, FitError> {
    let loss = evaluate_loss(net, ds)?;
    let yh = net.forward_batch(&ds.x, ds.runs, ds.steps)?;
    let o = ds.outputs;
    let mut sq = vec![0f64; o];
    for (i, (a, b)) in yh.iter().zip(&ds.y).enumerate() {
        sq[i % o] += ((a - b) as f64).powi(2);
    }
    let n = (ds.runs * ds.steps).max(1) as f64;
    let rms = sq
        .iter()
        .zip(&scaler_y.std)
        .map(|(s, sd)| (s / n).sqrt() * sd)
        .collect();
    Ok(Score { loss, rms })
}

/// Fine-tunes `model` on the ship's recordings `voyages` (see the module docs).
pub fn fine_tune(
    model: &ModelFiles,
    voyages: &[VoyageData],
    cfg: &FineTuneConfig,
    on_epoch: &mut dyn FnMut(EpochReport),
) -> Result<FineTuned, FitError> {
    let m = &model.meta;
    if m.frame_mode == FrameMode::Estimated {
        return Err(FitError::Config(
            "fine-tuning needs a model of the actual or anchored frame (the estimated frame is \
             the training runs' mean track, which a window of a recording does not follow)"
                .into(),
        ));
    }
    if !(0.0 < cfg.holdout_fraction && cfg.holdout_fraction < 1.0) {
        return Err(FitError::Config(format!(
            "holdout fraction {}, expected in (0, 1)",
            cfg.holdout_fraction
        )));
    }
    if voyages.len() < 2 {
        return Err(data_err(format!(
            "{} recording(s): need at least 2 (the latest are held out to score on)",
            voyages.len()
        )));
    }
    let dt = m.estimated_frame.dt;
    if let Some(v) = voyages.iter().find(|v| (v.track.dt - dt).abs() > 1e-6) {
        return Err(data_err(format!(
            "{}: steps of {} s, the model's are {dt} s",
            v.path.display(),
            v.track.dt
        )));
    }
    let mut sorted: Vec<&VoyageData> = voyages.iter().collect();
    sorted.sort_by(|a, b| a.times[0].total_cmp(&b.times[0]).then(a.name.cmp(&b.name)));
    let n_held =
        ((cfg.holdout_fraction * sorted.len() as f64).round() as usize).clamp(1, sorted.len() - 1);
    let (early, late) = sorted.split_at(sorted.len() - n_held);
    let shortest = voyages.iter().map(VoyageData::steps).min().unwrap_or(0);
    let len = ((cfg.window_s / dt).round() as usize + 1).min(shortest);
    if len < 2 {
        return Err(data_err(format!(
            "windows of {len} steps (window {} s, shortest recording {shortest} steps)",
            cfg.window_s
        )));
    }
    let own = |v: &[&VoyageData]| v.iter().map(|&v| v.clone()).collect::<Vec<_>>();
    let fit_ds = dataset(model, &windows(&own(early), len)?)?;
    let held_ds = dataset(model, &windows(&own(late), len)?)?;
    let spec = model.weights.spec;
    let tc = TrainConfig {
        hidden: spec.hidden,
        layers: spec.layers,
        dropout: spec.dropout,
        learning_rate: cfg.learning_rate,
        epochs: cfg.epochs,
        batch_size: cfg.batch_size,
        patience: cfg.patience,
        seed: cfg.seed,
        shuffle: true,
        checkpoint_every: 0,
        architecture: model.weights.architecture(),
        linear_outputs: linear_outputs_of(&model.weights, m.outputs),
        ..TrainConfig::default()
    };
    let start = Hybrid::new(&model.weights)?;
    let before = score(&start, &held_ds, &m.scaler_y)?;
    let fitted = fit_from(
        &fit_ds,
        &held_ds,
        &tc,
        model.weights.clone(),
        None,
        on_epoch,
    )?;
    let after = score(&Hybrid::new(&fitted.weights)?, &held_ds, &m.scaler_y)?;
    let improved = after.loss < before.loss;
    let held_out: Vec<String> = late.iter().map(|v| v.name.clone()).collect();
    let mut meta = m.clone();
    meta.calibration = None;
    let record = serde_json::json!({
        "recordings": voyages.len(),
        "held_out": held_out,
        "window_steps": len,
        "fit_windows": fit_ds.runs,
        "held_windows": held_ds.runs,
        "config": cfg,
        "train_config": tc,
        "epochs_run": fitted.epochs_run,
        "best_epoch": fitted.best_epoch,
        "before": before,
        "after": after,
        "seconds": fitted.seconds,
        "history": fitted.history,
    });
    match meta.training.as_object_mut() {
        Some(o) => {
            let list = o
                .entry("fine_tunes")
                .or_insert_with(|| serde_json::json!([]));
            if let Some(a) = list.as_array_mut() {
                a.push(record);
            }
        }
        None => meta.training = serde_json::json!({ "fine_tunes": [record] }),
    }
    Ok(FineTuned {
        before,
        after,
        improved,
        files: ModelFiles {
            meta,
            weights: fitted.weights.clone(),
        },
        fitted,
        fit_windows: fit_ds.runs,
        held_windows: held_ds.runs,
        held_out,
        window_steps: len,
    })
}

/// The outputs a model's linear path predicts, as `train.linear_outputs` (empty: all, or no
/// linear path): the rows trained without one (all zero) stay zero through the update.
fn linear_outputs_of(
    w: &shipcast_core::model::Weights,
    outputs: shipcast_core::features::Outputs,
) -> Vec<String> {
    let Some(l) = &w.linear else {
        return Vec::new();
    };
    let names = outputs.names();
    let kept: Vec<String> = (0..l.outputs)
        .filter(|&d| l.predicts(d))
        .map(|d| names[d].to_owned())
        .collect();
    if kept.len() == l.outputs {
        Vec::new()
    } else {
        kept
    }
}
