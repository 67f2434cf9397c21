use super::*;
use proptest::prelude::*;

fn state(seq: u64, t: f64) -> ShipState {
    ShipState {
        seq,
        t,
        validity: msg::validity::ALL,
        ..ShipState::default()
    }
}

fn field(seq: u64, n: u32) -> WaveField {
    let mut f = WaveField {
        seq,
        count: n,
        ..WaveField::default()
    };
    for c in f.components.iter_mut().take(n as usize) {
        *c = msg::WaveComponent {
            amplitude: 0.5,
            omega: 0.6,
            k: 0.6 * 0.6 / 9.81,
            direction: 0.3,
            phase: 1.0,
        };
    }
    f
}

#[test]
fn each_reason_is_counted() {
    let mut g = Gate::new(5.0);
    assert_eq!(g.ship_state(&state(0, 0.0), 1), Ok(Accepted::InLine));
    assert_eq!(g.ship_state(&state(1, 0.5), 1), Ok(Accepted::InLine));
    let r = |g: &mut Gate, m: ShipState| g.ship_state(&m, 1).unwrap_err().reason;
    assert_eq!(r(&mut g, state(1, 1.0)), Reject::SeqRepeated);
    assert_eq!(r(&mut g, state(0, 1.0)), Reject::SeqBackwards);
    assert_eq!(r(&mut g, state(2, 100.0)), Reject::TimeOutlier);
    assert_eq!(r(&mut g, state(3, 0.25)), Reject::TimeOutlier);
    assert_eq!(
        r(
            &mut g,
            ShipState {
                roll: f64::NAN,
                ..state(4, 1.0)
            }
        ),
        Reject::NotFinite
    );
    assert_eq!(
        r(
            &mut g,
            ShipState {
                version: 9,
                ..state(5, 1.0)
            }
        ),
        Reject::UnknownVersion
    );
    assert_eq!(g.ship_state(&state(6, 1.0), 1), Ok(Accepted::InLine));
    let counts = g.ship_state;
    assert_eq!(counts.accepted, 3);
    assert_eq!(counts.rejected, [1, 1, 1, 1, 2, 0, 0, 0, 0, 0]);
    assert_eq!(g.take_rejected(), 6);
    assert_eq!(g.take_rejected(), 0);

    let w = |g: &mut Gate, m: WaveField| g.wave_field(&m, 2).map(|_| ()).unwrap_err().reason;
    assert_eq!(w(&mut g, field(0, 0)), Reject::NoComponents);
    assert_eq!(
        w(
            &mut g,
            WaveField {
                count: 9999,
                ..field(0, 3)
            }
        ),
        Reject::TooManyComponents
    );
    let mut neg = field(0, 3);
    neg.components[1].omega = -1.0;
    assert_eq!(w(&mut g, neg), Reject::Invalid);
    assert!(g.wave_field(&field(0, 3), 2).is_ok());
    assert_eq!(w(&mut g, field(0, 3)), Reject::SeqRepeated);
    assert_eq!(
        w(
            &mut g,
            WaveField {
                t: 50.0,
                ..field(1, 3)
            }
        ),
        Reject::TimeOutlier
    );
    assert_eq!(g.wave_field.accepted, 1);
    assert_eq!(g.wave_field.rejected, [0, 0, 1, 0, 1, 1, 1, 1, 0, 0]);
}

fn record(seq: u64, t: f64, n: usize) -> WaveRecord {
    let mut r = WaveRecord {
        seq,
        t,
        count: n as u32,
        ..WaveRecord::default()
    };
    for (i, s) in r.samples.iter_mut().take(n).enumerate() {
        *s = msg::WaveSample {
            t: t - 0.25 * (n - 1 - i) as f64,
            x: 10.0,
            y: -3.0,
            eta: 0.4,
        };
    }
    r
}

