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

mod common;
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

#[test]
fn a_failed_tick_is_skipped_counted_and_publishes_nothing() {
    let _serial = serial();
    let dir = tempfile::tempdir().unwrap();
    let path = voyage(dir.path());
    let rec = dir.path().join("rec");
    let p = prefix("tickfail");
    let serve_log = dir.path().join("serve.log");
    let ticks = 12;
    let mut serve = spawn_env(
        &serve_args(&p, "lockstep", "12", &rec),
        &[("SHIPCAST_FAULT_TICKS", "3,4,9")],
        &serve_log,
    );
    wait_listening(&serve_log);
    let (mut watch, out) = spawn_watch(&p, ticks - 3, 60.0, &dir.path().join("watch.log"));
    let replay_log = dir.path().join("replay.log");
    let mut replay = spawn_replay(&path, &p, "max", None, &replay_log);
    let status = wait(&mut serve, Duration::from_secs(60), "serve", &serve_log);
    let log = std::fs::read_to_string(&serve_log).unwrap();
    assert!(
        status.success(),
        "serve must go on after failed ticks: {log}"
    );
    let _ = wait(&mut watch, Duration::from_secs(30), "watch", &serve_log);
    let _ = replay.kill();
    let _ = replay.wait();
    let received = parse_forecasts(&out.join().unwrap());
    // Published: the 9 good ticks, never a default (seq 0 / t 0 / all zero) forecast.
    assert_eq!(received.len(), ticks - 3);
    let times: Vec<f64> = received.iter().map(|f| f.t).collect();
    assert_eq!(
        times,
        [0.0, 0.5, 2.0, 2.5, 3.0, 3.5, 4.5, 5.0, 5.5],
        "ticks 3, 4 and 9 (t = 1, 1.5, 4 s) publish nothing"
    );
    assert!(
        received
            .iter()
            .all(|f| f.validate().is_ok() && f.members == 4)
    );
    let seqs: Vec<u64> = received.iter().map(|f| f.seq).collect();
    assert!(seqs.windows(2).all(|w| w[1] > w[0]), "{seqs:?}");
    // Counted and logged; the recording holds exactly what was published.
    let (forecasts, statuses) = read_all(&recordings(&rec));
    assert_eq!(forecasts, received);
    let last = statuses.last().unwrap();
    assert_eq!(last.ticks, ticks as u64);
    assert_eq!(last.tick_failures, 3);
    assert_eq!(last.forecasts, ticks as u64 - 3);
    assert!(log.contains("tick t = 1 s failed"), "{log}");
}

/// A live tick that takes 3 s (six periods; `SHIPCAST_FAULT_STALL`, as a tick starved of the
/// CPU): the ticks that fell due meanwhile are caught up (their ensemble step taken, nothing
/// published, counted in `ticks_caught_up`) and the next forecast is on the data clock again,
/// instead of every later forecast being seconds late. The LSTM missed no step: the warm-up
/// count goes down by one per period across the gap.
#[test]
fn a_live_daemon_that_fell_behind_catches_up_instead_of_publishing_late() {
    let _serial = serial();
    let dir = tempfile::tempdir().unwrap();
    let rec = dir.path().join("rec");
    let p = prefix("catchup");
    let serve_log = dir.path().join("serve.log");
    // Shedding off: overtaken ticks are caught up without a forecast (with it on they are
    // published at the least work: `an_overloaded_live_daemon_sheds_work…`).
    let config = dir.path().join("serve.toml");
    std::fs::write(&config, "[shed]\nenabled = false\n").unwrap();
    let mut args = serve_args(&p, "live", "", &rec);
    args.extend(["--config", config.to_str().unwrap()]);
    let mut serve = spawn_env(&args, &[("SHIPCAST_FAULT_STALL", "5:3.0")], &serve_log);
    wait_listening(&serve_log);
    let ship = Ship::new(&p);
    ship.waves.send(&field(3, 0.0)).unwrap();
    pace();
    // Real time: one state per 0.5 s, each sent when its time comes.
    let t0 = Instant::now();
    let n = 24u64;
    for i in 0..n {
        let at = Duration::from_millis(500 * i);
        if let Some(wait) = at.checked_sub(t0.elapsed()) {
            std::thread::sleep(wait);
        }
        ship.ships.send(&state(i, i as f64 * 0.5)).unwrap();
    }
    // Less than a period (and its live latency) after the last state: no dead-reckoned tick.
    std::thread::sleep(Duration::from_millis(300));
    stop_within(
        &mut serve,
        libc::SIGTERM,
        &serve_log,
        Duration::from_secs(30),
    );
    let log = std::fs::read_to_string(&serve_log).unwrap();
    let (forecasts, statuses) = read_all(&recordings(&rec));
    let last = statuses.last().unwrap();
    let times: Vec<f64> = forecasts.iter().map(|f| f.t).collect();
    // The stalled tick is the 5th (t = 2 s); the states of t = 2.5 … 5 s arrive while it runs.
    let gaps: Vec<(f64, f64)> = times
        .windows(2)
        .filter(|w| w[1] - w[0] > 0.5 + 1e-9)
        .map(|w| (w[0], w[1]))
        .collect();
    assert_eq!(gaps.len(), 1, "one gap, after the stalled tick: {times:?}");
    let (before, after) = gaps[0];
    assert_eq!(before, 2.0, "{times:?}");
    let skipped = ((after - before) / 0.5).round() as u64 - 1;
    assert!(
        (4..=6).contains(&skipped),
        "{skipped} ticks caught up after a 3 s stall: {times:?}"
    );
    assert_eq!(last.ticks_caught_up, skipped, "{log}");
    assert!(last.late_ticks >= 1);
    assert_eq!(last.forecasts, last.ticks);
    assert_eq!(
        last.ticks + last.ticks_caught_up,
        n,
        "every tick of the 0.5 s grid stepped: {times:?}"
    );
    // The LSTM stepped through the gap: the warm-up count fell by one per period.
    let w = |t: f64| {
        forecasts
            .iter()
            .find(|f| f.t == t)
            .map(|f| f.warmup_remaining)
            .unwrap()
    };
    assert_eq!(w(before) - w(after), skipped as u32 + 1);
    assert!(
        log.contains("behind the data clock: tick t = 2.5 s overtaken"),
        "{log}"
    );
}

