//! `shipcast serve` forecasting from a wave radar (issue 16): a small voyage of the radar
//! scenario (`config/scenarios/course-keeping-radar.toml` at CI size: 80 s, coarse rays, a
//! narrower annulus) replayed with only `/ship_state` and `/wave_scan` (`--without wave_field`),
//! the daemon reassembling the scans into rotations and inverting them (`[reconstruction]
//! source = "radar"`) on its own thread. The recording read back: the scans as published, the
//! forecasts' `valid_steps` from the radar's zone (> 0 once warm) and equal to what the same
//! feed and inversion give here from the recorded scans. And the message's payload layout
//! against the Python client's, and bad scans rejected and counted; a σ calibration fitted from
//! the radar's field (`calibrate --source radar`) kept for the radar. Processes one at a time
//! ([`SERIAL`]), each test its own prefix.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use shipcast::daemon::config::{ReconstructionSection, ReconstructionSource};
use shipcast::daemon::radar_feed::{RadarFeed, RadarFeedConfig, radar_job};
use shipcast::daemon::tick::{self, Model, ShipSample};
use shipcast::frame::Pose;
use shipcast::msg::{self, ScanRay, WaveScan, WaveScanJson};
use shipcast::vessel::scenario::Scenario;
use shipcast::voyage::Voyage;
use shipcast::waves::radar::RadarConfig;
use shipcast::waves::reconstruct::DirectionSetting;

mod common;
use common::*;

const DURATION_S: f64 = 80.0;
const WINDOW_S: f64 = 50.0;
const HORIZON: usize = 20;

/// The scenario's radar at CI size: 150–750 m in 7.5 m cells (80), a ray every 2° (180), so a
/// rotation is two messages (128 + 52 rays); shadowing, tilt and noise on as in the scenario.
fn ci_radar(cfg: RadarConfig) -> RadarConfig {
    RadarConfig {
        range_min_m: 150.0,
        range_max_m: 750.0,
        azimuth_step_deg: 2.0,
        ..cfg
    }
}

/// An 80 s voyage of the radar scenario (seed 5, run 0) at CI size.
fn radar_voyage(dir: &Path) -> PathBuf {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("config/scenarios/course-keeping-radar.toml");
    let mut sc = Scenario::load(&path).unwrap();
    sc.config.duration = DURATION_S;
    sc.config.radar = sc.config.radar.map(ci_radar);
    let run = sc.run(5, 0).unwrap();
    let out = dir.join("radar.mcap");
    shipcast::voyage::write_voyage(&out, &sc, 5, 0, &run).unwrap();
    out
}

/// The daemon's radar feed: a 50 s window out to the annulus' 750 m every 2 s, the direction
/// given (the sea's, 45°: waves from 135° off a ship heading along earth x), a grid of 40
/// wavenumbers (the `2π / 1.5 km` resolution of the disc) × 3 directions.
fn feed_config() -> RadarFeedConfig {
    let mut c = RadarFeedConfig {
        every_s: 2.0,
        direction: DirectionSetting::Given {
            direction_deg: 45.0,
        },
        ..RadarFeedConfig::default()
    };
    c.inversion.window_s = WINDOW_S;
    c.inversion.range_max_m = 750.0;
    c.inversion.omega_max = 1.2;
    c.inversion.omega_count = 40;
    c.inversion.max_samples = 3000;
    c
}

fn section() -> ReconstructionSection {
    ReconstructionSection {
        enabled: true,
        source: ReconstructionSource::Radar,
        radar: feed_config(),
        ..ReconstructionSection::default()
    }
}

