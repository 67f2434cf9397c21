//! The linear path of [`super::Architecture::LstmFir`]: an FIR filter over the standardised
//! probe inputs whose output is added to the LSTM head's, so that the network contains the
//! linear response (initialised by least squares, [`LinearWeights::from_fir`]) and the LSTM
//! learns the rest.
//!
//! `z_d(t) = b_d + Σ_k Σ_{l=0}^{taps−1} w_{d,k,l} x_k(t − l)`, samples before the first step
//! taken as 0 (every sequence starts from rest, as the LSTM's state does, and as
//! [`super::fir::Fir`] predicts). Tensors `linear.weight` `[outputs, inputs, taps]`
//! (lag `l` along the last axis; PyTorch's `Conv1d(inputs, outputs, taps)` weight is the same
//! flipped along that axis, with `taps − 1` zeros of left padding) and `linear.bias`
//! `[outputs]`.
//!
//! For inference it owns the input history ([`History`]: the last `taps` input vectors, one
//! ring per row — common to the members, or one per member in a closed-loop rollout whose
//! inputs differ) that lives in the ensemble's state and its keyframes, and [`advance`], the
//! one hook the ensemble calls after each step. It owns no training (`train::hybrid`).

use serde::{Deserialize, Serialize};

use super::fir::Fir;
use super::{ModelError, NamedTensors, Spec};

/// Tensor names of the linear path.
pub const WEIGHT: &str = "linear.weight";
pub const BIAS: &str = "linear.bias";
/// Upper bound on the taps (guards allocations against absurd model files).
pub const MAX_TAPS: usize = 4096;

/// The FIR weights, f32, row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearWeights {
    pub inputs: usize,
    pub outputs: usize,
    /// Taps per input (the largest lag is `taps − 1` steps).
    pub taps: usize,
    /// `w_{d,k,l}` `[outputs × inputs × taps]`.
    pub weight: Vec<f32>,
    /// `[outputs]`
    pub bias: Vec<f32>,
}

impl LinearWeights {
    /// The weights of output `d` in [`Self::weight`]: one contiguous row of inputs × taps.
    fn row(&self, d: usize) -> std::ops::Range<usize> {
        let n = self.inputs * self.taps;
        d * n..(d + 1) * n
    }

    /// Zeroes the rows (weights and bias) of the outputs not `kept`: no linear part for them.
    pub fn keep_outputs(&mut self, kept: &[bool]) {
        for (d, _) in kept.iter().enumerate().filter(|(_, k)| !**k) {
            let r = self.row(d);
            self.weight[r].fill(0.0);
            self.bias[d] = 0.0;
        }
    }

    /// Whether output `d` has a linear part (a non-zero weight or bias).
    pub fn predicts(&self, d: usize) -> bool {
        self.bias[d] != 0.0 || self.weight[self.row(d)].iter().any(|v| *v != 0.0)
    }

    /// All zeros (the path contributes nothing).
    pub fn zeros(inputs: usize, outputs: usize, taps: usize) -> Self {
        LinearWeights {
            inputs,
            outputs,
            taps,
            weight: vec![0.0; outputs * inputs * taps],
            bias: vec![0.0; outputs],
        }
    }

    /// The least-squares FIR baseline's coefficients (same layout, f64 → f32).
    pub fn from_fir(f: &Fir) -> Self {
        LinearWeights {
            inputs: f.inputs,
            outputs: f.outputs,
            taps: f.lags + 1,
            weight: f.weights.iter().map(|&v| v as f32).collect(),
            bias: f.bias.iter().map(|&v| v as f32).collect(),
        }
    }

    /// The two named tensors, borrowing the data.
    pub fn named(&self) -> [(String, Vec<usize>, &[f32]); 2] {
        [
            (
                WEIGHT.to_string(),
                vec![self.outputs, self.inputs, self.taps],
                &self.weight[..],
            ),
            (BIAS.to_string(), vec![self.outputs], &self.bias[..]),
        ]
    }

