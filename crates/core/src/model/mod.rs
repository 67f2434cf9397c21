//! The model: the paper's LSTM (candle, for training), Monte Carlo dropout ensembles (plain
//! Rust, for inference and the daemon), and the model directory format (PyTorch-named
//! safetensors + `model.json`).
//!
//! Owns the architecture ([`Spec`]), the weights in PyTorch's `nn.LSTM(batch_first=True)` +
//! `nn.Linear` naming and layout ([`Weights`]), their initialisation and safetensors I/O. It does
//! not own the training loop (`train::fit`), datasets or scalers (`train::dataset`), nor the
//! frame and probes whose settings the model directory merely records.
//!
//! The network ([`Architecture::Lstm`], the paper's): `layers` LSTM layers (gates i, f, g, o; `C_t = f∘C_{t−1} + i∘g`,
//! `h_t = o∘tanh(C_t)`), a dropout layer after *each* LSTM layer (the paper's; PyTorch's
//! `nn.LSTM` only drops between layers), then a dense linear head to `outputs`.
//! [`Architecture::LstmFir`] adds a linear FIR path over the inputs ([`linear`]) to the head's
//! outputs: the LSTM learns what the least-squares linear response misses.

pub mod adam;
pub mod bench;
pub mod dir;
pub mod ensemble;
pub mod envelope;
pub mod fir;
pub mod kernels;
pub mod linear;
pub mod lstm;

use std::collections::HashMap;
use std::path::Path;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// Upper bound on every size of a [`Spec`] (guards allocations against absurd model files).
pub const MAX_SIZE: usize = 1 << 16;

/// The architecture.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spec {
    /// Input features per time step (the probe count K). No default.
    pub input: usize,
    /// Units of each LSTM layer. Default 250 (the paper's).
    #[serde(default = "default_hidden")]
    pub hidden: usize,
    /// LSTM layers. Default 3 (the paper's).
    #[serde(default = "default_layers")]
    pub layers: usize,
    /// Dropout probability after each LSTM layer, in [0, 1). Default 0.1 (the paper's).
    #[serde(default = "default_dropout")]
    pub dropout: f64,
    /// Outputs of the dense head (DoFs). Default 6.
    #[serde(default = "default_outputs")]
    pub outputs: usize,
}

fn default_hidden() -> usize {
    250
}
fn default_layers() -> usize {
    3
}
fn default_dropout() -> f64 {
    0.1
}
fn default_outputs() -> usize {
    6
}

impl Spec {
    /// The paper's network for `input` probes: 3 × 250, dropout 0.1, 6 outputs.
    pub fn paper(input: usize) -> Self {
        Spec {
            input,
            hidden: 250,
            layers: 3,
            dropout: 0.1,
            outputs: 6,
        }
    }

    /// Checks every field; the message names the field and the bound it breaks.
    pub fn validate(&self) -> Result<(), ModelError> {
        let bad = |what: String| Err(ModelError::Spec(what));
        for (name, v) in [
            ("input", self.input),
            ("hidden", self.hidden),
            ("layers", self.layers),
            ("outputs", self.outputs),
        ] {
            if v == 0 || v > MAX_SIZE {
                return bad(format!("{name} = {v}, expected 1..={MAX_SIZE}"));
            }
        }
        if self.layers > 64 {
            return bad(format!("layers = {}, expected at most 64", self.layers));
        }
        if !(0.0..1.0).contains(&self.dropout) {
            return bad(format!("dropout = {}, expected in [0, 1)", self.dropout));
        }
        Ok(())
    }

    /// Input width of LSTM layer `k`.
    pub fn layer_input(&self, k: usize) -> usize {
        if k == 0 { self.input } else { self.hidden }
    }

    /// Every tensor name with its expected shape, in PyTorch's naming.
    pub fn tensor_shapes(&self) -> Vec<(String, Vec<usize>)> {
        let h4 = 4 * self.hidden;
        let mut v = Vec::with_capacity(4 * self.layers + 2);
        for k in 0..self.layers {
            v.push((
                format!("lstm.weight_ih_l{k}"),
                vec![h4, self.layer_input(k)],
            ));
            v.push((format!("lstm.weight_hh_l{k}"), vec![h4, self.hidden]));
            v.push((format!("lstm.bias_ih_l{k}"), vec![h4]));
            v.push((format!("lstm.bias_hh_l{k}"), vec![h4]));
        }
        v.push(("head.weight".into(), vec![self.outputs, self.hidden]));
        v.push(("head.bias".into(), vec![self.outputs]));
        v
    }

    /// Parameter count.
    pub fn parameters(&self) -> usize {
        self.tensor_shapes()
            .iter()
            .map(|(_, s)| s.iter().product::<usize>())
            .sum()
    }
}

