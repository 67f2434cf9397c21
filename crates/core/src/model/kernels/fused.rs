//! The fused LSTM layer step for inference: for a block of rows (members), the input and
//! recurrent products of all four gates accumulate in registers, then the gate nonlinearities,
//! the cell update, `h = o·tanh(C)` and the dropout of the layer's output run on the same
//! registers before anything is stored. Nothing is allocated per call.
//!
//! Weights are packed once ([`PackedLayer::new`]) into panels of `L` hidden units (`L` = 16 on
//! AVX-512, 8 otherwise): panel `p` is `[(input + H) × 4L]`, row `k` holding, for the units
//! `p·L .. p·L + L`, the weights of gates i, f, g, o from input `k` (then from `h_{k − input}`),
//! so one micro-kernel step is one broadcast of an activation and four vector FMAs per row
//! ([`super::simd::rank1_updates`]).
//! Units past H (padding up to a whole panel) have zero weights and bias: their C and h stay
//! exactly 0, so the state buffers can use the padded width `hp` as their row stride.
//!
//! The loop runs panels outer and row blocks inner (a panel, 64 KB at 3×250 on AVX2, stays in L2
//! while every row block uses it). Rows can be split over two tasks ([`super::pair`]) by units (each core
//! reads half the weights) or by rows ([`Split`]). Each output element is computed by one task
//! in one fixed order, so the result does not depend on the split. Owns no model logic.

#[cfg(target_arch = "x86_64")]
use super::simd::{Avx2, Avx512};
use super::simd::{Portable, Simd, rank1_updates, sigmoid_v, tanh_v};
use super::{Isa, blocks, isa, pair};

/// Weights of one LSTM layer in the micro-kernel's layout (see the module doc).
#[derive(Debug, Clone)]
pub struct PackedLayer {
    /// Input width of the layer.
    pub input: usize,
    /// Hidden units H.
    pub hidden: usize,
    /// Units per panel (vector lanes).
    pub lanes: usize,
    /// Panels: `hp / lanes`.
    pub panels: usize,
    /// `panels × (input + hidden) × 4·lanes`.
    w: Vec<f32>,
    /// `panels × 4·lanes` (`b_ih + b_hh`).
    bias: Vec<f32>,
    isa: Isa,
}

/// Lanes (units per panel) the kernels use on this CPU.
pub fn lanes() -> usize {
    lanes_for(isa())
}

pub(super) fn lanes_for(i: Isa) -> usize {
    match i {
        Isa::Avx512 => 16,
        _ => 8,
    }
}

/// `hidden` rounded up to whole panels: the row stride of the state buffers.
pub fn padded(hidden: usize) -> usize {
    hidden.div_ceil(lanes()) * lanes()
}

impl PackedLayer {
    /// Packs PyTorch-layout weights: `w_ih` `[4H × input]`, `w_hh` `[4H × H]`, `bias` `[4H]`
    /// (`b_ih + b_hh`), gate blocks i, f, g, o.
    pub fn new(w_ih: &[f32], w_hh: &[f32], bias: &[f32], input: usize, hidden: usize) -> Self {
        Self::with_isa(w_ih, w_hh, bias, input, hidden, isa())
    }

    fn with_isa(
        w_ih: &[f32],
        w_hh: &[f32],
        bias: &[f32],
        input: usize,
        hidden: usize,
        isa: Isa,
    ) -> Self {
        let l = lanes_for(isa);
        let panels = hidden.div_ceil(l);
        let k_all = input + hidden;
        assert!(w_ih.len() == 4 * hidden * input && w_hh.len() == 4 * hidden * hidden);
        assert!(bias.len() == 4 * hidden);
        let mut w = vec![0f32; panels * k_all * 4 * l];
        let mut b = vec![0f32; panels * 4 * l];
        for p in 0..panels {
            for g in 0..4 {
                for u in 0..l {
                    let j = p * l + u;
                    if j >= hidden {
                        continue;
                    }
                    let row = g * hidden + j;
                    b[p * 4 * l + g * l + u] = bias[row];
                    for k in 0..k_all {
                        let v = if k < input {
                            w_ih[row * input + k]
                        } else {
                            w_hh[row * hidden + k - input]
                        };
                        w[(p * k_all + k) * 4 * l + g * l + u] = v;
                    }
                }
            }
        }
        PackedLayer {
            input,
            hidden,
            lanes: l,
            panels,
            w,
            bias: b,
            isa,
        }
    }

    /// Padded hidden width (row stride of the state buffers).
    pub fn hp(&self) -> usize {
        self.panels * self.lanes
    }
}

/// How a layer step uses the two cores.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Split {
    /// One task.
    None,
    /// Two tasks, each half of the panels (hidden units) for all rows.
    Units,
    /// Two tasks, each half of the rows (members) for all units.
    Rows,
}

