//! Response amplitude operators measured on the simulator in regular waves, and their
//! comparison with a BEM database ([`super::bem`]).
//!
//! A run is one regular wave of amplitude `a` at frequency `ω` from one heading, the ship at
//! one speed on autopilot. After a pre-roll long enough for the transients to die out (the
//! roll's decay time at resonance is about 33 s), each DoF is fitted by least squares over a
//! whole number of encounter periods with
//!
//! ```text
//! x(t) ≈ c0 + c1 τ + c2 τ² + c cos χ(t) + s sin χ(t)
//! ```
//!
//! where `χ(t) = ω t − k·x̄(t) + φ` is the phase of the wave at the CG's *mean* track `x̄(t)`
//! (a quadratic fit of the CG's path: the steady speed and any slow drift), so that the
//! elevation there is exactly `a cos χ`. The RAO is `hypot(c, s)/a` and its phase the lead
//! `atan2(−s, c)`, the conventions of `docs/simulator/bem/README.md`. Surge and sway are the
//! CG's excursions along and across the mean heading; the polynomial takes up the drift.

use std::f64::consts::TAU;

use super::bem::{BemDatabase, Phasor};
use super::scenario::{KNOT, RegularWave, Scenario, ScenarioError};
use super::sim::{Control, Offsets, RunSpec, Sample, SimError, Simulator};

/// Encounter frequencies below this (rad/s) are not measured: the ship surfs, no steady
/// state fits in a run of reasonable length.
pub const MIN_ENCOUNTER: f64 = 0.1;

/// How one RAO run is timed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Timing {
    /// Integration step and output interval (s).
    pub step: f64,
    pub output_dt: f64,
    /// Pre-roll before the fit window (s) and the wave ramp inside it (s).
    pub preroll: f64,
    pub ramp: f64,
    /// Fit window: at least this many encounter periods and this many seconds.
    pub periods: f64,
    pub min_window: f64,
    /// At zero speed, a soft mooring in surge, sway and yaw of this natural period (s) and
    /// fraction of critical damping holds the ship's position and heading (the rudder has no
    /// flow); the mooring's damping force is `2 ζ ω_m / ω` of the inertia force at wave
    /// frequency ω: 4 % at 0.3 rad/s with the defaults.
    pub mooring_period: f64,
    pub mooring_zeta: f64,
}

impl Default for Timing {
    fn default() -> Self {
        Self {
            step: 0.05,
            output_dt: 0.1,
            preroll: 240.0,
            ramp: 40.0,
            periods: 8.0,
            min_window: 120.0,
            mooring_period: 200.0,
            mooring_zeta: 0.2,
        }
    }
}

/// One measured point: every DoF's amplitude and phase per metre of wave amplitude.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct RaoPoint {
    /// Wave frequency (rad/s), heading (degrees, 0 head seas), ship speed (kn).
    pub omega: f64,
    pub heading_deg: f64,
    pub speed_kn: f64,
    /// Encounter frequency (rad/s) from the mean track: `ω − k U cos(heading)` for a ship on
    /// course.
    pub omega_e: f64,
    /// Amplitude per metre of wave amplitude: m/m for surge, sway, heave; rad/m for roll,
    /// pitch, yaw.
    pub amplitude: [f64; 6],
    /// Lead over the wave elevation at the CG (degrees, (−180, 180]).
    pub phase_deg: [f64; 6],
    /// RMS of what the fit leaves over the RMS of the fitted harmonic (0 for a pure sinusoid:
    /// higher harmonics, an unsteady response).
    pub residual: [f64; 6],
    /// Mean heading change over the fit window (degrees): how well the autopilot holds the
    /// relative heading (at zero speed the rudder has no flow).
    pub heading_drift_deg: f64,
}

/// The wave amplitude (m) of the runs; small enough for the response to be linear (the
/// quadratic roll damping adds about 8 % to the linear one at resonance at 0.25 m).
pub const DEFAULT_AMPLITUDE: f64 = 0.25;

