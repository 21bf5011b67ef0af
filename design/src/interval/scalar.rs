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
    /// A step function's result (sign, floor, ceil) with value `v`: a constant where `v` is one
    /// point, else one that may jump wherever `self` varies.
    fn piecewise_constant(&self, v: Interval) -> Self {
        if v.is_point() {
            Self::from_interval(v)
        } else {
            Self::jump(v, std::slice::from_ref(self))
        }
    }
}

/// sign, floor and ceil of a derivative-carrying scalar with value field `v`: piecewise
/// constant ([`IScalar::piecewise_constant`]).
macro_rules! step_functions {
    ($($f:ident),*) => {
        $(fn $f(&self) -> Self {
            self.piecewise_constant(self.v.$f())
        })*
    };
}
pub(super) use step_functions;

/// The gradient of |x| where x's enclosure straddles 0: each entry's hull with its negation.
pub(super) fn abs_kink_gradient<const N: usize>(g: &[Interval; N]) -> [Interval; N] {
    g.map(|gi| {
        let m = gi.mag();
        Interval::new(-m, m)
    })
}

/// The gradient of clamp(x, 0, 1) where x's enclosure holds a kink: each entry's hull with 0.
pub(super) fn clamp_kink_gradient<const N: usize>(g: &[Interval; N]) -> [Interval; N] {
    g.map(|gi| gi.hull(&Interval::ZERO))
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
