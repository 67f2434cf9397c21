//! The inversion against the virtual radar on the sea (SS7 Bretschneider Hs 7.5 m,
//! Tp 15 s, waves from 135° relative, ship at 20 kn along earth x), with a coarse radar so each
//! test runs in well under a second at opt-level 2; the measurement at the default resolution
//! is the ignored `measure_ss7_course_keeping` (docs/radar.md).

use std::time::Instant;

use super::fixtures::{SPEED, moving_zone};
use super::*;
use crate::waves::radar::{RadarConfig, straight_track, sweep};
use crate::waves::{Depth, SeaConfig, Spectrum, realise, travel_direction};

fn sea(seed: u64) -> WaveField {
    let cfg = SeaConfig::new(Spectrum::Bretschneider { hs: 7.5, tp: 15.0 }, 135.0);
    realise(&cfg, 0.0, seed).expect("valid sea")
}

fn direction() -> f64 {
    travel_direction(0.0, 135f64.to_radians())
}

fn cg(t: f64) -> [f64; 2] {
    [SPEED * t, 0.0]
}

fn sweeps(field: &WaveField, radar: &RadarConfig, t_end: f64) -> Vec<Sweep> {
    let n = (t_end / radar.rotation_period_s).floor() as usize;
    (0..n)
        .map(|i| {
            let t = i as f64 * radar.rotation_period_s;
            sweep(field, radar, straight_track(0.0, 0.0, SPEED, 0.0, 0.0), t).expect("valid")
        })
        .collect()
}

fn correlation(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len() as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        sab += (x - ma) * (y - mb);
        saa += (x - ma).powi(2);
        sbb += (y - mb).powi(2);
    }
    sab / (saa * sbb).sqrt()
}

fn coarse(shadowing: bool, tilt: bool, noise: f64) -> RadarConfig {
    RadarConfig {
        range_cell_m: 15.0,
        azimuth_step_deg: 3.0,
        shadowing,
        tilt,
        noise,
        ..RadarConfig::default()
    }
}

fn small_grid() -> RadarInversionConfig {
    RadarInversionConfig {
        omega_max: 1.2,
        omega_count: 40,
        direction_count: 3,
        direction_half_width_deg: 10.0,
        max_samples: 3000,
        ray_average_m: 0.0,
        ..RadarInversionConfig::default()
    }
}

/// Correlation of the reconstructed with the true elevation at the moving CG over
/// `[t_now, t_now + 60]` s (1 s steps), and the reconstruction.
fn skill_at_cg(
    radar: &RadarConfig,
    inv: &RadarInversionConfig,
    seed: u64,
) -> (f64, RadarReconstruction) {
    let field = sea(seed);
    let t_now = 60.0;
    let s = sweeps(&field, radar, t_now);
    let rec = invert(&s, direction(), t_now, inv).expect("inverts");
    let (mut truth, mut got) = (vec![], vec![]);
    for i in 0..=60 {
        let t = t_now + f64::from(i);
        let [x, y] = cg(t);
        truth.push(field.elevation(x, y, t));
        got.push(rec.field.elevation(x, y, t));
    }
    (correlation(&truth, &got), rec)
}

#[test]
fn ideal_radar_inversion_recovers_the_elevation_at_the_cg_for_a_minute() {
    // Measured (seeds 1, 2): 0.992 and 0.990 at this coarse resolution. Threshold with margin.
    for seed in [1, 2] {
        let (r, rec) = skill_at_cg(&coarse(false, false, 0.0), &small_grid(), seed);
        println!(
            "ideal, seed {seed}: correlation {r:.3}, residual {:.3} m",
            rec.residual_rms
        );
        assert!(r > 0.9, "seed {seed}: correlation {r}");
        assert_eq!(rec.field.components.len(), 120);
        rec.field.validate().expect("a valid field");
    }
}