#[test]
fn a_voyage_with_only_ship_states_and_wave_scans_is_forecast_from_the_radar() {
    let _serial = serial();
    let dir = tempfile::tempdir().unwrap();
    let voyage = radar_voyage(dir.path());
    let source = Voyage::read(&voyage).unwrap();
    let sweeps = source.sweeps();
    // 80 s of 2 s rotations: 40, each two messages, reassembled whole.
    assert_eq!(sweeps.len(), 40);
    assert_eq!(source.wave_scans.len(), 80);
    assert!(sweeps.iter().all(|s| s.rays.len() == 180));
    assert!(source.wave_records.is_empty());
    let ticks = source.ship_states.len() as u64; // 161: t = 0 … 80 s
    let rec = dir.path().join("rec");
    let p = prefix("radar");
    let serve_log = dir.path().join("serve.log");
    let mut serve =
        spawn_reconstructing_serve(dir.path(), section(), &p, HORIZON, ticks, &rec, &serve_log);
    wait_listening(&serve_log);
    let r = replay_without_field(
        &mut serve,
        &serve_log,
        Duration::from_secs(180),
        &voyage,
        &p,
        &rec,
    );
    let log = std::fs::read_to_string(&serve_log).unwrap();
    // Every input recorded: the ship states and the scans as published.
    assert_eq!(r.ship_states.len(), source.ship_states.len());
    assert_eq!(r.wave_scans, source.wave_scans);
    assert!(r.wave_records.is_empty());
    let last = r.statuses.last().unwrap();
    assert_eq!(last.reconstruction_failures, 0, "{log}");
    assert_eq!(last.wave_field_accepted, 0);
    assert!(last.reconstructions > 0, "{log}");
    // Every scan accepted and counted in the status.
    assert_eq!(last.wave_scan_accepted as usize, source.wave_scans.len());
    assert_eq!(last.wave_scan_rejected.values().sum::<u64>(), 0, "{log}");

    // The same feed and inversion here, from the recorded scans as the daemon got them (each
    // rotation once its last sector is in, before the ship state of its time).
    let cfg = feed_config();
    let mut feed = RadarFeed::new(&cfg);
    let mut asm = shipcast::waves::wire::SweepAssembler::new();
    let mut scans = r.wave_scans.iter().peekable();
    let mut expected = Vec::new();
    for s in &r.ship_states {
        while let Some(m) = scans.next_if(|m| m.t <= s.t) {
            for sweep in asm.push(m) {
                feed.push(sweep);
            }
        }
        if let Some(job) = feed.due(s.t) {
            let done = radar_job(&job, &cfg);
            expected.push((job.t_end, done.into_sample().unwrap()));
        }
    }
    assert!(!expected.is_empty());
    // The recorded /wave_field is the inversion: each exactly the one computed here (the last
    // job may have finished after the last tick).
    assert!(r.wave_fields.len() + 1 >= expected.len() && r.wave_fields.len() <= expected.len());
    assert_eq!(last.reconstructions, r.wave_fields.len() as u64);
    for (w, (t, e)) in r.wave_fields.iter().zip(&expected) {
        assert_eq!(w.t, *t);
        assert_eq!(
            shipcast::waves::WaveField::from(w),
            e.field,
            "field of the window ending t = {t} s"
        );
    }

    // valid_steps and the flag: the radar zone of the field in effect at each tick (the
    // newest inversion of a window ending before the tick), over the model's frame path.
    assert!(!r.forecasts.is_empty(), "no forecast: {log}");
    assert!(r.forecasts[0].t > expected[0].0);
    let model = Model::load(Path::new(MODEL)).unwrap();
    let layout = &model.meta.probes;
    let mut inside = 0;
    for f in &r.forecasts {
        let (_, field) = expected
            .iter()
            .rev()
            .find(|(t, _)| *t < f.t - 1e-9)
            .unwrap();
        let pose = |x: &msg::ShipStateJson| ShipSample {
            t: x.t,
            pose: Pose {
                x: x.x,
                y: x.y,
                yaw: x.yaw,
            },
            y: None,
        };
        let s = r.ship_states.iter().find(|s| s.t == f.t).unwrap();
        let track: std::collections::VecDeque<ShipSample> = r
            .ship_states
            .iter()
            .filter(|x| x.t <= f.t && x.t >= f.t - tick::MOTION_WINDOW_S - 1e-9)
            .map(pose)
            .collect();
        let live = tick::live_frame(&model, &track, &pose(s), f.t);
        let path = tick::frame_path(&model, &live, HORIZON);
        let times: Vec<f64> = (0..=HORIZON).map(|h| f.t + h as f64 * 0.5).collect();
        let valid = tick::valid_steps(field.zone.as_ref(), layout, &path, &times);
        assert!(
            matches!(field.zone, Some(shipcast::waves::Zone::Radar(_))),
            "a radar zone"
        );
        assert_eq!(f.valid_steps as usize, valid, "t = {}", f.t);
        let flagged = f.quality.iter().any(|q| q == "outside_prediction_zone");
        assert_eq!(flagged, valid < HORIZON, "t = {}", f.t);
        inside += usize::from(valid > 0);
    }
    // Once warm, the radar's zone reaches the ship: valid steps in every forecast.
    assert_eq!(
        inside,
        r.forecasts.len(),
        "valid_steps: {:?}",
        r.forecasts
            .iter()
            .map(|f| f.valid_steps)
            .collect::<Vec<_>>()
    );
    python_reads(&recordings(&rec)[0]);
}

