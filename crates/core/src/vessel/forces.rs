//! The forces on the ship, blended as LAMP-3 blends them, in body axes about the CG.
//!
//! - Hydrostatics and incident-wave Froude–Krylov pressure over the *instantaneous* wetted hull:
//!   every strip's section is clipped by the local effective wave surface (a plane through the
//!   strip with the wave's elevation and slope), and the clipped area's buoyancy acts normal to
//!   that surface at its centroid. The wave part of the pressure is attenuated to the strip's
//!   mean depth (the Smith effect), component by component.
//! - Diffraction, approximated in the long-wave (relative-acceleration) sense of strip theory:
//!   each strip's share of the sway and heave added mass times the incident fluid acceleration.
//! - Radiation: constant added mass (in the mass matrix, see [`super::sim`]) and linear heave
//!   and pitch damping; roll damping linear + quadratic.
//! - Horizontal plane: MMG hull forces with derivatives from a published regression,
//!   ITTC-57 resistance, quasi-steady propellers at fixed RPM, MMG rudders.
//!
//! Axes: body x forward, y to port, z up (LAMP); the MMG parts are evaluated in MMG's own axes
//! (y to starboard, z down) and turned back here, once.

use super::hull::Hull;
use super::sea::{StripSea, StripWave};
use super::ship::{Regression, ShipConfig};
use crate::frame::rotate as mul;
use crate::waves::WaveField;

/// A 6-vector of forces and moments (X, Y, Z, K, M, N), body axes, about the CG.
pub type Wrench = [f64; 6];

/// Rotation from body to earth for roll `phi`, pitch `theta`, yaw `psi` (z-y-x order): the
/// frame's [`crate::frame::body_to_earth`], one definition for the simulator and the point
/// kinematics.
pub use crate::frame::body_to_earth as rotation;

fn transpose_mul(r: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    [
        r[0][0] * v[0] + r[1][0] * v[1] + r[2][0] * v[2],
        r[0][1] * v[0] + r[1][1] * v[1] + r[2][1] * v[2],
        r[0][2] * v[0] + r[1][2] * v[1] + r[2][2] * v[2],
    ]
}

fn add_force_at(w: &mut Wrench, at: [f64; 3], f: [f64; 3]) {
    w[0] += f[0];
    w[1] += f[1];
    w[2] += f[2];
    w[3] += at[1] * f[2] - at[2] * f[1];
    w[4] += at[2] * f[0] - at[0] * f[2];
    w[5] += at[0] * f[1] - at[1] * f[0];
}

/// MMG hull derivatives (non-dimensional, MMG axes: ½ρLdU² for forces, ½ρL²dU² for moments;
/// v' = v/U, r' = rL/U), about midship.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HullDerivatives {
    pub x_vv: f64,
    pub x_vr: f64,
    pub x_rr: f64,
    pub x_vvvv: f64,
    pub y_v: f64,
    pub y_r: f64,
    pub y_vvv: f64,
    pub y_vvr: f64,
    pub y_vrr: f64,
    pub y_rrr: f64,
    pub n_v: f64,
    pub n_r: f64,
    pub n_vvv: f64,
    pub n_vvr: f64,
    pub n_vrr: f64,
    pub n_rrr: f64,
}

impl HullDerivatives {
    /// The derivatives of `regression` for length `l`, beam `b`, draft `d`, block coefficient
    /// `cb`, non-dimensional mass `m_prime = ∇ / (½ L² d)` and CG position `x_g_prime`
    /// (fraction of L forward of midship).
    pub fn from_regression(
        regression: Regression,
        l: f64,
        b: f64,
        d: f64,
        cb: f64,
        m_prime: f64,
        x_g_prime: f64,
    ) -> Self {
        match regression {
            Regression::YoshimuraMasumoto2012 => {
                // Yoshimura & Masumoto (2012), MARSIM; k = 2d/L. m'_x = 0.05 m' (the surge
                // added-mass estimate the same method uses). The Munk couplings
                // (m + m_y) v r and (m + m_x) u r are in the equations of motion, so X'_vr
                // is taken without its m'_y part.
                let k = 2.0 * d / l;
                let cb_lb = cb * b / l;
                let l_b = l / b;
                let m_x = 0.05 * m_prime;
                let m_y = 0.0;
                Self {
                    x_vv: 1.15 * cb_lb - 0.18,
                    x_vr: m_y - 1.91 * cb_lb + 0.08,
                    x_rr: -0.085 * cb_lb + 0.008 - x_g_prime * m_y,
                    x_vvvv: -6.68 * cb_lb + 1.1,
                    y_v: -(0.5 * std::f64::consts::PI * k + 1.4 * cb_lb),
                    y_r: m_x + 0.5 * cb_lb,
                    y_vvv: -0.185 * l_b + 0.48,
                    y_vvr: -0.75,
                    y_vrr: -(0.26 * (1.0 - cb) * l_b + 0.11),
                    y_rrr: -0.051,
                    n_v: -k,
                    n_r: -k * (0.54 + k),
                    n_vvv: -(-0.69 * cb + 0.66),
                    n_vvr: 1.55 * cb_lb - 0.76,
                    n_vrr: -0.075 * (1.0 - cb) * l_b - 0.098,
                    n_rrr: 0.25 * cb_lb - 0.056,
                }
            }
        }
    }
}

