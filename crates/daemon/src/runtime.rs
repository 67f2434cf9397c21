//! The runtime around the tick: iceoryx2 in and out, the clock, the recorder, signals, logs.
//!
//! One thread ("shipcast-ipc") sleeps in an iceoryx2 `WaitSet` until a ship state, wave
//! field or wave record arrives, a ship-state deadline passes (a silent publisher) or the housekeeping
//! interval fires (the live clock, dead-node cleanup, the INFO summary). It drains the inputs
//! through the [`Gate`], runs every tick that is due ([`ClockMode`]), publishes the forecast,
//! its operability answers (`[operability]`, from the forecast's members) and the status and
//! queues everything for the [`Recorder`]. With `[reconstruction]` on, the
//! [`Reconstructor`] thread turns the wave records into the field (submitted at a tick, taken
//! at the next). SIGTERM and SIGINT (caught by
//! iceoryx2) and SIGHUP (a closed terminal) end the wait after the current tick; the
//! recording is then finished cleanly.
//!
//! Nothing unchecked is published: a tick that fails is skipped (counted in
//! `Status::tick_failures`, logged, the ensemble restarted), and every forecast passes
//! [`check_forecast`] before it is sent (else `Status::forecasts_withheld`, logged, the ensemble
//! restarted); the recording holds exactly what was published. A ship state whose `validity`
//! lacks the position or the yaw is accepted but not used as the pose (the latest valid pose is
//! dead reckoned, flagged stale once old). A wave field in effect from a later time than the
//! latest ship state is held until the data clock reaches it, never used early.
//! Logging: a `tick` span per tick at DEBUG, warnings throttled per kind, an INFO summary line
//! every `log.summary_s`.
//!
//! This file sets the daemon up and runs its wait loop; `runtime/inputs.rs` takes the inputs
//! in and runs the ticks that fall due; `runtime/outputs.rs` runs a tick and publishes what it
//! says.

use std::collections::{BTreeMap, VecDeque};
use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::{Context, bail};
use iceoryx2::prelude::*;
use iceoryx2::waitset::WaitSetRunResult;

pub use super::output::{OUTPUT_BOUNDS, POINT_BOUNDS, check_forecast, check_operability};
pub use super::signals::{catch_sighup, hangup_requested};

use super::config::{ClockMode, ServeConfig};
use super::crew::CrewPage;
use super::foxglove::LiveView;
use super::gate::{Accepted, Gate, Rejection};
use super::ipc::{self, Direction, Names, Receiver, Sender, Svc};
use super::keyframe::{self, Keyframes, Resume};
use super::reconstructor::Reconstructor;
use super::recorder::{self, Item, Recorder, RecorderConfig};
use super::shed::Shedder;
use super::systemd::{self, Notifier};
use super::tick::{
    self, FieldSample, Members, Model, ShipSample, TickInputs, TickSettings, TickState,
};
use outputs::Answers;
use shipcast_core::operability::{ForecastHead, OperabilityStep, Trajectories};
use shipcast_msg::{
    Forecast, ForecastJson, Operability, OperabilityJson, STATUS_VERSION, ShipState, ShipStateJson,
    Status, StatusJson, WaveField, WaveFieldJson, WaveRecord, WaveScan, quality, validity,
};

/// How long `serve` runs.
#[derive(Debug, Clone, Default)]
pub struct RunLimits {
    /// Stop after this many ticks (tests, benchmarks); `None` runs until a signal.
    pub ticks: Option<u64>,
}

/// What a `serve` run did.
#[derive(Debug, Clone, Default)]
pub struct ServeSummary {
    pub ticks: u64,
    pub forecasts: u64,
    pub accepted: u64,
    pub rejected: u64,
    pub files: Vec<PathBuf>,
    /// Why it stopped: `signal`, `ticks`.
    pub stopped_by: String,
}

/// Ship states kept to find the one at or before a tick's time.
const SHIP_RING: usize = 64;
/// Ticks over which the compute-time percentile is taken.
const COMPUTE_WINDOW: usize = 240;
/// Wave fields from the future held at most (each up to 512 components).
const MAX_PENDING_FIELDS: usize = 16;
/// Most ticks run in one wake (a long gap in live mode is not ticked through one by one).
const MAX_TICKS_PER_WAKE: u32 = 40;

