//! The project's strictness: the schema files under the jsonschema crate, real messages valid
//! and bad ones not.

use super::*;

/// Draft 2020-12's meta-schema with `unevaluatedProperties: false`. Its `$dynamicAnchor` makes
/// every subschema strict too (a property's, `items`, `if`/`then`/`else`, `not`), so a keyword
/// the draft does not define, which any validator skips without a word, is refused wherever it
/// stands; as is a keyword's value of the wrong kind (`"minimum": "0"`).
fn strict_meta_schema() -> jsonschema::Validator {
    jsonschema::validator_for(&json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "$id": "https://shipcast.invalid/meta/strict-2020-12",
        "$dynamicAnchor": "meta",
        "$ref": "https://json-schema.org/draft/2020-12/schema",
        "unevaluatedProperties": false
    }))
    .unwrap()
}

/// What the strict meta-schema says of a schema (nothing: it is strict draft 2020-12).
fn meta_errors(schema: &Value) -> Vec<String> {
    strict_meta_schema()
        .iter_errors(schema)
        .map(|e| format!("{}: {e}", e.instance_path()))
        .collect()
}

/// The errors of `v` under `schema` (its `$schema`, draft 2020-12), each with its JSON pointer;
/// the schema must first pass the strict meta-schema.
fn errors_of(schema: &str, v: &Value) -> Vec<String> {
    let s: Value = serde_json::from_str(schema).unwrap();
    let meta = meta_errors(&s);
    assert!(meta.is_empty(), "not a strict 2020-12 schema: {meta:#?}");
    jsonschema::validator_for(&s)
        .unwrap_or_else(|e| panic!("{e}"))
        .iter_errors(v)
        .map(|e| format!("{}: {e}", e.instance_path()))
        .collect()
}

/// Every schema is strict draft 2020-12, and a misspelt or ill-typed keyword anywhere in one is
/// refused.
#[test]
fn negative_control_the_schemas_are_strict_and_a_stray_keyword_is_refused() {
    for (topic, _, schema) in channels() {
        let s: Value = serde_json::from_str(schema).unwrap();
        assert_eq!(meta_errors(&s), Vec::<String>::new(), "{topic}");
    }
    let f: Value = serde_json::from_str(msg::FORECAST_SCHEMA).unwrap();
    let dof = "/properties/dofs/items/properties/nowcast_std";
    assert!(f.pointer(dof).is_some());
    for (at, key, value) in [
        ("", "requierd", json!(["seq"])),
        (dof, "minimun", json!(0)),
        (dof, "minimum", json!("0")),
        ("/properties/quality/items", "enumm", json!(["ok"])),
    ] {
        let mut bad = f.clone();
        bad.pointer_mut(at)
            .unwrap()
            .as_object_mut()
            .unwrap()
            .insert(key.to_owned(), value);
        // A failing subschema keeps no annotations, so the nodes above the stray keyword are
        // listed as well; the error that names it is the one at (or below) its place.
        let e = meta_errors(&bad);
        assert!(
            e.iter().any(|e| e.starts_with(at) && e.contains(key)),
            "{at}: {key} passes: {e:#?}"
        );
    }
}

fn forecast(outputs: u32) -> msg::ForecastJson {
    let mut f = msg::Forecast {
        seq: 7,
        t: 12.5,
        dt: 0.5,
        horizon: 4,
        members: 8,
        outputs,
        quality: quality::NAMES.iter().fold(0, |a, (b, _)| a | b),
        model_id: [0xab; 16],
        ..Default::default()
    };
    for d in 0..msg::FORECAST_DOFS {
        f.nowcast_mean[d] = 0.1 * d as f64 - 0.2;
        f.nowcast_std[d] = 0.01;
        for h in 0..4 {
            f.mean[d][h] = -0.3 + 0.05 * h as f64;
            f.std[d][h] = 0.02;
        }
    }
    msg::ForecastJson::from(&f)
}

