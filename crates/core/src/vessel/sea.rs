//! The incident sea as the hull's strips see it: effective (Smith-attenuated) elevation, its
//! slope and the fluid's vertical acceleration at each strip, every force evaluation.
//!
//! This is the simulator's hot loop. It relies on the strips being equally spaced along the
//! ship: the phase of a component at strip `j` is that at strip 0 rotated `j` times by one
//! complex factor, so a whole hull costs one complex multiply per component and strip instead of
//! a `sin_cos`. The elevation itself is the paper's `η` equation ([`crate::waves::WaveField`]);
//! this module only evaluates it (and its derivatives) at many points at once.

use crate::waves::{Depth, WaveField};

/// Wave quantities at one strip, all scaled by the start-up ramp.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StripWave {
    /// Effective elevation η_e (m): each component attenuated to the strip's mean depth.
    pub eta: f64,
    /// Slope of the effective surface, ∂η_e/∂X and ∂η_e/∂Y (earth axes).
    pub slope_x: f64,
    pub slope_y: f64,
    /// Vertical fluid acceleration at the strip's mean depth divided by −g (1/s² · s²/m = −),
    /// i.e. Σ a k e^{−k d} cos(·): `a_z = −g · accel_z`.
    pub accel_z: f64,
}

/// Components are processed in lanes of this many (vector registers).
const LANES: usize = 4;

/// Working arrays of [`StripSea::sample`].
#[derive(Debug, Clone)]
struct Scratch {
    zr: Vec<f64>,
    zi: Vec<f64>,
    dr: Vec<f64>,
    di: Vec<f64>,
    /// With the across-beam correction: the heading the factors below were made for, the
    /// wavenumber's along- and across-ship parts in earth axes, and per strip and component
    /// the elevation's `a_z f0` and the slope's `a (f0 k_along + f1 k_across)` (earth x and
    /// y), `[j * components + n]`.
    across_psi: f64,
    ampz: Vec<f64>,
    cx: Vec<f64>,
    cy: Vec<f64>,
    /// With it, each component's phase at the CG in the last [`StripSea::sample`]
    /// ([`StripSea::phases_at_cg`]).
    cos_cg: Vec<f64>,
    sin_cg: Vec<f64>,
}

/// The heading change (rad) after which the across-beam factors are made again: 0.5° (a
/// factor moves by at most 1.5 % of itself over it, for the shortest waves of a seaway).
const ACROSS_PSI_STEP: f64 = 0.0087;

/// The across-beam factors of a wave of across-ship wavenumber `kt` on a waterline of beam
/// `b`, `x = |kt| b / 2`: the mean of `cos(kt y)` over the beam, `f0 = sin x / x` (elevation,
/// vertical force), and its first moment relative to a plane's, `f1 = 3 (sin x − x cos x)/x³`
/// (slope, roll moment). Both are 1 for long or head waves.
pub fn across_beam_factors(x: f64) -> (f64, f64) {
    across_beam_exact(x)
}

/// [`across_beam_factors`] from a table (linear between 4096 points on [0, 16], within 3e-6;
/// exact beyond): what the strip sea uses when it makes the factors again.
fn across_beam_table(x: f64) -> (f64, f64) {
    const N: usize = 4096;
    const X_MAX: f64 = 16.0;
    static TABLE: std::sync::OnceLock<Vec<(f64, f64)>> = std::sync::OnceLock::new();
    let table = TABLE.get_or_init(|| {
        (0..=N)
            .map(|i| across_beam_exact(i as f64 * X_MAX / N as f64))
            .collect()
    });
    let x = x.abs();
    let u = x * (N as f64 / X_MAX);
    let i = u as usize;
    if i >= N {
        return across_beam_exact(x);
    }
    let f = u - i as f64;
    let (a, b) = (table[i], table[i + 1]);
    (a.0 + f * (b.0 - a.0), a.1 + f * (b.1 - a.1))
}

fn across_beam_exact(x: f64) -> (f64, f64) {
    let x = x.abs();
    if x < 1e-3 {
        let x2 = x * x;
        return (1.0 - x2 / 6.0, 1.0 - x2 / 10.0);
    }
    let (s, c) = x.sin_cos();
    (s / x, 3.0 * (s - x * c) / (x * x * x))
}