/// `SHIPCAST_FAULT_TICKS`: a comma-separated list of tick numbers (1 = the first tick) that
/// fail as if the model had returned an error. A test hook for the failed-tick path
/// (`tests/reliability/`); unset in production.
pub const FAULT_TICKS_ENV: &str = "SHIPCAST_FAULT_TICKS";

fn fault_ticks() -> Vec<u64> {
    std::env::var(FAULT_TICKS_ENV)
        .map(|v| v.split(',').filter_map(|n| n.trim().parse().ok()).collect())
        .unwrap_or_default()
}

/// `SHIPCAST_FAULT_STALL=TICK:SECONDS`: tick number TICK (1 = the first) takes SECONDS longer,
/// as a tick starved of the CPU would. A test hook for catching up (`tests/reliability/`);
/// unset in production.
pub const FAULT_STALL_ENV: &str = "SHIPCAST_FAULT_STALL";

fn fault_stall() -> Option<(u64, Duration)> {
    let v = std::env::var(FAULT_STALL_ENV).ok()?;
    let (tick, secs) = v.split_once(':')?;
    Some((
        tick.trim().parse().ok()?,
        Duration::try_from_secs_f64(secs.trim().parse().ok()?).ok()?,
    ))
}

/// A wall-clock duration from a configuration value in seconds; the error names the key
/// (`Duration::from_secs_f64` panics on a value past ~1.8e19 s).
fn seconds(key: &str, s: f64) -> anyhow::Result<Duration> {
    Duration::try_from_secs_f64(s).map_err(|e| anyhow::anyhow!("{key} = {s} s: {e}"))
}

/// Logs a warning of a kind at most once per interval, with the count suppressed since.
struct Throttle {
    every: Duration,
    seen: BTreeMap<String, (Instant, u64)>,
}

impl Throttle {
    fn warn(&mut self, kind: &str, message: impl FnOnce() -> String) {
        let now = Instant::now();
        match self.seen.get_mut(kind) {
            Some((last, suppressed)) if now.duration_since(*last) < self.every => {
                *suppressed += 1;
            }
            Some((last, suppressed)) => {
                let n = std::mem::take(suppressed);
                *last = now;
                tracing::warn!("{} ({n} more like it since the last report)", message());
            }
            None => {
                self.seen.insert(kind.to_owned(), (now, 0));
                tracing::warn!("{}", message());
            }
        }
    }

    /// Reports what the throttle swallowed and has not reported yet: of every kind whose last
    /// report is `every` old (housekeeping), or of every kind (`all`: the stop), so a kind that
    /// never comes again is still counted in the log.
    fn flush(&mut self, all: bool) {
        let now = Instant::now();
        for (kind, (last, suppressed)) in &mut self.seen {
            if *suppressed > 0 && (all || now.duration_since(*last) >= self.every) {
                tracing::warn!(
                    "{kind}: {} more like it since the last report, {:.1} s ago",
                    std::mem::take(suppressed),
                    now.duration_since(*last).as_secs_f64()
                );
                *last = now;
            }
        }
    }
}

/// `[model] turning_dir`: the model of the other manoeuvre and its state, caught up every tick
/// beside the active one ([`tick::catch_up`]: its ensemble takes each input, nothing ahead is
/// computed or published) and swapped in when the manoeuvre rule says the ship changed
/// manoeuvre, warm.
struct Standby {
    model: Model,
    state: TickState,
    rule: tick::Manoeuvre,
}

