//! The training network in candle, with autograd: parameters are candle [`Var`]s named and
//! shaped as PyTorch's, the forward pass works on whole sequences in time-major order
//! (`[T·B, width]`, row `t·B + b`).
//!
//! Speed (see DESIGN.md, "Performance budget"): nothing is sliced per step from a graph tensor
//! (candle's `narrow` backward pads to the full tensor, making BPTT O(T²)). Each layer is one
//! candle custom op ([`LstmLayer`]) with its own forward and backward pass in plain Rust: the
//! input projection of the whole sequence as one large product (`X·W_ihᵀ + b`), the recurrence
//! with the fused gate kernels and register-blocked recurrent products, the dropout mask on the
//! output; backward, the weight, bias and input gradients as a few large products at the end.
//! Candle's graph sees one node per layer, so none of its per-op tensors (the pre-activations,
//! their broadcast bias, the masked copy, and the zero-filled gradient accumulators of each)
//! are made. Owns no optimiser or loop (`train::fit`).

use std::sync::{Arc, Mutex};

use candle_core::{CpuStorage, CustomOp2, Device, Layout, Shape, Tensor, Var};
use rand::RngCore;

use super::kernels::{self, GatesBwd, View, fused};
use super::{ModelError, Spec, Weights};

/// Saved activations of one layer's forward pass, for its backward pass, in rows padded to
/// `hp` units (zero past H).
struct Saved {
    hp: usize,
    /// Gate activations i, f, g, o, `[T·B × 4·hp]` (gate blocks `hp` wide).
    act: Vec<f32>,
    /// Cell states `C_t`, `[T·B × hp]`.
    c: Vec<f32>,
    /// `tanh(C_t)`, `[T·B × hp]`.
    tanh_c: Vec<f32>,
    /// Hidden states `h_t` before the dropout mask, `[T·B × hp]`.
    h: Vec<f32>,
}

/// One LSTM layer over a whole sequence as a candle op: from the input `X` (`[T·B × I]`,
/// time-major) and the layer's parameters side by side, `W = [W_ih | W_hh | b_ih + b_hh]`
/// (`[4H × (I + H + 1)]`), to the hidden states times the dropout mask (`[T·B × H]`), zero
/// initial state. The mask is a constant of the op (it is not differentiated).
pub struct LstmLayer {
    pub batch: usize,
    pub steps: usize,
    pub input: usize,
    pub hidden: usize,
    mask: Option<Vec<f32>>,
    saved: Mutex<Option<Arc<Saved>>>,
}

impl LstmLayer {
    /// `mask`, when given, holds the dropout factors `[T·B × H]` (see [`fill_dropout_mask`]).
    pub fn new(
        batch: usize,
        steps: usize,
        input: usize,
        hidden: usize,
        mask: Option<Vec<f32>>,
    ) -> Self {
        LstmLayer {
            batch,
            steps,
            input,
            hidden,
            mask,
            saved: Mutex::new(None),
        }
    }

    /// Width of the parameter block `W`.
    fn ld(&self) -> usize {
        self.input + self.hidden + 1
    }

    /// `W_ih` with its gate blocks padded to `hp` rows (zero rows past H): `[4·hp × I]`.
    fn w_ih_padded(&self, w: &[f32], hp: usize) -> Vec<f32> {
        let (inp, hid, ld) = (self.input, self.hidden, self.ld());
        let mut out = vec![0f32; 4 * hp * inp];
        for row in 0..4 * hid {
            let (gate, j) = (row / hid, row % hid);
            out[(gate * hp + j) * inp..(gate * hp + j + 1) * inp]
                .copy_from_slice(&w[row * ld..row * ld + inp]);
        }
        out
    }
}

fn contiguous<'a>(s: &'a CpuStorage, l: &Layout, what: &str) -> candle_core::Result<&'a [f32]> {
    let data = s.as_slice::<f32>()?;
    match l.contiguous_offsets() {
        Some((a, b)) => Ok(&data[a..b]),
        None => candle_core::bail!("lstm layer: {what} is not contiguous"),
    }
}

