//! An independent oracle for the forecast at production size: PyTorch (float64) against
//! shipcast's MC dropout ensemble, its H-step rollout and its training step, for the paper's
//! network (3 × 250, 27 inputs, 6 outputs, dropout 0.1).
//!
//! The fixture `tests/data/parity/mc.{json,safetensors}` is made by
//! `scripts/torch_parity/make_mc_fixture.py`, which runs [`export_for_torch`] below and then
//! PyTorch. The weights are not committed: they are `Weights::init(spec, seed)`, regenerated
//! here (a committed sample of them catches a change of the generator). The dropout masks are
//! shipcast's: drawn from `ensemble::member_rng` in the ensemble's order (step, layer, member)
//! and from the training loop's generator (stream `u64::MAX` of the seed, per batch and layer),
//! exported to PyTorch and committed as keep-bits, so both sides run the same masks. PyTorch
//! runs its own `nn.LSTM` (one single-layer module per layer, so the masks go between layers and
//! after the last) and `nn.Linear` in float64, its MSE, autograd and `torch.optim.Adam`.
//!
//! "Relative" here is normwise: `max_i |ours_i − torch_i| / max_i |torch_i|` over one checked
//! quantity (one step's member outputs, the means of a sequence, the stds of a sequence, one
//! gradient tensor, ...). Every check must be within 1e-5. `cargo test --test parity --
//! --nocapture` prints each figure (max abs, normwise relative, and the worst elementwise
//! relative over the elements above 1 % of the largest, for information).

use std::path::PathBuf;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use shipcast::model::ensemble::{self, EnsembleState, Mode, Prepared};
use shipcast::model::lstm::{Network, fill_dropout_mask, gather_time_major};
use shipcast::model::{Spec, Weights};
use shipcast::train::dataset::Dataset;
use shipcast::train::fit::{TrainConfig, fit};

const TOL: f64 = 1e-5;

/// The fixture's parameters (`mc.json`), written by [`export_for_torch`].
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
struct Meta {
    spec: Spec,
    /// Seed of the weights (`Weights::init`), of the ensemble's generators and of training.
    seed: u64,
    /// Ensemble members.
    members: usize,
    /// Nowcast steps from the zero state before the rollout.
    warm: usize,
    /// Rollout steps.
    horizon: usize,
    /// Training: runs (sequences), runs per batch (so `runs / batch` Adam steps), steps per run.
    runs: usize,
    batch: usize,
    train_steps: usize,
    learning_rate: f64,
    /// Tensors with more elements than this are sampled every `sample_stride`-th element
    /// (weights, gradients, updates); smaller ones are kept whole.
    sample_above: usize,
    sample_stride: usize,
}

impl Meta {
    fn production() -> Self {
        Meta {
            spec: Spec::paper(27),
            seed: 20261215,
            members: 8,
            warm: 6,
            horizon: 20,
            runs: 4,
            batch: 2,
            train_steps: 16,
            learning_rate: 1e-4,
            sample_above: 6000,
            sample_stride: 17,
        }
    }

    fn sample(&self, v: &[f32]) -> Vec<f64> {
        let stride = if v.len() > self.sample_above {
            self.sample_stride
        } else {
            1
        };
        v.iter().step_by(stride).map(|&x| x as f64).collect()
    }

    fn train_config(&self) -> TrainConfig {
        TrainConfig {
            hidden: self.spec.hidden,
            layers: self.spec.layers,
            dropout: self.spec.dropout,
            learning_rate: self.learning_rate,
            epochs: 1,
            batch_size: self.batch,
            patience: 0,
            seed: self.seed,
            shuffle: false,
            checkpoint_every: 0,
            ..TrainConfig::default()
        }
    }
}

/// The ensemble's masks in its draw order: `[steps × layers × members × hidden]` factors.
fn ensemble_masks(m: &Meta) -> Vec<f32> {
    let (s, n) = (m.spec, m.members);
    let mut rngs: Vec<ChaCha8Rng> = (0..n).map(|i| ensemble::member_rng(m.seed, i)).collect();
    let steps = m.warm + m.horizon;
    let mut out = vec![0f32; steps * s.layers * n * s.hidden];
    for (i, chunk) in out.chunks_mut(s.hidden).enumerate() {
        fill_dropout_mask(&mut rngs[i % n], s.dropout, chunk);
    }
    out
}

