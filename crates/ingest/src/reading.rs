//! What one sentence or telegram says ([`Reading`]: a time stamp and the quantities it
//! measured, already in shipcast's units and signs), and why one was refused ([`Rejected`],
//! counted by [`Kind`]).
//!
//! Every conversion from a format's own convention happens in the decoder of that format
//! ([`crate::sentence`], [`crate::binary`]); from here on there is one convention, the daemon's
//! (`docs/voyage-format.md`): SI units and radians, roll positive starboard down, pitch positive
//! bow down, heave and vertical velocity positive up, yaw rate positive to port
//! (counter-clockwise seen from above), body sway positive to port.

/// When a reading was measured, as far as its format says.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Stamp {
    /// A full UTC time (s since 1970): a binary telegram's own clock, or an IEC 61162-450 tag
    /// block's `c:` for a sentence without a time of its own.
    Unix(f64),
    /// A UTC time of day (s since midnight, e.g. GGA's `hhmmss.ss`), resolved to a date by
    /// [`crate::clock::Clock`].
    TimeOfDay(f64),
    /// The format carries no time (HDT, PSXN, the EM 3000 telegram): the arrival time is used.
    None,
}

/// One measured quantity, in shipcast's units and signs (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Measured {
    /// Geodetic position (degrees, north and east positive).
    Position { lat_deg: f64, lon_deg: f64 },
    /// Course (degrees true, clockwise from north) and speed (m/s) over ground.
    CourseSpeed { cog_deg: f64, sog: f64 },
    /// Speed over ground in body axes (m/s): `u` forward, `v` to port (VBW's ground speeds).
    BodyGroundSpeed { u: f64, v: f64 },
    /// True heading (degrees, clockwise from north).
    Heading { deg: f64 },
    /// Roll and pitch (rad).
    Attitude { roll: f64, pitch: f64 },
    /// Heave (m, up).
    Heave { z: f64 },
    /// Vertical velocity (m/s, up).
    VerticalVelocity { w: f64 },
    /// Roll and pitch rates (rad/s, about body x and body y).
    RollPitchRate { p: f64, q: f64 },
    /// Yaw rate (rad/s, positive to port).
    YawRate { r: f64 },
    /// A full UTC date and time (s since 1970) of the same instant as the reading's
    /// time of day (RMC's date, ZDA): what resolves later times of day.
    Date { unix: f64 },
}

/// What one sentence or telegram said.
#[derive(Debug, Clone, PartialEq)]
pub struct Reading {
    /// The format, e.g. `"GGA"`, `"PSXN,23"`, `"seapath23"` (counted by it).
    pub format: &'static str,
    /// The sending station's IEC 61162-450 source (`s:` of the tag block), if any.
    pub source: Option<String>,
    /// The tag block's line count (`n:`), which says when datagrams were lost.
    pub line: Option<u64>,
    /// The tag block's time (`c:`, s since 1970): when the datagram was sent, which puts a
    /// time of day on its date before the sensors have given a full time.
    pub sent_unix: Option<f64>,
    pub stamp: Stamp,
    pub values: Vec<Measured>,
}

impl Reading {
    /// A reading from no IEC 61162-450 datagram (its tag block's fields are filled in by
    /// whoever has it).
    pub fn new(format: &'static str, stamp: Stamp, values: Vec<Measured>) -> Self {
        Self {
            format,
            source: None,
            line: None,
            sent_unix: None,
            stamp,
            values,
        }
    }
}

/// The kinds of bad input, each counted apart (the ingest's report and log).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Kind {
    /// The checksum (of a sentence, a tag block or a telegram) does not match.
    Checksum,
    /// Cut short: no checksum, no end of line, fewer fields or bytes than the format has.
    Truncated,
    /// Not a sentence or telegram at all, or a field that is not a number where one must be.
    Garbled,
    /// A talker identifier IEC 61162-1 does not assign.
    UnknownTalker,
    /// A field outside what the quantity can be (latitude 91°, heading 400°, roll 120°).
    OutOfRange,
    /// The sensor itself says the data are invalid (no fix, status V, quality 0).
    Invalid,
    /// Earlier than the previous reading of the same quantity.
    OutOfOrder,
}

impl Kind {
    /// Every kind, in report order.
    pub const ALL: [Kind; 7] = [
        Kind::Checksum,
        Kind::Truncated,
        Kind::Garbled,
        Kind::UnknownTalker,
        Kind::OutOfRange,
        Kind::Invalid,
        Kind::OutOfOrder,
    ];

    /// The kind's name in reports and logs.
    pub fn name(self) -> &'static str {
        match self {
            Kind::Checksum => "checksum",
            Kind::Truncated => "truncated",
            Kind::Garbled => "garbled",
            Kind::UnknownTalker => "unknown_talker",
            Kind::OutOfRange => "out_of_range",
            Kind::Invalid => "invalid",
            Kind::OutOfOrder => "out_of_order",
        }
    }
}

/// A refused sentence or telegram: its kind and what was wrong, naming the field.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{what}")]
pub struct Rejected {
    pub kind: Kind,
    pub what: String,
}

impl Rejected {
    pub fn new(kind: Kind, what: impl Into<String>) -> Self {
        Self {
            kind,
            what: what.into(),
        }
    }
}

/// `value` if within `[lo, hi]`, otherwise an out-of-range rejection naming `field` of
/// `format`.
pub fn within(format: &str, field: &str, value: f64, lo: f64, hi: f64) -> Result<f64, Rejected> {
    if (lo..=hi).contains(&value) {
        Ok(value)
    } else {
        Err(Rejected::new(
            Kind::OutOfRange,
            format!("{format}: {field} = {value} is outside [{lo}, {hi}]"),
        ))
    }
}
