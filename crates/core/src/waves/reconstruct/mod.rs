//! Reconstruction of a phase-resolved sea from measured elevation records, and the prediction
//! zone in which the reconstructed field is valid.
//!
//! Input: elevation records `η(t)` at one or more earth-frame points ([`ElevationRecords`]: a
//! common time grid `t0 + i dt`, a fixed position per point or one per sample for a sensor that
//! moves with the ship). Output: an ordinary [`WaveField`] (long-crested, every component in
//! one mean direction of travel) plus the [`PredictionZone`] carried beside it
//! ([`Reconstruction`]). Owns the estimation and the zone; the field's elevation is
//! [`WaveField`]'s, the wavenumber rule [`dispersion`]'s, and how records arrive (messages,
//! voyages) `shipcast_msg::wave_record`'s.
//!
//! Method ([`reconstruct`]):
//! 1. The last `window_s` of the records (`n = round(window_s / dt)` samples, period
//!    `T = n dt`). Missing samples are NaN: a run of NaN longer than `max_gap_s` is an error
//!    ([`ReconstructError::Gap`]); shorter runs are linearly interpolated for the FFT stage and
//!    left out of the least-squares fit (so a short gap costs a little accuracy, never a wrong
//!    value).
//! 2. FFT stage (rustfft): each record, tapered ([`Taper`]) and with its mean removed, gives a
//!    complex amplitude `C_pj = a e^{iψ}` at each FFT bin `ω_j = 2π j / T` inside the band
//!    `[omega_min, omega_max]`. The bins' summed power ranks them; the `max_components`
//!    strongest are kept. With [`DirectionSetting::Estimate`] and ≥ 3 non-collinear points the
//!    mean direction of travel maximises the beam power
//!    `Σ_j |Σ_p C_pj e^{i k_j (x_p cos θ + y_p sin θ)}|²` over a grid of `θ` (parabolic refine),
//!    which is the least-squares direction of a long-crested sea at fixed points.
//! 3. Fit stage: a weighted least-squares fit of `η_i ≈ c + Σ_j Re[Z_j e^{i(ω_j τ_i − k_j s_i)}]`
//!    over every valid sample of every point, with `τ_i` the time from the window start, `s_i`
//!    the sample's position projected on the direction of travel, `k_j` from `ω_j` by the
//!    [`Depth`] rule, the taper as weights and a small Tikhonov term (`regularisation`, relative
//!    to the mean diagonal). At fixed points with no taper this is exactly the FFT; it also
//!    handles moving sensors (per-sample positions) and gaps. `a_j = |Z_j|`, and the phase is
//!    moved to absolute data time (`φ_j = arg Z_j − ω_j t_start`).
//!
//! Exactness: a component on an FFT bin is recovered to rounding (amplitude, frequency, phase;
//! the unit tests hold it to 1e-9). Off a bin its energy leaks into the neighbouring bins; the
//! field still reproduces the record inside the window (see the unit test for the tolerance).

use std::f64::consts::{PI, TAU};

use super::{Component, Depth, WaveField, dispersion, heading};

/// Most samples per record accepted (guards a typo against allocating gigabytes): 1 h at 64 Hz.
pub const MAX_SAMPLES: usize = 230_400;
/// Most points accepted.
pub const MAX_POINTS: usize = 64;

/// How the records are weighted in time before the FFT and in the fit.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Taper {
    /// Every sample weighs 1 (rectangular window).
    None,
    /// Hann window `sin²(π i / (n − 1))`.
    Hann,
    /// Tukey (tapered cosine) window: flat, with half-cosine ramps over the fraction `alpha`
    /// (-, in (0, 1]) of the window, half at each end; `alpha = 1` is Hann.
    Tukey { alpha: f64 },
}

