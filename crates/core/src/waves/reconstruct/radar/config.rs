//! How the radar inversion is configured (`RadarInversionConfig`, every key with its default),
//! its errors, and the check that names a bad key.

use super::{MAX_SAMPLES, MAX_UNKNOWNS};
use crate::waves::reconstruct::check_band;
use crate::waves::{Depth, dispersion, heading};

/// How to invert; every key has a default (`RadarInversionConfig::default()`).
///
/// ```toml
/// window_s = 80.0                  # s of sweeps before t_now (60 s leaves the aft probes outside the zone at 20 kn)
/// omega_min = 0.3                  # rad/s
/// omega_max = 1.6                  # rad/s
/// omega_count = 110                # wavenumbers, evenly spaced in k
/// range_max_m = 1200.0             # m, cells beyond are not used
/// direction_half_width_deg = 10.0  # degrees either side of the mean direction
/// direction_count = 3
/// max_samples = 6000
/// regularisation = 1e-3
/// zone_energy = 0.95               # share of the fitted variance the zone must cover
/// censored_iterations = 0          # EM steps of the dark cells as censored observations (0: left out)
/// ray_average_m = 60.0             # m, base of the triangular average of cells along each ray (0: none)
/// seed = 7
/// depth = { kind = "deep" }
/// ```
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RadarInversionConfig {
    /// Window (s) of sweeps before `t_now`, > 0; default 60. The zone at the ship itself needs
    /// the rays through it to have crossed the blind inner radius within the window: about
    /// `range_min / 7.3 m/s` = 41 s for the issue's case (20 kn, waves from 135°).
    pub window_s: f64,
    /// Lowest frequency (rad/s), > 0; default 0.3 (a 21 s period).
    pub omega_min: f64,
    /// Highest frequency (rad/s), > `omega_min`; default 1.6 (a 3.9 s period, 24 m long). A
    /// tilt return observes the slope, which short waves dominate; with 1.2 (the default
    /// until 2026-12-22, 98 % of the SS7 elevation variance) the forecasts' skill from the
    /// radar was 85 % of the true sea's in roll at best (78 % per cell), with 1.6 and the along-ray average
    /// 96 % (docs/radar.md).
    pub omega_max: f64,
    /// Components per direction, ≥ 1; default 110. They are evenly spaced in wavenumber
    /// between `k(omega_min)` and `k(omega_max)`, 0.0023 rad/m apart by default: the
    /// resolution `2π / L` of the `L` ≈ 2.4 km across the used disc (`2 range_max_m`). A grid
    /// coarser than `2π / L` cannot represent a component between its nodes over the whole
    /// disc (measured: with 40 nodes evenly in ω over the full 4 km annulus, the residual was
    /// half the elevation's std).
    pub omega_count: usize,
    /// Cells farther than this from the antenna (m) are not used, > 0; default 1200. The
    /// rays that reach the ship within a minute cross the annulus at 300–1000 m (see
    /// `docs/radar.md`), and a smaller disc needs a coarser wavenumber grid.
    pub range_max_m: f64,
    /// Half-width (degrees) of the direction fan, in [0, 90]; default 10.
    pub direction_half_width_deg: f64,
    /// Directions in the fan, ≥ 1; default 3 (10° apart). 1 is long-crested. Measured on the
    /// long-crested SS7 of docs/radar.md: a ±20° fan of 5 did worse with every imperfection on
    /// (correlation at the CG 0.87–0.95 against 0.88–0.96 now, and the zone never covered the
    /// CG for 60 s, as noise spread the fitted energy over the outer directions) at 1.7 times
    /// the unknowns; a short-crested sea needs the wider fan.
    pub direction_count: usize,
    /// Most observations in the fit, ≥ 1; default 6000.
    pub max_samples: usize,
    /// Tikhonov regularisation relative to each unknown's diagonal of the normal matrix, in
    /// [0, 1); default 1e-3.
    pub regularisation: f64,
    /// Seed of the subsample; default 7.
    pub seed: u64,
    /// Share of the fitted variance (-), in (0, 1], whose components the zone must cover:
    /// the strongest components are taken until their `Σ a²/2` reaches this share, and only
    /// their group velocities and directions bound the zone. Default 0.95. 1 takes every
    /// component, which makes the zone as narrow as the widest direction of the fan even when
    /// the fit puts nearly no energy there.
    pub zone_energy: f64,
    /// Iterations of the censored fit of a tilt radar's dark cells, 0..=50; default 0 (off:
    /// dark cells are left out). With n > 0 the dark cells (a return at most twice the
    /// sweep's noise std, [`censoring_threshold`]) join the fit as censored observations, "the
    /// value is below the threshold's": the normal
    /// matrix of all cells is factored once, then n times each dark cell's value is imputed as
    /// its expectation under the bound given the current fit and the lit cells' residual
    /// (a Tobit-style EM step) and only the right-hand side is solved again.
    pub censored_iterations: usize,
    /// Base (m) of the triangular kernel that averages the returned cells along each ray into
    /// one observation, in [0, 500]; 0 makes each cell its own observation. A tilt
    /// return observes the slope, whose spectrum falls only as `1/ω` (`k² S(ω)`): on the SS7 of
    /// docs/radar.md 36 % of the slope variance lies above 1.2 rad/s (the fit's `omega_max`
    /// until 2026-12-22) and 16 % above 1.6; unmodelled, it leaks into the fitted long waves. The average passes the modelled
    /// waves through its exact operator (the observation is the kernel's weighted mean of the
    /// lit cells' operators, so shadowed and dark cells inside it are simply left out) and damps
    /// the short ones: for a full kernel the gain is the Fejér kernel,
    /// `≈ sinc²(k_r L / 4)` for a wavenumber `k_r` along the ray and base `L`, first zero at
    /// `k_r = 4π / L`. An observation is kept when its lit cells hold at least half the
    /// kernel's weight. Not combined with `censored_iterations` (which fits single dark cells).
    /// Default 60: with 7.5 m cells a kernel of 7 (base 60 m), first zero at `k_r` = 0.21 rad/m
    /// (1.43 rad/s along the ray), so what it passes above `omega_max`'s 0.26 rad/m is
    /// sidelobes of at most 5 %.
    pub ray_average_m: f64,
    /// Wavenumber rule; default deep water.
    pub depth: Depth,
}