/// Bad scans over real iceoryx2: rejected with a named reason and counted (the stop line),
/// the good one recorded; the daemon keeps ticking.
/// `calibrate --source radar`: the σ scale fitted with the field the daemon inverts from the
/// voyage's recorded scans lands in `calibration_by_source.radar`, beside the received field's
/// `calibration`, which stays as it was (and the weights byte for byte); a daemon forecasting
/// from the radar puts it in effect, one from another source does not.
#[test]
fn a_calibration_fitted_from_the_radar_is_kept_for_the_radar() {
    use shipcast::horizon::{CalibrationMethod, CalibrationSource, RunConfig, calibrate_dir};
    use shipcast::model::dir;
    let tmp = tempfile::tempdir().unwrap();
    let voyages = tmp.path().join("voyages");
    std::fs::create_dir(&voyages).unwrap();
    radar_voyage(&voyages);
    let bundled = Path::new(env!("CARGO_MANIFEST_DIR")).join("config/models/course-keeping");
    let model_dir = tmp.path().join("model");
    std::fs::create_dir(&model_dir).unwrap();
    for f in [dir::META_FILE, dir::WEIGHTS_FILE] {
        std::fs::copy(bundled.join(f), model_dir.join(f)).unwrap();
    }
    // The bundled model carries a radar block already: start from one without.
    let mut before = dir::load(&model_dir).unwrap().meta;
    assert!(before.calibration_by_source.contains_key("radar"));
    before.calibration_by_source.clear();
    dir::save_meta(&model_dir, &before).unwrap();
    assert!(before.calibration.is_some());
    let weights = std::fs::read(model_dir.join(dir::WEIGHTS_FILE)).unwrap();

    let mut cfg = RunConfig::daemon_defaults();
    cfg.horizon = HORIZON;
    cfg.warmup_s = 10.0; // the voyage is 80 s and the radar's window 50 s
    cfg.score_every = 1;
    let source = CalibrationSource::Radar(feed_config());
    let block = calibrate_dir(
        &model_dir,
        &[&voyages],
        &cfg,
        CalibrationMethod::ConformalQ95,
        &source,
        serde_json::json!({}),
    )
    .unwrap();
    assert!(block.forecasts > 0, "{block:?}");
    assert_eq!(block.scale.len(), 6);
    assert!(block.scale.iter().all(|row| row.len() == HORIZON + 1));

    let after = dir::load(&model_dir).unwrap().meta;
    assert_eq!(
        after.calibration, before.calibration,
        "the received field's block is kept"
    );
    assert_eq!(after.calibration_by_source.get("radar"), Some(&block));
    assert_eq!(
        std::fs::read(model_dir.join(dir::WEIGHTS_FILE)).unwrap(),
        weights
    );

    let mut radar = after.clone();
    assert!(radar.use_calibration_of(Some("radar")));
    assert_eq!(radar.calibration.as_ref(), Some(&block));
    let mut sensor = after.clone();
    assert!(!sensor.use_calibration_of(Some("sensor")));
    assert_eq!(sensor.calibration, before.calibration);

    // A voyage without scans cannot be calibrated from the radar: said, with the file.
    let plain = tmp.path().join("plain");
    std::fs::create_dir(&plain).unwrap();
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("config/scenarios/course-keeping.toml");
    let mut sc = Scenario::load(&path).unwrap();
    sc.config.duration = 20.0;
    let run = sc.run(6, 0).unwrap();
    shipcast::voyage::write_voyage(&plain.join("plain.mcap"), &sc, 6, 0, &run).unwrap();
    let e = calibrate_dir(
        &model_dir,
        &[&plain],
        &cfg,
        CalibrationMethod::ConformalQ95,
        &source,
        serde_json::json!({}),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("plain.mcap: no /wave_scan to invert"), "{e}");
}