/// Which network a model is, recorded in `model.json` (`architecture`; absent: the paper's
/// pure LSTM) and chosen by `[train] architecture`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Architecture {
    /// The paper's: LSTM layers and a dense head.
    #[default]
    Lstm,
    /// The LSTM and head plus a linear FIR path over the standardised inputs (`linear.*`
    /// tensors, [`linear::LinearWeights`]), its output added to the head's.
    LstmFir,
}

impl Architecture {
    /// The name in configs and `model.json`.
    pub fn as_str(self) -> &'static str {
        match self {
            Architecture::Lstm => "lstm",
            Architecture::LstmFir => "lstm_fir",
        }
    }

    /// True for the paper's pure LSTM (what `model.json` means without the field).
    pub fn is_lstm(&self) -> bool {
        *self == Architecture::Lstm
    }
}

/// Weights of one LSTM layer, row-major, PyTorch layout (gate blocks i, f, g, o of `hidden` rows).
#[derive(Debug, Clone, PartialEq)]
pub struct LayerWeights {
    /// `[4H, in]`
    pub w_ih: Vec<f32>,
    /// `[4H, H]`
    pub w_hh: Vec<f32>,
    /// `[4H]`
    pub b_ih: Vec<f32>,
    /// `[4H]`
    pub b_hh: Vec<f32>,
}

/// All weights of a network, plain `f32`, row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct Weights {
    pub spec: Spec,
    pub layers: Vec<LayerWeights>,
    /// `[outputs, H]`
    pub head_w: Vec<f32>,
    /// `[outputs]`
    pub head_b: Vec<f32>,
    /// The linear path of [`Architecture::LstmFir`]; `None` for the pure LSTM.
    pub linear: Option<linear::LinearWeights>,
}

/// Named tensors as read from a file: name → (shape, f32 data).
pub type NamedTensors = HashMap<String, (Vec<usize>, Vec<f32>)>;

/// Errors of the model: architecture, weights, model directories.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    #[error("model spec: {0}")]
    Spec(String),
    #[error("{path}: {msg}")]
    Weights { path: String, msg: String },
    #[error("model dir {dir}: {msg}")]
    Dir { dir: String, msg: String },
    #[error("{what}: {source}")]
    Io {
        what: String,
        #[source]
        source: std::io::Error,
    },
    #[error("{what}: {source}")]
    Candle {
        what: String,
        #[source]
        source: candle_core::Error,
    },
    #[error("{0}")]
    Input(String),
}

impl ModelError {
    pub fn candle(what: impl Into<String>) -> impl FnOnce(candle_core::Error) -> Self {
        let what = what.into();
        move |source| ModelError::Candle { what, source }
    }
}

impl Weights {
    /// PyTorch's default initialisation: every tensor U(−1/√H, 1/√H) (for `nn.LSTM`, and for
    /// `nn.Linear(H, out)` whose bound is 1/√fan_in = 1/√H too), drawn from a ChaCha8 generator
    /// seeded with `seed`, tensor by tensor in [`Spec::tensor_shapes`] order.
    pub fn init(spec: &Spec, seed: u64) -> Result<Self, ModelError> {
        spec.validate()?;
        let bound = 1.0 / (spec.hidden as f32).sqrt();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut draw = |n: usize| -> Vec<f32> {
            (0..n)
                .map(|_| rng.random_range(-bound..bound))
                .collect::<Vec<f32>>()
        };
        let h4 = 4 * spec.hidden;
        let mut layers = Vec::with_capacity(spec.layers);
        for k in 0..spec.layers {
            let w_ih = draw(h4 * spec.layer_input(k));
            let w_hh = draw(h4 * spec.hidden);
            let b_ih = draw(h4);
            let b_hh = draw(h4);
            layers.push(LayerWeights {
                w_ih,
                w_hh,
                b_ih,
                b_hh,
            });
        }
        let head_w = draw(spec.outputs * spec.hidden);
        let head_b = draw(spec.outputs);
        Ok(Weights {
            spec: *spec,
            layers,
            head_w,
            head_b,
            linear: None,
        })
    }

    /// Named tensors in [`Spec::tensor_shapes`] order, then the linear path's (when present),
    /// borrowing the data.
    pub fn named(&self) -> Vec<(String, Vec<usize>, &[f32])> {
        let shapes = self.spec.tensor_shapes();
        let mut data: Vec<&[f32]> = Vec::with_capacity(shapes.len());
        for l in &self.layers {
            data.extend([&l.w_ih[..], &l.w_hh[..], &l.b_ih[..], &l.b_hh[..]]);
        }
        data.push(&self.head_w);
        data.push(&self.head_b);
        let mut out: Vec<_> = shapes
            .into_iter()
            .zip(data)
            .map(|((n, s), d)| (n, s, d))
            .collect();
        if let Some(l) = &self.linear {
            out.extend(l.named());
        }
        out
    }

    /// The architecture these weights are.
    pub fn architecture(&self) -> Architecture {
        match self.linear {
            Some(_) => Architecture::LstmFir,
            None => Architecture::Lstm,
        }
    }

