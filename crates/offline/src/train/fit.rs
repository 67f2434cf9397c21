//! The training loop: Adam on the MSE loss over shuffled mini-batches of whole sequences,
//! validation after every epoch, a learning rate reduced on plateaus of the validation loss
//! (`lr_patience`), early stopping that keeps the best-validation weights,
//! checkpoints (weights, best weights, optimiser state, generator state, history) and an exact
//! resume, all from one seed: the same data, config and seed give the same model bit for bit.
//! Checkpoints are [`crate::train::checkpoint`]'s. Either architecture ([`Architecture`]): for `lstm_fir` the linear path starts from the
//! least-squares FIR fit on the training set ([`Fir::fit`], the baseline's) and trains with the
//! LSTM at `linear_lr_scale` times the learning rate. [`fit_from`] continues from given
//! weights (the onboard fine-tuning).
//!
//! Owns no dataset assembly or scaling (`train::dataset`), no progress bar (the CLI draws one
//! from [`EpochReport`]s) and no model directory (`model::dir`).

use std::path::Path;
use std::time::Instant;

use candle_core::{Device, Tensor};
use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;

pub use crate::train::checkpoint::{CHECKPOINT_JSON, CHECKPOINT_TENSORS};
use crate::train::checkpoint::{read_checkpoint, write_checkpoint};
use crate::train::dataset::{Dataset, split_indices};
use crate::train::hybrid::Hybrid;
use shipcast_core::model::adam::{Adam, AdamConfig};
use shipcast_core::model::fir::{Fir, FirConfig};
use shipcast_core::model::linear::LinearWeights;
use shipcast_core::model::lstm::{fill_dropout_mask, gather_time_major};
use shipcast_core::model::{Architecture, Spec, Weights};

pub use crate::train::run::{EpochReport, FitError, Fitted, TrainConfig};
use crate::train::run::{LoopState, candle};

/// Splits `ds` into (train, validation) by runs with [`split_indices`].
pub fn split_validation(
    ds: &Dataset,
    fraction: f64,
    seed: u64,
) -> Result<(Dataset, Dataset), FitError> {
    let (fit, held) = split_indices(ds.runs, fraction, seed);
    let sub = |idx: &[usize]| ds.subset(idx).map_err(|e| FitError::Data(e.to_string()));
    Ok((sub(&fit)?, sub(&held)?))
}

fn check_data(ds: &Dataset, what: &str) -> Result<(), FitError> {
    ds.validate()
        .map_err(|e| FitError::Data(format!("{what}: {e}")))
}

/// Mean squared error of the deterministic forward pass over `ds` (batches of up to 64 runs).
pub fn evaluate_loss(net: &Hybrid, ds: &Dataset) -> Result<f64, FitError> {
    if ds.runs == 0 {
        return Ok(f64::NAN);
    }
    let mut sum = 0f64;
    let all: Vec<usize> = (0..ds.runs).collect();
    for chunk in all.chunks(64) {
        let b = chunk.len();
        let x = gather_time_major(&ds.x, ds.steps, ds.features, chunk);
        let y = gather_time_major(&ds.y, ds.steps, ds.outputs, chunk);
        let rows = ds.steps * b;
        let xt = Tensor::from_vec(x, (rows, ds.features), &Device::Cpu).map_err(candle("val x"))?;
        let yt = Tensor::from_vec(y, (rows, ds.outputs), &Device::Cpu).map_err(candle("val y"))?;
        let l = net
            .forward_tm(&xt, b, ds.steps, None)
            .and_then(|yh| (yh - yt)?.sqr()?.mean_all()?.to_scalar::<f32>())
            .map_err(candle("validation forward"))?;
        sum += l as f64 * b as f64;
    }
    Ok(sum / ds.runs as f64)
}