#[test]
fn bad_wave_scans_are_rejected_and_counted() {
    let _serial = serial();
    let dir = tempfile::tempdir().unwrap();
    let fed = Fed::<WaveScan>::start(dir.path(), "badscan", 8, |n| n.wave_scan());
    let scan = |seq: u64, t: f64| WaveScanJson {
        version: msg::WAVE_SCAN_VERSION,
        seq,
        t,
        kind: shipcast::waves::radar::ReturnKind::Tilt,
        rotation: seq,
        first_ray: 0,
        rotation_rays: 2,
        height_m: 25.0,
        range_min_m: 300.0,
        range_cell_m: 7.5,
        cells: 2,
        rays: (0..2)
            .map(|i| msg::ScanRayJson {
                t: t - 0.1 * f64::from(1 - i),
                bearing: 0.0,
                azimuth: 0.0,
                x: 0.0,
                y: 0.0,
                values: vec![0.3, 0.0],
                shadowed: vec![1],
            })
            .collect(),
    };
    let send = |m: &WaveScanJson, f: &dyn Fn(&mut WaveScan)| {
        fed.other
            .send_with(|p| {
                p.fill_from(m).unwrap();
                f(p);
                true
            })
            .unwrap();
    };
    fed.ship(0);
    send(&scan(0, 0.5), &|_| {});
    pace();
    send(&scan(0, 0.5), &|_| {}); // seq repeated
    pace();
    send(&scan(1, 0.5), &|p| p.values[0] = f32::INFINITY);
    pace();
    send(&scan(2, 0.5), &|p| {
        p.rays[1] = ScanRay {
            t: -1.0,
            ..p.rays[1]
        }
    });
    pace();
    send(&scan(3, 0.5), &|p| p.ray_count = 1000);
    pace();
    send(&scan(4, 500.0), &|_| {}); // far ahead of the ship state
    pace();
    let ticks = fed.ticks;
    let (v, log) = fed.finish();
    assert_eq!(v.wave_scans.len(), 1, "only the good scan is recorded");
    assert_eq!(v.wave_scans[0], scan(0, 0.5));
    assert_eq!(v.statuses.len(), ticks);
    for reason in [
        "not_finite",
        "invalid",
        "too_many_components",
        "time_outlier",
    ] {
        assert!(
            log.contains(&format!("wave_scan rejected ({reason})")),
            "{reason}: {log}"
        );
    }
    assert!(log.contains("rays[0].values[0] is inf"), "{log}");
    assert!(log.contains("rays[1].t"), "{log}");
    // The status counts: 1 accepted; seq_repeated, not_finite, invalid,
    // too_many_components, time_outlier one each, nothing else.
    let last = v.statuses.last().unwrap();
    assert_eq!(last.wave_scan_accepted, 1);
    let rejected: Vec<(&str, u64)> = last
        .wave_scan_rejected
        .iter()
        .filter(|(_, n)| **n > 0)
        .map(|(r, n)| (r.as_str(), *n))
        .collect();
    // (a BTreeMap: by name)
    let expected = [
        ("invalid", 1),
        ("not_finite", 1),
        ("seq_repeated", 1),
        ("time_outlier", 1),
        ("too_many_components", 1),
    ];
    assert_eq!(rejected, expected, "{log}");
}

