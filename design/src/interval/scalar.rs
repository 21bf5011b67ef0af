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

/// Each operation of [`ExprScalar`] is the [`Interval`] method of the same name.
macro_rules! forward_to_interval {
    (unary: $($u:ident),*; binary: $($b:ident),* $(,)?) => {
        impl ExprScalar for Interval {
            fn constant(c: f64) -> Self {
                Interval::point(c)
            }
            $(fn $u(&self) -> Self {
                Interval::$u(self)
            })*
            $(fn $b(&self, b: &Self) -> Self {
                Interval::$b(self, b)
            })*
        }
    };
}

forward_to_interval! {
    unary: neg, sin, cos, tan, asin, acos, atan, sinh, cosh, tanh, exp, ln, log10, sqrt, abs,
        sign, floor, ceil;
    binary: add, sub, mul, div, pow, atan2, min, max,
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
