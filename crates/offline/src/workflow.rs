//! The offline workflows, one place each: train a model from a directory of voyages (split,
//! estimated frame, probes, scalers, fit, model directory) and predict voyages with a model
//! (the same inputs the daemon uses, then MC dropout) for evaluation. The CLI and the study
//! call these; they do no printing (progress goes through callbacks).

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::eval::baseline::{Fir, FirConfig};
use crate::eval::{Dofs, VoyagePrediction};
use crate::train::dataset::{
    Dataset, DatasetSpec, Outputs, Scaler, VoyageData, build, estimate_frame, load_voyages,
    split_indices, voyages_hash,
};
use crate::train::fit::{EpochReport, Fitted, TrainConfig, fit, resume};
use shipcast_core::frame::{FrameMode, Track};
use shipcast_core::model::dir::{FORMAT_VERSION, ModelFiles, ModelMeta};
use shipcast_core::model::ensemble::{Mode, Prepared, predict_sequence, to_physical};
use shipcast_core::probes::ProbeConfig;
use shipcast_core::waves::Depth;

/// Errors of the workflows, with the file or key they concern.
#[derive(Debug, thiserror::Error)]
pub enum WorkflowError {
    #[error("reading training config {path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("training config {path}: {source}")]
    Parse {
        path: PathBuf,
        source: Box<toml::de::Error>,
    },
    #[error("training config {path}: key `{key}`: {why}")]
    Invalid {
        path: PathBuf,
        key: &'static str,
        why: String,
    },
    #[error("{0}")]
    Dataset(#[from] crate::train::dataset::DatasetError),
    #[error("{0}")]
    Probes(#[from] shipcast_core::probes::ProbeError),
    #[error("{0}")]
    Fit(#[from] crate::train::fit::FitError),
    #[error("{0}")]
    Model(#[from] shipcast_core::model::ModelError),
    #[error("{0}")]
    Eval(#[from] crate::eval::EvalError),
    #[error("{0}")]
    Other(String),
}

/// What the inputs and outputs are.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DataConfig {
    /// `course_keeping` `[u, v, heave, roll, pitch, yaw]` or `turning` (yaw rate last).
    pub outputs: Outputs,
    /// The frame the probes move with: `estimated` (the paper's), `actual` or `anchored`.
    pub frame: FrameMode,
    /// Peak period of the training sea (s), for the probe extents ±λp/2. Paper: 15.
    pub tp: f64,
    /// The probe layout.
    pub probes: ProbeConfig,
    /// Inputs beside the probes (`["speed"]`: the ship's mean speed, for one network over
    /// many speeds). Default none: the paper's probes alone.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub conditions: Vec<shipcast_core::features::Condition>,
    /// Outputs predicted about a condition (`{ u = "speed" }`: surge's label is `u − U`, the
    /// forecast adds the speed back; [`shipcast_core::features::About`]). Default none.
    #[serde(default, skip_serializing_if = "std::collections::BTreeMap::is_empty")]
    pub about: shipcast_core::features::About,
    /// Fraction of the voyages held out for validation and early stopping, in [0, 1).
    /// Default 0.2.
    #[serde(default = "default_validation")]
    pub validation_fraction: f64,
    /// Seed of the validation split. Default 0.
    #[serde(default)]
    pub split_seed: u64,
}

fn default_validation() -> f64 {
    0.2
}

/// The MC-dropout ensemble used to evaluate.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnsembleConfig {
    /// Members (stochastic forward passes). Default 32.
    #[serde(default = "default_members")]
    pub members: usize,
    /// Seed of the members' dropout masks. Default 1.
    #[serde(default = "default_seed")]
    pub seed: u64,
}

fn default_members() -> usize {
    32
}
fn default_seed() -> u64 {
    1
}

impl Default for EnsembleConfig {
    fn default() -> Self {
        Self {
            members: default_members(),
            seed: default_seed(),
        }
    }
}

/// A training file (`config/train/*.toml`): `[data]` and `[train]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainFile {
    pub data: DataConfig,
    pub train: TrainConfig,
}

impl TrainFile {
    /// Reads and validates a training file.
    pub fn load(path: &Path) -> Result<Self, WorkflowError> {
        let text = std::fs::read_to_string(path).map_err(|source| WorkflowError::Io {
            path: path.to_owned(),
            source,
        })?;
        let f: Self = toml::from_str(&text).map_err(|source| WorkflowError::Parse {
            path: path.to_owned(),
            source: Box::new(source),
        })?;
        let invalid = |key, why: String| WorkflowError::Invalid {
            path: path.to_owned(),
            key,
            why,
        };
        if !(f.data.tp.is_finite() && f.data.tp > 0.0) {
            return Err(invalid(
                "data.tp",
                format!("must be positive, got {}", f.data.tp),
            ));
        }
        if !(0.0..1.0).contains(&f.data.validation_fraction) {
            return Err(invalid(
                "data.validation_fraction",
                format!("must lie in [0, 1), got {}", f.data.validation_fraction),
            ));
        }
        f.data
            .probes
            .layout(f.data.tp, Depth::Deep)
            .map_err(|e| invalid("data.probes", e.to_string()))?;
        shipcast_core::features::LabelOffsets::new(
            f.data.outputs,
            &f.data.conditions,
            &f.data.about,
        )
        .map_err(|e| invalid("data.about", e))?;
        f.train
            .validate()
            .map_err(|e| invalid("train", e.to_string()))?;
        let names = f.data.outputs.names();
        if let Some(n) = f
            .train
            .linear_outputs
            .iter()
            .find(|n| !names.contains(&n.as_str()))
        {
            return Err(invalid(
                "train.linear_outputs",
                format!(
                    "{n:?} is not an output of data.outputs = {:?}: {}",
                    f.data.outputs,
                    names.join(", ")
                ),
            ));
        }
        Ok(f)
    }
}

/// Training voyages split into fit and validation sets, with what was learnt from the fit set.
#[derive(Debug, Clone)]
pub struct Split {
    pub spec: DatasetSpec,
    pub estimated: Track,
    pub scaler_x: Scaler,
    pub scaler_y: Scaler,
    pub train: Dataset,
    pub val: Dataset,
    /// Names of the validation voyages.
    pub val_names: Vec<String>,
}

/// Splits voyages (seeded), estimates the frame and fits the scalers on the fit set only, and
/// builds both standardised datasets.
pub fn prepare(voyages: &[VoyageData], data: &DataConfig) -> Result<Split, WorkflowError> {
    if voyages.len() < 2 && data.validation_fraction > 0.0 {
        return Err(WorkflowError::Other(format!(
            "{} voyage(s): need at least 2 for a validation split (or validation_fraction = 0)",
            voyages.len()
        )));
    }
    let (fit_idx, val_idx) =
        split_indices(voyages.len(), data.validation_fraction, data.split_seed);
    let fit_set: Vec<VoyageData> = fit_idx.iter().map(|&i| voyages[i].clone()).collect();
    let val_set: Vec<VoyageData> = val_idx.iter().map(|&i| voyages[i].clone()).collect();
    let estimated = estimate_frame(&fit_set)?;
    let spec = DatasetSpec {
        outputs: data.outputs,
        probes: data.probes.layout(data.tp, Depth::Deep)?,
        conditions: data.conditions.clone(),
        about: data.about.clone(),
        frame: data.frame,
    };
    let fit_phys = build(&fit_set, &spec, &estimated)?;
    let scaler_x = fit_phys.scaler_x()?;
    let scaler_y = fit_phys.scaler_y()?;
    let train = fit_phys.standardised(&scaler_x, &scaler_y)?;
    let val = if val_set.is_empty() {
        Dataset {
            runs: 0,
            x: Vec::new(),
            y: Vec::new(),
            names: Vec::new(),
            ..train.clone()
        }
    } else {
        build(&val_set, &spec, &estimated)?.standardised(&scaler_x, &scaler_y)?
    };
    Ok(Split {
        spec,
        estimated,
        scaler_x,
        scaler_y,
        train,
        val,
        val_names: val_set.iter().map(|v| v.name.clone()).collect(),
    })
}

/// Trains a model from the voyages in `voyages_dir` and returns the model directory's
/// contents (not yet written). `checkpoints`: where checkpoints go; `resume_from`: continue
/// from the checkpoint there.
pub fn train_model(
    voyages_dir: &Path,
    file: &TrainFile,
    checkpoints: Option<&Path>,
    resume_from_checkpoint: bool,
    command_line: &str,
    on_epoch: &mut dyn FnMut(EpochReport),
) -> Result<(ModelFiles, Fitted, Split), WorkflowError> {
    let voyages = load_voyages(&[voyages_dir])?;
    let hash = voyages_hash(&[voyages_dir])?;
    train_on(
        &voyages,
        hash,
        file,
        checkpoints,
        resume_from_checkpoint,
        command_line,
        on_epoch,
    )
}

/// [`train_model`] on voyages already in memory (the study trains on prefixes of one loaded
/// set); `voyages_hash` is recorded as the model's training-voyages hash.
pub fn train_on(
    voyages: &[VoyageData],
    voyages_hash: String,
    file: &TrainFile,
    checkpoints: Option<&Path>,
    resume_from_checkpoint: bool,
    command_line: &str,
    on_epoch: &mut dyn FnMut(EpochReport),
) -> Result<(ModelFiles, Fitted, Split), WorkflowError> {
    let hash = voyages_hash;
    let p = prepare(voyages, &file.data)?;
    let fitted = match (resume_from_checkpoint, checkpoints) {
        (true, Some(dir)) => resume(&p.train, &p.val, &file.train, dir, on_epoch)?,
        (true, None) => {
            return Err(WorkflowError::Other(
                "resume needs a checkpoint directory".into(),
            ));
        }
        (false, c) => fit(&p.train, &p.val, &file.train, c, on_epoch)?,
    };
    let scenario = voyages
        .first()
        .and_then(|v| v.scenario.clone())
        .unwrap_or_else(|| "unknown".into());
    let meta = ModelMeta {
        format_version: FORMAT_VERSION,
        architecture: fitted.weights.architecture(),
        spec: fitted.weights.spec,
        outputs: file.data.outputs,
        dof_names: file
            .data
            .outputs
            .names()
            .iter()
            .map(|s| s.to_string())
            .collect(),
        dof_units: file
            .data
            .outputs
            .units()
            .iter()
            .map(|s| s.to_string())
            .collect(),
        probes: p.spec.probes.clone(),
        conditions: p.spec.conditions.clone(),
        about: p.spec.about.clone(),
        frame_mode: file.data.frame,
        estimated_frame: p.estimated.clone(),
        scaler_x: p.scaler_x.clone(),
        scaler_y: p.scaler_y.clone(),
        scenario,
        training_voyages_hash: hash,
        training: serde_json::json!({
            "command": command_line,
            "voyages": voyages.len(),
            "fit_voyages": p.train.runs,
            "validation_voyages": p.val_names,
            "epochs_run": fitted.epochs_run,
            "best_epoch": fitted.best_epoch,
            "best_validation_loss": fitted.best_loss,
            "stopped_early": fitted.stopped_early,
            "stopped_by_time": fitted.stopped_by_time,
            "seconds": fitted.seconds,
            "config": file,
            "history": fitted.history.iter().map(|e| serde_json::json!({
                "epoch": e.epoch, "train_loss": e.train_loss, "val_loss": e.val_loss, "seconds": e.seconds,
                "learning_rate": e.learning_rate
            })).collect::<Vec<_>>(),
        }),
        calibration: None,
        calibration_by_source: Default::default(),
        envelope: None,
    };
    let mut meta = meta;
    meta.envelope = measure_envelope(&meta, voyages)
        .map_err(WorkflowError::Other)?
        .map(|mut e| {
            e.voyages_hash = meta.training_voyages_hash.clone();
            e
        });
    let files = ModelFiles {
        meta,
        weights: fitted.weights.clone(),
    };
    files
        .meta
        .validate()
        .map_err(|e| WorkflowError::Other(format!("the trained model is inconsistent: {e}")))?;
    Ok((files, fitted, p))
}

/// The DoF names and units of a model.
/// The training envelope of the model `meta` over `voyages` (their conditions and what the
/// model sees, measured as the daemon measures them live: [`shipcast_core::model::envelope`]); `None`
/// for no voyage long enough to fill the windows. The caller sets its `voyages_hash`.
pub fn measure_envelope(
    meta: &ModelMeta,
    voyages: &[VoyageData],
) -> Result<Option<shipcast_core::model::envelope::Envelope>, String> {
    use shipcast_core::model::envelope::{Envelope, WINDOW_S, measure_voyage};
    let probe_scaler = meta.probe_scaler();
    let scale = |raw: &[f32]| probe_scaler.apply_f32(raw);
    let mut all = Vec::new();
    for v in voyages {
        let states: Vec<(f64, shipcast_core::frame::Pose)> = v
            .states
            .iter()
            .map(|s| {
                let pose = shipcast_core::frame::Pose {
                    x: s.x,
                    y: s.y,
                    yaw: s.yaw,
                };
                (s.t, pose)
            })
            .collect();
        let c = measure_voyage(
            &meta.probes,
            &scale,
            meta.estimated_frame.dt,
            &states,
            &v.field,
            shipcast_core::frame::LIVE_MOTION_WINDOW_S,
            WINDOW_S,
        )
        .map_err(|e| format!("envelope of {}: {e}", v.name))?;
        all.extend(c);
    }
    Ok(Envelope::of(&all, voyages.len(), WINDOW_S))
}

/// `shipcast envelope`: measures the envelope of the model in `model_dir` on `voyages` and
/// writes it into its `model.json` (only that file is rewritten). Returns the block.
pub fn envelope_dir<P: AsRef<Path>>(
    model_dir: &Path,
    voyages: &[P],
) -> anyhow::Result<shipcast_core::model::envelope::Envelope> {
    use anyhow::Context;
    let files = shipcast_core::model::dir::load(model_dir)?;
    let data = crate::train::dataset::load_voyages(voyages)?;
    let hash = crate::train::dataset::voyages_hash(voyages)?;
    let mut e = measure_envelope(&files.meta, &data)
        .map_err(|e| anyhow::anyhow!(e))?
        .with_context(|| {
            let names: Vec<String> = voyages
                .iter()
                .map(|p| p.as_ref().display().to_string())
                .collect();
            format!(
                "{}: no voyage is long enough to fill the envelope's windows",
                names.join(", ")
            )
        })?;
    e.voyages_hash = hash;
    let mut meta = files.meta;
    meta.envelope = Some(e.clone());
    shipcast_core::model::dir::save_meta(model_dir, &meta)?;
    Ok(e)
}

pub fn dofs(meta: &ModelMeta) -> Dofs {
    Dofs {
        names: meta.dof_names.clone(),
        units: meta.dof_units.clone(),
    }
}

/// The model's inputs for `voyages` (its probes along its frame, standardised) and the truth in
/// physical units.
pub fn model_dataset(
    model: &ModelFiles,
    voyages: &[VoyageData],
) -> Result<(Dataset, Dataset), WorkflowError> {
    let m = &model.meta;
    let phys = build(voyages, &DatasetSpec::of(m), &m.estimated_frame)?;
    let std = phys.standardised(&m.scaler_x, &m.scaler_y)?;
    Ok((phys, std))
}

/// Predicts every voyage with the MC-dropout ensemble: mean and σ in physical units.
pub fn predict_voyages(
    model: &ModelFiles,
    voyages: &[VoyageData],
    ensemble: &EnsembleConfig,
) -> Result<Vec<VoyagePrediction>, WorkflowError> {
    use rayon::prelude::*;
    let (phys, std) = model_dataset(model, voyages)?;
    let prepared = Prepared::new(&model.weights);
    (0..phys.runs)
        .into_par_iter()
        .map(|m| {
            let p = predict_sequence(
                &prepared,
                std.x_run(m),
                std.steps,
                ensemble.members,
                ensemble.seed,
                Mode::MonteCarlo,
            )?;
            let (mean, mut sd) = to_physical(&p, &model.meta.scaler_y, &phys.offsets_run(m))?;
            // The nowcast's σ calibration (lead 0), as the daemon publishes it.
            if let Some(c) = &model.meta.calibration {
                let o = model.meta.spec.outputs;
                for (i, v) in sd.iter_mut().enumerate() {
                    *v *= c.scale(i % o, 0);
                }
            }
            Ok(VoyagePrediction {
                name: voyages[m].name.clone(),
                t: voyages[m].times.clone(),
                truth: phys.y_run(m).iter().map(|&v| v as f64).collect(),
                mean,
                std: sd,
            })
        })
        .collect::<Result<Vec<_>, shipcast_core::model::ModelError>>()
        .map_err(WorkflowError::from)
}

/// Fits the linear FIR baseline on the model's training voyages (same inputs, standardised)
/// and predicts `voyages` with it.
pub fn baseline_predictions(
    model: &ModelFiles,
    train_voyages: &[VoyageData],
    voyages: &[VoyageData],
    config: &FirConfig,
) -> Result<Vec<VoyagePrediction>, WorkflowError> {
    let (train_phys, train_std) = model_dataset(model, train_voyages)?;
    let fir = Fir::fit(
        &train_std.x,
        &train_phys.y,
        train_std.runs,
        train_std.steps,
        train_std.features,
        train_std.outputs,
        config,
    )
    .map_err(crate::eval::EvalError::from)?;
    let (phys, std) = model_dataset(model, voyages)?;
    (0..phys.runs)
        .map(|m| {
            crate::eval::baseline::prediction(
                &fir,
                &voyages[m].name,
                voyages[m].times.clone(),
                std.x_run(m),
                phys.y_run(m).iter().map(|&v| v as f64).collect(),
            )
            .map_err(WorkflowError::from)
        })
        .collect()
}
