//! Interval arithmetic with outward rounding, and forward-mode AD over intervals, for the
//! rigorous bounds of the Theorem ([`crate::rigorous`]).
//!
//! Rounding: +, -, *, / and sqrt are computed round-to-nearest and then corrected with the
//! exact error (TwoSum; Dekker's TwoProduct without fma; the exact division / sqrt residual): an
//! endpoint moves by one ulp only when the operation was inexact, so exact results (0 * x,
//! 0.5 + 1.5, 1 / 2) stay exact. That is what lets `g(0, u) == 0` be proved. Outside the range
//! where the error-free transforms are exact every result is widened by one ulp. libm's
//! transcendental functions are not correctly rounded: their results are widened by [`LIBM_ULPS`].
//!
//! Semantics: an interval is a set of reals; +-inf endpoints mean unbounded, `0 * [-inf, inf] =
//! 0`. An operation undefined somewhere on its argument (sqrt of [-1, 1], asin of [0, 2], x / 0)
//! gives NaN (the model is not defined there), which the bounds turn into infinity; a division by
//! an interval that contains 0 but is not [0, 0] gives [-inf, inf].
//!
//! [`Dual`]: value and gradient enclosures over a box. For a kink (abs, min, max, clamp) the
//! gradient is the hull of the one-sided gradients, which keeps the mean-value inclusion
//! `f(x) - f(c) in G(B) (x - c)` valid for Lipschitz functions (the directional derivative along
//! the segment lies in G(B) d). For a jump (sign, floor, ceil, atan2's cut) the gradient is
//! [-inf, inf] in every component the argument depends on.

use ts_model::expr::ExprScalar;

/// ulps added on each side of a libm result (glibc documents at most 1-2 ulps for these).
pub const LIBM_ULPS: u32 = 4;

/// Range where Dekker's TwoProduct and the division/sqrt residuals are exact (no over/underflow):
/// e_a + e_b >= e_min + p - 1 holds for |a|, |b| >= 2^-480.
const SAFE_LO: f64 = 3.186_183_822_264_904e-145; // 2^-480
const SAFE_HI: f64 = 3.121_748_550_315_992_3e144; // 2^480

/// Enclosures of pi and pi/2 (the f64 constants lie below the true values).
const PI_LO: f64 = std::f64::consts::PI;
const PI_HI: f64 = 3.141_592_653_589_793_6; // next_up(PI)
const PI2_LO: f64 = std::f64::consts::FRAC_PI_2;
const PI2_HI: f64 = 1.570_796_326_794_896_8; // next_up(FRAC_PI_2)

#[inline]
fn down(v: f64, k: u32) -> f64 {
    let mut v = v;
    for _ in 0..k {
        v = v.next_down();
    }
    v
}

#[inline]
fn up(v: f64, k: u32) -> f64 {
    let mut v = v;
    for _ in 0..k {
        v = v.next_up();
    }
    v
}

/// Bounds of a rounded result `r` whose exact error has the sign of `e` (true = r + e).
#[inline]
fn by_err(r: f64, e: f64) -> (f64, f64) {
    if e > 0.0 {
        (r, r.next_up())
    } else if e < 0.0 {
        (r.next_down(), r)
    } else {
        (r, r)
    }
}

/// A rounded result that is not finite: exact (an infinite operand) or an overflow.
#[inline]
fn overflowed(r: f64, exact: bool) -> (f64, f64) {
    if r.is_nan() || exact {
        (r, r)
    } else if r > 0.0 {
        (f64::MAX, f64::INFINITY)
    } else {
        (f64::NEG_INFINITY, -f64::MAX)
    }
}

/// Lower and upper bounds of a + b.
#[inline]
pub fn add_bounds(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    if !s.is_finite() {
        return overflowed(s, a.is_infinite() || b.is_infinite());
    }
    let bb = s - a;
    let e = (a - (s - bb)) + (b - bb);
    by_err(s, e)
}

#[inline]
fn split(a: f64) -> (f64, f64) {
    let c = 134_217_729.0 * a; // 2^27 + 1
    let h = c - (c - a);
    (h, a - h)
}

/// The exact error a * b - p of p = fl(a * b) (Dekker), valid in the safe range.
#[inline]
fn two_prod_err(a: f64, b: f64, p: f64) -> f64 {
    let (ah, al) = split(a);
    let (bh, bl) = split(b);
    ((ah * bh - p) + ah * bl + al * bh) + al * bl
}