fn run_epoch(
    net: &Hybrid,
    st: &mut LoopState,
    train: &Dataset,
    cfg: &TrainConfig,
) -> Result<f64, FitError> {
    let spec = net.spec;
    let mut order: Vec<usize> = (0..train.runs).collect();
    if cfg.shuffle {
        order.shuffle(&mut st.rng);
    }
    let mut sum = 0f64;
    let kept = cfg.linear_kept(spec.outputs);
    for batch in order.chunks(cfg.batch_size) {
        let b = batch.len();
        let rows = train.steps * b;
        let x = gather_time_major(&train.x, train.steps, train.features, batch);
        let y = gather_time_major(&train.y, train.steps, train.outputs, batch);
        let xt = Tensor::from_vec(x, (rows, train.features), &Device::Cpu).map_err(candle("x"))?;
        let yt = Tensor::from_vec(y, (rows, train.outputs), &Device::Cpu).map_err(candle("y"))?;
        let masks = if spec.dropout > 0.0 {
            let mut v = Vec::with_capacity(spec.layers);
            for _ in 0..spec.layers {
                let mut m = vec![0f32; rows * spec.hidden];
                fill_dropout_mask(&mut st.rng, spec.dropout, &mut m);
                v.push(
                    Tensor::from_vec(m, (rows, spec.hidden), &Device::Cpu)
                        .map_err(candle("dropout mask"))?,
                );
            }
            Some(v)
        } else {
            None
        };
        let loss = net
            .forward_tm(&xt, b, train.steps, masks.as_deref())
            .and_then(|yh| (yh - yt)?.sqr()?.mean_all())
            .map_err(candle("training forward"))?;
        let lv = loss.to_scalar::<f32>().map_err(candle("loss"))?;
        if !lv.is_finite() {
            return Err(FitError::Data(format!(
                "training loss became {lv} at epoch {} (learning rate {} too high?)",
                st.epoch + 1,
                cfg.learning_rate
            )));
        }
        let grads = loss.backward().map_err(candle("backward pass"))?;
        let before = linear_values(net)?;
        st.adam
            .step_clipped(&net.vars, &grads, cfg.clip_grad_norm)?;
        scale_linear_update(net, &before, cfg.linear_lr_scale, &kept)?;
        sum += lv as f64 * b as f64;
    }
    Ok(sum / train.runs as f64)
}

/// The linear path's current values (empty for the pure LSTM).
fn linear_values(net: &Hybrid) -> Result<Vec<Vec<f32>>, FitError> {
    net.vars[net.linear_vars()]
        .iter()
        .map(|v| {
            v.as_tensor()
                .flatten_all()
                .and_then(|t| t.to_vec1::<f32>())
                .map_err(candle("linear path"))
        })
        .collect()
}

/// Scales the optimiser's last update of the linear path by `scale` (Adam's step is
/// proportional to its learning rate, so this is Adam at `scale` times the rate for it), and
/// undoes it for the outputs not `kept` (`train.linear_outputs`: their rows stay as fitted).
fn scale_linear_update(
    net: &Hybrid,
    before: &[Vec<f32>],
    scale: f64,
    kept: &[bool],
) -> Result<(), FitError> {
    if scale == 1.0 && kept.iter().all(|k| *k) {
        return Ok(());
    }
    let s = scale as f32;
    for (v, old) in net.vars[net.linear_vars()].iter().zip(before) {
        let new = v
            .as_tensor()
            .flatten_all()
            .and_then(|t| t.to_vec1::<f32>())
            .map_err(candle("linear path"))?;
        // weight [outputs, inputs, taps] and bias [outputs]: row d is one contiguous block.
        let row = new.len() / kept.len().max(1);
        let mixed: Vec<f32> = old
            .iter()
            .zip(&new)
            .enumerate()
            .map(|(i, (a, b))| if kept[i / row] { a + s * (b - a) } else { *a })
            .collect();
        Tensor::from_vec(mixed, v.shape(), &Device::Cpu)
            .and_then(|t| v.set(&t))
            .map_err(candle("linear path"))?;
    }
    Ok(())
}

