//! A virtual X-band wave radar: what a rotating marine radar on the ship returns from a
//! [`WaveField`], with the imperfections that matter for inverting it to a phase-resolved sea.
//!
//! Owns the radar's geometry ([`RadarConfig`]: antenna height, rotation period, range annulus,
//! range cells, azimuth step, sector) and its forward model ([`sweep`]: one rotation, each ray at
//! its own time within it). Does not own the inversion (that is
//! [`reconstruct::radar`](super::reconstruct::radar)), the messages or the recording.
//!
//! Geometry. The antenna sits `height_m` above the mean waterline at the earth position the
//! caller gives for each ray's time ([`RadarPose`]; the ship's heave, roll and pitch are not
//! applied to the antenna). It rotates clockwise (toward starboard) once per
//! `rotation_period_s`; a ray at bearing `b` (degrees clockwise from the bow) is fired at
//! `t_start + period · (b − b_first) / 360` and points to earth azimuth `ψ − b` (`ψ` the yaw,
//! counter-clockwise from earth x, DESIGN.md's convention). Along a ray the cells are
//! `range_min_m + (j + ½) range_cell_m`; the whole ray is sampled at the ray's time (the echo
//! takes 13 µs). Each cell is a point sample of the surface at its centre: the averaging over
//! the cell's footprint (7.5 m × ~1° of beam) is not modelled.
//!
//! Imperfections, each switchable ([`RadarConfig::shadowing`], [`RadarConfig::tilt`],
//! [`RadarConfig::noise`]):
//!
//! - **Geometric shadowing.** A cell is hidden when a nearer crest on the same ray blocks the
//!   line of sight from the antenna: marching out along the ray, the tangent of the
//!   line-of-sight elevation angle `(η − h)/r` must be at least the running maximum of the
//!   nearer cells' (from `range_min_m` on; crests inside the blind inner radius are not
//!   sampled, which slightly underestimates shadowing near it). Hidden cells return nothing
//!   (`None`). This is the purely geometric shadowing of Wetzel (1990) and of Nieto Borge et al.
//!   (2004, "Analysis of directional wave fields using X-band navigation radar", Coastal Eng.
//!   51, 1093), as modelled for deterministic prediction by Wijaya, Naaijen, Andonowati & van
//!   Groesen (2015, "Reconstruction and future prediction of the sea surface from radar
//!   observations", Ocean Eng. 106, 261–270); the shadowed fraction grows with range as the
//!   grazing angle `atan(h/r)` falls.
//! - **Tilt modulation.** The return follows the local incidence angle, not `η`: with the unit
//!   surface normal `n` and the unit vector `u` from the cell to the antenna (grazing angle
//!   `ε`, `tan ε = (h − η)/r`), the value is `max(0, n·u) = max(0, (η_r cos ε + sin ε)/|N|)`
//!   with `η_r` the slope along the look direction (away from the antenna) and
//!   `|N| = √(1 + |∇η|²)`: proportional to the slope where the surface faces the antenna and 0
//!   where it faces away (Wijaya et al. 2015, §2; the tilt MTF of Nieto Borge et al. 2004 is
//!   its linearisation, `∝ i k·r̂`). Without tilt the value is the elevation `η` (m), the ideal
//!   radar that the inversion of Naaijen & Wijaya (2014, "Phase resolved wave prediction from
//!   synthetic radar images", OMAE2014-23470) starts from. Hydrodynamic modulation, wind
//!   dependence, speckle and the radar's own calibration to metres are not modelled.
//! - **Additive noise.** Gaussian, standard deviation `noise` times the RMS of the sweep's
//!   noise-free returns (so `noise = 0.1` is a signal-to-noise ratio of 20 dB whatever the
//!   return's unit), from a ChaCha20 stream seeded by `seed` and the sweep's start time.
//!   Shadowed cells stay `None` (a real processor tells them by a threshold on intensity).
//!
//! Hilmer & Thornhill (2015, "Observations of predictive skill for real-time Deterministic Sea
//! Waves Prediction from the WaMoS II", OCEANS'15 MTS/IEEE) report what such radars achieve at
//! sea; this model is the honest minimum for testing an inversion against, not a radar
//! simulator.

