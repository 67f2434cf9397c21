//! Every JSON Schema the project writes opens in the Foxglove-family viewers, and is still
//! strict enough for the project's own validation.
//!
//! # The viewers' rules, and where they come from
//!
//! A viewer reads a channel with `schemaEncoding = "jsonschema"` and `messageEncoding = "json"`
//! through `parseChannel` → `parseJsonSchema`; a schema that throws there makes the channel
//! unreadable ("Error in topic …"). Source read for these rules:
//!
//! - Lichtblick 1.28.1, github.com/lichtblick-suite/lichtblick at commit
//!   `66adecb99ca4363b1028c750919c9046609f5c85` (2026-08-07):
//!   `packages/mcap-support/src/parseJsonSchema.ts` and `packages/mcap-support/src/parseChannel.ts`.
//! - Foxglove Studio 1.86.0-dev, the last open-source Foxglove Studio (the commit Lichtblick
//!   forked from, tag `1.86.0-fork-dev`, `59896a4f9bdc4b60a906fbc2153c328c38ec55ae`, in the
//!   same repository): the same `parseJsonSchema.ts`, line for line but for one import.
//!
//! The rules ([`parse_json_schema`] is a port of that function, same order, same errors):
//!
//! 1. The schema text is a JSON object (`parseChannel.ts`: `typeof schema !== "object"`
//!    throws), sent with schema encoding `jsonschema` and message encoding `json`.
//! 2. The root, and every nested object schema (a property or an array's `items`), has
//!    `"type": "object"` (exactly the string: a type array such as `["object", "null"]`
//!    throws). Its fields are its `properties` (missing = none).
//! 3. A property with a `oneOf` array: every alternative has a numeric `const` (read as a
//!    `uint32` enum); any other `oneOf` (e.g. of objects) throws.
//! 4. Otherwise the property's `type` is one of the strings `boolean`, `string`, `number`,
//!    `integer`, `object` (rule 2, recursively) or `array`. Anything else throws: `"null"`, a
//!    type array (`["number", "null"]`), no `type` at all (a bare `enum`, a `$ref`, a `const`
//!    without `type`, `anyOf`/`allOf`). The parser never follows `$ref`.
//! 5. A `string` has no `contentEncoding`, or `"base64"` (read as bytes); any other throws.
//! 6. An `array` has an `items` object (missing items: a TypeError) whose `type` is `boolean`,
//!    `string` (without `contentEncoding`), `number`, `integer` or `object` (rule 2). Any
//!    other throws: arrays of arrays, `["number", "null"]` items, items without `type`.
//! 7. Keywords the parser does not read are ignored: `enum` next to a `type`, bounds,
//!    `required`, `additionalProperties`, `pattern`, and `if`/`then`/`else`, `not`,
//!    `dependentRequired` on an object schema (not on a property in place of its `type`). So
//!    the project keeps its strictness in those.
//!
//! The port was checked against the real function: `scripts/viewer/parse-schemas.mjs` (out of
//! CI) bundles Lichtblick's `parseJsonSchema.ts` and runs it on schema files. On the schemas
//! before issue 19 it threw exactly the messages [`negative_control_the_port_refuses_what_the_viewers_refuse`]
//! expects ("Unsupported type undefined for outputs", "… for dofs.name", "Unsupported type
//! ["number","null"] for ship_state_age", "Unsupported type for depth: oneOf
//! alternatives must have number values"); on these it accepts all six. The app itself, built
//! from that source, showed the same alerts on the committed `replay/` files (`docs/viewer/`).
//!
//! The layout's message paths (`deploy/foxglove-layout.json`) must then resolve in the datatypes
//! the parser derives, to a number where a Plot panel plots them.
//!
//! The project's strictness is held by the `jsonschema` crate (draft 2020-12, the schemas'
//! `$schema`): real messages of each channel are valid, and bad ones are not. Each schema first
//! passes a strict meta-schema ([`strict_meta_schema`]) that refuses a keyword the draft does
//! not define, which a validator would silently skip.

use std::collections::BTreeMap;

use serde_json::{Map, Value, json};
use shipcast::daemon::display;
use shipcast::msg::{self, quality};
use shipcast::voyage;

// ---------------------------------------------------------------------------------------------
// The viewers' parser, ported from parseJsonSchema.ts.

