//! The simulator's RAOs in regular waves against the committed BEM (Capytaine) database of
//! the same hull: a few points of `shipcast validate --rao --hydrodynamics bem`, each
//! measured here from a run and checked with the tolerances (heave and pitch within
//! 10 % and 15°, roll within 20 % outside resonance, the roll peak within 5 %), relative
//! errors against max(|BEM|, 10 % of the DoF's largest BEM response at that heading) as the
//! report takes them. The whole sweep, with the points that miss, is on docs/simulator.md.

use std::path::Path;
use std::sync::OnceLock;

use shipcast::vessel::bem::BemDatabase;
use shipcast::vessel::rao::{self, RaoPoint, Timing};
use shipcast::vessel::scenario::{RegularWave, Scenario};
use shipcast::vessel::ship::HydroModel;

fn db() -> &'static BemDatabase {
    static DB: OnceLock<BemDatabase> = OnceLock::new();
    DB.get_or_init(|| {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("docs/simulator/bem/capytaine-5415-equilibrium.json");
        BemDatabase::load(&path).expect("the committed BEM database")
    })
}

fn ship(model: HydroModel) -> Scenario {
    Scenario::builtin("roll-decay")
        .and_then(|s| s.at_speed(0.0))
        .and_then(|s| s.with_hydrodynamics(model))
        .expect("the built-in ship")
}

fn measure(sc: &Scenario, omega: f64, heading: f64) -> RaoPoint {
    let wave = RegularWave {
        amplitude_m: rao::DEFAULT_AMPLITUDE,
        omega_rad_s: omega,
        heading_deg: heading,
        phase_deg: 0.0,
    };
    rao::measure(&sc.simulator, 0.0, wave, &Timing::default())
        .expect("the run")
        .expect("a zero-speed point always has an encounter frequency")
}

/// Relative amplitude error (with the floor) and phase difference (degrees) of `dof`.
fn error(p: &RaoPoint, dof: usize) -> (f64, f64) {
    let db = db();
    let bem = db
        .rao(p.omega, p.heading_deg)
        .expect("on the database's grid")[dof];
    let largest = db
        .omegas
        .iter()
        .filter_map(|&w| db.rao(w, p.heading_deg))
        .map(|r| r[dof].norm())
        .fold(0.0, f64::max);
    let reference = bem.norm().max(rao::FLOOR * largest);
    let phase = (p.phase_deg[dof] - bem.arg().to_degrees() + 540.0).rem_euclid(360.0) - 180.0;
    ((p.amplitude[dof] - bem.norm()) / reference, phase)
}

/// Checks `dofs` at each frequency and heading with the tolerances (10 % and 15°
/// for heave and pitch; 20 % for roll, whose phase is not a target).
fn holds(sc: &Scenario, heading: f64, omegas: &[f64], dofs: &[usize]) {
    for &omega in omegas {
        let p = measure(sc, omega, heading);
        for &d in dofs {
            let (amplitude, phase) = error(&p, d);
            let name = shipcast::vessel::bem::DOFS[d];
            let tolerance = if d == 3 { 0.20 } else { 0.10 };
            assert!(
                amplitude.abs() <= tolerance,
                "{name} at {omega} rad/s from {heading}°: {:+.1} %",
                100.0 * amplitude
            );
            assert!(
                d == 3 || phase.abs() <= 15.0,
                "{name} lead at {omega} rad/s from {heading}° off by {phase:.1}°"
            );
        }
    }
}

/// Head seas: heave and pitch with the BEM hydrodynamics, across the band.
#[test]
fn head_sea_heave_and_pitch_match_the_bem_database() {
    holds(
        &ship(HydroModel::Bem),
        0.0,
        &[0.3, 0.5, 0.7, 1.0, 1.2],
        &[2, 4],
    );
}

