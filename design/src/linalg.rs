//! Dense helpers on nalgebra: norms, eigenvalue extremes, null spaces, Lyapunov equations.

use nalgebra::{DMatrix, DMatrixView, SymmetricEigen};

/// Spectral norm (largest singular value); 0 for an empty matrix.
pub fn norm2(m: &DMatrix<f64>) -> f64 {
    if m.is_empty() {
        return 0.0;
    }
    m.singular_values().max()
}

/// [`norm2`] of a view, without copying it first.
pub fn norm2_view(m: DMatrixView<f64>) -> f64 {
    if m.is_empty() {
        return 0.0;
    }
    m.singular_values().max()
}

/// Smallest and largest eigenvalue of the symmetric part of `m`; (inf, -inf) if empty.
pub fn sym_eig_range(m: &DMatrix<f64>) -> (f64, f64) {
    if m.is_empty() {
        return (f64::INFINITY, f64::NEG_INFINITY);
    }
    let s = (m + m.transpose()) * 0.5;
    let e = SymmetricEigen::new(s).eigenvalues;
    (e.min(), e.max())
}

/// Largest real part of the eigenvalues of a square `m` (-inf if empty).
pub fn max_real_eig(m: &DMatrix<f64>) -> f64 {
    if m.is_empty() {
        return f64::NEG_INFINITY;
    }
    m.complex_eigenvalues()
        .iter()
        .map(|c| c.re)
        .fold(f64::NEG_INFINITY, f64::max)
}

/// Rank tolerance relative to the matrix scale.
pub fn rank_tol(m: &DMatrix<f64>) -> f64 {
    1e-10 * m.amax().max(1.0) * (m.nrows().max(m.ncols()).max(1) as f64)
}

/// Rank by singular values.
pub fn rank(m: &DMatrix<f64>) -> usize {
    if m.is_empty() {
        return 0;
    }
    let tol = rank_tol(m);
    m.singular_values().iter().filter(|s| **s > tol).count()
}

/// Orthonormal basis of the left null space of `r` (n x m): rows `l` with `l r = 0`, as the
/// rows of the returned (n - rank r) x n matrix. Uses the eigenvectors of `r r'`, which also
/// covers `m = 0` (every row vector is in the left null space).
pub fn left_null(r: &DMatrix<f64>) -> DMatrix<f64> {
    let n = r.nrows();
    if r.ncols() == 0 {
        return DMatrix::identity(n, n);
    }
    let tol = rank_tol(r);
    let eig = SymmetricEigen::new(r * r.transpose());
    let cols: Vec<usize> = (0..n)
        .filter(|&k| eig.eigenvalues[k].max(0.0).sqrt() <= tol)
        .collect();
    let mut out = DMatrix::zeros(cols.len(), n);
    for (i, &k) in cols.iter().enumerate() {
        out.row_mut(i)
            .copy_from(&eig.eigenvectors.column(k).transpose());
    }
    out
}

/// Solve the Lyapunov equation `a' p + p a = -q` (Kronecker form; small sizes only).
pub fn lyapunov(a: &DMatrix<f64>, q: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let n = a.nrows();
    let i = DMatrix::<f64>::identity(n, n);
    // vec(a' p + p a) = (I (x) a' + a' (x) I) vec(p), column-major vec.
    let k = i.kronecker(&a.transpose()) + a.transpose().kronecker(&i);
    let rhs = DMatrix::from_column_slice(n * n, 1, (-q).as_slice());
    let v = k.lu().solve(&rhs)?;
    let p = DMatrix::from_column_slice(n, n, v.as_slice());
    Some((&p + p.transpose()) * 0.5)
}

/// A matrix from rows (tests and examples): `mat(&[&[1.0, 2.0], &[3.0, 4.0]])`.
pub fn mat(rows: &[&[f64]]) -> DMatrix<f64> {
    let nc = rows.first().map_or(0, |r| r.len());
    assert!(rows.iter().all(|r| r.len() == nc), "mat: ragged rows");
    DMatrix::from_fn(rows.len(), nc, |r, c| rows[r][c])
}

