//! Dense `n × n` linear algebra for the derivatives: the inverse of a symmetric
//! positive-definite `M` by Cholesky, and `−M⁻¹·A`. Row-major `Vec<f64>`.
//!
//! O(n³): a chain's `M⁻¹` is dense, so is the product. The loops run along rows
//! (`i`, `k`, then `j` contiguous), which LLVM vectorises.

/// `M⁻¹` of a symmetric positive-definite `m` (row-major `n × n`), or the index and
/// value of the first pivot that is not positive.
pub(super) fn spd_inverse(m: &[f64], n: usize) -> Result<Vec<f64>, (usize, f64)> {
    // L·Lᵀ = M, L in the lower triangle.
    let mut l = m.to_vec();
    for j in 0..n {
        let (done, rest) = l.split_at_mut(j * n);
        let row_j = &mut rest[..n];
        for k in 0..j {
            let row_k = &done[k * n..k * n + k];
            let s: f64 = row_j[..k].iter().zip(row_k).map(|(a, b)| a * b).sum();
            row_j[k] = (row_j[k] - s) / done[k * n + k];
        }
        let d = row_j[j] - row_j[..j].iter().map(|x| x * x).sum::<f64>();
        if !(d > 0.0) || !d.is_finite() {
            return Err((j, d));
        }
        row_j[j] = d.sqrt();
    }
    // W = L⁻¹ (lower), row by row of forward substitution on the identity.
    let mut w = vec![0.0; n * n];
    for i in 0..n {
        let d = 1.0 / l[i * n + i];
        let (done, rest) = w.split_at_mut(i * n);
        let row = &mut rest[..n];
        for k in 0..i {
            let lik = l[i * n + k];
            if lik != 0.0 {
                for (x, y) in row[..=k].iter_mut().zip(&done[k * n..k * n + k + 1]) {
                    *x -= lik * y;
                }
            }
        }
        row[i] = 1.0;
        row[..=i].iter_mut().for_each(|x| *x *= d);
    }
    // M⁻¹ = Wᵀ·W: entry (r, c) = Σ_k W[k][r]·W[k][c], k ≥ max(r, c).
    let mut inv = vec![0.0; n * n];
    for k in 0..n {
        let wk = &w[k * n..k * n + k + 1];
        for (r, &wr) in wk.iter().enumerate() {
            if wr != 0.0 {
                let row = &mut inv[r * n..r * n + k + 1];
                for (x, &wc) in row.iter_mut().zip(wk) {
                    *x += wr * wc;
                }
            }
        }
    }
    Ok(inv)
}

/// `−A·B` of two row-major `n × n` matrices.
pub(super) fn neg_product(a: &[f64], b: &[f64], n: usize) -> Vec<f64> {
    let mut out = vec![0.0; n * n];
    for (i, row) in out.chunks_exact_mut(n).enumerate() {
        for (k, &aik) in a[i * n..(i + 1) * n].iter().enumerate() {
            if aik != 0.0 {
                for (x, &bkj) in row.iter_mut().zip(&b[k * n..(k + 1) * n]) {
                    *x -= aik * bkj;
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inverse_times_matrix_is_identity() {
        // A random SPD matrix: B·Bᵀ + n·1.
        let n = 7;
        let mut seed = 12345u64;
        let mut rand = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let b: Vec<f64> = (0..n * n).map(|_| rand()).collect();
        let mut m = vec![0.0; n * n];
        for r in 0..n {
            for c in 0..n {
                m[r * n + c] = (0..n).map(|k| b[r * n + k] * b[c * n + k]).sum::<f64>()
                    + if r == c { n as f64 } else { 0.0 };
            }
        }
        let inv = spd_inverse(&m, n).unwrap();
        let prod = neg_product(&inv, &m, n);
        for r in 0..n {
            for c in 0..n {
                let want = if r == c { -1.0 } else { 0.0 };
                // cond(M) ≤ ~3 here: a few ulps of rounding per entry.
                assert!((prod[r * n + c] - want).abs() < 1e-14, "({r}, {c})");
            }
        }
    }

    #[test]
    fn a_matrix_that_is_not_positive_definite_names_its_pivot() {
        let m = [1.0, 2.0, 2.0, 1.0]; // eigenvalues 3, −1
        assert_eq!(spd_inverse(&m, 2).unwrap_err().0, 1);
    }
}
