//! The crew's page: an HTTP server (axum, on its own one-thread tokio runtime,
//! "shipcast-crew", never on the tick's thread) that serves one plain page and pushes each
//! tick to it as a server-sent event. Read-only: every route is a GET; nothing a client sends
//! reaches the daemon.
//!
//! Routes: `/` the page (`crew/page.html`, in the binary), `/events` the ticks as
//! server-sent events (`event: tick`, the [`CrewTick`] JSON; the latest first on connect),
//! `/tick` the latest tick as JSON, `/legend` every quality flag in words.
//!
//! What the page shows is decided by [`CrewView`] (pure); this file only carries it. A client
//! slower than the ticks skips to the latest one (the page needs no other), so a stalled
//! browser never holds the daemon back nor grows its memory.

use std::convert::Infallible;
use std::sync::{Arc, Mutex};
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use anyhow::Context as _;
use axum::Router;
use axum::extract::State;
use axum::http::{StatusCode, header};
use axum::response::sse::{Event, KeepAlive, Sse};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use tokio::sync::{broadcast, oneshot};

use super::crew_view::{CrewSettings, CrewTick, CrewView, legend};
use super::recorder::Item;

/// The page (HTML, CSS and script in one file, no framework).
pub const PAGE: &str = include_str!("crew/page.html");

/// Ticks a client may fall behind before it skips to the latest.
const BACKLOG: usize = 4;

/// What the handlers share with the daemon's side.
struct Shared {
    latest: Mutex<Option<Arc<str>>>,
    ticks: broadcast::Sender<Arc<str>>,
    legend: String,
}

/// A running crew page.
pub struct CrewPage {
    view: CrewView,
    shared: Arc<Shared>,
    port: u16,
    shutdown: Option<oneshot::Sender<()>>,
    // Last: the runtime outlives the server it runs.
    runtime: Option<tokio::runtime::Runtime>,
}

impl CrewPage {
    /// Binds `host:port` (port 0: any free port) and serves the page.
    pub fn start(settings: &CrewSettings) -> anyhow::Result<Self> {
        let listener = std::net::TcpListener::bind((settings.host.as_str(), settings.port))
            .with_context(|| {
                format!(
                    "crew.port = {}: serving the crew page on {}:{}",
                    settings.port, settings.host, settings.port
                )
            })?;
        listener
            .set_nonblocking(true)
            .context("crew: the listening socket")?;
        let port = listener.local_addr().context("crew: its address")?.port();
        let runtime = tokio::runtime::Builder::new_multi_thread()
            .worker_threads(1)
            .thread_name("shipcast-crew")
            .enable_all()
            .build()
            .context("crew: starting its runtime")?;
        let shared = Arc::new(Shared {
            latest: Mutex::new(None),
            ticks: broadcast::channel(BACKLOG).0,
            legend: serde_json::to_string(&legend()).context("crew: the legend")?,
        });
        let app = Router::new()
            .route("/", get(page))
            .route("/events", get(events))
            .route("/tick", get(tick))
            .route("/legend", get(legend_json))
            .fallback(not_found)
            .with_state(shared.clone());
        let listener = {
            let _in = runtime.enter();
            tokio::net::TcpListener::from_std(listener).context("crew: the listening socket")?
        };
        let (shutdown, stop) = oneshot::channel::<()>();
        runtime.spawn(async move {
            let serve = axum::serve(listener, app).with_graceful_shutdown(async {
                stop.await.ok();
            });
            if let Err(e) = serve.await {
                tracing::warn!("crew page: the server stopped: {e}");
            }
        });
        Ok(Self {
            view: CrewView::new(settings.clone()),
            shared,
            port,
            shutdown: Some(shutdown),
            runtime: Some(runtime),
        })
    }

    /// The port it listens on (the configured one, or the one picked for port 0).
    pub fn port(&self) -> u16 {
        self.port
    }

    /// One message as the daemon publishes it; a status closes a tick, which goes to the
    /// page.
    pub fn log(&mut self, item: &Item) {
        match item {
            Item::ShipState(m) => self.view.ship_state(m),
            Item::Forecast(f) => self.view.forecast(f, unix_ms(SystemTime::now())),
            Item::Operability(o) => self.view.operability(o),
            Item::Status(s) => self.send(&self.view.tick(s)),
            _ => {}
        }
    }

    fn send(&self, tick: &CrewTick) {
        let Ok(json) = serde_json::to_string(tick) else {
            return;
        };
        let json: Arc<str> = json.into();
        if let Ok(mut latest) = self.shared.latest.lock() {
            *latest = Some(json.clone());
        }
        // No page open: nobody to send to (the latest is kept for the next one).
        let _ = self.shared.ticks.send(json);
    }

    /// Stops the server: open pages lose their stream (and reconnect to the next daemon).
    pub fn stop(mut self) {
        if let Some(s) = self.shutdown.take() {
            let _ = s.send(());
        }
        if let Some(rt) = self.runtime.take() {
            // The event streams of open pages never end by themselves: cut them.
            rt.shutdown_timeout(Duration::from_millis(500));
        }
    }
}

/// Milliseconds since the Unix epoch (0 for a clock before it).
fn unix_ms(t: SystemTime) -> f64 {
    t.duration_since(UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64() * 1e3)
}

async fn page() -> Response {
    (
        [
            (header::CONTENT_TYPE, "text/html; charset=utf-8"),
            (header::CACHE_CONTROL, "no-store"),
        ],
        PAGE,
    )
        .into_response()
}

fn json(body: String) -> Response {
    (
        [
            (header::CONTENT_TYPE, "application/json"),
            (header::CACHE_CONTROL, "no-store"),
        ],
        body,
    )
        .into_response()
}

async fn tick(State(s): State<Arc<Shared>>) -> Response {
    let latest = s.latest.lock().ok().and_then(|l| l.clone());
    match latest {
        Some(t) => json(t.to_string()),
        None => (
            StatusCode::SERVICE_UNAVAILABLE,
            "no tick yet: the daemon has not ticked since it started\n",
        )
            .into_response(),
    }
}

async fn legend_json(State(s): State<Arc<Shared>>) -> Response {
    json(s.legend.clone())
}

async fn not_found() -> Response {
    (
        StatusCode::NOT_FOUND,
        "not here: the crew page is /, its ticks /events (server-sent events) and /tick, the flags /legend\n",
    )
        .into_response()
}

async fn events(
    State(s): State<Arc<Shared>>,
) -> Sse<impl futures_util::Stream<Item = Result<Event, Infallible>>> {
    let rx = s.ticks.subscribe();
    let first = s.latest.lock().ok().and_then(|l| l.clone());
    let stream = futures_util::stream::unfold((first, rx), |(first, mut rx)| async move {
        let event = |j: Arc<str>| Ok(Event::default().event("tick").data(&*j));
        if let Some(j) = first {
            return Some((event(j), (None, rx)));
        }
        loop {
            match rx.recv().await {
                Ok(j) => return Some((event(j), (None, rx))),
                // Fell behind: the next one received is the latest there is.
                Err(broadcast::error::RecvError::Lagged(_)) => continue,
                Err(broadcast::error::RecvError::Closed) => return None,
            }
        }
    });
    Sse::new(stream).keep_alive(KeepAlive::new().interval(Duration::from_secs(5)))
}