/// The training loop's masks: per batch, per layer, `[steps·batch × hidden]` time-major
/// (row `t·B + b`), from the seed's stream `u64::MAX` (no shuffling draws: `shuffle = false`).
fn training_masks(m: &Meta) -> Vec<f32> {
    let mut rng = ChaCha8Rng::seed_from_u64(m.seed);
    rng.set_stream(u64::MAX);
    let batches = m.runs / m.batch;
    let mut out = vec![0f32; batches * m.spec.layers * m.train_steps * m.batch * m.spec.hidden];
    fill_dropout_mask(&mut rng, m.spec.dropout, &mut out);
    out
}

fn dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/parity")
}

/// Writes what PyTorch needs (meta, weights, masks) into `$SHIPCAST_PARITY_EXPORT`; run by
/// `scripts/torch_parity/make_mc_fixture.py`, not by CI.
#[test]
#[ignore]
fn export_for_torch() {
    let out =
        PathBuf::from(std::env::var("SHIPCAST_PARITY_EXPORT").expect("SHIPCAST_PARITY_EXPORT"));
    std::fs::create_dir_all(&out).unwrap();
    let m = Meta::production();
    std::fs::write(
        out.join("mc.json"),
        serde_json::to_string_pretty(&m).unwrap() + "\n",
    )
    .unwrap();
    Weights::init(&m.spec, m.seed)
        .unwrap()
        .save(&out.join("weights.safetensors"))
        .unwrap();
    let s = m.spec;
    let dev = candle_core::Device::Cpu;
    let em = candle_core::Tensor::from_vec(
        ensemble_masks(&m),
        (m.warm + m.horizon, s.layers, m.members, s.hidden),
        &dev,
    )
    .unwrap();
    let tm = candle_core::Tensor::from_vec(
        training_masks(&m),
        (
            m.runs / m.batch,
            s.layers,
            m.train_steps * m.batch,
            s.hidden,
        ),
        &dev,
    )
    .unwrap();
    let map = std::collections::HashMap::from([
        ("ensemble_masks".to_string(), em),
        ("training_masks".to_string(), tm),
    ]);
    candle_core::safetensors::save(&map, out.join("masks.safetensors")).unwrap();
}

/// The committed fixture: meta and tensors (f32/f64 as f64, u8 keep-bits as f64 0/1).
struct Fixture {
    meta: Meta,
    bytes: Vec<u8>,
}

impl Fixture {
    fn load() -> Self {
        let meta: Meta =
            serde_json::from_str(&std::fs::read_to_string(dir().join("mc.json")).unwrap()).unwrap();
        let bytes = std::fs::read(dir().join("mc.safetensors")).unwrap();
        Fixture { meta, bytes }
    }

    fn get(&self, name: &str) -> (Vec<usize>, Vec<f64>) {
        let st = safetensors::SafeTensors::deserialize(&self.bytes).unwrap();
        let v = st
            .tensor(name)
            .unwrap_or_else(|e| panic!("fixture tensor {name}: {e}"));
        let d = v.data();
        let data: Vec<f64> = match v.dtype() {
            safetensors::Dtype::F64 => d
                .chunks_exact(8)
                .map(|b| f64::from_le_bytes(b.try_into().unwrap()))
                .collect(),
            safetensors::Dtype::F32 => d
                .chunks_exact(4)
                .map(|b| f32::from_le_bytes(b.try_into().unwrap()) as f64)
                .collect(),
            safetensors::Dtype::U8 => d.iter().map(|&b| b as f64).collect(),
            t => panic!("fixture tensor {name}: dtype {t:?}"),
        };
        (v.shape().to_vec(), data)
    }

    fn f32s(&self, name: &str) -> Vec<f32> {
        self.get(name).1.iter().map(|&v| v as f32).collect()
    }

    fn weights(&self) -> Weights {
        Weights::init(&self.meta.spec, self.meta.seed).unwrap()
    }
}

/// `(max abs, normwise relative, worst elementwise relative above 1 % of the largest)`.
fn diff(ours: &[f64], torch: &[f64]) -> (f64, f64, f64) {
    assert_eq!(ours.len(), torch.len());
    let scale = torch.iter().fold(0f64, |m, v| m.max(v.abs()));
    let mut abs = 0f64;
    let mut elem = 0f64;
    for (a, b) in ours.iter().zip(torch) {
        let d = (a - b).abs();
        abs = abs.max(d);
        if b.abs() > 0.01 * scale {
            elem = elem.max(d / b.abs());
        }
    }
    (abs, if scale > 0.0 { abs / scale } else { abs }, elem)
}

