//! The 6-DoF time-domain simulator: rigid-body equations in body axes about the CG, the
//! steering gear and autopilot, calm-water equilibrium and GMt, RK4 time stepping and the
//! start-up (a pre-roll with ramped waves before the recorded voyage begins).
//!
//! Equations of motion (body axes x forward, y to port, z up; origin at the CG):
//!
//! ```text
//! (m + A11) u̇ = X + m (r v − q w) + A22 v r
//! (m + A22) v̇ = Y − m (r u − p w) − A11 u r
//! (m + A33) ẇ = Z − m (p v − q u)
//! (Ixx + A44) ṗ = K − (Izz − Iyy) q r
//! (Iyy + A55) q̇ = M − (Ixx − Izz) r p
//! (Izz + A66) ṙ = N − (Iyy − Ixx) p q
//! ```
//!
//! with the horizontal Munk couplings of the MMG equations, Euler-angle kinematics (z-y-x) and
//! the rudder `δ̇ = clamp((δ_c − δ)/τ, ±rate)`. The autopilot and the rudder command are
//! sampled once per step and held (zero-order hold). Nothing here reads a clock or a global
//! random generator: the same inputs give the same voyage, bit for bit.

use std::sync::Arc;

use super::bem::BemDatabase;
use super::bem::Phasor;
use super::forces::{ForceModel, Kinematics, Wrench, rotation};
use super::hull::Hull;
use super::radiation::{Column, Diffraction, History, Memory};
use super::sea::{StripSea, StripWave};
use super::ship::ShipConfig;
use crate::waves::WaveField;

/// Errors of a simulation.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    #[error("setting up the simulation: {0}")]
    Setup(String),
    #[error("the simulation diverged at t = {t:.2} s: {what}")]
    Diverged { t: f64, what: String },
}

/// How the rudder is commanded.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Control {
    /// The paper's PID autopilot holding `heading` (rad, earth); with `change`, the course
    /// ordered is `heading + change.1` from data time `change.0` (s) on (a course change
    /// mid-voyage: the ship turns into another relative sea).
    Autopilot {
        heading: f64,
        change: Option<(f64, f64)>,
    },
    /// A fixed rudder angle (rad, positive turns to port) from t = 0 on; straight ahead with
    /// the autopilot before (during the pre-roll).
    FixedRudder { angle: f64 },
}

/// Offsets from equilibrium at t = 0 (decay tests); zero for voyages in waves.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Offsets {
    pub heave: f64,
    pub roll: f64,
    pub pitch: f64,
}

/// Everything a run needs.
#[derive(Debug, Clone)]
pub struct RunSpec {
    pub field: WaveField,
    /// Approach and propeller-tuning speed (m/s).
    pub speed: f64,
    /// Recorded duration (s), output interval (s) and integration step (s).
    pub duration: f64,
    pub output_dt: f64,
    pub step: f64,
    /// Pre-roll before t = 0 (s) and the part of it over which the waves ramp up (s).
    pub preroll: f64,
    pub ramp: f64,
    pub control: Control,
    /// Offsets applied at t = 0 (after the pre-roll; use with a calm sea).
    pub offsets: Offsets,
    /// A soft horizontal mooring (RAO runs at zero speed, where the rudder has no flow and
    /// the mean wave moments would turn the ship); `None` for voyages.
    pub mooring: Option<Mooring>,
}

/// A linear spring and damper on surge, sway (the CG's earth position against its start) and
/// yaw (against the initial heading), as the soft moorings of seakeeping model tests.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mooring {
    /// Earth x, earth y (N/m) and yaw (N·m/rad).
    pub stiffness: [f64; 3],
    /// Earth x, earth y (N·s/m) and yaw (N·m·s/rad).
    pub damping: [f64; 3],
}

