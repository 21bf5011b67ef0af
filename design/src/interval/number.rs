//! The number type [`Interval`]: constants, set operations, the four operations and sqrt,
//! outward rounded.

use super::round::{add_bounds, div_bounds, mul_bounds, sqrt_bounds};

/// A closed interval [lo, hi] of reals (NaN endpoints: undefined).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Interval {
    pub lo: f64,
    pub hi: f64,
}

impl Interval {
    pub const ZERO: Interval = Interval { lo: 0.0, hi: 0.0 };
    pub const ONE: Interval = Interval { lo: 1.0, hi: 1.0 };
    pub const ENTIRE: Interval = Interval {
        lo: f64::NEG_INFINITY,
        hi: f64::INFINITY,
    };
    pub const NAN: Interval = Interval {
        lo: f64::NAN,
        hi: f64::NAN,
    };

    /// [lo, hi]; NaN if lo > hi or either is NaN.
    pub fn new(lo: f64, hi: f64) -> Interval {
        if lo <= hi {
            Interval { lo, hi }
        } else {
            Interval::NAN
        }
    }

    pub fn point(x: f64) -> Interval {
        Interval::new(x, x)
    }

    #[inline]
    pub fn is_nan(&self) -> bool {
        self.lo.is_nan() || self.hi.is_nan()
    }

    /// Exactly [0, 0].
    #[inline]
    pub fn is_zero(&self) -> bool {
        self.lo == 0.0 && self.hi == 0.0
    }

    #[inline]
    pub fn is_point(&self) -> bool {
        self.lo == self.hi
    }

    pub fn contains(&self, x: f64) -> bool {
        self.lo <= x && x <= self.hi
    }

    /// max |x| over the interval (NaN if undefined).
    #[inline]
    pub fn mag(&self) -> f64 {
        if self.is_nan() {
            f64::NAN
        } else {
            self.lo.abs().max(self.hi.abs())
        }
    }

    /// min |x| over the interval.
    #[inline]
    pub fn mig(&self) -> f64 {
        if self.is_nan() {
            f64::NAN
        } else if self.lo > 0.0 {
            self.lo
        } else if self.hi < 0.0 {
            -self.hi
        } else {
            0.0
        }
    }

    pub fn mid(&self) -> f64 {
        if self.lo.is_finite() && self.hi.is_finite() {
            self.lo + 0.5 * (self.hi - self.lo)
        } else if self.lo.is_finite() || self.hi.is_finite() {
            if self.lo.is_finite() {
                self.lo
            } else {
                self.hi
            }
        } else {
            0.0
        }
    }

    pub fn hull(&self, o: &Interval) -> Interval {
        self.endpoint_wise(o, f64::min, f64::max)
    }

    /// [lo(a.lo, b.lo), hi(a.hi, b.hi)], NaN if either is: hull, min and max, whose endpoints
    /// are exact (no rounding).
    #[inline]
    pub(super) fn endpoint_wise(
        &self,
        b: &Interval,
        lo: fn(f64, f64) -> f64,
        hi: fn(f64, f64) -> f64,
    ) -> Interval {
        if self.is_nan() || b.is_nan() {
            return Interval::NAN;
        }
        Interval {
            lo: lo(self.lo, b.lo),
            hi: hi(self.hi, b.hi),
        }
    }

    /// Intersection; if it is empty (cannot happen for two enclosures of one value) keep `self`.
    pub fn intersect(&self, o: &Interval) -> Interval {
        if self.is_nan() || o.is_nan() {
            return *self;
        }
        let (lo, hi) = (self.lo.max(o.lo), self.hi.min(o.hi));
        if lo <= hi {
            Interval { lo, hi }
        } else {
            *self
        }
    }

    #[inline]
    pub fn neg(&self) -> Interval {
        Interval {
            lo: -self.hi,
            hi: -self.lo,
        }
    }

    #[inline]
    pub fn add(&self, b: &Interval) -> Interval {
        if self.is_nan() || b.is_nan() {
            return Interval::NAN;
        }
        Interval {
            lo: add_bounds(self.lo, b.lo).0,
            hi: add_bounds(self.hi, b.hi).1,
        }
    }

