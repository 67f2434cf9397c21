//! Inversion of wave-radar sweeps ([`Sweep`]) to a phase-resolved, short-crested
//! [`WaveField`], and the spatial prediction zone ([`RadarZone`]) in which it is valid.
//!
//! Owns the space–time least squares for radar returns and the zone of an observed annulus;
//! the radar's forward model is [`crate::waves::radar`]'s, the dispersion rule
//! [`dispersion`]'s and the group velocity [`group_velocity`]'s.
//!
//! Method ([`invert`]), least squares over space–time samples as in Naaijen & Wijaya (2014,
//! OMAE2014-23470) and Wijaya et al. (2015, Ocean Eng. 106, 261–270), rather than the 3-D FFT
//! with dispersion-shell filter and modulation transfer function of Nieto Borge et al. (2004,
//! Coastal Eng. 51, 1093) — the FFT needs a full, evenly sampled cube; least squares takes
//! shadowed cells simply as absent and the tilt return through its own observation operator:
//!
//! 1. The rays of the last `window_s` before `t_now`, cells out to `range_max_m`. Every
//!    returned cell is an observation:
//!    for an elevation radar ([`ReturnKind::Elevation`]) of `η` itself; for a tilt-modulated one
//!    ([`ReturnKind::Tilt`]) only the lit cells (value > 0), each of the slope along the look
//!    direction less a term of the elevation, `(v − sin ε) / cos ε ≈ η_r − η cos²ε / r` with
//!    `tan ε = h / r`: the tilt model of [`crate::waves::radar`] is `v = max(0, η_r cos ε' +
//!    sin ε')/|N|` with the cell's own grazing angle, `tan ε' = (h − η)/r`, and to first order
//!    in `η` and the slope `sin ε' ≈ sin ε − η cos³ε / r`. (Without the `η` term, at 300 m from
//!    a 25 m antenna a 3 m crest shifts the observed slope by 0.01, a quarter of a long wave's
//!    slope; with it the roll forecast's skill rose from 0.29 to 0.78 of the true sea's at its
//!    worst lead, docs/radar.md.) Shadowed
//!    cells are left out. Dark cells (value ≤ 0) say only that the value is below `−tan ε`: by
//!    default they are left out too; with `censored_iterations` > 0 they join the fit as
//!    censored observations (a Tobit-style EM on the right-hand side, [`censored_step`]), and
//!    so do the cells whose return is within twice the noise ([`censoring_threshold`]).
//!    With `ray_average_m` > 0 an observation is instead the triangular average of the
//!    returned cells along a ray around each cell, its operator the same average of theirs:
//!    the slope the tilt return sees is dominated by waves shorter than the fit holds, and the
//!    average damps them ([`RadarInversionConfig::ray_average_m`]).
//! 2. A random subsample (seeded) of at most `max_samples` observations, so the normal
//!    equations stay affordable: the cost is `samples × unknowns²` for the normal matrix and
//!    `unknowns³ / 3` for its Cholesky factor.
//! 3. Components on an (ω, θ) grid: `omega_count` wavenumbers evenly over
//!    `[k(omega_min), k(omega_max)]` (even in k, the resolution of a spatial aperture), times
//!    `direction_count` directions evenly over
//!    `θ0 ± direction_half_width_deg` (θ0 the given mean direction of travel), wavenumbers by
//!    [`dispersion::wavenumber`]. Each has unknowns `A, B` in `A cos ψ + B sin ψ`,
//!    `ψ = ω (t − t_ref) − k (Δx cos θ + Δy sin θ)` (relative to the newest antenna position
//!    and `t_now`, for conditioning); the slope operator is `∂/∂r = k cos(θ − α) (A sin ψ −
//!    B cos ψ)` along azimuth `α`.
//! 4. Normal equations with a Tikhonov term (`regularisation` × each unknown's own
//!    diagonal), Cholesky (nalgebra). The grid is deliberately over-complete in direction (neighbouring directions
//!    are nearly collinear over a 2 km aperture), so the ridge is what keeps it well posed.
//!
//! The zone ([`RadarZone`]): linear energy travels along group rays at `c_g(ω)` in direction
//! `θ`; the field at `(x, y, t)` is determined by the window if, for every `(c_g, θ)` of the
//! components holding `zone_energy` of the fitted variance, the ray through `(x, y, t)` passed through the observed annulus during the window — the
//! spatial form of the predictable region of Wu (2004, MIT PhD thesis, §6), Naaijen, Trulsen &
//! Blondel-Couprie (2014, Int. Shipbuilding Progress 61, 203–223) and Qi, Wu, Liu & Yue (2018,
//! Wave Motion 77). The ray test is sampled at each sweep's start and at 16 group velocities
//! and each of those directions; shadowing is not accounted for (the annulus counts as observed).

