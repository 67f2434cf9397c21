//! The trainable network of either architecture: the LSTM and head ([`Network`], the paper's)
//! and, for `lstm_fir`, the linear FIR path as two more candle variables (`linear.weight`
//! `[outputs, inputs, taps]`, `linear.bias`), its output added to the head's inside the graph so
//! that both train end to end on one loss.
//!
//! The FIR's lagged inputs are built from the time-major input `[T·B × K]` by shifting it down
//! by `l·B` rows per lag (zeros before the first step); the input needs no gradient, so the
//! shifts cost nothing in the backward pass. Owns no loop (`train::fit`).

use candle_core::{DType, Device, Tensor, Var};

use shipcast_core::model::linear::LinearWeights;
use shipcast_core::model::lstm::{Network, gather_time_major, to_batch_major};
use shipcast_core::model::{ModelError, Spec, Weights};

/// The network being trained.
pub struct Hybrid {
    pub spec: Spec,
    lstm: Network,
    /// `(linear.weight, linear.bias)` and the taps, for `lstm_fir`.
    linear: Option<(Var, Var, usize)>,
    /// Every variable, in [`Weights::named`] order (what the optimiser and checkpoints see).
    pub vars: Vec<Var>,
}

fn var(data: &[f32], shape: Vec<usize>, what: &str) -> Result<Var, ModelError> {
    Tensor::from_slice(data, shape, &Device::Cpu)
        .and_then(|t| Var::from_tensor(&t))
        .map_err(ModelError::candle(format!("creating variable {what}")))
}

impl Hybrid {
    /// Variables initialised from `weights` (with or without a linear path).
    pub fn new(weights: &Weights) -> Result<Self, ModelError> {
        let lstm = Network::new(&weights.without_linear())?;
        let mut vars = lstm.vars.clone();
        let linear = match &weights.linear {
            Some(l) => {
                let [(wn, ws, wd), (bn, bs, bd)] = l.named();
                let (w, b) = (var(wd, ws, &wn)?, var(bd, bs, &bn)?);
                vars.extend([w.clone(), b.clone()]);
                Some((w, b, l.taps))
            }
            None => None,
        };
        Ok(Hybrid {
            spec: weights.spec,
            lstm,
            linear,
            vars,
        })
    }

    /// The current values as plain weights.
    pub fn weights(&self) -> Result<Weights, ModelError> {
        let mut w = self.lstm.weights()?;
        if let Some((wv, bv, taps)) = &self.linear {
            let read = |v: &Var, what: &str| {
                v.as_tensor()
                    .flatten_all()
                    .and_then(|t| t.to_vec1::<f32>())
                    .map_err(ModelError::candle(format!("reading variable {what}")))
            };
            w.linear = Some(LinearWeights {
                inputs: self.spec.input,
                outputs: self.spec.outputs,
                taps: *taps,
                weight: read(wv, "linear.weight")?,
                bias: read(bv, "linear.bias")?,
            });
        }
        Ok(w)
    }

    /// The variables of the linear path (empty for the pure LSTM), by index into `vars`.
    pub fn linear_vars(&self) -> std::ops::Range<usize> {
        let n = self.lstm.vars.len();
        n..self.vars.len()
    }

