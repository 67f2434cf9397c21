//! The input gate: what the daemon accepts from `ship_state`, `wave_field`, `wave_record` and
//! `wave_scan`, and why it
//! rejects the rest. Pure (no clock, no I/O): the runtime hands it each received payload with
//! its publisher's id and gets back an accepted value or a [`Reject`] reason, counted per
//! stream and reason for the status.
//!
//! Rules, for both streams unless said otherwise:
//! - the version must be this build's; every number finite; a wave field has 1 to
//!   [`MAX_WAVE_COMPONENTS`] components, each valid ([`WaveFieldJson::validate`]); a wave
//!   record at most [`MAX_WAVE_SAMPLES`] samples (`too_many_components`), in time order and not
//!   after its batch time (`invalid`, [`WaveRecord::validate`]); a wave scan at most
//!   [`msg::MAX_SCAN_RAYS`] rays and [`msg::MAX_SCAN_VALUES`] values (`too_many_components`), its
//!   geometry, ray poses and values finite (`not_finite`) and within their bounds
//!   (`out_of_range`), its ray times ascending, not after its `t` and within a minute of it, its
//!   rays within its rotation (`invalid`, [`WaveScan::validate`]);
//! - per publisher, `seq` must increase: an equal one is `seq_repeated`, a smaller one
//!   `seq_backwards`; a new publisher (restarted, or a second source) starts its own count;
//! - a ship state more than `max_time_jump` (s) from the latest accepted one, or going back in
//!   time, is a `time_outlier`; a wave field in effect from more than `max_time_jump` after the
//!   latest ship state is one too. When a *new* publisher's first message is far away in time,
//!   or [`RESYNC_AFTER`] consecutive outliers agree with one another, the gate *resynchronises*:
//!   it accepts the message and tells the caller to start over from it (the old time line is
//!   gone: a replay restarted, a clock reset), rather than rejecting forever;
//! - a ship state whose position or heading moved further since the latest accepted one than
//!   the ship can in that time ([`Plausibility`]: speed and yaw rate with slacks; yaw is
//!   unwrapped by contract, so a heading wrapped at ±π is a jump too) is `implausible`. If the
//!   jump persists ([`Plausibility::confirm_after`] states in a row consistent with one another:
//!   a GNSS reset, a re-datum) the gate resynchronises on it, so the frame is anchored afresh
//!   rather than stretched across the jump;
//! - a ship state further ahead than [`Plausibility::max_ahead`] of the latest accepted one (or,
//!   live, of the daemon's clock) is *held*, not accepted: a single future stamp must never
//!   advance the time line. The next state decides: one continuing from it releases both
//!   ([`Accepted::AfterHeld`]: a real gap in the stream), one continuing from the latest
//!   accepted state discards it (`time_outlier`).
//!
//! A refused state is never fed to the model; the tick after it is flagged `degraded`.

use std::collections::BTreeMap;

use shipcast_core::waves;
use shipcast_msg::{
    self as msg, MAX_WAVE_COMPONENTS, MAX_WAVE_SAMPLES, REJECT_REASON_COUNT, SHIP_STATE_VERSION,
    ShipState, ShipStateJson, ValidationError, WAVE_FIELD_VERSION, WAVE_RECORD_VERSION,
    WAVE_SCAN_VERSION, WaveField, WaveFieldJson, WaveRecord, WaveRecordJson, WaveScan,
    WaveScanJson,
};

/// Consecutive mutually consistent time outliers after which the gate follows them.
pub const RESYNC_AFTER: u32 = 4;

/// Publishers whose `seq` the gate remembers, over all streams: the least recently heard of
/// is forgotten beyond this (iceoryx2 allows 4 publishers per service; restarted publishers
/// get new ids, so without a bound the map would grow for as long as the daemon runs). A
/// forgotten publisher that comes back starts its own count again, like a new one.
pub const MAX_TRACKED_PUBLISHERS: usize = 64;

