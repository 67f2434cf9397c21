//! Reconstruction of a phase-resolved sea from measured elevation records, and the prediction
//! zone in which the reconstructed field is valid.
//!
//! Input: elevation records `η(t)` at one or more earth-frame points ([`ElevationRecords`]: a
//! common time grid `t0 + i dt`, a fixed position per point or one per sample for a sensor that
//! moves with the ship). Output: an ordinary [`WaveField`] (long-crested, every component in
//! one mean direction of travel) plus the [`PredictionZone`] carried beside it
//! ([`Reconstruction`]). Owns the estimation and the zone; the field's elevation is
//! [`WaveField`]'s, the wavenumber rule [`dispersion`]'s, and how records arrive (messages,
//! voyages) `crate::msg::wave_record`'s.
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

use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;
use rustfft::FftPlanner;

use super::{Component, Depth, G, WaveField, dispersion, heading};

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
        if !(self.omega_min.is_finite() && self.omega_min > 0.0) {
            return bad(
                "omega_min",
                format!("must be finite and > 0 rad/s, got {}", self.omega_min),
            );
        }
        if !(self.omega_max.is_finite() && self.omega_max > self.omega_min) {
            return bad(
                "omega_max",
                format!(
                    "must be finite and > omega_min = {} rad/s, got {}",
                    self.omega_min, self.omega_max
                ),
            );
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

/// One sensor's track over the window, for [`PredictionZone`].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SensorTrack {
    /// Earth position (m) at the first sample of the window.
    pub start: [f64; 2],
    /// Earth position (m) at the last sample of the window.
    pub end: [f64; 2],
}

/// The space-time region where a reconstructed long-crested field is valid: the standard
/// deterministic sea-wave-prediction bound.
///
/// Linear wave energy travels at the group velocity `c_g`. A point at distance `x` down-wave
/// of a fixed sensor (along the direction of travel) sees at time `t` only energy that passed
/// the sensor at `t − x/c_g`; the window `[t_s − T, t_s]` saw it all if that time lies in the
/// window for every retained component, i.e.
///
/// ```text
/// t ∈ [t_s − T + x / c_g,min ,  t_s + x / c_g,max]      (x ≥ 0)
/// ```
///
/// (Wu 2004, MIT PhD thesis "Nonlinear and stochastic dynamics of ocean waves", §6: the
/// "predictable region"; Naaijen, Trulsen & Blondel-Couprie 2014, "Limits to the extent of the
/// spatio-temporal domain for deterministic wave prediction", Int. Shipbuilding Progress 61,
/// 203–223, doi:10.3233/ISP-140113, who confirm with synthetic and tank data that the group,
/// not the phase, speed bounds the zone; Qi, Wu, Liu & Yue 2018, Wave Motion 77, for the
/// extension to moving and multiple probes). Written as "every ray `s − c_g (t − τ)` through
/// `(s, t)` crosses the sensor's track during the window", the same rule holds up-wave
/// (`x < 0`: a hindcast region) and for a sensor moving at constant speed `U` along the
/// direction of travel: for `c_g > U` the bounds are `t_start + (s − s_start)/c_g` and
/// `t_end + (s − s_end)/c_g` with `s_start`, `s_end` the sensor's projected positions at the
/// window's ends; for `c_g < U` they swap; if `U` lies within `[c_g,min, c_g,max]` some groups
/// never cross the sensor and that sensor's zone is empty. A track is taken as straight from
/// its start to its end. With several sensors the zone is the union of theirs (each alone
/// determines a long-crested sea). Cross-track position does not matter (long-crested).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PredictionZone {
    /// Data time of the window's first sample (s).
    pub t_start: f64,
    /// Data time of the window's last sample, `t_s` (s).
    pub t_end: f64,
    /// Direction of travel (rad, earth frame, as [`Component::direction`]).
    pub direction: f64,
    /// Slowest group velocity of the retained components (m/s).
    pub cg_min: f64,
    /// Fastest group velocity of the retained components (m/s).
    pub cg_max: f64,
    /// The sensors' tracks over the window.
    pub sensors: Vec<SensorTrack>,
}

impl PredictionZone {
    /// The time interval `[lo, hi]` (s) in which sensor `i` alone validates the field at earth
    /// point `(x, y)` (m), `None` if empty.
    pub fn sensor_interval(&self, i: usize, x: f64, y: f64) -> Option<(f64, f64)> {
        let track = self.sensors.get(i)?;
        let (sin, cos) = self.direction.sin_cos();
        let proj = |p: [f64; 2]| p[0] * cos + p[1] * sin;
        let (s, s0, s1) = (proj([x, y]), proj(track.start), proj(track.end));
        let span = self.t_end - self.t_start;
        let u = if span > 0.0 { (s1 - s0) / span } else { 0.0 };
        if !(s.is_finite() && self.cg_min > 0.0 && self.cg_max >= self.cg_min) {
            return None;
        }
        // Rays with c_g = U never cross the track: the zone is empty when U is in range.
        let margin = 1e-9 * self.cg_max;
        if u >= self.cg_min - margin && u <= self.cg_max + margin {
            return None;
        }
        let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
        for cg in [self.cg_min, self.cg_max] {
            let first = self.t_start + (s - s0) / cg;
            let last = self.t_end + (s - s1) / cg;
            let (a, b) = if cg > u { (first, last) } else { (last, first) };
            lo = lo.max(a);
            hi = hi.min(b);
        }
        (lo <= hi).then_some((lo, hi))
    }