    /// Forward pass on a time-major `x` `[steps·batch × input]` giving `[steps·batch ×
    /// outputs]`; `masks` as [`Network::forward_tm`].
    pub fn forward_tm(
        &self,
        x: &Tensor,
        batch: usize,
        steps: usize,
        masks: Option<&[Tensor]>,
    ) -> candle_core::Result<Tensor> {
        let y = self.lstm.forward_tm(x, batch, steps, masks)?;
        let Some((w, b, taps)) = &self.linear else {
            return Ok(y);
        };
        let (rows, k) = (steps * batch, self.spec.input);
        // Column block l holds x(t − l): x shifted down by l·B rows, zeros on top.
        let mut blocks = Vec::with_capacity(*taps);
        for l in 0..*taps {
            let shift = (l * batch).min(rows);
            if shift == 0 {
                blocks.push(x.clone());
            } else if shift == rows {
                blocks.push(Tensor::zeros((rows, k), DType::F32, &Device::Cpu)?);
            } else {
                let top = Tensor::zeros((shift, k), DType::F32, &Device::Cpu)?;
                blocks.push(Tensor::cat(&[&top, &x.narrow(0, 0, rows - shift)?], 0)?);
            }
        }
        let lagged = Tensor::cat(&blocks, 1)?; // [rows × taps·K], column l·K + k
        // linear.weight [D, K, taps] → [D, taps, K] → [D, taps·K], matching the columns.
        let wm = w
            .as_tensor()
            .transpose(1, 2)?
            .contiguous()?
            .reshape((self.spec.outputs, taps * k))?;
        y + lagged.matmul(&wm.t()?)?.broadcast_add(b.as_tensor())?
    }

    /// Deterministic forward pass (dropout off) over `runs` batch-major sequences `x` `[runs ×
    /// steps × input]`, 64 at a time: `[runs × steps × outputs]`.
    pub fn forward_batch(
        &self,
        x: &[f32],
        runs: usize,
        steps: usize,
    ) -> Result<Vec<f32>, ModelError> {
        let (k, o) = (self.spec.input, self.spec.outputs);
        if x.len() != runs * steps * k {
            return Err(ModelError::Input(format!(
                "forward: {} input values, expected {runs} runs × {steps} steps × {k}",
                x.len()
            )));
        }
        let mut out = Vec::with_capacity(runs * steps * o);
        let all: Vec<usize> = (0..runs).collect();
        for chunk in all.chunks(64) {
            let b = chunk.len();
            let tm = gather_time_major(x, steps, k, chunk);
            let y = Tensor::from_vec(tm, (steps * b, k), &Device::Cpu)
                .and_then(|xt| self.forward_tm(&xt, b, steps, None))
                .and_then(|y| y.flatten_all()?.to_vec1::<f32>())
                .map_err(ModelError::candle("forward pass"))?;
            out.extend(to_batch_major(&y, b, steps, o));
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_graph_adds_the_fir_to_the_lstm() {
        let spec = Spec {
            input: 3,
            hidden: 5,
            layers: 1,
            dropout: 0.0,
            outputs: 2,
        };
        let mut w = Weights::init(&spec, 3).unwrap();
        let mut lin = LinearWeights::zeros(3, 2, 4);
        for (i, v) in lin.weight.iter_mut().enumerate() {
            *v = (i as f32 * 0.7).sin();
        }
        lin.bias = vec![0.3, -0.2];
        let (b, t) = (2, 6);
        let x: Vec<f32> = (0..b * t * 3).map(|i| (i as f32 * 0.13).cos()).collect();
        let pure = Network::new(&w).unwrap().forward_det(&x, b, t).unwrap();
        w.linear = Some(lin.clone());
        let h = Hybrid::new(&w).unwrap();
        assert_eq!(h.weights().unwrap(), w);
        let idx: Vec<usize> = (0..b).collect();
        let xt =
            Tensor::from_vec(gather_time_major(&x, t, 3, &idx), (t * b, 3), &Device::Cpu).unwrap();
        let y: Vec<f32> = h
            .forward_tm(&xt, b, t, None)
            .unwrap()
            .flatten_all()
            .unwrap()
            .to_vec1()
            .unwrap();
        for r in 0..b {
            let fir = lin.predict(&x[r * t * 3..(r + 1) * t * 3]);
            for s in 0..t {
                for d in 0..2 {
                    let got = y[(s * b + r) * 2 + d];
                    let want = pure[(r * t + s) * 2 + d] + fir[s * 2 + d];
                    assert!((got - want).abs() < 1e-5, "run {r} step {s} dof {d}");
                }
            }
        }
    }
}