use std::borrow::Borrow;

use nalgebra::{DMatrix, DVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha20Rng;

use super::group_velocity;
use crate::normal::inverse_mills;
use crate::waves::radar::{ReturnKind, Sweep};
use crate::waves::{Component, WaveField, dispersion, heading};

mod config;
mod direction;
pub use config::{RadarInversionConfig, RadarInversionError};
use direction::azimuth_span;
pub use direction::estimate_direction;

/// Most unknowns accepted (2 per component): the normal matrix is `unknowns²` doubles.
pub const MAX_UNKNOWNS: usize = 4096;
/// Most samples accepted: the design matrix is `samples × unknowns` doubles.
pub const MAX_SAMPLES: usize = 200_000;

/// A field inverted from radar sweeps and where it is valid.
#[derive(Debug, Clone, PartialEq)]
pub struct RadarReconstruction {
    /// The sea, with phases relative to data time 0 and the earth origin (as the simulator's).
    pub field: WaveField,
    /// Where and until when the field is valid.
    pub zone: RadarZone,
    /// RMS of the fit's residual over the used observations (m, or - for slopes).
    pub residual_rms: f64,
    /// Observations used in the fit (after subsampling).
    pub samples_used: usize,
    /// Usable observations in the window (before subsampling).
    pub samples_available: usize,
}

/// The observed annulus of a window and the group rays that cross it (see the module doc).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RadarZone {
    /// First and last ray time of the window (s).
    pub t_start: f64,
    pub t_end: f64,
    /// The annulus (m) around the antenna.
    pub range_min: f64,
    pub range_max: f64,
    /// The antenna at each sweep's first ray: `(t s, x m, y m)`.
    pub track: Vec<[f64; 3]>,
    /// Earth azimuths (rad) each sweep looked along: min and max of the rays, as
    /// `[centre, half-width]` (half-width ≥ π for the whole circle).
    pub sector: [f64; 2],
    /// The directions of travel (rad) of the components that carry `zone_energy` of the
    /// fitted variance.
    pub directions: Vec<f64>,
    /// Slowest and fastest group velocity (m/s) of those components.
    pub cg_min: f64,
    pub cg_max: f64,
}

impl RadarZone {
    /// Whether every retained group ray through earth point `(x, y)` (m) at data time `t` (s)
    /// crossed the observed annulus during the window.
    pub fn contains(&self, x: f64, y: f64, t: f64) -> bool {
        if !(x.is_finite() && y.is_finite() && t.is_finite()) || self.track.is_empty() {
            return false;
        }
        const SPEEDS: usize = 16;
        let (centre, half) = (self.sector[0], self.sector[1]);
        let (r2_min, r2_max) = (
            self.range_min * self.range_min,
            self.range_max * self.range_max,
        );
        for &theta in &self.directions {
            let (sd, cd) = theta.sin_cos();
            for i in 0..SPEEDS {
                let cg = self.cg_min + (self.cg_max - self.cg_min) * i as f64 / (SPEEDS - 1) as f64;
                let hit = self.track.iter().any(|&[tau, ax, ay]| {
                    let back = cg * (t - tau);
                    let (dx, dy) = (x - back * cd - ax, y - back * sd - ay);
                    let r2 = dx * dx + dy * dy;
                    r2 >= r2_min
                        && r2 <= r2_max
                        && (half >= std::f64::consts::PI
                            || heading::wrap_pi(dy.atan2(dx) - centre).abs() <= half)
                });
                if !hit {
                    return false;
                }
            }
        }
        true
    }