#[inline]
fn safe(a: f64) -> bool {
    let a = a.abs();
    (SAFE_LO..=SAFE_HI).contains(&a)
}

/// Lower and upper bounds of a * b (0 * anything = 0).
#[inline]
pub fn mul_bounds(a: f64, b: f64) -> (f64, f64) {
    if a == 0.0 || b == 0.0 {
        return (0.0, 0.0);
    }
    let p = a * b;
    if !p.is_finite() {
        return overflowed(p, a.is_infinite() || b.is_infinite());
    }
    if safe(a) && safe(b) {
        by_err(p, two_prod_err(a, b, p))
    } else {
        (p.next_down(), p.next_up())
    }
}

/// Lower and upper bounds of a / b for b != 0.
#[inline]
fn div_bounds(a: f64, b: f64) -> (f64, f64) {
    if a == 0.0 {
        return (0.0, 0.0);
    }
    let q = a / b;
    if !q.is_finite() {
        return overflowed(q, a.is_infinite());
    }
    if b.is_infinite() {
        return (q, q); // the limit 0 of a / b
    }
    if safe(a) && safe(b) && safe(q) {
        // a - q b is exactly representable; a - p is exact by Sterbenz.
        let p = q * b;
        let r = (a - p) - two_prod_err(q, b, p);
        by_err(q, if b > 0.0 { r } else { -r })
    } else {
        (q.next_down(), q.next_up())
    }
}