impl Taper {
    /// The weights of an `n`-sample window.
    pub fn weights(self, n: usize) -> Vec<f64> {
        let ramp = |u: f64| 0.5 * (1.0 - (PI * u).cos()); // 0 → 0, 1 → 1
        let last = n.saturating_sub(1).max(1) as f64;
        (0..n)
            .map(|i| {
                let x = i as f64 / last; // 0..=1
                match self {
                    Taper::None => 1.0,
                    Taper::Hann => ramp(2.0 * x.min(1.0 - x)),
                    Taper::Tukey { alpha } => {
                        let edge = x.min(1.0 - x); // 0..=0.5
                        let half = 0.5 * alpha;
                        if edge >= half { 1.0 } else { ramp(edge / half) }
                    }
                }
            })
            .collect()
    }
}

/// The mean direction of travel: given, or estimated from the records.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum DirectionSetting {
    /// Known direction of travel (degrees in the file, earth frame, counter-clockwise from
    /// earth x, the convention of [`Component::direction`]; where the waves GO, not where they
    /// come from).
    Given { direction_deg: f64 },
    /// Estimate it (needs ≥ 3 points whose mean positions are not collinear): beam power over
    /// a grid of `step_deg` (degrees, > 0 and ≤ 10; default 1) on the full circle, refined by
    /// a parabola through the best grid value and its neighbours.
    Estimate {
        #[serde(default = "default_step_deg")]
        step_deg: f64,
    },
}

fn default_step_deg() -> f64 {
    1.0
}

/// How to reconstruct; every key has a default (`ReconstructConfig::default()`).
///
/// ```toml
/// window_s = 120.0                                  # s
/// taper = { kind = "tukey", alpha = 0.2 }           # or "none", "hann"
/// omega_min = 0.25                                  # rad/s
/// omega_max = 1.2                                   # rad/s
/// max_components = 200
/// direction = { kind = "given", direction_deg = 45.0 }   # or { kind = "estimate", step_deg = 1.0 }
/// depth = { kind = "deep" }                         # or { kind = "finite", h = 60.0 }
/// max_gap_s = 1.0                                   # s
/// regularisation = 1e-12
/// ```
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ReconstructConfig {
    /// Window length `T` (s), > 0: the last `round(window_s / dt)` samples are used (the
    /// records must hold at least that many). Default 120. Longer windows resolve frequency
    /// finer (`2π/T`) and widen the prediction zone (see [`PredictionZone`]).
    pub window_s: f64,
    /// Time weighting; default Tukey with `alpha = 0.2` (10 % ramps at each end: little
    /// leakage, yet the newest samples, which matter most for prediction, keep weight 1 until
    /// the last 10 %).
    pub taper: Taper,
    /// Lowest frequency kept (rad/s), > 0; default 0.25 (a 25 s period). The lowest kept
    /// frequency sets the fastest group velocity and so how far ahead the zone reaches.
    pub omega_min: f64,
    /// Highest frequency kept (rad/s), > `omega_min` and ≤ the Nyquist frequency `π/dt`;
    /// default 1.2 (a 5.2 s period). The highest sets the slowest group velocity and so how
    /// late the zone opens down-wave.
    pub omega_max: f64,
    /// Most components kept (the strongest FFT bins), 1..=512; default 200.
    pub max_components: usize,
    /// The mean direction of travel; default estimate with a 1° grid.
    pub direction: DirectionSetting,
    /// Wavenumber rule; default deep water.
    pub depth: Depth,
    /// Longest run of missing (NaN) samples tolerated (s), ≥ 0; default 1.0. Longer gaps are an
    /// error; shorter ones are left out of the fit.
    pub max_gap_s: f64,
    /// Tikhonov regularisation of the fit (-, relative to the mean diagonal of the normal
    /// matrix), ≥ 0 and < 1; default 1e-12 (numerical safety only; raise it for a moving sensor
    /// whose encounter frequencies fold over in following seas). It biases amplitudes low by
    /// about this fraction.
    pub regularisation: f64,
}

impl Default for ReconstructConfig {
    fn default() -> Self {
        Self {
            window_s: 120.0,
            taper: Taper::Tukey { alpha: 0.2 },
            omega_min: 0.25,
            omega_max: 1.2,
            max_components: 200,
            direction: DirectionSetting::Estimate {
                step_deg: default_step_deg(),
            },
            depth: Depth::Deep,
            max_gap_s: 1.0,
            regularisation: 1e-12,
        }
    }
}

