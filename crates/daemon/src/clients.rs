//! The daemon's counterparts as separate processes: [`replay`] publishes a recorded voyage's
//! ship states, wave fields and wave-sensor records over iceoryx2 (as the onboard INS, a
//! wave-field source and a wave sensor would), and
//! [`watch`] subscribes to the forecasts (as an autonomy stack or a display would). Both use
//! [`super::ipc`], so they open the services exactly as the daemon does.

use std::iter::Peekable;
use std::path::Path;
use std::time::{Duration, Instant};

use anyhow::{Context, bail};

use super::ipc::{self, Direction, Names, Receiver};
use shipcast_msg::{
    Forecast, ForecastJson, ShipState, ShipStateJson, Status, WaveField, WaveFieldJson, WaveRecord,
    WaveRecordJson, WaveScan, WaveScanJson,
};
use shipcast_voyage::Voyage;

/// How fast a replay runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Speed {
    /// Data time × this factor of wall time (1 = real time).
    Factor(f64),
    /// As fast as the daemon consumes: at most a few ship states ahead of its latest tick
    /// (read from its status), for lockstep replays.
    Max,
}

impl Speed {
    /// How long after the start data `elapsed` seconds past the start is due (`None`: at
    /// `Max`, whenever the daemon is ready). Saturating: a voyage far longer than any wait is
    /// paced as "never".
    fn due(self, elapsed: f64) -> Option<Duration> {
        let Speed::Factor(f) = self else {
            return None;
        };
        Some(Duration::try_from_secs_f64((elapsed / f).max(0.0)).unwrap_or(Duration::MAX))
    }
}

/// Slowest and fastest replay factors (`--speed`): beyond them a wall-clock wait overflows
/// (`1e-300`) or the pacing means nothing (use `max`).
pub const SPEED_RANGE: (f64, f64) = (1e-3, 1e4);

impl std::str::FromStr for Speed {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        if s == "max" {
            return Ok(Speed::Max);
        }
        let (lo, hi) = SPEED_RANGE;
        match s.parse::<f64>() {
            Ok(f) if (lo..=hi).contains(&f) => Ok(Speed::Factor(f)),
            _ => Err(format!(
                "speed {s:?}: expected a factor from {lo} to {hi} (1, 10, …) or \"max\""
            )),
        }
    }
}

/// A command-line duration in seconds (`--wait`, `--timeout`): finite, 0 to one day, else an
/// error naming the flag (`Duration::from_secs_f64` panics on `inf`).
pub fn seconds_arg(flag: &str, s: f64) -> Result<std::time::Duration, String> {
    if (0.0..=86_400.0).contains(&s) {
        Ok(std::time::Duration::from_secs_f64(s))
    } else {
        Err(format!("{flag} {s}: expected 0 to 86400 seconds"))
    }
}

/// What to replay and how.
#[derive(Debug, Clone)]
pub struct ReplayOptions {
    pub prefix: String,
    pub speed: Speed,
    /// Skip the voyage's messages before this data time (s).
    pub from: f64,
    /// Wait up to this long for a ship-state subscriber (the daemon) before publishing.
    pub wait_for_subscriber: Duration,
    /// iceoryx2 node name.
    pub node_name: String,
    /// Channels left out (`--without`): the ship states always go.
    pub without: Vec<Channel>,
    /// Also pace on the daemon: never more than a few ship states ahead of its latest tick
    /// (its status). Implied by [`Speed::Max`]; with a factor the replay runs at that factor
    /// or at the daemon's pace, whichever is slower (a lockstep daemon that cannot keep up
    /// would otherwise lose samples from its buffer and see gaps in the voyage).
    pub flow_control: bool,
}

/// A channel [`replay`] can leave out.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Channel {
    /// `/wave_field`: e.g. to make the daemon reconstruct the sea from `/wave_record`.
    WaveField,
    /// `/wave_record`.
    WaveRecord,
    /// `/wave_scan`.
    WaveScan,
}

impl std::str::FromStr for Channel {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.trim_start_matches('/') {
            "wave_field" => Ok(Channel::WaveField),
            "wave_record" => Ok(Channel::WaveRecord),
            "wave_scan" => Ok(Channel::WaveScan),
            _ => Err(format!(
                "channel {s:?}: expected wave_field, wave_record or wave_scan (the ship states \
                 always go)"
            )),
        }
    }
}

