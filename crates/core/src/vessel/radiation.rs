//! Radiation with memory and linear diffraction from a BEM database: the Cummins equation's
//! infinite-frequency added mass and retardation kernels, and the diffraction force per wave
//! component (the approach of WEC-Sim and xdyn).
//!
//! ```text
//! (M + A∞) ν̇ + ∫₀ᵗ K(t − τ) ν(τ) dτ = F_FK+hydrostatics + F_diffraction + F_other
//! K(t) = (2/π) ∫₀^∞ B(ω) cos(ω t) dω
//! ```
//!
//! `B(ω)` is the database's between its first and last frequency, tapered linearly to zero
//! at ω = 0 below it (B vanishes in the long-wave limit) and continued as `B(ω_N) (ω_N/ω)³`
//! above it up to [`TAIL_END`]; the kernel is cut at [`KERNEL_LENGTH`] s with a half-cosine
//! over its last quarter. The diffraction force of a component of amplitude `a` is
//! `a |X_D(ω, β)| cos(χ + arg X_D)` with `χ` the component's phase at the CG, `X_D` the total
//! excitation less the Froude–Krylov part (the simulator integrates that one over the
//! instantaneous hull), interpolated in frequency and heading, tapered to zero between the
//! database's last frequency and [`DIFFRACTION_END`], and from the first to ω = 0.
//!
//! Surge keeps the constant coefficients of `[radiation]` (its wave radiation is small and
//! the resistance and propulsion model owns it); the other five DoFs and their couplings take
//! A(∞), the kernels and the diffraction. At forward speed the zero-speed coefficients are
//! used at the wave frequency of each component with its phase at the moving CG (encounter
//! frequency); the speed terms of the radiation (A, B ∝ U) are left out.

use super::bem::{BemDatabase, Phasor, lerp};

/// Length of the retardation kernels (s).
pub const KERNEL_LENGTH: f64 = 60.0;
/// Where the B(ω) tail ends (rad/s).
pub const TAIL_END: f64 = 12.0;
/// Above the database's frequencies the diffraction force falls linearly to zero here (rad/s).
pub const DIFFRACTION_END: f64 = 2.4;

/// The retardation kernels sampled at one step, and A(∞).
#[derive(Debug, Clone)]
pub struct Memory {
    /// Sample interval (s).
    pub dt: f64,
    /// `K(j dt)`, `[j][i][k]` (force i from velocity k), j = 0 … taps − 1.
    pub kernel: Vec<[[f64; 6]; 6]>,
    /// Only the (i, k) pairs with a kernel that matters (the others are zero by symmetry).
    pairs: Vec<(usize, usize)>,
    /// The infinite-frequency added mass that goes with these kernels: the database's plus
    /// the mean, over its frequencies from [`CONSISTENT_FROM`] up, of what the kernels' own
    /// `A(ω) − A∞` leaves of the database's (a near-constant offset: the B(ω) tail beyond the
    /// data moves every `A(ω)` by about the same amount). With it the kernels give back the
    /// database's A(ω) in the wave band, not only its B(ω).
    pub added_mass_infinite: [[f64; 6]; 6],
}

/// The lowest frequency (rad/s) of the band where A(∞) is made consistent with the kernels.
pub const CONSISTENT_FROM: f64 = 0.3;

/// `B(ω)` of the database, extended below and above its range (see the module doc).
fn damping_at(db: &BemDatabase, omega: f64, i: usize, k: usize) -> f64 {
    let w = &db.omegas;
    let n = w.len();
    if omega <= w[0] {
        return db.damping[0][i][k] * omega / w[0];
    }
    if omega >= w[n - 1] {
        return db.damping[n - 1][i][k] * (w[n - 1] / omega).powi(3);
    }
    let j = w.partition_point(|x| *x <= omega).clamp(1, n - 1);
    let f = (omega - w[j - 1]) / (w[j] - w[j - 1]);
    db.damping[j - 1][i][k] + f * (db.damping[j][i][k] - db.damping[j - 1][i][k])
}

