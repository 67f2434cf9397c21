//! Helpers shared by the tests that run `shipcast` processes: spawning `serve`, `replay` and
//! friends with logs to files, waiting for them, and reading what they recorded.
#![allow(dead_code)] // each test binary uses a different subset

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use shipcast::msg::ForecastJson;
use shipcast::train::dataset::VoyageData;
use shipcast::vessel::scenario::Scenario;
use shipcast::voyage::Voyage;
use shipcast::workflow::{self, EnsembleConfig};

pub const BIN: &str = env!("CARGO_BIN_EXE_shipcast");

/// The tests here run one at a time: iceoryx2 cleans up dead nodes when other nodes start,
/// so a parallel test could remove the killed publisher before the daemon under test finds it.
pub static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());

pub fn serial() -> std::sync::MutexGuard<'static, ()> {
    SERIAL.lock().unwrap_or_else(|e| e.into_inner())
}
pub const MODEL: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/config/models/course-keeping");

pub fn prefix(test: &str) -> String {
    format!("shipcast-test-{}-{test}/", std::process::id())
}

/// A 60 s course-keeping voyage of the reference scenario (seed 11, run 0).
pub fn voyage(dir: &Path) -> PathBuf {
    let mut sc = Scenario::builtin("course-keeping").unwrap();
    sc.config.duration = 60.0;
    let run = sc.run(11, 0).unwrap();
    let path = dir.join("ck.mcap");
    shipcast::voyage::write_voyage(&path, &sc, 11, 0, &run).unwrap();
    path
}

pub fn spawn(args: &[&str], log: &Path) -> Child {
    Command::new(BIN)
        .args(args)
        .env("RUST_LOG", "shipcast=info")
        .stdout(Stdio::piped())
        .stderr(std::fs::File::create(log).unwrap())
        .spawn()
        .unwrap()
}

/// Starts `shipcast replay` of `voyage` on prefix `p` at `speed`, from data time `from`.
pub fn spawn_replay(voyage: &Path, p: &str, speed: &str, from: Option<f64>, log: &Path) -> Child {
    spawn_replay_with(voyage, p, speed, from, &[], log)
}

/// [`spawn_replay`] with more of replay's flags (`extra`, e.g. `--flow-control`).
pub fn spawn_replay_with(
    voyage: &Path,
    p: &str,
    speed: &str,
    from: Option<f64>,
    extra: &[&str],
    log: &Path,
) -> Child {
    let mut args = vec!["replay".to_owned(), voyage.display().to_string()];
    args.extend(["--prefix", p, "--speed", speed].map(str::to_owned));
    if let Some(t) = from {
        args.extend(["--from".to_owned(), t.to_string()]);
    }
    args.extend(extra.iter().map(|a| a.to_string()));
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    spawn(&args, log)
}

/// Starts `shipcast serve` with the bundled course-keeping model on prefix `p`.
pub fn spawn_serve(
    p: &str,
    clock: &str,
    members: usize,
    horizon: usize,
    ticks: Option<u64>,
    rec: &Path,
    log: &Path,
) -> Child {
    let model = Path::new(MODEL);
    spawn_serve_with(p, model, clock, members, horizon, ticks, rec, log)
}

/// Starts `shipcast serve` with the model in `model` on prefix `p`, N = `members`, H =
/// `horizon`, recording into `rec`, stopping after `ticks` ticks if given.
#[allow(clippy::too_many_arguments)]
pub fn spawn_serve_with(
    p: &str,
    model: &Path,
    clock: &str,
    members: usize,
    horizon: usize,
    ticks: Option<u64>,
    rec: &Path,
    log: &Path,
) -> Child {
    let (m, h) = (members.to_string(), horizon.to_string());
    let mut args = vec![
        "serve",
        "--model",
        model.to_str().unwrap(),
        "--prefix",
        p,
        "--clock",
        clock,
        "--members",
        &m,
        "--horizon",
        &h,
        "--record-dir",
        rec.to_str().unwrap(),
    ];
    let t = ticks.map(|t| t.to_string());
    if let Some(t) = &t {
        args.extend(["--ticks", t.as_str()]);
    }
    spawn(&args, log)
}

