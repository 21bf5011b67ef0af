//! Small dense helpers on row-major slices (n is a handful: plain loops beat any library here).

/// y = A x for A (rows x cols).
#[inline]
pub fn mat_vec(a: &[f64], rows: usize, cols: usize, x: &[f64], y: &mut [f64]) {
    for i in 0..rows {
        let row = &a[i * cols..(i + 1) * cols];
        y[i] = row.iter().zip(x).map(|(aij, xj)| aij * xj).sum();
    }
}

/// y += A x for A (rows x cols).
#[inline]
pub fn mat_vec_add(a: &[f64], rows: usize, cols: usize, x: &[f64], y: &mut [f64]) {
    for i in 0..rows {
        let row = &a[i * cols..(i + 1) * cols];
        y[i] += row.iter().zip(x).map(|(aij, xj)| aij * xj).sum::<f64>();
    }
}

#[inline]
pub fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// The plane rotation (m_i, m_j) <- (c m_i - s m_j, s m_i + c m_j): one column or row pair of
/// a Jacobi step.
#[inline]
fn rotate(m: &mut [f64], i: usize, j: usize, c: f64, s: f64) {
    let (mi, mj) = (m[i], m[j]);
    m[i] = c * mi - s * mj;
    m[j] = s * mi + c * mj;
}

/// Eigen-decomposition of the symmetric n x n matrix `a` (overwritten) by cyclic Jacobi
/// rotations: afterwards `a = V diag(w) V'` with `vecs` = V row-major (columns are eigenvectors).
/// Allocation-free; returns false if the off-diagonal did not vanish within the sweep limit.
pub fn sym_eigen(a: &mut [f64], n: usize, vecs: &mut [f64], w: &mut [f64]) -> bool {
    for i in 0..n {
        for j in 0..n {
            vecs[i * n + j] = if i == j { 1.0 } else { 0.0 };
        }
    }
    let scale: f64 = a.iter().map(|x| x * x).sum::<f64>().sqrt();
    let mut converged = false;
    for _sweep in 0..100 {
        let mut off = 0.0;
        for p in 0..n {
            for q in p + 1..n {
                off += a[p * n + q] * a[p * n + q];
            }
        }
        if off.sqrt() <= 1e-15 * scale || off == 0.0 {
            converged = true;
            break;
        }
        for p in 0..n {
            for q in p + 1..n {
                let apq = a[p * n + q];
                if apq == 0.0 {
                    continue;
                }
                // Rotation angle zeroing a[p][q] (Golub & Van Loan, sym.schur2).
                let theta = (a[q * n + q] - a[p * n + p]) / (2.0 * apq);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..n {
                    rotate(a, k * n + p, k * n + q, c, s);
                }
                for k in 0..n {
                    rotate(a, p * n + k, q * n + k, c, s);
                }
                for k in 0..n {
                    rotate(vecs, k * n + p, k * n + q, c, s);
                }
            }
        }
    }
    for i in 0..n {
        w[i] = a[i * n + i];
    }
    converged
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn jacobi_reconstructs_a_symmetric_matrix() {
        let a0 = [4.0, 1.0, -2.0, 1.0, 3.0, 0.5, -2.0, 0.5, 5.0];
        let mut a = a0;
        let (mut v, mut w) = ([0.0; 9], [0.0; 3]);
        assert!(sym_eigen(&mut a, 3, &mut v, &mut w));
        for i in 0..3 {
            for j in 0..3 {
                let r: f64 = (0..3).map(|k| v[i * 3 + k] * w[k] * v[j * 3 + k]).sum();
                assert!(
                    (r - a0[i * 3 + j]).abs() < 1e-13,
                    "({i},{j}): {r} vs {}",
                    a0[i * 3 + j]
                );
            }
        }
        // Trace and determinant are invariants.
        assert!((w.iter().sum::<f64>() - 12.0).abs() < 1e-13);
    }
}