impl Memory {
    /// Samples the kernels at `dt` (s).
    pub fn new(db: &BemDatabase, dt: f64) -> Self {
        let taps = (KERNEL_LENGTH / dt).round() as usize + 1;
        // Quadrature of the cosine transform: a fine uniform grid (the kernel is wanted to
        // 60 s, so dω must resolve cos(ω 60 s): 0.005 rad/s gives 21 points per period).
        let dw = 0.005;
        let nw = (TAIL_END / dw).round() as usize;
        let omegas: Vec<f64> = (0..=nw).map(|m| m as f64 * dw).collect();
        let weight = |m: usize| if m == 0 || m == nw { 0.5 * dw } else { dw };
        let scale = db
            .damping
            .iter()
            .flatten()
            .flatten()
            .fold(0.0f64, |a, b| a.max(b.abs()));
        // Surge stays with the constant coefficients (its radiation is small, and a memory on
        // the forward speed would need the steady part taken out): DoFs 1..5 only.
        let mut pairs = Vec::new();
        for i in 1..6 {
            for k in 1..6 {
                let big = db.damping.iter().any(|b| b[i][k].abs() > 1e-9 * scale);
                if big {
                    pairs.push((i, k));
                }
            }
        }
        let b: Vec<Vec<f64>> = pairs
            .iter()
            .map(|&(i, k)| omegas.iter().map(|&w| damping_at(db, w, i, k)).collect())
            .collect();
        // Σ_m w_m B(ω_m) cos(ω_m j dt), the cosine advanced by one rotation per tap.
        let mut kernel = vec![[[0.0; 6]; 6]; taps];
        for m in 0..=nw {
            let (s1, c1) = (omegas[m] * dt).sin_cos();
            let (mut c, mut s) = (1.0, 0.0);
            let bm: Vec<f64> = b.iter().map(|b| weight(m) * b[m]).collect();
            for kj in kernel.iter_mut() {
                for (p, &(i, k)) in pairs.iter().enumerate() {
                    kj[i][k] += bm[p] * c;
                }
                (c, s) = (c * c1 - s * s1, s * c1 + c * s1);
            }
        }
        for (j, kj) in kernel.iter_mut().enumerate() {
            let t = j as f64 * dt;
            let x = (t / KERNEL_LENGTH - 0.75) / 0.25;
            let window = if x <= 0.0 {
                1.0
            } else {
                0.5 + 0.5 * (std::f64::consts::PI * x.min(1.0)).cos()
            };
            for &(i, k) in &pairs {
                kj[i][k] *= 2.0 / std::f64::consts::PI * window;
            }
        }
        let mut memory = Self {
            dt,
            kernel,
            pairs,
            added_mass_infinite: db.added_mass_infinite,
        };
        let band: Vec<usize> = (0..db.omegas.len())
            .filter(|&j| db.omegas[j] >= CONSISTENT_FROM)
            .collect();
        for &(i, k) in &memory.pairs.clone() {
            let offset = band
                .iter()
                .map(|&j| {
                    let from_kernel = memory.frequency_response(db.omegas[j], i, k).0;
                    db.added_mass[j][i][k] - db.added_mass_infinite[i][k] - from_kernel
                })
                .sum::<f64>()
                / band.len().max(1) as f64;
            memory.added_mass_infinite[i][k] += offset;
        }
        memory
    }

    /// The memory force `∫ K(t − τ) ν(τ) dτ` by the trapezoidal rule: the part of the
    /// past steps (`history`, most recent first, `history[0]` one step ago), which stays the
    /// same over a step's stages; [`Memory::current`] adds the current velocity's.
    pub fn past(&self, history: &History) -> [f64; 6] {
        let mut f = [0.0; 6];
        for (j, v) in history.iter().enumerate() {
            let Some(kj) = self.kernel.get(j + 1) else {
                break;
            };
            let w = if j + 2 == self.kernel.len() { 0.5 } else { 1.0 };
            for &(i, k) in &self.pairs {
                f[i] += w * kj[i][k] * v[k];
            }
        }
        f.map(|x| x * self.dt)
    }

