//! `shipcast serve`'s configuration: one TOML file (`config/shipcast.toml`), every key with
//! its unit and default, unknown keys refused, and a check at start-up whose errors name the
//! key ("ensemble.members: 0 is not in 1..=4096").

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::gate::Plausibility;
use super::tick::{HorizonFrame, TickSettings};
use shipcast_core::model::ensemble::RolloutMasks;
use shipcast_core::operability::{OperabilityConfig, Operation};

mod check;
mod reconstruction;
pub use reconstruction::{ReconstructionSection, ReconstructionSource};

/// The whole file. Every section and key may be left out (the default is used).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ServeConfig {
    pub model: ModelSection,
    pub ensemble: EnsembleSection,
    pub inputs: InputsSection,
    pub clock: ClockSection,
    /// `[shed]`: keeping the deadline under load (live clock).
    pub shed: super::shed::ShedSection,
    pub services: ServicesSection,
    pub recording: RecordingSection,
    pub keyframe: KeyframeSection,
    pub log: LogSection,
    pub foxglove: FoxgloveConfig,
    /// `[crew]`: the crew's page over HTTP (`docs/crew.md`).
    pub crew: super::crew_view::CrewSettings,
    pub reconstruction: ReconstructionSection,
    pub operability: OperabilitySection,
    /// `[verification]`: the live verification, the adaptive σ and the envelope check
    /// (`docs/verification.md`).
    pub verification: super::verify::VerifySettings,
    /// `[points]`: named points, body offsets from the CG (m; x forward, y to port, z up).
    /// Absent: the defaults of `config/operability.toml` (helideck, crane tip, davit, bridge).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub points: Option<BTreeMap<String, [f64; 3]>>,
    /// `[operations.<name>]`: `point`, `window_s`, `probability`, `limits` (as in
    /// `config/operability.toml`, whose defaults with their sources stand when absent).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub operations: Option<BTreeMap<String, Operation>>,
}

/// `[operability]`: the `/operability` answers to every forecast (`docs/operability.md`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OperabilitySection {
    /// Publish and record `/operability` with every forecast. Default true.
    pub enabled: bool,
    /// Span of the local polynomial fit that gives the points' velocities and accelerations
    /// (s, 1..=30). Absent: `config/operability.toml`'s.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub derivative_window_s: Option<f64>,
}

impl Default for OperabilitySection {
    fn default() -> Self {
        Self {
            enabled: true,
            derivative_window_s: None,
        }
    }
}

/// `[model]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ModelSection {
    /// Model directory (`model.json` + `weights.safetensors`). Default
    /// `config/models/course-keeping`, the bundled course-keeping model.
    pub dir: PathBuf,
    /// A turning model beside `dir` (a course-keeping one): the daemon forecasts with it while
    /// the ship turns and with `dir` otherwise, by the curvature of the live mean track
    /// ([`tick::Manoeuvre`](crate::tick::Manoeuvre)); both step every tick, so the one
    /// taken over is warm. Default none: `dir` alone, whatever the ship does.
    pub turning_dir: Option<PathBuf>,
    /// The live mean track's curvature in ship lengths (L/R = |r| L / U) above which the ship
    /// is turning. Default 0.25: measured over 150 drawn voyages of each (`python3
    /// scripts/verification/turn_rate.py`), the course keeping's L/R has q99 0.18 and the
    /// turning circles' q5 0.29 (median 0.60).
    pub turn_enter: f64,
    /// ... below which it is course keeping again (hysteresis). Default 0.15.
    pub turn_leave: f64,
    /// The ship's length L for the curvature (m). Default 142, the DTMB 5415's LPP.
    pub ship_length_m: f64,
}

impl Default for ModelSection {
    fn default() -> Self {
        Self {
            dir: PathBuf::from(BUNDLED_COURSE_KEEPING),
            turning_dir: None,
            turn_enter: 0.25,
            turn_leave: 0.15,
            ship_length_m: 142.0,
        }
    }
}

impl ModelSection {
    /// The manoeuvre rule of `turn_enter`, `turn_leave` and `ship_length_m`.
    pub fn manoeuvre(&self) -> crate::tick::Manoeuvre {
        crate::tick::Manoeuvre {
            enter: self.turn_enter,
            leave: self.turn_leave,
            length_m: self.ship_length_m,
        }
    }
}