#[inline]
fn sqrt_bounds(a: f64) -> (f64, f64) {
    let r = a.sqrt();
    if a == 0.0 || a.is_infinite() {
        return (r, r);
    }
    if safe(a) && safe(r) {
        let p = r * r;
        let e = (a - p) - two_prod_err(r, r, p);
        by_err(r, e)
    } else {
        (r.next_down(), r.next_up())
    }
}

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
        if self.is_nan() || o.is_nan() {
            return Interval::NAN;
        }
        Interval {
            lo: self.lo.min(o.lo),
            hi: self.hi.max(o.hi),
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

    /// An increasing function evaluated at both ends, widened for libm, clamped to [rlo, rhi].
    fn increasing(&self, f: fn(f64) -> f64, rlo: f64, rhi: f64) -> Interval {
        let lo = down(f(self.lo), LIBM_ULPS).max(rlo);
        let hi = up(f(self.hi), LIBM_ULPS).min(rhi);
        Interval::new(lo, hi.max(lo))
    }

    /// Whether some phase + k period lies in [lo, hi] (with a margin that absorbs the error of
    /// computing it in floating point: false positives only widen the result).
    fn hits(&self, phase: f64, period: f64) -> bool {
        let m = 1e-9 * (1.0 + self.lo.abs().max(self.hi.abs()));
        let k = ((self.lo - m - phase) / period).ceil();
        (-1..=1).any(|j| {
            let p = phase + (k + j as f64) * period;
            p >= self.lo - m && p <= self.hi + m
        })
    }

    fn periodic(&self, f: fn(f64) -> f64, max_at: f64, min_at: f64) -> Interval {
        if self.is_nan() {
            return Interval::NAN;
        }
        let big = 1e8;
        if !(self.lo.abs() < big && self.hi.abs() < big) || self.hi - self.lo >= 6.0 {
            return Interval::new(-1.0, 1.0);
        }
        let (a, b) = (f(self.lo), f(self.hi));
        let mut lo = down(a.min(b), LIBM_ULPS);
        let mut hi = up(a.max(b), LIBM_ULPS);
        let two_pi = 2.0 * PI_LO;
        if self.hits(max_at, two_pi) {
            hi = 1.0;
        }
        if self.hits(min_at, two_pi) {
            lo = -1.0;
        }
        Interval::new(lo.max(-1.0), hi.min(1.0))
    }

    pub fn sin(&self) -> Interval {
        if self.is_zero() {
            return Interval::ZERO;
        }
        self.periodic(f64::sin, PI2_LO, -PI2_LO)
    }

    pub fn cos(&self) -> Interval {
        if self.is_zero() {
            return Interval::ONE;
        }
        self.periodic(f64::cos, 0.0, PI_LO)
    }

    pub fn tan(&self) -> Interval {
        if self.is_nan() {
            return Interval::NAN;
        }
        if self.is_zero() {
            return Interval::ZERO;
        }
        if !(self.lo.abs() < 1e8 && self.hi.abs() < 1e8)
            || self.hi - self.lo >= 3.0
            || self.hits(PI2_LO, PI_LO)
        {
            return Interval::ENTIRE;
        }
        self.increasing(f64::tan, f64::NEG_INFINITY, f64::INFINITY)
    }

    pub fn asin(&self) -> Interval {
        if self.is_nan() || self.lo < -1.0 || self.hi > 1.0 {
            return Interval::NAN;
        }
        if self.is_zero() {
            return Interval::ZERO;
        }
        self.increasing(f64::asin, -PI2_HI, PI2_HI)
    }

    pub fn acos(&self) -> Interval {
        if self.is_nan() || self.lo < -1.0 || self.hi > 1.0 {
            return Interval::NAN;
        }
        let lo = down(self.hi.acos(), LIBM_ULPS).max(0.0);
        let hi = up(self.lo.acos(), LIBM_ULPS).min(PI_HI);
        Interval::new(lo, hi)
    }

    pub fn atan(&self) -> Interval {
        if self.is_nan() {
            return Interval::NAN;
        }
        if self.is_zero() {
            return Interval::ZERO;
        }
        self.increasing(f64::atan, -PI2_HI, PI2_HI)
    }

    pub fn sinh(&self) -> Interval {
        if self.is_nan() {
            return Interval::NAN;
        }
        if self.is_zero() {
            return Interval::ZERO;
        }
        self.increasing(f64::sinh, f64::NEG_INFINITY, f64::INFINITY)
    }

    pub fn cosh(&self) -> Interval {
        if self.is_nan() {
            return Interval::NAN;
        }
        if self.is_zero() {
            return Interval::ONE;
        }
        let (m, g) = (self.mig(), self.mag());
        let lo = if m == 0.0 {
            1.0
        } else {
            down(m.cosh(), LIBM_ULPS).max(1.0)
        };
        Interval::new(lo, up(g.cosh(), LIBM_ULPS).max(lo))
    }

    pub fn tanh(&self) -> Interval {
        if self.is_nan() {
            return Interval::NAN;
        }
        if self.is_zero() {
            return Interval::ZERO;
        }
        self.increasing(f64::tanh, -1.0, 1.0)
    }

    pub fn exp(&self) -> Interval {
        if self.is_nan() {
            return Interval::NAN;
        }
        if self.is_zero() {
            return Interval::ONE;
        }
        self.increasing(f64::exp, 0.0, f64::INFINITY)
    }

    pub fn ln(&self) -> Interval {
        if self.is_nan() || self.lo < 0.0 {
            return Interval::NAN;
        }
        if self.lo == 1.0 && self.hi == 1.0 {
            return Interval::ZERO;
        }
        self.increasing(f64::ln, f64::NEG_INFINITY, f64::INFINITY)
    }

    pub fn log10(&self) -> Interval {
        if self.is_nan() || self.lo < 0.0 {
            return Interval::NAN;
        }
        if self.lo == 1.0 && self.hi == 1.0 {
            return Interval::ZERO;
        }
        self.increasing(f64::log10, f64::NEG_INFINITY, f64::INFINITY)
    }

    pub fn abs(&self) -> Interval {
        if self.is_nan() {
            return Interval::NAN;
        }
        Interval {
            lo: self.mig(),
            hi: self.mag(),
        }
    }

    pub fn sign(&self) -> Interval {
        if self.is_nan() {
            return Interval::NAN;
        }
        let s = |x: f64| ExprScalar::sign(&x);
        Interval {
            lo: s(self.lo),
            hi: s(self.hi),
        }
    }

    pub fn floor(&self) -> Interval {
        Interval::new(self.lo.floor(), self.hi.floor())
    }

    pub fn ceil(&self) -> Interval {
        Interval::new(self.lo.ceil(), self.hi.ceil())
    }

    pub fn min(&self, b: &Interval) -> Interval {
        if self.is_nan() || b.is_nan() {
            return Interval::NAN;
        }
        Interval {
            lo: self.lo.min(b.lo),
            hi: self.hi.min(b.hi),
        }
    }

    pub fn max(&self, b: &Interval) -> Interval {
        if self.is_nan() || b.is_nan() {
            return Interval::NAN;
        }
        Interval {
            lo: self.lo.max(b.lo),
            hi: self.hi.max(b.hi),
        }
    }

    /// The exponent as an integer if it is a point with an integer value (|n| <= 1024).
    fn as_integer(&self) -> Option<i32> {
        if self.is_point() && self.lo.fract() == 0.0 && self.lo.abs() <= 1024.0 {
            Some(self.lo as i32)
        } else {
            None
        }
    }

    /// x^n for x >= 0: lower and upper bounds by repeated directed products.
    fn powi_pos(x: f64, n: u32) -> (f64, f64) {
        let (mut lo, mut hi) = (1.0f64, 1.0f64);
        for _ in 0..n {
            lo = mul_bounds(lo, x).0;
            hi = mul_bounds(hi, x).1;
        }
        (lo, hi)
    }

    pub fn powi(&self, n: i32) -> Interval {
        if self.is_nan() {
            return Interval::NAN;
        }
        if n == 0 {
            return Interval::ONE; // powf(x, 0) = 1 for every x, NaN included
        }
        let m = n.unsigned_abs();
        let r = if m.is_multiple_of(2) {
            let (a, b) = (self.mig(), self.mag());
            Interval {
                lo: Interval::powi_pos(a, m).0,
                hi: Interval::powi_pos(b, m).1,
            }
        } else {
            // Odd: increasing; x^m = -(|x|^m) for x < 0.
            let end = |x: f64, want_lo: bool| {
                let (l, h) = Interval::powi_pos(x.abs(), m);
                match (x < 0.0, want_lo) {
                    (false, true) => l,
                    (false, false) => h,
                    (true, true) => -h,
                    (true, false) => -l,
                }
            };
            Interval {
                lo: end(self.lo, true),
                hi: end(self.hi, false),
            }
        };
        if n > 0 {
            r
        } else {
            r.recip()
        }
    }

    pub fn pow(&self, b: &Interval) -> Interval {
        if self.is_nan() || b.is_nan() {
            return Interval::NAN;
        }
        if let Some(n) = b.as_integer() {
            return self.powi(n);
        }
        if self.lo < 0.0 {
            return Interval::NAN; // a negative base with a non-integer exponent
        }
        if b.is_point() {
            let e = b.lo;
            let (pa, pb) = (self.lo.powf(e), self.hi.powf(e));
            let (l, h) = if e > 0.0 { (pa, pb) } else { (pb, pa) };
            return Interval::new(down(l, LIBM_ULPS).max(0.0), up(h, LIBM_ULPS));
        }
        b.mul(&self.ln()).exp()
    }

    pub fn atan2(&self, b: &Interval) -> Interval {
        // atan2(a, b): the angle of (b, a); a cut on b <= 0, a = 0.
        let a = self;
        if a.is_nan() || b.is_nan() {
            return Interval::NAN;
        }
        let pi2 = Interval::new(PI2_LO, PI2_HI);
        if b.lo > 0.0 {
            a.div(b).atan()
        } else if a.lo > 0.0 {
            pi2.sub(&b.div(a).atan())
        } else if a.hi < 0.0 {
            pi2.neg().sub(&b.div(a).atan())
        } else {
            Interval::new(-PI_HI, PI_HI)
        }
    }

    /// Whether atan2(self, b) is continuous on the box (away from the cut and the origin).
    fn atan2_smooth(&self, b: &Interval) -> bool {
        b.lo > 0.0 || self.lo > 0.0 || self.hi < 0.0
    }
}