    /// A checker for many points in a row: exactly [`RadarZone::contains`], cheaper per
    /// point. `contains` tries every sweep of the track in order for each of the retained
    /// `(θ, c_g)` rays; neighbouring points (a ship's probes, the next step of the horizon, the
    /// next member's track) are met by the same sweep, so the checker tries first, per ray, the
    /// sweep that met the previous point (then the others in order): the same `any`, the same
    /// arithmetic, so the same answer, in about one distance per ray instead of a scan.
    pub fn checker(&self) -> RadarZoneCheck<'_> {
        const SPEEDS: usize = 16;
        let mut rays = Vec::with_capacity(self.directions.len() * SPEEDS);
        for &theta in &self.directions {
            let (sd, cd) = theta.sin_cos();
            for i in 0..SPEEDS {
                let cg = self.cg_min + (self.cg_max - self.cg_min) * i as f64 / (SPEEDS - 1) as f64;
                rays.push((sd, cd, cg));
            }
        }
        RadarZoneCheck {
            hint: vec![0; rays.len()],
            rays,
            zone: self,
        }
    }

    /// Until when a point moving as `point(t)` (earth m) is predictable: the last time of the
    /// run of `t_from, t_from + step, …, ≤ t_from + horizon` (s) inside the zone, `None` if
    /// `t_from` itself is outside.
    pub fn valid_until(
        &self,
        point: impl Fn(f64) -> [f64; 2],
        t_from: f64,
        horizon: f64,
        step: f64,
    ) -> Option<f64> {
        if !(step > 0.0 && horizon >= 0.0 && horizon.is_finite()) {
            return None;
        }
        let steps = (horizon / step).floor() as usize;
        let mut last = None;
        for i in 0..=steps {
            let t = t_from + i as f64 * step;
            let [x, y] = point(t);
            if !self.contains(x, y, t) {
                break;
            }
            last = Some(t);
        }
        last
    }
}

/// [`RadarZone::checker`].
#[derive(Debug, Clone)]
pub struct RadarZoneCheck<'a> {
    zone: &'a RadarZone,
    /// Per retained ray: `(sin θ, cos θ, c_g)`, in [`RadarZone::contains`]'s order.
    rays: Vec<(f64, f64, f64)>,
    /// Per ray: the sweep of the track that met the last point checked.
    hint: Vec<usize>,
}

impl RadarZoneCheck<'_> {
    /// Exactly [`RadarZone::contains`]`(x, y, t)`.
    pub fn contains(&mut self, x: f64, y: f64, t: f64) -> bool {
        let zone = self.zone;
        if !(x.is_finite() && y.is_finite() && t.is_finite()) || zone.track.is_empty() {
            return false;
        }
        let (centre, half) = (zone.sector[0], zone.sector[1]);
        let (r2_min, r2_max) = (
            zone.range_min * zone.range_min,
            zone.range_max * zone.range_max,
        );
        let full = half >= std::f64::consts::PI;
        let track = &zone.track;
        let n = track.len();
        for (&(sd, cd, cg), hint) in self.rays.iter().zip(self.hint.iter_mut()) {
            let met = |k: usize| {
                let [tau, ax, ay] = track[k];
                let back = cg * (t - tau);
                let (dx, dy) = (x - back * cd - ax, y - back * sd - ay);
                let r2 = dx * dx + dy * dy;
                r2 >= r2_min
                    && r2 <= r2_max
                    && (full || heading::wrap_pi(dy.atan2(dx) - centre).abs() <= half)
            };
            let first = (*hint).min(n - 1);
            if met(first) {
                continue;
            }
            match (0..n).find(|&k| k != first && met(k)) {
                Some(k) => *hint = k,
                None => return false,
            }
        }
        true
    }
}

/// One observation: where, when, which operator, what value.
struct Obs {
    /// The ray's time and the (centre) cell's position.
    t: f64,
    x: f64,
    y: f64,
    /// The ray's azimuth (rad, earth).
    azimuth: f64,
    /// Whether a tilt return (the slope along the ray) or an elevation.
    tilt: bool,
    /// The value; for a censored (dark) cell the bound it is below.
    value: f64,
    censored: bool,
    /// Which cells the value is of.
    cells: Cells,
}

