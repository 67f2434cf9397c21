//! Rigid-body motion of a named point from one 6-DoF trajectory — a forecast member's
//! `[u, v, heave, roll, pitch, yaw]` (or `… yaw rate`) on the model's time grid, or a voyage's
//! ship states.
//!
//! Axes as everywhere in shipcast (`docs/voyage-format.md`): body x forward, y to port, z up;
//! roll starboard down +, pitch bow down +, yaw counter-clockwise seen from above; a point is
//! given by its offset `r` from the CG in body axes (m). With `R = R_z(ψ) R_y(θ) R_x(φ)`
//! ([`crate::frame::body_to_earth`]):
//!
//! - **vertical displacement** `ζ = z + (R r)_z − r_z` (m, up +): the point's height relative to
//!   its calm-water height, heave plus what roll and pitch add (exactly, not linearised);
//! - **vertical velocity / acceleration**: `dζ/dt`, `d²ζ/dt²` (the point's earth-vertical
//!   motion; CAP 437's heave rate at the deck is the velocity);
//! - **lateral acceleration**: what an accelerometer on the deck reads across the ship, the
//!   specific force `f = a_P + g e_z` in body y: `(Rᵀ f)_y`, in g. It holds the point's own
//!   acceleration (sway, yaw and roll about the CG) and the part of gravity the heel puts
//!   across the deck (`g sin φ cos θ`), which is what the crew and a landing helicopter feel
//!   (NORDFORSK 1987 and STANAG 4154 state lateral accelerations this way);
//! - **roll**, **pitch** (deg) and the deck's **inclination** `acos(cos φ cos θ)` (deg: the
//!   angle between the deck's normal and the vertical, CAP 437).
//!
//! The CG's horizontal velocity is `(R (u, v, w))_{x,y}` with the body heave velocity `w` that
//! makes `(R (u, v, w))_z` equal `dz/dt` (a forecast has no `w`). Derivatives are local
//! polynomial fits ([`super::derivative`]); a turning model's yaw is the trapezoidal integral
//! from 0 of `dψ/dt`, which the Euler kinematics give from the body yaw rate `r` it predicts
//! and the roll and pitch (only yaw changes enter a point's motion).

use super::derivative::{Derivatives, Differentiator};
use crate::features::Outputs;
use crate::frame::{body_to_earth, rotate as mul};

/// Standard gravity (m/s²), the unit of the accelerations.
pub const G: f64 = 9.80665;

/// The motion of one point over a trajectory, one value per sample.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PointMotion {
    /// m, up +.
    pub vertical_displacement: Vec<f64>,
    /// m/s, up +.
    pub vertical_velocity: Vec<f64>,
    /// g (9.80665 m/s²), up +.
    pub vertical_acceleration: Vec<f64>,
    /// g, to port +.
    pub lateral_acceleration: Vec<f64>,
    /// deg, starboard down +.
    pub roll: Vec<f64>,
    /// deg, bow down +.
    pub pitch: Vec<f64>,
    /// deg, ≥ 0.
    pub inclination: Vec<f64>,
}

/// Scratch series reused between calls (nothing is allocated per call once warm).
#[derive(Debug, Clone, Default)]
pub struct Scratch {
    yaw: Vec<f64>,
    zeta: Vec<f64>,
    heave: Vec<f64>,
    pitch: Vec<f64>,
    q: [Vec<f64>; 2],
    vh: [Vec<f64>; 2],
    dz: Derivatives,
    dheave: Derivatives,
    dpitch: Derivatives,
    dq: [Derivatives; 2],
    dv: [Derivatives; 2],
}

/// The vertical displacement `ζ = z + (R r)_z − r_z` (m, up +) of the point at body offset
/// `r` (m from the CG) for heave `z` (m, up +), roll and pitch (rad), as [`point_motion`] gives
/// it per sample (yaw does not enter it): for one measured ship state.
pub fn vertical_displacement(z: f64, roll: f64, pitch: f64, r: [f64; 3]) -> f64 {
    z + mul(&body_to_earth(roll, pitch, 0.0), r)[2] - r[2]
}

