//! [`Dual`]: first-order forward AD over intervals (value and gradient enclosures).

use super::scalar::{abs_kink_gradient, clamp_kink_gradient, step_functions};
use super::{IScalar, Interval};
use ts_model::expr::ExprScalar;

/// Value and gradient enclosures over a box, for N variables.
#[derive(Clone, Copy, Debug)]
pub struct Dual<const N: usize> {
    pub v: Interval,
    pub g: [Interval; N],
}

impl<const N: usize> Dual<N> {
    fn is_const(&self) -> bool {
        self.g.iter().all(|g| g.is_zero())
    }

    /// Times an interval constant.
    fn times(&self, c: &Interval) -> Self {
        self.map(|x| x.mul(c))
    }

    /// `f` of the value and of each gradient entry: a linear map.
    #[inline]
    fn map(&self, f: impl Fn(&Interval) -> Interval) -> Self {
        Dual {
            v: f(&self.v),
            g: self.g.map(|gi| f(&gi)),
        }
    }

    /// `f` of the values and of each pair of gradient entries of `self` and `b`: a sum.
    #[inline]
    fn zip(&self, b: &Self, f: impl Fn(&Interval, &Interval) -> Interval) -> Self {
        let mut g = self.g;
        for (gi, bi) in g.iter_mut().zip(&b.g) {
            *gi = f(gi, bi);
        }
        Dual {
            v: f(&self.v, &b.v),
            g,
        }
    }

    /// The k-th variable ranging over `v` (gradient e_k).
    pub fn var(v: Interval, k: usize) -> Self {
        let mut g = [Interval::ZERO; N];
        g[k] = Interval::ONE;
        Dual { v, g }
    }

    fn map_g(v: Interval, a: &Self, d: Interval) -> Self {
        let mut g = a.g;
        for gi in g.iter_mut() {
            *gi = gi.mul(&d);
        }
        Dual { v, g }
    }

    /// Gradient [-inf, inf] in every component where one of `deps` is not exactly 0.
    fn jumpy(v: Interval, deps: &[&Self]) -> Self {
        let mut g = [Interval::ZERO; N];
        for (k, gk) in g.iter_mut().enumerate() {
            if deps.iter().any(|d| !d.g[k].is_zero()) {
                *gk = Interval::ENTIRE;
            }
        }
        Dual { v, g }
    }

    fn hull_g(v: Interval, a: &Self, b: &Self) -> Self {
        let mut g = a.g;
        for (gi, bi) in g.iter_mut().zip(&b.g) {
            *gi = gi.hull(bi);
        }
        Dual { v, g }
    }
}

