//! Load: a daemon that falls behind catches up, one that is overloaded sheds work, and the
//! defaults keep time on two saturated cores.

use super::*;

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
