//! The tick and what it publishes: the forecast (checked before it is sent), its
//! operability answers, the status, and everything queued for the recorder and the live view.

use std::time::Instant;

use super::*;

/// `[operability]` on: the step that turns a forecast's members into its answers, the members'
/// buffer the tick fills, and the `/operability` sender.
pub(super) struct Answers {
    pub(super) step: OperabilityStep,
    pub(super) members: Members,
    pub(super) out: Sender<Operability>,
}

/// Why a tick published nothing.
pub(super) enum TickProblem {
    Failed(String),
    Withheld(String),
}

impl Daemon {
    /// What every tick at `t` does first, full or caught up: resume a keyframe, take the
    /// fields due, run the reconstruction. False: the tick is one the keyframe already holds.
    fn begin_tick(&mut self, t: f64) -> bool {
        let json = match self.keyframes.before_tick(t, &mut self.state) {
            Resume::Skip => return false,
            Resume::Warm(json) => json,
            Resume::Tick => None,
        };
        if let Some(json) = json
            && self.field.is_none()
            && self.recon.is_none()
        {
            // The field in effect when the keyframe was taken (checked as received): used
            // until a newer one arrives, as the uninterrupted daemon would.
            let field = FieldSample {
                t: json.t,
                field: shipcast_core::waves::WaveField::from(&json),
                zone: None,
            };
            tracing::info!(t = json.t, "the keyframe's wave field is in effect");
            self.take_field(field, Box::new(json));
        }
        self.take_due_fields(t);
        self.reconstruction(t);
        true
    }

    /// The newest ship state at or before data time `t`.
    fn ship_at(&self, t: f64) -> Option<ShipSample> {
        self.ships.iter().rev().find(|s| s.t <= t + 1e-9).copied()
    }

    /// A live tick at `t` overtaken by a later due one: the ensemble takes its input step
    /// ([`tick::catch_up`]), nothing is computed ahead or published, it is counted in
    /// `Status::ticks_caught_up`.
    pub(super) fn catch_up(&mut self, t: f64) {
        let _span = tracing::debug_span!("catch_up", t).entered();
        if !self.begin_tick(t) {
            return;
        }
        let ship = self.ship_at(t);
        if let (Some(field), Some(ship)) = (&self.field, &ship) {
            let inputs = TickInputs {
                t,
                ship,
                field,
                degraded: false,
                work: None,
            };
            if let Err(e) = tick::catch_up(&mut self.state, &inputs, &self.model, &self.settings) {
                self.on_tick_problem(t, TickProblem::Failed(e.to_string()));
            }
        }
        self.follow_manoeuvre(t, ship.as_ref());
        self.status.ticks_caught_up += 1;
        self.throttle.warn("caught_up", || {
            format!(
                "behind the data clock: tick t = {t} s overtaken by a later due tick, stepped without a forecast"
            )
        });
        self.keyframes.after_tick(
            t,
            &self.state,
            self.field_json.as_deref(),
            &self.model,
            &self.settings,
        );
    }

    /// A live tick at `t` overtaken by a later due one. Shedding on (`[shed]`): a tick at
    /// the least work there is, published (flagged `load_shed`), so a backlog clears at once;
    /// off: caught up without a forecast ([`Daemon::catch_up`]).
    pub(super) fn overtaken(&mut self, t: f64) {
        match self.shed.as_ref().map(Shedder::floor) {
            Some(floor) => self.tick_with(t, Some(floor)),
            None => self.catch_up(t),
        }
    }

    fn log_shed(&self, c: &crate::shed::Change) {
        let what = format!(
            "rollout {} -> {} members, {} -> {} steps (the ticks needed {:.0} % of the wall clock at the rate the data arrive)",
            c.from.members,
            c.to.members,
            c.from.horizon,
            c.to.horizon,
            c.demand * 1e2
        );
        if c.to.members < c.from.members || c.to.horizon < c.from.horizon {
            tracing::warn!("shedding work to keep the deadline: {what}");
        } else {
            tracing::info!("work restored: {what}");
        }
    }

    pub(super) fn tick(&mut self, t: f64) {
        let work = self
            .shed
            .as_ref()
            .filter(|s| s.shedding())
            .map(|s| s.work());
        self.tick_with(t, work);
    }

