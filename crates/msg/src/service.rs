//! The iceoryx2 services: their names under a prefix and the settings every process opens them
//! with. iceoryx2 refuses to open a service whose settings differ from the ones it was created
//! with, so a subscriber written against this crate uses these (the daemon's `ipc` module and
//! the Python client do too; `docs/payloads.md` lists them for other languages).
//!
//! Each stream is a publish-subscribe service carrying its payload plus an event service of the
//! same name that publishers notify after each send. Input streams (`ship_state`, `wave_field`,
//! `wave_record`, `wave_scan`) do not overflow (a full subscriber buffer drops the new sample,
//! never an old one); output streams (`forecast`, `status`, `operability`) overwrite the oldest
//! sample, so a slow client never holds the daemon back.

/// The prefix of every service name unless the daemon is told otherwise (`--prefix`,
/// `[ipc] prefix`).
pub const DEFAULT_PREFIX: &str = "shipcast/";

/// Samples kept for late joiners (a late joiner gets the latest wave field, forecast, status).
pub const HISTORY: usize = 1;
/// Samples a subscriber buffers before the publisher waits (inputs) or overwrites (outputs).
pub const SUBSCRIBER_BUFFER: usize = 16;
/// Publishers per service (a restarted publisher needs a free slot until the dead one is
/// cleaned up).
pub const MAX_PUBLISHERS: usize = 4;
/// Subscribers per service.
pub const MAX_SUBSCRIBERS: usize = 16;
/// Nodes per service.
pub const MAX_NODES: usize = 32;

/// Whether a stream is a daemon input (no overflow) or output (overwrite the oldest).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    Input,
    Output,
}

impl Direction {
    /// iceoryx2's `enable_safe_overflow` for a stream of this direction.
    pub fn safe_overflow(self) -> bool {
        self == Direction::Output
    }
}

/// The service names under a prefix (default [`DEFAULT_PREFIX`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Names {
    pub prefix: String,
}

impl Default for Names {
    fn default() -> Self {
        Self::new(DEFAULT_PREFIX)
    }
}

impl Names {
    pub fn new(prefix: &str) -> Self {
        Self {
            prefix: prefix.to_owned(),
        }
    }
    pub fn ship_state(&self) -> String {
        format!("{}ship_state", self.prefix)
    }
    pub fn wave_field(&self) -> String {
        format!("{}wave_field", self.prefix)
    }
    /// A wave sensor's elevation samples (input of `[reconstruction]`).
    pub fn wave_record(&self) -> String {
        format!("{}wave_record", self.prefix)
    }
    /// A wave radar's scan sectors (input of `[reconstruction] source = "radar"`).
    pub fn wave_scan(&self) -> String {
        format!("{}wave_scan", self.prefix)
    }
    pub fn forecast(&self) -> String {
        format!("{}forecast", self.prefix)
    }
    pub fn status(&self) -> String {
        format!("{}status", self.prefix)
    }
    /// The operability answers to every forecast.
    pub fn operability(&self) -> String {
        format!("{}operability", self.prefix)
    }
}