impl ReconstructConfig {
    /// The defaults with a given direction of travel `direction` (rad, earth frame, as
    /// [`Component::direction`]).
    pub fn with_direction(direction: f64) -> Self {
        Self {
            direction: DirectionSetting::Given {
                direction_deg: direction.to_degrees(),
            },
            ..Self::default()
        }
    }

    /// Checks every key; the error names it.
    pub fn validate(&self) -> Result<(), ReconstructError> {
        let bad = |key: &'static str, reason: String| Err(ReconstructError::Config { key, reason });
        if !(self.window_s.is_finite() && self.window_s > 0.0) {
            return bad(
                "window_s",
                format!("must be finite and > 0 s, got {}", self.window_s),
            );
        }
        match self.taper {
            Taper::Tukey { alpha } if !(alpha > 0.0 && alpha <= 1.0) => {
                return bad(
                    "taper",
                    format!("tukey alpha must be in (0, 1], got {alpha}"),
                );
            }
            _ => {}
        }
        if let Err((key, reason)) = check_band(self.omega_min, self.omega_max) {
            return bad(key, reason);
        }
        if !(1..=512).contains(&self.max_components) {
            return bad(
                "max_components",
                format!("must be in 1..=512, got {}", self.max_components),
            );
        }
        match self.direction {
            DirectionSetting::Given { direction_deg } if !direction_deg.is_finite() => {
                return bad(
                    "direction",
                    format!("direction_deg must be finite, got {direction_deg}"),
                );
            }
            DirectionSetting::Estimate { step_deg } if !(step_deg > 0.0 && step_deg <= 10.0) => {
                return bad(
                    "direction",
                    format!("step_deg must be in (0, 10] degrees, got {step_deg}"),
                );
            }
            _ => {}
        }
        if let Depth::Finite { h } = self.depth
            && !(h.is_finite() && h > 0.0)
        {
            return bad("depth", format!("h must be finite and > 0 m, got {h}"));
        }
        if !(self.max_gap_s.is_finite() && self.max_gap_s >= 0.0) {
            return bad(
                "max_gap_s",
                format!("must be finite and >= 0 s, got {}", self.max_gap_s),
            );
        }
        if !(self.regularisation >= 0.0 && self.regularisation < 1.0) {
            return bad(
                "regularisation",
                format!("must be in [0, 1), got {}", self.regularisation),
            );
        }
        Ok(())
    }
}

/// The elevation record of one point.
#[derive(Debug, Clone, PartialEq)]
pub struct PointRecord {
    /// Earth-frame position (m): one entry for a fixed point, or one per sample for a sensor
    /// that moves.
    pub positions: Vec<[f64; 2]>,
    /// Elevation (m, z up) per sample; NaN marks a missing sample.
    pub eta: Vec<f64>,
}

impl PointRecord {
    /// A record at a fixed point `(x, y)` (m).
    pub fn fixed(x: f64, y: f64, eta: Vec<f64>) -> Self {
        Self {
            positions: vec![[x, y]],
            eta,
        }
    }

    /// The position (m) of sample `i`.
    pub fn position(&self, i: usize) -> [f64; 2] {
        if self.positions.len() == 1 {
            self.positions[0]
        } else {
            self.positions[i]
        }
    }
}

/// Elevation records on one time grid: sample `i` of every point is at `t0 + i dt`.
#[derive(Debug, Clone, PartialEq)]
pub struct ElevationRecords {
    /// Data time of the first sample (s).
    pub t0: f64,
    /// Sample interval (s), > 0.
    pub dt: f64,
    /// One record per point, all of the same length.
    pub points: Vec<PointRecord>,
}