use rand::SeedableRng;
use rand_chacha::ChaCha20Rng;
use rand_distr::{Distribution, Normal};

use super::WaveField;

/// Most cells in one sweep accepted (guards a typo against allocating gigabytes).
pub const MAX_CELLS: usize = 4_000_000;

/// The radar, as a `[radar]` table of a scenario would carry it; every key has a default
/// (`RadarConfig::default()`).
///
/// ```toml
/// [radar]
/// height_m = 25.0            # m above the mean waterline
/// rotation_period_s = 2.0    # s per rotation
/// range_min_m = 300.0        # m, inner edge of the annulus
/// range_max_m = 2000.0       # m, outer edge
/// range_cell_m = 7.5         # m per range cell
/// azimuth_step_deg = 1.0     # degrees between rays
/// sector_center_deg = 0.0    # degrees clockwise from the bow
/// sector_width_deg = 360.0   # degrees; 360 is the whole circle
/// shadowing = true
/// tilt = true
/// noise = 0.1                # noise std / RMS of the noise-free returns
/// seed = 1
/// ```
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RadarConfig {
    /// Antenna height above the mean waterline (m), > 0; default 25 (a frigate's mast).
    pub height_m: f64,
    /// Rotation period (s), > 0; default 2 (a common X-band rate, 30 rpm).
    pub rotation_period_s: f64,
    /// Inner edge of the sampled annulus (m), ≥ 0; default 300 (inside it sea clutter
    /// saturates and the ship's own wake and motions dominate).
    pub range_min_m: f64,
    /// Outer edge (m), > `range_min_m`; default 2000.
    pub range_max_m: f64,
    /// Range-cell size (m), > 0; default 7.5 (a 50 ns pulse).
    pub range_cell_m: f64,
    /// Azimuth step between rays (degrees), in (0, 360]; default 1.
    pub azimuth_step_deg: f64,
    /// Centre of the sampled sector (degrees clockwise from the bow), finite; default 0.
    pub sector_center_deg: f64,
    /// Width of the sampled sector (degrees), in (0, 360]; default 360 (the whole circle).
    pub sector_width_deg: f64,
    /// Geometric shadowing on; default true.
    pub shadowing: bool,
    /// Tilt modulation on (the value is `max(0, n·u)`, else the elevation in m); default true.
    pub tilt: bool,
    /// Additive noise std relative to the RMS of the sweep's noise-free returns (-), ≥ 0 and
    /// ≤ 10; default 0.1. 0 switches the noise off.
    pub noise: f64,
    /// Seed of the noise; default 1.
    pub seed: u64,
}

impl Default for RadarConfig {
    fn default() -> Self {
        Self {
            height_m: 25.0,
            rotation_period_s: 2.0,
            range_min_m: 300.0,
            range_max_m: 2000.0,
            range_cell_m: 7.5,
            azimuth_step_deg: 1.0,
            sector_center_deg: 0.0,
            sector_width_deg: 360.0,
            shadowing: true,
            tilt: true,
            noise: 0.1,
            seed: 1,
        }
    }
}

/// What is wrong with a radar's config or a sweep's input.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RadarError {
    /// A key of [`RadarConfig`] is out of range.
    #[error("radar config: {key}: {reason}")]
    Config { key: &'static str, reason: String },
    /// The antenna pose or the sweep time is not finite.
    #[error("radar sweep: {0}")]
    Input(String),
}

/// What a sweep's values are (defined with the `/wave_scan` message that carries it).
pub use shipcast_msg::ReturnKind;

/// The antenna's earth pose at one time.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RadarPose {
    /// Earth position (m).
    pub x: f64,
    pub y: f64,
    /// Yaw of the bow (rad, counter-clockwise from earth x).
    pub yaw: f64,
}

/// One ray of a sweep: its time, pose and the value of each range cell.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RadarRay {
    /// Data time at which the ray is fired (s).
    pub t: f64,
    /// Bearing (rad, clockwise from the bow).
    pub bearing: f64,
    /// Earth azimuth of the look direction (rad, counter-clockwise from earth x).
    pub azimuth: f64,
    /// The antenna's earth position (m) at `t`.
    pub antenna: [f64; 2],
    /// Per range cell `j` (range [`RadarConfig::range_of`]`(j)`): the return, `None` where the
    /// cell is shadowed.
    pub values: Vec<Option<f64>>,
}