/// A live daemon fed faster than it can compute: SHIPCAST_OVERLOAD_MEMBERS members (64 in CI)
/// and 120 steps (300-470 ms a tick here) with the ship states at SHIPCAST_OVERLOAD times
/// real time (4 in CI: a tick due every 125 ms) for SHIPCAST_OVERLOAD_S s of wall time (15). It sheds work instead of falling
/// behind: every tick of the data publishes a forecast (none caught up without one), every
/// ship state sent is taken (none refused, none lost), no new time line, one recording file,
/// the forecasts made with less work flagged `load_shed` and `/status` saying what was shed.
#[test]
fn an_overloaded_live_daemon_sheds_work_and_publishes_every_tick() {
    let _serial = serial();
    let factor = env_count("SHIPCAST_OVERLOAD", 4) as f64;
    let members = env_count("SHIPCAST_OVERLOAD_MEMBERS", 64).to_string();
    let wall_s = env_count("SHIPCAST_OVERLOAD_S", 15) as f64;
    let dir = tempfile::tempdir().unwrap();
    let rec = dir.path().join("rec");
    let p = prefix("overload");
    let log = dir.path().join("serve.log");
    let args = serve_args_sized(&p, "live", "", &rec, &members, "120");
    let mut serve = spawn_env(&args, &[], &log);
    wait_listening(&log);
    let ship = Ship::new(&p);
    ship.waves.send(&field(3, 0.0)).unwrap();
    pace();
    let n = (wall_s * factor * 2.0) as u64;
    let t0 = Instant::now();
    for i in 0..n {
        let at = Duration::from_secs_f64(0.5 * i as f64 / factor);
        if let Some(wait) = at.checked_sub(t0.elapsed()) {
            std::thread::sleep(wait);
        }
        ship.ships.send(&state(i, i as f64 * 0.5)).unwrap();
    }
    let sent_for = t0.elapsed().as_secs_f64();
    // Time for the last ticks to run before the stop.
    std::thread::sleep(Duration::from_millis(1500));
    stop_within(&mut serve, libc::SIGTERM, &log, Duration::from_secs(30));
    let text = std::fs::read_to_string(&log).unwrap();
    let files = recordings(&rec);
    let (forecasts, statuses) = read_all(&files);
    let v = Voyage::read(&files[0]).unwrap();
    let last = statuses.last().unwrap();
    let shed: Vec<&ForecastJson> = forecasts
        .iter()
        .filter(|f| f.quality.iter().any(|q| q == "load_shed"))
        .collect();
    let fewest = forecasts.iter().map(|f| f.members).min().unwrap_or(0);
    println!(
        "R15: N {members}, {n} states at {factor}x real time in {sent_for:.1} s: {} forecasts for {} ticks, {} caught up, {} with less work (fewest members {fewest}, shortest horizon {}), demand {:.2} at the stop, {} ship states recorded, {} rejected, {} resyncs, {} files",
        last.forecasts,
        last.ticks,
        last.ticks_caught_up,
        last.ticks_shed,
        forecasts.iter().map(|f| f.horizon).min().unwrap_or(0),
        last.demand,
        v.ship_states.len(),
        last.ship_state_rejected.values().sum::<u64>(),
        last.resyncs,
        files.len()
    );
    assert_eq!(files.len(), 1, "one recording file: {text}");
    assert_eq!(last.resyncs, 0, "{text}");
    assert_eq!(last.ship_state_rejected.values().sum::<u64>(), 0, "{text}");
    assert_eq!(
        v.ship_states.len() as u64,
        n,
        "every ship state sent is taken: {text}"
    );
    assert_eq!(last.ticks_caught_up, 0);
    assert_eq!(last.forecasts, last.ticks);
    let times: Vec<f64> = forecasts.iter().map(|f| f.t).collect();
    assert!(
        times.windows(2).all(|w| (w[1] - w[0] - 0.5).abs() < 1e-9),
        "a forecast every tick: {times:?}"
    );
    assert!(
        !shed.is_empty() && last.ticks_shed == shed.len() as u64,
        "{text}"
    );
    let configured: u32 = members.parse().unwrap();
    assert!(
        shed.iter()
            .all(|f| f.members < configured || f.horizon < 120)
    );
    assert!(fewest < configured);
    assert!(
        text.contains("shedding work to keep the deadline"),
        "{text}"
    );
    for line in text
        .lines()
        .filter(|l| l.contains("shedding work") || l.contains("work restored"))
    {
        println!("{line}");
    }
}

/// A model whose output scale is absurd (a corrupt or mistrained scaler): every forecast it
/// makes is beyond physical bounds, so none is published or recorded; all are counted.
#[test]
fn forecasts_failing_the_output_check_are_withheld() {
    let _serial = serial();
    let dir = tempfile::tempdir().unwrap();
    let path = voyage(dir.path());
    let model = dir.path().join("model");
    std::fs::create_dir(&model).unwrap();
    std::fs::copy(
        Path::new(MODEL).join("weights.safetensors"),
        model.join("weights.safetensors"),
    )
    .unwrap();
    let mut meta: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(Path::new(MODEL).join("model.json")).unwrap(),
    )
    .unwrap();
    for s in meta["scaler_y"]["std"].as_array_mut().unwrap() {
        *s = serde_json::json!(s.as_f64().unwrap() * 1e6);
    }
    std::fs::write(model.join("model.json"), meta.to_string()).unwrap();
    let rec = dir.path().join("rec");
    let p = prefix("withheld");
    let serve_log = dir.path().join("serve.log");
    let mut args = serve_args(&p, "lockstep", "8", &rec);
    args[2] = model.to_str().unwrap();
    let mut serve = spawn_env(&args, &[], &serve_log);
    wait_listening(&serve_log);
    let (mut watch, out) = spawn_watch(&p, 1, 5.0, &dir.path().join("watch.log"));
    let replay_log = dir.path().join("replay.log");
    let mut replay = spawn_replay(&path, &p, "max", None, &replay_log);
    let status = wait(&mut serve, Duration::from_secs(60), "serve", &serve_log);
    let log = std::fs::read_to_string(&serve_log).unwrap();
    assert!(status.success(), "{log}");
    let _ = wait(&mut watch, Duration::from_secs(30), "watch", &serve_log);
    let _ = replay.kill();
    let _ = replay.wait();
    let received = parse_forecasts(&out.join().unwrap());
    assert!(received.is_empty(), "published: {:?}", received[0].dofs[2]);
    let (forecasts, statuses) = read_all(&recordings(&rec));
    assert!(forecasts.is_empty());
    let last = statuses.last().unwrap();
    assert_eq!(
        (last.ticks, last.forecasts, last.forecasts_withheld),
        (8, 0, 8)
    );
    assert!(log.contains("withheld (not published)"), "{log}");
}

/// `validity` without the position bits: the state is accepted (and recorded) but its x, y
/// are not the pose; the last valid pose is dead reckoned and the forecasts say stale.
#[test]
fn a_ship_state_without_a_valid_pose_is_not_used_as_the_pose() {
    let _serial = serial();
    let dir = tempfile::tempdir().unwrap();
    let rec = dir.path().join("rec");
    let p = prefix("validity");
    let serve_log = dir.path().join("serve.log");
    let mut serve = spawn_env(&serve_args(&p, "lockstep", "12", &rec), &[], &serve_log);
    wait_listening(&serve_log);
    let ship = Ship::new(&p);
    ship.waves.send(&field(3, 0.0)).unwrap();
    pace();
    for i in 0..14u64 {
        let t = i as f64 * 0.5;
        let mut s = state(i, t);
        if (4..10).contains(&i) {
            // A GNSS outage: position and yaw flagged invalid, the numbers are garbage.
            s.validity = msg::validity::ALL & !(msg::validity::POSITION_XY | msg::validity::YAW);
            s.x = 1e6;
            s.yaw = 3.0;
        }
        ship.ships.send(&s).unwrap();
        pace();
    }
    let status = wait(&mut serve, Duration::from_secs(60), "serve", &serve_log);
    assert!(status.success());
    let (forecasts, statuses) = read_all(&recordings(&rec));
    assert_eq!(forecasts.len(), 12);
    let stale: Vec<bool> = forecasts
        .iter()
        .map(|f| f.quality.iter().any(|q| q == "stale_ship_state"))
        .collect();
    // Invalid from t = 2 s; stale once the valid pose (t = 1.5 s) is older than 0.75 s.
    assert_eq!(
        stale,
        [
            false, false, false, false, false, true, true, true, true, true, false, false
        ],
        "{:?}",
        forecasts
            .iter()
            .map(|f| (f.t, &f.quality))
            .collect::<Vec<_>>()
    );
    let last = statuses.last().unwrap();
    assert_eq!(last.ship_state_pose_invalid, 6);
    assert_eq!(last.ship_state_accepted, 12);
    let age: Vec<f64> = statuses.iter().map(|s| s.ship_state_age.unwrap()).collect();
    assert_eq!(
        age[7], 2.0,
        "the pose used at t = 3.5 s is the one of t = 1.5 s"
    );
}

