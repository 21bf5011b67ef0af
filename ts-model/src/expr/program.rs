//! Several expressions over the same variables compiled into one register program, with common
//! subexpressions shared across all of them (sin(x2), used three times by (59)'s f1, f2, is
//! computed once per evaluation point).
//!
//! Each node of the folded postfix programs is hash-consed: a node that is the same function
//! of the same operands (constants compared by their bits) is one register. Every operator is
//! a pure function of its operands, so sharing a node changes no result: `Program` gives the
//! same f64, bit for bit, as each [`Expr::eval`] (a test below checks it on random points).
//! Evaluation runs the nodes in order over a register file owned by the program and allocates
//! nothing.

use super::functions::{Bin, Un};
use super::{Expr, Op};
use std::collections::HashMap;

/// Where a node's operand is before the registers are laid out.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
enum Src {
    Var(usize),
    Const(usize),
    Node(usize),
}

/// A node before layout (the key that shares equal nodes).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
enum Key {
    Un(Un, Src),
    Bin(Bin, Src, Src),
}

/// One instruction: writes the next register from earlier ones. The four arithmetic operators
/// and negation are dispatched directly, the other functions through `Un` / `Bin`.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Node {
    Neg(u32),
    Add(u32, u32),
    Sub(u32, u32),
    Mul(u32, u32),
    Div(u32, u32),
    Un(Un, u32),
    Bin(Bin, u32, u32),
}

/// Expressions over one list of variables, evaluated together ([`Program::run`]).
///
/// Registers: `[variables | constants | nodes]`; node i writes register
/// `n_vars + n_consts + i`.
#[derive(Debug, Clone)]
pub struct Program {
    names: Vec<String>,
    regs: Vec<f64>,
    first_node: usize,
    code: Vec<Node>,
    /// The register holding each expression's value.
    outputs: Vec<u32>,
}

/// Expressions that cannot share one program.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("expression {index} ({source_text:?}) has other variables than expression 0")]
pub struct ProgramError {
    /// Index of the first expression whose variable list differs.
    pub index: usize,
    /// Its source.
    pub source_text: String,
}

/// Hash-consing builder: one `Src` per distinct constant, variable and node.
#[derive(Default)]
struct Builder {
    consts: Vec<f64>,
    const_ids: HashMap<u64, usize>,
    nodes: Vec<Key>,
    node_ids: HashMap<Key, usize>,
}

impl Builder {
    fn constant(&mut self, c: f64) -> Src {
        let next = self.consts.len();
        let id = *self.const_ids.entry(c.to_bits()).or_insert(next);
        if id == next {
            self.consts.push(c);
        }
        Src::Const(id)
    }

    fn node(&mut self, key: Key) -> Src {
        let next = self.nodes.len();
        let id = *self.node_ids.entry(key).or_insert(next);
        if id == next {
            self.nodes.push(key);
        }
        Src::Node(id)
    }

    /// The root of one folded postfix program (checked at parse time: every operator finds
    /// its operands and one value is left).
    fn expr(&mut self, ops: &[Op]) -> Src {
        let mut stack: Vec<Src> = Vec::new();
        for op in ops {
            let s = match *op {
                Op::Const(c) => self.constant(c),
                Op::Var(k) => Src::Var(k),
                Op::Un(f) => {
                    let a = stack.pop().expect("checked program");
                    self.node(Key::Un(f, a))
                }
                Op::Bin(f) => {
                    let b = stack.pop().expect("checked program");
                    let a = stack.pop().expect("checked program");
                    self.node(Key::Bin(f, a, b))
                }
            };
            stack.push(s);
        }
        match stack.pop() {
            Some(s) => s,
            None => self.constant(f64::NAN),
        }
    }
}

