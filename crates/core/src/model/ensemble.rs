//! Monte Carlo dropout inference in plain Rust (f32), one tick at a time, for the daemon and
//! offline evaluation alike.
//!
//! An [`EnsembleState`] holds h and C of every layer: layer 1's state is common to all members
//! (dropout comes after it, so its input is the same for all), the deeper layers' states are per
//! member. Each member draws its own dropout masks from its own ChaCha8 generator, seeded from
//! `(seed, member)`, with new masks every step and every layer, Bernoulli(1 − p) scaled by
//! 1/(1 − p) (Keras' `Dropout` after an LSTM layer with dropout active at prediction); a
//! forecast's rollout may instead hold each member's first masks over the horizon
//! ([`RolloutMasks::Held`]: one thinned network per member, coherent trajectories). The state
//! is `Clone` (forecast rollouts) and serde-serialisable (keyframes). Deterministic mode turns
//! dropout off (every member then equals the plain forward pass). Owns no I/O and no scaling
//! beyond [`to_physical`].

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

pub use super::kernels::fused::Split;
use super::kernels::{self, fused};
use super::lstm::fill_dropout_mask;
use super::{ModelError, Spec, Weights};
use crate::features::Scaler;

mod rollout;
use rollout::common_layer1;
pub use rollout::{MemberPrediction, chunk_split, rollout, rollout_closed};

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
    /// Per layer, the fused kernel's packed weights ([`fused::PackedLayer`]).
    packed: Vec<fused::PackedLayer>,
    /// `head.weightᵀ` padded to `[hp × outputs]` (zero rows past H).
    head_w_p: Vec<f32>,
    /// Per layer from the second, for the open-loop rollout's whole-sequence input products
    /// ([`rollout`]): `W_ihᵀ` packed as `[hp × 4·hp]` (gate blocks `hp` wide, zero past H),
    /// the bias in the same blocks, and the layer's recurrence alone (input width 0).
    by_layer: Vec<ByLayer>,
    /// How the fused layer steps use the two cores (default [`Split::Units`]).
    pub split: Split,
    /// The linear path of an `lstm_fir` model (hook: [`super::linear::advance`]).
    pub linear: Option<super::linear::PreparedLinear>,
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
            packed: w
                .layers
                .iter()
                .enumerate()
                .map(|(k, l)| {
                    let b: Vec<f32> = l.b_ih.iter().zip(&l.b_hh).map(|(a, b)| a + b).collect();
                    fused::PackedLayer::new(&l.w_ih, &l.w_hh, &b, s.layer_input(k), s.hidden)
                })
                .collect(),
            head_w_p: {
                let mut m = kernels::transpose(&w.head_w, s.outputs, s.hidden);
                m.resize(fused::padded(s.hidden) * s.outputs, 0.0);
                m
            },
            by_layer: (1..s.layers).map(|k| ByLayer::new(w, k)).collect(),
            split: Split::Units,
            linear: w.linear.as_ref().map(super::linear::PreparedLinear::new),
        }
    }

    /// Padded hidden width of the fused kernel's state rows.
    fn hp(&self) -> usize {
        self.packed.first().map_or(self.spec.hidden, |l| l.hp())
    }
}

/// One layer's weights for a whole sequence's input product ahead of its recurrence.
#[derive(Debug, Clone)]
struct ByLayer {
    /// `W_ihᵀ` `[hp × 4·hp]`, packed for [`kernels::matmul_packed`].
    w_ih: kernels::PackedB,
    /// `b_ih + b_hh` `[4·hp]` in gate blocks.
    bias: Vec<f32>,
    /// `W_hh` alone (input width 0, zero bias): the step adds the precomputed products.
    recurrence: fused::PackedLayer,
}

