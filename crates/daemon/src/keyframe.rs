//! Keyframes: the tick's state on disk, so that a restarted daemon resumes warm.
//!
//! Every `keyframe.interval_s` (wall clock) after a tick, and once more at the stop, the daemon
//! hands a copy of its [`TickState`] (the LSTM states, the members' dropout generators, the
//! ship's recent track that places the frame, the tick and forecast counters) to a writer
//! thread, which writes it atomically: a temporary file beside the target, `fsync`, `rename`,
//! `fsync` of the directory. A `kill -9` or a power cut at any instant leaves the previous
//! keyframe or the new one, never half of one.
//!
//! At start the daemon reads the keyframe and refuses it — one log line naming why, then a cold
//! start; never a panic — if it is missing, not a keyframe, truncated, corrupt (its SHA-256
//! does not match), of another model (id), of other ensemble settings (members, seed,
//! horizon, Monte Carlo), inconsistent with the model (the state's sizes), or older than
//! `keyframe.max_age_s` (wall clock). A keyframe that passes is held until the first tick and
//! taken into use there only if that tick continues its time line: later than the keyframe's
//! tick by at most `keyframe.max_age_s` of data time ([`Keyframe::continues_at`]). Then the
//! daemon resumes warm: no warm-up flag (the tick count goes on), the forecast numbering goes
//! on, and the dropout masks are the ones the uninterrupted daemon would have drawn. A lockstep
//! replay resumed from the tick after the keyframe's therefore gives forecasts equal, bit for
//! bit, to an uninterrupted run's (`tests/reliability/`); in live mode the ticks between the
//! keyframe and the restart are not stepped (their inputs are gone), so the state is that many
//! ticks old.
//!
//! File format: one ASCII header line `shipcast-keyframe <version> <body bytes> <SHA-256 of the
//! body, hex>` then the body, the [`Keyframe`] as JSON (floats round-trip exactly).

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{self, SyncSender, TrySendError};
use std::thread::JoinHandle;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use super::tick::{Model, TickSettings, TickState};
use shipcast_msg::WaveFieldJson;

/// The header's first word.
pub const MAGIC: &str = "shipcast-keyframe";
/// The format version this build writes and reads.
pub const VERSION: u32 = 1;
/// Largest keyframe read (bytes): far above any ensemble's state (4096 members of a 3 × 250
/// LSTM are ≈ 100 MB of JSON).
const MAX_BYTES: u64 = 1 << 30;

/// What a keyframe holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Keyframe {
    /// The model's identity ([`Model::id_hex`]).
    pub model_id: String,
    /// The ensemble settings the state was stepped with.
    pub members: usize,
    pub horizon: usize,
    pub seed: u64,
    pub monte_carlo: bool,
    /// Data time of the tick after which the state was taken (s).
    pub t: f64,
    /// Wall clock when it was taken (s since the UNIX epoch).
    pub written_unix_s: f64,
    pub state: TickState,
    /// The received wave field in effect at the tick (none with `[reconstruction]`, whose
    /// fields are made again from the records): a restarted daemon forecasts with it until a
    /// new one arrives, as the uninterrupted one would (a field source that publishes rarely
    /// does not send its latest field again to a restarted subscriber).
    #[serde(default)]
    pub field: Option<WaveFieldJson>,
}

/// Why a keyframe is not used (a cold start follows).
#[derive(Debug, Clone, PartialEq)]
pub enum Refusal {
    /// No file at the path (the first start).
    Missing,
    /// The file could not be read.
    Unreadable(String),
    /// Not a keyframe of this format: no header, another magic or version.
    NotAKeyframe(String),
    /// Shorter (or longer) than its header says.
    Truncated { have: usize, want: usize },
    /// The body's SHA-256 differs from the header's.
    Corrupt,
    /// The body is not a keyframe (JSON error) or its state does not fit the model.
    Malformed(String),
    /// Of another model.
    OtherModel { keyframe: String, model: String },
    /// Of other ensemble settings (the key and both values).
    OtherSettings(String),
    /// Older than `keyframe.max_age_s` (wall clock), or written in the future.
    Stale { age_s: f64, max_age_s: f64 },
    /// The first tick after the restart does not continue the keyframe's time line.
    OtherTimeLine { keyframe_t: f64, tick_t: f64 },
}