/// Measures one point: `sim` must have been built for `speed` (m/s; its propellers are tuned
/// to it).
pub fn measure(
    sim: &Simulator,
    speed: f64,
    wave: RegularWave,
    timing: &Timing,
) -> Result<Option<RaoPoint>, SimError> {
    let field = wave.field(0.0);
    let c = field.components[0];
    // The planned encounter frequency sizes the window; the fit uses the measured track.
    let planned = wave.omega_rad_s - c.k * speed * (c.direction.cos());
    if planned.abs() < MIN_ENCOUNTER {
        return Ok(None);
    }
    let window = (timing.periods * TAU / planned.abs()).max(timing.min_window);
    let duration = (window / timing.output_dt).ceil() * timing.output_dt;
    let spec = RunSpec {
        field: field.clone(),
        speed,
        duration,
        output_dt: timing.output_dt,
        step: timing.step,
        preroll: timing.preroll,
        ramp: timing.ramp,
        control: Control::Autopilot {
            heading: 0.0,
            change: None,
        },
        offsets: Offsets::default(),
        mooring: (speed == 0.0)
            .then(|| sim.soft_mooring(timing.mooring_period, timing.mooring_zeta)),
    };
    let run = sim.run(&spec)?;
    Ok(Some(fit(&run.samples, &run.field, wave, speed)))
}

/// Least squares of one record on the basis of the module's doc; returns (c, s) and the
/// residual ratio.
fn harmonic(tau: &[f64], cos: &[f64], sin: &[f64], x: &[f64]) -> (f64, f64, f64) {
    use nalgebra::{SMatrix, SVector};
    let mut g = SMatrix::<f64, 5, 5>::zeros();
    let mut b = SVector::<f64, 5>::zeros();
    let row = |i: usize| SVector::<f64, 5>::from([1.0, tau[i], tau[i] * tau[i], cos[i], sin[i]]);
    for (i, xi) in x.iter().enumerate() {
        let r = row(i);
        g += r * r.transpose();
        b += r * *xi;
    }
    let Some(chol) = g.cholesky() else {
        return (f64::NAN, f64::NAN, f64::NAN);
    };
    let p = chol.solve(&b);
    let (mut res, mut sig) = (0.0, 0.0);
    for i in 0..x.len() {
        let h = p[3] * cos[i] + p[4] * sin[i];
        let e = x[i] - row(i).dot(&p);
        res += e * e;
        sig += h * h;
    }
    let ratio = if sig > 0.0 {
        (res / sig).sqrt()
    } else {
        f64::NAN
    };
    (p[3], p[4], ratio)
}

