//! `shipcast bench tick`: the compute of one tick ([`super::tick::step`]) for the paper's
//! 3×250 LSTM with 27 probes over ensemble sizes N and horizons H: p50 and p99, GEMM FLOPs per
//! tick, achieved GFLOP/s, and in the same run the machine's single-precision matrix-multiply
//! rate (a 1024³ product through candle's CPU matmul, the `gemm` crate) as the yardstick.
//! Random weights (the figures do not depend on them), an SS7 sea of 200 components, a
//! straight 20 kn frame. Also the cost of one `[reconstruction]` update (window + fit, what the
//! reconstruction thread does per job) for a ship-mounted sensor, against the same budget.
//! Prints nothing (the caller does).

use std::time::Instant;

use candle_core::{Device, Tensor};
use serde::Serialize;

use super::tick::{self, FieldSample, Model, ShipSample, TickInputs, TickSettings, TickState};
use crate::features::{Outputs, Scaler};
use crate::frame::{FrameMode, Pose, Track};
use crate::model::dir::{FORMAT_VERSION, ModelFiles, ModelMeta};
use crate::model::{ModelError, Spec, Weights};
use crate::msg::Forecast;
use crate::probes::ProbeLayout;
use crate::waves::{self, Depth, SeaConfig, Spectrum};

/// One (N, H) cell.
#[derive(Debug, Clone, Serialize)]
pub struct TickFigures {
    pub members: usize,
    pub horizon: usize,
    pub ticks: usize,
    pub p50_ms: f64,
    pub p99_ms: f64,
    /// GEMM FLOPs of one tick (nowcast + H rollout steps; layer 1 once per step).
    pub gflop: f64,
    /// `gflop / p50`.
    pub gflops: f64,
    /// p99 as a share of the 0.5 s tick.
    pub budget_share: f64,
}

/// One reconstruction setting.
#[derive(Debug, Clone, Serialize)]
pub struct ReconstructionFigures {
    pub window_s: f64,
    pub sample_dt_s: f64,
    /// Components of the reconstructed field.
    pub components: usize,
    pub runs: usize,
    /// Per update: building the window from the held records and the fit (ms).
    pub p50_ms: f64,
    pub p99_ms: f64,
    /// p99 as a share of the 0.5 s tick (it runs on its own thread).
    pub budget_share: f64,
}

/// The whole run.
#[derive(Debug, Clone, Serialize)]
pub struct TickBench {
    pub threads: usize,
    /// Single-precision matrix multiply, 1024³, best of 5 (GFLOP/s).
    pub sgemm_gflops: f64,
    pub cells: Vec<TickFigures>,
    pub reconstruction: Vec<ReconstructionFigures>,
}

/// Times `runs` reconstruction updates of the daemon's `[reconstruction]` defaults with the
/// window `window_s` at `sample_dt_s`: one sensor moving at 20 kn along earth x through an SS7
/// sea (Bretschneider Hs 7.5 m, Tp 15 s, 200 components, travelling toward 45°), 2 cm noise-free
/// samples, the window built from held records ([`super::reconstructor::Feed`]) and fitted
/// ([`super::reconstructor::reconstruct_job`]) per update.
pub fn reconstruction(
    window_s: f64,
    sample_dt_s: f64,
    runs: usize,
) -> Result<ReconstructionFigures, ModelError> {
    use super::config::ReconstructionSection;
    use super::reconstructor::{Feed, reconstruct_job};
    use crate::msg::{WaveSampleJson, batch_samples};
    let bad = |e: String| ModelError::Input(format!("reconstruction bench: {e}"));
    let section = ReconstructionSection {
        enabled: true,
        window_s,
        sample_dt_s,
        every_ticks: 1,
        ..ReconstructionSection::default()
    };
    section.check().map_err(|(k, r)| bad(format!("{k}: {r}")))?;
    let sea = SeaConfig::new(Spectrum::Bretschneider { hs: 7.5, tp: 15.0 }, 135.0);
    let field = waves::realise(&sea, 0.0, 3).map_err(|e| bad(e.to_string()))?;
    let until = window_s + 0.5 * runs as f64 + 1.0;
    let samples: Vec<WaveSampleJson> = (0..)
        .map(|i| i as f64 * sample_dt_s)
        .take_while(|t| *t <= until)
        .map(|t| WaveSampleJson {
            t,
            x: 10.29 * t + 150.0,
            y: -100.0,
            eta: field.elevation(10.29 * t + 150.0, -100.0, t),
        })
        .collect();
    let cfg = section.reconstruct_config();
    let mut feed = Feed::new(&section);
    let mut times = Vec::with_capacity(runs);
    let mut components = 0;
    let mut batches = batch_samples(&samples, 0.5).into_iter().peekable();
    let mut t = 0.0;
    while times.len() < runs && t <= until {
        while let Some(b) = batches.next_if(|b| b.t <= t) {
            feed.push(&b);
        }
        let started = Instant::now();
        if let Some(job) = feed.due(t) {
            let done = reconstruct_job(&job.map_err(bad)?, &cfg);
            let secs = started.elapsed().as_secs_f64();
            components = done
                .result
                .map_err(|e| bad(e.to_string()))?
                .field
                .components
                .len();
            times.push(secs);
        }
        t += 0.5;
    }
    let p = |q: f64| crate::eval::metrics::quantile(&times, q);
    Ok(ReconstructionFigures {
        window_s,
        sample_dt_s,
        components,
        runs: times.len(),
        p50_ms: p(0.5) * 1e3,
        p99_ms: p(0.99) * 1e3,
        budget_share: p(0.99) / 0.5,
    })
}

