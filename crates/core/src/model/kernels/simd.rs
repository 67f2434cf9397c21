//! f32 vectors for the micro-kernels, one trait over the three instruction sets, so that each
//! kernel is written once and instantiated per ISA inside a `#[target_feature]` function
//! (the trait's methods are `#[inline(always)]`: inlined there, their intrinsics compile to
//! the ISA's instructions). A loop over arrays that the compiler is left to vectorise is not
//! enough: on AVX2 it compiled the fused step to scalar code at 3 GFLOP/s.
//!
//! Also the vector `tanh` and `sigmoid` of [`super::tanh_r`], the same operations in the same
//! order (coefficients [`super::TANH_P`], [`super::TANH_Q`]).

use super::{TANH_CLAMP, TANH_P, TANH_Q};

/// `L` f32 lanes and the operations the kernels use. `fma(a, b, c)` is `a·b + c`, fused where
/// the ISA has FMA (AVX2 and AVX-512 paths), two roundings on the portable path.
///
/// # Safety
/// The methods may only run on a CPU with the type's ISA, and pointers must be valid for `L`
/// elements (unaligned is fine).
pub(super) trait Simd: Copy {
    const L: usize;
    unsafe fn load(p: *const f32) -> Self;
    unsafe fn store(self, p: *mut f32);
    unsafe fn splat(x: f32) -> Self;
    unsafe fn add(self, o: Self) -> Self;
    unsafe fn mul(self, o: Self) -> Self;
    unsafe fn div(self, o: Self) -> Self;
    unsafe fn min(self, o: Self) -> Self;
    unsafe fn max(self, o: Self) -> Self;
    unsafe fn fma(a: Self, b: Self, c: Self) -> Self;
}

/// [`super::tanh_r`] on every lane.
#[inline(always)]
pub(super) unsafe fn tanh_v<V: Simd>(x: V) -> V {
    // SAFETY: the caller runs on V's ISA.
    unsafe {
        let s = |v| V::splat(v);
        let x = x.max(s(-TANH_CLAMP)).min(s(TANH_CLAMP));
        let x2 = x.mul(x);
        let mut p = V::fma(x2, s(TANH_P[0]), s(TANH_P[1]));
        for &c in &TANH_P[2..] {
            p = V::fma(p, x2, s(c));
        }
        p = p.mul(x);
        let mut q = V::fma(x2, s(TANH_Q[0]), s(TANH_Q[1]));
        for &c in &TANH_Q[2..] {
            q = V::fma(q, x2, s(c));
        }
        p.div(q)
    }
}

/// `0.5·tanh(0.5·x) + 0.5`, as [`super::sigmoid_r`].
#[inline(always)]
pub(super) unsafe fn sigmoid_v<V: Simd>(x: V) -> V {
    // SAFETY: the caller runs on V's ISA.
    unsafe {
        let half = V::splat(0.5);
        V::fma(half, tanh_v(half.mul(x)), half)
    }
}

/// `acc[r][j] += Σ_k src[r·ld + k] · w[k·ldw + j·L ..][..L]` over `k < len`: the rank-1 updates
/// of `MR` rows by 4 vectors of a weight row, the inner loop of every kernel here. The `MR`
/// broadcasts are loaded first and each weight vector once per `k`: 4·MR accumulators, MR
/// broadcasts and one weight vector in registers (16 on AVX2 at MR = 3, no spills).
#[inline(always)]
#[allow(clippy::needless_range_loop)] // row r of accumulators and broadcasts together
pub(super) unsafe fn rank1_updates<V: Simd, const MR: usize>(
    acc: &mut [[V; 4]; MR],
    src: *const f32,
    ld: usize,
    w: *const f32,
    ldw: usize,
    len: usize,
) {
    // SAFETY: the caller guarantees the rows and columns are inside its buffers and the ISA.
    unsafe {
        for k in 0..len {
            let wk = w.add(k * ldw);
            let av: [V; MR] = std::array::from_fn(|r| V::splat(*src.add(r * ld + k)));
            for g in 0..4 {
                let wv = V::load(wk.add(g * V::L));
                for r in 0..MR {
                    acc[r][g] = V::fma(av[r], wv, acc[r][g]);
                }
            }
        }
    }
}