/// Answers of two operations over 5 samples (window 2), as the daemon's step writes them.
fn operability() -> msg::OperabilityJson {
    let mut o = msg::Operability {
        seq: 7,
        t: 12.5,
        dt: 0.5,
        samples: 5,
        members: 4,
        operations: 2,
        quality: quality::WARMING_UP,
        model_id: [0xab; 16],
        ..Default::default()
    };
    for (i, s) in o.slots[..2].iter_mut().enumerate() {
        msg::put_name(&mut s.name, ["crane_lift", "helicopter_landing"][i]);
        msg::put_name(&mut s.point, ["crane_tip", "helideck"][i]);
        s.offset = [-55.0, 0.0, 4.5];
        (s.window_s, s.window, s.starts) = (1.0, 2, 3);
        s.probability_required = 0.75;
        s.quiet[..3].copy_from_slice(&[0.5, 0.75, 1.0]);
        s.quiet_now = 0.5;
        s.limits = 2;
        s.limit_quantity[..2].copy_from_slice(&[4, 1]);
        s.limit_measure[..2].copy_from_slice(&[msg::MEASURE_RMS, msg::MEASURE_AMPLITUDE]);
        s.limit_value[..2].copy_from_slice(&[2.5, 1.0]);
        s.exceed[1][..5].copy_from_slice(&[0.5, 0.25, 0.0, 0.0, 0.0]);
        for k in 0..msg::POINT_QUANTITIES {
            for j in 0..5 {
                s.motion_mean[k][j] = 0.25 * j as f32 - 0.5;
                s.motion_std[k][j] = 0.125;
            }
        }
    }
    let s = &mut o.slots[1];
    s.has_next = 1;
    (s.next_start, s.next_end, s.next_probability) = (13.0, 14.5, 0.75);
    msg::OperabilityJson::from(&o)
}

#[test]
fn real_forecast_messages_are_valid_and_bad_ones_are_not() {
    // Forecast: both output sets, every quality flag (the schema's enum is the flags' names).
    for outputs in [msg::OUTPUTS_COURSE_KEEPING, msg::OUTPUTS_TURNING] {
        let f = forecast(outputs);
        f.validate().unwrap();
        let v = serde_json::to_value(&f).unwrap();
        assert_eq!(errors_of(msg::FORECAST_SCHEMA, &v), Vec::<String>::new());
        assert_eq!(v["quality"].as_array().unwrap().len(), quality::NAMES.len());
    }
    let mut bad = serde_json::to_value(forecast(0)).unwrap();
    bad["outputs"] = json!("sideways");
    bad["quality"] = json!(["on_fire"]);
    bad["dofs"][0]["name"] = json!("surge");
    bad["dofs"][1]["nowcast_std"] = json!(-1.0);
    bad["model_id"] = json!("ABC");
    let e = errors_of(msg::FORECAST_SCHEMA, &bad);
    assert_eq!(e.len(), 5, "{e:#?}");
}

#[test]
fn real_status_messages_are_valid_and_bad_ones_are_not() {
    // Status: unknown ages are absent (not null), known ones a number; still every counter.
    let unknown = msg::StatusJson::from(&msg::Status::default());
    let v = serde_json::to_value(&unknown).unwrap();
    assert!(v.get("ship_state_age").is_none() && v.get("wave_field_age").is_none());
    assert_eq!(errors_of(msg::STATUS_SCHEMA, &v), Vec::<String>::new());
    let known = msg::Status {
        ship_state_age: 0.25,
        wave_field_age: 3.0,
        quality: quality::DEGRADED,
        recorder: msg::RECORDER_FAILED,
        ..Default::default()
    };
    let v = serde_json::to_value(msg::StatusJson::from(&known)).unwrap();
    assert_eq!(v["ship_state_age"], 0.25);
    assert_eq!(errors_of(msg::STATUS_SCHEMA, &v), Vec::<String>::new());
    // A recording made before (null ages) still reads, as unknown.
    let mut old = v.clone();
    old["ship_state_age"] = Value::Null;
    let back: msg::StatusJson = serde_json::from_value(old.clone()).unwrap();
    assert_eq!(back.ship_state_age, None);
    assert!(
        !errors_of(msg::STATUS_SCHEMA, &old).is_empty(),
        "null is no number"
    );
    let mut bad = v.clone();
    bad["recorder"] = json!("maybe");
    bad["ship_state_rejected"]["not_finite"] = json!(-1);
    bad["wave_record_rejected"]["made_up"] = json!(1);
    bad.as_object_mut().unwrap().remove("ticks");
    assert_eq!(errors_of(msg::STATUS_SCHEMA, &bad).len(), 4);
}