/// One field of a datatype, as parseJsonSchema.ts makes it (`MessageDefinitionField`).
#[derive(Debug, Clone, PartialEq)]
struct Field {
    name: String,
    /// `bool`, `string`, `uint8` (base64), `float64`, `int32`, `uint32` or a nested type name.
    ty: String,
    is_array: bool,
    is_complex: bool,
}

type Datatypes = BTreeMap<String, Vec<Field>>;

/// `JSON.stringify` of an optional value, as the TypeScript error messages print it.
fn js(v: Option<&Value>) -> String {
    v.map_or("undefined".to_owned(), Value::to_string)
}

/// `parseJsonSchema(rootJsonSchema, rootTypeName)`: the datatypes, or the error it throws.
fn parse_json_schema(root: &Value, root_type_name: &str) -> Result<Datatypes, String> {
    let mut datatypes = Datatypes::new();
    add_fields_recursive(root, root_type_name, &[], &mut datatypes)?;
    Ok(datatypes)
}

fn add_fields_recursive(
    schema: &Value,
    type_name: &str,
    key_path: &[String],
    datatypes: &mut Datatypes,
) -> Result<(), String> {
    let mut fields = Vec::new();
    if schema.get("type") != Some(&json!("object")) {
        return Err(format!(
            "Expected \"type\": \"object\" for schema {type_name}, got {}",
            js(schema.get("type"))
        ));
    }
    let empty = Map::new();
    let properties = schema
        .get("properties")
        .and_then(Value::as_object)
        .unwrap_or(&empty);
    for (field_name, field_schema) in properties {
        let path = || {
            let mut p = key_path.to_vec();
            p.push(field_name.clone());
            p
        };
        let dotted = || path().join(".");
        let field = |ty: &str, is_array: bool, is_complex: bool| Field {
            name: field_name.clone(),
            ty: ty.to_owned(),
            is_array,
            is_complex,
        };
        if let Some(Value::Array(alternatives)) = field_schema.get("oneOf") {
            if alternatives
                .iter()
                .all(|a| a.get("const").is_some_and(Value::is_number))
            {
                for a in alternatives {
                    let title = a.get("title").and_then(Value::as_str).unwrap_or("");
                    fields.push(Field {
                        name: title.to_owned(),
                        ty: "uint32".to_owned(),
                        is_array: false,
                        is_complex: false,
                    });
                }
                fields.push(field("uint32", false, false));
                continue;
            }
            return Err(format!(
                "Unsupported type for {}: oneOf alternatives must have number values",
                dotted()
            ));
        }
        let unsigned = |s: &Value| {
            s.get("minimum")
                .and_then(Value::as_f64)
                .is_some_and(|m| m >= 0.0)
                || s.get("exclusiveMinimum")
                    .and_then(Value::as_f64)
                    .is_some_and(|m| m >= 0.0)
        };
        match field_schema.get("type").and_then(Value::as_str) {
            Some("boolean") => fields.push(field("bool", false, false)),
            Some("string") => match field_schema.get("contentEncoding") {
                None => fields.push(field("string", false, false)),
                Some(e) if e == "base64" => fields.push(field("uint8", true, false)),
                Some(e) => {
                    return Err(format!("Unsupported contentEncoding {e} in {}", dotted()));
                }
            },
            Some("number") => fields.push(field("float64", false, false)),
            Some("integer") => {
                let ty = if unsigned(field_schema) {
                    "uint32"
                } else {
                    "int32"
                };
                fields.push(field(ty, false, false));
            }
            Some("object") => {
                let nested = format!("{type_name}.{field_name}");
                add_fields_recursive(field_schema, &nested, &path(), datatypes)?;
                fields.push(field(&nested, false, true));
            }
            Some("array") => {
                // `fieldSchema.items.type` with no items: "Cannot read properties of undefined".
                let Some(items) = field_schema.get("items").filter(|i| !i.is_null()) else {
                    return Err(format!(
                        "TypeError: {}: an array schema without items",
                        dotted()
                    ));
                };
                match items.get("type").and_then(Value::as_str) {
                    Some("boolean") => fields.push(field("bool", true, false)),
                    Some("string") => {
                        if let Some(e) = items.get("contentEncoding") {
                            return Err(format!(
                                "Unsupported contentEncoding {e} for array item {}",
                                dotted()
                            ));
                        }
                        fields.push(field("string", true, false));
                    }
                    Some("number") => fields.push(field("float64", true, false)),
                    Some("integer") => {
                        let ty = if unsigned(items) { "uint32" } else { "int32" };
                        fields.push(field(ty, true, false));
                    }
                    Some("object") => {
                        let nested = format!("{type_name}.{field_name}");
                        add_fields_recursive(items, &nested, &path(), datatypes)?;
                        fields.push(field(&nested, true, true));
                    }
                    _ => {
                        return Err(format!(
                            "Unsupported type {} for array item {}",
                            js(items.get("type")),
                            dotted()
                        ));
                    }
                }
            }
            _ => {
                return Err(format!(
                    "Unsupported type {} for {}",
                    js(field_schema.get("type")),
                    dotted()
                ));
            }
        }
    }
    datatypes.insert(type_name.to_owned(), fields);
    Ok(())
}

