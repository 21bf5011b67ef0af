"""Model-file expressions ("(sin(z) + 1) / 2", `^` for power) parsed into sympy expressions.

Grammar (README of ts-model's expressions): usual precedence, `^` right-associative and binding
tighter than unary minus (`-x^2 = -(x^2)`, `2^-1 = 0.5`):

    expr    := term (('+' | '-') term)*
    term    := unary (('*' | '/') unary)*
    unary   := ('-' | '+') unary | power
    power   := primary ('^' unary)?
    primary := number | name | name '(' expr (',' expr)* ')' | '(' expr ')'

Every number becomes the exact rational value of the double nearest to it (what the tool
computes with), so symbolic identities (psi == 0) are decided for the model the doubles define.
"""
import operator
import re

import sympy as sp

_TOKEN = re.compile(r"\s*(?:(?P<num>(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)|(?P<name>[A-Za-z_][A-Za-z0-9_]*)|(?P<op>[-+*/^(),]))")


def exact(v):
    """The exact rational value of the double v."""
    return sp.Rational(float(v))


def _unary(f):
    return lambda args: f(*_arity(args, 1))


def _arity(args, n):
    if len(args) != n:
        raise ValueError(f"expected {n} argument(s), got {len(args)}")
    return args


FUNCTIONS = {
    "sin": _unary(sp.sin), "cos": _unary(sp.cos), "tan": _unary(sp.tan),
    "asin": _unary(sp.asin), "acos": _unary(sp.acos), "atan": _unary(sp.atan),
    "atan2": lambda a: sp.atan2(*_arity(a, 2)),
    "sinh": _unary(sp.sinh), "cosh": _unary(sp.cosh), "tanh": _unary(sp.tanh),
    "exp": _unary(sp.exp), "ln": _unary(sp.log), "log": _unary(sp.log),
    "log10": _unary(lambda x: sp.log(x) / sp.log(10)),
    "sqrt": _unary(sp.sqrt), "abs": _unary(sp.Abs), "sign": _unary(sp.sign),
    "floor": _unary(sp.floor), "ceil": _unary(sp.ceiling),
    "min": lambda a: sp.Min(*a), "max": lambda a: sp.Max(*a),
    "pow": lambda a: sp.Pow(*_arity(a, 2)),
}
CONSTANTS = {"pi": sp.pi, "e": sp.E}


class _Parser:
    def __init__(self, text, symbols):
        self.text, self.symbols = text, symbols
        self.toks, pos = [], 0
        while pos < len(text):
            if text[pos:].strip() == "":
                break
            m = _TOKEN.match(text, pos)
            if not m:
                raise ValueError(f"cannot parse {text!r} at column {pos + 1}")
            kind = m.lastgroup
            self.toks.append((kind, m.group(kind)))
            pos = m.end()
        self.i = 0

    def peek(self):
        return self.toks[self.i] if self.i < len(self.toks) else (None, None)

    def take(self, op=None):
        tok = self.peek()
        if op is not None and tok != ("op", op):
            raise ValueError(f"expected {op!r} in {self.text!r}, got {tok[1]!r}")
        self.i += 1
        return tok

    def left_assoc(self, operand, ops):
        """operand (op operand)*, folded from the left; ops maps an operator to its function."""
        v = operand()
        while self.peek()[0] == "op" and self.peek()[1] in ops:
            v = ops[self.take()[1]](v, operand())
        return v

    def expr(self):
        return self.left_assoc(self.term, {"+": operator.add, "-": operator.sub})

    def term(self):
        return self.left_assoc(self.unary, {"*": operator.mul, "/": operator.truediv})

    def unary(self):
        if self.peek() == ("op", "-"):
            self.take()
            return -self.unary()
        if self.peek() == ("op", "+"):
            self.take()
            return self.unary()
        return self.power()

    def power(self):
        base = self.primary()
        if self.peek() == ("op", "^"):
            self.take()
            return sp.Pow(base, self.unary())
        return base

    def primary(self):
        kind, val = self.take()
        if kind == "num":
            return exact(float(val))
        if kind == "name":
            if self.peek() == ("op", "("):
                if val not in FUNCTIONS:
                    raise ValueError(f"unknown function {val!r} in {self.text!r}")
                self.take("(")
                args = [self.expr()]
                while self.peek() == ("op", ","):
                    self.take()
                    args.append(self.expr())
                self.take(")")
                return FUNCTIONS[val](args)
            if val in self.symbols:
                return self.symbols[val]
            if val in CONSTANTS:
                return CONSTANTS[val]
            raise ValueError(f"unknown name {val!r} in {self.text!r}")
        if (kind, val) == ("op", "("):
            v = self.expr()
            self.take(")")
            return v
        raise ValueError(f"unexpected {val!r} in {self.text!r}")


def parse(text, symbols):
    """text -> sympy expression; symbols: name -> sympy expression (variables, parameters)."""
    p = _Parser(text, symbols)
    v = p.expr()
    if p.i != len(p.toks):
        raise ValueError(f"trailing input in {text!r}: {p.peek()[1]!r}")
    return v