/// Buffers of one layer step over `rows` rows. Row strides: `x` has `ldx` (its first `input`
/// values are read), the others the padded width `hp`.
pub struct LayerIo<'a> {
    /// The layer's inputs `[rows × ldx]`.
    pub x: &'a [f32],
    pub ldx: usize,
    /// `h_{t−1}` `[rows × hp]`.
    pub h_prev: &'a [f32],
    /// `C_{t−1}`, overwritten with `C_t`, `[rows × hp]`.
    pub c: &'a mut [f32],
    /// Receives `h_t` `[rows × hp]`.
    pub h_out: &'a mut [f32],
    /// Dropout factors of the layer's output, rows `ldm` apart, `hp` used (none: no
    /// dropout).
    pub mask: Option<&'a [f32]>,
    pub ldm: usize,
    /// Receives the next layer's input, `h_t ⊙ mask` (or `h_t`), `[rows × hp]`.
    pub x_next: Option<&'a mut [f32]>,
    /// Pre-activations added to the products, gate blocks `[rows × 4·hp]` (i, f, g, o, each
    /// `hp` wide): a sequence's input projection computed beforehand (training).
    pub pre: Option<&'a [f32]>,
    /// Receives the gate activations i, f, g, o `[rows × 4·hp]` (for a backward pass).
    pub act: Option<&'a mut [f32]>,
    /// Receives `tanh(C_t)` `[rows × hp]` (for a backward pass).
    pub tanh_c: Option<&'a mut [f32]>,
}

#[derive(Clone, Copy)]
struct Args {
    w: *const f32,
    bias: *const f32,
    input: usize,
    hid: usize,
    k_all: usize,
    x: *const f32,
    ldx: usize,
    h_prev: *const f32,
    hp: usize,
    c: *mut f32,
    h_out: *mut f32,
    mask: *const f32,
    ldm: usize,
    x_next: *mut f32,
    pre: *const f32,
    act: *mut f32,
    tanh_c: *mut f32,
}

// SAFETY: the pointers come from the borrows of one `layer_step` call, which outlive the
// tasks (`pair::join` returns before the borrows end); the tasks write disjoint elements.
unsafe impl Send for Args {}
// SAFETY: as for `Send`: shared across the two tasks, which write disjoint elements.
unsafe impl Sync for Args {}

/// One LSTM layer step for `rows` rows: `C_t`, `h_t` and the next layer's input from the
/// inputs and `h_{t−1}`, the products, gates, cell update and dropout fused (module doc).
pub fn layer_step(layer: &PackedLayer, io: LayerIo<'_>, rows: usize, split: Split) {
    let hp = layer.hp();
    assert!(io.ldx >= layer.input && io.x.len() >= rows.saturating_sub(1) * io.ldx + layer.input);
    assert!(io.h_prev.len() >= rows * hp && io.c.len() >= rows * hp && io.h_out.len() >= rows * hp);
    if let Some(m) = io.mask {
        assert!(io.ldm >= hp && m.len() >= rows.saturating_sub(1) * io.ldm + hp);
    }
    if let Some(x) = &io.x_next {
        assert!(x.len() >= rows * hp);
    }
    if let Some(x) = io.pre {
        assert!(x.len() >= rows * 4 * hp);
    }
    if let Some(x) = &io.act {
        assert!(x.len() >= rows * 4 * hp);
    }
    if let Some(x) = &io.tanh_c {
        assert!(x.len() >= rows * hp);
    }
    if rows == 0 {
        return;
    }
    let a = Args {
        w: layer.w.as_ptr(),
        bias: layer.bias.as_ptr(),
        input: layer.input,
        hid: layer.hidden,
        k_all: layer.input + layer.hidden,
        x: io.x.as_ptr(),
        ldx: io.ldx,
        h_prev: io.h_prev.as_ptr(),
        hp,
        c: io.c.as_mut_ptr(),
        h_out: io.h_out.as_mut_ptr(),
        mask: io.mask.map_or(std::ptr::null(), |m| m.as_ptr()),
        ldm: io.ldm,
        x_next: io.x_next.map_or(std::ptr::null_mut(), |x| x.as_mut_ptr()),
        pre: io.pre.map_or(std::ptr::null(), |x| x.as_ptr()),
        act: io.act.map_or(std::ptr::null_mut(), |x| x.as_mut_ptr()),
        tanh_c: io.tanh_c.map_or(std::ptr::null_mut(), |x| x.as_mut_ptr()),
    };
    let np = layer.panels;
    let split = if rayon::current_num_threads() < 2 {
        Split::None
    } else {
        split
    };
    match split {
        Split::Units if np >= 2 => {
            let half = np / 2;
            pair::join(
                // SAFETY: bounds asserted above; the two tasks write disjoint panels.
                || unsafe { run(layer.isa, &a, 0, rows, 0, half) },
                // SAFETY: bounds asserted above; the two tasks write disjoint panels.
                || unsafe { run(layer.isa, &a, 0, rows, half, np) },
            );
        }
        Split::Rows if rows >= 2 => {
            let half = rows / 2;
            pair::join(
                // SAFETY: bounds asserted above; the two tasks write disjoint rows.
                || unsafe { run(layer.isa, &a, 0, half, 0, np) },
                // SAFETY: bounds asserted above; the two tasks write disjoint rows.
                || unsafe { run(layer.isa, &a, half, rows, 0, np) },
            );
        }
        // SAFETY: bounds asserted above.
        _ => unsafe { run(layer.isa, &a, 0, rows, 0, np) },
    }
}