/// `parseChannel` for a JSON channel: the encodings, the schema text, then the parser.
fn parse_channel(
    message_encoding: &str,
    schema_encoding: &str,
    name: &str,
    data: &str,
) -> Result<Datatypes, String> {
    if message_encoding != "json" {
        return Err(format!("message encoding {message_encoding} is not json"));
    }
    if schema_encoding != "jsonschema" {
        return Err(format!(
            "Message encoding json with schema encoding '{schema_encoding}' is not supported"
        ));
    }
    let schema: Value = serde_json::from_str(data).map_err(|e| format!("JSON.parse: {e}"))?;
    if !schema.is_object() {
        return Err("Invalid schema, expected JSON object".to_owned());
    }
    parse_json_schema(&schema, name)
}

/// Every channel the project writes: the recorded ones (as the recorder and the live view both
/// advertise them) and the live view's `/forecast_band`.
fn channels() -> Vec<(&'static str, &'static str, &'static str)> {
    let mut c: Vec<_> = voyage::CHANNELS
        .iter()
        .chain(voyage::OPTIONAL_CHANNELS.iter())
        .map(|s| (s.topic, s.schema_name, s.schema))
        .collect();
    c.push((
        display::BAND_TOPIC,
        display::BAND_SCHEMA_NAME,
        display::BAND_SCHEMA,
    ));
    c
}

#[test]
fn every_channel_the_project_writes_parses_in_the_viewers() {
    let c = channels();
    assert_eq!(
        c.len(),
        8,
        "ship state, wave field, forecast, status, operability, wave record, wave scan, band"
    );
    for (topic, name, schema) in c {
        let types = parse_channel(
            voyage::MESSAGE_ENCODING,
            voyage::SCHEMA_ENCODING,
            name,
            schema,
        )
        .unwrap_or_else(|e| panic!("{topic} ({name}): a viewer refuses its schema: {e}"));
        let v: Value = serde_json::from_str(schema).unwrap();
        // Every property became a field: nothing was dropped on the way.
        assert_eq!(
            types[name].len(),
            v["properties"].as_object().unwrap().len(),
            "{topic}"
        );
        assert_eq!(v["title"], name, "{topic}: title is the schema name");
        assert!(
            !schema.contains("$ref") && !schema.contains("$defs"),
            "{topic}: the viewers follow no $ref"
        );
    }
}

