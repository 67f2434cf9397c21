//! The ship's sensors end to end (`docs/sensors.md`): a recorded voyage sent as a ship's
//! sensors would send it (`shipcast replay --nmea`: NMEA 0183 in IEC 61162-450 datagrams, or
//! Seapath binary 23 telegrams, at 100 Hz attitude and 10 Hz GNSS over UDP on loopback), read by
//! a real `shipcast ingest` process that publishes `/ship_state` over iceoryx2, forecast by a
//! real lockstep `shipcast serve`. Against the same voyage fed as shipcast's own payload: the
//! forecast skill within 0.02 at every lead to 60 s, and the ship states the daemon recorded
//! within each format's resolution of the simulator's truth.

mod common;

use std::path::{Path, PathBuf};
use std::time::Duration;

use common::*;
use shipcast::horizon::{Acc, two_decimals};
use shipcast::ingest::emit::{Suite, tolerance};
use shipcast::ingest::geo::wrap;
use shipcast::msg::validity;
use shipcast::voyage::Voyage;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");
/// The in-envelope voyage (180 s, 361 ship states at 20 kn).
const VOYAGE: &str = "replay/course-keeping-0000.mcap";
/// Ticks each daemon runs: t = 0 … 120 s, the last forecast scored (the daemon's tick, not
/// the sensors, sets the test's pace).
const TICKS: u64 = 241;
/// H: 60 s at 0.5 s (N is 8).
const HORIZON: usize = 120;
/// The forecasts scored: issued after the daemon's 90 s warm-up, up to where the voyage still
/// holds the truth 60 s ahead, so every lead is scored on the same forecasts.
const SCORED: (f64, f64) = (90.0, 120.0);
/// The sensors' UTC at the voyage's t = 0 (2026-12-23 00:00 UTC) and the datum.
const EPOCH: &str = "1798070400";
const DATUM: &str = "43.4,-5.2";

fn voyage() -> PathBuf {
    Path::new(ROOT).join(VOYAGE)
}

/// A lockstep `serve` of the bundled course-keeping model on prefix `p`, listening.
fn serve(p: &str, dir: &Path) -> (std::process::Child, PathBuf, PathBuf) {
    let (rec, log) = (dir.join("rec"), dir.join("serve.log"));
    let s = spawn_serve(p, "lockstep", 8, HORIZON, Some(TICKS), &rec, &log);
    wait_listening(&log);
    (s, rec, log)
}

/// Waits for `serve` to finish its ticks and reads its one recording.
fn finished(serve: &mut std::process::Child, rec: &Path, log: &Path) -> Voyage {
    let status = wait(serve, Duration::from_secs(600), "serve", log);
    assert!(
        status.success(),
        "serve failed: {}",
        std::fs::read_to_string(log).unwrap()
    );
    let files = recordings(rec);
    assert_eq!(files.len(), 1, "{files:?}");
    Voyage::read(&files[0]).unwrap()
}

/// The voyage fed as shipcast's own payload.
fn direct(dir: &Path) -> Voyage {
    let p = prefix("ingest-direct");
    let (mut s, rec, log) = serve(&p, dir);
    let mut replay = spawn_replay(&voyage(), &p, "max", None, &dir.join("replay.log"));
    let v = finished(&mut s, &rec, &log);
    let _ = wait(
        &mut replay,
        Duration::from_secs(30),
        "replay",
        &dir.join("replay.log"),
    );
    v
}