/// Precomputed per-component and per-strip constants.
#[derive(Debug, Clone)]
pub struct StripSea {
    strips: usize,
    omega: Vec<f64>,
    k: Vec<f64>,
    kx: Vec<f64>,
    ky: Vec<f64>,
    dir_cos: Vec<f64>,
    dir_sin: Vec<f64>,
    phase: Vec<f64>,
    /// `a_n · att(k_n, d_j)` laid out `[j * components + n]`.
    amp: Vec<f64>,
    /// Per-component phasors and their per-strip rotations, reused between calls.
    scratch: std::cell::RefCell<Scratch>,
    /// `a_n ω_n` attenuated to the reference depth of the orbital velocity, per component.
    orbital: Vec<f64>,
    /// Position of strip 0 relative to the CG along body x (m) and the spacing (m).
    s0: f64,
    ds: f64,
    /// Waterline beam of each strip (m) when the across-beam correction is on
    /// ([`StripSea::with_across_beam`]).
    beams: Option<Vec<f64>>,
    /// With it, `a_n · att_z(k_n, section j)`: the elevation attenuated as the pressure on
    /// the section's downward-facing surface is (`[j * components + n]`).
    amp_z: Vec<f64>,
    /// Each component's `k` and the field's depth rule (for [`StripSea::with_across_beam`]).
    depth_rule: Depth,
    amplitude: Vec<f64>,
}

impl StripSea {
    /// Turns on the across-beam correction: the section's wave surface is a plane through the
    /// strip's centreline elevation and slope, which for a wave crossing the ship overstates
    /// the pressure over the beam (the true `cos(kt y)` bends away from the plane). Each
    /// component's elevation and along-ship slope are then scaled by `f0` and its across-ship
    /// slope by `f1` ([`across_beam_factors`]) on a waterline of `beams[j]` (m).
    ///
    /// The elevation, which gives the vertical force, is also attenuated as the pressure on
    /// the section's bottom is rather than at the section's mean depth: `vertical[j]` lists
    /// (depth below the waterline, share) of the section's horizontal projection (the
    /// half-breadth's growth over each height interval, relative to the waterline's), so that
    /// `att_z = Σ share · e^{−k depth}` (e^{−kT} for a box, `(1 − e^{−kT})/(kT)` for a V).
    pub fn with_across_beam(mut self, beams: Vec<f64>, vertical: &[Vec<(f64, f64)>]) -> Self {
        debug_assert_eq!(beams.len(), self.strips);
        let nc = self.omega.len();
        self.amp_z = vec![0.0; nc * self.strips];
        for (j, shares) in vertical.iter().enumerate() {
            for n in 0..nc {
                self.amp_z[j * nc + n] = if shares.is_empty() {
                    self.amp[j * nc + n]
                } else {
                    let att: f64 = shares
                        .iter()
                        .map(|&(d, w)| w * attenuation(self.k[n], d, self.depth_rule))
                        .sum();
                    self.amplitude[n] * att
                };
            }
        }
        self.beams = Some(beams);
        self
    }

    /// With the across-beam correction on: `f(cos χ_n, sin χ_n)` of each component's phase
    /// `χ_n = ω_n t − k_n·x_G + φ_n` at the CG in the last [`StripSea::sample`] (that of the
    /// force evaluation in progress), so that the linear diffraction force need not compute
    /// it again; `None` without the correction.
    pub fn phases_at_cg<R>(&self, f: impl FnOnce(&[f64], &[f64]) -> R) -> Option<R> {
        self.beams.as_ref()?;
        let s = self.scratch.borrow();
        Some(f(&s.cos_cg, &s.sin_cg))
    }