/// The cells of an observation.
#[derive(Clone, Copy)]
enum Cells {
    /// One cell, with the coefficient of `η` itself in its operator: 1 for an elevation; for a
    /// tilt return `−cos²ε / r` (module doc, step 1).
    One(f64),
    /// The triangular average along ray `ray` of sweep `sweep` around cell `centre`
    /// ([`RadarInversionConfig::ray_average_m`]) of its returned (lit) cells.
    Average {
        sweep: usize,
        ray: usize,
        centre: usize,
    },
}

/// A returned cell through the inversion's operator: its observed value (`η` for an elevation;
/// `(v − sin ε) / cos ε`, the slope along the look direction less `η cos²ε / r`, for a tilt
/// return) and the coefficient of `η` (module doc, step 1).
#[derive(Clone, Copy)]
struct Cell {
    value: f64,
    eta_coef: f64,
}

impl Cell {
    /// Cell `j` of `sweep` returning `v`, with whether it is dark (a tilt return at or below
    /// `dark_below`; its value is then the bound); `None` when unusable (not finite, or beyond
    /// `range_max_m`).
    fn of(
        sweep: &Sweep,
        j: usize,
        v: f64,
        dark_below: f64,
        cfg: &RadarInversionConfig,
    ) -> Option<(Cell, bool)> {
        let r = sweep.range_of(j);
        if !v.is_finite() || r > cfg.range_max_m {
            return None;
        }
        Some(match sweep.kind {
            ReturnKind::Elevation => (
                Cell {
                    value: v,
                    eta_coef: 1.0,
                },
                false,
            ),
            ReturnKind::Tilt => {
                let dark = v <= dark_below;
                let eps = (sweep.height_m / r).atan();
                (
                    Cell {
                        value: (if dark { dark_below } else { v } - eps.sin()) / eps.cos(),
                        eta_coef: -eps.cos().powi(2) / r,
                    },
                    dark,
                )
            }
        })
    }

    /// Cell `j` of `sweep` returning `v`, if it returned and is not dark (a tilt return > 0):
    /// what an along-ray average takes.
    fn lit(sweep: &Sweep, j: usize, v: Option<f64>, cfg: &RadarInversionConfig) -> Option<Cell> {
        Cell::of(sweep, j, v?, 0.0, cfg).and_then(|(c, dark)| (!dark).then_some(c))
    }
}

/// Least share of a full kernel's weight an along-ray average's lit cells must hold.
const MIN_LIT_SHARE: f64 = 0.5;

/// Weight of the `i`-th of the `2 half + 1` cells of the triangular (Fejér) kernel.
fn triangle(i: usize, half: usize) -> f64 {
    1.0 - (i as f64 - half as f64).abs() / (half + 1) as f64
}

/// The lit cells of the along-ray average of `half` cells either side of `centre`, each as
/// (offset from the centre in cells, kernel weight, cell); `lit(j)` is cell `j` when lit.
fn kernel_cells(
    centre: usize,
    half: usize,
    lit: impl Fn(usize) -> Option<Cell>,
) -> impl Iterator<Item = (i64, f64, Cell)> {
    (0..=2 * half).filter_map(move |i| {
        let cell = lit((centre + i).checked_sub(half)?)?;
        Some((i as i64 - half as i64, triangle(i, half), cell))
    })
}