/// [`matmul_block`] on a block of `rows` rows, `1 ≤ rows ≤ MR`: each row count has its own
/// instantiation, so no row past the block is read or written (a block of 3–5 rows on AVX-512,
/// MR = 6, once fell through to the 6-row kernel and wrote past the end of `o`).
#[inline(always)]
#[allow(clippy::too_many_arguments)] // the block's three operands with their strides
pub(super) unsafe fn matmul_rows<V: Simd, const MR: usize>(
    rows: usize,
    o: *mut f32,
    ldo: usize,
    a: *const f32,
    lda: usize,
    b: *const f32,
    ldb: usize,
    k: usize,
) {
    assert!(
        (1..=MR).contains(&rows),
        "block of {rows} rows, kernel of at most {MR}"
    );
    // SAFETY: forwarded from the caller, for exactly `rows` rows.
    unsafe {
        match rows {
            1 => matmul_block::<V, 1>(o, ldo, a, lda, b, ldb, k),
            2 if MR > 2 => matmul_block::<V, 2>(o, ldo, a, lda, b, ldb, k),
            3 if MR > 3 => matmul_block::<V, 3>(o, ldo, a, lda, b, ldb, k),
            4 if MR > 4 => matmul_block::<V, 4>(o, ldo, a, lda, b, ldb, k),
            5 if MR > 5 => matmul_block::<V, 5>(o, ldo, a, lda, b, ldb, k),
            _ => matmul_block::<V, MR>(o, ldo, a, lda, b, ldb, k),
        }
    }
}

/// `o[MR × 4L] += a[MR × k] · b[k × 4L]` (row strides `ldo`, `lda`, `ldb`).
#[inline(always)]
unsafe fn matmul_block<V: Simd, const MR: usize>(
    o: *mut f32,
    ldo: usize,
    a: *const f32,
    lda: usize,
    b: *const f32,
    ldb: usize,
    k: usize,
) {
    // SAFETY: the caller guarantees the blocks are inside its buffers and the ISA.
    unsafe {
        let mut acc: [[V; 4]; MR] =
            std::array::from_fn(|r| std::array::from_fn(|g| V::load(o.add(r * ldo + g * V::L))));
        rank1_updates(&mut acc, a, lda, b, ldb, k);
        for (r, accr) in acc.iter().enumerate() {
            for (g, v) in accr.iter().enumerate() {
                v.store(o.add(r * ldo + g * V::L));
            }
        }
    }
}

/// The portable path: 8 lanes in an array, no FMA (as `fmadd::<false>`).
#[derive(Clone, Copy)]
pub(super) struct Portable([f32; 8]);

impl Portable {
    #[inline(always)]
    fn zip(self, o: Self, f: impl Fn(f32, f32) -> f32) -> Self {
        Portable(std::array::from_fn(|i| f(self.0[i], o.0[i])))
    }
}

impl Simd for Portable {
    const L: usize = 8;
    #[inline(always)]
    unsafe fn load(p: *const f32) -> Self {
        // SAFETY: the caller guarantees 8 readable elements.
        Portable(unsafe { std::ptr::read_unaligned(p.cast::<[f32; 8]>()) })
    }
    #[inline(always)]
    unsafe fn store(self, p: *mut f32) {
        // SAFETY: the caller guarantees 8 writable elements.
        unsafe { std::ptr::write_unaligned(p.cast::<[f32; 8]>(), self.0) }
    }
    #[inline(always)]
    unsafe fn splat(x: f32) -> Self {
        Portable([x; 8])
    }
    #[inline(always)]
    unsafe fn add(self, o: Self) -> Self {
        self.zip(o, |a, b| a + b)
    }
    #[inline(always)]
    unsafe fn mul(self, o: Self) -> Self {
        self.zip(o, |a, b| a * b)
    }
    #[inline(always)]
    unsafe fn div(self, o: Self) -> Self {
        self.zip(o, |a, b| a / b)
    }
    #[inline(always)]
    unsafe fn min(self, o: Self) -> Self {
        self.zip(o, f32::min)
    }
    #[inline(always)]
    unsafe fn max(self, o: Self) -> Self {
        self.zip(o, f32::max)
    }
    #[inline(always)]
    unsafe fn fma(a: Self, b: Self, c: Self) -> Self {
        a.zip(b, |x, y| x * y).zip(c, |x, y| x + y)
    }
}

