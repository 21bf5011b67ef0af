//! [`IScalar`], the scalars the rigorous evaluator runs on, and its plain-interval form.

use super::Interval;
use ts_model::expr::ExprScalar;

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
