//! The training network in candle, with autograd: parameters are candle [`Var`]s named and
//! shaped as PyTorch's, the forward pass works on whole sequences in time-major order
//! (`[T·B, width]`, row `t·B + b`).
//!
//! Speed (see DESIGN.md, "Performance budget"): nothing is sliced per step from a graph tensor
//! (candle's `narrow` backward pads to the full tensor, making BPTT O(T²)). Each layer is one
//! hoisted input projection (a large GEMM, `X·W_ihᵀ + b`), then the recurrence as one candle
//! custom op ([`LstmRecurrence`]) with its own forward and backward pass in plain Rust (fused
//! gate kernels, register-blocked recurrent products, the weight gradient as one GEMM at the
//! end), then the dropout mask as one point-wise product. Owns no optimiser or loop (`train::fit`).

use std::sync::{Arc, Mutex};

use candle_core::{CpuStorage, CustomOp2, DType, Device, Layout, Shape, Tensor, Var};
use rand::RngCore;

use super::kernels::{self, GatesBwd, fused};
use super::{ModelError, Spec, Weights};

/// Saved activations of one recurrence forward pass, for its backward pass, in rows padded to
/// `hp` units (zero past H).
struct Saved {
    hp: usize,
    /// Gate activations i, f, g, o, `[T·B × 4·hp]` (gate blocks `hp` wide).
    act: Vec<f32>,
    /// Cell states `C_t`, `[T·B × hp]`.
    c: Vec<f32>,
    /// `tanh(C_t)`, `[T·B × hp]`.
    tanh_c: Vec<f32>,
    /// Hidden states `h_t`, `[T·B × H]` (not padded).
    h: Vec<f32>,
}

/// The LSTM recurrence over a whole sequence as a candle op: from the gate pre-activations
/// `P = X·W_ihᵀ + b_ih + b_hh` (`[T·B × 4H]`, time-major) and `W_hh` (`[4H × H]`) to the hidden
/// states `[T·B × H]`, zero initial state.
pub struct LstmRecurrence {
    pub batch: usize,
    pub steps: usize,
    pub hidden: usize,
    saved: Mutex<Option<Arc<Saved>>>,
}

impl LstmRecurrence {
    pub fn new(batch: usize, steps: usize, hidden: usize) -> Self {
        LstmRecurrence {
            batch,
            steps,
            hidden,
            saved: Mutex::new(None),
        }
    }
}

fn contiguous<'a>(s: &'a CpuStorage, l: &Layout, what: &str) -> candle_core::Result<&'a [f32]> {
    let data = s.as_slice::<f32>()?;
    match l.contiguous_offsets() {
        Some((a, b)) => Ok(&data[a..b]),
        None => candle_core::bail!("lstm recurrence: {what} is not contiguous"),
    }
}