    /// Whether the field is valid at earth point `(x, y)` (m) and data time `t` (s): inside the
    /// interval of at least one sensor.
    pub fn contains(&self, x: f64, y: f64, t: f64) -> bool {
        (0..self.sensors.len()).any(|i| {
            self.sensor_interval(i, x, y)
                .is_some_and(|(lo, hi)| lo <= t && t <= hi)
        })
    }

    /// The latest data time (s) at which the field is valid at `(x, y)` (m): the largest upper
    /// end of the sensors' intervals, `None` if no sensor validates the point at all. (With
    /// several sensors the union may have holes: [`PredictionZone::contains`] is the exact
    /// test.)
    pub fn valid_until(&self, x: f64, y: f64) -> Option<f64> {
        (0..self.sensors.len())
            .filter_map(|i| self.sensor_interval(i, x, y))
            .map(|(_, hi)| hi)
            .reduce(f64::max)
    }
}

/// Group velocity `c_g = dω/dk` (m/s) of angular frequency `omega` (rad/s) under `depth`: deep
/// water `g / (2ω)`; finite depth `(ω/k) (1 + 2kh / sinh 2kh) / 2`. NaN for invalid input.
pub fn group_velocity(omega: f64, depth: Depth) -> f64 {
    if !(omega.is_finite() && omega > 0.0) {
        return f64::NAN;
    }
    match depth {
        Depth::Deep => G / (2.0 * omega),
        Depth::Finite { h } => {
            let k = dispersion::wavenumber(omega, depth);
            let kh2 = 2.0 * k * h;
            // sinh overflows past ~710; the term is 0 to machine precision long before.
            let term = if kh2 > 700.0 { 0.0 } else { kh2 / kh2.sinh() };
            0.5 * (omega / k) * (1.0 + term)
        }
    }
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

/// The checked window of every record.
struct Window<'a> {
    records: &'a ElevationRecords,
    /// First sample index of the window.
    first: usize,
    /// Samples in the window.
    n: usize,
    /// Data time of the window's first sample (s).
    t_start: f64,
    /// Per point: the window's elevations with short gaps interpolated (for the FFT).
    filled: Vec<Vec<f64>>,
}

impl<'a> Window<'a> {
    fn new(
        records: &'a ElevationRecords,
        cfg: &ReconstructConfig,
    ) -> Result<Self, ReconstructError> {
        let (t0, dt) = (records.t0, records.dt);
        if !t0.is_finite() {
            return Err(ReconstructError::TimeGrid(format!(
                "t0 = {t0} s is not finite"
            )));
        }
        if !(dt.is_finite() && dt > 0.0) {
            return Err(ReconstructError::TimeGrid(format!(
                "dt = {dt} s must be finite and > 0"
            )));
        }
        let points = &records.points;
        if points.is_empty() || points.len() > MAX_POINTS {
            return Err(ReconstructError::PointCount(points.len()));
        }
        let len = points[0].eta.len();
        for (p, r) in points.iter().enumerate() {
            if r.eta.len() != len {
                return Err(ReconstructError::UnequalLengths {
                    point: p,
                    len: r.eta.len(),
                    expected: len,
                });
            }
            if r.positions.len() != 1 && r.positions.len() != len {
                return Err(ReconstructError::PositionCount {
                    point: p,
                    positions: r.positions.len(),
                    samples: len,
                });
            }
        }
        let need_f = (cfg.window_s / dt).round();
        let need = if need_f.is_finite() && need_f <= MAX_SAMPLES as f64 {
            (need_f as usize).max(8)
        } else {
            usize::MAX
        };
        if len < need || len > MAX_SAMPLES {
            return Err(ReconstructError::TooFewSamples {
                got: len,
                need,
                window_s: cfg.window_s,
                dt,
            });
        }
        let first = len - need;
        let n = need;
        let t_start = t0 + first as f64 * dt;
        let max_gap = (cfg.max_gap_s / dt + 1e-9).floor() as usize;
        let mut filled = Vec::with_capacity(points.len());
        for (p, r) in points.iter().enumerate() {
            for i in first..len {
                let [x, y] = r.position(i);
                if !(x.is_finite() && y.is_finite()) {
                    return Err(ReconstructError::NonFinitePosition {
                        point: p,
                        index: i,
                        x,
                        y,
                    });
                }
                let e = r.eta[i];
                if e.is_infinite() {
                    return Err(ReconstructError::InfiniteSample {
                        point: p,
                        index: i,
                        t: t0 + i as f64 * dt,
                        value: e,
                    });
                }
            }
            let eta = &r.eta[first..];
            filled.push(fill_gaps(eta, max_gap).map_err(|(start, samples)| {
                ReconstructError::Gap {
                    point: p,
                    t: t_start + start as f64 * dt,
                    samples,
                    duration: samples as f64 * dt,
                    max_gap_s: cfg.max_gap_s,
                }
            })?);
        }
        Ok(Self {
            records,
            first,
            n,
            t_start,
            filled,
        })
    }

