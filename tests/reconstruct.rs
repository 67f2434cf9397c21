//! Reconstruction on simulated seas: the paper's SS7 Bretschneider sea (Hs 7.5 m, Tp 15 s,
//! long-crested) measured by a virtual fixed sensor up-wave of the targets; the reconstructed
//! field is compared with the true one at points down-wave, inside and outside the prediction
//! zone, with and without sensor noise.

use shipcast::eval::reconstruction::{SkillRow, SkillStudy, skill};
use shipcast::waves::{ReconstructConfig, SeaConfig, Spectrum};

fn study(noise_std: f64, seeds: u64) -> SkillStudy {
    SkillStudy {
        sea: SeaConfig::new(Spectrum::Bretschneider { hs: 7.5, tp: 15.0 }, 135.0),
        seeds: (0..seeds).collect(),
        window_ends: vec![150.0, 300.0, 450.0],
        dt: 0.5,
        noise_std,
        distances: vec![100.0, 200.0, 400.0],
        leads: (-20..=60).step_by(5).map(f64::from).collect(),
        cfg: ReconstructConfig::default(),
    }
}

fn mean(rows: &[&SkillRow], f: impl Fn(&SkillRow) -> f64) -> f64 {
    rows.iter().map(|r| f(r)).sum::<f64>() / rows.len() as f64
}

#[test]
fn ss7_prediction_is_good_inside_the_zone_and_poor_well_outside() {
    // 16 seeds × 3 windows = 48 cases per (distance, lead). The bound is the group-velocity
    // zone (Naaijen et al. 2014): inside, linear propagation of the reconstructed components is
    // exact up to leakage and out-of-band energy; well outside (30 s or more past the zone's
    // end) the energy at the target has not passed the sensor during the window. Measured:
    // inside mean correlation 0.988, min 0.954; ≥ 30 s past the zone mean −0.10. The zone is
    // conservative: 10 s past its end the correlation is still 0.75–0.94.
    let rows = skill(&study(0.0, 16)).expect("skill study runs");
    let inside: Vec<&SkillRow> = rows.iter().filter(|r| r.inside).collect();
    let far: Vec<&SkillRow> = rows
        .iter()
        .filter(|r| !r.inside && r.lead > 0.0 && r.lead - r.distance / 19.6 >= 30.0)
        .collect();
    for r in &rows {
        println!(
            "x {:5.0} m  lead {:5.1} s  inside {:5}  corr {:6.3}  rms err {:5.3} m (truth {:5.3})",
            r.distance, r.lead, r.inside, r.correlation, r.rms_error, r.rms_truth
        );
    }
    assert!(
        inside.len() >= 10 && far.len() >= 10,
        "{} inside, {} far",
        inside.len(),
        far.len()
    );
    let corr_in = mean(&inside, |r| r.correlation);
    let corr_far = mean(&far, |r| r.correlation);
    let min_in = inside.iter().map(|r| r.correlation).fold(1.0, f64::min);
    println!("inside: mean corr {corr_in:.3}, min {min_in:.3}; far outside: mean {corr_far:.3}");
    assert!(corr_in > 0.9, "inside mean correlation {corr_in}");
    assert!(min_in > 0.8, "inside min correlation {min_in}");
    assert!(corr_far < 0.5, "far-outside mean correlation {corr_far}");
    // The error inside is a fraction of the sea's RMS (Hs/4 = 1.875 m).
    let err_in = mean(&inside, |r| r.rms_error);
    assert!(err_in < 0.35 * 1.875, "inside mean RMS error {err_in} m");
}

#[test]
fn sensor_noise_degrades_gracefully() {
    // White noise of std σ on the record: inside the zone the correlation falls with σ.
    // White noise spreads over 0..π/dt = 6.3 rad/s and the band [0.25, 1.2] keeps 15 % of
    // it, so the in-band SNR is about 8 dB above the broadband one. Measured (8 seeds × 3
    // windows): SNR ∞ 0.988, 20 dB (σ 0.19 m) 0.988, 10 dB (σ 0.59 m) 0.981, 0 dB (σ 1.875 m
    // = Hs/4) 0.917, −6 dB (σ 3.75 m) 0.764.
    let mut last = 1.0;
    for (sigma, floor) in [(0.0, 0.95), (0.59, 0.95), (1.875, 0.85), (3.75, 0.7)] {
        let rows = skill(&study(sigma, 8)).expect("runs");
        let inside: Vec<&SkillRow> = rows.iter().filter(|r| r.inside).collect();
        let c = mean(&inside, |r| r.correlation);
        println!("noise σ {sigma} m: inside mean correlation {c:.3}");
        assert!(c > floor, "σ {sigma}: {c}");
        assert!(c <= last + 0.01, "σ {sigma}: {c} > {last}");
        last = c;
    }
}