    /// The LSTM and head alone (the linear path dropped).
    pub fn without_linear(&self) -> Weights {
        Weights {
            linear: None,
            ..self.clone()
        }
    }

    /// Builds weights from named tensors, checking that exactly the expected names are present
    /// with the expected shapes and only finite values; the `linear.*` tensors, when present,
    /// make the linear path ([`linear::LinearWeights::take`]). `path` names the source in
    /// messages.
    pub fn from_named(
        spec: &Spec,
        mut tensors: NamedTensors,
        path: &str,
    ) -> Result<Self, ModelError> {
        spec.validate()?;
        let err = |msg: String| ModelError::Weights {
            path: path.to_string(),
            msg,
        };
        let mut take = |name: &str, shape: &[usize]| -> Result<Vec<f32>, ModelError> {
            let (s, d) = tensors
                .remove(name)
                .ok_or_else(|| err(format!("tensor {name} is missing")))?;
            if s != shape {
                return Err(err(format!(
                    "tensor {name} has shape {s:?}, expected {shape:?} for input {}, hidden {}, outputs {}",
                    spec.input, spec.hidden, spec.outputs
                )));
            }
            if let Some(i) = d.iter().position(|v| !v.is_finite()) {
                return Err(err(format!("tensor {name}: element {i} is {}", d[i])));
            }
            Ok(d)
        };
        let shapes = spec.tensor_shapes();
        let mut it = shapes.iter();
        let mut next = || -> Result<Vec<f32>, ModelError> {
            let (n, s) = it
                .next()
                .ok_or_else(|| err("internal: tensor list exhausted".into()))?;
            take(n, s)
        };
        let mut layers = Vec::with_capacity(spec.layers);
        for _ in 0..spec.layers {
            let w_ih = next()?;
            let w_hh = next()?;
            let b_ih = next()?;
            let b_hh = next()?;
            layers.push(LayerWeights {
                w_ih,
                w_hh,
                b_ih,
                b_hh,
            });
        }
        let head_w = next()?;
        let head_b = next()?;
        let linear = linear::LinearWeights::take(&mut tensors, spec).map_err(err)?;
        if !tensors.is_empty() {
            let mut extra: Vec<_> = tensors.keys().cloned().collect();
            extra.sort();
            return Err(err(format!(
                "unexpected tensor(s) {} (a model with {} layer(s) has only lstm.*_l0..l{}, head.* and linear.*)",
                extra.join(", "),
                spec.layers,
                spec.layers - 1
            )));
        }
        Ok(Weights {
            spec: *spec,
            layers,
            head_w,
            head_b,
            linear,
        })
    }

    /// Writes the weights as f32 safetensors with PyTorch's names.
    pub fn save(&self, path: &Path) -> Result<(), ModelError> {
        let what = format!("writing {}", path.display());
        let mut map = HashMap::new();
        for (name, shape, data) in self.named() {
            let t = candle_core::Tensor::from_slice(data, shape, &candle_core::Device::Cpu)
                .map_err(ModelError::candle(what.clone()))?;
            map.insert(name, t);
        }
        candle_core::safetensors::save(&map, path).map_err(ModelError::candle(what))
    }

    /// Reads f32 safetensors written by [`Weights::save`] or by PyTorch, validating them
    /// against `spec`.
    pub fn load(spec: &Spec, path: &Path) -> Result<Self, ModelError> {
        let p = path.display().to_string();
        let tensors = read_safetensors(path)?;
        Weights::from_named(spec, tensors, &p)
    }

    /// Largest absolute difference to `other` over all tensors (∞ if the specs differ).
    pub fn max_abs_diff(&self, other: &Weights) -> f32 {
        if self.spec != other.spec || self.linear.is_some() != other.linear.is_some() {
            return f32::INFINITY;
        }
        self.named()
            .iter()
            .zip(other.named())
            .flat_map(|(a, b)| a.2.iter().zip(b.2).map(|(x, y)| (x - y).abs()))
            .fold(0.0, f32::max)
    }
}

/// Reads every tensor of a safetensors file as f32 (other dtypes are an error naming the tensor).
pub fn read_safetensors(path: &Path) -> Result<NamedTensors, ModelError> {
    let p = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|source| ModelError::Io {
        what: format!("reading {p}"),
        source,
    })?;
    let st = safetensors::SafeTensors::deserialize(&bytes).map_err(|e| ModelError::Weights {
        path: p.clone(),
        msg: format!("not a safetensors file: {e}"),
    })?;
    let mut out = HashMap::new();
    for (name, view) in st.tensors() {
        if view.dtype() != safetensors::Dtype::F32 {
            return Err(ModelError::Weights {
                path: p,
                msg: format!("tensor {name} has dtype {:?}, expected F32", view.dtype()),
            });
        }
        let data: Vec<f32> = view
            .data()
            .chunks_exact(4)
            .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
            .collect();
        out.insert(name, (view.shape().to_vec(), data));
    }
    Ok(out)
}
