//! The configuration's check: every value in range, the error naming the key (one step per
//! group of sections).

use super::ServeConfig;

/// A check's result: the offending key and why.
type Checked = Result<(), (&'static str, String)>;

/// A day (s): the bound of most durations.
const DAY: f64 = 86_400.0;

/// `v` a finite number above 0.
fn positive(key: &'static str, v: f64) -> Checked {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err((key, format!("{v} must be a positive number")))
    }
}

/// `v` a finite number ≥ 0.
fn non_negative(key: &'static str, v: f64) -> Checked {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err((key, format!("{v} must be a number ≥ 0")))
    }
}

/// `v` at most `max` (in `unit`). Upper bounds: "positive" is not enough, a duration past
/// ~1.8e19 s panics `Duration::from_secs_f64` and a day-long tick setting is a typo, not a
/// choice.
fn at_most(key: &'static str, v: f64, max: f64, unit: &str) -> Checked {
    if v <= max {
        Ok(())
    } else {
        Err((
            key,
            format!("{v} {unit} is above the limit of {max} {unit}"),
        ))
    }
}

impl ServeConfig {
    /// Checks every value; the error names the key.
    pub fn check(&self) -> Checked {
        self.check_model_and_ensemble()?;
        self.check_inputs()?;
        self.check_shed_clock_services()?;
        self.check_recording()?;
        self.check_keyframe_log_views()
    }

    /// `[model]` and `[ensemble]`.
    fn check_model_and_ensemble(&self) -> Checked {
        let m = &self.model;
        positive("model.turn_leave", m.turn_leave)?;
        positive("model.turn_enter", m.turn_enter)?;
        if m.turn_enter <= m.turn_leave {
            return Err((
                "model.turn_enter",
                format!(
                    "{} must be above model.turn_leave = {} (the hysteresis between them keeps \
                     the daemon from switching back and forth)",
                    m.turn_enter, m.turn_leave
                ),
            ));
        }
        positive("model.ship_length_m", m.ship_length_m)?;
        at_most("model.ship_length_m", m.ship_length_m, 1000.0, "m")?;
        let e = &self.ensemble;
        if !(1..=4096).contains(&e.members) {
            return Err((
                "ensemble.members",
                format!("{} is not in 1..=4096", e.members),
            ));
        }
        if e.horizon > shipcast_msg::MAX_HORIZON {
            return Err((
                "ensemble.horizon",
                format!("{} is not in 0..={}", e.horizon, shipcast_msg::MAX_HORIZON),
            ));
        }
        non_negative("ensemble.warmup_s", e.warmup_s)?;
        at_most("ensemble.warmup_s", e.warmup_s, DAY, "s")?;
        Ok(())
    }

    /// `[inputs]`: the input gate's limits.
    fn check_inputs(&self) -> Checked {
        let i = &self.inputs;
        positive("inputs.ship_state_max_age_s", i.ship_state_max_age_s)?;
        at_most(
            "inputs.ship_state_max_age_s",
            i.ship_state_max_age_s,
            3600.0,
            "s",
        )?;
        non_negative("inputs.wave_field_max_age_s", i.wave_field_max_age_s)?;
        at_most(
            "inputs.wave_field_max_age_s",
            i.wave_field_max_age_s,
            30.0 * DAY,
            "s",
        )?;
        positive("inputs.max_time_jump_s", i.max_time_jump_s)?;
        at_most("inputs.max_time_jump_s", i.max_time_jump_s, DAY, "s")?;
        positive("inputs.max_speed_mps", i.max_speed_mps)?;
        at_most("inputs.max_speed_mps", i.max_speed_mps, 340.0, "m/s")?;
        non_negative("inputs.position_slack_m", i.position_slack_m)?;
        at_most("inputs.position_slack_m", i.position_slack_m, 1e5, "m")?;
        positive("inputs.max_yaw_rate_dps", i.max_yaw_rate_dps)?;
        at_most("inputs.max_yaw_rate_dps", i.max_yaw_rate_dps, 360.0, "°/s")?;
        non_negative("inputs.yaw_slack_deg", i.yaw_slack_deg)?;
        at_most("inputs.yaw_slack_deg", i.yaw_slack_deg, 360.0, "°")?;
        positive("inputs.max_ahead_s", i.max_ahead_s)?;
        at_most(
            "inputs.max_ahead_s",
            i.max_ahead_s,
            i.max_time_jump_s,
            "s (inputs.max_time_jump_s)",
        )?;
        if !(1..=1000).contains(&i.jump_confirm_states) {
            return Err((
                "inputs.jump_confirm_states",
                format!("{} must be 1 to 1000 states", i.jump_confirm_states),
            ));
        }
        Ok(())
    }

