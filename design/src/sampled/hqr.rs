//! The spectral radius of a real square matrix from its eigenvalues only, in place and without
//! allocation: reduction to upper Hessenberg form by Gaussian elimination with partial pivoting
//! (EISPACK `elmhes`), then the Francis double-shift QR iteration on the active block (EISPACK
//! `hqr`, exceptional shifts at 10 and 20 iterations). About a third of the work of a Schur
//! decomposition with its orthogonal factor, which the h_max scan does not need; the scan falls
//! back to that decomposition where this radius is near 1 (`sampled.rs`).

/// Largest modulus of the eigenvalues of the n x n column-major matrix `a` (destroyed). None if
/// an eigenvalue did not converge in 30 iterations or a value is not finite.
pub(super) fn radius_in_place(a: &mut [f64], n: usize) -> Option<f64> {
    debug_assert_eq!(a.len(), n * n);
    if n == 0 {
        return Some(0.0);
    }
    if !a.iter().all(|v| v.is_finite()) {
        return None;
    }
    hessenberg(a, n);
    let r = eigen_moduli(a, n)?;
    r.is_finite().then_some(r)
}

/// Column-major index of the 1-based (i, j), as in EISPACK.
#[inline]
fn ix(n: usize, i: usize, j: usize) -> usize {
    (i - 1) + (j - 1) * n
}

/// `elmhes`: similarity transforms to upper Hessenberg form; the entries below the subdiagonal
/// are set to zero afterwards (elmhes leaves its multipliers there).
fn hessenberg(a: &mut [f64], n: usize) {
    for m in 2..n {
        let (mut x, mut i) = (0.0f64, m);
        for j in m..=n {
            if a[ix(n, j, m - 1)].abs() > x.abs() {
                x = a[ix(n, j, m - 1)];
                i = j;
            }
        }
        if i != m {
            for j in (m - 1)..=n {
                a.swap(ix(n, i, j), ix(n, m, j));
            }
            for j in 1..=n {
                a.swap(ix(n, j, i), ix(n, j, m));
            }
        }
        if x != 0.0 {
            for i in (m + 1)..=n {
                let mut y = a[ix(n, i, m - 1)];
                if y != 0.0 {
                    y /= x;
                    a[ix(n, i, m - 1)] = y;
                    for j in m..=n {
                        a[ix(n, i, j)] -= y * a[ix(n, m, j)];
                    }
                    for j in 1..=n {
                        a[ix(n, j, m)] += y * a[ix(n, j, i)];
                    }
                }
            }
        }
    }
    for j in 1..=n {
        for i in (j + 2)..=n {
            a[ix(n, i, j)] = 0.0;
        }
    }
}

/// `hqr` on the upper Hessenberg `a`: the largest eigenvalue modulus.
// one algorithm: EISPACK's hqr (deflation test, the double-shift sweep, the 1x1 and 2x2
// deflations) reads as one loop; split, its shared state (nn, l, t, x, y, w) would be passed
// around.
fn eigen_moduli(a: &mut [f64], n: usize) -> Option<f64> {
    let mut anorm = 0.0;
    for i in 1..=n {
        for j in i.saturating_sub(1).max(1)..=n {
            anorm += a[ix(n, i, j)].abs();
        }
    }
    let mut rho = 0.0f64;
    let mut nn = n;
    let mut t = 0.0;
    while nn >= 1 {
        let mut its = 0;
        loop {
            // The active block starts at l: the last negligible subdiagonal entry.
            let mut l = 1;
            for ll in (2..=nn).rev() {
                let mut s = a[ix(n, ll - 1, ll - 1)].abs() + a[ix(n, ll, ll)].abs();
                if s == 0.0 {
                    s = anorm;
                }
                if a[ix(n, ll, ll - 1)].abs() + s == s {
                    a[ix(n, ll, ll - 1)] = 0.0;
                    l = ll;
                    break;
                }
            }
            let mut x = a[ix(n, nn, nn)];
            if l == nn {
                rho = rho.max((x + t).abs());
                nn -= 1;
                break;
            }
            let mut y = a[ix(n, nn - 1, nn - 1)];
            let mut w = a[ix(n, nn, nn - 1)] * a[ix(n, nn - 1, nn)];
            if l == nn - 1 {
                let p = 0.5 * (y - x);
                let q = p * p + w;
                let z = q.abs().sqrt();
                x += t;
                if q >= 0.0 {
                    let z = p + z.copysign(p);
                    let hi = x + z;
                    let lo = if z != 0.0 { x - w / z } else { hi };
                    rho = rho.max(hi.abs()).max(lo.abs());
                } else {
                    rho = rho.max((x + p).hypot(z));
                }
                nn -= 2;
                break;
            }
            if its == 30 {
                return None;
            }
            if its == 10 || its == 20 {
                t += x;
                for i in 1..=nn {
                    a[ix(n, i, i)] -= x;
                }
                let s = a[ix(n, nn, nn - 1)].abs() + a[ix(n, nn - 1, nn - 2)].abs();
                x = 0.75 * s;
                y = x;
                w = -0.4375 * s * s;
            }
            its += 1;
            // Where the double shift starts: two consecutive small subdiagonal entries.
            let (mut m, mut p, mut q, mut r);
            m = nn - 2;
            loop {
                let z = a[ix(n, m, m)];
                let rr = x - z;
                let ss = y - z;
                p = (rr * ss - w) / a[ix(n, m + 1, m)] + a[ix(n, m, m + 1)];
                q = a[ix(n, m + 1, m + 1)] - z - rr - ss;
                r = a[ix(n, m + 2, m + 1)];
                let s = p.abs() + q.abs() + r.abs();
                p /= s;
                q /= s;
                r /= s;
                if m == l {
                    break;
                }
                let u = a[ix(n, m, m - 1)].abs() * (q.abs() + r.abs());
                let v = p.abs()
                    * (a[ix(n, m - 1, m - 1)].abs() + z.abs() + a[ix(n, m + 1, m + 1)].abs());
                if u + v == v {
                    break;
                }
                m -= 1;
            }
            for i in (m + 2)..=nn {
                a[ix(n, i, i - 2)] = 0.0;
                if i != m + 2 {
                    a[ix(n, i, i - 3)] = 0.0;
                }
            }
            sweep(a, n, (l, m, nn), (p, q, r));
        }
    }
    Some(rho)
}