#[test]
fn wave_records_are_gated_like_the_other_inputs() {
    let mut g = Gate::new(5.0);
    g.ship_state(&state(0, 10.0), 1).unwrap();
    let w = |g: &mut Gate, m: WaveRecord| g.wave_record(&m, 3).unwrap_err().reason;
    let ok = g.wave_record(&record(0, 10.0, 2), 3).unwrap();
    assert_eq!(ok.samples.len(), 2);
    // An empty batch keeps the cadence: accepted.
    assert!(g.wave_record(&record(1, 10.5, 0), 3).is_ok());
    assert_eq!(w(&mut g, record(1, 11.0, 2)), Reject::SeqRepeated);
    assert_eq!(w(&mut g, record(0, 11.0, 2)), Reject::SeqBackwards);
    let mut nan = record(2, 11.0, 2);
    nan.samples[1].eta = f64::NAN;
    assert_eq!(w(&mut g, nan), Reject::NotFinite);
    assert_eq!(
        w(
            &mut g,
            WaveRecord {
                version: 7,
                ..record(2, 11.0, 2)
            }
        ),
        Reject::UnknownVersion
    );
    assert_eq!(
        w(
            &mut g,
            WaveRecord {
                count: 65,
                ..record(2, 11.0, 2)
            }
        ),
        Reject::TooManyComponents
    );
    let mut late = record(2, 11.0, 2);
    late.samples[1].t = 11.5; // after the batch's time
    assert_eq!(w(&mut g, late), Reject::Invalid);
    assert_eq!(w(&mut g, record(2, 60.0, 2)), Reject::TimeOutlier);
    assert!(g.wave_record(&record(3, 11.0, 2), 3).is_ok());
    assert_eq!(g.wave_record.accepted, 3);
    assert_eq!(g.wave_record.rejected, [1, 1, 1, 1, 1, 0, 1, 1, 0, 0]);
    assert_eq!(g.take_rejected(), 7);
}

fn scan(seq: u64, t: f64) -> WaveScan {
    let rays = 4;
    let mut json = msg::WaveScanJson {
        version: WAVE_SCAN_VERSION,
        seq,
        t,
        kind: shipcast_core::waves::radar::ReturnKind::Tilt,
        rotation: seq,
        first_ray: 0,
        rotation_rays: rays,
        height_m: 25.0,
        range_min_m: 300.0,
        range_cell_m: 7.5,
        cells: 3,
        rays: Vec::new(),
    };
    for i in 0..rays {
        json.rays.push(msg::ScanRayJson {
            t: t - 0.1 * f64::from(rays - 1 - i),
            bearing: 0.1 * f64::from(i),
            azimuth: -0.1 * f64::from(i),
            x: 10.0,
            y: -3.0,
            values: vec![0.2, 0.0, 0.4],
            shadowed: vec![1],
        });
    }
    WaveScan::try_from(&json).unwrap()
}

