//! Evaluation over any scalar type ([`ExprScalar`]): f64 here, intervals in the design crate.

use super::functions::{Bin, Un};
use super::{Expr, Op};

/// The operations a scalar type needs for [`Expr::eval_with`]: f64 here, intervals and
/// interval duals in the design crate (rigorous bounds). Semantics follow [`Expr::eval`].
#[allow(missing_docs)] // Each method is the f64 function of the same name ([`Expr::eval`]).
pub trait ExprScalar: Clone {
    fn constant(c: f64) -> Self;
    fn neg(&self) -> Self;
    fn add(&self, b: &Self) -> Self;
    fn sub(&self, b: &Self) -> Self;
    fn mul(&self, b: &Self) -> Self;
    fn div(&self, b: &Self) -> Self;
    fn pow(&self, b: &Self) -> Self;
    fn atan2(&self, b: &Self) -> Self;
    fn min(&self, b: &Self) -> Self;
    fn max(&self, b: &Self) -> Self;
    fn sin(&self) -> Self;
    fn cos(&self) -> Self;
    fn tan(&self) -> Self;
    fn asin(&self) -> Self;
    fn acos(&self) -> Self;
    fn atan(&self) -> Self;
    fn sinh(&self) -> Self;
    fn cosh(&self) -> Self;
    fn tanh(&self) -> Self;
    fn exp(&self) -> Self;
    fn ln(&self) -> Self;
    fn log10(&self) -> Self;
    fn sqrt(&self) -> Self;
    fn abs(&self) -> Self;
    /// Mathematical sign (sign(0) = 0).
    fn sign(&self) -> Self;
    fn floor(&self) -> Self;
    fn ceil(&self) -> Self;
}

/// The f64 implementation and the dispatch from [`Un`] and [`Bin`] to [`ExprScalar`], written
/// from one list of (method, operator) pairs so that a new function is one entry.
macro_rules! expr_ops {
    (unary: $($u:ident $U:ident),*; binary: $($b:ident $B:ident),* $(,)?) => {
        impl ExprScalar for f64 {
            fn constant(c: f64) -> Self {
                c
            }
            $(fn $u(&self) -> Self {
                Un::$U.apply(*self)
            })*
            $(fn $b(&self, b: &Self) -> Self {
                Bin::$B.apply(*self, *b)
            })*
        }

        impl Un {
            pub(super) fn apply_to<T: ExprScalar>(self, a: &T) -> T {
                match self {
                    $(Un::$U => a.$u(),)*
                }
            }
        }

        impl Bin {
            pub(super) fn apply_to<T: ExprScalar>(self, a: &T, b: &T) -> T {
                match self {
                    $(Bin::$B => a.$b(b),)*
                }
            }
        }
    };
}

expr_ops! {
    unary: neg Neg, sin Sin, cos Cos, tan Tan, asin Asin, acos Acos, atan Atan, sinh Sinh,
        cosh Cosh, tanh Tanh, exp Exp, ln Ln, log10 Log10, sqrt Sqrt, abs Abs, sign Sign,
        floor Floor, ceil Ceil;
    binary: add Add, sub Sub, mul Mul, div Div, pow Pow, atan2 Atan2, min Min, max Max,
}

impl Expr {
    /// Evaluate over any [`ExprScalar`] (intervals, interval duals): runs the folded postfix
    /// program on `stack` (cleared, reused by the caller so nothing is allocated once it has
    /// grown). A variable without a value reads as `T::constant(NaN)`. The f64 path
    /// [`Expr::eval`] is separate and unchanged.
    pub fn eval_with<T: ExprScalar>(&self, vars: &[T], stack: &mut Vec<T>) -> T {
        stack.clear();
        for op in &self.ops {
            match *op {
                Op::Const(c) => stack.push(T::constant(c)),
                Op::Var(k) => stack.push(match vars.get(k) {
                    Some(v) => v.clone(),
                    None => T::constant(f64::NAN),
                }),
                Op::Un(f) => {
                    // `stack_depth` proved every operator finds its operands.
                    let a = stack.pop().expect("checked program");
                    stack.push(f.apply_to(&a));
                }
                Op::Bin(f) => {
                    let b = stack.pop().expect("checked program");
                    let a = stack.pop().expect("checked program");
                    stack.push(f.apply_to(&a, &b));
                }
            }
        }
        stack.pop().unwrap_or_else(|| T::constant(f64::NAN))
    }
}
