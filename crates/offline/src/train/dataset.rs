//! Training data from voyages: `X[M, T, K]` (probe elevations) and `Y[M, T, 6]` (the response),
//! and the per-feature standardisation learned on the training set only.
//!
//! This is the data edge of training: it reads voyages ([`load_voyages`], with
//! [`shipcast_voyage::Voyage`]), turns each into a [`VoyageData`] (its wave field, its own
//! [`Track`], its ship states), estimates the paper's frame ([`estimate_frame`]), samples the
//! probes along the frame of a [`FrameMode`] ([`build`]) and standardises ([`Scaler`]). It owns
//! neither the network nor the training loop, and knows nothing of the model directory.

use std::fs::File;
use std::io::Read;
use std::path::{Path, PathBuf};

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use shipcast_core::features::{self, LabelOffsets, ScalerError};
pub use shipcast_core::features::{CONSTANT_COLUMN_RELATIVE_STD, OUTPUT_COUNT, Outputs, Scaler};
use shipcast_core::frame::{FrameError, FrameMode, Pose, Track};
use shipcast_core::probes::{self, ProbeError, ProbeLayout};
use shipcast_core::waves::{WaveField, WavesError};
use shipcast_msg::ShipStateJson;
use shipcast_voyage::{ReadError, Voyage};

/// Tolerance (s) on the uniform spacing of a voyage's ship-state times.
pub const TIME_TOLERANCE: f64 = 1e-6;

/// The one train/validation split rule: indices `0..n` shuffled by `seed` (ChaCha8); the last
/// `round(fraction · n)` — at least one when `fraction > 0` and `n ≥ 2`, never all — are held
/// out. Returns (fit, held out).
pub fn split_indices(n: usize, fraction: f64, seed: u64) -> (Vec<usize>, Vec<usize>) {
    use rand::SeedableRng;
    use rand::seq::SliceRandom;
    let mut idx: Vec<usize> = (0..n).collect();
    idx.shuffle(&mut rand_chacha::ChaCha8Rng::seed_from_u64(seed));
    let n_val = if fraction > 0.0 && n >= 2 {
        ((fraction * n as f64).round() as usize).clamp(1, n - 1)
    } else {
        0
    };
    let held = idx.split_off(n - n_val);
    (idx, held)
}

/// A dataset of `runs` sequences of `steps` time steps, row-major: `x[(m * steps + t) * features
/// + k]`, `y[(m * steps + t) * outputs + d]`. Values as the network sees them (standardised
/// when `standardised` is true).
#[derive(Debug, Clone, PartialEq)]
pub struct Dataset {
    pub runs: usize,
    pub steps: usize,
    pub features: usize,
    pub outputs: usize,
    pub x: Vec<f32>,
    pub y: Vec<f32>,
    /// Names of the voyages, one per run.
    pub names: Vec<String>,
    pub standardised: bool,
    /// The outputs whose labels are relative to a condition input (`DatasetSpec::about`):
    /// `y` holds the physical labels; the scaler is fitted to, and the standardised `y` is,
    /// the label minus its offset from the same row of `x`.
    pub offsets: LabelOffsets,
}

impl From<ScalerError> for DatasetError {
    fn from(e: ScalerError) -> Self {
        DatasetError::Scaler { reason: e.reason }
    }
}

