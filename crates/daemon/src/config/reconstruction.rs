//! `[reconstruction]`: the wave field reconstructed on board (a wave sensor's records or a wave
//! radar's scans) instead of received, and its check.

use serde::{Deserialize, Serialize};

use crate::radar_feed::RadarFeedConfig;
use shipcast_core::waves::reconstruct::{DirectionSetting, MAX_SAMPLES, ReconstructConfig, Taper};
use shipcast_core::waves::{Depth, ReconstructError};

/// What `[reconstruction]` reconstructs the field from.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ReconstructionSource {
    /// A wave sensor's elevation samples (`wave_record`, `waves::reconstruct`).
    #[default]
    Sensor,
    /// A wave radar's scans (`wave_scan`, `waves::reconstruct::radar`, `[reconstruction.radar]`).
    Radar,
}

impl ReconstructionSource {
    /// The name in configs and in `model.json`'s `calibration_by_source`.
    pub fn as_str(self) -> &'static str {
        match self {
            ReconstructionSource::Sensor => "sensor",
            ReconstructionSource::Radar => "radar",
        }
    }
}

/// `[reconstruction]`: the wave field reconstructed from the `wave_record` input (a wave
/// sensor's elevation samples, `docs/reconstruction.md`) or, with `source = "radar"`, from the
/// `wave_scan` input (a wave radar's scans, `docs/radar.md`), on its own thread.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ReconstructionSection {
    /// Reconstruct the field from `wave_record` (or `wave_scan`) and forecast from it; received
    /// `wave_field`s are then counted but neither used nor recorded. Default false.
    pub enabled: bool,
    /// The input: `"sensor"` (`wave_record`, the keys below) or `"radar"` (`wave_scan`, the
    /// inversion of `[reconstruction.radar]`, with `direction` and `every_ticks` from here).
    /// Default sensor. The other input is still gated and recorded, not used.
    pub source: ReconstructionSource,
    /// Window `T` of records each reconstruction fits (s, > 0). Default 120. No field before
    /// the records span it.
    pub window_s: f64,
    /// Sample interval of the sensor's grid (s, > 0): the window is resampled to it, samples
    /// within a quarter of it taken as they are, missing ones as gaps. Default 0.5 (2 Hz).
    pub sample_dt_s: f64,
    /// Cadence: a reconstruction starts every this many ticks (count, ≥ 1); the field it gives
    /// is used from the first tick after it finishes (lockstep: always the next tick). Default 2
    /// (every 1 s with the 0.5 s tick).
    pub every_ticks: u64,
    /// The waves' mean direction of travel: `{ kind = "given", direction_deg = … }` (degrees,
    /// earth frame, counter-clockwise from earth x, where the waves go). `estimate` needs three
    /// or more sensors and `wave_record` carries one, so it is refused. Default given, 45°: the
    /// paper's sea from 135° off the bow of a ship heading along earth x.
    pub direction: DirectionSetting,
    /// Lowest frequency kept (rad/s, > 0). Default 0.25.
    pub omega_min: f64,
    /// Highest frequency kept (rad/s, > omega_min, ≤ π / sample_dt_s). Default 1.2. It sets the
    /// slowest group velocity: a sensor moving with the ship at a speed among the retained
    /// group velocities has an empty prediction zone (docs/reconstruction.md).
    pub omega_max: f64,
    /// Most components kept (the strongest bins, 1..=512). Default 200.
    pub max_components: usize,
    /// Longest run of missing samples tolerated (s, ≥ 0). Default 1.
    pub max_gap_s: f64,
    /// Tikhonov regularisation of the fit (-, relative to the mean diagonal, in [0, 1)).
    /// Default 1e-2, not the library's 1e-12: a sensor moving with the ship in following or
    /// quartering seas sees pairs of frequencies at one encounter frequency (fold-over at
    /// ω = g / 2U), and an unregularised fit gives them huge opposite amplitudes that cancel on
    /// the sensor's track only. Measured on the sensor scenario (one 300 s voyage, relative RMS
    /// error of η at the ship's CG at 0 / 5 / 10 / 20 / 40 s ahead): 1e-12 → 6.1 / 10 / 30 /
    /// 114 / 328; 1e-3 → 0.52 / 0.48 / 0.80 / 1.3 / 2.4; 1e-2 → 0.60 / 0.48 / 0.63 / 1.0 /
    /// 1.7; 1e-1 → 1.2 / 0.66 / 0.77 / 1.4 / 1.7.
    pub regularisation: f64,
    /// Time weighting of the window: `{ kind = "tukey", alpha = 0.2 }` (default), `none`, `hann`.
    pub taper: Taper,
    /// Wavenumber rule: `{ kind = "deep" }` (default) or `{ kind = "finite", h = … }` (m).
    pub depth: Depth,
    /// `[reconstruction.radar]`: the radar's feed and inversion (`daemon::radar_feed::
    /// RadarFeedConfig`, every key documented there): `every_s` (s of data time between
    /// inversions, default 2), `direction` (given or estimated from the scans; default
    /// estimate) and `[reconstruction.radar.inversion]` (`waves::reconstruct::radar::
    /// RadarInversionConfig`: `window_s` 80 s, `omega_min` 0.3 / `omega_max` 1.6 rad/s,
    /// `omega_count` 110, `range_max_m` 1200 m, `direction_half_width_deg` 10,
    /// `direction_count` 3, `max_samples` 6000, `regularisation` 1e-3, `zone_energy` 0.95,
    /// `censored_iterations` 0, `ray_average_m` 60 m, `seed` 7, `depth` deep). Used with `source = "radar"` (instead of this section's sensor
    /// keys, `direction` and `every_ticks`).
    pub radar: RadarFeedConfig,
}

