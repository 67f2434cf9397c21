#!/usr/bin/env python3
"""Independent reader of shipcast voyages (MCAP), using only the PyPI `mcap` package.

Reads a voyage the way a user's tooling would, checks it against docs/voyage-format.md and
prints a JSON summary to stdout: per channel the message count, schema name and encoding,
message encoding, first and last log_time and t, and the first message; the metadata records.
Exits 1 (after printing the summary, with the problems under "errors" and on stderr) if
anything is off, 2 on a usage error or if the `mcap` package is missing.

Checks (written from the format page, not from the Rust code):
- the summary's statistics and the messages found agree, every CRC (validate_crcs);
- metadata record "shipcast" with format "1"; channels /ship_state and /wave_field (and the
  optional /wave_record, /wave_scan and /operability when present) with schema encoding "jsonschema", message encoding
  "json" and the v1 schema names;
- every message is JSON without NaN/Infinity literals and validates against the JSON Schema
  stored in the file (the subset of draft 2020-12 the schemas use), numbers finite;
- log_time == t in ns (to 1 us; not for kind=recorded), sequence == seq mod 2^32,
  seq strictly increasing and t never decreasing per channel.

Usage: python3 read_voyage.py FILE.mcap
"""

import json
import math
import sys

try:
    from mcap.reader import make_reader
except ImportError:  # pragma: no cover - reported to the caller
    print(
        "read_voyage.py: the Python package 'mcap' is missing: "
        "pip install -r scripts/mcap_reader/requirements.txt",
        file=sys.stderr,
    )
    sys.exit(2)

REQUIRED = {
    "/ship_state": "shipcast.ShipState.v1",
    "/wave_field": "shipcast.WaveField.v1",
}
# Known channels a voyage may leave out; checked like the required ones when present.
OPTIONAL = {
    "/wave_record": "shipcast.WaveRecord.v1",
    "/wave_scan": "shipcast.WaveScan.v1",
    "/operability": "shipcast.Operability.v1",
}
LOG_TIME_TOLERANCE_NS = 1000


def reject_constant(name):
    raise ValueError(f"JSON literal {name} is not allowed")


def check_schema(value, schema, path, errors):
    """Validates `value` against the subset of JSON Schema our schema files use."""
    if "oneOf" in schema:
        matches = 0
        for option in schema["oneOf"]:
            sub = []
            check_schema(value, option, path, sub)
            matches += not sub
        if matches != 1:
            errors.append(f"{path}: matches {matches} of the oneOf alternatives, not 1")
        return
    if "const" in schema and value != schema["const"]:
        errors.append(f"{path}: {value!r} is not {schema['const']!r}")
    kind = schema.get("type")
    if kind == "object":
        if not isinstance(value, dict):
            errors.append(f"{path}: not an object")
            return
        props = schema.get("properties", {})
        for key in schema.get("required", []):
            if key not in value:
                errors.append(f"{path}: required field {key} is missing")
        for key, item in value.items():
            if key in props:
                check_schema(item, props[key], f"{path}.{key}", errors)
            elif schema.get("additionalProperties") is False:
                errors.append(f"{path}: field {key} is not in the schema")
    elif kind == "array":
        if not isinstance(value, list):
            errors.append(f"{path}: not an array")
            return
        if "maxItems" in schema and len(value) > schema["maxItems"]:
            errors.append(f"{path}: {len(value)} items, at most {schema['maxItems']}")
        for i, item in enumerate(value):
            check_schema(item, schema.get("items", {}), f"{path}[{i}]", errors)
    elif kind in ("number", "integer"):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            errors.append(f"{path}: {value!r} is not a number")
            return
        if kind == "integer" and not isinstance(value, int):
            errors.append(f"{path}: {value!r} is not an integer")
        if isinstance(value, float) and not math.isfinite(value):
            errors.append(f"{path}: {value!r} is not finite")
            return
        if "minimum" in schema and value < schema["minimum"]:
            errors.append(f"{path}: {value} < minimum {schema['minimum']}")
        if "maximum" in schema and value > schema["maximum"]:
            errors.append(f"{path}: {value} > maximum {schema['maximum']}")
        if "exclusiveMinimum" in schema and value <= schema["exclusiveMinimum"]:
            errors.append(f"{path}: {value} <= exclusiveMinimum {schema['exclusiveMinimum']}")