    /// Makes the across-beam factors for heading `psi` (rad).
    fn across(&self, psi: f64, scratch: &mut Scratch) {
        let Some(beams) = &self.beams else { return };
        let nc = self.omega.len();
        let (sp, cp) = psi.sin_cos();
        // Each wavenumber's along- and across-ship parts, in earth axes.
        let parts: Vec<[f64; 5]> = (0..nc)
            .map(|n| {
                let along = self.k[n] * (self.dir_cos[n] * cp + self.dir_sin[n] * sp);
                let (kxa, kya) = (along * cp, along * sp);
                let (kxt, kyt) = (self.kx[n] - kxa, self.ky[n] - kya);
                [kxa, kya, kxt, kyt, kxt.hypot(kyt)]
            })
            .collect();
        for (j, b) in beams.iter().enumerate() {
            for (n, [kxa, kya, kxt, kyt, kt]) in parts.iter().enumerate() {
                let (f0, f1) = across_beam_table(0.5 * kt * b);
                let (a, i) = (self.amp[j * nc + n], j * nc + n);
                scratch.ampz[i] = self.amp_z[i] * f0;
                scratch.cx[i] = a * (f0 * kxa + f1 * kxt);
                scratch.cy[i] = a * (f0 * kya + f1 * kyt);
            }
        }
        scratch.across_psi = psi;
    }

    /// Prepares a field for strips at `s_j = s0 + j ds` (m, body x from the CG) whose mean depths
    /// below the waterline are `depths` (m); the orbital velocity at the CG is taken at depth
    /// `orbital_depth` (m).
    pub fn new(field: &WaveField, s0: f64, ds: f64, depths: &[f64], orbital_depth: f64) -> Self {
        // Padded to whole lanes with silent components (zero amplitude, zero wavenumber).
        let mut comps = field.components.clone();
        while !comps.len().is_multiple_of(LANES) {
            comps.push(crate::waves::Component {
                amplitude: 0.0,
                omega: 0.0,
                k: 0.0,
                direction: 0.0,
                phase: 0.0,
            });
        }
        let n = comps.len();
        let strips = depths.len();
        let mut amp = Vec::with_capacity(n * strips);
        for &d in depths {
            for c in &comps {
                amp.push(c.amplitude * attenuation(c.k, d.max(0.0), field.depth));
            }
        }
        Self {
            strips,
            omega: comps.iter().map(|c| c.omega).collect(),
            k: comps.iter().map(|c| c.k).collect(),
            kx: comps.iter().map(|c| c.k * c.direction.cos()).collect(),
            ky: comps.iter().map(|c| c.k * c.direction.sin()).collect(),
            dir_cos: comps.iter().map(|c| c.direction.cos()).collect(),
            dir_sin: comps.iter().map(|c| c.direction.sin()).collect(),
            phase: comps.iter().map(|c| c.phase).collect(),
            orbital: comps
                .iter()
                .map(|c| {
                    c.amplitude * c.omega * velocity_attenuation(c.k, orbital_depth, field.depth)
                })
                .collect(),
            amp,
            scratch: std::cell::RefCell::new(Scratch {
                zr: vec![0.0; n],
                zi: vec![0.0; n],
                dr: vec![0.0; n],
                di: vec![0.0; n],
                across_psi: f64::NAN,
                ampz: vec![0.0; n * strips],
                cx: vec![0.0; n * strips],
                cy: vec![0.0; n * strips],
                cos_cg: vec![0.0; n],
                sin_cg: vec![0.0; n],
            }),
            s0,
            ds,
            beams: None,
            amp_z: Vec::new(),
            depth_rule: field.depth,
            amplitude: comps.iter().map(|c| c.amplitude).collect(),
        }
    }

    /// Number of strips.
    pub fn strips(&self) -> usize {
        self.strips
    }