    /// `past` plus the current velocity `now`'s half-weight term: the whole memory force.
    pub fn current(&self, past: &[f64; 6], now: &[f64; 6]) -> [f64; 6] {
        let mut f = *past;
        let k0 = &self.kernel[0];
        for &(i, k) in &self.pairs {
            f[i] += 0.5 * self.dt * k0[i][k] * now[k];
        }
        f
    }

    /// The added mass and damping this kernel implies at `omega` (rad/s), relative to A(∞):
    /// `A(ω) − A(∞) = −(1/ω) ∫ K sin ωt dt`, `B(ω) = ∫ K cos ωt dt` (checks the transform).
    pub fn frequency_response(&self, omega: f64, i: usize, k: usize) -> (f64, f64) {
        let (mut a, mut b) = (0.0, 0.0);
        let n = self.kernel.len();
        for (j, kj) in self.kernel.iter().enumerate() {
            let t = j as f64 * self.dt;
            let w = if j == 0 || j + 1 == n { 0.5 } else { 1.0 } * self.dt;
            a -= w * kj[i][k] * (omega * t).sin() / omega;
            b += w * kj[i][k] * (omega * t).cos();
        }
        (a, b)
    }

    /// Number of past steps the memory needs.
    pub fn taps(&self) -> usize {
        self.kernel.len() - 1
    }
}

/// The past body velocities, most recent first, as many as the kernel needs.
#[derive(Debug, Clone, Default)]
pub struct History {
    ring: std::collections::VecDeque<[f64; 6]>,
    cap: usize,
}

impl History {
    pub fn new(cap: usize) -> Self {
        Self {
            ring: std::collections::VecDeque::with_capacity(cap + 1),
            cap,
        }
    }
    /// Records the velocity at the step just completed.
    pub fn push(&mut self, v: [f64; 6]) {
        self.ring.push_front(v);
        self.ring.truncate(self.cap);
    }
    fn iter(&self) -> impl Iterator<Item = &[f64; 6]> {
        self.ring.iter()
    }
}

/// The diffraction force table `X_D(ω, β)` per unit wave amplitude, `[ω][heading][dof]`.
#[derive(Debug, Clone)]
pub struct Diffraction {
    omegas: Vec<f64>,
    headings: Vec<f64>,
    table: Vec<Vec<[Phasor; 6]>>,
}

/// The diffraction table of one frequency: `[heading][dof]`, already interpolated in ω and
/// tapered ([`Diffraction::at_frequency`]); [`Column::at`] interpolates in heading.
#[derive(Debug, Clone)]
pub struct Column<'a> {
    headings: &'a [f64],
    values: Vec<[Phasor; 6]>,
}

impl Diffraction {
    pub fn new(db: &BemDatabase) -> Self {
        Self {
            omegas: db.omegas.clone(),
            headings: db.headings_deg.iter().map(|h| h.to_radians()).collect(),
            table: db.diffraction.clone(),
        }
    }

    /// The table at `omega` (rad/s): linear in ω on the complex values, tapered to zero
    /// from the first frequency down to 0 and from the last up to [`DIFFRACTION_END`].
    pub fn at_frequency(&self, omega: f64) -> Column<'_> {
        let w = &self.omegas;
        let n = w.len();
        let (j, f, taper) = if omega <= w[0] {
            (1, 0.0, (omega / w[0]).max(0.0))
        } else if omega >= w[n - 1] {
            let t = ((DIFFRACTION_END - omega) / (DIFFRACTION_END - w[n - 1])).clamp(0.0, 1.0);
            (n - 1, 1.0, t)
        } else {
            let j = w.partition_point(|x| *x <= omega).clamp(1, n - 1);
            (j, (omega - w[j - 1]) / (w[j] - w[j - 1]), 1.0)
        };
        let values = (0..self.headings.len())
            .map(|h| {
                std::array::from_fn(|d| {
                    let p = lerp(self.table[j - 1][h][d], self.table[j][h][d], f);
                    Phasor {
                        re: p.re * taper,
                        im: p.im * taper,
                    }
                })
            })
            .collect();
        Column {
            headings: &self.headings,
            values,
        }
    }

    /// `X_D` at `omega` (rad/s) and relative heading `beta` (rad); see [`Column::at`].
    pub fn at(&self, omega: f64, beta: f64) -> [Phasor; 6] {
        self.at_frequency(omega).at(beta)
    }
}

