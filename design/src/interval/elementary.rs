//! Elementary functions of an [`Interval`]: libm results widened by [`LIBM_ULPS`], the extrema
//! of the periodic functions found, powers by directed products.

use super::round::{down, mul_bounds, up, LIBM_ULPS, PI2_HI, PI2_LO, PI_HI, PI_LO};
use super::Interval;
use ts_model::expr::ExprScalar;

impl Interval {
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
        self.logarithm(f64::ln)
    }

    pub fn log10(&self) -> Interval {
        self.logarithm(f64::log10)
    }

    /// `log` (ln or log10) over its domain x >= 0, exactly 0 at the point 1.
    fn logarithm(&self, log: fn(f64) -> f64) -> Interval {
        if self.is_nan() || self.lo < 0.0 {
            return Interval::NAN;
        }
        if self.lo == 1.0 && self.hi == 1.0 {
            return Interval::ZERO;
        }
        self.increasing(log, f64::NEG_INFINITY, f64::INFINITY)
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
        self.endpoint_wise(b, f64::min, f64::min)
    }

    pub fn max(&self, b: &Interval) -> Interval {
        self.endpoint_wise(b, f64::max, f64::max)
    }

    /// The exponent as an integer if it is a point with an integer value (|n| <= 1024).
    pub(super) fn as_integer(&self) -> Option<i32> {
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
    pub(super) fn atan2_smooth(&self, b: &Interval) -> bool {
        b.lo > 0.0 || self.lo > 0.0 || self.hi < 0.0
    }
}