/// Fits a run's samples (see the module doc).
fn fit(
    samples: &[Sample],
    field: &crate::waves::WaveField,
    wave: RegularWave,
    speed: f64,
) -> RaoPoint {
    let c = field.components[0];
    let n = samples.len();
    let (t0, t1) = (samples[0].t, samples[n - 1].t);
    let half = 0.5 * (t1 - t0).max(1e-9);
    let tau: Vec<f64> = samples.iter().map(|s| (s.t - t0) / half - 1.0).collect();
    // The mean track: a quadratic in τ through the CG's path.
    let poly = |v: &dyn Fn(&Sample) -> f64| -> [f64; 3] {
        use nalgebra::{SMatrix, SVector};
        let mut g = SMatrix::<f64, 3, 3>::zeros();
        let mut b = SVector::<f64, 3>::zeros();
        for (s, t) in samples.iter().zip(&tau) {
            let r = SVector::<f64, 3>::from([1.0, *t, t * t]);
            g += r * r.transpose();
            b += r * v(s);
        }
        g.cholesky()
            .map(|ch| {
                let p = ch.solve(&b);
                [p[0], p[1], p[2]]
            })
            .unwrap_or([0.0; 3])
    };
    let px = poly(&|s| s.x);
    let py = poly(&|s| s.y);
    let at = |p: &[f64; 3], t: f64| p[0] + p[1] * t + p[2] * t * t;
    let (dir_s, dir_c) = c.direction.sin_cos();
    let chi: Vec<f64> = samples
        .iter()
        .zip(&tau)
        .map(|(s, t)| c.omega * s.t - c.k * (at(&px, *t) * dir_c + at(&py, *t) * dir_s) + c.phase)
        .collect();
    let cos: Vec<f64> = chi.iter().map(|x| x.cos()).collect();
    let sin: Vec<f64> = chi.iter().map(|x| x.sin()).collect();
    // Encounter frequency: the mean rate of χ.
    let omega_e = (chi[n - 1] - chi[0]) / (t1 - t0).max(1e-9);
    let yaw0 = samples.iter().map(|s| s.yaw).sum::<f64>() / n as f64;
    let (hs, hc) = yaw0.sin_cos();
    let surge: Vec<f64> = samples.iter().map(|s| s.x * hc + s.y * hs).collect();
    let sway: Vec<f64> = samples.iter().map(|s| -s.x * hs + s.y * hc).collect();
    let series: [Vec<f64>; 6] = [
        surge,
        sway,
        samples.iter().map(|s| s.z).collect(),
        samples.iter().map(|s| s.roll).collect(),
        samples.iter().map(|s| s.pitch).collect(),
        samples.iter().map(|s| s.yaw).collect(),
    ];
    let mut amplitude = [0.0; 6];
    let mut phase_deg = [0.0; 6];
    let mut residual = [0.0; 6];
    for (d, x) in series.iter().enumerate() {
        let (cc, ss, r) = harmonic(&tau, &cos, &sin, x);
        let p = Phasor { re: cc, im: -ss };
        amplitude[d] = p.norm() / wave.amplitude_m;
        phase_deg[d] = p.arg().to_degrees();
        residual[d] = r;
    }
    RaoPoint {
        omega: wave.omega_rad_s,
        heading_deg: wave.heading_deg,
        speed_kn: speed / KNOT,
        omega_e,
        amplitude,
        phase_deg,
        residual,
        heading_drift_deg: (samples[n - 1].yaw - samples[0].yaw).to_degrees(),
    }
}

/// Runs every point of `grid` on `base`'s ship (its scenario's timing and sea are not used),
/// in parallel; `done` is called after each run (progress). Points below
/// [`MIN_ENCOUNTER`] are left out.
pub fn sweep(
    base: &Scenario,
    grid: &Grid,
    timing: &Timing,
    done: &(dyn Fn() + Sync),
) -> Result<Vec<RaoPoint>, ScenarioError> {
    use rayon::prelude::*;
    let mut out = Vec::new();
    for &kn in &grid.speeds_kn {
        let sc = base.at_speed(kn)?;
        let jobs: Vec<(f64, f64)> = grid
            .omegas
            .iter()
            .flat_map(|&w| grid.headings_deg.iter().map(move |&h| (w, h)))
            .collect();
        let points: Vec<Result<Option<RaoPoint>, ScenarioError>> = jobs
            .par_iter()
            .map(|&(omega, heading)| {
                let wave = RegularWave {
                    amplitude_m: grid.amplitude,
                    omega_rad_s: omega,
                    heading_deg: heading,
                    phase_deg: 0.0,
                };
                let r = measure(&sc.simulator, kn * KNOT, wave, timing).map_err(|source| {
                    ScenarioError::Sim {
                        path: format!(
                            "{} (regular wave {omega} rad/s from {heading}° at {kn} kn)",
                            sc.origin.display()
                        )
                        .into(),
                        source,
                    }
                });
                done();
                r
            })
            .collect();
        for p in points {
            out.extend(p?);
        }
    }
    Ok(out)
}

