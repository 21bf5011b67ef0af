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

#[derive(Debug, Clone, Copy, PartialEq)]
enum Un {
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
    fn apply(self, x: f64) -> f64 {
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

#[derive(Debug, Clone, Copy, PartialEq)]
enum Bin {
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
    fn apply(self, a: f64, b: f64) -> f64 {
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
enum Func {
    Un(Un),
    Bin(Bin),
    /// min / max: two or more arguments, folded pairwise.
    Variadic(Bin),
}

const FUNCTIONS: &[(&str, Func)] = &[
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

#[derive(Debug, Clone, Copy, PartialEq)]
enum Op {
    Const(f64),
    Var(usize),
    Un(Un),
    Bin(Bin),
}

/// What `eval` runs: `Op`s with the top of stack in a register, the four arithmetic operators
/// dispatched directly, a constant or variable right operand fused into its operator
/// (`x * 2` is `Var(x), MulC(2)`), and `f(var)` fused and computed once per evaluation.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Ins {
    Const(f64),
    Var(usize),
    Neg,
    Un(Un),
    Add,
    Sub,
    Mul,
    Div,
    Bin(Bin),
    AddC(f64),
    SubC(f64),
    MulC(f64),
    DivC(f64),
    BinC(Bin, f64),
    AddV(usize),
    SubV(usize),
    MulV(usize),
    DivV(usize),
    BinV(Bin, usize),
    /// Push f(values[k]); with a slot, also keep it for the later `Load`s of the same f(var).
    UnV(Un, usize),
    UnVStore(Un, usize, usize),
    Load(usize),
}

/// Cache slots for repeated `f(var)` terms (sin(x2) three times in (59)'s f2).
const CACHE_SIZE: usize = 8;

/// Fuse and specialise a checked postfix program (same stack effect, never deeper).
fn lower(ops: &[Op]) -> Vec<Ins> {
    // f(var) terms that occur more than once get a cache slot: (f, k, slot, seen yet).
    let mut repeated: Vec<(Un, usize, usize, bool)> = Vec::new();
    let mut once: Vec<(Un, usize)> = Vec::new();
    for w in ops.windows(2) {
        if let [Op::Var(k), Op::Un(f)] = *w {
            if f == Un::Neg || repeated.iter().any(|r| (r.0, r.1) == (f, k)) {
                continue;
            }
            if once.contains(&(f, k)) {
                if repeated.len() < CACHE_SIZE {
                    repeated.push((f, k, repeated.len(), false));
                }
            } else {
                once.push((f, k));
            }
        }
    }
    let mut code: Vec<Ins> = Vec::with_capacity(ops.len());
    for op in ops {
        let ins = match *op {
            Op::Const(c) => Ins::Const(c),
            Op::Var(k) => Ins::Var(k),
            Op::Un(Un::Neg) => Ins::Neg,
            Op::Un(f) => match code.last().copied() {
                Some(Ins::Var(k)) => {
                    code.pop();
                    match repeated.iter_mut().find(|r| (r.0, r.1) == (f, k)) {
                        Some(r) if r.3 => Ins::Load(r.2),
                        Some(r) => {
                            r.3 = true;
                            Ins::UnVStore(f, k, r.2)
                        }
                        None => Ins::UnV(f, k),
                    }
                }
                _ => Ins::Un(f),
            },
            Op::Bin(f) => match code.last().copied() {
                // The right operand is exactly the value just pushed: fuse it.
                Some(Ins::Const(c)) => {
                    code.pop();
                    match f {
                        Bin::Add => Ins::AddC(c),
                        Bin::Sub => Ins::SubC(c),
                        Bin::Mul => Ins::MulC(c),
                        Bin::Div => Ins::DivC(c),
                        _ => Ins::BinC(f, c),
                    }
                }
                Some(Ins::Var(k)) => {
                    code.pop();
                    match f {
                        Bin::Add => Ins::AddV(k),
                        Bin::Sub => Ins::SubV(k),
                        Bin::Mul => Ins::MulV(k),
                        Bin::Div => Ins::DivV(k),
                        _ => Ins::BinV(f, k),
                    }
                }
                _ => match f {
                    Bin::Add => Ins::Add,
                    Bin::Sub => Ins::Sub,
                    Bin::Mul => Ins::Mul,
                    Bin::Div => Ins::Div,
                    _ => Ins::Bin(f),
                },
            },
        };
        code.push(ins);
    }
    code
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

/// The operations a scalar type needs for [`Expr::eval_with`]: f64 here, intervals and
/// interval duals in the design crate (rigorous bounds). Semantics follow [`Expr::eval`].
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
    fn apply_to<T: ExprScalar>(self, a: &T) -> T {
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
    fn apply_to<T: ExprScalar>(self, a: &T, b: &T) -> T {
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

// ---------------------------------------------------------------- lexer

#[derive(Debug, Clone, PartialEq)]
enum Tok {
    Num(f64),
    Ident(String),
    Plus,
    Minus,
    Star,
    Slash,
    Caret,
    LParen,
    RParen,
    Comma,
}

impl Tok {
    fn describe(&self) -> String {
        match self {
            Tok::Num(x) => format!("number {x}"),
            Tok::Ident(s) => format!("name '{s}'"),
            Tok::Plus => "'+'".into(),
            Tok::Minus => "'-'".into(),
            Tok::Star => "'*'".into(),
            Tok::Slash => "'/'".into(),
            Tok::Caret => "'^'".into(),
            Tok::LParen => "'('".into(),
            Tok::RParen => "')'".into(),
            Tok::Comma => "','".into(),
        }
    }
}

struct Token {
    tok: Tok,
    /// 1-based character column of the token's first character.
    col: usize,
    /// Column just after the token.
    end: usize,
}

type PErr = (usize, String);

/// Tokens of `src`, refusing more than [`MAX_CHARS`] characters or [`MAX_OPERANDS`] operands
/// before the parser sees them.
fn lex(src: &str) -> Result<Vec<Token>, PErr> {
    if src.len() > MAX_CHARS {
        return Err((
            1,
            format!(
                "expression has {} bytes, more than the {MAX_CHARS} accepted; split it",
                src.len()
            ),
        ));
    }
    let chars: Vec<char> = src.chars().collect();
    let mut out = Vec::new();
    let mut operands = 0usize;
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        let col = i + 1;
        if c.is_whitespace() {
            i += 1;
            continue;
        }
        let single = match c {
            '+' => Some(Tok::Plus),
            '-' => Some(Tok::Minus),
            '*' => Some(Tok::Star),
            '/' => Some(Tok::Slash),
            '^' => Some(Tok::Caret),
            '(' => Some(Tok::LParen),
            ')' => Some(Tok::RParen),
            ',' => Some(Tok::Comma),
            _ => None,
        };
        if let Some(tok) = single {
            out.push(Token {
                tok,
                col,
                end: col + 1,
            });
            i += 1;
        } else if c.is_ascii_digit() || c.is_ascii_alphabetic() || c == '.' || c == '_' {
            operands += 1;
            if operands > MAX_OPERANDS {
                return Err((
                    col,
                    format!(
                        "expression has more than {MAX_OPERANDS} operands (numbers and names); \
                         split it"
                    ),
                ));
            }
            let number = c.is_ascii_digit() || c == '.';
            i = if number {
                lex_number(&chars, i, &mut out)?
            } else {
                lex_name(&chars, i, &mut out)
            };
        } else {
            return Err((col, format!("unexpected character '{c}'")));
        }
    }
    Ok(out)
}

/// The number starting at `chars[i]`; returns the index after it.
fn lex_number(chars: &[char], mut i: usize, out: &mut Vec<Token>) -> Result<usize, PErr> {
    let (start, col) = (i, i + 1);
    while i < chars.len() && (chars[i].is_ascii_digit() || chars[i] == '.') {
        i += 1;
    }
    // Exponent only if a digit follows ("2e" alone would be 2 times the constant e
    // written without '*', which we do not accept either: report it as malformed).
    if i < chars.len() && (chars[i] == 'e' || chars[i] == 'E') {
        i += 1;
        if i < chars.len() && (chars[i] == '+' || chars[i] == '-') {
            i += 1;
        }
        while i < chars.len() && chars[i].is_ascii_digit() {
            i += 1;
        }
    }
    let text: String = chars[start..i].iter().collect();
    let value: f64 = text
        .parse()
        .map_err(|_| (col, format!("malformed number '{text}'")))?;
    if !value.is_finite() {
        return Err((col, format!("number '{text}' is out of range")));
    }
    out.push(Token {
        tok: Tok::Num(value),
        col,
        end: i + 1,
    });
    Ok(i)
}

/// The name starting at `chars[i]`; returns the index after it.
fn lex_name(chars: &[char], mut i: usize, out: &mut Vec<Token>) -> usize {
    let (start, col) = (i, i + 1);
    while i < chars.len() && (chars[i].is_ascii_alphanumeric() || chars[i] == '_') {
        i += 1;
    }
    out.push(Token {
        tok: Tok::Ident(chars[start..i].iter().collect()),
        col,
        end: i + 1,
    });
    i
}

// ---------------------------------------------------------------- parser + code generation

struct Parser<'a> {
    tokens: &'a [Token],
    pos: usize,
    vars: &'a [&'a str],
    ops: Vec<Op>,
    /// Source column per op (for the stack-depth error).
    cols: Vec<usize>,
    nesting: usize,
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

    fn expr(&mut self) -> Result<(), PErr> {
        self.term()?;
        loop {
            let (f, col) = match self.peek() {
                Some(Tok::Plus) => (Bin::Add, self.col()),
                Some(Tok::Minus) => (Bin::Sub, self.col()),
                _ => return Ok(()),
            };
            self.pos += 1;
            self.term()?;
            self.emit_bin(f, col);
        }
    }

    fn term(&mut self) -> Result<(), PErr> {
        self.unary()?;
        loop {
            let (f, col) = match self.peek() {
                Some(Tok::Star) => (Bin::Mul, self.col()),
                Some(Tok::Slash) => (Bin::Div, self.col()),
                _ => return Ok(()),
            };
            self.pos += 1;
            self.unary()?;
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
fn stack_depth(ops: &[Op], cols: &[usize]) -> Result<usize, PErr> {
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