/// Inverts the rays of `sweeps` in `[t_now − window_s, t_now]` to a field whose components
/// lie in a fan around `direction` (rad, earth direction of travel, as
/// [`Component::direction`]). See the module doc for the method.
pub fn invert<S: Borrow<Sweep>>(
    sweeps: &[S],
    direction: f64,
    t_now: f64,
    cfg: &RadarInversionConfig,
) -> Result<RadarReconstruction, RadarInversionError> {
    cfg.validate()?;
    if !(t_now.is_finite() && direction.is_finite()) {
        return Err(RadarInversionError::Input(format!(
            "t_now = {t_now} s and direction = {direction} rad must be finite"
        )));
    }
    // 1. Observations, and the zone's geometry.
    let Window {
        mut obs,
        track,
        t_first,
        t_last,
        r_lo,
        r_hi,
        azimuths,
        anchor,
    } = observations(sweeps, t_now, cfg);
    let unknowns = cfg.unknowns();
    let need = 2 * unknowns;
    let available = obs.len();
    if available < need {
        return Err(RadarInversionError::TooFewSamples {
            got: available,
            need,
            window_s: cfg.window_s,
            t_now,
        });
    }
    // 2. Subsample.
    subsample(&mut obs, cfg);
    let m = obs.len();
    // 3. The grid and the design matrix, transposed (one contiguous column per observation).
    let comps = grid_components(direction, cfg);
    let (ht, mut y) = design(sweeps, &obs, &comps, anchor, t_now, cfg);
    // 4. Normal equations, ridge, Cholesky.
    let coef = solve(&ht, &mut y, &obs, cfg)?;
    let resid = &y - ht.tr_mul(&coef);
    let residual_rms = (resid.norm_squared() / m as f64).sqrt();
    let components = components_of(&coef, &comps, anchor, t_now);
    let (directions, cg_min, cg_max) = zone_waves(&components, cfg);
    let sector = azimuth_span(&azimuths);
    Ok(RadarReconstruction {
        field: WaveField {
            depth: cfg.depth,
            components,
        },
        zone: RadarZone {
            t_start: t_first,
            t_end: t_last,
            range_min: r_lo,
            range_max: r_hi,
            track,
            sector,
            directions,
            cg_min: if cg_min.is_finite() { cg_min } else { 0.0 },
            cg_max,
        },
        residual_rms,
        samples_used: m,
        samples_available: available,
    })
}

/// What the window's rays observe ([`observations`]): the observations, and the zone's
/// geometry (the antenna's track, the window's time span, the observed ranges, the rays'
/// azimuths, the antenna's latest position as the phase anchor).
struct Window {
    obs: Vec<Obs>,
    track: Vec<[f64; 3]>,
    t_first: f64,
    t_last: f64,
    r_lo: f64,
    r_hi: f64,
    azimuths: Vec<f64>,
    anchor: [f64; 2],
}

/// Step 1: every lit cell (or range average) of the rays in `[t_now − window_s, t_now]`.
fn observations<S: Borrow<Sweep>>(sweeps: &[S], t_now: f64, cfg: &RadarInversionConfig) -> Window {
    let t_lo = t_now - cfg.window_s;
    let mut obs = Vec::new();
    let mut track = Vec::new();
    let (mut t_first, mut t_last) = (f64::INFINITY, f64::NEG_INFINITY);
    let (mut r_lo, mut r_hi) = (f64::INFINITY, 0.0_f64);
    let mut azimuths = Vec::new();
    let mut anchor = [0.0, 0.0];
    let mut cells: Vec<Option<Cell>> = Vec::new();
    for (si, sweep) in sweeps.iter().enumerate() {
        let sweep: &Sweep = sweep.borrow();
        let dark_below = censoring_threshold(sweep, cfg);
        let half = cfg.average_half_cells(sweep.range_cell_m);
        let mut first_in = true;
        for (ri, ray) in sweep.rays.iter().enumerate() {
            if !(ray.t >= t_lo && ray.t <= t_now) {
                continue;
            }
            if first_in {
                track.push([ray.t, ray.antenna[0], ray.antenna[1]]);
                first_in = false;
            }
            if ray.t > t_last {
                anchor = ray.antenna;
            }
            t_first = t_first.min(ray.t);
            t_last = t_last.max(ray.t);
            azimuths.push(ray.azimuth);
            let (sa, ca) = ray.azimuth.sin_cos();
            let n = ray.values.len();
            if n > 0 {
                r_lo = r_lo.min(sweep.range_of(0) - 0.5 * sweep.range_cell_m);
                let outer = sweep.range_of(n - 1) + 0.5 * sweep.range_cell_m;
                r_hi = r_hi.max(outer.min(cfg.range_max_m));
            }
            let tilt = sweep.kind == ReturnKind::Tilt;
            // The observation of cell j (an average's centre).
            let obs_at = |j: usize, value: f64, censored: bool, cells: Cells| {
                let r = sweep.range_of(j);
                Obs {
                    t: ray.t,
                    x: ray.antenna[0] + r * ca,
                    y: ray.antenna[1] + r * sa,
                    azimuth: ray.azimuth,
                    tilt,
                    value,
                    censored,
                    cells,
                }
            };
            if half == 0 {
                for (j, v) in ray.values.iter().enumerate() {
                    let Some(v) = *v else { continue };
                    let Some((cell, censored)) = Cell::of(sweep, j, v, dark_below, cfg) else {
                        continue;
                    };
                    if censored && cfg.censored_iterations == 0 {
                        continue;
                    }
                    obs.push(obs_at(j, cell.value, censored, Cells::One(cell.eta_coef)));
                }
                continue;
            }
            cells.clear();
            cells.extend(
                ray.values
                    .iter()
                    .enumerate()
                    .map(|(j, v)| Cell::lit(sweep, j, *v, cfg)),
            );
            let full: f64 = (0..=2 * half).map(|i| triangle(i, half)).sum();
            for c in 0..n {
                let (w_sum, v_sum) = kernel_cells(c, half, |j| cells.get(j).copied().flatten())
                    .fold((0.0, 0.0), |(w, v), (_, wt, cell)| {
                        (w + wt, v + wt * cell.value)
                    });
                if w_sum < MIN_LIT_SHARE * full {
                    continue;
                }
                let average = Cells::Average {
                    sweep: si,
                    ray: ri,
                    centre: c,
                };
                obs.push(obs_at(c, v_sum / w_sum, false, average));
            }
        }
    }
    Window {
        obs,
        track,
        t_first,
        t_last,
        r_lo,
        r_hi,
        azimuths,
        anchor,
    }
}