    /// Samples the sea at time `t` for a ship whose CG is at (`xg`, `yg`) with yaw `psi`; the
    /// strips lie along the body x axis, whose horizontal projection is shortened by
    /// `cos_pitch`. `ramp` scales every amplitude (start-up). `out.len()` must equal
    /// [`Self::strips`]. Returns the incident horizontal orbital velocity at the CG (earth x, y;
    /// m/s), at the orbital reference depth.
    #[allow(clippy::too_many_arguments)]
    pub fn sample(
        &self,
        t: f64,
        xg: f64,
        yg: f64,
        psi: f64,
        cos_pitch: f64,
        ramp: f64,
        out: &mut [StripWave],
    ) -> [f64; 2] {
        debug_assert_eq!(out.len(), self.strips);
        if ramp == 0.0 || self.omega.is_empty() {
            out.iter_mut().for_each(|w| *w = StripWave::default());
            return [0.0; 2];
        }
        let (ex, ey) = (psi.cos() * cos_pitch, psi.sin() * cos_pitch);
        let nc = self.omega.len();
        let mut scratch = self.scratch.borrow_mut();
        // A NaN heading (none made yet) compares false: made on the first call.
        let fresh = (psi - scratch.across_psi).abs() < ACROSS_PSI_STEP;
        if self.beams.is_some() && !fresh {
            self.across(psi, &mut scratch);
        }
        let Scratch {
            zr,
            zi,
            dr,
            di,
            ampz,
            cx,
            cy,
            cos_cg: cg_out,
            sin_cg: sg_out,
            ..
        } = &mut *scratch;
        let mut current = [0.0; 2];
        // Phase of every component at strip 0 and its rotation per strip:
        // θ_j = θ_G − k (ê·d̂) s_j with s_j = s0 + j ds.
        for n in 0..nc {
            let theta_g = self.omega[n] * t - (self.kx[n] * xg + self.ky[n] * yg) + self.phase[n];
            let along = self.k[n] * (self.dir_cos[n] * ex + self.dir_sin[n] * ey);
            let (s, c) = (theta_g - along * self.s0).sin_cos();
            let (ds, dc) = (-along * self.ds).sin_cos();
            let cos_g = if self.beams.is_some() {
                let (sg, cg) = theta_g.sin_cos();
                cg_out[n] = cg;
                sg_out[n] = sg;
                cg
            } else {
                theta_g.cos()
            };
            let u = self.orbital[n] * cos_g;
            current[0] += u * self.dir_cos[n];
            current[1] += u * self.dir_sin[n];
            zr[n] = c;
            zi[n] = s;
            dr[n] = dc;
            di[n] = ds;
        }
        let k = Kernel {
            amp: &self.amp,
            kx: &self.kx[..nc],
            ky: &self.ky[..nc],
            k: &self.k[..nc],
            dr: &dr[..nc],
            di: &di[..nc],
        };
        if self.beams.is_some() {
            let a = Across {
                ampz,
                cx,
                cy,
                dr: &dr[..nc],
                di: &di[..nc],
            };
            run_loop(&a, &mut zr[..nc], &mut zi[..nc], out);
        } else {
            run_loop(&k, &mut zr[..nc], &mut zi[..nc], out);
        }
        for w in out.iter_mut() {
            w.eta *= ramp;
            w.slope_x *= ramp;
            w.slope_y *= ramp;
            w.accel_z *= ramp;
        }
        [current[0] * ramp, current[1] * ramp]
    }
}

/// The strip loop: every strip, every component, in lanes of [`LANES`].
struct Kernel<'a> {
    amp: &'a [f64],
    kx: &'a [f64],
    ky: &'a [f64],
    k: &'a [f64],
    dr: &'a [f64],
    di: &'a [f64],
}

/// A strip loop ([`Kernel`], [`Across`]): `run_portable` is written so that the compiler
/// keeps the lanes in vector registers; [`run_loop`] runs it with AVX2 where the CPU has it.
trait StripLoop {
    fn run_portable(&self, zr: &mut [f64], zi: &mut [f64], out: &mut [StripWave]);
}

/// Runs `k` with AVX2 where the CPU has it (four lanes in one register), else with the
/// baseline SSE2. Both do the same operations in the same order (no FMA), so the results are
/// identical bit for bit on every x86-64 machine.
fn run_loop<K: StripLoop>(k: &K, zr: &mut [f64], zi: &mut [f64], out: &mut [StripWave]) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU supports AVX2, checked just above.
        unsafe { run_avx2(k, zr, zi, out) };
        return;
    }
    k.run_portable(zr, zi, out);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn run_avx2<K: StripLoop>(k: &K, zr: &mut [f64], zi: &mut [f64], out: &mut [StripWave]) {
    k.run_portable(zr, zi, out);
}

