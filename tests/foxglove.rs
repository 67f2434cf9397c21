//! The live view: `shipcast serve --foxglove 0` serves its channels over the Foxglove
//! WebSocket protocol; a plain WebSocket client (tungstenite, not the foxglove crate) checks the
//! advertised channels against the recording's and decodes forecasts and ship states as a
//! replayed voyage flows through the daemon.

use std::net::TcpStream;
use std::time::{Duration, Instant};

use serde_json::{Value, json};
use shipcast::daemon::display::{self, BandJson};
use shipcast::msg::{ForecastJson, ShipStateJson};
use shipcast::voyage;
use tungstenite::client::IntoClientRequest;
use tungstenite::stream::MaybeTlsStream;
use tungstenite::{Message, WebSocket};

mod common;
use common::*;

type Ws = WebSocket<MaybeTlsStream<TcpStream>>;

/// A child process killed if the test ends (or panics) with it still running, so a failed
/// assertion leaves no daemon behind.
struct Reap(std::process::Child);

impl Drop for Reap {
    fn drop(&mut self) {
        if let Ok(None) = self.0.try_wait() {
            let _ = self.0.kill();
            let _ = self.0.wait();
        }
    }
}

/// What Lichtblick offers since 1.22.1 (`FoxgloveWebSocketPlayer/index.ts`: the old
/// `FoxgloveClient.SUPPORTED_SUBPROTOCOL` and the SDK's).
const LICHTBLICK_SUBPROTOCOLS: &str = "foxglove.websocket.v1, foxglove.sdk.v1";

fn request(port: u16, subprotocols: &str) -> tungstenite::handshake::client::Request {
    let mut req = format!("ws://127.0.0.1:{port}")
        .into_client_request()
        .unwrap();
    req.headers_mut()
        .insert("Sec-WebSocket-Protocol", subprotocols.parse().unwrap());
    req
}

fn connect(port: u16) -> Ws {
    // Older viewers (Foxglove Studio ≤ 1.86, Lichtblick ≤ 1.22.0) offer only the old
    // subprotocol: the `foxglove` crate answers 400 (deploy/README.md, "Which viewers connect").
    match tungstenite::connect(request(port, "foxglove.websocket.v1")) {
        Err(tungstenite::Error::Http(resp)) => assert_eq!(resp.status(), 400),
        other => panic!("foxglove.websocket.v1 alone: {other:?}"),
    }
    let (ws, resp) = tungstenite::connect(request(port, LICHTBLICK_SUBPROTOCOLS)).unwrap();
    assert_eq!(
        resp.headers()
            .get("sec-websocket-protocol")
            .map(|v| v.to_str().unwrap()),
        Some("foxglove.sdk.v1")
    );
    if let MaybeTlsStream::Plain(s) = ws.get_ref() {
        s.set_read_timeout(Some(Duration::from_secs(30))).unwrap();
    }
    ws
}

/// The next text message with `"op": op`.
fn next_op(ws: &mut Ws, op: &str) -> Value {
    loop {
        match ws.read().unwrap() {
            Message::Text(t) => {
                let v: Value = serde_json::from_str(&t).unwrap();
                if v["op"] == op {
                    return v;
                }
            }
            Message::Ping(_) | Message::Pong(_) | Message::Binary(_) => {}
            m => panic!("unexpected {m:?} while waiting for {op}"),
        }
    }
}

/// Checks the live view's advertisement: every channel of a recording, with its JSON Schema,
/// as a recording has it, plus the derived band channel. The channels' ids by topic, and the
/// band's.
fn advertised(adv: &Value) -> (std::collections::BTreeMap<&'static str, u64>, u64) {
    let channels = adv["channels"].as_array().unwrap();
    let expected: Vec<_> = voyage::CHANNELS
        .iter()
        .chain(voyage::OPTIONAL_CHANNELS.iter())
        .collect();
    // … plus the live view's derived band channel.
    assert_eq!(channels.len(), expected.len() + 1, "{adv:#}");
    let band = channels
        .iter()
        .find(|c| c["topic"] == display::BAND_TOPIC)
        .unwrap_or_else(|| panic!("no band channel: {adv:#}"));
    assert_eq!(band["schema"], display::BAND_SCHEMA);
    let mut ids = std::collections::BTreeMap::new();
    for spec in expected {
        let c = channels
            .iter()
            .find(|c| c["topic"] == spec.topic)
            .unwrap_or_else(|| panic!("{} not advertised: {adv:#}", spec.topic));
        assert_eq!(c["encoding"], "json");
        assert_eq!(c["schemaName"], spec.schema_name);
        assert_eq!(c["schemaEncoding"], "jsonschema");
        assert_eq!(c["schema"], spec.schema, "{}", spec.topic);
        ids.insert(spec.topic, c["id"].as_u64().unwrap());
    }
    (ids, band["id"].as_u64().unwrap())
}

