//! `shipcast serve` between real processes over iceoryx2: the daemon, a publisher of ship
//! state and wave field (`shipcast replay`, or this test process for bad input) and a separate
//! subscriber (`shipcast watch`); the recording read back by the Rust reader and the Python
//! `mcap` package. Each test uses its own service prefix; they run one at a time ([`SERIAL`]).

use std::io::Read;
use std::path::Path;
use std::time::{Duration, Instant};

use shipcast::daemon::ipc::{self, Direction, Names};
use shipcast::msg::{self, ForecastJson, ShipState, WaveField};
use shipcast::vessel::scenario::Scenario;
use shipcast::voyage::{ReadOptions, Voyage};

mod common;
use common::*;

#[test]
fn serve_forecasts_a_replayed_voyage_for_a_separate_subscriber() {
    let _serial = serial();
    let dir = tempfile::tempdir().unwrap();
    let path = voyage(dir.path());
    let rec = dir.path().join("rec");
    let p = prefix("e2e");
    let ticks = 40;
    let (members, horizon) = (8, 20);
    // The daemon first, then the subscriber once the daemon publishes, then the ship (the
    // replay waits for the daemon's subscription). Started at the same instant, two processes
    // creating the same services were seen to miss each other now and then (iceoryx2 0.10).
    let serve_log = dir.path().join("serve.log");
    let mut serve = spawn_serve(
        &p,
        "lockstep",
        members as usize,
        horizon as usize,
        Some(ticks as u64),
        &rec,
        &serve_log,
    );
    wait_listening(&serve_log);
    // Lockstep at full speed: the replay stays a few ticks ahead of the daemon's status. (A
    // subscriber that lags by more than its 16-sample buffer would lose the oldest forecasts,
    // by design; the watcher keeps up.)
    let watch_log = dir.path().join("watch.log");
    let mut watch = spawn(
        &[
            "watch",
            "--prefix",
            &p,
            "--count",
            &ticks.to_string(),
            "--json",
            "--timeout",
            "60",
        ],
        &watch_log,
    );
    wait_for(
        || std::fs::read_to_string(&watch_log).is_ok_and(|l| l.contains("watching")),
        "the watcher's subscription",
    );
    let replay_log = dir.path().join("replay.log");
    let mut replay = spawn_replay(&path, &p, "max", None, &replay_log);
    // Read the watcher's output as it comes (a full pipe would stall it).
    let mut watch_out = watch.stdout.take().unwrap();
    let reader = std::thread::spawn(move || {
        let mut s = String::new();
        watch_out.read_to_string(&mut s).unwrap();
        s
    });
    let status = wait(&mut serve, Duration::from_secs(120), "serve", &replay_log);
    assert!(
        status.success(),
        "serve failed: {}",
        std::fs::read_to_string(&serve_log).unwrap()
    );
    let wstatus = wait(&mut watch, Duration::from_secs(30), "watch", &watch_log);
    let lines = reader.join().unwrap();
    assert!(
        wstatus.success(),
        "watch failed: {}",
        std::fs::read_to_string(&watch_log).unwrap()
    );
    let _ = wait(&mut replay, Duration::from_secs(30), "replay", &replay_log);

    // The subscriber received a forecast every tick, with the configured N and H.
    let received: Vec<ForecastJson> = lines
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(received.len(), ticks);
    for (i, f) in received.iter().enumerate() {
        assert_eq!(f.seq, i as u64);
        assert_eq!(f.t, i as f64 * 0.5);
        assert_eq!((f.members, f.horizon), (members, horizon as u32));
        f.validate().unwrap();
        assert_eq!(f.dofs.len(), 6);
        // MC dropout (p = 0.1, N = 8): the members differ, so every spread is positive and
        // finite (a deterministic or collapsed ensemble gives 0, a broken one NaN).
        for d in &f.dofs {
            assert_eq!(d.std.len(), horizon as usize, "tick {i} {}", d.name);
            assert!(
                d.nowcast_std > 0.0 && d.std.iter().all(|s| s.is_finite() && *s > 0.0),
                "tick {i} {}: nowcast std {}, std {:?}",
                d.name,
                d.nowcast_std,
                d.std
            );
        }
    }
    // Warm-up is flagged at the start (90 s = 180 ticks by default) and counts down.
    assert!(received[0].quality.contains(&"warming_up".to_owned()));
    assert_eq!(received[0].warmup_remaining, 179);
    assert_eq!(received[ticks - 1].warmup_remaining, 180 - ticks as u32);

    // The recording: strict Rust reader and the Python mcap package.
    let files = recordings(&rec);
    assert_eq!(files.len(), 1, "{files:?}");
    let v = Voyage::read(&files[0]).unwrap();
    assert_eq!(v.forecasts.len(), ticks);
    assert_eq!(v.statuses.len(), ticks);
    assert_eq!(
        v.forecasts, received,
        "recorded forecasts = published forecasts"
    );
    assert_eq!(v.metadata.extra["model"]["dir"], MODEL);
    assert!(v.metadata.extra["config"]["toml"].contains("members = 8"));
    python_reads(&files[0]);

    // The nowcasts are exactly the offline MC-dropout prediction of the same voyage with the
    // same model, members and seed (the path `shipcast evaluate` takes).
    assert_nowcasts_are_offline(&v.forecasts, &path, Path::new(MODEL), members as usize);
}

