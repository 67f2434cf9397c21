//! The ship-state and wave-field messages: round trips, validation, conversions.

use super::*;
#[cfg(feature = "iceoryx2")]
use iceoryx2::prelude::*;
use proptest::prelude::*;

/// Distance in units of last place between two finite f64 of the same sign (or zeros).
fn ulps(a: f64, b: f64) -> u64 {
    if a == b {
        return 0;
    }
    let (a, b) = (a.to_bits() as i64, b.to_bits() as i64);
    a.abs_diff(b)
}

/// serde_json parses floats best-effort unless its `float_roundtrip` feature is on
/// (measured with 200 000 values per decade: about 25 % of values near 1 come back 1 ulp
/// off, up to 2 ulp near 1e±300 and 1e-10). Until Cargo.toml enables it, a text round trip
/// is checked to 2 ulp; with the feature it is exact and this can be 0.
const TEXT_ULPS: u64 = 2;

fn close_ship(a: &ShipStateJson, b: &ShipStateJson) -> bool {
    (a.version, a.seq, a.validity) == (b.version, b.seq, b.validity)
        && ulps(a.t, b.t) <= TEXT_ULPS
        && a.dofs()
            .iter()
            .zip(b.dofs())
            .all(|(x, y)| ulps(*x, y) <= TEXT_ULPS)
}

fn close_wave(a: &WaveFieldJson, b: &WaveFieldJson) -> bool {
    let opt = |x: Option<f64>, y: Option<f64>| match (x, y) {
        (Some(x), Some(y)) => ulps(x, y) <= TEXT_ULPS,
        (None, None) => true,
        _ => false,
    };
    let depth = match (a.depth, b.depth) {
        (DepthJson::Deep, DepthJson::Deep) => true,
        (DepthJson::Finite { h: x }, DepthJson::Finite { h: y }) => ulps(x, y) <= TEXT_ULPS,
        _ => false,
    };
    (a.version, a.seq, a.components.len()) == (b.version, b.seq, b.components.len())
        && depth
        && ulps(a.t, b.t) <= TEXT_ULPS
        && opt(a.hs, b.hs)
        && opt(a.tp, b.tp)
        && opt(a.heading, b.heading)
        && a.components.iter().zip(&b.components).all(|(x, y)| {
            [
                (x.amplitude, y.amplitude),
                (x.omega, y.omega),
                (x.k, y.k),
                (x.direction, y.direction),
                (x.phase, y.phase),
            ]
            .iter()
            .all(|(p, q)| ulps(*p, *q) <= TEXT_ULPS)
        })
}

fn any_finite() -> impl Strategy<Value = f64> {
    prop_oneof![
        -1e6..1e6f64,
        // Normal numbers: serde_json's best-effort parser is further off for subnormals.
        any::<f64>().prop_filter("normal", |x| x.is_normal())
    ]
}

prop_compose! {
    fn ship_state()(
        seq in any::<u64>(),
        t in 0.0..1e7f64,
        v in proptest::array::uniform13(any_finite()),
        validity in any::<u32>(),
    ) -> ShipState {
        // Within the physical bounds (`%` keeps the sign and the low mantissa bits).
        let v: [f64; 13] = std::array::from_fn(|i| v[i] % SHIP_STATE_BOUNDS[i]);
        ShipState {
            version: SHIP_STATE_VERSION, validity, seq, t,
            x: v[0], y: v[1], z: v[2], roll: v[3], pitch: v[4], yaw: v[5],
            u: v[6], v: v[7], w: v[8], p: v[9], q: v[10], r: v[11], rudder: v[12],
        }
    }
}

prop_compose! {
    fn component()(
        // Within the physical bounds: steepness a k < 0.4, 512 of them under 3 m Hs.
        amplitude in 1e-6..0.04f64, omega in 1e-2..10.0f64, k in 1e-4..10.0f64,
        direction in any_finite(), phase in any_finite(),
    ) -> WaveComponentJson {
        let (direction, phase) = (direction % MAX_DIRECTION, phase % MAX_PHASE);
        WaveComponentJson { amplitude, omega, k, direction, phase }
    }
}