/// Jumps injected into the ship state stream (SHIPCAST_JUMPS of each kind, 8 in CI; the
/// campaign's R14 1000): a position 5,000 km off, the yaw 500 rad off, a state stamped 9 s
/// ahead, one after each genuine state. None is taken: every forecast equals the clean run's
/// bit for bit, the one after each injection is flagged `degraded` (and no other), each is
/// counted by reason, the first of each kind is in the log, the recording's data times
/// strictly increase in one file. Then a GNSS reset that persists: followed as a new time
/// line, nothing published from it marked good.
#[test]
fn implausible_jumps_are_never_taken_and_a_persisting_one_starts_a_new_time_line() {
    let _serial = serial();
    let per_kind = env_count("SHIPCAST_JUMPS", 8);
    let n = 3 * per_kind as u64 + 4;
    let ticks = (n - 2).to_string();
    let run = |name: &str, inject: bool| {
        let dir = tempfile::tempdir().unwrap();
        let rec = dir.path().join("rec");
        let p = prefix(name);
        let log = dir.path().join("serve.log");
        let mut serve = spawn_env(&serve_args(&p, "lockstep", &ticks, &rec), &[], &log);
        wait_listening(&log);
        let ship = Ship::new(&p);
        ship.waves.send(&field(3, 0.0)).unwrap();
        pace();
        let mut seq = 0;
        let mut injected = Vec::new();
        for i in 0..n {
            let t = i as f64 * 0.5;
            ship.ships.send(&state(seq, t)).unwrap();
            seq += 1;
            pace();
            if inject && (1..n - 2).contains(&i) && injected.len() < 3 * per_kind {
                let mut bad = state(seq, t + 0.25);
                match injected.len() % 3 {
                    0 => bad.x += 5.0e6,
                    1 => bad.yaw += 500.0,
                    _ => bad.t = t + 9.0,
                }
                ship.ships.send(&bad).unwrap();
                seq += 1;
                injected.push(t + 0.5);
                pace();
            }
        }
        let status = wait(&mut serve, Duration::from_secs(600), "serve", &log);
        assert!(status.success());
        let files = recordings(&rec);
        let v = Voyage::read(&files[0]).unwrap();
        (
            files.len(),
            v,
            injected,
            std::fs::read_to_string(&log).unwrap(),
        )
    };
    let (_, clean, _, _) = run("jumps-clean", false);
    let (files, hit, injected, log) = run("jumps", true);
    assert_eq!(injected.len(), 3 * per_kind);
    assert_eq!(files, 1, "no new time line, one recording file");
    assert_eq!(hit.forecasts.len(), clean.forecasts.len());
    for (a, b) in clean.forecasts.iter().zip(&hit.forecasts) {
        assert_eq!((a.t, &a.dofs), (b.t, &b.dofs), "forecast at t = {}", a.t);
        assert!(!a.quality.iter().any(|q| q == "degraded"));
        let after = injected.iter().any(|t| (t - b.t).abs() < 1e-9);
        assert_eq!(
            b.quality.iter().any(|q| q == "degraded"),
            after,
            "t = {}: {:?}",
            b.t,
            b.quality
        );
    }
    let times: Vec<f64> = hit.ship_states.iter().map(|s| s.t).collect();
    assert!(times.windows(2).all(|w| w[1] > w[0]), "{times:?}");
    assert_eq!(times.len(), clean.ship_states.len());
    let last = hit.statuses.last().unwrap();
    let rejected = |r: &str| last.ship_state_rejected.get(r).copied().unwrap_or(0);
    assert_eq!(rejected("implausible"), 2 * per_kind as u64);
    assert_eq!(rejected("time_outlier"), per_kind as u64);
    // The first of each reason in the log with its detail, and every one accounted for:
    // the lines that report one, plus the counts the throttle reported for those it
    // swallowed (on the next report of the kind, at the housekeeping, at the stop).
    for words in ["position moved", "ahead of the latest ship state"] {
        assert!(log.contains(words), "the log says {words:?}: {log}");
    }
    let logged = |reason: &str| -> u64 {
        let count_before = |line: &str, tail: &str| -> u64 {
            line.split(tail)
                .next()
                .and_then(|h| h.rsplit(' ').next())
                .map(|n| n.trim_start_matches('('))
                .and_then(|n| n.parse().ok())
                .unwrap_or(0)
        };
        log.lines()
            .map(|l| {
                if l.contains(&format!("rejected ({reason})")) {
                    1 + count_before(l, " more like it since the last report)")
                } else if l.contains(&format!("ship_state/{reason}: ")) {
                    count_before(l, " more like it")
                } else {
                    0
                }
            })
            .sum()
    };
    assert_eq!(logged("implausible"), 2 * per_kind as u64, "{log}");
    assert_eq!(logged("time_outlier"), per_kind as u64, "{log}");
    println!(
        "R14: {} injected jumps ({per_kind} of each kind), 0 taken, {} forecasts equal to the clean run's",
        injected.len(),
        hit.forecasts.len()
    );

    // A GNSS reset from state 8 on: 12 km off, the track otherwise the same.
    let dir = tempfile::tempdir().unwrap();
    let rec = dir.path().join("rec");
    let p = prefix("reset");
    let log = dir.path().join("serve.log");
    // A warm-up of 1 s, so that the forecasts either side of the reset could be good.
    let config = dir.path().join("serve.toml");
    std::fs::write(&config, "[ensemble]\nwarmup_s = 1.0\n").unwrap();
    let mut args = serve_args(&p, "lockstep", "20", &rec);
    args.extend(["--config", config.to_str().unwrap()]);
    let mut serve = spawn_env(&args, &[], &log);
    wait_listening(&log);
    let ship = Ship::new(&p);
    ship.waves.send(&field(3, 0.0)).unwrap();
    pace();
    for i in 0..24u64 {
        let mut s = state(i, i as f64 * 0.5);
        if i >= 8 {
            s.x += 12.0e3;
        }
        ship.ships.send(&s).unwrap();
        pace();
    }
    let status = wait(&mut serve, Duration::from_secs(60), "serve", &log);
    assert!(status.success());
    let files = recordings(&rec);
    assert_eq!(files.len(), 2, "the new time line in a new file");
    let (forecasts, statuses) = read_all(&files);
    assert_eq!(statuses.last().unwrap().resyncs, 1);
    let first_new = Voyage::read(&files[1]).unwrap();
    assert_eq!(
        first_new.ship_states[0].t, 5.5,
        "followed at the fourth consistent state"
    );
    // From the first refused state (t = 4 s) until the new time line has warmed up (1 s
    // after 5.5 s), every forecast says why it is not to be trusted. Lockstep, refused states
    // run no tick: none at 4-5 s, the new line's first two warming up.
    let across: Vec<_> = forecasts
        .iter()
        .filter(|f| (4.0..6.5).contains(&f.t))
        .collect();
    let ts: Vec<f64> = across.iter().map(|f| f.t).collect();
    assert_eq!(ts, [5.5, 6.0]);
    for f in across {
        assert!(
            !f.quality.is_empty(),
            "t = {}: marked good across the reset",
            f.t
        );
    }
}

