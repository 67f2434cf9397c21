//! The radar harness on a tiny voyage at CI size: a synthetic model, a coarse radar with every
//! imperfection on, a short window; what the harness counts is consistent with itself and
//! with the lockstep feed it drives.

use super::*;
use shipcast_core::waves::reconstruct::DirectionSetting;
use shipcast_core::waves::reconstruct::radar::RadarInversionConfig;
use shipcast_core::waves::{SeaConfig, Spectrum, heading, realise, travel_direction};
use shipcast_daemon::radar_feed::RadarFeedConfig;
use shipcast_msg::SHIP_STATE_VERSION;

const SPEED: f64 = 10.29;

fn states(duration: f64) -> Vec<ShipStateJson> {
    (0..=(duration / 0.5) as u64)
        .map(|i| {
            let t = 0.5 * i as f64;
            ShipStateJson {
                version: SHIP_STATE_VERSION,
                seq: i,
                t,
                x: SPEED * t,
                y: 0.0,
                z: 0.3 * (0.5 * t).sin(),
                roll: 0.05 * (0.4 * t).sin(),
                pitch: 0.02 * (0.6 * t).cos(),
                yaw: 0.0,
                u: SPEED,
                v: 0.0,
                w: 0.0,
                p: 0.0,
                q: 0.0,
                r: 0.0,
                rudder: 0.0,
                validity: 0,
            }
        })
        .collect()
}

#[test]
fn the_track_pose_interpolates_between_ship_states() {
    let s = states(10.0);
    let p = pose_on_track(&s, 1.25);
    assert!((p.x - SPEED * 1.25).abs() < 1e-9 && p.y == 0.0 && p.yaw == 0.0);
    assert_eq!(pose_on_track(&s, -5.0).x, 0.0);
    assert!((pose_on_track(&s, 50.0).x - SPEED * 10.0).abs() < 1e-9);
    // Yaw across ±π goes the short way.
    let mut turn = states(1.0);
    turn[0].yaw = 3.1;
    turn[1].yaw = -3.1;
    let mid = pose_on_track(&turn, 0.25).yaw;
    assert!(heading::wrap_pi(mid - (3.1 + 0.0416)).abs() < 1e-3, "{mid}");
}