prop_compose! {
    fn wave_field_json()(
        seq in any::<u64>(),
        t in 0.0..1e7f64,
        depth in prop_oneof![Just(DepthJson::Deep), (0.1..1e4f64).prop_map(|h| DepthJson::Finite { h })],
        components in proptest::collection::vec(component(), 0..=MAX_WAVE_COMPONENTS),
        hs in proptest::option::of(0.01..20.0f64),
        tp in proptest::option::of(0.5..30.0f64),
        heading in proptest::option::of(any_finite()),
    ) -> WaveFieldJson {
        let heading = heading.map(|h| h % MAX_DIRECTION);
        WaveFieldJson { version: WAVE_FIELD_VERSION, seq, t, depth, components, hs, tp, heading }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn ship_state_round_trips_through_json_twin_and_text(s in ship_state()) {
        let json = ShipStateJson::from(&s);
        prop_assert_eq!(ShipState::try_from(&json).unwrap(), s);
        let text = serde_json::to_string(&json).unwrap();
        let back: ShipStateJson = serde_json::from_str(&text).unwrap();
        prop_assert!(close_ship(&back, &json), "{:?} != {:?}", back, json);
        prop_assert!(json.validate().is_ok());
    }

    #[test]
    fn wave_field_round_trips_through_payload_and_text(w in wave_field_json()) {
        prop_assert!(w.validate().is_ok());
        let payload = WaveField::try_from(&w).unwrap();
        prop_assert_eq!(payload.count as usize, w.components.len());
        prop_assert!(payload.components[w.components.len()..].iter().all(|c| *c == WaveComponent::ZERO));
        prop_assert!(payload.validate().is_ok());
        prop_assert_eq!(&WaveFieldJson::from(&payload), &w);
        let text = serde_json::to_string(&w).unwrap();
        let back: WaveFieldJson = serde_json::from_str(&text).unwrap();
        prop_assert!(close_wave(&back, &w), "{:?} != {:?}", back, w);
    }
}

#[test]
fn payload_sizes_are_fixed() {
    // 4 + 4 + 8 + 14 × 8 bytes; 40 bytes per component; both 8-byte aligned.
    assert_eq!(std::mem::size_of::<ShipState>(), 128);
    assert_eq!(std::mem::size_of::<WaveComponent>(), 40);
    assert_eq!(
        std::mem::size_of::<WaveField>(),
        64 + 40 * MAX_WAVE_COMPONENTS
    );
    assert_eq!(std::mem::align_of::<WaveField>(), 8);
}

/// The payloads travel through real iceoryx2 shared memory (same process, both ends) and
/// come back equal; the wave field is filled in place in the loaned sample.
#[cfg(feature = "iceoryx2")]
#[test]
fn payloads_cross_iceoryx2_shared_memory() {
    // Silences the "no config file" warning unless IOX2_LOG_LEVEL says otherwise.
    set_log_level_from_env_or(LogLevel::Error);
    let node = NodeBuilder::new()
        .create::<ipc::Service>()
        .expect("iceoryx2 node");
    let prefix = format!("shipcast-msg-test-{}", std::process::id());

    let name: ServiceName = format!("{prefix}/ship_state").as_str().try_into().unwrap();
    let service = node
        .service_builder(&name)
        .publish_subscribe::<ShipState>()
        .create()
        .unwrap();
    let publisher = service.publisher_builder().create().unwrap();
    let subscriber = service.subscriber_builder().create().unwrap();
    let state = ShipState {
        seq: 9,
        t: 4.5,
        roll: 0.1,
        validity: validity::ALL,
        ..ShipState::default()
    };
    publisher.send_copy(state).unwrap();
    let got = *subscriber.receive().unwrap().expect("a ship state");
    assert_eq!(got, state);

    let name: ServiceName = format!("{prefix}/wave_field").as_str().try_into().unwrap();
    let service = node
        .service_builder(&name)
        .publish_subscribe::<WaveField>()
        .create()
        .unwrap();
    let publisher = service.publisher_builder().create().unwrap();
    let subscriber = service.subscriber_builder().create().unwrap();
    let mut json = WaveFieldJson::from(&WaveField::default());
    json.depth = DepthJson::Finite { h: 40.0 };
    json.components = (0..MAX_WAVE_COMPONENTS)
        .map(|i| WaveComponentJson {
            amplitude: 0.01,
            omega: 0.2 + 0.003 * i as f64,
            k: 0.01 + 0.001 * i as f64,
            direction: 2.0,
            phase: i as f64,
        })
        .collect();
    let mut sample = publisher.loan().unwrap();
    sample.payload_mut().fill_from(&json).unwrap();
    sample.send().unwrap();
    let received = subscriber.receive().unwrap().expect("a wave field");
    assert_eq!(received.validate(), Ok(()));
    assert_eq!(WaveFieldJson::from(&*received), json);
}

#[cfg(feature = "iceoryx2")]
#[test]
fn type_names_are_versioned() {
    // SAFETY-free: type_name() is unsafe only because implementers must keep it unique.
    // SAFETY: type_name() is unsafe only because implementers must keep it unique.
    let names = unsafe {
        [
            <ShipState as ZeroCopySend>::type_name(),
            <WaveField as ZeroCopySend>::type_name(),
        ]
    };
    assert_eq!(names, ["shipcast::ShipState.v1", "shipcast::WaveField.v1"]);
    assert_eq!(names[0].replace("::", "."), SHIP_STATE_SCHEMA_NAME);
    assert_eq!(names[1].replace("::", "."), WAVE_FIELD_SCHEMA_NAME);
}

#[test]
fn display_nan_convention_maps_to_absent_json() {
    let payload = WaveField::default();
    let json = WaveFieldJson::from(&payload);
    assert_eq!((json.hs, json.tp, json.heading), (None, None, None));
    let text = serde_json::to_string(&json).unwrap();
    assert!(!text.contains("hs"), "{text}");
    let back = WaveField::try_from(&json).unwrap();
    assert!(back.hs.is_nan() && back.tp.is_nan() && back.heading.is_nan());
}

#[test]
fn too_many_components_and_unknown_version_fail_to_convert() {
    let c = WaveComponentJson {
        amplitude: 1.0,
        omega: 1.0,
        k: 0.1,
        direction: 0.0,
        phase: 0.0,
    };
    let mut w = WaveFieldJson::from(&WaveField::default());
    w.components = vec![c; MAX_WAVE_COMPONENTS + 1];
    assert_eq!(
        WaveField::try_from(&w).unwrap_err().to_string(),
        "wave_field has 513 components, a payload holds at most 512"
    );
    assert_eq!(
        w.validate().unwrap_err().to_string(),
        "513 components exceed the maximum of 512"
    );
    w.components.truncate(3);
    w.version = 7;
    assert!(matches!(
        WaveField::try_from(&w),
        Err(ConversionError::UnknownVersion { found: 7, .. })
    ));
    let mut s = ShipStateJson::from(ShipState::default());
    s.version = 2;
    assert_eq!(
        ShipState::try_from(&s).unwrap_err().to_string(),
        "ship_state version 2 is not supported (this build knows version 1)"
    );
    assert_eq!(
        s.validate().unwrap_err().to_string(),
        "version 2 is not supported (this build reads version 1)"
    );
}

#[test]
fn ship_state_validation_names_the_field() {
    let mut s = ShipStateJson::from(ShipState::default());
    assert_eq!(s.validate(), Ok(()));
    s.roll = f64::NAN;
    assert_eq!(s.validate().unwrap_err().to_string(), "roll is NaN");
    s.roll = 0.0;
    s.rudder = f64::NEG_INFINITY;
    assert_eq!(s.validate().unwrap_err().to_string(), "rudder is -inf");
    s.rudder = 0.0;
    s.t = -0.5;
    assert_eq!(
        s.validate().unwrap_err().to_string(),
        "t = -0.5 s is negative"
    );
}

#[test]
fn json_null_reads_as_nan_and_is_rejected_by_name() {
    // serde_json writes NaN as null; a reader must say which field, not "invalid type".
    let mut s = ShipStateJson::from(ShipState::default());
    s.pitch = f64::NAN;
    let text = serde_json::to_string(&s).unwrap();
    assert!(text.contains("\"pitch\":null"), "{text}");
    let back: ShipStateJson = serde_json::from_str(&text).unwrap();
    assert_eq!(back.validate().unwrap_err().to_string(), "pitch is NaN");
}

#[test]
fn wave_field_validation_names_the_component() {
    let good = WaveComponentJson {
        amplitude: 1.0,
        omega: 0.6,
        k: 0.6 * 0.6 / 9.81,
        direction: 0.3,
        phase: 1.0,
    };
    let mut w = WaveFieldJson::from(&WaveField::default());
    w.components = vec![good; 5];
    assert_eq!(w.validate(), Ok(()));
    w.components[3].omega = -1.0;
    assert_eq!(
        w.validate().unwrap_err().to_string(),
        "components[3].omega = -1 is not positive"
    );
    w.components[3].omega = 0.6;
    w.components[4].phase = f64::INFINITY;
    assert_eq!(
        w.validate().unwrap_err().to_string(),
        "components[4].phase is inf"
    );
    w.components[4].phase = 0.0;
    w.depth = DepthJson::Finite { h: 0.0 };
    assert_eq!(
        w.validate().unwrap_err().to_string(),
        "depth.h = 0 is not positive"
    );
    w.depth = DepthJson::Deep;
    w.hs = Some(-2.0);
    assert_eq!(
        w.validate().unwrap_err().to_string(),
        "hs = -2 is not positive"
    );
}

#[test]
fn payload_validate_catches_a_corrupt_header() {
    let mut p = WaveField {
        count: 600,
        ..WaveField::default()
    };
    assert!(matches!(
        p.validate(),
        Err(ValidationError::TooManyComponents { count: 600, .. })
    ));
    assert_eq!(p.components().len(), MAX_WAVE_COMPONENTS);
    p.count = 0;
    p.depth_kind = 9;
    assert_eq!(p.validate(), Err(ValidationError::UnknownDepthKind(9)));
}

/// Every schema property carries a description with a unit in brackets, and the schema's
/// properties are exactly the fields the twin serialises (schema and struct cannot drift).
#[test]
fn schemas_describe_every_field_with_a_unit() {
    fn check_described(v: &serde_json::Value, path: &str) {
        if let Some(props) = v.get("properties").and_then(|p| p.as_object()) {
            for (name, p) in props {
                let d = p.get("description").and_then(|d| d.as_str()).unwrap_or("");
                assert!(
                    d.contains('(') && d.contains(')'),
                    "{path}.{name}: description without a unit: {d:?}"
                );
                check_described(p, &format!("{path}.{name}"));
            }
        }
        for key in ["items", "oneOf"] {
            match v.get(key) {
                Some(serde_json::Value::Array(a)) => {
                    a.iter().for_each(|x| check_described(x, path))
                }
                Some(x) => check_described(x, path),
                None => {}
            }
        }
    }
    let keys = |v: &serde_json::Value| {
        let mut k: Vec<String> = v.as_object().unwrap().keys().cloned().collect();
        k.sort();
        k
    };
    let ship: serde_json::Value = serde_json::from_str(SHIP_STATE_SCHEMA).unwrap();
    let wave: serde_json::Value = serde_json::from_str(WAVE_FIELD_SCHEMA).unwrap();
    check_described(&ship, "ship_state");
    check_described(&wave, "wave_field");
    assert_eq!(ship["title"], SHIP_STATE_SCHEMA_NAME);
    assert_eq!(wave["title"], WAVE_FIELD_SCHEMA_NAME);
    assert_eq!(ship["properties"]["version"]["const"], SHIP_STATE_VERSION);
    assert_eq!(wave["properties"]["version"]["const"], WAVE_FIELD_VERSION);
    assert_eq!(
        wave["properties"]["components"]["maxItems"],
        MAX_WAVE_COMPONENTS
    );

    let s = serde_json::to_value(ShipStateJson::from(ShipState::default())).unwrap();
    assert_eq!(keys(&ship["properties"]), keys(&s));
    let mut required: Vec<String> = serde_json::from_value(ship["required"].clone()).unwrap();
    required.sort();
    assert_eq!(required, keys(&s));

    let mut w = WaveFieldJson::from(&WaveField::default());
    (w.hs, w.tp, w.heading) = (Some(1.0), Some(8.0), Some(0.0));
    w.components.push(WaveComponentJson {
        amplitude: 1.0,
        omega: 1.0,
        k: 0.1,
        direction: 0.0,
        phase: 0.0,
    });
    let wv = serde_json::to_value(&w).unwrap();
    assert_eq!(keys(&wave["properties"]), keys(&wv));
    assert_eq!(
        keys(&wave["properties"]["components"]["items"]["properties"]),
        keys(&wv["components"][0])
    );
}

#[test]
fn every_quality_flag_has_words_for_the_crew_in_the_same_order() {
    assert_eq!(quality::WORDS.len(), quality::NAMES.len());
    for ((bit, name), (wbit, words)) in quality::NAMES.iter().zip(quality::WORDS.iter()) {
        assert_eq!(bit, wbit, "{name}: WORDS out of NAMES' order");
        assert!(words.len() > 10, "{name}: {words:?} says too little");
        assert_eq!(quality::words(*bit), Some(*words));
    }
    assert_eq!(quality::words(1 << 31), None);
}