/// Checks one quantity within [`TOL`] normwise; returns its figures for the summary line.
fn check(what: &str, ours: &[f64], torch: &[f64]) -> (f64, f64) {
    let (abs, rel, elem) = diff(ours, torch);
    println!("{what:<44} max abs {abs:.3e}  rel {rel:.3e}  (elementwise {elem:.3e})");
    assert!(
        rel <= TOL,
        "{what}: normwise relative difference {rel:.3e} > {TOL:e} (max abs {abs:.3e})"
    );
    (abs, rel)
}

fn f64s(v: &[f32]) -> Vec<f64> {
    v.iter().map(|&x| x as f64).collect()
}

/// Worst of several checks, printed as the check's summary.
fn summary(what: &str, figs: &[(f64, f64)]) {
    let abs = figs.iter().map(|f| f.0).fold(0f64, f64::max);
    let rel = figs.iter().map(|f| f.1).fold(0f64, f64::max);
    println!("== {what}: max abs {abs:.3e}, max normwise relative {rel:.3e}");
}

#[test]
fn fixture_is_shipcasts_weights_and_masks() {
    let f = Fixture::load();
    let m = &f.meta;
    let w = f.weights();
    for (name, _, data) in w.named() {
        let (_, want) = f.get(&format!("weights_sample/{name}"));
        assert_eq!(
            m.sample(data),
            want,
            "Weights::init({}) changed for {name}: regenerate the fixture \
             (scripts/torch_parity/README.md)",
            m.seed
        );
    }
    for (name, mine) in [
        ("ensemble_masks", ensemble_masks(m)),
        ("training_masks", training_masks(m)),
    ] {
        let (_, bits) = f.get(name);
        let scale = (1.0 / (1.0 - m.spec.dropout)) as f32;
        let kept: Vec<f64> = mine.iter().map(|&v| (v == scale) as u8 as f64).collect();
        assert!(mine.iter().all(|&v| v == 0.0 || v == scale));
        assert_eq!(kept, bits, "{name}: shipcast's generators draw other masks");
        let rate = 1.0 - bits.iter().sum::<f64>() / bits.len() as f64;
        assert!(
            (rate - m.spec.dropout).abs() < 0.01,
            "{name}: drop rate {rate}"
        );
    }
}

/// The nowcast: members stepped from the zero state (`ensemble::step`, per member) and the same
/// steps through `ensemble::run` (mean, std), against PyTorch with the same masks.
#[test]
fn nowcast_matches_pytorch() {
    let f = Fixture::load();
    let (m, s) = (&f.meta, f.meta.spec);
    let p = Prepared::new(&f.weights());
    let x = f.f32s("ensemble_x");
    let (_, members) = f.get("members");
    let (_, mean) = f.get("mean");
    let (_, std) = f.get("std");
    let (n, o, k) = (m.members, s.outputs, s.input);
    let mut figs = Vec::new();
    let mut st = EnsembleState::new(&s, n, m.seed, Mode::MonteCarlo).unwrap();
    for t in 0..m.warm {
        let y = ensemble::step(&mut st, &p, &x[t * k..(t + 1) * k]).unwrap();
        figs.push(check(
            &format!("step {t}: members [{n} × {o}]"),
            &f64s(&y),
            &members[t * n * o..(t + 1) * n * o],
        ));
    }
    let mut st2 = EnsembleState::new(&s, n, m.seed, Mode::MonteCarlo).unwrap();
    let pred = ensemble::run(&mut st2, &p, &x[..m.warm * k], m.warm).unwrap();
    figs.push(check(
        &format!("run {} steps: mean", m.warm),
        &f64s(&pred.mean),
        &mean[..m.warm * o],
    ));
    figs.push(check(
        &format!("run {} steps: std", m.warm),
        &f64s(&pred.std),
        &std[..m.warm * o],
    ));
    // The check sees the masks: another seed's members are far from PyTorch's.
    let mut other = EnsembleState::new(&s, n, m.seed + 1, Mode::MonteCarlo).unwrap();
    let y = ensemble::step(&mut other, &p, &x[..k]).unwrap();
    let (_, rel, _) = diff(&f64s(&y), &members[..n * o]);
    assert!(rel > 1e3 * TOL, "other masks, same members? ({rel:.3e})");
    summary(&format!("nowcast N = {n}, {} steps", m.warm), &figs);
}

