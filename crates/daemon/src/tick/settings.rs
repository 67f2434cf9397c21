//! What a tick computes (`TickSettings`: ensemble, horizon, flags' thresholds) and the horizon's
//! frame.

use serde::{Deserialize, Serialize};

use super::Model;
use super::verify::VerifySettings;
use shipcast_core::model::ensemble::{Mode, RolloutMasks};
use shipcast_msg::{FORECAST_DOFS, MAX_HORIZON};

/// Which path the probes follow over the horizon (`[ensemble] frame`) for a model that runs
/// anchored (the estimated-frame models follow the paper's mean track whatever this says).
/// `TickSettings` serialised before the closed loop existed ran the mean-motion frame (the
/// serde default); the daemon's configured default is `[ensemble] frame = "closed_loop"`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HorizonFrame {
    /// The live ship's mean motion moved on ([`frame::mean_motion_path`]): one path for all
    /// members, computed before the rollout.
    #[default]
    MeanMotion,
    /// Each member along its own predicted track: step `h + 1`'s probes where the member's
    /// step-`h` surge, sway and yaw (or yaw rate) take the ship from the live pose
    /// ([`closed_loop`]); the members' spread then carries the track's uncertainty.
    ClosedLoop,
    /// One predicted track from the ensemble mean's outputs, shared by the members.
    ClosedLoopMean,
}

impl HorizonFrame {
    /// The name in configs, reports and the calibration block.
    pub fn as_str(self) -> &'static str {
        match self {
            HorizonFrame::MeanMotion => "mean_motion",
            HorizonFrame::ClosedLoop => "closed_loop",
            HorizonFrame::ClosedLoopMean => "closed_loop_mean",
        }
    }

    /// Every frame, in the order of the docs.
    pub const ALL: [HorizonFrame; 3] = [
        HorizonFrame::MeanMotion,
        HorizonFrame::ClosedLoop,
        HorizonFrame::ClosedLoopMean,
    ];

    /// The frame named `name` ([`HorizonFrame::as_str`]); the error lists the names.
    pub fn parse(name: &str) -> Result<Self, String> {
        Self::ALL
            .into_iter()
            .find(|f| f.as_str() == name)
            .ok_or_else(|| {
                let names: Vec<&str> = Self::ALL.iter().map(|f| f.as_str()).collect();
                format!("{name:?} is not one of {}", names.join(", "))
            })
    }

    /// The frame a calibration block was fitted for (`calibration.frame`; blocks written
    /// before the closed loop existed say nothing and were fitted on the mean-motion frame).
    pub fn of_calibration(c: &shipcast_core::model::dir::Calibration) -> Option<Self> {
        if c.frame.is_empty() {
            return Some(HorizonFrame::MeanMotion);
        }
        Self::parse(&c.frame).ok()
    }
}

/// What a tick computes: ensemble, horizon, flags' thresholds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TickSettings {
    /// Ensemble members N.
    pub members: usize,
    /// Horizon steps H (of the model's dt).
    pub horizon: usize,
    /// Seed of the members' dropout masks.
    pub seed: u64,
    /// MC dropout (true) or the deterministic network (false, every member equal).
    pub monte_carlo: bool,
    /// Ticks after a (re)start flagged as warming up.
    pub warmup_ticks: u64,
    /// A ship state older than this (s of data time) makes the forecast stale.
    pub ship_state_max_age: f64,
    /// A wave field in effect for longer than this (s) makes it stale; 0 = never (a
    /// phase-resolved field stays valid as it propagates).
    pub wave_field_max_age: f64,
    /// The horizon frame (`[ensemble] frame`).
    #[serde(default)]
    pub frame: HorizonFrame,
    /// The members' dropout masks over the horizon (`[ensemble] rollout_masks`).
    #[serde(default)]
    pub rollout_masks: RolloutMasks,
    /// Live verification, adaptive σ and the envelope check (`[verification]`; settings
    /// serialised before it existed read as off).
    #[serde(default = "VerifySettings::off")]
    pub verification: VerifySettings,
}

impl TickSettings {
    /// Checks the settings against the model: the error names the key.
    pub fn check(&self, model: &Model) -> Result<(), (&'static str, String)> {
        if self.members == 0 || self.members > 4096 {
            return Err(("members", format!("{} is not in 1..=4096", self.members)));
        }
        if self.horizon > MAX_HORIZON {
            return Err((
                "horizon",
                format!("{} steps exceed the maximum of {MAX_HORIZON}", self.horizon),
            ));
        }
        if model.meta.spec.outputs != FORECAST_DOFS {
            return Err((
                "model",
                format!(
                    "the model has {} outputs, a forecast carries {FORECAST_DOFS}",
                    model.meta.spec.outputs
                ),
            ));
        }
        Ok(())
    }

    pub(super) fn mode(&self) -> Mode {
        if self.monte_carlo {
            Mode::MonteCarlo
        } else {
            Mode::Deterministic
        }
    }
}