/// The Froude–Krylov and hydrostatic force of a regular wave on the *captive* ship (held at
/// its calm-water equilibrium), per metre of wave amplitude: the first harmonic of the
/// simulator's pressure integration over one period, less its calm-water value, with the
/// lead over the elevation at the CG. Compared with the BEM's Froude–Krylov force it checks
/// the strips' wave pressure apart from any dynamics.
pub fn captive_froude_krylov(sim: &Simulator, wave: RegularWave) -> [Phasor; 6] {
    use super::forces::Kinematics;
    use super::sea::StripWave;
    let field = wave.field(0.0);
    let c = field.components[0];
    let model = sim.model();
    let sea = model.sea(&field);
    let eq = sim.equilibrium();
    let mut scratch = vec![StripWave::default(); model.strips()];
    let at = |t: f64, ramp: f64, scratch: &mut [StripWave]| {
        let k = Kinematics {
            t,
            pos: [0.0, 0.0, eq.z_cg],
            euler: [0.0, eq.pitch, 0.0],
            vel: [0.0; 3],
            rate: [0.0; 3],
            rudder: 0.0,
            ramp,
        };
        model.pressure(&sea, &k, scratch).0
    };
    let calm = at(0.0, 0.0, &mut scratch);
    let n = 64;
    let mut acc = [Phasor::default(); 6];
    for i in 0..n {
        let chi = TAU * i as f64 / n as f64;
        let t = (chi - c.phase) / c.omega;
        let w = at(t, 1.0, &mut scratch);
        let (s, co) = chi.sin_cos();
        for d in 0..6 {
            // x = A cos(χ + p) = Re(A e^{ip} e^{iχ}): A e^{ip} = (2/n) Σ x e^{−iχ}.
            acc[d].re += 2.0 / n as f64 * (w[d] - calm[d]) * co;
            acc[d].im -= 2.0 / n as f64 * (w[d] - calm[d]) * s;
        }
    }
    acc.map(|p| Phasor {
        re: p.re / wave.amplitude_m,
        im: p.im / wave.amplitude_m,
    })
}

/// The captive Froude–Krylov force beside the BEM's at one frequency and heading.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct FkPoint {
    pub omega: f64,
    pub heading_deg: f64,
    /// Amplitude per metre of wave amplitude (N/m, N·m/m), simulator and BEM, per DoF.
    pub simulator: [f64; 6],
    pub bem: [f64; 6],
}

/// [`captive_froude_krylov`] at every `omegas` × `headings` on the database's grid.
pub fn froude_krylov_table(
    sim: &Simulator,
    db: &BemDatabase,
    omegas: &[f64],
    headings: &[f64],
) -> Vec<FkPoint> {
    let mut out = Vec::new();
    for &h in headings {
        let Some(hi) = db.heading_index(h) else {
            continue;
        };
        for &w in omegas {
            let Some(wi) = db.omegas.iter().position(|x| (x - w).abs() < 1e-9) else {
                continue;
            };
            let wave = RegularWave {
                amplitude_m: 0.01,
                omega_rad_s: w,
                heading_deg: h,
                phase_deg: 0.0,
            };
            let f = captive_froude_krylov(sim, wave);
            out.push(FkPoint {
                omega: w,
                heading_deg: h,
                simulator: f.map(|p| p.norm()),
                bem: db.froude_krylov[wi][hi].map(|p| p.norm()),
            });
        }
    }
    out
}

/// A sweep's grid.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    pub omegas: Vec<f64>,
    pub headings_deg: Vec<f64>,
    pub speeds_kn: Vec<f64>,
    pub amplitude: f64,
}

/// The issue's default grid: 0.2–1.6 rad/s in steps of 0.1, 0–180° in steps of 45°, 0, 10
/// and 20 kn, plus 0.50–0.60 rad/s in steps of 0.01 through the roll resonance.
pub fn default_grid() -> Grid {
    let mut omegas: Vec<f64> = (2..=16).map(|i| i as f64 / 10.0).collect();
    omegas.extend((51..=59).map(|i| i as f64 / 100.0));
    omegas.sort_by(f64::total_cmp);
    Grid {
        omegas,
        headings_deg: vec![0.0, 45.0, 90.0, 135.0, 180.0],
        speeds_kn: vec![0.0, 10.0, 20.0],
        amplitude: DEFAULT_AMPLITUDE,
    }
}