/// The double-shift QR sweep of `hqr` over rows and columns m..nn (active block from l), with
/// the first Householder vector (p, q, r).
fn sweep(
    a: &mut [f64],
    n: usize,
    (l, m, nn): (usize, usize, usize),
    (mut p, mut q, mut r): (f64, f64, f64),
) {
    let mut x = 0.0;
    for k in m..nn {
        if k != m {
            p = a[ix(n, k, k - 1)];
            q = a[ix(n, k + 1, k - 1)];
            r = if k != nn - 1 {
                a[ix(n, k + 2, k - 1)]
            } else {
                0.0
            };
            x = p.abs() + q.abs() + r.abs();
            if x != 0.0 {
                p /= x;
                q /= x;
                r /= x;
            }
        }
        let s = (p * p + q * q + r * r).sqrt().copysign(p);
        if s == 0.0 {
            continue;
        }
        if k == m {
            if l != m {
                a[ix(n, k, k - 1)] = -a[ix(n, k, k - 1)];
            }
        } else {
            a[ix(n, k, k - 1)] = -s * x;
        }
        p += s;
        let (xx, yy, zz) = (p / s, q / s, r / s);
        q /= p;
        r /= p;
        for j in k..=nn {
            let mut pp = a[ix(n, k, j)] + q * a[ix(n, k + 1, j)];
            if k != nn - 1 {
                pp += r * a[ix(n, k + 2, j)];
                a[ix(n, k + 2, j)] -= pp * zz;
            }
            a[ix(n, k + 1, j)] -= pp * yy;
            a[ix(n, k, j)] -= pp * xx;
        }
        let mmin = nn.min(k + 3);
        for i in l..=mmin {
            let mut pp = xx * a[ix(n, i, k)] + yy * a[ix(n, i, k + 1)];
            if k != nn - 1 {
                pp += zz * a[ix(n, i, k + 2)];
                a[ix(n, i, k + 2)] -= pp * r;
            }
            a[ix(n, i, k + 1)] -= pp * q;
            a[ix(n, i, k)] -= pp;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::radius_in_place;
    use nalgebra::DMatrix;

    /// Against nalgebra's Schur decomposition on random matrices of sizes 1..=30, scaled so
    /// that the radius is near 1 (what the scan sees), and on matrices with repeated and
    /// complex eigenvalues.
    #[test]
    fn radius_agrees_with_the_schur_decomposition() {
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut next = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        let mut cases: Vec<DMatrix<f64>> = Vec::new();
        for n in 1..=30 {
            for _ in 0..4 {
                let m = DMatrix::from_fn(n, n, |_, _| next());
                let r = super::super::radius(&m);
                cases.push(m / r.max(1e-300));
                cases.push(DMatrix::identity(n, n) + DMatrix::from_fn(n, n, |_, _| 1e-5 * next()));
            }
        }
        // A rotation (complex pair), a Jordan block, a zero matrix, a permutation (a cycle).
        cases.push(DMatrix::from_row_slice(2, 2, &[0.6, -0.8, 0.8, 0.6]));
        cases.push(DMatrix::from_row_slice(
            3,
            3,
            &[0.9, 1.0, 0.0, 0.0, 0.9, 1.0, 0.0, 0.0, 0.9],
        ));
        cases.push(DMatrix::zeros(4, 4));
        cases.push(DMatrix::from_fn(5, 5, |i, j| {
            f64::from(u8::from((i + 1) % 5 == j))
        }));
        for m in &cases {
            let want = super::super::radius(m);
            let mut a = m.as_slice().to_vec();
            let got = radius_in_place(&mut a, m.nrows()).expect("converges");
            // A Jordan block of size 3 moves its eigenvalue by about eps^(1/3).
            assert!(
                (got - want).abs() <= 1e-5 * want.max(1.0),
                "{got} vs {want}: {m}"
            );
        }
        let mut nan = vec![f64::NAN, 0.0, 0.0, 1.0];
        assert_eq!(radius_in_place(&mut nan, 2), None);
    }
}