/// The Python client's `WaveScan` / `ScanRay` mirror the Rust layout.
#[test]
fn the_python_scan_payload_has_the_rust_layout() {
    let v = python_layouts();
    check_layout!(
        v,
        ScanRay,
        "shipcast::ScanRay.v1",
        [t, bearing, azimuth, x, y]
    );
    check_layout!(
        v,
        WaveScan,
        "shipcast::WaveScan.v1",
        [
            version,
            kind,
            seq,
            t,
            rotation,
            height_m,
            range_min_m,
            range_cell_m,
            first_ray,
            rotation_rays,
            ray_count,
            cell_count,
            rays,
            values,
        ]
    );
}

#[test]
fn inspect_draws_a_rotation_beside_the_true_sea() {
    let dir = tempfile::tempdir().unwrap();
    let voyage = radar_voyage(dir.path());
    let svg = dir.path().join("scan.svg");
    let run = |at: &str| {
        std::process::Command::new(BIN)
            .args(["inspect", voyage.to_str().unwrap(), "--scan-image"])
            .arg(&svg)
            .args(["--scan-at", at])
            .output()
            .unwrap()
    };
    let out = run("41.3");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    // Rotations start every 2 s: the one drawn is the last starting at or before 41.3 s.
    assert!(
        stdout.contains("radar rotation from t = 40.0 s drawn into")
            && stdout.contains("beside the true sea"),
        "{stdout}"
    );
    let image = std::fs::read_to_string(&svg).unwrap();
    assert!(image.starts_with("<svg") && image.trim_end().ends_with("</svg>"));
    assert!(
        image.contains("radar return: tilt modulation"),
        "the scenario's return is the tilt"
    );
    assert!(image.contains("true elevation at the same cells and times"));
    assert!(
        image.contains("hidden"),
        "shadowing is on: some cells are grey"
    );
    // Before the first rotation there is nothing to draw: an error that says so.
    let out = run("-1");
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("no radar rotation to draw starting at or before t = -1 s")
            && stderr.contains("80 /wave_scan messages, 40 rotations"),
        "{stderr}"
    );
}

/// What a minute of the scenario's radar costs on disk (printed; `--nocapture`), at its full
/// size (360 rays × 120 cells every 2 s) and with the radar's default 2000 m annulus.
#[test]
#[ignore = "a measurement: cargo test --test radar radar_voyage_size -- --ignored --nocapture"]
fn radar_voyage_size() {
    let dir = tempfile::tempdir().unwrap();
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("config/scenarios/course-keeping-radar.toml");
    for range_max_m in [1200.0, 2000.0] {
        let mut sc = Scenario::load(&path).unwrap();
        sc.config.duration = 60.0;
        sc.config.radar = sc.config.radar.map(|r| RadarConfig { range_max_m, ..r });
        let run = sc.run(1, 0).unwrap();
        let with = dir.path().join("with.mcap");
        let started = Instant::now();
        shipcast::voyage::write_voyage(&with, &sc, 1, 0, &run).unwrap();
        let write_s = started.elapsed().as_secs_f64();
        sc.config.radar = None;
        let without = dir.path().join("without.mcap");
        shipcast::voyage::write_voyage(&without, &sc, 1, 0, &run).unwrap();
        let size = |p: &Path| std::fs::metadata(p).unwrap().len() as f64;
        let v = Voyage::read(&with).unwrap();
        let cells: usize = v
            .wave_scans
            .iter()
            .map(|m| m.rays.len() * m.cells as usize)
            .sum();
        println!(
            "radar 300-{range_max_m} m: {} messages, {cells} cells in 60 s; voyage {:.2} MB \
             (without the radar {:.3} MB): {:.2} MB per minute of radar, {:.2} bytes per cell; \
             written in {write_s:.1} s",
            v.wave_scans.len(),
            size(&with) / 1e6,
            size(&without) / 1e6,
            (size(&with) - size(&without)) / 1e6,
            (size(&with) - size(&without)) / cells as f64,
        );
    }
}