/// Rows `r0..r1`, panels `p0..p1`, on the ISA's instantiation of [`run_simd`].
///
/// # Safety
/// `a` must describe buffers holding those rows and panels, and the CPU must have `isa`.
unsafe fn run(isa: Isa, a: &Args, r0: usize, r1: usize, p0: usize, p1: usize) {
    // SAFETY: forwarded from the caller.
    unsafe {
        match isa {
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512 => run_avx512(a, r0, r1, p0, p1),
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 => run_avx2(a, r0, r1, p0, p1),
            _ => run_simd::<Portable, 2>(a, r0, r1, p0, p1),
        }
    }
}

// Rows per block (MR): the accumulators are 4·MR vectors, plus 4 of weights and a broadcast
// in the 16 (AVX2) or 32 (AVX-512) vector registers.

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn run_avx2(a: &Args, r0: usize, r1: usize, p0: usize, p1: usize) {
    // SAFETY: forwarded from the caller.
    unsafe { run_simd::<Avx2, 3>(a, r0, r1, p0, p1) }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx2,fma")]
unsafe fn run_avx512(a: &Args, r0: usize, r1: usize, p0: usize, p1: usize) {
    // SAFETY: forwarded from the caller.
    unsafe { run_simd::<Avx512, 6>(a, r0, r1, p0, p1) }
}

/// Panels outer, row blocks of at most `MR` inner (module doc).
#[inline(always)]
unsafe fn run_simd<V: Simd, const MR: usize>(a: &Args, r0: usize, r1: usize, p0: usize, p1: usize) {
    for p in p0..p1 {
        for (start, len) in blocks(r1 - r0, MR) {
            let row = r0 + start;
            // SAFETY: forwarded from the caller.
            unsafe {
                match len {
                    1 => block::<V, 1>(a, row, p),
                    2 if MR > 2 => block::<V, 2>(a, row, p),
                    3 if MR > 3 => block::<V, 3>(a, row, p),
                    4 if MR > 4 => block::<V, 4>(a, row, p),
                    5 if MR > 5 => block::<V, 5>(a, row, p),
                    _ => block::<V, MR>(a, row, p),
                }
            }
        }
    }
}

/// The micro-kernel: rows `row..row + MR`, panel `p` (units `p·L..p·L + L`).
#[inline(always)]
unsafe fn block<V: Simd, const MR: usize>(a: &Args, row: usize, p: usize) {
    let l = V::L;
    // SAFETY: the caller guarantees rows row..row+MR and panel p are inside the buffers, and
    // that the CPU has V's ISA.
    unsafe {
        let w = a.w.add(p * a.k_all * 4 * l);
        let bias = a.bias.add(p * 4 * l);
        let b0 = [
            V::load(bias),
            V::load(bias.add(l)),
            V::load(bias.add(2 * l)),
            V::load(bias.add(3 * l)),
        ];
        let mut acc = [b0; MR];
        if !a.pre.is_null() {
            for (r, accr) in acc.iter_mut().enumerate() {
                let pr = a.pre.add((row + r) * 4 * a.hp + p * l);
                for (g, v) in accr.iter_mut().enumerate() {
                    *v = v.add(V::load(pr.add(g * a.hp)));
                }
            }
        }
        // Inputs, then the recurrent state: two runs of the same rank-1 updates.
        rank1_updates(&mut acc, a.x.add(row * a.ldx), a.ldx, w, 4 * l, a.input);
        let wh = w.add(a.input * 4 * l);
        rank1_updates(&mut acc, a.h_prev.add(row * a.hp), a.hp, wh, 4 * l, a.hid);
        let col = p * l;
        for (r, accr) in acc.iter().enumerate() {
            let off = (row + r) * a.hp + col;
            let i = sigmoid_v(accr[0]);
            let f = sigmoid_v(accr[1]);
            let g = tanh_v(accr[2]);
            let o = sigmoid_v(accr[3]);
            let cp = a.c.add(off);
            let cn = V::fma(f, V::load(cp), i.mul(g));
            cn.store(cp);
            let tc = tanh_v(cn);
            let hv = o.mul(tc);
            hv.store(a.h_out.add(off));
            if !a.act.is_null() {
                let ap = a.act.add((row + r) * 4 * a.hp + col);
                i.store(ap);
                f.store(ap.add(a.hp));
                g.store(ap.add(2 * a.hp));
                o.store(ap.add(3 * a.hp));
            }
            if !a.tanh_c.is_null() {
                tc.store(a.tanh_c.add(off));
            }
            if !a.x_next.is_null() {
                let xv = if a.mask.is_null() {
                    hv
                } else {
                    hv.mul(V::load(a.mask.add((row + r) * a.ldm + col)))
                };
                xv.store(a.x_next.add(off));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[allow(clippy::too_many_arguments)]
    fn reference(
        w_ih: &[f32],
        w_hh: &[f32],
        bias: &[f32],
        input: usize,
        hid: usize,
        x: &[f32],
        h: &[f32],
        c: &mut [f32],
        rows: usize,
    ) -> Vec<f32> {
        let h4 = 4 * hid;
        let mut pre: Vec<f32> = (0..rows).flat_map(|_| bias.iter().copied()).collect();
        let wih_t = super::super::transpose(w_ih, h4, input);
        let whh_t = super::super::transpose(w_hh, h4, hid);
        super::super::matmul_acc(&mut pre, x, &wih_t, rows, input, h4);
        super::super::matmul_acc(&mut pre, h, &whh_t, rows, hid, h4);
        let mut t = vec![0f32; rows * hid];
        let mut ho = vec![0f32; rows * hid];
        super::super::gates_fwd(&mut pre, c, &mut t, &mut ho, rows, hid);
        ho
    }

    #[test]
    fn fused_step_equals_products_and_gates_on_every_path() {
        let isas = super::super::isas_here();
        let val = |i: usize, m: usize| ((i * 2654435761 % m) as f32 / m as f32 - 0.5) * 0.4;
        for &(input, hid, rows) in &[(27, 250, 13), (250, 250, 7), (5, 24, 1), (3, 17, 6)] {
            let w_ih: Vec<f32> = (0..4 * hid * input).map(|i| val(i, 1009)).collect();
            let w_hh: Vec<f32> = (0..4 * hid * hid).map(|i| val(i + 7, 997)).collect();
            let bias: Vec<f32> = (0..4 * hid).map(|i| val(i + 3, 89)).collect();
            let x: Vec<f32> = (0..rows * input).map(|i| 4.0 * val(i + 1, 101)).collect();
            let h: Vec<f32> = (0..rows * hid).map(|i| 2.0 * val(i + 5, 103)).collect();
            let c0: Vec<f32> = (0..rows * hid).map(|i| 3.0 * val(i + 9, 107)).collect();
            let mut c_ref = c0.clone();
            let h_ref = reference(&w_ih, &w_hh, &bias, input, hid, &x, &h, &mut c_ref, rows);
            for &i in &isas {
                let layer = PackedLayer::with_isa(&w_ih, &w_hh, &bias, input, hid, i);
                let hp = layer.hp();
                let pad = |v: &[f32]| {
                    let mut o = vec![0f32; rows * hp];
                    for r in 0..rows {
                        o[r * hp..r * hp + hid].copy_from_slice(&v[r * hid..(r + 1) * hid]);
                    }
                    o
                };
                let mask: Vec<f32> = (0..rows * hp).map(|j| (j % 3) as f32).collect();
                for split in [Split::None, Split::Units, Split::Rows] {
                    let (hpad, mut c) = (pad(&h), pad(&c0));
                    let mut h_out = vec![0f32; rows * hp];
                    let mut x_next = vec![0f32; rows * hp];
                    layer_step(
                        &layer,
                        LayerIo {
                            x: &x,
                            ldx: input,
                            h_prev: &hpad,
                            c: &mut c,
                            h_out: &mut h_out,
                            mask: Some(&mask),
                            ldm: hp,
                            x_next: Some(&mut x_next),
                            pre: None,
                            act: None,
                            tanh_c: None,
                        },
                        rows,
                        split,
                    );
                    let (hr, cr) = (pad(&h_ref), pad(&c_ref));
                    for j in 0..rows * hp {
                        let what = format!("{i:?} {split:?} {input}x{hid} rows {rows} [{j}]");
                        assert!((h_out[j] - hr[j]).abs() <= 1e-5, "h {what}");
                        assert!(
                            (c[j] - cr[j]).abs() <= 1e-5 * (1.0 + cr[j].abs()),
                            "c {what}"
                        );
                        assert_eq!(x_next[j], h_out[j] * mask[j], "x_next {what}");
                    }
                }
            }
        }
    }
}