impl Column<'_> {
    /// `X_D` at relative heading `beta` (rad, where the waves come from, 0 head seas, any
    /// angle): linear in β, the port side (β in (π, 2π)) by mirroring the starboard one
    /// (sway, roll and yaw change sign).
    pub fn at(&self, beta: f64) -> [Phasor; 6] {
        let b = beta.rem_euclid(std::f64::consts::TAU);
        let (b, mirror) = if b > std::f64::consts::PI {
            (std::f64::consts::TAU - b, true)
        } else {
            (b, false)
        };
        let h = self.headings;
        let m = h.len();
        let (l, g) = if m == 1 {
            (0, 0.0)
        } else {
            let l = h.partition_point(|x| *x <= b).clamp(1, m - 1);
            (l - 1, ((b - h[l - 1]) / (h[l] - h[l - 1])).clamp(0.0, 1.0))
        };
        let l1 = (l + 1).min(m - 1);
        std::array::from_fn(|d| {
            let mut p = lerp(self.values[l][d], self.values[l1][d], g);
            if mirror && matches!(d, 1 | 3 | 5) {
                p.re = -p.re;
                p.im = -p.im;
            }
            p
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn db() -> BemDatabase {
        BemDatabase::parse(
            include_str!("../../../../docs/simulator/bem/capytaine-5415-equilibrium.json"),
            "capytaine-5415-equilibrium.json",
        )
        .unwrap()
    }

    /// The kernels, transformed back, give the database's B(ω) and A(ω) − A(∞): the
    /// extensions, the cut and the window change little in the band the waves excite.
    #[test]
    fn the_kernels_give_back_the_database_coefficients() {
        let db = db();
        let memory = Memory::new(&db, 0.125);
        for (i, k, name) in [
            (2, 2, "33"),
            (4, 4, "55"),
            (2, 4, "35"),
            (1, 1, "22"),
            (5, 5, "66"),
        ] {
            let peak_b = db.damping.iter().map(|b| b[i][k].abs()).fold(0.0, f64::max);
            let peak_a = db
                .added_mass
                .iter()
                .map(|a| (a[i][k] - db.added_mass_infinite[i][k]).abs())
                .fold(0.0, f64::max);
            for (j, &w) in db.omegas.iter().enumerate() {
                if !(0.4..=1.4).contains(&w) {
                    continue;
                }
                let (a, b) = memory.frequency_response(w, i, k);
                let a_db = db.added_mass[j][i][k] - memory.added_mass_infinite[i][k];
                let b_db = db.damping[j][i][k];
                assert!(
                    (b - b_db).abs() < 0.05 * peak_b,
                    "B{name}({w}) = {b:.4e} from the kernel, {b_db:.4e} in the database"
                );
                assert!(
                    (a - a_db).abs() < 0.03 * peak_a.max(0.02 * db.added_mass_infinite[i][i]),
                    "A{name}({w}) − A∞ = {a:.4e} from the kernel, {a_db:.4e} in the database"
                );
            }
        }
    }

    #[test]
    fn diffraction_from_port_mirrors_starboard() {
        let d = Diffraction::new(&db());
        let s = d.at(0.7, 60f64.to_radians());
        let p = d.at(0.7, 300f64.to_radians());
        for dof in 0..6 {
            let sign = if matches!(dof, 1 | 3 | 5) { -1.0 } else { 1.0 };
            assert!((s[dof].re * sign - p[dof].re).abs() <= 1e-9 * s[dof].norm().max(1.0));
            assert!((s[dof].im * sign - p[dof].im).abs() <= 1e-9 * s[dof].norm().max(1.0));
        }
        assert_eq!(d.at(3.0, 0.0)[2].norm(), 0.0);
    }
}