/// The bundled course-keeping model (relative to the checkout or the install's working
/// directory): the daemon's default.
pub const BUNDLED_COURSE_KEEPING: &str = "config/models/course-keeping";
/// The bundled turning-circle model.
pub const BUNDLED_TURNING_CIRCLE: &str = "config/models/turning-circle";

/// The bundled model that goes with a scenario (or a voyage's scenario name): the
/// turning-circle model for a turning scenario (`turning-circle`, `turning-circle-radar`, …),
/// the course-keeping model for every other.
pub fn bundled_model(scenario: &str) -> PathBuf {
    PathBuf::from(if scenario.starts_with("turning") {
        BUNDLED_TURNING_CIRCLE
    } else {
        BUNDLED_COURSE_KEEPING
    })
}

/// `[ensemble]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EnsembleSection {
    /// MC-dropout members N (count, 1..=4096). Default 16: the largest N whose p99 tick
    /// compute (H = 120, closed loop) stays within 20 % of the 0.5 s tick on 2 AVX2 cores
    /// (`shipcast bench tick`; README, "Performance").
    pub members: usize,
    /// Forecast horizon H (steps of the model's 0.5 s, 0..=256). Default 120 (60 s).
    pub horizon: usize,
    /// Seed of the members' dropout masks. Default 0.
    pub seed: u64,
    /// MC dropout on (true) or the deterministic network (false). Default true.
    pub monte_carlo: bool,
    /// Warm-up after a start (s of data time): forecasts are flagged `warming_up` until the
    /// LSTM state has forgotten its initial zeros. Default 90: the bundled course-keeping
    /// model takes 47–87 s to agree with a warm state to 1 % of σ, the turning-circle model
    /// 102–146 s (set 150 for it); `shipcast bench tick --warmup-voyages` measures it.
    pub warmup_s: f64,
    /// The probes' path over the horizon: `mean_motion` (the live mean motion moved on, one
    /// path), `closed_loop` (each member along its own predicted track) or `closed_loop_mean`
    /// (one track from the ensemble mean); docs/horizon.md. Default `closed_loop`: it
    /// reaches the skill of the voyage's true future track as frame, and its per-member
    /// tracks carry the track's uncertainty into the spread.
    pub frame: HorizonFrame,
    /// The members' dropout masks over the horizon: `held` (each member keeps its first masks:
    /// one thinned network, a coherent trajectory whose velocities and accelerations mean
    /// something) or `per_step` (new masks every step, as in training). Default `held`.
    pub rollout_masks: RolloutMasks,
}

impl Default for EnsembleSection {
    fn default() -> Self {
        Self {
            members: 16,
            horizon: 120,
            seed: 0,
            monte_carlo: true,
            warmup_s: 90.0,
            frame: HorizonFrame::ClosedLoop,
            rollout_masks: RolloutMasks::Held,
        }
    }
}

/// `[inputs]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct InputsSection {
    /// A ship state older than this makes forecasts `stale_ship_state` (s of data time).
    /// Default 0.75 (1.5 periods of a 2 Hz ship state).
    pub ship_state_max_age_s: f64,
    /// A wave field in effect for longer than this makes forecasts `stale_wave_field` (s);
    /// 0 disables (a phase-resolved field stays valid). Default 0.
    pub wave_field_max_age_s: f64,
    /// A ship state further than this from the latest one (or a wave field in effect from
    /// further ahead) is a `time_outlier` (s). Default 10.
    pub max_time_jump_s: f64,
    /// Plausibility: a ship state whose position moved further since the latest one than
    /// this speed over the time between, plus `position_slack_m`, is `implausible` (m/s).
    /// Default 25 (49 kn).
    pub max_speed_mps: f64,
    /// Position noise allowed on top of `max_speed_mps` (m). Default 10.
    pub position_slack_m: f64,
    /// Plausibility of the heading: fastest turn (°/s). Default 10.
    pub max_yaw_rate_dps: f64,
    /// Heading noise allowed on top of `max_yaw_rate_dps` (°). Default 5.
    pub yaw_slack_deg: f64,
    /// A ship state further ahead than this of the latest one (live: of the daemon's clock)
    /// is held until the next state confirms it; one continuing from the latest accepted
    /// state instead discards it (`time_outlier`) (s). Default 2.
    pub max_ahead_s: f64,
    /// Implausible states in a row, consistent with one another, after which the daemon
    /// follows them as a new time line (a GNSS reset, a re-datum). Default 4.
    pub jump_confirm_states: u32,
}