/// The initial weights of a fresh network: PyTorch's initialisation from `cfg.seed`, and for
/// `lstm_fir` the linear path fitted by least squares on `train` (standardised inputs and
/// outputs, the baseline's fit).
pub fn initial_weights(train: &Dataset, cfg: &TrainConfig) -> Result<Weights, FitError> {
    let spec = cfg.spec(train.features, train.outputs);
    let mut w = Weights::init(&spec, cfg.seed)?;
    if cfg.architecture == Architecture::LstmFir {
        let fir = Fir::fit(
            &train.x,
            &train.y,
            train.runs,
            train.steps,
            train.features,
            train.outputs,
            &FirConfig {
                lags: cfg.fir_lags,
                ridge: cfg.fir_ridge,
            },
        )
        .map_err(|e| FitError::Data(format!("the linear path's least-squares fit: {e}")))?;
        let mut lin = LinearWeights::from_fir(&fir);
        lin.keep_outputs(&cfg.linear_kept(lin.outputs));
        w.linear = Some(lin);
    }
    Ok(w)
}

/// Trains a fresh network ([`initial_weights`]) on `train`, validating on `val` (may
/// have no runs: then the best training loss decides). Writes checkpoints into
/// `checkpoint_dir` when given; calls `on_epoch` after every epoch.
pub fn fit(
    train: &Dataset,
    val: &Dataset,
    cfg: &TrainConfig,
    checkpoint_dir: Option<&Path>,
    on_epoch: &mut dyn FnMut(EpochReport),
) -> Result<Fitted, FitError> {
    prepare(train, val, cfg)?;
    let w = initial_weights(train, cfg)?;
    fit_from(train, val, cfg, w, checkpoint_dir, on_epoch)
}

/// Trains from the weights `init` (their spec and architecture must be `cfg`'s for these data),
/// as [`fit`] does from its initial weights: the fine-tuning of a model on new voyages.
pub fn fit_from(
    train: &Dataset,
    val: &Dataset,
    cfg: &TrainConfig,
    init: Weights,
    checkpoint_dir: Option<&Path>,
    on_epoch: &mut dyn FnMut(EpochReport),
) -> Result<Fitted, FitError> {
    let spec = prepare(train, val, cfg)?;
    if init.spec != spec || init.architecture() != cfg.architecture {
        return Err(FitError::Config(format!(
            "initial weights are {} {:?}, the config and data give {} {:?}",
            init.architecture().as_str(),
            init.spec,
            cfg.architecture.as_str(),
            spec
        )));
    }
    let w = init;
    let net = Hybrid::new(&w)?;
    let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed);
    rng.set_stream(u64::MAX); // apart from the initialisation's and the ensembles' streams
    let st = LoopState {
        epoch: 0,
        adam: Adam::new(AdamConfig::new(cfg.learning_rate), &net.vars),
        rng,
        best: w,
        best_loss: f64::INFINITY,
        best_epoch: 0,
        since_best: 0,
        history: Vec::new(),
        seconds: 0.0,
    };
    run_loop(net, st, train, val, cfg, checkpoint_dir, on_epoch)
}

/// Continues training from the checkpoint in `checkpoint_dir` exactly as if it had not stopped.
/// `cfg` may change `epochs`, `patience` and `checkpoint_every`; every other key must equal the
/// checkpoint's.
pub fn resume(
    train: &Dataset,
    val: &Dataset,
    cfg: &TrainConfig,
    checkpoint_dir: &Path,
    on_epoch: &mut dyn FnMut(EpochReport),
) -> Result<Fitted, FitError> {
    let spec = prepare(train, val, cfg)?;
    let (net, st) = read_checkpoint(checkpoint_dir, &spec, cfg)?;
    run_loop(net, st, train, val, cfg, Some(checkpoint_dir), on_epoch)
}

fn prepare(train: &Dataset, val: &Dataset, cfg: &TrainConfig) -> Result<Spec, FitError> {
    cfg.validate()?;
    check_data(train, "training set")?;
    check_data(val, "validation set")?;
    if train.runs == 0 || train.steps == 0 {
        return Err(FitError::Data(
            "training set has no runs or no steps".into(),
        ));
    }
    if val.runs > 0 && (val.features != train.features || val.outputs != train.outputs) {
        return Err(FitError::Data(format!(
            "validation set has {} features and {} outputs, training set {} and {}",
            val.features, val.outputs, train.features, train.outputs
        )));
    }
    let spec = cfg.spec(train.features, train.outputs);
    spec.validate()
        .map_err(|e| FitError::Config(e.to_string()))?;
    Ok(spec)
}