/// One DoF's agreement at one point.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Agreement {
    pub omega: f64,
    pub heading_deg: f64,
    pub dof: usize,
    pub simulator: f64,
    pub bem: f64,
    /// (simulator − BEM) / max(BEM, floor): the relative error with the floor of
    /// [`compare`] under small responses.
    pub relative: f64,
    /// Simulator phase minus BEM phase (degrees, wrapped into (−180, 180]); `None` where the
    /// BEM response is below the floor (a phase there means nothing).
    pub phase_deg: Option<f64>,
}

/// Compares zero-speed points with the database: for each point on the database's heading
/// grid and frequency range, and each DoF in `dofs`. The relative error is taken against
/// `max(|BEM|, floor · the DoF's largest BEM amplitude at that heading over the points)`.
pub fn compare(
    points: &[RaoPoint],
    db: &BemDatabase,
    dofs: &[usize],
    floor: f64,
) -> Vec<Agreement> {
    let zero: Vec<&RaoPoint> = points.iter().filter(|p| p.speed_kn == 0.0).collect();
    let mut out = Vec::new();
    for &d in dofs {
        for p in &zero {
            let Some(bem) = db.rao(p.omega, p.heading_deg) else {
                continue;
            };
            let largest = zero
                .iter()
                .filter(|q| q.heading_deg == p.heading_deg)
                .filter_map(|q| db.rao(q.omega, q.heading_deg))
                .map(|r| r[d].norm())
                .fold(0.0, f64::max);
            let reference = bem[d].norm().max(floor * largest);
            let relative = if reference > 0.0 {
                (p.amplitude[d] - bem[d].norm()) / reference
            } else {
                0.0
            };
            let phase = (bem[d].norm() >= floor * largest && largest > 0.0).then(|| {
                crate::waves::heading::wrap_pi(
                    (p.phase_deg[d] - bem[d].arg().to_degrees()).to_radians(),
                )
                .to_degrees()
            });
            out.push(Agreement {
                omega: p.omega,
                heading_deg: p.heading_deg,
                dof: d,
                simulator: p.amplitude[d],
                bem: bem[d].norm(),
                relative,
                phase_deg: phase,
            });
        }
    }
    out
}

/// The frequency of the largest value of `y(x)` from a parabola through the highest sample
/// and its neighbours (on a fine grid, the peak to a fraction of the spacing).
pub fn peak_frequency(x: &[f64], y: &[f64]) -> Option<f64> {
    let i = (0..y.len())
        .filter(|&i| y[i].is_finite())
        .max_by(|&a, &b| y[a].total_cmp(&y[b]))?;
    if i == 0 || i + 1 >= y.len() {
        return Some(x[i]);
    }
    let (x0, x1, x2) = (x[i - 1], x[i], x[i + 1]);
    let (y0, y1, y2) = (y[i - 1], y[i], y[i + 1]);
    let d = (x0 - x1) * (x0 - x2) * (x1 - x2);
    let a = (x2 * (y1 - y0) + x1 * (y0 - y2) + x0 * (y2 - y1)) / d;
    let b = (x2 * x2 * (y0 - y1) + x1 * x1 * (y2 - y0) + x0 * x0 * (y1 - y2)) / d;
    if a >= 0.0 {
        return Some(x1);
    }
    Some((-b / (2.0 * a)).clamp(x0, x2))
}

/// The issue's frequency range for the heave, pitch and roll targets (rad/s).
pub const TARGET_BAND: (f64, f64) = (0.3, 1.4);
/// What counts as the roll resonance for the "outside resonance" target (rad/s).
pub const ROLL_RESONANCE: (f64, f64) = (0.45, 0.65);
/// The floor of the relative errors: a fraction of the DoF's largest BEM response at the
/// heading (a 10 % error of a response a hundredth of the peak is no error a ship feels).
pub const FLOOR: f64 = 0.1;

/// One target checked at one heading: the worst point in the band.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Check {
    pub dof: &'static str,
    pub heading_deg: f64,
    /// Worst |relative amplitude error| and where (rad/s).
    pub worst_amplitude: f64,
    pub at_omega: f64,
    /// Worst |phase difference| (degrees) where the response is above the floor, and where.
    pub worst_phase_deg: Option<f64>,
    pub phase_at_omega: Option<f64>,
    /// The tolerances and whether both hold.
    pub amplitude_tolerance: f64,
    pub phase_tolerance_deg: Option<f64>,
    pub pass: bool,
}