/// GEMM FLOPs of one ensemble step of `members` (layer 1 shared).
pub fn step_flop(s: &Spec, members: usize) -> f64 {
    let h4 = 4 * s.hidden;
    let layer = |k: usize| 2 * h4 * (s.layer_input(k) + s.hidden);
    let deep: usize = (1..s.layers).map(layer).sum();
    (layer(0) + members * (deep + 2 * s.hidden * s.outputs)) as f64
}

/// The machine's sgemm rate (GFLOP/s): 1024³ through candle, best of 5.
pub fn sgemm_gflops() -> Result<f64, ModelError> {
    let n = 1024;
    let c = ModelError::candle("sgemm");
    let a = Tensor::randn(0f32, 1.0, (n, n), &Device::Cpu).map_err(c)?;
    let b = Tensor::randn(0f32, 1.0, (n, n), &Device::Cpu).map_err(ModelError::candle("sgemm"))?;
    let mut best = f64::INFINITY;
    for _ in 0..6 {
        let t0 = Instant::now();
        let p = a.matmul(&b).map_err(ModelError::candle("sgemm"))?;
        let _ = p.dims();
        best = best.min(t0.elapsed().as_secs_f64());
    }
    Ok(2.0 * (n as f64).powi(3) / best / 1e9)
}

/// A model of the paper's size with random weights, for benchmarks.
pub fn synthetic_model(probes: usize) -> Result<Model, ModelError> {
    let spec = Spec::paper(probes);
    let weights = Weights::init(&spec, 1)?;
    let layout = ProbeLayout::paper(probes, 15.0, Depth::Deep)
        .map_err(|e| ModelError::Input(e.to_string()))?;
    let poses = (0..721)
        .map(|i| Pose {
            x: 10.29 * 0.5 * i as f64,
            y: 0.0,
            yaw: 0.0,
        })
        .collect();
    let estimated_frame = Track::new(0.5, poses).map_err(|e| ModelError::Input(e.to_string()))?;
    let outputs = Outputs::CourseKeeping;
    let meta = ModelMeta {
        format_version: FORMAT_VERSION,
        spec,
        outputs,
        dof_names: outputs.names().iter().map(|s| s.to_string()).collect(),
        dof_units: outputs.units().iter().map(|s| s.to_string()).collect(),
        probes: layout,
        frame_mode: FrameMode::Anchored,
        estimated_frame,
        scaler_x: Scaler {
            mean: vec![0.0; probes],
            std: vec![1.0; probes],
        },
        scaler_y: Scaler {
            mean: vec![0.0; 6],
            std: vec![1.0; 6],
        },
        scenario: "bench".into(),
        training_voyages_hash: String::new(),
        training: serde_json::Value::Null,
        calibration: None,
    };
    Ok(Model::from_files(&ModelFiles { meta, weights }, [0; 16]))
}