    /// Takes `linear.weight` and `linear.bias` out of `tensors` when present (neither: `None`),
    /// checking their shapes against `spec` and their values; the message names the tensor.
    pub fn take(tensors: &mut NamedTensors, spec: &Spec) -> Result<Option<Self>, String> {
        let (w, b) = (tensors.remove(WEIGHT), tensors.remove(BIAS));
        let ((ws, wd), (bs, bd)) = match (w, b) {
            (None, None) => return Ok(None),
            (Some(w), Some(b)) => (w, b),
            (Some(_), None) => return Err(format!("tensor {BIAS} is missing ({WEIGHT} is there)")),
            (None, Some(_)) => return Err(format!("tensor {WEIGHT} is missing ({BIAS} is there)")),
        };
        let taps = match ws[..] {
            [o, i, t] if o == spec.outputs && i == spec.input && (1..=MAX_TAPS).contains(&t) => t,
            _ => {
                return Err(format!(
                    "tensor {WEIGHT} has shape {ws:?}, expected [{}, {}, taps] (outputs, inputs, \
                     1..={MAX_TAPS} taps)",
                    spec.outputs, spec.input
                ));
            }
        };
        if bs != [spec.outputs] {
            return Err(format!(
                "tensor {BIAS} has shape {bs:?}, expected [{}]",
                spec.outputs
            ));
        }
        for (name, d) in [(WEIGHT, &wd), (BIAS, &bd)] {
            if let Some(i) = d.iter().position(|v| !v.is_finite()) {
                return Err(format!("tensor {name}: element {i} is {}", d[i]));
            }
        }
        Ok(Some(LinearWeights {
            inputs: spec.input,
            outputs: spec.outputs,
            taps,
            weight: wd,
            bias: bd,
        }))
    }

    /// The path's output for a whole sequence `x` `[steps × inputs]`: `[steps × outputs]`
    /// (zero history before the first step), in f64 sums.
    pub fn predict(&self, x: &[f32]) -> Vec<f32> {
        let (k, d, taps) = (self.inputs, self.outputs, self.taps);
        let steps = x.len() / k.max(1);
        let mut out = vec![0f32; steps * d];
        for t in 0..steps {
            for dd in 0..d {
                let mut acc = self.bias[dd] as f64;
                for kk in 0..k {
                    let w = &self.weight[(dd * k + kk) * taps..(dd * k + kk + 1) * taps];
                    for (l, &wl) in w.iter().enumerate().take(t + 1) {
                        acc += wl as f64 * x[(t - l) * k + kk] as f64;
                    }
                }
                out[t * d + dd] = acc as f32;
            }
        }
        out
    }
}

/// The weights laid out for stepping: per output, lag-major `[outputs × taps × inputs]`, so that
/// each lag is one dot product with a history slot.
#[derive(Debug, Clone, PartialEq)]
pub struct PreparedLinear {
    inputs: usize,
    outputs: usize,
    taps: usize,
    w: Vec<f32>,
    bias: Vec<f32>,
}

impl PreparedLinear {
    pub fn new(l: &LinearWeights) -> Self {
        let (k, taps) = (l.inputs, l.taps);
        let mut w = vec![0f32; l.outputs * taps * k];
        for d in 0..l.outputs {
            for kk in 0..k {
                for lag in 0..taps {
                    w[(d * taps + lag) * k + kk] = l.weight[(d * k + kk) * taps + lag];
                }
            }
        }
        PreparedLinear {
            inputs: k,
            outputs: l.outputs,
            taps,
            w,
            bias: l.bias.clone(),
        }
    }
}

/// The linear path's input history: for each row the last `taps` input vectors in a ring
/// (zeros before the first step). Part of the ensemble's state, so clones (rollouts) and
/// keyframes carry it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct History {
    /// Rows: 1 (the inputs common to all members) or the members (a per-member rollout).
    pub rows: usize,
    pub inputs: usize,
    pub taps: usize,
    /// The ring slot the next input goes into.
    pub next: usize,
    /// `[rows × taps × inputs]`
    pub ring: Vec<f32>,
}