/// Beam seas: heave, and roll outside resonance, with the BEM hydrodynamics; the roll peak
/// within 5 % of the database's (0.5434 rad/s). Pitch in beam seas (a small response, 0.25
/// deg/m at most) is up to 24 % high near 1 rad/s and not claimed (docs/simulator.md).
#[test]
fn beam_sea_heave_roll_and_the_roll_peak_match_the_bem_database() {
    let sc = ship(HydroModel::Bem);
    holds(&sc, 90.0, &[0.4, 0.9, 1.2], &[2]);
    holds(&sc, 90.0, &[0.3, 0.4, 0.7, 0.9], &[3]);
    let omegas: Vec<f64> = (52..=56).map(|i| i as f64 / 100.0).collect();
    let amplitudes: Vec<f64> = omegas
        .iter()
        .map(|&w| measure(&sc, w, 90.0).amplitude[3])
        .collect();
    let peak = rao::peak_frequency(&omegas, &amplitudes).unwrap();
    assert!(
        (peak / 0.5434 - 1.0).abs() <= 0.05,
        "roll peak at {peak:.4} rad/s"
    );
}

/// Stern-quartering seas (the paper's 135°): pitch and roll.
#[test]
fn quartering_sea_pitch_and_roll_match_the_bem_database() {
    let sc = ship(HydroModel::Bem);
    holds(&sc, 135.0, &[0.4, 0.7, 1.0], &[4]);
    holds(&sc, 135.0, &[0.4, 0.8, 1.0], &[3]);
}

/// The constant-coefficient model (the default) misses the long-wave beam-sea roll: with no
/// sway–roll radiation coupling, its strip diffraction's sway force, acting below the CG,
/// cancels two thirds of the roll excitation (0.25 °/m at 0.3 rad/s against the database's
/// 0.71). The BEM model is within 5 % there. If this test fails, the default model changed:
/// update docs/simulator.md.
#[test]
fn the_constant_model_underestimates_long_wave_roll_where_the_bem_model_does_not() {
    let oracle = db().rao(0.3, 90.0).unwrap()[3].norm();
    let ratio = |m| measure(&ship(m), 0.3, 90.0).amplitude[3] / oracle;
    let (constant, bem) = (ratio(HydroModel::Constant), ratio(HydroModel::Bem));
    assert!(
        constant < 0.5,
        "constant model: {constant:.2} of the database's roll"
    );
    assert!(
        (bem - 1.0).abs() < 0.05,
        "BEM model: {bem:.3} of the database's roll"
    );
}

/// A voyage in irregular seas with the BEM hydrodynamics: 200 components through the
/// diffraction table, the across-beam factors made again as the heading moves, the memory over
/// the whole run. The same seed gives the same voyage bit for bit, and SS7 from 135° rolls the
/// ship more than the constant model does (7.9° against 5.0° of mean roll standard deviation
/// over 100 and 1000 seeds, docs/simulator.md).
#[test]
fn an_ss7_voyage_with_the_bem_hydrodynamics_repeats_and_rolls_more() {
    let mut base = Scenario::builtin("course-keeping").unwrap();
    base.config.duration = 120.0;
    let bem = base.with_hydrodynamics(HydroModel::Bem).unwrap();
    let a = bem.run(1, 0).unwrap();
    let b = bem.run(1, 0).unwrap();
    assert_eq!(a.samples, b.samples, "the same seed, another voyage");
    let std = |run: &shipcast::vessel::sim::Run| {
        let r: Vec<f64> = run.samples.iter().map(|s| s.roll).collect();
        let m = r.iter().sum::<f64>() / r.len() as f64;
        (r.iter().map(|x| (x - m).powi(2)).sum::<f64>() / r.len() as f64)
            .sqrt()
            .to_degrees()
    };
    let constant = base
        .with_hydrodynamics(HydroModel::Constant)
        .unwrap()
        .run(1, 0)
        .unwrap();
    let (rb, rc) = (std(&a), std(&constant));
    assert!((3.0..20.0).contains(&rb), "roll std {rb:.2}°");
    assert!(rb > rc, "bem {rb:.2}° against constant {rc:.2}°");
}
