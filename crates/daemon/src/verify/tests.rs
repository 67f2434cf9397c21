use super::*;

/// Hand-computed: one forecast, truth at lead 0 and 1, window sums and skill.
#[test]
fn scores_a_forecast_at_its_leads() {
    let s = VerifySettings {
        adapt: false,
        ..VerifySettings::default()
    };
    let mut v = Verification::new(2, 0.5, 60.0);
    let now = [1.0; FORECAST_DOFS];
    let sd = [0.5; FORECAST_DOFS];
    let ahead = [[2.0; FORECAST_DOFS], [3.0; FORECAST_DOFS]].concat();
    let ahead_sd = [[0.5; FORECAST_DOFS], [0.5; FORECAST_DOFS]].concat();
    v.keep(&s, 10.0, &now, &sd, &ahead, &ahead_sd);
    v.observe(&s, 0.5, 10.0, &[1.2; FORECAST_DOFS]);
    assert_eq!(v.window[0][0].w, 1.0);
    assert!((v.window[0][0].e2 - 0.04).abs() < 1e-12);
    assert_eq!(v.window[0][0].in1, 1.0);
    // A repeated truth time is not scored again.
    v.observe(&s, 0.5, 10.0, &[1.2; FORECAST_DOFS]);
    assert_eq!(v.window[0][0].w, 1.0);
    // Lead 1 (t = 10.5): error 1.5 = 3σ, outside ±2σ; the window decayed by e^{-0.5/600}.
    v.observe(&s, 0.5, 10.5, &[0.5; FORECAST_DOFS]);
    let c = v.window[1][0];
    assert_eq!((c.w, c.in1, c.in2), (1.0, 0.0, 0.0));
    assert!((v.window[0][0].w - (-0.5f64 / 600.0).exp()).abs() < 1e-12);
    assert_eq!(v.scored, 2);
    // Two truths 1 and 3 against a mean of 2: MSE 1, var 1, skill 0.
    let mut c = Cell::default();
    c.add(2.0, 1.0, 1.0);
    c.add(2.0, 1.0, 3.0);
    assert!(c.skill(0.0).abs() < 1e-12);
    assert!(
        (c.skill(4.0) - 0.75).abs() < 1e-12,
        "the floor bounds the variance"
    );
}

/// The adaptive scale moves the coverage of a σ that is 3× too small to its target.
#[test]
fn the_adaptive_scale_finds_the_target_coverage() {
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};
    let s = VerifySettings::default();
    let mut v = Verification::new(0, 0.5, 60.0);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let noise = Normal::new(0.0, 3.0).unwrap();
    let (mut inside, mut n) = (0, 0);
    for i in 0..8000 {
        let t = i as f64 * 0.5;
        let mut sd = [1.0; FORECAST_DOFS];
        v.apply_scale(&s, &[f64::MAX; FORECAST_DOFS], &mut sd, &mut []);
        v.keep(&s, t, &[0.0; FORECAST_DOFS], &sd, &[], &[]);
        let y: [f64; FORECAST_DOFS] = std::array::from_fn(|_| noise.sample(&mut rng));
        if i >= 4000 {
            n += 1;
            inside += usize::from(y[0].abs() <= 2.0 * sd[0]);
        }
        v.observe(&s, 0.5, t, &y);
    }
    let share = inside as f64 / n as f64;
    assert!((share - 0.95).abs() < 0.02, "coverage {share}");
    let scale = v.scale(&s, 0, 0);
    assert!((scale - 3.0).abs() < 0.6, "scale {scale}");
    assert!(v.verdict(&s, &[0.0; FORECAST_DOFS]).sigma_adapted);
}

/// Leads 0–`h` of every DoF, the truth N(0, 1) and σ₀ 1: the leads up to 10 s (those
/// that move the shared term) forecast with an extra error N(0, `rough`), the longer ones
/// as calibrated, for `n` ticks. The scale at lead `h` at the end and the share of its
/// truths inside ±2σ over the last `last` ticks.
fn long_lead_after(s: &VerifySettings, h: usize, rough: f64, n: usize, last: usize) -> (f64, f64) {
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};
    let mut v = Verification::new(h, 0.5, 60.0);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    let unit = Normal::new(0.0, 1.0).unwrap();
    let short = (SHARED_LEADS_S / 0.5) as usize;
    let len = (h + 1) * FORECAST_DOFS;
    let (mut inside, mut published) = (0, Vec::new());
    for i in 0..n {
        let t = i as f64 * 0.5;
        let mean: Vec<f64> = (0..len)
            .map(|k| {
                if k / FORECAST_DOFS <= short {
                    rough * unit.sample(&mut rng)
                } else {
                    0.0
                }
            })
            .collect();
        let mut sd = vec![1.0; len];
        let (now_sd, ahead_sd) = sd.split_at_mut(FORECAST_DOFS);
        v.apply_scale(s, &[f64::MAX; FORECAST_DOFS], now_sd, ahead_sd);
        let (now, ahead) = mean.split_at(FORECAST_DOFS);
        v.keep(s, t, now, now_sd, ahead, ahead_sd);
        published.push(sd[h * FORECAST_DOFS]);
        let y: [f64; FORECAST_DOFS] = std::array::from_fn(|_| unit.sample(&mut rng));
        // The lead-h forecast issued h ticks ago comes true now (its mean was 0).
        if i >= n - last {
            inside += usize::from(y[0].abs() <= 2.0 * published[i - h]);
        }
        v.observe(s, 0.5, t, &y);
    }
    (v.scale(s, h, 0), inside as f64 / last as f64)
}

/// What the recordings showed (SS6 from 160°, docs/verification.md): the short leads'
/// misses widen every lead at once (the shared term), and a long lead that needed none of
/// it narrows back only at ACI's α-sized steps, holding every truth for the rest of a
/// six-minute voyage. Its needed-scale histogram brings it back to its target within
/// three minutes; in a calm sea it costs no coverage.
#[test]
fn a_long_lead_widened_by_the_short_ones_narrows_back_to_its_target() {
    let s = VerifySettings::default();
    let aci = VerifySettings {
        narrow_window_s: 0.0,
        ..s.clone()
    };
    // Six minutes; the 30 s lead scored over the last three.
    let (scale, share) = long_lead_after(&s, 60, 3.0, 720, 360);
    let (aci_scale, aci_share) = long_lead_after(&aci, 60, 3.0, 720, 360);
    assert!(
        aci_scale > 1.25 && aci_share > 0.99,
        "ACI alone: scale {aci_scale}, ±2σ {aci_share}"
    );
    assert!(
        scale < 1.3 && (0.9..0.985).contains(&share),
        "narrowed: scale {scale} (ACI alone {aci_scale}), ±2σ {share}"
    );
    // Calm throughout (20 min, the last 10 scored).
    let (scale, share) = long_lead_after(&s, 60, 0.0, 2400, 1200);
    assert!(
        (0.75..1.3).contains(&scale) && (0.93..0.975).contains(&share),
        "calm: scale {scale}, ±2σ {share}"
    );
}

#[test]
fn bad_settings_name_the_key() {
    let s = VerifySettings {
        target: 1.0,
        ..VerifySettings::default()
    };
    assert_eq!(s.check().unwrap_err().0, "verification.target");
    let mut s = VerifySettings::default();
    s.margins.hs = -1.0;
    assert_eq!(s.check().unwrap_err().0, "verification.margins.hs");
    let s = VerifySettings {
        narrow_rate: 2.0,
        ..VerifySettings::default()
    };
    assert_eq!(s.check().unwrap_err().0, "verification.narrow_rate");
}
