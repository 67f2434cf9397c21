use super::*;
use shipcast_msg::{
    Forecast, LimitJson, Operability, OperabilityJson, ShipState, ShipStateJson, Status, WindowJson,
};

fn forecast(seq: u64, t: f64, bits: u32) -> ForecastJson {
    let mut f = Box::<Forecast>::default();
    f.seq = seq;
    f.t = t;
    f.dt = 0.5;
    f.horizon = 240;
    f.members = 8;
    f.quality = bits;
    for h in 0..240 {
        f.mean[2][h] = 0.5;
        f.std[2][h] = 0.1;
    }
    ForecastJson::from(&*f)
}

fn limit(quantity: &str, measure: &str, value: f64, unit: &str, exceed: Vec<f64>) -> LimitJson {
    LimitJson {
        quantity: quantity.to_owned(),
        measure: measure.to_owned(),
        value,
        unit: unit.to_owned(),
        exceed,
    }
}

/// An operation of a 20 s window (40 samples of 0.5 s): go when `quiet_now` ≥ 0.95.
fn operation(
    quiet_now: f64,
    limits: Vec<LimitJson>,
    next: Option<(f64, f64, f64)>,
) -> OperationJson {
    OperationJson {
        name: "helicopter_landing".to_owned(),
        point: "helideck".to_owned(),
        offset: [-50.0, 0.0, 8.0],
        window_s: 20.0,
        window: 40,
        probability_required: 0.95,
        go_now: quiet_now >= 0.95,
        quiet_now,
        next_window: next.map(|(start, end, probability)| WindowJson {
            start,
            end,
            probability,
        }),
        quiet: vec![quiet_now],
        limits,
        motion: Vec::new(),
    }
}

fn answers(seq: u64, t: f64, ops: Vec<OperationJson>) -> OperabilityJson {
    let mut o = OperabilityJson::from(&Operability::default());
    o.seq = seq;
    o.t = t;
    o.dt = 0.5;
    o.operations = ops;
    o
}

fn status(seq: u64, t: f64) -> StatusJson {
    let mut s = StatusJson::from(&Status::default());
    s.seq = seq;
    s.t = t;
    s
}

#[test]
fn a_no_go_names_the_limit_most_likely_exceeded_within_the_window_and_when() {
    // Roll's amplitude peaks at sample 24 (+12 s) inside the window; heave's later peak, past
    // the window (sample 50), does not count.
    let mut roll = vec![0.01; 100];
    roll[24] = 0.31;
    let mut heave = vec![0.02; 100];
    heave[50] = 0.9;
    let op = operation(
        0.62,
        vec![
            limit("vertical_displacement", "amplitude", 2.0, "m", heave),
            limit("roll", "amplitude", 3.0, "deg", roll),
        ],
        Some((112.5, 160.0, 0.97)),
    );
    let (l, why) = light(&op, 0, 0.03);
    assert_eq!(l, Light::NoGo);
    assert!(
        why.starts_with("roll amplitude 3 deg at the helideck: exceeded with p 0.31 at +12 s"),
        "{why}"
    );
    assert!(why.contains("p 0.62 (needed 0.95)"), "{why}");
    // The RMS limit's window from now is its first window start.
    let rms = operation(
        0.5,
        vec![limit("pitch", "rms", 1.5, "deg", vec![0.4, 0.99])],
        None,
    );
    let (_, why) = light(&rms, 0, 0.03);
    assert!(
        why.starts_with("pitch rms 1.5 deg at the helideck: exceeded with p 0.40 at +0 s"),
        "{why}"
    );
}

#[test]
fn a_go_is_amber_near_the_required_probability_or_on_an_untrusted_forecast() {
    let op = |p| {
        operation(
            p,
            vec![limit("roll", "amplitude", 3.0, "deg", vec![0.0; 41])],
            None,
        )
    };
    assert_eq!(light(&op(0.99), 0, 0.03).0, Light::Go);
    let (l, why) = light(&op(0.96), 0, 0.03);
    assert_eq!(l, Light::Caution);
    assert!(why.starts_with("close to the limits"), "{why}");
    assert_eq!(light(&op(0.96), 0, 0.0).0, Light::Go);
    // Flags that say the forecast is not to be relied on: caution, naming them.
    let (l, why) = light(
        &op(0.99),
        quality::OUTSIDE_ENVELOPE | quality::LOAD_SHED,
        0.03,
    );
    assert_eq!(l, Light::Caution);
    assert!(
        why.ends_with("but: Forecast outside its training conditions"),
        "{why}"
    );
    // Others (a shed tick, a widened band) leave a go a go; a no-go stays a no-go whatever.
    assert_eq!(
        light(&op(0.99), quality::LOAD_SHED | quality::SIGMA_ADAPTED, 0.03).0,
        Light::Go
    );
    assert_eq!(light(&op(0.5), quality::WARMING_UP, 0.03).0, Light::NoGo);
}