impl Program {
    /// One program for `exprs`, which must all have been parsed with the same variable names.
    pub fn new(exprs: &[Expr]) -> Result<Program, ProgramError> {
        let names: Vec<String> = exprs.first().map(|e| e.names.clone()).unwrap_or_default();
        if let Some((index, e)) = exprs.iter().enumerate().find(|(_, e)| e.names != names) {
            return Err(ProgramError {
                index,
                source_text: e.source.clone(),
            });
        }
        let mut b = Builder::default();
        let roots: Vec<Src> = exprs.iter().map(|e| b.expr(&e.ops)).collect();
        let nvars = names.len();
        let first_node = nvars + b.consts.len();
        let reg = |s: Src| -> u32 {
            let r = match s {
                Src::Var(k) => k,
                Src::Const(j) => nvars + j,
                Src::Node(i) => first_node + i,
            };
            u32::try_from(r).expect("a program has fewer than 2^32 registers")
        };
        let code = b
            .nodes
            .iter()
            .map(|key| match *key {
                Key::Un(Un::Neg, a) => Node::Neg(reg(a)),
                Key::Un(f, a) => Node::Un(f, reg(a)),
                Key::Bin(f, a, c) => {
                    let (a, c) = (reg(a), reg(c));
                    match f {
                        Bin::Add => Node::Add(a, c),
                        Bin::Sub => Node::Sub(a, c),
                        Bin::Mul => Node::Mul(a, c),
                        Bin::Div => Node::Div(a, c),
                        _ => Node::Bin(f, a, c),
                    }
                }
            })
            .collect::<Vec<_>>();
        let mut regs = vec![f64::NAN; first_node + code.len()];
        regs[nvars..first_node].copy_from_slice(&b.consts);
        Ok(Program {
            names,
            regs,
            first_node,
            outputs: roots.into_iter().map(reg).collect(),
            code,
        })
    }

    /// The variable names (the order of [`Program::vars_mut`]).
    pub fn variables(&self) -> &[String] {
        &self.names
    }

    /// Number of expressions.
    pub fn len(&self) -> usize {
        self.outputs.len()
    }

    /// No expressions.
    pub fn is_empty(&self) -> bool {
        self.outputs.is_empty()
    }

    /// Instructions one [`Program::run`] executes (distinct nodes of all expressions).
    pub fn program_len(&self) -> usize {
        self.code.len()
    }

    /// The variables' values, read by the next [`Program::run`] (NaN until set).
    pub fn vars(&self) -> &[f64] {
        &self.regs[..self.names.len()]
    }

    /// The variables' values, to set before [`Program::run`].
    pub fn vars_mut(&mut self) -> &mut [f64] {
        let n = self.names.len();
        &mut self.regs[..n]
    }

    /// Evaluate every node at the current variables. Allocation-free.
    pub fn run(&mut self) {
        let Program {
            regs,
            code,
            first_node,
            ..
        } = self;
        // Node i reads only registers below its own (operands come first in the postfix order).
        for (dst, node) in (*first_node..).zip(code.iter()) {
            let r = |k: u32| regs[k as usize];
            let v = match *node {
                Node::Neg(a) => -r(a),
                Node::Add(a, b) => r(a) + r(b),
                Node::Sub(a, b) => r(a) - r(b),
                Node::Mul(a, b) => r(a) * r(b),
                Node::Div(a, b) => r(a) / r(b),
                Node::Un(f, a) => f.apply(r(a)),
                Node::Bin(f, a, b) => f.apply(r(a), r(b)),
            };
            regs[dst] = v;
        }
    }

    /// The value of expression `i` after the last [`Program::run`].
    pub fn value(&self, i: usize) -> f64 {
        self.regs[self.outputs[i] as usize]
    }

