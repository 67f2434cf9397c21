//! The daemon's inputs: draining iceoryx2 on a wake, each message through the gate, the wave
//! fields held until their time, the reconstruction, and the ticks that fall due.

use std::time::Instant;

use super::*;

impl Daemon {
    /// Lockstep: takes the inputs, each accepted ship state's ticks run as it comes. Live:
    /// takes the inputs and runs the next due tick, again until none is due, so the inputs
    /// are drained between any two ticks (a slow tick never fills the subscriber's buffer
    /// and loses ship states); a tick whose successor is due as well is overtaken
    /// ([`Daemon::overtaken`]).
    pub(super) fn wake(
        &mut self,
        ship_in: &Receiver<ShipState>,
        wave_in: &Receiver<WaveField>,
        record_in: &Receiver<WaveRecord>,
        scan_in: &Receiver<WaveScan>,
    ) {
        if self.config.clock.mode == ClockMode::Lockstep {
            self.take_inputs(ship_in, wave_in, record_in, scan_in, false);
            return;
        }
        // At most MAX_TICKS_PER_WAKE ticks before the WaitSet is back (signals, housekeeping);
        // it wakes again at once while states or ticks are pending.
        for _ in 0..MAX_TICKS_PER_WAKE {
            // Where the daemon's own clock had run to before these ship states: a tick a
            // period older than that was overtaken while the daemon was busy; ticks made due
            // only by these states (a publisher restarted ahead of the clock) run in full.
            let (clock_before, resyncs) = (self.live_clock(), self.status.resyncs);
            let front = self.take_inputs(ship_in, wave_in, record_in, scan_in, true);
            if let (Some(shed), Some(data_t)) = (&mut self.shed, front) {
                shed.arrived(self.started.elapsed().as_secs_f64(), data_t);
            }
            let Some(now) = self.live_clock() else { return };
            // A new time line makes the old clock meaningless: nothing of it is overtaken.
            let overtaken = clock_before.filter(|_| self.status.resyncs == resyncs);
            let to = front.map_or(now, |f: f64| f.max(now));
            // A long gap (more ticks due than a wake runs): jump to the latest due tick
            // instead of ticking through it.
            let dt = self.model.dt();
            if let Some(t) = self.next_due
                && to - t > f64::from(MAX_TICKS_PER_WAKE) * dt
            {
                self.next_due = Some(t + ((to - t) / dt).floor() * dt);
            }
            if !self.run_due(to, overtaken, 1) {
                return;
            }
        }
    }

    /// Drains every input through the gate: records, scans and fields first, then the ship
    /// states (lockstep: each accepted one's ticks run as it comes). The newest accepted ship
    /// state's time, live.
    fn take_inputs(
        &mut self,
        ship_in: &Receiver<ShipState>,
        wave_in: &Receiver<WaveField>,
        record_in: &Receiver<WaveRecord>,
        scan_in: &Receiver<WaveScan>,
        live: bool,
    ) -> Option<f64> {
        // Ship states are taken first: a field or record its publisher sent before a ship state
        // is then taken too, and applied before that ship state's tick.
        let mut ships = Vec::new();
        if let Err(e) = ship_in.drain(|m, p| ships.push((*m, p))) {
            self.throttle.warn("ipc", || e.to_string());
        }
        let mut records = Vec::new();
        if let Err(e) = record_in.drain(|m, p| records.push((*m, p))) {
            self.throttle.warn("ipc", || e.to_string());
        }
        for (m, p) in records {
            self.on_wave_record(&m, p);
        }
        // 70 kB each: checked in place in shared memory, not copied out first.
        if let Err(e) = scan_in.drain(|m, p| self.on_wave_scan(m, p)) {
            self.throttle.warn("ipc", || e.to_string());
        }
        let mut fields = Vec::new();
        if let Err(e) = wave_in.drain(|m, p| fields.push((*m, p))) {
            self.throttle.warn("ipc", || e.to_string());
        }
        let fields_n = fields.len();
        for (m, p) in fields {
            self.on_wave_field(&m, p);
        }
        tracing::trace!(fields = fields_n, ships = ships.len(), "woke");
        // Live: the newest accepted ship state (a backlog is taken whole, then the ticks it
        // makes due run).
        let mut front = None;
        for (m, p) in ships {
            if self.done {
                break;
            }
            // Only an accepted ship state moves the data clock (a held one released by this
            // one first, each with its own ticks).
            for (m, verdict) in self.on_ship_state(&m, p).into_iter().flatten() {
                if !self.take_ship_state(&m, verdict) {
                    break;
                }
                if live {
                    front = Some(m.t);
                } else {
                    self.run_due(m.t, None, MAX_TICKS_PER_WAKE);
                }
            }
        }
        front
    }