/// A reconstructed sea and where it is valid.
#[derive(Debug, Clone, PartialEq)]
pub struct Reconstruction {
    /// The sea, as the simulator's: phases relative to data time 0 and the earth origin.
    pub field: WaveField,
    /// Where and until when [`Reconstruction::field`] is valid.
    pub zone: PredictionZone,
    /// Whether the direction was estimated (else given).
    pub direction_estimated: bool,
    /// RMS (m) of the fit's residual over the valid samples of the window (sensor noise,
    /// off-bin leakage, short-crestedness and out-of-band energy all show here).
    pub residual_rms: f64,
    /// Number of samples the fit used (valid samples over all points).
    pub samples_used: usize,
}

/// What is wrong with a reconstruction's input.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ReconstructError {
    /// A key of [`ReconstructConfig`] is out of range.
    #[error("reconstruct config: {key}: {reason}")]
    Config { key: &'static str, reason: String },
    /// No records were given, or too many.
    #[error("reconstruct: {0} points given; need 1..={MAX_POINTS}")]
    PointCount(usize),
    /// `t0` or `dt` is not usable.
    #[error("reconstruct: time grid: {0}")]
    TimeGrid(String),
    /// Records of different lengths.
    #[error(
        "reconstruct: point {point}: {len} samples, but point 0 has {expected} (records must \
         share one time grid)"
    )]
    UnequalLengths {
        point: usize,
        len: usize,
        expected: usize,
    },
    /// A position list that is neither one fixed position nor one per sample.
    #[error(
        "reconstruct: point {point}: {positions} positions for {samples} samples (give 1 for \
         a fixed point or one per sample)"
    )]
    PositionCount {
        point: usize,
        positions: usize,
        samples: usize,
    },
    /// A position is NaN or infinite.
    #[error("reconstruct: point {point}: position {index} = ({x}, {y}) m is not finite")]
    NonFinitePosition {
        point: usize,
        index: usize,
        x: f64,
        y: f64,
    },
    /// An elevation is infinite (NaN means missing; infinity means a broken sensor).
    #[error("reconstruct: point {point}: sample {index} (t = {t} s) is {value}")]
    InfiniteSample {
        point: usize,
        index: usize,
        t: f64,
        value: f64,
    },
    /// Fewer samples than the window needs.
    #[error(
        "reconstruct: too few samples: {got} at dt = {dt} s, the {window_s} s window needs \
         {need} (and at least 8)"
    )]
    TooFewSamples {
        got: usize,
        need: usize,
        window_s: f64,
        dt: f64,
    },
    /// A run of missing samples longer than `max_gap_s`.
    #[error(
        "reconstruct: point {point}: {samples} missing (NaN) samples from t = {t} s ({duration} \
         s) exceed max_gap_s = {max_gap_s} s"
    )]
    Gap {
        point: usize,
        t: f64,
        samples: usize,
        duration: f64,
        max_gap_s: f64,
    },
    /// The direction cannot be estimated from these points.
    #[error("reconstruct: the direction must be given: {0}")]
    DirectionNeeded(String),
    /// The band holds no FFT bin of the window.
    #[error(
        "reconstruct: no FFT bin in the band [{omega_min}, {omega_max}] rad/s (bin spacing \
         2π/T = {spacing} rad/s, Nyquist {nyquist} rad/s)"
    )]
    NoBins {
        omega_min: f64,
        omega_max: f64,
        spacing: f64,
        nyquist: f64,
    },
    /// The least-squares system could not be solved (e.g. a moving sensor whose encounter
    /// frequencies fold over with no regularisation).
    #[error("reconstruct: the least-squares fit is singular ({0}); raise regularisation")]
    Singular(String),
}