#[test]
fn a_tiny_radar_voyage_is_scored_with_the_zone_and_the_elevation_at_the_ship() {
    let model = shipcast_daemon::tick::synthetic_model(27).expect("model");
    let sea = SeaConfig::new(Spectrum::Bretschneider { hs: 7.5, tp: 15.0 }, 135.0);
    let field = realise(&sea, 0.0, 1).expect("sea");
    let states = states(60.0);
    let radar = RadarConfig {
        range_min_m: 100.0,
        range_max_m: 700.0,
        range_cell_m: 20.0,
        azimuth_step_deg: 6.0,
        ..RadarConfig::default()
    };
    let sweeps = sweeps_along(&field, &radar, &states).expect("sweeps");
    assert_eq!(sweeps.len(), 30);
    let feed = RadarFeedConfig {
        direction: DirectionSetting::Given {
            direction_deg: travel_direction(0.0, 135f64.to_radians()).to_degrees(),
        },
        inversion: RadarInversionConfig {
            window_s: 20.0,
            omega_max: 1.2,
            omega_count: 24,
            range_max_m: 700.0,
            max_samples: 1500,
            ..RadarInversionConfig::default()
        },
        ..RadarFeedConfig::default()
    };
    let run = RunConfig {
        members: 2,
        horizon: 10,
        warmup_s: 4.0,
        score_every: 4,
        baselines: false,
        ..RunConfig::daemon_defaults()
    };
    let opts = run.options(&model, false);
    let mut report = HorizonReport::new(&model, &opts);
    let input = Source::Radar(Input {
        cfg: &feed,
        sweeps: &sweeps,
    });
    add_voyage_with(
        &mut report,
        &model,
        &opts,
        &states,
        &field,
        Some(&input),
        Some(30.0),
    )
    .expect("scored");
    // Scored ticks every 4th from t = 30 s while the truth reaches 5 s ahead: t = 30, 32, …, 54.
    assert_eq!(report.forecasts, 13);
    let st = report.radar.as_ref().expect("radar stats");
    let rec = report
        .reconstruction
        .as_ref()
        .expect("reconstruction stats");
    // Inversions from the first full window (t_end ≈ 20 s, taken at the next tick) on, one per
    // sweep: the feed's cadence, and the harness counts each once.
    assert!(st.inversions >= 18, "{} inversions", st.inversions);
    assert_eq!(rec.reconstructions, st.inversions);
    assert_eq!(st.failures, 0);
    assert!(
        st.t_end
            .windows(2)
            .all(|w| (w[1] - w[0] - 2.0).abs() < 1e-6)
    );
    assert_eq!(st.forecasts, 13);
    assert_eq!(rec.valid_steps.len(), 13);
    assert!(rec.valid_steps.iter().all(|&v| v <= 10));
    assert_eq!(st.probe_inside_horizon.len(), 27);
    assert!(st.probe_inside_horizon.iter().all(|&n| n <= 13));
    assert!(st.all_inside_horizon <= *st.probe_inside_horizon.iter().min().unwrap());
    assert_eq!(st.eta_now.len(), 13);
    assert!((st.eta_horizon[0][0] - st.eta_now[0][0] - 5.0).abs() < 1e-9);
    // The field is the radar's, not the truth: close to it at the ship, not equal.
    let eta = &rec.eta[0];
    assert_eq!(eta.n, 13);
    assert!(
        eta.correlation() > 0.5,
        "η correlation {}",
        eta.correlation()
    );
    assert!(eta.skill() < 1.0);
    let md = radar_table(&report, &report);
    assert!(
        md.contains("valid_steps = H") && md.contains("η at the realised CG"),
        "{md}"
    );
}

/// The evidence of docs/radar.md where no release build is at hand: [`report`] from the test
/// binary, sized by the environment (`RADAR_VOYAGES` 1, `RADAR_DURATION` 360 s, `RADAR_OUT`
/// target/radar-eval, `RADAR_SCENARIO` config/scenarios/course-keeping-sensor.toml,
/// `RADAR_MODEL` config/models/course-keeping, `RADAR_WINDOW` the inversion's window, default
/// 60 s). The release binary's
/// `reconstruct-check --forecast-skill --source radar` runs the same function.
#[test]
#[ignore = "an evaluation (minutes): docs/radar.md"]
fn evaluate_radar_forecast_skill() {
    let var = |k: &str, d: &str| std::env::var(k).unwrap_or_else(|_| d.to_owned());
    let voyages: u64 = var("RADAR_VOYAGES", "1").parse().expect("RADAR_VOYAGES");
    let duration: f64 = var("RADAR_DURATION", "360")
        .parse()
        .expect("RADAR_DURATION");
    let out = std::path::PathBuf::from(var("RADAR_OUT", "target/radar-eval"));
    let scenario = var(
        "RADAR_SCENARIO",
        "config/scenarios/course-keeping-sensor.toml",
    );
    let model = var("RADAR_MODEL", "config/models/course-keeping");
    let mut feed = RadarFeedConfig::default();
    if let Ok(w) = std::env::var("RADAR_WINDOW") {
        feed.inversion.window_s = w.parse().expect("RADAR_WINDOW (s)");
    }
    let started = std::time::Instant::now();
    let r = report(
        std::path::Path::new(&scenario),
        std::path::Path::new(&model),
        &out,
        voyages,
        duration,
        &RadarConfig::default(),
        &feed,
    )
    .expect("report");
    println!("{}", r.markdown);
    for l in &r.lines {
        println!("{l}");
    }
    println!("wall {:.0} s", started.elapsed().as_secs_f64());
}
