//! The forecast's rollout: a copy of the live ensemble stepped over the horizon, layer 1
//! common to the members, on the fused kernel; with the members' own inputs along their own
//! predicted tracks ([`rollout_closed`]).

use super::{
    Engine, EnsembleState, ModelError, Prediction, Prepared, RolloutMasks, Split, check_pair,
    fused, kernels, summarise,
};

/// The forecast: a copy of `state` rolled forward over `x` (`[steps × input]`, standardised,
/// all known in advance), leaving `state` (and its generators) untouched. The same
/// computation as [`run`] on `state.clone()` (masks drawn in the same order) on the fused
/// kernel, layer 1 common to all members; equal to stepping a copy with [`step_reference`] up
/// to float summation order (tested to 1e-5).
pub fn rollout(
    state: &EnsembleState,
    w: &Prepared,
    x: &[f32],
    steps: usize,
) -> Result<Prediction, ModelError> {
    check_pair(state, w, "rollout")?;
    let s = w.spec;
    if x.len() != steps * s.input {
        return Err(ModelError::Input(format!(
            "rollout: {} input values, expected steps {steps} × input {}",
            x.len(),
            s.input
        )));
    }
    let (n, o) = (state.members, s.outputs);
    let mut y = by_layer(state, w, x, steps);
    let mut linear = state.linear.clone();
    let mut mean = vec![0f32; steps * o];
    let mut std = vec![0f32; steps * o];
    for t in 0..steps {
        let x_t = &x[t * s.input..(t + 1) * s.input];
        let y_t = &mut y[t * n * o..(t + 1) * n * o];
        crate::model::linear::advance(&mut linear, w.linear.as_ref(), x_t, n, y_t)?;
        summarise(
            y_t,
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

/// Layer 1 common to the members, one step: its one row from `h` and `c` (`c` updated, the new
/// h into `h_out`), then each member's input to layer 2, `h_out ⊙` its layer-1 mask (`masks`
/// member-major, rows `ldm` apart) or `h_out` itself, into `out` `[members × hp]`.
#[allow(clippy::too_many_arguments)]
pub(super) fn common_layer1(
    layer: &fused::PackedLayer,
    x: &[f32],
    h: &[f32],
    c: &mut [f32],
    h_out: &mut [f32],
    masks: Option<&[f32]>,
    ldm: usize,
    members: usize,
    out: &mut [f32],
) {
    let hp = layer.hp();
    fused::layer_step(
        layer,
        fused::LayerIo {
            x,
            ldx: layer.input,
            h_prev: h,
            c,
            h_out,
            mask: None,
            ldm,
            x_next: None,
            pre: None,
            act: None,
            tanh_c: None,
        },
        1,
        Split::None,
    );
    let h0 = &h_out[..hp];
    for (m, row) in out.chunks_exact_mut(hp).take(members).enumerate() {
        match masks {
            Some(mk) => row
                .iter_mut()
                .zip(h0.iter().zip(&mk[m * ldm..m * ldm + hp]))
                .for_each(|(v, (a, b))| *v = a * b),
            None => row.copy_from_slice(h0),
        }
    }
}

/// The LSTM part of [`rollout`], layer after layer over the whole sequence (the inputs are all
/// known, so nothing of a layer waits for the layers above): layer 1 (common to the members)
/// steps through the sequence; then for each further layer its input products of every step
/// and member are one large product ([`kernels::matmul_packed`]) and only the recurrence
/// (`W_hh`, 1 MB at 3×250, which then stays in each core's L2) runs step by step; the head is
/// one product at the end. The masks are drawn first, in [`Engine::step`]'s order, so the
/// result equals stepping the members one step at a time up to float summation order.
/// Returns every member's outputs `[steps × members × outputs]` without the linear path.
fn by_layer(state: &EnsembleState, w: &Prepared, x: &[f32], steps: usize) -> Vec<f32> {
    let s = w.spec;
    let (n, o, layers) = (state.members, s.outputs, s.layers);
    let mc = state.monte_carlo();
    let mut e = Engine::new(state, w, false);
    let hp = e.hp;
    let ldm = layers * hp;
    // The masks of every step (one set when they are held), member-major per step as drawn
    // by `Engine::step`.
    let held = state.rollout_masks == RolloutMasks::Held;
    let draws = if !mc {
        0
    } else if held {
        1
    } else {
        steps
    };
    let mut masks = vec![0f32; draws * n * ldm];
    let mut rngs = state.rngs.clone();
    for d in 0..draws {
        e.draw_masks(&mut rngs, w);
        masks[d * n * ldm..(d + 1) * n * ldm].copy_from_slice(&e.masks);
    }
    let mask_at = |t: usize, k: usize| -> Option<&[f32]> {
        mc.then(|| &masks[(if held { 0 } else { t }) * n * ldm + k * hp..])
    };
    // Layer 1, common: its h of every step, then each member's input to layer 2.
    let mut xs = vec![0f32; steps * n * hp];
    for t in 0..steps {
        common_layer1(
            &w.packed[0],
            &x[t * s.input..(t + 1) * s.input],
            &e.h[0],
            &mut e.c[0],
            &mut e.h_next[0],
            mask_at(t, 0),
            ldm,
            n,
            &mut xs[t * n * hp..(t + 1) * n * hp],
        );
        std::mem::swap(&mut e.h[0], &mut e.h_next[0]);
    }
    let rows = steps * n;
    let mut pre = vec![0f32; rows * 4 * hp];
    let mut xs_next = vec![0f32; rows * hp];
    for k in 1..layers {
        let bl = &w.by_layer[k - 1];
        for r in pre.chunks_exact_mut(4 * hp) {
            r.copy_from_slice(&bl.bias);
        }
        kernels::matmul_packed(&mut pre, &xs, &bl.w_ih, rows, true);
        for t in 0..steps {
            let (a, b) = (t * n * hp, (t + 1) * n * hp);
            fused::layer_step(
                &bl.recurrence,
                fused::LayerIo {
                    x: &[],
                    ldx: 0,
                    h_prev: &e.h[k],
                    c: &mut e.c[k],
                    h_out: &mut e.h_next[k],
                    mask: mask_at(t, k),
                    ldm,
                    x_next: Some(&mut xs_next[a..b]),
                    pre: Some(&pre[4 * a..4 * b]),
                    act: None,
                    tanh_c: None,
                },
                n,
                w.split,
            );
            std::mem::swap(&mut e.h[k], &mut e.h_next[k]);
        }
        std::mem::swap(&mut xs, &mut xs_next);
    }
    let mut y = vec![0f32; rows * o];
    for r in y.chunks_exact_mut(o) {
        r.copy_from_slice(&w.head_b);
    }
    kernels::matmul_acc_par(&mut y, &xs, &w.head_w_p, rows, hp, o);
    y
}

/// A forecast with every member's trajectory: the members' mean and std per step (as
/// [`Prediction`]) and the members' outputs themselves.
#[derive(Debug, Clone, PartialEq)]
pub struct MemberPrediction {
    /// Mean and population std over members, `[steps × outputs]` each.
    pub summary: Prediction,
    pub members: usize,
    /// Every member's outputs (standardised), `[steps × members × outputs]`.
    pub y: Vec<f32>,
}

/// The closed-loop forecast: a copy of `state` rolled forward `steps` steps, leaving `state`
/// (and its generators) untouched, where each step's inputs are computed from the previous
/// step's outputs.
///
/// Before step `h` (0..steps) it calls `feed(h, y_prev, x)`:
/// - `y_prev` is `[members × outputs]`, every member's standardised outputs of step `h − 1`;
///   for `h = 0` it is **empty** (the state keeps no outputs: a caller that needs the nowcast's
///   member outputs has them from [`step`]);
/// - `x` is to be filled with step `h`'s standardised inputs: `[input]`, shared by all
///   members, when `per_member` is false (layer 1 then runs once, as in [`rollout`]);
///   `[members × input]` when `per_member` is true (layer 1's common state fans out to one
///   state per member at the start, and layer 1 runs per member).
///
/// An error from `feed` stops the rollout and is returned. Masks are drawn in the order of
/// [`run`] and [`rollout`] (per step: layer 1, 2, …, each member from its own generator), so
/// with a feed that returns precomputed inputs it equals [`rollout`] (shared) and [`run`] on a
/// clone (per member, all rows equal) up to float summation order (tested to 1e-5).
#[allow(clippy::type_complexity)] // the signature issue 12 builds on, spelled out
pub fn rollout_closed(
    state: &EnsembleState,
    w: &Prepared,
    steps: usize,
    per_member: bool,
    feed: &mut dyn FnMut(usize, &[f32], &mut [f32]) -> Result<(), ModelError>,
) -> Result<MemberPrediction, ModelError> {
    check_pair(state, w, "rollout_closed")?;
    let (n, o, input) = (state.members, w.spec.outputs, w.spec.input);
    let mut rngs = state.rngs.clone();
    let mc = state.monte_carlo();
    let mut linear = state.linear.clone();
    let mut e = Engine::new(state, w, per_member);
    e.hold = state.rollout_masks == RolloutMasks::Held;
    let mut x = vec![0f32; e.rows0 * input];
    let mut ys = vec![0f32; steps * n * o];
    for t in 0..steps {
        let (done, rest) = ys.split_at_mut(t * n * o);
        let y_prev = if t == 0 {
            &[][..]
        } else {
            &done[(t - 1) * n * o..]
        };
        feed(t, y_prev, &mut x)?;
        if x.iter().any(|v| !v.is_finite()) {
            return Err(ModelError::Input(format!(
                "rollout_closed: step {t}: the feed returned a non-finite input"
            )));
        }
        let y = &mut rest[..n * o];
        e.step(&mut rngs, w, mc, &x, y);
        crate::model::linear::advance(&mut linear, w.linear.as_ref(), &x, n, y)?;
    }
    Ok(member_prediction(ys, n, steps, o))
}

/// Where the per-member work of a closed-loop rollout of `members` beside the LSTM (the
/// tracks and their probes: `daemon::tick::closed_loop`) splits over the two cores (`None`:
/// not split): at half, from 8 members on, when rayon has two threads.
pub fn chunk_split(members: usize) -> Option<usize> {
    (members >= 8 && rayon::current_num_threads() > 1).then_some(members / 2)
}

/// The members' outputs `ys` (`[steps × members × outputs]`) with their mean and std per step.
fn member_prediction(ys: Vec<f32>, members: usize, steps: usize, o: usize) -> MemberPrediction {
    let mut mean = vec![0f32; steps * o];
    let mut std = vec![0f32; steps * o];
    for (t, y) in ys.chunks_exact(members * o).enumerate() {
        summarise(
            y,
            members,
            &mut mean[t * o..(t + 1) * o],
            &mut std[t * o..(t + 1) * o],
        );
    }
    MemberPrediction {
        summary: Prediction {
            steps,
            outputs: o,
            mean,
            std,
        },
        members,
        y: ys,
    }
}
