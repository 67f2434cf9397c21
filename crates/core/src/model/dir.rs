//! The model directory: `weights.safetensors` (f32, PyTorch's names and layout) and
//! `model.json` (architecture — `architecture`, absent for the paper's pure LSTM, and `spec` —, outputs and their names and units, probe layout, frame mode and
//! estimated frame, scalers, scenario, a hash of the training voyages, free training info and a
//! format version), and optionally the σ calibration by lead time ([`Calibration`], written by
//! `shipcast calibrate`). Loading validates all of it and names what is wrong and where; a
//! model without calibration loads and says so (`calibration` absent).
//!
//! Owns the format only; the contents come from `train` (scalers, datasets), `probes` and
//! `frame`.

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use super::{Architecture, ModelError, Spec, Weights};
use crate::features::{Outputs, Scaler};
use crate::frame::{FrameMode, Track};
use crate::probes::ProbeLayout;

/// The format version this build writes and reads.
pub const FORMAT_VERSION: u32 = 1;
pub const WEIGHTS_FILE: &str = "weights.safetensors";
pub const META_FILE: &str = "model.json";

/// `model.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelMeta {
    /// Format of the directory; this build reads [`FORMAT_VERSION`].
    pub format_version: u32,
    /// `lstm` (the paper's; also what a `model.json` without the field is) or `lstm_fir` (the
    /// LSTM plus a linear FIR path, `linear.*` tensors in the weights).
    #[serde(default, skip_serializing_if = "Architecture::is_lstm")]
    pub architecture: Architecture,
    pub spec: Spec,
    pub outputs: Outputs,
    /// One name per output, e.g. `"heave"`.
    pub dof_names: Vec<String>,
    /// One unit per output, e.g. `"m"`, `"rad"`, `"m/s"`.
    pub dof_units: Vec<String>,
    pub probes: ProbeLayout,
    /// Inputs beside the probes, one column each after them ([`crate::features::Condition`]);
    /// absent: the probes alone (the paper's, and every model from before conditions).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub conditions: Vec<crate::features::Condition>,
    /// Outputs predicted about a condition input (`{"u": "speed"}`: surge's label is `u − U`;
    /// [`crate::features::About`]); absent: every output absolute.
    #[serde(default, skip_serializing_if = "std::collections::BTreeMap::is_empty")]
    pub about: crate::features::About,
    pub frame_mode: FrameMode,
    pub estimated_frame: Track,
    /// Standardisation of the inputs, one entry per probe, then one per condition.
    pub scaler_x: Scaler,
    /// Standardisation of the outputs, one entry per DoF.
    pub scaler_y: Scaler,
    /// Scenario name of the training voyages.
    pub scenario: String,
    /// Hash of the training voyages (hex).
    pub training_voyages_hash: String,
    /// Free training record: epochs run, seed, learning rate, seconds, command line, …
    #[serde(default)]
    pub training: serde_json::Value,
    /// The ensemble σ's correction by DoF and lead (`shipcast calibrate`); absent: the
    /// published σ is the raw MC-dropout spread.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub calibration: Option<Calibration>,
    /// σ calibrations fitted with the wave field reconstructed from another source, by source
    /// name as the daemon's `[reconstruction] source` says it (`radar`, `sensor`; `shipcast
    /// calibrate --source`): a daemon forecasting from that source uses its block in place of
    /// `calibration` ([`ModelMeta::use_calibration_of`]). Absent: every source uses
    /// `calibration`.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub calibration_by_source: BTreeMap<String, Calibration>,
    /// What the model was trained on, measured over its training voyages (`shipcast
    /// envelope`, written by `shipcast train`); absent: the daemon cannot say when a
    /// forecast's conditions leave it (it says so once at start).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub envelope: Option<super::envelope::Envelope>,
}

