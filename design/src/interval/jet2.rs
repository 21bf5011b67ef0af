//! [`Jet2`]: second-order forward AD over intervals (value, gradient and Hessian enclosures).

use super::round::{PI2_HI, PI2_LO};
use super::scalar::{abs_kink_gradient, clamp_kink_gradient, step_functions};
use super::{IScalar, Interval};
use ts_model::expr::ExprScalar;

/// Value, gradient and Hessian enclosures over a box (second-order forward AD), for the
/// second-order centered form `f(c) + J(c) d + d' H(B) d / 2` (Taylor with integral remainder,
/// valid for C^2 functions; where a kink or jump lies in the box the Hessian entries it touches
/// are [-inf, inf], so the caller's intersection with the first-order form takes over).
/// Only `h[i][j]` with i <= j is kept.
#[derive(Clone, Copy, Debug)]
pub struct Jet2<const N: usize> {
    pub v: Interval,
    pub g: [Interval; N],
    pub h: [[Interval; N]; N],
}

impl<const N: usize> Jet2<N> {
    fn is_const(&self) -> bool {
        self.g.iter().all(|g| g.is_zero()) && (0..N).all(|i| (i..N).all(|j| self.h[i][j].is_zero()))
    }

    /// Times an interval constant.
    fn times(&self, c: &Interval) -> Self {
        self.map(|x| x.mul(c))
    }

    /// `f` of the value, of each gradient entry and of each kept Hessian entry: a linear map.
    #[inline]
    fn map(&self, f: impl Fn(&Interval) -> Interval) -> Self {
        let mut r = *self;
        r.v = f(&self.v);
        for i in 0..N {
            r.g[i] = f(&self.g[i]);
            for j in i..N {
                r.h[i][j] = f(&self.h[i][j]);
            }
        }
        r
    }

    pub fn var(v: Interval, k: usize) -> Self {
        let mut j = Jet2::from_interval(v);
        j.g[k] = Interval::ONE;
        j
    }

    /// H_ij for any i, j.
    #[inline]
    pub fn hess(&self, i: usize, j: usize) -> Interval {
        if i <= j {
            self.h[i][j]
        } else {
            self.h[j][i]
        }
    }

    /// phi(self) from phi(v), phi'(v), phi''(v).
    fn chain(&self, v: Interval, d1: Interval, d2: Interval) -> Self {
        let mut r = Jet2::from_interval(v);
        for i in 0..N {
            r.g[i] = self.g[i].mul(&d1);
        }
        for i in 0..N {
            for j in i..N {
                r.h[i][j] = self.h[i][j]
                    .mul(&d1)
                    .add(&self.g[i].mul(&self.g[j]).mul(&d2));
            }
        }
        r
    }

    fn depends(&self, i: usize) -> bool {
        !self.g[i].is_zero() || (0..N).any(|j| !self.hess(i, j).is_zero())
    }

    /// A kink or jump: gradient `g`, Hessian [-inf, inf] wherever one of `deps` varies.
    fn broken(v: Interval, g: [Interval; N], deps: &[&Self]) -> Self {
        let mut r = Jet2::from_interval(v);
        r.g = g;
        for i in 0..N {
            let di = deps.iter().any(|d| d.depends(i));
            for j in i..N {
                if di && deps.iter().any(|d| d.depends(j)) {
                    r.h[i][j] = Interval::ENTIRE;
                }
            }
        }
        r
    }

    fn jump_g(deps: &[&Self]) -> [Interval; N] {
        let mut g = [Interval::ZERO; N];
        for (k, gk) in g.iter_mut().enumerate() {
            if deps.iter().any(|d| d.depends(k)) {
                *gk = Interval::ENTIRE;
            }
        }
        g
    }

    fn hull_g(a: &Self, b: &Self) -> [Interval; N] {
        let mut g = a.g;
        for (gi, bi) in g.iter_mut().zip(&b.g) {
            *gi = gi.hull(bi);
        }
        g
    }

    fn recip_jet(&self) -> Self {
        let r = self.v.recip();
        let d1 = r.sqr().neg();
        let d2 = r.sqr().mul(&r).scale(2.0);
        self.chain(r, d1, d2)
    }
}