impl StripLoop for Kernel<'_> {
    /// Strip by strip, all components at once in independent lanes (the fixed-size chunks let
    /// the compiler keep the lanes in vector registers). `zr + i zi` is each component's phasor
    /// at the current strip; it is rotated by `dr + i di` to the next.
    #[inline(always)]
    fn run_portable(&self, zr: &mut [f64], zi: &mut [f64], out: &mut [StripWave]) {
        const L: usize = LANES;
        let nc = zr.len();
        let (kx, _) = self.kx.as_chunks::<L>();
        let (ky, _) = self.ky.as_chunks::<L>();
        let (kk, _) = self.k.as_chunks::<L>();
        let (dr4, _) = self.dr.as_chunks::<L>();
        let (di4, _) = self.di.as_chunks::<L>();
        let (zr4, _) = zr.as_chunks_mut::<L>();
        let (zi4, _) = zi.as_chunks_mut::<L>();
        for (j, w) in out.iter_mut().enumerate() {
            let (row4, _) = self.amp[j * nc..(j + 1) * nc].as_chunks::<L>();
            let (mut e, mut sx, mut sy, mut az) = ([0.0; L], [0.0; L], [0.0; L], [0.0; L]);
            for c in 0..row4.len() {
                let (a, r, i) = (&row4[c], &mut zr4[c], &mut zi4[c]);
                let (kx, ky, kk, dr, di) = (&kx[c], &ky[c], &kk[c], &dr4[c], &di4[c]);
                for l in 0..L {
                    // η = Σ a cos θ;  ∂η/∂X = Σ a kx sin θ;  Σ a k cos θ.
                    e[l] += a[l] * r[l];
                    sx[l] += a[l] * kx[l] * i[l];
                    sy[l] += a[l] * ky[l] * i[l];
                    az[l] += a[l] * kk[l] * r[l];
                    let nr = r[l] * dr[l] - i[l] * di[l];
                    i[l] = r[l] * di[l] + i[l] * dr[l];
                    r[l] = nr;
                }
            }
            w.eta = e.iter().sum();
            w.slope_x = sx.iter().sum();
            w.slope_y = sy.iter().sum();
            w.accel_z = az.iter().sum();
        }
    }
}

/// Attenuation of a component's horizontal orbital velocity at depth `d` (m): `e^{−kd}` in deep
/// water, `cosh(k(h − d)) / sinh(kh)` at finite depth (so that `a ω` times it is the velocity
/// amplitude).
/// [`Kernel`] with the across-beam factors: the elevation from `a_z f0`, the slopes from
/// `a (f0 k_along + f1 k_across)`. The vertical fluid acceleration is left at zero: only the
/// long-wave strip diffraction uses it, and the BEM hydrodynamics that turn this correction on
/// replace that diffraction.
struct Across<'a> {
    ampz: &'a [f64],
    cx: &'a [f64],
    cy: &'a [f64],
    dr: &'a [f64],
    di: &'a [f64],
}

impl StripLoop for Across<'_> {
    #[inline(always)]
    fn run_portable(&self, zr: &mut [f64], zi: &mut [f64], out: &mut [StripWave]) {
        const L: usize = LANES;
        let nc = zr.len();
        let (dr4, _) = self.dr.as_chunks::<L>();
        let (di4, _) = self.di.as_chunks::<L>();
        let (zr4, _) = zr.as_chunks_mut::<L>();
        let (zi4, _) = zi.as_chunks_mut::<L>();
        for (j, w) in out.iter_mut().enumerate() {
            let (z4, _) = self.ampz[j * nc..(j + 1) * nc].as_chunks::<L>();
            let (cx4, _) = self.cx[j * nc..(j + 1) * nc].as_chunks::<L>();
            let (cy4, _) = self.cy[j * nc..(j + 1) * nc].as_chunks::<L>();
            let (mut e, mut sx, mut sy) = ([0.0; L], [0.0; L], [0.0; L]);
            for c in 0..z4.len() {
                let (r, i) = (&mut zr4[c], &mut zi4[c]);
                let (z, cx, cy, dr, di) = (&z4[c], &cx4[c], &cy4[c], &dr4[c], &di4[c]);
                for l in 0..L {
                    e[l] += z[l] * r[l];
                    sx[l] += cx[l] * i[l];
                    sy[l] += cy[l] * i[l];
                    let nr = r[l] * dr[l] - i[l] * di[l];
                    i[l] = r[l] * di[l] + i[l] * dr[l];
                    r[l] = nr;
                }
            }
            w.eta = e.iter().sum();
            w.slope_x = sx.iter().sum();
            w.slope_y = sy.iter().sum();
            w.accel_z = 0.0;
        }
    }
}

pub fn velocity_attenuation(k: f64, d: f64, depth: Depth) -> f64 {
    depth_decay(k, d, depth, -1.0)
}