/// The correction of the ensemble's σ by DoF and lead time, fitted on calibration voyages kept
/// apart from training and evaluation: the published σ at lead `h` (0 the nowcast) of DoF `d`
/// is the MC-dropout σ times `scale[d][h]` (the last lead's scale beyond the fitted horizon).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Calibration {
    /// How the scale was fitted: `conformal_q95` (the 95 % quantile of |z| / 2, z the
    /// normalised error, so that ±2σ holds 95 %) or `rms` (the RMS of z, so that z has unit
    /// variance).
    pub method: String,
    /// Hash of the calibration voyages ([`crate::train::dataset::voyages_hash`]).
    pub voyages_hash: String,
    /// Calibration voyages and scored forecasts.
    pub voyages: usize,
    pub forecasts: u64,
    /// Ensemble members, the model's dt (s) and the horizon frame the scale was fitted with.
    pub members: usize,
    pub dt: f64,
    #[serde(default)]
    pub frame: String,
    /// The rollout masks the scale was fitted with (`per_step` or `held`; empty: per step).
    #[serde(default)]
    pub masks: String,
    /// Data time skipped at each voyage's start (the warm-up, s).
    pub warmup_s: f64,
    /// `[dof][lead]`, lead `0..=H`: the σ scale (> 0).
    pub scale: Vec<Vec<f64>>,
    /// Free record: seeds, command line, the other method's scales, …
    #[serde(default)]
    pub info: serde_json::Value,
}

impl Calibration {
    /// The scale for DoF `d` at lead `h` steps (0 the nowcast); 1 for an unknown DoF.
    pub fn scale(&self, d: usize, h: usize) -> f64 {
        self.scale
            .get(d)
            .and_then(|row| row.get(h).or(row.last()))
            .copied()
            .unwrap_or(1.0)
    }

    /// Checks the block found at `key` (`calibration`, `calibration_by_source.radar`).
    fn validate(&self, outputs: usize, key: &str) -> Result<(), String> {
        if self.scale.len() != outputs {
            return Err(format!(
                "{META_FILE}: {key}.scale has {} rows, spec.outputs is {outputs}",
                self.scale.len()
            ));
        }
        for (d, row) in self.scale.iter().enumerate() {
            if row.is_empty() {
                return Err(format!("{META_FILE}: {key}.scale[{d}] is empty"));
            }
            if let Some(h) = row.iter().position(|v| !(v.is_finite() && *v > 0.0)) {
                return Err(format!(
                    "{META_FILE}: {key}.scale[{d}][{h}] is {}, expected finite and > 0",
                    row[h]
                ));
            }
        }
        Ok(())
    }
}

/// A whole model directory in memory.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelFiles {
    pub meta: ModelMeta,
    pub weights: Weights,
}

fn dir_err(dir: &Path, msg: impl Into<String>) -> ModelError {
    ModelError::Dir {
        dir: dir.display().to_string(),
        msg: msg.into(),
    }
}

fn check_scaler(s: &Scaler, n: usize, what: &str, per: &str) -> Result<(), String> {
    if s.mean.len() != n || s.std.len() != n {
        return Err(format!(
            "{META_FILE}: {what} has {} means and {} stds, expected {n} (one per {per})",
            s.mean.len(),
            s.std.len()
        ));
    }
    if let Some(i) = s.mean.iter().position(|v| !v.is_finite()) {
        return Err(format!("{META_FILE}: {what}.mean[{i}] is {}", s.mean[i]));
    }
    if let Some(i) = s.std.iter().position(|v| !(v.is_finite() && *v > 0.0)) {
        return Err(format!(
            "{META_FILE}: {what}.std[{i}] is {}, expected finite and > 0",
            s.std[i]
        ));
    }
    Ok(())
}

impl ModelMeta {
    /// The network's input width: the probes, then the conditions.
    pub fn inputs(&self) -> usize {
        self.probes.len() + self.conditions.len()
    }

    /// [`ModelMeta::about`] resolved: what each output's label is relative to, from a row of
    /// condition values ([`crate::features::LabelOffsets::of`]). Checked by
    /// [`ModelMeta::validate`]; an unchecked one that does not resolve is empty.
    pub fn label_offsets(&self) -> crate::features::LabelOffsets {
        self.resolve_about().unwrap_or_default()
    }

    fn resolve_about(&self) -> Result<crate::features::LabelOffsets, String> {
        crate::features::LabelOffsets::new(self.outputs, &self.conditions, &self.about)
    }

    /// The standardisation of the probe columns alone (what the envelope's probe statistics
    /// use).
    pub fn probe_scaler(&self) -> Scaler {
        let k = self.probes.len().min(self.scaler_x.mean.len());
        Scaler {
            mean: self.scaler_x.mean[..k].to_vec(),
            std: self.scaler_x.std[..k].to_vec(),
        }
    }

