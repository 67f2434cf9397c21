//! systemd's notify protocol (`sd_notify(3)`) for `Type=notify` units, without libsystemd: a
//! datagram of `KEY=value` lines to the socket named by `$NOTIFY_SOCKET` (a path, or an
//! abstract socket when it starts with `@`).
//!
//! The daemon says `READY=1` once every service is open, `WATCHDOG=1` after each completed
//! tick and, when no tick has run since the previous housekeeping pass (no inputs: a quiet sea
//! link), from the housekeeping interval (1 s): the watchdog (`WatchdogSec=`) then catches a
//! hung loop, not missing inputs, which the forecasts' stale flags and the status report.
//! `STATUS=` carries a short state line (sent when its kind changes, else at most every
//! [`STATUS_EVERY`]); `STOPPING=1` on shutdown. Without `$NOTIFY_SOCKET` (not under systemd)
//! everything here is a no-op; pings go out only when `$WATCHDOG_USEC` enables the watchdog
//! for this process (`$WATCHDOG_PID`, if set, is ours). A failed send is logged once and never
//! stops the daemon. This module knows nothing of the tick; `runtime` calls it.

use std::ffi::OsStr;
use std::os::unix::ffi::OsStrExt;
use std::os::unix::net::{SocketAddr, UnixDatagram};
use std::path::PathBuf;
use std::time::{Duration, Instant};

use shipcast_msg::{RECORDER_FAILED, Status, quality};

/// The shortest interval between two `STATUS=` lines of the same kind.
pub const STATUS_EVERY: Duration = Duration::from_secs(5);

/// Where `$NOTIFY_SOCKET` points.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Address {
    /// A socket file (`/run/systemd/notify`).
    Path(PathBuf),
    /// A Linux abstract socket (`@name`: the name without the `@`).
    Abstract(Vec<u8>),
}

/// `$NOTIFY_SOCKET` cannot be used.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum NotifyError {
    #[error("NOTIFY_SOCKET is empty")]
    Empty,
    #[error(
        "NOTIFY_SOCKET {0:?}: expected an absolute path or an abstract socket @name (vsock is not supported)"
    )]
    Unsupported(String),
}

/// Parses `$NOTIFY_SOCKET`.
pub fn parse_address(value: &OsStr) -> Result<Address, NotifyError> {
    let bytes = value.as_bytes();
    match bytes.first() {
        None => Err(NotifyError::Empty),
        Some(b'/') => Ok(Address::Path(PathBuf::from(value))),
        Some(b'@') if bytes.len() > 1 => Ok(Address::Abstract(bytes[1..].to_vec())),
        _ => Err(NotifyError::Unsupported(
            value.to_string_lossy().into_owned(),
        )),
    }
}

/// The watchdog interval systemd asks for (`$WATCHDOG_USEC`, µs), if it is meant for this
/// process (`$WATCHDOG_PID` unset or equal to `pid`). `None`: no watchdog.
pub fn watchdog_interval(
    usec: Option<&str>,
    watchdog_pid: Option<&str>,
    pid: u32,
) -> Option<Duration> {
    if let Some(p) = watchdog_pid
        && p.trim().parse::<u32>().ok() != Some(pid)
    {
        return None;
    }
    match usec?.trim().parse::<u64>() {
        Ok(us) if us > 0 => Some(Duration::from_micros(us)),
        _ => None,
    }
}

/// One notification datagram: `KEY=value` lines. Values are single lines (a newline in a value
/// would start a new assignment, so it becomes a space).
pub fn message(fields: &[(&str, &str)]) -> String {
    fields
        .iter()
        .map(|(k, v)| format!("{k}={}", v.replace(['\n', '\r'], " ")))
        .collect::<Vec<_>>()
        .join("\n")
}