/// Ship states a full-speed replay runs ahead of the daemon's latest tick.
const MAX_AHEAD: usize = 8;

/// Flow control waits this long for the daemon's first status (its first tick, a cold start
/// on a loaded machine included) before going on without it.
const NO_STATUS_GIVE_UP: Duration = Duration::from_secs(30);

/// The ship-state period of a voyage (s), 0.5 if it has a single state.
fn voyage_dt(states: &[&shipcast_msg::ShipStateJson]) -> f64 {
    match states {
        [a, b, ..] if b.t > a.t => b.t - a.t,
        _ => 0.5,
    }
}

/// What a replay sent.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ReplaySummary {
    pub ship_states: u64,
    pub wave_fields: u64,
    pub wave_records: u64,
    pub wave_scans: u64,
    /// Data time span sent (s).
    pub span: (f64, f64),
    /// Stopped by a signal before the end.
    pub interrupted: bool,
    /// Wall time spent waiting for the daemon to catch up (flow control), s.
    pub held_back_s: f64,
}

/// Publishes `voyage`'s `/ship_state`, `/wave_field`, `/wave_record` and `/wave_scan` (those it
/// has, less `options.without`) at their data times (scaled by the speed) over iceoryx2; wave
/// fields, records and scans go out before the ship states from their time on.
pub fn replay(path: &Path, options: &ReplayOptions) -> anyhow::Result<ReplaySummary> {
    replay_to(path, options, None)
}

/// Where a replay's ship states go instead of `/ship_state`: e.g. written as a ship's sensors
/// would send them, over UDP (`shipcast replay --nmea`, `shipcast_ingest::emit`).
pub trait ShipStateSink {
    /// Sends the voyage's state `s` (`next`: the one after it, if any): what is due from
    /// `s.t` up to `next`'s time. `pace(t)` waits until data time `t` is due on the replay's
    /// schedule (false: interrupted, stop).
    fn send(
        &mut self,
        s: &ShipStateJson,
        next: Option<&ShipStateJson>,
        pace: &mut dyn FnMut(f64) -> bool,
    ) -> anyhow::Result<bool>;
}

/// Where [`replay_to`]'s ship states go.
enum ShipsOut<'a> {
    // Boxed: the sender is 1.5 kB, the sink a reference.
    Ipc(Box<ipc::Sender<ShipState>>),
    Sink(&'a mut dyn ShipStateSink),
}