impl CustomOp2 for LstmRecurrence {
    fn name(&self) -> &'static str {
        "lstm-recurrence"
    }

    fn cpu_fwd(
        &self,
        s1: &CpuStorage,
        l1: &Layout,
        s2: &CpuStorage,
        l2: &Layout,
    ) -> candle_core::Result<(CpuStorage, Shape)> {
        let (b, t_len, hid) = (self.batch, self.steps, self.hidden);
        let p = contiguous(s1, l1, "P")?;
        let w = contiguous(s2, l2, "W_hh")?;
        if p.len() != t_len * b * 4 * hid || w.len() != 4 * hid * hid {
            candle_core::bail!(
                "lstm recurrence: P has {} elements, W_hh {}; expected {} and {}",
                p.len(),
                w.len(),
                t_len * b * 4 * hid,
                4 * hid * hid
            );
        }
        // The fused kernel (kernels::fused) on buffers padded to whole panels (`hp` units;
        // padded units have zero weights and stay exactly 0): per step the recurrent product
        // of all four gates, the gates and the cell update in one pass over W_hh.
        let hp = fused::padded(hid);
        let zero_bias = vec![0f32; 4 * hid];
        let layer = fused::PackedLayer::new(&[], w, &zero_bias, 0, hid);
        let rows = t_len * b;
        let mut pre = vec![0f32; rows * 4 * hp];
        for r in 0..rows {
            for g in 0..4 {
                pre[r * 4 * hp + g * hp..r * 4 * hp + g * hp + hid]
                    .copy_from_slice(&p[r * 4 * hid + g * hid..r * 4 * hid + (g + 1) * hid]);
            }
        }
        let n = b * hp;
        let mut act = vec![0f32; rows * 4 * hp];
        let mut c = vec![0f32; t_len * n];
        let mut tanh_c = vec![0f32; t_len * n];
        let mut h = vec![0f32; t_len * n];
        let zeros = vec![0f32; n];
        for t in 0..t_len {
            let (h_prev, h_now) = h.split_at_mut(t * n);
            let (c_prev, c_now) = c.split_at_mut(t * n);
            let c_now = &mut c_now[..n];
            let h_prev = if t > 0 {
                c_now.copy_from_slice(&c_prev[(t - 1) * n..]);
                &h_prev[(t - 1) * n..]
            } else {
                &zeros[..]
            };
            fused::layer_step(
                &layer,
                fused::LayerIo {
                    x: &[],
                    ldx: 0,
                    h_prev,
                    c: c_now,
                    h_out: &mut h_now[..n],
                    mask: None,
                    ldm: hp,
                    x_next: None,
                    pre: Some(&pre[t * 4 * n..(t + 1) * 4 * n]),
                    act: Some(&mut act[t * 4 * n..(t + 1) * 4 * n]),
                    tanh_c: Some(&mut tanh_c[t * n..(t + 1) * n]),
                },
                b,
                fused::Split::Units,
            );
        }
        let mut out = vec![0f32; rows * hid];
        for r in 0..rows {
            out[r * hid..(r + 1) * hid].copy_from_slice(&h[r * hp..r * hp + hid]);
        }
        if let Ok(mut s) = self.saved.lock() {
            *s = Some(Arc::new(Saved {
                hp,
                act,
                c,
                tanh_c,
                h: out.clone(),
            }));
        }
        Ok((CpuStorage::F32(out), Shape::from((t_len * b, hid))))
    }

    fn bwd(
        &self,
        _p: &Tensor,
        w_hh: &Tensor,
        _res: &Tensor,
        grad_res: &Tensor,
    ) -> candle_core::Result<(Option<Tensor>, Option<Tensor>)> {
        let (b, t_len, hid) = (self.batch, self.steps, self.hidden);
        let saved = match self.saved.lock().ok().and_then(|s| s.clone()) {
            Some(s) => s,
            None => candle_core::bail!("lstm recurrence: backward without a forward pass"),
        };
        let g = grad_res.flatten_all()?.to_vec1::<f32>()?;
        let w = w_hh.flatten_all()?.to_vec1::<f32>()?; // [4H × H]
        let hp = saved.hp;
        // W_hh padded to [4·hp × hp] (gate blocks hp wide, zero past H), packed once for the
        // per-step products `dh = dP·W_hh` (kernels::matmul_packed).
        let mut wp = vec![0f32; 4 * hp * hp];
        for row in 0..4 * hid {
            let (gate, j) = (row / hid, row % hid);
            wp[(gate * hp + j) * hp..(gate * hp + j) * hp + hid]
                .copy_from_slice(&w[row * hid..(row + 1) * hid]);
        }
        let wp = kernels::PackedB::new(&wp, 4 * hp, hp);
        let n = b * hp;
        let mut dpp = vec![0f32; 4 * n];
        let mut dp = vec![0f32; t_len * 4 * b * hid];
        let mut dh = vec![0f32; n];
        let mut dc = vec![0f32; n];
        let zeros = vec![0f32; n];
        for t in (0..t_len).rev() {
            for r in 0..b {
                let src = &g[(t * b + r) * hid..(t * b + r + 1) * hid];
                for (d, gv) in dh[r * hp..r * hp + hid].iter_mut().zip(src) {
                    *d += gv;
                }
            }
            let c_prev = if t > 0 {
                &saved.c[(t - 1) * n..t * n]
            } else {
                &zeros[..]
            };
            let s = GatesBwd {
                act: &saved.act[t * 4 * n..(t + 1) * 4 * n],
                c_prev,
                tanh_c: &saved.tanh_c[t * n..(t + 1) * n],
            };
            kernels::gates_bwd(&s, &dh, &mut dc, &mut dpp, b, hp);
            dh.fill(0.0);
            if t > 0 {
                kernels::matmul_packed(&mut dh, &dpp, &wp, b, true);
            }
            for r in 0..b {
                for gate in 0..4 {
                    let dst = ((t * b + r) * 4 + gate) * hid;
                    let src = r * 4 * hp + gate * hp;
                    dp[dst..dst + hid].copy_from_slice(&dpp[src..src + hid]);
                }
            }
        }
        let dev = Device::Cpu;
        let dp = Tensor::from_vec(dp, (t_len * b, 4 * hid), &dev)?;
        let dw = if t_len > 1 {
            let rows = (t_len - 1) * b;
            let hp = Tensor::from_slice(&saved.h[..rows * hid], (rows, hid), &dev)?;
            dp.narrow(0, b, rows)?.t()?.matmul(&hp)?
        } else {
            Tensor::zeros((4 * hid, hid), DType::F32, &dev)?
        };
        Ok((Some(dp), Some(dw)))
    }
}