/// Why a message was rejected; the discriminant indexes [`msg::REJECT_REASONS`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Reject {
    NotFinite = 0,
    UnknownVersion = 1,
    SeqRepeated = 2,
    SeqBackwards = 3,
    TimeOutlier = 4,
    NoComponents = 5,
    TooManyComponents = 6,
    Invalid = 7,
    OutOfRange = 8,
    Implausible = 9,
}

impl Reject {
    /// The reason's name in the status (`not_finite`, …).
    pub fn as_str(self) -> &'static str {
        msg::REJECT_REASONS[self as usize]
    }

    fn of(e: &ValidationError) -> Self {
        match e {
            ValidationError::NotFinite { .. } => Reject::NotFinite,
            ValidationError::UnknownVersion { .. } => Reject::UnknownVersion,
            ValidationError::TooManyComponents { .. } | ValidationError::TooManySamples { .. } => {
                Reject::TooManyComponents
            }
            ValidationError::OutOfRange { .. } => Reject::OutOfRange,
            _ => Reject::Invalid,
        }
    }
}

/// A rejection with the message's detail ("roll is NaN"), for the throttled log.
#[derive(Debug, Clone, PartialEq)]
pub struct Rejection {
    pub reason: Reject,
    pub detail: String,
}

fn reject(reason: Reject, detail: impl Into<String>) -> Rejection {
    Rejection {
        reason,
        detail: detail.into(),
    }
}

/// Accepted and rejected counts of one stream.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Counts {
    pub accepted: u64,
    pub rejected: [u64; REJECT_REASON_COUNT],
}

/// What the gate says about an accepted message.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Accepted {
    /// In line with what came before.
    InLine,
    /// Accepted as the start of a new time line: the caller starts over (warm-up, frame).
    Resync,
    /// Held: further ahead than [`Plausibility::max_ahead`]; the next state decides. Not
    /// accepted yet (the caller does nothing with it).
    Held,
    /// In line with a held state, which is accepted too: the caller takes the held state
    /// first, then this one (a real gap in the stream, not a single future stamp).
    AfterHeld(ShipState),
}

/// `[inputs]`: how far a ship can move between two states. A state beyond these from the
/// latest accepted one is `implausible` (position, heading) or held (time ahead).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plausibility {
    /// Fastest the ship moves over ground (m/s).
    pub max_speed: f64,
    /// Fastest it turns (rad/s).
    pub max_yaw_rate: f64,
    /// Position noise allowed on top of `max_speed · dt` (m): GNSS jitter.
    pub position_slack: f64,
    /// Heading noise allowed on top of `max_yaw_rate · dt` (rad).
    pub yaw_slack: f64,
    /// A state further ahead than this (s) of the latest accepted one (live: of the daemon's
    /// clock) is held until the next state confirms it.
    pub max_ahead: f64,
    /// Consecutive mutually consistent implausible states after which the gate follows them
    /// (a new time line).
    pub confirm_after: u32,
}

impl Default for Plausibility {
    /// 25 m/s (49 kn), 10 °/s, 10 m, 5°, 2 s, [`RESYNC_AFTER`] states.
    fn default() -> Self {
        Self {
            max_speed: 25.0,
            max_yaw_rate: 10f64.to_radians(),
            position_slack: 10.0,
            yaw_slack: 5f64.to_radians(),
            max_ahead: 2.0,
            confirm_after: RESYNC_AFTER,
        }
    }
}

/// The pose of a ship state, for the plausibility checks: its time, and its position and yaw
/// where valid (with the time each was last valid).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Anchor {
    t: f64,
    xy: Option<(f64, f64, f64)>,
    yaw: Option<(f64, f64)>,
}

impl Anchor {
    fn of(m: &ShipState) -> Self {
        Self {
            t: m.t,
            xy: (m.validity & msg::validity::POSITION_XY != 0).then_some((m.t, m.x, m.y)),
            yaw: (m.validity & msg::validity::YAW != 0).then_some((m.t, m.yaw)),
        }
    }

