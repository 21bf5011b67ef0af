//! Expressions of model files ("(sin(z) + 1) / 2"), compiled once to a small stack program.
//!
//! Evaluation allocates nothing, so it can run inside an FMU's doStep.
// TODO(expr helper): parser, compiler, evaluator, tests.

use std::fmt;

/// A compiled expression over a fixed list of variable names.
#[derive(Clone)]
pub struct Expr {
    source: String,
}

impl fmt::Debug for Expr {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Expr({:?})", self.source)
    }
}

/// Why an expression failed to compile.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{message} at column {column} in \"{source_text}\"")]
pub struct ExprError {
    pub source_text: String,
    pub column: usize,
    pub message: String,
}

impl Expr {
    /// Compile `source`; `vars[k]` is the name of the k-th value passed to [`Expr::eval`].
    pub fn parse(source: &str, vars: &[&str]) -> Result<Expr, ExprError> {
        let _ = vars;
        Ok(Expr { source: source.to_string() })
    }

    /// Evaluate with `values[k]` bound to the k-th variable name given at parse time.
    pub fn eval(&self, values: &[f64]) -> f64 {
        let _ = values;
        todo!()
    }

    pub fn source(&self) -> &str {
        &self.source
    }
}