/// The port refuses what the viewers refuse (the cases of parseJsonSchema.test.ts and the four
/// schemas issue 19 found refused), naming the field, and accepts what they accept.
#[test]
fn negative_control_the_port_refuses_what_the_viewers_refuse() {
    let refused = |schema: Value, want: &str| {
        let e = parse_json_schema(&schema, "X").expect_err(&schema.to_string());
        assert!(e.contains(want), "{schema}: {e:?} does not say {want:?}");
    };
    // parseJsonSchema.test.ts, "rejects invalid schema".
    refused(json!({}), "Expected \"type\": \"object\"");
    refused(json!({"type": 3}), "Expected \"type\": \"object\"");
    refused(json!({"type": "string"}), "Expected \"type\": \"object\"");
    refused(
        json!({"type": "object", "properties": {"x": {"type": "null"}}}),
        "Unsupported type \"null\" for x",
    );
    refused(
        json!({"type": "object", "properties": {"x": {"type": "string", "contentEncoding": "X"}}}),
        "Unsupported contentEncoding \"X\"",
    );
    refused(
        json!({"type": "object", "properties": {"x": {"type": "array",
            "items": {"type": "string", "contentEncoding": "base64"}}}}),
        "Unsupported contentEncoding \"base64\" for array item",
    );
    // The schemas as they were before issue 19.
    refused(
        json!({"type": "object", "properties": {"outputs": {"enum": ["course_keeping", "turning"]}}}),
        "Unsupported type undefined for outputs",
    );
    refused(
        json!({"type": "object", "properties": {"quality": {"type": "array",
            "items": {"enum": ["warming_up"]}}}}),
        "Unsupported type undefined for array item quality",
    );
    refused(
        json!({"type": "object", "properties": {"depth": {"oneOf": [
            {"type": "object", "properties": {"kind": {"const": "deep"}}},
            {"type": "object", "properties": {"kind": {"const": "finite"}, "h": {"type": "number"}}}
        ]}}}),
        "Unsupported type for depth: oneOf alternatives must have number values",
    );
    refused(
        json!({"type": "object", "$defs": {"r": {"type": "object"}},
            "properties": {"ship_state_rejected": {"$ref": "#/$defs/r"}}}),
        "Unsupported type undefined for ship_state_rejected",
    );
    refused(
        json!({"type": "object", "properties": {"ship_state_age": {"type": ["number", "null"]}}}),
        "Unsupported type [\"number\",\"null\"] for ship_state_age",
    );
    refused(
        json!({"type": "object", "properties": {"dofs": {"type": "array", "items": {
            "type": "object", "properties": {"mean": {"type": "array",
                "items": {"type": ["number", "null"]}}}}}}}),
        "Unsupported type [\"number\",\"null\"] for array item dofs.mean",
    );
    refused(
        json!({"type": "object", "properties": {"m": {"type": "array",
            "items": {"type": "array", "items": {"type": "number"}}}}}),
        "Unsupported type \"array\" for array item m",
    );
    refused(
        json!({"type": "object", "properties": {"m": {"type": "array"}}}),
        "TypeError",
    );
    // Accepted: oneOf of numeric consts, no properties at all, an enum next to its type.
    let ok = parse_json_schema(
        &json!({"type": "object", "properties": {
            "kind": {"oneOf": [{"title": "DEEP", "const": 0}, {"title": "FINITE", "const": 1}]},
            "name": {"type": "string", "enum": ["a", "b"]},
            "n": {"type": "integer", "minimum": 0},
            "bytes": {"type": "string", "contentEncoding": "base64"},
            "any": {"type": "object"}
        }}),
        "X",
    )
    .unwrap();
    let ty = |n: &str| ok["X"].iter().find(|f| f.name == n).unwrap().ty.clone();
    assert_eq!(ty("kind"), "uint32");
    assert_eq!(ty("DEEP"), "uint32");
    assert_eq!(ty("name"), "string");
    assert_eq!(ty("n"), "uint32");
    assert_eq!(ty("bytes"), "uint8");
    assert!(ok["X.any"].is_empty());
    // And a whole channel: not JSON, not an object, the wrong encodings.
    assert!(parse_channel("json", "jsonschema", "X", "{").is_err());
    assert!(parse_channel("json", "jsonschema", "X", "[]").is_err());
    assert!(parse_channel("json", "protobuf", "X", "{\"type\": \"object\"}").is_err());
    assert!(parse_channel("cbor", "jsonschema", "X", "{\"type\": \"object\"}").is_err());
}

/// Every field of every schema is checked: take away any one field's `type` (or its items')
/// and the port refuses the schema, naming that field.
#[test]
fn negative_control_every_field_without_its_type_is_refused() {
    fn visit(v: &Value, at: &mut Vec<String>, out: &mut Vec<Vec<String>>) {
        if let Some(props) = v.get("properties").and_then(Value::as_object) {
            for (name, p) in props {
                at.push(format!("properties/{name}"));
                out.push(at.clone());
                visit(p, at, out);
                at.pop();
            }
        }
        if let Some(items) = v.get("items") {
            at.push("items".to_owned());
            out.push(at.clone());
            visit(items, at, out);
            at.pop();
        }
    }
    let mut mutants = 0;
    for (topic, name, schema) in channels() {
        let original: Value = serde_json::from_str(schema).unwrap();
        let mut spots = Vec::new();
        visit(&original, &mut Vec::new(), &mut spots);
        for spot in spots {
            let mut m = original.clone();
            let mut node = &mut m;
            for step in &spot {
                node = match step.split_once('/') {
                    Some((k, n)) => &mut node[k][n],
                    None => &mut node[step.as_str()],
                };
            }
            node.as_object_mut().unwrap().remove("type");
            let field = spot
                .iter()
                .filter_map(|s| s.split_once('/').map(|(_, n)| n))
                .collect::<Vec<_>>()
                .join(".");
            let e = parse_json_schema(&m, name)
                .expect_err(&format!("{topic}: {spot:?} without type still parses"));
            assert!(e.contains(&field), "{topic}: {spot:?}: {e}");
            mutants += 1;
        }
    }
    assert!(mutants > 100, "{mutants} fields checked");
}