/// Step 2: at most `max_samples` observations, a uniform sample without replacement (seeded).
fn subsample(obs: &mut Vec<Obs>, cfg: &RadarInversionConfig) {
    let available = obs.len();
    if available > cfg.max_samples {
        let mut rng = ChaCha20Rng::seed_from_u64(cfg.seed);
        // Partial Fisher–Yates: the first max_samples are a uniform sample without replacement.
        for i in 0..cfg.max_samples {
            let j = rng.random_range(i..available);
            obs.swap(i, j);
        }
        obs.truncate(cfg.max_samples);
    }
}

/// The unknowns' grid: `(ω, k, cos θ, sin θ)` per component, `omega_count` frequencies times
/// `direction_count` directions around `direction`.
fn grid_components(direction: f64, cfg: &RadarInversionConfig) -> Vec<(f64, f64, f64, f64)> {
    let (omegas, thetas) = cfg.grid(direction);
    omegas
        .iter()
        .flat_map(|&w| {
            let k = dispersion::wavenumber(w, cfg.depth);
            thetas.iter().map(move |&th| {
                let (s, c) = th.sin_cos();
                (w, k, c, s)
            })
        })
        .collect()
}

/// Step 3: the design matrix, transposed (`unknowns × m`, one contiguous column per
/// observation: the cos and sin coefficients of each component), and the observed values.
fn design<S: Borrow<Sweep>>(
    sweeps: &[S],
    obs: &[Obs],
    comps: &[(f64, f64, f64, f64)],
    anchor: [f64; 2],
    t_now: f64,
    cfg: &RadarInversionConfig,
) -> (DMatrix<f64>, DVector<f64>) {
    let (unknowns, m) = (2 * comps.len(), obs.len());
    let mut ht = DMatrix::<f64>::zeros(unknowns, m);
    let mut y = DVector::<f64>::zeros(m);
    // An average's lit cells: (offset from the centre in cells, normalised weight, η coefficient).
    let mut kernel: Vec<(i64, f64, f64)> = Vec::new();
    for (i, o) in obs.iter().enumerate() {
        y[i] = o.value;
        let (dx, dy, tau) = (o.x - anchor[0], o.y - anchor[1], o.t - t_now);
        let (sa, ca) = o.azimuth.sin_cos();
        kernel.clear();
        let cell_m = match o.cells {
            Cells::One(eta_coef) => {
                kernel.push((0, 1.0, eta_coef));
                0.0
            }
            Cells::Average { sweep, ray, centre } => {
                let sweep: &Sweep = sweeps[sweep].borrow();
                let half = cfg.average_half_cells(sweep.range_cell_m);
                let values = &sweep.rays[ray].values;
                let lit = |j: usize| Cell::lit(sweep, j, values.get(j).copied().flatten(), cfg);
                kernel.extend(kernel_cells(centre, half, lit).map(|(d, w, c)| (d, w, c.eta_coef)));
                let w_sum: f64 = kernel.iter().map(|c| c.1).sum();
                kernel.iter_mut().for_each(|c| c.1 /= w_sum);
                sweep.range_cell_m
            }
        };
        let (d_first, d_last) = (
            kernel.first().map_or(0, |c| c.0),
            kernel.last().map_or(0, |c| c.0),
        );
        let mut col = ht.column_mut(i);
        for (n, &(w, k, c, s)) in comps.iter().enumerate() {
            // ψ at the centre; along the ray ψ falls by k_r per metre.
            let (sp, cp) = (w * tau - k * (dx * c + dy * s)).sin_cos();
            let k_r = k * (c * ca + s * sa);
            let (s1, s2) = if d_first == 0 && d_last == 0 {
                let (_, wt, e) = kernel[0];
                ((wt * cp, wt * sp), (wt * e * cp, wt * e * sp))
            } else {
                let (qs, qc) = (-k_r * cell_m).sin_cos();
                let (zs, zc) = (-k_r * cell_m * d_first as f64).sin_cos();
                let (mut zr, mut zi) = (cp * zc - sp * zs, cp * zs + sp * zc);
                let (mut s1, mut s2) = ((0.0, 0.0), (0.0, 0.0));
                let mut d = d_first;
                for &(dj, wt, e) in &kernel {
                    while d < dj {
                        (zr, zi) = (zr * qc - zi * qs, zr * qs + zi * qc);
                        d += 1;
                    }
                    s1 = (s1.0 + wt * zr, s1.1 + wt * zi);
                    s2 = (s2.0 + wt * e * zr, s2.1 + wt * e * zi);
                }
                (s1, s2)
            };
            // The slope along the ray of a cos ψ + b sin ψ is k_r (a sin ψ − b cos ψ).
            let kappa = if o.tilt { k_r } else { 0.0 };
            col[2 * n] = kappa * s1.1 + s2.0;
            col[2 * n + 1] = -kappa * s1.0 + s2.1;
        }
    }
    (ht, y)
}