    /// Live data time: the newest ship state's time plus the wall time since it arrived, less
    /// `clock.live_latency_s`.
    fn live_clock(&self) -> Option<f64> {
        let (last, at) = self.latest?;
        Some(last + at.elapsed().as_secs_f64() - self.config.clock.live_latency_s)
    }

    fn on_rejected(&mut self, stream: &str, r: Rejection) {
        let kind = format!("{stream}/{}", r.reason.as_str());
        self.throttle.warn(&kind, || {
            format!("{stream} rejected ({}): {}", r.reason.as_str(), r.detail)
        });
    }

    fn on_wave_record(&mut self, m: &WaveRecord, publisher: u128) {
        match self.gate.wave_record(m, publisher) {
            Ok(json) => {
                if let Some(r) = &mut self.recon {
                    r.push_record(&json);
                }
                self.out(Item::WaveRecord(Box::new(json)));
            }
            Err(r) => self.on_rejected("wave_record", r),
        }
    }

    fn on_wave_scan(&mut self, m: &WaveScan, publisher: u128) {
        match self.gate.wave_scan(m, publisher) {
            Ok(json) => {
                if let Some(r) = &mut self.recon {
                    r.push_scan(&json);
                }
                self.out(Item::WaveScan(Box::new(json)));
            }
            Err(r) => self.on_rejected("wave_scan", r),
        }
    }

    /// `[reconstruction]`: takes the newest finished field (waiting for it in lockstep mode)
    /// and submits the next window when due.
    pub(super) fn reconstruction(&mut self, t: f64) {
        let lockstep = self.config.clock.mode == ClockMode::Lockstep;
        let Some(r) = &mut self.recon else { return };
        let polled = r.poll(lockstep);
        let failed = r.on_tick(t);
        if let Some(s) = polled.compute_s {
            self.status.reconstruction_compute = s;
        }
        for e in polled.failures.into_iter().chain(failed) {
            self.status.reconstruction_failures += 1;
            self.throttle
                .warn("reconstruction", || format!("reconstruction failed: {e}"));
        }
        // A reconstruction is checked like a received field (physical bounds): a fit gone
        // wild (huge opposite amplitudes) is a failure and the previous field stays.
        let polled_field = match polled.field {
            Some((_, json)) if let Err(e) = json.validate() => {
                self.status.reconstruction_failures += 1;
                self.throttle.warn("reconstruction", || {
                    format!("reconstructed field rejected: {e}")
                });
                None
            }
            other => other,
        };
        if let Some((field, json)) = polled_field {
            tracing::debug!(
                t = field.t,
                components = field.field.components.len(),
                "reconstructed field"
            );
            self.status.reconstructions += 1;
            self.out(Item::WaveField(json));
            self.field = Some(field);
            self.field_json = None;
        }
    }

    fn on_wave_field(&mut self, m: &WaveField, publisher: u128) {
        let verdict = self.gate.wave_field(m, publisher);
        if self.recon.is_some() {
            if verdict.is_ok() {
                self.throttle.warn("wave_field_ignored", || {
                    "a wave_field arrived: ignored, the field is reconstructed ([reconstruction] enabled)".to_owned()
                });
            }
            return;
        }
        let newest = self
            .pending_fields
            .back()
            .map(|(f, _)| &f.field)
            .or(self.field.as_ref().map(|f| &f.field));
        match verdict {
            Ok(field) if newest == Some(&field) => {
                // The same sea again (a restarted publisher, a periodic re-send): nothing new.
                tracing::debug!(seq = m.seq, t = m.t, "wave field unchanged");
            }
            Ok(field) => {
                let sample = FieldSample {
                    t: m.t,
                    field,
                    zone: None,
                };
                let json = Box::new(WaveFieldJson::from(m));
                if self.gate.latest_ship_t().is_some_and(|t| m.t > t + 1e-9) {
                    // In effect from later than the data clock: held until a tick reaches it.
                    tracing::debug!(seq = m.seq, t = m.t, "wave field held until its time");
                    if self.pending_fields.len() == MAX_PENDING_FIELDS {
                        // A publisher far ahead of a silent ship: keep the newest few.
                        self.pending_fields.pop_front();
                        self.throttle.warn("pending_fields", || {
                            format!("more than {MAX_PENDING_FIELDS} wave fields from the future held: the oldest is dropped")
                        });
                    }
                    self.pending_fields.push_back((sample, json));
                } else {
                    self.take_field(sample, json);
                }
            }
            Err(r) => self.on_rejected("wave_field", r),
        }
    }

    /// A received field takes effect: recorded, used from this tick on.
    pub(super) fn take_field(&mut self, field: FieldSample, json: Box<WaveFieldJson>) {
        tracing::info!(
            seq = json.seq,
            t = json.t,
            components = json.components.len(),
            "wave field accepted"
        );
        self.field_json = Some(json.clone());
        self.out(Item::WaveField(json));
        self.field = Some(field);
    }

