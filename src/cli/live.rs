//! The live subcommands: `serve` (the daemon), `replay` (a voyage as the ship's sensors) and
//! `watch` (a forecast subscriber), each a thin edge over [`crate::daemon`].

use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;

use crate::daemon::clients::{self, Channel, ReplayOptions, Speed};
use crate::daemon::config::{ClockMode, ServeConfig};
use crate::daemon::runtime::{self, RunLimits};
use crate::msg::{Forecast, dof_names, quality};

/// The daemon's model and ensemble on the command line (`serve` and `demo`).
#[derive(Debug, Clone, Args)]
pub struct DaemonArgs {
    /// Configuration (TOML; every key documented in config/shipcast.toml). Without it the
    /// built-in defaults: the bundled course-keeping model, 16 members, 60 s horizon.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Override [model] dir.
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Override [model] turning_dir: a turning model that forecasts while the ship turns
    /// (--model then the course-keeping one; the daemon switches by the live mean track's
    /// curvature, e.g. --model config/models/course-keeping --turning-model
    /// config/models/turning-circle).
    #[arg(long)]
    pub turning_model: Option<PathBuf>,
    /// Override [ensemble] members.
    #[arg(long)]
    pub members: Option<usize>,
    /// Override [ensemble] horizon (steps of 0.5 s).
    #[arg(long)]
    pub horizon: Option<usize>,
}

impl DaemonArgs {
    /// The same flags for a `shipcast serve` child process.
    pub fn to_args(&self) -> Vec<String> {
        let mut out = Vec::new();
        let path = |p: &PathBuf| p.display().to_string();
        for (flag, v) in [
            ("--config", self.config.as_ref().map(path)),
            ("--model", self.model.as_ref().map(path)),
            ("--turning-model", self.turning_model.as_ref().map(path)),
            ("--members", self.members.map(|n| n.to_string())),
            ("--horizon", self.horizon.map(|h| h.to_string())),
        ] {
            if let Some(v) = v {
                out.extend([flag.to_owned(), v]);
            }
        }
        out
    }
}

#[derive(Debug, Args)]
pub struct ServeArgs {
    #[command(flatten)]
    pub daemon: DaemonArgs,
    /// Override [clock] mode: live or lockstep.
    #[arg(long, value_parser = parse_clock)]
    pub clock: Option<ClockMode>,
    /// Override [services] prefix.
    #[arg(long)]
    pub prefix: Option<String>,
    /// Override [recording] dir.
    #[arg(long)]
    pub record_dir: Option<PathBuf>,
    /// Do not record.
    #[arg(long)]
    pub no_record: bool,
    /// Serve the live view for Foxglove on this port (sets [foxglove] enabled and port; 0 =
    /// any free port, logged). Open ws://127.0.0.1:PORT in Foxglove.
    #[arg(long, value_name = "PORT")]
    pub foxglove: Option<u16>,
    /// Serve the crew's page on this port (sets [crew] enabled and port; 0 = any free port,
    /// logged). Open http://127.0.0.1:PORT/ in a browser: go/no-go lights, the next quiet
    /// window, the motion and its forecast.
    #[arg(long, value_name = "PORT")]
    pub crew: Option<u16>,
    /// Stop after this many ticks (default: run until SIGTERM / Ctrl-C).
    #[arg(long)]
    pub ticks: Option<u64>,
    /// Print the effective configuration (TOML) and exit.
    #[arg(long)]
    pub print_config: bool,
}

fn parse_clock(s: &str) -> Result<ClockMode, String> {
    match s {
        "live" => Ok(ClockMode::Live),
        "lockstep" => Ok(ClockMode::Lockstep),
        _ => Err(format!("{s:?}: expected live or lockstep")),
    }
}

