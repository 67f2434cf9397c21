//! Integration tests of the model: PyTorch parity on the committed fixture
//! (`tests/data/parity`, made by `scripts/torch_parity/make_fixture.py`), the MC dropout
//! ensemble's determinism and consistency, its members against a plain f64 LSTM written out
//! here (production-size PyTorch parity with MC dropout: tests/parity.rs), and weights round
//! trips.

use std::path::PathBuf;

use shipcast::model::ensemble::{self, EnsembleState, Mode, Prepared};
use shipcast::model::lstm::{Network, fill_dropout_mask};
use shipcast::model::{Spec, Weights, read_safetensors};

fn fixture() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/parity")
}

fn parity_spec() -> Spec {
    let s = std::fs::read_to_string(fixture().join("spec.json")).unwrap();
    serde_json::from_str(&s).unwrap()
}

/// Our deterministic forward (training path and stepping path) against torch.nn.LSTM + Linear
/// in eval mode: within 1e-5 (the tolerance; f32 with a rational tanh of < 2e-7 error).
#[test]
fn parity_with_pytorch_within_1e5() {
    let spec = parity_spec();
    let w = Weights::load(&spec, &fixture().join("weights.safetensors")).unwrap();
    let io = read_safetensors(&fixture().join("io.safetensors")).unwrap();
    let (xs, x) = &io["x"];
    let (ys, y) = &io["y"];
    let (b, t) = (xs[0], xs[1]);
    assert_eq!(xs, &vec![b, t, spec.input]);
    assert_eq!(ys, &vec![b, t, spec.outputs]);

    let net = Network::new(&w).unwrap();
    let got = net.forward_det(x, b, t).unwrap();
    let worst = got
        .iter()
        .zip(y)
        .map(|(a, b)| (a - b).abs())
        .fold(0f32, f32::max);
    assert!(worst < 1e-5, "training path: max |ours − torch| = {worst}");

    let p = Prepared::new(&w);
    let mut worst = 0f32;
    for bi in 0..b {
        let mut st = EnsembleState::new(&spec, 1, 0, Mode::Deterministic).unwrap();
        for ti in 0..t {
            let xt = &x[(bi * t + ti) * spec.input..(bi * t + ti + 1) * spec.input];
            let out = ensemble::step(&mut st, &p, xt).unwrap();
            for d in 0..spec.outputs {
                worst = worst.max((out[d] - y[(bi * t + ti) * spec.outputs + d]).abs());
            }
        }
    }
    assert!(worst < 1e-5, "step path: max |ours − torch| = {worst}");
}

fn small() -> (Spec, Weights, Vec<f32>, usize) {
    let spec = Spec {
        input: 5,
        hidden: 16,
        layers: 3,
        dropout: 0.2,
        outputs: 3,
    };
    let w = Weights::init(&spec, 7).unwrap();
    let steps = 30;
    let x: Vec<f32> = (0..steps * spec.input)
        .map(|i| ((i as f32) * 0.37).sin())
        .collect();
    (spec, w, x, steps)
}

#[test]
fn same_seed_same_ensemble_bits_and_members_differ() {
    let (_, w, x, steps) = small();
    let p = Prepared::new(&w);
    let a = ensemble::predict_sequence(&p, &x, steps, 8, 42, Mode::MonteCarlo).unwrap();
    let b = ensemble::predict_sequence(&p, &x, steps, 8, 42, Mode::MonteCarlo).unwrap();
    assert_eq!(a, b);
    let c = ensemble::predict_sequence(&p, &x, steps, 8, 43, Mode::MonteCarlo).unwrap();
    assert_ne!(a.mean, c.mean, "another seed must give other masks");
    // Members differ: the spread is positive at every step and output.
    assert!(
        a.std.iter().all(|&s| s > 0.0),
        "some member outputs coincide"
    );
}