    /// Complex amplitudes `C_pj` (m) of each point at bins `j_lo..=j_hi` of the tapered,
    /// demeaned, gap-filled record: `η ≈ Re[C e^{iω_j τ}]` for a component on bin `j`.
    fn spectra(&self, weights: &[f64], j_lo: usize, j_hi: usize) -> Vec<Vec<Complex64>> {
        let n = self.n;
        let fft = FftPlanner::<f64>::new().plan_fft_forward(n);
        let wsum: f64 = weights.iter().sum();
        self.filled
            .iter()
            .map(|eta| {
                let mean = eta.iter().sum::<f64>() / n as f64;
                let mut buf: Vec<Complex64> = eta
                    .iter()
                    .zip(weights)
                    .map(|(e, w)| Complex64::new((e - mean) * w, 0.0))
                    .collect();
                fft.process(&mut buf);
                buf[j_lo..=j_hi].iter().map(|c| c * (2.0 / wsum)).collect()
            })
            .collect()
    }

    /// Each point's mean position over the window (m).
    fn mean_positions(&self) -> Vec<[f64; 2]> {
        self.records
            .points
            .iter()
            .map(|r| {
                if r.positions.len() == 1 {
                    return r.positions[0];
                }
                let s = r.positions[self.first..]
                    .iter()
                    .fold([0.0, 0.0], |a, p| [a[0] + p[0], a[1] + p[1]]);
                [s[0] / self.n as f64, s[1] / self.n as f64]
            })
            .collect()
    }

    fn tracks(&self) -> Vec<SensorTrack> {
        let last = self.first + self.n - 1;
        self.records
            .points
            .iter()
            .map(|r| SensorTrack {
                start: r.position(self.first),
                end: r.position(last),
            })
            .collect()
    }

    /// The weighted least-squares fit of the module doc, step 3.
    fn fit(
        &self,
        weights: &[f64],
        omegas: &[f64],
        ks: &[f64],
        direction: f64,
        regularisation: f64,
    ) -> Result<Fit, ReconstructError> {
        let nb = omegas.len();
        let m = 2 * nb + 1; // [cos_j, sin_j]..., constant
        let mut normal = DMatrix::<f64>::zeros(m, m);
        let mut rhs = DVector::<f64>::zeros(m);
        let (sin_d, cos_d) = direction.sin_cos();
        let dt = self.records.dt;
        let mut phi = vec![0.0; m];
        for r in &self.records.points {
            for (i, &w) in weights.iter().enumerate() {
                let e = r.eta[self.first + i];
                if e.is_nan() || w <= 0.0 {
                    continue;
                }
                let [x, y] = r.position(self.first + i);
                let (tau, s) = (i as f64 * dt, x * cos_d + y * sin_d);
                basis(&mut phi, omegas, ks, tau, s);
                // Upper triangle of the rank-1 update.
                for a in 0..m {
                    let wa = w * phi[a];
                    rhs[a] += wa * e;
                    for b in a..m {
                        normal[(a, b)] += wa * phi[b];
                    }
                }
            }
        }
        for a in 0..m {
            for b in 0..a {
                normal[(a, b)] = normal[(b, a)];
            }
        }
        let mean_diag = normal.diagonal().sum() / m as f64;
        if !(mean_diag.is_finite() && mean_diag > 0.0) {
            return Err(ReconstructError::Singular(format!(
                "no usable sample (mean diagonal {mean_diag})"
            )));
        }
        let ridge = (regularisation + 1e-14) * mean_diag;
        for a in 0..m - 1 {
            normal[(a, a)] += ridge;
        }
        let chol = normal
            .cholesky()
            .ok_or_else(|| ReconstructError::Singular(format!("{m} unknowns")))?;
        let coef = chol.solve(&rhs);
        // Residual over the valid samples (unweighted).
        let (mut ss, mut count) = (0.0, 0usize);
        for r in &self.records.points {
            for i in 0..self.n {
                let e = r.eta[self.first + i];
                if e.is_nan() {
                    continue;
                }
                let [x, y] = r.position(self.first + i);
                basis(&mut phi, omegas, ks, i as f64 * dt, x * cos_d + y * sin_d);
                let model: f64 = phi.iter().zip(coef.iter()).map(|(p, c)| p * c).sum();
                ss += (e - model).powi(2);
                count += 1;
            }
        }
        // η = A cos(ωτ − ks) + B sin(ωτ − ks) = Re[(A − iB) e^{i(ωτ − ks)}].
        let z = (0..nb)
            .map(|j| Complex64::new(coef[2 * j], -coef[2 * j + 1]))
            .collect();
        Ok(Fit {
            z,
            residual_rms: (ss / count.max(1) as f64).sqrt(),
            samples: count,
        })
    }
}

struct Fit {
    /// Complex amplitude per bin at `τ = 0` (window start) and `s = 0`.
    z: Vec<Complex64>,
    residual_rms: f64,
    samples: usize,
}

/// The fit's basis at time `tau` (s from the window start) and projected position `s` (m):
/// `[cos θ_j, sin θ_j]` per bin with `θ_j = ω_j τ − k_j s`, then the constant 1.
fn basis(phi: &mut [f64], omegas: &[f64], ks: &[f64], tau: f64, s: f64) {
    for (j, (&w, &k)) in omegas.iter().zip(ks).enumerate() {
        let (sin, cos) = (w * tau - k * s).sin_cos();
        phi[2 * j] = cos;
        phi[2 * j + 1] = sin;
    }
    if let Some(last) = phi.last_mut() {
        *last = 1.0;
    }
}