#[derive(Debug, Args)]
pub struct ReplayArgs {
    /// The voyage (.mcap): a simulated voyage or a recording of `shipcast serve`.
    pub voyage: PathBuf,
    /// 1 = real time, 10 = ten times faster, max = as fast as the daemon consumes (lockstep).
    #[arg(long, default_value = "1")]
    pub speed: Speed,
    /// Start at this data time (s).
    #[arg(long, default_value_t = 0.0)]
    pub from: f64,
    /// iceoryx2 service prefix (as the daemon's [services] prefix).
    #[arg(long, default_value = crate::msg::service::DEFAULT_PREFIX)]
    pub prefix: String,
    /// Wait this long (s) for the daemon to subscribe before publishing.
    #[arg(long, default_value_t = 10.0)]
    pub wait: f64,
    /// Leave a channel out: wave_field, wave_record or wave_scan (repeatable). `--without
    /// wave_field` makes a daemon with [reconstruction] enabled forecast from /wave_record (or,
    /// with source = "radar", /wave_scan) alone.
    #[arg(long, value_name = "CHANNEL")]
    pub without: Vec<Channel>,
    /// Never run more than 8 ship states ahead of the daemon's latest tick (read from its
    /// /status): with a factor, the replay goes at that factor or at the daemon's pace,
    /// whichever is slower. For a daemon on the lockstep clock that may not keep up (what
    /// `demo --speed 10` does); always on with `--speed max`.
    #[arg(long)]
    pub flow_control: bool,
    #[command(flatten)]
    pub sensors: super::sensors::NmeaArgs,
}

#[derive(Debug, Args)]
pub struct WatchArgs {
    /// Stop after this many forecasts (default: until Ctrl-C).
    #[arg(long)]
    pub count: Option<u64>,
    /// Fail if no forecast arrives for this long (s).
    #[arg(long, default_value_t = 30.0)]
    pub timeout: f64,
    /// iceoryx2 service prefix (as the daemon's [services] prefix).
    #[arg(long, default_value = crate::msg::service::DEFAULT_PREFIX)]
    pub prefix: String,
    /// Print each forecast as one JSON line (the /forecast schema) instead of a summary.
    #[arg(long)]
    pub json: bool,
}

/// The effective configuration: the file (or defaults) with the command line's overrides.
fn effective_config(a: &ServeArgs) -> Result<ServeConfig> {
    let d = &a.daemon;
    let mut c = match &d.config {
        Some(p) => ServeConfig::load(p)?,
        None => ServeConfig::default(),
    };
    if let Some(m) = &d.model {
        c.model.dir = m.clone();
    }
    if let Some(m) = &d.turning_model {
        c.model.turning_dir = Some(m.clone());
    }
    if let Some(n) = d.members {
        c.ensemble.members = n;
    }
    if let Some(h) = d.horizon {
        c.ensemble.horizon = h;
    }
    if let Some(m) = a.clock {
        c.clock.mode = m;
    }
    if let Some(p) = &a.prefix {
        c.services.prefix = p.clone();
    }
    if let Some(d) = &a.record_dir {
        c.recording.dir = d.clone();
    }
    if a.no_record {
        c.recording.enabled = false;
    }
    if let Some(port) = a.foxglove {
        c.foxglove.enabled = true;
        c.foxglove.port = port;
    }
    if let Some(port) = a.crew {
        c.crew.enabled = true;
        c.crew.port = port;
    }
    c.check()
        .map_err(|(key, reason)| anyhow::anyhow!("{key}: {reason} (from the command line)"))?;
    Ok(c)
}

pub fn serve(a: ServeArgs) -> Result<()> {
    let config = effective_config(&a)?;
    let text = toml::to_string(&config).context("writing the effective configuration")?;
    if a.print_config {
        print!("{text}");
        return Ok(());
    }
    let summary = runtime::serve(config, text, RunLimits { ticks: a.ticks })?;
    tracing::info!(
        ticks = summary.ticks,
        forecasts = summary.forecasts,
        accepted = summary.accepted,
        rejected = summary.rejected,
        "stopped by {}",
        summary.stopped_by
    );
    Ok(())
}