/// The daemon's state in a `STATUS=` line: its kind (a change is sent at once) and the text.
/// `since_ship_state`: wall time since the latest accepted ship state (`None`: none yet).
pub fn status_line(
    status: &Status,
    prefix: &str,
    since_ship_state: Option<Duration>,
) -> (&'static str, String) {
    let recorder = if status.recorder == RECORDER_FAILED {
        "; recorder FAILED"
    } else {
        ""
    };
    match since_ship_state {
        None => (
            "waiting",
            format!("waiting for ship states on {prefix}ship_state{recorder}"),
        ),
        Some(age) if age > Duration::from_secs(2) => (
            "quiet",
            format!(
                "no ship state for {:.0} s; {} forecasts, last t = {:.1} s{recorder}",
                age.as_secs_f64(),
                status.forecasts,
                status.t
            ),
        ),
        Some(_) => {
            let flags = quality::names(status.quality);
            let flags = if flags.is_empty() {
                "ok".to_owned()
            } else {
                flags.join(",")
            };
            (
                if recorder.is_empty() {
                    "ticking"
                } else {
                    "ticking, recorder failed"
                },
                format!(
                    "t = {:.1} s, {} forecasts, {flags}, p99 {:.0} ms{recorder}",
                    status.t,
                    status.forecasts,
                    status.tick_compute_p99 * 1e3
                ),
            )
        }
    }
}

/// The daemon's link to systemd (a no-op when not started by it).
#[derive(Debug)]
pub struct Notifier {
    target: Option<(UnixDatagram, Address)>,
    watchdog: Option<Duration>,
    ticked: bool,
    last_status: Option<(&'static str, Instant)>,
    failed: bool,
    /// Datagrams sent (for tests and the log).
    pub sent: u64,
}

impl Notifier {
    /// A notifier that sends nothing.
    pub fn off() -> Self {
        Self {
            target: None,
            watchdog: None,
            ticked: false,
            last_status: None,
            failed: false,
            sent: 0,
        }
    }

    /// From the environment systemd sets: `$NOTIFY_SOCKET`, `$WATCHDOG_USEC`, `$WATCHDOG_PID`.
    pub fn from_env() -> Self {
        let Some(socket) = std::env::var_os("NOTIFY_SOCKET") else {
            return Self::off();
        };
        let usec = std::env::var("WATCHDOG_USEC").ok();
        let pid = std::env::var("WATCHDOG_PID").ok();
        let watchdog = watchdog_interval(usec.as_deref(), pid.as_deref(), std::process::id());
        Self::new(&socket, watchdog)
    }

    /// To the socket `$NOTIFY_SOCKET = socket`, with the watchdog interval (if any). A bad
    /// address is logged and gives a notifier that sends nothing.
    pub fn new(socket: &OsStr, watchdog: Option<Duration>) -> Self {
        let target = parse_address(socket)
            .map_err(|e| e.to_string())
            .and_then(|a| {
                UnixDatagram::unbound()
                    .map(|s| (s, a))
                    .map_err(|e| e.to_string())
            });
        match target {
            Ok(target) => {
                tracing::info!(
                    socket = %socket.to_string_lossy(),
                    watchdog_s = watchdog.map(|w| w.as_secs_f64()),
                    "systemd notification socket"
                );
                Self {
                    target: Some(target),
                    watchdog,
                    ..Self::off()
                }
            }
            Err(e) => {
                tracing::warn!("systemd notifications off: {e}");
                Self::off()
            }
        }
    }

    /// Whether a socket is set (started by systemd with `Type=notify`).
    pub fn enabled(&self) -> bool {
        self.target.is_some()
    }

    /// The watchdog interval, if systemd enabled it.
    pub fn watchdog(&self) -> Option<Duration> {
        self.watchdog
    }

    fn send(&mut self, fields: &[(&str, &str)]) {
        let Some((socket, address)) = &self.target else {
            return;
        };
        let text = message(fields);
        let sent = match address {
            Address::Path(p) => socket.send_to(text.as_bytes(), p),
            Address::Abstract(name) => {
                abstract_address(name).and_then(|a| socket.send_to_addr(text.as_bytes(), &a))
            }
        };
        match sent {
            Ok(_) => self.sent += 1,
            Err(e) if !self.failed => {
                self.failed = true;
                tracing::warn!("systemd notification failed (not repeated): {e}");
            }
            Err(_) => {}
        }
    }

    /// `READY=1` with a first status line: every service is open.
    pub fn ready(&mut self, status: &str) {
        self.send(&[("READY", "1"), ("STATUS", status)]);
    }

