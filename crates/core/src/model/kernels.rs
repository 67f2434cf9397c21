//! CPU kernels of the LSTM in plain Rust: `out += A·B` (row-major, or with B packed once into
//! column panels for a product repeated every step), a branch-free rational `tanh` (Eigen's
//! float approximation, a few ulp) and the gate passes, forward and backward; the fused layer
//! step in [`fused`]. The vector code is written once over [`simd::Simd`] and instantiated per
//! instruction set.
//!
//! Each entry point picks the widest instruction set the CPU has at run time (AVX-512, AVX2 +
//! FMA, or portable code) once per call; on one machine the choice, and so every result, is
//! always the same. Owns no model logic: callers pass row-major slices and sizes.

pub mod fused;
pub mod pair;
mod simd;

use simd::Simd;

/// Which code path the kernels take on this CPU.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Isa {
    Avx512,
    Avx2,
    Portable,
}

fn isa() -> Isa {
    #[cfg(target_arch = "x86_64")]
    {
        use std::sync::OnceLock;
        static ISA: OnceLock<Isa> = OnceLock::new();
        *ISA.get_or_init(|| {
            if std::arch::is_x86_feature_detected!("avx512f")
                && std::arch::is_x86_feature_detected!("fma")
            {
                Isa::Avx512
            } else if std::arch::is_x86_feature_detected!("avx2")
                && std::arch::is_x86_feature_detected!("fma")
            {
                Isa::Avx2
            } else {
                Isa::Portable
            }
        })
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        Isa::Portable
    }
}

/// Every instruction set this CPU can run, portable first (the tests run each path).
#[cfg(test)]
fn isas_here() -> Vec<Isa> {
    let mut v = vec![Isa::Portable];
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::is_x86_feature_detected as has;
        if has!("avx2") && has!("fma") {
            v.push(Isa::Avx2);
        }
        if has!("avx512f") && has!("fma") {
            v.push(Isa::Avx512);
        }
    }
    v
}

/// Name of the instruction set the kernels use here (for benchmark reports).
pub fn isa_name() -> &'static str {
    match isa() {
        Isa::Avx512 => "avx512f+fma",
        Isa::Avx2 => "avx2+fma",
        Isa::Portable => "portable",
    }
}

#[inline(always)]
fn fmadd<const FMA: bool>(a: f32, b: f32, c: f32) -> f32 {
    if FMA { a.mul_add(b, c) } else { a * b + c }
}

/// Eigen's float tanh (`ptanh_float`): clamp to ±`TANH_CLAMP` (where it reaches ±1 in f32),
/// then `x·P(x²) / Q(x²)`, coefficients highest order first.
const TANH_CLAMP: f32 = 7.905_311;
const TANH_P: [f32; 7] = [
    -2.760_768_5e-16,
    2.000_188e-13,
    -8.604_672e-11,
    5.122_297e-8,
    1.485_722_4e-5,
    6.372_619e-4,
    4.893_524_5e-3,
];
const TANH_Q: [f32; 4] = [1.198_258_4e-6, 1.185_347e-4, 2.268_434_6e-3, 4.893_525e-3];

/// tanh by Eigen's rational approximation ([`TANH_P`], [`TANH_Q`]). Absolute error below
/// 4e-7 on the whole line.
#[inline(always)]
fn tanh_r<const FMA: bool>(x: f32) -> f32 {
    let x = x.clamp(-TANH_CLAMP, TANH_CLAMP);
    let x2 = x * x;
    let mut p = fmadd::<FMA>(x2, TANH_P[0], TANH_P[1]);
    for &c in &TANH_P[2..] {
        p = fmadd::<FMA>(p, x2, c);
    }
    p *= x;
    let mut q = fmadd::<FMA>(x2, TANH_Q[0], TANH_Q[1]);
    for &c in &TANH_Q[2..] {
        q = fmadd::<FMA>(q, x2, c);
    }
    p / q
}

#[inline(always)]
fn sigmoid_r<const FMA: bool>(x: f32) -> f32 {
    fmadd::<FMA>(0.5, tanh_r::<FMA>(0.5 * x), 0.5)
}

// ---------------------------------------------------------------------------------------------
// out += A·B

