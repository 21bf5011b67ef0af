"""Rigorous interval arithmetic on doubles, and sympy expressions compiled to interval functions.

Every arithmetic result is rounded outward by one ulp (IEEE +,-,*,/ and sqrt are correctly
rounded, so the exact result lies within half an ulp of the double); transcendental functions
are evaluated at the endpoints with mpmath at 120 bits and rounded outward, with the extrema of
non-monotone functions (sin, cos, cosh) taken into account. Division by an interval containing 0
gives [-inf, inf]. Used by the bound proofs (branch and bound over sub-boxes of the region).
"""
import math
from fractions import Fraction

import mpmath
import sympy as sp

INF = math.inf
_MP = mpmath.mp.clone() if hasattr(mpmath.mp, "clone") else mpmath.mp


def _dn(v):
    return math.nextafter(v, -INF) if math.isfinite(v) else v


def _up(v):
    return math.nextafter(v, INF) if math.isfinite(v) else v


class I:
    __slots__ = ("lo", "hi")

    def __init__(self, lo, hi=None):
        self.lo = float(lo)
        self.hi = float(lo if hi is None else hi)
        if math.isnan(self.lo) or math.isnan(self.hi):
            self.lo, self.hi = -INF, INF

    @staticmethod
    def point(v):
        """An enclosure of the real number v (Rational, float, sympy number)."""
        if isinstance(v, float) or isinstance(v, int) and abs(v) < 2 ** 53:
            return I(v, v)
        f = float(v)
        if sp.Rational(f) == v if isinstance(v, (sp.Rational, int)) else False:
            return I(f, f)
        return I(_dn(f), _up(f))

    def __repr__(self):
        return f"[{self.lo!r}, {self.hi!r}]"

    def mag(self):
        return max(abs(self.lo), abs(self.hi))

    def mig(self):
        return 0.0 if self.lo <= 0 <= self.hi else min(abs(self.lo), abs(self.hi))

    def mid(self):
        return 0.5 * (self.lo + self.hi)

    def width(self):
        return self.hi - self.lo

    def __add__(self, o):
        o = _i(o)
        return I(_add_dn(self.lo, o.lo), _add_up(self.hi, o.hi))

    __radd__ = __add__

    def __neg__(self):
        return I(-self.hi, -self.lo)

    def __sub__(self, o):
        o = _i(o)
        return I(_add_dn(self.lo, -o.hi), _add_up(self.hi, -o.lo))

    def __rsub__(self, o):
        return _i(o) - self

    def __mul__(self, o):
        o = _i(o)
        a, b, c, d = self.lo, self.hi, o.lo, o.hi
        pairs = ((a, c), (a, d), (b, c), (b, d))
        return I(min(_mul_dn(x, y) for x, y in pairs), max(_mul_up(x, y) for x, y in pairs))

    __rmul__ = __mul__

    def __truediv__(self, o):
        o = _i(o)
        if o.lo <= 0 <= o.hi:
            return I(-INF, INF)
        pairs = [(a, b) for a in (self.lo, self.hi) for b in (o.lo, o.hi)]
        return I(min(_div_dn(a, b) for a, b in pairs), max(_div_up(a, b) for a, b in pairs))

    def __rtruediv__(self, o):
        return _i(o) / self

    def sqr(self):
        a, b = self.mig(), self.mag()
        return I(_dn(a * a), _up(b * b))

    def ipow(self, n):
        if n == 0:
            return I(1.0)
        if n < 0:
            return I(1.0) / self.ipow(-n)
        if n % 2 == 0:
            a, b = self.mig(), self.mag()
            return I(_dn_pow(a, n), _up_pow(b, n))
        return I(_dn_pow(self.lo, n), _up_pow(self.hi, n))

    def hull(self, o):
        return I(min(self.lo, o.lo), max(self.hi, o.hi))

    def clamp01(self):
        return I(min(max(self.lo, 0.0), 1.0), min(max(self.hi, 0.0), 1.0))


# Directed rounding from error-free transformations: the exact result is s + err (TwoSum,
# Dekker's TwoProduct), so the rounding direction is known and exact results are not widened.
_SPLIT = 134217729.0


def _two_sum(a, b):
    s = a + b
    bb = s - a
    return s, (a - (s - bb)) + (b - bb)


def _add_dn(a, b):
    s, e = _two_sum(a, b)
    if not math.isfinite(s):
        return s if s == s else -INF
    return _dn(s) if e < 0 else s


