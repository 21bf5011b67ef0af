//! Expressions of model files ("(sin(z) + 1) / 2"), compiled once to a small stack program.
//!
//! Evaluation allocates nothing (the value stack is a fixed array on the call stack), so it can
//! run inside an FMU's doStep. Parsing never panics: every input string either compiles or gives
//! an [`ExprError`] with a column.
//!
//! Grammar (usual precedence; `^` is right-associative and binds tighter than unary minus, so
//! `-x^2 = -(x^2)` and `2^-1 = 0.5`):
//! ```text
//! expr    := term (('+' | '-') term)*
//! term    := unary (('*' | '/') unary)*
//! unary   := ('-' | '+') unary | power
//! power   := primary ('^' unary)?
//! primary := number | name | name '(' expr (',' expr)* ')' | '(' expr ')'
//! ```

use std::fmt;

/// Values the evaluation stack holds; expressions that need more are rejected at parse time.
pub const STACK_SIZE: usize = 32;

/// Parenthesis / unary nesting the parser accepts (guards its recursion).
pub const MAX_NESTING: usize = 64;

/// Most operands (numbers and names) one expression may have: a 1M-term expression still
/// compiles (in linear time, about 1 s), a larger one is refused before it is parsed. Every
/// evaluation costs its length, in an FMU sub-step as much as anywhere.
pub const MAX_OPERANDS: usize = 1 << 20;

/// Most characters one expression may have (a 1M-term sum of short names is about 5M).
pub const MAX_CHARS: usize = 16 << 20;

/// Characters of the source an error message quotes; a longer source is shown around the column.
const QUOTE_CHARS: usize = 60;

/// Built-in constants; a variable of the same name shadows them.
pub const CONSTANTS: &[(&str, f64)] = &[("pi", std::f64::consts::PI), ("e", std::f64::consts::E)];

mod functions;
mod lex;
mod lower;
mod parse;
mod program;
mod scalar;

pub use functions::{is_identifier, is_reserved};
pub use program::{Program, ProgramError};
pub use scalar::ExprScalar;

use functions::{Bin, Un};
use lex::{lex, Tok};
use lower::{lower, Ins, CACHE_SIZE};
use parse::{stack_depth, Parser};

#[derive(Debug, Clone, Copy, PartialEq)]
enum Op {
    Const(f64),
    Var(usize),
    Un(Un),
    Bin(Bin),
}

/// A compiled expression over a fixed list of variable names.
#[derive(Clone)]
pub struct Expr {
    source: String,
    /// The folded postfix program (for introspection) and its fused form that `eval` runs.
    ops: Vec<Op>,
    code: Vec<Ins>,
    names: Vec<String>,
    /// Indices (into `names`) of the variables the expression reads, sorted, unique.
    used: Vec<usize>,
    depth: usize,
}

impl fmt::Debug for Expr {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Expr({:?})", self.source)
    }
}

/// Why an expression failed to compile. Displayed on one line; a long source is quoted only
/// around the column.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{message} at column {column} in \"{}\"", quote(source_text, *column))]
pub struct ExprError {
    /// The expression's text.
    pub source_text: String,
    /// 1-based character column.
    pub column: usize,
    /// What is wrong.
    pub message: String,
}

/// `src`, or for a long one the [`QUOTE_CHARS`] characters around `column` with "..." marks.
fn quote(src: &str, column: usize) -> String {
    if src.len() <= QUOTE_CHARS {
        return src.to_string();
    }
    let start = column.saturating_sub(QUOTE_CHARS / 2 + 1);
    let part: String = src.chars().skip(start).take(QUOTE_CHARS).collect();
    let head = if start > 0 { "..." } else { "" };
    let tail = if src.chars().nth(start + QUOTE_CHARS).is_some() {
        "..."
    } else {
        ""
    };
    format!("{head}{part}{tail}")
}

