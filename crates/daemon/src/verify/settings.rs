//! `[verification]`: the settings of the live verification, the adaptive σ and the envelope
//! check, with their defaults and the check that names a bad key.

use serde::{Deserialize, Serialize};

use shipcast_core::model::envelope::Conditions;

/// `[verification]` as the tick uses it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct VerifySettings {
    /// Score the forecasts, adapt σ and check the envelope. Off: none of it (the forecast as
    /// before: the offline calibration's σ, no verification flag).
    pub enabled: bool,
    /// Time constant of the published scores' forgetting (s of data time).
    pub window_s: f64,
    /// Time constant of the nowcast skill behind `live_skill_low` (s).
    pub skill_window_s: f64,
    /// `live_skill_low` below this nowcast skill (any DoF).
    pub skill_threshold: f64,
    /// Verified nowcasts (effective count in the nowcast window) before `live_skill_low` may
    /// be set.
    pub skill_min_count: f64,
    /// Adapt the σ scale online.
    pub adapt: bool,
    /// The step γ of each lead's own term (log scale, per verified lead).
    pub adapt_rate: f64,
    /// The step of the term shared by a DoF's leads (log scale, per tick, on the mean over
    /// the leads verified in it).
    pub adapt_rate_shared: f64,
    /// Share of the truth the published ±2σ should hold (the update's `1 − α`).
    pub target: f64,
    /// Time constant (s of data time) of each lead's histogram of the needed scale, whose
    /// `target` quantile (but not below the offline scale) the scale is narrowed to where it
    /// is wider; 0: no narrowing beyond ACI's own.
    pub narrow_window_s: f64,
    /// Share of the way from the scale down to that quantile per verified truth (log scale).
    pub narrow_rate: f64,
    /// Verified truths (effective count in the histogram) before it may narrow the scale.
    pub narrow_min_count: f64,
    /// Bounds of the adaptive scale. The upper one is wide (1000): the scale multiplies an
    /// offline σ that can be small (a surge nowcast's, 0.02 m/s in the trained sea) while a
    /// biased nowcast elsewhere is metres per second off (following seas at 10 kn, a model
    /// of 20 kn: ×100 left ±2σ holding 3 % of the surge at the nowcast); the published σ is
    /// capped by the DoF's physical bound anyway (`output::sigma_caps`).
    pub scale_min: f64,
    pub scale_max: f64,
    /// `sigma_adapted` when a DoF's scale (its geometric mean over the leads) is beyond this
    /// factor (or its inverse).
    pub adapted_factor: f64,
    /// Check the model's training envelope (when it has one).
    pub envelope: bool,
    /// How far beyond the envelope's range a quantity may be before `outside_envelope`, in
    /// [`shipcast_core::model::envelope::QUANTITIES`] order: speed m/s, wave direction deg, spreading deg absolute;
    /// Hs, mean period, probe RMS and encounter period as a share of the nearer bound.
    pub margins: Margins,
}

/// The envelope's margins (`[verification.margins]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Margins {
    /// m/s (≈ 2 kn).
    pub speed: f64,
    /// deg.
    pub wave_direction: f64,
    /// Share of the bound.
    pub hs: f64,
    pub mean_period: f64,
    /// deg.
    pub spreading: f64,
    /// Share of the bound.
    pub probe_rms: f64,
    pub encounter_period: f64,
}

impl Default for Margins {
    fn default() -> Self {
        Self {
            speed: 1.0,
            wave_direction: 20.0,
            hs: 0.2,
            mean_period: 0.15,
            spreading: 8.0,
            probe_rms: 0.3,
            encounter_period: 0.2,
        }
    }
}

impl Margins {
    /// The margins in [`shipcast_core::model::envelope::QUANTITIES`] order (the relative ones as shares).
    pub(super) fn values(&self) -> Conditions {
        [
            self.speed,
            self.wave_direction,
            self.hs,
            self.mean_period,
            self.spreading,
            self.probe_rms,
            self.encounter_period,
        ]
    }
}

impl Default for VerifySettings {
    fn default() -> Self {
        Self {
            enabled: true,
            window_s: 600.0,
            skill_window_s: 60.0,
            skill_threshold: 0.5,
            skill_min_count: 40.0,
            adapt: true,
            adapt_rate: 0.02,
            adapt_rate_shared: 0.05,
            target: 0.95,
            narrow_window_s: 120.0,
            narrow_rate: 0.05,
            narrow_min_count: 60.0,
            scale_min: 0.25,
            scale_max: 1000.0,
            adapted_factor: 2.0,
            envelope: true,
            margins: Margins::default(),
        }
    }
}

impl VerifySettings {
    /// Verification off (settings serialised before it existed; the offline harnesses).
    pub fn off() -> Self {
        Self {
            enabled: false,
            ..Self::default()
        }
    }

    /// Checks the values: the error names the key.
    pub fn check(&self) -> Result<(), (&'static str, String)> {
        let positive = |key, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err((key, format!("{v} is not a positive number")))
            }
        };
        positive("verification.window_s", self.window_s)?;
        positive("verification.skill_window_s", self.skill_window_s)?;
        positive("verification.adapt_rate_shared", self.adapt_rate_shared)?;
        positive("verification.adapt_rate", self.adapt_rate)?;
        if !(self.narrow_window_s.is_finite() && self.narrow_window_s >= 0.0) {
            return Err((
                "verification.narrow_window_s",
                format!("{} is not a number ≥ 0 (0: off)", self.narrow_window_s),
            ));
        }
        if !(self.narrow_rate.is_finite() && (0.0..=1.0).contains(&self.narrow_rate)) {
            return Err((
                "verification.narrow_rate",
                format!("{} is not a share from 0 to 1", self.narrow_rate),
            ));
        }
        if self.narrow_min_count.is_nan() || self.narrow_min_count < 0.0 {
            return Err((
                "verification.narrow_min_count",
                format!("{} is negative", self.narrow_min_count),
            ));
        }
        positive("verification.scale_min", self.scale_min)?;
        positive("verification.adapted_factor", self.adapted_factor)?;
        if self.skill_min_count.is_nan() || self.skill_min_count < 0.0 {
            return Err((
                "verification.skill_min_count",
                format!("{} is negative", self.skill_min_count),
            ));
        }
        if !self.skill_threshold.is_finite() || self.skill_threshold > 1.0 {
            return Err((
                "verification.skill_threshold",
                format!("{} is not a number ≤ 1", self.skill_threshold),
            ));
        }
        if !(self.target > 0.0 && self.target < 1.0) {
            return Err((
                "verification.target",
                format!("{} is not in (0, 1)", self.target),
            ));
        }
        if !(self.scale_max.is_finite() && self.scale_max >= self.scale_min) {
            return Err((
                "verification.scale_max",
                format!("{} is not ≥ scale_min {}", self.scale_max, self.scale_min),
            ));
        }
        let m = &self.margins;
        for (key, v) in [
            ("verification.margins.speed", m.speed),
            ("verification.margins.wave_direction", m.wave_direction),
            ("verification.margins.hs", m.hs),
            ("verification.margins.mean_period", m.mean_period),
            ("verification.margins.spreading", m.spreading),
            ("verification.margins.probe_rms", m.probe_rms),
            ("verification.margins.encounter_period", m.encounter_period),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err((key, format!("{v} is not a number ≥ 0")));
            }
        }
        Ok(())
    }
}