impl std::fmt::Display for Refusal {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Refusal::Missing => write!(f, "missing (no keyframe yet)"),
            Refusal::Unreadable(e) => write!(f, "unreadable: {e}"),
            Refusal::NotAKeyframe(e) => write!(f, "not a keyframe: {e}"),
            Refusal::Truncated { have, want } => {
                write!(f, "truncated: {have} bytes of body, the header says {want}")
            }
            Refusal::Corrupt => write!(f, "corrupt: the body's SHA-256 does not match the header"),
            Refusal::Malformed(e) => write!(f, "malformed: {e}"),
            Refusal::OtherModel { keyframe, model } => {
                write!(f, "of another model (id {keyframe}, this model is {model})")
            }
            Refusal::OtherSettings(e) => write!(f, "of other ensemble settings: {e}"),
            Refusal::Stale { age_s, max_age_s } => write!(
                f,
                "stale: written {age_s:.1} s ago (wall clock), keyframe.max_age_s = {max_age_s} s"
            ),
            Refusal::OtherTimeLine { keyframe_t, tick_t } => write!(
                f,
                "another time line: the keyframe is of t = {keyframe_t} s, the first tick is t = {tick_t} s"
            ),
        }
    }
}

/// Seconds since the UNIX epoch now.
pub fn unix_now() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64())
}

impl Keyframe {
    /// The keyframe of `state` and the field in effect after the tick at data time `t`.
    pub fn of(
        model: &Model,
        settings: &TickSettings,
        t: f64,
        state: TickState,
        field: Option<WaveFieldJson>,
    ) -> Self {
        Self {
            model_id: model.id_hex(),
            members: settings.members,
            horizon: settings.horizon,
            seed: settings.seed,
            monte_carlo: settings.monte_carlo,
            t,
            written_unix_s: unix_now(),
            state,
            field,
        }
    }

    /// The file's bytes: header line and JSON body.
    pub fn encode(&self) -> Vec<u8> {
        let body = serde_json::to_vec(self).expect("a keyframe serialises (no maps, no NaN keys)");
        let sum = hex(&Sha256::digest(&body));
        let mut out = format!("{MAGIC} {VERSION} {} {sum}\n", body.len()).into_bytes();
        out.extend_from_slice(&body);
        out
    }

    /// Parses a keyframe file's bytes; checks the header, the length and the checksum.
    pub fn decode(bytes: &[u8]) -> Result<Self, Refusal> {
        let nl = bytes
            .iter()
            .take(200)
            .position(|&b| b == b'\n')
            .ok_or_else(|| Refusal::NotAKeyframe("no header line".to_owned()))?;
        let header = std::str::from_utf8(&bytes[..nl])
            .map_err(|_| Refusal::NotAKeyframe("the header is not text".to_owned()))?;
        let words: Vec<&str> = header.split(' ').collect();
        let [magic, version, len, sum] = words[..] else {
            return Err(Refusal::NotAKeyframe(format!("header {header:?}")));
        };
        if magic != MAGIC {
            return Err(Refusal::NotAKeyframe(format!("header {header:?}")));
        }
        if version != VERSION.to_string() {
            return Err(Refusal::NotAKeyframe(format!(
                "format version {version}, this build reads {VERSION}"
            )));
        }
        let want: usize = len
            .parse()
            .map_err(|_| Refusal::NotAKeyframe(format!("body length {len:?}")))?;
        let body = &bytes[nl + 1..];
        if body.len() != want {
            return Err(Refusal::Truncated {
                have: body.len(),
                want,
            });
        }
        if hex(&Sha256::digest(body)) != sum {
            return Err(Refusal::Corrupt);
        }
        serde_json::from_slice(body).map_err(|e| Refusal::Malformed(e.to_string()))
    }