/// A field in effect from later than the data clock is held until a tick reaches its time:
/// never used (nor recorded) before it.
#[test]
fn a_wave_field_from_the_future_is_not_used_before_its_time() {
    let _serial = serial();
    let dir = tempfile::tempdir().unwrap();
    let rec = dir.path().join("rec");
    let p = prefix("future");
    let serve_log = dir.path().join("serve.log");
    let mut serve = spawn_env(&serve_args(&p, "lockstep", "12", &rec), &[], &serve_log);
    wait_listening(&serve_log);
    let ship = Ship::new(&p);
    ship.waves.send(&field(3, 0.0)).unwrap();
    pace();
    for i in 0..14u64 {
        let t = i as f64 * 0.5;
        if i == 2 {
            // At t = 1 s, a field in effect from t = 4 s (within max_time_jump_s).
            ship.waves.send(&field(4, 4.0)).unwrap();
            pace();
        }
        ship.ships.send(&state(i, t)).unwrap();
        pace();
    }
    let status = wait(&mut serve, Duration::from_secs(60), "serve", &serve_log);
    assert!(status.success());
    let files = recordings(&rec);
    let v = Voyage::read(&files[0]).unwrap();
    let ages: Vec<(f64, f64)> = v
        .statuses
        .iter()
        .map(|s| (s.t, s.wave_field_age.unwrap()))
        .collect();
    for (t, age) in &ages {
        let in_effect = if *t >= 4.0 { 4.0 } else { 0.0 };
        assert_eq!(*age, t - in_effect, "at t = {t}: {ages:?}");
    }
    assert_eq!(v.wave_fields.len(), 2);
    assert_eq!(v.wave_fields[1].t, 4.0);
    assert_eq!(v.statuses.last().unwrap().wave_field_accepted, 2);
}

/// SIGHUP (the terminal closed): the daemon stops as for SIGTERM, the recording closed.
#[test]
fn sighup_closes_the_recording_cleanly() {
    let _serial = serial();
    let dir = tempfile::tempdir().unwrap();
    let path = voyage(dir.path());
    let rec = dir.path().join("rec");
    let p = prefix("hup");
    let serve_log = dir.path().join("serve.log");
    let mut serve = spawn_env(&serve_args(&p, "live", "", &rec), &[], &serve_log);
    wait_listening(&serve_log);
    let replay_log = dir.path().join("replay.log");
    let mut replay = spawn_replay(&path, &p, "2", None, &replay_log);
    std::thread::sleep(Duration::from_secs(3));
    let (exit_s, log) = stop(&mut serve, libc::SIGHUP, &serve_log);
    let _ = replay.kill();
    let _ = replay.wait();
    assert!(log.contains("stopping (SIGHUP)"), "{log}");
    eprintln!("serve exited {exit_s:.2} s after SIGHUP");
    assert!(exit_s < 2.0);
    let files = recordings(&rec);
    let v = Voyage::read(&files[0]).unwrap(); // strict: closed cleanly
    assert!(v.forecasts.len() >= 4);
    python_reads(&files[0]);
}

/// A small file system (tmpfs) for the recordings, unmounted on drop.
struct SmallDisk(PathBuf);

impl SmallDisk {
    /// `None` when not root (mounting needs it); as root a failure to mount is an error.
    fn mount(dir: &Path, bytes: u64) -> Option<Self> {
        // SAFETY: geteuid has no preconditions.
        if unsafe { libc::geteuid() } != 0 {
            eprintln!("not root: cannot mount a small tmpfs, the full-disk test is skipped");
            return None;
        }
        std::fs::create_dir_all(dir).unwrap();
        let out = Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={bytes}")])
            .arg("tmpfs")
            .arg(dir)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "mount tmpfs: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        Some(Self(dir.to_path_buf()))
    }
}

impl Drop for SmallDisk {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
    }
}

/// A full disk (a 1 MB tmpfs, nearly filled): forecasts go on every tick, the write failures
/// and the drops are counted in the status, and recording resumes in a new file once space
/// returns.
#[test]
fn a_full_disk_never_stops_the_forecasts_and_recording_resumes() {
    let _serial = serial();
    let dir = tempfile::tempdir().unwrap();
    let path = voyage(dir.path());
    let rec = dir.path().join("rec");
    let Some(_disk) = SmallDisk::mount(&rec, 1 << 20) else {
        return;
    };
    let filler = rec.join("filler");
    std::fs::write(&filler, vec![1u8; (1 << 20) - 48 * 1024]).unwrap();
    let cfg = dir.path().join("serve.toml");
    std::fs::write(&cfg, "[recording]\nflush_interval_s = 0.2\nkeep_mb = 0\n").unwrap();
    let p = prefix("full");
    let serve_log = dir.path().join("serve.log");
    let ticks = 100;
    let mut args = serve_args(&p, "lockstep", "100", &rec);
    args.extend(["--config", cfg.to_str().unwrap()]);
    let mut serve = spawn_env(&args, &[], &serve_log);
    wait_listening(&serve_log);
    let (mut watch, out) = spawn_watch(&p, ticks, 60.0, &dir.path().join("watch.log"));
    let replay_log = dir.path().join("replay.log");
    let mut replay = spawn_replay(&path, &p, "10", None, &replay_log);
    wait_for(
        || std::fs::read_to_string(&serve_log).is_ok_and(|l| l.contains("recording failed")),
        "a recording failure on the full disk",
    );
    // Space returns.
    std::fs::remove_file(&filler).unwrap();
    let status = wait(&mut serve, Duration::from_secs(90), "serve", &serve_log);
    let log = std::fs::read_to_string(&serve_log).unwrap();
    assert!(status.success(), "{log}");
    let _ = wait(&mut watch, Duration::from_secs(30), "watch", &serve_log);
    let _ = replay.kill();
    let _ = replay.wait();
    // Every tick's forecast was published.
    assert_eq!(parse_forecasts(&out.join().unwrap()).len(), ticks);
    assert!(log.contains("recording resumes"), "{log}");
    // The file that failed reads to its last flush; the one after it is complete and its
    // statuses count the failure and the drops.
    let files = recordings(&rec);
    assert!(files.len() >= 2, "{files:?}: {log}");
    let (mut errors, mut dropped, mut recorded_forecasts) = (0, 0, 0);
    for f in &files {
        let v = Voyage::read_with(f, ReadOptions { recover: true }).unwrap();
        recorded_forecasts += v.forecasts.len();
        for s in &v.statuses {
            errors = errors.max(s.record_errors);
            dropped = dropped.max(s.record_dropped);
            assert_eq!(s.forecasts, s.ticks, "forecasts go on");
        }
    }
    let last = Voyage::read(files.last().unwrap()).unwrap();
    assert!(!last.forecasts.is_empty(), "recording resumed");
    assert!(
        errors >= 1 && dropped >= 1,
        "errors {errors}, dropped {dropped}"
    );
    assert!(recorded_forecasts > 0 && recorded_forecasts < ticks);
    eprintln!(
        "R8: {ticks} forecasts published on a full disk, {errors} write failures and {dropped} drops counted, {recorded_forecasts} forecasts recorded in {} files, recording resumed",
        files.len()
    );
    python_reads(files.last().unwrap());
}

