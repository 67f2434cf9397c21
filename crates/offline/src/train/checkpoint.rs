//! Training checkpoints: `checkpoint.json` (config, spec, epoch, optimiser settings and step,
//! generator state, best loss, history) and `checkpoint.safetensors` (current and best weights
//! and Adam's moments, one tensor each under `weights/`, `best/`, `adam_m/`, `adam_v/`),
//! written atomically so that a resumed run continues exactly. Owns the format only; the loop
//! is [`super::fit`]'s.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use candle_core::{Device, Tensor};
use serde::{Deserialize, Serialize};

use super::hybrid::Hybrid;
use super::run::{EpochReport, FitError, LoopState, TrainConfig, candle};
use shipcast_core::model::adam::{Adam, AdamConfig};
use shipcast_core::model::ensemble::RngState;
use shipcast_core::model::{NamedTensors, Spec, Weights, read_safetensors};

/// Scalar part of a checkpoint (`checkpoint.json`); tensors are in `checkpoint.safetensors`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct CheckpointMeta {
    format_version: u32,
    config: TrainConfig,
    spec: Spec,
    epoch: usize,
    adam: AdamConfig,
    adam_t: u64,
    rng: RngState,
    best_loss: f64,
    best_epoch: usize,
    since_best: usize,
    history: Vec<EpochReport>,
    seconds: f64,
}

/// File names of a checkpoint inside its directory.
pub const CHECKPOINT_JSON: &str = "checkpoint.json";
pub const CHECKPOINT_TENSORS: &str = "checkpoint.safetensors";

fn ck_err(path: &Path, msg: impl Into<String>) -> FitError {
    FitError::Checkpoint {
        path: path.display().to_string(),
        msg: msg.into(),
    }
}

pub(crate) fn write_checkpoint(
    dir: &Path,
    net: &Hybrid,
    st: &LoopState,
    cfg: &TrainConfig,
) -> Result<(), FitError> {
    std::fs::create_dir_all(dir).map_err(|e| ck_err(dir, format!("creating: {e}")))?;
    let spec = net.spec;
    let cur = net.weights()?;
    let mut map: HashMap<String, Tensor> = HashMap::new();
    let put = |map: &mut HashMap<String, Tensor>, key: String, shape: &[usize], d: &[f32]| {
        Tensor::from_slice(d, shape, &Device::Cpu)
            .map(|t| {
                map.insert(key, t);
            })
            .map_err(candle("checkpoint tensor"))
    };
    for (i, ((name, shape, d), (_, _, bd))) in
        cur.named().into_iter().zip(st.best.named()).enumerate()
    {
        put(&mut map, format!("weights/{name}"), &shape, d)?;
        put(&mut map, format!("best/{name}"), &shape, bd)?;
        put(&mut map, format!("adam_m/{name}"), &shape, &st.adam.m[i])?;
        put(&mut map, format!("adam_v/{name}"), &shape, &st.adam.v[i])?;
    }
    let meta = CheckpointMeta {
        format_version: 1,
        config: cfg.clone(),
        spec,
        epoch: st.epoch,
        adam: st.adam.cfg,
        adam_t: st.adam.t,
        rng: RngState::capture(&st.rng),
        best_loss: st.best_loss,
        best_epoch: st.best_epoch,
        since_best: st.since_best,
        history: st.history.clone(),
        seconds: st.seconds,
    };
    // Write both under temporary names, then rename: a kill at any point leaves the old
    // checkpoint, the new one, or — between the renames — the new tensors beside the old
    // metadata with the new metadata complete under its temporary name, which the epoch stored
    // in both detects and `read_checkpoint` completes.
    let tpath = dir.join(CHECKPOINT_TENSORS);
    let jpath = dir.join(CHECKPOINT_JSON);
    let ttmp = dir.join(format!("{CHECKPOINT_TENSORS}.tmp"));
    let jtmp = dir.join(format!("{CHECKPOINT_JSON}.tmp"));
    let epoch_t = Tensor::from_slice(&[st.epoch as f32], 1, &Device::Cpu)
        .map_err(candle("checkpoint epoch"))?;
    map.insert("epoch".into(), epoch_t);
    candle_core::safetensors::save(&map, &ttmp).map_err(|e| ck_err(&ttmp, e.to_string()))?;
    let json = serde_json::to_string_pretty(&meta).map_err(|e| ck_err(&jtmp, e.to_string()))?;
    std::fs::write(&jtmp, json).map_err(|e| ck_err(&jtmp, e.to_string()))?;
    std::fs::rename(&ttmp, &tpath).map_err(|e| ck_err(&tpath, e.to_string()))?;
    std::fs::rename(&jtmp, &jpath).map_err(|e| ck_err(&jpath, e.to_string()))?;
    Ok(())
}