    /// Whether this keyframe may be resumed by `model` with `settings`, `now_unix_s` being the
    /// wall clock: the refusal names why not.
    pub fn fits(
        &self,
        model: &Model,
        settings: &TickSettings,
        max_age_s: f64,
        now_unix_s: f64,
    ) -> Result<(), Refusal> {
        if self.model_id != model.id_hex() {
            return Err(Refusal::OtherModel {
                keyframe: self.model_id.clone(),
                model: model.id_hex(),
            });
        }
        let differs = |key: &str, k: String, s: String| {
            Err(Refusal::OtherSettings(format!(
                "ensemble.{key} = {k} in the keyframe, {s} now"
            )))
        };
        if self.members != settings.members {
            return differs(
                "members",
                self.members.to_string(),
                settings.members.to_string(),
            );
        }
        if self.seed != settings.seed {
            return differs("seed", self.seed.to_string(), settings.seed.to_string());
        }
        if self.horizon != settings.horizon {
            return differs(
                "horizon",
                self.horizon.to_string(),
                settings.horizon.to_string(),
            );
        }
        if self.monte_carlo != settings.monte_carlo {
            return differs(
                "monte_carlo",
                self.monte_carlo.to_string(),
                settings.monte_carlo.to_string(),
            );
        }
        let age_s = now_unix_s - self.written_unix_s;
        // A second of clock disagreement is tolerated; a keyframe from further in the future
        // (a clock set back) is as unknown as a stale one.
        if !(-1.0..=max_age_s).contains(&age_s) {
            return Err(Refusal::Stale { age_s, max_age_s });
        }
        let e = &self.state.ensemble;
        if e.members != settings.members {
            return Err(Refusal::Malformed(format!(
                "the state has {} members, the keyframe says {}",
                e.members, settings.members
            )));
        }
        e.check(&model.meta.spec)
            .map_err(|e| Refusal::Malformed(e.to_string()))?;
        if !self.t.is_finite() {
            return Err(Refusal::Malformed(format!("tick time {}", self.t)));
        }
        let track_ok = self.state.track.iter().all(|s| {
            s.t.is_finite()
                && s.t <= self.t
                && s.pose.x.is_finite()
                && s.pose.y.is_finite()
                && s.pose.yaw.is_finite()
        }) && self
            .state
            .track
            .iter()
            .zip(self.state.track.iter().skip(1))
            .all(|(a, b)| a.t < b.t);
        if !track_ok {
            return Err(Refusal::Malformed(
                "the ship track is not finite, ascending and before the tick".to_owned(),
            ));
        }
        let finite = |v: &[Vec<f32>]| v.iter().flatten().all(|x| x.is_finite());
        if !finite(&e.h) || !finite(&e.c) {
            return Err(Refusal::Malformed(
                "the LSTM state is not finite".to_owned(),
            ));
        }
        if let Some(f) = &self.field {
            // The gate's check of a received field (physical bounds).
            f.validate()
                .map_err(|e| Refusal::Malformed(format!("wave field: {e}")))?;
        }
        Ok(())
    }

    /// Whether a first tick at data time `t` continues this keyframe's time line: after its
    /// tick, by at most `max_age_s`.
    pub fn continues_at(&self, t: f64, max_age_s: f64) -> Result<(), Refusal> {
        if t > self.t + 1e-9 && t <= self.t + max_age_s + 1e-9 {
            Ok(())
        } else {
            Err(Refusal::OtherTimeLine {
                keyframe_t: self.t,
                tick_t: t,
            })
        }
    }
}

fn hex(b: &[u8]) -> String {
    b.iter().map(|b| format!("{b:02x}")).collect()
}

/// Reads the keyframe at `path` (not yet checked against a model).
pub fn read(path: &Path) -> Result<Keyframe, Refusal> {
    let meta = match std::fs::metadata(path) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Err(Refusal::Missing),
        Err(e) => return Err(Refusal::Unreadable(e.to_string())),
    };
    if meta.len() > MAX_BYTES {
        return Err(Refusal::NotAKeyframe(format!(
            "{} bytes, more than any keyframe",
            meta.len()
        )));
    }
    let bytes = std::fs::read(path).map_err(|e| Refusal::Unreadable(e.to_string()))?;
    Keyframe::decode(&bytes)
}

/// The temporary file a keyframe is written to before it is renamed over `path`.
pub fn temp_path(path: &Path) -> PathBuf {
    let mut name = path.file_name().unwrap_or_default().to_os_string();
    name.push(".tmp");
    path.with_file_name(name)
}

/// Writes `bytes` to `path` atomically: a temporary file beside it, fsync, rename, fsync of
/// the directory (creating the directory if missing).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    std::fs::create_dir_all(&dir)?;
    let tmp = temp_path(path);
    {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
    }
    std::fs::rename(&tmp, path)?;
    std::fs::File::open(&dir)?.sync_all()
}

/// The keyframe file of a configuration: `keyframe.path`, or `<recording.dir>/<recording.prefix>.keyframe`
/// when that is empty.
pub fn path_of(config: &super::config::ServeConfig) -> PathBuf {
    let k = &config.keyframe;
    if k.path.as_os_str().is_empty() {
        config
            .recording
            .dir
            .join(format!("{}.keyframe", config.recording.prefix))
    } else {
        k.path.clone()
    }
}