    /// Checks every field against the others; the message names the field.
    pub fn validate(&self) -> Result<(), String> {
        if self.format_version != FORMAT_VERSION {
            return Err(format!(
                "{META_FILE}: unknown format_version {} (this build reads {FORMAT_VERSION})",
                self.format_version
            ));
        }
        self.spec
            .validate()
            .map_err(|e| format!("{META_FILE}: {e}"))?;
        if let Some(e) = &self.envelope {
            e.validate().map_err(|e| format!("{META_FILE}: {e}"))?;
        }
        let s = &self.spec;
        if self.dof_names.len() != s.outputs {
            return Err(format!(
                "{META_FILE}: dof_names has {} names, spec.outputs is {}",
                self.dof_names.len(),
                s.outputs
            ));
        }
        if self.dof_units.len() != s.outputs {
            return Err(format!(
                "{META_FILE}: dof_units has {} units, spec.outputs is {}",
                self.dof_units.len(),
                s.outputs
            ));
        }
        if self.inputs() != s.input {
            return Err(format!(
                "{META_FILE}: probes has {} offsets and {} conditions, spec.input is {}",
                self.probes.offsets.len(),
                self.conditions.len(),
                s.input
            ));
        }
        self.probes
            .validate()
            .map_err(|e| format!("{META_FILE}: {e}"))?;
        self.resolve_about()
            .map_err(|e| format!("{META_FILE}: {e}"))?;
        check_scaler(&self.scaler_x, s.input, "scaler_x", "probe and condition")?;
        check_scaler(&self.scaler_y, s.outputs, "scaler_y", "output")?;
        let f = &self.estimated_frame;
        if !(f.dt.is_finite() && f.dt > 0.0 && f.dt <= 3600.0) {
            return Err(format!(
                "{META_FILE}: estimated_frame.dt is {}, expected in (0, 3600] s",
                f.dt
            ));
        }
        if f.poses.is_empty() {
            return Err(format!("{META_FILE}: estimated_frame has no poses"));
        }
        if let Some(i) = f
            .poses
            .iter()
            .position(|p| !(p.x.is_finite() && p.y.is_finite() && p.yaw.is_finite()))
        {
            return Err(format!(
                "{META_FILE}: estimated_frame.poses[{i}] is not finite"
            ));
        }
        if self.training_voyages_hash.is_empty() {
            return Err(format!("{META_FILE}: training_voyages_hash is empty"));
        }
        if let Some(c) = &self.calibration {
            c.validate(s.outputs, "calibration")?;
        }
        for (source, c) in &self.calibration_by_source {
            c.validate(s.outputs, &format!("calibration_by_source.{source}"))?;
        }
        Ok(())
    }

    /// Puts the σ calibration fitted for wave source `source` (`radar`, `sensor`) in effect
    /// as `calibration`, if the model has one; returns whether it had. `None` (the received
    /// field) keeps `calibration`.
    pub fn use_calibration_of(&mut self, source: Option<&str>) -> bool {
        match source.and_then(|s| self.calibration_by_source.get(s)) {
            Some(c) => {
                self.calibration = Some(c.clone());
                true
            }
            None => false,
        }
    }
}

/// The weights' architecture against `model.json`'s.
fn check_architecture(meta: &ModelMeta, w: &Weights) -> Result<(), String> {
    if w.architecture() != meta.architecture {
        return Err(format!(
            "{META_FILE} says architecture {}, {WEIGHTS_FILE} holds {} (linear.* tensors {})",
            meta.architecture.as_str(),
            w.architecture().as_str(),
            if w.linear.is_some() {
                "present"
            } else {
                "absent"
            }
        ));
    }
    Ok(())
}

/// Writes `model.json` and `weights.safetensors` into `dir` (created if missing), after
/// validating them.
pub fn save(dir: &Path, files: &ModelFiles) -> Result<(), ModelError> {
    files.meta.validate().map_err(|m| dir_err(dir, m))?;
    check_architecture(&files.meta, &files.weights).map_err(|m| dir_err(dir, m))?;
    if files.weights.spec != files.meta.spec {
        return Err(dir_err(
            dir,
            format!(
                "weights are for {:?}, {META_FILE} says {:?}",
                files.weights.spec, files.meta.spec
            ),
        ));
    }
    std::fs::create_dir_all(dir).map_err(|e| dir_err(dir, format!("creating: {e}")))?;
    files.weights.save(&dir.join(WEIGHTS_FILE))?;
    save_meta(dir, &files.meta)
}