/// Scans: every reason named and counted, a good scan's twin handed on with its shadowed
/// cell; never a panic on a payload whose counts lie.
#[test]
fn wave_scans_are_gated_like_the_other_inputs() {
    let mut g = Gate::new(5.0);
    g.ship_state(&state(0, 10.0), 1).unwrap();
    let w = |g: &mut Gate, m: WaveScan| g.wave_scan(&m, 4).unwrap_err();
    let ok = g.wave_scan(&scan(0, 10.0), 4).unwrap();
    assert_eq!(ok.rays.len(), 4);
    assert_eq!(ok.rays[2].shadowed, vec![1]);
    assert_eq!(w(&mut g, scan(0, 10.2)).reason, Reject::SeqRepeated);
    let mut nan = scan(1, 10.2);
    nan.rays[2].x = f64::NAN;
    let e = w(&mut g, nan);
    assert_eq!(
        (e.reason, e.detail.as_str()),
        (Reject::NotFinite, "rays[2].x is NaN")
    );
    let mut inf = scan(1, 10.2);
    inf.values[4] = f32::INFINITY;
    let e = w(&mut g, inf);
    assert_eq!(e.reason, Reject::NotFinite);
    assert!(e.detail.contains("rays[1].values[1]"), "{}", e.detail);
    let mut far = scan(1, 10.2);
    far.rays[0].azimuth = 90.0; // degrees sent as radians
    assert_eq!(w(&mut g, far).reason, Reject::OutOfRange);
    let mut back = scan(1, 10.2);
    back.rays[3].t = back.rays[2].t;
    let e = w(&mut g, back);
    assert_eq!(e.reason, Reject::Invalid);
    assert!(e.detail.starts_with("rays[3].t"), "{}", e.detail);
    assert_eq!(
        w(
            &mut g,
            WaveScan {
                version: 3,
                ..scan(1, 10.2)
            }
        )
        .reason,
        Reject::UnknownVersion
    );
    assert_eq!(
        w(
            &mut g,
            WaveScan {
                ray_count: 500,
                ..scan(1, 10.2)
            }
        )
        .reason,
        Reject::TooManyComponents
    );
    assert_eq!(
        w(
            &mut g,
            WaveScan {
                cell_count: u32::MAX,
                ..scan(1, 10.2)
            }
        )
        .reason,
        Reject::TooManyComponents
    );
    assert_eq!(
        w(
            &mut g,
            WaveScan {
                kind: 7,
                ..scan(1, 10.2)
            }
        )
        .reason,
        Reject::Invalid
    );
    assert_eq!(w(&mut g, scan(1, 60.0)).reason, Reject::TimeOutlier);
    assert!(g.wave_scan(&scan(1, 10.5), 4).is_ok());
    assert_eq!(g.wave_scan.accepted, 2);
    assert_eq!(g.wave_scan.rejected, [2, 1, 1, 0, 1, 0, 2, 2, 1, 0]);
}

proptest! {
    /// Scan payloads with arbitrary counts, kinds, times and values: never a panic, and
    /// what is accepted validates as a twin.
    #[test]
    fn arbitrary_wave_scans(msgs in proptest::collection::vec(
        (0u32..300, 0u32..20_000, 0u32..3, any_f64(), any_f64(), 0usize..msg::MAX_SCAN_VALUES), 1..20)) {
        let mut g = Gate::new(5.0);
        g.ship_state(&state(0, 10.0), 1).unwrap();
        for (seq, (rays, cells, kind, t, v, at)) in msgs.iter().enumerate() {
            let mut m = scan(seq as u64, 10.0);
            m.ray_count = *rays;
            m.cell_count = *cells;
            m.kind = *kind;
            m.rays[0].t = *t;
            m.values[*at] = *v as f32;
            if let Ok(j) = g.wave_scan(&m, 2) {
                prop_assert!(j.validate().is_ok());
            }
        }
    }
}

#[test]
fn a_new_publisher_may_start_a_new_time_line() {
    let mut g = Gate::new(5.0);
    for i in 0..10 {
        g.ship_state(&state(i, i as f64 * 0.5), 1).unwrap();
    }
    // The publisher restarts (new id) from t = 0 with seq 0: a resync, not a rejection.
    assert_eq!(g.ship_state(&state(0, 0.0), 2), Ok(Accepted::Resync));
    assert_eq!(g.ship_state(&state(1, 0.5), 2), Ok(Accepted::InLine));
    // A restarted publisher continuing the time line is simply in line.
    assert_eq!(g.ship_state(&state(0, 1.0), 3), Ok(Accepted::InLine));
}

#[test]
fn consistent_outliers_become_the_new_time_line() {
    let mut g = Gate::new(5.0);
    g.ship_state(&state(0, 1000.0), 1).unwrap();
    // The first message was far off (a clock glitch); the real ones start at 0.
    for i in 1..RESYNC_AFTER as u64 {
        assert_eq!(
            g.ship_state(&state(i, i as f64 * 0.5), 1)
                .unwrap_err()
                .reason,
            Reject::TimeOutlier
        );
    }
    assert_eq!(
        g.ship_state(&state(RESYNC_AFTER as u64, RESYNC_AFTER as f64 * 0.5), 1),
        Ok(Accepted::Resync)
    );
}