/// Everything the loop owns.
struct Daemon {
    config: ServeConfig,
    /// The model that forecasts now (with `[model] turning_dir`, the one of the ship's
    /// manoeuvre) and its state.
    model: Model,
    settings: TickSettings,
    state: TickState,
    standby: Option<Standby>,
    gate: Gate,
    /// Accepted ship states with a valid pose (position and yaw), newest last.
    ships: VecDeque<ShipSample>,
    /// The latest accepted ship state's data time and arrival (the data clock), valid pose or
    /// not.
    latest: Option<(f64, Instant)>,
    field: Option<FieldSample>,
    /// The received field in effect as received (for keyframes); `None` for a reconstruction.
    field_json: Option<Box<WaveFieldJson>>,
    /// Accepted fields in effect from later than the latest ship state, oldest first: taken
    /// into use when a tick reaches their time.
    pending_fields: VecDeque<(FieldSample, Box<WaveFieldJson>)>,
    next_due: Option<f64>,
    forecast_out: Sender<Forecast>,
    status_out: Sender<Status>,
    /// `[operability]` on (and operations configured): the answers to every forecast.
    answers: Option<Answers>,
    recorder: Recorder,
    /// The keyframe to resume (until the first tick) and the keyframe writer.
    keyframes: Keyframes,
    live: Option<LiveView>,
    /// `[crew]` on: the crew's page.
    crew: Option<CrewPage>,
    /// `[reconstruction]` on: the field comes from the wave records.
    recon: Option<Reconstructor>,
    throttle: Throttle,
    status: Status,
    /// The quality of the latest published forecast (the verification flags are logged as
    /// they come and go).
    last_quality: u32,
    compute: VecDeque<f64>,
    /// `[shed]` on with the live clock: the work the next tick may do.
    shed: Option<Shedder>,
    /// When the daemon started: the shedder's wall clock.
    started: Instant,
    last_housekeeping: Instant,
    last_summary: Instant,
    limits: RunLimits,
    notify: Notifier,
    fault_ticks: Vec<u64>,
    fault_stall: Option<(u64, Duration)>,
    done: bool,
    error: Option<anyhow::Error>,
}

/// Runs the daemon until a signal (or `limits`): loads the model, opens the services, records.
pub fn serve(
    config: ServeConfig,
    config_text: String,
    limits: RunLimits,
) -> anyhow::Result<ServeSummary> {
    std::thread::Builder::new()
        .name("shipcast-ipc".to_owned())
        .spawn(move || run(config, config_text, limits))
        .context("starting the iceoryx2 thread")?
        .join()
        .map_err(|_| anyhow::anyhow!("the iceoryx2 thread panicked"))?
}

/// With `[reconstruction]` on, the σ calibration fitted for its source, where the model has
/// one (`calibration_by_source`); otherwise the received field's, said once.
fn use_source_calibration(model: &mut Model, config: &ServeConfig) {
    if !config.reconstruction.enabled {
        return;
    }
    let source = config.reconstruction.source.as_str();
    if model.meta.use_calibration_of(Some(source)) {
        tracing::info!("σ calibration: the one fitted with the {source} as the wave source");
    } else if model.meta.calibration.is_some() {
        tracing::warn!(
            "the model has no σ calibration for the {source} source (shipcast calibrate --source {source}): the received field's is used, and the adaptive σ has to correct it"
        );
    }
}