/// The forecast: after the warm nowcast steps, `ensemble::rollout` over the horizon (and `run`
/// on a copy, the slow path) against PyTorch continuing the same sequence with the members'
/// next masks; and the deterministic rollout against PyTorch without dropout.
#[test]
fn rollout_matches_pytorch() {
    let f = Fixture::load();
    let (m, s) = (&f.meta, f.meta.spec);
    let p = Prepared::new(&f.weights());
    let x = f.f32s("ensemble_x");
    let (_, mean) = f.get("mean");
    let (_, std) = f.get("std");
    let (_, det) = f.get("deterministic");
    let (n, o, k, w, h) = (m.members, s.outputs, s.input, m.warm, m.horizon);
    let future = &x[w * k..(w + h) * k];
    let mut figs = Vec::new();
    for mode in [Mode::MonteCarlo, Mode::Deterministic] {
        let mut live = EnsembleState::new(&s, n, m.seed, mode).unwrap();
        ensemble::run(&mut live, &p, &x[..w * k], w).unwrap();
        let before = live.clone();
        let fc = ensemble::rollout(&live, &p, future, h).unwrap();
        assert_eq!(live, before, "rollout must leave the live state alone");
        let slow = ensemble::run(&mut live.clone(), &p, future, h).unwrap();
        let (want_mean, zeros);
        let want_std: &[f64] = if mode == Mode::MonteCarlo {
            want_mean = &mean[w * o..];
            &std[w * o..]
        } else {
            want_mean = &det[w * o..];
            zeros = vec![0f64; h * o];
            &zeros
        };
        for (path, pred) in [("rollout", &fc), ("run", &slow)] {
            figs.push(check(
                &format!("{path} H = {h} {mode:?}: mean"),
                &f64s(&pred.mean),
                want_mean,
            ));
            if mode == Mode::MonteCarlo {
                figs.push(check(
                    &format!("{path} H = {h} {mode:?}: std"),
                    &f64s(&pred.std),
                    want_std,
                ));
            } else {
                // Identical members: their spread is only the rounding of the products' rows.
                let worst = pred.std.iter().fold(0f32, |a, &v| a.max(v)) as f64;
                let scale = want_mean.iter().fold(0f64, |a, v| a.max(v.abs()));
                println!("{path} H = {h} {mode:?}: std ≤ {worst:.3e}");
                assert!(
                    worst <= TOL * scale,
                    "{path} {mode:?}: members differ by {worst}"
                );
            }
        }
    }
    summary(&format!("rollout N = {n}, H = {h} after {w} steps"), &figs);
}