/// Step 4: the ridge-regularised normal equations solved by Cholesky, then the censored
/// (dark) cells' iterations, which move `y`'s censored values to their expectations.
fn solve(
    ht: &DMatrix<f64>,
    y: &mut DVector<f64>,
    obs: &[Obs],
    cfg: &RadarInversionConfig,
) -> Result<DVector<f64>, RadarInversionError> {
    let unknowns = ht.nrows();
    let mut normal = ht * ht.transpose();
    let rhs = ht * &*y;
    let mean_diag = normal.diagonal().sum() / unknowns as f64;
    if !(mean_diag.is_finite() && mean_diag > 0.0) {
        return Err(RadarInversionError::Singular(format!(
            "no usable observation (mean diagonal {mean_diag})"
        )));
    }
    // The ridge is relative to each unknown's own diagonal (Tikhonov on the Jacobi-scaled
    // system), plus a floor relative to the mean: with the slope operator a long wave's column
    // is `k` times smaller than a short one's, and a ridge relative to the mean alone would
    // damp exactly the long waves that carry most of the elevation.
    for a in 0..unknowns {
        let d = normal[(a, a)];
        normal[(a, a)] += cfg.regularisation * d + 1e-12 * mean_diag;
    }
    let chol = normal
        .cholesky()
        .ok_or_else(|| RadarInversionError::Singular(format!("{unknowns} unknowns")))?;
    let mut coef = chol.solve(&rhs);
    if obs.iter().any(|o| o.censored) {
        for _ in 0..cfg.censored_iterations {
            coef = censored_step(obs, ht, y, &coef, &chol);
        }
    }
    Ok(coef)
}