/// Scalars the rigorous evaluator runs on: [`Interval`] (values only) and [`Dual`].
pub trait IScalar: ExprScalar + Copy {
    fn value(&self) -> Interval;
    /// A constant with value `v`.
    fn from_interval(v: Interval) -> Self;
    /// Replace the value enclosure (by a tighter one of the same quantity).
    fn with_value(self, v: Interval) -> Self;
    fn scale(&self, c: f64) -> Self;
    /// clamp(x, 0, 1).
    fn clamp01(&self) -> Self;
    /// A quantity with value in `v` that may jump wherever any of `deps` varies.
    fn jump(v: Interval, deps: &[Self]) -> Self;
}

impl ExprScalar for Interval {
    fn constant(c: f64) -> Self {
        Interval::point(c)
    }
    fn neg(&self) -> Self {
        Interval::neg(self)
    }
    fn add(&self, b: &Self) -> Self {
        Interval::add(self, b)
    }
    fn sub(&self, b: &Self) -> Self {
        Interval::sub(self, b)
    }
    fn mul(&self, b: &Self) -> Self {
        Interval::mul(self, b)
    }
    fn div(&self, b: &Self) -> Self {
        Interval::div(self, b)
    }
    fn pow(&self, b: &Self) -> Self {
        Interval::pow(self, b)
    }
    fn atan2(&self, b: &Self) -> Self {
        Interval::atan2(self, b)
    }
    fn min(&self, b: &Self) -> Self {
        Interval::min(self, b)
    }
    fn max(&self, b: &Self) -> Self {
        Interval::max(self, b)
    }
    fn sin(&self) -> Self {
        Interval::sin(self)
    }
    fn cos(&self) -> Self {
        Interval::cos(self)
    }
    fn tan(&self) -> Self {
        Interval::tan(self)
    }
    fn asin(&self) -> Self {
        Interval::asin(self)
    }
    fn acos(&self) -> Self {
        Interval::acos(self)
    }
    fn atan(&self) -> Self {
        Interval::atan(self)
    }
    fn sinh(&self) -> Self {
        Interval::sinh(self)
    }
    fn cosh(&self) -> Self {
        Interval::cosh(self)
    }
    fn tanh(&self) -> Self {
        Interval::tanh(self)
    }
    fn exp(&self) -> Self {
        Interval::exp(self)
    }
    fn ln(&self) -> Self {
        Interval::ln(self)
    }
    fn log10(&self) -> Self {
        Interval::log10(self)
    }
    fn sqrt(&self) -> Self {
        Interval::sqrt(self)
    }
    fn abs(&self) -> Self {
        Interval::abs(self)
    }
    fn sign(&self) -> Self {
        Interval::sign(self)
    }
    fn floor(&self) -> Self {
        Interval::floor(self)
    }
    fn ceil(&self) -> Self {
        Interval::ceil(self)
    }
}

