//! Monte Carlo dropout inference in plain Rust (f32), one tick at a time, for the daemon and
//! offline evaluation alike.
//!
//! An [`EnsembleState`] holds h and C of every layer: layer 1's state is common to all members
//! (dropout comes after it, so its input is the same for all), the deeper layers' states are per
//! member. Each member draws its own dropout masks from its own ChaCha8 generator, seeded from
//! `(seed, member)`, with new masks every step and every layer, Bernoulli(1 − p) scaled by
//! 1/(1 − p) (Keras' `Dropout` after an LSTM layer with dropout active at prediction). The state
//! is `Clone` (forecast rollouts) and serde-serialisable (keyframes). Deterministic mode turns
//! dropout off (every member then equals the plain forward pass). Owns no I/O and no scaling
//! beyond [`to_physical`].

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::kernels;
use super::lstm::fill_dropout_mask;
use super::{ModelError, Spec, Weights};
use crate::features::Scaler;

/// Weights laid out for stepping: transposed so the products are row × matrix.
#[derive(Debug, Clone)]
pub struct Prepared {
    pub spec: Spec,
    /// Per layer `W_ihᵀ` `[in × 4H]`.
    w_ih_t: Vec<Vec<f32>>,
    /// Per layer `W_hhᵀ` `[H × 4H]`.
    w_hh_t: Vec<Vec<f32>>,
    /// Per layer `b_ih + b_hh` `[4H]`.
    bias: Vec<Vec<f32>>,
    /// `head.weightᵀ` `[H × outputs]`.
    head_w_t: Vec<f32>,
    head_b: Vec<f32>,
    /// Per layer `[W_ihᵀ; W_hhᵀ]` `[(in + H) × 4H]`: one product per layer and step in
    /// [`rollout`] (input and recurrent projections fused).
    w_cat_t: Vec<Vec<f32>>,
}

impl Prepared {
    pub fn new(w: &Weights) -> Self {
        let s = w.spec;
        let h4 = 4 * s.hidden;
        Prepared {
            spec: s,
            w_ih_t: (0..s.layers)
                .map(|k| kernels::transpose(&w.layers[k].w_ih, h4, s.layer_input(k)))
                .collect(),
            w_hh_t: w
                .layers
                .iter()
                .map(|l| kernels::transpose(&l.w_hh, h4, s.hidden))
                .collect(),
            bias: w
                .layers
                .iter()
                .map(|l| l.b_ih.iter().zip(&l.b_hh).map(|(a, b)| a + b).collect())
                .collect(),
            head_w_t: kernels::transpose(&w.head_w, s.outputs, s.hidden),
            head_b: w.head_b.clone(),
            w_cat_t: (0..s.layers)
                .map(|k| {
                    let mut m = kernels::transpose(&w.layers[k].w_ih, h4, s.layer_input(k));
                    m.extend(kernels::transpose(&w.layers[k].w_hh, h4, s.hidden));
                    m
                })
                .collect(),
        }
    }
}

/// Whether dropout is active at inference.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    /// MC dropout with the model's dropout probability.
    MonteCarlo,
    /// Dropout off: the plain forward pass (for parity and nowcasts without uncertainty).
    Deterministic,
}

/// A ChaCha8 generator as plain data (seed, stream, word position).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct RngState {
    pub seed: [u8; 32],
    pub stream: u64,
    /// Position in 32-bit words, as two u64 halves (high, low) so every JSON reader keeps it.
    pub word_pos: [u64; 2],
}

impl RngState {
    pub fn capture(r: &ChaCha8Rng) -> Self {
        let wp = r.get_word_pos();
        RngState {
            seed: r.get_seed(),
            stream: r.get_stream(),
            word_pos: [(wp >> 64) as u64, wp as u64],
        }
    }
    pub fn restore(&self) -> ChaCha8Rng {
        let mut r = ChaCha8Rng::from_seed(self.seed);
        r.set_stream(self.stream);
        r.set_word_pos(((self.word_pos[0] as u128) << 64) | self.word_pos[1] as u128);
        r
    }
}