/// Compact one-line form `[a b; c d]` for messages.
pub fn fmt_rows(m: &DMatrix<f64>) -> String {
    let rows: Vec<String> = (0..m.nrows())
        .map(|r| {
            m.row(r)
                .iter()
                .map(|v| format!("{v:.6}"))
                .collect::<Vec<_>>()
                .join(" ")
        })
        .collect();
    format!("[{}]", rows.join("; "))
}

/// A matrix as rows (design.json's format).
pub fn to_rows(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|r| m.row(r).iter().copied().collect())
        .collect()
}

/// Reduced row echelon form (columns in order, largest pivot per column): the canonical basis
/// of the row space of `m` (rank x ncols), pivots 1. Makes T of (10) reproducible: any basis
/// of the same row space gives the same result.
pub fn row_echelon(m: &DMatrix<f64>) -> DMatrix<f64> {
    let mut a = m.clone();
    let (nr, nc) = a.shape();
    let tol = rank_tol(m);
    let mut r0 = 0;
    for c in 0..nc {
        if r0 == nr {
            break;
        }
        let (pr, pv) = (r0..nr)
            .map(|r| (r, a[(r, c)].abs()))
            .fold((r0, -1.0), |b, x| if x.1 > b.1 { x } else { b });
        if pv <= tol {
            continue;
        }
        a.swap_rows(r0, pr);
        let row = a.row(r0) / a[(r0, c)];
        a.row_mut(r0).copy_from(&row);
        for r in (0..nr).filter(|r| *r != r0) {
            let f = a[(r, c)];
            if f != 0.0 {
                let new = a.row(r) - &row * f;
                a.row_mut(r).copy_from(&new);
            }
        }
        r0 += 1;
    }
    a.rows(0, r0).into_owned()
}

/// Gram-Schmidt on the rows of `m` (full row rank), in order: the rows of the result are
/// orthonormal and span the row space of `m`.
pub fn orthonormal_rows(m: &DMatrix<f64>) -> DMatrix<f64> {
    let mut q = m.clone();
    for r in 0..q.nrows() {
        let mut v = q.row(r).into_owned();
        for p in 0..r {
            let qp = q.row(p).into_owned();
            let c = v.dot(&qp);
            v -= qp * c;
        }
        let n = v.norm();
        q.row_mut(r).copy_from(&(v / n));
    }
    q
}

/// Symmetric square root of a symmetric positive semidefinite matrix.
pub fn sym_sqrt(m: &DMatrix<f64>) -> DMatrix<f64> {
    let s = (m + m.transpose()) * 0.5;
    let e = s.symmetric_eigen();
    let d = DMatrix::from_diagonal(&e.eigenvalues.map(|l| l.max(0.0).sqrt()));
    let r = &e.eigenvectors * d * e.eigenvectors.transpose();
    (&r + r.transpose()) * 0.5
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn left_null_annihilates() {
        let r = mat(&[&[1.0], &[2.0], &[0.0]]);
        let l = left_null(&r);
        assert_eq!(l.nrows(), 2);
        assert!((&l * &r).amax() < 1e-12);
        assert_eq!(rank(&l), 2);
    }

    #[test]
    fn lyapunov_solves() {
        let a = mat(&[&[-1.0, 2.0], &[0.0, -3.0]]);
        let q = DMatrix::identity(2, 2);
        let p = lyapunov(&a, &q).unwrap();
        let res = a.transpose() * &p + &p * &a + &q;
        assert!(res.amax() < 1e-12, "{res}");
        assert!(sym_eig_range(&p).0 > 0.0);
    }

    #[test]
    fn echelon_is_canonical() {
        // Two bases of the same row space give the same echelon form.
        let a = mat(&[&[1.0, 2.0, 3.0], &[0.0, 1.0, 1.0]]);
        let b = mat(&[&[2.0, 5.0, 7.0], &[-1.0, -1.0, -2.0]]);
        let (ea, eb) = (row_echelon(&a), row_echelon(&b));
        assert_eq!(ea.nrows(), 2);
        assert!((ea - eb).amax() < 1e-12);
    }

    #[test]
    fn hurwitz_test() {
        assert!(max_real_eig(&mat(&[&[0.0, 1.0], &[-2.0, -3.0]])) < 0.0);
        assert!((max_real_eig(&mat(&[&[0.0, 1.0], &[-1.0, 0.0]]))).abs() < 1e-12);
    }
}
