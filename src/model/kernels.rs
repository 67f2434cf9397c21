//! CPU kernels of the LSTM in plain Rust: a register-blocked `out += A·B` for the recurrent
//! products, a branch-free rational `tanh` (Eigen's float approximation, a few ulp) and the
//! fused gate passes, forward and backward.
//!
//! Each entry point picks the widest instruction set the CPU has at run time (AVX-512, AVX2 +
//! FMA, or portable code) once per call; on one machine the choice, and so every result, is
//! always the same. Owns no model logic: callers pass row-major slices and sizes.

pub mod fused;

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

/// tanh by Eigen's rational approximation (`ptanh_float`), clamped to ±7.9053 where it
/// reaches ±1 in f32. Absolute error below 4e-7 on the whole line.
#[inline(always)]
fn tanh_r<const FMA: bool>(x: f32) -> f32 {
    let x = x.clamp(-7.905_311, 7.905_311);
    let x2 = x * x;
    let mut p = fmadd::<FMA>(x2, -2.760_768_5e-16, 2.000_188e-13);
    p = fmadd::<FMA>(p, x2, -8.604_672e-11);
    p = fmadd::<FMA>(p, x2, 5.122_297e-8);
    p = fmadd::<FMA>(p, x2, 1.485_722_4e-5);
    p = fmadd::<FMA>(p, x2, 6.372_619e-4);
    p = fmadd::<FMA>(p, x2, 4.893_524_5e-3);
    p *= x;
    let mut q = fmadd::<FMA>(x2, 1.198_258_4e-6, 1.185_347e-4);
    q = fmadd::<FMA>(q, x2, 2.268_434_6e-3);
    q = fmadd::<FMA>(q, x2, 4.893_525e-3);
    p / q
}

#[inline(always)]
fn sigmoid_r<const FMA: bool>(x: f32) -> f32 {
    fmadd::<FMA>(0.5, tanh_r::<FMA>(0.5 * x), 0.5)
}

// ---------------------------------------------------------------------------------------------
// out += A·B