/// What the first ticks after a start do with the keyframe ([`Keyframes::before_tick`]).
#[derive(Debug, Clone, PartialEq)]
pub enum Resume {
    /// No keyframe pending (resumed already, refused, or none): tick as usual.
    Tick,
    /// The tick at the keyframe's own time: its forecast was published before the stop (a
    /// restarted subscriber is sent the latest ship state again). Not ticked again; the
    /// keyframe stays pending for the next tick.
    Skip,
    /// Resumed warm, with the keyframe's wave field if it held one.
    Warm(Option<WaveFieldJson>),
}

/// Counts of the writer thread.
#[derive(Debug, Default)]
pub struct WriterStats {
    pub written: AtomicU64,
    pub failures: AtomicU64,
    /// Keyframes not written because the previous one was still being written.
    pub skipped: AtomicU64,
}

/// The daemon's keyframes: the one to resume (until the first tick) and the writer thread.
pub struct Keyframes {
    path: PathBuf,
    interval: Duration,
    max_age_s: f64,
    /// Read and fitting at start, waiting for the first tick's time line check.
    pending: Option<Keyframe>,
    last: Option<Instant>,
    /// The latest tick's time and whether the state is worth keeping at the stop.
    ticked: Option<f64>,
    /// The received field in effect at the latest tick.
    field: Option<WaveFieldJson>,
    tx: Option<SyncSender<Keyframe>>,
    thread: Option<JoinHandle<()>>,
    pub stats: Arc<WriterStats>,
}

impl Keyframes {
    /// Keyframes off: nothing read, nothing written.
    pub fn off() -> Self {
        Self {
            path: PathBuf::new(),
            interval: Duration::MAX,
            max_age_s: 0.0,
            pending: None,
            last: None,
            ticked: None,
            field: None,
            tx: None,
            thread: None,
            stats: Arc::default(),
        }
    }

    /// Reads the keyframe at `path` (logging why it is refused, if it is) and starts the
    /// writer thread.
    pub fn start(
        path: PathBuf,
        interval: Duration,
        max_age_s: f64,
        model: &Model,
        settings: &TickSettings,
    ) -> std::io::Result<Self> {
        let pending = match read(&path).and_then(|k| {
            k.fits(model, settings, max_age_s, unix_now())?;
            Ok(k)
        }) {
            Ok(k) => {
                tracing::info!(
                    path = %path.display(),
                    t = k.t,
                    ticks = k.state.ticks,
                    "keyframe read: resuming warm at the first tick if it continues t = {} s",
                    k.t
                );
                Some(k)
            }
            Err(Refusal::Missing) => {
                tracing::info!(path = %path.display(), "no keyframe: starting cold");
                None
            }
            Err(why) => {
                tracing::warn!(path = %path.display(), "keyframe refused, {why}: starting cold");
                None
            }
        };
        let stats: Arc<WriterStats> = Arc::default();
        let (tx, rx) = mpsc::sync_channel::<Keyframe>(0);
        let (p, st) = (path.clone(), stats.clone());
        let thread = std::thread::Builder::new()
            .name("shipcast-keyframe".to_owned())
            .spawn(move || {
                for k in rx {
                    write_logged(&p, &k, &st);
                }
            })?;
        Ok(Self {
            path,
            interval,
            max_age_s,
            pending,
            last: None,
            ticked: None,
            field: None,
            tx: Some(tx),
            thread: Some(thread),
            stats,
        })
    }

    /// Before the tick at data time `t`: the first tick after the keyframe's resumes it into
    /// `state` if `t` continues its time line (else logs why not and ticks cold); a tick at
    /// the keyframe's own time is skipped.
    pub fn before_tick(&mut self, t: f64, state: &mut TickState) -> Resume {
        let Some(k) = self.pending.take() else {
            return Resume::Tick;
        };
        if (t - k.t).abs() <= 1e-9 {
            tracing::info!(
                t,
                "the keyframe's own tick: done before the restart, not again"
            );
            self.pending = Some(k);
            return Resume::Skip;
        }
        match k.continues_at(t, self.max_age_s) {
            Ok(()) => {
                tracing::info!(
                    t,
                    keyframe_t = k.t,
                    ticks = k.state.ticks,
                    "resumed warm from the keyframe of t = {} s",
                    k.t
                );
                // The rollout masks are the configuration's (they shape the forecast ahead,
                // not the live LSTM state the keyframe carries).
                let masks = state.ensemble.rollout_masks;
                *state = k.state;
                state.ensemble.rollout_masks = masks;
                Resume::Warm(k.field)
            }
            Err(why) => {
                tracing::warn!(path = %self.path.display(), "keyframe refused, {why}: starting cold");
                Resume::Tick
            }
        }
    }