/// Linearly interpolates runs of NaN of at most `max_gap` samples (runs at an end take the
/// nearest value); `Err((start, length))` for the first longer run (or an all-NaN record).
fn fill_gaps(eta: &[f64], max_gap: usize) -> Result<Vec<f64>, (usize, usize)> {
    let mut out = eta.to_vec();
    let n = eta.len();
    let mut i = 0;
    while i < n {
        if !eta[i].is_nan() {
            i += 1;
            continue;
        }
        let start = i;
        while i < n && eta[i].is_nan() {
            i += 1;
        }
        let len = i - start;
        if len > max_gap || len == n {
            return Err((start, len));
        }
        let before = start.checked_sub(1).map(|b| eta[b]);
        let after = (i < n).then(|| eta[i]);
        for (o, slot) in out[start..i].iter_mut().enumerate() {
            *slot = match (before, after) {
                (Some(a), Some(b)) => a + (b - a) * (o + 1) as f64 / (len + 1) as f64,
                (Some(a), None) => a,
                (None, Some(b)) => b,
                (None, None) => 0.0,
            };
        }
    }
    Ok(out)
}

/// Needs ≥ 3 points whose positions span a plane (not all on one line).
fn check_geometry(means: &[[f64; 2]]) -> Result<(), ReconstructError> {
    if means.len() < 3 {
        return Err(ReconstructError::DirectionNeeded(format!(
            "{} point(s) cannot tell the direction of travel (a record at one point is the same \
             for every direction; estimating needs >= 3 points not on one line)",
            means.len()
        )));
    }
    let n = means.len() as f64;
    let c = means
        .iter()
        .fold([0.0, 0.0], |a, p| [a[0] + p[0] / n, a[1] + p[1] / n]);
    let (mut sxx, mut syy, mut sxy) = (0.0, 0.0, 0.0);
    for p in means {
        let (dx, dy) = (p[0] - c[0], p[1] - c[1]);
        sxx += dx * dx;
        syy += dy * dy;
        sxy += dx * dy;
    }
    // Smallest eigenvalue of the 2×2 scatter matrix: the spread across the best-fit line.
    let tr = sxx + syy;
    let det = sxx * syy - sxy * sxy;
    let small = 0.5 * (tr - (tr * tr - 4.0 * det).max(0.0).sqrt());
    if !(small > 1e-6 * tr && small > 1e-4) {
        return Err(ReconstructError::DirectionNeeded(format!(
            "the {} points lie on one line (spread across it {:.3e} m): a line of points cannot \
             tell a direction from its mirror image",
            means.len(),
            (small / n).sqrt()
        )));
    }
    Ok(())
}