#[cfg(target_arch = "x86_64")]
pub(super) use x86::{Avx2, Avx512};

#[cfg(target_arch = "x86_64")]
mod x86 {
    use super::Simd;
    use std::arch::x86_64::*;

    /// AVX2 + FMA: 8 lanes.
    #[derive(Clone, Copy)]
    pub(in super::super) struct Avx2(__m256);

    /// AVX-512F: 16 lanes.
    #[derive(Clone, Copy)]
    pub(in super::super) struct Avx512(__m512);

    /// Implements [`Simd`] for a wrapper of one intrinsic vector type; `$p` is the intrinsics'
    /// prefix. SAFETY of every method: the trait's contract (the CPU has the ISA).
    macro_rules! simd_impl {
        ($t:ident, $lanes:expr, $load:ident, $store:ident, $set1:ident, $add:ident, $mul:ident,
         $div:ident, $min:ident, $max:ident, $fma:ident) => {
            impl Simd for $t {
                const L: usize = $lanes;
                #[inline(always)]
                unsafe fn load(p: *const f32) -> Self {
                    // SAFETY: the trait's contract (the CPU has the ISA; `p` valid for `L` lanes).
                    $t(unsafe { $load(p) })
                }
                #[inline(always)]
                unsafe fn store(self, p: *mut f32) {
                    // SAFETY: the trait's contract (the CPU has the ISA; `p` valid for `L` lanes).
                    unsafe { $store(p, self.0) }
                }
                #[inline(always)]
                unsafe fn splat(x: f32) -> Self {
                    // SAFETY: the trait's contract (the CPU has the ISA; `p` valid for `L` lanes).
                    $t(unsafe { $set1(x) })
                }
                #[inline(always)]
                unsafe fn add(self, o: Self) -> Self {
                    // SAFETY: the trait's contract (the CPU has the ISA; `p` valid for `L` lanes).
                    $t(unsafe { $add(self.0, o.0) })
                }
                #[inline(always)]
                unsafe fn mul(self, o: Self) -> Self {
                    // SAFETY: the trait's contract (the CPU has the ISA; `p` valid for `L` lanes).
                    $t(unsafe { $mul(self.0, o.0) })
                }
                #[inline(always)]
                unsafe fn div(self, o: Self) -> Self {
                    // SAFETY: the trait's contract (the CPU has the ISA; `p` valid for `L` lanes).
                    $t(unsafe { $div(self.0, o.0) })
                }
                #[inline(always)]
                unsafe fn min(self, o: Self) -> Self {
                    // SAFETY: the trait's contract (the CPU has the ISA; `p` valid for `L` lanes).
                    $t(unsafe { $min(self.0, o.0) })
                }
                #[inline(always)]
                unsafe fn max(self, o: Self) -> Self {
                    // SAFETY: the trait's contract (the CPU has the ISA; `p` valid for `L` lanes).
                    $t(unsafe { $max(self.0, o.0) })
                }
                #[inline(always)]
                unsafe fn fma(a: Self, b: Self, c: Self) -> Self {
                    // SAFETY: the trait's contract (the CPU has the ISA; `p` valid for `L` lanes).
                    $t(unsafe { $fma(a.0, b.0, c.0) })
                }
            }
        };
    }

    simd_impl!(
        Avx2,
        8,
        _mm256_loadu_ps,
        _mm256_storeu_ps,
        _mm256_set1_ps,
        _mm256_add_ps,
        _mm256_mul_ps,
        _mm256_div_ps,
        _mm256_min_ps,
        _mm256_max_ps,
        _mm256_fmadd_ps
    );
    simd_impl!(
        Avx512,
        16,
        _mm512_loadu_ps,
        _mm512_storeu_ps,
        _mm512_set1_ps,
        _mm512_add_ps,
        _mm512_mul_ps,
        _mm512_div_ps,
        _mm512_min_ps,
        _mm512_max_ps,
        _mm512_fmadd_ps
    );
}