pub fn replay(a: ReplayArgs) -> Result<()> {
    let mut sensors = match a.sensors.nmea {
        Some(to) => {
            let t0 = crate::voyage::Voyage::read(&a.voyage)?
                .ship_states
                .iter()
                .find(|s| s.t >= a.from)
                .map_or(a.from, |s| s.t);
            Some(super::sensors::UdpSensors::new(&a.sensors, to, t0)?)
        }
        None => None,
    };
    let s = clients::replay_to(
        &a.voyage,
        &ReplayOptions {
            prefix: a.prefix,
            speed: a.speed,
            from: a.from,
            wait_for_subscriber: clients::seconds_arg("--wait", a.wait.max(0.0))
                .map_err(anyhow::Error::msg)?,
            node_name: "shipcast-replay".to_owned(),
            without: a.without,
            flow_control: a.flow_control,
        },
        sensors
            .as_mut()
            .map(|s| s as &mut dyn clients::ShipStateSink),
    )?;
    if let Some(s) = &sensors {
        tracing::info!(
            datagrams = s.datagrams,
            "the ship states went as sensor datagrams"
        );
    }
    tracing::info!(
        ship_states = s.ship_states,
        wave_fields = s.wave_fields,
        wave_records = s.wave_records,
        wave_scans = s.wave_scans,
        held_back_s = s.held_back_s,
        "replayed {} from t = {} s to {} s{}",
        a.voyage.display(),
        s.span.0,
        s.span.1,
        if s.interrupted { " (interrupted)" } else { "" }
    );
    Ok(())
}

/// One line per forecast: time, flags, and the next minute of heave, roll and pitch (mean ±2σ
/// at 10 s steps).
pub fn forecast_line(f: &Forecast) -> String {
    let names = dof_names(f.outputs);
    let mut line = format!("t {:8.1} s", f.t);
    for (d, scale, unit) in [(2, 1.0, "m"), (3, 57.29578, "°"), (4, 57.29578, "°")] {
        line.push_str(&format!(
            " | {} now {:+.2}{unit}",
            names[d],
            f.nowcast_mean[d] * scale
        ));
        let step = (10.0 / f.dt).round().max(1.0) as usize;
        for h in (step..=f.horizon as usize).step_by(step).take(6) {
            line.push_str(&format!(
                " {:+.2}±{:.2}",
                f.mean[d][h - 1] * scale,
                2.0 * f.std[d][h - 1] * scale
            ));
        }
    }
    let q = quality::names(f.quality);
    if !q.is_empty() {
        line.push_str(&format!(" [{}]", q.join(",")));
    }
    line
}

pub fn watch(a: WatchArgs) -> Result<()> {
    let mut out = std::io::stdout().lock();
    let json = a.json;
    let s = clients::watch(
        &a.prefix,
        "shipcast-watch",
        a.count,
        clients::seconds_arg("--timeout", a.timeout.max(0.1)).map_err(anyhow::Error::msg)?,
        |f| {
            let line = if json {
                serde_json::to_string(&crate::msg::ForecastJson::from(f)).unwrap_or_default()
            } else {
                forecast_line(f)
            };
            let _ = writeln!(out, "{line}");
        },
    )?;
    tracing::info!(
        forecasts = s.forecasts.len(),
        statuses = s.statuses,
        "watch done"
    );
    Ok(())
}