/// The RAO sweep, its comparison with the BEM database and the issue's targets.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Report {
    pub bem: String,
    pub amplitude_m: f64,
    pub floor: f64,
    pub checks: Vec<Check>,
    /// Roll peak in beam seas at zero speed (rad/s): simulator, BEM, relative difference.
    pub roll_peak: Option<[f64; 3]>,
    /// Every zero-speed comparison (in the Markdown; the JSON has the points).
    #[serde(skip)]
    pub zero_speed: Vec<Agreement>,
    /// The captive Froude–Krylov force against the BEM's.
    pub froude_krylov: Vec<FkPoint>,
    pub points: Vec<RaoPoint>,
}

fn check(
    agreements: &[Agreement],
    dof: usize,
    heading: f64,
    keep: impl Fn(f64) -> bool,
    amplitude_tolerance: f64,
    phase_tolerance_deg: Option<f64>,
) -> Option<Check> {
    let here: Vec<&Agreement> = agreements
        .iter()
        .filter(|a| a.dof == dof && a.heading_deg == heading && keep(a.omega))
        .collect();
    let worst = here
        .iter()
        .max_by(|a, b| a.relative.abs().total_cmp(&b.relative.abs()))?;
    let worst_phase = here
        .iter()
        .filter_map(|a| a.phase_deg.map(|p| (p.abs(), a.omega)))
        .max_by(|a, b| a.0.total_cmp(&b.0));
    let pass = worst.relative.abs() <= amplitude_tolerance
        && phase_tolerance_deg.is_none_or(|t| worst_phase.is_none_or(|p| p.0 <= t));
    Some(Check {
        dof: super::bem::DOFS[dof],
        heading_deg: heading,
        worst_amplitude: worst.relative.abs(),
        at_omega: worst.omega,
        worst_phase_deg: phase_tolerance_deg.and(worst_phase.map(|p| p.0)),
        phase_at_omega: phase_tolerance_deg.and(worst_phase.map(|p| p.1)),
        amplitude_tolerance,
        phase_tolerance_deg,
        pass,
    })
}

impl Report {
    /// Compares `points` with `db` and checks the issue's targets at head (0°), bow and
    /// stern quartering (45°, 135°) and beam (90°) seas, where the grid has them.
    pub fn new(
        points: &[RaoPoint],
        db: &BemDatabase,
        grid: &Grid,
        froude_krylov: Vec<FkPoint>,
    ) -> Self {
        let zero_speed = compare(points, db, &[0, 1, 2, 3, 4, 5], FLOOR);
        let band = |w: f64| (TARGET_BAND.0 - 1e-9..=TARGET_BAND.1 + 1e-9).contains(&w);
        let mut checks = Vec::new();
        for h in [0.0, 45.0, 90.0, 135.0] {
            if !grid.headings_deg.contains(&h) {
                continue;
            }
            for dof in [2, 4] {
                checks.extend(check(&zero_speed, dof, h, band, 0.10, Some(15.0)));
            }
            if h != 0.0 {
                let outside =
                    |w: f64| band(w) && !(ROLL_RESONANCE.0..=ROLL_RESONANCE.1).contains(&w);
                checks.extend(check(&zero_speed, 3, h, outside, 0.20, None));
            }
        }
        let beam: Vec<&RaoPoint> = points
            .iter()
            .filter(|p| p.speed_kn == 0.0 && p.heading_deg == 90.0)
            .collect();
        let roll_peak = (beam.len() >= 3 && db.heading_index(90.0).is_some()).then(|| {
            let x: Vec<f64> = beam.iter().map(|p| p.omega).collect();
            let y: Vec<f64> = beam.iter().map(|p| p.amplitude[3]).collect();
            let sim = peak_frequency(&x, &y).unwrap_or(f64::NAN);
            let yb: Vec<f64> = db
                .omegas
                .iter()
                .map(|&w| db.rao(w, 90.0).map_or(f64::NAN, |r| r[3].norm()))
                .collect();
            let bem = peak_frequency(&db.omegas, &yb).unwrap_or(f64::NAN);
            [sim, bem, sim / bem - 1.0]
        });
        Self {
            bem: format!("{} ({}, {})", db.origin, db.solver, db.condition),
            amplitude_m: grid.amplitude,
            floor: FLOOR,
            checks,
            roll_peak,
            zero_speed,
            froude_krylov,
            points: points.to_vec(),
        }
    }