/// Smith attenuation of a component's dynamic pressure at depth `d` (m) below the surface:
/// `e^{−kd}` in deep water, `cosh(k(h − d)) / cosh(kh)` at finite depth.
pub fn attenuation(k: f64, d: f64, depth: Depth) -> f64 {
    depth_decay(k, d, depth, 1.0)
}

/// `cosh(k(h − d)) / cosh(kh)` (`sign` +1) or `/ sinh(kh)` (`sign` −1), written as
/// `e^{−kd} (1 + e^{−2k(h−d)}) / (1 ± e^{−2kh})` to stay finite for large kh.
fn depth_decay(k: f64, d: f64, depth: Depth, sign: f64) -> f64 {
    match depth {
        Depth::Deep => (-k * d).exp(),
        Depth::Finite { h } => {
            let d = d.min(h);
            let e = (-k * d).exp();
            let r = (-2.0 * k * (h - d)).exp();
            let q = (-2.0 * k * h).exp();
            e * (1.0 + r) / (1.0 + sign * q).max(1e-300)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::waves::Component;

    fn field() -> WaveField {
        let g = 9.80665;
        let comps = [
            (1.2, 0.4, 0.3, 1.0),
            (0.5, 0.7, 2.0, -0.4),
            (0.3, 1.1, -1.0, 2.5),
        ];
        WaveField {
            depth: Depth::Deep,
            components: comps
                .iter()
                .map(|&(a, w, dir, ph)| Component {
                    amplitude: a,
                    omega: w,
                    k: w * w / g,
                    direction: dir,
                    phase: ph,
                })
                .collect(),
        }
    }

    /// The recursion gives the paper's η (with attenuation off) at every strip.
    #[test]
    fn strips_see_the_papers_elevation() {
        let f = field();
        let (s0, ds, n) = (-70.0, 3.5, 41);
        let sea = StripSea::new(&f, s0, ds, &vec![0.0; n], 0.0);
        let mut out = vec![StripWave::default(); n];
        let (t, xg, yg, psi, cp) = (37.25, 120.0, -40.0, 0.6, 0.995);
        sea.sample(t, xg, yg, psi, cp, 1.0, &mut out);
        for (j, w) in out.iter().enumerate() {
            let s = s0 + j as f64 * ds;
            let (x, y) = (xg + s * psi.cos() * cp, yg + s * psi.sin() * cp);
            let eta: f64 = f
                .components
                .iter()
                .map(|c| {
                    c.amplitude
                        * (c.omega * t - c.k * (x * c.direction.cos() + y * c.direction.sin())
                            + c.phase)
                            .cos()
                })
                .sum();
            assert!((w.eta - eta).abs() < 1e-9, "strip {j}: {} vs {eta}", w.eta);
            // Slope by central differences of the closed form.
            let h = 1e-4;
            let at = |x: f64, y: f64| -> f64 {
                f.components
                    .iter()
                    .map(|c| {
                        c.amplitude
                            * (c.omega * t - c.k * (x * c.direction.cos() + y * c.direction.sin())
                                + c.phase)
                                .cos()
                    })
                    .sum()
            };
            let sx = (at(x + h, y) - at(x - h, y)) / (2.0 * h);
            let sy = (at(x, y + h) - at(x, y - h)) / (2.0 * h);
            assert!((w.slope_x - sx).abs() < 1e-6 && (w.slope_y - sy).abs() < 1e-6);
        }
    }

    /// The AVX2 path (where the CPU has it) and the portable path give identical bits, so a
    /// voyage does not depend on the machine that simulated it.
    /// With the across-beam correction, a wave crossing the ship has its centreline
    /// elevation scaled by `sin x / x` and its across-ship slope by `3 (sin x − x cos x)/x³`,
    /// its along-ship slope by `sin x / x`; the elevation also takes the sections' bottom
    /// attenuation.
    #[test]
    fn the_across_beam_correction_scales_each_part_of_the_wave() {
        let g = 9.80665;
        let (w, dir) = (1.1f64, 2.0f64);
        let f = WaveField {
            depth: Depth::Deep,
            components: vec![Component {
                amplitude: 0.7,
                omega: w,
                k: w * w / g,
                direction: dir,
                phase: 0.4,
            }],
        };
        let (n, b, d) = (5, 18.0, 6.0);
        let plain = StripSea::new(&f, -10.0, 5.0, &vec![0.0; n], 0.0);
        let across = StripSea::new(&f, -10.0, 5.0, &vec![0.0; n], 0.0)
            .with_across_beam(vec![b; n], &vec![vec![(d, 1.0)]; n]);
        let (mut p, mut a) = (vec![StripWave::default(); n], vec![StripWave::default(); n]);
        let (t, psi) = (12.5, 0.3);
        plain.sample(t, 4.0, -3.0, psi, 1.0, 1.0, &mut p);
        across.sample(t, 4.0, -3.0, psi, 1.0, 1.0, &mut a);
        let k = w * w / g;
        let (kt, ka) = (k * (dir - psi).sin(), k * (dir - psi).cos());
        let (f0, f1) = across_beam_factors(0.5 * kt * b);
        assert!(
            f0 < 0.9 && f1 < 0.95,
            "a short beam-on wave: f0 {f0}, f1 {f1}"
        );
        for j in 0..n {
            assert!((a[j].eta - p[j].eta * f0 * (-k * d).exp()).abs() < 1e-5);
            // The slope along and across the ship (body axes).
            let along = |w: &StripWave| w.slope_x * psi.cos() + w.slope_y * psi.sin();
            let across_ = |w: &StripWave| -w.slope_x * psi.sin() + w.slope_y * psi.cos();
            let (pa, pt) = (along(&p[j]), across_(&p[j]));
            assert!((along(&a[j]) - pa * f0).abs() < 1e-6, "strip {j}");
            assert!((across_(&a[j]) - pt * f1).abs() < 1e-6, "strip {j}");
            assert!(pa.abs() > 0.0 || ka.abs() < 1e-12);
        }
        assert_eq!(across_beam_factors(0.0), (1.0, 1.0));
        for i in 0..2000 {
            let x = i as f64 * 0.01;
            let (a, b) = (across_beam_factors(x), across_beam_table(x));
            assert!(
                (a.0 - b.0).abs() < 3e-6 && (a.1 - b.1).abs() < 3e-6,
                "x = {x}"
            );
        }
    }

    #[test]
    fn the_vector_kernel_matches_the_portable_one_bit_for_bit() {
        let f = field();
        let sea = StripSea::new(&f, -70.0, 1.9, &vec![2.5; 81], 3.0);
        let nc = sea.omega.len();
        let mut out_a = vec![StripWave::default(); 81];
        let mut out_b = vec![StripWave::default(); 81];
        let (mut zr, mut zi) = (vec![0.0; nc], vec![0.0; nc]);
        let dr: Vec<f64> = (0..nc).map(|n| (0.1 * n as f64).cos()).collect();
        let di: Vec<f64> = (0..nc).map(|n| (0.1 * n as f64).sin()).collect();
        let k = Kernel {
            amp: &sea.amp,
            kx: &sea.kx,
            ky: &sea.ky,
            k: &sea.k,
            dr: &dr,
            di: &di,
        };
        let init = |zr: &mut Vec<f64>, zi: &mut Vec<f64>| {
            for n in 0..nc {
                zr[n] = (0.7 * n as f64).cos();
                zi[n] = (0.7 * n as f64).sin();
            }
        };
        init(&mut zr, &mut zi);
        run_loop(&k, &mut zr, &mut zi, &mut out_a);
        init(&mut zr, &mut zi);
        k.run_portable(&mut zr, &mut zi, &mut out_b);
        assert_eq!(out_a, out_b);
        assert!(out_a.iter().any(|w| w.eta != 0.0));
    }

    #[test]
    fn attenuation_is_the_deep_water_limit_of_finite_depth() {
        let (k, d) = (0.05, 4.0);
        let deep = attenuation(k, d, Depth::Deep);
        let finite = attenuation(k, d, Depth::Finite { h: 5000.0 });
        assert!((deep - finite).abs() < 1e-12);
        // Shallow: cosh(k(h−d))/cosh(kh) closed form.
        let h = 20.0;
        let exact = (k * (h - d)).cosh() / (k * h).cosh();
        assert!((attenuation(k, d, Depth::Finite { h }) - exact).abs() < 1e-12);
    }
}
