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
        let c = self.cfg;
        self.t += 1;
        let t = self.t as i32;
        let bc1 = 1.0 - c.beta1.powi(t);
        let bc2 = 1.0 - c.beta2.powi(t);
        let step_size = (c.lr / bc1) as f32;
        let bc2_sqrt = bc2.sqrt() as f32;
        let (b1, b2, eps) = (c.beta1 as f32, c.beta2 as f32, c.eps as f32);
        for (i, var) in vars.iter().enumerate() {
            let Some(g) = grads.get(var.as_tensor()) else {
                continue;
            };
            let err = ModelError::candle(format!("adam: variable {i}"));
            let g = g
                .flatten_all()
                .and_then(|g| g.to_vec1::<f32>())
                .map_err(err)?;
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