    /// This anchor moved on to `m` (its pose where `m`'s is valid, the older one kept where
    /// not).
    fn to(self, m: &ShipState) -> Self {
        let next = Self::of(m);
        Self {
            t: m.t,
            xy: next.xy.or(self.xy),
            yaw: next.yaw.or(self.yaw),
        }
    }

    /// Why `m` cannot follow this anchor, if it cannot: position or heading further than the
    /// ship can move in the time between.
    fn jump(&self, m: &ShipState, p: &Plausibility) -> Option<String> {
        if let Some((t0, x0, y0)) = self.xy
            && m.validity & msg::validity::POSITION_XY != 0
        {
            let dt = (m.t - t0).abs();
            let moved = (m.x - x0).hypot(m.y - y0);
            let most = p.max_speed * dt + p.position_slack;
            if moved > most {
                return Some(format!(
                    "position moved {moved:.1} m in {dt:.3} s (at most {most:.1} m: inputs.max_speed_mps {} m/s, inputs.position_slack_m {} m)",
                    p.max_speed, p.position_slack
                ));
            }
        }
        if let Some((t0, yaw0)) = self.yaw
            && m.validity & msg::validity::YAW != 0
        {
            let dt = (m.t - t0).abs();
            let turned = (m.yaw - yaw0).abs();
            let most = p.max_yaw_rate * dt + p.yaw_slack;
            if turned > most {
                return Some(format!(
                    "yaw moved {:.1}° in {dt:.3} s (at most {:.1}°: inputs.max_yaw_rate_dps {:.1} °/s, inputs.yaw_slack_deg {:.1}°; yaw is unwrapped)",
                    turned.to_degrees(),
                    most.to_degrees(),
                    p.max_yaw_rate.to_degrees(),
                    p.yaw_slack.to_degrees()
                ));
            }
        }
        None
    }
}

/// The gate's memory.
#[derive(Debug, Clone, Default)]
pub struct Gate {
    /// Largest accepted distance in data time from the latest ship state (s).
    pub max_time_jump: f64,
    /// Per stream and publisher: the last accepted `seq` and when (a counter of accepted
    /// messages) the publisher was last heard of.
    last_seq: BTreeMap<(Stream, u128), (u64, u64)>,
    /// Messages accepted: the clock of `last_seq`.
    heard: u64,
    pub plausibility: Plausibility,
    /// The latest accepted ship state's time and last valid pose.
    last_ship: Option<Anchor>,
    last_ship_publisher: Option<u128>,
    /// A run of mutually consistent outliers (time or pose): the latest of them and how many.
    outliers: Option<(Anchor, u32)>,
    /// A state further ahead than `max_ahead`, waiting for the next one to decide.
    held: Option<(ShipState, u128)>,
    /// The held state discarded by the latest ship state, not yet taken for the log.
    discarded: Option<Rejection>,
    pub ship_state: Counts,
    pub wave_field: Counts,
    pub wave_record: Counts,
    pub wave_scan: Counts,
    /// Rejections since the caller last took them ([`Gate::take_rejected`]).
    rejected_since: u64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Stream {
    ShipState,
    WaveField,
    WaveRecord,
    WaveScan,
}

impl Gate {
    /// A gate with the default [`Plausibility`].
    pub fn new(max_time_jump: f64) -> Self {
        Self::with(max_time_jump, Plausibility::default())
    }

    pub fn with(max_time_jump: f64, plausibility: Plausibility) -> Self {
        Self {
            max_time_jump,
            plausibility,
            ..Self::default()
        }
    }

    /// Rejections since the previous call (the tick's "degraded" flag).
    pub fn take_rejected(&mut self) -> u64 {
        std::mem::take(&mut self.rejected_since)
    }

    /// Publishers whose `seq` is remembered now (at most [`MAX_TRACKED_PUBLISHERS`]).
    pub fn tracked_publishers(&self) -> usize {
        self.last_seq.len()
    }

