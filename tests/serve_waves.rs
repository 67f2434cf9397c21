//! `shipcast serve` forecasting from a wave sensor: a voyage of the sensor scenario
//! (`config/scenarios/course-keeping-sensor.toml`) replayed with only `/ship_state` and
//! `/wave_record` (`--without wave_field`), the daemon reconstructing the field
//! (`[reconstruction]`) on its own thread; the recording read back and checked against the
//! same code run here (reconstruction, prediction zone, valid steps). And bad wave records
//! rejected and counted. Processes one at a time ([`SERIAL`]), each test its own prefix.

use std::path::{Path, PathBuf};
use std::time::Duration;

use shipcast::daemon::config::ReconstructionSection;
use shipcast::daemon::reconstructor::{Feed, reconstruct_job};
use shipcast::daemon::tick::{self, Model, ShipSample};
use shipcast::frame::Pose;
use shipcast::msg::{WaveRecord, WaveSample};
use shipcast::vessel::scenario::Scenario;
use shipcast::voyage::Voyage;

mod common;
use common::*;

const DURATION_S: f64 = 80.0;
const WINDOW_S: f64 = 30.0;
const EVERY: u64 = 2;
const HORIZON: usize = 20;

/// An 80 s voyage of the sensor scenario (seed 5, run 0).
fn sensor_voyage(dir: &Path) -> PathBuf {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("config/scenarios/course-keeping-sensor.toml");
    let mut sc = Scenario::load(&path).unwrap();
    sc.config.duration = DURATION_S;
    let run = sc.run(5, 0).unwrap();
    let out = dir.join("sensor.mcap");
    shipcast::voyage::write_voyage(&out, &sc, 5, 0, &run).unwrap();
    out
}

/// The daemon's `[reconstruction]` for the test: a 30 s window every second, the default band
/// (bins 0.42–1.05 rad/s of the 30 s window: group velocities 4.7–11.7 m/s).
fn section() -> ReconstructionSection {
    ReconstructionSection {
        enabled: true,
        window_s: WINDOW_S,
        every_ticks: EVERY,
        ..ReconstructionSection::default()
    }
}

