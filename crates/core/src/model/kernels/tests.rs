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

/// `a` `[m × k]` and `b` `[k × n]` with values in [−1, 1].
fn operands(m: usize, k: usize, n: usize) -> (Vec<f32>, Vec<f32>) {
    let a = (0..m * k)
        .map(|i| ((i * 37 % 101) as f32 - 50.0) / 50.0)
        .collect();
    let b = (0..k * n)
        .map(|i| ((i * 53 % 97) as f32 - 48.0) / 48.0)
        .collect();
    (a, b)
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
        let (a, b) = operands(m, k, n);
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

/// Every row count from 1 to past two blocks on every path this CPU has: a block shorter
/// than the kernel's MR must touch its own rows only (the AVX-512 path once wrote past
/// them, corrupting the heap). The rows after `m` are a guard that must stay as it was.
#[test]
fn every_row_count_on_every_path_writes_its_rows_only() {
    let (k, n) = (19, 150);
    for &i in &isas_here() {
        for m in 1..=14 {
            let (a, b) = operands(m, k, n);
            let guard = 4 * n;
            let mut out: Vec<f32> = (0..m * n + guard).map(|j| (j % 5) as f32).collect();
            let before = out.clone();
            matmul_acc_on(i, &mut out, &a[..m * k], &b, m, k, n);
            for r in 0..m {
                for j in 0..n {
                    let s: f64 = (0..k)
                        .map(|kk| (a[r * k + kk] * b[kk * n + j]) as f64)
                        .sum();
                    let want = before[r * n + j] + s as f32;
                    let got = out[r * n + j];
                    assert!(
                        (got - want).abs() <= 1e-4 * (1.0 + want.abs()),
                        "{i:?} m {m} [{r},{j}]"
                    );
                }
            }
            assert_eq!(
                out[m * n..],
                before[m * n..],
                "{i:?} m {m}: wrote past the rows"
            );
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

#[test]
fn packed_product_equals_matmul_acc() {
    for &(m, k, n) in &[(1, 3, 5), (8, 1024, 256), (7, 33, 70), (3, 16, 32)] {
        let (a, b) = operands(m, k, n);
        let init: Vec<f32> = (0..m * n).map(|i| (i % 7) as f32).collect();
        let (mut x, mut y) = (init.clone(), init);
        matmul_acc(&mut x, &a, &b, m, k, n);
        matmul_packed(&mut y, &a, &PackedB::new(&b, k, n), m, true);
        assert_eq!(x, y, "{m}x{k}x{n}");
    }
}

#[test]
fn strided_gemm_equals_the_naive_product_of_its_views() {
    // lhs = Aᵀ for A [k × m] stored with padding columns, rhs a block of a wider matrix;
    // dst rows wider than n, accumulated into.
    let (m, k, n) = (13, 37, 11);
    let (a, _) = operands(k, m + 3, 1);
    let (wide, _) = operands(k, n + 5, 1);
    let lhs = View {
        data: &a,
        rows: m,
        cols: k,
        rs: 1,
        cs: m + 3,
    };
    let rhs = View {
        data: &wide[2..],
        rows: k,
        cols: n,
        rs: n + 5,
        cs: 1,
    };
    let ld = n + 4;
    let mut dst = vec![0.5f32; m * ld];
    gemm(&mut dst, ld, lhs, rhs, true);
    for r in 0..m {
        for c in 0..n {
            let want: f32 = 0.5
                + (0..k)
                    .map(|i| a[i * (m + 3) + r] * wide[2 + i * (n + 5) + c])
                    .sum::<f32>();
            let got = dst[r * ld + c];
            assert!(
                (got - want).abs() <= 1e-4 * want.abs().max(1.0),
                "{r},{c}: {got} vs {want}"
            );
        }
        assert!(
            dst[r * ld + n..(r + 1) * ld].iter().all(|&v| v == 0.5),
            "padding untouched"
        );
    }
    let mut fresh = vec![7.0f32; m * ld];
    gemm(&mut fresh, ld, lhs, rhs, false);
    assert!((fresh[0] - (dst[0] - 0.5)).abs() < 1e-4);
}
