//! Bad input and failed ticks: nothing bad is published, every refusal is named and counted.

use super::*;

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
/// strictly increase in one file.
#[test]
fn implausible_jumps_are_never_taken() {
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
}

/// A GNSS reset that persists (12 km off from state 8 on, the track otherwise the same):
/// followed as a new time line in a new file, nothing published across it marked good.
#[test]
fn a_persisting_jump_starts_a_new_time_line_and_nothing_across_it_is_marked_good() {
    let _serial = serial();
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