impl Default for InputsSection {
    fn default() -> Self {
        let p = Plausibility::default();
        Self {
            ship_state_max_age_s: 0.75,
            wave_field_max_age_s: 0.0,
            max_time_jump_s: 10.0,
            max_speed_mps: p.max_speed,
            position_slack_m: p.position_slack,
            max_yaw_rate_dps: p.max_yaw_rate.to_degrees(),
            yaw_slack_deg: p.yaw_slack.to_degrees(),
            max_ahead_s: p.max_ahead,
            jump_confirm_states: p.confirm_after,
        }
    }
}

impl InputsSection {
    /// The gate's plausibility bounds, in its units.
    pub fn plausibility(&self) -> Plausibility {
        Plausibility {
            max_speed: self.max_speed_mps,
            max_yaw_rate: self.max_yaw_rate_dps.to_radians(),
            position_slack: self.position_slack_m,
            yaw_slack: self.yaw_slack_deg.to_radians(),
            max_ahead: self.max_ahead_s,
            confirm_after: self.jump_confirm_states,
        }
    }
}

/// How ticks are paced.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ClockMode {
    /// Ticks follow the wall clock: a tick is due when its ship state arrives or, if it does
    /// not, when the data clock (the latest ship state's time plus the wall time since) passes
    /// it by `clock.live_latency_s`; then the pose is dead reckoned and the forecast flagged.
    Live,
    /// Ticks follow data time only: one per tick period of arriving ship states, however fast
    /// they come (replay at any speed gives the same forecasts).
    Lockstep,
}

/// `[clock]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ClockSection {
    /// `live` or `lockstep`. Default `live`.
    pub mode: ClockMode,
    /// Live mode: how long past a tick's time to wait for its ship state (s). Default 0.1.
    pub live_latency_s: f64,
}

impl Default for ClockSection {
    fn default() -> Self {
        Self {
            mode: ClockMode::Live,
            live_latency_s: 0.1,
        }
    }
}

/// `[services]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ServicesSection {
    /// Prefix of the iceoryx2 service names (`<prefix>ship_state`, `wave_field`, `forecast`,
    /// `status`). Default `shipcast/`.
    pub prefix: String,
    /// Node name of the daemon in iceoryx2 (`iox2 node list`). Default `shipcast-serve`.
    pub node_name: String,
}

impl Default for ServicesSection {
    fn default() -> Self {
        Self {
            prefix: shipcast_msg::service::DEFAULT_PREFIX.to_owned(),
            node_name: "shipcast-serve".to_owned(),
        }
    }
}

/// `[recording]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RecordingSection {
    /// Record inputs, forecasts and status to MCAP. Default true.
    pub enabled: bool,
    /// Directory of the recordings (created if missing). Default `recordings`.
    pub dir: PathBuf,
    /// File name prefix: `<prefix>-<UTC start>-<index>.mcap`. Default `shipcast`.
    pub prefix: String,
    /// Completed chunks are flushed to disk at least this often (s, wall clock), so a crash
    /// loses at most this much. Default 1.
    pub flush_interval_s: f64,
    /// Start a new file past this size (MB, 10^6 bytes). Default 1000.
    pub rotate_mb: f64,
    /// Start a new file past this much data time (s). Default 3600.
    pub rotate_s: f64,
    /// Disk space for finished recordings in `dir` (MB, 10^6 bytes): each time a file opens,
    /// the oldest recordings of this prefix are deleted until the rest fit (the file being
    /// written, at most `rotate_mb`, comes on top). 0 keeps everything. At least `rotate_mb`
    /// when set. Default 10000 (10 GB: about four days at the defaults, `deploy/README.md`).
    pub keep_mb: f64,
    /// Messages the recorder's queue holds; when full, live mode drops (and counts) and
    /// lockstep mode waits. Default 1024.
    pub queue: usize,
}

impl Default for RecordingSection {
    fn default() -> Self {
        Self {
            enabled: true,
            dir: PathBuf::from("recordings"),
            prefix: "shipcast".to_owned(),
            flush_interval_s: 1.0,
            rotate_mb: 1000.0,
            rotate_s: 3600.0,
            keep_mb: 10_000.0,
            queue: 1024,
        }
    }
}

/// `[keyframe]`: the tick's state saved so that a restarted daemon resumes warm
/// (`daemon::keyframe`, docs/serve.md "Warm restart").
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct KeyframeSection {
    /// Write keyframes and resume from one at start. Default true.
    pub enabled: bool,
    /// The keyframe file; empty = `<recording.dir>/<recording.prefix>.keyframe`. Default empty.
    pub path: PathBuf,
    /// A keyframe is written at least this often (s, wall clock), and at the stop. Default 2.
    pub interval_s: f64,
    /// A keyframe is resumed only if written at most this long ago (s, wall clock) and if the
    /// first tick after the restart is at most this much data time after its tick. Default 10.
    pub max_age_s: f64,
}