/// What can go wrong reading voyages, building a dataset or scaling it.
#[derive(Debug, thiserror::Error)]
pub enum DatasetError {
    /// A voyage file could not be read (the message names the file).
    #[error(transparent)]
    Read(#[from] Box<ReadError>),
    /// A file or directory could not be listed or read.
    #[error("{what} {}: {source}", path.display())]
    Io {
        what: &'static str,
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// No voyage files were found.
    #[error("no voyages (*.mcap) in {inputs}")]
    NoVoyages { inputs: String },
    /// A voyage was read but cannot be used.
    #[error("voyage {}: {reason}", path.display())]
    Voyage { path: PathBuf, reason: String },
    /// A voyage's wave field is invalid.
    #[error("voyage {}: /wave_field: {source}", path.display())]
    Field {
        path: PathBuf,
        #[source]
        source: WavesError,
    },
    /// A voyage's track (or the estimated frame) is invalid.
    #[error("{what}: {source}")]
    Frame {
        what: String,
        #[source]
        source: FrameError,
    },
    /// The probe layout is invalid.
    #[error(transparent)]
    Probes(#[from] ProbeError),
    /// Voyages of one dataset differ in length.
    #[error(
        "voyage {voyage} has {steps} steps, voyage {first} has {expected}: all voyages of a dataset must have the same number of steps"
    )]
    StepsMismatch {
        voyage: String,
        steps: usize,
        first: String,
        expected: usize,
    },
    /// A scaler does not fit the data, or the data cannot be scaled.
    #[error("scaler: {reason}")]
    Scaler { reason: String },
    /// A dataset's shape or contents are inconsistent.
    #[error("dataset: {reason}")]
    Shape { reason: String },
}

/// One voyage, ready for sampling: its sea, its own track and its ship states.
#[derive(Debug, Clone, PartialEq)]
pub struct VoyageData {
    /// The file stem (`course-keeping-0003`).
    pub name: String,
    /// The file it came from.
    pub path: PathBuf,
    /// The scenario name from the voyage's metadata, if it is a simulated voyage.
    pub scenario: Option<String>,
    /// The sea (the voyage's first `/wave_field`; a field that changes mid-voyage is rejected).
    pub field: WaveField,
    /// The ship's own track (x, y, yaw at each ship state), time since the first ship state.
    pub track: Track,
    /// Data time of each ship state (s), equally spaced by `track.dt`.
    pub times: Vec<f64>,
    /// The ship states, one per step.
    pub states: Vec<ShipStateJson>,
}

impl VoyageData {
    /// Checks a voyage read from its file and takes what training needs from it: at least two
    /// equally spaced ship states (within [`TIME_TOLERANCE`]) with finite poses and labels, and
    /// one valid wave field in effect from the first ship state on (the first `/wave_field`; a
    /// later message that changes the field is an error: not supported yet). Errors name the file.
    pub fn from_voyage(voyage: Voyage) -> Result<Self, DatasetError> {
        let path = voyage.path.clone();
        let bad = |reason: String| DatasetError::Voyage {
            path: path.clone(),
            reason,
        };
        let states = voyage.ship_states;
        if states.len() < 2 {
            return Err(bad(format!(
                "/ship_state: {} messages, need at least 2",
                states.len()
            )));
        }
        let t0 = states[0].t;
        let dt = states[1].t - t0;
        if !(dt.is_finite() && dt > 0.0) {
            return Err(bad(format!(
                "/ship_state: the first two messages are not in time order (t = {t0} s, {} s)",
                states[1].t
            )));
        }
        for (i, s) in states.iter().enumerate() {
            let want = t0 + i as f64 * dt;
            let off = (s.t - want).abs();
            if off.is_nan() || off > TIME_TOLERANCE {
                return Err(bad(format!(
                    "/ship_state: message {i}: t = {} s, expected {want} s (equal steps of {dt} s)",
                    s.t
                )));
            }
            for (field, v) in [
                ("x", s.x),
                ("y", s.y),
                ("z", s.z),
                ("roll", s.roll),
                ("pitch", s.pitch),
                ("yaw", s.yaw),
                ("u", s.u),
                ("v", s.v),
                ("r", s.r),
            ] {
                if !v.is_finite() {
                    return Err(bad(format!(
                        "/ship_state: message {i} (t = {} s): {field} is not finite ({v})",
                        s.t
                    )));
                }
            }
        }
        let first = voyage
            .wave_fields
            .first()
            .ok_or_else(|| bad("no /wave_field message".to_owned()))?;
        if first.t > t0 + TIME_TOLERANCE {
            return Err(bad(format!(
                "/wave_field: the first field is in effect from t = {} s, after the first ship state (t = {t0} s)",
                first.t
            )));
        }
        if let Some((i, w)) = voyage
            .wave_fields
            .iter()
            .enumerate()
            .skip(1)
            .find(|(_, w)| w.depth != first.depth || w.components != first.components)
        {
            return Err(bad(format!(
                "/wave_field: message {i} (t = {} s) changes the field: a field that changes mid-voyage is not supported yet",
                w.t
            )));
        }
        let field = shipcast_core::waves::WaveField::from(first);
        field.validate().map_err(|source| DatasetError::Field {
            path: path.clone(),
            source,
        })?;
        let poses = states
            .iter()
            .map(|s| Pose {
                x: s.x,
                y: s.y,
                yaw: s.yaw,
            })
            .collect();
        let track = Track::new(dt, poses).map_err(|source| DatasetError::Frame {
            what: format!("voyage {}", path.display()),
            source,
        })?;
        let name = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| path.display().to_string());
        Ok(Self {
            name,
            scenario: voyage.metadata.scenario.map(|s| s.name),
            field,
            track,
            times: states.iter().map(|s| s.t).collect(),
            states,
            path,
        })
    }