/// A checkpoint's metadata file.
fn read_meta(path: &Path) -> Result<CheckpointMeta, FitError> {
    let text = std::fs::read_to_string(path).map_err(|e| ck_err(path, e.to_string()))?;
    serde_json::from_str(&text).map_err(|e| ck_err(path, e.to_string()))
}

pub(crate) fn read_checkpoint(
    dir: &Path,
    spec: &Spec,
    cfg: &TrainConfig,
) -> Result<(Hybrid, LoopState), FitError> {
    let jpath: PathBuf = dir.join(CHECKPOINT_JSON);
    let tpath: PathBuf = dir.join(CHECKPOINT_TENSORS);
    let mut meta = read_meta(&jpath)?;
    let mut all = read_safetensors(&tpath).map_err(|e| ck_err(&tpath, e.to_string()))?;
    let epoch_t = all.remove("epoch").and_then(|(_, d)| d.first().copied());
    if epoch_t != Some(meta.epoch as f32) {
        // Killed between `write_checkpoint`'s two renames: its new metadata is complete under
        // the temporary name (written before either rename). Finish the write.
        let jtmp = dir.join(format!("{CHECKPOINT_JSON}.tmp"));
        match read_meta(&jtmp) {
            Ok(new) if epoch_t == Some(new.epoch as f32) => {
                std::fs::rename(&jtmp, &jpath).map_err(|e| ck_err(&jpath, e.to_string()))?;
                tracing::info!(
                    "{}: the checkpoint of epoch {} was cut off before its metadata was in place; completed",
                    dir.display(),
                    new.epoch
                );
                meta = new;
            }
            _ => {
                return Err(ck_err(
                    &tpath,
                    format!(
                        "holds epoch {epoch_t:?}, {CHECKPOINT_JSON} epoch {} (torn checkpoint)",
                        meta.epoch
                    ),
                ));
            }
        }
    }
    if meta.format_version != 1 {
        return Err(ck_err(
            &jpath,
            format!("format_version {}, expected 1", meta.format_version),
        ));
    }
    if meta.spec != *spec {
        return Err(ck_err(
            &jpath,
            format!(
                "network {:?}, but config and data give {:?}",
                meta.spec, spec
            ),
        ));
    }
    let mut same = cfg.clone();
    same.epochs = meta.config.epochs;
    same.patience = meta.config.patience;
    same.checkpoint_every = meta.config.checkpoint_every;
    same.time_limit_s = meta.config.time_limit_s;
    same.anneal_fraction = meta.config.anneal_fraction;
    if same != meta.config {
        return Err(ck_err(
            &jpath,
            format!(
                "written with config {:?}; only epochs, patience, checkpoint_every, time_limit_s and anneal_fraction may change on resume",
                meta.config
            ),
        ));
    }
    let mut groups: [NamedTensors; 4] = Default::default();
    for (k, v) in all {
        let (g, name) = k
            .split_once('/')
            .ok_or_else(|| ck_err(&tpath, format!("unexpected tensor {k}")))?;
        let gi = match g {
            "weights" => 0,
            "best" => 1,
            "adam_m" => 2,
            "adam_v" => 3,
            _ => return Err(ck_err(&tpath, format!("unexpected tensor {k}"))),
        };
        groups[gi].insert(name.to_string(), v);
    }
    let p = tpath.display().to_string();
    let [gw, gb, gm, gv] = groups;
    let cur = Weights::from_named(spec, gw, &format!("{p} (weights/)"))?;
    let best = Weights::from_named(spec, gb, &format!("{p} (best/)"))?;
    let m = Weights::from_named(spec, gm, &format!("{p} (adam_m/)"))?;
    let v = Weights::from_named(spec, gv, &format!("{p} (adam_v/)"))?;
    let net = Hybrid::new(&cur)?;
    let flat =
        |w: &Weights| -> Vec<Vec<f32>> { w.named().iter().map(|(_, _, d)| d.to_vec()).collect() };
    let adam = Adam {
        cfg: meta.adam,
        t: meta.adam_t,
        m: flat(&m),
        v: flat(&v),
    };
    let st = LoopState {
        epoch: meta.epoch,
        adam,
        rng: meta.rng.restore(),
        best,
        best_loss: meta.best_loss,
        best_epoch: meta.best_epoch,
        since_best: meta.since_best,
        history: meta.history,
        seconds: meta.seconds,
    };
    Ok((net, st))
}
