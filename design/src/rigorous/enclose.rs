//! Enclosures on one box: the value, gradient and Hessian a box evaluation provides
//! ([`BoxScalar`]), the Jacobian refined by the mean value theorem, and the centered forms
//! of the rows of T q.

use crate::interval::{mul_bounds, spectral_up, Dual, IScalar, Interval, Jet2};
use nalgebra::DMatrix;

pub(super) fn fin(v: f64) -> f64 {
    if v.is_nan() {
        f64::INFINITY
    } else {
        v
    }
}

/// What a box evaluation provides: value, gradient and (second order) Hessian enclosures.
pub(super) trait BoxScalar: IScalar {
    fn var(v: Interval, k: usize) -> Self;
    fn grad(&self, k: usize) -> Interval;
    fn hess(&self, i: usize, j: usize) -> Option<Interval>;
}

impl<const N: usize> BoxScalar for Dual<N> {
    fn var(v: Interval, k: usize) -> Self {
        Dual::var(v, k)
    }
    fn grad(&self, k: usize) -> Interval {
        self.g[k]
    }
    fn hess(&self, _: usize, _: usize) -> Option<Interval> {
        None
    }
}

impl<const N: usize> BoxScalar for Jet2<N> {
    fn var(v: Interval, k: usize) -> Self {
        Jet2::var(v, k)
    }
    fn grad(&self, k: usize) -> Interval {
        self.g[k]
    }
    fn hess(&self, i: usize, j: usize) -> Option<Interval> {
        Some(Jet2::hess(self, i, j))
    }
}

/// J(B), intersected with J(c) + H(B) (B - c) when the Hessian is known (mean value on
/// the gradient), rows x d into `out`.
pub(super) fn refine_jac<const N: usize, B: BoxScalar>(
    qc: &[Dual<N>],
    qb: &[B],
    r: &[f64],
    out: &mut Vec<Interval>,
) {
    out.clear();
    let d = r.len();
    for (pc, pb) in qc.iter().zip(qb) {
        for j in 0..d {
            let natural = pb.grad(j);
            let mut second = pc.g[j];
            let mut ok = true;
            for (i, ri) in r.iter().enumerate() {
                if *ri > 0.0 {
                    match pb.hess(j, i) {
                        Some(h) => {
                            let m = h.mag();
                            second = second.add(&Interval::new(-m, m).scale(*ri));
                        }
                        None => {
                            ok = false;
                            break;
                        }
                    }
                }
            }
            out.push(if ok {
                natural.intersect(&second)
            } else {
                natural
            });
        }
    }
}

/// Enclosures of the rows of T q (or q) on the box: the natural one, the centered form
/// q(c) + J(B) (B - c), and with the Hessian the second-order form q(c) + J(c) (B - c) +
/// (B - c)' H(B) (B - c) / 2, intersected; their magnitudes into `out`.
#[allow(clippy::too_many_arguments)]
pub(super) fn centered<const N: usize, B: BoxScalar>(
    qc: &[Dual<N>],
    qb: &[B],
    jac: &[Interval],
    t: Option<&DMatrix<f64>>,
    r: &[f64],
    rows: std::ops::Range<usize>,
    out: &mut Vec<f64>,
) {
    out.clear();
    let n = qc.len();
    let d = r.len();
    let second_order = qb.first().is_some_and(|q| q.hess(0, 0).is_some());
    for k in rows {
        let tk = |j: usize| match t {
            Some(t) => t[(k, j)],
            None => {
                if j == k {
                    1.0
                } else {
                    0.0
                }
            }
        };
        let (mut vc, mut vb) = (Interval::ZERO, Interval::ZERO);
        let mut first = Interval::ZERO;
        let mut lin = Interval::ZERO;
        for j in 0..n {
            let c = tk(j);
            if c == 0.0 {
                continue;
            }
            vc = vc.add(&qc[j].v.scale(c));
            vb = vb.add(&qb[j].value().scale(c));
        }
        for i in 0..d {
            if r[i] == 0.0 {
                continue;
            }
            let (mut gb, mut gc) = (Interval::ZERO, Interval::ZERO);
            for j in 0..n {
                let c = tk(j);
                if c != 0.0 {
                    gb = gb.add(&jac[j * d + i].scale(c));
                    gc = gc.add(&qc[j].g[i].scale(c));
                }
            }
            let ri = Interval::new(-r[i], r[i]);
            first = first.add(&ri.mul(&Interval::point(gb.mag())));
            lin = lin.add(&ri.mul(&Interval::point(gc.mag())));
        }
        let mut enc = vc.add(&first).intersect(&vb);
        if second_order {
            let mut quad = Interval::ZERO;
            for i in 0..d {
                if r[i] == 0.0 {
                    continue;
                }
                for l in i..d {
                    if r[l] == 0.0 {
                        continue;
                    }
                    let mut h = Interval::ZERO;
                    for j in 0..n {
                        let c = tk(j);
                        if c != 0.0 {
                            h = h.add(&qb[j].hess(i, l).unwrap_or(Interval::ENTIRE).scale(c));
                        }
                    }
                    // d_i^2 in [0, r_i^2]; 2 d_i d_l in [-2 r_i r_l, 2 r_i r_l].
                    let span = if i == l {
                        Interval::new(0.0, mul_bounds(r[i], r[i]).1)
                    } else {
                        let m = mul_bounds(r[i], r[l]).1;
                        Interval::new(-m, m).scale(2.0)
                    };
                    quad = quad.add(&h.mul(&span));
                }
            }
            let so = vc.add(&lin).add(&quad.scale(0.5));
            enc = enc.intersect(&so);
        }
        out.push(enc.mag());
    }
}

/// Upper bound of ||J[:, 0..nx]|| for a refined Jacobian (rows x d).
pub(super) fn jac_norm(
    jac: &[Interval],
    rows: usize,
    d: usize,
    nx: usize,
    mag: &mut Vec<f64>,
) -> f64 {
    mag.clear();
    for k in 0..rows {
        for j in 0..nx {
            mag.push(jac[k * d + j].mag());
        }
    }
    fin(spectral_up(mag, rows, nx))
}