impl History {
    fn new(rows: usize, lin: &PreparedLinear) -> Self {
        History {
            rows,
            inputs: lin.inputs,
            taps: lin.taps,
            next: 0,
            ring: vec![0.0; rows * lin.taps * lin.inputs],
        }
    }

    fn check(&self, lin: &PreparedLinear) -> Result<(), ModelError> {
        let ok = self.inputs == lin.inputs
            && self.taps == lin.taps
            && self.next < self.taps
            && self.rows > 0
            && self.ring.len() == self.rows * self.taps * self.inputs
            && self.ring.iter().all(|v| v.is_finite());
        if ok {
            Ok(())
        } else {
            Err(ModelError::Input(format!(
                "ensemble state: linear history of {} rows × {} taps × {} inputs (ring {} values, \
                 next {}) does not fit the model's {} taps × {} inputs",
                self.rows,
                self.taps,
                self.inputs,
                self.ring.len(),
                self.next,
                lin.taps,
                lin.inputs
            )))
        }
    }

    /// One row per member, each a copy of the common row (a rollout whose inputs differ).
    fn fan_out(&mut self, members: usize) {
        if self.rows == 1 && members > 1 {
            let row = self.ring.clone();
            self.ring = row.repeat(members);
            self.rows = members;
        }
    }
}