    #[inline]
    pub fn sub(&self, b: &Interval) -> Interval {
        self.add(&b.neg())
    }

    #[inline]
    pub fn mul(&self, b: &Interval) -> Interval {
        if self.is_nan() || b.is_nan() {
            return Interval::NAN;
        }
        if self.is_zero() || b.is_zero() {
            return Interval::ZERO;
        }
        if self.is_point() && b.is_point() {
            let (lo, hi) = mul_bounds(self.lo, b.lo);
            return Interval { lo, hi };
        }
        let (a, c) = (self, b);
        // Sign cases: two endpoint products unless both straddle 0.
        let (lo, hi) = if a.lo >= 0.0 {
            if c.lo >= 0.0 {
                (mul_bounds(a.lo, c.lo).0, mul_bounds(a.hi, c.hi).1)
            } else if c.hi <= 0.0 {
                (mul_bounds(a.hi, c.lo).0, mul_bounds(a.lo, c.hi).1)
            } else {
                (mul_bounds(a.hi, c.lo).0, mul_bounds(a.hi, c.hi).1)
            }
        } else if a.hi <= 0.0 {
            if c.lo >= 0.0 {
                (mul_bounds(a.lo, c.hi).0, mul_bounds(a.hi, c.lo).1)
            } else if c.hi <= 0.0 {
                (mul_bounds(a.hi, c.hi).0, mul_bounds(a.lo, c.lo).1)
            } else {
                (mul_bounds(a.lo, c.hi).0, mul_bounds(a.lo, c.lo).1)
            }
        } else if c.lo >= 0.0 {
            (mul_bounds(a.lo, c.hi).0, mul_bounds(a.hi, c.hi).1)
        } else if c.hi <= 0.0 {
            (mul_bounds(a.hi, c.lo).0, mul_bounds(a.lo, c.lo).1)
        } else {
            let l = mul_bounds(a.lo, c.hi).0.min(mul_bounds(a.hi, c.lo).0);
            let h = mul_bounds(a.lo, c.lo).1.max(mul_bounds(a.hi, c.hi).1);
            (l, h)
        };
        Interval { lo, hi }
    }

    /// Multiply by an exact constant.
    #[inline]
    pub fn scale(&self, c: f64) -> Interval {
        self.mul(&Interval { lo: c, hi: c })
    }

    /// x^2 (tighter than x * x when 0 is inside).
    pub fn sqr(&self) -> Interval {
        if self.is_nan() {
            return Interval::NAN;
        }
        let (m, g) = (self.mig(), self.mag());
        Interval {
            lo: mul_bounds(m, m).0,
            hi: mul_bounds(g, g).1,
        }
    }

    pub fn div(&self, b: &Interval) -> Interval {
        if self.is_nan() || b.is_nan() || b.is_zero() {
            return Interval::NAN;
        }
        if b.lo <= 0.0 && b.hi >= 0.0 {
            return if self.is_zero() {
                Interval::ZERO
            } else {
                Interval::ENTIRE
            };
        }
        if self.is_zero() {
            return Interval::ZERO;
        }
        let p = [
            div_bounds(self.lo, b.lo),
            div_bounds(self.lo, b.hi),
            div_bounds(self.hi, b.lo),
            div_bounds(self.hi, b.hi),
        ];
        let mut lo = p[0].0;
        let mut hi = p[0].1;
        for q in &p[1..] {
            lo = lo.min(q.0);
            hi = hi.max(q.1);
        }
        Interval { lo, hi }
    }

    pub fn recip(&self) -> Interval {
        Interval::ONE.div(self)
    }

    pub fn sqrt(&self) -> Interval {
        if self.is_nan() || self.lo < 0.0 {
            return Interval::NAN;
        }
        Interval {
            lo: sqrt_bounds(self.lo).0,
            hi: sqrt_bounds(self.hi).1,
        }
    }
}