/// Restarted publishers (new ids) by the thousand: the sequence map stays bounded, and
/// the publishers heard of recently still have their `seq` checked.
#[test]
fn the_sequence_map_is_bounded() {
    let mut g = Gate::new(5.0);
    for p in 0..10_000u128 {
        let t = p as f64 * 0.01;
        g.ship_state(&state(0, t), p).unwrap();
        g.wave_record(&record(0, t, 1), p).unwrap();
        assert!(g.tracked_publishers() <= MAX_TRACKED_PUBLISHERS);
    }
    assert_eq!(g.tracked_publishers(), MAX_TRACKED_PUBLISHERS);
    // The latest publisher is remembered: its repeat is still caught.
    assert_eq!(
        g.ship_state(&state(0, 100.5), 9_999).unwrap_err().reason,
        Reject::SeqRepeated
    );
}

/// Finite but physically absurd inputs (the issue's 1e38 m wave, a roll of 4 rad, a
/// direction in degrees): rejected as `out_of_range`, the detail naming field and bounds.
#[test]
fn out_of_range_inputs_are_rejected_with_a_named_reason() {
    let mut g = Gate::new(5.0);
    g.ship_state(&state(0, 0.0), 1).unwrap();
    let ship = |g: &mut Gate, seq: u64, f: &dyn Fn(&mut ShipState)| {
        let mut m = state(seq, seq as f64 * 0.5);
        f(&mut m);
        g.ship_state(&m, 1).unwrap_err()
    };
    for (i, (what, f)) in [
        (
            "roll",
            &(|m: &mut ShipState| m.roll = 4.0) as &dyn Fn(&mut ShipState),
        ),
        ("u", &|m: &mut ShipState| m.u = 1000.0),
        ("x", &|m: &mut ShipState| m.x = 1e9),
        ("r", &|m: &mut ShipState| m.r = -50.0),
        ("z", &|m: &mut ShipState| m.z = 1e30),
        ("t", &|m: &mut ShipState| m.t = 1e12),
    ]
    .into_iter()
    .enumerate()
    {
        let r = ship(&mut g, i as u64 + 1, f);
        assert_eq!(r.reason, Reject::OutOfRange, "{what}: {r:?}");
        assert!(
            r.detail.starts_with(what) && r.detail.contains("bounds"),
            "{}",
            r.detail
        );
    }
    assert_eq!(g.ship_state.rejected[Reject::OutOfRange as usize], 6);

    let wave = |g: &mut Gate, seq: u64, f: &dyn Fn(&mut WaveField)| {
        let mut m = field(seq, 3);
        f(&mut m);
        g.wave_field(&m, 2).map(|_| ()).unwrap_err()
    };
    for (i, (what, f)) in [
        (
            "amplitude",
            &(|m: &mut WaveField| m.components[1].amplitude = 1e38) as &dyn Fn(&mut WaveField),
        ),
        ("omega", &|m: &mut WaveField| m.components[0].omega = 100.0),
        ("k", &|m: &mut WaveField| m.components[0].k = 1e3),
        ("direction", &|m: &mut WaveField| {
            m.components[2].direction = 135.0
        }),
        ("phase", &|m: &mut WaveField| m.components[2].phase = 1e9),
        ("steepness", &|m: &mut WaveField| {
            m.components[0].amplitude = 20.0
        }),
        ("tp", &|m: &mut WaveField| m.tp = 600.0),
    ]
    .into_iter()
    .enumerate()
    {
        let r = wave(&mut g, i as u64, f);
        assert_eq!(r.reason, Reject::OutOfRange, "{what}: {r:?}");
        assert!(r.detail.contains(what), "{what}: {}", r.detail);
    }
    assert_eq!(g.wave_field.rejected[Reject::OutOfRange as usize], 7);
    assert!(g.wave_field(&field(0, 3), 2).is_ok());

    let mut r = record(0, 1.0, 2);
    r.samples[1].eta = 100.0;
    let e = g.wave_record(&r, 3).unwrap_err();
    assert_eq!(e.reason, Reject::OutOfRange);
    assert!(e.detail.contains("eta"), "{}", e.detail);
}

