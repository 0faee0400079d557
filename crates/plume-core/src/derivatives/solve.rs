//! Dense `n × n` linear algebra for the derivatives and the implicit integrators: the
//! inverse of a symmetric positive-definite `M` by Cholesky, `−M⁻¹·A`, and the LU
//! factorisation of a general matrix with its solve. Row-major.
//!
//! O(n³): a chain's `M⁻¹` is dense, so is the product, and this is most of the cost
//! of the derivatives past a dozen joints. The loops run along contiguous rows, which
//! LLVM vectorises; on CPUs with AVX2 and FMA they are compiled a second time with
//! those features and fused multiply-adds ([`MulAdd`]), chosen at run time by the
//! caller (`fused`). The two builds agree to rounding.

use crate::spatial::fma::{Fused, MulAdd, Separate};

/// `M⁻¹` of a symmetric positive-definite `m` (row-major `n × n`), or the index and
/// value of the first pivot that is not positive. `fused`: the AVX2 + FMA build,
/// which the caller has checked this CPU has.
pub(super) fn spd_inverse(m: &[f64], n: usize, fused: bool) -> Result<Vec<f64>, (usize, f64)> {
    #[cfg(target_arch = "x86_64")]
    if fused {
        // SAFETY: the caller passes `fused` only where `Simd::detected()` found AVX2
        // and FMA.
        return unsafe { spd_inverse_fma(m, n) };
    }
    let _ = fused;
    spd_inverse_with::<Separate>(m, n)
}