    /// A new time line (a resync) before the first tick: the pending keyframe no longer
    /// applies.
    pub fn forget(&mut self) {
        if let Some(k) = self.pending.take() {
            tracing::info!(
                keyframe_t = k.t,
                "a new time line before the first tick: the keyframe is not used"
            );
        }
    }

    /// After the tick at data time `t`: hands a copy of `state` and the received `field` in
    /// effect to the writer when one is due.
    pub fn after_tick(
        &mut self,
        t: f64,
        state: &TickState,
        field: Option<&WaveFieldJson>,
        model: &Model,
        settings: &TickSettings,
    ) {
        let Some(tx) = &self.tx else { return };
        self.ticked = Some(t);
        self.field = field.cloned();
        if self.last.is_some_and(|l| l.elapsed() < self.interval) {
            return;
        }
        self.last = Some(Instant::now());
        match tx.try_send(Keyframe::of(
            model,
            settings,
            t,
            state.clone(),
            self.field.clone(),
        )) {
            Ok(()) => {}
            Err(TrySendError::Full(_)) => {
                self.stats.skipped.fetch_add(1, Ordering::Relaxed);
            }
            Err(TrySendError::Disconnected(_)) => {}
        }
    }

    /// At the stop: the writer thread finishes, then the final state is written (if this
    /// process ticked at all: otherwise the keyframe on disk is left as it is).
    pub fn finish(mut self, state: &TickState, model: &Model, settings: &TickSettings) {
        self.tx = None;
        if let Some(th) = self.thread.take() {
            let _ = th.join();
        }
        if let Some(t) = self.ticked {
            let k = Keyframe::of(model, settings, t, state.clone(), self.field.take());
            write_logged(&self.path, &k, &self.stats);
            tracing::info!(path = %self.path.display(), t, "keyframe written at the stop");
        }
    }
}