/// Whether the next epoch, expected to take as long as the last one (`last_epoch_s`), would
/// end past [`TrainConfig::time_limit_s`] after `seconds` of training (never before the first
/// epoch).
fn out_of_time(seconds: f64, last_epoch_s: Option<f64>, cfg: &TrainConfig) -> bool {
    match (cfg.time_limit_s, last_epoch_s) {
        (Some(limit), Some(last)) => seconds + last > limit,
        _ => false,
    }
}

/// Under a time limit with an anneal fraction f, after `seconds` of training: the learning
/// rate of a linear decay from `learning_rate` to `min_learning_rate` over the last f of the
/// time, once it has begun.
fn annealed(seconds: f64, cfg: &TrainConfig) -> Option<f64> {
    let (limit, f) = (cfg.time_limit_s?, cfg.anneal_fraction?);
    if f <= 0.0 {
        return None;
    }
    // 1 where the decay begins, 0 at the limit.
    let left = (limit - seconds) / (f * limit);
    (left < 1.0).then(|| (cfg.learning_rate * left.max(0.0)).max(cfg.min_learning_rate))
}

fn run_loop(
    net: Hybrid,
    mut st: LoopState,
    train: &Dataset,
    val: &Dataset,
    cfg: &TrainConfig,
    checkpoint_dir: Option<&Path>,
    on_epoch: &mut dyn FnMut(EpochReport),
) -> Result<Fitted, FitError> {
    let mut stopped_early = cfg.patience > 0 && st.since_best >= cfg.patience;
    let mut stopped_by_time = false;
    while st.epoch < cfg.epochs && !stopped_early {
        if out_of_time(st.seconds, st.history.last().map(|e| e.seconds), cfg) {
            stopped_by_time = true;
            if let Some(dir) = checkpoint_dir {
                write_checkpoint(dir, &net, &st, cfg)?;
            }
            break;
        }
        if let Some(lr) = annealed(st.seconds, cfg)
            && lr < st.adam.cfg.lr
        {
            st.adam.cfg.lr = lr;
        }
        let t0 = Instant::now();
        let learning_rate = st.adam.cfg.lr;
        let train_loss = run_epoch(&net, &mut st, train, cfg)?;
        let val_loss = if val.runs > 0 {
            Some(evaluate_loss(&net, val)?)
        } else {
            None
        };
        st.epoch += 1;
        let score = val_loss.unwrap_or(train_loss);
        if score < st.best_loss {
            st.best_loss = score;
            st.best_epoch = st.epoch;
            st.best = net.weights()?;
            st.since_best = 0;
        } else {
            st.since_best += 1;
            if cfg.lr_patience > 0 && st.since_best.is_multiple_of(cfg.lr_patience) {
                st.adam.cfg.lr = (st.adam.cfg.lr * cfg.lr_factor).max(cfg.min_learning_rate);
            }
        }
        stopped_early = cfg.patience > 0 && st.since_best >= cfg.patience;
        let seconds = t0.elapsed().as_secs_f64();
        st.seconds += seconds;
        let rep = EpochReport {
            epoch: st.epoch,
            train_loss,
            val_loss,
            seconds,
            learning_rate,
        };
        st.history.push(rep.clone());
        on_epoch(rep);
        let last = st.epoch == cfg.epochs || stopped_early;
        let due = cfg.checkpoint_every > 0 && st.epoch.is_multiple_of(cfg.checkpoint_every);
        if let Some(dir) = checkpoint_dir
            && (due || last)
        {
            write_checkpoint(dir, &net, &st, cfg)?;
        }
    }
    Ok(Fitted {
        weights: st.best.clone(),
        last: net.weights()?,
        best_epoch: st.best_epoch,
        best_loss: st.best_loss,
        epochs_run: st.epoch,
        stopped_early,
        stopped_by_time,
        history: st.history,
        seconds: st.seconds,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_loss_still_falling_at_the_budget_is_warned_of_a_flat_one_is_not() {
        let history = |losses: &[f64]| -> Vec<EpochReport> {
            losses
                .iter()
                .enumerate()
                .map(|(i, &l)| EpochReport {
                    epoch: i + 1,
                    train_loss: l,
                    val_loss: Some(l),
                    seconds: 1.0,
                    learning_rate: 1e-3,
                })
                .collect()
        };
        let falling: Vec<f64> = (0..20).map(|i| 1.0 / (1.0 + i as f64)).collect();
        let w = crate::train::run::still_falling(&history(&falling), 20, false).expect("warned");
        assert!(w.contains("20 epochs") && w.contains("--resume"), "{w}");
        // Flat over the last fifth (best long ago, or less than 1 % better): no warning.
        let mut flat = falling.clone();
        for l in &mut flat[10..] {
            *l = 0.09;
        }
        assert_eq!(
            crate::train::run::still_falling(&history(&flat), 11, false),
            None
        );
        let mut barely = flat.clone();
        barely[19] = 0.0895;
        assert_eq!(
            crate::train::run::still_falling(&history(&barely), 20, false),
            None
        );
        // Stopped early: the loss had flattened by definition.
        assert_eq!(
            crate::train::run::still_falling(&history(&falling), 20, true),
            None
        );
    }

    /// A tiny dataset: y_t = 0.8·x0_t − 0.5·x1_{t−2} (a memory of two steps), x a few sines
    /// with run-dependent phases.
    fn tiny(runs: usize, steps: usize) -> Dataset {
        let (f, o) = (2, 1);
        let mut x = vec![0f32; runs * steps * f];
        let mut y = vec![0f32; runs * steps * o];
        for m in 0..runs {
            for t in 0..steps {
                let tt = t as f32;
                let ph = m as f32 * 0.7;
                x[(m * steps + t) * f] = (0.3 * tt + ph).sin();
                x[(m * steps + t) * f + 1] = (0.17 * tt + 2.0 * ph).cos();
            }
            for t in 0..steps {
                let x1 = if t >= 2 {
                    x[(m * steps + t - 2) * f + 1]
                } else {
                    0.0
                };
                y[m * steps + t] = 0.8 * x[(m * steps + t) * f] - 0.5 * x1;
            }
        }
        Dataset {
            runs,
            steps,
            features: f,
            outputs: o,
            x,
            y,
            names: (0..runs).map(|m| format!("run{m}")).collect(),
            standardised: true,
            offsets: Default::default(),
        }
    }

    fn cfg(epochs: usize) -> TrainConfig {
        TrainConfig {
            hidden: 8,
            layers: 2,
            dropout: 0.1,
            learning_rate: 1e-2,
            epochs,
            batch_size: 3,
            patience: 0,
            seed: 17,
            shuffle: true,
            checkpoint_every: 1,
            ..TrainConfig::default()
        }
    }

    #[test]
    fn a_time_limit_stops_before_the_epoch_that_would_pass_it_and_anneals_before() {
        let mut c = cfg(100);
        assert!(!out_of_time(1e9, Some(10.0), &c), "no limit, never");
        c.time_limit_s = Some(100.0);
        assert!(!out_of_time(0.0, None, &c), "the first epoch always runs");
        assert!(!out_of_time(89.0, Some(10.0), &c));
        assert!(out_of_time(91.0, Some(10.0), &c));
        assert_eq!(annealed(85.0, &c), None, "no anneal fraction, no anneal");
        c.anneal_fraction = Some(0.2);
        c.learning_rate = 1e-3;
        c.min_learning_rate = 1e-5;
        assert_eq!(annealed(79.0, &c), None, "before the last fifth");
        let half = annealed(90.0, &c).unwrap();
        assert!((half - 0.5e-3).abs() < 1e-12, "{half}");
        assert_eq!(annealed(100.0, &c), Some(1e-5), "down to the floor");
        assert_eq!(annealed(130.0, &c), Some(1e-5));
        c.anneal_fraction = Some(1.0);
        assert!(c.validate().is_err(), "anneal_fraction 1 is refused");
        c.anneal_fraction = Some(0.2);
        c.time_limit_s = Some(0.0);
        let e = c.validate().unwrap_err().to_string();
        assert!(e.contains("time_limit_s"), "{e}");
    }

    #[test]
    fn a_training_stopped_by_its_time_limit_says_so_and_resumes_to_the_same_weights() {
        let (train, val) = (tiny(6, 12), tiny(2, 12));
        let mut c = cfg(50);
        // Every epoch takes more than a nanosecond: the limit stops it after the first.
        c.time_limit_s = Some(1e-9);
        let dir = tempfile::tempdir().unwrap();
        let f = fit(&train, &val, &c, Some(dir.path()), &mut |_| {}).unwrap();
        assert!(f.stopped_by_time && !f.stopped_early, "{:?}", f.epochs_run);
        assert_eq!(f.epochs_run, 1);
        // The limit may change on resume: lifted, it runs on to `epochs`.
        c.time_limit_s = None;
        let r = resume(&train, &val, &c, dir.path(), &mut |_| {}).unwrap();
        assert_eq!(r.epochs_run, 50);
        assert!(!r.stopped_by_time);
    }

    #[test]
    fn same_seed_same_model_bit_for_bit() {
        let ds = tiny(8, 24);
        let (tr, va) = split_validation(&ds, 0.25, 1).unwrap();
        let a = fit(&tr, &va, &cfg(3), None, &mut |_| {}).unwrap();
        let b = fit(&tr, &va, &cfg(3), None, &mut |_| {}).unwrap();
        assert_eq!(a.last, b.last);
        assert_eq!(
            a.history.iter().map(|r| r.train_loss).collect::<Vec<_>>(),
            b.history.iter().map(|r| r.train_loss).collect::<Vec<_>>()
        );
        let mut c3 = cfg(3);
        c3.seed = 18;
        let c = fit(&tr, &va, &c3, None, &mut |_| {}).unwrap();
        assert_ne!(a.last, c.last);
    }

    #[test]
    fn resume_continues_exactly() {
        let ds = tiny(8, 24);
        let (tr, va) = split_validation(&ds, 0.25, 1).unwrap();
        let straight = fit(&tr, &va, &cfg(4), None, &mut |_| {}).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let first = fit(&tr, &va, &cfg(2), Some(dir.path()), &mut |_| {}).unwrap();
        assert_eq!(first.epochs_run, 2);
        let mut seen = Vec::new();
        let resumed = resume(&tr, &va, &cfg(4), dir.path(), &mut |r| seen.push(r.epoch)).unwrap();
        assert_eq!(seen, vec![3, 4]);
        assert_eq!(resumed.last, straight.last);
        assert_eq!(resumed.weights, straight.weights);
        assert_eq!(resumed.best_epoch, straight.best_epoch);
        let losses = |f: &Fitted| {
            f.history
                .iter()
                .map(|r| (r.train_loss, r.val_loss))
                .collect::<Vec<_>>()
        };
        assert_eq!(losses(&resumed), losses(&straight));
        // A changed learning rate is refused.
        let mut other = cfg(4);
        other.learning_rate = 2e-2;
        let e = resume(&tr, &va, &other, dir.path(), &mut |_| {}).unwrap_err();
        assert!(e.to_string().contains("only epochs"), "{e}");
    }

    #[test]
    fn a_kill_between_the_checkpoints_two_renames_resumes_as_if_it_had_not_happened() {
        let ds = tiny(8, 24);
        let (tr, va) = split_validation(&ds, 0.25, 1).unwrap();
        let straight = fit(&tr, &va, &cfg(4), None, &mut |_| {}).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let (json, tmp) = (
            dir.path().join(CHECKPOINT_JSON),
            dir.path().join(format!("{CHECKPOINT_JSON}.tmp")),
        );
        fit(&tr, &va, &cfg(1), Some(dir.path()), &mut |_| {}).unwrap();
        let old = std::fs::read(&json).unwrap();
        resume(&tr, &va, &cfg(2), dir.path(), &mut |_| {}).unwrap();
        // The state a kill after the tensors' rename leaves: epoch 2's tensors, epoch 1's
        // metadata in place and epoch 2's under the temporary name.
        std::fs::rename(&json, &tmp).unwrap();
        std::fs::write(&json, &old).unwrap();
        let resumed = resume(&tr, &va, &cfg(4), dir.path(), &mut |_| {}).unwrap();
        assert_eq!(resumed.weights, straight.weights);
        assert!(!tmp.exists());
        // Metadata that does not go with the tensors and no completed write to finish: refused.
        std::fs::write(&json, &old).unwrap();
        let e = resume(&tr, &va, &cfg(5), dir.path(), &mut |_| {}).unwrap_err();
        assert!(e.to_string().contains("torn checkpoint"), "{e}");
    }

    #[test]
    fn best_weights_have_the_reported_validation_loss() {
        let ds = tiny(8, 24);
        let (tr, va) = split_validation(&ds, 0.25, 1).unwrap();
        let mut c = cfg(6);
        c.learning_rate = 5e-2; // noisy enough that the last epoch is not always the best
        let f = fit(&tr, &va, &c, None, &mut |_| {}).unwrap();
        let net = Hybrid::new(&f.weights).unwrap();
        assert_eq!(evaluate_loss(&net, &va).unwrap(), f.best_loss);
        let best = f
            .history
            .iter()
            .filter_map(|r| r.val_loss)
            .fold(f64::INFINITY, f64::min);
        assert_eq!(best, f.best_loss);
    }

    #[test]
    fn tiny_lstm_learns_a_two_step_memory_mapping() {
        // The mapping needs two steps of memory; a working LSTM + BPTT + Adam drives the MSE
        // down by far more than 10× from its initial value (≈ var(y) ≈ 0.45).
        let ds = tiny(12, 40);
        let empty = ds.subset(&[]).unwrap();
        let c = TrainConfig {
            hidden: 16,
            layers: 1,
            dropout: 0.0,
            learning_rate: 2e-2,
            epochs: 120,
            batch_size: 4,
            patience: 0,
            ..cfg(0)
        };
        let f = fit(&ds, &empty, &c, None, &mut |_| {}).unwrap();
        let first = f.history[0].train_loss;
        let net = Hybrid::new(&f.weights).unwrap();
        let end = evaluate_loss(&net, &ds).unwrap();
        assert!(end * 10.0 < first, "loss {first} → {end}");
    }

    /// `linear_outputs`: the outputs left out get no linear part, from the fit through
    /// training; the others keep theirs.
    #[test]
    fn outputs_left_out_of_the_linear_path_stay_zero() {
        let one = tiny(6, 30);
        // Two outputs: the tiny one and its negative.
        let y: Vec<f32> = one.y.iter().flat_map(|v| [*v, -*v]).collect();
        let ds = Dataset {
            outputs: 2,
            y,
            ..one
        };
        let (tr, va) = split_validation(&ds, 0.25, 1).unwrap();
        let c = TrainConfig {
            architecture: Architecture::LstmFir,
            fir_lags: 3,
            linear_outputs: vec!["v".into()],
            ..cfg(3)
        };
        c.validate().unwrap();
        let f = fit(&tr, &va, &c, None, &mut |_| {}).unwrap();
        let l = f.weights.linear.expect("a linear path");
        let row = l.inputs * l.taps;
        assert!(l.weight[..row].iter().all(|v| *v == 0.0) && l.bias[0] == 0.0);
        assert!(l.weight[row..].iter().any(|v| *v != 0.0));
        let bad = TrainConfig {
            linear_outputs: vec!["sway".into()],
            ..c
        };
        let e = bad.validate().unwrap_err().to_string();
        assert!(
            e.contains("linear_outputs") && e.contains("\"sway\""),
            "{e}"
        );
    }

    #[test]
    fn bad_config_and_data_are_refused() {
        let ds = tiny(4, 10);
        let mut c = cfg(2);
        c.dropout = 1.0;
        assert!(
            fit(&ds, &ds, &c, None, &mut |_| {})
                .unwrap_err()
                .to_string()
                .contains("dropout")
        );
        let mut bad = ds.clone();
        bad.x[5] = f32::NAN;
        let e = fit(&bad, &ds, &cfg(1), None, &mut |_| {})
            .unwrap_err()
            .to_string();
        assert!(e.contains("run 0 step 2"), "{e}");
        let e = toml::from_str::<TrainConfig>("epochs = 3\nlearnig_rate = 1e-3\n").unwrap_err();
        assert!(e.to_string().contains("learnig_rate"));
        let d: TrainConfig = toml::from_str("").unwrap();
        assert_eq!(d, TrainConfig::default());
    }
}