/// Fills `out` with inverted-dropout factors: 0 with probability `p`, else `1/(1 − p)`, one
/// `next_u32` per element (kept when it is at least `p·2³²`).
pub fn fill_dropout_mask(rng: &mut impl RngCore, p: f64, out: &mut [f32]) {
    let thr = (p * 4_294_967_296.0).clamp(0.0, 4_294_967_295.0) as u32;
    let scale = (1.0 / (1.0 - p)) as f32;
    for v in out.iter_mut() {
        *v = if rng.next_u32() >= thr { scale } else { 0.0 };
    }
}

/// Gathers runs of a row-major `[runs × steps × width]` array into a time-major `[steps ×
/// batch × width]` block for the runs `idx`.
pub fn gather_time_major(data: &[f32], steps: usize, width: usize, idx: &[usize]) -> Vec<f32> {
    let b = idx.len();
    let mut out = vec![0f32; steps * b * width];
    for (j, &m) in idx.iter().enumerate() {
        for t in 0..steps {
            let src = &data[(m * steps + t) * width..(m * steps + t + 1) * width];
            out[(t * b + j) * width..(t * b + j + 1) * width].copy_from_slice(src);
        }
    }
    out
}

/// Inverse of [`gather_time_major`] for one contiguous batch: `[steps × batch × width]` to
/// `[batch × steps × width]`.
pub fn to_batch_major(tm: &[f32], batch: usize, steps: usize, width: usize) -> Vec<f32> {
    let mut out = vec![0f32; tm.len()];
    for t in 0..steps {
        for b in 0..batch {
            out[(b * steps + t) * width..(b * steps + t + 1) * width]
                .copy_from_slice(&tm[(t * batch + b) * width..(t * batch + b + 1) * width]);
        }
    }
    out
}

/// The trainable network: one candle [`Var`] per tensor, in [`Spec::tensor_shapes`] order.
pub struct Network {
    pub spec: Spec,
    pub vars: Vec<Var>,
}

impl Network {
    /// Variables initialised from `weights`.
    pub fn new(weights: &Weights) -> Result<Self, ModelError> {
        let mut vars = Vec::new();
        for (name, shape, data) in weights.named() {
            let t = Tensor::from_slice(data, shape, &Device::Cpu)
                .and_then(|t| Var::from_tensor(&t))
                .map_err(ModelError::candle(format!("creating variable {name}")))?;
            vars.push(t);
        }
        Ok(Network {
            spec: weights.spec,
            vars,
        })
    }