impl IScalar for Interval {
    fn value(&self) -> Interval {
        *self
    }
    fn from_interval(v: Interval) -> Self {
        v
    }
    fn with_value(self, v: Interval) -> Self {
        v
    }
    fn scale(&self, c: f64) -> Self {
        Interval::scale(self, c)
    }
    fn clamp01(&self) -> Self {
        if self.is_nan() {
            return Interval::NAN;
        }
        Interval {
            lo: self.lo.clamp(0.0, 1.0),
            hi: self.hi.clamp(0.0, 1.0),
        }
    }
    fn jump(v: Interval, _deps: &[Self]) -> Self {
        v
    }
}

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
        let mut g = self.g;
        for gi in g.iter_mut() {
            *gi = gi.mul(c);
        }
        Dual {
            v: self.v.mul(c),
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
        let mut g = self.g;
        for gi in g.iter_mut() {
            *gi = gi.neg();
        }
        Dual { v: self.v.neg(), g }
    }
    fn add(&self, b: &Self) -> Self {
        let mut g = self.g;
        for (gi, bi) in g.iter_mut().zip(&b.g) {
            *gi = gi.add(bi);
        }
        Dual {
            v: self.v.add(&b.v),
            g,
        }
    }
    fn sub(&self, b: &Self) -> Self {
        let mut g = self.g;
        for (gi, bi) in g.iter_mut().zip(&b.g) {
            *gi = gi.sub(bi);
        }
        Dual {
            v: self.v.sub(&b.v),
            g,
        }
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
            let mut g = self.g;
            for gi in g.iter_mut() {
                let m = gi.mag();
                *gi = Interval::new(-m, m);
            }
            Dual { v, g }
        }
    }
    fn sign(&self) -> Self {
        let v = self.v.sign();
        if v.is_point() {
            Dual::from_interval(v)
        } else {
            Dual::jumpy(v, &[self])
        }
    }
    fn floor(&self) -> Self {
        let v = self.v.floor();
        if v.is_point() {
            Dual::from_interval(v)
        } else {
            Dual::jumpy(v, &[self])
        }
    }
    fn ceil(&self) -> Self {
        let v = self.v.ceil();
        if v.is_point() {
            Dual::from_interval(v)
        } else {
            Dual::jumpy(v, &[self])
        }
    }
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
        let mut g = self.g;
        for gi in g.iter_mut() {
            *gi = gi.scale(c);
        }
        Dual {
            v: self.v.scale(c),
            g,
        }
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
            // A kink at 0 or 1: hull of the gradient and 0.
            let mut g = self.g;
            for gi in g.iter_mut() {
                *gi = gi.hull(&Interval::ZERO);
            }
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

