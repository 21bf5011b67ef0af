//! The degree of psi and xi in u, computed symbolically: when both are affine in u, every
//! norm the bounds take is convex in u and u runs over the vertices of U only.

use super::setup::{Bound, Setup};
use ts_model::expr::ExprScalar;

/// How an expression depends on u: not at all, affinely (coefficients in x), or otherwise.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Deg {
    Const,
    Affine,
    Other,
}

impl Deg {
    fn smooth(&self) -> Deg {
        if *self == Deg::Const {
            Deg::Const
        } else {
            Deg::Other
        }
    }
}

impl ExprScalar for Deg {
    fn constant(_: f64) -> Self {
        Deg::Const
    }
    fn neg(&self) -> Self {
        *self
    }
    fn add(&self, b: &Self) -> Self {
        (*self).max(*b)
    }
    fn sub(&self, b: &Self) -> Self {
        (*self).max(*b)
    }
    fn mul(&self, b: &Self) -> Self {
        match (*self, *b) {
            (Deg::Const, d) | (d, Deg::Const) => d,
            _ => Deg::Other,
        }
    }
    fn div(&self, b: &Self) -> Self {
        if *b == Deg::Const {
            *self
        } else {
            Deg::Other
        }
    }
    fn pow(&self, b: &Self) -> Self {
        Ord::max(*self, *b).smooth()
    }
    fn atan2(&self, b: &Self) -> Self {
        Ord::max(*self, *b).smooth()
    }
    fn min(&self, b: &Self) -> Self {
        Ord::max(*self, *b).smooth()
    }
    fn max(&self, b: &Self) -> Self {
        Ord::max(*self, *b).smooth()
    }
    fn sin(&self) -> Self {
        self.smooth()
    }
    fn cos(&self) -> Self {
        self.smooth()
    }
    fn tan(&self) -> Self {
        self.smooth()
    }
    fn asin(&self) -> Self {
        self.smooth()
    }
    fn acos(&self) -> Self {
        self.smooth()
    }
    fn atan(&self) -> Self {
        self.smooth()
    }
    fn sinh(&self) -> Self {
        self.smooth()
    }
    fn cosh(&self) -> Self {
        self.smooth()
    }
    fn tanh(&self) -> Self {
        self.smooth()
    }
    fn exp(&self) -> Self {
        self.smooth()
    }
    fn ln(&self) -> Self {
        self.smooth()
    }
    fn log10(&self) -> Self {
        self.smooth()
    }
    fn sqrt(&self) -> Self {
        self.smooth()
    }
    fn abs(&self) -> Self {
        self.smooth()
    }
    fn sign(&self) -> Self {
        self.smooth()
    }
    fn floor(&self) -> Self {
        self.smooth()
    }
    fn ceil(&self) -> Self {
        self.smooth()
    }
}

/// True when psi and xi are affine in u for every x (so their norms are convex in u).
pub(super) fn affine_in_u(st: &Setup) -> bool {
    let mut env = vec![Deg::Const; st.op + st.params.len()];
    for k in 0..st.nu {
        env[st.nx + k] = Deg::Affine;
    }
    let mut stack = Vec::new();
    let mut ev = |b: &Bound, env: &[Deg]| {
        let vals: Vec<Deg> = b.idx.iter().map(|&k| env[k]).collect();
        b.expr.eval_with(&vals, &mut stack)
    };
    for k in 0..st.premise.len() {
        env[st.oz + k] = ev(&st.premise[k], &env);
    }
    let h = st
        .member
        .iter()
        .map(|m| ev(m, &env))
        .max()
        .unwrap_or(Deg::Const)
        .smooth();
    let lin = if st.b.iter().any(|b| b.iter().any(|v| *v != 0.0)) {
        Deg::Affine
    } else {
        Deg::Const
    };
    let ts = h.mul(&lin);
    st.f.iter()
        .all(|f| Ord::max(ev(f, &env), ts) <= Deg::Affine)
        && st.xi.iter().all(|x| ev(x, &env) <= Deg::Affine)
}