/// Sends good and bad messages from this process, as a faulty sensor would.
#[test]
fn bad_input_is_rejected_counted_and_never_reaches_the_model() {
    let _serial = serial();
    let dir = tempfile::tempdir().unwrap();
    let rec = dir.path().join("rec");
    let p = prefix("bad");
    let ticks = 12;
    let serve_log = dir.path().join("serve.log");
    let mut serve = spawn_serve(&p, "lockstep", 4, 4, Some(ticks as u64), &rec, &serve_log);
    wait_listening(&serve_log);
    let node = ipc::node("shipcast-test-publisher").unwrap();
    let names = Names::new(&p);
    let ships_stream =
        ipc::stream::<ShipState>(&node, &names.ship_state(), Direction::Input).unwrap();
    let waves_stream =
        ipc::stream::<WaveField>(&node, &names.wave_field(), Direction::Input).unwrap();
    let t0 = Instant::now();
    while ships_stream.subscribers() == 0 || waves_stream.subscribers() == 0 {
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "the daemon never subscribed"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let ships = ships_stream.sender().unwrap();
    let waves = waves_stream.sender().unwrap();
    // Paced well below what the daemon consumes (its buffer holds 16 samples).
    let pace = || std::thread::sleep(Duration::from_millis(25));
    let mut sc = Scenario::builtin("course-keeping").unwrap();
    sc.config.duration = 10.0;
    let field = sc.field(3, 0).unwrap();
    let good_field =
        WaveField::try_from(&shipcast::waves::wire::field_json(&field, 0, 0.0)).unwrap();
    // Bad wave fields first: none components, too many, unknown version, NaN amplitude.
    let mut empty = good_field;
    empty.count = 0;
    let mut too_many = good_field;
    too_many.count = 100_000;
    let mut version = good_field;
    version.version = 99;
    let mut nan = good_field;
    nan.components[5].amplitude = f64::NAN;
    for f in [empty, too_many, version, nan] {
        waves.send(&f).unwrap();
        pace();
    }
    waves.send(&good_field).unwrap();
    pace();
    let state = |seq: u64, t: f64| ShipState {
        seq,
        t,
        x: 10.0 * t,
        validity: msg::validity::ALL,
        u: 10.0,
        ..ShipState::default()
    };
    let mut seq = 0;
    for i in 0..ticks as u64 + 2 {
        let t = i as f64 * 0.5;
        ships.send(&state(seq, t)).unwrap();
        match i {
            2 => ships.send(&state(seq, t + 0.25)).unwrap(), // seq repeated
            3 => ships
                .send(&ShipState {
                    roll: f64::NAN,
                    ..state(seq + 1, t + 0.1)
                })
                .unwrap(),
            4 => ships.send(&state(seq + 1, t + 1000.0)).unwrap(), // far in time
            5 => ships
                .send(&ShipState {
                    version: 7,
                    ..state(seq + 1, t + 0.1)
                })
                .unwrap(),
            6 => ships.send(&state(seq.saturating_sub(3), t + 0.1)).unwrap(), // seq backwards
            _ => {}
        }
        pace();
        seq += 2;
    }
    let status = wait(&mut serve, Duration::from_secs(60), "serve", &serve_log);
    assert!(
        status.success(),
        "serve failed: {}",
        std::fs::read_to_string(&serve_log).unwrap()
    );
    let files = recordings(&rec);
    let v = Voyage::read(&files[0]).unwrap();
    let last = v.statuses.last().unwrap();
    let r = |m: &std::collections::BTreeMap<String, u64>, k: &str| m[k];
    assert_eq!(r(&last.wave_field_rejected, "no_components"), 1);
    assert_eq!(r(&last.wave_field_rejected, "too_many_components"), 1);
    assert_eq!(r(&last.wave_field_rejected, "unknown_version"), 1);
    assert_eq!(r(&last.wave_field_rejected, "not_finite"), 1);
    assert_eq!(last.wave_field_accepted, 1);
    assert_eq!(r(&last.ship_state_rejected, "seq_repeated"), 1);
    assert_eq!(r(&last.ship_state_rejected, "not_finite"), 1);
    assert_eq!(r(&last.ship_state_rejected, "time_outlier"), 1);
    assert_eq!(r(&last.ship_state_rejected, "unknown_version"), 1);
    assert_eq!(r(&last.ship_state_rejected, "seq_backwards"), 1);
    // Every tick still forecast from the good messages only; the ticks after a rejection are
    // flagged degraded, the others not.
    assert_eq!(v.forecasts.len(), ticks);
    assert!(v.forecasts.iter().all(|f| f.validate().is_ok()));
    assert!(
        v.ship_states
            .iter()
            .all(|s| s.roll.is_finite() && s.t < 100.0)
    );
    let degraded: Vec<bool> = v
        .forecasts
        .iter()
        .map(|f| f.quality.iter().any(|q| q == "degraded"))
        .collect();
    assert!(degraded[0], "the bad wave fields came before tick 0");
    assert!(degraded[3] && degraded[4] && degraded[5] && degraded[6] && degraded[7]);
    assert!(!degraded[1] && !degraded[10]);
    let log = std::fs::read_to_string(&serve_log).unwrap();
    assert!(
        log.contains("ship_state rejected (not_finite): roll is NaN"),
        "{log}"
    );
    python_reads(&files[0]);
}

#[test]
fn a_killed_publisher_is_detected_and_its_restart_picked_up() {
    let _serial = serial();
    let dir = tempfile::tempdir().unwrap();
    let path = voyage(dir.path());
    let rec = dir.path().join("rec");
    let p = prefix("dead");
    let serve_log = dir.path().join("serve.log");
    // Live clock: ticks go on (stale) while the publisher is gone.
    let mut serve = spawn_serve(&p, "live", 4, 4, None, &rec, &serve_log);
    wait_listening(&serve_log);
    let r1_log = dir.path().join("replay1.log");
    let mut r1 = spawn_replay(&path, &p, "2", None, &r1_log);
    std::thread::sleep(Duration::from_secs(4));
    // kill -9: no clean-up by the publisher.
    signal(&r1, libc::SIGKILL);
    let _ = r1.wait();
    std::thread::sleep(Duration::from_secs(3));
    let r2_log = dir.path().join("replay2.log");
    let mut r2 = spawn_replay(&path, &p, "2", Some(30.0), &r2_log);
    let s2 = wait(&mut r2, Duration::from_secs(60), "replay 2", &r2_log);
    assert!(s2.success());
    std::thread::sleep(Duration::from_millis(500));
    // SIGTERM: the daemon finishes the tick, closes the recording and exits 0 promptly.
    let (exit_s, log) = stop(&mut serve, libc::SIGTERM, &serve_log);
    eprintln!("serve exited {exit_s:.2} s after SIGTERM");
    assert!(exit_s < 2.0, "exit took {exit_s} s");
    assert!(
        log.contains("died without cleaning up"),
        "dead node not reported: {log}"
    );

    let files = recordings(&rec);
    let mut forecasts = Vec::new();
    let mut statuses = Vec::new();
    for f in &files {
        let v = Voyage::read(f).unwrap(); // strict: every file closed cleanly
        forecasts.extend(v.forecasts);
        statuses.extend(v.statuses);
        python_reads(f);
    }
    let stale = |f: &ForecastJson| f.quality.iter().any(|q| q == "stale_ship_state");
    let first_stale = forecasts
        .iter()
        .position(stale)
        .expect("never flagged stale");
    let recovered = forecasts[first_stale..]
        .iter()
        .position(|f| !stale(f))
        .expect("never recovered after the restart");
    assert!(forecasts[first_stale + recovered].t >= 30.0);
    assert!(!stale(forecasts.last().unwrap()) || forecasts.last().unwrap().t > 59.0);
    assert!(statuses.last().unwrap().dead_nodes >= 1);
    // Stale was flagged within 1 s (data time) of the last ship state before the kill.
    let last_before = forecasts[..first_stale].last().unwrap();
    assert!(forecasts[first_stale].t - last_before.t <= 1.0 + 1e-9);
}

#[test]
fn a_killed_daemon_leaves_a_recording_readable_to_the_last_flush() {
    let _serial = serial();
    let dir = tempfile::tempdir().unwrap();
    let path = voyage(dir.path());
    let rec = dir.path().join("rec");
    let p = prefix("kill9");
    let serve_log = dir.path().join("serve.log");
    let mut serve = spawn_serve(&p, "live", 4, 4, None, &rec, &serve_log);
    wait_listening(&serve_log);
    let replay_log = dir.path().join("replay.log");
    let mut replay = spawn_replay(&path, &p, "2", None, &replay_log);
    // 4 s of wall time = 8 s of data, 16 ticks; the recorder flushes every second.
    std::thread::sleep(Duration::from_secs(4));
    signal(&serve, libc::SIGKILL);
    let _ = serve.wait();
    let _ = replay.kill();
    let _ = replay.wait();
    let files = recordings(&rec);
    assert_eq!(files.len(), 1, "{files:?}");
    // Not closed: the strict reader refuses it, the recovering one reads up to the last flush.
    assert!(Voyage::read(&files[0]).is_err());
    let v = Voyage::read_with(&files[0], ReadOptions { recover: true }).unwrap();
    assert!(v.damage.is_some());
    assert!(
        v.forecasts.len() >= 4,
        "only {} forecasts survived",
        v.forecasts.len()
    );
    assert!(v.forecasts.iter().all(|f| f.validate().is_ok()));
    // A forecast and its status are queued together: at most one apart at the cut.
    assert!(v.forecasts.len().abs_diff(v.statuses.len()) <= 1);
}

/// `serve --model <course keeping> --turning-model <turning>`: the daemon chooses the model by
/// what the ship does. Replaying the bundled turning circle (rudder over at t = 0), it
/// forecasts with the course-keeping model until the live mean motion spans its window and
/// with the turning model from then on, without switching back; replaying a course-keeping
/// voyage it never switches. Both models tick all along, so the one taken over is warm.
#[test]
fn serve_switches_to_the_turning_model_while_the_ship_turns() {
    let _serial = serial();
    let dir = tempfile::tempdir().unwrap();
    let root = env!("CARGO_MANIFEST_DIR");
    let turning = format!("{root}/config/models/turning-circle");
    let ids: Vec<String> = [MODEL, turning.as_str()]
        .iter()
        .map(|m| {
            shipcast::daemon::tick::Model::load(Path::new(m))
                .unwrap()
                .id_hex()
        })
        .collect();
    // A lockstep daemon with both bundled models, N 2, H 4, stopping after `ticks` ticks.
    let serve_pair = |p: &str, ticks: usize, rec: &Path, log: &Path| {
        let t = ticks.to_string();
        let args = [
            "serve",
            "--model",
            MODEL,
            "--turning-model",
            &turning,
            "--prefix",
            p,
            "--clock",
            "lockstep",
            "--members",
            "2",
            "--horizon",
            "4",
            "--ticks",
            &t,
            "--record-dir",
            rec.to_str().unwrap(),
        ];
        spawn(&args, log)
    };
    for (name, ticks) in [("turning-circle-0000", 160), ("course-keeping-0000", 160)] {
        let voyage = Path::new(root).join(format!("replay/{name}.mcap"));
        let p = prefix(&format!("switch-{name}"));
        let rec = dir.path().join(format!("rec-{name}"));
        let serve_log = dir.path().join(format!("serve-{name}.log"));
        let mut serve = serve_pair(&p, ticks, &rec, &serve_log);
        wait_listening(&serve_log);
        let replay_log = dir.path().join(format!("replay-{name}.log"));
        let mut replay = spawn_replay(&voyage, &p, "max", None, &replay_log);
        let status = wait(&mut serve, Duration::from_secs(120), "serve", &serve_log);
        let log = std::fs::read_to_string(&serve_log).unwrap();
        assert!(status.success(), "serve failed: {log}");
        let _ = wait(&mut replay, Duration::from_secs(30), "replay", &replay_log);
        let forecasts = Voyage::read(&recordings(&rec)[0]).unwrap().forecasts;
        assert_eq!(forecasts.len(), ticks, "{name}: a forecast per tick: {log}");
        for f in &forecasts {
            let want = if f.outputs == "turning" {
                &ids[1]
            } else {
                &ids[0]
            };
            assert_eq!(&f.model_id, want, "{name} t = {}: {}", f.t, f.outputs);
        }
        let first_turning = forecasts.iter().position(|f| f.outputs == "turning");
        if name.starts_with("turning") {
            let i = first_turning.unwrap_or_else(|| panic!("never switched: {log}"));
            let t = forecasts[i].t;
            assert!((29.0..=45.0).contains(&t), "switched at t = {t} s");
            assert!(forecasts[i..].iter().all(|f| f.outputs == "turning"));
            assert!(log.contains("the ship is turning"), "{log}");
            // Stopped in the turn, restarted where the voyage goes on: the keyframe is the
            // turning model's, and the daemon resumes with it, warm, from the first tick.
            let again_log = dir.path().join("serve-again.log");
            let p2 = prefix("switch-again");
            let mut again = serve_pair(&p2, 10, &rec, &again_log);
            wait_listening(&again_log);
            let from = forecasts.last().unwrap().t + 0.5;
            let mut replay = spawn_replay(&voyage, &p2, "max", Some(from), &replay_log);
            let status = wait(&mut again, Duration::from_secs(60), "serve", &again_log);
            let log = std::fs::read_to_string(&again_log).unwrap();
            assert!(status.success(), "serve failed: {log}");
            let _ = wait(&mut replay, Duration::from_secs(30), "replay", &replay_log);
            assert!(log.contains("the keyframe is the turning model's"), "{log}");
            let files = recordings(&rec);
            let resumed = Voyage::read(files.last().unwrap()).unwrap().forecasts;
            assert_eq!(resumed.len(), 10, "{log}");
            assert!(
                resumed
                    .iter()
                    .all(|f| f.outputs == "turning" && f.model_id == ids[1])
            );
        } else {
            assert_eq!(
                first_turning, None,
                "a course-keeping voyage switched: {log}"
            );
        }
    }
}
