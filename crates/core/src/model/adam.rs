//! Adam (Kingma & Ba), as PyTorch's `torch.optim.Adam` computes it, over the network's candle
//! variables. Its state (moments and step count) is plain data so checkpoints can hold it and a
//! resumed run continues exactly. Owns no schedule or loop (`train::fit`).

use candle_core::backprop::GradStore;
use candle_core::{Device, Tensor, Var};
use serde::{Deserialize, Serialize};

use super::ModelError;

/// Adam's settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AdamConfig {
    pub lr: f64,
    pub beta1: f64,
    pub beta2: f64,
    pub eps: f64,
}

impl AdamConfig {
    /// PyTorch's defaults with learning rate `lr`: β = (0.9, 0.999), ε = 1e-8.
    pub fn new(lr: f64) -> Self {
        AdamConfig {
            lr,
            beta1: 0.9,
            beta2: 0.999,
            eps: 1e-8,
        }
    }
}

/// Adam with its state: first and second moments per variable, steps taken.
#[derive(Debug, Clone, PartialEq)]
pub struct Adam {
    pub cfg: AdamConfig,
    pub t: u64,
    pub m: Vec<Vec<f32>>,
    pub v: Vec<Vec<f32>>,
}

impl Adam {
    /// Zero state for `vars`.
    pub fn new(cfg: AdamConfig, vars: &[Var]) -> Self {
        let z: Vec<Vec<f32>> = vars.iter().map(|v| vec![0f32; v.elem_count()]).collect();
        Adam {
            cfg,
            t: 0,
            m: z.clone(),
            v: z,
        }
    }

    /// One update of every variable from its gradient (a variable without one is left alone).
    pub fn step(&mut self, vars: &[Var], grads: &GradStore) -> Result<(), ModelError> {
        self.step_clipped(vars, grads, None)
    }

    /// [`Adam::step`] with the gradient first scaled down to global L2 norm `clip` when it is
    /// longer (PyTorch's `clip_grad_norm_` before `optimizer.step()`); `None`: as it is.
    pub fn step_clipped(
        &mut self,
        vars: &[Var],
        grads: &GradStore,
        clip: Option<f64>,
    ) -> Result<(), ModelError> {
        let mut gs = Vec::with_capacity(vars.len());
        for (i, var) in vars.iter().enumerate() {
            let g = match grads.get(var.as_tensor()) {
                Some(g) => Some(
                    g.flatten_all()
                        .and_then(|g| g.to_vec1::<f32>())
                        .map_err(ModelError::candle(format!("adam: variable {i}")))?,
                ),
                None => None,
            };
            gs.push(g);
        }
        if let Some(clip) = clip {
            let norm = gs
                .iter()
                .flatten()
                .flat_map(|g| g.iter())
                .map(|&v| f64::from(v) * f64::from(v))
                .sum::<f64>()
                .sqrt();
            if norm > clip {
                let s = (clip / norm) as f32;
                gs.iter_mut()
                    .flatten()
                    .flat_map(|g| g.iter_mut())
                    .for_each(|v| *v *= s);
            }
        }
        self.update(vars, &gs)
    }

    fn update(&mut self, vars: &[Var], gs: &[Option<Vec<f32>>]) -> Result<(), ModelError> {
        let c = self.cfg;
        self.t += 1;
        let t = self.t as i32;
        let bc1 = 1.0 - c.beta1.powi(t);
        let bc2 = 1.0 - c.beta2.powi(t);
        let step_size = (c.lr / bc1) as f32;
        let bc2_sqrt = bc2.sqrt() as f32;
        let (b1, b2, eps) = (c.beta1 as f32, c.beta2 as f32, c.eps as f32);
        for (i, (var, g)) in vars.iter().zip(gs).enumerate() {
            let Some(g) = g else {
                continue;
            };
            let err = ModelError::candle(format!("adam: variable {i}"));
            let mut p = var
                .as_tensor()
                .flatten_all()
                .and_then(|p| p.to_vec1::<f32>())
                .map_err(err)?;
            let (m, v) = (&mut self.m[i], &mut self.v[i]);
            for j in 0..p.len() {
                m[j] = b1 * m[j] + (1.0 - b1) * g[j];
                v[j] = b2 * v[j] + (1.0 - b2) * g[j] * g[j];
                p[j] -= step_size * m[j] / (v[j].sqrt() / bc2_sqrt + eps);
            }
            let err = ModelError::candle(format!("adam: setting variable {i}"));
            Tensor::from_vec(p, var.shape(), &Device::Cpu)
                .and_then(|t| var.set(&t))
                .map_err(err)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `loss = Σ w ⊙ c`: the gradient is `c`.
    fn grads_of(w: &Var, c: &[f32]) -> GradStore {
        let c = Tensor::from_vec(c.to_vec(), (c.len(),), &Device::Cpu).unwrap();
        (w.as_tensor() * c)
            .unwrap()
            .sum_all()
            .unwrap()
            .backward()
            .unwrap()
    }

    fn values(w: &Var) -> Vec<f32> {
        w.as_tensor().to_vec1::<f32>().unwrap()
    }

    /// A gradient longer than the clip is scaled to it (the update is Adam's on the scaled
    /// gradient), a shorter one is left alone. Adam is blind to a constant gradient's scale,
    /// so the gradients change length from step to step: |(3, 4)| = 5 is clipped to 1, (0.6,
    /// 0.8), then |(0.3, 0.4)| = 0.5 passes, and the result differs from the unclipped run's.
    #[test]
    fn clipping_scales_a_long_gradient_to_the_norm_and_leaves_a_short_one() {
        let start = Tensor::from_vec(vec![1.0f32, -2.0], (2,), &Device::Cpu).unwrap();
        let run = |clip: Option<f64>, manual: bool| {
            let w = Var::from_tensor(&start).unwrap();
            let mut opt = Adam::new(AdamConfig::new(0.1), std::slice::from_ref(&w));
            for (raw, clipped) in [([3.0, 4.0], [0.6, 0.8]), ([0.3, 0.4], [0.3, 0.4])] {
                if manual {
                    opt.update(std::slice::from_ref(&w), &[Some(clipped.to_vec())])
                        .unwrap();
                } else {
                    let g = grads_of(&w, &raw);
                    opt.step_clipped(std::slice::from_ref(&w), &g, clip)
                        .unwrap();
                }
            }
            values(&w)
        };
        let (clipped, manual, plain) = (run(Some(1.0), false), run(None, true), run(None, false));
        for (x, y) in clipped.iter().zip(&manual) {
            assert!((x - y).abs() < 1e-6, "{clipped:?} vs {manual:?}");
        }
        let apart = clipped
            .iter()
            .zip(&plain)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f32::max);
        assert!(
            apart > 1e-3,
            "clipping changed nothing: {clipped:?} vs {plain:?}"
        );
        // A clip longer than every gradient is the plain step.
        assert_eq!(run(Some(10.0), false), plain);
    }
}