mod rng_serde {
    use super::*;
    pub fn serialize<S: serde::Serializer>(v: &[ChaCha8Rng], s: S) -> Result<S::Ok, S::Error> {
        let st: Vec<RngState> = v.iter().map(RngState::capture).collect();
        st.serialize(s)
    }
    pub fn deserialize<'de, D: serde::Deserializer<'de>>(
        d: D,
    ) -> Result<Vec<ChaCha8Rng>, D::Error> {
        let st = Vec::<RngState>::deserialize(d)?;
        Ok(st.iter().map(RngState::restore).collect())
    }
}

/// The generator of member `member` for `seed`: ChaCha8 seeded from `seed`, stream `member`.
pub fn member_rng(seed: u64, member: usize) -> ChaCha8Rng {
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    r.set_stream(member as u64);
    r
}

/// The live state of an ensemble: LSTM states and the members' mask generators.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnsembleState {
    pub spec: Spec,
    pub members: usize,
    pub mode: Mode,
    /// Ticks stepped so far.
    pub ticks: u64,
    /// h per layer: layer 0 `[H]` (common), deeper layers `[members × H]`.
    pub h: Vec<Vec<f32>>,
    /// C per layer, as `h`.
    pub c: Vec<Vec<f32>>,
    #[serde(with = "rng_serde")]
    rngs: Vec<ChaCha8Rng>,
}

impl EnsembleState {
    /// Zero state for `members` members, masks from `seed`.
    pub fn new(spec: &Spec, members: usize, seed: u64, mode: Mode) -> Result<Self, ModelError> {
        spec.validate()?;
        if members == 0 || members > 4096 {
            return Err(ModelError::Input(format!(
                "ensemble: {members} members, expected 1..=4096"
            )));
        }
        let h: Vec<Vec<f32>> = (0..spec.layers)
            .map(|k| vec![0f32; if k == 0 { 1 } else { members } * spec.hidden])
            .collect();
        Ok(EnsembleState {
            spec: *spec,
            members,
            mode,
            ticks: 0,
            c: h.clone(),
            h,
            rngs: (0..members).map(|m| member_rng(seed, m)).collect(),
        })
    }

    /// Checks that a restored state fits `spec` (sizes of every buffer and generator).
    pub fn check(&self, spec: &Spec) -> Result<(), ModelError> {
        let bad = |m: String| Err(ModelError::Input(format!("ensemble state: {m}")));
        if self.spec != *spec {
            return bad(format!("spec {:?}, model has {:?}", self.spec, spec));
        }
        if self.h.len() != spec.layers || self.c.len() != spec.layers {
            return bad(format!(
                "{} layer states, expected {}",
                self.h.len(),
                spec.layers
            ));
        }
        for k in 0..spec.layers {
            let n = if k == 0 { 1 } else { self.members } * spec.hidden;
            if self.h[k].len() != n || self.c[k].len() != n {
                return bad(format!(
                    "layer {k}: state length {}, expected {n}",
                    self.h[k].len()
                ));
            }
        }
        if self.rngs.len() != self.members {
            return bad(format!(
                "{} generators for {} members",
                self.rngs.len(),
                self.members
            ));
        }
        Ok(())
    }

    fn draw_masks(&mut self, out: &mut [f32]) {
        let hid = self.spec.hidden;
        let p = self.spec.dropout;
        for (m, r) in self.rngs.iter_mut().enumerate() {
            fill_dropout_mask(r, p, &mut out[m * hid..(m + 1) * hid]);
        }
    }
}

