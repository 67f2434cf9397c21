//! Sampling the probes along many paths step by step: the closed-loop horizon frame, where
//! every ensemble member moves its probes along its own predicted track
//! ([`shipcast_daemon::tick`]). Naively that is `paths × steps × components` pairs of `sin_cos`
//! and `K` cosines each (64 × 120 × 200 × 27 at the paper's sizes, tens of milliseconds); the
//! structure makes it cheap:
//!
//! - **per-component phasors**: each path keeps, per component, the phasor
//!   `a e^{i(ω t − k·p₀ + φ)}` of its first probe `p₀`; one step moves it by
//!   `e^{i(ω dt − k·Δp₀)}`, whose angle is small (the time step and a few metres of track), so
//!   a short polynomial gives it — no `sin_cos` of a large phase per step;
//! - **equally spaced probes along one heading**: from the first probe the phase falls by
//!   `k·(cos ψ, sin ψ) · spacing` per probe, so one rotation per component (again a small
//!   angle) walks the whole line, `K` complex multiplies instead of `K` cosines; the lines of a
//!   grid start from the first line's phasor turned by `k·R(ψ)(0, y)` each;
//! - the components are laid out as arrays and walked together, so the loops vectorise (AVX2
//!   when the CPU has it, picked at run time).
//!
//! A layout that is not equally spaced (or has fewer than 3 probes a line, or lines that differ)
//! falls back to the direct sum ([`super::sample_into`]'s path), the same numbers more slowly.

use super::{Line, ProbeLayout, Wave, sample_waves, waves_of};
use crate::frame::Pose;
use crate::waves::WaveField;

/// Probes of one layout sampled along `paths` paths that all start at one pose and time and
/// each move one step `dt` per [`PathSampler::advance`].
#[derive(Debug, Clone)]
pub struct PathSampler {
    k: usize,
    dt: f64,
    /// `Some((first offset, spacing))` when every line is equally spaced alike.
    uniform: Option<(f64, f64)>,
    /// Probes a line, and body y of each line, for the fast path.
    per_line: usize,
    ys: Vec<f64>,
    offsets: Vec<f64>,
    lines: Vec<Line>,
    waves: Vec<Wave>,
    /// Per component: ω dt, kx, ky.
    wdt: Vec<f64>,
    kx: Vec<f64>,
    ky: Vec<f64>,
    /// Per path `[paths × components]`: the first probe's phasor (real, imaginary parts).
    re: Vec<f64>,
    im: Vec<f64>,
    /// Per path: the first probe's earth position at its last step, and the step's time.
    p0: Vec<[f64; 2]>,
    t: Vec<f64>,
    /// Scratch per component: the probe-to-probe rotation and the walking phasor.
    rr: Vec<f64>,
    ri: Vec<f64>,
    cr: Vec<f64>,
    ci: Vec<f64>,
}

/// The first probe's earth position of a frame at `pose`.
fn first_probe(pose: Pose, first: f64) -> [f64; 2] {
    let (s, c) = pose.yaw.sin_cos();
    [pose.x + first * c, pose.y + first * s]
}

impl PathSampler {
    /// `paths` paths at `pose` at data time `t` (their step 0), stepping `dt`.
    pub fn new(
        field: &WaveField,
        layout: &ProbeLayout,
        paths: usize,
        pose: Pose,
        t: f64,
        dt: f64,
    ) -> Self {
        let waves = waves_of(field);
        let lines = layout.lines();
        let per_line = lines.first().map_or(0, |l| l.end - l.start);
        let uniform = lines.first().and_then(|l| l.uniform).filter(|_| {
            lines
                .iter()
                .all(|l| l.end - l.start == per_line && l.uniform == lines[0].uniform)
        });
        let n = waves.len();
        let (mut re0, mut im0) = (vec![0.0; n], vec![0.0; n]);
        let first = uniform.map_or(0.0, |u| u.0);
        let p0 = first_probe(pose, first);
        if uniform.is_some() {
            for (i, w) in waves.iter().enumerate() {
                let (s, c) = (w.omega * t - (w.kx * p0[0] + w.ky * p0[1]) + w.phase).sin_cos();
                re0[i] = w.amplitude * c;
                im0[i] = w.amplitude * s;
            }
        }
        Self {
            k: layout.len(),
            dt,
            uniform,
            per_line,
            ys: lines.iter().map(|l| l.y).collect(),
            offsets: layout.offsets.clone(),
            lines,
            wdt: waves.iter().map(|w| w.omega * dt).collect(),
            kx: waves.iter().map(|w| w.kx).collect(),
            ky: waves.iter().map(|w| w.ky).collect(),
            waves,
            re: re0.repeat(paths),
            im: im0.repeat(paths),
            p0: vec![p0; paths],
            t: vec![t; paths],
            rr: vec![0.0; n],
            ri: vec![0.0; n],
            cr: vec![0.0; n],
            ci: vec![0.0; n],
        }
    }

