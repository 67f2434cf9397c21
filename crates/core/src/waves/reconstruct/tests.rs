//! The reconstruction on synthetic records: exactness on bins, leakage off them, moving
//! sensors, gaps, direction estimation, the prediction zone.

use super::*;
use crate::waves::G;

fn grid(n: usize, dt: f64) -> Vec<f64> {
    (0..n).map(|i| i as f64 * dt).collect()
}

fn one_component(omega: f64, direction: f64) -> WaveField {
    WaveField {
        depth: Depth::Deep,
        components: vec![Component {
            amplitude: 1.3,
            omega,
            k: omega * omega / G,
            direction,
            phase: 0.7,
        }],
    }
}

fn records(field: &WaveField, points: &[[f64; 2]], t0: f64, dt: f64, n: usize) -> ElevationRecords {
    let times: Vec<f64> = grid(n, dt).iter().map(|t| t + t0).collect();
    ElevationRecords {
        t0,
        dt,
        points: points
            .iter()
            .map(|p| PointRecord::fixed(p[0], p[1], field.elevation_series(p[0], p[1], &times)))
            .collect(),
    }
}

#[test]
fn one_component_on_a_bin_is_recovered_exactly() {
    // ω on bin 10 of a 120 s window (Δω = 2π/120): the fit holds the exact component, so
    // amplitude, frequency and phase come back to rounding (1e-9), and every other bin to
    // 1e-9 m. A window that does not start at t = 0 checks the move to absolute time.
    let omega = TAU * 10.0 / 120.0;
    let theta = 0.6;
    let truth = one_component(omega, theta);
    for taper in [Taper::None, Taper::Hann, Taper::Tukey { alpha: 0.2 }] {
        let cfg = ReconstructConfig {
            taper,
            omega_min: 0.1,
            ..ReconstructConfig::with_direction(theta)
        };
        let rec = reconstruct(&records(&truth, &[[50.0, -20.0]], 37.0, 0.5, 240), &cfg)
            .expect("reconstructs");
        let c = rec
            .field
            .components
            .iter()
            .max_by(|a, b| a.amplitude.total_cmp(&b.amplitude))
            .expect("a component");
        assert!(
            (c.amplitude - 1.3).abs() < 1e-9,
            "{taper:?}: a {}",
            c.amplitude
        );
        assert!((c.omega - omega).abs() < 1e-12);
        assert!((c.direction - theta).abs() < 1e-12);
        assert!(
            heading::wrap_pi(c.phase - 0.7).abs() < 1e-9,
            "{taper:?}: φ {}",
            c.phase
        );
        for other in rec.field.components.iter().filter(|o| o.omega != omega) {
            assert!(other.amplitude < 1e-9, "{taper:?}: leak {other:?}");
        }
        assert!(rec.residual_rms < 1e-9);
    }
}

#[test]
fn one_component_off_a_bin_leaks_but_reproduces_the_record() {
    // ω half-way between bins 10 and 11 (the worst case): leakage splits the energy over
    // the neighbours, so the largest component is within one bin of the truth and Σa²/2
    // within 10 % of a²/2; the field reproduces the record inside the window with an RMS
    // residual below 13 % of the amplitude, concentrated at the window's ends (measured:
    // peak 0.5 bin off, energy −4.4 %, residual 11.5 % with the default Tukey 0.2; no
    // taper 9.1 %, Hann 12.0 %).
    let omega = TAU * 10.5 / 120.0;
    let truth = one_component(omega, 0.0);
    let rec = reconstruct(
        &records(&truth, &[[0.0, 0.0]], 0.0, 0.5, 240),
        &ReconstructConfig {
            omega_min: 0.1,
            ..ReconstructConfig::with_direction(0.0)
        },
    )
    .expect("reconstructs");
    let c = rec
        .field
        .components
        .iter()
        .max_by(|a, b| a.amplitude.total_cmp(&b.amplitude))
        .expect("a component");
    let spacing = TAU / 120.0;
    for taper in [Taper::None, Taper::Hann] {
        let r = reconstruct(
            &records(&truth, &[[0.0, 0.0]], 0.0, 0.5, 240),
            &ReconstructConfig {
                omega_min: 0.1,
                taper,
                ..ReconstructConfig::with_direction(0.0)
            },
        )
        .expect("reconstructs");
        println!(
            "off-bin {taper:?}: residual {:.4} m, energy {:.4}",
            r.residual_rms,
            r.field.variance() / (0.5 * 1.3 * 1.3)
        );
    }
    println!(
        "off-bin: peak at {:.3} bins from truth, energy ratio {:.4}, residual {:.4} m",
        (c.omega - omega) / spacing,
        rec.field.variance() / (0.5 * 1.3 * 1.3),
        rec.residual_rms
    );
    assert!((c.omega - omega).abs() <= spacing);
    assert!((rec.field.variance() / (0.5 * 1.3 * 1.3) - 1.0).abs() < 0.10);
    assert!(rec.residual_rms < 0.13 * 1.3);
}