/// [`replay`], with the ship states sent to `ships` instead of `/ship_state` when given (the
/// daemon's status, which the flow control reads, and the wave channels are as ever).
pub fn replay_to(
    path: &Path,
    options: &ReplayOptions,
    ships_to: Option<&mut dyn ShipStateSink>,
) -> anyhow::Result<ReplaySummary> {
    let voyage = Voyage::read(path)?;
    if voyage.ship_states.is_empty() {
        bail!("{}: no /ship_state messages to replay", path.display());
    }
    let node = ipc::node(&options.node_name)?;
    let names = Names::new(&options.prefix);
    let ship_stream = ipc::stream::<ShipState>(&node, &names.ship_state(), Direction::Input)?;
    let mut ships = match ships_to {
        Some(sink) => ShipsOut::Sink(sink),
        None => ShipsOut::Ipc(Box::new(ship_stream.sender()?)),
    };
    let waves = WavesOut::open(&node, &names)?;
    // With flow control (always at full speed), stay at most MAX_AHEAD ship states ahead of
    // the daemon's last tick (its status), so its 16-sample buffer never overflows.
    let mut status: Option<Receiver<Status>> =
        if options.flow_control || options.speed == Speed::Max {
            Some(ipc::stream(&node, &names.status(), Direction::Output)?.receiver()?)
        } else {
            None
        };
    let mut daemon_t: Option<f64> = None;
    if !wait_for_subscriber(&node, &ship_stream, options, &names) {
        return Ok(ReplaySummary {
            interrupted: true,
            ..ReplaySummary::default()
        });
    }
    let mut summary = ReplaySummary::default();
    let mut due = WavesDue::new(&voyage, options);
    let states: Vec<_> = voyage
        .ship_states
        .iter()
        .filter(|s| s.t >= options.from)
        .collect();
    let Some(first) = states.first() else {
        bail!(
            "{}: no ship state at or after t = {} s",
            path.display(),
            options.from
        );
    };
    let ahead_s = MAX_AHEAD as f64 * voyage_dt(&states);
    let (t0, mut wall0) = (first.t, Instant::now());
    summary.span = (t0, t0);
    for (i, s) in states.iter().enumerate() {
        if let Some(due) = options.speed.due(s.t - t0) {
            let now = wall0.elapsed();
            if due > now && node.wait(due - now).is_err() {
                summary.interrupted = true;
                break;
            }
        }
        if let Some(rx) = &status {
            let waited = Instant::now();
            let ready_at = s.t - ahead_s;
            match hold_back(&node, &ship_stream, rx, &mut daemon_t, ready_at, t0)? {
                Held::Go => {}
                Held::GiveUp => status = None,
                Held::Gone => {
                    tracing::info!("the daemon has gone: replay stops");
                    return Ok(summary);
                }
                Held::Interrupted => {
                    summary.interrupted = true;
                    return Ok(summary);
                }
            }
            // Time spent waiting for the daemon moves the factor's schedule on: the replay
            // resumes at its pace instead of bursting to catch up.
            let held = waited.elapsed();
            wall0 += held;
            summary.held_back_s += held.as_secs_f64();
        }
        waves.send_due(&mut due, s.t, &mut summary)?;
        match &mut ships {
            ShipsOut::Sink(sink) => {
                let (speed, w0) = (options.speed, wall0);
                let mut pace = |t: f64| match speed.due(t - t0) {
                    Some(due) => {
                        let now = w0.elapsed();
                        due <= now || node.wait(due - now).is_ok()
                    }
                    None => true,
                };
                if !sink.send(s, states.get(i + 1).copied(), &mut pace)? {
                    summary.interrupted = true;
                    break;
                }
            }
            ShipsOut::Ipc(ships) => ships.send(
                &ShipState::try_from(*s).with_context(|| format!("ship state seq {}", s.seq))?,
            )?,
        }
        summary.ship_states += 1;
        summary.span.1 = s.t;
    }
    Ok(summary)
}

/// Waits up to `options.wait_for_subscriber` for the daemon to subscribe to the ship states
/// (then publishes anyway, with a warning). False: interrupted by a signal.
fn wait_for_subscriber(
    node: &iceoryx2::node::Node<ipc::Svc>,
    ship_stream: &ipc::Stream<ShipState>,
    options: &ReplayOptions,
    names: &Names,
) -> bool {
    let waited = Instant::now();
    while ship_stream.subscribers() == 0 {
        if waited.elapsed() >= options.wait_for_subscriber {
            tracing::warn!(
                "no subscriber on {} yet: publishing anyway",
                names.ship_state()
            );
            break;
        }
        if node.wait(Duration::from_millis(20)).is_err() {
            return false;
        }
    }
    true
}

/// What the flow control found before a ship state went out.
enum Held {
    /// The daemon has caught up: send.
    Go,
    /// The daemon never published a status: send, and go on without flow control.
    GiveUp,
    /// The daemon has gone (no subscriber any more).
    Gone,
    /// A signal.
    Interrupted,
}