/// Upper bound of a sum of nonnegative terms, rounded up.
pub fn sum_up(terms: impl IntoIterator<Item = f64>) -> f64 {
    terms.into_iter().fold(0.0, |acc, t| add_bounds(acc, t).1)
}

/// Upper bound of sqrt(sum t_k^2).
pub fn norm_up(terms: impl IntoIterator<Item = f64>) -> f64 {
    let s = sum_up(terms.into_iter().map(|t| mul_bounds(t, t).1));
    sqrt_bounds(s).1
}

/// Lower bound of sqrt(sum t_k^2).
pub fn norm_down(terms: impl IntoIterator<Item = f64>) -> f64 {
    let s = terms
        .into_iter()
        .fold(0.0, |acc, t| add_bounds(acc, mul_bounds(t, t).0).0);
    sqrt_bounds(s).0
}

/// Upper bound of the spectral norm of every matrix in an interval matrix given by the
/// magnitudes |M_ij| (rows x cols, row-major): ||M||_2 <= || |M| ||_2 <= min(||.||_F,
/// sqrt(||.||_1 ||.||_inf)).
pub fn spectral_up(mag: &[f64], rows: usize, cols: usize) -> f64 {
    if rows == 0 || cols == 0 {
        return 0.0;
    }
    let frob = norm_up(mag.iter().copied());
    let inf = (0..rows)
        .map(|r| sum_up(mag[r * cols..(r + 1) * cols].iter().copied()))
        .fold(0.0, f64::max);
    let one = (0..cols)
        .map(|c| sum_up((0..rows).map(|r| mag[r * cols + c])))
        .fold(0.0, f64::max);
    let prod = sqrt_bounds(mul_bounds(inf, one).1).1;
    if frob.is_nan() || prod.is_nan() {
        return f64::INFINITY;
    }
    frob.min(prod)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_operations_stay_exact() {
        let i = Interval::point;
        assert_eq!(i(0.5).add(&i(1.5)), i(2.0));
        assert_eq!(i(1.0).div(&i(2.0)), i(0.5));
        assert_eq!(i(0.0).mul(&Interval::ENTIRE), i(0.0));
        assert_eq!(i(3.0).mul(&i(0.25)), i(0.75));
        assert_eq!(i(0.25).sqrt(), i(0.5));
        let third = i(1.0).div(&i(3.0));
        assert!(third.lo < third.hi && third.hi == third.lo.next_up());
        assert!(third.lo <= 1.0 / 3.0 && 1.0 / 3.0 <= third.hi);
        // 0.1 + 0.2 is inexact: the true sum of the two doubles is inside and the width is one ulp.
        let s = i(0.1).add(&i(0.2));
        assert!(s.hi == s.lo.next_up());
    }

    #[test]
    fn sin_cos_find_their_extrema() {
        let s = Interval::new(1.0, 2.0).sin();
        assert_eq!(s.hi, 1.0);
        assert!(s.lo <= 1.0f64.sin());
        let c = Interval::new(3.0, 3.5).cos();
        assert_eq!(c.lo, -1.0);
        let c = Interval::new(-0.1, 0.2).cos();
        assert_eq!(c.hi, 1.0);
        assert!(c.lo <= 0.2f64.cos() && c.lo > 0.97);
    }

    #[test]
    fn spectral_bound_of_a_point_matrix() {
        // [[3, 0], [0, 4]]: ||.||_2 = 4 = sqrt(||.||_1 ||.||_inf) < Frobenius 5.
        assert_eq!(spectral_up(&[3.0, 0.0, 0.0, 4.0], 2, 2), 4.0);
        assert_eq!(spectral_up(&[0.5], 1, 1), 0.5);
    }
}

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
        let mut r = *self;
        r.v = self.v.mul(c);
        for i in 0..N {
            r.g[i] = self.g[i].mul(c);
            for j in i..N {
                r.h[i][j] = self.h[i][j].mul(c);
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
            let mut g = self.g;
            for gi in g.iter_mut() {
                let m = gi.mag();
                *gi = Interval::new(-m, m);
            }
            Jet2::broken(v, g, &[self])
        }
    }
    fn sign(&self) -> Self {
        let v = self.v.sign();
        if v.is_point() {
            Jet2::from_interval(v)
        } else {
            Jet2::broken(v, Jet2::jump_g(&[self]), &[self])
        }
    }
    fn floor(&self) -> Self {
        let v = self.v.floor();
        if v.is_point() {
            Jet2::from_interval(v)
        } else {
            Jet2::broken(v, Jet2::jump_g(&[self]), &[self])
        }
    }
    fn ceil(&self) -> Self {
        let v = self.v.ceil();
        if v.is_point() {
            Jet2::from_interval(v)
        } else {
            Jet2::broken(v, Jet2::jump_g(&[self]), &[self])
        }
    }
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
        let mut r = *self;
        r.v = self.v.scale(c);
        for i in 0..N {
            r.g[i] = self.g[i].scale(c);
            for j in i..N {
                r.h[i][j] = self.h[i][j].scale(c);
            }
        }
        r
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
            let mut g = self.g;
            for gi in g.iter_mut() {
                *gi = gi.hull(&Interval::ZERO);
            }
            Jet2::broken(v, g, &[self])
        }
    }
    fn jump(v: Interval, deps: &[Self]) -> Self {
        let refs: Vec<&Self> = deps.iter().collect();
        Jet2::broken(v, Jet2::jump_g(&refs), &refs)
    }
}