impl Expr {
    /// Compile `source`; `vars[k]` is the name of the k-th value passed to [`Expr::eval`].
    pub fn parse(source: &str, vars: &[&str]) -> Result<Expr, ExprError> {
        let err = |column: usize, message: String| ExprError {
            source_text: source.to_string(),
            column,
            message,
        };
        let tokens = lex(source).map_err(|(c, m)| err(c, m))?;
        let mut p = Parser {
            tokens: &tokens,
            pos: 0,
            vars,
            ops: Vec::new(),
            cols: Vec::new(),
            nesting: 0,
        };
        p.expr().map_err(|(c, m)| err(c, m))?;
        if let Some(t) = tokens.get(p.pos) {
            let what = match t.tok {
                Tok::RParen => "unmatched ')'".to_string(),
                _ => format!(
                    "unexpected {} after a complete expression",
                    t.tok.describe()
                ),
            };
            return Err(err(t.col, what));
        }
        let depth = stack_depth(&p.ops, &p.cols).map_err(|(c, m)| err(c, m))?;
        let mut used: Vec<usize> = p
            .ops
            .iter()
            .filter_map(|op| match op {
                Op::Var(k) => Some(*k),
                _ => None,
            })
            .collect();
        used.sort_unstable();
        used.dedup();
        Ok(Expr {
            source: source.to_string(),
            code: lower(&p.ops),
            ops: p.ops,
            names: vars.iter().map(|s| s.to_string()).collect(),
            used,
            depth,
        })
    }

    /// Evaluate with `values[k]` bound to the k-th variable name given at parse time.
    ///
    /// Allocation-free. A variable without a value (`values` too short) reads as NaN.
    pub fn eval(&self, values: &[f64]) -> f64 {
        // Top of stack lives in `top`; `stack[..sp]` holds the values below it. `stack_depth`
        // proved at parse time that sp < STACK_SIZE and that every operator finds its
        // operands, so the indexing below cannot fail.
        let mut stack = [0.0f64; STACK_SIZE];
        let mut sp = 0usize;
        let mut top = f64::NAN;
        let mut cache = [0.0f64; CACHE_SIZE];
        let var = |k: usize| values.get(k).copied().unwrap_or(f64::NAN);
        for ins in &self.code {
            match *ins {
                Ins::Const(c) => {
                    stack[sp] = top;
                    sp += 1;
                    top = c;
                }
                Ins::Var(k) => {
                    stack[sp] = top;
                    sp += 1;
                    top = var(k);
                }
                Ins::Neg => top = -top,
                Ins::Un(f) => top = f.apply(top),
                Ins::Add => {
                    sp -= 1;
                    top += stack[sp];
                }
                Ins::Sub => {
                    sp -= 1;
                    top = stack[sp] - top;
                }
                Ins::Mul => {
                    sp -= 1;
                    top *= stack[sp];
                }
                Ins::Div => {
                    sp -= 1;
                    top = stack[sp] / top;
                }
                Ins::Bin(f) => {
                    sp -= 1;
                    top = f.apply(stack[sp], top);
                }
                Ins::AddC(c) => top += c,
                Ins::SubC(c) => top -= c,
                Ins::MulC(c) => top *= c,
                Ins::DivC(c) => top /= c,
                Ins::BinC(f, c) => top = f.apply(top, c),
                Ins::AddV(k) => top += var(k),
                Ins::SubV(k) => top -= var(k),
                Ins::MulV(k) => top *= var(k),
                Ins::DivV(k) => top /= var(k),
                Ins::BinV(f, k) => top = f.apply(top, var(k)),
                Ins::UnV(f, k) => {
                    stack[sp] = top;
                    sp += 1;
                    top = f.apply(var(k));
                }
                // `lower` emits each slot's store before its loads (the program is straight-line).
                Ins::UnVStore(f, k, slot) => {
                    stack[sp] = top;
                    sp += 1;
                    top = f.apply(var(k));
                    cache[slot] = top;
                }
                Ins::Load(slot) => {
                    stack[sp] = top;
                    sp += 1;
                    top = cache[slot];
                }
            }
        }
        top
    }

    /// The source text.
    pub fn source(&self) -> &str {
        &self.source
    }

    /// The variable names given at parse time (the order of [`Expr::eval`]'s values).
    pub fn variables(&self) -> &[String] {
        &self.names
    }

    /// Indices of the variables the expression actually reads (after constant folding), sorted.
    pub fn used_indices(&self) -> &[usize] {
        &self.used
    }

