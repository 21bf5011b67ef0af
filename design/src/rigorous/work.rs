//! One evaluation of psi (3), xi, R xi and g = psi + R xi over a scalar (an interval, a
//! [`Dual`](crate::interval::Dual) or a [`Jet2`](crate::interval::Jet2)), with the runtime's
//! memberships.

use super::setup::{Bound, Setup};
use crate::interval::{IScalar, Interval};

/// Buffers of one evaluation (reused: nothing is allocated per box once they have grown).
pub(super) struct Work<S> {
    env: Vec<S>,
    vals: Vec<S>,
    stack: Vec<S>,
    m: Vec<S>,
    h: Vec<S>,
    pub(super) psi: Vec<S>,
    pub(super) xi: Vec<S>,
    pub(super) g: Vec<S>,
    pub(super) rxi: Vec<S>,
}

impl<S: IScalar> Work<S> {
    pub(super) fn new(st: &Setup) -> Self {
        let mut env = vec![S::constant(0.0); st.op + st.params.len()];
        for (k, p) in st.params.iter().enumerate() {
            env[st.op + k] = S::constant(*p);
        }
        Work {
            env,
            vals: Vec::with_capacity(16),
            stack: Vec::with_capacity(ts_model::expr::STACK_SIZE),
            m: vec![S::constant(0.0); st.s],
            h: vec![S::constant(0.0); st.s],
            psi: vec![S::constant(0.0); st.nx],
            xi: vec![S::constant(0.0); st.nxi],
            g: vec![S::constant(0.0); st.nx],
            rxi: vec![S::constant(0.0); st.nx],
        }
    }

    fn eval(&mut self, b: &Bound) -> S {
        self.vals.clear();
        for &k in &b.idx {
            self.vals.push(self.env[k]);
        }
        b.expr.eval_with(&self.vals, &mut self.stack)
    }

    /// psi, xi, R xi and g at `vars` = (x, u).
    pub(super) fn evaluate(&mut self, st: &Setup, vars: &[S]) {
        let (nx, nu) = (st.nx, st.nu);
        self.env[..nx + nu].copy_from_slice(vars);
        for r in 0..st.ny {
            let mut y = S::constant(0.0);
            for c in 0..nx {
                if st.c[(r, c)] != 0.0 {
                    y = y.add(&vars[c].scale(st.c[(r, c)]));
                }
            }
            self.env[st.oy + r] = y;
        }
        for k in 0..st.premise.len() {
            self.env[st.oz + k] = self.eval(&st.premise[k]);
        }
        for i in 0..st.s {
            self.m[i] = IScalar::clamp01(&self.eval(&st.member[i]));
        }
        self.normalise(st.s);
        for k in 0..nx {
            let mut lin = S::constant(0.0);
            for i in 0..st.s {
                let mut row = S::constant(0.0);
                for j in 0..nx {
                    if st.a[i][(k, j)] != 0.0 {
                        row = row.add(&vars[j].scale(st.a[i][(k, j)]));
                    }
                }
                for j in 0..nu {
                    if st.b[i][(k, j)] != 0.0 {
                        row = row.add(&vars[nx + j].scale(st.b[i][(k, j)]));
                    }
                }
                lin = lin.add(&self.h[i].mul(&row));
            }
            let f = self.eval(&st.f[k]);
            self.psi[k] = f.sub(&lin);
        }
        for j in 0..st.nxi {
            self.xi[j] = self.eval(&st.xi[j]);
        }
        for k in 0..nx {
            let mut rx = S::constant(0.0);
            for j in 0..st.nxi {
                if st.r[(k, j)] != 0.0 {
                    rx = rx.add(&self.xi[j].scale(st.r[(k, j)]));
                }
            }
            self.rxi[k] = rx;
            self.g[k] = self.psi[k].add(&rx);
        }
    }

    /// h_i = m_i / sum_j m_j, 1/s when the sum is 0 (the runtime's rule).
    fn normalise(&mut self, s: usize) {
        let mut sum = S::constant(0.0);
        for m in &self.m {
            sum = sum.add(m);
        }
        let sv = sum.value();
        if sv.is_nan() {
            for h in self.h.iter_mut() {
                *h = S::from_interval(Interval::NAN);
            }
        } else if sv.lo > 0.0 {
            for i in 0..s {
                let h = self.m[i].div(&sum);
                // m_i / (m_i + rest) is increasing in m_i, decreasing in the rest.
                let mi = self.m[i].value();
                let mut rest = Interval::ZERO;
                for (j, m) in self.m.iter().enumerate() {
                    if j != i {
                        rest = rest.add(&m.value());
                    }
                }
                let p = Interval::point;
                let lo = p(mi.lo).div(&p(mi.lo).add(&p(rest.hi))).lo;
                let hi = p(mi.hi).div(&p(mi.hi).add(&p(rest.lo))).hi;
                let tight = if lo <= hi && !lo.is_nan() && !hi.is_nan() {
                    Interval::new(lo.max(0.0), hi.min(1.0))
                } else {
                    Interval::new(0.0, 1.0)
                };
                let v = h.value().intersect(&tight);
                self.h[i] = h.with_value(v);
            }
        } else if sv.is_zero() {
            let v = Interval::ONE.div(&Interval::point(s as f64));
            for h in self.h.iter_mut() {
                *h = S::from_interval(v);
            }
        } else {
            // The sum may vanish on the box: h jumps to 1/s there.
            for i in 0..s {
                self.h[i] = S::jump(Interval::new(0.0, 1.0), &self.m);
            }
        }
    }
}