#[test]
fn real_wave_field_messages_are_valid_and_bad_ones_are_not() {
    // Wave field: deep or finite depth; h exactly when finite, within its bounds.
    let mut w = msg::WaveFieldJson::from(&msg::WaveField::default());
    w.components.push(msg::WaveComponentJson {
        amplitude: 1.0,
        omega: 0.6,
        k: 0.0367,
        direction: 0.5,
        phase: 1.0,
    });
    for depth in [msg::DepthJson::Deep, msg::DepthJson::Finite { h: 40.0 }] {
        w.depth = depth;
        w.validate().unwrap();
        let v = serde_json::to_value(&w).unwrap();
        assert_eq!(errors_of(msg::WAVE_FIELD_SCHEMA, &v), Vec::<String>::new());
    }
    let v = serde_json::to_value(&w).unwrap();
    for (depth, why) in [
        (json!({"kind": "deep", "h": 40.0}), "deep with h"),
        (json!({"kind": "finite"}), "finite without h"),
        (json!({"kind": "finite", "h": 0.0}), "h not positive"),
        (json!({"kind": "finite", "h": 20000.0}), "h too deep"),
        (json!({"kind": "shallow", "h": 4.0}), "unknown kind"),
        (json!({"h": 4.0}), "no kind"),
    ] {
        let mut bad = v.clone();
        bad["depth"] = depth.clone();
        assert!(
            !errors_of(msg::WAVE_FIELD_SCHEMA, &bad).is_empty(),
            "{why}: {depth}"
        );
        // The twin's serde tag refuses the same shapes (a bound is its validate()'s; serde
        // ignores an h next to "deep", which the schema refuses).
        if ["finite without h", "unknown kind", "no kind"].contains(&why) {
            assert!(
                serde_json::from_value::<msg::WaveFieldJson>(bad).is_err(),
                "{why}"
            );
        }
    }
}

#[test]
fn real_operability_messages_are_valid_and_bad_ones_are_not() {
    // Operability: real answers (with and without a next window) are valid and have no null;
    // a probability above 1, an unknown quantity, a missing series and a null are not.
    let o = operability();
    o.validate().unwrap();
    let v = serde_json::to_value(&o).unwrap();
    assert_eq!(errors_of(msg::OPERABILITY_SCHEMA, &v), Vec::<String>::new());
    assert!(!v.to_string().contains("null"));
    assert!(v["operations"][0].get("next_window").is_none());
    assert!(v["operations"][1].get("next_window").is_some());
    let mut bad = v.clone();
    bad["operations"][0]["quiet"][0] = json!(1.5);
    bad["operations"][0]["limits"][0]["quantity"] = json!("heave_rate");
    bad["operations"][1]["motion"][0]["std"][1] = json!(-0.5);
    bad["operations"][1]["next_window"]["probability"] = Value::Null;
    bad["operations"][1]
        .as_object_mut()
        .unwrap()
        .remove("quiet");
    assert_eq!(
        errors_of(msg::OPERABILITY_SCHEMA, &bad).len(),
        5,
        "{:#?}",
        errors_of(msg::OPERABILITY_SCHEMA, &bad)
    );
}

#[test]
fn real_wave_scan_messages_are_valid_and_bad_ones_are_not() {
    // Wave scan: a real sweep's messages (shadowed cells listed, not null) are valid; a
    // NaN-free JSON cannot carry a shadowed null, and bounds hold.
    let field = shipcast::waves::realise(
        &shipcast::waves::SeaConfig::new(
            shipcast::waves::Spectrum::Bretschneider { hs: 7.5, tp: 15.0 },
            135.0,
        ),
        0.0,
        3,
    )
    .unwrap();
    let radar = shipcast::waves::radar::RadarConfig {
        range_max_m: 900.0,
        azimuth_step_deg: 5.0,
        ..Default::default()
    };
    let sweep = shipcast::waves::radar::sweep(
        &field,
        &radar,
        shipcast::waves::radar::straight_track(0.0, 0.0, 10.0, 0.0, 0.0),
        2.0,
    )
    .unwrap();
    let scans = shipcast::waves::wire::scan_messages(&sweep, 0, 0).unwrap();
    for m in &scans {
        m.validate().unwrap();
        let v = serde_json::to_value(m).unwrap();
        assert_eq!(errors_of(msg::WAVE_SCAN_SCHEMA, &v), Vec::<String>::new());
        assert!(!v.to_string().contains("null"));
    }
    assert!(
        scans
            .iter()
            .any(|m| m.rays.iter().any(|r| !r.shadowed.is_empty()))
    );
    let mut bad = serde_json::to_value(&scans[0]).unwrap();
    bad["kind"] = json!("sonar");
    bad["rays"][0]["values"][3] = Value::Null;
    bad["rays"][1]["shadowed"] = json!([-1]);
    bad["height_m"] = json!(0.0);
    assert_eq!(
        errors_of(msg::WAVE_SCAN_SCHEMA, &bad).len(),
        4,
        "{:#?}",
        errors_of(msg::WAVE_SCAN_SCHEMA, &bad)
    );
}