/// `out += a·b` on `V` vectors: column blocks of 4 vectors, row blocks of at most `MR`
/// ([`simd::rank1_updates`], the fused step's inner loop), the columns past the last whole
/// block in plain code (`FMA`: fused as `V::fma`).
#[inline(always)]
unsafe fn matmul_simd<V: Simd, const MR: usize, const FMA: bool>(
    out: &mut [f32],
    a: &[f32],
    b: &[f32],
    m: usize,
    k: usize,
    n: usize,
) {
    assert!(out.len() >= m * n && a.len() >= m * k && b.len() >= k * n);
    let nb = 4 * V::L;
    let full = n / nb * nb;
    for j0 in (0..full).step_by(nb) {
        for (i0, len) in blocks(m, MR) {
            // SAFETY: rows i0..i0+len and columns j0..j0+nb are inside the asserted sizes; the
            // caller runs on V's ISA.
            unsafe {
                let o = out.as_mut_ptr().add(i0 * n + j0);
                let (a, b) = (a.as_ptr().add(i0 * k), b.as_ptr().add(j0));
                simd::matmul_rows::<V, MR>(len, o, n, a, k, b, n, k);
            }
        }
    }
    if full < n {
        for i in 0..m {
            let orow = &mut out[i * n + full..i * n + n];
            for kk in 0..k {
                let av = a[i * k + kk];
                let brow = &b[kk * n + full..kk * n + n];
                for (o, bv) in orow.iter_mut().zip(brow) {
                    *o = fmadd::<FMA>(av, *bv, *o);
                }
            }
        }
    }
}