#[cfg(test)]
mod enclosure_tests {
    use super::*;
    use ts_model::expr::Expr;

    /// Every operation, with arguments kept inside its domain by the expression itself.
    const EXPRS: &[&str] = &[
        "x + u",
        "x - u",
        "x * u",
        "x / (u^2 + 1)",
        "-x",
        "x^2",
        "x^3",
        "u^-2 + x",
        "pow(x^2 + 1, u)",
        "abs(x)^1.5",
        "sin(x * 1.7 + u)",
        "cos(x - u)",
        "tan(x / 2)",
        "asin(x / 4)",
        "acos(u / 4)",
        "atan(x * u)",
        "sinh(x)",
        "cosh(u)",
        "tanh(x + u)",
        "exp(x - u)",
        "ln(x^2 + 0.5)",
        "log10(u^2 + 0.1)",
        "sqrt(abs(x) + 0.1)",
        "abs(x - u)",
        "sign(x - u)",
        "floor(x)",
        "ceil(u)",
        "atan2(x, u)",
        "min(x, u)",
        "max(x, -u, 0.5)",
        "(sin(x) + 1) / 2 * (1 - tanh(u)) / 2",
        "x * sin(x) - u * cos(x) + exp(-x^2)",
    ];

    struct Lcg(u64);
    impl Lcg {
        fn next(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    fn within(x: f64, i: &Interval, tol: f64) -> bool {
        i.lo - tol * (1.0 + i.lo.abs()) <= x && x <= i.hi + tol * (1.0 + i.hi.abs())
    }

    #[test]
    fn enclosures_contain_point_values_gradients_and_hessians() {
        let mut rng = Lcg(12345);
        let mut stack_i = Vec::new();
        let mut stack_d = Vec::new();
        let mut stack_j = Vec::new();
        let mut checked = 0usize;
        for src in EXPRS {
            let e = Expr::parse(src, &["x", "u"]).unwrap();
            let f = |p: [f64; 2]| e.eval(&p);
            for _ in 0..300 {
                let c = [rng.next() * 6.0 - 3.0, rng.next() * 6.0 - 3.0];
                let w = [rng.next().powi(3) * 2.0, rng.next().powi(3) * 2.0];
                let bx = [
                    Interval::new(c[0] - w[0], c[0] + w[0]),
                    Interval::new(c[1] - w[1], c[1] + w[1]),
                ];
                let vi = e.eval_with(&bx, &mut stack_i);
                let vd = e.eval_with(
                    &[Dual::<2>::var(bx[0], 0), Dual::<2>::var(bx[1], 1)],
                    &mut stack_d,
                );
                let vj = e.eval_with(
                    &[Jet2::<2>::var(bx[0], 0), Jet2::<2>::var(bx[1], 1)],
                    &mut stack_j,
                );
                for _ in 0..5 {
                    let p = [
                        (bx[0].lo + rng.next() * (bx[0].hi - bx[0].lo)).clamp(bx[0].lo, bx[0].hi),
                        (bx[1].lo + rng.next() * (bx[1].hi - bx[1].lo)).clamp(bx[1].lo, bx[1].hi),
                    ];
                    let v = f(p);
                    if !v.is_finite() {
                        continue;
                    }
                    for enc in [vi, vd.v, vj.v] {
                        assert!(
                            enc.is_nan() || enc.contains(v),
                            "{src} at {p:?} in {bx:?}: {v} not in {enc:?}"
                        );
                    }
                    // Gradient and Hessian by central differences (kept away from the box edge
                    // and only where the function is smooth enough for them to be accurate).
                    let h = 1e-5;
                    let inside =
                        (0..2).all(|k| p[k] - 2.0 * h >= bx[k].lo && p[k] + 2.0 * h <= bx[k].hi);
                    if !inside {
                        continue;
                    }
                    let at = |dx: f64, du: f64| f([p[0] + dx, p[1] + du]);
                    let g = [
                        (at(h, 0.0) - at(-h, 0.0)) / (2.0 * h),
                        (at(0.0, h) - at(0.0, -h)) / (2.0 * h),
                    ];
                    if !(g[0].is_finite() && g[1].is_finite())
                        || g[0].abs() > 1e4
                        || g[1].abs() > 1e4
                    {
                        continue;
                    }
                    for k in 0..2 {
                        if !vd.g[k].is_nan() {
                            assert!(
                                within(g[k], &vd.g[k], 1e-4),
                                "{src}: d/d{k} = {} not in {:?} at {p:?} in {bx:?}",
                                g[k],
                                vd.g[k]
                            );
                        }
                        if !vj.g[k].is_nan() {
                            assert!(
                                within(g[k], &vj.g[k], 1e-4),
                                "{src}: jet d/d{k} = {} not in {:?}",
                                g[k],
                                vj.g[k]
                            );
                        }
                    }
                    let hh = 1e-3;
                    let inside2 =
                        (0..2).all(|k| p[k] - 2.0 * hh >= bx[k].lo && p[k] + 2.0 * hh <= bx[k].hi);
                    if inside2 {
                        let a = |dx: f64, du: f64| f([p[0] + dx, p[1] + du]);
                        let hxx = (a(hh, 0.0) - 2.0 * a(0.0, 0.0) + a(-hh, 0.0)) / (hh * hh);
                        let huu = (a(0.0, hh) - 2.0 * a(0.0, 0.0) + a(0.0, -hh)) / (hh * hh);
                        let hxu =
                            (a(hh, hh) - a(hh, -hh) - a(-hh, hh) + a(-hh, -hh)) / (4.0 * hh * hh);
                        for (val, (i, j)) in [(hxx, (0, 0)), (huu, (1, 1)), (hxu, (0, 1))] {
                            let enc = vj.hess(i, j);
                            if val.is_finite() && val.abs() < 1e3 && !enc.is_nan() {
                                assert!(
                                    within(val, &enc, 1e-2),
                                    "{src}: H{i}{j} = {val} not in {enc:?} at {p:?} in {bx:?}"
                                );
                            }
                        }
                    }
                    checked += 1;
                }
            }
        }
        assert!(checked > 10_000, "{checked}");
    }

    #[test]
    fn point_evaluations_contain_the_f64_result() {
        let mut rng = Lcg(777);
        let mut stack = Vec::new();
        for src in EXPRS {
            let e = Expr::parse(src, &["x", "u"]).unwrap();
            for _ in 0..500 {
                let p = [rng.next() * 6.0 - 3.0, rng.next() * 6.0 - 3.0];
                let v = e.eval(&p);
                let enc = e.eval_with(&[Interval::point(p[0]), Interval::point(p[1])], &mut stack);
                if v.is_finite() && !enc.is_nan() {
                    assert!(enc.contains(v), "{src} at {p:?}: {v} not in {enc:?}");
                    assert!(
                        enc.hi - enc.lo <= 1e-12 * (1.0 + v.abs()),
                        "{src} at {p:?}: {enc:?} too wide"
                    );
                }
            }
        }
    }
}