    /// Number of steps (ship states).
    pub fn steps(&self) -> usize {
        self.states.len()
    }
}

/// The voyage files of `inputs`: each a directory (all its `*.mcap` files, sorted by file
/// name) or a file (taken as is, in the given order). At least one file must result.
pub fn voyage_paths<P: AsRef<Path>>(inputs: &[P]) -> Result<Vec<PathBuf>, DatasetError> {
    let mut out = Vec::new();
    for input in inputs {
        let input = input.as_ref();
        if input.is_dir() {
            let io = |source| DatasetError::Io {
                what: "listing voyage directory",
                path: input.to_path_buf(),
                source,
            };
            let mut files = Vec::new();
            for entry in std::fs::read_dir(input).map_err(io)? {
                let p = entry.map_err(io)?.path();
                if p.extension().is_some_and(|e| e == "mcap") && p.is_file() {
                    files.push(p);
                }
            }
            files.sort_by(|a, b| a.file_name().cmp(&b.file_name()));
            out.extend(files);
        } else {
            out.push(input.to_path_buf());
        }
    }
    if out.is_empty() {
        return Err(DatasetError::NoVoyages {
            inputs: inputs
                .iter()
                .map(|p| p.as_ref().display().to_string())
                .collect::<Vec<_>>()
                .join(", "),
        });
    }
    Ok(out)
}

/// Reads the voyages of `inputs` (see [`voyage_paths`]) in parallel, in that order.
pub fn load_voyages<P: AsRef<Path>>(inputs: &[P]) -> Result<Vec<VoyageData>, DatasetError> {
    voyage_paths(inputs)?.par_iter().map(load_voyage).collect()
}

/// Reads one voyage file ([`VoyageData::from_voyage`]).
pub fn load_voyage(path: impl AsRef<Path>) -> Result<VoyageData, DatasetError> {
    let voyage = Voyage::read(path).map_err(Box::new)?;
    VoyageData::from_voyage(voyage)
}

/// A fingerprint of a set of voyages: SHA-256 (hex) over the files of `inputs` (see
/// [`voyage_paths`]) sorted by file name, each contributing its file name and its bytes (both
/// length-prefixed, u64 little-endian). Directories do not enter: moving the files keeps it.
pub fn voyages_hash<P: AsRef<Path>>(inputs: &[P]) -> Result<String, DatasetError> {
    let mut paths = voyage_paths(inputs)?;
    paths.sort_by(|a, b| a.file_name().cmp(&b.file_name()).then_with(|| a.cmp(b)));
    let mut hasher = Sha256::new();
    let mut buf = vec![0u8; 1 << 16];
    for path in &paths {
        let io = |source| DatasetError::Io {
            what: "reading voyage",
            path: path.clone(),
            source,
        };
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        hasher.update((name.len() as u64).to_le_bytes());
        hasher.update(name.as_bytes());
        let mut file = File::open(path).map_err(io)?;
        let len = file.metadata().map_err(io)?.len();
        hasher.update(len.to_le_bytes());
        loop {
            let n = file.read(&mut buf).map_err(io)?;
            if n == 0 {
                break;
            }
            hasher.update(&buf[..n]);
        }
    }
    Ok(hasher
        .finalize()
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect())
}