#[test]
fn tilt_returns_through_the_slope_operator_recover_the_elevation() {
    // Tilt on, shadowing and noise off: only lit cells, each read as a slope along the look
    // direction. Measured 0.908 (seed 1).
    let (r, rec) = skill_at_cg(&coarse(false, true, 0.0), &small_grid(), 1);
    println!(
        "tilt, seed 1: correlation {r:.3}, {} of {} cells",
        rec.samples_used, rec.samples_available
    );
    assert!(r > 0.85, "correlation {r}");
}

#[test]
fn dark_cells_as_censored_observations_keep_the_tilt_fit() {
    // Tilt on, shadowing and noise off: the dark cells are all that the lit-only fit loses.
    // The censored fit takes them in as bounds (`censored_iterations`). Measured (seed 1):
    // correlation 0.902 with the lit cells only, 0.976 with the dark cells censored.
    let radar = coarse(false, true, 0.0);
    let (lit, lit_rec) = skill_at_cg(&radar, &small_grid(), 1);
    let censored = RadarInversionConfig {
        censored_iterations: 5,
        ..small_grid()
    };
    let (cen, cen_rec) = skill_at_cg(&radar, &censored, 1);
    println!(
        "tilt, seed 1: lit cells only {lit:.3} ({} cells), with the dark cells censored {cen:.3} ({} cells)",
        lit_rec.samples_available, cen_rec.samples_available
    );
    assert!(cen_rec.samples_available > lit_rec.samples_available);
    assert!(
        cen > 0.95 && cen > lit,
        "censored fit: correlation {cen} (lit only {lit})"
    );
}

/// What a tilt radar sees of the sea it is tested on: the share of the elevation variance and of
/// the slope variance (`Σ (k a)² / 2`) above 1.2 and 1.6 rad/s, and the RMS slope above 1.2
/// (docs/radar.md, "Short waves in the tilt return").
#[test]
fn most_of_the_slope_a_tilt_radar_sees_lies_above_the_fitted_band() {
    let field = sea(1);
    let above = |omega: f64, f: &dyn Fn(&Component) -> f64| -> (f64, f64) {
        let all: f64 = field.components.iter().map(f).sum();
        let part: f64 = field
            .components
            .iter()
            .filter(|c| c.omega > omega)
            .map(f)
            .sum();
        (part / all, part)
    };
    let eta = |c: &Component| 0.5 * c.amplitude * c.amplitude;
    let slope = |c: &Component| 0.5 * (c.k * c.amplitude).powi(2);
    let (eta12, _) = above(1.2, &eta);
    let (slope12, var12) = above(1.2, &slope);
    let (eta16, _) = above(1.6, &eta);
    let (slope16, _) = above(1.6, &slope);
    println!(
        "above 1.2 rad/s: elevation {eta12:.3}, slope {slope12:.3} (RMS {:.3}); above 1.6: elevation {eta16:.4}, slope {slope16:.3}",
        var12.sqrt()
    );
    assert!(eta12 < 0.03 && slope12 > 0.3, "{eta12} {slope12}");
}

#[test]
fn averaging_along_the_ray_damps_the_short_waves_a_tilt_radar_sees() {
    // The sea reaches 1.98 rad/s, the fit 1.2: above it lies 36 % of the slope variance (k² S
    // falls as 1/ω) but 1.6 % of the elevation's, so a tilt radar sees short waves the fit
    // cannot hold, and they leak into the long ones. A 90 m triangular average along each ray
    // (5 of the coarse radar's 15 m cells) damps them. Measured (seed 1): tilt only 0.902 per
    // cell, 0.984 averaged; every imperfection on 0.974 and 0.986.
    for (radar, name) in [
        (coarse(false, true, 0.0), "tilt only"),
        (coarse(true, true, 0.1), "all on"),
    ] {
        let (cells, _) = skill_at_cg(&radar, &small_grid(), 1);
        let averaged = RadarInversionConfig {
            ray_average_m: 90.0,
            ..small_grid()
        };
        let (avg, _) = skill_at_cg(&radar, &averaged, 1);
        println!("{name}, seed 1: correlation {cells:.3} per cell, {avg:.3} averaged");
        assert!(
            avg > 0.97 && avg > cells,
            "{name}: averaged {avg}, per cell {cells}"
        );
    }
}