/// The ensemble's hook after each step: pushes the step's inputs `x` (`[rows × inputs]`, rows 1
/// or `members`) into `history` (created at the first step, fanned out to one row per member
/// when the inputs become per member) and adds the linear path's output to every member's
/// outputs `y` (`[members × outputs]`). Does nothing for a model without a linear path.
pub fn advance(
    history: &mut Option<History>,
    lin: Option<&PreparedLinear>,
    x: &[f32],
    members: usize,
    y: &mut [f32],
) -> Result<(), ModelError> {
    let Some(lin) = lin else {
        return Ok(());
    };
    let (k, o, taps) = (lin.inputs, lin.outputs, lin.taps);
    let rows = x.len() / k;
    if rows * k != x.len() || !(rows == 1 || rows == members) || y.len() != members * o {
        return Err(ModelError::Input(format!(
            "linear path: {} inputs and {} outputs for {members} members of {k} inputs, {o} outputs",
            x.len(),
            y.len()
        )));
    }
    let h = history.get_or_insert_with(|| History::new(rows, lin));
    h.check(lin)?;
    if rows > h.rows {
        h.fan_out(rows);
    }
    let slot = h.next;
    for r in 0..h.rows {
        let src = if rows == 1 { 0 } else { r };
        let at = (r * taps + slot) * k;
        h.ring[at..at + k].copy_from_slice(&x[src * k..(src + 1) * k]);
    }
    h.next = (slot + 1) % taps;
    let mut z = vec![0f32; h.rows * o];
    for r in 0..h.rows {
        let ring = &h.ring[r * taps * k..(r + 1) * taps * k];
        for d in 0..o {
            let mut acc = lin.bias[d];
            for lag in 0..taps {
                let s = (slot + taps - lag) % taps;
                let w = &lin.w[(d * taps + lag) * k..(d * taps + lag + 1) * k];
                acc += w
                    .iter()
                    .zip(&ring[s * k..(s + 1) * k])
                    .map(|(a, b)| a * b)
                    .sum::<f32>();
            }
            z[r * o + d] = acc;
        }
    }
    for m in 0..members {
        let r = if h.rows == 1 { 0 } else { m };
        for d in 0..o {
            y[m * o + d] += z[r * o + d];
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lin() -> LinearWeights {
        let (k, o, taps) = (3, 2, 4);
        LinearWeights {
            inputs: k,
            outputs: o,
            taps,
            weight: (0..o * k * taps).map(|i| (i as f32 * 0.37).sin()).collect(),
            bias: vec![0.5, -0.25],
        }
    }

    fn xs(steps: usize, k: usize) -> Vec<f32> {
        (0..steps * k).map(|i| (i as f32 * 0.11).cos()).collect()
    }

    #[test]
    fn stepping_equals_the_whole_sequence_filter() {
        // Longer than the ring, so it wraps several times.
        let l = lin();
        let p = PreparedLinear::new(&l);
        let x = xs(11, 3);
        let want = l.predict(&x);
        let mut h = None;
        for t in 0..11 {
            let mut y = vec![1.0f32; 2 * 2]; // two members, outputs start at 1
            advance(&mut h, Some(&p), &x[t * 3..(t + 1) * 3], 2, &mut y).unwrap();
            for m in 0..2 {
                for d in 0..2 {
                    let got = y[m * 2 + d] - 1.0;
                    assert!((got - want[t * 2 + d]).abs() < 1e-5, "t {t} d {d}");
                }
            }
        }
    }

    #[test]
    fn per_member_rows_fan_out_from_the_common_history() {
        let l = lin();
        let p = PreparedLinear::new(&l);
        let x = xs(6, 3);
        let mut h = None;
        for t in 0..3 {
            advance(&mut h, Some(&p), &x[t * 3..(t + 1) * 3], 2, &mut [0.0; 4]).unwrap();
        }
        // Member 0 continues with the sequence, member 1 with zeros.
        let (mut h0, mut h1) = (h.clone(), h.clone());
        let mut y = vec![0f32; 4];
        let mut rows = x[9..12].to_vec();
        rows.extend([0.0; 3]);
        advance(&mut h, Some(&p), &rows, 2, &mut y).unwrap();
        assert_eq!(h.as_ref().unwrap().rows, 2);
        let mut y0 = vec![0f32; 4];
        advance(&mut h0, Some(&p), &x[9..12], 2, &mut y0).unwrap();
        let mut y1 = vec![0f32; 4];
        advance(&mut h1, Some(&p), &[0.0; 3], 2, &mut y1).unwrap();
        assert_eq!(&y[..2], &y0[..2]);
        assert_eq!(&y[2..], &y1[2..]);
    }

    /// A small `lstm_fir` network: its linear path fitted by the baseline's least squares on
    /// random data, `head` zeroed when `silent_head` (the LSTM then adds nothing).
    fn hybrid(silent_head: bool) -> (super::super::Weights, Fir, Vec<f32>) {
        use crate::model::fir::FirConfig;
        let spec = Spec {
            input: 3,
            hidden: 6,
            layers: 2,
            dropout: 0.2,
            outputs: 2,
        };
        let (runs, steps) = (2, 60);
        let x: Vec<f32> = (0..runs * steps * 3)
            .map(|i| ((i * 7919 % 101) as f32 / 50.0 - 1.0) + (i as f32 * 0.05).sin())
            .collect();
        let y: Vec<f32> = (0..runs * steps * 2)
            .map(|i| (i as f32 * 0.031).cos())
            .collect();
        let fir = Fir::fit(
            &x,
            &y,
            runs,
            steps,
            3,
            2,
            &FirConfig {
                lags: 5,
                ridge: 1e-6,
            },
        )
        .unwrap();
        let mut w = super::super::Weights::init(&spec, 4).unwrap();
        if silent_head {
            w.head_w.fill(0.0);
            w.head_b.fill(0.0);
        }
        w.linear = Some(LinearWeights::from_fir(&fir));
        (w, fir, x[..steps * 3].to_vec())
    }

    #[test]
    fn the_linear_path_alone_is_the_least_squares_fir() {
        use crate::model::ensemble::{Mode, Prepared, predict_sequence};
        let (w, fir, x) = hybrid(true);
        let p = Prepared::new(&w);
        let steps = x.len() / 3;
        let want = fir.predict(&x).unwrap();
        for mode in [Mode::Deterministic, Mode::MonteCarlo] {
            let got = predict_sequence(&p, &x, steps, 4, 9, mode).unwrap();
            for (i, (a, b)) in got.mean.iter().zip(&want).enumerate() {
                assert!((*a as f64 - b).abs() < 1e-4, "{mode:?} {i}: {a} vs {b}");
            }
            assert!(got.std.iter().all(|&s| s < 1e-6), "{mode:?}");
        }
    }

    #[test]
    fn rollouts_and_keyframes_carry_the_history() {
        use crate::model::ensemble::{EnsembleState, Mode, Prepared, rollout, rollout_closed, run};
        let (w, _, x) = hybrid(false);
        let p = Prepared::new(&w);
        let k = 3;
        let mut live = EnsembleState::new(&w.spec, 4, 5, Mode::MonteCarlo).unwrap();
        run(&mut live, &p, &x[..20 * k], 20).unwrap();
        // A keyframe (JSON) of the live state continues exactly as the state itself.
        let thawed: EnsembleState =
            serde_json::from_str(&serde_json::to_string(&live).unwrap()).unwrap();
        assert_eq!(thawed, live);
        let ahead = &x[20 * k..40 * k];
        let a = run(&mut live.clone(), &p, ahead, 20).unwrap();
        let b = rollout(&thawed, &p, ahead, 20).unwrap();
        for (u, v) in a.mean.iter().zip(&b.mean) {
            assert!((u - v).abs() < 1e-5);
        }
        // The closed loop with per-member inputs (all rows equal) is the same forecast, and its
        // members' outputs (which feed the next step) include the linear path.
        let mut feed = |h: usize, _y: &[f32], xs: &mut [f32]| {
            for row in xs.chunks_mut(k) {
                row.copy_from_slice(&ahead[h * k..(h + 1) * k]);
            }
            Ok(())
        };
        let c = rollout_closed(&thawed, &p, 20, true, &mut feed).unwrap();
        for (u, v) in a.mean.iter().zip(&c.summary.mean) {
            assert!((u - v).abs() < 1e-5, "{u} vs {v}");
        }
        // Without the history the forecast differs: it is part of the state.
        let mut cold = thawed.clone();
        cold.linear = None;
        let d = rollout(&cold, &p, ahead, 20).unwrap();
        assert!(
            a.mean
                .iter()
                .zip(&d.mean)
                .any(|(u, v)| (u - v).abs() > 1e-3)
        );
    }

    #[test]
    fn tensors_are_checked_by_name() {
        let spec = Spec {
            input: 3,
            hidden: 4,
            layers: 1,
            dropout: 0.0,
            outputs: 2,
        };
        let l = lin();
        let mut t: NamedTensors = l
            .named()
            .into_iter()
            .map(|(n, s, d)| (n, (s, d.to_vec())))
            .collect();
        assert_eq!(LinearWeights::take(&mut t.clone(), &spec).unwrap(), Some(l));
        t.get_mut(WEIGHT).unwrap().0 = vec![2, 4, 4];
        let e = LinearWeights::take(&mut t.clone(), &spec).unwrap_err();
        assert!(e.contains("linear.weight has shape [2, 4, 4]"), "{e}");
        t.remove(WEIGHT);
        let e = LinearWeights::take(&mut t, &spec).unwrap_err();
        assert!(e.contains("linear.weight is missing"), "{e}");
        let mut h = Some(History::new(1, &PreparedLinear::new(&lin())));
        h.as_mut().unwrap().taps = 9;
        let p = PreparedLinear::new(&lin());
        let e = advance(&mut h, Some(&p), &[0.0; 3], 1, &mut [0.0; 2]).unwrap_err();
        assert!(e.to_string().contains("linear history"), "{e}");
    }
}