/// The paper's estimated encounter frame of `voyages`: [`Track::mean_of`] their own tracks
/// (same dt and length required; the error names the voyage).
pub fn estimate_frame(voyages: &[VoyageData]) -> Result<Track, DatasetError> {
    let tracks: Vec<Track> = voyages.iter().map(|v| v.track.clone()).collect();
    Track::mean_of(&tracks).map_err(|source| {
        let what = match &source {
            FrameError::Track { index, .. }
            | FrameError::DtMismatch { index, .. }
            | FrameError::LengthMismatch { index, .. } => voyages
                .get(*index)
                .map_or_else(String::new, |v| format!(" (voyage {})", v.name)),
            _ => String::new(),
        };
        DatasetError::Frame {
            what: format!("estimating the frame{what}"),
            source,
        }
    })
}

/// What a dataset is made of: the outputs, the probes and the frame they move with.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DatasetSpec {
    pub outputs: Outputs,
    pub probes: ProbeLayout,
    /// Inputs after the probes (each step's from the voyage's trailing track).
    pub conditions: Vec<shipcast_core::features::Condition>,
    /// Outputs predicted about a condition ([`shipcast_core::features::About`]).
    pub about: shipcast_core::features::About,
    pub frame: FrameMode,
}

impl DatasetSpec {
    /// What the model `meta` sees: its outputs, probes, conditions and frame.
    pub fn of(meta: &shipcast_core::model::dir::ModelMeta) -> Self {
        Self {
            outputs: meta.outputs,
            probes: meta.probes.clone(),
            conditions: meta.conditions.clone(),
            about: meta.about.clone(),
            frame: meta.frame_mode,
        }
    }
}

/// The path the probes follow for voyage `v` under `mode`: the estimated frame at the voyage's
/// times since its start ([`Track::pose_at`], so an estimated frame shorter than the voyage is
/// extrapolated linearly), or the voyage's own poses (`Actual` and `Anchored`; see
/// [`shipcast_core::frame`] on why the anchored nowcast frame is the actual one).
pub fn frame_poses(v: &VoyageData, mode: FrameMode, estimated: &Track) -> Vec<Pose> {
    match mode {
        FrameMode::Estimated => {
            let t0 = v.times.first().copied().unwrap_or(0.0);
            v.times.iter().map(|&t| estimated.pose_at(t - t0)).collect()
        }
        FrameMode::Actual | FrameMode::Anchored => v.track.poses.clone(),
    }
}