impl Default for ReconstructionSection {
    fn default() -> Self {
        let r = ReconstructConfig::default();
        Self {
            enabled: false,
            window_s: r.window_s,
            sample_dt_s: 0.5,
            every_ticks: 2,
            direction: DirectionSetting::Given {
                direction_deg: 45.0,
            },
            omega_min: r.omega_min,
            omega_max: r.omega_max,
            max_components: r.max_components,
            max_gap_s: r.max_gap_s,
            regularisation: 1e-2,
            taper: r.taper,
            depth: r.depth,
            source: ReconstructionSource::Sensor,
            radar: RadarFeedConfig::default(),
        }
    }
}

impl ReconstructionSection {
    /// The reconstruction's own configuration.
    pub fn reconstruct_config(&self) -> ReconstructConfig {
        ReconstructConfig {
            window_s: self.window_s,
            taper: self.taper,
            omega_min: self.omega_min,
            omega_max: self.omega_max,
            max_components: self.max_components,
            direction: self.direction,
            depth: self.depth,
            max_gap_s: self.max_gap_s,
            regularisation: self.regularisation,
        }
    }

    /// Checks every key; the error names it.
    pub fn check(&self) -> Result<(), (&'static str, String)> {
        if let Err((key, reason)) = self.radar.validate() {
            let key = match key.as_str() {
                "every_s" => "reconstruction.radar.every_s",
                "direction" => "reconstruction.radar.direction",
                "inversion.window_s" => "reconstruction.radar.inversion.window_s",
                "inversion.omega_min" => "reconstruction.radar.inversion.omega_min",
                "inversion.omega_max" => "reconstruction.radar.inversion.omega_max",
                "inversion.omega_count" => "reconstruction.radar.inversion.omega_count",
                "inversion.range_max_m" => "reconstruction.radar.inversion.range_max_m",
                "inversion.direction_half_width_deg" => {
                    "reconstruction.radar.inversion.direction_half_width_deg"
                }
                "inversion.direction_count" => "reconstruction.radar.inversion.direction_count",
                "inversion.max_samples" => "reconstruction.radar.inversion.max_samples",
                "inversion.regularisation" => "reconstruction.radar.inversion.regularisation",
                "inversion.zone_energy" => "reconstruction.radar.inversion.zone_energy",
                "inversion.depth" => "reconstruction.radar.inversion.depth",
                _ => "reconstruction.radar",
            };
            return Err((key, reason));
        }
        if !(self.sample_dt_s.is_finite() && self.sample_dt_s > 0.0) {
            return Err((
                "reconstruction.sample_dt_s",
                format!("{} must be a positive number", self.sample_dt_s),
            ));
        }
        if self.every_ticks == 0 {
            return Err((
                "reconstruction.every_ticks",
                "must be at least 1".to_owned(),
            ));
        }
        if let Err(ReconstructError::Config { key, reason }) = self.reconstruct_config().validate()
        {
            let key = match key {
                "window_s" => "reconstruction.window_s",
                "taper" => "reconstruction.taper",
                "omega_min" => "reconstruction.omega_min",
                "omega_max" => "reconstruction.omega_max",
                "max_components" => "reconstruction.max_components",
                "direction" => "reconstruction.direction",
                "depth" => "reconstruction.depth",
                "max_gap_s" => "reconstruction.max_gap_s",
                "regularisation" => "reconstruction.regularisation",
                _ => "reconstruction",
            };
            return Err((key, reason));
        }
        let n = (self.window_s / self.sample_dt_s).round();
        if !(8.0..=MAX_SAMPLES as f64).contains(&n) {
            return Err((
                "reconstruction.window_s",
                format!(
                    "{} s at {} s is {n} samples; need 8..={MAX_SAMPLES}",
                    self.window_s, self.sample_dt_s
                ),
            ));
        }
        let nyquist = std::f64::consts::PI / self.sample_dt_s;
        if self.omega_max > nyquist {
            return Err((
                "reconstruction.omega_max",
                format!(
                    "{} rad/s is above the Nyquist frequency π / sample_dt_s = {nyquist:.3} rad/s",
                    self.omega_max
                ),
            ));
        }
        if matches!(self.direction, DirectionSetting::Estimate { .. }) {
            return Err((
                "reconstruction.direction",
                "estimate needs three or more sensors and wave_record carries one: give \
                 { kind = \"given\", direction_deg = … }"
                    .to_owned(),
            ));
        }
        Ok(())
    }
}
