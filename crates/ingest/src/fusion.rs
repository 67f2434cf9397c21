//! Readings at their own rates and times to one ship state per tick: every quantity on its
//! own track, interpolated to the tick, derived where no sensor measures it, and invalid when
//! its sensor has fallen silent.
//!
//! A state for tick `T` (multiples of `tick_s` in data time) is made once every quantity that
//! is still live has a reading at or after `T`, or `wait_s` after `T` by the newest reading,
//! whichever comes first. Each quantity is interpolated linearly between the readings either
//! side of `T`, or held from the latest one when none is after it yet; it is invalid (its
//! validity bit clear) when its latest reading before `T` is older than `stale_after_s`.
//! What no sensor gives is derived, and docs/sensors.md says what that costs:
//!
//! - surge and sway `u`, `v`: VBW's ground speeds in body axes when a speed log gives them,
//!   otherwise the velocity over ground (RMC or VTG course and speed, or a telegram's
//!   north and east velocity) turned into body axes by the heading;
//! - `w`, `p`, `q`, `r` without a rate sensor: the slope of heave, roll, pitch and yaw over
//!   the last `derive_window_s` (late by half of it).

use std::collections::VecDeque;

use serde::{Deserialize, Serialize};
use shipcast_msg::{SHIP_STATE_VERSION, ShipState, validity};

use crate::geo::{Datum, wrap, yaw_of_heading};
use crate::reading::{Kind, Measured, Rejected};

/// `[fusion]`: the timing of the published states.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FusionSettings {
    /// Period of the published ship states (s): the daemon's tick.
    pub tick_s: f64,
    /// How long past a tick (by the newest reading) a late quantity is waited for (s).
    pub wait_s: f64,
    /// A quantity whose latest reading is older than this at a tick is invalid (s).
    pub stale_after_s: f64,
    /// The window a rate no sensor gives is differentiated over (s).
    pub derive_window_s: f64,
    /// A reading more than this (s) from the newest is refused, unless the next ones agree
    /// (a sensor's clock reset, a long outage): then the fusion starts over there.
    pub max_gap_s: f64,
}

impl Default for FusionSettings {
    fn default() -> Self {
        Self {
            tick_s: 0.5,
            wait_s: 0.3,
            stale_after_s: 1.0,
            derive_window_s: 0.5,
            max_gap_s: 10.0,
        }
    }
}

impl FusionSettings {
    /// Checks every value; the error names the key.
    pub fn check(&self) -> Result<(), (String, String)> {
        let positive = |key: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err((
                    format!("fusion.{key}"),
                    format!("{v} is not a positive number of seconds"),
                ))
            }
        };
        positive("tick_s", self.tick_s)?;
        positive("wait_s", self.wait_s)?;
        positive("stale_after_s", self.stale_after_s)?;
        positive("derive_window_s", self.derive_window_s)?;
        positive("max_gap_s", self.max_gap_s)?;
        if self.max_gap_s <= self.stale_after_s + self.wait_s {
            return Err((
                "fusion.max_gap_s".into(),
                format!(
                    "{} s must exceed stale_after_s + wait_s ({} s)",
                    self.max_gap_s,
                    self.stale_after_s + self.wait_s
                ),
            ));
        }
        Ok(())
    }
}

/// One quantity's readings, oldest first.
#[derive(Debug, Clone, Default)]
struct Track<const N: usize> {
    samples: VecDeque<(f64, [f64; N])>,
}

impl<const N: usize> Track<N> {
    /// Adds a reading; false if it is earlier than the latest (a reading at the same time
    /// replaces it).
    fn push(&mut self, t: f64, v: [f64; N]) -> bool {
        match self.samples.back_mut() {
            Some(last) if t < last.0 => return false,
            Some(last) if t == last.0 => last.1 = v,
            _ => self.samples.push_back((t, v)),
        }
        true
    }

    fn last_t(&self) -> Option<f64> {
        self.samples.back().map(|s| s.0)
    }

