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
}

impl StripSea {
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
            }),
            s0,
            ds,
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
        let Scratch { zr, zi, dr, di } = &mut *scratch;
        let mut current = [0.0; 2];
        // Phase of every component at strip 0 and its rotation per strip:
        // θ_j = θ_G − k (ê·d̂) s_j with s_j = s0 + j ds.
        for n in 0..nc {
            let theta_g = self.omega[n] * t - (self.kx[n] * xg + self.ky[n] * yg) + self.phase[n];
            let along = self.k[n] * (self.dir_cos[n] * ex + self.dir_sin[n] * ey);
            let (s, c) = (theta_g - along * self.s0).sin_cos();
            let (ds, dc) = (-along * self.ds).sin_cos();
            let u = self.orbital[n] * theta_g.cos();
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
        k.run(&mut zr[..nc], &mut zi[..nc], out);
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

impl Kernel<'_> {
    /// Runs with AVX2 where the CPU has it (four lanes in one register), else with the
    /// baseline SSE2. Both do the same operations in the same order (no FMA), so the results
    /// are identical bit for bit on every x86-64 machine.
    fn run(&self, zr: &mut [f64], zi: &mut [f64], out: &mut [StripWave]) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2, checked just above.
            unsafe { self.run_avx2(zr, zi, out) };
            return;
        }
        self.run_portable(zr, zi, out);
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn run_avx2(&self, zr: &mut [f64], zi: &mut [f64], out: &mut [StripWave]) {
        self.run_portable(zr, zi, out);
    }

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
        k.run(&mut zr, &mut zi, &mut out_a);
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