/// Waits until the daemon's latest tick (`daemon_t`, kept up to date from its status `rx`) is
/// at `ready_at` or later (a state at `ready_at + MAX_AHEAD dt` may then go out).
fn hold_back(
    node: &iceoryx2::node::Node<ipc::Svc>,
    ship_stream: &ipc::Stream<ShipState>,
    rx: &Receiver<Status>,
    daemon_t: &mut Option<f64>,
    ready_at: f64,
    t0: f64,
) -> anyhow::Result<Held> {
    let waited = Instant::now();
    loop {
        if ship_stream.subscribers() == 0 {
            return Ok(Held::Gone);
        }
        rx.drain(|st, _| *daemon_t = Some(daemon_t.map_or(st.t, |d: f64| d.max(st.t))))?;
        if ready_at <= daemon_t.unwrap_or(t0) + 1e-9 {
            return Ok(Held::Go);
        }
        // A daemon that has published a status is waited for as long as it is there (a tick
        // under heavy load can take seconds); one that never does is not pacing on data time.
        if daemon_t.is_none() && waited.elapsed() > NO_STATUS_GIVE_UP {
            tracing::warn!(
                "no status from the daemon for {} s (is it in lockstep mode?): going on without flow control",
                NO_STATUS_GIVE_UP.as_secs()
            );
            return Ok(Held::GiveUp);
        }
        if node.wait(Duration::from_millis(1)).is_err() {
            return Ok(Held::Interrupted);
        }
    }
}

/// The voyage's wave fields, records and scans still to send, in time order (less the
/// channels `options.without` leaves out; records and scans before `options.from` skipped:
/// sent at once they would overflow the daemon's buffer, and its reconstruction waits for a
/// full window from the start).
struct WavesDue<'v> {
    fields: Peekable<std::vec::IntoIter<&'v WaveFieldJson>>,
    records: Peekable<std::vec::IntoIter<&'v WaveRecordJson>>,
    scans: Peekable<std::vec::IntoIter<&'v WaveScanJson>>,
}

impl<'v> WavesDue<'v> {
    fn new(voyage: &'v Voyage, options: &ReplayOptions) -> Self {
        let with = |c: Channel| !options.without.contains(&c);
        let from = options.from;
        let fields: Vec<_> = match with(Channel::WaveField) {
            true => voyage.wave_fields.iter().collect(),
            false => vec![],
        };
        let records: Vec<_> = match with(Channel::WaveRecord) {
            true => voyage.wave_records.iter().filter(|r| r.t >= from).collect(),
            false => vec![],
        };
        let scans: Vec<_> = match with(Channel::WaveScan) {
            true => voyage.wave_scans.iter().filter(|r| r.t >= from).collect(),
            false => vec![],
        };
        Self {
            fields: fields.into_iter().peekable(),
            records: records.into_iter().peekable(),
            scans: scans.into_iter().peekable(),
        }
    }
}

/// The wave channels' publishers.
struct WavesOut {
    fields: ipc::Sender<WaveField>,
    records: ipc::Sender<WaveRecord>,
    scans: ipc::Sender<WaveScan>,
}

impl WavesOut {
    fn open(node: &iceoryx2::node::Node<ipc::Svc>, names: &Names) -> anyhow::Result<Self> {
        Ok(Self {
            fields: ipc::stream::<WaveField>(node, &names.wave_field(), Direction::Input)?
                .sender()?,
            records: ipc::stream::<WaveRecord>(node, &names.wave_record(), Direction::Input)?
                .sender()?,
            scans: ipc::stream::<WaveScan>(node, &names.wave_scan(), Direction::Input)?.sender()?,
        })
    }

    /// Sends everything of `due` in effect by data time `t` (the latest field before the start
    /// included), counted in `summary`.
    fn send_due(
        &self,
        due: &mut WavesDue<'_>,
        t: f64,
        summary: &mut ReplaySummary,
    ) -> anyhow::Result<()> {
        while let Some(w) = due.fields.next_if(|w| w.t <= t) {
            let payload =
                WaveField::try_from(w).with_context(|| format!("wave field seq {}", w.seq))?;
            self.fields.send(&payload)?;
            summary.wave_fields += 1;
        }
        while let Some(r) = due.records.next_if(|r| r.t <= t) {
            let payload =
                WaveRecord::try_from(r).with_context(|| format!("wave record seq {}", r.seq))?;
            self.records.send(&payload)?;
            summary.wave_records += 1;
        }
        while let Some(m) = due.scans.next_if(|m| m.t <= t) {
            // 70 kB: written in the loaned sample, not copied through the stack.
            let mut failed = None;
            self.scans.send_with(|p| match p.fill_from(m) {
                Ok(()) => true,
                Err(e) => {
                    failed = Some(e);
                    false
                }
            })?;
            if let Some(e) = failed {
                return Err(anyhow::Error::new(e).context(format!("wave scan seq {}", m.seq)));
            }
            summary.wave_scans += 1;
        }
        Ok(())
    }
}