    /// Remembers `seq` as the last accepted of `publisher` on `stream`, forgetting the least
    /// recently heard publisher when the map is full.
    fn note_seq(&mut self, stream: Stream, publisher: u128, seq: u64) {
        self.heard += 1;
        let key = (stream, publisher);
        if !self.last_seq.contains_key(&key)
            && self.last_seq.len() >= MAX_TRACKED_PUBLISHERS
            && let Some(oldest) = self
                .last_seq
                .iter()
                .min_by_key(|(_, (_, heard))| *heard)
                .map(|(k, _)| *k)
        {
            self.last_seq.remove(&oldest);
        }
        self.last_seq.insert(key, (seq, self.heard));
    }

    /// Data time of the latest accepted ship state.
    pub fn latest_ship_t(&self) -> Option<f64> {
        self.last_ship.map(|a| a.t)
    }

    /// Whether a state is held waiting for the next one ([`Accepted::Held`]).
    pub fn holding(&self) -> bool {
        self.held.is_some()
    }

    fn count(
        &mut self,
        stream: Stream,
        r: Result<Accepted, Rejection>,
    ) -> Result<Accepted, Rejection> {
        let c = match stream {
            Stream::ShipState => &mut self.ship_state,
            Stream::WaveField => &mut self.wave_field,
            Stream::WaveRecord => &mut self.wave_record,
            Stream::WaveScan => &mut self.wave_scan,
        };
        match &r {
            Ok(Accepted::Held) => {}
            Ok(Accepted::AfterHeld(_)) => c.accepted += 2,
            Ok(_) => c.accepted += 1,
            Err(e) => {
                c.rejected[e.reason as usize] += 1;
                self.rejected_since += 1;
            }
        }
        r
    }

    fn check_seq(&self, stream: Stream, publisher: u128, seq: u64) -> Result<(), Rejection> {
        match self.last_seq.get(&(stream, publisher)).map(|(s, _)| *s) {
            Some(last) if seq == last => {
                Err(reject(Reject::SeqRepeated, format!("seq {seq} repeated")))
            }
            Some(last) if seq < last => Err(reject(
                Reject::SeqBackwards,
                format!("seq {seq} after {last}"),
            )),
            _ => Ok(()),
        }
    }

    /// Checks a received ship state from `publisher` (lockstep: no clock but the data).
    pub fn ship_state(&mut self, m: &ShipState, publisher: u128) -> Result<Accepted, Rejection> {
        self.ship_state_at(m, publisher, None)
    }

    /// Checks a received ship state from `publisher`; `now` is the daemon's data clock where
    /// it has one of its own (live), so a state is ahead only when ahead of it.
    pub fn ship_state_at(
        &mut self,
        m: &ShipState,
        publisher: u128,
        now: Option<f64>,
    ) -> Result<Accepted, Rejection> {
        let r = self.ship_state_inner(m, publisher, now);
        self.count(Stream::ShipState, r)
    }

    /// A held state that the next one did not confirm: counted as a time outlier.
    fn discard_held(&mut self) -> Option<Rejection> {
        let (h, _) = self.held.take()?;
        let last = self.latest_ship_t().unwrap_or(f64::NAN);
        let r = reject(
            Reject::TimeOutlier,
            format!(
                "t = {} s was {:+.3} s ahead of the latest ship state (t = {last} s) and the next state did not continue from it: discarded",
                h.t,
                h.t - last
            ),
        );
        self.count(Stream::ShipState, Err(r)).err()
    }

    /// The rejection of the held state the latest call discarded, for the caller's log.
    pub fn take_discarded(&mut self) -> Option<Rejection> {
        self.discarded.take()
    }

