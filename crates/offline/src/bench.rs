//! `shipcast bench tick`: the compute of one tick ([`shipcast_daemon::tick::step`]) for the paper's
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

use shipcast_core::frame::Pose;
use shipcast_core::model::ensemble::Split;
use shipcast_core::model::{ModelError, Spec};
use shipcast_core::waves::{self, SeaConfig, Spectrum};
use shipcast_daemon::tick::{
    self, FieldSample, HorizonFrame, Model, ShipSample, TickInputs, TickSettings, TickState,
};
use shipcast_msg::Forecast;

/// One (N, H, frame) cell.
#[derive(Debug, Clone, Serialize)]
pub struct TickFigures {
    pub members: usize,
    pub horizon: usize,
    /// The horizon frame (`[ensemble] frame`).
    pub frame: String,
    pub ticks: usize,
    pub p50_ms: f64,
    pub p99_ms: f64,
    /// GEMM FLOPs of one tick (nowcast + H rollout steps; layer 1 once per step).
    pub gflop: f64,
    /// `gflop / p50`.
    pub gflops: f64,
    /// p99 as a share of the 0.5 s tick.
    pub budget_share: f64,
    /// The wave sampling at the probes alone, timed apart (p50, ms): along the one path
    /// (`mean_motion`: the direct sum; `closed_loop_mean`: the phasors) or the N tracks
    /// (`closed_loop`: the phasors, [`shipcast_core::probes::PathSampler`]).
    pub sampling_ms: f64,
    /// `sampling_ms / p50_ms`: the sampling's share of the tick.
    pub sampling_share: f64,
    /// The live verification alone, timed apart (p50, ms): the adaptive σ applied, the
    /// envelope checked, the forecast kept, the `H + 1` forecasts in flight scored and
    /// adapted, the verdict ([`shipcast_daemon::verify`]); it is inside `p50_ms` too.
    pub verification_ms: f64,
    /// `verification_ms / p50_ms`.
    pub verification_share: f64,
}

/// One closed-loop (N, H) cell: the nowcast step of the live ensemble, then an H-step
/// [`ensemble::rollout_closed`] of a copy (layer steps split by units, as the daemon) whose
/// feed hands out precomputed inputs (the model's
/// compute alone: the probe sampling from the outputs is the caller's). The peer is ONNX
/// Runtime's step loop (`peers.py` `lstm_step`).
#[derive(Debug, Clone, Serialize)]
pub struct ClosedFigures {
    pub members: usize,
    pub horizon: usize,
    /// Layer 1 run per member (inputs per member) rather than once for all.
    pub per_member: bool,
    pub ticks: usize,
    pub p50_ms: f64,
    pub p99_ms: f64,
    /// GEMM FLOPs of one tick (layer 1 per member in the rollout when `per_member`).
    pub gflop: f64,
    pub gflops: f64,
    pub budget_share: f64,
}

/// The open-loop rollout alone (`ensemble::rollout`, no nowcast or probes) with one way of
/// using the two cores ([`shipcast_core::model::ensemble::Split`]): which split scales.
#[derive(Debug, Clone, Serialize)]
pub struct SplitFigures {
    pub members: usize,
    pub horizon: usize,
    pub split: String,
    pub runs: usize,
    pub p50_ms: f64,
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
    /// The closed-loop tick beside each open-loop cell, layer 1 shared and per member.
    pub closed: Vec<ClosedFigures>,
    /// The rollout per core split, for each N at the first H.
    pub splits: Vec<SplitFigures>,
    pub reconstruction: Vec<ReconstructionFigures>,
}

