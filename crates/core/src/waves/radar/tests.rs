use super::*;
use crate::waves::{Component, Depth, G};

fn regular(amplitude: f64, omega: f64, direction: f64) -> WaveField {
    WaveField {
        depth: Depth::Deep,
        components: vec![Component {
            amplitude,
            omega,
            k: omega * omega / G,
            direction,
            phase: 0.4,
        }],
    }
}

fn ideal() -> RadarConfig {
    RadarConfig {
        shadowing: false,
        tilt: false,
        noise: 0.0,
        azimuth_step_deg: 30.0,
        ..RadarConfig::default()
    }
}

#[test]
fn ideal_radar_returns_the_elevation_at_each_cell_and_ray_time() {
    let field = regular(2.0, 0.5, 0.7);
    let sweep = sweep(
        &field,
        &ideal(),
        straight_track(10.0, -5.0, 8.0, 1.0, 0.3),
        12.0,
    )
    .expect("valid");
    assert_eq!(sweep.rays.len(), 12);
    let mut n = 0;
    for c in sweep.cells() {
        let truth = field.elevation(c.x, c.y, c.t);
        assert!((c.value.expect("no shadowing") - truth).abs() < 1e-9);
        n += 1;
    }
    assert_eq!(n, 12 * 226);
    // Rays fire in turn over one rotation, clockwise from the bow.
    let r = &sweep.rays;
    assert!((r[1].t - r[0].t - 2.0 / 12.0).abs() < 1e-12);
    assert!(r.last().unwrap().t < 14.0);
}

#[test]
fn the_plan_view_puts_each_cell_where_its_ray_looked_and_nothing_outside() {
    // An ideal radar at 5° steps: every grid cell inside the annulus carries the elevation
    // of the sweep cell under its centre (within the cell's own extent), those inside the
    // blind disc or beyond the last range cell are empty. A sector leaves the rest empty.
    let field = regular(2.0, 0.5, 0.7);
    let cfg = RadarConfig {
        azimuth_step_deg: 5.0,
        ..ideal()
    };
    let s = sweep(
        &field,
        &cfg,
        straight_track(10.0, -5.0, 0.0, 0.0, 0.3),
        12.0,
    )
    .expect("valid");
    let view = s.plan_view(50.0);
    assert_eq!(view.n, 2 * (2000.0f64 / 50.0).ceil() as usize);
    assert_eq!((view.x0, view.y0), (10.0 - 2000.0, -5.0 - 2000.0));
    let (mut inside, mut empty) = (0, 0);
    for (i, c) in view.cells.iter().enumerate() {
        let (row, col) = (i / view.n, i % view.n);
        let x = view.x0 + (col as f64 + 0.5) * 50.0;
        let y = view.y0 + (row as f64 + 0.5) * 50.0;
        let r = (x - 10.0).hypot(y + 5.0);
        match c {
            Some(c) => {
                assert!(
                    (c.x, c.y) == (x, y) && (300.0..2000.0).contains(&r),
                    "r {r}"
                );
                // The sweep cell is ≤ 7.5 m in range and 5° (≤ 175 m at 2 km) in azimuth
                // away: the elevation agrees to the wave's slope times that.
                let truth = field.elevation(x, y, c.t);
                let slope = 2.0 * 0.5 * 0.5 / G;
                assert!((c.value.expect("ideal") - truth).abs() < 2.0 * slope * (7.5 + r * 0.05));
                inside += 1;
            }
            None => {
                assert!(!(305.0..1995.0).contains(&r), "r {r} empty");
                empty += 1;
            }
        }
    }
    assert!(inside > 0 && empty > 0);
    // A 90° sector ahead: cells well outside it are empty.
    let cfg = RadarConfig {
        sector_width_deg: 90.0,
        ..cfg
    };
    let s = sweep(&field, &cfg, straight_track(0.0, 0.0, 0.0, 0.0, 0.0), 0.0).expect("valid");
    let view = s.plan_view(50.0);
    let at = |x: f64, y: f64| {
        let col = ((x - view.x0) / 50.0) as usize;
        let row = ((y - view.y0) / 50.0) as usize;
        view.cells[row * view.n + col]
    };
    assert!(at(1000.0, 10.0).is_some());
    assert!(at(-1000.0, 10.0).is_none());
}