/// Direction of travel (rad) maximising the beam power of the spectra at the mean positions.
fn estimate_direction(
    spectra: &[Vec<Complex64>],
    means: &[[f64; 2]],
    ks: &[f64],
    step_deg: f64,
) -> f64 {
    let power = |theta: f64| -> f64 {
        let (sin, cos) = theta.sin_cos();
        (0..ks.len())
            .map(|j| {
                spectra
                    .iter()
                    .zip(means)
                    .map(|(s, p)| {
                        s[j] * Complex64::from_polar(1.0, ks[j] * (p[0] * cos + p[1] * sin))
                    })
                    .sum::<Complex64>()
                    .norm_sqr()
            })
            .sum()
    };
    let steps = (360.0 / step_deg).ceil() as usize;
    let step = TAU / steps as f64;
    let values: Vec<f64> = (0..steps).map(|i| power(i as f64 * step)).collect();
    let best = (0..steps)
        .max_by(|&a, &b| values[a].total_cmp(&values[b]))
        .unwrap_or(0);
    let (l, c, r) = (
        values[(best + steps - 1) % steps],
        values[best],
        values[(best + 1) % steps],
    );
    let denom = l - 2.0 * c + r;
    let shift = if denom < 0.0 {
        (0.5 * (l - r) / denom).clamp(-0.5, 0.5)
    } else {
        0.0
    };
    heading::wrap_pi((best as f64 + shift) * step)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(n: usize, dt: f64) -> Vec<f64> {
        (0..n).map(|i| i as f64 * dt).collect()
    }

    fn one_component(omega: f64, direction: f64) -> WaveField {
        WaveField {
            depth: Depth::Deep,
            components: vec![Component {
                amplitude: 1.3,
                omega,
                k: omega * omega / G,
                direction,
                phase: 0.7,
            }],
        }
    }

    fn records(
        field: &WaveField,
        points: &[[f64; 2]],
        t0: f64,
        dt: f64,
        n: usize,
    ) -> ElevationRecords {
        let times: Vec<f64> = grid(n, dt).iter().map(|t| t + t0).collect();
        ElevationRecords {
            t0,
            dt,
            points: points
                .iter()
                .map(|p| PointRecord::fixed(p[0], p[1], field.elevation_series(p[0], p[1], &times)))
                .collect(),
        }
    }

    #[test]
    fn one_component_on_a_bin_is_recovered_exactly() {
        // ω on bin 10 of a 120 s window (Δω = 2π/120): the fit holds the exact component, so
        // amplitude, frequency and phase come back to rounding (1e-9), and every other bin to
        // 1e-9 m. A window that does not start at t = 0 checks the move to absolute time.
        let omega = TAU * 10.0 / 120.0;
        let theta = 0.6;
        let truth = one_component(omega, theta);
        for taper in [Taper::None, Taper::Hann, Taper::Tukey { alpha: 0.2 }] {
            let cfg = ReconstructConfig {
                taper,
                omega_min: 0.1,
                ..ReconstructConfig::with_direction(theta)
            };
            let rec = reconstruct(&records(&truth, &[[50.0, -20.0]], 37.0, 0.5, 240), &cfg)
                .expect("reconstructs");
            let c = rec
                .field
                .components
                .iter()
                .max_by(|a, b| a.amplitude.total_cmp(&b.amplitude))
                .expect("a component");
            assert!(
                (c.amplitude - 1.3).abs() < 1e-9,
                "{taper:?}: a {}",
                c.amplitude
            );
            assert!((c.omega - omega).abs() < 1e-12);
            assert!((c.direction - theta).abs() < 1e-12);
            assert!(
                heading::wrap_pi(c.phase - 0.7).abs() < 1e-9,
                "{taper:?}: φ {}",
                c.phase
            );
            for other in rec.field.components.iter().filter(|o| o.omega != omega) {
                assert!(other.amplitude < 1e-9, "{taper:?}: leak {other:?}");
            }
            assert!(rec.residual_rms < 1e-9);
        }
    }

    #[test]
    fn one_component_off_a_bin_leaks_but_reproduces_the_record() {
        // ω half-way between bins 10 and 11 (the worst case): leakage splits the energy over
        // the neighbours, so the largest component is within one bin of the truth and Σa²/2
        // within 10 % of a²/2; the field reproduces the record inside the window with an RMS
        // residual below 13 % of the amplitude, concentrated at the window's ends (measured:
        // peak 0.5 bin off, energy −4.4 %, residual 11.5 % with the default Tukey 0.2; no
        // taper 9.1 %, Hann 12.0 %).
        let omega = TAU * 10.5 / 120.0;
        let truth = one_component(omega, 0.0);
        let rec = reconstruct(
            &records(&truth, &[[0.0, 0.0]], 0.0, 0.5, 240),
            &ReconstructConfig {
                omega_min: 0.1,
                ..ReconstructConfig::with_direction(0.0)
            },
        )
        .expect("reconstructs");
        let c = rec
            .field
            .components
            .iter()
            .max_by(|a, b| a.amplitude.total_cmp(&b.amplitude))
            .expect("a component");
        let spacing = TAU / 120.0;
        for taper in [Taper::None, Taper::Hann] {
            let r = reconstruct(
                &records(&truth, &[[0.0, 0.0]], 0.0, 0.5, 240),
                &ReconstructConfig {
                    omega_min: 0.1,
                    taper,
                    ..ReconstructConfig::with_direction(0.0)
                },
            )
            .expect("reconstructs");
            println!(
                "off-bin {taper:?}: residual {:.4} m, energy {:.4}",
                r.residual_rms,
                r.field.variance() / (0.5 * 1.3 * 1.3)
            );
        }
        println!(
            "off-bin: peak at {:.3} bins from truth, energy ratio {:.4}, residual {:.4} m",
            (c.omega - omega) / spacing,
            rec.field.variance() / (0.5 * 1.3 * 1.3),
            rec.residual_rms
        );
        assert!((c.omega - omega).abs() <= spacing);
        assert!((rec.field.variance() / (0.5 * 1.3 * 1.3) - 1.0).abs() < 0.10);
        assert!(rec.residual_rms < 0.13 * 1.3);
    }

    #[test]
    fn direction_is_estimated_from_three_points() {
        // Three components in one direction (2.1 rad), three buoys in a triangle 40 m apart:
        // the beam-power estimate lands within 0.5° (1° grid, parabolic refine).
        let theta = 2.1;
        let mut field = one_component(TAU * 9.0 / 120.0, theta);
        for (j, a, ph) in [(12.0, 0.8, 2.0), (15.0, 0.5, -1.0)] {
            let w = TAU * j / 120.0;
            field.components.push(Component {
                amplitude: a,
                omega: w,
                k: w * w / G,
                direction: theta,
                phase: ph,
            });
        }
        let pts = [[0.0, 0.0], [40.0, 0.0], [10.0, 35.0]];
        let rec = reconstruct(
            &records(&field, &pts, 0.0, 0.5, 240),
            &ReconstructConfig::default(),
        )
        .expect("reconstructs");
        assert!(rec.direction_estimated);
        let err = heading::wrap_pi(rec.zone.direction - theta).abs();
        assert!(
            err < 0.5_f64.to_radians(),
            "direction off by {} deg",
            err.to_degrees()
        );
        // And with the direction right, the components are exact (all on bins).
        let top = rec
            .field
            .components
            .iter()
            .map(|c| c.amplitude)
            .fold(0.0, f64::max);
        assert!((top - 1.3).abs() < 0.01, "largest amplitude {top}");
    }

    #[test]
    fn one_point_or_a_line_cannot_estimate_the_direction() {
        let field = one_component(TAU * 10.0 / 120.0, 0.3);
        let cfg = ReconstructConfig::default();
        let err = reconstruct(&records(&field, &[[0.0, 0.0]], 0.0, 0.5, 240), &cfg).unwrap_err();
        assert!(matches!(err, ReconstructError::DirectionNeeded(_)));
        assert!(err.to_string().contains("direction must be given"), "{err}");
        let line = [[0.0, 0.0], [10.0, 10.0], [30.0, 30.0]];
        let err = reconstruct(&records(&field, &line, 0.0, 0.5, 240), &cfg).unwrap_err();
        assert!(err.to_string().contains("one line"), "{err}");
    }

    #[test]
    fn short_gaps_are_tolerated_and_long_gaps_named() {
        let omega = TAU * 10.0 / 120.0;
        let field = one_component(omega, 0.0);
        let cfg = ReconstructConfig {
            omega_min: 0.1,
            ..ReconstructConfig::with_direction(0.0)
        };
        let mut r = records(&field, &[[0.0, 0.0]], 0.0, 0.5, 240);
        // A 1 s gap (2 samples, = max_gap_s): left out of the fit, the component still exact.
        r.points[0].eta[100] = f64::NAN;
        r.points[0].eta[101] = f64::NAN;
        let rec = reconstruct(&r, &cfg).expect("short gap is fine");
        assert_eq!(rec.samples_used, 238);
        let top = rec
            .field
            .components
            .iter()
            .map(|c| c.amplitude)
            .fold(0.0, f64::max);
        assert!((top - 1.3).abs() < 1e-9);
        // A 1.5 s gap is an error naming the point, the time and the length.
        r.points[0].eta[102] = f64::NAN;
        let err = reconstruct(&r, &cfg).unwrap_err();
        assert!(
            matches!(
                err,
                ReconstructError::Gap {
                    point: 0,
                    samples: 3,
                    ..
                }
            ),
            "{err}"
        );
        assert!(err.to_string().contains("t = 50 s"), "{err}");
    }

    #[test]
    fn bad_input_gives_named_errors_not_panics() {
        let field = one_component(TAU * 10.0 / 120.0, 0.0);
        let cfg = ReconstructConfig::with_direction(0.0);
        let good = records(&field, &[[0.0, 0.0], [5.0, 5.0]], 0.0, 0.5, 240);
        let mut r = good.clone();
        r.points[1].eta.pop();
        assert!(matches!(
            reconstruct(&r, &cfg),
            Err(ReconstructError::UnequalLengths { point: 1, .. })
        ));
        let mut r = good.clone();
        r.points[0].positions = vec![[0.0, f64::NAN]];
        assert!(matches!(
            reconstruct(&r, &cfg),
            Err(ReconstructError::NonFinitePosition { point: 0, .. })
        ));
        let mut r = good.clone();
        r.points[0].positions = vec![[0.0, 0.0]; 3];
        assert!(matches!(
            reconstruct(&r, &cfg),
            Err(ReconstructError::PositionCount { point: 0, .. })
        ));
        let mut r = good.clone();
        r.points[1].eta[7] = f64::INFINITY;
        assert!(matches!(
            reconstruct(&r, &cfg),
            Err(ReconstructError::InfiniteSample {
                point: 1,
                index: 7,
                ..
            })
        ));
        let mut r = good.clone();
        for p in &mut r.points {
            p.eta.truncate(100);
        }
        let err = reconstruct(&r, &cfg).unwrap_err();
        assert!(err.to_string().contains("too few samples"), "{err}");
        let mut r = good.clone();
        r.dt = 0.0;
        assert!(matches!(
            reconstruct(&r, &cfg),
            Err(ReconstructError::TimeGrid(_))
        ));
        let r = ElevationRecords {
            points: vec![],
            ..good.clone()
        };
        assert!(matches!(
            reconstruct(&r, &cfg),
            Err(ReconstructError::PointCount(0))
        ));
        let mut r = good.clone();
        r.points[0].eta.iter_mut().for_each(|e| *e = f64::NAN);
        assert!(matches!(
            reconstruct(&r, &cfg),
            Err(ReconstructError::Gap { .. })
        ));
        let narrow = ReconstructConfig {
            omega_min: 0.53,
            omega_max: 0.54,
            ..cfg
        };
        assert!(matches!(
            reconstruct(&good, &narrow),
            Err(ReconstructError::NoBins { .. })
        ));
        for bad in [
            ReconstructConfig {
                window_s: -1.0,
                ..cfg
            },
            ReconstructConfig {
                omega_max: 0.1,
                ..cfg
            },
            ReconstructConfig {
                max_components: 0,
                ..cfg
            },
            ReconstructConfig {
                taper: Taper::Tukey { alpha: 0.0 },
                ..cfg
            },
            ReconstructConfig {
                max_gap_s: f64::NAN,
                ..cfg
            },
            ReconstructConfig {
                regularisation: -1.0,
                ..cfg
            },
            ReconstructConfig {
                depth: Depth::Finite { h: -3.0 },
                ..cfg
            },
        ] {
            assert!(matches!(
                reconstruct(&good, &bad),
                Err(ReconstructError::Config { .. })
            ));
        }
    }

    #[test]
    fn config_reads_from_toml_and_rejects_unknown_keys() {
        let cfg: ReconstructConfig = toml::from_str(
            "window_s = 90.0\ndirection = { kind = \"given\", direction_deg = 45.0 }\n",
        )
        .expect("parses");
        assert_eq!(cfg.window_s, 90.0);
        assert_eq!(cfg.omega_max, 1.2);
        assert!(toml::from_str::<ReconstructConfig>("window = 90.0\n").is_err());
    }

    #[test]
    fn zone_of_a_fixed_sensor_is_the_textbook_bound() {
        // t ∈ [t_s − T + x/cg_min, t_s + x/cg_max] at distance x down-wave (Wu 2004).
        let zone = PredictionZone {
            t_start: 0.0,
            t_end: 120.0,
            direction: PI / 4.0,
            cg_min: 4.0,
            cg_max: 20.0,
            sensors: vec![SensorTrack {
                start: [0.0, 0.0],
                end: [0.0, 0.0],
            }],
        };
        let x = 200.0;
        let (px, py) = (x * (PI / 4.0).cos(), x * (PI / 4.0).sin());
        let (lo, hi) = zone.sensor_interval(0, px, py).expect("non-empty");
        assert!((lo - (120.0 - 120.0 + 50.0)).abs() < 1e-9 && (hi - 130.0).abs() < 1e-9);
        assert!(zone.contains(px, py, 100.0) && !zone.contains(px, py, 131.0));
        assert!(!zone.contains(px, py, 49.0));
        assert_eq!(zone.valid_until(px, py), Some(hi));
        // Cross-track offset does not matter (long-crested).
        let (cx, cy) = (px - 300.0 * (PI / 4.0).sin(), py + 300.0 * (PI / 4.0).cos());
        assert!((zone.valid_until(cx, cy).expect("valid") - hi).abs() < 1e-9);
        // Too far down-wave: x/cg_min − x/cg_max > T, empty.
        assert_eq!(
            zone.valid_until(700.0 * 0.5_f64.sqrt(), 700.0 * 0.5_f64.sqrt()),
            None
        );
        // Up-wave (hindcast): valid until t_s + x/cg_min with x < 0.
        let (lo, hi) = zone.sensor_interval(0, -40.0, 0.0).expect("non-empty");
        let s = -40.0 * (PI / 4.0).cos();
        assert!((hi - (120.0 + s / 4.0)).abs() < 1e-9 && (lo - (s / 20.0)).abs() < 1e-9);
    }

    #[test]
    fn zone_of_a_moving_sensor() {
        // Sensor moving up-wave at 5 m/s (U = −5 < cg): bounds from its start and end
        // positions. Moving down-wave at 10 m/s with cg in [4, 20]: empty (some groups never
        // cross it). Faster than every group (U = 25): bounds swap.
        let mk = |end: f64| PredictionZone {
            t_start: 0.0,
            t_end: 100.0,
            direction: 0.0,
            cg_min: 4.0,
            cg_max: 20.0,
            sensors: vec![SensorTrack {
                start: [0.0, 0.0],
                end: [end, 0.0],
            }],
        };
        let up = mk(-500.0);
        let (lo, hi) = up.sensor_interval(0, 100.0, 0.0).expect("non-empty");
        assert!((lo - 100.0 / 4.0).abs() < 1e-9, "lo {lo}");
        assert!((hi - (100.0 + 600.0 / 20.0)).abs() < 1e-9, "hi {hi}");
        assert_eq!(mk(1000.0).valid_until(100.0, 0.0), None);
        let fast = mk(2500.0);
        // cg < U: lo = max over cg of t_end + (s − s_end)/cg, hi = min of t_start + (s − s0)/cg;
        // by hand from the crossing times τ = (s − cg t)/(U − cg) ∈ [0, 100]: [125, 130].
        let (lo, hi) = fast.sensor_interval(0, 2600.0, 0.0).expect("non-empty");
        assert!(
            (lo - 125.0).abs() < 1e-9 && (hi - 130.0).abs() < 1e-9,
            "[{lo}, {hi}]"
        );
        assert_eq!(fast.sensor_interval(0, 3000.0, 0.0), None);
    }

    #[test]
    fn group_velocity_limits() {
        // Deep: g/(2ω). Finite: the deep limit at kh ≫ 1 and √(gh) at kh ≪ 1.
        assert!((group_velocity(0.5, Depth::Deep) - G).abs() < 1e-12);
        let deep = group_velocity(1.0, Depth::Finite { h: 1000.0 });
        assert!((deep - G / 2.0).abs() < 1e-9);
        let shallow = group_velocity(0.001, Depth::Finite { h: 2.0 });
        assert!((shallow - (G * 2.0).sqrt()).abs() / (G * 2.0).sqrt() < 1e-6);
        assert!(group_velocity(-1.0, Depth::Deep).is_nan());
    }

    #[test]
    fn moving_sensor_recovers_a_component() {
        // A sensor moving across the crests at 6 m/s, against the waves (U = −6): the
        // per-sample positions enter the fit, so an on-bin component is exact again.
        let omega = TAU * 10.0 / 120.0;
        let field = one_component(omega, 0.0);
        let n = 240;
        let positions: Vec<[f64; 2]> = (0..n).map(|i| [-6.0 * i as f64 * 0.5, 3.0]).collect();
        let eta = positions
            .iter()
            .enumerate()
            .map(|(i, p)| field.elevation(p[0], p[1], i as f64 * 0.5))
            .collect();
        let r = ElevationRecords {
            t0: 0.0,
            dt: 0.5,
            points: vec![PointRecord { positions, eta }],
        };
        let cfg = ReconstructConfig {
            omega_min: 0.1,
            ..ReconstructConfig::with_direction(0.0)
        };
        let rec = reconstruct(&r, &cfg).expect("reconstructs");
        let c = rec
            .field
            .components
            .iter()
            .max_by(|a, b| a.amplitude.total_cmp(&b.amplitude))
            .expect("a component");
        assert!((c.amplitude - 1.3).abs() < 1e-6 && (c.omega - omega).abs() < 1e-12);
        assert!(heading::wrap_pi(c.phase - 0.7).abs() < 1e-6);
    }
}