/// One rotation: rays in firing order.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Sweep {
    /// What the values are.
    pub kind: ReturnKind,
    /// Antenna height (m), for the inversion's grazing angle.
    pub height_m: f64,
    /// First cell's range (m) and the cell size (m).
    pub range_min_m: f64,
    pub range_cell_m: f64,
    pub rays: Vec<RadarRay>,
}

/// One cell of a sweep, flattened.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RadarCell {
    /// Range (m) of the cell's centre.
    pub range: f64,
    /// Earth azimuth of the look direction (rad).
    pub azimuth: f64,
    /// Data time (s).
    pub t: f64,
    /// Earth position (m) of the cell's centre.
    pub x: f64,
    pub y: f64,
    /// The return, `None` where shadowed.
    pub value: Option<f64>,
}

impl Sweep {
    /// Range (m) of cell `j`.
    pub fn range_of(&self, j: usize) -> f64 {
        self.range_min_m + (j as f64 + 0.5) * self.range_cell_m
    }

    /// Every cell, ray by ray, near to far.
    pub fn cells(&self) -> impl Iterator<Item = RadarCell> + '_ {
        self.rays.iter().flat_map(move |ray| {
            let (sin, cos) = ray.azimuth.sin_cos();
            ray.values.iter().enumerate().map(move |(j, &value)| {
                let range = self.range_of(j);
                RadarCell {
                    range,
                    azimuth: ray.azimuth,
                    t: ray.t,
                    x: ray.antenna[0] + range * cos,
                    y: ray.antenna[1] + range * sin,
                    value,
                }
            })
        })
    }

    /// The sweep resampled on a square earth grid of `cell_m` cells centred on the first ray's
    /// antenna, `n × n` cells covering the annulus (row-major from the lower left, earth x to
    /// the right, earth y up): each grid cell takes the sweep cell its centre falls in (nearest
    /// ray in azimuth, within one azimuth step), `None` outside what the sweep looked at.
    pub fn plan_view(&self, cell_m: f64) -> PlanView {
        let cells = self.rays.first().map_or(0, |r| r.values.len());
        let reach = self.range_min_m + cells as f64 * self.range_cell_m;
        let n = if cell_m > 0.0 && reach.is_finite() {
            (2.0 * (reach / cell_m).ceil()) as usize
        } else {
            0
        };
        let centre = self.rays.first().map_or([0.0, 0.0], |r| r.antenna);
        let half = 0.5 * n as f64 * cell_m;
        // Rays by azimuth, for the nearest-ray search; the step bounds a gap (a sector's edge).
        let mut by_az: Vec<(f64, usize)> = self
            .rays
            .iter()
            .enumerate()
            .map(|(i, r)| (r.azimuth.rem_euclid(std::f64::consts::TAU), i))
            .collect();
        by_az.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut gaps: Vec<f64> = by_az.windows(2).map(|w| w[1].0 - w[0].0).collect();
        gaps.sort_by(f64::total_cmp);
        let step = gaps
            .get(gaps.len() / 2)
            .copied()
            .unwrap_or(std::f64::consts::TAU);
        let nearest = |az: f64| -> Option<usize> {
            if by_az.is_empty() {
                return None;
            }
            let k = by_az.partition_point(|p| p.0 < az);
            let cand = [k % by_az.len(), (k + by_az.len() - 1) % by_az.len()];
            cand.into_iter()
                .map(|c| (super::heading::wrap_pi(by_az[c].0 - az).abs(), by_az[c].1))
                .min_by(|a, b| a.0.total_cmp(&b.0))
                .filter(|(d, _)| *d <= 1.5 * step)
                .map(|(_, i)| i)
        };
        let mut out = Vec::with_capacity(n * n);
        for row in 0..n {
            for col in 0..n {
                let x = centre[0] - half + (col as f64 + 0.5) * cell_m;
                let y = centre[1] - half + (row as f64 + 0.5) * cell_m;
                let az = (y - centre[1])
                    .atan2(x - centre[0])
                    .rem_euclid(std::f64::consts::TAU);
                let cell = nearest(az).and_then(|i| {
                    let ray = &self.rays[i];
                    let r = (x - ray.antenna[0]).hypot(y - ray.antenna[1]);
                    let j = ((r - self.range_min_m) / self.range_cell_m).floor();
                    (j >= 0.0 && (j as usize) < ray.values.len()).then(|| PlanCell {
                        x,
                        y,
                        t: ray.t,
                        value: ray.values[j as usize],
                    })
                });
                out.push(cell);
            }
        }
        PlanView {
            x0: centre[0] - half,
            y0: centre[1] - half,
            cell_m,
            n,
            cells: out,
        }
    }

    /// Fraction of cells shadowed per range bin: `bins` equal bins over the annulus, each
    /// `(centre range m, fraction)`.
    pub fn shadowed_fraction_by_range(&self, bins: usize) -> Vec<(f64, f64)> {
        let cells = self.rays.first().map_or(0, |r| r.values.len());
        let bins = bins.clamp(1, cells.max(1));
        let mut hidden = vec![0usize; bins];
        let mut total = vec![0usize; bins];
        for ray in &self.rays {
            for (j, v) in ray.values.iter().enumerate() {
                let b = j * bins / cells.max(1);
                total[b] += 1;
                hidden[b] += usize::from(v.is_none());
            }
        }
        let span = cells as f64 * self.range_cell_m;
        (0..bins)
            .map(|b| {
                let centre = self.range_min_m + (b as f64 + 0.5) * span / bins as f64;
                (centre, hidden[b] as f64 / total[b].max(1) as f64)
            })
            .collect()
    }
}