#[inline(always)]
fn matmul_acc_body<const NB: usize, const FMA: bool>(
    out: &mut [f32],
    a: &[f32],
    b: &[f32],
    m: usize,
    k: usize,
    n: usize,
) {
    const MB: usize = 4;
    assert!(out.len() >= m * n && a.len() >= m * k && b.len() >= k * n);
    let full = n / NB * NB;
    let mut j0 = 0;
    while j0 < full {
        let mut i0 = 0;
        while i0 < m {
            let mb = MB.min(m - i0);
            if mb == MB {
                let mut acc = [[0f32; NB]; MB];
                for (r, accr) in acc.iter_mut().enumerate() {
                    accr.copy_from_slice(&out[(i0 + r) * n + j0..(i0 + r) * n + j0 + NB]);
                }
                for kk in 0..k {
                    let brow: &[f32; NB] = b[kk * n + j0..kk * n + j0 + NB]
                        .try_into()
                        .unwrap_or_else(|_| unreachable!());
                    for (r, accr) in acc.iter_mut().enumerate() {
                        let av = a[(i0 + r) * k + kk];
                        for c in 0..NB {
                            accr[c] = fmadd::<FMA>(av, brow[c], accr[c]);
                        }
                    }
                }
                for (r, accr) in acc.iter().enumerate() {
                    out[(i0 + r) * n + j0..(i0 + r) * n + j0 + NB].copy_from_slice(accr);
                }
            } else {
                for r in 0..mb {
                    let mut acc = [0f32; NB];
                    acc.copy_from_slice(&out[(i0 + r) * n + j0..(i0 + r) * n + j0 + NB]);
                    for kk in 0..k {
                        let brow: &[f32; NB] = b[kk * n + j0..kk * n + j0 + NB]
                            .try_into()
                            .unwrap_or_else(|_| unreachable!());
                        let av = a[(i0 + r) * k + kk];
                        for c in 0..NB {
                            acc[c] = fmadd::<FMA>(av, brow[c], acc[c]);
                        }
                    }
                    out[(i0 + r) * n + j0..(i0 + r) * n + j0 + NB].copy_from_slice(&acc);
                }
            }
            i0 += mb;
        }
        j0 += NB;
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

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx2,fma")]
unsafe fn matmul_acc_avx512(out: &mut [f32], a: &[f32], b: &[f32], m: usize, k: usize, n: usize) {
    matmul_acc_body::<64, true>(out, a, b, m, k, n)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn matmul_acc_avx2(out: &mut [f32], a: &[f32], b: &[f32], m: usize, k: usize, n: usize) {
    matmul_acc_body::<32, true>(out, a, b, m, k, n)
}

/// `out[m×n] += a[m×k] · b[k×n]`, all row-major, one thread.
pub fn matmul_acc(out: &mut [f32], a: &[f32], b: &[f32], m: usize, k: usize, n: usize) {
    match isa() {
        // SAFETY: the CPU has the features (checked at run time in `isa`).
        #[cfg(target_arch = "x86_64")]
        Isa::Avx512 => unsafe { matmul_acc_avx512(out, a, b, m, k, n) },
        #[cfg(target_arch = "x86_64")]
        Isa::Avx2 => unsafe { matmul_acc_avx2(out, a, b, m, k, n) },
        _ => matmul_acc_body::<16, false>(out, a, b, m, k, n),
    }
}

/// [`matmul_acc`] with the rows of `out` split over two rayon tasks when the product is large
/// enough to pay for it. Each output element is computed by one task in the same order, so the
/// result does not depend on the split.
pub fn matmul_acc_par(out: &mut [f32], a: &[f32], b: &[f32], m: usize, k: usize, n: usize) {
    if m >= 8 && m * k * n >= 1 << 19 && rayon::current_num_threads() > 1 {
        // Split at a multiple of the 4-row block so each half sees the same blocking.
        let top = (m / 2).div_ceil(4) * 4;
        let (o1, o2) = out[..m * n].split_at_mut(top * n);
        let (a1, a2) = a[..m * k].split_at(top * k);
        rayon::join(
            || matmul_acc(o1, a1, b, top, k, n),
            || matmul_acc(o2, a2, b, m - top, k, n),
        );
    } else {
        matmul_acc(out, a, b, m, k, n)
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
        Isa::Avx2 => unsafe { gates_bwd_avx2(s, dh, dc, dpre, rows, hid) },
        _ => gates_bwd_body::<false>(s, dh, dc, dpre, rows, hid),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tanh_matches_std_within_4e7() {
        // Eigen's float tanh is accurate to a few ulp; near ±1 one ulp is 6e-8, so 4e-7 covers 6 ulp.
        let mut worst = 0f32;
        for i in -20000..=20000 {
            let x = i as f32 * 0.001;
            worst = worst.max((tanh_r::<true>(x) - x.tanh()).abs());
            worst = worst.max((tanh_r::<false>(x) - x.tanh()).abs());
        }
        assert!(worst < 4e-7, "worst {worst}");
    }

    #[test]
    fn matmul_matches_naive() {
        for &(m, k, n) in &[
            (1, 3, 5),
            (8, 27, 1000),
            (5, 250, 250),
            (32, 250, 1000),
            (9, 7, 130),
        ] {
            let a: Vec<f32> = (0..m * k)
                .map(|i| ((i * 37 % 101) as f32 - 50.0) / 50.0)
                .collect();
            let b: Vec<f32> = (0..k * n)
                .map(|i| ((i * 53 % 97) as f32 - 48.0) / 48.0)
                .collect();
            let mut out: Vec<f32> = (0..m * n).map(|i| (i % 7) as f32).collect();
            let mut naive = out.clone();
            for i in 0..m {
                for j in 0..n {
                    let mut s = 0f64;
                    for kk in 0..k {
                        s += a[i * k + kk] as f64 * b[kk * n + j] as f64;
                    }
                    naive[i * n + j] += s as f32;
                }
            }
            matmul_acc_par(&mut out, &a, &b, m, k, n);
            for (x, y) in out.iter().zip(&naive) {
                assert!(
                    (x - y).abs() <= 1e-4 * (1.0 + y.abs()),
                    "{m}x{k}x{n}: {x} vs {y}"
                );
            }
        }
    }
}