/// A skill study of [`reconstruct`] on simulated seas: a fixed sensor at the earth origin
/// records `η(t)` of a realised sea over windows ending at `window_ends`; the reconstructed
/// field is compared with the true one at points `distances` down-wave (along the sea's mean
/// direction of travel) at lead times `leads` after the window's end.
#[derive(Debug, Clone, PartialEq)]
pub struct SkillStudy {
    /// The sea (realised with ship yaw 0: the direction of travel is `π − heading`).
    pub sea: super::SeaConfig,
    /// Seeds of the realised seas.
    pub seeds: Vec<u64>,
    /// End times `t_s` (s) of the windows per seed (each ≥ `cfg.window_s`).
    pub window_ends: Vec<f64>,
    /// Sample interval of the sensor (s).
    pub dt: f64,
    /// Gaussian sensor noise (m, standard deviation), 0 for none.
    pub noise_std: f64,
    /// Down-wave distances of the target points (m).
    pub distances: Vec<f64>,
    /// Lead times after the window's end (s); negative leads are inside the window.
    pub leads: Vec<f64>,
    /// The reconstruction (its direction is overridden with the true mean direction).
    pub cfg: ReconstructConfig,
}

/// One (distance, lead) of a [`SkillStudy`], pooled over seeds and windows.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SkillRow {
    /// Down-wave distance (m).
    pub distance: f64,
    /// Lead after the window's end (s).
    pub lead: f64,
    /// Whether every case was inside the prediction zone (the zone is the same for all: same
    /// bins, same sensor).
    pub inside: bool,
    /// Pearson correlation of predicted and true elevation.
    pub correlation: f64,
    /// RMS error (m).
    pub rms_error: f64,
    /// RMS of the true elevation (m).
    pub rms_truth: f64,
}