/// A sweep on a square earth grid ([`Sweep::plan_view`]), for images.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanView {
    /// Earth position (m) of the grid's lower left corner, the cell size (m), cells per side.
    pub x0: f64,
    pub y0: f64,
    pub cell_m: f64,
    pub n: usize,
    /// Row-major from the lower left; `None` outside the sweep.
    pub cells: Vec<Option<PlanCell>>,
}

/// One grid cell of a [`PlanView`]: its centre, the time its ray was fired, the return
/// (`None` where shadowed).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanCell {
    pub x: f64,
    pub y: f64,
    pub t: f64,
    pub value: Option<f64>,
}

impl RadarConfig {
    /// Number of range cells per ray.
    pub fn cells_per_ray(&self) -> usize {
        ((self.range_max_m - self.range_min_m) / self.range_cell_m).floor() as usize
    }

    /// Number of rays per sweep.
    pub fn rays(&self) -> usize {
        ((self.sector_width_deg / self.azimuth_step_deg).round() as usize).max(1)
    }

    /// Checks every key; the error names it.
    pub fn validate(&self) -> Result<(), RadarError> {
        let bad = |key: &'static str, reason: String| Err(RadarError::Config { key, reason });
        let positive = [
            ("height_m", self.height_m, "m"),
            ("rotation_period_s", self.rotation_period_s, "s"),
            ("range_cell_m", self.range_cell_m, "m"),
            ("azimuth_step_deg", self.azimuth_step_deg, "degrees"),
            ("sector_width_deg", self.sector_width_deg, "degrees"),
        ];
        for (key, value, unit) in positive {
            if !(value.is_finite() && value > 0.0) {
                return bad(key, format!("must be finite and > 0 {unit}, got {value}"));
            }
        }
        if !(self.range_min_m.is_finite() && self.range_min_m >= 0.0) {
            return bad(
                "range_min_m",
                format!("must be finite and >= 0 m, got {}", self.range_min_m),
            );
        }
        if !(self.range_max_m.is_finite() && self.range_max_m > self.range_min_m) {
            return bad(
                "range_max_m",
                format!(
                    "must be finite and > range_min_m = {} m, got {}",
                    self.range_min_m, self.range_max_m
                ),
            );
        }
        if self.cells_per_ray() == 0 {
            return bad(
                "range_cell_m",
                format!(
                    "{} m is larger than the annulus {}..{} m: no cell",
                    self.range_cell_m, self.range_min_m, self.range_max_m
                ),
            );
        }
        if self.azimuth_step_deg > 360.0 {
            return bad(
                "azimuth_step_deg",
                format!("must be <= 360 degrees, got {}", self.azimuth_step_deg),
            );
        }
        if self.sector_width_deg > 360.0 {
            return bad(
                "sector_width_deg",
                format!("must be <= 360 degrees, got {}", self.sector_width_deg),
            );
        }
        if !self.sector_center_deg.is_finite() {
            return bad(
                "sector_center_deg",
                format!("must be finite, got {}", self.sector_center_deg),
            );
        }
        if !(self.noise.is_finite() && (0.0..=10.0).contains(&self.noise)) {
            return bad("noise", format!("must be in [0, 10], got {}", self.noise));
        }
        let cells = self.cells_per_ray().saturating_mul(self.rays());
        if cells > MAX_CELLS {
            return bad(
                "range_cell_m",
                format!(
                    "{} rays × {} cells = {cells} cells per sweep exceed {MAX_CELLS} (coarser \
                     cells, a larger azimuth_step_deg or a narrower sector)",
                    self.rays(),
                    self.cells_per_ray()
                ),
            );
        }
        Ok(())
    }

