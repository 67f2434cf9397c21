//! Throughput of our network on this machine, for `shipcast bench model`: one training step
//! (forward with dropout + MSE + backward + Adam) on a batch, and MC-dropout ensemble inference
//! stepped one tick at a time. Random weights and inputs; prints nothing (the caller does).
//! `scripts/torch_parity/bench.py` measures the same workloads in PyTorch.

use std::time::Instant;

use candle_core::{Device, Tensor};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::adam::{Adam, AdamConfig};
use super::ensemble::{self, EnsembleState, Mode, Prepared};
use super::lstm::{Network, fill_dropout_mask};
use super::{ModelError, Spec, Weights};

/// What to measure.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct BenchConfig {
    pub spec: Spec,
    /// Training batch (sequences).
    pub batch: usize,
    /// Training sequence length (steps).
    pub steps: usize,
    /// Timed training steps (after one warm-up step); the median is reported.
    pub train_reps: usize,
    /// Ensemble members for inference.
    pub members: usize,
    /// Inference ticks stepped.
    pub infer_steps: usize,
}

impl Default for BenchConfig {
    /// The paper's network with 27 probes, batch 8 × 720 steps, 32 members over 720 ticks.
    fn default() -> Self {
        BenchConfig {
            spec: Spec::paper(27),
            batch: 8,
            steps: 720,
            train_reps: 3,
            members: 32,
            infer_steps: 720,
        }
    }
}

/// Measured figures.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct BenchFigures {
    pub config: BenchConfig,
    pub threads: usize,
    pub isa: String,
    /// Median seconds of one training step (forward + backward + Adam).
    pub train_step_seconds: f64,
    /// Seconds of the forward pass alone (training path, dropout on), median.
    pub train_forward_seconds: f64,
    /// Training throughput: batch × steps / train_step_seconds.
    pub train_sequence_steps_per_second: f64,
    /// FLOPs of one training step (GEMMs only, backward counted as 2 × forward).
    pub train_step_gflop: f64,
    pub train_gflops: f64,
    /// Mean milliseconds of one ensemble tick (all members).
    pub ensemble_step_ms: f64,
    /// Ensemble ticks per second.
    pub ensemble_steps_per_second: f64,
    /// Member-steps per second (ticks × members).
    pub member_steps_per_second: f64,
    /// Deterministic single-sequence inference, ticks per second.
    pub deterministic_steps_per_second: f64,
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// GEMM FLOPs of one forward pass over `rows` = batch × steps rows.
fn forward_flop(s: &Spec, rows: usize) -> f64 {
    let h4 = 4 * s.hidden;
    let per_row: usize = (0..s.layers)
        .map(|k| 2 * h4 * (s.layer_input(k) + s.hidden))
        .sum::<usize>()
        + 2 * s.hidden * s.outputs;
    (per_row * rows) as f64
}

/// Runs the benchmark.
pub fn run(cfg: &BenchConfig) -> Result<BenchFigures, ModelError> {
    let s = cfg.spec;
    s.validate()?;
    if cfg.batch == 0 || cfg.steps == 0 || cfg.train_reps == 0 || cfg.infer_steps == 0 {
        return Err(ModelError::Input("bench: sizes must be positive".into()));
    }
    let w = Weights::init(&s, 1)?;
    let net = Network::new(&w)?;
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let rows = cfg.batch * cfg.steps;
    let x: Vec<f32> = (0..rows * s.input)
        .map(|_| rng.random_range(-1.0..1.0))
        .collect();
    let y: Vec<f32> = (0..rows * s.outputs)
        .map(|_| rng.random_range(-1.0..1.0))
        .collect();
    let dev = Device::Cpu;
    let c = ModelError::candle("bench");
    let xt = Tensor::from_vec(x, (rows, s.input), &dev).map_err(c)?;
    let yt = Tensor::from_vec(y, (rows, s.outputs), &dev).map_err(ModelError::candle("bench"))?;
    let mut adam = Adam::new(AdamConfig::new(1e-3), &net.vars);
    let mut times = Vec::new();
    let mut fwd_times = Vec::new();
    for rep in 0..=cfg.train_reps {
        let t0 = Instant::now();
        let mut masks = Vec::new();
        for _ in 0..s.layers {
            let mut m = vec![0f32; rows * s.hidden];
            fill_dropout_mask(&mut rng, s.dropout, &mut m);
            masks.push(
                Tensor::from_vec(m, (rows, s.hidden), &dev).map_err(ModelError::candle("bench"))?,
            );
        }
        let yh = net
            .forward_tm(&xt, cfg.batch, cfg.steps, Some(&masks))
            .map_err(ModelError::candle("bench forward"))?;
        let loss = (yh - &yt)
            .and_then(|d| d.sqr())
            .and_then(|d| d.mean_all())
            .map_err(ModelError::candle("bench loss"))?;
        let _ = loss.to_scalar::<f32>();
        let tf = t0.elapsed().as_secs_f64();
        let grads = loss
            .backward()
            .map_err(ModelError::candle("bench backward"))?;
        adam.step(&net.vars, &grads)?;
        if rep > 0 {
            times.push(t0.elapsed().as_secs_f64());
            fwd_times.push(tf);
        }
    }
    let train_step_seconds = median(times);
    let gflop = 3.0 * forward_flop(&s, rows) / 1e9;

    let p = Prepared::new(&w);
    let xs: Vec<f32> = (0..cfg.infer_steps * s.input)
        .map(|_| rng.random_range(-1.0..1.0))
        .collect();
    let mut st = EnsembleState::new(&s, cfg.members, 3, Mode::MonteCarlo)?;
    let t0 = Instant::now();
    for t in 0..cfg.infer_steps {
        ensemble::step(&mut st, &p, &xs[t * s.input..(t + 1) * s.input])?;
    }
    let ens = t0.elapsed().as_secs_f64();
    let mut st = EnsembleState::new(&s, 1, 3, Mode::Deterministic)?;
    let t0 = Instant::now();
    for t in 0..cfg.infer_steps {
        ensemble::step(&mut st, &p, &xs[t * s.input..(t + 1) * s.input])?;
    }
    let det = t0.elapsed().as_secs_f64();
    let n = cfg.infer_steps as f64;
    Ok(BenchFigures {
        config: cfg.clone(),
        threads: rayon::current_num_threads(),
        isa: super::kernels::isa_name().into(),
        train_step_seconds,
        train_forward_seconds: median(fwd_times),
        train_sequence_steps_per_second: rows as f64 / train_step_seconds,
        train_step_gflop: gflop,
        train_gflops: gflop / train_step_seconds,
        ensemble_step_ms: 1e3 * ens / n,
        ensemble_steps_per_second: n / ens,
        member_steps_per_second: n * cfg.members as f64 / ens,
        deterministic_steps_per_second: n / det,
    })
}