impl Default for RadarInversionConfig {
    fn default() -> Self {
        Self {
            window_s: 80.0,
            omega_min: 0.3,
            omega_max: 1.6,
            omega_count: 110,
            range_max_m: 1200.0,
            direction_half_width_deg: 10.0,
            direction_count: 3,
            max_samples: 6000,
            regularisation: 1e-3,
            seed: 7,
            zone_energy: 0.95,
            censored_iterations: 0,
            ray_average_m: 60.0,
            depth: Depth::Deep,
        }
    }
}

/// What is wrong with an inversion's input.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RadarInversionError {
    /// A key of [`RadarInversionConfig`] is out of range.
    #[error("radar inversion config: {key}: {reason}")]
    Config { key: &'static str, reason: String },
    /// `t_now` or the mean direction is not finite.
    #[error("radar inversion: {0}")]
    Input(String),
    /// Too few observations in the window.
    #[error(
        "radar inversion: {got} usable cells in the {window_s} s window before t = {t_now} s; \
         need at least {need} (twice the unknowns)"
    )]
    TooFewSamples {
        got: usize,
        need: usize,
        window_s: f64,
        t_now: f64,
    },
    /// The normal equations are not positive definite.
    #[error("radar inversion: the least-squares fit is singular ({0}); raise regularisation")]
    Singular(String),
}

impl RadarInversionConfig {
    /// Number of unknowns (2 per component).
    pub fn unknowns(&self) -> usize {
        2 * self.omega_count.saturating_mul(self.direction_count)
    }