#[test]
fn the_live_view_advertises_the_recording_channels_and_streams_forecasts() {
    let _serial = serial();
    let dir = tempfile::tempdir().unwrap();
    let path = voyage(dir.path());
    let p = prefix("foxglove");
    let log = dir.path().join("serve.log");
    let rec = dir.path().join("rec");
    let mut serve = Reap(spawn(
        &[
            "serve",
            "--model",
            MODEL,
            "--prefix",
            &p,
            "--clock",
            "lockstep",
            "--members",
            "4",
            "--horizon",
            "20",
            "--record-dir",
            rec.to_str().unwrap(),
            "--foxglove",
            "0",
        ],
        &log,
    ));
    wait_listening(&log);
    let text = std::fs::read_to_string(&log).unwrap();
    let port: u16 = text
        .lines()
        .find_map(|l| l.split("foxglove live view on ws://127.0.0.1:").nth(1))
        .and_then(|s| s.trim().parse().ok())
        .unwrap_or_else(|| panic!("no live-view port in the log:\n{text}"));

    let mut ws = connect(port);
    let info = next_op(&mut ws, "serverInfo");
    assert!(
        info["name"].as_str().unwrap().starts_with("shipcast"),
        "{info}"
    );
    // It publishes its time (data time), so a viewer stamps live messages as a recording is.
    assert!(
        info["capabilities"]
            .as_array()
            .is_some_and(|c| c.contains(&json!("time"))),
        "{info}"
    );
    let adv = next_op(&mut ws, "advertise");
    let (ids, band_id) = advertised(&adv);
    let subs = json!({"op": "subscribe", "subscriptions": [
        {"id": 1, "channelId": ids["/forecast"]},
        {"id": 2, "channelId": ids["/ship_state"]},
        {"id": 3, "channelId": band_id},
    ]});
    ws.send(Message::text(subs.to_string())).unwrap();

    let replay_log = dir.path().join("replay.log");
    let mut replay = Reap(spawn_replay(&path, &p, "max", None, &replay_log));
    // Binary "message data": opcode 1, u32 subscription id, u64 log time (ns), the JSON.
    let (mut forecasts, mut states, mut bands) = (Vec::<ForecastJson>::new(), 0, 0);
    let mut times = Vec::<u64>::new();
    let t0 = Instant::now();
    while forecasts.len() < 10 {
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "10 forecasts within 60 s"
        );
        let Message::Binary(b) = ws.read().unwrap() else {
            continue;
        };
        if b[0] == 2 {
            // Binary "time": opcode 2, u64 timestamp (ns).
            times.push(u64::from_le_bytes(b[1..9].try_into().unwrap()));
            continue;
        }
        assert_eq!(b[0], 1, "message data opcode");
        let sub = u32::from_le_bytes(b[1..5].try_into().unwrap());
        let log_time = u64::from_le_bytes(b[5..13].try_into().unwrap());
        match sub {
            1 => {
                let f: ForecastJson = serde_json::from_slice(&b[13..]).unwrap();
                f.validate().unwrap();
                assert_eq!((f.members, f.horizon), (4, 20));
                assert_eq!(log_time, (f.t * 1e9).round() as u64, "log time = data time");
                // The server's time is the tick's, or the ship state's that triggered the next.
                let now = *times.last().expect("a time before the first forecast");
                assert!(
                    (log_time..=log_time + 500_000_000).contains(&now),
                    "server time {now} ns for a forecast at {log_time} ns"
                );
                forecasts.push(f);
            }
            2 => {
                let s: ShipStateJson = serde_json::from_slice(&b[13..]).unwrap();
                assert_eq!(log_time, (s.t * 1e9).round() as u64);
                states += 1;
            }
            3 => {
                let b: BandJson = serde_json::from_slice(&b[13..]).unwrap();
                assert_eq!(log_time, (b.t * 1e9).round() as u64);
                assert_eq!(b.dofs.len(), 3);
                assert_eq!(b.lead_s.len(), 60 + 1 + 20, "30 s past, now, H = 20");
                for d in &b.dofs {
                    assert_eq!(d.points.len(), b.lead_s.len(), "{}", d.name);
                    assert!(d.points[61].mean.is_some() && d.points[61].realised.is_none());
                }
                bands += 1;
            }
            other => panic!("subscription {other} was never made"),
        }
    }
    assert!(states >= 10, "{states} ship states");
    assert!(
        times.len() >= 10,
        "{} time messages: one per ship state",
        times.len()
    );
    assert!(times.windows(2).all(|w| w[0] < w[1]), "time only moves on");
    assert!(bands >= 9, "{bands} bands");
    for w in forecasts.windows(2) {
        assert_eq!(w[1].seq, w[0].seq + 1, "forecasts in order, none lost");
    }
    drop(ws);
    let _ = wait(
        &mut replay.0,
        Duration::from_secs(60),
        "replay",
        &replay_log,
    );
    signal(&serve.0, libc::SIGTERM);
    let status = wait(&mut serve.0, Duration::from_secs(10), "serve", &log);
    assert!(
        status.success(),
        "serve after SIGTERM: {}",
        std::fs::read_to_string(&log).unwrap()
    );
}