/// A tensor's values as a contiguous vector (a copy only when it is not contiguous already).
fn values(t: &Tensor) -> candle_core::Result<Vec<f32>> {
    t.flatten_all()?.to_vec1::<f32>()
}

impl CustomOp2 for LstmLayer {
    fn name(&self) -> &'static str {
        "lstm-layer"
    }

    fn cpu_fwd(
        &self,
        s1: &CpuStorage,
        l1: &Layout,
        s2: &CpuStorage,
        l2: &Layout,
    ) -> candle_core::Result<(CpuStorage, Shape)> {
        let (b, t_len, inp, hid, ld) = (self.batch, self.steps, self.input, self.hidden, self.ld());
        let rows = t_len * b;
        let x = contiguous(s1, l1, "X")?;
        let w = contiguous(s2, l2, "W")?;
        if x.len() != rows * inp || w.len() != 4 * hid * ld {
            candle_core::bail!(
                "lstm layer: X has {} elements, W {}; expected {} and {}",
                x.len(),
                w.len(),
                rows * inp,
                4 * hid * ld
            );
        }
        if let Some(m) = &self.mask
            && m.len() != rows * hid
        {
            candle_core::bail!(
                "lstm layer: the dropout mask has {} elements, expected {}",
                m.len(),
                rows * hid
            );
        }
        // Buffers padded to whole panels (`hp` units; padded units have zero weights and stay
        // exactly 0) for the fused kernel (kernels::fused): per step the recurrent product of
        // all four gates, the gates and the cell update in one pass over W_hh.
        let hp = fused::padded(hid);
        let mut w_hh = vec![0f32; 4 * hid * hid];
        for row in 0..4 * hid {
            w_hh[row * hid..(row + 1) * hid]
                .copy_from_slice(&w[row * ld + inp..row * ld + inp + hid]);
        }
        let zero_bias = vec![0f32; 4 * hid];
        let layer = fused::PackedLayer::new(&[], &w_hh, &zero_bias, 0, hid);
        // The input projection of the whole sequence, `P = b + X·W_ihᵀ`, straight into the
        // padded layout.
        let mut bias = vec![0f32; 4 * hp];
        for row in 0..4 * hid {
            bias[(row / hid) * hp + row % hid] = w[row * ld + inp + hid];
        }
        let mut pre = Vec::with_capacity(rows * 4 * hp);
        for _ in 0..rows {
            pre.extend_from_slice(&bias);
        }
        let w_ih = self.w_ih_padded(w, hp);
        kernels::gemm(
            &mut pre,
            4 * hp,
            View {
                data: x,
                rows,
                cols: inp,
                rs: inp,
                cs: 1,
            },
            View {
                data: &w_ih,
                rows: inp,
                cols: 4 * hp,
                rs: 1,
                cs: inp,
            },
            true,
        );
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
            let dst = &mut out[r * hid..(r + 1) * hid];
            let src = &h[r * hp..r * hp + hid];
            match &self.mask {
                Some(m) => {
                    for ((o, &v), &f) in dst.iter_mut().zip(src).zip(&m[r * hid..(r + 1) * hid]) {
                        *o = v * f;
                    }
                }
                None => dst.copy_from_slice(src),
            }
        }
        if let Ok(mut s) = self.saved.lock() {
            *s = Some(Arc::new(Saved {
                hp,
                act,
                c,
                tanh_c,
                h,
            }));
        }
        Ok((CpuStorage::F32(out), Shape::from((rows, hid))))
    }

    fn bwd(
        &self,
        x: &Tensor,
        w: &Tensor,
        _res: &Tensor,
        grad_res: &Tensor,
    ) -> candle_core::Result<(Option<Tensor>, Option<Tensor>)> {
        let (b, t_len, inp, hid, ld) = (self.batch, self.steps, self.input, self.hidden, self.ld());
        let rows = t_len * b;
        let saved = match self.saved.lock().ok().and_then(|s| s.clone()) {
            Some(s) => s,
            None => candle_core::bail!("lstm layer: backward without a forward pass"),
        };
        let g = values(grad_res)?;
        let w = values(w)?;
        let x = values(x)?;
        let hp = saved.hp;
        // W_hh padded to [4·hp × hp] (gate blocks hp wide, zero past H), packed once for the
        // per-step products `dh = dP·W_hh` (kernels::matmul_packed).
        let mut wp = vec![0f32; 4 * hp * hp];
        for row in 0..4 * hid {
            let (gate, j) = (row / hid, row % hid);
            wp[(gate * hp + j) * hp..(gate * hp + j) * hp + hid]
                .copy_from_slice(&w[row * ld + inp..row * ld + inp + hid]);
        }
        let wp = kernels::PackedB::new(&wp, 4 * hp, hp);
        let n = b * hp;
        // dP, the gradient of the pre-activations, `[T·B × 4·hp]`, written step by step.
        let mut dp = vec![0f32; rows * 4 * hp];
        let mut dh = vec![0f32; n];
        let mut dc = vec![0f32; n];
        let zeros = vec![0f32; n];
        for t in (0..t_len).rev() {
            for r in 0..b {
                let row = t * b + r;
                let src = &g[row * hid..(row + 1) * hid];
                let acc = dh[r * hp..r * hp + hid].iter_mut().zip(src);
                match &self.mask {
                    Some(m) => {
                        for ((d, gv), f) in acc.zip(&m[row * hid..(row + 1) * hid]) {
                            *d += gv * f;
                        }
                    }
                    None => {
                        for (d, gv) in acc {
                            *d += gv;
                        }
                    }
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
            let dpt = &mut dp[t * 4 * n..(t + 1) * 4 * n];
            kernels::gates_bwd(&s, &dh, &mut dc, dpt, b, hp);
            dh.fill(0.0);
            if t > 0 {
                kernels::matmul_packed(&mut dh, dpt, &wp, b, true);
            }
        }
        // The parameter gradients, gate block by gate block into `dW = [dW_ih | dW_hh | db]`:
        // dW_ih = dPᵀ·X, dW_hh = Σ_t dP_tᵀ·h_{t−1}, db = the column sums of dP.
        let mut dw = vec![0f32; 4 * hid * ld];
        for gate in 0..4 {
            let block = &mut dw[gate * hid * ld..(gate + 1) * hid * ld];
            let dp_t = |from_row: usize| View {
                data: &dp[from_row * 4 * hp + gate * hp..],
                rows: hid,
                cols: rows - from_row,
                rs: 1,
                cs: 4 * hp,
            };
            let xs = View {
                data: &x,
                rows,
                cols: inp,
                rs: inp,
                cs: 1,
            };
            kernels::gemm(block, ld, dp_t(0), xs, false);
            let hs = View {
                data: &saved.h,
                rows: rows - b,
                cols: hid,
                rs: hp,
                cs: 1,
            };
            kernels::gemm(&mut block[inp..], ld, dp_t(b), hs, false);
        }
        let mut db = vec![0f32; 4 * hp];
        for r in 0..rows {
            for (s, &v) in db.iter_mut().zip(&dp[r * 4 * hp..(r + 1) * 4 * hp]) {
                *s += v;
            }
        }
        for row in 0..4 * hid {
            dw[row * ld + inp + hid] = db[(row / hid) * hp + row % hid];
        }
        // dX = dP·W_ih (the padded rows of W_ih are zero).
        let w_ih = self.w_ih_padded(&w, hp);
        let mut dx = vec![0f32; rows * inp];
        kernels::gemm(
            &mut dx,
            inp,
            View {
                data: &dp,
                rows,
                cols: 4 * hp,
                rs: 4 * hp,
                cs: 1,
            },
            View {
                data: &w_ih,
                rows: 4 * hp,
                cols: inp,
                rs: inp,
                cs: 1,
            },
            false,
        );
        let dev = Device::Cpu;
        Ok((
            Some(Tensor::from_vec(dx, (rows, inp), &dev)?),
            Some(Tensor::from_vec(dw, (4 * hid, ld), &dev)?),
        ))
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
            let bias = (self.vars[4 * k + 2].as_tensor() + self.vars[4 * k + 3].as_tensor())?
                .reshape((4 * s.hidden, 1))?;
            let w = Tensor::cat(&[w_ih, w_hh, &bias], 1)?;
            let mask = masks.map(|m| values(&m[k])).transpose()?;
            let op = LstmLayer::new(batch, steps, s.layer_input(k), s.hidden, mask);
            inp = inp.apply_op2(&w, op)?;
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
    use candle_core::DType;
    use rand::SeedableRng;

    /// One gradient check: a network, a time-major batch and its targets, the dropout masks
    /// (as [`Network::forward_tm`]).
    struct Case<'a> {
        net: &'a Network,
        x: &'a Tensor,
        y: &'a Tensor,
        b: usize,
        t_len: usize,
        masks: Option<&'a [Tensor]>,
    }

    /// Reference: the same network with plain candle ops per step (slow, O(T²) backward, but
    /// differentiated by candle itself).
    fn reference_loss(c: &Case) -> Tensor {
        let Case {
            net,
            x,
            y,
            b,
            t_len,
            masks,
        } = *c;
        let s = net.spec;
        let mut inp: Vec<Tensor> = (0..t_len).map(|t| x.narrow(0, t * b, b).unwrap()).collect();
        for k in 0..s.layers {
            let w_ih = net.vars[4 * k].as_tensor();
            let w_hh = net.vars[4 * k + 1].as_tensor();
            let bias = (net.vars[4 * k + 2].as_tensor() + net.vars[4 * k + 3].as_tensor()).unwrap();
            let mut h = Tensor::zeros((b, s.hidden), DType::F32, &Device::Cpu).unwrap();
            let mut c = h.clone();
            let mut outs = Vec::new();
            for (t, xt) in inp.iter().enumerate() {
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
                outs.push(match masks {
                    Some(m) => (&h * m[k].narrow(0, t * b, b).unwrap()).unwrap(),
                    None => h.clone(),
                });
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
        // Same loss, two differentiations: our layer op's backward vs candle's own per-op
        // backward, without and with dropout masks. f32 sums in different orders: agreement to
        // 1e-4 relative to the largest gradient of each tensor.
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
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let masks: Vec<Tensor> = (0..spec.layers)
            .map(|_| {
                let mut m = vec![0f32; t_len * b * spec.hidden];
                fill_dropout_mask(&mut rng, 0.3, &mut m);
                Tensor::from_vec(m, (t_len * b, spec.hidden), &Device::Cpu).unwrap()
            })
            .collect();
        for masks in [None, Some(&masks[..])] {
            check_gradients(&Case {
                net: &net,
                x: &x,
                y: &y,
                b,
                t_len,
                masks,
            });
        }
    }

    fn check_gradients(c: &Case) {
        let ours = c
            .net
            .forward_tm(c.x, c.b, c.t_len, c.masks)
            .and_then(|yh| (yh - c.y)?.sqr()?.mean_all())
            .unwrap();
        let refl = reference_loss(c);
        let (lo, lr) = (
            ours.to_scalar::<f32>().unwrap(),
            refl.to_scalar::<f32>().unwrap(),
        );
        assert!((lo - lr).abs() < 1e-6, "loss {lo} vs {lr}");
        let g1 = ours.backward().unwrap();
        let g2 = refl.backward().unwrap();
        for (i, v) in c.net.vars.iter().enumerate() {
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