fn any_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        -1e6..1e6f64,
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        Just(0.0),
    ]
}

proptest! {
    /// Arbitrary ship states: never a panic; what is accepted is finite, in time order and
    /// within the jump limit unless it resynchronised; counts add up.
    #[test]
    fn arbitrary_ship_states(msgs in proptest::collection::vec(
        (0u32..3, 0u64..20, any_f64(), any_f64(), any_f64(), 0u128..3), 1..60)) {
        let mut g = Gate::new(5.0);
        let mut last: Option<f64> = None;
        for (version, seq, t, roll, x, publisher) in &msgs {
            let m = ShipState { version: *version, seq: *seq, t: *t, roll: *roll, x: *x, ..ShipState::default() };
            match g.ship_state(&m, *publisher) {
                Ok(a) => {
                    prop_assert!(m.t.is_finite() && m.roll.is_finite() && m.x.is_finite());
                    prop_assert_eq!(m.version, SHIP_STATE_VERSION);
                    if let (Some(l), Accepted::InLine) = (last, a) {
                        prop_assert!(m.t > l && m.t - l <= 5.0);
                    }
                    last = Some(m.t);
                }
                Err(e) => prop_assert!(!e.detail.is_empty()),
            }
        }
        let c = g.ship_state;
        prop_assert_eq!(c.accepted + c.rejected.iter().sum::<u64>(), msgs.len() as u64);
    }

    /// Arbitrary wave fields: never a panic; an accepted field has 1..=512 valid components.
    #[test]
    fn arbitrary_wave_fields(msgs in proptest::collection::vec(
        (0u32..3, 0u64..5, 0u32..600, any_f64(), any_f64(), 0u32..3), 1..20)) {
        let mut g = Gate::new(5.0);
        for (version, seq, count, amp, t, depth_kind) in &msgs {
            let mut m = field(*seq, (*count).min(MAX_WAVE_COMPONENTS as u32));
            m.count = *count;
            m.version = *version;
            m.depth_kind = *depth_kind;
            m.depth_h = 20.0;
            m.t = t.abs();
            m.components[0].amplitude = *amp;
            if let Ok(f) = g.wave_field(&m, 1) {
                prop_assert!(!f.components.is_empty() && f.components.len() <= MAX_WAVE_COMPONENTS);
                prop_assert!(f.components.iter().all(|c| c.amplitude > 0.0 && c.omega > 0.0));
            }
        }
        let c = g.wave_field;
        prop_assert_eq!(c.accepted + c.rejected.iter().sum::<u64>(), msgs.len() as u64);
    }

    /// Ship states with one value finite but beyond its bound: every one rejected as
    /// `out_of_range` with the value's name, and counted.
    #[test]
    fn out_of_range_ship_states(cases in proptest::collection::vec(
        (0usize..13, 1.0f64..1e300, any::<bool>()), 1..40)) {
        let mut g = Gate::new(5.0);
        for (n, (dof, scale, negative)) in cases.iter().enumerate() {
            let mut j = ShipStateJson::from(state(n as u64, n as f64 * 0.5));
            let bound = msg::SHIP_STATE_BOUNDS[*dof];
            let v = bound * (1.0 + 1e-9) * scale * if *negative { -1.0 } else { 1.0 };
            let mut values = j.dofs();
            values[*dof] = v;
            [j.x, j.y, j.z, j.roll, j.pitch, j.yaw, j.u, j.v, j.w, j.p, j.q, j.r, j.rudder] = values;
            let m = ShipState::try_from(&j).unwrap();
            let e = g.ship_state(&m, 1).unwrap_err();
            prop_assert_eq!(e.reason, Reject::OutOfRange);
            prop_assert!(e.detail.starts_with(msg::SHIP_STATE_DOFS[*dof]), "{}", e.detail);
        }
        prop_assert_eq!(g.ship_state.rejected[Reject::OutOfRange as usize], cases.len() as u64);
        prop_assert_eq!(g.ship_state.accepted, 0);
    }

    /// Wave fields with one component's amplitude, frequency, wavenumber or direction
    /// beyond its bound: all rejected as `out_of_range` and counted; the gate goes on
    /// accepting a good field afterwards.
    #[test]
    fn out_of_range_wave_fields(cases in proptest::collection::vec(
        (0usize..4, 0usize..3, 1.0f64..1e300), 1..40)) {
        let mut g = Gate::new(5.0);
        for (n, (what, comp, scale)) in cases.iter().enumerate() {
            let mut m = field(n as u64, 3);
            let c = &mut m.components[*comp];
            match what {
                0 => c.amplitude = msg::MAX_AMPLITUDE * (1.0 + 1e-9) * scale,
                1 => c.omega = msg::MAX_OMEGA * (1.0 + 1e-9) * scale,
                2 => c.k = msg::MAX_K * (1.0 + 1e-9) * scale,
                _ => c.direction = -msg::MAX_DIRECTION * (1.0 + 1e-9) * scale,
            }
            let e = g.wave_field(&m, 1).map(|_| ()).unwrap_err();
            prop_assert_eq!(e.reason, Reject::OutOfRange, "{}", e.detail);
            prop_assert!(e.detail.contains(&format!("components[{comp}]")), "{}", e.detail);
        }
        prop_assert_eq!(g.wave_field.rejected[Reject::OutOfRange as usize], cases.len() as u64);
        prop_assert!(g.wave_field(&field(cases.len() as u64, 3), 1).is_ok());
    }

    /// Wave records with one sample's position or elevation beyond its bound: all
    /// rejected as `out_of_range` with the sample and value named, counted; a good record
    /// is accepted afterwards.
    #[test]
    fn out_of_range_wave_records(cases in proptest::collection::vec(
        (0usize..3, 0usize..4, 1.0f64..1e300, any::<bool>()), 1..40)) {
        let record = |seq: u64| {
            let mut r = WaveRecord { seq, count: 4, t: 2.0, ..WaveRecord::default() };
            for (i, s) in r.samples.iter_mut().take(4).enumerate() {
                *s = msg::WaveSample { t: 0.5 * (i + 1) as f64, x: 10.0, y: -5.0, eta: 0.3 };
            }
            r
        };
        let mut g = Gate::new(5.0);
        for (n, (what, i, scale, negative)) in cases.iter().enumerate() {
            let mut r = record(n as u64);
            let sign = if *negative { -1.0 } else { 1.0 };
            let s = &mut r.samples[*i];
            let name = match what {
                0 => { s.x = sign * msg::MAX_POSITION * (1.0 + 1e-9) * scale; "x" }
                1 => { s.y = sign * msg::MAX_POSITION * (1.0 + 1e-9) * scale; "y" }
                _ => { s.eta = sign * msg::MAX_ETA * (1.0 + 1e-9) * scale; "eta" }
            };
            let e = g.wave_record(&r, 1).map(|_| ()).unwrap_err();
            prop_assert_eq!(e.reason, Reject::OutOfRange, "{}", e.detail);
            prop_assert!(e.detail.contains(&format!("samples[{i}].{name}")), "{}", e.detail);
        }
        prop_assert_eq!(g.wave_record.rejected[Reject::OutOfRange as usize], cases.len() as u64);
        prop_assert_eq!(g.wave_record.accepted, 0);
        prop_assert!(g.wave_record(&record(cases.len() as u64), 1).is_ok());
    }
}

