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
//! The rules ([`viewers::parse_json_schema`] is a port of that function, same order, same errors):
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
//! before issue 19 it threw exactly the messages [`viewers::negative_control_the_port_refuses_what_the_viewers_refuse`]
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
//! passes a strict meta-schema ([`strict::strict_meta_schema`]) that refuses a keyword the draft does
//! not define, which a validator would silently skip.

use std::collections::BTreeMap;

use serde_json::{Map, Value, json};
use shipcast::daemon::display;
use shipcast::msg::{self, quality};
use shipcast::voyage;

// ---------------------------------------------------------------------------------------------
// The viewers' parser, ported from parseJsonSchema.ts.

mod strict;
mod viewers;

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