/// One epoch of the project's training code (`train::fit`: `runs / batch` Adam steps with
/// shipcast's dropout masks) against PyTorch's MSE, autograd and Adam: the epoch's loss and
/// every parameter's update; and the first batch's gradients through `Network::forward_tm`.
#[test]
fn training_step_matches_pytorch() {
    let f = Fixture::load();
    let (m, s) = (&f.meta, f.meta.spec);
    let init = f.weights();
    let (_, xs) = f.get("train_x");
    let (_, ys) = f.get("train_y");
    let x: Vec<f32> = xs.iter().map(|&v| v as f32).collect();
    let y: Vec<f32> = ys.iter().map(|&v| v as f32).collect();
    let (b, t) = (m.batch, m.train_steps);
    let mut figs = Vec::new();

    // Gradients of the first batch at the initial weights.
    let net = Network::new(&init).unwrap();
    let rows = t * b;
    let idx: Vec<usize> = (0..b).collect();
    let dev = candle_core::Device::Cpu;
    let xt = candle_core::Tensor::from_vec(
        gather_time_major(&x, t, s.input, &idx),
        (rows, s.input),
        &dev,
    )
    .unwrap();
    let yt = candle_core::Tensor::from_vec(
        gather_time_major(&y, t, s.outputs, &idx),
        (rows, s.outputs),
        &dev,
    )
    .unwrap();
    let all = training_masks(m);
    let masks: Vec<candle_core::Tensor> = (0..s.layers)
        .map(|k| {
            let n = rows * s.hidden;
            candle_core::Tensor::from_slice(&all[k * n..(k + 1) * n], (rows, s.hidden), &dev)
                .unwrap()
        })
        .collect();
    let loss = net
        .forward_tm(&xt, b, t, Some(&masks))
        .and_then(|yh| (yh - yt)?.sqr()?.mean_all())
        .unwrap();
    let lv = loss.to_scalar::<f32>().unwrap() as f64;
    let (_, l0) = f.get("loss_batch0");
    figs.push(check("batch 0: loss", &[lv], &l0));
    let grads = loss.backward().unwrap();
    let (_, norms) = f.get("grad_norms");
    for (i, ((name, _), v)) in s.tensor_shapes().into_iter().zip(&net.vars).enumerate() {
        let g = grads
            .get(v.as_tensor())
            .unwrap()
            .flatten_all()
            .unwrap()
            .to_vec1::<f32>()
            .unwrap();
        let (_, want) = f.get(&format!("grad_sample/{name}"));
        figs.push(check(
            &format!("batch 0: grad {name}"),
            &m.sample(&g),
            &want,
        ));
        let norm = g.iter().map(|&v| (v as f64).powi(2)).sum::<f64>().sqrt();
        figs.push(check(
            &format!("batch 0: |grad {name}|₂"),
            &[norm],
            &norms[i..i + 1],
        ));
    }

    // The training loop itself (`train::fit`, one epoch): on the first batch alone (one Adam
    // step), then on all runs (`runs / batch` steps).
    let ds = Dataset {
        runs: m.runs,
        steps: t,
        features: s.input,
        outputs: s.outputs,
        x,
        y,
        names: (0..m.runs).map(|r| format!("run{r}")).collect(),
        standardised: true,
        offsets: Default::default(),
    };
    let empty = ds.subset(&[]).unwrap();
    let first = ds.subset(&idx).unwrap();
    let one = fit(&first, &empty, &m.train_config(), None, &mut |_| {}).unwrap();
    figs.push(check(
        "fit, 1 Adam step: training loss",
        &[one.history[0].train_loss],
        &l0,
    ));
    // The updated parameters, normwise relative to the parameters: |p| ≤ 1/√H ≈ 0.063 and
    // the update ≈ lr = 1e-4 per step (between the paper's 1e-5 and the CPU config's 1e-3), so
    // 1e-5 of the parameters is 6e-3 of one update and a wrong moment, bias correction or ε
    // shows. The update alone is not held to 1e-5: Adam divides each gradient element by its
    // own magnitude (+ ε = 1e-8), so the update of an element whose gradient is near ε carries
    // that element's relative f32 error (~1e-4 here, while the gradient tensors agree to ~1e-6
    // normwise); its figure is printed for reference (torch's own float32 scores 1.8e-3 on it
    // against float64).
    let params = |what: &str, got: &Weights, key: &str, figs: &mut Vec<(f64, f64)>| {
        for ((name, _, new), (_, _, old)) in got.named().into_iter().zip(init.named()) {
            let (_, upd) = f.get(&format!("{key}/{name}"));
            let (_, w0) = f.get(&format!("weights_sample/{name}"));
            let want: Vec<f64> = w0.iter().zip(&upd).map(|(a, b)| a + b).collect();
            figs.push(check(
                &format!("{what}: parameters {name}"),
                &m.sample(new),
                &want,
            ));
            // In f64 from the two f32 parameter values (exact differences).
            let ours: Vec<f64> = m
                .sample(new)
                .iter()
                .zip(m.sample(old))
                .map(|(a, b)| a - b)
                .collect();
            let (abs, rel, _) = diff(&ours, &upd);
            println!(
                "{:<44} max abs {abs:.3e}  rel {rel:.3e}  (not asserted)",
                format!("{what}: update {name}")
            );
        }
    };
    params(
        "fit, 1 Adam step",
        &one.last,
        "first_update_sample",
        &mut figs,
    );
    let all = fit(&ds, &empty, &m.train_config(), None, &mut |_| {}).unwrap();
    let (_, el) = f.get("epoch_loss");
    figs.push(check(
        &format!("fit, {} Adam steps: mean training loss", m.runs / b),
        &[all.history[0].train_loss],
        &el,
    ));
    params(
        &format!("fit, {} Adam steps", m.runs / b),
        &all.last,
        "update_sample",
        &mut figs,
    );
    summary(
        &format!(
            "training: B = {b}, T = {t}, {} Adam steps (lr {})",
            m.runs / b,
            m.learning_rate
        ),
        &figs,
    );
}
