//! The radar feed's cadence and lockstep rule on hand-made sweeps, and one job on the issue's
//! sea through a coarse radar (fast at opt-level 2).

use super::*;
use shipcast_core::waves::radar::{RadarRay, ReturnKind, straight_track, sweep};
use shipcast_core::waves::{SeaConfig, Spectrum, realise, travel_direction};

/// A sweep of `rays` rays over one 2 s rotation from `t0`, every value 1.
fn fake(t0: f64, rays: usize) -> Sweep {
    Sweep {
        kind: ReturnKind::Elevation,
        height_m: 25.0,
        range_min_m: 300.0,
        range_cell_m: 7.5,
        rays: (0..rays)
            .map(|i| RadarRay {
                t: t0 + 2.0 * (i as f64 + 0.5) / rays as f64,
                bearing: 0.0,
                azimuth: 0.0,
                antenna: [0.0, 0.0],
                values: vec![Some(1.0); 4],
            })
            .collect(),
    }
}

fn cfg() -> RadarFeedConfig {
    RadarFeedConfig {
        inversion: RadarInversionConfig {
            window_s: 20.0,
            ..RadarInversionConfig::default()
        },
        ..RadarFeedConfig::default()
    }
}

#[test]
fn the_feed_waits_for_a_full_window_then_inverts_every_two_seconds() {
    let mut feed = RadarFeed::new(&cfg());
    let mut due = Vec::new();
    // Ticks every 0.5 s; sweep k (rays over [2k, 2k + 2)) is received at the tick after it ends.
    for i in 0..100 {
        let t = 0.5 * f64::from(i);
        if i % 4 == 0 && i > 0 {
            feed.push(fake(t - 2.0, 36));
        }
        if let Some(job) = feed.due(t) {
            due.push((t, job));
        }
    }
    // The window (20 s) is spanned by the sweeps of [0, 20) (first ray 0.028, last 19.97):
    // the first job is at the tick t = 20 s, window end 19.97 s; then one per new sweep.
    let (t, job) = &due[0];
    assert_eq!(*t, 20.0);
    assert!(
        (job.t_end - (18.0 + 2.0 * 35.5 / 36.0)).abs() < 1e-9,
        "{}",
        job.t_end
    );
    assert_eq!(job.sweeps.len(), 10);
    assert!(due.windows(2).all(|w| (w[1].0 - w[0].0 - 2.0).abs() < 1e-9));
    assert!(
        due.windows(2)
            .all(|w| (w[1].1.t_end - w[0].1.t_end - 2.0).abs() < 1e-9)
    );
    // Each job holds the complete sweeps overlapping its window, none after its end.
    for (_, job) in &due {
        for s in &job.sweeps {
            let last = s.rays.last().expect("rays").t;
            assert!(last <= job.t_end && last >= job.t_end - 20.0);
        }
    }
    // A restart starts the window again.
    feed.restart();
    assert!(feed.is_empty());
    feed.push(fake(60.0, 36));
    assert!(feed.due(62.0).is_none());
}

#[test]
fn sweeps_that_arrive_early_are_not_used_before_their_time() {
    // A full-speed replay delivers sweeps ahead of the ticks; a lockstep one at their time.
    // The same jobs come out at the same ticks, whatever the ticks' phase against the rotation.
    let sweeps: Vec<Arc<Sweep>> = (0..40)
        .map(|k| Arc::new(fake(2.0 * k as f64, 12)))
        .collect();
    for phase in [0.0, 0.13, 0.37] {
        let mut early = RadarFeed::new(&cfg());
        let mut step = RadarFeed::new(&cfg());
        for s in &sweeps[..6] {
            early.push(Arc::clone(s));
        }
        let mut jobs = 0;
        for i in 0..150 {
            let t = phase + 0.5 * f64::from(i);
            if let Some(s) = sweeps.get(i as usize / 4 + 6) {
                early.push(Arc::clone(s));
            }
            for s in &sweeps {
                let last = s.rays.last().expect("rays").t;
                if last <= t && last > t - 0.5 {
                    step.push(Arc::clone(s));
                }
            }
            let a = early.due(t);
            let b = step.due(t);
            assert_eq!(a.is_some(), b.is_some(), "t = {t}");
            if let (Some(a), Some(b)) = (a, b) {
                jobs += 1;
                assert_eq!(a.t_end, b.t_end);
                assert_eq!(a.sweeps.len(), b.sweeps.len());
                assert!(
                    a.sweeps
                        .iter()
                        .zip(&b.sweeps)
                        .all(|(x, y)| Arc::ptr_eq(x, y))
                );
            }
        }
        assert!(jobs >= 25, "phase {phase}: {jobs} jobs");
    }
}