    fn ship_state_inner(
        &mut self,
        m: &ShipState,
        publisher: u128,
        now: Option<f64>,
    ) -> Result<Accepted, Rejection> {
        known_version(m.version, SHIP_STATE_VERSION)?;
        ShipStateJson::from(m)
            .validate()
            .map_err(|e| reject(Reject::of(&e), e.to_string()))?;
        self.check_seq(Stream::ShipState, publisher, m.seq)?;
        let Some(last) = self.last_ship else {
            return Ok(self.take(m, publisher, Accepted::InLine));
        };
        let p = self.plausibility;
        // A held state continued by this one: a real gap in the stream, both taken.
        if let Some((h, hp)) = self.held
            && hp == publisher
            && m.t > h.t
            && m.t - h.t <= p.max_ahead
            && Anchor::of(&h).jump(m, &p).is_none()
        {
            self.held = None;
            self.take(&h, hp, Accepted::InLine);
            return Ok(self.take(m, publisher, Accepted::AfterHeld(h)));
        }
        let step = m.t - last.t;
        let far = step <= 0.0 || step > self.max_time_jump;
        let jumped = if far { None } else { last.jump(m, &p) };
        if far || jumped.is_some() {
            self.discarded = self.discard_held();
            let new_publisher = self.last_ship_publisher != Some(publisher);
            // Outliers that agree with one another (each forward of the previous by at most
            // max_time_jump, and within what the ship can move) are a new time line once
            // there are enough of them.
            let run = match self.outliers {
                Some((a, n))
                    if m.t > a.t && m.t - a.t <= self.max_time_jump && a.jump(m, &p).is_none() =>
                {
                    n + 1
                }
                _ => 1,
            };
            let needed = if jumped.is_some() {
                p.confirm_after
            } else {
                RESYNC_AFTER
            };
            let follow_new_publisher = far && new_publisher && step != 0.0;
            if !follow_new_publisher && run < needed {
                let anchor = match self.outliers {
                    Some((a, _)) if run > 1 => a.to(m),
                    _ => Anchor::of(m),
                };
                self.outliers = Some((anchor, run));
                return Err(match jumped {
                    Some(why) => reject(
                        Reject::Implausible,
                        format!(
                            "t = {} s: {why} since the latest ship state (t = {} s)",
                            m.t, last.t
                        ),
                    ),
                    None => reject(
                        Reject::TimeOutlier,
                        format!(
                            "t = {} s is {step:+.3} s from the latest ship state (t = {} s); at most +{} s accepted",
                            m.t, last.t, self.max_time_jump
                        ),
                    ),
                });
            }
            return Ok(self.take(m, publisher, Accepted::Resync));
        }
        // Ahead of the stream (or, live, of the daemon's clock) by more than max_ahead: held
        // until the next state says whether it is a gap or a single future stamp.
        let reference = now.map_or(last.t, |c| c.max(last.t));
        if m.t - reference > p.max_ahead {
            self.discarded = self.discard_held();
            self.held = Some((*m, publisher));
            return Ok(Accepted::Held);
        }
        self.discarded = self.discard_held();
        Ok(self.take(m, publisher, Accepted::InLine))
    }

    /// Accepts `m` as the latest ship state.
    fn take(&mut self, m: &ShipState, publisher: u128, verdict: Accepted) -> Accepted {
        self.outliers = None;
        self.last_ship = Some(match (self.last_ship, verdict) {
            (Some(a), Accepted::InLine | Accepted::AfterHeld(_)) => a.to(m),
            _ => Anchor::of(m),
        });
        self.last_ship_publisher = Some(publisher);
        self.note_seq(Stream::ShipState, publisher, m.seq);
        if verdict == Accepted::Resync {
            // A new time line: other publishers' sequence counts no longer apply, and nothing
            // held from the old one is taken.
            self.held = None;
            self.last_seq
                .retain(|(s, p), _| *s != Stream::ShipState || *p == publisher);
        }
        verdict
    }

    /// Checks a received wave field from `publisher`; on success returns the field.
    pub fn wave_field(
        &mut self,
        m: &WaveField,
        publisher: u128,
    ) -> Result<waves::WaveField, Rejection> {
        let r = self.wave_field_inner(m, publisher);
        let counted = self.count(
            Stream::WaveField,
            r.as_ref().map(|_| Accepted::InLine).map_err(Clone::clone),
        );
        counted.and(r)
    }