#[test]
fn real_band_messages_are_valid_and_bad_ones_are_not() {
    // Band: a real one (30 s of past, the forecast ahead) is valid and has no null.
    let f = forecast(0);
    let past: std::collections::VecDeque<(f64, [f64; 3])> = (0..60)
        .map(|i| (f.t - 30.0 + 0.5 * i as f64, [0.1, 0.02, -0.01]))
        .collect();
    let b = display::band(&f, &past);
    let v = serde_json::to_value(&b).unwrap();
    assert_eq!(errors_of(display::BAND_SCHEMA, &v), Vec::<String>::new());
    assert!(!v.to_string().contains("null"));
    assert_eq!(b.dofs[0].points.len(), b.lead_s.len());
    let mut bad = v.clone();
    bad["dofs"][0]["points"][0] = json!({});
    bad["dofs"][0]["points"][62] = json!({"mean": 1.0});
    bad["dofs"][1]["points"][0]["realised"] = Value::Null;
    // {} has no property; a mean without its lower and upper; null is no number.
    assert_eq!(errors_of(display::BAND_SCHEMA, &bad).len(), 4);
}

/// The schemas' tags are the code's: quality flags, DoF names and units, depth kinds.
#[test]
fn the_schemas_enums_are_the_codes_names() {
    let names: Vec<Value> = quality::NAMES.iter().map(|(_, n)| json!(n)).collect();
    let f: Value = serde_json::from_str(msg::FORECAST_SCHEMA).unwrap();
    let s: Value = serde_json::from_str(msg::STATUS_SCHEMA).unwrap();
    assert_eq!(f["properties"]["quality"]["items"]["enum"], json!(names));
    assert_eq!(s["properties"]["quality"]["items"]["enum"], json!(names));
    let dof = &f["properties"]["dofs"]["items"]["properties"];
    for outputs in [msg::OUTPUTS_COURSE_KEEPING, msg::OUTPUTS_TURNING] {
        for (n, u) in msg::dof_names(outputs).iter().zip(msg::dof_units(outputs)) {
            assert!(dof["name"]["enum"].as_array().unwrap().contains(&json!(n)));
            assert!(dof["unit"]["enum"].as_array().unwrap().contains(&json!(u)));
        }
    }
    let outputs = f["properties"]["outputs"]["enum"].as_array().unwrap();
    assert_eq!(outputs, &[json!("course_keeping"), json!("turning")]);
    // Operability: quantities, their units and the measures are the code's.
    let o: Value = serde_json::from_str(msg::OPERABILITY_SCHEMA).unwrap();
    let op = &o["properties"]["operations"]["items"]["properties"];
    let limit = &op["limits"]["items"]["properties"];
    let names: Vec<Value> = msg::QUANTITIES.iter().map(|(n, _)| json!(n)).collect();
    assert_eq!(limit["quantity"]["enum"], json!(names));
    let measures: Vec<Value> = msg::MEASURES.iter().map(|m| json!(m)).collect();
    assert_eq!(limit["measure"]["enum"], json!(measures));
    for (_, u) in msg::QUANTITIES {
        assert!(
            limit["unit"]["enum"]
                .as_array()
                .unwrap()
                .contains(&json!(u))
        );
    }
    let motion = &op["motion"]["items"]["properties"];
    assert_eq!(
        motion["quantity"]["enum"],
        json!(names[..msg::POINT_QUANTITIES])
    );
    assert_eq!(
        o["properties"]["quality"]["items"],
        f["properties"]["quality"]["items"]
    );
    // The three per-reason rejection tables are one table, with every reason.
    let table = &s["properties"]["ship_state_rejected"];
    let keys: Vec<&String> = table["properties"].as_object().unwrap().keys().collect();
    assert_eq!(keys.len(), msg::REJECT_REASONS.len());
    for r in msg::REJECT_REASONS {
        assert!(table["properties"].get(r).is_some(), "{r}");
    }
    for other in ["wave_field_rejected", "wave_record_rejected"] {
        assert_eq!(
            s["properties"][other]["properties"], table["properties"],
            "{other}"
        );
    }
}