/// Advances the ensemble by one tick with inputs `x_t` (`[input]`, standardised); returns the
/// members' outputs `[members × outputs]` (standardised units).
pub fn step(state: &mut EnsembleState, w: &Prepared, x_t: &[f32]) -> Result<Vec<f32>, ModelError> {
    let s = w.spec;
    if state.spec != s {
        return Err(ModelError::Input(format!(
            "ensemble step: state for {:?}, weights for {:?}",
            state.spec, s
        )));
    }
    if x_t.len() != s.input {
        return Err(ModelError::Input(format!(
            "ensemble step: {} inputs, expected {}",
            x_t.len(),
            s.input
        )));
    }
    let (hid, n) = (s.hidden, state.members);
    let mc = state.mode == Mode::MonteCarlo && s.dropout > 0.0;
    let mut inp: Vec<f32> = x_t.to_vec();
    let mut rows = 1;
    let mut mask = vec![0f32; n * hid];
    for k in 0..s.layers {
        let in_w = s.layer_input(k);
        let mut pre: Vec<f32> = Vec::with_capacity(rows * 4 * hid);
        for _ in 0..rows {
            pre.extend_from_slice(&w.bias[k]);
        }
        kernels::matmul_acc_par(&mut pre, &inp, &w.w_ih_t[k], rows, in_w, 4 * hid);
        kernels::matmul_acc_par(&mut pre, &state.h[k], &w.w_hh_t[k], rows, hid, 4 * hid);
        let mut tanh_c = vec![0f32; rows * hid];
        kernels::gates_fwd(
            &mut pre,
            &mut state.c[k],
            &mut tanh_c,
            &mut state.h[k],
            rows,
            hid,
        );
        // Dropout after the layer, per member: layer 0's common output fans out to the members.
        let mut next = vec![0f32; n * hid];
        for m in 0..n {
            let src = if rows == 1 { 0 } else { m };
            next[m * hid..(m + 1) * hid].copy_from_slice(&state.h[k][src * hid..(src + 1) * hid]);
        }
        if mc {
            state.draw_masks(&mut mask);
            for (v, f) in next.iter_mut().zip(&mask) {
                *v *= f;
            }
        }
        inp = next;
        rows = n;
    }
    let mut out = Vec::with_capacity(n * s.outputs);
    for _ in 0..n {
        out.extend_from_slice(&w.head_b);
    }
    kernels::matmul_acc(&mut out, &inp, &w.head_w_t, n, hid, s.outputs);
    state.ticks += 1;
    Ok(out)
}

/// Mean and standard deviation (population, over members) per step and output.
#[derive(Debug, Clone, PartialEq)]
pub struct Prediction {
    pub steps: usize,
    pub outputs: usize,
    /// `[steps × outputs]`
    pub mean: Vec<f32>,
    /// `[steps × outputs]`
    pub std: Vec<f32>,
}

/// Runs a whole sequence `x` (`[steps × input]`, standardised) through an ensemble of
/// `members` from a zero state; mean and std in standardised units.
pub fn predict_sequence(
    w: &Prepared,
    x: &[f32],
    steps: usize,
    members: usize,
    seed: u64,
    mode: Mode,
) -> Result<Prediction, ModelError> {
    let s = w.spec;
    if x.len() != steps * s.input {
        return Err(ModelError::Input(format!(
            "predict: {} input values, expected steps {steps} × input {}",
            x.len(),
            s.input
        )));
    }
    let mut st = EnsembleState::new(&s, members, seed, mode)?;
    run(&mut st, w, x, steps)
}

/// Steps `state` through `x` (`[steps × input]`, standardised): the members' mean and std per
/// step. The live state for nowcasts ([`predict_sequence`]) and a copy of it for forecast
/// rollouts (`state.clone()` keeps the live one and its mask generators untouched).
pub fn run(
    state: &mut EnsembleState,
    w: &Prepared,
    x: &[f32],
    steps: usize,
) -> Result<Prediction, ModelError> {
    let s = w.spec;
    if x.len() != steps * s.input {
        return Err(ModelError::Input(format!(
            "run: {} input values, expected steps {steps} × input {}",
            x.len(),
            s.input
        )));
    }
    let o = s.outputs;
    let mut mean = vec![0f32; steps * o];
    let mut std = vec![0f32; steps * o];
    for t in 0..steps {
        let y = step(state, w, &x[t * s.input..(t + 1) * s.input])?;
        summarise(
            &y,
            state.members,
            &mut mean[t * o..(t + 1) * o],
            &mut std[t * o..(t + 1) * o],
        );
    }
    Ok(Prediction {
        steps,
        outputs: o,
        mean,
        std,
    })
}