/// Times `ticks` ticks (after 3 untimed ones) for each (N, H).
pub fn run(members: &[usize], horizons: &[usize], ticks: usize) -> Result<TickBench, ModelError> {
    let model = synthetic_model(27)?;
    let sea = SeaConfig::new(Spectrum::Bretschneider { hs: 7.5, tp: 15.0 }, 135.0);
    let field = FieldSample {
        t: 0.0,
        field: waves::realise(&sea, 0.0, 7).map_err(|e| ModelError::Input(e.to_string()))?,
        zone: None,
    };
    let mut out = Box::<Forecast>::default();
    let mut cells = Vec::new();
    for &n in members {
        for &h in horizons {
            let settings = TickSettings {
                members: n,
                horizon: h,
                seed: 0,
                monte_carlo: true,
                warmup_ticks: 0,
                ship_state_max_age: 1.0,
                wave_field_max_age: 0.0,
            };
            let mut state = TickState::new(&model, &settings)?;
            let mut times = Vec::with_capacity(ticks);
            for i in 0..ticks + 3 {
                let t = i as f64 * 0.5;
                let ship = ShipSample {
                    t,
                    pose: model.meta.estimated_frame.pose_at(t),
                };
                let inputs = TickInputs {
                    t,
                    ship: &ship,
                    field: &field,
                    degraded: false,
                };
                let t0 = Instant::now();
                tick::step(&mut state, &inputs, &model, &settings, &mut out)?;
                if i >= 3 {
                    times.push(t0.elapsed().as_secs_f64());
                }
            }
            let p = |q: f64| crate::eval::metrics::quantile(&times, q);
            let gflop = (h + 1) as f64 * step_flop(&model.meta.spec, n) / 1e9;
            cells.push(TickFigures {
                members: n,
                horizon: h,
                ticks,
                p50_ms: p(0.5) * 1e3,
                p99_ms: p(0.99) * 1e3,
                gflop,
                gflops: gflop / p(0.5),
                budget_share: p(0.99) / 0.5,
            });
        }
    }
    let mut recon = Vec::new();
    for (window_s, dt) in [(120.0, 0.5), (120.0, 0.25), (240.0, 0.25)] {
        recon.push(reconstruction(window_s, dt, 100)?);
    }
    Ok(TickBench {
        threads: rayon::current_num_threads(),
        sgemm_gflops: sgemm_gflops()?,
        cells,
        reconstruction: recon,
    })
}

/// How long the LSTM state remembers its initial zeros: the ticks until a run started from
/// zero at `start` agrees with a run already warm since step 0 to within `tol` (standardised
/// output units, every DoF, and for the rest of the voyage). Deterministic network, the model's
/// own inputs for the voyage.
pub fn warmup_ticks(
    model: &crate::model::dir::ModelFiles,
    voyage: &crate::train::dataset::VoyageData,
    start: usize,
    tol: f32,
) -> Result<Option<usize>, crate::workflow::WorkflowError> {
    use crate::model::ensemble::{self, EnsembleState, Mode, Prepared};
    let (_, std) = crate::workflow::model_dataset(model, std::slice::from_ref(voyage))?;
    let s = model.meta.spec;
    let p = Prepared::new(&model.weights);
    let steps = std.steps;
    if start >= steps {
        return Ok(None);
    }
    let x = std.x_run(0);
    let warm = ensemble::run(
        &mut EnsembleState::new(&s, 1, 0, Mode::Deterministic)?,
        &p,
        x,
        steps,
    )?;
    let cold = ensemble::run(
        &mut EnsembleState::new(&s, 1, 0, Mode::Deterministic)?,
        &p,
        &x[start * s.input..],
        steps - start,
    )?;
    let o = s.outputs;
    let bad: Vec<bool> = (0..steps - start)
        .map(|i| {
            (0..o).any(|d| (cold.mean[i * o + d] - warm.mean[(start + i) * o + d]).abs() > tol)
        })
        .collect();
    Ok(bad
        .iter()
        .rposition(|&b| b)
        .map_or(Some(0), |last| (last + 1 < bad.len()).then_some(last + 1)))
}