impl Mooring {
    /// Body-axes wrench at state `y` (position from `home`, yaw from `heading`).
    fn wrench(&self, y: &[f64; N_STATE], home: [f64; 2], heading: f64) -> Wrench {
        let rot = rotation(y[3], y[4], y[5]);
        let vel = crate::frame::rotate(&rot, [y[6], y[7], y[8]]);
        let fx = -self.stiffness[0] * (y[0] - home[0]) - self.damping[0] * vel[0];
        let fy = -self.stiffness[1] * (y[1] - home[1]) - self.damping[1] * vel[1];
        let b = [
            rot[0][0] * fx + rot[1][0] * fy,
            rot[0][1] * fx + rot[1][1] * fy,
            rot[0][2] * fx + rot[1][2] * fy,
        ];
        let n = -self.stiffness[2] * (y[5] - heading) - self.damping[2] * y[11];
        [b[0], b[1], b[2], 0.0, 0.0, n]
    }
}

/// One output sample: the ship state at time `t`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Sample {
    pub t: f64,
    /// CG position, earth frame (m); `z` is heave, the CG height relative to its calm-water
    /// equilibrium.
    pub x: f64,
    pub y: f64,
    pub z: f64,
    /// Euler angles (rad): roll (starboard down +), pitch (bow down +), yaw (bow to port +,
    /// unwrapped).
    pub roll: f64,
    pub pitch: f64,
    pub yaw: f64,
    /// Body velocities (m/s) and rates (rad/s).
    pub u: f64,
    pub v: f64,
    pub w: f64,
    pub p: f64,
    pub q: f64,
    pub r: f64,
    /// Rudder angle (rad, positive turns to port).
    pub rudder: f64,
}

/// Calm-water equilibrium and derived loading figures.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Equilibrium {
    /// CG height above still water (m) and trim (rad, bow down positive).
    pub z_cg: f64,
    pub pitch: f64,
    /// Draft at the CG's station (m) = VCG − z_cg (upright, small trim).
    pub draft: f64,
    /// VCG above baseline that gives the target GMt (m), and KM (m).
    pub vcg: f64,
    pub km: f64,
    /// Submerged volume (m³).
    pub volume: f64,
}

/// A simulated voyage.
#[derive(Debug, Clone)]
pub struct Run {
    pub samples: Vec<Sample>,
    /// The sea in the voyage's earth frame (origin at the ship's position at t = 0).
    pub field: WaveField,
    pub equilibrium: Equilibrium,
    pub rps: f64,
}

/// The simulator of one ship: force model, mass matrix, equilibrium.
#[derive(Debug, Clone)]
pub struct Simulator {
    model: ForceModel,
    mass: f64,
    inertia: [f64; 3],
    added: [f64; 6],
    equilibrium: Equilibrium,
    max_rudder: f64,
    rudder_rate: f64,
    rudder_tau: f64,
    gains: (f64, f64, f64),
    bem: Option<Bem>,
}

/// The BEM hydrodynamics of a simulator (`[hydrodynamics] model = "bem"`).
#[derive(Debug, Clone)]
struct Bem {
    db: Arc<BemDatabase>,
    diffraction: Diffraction,
}

/// A run's memory: the kernels at its step, the past velocities, and `(M_rb + A∞)⁻¹` with
/// the kernels' A(∞) (surge with its constant added mass and uncoupled).
struct RunMemory {
    memory: Memory,
    history: History,
    mass_inv: [[f64; 6]; 6],
}

/// A run's memory as one step sees it: the kernels, the past steps' part of the memory force
/// and `(M_rb + A∞)⁻¹`.
type StepMemory<'a> = (&'a Memory, [f64; 6], &'a [[f64; 6]; 6]);

/// What one step's derivatives share besides the state.
struct StepCtx<'a> {
    command: f64,
    mooring: Option<(&'a Mooring, [f64; 2], f64)>,
    /// The memory, its past-steps part for this step, and `(M_rb + A∞)⁻¹`.
    memory: Option<StepMemory<'a>>,
    field: &'a WaveField,
    /// The diffraction force of each component per unit amplitude at the step's heading
    /// (BEM hydrodynamics; the heading moves little within a step).
    diffraction: &'a [[Phasor; 6]],
}

const N_STATE: usize = 13;