/// The voyage through the sensors (`suite`, `framing`) and `shipcast ingest`: the recording
/// and the ingest's final counts (its JSON).
fn through_ingest(dir: &Path, suite: &str, framing: &str) -> (Voyage, serde_json::Value) {
    let p = prefix(&format!("ingest-{suite}"));
    let (mut s, rec, log) = serve(&p, dir);
    let ingest_log = dir.join("ingest.log");
    let mut ingest = spawn(
        &[
            "ingest",
            "--udp",
            "127.0.0.1:0",
            "--epoch",
            EPOCH,
            "--datum",
            DATUM,
            "--prefix",
            &p,
        ],
        &ingest_log,
    );
    // The port the system gave it, from its log.
    let mut port = None;
    wait_for(
        || {
            let l = std::fs::read_to_string(&ingest_log).unwrap_or_default();
            port = l
                .split("listening on udp ")
                .nth(1)
                .and_then(|r| r.split_whitespace().next().map(str::to_owned));
            port.is_some()
        },
        "the ingest's \"listening on udp\" line",
    );
    let to = port.unwrap();
    let replay_log = dir.join("replay.log");
    let v = voyage().display().to_string();
    let mut replay = spawn(
        &[
            "replay",
            &v,
            "--prefix",
            &p,
            "--speed",
            "20",
            "--flow-control",
            "--nmea",
            &to,
            "--nmea-suite",
            suite,
            "--nmea-framing",
            framing,
            "--epoch",
            EPOCH,
            "--datum",
            DATUM,
        ],
        &replay_log,
    );
    let rec = finished(&mut s, &rec, &log);
    let r = wait(&mut replay, Duration::from_secs(30), "replay", &replay_log);
    assert!(
        r.success(),
        "replay failed: {}",
        std::fs::read_to_string(&replay_log).unwrap()
    );
    signal(&ingest, libc::SIGTERM);
    let r = wait(&mut ingest, Duration::from_secs(10), "ingest", &ingest_log);
    let text = std::fs::read_to_string(&ingest_log).unwrap();
    assert!(r.success(), "ingest failed: {text}");
    let counts = text
        .split("ingest stopped: ")
        .nth(1)
        .and_then(|r| r.lines().next())
        .unwrap_or_else(|| panic!("no final counts in the ingest's log: {text}"));
    (rec, serde_json::from_str(counts).unwrap())
}

/// Per lead `h = 0..=H`, per DoF: the scores of the forecasts issued in [`SCORED`] against the
/// voyage's truth.
fn scores(rec: &Voyage, truth: &Voyage) -> Vec<[Acc; 6]> {
    let at = |t: f64| {
        let s = truth.ship_states.get((t / 0.5).round() as usize)?;
        assert!((s.t - t).abs() < 1e-9, "the truth at {t} is at {}", s.t);
        Some([s.u, s.v, s.z, s.roll, s.pitch, s.yaw])
    };
    let mut acc = vec![[Acc::default(); 6]; HORIZON + 1];
    let scored = rec
        .forecasts
        .iter()
        .filter(|f| (SCORED.0..=SCORED.1).contains(&f.t));
    for f in scored {
        assert_eq!(f.dofs[0].mean.len(), HORIZON);
        for (d, dof) in f.dofs.iter().enumerate() {
            let series = std::iter::once((dof.nowcast_mean, dof.nowcast_std))
                .chain(dof.mean.iter().copied().zip(dof.std.iter().copied()));
            for (h, (mu, sd)) in series.enumerate() {
                let y = at(f.t + h as f64 * f.dt).expect("the truth 60 s ahead")[d];
                acc[h][d].add(mu, sd, y);
            }
        }
    }
    assert_eq!(acc[0][0].n, 61, "forecasts scored");
    acc
}

const DOFS: [&str; 6] = ["u", "v", "heave", "roll", "pitch", "yaw"];

