//! The fused LSTM layer step for inference: for a block of rows (members), the input and
//! recurrent products of all four gates accumulate in registers, then the gate nonlinearities,
//! the cell update, `h = o·tanh(C)` and the dropout of the layer's output run on the same
//! registers before anything is stored. Nothing is allocated per call.
//!
//! Weights are packed once ([`PackedLayer::new`]) into panels of `L` hidden units (`L` = 16 on
//! AVX-512, 8 otherwise): panel `p` is `[(input + H) × 4L]`, row `k` holding, for the units
//! `p·L .. p·L + L`, the weights of gates i, f, g, o from input `k` (then from `h_{k − input}`),
//! so one micro-kernel step is one broadcast of an activation and four vector FMAs per row.
//! Units past H (padding up to a whole panel) have zero weights and bias: their C and h stay
//! exactly 0, so the state buffers can use the padded width `hp` as their row stride.
//!
//! The loop runs panels outer and row blocks inner (a panel, 128 KB at 3×250, stays in L2
//! while every row block uses it). Rows can be split over two rayon tasks by units (each core
//! reads half the weights) or by rows ([`Split`]). Each output element is computed by one task
//! in one fixed order, so the result does not depend on the split. Owns no model logic.

use super::{Isa, fmadd, isa, sigmoid_r, tanh_r};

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

fn lanes_for(i: Isa) -> usize {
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
// tasks (rayon::join returns before the borrows end); the tasks write disjoint elements.
unsafe impl Send for Args {}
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
            // SAFETY (both): bounds asserted above; the two tasks write disjoint panels.
            rayon::join(
                || unsafe { run(layer.isa, &a, 0, rows, 0, half) },
                || unsafe { run(layer.isa, &a, 0, rows, half, np) },
            );
        }
        Split::Rows if rows >= 2 => {
            let half = rows / 2;
            // SAFETY (both): bounds asserted above; the two tasks write disjoint rows.
            rayon::join(
                || unsafe { run(layer.isa, &a, 0, half, 0, np) },
                || unsafe { run(layer.isa, &a, half, rows, 0, np) },
            );
        }
        // SAFETY: bounds asserted above.
        _ => unsafe { run(layer.isa, &a, 0, rows, 0, np) },
    }
}

/// Rows `r0..r1`, panels `p0..p1`.
///
/// # Safety
/// `a` must describe buffers holding those rows and panels, and the CPU must have `isa`.
unsafe fn run(isa: Isa, a: &Args, r0: usize, r1: usize, p0: usize, p1: usize) {
    // SAFETY: forwarded from the caller.
    unsafe {
        match isa {
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512 => avx512::run(a, r0, r1, p0, p1),
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 => run_avx2(a, r0, r1, p0, p1),
            _ => run_generic::<8, 2, false>(a, r0, r1, p0, p1),
        }
    }
}