    /// The current values as plain weights.
    pub fn weights(&self) -> Result<Weights, ModelError> {
        let mut map = std::collections::HashMap::new();
        for ((name, shape), v) in self.spec.tensor_shapes().into_iter().zip(&self.vars) {
            let d = v
                .as_tensor()
                .flatten_all()
                .and_then(|t| t.to_vec1::<f32>())
                .map_err(ModelError::candle(format!("reading variable {name}")))?;
            map.insert(name, (shape, d));
        }
        Weights::from_named(&self.spec, map, "network variables")
    }

    /// Overwrites the variables with `weights` (same spec).
    pub fn set(&self, weights: &Weights) -> Result<(), ModelError> {
        if weights.spec != self.spec {
            return Err(ModelError::Spec(format!(
                "cannot set weights of {:?} into a network of {:?}",
                weights.spec, self.spec
            )));
        }
        for ((name, shape, data), v) in weights.named().into_iter().zip(&self.vars) {
            Tensor::from_slice(data, shape, &Device::Cpu)
                .and_then(|t| v.set(&t))
                .map_err(ModelError::candle(format!("setting variable {name}")))?;
        }
        Ok(())
    }

    /// Forward pass on a time-major input `x` `[steps·batch × input]`, giving `[steps·batch ×
    /// outputs]`. `masks`, when given, holds one dropout factor tensor `[steps·batch × H]` per
    /// layer (see [`fill_dropout_mask`]); without it dropout is off (deterministic).
    pub fn forward_tm(
        &self,
        x: &Tensor,
        batch: usize,
        steps: usize,
        masks: Option<&[Tensor]>,
    ) -> candle_core::Result<Tensor> {
        let s = &self.spec;
        let mut inp = x.clone();
        for k in 0..s.layers {
            let w_ih = self.vars[4 * k].as_tensor();
            let w_hh = self.vars[4 * k + 1].as_tensor();
            let bias = (self.vars[4 * k + 2].as_tensor() + self.vars[4 * k + 3].as_tensor())?;
            let p = inp.matmul(&w_ih.t()?)?.broadcast_add(&bias)?;
            let mut h = p.apply_op2(w_hh, LstmRecurrence::new(batch, steps, s.hidden))?;
            if let Some(m) = masks {
                h = (h * &m[k])?;
            }
            inp = h;
        }
        let n = self.vars.len();
        inp.matmul(&self.vars[n - 2].as_tensor().t()?)?
            .broadcast_add(self.vars[n - 1].as_tensor())
    }