/// Runs a [`SkillStudy`]; rows in `distances` × `leads` order.
pub fn skill(study: &SkillStudy) -> Result<Vec<SkillRow>, ReconstructError> {
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};
    let theta = heading::travel_direction(0.0, study.sea.heading_deg.to_radians());
    let cfg = ReconstructConfig {
        direction: DirectionSetting::Given {
            direction_deg: theta.to_degrees(),
        },
        ..study.cfg
    };
    let noise = Normal::new(0.0, study.noise_std.max(0.0))
        .map_err(|e| ReconstructError::TimeGrid(format!("noise_std: {e}")))?;
    let cells = study.distances.len() * study.leads.len();
    // Per cell: Σp, Σq, Σpq, Σp², Σq², n, inside-count.
    let mut acc = vec![[0.0_f64; 7]; cells];
    for &seed in &study.seeds {
        let field =
            super::realise(&study.sea, 0.0, seed).map_err(|e| ReconstructError::Config {
                key: "sea",
                reason: e.to_string(),
            })?;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ 0x5EA5_0001);
        for &t_s in &study.window_ends {
            let n = (cfg.window_s / study.dt).round() as usize;
            let times: Vec<f64> = (0..n)
                .map(|i| t_s - (n - 1 - i) as f64 * study.dt)
                .collect();
            let mut eta = field.elevation_series(0.0, 0.0, &times);
            if study.noise_std > 0.0 {
                eta.iter_mut().for_each(|e| *e += noise.sample(&mut rng));
            }
            let records = ElevationRecords {
                t0: times[0],
                dt: study.dt,
                points: vec![PointRecord::fixed(0.0, 0.0, eta)],
            };
            let rec = reconstruct(&records, &cfg)?;
            for (d, &x) in study.distances.iter().enumerate() {
                let (px, py) = (x * theta.cos(), x * theta.sin());
                for (l, &lead) in study.leads.iter().enumerate() {
                    let t = t_s + lead;
                    let truth = field.elevation(px, py, t);
                    let pred = rec.field.elevation(px, py, t);
                    let a = &mut acc[d * study.leads.len() + l];
                    for (slot, v) in a.iter_mut().zip([
                        truth,
                        pred,
                        truth * pred,
                        truth * truth,
                        pred * pred,
                        1.0,
                        f64::from(u8::from(rec.zone.contains(px, py, t))),
                    ]) {
                        *slot += v;
                    }
                }
            }
        }
    }
    let mut rows = Vec::with_capacity(cells);
    for (d, &distance) in study.distances.iter().enumerate() {
        for (l, &lead) in study.leads.iter().enumerate() {
            let [sp, sq, spq, spp, sqq, n, inside] = acc[d * study.leads.len() + l];
            let cov = spq / n - sp * sq / (n * n);
            let vp = spp / n - sp * sp / (n * n);
            let vq = sqq / n - sq * sq / (n * n);
            rows.push(SkillRow {
                distance,
                lead,
                inside: inside == n,
                correlation: cov / (vp * vq).sqrt(),
                rms_error: ((spp - 2.0 * spq + sqq) / n).max(0.0).sqrt(),
                rms_truth: (spp / n).sqrt(),
            });
        }
    }
    Ok(rows)
}