    /// The report as Markdown: the targets, then the zero-speed values beside the BEM's.
    pub fn markdown(&self) -> String {
        use std::fmt::Write as _;
        let mut s = String::new();
        let _ = writeln!(
            s,
            "RAOs in regular waves of amplitude {} m against {}; relative errors against max(|BEM|, {} × the largest BEM response of the DoF at that heading).\n",
            self.amplitude_m, self.bem, self.floor
        );
        let _ = writeln!(
            s,
            "| DoF | heading | worst amplitude error (at ω) | tolerance | worst phase error (at ω) | tolerance | holds |"
        );
        let _ = writeln!(s, "| --- | --- | --- | --- | --- | --- | --- |");
        for c in &self.checks {
            let phase = match (c.worst_phase_deg, c.phase_at_omega) {
                (Some(p), Some(w)) => format!("{p:.1}° ({w:.2})"),
                _ => "—".into(),
            };
            let _ = writeln!(
                s,
                "| {} | {:.0}° | {:.1} % ({:.2}) | {:.0} % | {} | {} | {} |",
                c.dof,
                c.heading_deg,
                100.0 * c.worst_amplitude,
                c.at_omega,
                100.0 * c.amplitude_tolerance,
                phase,
                c.phase_tolerance_deg
                    .map_or("—".into(), |t| format!("{t:.0}°")),
                if c.pass { "yes" } else { "**no**" }
            );
        }
        if let Some([sim, bem, rel]) = self.roll_peak {
            let _ = writeln!(
                s,
                "\nRoll peak in beam seas at zero speed: simulator {sim:.4} rad/s, BEM {bem:.4} rad/s ({:+.1} %; tolerance 5 %).",
                100.0 * rel
            );
        }
        let _ = writeln!(
            s,
            "\nZero speed, simulator / BEM (amplitude ∠ lead; heave m/m, roll and pitch deg/m):\n"
        );
        let headings: Vec<f64> = {
            let mut h: Vec<f64> = self.zero_speed.iter().map(|a| a.heading_deg).collect();
            h.sort_by(f64::total_cmp);
            h.dedup();
            h
        };
        let mut omegas: Vec<f64> = self.zero_speed.iter().map(|a| a.omega).collect();
        omegas.sort_by(f64::total_cmp);
        omegas.dedup();
        let _ = write!(s, "| ω (rad/s) |");
        for h in &headings {
            let _ = write!(s, " heave {h:.0}° | pitch {h:.0}° | roll {h:.0}° |");
        }
        let _ = writeln!(s);
        let _ = writeln!(s, "|{}", " --- |".repeat(1 + 3 * headings.len()));
        let find = |w: f64, h: f64, d: usize| {
            self.zero_speed
                .iter()
                .find(|a| a.omega == w && a.heading_deg == h && a.dof == d)
        };
        let point = |w: f64, h: f64| {
            self.points
                .iter()
                .find(|p| p.speed_kn == 0.0 && p.omega == w && p.heading_deg == h)
        };
        for &w in &omegas {
            let _ = write!(s, "| {w:.2} |");
            for &h in &headings {
                for d in [2, 4, 3] {
                    let scale = if d == 2 { 1.0 } else { 1f64.to_degrees() };
                    match (find(w, h, d), point(w, h)) {
                        (Some(a), Some(p)) => {
                            let _ = write!(
                                s,
                                " {:.3} / {:.3} |",
                                scale * p.amplitude[d],
                                scale * a.bem
                            );
                        }
                        _ => {
                            let _ = write!(s, " — |");
                        }
                    }
                }
            }
            let _ = writeln!(s);
        }
        if !self.froude_krylov.is_empty() {
            let _ = writeln!(
                s,
                "\nCaptive Froude–Krylov force (ship held at equilibrium), simulator / BEM: heave force (MN/m), roll and pitch moments (MN·m/m):\n"
            );
            let _ = writeln!(
                s,
                "| ω (rad/s) | heading | heave | roll | pitch | heave ratio |"
            );
            let _ = writeln!(s, "| --- | --- | --- | --- | --- | --- |");
            for f in &self.froude_krylov {
                let _ = writeln!(
                    s,
                    "| {:.2} | {:.0}° | {:.3} / {:.3} | {:.2} / {:.2} | {:.1} / {:.1} | {:.3} |",
                    f.omega,
                    f.heading_deg,
                    f.simulator[2] / 1e6,
                    f.bem[2] / 1e6,
                    f.simulator[3] / 1e6,
                    f.bem[3] / 1e6,
                    f.simulator[4] / 1e6,
                    f.bem[4] / 1e6,
                    f.simulator[2] / f.bem[2]
                );
            }
        }
        s
    }
}