#[test]
fn direction_is_estimated_from_three_points() {
    // Three components in one direction (2.1 rad), three buoys in a triangle 40 m apart:
    // the beam-power estimate lands within 0.5° (1° grid, parabolic refine).
    let theta = 2.1;
    let mut field = one_component(TAU * 9.0 / 120.0, theta);
    for (j, a, ph) in [(12.0, 0.8, 2.0), (15.0, 0.5, -1.0)] {
        let w = TAU * j / 120.0;
        field.components.push(Component {
            amplitude: a,
            omega: w,
            k: w * w / G,
            direction: theta,
            phase: ph,
        });
    }
    let pts = [[0.0, 0.0], [40.0, 0.0], [10.0, 35.0]];
    let rec = reconstruct(
        &records(&field, &pts, 0.0, 0.5, 240),
        &ReconstructConfig::default(),
    )
    .expect("reconstructs");
    assert!(rec.direction_estimated);
    let err = heading::wrap_pi(rec.zone.direction - theta).abs();
    assert!(
        err < 0.5_f64.to_radians(),
        "direction off by {} deg",
        err.to_degrees()
    );
    // And with the direction right, the components are exact (all on bins).
    let top = rec
        .field
        .components
        .iter()
        .map(|c| c.amplitude)
        .fold(0.0, f64::max);
    assert!((top - 1.3).abs() < 0.01, "largest amplitude {top}");
}

#[test]
fn one_point_or_a_line_cannot_estimate_the_direction() {
    let field = one_component(TAU * 10.0 / 120.0, 0.3);
    let cfg = ReconstructConfig::default();
    let err = reconstruct(&records(&field, &[[0.0, 0.0]], 0.0, 0.5, 240), &cfg).unwrap_err();
    assert!(matches!(err, ReconstructError::DirectionNeeded(_)));
    assert!(err.to_string().contains("direction must be given"), "{err}");
    let line = [[0.0, 0.0], [10.0, 10.0], [30.0, 30.0]];
    let err = reconstruct(&records(&field, &line, 0.0, 0.5, 240), &cfg).unwrap_err();
    assert!(err.to_string().contains("one line"), "{err}");
}

#[test]
fn short_gaps_are_tolerated_and_long_gaps_named() {
    let omega = TAU * 10.0 / 120.0;
    let field = one_component(omega, 0.0);
    let cfg = ReconstructConfig {
        omega_min: 0.1,
        ..ReconstructConfig::with_direction(0.0)
    };
    let mut r = records(&field, &[[0.0, 0.0]], 0.0, 0.5, 240);
    // A 1 s gap (2 samples, = max_gap_s): left out of the fit, the component still exact.
    r.points[0].eta[100] = f64::NAN;
    r.points[0].eta[101] = f64::NAN;
    let rec = reconstruct(&r, &cfg).expect("short gap is fine");
    assert_eq!(rec.samples_used, 238);
    let top = rec
        .field
        .components
        .iter()
        .map(|c| c.amplitude)
        .fold(0.0, f64::max);
    assert!((top - 1.3).abs() < 1e-9);
    // A 1.5 s gap is an error naming the point, the time and the length.
    r.points[0].eta[102] = f64::NAN;
    let err = reconstruct(&r, &cfg).unwrap_err();
    assert!(
        matches!(
            err,
            ReconstructError::Gap {
                point: 0,
                samples: 3,
                ..
            }
        ),
        "{err}"
    );
    assert!(err.to_string().contains("t = 50 s"), "{err}");
}