#[test]
fn every_imperfection_on_still_gives_a_usable_field() {
    // Shadowing, tilt and 10 % noise (the defaults), coarse radar. Measured 0.959 (seed 1).
    let (r, _) = skill_at_cg(&coarse(true, true, 0.1), &small_grid(), 1);
    println!("all on, seed 1: correlation {r:.3}");
    assert!(r > 0.8, "correlation {r}");
}

#[test]
fn zone_covers_the_ship_for_a_minute_and_not_the_far_future() {
    let field = sea(1);
    let s = sweeps(&field, &coarse(false, false, 0.0), 60.0);
    let rec = invert(&s, direction(), 60.0, &small_grid()).expect("inverts");
    let z = &rec.zone;
    // The CG at t_now: every ray through it crossed the annulus 41–60 s ago (see the config doc).
    let until = z
        .valid_until(cg, 60.0, 600.0, 1.0)
        .expect("CG predictable now");
    println!("CG predictable until t = {until} s");
    assert!(until >= 120.0, "until {until}");
    // Far down-wave, long after the window: no ray through it was observed.
    assert!(!z.contains(20_000.0, 20_000.0, 200.0));
    // A window shorter than the time the slowest-relative rays need to reach the ship is not
    // enough for the CG now.
    let short = RadarInversionConfig {
        window_s: 20.0,
        ..small_grid()
    };
    let rec = invert(&s, direction(), 60.0, &short).expect("inverts");
    assert!(!rec.zone.contains(cg(60.0)[0], 0.0, 60.0));
}

#[test]
fn the_zone_checker_answers_exactly_as_the_zone() {
    // Points of a ship's 27 probes along ±80 m over a minute ahead, from several forecasts and
    // tracks, then points scattered over 4 km and 200 s: the checker (one per zone, kept
    // across the points, its hints carried over) says what `contains` says, point by point.
    let mut rng = ChaCha20Rng::seed_from_u64(3);
    for sector in [[0.0, std::f64::consts::PI], [0.8, 1.2]] {
        let zone = moving_zone(sector);
        let mut check = zone.checker();
        let (mut inside, mut n) = (0, 0);
        for t0 in [40.0, 60.0, 61.0, 75.0] {
            for yaw in [0.0, 0.05, -0.1] {
                for h in 0..=120 {
                    let t = t0 + 0.5 * f64::from(h);
                    for p in 0..27 {
                        let o = -80.0 + 160.0 * f64::from(p) / 26.0;
                        let (x, y) = (SPEED * t + o * f64::cos(yaw), o * f64::sin(yaw));
                        let slow = zone.contains(x, y, t);
                        assert_eq!(check.contains(x, y, t), slow, "({x}, {y}, {t})");
                        inside += usize::from(slow);
                        n += 1;
                    }
                }
            }
        }
        for _ in 0..20_000 {
            let (x, y, t) = (
                rng.random_range(-1000.0..3000.0),
                rng.random_range(-2000.0..2000.0),
                rng.random_range(-20.0..200.0),
            );
            let slow = zone.contains(x, y, t);
            assert_eq!(check.contains(x, y, t), slow, "({x}, {y}, {t})");
            inside += usize::from(slow);
            n += 1;
        }
        // Both answers occur (the comparison is not vacuous).
        assert!(inside > 500 && inside < n - 500, "{inside} of {n} inside");
        assert!(!check.contains(f64::NAN, 0.0, 60.0));
    }
}