#[test]
fn tilt_return_follows_the_slope_facing_the_antenna() {
    // A long wave crossing the radar: the return is > sin ε where the surface rises away
    // from the antenna and 0 where it falls steeply away; reversing the look direction
    // reverses the sign of the slope and so which cells are lit.
    let field = regular(3.0, 0.6, 0.0);
    let cfg = RadarConfig {
        tilt: true,
        azimuth_step_deg: 180.0,
        sector_center_deg: 90.0, // rays at bearings 0 (ahead = +x) and 180 (astern = −x)
        sector_width_deg: 360.0,
        rotation_period_s: 1e-6, // both rays at (nearly) one time
        ..ideal()
    };
    let s = sweep(
        &field,
        &cfg,
        |_| RadarPose {
            x: 0.0,
            y: 0.0,
            yaw: 0.0,
        },
        5.0,
    )
    .unwrap();
    assert!(s.rays[0].azimuth.abs() < 1e-9);
    let (mut agree, mut total) = (0, 0);
    for (ray, sign) in [(&s.rays[0], 1.0), (&s.rays[1], -1.0)] {
        for (j, v) in ray.values.iter().enumerate() {
            let r = s.range_of(j);
            let x = sign * r;
            let h = 1e-3;
            let slope_x = (field.elevation(x + h, 0.0, ray.t) - field.elevation(x - h, 0.0, ray.t))
                / (2.0 * h);
            let along = sign * slope_x; // slope away from the antenna
            let v = v.expect("no shadowing");
            let eps = ((cfg.height_m - field.elevation(x, 0.0, ray.t)) / r).atan();
            if along > 0.0 {
                assert!(v > eps.sin() * 0.99, "cell {j}: slope {along}, value {v}");
            }
            if along < -1.5 * eps.tan() {
                assert_eq!(v, 0.0, "cell {j}: slope {along}");
            }
            total += 1;
            agree += usize::from((v > eps.sin()) == (along > 0.0));
        }
    }
    assert!(agree as f64 > 0.99 * total as f64, "{agree}/{total}");
}

#[test]
fn shadowing_hides_cells_behind_crests_more_with_range() {
    let cfg_sea = crate::waves::SeaConfig::new(
        crate::waves::Spectrum::Bretschneider { hs: 7.5, tp: 15.0 },
        135.0,
    );
    let field = crate::waves::realise(&cfg_sea, 0.0, 3).unwrap();
    let cfg = RadarConfig {
        shadowing: true,
        azimuth_step_deg: 10.0,
        ..ideal()
    };
    let s = sweep(
        &field,
        &cfg,
        |_| RadarPose {
            x: 0.0,
            y: 0.0,
            yaw: 0.0,
        },
        0.0,
    )
    .unwrap();
    let bins = s.shadowed_fraction_by_range(3);
    assert!(bins[0].1 < bins[1].1 && bins[1].1 < bins[2].1, "{bins:?}");
    assert!(bins[2].1 > 0.3, "{bins:?}");
    // Every hidden cell really is below the line of sight over a nearer cell.
    for ray in &s.rays {
        let mut horizon = f64::NEG_INFINITY;
        for (j, v) in ray.values.iter().enumerate() {
            let r = s.range_of(j);
            let (sa, ca) = ray.azimuth.sin_cos();
            let e = field.elevation(r * ca, r * sa, ray.t);
            let sight = (e - cfg.height_m) / r;
            assert_eq!(v.is_none(), sight < horizon, "range {r}");
            horizon = horizon.max(sight);
        }
    }
    let off = sweep(
        &field,
        &ideal(),
        |_| RadarPose {
            x: 0.0,
            y: 0.0,
            yaw: 0.0,
        },
        0.0,
    )
    .unwrap();
    assert!(off.shadowed_fraction_by_range(3).iter().all(|b| b.1 == 0.0));
}