    /// The value at `t` (module docs), `None` if stale or before the first reading.
    fn at(&self, t: f64, stale: f64) -> Option<[f64; N]> {
        let i = self.samples.partition_point(|s| s.0 <= t);
        let a = i.checked_sub(1).map(|i| self.samples[i])?;
        if a.0 == t {
            return Some(a.1);
        }
        match self.samples.get(i) {
            Some(b) if b.0 - a.0 <= stale => {
                let f = (t - a.0) / (b.0 - a.0);
                Some(std::array::from_fn(|k| a.1[k] + f * (b.1[k] - a.1[k])))
            }
            _ if t - a.0 <= stale => Some(a.1),
            _ => None,
        }
    }

    /// The slope over the `window` ending at `t`.
    fn slope(&self, t: f64, window: f64, stale: f64) -> Option<[f64; N]> {
        let (b, a) = (self.at(t, stale)?, self.at(t - window, stale)?);
        Some(std::array::from_fn(|k| (b[k] - a[k]) / window))
    }

    /// Forgets readings before `t`, keeping the latest two.
    fn prune(&mut self, t: f64) {
        while self.samples.len() > 2 && self.samples[1].0 < t {
            self.samples.pop_front();
        }
    }
}

/// One state made: the state, and the validity bits that were set at the previous tick and
/// are not now (a sensor that fell silent).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tick {
    pub state: ShipState,
    pub went_stale: u32,
}

/// The fusion of readings into ship states (module docs).
#[derive(Debug, Clone)]
pub struct Fusion {
    s: FusionSettings,
    datum: Option<Datum>,
    pos: Track<2>,
    ground: Track<2>,
    body: Track<2>,
    yaw: Track<1>,
    att: Track<2>,
    heave: Track<1>,
    w: Track<1>,
    pq: Track<2>,
    r: Track<1>,
    next: Option<f64>,
    latest: f64,
    seq: u64,
    last_valid: u32,
    /// A jump of the readings' time not yet confirmed: where to, and how many readings
    /// in a row came from there.
    jump: Option<(f64, u32)>,
    /// Times the fusion started over on a new time line.
    pub restarts: u64,
}

/// Readings in a row from beyond `max_gap_s` that make the fusion start over there.
pub const JUMP_CONFIRM: u32 = 5;

impl Fusion {
    /// A fusion with `datum` (`None`: the first position fix becomes the datum).
    pub fn new(s: FusionSettings, datum: Option<Datum>) -> Self {
        Self {
            s,
            datum,
            pos: Track::default(),
            ground: Track::default(),
            body: Track::default(),
            yaw: Track::default(),
            att: Track::default(),
            heave: Track::default(),
            w: Track::default(),
            pq: Track::default(),
            r: Track::default(),
            next: None,
            latest: f64::NEG_INFINITY,
            seq: 0,
            last_valid: 0,
            jump: None,
            restarts: 0,
        }
    }

    /// The datum in use, once there is one.
    pub fn datum(&self) -> Option<Datum> {
        self.datum
    }

    /// Takes one measured quantity at data time `t`.
    pub fn push(&mut self, t: f64, m: &Measured) -> Result<(), Rejected> {
        self.admit(t)?;
        let (name, fresh) = match *m {
            Measured::Position { lat_deg, lon_deg } => {
                let d = *self
                    .datum
                    .get_or_insert_with(|| Datum::new(lat_deg, lon_deg));
                let (e, n) = d.to_local(lat_deg, lon_deg);
                ("position", self.pos.push(t, [e, n]))
            }
            Measured::CourseSpeed { cog_deg, sog } => {
                let c = cog_deg.to_radians();
                (
                    "course and speed",
                    self.ground.push(t, [sog * c.sin(), sog * c.cos()]),
                )
            }
            Measured::BodyGroundSpeed { u, v } => ("body speed", self.body.push(t, [u, v])),
            Measured::Heading { deg } => {
                let mut y = yaw_of_heading(deg);
                if let Some(&(_, [prev])) = self.yaw.samples.back() {
                    y = prev + wrap(y - prev);
                }
                ("heading", self.yaw.push(t, [y]))
            }
            Measured::Attitude { roll, pitch } => ("attitude", self.att.push(t, [roll, pitch])),
            Measured::Heave { z } => ("heave", self.heave.push(t, [z])),
            Measured::VerticalVelocity { w } => ("vertical velocity", self.w.push(t, [w])),
            Measured::RollPitchRate { p, q } => ("roll and pitch rate", self.pq.push(t, [p, q])),
            Measured::YawRate { r } => ("yaw rate", self.r.push(t, [r])),
            Measured::Date { .. } => return Ok(()),
        };
        if !fresh {
            return Err(Rejected::new(
                Kind::OutOfOrder,
                format!("{name} at data time {t} s is earlier than the one before it"),
            ));
        }
        if t > self.latest {
            self.latest = t;
        }
        if self.next.is_none() {
            self.next = Some((t / self.s.tick_s).ceil() * self.s.tick_s);
        }
        Ok(())
    }