/// One strip of the hull as the force model uses it.
#[derive(Debug, Clone, Copy)]
struct Strip {
    /// Section index in the hull.
    section: usize,
    /// Body x of the section relative to the CG (m).
    s: f64,
    /// Integration weight along x (m).
    dx: f64,
    /// Share of the sway and heave added mass, per metre (kg/m).
    a22: f64,
    a33: f64,
}

/// Everything the force model needs, prepared once per voyage.
#[derive(Debug, Clone)]
pub struct ForceModel {
    pub hull: Hull,
    strips: Vec<Strip>,
    /// Mean depth of each strip below the design waterline (m), for the Smith effect.
    depths: Vec<f64>,
    /// Body x of strip 0 from the CG and the strip spacing (m).
    s0: f64,
    ds: f64,
    pub rho: f64,
    pub g: f64,
    nu: f64,
    /// CG position in hull coordinates (m from AP, m above baseline).
    pub lcg: f64,
    pub vcg: f64,
    /// Hull reference dimensions for MMG (m) and the derivatives.
    pub lpp: f64,
    pub draft: f64,
    pub derivatives: HullDerivatives,
    z_lateral: f64,
    /// Midship relative to the CG (m, body x).
    x_mid: f64,
    ship: ShipConfig,
    /// Propeller speed (rev/s).
    pub rps: f64,
    /// The long-wave strip diffraction and `[radiation]`'s heave and pitch damping are on
    /// (off when the BEM hydrodynamics replace them).
    pub strip_diffraction: bool,
    pub radiation_damping: bool,
    /// The strip sea's across-beam correction ([`StripSea::with_across_beam`]) on the
    /// waterline beams `beams` (m, at the design draft).
    pub across_beam: bool,
    beams: Vec<f64>,
    /// Per strip, (depth below the waterline, share) of the section's downward-facing
    /// projection ([`StripSea::with_across_beam`]).
    vertical: Vec<Vec<(f64, f64)>>,
}

/// Hydrodynamic inputs of one evaluation.
#[derive(Debug, Clone, Copy)]
pub struct Kinematics {
    pub t: f64,
    /// CG position in the earth frame (m), z up from still water.
    pub pos: [f64; 3],
    /// Roll, pitch, yaw (rad).
    pub euler: [f64; 3],
    /// Body velocities u, v, w (m/s) and rates p, q, r (rad/s).
    pub vel: [f64; 3],
    pub rate: [f64; 3],
    /// Rudder angle (rad, positive turns the ship to port).
    pub rudder: f64,
    /// Start-up ramp on the waves, 0..1.
    pub ramp: f64,
}