    /// `[shed]`, `[clock]` and `[services]`.
    fn check_shed_clock_services(&self) -> Checked {
        let sh = &self.shed;
        if !(sh.busy > 0.0 && sh.busy <= 1.0) {
            return Err((
                "shed.busy",
                format!("{} must be a share of the wall clock in (0, 1]", sh.busy),
            ));
        }
        positive("shed.window_s", sh.window_s)?;
        at_most("shed.window_s", sh.window_s, 3600.0, "s")?;
        non_negative("shed.restore_after_s", sh.restore_after_s)?;
        at_most("shed.restore_after_s", sh.restore_after_s, DAY, "s")?;
        if !(1..=4096).contains(&sh.min_members) {
            return Err((
                "shed.min_members",
                format!("{} is not in 1..=4096", sh.min_members),
            ));
        }
        non_negative("shed.min_horizon_s", sh.min_horizon_s)?;
        at_most("shed.min_horizon_s", sh.min_horizon_s, 3600.0, "s")?;
        non_negative("clock.live_latency_s", self.clock.live_latency_s)?;
        at_most("clock.live_latency_s", self.clock.live_latency_s, 60.0, "s")?;
        let p = &self.services.prefix;
        if p.is_empty() || p.len() > 200 || !p.is_ascii() || p.contains(char::is_whitespace) {
            return Err((
                "services.prefix",
                format!("{p:?} must be 1 to 200 ASCII characters without spaces"),
            ));
        }
        if self.services.node_name.is_empty() || self.services.node_name.len() > 100 {
            return Err((
                "services.node_name",
                "must be 1 to 100 characters".to_owned(),
            ));
        }
        Ok(())
    }

    /// `[recording]`.
    fn check_recording(&self) -> Checked {
        let r = &self.recording;
        positive("recording.flush_interval_s", r.flush_interval_s)?;
        if r.flush_interval_s > 2.0 {
            return Err((
                "recording.flush_interval_s",
                format!(
                    "{} s: at most 2 s, so a crash loses little",
                    r.flush_interval_s
                ),
            ));
        }
        positive("recording.rotate_mb", r.rotate_mb)?;
        at_most("recording.rotate_mb", r.rotate_mb, 1e7, "MB")?;
        positive("recording.rotate_s", r.rotate_s)?;
        at_most("recording.rotate_s", r.rotate_s, 365.0 * DAY, "s")?;
        non_negative("recording.keep_mb", r.keep_mb)?;
        at_most("recording.keep_mb", r.keep_mb, 1e12, "MB")?;
        if r.keep_mb > 0.0 && r.keep_mb < r.rotate_mb {
            return Err((
                "recording.keep_mb",
                format!(
                    "{} MB is less than rotate_mb ({} MB): every finished file would be deleted at once",
                    r.keep_mb, r.rotate_mb
                ),
            ));
        }
        if r.queue == 0 || r.queue > 1 << 20 {
            return Err((
                "recording.queue",
                format!("{} is not in 1..={}", r.queue, 1 << 20),
            ));
        }
        if r.prefix.is_empty() || r.prefix.contains('/') {
            return Err((
                "recording.prefix",
                format!("{:?} must be a non-empty file name part", r.prefix),
            ));
        }
        Ok(())
    }

    /// `[keyframe]`, `[log]`, `[foxglove]`, `[crew]`, `[reconstruction]` and `[verification]`.
    fn check_keyframe_log_views(&self) -> Checked {
        let k = &self.keyframe;
        positive("keyframe.interval_s", k.interval_s)?;
        at_most("keyframe.interval_s", k.interval_s, 3600.0, "s")?;
        positive("keyframe.max_age_s", k.max_age_s)?;
        at_most("keyframe.max_age_s", k.max_age_s, DAY, "s")?;
        if k.path.to_str().is_some_and(|p| p.ends_with('/')) {
            return Err((
                "keyframe.path",
                format!("{} names a directory, not a file", k.path.display()),
            ));
        }
        positive("log.throttle_s", self.log.throttle_s)?;
        at_most("log.throttle_s", self.log.throttle_s, DAY, "s")?;
        non_negative("log.summary_s", self.log.summary_s)?;
        at_most("log.summary_s", self.log.summary_s, DAY, "s")?;
        if self.foxglove.host.trim().is_empty() {
            return Err(("foxglove.host", "must name an address".to_owned()));
        }
        self.crew.check()?;
        self.reconstruction.check()?;
        self.verification.check()?;
        Ok(())
    }
}