/// The motion at body offset `r` (m from the CG) along `rows` (`[samples][6]`: `u, v, heave,
/// roll, pitch` and `yaw` or `yaw rate` as `outputs` says; SI units) sampled at `diff`'s `dt`.
pub fn point_motion(
    rows: &[[f64; 6]],
    outputs: Outputs,
    r: [f64; 3],
    diff: &Differentiator,
    scratch: &mut Scratch,
    out: &mut PointMotion,
) {
    let n = rows.len();
    let dt = diff.dt();
    let s = scratch;
    s.yaw.clear();
    match outputs {
        Outputs::CourseKeeping => s.yaw.extend(rows.iter().map(|row| row[5])),
        Outputs::Turning => {
            // The model's yaw rate is the body rate r, not dψ/dt: with the heel and pitch of
            // a ship in waves they differ by q sin φ (up to ~15 % here). Euler kinematics:
            // θ' = q cos φ − r sin φ gives q from the pitch series' slope, then
            // ψ' = (q sin φ + r cos φ) / cos θ, integrated by the trapezoid from 0.
            s.pitch.clear();
            s.pitch.extend(rows.iter().map(|row| row[4]));
            diff.apply(&s.pitch, &mut s.dpitch);
            let psi_rate = |i: usize| {
                let row = &rows[i];
                let (sf, cf) = row[3].sin_cos();
                let q = (s.dpitch.d1[i] + row[5] * sf) / cf;
                (q * sf + row[5] * cf) / row[4].cos()
            };
            let mut yaw = 0.0;
            let mut prev = 0.0;
            for i in 0..n {
                let rate = psi_rate(i);
                if i > 0 {
                    yaw += 0.5 * (prev + rate) * dt;
                }
                prev = rate;
                s.yaw.push(yaw);
            }
        }
    }
    s.zeta.clear();
    for c in &mut s.q {
        c.clear();
    }
    for (i, row) in rows.iter().enumerate() {
        let m = body_to_earth(row[3], row[4], s.yaw[i]);
        let rr = mul(&m, r);
        s.zeta.push(row[2] + rr[2] - r[2]);
        s.q[0].push(rr[0]);
        s.q[1].push(rr[1]);
    }
    diff.apply(&s.zeta, &mut s.dz);
    s.heave.clear();
    s.heave.extend(rows.iter().map(|row| row[2]));
    diff.apply(&s.heave, &mut s.dheave);
    // The CG's horizontal earth velocity with the body w that matches dz/dt.
    for c in &mut s.vh {
        c.clear();
    }
    for (i, row) in rows.iter().enumerate() {
        let m = body_to_earth(row[3], row[4], s.yaw[i]);
        let w = if m[2][2].abs() > 1e-6 {
            (s.dheave.d1[i] - m[2][0] * row[0] - m[2][1] * row[1]) / m[2][2]
        } else {
            0.0
        };
        let v = mul(&m, [row[0], row[1], w]);
        s.vh[0].push(v[0]);
        s.vh[1].push(v[1]);
    }
    for k in 0..2 {
        diff.apply(&s.q[k], &mut s.dq[k]);
        diff.apply(&s.vh[k], &mut s.dv[k]);
    }
    let fill = |v: &mut Vec<f64>| {
        v.clear();
        v.reserve(n);
    };
    fill(&mut out.vertical_displacement);
    fill(&mut out.vertical_velocity);
    fill(&mut out.vertical_acceleration);
    fill(&mut out.lateral_acceleration);
    fill(&mut out.roll);
    fill(&mut out.pitch);
    fill(&mut out.inclination);
    for (i, row) in rows.iter().enumerate() {
        let m = body_to_earth(row[3], row[4], s.yaw[i]);
        let a = [
            s.dv[0].d1[i] + s.dq[0].d2[i],
            s.dv[1].d1[i] + s.dq[1].d2[i],
            s.dz.d2[i],
        ];
        let f = [a[0], a[1], a[2] + G];
        let lateral = m[0][1] * f[0] + m[1][1] * f[1] + m[2][1] * f[2];
        out.vertical_displacement.push(s.zeta[i]);
        out.vertical_velocity.push(s.dz.d1[i]);
        out.vertical_acceleration.push(a[2] / G);
        out.lateral_acceleration.push(lateral / G);
        out.roll.push(row[3].to_degrees());
        out.pitch.push(row[4].to_degrees());
        let c = (row[3].cos() * row[4].cos()).clamp(-1.0, 1.0);
        out.inclination.push(c.acos().to_degrees());
    }
}