def read(path):
    errors = []
    out = {"file": path, "channels": {}, "metadata": {}, "errors": errors}
    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        header = reader.get_header()
        out["library"] = header.library
        out["profile"] = header.profile
        summary = reader.get_summary()
        if summary is None or summary.statistics is None:
            errors.append("no summary with statistics")
        for m in reader.iter_metadata():
            if m.name in out["metadata"]:
                errors.append(f"metadata record {m.name} appears twice")
            out["metadata"][m.name] = dict(m.metadata)
        shipcast = out["metadata"].get("shipcast")
        if shipcast is None:
            errors.append('no metadata record "shipcast"')
            shipcast = {}
        elif shipcast.get("format") != "1":
            errors.append(f"shipcast record: format {shipcast.get('format')!r} is not '1'")
        log_time_is_t = shipcast.get("kind") != "recorded"

        parsed_schemas = {}
        state = {}
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            topic = channel.topic
            ch = out["channels"].get(topic)
            if ch is None:
                ch = out["channels"][topic] = {
                    "messages": 0,
                    "schema_name": schema.name if schema else "",
                    "schema_encoding": schema.encoding if schema else "",
                    "message_encoding": channel.message_encoding,
                    "first_log_time": message.log_time,
                    "last_log_time": message.log_time,
                }
                state[topic] = {"seq": None, "t": None, "id": channel.id}
            index = ch["messages"]
            ch["messages"] += 1
            ch["first_log_time"] = min(ch["first_log_time"], message.log_time)
            ch["last_log_time"] = max(ch["last_log_time"], message.log_time)
            if topic not in REQUIRED and topic not in OPTIONAL:
                continue
            where = f"channel {topic}: message {index}"
            try:
                value = json.loads(message.data, parse_constant=reject_constant)
            except ValueError as e:
                errors.append(f"{where}: not JSON: {e}")
                continue
            if schema is not None and schema.id not in parsed_schemas:
                parsed_schemas[schema.id] = json.loads(schema.data)
            problems = []
            if schema is not None:
                check_schema(value, parsed_schemas[schema.id], "$", problems)
            errors.extend(f"{where}: {p}" for p in problems)
            if problems:
                continue
            if index == 0:
                ch["first_message"] = value
            seq, t = value["seq"], value["t"]
            ch.setdefault("first_t", t)
            ch["last_t"] = t
            s = state[topic]
            if s["seq"] is not None and seq <= s["seq"]:
                errors.append(f"{where}: seq {seq} does not increase (previous {s['seq']})")
            if s["t"] is not None and t < s["t"]:
                errors.append(f"{where}: t {t} s goes backwards (previous {s['t']} s)")
            s["seq"], s["t"] = seq, t
            if message.sequence != seq % 2**32:
                errors.append(f"{where}: MCAP sequence {message.sequence} is not seq {seq}")
            if log_time_is_t and abs(message.log_time - round(t * 1e9)) > LOG_TIME_TOLERANCE_NS:
                errors.append(f"{where}: log_time {message.log_time} ns is not t = {t} s")

        known = list(REQUIRED.items()) + [
            (t, n) for t, n in OPTIONAL.items() if t in out["channels"]
        ]
        for topic, name in known:
            ch = out["channels"].get(topic)
            if ch is None:
                errors.append(f"channel {topic} is missing or has no messages")
                continue
            if ch["schema_name"] != name:
                errors.append(f"channel {topic}: schema {ch['schema_name']!r} is not {name!r}")
            if ch["schema_encoding"] != "jsonschema":
                errors.append(f"channel {topic}: schema encoding {ch['schema_encoding']!r}")
            if ch["message_encoding"] != "json":
                errors.append(f"channel {topic}: message encoding {ch['message_encoding']!r}")
        if summary is not None and summary.statistics is not None:
            counts = summary.statistics.channel_message_counts
            for topic, ch in out["channels"].items():
                expected = counts.get(state[topic]["id"], 0)
                if expected != ch["messages"]:
                    errors.append(
                        f"channel {topic}: summary counts {expected} messages, read {ch['messages']}"
                    )
            out["chunks"] = summary.statistics.chunk_count
            compressions = sorted({c.compression for c in summary.chunk_indexes})
            out["chunk_compression"] = compressions
            if compressions != ["zstd"]:
                errors.append(f"chunk compression {compressions}, expected ['zstd']")
    return out


def main(argv):
    if len(argv) != 2:
        print(__doc__.strip().splitlines()[-1], file=sys.stderr)
        return 2
    try:
        out = read(argv[1])
    except Exception as e:  # any failure of the mcap package is a finding, not a crash
        out = {"file": argv[1], "errors": [f"{type(e).__name__}: {e}"]}
    print(json.dumps(out, indent=2, sort_keys=True))
    for e in out["errors"]:
        print(f"read_voyage.py: {argv[1]}: {e}", file=sys.stderr)
    return 1 if out["errors"] else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