/// Times `runs` reconstruction updates of the daemon's `[reconstruction]` defaults with the
/// window `window_s` at `sample_dt_s`: one sensor moving at 20 kn along earth x through an SS7
/// sea (Bretschneider Hs 7.5 m, Tp 15 s, 200 components, travelling toward 45°), 2 cm noise-free
/// samples, the window built from held records ([`shipcast_daemon::reconstructor::Feed`]) and fitted
/// ([`shipcast_daemon::reconstructor::reconstruct_job`]) per update.
pub fn reconstruction(
    window_s: f64,
    sample_dt_s: f64,
    runs: usize,
) -> Result<ReconstructionFigures, ModelError> {
    use shipcast_daemon::config::ReconstructionSection;
    use shipcast_daemon::reconstructor::{Feed, reconstruct_job};
    use shipcast_msg::{WaveSampleJson, batch_samples};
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

/// The radar inversion per update (issue 16's budget: one update every `every_s` on at most one
/// core, the daemon's reconstruction thread).
#[derive(Debug, Clone, Serialize)]
pub struct RadarFigures {
    /// The inversion's window (s) and the update period (s).
    pub window_s: f64,
    pub every_s: f64,
    /// Rays and range cells of one sweep of the radar timed.
    pub rays_per_sweep: usize,
    pub cells_per_sweep: usize,
    /// Components of the reconstructed field and observations the fit used.
    pub components: usize,
    pub samples_used: usize,
    pub runs: usize,
    /// Per update, direction estimate included (ms).
    pub p50_ms: f64,
    pub p99_ms: f64,
    /// p99 as a share of `every_s`.
    pub budget_share: f64,
}

/// Times `runs` radar updates ([`shipcast_daemon::radar_feed::radar_job`], direction estimate included)
/// of the feed configuration `feed_cfg` on sweeps of `radar`: the sea (SS7
/// Bretschneider Hs 7.5 m, Tp 15 s, 200 components, from 135° relative), the ship at 20 kn
/// along earth x with the antenna at the CG, every imperfection of `radar` as configured. The
/// sweeps are made first (simulator side, not timed), then the same [`shipcast_daemon::radar_feed::RadarFeed`]
/// the daemon uses says when each update is due.
pub fn radar(
    radar: &waves::radar::RadarConfig,
    feed_cfg: &shipcast_daemon::radar_feed::RadarFeedConfig,
    runs: usize,
) -> Result<RadarFigures, ModelError> {
    use shipcast_daemon::radar_feed::{RadarFeed, radar_job};
    let bad = |e: String| ModelError::Input(format!("radar bench: {e}"));
    feed_cfg
        .validate()
        .map_err(|(k, r)| bad(format!("{k}: {r}")))?;
    let sea = SeaConfig::new(Spectrum::Bretschneider { hs: 7.5, tp: 15.0 }, 135.0);
    let field = waves::realise(&sea, 0.0, 1).map_err(|e| bad(e.to_string()))?;
    let speed = 20.0 * 1852.0 / 3600.0;
    let period = radar.rotation_period_s;
    let until = feed_cfg.inversion.window_s + feed_cfg.every_s * (runs as f64 + 1.0);
    let mut feed = RadarFeed::new(feed_cfg);
    let (mut times, mut components, mut samples_used) = (Vec::with_capacity(runs), 0, 0);
    let (mut rays_per_sweep, mut cells_per_sweep) = (0, 0);
    let mut k = 0u32;
    while times.len() < runs {
        let t0 = period * f64::from(k);
        if t0 > until {
            return Err(bad(format!(
                "no update due in {until:.0} s of sweeps (window {} s, every {} s)",
                feed_cfg.inversion.window_s, feed_cfg.every_s
            )));
        }
        let s = waves::radar::sweep(
            &field,
            radar,
            waves::radar::straight_track(0.0, 0.0, speed, 0.0, 0.0),
            t0,
        )
        .map_err(|e| bad(e.to_string()))?;
        rays_per_sweep = s.rays.len();
        cells_per_sweep = s.rays.iter().map(|r| r.values.len()).sum();
        feed.push(s);
        k += 1;
        if let Some(job) = feed.due(period * f64::from(k)) {
            let started = Instant::now();
            let done = radar_job(&job, feed.config());
            times.push(started.elapsed().as_secs_f64());
            let r = done.result.map_err(|e| bad(e.to_string()))?;
            components = r.field.components.len();
            samples_used = r.samples_used;
        }
    }
    let p = |q: f64| crate::eval::metrics::quantile(&times, q);
    Ok(RadarFigures {
        window_s: feed_cfg.inversion.window_s,
        every_s: feed_cfg.every_s,
        rays_per_sweep,
        cells_per_sweep,
        components,
        samples_used,
        runs: times.len(),
        p50_ms: p(0.5) * 1e3,
        p99_ms: p(0.99) * 1e3,
        budget_share: p(0.99) / feed_cfg.every_s,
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

/// Times `ticks` ticks (after 3 untimed ones) for each (N, H).
pub fn run(members: &[usize], horizons: &[usize], ticks: usize) -> Result<TickBench, ModelError> {
    let model = tick::synthetic_model(27)?;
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
            cells.extend(frame_cells(&model, &field, n, h, ticks, &mut out)?);
        }
    }
    let mut closed = Vec::new();
    for &n in members {
        for &h in horizons {
            for per_member in [false, true] {
                closed.push(closed_cell(&model, n, h, per_member, ticks)?);
            }
        }
    }
    let mut splits = Vec::new();
    if let Some(&h) = horizons.first() {
        for &n in members {
            for split in [Split::None, Split::Units, Split::Rows] {
                splits.push(split_cell(&model, n, h, split, 10)?);
            }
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
        closed,
        splits,
        reconstruction: recon,
    })
}

/// Times `ticks` ticks (after 3 untimed ones) of `members` over `horizon` for every horizon
/// frame, the frames' ticks interleaved (so that a machine shared with other work loads them
/// alike), and the wave sampling of such a tick apart.
fn frame_cells(
    model: &Model,
    field: &FieldSample,
    members: usize,
    horizon: usize,
    ticks: usize,
    out: &mut Forecast,
) -> Result<Vec<TickFigures>, ModelError> {
    let settings: Vec<TickSettings> = HorizonFrame::ALL
        .iter()
        .map(|&frame| TickSettings {
            members,
            horizon,
            seed: 0,
            monte_carlo: true,
            warmup_ticks: 0,
            ship_state_max_age: 1.0,
            wave_field_max_age: 0.0,
            frame,
            rollout_masks: shipcast_core::model::ensemble::RolloutMasks::Held,
            // As the daemon runs it (`[verification]` defaults): its cost is in the figures.
            verification: shipcast_daemon::verify::VerifySettings::default(),
        })
        .collect();
    let mut states = settings
        .iter()
        .map(|s| TickState::new(model, s))
        .collect::<Result<Vec<_>, _>>()?;
    let mut times = vec![Vec::with_capacity(ticks); settings.len()];
    for i in 0..ticks + 3 {
        let t = i as f64 * 0.5;
        let ship = ShipSample {
            t,
            pose: model.meta.estimated_frame.pose_at(t),
            y: Some([0.0; shipcast_msg::FORECAST_DOFS]),
        };
        let inputs = TickInputs {
            t,
            ship: &ship,
            field,
            degraded: false,
            work: None,
        };
        for ((state, s), times) in states.iter_mut().zip(&settings).zip(&mut times) {
            let t0 = Instant::now();
            tick::step(state, &inputs, model, s, out)?;
            if i >= 3 {
                times.push(t0.elapsed().as_secs_f64());
            }
        }
    }
    let spec = &model.meta.spec;
    let layer1 = 2.0 * 4.0 * (spec.hidden * (spec.input + spec.hidden)) as f64;
    let mut cells = Vec::with_capacity(settings.len());
    for (s, times) in settings.iter().zip(&times) {
        let p = |q: f64| crate::eval::metrics::quantile(times, q);
        // Per-member tracks: layer 1 runs per member over the horizon.
        let extra = if s.frame == HorizonFrame::ClosedLoop {
            horizon as f64 * (members - 1) as f64 * layer1
        } else {
            0.0
        };
        let gflop = ((horizon + 1) as f64 * step_flop(spec, members) + extra) / 1e9;
        let sampling = sampling_p50(model, &field.field, members, horizon, s.frame, ticks)?;
        let verification = verification_p50(model, &field.field, &s.verification, horizon, ticks);
        cells.push(TickFigures {
            members,
            horizon,
            frame: s.frame.as_str().into(),
            ticks,
            p50_ms: p(0.5) * 1e3,
            p99_ms: p(0.99) * 1e3,
            gflop,
            gflops: gflop / p(0.5),
            budget_share: p(0.99) / 0.5,
            sampling_ms: sampling * 1e3,
            sampling_share: sampling / p(0.5),
            verification_ms: verification * 1e3,
            verification_share: verification / p(0.5),
        });
    }
    Ok(cells)
}

/// The p50 (s) of one tick's live verification over `horizon` with every one of the `H + 1`
/// forecasts in flight scored at each truth (the steady state), as [`tick::step`] calls it.
fn verification_p50(
    model: &Model,
    field: &shipcast_core::waves::WaveField,
    settings: &shipcast_daemon::verify::VerifySettings,
    horizon: usize,
    ticks: usize,
) -> f64 {
    use shipcast_daemon::verify::{Verification, var_floor};
    use shipcast_msg::FORECAST_DOFS;
    let env = model.meta.envelope.as_ref();
    let mut v = Verification::new(
        horizon,
        model.dt(),
        shipcast_core::model::envelope::WINDOW_S,
    );
    let k = model.meta.probes.len();
    let x = vec![0.5f32; k];
    let (now_mean, mean) = (vec![0.1; FORECAST_DOFS], vec![0.1; horizon * FORECAST_DOFS]);
    let (mut now_std, mut std) = (vec![1.0; FORECAST_DOFS], vec![1.0; horizon * FORECAST_DOFS]);
    let floor = var_floor(&model.meta.scaler_y.std);
    let mut times = Vec::with_capacity(ticks);
    for i in 0..ticks + horizon + 3 {
        let t = i as f64 * model.dt();
        let y = [0.3 * (0.4 * t).sin(); FORECAST_DOFS];
        let t0 = Instant::now();
        v.apply_scale(settings, &[f64::MAX; FORECAST_DOFS], &mut now_std, &mut std);
        let stats = shipcast_core::model::envelope::FieldStats::of(field);
        v.check_envelope(settings, env, t, &x, stats.as_ref(), 0.0, 10.0);
        v.keep(settings, t, &now_mean, &now_std, &mean, &std);
        v.observe(settings, model.dt(), t, &y);
        std::hint::black_box(v.verdict(settings, &floor));
        if i >= horizon + 3 {
            times.push(t0.elapsed().as_secs_f64());
        }
        now_std.fill(1.0);
        std.fill(1.0);
    }
    crate::eval::metrics::quantile(&times, 0.5)
}

/// The p50 (s) of one tick's wave sampling with `frame`: the probes at `horizon` steps along
/// one straight 20 kn path (the direct sum for `mean_motion`, as the tick does; the phasors
/// for `closed_loop_mean`), or along `members` such paths that drift apart (`closed_loop`).
fn sampling_p50(
    model: &Model,
    field: &waves::WaveField,
    members: usize,
    horizon: usize,
    frame: HorizonFrame,
    runs: usize,
) -> Result<f64, ModelError> {
    let layout = &model.meta.probes;
    let dt = model.dt();
    let pose = |m: usize, h: usize| Pose {
        x: 10.29 * h as f64 * dt,
        y: 0.01 * (m * h) as f64,
        yaw: 0.001 * m as f64,
    };
    let mut raw = vec![0.0; layout.len()];
    let mut times = Vec::with_capacity(runs);
    for _ in 0..runs.max(1) {
        let t0 = Instant::now();
        match frame {
            HorizonFrame::MeanMotion => {
                let poses: Vec<Pose> = (0..=horizon).map(|h| pose(0, h)).collect();
                let ts: Vec<f64> = (0..=horizon).map(|h| h as f64 * dt).collect();
                let e = shipcast_core::probes::elevations(field, layout, &poses, &ts)
                    .map_err(|e| ModelError::Input(e.to_string()))?;
                std::hint::black_box(e);
            }
            HorizonFrame::ClosedLoop | HorizonFrame::ClosedLoopMean => {
                let paths = if frame == HorizonFrame::ClosedLoop {
                    members
                } else {
                    1
                };
                let mut s = shipcast_core::probes::PathSampler::new(
                    field,
                    layout,
                    paths,
                    pose(0, 0),
                    0.0,
                    dt,
                );
                for h in 1..=horizon {
                    for m in 0..paths {
                        s.advance(m, pose(m, h), &mut raw);
                        std::hint::black_box(&raw);
                    }
                }
            }
        }
        times.push(t0.elapsed().as_secs_f64());
    }
    Ok(crate::eval::metrics::quantile(&times, 0.5))
}

/// Times `runs` open-loop rollouts (after 2 untimed ones) with `split`.
fn split_cell(
    model: &Model,
    members: usize,
    horizon: usize,
    split: Split,
    runs: usize,
) -> Result<SplitFigures, ModelError> {
    use rand::{Rng, SeedableRng};
    use shipcast_core::model::ensemble::{self, EnsembleState, Mode};
    let s = model.meta.spec;
    let mut w = model.prepared.clone();
    w.split = split;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(6);
    let x: Vec<f32> = (0..horizon * s.input)
        .map(|_| rng.random_range(-1.0..1.0))
        .collect();
    let live = EnsembleState::new(&s, members, 0, Mode::MonteCarlo)?;
    let mut times = Vec::with_capacity(runs);
    for i in 0..runs + 2 {
        let t0 = Instant::now();
        std::hint::black_box(ensemble::rollout(&live, &w, &x, horizon)?);
        if i >= 2 {
            times.push(t0.elapsed().as_secs_f64());
        }
    }
    Ok(SplitFigures {
        members,
        horizon,
        split: format!("{split:?}"),
        runs,
        p50_ms: crate::eval::metrics::quantile(&times, 0.5) * 1e3,
    })
}

/// Times `ticks` closed-loop ticks (after 3 untimed ones) of `members` over `horizon` steps.
fn closed_cell(
    model: &Model,
    members: usize,
    horizon: usize,
    per_member: bool,
    ticks: usize,
) -> Result<ClosedFigures, ModelError> {
    use rand::{Rng, SeedableRng};
    use shipcast_core::model::ensemble::{self, EnsembleState, Mode};
    let s = model.meta.spec;
    let w = &model.prepared;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    let rows = if per_member { members } else { 1 };
    let x: Vec<f32> = (0..(ticks + 3) * (horizon + 1) * rows * s.input)
        .map(|_| rng.random_range(-1.0..1.0))
        .collect();
    let mut live = EnsembleState::new(&s, members, 0, Mode::MonteCarlo)?;
    let mut times = Vec::with_capacity(ticks);
    let per_tick = (horizon + 1) * rows * s.input;
    for i in 0..ticks + 3 {
        let xt = &x[i * per_tick..(i + 1) * per_tick];
        let t0 = Instant::now();
        ensemble::step(&mut live, w, &xt[..s.input])?;
        let ahead = &xt[rows * s.input..];
        let mut inputs = |h: usize, _: &[f32], xs: &mut [f32]| {
            let at = h * rows * s.input;
            xs.copy_from_slice(&ahead[at..at + xs.len()]);
            Ok(())
        };
        let p = ensemble::rollout_closed(&live, w, horizon, per_member, &mut inputs)?;
        std::hint::black_box(&p);
        if i >= 3 {
            times.push(t0.elapsed().as_secs_f64());
        }
    }
    let q = |v: f64| crate::eval::metrics::quantile(&times, v);
    let layer1 = 2.0 * 4.0 * (s.hidden * (s.input + s.hidden)) as f64;
    let extra = if per_member {
        horizon as f64 * (members - 1) as f64 * layer1
    } else {
        0.0
    };
    let gflop = ((horizon + 1) as f64 * step_flop(&s, members) + extra) / 1e9;
    Ok(ClosedFigures {
        members,
        horizon,
        per_member,
        ticks,
        p50_ms: q(0.5) * 1e3,
        p99_ms: q(0.99) * 1e3,
        gflop,
        gflops: gflop / q(0.5),
        budget_share: q(0.99) / 0.5,
    })
}

/// How long the LSTM state remembers its initial zeros: the ticks until a run started from
/// zero at `start` agrees with a run already warm since step 0 to within `tol` (standardised
/// output units, every DoF, and for the rest of the voyage). Deterministic network, the model's
/// own inputs for the voyage.
pub fn warmup_ticks(
    model: &shipcast_core::model::dir::ModelFiles,
    voyage: &crate::train::dataset::VoyageData,
    start: usize,
    tol: f32,
) -> Result<Option<usize>, crate::workflow::WorkflowError> {
    use shipcast_core::model::ensemble::{self, EnsembleState, Mode, Prepared};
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_radar_bench_times_the_updates_the_feed_asks_for() {
        // The coarse radar of the feed's tests; the figures are the daemon's own feed and job,
        // so the count and the field's size are what it would use.
        let (coarse, cfg) = shipcast_daemon::radar_feed::coarse();
        let f = radar(&coarse, &cfg, 2).expect("bench");
        assert_eq!(f.runs, 2);
        assert_eq!(f.rays_per_sweep, coarse.rays());
        assert_eq!(f.cells_per_sweep, coarse.rays() * coarse.cells_per_ray());
        assert!(f.components > 0 && f.samples_used > 0 && f.samples_used <= 2000);
        assert!(f.p50_ms > 0.0 && f.p99_ms >= f.p50_ms);
        assert!((f.budget_share - f.p99_ms / 2000.0).abs() < 1e-12);
    }
}