/// Builds `X[M, T, K + C]` (probe elevations, m, along the frame of `spec.frame`, then the
/// conditions, each from the voyage's own trailing track as the daemon's) and `Y[M, T, 6]`
/// (the labels of `spec.outputs`) in physical units, one run per voyage in the given order.
/// All voyages must have the same number of steps (the error names the first that differs);
/// `estimated` is only used (and validated) with [`FrameMode::Estimated`].
pub fn build(
    voyages: &[VoyageData],
    spec: &DatasetSpec,
    estimated: &Track,
) -> Result<Dataset, DatasetError> {
    spec.probes.validate()?;
    let first = voyages.first().ok_or_else(|| DatasetError::Shape {
        reason: "no voyages to build from".to_owned(),
    })?;
    let steps = first.steps();
    for v in voyages {
        if v.steps() != steps || v.times.len() != steps || v.track.len() != steps {
            return Err(DatasetError::StepsMismatch {
                voyage: v.name.clone(),
                steps: v.steps(),
                first: first.name.clone(),
                expected: steps,
            });
        }
    }
    if spec.frame == FrameMode::Estimated {
        estimated.validate().map_err(|source| DatasetError::Frame {
            what: "estimated frame".to_owned(),
            source,
        })?;
    }
    let offsets = LabelOffsets::new(spec.outputs, &spec.conditions, &spec.about)
        .map_err(|reason| DatasetError::Shape { reason })?;
    let c = spec.conditions.len();
    let k = spec.probes.len() + c;
    let parts: Vec<(Vec<f32>, Vec<f32>)> = voyages
        .par_iter()
        .map(|v| -> Result<_, DatasetError> {
            let poses = frame_poses(v, spec.frame, estimated);
            let x = probes::elevations(&v.field, &spec.probes, &poses, &v.times)?;
            let surge: Vec<f64> = v.states.iter().map(|s| s.u).collect();
            let q =
                features::trailing_conditions(&spec.conditions, &v.times, &v.track.poses, &surge);
            let x = features::with_conditions(&x, spec.probes.len(), &q, c);
            let y = v
                .states
                .iter()
                .flat_map(|s| spec.outputs.label(s))
                .map(|l| l as f32)
                .collect();
            Ok((x, y))
        })
        .collect::<Result<_, _>>()?;
    let mut x = Vec::with_capacity(voyages.len() * steps * k);
    let mut y = Vec::with_capacity(voyages.len() * steps * OUTPUT_COUNT);
    for (px, py) in parts {
        x.extend(px);
        y.extend(py);
    }
    Ok(Dataset {
        runs: voyages.len(),
        steps,
        features: k,
        outputs: OUTPUT_COUNT,
        x,
        y,
        names: voyages.iter().map(|v| v.name.clone()).collect(),
        standardised: false,
        offsets,
    })
}

impl Dataset {
    /// The scaler of the input features (probes) of this physical-units dataset: per column
    /// over all runs and steps. Fit it on the training set only.
    pub fn scaler_x(&self) -> Result<Scaler, DatasetError> {
        self.check_physical("scaler_x")?;
        Ok(Scaler::fit(&self.x, self.features)?)
    }

    /// The scaler of the outputs (labels) of this physical-units dataset, as
    /// [`Dataset::scaler_x`].
    pub fn scaler_y(&self) -> Result<Scaler, DatasetError> {
        self.check_physical("scaler_y")?;
        Ok(Scaler::fit(&self.relative_y(), self.outputs)?)
    }