/// A ship on its way: 7.7 m/s (15 kn) along x, turning at 0.02 rad/s (1.1 °/s).
fn moving(seq: u64, t: f64) -> ShipState {
    ShipState {
        x: 7.7 * t,
        y: 0.0,
        yaw: 0.02 * t,
        ..state(seq, t)
    }
}

/// A clean track through the gate up to `n` states (0.5 s apart).
fn clean(g: &mut Gate, n: u64) {
    for i in 0..n {
        assert_eq!(
            g.ship_state(&moving(i, 0.5 * i as f64), 1),
            Ok(Accepted::InLine)
        );
    }
}

#[test]
fn a_position_or_heading_jump_is_implausible_and_never_taken() {
    let mut g = Gate::new(10.0);
    clean(&mut g, 4);
    let far = ShipState {
        x: 5.0e6,
        ..moving(4, 1.75)
    };
    let e = g.ship_state(&far, 1).unwrap_err();
    assert_eq!(e.reason, Reject::Implausible);
    assert!(
        e.detail.contains("position moved") && e.detail.contains("inputs.max_speed_mps"),
        "{}",
        e.detail
    );
    let spun = ShipState {
        yaw: 500.0,
        ..moving(5, 1.8)
    };
    let e = g.ship_state(&spun, 1).unwrap_err();
    assert_eq!(e.reason, Reject::Implausible);
    assert!(
        e.detail.contains("yaw moved") && e.detail.contains("unwrapped"),
        "{}",
        e.detail
    );
    // The track goes on as if neither had come; the rejections flag the next tick.
    assert_eq!(g.latest_ship_t(), Some(1.5));
    assert_eq!(g.ship_state(&moving(6, 2.0), 1), Ok(Accepted::InLine));
    assert_eq!(g.ship_state.rejected[Reject::Implausible as usize], 2);
    assert_eq!(g.take_rejected(), 2);
    // A state without a valid position is judged by its heading alone, and the position
    // check afterwards against the last valid position, over the time since it.
    let blind = ShipState {
        validity: msg::validity::ALL & !msg::validity::POSITION_XY,
        x: 9.9e6,
        ..moving(7, 2.5)
    };
    assert_eq!(g.ship_state(&blind, 1), Ok(Accepted::InLine));
    assert_eq!(g.ship_state(&moving(8, 3.0), 1), Ok(Accepted::InLine));
}