#[test]
fn dropout_zero_members_equal_deterministic_forward() {
    let (mut spec, _, x, steps) = small();
    spec.dropout = 0.0;
    let w = Weights::init(&spec, 9).unwrap();
    let p = Prepared::new(&w);
    let det = ensemble::predict_sequence(&p, &x, steps, 1, 0, Mode::Deterministic).unwrap();
    let mut st = EnsembleState::new(&spec, 5, 1, Mode::MonteCarlo).unwrap();
    let o = spec.outputs;
    for t in 0..steps {
        let y = ensemble::step(&mut st, &p, &x[t * spec.input..(t + 1) * spec.input]).unwrap();
        for m in 0..5 {
            assert_eq!(
                &y[m * o..(m + 1) * o],
                &det.mean[t * o..(t + 1) * o],
                "member {m} step {t}"
            );
        }
    }
    // And the deterministic step path equals the whole-sequence training forward.
    let net = Network::new(&w).unwrap();
    let seq = net.forward_det(&x, 1, steps).unwrap();
    let worst = seq
        .iter()
        .zip(&det.mean)
        .map(|(a, b)| (a - b).abs())
        .fold(0f32, f32::max);
    assert!(worst < 1e-5, "step vs sequence: {worst}");
}

#[test]
fn state_clone_and_serde_continue_identically() {
    let (spec, w, x, steps) = small();
    let p = Prepared::new(&w);
    let k = spec.input;
    let mut st = EnsembleState::new(&spec, 4, 11, Mode::MonteCarlo).unwrap();
    for t in 0..10 {
        ensemble::step(&mut st, &p, &x[t * k..(t + 1) * k]).unwrap();
    }
    let json = serde_json::to_string(&st).unwrap();
    let mut restored: EnsembleState = serde_json::from_str(&json).unwrap();
    restored.check(&spec).unwrap();
    let mut cloned = st.clone();
    for t in 10..steps {
        let xt = &x[t * k..(t + 1) * k];
        let a = ensemble::step(&mut st, &p, xt).unwrap();
        let b = ensemble::step(&mut restored, &p, xt).unwrap();
        let c = ensemble::step(&mut cloned, &p, xt).unwrap();
        assert_eq!(a, b);
        assert_eq!(a, c);
    }
}

fn dot(w: &[f32], x: &[f64]) -> f64 {
    assert_eq!(w.len(), x.len());
    w.iter().zip(x).map(|(a, b)| *a as f64 * b).sum()
}

/// A plain f64 LSTM (PyTorch's equations written out, no shared kernels): `x` `[steps ×
/// input]`, per-member dropout factors from `masks(step, layer, member)`; the members' outputs
/// `[steps × members × outputs]`. Layer 1 is computed per member too (it is common only as an
/// optimisation of the ensemble).
fn reference_members(
    w: &Weights,
    x: &[f32],
    steps: usize,
    members: usize,
    mut masks: impl FnMut(usize, usize, usize) -> Vec<f32>,
) -> Vec<f64> {
    let s = w.spec;
    let hid = s.hidden;
    let sig = |v: f64| 1.0 / (1.0 + (-v).exp());
    let mut h = vec![vec![vec![0f64; hid]; s.layers]; members];
    let mut c = h.clone();
    let mut out = Vec::with_capacity(steps * members * s.outputs);
    for t in 0..steps {
        let mut inputs: Vec<Vec<f64>> = (0..members)
            .map(|_| {
                x[t * s.input..(t + 1) * s.input]
                    .iter()
                    .map(|&v| v as f64)
                    .collect()
            })
            .collect();
        for k in 0..s.layers {
            let lw = &w.layers[k];
            let width = s.layer_input(k);
            for m in 0..members {
                let gate = |row: usize| -> f64 {
                    lw.b_ih[row] as f64
                        + lw.b_hh[row] as f64
                        + dot(&lw.w_ih[row * width..(row + 1) * width], &inputs[m])
                        + dot(&lw.w_hh[row * hid..(row + 1) * hid], &h[m][k])
                };
                let pre: Vec<f64> = (0..4 * hid).map(gate).collect();
                for j in 0..hid {
                    let (i, f) = (sig(pre[j]), sig(pre[hid + j]));
                    let (g, o) = (pre[2 * hid + j].tanh(), sig(pre[3 * hid + j]));
                    c[m][k][j] = f * c[m][k][j] + i * g;
                    h[m][k][j] = o * c[m][k][j].tanh();
                }
            }
            for (m, inp) in inputs.iter_mut().enumerate() {
                let f = masks(t, k, m);
                *inp = h[m][k].iter().zip(&f).map(|(v, f)| v * *f as f64).collect();
            }
        }
        for inp in &inputs {
            for d in 0..s.outputs {
                out.push(w.head_b[d] as f64 + dot(&w.head_w[d * hid..(d + 1) * hid], inp));
            }
        }
    }
    out
}

