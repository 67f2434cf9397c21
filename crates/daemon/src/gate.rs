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
//!   gone: a replay restarted, a clock reset), rather than rejecting forever.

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
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Accepted {
    /// In line with what came before.
    InLine,
    /// Accepted as the start of a new time line: the caller starts over (warm-up, frame).
    Resync,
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
    last_ship_t: Option<f64>,
    last_ship_publisher: Option<u128>,
    outliers: Option<(f64, u32)>,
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
    pub fn new(max_time_jump: f64) -> Self {
        Self {
            max_time_jump,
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
        self.last_ship_t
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

    /// Checks a received ship state from `publisher`.
    pub fn ship_state(&mut self, m: &ShipState, publisher: u128) -> Result<Accepted, Rejection> {
        let r = self.ship_state_inner(m, publisher);
        self.count(Stream::ShipState, r)
    }

    fn ship_state_inner(&mut self, m: &ShipState, publisher: u128) -> Result<Accepted, Rejection> {
        if m.version != SHIP_STATE_VERSION {
            return Err(reject(
                Reject::UnknownVersion,
                format!(
                    "version {} (this build reads {SHIP_STATE_VERSION})",
                    m.version
                ),
            ));
        }
        ShipStateJson::from(m)
            .validate()
            .map_err(|e| reject(Reject::of(&e), e.to_string()))?;
        self.check_seq(Stream::ShipState, publisher, m.seq)?;
        let mut verdict = Accepted::InLine;
        if let Some(last) = self.last_ship_t {
            let jump = m.t - last;
            let far = jump <= 0.0 || jump > self.max_time_jump;
            if far {
                let new_publisher = self.last_ship_publisher != Some(publisher);
                // Outliers that agree with one another (each within max_time_jump of the
                // previous, forward) are a new time line once there are RESYNC_AFTER of them.
                let run = match self.outliers {
                    Some((t, n)) if m.t > t && m.t - t <= self.max_time_jump => n + 1,
                    _ => 1,
                };
                if !(new_publisher && jump != 0.0) && run < RESYNC_AFTER {
                    self.outliers = Some((m.t, run));
                    return Err(reject(
                        Reject::TimeOutlier,
                        format!(
                            "t = {} s is {jump:+.3} s from the latest ship state (t = {last} s); at most +{} s accepted",
                            m.t, self.max_time_jump
                        ),
                    ));
                }
                verdict = Accepted::Resync;
            }
        }
        self.outliers = None;
        self.last_ship_t = Some(m.t);
        self.last_ship_publisher = Some(publisher);
        self.note_seq(Stream::ShipState, publisher, m.seq);
        if verdict == Accepted::Resync {
            // A new time line: other publishers' sequence counts no longer apply.
            self.last_seq
                .retain(|(s, p), _| *s != Stream::ShipState || *p == publisher);
        }
        Ok(verdict)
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

    fn wave_field_inner(
        &mut self,
        m: &WaveField,
        publisher: u128,
    ) -> Result<waves::WaveField, Rejection> {
        if m.version != WAVE_FIELD_VERSION {
            return Err(reject(
                Reject::UnknownVersion,
                format!(
                    "version {} (this build reads {WAVE_FIELD_VERSION})",
                    m.version
                ),
            ));
        }
        if m.count as usize > MAX_WAVE_COMPONENTS {
            return Err(reject(
                Reject::TooManyComponents,
                format!("count {} exceeds {MAX_WAVE_COMPONENTS}", m.count),
            ));
        }
        if m.count == 0 {
            return Err(reject(Reject::NoComponents, "no components"));
        }
        m.validate()
            .map_err(|e| reject(Reject::of(&e), e.to_string()))?;
        self.check_seq(Stream::WaveField, publisher, m.seq)?;
        if let Some(last) = self.last_ship_t
            && m.t > last + self.max_time_jump
        {
            return Err(reject(
                Reject::TimeOutlier,
                format!(
                    "in effect from t = {} s, more than {} s after the latest ship state (t = {last} s)",
                    m.t, self.max_time_jump
                ),
            ));
        }
        self.note_seq(Stream::WaveField, publisher, m.seq);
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
        if m.version != WAVE_RECORD_VERSION {
            return Err(reject(
                Reject::UnknownVersion,
                format!(
                    "version {} (this build reads {WAVE_RECORD_VERSION})",
                    m.version
                ),
            ));
        }
        if m.count as usize > MAX_WAVE_SAMPLES {
            return Err(reject(
                Reject::TooManyComponents,
                format!("count {} exceeds {MAX_WAVE_SAMPLES} samples", m.count),
            ));
        }
        m.validate()
            .map_err(|e| reject(Reject::of(&e), e.to_string()))?;
        self.check_seq(Stream::WaveRecord, publisher, m.seq)?;
        if let Some(last) = self.last_ship_t
            && m.t > last + self.max_time_jump
        {
            return Err(reject(
                Reject::TimeOutlier,
                format!(
                    "batch at t = {} s, more than {} s after the latest ship state (t = {last} s)",
                    m.t, self.max_time_jump
                ),
            ));
        }
        self.note_seq(Stream::WaveRecord, publisher, m.seq);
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
        if m.version != WAVE_SCAN_VERSION {
            return Err(reject(
                Reject::UnknownVersion,
                format!(
                    "version {} (this build reads {WAVE_SCAN_VERSION})",
                    m.version
                ),
            ));
        }
        m.validate()
            .map_err(|e| reject(Reject::of(&e), e.to_string()))?;
        self.check_seq(Stream::WaveScan, publisher, m.seq)?;
        if let Some(last) = self.last_ship_t
            && m.t > last + self.max_time_jump
        {
            return Err(reject(
                Reject::TimeOutlier,
                format!(
                    "scan at t = {} s, more than {} s after the latest ship state (t = {last} s)",
                    m.t, self.max_time_jump
                ),
            ));
        }
        self.note_seq(Stream::WaveScan, publisher, m.seq);
        Ok(WaveScanJson::from(m))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn state(seq: u64, t: f64) -> ShipState {
        ShipState {
            seq,
            t,
            validity: msg::validity::ALL,
            ..ShipState::default()
        }
    }

    fn field(seq: u64, n: u32) -> WaveField {
        let mut f = WaveField {
            seq,
            count: n,
            ..WaveField::default()
        };
        for c in f.components.iter_mut().take(n as usize) {
            *c = msg::WaveComponent {
                amplitude: 0.5,
                omega: 0.6,
                k: 0.6 * 0.6 / 9.81,
                direction: 0.3,
                phase: 1.0,
            };
        }
        f
    }

    #[test]
    fn each_reason_is_counted() {
        let mut g = Gate::new(5.0);
        assert_eq!(g.ship_state(&state(0, 0.0), 1), Ok(Accepted::InLine));
        assert_eq!(g.ship_state(&state(1, 0.5), 1), Ok(Accepted::InLine));
        let r = |g: &mut Gate, m: ShipState| g.ship_state(&m, 1).unwrap_err().reason;
        assert_eq!(r(&mut g, state(1, 1.0)), Reject::SeqRepeated);
        assert_eq!(r(&mut g, state(0, 1.0)), Reject::SeqBackwards);
        assert_eq!(r(&mut g, state(2, 100.0)), Reject::TimeOutlier);
        assert_eq!(r(&mut g, state(3, 0.25)), Reject::TimeOutlier);
        assert_eq!(
            r(
                &mut g,
                ShipState {
                    roll: f64::NAN,
                    ..state(4, 1.0)
                }
            ),
            Reject::NotFinite
        );
        assert_eq!(
            r(
                &mut g,
                ShipState {
                    version: 9,
                    ..state(5, 1.0)
                }
            ),
            Reject::UnknownVersion
        );
        assert_eq!(g.ship_state(&state(6, 1.0), 1), Ok(Accepted::InLine));
        let counts = g.ship_state;
        assert_eq!(counts.accepted, 3);
        assert_eq!(counts.rejected, [1, 1, 1, 1, 2, 0, 0, 0, 0]);
        assert_eq!(g.take_rejected(), 6);
        assert_eq!(g.take_rejected(), 0);

        let w = |g: &mut Gate, m: WaveField| g.wave_field(&m, 2).map(|_| ()).unwrap_err().reason;
        assert_eq!(w(&mut g, field(0, 0)), Reject::NoComponents);
        assert_eq!(
            w(
                &mut g,
                WaveField {
                    count: 9999,
                    ..field(0, 3)
                }
            ),
            Reject::TooManyComponents
        );
        let mut neg = field(0, 3);
        neg.components[1].omega = -1.0;
        assert_eq!(w(&mut g, neg), Reject::Invalid);
        assert!(g.wave_field(&field(0, 3), 2).is_ok());
        assert_eq!(w(&mut g, field(0, 3)), Reject::SeqRepeated);
        assert_eq!(
            w(
                &mut g,
                WaveField {
                    t: 50.0,
                    ..field(1, 3)
                }
            ),
            Reject::TimeOutlier
        );
        assert_eq!(g.wave_field.accepted, 1);
        assert_eq!(g.wave_field.rejected, [0, 0, 1, 0, 1, 1, 1, 1, 0]);
    }

    fn record(seq: u64, t: f64, n: usize) -> WaveRecord {
        let mut r = WaveRecord {
            seq,
            t,
            count: n as u32,
            ..WaveRecord::default()
        };
        for (i, s) in r.samples.iter_mut().take(n).enumerate() {
            *s = msg::WaveSample {
                t: t - 0.25 * (n - 1 - i) as f64,
                x: 10.0,
                y: -3.0,
                eta: 0.4,
            };
        }
        r
    }

    #[test]
    fn wave_records_are_gated_like_the_other_inputs() {
        let mut g = Gate::new(5.0);
        g.ship_state(&state(0, 10.0), 1).unwrap();
        let w = |g: &mut Gate, m: WaveRecord| g.wave_record(&m, 3).unwrap_err().reason;
        let ok = g.wave_record(&record(0, 10.0, 2), 3).unwrap();
        assert_eq!(ok.samples.len(), 2);
        // An empty batch keeps the cadence: accepted.
        assert!(g.wave_record(&record(1, 10.5, 0), 3).is_ok());
        assert_eq!(w(&mut g, record(1, 11.0, 2)), Reject::SeqRepeated);
        assert_eq!(w(&mut g, record(0, 11.0, 2)), Reject::SeqBackwards);
        let mut nan = record(2, 11.0, 2);
        nan.samples[1].eta = f64::NAN;
        assert_eq!(w(&mut g, nan), Reject::NotFinite);
        assert_eq!(
            w(
                &mut g,
                WaveRecord {
                    version: 7,
                    ..record(2, 11.0, 2)
                }
            ),
            Reject::UnknownVersion
        );
        assert_eq!(
            w(
                &mut g,
                WaveRecord {
                    count: 65,
                    ..record(2, 11.0, 2)
                }
            ),
            Reject::TooManyComponents
        );
        let mut late = record(2, 11.0, 2);
        late.samples[1].t = 11.5; // after the batch's time
        assert_eq!(w(&mut g, late), Reject::Invalid);
        assert_eq!(w(&mut g, record(2, 60.0, 2)), Reject::TimeOutlier);
        assert!(g.wave_record(&record(3, 11.0, 2), 3).is_ok());
        assert_eq!(g.wave_record.accepted, 3);
        assert_eq!(g.wave_record.rejected, [1, 1, 1, 1, 1, 0, 1, 1, 0]);
        assert_eq!(g.take_rejected(), 7);
    }

    fn scan(seq: u64, t: f64) -> WaveScan {
        let rays = 4;
        let mut json = msg::WaveScanJson {
            version: WAVE_SCAN_VERSION,
            seq,
            t,
            kind: shipcast_core::waves::radar::ReturnKind::Tilt,
            rotation: seq,
            first_ray: 0,
            rotation_rays: rays,
            height_m: 25.0,
            range_min_m: 300.0,
            range_cell_m: 7.5,
            cells: 3,
            rays: Vec::new(),
        };
        for i in 0..rays {
            json.rays.push(msg::ScanRayJson {
                t: t - 0.1 * f64::from(rays - 1 - i),
                bearing: 0.1 * f64::from(i),
                azimuth: -0.1 * f64::from(i),
                x: 10.0,
                y: -3.0,
                values: vec![0.2, 0.0, 0.4],
                shadowed: vec![1],
            });
        }
        WaveScan::try_from(&json).unwrap()
    }

    /// Scans: every reason named and counted, a good scan's twin handed on with its shadowed
    /// cell; never a panic on a payload whose counts lie.
    #[test]
    fn wave_scans_are_gated_like_the_other_inputs() {
        let mut g = Gate::new(5.0);
        g.ship_state(&state(0, 10.0), 1).unwrap();
        let w = |g: &mut Gate, m: WaveScan| g.wave_scan(&m, 4).unwrap_err();
        let ok = g.wave_scan(&scan(0, 10.0), 4).unwrap();
        assert_eq!(ok.rays.len(), 4);
        assert_eq!(ok.rays[2].shadowed, vec![1]);
        assert_eq!(w(&mut g, scan(0, 10.2)).reason, Reject::SeqRepeated);
        let mut nan = scan(1, 10.2);
        nan.rays[2].x = f64::NAN;
        let e = w(&mut g, nan);
        assert_eq!(
            (e.reason, e.detail.as_str()),
            (Reject::NotFinite, "rays[2].x is NaN")
        );
        let mut inf = scan(1, 10.2);
        inf.values[4] = f32::INFINITY;
        let e = w(&mut g, inf);
        assert_eq!(e.reason, Reject::NotFinite);
        assert!(e.detail.contains("rays[1].values[1]"), "{}", e.detail);
        let mut far = scan(1, 10.2);
        far.rays[0].azimuth = 90.0; // degrees sent as radians
        assert_eq!(w(&mut g, far).reason, Reject::OutOfRange);
        let mut back = scan(1, 10.2);
        back.rays[3].t = back.rays[2].t;
        let e = w(&mut g, back);
        assert_eq!(e.reason, Reject::Invalid);
        assert!(e.detail.starts_with("rays[3].t"), "{}", e.detail);
        assert_eq!(
            w(
                &mut g,
                WaveScan {
                    version: 3,
                    ..scan(1, 10.2)
                }
            )
            .reason,
            Reject::UnknownVersion
        );
        assert_eq!(
            w(
                &mut g,
                WaveScan {
                    ray_count: 500,
                    ..scan(1, 10.2)
                }
            )
            .reason,
            Reject::TooManyComponents
        );
        assert_eq!(
            w(
                &mut g,
                WaveScan {
                    cell_count: u32::MAX,
                    ..scan(1, 10.2)
                }
            )
            .reason,
            Reject::TooManyComponents
        );
        assert_eq!(
            w(
                &mut g,
                WaveScan {
                    kind: 7,
                    ..scan(1, 10.2)
                }
            )
            .reason,
            Reject::Invalid
        );
        assert_eq!(w(&mut g, scan(1, 60.0)).reason, Reject::TimeOutlier);
        assert!(g.wave_scan(&scan(1, 10.5), 4).is_ok());
        assert_eq!(g.wave_scan.accepted, 2);
        assert_eq!(g.wave_scan.rejected, [2, 1, 1, 0, 1, 0, 2, 2, 1]);
    }

    proptest! {
        /// Scan payloads with arbitrary counts, kinds, times and values: never a panic, and
        /// what is accepted validates as a twin.
        #[test]
        fn arbitrary_wave_scans(msgs in proptest::collection::vec(
            (0u32..300, 0u32..20_000, 0u32..3, any_f64(), any_f64(), 0usize..msg::MAX_SCAN_VALUES), 1..20)) {
            let mut g = Gate::new(5.0);
            g.ship_state(&state(0, 10.0), 1).unwrap();
            for (seq, (rays, cells, kind, t, v, at)) in msgs.iter().enumerate() {
                let mut m = scan(seq as u64, 10.0);
                m.ray_count = *rays;
                m.cell_count = *cells;
                m.kind = *kind;
                m.rays[0].t = *t;
                m.values[*at] = *v as f32;
                if let Ok(j) = g.wave_scan(&m, 2) {
                    prop_assert!(j.validate().is_ok());
                }
            }
        }
    }

    #[test]
    fn a_new_publisher_may_start_a_new_time_line() {
        let mut g = Gate::new(5.0);
        for i in 0..10 {
            g.ship_state(&state(i, i as f64 * 0.5), 1).unwrap();
        }
        // The publisher restarts (new id) from t = 0 with seq 0: a resync, not a rejection.
        assert_eq!(g.ship_state(&state(0, 0.0), 2), Ok(Accepted::Resync));
        assert_eq!(g.ship_state(&state(1, 0.5), 2), Ok(Accepted::InLine));
        // A restarted publisher continuing the time line is simply in line.
        assert_eq!(g.ship_state(&state(0, 1.0), 3), Ok(Accepted::InLine));
    }

    #[test]
    fn consistent_outliers_become_the_new_time_line() {
        let mut g = Gate::new(5.0);
        g.ship_state(&state(0, 1000.0), 1).unwrap();
        // The first message was far off (a clock glitch); the real ones start at 0.
        for i in 1..RESYNC_AFTER as u64 {
            assert_eq!(
                g.ship_state(&state(i, i as f64 * 0.5), 1)
                    .unwrap_err()
                    .reason,
                Reject::TimeOutlier
            );
        }
        assert_eq!(
            g.ship_state(&state(RESYNC_AFTER as u64, RESYNC_AFTER as f64 * 0.5), 1),
            Ok(Accepted::Resync)
        );
    }

    /// Restarted publishers (new ids) by the thousand: the sequence map stays bounded, and
    /// the publishers heard of recently still have their `seq` checked.
    #[test]
    fn the_sequence_map_is_bounded() {
        let mut g = Gate::new(5.0);
        for p in 0..10_000u128 {
            let t = p as f64 * 0.01;
            g.ship_state(&state(0, t), p).unwrap();
            g.wave_record(&record(0, t, 1), p).unwrap();
            assert!(g.tracked_publishers() <= MAX_TRACKED_PUBLISHERS);
        }
        assert_eq!(g.tracked_publishers(), MAX_TRACKED_PUBLISHERS);
        // The latest publisher is remembered: its repeat is still caught.
        assert_eq!(
            g.ship_state(&state(0, 100.5), 9_999).unwrap_err().reason,
            Reject::SeqRepeated
        );
    }

    /// Finite but physically absurd inputs (the issue's 1e38 m wave, a roll of 4 rad, a
    /// direction in degrees): rejected as `out_of_range`, the detail naming field and bounds.
    #[test]
    fn out_of_range_inputs_are_rejected_with_a_named_reason() {
        let mut g = Gate::new(5.0);
        g.ship_state(&state(0, 0.0), 1).unwrap();
        let ship = |g: &mut Gate, seq: u64, f: &dyn Fn(&mut ShipState)| {
            let mut m = state(seq, seq as f64 * 0.5);
            f(&mut m);
            g.ship_state(&m, 1).unwrap_err()
        };
        for (i, (what, f)) in [
            (
                "roll",
                &(|m: &mut ShipState| m.roll = 4.0) as &dyn Fn(&mut ShipState),
            ),
            ("u", &|m: &mut ShipState| m.u = 1000.0),
            ("x", &|m: &mut ShipState| m.x = 1e9),
            ("r", &|m: &mut ShipState| m.r = -50.0),
            ("z", &|m: &mut ShipState| m.z = 1e30),
            ("t", &|m: &mut ShipState| m.t = 1e12),
        ]
        .into_iter()
        .enumerate()
        {
            let r = ship(&mut g, i as u64 + 1, f);
            assert_eq!(r.reason, Reject::OutOfRange, "{what}: {r:?}");
            assert!(
                r.detail.starts_with(what) && r.detail.contains("bounds"),
                "{}",
                r.detail
            );
        }
        assert_eq!(g.ship_state.rejected[Reject::OutOfRange as usize], 6);

        let wave = |g: &mut Gate, seq: u64, f: &dyn Fn(&mut WaveField)| {
            let mut m = field(seq, 3);
            f(&mut m);
            g.wave_field(&m, 2).map(|_| ()).unwrap_err()
        };
        for (i, (what, f)) in [
            (
                "amplitude",
                &(|m: &mut WaveField| m.components[1].amplitude = 1e38) as &dyn Fn(&mut WaveField),
            ),
            ("omega", &|m: &mut WaveField| m.components[0].omega = 100.0),
            ("k", &|m: &mut WaveField| m.components[0].k = 1e3),
            ("direction", &|m: &mut WaveField| {
                m.components[2].direction = 135.0
            }),
            ("phase", &|m: &mut WaveField| m.components[2].phase = 1e9),
            ("steepness", &|m: &mut WaveField| {
                m.components[0].amplitude = 20.0
            }),
            ("tp", &|m: &mut WaveField| m.tp = 600.0),
        ]
        .into_iter()
        .enumerate()
        {
            let r = wave(&mut g, i as u64, f);
            assert_eq!(r.reason, Reject::OutOfRange, "{what}: {r:?}");
            assert!(r.detail.contains(what), "{what}: {}", r.detail);
        }
        assert_eq!(g.wave_field.rejected[Reject::OutOfRange as usize], 7);
        assert!(g.wave_field(&field(0, 3), 2).is_ok());

        let mut r = record(0, 1.0, 2);
        r.samples[1].eta = 100.0;
        let e = g.wave_record(&r, 3).unwrap_err();
        assert_eq!(e.reason, Reject::OutOfRange);
        assert!(e.detail.contains("eta"), "{}", e.detail);
    }

    fn any_f64() -> impl Strategy<Value = f64> {
        prop_oneof![
            -1e6..1e6f64,
            Just(f64::NAN),
            Just(f64::INFINITY),
            Just(f64::NEG_INFINITY),
            Just(0.0),
        ]
    }

    proptest! {
        /// Arbitrary ship states: never a panic; what is accepted is finite, in time order and
        /// within the jump limit unless it resynchronised; counts add up.
        #[test]
        fn arbitrary_ship_states(msgs in proptest::collection::vec(
            (0u32..3, 0u64..20, any_f64(), any_f64(), any_f64(), 0u128..3), 1..60)) {
            let mut g = Gate::new(5.0);
            let mut last: Option<f64> = None;
            for (version, seq, t, roll, x, publisher) in &msgs {
                let m = ShipState { version: *version, seq: *seq, t: *t, roll: *roll, x: *x, ..ShipState::default() };
                match g.ship_state(&m, *publisher) {
                    Ok(a) => {
                        prop_assert!(m.t.is_finite() && m.roll.is_finite() && m.x.is_finite());
                        prop_assert_eq!(m.version, SHIP_STATE_VERSION);
                        if let (Some(l), Accepted::InLine) = (last, a) {
                            prop_assert!(m.t > l && m.t - l <= 5.0);
                        }
                        last = Some(m.t);
                    }
                    Err(e) => prop_assert!(!e.detail.is_empty()),
                }
            }
            let c = g.ship_state;
            prop_assert_eq!(c.accepted + c.rejected.iter().sum::<u64>(), msgs.len() as u64);
        }

        /// Arbitrary wave fields: never a panic; an accepted field has 1..=512 valid components.
        #[test]
        fn arbitrary_wave_fields(msgs in proptest::collection::vec(
            (0u32..3, 0u64..5, 0u32..600, any_f64(), any_f64(), 0u32..3), 1..20)) {
            let mut g = Gate::new(5.0);
            for (version, seq, count, amp, t, depth_kind) in &msgs {
                let mut m = field(*seq, (*count).min(MAX_WAVE_COMPONENTS as u32));
                m.count = *count;
                m.version = *version;
                m.depth_kind = *depth_kind;
                m.depth_h = 20.0;
                m.t = t.abs();
                m.components[0].amplitude = *amp;
                if let Ok(f) = g.wave_field(&m, 1) {
                    prop_assert!(!f.components.is_empty() && f.components.len() <= MAX_WAVE_COMPONENTS);
                    prop_assert!(f.components.iter().all(|c| c.amplitude > 0.0 && c.omega > 0.0));
                }
            }
            let c = g.wave_field;
            prop_assert_eq!(c.accepted + c.rejected.iter().sum::<u64>(), msgs.len() as u64);
        }

        /// Ship states with one value finite but beyond its bound: every one rejected as
        /// `out_of_range` with the value's name, and counted.
        #[test]
        fn out_of_range_ship_states(cases in proptest::collection::vec(
            (0usize..13, 1.0f64..1e300, any::<bool>()), 1..40)) {
            let mut g = Gate::new(5.0);
            for (n, (dof, scale, negative)) in cases.iter().enumerate() {
                let mut j = ShipStateJson::from(state(n as u64, n as f64 * 0.5));
                let bound = msg::SHIP_STATE_BOUNDS[*dof];
                let v = bound * (1.0 + 1e-9) * scale * if *negative { -1.0 } else { 1.0 };
                let mut values = j.dofs();
                values[*dof] = v;
                [j.x, j.y, j.z, j.roll, j.pitch, j.yaw, j.u, j.v, j.w, j.p, j.q, j.r, j.rudder] = values;
                let m = ShipState::try_from(&j).unwrap();
                let e = g.ship_state(&m, 1).unwrap_err();
                prop_assert_eq!(e.reason, Reject::OutOfRange);
                prop_assert!(e.detail.starts_with(msg::SHIP_STATE_DOFS[*dof]), "{}", e.detail);
            }
            prop_assert_eq!(g.ship_state.rejected[Reject::OutOfRange as usize], cases.len() as u64);
            prop_assert_eq!(g.ship_state.accepted, 0);
        }

        /// Wave fields with one component's amplitude, frequency, wavenumber or direction
        /// beyond its bound: all rejected as `out_of_range` and counted; the gate goes on
        /// accepting a good field afterwards.
        #[test]
        fn out_of_range_wave_fields(cases in proptest::collection::vec(
            (0usize..4, 0usize..3, 1.0f64..1e300), 1..40)) {
            let mut g = Gate::new(5.0);
            for (n, (what, comp, scale)) in cases.iter().enumerate() {
                let mut m = field(n as u64, 3);
                let c = &mut m.components[*comp];
                match what {
                    0 => c.amplitude = msg::MAX_AMPLITUDE * (1.0 + 1e-9) * scale,
                    1 => c.omega = msg::MAX_OMEGA * (1.0 + 1e-9) * scale,
                    2 => c.k = msg::MAX_K * (1.0 + 1e-9) * scale,
                    _ => c.direction = -msg::MAX_DIRECTION * (1.0 + 1e-9) * scale,
                }
                let e = g.wave_field(&m, 1).map(|_| ()).unwrap_err();
                prop_assert_eq!(e.reason, Reject::OutOfRange, "{}", e.detail);
                prop_assert!(e.detail.contains(&format!("components[{comp}]")), "{}", e.detail);
            }
            prop_assert_eq!(g.wave_field.rejected[Reject::OutOfRange as usize], cases.len() as u64);
            prop_assert!(g.wave_field(&field(cases.len() as u64, 3), 1).is_ok());
        }

        /// Wave records with one sample's position or elevation beyond its bound: all
        /// rejected as `out_of_range` with the sample and value named, counted; a good record
        /// is accepted afterwards.
        #[test]
        fn out_of_range_wave_records(cases in proptest::collection::vec(
            (0usize..3, 0usize..4, 1.0f64..1e300, any::<bool>()), 1..40)) {
            let record = |seq: u64| {
                let mut r = WaveRecord { seq, count: 4, t: 2.0, ..WaveRecord::default() };
                for (i, s) in r.samples.iter_mut().take(4).enumerate() {
                    *s = msg::WaveSample { t: 0.5 * (i + 1) as f64, x: 10.0, y: -5.0, eta: 0.3 };
                }
                r
            };
            let mut g = Gate::new(5.0);
            for (n, (what, i, scale, negative)) in cases.iter().enumerate() {
                let mut r = record(n as u64);
                let sign = if *negative { -1.0 } else { 1.0 };
                let s = &mut r.samples[*i];
                let name = match what {
                    0 => { s.x = sign * msg::MAX_POSITION * (1.0 + 1e-9) * scale; "x" }
                    1 => { s.y = sign * msg::MAX_POSITION * (1.0 + 1e-9) * scale; "y" }
                    _ => { s.eta = sign * msg::MAX_ETA * (1.0 + 1e-9) * scale; "eta" }
                };
                let e = g.wave_record(&r, 1).map(|_| ()).unwrap_err();
                prop_assert_eq!(e.reason, Reject::OutOfRange, "{}", e.detail);
                prop_assert!(e.detail.contains(&format!("samples[{i}].{name}")), "{}", e.detail);
            }
            prop_assert_eq!(g.wave_record.rejected[Reject::OutOfRange as usize], cases.len() as u64);
            prop_assert_eq!(g.wave_record.accepted, 0);
            prop_assert!(g.wave_record(&record(cases.len() as u64), 1).is_ok());
        }
    }
}