    /// Whether a reading at data time `t` may be taken: one more than `max_gap_s` from the
    /// newest reading is refused, unless [`JUMP_CONFIRM`] readings in a row come from there
    /// (a sensor clock that was reset, a long outage): then the fusion starts over at `t`.
    fn admit(&mut self, t: f64) -> Result<(), Rejected> {
        if !self.latest.is_finite() || (t - self.latest).abs() <= self.s.max_gap_s {
            self.jump = None;
            return Ok(());
        }
        let n = match self.jump {
            Some((t0, n)) if (t - t0).abs() <= self.s.max_gap_s => n + 1,
            _ => 1,
        };
        if n < JUMP_CONFIRM {
            self.jump = Some((self.jump.map_or(t, |j| j.0), n));
            return Err(Rejected::new(
                Kind::OutOfOrder,
                format!(
                    "data time {t} s is {:+.1} s from the newest reading ({} s): taken only if the next readings agree",
                    t - self.latest,
                    self.latest
                ),
            ));
        }
        // Starting over: the old readings belong to another time line.
        *self = Self {
            restarts: self.restarts + 1,
            seq: self.seq,
            ..Self::new(self.s, self.datum)
        };
        Ok(())
    }

    fn tracks_last(&self) -> [Option<f64>; 9] {
        [
            self.pos.last_t(),
            self.ground.last_t(),
            self.body.last_t(),
            self.yaw.last_t(),
            self.att.last_t(),
            self.heave.last_t(),
            self.w.last_t(),
            self.pq.last_t(),
            self.r.last_t(),
        ]
    }

    /// The states of every tick now complete, in order.
    pub fn due(&mut self) -> Vec<Tick> {
        let mut out = Vec::new();
        while let Some(t) = self.next {
            let live_waiting = self
                .tracks_last()
                .iter()
                .flatten()
                .any(|&last| last >= t - self.s.stale_after_s && last < t);
            // The first state waits the whole wait_s: until then no quantity is known to be
            // live, and the first to arrive would make it alone.
            let complete = self.latest >= t + self.s.wait_s
                || (self.seq > 0 && self.latest >= t && !live_waiting);
            if !complete {
                break;
            }
            if let Some(tick) = self.state_at(t) {
                out.push(tick);
            }
            self.next = Some(t + self.s.tick_s);
        }
        if let Some(n) = self.next {
            let keep = n - (self.s.stale_after_s + self.s.derive_window_s + self.s.tick_s);
            self.pos.prune(keep);
            self.ground.prune(keep);
            self.body.prune(keep);
            self.yaw.prune(keep);
            self.att.prune(keep);
            self.heave.prune(keep);
            self.w.prune(keep);
            self.pq.prune(keep);
            self.r.prune(keep);
        }
        out
    }