/// Every message path in deploy/foxglove-layout.json names a channel the live view
/// advertises and a field its schema has (the layout is not opened in Foxglove here).
#[test]
fn the_deploy_layout_plots_fields_that_exist() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/deploy/foxglove-layout.json"
    ))
    .unwrap();
    let layout: Value = serde_json::from_str(&text).unwrap();
    let mut schemas: Vec<(&str, Value)> = voyage::CHANNELS
        .iter()
        .chain(voyage::OPTIONAL_CHANNELS.iter())
        .map(|c| (c.topic, serde_json::from_str(c.schema).unwrap()))
        .collect();
    schemas.push((
        display::BAND_TOPIC,
        serde_json::from_str(display::BAND_SCHEMA).unwrap(),
    ));
    let mut paths = Vec::new();
    for (id, panel) in layout["configById"].as_object().unwrap() {
        for p in panel["paths"].as_array().into_iter().flatten() {
            paths.push((id.clone(), p["value"].as_str().unwrap().to_owned()));
        }
        for key in ["xAxisPath", "topicPath"] {
            let v = &panel[key];
            if let Some(s) = v.as_str().or(v["value"].as_str()) {
                paths.push((id.clone(), s.to_owned()));
            }
        }
    }
    assert!(paths.len() >= 10, "{paths:?}");
    for (panel, path) in &paths {
        let (topic, field) = match path.find('.') {
            Some(i) => (&path[..i], Some(&path[i + 1..])),
            None => (path.as_str(), None),
        };
        let schema = &schemas
            .iter()
            .find(|(t, _)| *t == topic)
            .unwrap_or_else(|| panic!("{panel}: {path}: no channel {topic}"))
            .1;
        if let Some(field) = field {
            let first = field.split(['.', '[']).next().unwrap();
            assert!(
                schema["properties"].get(first).is_some(),
                "{panel}: {path}: {topic} has no field {first}"
            );
        }
    }
    // The band plots index the band's DoFs in its order; the history plot the forecast's roll.
    let f = ForecastJson::from(&shipcast::msg::Forecast::default());
    assert_eq!(f.dofs[3].name, "roll");
    for (i, name) in ["heave", "roll", "pitch"].iter().enumerate() {
        let id = format!("Plot!{name}");
        let first = layout["configById"][&id]["paths"][0]["value"]
            .as_str()
            .unwrap();
        assert!(
            first.starts_with(&format!("/forecast_band.dofs[{i}].")),
            "{id}: {first}"
        );
    }
}