/// kill -9 of a real daemon mid-recording: `inspect` refuses the unfinished file and suggests
/// `recover`; `recover` writes a complete file (strict reader, Python mcap reader) with every
/// message up to the last flush and says how many it kept.
#[test]
fn a_killed_daemon_s_recording_is_recovered_to_its_last_flush() {
    let _serial = serial();
    let dir = tempfile::tempdir().unwrap();
    let path = voyage(dir.path());
    let rec = dir.path().join("rec");
    let p = prefix("recover");
    let serve_log = dir.path().join("serve.log");
    let mut serve = spawn_env(&serve_args(&p, "live", "", &rec), &[], &serve_log);
    wait_listening(&serve_log);
    let replay_log = dir.path().join("replay.log");
    let mut replay = spawn_replay(&path, &p, "4", None, &replay_log);
    std::thread::sleep(Duration::from_secs(4));
    signal(&serve, libc::SIGKILL);
    let _ = serve.wait();
    let _ = replay.kill();
    let _ = replay.wait();
    let files = recordings(&rec);
    assert_eq!(files.len(), 1, "{files:?}");
    let file = &files[0];

    let inspect = Command::new(BIN).arg("inspect").arg(file).output().unwrap();
    let err = String::from_utf8_lossy(&inspect.stderr);
    assert!(!inspect.status.success());
    assert!(
        err.contains("unfinished or damaged") && err.contains("shipcast recover"),
        "{err}"
    );
    let out = dir.path().join("fixed.mcap");
    let r = Command::new(BIN)
        .arg("recover")
        .arg(file)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let said = String::from_utf8_lossy(&r.stdout);
    assert!(
        r.status.success(),
        "{said}{}",
        String::from_utf8_lossy(&r.stderr)
    );
    let partial = Voyage::read_with(file, ReadOptions { recover: true }).unwrap();
    let fixed = Voyage::read(&out).unwrap(); // strict: complete
    assert_eq!(fixed.forecasts, partial.forecasts);
    assert_eq!(fixed.ship_states, partial.ship_states);
    assert_eq!(fixed.statuses, partial.statuses);
    assert_eq!(fixed.metadata, partial.metadata);
    let total = fixed.forecasts.len()
        + fixed.ship_states.len()
        + fixed.statuses.len()
        + fixed.wave_fields.len()
        + fixed.operabilities.len();
    assert!(said.contains(&format!("kept {total} messages")), "{said}");
    // At most the flush interval (1 s of wall time = 4 s of data at speed 4) plus a tick lost.
    let last_ship = fixed.ship_states.last().unwrap().t;
    eprintln!(
        "recovered {total} messages up to t = {last_ship} s of ~{:.1} s replayed",
        4.0 * 4.0
    );
    assert!(fixed.forecasts.len() >= 8, "{said}");
    python_reads(&out);
    // The strict Python reader also accepts nothing less than a complete file: the input is
    // left untouched.
    assert!(Voyage::read(file).is_err());
}

/// Absurd command-line and configuration values: an error naming the flag or key, never a
/// panic.
#[test]
fn absurd_durations_and_speeds_are_refused_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let run = |args: &[&str]| {
        let o = Command::new(BIN)
            .args(args)
            .env("RUST_LOG", "warn")
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr).to_string();
        assert!(!o.status.success(), "{args:?} succeeded");
        assert!(!err.contains("panicked"), "{args:?} panicked: {err}");
        err
    };
    let v = dir.path().join("none.mcap");
    let v = v.to_str().unwrap();
    assert!(run(&["replay", v, "--speed", "1e-300"]).contains("speed"));
    let voyage = voyage(dir.path());
    let voyage = voyage.to_str().unwrap();
    let p = prefix("absurd");
    let e = run(&["replay", voyage, "--prefix", &p, "--wait", "inf"]);
    assert!(e.contains("--wait"), "{e}");
    let e = run(&["watch", "--prefix", &p, "--timeout", "inf"]);
    assert!(e.contains("--timeout"), "{e}");
    for (key, toml) in [
        (
            "inputs.ship_state_max_age_s",
            "[inputs]\nship_state_max_age_s = 1e30\n",
        ),
        ("log.throttle_s", "[log]\nthrottle_s = 1e30\n"),
    ] {
        let cfg = dir.path().join("c.toml");
        std::fs::write(&cfg, toml).unwrap();
        let e = run(&["serve", "--config", cfg.to_str().unwrap(), "--prefix", &p]);
        assert!(e.contains(key), "{key}: {e}");
    }
    // A model whose estimated_frame.dt is absurd.
    let model = dir.path().join("model");
    std::fs::create_dir(&model).unwrap();
    std::fs::copy(
        Path::new(MODEL).join("weights.safetensors"),
        model.join("weights.safetensors"),
    )
    .unwrap();
    let mut meta: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(Path::new(MODEL).join("model.json")).unwrap(),
    )
    .unwrap();
    meta["estimated_frame"]["dt"] = serde_json::json!(1e30);
    std::fs::write(model.join("model.json"), meta.to_string()).unwrap();
    let e = run(&["serve", "--model", model.to_str().unwrap(), "--prefix", &p]);
    assert!(e.contains("estimated_frame.dt"), "{e}");
}

/// The forecasts recorded in `rec` (every file, read recovering: a killed run's too).
fn recorded_forecasts(rec: &Path) -> Vec<ForecastJson> {
    let mut out = Vec::new();
    for f in recordings(rec) {
        out.extend(
            Voyage::read_with(&f, ReadOptions { recover: true })
                .unwrap()
                .forecasts,
        );
    }
    out
}

/// A lockstep `serve` of the 60 s voyage with `cfg`, replayed at full speed from `from`,
/// stopping after `ticks` ticks: its log and what it recorded.
fn lockstep_run(
    dir: &Path,
    name: &str,
    voyage: &Path,
    cfg: &Path,
    from: Option<f64>,
    ticks: usize,
) -> (String, Vec<ForecastJson>) {
    let rec = dir.join(format!("rec-{name}"));
    let p = prefix(name);
    let log = dir.join(format!("serve-{name}.log"));
    let t = ticks.to_string();
    let mut args = serve_args(&p, "lockstep", &t, &rec);
    args.extend(["--config", cfg.to_str().unwrap()]);
    let mut serve = spawn_env(&args, &[], &log);
    wait_listening(&log);
    let replay_log = dir.join(format!("replay-{name}.log"));
    let mut replay = spawn_replay(voyage, &p, "max", from, &replay_log);
    let status = wait(&mut serve, Duration::from_secs(120), name, &log);
    let text = std::fs::read_to_string(&log).unwrap();
    assert!(status.success(), "{name}: {text}");
    let _ = replay.kill();
    let _ = replay.wait();
    (text, recorded_forecasts(&rec))
}