    /// The state at tick `t`; `None` when nothing at all is valid.
    fn state_at(&mut self, t: f64) -> Option<Tick> {
        let (st, win) = (self.s.stale_after_s, self.s.derive_window_s);
        let pos = self.pos.at(t, st);
        let yaw = self.yaw.at(t, st).map(|[y]| y);
        let att = self.att.at(t, st);
        let z = self.heave.at(t, st).map(|[z]| z);
        let uv = self.body.at(t, st).or_else(|| {
            let [ve, vn] = self.ground.at(t, st)?;
            let (s, c) = yaw?.sin_cos();
            Some([ve * c + vn * s, -ve * s + vn * c])
        });
        let w = self
            .w
            .at(t, st)
            .or_else(|| self.heave.slope(t, win, st))
            .map(|[w]| w);
        let pq = self.pq.at(t, st).or_else(|| self.att.slope(t, win, st));
        let r = self
            .r
            .at(t, st)
            .or_else(|| self.yaw.slope(t, win, st))
            .map(|[r]| r);
        let mut s = ShipState {
            version: SHIP_STATE_VERSION,
            t,
            ..ShipState::default()
        };
        if let Some([x, y]) = pos {
            (s.x, s.y) = (x, y);
            s.validity |= validity::POSITION_XY;
        }
        if let Some(y) = yaw {
            s.yaw = y;
            s.validity |= validity::YAW;
        }
        if let Some([roll, pitch]) = att {
            (s.roll, s.pitch) = (roll, pitch);
            s.validity |= validity::ROLL_PITCH;
        }
        if let Some(z) = z {
            s.z = z;
            s.validity |= validity::HEAVE;
        }
        if let (Some([u, v]), Some(w)) = (uv, w) {
            (s.u, s.v, s.w) = (u, v, w);
            s.validity |= validity::LINEAR_VELOCITY;
        }
        if let (Some([p, q]), Some(r)) = (pq, r) {
            (s.p, s.q, s.r) = (p, q, r);
            s.validity |= validity::ANGULAR_VELOCITY;
        }
        // A derived rate or a speed beyond what a ship does (the ship-state bounds) is not
        // published: garbage that passed every field check cannot make a state the daemon
        // would refuse.
        let b = &shipcast_msg::SHIP_STATE_BOUNDS;
        let out = |v: &[f64], bound: &[f64]| v.iter().zip(bound).any(|(v, b)| v.abs() > *b);
        if out(&[s.u, s.v, s.w], &b[6..9]) {
            (s.u, s.v, s.w) = (0.0, 0.0, 0.0);
            s.validity &= !validity::LINEAR_VELOCITY;
        }
        if out(&[s.p, s.q, s.r], &b[9..12]) {
            (s.p, s.q, s.r) = (0.0, 0.0, 0.0);
            s.validity &= !validity::ANGULAR_VELOCITY;
        }
        if out(&[s.x, s.y, s.z], &b[0..3]) {
            (s.x, s.y, s.z) = (0.0, 0.0, 0.0);
            s.validity &= !(validity::POSITION_XY | validity::HEAVE);
        }
        let went_stale = self.last_valid & !s.validity;
        self.last_valid = s.validity;
        if s.validity == 0 {
            return None;
        }
        s.seq = self.seq;
        self.seq += 1;
        Some(Tick {
            state: s,
            went_stale,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fusion() -> Fusion {
        Fusion::new(FusionSettings::default(), Some(Datum::new(43.0, -5.0)))
    }

    #[test]
    fn a_tick_waits_for_every_live_quantity_then_interpolates() {
        let mut f = fusion();
        // Heading at 10 Hz, attitude at 100 Hz, from t = 0.
        for k in 0..=40 {
            let t = f64::from(k) / 100.0;
            f.push(t, &Measured::Attitude { roll: t, pitch: -t })
                .unwrap();
            if k % 10 == 0 {
                f.push(t, &Measured::Heading { deg: 10.0 * t }).unwrap();
            }
        }
        let d = f.due();
        assert_eq!(d.len(), 1, "only t = 0 is complete");
        assert_eq!(d[0].state.t, 0.0);
        // Attitude to 0.51 s, heading only to 0.4 s: t = 0.5 waits for the heading.
        for k in 41..=51 {
            let t = f64::from(k) / 100.0;
            f.push(t, &Measured::Attitude { roll: t, pitch: -t })
                .unwrap();
        }
        assert!(f.due().is_empty());
        f.push(0.6, &Measured::Heading { deg: 6.0 }).unwrap();
        let d = f.due();
        assert_eq!(d.len(), 1);
        let s = d[0].state;
        assert_eq!((s.t, s.roll, s.pitch), (0.5, 0.5, -0.5));
        // Heading 5° at 0.5 s, interpolated between 4° and 6°.
        assert!((s.yaw - yaw_of_heading(5.0)).abs() < 1e-12, "{}", s.yaw);
        assert_eq!(
            s.validity,
            validity::ROLL_PITCH | validity::YAW | validity::ANGULAR_VELOCITY
        );
        assert_eq!(s.seq, 1);
    }

    #[test]
    fn a_silent_sensor_goes_invalid_and_is_not_waited_for() {
        let mut f = fusion();
        for k in 0..=40 {
            let t = f64::from(k) / 10.0;
            f.push(
                t,
                &Measured::Attitude {
                    roll: 0.1,
                    pitch: 0.0,
                },
            )
            .unwrap();
            if t <= 1.0 {
                f.push(t, &Measured::Heave { z: 0.5 }).unwrap();
            }
        }
        let ticks = f.due();
        let at = |t: f64| ticks.iter().find(|k| k.state.t == t).unwrap();
        assert!(at(1.5).state.validity & validity::HEAVE != 0, "held 0.5 s");
        assert_eq!(
            at(2.5).state.validity & validity::HEAVE,
            0,
            "stale after 1 s"
        );
        assert!(
            at(2.5).went_stale & validity::HEAVE != 0,
            "reported when it goes"
        );
        assert_eq!(at(3.0).went_stale, 0, "and only then");
        assert_eq!(
            ticks
                .iter()
                .filter(|k| k.went_stale & validity::HEAVE != 0)
                .count(),
            1
        );
        assert_eq!(
            ticks.last().unwrap().state.t,
            4.0,
            "the heave is not waited for"
        );
    }

    #[test]
    fn surge_and_sway_come_from_course_and_speed_turned_by_the_heading() {
        let mut f = fusion();
        for k in 0..=10 {
            let t = f64::from(k) / 10.0;
            // Heading north-east, moving due north at 10 m/s.
            f.push(t, &Measured::Heading { deg: 45.0 }).unwrap();
            f.push(
                t,
                &Measured::CourseSpeed {
                    cog_deg: 0.0,
                    sog: 10.0,
                },
            )
            .unwrap();
            f.push(t, &Measured::Heave { z: t }).unwrap();
        }
        let s = f
            .due()
            .into_iter()
            .find(|k| k.state.t == 1.0)
            .unwrap()
            .state;
        let h = 10.0 / 2f64.sqrt();
        assert!(
            (s.u - h).abs() < 1e-9 && (s.v - h).abs() < 1e-9,
            "u {} v {}",
            s.u,
            s.v
        );
        assert!(
            (s.w - 1.0).abs() < 1e-9,
            "w from the heave's slope: {}",
            s.w
        );
        assert!(s.validity & validity::LINEAR_VELOCITY != 0);
    }

    #[test]
    fn headings_across_north_unwrap_and_earlier_readings_are_refused() {
        let mut f = fusion();
        f.push(0.0, &Measured::Heading { deg: 359.0 }).unwrap();
        f.push(0.5, &Measured::Heading { deg: 1.0 }).unwrap();
        f.push(1.0, &Measured::Heading { deg: 3.0 }).unwrap();
        let e = f.push(0.7, &Measured::Heading { deg: 2.0 }).unwrap_err();
        assert_eq!(e.kind, Kind::OutOfOrder);
        let d = f.due();
        let y: Vec<f64> = d.iter().map(|k| k.state.yaw).collect();
        assert!((y[1] - y[0] + 2f64.to_radians()).abs() < 1e-9, "{y:?}");
    }

    #[test]
    fn one_reading_from_another_time_is_refused_and_five_in_a_row_start_over() {
        let mut f = fusion();
        for k in 0..20 {
            f.push(f64::from(k) / 10.0, &Measured::Heave { z: 0.0 })
                .unwrap();
        }
        // One reading a year ahead (a garbled clock): refused, the time line goes on.
        let e = f.push(3.15e7, &Measured::Heave { z: 0.0 }).unwrap_err();
        assert_eq!(e.kind, Kind::OutOfOrder, "{e}");
        f.push(2.0, &Measured::Heave { z: 0.0 }).unwrap();
        assert!(f.due().iter().all(|k| k.state.t <= 2.0));
        // A clock reset: the readings keep coming from the new time, so it is taken.
        for k in 0..JUMP_CONFIRM {
            let r = f.push(1000.0 + f64::from(k) / 10.0, &Measured::Heave { z: 0.0 });
            assert_eq!(r.is_ok(), k + 1 == JUMP_CONFIRM, "reading {k}: {r:?}");
        }
        f.push(1001.0, &Measured::Heave { z: 0.0 }).unwrap();
        let d = f.due();
        assert_eq!(
            (d.first().unwrap().state.t, f.restarts),
            (1000.5, 1),
            "{d:?}"
        );
    }
}