    /// Moves path `path` one step `dt` on, to `pose`, and writes its probes' elevations (m)
    /// into `out` (length K).
    pub fn advance(&mut self, path: usize, pose: Pose, out: &mut [f64]) {
        debug_assert_eq!(out.len(), self.k);
        self.t[path] += self.dt;
        let Some((first, step)) = self.uniform else {
            sample_waves(
                &self.waves,
                &self.offsets,
                &self.lines,
                pose,
                self.t[path],
                out,
            );
            return;
        };
        let n = self.waves.len();
        let p0 = first_probe(pose, first);
        let d = [p0[0] - self.p0[path][0], p0[1] - self.p0[path][1]];
        self.p0[path] = p0;
        let (s, c) = pose.yaw.sin_cos();
        let row = path * n..(path + 1) * n;
        let args = Args {
            wdt: &self.wdt,
            kx: &self.kx,
            ky: &self.ky,
            re: &mut self.re[row.clone()],
            im: &mut self.im[row],
            rr: &mut self.rr,
            ri: &mut self.ri,
            cr: &mut self.cr,
            ci: &mut self.ci,
            d,
            dir: [c * step, s * step],
            across: [-s, c],
            ys: &self.ys,
            per_line: self.per_line,
            out,
        };
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2 (checked just above).
            unsafe { advance_avx2(args) };
            return;
        }
        advance_body(args);
    }
}

/// The arguments of one step of one path.
struct Args<'a> {
    wdt: &'a [f64],
    kx: &'a [f64],
    ky: &'a [f64],
    re: &'a mut [f64],
    im: &'a mut [f64],
    rr: &'a mut [f64],
    ri: &'a mut [f64],
    cr: &'a mut [f64],
    ci: &'a mut [f64],
    /// The first probe's displacement since the last step (m).
    d: [f64; 2],
    /// The probe spacing along the heading (m, earth axes).
    dir: [f64; 2],
    /// The body y axis in earth axes, the lines' body y (m) and the probes a line.
    across: [f64; 2],
    ys: &'a [f64],
    per_line: usize,
    out: &'a mut [f64],
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn advance_avx2(a: Args<'_>) {
    advance_body(a)
}

/// `(sin a, cos a)` for any `a` with |a| ≲ 10³: reduced to [−π, π], then half the angle by
/// Taylor series to the 17th / 18th power (error < 1e-15 on [−π/2, π/2]) and the double-angle
/// formulas. Branch-free, so a loop of it vectorises.
#[inline(always)]
fn sin_cos_small(a: f64) -> (f64, f64) {
    const TAU_HI: f64 = std::f64::consts::TAU;
    const TAU_LO: f64 = 2.449_293_598_294_706_4e-16;
    const ROUND: f64 = 6_755_399_441_055_744.0; // 1.5 · 2⁵²: adding it rounds to an integer
    let n = (a * (1.0 / TAU_HI) + ROUND) - ROUND;
    let r = (a - n * TAU_HI) - n * TAU_LO;
    let x = 0.5 * r;
    let x2 = x * x;
    // sin x = x (1 − x²/3! + x⁴/5! − …), cos x = 1 − x²/2! + x⁴/4! − …
    let s = x
        * (1.0
            + x2 * (-1.0 / 6.0
                + x2 * (1.0 / 120.0
                    + x2 * (-1.0 / 5040.0
                        + x2 * (1.0 / 362_880.0
                            + x2 * (-1.0 / 39_916_800.0
                                + x2 * (1.0 / 6_227_020_800.0
                                    + x2 * (-1.0 / 1_307_674_368_000.0
                                        + x2 * (1.0 / 355_687_428_096_000.0)))))))));
    let c = 1.0
        + x2 * (-0.5
            + x2 * (1.0 / 24.0
                + x2 * (-1.0 / 720.0
                    + x2 * (1.0 / 40_320.0
                        + x2 * (-1.0 / 3_628_800.0
                            + x2 * (1.0 / 479_001_600.0
                                + x2 * (-1.0 / 87_178_291_200.0
                                    + x2 * (1.0 / 20_922_789_888_000.0
                                        + x2 * (-1.0 / 6_402_373_705_728_000.0)))))))));
    (2.0 * s * c, c * c - s * s)
}

const LANES: usize = 8;