impl Simulator {
    /// Prepares the ship: solves equilibrium and VCG for GMt in calm water, then builds the
    /// force model for `field`. `lpp`, `beam` and `cb` are the MMG reference figures; `bem`
    /// the database when the ship file's hydrodynamics model is `bem`.
    pub fn new(
        ship: &ShipConfig,
        hull: &Hull,
        speed: f64,
        lpp: f64,
        beam: f64,
        cb: f64,
        bem: Option<Arc<BemDatabase>>,
    ) -> Result<Self, SimError> {
        if !(speed >= 0.0 && speed.is_finite()) {
            return Err(SimError::Setup(format!(
                "speed must be non-negative, got {speed}"
            )));
        }
        let mass = ship.mass_kg();
        let mut vcg = 7.51;
        let mut draft = 6.15;
        let mut eq = None;
        for _ in 0..4 {
            let model = ForceModel::new(hull.clone(), ship, vcg, draft, lpp, beam, cb)
                .map_err(SimError::Setup)?;
            let e = solve_equilibrium(&model, mass, ship.mass.gmt)?;
            vcg = e.vcg;
            draft = e.draft;
            eq = Some(e);
        }
        let equilibrium = eq.ok_or_else(|| SimError::Setup("no equilibrium".into()))?;
        let mut model = ForceModel::new(hull.clone(), ship, vcg, draft, lpp, beam, cb)
            .map_err(SimError::Setup)?;
        if ship.propeller.rps.is_none() {
            model.rps = model.tune_rps(speed).map_err(SimError::Setup)?;
        }
        let r = &ship.radiation;
        let inertia = [
            mass * ship.mass.kxx.powi(2),
            mass * ship.mass.kyy.powi(2),
            mass * ship.mass.kzz.powi(2),
        ];
        let bem = match (ship.hydrodynamics.model, bem) {
            (super::ship::HydroModel::Constant, _) => None,
            (super::ship::HydroModel::Bem, None) => {
                return Err(SimError::Setup(
                    "the ship's hydrodynamics model is bem but no database was given".into(),
                ));
            }
            (super::ship::HydroModel::Bem, Some(db)) => {
                model.strip_diffraction = false;
                model.radiation_damping = false;
                model.across_beam = true;
                Some(Bem {
                    diffraction: Diffraction::new(&db),
                    db,
                })
            }
        };
        Ok(Self {
            model,
            mass,
            inertia,
            bem,
            added: [r.a11, r.a22, r.a33, r.a44, r.a55, r.a66],
            equilibrium,
            max_rudder: ship.rudder.max_deg.to_radians(),
            rudder_rate: ship.rudder.rate_deg_s.to_radians(),
            rudder_tau: ship.rudder.time_constant,
            gains: (ship.autopilot.gp, ship.autopilot.gi, ship.autopilot.gd),
        })
    }

    /// The calm-water equilibrium.
    pub fn equilibrium(&self) -> Equilibrium {
        self.equilibrium
    }

    /// The force model.
    pub fn model(&self) -> &ForceModel {
        &self.model
    }

    /// A soft mooring of natural period `period` (s) in surge, sway and yaw with the fraction
    /// `zeta` of critical damping, from this ship's rigid-body and added mass.
    pub fn soft_mooring(&self, period: f64, zeta: f64) -> Mooring {
        let w = std::f64::consts::TAU / period;
        let inertia = [
            self.mass + self.added[0],
            self.mass + self.added[1],
            self.inertia[2] + self.added[5],
        ];
        Mooring {
            stiffness: inertia.map(|m| m * w * w),
            damping: inertia.map(|m| 2.0 * zeta * m * w),
        }
    }

    fn kinematics(t: f64, y: &[f64; N_STATE], ramp: f64) -> Kinematics {
        Kinematics {
            t,
            pos: [y[0], y[1], y[2]],
            euler: [y[3], y[4], y[5]],
            vel: [y[6], y[7], y[8]],
            rate: [y[9], y[10], y[11]],
            rudder: y[12],
            ramp,
        }
    }

    fn total_wrench(&self, sea: &StripSea, k: &Kinematics, scratch: &mut [StripWave]) -> Wrench {
        let (p, _, current) = self.model.pressure(sea, k, scratch);
        let m = self.model.manoeuvring(k, current);
        let d = self.model.damping(k);
        let g = self.model.gravity(k.euler, self.mass);
        let mut w = [0.0; 6];
        for i in 0..6 {
            w[i] = p[i] + m[i] + d[i] + g[i];
        }
        w
    }