    /// Deterministic forward pass (dropout off) on a batch-major `x` `[batch × steps × input]`,
    /// giving `[batch × steps × outputs]`, as plain vectors.
    pub fn forward_det(
        &self,
        x: &[f32],
        batch: usize,
        steps: usize,
    ) -> Result<Vec<f32>, ModelError> {
        let s = &self.spec;
        if x.len() != batch * steps * s.input {
            return Err(ModelError::Input(format!(
                "forward: input has {} values, expected batch {batch} × steps {steps} × input {}",
                x.len(),
                s.input
            )));
        }
        let idx: Vec<usize> = (0..batch).collect();
        let tm = gather_time_major(x, steps, s.input, &idx);
        let y = Tensor::from_vec(tm, (steps * batch, s.input), &Device::Cpu)
            .and_then(|xt| self.forward_tm(&xt, batch, steps, None))
            .and_then(|y| y.flatten_all()?.to_vec1::<f32>())
            .map_err(ModelError::candle("forward pass"))?;
        Ok(to_batch_major(&y, batch, steps, s.outputs))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reference: the same network with plain candle ops per step (slow, O(T²) backward, but
    /// differentiated by candle itself).
    fn reference_loss(net: &Network, x: &Tensor, y: &Tensor, b: usize, t_len: usize) -> Tensor {
        let s = net.spec;
        let mut inp: Vec<Tensor> = (0..t_len).map(|t| x.narrow(0, t * b, b).unwrap()).collect();
        for k in 0..s.layers {
            let w_ih = net.vars[4 * k].as_tensor();
            let w_hh = net.vars[4 * k + 1].as_tensor();
            let bias = (net.vars[4 * k + 2].as_tensor() + net.vars[4 * k + 3].as_tensor()).unwrap();
            let mut h = Tensor::zeros((b, s.hidden), DType::F32, &Device::Cpu).unwrap();
            let mut c = h.clone();
            let mut outs = Vec::new();
            for xt in &inp {
                let g = (xt.matmul(&w_ih.t().unwrap()).unwrap()
                    + h.matmul(&w_hh.t().unwrap()).unwrap())
                .unwrap()
                .broadcast_add(&bias)
                .unwrap();
                let ch = g.chunk(4, 1).unwrap();
                let i = candle_nn::ops::sigmoid(&ch[0]).unwrap();
                let f = candle_nn::ops::sigmoid(&ch[1]).unwrap();
                let gg = ch[2].tanh().unwrap();
                let o = candle_nn::ops::sigmoid(&ch[3]).unwrap();
                c = ((f * &c).unwrap() + (i * gg).unwrap()).unwrap();
                h = (o * c.tanh().unwrap()).unwrap();
                outs.push(h.clone());
            }
            inp = outs;
        }
        let n = net.vars.len();
        let hs = Tensor::cat(&inp, 0).unwrap();
        let yh = hs
            .matmul(&net.vars[n - 2].as_tensor().t().unwrap())
            .unwrap()
            .broadcast_add(net.vars[n - 1].as_tensor())
            .unwrap();
        (yh - y).unwrap().sqr().unwrap().mean_all().unwrap()
    }

    #[test]
    fn fused_gradients_match_candle_autograd() {
        // Same loss, two differentiations: our recurrence backward vs candle's own per-op
        // backward. f32 sums in different orders: agreement to 1e-4 relative to the largest
        // gradient of each tensor.
        let spec = Spec {
            input: 3,
            hidden: 7,
            layers: 2,
            dropout: 0.0,
            outputs: 2,
        };
        let w = Weights::init(&spec, 4).unwrap();
        let net = Network::new(&w).unwrap();
        let (b, t_len) = (3, 9);
        let xv: Vec<f32> = (0..t_len * b * 3)
            .map(|i| (i as f32 * 0.41).sin())
            .collect();
        let yv: Vec<f32> = (0..t_len * b * 2)
            .map(|i| (i as f32 * 0.23).cos())
            .collect();
        let x = Tensor::from_vec(xv, (t_len * b, 3), &Device::Cpu).unwrap();
        let y = Tensor::from_vec(yv, (t_len * b, 2), &Device::Cpu).unwrap();
        let ours = net
            .forward_tm(&x, b, t_len, None)
            .and_then(|yh| (yh - &y)?.sqr()?.mean_all())
            .unwrap();
        let refl = reference_loss(&net, &x, &y, b, t_len);
        let (lo, lr) = (
            ours.to_scalar::<f32>().unwrap(),
            refl.to_scalar::<f32>().unwrap(),
        );
        assert!((lo - lr).abs() < 1e-6, "loss {lo} vs {lr}");
        let g1 = ours.backward().unwrap();
        let g2 = refl.backward().unwrap();
        for (i, v) in net.vars.iter().enumerate() {
            let a = g1
                .get(v.as_tensor())
                .unwrap()
                .flatten_all()
                .unwrap()
                .to_vec1::<f32>()
                .unwrap();
            let r = g2
                .get(v.as_tensor())
                .unwrap()
                .flatten_all()
                .unwrap()
                .to_vec1::<f32>()
                .unwrap();
            let scale = r.iter().fold(0f32, |m, x| m.max(x.abs())).max(1e-6);
            let worst = a
                .iter()
                .zip(&r)
                .map(|(p, q)| (p - q).abs())
                .fold(0f32, f32::max);
            assert!(
                worst <= 1e-4 * scale,
                "tensor {i}: worst {worst}, scale {scale}"
            );
        }
    }
}