/// Writes `k` to `path`, counting; a failure is logged (the first of a run of failures, and
/// the recovery), never fatal.
fn write_logged(path: &Path, k: &Keyframe, stats: &WriterStats) {
    match write_atomic(path, &k.encode()) {
        Ok(()) => {
            if stats.failures.load(Ordering::Relaxed) > 0
                && stats.written.load(Ordering::Relaxed) == 0
            {
                tracing::info!(path = %path.display(), "keyframes written again");
            }
            stats.written.fetch_add(1, Ordering::Relaxed);
        }
        Err(e) => {
            if stats.failures.fetch_add(1, Ordering::Relaxed) == 0 {
                tracing::warn!(path = %path.display(), "keyframe not written: {e} (the daemon goes on; a restart would start cold)");
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tick::ShipSample;
    use crate::tick::synthetic_model;
    use shipcast_core::frame::Pose;

    fn settings() -> TickSettings {
        TickSettings {
            members: 3,
            horizon: 4,
            seed: 7,
            monte_carlo: true,
            warmup_ticks: 10,
            ship_state_max_age: 1.0,
            wave_field_max_age: 0.0,
            frame: Default::default(),
            rollout_masks: Default::default(),
            verification: Default::default(),
        }
    }

    fn keyframe(model: &Model) -> Keyframe {
        let s = settings();
        let mut state = TickState::new(model, &s).unwrap();
        state.ticks = 12;
        state.issued = 40;
        state.ensemble.h[0][3] = 0.25;
        // An adapted σ scale and a verification window (issue: a warm restart keeps them).
        state.verify.log_lead[2][3] = 0.7;
        state.verify.window[1][0].w = 3.5;
        state.verify.scored = 9;
        state.observe(&ShipSample {
            t: 5.5,
            pose: Pose {
                x: 1.0,
                y: 2.0,
                yaw: 0.1,
            },
            y: None,
        });
        Keyframe::of(model, &s, 6.0, state, None)
    }

    #[test]
    fn a_keyframe_round_trips_exactly_through_its_file() {
        let model = synthetic_model(3).unwrap();
        let k = keyframe(&model);
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("sub/kf");
        write_atomic(&path, &k.encode()).unwrap();
        assert!(!temp_path(&path).exists());
        let back = read(&path).unwrap();
        assert_eq!(back, k);
        assert!(
            (back.state.verify.scale(&settings().verification, 2, 3) - 0.7f64.exp()).abs() < 1e-12
        );
        assert_eq!(back.state.verify.window[1][0].w, 3.5);
        back.fits(&model, &settings(), 10.0, unix_now()).unwrap();
        back.continues_at(6.5, 10.0).unwrap();
        // A restarted daemon: the keyframe's own tick (t = 6 s, the ship state a restarted
        // subscriber is sent again) is skipped, the next one resumes the state and the field.
        let mut kfs = Keyframes::start(
            path.clone(),
            Duration::from_secs(1),
            10.0,
            &model,
            &settings(),
        )
        .unwrap();
        let mut state = TickState::new(&model, &settings()).unwrap();
        assert_eq!(kfs.before_tick(6.0, &mut state), Resume::Skip);
        assert_eq!(state.ticks, 0);
        assert_eq!(kfs.before_tick(6.5, &mut state), Resume::Warm(None));
        assert_eq!(state, k.state);
        assert_eq!(kfs.before_tick(7.0, &mut state), Resume::Tick);
        kfs.finish(&state, &model, &settings());
        // It had ticked (nothing): the keyframe on disk is left as it was.
        assert_eq!(read(&path).unwrap(), k);
    }

    /// Every way a keyframe can be wrong is refused with its reason, never a panic.
    #[test]
    fn bad_keyframes_are_refused_naming_why() {
        let model = synthetic_model(3).unwrap();
        let k = keyframe(&model);
        let bytes = k.encode();
        let now = unix_now();
        let dir = tempfile::tempdir().unwrap();
        assert_eq!(read(&dir.path().join("none")), Err(Refusal::Missing));
        // Truncated anywhere: the header or the body is short.
        for cut in [0, 10, 60, bytes.len() / 2, bytes.len() - 1] {
            let e = Keyframe::decode(&bytes[..cut]).unwrap_err();
            assert!(
                matches!(e, Refusal::Truncated { .. } | Refusal::NotAKeyframe(_)),
                "cut {cut}: {e}"
            );
        }
        assert!(
            Keyframe::decode(&bytes[..bytes.len() - 1])
                .unwrap_err()
                .to_string()
                .contains("truncated")
        );
        // A flipped byte in the body: corrupt.
        let mut flipped = bytes.clone();
        let last = flipped.len() - 20;
        flipped[last] ^= 0x04;
        assert_eq!(Keyframe::decode(&flipped), Err(Refusal::Corrupt));
        // Not a keyframe at all.
        assert!(matches!(
            Keyframe::decode(b"{\"model_id\": 1}\n"),
            Err(Refusal::NotAKeyframe(_))
        ));
        let v2 = String::from_utf8_lossy(&bytes).replacen(" 1 ", " 2 ", 1);
        assert!(
            Keyframe::decode(v2.as_bytes())
                .unwrap_err()
                .to_string()
                .contains("version 2")
        );
        // A well-formed file whose state does not fit: malformed.
        let mut odd = k.clone();
        odd.state.ensemble.h[0].pop();
        let e = Keyframe::decode(&odd.encode())
            .unwrap()
            .fits(&model, &settings(), 10.0, now)
            .unwrap_err();
        assert!(matches!(e, Refusal::Malformed(_)), "{e}");
        // Another model, other settings, stale.
        let mut other = model.clone();
        other.id[0] ^= 1;
        assert!(matches!(
            k.fits(&other, &settings(), 10.0, now),
            Err(Refusal::OtherModel { .. })
        ));
        let mut s = settings();
        s.seed = 8;
        let e = k.fits(&model, &s, 10.0, now).unwrap_err();
        assert!(e.to_string().contains("ensemble.seed = 7"), "{e}");
        let mut s = settings();
        s.members = 4;
        assert!(
            k.fits(&model, &s, 10.0, now)
                .unwrap_err()
                .to_string()
                .contains("ensemble.members")
        );
        let e = k.fits(&model, &settings(), 10.0, now + 11.0).unwrap_err();
        assert!(e.to_string().contains("stale"), "{e}");
        assert!(k.fits(&model, &settings(), 10.0, now - 5.0).is_err());
        // Another time line: the same tick again, earlier, or too far on.
        for t in [6.0, 0.0, 16.5] {
            assert!(matches!(
                k.continues_at(t, 10.0),
                Err(Refusal::OtherTimeLine { .. })
            ));
        }
        // Arbitrary bytes never panic.
        for n in 0..200usize {
            let junk: Vec<u8> = (0..n).map(|i| (i * 37 + n) as u8).collect();
            assert!(Keyframe::decode(&junk).is_err());
        }
    }
}