    /// The kernels at `step` and the mass matrix that goes with them.
    fn run_memory(&self, db: &BemDatabase, step: f64) -> Result<RunMemory, SimError> {
        let memory = Memory::new(db, step);
        let [ixx, iyy, izz] = self.inertia;
        let rigid = [self.mass, self.mass, self.mass, ixx, iyy, izz];
        let mut m = nalgebra::Matrix6::<f64>::zeros();
        for i in 0..6 {
            m[(i, i)] = rigid[i];
            for k in 0..6 {
                if i > 0 && k > 0 {
                    m[(i, k)] += memory.added_mass_infinite[i][k];
                }
            }
        }
        m[(0, 0)] += self.added[0];
        let inv = m
            .try_inverse()
            .ok_or_else(|| SimError::Setup("M + A(∞) from the BEM database is singular".into()))?;
        Ok(RunMemory {
            history: History::new(memory.taps()),
            mass_inv: std::array::from_fn(|i| std::array::from_fn(|k| inv[(i, k)])),
            memory,
        })
    }

    /// The BEM database, when the simulator uses it.
    pub fn bem(&self) -> Option<&Arc<BemDatabase>> {
        self.bem.as_ref().map(|b| &b.db)
    }

    /// The linear diffraction force of every component at the CG (body axes), from the
    /// components' phases at the CG that the strip sea has just computed.
    fn diffraction(sea: &StripSea, field: &WaveField, forces: &[[Phasor; 6]], ramp: f64) -> Wrench {
        let mut w = [0.0; 6];
        if ramp == 0.0 {
            return w;
        }
        sea.phases_at_cg(|cos, sin| {
            for (((c, xd), cc), sc) in field.components.iter().zip(forces).zip(cos).zip(sin) {
                let a = c.amplitude * ramp;
                for d in 1..6 {
                    w[d] += a * (xd[d].re * cc - xd[d].im * sc);
                }
            }
        });
        w
    }

    fn derivative(
        &self,
        sea: &StripSea,
        t: f64,
        y: &[f64; N_STATE],
        ramp: f64,
        ctx: &StepCtx,
        scratch: &mut [StripWave],
    ) -> [f64; N_STATE] {
        let k = Self::kinematics(t, y, ramp);
        let mut w = self.total_wrench(sea, &k, scratch);
        let mut add = |f: [f64; 6], sign: f64| {
            for i in 0..6 {
                w[i] += sign * f[i];
            }
        };
        if let Some((m, home, heading)) = ctx.mooring {
            add(m.wrench(y, home, heading), 1.0);
        }
        if let Some((memory, past, _)) = &ctx.memory {
            add(
                memory.current(past, &[y[6], y[7], y[8], y[9], y[10], y[11]]),
                -1.0,
            );
        }
        if self.bem.is_some() {
            add(
                Self::diffraction(sea, ctx.field, ctx.diffraction, ramp),
                1.0,
            );
        }
        let [phi, theta, _] = k.euler;
        let [u, v, ww] = k.vel;
        let [p, q, r] = k.rate;
        let m = self.mass;
        let a = &self.added;
        let [ixx, iyy, izz] = self.inertia;
        let rot = rotation(phi, theta, y[5]);
        let mut dy = [0.0; N_STATE];
        for i in 0..3 {
            dy[i] = rot[i][0] * u + rot[i][1] * v + rot[i][2] * ww;
        }
        let (sf, cf) = phi.sin_cos();
        let ct = theta.cos().max(1e-6);
        let tt = theta.tan();
        dy[3] = p + (q * sf + r * cf) * tt;
        dy[4] = q * cf - r * sf;
        dy[5] = (q * sf + r * cf) / ct;
        let rhs = [
            w[0] + m * (r * v - q * ww) + a[1] * v * r,
            w[1] - m * (r * u - p * ww) - a[0] * u * r,
            w[2] - m * (p * v - q * u),
            w[3] - (izz - iyy) * q * r,
            w[4] - (ixx - izz) * r * p,
            w[5] - (iyy - ixx) * p * q,
        ];
        match &ctx.memory {
            None => {
                let diag = [m, m, m, ixx, iyy, izz];
                for i in 0..6 {
                    dy[6 + i] = rhs[i] / (diag[i] + a[i]);
                }
            }
            Some((_, _, mass_inv)) => {
                for i in 0..6 {
                    dy[6 + i] = (0..6).map(|k| mass_inv[i][k] * rhs[k]).sum();
                }
            }
        }
        let rate =
            ((ctx.command - y[12]) / self.rudder_tau).clamp(-self.rudder_rate, self.rudder_rate);
        dy[12] = rate;
        dy
    }

