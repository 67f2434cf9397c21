//! The live view: the daemon's channels served over the Foxglove WebSocket protocol (the
//! `foxglove` crate), so a crew display (Foxglove, or any client of the protocol) sees the
//! ship state, the wave field, the forecasts, the operability answers and the status as they
//! happen.
//!
//! The channels are exactly those of a recording (`voyage::CHANNELS`: same topics, JSON
//! messages, the same JSON Schemas), and `log_time` is the data time, as in a recording; so
//! the layout in `deploy/foxglove-layout.json` works for both; one more channel,
//! `/forecast_band` (live only, [`display::band`]), carries what the layout's band plots need
//! (mean ± 2σ and the realised motion on one lead-time axis). A message is serialised only
//! when some client subscribes to its channel. The server runs on its own one-thread tokio
//! runtime ("shipcast-foxglove"), never on the tick's thread.
//!
//! The server publishes its time (the protocol's `Time` capability): the data time of the
//! latest ship state, forecast or status. A viewer then stamps live messages with data time,
//! as a recording is stamped, instead of its own wall clock on arrival (Lichtblick does the
//! latter for a server without `Time`), so the layout's time plot reads the same seconds live
//! and in a recording.

use std::collections::VecDeque;
use std::sync::Arc;

use anyhow::Context as _;
use foxglove::websocket::Capability;
use foxglove::{ChannelBuilder, Context, PartialMetadata, RawChannel, Schema, WebSocketServer};

use super::config::FoxgloveConfig;
use super::display;
use super::recorder::Item;
use shipcast_voyage::{self as voyage, ChannelSpec};

/// A ship state this far (ns) before the server's time starts a new time line (a replay
/// started again, a resynchronised clock): the time steps back.
const NEW_TIME_LINE_NS: u64 = 10_000_000_000;

/// A running live-view server and its channels.
pub struct LiveView {
    handle: Option<foxglove::WebSocketServerHandle>,
    channels: Vec<(&'static str, Arc<RawChannel>)>,
    /// The derived `/forecast_band` channel and the realised motion it needs (last 30 s).
    band: Arc<RawChannel>,
    past: VecDeque<(f64, [f64; 3])>,
    /// The data time last published as the server's time (ns).
    clock_ns: Option<u64>,
    port: u16,
    /// The server holds its context weakly: kept here for as long as the server runs.
    _context: Arc<Context>,
    // Last: the runtime outlives the server handle it runs.
    runtime: Option<tokio::runtime::Runtime>,
}

impl LiveView {
    /// Binds `host:port` (port 0: any free port) and advertises the recording's channels.
    pub fn start(config: &FoxgloveConfig, session: &str) -> anyhow::Result<Self> {
        let runtime = tokio::runtime::Builder::new_multi_thread()
            .worker_threads(1)
            .thread_name("shipcast-foxglove")
            .enable_all()
            .build()
            .context("foxglove: starting its runtime")?;
        // Its own context: the channels of this server only, not the process-wide default.
        let context = Context::new();
        let channels = voyage::CHANNELS
            .iter()
            .chain(voyage::OPTIONAL_CHANNELS.iter())
            .map(|spec: &ChannelSpec| {
                let schema = Schema::new(
                    spec.schema_name,
                    voyage::SCHEMA_ENCODING,
                    spec.schema.as_bytes().to_vec(),
                );
                ChannelBuilder::new(spec.topic)
                    .message_encoding(voyage::MESSAGE_ENCODING)
                    .schema(schema)
                    .context(&context)
                    .build_raw()
                    .map(|c| (spec.topic, c))
                    .with_context(|| format!("foxglove: channel {}", spec.topic))
            })
            .collect::<anyhow::Result<Vec<_>>>()?;
        let band = ChannelBuilder::new(display::BAND_TOPIC)
            .message_encoding(voyage::MESSAGE_ENCODING)
            .schema(Schema::new(
                display::BAND_SCHEMA_NAME,
                voyage::SCHEMA_ENCODING,
                display::BAND_SCHEMA.as_bytes().to_vec(),
            ))
            .context(&context)
            .build_raw()
            .context("foxglove: channel /forecast_band")?;
        let handle = WebSocketServer::new()
            .name(format!("shipcast {session}"))
            .capabilities([Capability::Time])
            .bind(config.host.clone(), config.port)
            .context(&context)
            .tokio_runtime(runtime.handle())
            .start_blocking()
            .with_context(|| {
                format!(
                    "foxglove.port = {}: serving the live view on {}:{}",
                    config.port, config.host, config.port
                )
            })?;
        let port = handle.port();
        Ok(Self {
            handle: Some(handle),
            channels,
            band,
            past: VecDeque::new(),
            clock_ns: None,
            port,
            _context: context,
            runtime: Some(runtime),
        })
    }