    /// What [`sweep`] returns under this config.
    pub fn kind(&self) -> ReturnKind {
        if self.tilt {
            ReturnKind::Tilt
        } else {
            ReturnKind::Elevation
        }
    }
}

/// One rotation of the radar over `field`, started at data time `t_start` (s); `pose(t)` gives
/// the antenna's earth pose at each ray's time. See the module doc for the model.
pub fn sweep(
    field: &WaveField,
    cfg: &RadarConfig,
    pose: impl Fn(f64) -> RadarPose,
    t_start: f64,
) -> Result<Sweep, RadarError> {
    cfg.validate()?;
    if !t_start.is_finite() {
        return Err(RadarError::Input(format!(
            "t_start = {t_start} s is not finite"
        )));
    }
    let n_rays = cfg.rays();
    let n_cells = cfg.cells_per_ray();
    let first_bearing = cfg.sector_center_deg - 0.5 * cfg.sector_width_deg;
    let mut rays = Vec::with_capacity(n_rays);
    // Per component: complex amplitude along the ray, its per-cell rotation and slope factors.
    let nc = field.components.len();
    let mut re = vec![0.0; nc];
    let mut im = vec![0.0; nc];
    let mut rot = vec![(0.0, 0.0); nc];
    let mut k_along = vec![0.0; nc];
    let mut k_cross = vec![0.0; nc];
    let mut eta = vec![0.0; n_cells];
    let mut slope = vec![0.0; n_cells];
    let mut cross = vec![0.0; n_cells];
    for i in 0..n_rays {
        let offset_deg = (i as f64 + 0.5) * cfg.azimuth_step_deg;
        let bearing = (first_bearing + offset_deg).to_radians();
        let t = t_start + cfg.rotation_period_s * offset_deg / 360.0;
        let p = pose(t);
        if !(p.x.is_finite() && p.y.is_finite() && p.yaw.is_finite()) {
            return Err(RadarError::Input(format!(
                "antenna pose at t = {t} s is not finite: ({}, {}) m, yaw {} rad",
                p.x, p.y, p.yaw
            )));
        }
        let azimuth = super::heading::wrap_pi(p.yaw - bearing);
        let (sa, ca) = azimuth.sin_cos();
        let r0 = cfg.range_min_m + 0.5 * cfg.range_cell_m;
        for (n, c) in field.components.iter().enumerate() {
            let (st, ct) = c.direction.sin_cos();
            // ψ(r) = ω t − k (x cos θ + y sin θ) + φ along x = x_a + r cos α, y = y_a + r sin α.
            let along = ct * ca + st * sa; // cos(θ − α)
            let across = st * ca - ct * sa; // sin(θ − α)
            let x0 = p.x + r0 * ca;
            let y0 = p.y + r0 * sa;
            let psi = c.omega * t - c.k * (x0 * ct + y0 * st) + c.phase;
            let (s, co) = psi.sin_cos();
            re[n] = c.amplitude * co;
            im[n] = c.amplitude * s;
            let (sd, cd) = (-c.k * along * cfg.range_cell_m).sin_cos();
            rot[n] = (cd, sd);
            k_along[n] = c.k * along;
            k_cross[n] = c.k * across;
        }
        for j in 0..n_cells {
            let (mut e, mut sl, mut cr) = (0.0, 0.0, 0.0);
            for n in 0..nc {
                e += re[n];
                // ∂/∂r of a cos ψ = a k cos(θ − α) sin ψ.
                sl += k_along[n] * im[n];
                cr += k_cross[n] * im[n];
                let (cd, sd) = rot[n];
                let r = re[n] * cd - im[n] * sd;
                im[n] = re[n] * sd + im[n] * cd;
                re[n] = r;
            }
            eta[j] = e;
            slope[j] = sl;
            cross[j] = cr;
        }
        let mut values = Vec::with_capacity(n_cells);
        let mut horizon = f64::NEG_INFINITY;
        for j in 0..n_cells {
            let r = r0 + j as f64 * cfg.range_cell_m;
            let sight = (eta[j] - cfg.height_m) / r; // tan of the line-of-sight elevation
            let hidden = cfg.shadowing && sight < horizon;
            horizon = horizon.max(sight);
            if hidden {
                values.push(None);
                continue;
            }
            let value = if cfg.tilt {
                let grazing = ((cfg.height_m - eta[j]) / r).atan();
                let norm = (1.0 + slope[j] * slope[j] + cross[j] * cross[j]).sqrt();
                ((slope[j] * grazing.cos() + grazing.sin()) / norm).max(0.0)
            } else {
                eta[j]
            };
            values.push(Some(value));
        }
        rays.push(RadarRay {
            t,
            bearing,
            azimuth,
            antenna: [p.x, p.y],
            values,
        });
    }
    if cfg.noise > 0.0 {
        let (mut ss, mut count) = (0.0, 0usize);
        for v in rays.iter().flat_map(|r| r.values.iter().flatten()) {
            ss += v * v;
            count += 1;
        }
        let rms = (ss / count.max(1) as f64).sqrt();
        if rms > 0.0 {
            let seed = cfg
                .seed
                .wrapping_add(t_start.to_bits().wrapping_mul(0x9E37_79B9_7F4A_7C15));
            let mut rng = ChaCha20Rng::seed_from_u64(seed);
            let normal = Normal::new(0.0, cfg.noise * rms).map_err(|e| RadarError::Config {
                key: "noise",
                reason: e.to_string(),
            })?;
            for v in rays.iter_mut().flat_map(|r| r.values.iter_mut().flatten()) {
                *v += normal.sample(&mut rng);
            }
        }
    }
    Ok(Sweep {
        kind: cfg.kind(),
        height_m: cfg.height_m,
        range_min_m: cfg.range_min_m,
        range_cell_m: cfg.range_cell_m,
        rays,
    })
}