// ---------------------------------------------------------------------------------------------
// The layout's paths in the datatypes the viewer derives.

/// Resolves a message path (`/topic.a[0].b[:].c`) in `types`: the type it ends on.
fn resolve(types: &Datatypes, root: &str, path: &str) -> Result<String, String> {
    let mut ty = root.to_owned();
    let mut array_pending = false;
    for part in path.split('.') {
        let (name, index) = match part.find('[') {
            Some(i) => (&part[..i], Some(&part[i..])),
            None => (part, None),
        };
        if array_pending {
            return Err(format!("{path}: an array without an index before {name}"));
        }
        let fields = types
            .get(&ty)
            .ok_or_else(|| format!("{path}: {ty} is not a complex type"))?;
        let f = fields
            .iter()
            .find(|f| f.name == name)
            .ok_or_else(|| format!("{path}: {ty} has no field {name}"))?;
        match (index, f.is_array) {
            (Some(_), false) => return Err(format!("{path}: {name} is not an array")),
            (None, true) => array_pending = true,
            _ => {}
        }
        ty = f.ty.clone();
    }
    Ok(ty)
}

#[test]
fn the_layout_resolves_in_the_datatypes_the_viewer_derives() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/deploy/foxglove-layout.json"
    ))
    .unwrap();
    let layout: Value = serde_json::from_str(&text).unwrap();
    let types: BTreeMap<&str, (&str, Datatypes)> = channels()
        .into_iter()
        .map(|(topic, name, schema)| {
            let t = parse_channel("json", "jsonschema", name, schema).unwrap();
            (topic, (name, t))
        })
        .collect();
    let numeric = ["float64", "int32", "uint32"];
    let mut checked = 0;
    for (id, panel) in layout["configById"].as_object().unwrap() {
        let mut paths: Vec<(&str, bool)> = Vec::new();
        for p in panel["paths"].as_array().into_iter().flatten() {
            paths.push((p["value"].as_str().unwrap(), true));
        }
        if let Some(x) = panel["xAxisPath"]["value"].as_str() {
            paths.push((x, true));
        }
        if let Some(t) = panel["topicPath"].as_str() {
            paths.push((t, false));
        }
        for (path, plotted) in paths {
            let (topic, field) = match path.find('.') {
                Some(i) => (&path[..i], Some(&path[i + 1..])),
                None => (path, None),
            };
            let (name, t) = types
                .get(topic)
                .unwrap_or_else(|| panic!("{id}: {path}: no channel {topic}"));
            match field {
                Some(field) => {
                    let ty = resolve(t, name, field).unwrap_or_else(|e| panic!("{id}: {e}"));
                    if plotted {
                        assert!(numeric.contains(&ty.as_str()), "{id}: {path} is a {ty}");
                    }
                }
                None => assert!(!plotted, "{id}: plots a whole topic {path}"),
            }
            checked += 1;
        }
    }
    assert!(checked >= 17, "{checked} paths");
    // Negative control: a path to a field that is not there, or past an array without an index.
    let (name, t) = &types[display::BAND_TOPIC];
    assert!(resolve(t, name, "dofs[0].realised[:]").is_err());
    assert!(resolve(t, name, "dofs.points[:].mean").is_err());
    assert_eq!(
        resolve(t, name, "dofs[0].points[:].mean").unwrap(),
        "float64"
    );
}

// ---------------------------------------------------------------------------------------------
// The project's strictness: the schema files under the jsonschema crate.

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
fn real_messages_of_every_channel_are_valid_and_bad_ones_are_not() {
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