def _add_up(a, b):
    s, e = _two_sum(a, b)
    if not math.isfinite(s):
        return s if s == s else INF
    return _up(s) if e > 0 else s


def _split(a):
    c = _SPLIT * a
    h = c - (c - a)
    return h, a - h


def _two_prod_err(a, b, p):
    if abs(a) > 1e150 or abs(b) > 1e150 or (p != 0 and abs(p) < 1e-280):
        return None
    ah, al = _split(a)
    bh, bl = _split(b)
    return ((ah * bh - p) + ah * bl + al * bh) + al * bl


def _mul_dn(a, b):
    if a == 0 or b == 0:
        return 0.0
    p = a * b
    if not math.isfinite(p):
        return p if p == p else -INF
    e = _two_prod_err(a, b, p)
    return _dn(p) if e is None or e < 0 else p


def _mul_up(a, b):
    if a == 0 or b == 0:
        return 0.0
    p = a * b
    if not math.isfinite(p):
        return p if p == p else INF
    e = _two_prod_err(a, b, p)
    return _up(p) if e is None or e > 0 else p


def _div_dir(a, b):
    q = a / b
    if not (math.isfinite(q) and math.isfinite(a) and math.isfinite(b)):
        return q, None
    r = Fraction(a) - Fraction(q) * Fraction(b)   # exact residual: a/b = q + r/b
    return q, (r > 0) - (r < 0) if b > 0 else (r < 0) - (r > 0)


def _div_dn(a, b):
    q, d = _div_dir(a, b)
    if q != q:
        return -INF
    return _dn(q) if d is None or d < 0 else q


def _div_up(a, b):
    q, d = _div_dir(a, b)
    if q != q:
        return INF
    return _up(q) if d is None or d > 0 else q


def _prod(a, b):
    if a == 0 or b == 0:
        return 0.0
    return a * b


def _dn_pow(a, n):
    r = I(a)
    for _ in range(n - 1):
        r = r * I(a)
    return r.lo


def _up_pow(a, n):
    r = I(a)
    for _ in range(n - 1):
        r = r * I(a)
    return r.hi


def _i(o):
    return o if isinstance(o, I) else I.point(o)


def _mp_encl(f, v):
    """Enclosure of f(v) for a double v, f an mpmath function, evaluated at 120 bits."""
    if math.isinf(v):
        raise OverflowError
    with mpmath.workprec(120):
        r = f(mpmath.mpf(v))
    if isinstance(r, mpmath.mpc):
        raise ValueError("complex")
    x = float(r)
    return _dn(x), _up(x)


def _mono(f, lo_ok=-INF, hi_ok=INF):
    """Interval extension of an increasing function on [lo_ok, hi_ok]."""
    def g(x):
        if x.lo < lo_ok or x.hi > hi_ok:
            return I(-INF, INF)
        try:
            a = _mp_encl(f, x.lo)[0] if math.isfinite(x.lo) else -INF
            b = _mp_encl(f, x.hi)[1] if math.isfinite(x.hi) else INF
        except (OverflowError, ValueError):
            return I(-INF, INF)
        return I(a, b)
    return g


def _periodic_max(x, phase):
    """True if [x.lo, x.hi] may contain phase + 2 k pi (decided conservatively)."""
    if x.width() >= 6.28:
        return True
    two_pi = 2 * math.pi
    k = math.floor((x.lo - phase) / two_pi - 1e-9)
    for kk in (k, k + 1, k + 2):
        c = phase + kk * two_pi
        if x.lo - 1e-9 <= c <= x.hi + 1e-9:
            return True
    return False


def isin(x):
    if not (math.isfinite(x.lo) and math.isfinite(x.hi)):
        return I(-1.0, 1.0)
    a, b = _mp_encl(mpmath.sin, x.lo), _mp_encl(mpmath.sin, x.hi)
    lo, hi = min(a[0], b[0]), max(a[1], b[1])
    if _periodic_max(x, math.pi / 2):
        hi = 1.0
    if _periodic_max(x, -math.pi / 2):
        lo = -1.0
    return I(max(lo, -1.0), min(hi, 1.0))


def icos(x):
    return isin(x + I.point(sp.pi / 2))


def icosh(x):
    a, b = _mono(mpmath.cosh)(I(x.mig())), _mono(mpmath.cosh)(I(x.mag()))
    return I(a.lo, b.hi)


def iabs(x):
    return I(x.mig(), x.mag())


