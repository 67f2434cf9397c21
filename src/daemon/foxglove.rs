//! The live view: the daemon's channels served over the Foxglove WebSocket protocol (the
//! `foxglove` crate), so a crew display (Foxglove, or any client of the protocol) sees the
//! ship state, the wave field, the forecasts and the status as they happen.
//!
//! The channels are exactly those of a recording (`voyage::CHANNELS`: same topics, JSON
//! messages, the same JSON Schemas), and `log_time` is the data time, as in a recording; so
//! the layout in `deploy/foxglove-layout.json` works for both. A message is serialised only
//! when some client subscribes to its channel. The server runs on its own one-thread tokio
//! runtime ("shipcast-foxglove"), never on the tick's thread.

use std::sync::Arc;

use anyhow::Context as _;
use foxglove::{ChannelBuilder, Context, PartialMetadata, RawChannel, Schema, WebSocketServer};

use super::config::FoxgloveConfig;
use super::recorder::Item;
use crate::voyage::{self, ChannelSpec};

/// A running live-view server and its channels.
pub struct LiveView {
    handle: Option<foxglove::WebSocketServerHandle>,
    channels: Vec<(&'static str, Arc<RawChannel>)>,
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
        let handle = WebSocketServer::new()
            .name(format!("shipcast {session}"))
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
            port,
            _context: context,
            runtime: Some(runtime),
        })
    }

    /// The port it listens on (the configured one, or the one picked for port 0).
    pub fn port(&self) -> u16 {
        self.port
    }

    /// Sends one message to the clients subscribed to its channel (nothing if none are).
    pub fn log(&self, item: &Item) {
        let (Some(topic), Some(t)) = (item.topic(), item.t()) else {
            return;
        };
        let Some((_, channel)) = self.channels.iter().find(|(name, _)| *name == topic) else {
            return;
        };
        if !channel.has_sinks() {
            return;
        }
        let json = match item {
            Item::ShipState(m) => serde_json::to_vec(m),
            Item::WaveField(m) => serde_json::to_vec(m),
            Item::Forecast(m) => serde_json::to_vec(m),
            Item::Status(m) => serde_json::to_vec(m),
            Item::Rotate => return,
        };
        let Ok(json) = json else { return };
        let log_time = voyage::t_to_ns(t);
        channel.log_with_meta(&json, PartialMetadata { log_time });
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