#[test]
fn bad_input_gives_named_errors_not_panics() {
    let field = one_component(TAU * 10.0 / 120.0, 0.0);
    let cfg = ReconstructConfig::with_direction(0.0);
    let good = records(&field, &[[0.0, 0.0], [5.0, 5.0]], 0.0, 0.5, 240);
    let mut r = good.clone();
    r.points[1].eta.pop();
    assert!(matches!(
        reconstruct(&r, &cfg),
        Err(ReconstructError::UnequalLengths { point: 1, .. })
    ));
    let mut r = good.clone();
    r.points[0].positions = vec![[0.0, f64::NAN]];
    assert!(matches!(
        reconstruct(&r, &cfg),
        Err(ReconstructError::NonFinitePosition { point: 0, .. })
    ));
    let mut r = good.clone();
    r.points[0].positions = vec![[0.0, 0.0]; 3];
    assert!(matches!(
        reconstruct(&r, &cfg),
        Err(ReconstructError::PositionCount { point: 0, .. })
    ));
    let mut r = good.clone();
    r.points[1].eta[7] = f64::INFINITY;
    assert!(matches!(
        reconstruct(&r, &cfg),
        Err(ReconstructError::InfiniteSample {
            point: 1,
            index: 7,
            ..
        })
    ));
    let mut r = good.clone();
    for p in &mut r.points {
        p.eta.truncate(100);
    }
    let err = reconstruct(&r, &cfg).unwrap_err();
    assert!(err.to_string().contains("too few samples"), "{err}");
    let mut r = good.clone();
    r.dt = 0.0;
    assert!(matches!(
        reconstruct(&r, &cfg),
        Err(ReconstructError::TimeGrid(_))
    ));
    let r = ElevationRecords {
        points: vec![],
        ..good.clone()
    };
    assert!(matches!(
        reconstruct(&r, &cfg),
        Err(ReconstructError::PointCount(0))
    ));
    let mut r = good.clone();
    r.points[0].eta.iter_mut().for_each(|e| *e = f64::NAN);
    assert!(matches!(
        reconstruct(&r, &cfg),
        Err(ReconstructError::Gap { .. })
    ));
    let narrow = ReconstructConfig {
        omega_min: 0.53,
        omega_max: 0.54,
        ..cfg
    };
    assert!(matches!(
        reconstruct(&good, &narrow),
        Err(ReconstructError::NoBins { .. })
    ));
    for bad in [
        ReconstructConfig {
            window_s: -1.0,
            ..cfg
        },
        ReconstructConfig {
            omega_max: 0.1,
            ..cfg
        },
        ReconstructConfig {
            max_components: 0,
            ..cfg
        },
        ReconstructConfig {
            taper: Taper::Tukey { alpha: 0.0 },
            ..cfg
        },
        ReconstructConfig {
            max_gap_s: f64::NAN,
            ..cfg
        },
        ReconstructConfig {
            regularisation: -1.0,
            ..cfg
        },
        ReconstructConfig {
            depth: Depth::Finite { h: -3.0 },
            ..cfg
        },
    ] {
        assert!(matches!(
            reconstruct(&good, &bad),
            Err(ReconstructError::Config { .. })
        ));
    }
}

#[test]
fn config_reads_from_toml_and_rejects_unknown_keys() {
    let cfg: ReconstructConfig =
        toml::from_str("window_s = 90.0\ndirection = { kind = \"given\", direction_deg = 45.0 }\n")
            .expect("parses");
    assert_eq!(cfg.window_s, 90.0);
    assert_eq!(cfg.omega_max, 1.2);
    assert!(toml::from_str::<ReconstructConfig>("window = 90.0\n").is_err());
}

#[test]
fn zone_of_a_fixed_sensor_is_the_textbook_bound() {
    // t ∈ [t_s − T + x/cg_min, t_s + x/cg_max] at distance x down-wave (Wu 2004).
    let zone = PredictionZone {
        t_start: 0.0,
        t_end: 120.0,
        direction: PI / 4.0,
        cg_min: 4.0,
        cg_max: 20.0,
        sensors: vec![SensorTrack {
            start: [0.0, 0.0],
            end: [0.0, 0.0],
        }],
    };
    let x = 200.0;
    let (px, py) = (x * (PI / 4.0).cos(), x * (PI / 4.0).sin());
    let (lo, hi) = zone.sensor_interval(0, px, py).expect("non-empty");
    assert!((lo - (120.0 - 120.0 + 50.0)).abs() < 1e-9 && (hi - 130.0).abs() < 1e-9);
    assert!(zone.contains(px, py, 100.0) && !zone.contains(px, py, 131.0));
    assert!(!zone.contains(px, py, 49.0));
    assert_eq!(zone.valid_until(px, py), Some(hi));
    // Cross-track offset does not matter (long-crested).
    let (cx, cy) = (px - 300.0 * (PI / 4.0).sin(), py + 300.0 * (PI / 4.0).cos());
    assert!((zone.valid_until(cx, cy).expect("valid") - hi).abs() < 1e-9);
    // Too far down-wave: x/cg_min − x/cg_max > T, empty.
    assert_eq!(
        zone.valid_until(700.0 * 0.5_f64.sqrt(), 700.0 * 0.5_f64.sqrt()),
        None
    );
    // Up-wave (hindcast): valid until t_s + x/cg_min with x < 0.
    let (lo, hi) = zone.sensor_interval(0, -40.0, 0.0).expect("non-empty");
    let s = -40.0 * (PI / 4.0).cos();
    assert!((hi - (120.0 + s / 4.0)).abs() < 1e-9 && (lo - (s / 20.0)).abs() < 1e-9);
}