    fn tick_with(&mut self, t: f64, work: Option<tick::Work>) {
        let _span = tracing::debug_span!("tick", t).entered();
        if !self.begin_tick(t) {
            return;
        }
        self.status.ticks += 1;
        self.status.t = t;
        let ship = self.ship_at(t);
        self.status.ship_state_age = ship.map_or(f64::NAN, |s| t - s.t);
        self.status.wave_field_age = self.field.as_ref().map_or(f64::NAN, |f| t - f.t);
        let degraded = self.gate.take_rejected() > 0;
        let mut published = None;
        let mut answered = None;
        match (&self.field, &ship) {
            (Some(field), Some(ship)) => {
                let inputs = TickInputs {
                    t,
                    ship,
                    field,
                    degraded,
                    work,
                };
                let (state, model, settings) = (&mut self.state, &self.model, &self.settings);
                let members = self.answers.as_mut().map(|a| &mut a.members);
                let injected = self.fault_ticks.contains(&self.status.ticks);
                let started = Instant::now();
                let mut outcome = Err(TickProblem::Failed(String::new()));
                // Only a forecast that passed its check is sent; a declined sample goes back
                // to the pool unsent.
                let sent = self.forecast_out.send_with(|f| {
                    outcome = if injected {
                        Err(TickProblem::Failed(format!(
                            "injected fault ({FAULT_TICKS_ENV})"
                        )))
                    } else {
                        match tick::step_with_members(state, &inputs, model, settings, f, members) {
                            Err(e) => Err(TickProblem::Failed(e.to_string())),
                            Ok(()) => {
                                let json = ForecastJson::from(&*f);
                                match check_forecast(&json) {
                                    Ok(()) => Ok((json, ForecastHead::from(&*f))),
                                    Err(why) => Err(TickProblem::Withheld(why)),
                                }
                            }
                        }
                    };
                    outcome.is_ok()
                });
                if let Err(e) = sent {
                    self.throttle.warn("publish", || e.to_string());
                }
                match outcome {
                    Ok((json, head)) => {
                        answered = self.publish_answers(&head);
                        published = Some((json, head.quality));
                    }
                    Err(problem) => self.on_tick_problem(t, problem),
                }
                if let Some((n, stall)) = self.fault_stall
                    && n == self.status.ticks
                {
                    std::thread::sleep(stall);
                }
                // The operability step is part of the tick's compute.
                let compute = started.elapsed().as_secs_f64();
                self.note_compute(compute);
                if let Some(shed) = &mut self.shed {
                    let now = self.started.elapsed().as_secs_f64();
                    let change = shed.note(now, compute);
                    self.status.demand = shed.demand(now);
                    if let Some(c) = change {
                        self.log_shed(&c);
                    }
                }
            }
            (None, _) => self
                .throttle
                .warn("no_field", || "no wave field yet: no forecast".to_owned()),
            (_, None) => self.throttle.warn("no_pose", || {
                "no ship state with a valid pose yet: no forecast".to_owned()
            }),
        }
        if let Some((json, q)) = published {
            self.log_verification(t, q);
            self.status.rollout_members = json.members;
            self.status.rollout_horizon = json.horizon;
            if q & shipcast_msg::quality::LOAD_SHED != 0 {
                self.status.ticks_shed += 1;
            }
            self.status.forecasts += 1;
            self.status.quality = q;
            self.out(Item::Forecast(Box::new(json)));
        }
        if let Some(json) = answered {
            self.out(Item::Operability(json));
        }
        self.follow_manoeuvre(t, ship.as_ref());
        self.keyframes.after_tick(
            t,
            &self.state,
            self.field_json.as_deref(),
            &self.model,
            &self.settings,
        );
        self.publish_status();
        self.notify.tick_done();
        if self.limits.ticks.is_some_and(|n| self.status.ticks >= n) {
            self.done = true;
        }
    }