/// The ingest's states in the recording against the truth, each quantity within its format's
/// resolution; the worst error as a share of it, per quantity.
fn states_within_resolution(rec: &Voyage, truth: &Voyage, suite: Suite) -> [f64; 12] {
    let speed = truth
        .ship_states
        .iter()
        .map(|s| s.u.hypot(s.v))
        .fold(0.0, f64::max);
    let tol = tolerance(suite, speed);
    let bit = [
        validity::POSITION_XY,
        validity::POSITION_XY,
        validity::HEAVE,
        validity::ROLL_PITCH,
        validity::ROLL_PITCH,
        validity::YAW,
        validity::LINEAR_VELOCITY,
        validity::LINEAR_VELOCITY,
        validity::LINEAR_VELOCITY,
        validity::ANGULAR_VELOCITY,
        validity::ANGULAR_VELOCITY,
        validity::ANGULAR_VELOCITY,
    ];
    let mut worst = [0.0f64; 12];
    assert!(rec.ship_states.len() as u64 >= TICKS);
    for s in &rec.ship_states {
        let want = truth.ship_states[(s.t / 0.5).round() as usize];
        assert_eq!(s.t, want.t, "the ingest's tick times are the voyage's");
        if s.t >= 0.5 {
            assert_eq!(
                s.validity,
                validity::ALL & !validity::RUDDER,
                "t {}: validity {:#x}",
                s.t,
                s.validity
            );
        }
        let got = [
            s.x, s.y, s.z, s.roll, s.pitch, s.yaw, s.u, s.v, s.w, s.p, s.q, s.r,
        ];
        let exp = [
            want.x, want.y, want.z, want.roll, want.pitch, want.yaw, want.u, want.v, want.w,
            want.p, want.q, want.r,
        ];
        for i in 0..12 {
            let Some(tol) = tol[i].filter(|_| s.validity & bit[i] != 0) else {
                continue;
            };
            let d = got[i] - exp[i];
            let e = if i == 5 { wrap(d).abs() } else { d.abs() };
            worst[i] = worst[i].max(e / tol);
            assert!(
                e <= tol,
                "{suite:?} t {}: quantity {i} off by {e} > {tol}",
                s.t
            );
        }
    }
    worst
}

#[test]
fn a_voyage_through_the_sensors_and_the_ingest_forecasts_as_one_fed_directly() {
    let _g = serial();
    let truth = Voyage::read(voyage()).unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let dir = |name: &str| {
        let d = tmp.path().join(name);
        std::fs::create_dir_all(&d).unwrap();
        d
    };
    let base = scores(&direct(&dir("direct")), &truth);
    for (suite, framing, which) in [
        ("nmea", "450", Suite::Nmea),
        ("seapath23", "450", Suite::Seapath23),
    ] {
        let dir = dir(suite);
        let (rec, counts) = through_ingest(&dir, suite, framing);
        eprintln!("{suite}: the ingest's counts {counts}");
        assert_eq!(counts["lost"], 0, "{counts}");
        assert!(
            counts["rejected"].as_object().is_some_and(|r| r.is_empty()),
            "{counts}"
        );
        assert!(counts["published"].as_u64().unwrap() >= TICKS, "{counts}");
        let worst = states_within_resolution(&rec, &truth, which);
        eprintln!("{suite}: ship state worst error / half-resolution {worst:.2?}");

        let got = scores(&rec, &truth);
        let mut worst_gap = (0.0f64, 0, 0);
        for h in 0..=HORIZON {
            for d in 0..6 {
                let (a, b) = (base[h][d].skill(), got[h][d].skill());
                if !(a.is_finite() && b.is_finite()) {
                    continue;
                }
                if (a - b).abs() > worst_gap.0 {
                    worst_gap = ((a - b).abs(), h, d);
                }
            }
        }
        for d in 0..6 {
            let row = |acc: &[[Acc; 6]]| {
                [0, 20, 60, 120]
                    .map(|h| two_decimals(acc[h][d].skill()))
                    .join(" / ")
            };
            eprintln!(
                "{suite}: {} skill now / 10 / 30 / 60 s: direct {}, through the ingest {}",
                DOFS[d],
                row(&base),
                row(&got)
            );
        }
        let (gap, h, d) = worst_gap;
        eprintln!(
            "{suite}: largest skill difference {gap:.4} ({} at {} s)",
            DOFS[d],
            h as f64 * 0.5
        );
        assert!(
            gap <= 0.02,
            "{suite}: skill of {} at {} s differs by {gap}",
            DOFS[d],
            h as f64 * 0.5
        );
    }
}