pub fn bench_tick(
    members: &[usize],
    horizons: &[usize],
    ticks: usize,
    warmup_voyages: &[PathBuf],
) -> Result<()> {
    for v in warmup_voyages {
        let data = crate::train::dataset::load_voyage(v)?;
        let dir = crate::daemon::config::bundled_model(data.scenario.as_deref().unwrap_or(""));
        let model = crate::model::dir::load(&dir)?;
        let dt = model.meta.estimated_frame.dt;
        for start in [40, 120, 240] {
            let n = crate::bench::warmup_ticks(&model, &data, start, 0.01)?;
            println!(
                "warm-up of {} on {} from t = {} s: {}",
                dir.display(),
                v.display(),
                start as f64 * dt,
                n.map_or_else(
                    || "never within 1 % of σ".to_owned(),
                    |n| format!("{n} ticks ({} s) to within 1 % of σ", n as f64 * dt)
                )
            );
        }
    }
    let b = crate::bench::run(members, horizons, ticks.max(1))?;
    println!(
        "tick compute, 3×250 LSTM, 27 probes, {} threads; machine sgemm (1024³) {:.1} GFLOP/s",
        b.threads, b.sgemm_gflops
    );
    println!(
        "{:>4} {:>4} {:<16} {:>9} {:>9} {:>9} {:>9} {:>8} {:>10} {:>12} {:>16}",
        "N",
        "H",
        "frame",
        "p50 ms",
        "p99 ms",
        "GFLOP",
        "GFLOP/s",
        "% sgemm",
        "p99/0.5 s",
        "waves ms (%)",
        "verification (%)"
    );
    for c in &b.cells {
        println!(
            "{:>4} {:>4} {:<16} {:>9.1} {:>9.1} {:>9.2} {:>9.1} {:>7.0}% {:>9.0}% {:>6.1} ({:.0}%) {:>8.3} ({:.1}%)",
            c.members,
            c.horizon,
            c.frame,
            c.p50_ms,
            c.p99_ms,
            c.gflop,
            c.gflops,
            100.0 * c.gflops / b.sgemm_gflops,
            100.0 * c.budget_share,
            c.sampling_ms,
            100.0 * c.sampling_share,
            c.verification_ms,
            100.0 * c.verification_share
        );
    }
    for c in &b.closed {
        println!(
            "closed loop N {:>3} H {:>3} layer 1 {:<10}: p50 {:7.1} ms, p99 {:7.1} ms, {:.2} GFLOP, {:.1} GFLOP/s, p99 {:.0}% of 0.5 s",
            c.members,
            c.horizon,
            if c.per_member { "per member" } else { "shared" },
            c.p50_ms,
            c.p99_ms,
            c.gflop,
            c.gflops,
            100.0 * c.budget_share
        );
    }
    for c in &b.splits {
        println!(
            "rollout alone N {:>3} H {:>3}, cores split {:<5}: p50 {:7.1} ms ({} runs)",
            c.members, c.horizon, c.split, c.p50_ms, c.runs
        );
    }
    println!(
        "reconstruction per update ([reconstruction] defaults, one sensor moving at 20 kn, SS7; own thread):"
    );
    for r in &b.reconstruction {
        println!(
            "  window {:3.0} s at {:.0} Hz: {:3} components, p50 {:.2} ms, p99 {:.2} ms = {:.2} % of the 0.5 s tick ({} updates)",
            r.window_s,
            1.0 / r.sample_dt_s,
            r.components,
            r.p50_ms,
            r.p99_ms,
            100.0 * r.budget_share,
            r.runs
        );
    }
    // The radar inversion at the daemon's defaults (issue 16's budget: one update per rotation
    // on at most one core).
    let feed = crate::daemon::radar_feed::RadarFeedConfig::default();
    let radar = crate::bench::radar(
        &crate::waves::radar::RadarConfig::default(),
        &feed,
        (ticks / 4).clamp(3, 20),
    )?;
    println!(
        "radar inversion per update ([reconstruction.radar] defaults, default radar: {} rays × {} cells a sweep, SS7, 20 kn; own thread): window {:.0} s, {} components from {} observations, p50 {:.0} ms, p99 {:.0} ms = {:.0} % of the {:.0} s update period ({} updates)",
        radar.rays_per_sweep,
        radar.cells_per_sweep / radar.rays_per_sweep.max(1),
        radar.window_s,
        radar.components,
        radar.samples_used,
        radar.p50_ms,
        radar.p99_ms,
        100.0 * radar.budget_share,
        radar.every_s,
        radar.runs
    );
    println!("{}", serde_json::json!({ "radar": radar }));
    // The operability step at the daemon's defaults (issue 17's target: ≤ 5 % of the tick).
    let d = crate::daemon::config::ServeConfig::default().ensemble;
    let o = crate::horizon::operability::bench(d.members, d.horizon, ticks.max(1))?;
    println!(
        "operability step (default operations: {}) after each closed-loop tick N {} H {}: p50 {:.2} ms, p99 {:.2} ms = {:.2} % of the 0.5 s tick; {:.2} % of the tick's own p50 ({:.1} ms)",
        o.operations,
        o.members,
        o.horizon,
        o.p50_ms,
        o.p99_ms,
        100.0 * o.budget_share,
        100.0 * o.tick_share,
        o.tick_p50_ms
    );
    println!("{}", serde_json::json!({ "operability": o }));
    // Last: scripts/peers/compare.py reads the last JSON line.
    println!("{}", serde_json::to_string(&b)?);
    Ok(())
}