/// Splits `rows` into blocks of at most `mr`, as even as possible.
#[inline(always)]
fn blocks(rows: usize, mr: usize) -> impl Iterator<Item = (usize, usize)> {
    let nb = rows.div_ceil(mr);
    let (base, extra) = (rows / nb.max(1), rows % nb.max(1));
    (0..nb).scan(0, move |r, b| {
        let len = base + usize::from(b < extra);
        let start = *r;
        *r += len;
        Some((start, len))
    })
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn run_avx2(a: &Args, r0: usize, r1: usize, p0: usize, p1: usize) {
    // SAFETY: forwarded from the caller.
    unsafe { run_generic::<8, 3, true>(a, r0, r1, p0, p1) }
}

#[inline(always)]
unsafe fn run_generic<const L: usize, const MR: usize, const FMA: bool>(
    a: &Args,
    r0: usize,
    r1: usize,
    p0: usize,
    p1: usize,
) {
    for p in p0..p1 {
        for (start, len) in blocks(r1 - r0, MR) {
            let row = r0 + start;
            // SAFETY: forwarded from the caller.
            unsafe {
                match len {
                    1 => block_generic::<L, 1, FMA>(a, row, p),
                    2 => block_generic::<L, 2, FMA>(a, row, p),
                    _ => block_generic::<L, MR, FMA>(a, row, p),
                }
            }
        }
    }
}

/// The portable micro-kernel (arrays the compiler vectorises).
#[inline(always)]
#[allow(clippy::needless_range_loop)] // lanes u of four gate arrays at once
unsafe fn block_generic<const L: usize, const MR: usize, const FMA: bool>(
    a: &Args,
    row: usize,
    p: usize,
) {
    // SAFETY: the caller guarantees rows row..row+MR and panel p are inside the buffers.
    unsafe {
        let w = a.w.add(p * a.k_all * 4 * L);
        let bias = std::slice::from_raw_parts(a.bias.add(p * 4 * L), 4 * L);
        let mut acc = [[[0f32; L]; 4]; MR];
        for (r, accr) in acc.iter_mut().enumerate() {
            for (g, accg) in accr.iter_mut().enumerate() {
                accg.copy_from_slice(&bias[g * L..(g + 1) * L]);
                if !a.pre.is_null() {
                    let pr = a.pre.add((row + r) * 4 * a.hp + g * a.hp + p * L);
                    for (u, v) in accg.iter_mut().enumerate() {
                        *v += *pr.add(u);
                    }
                }
            }
        }
        // Inputs, then the recurrent state: two runs of the same rank-1 updates.
        for (src, ld, k0, len) in [(a.x, a.ldx, 0, a.input), (a.h_prev, a.hp, a.input, a.hid)] {
            for k in 0..len {
                let b = std::slice::from_raw_parts(w.add((k0 + k) * 4 * L), 4 * L);
                for (r, accr) in acc.iter_mut().enumerate() {
                    let av = *src.add((row + r) * ld + k);
                    for (g, accg) in accr.iter_mut().enumerate() {
                        for (o, bv) in accg.iter_mut().zip(&b[g * L..(g + 1) * L]) {
                            *o = fmadd::<FMA>(av, *bv, *o);
                        }
                    }
                }
            }
        }
        let col = p * L;
        for (r, accr) in acc.iter().enumerate() {
            let off = (row + r) * a.hp + col;
            for u in 0..L {
                let i = sigmoid_r::<FMA>(accr[0][u]);
                let f = sigmoid_r::<FMA>(accr[1][u]);
                let g = tanh_r::<FMA>(accr[2][u]);
                let o = sigmoid_r::<FMA>(accr[3][u]);
                let cp = a.c.add(off + u);
                let cn = fmadd::<FMA>(f, *cp, i * g);
                *cp = cn;
                let tc = tanh_r::<FMA>(cn);
                let h = o * tc;
                *a.h_out.add(off + u) = h;
                if !a.act.is_null() {
                    let ap = a.act.add((row + r) * 4 * a.hp + col + u);
                    *ap = i;
                    *ap.add(a.hp) = f;
                    *ap.add(2 * a.hp) = g;
                    *ap.add(3 * a.hp) = o;
                }
                if !a.tanh_c.is_null() {
                    *a.tanh_c.add(off + u) = tc;
                }
                if !a.x_next.is_null() {
                    *a.x_next.add(off + u) = if a.mask.is_null() {
                        h
                    } else {
                        h * *a.mask.add((row + r) * a.ldm + col + u)
                    };
                }
            }
        }
    }
}

#[cfg(target_arch = "x86_64")]
mod avx512 {
    use super::Args;
    use std::arch::x86_64::*;

    const L: usize = 16;

    #[inline]
    #[target_feature(enable = "avx512f,fma")]
    fn tanh_v(x: __m512) -> __m512 {
        // Eigen's rational tanh, the same operations in the same order as `tanh_r::<true>`.
        let x = _mm512_min_ps(
            _mm512_max_ps(x, _mm512_set1_ps(-7.905_311)),
            _mm512_set1_ps(7.905_311),
        );
        let x2 = _mm512_mul_ps(x, x);
        let s = _mm512_set1_ps;
        let mut p = _mm512_fmadd_ps(x2, s(-2.760_768_5e-16), s(2.000_188e-13));
        p = _mm512_fmadd_ps(p, x2, s(-8.604_672e-11));
        p = _mm512_fmadd_ps(p, x2, s(5.122_297e-8));
        p = _mm512_fmadd_ps(p, x2, s(1.485_722_4e-5));
        p = _mm512_fmadd_ps(p, x2, s(6.372_619e-4));
        p = _mm512_fmadd_ps(p, x2, s(4.893_524_5e-3));
        p = _mm512_mul_ps(p, x);
        let mut q = _mm512_fmadd_ps(x2, s(1.198_258_4e-6), s(1.185_347e-4));
        q = _mm512_fmadd_ps(q, x2, s(2.268_434_6e-3));
        q = _mm512_fmadd_ps(q, x2, s(4.893_525e-3));
        _mm512_div_ps(p, q)
    }

    #[inline]
    #[target_feature(enable = "avx512f,fma")]
    fn sigmoid_v(x: __m512) -> __m512 {
        let half = _mm512_set1_ps(0.5);
        _mm512_fmadd_ps(half, tanh_v(_mm512_mul_ps(half, x)), half)
    }

    #[target_feature(enable = "avx512f,fma")]
    pub(super) unsafe fn run(a: &Args, r0: usize, r1: usize, p0: usize, p1: usize) {
        for p in p0..p1 {
            for (start, len) in super::blocks(r1 - r0, 6) {
                let row = r0 + start;
                // SAFETY: forwarded from the caller.
                unsafe {
                    match len {
                        1 => block::<1>(a, row, p),
                        2 => block::<2>(a, row, p),
                        3 => block::<3>(a, row, p),
                        4 => block::<4>(a, row, p),
                        5 => block::<5>(a, row, p),
                        _ => block::<6>(a, row, p),
                    }
                }
            }
        }
    }

    #[inline]
    #[target_feature(enable = "avx512f,fma")]
    #[allow(clippy::needless_range_loop)] // gate g of accumulators and weights together
    unsafe fn block<const MR: usize>(a: &Args, row: usize, p: usize) {
        // SAFETY: the caller guarantees rows row..row+MR and panel p are inside the buffers.
        unsafe {
            let w = a.w.add(p * a.k_all * 4 * L);
            let bias = a.bias.add(p * 4 * L);
            let b0 = [
                _mm512_loadu_ps(bias),
                _mm512_loadu_ps(bias.add(L)),
                _mm512_loadu_ps(bias.add(2 * L)),
                _mm512_loadu_ps(bias.add(3 * L)),
            ];
            let mut acc = [b0; MR];
            if !a.pre.is_null() {
                for (r, accr) in acc.iter_mut().enumerate() {
                    let pr = a.pre.add((row + r) * 4 * a.hp + p * L);
                    for g in 0..4 {
                        accr[g] = _mm512_add_ps(accr[g], _mm512_loadu_ps(pr.add(g * a.hp)));
                    }
                }
            }
            let x = a.x.add(row * a.ldx);
            for k in 0..a.input {
                let wk = w.add(k * 4 * L);
                let wv = [
                    _mm512_loadu_ps(wk),
                    _mm512_loadu_ps(wk.add(L)),
                    _mm512_loadu_ps(wk.add(2 * L)),
                    _mm512_loadu_ps(wk.add(3 * L)),
                ];
                for (r, accr) in acc.iter_mut().enumerate() {
                    let av = _mm512_set1_ps(*x.add(r * a.ldx + k));
                    for g in 0..4 {
                        accr[g] = _mm512_fmadd_ps(av, wv[g], accr[g]);
                    }
                }
            }
            let h = a.h_prev.add(row * a.hp);
            let wh = w.add(a.input * 4 * L);
            for k in 0..a.hid {
                let wk = wh.add(k * 4 * L);
                let wv = [
                    _mm512_loadu_ps(wk),
                    _mm512_loadu_ps(wk.add(L)),
                    _mm512_loadu_ps(wk.add(2 * L)),
                    _mm512_loadu_ps(wk.add(3 * L)),
                ];
                for (r, accr) in acc.iter_mut().enumerate() {
                    let av = _mm512_set1_ps(*h.add(r * a.hp + k));
                    for g in 0..4 {
                        accr[g] = _mm512_fmadd_ps(av, wv[g], accr[g]);
                    }
                }
            }
            let col = p * L;
            for (r, accr) in acc.iter().enumerate() {
                let off = (row + r) * a.hp + col;
                let i = sigmoid_v(accr[0]);
                let f = sigmoid_v(accr[1]);
                let g = tanh_v(accr[2]);
                let o = sigmoid_v(accr[3]);
                let cp = a.c.add(off);
                let cn = _mm512_fmadd_ps(f, _mm512_loadu_ps(cp), _mm512_mul_ps(i, g));
                _mm512_storeu_ps(cp, cn);
                let tc = tanh_v(cn);
                let hv = _mm512_mul_ps(o, tc);
                _mm512_storeu_ps(a.h_out.add(off), hv);
                if !a.act.is_null() {
                    let ap = a.act.add((row + r) * 4 * a.hp + col);
                    _mm512_storeu_ps(ap, i);
                    _mm512_storeu_ps(ap.add(a.hp), f);
                    _mm512_storeu_ps(ap.add(2 * a.hp), g);
                    _mm512_storeu_ps(ap.add(3 * a.hp), o);
                }
                if !a.tanh_c.is_null() {
                    _mm512_storeu_ps(a.tanh_c.add(off), tc);
                }
                if !a.x_next.is_null() {
                    let xv = if a.mask.is_null() {
                        hv
                    } else {
                        _mm512_mul_ps(hv, _mm512_loadu_ps(a.mask.add((row + r) * a.ldm + col)))
                    };
                    _mm512_storeu_ps(a.x_next.add(off), xv);
                }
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
        let mut isas = vec![Isa::Portable];
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx2")
                && std::arch::is_x86_feature_detected!("fma")
            {
                isas.push(Isa::Avx2);
            }
            if std::arch::is_x86_feature_detected!("avx512f") {
                isas.push(Isa::Avx512);
            }
        }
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

    #[test]
    fn row_blocks_cover_the_rows_evenly() {
        for rows in 1..40 {
            for mr in 1..8 {
                let b: Vec<_> = blocks(rows, mr).collect();
                assert_eq!(b.iter().map(|x| x.1).sum::<usize>(), rows);
                assert!(b.iter().all(|x| x.1 >= 1 && x.1 <= mr));
                let mut next = 0;
                for (s, l) in b {
                    assert_eq!(s, next);
                    next += l;
                }
            }
        }
    }
}