/// `ensemble::step`'s members against [`reference_members`] with the masks drawn the way the
/// ensemble documents it (each member's own generator `member_rng(seed, m)`, a fresh mask per
/// step and layer, members in order within a layer), and `predict_sequence`'s mean and std
/// against the reference members' statistics. (The production-size check against PyTorch is
/// tests/parity.rs.)
#[test]
fn members_equal_a_plain_f64_lstm_with_the_same_masks() {
    let (spec, w, x, steps) = small();
    let p = Prepared::new(&w);
    let (n, o, k) = (4, spec.outputs, spec.input);
    let mut rngs: Vec<_> = (0..n).map(|m| ensemble::member_rng(11, m)).collect();
    let reference = reference_members(&w, &x, steps, n, |_, _, m| {
        let mut f = vec![0f32; spec.hidden];
        fill_dropout_mask(&mut rngs[m], spec.dropout, &mut f);
        f
    });
    let close = |a: f32, b: f64| (a as f64 - b).abs() <= 1e-5 * (1.0 + b.abs());
    let mut st = EnsembleState::new(&spec, n, 11, Mode::MonteCarlo).unwrap();
    for t in 0..steps {
        let y = ensemble::step(&mut st, &p, &x[t * k..(t + 1) * k]).unwrap();
        for (i, &v) in y.iter().enumerate() {
            let r = reference[t * n * o + i];
            assert!(
                close(v, r),
                "step {t} member {} output {}: {v} vs {r}",
                i / o,
                i % o
            );
        }
    }
    let pred = ensemble::predict_sequence(&p, &x, steps, n, 11, Mode::MonteCarlo).unwrap();
    for t in 0..steps {
        for d in 0..o {
            let col: Vec<f64> = (0..n).map(|m| reference[(t * n + m) * o + d]).collect();
            let mu = col.iter().sum::<f64>() / n as f64;
            let sd = (col.iter().map(|v| (v - mu).powi(2)).sum::<f64>() / n as f64).sqrt();
            let (gm, gs) = (pred.mean[t * o + d], pred.std[t * o + d]);
            assert!(close(gm, mu), "step {t} output {d}: mean {gm} vs {mu}");
            assert!(close(gs, sd), "step {t} output {d}: std {gs} vs {sd}");
        }
    }
    // The reference is sensitive to the masks: other masks give other members.
    let other = reference_members(&w, &x, steps, n, |_, _, _| vec![1.0; spec.hidden]);
    assert!(
        other
            .iter()
            .zip(&reference)
            .any(|(a, b)| (a - b).abs() > 1e-3)
    );
}

#[test]
fn weights_round_trip_through_safetensors() {
    let (spec, w, _, _) = small();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("w.safetensors");
    w.save(&path).unwrap();
    let back = Weights::load(&spec, &path).unwrap();
    assert_eq!(w, back);
}

#[test]
fn mc_mean_is_close_to_deterministic_for_small_dropout() {
    // Inverted dropout keeps the expectation of each layer's input; with p = 0.02 and 64
    // members the ensemble mean stays near the deterministic output (loose bound: 0.1 in
    // standardised units for outputs of order 0.3).
    let (mut spec, _, x, steps) = small();
    spec.dropout = 0.02;
    let w = Weights::init(&spec, 3).unwrap();
    let p = Prepared::new(&w);
    let det = ensemble::predict_sequence(&p, &x, steps, 1, 0, Mode::Deterministic).unwrap();
    let mc = ensemble::predict_sequence(&p, &x, steps, 64, 5, Mode::MonteCarlo).unwrap();
    let worst = det
        .mean
        .iter()
        .zip(&mc.mean)
        .map(|(a, b)| (a - b).abs())
        .fold(0f32, f32::max);
    assert!(worst < 0.1, "{worst}");
}

/// Throughput figures (not a test of time: it asserts only that the figures are positive).
/// `cargo test --release --test model -- --ignored --nocapture bench_figures`
#[test]
#[ignore]
fn bench_figures() {
    let f = shipcast::model::bench::run(&Default::default()).unwrap();
    println!("{}", serde_json::to_string_pretty(&f).unwrap());
    assert!(f.train_step_seconds > 0.0 && f.ensemble_step_ms > 0.0);
}