impl<const N: usize> ExprScalar for Dual<N> {
    fn constant(c: f64) -> Self {
        Dual {
            v: Interval::point(c),
            g: [Interval::ZERO; N],
        }
    }
    fn neg(&self) -> Self {
        self.map(Interval::neg)
    }
    fn add(&self, b: &Self) -> Self {
        self.zip(b, Interval::add)
    }
    fn sub(&self, b: &Self) -> Self {
        self.zip(b, Interval::sub)
    }
    fn mul(&self, b: &Self) -> Self {
        if b.is_const() {
            return self.times(&b.v);
        }
        if self.is_const() {
            return b.times(&self.v);
        }
        let mut g = self.g;
        for (gi, bi) in g.iter_mut().zip(&b.g) {
            *gi = gi.mul(&b.v).add(&self.v.mul(bi));
        }
        Dual {
            v: self.v.mul(&b.v),
            g,
        }
    }
    fn div(&self, b: &Self) -> Self {
        // d(a / b) = (da - (a / b) db) / b.
        let q = self.v.div(&b.v);
        if b.is_const() {
            let mut g = self.g;
            for gi in g.iter_mut() {
                *gi = gi.div(&b.v);
            }
            return Dual { v: q, g };
        }
        let mut g = self.g;
        for (gi, bi) in g.iter_mut().zip(&b.g) {
            *gi = gi.sub(&q.mul(bi)).div(&b.v);
        }
        Dual { v: q, g }
    }
    fn pow(&self, b: &Self) -> Self {
        let constant_exp = b.g.iter().all(|x| x.is_zero());
        if constant_exp {
            if let Some(n) = b.v.as_integer() {
                let v = self.v.powi(n);
                if n == 0 {
                    return Dual::from_interval(v);
                }
                let d = self.v.powi(n - 1).scale(n as f64);
                return Dual::map_g(v, self, d);
            }
            if b.v.is_point() {
                let v = self.v.pow(&b.v);
                let d = self.v.pow(&b.v.sub(&Interval::ONE)).mul(&b.v);
                return Dual::map_g(v, self, d);
            }
        }
        // a^b = exp(b ln a).
        b.mul(&self.ln()).exp()
    }
    fn atan2(&self, b: &Self) -> Self {
        let v = self.v.atan2(&b.v);
        if !self.v.atan2_smooth(&b.v) {
            return Dual::jumpy(v, &[self, b]);
        }
        // d atan2(a, b) = (b da - a db) / (a^2 + b^2).
        let den = self.v.sqr().add(&b.v.sqr());
        let mut g = self.g;
        for (gi, bi) in g.iter_mut().zip(&b.g) {
            *gi = b.v.mul(gi).sub(&self.v.mul(bi)).div(&den);
        }
        Dual { v, g }
    }
    fn min(&self, b: &Self) -> Self {
        let v = self.v.min(&b.v);
        if self.v.hi <= b.v.lo {
            Dual { v, g: self.g }
        } else if b.v.hi <= self.v.lo {
            Dual { v, g: b.g }
        } else {
            Dual::hull_g(v, self, b)
        }
    }
    fn max(&self, b: &Self) -> Self {
        let v = self.v.max(&b.v);
        if self.v.lo >= b.v.hi {
            Dual { v, g: self.g }
        } else if b.v.lo >= self.v.hi {
            Dual { v, g: b.g }
        } else {
            Dual::hull_g(v, self, b)
        }
    }
    fn sin(&self) -> Self {
        Dual::map_g(self.v.sin(), self, self.v.cos())
    }
    fn cos(&self) -> Self {
        Dual::map_g(self.v.cos(), self, self.v.sin().neg())
    }
    fn tan(&self) -> Self {
        let t = self.v.tan();
        Dual::map_g(t, self, Interval::ONE.add(&t.sqr()))
    }
    fn asin(&self) -> Self {
        let d = Interval::ONE.sub(&self.v.sqr()).sqrt().recip();
        Dual::map_g(self.v.asin(), self, d)
    }
    fn acos(&self) -> Self {
        let d = Interval::ONE.sub(&self.v.sqr()).sqrt().recip().neg();
        Dual::map_g(self.v.acos(), self, d)
    }
    fn atan(&self) -> Self {
        let d = Interval::ONE.add(&self.v.sqr()).recip();
        Dual::map_g(self.v.atan(), self, d)
    }
    fn sinh(&self) -> Self {
        Dual::map_g(self.v.sinh(), self, self.v.cosh())
    }
    fn cosh(&self) -> Self {
        Dual::map_g(self.v.cosh(), self, self.v.sinh())
    }
    fn tanh(&self) -> Self {
        let t = self.v.tanh();
        Dual::map_g(t, self, Interval::ONE.sub(&t.sqr()))
    }
    fn exp(&self) -> Self {
        let e = self.v.exp();
        Dual::map_g(e, self, e)
    }
    fn ln(&self) -> Self {
        Dual::map_g(self.v.ln(), self, self.v.recip())
    }
    fn log10(&self) -> Self {
        let ln10 = Interval::new(
            std::f64::consts::LN_10.next_down(),
            std::f64::consts::LN_10.next_up(),
        );
        Dual::map_g(self.v.log10(), self, self.v.mul(&ln10).recip())
    }
    fn sqrt(&self) -> Self {
        let r = self.v.sqrt();
        Dual::map_g(r, self, r.scale(2.0).recip())
    }
    fn abs(&self) -> Self {
        let v = self.v.abs();
        if self.v.lo >= 0.0 {
            Dual { v, g: self.g }
        } else if self.v.hi <= 0.0 {
            Dual { v, g: self.neg().g }
        } else {
            let g = abs_kink_gradient(&self.g);
            Dual { v, g }
        }
    }
    step_functions!(sign, floor, ceil);
}

impl<const N: usize> IScalar for Dual<N> {
    fn value(&self) -> Interval {
        self.v
    }
    fn from_interval(v: Interval) -> Self {
        Dual {
            v,
            g: [Interval::ZERO; N],
        }
    }
    fn with_value(self, v: Interval) -> Self {
        Dual { v, g: self.g }
    }
    fn scale(&self, c: f64) -> Self {
        self.map(|x| x.scale(c))
    }
    fn clamp01(&self) -> Self {
        let v = IScalar::clamp01(&self.v);
        if self.v.is_nan() {
            return Dual::from_interval(Interval::NAN);
        }
        if self.v.lo >= 0.0 && self.v.hi <= 1.0 {
            *self
        } else if self.v.hi <= 0.0 || self.v.lo >= 1.0 {
            Dual::from_interval(v)
        } else {
            // A kink at 0 or 1.
            let g = clamp_kink_gradient(&self.g);
            Dual { v, g }
        }
    }
    fn jump(v: Interval, deps: &[Self]) -> Self {
        let mut g = [Interval::ZERO; N];
        for (k, gk) in g.iter_mut().enumerate() {
            if deps.iter().any(|d| !d.g[k].is_zero()) {
                *gk = Interval::ENTIRE;
            }
        }
        Dual { v, g }
    }
}
