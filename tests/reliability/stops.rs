//! The ways the daemon stops: SIGHUP, a full disk, kill -9 (the recording recovered, the
//! keyframe resumed warm), and a ship publisher killed again and again.

use super::*;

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