/// Starts a lockstep `shipcast serve` with the bundled course-keeping model, N = 4, H =
/// `horizon`, the `[reconstruction]` section given (written into `dir/serve.toml`), on prefix
/// `p`, recording into `rec`, stopping after `ticks` ticks.
pub fn spawn_reconstructing_serve(
    dir: &Path,
    reconstruction: shipcast::daemon::config::ReconstructionSection,
    p: &str,
    horizon: usize,
    ticks: u64,
    rec: &Path,
    log: &Path,
) -> Child {
    let c = shipcast::daemon::config::ServeConfig {
        reconstruction,
        ..Default::default()
    };
    let config = dir.join("serve.toml");
    std::fs::write(&config, toml::to_string(&c).unwrap()).unwrap();
    let (h, t) = (horizon.to_string(), ticks.to_string());
    spawn(
        &[
            "serve",
            "--config",
            config.to_str().unwrap(),
            "--model",
            MODEL,
            "--prefix",
            p,
            "--clock",
            "lockstep",
            "--members",
            "4",
            "--horizon",
            &h,
            "--record-dir",
            rec.to_str().unwrap(),
            "--ticks",
            &t,
        ],
        log,
    )
}

pub fn wait(
    child: &mut Child,
    within: Duration,
    what: &str,
    log: &Path,
) -> std::process::ExitStatus {
    let t0 = Instant::now();
    loop {
        if let Some(s) = child.try_wait().unwrap() {
            return s;
        }
        if t0.elapsed() > within {
            let _ = child.kill();
            panic!(
                "{what} still running after {within:?}; log:\n{}",
                std::fs::read_to_string(log).unwrap_or_default()
            );
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Waits until the daemon says it has opened every service (so this process does not create
/// them at the same instant).
pub fn wait_listening(log: &Path) {
    wait_for(
        || std::fs::read_to_string(log).is_ok_and(|l| l.contains("listening on")),
        "the daemon's \"listening on\" line",
    );
}

pub fn wait_for(mut ready: impl FnMut() -> bool, what: &str) {
    let t0 = Instant::now();
    while !ready() {
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "{what}: not there after 60 s"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Replays `voyage` at full speed without its `/wave_field` into a `serve` (lockstep, already
/// listening on prefix `p`, so it forecasts from the waves it reconstructs from what is left),
/// waits for both to exit successfully (serve within `serve_within`) and reads back the one
/// recording in `rec`.
pub fn replay_without_field(
    serve: &mut Child,
    serve_log: &Path,
    serve_within: Duration,
    voyage: &Path,
    p: &str,
    rec: &Path,
) -> Voyage {
    let replay_log = serve_log.with_file_name("replay.log");
    let v = voyage.display().to_string();
    let args = [
        "replay",
        &v,
        "--prefix",
        p,
        "--speed",
        "max",
        "--without",
        "wave_field",
    ];
    let mut replay = spawn(&args, &replay_log);
    let status = wait(serve, serve_within, "serve", serve_log);
    let log = std::fs::read_to_string(serve_log).unwrap();
    assert!(status.success(), "serve failed: {log}");
    let rstatus = wait(&mut replay, Duration::from_secs(30), "replay", &replay_log);
    let replay_text = std::fs::read_to_string(&replay_log).unwrap();
    assert!(rstatus.success(), "replay failed: {replay_text}");
    let files = recordings(rec);
    assert_eq!(files.len(), 1, "{files:?}");
    Voyage::read(&files[0]).unwrap()
}

pub fn recordings(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "mcap"))
        .collect();
    v.sort();
    v
}

pub fn python_reads(file: &Path) {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/mcap_reader/read_voyage.py");
    let out = Command::new("python3")
        .arg(&script)
        .arg(file)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "the Python mcap reader rejects {}: {}{}",
        file.display(),
        String::from_utf8_lossy(&out.stderr),
        String::from_utf8_lossy(&out.stdout)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for topic in ["/forecast", "/status", "/ship_state", "/wave_field"] {
        assert!(
            v["channels"][topic]["messages"].as_u64().unwrap_or(0) > 0,
            "{topic} missing in {v:#}"
        );
    }
}

/// Requires every nowcast in `forecasts` (one per tick from t = 0) to equal, bit for bit, the
/// offline MC-dropout prediction of `voyage` with the model in `model_dir`, `members` members
/// and seed 0: the path `shipcast evaluate` takes. The mean always; the σ while the forecast
/// warms up, and after it up to the live verification's adaptive scale (a positive factor
/// within its bounds: the scale is exactly 1 until the first forecast after the warm-up has
/// come true).
pub fn assert_nowcasts_are_offline(
    forecasts: &[ForecastJson],
    voyage: &Path,
    model_dir: &Path,
    members: usize,
) {
    let model = shipcast::model::dir::load(model_dir).unwrap();
    let data = VoyageData::from_voyage(Voyage::read(voyage).unwrap()).unwrap();
    let offline =
        workflow::predict_voyages(&model, &[data], &EnsembleConfig { members, seed: 0 }).unwrap();
    assert!(forecasts.len() * 6 <= offline[0].mean.len());
    for (i, f) in forecasts.iter().enumerate() {
        for d in 0..6 {
            assert_eq!(
                f.dofs[d].nowcast_mean,
                offline[0].mean[i * 6 + d],
                "tick {i} dof {d}"
            );
            let (live, off) = (f.dofs[d].nowcast_std, offline[0].std[i * 6 + d]);
            if f.quality.iter().any(|q| q == "warming_up") {
                assert_eq!(live, off, "tick {i} dof {d}");
            } else {
                let scale = live / off;
                assert!(
                    (0.25..=100.0).contains(&scale) || live == off,
                    "tick {i} dof {d}: σ {live} against the offline {off}"
                );
            }
        }
    }
}

/// Sends `sig` (`libc::SIGTERM`, `SIGKILL`, `SIGINT`) to the child process.
pub fn signal(child: &Child, sig: libc::c_int) {
    // SAFETY: kill(2) with the pid of our own child, not reaped yet.
    let r = unsafe { libc::kill(child.id() as libc::pid_t, sig) };
    assert_eq!(r, 0, "kill({}, {sig})", child.id());
}

/// Sends `sig` to the daemon `serve` and waits (at most 10 s) for it to exit: the seconds it
/// took and its log. Fails, showing the log, unless it exited 0.
pub fn stop(serve: &mut Child, sig: libc::c_int, log: &Path) -> (f64, String) {
    stop_within(serve, sig, log, Duration::from_secs(10))
}

/// [`stop`] with another limit on the exit.
pub fn stop_within(
    serve: &mut Child,
    sig: libc::c_int,
    log: &Path,
    within: Duration,
) -> (f64, String) {
    let t0 = Instant::now();
    signal(serve, sig);
    let what = format!("serve after signal {sig}");
    let status = wait(serve, within, &what, log);
    let exit_s = t0.elapsed().as_secs_f64();
    let text = std::fs::read_to_string(log).unwrap_or_default();
    assert!(status.success(), "serve exit {status:?}: {text}");
    (exit_s, text)
}

/// Sends `sig` to the child's process group (what a terminal's Ctrl-C does to a foreground job).
pub fn signal_group(child: &Child, sig: libc::c_int) {
    // SAFETY: kill(2) on the process group our own child leads.
    let r = unsafe { libc::kill(-(child.id() as libc::pid_t), sig) };
    assert_eq!(r, 0, "kill(-{}, {sig})", child.id());
}

/// The project's Python client (`clients/python/shipcast_client.py`) with `args`.
pub fn python_client(args: &[&str]) -> Command {
    let mut c = Command::new("python3");
    c.arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("clients/python/shipcast_client.py"))
        .args(args);
    c
}

/// The Python client's `--layout` (JSON): per payload type name, its ctypes size, alignment
/// and field offsets, for [`check_layout!`].
pub fn python_layouts() -> serde_json::Value {
    let out = python_client(&["--layout"]).output().unwrap();
    assert!(
        out.status.success(),
        "shipcast_client.py --layout failed (the iceoryx2 bindings: run the tests through scripts/test): {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

/// `check_layout!(layouts, Type, "type name", [fields…])`: the Python mirror of `Type` in
/// `layouts` ([`python_layouts`]) has its size, alignment and exactly these fields at its
/// offsets (iceoryx2 matches on type name, size and alignment only; the fields must agree too).
#[allow(unused_macros)] // the test binaries that check no layout
macro_rules! check_layout {
    ($v:expr, $t:ty, $name:literal, [$($f:ident),* $(,)?]) => {{
        let l = &$v[$name];
        assert_eq!(l["size"], std::mem::size_of::<$t>(), "{} size", $name);
        assert_eq!(l["align"], std::mem::align_of::<$t>(), "{} alignment", $name);
        let fields = l["fields"].as_object().unwrap();
        let rust = [$((stringify!($f), std::mem::offset_of!($t, $f))),*];
        assert_eq!(fields.len(), rust.len(), "{} field count", $name);
        for (f, off) in rust {
            assert_eq!(fields[f], off, "{}.{f} offset", $name);
        }
    }};
}
#[allow(unused_imports)] // the test binaries that check no layout
pub(crate) use check_layout;

/// A lockstep `serve` (already listening, its log `serve_log`) watched live by the Python
/// client started with `client_args`: once the client has subscribed, `voyage` is replayed at
/// full speed on prefix `p` until `serve` exits (within `limits.0`) and the client has done
/// (within `limits.1`); both must succeed. Returns the client's stdout, read as it comes (a
/// full pipe would stall it). Logs go to `dir`.
pub fn watched_by_python(
    serve: &mut Child,
    serve_log: &Path,
    client_args: &[&str],
    p: &str,
    voyage: &Path,
    dir: &Path,
    limits: (Duration, Duration),
) -> String {
    use std::io::Read;
    let client_log = dir.join("client.log");
    let mut py = python_client(client_args)
        .stdout(Stdio::piped())
        .stderr(std::fs::File::create(&client_log).unwrap())
        .spawn()
        .unwrap();
    wait_for(
        || std::fs::read_to_string(&client_log).is_ok_and(|l| l.contains("subscribed")),
        "the Python client's subscription",
    );
    let mut py_out = py.stdout.take().unwrap();
    let reader = std::thread::spawn(move || {
        let mut s = String::new();
        py_out.read_to_string(&mut s).unwrap();
        s
    });
    let replay_log = dir.join("replay.log");
    let mut replay = spawn_replay(voyage, p, "max", None, &replay_log);
    let status = wait(serve, limits.0, "serve", serve_log);
    assert!(
        status.success(),
        "serve failed: {}",
        std::fs::read_to_string(serve_log).unwrap()
    );
    let pstatus = wait(&mut py, limits.1, "the Python client", &client_log);
    let lines = reader.join().unwrap();
    let _ = wait(&mut replay, Duration::from_secs(30), "replay", &replay_log);
    assert!(
        pstatus.success(),
        "the Python client failed: {}",
        std::fs::read_to_string(&client_log).unwrap()
    );
    lines
}

/// The envelope sweep (`config/scenarios/envelope/sweep.toml`) with its scenario paths made
/// absolute (so it runs from a temporary directory) and each `(from, to)` replaced, for tests
/// that shrink the grid. Panics when a `from` is not in the file, so a test cannot silently
/// run the full grid after the file changed.
pub fn sweep_with(edits: &[(&str, &str)]) -> String {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let scenarios = format!("\"{}/", root.join("config/scenarios").display());
    let mut all = vec![("\"../", scenarios.as_str())];
    all.extend_from_slice(edits);
    edited("config/scenarios/envelope/sweep.toml", &all)
}

/// The project file `path` (relative to the checkout) with each `(from, to)` replaced; panics
/// when a `from` is not in it, so a test that shrinks a bundled config (a sweep, a training
/// recipe) cannot silently run it full size after the file changed.
pub fn edited(path: &str, edits: &[(&str, &str)]) -> String {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut text =
        std::fs::read_to_string(root.join(path)).unwrap_or_else(|e| panic!("{path}: {e}"));
    for (from, to) in edits {
        assert!(text.contains(from), "{path} no longer has {from:?}");
        text = text.replace(from, to);
    }
    text
}

/// A lockstep `serve` (N 2, H 2, the bundled model) of `ticks` ticks recording into
/// `dir/rec`, fed by the test itself: a publisher of ship states and one of `T` on the input
/// `topic` (e.g. the wave records), once the daemon has subscribed to both.
pub struct Fed<T: std::fmt::Debug + iceoryx2::prelude::ZeroCopySend + 'static> {
    pub serve: Child,
    pub log: PathBuf,
    pub rec: PathBuf,
    pub ticks: usize,
    pub ships: shipcast::daemon::ipc::Sender<shipcast::msg::ShipState>,
    pub other: shipcast::daemon::ipc::Sender<T>,
    _node: iceoryx2::node::Node<shipcast::daemon::ipc::Svc>,
}

impl<T: std::fmt::Debug + iceoryx2::prelude::ZeroCopySend + 'static> Fed<T> {
    pub fn start(
        dir: &Path,
        test: &str,
        ticks: usize,
        topic: impl Fn(&shipcast::daemon::ipc::Names) -> String,
    ) -> Self {
        use shipcast::daemon::ipc::{self, Direction, Names};
        let rec = dir.join("rec");
        let log = dir.join("serve.log");
        let p = prefix(test);
        let serve = spawn_serve(&p, "lockstep", 2, 2, Some(ticks as u64), &rec, &log);
        wait_listening(&log);
        let node = ipc::node(&format!("shipcast-test-{test}")).unwrap();
        let names = Names::new(&p);
        let ships = ipc::stream(&node, &names.ship_state(), Direction::Input).unwrap();
        let other = ipc::stream::<T>(&node, &topic(&names), Direction::Input).unwrap();
        wait_for(
            || ships.subscribers() > 0 && other.subscribers() > 0,
            "the daemon subscribing to its inputs",
        );
        Self {
            serve,
            log,
            rec,
            ticks,
            ships: ships.sender().unwrap(),
            other: other.sender().unwrap(),
            _node: node,
        }
    }

    /// Sends a still ship state `seq` at data time `seq · 0.5 s`, then waits a little (the
    /// daemon takes its inputs in the order they arrive).
    pub fn ship(&self, seq: u64) {
        self.ships
            .send(&shipcast::msg::ShipState {
                seq,
                t: seq as f64 * 0.5,
                validity: shipcast::msg::validity::ALL,
                ..shipcast::msg::ShipState::default()
            })
            .unwrap();
        pace();
    }

    /// Sends the ship states from `seq` 1 on until the daemon has ticked its `ticks`, waits for
    /// it to exit (successfully, or the test fails with its log) and reads its recording and
    /// its log.
    pub fn finish(mut self) -> (Voyage, String) {
        for i in 1..self.ticks as u64 + 2 {
            self.ship(i);
        }
        let status = wait(&mut self.serve, Duration::from_secs(60), "serve", &self.log);
        let log = std::fs::read_to_string(&self.log).unwrap();
        assert!(status.success(), "serve failed: {log}");
        (Voyage::read(&recordings(&self.rec)[0]).unwrap(), log)
    }
}

/// The pause between two messages a test publishes itself.
pub fn pace() {
    std::thread::sleep(Duration::from_millis(25));
}