/// Mean and population std over `members` of the members' outputs `y` (`[members × outputs]`,
/// `outputs = mean.len()`), in f32, members summed in order.
pub fn summarise(y: &[f32], members: usize, mean: &mut [f32], std: &mut [f32]) {
    let (o, nf) = (mean.len(), members as f32);
    for d in 0..o {
        let mu = (0..members).map(|m| y[m * o + d]).sum::<f32>() / nf;
        let var = (0..members)
            .map(|m| (y[m * o + d] - mu).powi(2))
            .sum::<f32>()
            / nf;
        mean[d] = mu;
        std[d] = var.sqrt();
    }
}

/// Maps a prediction to physical units with the label scaler: `mean·σ + μ`, `std·σ`.
pub fn to_physical(p: &Prediction, scaler: &Scaler) -> Result<(Vec<f64>, Vec<f64>), ModelError> {
    let o = p.outputs;
    if scaler.mean.len() != o || scaler.std.len() != o {
        return Err(ModelError::Input(format!(
            "to_physical: scaler has {} means and {} stds for {o} outputs",
            scaler.mean.len(),
            scaler.std.len()
        )));
    }
    let mean = p
        .mean
        .iter()
        .enumerate()
        .map(|(i, &v)| v as f64 * scaler.std[i % o] + scaler.mean[i % o])
        .collect();
    let std = p
        .std
        .iter()
        .enumerate()
        .map(|(i, &v)| v as f64 * scaler.std[i % o])
        .collect();
    Ok((mean, std))
}

/// `out[m×n] += a[m×k] · b[k×n]` (row-major) with the `gemm` crate on the rayon pool.
fn gemm_acc(out: &mut [f32], a: &[f32], b: &[f32], m: usize, k: usize, n: usize) {
    assert!(out.len() >= m * n && a.len() >= m * k && b.len() >= k * n);
    // Threads only for big products: for the tick's (N ≤ 128) × 500 × 1000 the split costs
    // more than it gains (measured: N = 32, H = 120 p50 200 ms on two threads, 151 ms on one).
    let par = match rayon::current_num_threads() {
        t if t > 1 && m * k * n >= 1 << 27 => gemm::Parallelism::Rayon(t),
        _ => gemm::Parallelism::None,
    };
    // SAFETY: the slices hold the m×n, m×k and k×n row-major matrices (asserted above), out
    // does not alias a or b (distinct borrows).
    unsafe {
        gemm::gemm(
            m,
            n,
            k,
            out.as_mut_ptr(),
            1,
            n as isize,
            true,
            a.as_ptr(),
            1,
            k as isize,
            b.as_ptr(),
            1,
            n as isize,
            1.0,
            1.0,
            false,
            false,
            false,
            par,
        );
    }
}