fn run(
    config: ServeConfig,
    config_text: String,
    limits: RunLimits,
) -> anyhow::Result<ServeSummary> {
    catch_sighup();
    let (model, settings, standby) = load_models(&config)?;
    let dt = model.dt();
    let node = ipc::node(&config.services.node_name)?;
    let names = Names::new(&config.services.prefix);
    let inputs = Inputs::open(&node, &names)?;
    let recon = if config.reconstruction.enabled {
        Some(Reconstructor::start(&config.reconstruction).context("starting the reconstruction")?)
    } else {
        None
    };
    let answers = start_answers(&config, &settings, dt, &node, &names)?;
    let forecast_out = ipc::stream(&node, &names.forecast(), Direction::Output)?.sender()?;
    let status_out = ipc::stream(&node, &names.status(), Direction::Output)?.sender()?;
    let recorder = start_recorder(&config, &config_text, &model)?;
    let keyframes = start_keyframes(&config, &model, &settings)?;
    let live = start_live(&config, &names)?;
    let crew = start_crew(&config)?;
    log_start(&config, &model, &settings, &names);
    let waitset = WaitSetBuilder::new()
        .create::<Svc>()
        .map_err(|e| anyhow::anyhow!("iceoryx2: creating the WaitSet: {e:?}"))?;
    let deadline = seconds(
        "inputs.ship_state_max_age_s",
        config.inputs.ship_state_max_age_s.max(0.05),
    )?;
    let ship_guard = waitset
        .attach_deadline(&inputs.ship_in.listener, deadline)
        .map_err(|e| anyhow::anyhow!("iceoryx2: attaching ship_state: {e:?}"))?;
    let _wave_guard = waitset
        .attach_notification(&inputs.wave_in.listener)
        .map_err(|e| anyhow::anyhow!("iceoryx2: attaching wave_field: {e:?}"))?;
    let _record_guard = waitset
        .attach_notification(&inputs.record_in.listener)
        .map_err(|e| anyhow::anyhow!("iceoryx2: attaching wave_record: {e:?}"))?;
    let _scan_guard = waitset
        .attach_notification(&inputs.scan_in.listener)
        .map_err(|e| anyhow::anyhow!("iceoryx2: attaching wave_scan: {e:?}"))?;
    let _interval = waitset
        .attach_interval(seconds("model.json estimated_frame.dt / 5", dt / 5.0)?)
        .map_err(|e| anyhow::anyhow!("iceoryx2: attaching the clock: {e:?}"))?;

    let mut d = Daemon {
        state: TickState::new(&model, &settings)?,
        standby,
        gate: Gate::with(config.inputs.max_time_jump_s, config.inputs.plausibility()),
        ships: VecDeque::with_capacity(SHIP_RING),
        latest: None,
        field: None,
        field_json: None,
        pending_fields: VecDeque::new(),
        next_due: None,
        forecast_out,
        status_out,
        answers,
        recorder,
        keyframes,
        live,
        crew,
        recon,
        throttle: Throttle {
            every: seconds("log.throttle_s", config.log.throttle_s)?,
            seen: BTreeMap::new(),
        },
        status: Status {
            members: settings.members as u32,
            ..Status::default()
        },
        last_quality: 0,
        compute: VecDeque::with_capacity(COMPUTE_WINDOW),
        shed: shedder(&config, &settings, dt),
        started: Instant::now(),
        last_housekeeping: Instant::now(),
        last_summary: Instant::now(),
        limits,
        notify: Notifier::from_env(),
        fault_ticks: fault_ticks(),
        fault_stall: fault_stall(),
        done: false,
        error: None,
        config,
        model,
        settings,
    };
    d.notify
        .ready(&format!("listening on {}ship_state", names.prefix));
    let result = waitset.wait_and_process(|id| {
        if id.has_missed_deadline(&ship_guard) {
            d.throttle.warn("silent", || {
                format!(
                    "no ship state for {:.2} s (wall clock)",
                    deadline.as_secs_f64()
                )
            });
        }
        d.wake(
            &inputs.ship_in,
            &inputs.wave_in,
            &inputs.record_in,
            &inputs.scan_in,
        );
        if d.last_housekeeping.elapsed() >= Duration::from_secs(1) {
            d.housekeeping(&[
                &inputs.ship_stream.cleanup_dead_nodes(),
                &inputs.wave_stream.cleanup_dead_nodes(),
                &inputs.record_stream.cleanup_dead_nodes(),
                &inputs.scan_stream.cleanup_dead_nodes(),
            ]);
            let since = d.latest.map(|(_, at)| at.elapsed());
            let (kind, line) = systemd::status_line(&d.status, &names.prefix, since);
            d.notify.housekeeping(kind, &line, Instant::now());
        }
        if hangup_requested() {
            d.done = true;
        }
        if d.done {
            CallbackProgression::Stop
        } else {
            CallbackProgression::Continue
        }
    });
    stop(d, result)
}

/// The model (the course-keeping one, or the turning one when the keyframe is its: the daemon
/// stopped in a turn), the tick's settings checked against it, and the standby model.
fn load_models(config: &ServeConfig) -> anyhow::Result<(Model, TickSettings, Option<Standby>)> {
    let mut model = Model::load(&config.model.dir)
        .with_context(|| format!("model.dir = {}", config.model.dir.display()))?;
    use_source_calibration(&mut model, config);
    let settings = config.tick_settings(model.dt());
    if let Err((key, reason)) = settings.check(&model) {
        bail!("ensemble.{key}: {reason}");
    }
    let mut standby = start_standby(config, &model, &settings)?;
    // A keyframe the turning model wrote (the daemon stopped in a turn): resume with it.
    if let Some(sb) = &mut standby
        && config.keyframe.enabled
        && keyframe::read(&keyframe::path_of(config)).is_ok_and(|k| k.model_id == sb.model.id_hex())
    {
        std::mem::swap(&mut model, &mut sb.model);
        sb.state = TickState::new(&sb.model, &settings)?;
        tracing::info!("the keyframe is the turning model's: resuming with it");
    }
    Ok((model, settings, standby))
}

/// The input services and their receivers (the streams kept for their dead-node cleanup).
struct Inputs {
    ship_stream: ipc::Stream<ShipState>,
    wave_stream: ipc::Stream<WaveField>,
    record_stream: ipc::Stream<WaveRecord>,
    scan_stream: ipc::Stream<WaveScan>,
    ship_in: Receiver<ShipState>,
    wave_in: Receiver<WaveField>,
    record_in: Receiver<WaveRecord>,
    scan_in: Receiver<WaveScan>,
}