#[test]
fn bad_input_is_an_error_naming_the_key() {
    for (cfg, key) in [
        (
            RadarInversionConfig {
                window_s: 0.0,
                ..Default::default()
            },
            "window_s",
        ),
        (
            RadarInversionConfig {
                omega_max: 0.2,
                ..Default::default()
            },
            "omega_max",
        ),
        (
            RadarInversionConfig {
                omega_count: 0,
                ..Default::default()
            },
            "omega_count",
        ),
        (
            RadarInversionConfig {
                omega_count: 5000,
                ..Default::default()
            },
            "omega_count",
        ),
        (
            RadarInversionConfig {
                max_samples: 0,
                ..Default::default()
            },
            "max_samples",
        ),
        (
            RadarInversionConfig {
                regularisation: 1.0,
                ..Default::default()
            },
            "regularisation",
        ),
        (
            RadarInversionConfig {
                direction_half_width_deg: 95.0,
                ..Default::default()
            },
            "direction_half_width_deg",
        ),
        (
            RadarInversionConfig {
                ray_average_m: -1.0,
                ..Default::default()
            },
            "ray_average_m",
        ),
        (
            RadarInversionConfig {
                ray_average_m: 90.0,
                censored_iterations: 5,
                ..Default::default()
            },
            "censored_iterations",
        ),
    ] {
        let err = cfg.validate().unwrap_err();
        assert!(
            matches!(&err, RadarInversionError::Config { key: k, .. } if *k == key),
            "{key}: {err}"
        );
        assert!(invert::<Sweep>(&[], 0.0, 0.0, &cfg).is_err());
    }
    // No sweep in the window: too few samples, not a panic.
    let err = invert::<Sweep>(&[], 0.0, 10.0, &RadarInversionConfig::default()).unwrap_err();
    assert!(
        matches!(err, RadarInversionError::TooFewSamples { got: 0, .. }),
        "{err}"
    );
    assert!(invert::<Sweep>(&[], f64::NAN, 10.0, &RadarInversionConfig::default()).is_err());
}

/// TOML from the environment variable `name` (empty if unset), for the measurement's
/// overrides.
fn from_env<T: serde::de::DeserializeOwned>(name: &str) -> T {
    toml::from_str(&std::env::var(name).unwrap_or_default()).expect("valid TOML override")
}

/// The measurement at the default radar and inversion: run with
/// `cargo test --locked --lib waves::reconstruct::radar::tests::measure -- --ignored --nocapture`.
/// Overrides (TOML, optional): `RADAR_CFG` (a `[radar]` table's keys; the "off" case then
/// switches its imperfections off), `RADAR_INV` (the inversion's keys), `RADAR_CASES`
/// (`off,on`), `RADAR_SEEDS` (2), `RADAR_UPDATES` (31, every 2 s from t = 60 s).
#[test]
#[ignore = "a measurement (about a minute per case): docs/radar.md"]
fn measure_ss7_course_keeping() {
    let inv: RadarInversionConfig = from_env("RADAR_INV");
    let base: RadarConfig = from_env("RADAR_CFG");
    let env_n = |name: &str, default: u32| -> u32 {
        std::env::var(name)
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(default)
    };
    let cases = std::env::var("RADAR_CASES").unwrap_or_else(|_| "off,on".into());
    let updates: Vec<f64> = (0..env_n("RADAR_UPDATES", 31))
        .map(|i| 60.0 + 2.0 * f64::from(i))
        .collect();
    println!("radar {base:?}\ninversion {inv:?}");
    for name in cases.split(',') {
        let radar = match name {
            "off" => RadarConfig {
                shadowing: false,
                tilt: false,
                noise: 0.0,
                ..base
            },
            _ => base,
        };
        for seed in 1..=u64::from(env_n("RADAR_SEEDS", 2)) {
            let field = sea(seed);
            let t0 = Instant::now();
            let s = sweeps(&field, &radar, updates[updates.len() - 1] + 0.1);
            let sweep_ms = t0.elapsed().as_secs_f64() * 1e3 / s.len() as f64;
            if seed == 1 {
                let bins = s[0].shadowed_fraction_by_range(6);
                let text: Vec<String> = bins
                    .iter()
                    .map(|(r, f)| format!("{r:.0} m {:.3}", f))
                    .collect();
                println!("{name}: shadowed fraction by range: {}", text.join(", "));
            }
            let leads = [0.0, 30.0, 60.0];
            let mut truth = vec![vec![]; leads.len()];
            let mut got = vec![vec![]; leads.len()];
            let (mut cost, mut covered) = (vec![], 0usize);
            for &t_now in &updates {
                let t1 = Instant::now();
                let rec = invert(&s, direction(), t_now, &inv).expect("inverts");
                cost.push(t1.elapsed().as_secs_f64() * 1e3);
                for (l, &lead) in leads.iter().enumerate() {
                    let t = t_now + lead;
                    let [x, y] = cg(t);
                    truth[l].push(field.elevation(x, y, t));
                    got[l].push(rec.field.elevation(x, y, t));
                }
                if rec
                    .zone
                    .valid_until(cg, t_now, 60.0, 1.0)
                    .is_some_and(|u| u >= t_now + 60.0)
                {
                    covered += 1;
                }
            }
            cost.sort_by(f64::total_cmp);
            let corr: Vec<String> = leads
                .iter()
                .enumerate()
                .map(|(l, lead)| format!("{lead:.0} s {:.3}", correlation(&truth[l], &got[l])))
                .collect();
            println!(
                "{name}, seed {seed}: correlation at the CG: {}; zone covers the CG 60 s ahead in \
                 {covered}/{} updates; inversion median {:.0} ms, max {:.0} ms ({} unknowns, {} \
                 samples); sweep {sweep_ms:.0} ms",
                corr.join(", "),
                updates.len(),
                cost[cost.len() / 2],
                cost[cost.len() - 1],
                inv.unknowns(),
                inv.max_samples,
            );
        }
    }
}