#[test]
fn a_tick_shows_the_latest_forecast_with_its_own_answers_the_motion_and_the_flags() {
    let settings = CrewSettings::default();
    let mut v = CrewView::new(settings.clone());
    for i in 0..300 {
        let t = i as f64 * 0.5;
        v.ship_state(&ShipStateJson::from(&ShipState {
            t,
            z: 0.25,
            ..ShipState::default()
        }));
    }
    // Before any forecast: no motion, no tiles.
    let before = v.tick(&status(1, 149.5));
    assert_eq!((before.forecast_seq, before.motion.is_none()), (None, true));
    assert!(before.operations.is_empty() && before.flags.is_empty());

    v.forecast(&forecast(7, 149.5, quality::LIVE_SKILL_LOW), 1.7e12);
    // Answers from another forecast are not shown with this one.
    v.operability(&answers(6, 149.0, vec![operation(0.99, vec![], None)]));
    assert!(v.tick(&status(8, 149.5)).operations.is_empty());
    v.operability(&answers(
        7,
        149.5,
        vec![operation(0.99, vec![], Some((160.0, 200.0, 0.98)))],
    ));
    let tick = v.tick(&status(8, 150.0));
    assert_eq!(
        (tick.seq, tick.forecast_seq, tick.forecast_age_s),
        (8, Some(7), Some(0.5))
    );
    assert_eq!(tick.published_unix_ms, Some(1.7e12));
    assert_eq!((tick.members, tick.horizon_s), (8, 120.0));
    let tile = &tick.operations[0];
    assert_eq!(
        (tile.light, tile.palette.as_str()),
        (Light::Caution, "cap437")
    );
    assert_eq!(
        tile.next_quiet,
        Some(QuietJson {
            in_s: 10.5,
            lasts_s: 40.0,
            probability: 0.98
        })
    );
    assert_eq!(tick.flags.len(), 1);
    assert_eq!(tick.flags[0].name, "live_skill_low");
    assert_eq!(
        Some(tick.flags[0].words.as_str()),
        quality::words(quality::LIVE_SKILL_LOW)
    );
    // A minute either side: 120 samples before now, now, 120 ahead (of a 240-step horizon).
    let m = tick.motion.as_ref().unwrap();
    assert_eq!(m.lead_s.len(), 241);
    assert_eq!((m.lead_s[0], m.lead_s[240]), (-60.0, 60.0));
    assert_eq!(m.dofs[0].points[0].realised, Some(0.25));
    assert_eq!(m.dofs[0].points[240].mean, Some(0.5));
    // A ship state far before the latest (a new time line) starts the history afresh.
    v.ship_state(&ShipStateJson::from(&ShipState {
        t: 10.0,
        ..ShipState::default()
    }));
    v.forecast(&forecast(9, 10.0, 0), 1.7e12);
    let after = v.tick(&status(9, 10.0));
    let heave = &after.motion.unwrap().dofs[0];
    // Only the new state itself, at now: none of the old time line before it.
    assert_eq!(
        heave.points.iter().filter(|p| p.realised.is_some()).count(),
        1
    );
    assert_eq!(heave.points[120].realised, Some(0.0));
}

#[test]
fn the_legend_words_every_flag_the_daemon_can_set() {
    let l = legend();
    assert_eq!(l.len(), quality::NAMES.len());
    for ((_, name), f) in quality::NAMES.iter().zip(&l) {
        assert_eq!(f.name, *name);
        assert!(!f.words.is_empty());
    }
}

#[test]
fn crew_settings_name_the_key_that_is_wrong() {
    let bad = |f: fn(&mut CrewSettings)| {
        let mut s = CrewSettings::default();
        f(&mut s);
        s.check().unwrap_err().0
    };
    assert_eq!(CrewSettings::default().check(), Ok(()));
    assert_eq!(bad(|s| s.host = " ".into()), "crew.host");
    assert_eq!(bad(|s| s.past_s = 0.0), "crew.past_s");
    assert_eq!(bad(|s| s.ahead_s = f64::NAN), "crew.ahead_s");
    assert_eq!(bad(|s| s.caution_margin = 0.6), "crew.caution_margin");
}

#[test]
fn heave_at_an_operations_point_is_measured_before_now_and_its_answer_after() {
    let mut v = CrewView::new(CrewSettings::default());
    for i in 0..200 {
        v.ship_state(&ShipStateJson::from(&ShipState {
            t: i as f64 * 0.5,
            z: 0.25,
            pitch: 0.1,
            ..ShipState::default()
        }));
    }
    v.forecast(&forecast(3, 99.5, 0), 1.7e12);
    let mut op = operation(0.99, vec![], None);
    op.motion = vec![shipcast_msg::MotionJson {
        quantity: "vertical_displacement".into(),
        unit: "m".into(),
        mean: vec![0.1; 241],
        std: vec![0.05; 241],
    }];
    // Two operations at one point: one series.
    v.operability(&answers(3, 99.5, vec![op.clone(), op]));
    let tick = v.tick(&status(4, 99.5));
    assert_eq!(tick.points.len(), 1);
    let p = &tick.points[0];
    assert_eq!(
        (p.name.as_str(), p.unit.as_str(), p.points.len()),
        ("helideck", "m", 241)
    );
    // 50 m aft and 8 m up with the bow 0.1 rad down: the deck rises 50 sin 0.1 and drops
    // 8 (1 − cos 0.1) on top of the 0.25 m heave.
    let want = 0.25 + 50.0 * 0.1f64.sin() - 8.0 * (1.0 - 0.1f64.cos());
    assert!((p.points[0].realised.unwrap() - want).abs() < 1e-12);
    assert_eq!(p.points[119].mean, None);
    assert_eq!(p.points[120].mean, Some(0.1));
    assert!((p.points[240].upper.unwrap() - 0.2).abs() < 1e-12);
}