impl Inputs {
    fn open(node: &Node<Svc>, names: &Names) -> anyhow::Result<Self> {
        let ship_stream = ipc::stream::<ShipState>(node, &names.ship_state(), Direction::Input)?;
        let wave_stream = ipc::stream::<WaveField>(node, &names.wave_field(), Direction::Input)?;
        let ship_in: Receiver<ShipState> = ship_stream.receiver()?;
        let wave_in: Receiver<WaveField> = wave_stream.receiver()?;
        let record_stream =
            ipc::stream::<WaveRecord>(node, &names.wave_record(), Direction::Input)?;
        let record_in: Receiver<WaveRecord> = record_stream.receiver()?;
        let scan_stream = ipc::stream::<WaveScan>(node, &names.wave_scan(), Direction::Input)?;
        let scan_in: Receiver<WaveScan> = scan_stream.receiver()?;
        Ok(Self {
            ship_stream,
            wave_stream,
            record_stream,
            scan_stream,
            ship_in,
            wave_in,
            record_in,
            scan_in,
        })
    }
}

/// The load shedder of a live daemon with `[shed] enabled` (at the least work first with
/// `cold_start`); `None` otherwise.
fn shedder(config: &ServeConfig, settings: &TickSettings, dt: f64) -> Option<Shedder> {
    (config.shed.enabled && config.clock.mode == ClockMode::Live).then(|| {
        let full = tick::Work {
            members: settings.members,
            horizon: settings.horizon,
        };
        let s = Shedder::new(full, &config.shed, dt);
        if !(config.shed.cold_start && s.levels().len() > 1) {
            return s;
        }
        let s = s.cold();
        tracing::info!(
            "shedding work to keep the deadline: a live start runs at the least work ({} members, {} steps) and climbs to the most its ticks are measured to fit ([shed] cold_start)",
            s.work().members,
            s.work().horizon
        );
        s
    })
}

/// With `[model] turning_dir`: the turning model beside the course-keeping `dir`, checked as
/// `dir` is (same sample period, settings that fit it) and its state.
fn start_standby(
    config: &ServeConfig,
    model: &Model,
    settings: &TickSettings,
) -> anyhow::Result<Option<Standby>> {
    use shipcast_core::features::Outputs;
    let Some(dir) = &config.model.turning_dir else {
        return Ok(None);
    };
    let key = format!("model.turning_dir = {}", dir.display());
    let mut turning = Model::load(dir).with_context(|| key.clone())?;
    if model.meta.outputs != Outputs::CourseKeeping {
        bail!(
            "model.dir = {}: with model.turning_dir set, model.dir must be a course-keeping model (its outputs are {})",
            config.model.dir.display(),
            model.meta.outputs.as_str()
        );
    }
    if turning.meta.outputs != Outputs::Turning {
        bail!(
            "{key}: not a turning model (its outputs are {})",
            turning.meta.outputs.as_str()
        );
    }
    if (turning.dt() - model.dt()).abs() > 1e-9 {
        bail!(
            "{key}: its sample period is {} s, model.dir's {} s (both must tick together)",
            turning.dt(),
            model.dt()
        );
    }
    use_source_calibration(&mut turning, config);
    if let Err((k, reason)) = settings.check(&turning) {
        bail!("ensemble.{k}: {reason} ({key})");
    }
    tracing::info!(
        id = %turning.id_hex(),
        enter = config.model.turn_enter,
        leave = config.model.turn_leave,
        "turning model ready: forecasts switch to it while the mean track's curvature L/R is above model.turn_enter"
    );
    Ok(Some(Standby {
        state: TickState::new(&turning, settings)?,
        model: turning,
        rule: config.model.manoeuvre(),
    }))
}

/// The operability answers' step and output, when `[operability]` is on and names an
/// operation (a window longer than the horizon is said: it is never go).
fn start_answers(
    config: &ServeConfig,
    settings: &TickSettings,
    dt: f64,
    node: &Node<Svc>,
    names: &Names,
) -> anyhow::Result<Option<Answers>> {
    Ok(if config.operability.enabled {
        let ops = config.operability_config();
        let horizon_s = settings.horizon as f64 * dt;
        for (name, op) in &ops.operations {
            if op.window_s > horizon_s {
                tracing::warn!(
                    "operations.{name}.window_s = {} s is longer than the forecast horizon ({horizon_s} s): it is never go",
                    op.window_s
                );
            }
        }
        let step = OperabilityStep::new(ops, dt).map_err(|e| anyhow::anyhow!("{e}"))?;
        let out = ipc::stream(node, &names.operability(), Direction::Output)?.sender()?;
        (!step.config.operations.is_empty()).then(|| Answers {
            step,
            members: Members::default(),
            out,
        })
    } else {
        None
    })
}

