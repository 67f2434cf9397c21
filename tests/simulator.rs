//! Validation of the 6-DoF simulator, each check with its tolerance and source. The long
//! 1000-seed batch is `#[ignore]`d here (run it with `cargo test --release --test simulator --
//! --ignored`, or `shipcast validate`); its result is on docs/simulator.md.

use std::sync::OnceLock;

use shipcast::vessel::scenario::Scenario;
use shipcast::vessel::validation::{self, Report};

fn report() -> &'static Report {
    static R: OnceLock<Report> = OnceLock::new();
    R.get_or_init(|| validation::report(None).expect("validation runs").0)
}

/// Calm-water speed: the propellers are tuned to 20 kn; the free-running ship must settle
/// there within ± 2 % (issue target).
#[test]
fn calm_water_speed_is_20_knots() {
    let r = report();
    let err = (r.calm_speed_kn - 20.0).abs() / 20.0;
    assert!(err < 0.02, "calm speed {:.3} kn", r.calm_speed_kn);
}

/// Equilibrium: displacement 8431.8 t at ρ 1024.81 is 8227.7 m³ (paper, Table 1); the mesh
/// holds 8424 m³ at T 6.15 m (../shared/data/README.md), so the draft must come out a little
/// under 6.15 m with a near-level trim (LCG 70.317 m vs the mesh's LCB).
#[test]
fn equilibrium_floats_the_papers_displacement() {
    let r = report();
    assert!(
        (r.volume - 8431.8e3 / 1024.81).abs() / 8227.7 < 1e-3,
        "volume {}",
        r.volume
    );
    assert!((5.9..6.15).contains(&r.draft), "draft {}", r.draft);
    assert!(r.trim_deg.abs() < 0.5, "trim {}°", r.trim_deg);
    // GMt = KM − VCG is the paper's 1.95 m by construction of VCG; VCG must land near the
    // paper's 7.51 m (the mesh figures give KG 7.555 m for GMt 1.95 at T 6.15).
    assert!((r.km - r.vcg - 1.95).abs() < 0.02, "GM {}", r.km - r.vcg);
    assert!((7.3..7.8).contains(&r.vcg), "VCG {}", r.vcg);
}

/// Roll natural period in 10–12 s: about 10.6 s from the published added inertia with
/// kxx = 0.37 B; with the paper's kxx 7.62 m and A44 3.865e7 kg·m², the linear estimate is
/// 2π √((m kxx² + A44) / (m g GM)) = 11.4 s.
#[test]
fn roll_natural_period_is_10_to_12_seconds() {
    let r = report();
    let t = r.roll_period.expect("roll decay crosses zero");
    assert!((10.0..12.0).contains(&t), "roll period {t:.2} s");
    let m: f64 = 8431.8e3;
    let linear =
        std::f64::consts::TAU * ((m * 7.62f64.powi(2) + 3.865e7) / (m * 9.80665 * 1.95)).sqrt();
    assert!(
        (t - linear).abs() / linear < 0.05,
        "{t:.2} s vs linear {linear:.2} s"
    );
}

/// Heave and pitch natural periods: reported on docs/simulator.md; here the order of
/// magnitude: a 142 m ship heaves and pitches with periods of 5–9 s.
#[test]
fn heave_and_pitch_periods_are_those_of_a_142_m_ship() {
    let r = report();
    let th = r.heave_period.expect("heave decay crosses zero");
    let tp = r.pitch_period.expect("pitch decay crosses zero");
    assert!((5.0..9.0).contains(&th), "heave {th:.2} s");
    assert!((5.0..9.0).contains(&tp), "pitch {tp:.2} s");
}

/// IMO MSC.137(76) turning ability: advance < 4.5 L, tactical diameter < 5 L.
#[test]
fn calm_turning_circle_meets_the_imo_criteria() {
    let r = report();
    let adv = r.advance_l.expect("turns through 90°");
    let td = r.tactical_diameter_l.expect("turns through 180°");
    assert!(adv < 4.5, "advance {adv:.2} L");
    assert!(td < 5.0, "tactical diameter {td:.2} L");
    // And it is a turn, not a spin: a destroyer's 35° circle is 2.5–4.5 L.
    assert!(td > 2.0, "tactical diameter {td:.2} L");
}

/// The same seed gives the same voyage, bit for bit; another seed another one.
#[test]
fn a_seed_gives_the_same_voyage_bit_for_bit() {
    let mut s = Scenario::builtin("course-keeping").unwrap();
    s.config.duration = 30.0;
    let a = s.run(7, 3).unwrap();
    let b = s.run(7, 3).unwrap();
    let c = s.run(7, 4).unwrap();
    assert_eq!(a.samples, b.samples);
    assert_ne!(a.samples, c.samples);
}

/// SS7 course-keeping: a few seeds in the default run (the 1000-seed batch is ignored below):
/// no divergence, the heading held by the autopilot, and a real seaway response (roll of
/// several degrees, not a flat calm).
#[test]
fn ss7_course_keeping_holds_heading_and_rolls() {
    let s = Scenario::builtin("course-keeping").unwrap();
    let st = validation::batch(&s, 1, 4, &|| {});
    assert_eq!(st.diverged, 0, "{:?}", st.failures);
    assert!(
        st.max_heading_error_deg < 15.0,
        "heading error {}",
        st.max_heading_error_deg
    );
    assert!(
        (1.0..15.0).contains(&st.mean_roll_std_deg),
        "roll std {}",
        st.mean_roll_std_deg
    );
}

/// The long check: 1000 SS7 seeds without NaN or divergence, heading held.
#[test]
#[ignore = "long: about a minute per 100 seeds on 2 cores; run with --ignored"]
fn thousand_ss7_seeds_run_clean() {
    let s = Scenario::builtin("course-keeping").unwrap();
    let st = validation::batch(&s, 1, 1000, &|| {});
    eprintln!("{st:?}");
    assert_eq!(st.diverged, 0, "{:?}", st.failures);
    assert!(st.max_heading_error_deg < 20.0);
}