def isign(x):
    lo = -1.0 if x.lo < 0 else (0.0 if x.lo == 0 else 1.0)
    hi = 1.0 if x.hi > 0 else (0.0 if x.hi == 0 else -1.0)
    return I(lo, hi)


def itan(x):
    # increasing between poles; refuse intervals that may contain a pole
    if not (math.isfinite(x.lo) and math.isfinite(x.hi)) or x.width() >= 3.14:
        return I(-INF, INF)
    k = math.floor((x.lo - math.pi / 2) / math.pi)
    for kk in (k, k + 1, k + 2):
        c = math.pi / 2 + kk * math.pi
        if x.lo - 1e-9 <= c <= x.hi + 1e-9:
            return I(-INF, INF)
    return _mono(mpmath.tan)(x)


def _pow(b, e):
    if isinstance(e, sp.Integer) or (isinstance(e, sp.Rational) and e.q == 1):
        return lambda env: b(env).ipow(int(e))
    if e == sp.Rational(1, 2):
        return lambda env: _mono(mpmath.sqrt, 0.0)(b(env))
    ce = compile_interval(e)
    return lambda env: iexp(ce(env) * ilog(b(env)))


iexp = _mono(mpmath.exp)
ilog = _mono(mpmath.log, 0.0)
_FUNCS = {
    sp.sin: isin, sp.cos: icos, sp.tan: itan, sp.tanh: _mono(mpmath.tanh),
    sp.sinh: _mono(mpmath.sinh), sp.cosh: icosh, sp.exp: iexp, sp.log: ilog,
    sp.atan: _mono(mpmath.atan), sp.asin: _mono(mpmath.asin, -1.0, 1.0),
    sp.Abs: iabs, sp.sign: isign,
}


def _dec(f):
    g = _mono(lambda v: -f(v))
    return lambda x: -g(x)


_FUNCS[sp.acos] = lambda x: _dec(mpmath.acos)(x) if x.lo >= -1 and x.hi <= 1 else I(-INF, INF)


def compile_interval(expr):
    """sympy expression -> function(env: {Symbol: I}) -> I (an enclosure of its range)."""
    if expr.is_Symbol:
        return lambda env: env[expr]
    if expr.is_Number or expr in (sp.pi, sp.E) or expr.is_NumberSymbol:
        c = I.point(expr) if expr.is_Rational else _const(expr)
        return lambda env: c
    if expr.is_Add:
        parts = [compile_interval(a) for a in expr.args]

        def add(env):
            r = parts[0](env)
            for p in parts[1:]:
                r = r + p(env)
            return r
        return add
    if expr.is_Mul:
        parts = [compile_interval(a) for a in expr.args]

        def mul(env):
            r = parts[0](env)
            for p in parts[1:]:
                r = r * p(env)
            return r
        return mul
    if expr.is_Pow:
        return _pow(compile_interval(expr.args[0]), expr.args[1])
    if isinstance(expr, (sp.Min, sp.Max)):
        parts = [compile_interval(a) for a in expr.args]
        if isinstance(expr, sp.Min):
            return lambda env: _fold(parts, env, min)
        return lambda env: _fold(parts, env, max)
    if isinstance(expr, (sp.floor, sp.ceiling)):
        a = compile_interval(expr.args[0])
        f = math.floor if isinstance(expr, sp.floor) else math.ceil
        return lambda env: _round(a(env), f)
    if isinstance(expr, sp.atan2):
        return lambda env: I(-math.pi - 1e-15, math.pi + 1e-15)
    fn = _FUNCS.get(expr.func)
    if fn is None:
        raise ValueError(f"no interval extension for {expr.func}")
    a = compile_interval(expr.args[0])
    return lambda env: fn(a(env))


def _round(x, f):
    if not (math.isfinite(x.lo) and math.isfinite(x.hi)):
        return I(-INF, INF)
    return I(f(x.lo), f(x.hi))


def _fold(parts, env, op):
    vals = [p(env) for p in parts]
    return I(op(v.lo for v in vals), op(v.hi for v in vals))


def _const(c):
    with mpmath.workprec(120):
        v = float(sp.N(c, 40))
    return I(_dn(v), _up(v))


def norm_upper(vec):
    """Upper bound of the Euclidean norm of any vector in the interval vector `vec`."""
    if len(vec) == 1:
        return iabs(vec[0]).hi
    s = I(0.0)
    for v in vec:
        s = s + iabs(v).sqr()
    return _up(math.sqrt(s.hi)) if math.isfinite(s.hi) else INF