    /// Checks every key; the error names it.
    pub fn validate(&self) -> Result<(), RadarInversionError> {
        let bad =
            |key: &'static str, reason: String| Err(RadarInversionError::Config { key, reason });
        if !(self.window_s.is_finite() && self.window_s > 0.0) {
            return bad(
                "window_s",
                format!("must be finite and > 0 s, got {}", self.window_s),
            );
        }
        if let Err((key, reason)) = check_band(self.omega_min, self.omega_max) {
            return bad(key, reason);
        }
        if !(self.range_max_m.is_finite() && self.range_max_m > 0.0) {
            return bad(
                "range_max_m",
                format!("must be finite and > 0 m, got {}", self.range_max_m),
            );
        }
        if self.omega_count == 0 {
            return bad("omega_count", "must be >= 1".into());
        }
        if self.censored_iterations > 50 {
            return bad(
                "censored_iterations",
                format!("must be in 0..=50, got {}", self.censored_iterations),
            );
        }
        if !(self.ray_average_m.is_finite() && (0.0..=500.0).contains(&self.ray_average_m)) {
            return bad(
                "ray_average_m",
                format!("must be in [0, 500] m, got {}", self.ray_average_m),
            );
        }
        if self.ray_average_m > 0.0 && self.censored_iterations > 0 {
            return bad(
                "censored_iterations",
                format!(
                    "the censored fit takes single cells: with ray_average_m = {} it must be 0",
                    self.ray_average_m
                ),
            );
        }
        if self.direction_count == 0 {
            return bad("direction_count", "must be >= 1".into());
        }
        if self.unknowns() > MAX_UNKNOWNS {
            return bad(
                "omega_count",
                format!(
                    "omega_count × direction_count × 2 = {} unknowns exceed {MAX_UNKNOWNS}",
                    self.unknowns()
                ),
            );
        }
        if !(0.0..=90.0).contains(&self.direction_half_width_deg) {
            return bad(
                "direction_half_width_deg",
                format!(
                    "must be in [0, 90] degrees, got {}",
                    self.direction_half_width_deg
                ),
            );
        }
        if !(1..=MAX_SAMPLES).contains(&self.max_samples) {
            return bad(
                "max_samples",
                format!("must be in 1..={MAX_SAMPLES}, got {}", self.max_samples),
            );
        }
        if !(self.regularisation >= 0.0 && self.regularisation < 1.0) {
            return bad(
                "regularisation",
                format!("must be in [0, 1), got {}", self.regularisation),
            );
        }
        if !(self.zone_energy > 0.0 && self.zone_energy <= 1.0) {
            return bad(
                "zone_energy",
                format!("must be in (0, 1], got {}", self.zone_energy),
            );
        }
        if let Depth::Finite { h } = self.depth
            && !(h.is_finite() && h > 0.0)
        {
            return bad("depth", format!("h must be finite and > 0 m, got {h}"));
        }
        Ok(())
    }

    /// Cells either side of the centre in the along-ray average for cells `cell_m` long: the
    /// kernel's base `2 (half + 1) cell_m` is `ray_average_m` rounded; 0 is no average.
    pub(super) fn average_half_cells(&self, cell_m: f64) -> usize {
        ((self.ray_average_m / (2.0 * cell_m)).round() as usize).saturating_sub(1)
    }

    /// The (ω, θ) grid (ω from a grid even in k) around the mean direction of travel
    /// `direction` (rad).
    pub(super) fn grid(&self, direction: f64) -> (Vec<f64>, Vec<f64>) {
        let spread = |n: usize, lo: f64, hi: f64| -> Vec<f64> {
            if n == 1 {
                vec![0.5 * (lo + hi)]
            } else {
                (0..n)
                    .map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
                    .collect()
            }
        };
        let half = self.direction_half_width_deg.to_radians();
        let (k_lo, k_hi) = (
            dispersion::wavenumber(self.omega_min, self.depth),
            dispersion::wavenumber(self.omega_max, self.depth),
        );
        (
            spread(self.omega_count, k_lo, k_hi)
                .into_iter()
                .map(|k| dispersion::angular_frequency(k, self.depth))
                .collect(),
            spread(self.direction_count, direction - half, direction + half)
                .into_iter()
                .map(heading::wrap_pi)
                .collect(),
        )
    }
}