/// The fitted coefficients as the field's components: `η = A cos ψ + B sin ψ = amp cos(ψ −
/// β)`, `β = atan2(B, A)`; `ψ_rel = ψ_abs − ω t_now + k (x_a cos θ + y_a sin θ)` with `ψ_abs =
/// ω t − k (x cos θ + y sin θ)`. Components of no amplitude are left out.
fn components_of(
    coef: &DVector<f64>,
    comps: &[(f64, f64, f64, f64)],
    anchor: [f64; 2],
    t_now: f64,
) -> Vec<Component> {
    let mut components = Vec::with_capacity(comps.len());
    for (n, &(w, k, c, s)) in comps.iter().enumerate() {
        let (a, b) = (coef[2 * n], coef[2 * n + 1]);
        let amplitude = a.hypot(b);
        if !(amplitude.is_finite() && amplitude > 0.0) {
            continue;
        }
        let phase = -b.atan2(a) - w * t_now + k * (anchor[0] * c + anchor[1] * s);
        components.push(Component {
            amplitude,
            omega: w,
            k,
            direction: s.atan2(c),
            phase: heading::wrap_pi(phase),
        });
    }
    components
}

/// The zone's waves: the strongest components until they hold `zone_energy` of the fitted
/// variance, as their directions and the range of their group velocities.
fn zone_waves(components: &[Component], cfg: &RadarInversionConfig) -> (Vec<f64>, f64, f64) {
    let mut order: Vec<usize> = (0..components.len()).collect();
    order.sort_by(|&a, &b| components[b].amplitude.total_cmp(&components[a].amplitude));
    let total: f64 = components.iter().map(|c| c.amplitude * c.amplitude).sum();
    let (mut acc, mut cg_min, mut cg_max) = (0.0, f64::INFINITY, 0.0_f64);
    let mut directions: Vec<f64> = Vec::new();
    for &i in &order {
        if acc >= cfg.zone_energy * total {
            break;
        }
        let c = &components[i];
        acc += c.amplitude * c.amplitude;
        let cg = group_velocity(c.omega, cfg.depth);
        cg_min = cg_min.min(cg);
        cg_max = cg_max.max(cg);
        if !directions.iter().any(|&d| (d - c.direction).abs() < 1e-9) {
            directions.push(c.direction);
        }
    }
    (directions, cg_min, cg_max)
}

/// The return at or below which a tilt cell counts as dark: 0 without the censored fit; with
/// it, twice the noise's standard deviation, estimated from the sweep's negative returns (only
/// noise makes a return negative: the radar's `max(0, ·)` plus noise, so those cells are a
/// half-normal sample). Cells between 0 and the threshold are mostly noise on a dark cell.
fn censoring_threshold(sweep: &Sweep, cfg: &RadarInversionConfig) -> f64 {
    if cfg.censored_iterations == 0 || sweep.kind != ReturnKind::Tilt {
        return 0.0;
    }
    let (mut ss, mut n) = (0.0, 0usize);
    for v in sweep.rays.iter().flat_map(|r| r.values.iter().flatten()) {
        if v.is_finite() && *v < 0.0 {
            ss += v * v;
            n += 1;
        }
    }
    if n == 0 {
        0.0
    } else {
        2.0 * (ss / n as f64).sqrt()
    }
}

/// One EM step of the censored fit: the lit cells' residual `σ`; each censored cell's value
/// imputed as `E[y | y ≤ c] = μ − σ φ(a)/Φ(a)`, `a = (c − μ)/σ`, with `μ` the current fit and
/// `c` its bound (kept in `Obs::value`); the right-hand side solved again with the factor.
fn censored_step(
    obs: &[Obs],
    ht: &DMatrix<f64>,
    y: &mut DVector<f64>,
    coef: &DVector<f64>,
    chol: &nalgebra::Cholesky<f64, nalgebra::Dyn>,
) -> DVector<f64> {
    let fit = ht.tr_mul(coef);
    let (mut ss, mut lit) = (0.0, 0usize);
    for (i, o) in obs.iter().enumerate() {
        if !o.censored {
            ss += (y[i] - fit[i]).powi(2);
            lit += 1;
        }
    }
    let sigma = if lit > 0 {
        (ss / lit as f64).sqrt()
    } else {
        0.0
    };
    for (i, o) in obs.iter().enumerate() {
        if o.censored {
            let (mu, c) = (fit[i], o.value);
            y[i] = if sigma > 0.0 {
                let a = (c - mu) / sigma;
                (mu - sigma * inverse_mills(a)).min(c)
            } else {
                mu.min(c)
            };
        }
    }
    chol.solve(&(ht * &*y))
}

#[cfg(any(test, feature = "fixtures"))]
pub mod fixtures;
#[cfg(test)]
mod tests;