#[test]
fn noise_has_the_configured_level_and_is_reproducible() {
    let field = regular(2.0, 0.5, 0.7);
    let noisy = RadarConfig {
        noise: 0.2,
        ..ideal()
    };
    let pose = |_| RadarPose {
        x: 0.0,
        y: 0.0,
        yaw: 0.0,
    };
    let a = sweep(&field, &noisy, pose, 3.0).unwrap();
    let b = sweep(&field, &noisy, pose, 3.0).unwrap();
    assert_eq!(a, b);
    let clean = sweep(&field, &ideal(), pose, 3.0).unwrap();
    let (mut ss_n, mut ss_s, mut n) = (0.0, 0.0, 0.0);
    for (c, d) in clean.cells().zip(a.cells()) {
        let (c, d) = (c.value.unwrap(), d.value.unwrap());
        ss_n += (d - c).powi(2);
        ss_s += c * c;
        n += 1.0;
    }
    let ratio = (ss_n / n).sqrt() / (ss_s / n).sqrt();
    assert!((ratio - 0.2).abs() < 0.01, "noise/signal {ratio}");
}

#[test]
fn bad_config_names_the_key() {
    let cases: Vec<(RadarConfig, &str)> = vec![
        (
            RadarConfig {
                range_min_m: 2000.0,
                ..Default::default()
            },
            "range_max_m",
        ),
        (
            RadarConfig {
                rotation_period_s: 0.0,
                ..Default::default()
            },
            "rotation_period_s",
        ),
        (
            RadarConfig {
                height_m: f64::NAN,
                ..Default::default()
            },
            "height_m",
        ),
        (
            RadarConfig {
                range_cell_m: 5000.0,
                ..Default::default()
            },
            "range_cell_m",
        ),
        (
            RadarConfig {
                range_cell_m: 1e-4,
                ..Default::default()
            },
            "range_cell_m",
        ),
        (
            RadarConfig {
                sector_width_deg: 400.0,
                ..Default::default()
            },
            "sector_width_deg",
        ),
        (
            RadarConfig {
                azimuth_step_deg: -1.0,
                ..Default::default()
            },
            "azimuth_step_deg",
        ),
        (
            RadarConfig {
                noise: -0.1,
                ..Default::default()
            },
            "noise",
        ),
    ];
    for (cfg, key) in cases {
        let err = cfg.validate().unwrap_err();
        assert!(
            matches!(&err, RadarError::Config { key: k, .. } if *k == key),
            "{key}: {err}"
        );
        let field = regular(1.0, 0.5, 0.0);
        assert!(
            sweep(
                &field,
                &cfg,
                |_| RadarPose {
                    x: 0.0,
                    y: 0.0,
                    yaw: 0.0
                },
                0.0
            )
            .is_err()
        );
    }
    let nan_pose = |_| RadarPose {
        x: f64::NAN,
        y: 0.0,
        yaw: 0.0,
    };
    assert!(sweep(&regular(1.0, 0.5, 0.0), &ideal(), nan_pose, 0.0).is_err());
}

#[test]
fn radar_table_parses_with_defaults_and_rejects_unknown_keys() {
    let cfg: RadarConfig = toml::from_str("height_m = 30.0\ntilt = false").unwrap();
    assert_eq!(cfg.height_m, 30.0);
    assert!(!cfg.tilt);
    assert_eq!(cfg.rotation_period_s, 2.0);
    assert!(toml::from_str::<RadarConfig>("hieght_m = 30.0").is_err());
    assert!(RadarConfig::default().validate().is_ok());
}