impl ByLayer {
    fn new(w: &Weights, k: usize) -> Self {
        let (hid, hp) = (w.spec.hidden, fused::padded(w.spec.hidden));
        let (l, input) = (&w.layers[k], w.spec.layer_input(k));
        debug_assert_eq!(
            input, hid,
            "layers from the second take the previous one's h"
        );
        let mut b = vec![0f32; hp * 4 * hp];
        let mut bias = vec![0f32; 4 * hp];
        for g in 0..4 {
            for j in 0..hid {
                let row = g * hid + j;
                bias[g * hp + j] = l.b_ih[row] + l.b_hh[row];
                for i in 0..input {
                    b[i * 4 * hp + g * hp + j] = l.w_ih[row * input + i];
                }
            }
        }
        ByLayer {
            w_ih: kernels::PackedB::new(&b, hp, 4 * hp),
            bias,
            recurrence: fused::PackedLayer::new(&[], &l.w_hh, &vec![0f32; 4 * hid], 0, hid),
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

/// The dropout masks a forecast's members use over the horizon (the nowcast always steps the
/// live state with new masks every step, as in training).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RolloutMasks {
    /// New masks every step: a member's trajectory carries step-to-step dropout noise (the
    /// lag-1 autocorrelation of a member's heave deviation from the mean is 0.11 on the
    /// bundled course-keeping model), so its velocities and accelerations are mostly noise.
    #[default]
    PerStep,
    /// Each member keeps the masks of the rollout's first step over the whole horizon: the
    /// member is one thinned network (Gal & Ghahramani 2016, one mask per sequence), its
    /// trajectory a coherent sample path (lag-1 autocorrelation 0.99), and its spread grows
    /// with lead as its own track drifts.
    Held,
}

impl RolloutMasks {
    /// The name in configs and the calibration block.
    pub fn as_str(self) -> &'static str {
        match self {
            RolloutMasks::PerStep => "per_step",
            RolloutMasks::Held => "held",
        }
    }

    /// The masks named `name`; the error lists the names.
    pub fn parse(name: &str) -> Result<Self, String> {
        match name {
            "per_step" => Ok(RolloutMasks::PerStep),
            "held" => Ok(RolloutMasks::Held),
            _ => Err(format!("{name:?} is not one of per_step, held")),
        }
    }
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
    /// The masks of [`rollout`] and [`rollout_closed`] (default per step; keyframes written
    /// before it existed read as per step).
    #[serde(default)]
    pub rollout_masks: RolloutMasks,
    /// The linear path's input history (`lstm_fir` models; created at the first step).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub linear: Option<super::linear::History>,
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
            rollout_masks: RolloutMasks::PerStep,
            linear: None,
        })
    }

    /// The first `m` members alone (their states, generators and linear history), for a
    /// rollout that sheds work: what it forecasts is exactly those members' part of the whole
    /// ensemble's rollout. `m` is clamped to 1..=members.
    pub fn first(&self, m: usize) -> EnsembleState {
        let m = m.clamp(1, self.members);
        let hid = self.spec.hidden;
        let rows = |k: usize, v: &Vec<f32>| {
            if k == 0 {
                v.clone()
            } else {
                v[..m * hid].to_vec()
            }
        };
        let linear = self.linear.as_ref().map(|l| {
            let mut l = l.clone();
            if l.rows == self.members && l.rows > 1 {
                l.ring.truncate(m * l.taps * l.inputs);
                l.rows = m;
            }
            l
        });
        EnsembleState {
            spec: self.spec,
            members: m,
            mode: self.mode,
            ticks: self.ticks,
            h: self.h.iter().enumerate().map(|(k, v)| rows(k, v)).collect(),
            c: self.c.iter().enumerate().map(|(k, v)| rows(k, v)).collect(),
            rngs: self.rngs[..m].to_vec(),
            rollout_masks: self.rollout_masks,
            linear,
        }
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

    fn monte_carlo(&self) -> bool {
        self.mode == Mode::MonteCarlo && self.spec.dropout > 0.0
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
/// members' outputs `[members × outputs]` (standardised units). Runs the fused kernel
/// ([`fused::layer_step`]); equal to [`step_reference`] up to float summation order.
pub fn step(state: &mut EnsembleState, w: &Prepared, x_t: &[f32]) -> Result<Vec<f32>, ModelError> {
    check_pair(state, w, "ensemble step")?;
    let s = w.spec;
    if x_t.len() != s.input {
        return Err(ModelError::Input(format!(
            "ensemble step: {} inputs, expected {}",
            x_t.len(),
            s.input
        )));
    }
    let mut e = Engine::new(state, w, false);
    let mut y = vec![0f32; state.members * s.outputs];
    let mc = state.monte_carlo();
    e.step(&mut state.rngs, w, mc, x_t, &mut y);
    e.store(state);
    let n = state.members;
    super::linear::advance(&mut state.linear, w.linear.as_ref(), x_t, n, &mut y)?;
    state.ticks += 1;
    Ok(y)
}

fn check_pair(state: &EnsembleState, w: &Prepared, what: &str) -> Result<(), ModelError> {
    if state.spec != w.spec {
        return Err(ModelError::Input(format!(
            "{what}: state for {:?}, weights for {:?}",
            state.spec, w.spec
        )));
    }
    Ok(())
}

/// The fused kernel's working set for one step or rollout: h and C of every layer in rows of
/// the padded width `hp` (h double-buffered), each layer's input (the previous layer's output
/// after dropout) and the step's dropout masks. Allocated once per call, nothing per step.
struct Engine {
    n: usize,
    hp: usize,
    /// Rows of layer 1: 1 (common to the members) or `n` (one per member).
    rows0: usize,
    h: Vec<Vec<f32>>,
    h_next: Vec<Vec<f32>>,
    c: Vec<Vec<f32>>,
    /// `inputs[k]` is layer k's input `[n × hp]` for k ≥ 1, `inputs[layers]` the head's;
    /// `inputs[0]` is unused.
    inputs: Vec<Vec<f32>>,
    /// The step's dropout masks, member-major `[n × layers × hp]` (zero past H), so that
    /// each member's masks are drawn into one contiguous block.
    masks: Vec<f32>,
    /// Keep the first step's masks for every later step ([`RolloutMasks::Held`]).
    hold: bool,
    drawn: bool,
}

impl Engine {
    /// The working set of all members (layer 1 per member when `per_member`, else common).
    fn new(st: &EnsembleState, w: &Prepared, per_member: bool) -> Self {
        let s = w.spec;
        let (hid, hp, n) = (s.hidden, w.hp(), st.members);
        let rows0 = if per_member { n } else { 1 };
        let mut h = Vec::with_capacity(s.layers);
        let mut c = Vec::with_capacity(s.layers);
        for k in 0..s.layers {
            let rows = if k == 0 { rows0 } else { n };
            let mut hk = vec![0f32; rows * hp];
            let mut ck = vec![0f32; rows * hp];
            for r in 0..rows {
                let src = if k == 0 { 0 } else { r };
                hk[r * hp..r * hp + hid].copy_from_slice(&st.h[k][src * hid..(src + 1) * hid]);
                ck[r * hp..r * hp + hid].copy_from_slice(&st.c[k][src * hid..(src + 1) * hid]);
            }
            h.push(hk);
            c.push(ck);
        }
        Engine {
            n,
            hp,
            rows0,
            h_next: h.clone(),
            h,
            c,
            inputs: (0..=s.layers)
                .map(|k| if k == 0 { vec![] } else { vec![0f32; n * hp] })
                .collect(),
            masks: vec![0f32; n * s.layers * hp],
            hold: false,
            drawn: false,
        }
    }

    /// Writes h and C back into `st` (layer 1 common: `rows0 == 1`).
    fn store(&self, st: &mut EnsembleState) {
        let (hid, hp) = (st.spec.hidden, self.hp);
        debug_assert_eq!(self.rows0, 1);
        for k in 0..st.spec.layers {
            let rows = if k == 0 { 1 } else { self.n };
            for r in 0..rows {
                st.h[k][r * hid..(r + 1) * hid].copy_from_slice(&self.h[k][r * hp..r * hp + hid]);
                st.c[k][r * hid..(r + 1) * hid].copy_from_slice(&self.c[k][r * hp..r * hp + hid]);
            }
        }
    }

    /// Draws one step's masks into `masks`: each member's generator gives layer 1's mask,
    /// then layer 2's, …: per member the order of `draw_masks` once per layer. Members split
    /// over two tasks.
    fn draw_masks(&mut self, rngs: &mut [ChaCha8Rng], w: &Prepared) {
        let s = w.spec;
        let (hid, hp, n) = (s.hidden, self.hp, self.n);
        let ldm = s.layers * hp;
        let draw = |rngs: &mut [ChaCha8Rng], masks: &mut [f32]| {
            for (r, mk) in rngs.iter_mut().zip(masks.chunks_mut(ldm)) {
                for layer in mk.chunks_mut(hp) {
                    fill_dropout_mask(r, s.dropout, &mut layer[..hid]);
                }
            }
        };
        if w.split != Split::None && n >= 8 && rayon::current_num_threads() > 1 {
            let half = n / 2;
            let (r1, r2) = rngs.split_at_mut(half);
            let (m1, m2) = self.masks.split_at_mut(half * ldm);
            kernels::pair::join(|| draw(r1, m1), || draw(r2, m2));
        } else {
            draw(rngs, &mut self.masks);
        }
    }

    /// One step with inputs `x` (`[rows0 × input]`): the members' outputs into `y`
    /// (`[n × outputs]`). Masks come from `rngs` in the order of [`step_reference`].
    fn step(&mut self, rngs: &mut [ChaCha8Rng], w: &Prepared, mc: bool, x: &[f32], y: &mut [f32]) {
        let s = w.spec;
        let (hp, n, o) = (self.hp, self.n, s.outputs);
        let ldm = s.layers * hp;
        if mc && !(self.hold && self.drawn) {
            self.drawn = true;
            self.draw_masks(rngs, w);
        }
        let split0 = if self.rows0 == 1 {
            Split::None
        } else {
            w.split
        };
        let in1 = &mut self.inputs[1];
        if self.rows0 == 1 {
            common_layer1(
                &w.packed[0],
                x,
                &self.h[0],
                &mut self.c[0],
                &mut self.h_next[0],
                mc.then_some(&self.masks[..]),
                ldm,
                n,
                in1,
            );
        } else {
            fused::layer_step(
                &w.packed[0],
                fused::LayerIo {
                    x,
                    ldx: s.input,
                    h_prev: &self.h[0],
                    c: &mut self.c[0],
                    h_out: &mut self.h_next[0],
                    mask: mc.then_some(&self.masks[..]),
                    ldm,
                    x_next: Some(in1),
                    pre: None,
                    act: None,
                    tanh_c: None,
                },
                n,
                split0,
            );
        }
        for k in 1..s.layers {
            let (lo, hi) = self.inputs.split_at_mut(k + 1);
            fused::layer_step(
                &w.packed[k],
                fused::LayerIo {
                    x: &lo[k],
                    ldx: hp,
                    h_prev: &self.h[k],
                    c: &mut self.c[k],
                    h_out: &mut self.h_next[k],
                    mask: mc.then_some(&self.masks[k * hp..]),
                    ldm,
                    x_next: Some(&mut hi[0]),
                    pre: None,
                    act: None,
                    tanh_c: None,
                },
                n,
                w.split,
            );
        }
        std::mem::swap(&mut self.h, &mut self.h_next);
        for m in 0..n {
            y[m * o..(m + 1) * o].copy_from_slice(&w.head_b);
        }
        kernels::matmul_acc(y, &self.inputs[s.layers], &w.head_w_p, n, hp, o);
    }
}

/// [`step`] on the reference path: each layer's products (`matmul_acc`) into a buffer of
/// pre-activations, then the gate pass (`gates_fwd`), then dropout. Slower; kept as the
/// yardstick the fused kernel is tested against.
pub fn step_reference(
    state: &mut EnsembleState,
    w: &Prepared,
    x_t: &[f32],
) -> Result<Vec<f32>, ModelError> {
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
    super::linear::advance(&mut state.linear, w.linear.as_ref(), x_t, n, &mut out)?;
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

/// Maps a prediction to physical units with the label scaler and what each output is
/// predicted about (`offsets`, [`crate::features::LabelOffsets::of`]): `mean·σ + μ + offset`,
/// `std·σ`. `offsets`: one row of `outputs` held over every step, or one row per step; empty
/// when every output is absolute.
pub fn to_physical(
    p: &Prediction,
    scaler: &Scaler,
    offsets: &[f64],
) -> Result<(Vec<f64>, Vec<f64>), ModelError> {
    let o = p.outputs;
    if scaler.mean.len() != o || scaler.std.len() != o {
        return Err(ModelError::Input(format!(
            "to_physical: scaler has {} means and {} stds for {o} outputs",
            scaler.mean.len(),
            scaler.std.len()
        )));
    }
    if !(offsets.is_empty() || offsets.len() == o || offsets.len() == p.mean.len()) {
        return Err(ModelError::Input(format!(
            "to_physical: {} offsets for {} steps of {o} outputs",
            offsets.len(),
            p.steps
        )));
    }
    let offset = |i: usize| {
        if offsets.is_empty() {
            0.0
        } else {
            offsets[i % offsets.len()]
        }
    };
    let mean = p
        .mean
        .iter()
        .enumerate()
        .map(|(i, &v)| v as f64 * scaler.std[i % o] + scaler.mean[i % o] + offset(i))
        .collect();
    let std = p
        .std
        .iter()
        .enumerate()
        .map(|(i, &v)| v as f64 * scaler.std[i % o])
        .collect();
    Ok((mean, std))
}

#[cfg(test)]
mod tests;