/// The recorder thread, or none when `[recording]` is off.
fn start_recorder(
    config: &ServeConfig,
    config_text: &str,
    model: &Model,
) -> anyhow::Result<Recorder> {
    Ok(if config.recording.enabled {
        let r = &config.recording;
        Recorder::start(RecorderConfig {
            dir: r.dir.clone(),
            prefix: r.prefix.clone(),
            flush_interval: seconds("recording.flush_interval_s", r.flush_interval_s)?,
            rotate_bytes: (r.rotate_mb * 1e6) as u64,
            rotate_s: r.rotate_s,
            keep_bytes: (r.keep_mb * 1e6) as u64,
            queue: r.queue,
            block_when_full: config.clock.mode == ClockMode::Lockstep,
            metadata: recorder::recording_metadata(config_text, &config.model.dir, &model.id_hex()),
        })
        .with_context(|| format!("recording.dir = {}", r.dir.display()))?
    } else {
        Recorder::off()
    })
}

/// The keyframe writer (warm restart), or none when `[keyframe]` is off.
fn start_keyframes(
    config: &ServeConfig,
    model: &Model,
    settings: &TickSettings,
) -> anyhow::Result<Keyframes> {
    Ok(if config.keyframe.enabled {
        let path = keyframe::path_of(config);
        Keyframes::start(
            path.clone(),
            seconds("keyframe.interval_s", config.keyframe.interval_s)?,
            config.keyframe.max_age_s,
            model,
            settings,
        )
        .with_context(|| format!("keyframe.path = {}", path.display()))?
    } else {
        Keyframes::off()
    })
}

/// The Foxglove live view, when `[foxglove]` is on.
fn start_live(config: &ServeConfig, names: &Names) -> anyhow::Result<Option<LiveView>> {
    Ok(if config.foxglove.enabled {
        let view = LiveView::start(&config.foxglove, &names.prefix)?;
        tracing::info!(
            "foxglove live view on ws://{}:{}",
            config.foxglove.host,
            view.port()
        );
        Some(view)
    } else {
        None
    })
}

/// The crew's page, when `[crew]` is on.
fn start_crew(config: &ServeConfig) -> anyhow::Result<Option<CrewPage>> {
    Ok(if config.crew.enabled {
        let page = CrewPage::start(&config.crew)?;
        tracing::info!("crew page on http://{}:{}/", config.crew.host, page.port());
        Some(page)
    } else {
        None
    })
}

/// The start's log: what listens where, with which model, and what the verification can do.
fn log_start(config: &ServeConfig, model: &Model, settings: &TickSettings, names: &Names) {
    tracing::info!(
        model = %config.model.dir.display(),
        id = %model.id_hex(),
        outputs = ?model.meta.outputs,
        frame = model.meta.frame_mode.as_str(),
        members = settings.members,
        horizon = settings.horizon,
        clock = ?config.clock.mode,
        reconstruction = config.reconstruction.enabled,
        "shipcast serve: listening on {}ship_state, {}wave_field, {}wave_record and {}wave_scan",
        names.prefix,
        names.prefix,
        names.prefix,
        names.prefix
    );
    for (bit, why) in tick::standing_flags(model, settings) {
        tracing::warn!(
            "model.dir = {}: every forecast will be flagged {}: {why}",
            config.model.dir.display(),
            quality::names(bit).join(", ")
        );
    }
    if settings.verification.enabled {
        match &model.meta.envelope {
            Some(e) => tracing::info!(
                voyages = e.voyages,
                windows = e.windows,
                "live verification on: forecasts scored as they come true, adaptive σ {}, the training envelope checked",
                if settings.verification.adapt {
                    "on"
                } else {
                    "off"
                }
            ),
            None => tracing::warn!(
                "model.dir = {}: the model has no training envelope (model.json `envelope`; `shipcast envelope` measures one on its training voyages): outside_envelope is never set, the live verification and adaptive σ run",
                config.model.dir.display()
            ),
        }
    }
}