/// What [`watch`] saw.
#[derive(Debug, Clone, Default)]
pub struct WatchSummary {
    pub forecasts: Vec<ForecastJson>,
    pub statuses: u64,
    pub interrupted: bool,
}

/// Subscribes to forecasts and status; calls `each` for every forecast until `count` have
/// arrived (or `timeout` passes with none, or a signal).
pub fn watch(
    prefix: &str,
    node_name: &str,
    count: Option<u64>,
    timeout: Duration,
    mut each: impl FnMut(&Forecast),
) -> anyhow::Result<WatchSummary> {
    use iceoryx2::prelude::{CallbackProgression, WaitSetBuilder};
    let node = ipc::node(node_name)?;
    let names = Names::new(prefix);
    let forecasts: Receiver<Forecast> =
        ipc::stream(&node, &names.forecast(), Direction::Output)?.receiver()?;
    let status: Receiver<Status> =
        ipc::stream(&node, &names.status(), Direction::Output)?.receiver()?;
    let waitset = WaitSetBuilder::new()
        .create::<ipc::Svc>()
        .map_err(|e| anyhow::anyhow!("iceoryx2: creating the WaitSet: {e:?}"))?;
    let guard = waitset
        .attach_deadline(&forecasts.listener, timeout)
        .map_err(|e| anyhow::anyhow!("iceoryx2: attaching forecast: {e:?}"))?;
    let _status_guard = waitset
        .attach_notification(&status.listener)
        .map_err(|e| anyhow::anyhow!("iceoryx2: attaching status: {e:?}"))?;
    // Also look every 100 ms: a wake-up can be missed while the daemon's notifier connects.
    let _poll = waitset
        .attach_interval(Duration::from_millis(100))
        .map_err(|e| anyhow::anyhow!("iceoryx2: attaching the interval: {e:?}"))?;
    tracing::info!("watching {} and {}", names.forecast(), names.status());
    let mut out = WatchSummary::default();
    let mut timed_out = false;
    let mut failure = None;
    let result = waitset.wait_and_process(|id| {
        if id.has_missed_deadline(&guard) {
            timed_out = true;
            return CallbackProgression::Stop;
        }
        let drained = forecasts.drain(|f, _| {
            each(f);
            out.forecasts.push(ForecastJson::from(f));
        });
        if let Err(e) = drained.and_then(|_| status.drain(|_, _| out.statuses += 1)) {
            failure = Some(e);
            return CallbackProgression::Stop;
        }
        if count.is_some_and(|n| out.forecasts.len() as u64 >= n) {
            CallbackProgression::Stop
        } else {
            CallbackProgression::Continue
        }
    });
    if let Some(e) = failure {
        return Err(e.into());
    }
    out.interrupted = matches!(
        result,
        Ok(iceoryx2::waitset::WaitSetRunResult::TerminationRequest
            | iceoryx2::waitset::WaitSetRunResult::Interrupt)
    );
    if timed_out && out.forecasts.is_empty() {
        bail!(
            "no forecast on {} within {:.1} s: is `shipcast serve` running with prefix {prefix:?}?",
            names.forecast(),
            timeout.as_secs_f64()
        );
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `replay --speed 1e-300` would overflow the pacing wait, `--wait inf` the Duration:
    /// refused with the flag named.
    #[test]
    fn speeds_and_waits_are_bounded() {
        assert_eq!("max".parse::<Speed>(), Ok(Speed::Max));
        assert_eq!("2.5".parse::<Speed>(), Ok(Speed::Factor(2.5)));
        for bad in ["1e-300", "0", "-1", "inf", "NaN", "1e9", "fast"] {
            let e = bad.parse::<Speed>().unwrap_err();
            assert!(e.contains("speed") && e.contains(bad), "{bad}: {e}");
        }
        assert!(seconds_arg("--wait", 30.0).is_ok());
        for bad in [f64::INFINITY, f64::NAN, -1.0, 1e30] {
            let e = seconds_arg("--wait", bad).unwrap_err();
            assert!(e.contains("--wait"), "{e}");
        }
    }
}