    /// Set the variables (a variable without a value reads as NaN, as in [`Expr::eval`]), run,
    /// and write expression i's value to `out[i]`.
    pub fn eval(&mut self, values: &[f64], out: &mut [f64]) {
        for (k, v) in self.vars_mut().iter_mut().enumerate() {
            *v = values.get(k).copied().unwrap_or(f64::NAN);
        }
        self.run();
        for (o, &reg) in out.iter_mut().zip(&self.outputs) {
            *o = self.regs[reg as usize];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// SplitMix64: reproducible points without a dependency.
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> u64 {
            self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let z = (self.0 ^ (self.0 >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            let z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            z ^ (z >> 31)
        }
        fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
            lo + (hi - lo) * (self.next() >> 11) as f64 / (1u64 << 53) as f64
        }
        fn pick<'a>(&mut self, items: &[&'a str]) -> &'a str {
            items[(self.next() % items.len() as u64) as usize]
        }
    }

    /// A random expression over x, u, c of about `depth` levels, with repeated subterms.
    fn random_expr(rng: &mut Rng, depth: usize) -> String {
        if depth == 0 {
            return rng
                .pick(&["x", "u", "c", "2", "0.5", "sin(x)", "pi"])
                .to_string();
        }
        let a = random_expr(rng, depth - 1);
        let b = random_expr(rng, depth - 1);
        match rng.next() % 10 {
            0 => format!("{a} + {b}"),
            1 => format!("({a}) - ({b})"),
            2 => format!("({a}) * ({b})"),
            3 => format!("({a}) / ({b})"),
            4 => format!("-({a}) ^ 2"),
            5 => format!(
                "{}({a})",
                rng.pick(&["sin", "cos", "tanh", "abs", "sign", "exp"])
            ),
            6 => format!("{}({a}, {b})", rng.pick(&["min", "max", "atan2", "pow"])),
            7 => format!("sqrt(abs({a})) + ln(1 + ({b})^2)"),
            8 => format!("({a}) * sin(x) - sin(x) / ({b})"),
            _ => format!("{a} + 3 * u - ({a})"),
        }
    }

    fn same(a: f64, b: f64) -> bool {
        a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
    }

    /// The program gives each expression's `Expr::eval` value bit for bit.
    fn check(sources: &[String], vars: &[&str], rng: &mut Rng, points: usize) {
        let exprs: Vec<Expr> = sources
            .iter()
            .map(|s| Expr::parse(s, vars).unwrap_or_else(|e| panic!("{s}: {e}")))
            .collect();
        let mut p = Program::new(&exprs).unwrap();
        let mut out = vec![0.0; exprs.len()];
        for _ in 0..points {
            let vals: Vec<f64> = vars.iter().map(|_| rng.uniform(-3.0, 3.0)).collect();
            p.eval(&vals, &mut out);
            for (e, o) in exprs.iter().zip(&out) {
                let want = e.eval(&vals);
                assert!(same(*o, want), "{} at {vals:?}: {o} vs {want}", e.source());
            }
        }
    }

    #[test]
    fn equals_eval_bit_for_bit_on_random_points() {
        let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
        let paper = [
            "-x1 + (3 + sin(x2)) / 2 * x2",
            "(3 - sin(x2)) / 2 * x1 + 6 * x2 - 2 * sin(x2) * x2 + 2 * u - sin(x2) * u",
            "c * x2",
        ]
        .map(String::from);
        check(&paper, &["x1", "x2", "u", "c"], &mut rng, 2000);
        for _ in 0..200 {
            let depth = 1 + (rng.next() % 5) as usize;
            let n = 1 + (rng.next() % 4) as usize;
            let srcs: Vec<String> = (0..n).map(|_| random_expr(&mut rng, depth)).collect();
            check(&srcs, &["x", "u", "c"], &mut rng, 50);
        }
    }

    #[test]
    fn common_subexpressions_are_computed_once() {
        let exprs: Vec<Expr> = [
            "-x1 + (3 + sin(x2)) / 2 * x2",
            "(3 - sin(x2)) / 2 * x1 + 6 * x2 - 2 * sin(x2) * x2 + 2 * u - sin(x2) * u",
        ]
        .iter()
        .map(|s| Expr::parse(s, &["x1", "x2", "u"]).unwrap())
        .collect();
        let p = Program::new(&exprs).unwrap();
        let sines = p
            .code
            .iter()
            .filter(|n| matches!(n, Node::Un(Un::Sin, _)))
            .count();
        assert_eq!(sines, 1);
        // f1: neg, +, /, *, + ; f2: -, /, *, 6*x2, +, 2*s, *x2, -, 2*u, +, s*u, - (sin once).
        assert_eq!(p.program_len(), 1 + 5 + 12);
    }

    #[test]
    fn constant_and_bare_variable_expressions() {
        let exprs: Vec<Expr> = ["2 * 3", "u", "u + 0"]
            .iter()
            .map(|s| Expr::parse(s, &["x", "u"]).unwrap())
            .collect();
        let mut p = Program::new(&exprs).unwrap();
        let mut out = [0.0; 3];
        p.eval(&[1.0], &mut out); // u missing: NaN, as Expr::eval
        assert_eq!(out[0], 6.0);
        assert!(out[1].is_nan() && out[2].is_nan());
        p.eval(&[1.0, 4.0], &mut out);
        assert_eq!(out, [6.0, 4.0, 4.0]);
    }

    #[test]
    fn different_variable_lists_are_refused() {
        let a = Expr::parse("x", &["x"]).unwrap();
        let b = Expr::parse("x", &["x", "u"]).unwrap();
        let err = Program::new(&[a, b]).unwrap_err();
        assert_eq!(err.index, 1);
    }
}