#[test]
fn a_single_future_stamp_is_held_then_discarded_and_never_advances_the_time_line() {
    let mut g = Gate::new(10.0);
    clean(&mut g, 4);
    assert_eq!(g.ship_state(&moving(4, 1.5 + 9.0), 1), Ok(Accepted::Held));
    assert!(g.holding());
    assert_eq!(
        g.latest_ship_t(),
        Some(1.5),
        "a held state does not move the clock"
    );
    // The genuine next state continues from the latest accepted one: the stamp is dropped.
    assert_eq!(g.ship_state(&moving(5, 2.0), 1), Ok(Accepted::InLine));
    let d = g.take_discarded().expect("the held state is discarded");
    assert_eq!(d.reason, Reject::TimeOutlier);
    assert!(
        d.detail.contains("ahead") && d.detail.contains("discarded"),
        "{}",
        d.detail
    );
    assert!(!g.holding());
    assert_eq!(g.ship_state.rejected[Reject::TimeOutlier as usize], 1);
    assert_eq!(g.ship_state.accepted, 5);
    for i in 6..10 {
        assert_eq!(
            g.ship_state(&moving(i, 0.5 * (i - 1) as f64), 1),
            Ok(Accepted::InLine)
        );
    }
}

#[test]
fn a_real_gap_is_taken_whole_once_the_next_state_continues_from_it() {
    let mut g = Gate::new(10.0);
    clean(&mut g, 4);
    let after = moving(4, 1.5 + 6.0);
    assert_eq!(g.ship_state(&after, 1), Ok(Accepted::Held));
    assert_eq!(
        g.ship_state(&moving(5, 8.0), 1),
        Ok(Accepted::AfterHeld(after))
    );
    assert_eq!(g.latest_ship_t(), Some(8.0));
    assert_eq!(g.ship_state.accepted, 6, "the held state is accepted too");
    assert_eq!(g.take_rejected(), 0);
    // Live, the daemon's clock ran through the gap: nothing is held.
    let mut live = Gate::new(10.0);
    clean(&mut live, 4);
    assert_eq!(
        live.ship_state_at(&after, 1, Some(7.4)),
        Ok(Accepted::InLine)
    );
    // ... but a stamp ahead of the clock is.
    assert_eq!(
        live.ship_state_at(&moving(5, 12.0), 1, Some(8.0)),
        Ok(Accepted::Held)
    );
}

