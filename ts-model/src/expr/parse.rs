//! The recursive-descent parser: tokens to a constant-folded postfix program.

use super::functions::{Bin, Func, Un, FUNCTIONS};
use super::lex::{PErr, Tok, Token};
use super::{Op, CONSTANTS, MAX_NESTING, STACK_SIZE};

pub(super) struct Parser<'a> {
    pub(super) tokens: &'a [Token],
    pub(super) pos: usize,
    pub(super) vars: &'a [&'a str],
    pub(super) ops: Vec<Op>,
    /// Source column per op (for the stack-depth error).
    pub(super) cols: Vec<usize>,
    pub(super) nesting: usize,
}

impl Parser<'_> {
    fn peek(&self) -> Option<&Tok> {
        self.tokens.get(self.pos).map(|t| &t.tok)
    }

    /// Column of the current token, or one past the end of the source.
    fn col(&self) -> usize {
        match self.tokens.get(self.pos) {
            Some(t) => t.col,
            None => self.tokens.last().map_or(1, |t| t.end),
        }
    }

    fn enter(&mut self) -> Result<(), PErr> {
        self.nesting += 1;
        if self.nesting > MAX_NESTING {
            return Err((
                self.col(),
                format!("expression nested deeper than {MAX_NESTING} levels"),
            ));
        }
        Ok(())
    }

    fn push(&mut self, op: Op, col: usize) {
        self.ops.push(op);
        self.cols.push(col);
    }

    /// Emit a unary operator, folding it into a constant operand.
    fn emit_un(&mut self, f: Un, col: usize) {
        if let Some(Op::Const(c)) = self.ops.last_mut() {
            *c = f.apply(*c);
        } else {
            self.push(Op::Un(f), col);
        }
    }

    /// Emit a binary operator, folding it when both operands are constants.
    fn emit_bin(&mut self, f: Bin, col: usize) {
        let n = self.ops.len();
        if n >= 2 {
            if let (Op::Const(a), Op::Const(b)) = (self.ops[n - 2], self.ops[n - 1]) {
                self.ops.truncate(n - 1);
                self.cols.truncate(n - 1);
                self.ops[n - 2] = Op::Const(f.apply(a, b));
                return;
            }
        }
        self.push(Op::Bin(f), col);
    }

    pub(super) fn expr(&mut self) -> Result<(), PErr> {
        self.left_assoc(Self::term, |t| match t {
            Tok::Plus => Some(Bin::Add),
            Tok::Minus => Some(Bin::Sub),
            _ => None,
        })
    }

    fn term(&mut self) -> Result<(), PErr> {
        self.left_assoc(Self::unary, |t| match t {
            Tok::Star => Some(Bin::Mul),
            Tok::Slash => Some(Bin::Div),
            _ => None,
        })
    }

    /// One left-associative precedence level: `operand (op operand)*`, `op` the tokens `of`
    /// maps to an operator.
    fn left_assoc(
        &mut self,
        operand: fn(&mut Self) -> Result<(), PErr>,
        of: fn(&Tok) -> Option<Bin>,
    ) -> Result<(), PErr> {
        operand(self)?;
        loop {
            let Some(f) = self.peek().and_then(of) else {
                return Ok(());
            };
            let col = self.col();
            self.pos += 1;
            operand(self)?;
            self.emit_bin(f, col);
        }
    }

    fn unary(&mut self) -> Result<(), PErr> {
        match self.peek() {
            Some(Tok::Minus) | Some(Tok::Plus) => {
                let neg = self.peek() == Some(&Tok::Minus);
                let col = self.col();
                self.pos += 1;
                self.enter()?;
                self.unary()?;
                self.nesting -= 1;
                if neg {
                    self.emit_un(Un::Neg, col);
                }
                Ok(())
            }
            _ => self.power(),
        }
    }

    fn power(&mut self) -> Result<(), PErr> {
        self.primary()?;
        if self.peek() == Some(&Tok::Caret) {
            let col = self.col();
            self.pos += 1;
            self.enter()?;
            self.unary()?; // right-associative: a^b^c = a^(b^c)
            self.nesting -= 1;
            self.emit_bin(Bin::Pow, col);
        }
        Ok(())
    }

    fn primary(&mut self) -> Result<(), PErr> {
        let col = self.col();
        let Some(tok) = self.peek().cloned() else {
            return Err((
                col,
                "expected a number, name or '(' but the expression ended".into(),
            ));
        };
        self.pos += 1;
        match tok {
            Tok::Num(x) => {
                self.push(Op::Const(x), col);
                Ok(())
            }
            Tok::LParen => {
                self.enter()?;
                self.expr()?;
                self.nesting -= 1;
                self.expect_close(col)
            }
            Tok::Ident(name) => {
                if self.peek() == Some(&Tok::LParen) {
                    self.call(&name, col)
                } else {
                    self.name(&name, col)
                }
            }
            other => Err((
                col,
                format!(
                    "expected a number, name or '(' but found {}",
                    other.describe()
                ),
            )),
        }
    }

    fn expect_close(&mut self, open_col: usize) -> Result<(), PErr> {
        if self.peek() == Some(&Tok::RParen) {
            self.pos += 1;
            Ok(())
        } else {
            let found = match self.peek() {
                Some(t) => format!("found {}", t.describe()),
                None => "the expression ended".into(),
            };
            Err((
                self.col(),
                format!("expected ')' to close '(' at column {open_col}, {found}"),
            ))
        }
    }

    fn name(&mut self, name: &str, col: usize) -> Result<(), PErr> {
        if let Some(k) = self.vars.iter().position(|v| *v == name) {
            self.push(Op::Var(k), col);
            return Ok(());
        }
        if let Some((_, v)) = CONSTANTS.iter().find(|(n, _)| *n == name) {
            self.push(Op::Const(*v), col);
            return Ok(());
        }
        if FUNCTIONS.iter().any(|(n, _)| *n == name) {
            return Err((
                col,
                format!("function '{name}' needs arguments: {name}(...)"),
            ));
        }
        let known = if self.vars.is_empty() {
            "no variables are allowed here".to_string()
        } else {
            format!("known variables: {}", self.vars.join(", "))
        };
        Err((col, format!("unknown variable '{name}' ({known})")))
    }

    fn call(&mut self, name: &str, col: usize) -> Result<(), PErr> {
        let Some(&(_, func)) = FUNCTIONS.iter().find(|(n, _)| *n == name) else {
            let known: Vec<&str> = FUNCTIONS.iter().map(|(n, _)| *n).collect();
            return Err((
                col,
                format!("unknown function '{name}' (known: {})", known.join(", ")),
            ));
        };
        let open_col = self.col();
        self.pos += 1; // '('
        self.enter()?;
        let mut nargs = 0usize;
        if self.peek() != Some(&Tok::RParen) {
            loop {
                self.expr()?;
                nargs += 1;
                // min/max fold pairwise as the arguments arrive: stack use stays at two.
                if let Func::Variadic(f) = func {
                    if nargs >= 2 {
                        self.emit_bin(f, col);
                    }
                }
                if self.peek() == Some(&Tok::Comma) {
                    self.pos += 1;
                } else {
                    break;
                }
            }
        }
        self.nesting -= 1;
        self.expect_close(open_col)?;
        let arity_err = |want: &str| {
            let s = if nargs == 1 { "" } else { "s" };
            Err((
                col,
                format!("{name} takes {want}, found {nargs} argument{s}"),
            ))
        };
        match func {
            Func::Un(f) if nargs == 1 => self.emit_un(f, col),
            Func::Un(_) => return arity_err("1 argument"),
            Func::Bin(f) if nargs == 2 => self.emit_bin(f, col),
            Func::Bin(_) => return arity_err("2 arguments"),
            Func::Variadic(_) if nargs >= 2 => {}
            Func::Variadic(_) => return arity_err("2 or more arguments"),
        }
        Ok(())
    }
}

/// Simulate the program's stack: check it is well formed and fits in [`STACK_SIZE`].
pub(super) fn stack_depth(ops: &[Op], cols: &[usize]) -> Result<usize, PErr> {
    let mut sp = 0usize;
    let mut max = 0usize;
    for (k, op) in ops.iter().enumerate() {
        let col = cols.get(k).copied().unwrap_or(1);
        match op {
            Op::Const(_) | Op::Var(_) => sp += 1,
            Op::Un(_) if sp >= 1 => {}
            Op::Bin(_) if sp >= 2 => sp -= 1,
            // Unreachable for programs the parser emits; kept as an error, not a panic.
            _ => return Err((col, "internal error: malformed program".into())),
        }
        if sp > STACK_SIZE {
            return Err((
                col,
                format!(
                    "expression needs more than {STACK_SIZE} evaluation stack slots; \
                     split it or reduce right-nested parentheses"
                ),
            ));
        }
        max = max.max(sp);
    }
    if sp != 1 {
        return Err((1, "internal error: malformed program".into()));
    }
    Ok(max)
}