impl Default for KeyframeSection {
    fn default() -> Self {
        Self {
            enabled: true,
            path: PathBuf::new(),
            interval_s: 2.0,
            max_age_s: 10.0,
        }
    }
}

/// `[log]`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LogSection {
    /// The same warning (e.g. a rejection reason) is logged at most once per this many seconds
    /// of wall time, with the count of those suppressed. Default 10.
    pub throttle_s: f64,
    /// A summary line at INFO every this many seconds of wall time (0 = never). Default 60.
    pub summary_s: f64,
}

impl Default for LogSection {
    fn default() -> Self {
        Self {
            throttle_s: 10.0,
            summary_s: 60.0,
        }
    }
}

/// `[foxglove]`: the live view over the Foxglove WebSocket protocol (`daemon::foxglove`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FoxgloveConfig {
    /// Serve the live view. Default false.
    pub enabled: bool,
    /// Address to listen on. Default "127.0.0.1" (this machine only; "0.0.0.0" for the
    /// ship's network).
    pub host: String,
    /// TCP port; 0 picks a free one (logged). Default 8765, Foxglove's default.
    pub port: u16,
}

impl Default for FoxgloveConfig {
    fn default() -> Self {
        Self {
            enabled: false,
            host: "127.0.0.1".to_owned(),
            port: 8765,
        }
    }
}

/// A configuration error, naming the file and key.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    #[error("reading {path}: {source}")]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}: {message}")]
    Parse { path: PathBuf, message: String },
    #[error("{path}: {key}: {reason}")]
    Invalid {
        path: PathBuf,
        key: &'static str,
        reason: String,
    },
    /// `[points]`, `[operations.<name>]` or `[operability]` (the error names the key:
    /// `operations.helicopter_landing.window_s: 0 s is not positive`).
    #[error("{path}: {source}")]
    Operability {
        path: PathBuf,
        source: shipcast_core::operability::ConfigError,
    },
}

impl ServeConfig {
    /// Reads and checks a configuration file.
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        Self::parse(&text, path)
    }

    /// Parses and checks TOML text; `path` labels errors.
    pub fn parse(text: &str, path: &Path) -> Result<Self, ConfigError> {
        let cfg: Self = toml::from_str(text).map_err(|e| ConfigError::Parse {
            path: path.to_path_buf(),
            message: e.to_string().trim_end().to_owned(),
        })?;
        cfg.check().map_err(|(key, reason)| ConfigError::Invalid {
            path: path.to_path_buf(),
            key,
            reason,
        })?;
        // The windows against the horizon are checked when the model (its dt) is known.
        cfg.operability_config()
            .check(f64::INFINITY)
            .map_err(|mut source| {
                if source.key == "derivative_window_s" {
                    source.key = "operability.derivative_window_s".into();
                }
                ConfigError::Operability {
                    path: path.to_path_buf(),
                    source,
                }
            })?;
        Ok(cfg)
    }

    /// The operations in effect: `[points]`, `[operations.*]` and
    /// `operability.derivative_window_s` where given, else `config/operability.toml`'s (each
    /// table replaces its default as a whole).
    pub fn operability_config(&self) -> OperabilityConfig {
        let d = OperabilityConfig::defaults();
        OperabilityConfig {
            points: self.points.clone().unwrap_or(d.points),
            operations: self.operations.clone().unwrap_or(d.operations),
            derivative_window_s: self
                .operability
                .derivative_window_s
                .unwrap_or(d.derivative_window_s),
        }
    }

    /// The tick's settings for a model of sample period `dt` (s).
    pub fn tick_settings(&self, dt: f64) -> TickSettings {
        let e = &self.ensemble;
        TickSettings {
            members: e.members,
            horizon: e.horizon,
            seed: e.seed,
            monte_carlo: e.monte_carlo,
            warmup_ticks: (e.warmup_s / dt).ceil() as u64,
            ship_state_max_age: self.inputs.ship_state_max_age_s,
            wave_field_max_age: self.inputs.wave_field_max_age_s,
            frame: e.frame,
            rollout_masks: e.rollout_masks,
            verification: self.verification.clone(),
        }
    }
}

#[cfg(test)]
mod tests;
