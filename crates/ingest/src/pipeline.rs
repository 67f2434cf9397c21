//! The whole ingest without its I/O: bytes in (a datagram, or a stream's next bytes, with the
//! host time they arrived), ship states out, everything refused counted by kind.

use std::collections::{BTreeMap, HashMap};

use shipcast_msg::ShipState;

use crate::binary::{Em3000, Seapath23};
use crate::clock::Clock;
use crate::frames::{Piece, split};
use crate::fusion::Fusion;
use crate::geo::Datum;
use crate::reading::{Kind, Reading, Rejected};
use crate::sentence::{self, Formats};
use crate::settings::IngestSettings;

/// What has come in and gone out so far.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct Counts {
    /// Readings taken, by format.
    pub readings: BTreeMap<&'static str, u64>,
    /// Sentences and telegrams refused, by kind ([`Kind::name`]).
    pub rejected: BTreeMap<&'static str, u64>,
    /// Well-formed sentences the ingest does not use (GSV, TXT, PSXN,20, AIS, …).
    pub ignored: u64,
    /// Datagrams lost, from the gaps in each IEC 61162-450 source's line count.
    pub lost: u64,
    /// Readings with no time of their own, stamped with their arrival.
    pub arrival_stamped: u64,
    /// Ship states published.
    pub published: u64,
    /// Times a quantity fell silent (its validity went at a tick), by quantity.
    pub went_stale: BTreeMap<&'static str, u64>,
}

impl Counts {
    /// Every refusal, of any kind.
    pub fn rejected_total(&self) -> u64 {
        self.rejected.values().sum()
    }
}

/// What one input made: the states due, and what was refused (for the log).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Outcome {
    pub states: Vec<ShipState>,
    pub rejected: Vec<Rejected>,
    /// Validity bits that went at one of these states (`shipcast_msg::validity`).
    pub went_stale: u32,
}

/// The ingest: frames, readings, times, fusion, counts.
#[derive(Debug, Clone)]
pub struct Ingest {
    formats: Formats,
    clock: Clock,
    fusion: Fusion,
    /// A stream's bytes not yet cut into a whole sentence or telegram.
    pending: Vec<u8>,
    /// The latest IEC 61162-450 line count of each source.
    lines: HashMap<String, u64>,
    pub counts: Counts,
}

/// The names of the validity bits in [`Counts::went_stale`].
const BITS: [(u32, &str); 6] = [
    (shipcast_msg::validity::POSITION_XY, "position"),
    (shipcast_msg::validity::HEAVE, "heave"),
    (shipcast_msg::validity::ROLL_PITCH, "roll_pitch"),
    (shipcast_msg::validity::YAW, "yaw"),
    (shipcast_msg::validity::LINEAR_VELOCITY, "linear_velocity"),
    (shipcast_msg::validity::ANGULAR_VELOCITY, "angular_velocity"),
];

/// The names of the quantities whose bits are set in `bits`.
pub fn quantity_names(bits: u32) -> Vec<&'static str> {
    BITS.iter()
        .filter(|(b, _)| bits & b != 0)
        .map(|(_, n)| *n)
        .collect()
}

impl Ingest {
    pub fn new(s: &IngestSettings) -> Self {
        let datum = match (s.frame.datum_lat_deg, s.frame.datum_lon_deg) {
            (Some(lat), Some(lon)) => Some(Datum::new(lat, lon)),
            _ => None,
        };
        Self {
            formats: s.formats,
            clock: Clock::new(s.time.source, s.time.epoch_unix_s),
            fusion: Fusion::new(s.fusion, datum),
            pending: Vec::new(),
            lines: HashMap::new(),
            counts: Counts::default(),
        }
    }

    /// The datum in use, once there is one.
    pub fn datum(&self) -> Option<Datum> {
        self.fusion.datum()
    }

    /// Times the ticks restarted after a gap in the readings' times.
    pub fn restarts(&self) -> u64 {
        self.fusion.restarts
    }

    /// One whole UDP datagram, arrived at host time `arrival_unix` (s since 1970).
    pub fn datagram(&mut self, bytes: &[u8], arrival_unix: f64) -> Outcome {
        let mut out = Outcome::default();
        let (pieces, _) = split(bytes, true);
        for p in pieces {
            self.piece(bytes, p, arrival_unix, &mut out);
        }
        self.finish(&mut out);
        out
    }

    /// The next bytes of a stream (a serial line, a file); `at_end`: no more will come.
    pub fn stream(&mut self, bytes: &[u8], arrival_unix: f64, at_end: bool) -> Outcome {
        let mut out = Outcome::default();
        self.pending.extend_from_slice(bytes);
        let buf = std::mem::take(&mut self.pending);
        let (pieces, used) = split(&buf, at_end);
        for p in pieces {
            self.piece(&buf, p, arrival_unix, &mut out);
        }
        self.pending = buf[used..].to_vec();
        self.finish(&mut out);
        out
    }

    fn piece(&mut self, buf: &[u8], p: Result<Piece, Rejected>, arrival: f64, out: &mut Outcome) {
        let reading = p.and_then(|p| match p {
            Piece::Text(r) => {
                let text = std::str::from_utf8(&buf[r]).map_err(|_| {
                    Rejected::new(Kind::Garbled, "a sentence with bytes that are not ASCII")
                })?;
                sentence::parse(text, &self.formats)
            }
            Piece::Seapath23(r) => Seapath23::decode(&buf[r])?.reading().map(Some),
            Piece::Em3000(r) => Em3000::decode(&buf[r])?.reading().map(Some),
        });
        match reading {
            Ok(Some(r)) => self.take(r, arrival, out),
            Ok(None) => self.counts.ignored += 1,
            Err(e) => self.refuse(e, out),
        }
    }

    fn refuse(&mut self, e: Rejected, out: &mut Outcome) {
        *self.counts.rejected.entry(e.kind.name()).or_default() += 1;
        out.rejected.push(e);
    }

    fn take(&mut self, r: Reading, arrival: f64, out: &mut Outcome) {
        if let (Some(src), Some(n)) = (&r.source, r.line) {
            // IEC 61162-450 line counts run 1..=999 and wrap; anything else is not counted.
            if (1..=999).contains(&n)
                && let Some(prev) = self.lines.insert(src.clone(), n)
            {
                let gap = (n + 999 - prev - 1) % 999;
                if gap < 500 {
                    self.counts.lost += gap;
                }
            }
        }
        let (t, by_arrival) = match self.clock.data_time(&r, arrival) {
            Ok(t) => t,
            Err(e) => return self.refuse(e, out),
        };
        if by_arrival {
            self.counts.arrival_stamped += 1;
        }
        for m in &r.values {
            if let Err(e) = self.fusion.push(t, m) {
                self.refuse(e, out);
                return;
            }
        }
        *self.counts.readings.entry(r.format).or_default() += 1;
    }

    fn finish(&mut self, out: &mut Outcome) {
        for tick in self.fusion.due() {
            for name in quantity_names(tick.went_stale) {
                *self.counts.went_stale.entry(name).or_default() += 1;
            }
            out.went_stale |= tick.went_stale;
            out.states.push(tick.state);
        }
        self.counts.published += out.states.len() as u64;
    }
}