impl ForceModel {
    /// Builds the model. `draft` and `design_waterline_z` are the equilibrium draft used for
    /// the strips' mean depths and the MMG reference; `vcg` the CG height above baseline.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        hull: Hull,
        ship: &ShipConfig,
        vcg: f64,
        draft: f64,
        lpp: f64,
        beam: f64,
        cb: f64,
    ) -> Result<Self, String> {
        let lcg = ship.mass.lcg;
        let n = hull.sections.len();
        if n < 3 {
            return Err(format!("hull has {n} sections; need at least 3"));
        }
        // Stations are stored to 0.1 mm; the strip sea uses the mean spacing.
        let ds = (hull.sections[n - 1].x - hull.sections[0].x) / (n - 1) as f64;
        for (i, w) in hull.sections.windows(2).enumerate() {
            let d = w[1].x - w[0].x;
            if (d - ds).abs() > 1e-3 {
                return Err(format!(
                    "hull sections must be equally spaced for the strip sea: section {} to {} is {d} m, the mean spacing {ds} m (import the hull with end clustering 0)",
                    i,
                    i + 1
                ));
            }
        }
        // Mean depth of each strip's submerged area at the design draft (Smith effect), and
        // added-mass shares ∝ local draft² (sway) and local beam² (heave).
        let mut depths = Vec::with_capacity(n);
        let mut w22 = Vec::with_capacity(n);
        let mut w33 = Vec::with_capacity(n);
        for s in &hull.sections {
            let cut = s.submerged(0.0, 1.0, draft);
            let dc = if cut.area > 0.0 {
                (draft - cut.z).max(0.0)
            } else {
                0.0
            };
            depths.push(dc);
            let local_draft = 2.0 * dc;
            let local_beam = if local_draft > 0.0 {
                cut.area / local_draft
            } else {
                0.0
            };
            w22.push(local_draft * local_draft * s.dx);
            w33.push(local_beam * local_beam * s.dx);
        }
        let (sum22, sum33): (f64, f64) = (w22.iter().sum(), w33.iter().sum());
        let strips = hull
            .sections
            .iter()
            .enumerate()
            .map(|(i, s)| Strip {
                section: i,
                s: s.x - lcg,
                dx: s.dx,
                a22: if sum22 > 0.0 && s.dx > 0.0 {
                    ship.radiation.a22 * w22[i] / sum22 / s.dx
                } else {
                    0.0
                },
                a33: if sum33 > 0.0 && s.dx > 0.0 {
                    ship.radiation.a33 * w33[i] / sum33 / s.dx
                } else {
                    0.0
                },
            })
            .collect::<Vec<_>>();
        let s0 = hull.sections[0].x - lcg;
        let beams = hull
            .sections
            .iter()
            .map(|s| 2.0 * s.half_breadth_at(draft))
            .collect();
        let vertical = hull
            .sections
            .iter()
            .map(|s| {
                let h0 = s.half_breadth_at(draft);
                if h0 <= 1e-3 {
                    return Vec::new();
                }
                let (z, h) = (s.z(), s.half_breadth());
                let mut shares = Vec::new();
                for i in 1..z.len() {
                    let (z0, z1) = (z[i - 1], z[i].min(draft));
                    if z0 >= draft || z1 <= z0 {
                        continue;
                    }
                    let grow = s.half_breadth_at(z1) - h[i - 1];
                    shares.push((draft - 0.5 * (z0 + z1), grow / h0));
                }
                // The keel's own breadth (a flat bottom at the lowest height).
                if let (Some(&z0), Some(&b0)) = (z.first(), h.first())
                    && b0 > 0.0
                {
                    shares.push((draft - z0, b0 / h0));
                }
                shares
            })
            .collect();
        let m = ship.mass_kg();
        let volume = m / ship.water.rho;
        let m_prime = volume / (0.5 * lpp * lpp * draft);
        let x_mid = lpp / 2.0 - lcg;
        let derivatives = HullDerivatives::from_regression(
            ship.manoeuvring.regression,
            lpp,
            beam,
            draft,
            cb,
            m_prime,
            -x_mid / lpp,
        );
        Ok(Self {
            hull,
            strips,
            depths,
            s0,
            ds,
            rho: ship.water.rho,
            g: ship.water.g,
            nu: ship.water.nu,
            lcg,
            vcg,
            lpp,
            draft,
            derivatives,
            z_lateral: ship.manoeuvring.z_lateral,
            x_mid,
            ship: ship.clone(),
            rps: ship.propeller.rps.unwrap_or(0.0),
            strip_diffraction: true,
            radiation_damping: true,
            across_beam: false,
            beams,
            vertical,
        })
    }

    /// The sea `field` as this hull's strips see it.
    /// The orbital velocity that the horizontal-plane forces see is taken at the depth of the
    /// hull's lateral force.
    pub fn sea(&self, field: &WaveField) -> StripSea {
        let orbital_depth = (self.draft - self.z_lateral).max(0.0);
        let sea = StripSea::new(field, self.s0, self.ds, &self.depths, orbital_depth);
        if self.across_beam {
            sea.with_across_beam(self.beams.clone(), &self.vertical)
        } else {
            sea
        }
    }

    /// Number of strips (for scratch buffers).
    pub fn strips(&self) -> usize {
        self.strips.len()
    }

    /// Buoyancy, Froude–Krylov and the diffraction approximation, summed over the strips.
    /// Returns the wrench, the submerged volume (m³) and the incident orbital velocity at the CG
    /// (earth x, y, m/s) for the horizontal-plane forces.
    pub fn pressure(
        &self,
        sea: &StripSea,
        k: &Kinematics,
        scratch: &mut [StripWave],
    ) -> (Wrench, f64, [f64; 2]) {
        let r = rotation(k.euler[0], k.euler[1], k.euler[2]);
        let [xg, yg, zg] = k.pos;
        // The strips lie along body x, whose horizontal projection is (cψ cθ, sψ cθ).
        let cos_pitch = k.euler[1].cos();
        let current = sea.sample(k.t, xg, yg, k.euler[2], cos_pitch, k.ramp, scratch);
        let mut w = [0.0; 6];
        let mut volume = 0.0;
        let rho_g = self.rho * self.g;
        for (strip, wave) in self.strips.iter().zip(scratch.iter()) {
            let section = &self.hull.sections[strip.section];
            // Earth position of the strip's reference point (body (s, 0, 0) from the CG).
            let xj = xg + r[0][0] * strip.s;
            let yj = yg + r[1][0] * strip.s;
            // Water where n·P < c_e, n = (−ηx, −ηy, 1), surface through (xj, yj, η).
            let n_earth = [-wave.slope_x, -wave.slope_y, 1.0];
            let c_e = wave.eta - wave.slope_x * xj - wave.slope_y * yj;
            let m = transpose_mul(&r, n_earth);
            let c_body = c_e - (n_earth[0] * xg + n_earth[1] * yg + n_earth[2] * zg);
            // Body point p = (s, y, z_hull − vcg): m·p < c_body ⇒ m_y y + m_z z_hull < c.
            let c = c_body - m[0] * strip.s + m[2] * self.vcg;
            let cut = section.submerged(m[1], m[2], c);
            if cut.area <= 0.0 {
                continue;
            }
            let dv = cut.area * strip.dx;
            volume += dv;
            let at = [strip.s, cut.y, cut.z - self.vcg];
            let f = [rho_g * dv * m[0], rho_g * dv * m[1], rho_g * dv * m[2]];
            add_force_at(&mut w, at, f);
            if !self.strip_diffraction {
                continue;
            }
            // Diffraction (long-wave): added mass share × incident fluid acceleration, in body
            // sway and heave; acceleration (−g ηx, −g ηy, −g Σ a k cos) in earth axes.
            let acc = transpose_mul(
                &r,
                [
                    -self.g * wave.slope_x,
                    -self.g * wave.slope_y,
                    -self.g * wave.accel_z,
                ],
            );
            let fd = [
                0.0,
                strip.a22 * strip.dx * acc[1],
                strip.a33 * strip.dx * acc[2],
            ];
            add_force_at(&mut w, at, fd);
        }
        (w, volume, current)
    }

    /// Calm-water resistance (N, positive opposing forward motion) at surge speed `u`.
    pub fn resistance(&self, u: f64) -> f64 {
        let res = &self.ship.resistance;
        let re = (u.abs() * self.lpp / self.nu).max(1e5);
        let cf = 0.075 / (re.log10() - 2.0).powi(2);
        let ct = (1.0 + res.form_factor) * cf + res.c_r + res.c_a;
        0.5 * self.rho * res.wetted_surface * u * u.abs() * ct
    }

    /// Thrust coefficient, thrust per propeller (N) and advance ratio at surge speed `u`.
    fn propeller(&self, u: f64, rps: f64) -> (f64, f64, f64) {
        let p = &self.ship.propeller;
        let up = u * (1.0 - p.wake_fraction);
        let j = if rps > 0.0 {
            up / (rps * p.diameter)
        } else {
            0.0
        };
        let kt = p.kt[0] + p.kt[1] * j + p.kt[2] * j * j;
        let thrust = self.rho * rps * rps * p.diameter.powi(4) * kt;
        (kt, thrust, up)
    }

    /// Total surge force of the propellers (N) at speed `u` and shaft speed `rps`.
    pub fn propulsion(&self, u: f64, rps: f64) -> f64 {
        let p = &self.ship.propeller;
        let (_, thrust, _) = self.propeller(u, rps);
        p.count as f64 * (1.0 - p.thrust_deduction) * thrust
    }

    /// Shaft speed (rev/s) at which thrust balances resistance at `speed` (m/s) in calm water.
    pub fn tune_rps(&self, speed: f64) -> Result<f64, String> {
        let f = |n: f64| self.propulsion(speed, n) - self.resistance(speed);
        let (mut lo, mut hi) = (0.01, 20.0);
        if f(hi) < 0.0 {
            return Err(format!(
                "the propellers cannot reach {speed:.2} m/s below 20 rev/s"
            ));
        }
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if f(mid) > 0.0 {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        Ok(0.5 * (lo + hi))
    }

    /// Horizontal-plane hull, propeller and rudder forces with their roll moments, on the
    /// velocity relative to the water: `current` is the incident orbital velocity at the CG
    /// (earth x, y). A ship carried along by the waves' orbital motion feels no manoeuvring
    /// force from it; without this, the MMG drift forces would damp the wave-frequency sway and
    /// surge as if the water were still, and put a spurious roll moment on the ship.
    pub fn manoeuvring(&self, k: &Kinematics, current: [f64; 2]) -> Wrench {
        let sh = &self.ship;
        let d = &self.derivatives;
        let rot = rotation(k.euler[0], k.euler[1], k.euler[2]);
        let c = transpose_mul(&rot, [current[0], current[1], 0.0]);
        let (u, v) = (k.vel[0] - c[0], k.vel[1] - c[1]);
        let r = k.rate[2];
        // MMG axes: y to starboard, z down.
        let (vm, rm, delta) = (-v, -r, -k.rudder);
        let uu = (u * u + vm * vm).sqrt().max(0.5);
        let (l, dr) = (self.lpp, self.draft);
        let vp = vm / uu;
        let rp = rm * l / uu;
        let qf = 0.5 * self.rho * l * dr * uu * uu;
        let qm = qf * l;
        let x_h = qf
            * (d.x_vv * vp * vp + d.x_vr * vp * rp + d.x_rr * rp * rp + d.x_vvvv * vp.powi(4))
            - self.resistance(u);
        let y_h = qf
            * (d.y_v * vp
                + d.y_r * rp
                + d.y_vvv * vp.powi(3)
                + d.y_vvr * vp * vp * rp
                + d.y_vrr * vp * rp * rp
                + d.y_rrr * rp.powi(3));
        // About midship, then moved to the CG.
        let n_mid = qm
            * (d.n_v * vp
                + d.n_r * rp
                + d.n_vvv * vp.powi(3)
                + d.n_vvr * vp * vp * rp
                + d.n_vrr * vp * rp * rp
                + d.n_rrr * rp.powi(3));
        let n_h = n_mid + self.x_mid * y_h;

        // Propellers.
        let p = &sh.propeller;
        let (kt, thrust, up) = self.propeller(u, self.rps);
        let x_p = p.count as f64 * (1.0 - p.thrust_deduction) * thrust;

        // Rudders (Yasukawa & Yoshimura 2015), in the propeller race.
        let rd = &sh.rudder;
        let race = (up * up
            + 8.0 * kt.max(0.0) * (self.rps * p.diameter).powi(2) / std::f64::consts::PI)
            .sqrt();
        let u_r = rd.epsilon * (up + rd.kappa * (race - up));
        let beta = (-vm).atan2(u.max(0.1));
        let v_r = uu * rd.gamma_r * (beta - rd.l_r_prime * rp);
        let alpha = delta - v_r.atan2(u_r.max(1e-6));
        let f_alpha = 6.13 * rd.aspect_ratio / (rd.aspect_ratio + 2.25);
        let f_n = rd.count as f64
            * 0.5
            * self.rho
            * rd.area
            * (u_r * u_r + v_r * v_r)
            * f_alpha
            * alpha.sin();
        let x_rud = rd.x - self.lcg;
        let x_hh = rd.x_h_prime * l;
        let x_r = -(1.0 - rd.t_r) * f_n * delta.sin();
        let y_r = -(1.0 + rd.a_h) * f_n * delta.cos();
        let n_r = -(x_rud + rd.a_h * x_hh) * f_n * delta.cos();

        // Back to body axes (y to port, z up); lateral forces act at their heights.
        let mut w = [0.0; 6];
        w[0] = x_h + x_p + x_r;
        add_force_at(
            &mut w,
            [0.0, 0.0, self.z_lateral - self.vcg],
            [0.0, -y_h, 0.0],
        );
        add_force_at(&mut w, [0.0, 0.0, rd.z - self.vcg], [0.0, -y_r, 0.0]);
        // Yaw moments as computed (lever arms already in), sign flipped to z up. The
        // add_force_at calls above put no yaw moment (force at x = 0).
        w[5] += -(n_h + n_r);
        w
    }

    /// Radiation damping and viscous roll damping.
    pub fn damping(&self, k: &Kinematics) -> Wrench {
        let sh = &self.ship;
        let r = rotation(k.euler[0], k.euler[1], k.euler[2]);
        let zdot = mul(&r, k.vel)[2];
        let (b33, b55) = if self.radiation_damping {
            (sh.radiation.b33, sh.radiation.b55)
        } else {
            (0.0, 0.0)
        };
        let f = transpose_mul(&r, [0.0, 0.0, -b33 * zdot]);
        let p = k.rate[0];
        [
            f[0],
            f[1],
            f[2],
            -sh.roll_damping.linear * p - sh.roll_damping.quadratic * p * p.abs(),
            -b55 * k.rate[1],
            0.0,
        ]
    }

    /// Gravity in body axes (N).
    pub fn gravity(&self, euler: [f64; 3], mass: f64) -> Wrench {
        let r = rotation(euler[0], euler[1], euler[2]);
        let f = transpose_mul(&r, [0.0, 0.0, -mass * self.g]);
        [f[0], f[1], f[2], 0.0, 0.0, 0.0]
    }

    /// The ship file the model was built from.
    pub fn ship(&self) -> &ShipConfig {
        &self.ship
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotation_is_orthonormal_and_signed_as_documented() {
        let r = rotation(0.3, -0.2, 1.1);
        for i in 0..3 {
            for j in 0..3 {
                let dot: f64 = (0..3).map(|k| r[k][i] * r[k][j]).sum();
                assert!((dot - if i == j { 1.0 } else { 0.0 }).abs() < 1e-12);
            }
        }
        // Positive pitch puts the bow down (z up, y to port).
        let r = rotation(0.0, 0.1, 0.0);
        assert!(mul(&r, [1.0, 0.0, 0.0])[2] < 0.0);
        // Positive roll puts starboard (−y) down.
        let r = rotation(0.1, 0.0, 0.0);
        assert!(mul(&r, [0.0, -1.0, 0.0])[2] < 0.0);
    }

    #[test]
    fn a_force_at_an_arm_gives_the_cross_product_moment() {
        let mut w = [0.0; 6];
        add_force_at(&mut w, [0.0, 0.0, -4.0], [0.0, 10.0, 0.0]);
        // Lateral force below the CG: roll moment +40 (toward starboard-down positive roll).
        assert_eq!(w, [0.0, 10.0, 0.0, 40.0, 0.0, 0.0]);
    }

    #[test]
    fn the_regression_gives_a_course_stable_linear_hull_within_published_ranges() {
        // DTMB 5415: L 142, B 19.06, d 6.15, Cb 0.507.
        let m_prime = 8227.7 / (0.5 * 142.0 * 142.0 * 6.15);
        let d = HullDerivatives::from_regression(
            Regression::YoshimuraMasumoto2012,
            142.0,
            19.06,
            6.15,
            0.507,
            m_prime,
            -0.0048,
        );
        // Sway and yaw damping have the published signs (MMG axes): Y'_v < 0, N'_r < 0.
        assert!(d.y_v < 0.0 && d.n_r < 0.0);
        // Order of magnitude: KVLCC2 (Cb 0.81, Yasukawa & Yoshimura 2015) has Y'_v = −0.315;
        // a fine hull of L/B 7.45 sits below that.
        assert!((-0.35..-0.15).contains(&d.y_v), "Y'_v = {}", d.y_v);
    }
}