/// A lit cell observes `η_r − η cos²ε / r`, not the slope alone (the grazing angle is the
/// cell's own, `tan ε' = (h − η)/r`): on one long, steep wave seen by a noise-free, unshadowed
/// tilt radar, with the wave's own component on the inversion's grid, the fit recovers the
/// elevation at the CG: measured 0.2 % of the wave's RMS. Without the `η` term (the operator as
/// first written) the error was 7.4 %, measured.
#[test]
fn the_tilt_operator_takes_the_cells_own_grazing_angle() {
    let (omega, amplitude) = (0.35, 3.5);
    let theta = direction();
    let field = WaveField {
        depth: Depth::Deep,
        components: vec![Component {
            amplitude,
            omega,
            k: dispersion::wavenumber(omega, Depth::Deep),
            direction: theta,
            phase: 0.7,
        }],
    };
    let radar = RadarConfig {
        range_max_m: 1200.0,
        ..coarse(false, true, 0.0)
    };
    // The same with the cells averaged along each ray (15 m cells, so 90 m is a kernel of 5):
    // the average's operator is the kernel's mean of its cells', exact for a modelled wave.
    // Measured: 0.2 % without, the same with.
    for ray_average_m in [0.0, 90.0] {
        let inv = RadarInversionConfig {
            omega_min: omega,
            omega_max: 0.36,
            omega_count: 2,
            direction_count: 1,
            max_samples: 3000,
            ray_average_m,
            ..RadarInversionConfig::default()
        };
        let t_now = 60.0;
        let rec = invert(&sweeps(&field, &radar, t_now), theta, t_now, &inv).expect("inverts");
        let (mut se, mut ss) = (0.0, 0.0);
        for i in 0..=60 {
            let t = t_now + f64::from(i);
            let [x, y] = cg(t);
            let truth = field.elevation(x, y, t);
            se += (rec.field.elevation(x, y, t) - truth).powi(2);
            ss += truth * truth;
        }
        let rel = (se / ss).sqrt();
        println!(
            "one tilt-observed wave, cells averaged over {ray_average_m} m: relative RMS error at the CG {rel:.4}"
        );
        assert!(
            rel < 0.02,
            "ray_average_m {ray_average_m}: relative RMS error {rel}"
        );
    }
}