/// Warm restart (issue 14 item 3) and R5. The daemon is killed (-9) mid-voyage during a
/// lockstep replay and restarted; the voyage is replayed on from the tick after the keyframe's.
/// What is exactly true, and asserted: the restarted daemon resumes warm (its log says so) and
/// every forecast it makes equals, bit for bit and field for field (seq, quality flags — no
/// `warming_up` —, means, stds), the uninterrupted run's forecast of the same tick; the killed
/// run's recording, recovered, equals the uninterrupted run up to where it was flushed. A
/// corrupt keyframe is refused by name and the daemon starts cold (warming up, other values).
/// R5: the uninterrupted lockstep replay run twice gives byte-identical forecasts.
#[test]
fn a_killed_daemon_resumes_warm_from_its_keyframe_as_if_never_stopped() {
    let _serial = serial();
    let dir = tempfile::tempdir().unwrap();
    let path = voyage(dir.path());
    let kf = dir.path().join("state/shipcast.keyframe");
    let cfg = dir.path().join("serve.toml");
    std::fs::write(
        &cfg,
        format!(
            "[ensemble]\nwarmup_s = 5.0\n[keyframe]\ninterval_s = 0.3\npath = {:?}\n",
            kf.to_str().unwrap()
        ),
    )
    .unwrap();
    // The uninterrupted run, twice (R5).
    let (_, full) = lockstep_run(dir.path(), "warm-a", &path, &cfg, None, 120);
    std::fs::remove_file(&kf).unwrap();
    let (_, again) = lockstep_run(dir.path(), "warm-a2", &path, &cfg, None, 120);
    std::fs::remove_file(&kf).unwrap();
    assert_eq!(full.len(), 120);
    let bytes = |v: &[ForecastJson]| -> Vec<String> {
        v.iter()
            .map(|f| serde_json::to_string(f).unwrap())
            .collect()
    };
    assert_eq!(bytes(&full), bytes(&again), "R5: lockstep replays differ");

    // Killed mid-voyage: a lockstep daemon fed at 10× real time, kill -9 a while after the
    // first keyframe.
    let rec = dir.path().join("rec-killed");
    let p = prefix("warm-killed");
    let log = dir.path().join("serve-killed.log");
    let mut args = serve_args(&p, "lockstep", "", &rec);
    args.extend(["--config", cfg.to_str().unwrap()]);
    let mut serve = spawn_env(&args, &[], &log);
    wait_listening(&log);
    let mut replay = spawn_replay(&path, &p, "10", None, &dir.path().join("replay-killed.log"));
    wait_for(|| kf.exists(), "the first keyframe");
    std::thread::sleep(Duration::from_millis(1500));
    signal(&serve, libc::SIGKILL);
    let _ = serve.wait();
    let _ = replay.kill();
    let _ = replay.wait();
    let k = shipcast::daemon::keyframe::read(&kf).unwrap();
    eprintln!(
        "killed; keyframe of t = {} s ({} ticks, forecast seq {})",
        k.t, k.state.ticks, k.state.issued
    );
    assert!(
        k.t > 5.0 && k.t < 59.0,
        "keyframe t = {} s: kill -9 was not mid-voyage",
        k.t
    );
    let killed = recorded_forecasts(&rec);
    assert!(!killed.is_empty());
    assert_eq!(
        killed[..],
        full[..killed.len()],
        "the killed run, to its last flush"
    );

    // Restarted: the replay resumes at the tick after the keyframe's.
    let from = k.t + 0.5;
    let rest = ((59.5 - k.t) / 0.5).round() as usize;
    let (text, resumed) = lockstep_run(dir.path(), "warm-b", &path, &cfg, Some(from), rest);
    assert!(
        text.contains(&format!("resumed warm from the keyframe of t = {} s", k.t)),
        "{text}"
    );
    let expected: Vec<&ForecastJson> = full.iter().filter(|f| f.t > k.t).collect();
    assert_eq!(resumed.len(), rest);
    assert_eq!(resumed.len(), expected.len());
    for (r, e) in resumed.iter().zip(&expected) {
        assert!(
            !r.quality.iter().any(|q| q == "warming_up"),
            "{:?}",
            r.quality
        );
        assert_eq!(r, *e, "tick t = {} s after the restart", r.t);
    }

    // A corrupt keyframe (one flipped bit in its body): refused, named, a cold start.
    let mut bytes = std::fs::read(&kf).unwrap();
    let i = bytes.len() - 30;
    bytes[i] ^= 0x01;
    std::fs::write(&kf, &bytes).unwrap();
    let k2 = shipcast::daemon::keyframe::read(&kf);
    assert!(k2.is_err(), "{k2:?}");
    let (text, cold) = lockstep_run(dir.path(), "warm-cold", &path, &cfg, Some(from), 4);
    assert!(
        text.contains("keyframe refused, corrupt") && text.contains("starting cold"),
        "{text}"
    );
    assert_eq!(cold.len(), 4);
    assert!(cold[0].quality.iter().any(|q| q == "warming_up"));
    assert_ne!(cold[0].dofs, expected[0].dofs);
    eprintln!(
        "R5: 2 lockstep replays byte-identical ({} forecasts); killed at keyframe t = {} s, {} forecasts after the warm restart equal the uninterrupted run's; a corrupt keyframe started cold",
        full.len(),
        k.t,
        resumed.len()
    );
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

/// A pause of 300–1300 ms, different for each `i` (deterministic).
fn jitter(i: usize) -> Duration {
    Duration::from_millis(300 + (i as u64 * 373) % 1000)
}

/// R2: the daemon killed (-9) again and again mid-recording (`SHIPCAST_FAULT_KILLS` times, 2
/// in CI) in live mode at the default keyframe and flush settings, restarted each time within a
/// second while the ship goes on publishing in real time. Every killed run's file is recovered
/// (`voyage::recover`) to a complete file holding the forecasts up to at most 2 s of data time
/// before the kill; every restart resumes warm (its log says so, its first forecast is not
/// `warming_up`, its forecast numbering goes on); the last run's file is closed cleanly.
#[test]
fn a_daemon_killed_again_and_again_resumes_warm_and_loses_at_most_2_s() {
    let _serial = serial();
    let kills = env_count("SHIPCAST_FAULT_KILLS", 2);
    let dir = tempfile::tempdir().unwrap();
    let path = long_voyage(dir.path(), 20.0 + 5.0 * kills as f64);
    let rec = dir.path().join("rec");
    let kf = rec.join("shipcast.keyframe");
    let cfg = dir.path().join("serve.toml");
    std::fs::write(&cfg, "[ensemble]\nwarmup_s = 3.0\n").unwrap();
    let p = prefix("killed-again");
    let mut args = serve_args(&p, "live", "", &rec);
    args.extend(["--config", cfg.to_str().unwrap()]);
    let log_of = |i: usize| dir.path().join(format!("serve-{i}.log"));
    let reaper = KillOnPanic::default();
    let mut serve = spawn_env(&args, &[], &log_of(0));
    reaper.watch(&serve);
    wait_listening(&log_of(0));
    let mut replay = spawn_replay(&path, &p, "1", None, &dir.path().join("replay.log"));
    reaper.watch(&replay);
    let w0 = Instant::now();
    let keyframe_t = || shipcast::daemon::keyframe::read(&kf).map(|k| k.t).ok();
    // Past the warm-up before the first kill.
    wait_for(
        || keyframe_t().is_some_and(|t| t > 4.0),
        "a keyframe past the warm-up",
    );
    let mut kill_t = Vec::new();
    for i in 1..=kills {
        let before = keyframe_t().unwrap();
        // Killed 1.2–2.2 s after a keyframe of this run: at a random point of its recording.
        std::thread::sleep(Duration::from_millis(900) + jitter(i));
        // The data time now (the replay runs in real time from w0; an overestimate by the
        // replay's start-up, so the loss below is an upper bound).
        kill_t.push(w0.elapsed().as_secs_f64());
        signal(&serve, libc::SIGKILL);
        let _ = serve.wait();
        serve = spawn_env(&args, &[], &log_of(i));
        reaper.watch(&serve);
        wait_for(
            || {
                std::fs::read_to_string(log_of(i))
                    .is_ok_and(|l| l.contains("resumed warm") || l.contains("starting cold"))
            },
            "the restarted daemon's first tick",
        );
        let log = std::fs::read_to_string(log_of(i)).unwrap();
        assert!(
            log.contains("resumed warm from the keyframe"),
            "restart {i}: {log}"
        );
        // A keyframe of this run before the next kill.
        wait_for(
            || keyframe_t().is_some_and(|t| t > before + 1.0),
            "a keyframe of the restarted daemon",
        );
    }
    std::thread::sleep(Duration::from_millis(500));
    let (_, _) = stop(&mut serve, libc::SIGTERM, &log_of(kills));
    let _ = replay.kill();
    let _ = replay.wait();

    let files = recordings(&rec);
    assert_eq!(files.len(), kills + 1, "{files:?}");
    let mut worst_loss: f64 = 0.0;
    let (mut last_t, mut last_seq, mut empty) = (f64::NEG_INFINITY, None, 0);
    for (i, file) in files.iter().enumerate() {
        let v = if i < kills {
            let fixed = dir.path().join(format!("fixed-{i}.mcap"));
            shipcast::voyage::recover(file, &fixed)
                .unwrap_or_else(|e| panic!("run {i}: {} not recoverable: {e}", file.display()));
            Voyage::read(&fixed).unwrap() // strict: complete
        } else {
            Voyage::read(file).unwrap() // closed cleanly
        };
        match (v.forecasts.first(), v.forecasts.last()) {
            (Some(first), Some(last)) => {
                if i > 0 {
                    assert!(
                        !first.quality.iter().any(|q| q == "warming_up"),
                        "run {i} started warming up: {:?}",
                        first.quality
                    );
                    // The numbering goes on from the keyframe (not from 0). No bound from the
                    // previous file's last seq: its last second may be lost with the kill
                    // while the keyframe after it was written (run 8 of 200 did).
                    assert!(first.seq > 0 && last_seq.is_some(), "run {i}");
                }
                last_t = last.t;
                last_seq = Some(last.seq);
            }
            // Killed before its first flush (it ran for less than the flush interval after
            // its first tick): the loss below still counts from the previous file.
            _ => empty += 1,
        }
        if i < kills {
            let loss = kill_t[i] - last_t;
            worst_loss = worst_loss.max(loss);
            assert!(
                loss <= 2.0,
                "run {i}: killed at t ≈ {:.2} s, the recordings hold forecasts to t = {last_t} s",
                kill_t[i]
            );
        }
    }
    eprintln!(
        "R2: {kills} kills, {kills} warm restarts, {kills} files recovered ({empty} killed before their first flush), worst loss {worst_loss:.2} s of data"
    );
}

/// R1: the ship's publisher (`replay`) killed (-9) and restarted `SHIPCAST_FAULT_PUBLISHER_KILLS`
/// times (2 in CI) during a live serve, each outage 1.15–1.65 s. Every tick runs (the recorded
/// forecasts are one per 0.5 s, none missing), forecasts are flagged `stale_ship_state` within
/// 1 s of data time after the last ship state before each kill, and the first tick after the
/// restarted publisher's first ship state is fresh again (recovery within one tick).
#[test]
fn the_ship_s_publisher_killed_again_and_again_never_stops_the_ticks() {
    let _serial = serial();
    let kills = env_count("SHIPCAST_FAULT_PUBLISHER_KILLS", 2);
    let dir = tempfile::tempdir().unwrap();
    let path = long_voyage(dir.path(), 20.0 + 5.0 * kills as f64);
    let rec = dir.path().join("rec");
    let p = prefix("publisher-again");
    let serve_log = dir.path().join("serve.log");
    let reaper = KillOnPanic::default();
    let mut serve = spawn_env(&serve_args(&p, "live", "", &rec), &[], &serve_log);
    reaper.watch(&serve);
    wait_listening(&serve_log);
    let replay_log = |i: usize| dir.path().join(format!("replay-{i}.log"));
    let mut replay = spawn_replay(&path, &p, "1", None, &replay_log(0));
    reaper.watch(&replay);
    let w0 = Instant::now();
    let mut restarts = Vec::new();
    for i in 1..=kills {
        std::thread::sleep(Duration::from_millis(1200) + jitter(i) / 2);
        signal(&replay, libc::SIGKILL);
        let _ = replay.wait();
        // Out for 1.15–1.65 s: longer than the stale age (0.75 s).
        std::thread::sleep(Duration::from_millis(1000) + jitter(i + 7) / 2);
        // Restart 1.5 s ahead of where the ship is now (the data clock runs with the wall
        // clock), more than the replay takes to start on a loaded machine: its first state
        // arrives before the daemon's clock reaches it (a later one would leave the ticks
        // before its arrival stale: R1 saw one restart of 100 take 0.8 s to start).
        let from = ((w0.elapsed().as_secs_f64() + 1.5) * 2.0).ceil() / 2.0;
        restarts.push(from);
        replay = spawn_replay(&path, &p, "1", Some(from), &replay_log(i));
        reaper.watch(&replay);
    }
    std::thread::sleep(Duration::from_millis(1500));
    let (_, log) = stop(&mut serve, libc::SIGTERM, &serve_log);
    let _ = replay.kill();
    let _ = replay.wait();
    assert!(log.contains("died without cleaning up"), "{log}");
    let (forecasts, statuses) = read_all(&recordings(&rec));
    // Every tick ran: consecutive forecasts 0.5 s apart, as many as ticks.
    let times: Vec<f64> = forecasts.iter().map(|f| f.t).collect();
    assert!(
        times.windows(2).all(|w| (w[1] - w[0] - 0.5).abs() < 1e-9),
        "a tick is missing: {times:?}"
    );
    assert_eq!(statuses.last().unwrap().ticks, forecasts.len() as u64);
    let stale = |f: &ForecastJson| f.quality.iter().any(|q| q == "stale_ship_state");
    let mut outages = 0;
    for (j, w) in forecasts.windows(2).enumerate() {
        if !stale(&w[0]) && stale(&w[1]) {
            outages += 1;
            let age = statuses
                .iter()
                .find(|s| s.t == w[1].t)
                .and_then(|s| s.ship_state_age)
                .unwrap();
            assert!(
                age <= 1.0 + 1e-9,
                "stale flagged {age} s after the last state (tick {j})"
            );
        }
    }
    assert!(
        outages >= kills,
        "{outages} outages seen for {kills} kills (restarts at {restarts:?}): {:?}",
        forecasts
            .iter()
            .map(|f| (f.t, stale(f)))
            .collect::<Vec<_>>()
    );
    // Recovery within one tick of the restarted publisher's first ship state the daemon
    // accepted (recorded): at that state's tick, or the next if the tick ran (dead
    // reckoned) just before the state arrived.
    let ship_t: Vec<f64> = recordings(&rec)
        .iter()
        .flat_map(|f| Voyage::read(f).unwrap().ship_states)
        .map(|s| s.t)
        .collect();
    let mut next_tick = 0;
    for from in &restarts {
        let first = *ship_t
            .iter()
            .find(|t| **t >= *from)
            .unwrap_or_else(|| panic!("no ship state recorded after the restart at t = {from} s"));
        let first_fresh = forecasts
            .iter()
            .filter(|f| f.t >= first)
            .find(|f| !stale(f))
            .unwrap_or_else(|| panic!("never fresh after the restart at t = {from} s"));
        assert!(
            first_fresh.t <= first + 0.5 + 1e-9,
            "fresh again only at t = {} s after the first ship state t = {first} s of the restart at t = {from} s",
            first_fresh.t
        );
        next_tick += usize::from(first_fresh.t > first + 1e-9);
    }
    eprintln!(
        "R1: {kills} publisher kills, {outages} outages flagged stale within 1 s, fresh at the first restarted state's tick ({} times) or the next ({next_tick}), {} ticks, none missing",
        kills - next_tick,
        forecasts.len()
    );
}

/// R7: the daemon at its default ensemble (N = 16, H = 120) in live mode for
/// `SHIPCAST_R7_S` seconds of a real-time replay (8 in CI) while two busy loops (one per core,
/// nice 0) compete for the CPU. The daemon runs at its deployed priority (the unit's `Nice=`,
/// [`spawn_env`]). Every tick of the 0.5 s grid runs and publishes (none skipped,
/// forecasts = ticks, consecutive times). Ticks whose compute exceeded the 0.5 s period
/// (`late_ticks`) are reported; the campaign (`SHIPCAST_R7_STRICT=1`) requires 0 and the
/// deployed priority (a timing figure, so CI, on a machine shared with builds, only reports
/// it). `SHIPCAST_R7_NICE` sets another priority (0: the busy loops' own, for comparison).
#[test]
fn every_tick_runs_at_the_defaults_while_both_cores_are_saturated() {
    let _serial = serial();
    let secs = env_count("SHIPCAST_R7_S", 8);
    let strict = std::env::var_os("SHIPCAST_R7_STRICT").is_some();
    let dir = tempfile::tempdir().unwrap();
    let path = long_voyage(dir.path(), secs as f64 + 5.0);
    let rec = dir.path().join("rec");
    let p = prefix("saturated");
    let serve_log = dir.path().join("serve.log");
    // The defaults' timing from the first tick: started at the configured work, not climbing
    // to it from the floor (`[shed] cold_start`).
    let config = dir.path().join("shipcast.toml");
    std::fs::write(&config, "[shed]\ncold_start = false\n").unwrap();
    let args = [
        "serve",
        "--config",
        config.to_str().unwrap(),
        "--model",
        MODEL,
        "--prefix",
        &p,
        "--clock",
        "live",
        "--record-dir",
        rec.to_str().unwrap(),
    ];
    let nice = std::env::var("SHIPCAST_R7_NICE")
        .map(|n| n.parse().unwrap())
        .unwrap_or_else(|_| deployed_nice());
    let reaper = KillOnPanic::default();
    let bin = daemon_bin();
    let mut serve = spawn_at(&bin, &args, &[], &serve_log, nice);
    reaper.watch(&serve);
    let got_nice = nice_of(&serve);
    wait_listening(&serve_log);
    let mut hogs: Vec<Child> = (0..2)
        .map(|_| {
            Command::new("sh")
                .args(["-c", "while :; do :; done"])
                .spawn()
                .unwrap()
        })
        .collect();
    hogs.iter().for_each(|h| reaper.watch(h));
    let mut replay = spawn_replay(&path, &p, "1", None, &dir.path().join("replay.log"));
    reaper.watch(&replay);
    std::thread::sleep(Duration::from_secs(secs as u64));
    // Within the unit's TimeoutStopSec (30 s): with both cores saturated a tick here has taken
    // 1 s and the exit once more than 10 s (not yet explained; R12 holds the quick exit).
    let (exit_s, _) = stop_within(
        &mut serve,
        libc::SIGTERM,
        &serve_log,
        Duration::from_secs(30),
    );
    for h in &mut hogs {
        let _ = h.kill();
        let _ = h.wait();
    }
    let _ = replay.kill();
    let _ = replay.wait();
    let (forecasts, statuses) = read_all(&recordings(&rec));
    let last = statuses.last().unwrap();
    let times: Vec<f64> = forecasts.iter().map(|f| f.t).collect();
    // On the 0.5 s grid; a gap only where ticks were caught up (the daemon behind the data
    // clock: the test build on a loaded machine), each counted.
    let missing: f64 = times.windows(2).map(|w| (w[1] - w[0]) / 0.5 - 1.0).sum();
    assert!(
        times
            .iter()
            .all(|t| (t * 2.0 - (t * 2.0).round()).abs() < 1e-9),
        "off the tick grid: {times:?}"
    );
    assert_eq!(
        missing.round() as u64,
        last.ticks_caught_up,
        "a gap not caught up: {times:?}"
    );
    assert_eq!(last.forecasts, last.ticks);
    assert!(
        (last.ticks + last.ticks_caught_up) as usize >= 2 * secs - 6,
        "{} ticks and {} caught up in {secs} s",
        last.ticks,
        last.ticks_caught_up
    );
    assert_eq!(forecasts.first().unwrap().members, 16);
    let p99 = statuses
        .iter()
        .map(|s| s.tick_compute_p99)
        .fold(0.0, f64::max);
    // When the late ticks happened: the statuses at which the count grew (data time, s).
    let late_at: Vec<String> = statuses
        .iter()
        .scan(0, |before, s| {
            let grew = s.late_ticks > *before;
            *before = s.late_ticks;
            Some(grew.then(|| format!("{:.1}", s.t)))
        })
        .flatten()
        .collect();
    eprintln!(
        "R7: {} ticks at N = 16, H = 120, the daemon ({}) at nice {} against 2 busy loops at nice 0: {} forecasts, {} skipped, {} caught up, {} late (> 0.5 s{}); tick compute p99 {:.0} ms; exit {exit_s:.1} s after SIGTERM",
        last.ticks,
        if bin == BIN {
            "test build"
        } else {
            bin.as_str()
        },
        got_nice.map_or("?".to_owned(), |n| n.to_string()),
        last.forecasts,
        last.ticks - last.forecasts,
        last.ticks_caught_up,
        last.late_ticks,
        if late_at.is_empty() {
            String::new()
        } else {
            format!(", at t = {} s", late_at.join(", "))
        },
        p99 * 1e3
    );
    if strict {
        assert_ne!(
            bin, BIN,
            "the campaign times the release build: set SHIPCAST_BIN"
        );
        assert_eq!(got_nice, Some(nice), "the daemon's priority (needs root)");
        assert_eq!(last.late_ticks, 0, "late ticks");
        assert_eq!(last.ticks_caught_up, 0, "ticks caught up");
    }
}