    /// The labels less their offsets ([`Dataset::offsets`]), row by row: what the network
    /// is trained to predict, before scaling. The labels themselves when none is relative.
    fn relative_y(&self) -> std::borrow::Cow<'_, [f32]> {
        if self.offsets.is_empty() || self.outputs != OUTPUT_COUNT {
            return std::borrow::Cow::Borrowed(&self.y);
        }
        let mut y = self.y.clone();
        for (row, x) in y
            .chunks_exact_mut(self.outputs)
            .zip(self.x.chunks_exact(self.features))
        {
            for (v, o) in row.iter_mut().zip(self.offsets.of(x)) {
                *v = (f64::from(*v) - o) as f32;
            }
        }
        std::borrow::Cow::Owned(y)
    }

    fn check_physical(&self, what: &str) -> Result<(), DatasetError> {
        if self.standardised {
            return Err(DatasetError::Scaler {
                reason: format!("{what}: the dataset is already standardised"),
            });
        }
        self.validate()
    }

    /// Checks the shape (`x` and `y` hold `runs × steps × features` and `runs × steps × outputs`
    /// values, one name per run) and that every value is finite.
    pub fn validate(&self) -> Result<(), DatasetError> {
        let bad = |reason: String| Err(DatasetError::Shape { reason });
        let rows = self.runs * self.steps;
        if self.x.len() != rows * self.features {
            return bad(format!(
                "x has {} values, expected runs {} × steps {} × features {}",
                self.x.len(),
                self.runs,
                self.steps,
                self.features
            ));
        }
        if self.y.len() != rows * self.outputs {
            return bad(format!(
                "y has {} values, expected runs {} × steps {} × outputs {}",
                self.y.len(),
                self.runs,
                self.steps,
                self.outputs
            ));
        }
        if self.names.len() != self.runs {
            return bad(format!("{} names for {} runs", self.names.len(), self.runs));
        }
        if let Some(i) = self.x.iter().position(|v| !v.is_finite()) {
            let (m, t) = (
                i / (self.steps * self.features),
                i / self.features % self.steps,
            );
            return bad(format!("x of run {m} step {t} is {}", self.x[i]));
        }
        if let Some(i) = self.y.iter().position(|v| !v.is_finite()) {
            let (m, t) = (
                i / (self.steps * self.outputs),
                i / self.outputs % self.steps,
            );
            return bad(format!("y of run {m} step {t} is {}", self.y[i]));
        }
        Ok(())
    }

    /// The dataset as the network sees it: `x` scaled by `sx`, `y` by `sy` (fitted on the
    /// training set with [`Scaler::fit_x`], [`Scaler::fit_y`]); computed in f64, stored in f32.
    pub fn standardised(&self, sx: &Scaler, sy: &Scaler) -> Result<Dataset, DatasetError> {
        self.check_physical("standardised")?;
        sx.validate()?;
        sy.validate()?;
        if sx.columns() != self.features || sy.columns() != self.outputs {
            return Err(DatasetError::Scaler {
                reason: format!(
                    "scalers of {} features and {} outputs for a dataset of {} and {}",
                    sx.columns(),
                    sy.columns(),
                    self.features,
                    self.outputs
                ),
            });
        }
        Ok(Dataset {
            x: sx.apply_f32(&self.x),
            y: sy.apply_f32(&self.relative_y()),
            names: self.names.clone(),
            standardised: true,
            offsets: self.offsets.clone(),
            ..*self
        })
    }

    /// The runs at `indices` (in that order), e.g. a training or held-out split.
    pub fn subset(&self, indices: &[usize]) -> Result<Dataset, DatasetError> {
        self.validate()?;
        if let Some(&i) = indices.iter().find(|&&i| i >= self.runs) {
            return Err(DatasetError::Shape {
                reason: format!("run {i} out of range (the dataset has {} runs)", self.runs),
            });
        }
        let mut x = Vec::with_capacity(indices.len() * self.steps * self.features);
        let mut y = Vec::with_capacity(indices.len() * self.steps * self.outputs);
        for &i in indices {
            x.extend_from_slice(self.x_run(i));
            y.extend_from_slice(self.y_run(i));
        }
        Ok(Dataset {
            runs: indices.len(),
            x,
            y,
            names: indices.iter().map(|&i| self.names[i].clone()).collect(),
            offsets: self.offsets.clone(),
            ..*self
        })
    }

    /// The inputs of run `m`: `steps × features`, row-major. Panics if `m ≥ runs`.
    pub fn x_run(&self, m: usize) -> &[f32] {
        let n = self.steps * self.features;
        &self.x[m * n..(m + 1) * n]
    }

    /// What run `m`'s labels are relative to, `steps × outputs` row-major
    /// ([`Dataset::offsets`], from its physical inputs); empty when no output is. Panics if
    /// `m ≥ runs`.
    pub fn offsets_run(&self, m: usize) -> Vec<f64> {
        if self.offsets.is_empty() {
            return Vec::new();
        }
        self.x_run(m)
            .chunks_exact(self.features)
            .flat_map(|x| self.offsets.of(x))
            .collect()
    }

    /// The labels of run `m`: `steps × outputs`, row-major. Panics if `m ≥ runs`.
    pub fn y_run(&self, m: usize) -> &[f32] {
        let n = self.steps * self.outputs;
        &self.y[m * n..(m + 1) * n]
    }
}

#[cfg(test)]
mod tests;
