//! The viewers' parser, ported from parseJsonSchema.ts, on every schema the project writes, and
//! the layout's message paths in the datatypes it derives.

use super::*;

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