#[test]
fn a_jump_that_persists_becomes_a_new_time_line() {
    let mut g = Gate::new(10.0);
    clean(&mut g, 4);
    // A GNSS reset: every position from now on 12 km off, the track otherwise the same.
    let reset = |seq: u64, t: f64| ShipState {
        x: 7.7 * t + 12.0e3,
        ..moving(seq, t)
    };
    for i in 4..4 + RESYNC_AFTER as u64 - 1 {
        let e = g.ship_state(&reset(i, 0.5 * i as f64), 1).unwrap_err();
        assert_eq!(e.reason, Reject::Implausible, "{}", e.detail);
    }
    let n = 4 + RESYNC_AFTER as u64 - 1;
    assert_eq!(
        g.ship_state(&reset(n, 0.5 * n as f64), 1),
        Ok(Accepted::Resync)
    );
    assert_eq!(
        g.ship_state(&reset(n + 1, 0.5 * (n + 1) as f64), 1),
        Ok(Accepted::InLine)
    );
    // Jumps that do not agree with one another never become one.
    let mut h = Gate::with(
        10.0,
        Plausibility {
            confirm_after: 2,
            ..Plausibility::default()
        },
    );
    clean(&mut h, 4);
    for i in 4..20u64 {
        let off = if i % 2 == 0 { 1.0e4 } else { -1.0e4 };
        let m = ShipState {
            x: 7.7 * 0.5 * i as f64 + off,
            ..moving(i, 0.5 * i as f64)
        };
        assert_eq!(h.ship_state(&m, 1).unwrap_err().reason, Reject::Implausible);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]
    /// Jumps of every kind injected into a clean track, one between each pair of genuine
    /// states: none is ever taken, the clock follows the genuine states only, and each is
    /// counted.
    #[test]
    fn injected_jumps_are_never_taken(jumps in proptest::collection::vec(
        (0usize..3, 50.0f64..1e7, any::<bool>()), 1..200)) {
        let mut g = Gate::new(10.0);
        g.ship_state(&moving(0, 0.0), 1).unwrap();
        let mut seq = 1;
        for (i, (kind, size, negative)) in jumps.iter().enumerate() {
            let t = 0.5 * (i + 1) as f64;
            let sign = if *negative { -1.0 } else { 1.0 };
            let mut bad = moving(seq, t - 0.25);
            match kind {
                0 => bad.x += sign * size,
                1 => bad.yaw += sign * (0.2 + size.log10()),
                _ => bad.t = t - 0.5 + 2.0 + (size.log10() / 7.0) * 7.9,
            }
            seq += 1;
            let v = g.ship_state(&bad, 1);
            prop_assert!(matches!(v, Err(_) | Ok(Accepted::Held)), "{kind}: {v:?}");
            prop_assert_eq!(g.latest_ship_t(), Some(t - 0.5));
            prop_assert_eq!(g.ship_state(&moving(seq, t), 1), Ok(Accepted::InLine));
            seq += 1;
            prop_assert_eq!(g.latest_ship_t(), Some(t));
        }
        let c = g.ship_state;
        prop_assert_eq!(c.accepted, jumps.len() as u64 + 1);
        prop_assert_eq!(c.rejected.iter().sum::<u64>(), jumps.len() as u64);
    }
}
