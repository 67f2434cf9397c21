//! The independent Python client (`clients/python/shipcast_client.py`, the iceoryx2 PyPI
//! bindings) against the real daemon: its ctypes payloads have the Rust layout, and it receives
//! every forecast of a replayed voyage with the values the daemon recorded, bit for bit (f64 →
//! Python `repr` in JSON → f64). Needs the `iceoryx2` bindings: `scripts/test` sets them up in `.venv/`.

use std::time::Duration;

use shipcast::msg::{Forecast, ForecastJson, Status};
use shipcast::voyage::Voyage;

mod common;
use common::*;

#[test]
fn the_python_payloads_have_the_rust_layout() {
    let v = python_layouts();
    check_layout!(
        v,
        Forecast,
        "shipcast::Forecast.v1",
        [
            version,
            quality,
            seq,
            t,
            dt,
            horizon,
            members,
            outputs,
            warmup_remaining,
            valid_steps,
            reserved,
            model_id,
            nowcast_mean,
            nowcast_std,
            mean,
            std,
        ]
    );
    check_layout!(
        v,
        Status,
        "shipcast::Status.v6",
        [
            version,
            quality,
            seq,
            t,
            ticks,
            forecasts,
            late_ticks,
            resyncs,
            dead_nodes,
            ship_state_age,
            wave_field_age,
            ship_state_accepted,
            wave_field_accepted,
            ship_state_rejected,
            wave_field_rejected,
            tick_compute,
            tick_compute_p99,
            recorder,
            members,
            recorded,
            record_dropped,
            record_files,
            wave_record_accepted,
            wave_record_rejected,
            reconstructions,
            reconstruction_failures,
            reconstruction_compute,
            tick_failures,
            forecasts_withheld,
            ship_state_pose_invalid,
            record_errors,
            wave_scan_accepted,
            wave_scan_rejected,
            operability_withheld,
            ticks_caught_up,
            outputs,
            verify_leads,
            verify_scored,
            verify_window_s,
            nowcast_skill,
            envelope_known,
            envelope_outside,
            envelope_value,
            envelope_outside_by,
            verify_count,
            verify_skill,
            verify_rmse,
            verify_within_1sigma,
            verify_within_2sigma,
            sigma_scale,
            rollout_members,
            rollout_horizon,
            ticks_shed,
            demand,
        ]
    );
}

#[test]
fn the_python_client_receives_the_recorded_forecasts() {
    let _serial = serial();
    let dir = tempfile::tempdir().unwrap();
    let path = voyage(dir.path());
    let rec = dir.path().join("rec");
    let p = prefix("python");
    let ticks = 40;
    let (members, horizon) = (8, 20);
    // The daemon first, then the client once the daemon has opened the services, then the ship.
    let serve_log = dir.path().join("serve.log");
    let mut serve = spawn_serve(
        &p,
        "lockstep",
        members,
        horizon,
        Some(ticks as u64),
        &rec,
        &serve_log,
    );
    wait_listening(&serve_log);
    let count = ticks.to_string();
    let lines = watched_by_python(
        &mut serve,
        &serve_log,
        &[
            "--prefix",
            &p,
            "--json",
            "--count",
            &count,
            "--timeout",
            "60",
        ],
        &p,
        &path,
        dir.path(),
        (Duration::from_secs(120), Duration::from_secs(30)),
    );

    // Every forecast, in order, shaped as the recordings' /forecast JSON.
    let received: Vec<ForecastJson> = lines
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(received.len(), ticks);
    let seqs: Vec<u64> = received.iter().map(|f| f.seq).collect();
    assert_eq!(seqs, (0..ticks as u64).collect::<Vec<_>>());

    // Equal to what the daemon recorded, every number exactly.
    let files = recordings(&rec);
    assert_eq!(files.len(), 1, "{files:?}");
    let recorded = Voyage::read(&files[0]).unwrap().forecasts;
    assert_eq!(recorded.len(), ticks);
    for (py, rs) in received.iter().zip(&recorded) {
        assert_eq!(py.seq, rs.seq);
        assert_eq!(py.t.to_bits(), rs.t.to_bits(), "seq {}", rs.seq);
        assert_eq!(py.horizon as usize, horizon);
        for (a, b) in py.dofs.iter().zip(&rs.dofs) {
            assert_eq!(a.nowcast_mean.to_bits(), b.nowcast_mean.to_bits());
            assert_eq!(a.nowcast_std.to_bits(), b.nowcast_std.to_bits());
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&a.mean), bits(&b.mean), "seq {} {}", rs.seq, a.name);
            assert_eq!(bits(&a.std), bits(&b.std), "seq {} {}", rs.seq, a.name);
        }
    }
    // And the rest (flags by name, model id, warm-up count, DoF names and units).
    assert_eq!(received, recorded);
}