#[test]
fn repeats_empty_and_non_finite_sweeps_are_ignored_and_config_is_checked() {
    let mut feed = RadarFeed::new(&cfg());
    feed.push(fake(0.0, 6));
    feed.push(fake(0.0, 6));
    feed.push(fake(f64::NAN, 6));
    feed.push(fake(4.0, 0));
    assert_eq!(feed.len(), 1);
    // Out of order is fine.
    feed.push(fake(4.0, 6));
    feed.push(fake(2.0, 6));
    assert_eq!(feed.len(), 3);
    assert!(RadarFeedConfig::default().validate().is_ok());
    let bad = RadarFeedConfig {
        every_s: 0.0,
        ..RadarFeedConfig::default()
    };
    assert_eq!(bad.validate().unwrap_err().0, "every_s");
    let bad = RadarFeedConfig {
        direction: DirectionSetting::Estimate { step_deg: 45.0 },
        ..RadarFeedConfig::default()
    };
    assert_eq!(bad.validate().unwrap_err().0, "direction");
    let mut bad = RadarFeedConfig::default();
    bad.inversion.window_s = -1.0;
    assert_eq!(bad.validate().unwrap_err().0, "inversion.window_s");
    let parsed: RadarFeedConfig =
        toml::from_str("every_s = 4.0\ndirection = { kind = \"given\", direction_deg = 45.0 }\n[inversion]\nwindow_s = 30.0\n")
            .expect("parses");
    assert_eq!(parsed.every_s, 4.0);
    assert_eq!(parsed.inversion.window_s, 30.0);
    assert!(toml::from_str::<RadarFeedConfig>("evry_s = 4.0").is_err());
}

#[test]
fn a_job_on_the_issue_s_sea_estimates_the_direction_and_gives_a_field_with_its_zone() {
    // SS7 from 135° relative, ship at 20 kn along earth x, a coarse radar with every
    // imperfection on; 40 s of sweeps, the window 30 s.
    let sea = SeaConfig::new(Spectrum::Bretschneider { hs: 7.5, tp: 15.0 }, 135.0);
    let field = realise(&sea, 0.0, 1).expect("sea");
    let speed = 20.0 * 1852.0 / 3600.0;
    let (radar, cfg) = coarse();
    let mut feed = RadarFeed::new(&cfg);
    let mut job = None;
    for k in 0..20 {
        let t0 = 2.0 * f64::from(k);
        feed.push(
            sweep(
                &field,
                &radar,
                straight_track(0.0, 0.0, speed, 0.0, 0.0),
                t0,
            )
            .unwrap(),
        );
        job = feed.due(t0 + 2.0).or(job);
    }
    let job = job.expect("a job once the window is full");
    let done = radar_job(&job, feed.config());
    let truth = travel_direction(0.0, 135f64.to_radians());
    let err = heading::wrap_pi(done.direction - truth).abs().to_degrees();
    assert!(
        err < 8.0,
        "estimated {}°, true {}°",
        done.direction.to_degrees(),
        truth.to_degrees()
    );
    assert!(done.compute_s >= 0.0);
    let t_end = done.t_end;
    let sample = done.into_sample().expect("a field");
    assert_eq!(sample.t, t_end);
    let Some(waves::Zone::Radar(zone)) = &sample.zone else {
        panic!("a radar zone");
    };
    assert_eq!(zone.t_end, t_end);
    // The field at the ship now follows the truth.
    let (mut a, mut b) = (Vec::new(), Vec::new());
    for i in 0..20 {
        let t = t_end - 10.0 + f64::from(i);
        a.push(sample.field.elevation(speed * t, 0.0, t));
        b.push(field.elevation(speed * t, 0.0, t));
    }
    let n = a.len() as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let cov: f64 = a.iter().zip(&b).map(|(x, y)| (x - ma) * (y - mb)).sum();
    let va: f64 = a.iter().map(|x| (x - ma).powi(2)).sum();
    let vb: f64 = b.iter().map(|y| (y - mb).powi(2)).sum();
    assert!(
        cov / (va * vb).sqrt() > 0.7,
        "correlation {}",
        cov / (va * vb).sqrt()
    );
}
