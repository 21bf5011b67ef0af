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

impl ExprScalar for f64 {
    fn constant(c: f64) -> Self {
        c
    }
    fn neg(&self) -> Self {
        Un::Neg.apply(*self)
    }
    fn add(&self, b: &Self) -> Self {
        Bin::Add.apply(*self, *b)
    }
    fn sub(&self, b: &Self) -> Self {
        Bin::Sub.apply(*self, *b)
    }
    fn mul(&self, b: &Self) -> Self {
        Bin::Mul.apply(*self, *b)
    }
    fn div(&self, b: &Self) -> Self {
        Bin::Div.apply(*self, *b)
    }
    fn pow(&self, b: &Self) -> Self {
        Bin::Pow.apply(*self, *b)
    }
    fn atan2(&self, b: &Self) -> Self {
        Bin::Atan2.apply(*self, *b)
    }
    fn min(&self, b: &Self) -> Self {
        Bin::Min.apply(*self, *b)
    }
    fn max(&self, b: &Self) -> Self {
        Bin::Max.apply(*self, *b)
    }
    fn sin(&self) -> Self {
        Un::Sin.apply(*self)
    }
    fn cos(&self) -> Self {
        Un::Cos.apply(*self)
    }
    fn tan(&self) -> Self {
        Un::Tan.apply(*self)
    }
    fn asin(&self) -> Self {
        Un::Asin.apply(*self)
    }
    fn acos(&self) -> Self {
        Un::Acos.apply(*self)
    }
    fn atan(&self) -> Self {
        Un::Atan.apply(*self)
    }
    fn sinh(&self) -> Self {
        Un::Sinh.apply(*self)
    }
    fn cosh(&self) -> Self {
        Un::Cosh.apply(*self)
    }
    fn tanh(&self) -> Self {
        Un::Tanh.apply(*self)
    }
    fn exp(&self) -> Self {
        Un::Exp.apply(*self)
    }
    fn ln(&self) -> Self {
        Un::Ln.apply(*self)
    }
    fn log10(&self) -> Self {
        Un::Log10.apply(*self)
    }
    fn sqrt(&self) -> Self {
        Un::Sqrt.apply(*self)
    }
    fn abs(&self) -> Self {
        Un::Abs.apply(*self)
    }
    fn sign(&self) -> Self {
        Un::Sign.apply(*self)
    }
    fn floor(&self) -> Self {
        Un::Floor.apply(*self)
    }
    fn ceil(&self) -> Self {
        Un::Ceil.apply(*self)
    }
}

impl Un {
    pub(super) fn apply_to<T: ExprScalar>(self, a: &T) -> T {
        match self {
            Un::Neg => a.neg(),
            Un::Sin => a.sin(),
            Un::Cos => a.cos(),
            Un::Tan => a.tan(),
            Un::Asin => a.asin(),
            Un::Acos => a.acos(),
            Un::Atan => a.atan(),
            Un::Sinh => a.sinh(),
            Un::Cosh => a.cosh(),
            Un::Tanh => a.tanh(),
            Un::Exp => a.exp(),
            Un::Ln => a.ln(),
            Un::Log10 => a.log10(),
            Un::Sqrt => a.sqrt(),
            Un::Abs => a.abs(),
            Un::Sign => a.sign(),
            Un::Floor => a.floor(),
            Un::Ceil => a.ceil(),
        }
    }
}

impl Bin {
    pub(super) fn apply_to<T: ExprScalar>(self, a: &T, b: &T) -> T {
        match self {
            Bin::Add => a.add(b),
            Bin::Sub => a.sub(b),
            Bin::Mul => a.mul(b),
            Bin::Div => a.div(b),
            Bin::Pow => a.pow(b),
            Bin::Atan2 => a.atan2(b),
            Bin::Min => a.min(b),
            Bin::Max => a.max(b),
        }
    }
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