#[inline(always)]
fn advance_body(a: Args<'_>) {
    let n = a.wdt.len();
    // The first probe's phasor moves by e^{i(ω dt − k·Δp₀)}; the probe-to-probe rotation is
    // e^{−i k·dir}.
    for i in 0..n {
        let (s, c) = sin_cos_small(a.wdt[i] - (a.kx[i] * a.d[0] + a.ky[i] * a.d[1]));
        let (x, y) = (a.re[i], a.im[i]);
        a.re[i] = x * c - y * s;
        a.im[i] = x * s + y * c;
        let (s, c) = sin_cos_small(a.kx[i] * a.dir[0] + a.ky[i] * a.dir[1]);
        a.rr[i] = c;
        a.ri[i] = -s;
    }
    let full = n / LANES * LANES;
    for (&y, out) in a.ys.iter().zip(a.out.chunks_exact_mut(a.per_line)) {
        if y == 0.0 {
            a.cr.copy_from_slice(a.re);
            a.ci.copy_from_slice(a.im);
        } else {
            // The line's first probe: the first line's phasor turned by e^{−i k·R(ψ)(0, y)}.
            for i in 0..n {
                let (s, c) = sin_cos_small(-(a.kx[i] * a.across[0] + a.ky[i] * a.across[1]) * y);
                let (x, v) = (a.re[i], a.im[i]);
                a.cr[i] = x * c - v * s;
                a.ci[i] = x * s + v * c;
            }
        }
        walk_line(&mut *a.cr, &mut *a.ci, a.rr, a.ri, full, out);
    }
}

/// Sums the phasors `cr` into each probe of `out` in turn, rotating them by `(rr, ri)` from one
/// probe to the next.
#[inline(always)]
fn walk_line(cr: &mut [f64], ci: &mut [f64], rr: &[f64], ri: &[f64], full: usize, out: &mut [f64]) {
    let n = cr.len();
    for o in out.iter_mut() {
        let mut lanes = [0.0f64; LANES];
        for ((cr, ci), (rr, ri)) in cr[..full]
            .chunks_exact_mut(LANES)
            .zip(ci[..full].chunks_exact_mut(LANES))
            .zip(
                rr[..full]
                    .chunks_exact(LANES)
                    .zip(ri[..full].chunks_exact(LANES)),
            )
        {
            for l in 0..LANES {
                lanes[l] += cr[l];
                let (x, y) = (cr[l], ci[l]);
                cr[l] = x * rr[l] - y * ri[l];
                ci[l] = x * ri[l] + y * rr[l];
            }
        }
        let mut sum = lanes.iter().sum::<f64>();
        for i in full..n {
            sum += cr[i];
            let (x, y) = (cr[i], ci[i]);
            cr[i] = x * rr[i] - y * ri[i];
            ci[i] = x * ri[i] + y * rr[i];
        }
        *o = sum;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::waves::{Depth, SeaConfig, Spectrum, realise};

    #[test]
    fn the_small_angle_sin_cos_is_accurate_over_its_range() {
        let mut worst: f64 = 0.0;
        for i in -20_000..=20_000 {
            let a = i as f64 * 0.013_7;
            let (s, c) = sin_cos_small(a);
            worst = worst.max((s - a.sin()).abs()).max((c - a.cos()).abs());
        }
        assert!(worst < 1e-13, "{worst}");
    }

    /// Members wandering apart over 120 steps (speed, drift and a yaw oscillation of their
    /// own): the sampler gives the direct sum's elevations at every step and probe.
    #[test]
    fn paths_sampled_step_by_step_equal_the_direct_sum() {
        let sea = SeaConfig::new(Spectrum::Bretschneider { hs: 7.5, tp: 15.0 }, 135.0);
        let field = realise(&sea, 0.2, 5).unwrap();
        let layouts = [
            ProbeLayout::paper(27, 15.0, Depth::Deep).unwrap(),
            ProbeLayout::centreline(vec![-100.0, -3.0, 0.0, 40.0, 170.0]),
            // A grid (the fast path's lines) and a grid of unequal lines (the direct sum).
            ProbeLayout::grid(21, -160.0, 160.0, 3, 30.0).unwrap(),
            ProbeLayout {
                offsets: vec![-50.0, 0.0, 50.0, -20.0, 20.0],
                lateral: vec![-10.0, -10.0, -10.0, 15.0, 15.0],
            },
        ];
        for layout in &layouts {
            let (paths, steps, dt, t0) = (3, 120, 0.5, 812.25);
            let start = Pose {
                x: 2500.0,
                y: -400.0,
                yaw: 0.2,
            };
            let mut s = PathSampler::new(&field, layout, paths, start, t0, dt);
            let mut out = vec![0.0; layout.len()];
            let mut worst: f64 = 0.0;
            for h in 1..=steps {
                let t = t0 + h as f64 * dt;
                for p in 0..paths {
                    let tau = h as f64 * dt;
                    let pose = Pose {
                        x: start.x + (10.0 + p as f64) * tau,
                        y: start.y + 0.3 * p as f64 * tau + (0.4 * tau).sin(),
                        yaw: start.yaw + 0.03 * (0.7 * tau + p as f64).sin() + 0.002 * tau,
                    };
                    s.advance(p, pose, &mut out);
                    let want = super::super::elevations_f64(&field, layout, &[pose], &[t]).unwrap();
                    for (a, b) in out.iter().zip(&want) {
                        worst = worst.max((a - b).abs());
                    }
                }
            }
            assert!(worst < 1e-9, "K = {}: {worst} m", layout.len());
        }
    }
}