/// Reconstructs a long-crested sea from `records` (see the module doc for the method).
pub fn reconstruct(
    records: &ElevationRecords,
    cfg: &ReconstructConfig,
) -> Result<Reconstruction, ReconstructError> {
    cfg.validate()?;
    let window = Window::new(records, cfg)?;
    let n = window.n;
    let dt = records.dt;
    let period = n as f64 * dt;
    let spacing = TAU / period;
    let nyquist = PI / dt;
    let j_lo = ((cfg.omega_min / spacing).ceil() as usize).max(1);
    let j_hi = ((cfg.omega_max.min(nyquist * (1.0 - 1e-12)) / spacing).floor() as usize).min(n / 2);
    if j_lo > j_hi {
        return Err(ReconstructError::NoBins {
            omega_min: cfg.omega_min,
            omega_max: cfg.omega_max,
            spacing,
            nyquist,
        });
    }
    let weights = cfg.taper.weights(n);
    // FFT stage.
    let spectra = window.spectra(&weights, j_lo, j_hi);
    let (direction, direction_estimated) = match cfg.direction {
        DirectionSetting::Given { direction_deg } => {
            (heading::wrap_pi(direction_deg.to_radians()), false)
        }
        DirectionSetting::Estimate { step_deg } => {
            let means = window.mean_positions();
            check_geometry(&means)?;
            let ks: Vec<f64> = (j_lo..=j_hi)
                .map(|j| dispersion::wavenumber(j as f64 * spacing, cfg.depth))
                .collect();
            (estimate_direction(&spectra, &means, &ks, step_deg), true)
        }
    };
    // Bin selection: the strongest `max_components` by summed power.
    let mut bins: Vec<usize> = (j_lo..=j_hi).collect();
    if bins.len() > cfg.max_components {
        let power = |j: usize| -> f64 { spectra.iter().map(|s| s[j - j_lo].norm_sqr()).sum() };
        bins.sort_by(|&a, &b| power(b).total_cmp(&power(a)));
        bins.truncate(cfg.max_components);
        bins.sort_unstable();
    }
    let omegas: Vec<f64> = bins.iter().map(|&j| j as f64 * spacing).collect();
    let ks: Vec<f64> = omegas
        .iter()
        .map(|&w| dispersion::wavenumber(w, cfg.depth))
        .collect();
    // Fit stage.
    let fit = window.fit(&weights, &omegas, &ks, direction, cfg.regularisation)?;
    let t_start = window.t_start;
    let mut components = Vec::with_capacity(omegas.len());
    let (mut cg_min, mut cg_max) = (f64::INFINITY, 0.0_f64);
    for (i, (&omega, &k)) in omegas.iter().zip(&ks).enumerate() {
        let z = fit.z[i];
        let amplitude = z.norm();
        if !(amplitude.is_finite() && amplitude > 0.0) {
            continue;
        }
        let cg = group_velocity(omega, cfg.depth);
        cg_min = cg_min.min(cg);
        cg_max = cg_max.max(cg);
        components.push(Component {
            amplitude,
            omega,
            k,
            direction,
            phase: heading::wrap_pi(z.arg() - omega * t_start),
        });
    }
    let zone = PredictionZone {
        t_start,
        t_end: t_start + (n - 1) as f64 * dt,
        direction,
        cg_min: if cg_min.is_finite() { cg_min } else { 0.0 },
        cg_max,
        sensors: window.tracks(),
    };
    Ok(Reconstruction {
        field: WaveField {
            depth: cfg.depth,
            components,
        },
        zone,
        direction_estimated,
        residual_rms: fit.residual_rms,
        samples_used: fit.samples,
    })
}

pub mod radar;
mod window;
use window::{Window, check_geometry, estimate_direction};
mod zone;
pub use zone::{PredictionZone, SensorTrack, Zone, ZoneCheck, group_velocity};

/// The frequency band of a reconstruction's configuration (the point sensor's and the radar's):
/// `omega_min` finite and > 0, `omega_max` finite and above it; else the key and why.
pub(crate) fn check_band(omega_min: f64, omega_max: f64) -> Result<(), (&'static str, String)> {
    if !(omega_min.is_finite() && omega_min > 0.0) {
        return Err((
            "omega_min",
            format!("must be finite and > 0 rad/s, got {omega_min}"),
        ));
    }
    if !(omega_max.is_finite() && omega_max > omega_min) {
        return Err((
            "omega_max",
            format!("must be finite and > omega_min = {omega_min} rad/s, got {omega_max}"),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests;