    /// A tick completed: `WATCHDOG=1`.
    pub fn tick_done(&mut self) {
        self.ticked = true;
        if self.watchdog.is_some() {
            self.send(&[("WATCHDOG", "1")]);
        }
    }

    /// The housekeeping pass (about once a second): `WATCHDOG=1` if no tick did since the last
    /// pass (the loop is alive but no inputs arrive), and the status line when due.
    pub fn housekeeping(&mut self, kind: &'static str, line: &str, now: Instant) {
        if !std::mem::take(&mut self.ticked) && self.watchdog.is_some() {
            self.send(&[("WATCHDOG", "1")]);
        }
        let due = match self.last_status {
            None => true,
            Some((k, at)) => k != kind || now.duration_since(at) >= STATUS_EVERY,
        };
        if due && self.enabled() {
            self.last_status = Some((kind, now));
            self.send(&[("STATUS", line)]);
        }
    }

    /// `STOPPING=1`: shutting down (the recording is being finished).
    pub fn stopping(&mut self, why: &str) {
        self.send(&[("STOPPING", "1"), ("STATUS", &format!("stopping ({why})"))]);
    }
}

#[cfg(target_os = "linux")]
fn abstract_address(name: &[u8]) -> std::io::Result<SocketAddr> {
    use std::os::linux::net::SocketAddrExt;
    SocketAddr::from_abstract_name(name)
}

#[cfg(not(target_os = "linux"))]
fn abstract_address(_name: &[u8]) -> std::io::Result<SocketAddr> {
    Err(std::io::Error::new(
        std::io::ErrorKind::Unsupported,
        "abstract sockets are Linux only",
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn recv(sock: &UnixDatagram) -> String {
        let mut buf = [0u8; 4096];
        let n = sock.recv(&mut buf).unwrap();
        String::from_utf8(buf[..n].to_vec()).unwrap()
    }

    #[test]
    fn addresses_are_paths_or_abstract_names() {
        assert_eq!(
            parse_address(OsStr::new("/run/systemd/notify")),
            Ok(Address::Path("/run/systemd/notify".into()))
        );
        assert_eq!(
            parse_address(OsStr::new("@/org/freedesktop/systemd1/notify/42")),
            Ok(Address::Abstract(
                b"/org/freedesktop/systemd1/notify/42".to_vec()
            ))
        );
        assert_eq!(parse_address(OsStr::new("")), Err(NotifyError::Empty));
        for bad in ["@", "relative/sock", "vsock:2:1234"] {
            assert!(
                matches!(
                    parse_address(OsStr::new(bad)),
                    Err(NotifyError::Unsupported(_))
                ),
                "{bad}"
            );
        }
    }

    #[test]
    fn the_watchdog_is_ours_only_when_systemd_says_so() {
        assert_eq!(
            watchdog_interval(Some("10000000"), None, 7),
            Some(Duration::from_secs(10))
        );
        assert_eq!(
            watchdog_interval(Some("2500000"), Some("7"), 7),
            Some(Duration::from_millis(2500))
        );
        // Meant for another process (a parent that forked us), disabled, or nonsense.
        assert_eq!(watchdog_interval(Some("10000000"), Some("8"), 7), None);
        assert_eq!(watchdog_interval(Some("0"), None, 7), None);
        assert_eq!(watchdog_interval(Some("ten"), None, 7), None);
        assert_eq!(watchdog_interval(None, None, 7), None);
    }

    #[test]
    fn messages_are_one_assignment_per_line() {
        assert_eq!(
            message(&[("READY", "1"), ("STATUS", "two\nlines")]),
            "READY=1\nSTATUS=two lines"
        );
    }

    #[test]
    fn notifications_reach_a_socket_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("notify");
        let sock = UnixDatagram::bind(&path).unwrap();
        let mut n = Notifier::new(path.as_os_str(), Some(Duration::from_secs(10)));
        assert!(n.enabled());
        n.ready("listening");
        assert_eq!(recv(&sock), "READY=1\nSTATUS=listening");
        n.tick_done();
        assert_eq!(recv(&sock), "WATCHDOG=1");
        n.stopping("SIGTERM");
        assert_eq!(recv(&sock), "STOPPING=1\nSTATUS=stopping (SIGTERM)");
        assert_eq!(n.sent, 3);
    }

    #[test]
    fn notifications_reach_an_abstract_socket() {
        let name = format!("shipcast-test-notify-{}", std::process::id());
        let sock = UnixDatagram::bind_addr(&abstract_address(name.as_bytes()).unwrap()).unwrap();
        let mut n = Notifier::new(OsStr::new(&format!("@{name}")), None);
        n.ready("up");
        assert_eq!(recv(&sock), "READY=1\nSTATUS=up");
    }

    #[test]
    fn housekeeping_pings_only_when_no_tick_did_and_throttles_the_status() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("notify");
        let sock = UnixDatagram::bind(&path).unwrap();
        sock.set_nonblocking(true).unwrap();
        let drain = || {
            let mut got = Vec::new();
            let mut buf = [0u8; 4096];
            while let Ok(n) = sock.recv(&mut buf) {
                got.push(String::from_utf8(buf[..n].to_vec()).unwrap());
            }
            got
        };
        let mut n = Notifier::new(path.as_os_str(), Some(Duration::from_secs(10)));
        let t0 = Instant::now();
        // Quiet link: the housekeeping pass pings and says so.
        n.housekeeping("waiting", "waiting for ship states", t0);
        assert_eq!(drain(), ["WATCHDOG=1", "STATUS=waiting for ship states"]);
        // The same kind a second later: a ping, no status.
        n.housekeeping(
            "waiting",
            "waiting for ship states",
            t0 + Duration::from_secs(1),
        );
        assert_eq!(drain(), ["WATCHDOG=1"]);
        // Ticks ping themselves; the pass after them does not ping again. A new kind is sent.
        n.tick_done();
        n.housekeeping("ticking", "t = 1.0 s", t0 + Duration::from_secs(2));
        assert_eq!(drain(), ["WATCHDOG=1", "STATUS=t = 1.0 s"]);
        // The same kind again after STATUS_EVERY.
        n.tick_done();
        n.housekeeping(
            "ticking",
            "t = 9.0 s",
            t0 + Duration::from_secs(2) + STATUS_EVERY,
        );
        assert_eq!(drain(), ["WATCHDOG=1", "STATUS=t = 9.0 s"]);
    }

    #[test]
    fn without_a_watchdog_nothing_pings_and_without_a_socket_nothing_is_sent() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("notify");
        let sock = UnixDatagram::bind(&path).unwrap();
        let mut n = Notifier::new(path.as_os_str(), None);
        n.tick_done();
        n.stopping("ticks");
        assert_eq!(recv(&sock), "STOPPING=1\nSTATUS=stopping (ticks)");
        let mut off = Notifier::off();
        off.ready("x");
        off.tick_done();
        off.housekeeping("waiting", "x", Instant::now());
        assert_eq!((off.enabled(), off.sent), (false, 0));
        // A bad address gives a notifier that sends nothing, not an error.
        assert!(!Notifier::new(OsStr::new("relative"), None).enabled());
    }

    #[test]
    fn the_status_line_names_the_state() {
        let s = Status {
            t: 12.5,
            forecasts: 25,
            quality: quality::WARMING_UP,
            tick_compute_p99: 0.031,
            ..Status::default()
        };
        let (k, l) = status_line(&s, "shipcast/", None);
        assert_eq!(
            (k, l.as_str()),
            ("waiting", "waiting for ship states on shipcast/ship_state")
        );
        let (k, l) = status_line(&s, "shipcast/", Some(Duration::from_millis(300)));
        assert_eq!(k, "ticking");
        assert_eq!(l, "t = 12.5 s, 25 forecasts, warming_up, p99 31 ms");
        let failed = Status {
            recorder: RECORDER_FAILED,
            ..s
        };
        let (k, l) = status_line(&failed, "shipcast/", Some(Duration::from_secs(30)));
        assert_eq!(k, "quiet");
        assert!(
            l.starts_with("no ship state for 30 s") && l.ends_with("recorder FAILED"),
            "{l}"
        );
    }
}