#[test]
fn gaps_in_a_simulated_record() {
    // A 1 s dropout (2 samples at 2 Hz, = max_gap_s) is left out of the fit: the prediction
    // inside the zone barely changes (correlation with the gap-free one > 0.999). A 5 s
    // dropout is an error that names the point, the time and the length.
    use shipcast::waves::{ElevationRecords, PointRecord, ReconstructError, realise, reconstruct};
    let sea = SeaConfig::new(Spectrum::Bretschneider { hs: 7.5, tp: 15.0 }, 135.0);
    let field = realise(&sea, 0.0, 3).expect("sea");
    let theta = std::f64::consts::FRAC_PI_4;
    let times: Vec<f64> = (0..240).map(|i| 30.0 + f64::from(i) * 0.5).collect();
    let eta = field.elevation_series(0.0, 0.0, &times);
    let cfg = ReconstructConfig::with_direction(theta);
    let records = |eta: Vec<f64>| ElevationRecords {
        t0: 30.0,
        dt: 0.5,
        points: vec![PointRecord::fixed(0.0, 0.0, eta)],
    };
    let full = reconstruct(&records(eta.clone()), &cfg).expect("full");
    let mut gappy = eta.clone();
    gappy[150] = f64::NAN;
    gappy[151] = f64::NAN;
    let short = reconstruct(&records(gappy.clone()), &cfg).expect("short gap");
    let (px, py) = (200.0 * theta.cos(), 200.0 * theta.sin());
    let (a, b): (Vec<f64>, Vec<f64>) = (0..40)
        .map(|i| {
            let t = 100.0 + f64::from(i);
            (
                full.field.elevation(px, py, t),
                short.field.elevation(px, py, t),
            )
        })
        .unzip();
    let dot = |x: &[f64], y: &[f64]| x.iter().zip(y).map(|(p, q)| p * q).sum::<f64>();
    let corr = dot(&a, &b) / (dot(&a, &a) * dot(&b, &b)).sqrt();
    assert!(
        corr > 0.999,
        "correlation with the gap-free prediction {corr}"
    );
    for g in gappy.iter_mut().skip(100).take(10) {
        *g = f64::NAN;
    }
    let err = reconstruct(&records(gappy), &cfg).unwrap_err();
    assert!(
        matches!(
            err,
            ReconstructError::Gap {
                point: 0,
                samples: 10,
                ..
            }
        ),
        "{err}"
    );
    let msg = err.to_string();
    assert!(
        msg.contains("t = 80 s") && msg.contains("max_gap_s"),
        "{msg}"
    );
}

#[test]
fn simulated_voyage_sensor_feeds_reconstruct() {
    // The simulator's sensor (config/scenarios/course-keeping-sensor.toml: 150 m ahead, 100 m
    // to starboard, 2 Hz, 5 cm noise) → /wave_record batches → the rolling window → reconstruct
    // with the true mean direction. The samples are the true field at the sensor's earth
    // position plus noise; the window is a moving point; the fit reproduces the record to a
    // quarter of the sea's RMS.
    // The zone: the sensor moves at U = 10.3 cos 45° = 7.3 m/s along the direction of travel,
    // inside the default band's group velocities [4.3, 18.7] m/s, so its zone is empty; with
    // omega_max = 0.6 rad/s (c_g ≥ 8.2 m/s > U) it is not.
    use shipcast::msg::{WaveSampleJson, batch_samples};
    use shipcast::vessel::scenario::Scenario;
    use shipcast::waves::reconstruct;
    use shipcast::waves::wire::WaveRecordWindow;
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("config/scenarios/course-keeping-sensor.toml");
    let scenario = Scenario::load(&path).expect("scenario loads");
    let run = scenario.run(1, 0).expect("runs");
    let samples = scenario.sensor_samples(1, 0, &run).expect("has a sensor");
    assert_eq!(samples.len(), 721);
    let mut resid = 0.0;
    for s in &samples {
        resid += (s.eta - run.field.elevation(s.x, s.y, s.t)).powi(2);
    }
    let noise = (resid / samples.len() as f64).sqrt();
    assert!((noise - 0.05).abs() < 0.01, "noise std {noise}");
    let json: Vec<WaveSampleJson> = samples.iter().map(WaveSampleJson::from).collect();
    let mut window = WaveRecordWindow::new(130.0);
    for b in batch_samples(&json, 0.5)
        .iter()
        .take_while(|b| b.t <= 300.0)
    {
        window.push(b);
    }
    let records = window.records(300.0, 120.0, 0.5).expect("window");
    let theta = std::f64::consts::FRAC_PI_4;
    let rec = reconstruct(&records, &ReconstructConfig::with_direction(theta)).expect("fit");
    println!(
        "moving sensor: {} components, residual {:.3} m, zone {:?}",
        rec.field.components.len(),
        rec.residual_rms,
        rec.zone.valid_until(run.samples[600].x, run.samples[600].y)
    );
    // Measured 0.35 m (19 % of Hs/4): noise, out-of-band energy and the frequency grid of a
    // moving point (its encounter frequencies are not on the window's bins).
    assert!(
        rec.residual_rms < 0.25 * 1.875,
        "residual {} m",
        rec.residual_rms
    );
    let ship = &run.samples[600]; // t = 300 s
    assert_eq!(rec.zone.valid_until(ship.x, ship.y), None);
    let narrow = ReconstructConfig {
        omega_max: 0.6,
        ..ReconstructConfig::with_direction(theta)
    };
    let rec = reconstruct(&records, &narrow).expect("fit");
    assert!(rec.zone.cg_min > 8.0);
    let p = records.points[0]
        .positions
        .last()
        .copied()
        .expect("a position");
    let ahead = [p[0] + 100.0 * theta.cos(), p[1] + 100.0 * theta.sin()];
    assert!(rec.zone.valid_until(ahead[0], ahead[1]).is_some());
}