/// Splits `rows` into blocks of at most `mr`: `(start, len)`, as even as possible.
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
#[target_feature(enable = "avx512f,avx2,fma")]
unsafe fn matmul_acc_avx512(out: &mut [f32], a: &[f32], b: &[f32], m: usize, k: usize, n: usize) {
    // SAFETY: forwarded (the CPU has the ISA).
    unsafe { matmul_simd::<simd::Avx512, 6, true>(out, a, b, m, k, n) }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn matmul_acc_avx2(out: &mut [f32], a: &[f32], b: &[f32], m: usize, k: usize, n: usize) {
    // SAFETY: forwarded (the CPU has the ISA).
    unsafe { matmul_simd::<simd::Avx2, 3, true>(out, a, b, m, k, n) }
}

/// `out[m×n] += a[m×k] · b[k×n]`, all row-major, one thread. Each element sums its `k`
/// products in order, whatever the ISA's blocking.
pub fn matmul_acc(out: &mut [f32], a: &[f32], b: &[f32], m: usize, k: usize, n: usize) {
    matmul_acc_on(isa(), out, a, b, m, k, n)
}

/// [`matmul_acc`] on the instruction set `i` (which the CPU must have: [`isa`] or one below it).
fn matmul_acc_on(i: Isa, out: &mut [f32], a: &[f32], b: &[f32], m: usize, k: usize, n: usize) {
    match i {
        // SAFETY: the CPU has the features (checked at run time in `isa`).
        #[cfg(target_arch = "x86_64")]
        Isa::Avx512 => unsafe { matmul_acc_avx512(out, a, b, m, k, n) },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: the CPU has the features (checked at run time in `isa`).
        Isa::Avx2 => unsafe { matmul_acc_avx2(out, a, b, m, k, n) },
        // SAFETY: the portable vectors run anywhere.
        _ => unsafe { matmul_simd::<simd::Portable, 2, false>(out, a, b, m, k, n) },
    }
}

/// A `[k × n]` matrix packed once into column panels of `4L` columns (`L` the ISA's lanes,
/// [`fused::lanes`]), each `[k × 4L]` contiguous and zero past `n`: the layout of
/// [`matmul_packed`], whose row blocks then all read one panel from L2 instead of `k` rows
/// `n` floats apart (a 1 MB `W_hh` at 3×250 does not fit L2).
#[derive(Debug, Clone)]
pub struct PackedB {
    pub k: usize,
    pub n: usize,
    width: usize,
    data: Vec<f32>,
    isa: Isa,
}

impl PackedB {
    /// Packs the row-major `b` `[k × n]`.
    pub fn new(b: &[f32], k: usize, n: usize) -> Self {
        let i = isa();
        let width = 4 * fused::lanes_for(i);
        assert!(b.len() >= k * n);
        let panels = n.div_ceil(width);
        let mut data = vec![0f32; panels * k * width];
        for p in 0..panels {
            let cols = width.min(n - p * width);
            for kk in 0..k {
                let dst = (p * k + kk) * width;
                data[dst..dst + cols].copy_from_slice(&b[kk * n + p * width..][..cols]);
            }
        }
        PackedB {
            k,
            n,
            width,
            data,
            isa: i,
        }
    }
}

/// `out[m×n] += a[m×k] · b` for a [`PackedB`] `b`; each element sums its `k` products in
/// order (as [`matmul_acc`]), so the result does not depend on `par`. With `par` (and two
/// rayon threads) the panels split over two tasks ([`pair::join`]): each core reads half of `b`, which then
/// stays in its L2 from one call to the next (the backward recurrence's `W_hh`).
pub fn matmul_packed(out: &mut [f32], a: &[f32], b: &PackedB, m: usize, par: bool) {
    assert!(out.len() >= m * b.n && a.len() >= m * b.k);
    let panels = b.n.div_ceil(b.width);
    let o = OutPtr(out.as_mut_ptr());
    // SAFETY: sizes asserted above, `b.isa` detected on this CPU; two tasks write disjoint
    // columns (panels) of `out`, which outlives `pair::join`.
    let run = |p0, p1| unsafe { matmul_packed_isa(&o, a, b, m, p0, p1) };
    if par && panels >= 2 && rayon::current_num_threads() > 1 {
        pair::join(|| run(0, panels / 2), || run(panels / 2, panels));
    } else {
        run(0, panels);
    }
}

/// `out` of [`matmul_packed`], shared by its two tasks (they write disjoint columns).
struct OutPtr(*mut f32);
// SAFETY: see `matmul_packed`.
unsafe impl Sync for OutPtr {}

/// # Safety
/// As [`matmul_packed_simd`], on `b.isa`.
unsafe fn matmul_packed_isa(o: &OutPtr, a: &[f32], b: &PackedB, m: usize, p0: usize, p1: usize) {
    // SAFETY: forwarded from the caller.
    unsafe {
        match b.isa {
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512 => matmul_packed_avx512(o.0, a, b, m, p0, p1),
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 => matmul_packed_avx2(o.0, a, b, m, p0, p1),
            _ => matmul_packed_simd::<simd::Portable, 2>(o.0, a, b, m, p0, p1),
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx2,fma")]
unsafe fn matmul_packed_avx512(
    o: *mut f32,
    a: &[f32],
    b: &PackedB,
    m: usize,
    p0: usize,
    p1: usize,
) {
    // SAFETY: forwarded (the CPU has the ISA).
    unsafe { matmul_packed_simd::<simd::Avx512, 6>(o, a, b, m, p0, p1) }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn matmul_packed_avx2(o: *mut f32, a: &[f32], b: &PackedB, m: usize, p0: usize, p1: usize) {
    // SAFETY: forwarded (the CPU has the ISA).
    unsafe { matmul_packed_simd::<simd::Avx2, 3>(o, a, b, m, p0, p1) }
}

/// Panels `p0..p1` outer, row blocks inner; a last, partial panel goes through a scratch
/// block.
///
/// # Safety
/// `out` holds `m × b.n`, `a` `m × b.k`; the CPU has V's ISA.
#[inline(always)]
unsafe fn matmul_packed_simd<V: Simd, const MR: usize>(
    out: *mut f32,
    a: &[f32],
    b: &PackedB,
    m: usize,
    p0: usize,
    p1: usize,
) {
    debug_assert_eq!(b.width, 4 * V::L);
    // Rows in chunks of `MC` (whole row blocks), each chunk through every panel: a chunk of
    // `a` stays in L2 while the panels pass, instead of all of `a` streaming once per panel.
    let mc = MC_ROWS / MR * MR;
    for c0 in (0..m).step_by(mc) {
        let cm = mc.min(m - c0);
        for p in p0..p1 {
            // SAFETY: forwarded from the caller.
            unsafe { panel_rows::<V, MR>(out, a, b, c0, cm, p) };
        }
    }
}

/// Rows of `a` per chunk in [`matmul_packed_simd`]: 120 rows of 256 floats are 120 KB.
const MC_ROWS: usize = 120;

/// Rows `c0..c0 + cm` of `out` for panel `p` of `b`, in row blocks of at most `MR`.
///
/// # Safety
/// As [`matmul_packed_simd`].
#[inline(always)]
unsafe fn panel_rows<V: Simd, const MR: usize>(
    out: *mut f32,
    a: &[f32],
    b: &PackedB,
    c0: usize,
    cm: usize,
    p: usize,
) {
    let (k, n, w) = (b.k, b.n, b.width);
    {
        let j0 = p * w;
        let cols = w.min(n - j0);
        let panel = b.data[p * k * w..].as_ptr();
        for (i0, len) in blocks(cm, MR).map(|(i, l)| (c0 + i, l)) {
            // SAFETY: rows i0..i0+len of `a` and `out`, panel p of `b` (the caller's
            // contract); the scratch holds MR·4L ≤ 6·64 floats.
            unsafe {
                let ap = a.as_ptr().add(i0 * k);
                let full = cols == w;
                let mut tmp = [0f32; 6 * 64];
                let (o, ldo) = if full {
                    (out.add(i0 * n + j0), n)
                } else {
                    for r in 0..len {
                        let src = out.add((i0 + r) * n + j0);
                        std::ptr::copy_nonoverlapping(src, tmp.as_mut_ptr().add(r * w), cols);
                    }
                    (tmp.as_mut_ptr(), w)
                };
                simd::matmul_rows::<V, MR>(len, o, ldo, ap, k, panel, w, k);
                if !full {
                    for r in 0..len {
                        let dst = out.add((i0 + r) * n + j0);
                        std::ptr::copy_nonoverlapping(tmp.as_ptr().add(r * w), dst, cols);
                    }
                }
            }
        }
    }
}

/// [`matmul_acc`] with the rows of `out` split over two tasks ([`pair::join`]) when the product is large
/// enough to pay for it. Each output element is computed by one task in the same order, so the
/// result does not depend on the split.
pub fn matmul_acc_par(out: &mut [f32], a: &[f32], b: &[f32], m: usize, k: usize, n: usize) {
    if m >= 8 && m * k * n >= 1 << 19 && rayon::current_num_threads() > 1 {
        // Split at a multiple of the 4-row block so each half sees the same blocking.
        let top = (m / 2).div_ceil(4) * 4;
        let (o1, o2) = out[..m * n].split_at_mut(top * n);
        let (a1, a2) = a[..m * k].split_at(top * k);
        pair::join(
            || matmul_acc(o1, a1, b, top, k, n),
            || matmul_acc(o2, a2, b, m - top, k, n),
        );
    } else {
        matmul_acc(out, a, b, m, k, n)
    }
}

/// A strided matrix operand of [`gemm`]: element `(r, c)` at `data[r·rs + c·cs]`, so a
/// transpose or a block of a wider matrix is a view, not a copy.
#[derive(Clone, Copy)]
pub struct View<'a> {
    pub data: &'a [f32],
    pub rows: usize,
    pub cols: usize,
    pub rs: usize,
    pub cs: usize,
}

impl View<'_> {
    /// One past the largest index the view reads (0 when it is empty).
    fn extent(&self) -> usize {
        if self.rows == 0 || self.cols == 0 {
            0
        } else {
            (self.rows - 1) * self.rs + (self.cols - 1) * self.cs + 1
        }
    }
}

/// `dst = lhs·rhs`, or `dst += lhs·rhs` with `accumulate`, through the `gemm` crate (candle's
/// own CPU matmul) on the rayon pool: the large products of training (input projections,
/// weight and input gradients), whose operands are blocks and transposes of the layer's
/// buffers. `dst` is `[lhs.rows × rhs.cols]` with rows `dst_rs` apart.
pub fn gemm(dst: &mut [f32], dst_rs: usize, lhs: View<'_>, rhs: View<'_>, accumulate: bool) {
    let (m, k, n) = (lhs.rows, lhs.cols, rhs.cols);
    assert_eq!(rhs.rows, k, "gemm: lhs is {m}×{k}, rhs {}×{n}", rhs.rows);
    assert!(lhs.extent() <= lhs.data.len() && rhs.extent() <= rhs.data.len());
    if m == 0 || n == 0 {
        return;
    }
    assert!(dst_rs >= n && (m - 1) * dst_rs + n <= dst.len());
    if k == 0 {
        if !accumulate {
            for r in 0..m {
                dst[r * dst_rs..r * dst_rs + n].fill(0.0);
            }
        }
        return;
    }
    let threads = rayon::current_num_threads();
    let par = if threads > 1 {
        gemm::Parallelism::Rayon(threads)
    } else {
        gemm::Parallelism::None
    };
    // SAFETY: every index the call touches is in bounds (the extents are checked above), the
    // operands are f32 and `dst` is borrowed mutably, so it aliases neither operand.
    unsafe {
        gemm::gemm(
            m,
            n,
            k,
            dst.as_mut_ptr(),
            1,
            dst_rs as isize,
            accumulate,
            lhs.data.as_ptr(),
            lhs.cs as isize,
            lhs.rs as isize,
            rhs.data.as_ptr(),
            rhs.cs as isize,
            rhs.rs as isize,
            1.0,
            1.0,
            false,
            false,
            false,
            par,
        )
    }
}

/// Transposes a row-major `[rows × cols]` matrix.
pub fn transpose(src: &[f32], rows: usize, cols: usize) -> Vec<f32> {
    let mut t = vec![0f32; rows * cols];
    for r in 0..rows {
        for c in 0..cols {
            t[c * rows + r] = src[r * cols + c];
        }
    }
    t
}

// ---------------------------------------------------------------------------------------------
// Gate passes

#[inline(always)]
fn gates_fwd_body<const FMA: bool>(
    pre: &mut [f32],
    c: &mut [f32],
    tanh_c: &mut [f32],
    h: &mut [f32],
    rows: usize,
    hid: usize,
) {
    for r in 0..rows {
        let p = &mut pre[r * 4 * hid..(r + 1) * 4 * hid];
        let (pi, rest) = p.split_at_mut(hid);
        let (pf, rest) = rest.split_at_mut(hid);
        let (pg, po) = rest.split_at_mut(hid);
        let cr = &mut c[r * hid..(r + 1) * hid];
        let tr = &mut tanh_c[r * hid..(r + 1) * hid];
        let hr = &mut h[r * hid..(r + 1) * hid];
        for j in 0..hid {
            let i = sigmoid_r::<FMA>(pi[j]);
            let f = sigmoid_r::<FMA>(pf[j]);
            let g = tanh_r::<FMA>(pg[j]);
            let o = sigmoid_r::<FMA>(po[j]);
            let cn = fmadd::<FMA>(f, cr[j], i * g);
            let tc = tanh_r::<FMA>(cn);
            pi[j] = i;
            pf[j] = f;
            pg[j] = g;
            po[j] = o;
            cr[j] = cn;
            tr[j] = tc;
            hr[j] = o * tc;
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx2,fma")]
unsafe fn gates_fwd_avx512(
    pre: &mut [f32],
    c: &mut [f32],
    t: &mut [f32],
    h: &mut [f32],
    rows: usize,
    hid: usize,
) {
    gates_fwd_body::<true>(pre, c, t, h, rows, hid)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn gates_fwd_avx2(
    pre: &mut [f32],
    c: &mut [f32],
    t: &mut [f32],
    h: &mut [f32],
    rows: usize,
    hid: usize,
) {
    gates_fwd_body::<true>(pre, c, t, h, rows, hid)
}

/// The LSTM cell's point-wise pass for `rows` rows. `pre` holds the gate pre-activations
/// `[rows × 4H]` (blocks i, f, g, o) and is overwritten with the activations; `c` holds
/// `C_{t−1}` and is overwritten with `C_t`; `tanh_c` and `h` receive `tanh(C_t)` and `h_t`.
pub fn gates_fwd(
    pre: &mut [f32],
    c: &mut [f32],
    tanh_c: &mut [f32],
    h: &mut [f32],
    rows: usize,
    hid: usize,
) {
    assert!(pre.len() >= rows * 4 * hid && c.len() >= rows * hid);
    assert!(tanh_c.len() >= rows * hid && h.len() >= rows * hid);
    match isa() {
        // SAFETY: the CPU has the features (checked at run time in `isa`).
        #[cfg(target_arch = "x86_64")]
        Isa::Avx512 => unsafe { gates_fwd_avx512(pre, c, tanh_c, h, rows, hid) },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: the CPU has the features (checked at run time in `isa`).
        Isa::Avx2 => unsafe { gates_fwd_avx2(pre, c, tanh_c, h, rows, hid) },
        _ => gates_fwd_body::<false>(pre, c, tanh_c, h, rows, hid),
    }
}

/// Inputs of one step of the backward gate pass.
pub struct GatesBwd<'a> {
    /// Activations i, f, g, o `[rows × 4H]` saved by the forward pass.
    pub act: &'a [f32],
    /// `C_{t−1}` `[rows × H]` (zeros at t = 0).
    pub c_prev: &'a [f32],
    /// `tanh(C_t)` `[rows × H]`.
    pub tanh_c: &'a [f32],
}

#[inline(always)]
fn gates_bwd_body<const FMA: bool>(
    s: &GatesBwd,
    dh: &[f32],
    dc: &mut [f32],
    dpre: &mut [f32],
    rows: usize,
    hid: usize,
) {
    for r in 0..rows {
        let a = &s.act[r * 4 * hid..(r + 1) * 4 * hid];
        let (ai, rest) = a.split_at(hid);
        let (af, rest) = rest.split_at(hid);
        let (ag, ao) = rest.split_at(hid);
        let d = &mut dpre[r * 4 * hid..(r + 1) * 4 * hid];
        let (di, rest) = d.split_at_mut(hid);
        let (df, rest) = rest.split_at_mut(hid);
        let (dg, dout) = rest.split_at_mut(hid);
        let cp = &s.c_prev[r * hid..(r + 1) * hid];
        let tc = &s.tanh_c[r * hid..(r + 1) * hid];
        let dhr = &dh[r * hid..(r + 1) * hid];
        let dcr = &mut dc[r * hid..(r + 1) * hid];
        for j in 0..hid {
            let (i, f, g, o) = (ai[j], af[j], ag[j], ao[j]);
            let t = tc[j];
            let dhj = dhr[j];
            let dct = fmadd::<FMA>(dhj * o, 1.0 - t * t, dcr[j]);
            dout[j] = dhj * t * o * (1.0 - o);
            di[j] = dct * g * i * (1.0 - i);
            dg[j] = dct * i * (1.0 - g * g);
            df[j] = dct * cp[j] * f * (1.0 - f);
            dcr[j] = dct * f;
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx2,fma")]
unsafe fn gates_bwd_avx512(
    s: &GatesBwd,
    dh: &[f32],
    dc: &mut [f32],
    dpre: &mut [f32],
    rows: usize,
    hid: usize,
) {
    gates_bwd_body::<true>(s, dh, dc, dpre, rows, hid)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn gates_bwd_avx2(
    s: &GatesBwd,
    dh: &[f32],
    dc: &mut [f32],
    dpre: &mut [f32],
    rows: usize,
    hid: usize,
) {
    gates_bwd_body::<true>(s, dh, dc, dpre, rows, hid)
}

/// Backward of [`gates_fwd`] for one step: from `dh` (total gradient of `h_t`) and `dc`
/// (gradient of `C_t` from step t+1, overwritten with the gradient of `C_{t−1}`), writes the
/// gradient of the pre-activations into `dpre` `[rows × 4H]`.
pub fn gates_bwd(
    s: &GatesBwd,
    dh: &[f32],
    dc: &mut [f32],
    dpre: &mut [f32],
    rows: usize,
    hid: usize,
) {
    assert!(s.act.len() >= rows * 4 * hid && dpre.len() >= rows * 4 * hid);
    assert!(s.c_prev.len() >= rows * hid && s.tanh_c.len() >= rows * hid);
    assert!(dh.len() >= rows * hid && dc.len() >= rows * hid);
    match isa() {
        // SAFETY: the CPU has the features (checked at run time in `isa`).
        #[cfg(target_arch = "x86_64")]
        Isa::Avx512 => unsafe { gates_bwd_avx512(s, dh, dc, dpre, rows, hid) },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: the CPU has the features (checked at run time in `isa`).
        Isa::Avx2 => unsafe { gates_bwd_avx2(s, dh, dc, dpre, rows, hid) },
        _ => gates_bwd_body::<false>(s, dh, dc, dpre, rows, hid),
    }
}

#[cfg(test)]
mod tests;