/// The stop: why, the counts, the keyframe and the recording finished; the summary, or the
/// error that stopped the daemon.
fn stop<E: std::fmt::Debug>(
    mut d: Daemon,
    result: Result<WaitSetRunResult, E>,
) -> anyhow::Result<ServeSummary> {
    let stopped_by = match result {
        Ok(_) if hangup_requested() => "SIGHUP",
        Ok(WaitSetRunResult::TerminationRequest) => "SIGTERM",
        Ok(WaitSetRunResult::Interrupt) => "SIGINT",
        Ok(_) if d.error.is_some() => "error",
        Ok(_) => "ticks",
        Err(e) => {
            tracing::error!("iceoryx2 WaitSet: {e:?}");
            "error"
        }
    }
    .to_owned();
    d.throttle.flush(true);
    let s = &d.status;
    tracing::info!(
        forecasts = s.forecasts,
        tick_failures = s.tick_failures,
        forecasts_withheld = s.forecasts_withheld,
        operability_withheld = s.operability_withheld,
        ticks_caught_up = s.ticks_caught_up,
        record_errors = d
            .recorder
            .stats
            .errors
            .load(std::sync::atomic::Ordering::Relaxed),
        record_dropped = d
            .recorder
            .stats
            .dropped
            .load(std::sync::atomic::Ordering::Relaxed),
        "counts at the stop"
    );
    tracing::info!("stopping ({stopped_by}) after {} ticks", s.ticks);
    d.notify.stopping(&stopped_by);
    let summary = ServeSummary {
        ticks: d.status.ticks,
        forecasts: d.status.forecasts,
        accepted: d.gate.ship_state.accepted
            + d.gate.wave_field.accepted
            + d.gate.wave_record.accepted
            + d.gate.wave_scan.accepted,
        rejected: d.gate.ship_state.rejected.iter().sum::<u64>()
            + d.gate.wave_field.rejected.iter().sum::<u64>()
            + d.gate.wave_record.rejected.iter().sum::<u64>()
            + d.gate.wave_scan.rejected.iter().sum::<u64>(),
        files: Vec::new(),
        stopped_by,
    };
    let error = d.error.take();
    std::mem::replace(&mut d.keyframes, Keyframes::off()).finish(&d.state, &d.model, &d.settings);
    if let Some(v) = d.live.take() {
        v.stop();
    }
    if let Some(c) = d.crew.take() {
        c.stop();
    }
    let files = d.recorder.finish();
    for f in &files {
        tracing::info!("recorded {}", f.display());
    }
    match error {
        Some(e) => Err(e),
        None => Ok(ServeSummary { files, ..summary }),
    }
}

impl Daemon {
    /// One message out: to the live view's subscribers, if any, the crew's page and the
    /// recorder.
    fn out(&mut self, item: Item) {
        if let Some(v) = &mut self.live {
            v.log(&item);
        }
        if let Some(c) = &mut self.crew {
            c.log(&item);
        }
        self.recorder.record(item);
    }

    fn housekeeping(&mut self, dead: &[&[String]]) {
        self.last_housekeeping = Instant::now();
        for name in dead.iter().flat_map(|d| d.iter()) {
            self.status.dead_nodes += 1;
            tracing::warn!(
                "iceoryx2 node {name:?} died without cleaning up: its resources are removed; a restarted publisher is picked up"
            );
        }
        self.throttle.flush(false);
        let every = self.config.log.summary_s;
        if every > 0.0 && self.last_summary.elapsed().as_secs_f64() >= every {
            self.last_summary = Instant::now();
            let s = &self.status;
            tracing::info!(
                ticks = s.ticks,
                forecasts = s.forecasts,
                late = s.late_ticks,
                p99_ms = s.tick_compute_p99 * 1e3,
                rejected = s.ship_state_rejected.iter().sum::<u64>()
                    + s.wave_field_rejected.iter().sum::<u64>()
                    + s.wave_record_rejected.iter().sum::<u64>()
                    + s.wave_scan_rejected.iter().sum::<u64>(),
                reconstructions = s.reconstructions,
                recorded = s.recorded,
                dropped = s.record_dropped,
                "running"
            );
        }
    }

    fn fail(&mut self, e: anyhow::Error) {
        tracing::error!("{e:#}");
        self.error = Some(e);
        self.done = true;
    }
}

mod inputs;
mod outputs;
