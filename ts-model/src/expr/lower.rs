//! Lowering: the checked postfix program to the fused instructions `eval` runs.

use super::functions::{Bin, Un};
use super::Op;

/// What `eval` runs: `Op`s with the top of stack in a register, the four arithmetic operators
/// dispatched directly, a constant or variable right operand fused into its operator
/// (`x * 2` is `Var(x), MulC(2)`), and `f(var)` fused and computed once per evaluation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Ins {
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
pub(super) const CACHE_SIZE: usize = 8;

/// Fuse and specialise a checked postfix program (same stack effect, never deeper).
pub(super) fn lower(ops: &[Op]) -> Vec<Ins> {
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
