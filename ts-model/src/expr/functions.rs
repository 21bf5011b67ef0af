//! The operators and functions of the expression language, and its names.

use super::CONSTANTS;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(super) enum Un {
    Neg,
    Sin,
    Cos,
    Tan,
    Asin,
    Acos,
    Atan,
    Sinh,
    Cosh,
    Tanh,
    Exp,
    Ln,
    Log10,
    Sqrt,
    Abs,
    Sign,
    Floor,
    Ceil,
}

impl Un {
    #[inline]
    pub(super) fn apply(self, x: f64) -> f64 {
        match self {
            Un::Neg => -x,
            Un::Sin => x.sin(),
            Un::Cos => x.cos(),
            Un::Tan => x.tan(),
            Un::Asin => x.asin(),
            Un::Acos => x.acos(),
            Un::Atan => x.atan(),
            Un::Sinh => x.sinh(),
            Un::Cosh => x.cosh(),
            Un::Tanh => x.tanh(),
            Un::Exp => x.exp(),
            Un::Ln => x.ln(),
            Un::Log10 => x.log10(),
            Un::Sqrt => x.sqrt(),
            Un::Abs => x.abs(),
            // Mathematical sign: sign(0) = 0 (f64::signum gives 1 for +0).
            Un::Sign => {
                if x > 0.0 {
                    1.0
                } else if x < 0.0 {
                    -1.0
                } else {
                    x
                }
            }
            Un::Floor => x.floor(),
            Un::Ceil => x.ceil(),
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(super) enum Bin {
    Add,
    Sub,
    Mul,
    Div,
    Pow,
    Atan2,
    Min,
    Max,
}

impl Bin {
    #[inline]
    pub(super) fn apply(self, a: f64, b: f64) -> f64 {
        match self {
            Bin::Add => a + b,
            Bin::Sub => a - b,
            Bin::Mul => a * b,
            Bin::Div => a / b,
            Bin::Pow => a.powf(b),
            Bin::Atan2 => a.atan2(b),
            // NaN propagates (f64::min would drop it and hide a bad value from validation).
            Bin::Min => {
                if a.is_nan() || b.is_nan() {
                    f64::NAN
                } else {
                    a.min(b)
                }
            }
            Bin::Max => {
                if a.is_nan() || b.is_nan() {
                    f64::NAN
                } else {
                    a.max(b)
                }
            }
        }
    }
}

/// Built-in function kinds; the kind fixes the accepted number of arguments.
#[derive(Clone, Copy)]
pub(super) enum Func {
    Un(Un),
    Bin(Bin),
    /// min / max: two or more arguments, folded pairwise.
    Variadic(Bin),
}

pub(super) const FUNCTIONS: &[(&str, Func)] = &[
    ("sin", Func::Un(Un::Sin)),
    ("cos", Func::Un(Un::Cos)),
    ("tan", Func::Un(Un::Tan)),
    ("asin", Func::Un(Un::Asin)),
    ("acos", Func::Un(Un::Acos)),
    ("atan", Func::Un(Un::Atan)),
    ("atan2", Func::Bin(Bin::Atan2)),
    ("sinh", Func::Un(Un::Sinh)),
    ("cosh", Func::Un(Un::Cosh)),
    ("tanh", Func::Un(Un::Tanh)),
    ("exp", Func::Un(Un::Exp)),
    ("ln", Func::Un(Un::Ln)),
    ("log", Func::Un(Un::Ln)),
    ("log10", Func::Un(Un::Log10)),
    ("sqrt", Func::Un(Un::Sqrt)),
    ("abs", Func::Un(Un::Abs)),
    ("sign", Func::Un(Un::Sign)),
    ("min", Func::Variadic(Bin::Min)),
    ("max", Func::Variadic(Bin::Max)),
    ("pow", Func::Bin(Bin::Pow)),
    ("floor", Func::Un(Un::Floor)),
    ("ceil", Func::Un(Un::Ceil)),
];

/// True if `name` is a built-in function or constant (model files must not use it as a name).
pub fn is_reserved(name: &str) -> bool {
    FUNCTIONS.iter().any(|(n, _)| *n == name) || CONSTANTS.iter().any(|(n, _)| *n == name)
}

/// True if `name` can be a variable name in an expression: `[A-Za-z_][A-Za-z0-9_]*`.
pub fn is_identifier(name: &str) -> bool {
    let mut chars = name.chars();
    match chars.next() {
        Some(c) if c.is_ascii_alphabetic() || c == '_' => {}
        _ => return false,
    }
    chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}