/// Every point as CSV: one row per (speed, ω, heading), amplitudes in m/m and deg/m, leads
/// in degrees.
pub fn csv(points: &[RaoPoint]) -> String {
    use std::fmt::Write as _;
    let mut s = String::from("speed_kn,omega_rad_s,heading_deg,omega_e_rad_s,heading_drift_deg");
    for d in super::bem::DOFS {
        let unit = if matches!(d, "surge" | "sway" | "heave") {
            "m_m"
        } else {
            "deg_m"
        };
        let _ = write!(s, ",{d}_{unit},{d}_lead_deg,{d}_residual");
    }
    s.push('\n');
    for p in points {
        let _ = write!(
            s,
            "{},{},{},{:.5},{:.3}",
            p.speed_kn, p.omega, p.heading_deg, p.omega_e, p.heading_drift_deg
        );
        for d in 0..6 {
            let scale = if d < 3 { 1.0 } else { 1f64.to_degrees() };
            let _ = write!(
                s,
                ",{:.6},{:.2},{:.4}",
                scale * p.amplitude[d],
                p.phase_deg[d],
                p.residual[d]
            );
        }
        s.push('\n');
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_harmonic_fit_recovers_amplitude_and_lead_under_a_drift() {
        let n = 2000;
        let t: Vec<f64> = (0..n).map(|i| i as f64 * 0.1).collect();
        let tau: Vec<f64> = t.iter().map(|t| t / 100.0 - 1.0).collect();
        let chi: Vec<f64> = t.iter().map(|t| 0.7 * t + 0.3).collect();
        let cos: Vec<f64> = chi.iter().map(|c| c.cos()).collect();
        let sin: Vec<f64> = chi.iter().map(|c| c.sin()).collect();
        let x: Vec<f64> = chi
            .iter()
            .zip(&tau)
            .map(|(c, tau)| 0.4 * (c + 0.9).cos() + 3.0 + 2.0 * tau - tau * tau)
            .collect();
        let (c, s, r) = harmonic(&tau, &cos, &sin, &x);
        let p = Phasor { re: c, im: -s };
        assert!((p.norm() - 0.4).abs() < 1e-9, "{}", p.norm());
        assert!((p.arg() - 0.9).abs() < 1e-9, "{}", p.arg());
        assert!(r < 1e-9);
    }

    #[test]
    fn a_parabola_finds_the_peak_between_samples() {
        let x: Vec<f64> = (0..11).map(|i| 0.5 + i as f64 * 0.01).collect();
        let y: Vec<f64> = x.iter().map(|x| 1.0 - (x - 0.5437).powi(2)).collect();
        assert!((peak_frequency(&x, &y).unwrap() - 0.5437).abs() < 1e-9);
    }
}