/// Validates `meta` and writes it as the directory's `model.json` alone (a block added to a
/// model, the weights untouched: `calibrate`, `envelope`).
pub fn save_meta(dir: &Path, meta: &ModelMeta) -> Result<(), ModelError> {
    meta.validate().map_err(|m| dir_err(dir, m))?;
    let json = serde_json::to_string_pretty(meta)
        .map_err(|e| dir_err(dir, format!("{META_FILE}: {e}")))?;
    std::fs::write(dir.join(META_FILE), json + "\n")
        .map_err(|e| dir_err(dir, format!("{META_FILE}: {e}")))?;
    Ok(())
}

/// Reads and validates a model directory.
pub fn load(dir: &Path) -> Result<ModelFiles, ModelError> {
    let text = std::fs::read_to_string(dir.join(META_FILE))
        .map_err(|e| dir_err(dir, format!("{META_FILE}: {e}")))?;
    let meta: ModelMeta =
        serde_json::from_str(&text).map_err(|e| dir_err(dir, format!("{META_FILE}: {e}")))?;
    meta.validate().map_err(|m| dir_err(dir, m))?;
    let wpath = dir.join(WEIGHTS_FILE);
    if !wpath.is_file() {
        return Err(dir_err(dir, format!("{WEIGHTS_FILE}: missing")));
    }
    let tensors = super::read_safetensors(&wpath).map_err(|e| match e {
        ModelError::Weights { msg, .. } => dir_err(dir, format!("{WEIGHTS_FILE}: {msg}")),
        other => dir_err(dir, format!("{WEIGHTS_FILE}: {other}")),
    })?;
    let weights = Weights::from_named(&meta.spec, tensors, WEIGHTS_FILE).map_err(|e| match e {
        ModelError::Weights { path, msg } => dir_err(dir, format!("{path}: {msg}")),
        other => dir_err(dir, other.to_string()),
    })?;
    check_architecture(&meta, &weights).map_err(|m| dir_err(dir, m))?;
    Ok(ModelFiles { meta, weights })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame::Pose;

    fn sample() -> ModelFiles {
        let spec = Spec {
            input: 3,
            hidden: 5,
            layers: 2,
            dropout: 0.1,
            outputs: 6,
        };
        let meta = ModelMeta {
            format_version: 1,
            architecture: Architecture::Lstm,
            spec,
            outputs: Outputs::CourseKeeping,
            dof_names: ["u", "v", "heave", "roll", "pitch", "yaw"]
                .map(String::from)
                .to_vec(),
            dof_units: ["m/s", "m/s", "m", "rad", "rad", "rad"]
                .map(String::from)
                .to_vec(),
            probes: ProbeLayout::centreline(vec![-10.0, 0.0, 10.0]),
            conditions: Vec::new(),
            about: Default::default(),
            frame_mode: FrameMode::Estimated,
            estimated_frame: Track {
                dt: 0.5,
                poses: vec![Pose::default(); 4],
            },
            scaler_x: Scaler {
                mean: vec![0.0; 3],
                std: vec![1.0; 3],
            },
            scaler_y: Scaler {
                mean: vec![0.0; 6],
                std: vec![1.0; 6],
            },
            scenario: "course-keeping".into(),
            training_voyages_hash: "abc123".into(),
            training: serde_json::json!({"epochs": 3}),
            calibration: None,
            calibration_by_source: Default::default(),
            envelope: None,
        };
        let weights = Weights::init(&spec, 1).unwrap();
        ModelFiles { meta, weights }
    }

    fn load_err(f: impl FnOnce(&Path)) -> String {
        let d = tempfile::tempdir().unwrap();
        save(d.path(), &sample()).unwrap();
        f(d.path());
        let e = load(d.path()).unwrap_err().to_string();
        assert!(
            e.starts_with(&format!("model dir {}", d.path().display())),
            "{e}"
        );
        e
    }

    fn edit_meta(dir: &Path, f: impl FnOnce(&mut serde_json::Value)) {
        let p = dir.join(META_FILE);
        let mut v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
        f(&mut v);
        std::fs::write(p, v.to_string()).unwrap();
    }

    fn edit_weights(dir: &Path, f: impl FnOnce(&mut crate::model::NamedTensors)) {
        let p = dir.join(WEIGHTS_FILE);
        let mut t = crate::model::read_safetensors(&p).unwrap();
        f(&mut t);
        let map: std::collections::HashMap<String, candle_core::Tensor> = t
            .into_iter()
            .map(|(k, (s, d))| {
                (
                    k,
                    candle_core::Tensor::from_vec(d, s, &candle_core::Device::Cpu).unwrap(),
                )
            })
            .collect();
        candle_core::safetensors::save(&map, &p).unwrap();
    }

    #[test]
    fn round_trip() {
        let d = tempfile::tempdir().unwrap();
        let s = sample();
        save(d.path(), &s).unwrap();
        assert_eq!(load(d.path()).unwrap(), s);
    }

    #[test]
    fn lstm_fir_round_trips_and_old_model_json_loads_as_pure_lstm() {
        let d = tempfile::tempdir().unwrap();
        let mut s = sample();
        // The pure LSTM writes no `architecture` (its model.json is as before the field).
        save(d.path(), &s).unwrap();
        let text = std::fs::read_to_string(d.path().join(META_FILE)).unwrap();
        assert!(!text.contains("architecture"), "{text}");
        assert_eq!(
            load(d.path()).unwrap().meta.architecture,
            Architecture::Lstm
        );
        let mut lin = crate::model::linear::LinearWeights::zeros(3, 6, 5);
        lin.weight[7] = 0.25;
        lin.bias[2] = -1.5;
        s.weights.linear = Some(lin);
        s.meta.architecture = Architecture::LstmFir;
        save(d.path(), &s).unwrap();
        let text = std::fs::read_to_string(d.path().join(META_FILE)).unwrap();
        assert!(text.contains(r#""architecture": "lstm_fir""#), "{text}");
        assert_eq!(load(d.path()).unwrap(), s);
        // Weights and model.json that disagree are refused, both ways, naming both files.
        let e = load_err(|p| {
            save(p, &s).unwrap();
            edit_meta(p, |v| {
                drop(v.as_object_mut().unwrap().remove("architecture"))
            })
        });
        assert!(
            e.contains("model.json says architecture lstm, weights.safetensors holds lstm_fir"),
            "{e}"
        );
        let e = load_err(|p| edit_meta(p, |v| v["architecture"] = "lstm_fir".into()));
        assert!(e.contains("says architecture lstm_fir"), "{e}");
        let e = load_err(|p| edit_meta(p, |v| v["architecture"] = "gru".into()));
        assert!(e.contains("unknown variant `gru`"), "{e}");
    }

    #[test]
    fn calibration_round_trips_and_is_checked() {
        let d = tempfile::tempdir().unwrap();
        let mut s = sample();
        // Absent: loads, and says so.
        save(d.path(), &s).unwrap();
        assert!(load(d.path()).unwrap().meta.calibration.is_none());
        let text = std::fs::read_to_string(d.path().join(META_FILE)).unwrap();
        assert!(!text.contains("calibration"), "{text}");
        let c = Calibration {
            method: "conformal_q95".into(),
            voyages_hash: "feed".into(),
            voyages: 2,
            forecasts: 10,
            members: 4,
            dt: 0.5,
            frame: "mean_motion".into(),
            masks: "held".into(),
            warmup_s: 90.0,
            scale: vec![vec![1.0, 2.0, 3.0]; 6],
            info: serde_json::Value::Null,
        };
        assert_eq!(c.scale(1, 0), 1.0);
        assert_eq!(c.scale(1, 2), 3.0);
        assert_eq!(c.scale(1, 99), 3.0);
        assert_eq!(c.scale(9, 0), 1.0);
        s.meta.calibration = Some(c);
        save(d.path(), &s).unwrap();
        assert_eq!(load(d.path()).unwrap(), s);
        let e = load_err(|p| {
            save(p, &s).unwrap();
            edit_meta(p, |v| v["calibration"]["scale"][4][1] = (-1.0).into())
        });
        assert!(e.contains("calibration.scale[4][1] is -1"), "{e}");
        // A block per wave source: round trips, is checked by its key, and is put in effect
        // for its source only.
        let mut radar = s.meta.calibration.clone().unwrap();
        radar.scale = vec![vec![5.0]; 6];
        s.meta
            .calibration_by_source
            .insert("radar".into(), radar.clone());
        save(d.path(), &s).unwrap();
        assert_eq!(load(d.path()).unwrap(), s);
        let e = load_err(|p| {
            save(p, &s).unwrap();
            edit_meta(p, |v| {
                v["calibration_by_source"]["radar"]["scale"][2][0] = 0.0.into()
            })
        });
        assert!(
            e.contains("calibration_by_source.radar.scale[2][0] is 0"),
            "{e}"
        );
        let mut m = s.meta.clone();
        assert!(!m.use_calibration_of(None) && !m.use_calibration_of(Some("sensor")));
        assert_eq!(m.calibration, s.meta.calibration);
        assert!(m.use_calibration_of(Some("radar")));
        assert_eq!(m.calibration, Some(radar));
    }

    #[test]
    fn wrong_shape_names_tensor_and_shapes() {
        let e = load_err(|d| {
            edit_weights(d, |t| {
                t.insert("lstm.weight_hh_l1".into(), (vec![20, 4], vec![0.0; 80]));
            })
        });
        assert!(
            e.contains(
                "weights.safetensors: tensor lstm.weight_hh_l1 has shape [20, 4], expected [20, 5]"
            ),
            "{e}"
        );
        assert!(e.contains("hidden 5"), "{e}");
    }

    #[test]
    fn missing_extra_and_nan_tensors() {
        let e = load_err(|d| edit_weights(d, |t| drop(t.remove("head.bias"))));
        assert!(e.contains("tensor head.bias is missing"), "{e}");
        let e = load_err(|d| {
            edit_weights(d, |t| {
                t.insert("lstm.weight_ih_l2".into(), (vec![1], vec![0.0]));
            })
        });
        assert!(e.contains("unexpected tensor(s) lstm.weight_ih_l2"), "{e}");
        let e = load_err(|d| {
            edit_weights(d, |t| {
                if let Some((_, v)) = t.get_mut("lstm.bias_ih_l0") {
                    v[3] = f32::NAN;
                }
            })
        });
        assert!(
            e.contains("tensor lstm.bias_ih_l0: element 3 is NaN"),
            "{e}"
        );
        let e = load_err(|d| std::fs::remove_file(d.join(WEIGHTS_FILE)).unwrap());
        assert!(e.contains("weights.safetensors: missing"), "{e}");
    }

    #[test]
    fn meta_errors_are_precise() {
        let e = load_err(|d| edit_meta(d, |v| v["format_version"] = 7.into()));
        assert!(e.contains("unknown format_version 7"), "{e}");
        let e =
            load_err(|d| edit_meta(d, |v| v["scaler_x"]["mean"] = serde_json::json!([0.0, 0.0])));
        assert!(
            e.contains("scaler_x has 2 means and 3 stds, expected 3 (one per probe and condition)"),
            "{e}"
        );
        let e = load_err(|d| edit_meta(d, |v| v["dof_names"] = serde_json::json!(["u"])));
        assert!(
            e.contains("dof_names has 1 names, spec.outputs is 6"),
            "{e}"
        );
        let e = load_err(|d| edit_meta(d, |v| v["scaler_y"]["std"][2] = 0.0.into()));
        assert!(e.contains("scaler_y.std[2] is 0"), "{e}");
        let e = load_err(|d| edit_meta(d, |v| v["probes"]["offsets"] = serde_json::json!([1.0])));
        assert!(
            e.contains("probes has 1 offsets and 0 conditions, spec.input is 3"),
            "{e}"
        );
        let e = load_err(|d| edit_meta(d, |v| v["spec"]["dropout"] = 1.5.into()));
        assert!(e.contains("dropout = 1.5"), "{e}");
        let e = load_err(|d| edit_meta(d, |v| v["colour"] = "red".into()));
        assert!(e.contains("unknown field `colour`"), "{e}");
        let e = load_err(|d| std::fs::write(d.join(META_FILE), "{").unwrap());
        assert!(e.contains("model.json"), "{e}");
    }
}