/// `(−A·B, −A·C)` of row-major `n × n` matrices, in one pass over `A`. `fused` as for
/// [`spd_inverse`].
pub(super) fn neg_products(
    a: &[f64],
    b: &[f64],
    c: &[f64],
    n: usize,
    fused: bool,
) -> (Vec<f64>, Vec<f64>) {
    #[cfg(target_arch = "x86_64")]
    if fused {
        // SAFETY: as in `spd_inverse`.
        return unsafe { neg_products_fma(a, b, c, n) };
    }
    let _ = fused;
    neg_products_with::<Separate>(a, b, c, n)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn spd_inverse_fma(m: &[f64], n: usize) -> Result<Vec<f64>, (usize, f64)> {
    spd_inverse_with::<Fused>(m, n)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn neg_products_fma(a: &[f64], b: &[f64], c: &[f64], n: usize) -> (Vec<f64>, Vec<f64>) {
    neg_products_with::<Fused>(a, b, c, n)
}

/// In-place LU factorisation with partial pivoting of the row-major `n×n` matrix `m`
/// (`L` below the diagonal, unit diagonal implied, `U` on and above), row swaps in
/// `pivots`. `fused` as for [`spd_inverse`]. A zero pivot leaves ∞ or NaN in the
/// factors, which [`lu_solve`] passes on: the caller checks its result.
pub(crate) fn lu_factor(m: &mut [f64], pivots: &mut [usize], n: usize, fused: bool) {
    #[cfg(target_arch = "x86_64")]
    if fused {
        // SAFETY: as in `spd_inverse`.
        return unsafe { lu_factor_fma(m, pivots, n) };
    }
    let _ = fused;
    lu_factor_with::<Separate>(m, pivots, n)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn lu_factor_fma(m: &mut [f64], pivots: &mut [usize], n: usize) {
    lu_factor_with::<Fused>(m, pivots, n)
}

/// Columns per panel of the blocked factorisation. The panel's rows of `U` (32 rows
/// of up to 1000 columns: 256 KB) stay in L2 while every row below takes its update.
const PANEL: usize = 32;

/// Blocked right-looking LU (LAPACK's `getrf` order): factor a panel of [`PANEL`]
/// columns with partial pivoting, updating only inside it; then the panel's rows to
/// the right (`U₁₂ = L₁₁⁻¹·A₁₂`) and every row below (`A₂₂ −= L₂₁·U₁₂`, four panel rows
/// per pass over a row). Each entry receives the same multiply-adds in the same order
/// as in the unblocked algorithm, so the factors are the same to the bit; only the
/// order in which entries are visited changes, which keeps the row being updated in
/// L1 across a whole panel instead of streaming the matrix once per column.
#[inline(always)]
fn lu_factor_with<M: MulAdd>(m: &mut [f64], pivots: &mut [usize], n: usize) {
    for k0 in (0..n).step_by(PANEL) {
        let k1 = (k0 + PANEL).min(n);
        for k in k0..k1 {
            let p = (k..n)
                .max_by(|&a, &b| m[a * n + k].abs().total_cmp(&m[b * n + k].abs()))
                .unwrap_or(k);
            pivots[k] = p;
            if p != k {
                for c in 0..n {
                    m.swap(k * n + c, p * n + c);
                }
            }
            let d = m[k * n + k];
            let (top, bottom) = m.split_at_mut((k + 1) * n);
            let pivot_row = &top[k * n + k + 1..k * n + k1];
            for row in bottom.chunks_exact_mut(n) {
                let f = row[k] / d;
                row[k] = f;
                axpy::<M>(&mut row[k + 1..k1], -f, pivot_row);
            }
        }
        if k1 == n {
            break;
        }
        // U₁₂: each panel row takes the rows above it in the panel.
        for k in k0 + 1..k1 {
            let (above, rest) = m.split_at_mut(k * n);
            let row = &mut rest[..n];
            update_row::<M>(row, above, n, k0, k, k1);
        }
        // A₂₂ −= L₂₁·U₁₂.
        let (top, bottom) = m.split_at_mut(k1 * n);
        for row in bottom.chunks_exact_mut(n) {
            update_row::<M>(row, top, n, k0, k1, k1);
        }
    }
}

/// `row[from..] −= Σ_{j ∈ k0..k} row[j]·rows[j][from..]`, in increasing `j`, four `j`
/// per pass over the row.
#[inline(always)]
fn update_row<M: MulAdd>(
    row: &mut [f64],
    rows: &[f64],
    n: usize,
    k0: usize,
    k: usize,
    from: usize,
) {
    let (l, y) = row.split_at_mut(from);
    let x = |j: usize| &rows[j * n + from..(j + 1) * n];
    let mut j = k0;
    while j + 4 <= k {
        let (a0, a1, a2, a3) = (-l[j], -l[j + 1], -l[j + 2], -l[j + 3]);
        let xs = x(j).iter().zip(x(j + 1)).zip(x(j + 2)).zip(x(j + 3));
        for (y, (((&x0, &x1), &x2), &x3)) in y.iter_mut().zip(xs) {
            let t = M::mul_add(a0, x0, *y);
            let t = M::mul_add(a1, x1, t);
            let t = M::mul_add(a2, x2, t);
            *y = M::mul_add(a3, x3, t);
        }
        j += 4;
    }
    for (j, &lj) in l.iter().enumerate().take(k).skip(j) {
        axpy::<M>(y, -lj, x(j));
    }
}

/// Solve `m·x = b` in place with the factors from [`lu_factor`] (O(n²)).
pub(crate) fn lu_solve(m: &[f64], pivots: &[usize], b: &mut [f64], n: usize) {
    for (k, &p) in pivots.iter().enumerate() {
        b.swap(k, p);
    }
    for r in 0..n {
        let s = dot::<Separate>(&m[r * n..r * n + r], &b[..r]);
        b[r] -= s;
    }
    for r in (0..n).rev() {
        let s = dot::<Separate>(&m[r * n + r + 1..(r + 1) * n], &b[r + 1..]);
        b[r] = (b[r] - s) / m[r * n + r];
    }
}

/// `y += s·x` along a row.
#[inline(always)]
fn axpy<M: MulAdd>(y: &mut [f64], s: f64, x: &[f64]) {
    for (y, &x) in y.iter_mut().zip(x) {
        *y = M::mul_add(s, x, *y);
    }
}

/// `x·y` along a row (four partial sums, so it vectorises).
#[inline(always)]
fn dot<M: MulAdd>(x: &[f64], y: &[f64]) -> f64 {
    let mut acc = [0.0; 4];
    let (xc, yc) = (x.chunks_exact(4), y.chunks_exact(4));
    let (xr, yr) = (xc.remainder(), yc.remainder());
    for (x, y) in xc.zip(yc) {
        for k in 0..4 {
            acc[k] = M::mul_add(x[k], y[k], acc[k]);
        }
    }
    let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    for (x, y) in xr.iter().zip(yr) {
        s = M::mul_add(*x, *y, s);
    }
    s
}

#[inline(always)]
fn spd_inverse_with<M: MulAdd>(m: &[f64], n: usize) -> Result<Vec<f64>, (usize, f64)> {
    // Uᵀ·U = M with U upper triangular (right-looking: each step updates the rows
    // below along their contiguous tails). M is symmetric, so its upper half is read.
    let mut u = m.to_vec();
    for k in 0..n {
        let d = u[k * n + k];
        if !(d > 0.0 && d.is_finite()) {
            return Err((k, d));
        }
        let d = d.sqrt();
        let (done, rest) = u.split_at_mut((k + 1) * n);
        let row_k = &mut done[k * n..];
        row_k[k] = d;
        let inv = 1.0 / d;
        row_k[k + 1..].iter_mut().for_each(|x| *x *= inv);
        for i in k + 1..n {
            let uki = row_k[i];
            if uki != 0.0 {
                let row_i = &mut rest[(i - k - 1) * n..(i - k) * n];
                axpy::<M>(&mut row_i[i..], -uki, &row_k[i..]);
            }
        }
    }
    // V = U⁻¹ (upper), from the last row up: V_i = (e_i − Σ_{k>i} U_ik·V_k) / U_ii.
    let mut v = vec![0.0; n * n];
    for i in (0..n).rev() {
        let (head, done) = v.split_at_mut((i + 1) * n);
        let row = &mut head[i * n..];
        for k in i + 1..n {
            let uik = u[i * n + k];
            if uik != 0.0 {
                axpy::<M>(&mut row[k..], -uik, &done[(k - i - 1) * n + k..(k - i) * n]);
            }
        }
        row[i] = 1.0;
        let d = 1.0 / u[i * n + i];
        row[i..].iter_mut().for_each(|x| *x *= d);
    }
    // M⁻¹ = V·Vᵀ: entry (r, c) is row r of V dotted with row c, over k ≥ max(r, c).
    let mut inv = vec![0.0; n * n];
    for r in 0..n {
        for c in r..n {
            let x = dot::<M>(&v[r * n + c..(r + 1) * n], &v[c * n + c..(c + 1) * n]);
            inv[r * n + c] = x;
            inv[c * n + r] = x;
        }
    }
    Ok(inv)
}

/// Rows of the output a block of the product computes at once, and columns (two
/// 256-bit registers): 4 × 8 accumulators stay in registers across the whole `k`
/// loop, so each step loads two vectors of `B` for eight fused multiply-adds.
const ROWS: usize = 4;
const COLS: usize = 8;

#[inline(always)]
fn neg_products_with<M: MulAdd>(a: &[f64], b: &[f64], c: &[f64], n: usize) -> (Vec<f64>, Vec<f64>) {
    let (mut ab, mut ac) = (vec![0.0; n * n], vec![0.0; n * n]);
    neg_product_into::<M>(a, b, n, &mut ab);
    neg_product_into::<M>(a, c, n, &mut ac);
    (ab, ac)
}

/// `out = −A·B`, by blocks of [`ROWS`] × [`COLS`], then the edges row by row.
#[inline(always)]
fn neg_product_into<M: MulAdd>(a: &[f64], b: &[f64], n: usize, out: &mut [f64]) {
    let (full_rows, full_cols) = (n - n % ROWS, n - n % COLS);
    for i in (0..full_rows).step_by(ROWS) {
        for j in (0..full_cols).step_by(COLS) {
            let mut acc = [[0.0; COLS]; ROWS];
            for k in 0..n {
                let bk: &[f64; COLS] = b[k * n + j..k * n + j + COLS].try_into().unwrap();
                for (r, acc) in acc.iter_mut().enumerate() {
                    let aik = -a[(i + r) * n + k];
                    for (x, &y) in acc.iter_mut().zip(bk) {
                        *x = M::mul_add(aik, y, *x);
                    }
                }
            }
            for (r, acc) in acc.iter().enumerate() {
                out[(i + r) * n + j..(i + r) * n + j + COLS].copy_from_slice(acc);
            }
        }
    }
    // The last columns of the blocked rows, then the last rows whole.
    for i in 0..n {
        let from = if i < full_rows { full_cols } else { 0 };
        if from == n {
            continue;
        }
        let row = &mut out[i * n + from..(i + 1) * n];
        for (k, &aik) in a[i * n..(i + 1) * n].iter().enumerate() {
            axpy::<M>(row, -aik, &b[k * n + from..(k + 1) * n]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Uniform numbers in [−½, ½) from a 64-bit LCG seeded with `seed`.
    fn uniform(mut seed: u64) -> impl FnMut() -> f64 {
        move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        }
    }

    #[test]
    fn inverse_times_matrix_is_identity() {
        let fused = crate::simd::Simd::detected() >= crate::simd::Simd::Scalar;
        if !fused {
            println!("skipped: the AVX2 + FMA build (this CPU lacks them); baseline only");
        }
        // Sizes inside one block of the product, at its edges and across them (4 × 8).
        for n in [1, 3, 4, 7, 8, 9, 13, 32, 37] {
            // A random SPD matrix: B·Bᵀ + n·1.
            let mut rand = uniform(12345 + n as u64);
            let b: Vec<f64> = (0..n * n).map(|_| rand()).collect();
            let mut m = vec![0.0; n * n];
            for r in 0..n {
                for c in 0..n {
                    m[r * n + c] = (0..n).map(|k| b[r * n + k] * b[c * n + k]).sum::<f64>()
                        + if r == c { n as f64 } else { 0.0 };
                }
            }
            for path in [false, true].into_iter().filter(|&p| !p || fused) {
                let inv = spd_inverse(&m, n, path).unwrap();
                let (prod, _) = neg_products(&inv, &m, &m, n, path);
                for r in 0..n {
                    for c in 0..n {
                        let (x, y) = (inv[r * n + c], inv[c * n + r]);
                        assert_eq!(x.to_bits(), y.to_bits(), "n {n}: ({r}, {c}) {x:e} {y:e}");
                        let want = if r == c { -1.0 } else { 0.0 };
                        // Cholesky is backward stable: |M⁻¹·M − 1| ≲ c·n·cond(M)·ε. The
                        // eigenvalues of B·Bᵀ + n·1 lie in [n, n + n²/4] for entries
                        // within ±½, so cond(M) ≤ 1 + n/4; c = 4 covers the inverse and
                        // the product (the bound is 3.4e-13 at n = 37).
                        let bound = 4.0 * n as f64 * (1.0 + n as f64 / 4.0) * f64::EPSILON;
                        let err = (prod[r * n + c] - want).abs();
                        assert!(
                            err < bound,
                            "n {n}, fused {path}: ({r}, {c}) off by {err:e}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn a_matrix_that_is_not_positive_definite_names_its_pivot() {
        let m = [1.0, 2.0, 2.0, 1.0]; // eigenvalues 3, −1
        assert_eq!(spd_inverse(&m, 2, false).unwrap_err().0, 1);
    }

    /// The unblocked right-looking LU, row by row below each pivot.
    fn lu_unblocked<M: MulAdd>(m: &mut [f64], pivots: &mut [usize], n: usize) {
        for k in 0..n {
            let p = (k..n)
                .max_by(|&a, &b| m[a * n + k].abs().total_cmp(&m[b * n + k].abs()))
                .unwrap_or(k);
            pivots[k] = p;
            for c in 0..n {
                m.swap(k * n + c, p * n + c);
            }
            let d = m[k * n + k];
            let (top, bottom) = m.split_at_mut((k + 1) * n);
            let pivot_row = &top[k * n + k + 1..(k + 1) * n];
            for row in bottom.chunks_exact_mut(n) {
                let f = row[k] / d;
                row[k] = f;
                axpy::<M>(&mut row[k + 1..], -f, pivot_row);
            }
        }
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn lu_unblocked_fma(m: &mut [f64], pivots: &mut [usize], n: usize) {
        lu_unblocked::<Fused>(m, pivots, n)
    }

    #[test]
    fn blocked_lu_gives_the_unblocked_factors_to_the_bit() {
        // Sizes below, at and across panel edges (one panel, a partial last panel,
        // several): the same multiply-adds in the same order give the same bits.
        let mut rand = uniform(4242);
        let fused = crate::simd::Simd::detected() >= crate::simd::Simd::Scalar;
        if !fused {
            println!("skipped: the AVX2 + FMA build (this CPU lacks them); baseline only");
        }
        for n in [1, 5, PANEL, PANEL + 1, 2 * PANEL + 7, 150] {
            let a: Vec<f64> = (0..n * n).map(|_| rand()).collect();
            for path in [false, true].into_iter().filter(|&p| !p || fused) {
                let (mut want, mut want_p) = (a.clone(), vec![0; n]);
                if path {
                    #[cfg(target_arch = "x86_64")]
                    // SAFETY: `fused` is set only where the CPU has AVX2 and FMA.
                    unsafe {
                        lu_unblocked_fma(&mut want, &mut want_p, n)
                    };
                } else {
                    lu_unblocked::<Separate>(&mut want, &mut want_p, n);
                }
                let (mut got, mut got_p) = (a.clone(), vec![0; n]);
                lu_factor(&mut got, &mut got_p, n, path);
                assert_eq!(got_p, want_p, "n = {n}, fused {path}: pivots");
                let same = got
                    .iter()
                    .zip(&want)
                    .all(|(g, w)| g.to_bits() == w.to_bits());
                assert!(same, "n = {n}, fused {path}: factors differ");
            }
        }
    }

    #[test]
    fn lu_solves_a_general_system_that_needs_pivoting() {
        // A random non-symmetric 9×9 matrix with a zero in the first pivot position,
        // so the factorisation must swap rows; x known, b = A·x.
        let n = 9;
        let mut rand = uniform(777);
        let mut a: Vec<f64> = (0..n * n).map(|_| rand()).collect();
        a[0] = 0.0;
        let x: Vec<f64> = (0..n).map(|i| i as f64 - 3.5).collect();
        let b: Vec<f64> = (0..n)
            .map(|r| (0..n).map(|c| a[r * n + c] * x[c]).sum())
            .collect();
        let fused = crate::simd::Simd::detected() >= crate::simd::Simd::Scalar;
        if !fused {
            println!("skipped: the AVX2 + FMA build (this CPU lacks them); baseline only");
        }
        for path in [false, true].into_iter().filter(|&p| !p || fused) {
            let (mut lu, mut pivots, mut got) = (a.clone(), vec![0; n], b.clone());
            lu_factor(&mut lu, &mut pivots, n, path);
            assert_ne!(pivots[0], 0, "the zero pivot was swapped away");
            lu_solve(&lu, &pivots, &mut got, n);
            for (g, w) in got.iter().zip(&x) {
                // A random 9×9 has cond ~1e2: 1e-12 leaves a margin over its rounding.
                assert!((g - w).abs() < 1e-12, "fused {path}: {g} vs {w}");
            }
        }
    }
}