    /// Takes into use the held fields in effect by data time `t`.
    pub(super) fn take_due_fields(&mut self, t: f64) {
        while self
            .pending_fields
            .front()
            .is_some_and(|(f, _)| f.t <= t + 1e-9)
        {
            if let Some((f, json)) = self.pending_fields.pop_front() {
                self.take_field(f, json);
            }
        }
    }

    /// Takes a received ship state through the gate; the states it accepted, in order (a held
    /// state released by this one first), each to be taken into use and ticked up to.
    fn on_ship_state(
        &mut self,
        m: &ShipState,
        publisher: u128,
    ) -> [Option<(ShipState, Accepted)>; 2] {
        let now = match self.config.clock.mode {
            ClockMode::Live => self.live_clock(),
            ClockMode::Lockstep => None,
        };
        let verdict = self.gate.ship_state_at(m, publisher, now);
        if let Some(r) = self.gate.take_discarded() {
            self.on_rejected("ship_state", r);
        }
        match verdict {
            Ok(Accepted::Held) => {
                tracing::debug!(
                    t = m.t,
                    "ship state ahead of the stream held until the next one confirms it"
                );
                [None, None]
            }
            Ok(Accepted::AfterHeld(held)) => {
                tracing::info!(
                    held = held.t,
                    t = m.t,
                    "a gap in the ship states: the state after it confirmed by the next one"
                );
                [Some((held, Accepted::InLine)), Some((*m, Accepted::InLine))]
            }
            Ok(verdict) => [Some((*m, verdict)), None],
            Err(r) => {
                self.on_rejected("ship_state", r);
                [None, None]
            }
        }
    }

    /// Takes an accepted ship state into use; false if starting over failed.
    fn take_ship_state(&mut self, m: &ShipState, verdict: Accepted) -> bool {
        if verdict == Accepted::Resync {
            tracing::warn!(
                t = m.t,
                "a new time line (a restarted publisher, a clock reset, or a position or heading jump that persisted): starting over"
            );
            if let Err(e) = self.state.restart(&self.model, &self.settings) {
                self.fail(e.into());
                return false;
            }
            if let Some(sb) = &mut self.standby
                && let Err(e) = sb.state.restart(&sb.model, &self.settings)
            {
                self.fail(e.into());
                return false;
            }
            self.keyframes.forget();
            self.ships.clear();
            self.pending_fields.clear();
            self.next_due = None;
            if let Some(r) = &mut self.recon {
                r.restart();
            }
            self.status.resyncs += 1;
            self.recorder.rotate();
        }
        self.latest = Some((m.t, Instant::now()));
        const POSE: u32 = validity::POSITION_XY | validity::YAW;
        if m.validity & POSE == POSE {
            if self.ships.len() == SHIP_RING {
                self.ships.pop_front();
            }
            self.ships
                .push_back(ShipSample::of(m, self.model.meta.outputs));
        } else {
            // docs/voyage-format.md: values whose bit is clear must be ignored. The
            // latest valid pose is dead reckoned instead (stale once old).
            self.status.ship_state_pose_invalid += 1;
            self.throttle.warn("pose_invalid", || {
                format!(
                    "ship state t = {} s has no valid position or yaw (validity {:#x}): the latest valid pose is dead reckoned",
                    m.t, m.validity
                )
            });
        }
        self.next_due.get_or_insert(m.t);
        self.out(Item::ShipState(ShipStateJson::from(m)));
        true
    }

    /// Runs at most `max` of the ticks due up to data time `until`; whether one is still due.
    /// A tick whose successor was due as well by `overtaken` (live: the daemon's clock before
    /// these inputs) is overtaken ([`Daemon::overtaken`]), so a daemon that fell behind the
    /// data clock is back on it at the next tick instead of publishing forecasts that are
    /// late by more and more. Lockstep (`overtaken` none), every tick runs in full, and a long
    /// gap is ticked through up to `max` ticks, then jumped.
    fn run_due(&mut self, until: f64, overtaken: Option<f64>, max: u32) -> bool {
        let dt = self.model.dt();
        for _ in 0..max {
            match self.next_due {
                Some(t) if t <= until + 1e-9 && !self.done => {
                    let successor_due = t + dt <= until + 1e-9;
                    if successor_due && overtaken.is_some_and(|o| t + dt <= o + 1e-9) {
                        self.overtaken(t);
                    } else {
                        self.tick(t);
                    }
                    self.next_due = Some(t + dt);
                }
                _ => return false,
            }
        }
        let due = self
            .next_due
            .is_some_and(|t| t <= until + 1e-9 && !self.done);
        if due && overtaken.is_none() && max == MAX_TICKS_PER_WAKE {
            // A long gap in lockstep: jump to the latest due tick.
            if let Some(t) = self.next_due {
                let skip = ((until - t) / dt).floor();
                self.next_due = Some(t + skip * dt);
            }
        }
        due
    }
}