    #[allow(clippy::too_many_arguments)]
    fn rk4(
        &self,
        sea: &StripSea,
        t: f64,
        h: f64,
        y: &mut [f64; N_STATE],
        ramp: impl Fn(f64) -> f64,
        ctx: &StepCtx,
        scratch: &mut [StripWave],
    ) {
        let half = 0.5 * h;
        let k1 = self.derivative(sea, t, y, ramp(t), ctx, scratch);
        let y2 = add_scaled(y, &k1, half);
        let k2 = self.derivative(sea, t + half, &y2, ramp(t + half), ctx, scratch);
        let y3 = add_scaled(y, &k2, half);
        let k3 = self.derivative(sea, t + half, &y3, ramp(t + half), ctx, scratch);
        let y4 = add_scaled(y, &k3, h);
        let k4 = self.derivative(sea, t + h, &y4, ramp(t + h), ctx, scratch);
        for i in 0..N_STATE {
            y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }

    /// Runs a voyage. The propellers turn at the RPM fixed at [`Simulator::new`].
    pub fn run(&self, spec: &RunSpec) -> Result<Run, SimError> {
        validate_spec(spec)?;
        let sea = self.model.sea(&spec.field);
        let eq = self.equilibrium;
        let steps_per_output = (spec.output_dt / spec.step).round() as usize;
        let preroll_steps = (spec.preroll / spec.step).round() as usize;
        let total_outputs = (spec.duration / spec.output_dt).round() as usize;
        let t0 = -(preroll_steps as f64) * spec.step;
        let ramp_len = spec.ramp;
        let ramp = move |t: f64| -> f64 {
            if ramp_len <= 0.0 {
                return 1.0;
            }
            let s = ((t - t0) / ramp_len).clamp(0.0, 1.0);
            0.5 - 0.5 * (std::f64::consts::PI * s).cos()
        };
        let heading0 = match spec.control {
            Control::Autopilot { heading, .. } => heading,
            Control::FixedRudder { .. } => 0.0,
        };
        let course_change = match spec.control {
            Control::Autopilot { change, .. } => change,
            Control::FixedRudder { .. } => None,
        };
        let mut y = [0.0; N_STATE];
        y[2] = eq.z_cg;
        y[4] = eq.pitch;
        y[5] = heading0;
        y[6] = spec.speed;
        let mut scratch = vec![StripWave::default(); self.model.strips()];
        let mut memory = match &self.bem {
            Some(b) => Some(self.run_memory(&b.db, spec.step)?),
            None => None,
        };
        let columns: Vec<Column> = self.bem.as_ref().map_or(Vec::new(), |b| {
            let c = &spec.field.components;
            c.iter()
                .map(|c| b.diffraction.at_frequency(c.omega))
                .collect()
        });
        let mut forces = vec![[Phasor::default(); 6]; columns.len()];
        let mut integral = 0.0;
        let mut samples = Vec::with_capacity(total_outputs + 1);
        let mut shift = (0.0, 0.0);
        let total_steps = preroll_steps + total_outputs * steps_per_output;
        for step in 0..=total_steps {
            let t = t0 + step as f64 * spec.step;
            if step == preroll_steps {
                shift = (y[0], y[1]);
                y[2] += spec.offsets.heave;
                y[3] += spec.offsets.roll;
                y[4] += spec.offsets.pitch;
            }
            if step >= preroll_steps && (step - preroll_steps).is_multiple_of(steps_per_output) {
                let s = Sample {
                    t: ((step - preroll_steps) / steps_per_output) as f64 * spec.output_dt,
                    x: y[0] - shift.0,
                    y: y[1] - shift.1,
                    z: y[2] - eq.z_cg,
                    roll: y[3],
                    pitch: y[4],
                    yaw: y[5],
                    u: y[6],
                    v: y[7],
                    w: y[8],
                    p: y[9],
                    q: y[10],
                    r: y[11],
                    rudder: y[12],
                };
                check(&s)?;
                samples.push(s);
            }
            if step == total_steps {
                break;
            }
            let command = match spec.control {
                Control::FixedRudder { angle } if t >= 0.0 => angle,
                _ => {
                    let (gp, gi, gd) = self.gains;
                    let ordered =
                        heading0 + course_change.filter(|c| t >= c.0).map_or(0.0, |c| c.1);
                    let e = wrap_angle(ordered - y[5]);
                    // δ_c = Gp e + Gi ∫e + Gd ė with ė = −ψ̇ for a constant ψ_d: the derivative
                    // term damps the yaw rate (the paper prints "+ Gd ψ̇" for the same damping
                    // under its own sign convention).
                    let psi_dot = y[11];
                    (gp * e + gi * integral - gd * psi_dot).clamp(-self.max_rudder, self.max_rudder)
                }
            };
            for ((f, column), c) in forces.iter_mut().zip(&columns).zip(&spec.field.components) {
                *f = column.at(crate::waves::heading::heading_from_bow(y[5], c.direction));
            }
            let ctx = StepCtx {
                command,
                mooring: spec.mooring.as_ref().map(|m| (m, [0.0, 0.0], heading0)),
                memory: memory
                    .as_ref()
                    .map(|r| (&r.memory, r.memory.past(&r.history), &r.mass_inv)),
                field: &spec.field,
                diffraction: &forces,
            };
            self.rk4(&sea, t, spec.step, &mut y, ramp, &ctx, &mut scratch);
            if let Some(r) = memory.as_mut() {
                r.history.push([y[6], y[7], y[8], y[9], y[10], y[11]]);
            }
            integral += wrap_angle(heading0 - y[5]) * spec.step;
        }
        let mut field = spec.field.clone();
        for c in &mut field.components {
            c.phase -= c.k * (c.direction.cos() * shift.0 + c.direction.sin() * shift.1);
            c.phase = c.phase.rem_euclid(std::f64::consts::TAU);
        }
        Ok(Run {
            samples,
            field,
            equilibrium: eq,
            rps: self.model.rps,
        })
    }
}

fn add_scaled(y: &[f64; N_STATE], k: &[f64; N_STATE], h: f64) -> [f64; N_STATE] {
    let mut o = *y;
    for i in 0..N_STATE {
        o[i] += h * k[i];
    }
    o
}

/// Wraps an angle to (−π, π].
pub fn wrap_angle(a: f64) -> f64 {
    let t = std::f64::consts::TAU;
    let w = (a + std::f64::consts::PI).rem_euclid(t) - std::f64::consts::PI;
    if w <= -std::f64::consts::PI { w + t } else { w }
}

fn validate_spec(s: &RunSpec) -> Result<(), SimError> {
    let bad = |w: String| Err(SimError::Setup(w));
    if !(s.step > 0.0 && s.step.is_finite()) {
        return bad(format!("step must be positive, got {}", s.step));
    }
    if s.output_dt.is_nan() || s.output_dt < s.step {
        return bad(format!(
            "output_dt ({}) must be at least the step ({})",
            s.output_dt, s.step
        ));
    }
    let ratio = s.output_dt / s.step;
    if (ratio - ratio.round()).abs() > 1e-9 {
        return bad(format!(
            "output_dt ({}) must be a whole number of steps ({})",
            s.output_dt, s.step
        ));
    }
    if !(s.duration > 0.0 && s.duration.is_finite()) {
        return bad(format!("duration must be positive, got {}", s.duration));
    }
    if !(s.preroll >= 0.0 && s.ramp >= 0.0 && s.ramp <= s.preroll + 1e-9) {
        return bad(format!(
            "need 0 <= ramp ({}) <= preroll ({})",
            s.ramp, s.preroll
        ));
    }
    if !(s.speed >= 0.0 && s.speed.is_finite()) {
        return bad(format!("speed must be non-negative, got {}", s.speed));
    }
    Ok(())
}

fn check(s: &Sample) -> Result<(), SimError> {
    let vals = [
        s.x, s.y, s.z, s.roll, s.pitch, s.yaw, s.u, s.v, s.w, s.p, s.q, s.r, s.rudder,
    ];
    if vals.iter().any(|v| !v.is_finite()) {
        return Err(SimError::Diverged {
            t: s.t,
            what: "a state is not finite".into(),
        });
    }
    if s.roll.abs() > 70f64.to_radians() {
        return Err(SimError::Diverged {
            t: s.t,
            what: format!("roll {:.1}° (capsize)", s.roll.to_degrees()),
        });
    }
    if s.pitch.abs() > 30f64.to_radians() || s.z.abs() > 30.0 {
        return Err(SimError::Diverged {
            t: s.t,
            what: format!("pitch {:.1}°, heave {:.1} m", s.pitch.to_degrees(), s.z),
        });
    }
    Ok(())
}

/// Solves the calm-water equilibrium (heave and trim, upright) by Newton's method, then the
/// VCG that gives the target GMt from the strips' own roll stiffness.
fn solve_equilibrium(model: &ForceModel, mass: f64, gmt: f64) -> Result<Equilibrium, SimError> {
    let mut scratch = vec![StripWave::default(); model.strips()];
    let vcg = model.vcg;
    let calm = model.sea(&WaveField {
        depth: crate::waves::Depth::Deep,
        components: Vec::new(),
    });
    let mut eval = |z: f64, th: f64, phi: f64| -> (Wrench, f64) {
        let k = Kinematics {
            t: 0.0,
            pos: [0.0, 0.0, z],
            euler: [phi, th, 0.0],
            vel: [0.0; 3],
            rate: [0.0; 3],
            rudder: 0.0,
            ramp: 0.0,
        };
        let (p, vol, _) = model.pressure(&calm, &k, &mut scratch);
        let g = model.gravity(k.euler, mass);
        let mut w = [0.0; 6];
        for i in 0..6 {
            w[i] = p[i] + g[i];
        }
        (w, vol)
    };
    let weight = mass * model.g;
    let (mut z, mut th) = (vcg - model.draft, 0.0);
    let mut converged = false;
    for _ in 0..60 {
        let (w0, _) = eval(z, th, 0.0);
        let f = [w0[2] / weight, w0[4] / (weight * model.lpp)];
        if f[0].abs() < 1e-10 && f[1].abs() < 1e-10 {
            converged = true;
            break;
        }
        let (hz, ht) = (1e-4, 1e-6);
        let (wz, _) = eval(z + hz, th, 0.0);
        let (wt, _) = eval(z, th + ht, 0.0);
        let j = [
            [(wz[2] / weight - f[0]) / hz, (wt[2] / weight - f[0]) / ht],
            [
                (wz[4] / (weight * model.lpp) - f[1]) / hz,
                (wt[4] / (weight * model.lpp) - f[1]) / ht,
            ],
        ];
        let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
        if det.abs() < 1e-300 || !det.is_finite() {
            return Err(SimError::Setup("equilibrium: singular Jacobian".into()));
        }
        let dz = (f[0] * j[1][1] - f[1] * j[0][1]) / det;
        let dt = (j[0][0] * f[1] - j[1][0] * f[0]) / det;
        z -= dz.clamp(-1.0, 1.0);
        th -= dt.clamp(-0.05, 0.05);
    }
    if !converged {
        return Err(SimError::Setup(
            "equilibrium: Newton did not converge in 60 iterations".into(),
        ));
    }
    // Roll stiffness about the CG: dK/dφ = −m g GM.
    let h = 1e-3;
    let (wp, _) = eval(z, th, h);
    let (wm, _) = eval(z, th, -h);
    let gm_now = -(wp[3] - wm[3]) / (2.0 * h) / weight;
    let km = vcg + gm_now;
    let (_, volume) = eval(z, th, 0.0);
    Ok(Equilibrium {
        z_cg: z,
        pitch: th,
        draft: vcg - z,
        vcg: km - gmt,
        km,
        volume,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn angles_wrap_into_the_half_open_interval() {
        for (a, w) in [
            (0.0, 0.0),
            (3.5, 3.5 - std::f64::consts::TAU),
            (-3.5, -3.5 + std::f64::consts::TAU),
        ] {
            assert!((wrap_angle(a) - w).abs() < 1e-12);
        }
        assert!((wrap_angle(std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-12);
        assert!((wrap_angle(-std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-12);
    }
}