    /// With a standby model (`[model] turning_dir`): catches its state up on this tick's
    /// inputs (its own outputs are not verified: it published nothing), then swaps it in if
    /// the manoeuvre rule says the ship has changed manoeuvre; the next tick forecasts with it.
    fn follow_manoeuvre(&mut self, t: f64, ship: Option<&ShipSample>) {
        let Some(mut sb) = self.standby.take() else {
            return;
        };
        if let (Some(field), Some(ship)) = (&self.field, ship) {
            let unverified = ShipSample { y: None, ..*ship };
            let inputs = TickInputs {
                t,
                ship: &unverified,
                field,
                degraded: false,
                work: None,
            };
            if let Err(e) = tick::catch_up(&mut sb.state, &inputs, &sb.model, &self.settings) {
                self.throttle.warn("standby_failed", || {
                    format!("the standby model's tick t = {t} s failed: {e}; it restarts")
                });
                if let Err(e) = sb.state.restart(&sb.model, &self.settings) {
                    self.fail(e.into());
                }
            }
        }
        let was = self.model.meta.outputs == shipcast_core::features::Outputs::Turning;
        if let Some((turning, curvature)) = sb.rule.judge(&self.state, &self.model, t)
            && turning != was
        {
            std::mem::swap(&mut self.model, &mut sb.model);
            std::mem::swap(&mut self.state, &mut sb.state);
            // One sequence of forecasts whichever model issues them.
            self.state.issued = sb.state.issued;
            // The ship states held carry the realised outputs in the other model's order.
            for s in &mut self.ships {
                s.y = None;
            }
            tracing::info!(
                t,
                curvature,
                model = %self.model.id_hex(),
                "the ship is {}: forecasting with the {} model from the next tick",
                if turning { "turning" } else { "keeping its course" },
                self.model.meta.outputs.as_str()
            );
        }
        self.standby = Some(sb);
    }

    /// The operability answers to the forecast just published (`head`), from its members:
    /// computed into a loaned sample, checked ([`check_operability`]) and sent; returned for
    /// the recording. Answers that fail their check are withheld and logged (the forecast
    /// stands: it passed its own check).
    fn publish_answers(&mut self, head: &ForecastHead) -> Option<Box<OperabilityJson>> {
        let a = self.answers.as_mut()?;
        let traj = Trajectories {
            members: a.members.members,
            samples: a.members.samples,
            outputs: self.model.meta.outputs,
            y: &a.members.y,
        };
        let mut checked = None;
        let sent = a.out.send_with(|o| {
            a.step.run(&traj, head, o);
            let json = OperabilityJson::from(&*o);
            let ok = check_operability(&json);
            checked = Some(ok.map(|()| json));
            checked.as_ref().is_some_and(Result::is_ok)
        });
        if let Err(e) = sent {
            self.throttle.warn("publish", || e.to_string());
        }
        match checked? {
            Ok(json) => Some(Box::new(json)),
            Err(why) => {
                self.status.operability_withheld += 1;
                self.throttle.warn("operability_withheld", || {
                    format!(
                        "operability t = {} s withheld (not published): {why}",
                        head.t
                    )
                });
                None
            }
        }
    }

    /// A tick that published nothing: counted, logged, and the ensemble restarted (its state
    /// may be half-stepped or have produced the bad values); the daemon goes on.
    fn on_tick_problem(&mut self, t: f64, problem: TickProblem) {
        let (kind, what) = match &problem {
            TickProblem::Failed(e) => {
                self.status.tick_failures += 1;
                ("tick_failed", format!("tick t = {t} s failed: {e}"))
            }
            TickProblem::Withheld(why) => {
                self.status.forecasts_withheld += 1;
                (
                    "forecast_withheld",
                    format!("forecast t = {t} s withheld (not published): {why}"),
                )
            }
        };
        self.throttle.warn(kind, || {
            format!("{what}; the ensemble restarts (warming up again)")
        });
        if let Err(e) = self.state.restart(&self.model, &self.settings) {
            self.fail(e.into());
        }
    }

    fn note_compute(&mut self, secs: f64) {
        if self.compute.len() == COMPUTE_WINDOW {
            self.compute.pop_front();
        }
        self.compute.push_back(secs);
        self.status.tick_compute = secs;
        let recent: Vec<f64> = self.compute.iter().copied().collect();
        self.status.tick_compute_p99 = shipcast_core::stats::quantile(&recent, 0.99);
        if secs > self.model.dt() {
            self.status.late_ticks += 1;
            self.throttle.warn("late", || {
                format!(
                    "tick compute {:.0} ms exceeds the {:.0} ms tick",
                    secs * 1e3,
                    self.model.dt() * 1e3
                )
            });
        }
    }

