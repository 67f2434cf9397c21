//! Issue 14: no bad forecast ever published, no panic on any input, a recording that survives
//! the ways the daemon can stop. Real `shipcast` processes over real iceoryx2, as in
//! `tests/serve.rs`; each test uses its own prefix and they run one at a time ([`serial`]).

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use shipcast::daemon::ipc::{self, Direction, Names, Sender};
use shipcast::msg::{self, ForecastJson, ShipState, StatusJson, WaveField};
use shipcast::vessel::scenario::Scenario;
use shipcast::voyage::{ReadOptions, Voyage};

#[path = "../common/mod.rs"]
mod common;
mod inputs;
mod load;
mod stops;
use common::*;

/// `shipcast ARGS` with extra environment variables, stderr to `log`, at the daemon's
/// deployed priority ([`deployed_nice`]), from [`daemon_bin`].
fn spawn_env(args: &[&str], env: &[(&str, &str)], log: &Path) -> Child {
    spawn_at(&daemon_bin(), args, env, log, deployed_nice())
}

/// The binary the daemon's fault tests run: `SHIPCAST_BIN` (the campaign's release build,
/// the one deployed) or the test build. Timing matters to R2 and R7: the test profile
/// (opt-level 2 with debug assertions and overflow checks) ticks about 6× slower (N = 16,
/// H = 120 closed loop: p50 622 ms against 101 ms, `bench tick`), slower than real time.
fn daemon_bin() -> String {
    std::env::var("SHIPCAST_BIN").unwrap_or_else(|_| BIN.to_owned())
}

/// [`spawn_env`] at nice `nice`. A negative nice needs root (as systemd has, and CI is); without
/// it the process stays at nice 0 ([`nice_of`] tells).
fn spawn_at(bin: &str, args: &[&str], env: &[(&str, &str)], log: &Path, nice: i32) -> Child {
    use std::os::unix::process::CommandExt;
    let mut c = Command::new(bin);
    c.args(args)
        .env("RUST_LOG", "shipcast=info")
        .envs(env.iter().copied())
        .stdout(Stdio::piped())
        .stderr(std::fs::File::create(log).unwrap());
    // SAFETY: setpriority is async-signal-safe; nothing else runs between fork and exec.
    unsafe {
        c.pre_exec(move || {
            libc::setpriority(libc::PRIO_PROCESS, 0, nice);
            Ok(())
        });
    }
    c.spawn().unwrap()
}

/// The nice value of a running process (field 19 of /proc/PID/stat).
fn nice_of(child: &Child) -> Option<i32> {
    let st = std::fs::read_to_string(format!("/proc/{}/stat", child.id())).ok()?;
    let rest = st.rsplit_once(')')?.1; // fields from 3 on, after the command name
    rest.split_whitespace().nth(16)?.parse().ok()
}

/// The daemon's scheduling priority as deployed: `Nice=` of deploy/shipcast.service.
fn deployed_nice() -> i32 {
    let unit = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/deploy/shipcast.service"
    ))
    .unwrap();
    unit.lines()
        .find_map(|l| l.strip_prefix("Nice="))
        .expect("deploy/shipcast.service sets Nice=")
        .trim()
        .parse()
        .unwrap()
}

fn serve_args<'a>(p: &'a str, clock: &'a str, ticks: &'a str, rec: &'a Path) -> Vec<&'a str> {
    serve_args_sized(p, clock, ticks, rec, "4", "4")
}

/// [`serve_args`] with `members` and `horizon` (steps) of one's own.
fn serve_args_sized<'a>(
    p: &'a str,
    clock: &'a str,
    ticks: &'a str,
    rec: &'a Path,
    members: &'a str,
    horizon: &'a str,
) -> Vec<&'a str> {
    let mut v = vec![
        "serve",
        "--model",
        MODEL,
        "--prefix",
        p,
        "--clock",
        clock,
        "--members",
        members,
        "--horizon",
        horizon,
        "--record-dir",
        rec.to_str().unwrap(),
    ];
    if !ticks.is_empty() {
        v.extend(["--ticks", ticks]);
    }
    v
}