/// The forecast: a copy of `state` rolled forward over `x` (`[steps × input]`, standardised,
/// all known in advance), leaving `state` (and its generators) untouched. The same
/// computation as [`run`] on `state.clone()` (masks drawn in the same order), arranged for
/// speed: layer 1 is common to all members and its input projection is one product over
/// all steps; each deeper layer is one fused product `[inp | h] · [W_ihᵀ; W_hhᵀ]` per step
/// (the `gemm` crate). Equal to [`run`] up to float summation order (tested to 1e-5).
pub fn rollout(
    state: &EnsembleState,
    w: &Prepared,
    x: &[f32],
    steps: usize,
) -> Result<Prediction, ModelError> {
    let s = w.spec;
    if state.spec != s {
        return Err(ModelError::Input(format!(
            "rollout: state for {:?}, weights for {:?}",
            state.spec, s
        )));
    }
    if x.len() != steps * s.input {
        return Err(ModelError::Input(format!(
            "rollout: {} input values, expected steps {steps} × input {}",
            x.len(),
            s.input
        )));
    }
    let mut st = state.clone();
    let (hid, n, o) = (s.hidden, st.members, s.outputs);
    let h4 = 4 * hid;
    let mc = st.mode == Mode::MonteCarlo && s.dropout > 0.0;
    // Layer 1's input projection for every step at once.
    let mut pre0 = Vec::with_capacity(steps * h4);
    for _ in 0..steps {
        pre0.extend_from_slice(&w.bias[0]);
    }
    gemm_acc(&mut pre0, x, &w.w_ih_t[0], steps, s.input, h4);
    let mut mean = vec![0f32; steps * o];
    let mut std = vec![0f32; steps * o];
    let mut mask = vec![0f32; n * hid];
    let mut tanh_c = vec![0f32; n * hid];
    let widest = (1..s.layers)
        .map(|k| s.layer_input(k) + hid)
        .max()
        .unwrap_or(0);
    let mut cat = vec![0f32; n * widest];
    let mut pre = vec![0f32; n * h4];
    let mut inp = vec![0f32; n * hid];
    let mut y = vec![0f32; n * o];
    for t in 0..steps {
        // Layer 1: one row, common to all members.
        let p0 = &mut pre0[t * h4..(t + 1) * h4];
        kernels::matmul_acc(p0, &st.h[0], &w.w_hh_t[0], 1, hid, h4);
        kernels::gates_fwd(p0, &mut st.c[0], &mut tanh_c[..hid], &mut st.h[0], 1, hid);
        for m in 0..n {
            inp[m * hid..(m + 1) * hid].copy_from_slice(&st.h[0]);
        }
        if mc {
            st.draw_masks(&mut mask);
            inp.iter_mut().zip(&mask).for_each(|(v, f)| *v *= f);
        }
        for k in 1..s.layers {
            let in_w = s.layer_input(k);
            let width = in_w + hid;
            for m in 0..n {
                let row = &mut cat[m * width..(m + 1) * width];
                row[..in_w].copy_from_slice(&inp[m * in_w..(m + 1) * in_w]);
                row[in_w..].copy_from_slice(&st.h[k][m * hid..(m + 1) * hid]);
            }
            for m in 0..n {
                pre[m * h4..(m + 1) * h4].copy_from_slice(&w.bias[k]);
            }
            gemm_acc(&mut pre, &cat, &w.w_cat_t[k], n, width, h4);
            kernels::gates_fwd(&mut pre, &mut st.c[k], &mut tanh_c, &mut st.h[k], n, hid);
            inp.copy_from_slice(&st.h[k]);
            if mc {
                st.draw_masks(&mut mask);
                inp.iter_mut().zip(&mask).for_each(|(v, f)| *v *= f);
            }
        }
        for m in 0..n {
            y[m * o..(m + 1) * o].copy_from_slice(&w.head_b);
        }
        kernels::matmul_acc(&mut y, &inp, &w.head_w_t, n, hid, o);
        summarise(
            &y,
            n,
            &mut mean[t * o..(t + 1) * o],
            &mut std[t * o..(t + 1) * o],
        );
    }
    Ok(Prediction {
        steps,
        outputs: o,
        mean,
        std,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng;

    #[test]
    fn rollout_equals_stepping_a_copy() {
        let spec = Spec {
            input: 5,
            hidden: 24,
            layers: 3,
            dropout: 0.25,
            outputs: 6,
        };
        let w = Prepared::new(&Weights::init(&spec, 4).unwrap());
        let mut r = member_rng(9, 0);
        let x: Vec<f32> = (0..40 * 5).map(|_| r.random_range(-1.0..1.0)).collect();
        for mode in [Mode::MonteCarlo, Mode::Deterministic] {
            let mut live = EnsembleState::new(&spec, 7, 3, mode).unwrap();
            run(&mut live, &w, &x[..10 * 5], 10).unwrap();
            let before = live.clone();
            let fast = rollout(&live, &w, &x[10 * 5..], 30).unwrap();
            assert_eq!(live, before, "rollout must not touch the live state");
            let slow = run(&mut live.clone(), &w, &x[10 * 5..], 30).unwrap();
            for (a, b) in fast
                .mean
                .iter()
                .zip(&slow.mean)
                .chain(fast.std.iter().zip(&slow.std))
            {
                assert!(
                    (a - b).abs() <= 1e-5 * (1.0 + b.abs()),
                    "{a} vs {b} ({mode:?})"
                );
            }
        }
    }
}