    /// Logs the verification flags as they come and go: which envelope quantity and how far,
    /// which DoF's live skill.
    fn log_verification(&mut self, t: f64, q: u32) {
        use shipcast_core::model::envelope::QUANTITIES;
        use shipcast_msg::quality::{LIVE_SKILL_LOW, OUTSIDE_ENVELOPE};
        let v = &self.state.verify;
        let came = q & !self.last_quality;
        let went = self.last_quality & !q;
        self.last_quality = q;
        if came & OUTSIDE_ENVELOPE != 0 {
            let env = self.model.meta.envelope.as_ref();
            let what: Vec<String> = QUANTITIES
                .iter()
                .enumerate()
                .filter(|(i, _)| v.outside & (1 << i) != 0)
                .map(|(i, (name, unit))| {
                    let r = env.map(|e| &e.ranges[i]);
                    format!(
                        "{name} {:.2} {unit} ({:.2} beyond the trained {:.2}..{:.2})",
                        v.conditions[i],
                        v.outside_by[i],
                        r.map_or(f64::NAN, |r| r.min),
                        r.map_or(f64::NAN, |r| r.max)
                    )
                })
                .collect();
            tracing::warn!(
                t,
                "outside the model's training envelope: {}; forecasts flagged outside_envelope",
                what.join(", ")
            );
        }
        if went & OUTSIDE_ENVELOPE != 0 {
            tracing::info!(t, "back inside the model's training envelope");
        }
        if came & LIVE_SKILL_LOW != 0 {
            let floor = super::super::verify::var_floor(&self.model.meta.scaler_y.std);
            let skill = v.nowcast_skill(&floor);
            let names = self.model.meta.outputs.names();
            let low: Vec<String> = skill
                .iter()
                .zip(names)
                .filter(|(s, _)| **s < self.settings.verification.skill_threshold)
                .map(|(s, n)| format!("{n} {s:.2}"))
                .collect();
            tracing::warn!(
                t,
                "live nowcast skill below {}: {}; forecasts flagged live_skill_low",
                self.settings.verification.skill_threshold,
                low.join(", ")
            );
        }
        if went & LIVE_SKILL_LOW != 0 {
            tracing::info!(t, "live nowcast skill recovered");
        }
    }

    /// The live verification's scores, adaptive scale and envelope check into the status.
    fn fill_verification(&mut self) {
        let (v, vs, s) = (
            &self.state.verify,
            &self.settings.verification,
            &mut self.status,
        );
        s.outputs = self.model.outputs_code();
        if !vs.enabled || v.leads == 0 {
            s.verify_leads = 0;
            return;
        }
        let floor = super::super::verify::var_floor(&self.model.meta.scaler_y.std);
        let n = v.leads.min(shipcast_msg::VERIFY_LEADS);
        s.verify_leads = n as u32;
        s.verify_scored = v.scored;
        s.verify_window_s = vs.window_s;
        s.nowcast_skill = v.nowcast_skill(&floor);
        s.envelope_known = u32::from(self.model.meta.envelope.is_some());
        s.envelope_outside = v.outside;
        s.envelope_value = v.conditions;
        s.envelope_outside_by = v.outside_by;
        for (lead, row) in v.window.iter().enumerate().take(n) {
            for (d, c) in row.iter().enumerate() {
                s.verify_count[d][lead] = c.w as f32;
                s.verify_skill[d][lead] = c.skill(floor[d]) as f32;
                s.verify_rmse[d][lead] = c.rmse() as f32;
                s.verify_within_1sigma[d][lead] = c.within_1sigma() as f32;
                s.verify_within_2sigma[d][lead] = c.within_2sigma() as f32;
                s.sigma_scale[d][lead] = v.scale(vs, lead, d) as f32;
            }
        }
    }

    fn publish_status(&mut self) {
        self.fill_verification();
        let s = &mut self.status;
        s.version = STATUS_VERSION;
        s.seq = s.ticks - 1;
        s.ship_state_accepted = self.gate.ship_state.accepted;
        s.wave_field_accepted = self.gate.wave_field.accepted;
        s.ship_state_rejected = self.gate.ship_state.rejected;
        s.wave_field_rejected = self.gate.wave_field.rejected;
        s.wave_record_accepted = self.gate.wave_record.accepted;
        s.wave_record_rejected = self.gate.wave_record.rejected;
        s.wave_scan_accepted = self.gate.wave_scan.accepted;
        s.wave_scan_rejected = self.gate.wave_scan.rejected;
        s.recorder = self.recorder.state();
        let st = &self.recorder.stats;
        s.recorded = st.written.load(std::sync::atomic::Ordering::Relaxed);
        s.record_dropped = st.dropped.load(std::sync::atomic::Ordering::Relaxed);
        s.record_files = st.files.load(std::sync::atomic::Ordering::Relaxed);
        s.record_errors = st.errors.load(std::sync::atomic::Ordering::Relaxed);
        let status = *s;
        if let Err(e) = self.status_out.send(&status) {
            self.throttle.warn("publish", || e.to_string());
        }
        self.out(Item::Status(Box::new(StatusJson::from(&status))));
    }
}