/// `shipcast watch --json` for `count` forecasts; returns the child and a thread that yields
/// its output.
fn spawn_watch(
    p: &str,
    count: usize,
    timeout_s: f64,
    log: &Path,
) -> (Child, std::thread::JoinHandle<String>) {
    let mut watch = spawn(
        &[
            "watch",
            "--prefix",
            p,
            "--count",
            &count.to_string(),
            "--json",
            "--timeout",
            &timeout_s.to_string(),
        ],
        log,
    );
    wait_for(
        || std::fs::read_to_string(log).is_ok_and(|l| l.contains("watching")),
        "the watcher's subscription",
    );
    let mut out = watch.stdout.take().unwrap();
    let reader = std::thread::spawn(move || {
        let mut s = String::new();
        out.read_to_string(&mut s).unwrap();
        s
    });
    (watch, reader)
}

fn parse_forecasts(lines: &str) -> Vec<ForecastJson> {
    lines
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

fn read_all(files: &[PathBuf]) -> (Vec<ForecastJson>, Vec<StatusJson>) {
    let (mut f, mut s) = (Vec::new(), Vec::new());
    for file in files {
        let v = Voyage::read(file).unwrap();
        f.extend(v.forecasts);
        s.extend(v.statuses);
    }
    (f, s)
}

/// The test process as the ship: a publisher of ship states and wave fields on prefix `p`,
/// once the daemon has subscribed.
struct Ship {
    _node: iceoryx2::node::Node<ipc::Svc>,
    ships: Sender<ShipState>,
    waves: Sender<WaveField>,
}

impl Ship {
    fn new(p: &str) -> Self {
        let node = ipc::node("shipcast-test-ship").unwrap();
        let names = Names::new(p);
        let s = ipc::stream::<ShipState>(&node, &names.ship_state(), Direction::Input).unwrap();
        let w = ipc::stream::<WaveField>(&node, &names.wave_field(), Direction::Input).unwrap();
        let t0 = Instant::now();
        while s.subscribers() == 0 || w.subscribers() == 0 {
            assert!(t0.elapsed() < Duration::from_secs(60), "no daemon");
            std::thread::sleep(Duration::from_millis(20));
        }
        Self {
            ships: s.sender().unwrap(),
            waves: w.sender().unwrap(),
            _node: node,
        }
    }
}

fn field(seed: u64, t: f64) -> WaveField {
    let mut sc = Scenario::builtin("course-keeping").unwrap();
    sc.config.duration = 10.0;
    let f = sc.field(seed, 0).unwrap();
    WaveField::try_from(&shipcast::waves::wire::field_json(&f, seed, t)).unwrap()
}

fn state(seq: u64, t: f64) -> ShipState {
    ShipState {
        seq,
        t,
        x: 10.0 * t,
        u: 10.0,
        validity: msg::validity::ALL,
        ..ShipState::default()
    }
}

/// Paced well below what the daemon consumes (its buffer holds 16 samples).
fn pace() {
    std::thread::sleep(Duration::from_millis(25));
}

/// The processes of a test, killed (SIGKILL) if it panics, so that none outlives it (a live
/// daemon, a replay of a long voyage, a busy loop).
#[derive(Default)]
struct KillOnPanic(std::cell::RefCell<Vec<u32>>);

impl KillOnPanic {
    fn watch(&self, c: &Child) {
        self.0.borrow_mut().push(c.id());
    }
}

impl Drop for KillOnPanic {
    fn drop(&mut self) {
        if std::thread::panicking() {
            for pid in self.0.borrow().iter() {
                // SAFETY: kill(2) on a pid this test spawned (at worst already reaped).
                unsafe { libc::kill(*pid as libc::pid_t, libc::SIGKILL) };
            }
        }
    }
}

/// A course-keeping voyage of the reference scenario (seed 11, run 0) lasting `secs`.
fn long_voyage(dir: &Path, secs: f64) -> PathBuf {
    let mut sc = Scenario::builtin("course-keeping").unwrap();
    sc.config.duration = secs;
    let run = sc.run(11, 0).unwrap();
    let path = dir.join("long.mcap");
    shipcast::voyage::write_voyage(&path, &sc, 11, 0, &run).unwrap();
    path
}

/// A count from the environment (the campaign's long runs), else `default` (CI).
fn env_count(key: &str, default: usize) -> usize {
    std::env::var(key)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}