/// A pose moving at constant velocity `(vx, vy)` (m/s) and fixed yaw from `(x0, y0)` at `t = 0`:
/// the course-keeping ship's antenna.
/// The antenna's earth pose at `t` on a sampled track (`at` gives each sample's time and pose,
/// times ascending): linear between the two samples around `t`, the yaw along the shorter arc,
/// held beyond the ends; the origin for an empty track.
pub fn pose_on_track<S>(track: &[S], t: f64, at: impl Fn(&S) -> (f64, RadarPose)) -> RadarPose {
    let i = track.partition_point(|s| at(s).0 <= t);
    match (
        i.checked_sub(1).and_then(|j| track.get(j)).map(&at),
        track.get(i).map(&at),
    ) {
        (Some((ta, a)), Some((tb, b))) if tb > ta => {
            let w = (t - ta) / (tb - ta);
            RadarPose {
                x: a.x + w * (b.x - a.x),
                y: a.y + w * (b.y - a.y),
                yaw: a.yaw + w * super::heading::wrap_pi(b.yaw - a.yaw),
            }
        }
        (Some((_, a)), _) => a,
        (None, Some((_, b))) => b,
        (None, None) => RadarPose {
            x: 0.0,
            y: 0.0,
            yaw: 0.0,
        },
    }
}

pub fn straight_track(x0: f64, y0: f64, vx: f64, vy: f64, yaw: f64) -> impl Fn(f64) -> RadarPose {
    move |t| RadarPose {
        x: x0 + vx * t,
        y: y0 + vy * t,
        yaw,
    }
}

#[cfg(any(test, feature = "fixtures"))]
pub mod fixtures;

#[cfg(test)]
mod tests;