    /// The checks the wave inputs share after their own: the message `valid`, its sequence,
    /// its time `t` (`what`: "scan at") not further ahead of the latest ship state than the
    /// largest time jump; then its sequence noted.
    fn wave_checks(
        &mut self,
        stream: Stream,
        publisher: u128,
        seq: u64,
        t: f64,
        what: &str,
        valid: Result<(), ValidationError>,
    ) -> Result<(), Rejection> {
        valid.map_err(|e| reject(Reject::of(&e), e.to_string()))?;
        self.check_seq(stream, publisher, seq)?;
        if let Some(last) = self.latest_ship_t()
            && t > last + self.max_time_jump
        {
            return Err(reject(
                Reject::TimeOutlier,
                format!(
                    "{what} t = {t} s, more than {} s after the latest ship state (t = {last} s)",
                    self.max_time_jump
                ),
            ));
        }
        self.note_seq(stream, publisher, seq);
        Ok(())
    }

    fn wave_field_inner(
        &mut self,
        m: &WaveField,
        publisher: u128,
    ) -> Result<waves::WaveField, Rejection> {
        known_version(m.version, WAVE_FIELD_VERSION)?;
        if m.count as usize > MAX_WAVE_COMPONENTS {
            return Err(reject(
                Reject::TooManyComponents,
                format!("count {} exceeds {MAX_WAVE_COMPONENTS}", m.count),
            ));
        }
        if m.count == 0 {
            return Err(reject(Reject::NoComponents, "no components"));
        }
        let valid = m.validate();
        self.wave_checks(
            Stream::WaveField,
            publisher,
            m.seq,
            m.t,
            "in effect from",
            valid,
        )?;
        Ok(waves::WaveField::from(&WaveFieldJson::from(m)))
    }

    /// Checks a received wave-sensor record from `publisher`; on success returns its JSON twin
    /// (for the window and the recording).
    pub fn wave_record(
        &mut self,
        m: &WaveRecord,
        publisher: u128,
    ) -> Result<WaveRecordJson, Rejection> {
        let r = self.wave_record_inner(m, publisher);
        let counted = self.count(
            Stream::WaveRecord,
            r.as_ref().map(|_| Accepted::InLine).map_err(Clone::clone),
        );
        counted.and(r)
    }

    fn wave_record_inner(
        &mut self,
        m: &WaveRecord,
        publisher: u128,
    ) -> Result<WaveRecordJson, Rejection> {
        known_version(m.version, WAVE_RECORD_VERSION)?;
        if m.count as usize > MAX_WAVE_SAMPLES {
            return Err(reject(
                Reject::TooManyComponents,
                format!("count {} exceeds {MAX_WAVE_SAMPLES} samples", m.count),
            ));
        }
        let valid = m.validate();
        self.wave_checks(Stream::WaveRecord, publisher, m.seq, m.t, "batch at", valid)?;
        Ok(WaveRecordJson::from(m))
    }

    /// Checks a received wave-radar scan sector from `publisher`; on success returns its JSON
    /// twin (for the radar's window and the recording).
    pub fn wave_scan(&mut self, m: &WaveScan, publisher: u128) -> Result<WaveScanJson, Rejection> {
        let r = self.wave_scan_inner(m, publisher);
        let counted = self.count(
            Stream::WaveScan,
            r.as_ref().map(|_| Accepted::InLine).map_err(Clone::clone),
        );
        counted.and(r)
    }

    fn wave_scan_inner(
        &mut self,
        m: &WaveScan,
        publisher: u128,
    ) -> Result<WaveScanJson, Rejection> {
        known_version(m.version, WAVE_SCAN_VERSION)?;
        let valid = m.validate();
        self.wave_checks(Stream::WaveScan, publisher, m.seq, m.t, "scan at", valid)?;
        Ok(WaveScanJson::from(m))
    }
}

/// Fails unless a message's version is the one this build reads.
fn known_version(found: u32, reads: u32) -> Result<(), Rejection> {
    if found == reads {
        return Ok(());
    }
    Err(reject(
        Reject::UnknownVersion,
        format!("version {found} (this build reads {reads})"),
    ))
}

#[cfg(test)]
mod tests;