#[test]
fn zone_of_a_moving_sensor() {
    // Sensor moving up-wave at 5 m/s (U = −5 < cg): bounds from its start and end
    // positions. Moving down-wave at 10 m/s with cg in [4, 20]: empty (some groups never
    // cross it). Faster than every group (U = 25): bounds swap.
    let mk = |end: f64| PredictionZone {
        t_start: 0.0,
        t_end: 100.0,
        direction: 0.0,
        cg_min: 4.0,
        cg_max: 20.0,
        sensors: vec![SensorTrack {
            start: [0.0, 0.0],
            end: [end, 0.0],
        }],
    };
    let up = mk(-500.0);
    let (lo, hi) = up.sensor_interval(0, 100.0, 0.0).expect("non-empty");
    assert!((lo - 100.0 / 4.0).abs() < 1e-9, "lo {lo}");
    assert!((hi - (100.0 + 600.0 / 20.0)).abs() < 1e-9, "hi {hi}");
    assert_eq!(mk(1000.0).valid_until(100.0, 0.0), None);
    let fast = mk(2500.0);
    // cg < U: lo = max over cg of t_end + (s − s_end)/cg, hi = min of t_start + (s − s0)/cg;
    // by hand from the crossing times τ = (s − cg t)/(U − cg) ∈ [0, 100]: [125, 130].
    let (lo, hi) = fast.sensor_interval(0, 2600.0, 0.0).expect("non-empty");
    assert!(
        (lo - 125.0).abs() < 1e-9 && (hi - 130.0).abs() < 1e-9,
        "[{lo}, {hi}]"
    );
    assert_eq!(fast.sensor_interval(0, 3000.0, 0.0), None);
}

#[test]
fn group_velocity_limits() {
    // Deep: g/(2ω). Finite: the deep limit at kh ≫ 1 and √(gh) at kh ≪ 1.
    assert!((group_velocity(0.5, Depth::Deep) - G).abs() < 1e-12);
    let deep = group_velocity(1.0, Depth::Finite { h: 1000.0 });
    assert!((deep - G / 2.0).abs() < 1e-9);
    let shallow = group_velocity(0.001, Depth::Finite { h: 2.0 });
    assert!((shallow - (G * 2.0).sqrt()).abs() / (G * 2.0).sqrt() < 1e-6);
    assert!(group_velocity(-1.0, Depth::Deep).is_nan());
}

#[test]
fn moving_sensor_recovers_a_component() {
    // A sensor moving across the crests at 6 m/s, against the waves (U = −6): the
    // per-sample positions enter the fit, so an on-bin component is exact again.
    let omega = TAU * 10.0 / 120.0;
    let field = one_component(omega, 0.0);
    let n = 240;
    let positions: Vec<[f64; 2]> = (0..n).map(|i| [-6.0 * i as f64 * 0.5, 3.0]).collect();
    let eta = positions
        .iter()
        .enumerate()
        .map(|(i, p)| field.elevation(p[0], p[1], i as f64 * 0.5))
        .collect();
    let r = ElevationRecords {
        t0: 0.0,
        dt: 0.5,
        points: vec![PointRecord { positions, eta }],
    };
    let cfg = ReconstructConfig {
        omega_min: 0.1,
        ..ReconstructConfig::with_direction(0.0)
    };
    let rec = reconstruct(&r, &cfg).expect("reconstructs");
    let c = rec
        .field
        .components
        .iter()
        .max_by(|a, b| a.amplitude.total_cmp(&b.amplitude))
        .expect("a component");
    assert!((c.amplitude - 1.3).abs() < 1e-6 && (c.omega - omega).abs() < 1e-12);
    assert!(heading::wrap_pi(c.phase - 0.7).abs() < 1e-6);
}