    /// Names of the variables the expression actually reads, in parse-time order.
    pub fn variables_used(&self) -> Vec<&str> {
        self.used.iter().map(|&k| self.names[k].as_str()).collect()
    }

    /// The value if the expression folded to a constant.
    pub fn constant(&self) -> Option<f64> {
        match self.ops.as_slice() {
            [Op::Const(c)] => Some(*c),
            _ => None,
        }
    }

    /// Instructions `eval` runs (after constant folding and operand fusion).
    pub fn program_len(&self) -> usize {
        self.code.len()
    }

    /// Evaluation stack slots the program needs (at most [`STACK_SIZE`]).
    pub fn stack_depth(&self) -> usize {
        self.depth
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ev(src: &str, vars: &[&str], vals: &[f64]) -> f64 {
        Expr::parse(src, vars).unwrap().eval(vals)
    }

    #[test]
    fn folding_leaves_one_constant() {
        let e = Expr::parse("2 * (3 + 4) ^ 2 - sin(0) + pi", &[]).unwrap();
        assert_eq!(e.program_len(), 1);
        assert_eq!(e.constant(), Some(98.0 + std::f64::consts::PI));
    }

    #[test]
    fn folding_keeps_variable_parts() {
        // (1+2) folds, x * 3 stays: Var, MulC(3) after fusion.
        let e = Expr::parse("x * (1 + 2)", &["x"]).unwrap();
        assert_eq!(e.program_len(), 2);
        assert_eq!(e.eval(&[2.0]), 6.0);
    }

    #[test]
    fn variadic_min_max_use_two_slots() {
        let e = Expr::parse("max(a, b, c, a, b, c, a)", &["a", "b", "c"]).unwrap();
        assert_eq!(e.stack_depth(), 2);
        assert_eq!(e.eval(&[1.0, 5.0, 3.0]), 5.0);
    }

    #[test]
    fn repeated_function_of_a_variable_is_computed_once() {
        let e = Expr::parse("sin(x) * u - sin(x) + sin(x) / 2 + cos(x)", &["x", "u"]).unwrap();
        let stores = e
            .code
            .iter()
            .filter(|i| matches!(i, Ins::UnVStore(Un::Sin, 0, _)))
            .count();
        let loads = e.code.iter().filter(|i| matches!(i, Ins::Load(_))).count();
        let once = e
            .code
            .iter()
            .filter(|i| matches!(i, Ins::UnV(Un::Cos, 0)))
            .count();
        assert_eq!((stores, loads, once), (1, 2, 1));
        let (x, u) = (0.3f64, 2.0);
        let want = x.sin() * u - x.sin() + x.sin() / 2.0 + x.cos();
        assert_eq!(e.eval(&[x, u]), want);
    }

    #[test]
    fn stack_depth_is_exact() {
        // a + (b + (c + d)) pushes four values before the first add.
        let e = Expr::parse("a + (b + (c + d))", &["a", "b", "c", "d"]).unwrap();
        assert_eq!(e.stack_depth(), 4);
        assert_eq!(ev("a - (b - c)", &["a", "b", "c"], &[1.0, 2.0, 3.0]), 2.0);
    }
    #[test]
    fn generic_f64_path_matches_eval() {
        let srcs = [
            "sin(x) * u - sin(x) + sin(x) / 2 + cos(x)",
            "max(x, u, 0.5) - min(x, -u) + atan2(x, u) + pow(abs(x), 1.5)",
            "sign(x) + floor(u) + ceil(x * 3) + tanh(u) + sqrt(abs(u)) + exp(-x^2)",
            "ln(1 + x^2) + log10(2 + u^2) + asin(x / 4) + acos(u / 4) + atan(x) + sinh(u) + cosh(x) + tan(u / 3)",
        ];
        let mut stack = Vec::new();
        for src in srcs {
            let e = Expr::parse(src, &["x", "u"]).unwrap();
            for k in 0..50 {
                let x = -3.0 + 0.123 * k as f64;
                let u = 2.5 - 0.0971 * k as f64;
                let a = e.eval(&[x, u]);
                let b = e.eval_with(&[x, u], &mut stack);
                assert!(
                    a == b || (a.is_nan() && b.is_nan()),
                    "{src} at {x}, {u}: {a} vs {b}"
                );
            }
        }
    }
}