#[test]
fn a_voyage_with_only_ship_states_and_wave_records_is_forecast_from_the_reconstruction() {
    let _serial = serial();
    let dir = tempfile::tempdir().unwrap();
    let voyage = sensor_voyage(dir.path());
    let source = Voyage::read(&voyage).unwrap();
    assert!(!source.wave_records.is_empty(), "the scenario has a sensor");
    let ticks = source.ship_states.len() as u64; // 161: t = 0 … 80 s
    let rec = dir.path().join("rec");
    let p = prefix("waves");
    let serve_log = dir.path().join("serve.log");
    let mut serve =
        spawn_reconstructing_serve(dir.path(), section(), &p, HORIZON, ticks, &rec, &serve_log);
    wait_listening(&serve_log);
    let r = replay_without_field(
        &mut serve,
        &serve_log,
        Duration::from_secs(120),
        &voyage,
        &p,
        &rec,
    );
    let log = std::fs::read_to_string(&serve_log).unwrap();
    // Every input recorded: the ship states and the wave records as published.
    assert_eq!(r.ship_states.len(), source.ship_states.len());
    assert_eq!(r.wave_records, source.wave_records);
    // No field until the records span the 30 s window: the first reconstruction runs at the
    // tick t = 30 s (tick 60, a multiple of every_ticks) and is used from t = 30.5 s.
    let first_t = 30.5;
    assert!(!r.forecasts.is_empty(), "no forecast: {log}");
    assert_eq!(r.forecasts[0].t, first_t);
    assert_eq!(
        r.forecasts.len() as u64,
        ticks - (first_t / 0.5) as u64,
        "a forecast every tick from then on"
    );
    let last = r.statuses.last().unwrap();
    assert_eq!(last.reconstruction_failures, 0, "{log}");
    assert_eq!(last.wave_record_accepted, source.wave_records.len() as u64);
    assert_eq!(last.wave_field_accepted, 0);
    assert!(last.reconstruction_compute > 0.0);

    // The recorded /wave_field is the reconstruction: one per cadence slot from t = 30 s,
    // each exactly what the same feed and reconstruction give here from the recorded records.
    let mut feed = Feed::new(&section());
    let cfg = section().reconstruct_config();
    let mut records = r.wave_records.iter().peekable();
    let mut expected = Vec::new();
    for s in &r.ship_states {
        while let Some(w) = records.next_if(|w| w.t <= s.t) {
            feed.push(w);
        }
        if let Some(job) = feed.due(s.t) {
            let job = job.unwrap();
            let done = reconstruct_job(&job, &cfg);
            expected.push((job.t_end, done.result.unwrap()));
        }
    }
    // The last job (t = 80 s) finished after the last tick and was never taken.
    assert_eq!(r.wave_fields.len(), expected.len() - 1);
    assert_eq!(
        r.statuses.last().unwrap().reconstructions,
        expected.len() as u64 - 1
    );
    for (w, (t, e)) in r.wave_fields.iter().zip(&expected) {
        assert_eq!(w.t, *t);
        assert_eq!(
            shipcast::waves::WaveField::from(w),
            e.field,
            "field of the window ending t = {t} s"
        );
    }
    assert_eq!(r.wave_fields[0].t, 30.0);

    // valid_steps and the flag: the zone of the field in effect at each tick (the newest
    // reconstruction of a window ending before the tick), over the model's frame path.
    let model = Model::load(Path::new(MODEL)).unwrap();
    let layout = &model.meta.probes;
    let mut short = 0;
    for f in &r.forecasts {
        let (_, rec) = expected
            .iter()
            .rev()
            .find(|(t, _)| *t < f.t - 1e-9)
            .unwrap();
        let s = r.ship_states.iter().find(|s| s.t == f.t).unwrap();
        let ship = ShipSample {
            t: s.t,
            pose: Pose {
                x: s.x,
                y: s.y,
                yaw: s.yaw,
            },
            y: None,
        };
        // The daemon's track: the ship states of the last MOTION_WINDOW_S.
        let track: std::collections::VecDeque<ShipSample> = r
            .ship_states
            .iter()
            .filter(|x| x.t <= f.t && x.t >= f.t - tick::MOTION_WINDOW_S - 1e-9)
            .map(|x| ShipSample {
                t: x.t,
                pose: Pose {
                    x: x.x,
                    y: x.y,
                    yaw: x.yaw,
                },
                y: None,
            })
            .collect();
        let live = tick::live_frame(&model, &track, &ship, f.t);
        let path = tick::frame_path(&model, &live, HORIZON);
        let times: Vec<f64> = (0..=HORIZON).map(|h| f.t + h as f64 * 0.5).collect();
        let valid = tick::valid_steps(Some(&rec.zone.clone().into()), layout, &path, &times);
        assert_eq!(f.valid_steps as usize, valid, "t = {}", f.t);
        let flagged = f.quality.iter().any(|q| q == "outside_prediction_zone");
        assert_eq!(flagged, valid < HORIZON, "t = {}", f.t);
        short += usize::from(flagged);
    }
    // The sensor moves with the ship at about 7.3 m/s along the waves, inside the default
    // band's group velocities: the zone is empty (docs/reconstruction.md), every forecast is
    // flagged.
    assert_eq!(short, r.forecasts.len());
    python_reads(&recordings(&rec)[0]);
}

#[test]
fn bad_wave_records_are_rejected_and_counted() {
    let _serial = serial();
    let dir = tempfile::tempdir().unwrap();
    let fed = Fed::<WaveRecord>::start(dir.path(), "badrec", 8, |n| n.wave_record());
    let record = |seq: u64, t: f64| {
        let mut r = WaveRecord {
            seq,
            t,
            count: 1,
            ..WaveRecord::default()
        };
        r.samples[0] = WaveSample {
            t,
            x: 0.0,
            y: 0.0,
            eta: 0.5,
        };
        r
    };
    fed.ship(0);
    let mut nan = record(1, 0.0);
    nan.samples[0].eta = f64::NAN;
    let bad = [
        record(0, 0.0),
        record(0, 0.0), // seq repeated
        nan,
        WaveRecord {
            version: 5,
            ..record(2, 0.0)
        },
        WaveRecord {
            count: 1000,
            ..record(3, 0.0)
        },
        record(4, 500.0), // far ahead of the ship state
    ];
    for r in &bad {
        fed.other.send(r).unwrap();
        pace();
    }
    let ticks = fed.ticks;
    let (v, log) = fed.finish();
    let last = v.statuses.last().unwrap();
    let n = |k: &str| last.wave_record_rejected[k];
    assert_eq!(last.wave_record_accepted, 1);
    assert_eq!(n("seq_repeated"), 1);
    assert_eq!(n("not_finite"), 1);
    assert_eq!(n("unknown_version"), 1);
    assert_eq!(n("too_many_components"), 1);
    assert_eq!(n("time_outlier"), 1);
    // Only the good record is recorded; the reconstruction is off (the default): no field,
    // no forecast, but the ticks and their status go on.
    assert_eq!(v.wave_records.len(), 1);
    assert!(v.forecasts.is_empty());
    assert_eq!(v.statuses.len(), ticks);
    assert!(log.contains("wave_record rejected (not_finite)"), "{log}");
}