    /// The port it listens on (the configured one, or the one picked for port 0).
    pub fn port(&self) -> u16 {
        self.port
    }

    /// Sends one message to the clients subscribed to its channel (nothing if none are), and
    /// after a forecast its `/forecast_band`.
    pub fn log(&mut self, item: &Item) {
        let (Some(topic), Some(t)) = (item.topic(), item.t()) else {
            return;
        };
        let log_time = voyage::t_to_ns(t);
        // The server's clock is "now" in data time: the latest ship state's or tick's time
        // (not a wave field's or a wave record's: theirs is when the field took effect or a
        // batch ended). It only moves forward, but for a new time line (a ship state well
        // before it): a viewer takes a step back for a seek and drops what it holds, and a
        // tick's forecast is logged after the ship state that triggered the next one.
        if matches!(
            item,
            Item::ShipState(_) | Item::Forecast(_) | Item::Status(_)
        ) && let (Some(h), Some(ns)) = (&self.handle, log_time)
        {
            let advance = self.clock_ns.is_none_or(|c| {
                ns > c || matches!(item, Item::ShipState(_)) && ns + NEW_TIME_LINE_NS < c
            });
            if advance {
                self.clock_ns = Some(ns);
                h.broadcast_time(ns);
            }
        }
        match item {
            Item::ShipState(m) => {
                self.past.push_back((m.t, [m.z, m.roll, m.pitch]));
                while self.past.front().is_some_and(|p| p.0 < m.t - 30.0) {
                    self.past.pop_front();
                }
            }
            Item::Forecast(f) if self.band.has_sinks() => {
                if let Ok(json) = serde_json::to_vec(&display::band(f, &self.past)) {
                    self.band.log_with_meta(&json, PartialMetadata { log_time });
                }
            }
            _ => {}
        }
        let Some((_, channel)) = self.channels.iter().find(|(name, _)| *name == topic) else {
            return;
        };
        if !channel.has_sinks() {
            return;
        }
        let json = match item {
            Item::ShipState(m) => serde_json::to_vec(m),
            Item::WaveField(m) => serde_json::to_vec(m),
            Item::WaveRecord(m) => serde_json::to_vec(m),
            Item::WaveScan(m) => serde_json::to_vec(m),
            Item::Forecast(m) => serde_json::to_vec(m),
            Item::Operability(m) => serde_json::to_vec(m),
            Item::Status(m) => serde_json::to_vec(m),
            Item::Rotate => return,
        };
        if let Ok(json) = json {
            channel.log_with_meta(&json, PartialMetadata { log_time });
        }
    }

    /// Stops the server (clients are disconnected) and its runtime.
    pub fn stop(mut self) {
        if let Some(h) = self.handle.take() {
            // The shutdown handle waits for the server's tasks; run it on the runtime.
            let shutdown = h.stop();
            if let Some(rt) = &self.runtime {
                rt.block_on(shutdown.wait());
            }
        }
        if let Some(rt) = self.runtime.take() {
            rt.shutdown_timeout(std::time::Duration::from_secs(1));
        }
    }
}