impl<const N: usize> ExprScalar for Jet2<N> {
    fn constant(c: f64) -> Self {
        Jet2::from_interval(Interval::point(c))
    }
    fn neg(&self) -> Self {
        self.scale(-1.0)
    }
    fn add(&self, b: &Self) -> Self {
        let mut r = *self;
        r.v = self.v.add(&b.v);
        for i in 0..N {
            r.g[i] = self.g[i].add(&b.g[i]);
            for j in i..N {
                r.h[i][j] = self.h[i][j].add(&b.h[i][j]);
            }
        }
        r
    }
    fn sub(&self, b: &Self) -> Self {
        self.add(&b.neg())
    }
    fn mul(&self, b: &Self) -> Self {
        if b.is_const() {
            return self.times(&b.v);
        }
        if self.is_const() {
            return b.times(&self.v);
        }
        let mut r = *self;
        r.v = self.v.mul(&b.v);
        for i in 0..N {
            r.g[i] = self.g[i].mul(&b.v).add(&self.v.mul(&b.g[i]));
            for j in i..N {
                r.h[i][j] = self.h[i][j]
                    .mul(&b.v)
                    .add(&self.v.mul(&b.h[i][j]))
                    .add(&self.g[i].mul(&b.g[j]))
                    .add(&self.g[j].mul(&b.g[i]));
            }
        }
        r
    }
    fn div(&self, b: &Self) -> Self {
        if b.is_const() {
            let mut r = *self;
            r.v = self.v.div(&b.v);
            for i in 0..N {
                r.g[i] = self.g[i].div(&b.v);
                for j in i..N {
                    r.h[i][j] = self.h[i][j].div(&b.v);
                }
            }
            return r;
        }
        let q = self.mul(&b.recip_jet());
        // The quotient's value directly (one rounding, not two).
        q.with_value(self.v.div(&b.v).intersect(&q.v))
    }
    fn pow(&self, b: &Self) -> Self {
        let constant_exp = b.g.iter().all(|x| x.is_zero());
        if constant_exp && b.v.is_point() {
            let v = self.v.pow(&b.v);
            if let Some(n) = b.v.as_integer() {
                if n == 0 {
                    return Jet2::from_interval(v);
                }
                let d1 = self.v.powi(n - 1).scale(n as f64);
                let d2 = if n == 1 {
                    Interval::ZERO
                } else {
                    self.v.powi(n - 2).scale(n as f64).scale((n - 1) as f64)
                };
                return self.chain(v, d1, d2);
            }
            let e1 = b.v.sub(&Interval::ONE);
            let e2 = e1.sub(&Interval::ONE);
            let d1 = self.v.pow(&e1).mul(&b.v);
            let d2 = self.v.pow(&e2).mul(&b.v).mul(&e1);
            return self.chain(v, d1, d2);
        }
        b.mul(&self.ln()).exp()
    }
    fn atan2(&self, b: &Self) -> Self {
        let pi2 = Interval::new(PI2_LO, PI2_HI);
        let v = self.v.atan2(&b.v);
        let r = if b.v.lo > 0.0 {
            self.div(b).atan()
        } else if self.v.lo > 0.0 {
            Jet2::from_interval(pi2).sub(&b.div(self).atan())
        } else if self.v.hi < 0.0 {
            Jet2::from_interval(pi2.neg()).sub(&b.div(self).atan())
        } else {
            return Jet2::broken(v, Jet2::jump_g(&[self, b]), &[self, b]);
        };
        r.with_value(r.v.intersect(&v))
    }
    fn min(&self, b: &Self) -> Self {
        let v = self.v.min(&b.v);
        if self.v.hi <= b.v.lo {
            self.with_value(v)
        } else if b.v.hi <= self.v.lo {
            b.with_value(v)
        } else {
            Jet2::broken(v, Jet2::hull_g(self, b), &[self, b])
        }
    }
    fn max(&self, b: &Self) -> Self {
        let v = self.v.max(&b.v);
        if self.v.lo >= b.v.hi {
            self.with_value(v)
        } else if b.v.lo >= self.v.hi {
            b.with_value(v)
        } else {
            Jet2::broken(v, Jet2::hull_g(self, b), &[self, b])
        }
    }
    fn sin(&self) -> Self {
        let s = self.v.sin();
        self.chain(s, self.v.cos(), s.neg())
    }
    fn cos(&self) -> Self {
        let c = self.v.cos();
        self.chain(c, self.v.sin().neg(), c.neg())
    }
    fn tan(&self) -> Self {
        let t = self.v.tan();
        let d1 = Interval::ONE.add(&t.sqr());
        self.chain(t, d1, t.mul(&d1).scale(2.0))
    }
    fn asin(&self) -> Self {
        let s = Interval::ONE.sub(&self.v.sqr());
        let rs = s.sqrt();
        let d1 = rs.recip();
        let d2 = self.v.div(&s.mul(&rs));
        self.chain(self.v.asin(), d1, d2)
    }
    fn acos(&self) -> Self {
        let s = Interval::ONE.sub(&self.v.sqr());
        let rs = s.sqrt();
        let d1 = rs.recip().neg();
        let d2 = self.v.div(&s.mul(&rs)).neg();
        self.chain(self.v.acos(), d1, d2)
    }
    fn atan(&self) -> Self {
        let q = Interval::ONE.add(&self.v.sqr()).recip();
        let d2 = self.v.mul(&q.sqr()).scale(-2.0);
        self.chain(self.v.atan(), q, d2)
    }
    fn sinh(&self) -> Self {
        let s = self.v.sinh();
        self.chain(s, self.v.cosh(), s)
    }
    fn cosh(&self) -> Self {
        let c = self.v.cosh();
        self.chain(c, self.v.sinh(), c)
    }
    fn tanh(&self) -> Self {
        let t = self.v.tanh();
        let d1 = Interval::ONE.sub(&t.sqr());
        self.chain(t, d1, t.mul(&d1).scale(-2.0))
    }
    fn exp(&self) -> Self {
        let e = self.v.exp();
        self.chain(e, e, e)
    }
    fn ln(&self) -> Self {
        let r = self.v.recip();
        self.chain(self.v.ln(), r, r.sqr().neg())
    }
    fn log10(&self) -> Self {
        let ln10 = Interval::new(
            std::f64::consts::LN_10.next_down(),
            std::f64::consts::LN_10.next_up(),
        );
        let r = self.v.recip();
        let d1 = r.div(&ln10);
        let d2 = r.sqr().div(&ln10).neg();
        self.chain(self.v.log10(), d1, d2)
    }
    fn sqrt(&self) -> Self {
        let r = self.v.sqrt();
        let d1 = r.scale(2.0).recip();
        let d2 = r.mul(&self.v).scale(4.0).recip().neg();
        self.chain(r, d1, d2)
    }
    fn abs(&self) -> Self {
        let v = self.v.abs();
        if self.v.lo >= 0.0 {
            self.with_value(v)
        } else if self.v.hi <= 0.0 {
            self.neg().with_value(v)
        } else {
            let g = abs_kink_gradient(&self.g);
            Jet2::broken(v, g, &[self])
        }
    }
    step_functions!(sign, floor, ceil);
}

impl<const N: usize> IScalar for Jet2<N> {
    fn value(&self) -> Interval {
        self.v
    }
    fn from_interval(v: Interval) -> Self {
        Jet2 {
            v,
            g: [Interval::ZERO; N],
            h: [[Interval::ZERO; N]; N],
        }
    }
    fn with_value(self, v: Interval) -> Self {
        Jet2 { v, ..self }
    }
    fn scale(&self, c: f64) -> Self {
        self.map(|x| x.scale(c))
    }
    fn clamp01(&self) -> Self {
        if self.v.is_nan() {
            return Jet2::from_interval(Interval::NAN);
        }
        let v = IScalar::clamp01(&self.v);
        if self.v.lo >= 0.0 && self.v.hi <= 1.0 {
            *self
        } else if self.v.hi <= 0.0 || self.v.lo >= 1.0 {
            Jet2::from_interval(v)
        } else {
            let g = clamp_kink_gradient(&self.g);
            Jet2::broken(v, g, &[self])
        }
    }
    fn jump(v: Interval, deps: &[Self]) -> Self {
        let refs: Vec<&Self> = deps.iter().collect();
        Jet2::broken(v, Jet2::jump_g(&refs), &refs)
    }
}
