"""The bounds of (22) and (50) computed by the checker itself, and the proof that the value a
certificate used is at least the true supremum on the region.

- k2..k5: max_i ||block(T (A_i - A_j) T^-1)|| (vertices; the clamped and renormalised memberships
  lie in the simplex and the norm of an affine function is convex, so this is a rigorous upper
  bound, and the supremum itself when the premise reaches the rules' vertices).
- y_max: max ||C x|| over the vertices of the region box (exact).
- psi: symbolic. When every raw membership is proved (intervals) to lie in [0, 1] on the region
  and their sum is nonzero, clamping is the identity there and h_i = m_i / sum m: psi (3) is then
  a sympy expression, and psi == 0 is decided exactly (sector-nonlinearity models).
- k6, k7: 0 exactly when psi == 0; otherwise sup ||psi^11||, ||psi^21|| <= used is PROVED by
  branch and bound with interval arithmetic over sub-boxes of region.x x region.u, or refuted
  by a point where it is exceeded, or left unproved (which fails).
- k1: linear xi = M x + N u: exact (N = 0 and M = L C, k1 = ||L||; else infinite). Otherwise
  xi must depend on x through y only, vanish at y = 0, and k1 >= sup ||d xi / d y|| over the
  box hull of C(region) is proved by intervals (mean-value form).
- k8: psi == 0 and xi linear: exact ||R M||. Otherwise phi = psi + R xi must vanish at x = 0 and
  k8 >= sup ||d phi / d x|| over region x region.u is proved by intervals (mean-value form).
"""
import itertools
import math
import time

import numpy as np
import sympy as sp

from .expr import exact
from .interval import INF, I, compile_interval, iabs, norm_upper
from .model import blocks

REL_TOL = 1e-9  # a used value may sit this much (relative) below a float-computed exact one


def _ok_ge(used, value):
    return used >= value - REL_TOL * max(1.0, abs(value))


def vertex_constants(model, T):
    """k2..k5 = max_i ||block(T (A_i - A_j) T^-1)||_2 (rigorous; exact when the vertices are reached)."""
    n1 = model.nx - model.ny
    Ti = np.linalg.inv(T)
    ks = np.zeros(4)
    for Ai in model.A:
        bl = blocks(T @ (Ai - model.Aj) @ Ti, n1)
        for k, b in enumerate(bl):
            if b.size:
                ks[k] = max(ks[k], np.linalg.norm(b, 2))
    return dict(zip(("k2", "k3", "k4", "k5"), ks))


def y_max(model):
    box = model.region_x
    return max(np.linalg.norm(model.C @ np.array(v)) for v in itertools.product(*box))


# --------------------------------------------------------------------------- branch and bound
def prove_sup_le(upper, point, box, target, budget=6000, seconds=8.0):
    """Proves sup_box g <= target. upper(box) -> float (an upper bound of g on the box),
    point(pt) -> float (g at a point, for refutation). Returns (status, lower, upper) with status
    'proved' | 'refuted' | 'unknown'; lower is the best value g attains at a point found."""
    target = target * (1 + REL_TOL) + 1e-300   # the same tolerance as the exact comparisons
    widths = [max(b.width(), 1e-300) for b in box]
    stack = [box]
    best_lo = -INF
    worst_up = -INF
    n = 0
    t0 = time.perf_counter()
    while stack:
        b = stack.pop()
        n += 1
        ub = upper(b)
        if ub <= target:
            worst_up = max(worst_up, ub)
            continue
        v = point([x.mid() for x in b])
        best_lo = max(best_lo, v)
        if v > target + 1e-9 * max(1.0, abs(target)):   # beyond float noise of the point value
            return "refuted", best_lo, ub
        if n >= budget or time.perf_counter() - t0 > seconds:
            return "unknown", best_lo, max(ub, worst_up)
        k = max(range(len(b)), key=lambda j: b[j].width() / widths[j])
        m = b[k].mid()
        l, r = list(b), list(b)
        l[k], r[k] = I(b[k].lo, m), I(m, b[k].hi)
        stack += [l, r]
    return "proved", best_lo, worst_up


def _box(model, with_u=True):
    xs = [I(lo, hi) for lo, hi in model.region_x]
    us = [I(lo, hi) for lo, hi in model.region_u] if with_u else []
    return xs, us


def _env(model, box):
    syms = model.x + model.u
    return dict(zip(syms, box))


def _mat_norm_upper(mags):
    """Upper bound of ||M||_2 over all M with |M_ij| <= mags_ij."""
    a = np.array(mags, dtype=float)
    if not np.all(np.isfinite(a)):
        return INF
    return float(np.linalg.norm(a, 2)) * (1 + 1e-12) + 1e-300


# --------------------------------------------------------------------------- psi
class Psi:
    """psi (3) = f - sum_i h_i (A_i x + B_i u) with h the clamped, renormalised memberships."""

    def __init__(self, model):
        self.model = model
        self.noop, self.noop_detail = self._clamp_is_identity()
        self.expr = None     # symbolic psi, valid on the region when noop
        self.zero = False
        if model.f is None:
            return
        if self.noop:
            msum = sp.expand(sum(model.m_of_x))
            if msum != 1:
                msum = sp.simplify(msum)
            h = [mi if msum == 1 else mi / msum for mi in model.m_of_x]
            x, u = sp.Matrix(model.x), sp.Matrix(model.u)
            rhs = sp.zeros(model.nx, 1)
            for hi, Ai, Bi in zip(h, model.A, model.B):
                Ae = sp.Matrix(model.nx, model.nx, lambda i, j: exact(Ai[i, j]))
                Be = sp.Matrix(model.nx, model.nu, lambda i, j: exact(Bi[i, j]))
                rhs += hi * (Ae * x + (Be * u if model.nu else sp.zeros(model.nx, 1)))
            psi = [sp.expand(fk - rk) for fk, rk in zip(model.f, rhs)]
            # no sp.simplify here: on large nonzero expressions it can take minutes; expand is
            # canonical for the polynomials in sin/tanh/... atoms of sector-nonlinearity models
            self.expr = psi
            self.zero = all(p == 0 for p in psi)

    def _clamp_is_identity(self):
        """Proves 0 <= m_i <= 1 and sum m > 0 on the region (intervals with subdivision)."""
        m = self.model
        if m.region_x is None:
            return False, "no region"
        fs = [compile_interval(e) for e in m.m_of_x]
        xs, _ = _box(m, with_u=False)
        syms = m.x

        def bad(box):
            env = dict(zip(syms, box))
            vals = [f(env) for f in fs]
            ok = all(v.lo >= 0 and v.hi <= 1 for v in vals)
            tot = I(0.0)
            for v in vals:
                tot = tot + v
            return not (ok and tot.lo > 0)

        stack, n = [xs], 0
        widths = [max(b.width(), 1e-300) for b in xs]
        while stack:
            b = stack.pop()
            n += 1
            if not bad(b):
                continue
            if n > 3000:
                return False, "memberships not proved to lie in [0, 1] on the region"
            k = max(range(len(b)), key=lambda j: b[j].width() / widths[j])
            mid = b[k].mid()
            l, r = list(b), list(b)
            l[k], r[k] = I(b[k].lo, mid), I(mid, b[k].hi)
            stack += [l, r]
        return True, "memberships proved in [0, 1] on the region (clamp is the identity)"

    def interval_fn(self, T):
        """box -> interval vector T psi (clamped memberships when not proved the identity)."""
        m = self.model
        if self.expr is not None:
            fs = [compile_interval(e) for e in self.expr]

            def vec(env):
                return [f(env) for f in fs]
        else:
            ff = [compile_interval(e) for e in m.f]
            ms = [compile_interval(e) for e in m.m_of_x]

            def vec(env):
                cl = [g(env).clamp01() for g in ms]
                tot = I(0.0)
                for c in cl:
                    tot = tot + c
                h = [c / tot for c in cl]
                xs = [env[s] for s in m.x]
                us = [env[s] for s in m.u]
                out = []
                for k in range(m.nx):
                    acc = ff[k](env)
                    for hi, Ai, Bi in zip(h, m.A, m.B):
                        row = I(0.0)
                        for j in range(m.nx):
                            if Ai[k, j]:
                                row = row + I(Ai[k, j]) * xs[j]
                        for j in range(m.nu):
                            if Bi[k, j]:
                                row = row + I(Bi[k, j]) * us[j]
                        acc = acc - hi * row
                    out.append(acc)
                return out

        def tpsi(env):
            p = vec(env)
            res = []
            for r in range(T.shape[0]):
                acc = I(0.0)
                for j in range(T.shape[1]):
                    if T[r, j]:
                        acc = acc + I(T[r, j]) * p[j]
                res.append(acc)
            return res
        return tpsi

    def point_fn(self, T):
        m = self.model
        f = sp.lambdify(m.x + m.u, m.f, "math")
        ms = sp.lambdify(m.x, m.m_of_x, "math")

        def val(pt):
            x, u = np.array(pt[:m.nx]), np.array(pt[m.nx:])
            c = np.clip(np.array(ms(*x), dtype=float), 0, 1)
            h = c / c.sum() if c.sum() > 0 else np.full(m.s, 1 / m.s)
            rhs = sum(hi * (Ai @ x + Bi @ u) for hi, Ai, Bi in zip(h, m.A, m.B))
            return T @ (np.array(f(*x, *u), dtype=float) - rhs)
        return val


# --------------------------------------------------------------------------- the bounds
class BoundCheck:
    """One bound: the value the certificate used, the checker's value and method, and the verdict."""

    def __init__(self, name, used, value, method, ok, detail=""):
        value = None if value is None else float(value)
        self.name, self.used, self.value, self.method, self.ok, self.detail = name, used, value, method, bool(ok), detail

    def __repr__(self):
        return (f"{self.name}: used {self.used!r}, checker {self.value!r} ({self.method}) "
                f"{'ok' if self.ok else 'FAIL'} {self.detail}")


def _linear(exprs, syms):
    """exprs linear (no constant) in syms: the coefficient matrix (exact), else None."""
    rows = []
    for e in exprs:
        e = sp.expand(e)
        row = [sp.diff(e, s) for s in syms]
        if any(r.free_symbols for r in row):
            return None
        if sp.simplify(e - sum(r * s for r, s in zip(row, syms))) != 0:
            return None
        rows.append(row)
    return sp.Matrix(len(exprs), len(syms), lambda i, j: rows[i][j])


def check_psi_bound(name, used, psi, T, rows):
    """sup ||(T psi)[rows]|| <= used on region x region.u."""
    m = psi.model
    if m.f is None:
        return BoundCheck(name, used, None, "none", False, "no [plant]: psi unknown")
    if psi.zero:
        return BoundCheck(name, used, 0.0, "symbolic (psi == 0)", used >= 0)
    if len(rows) == 0:
        return BoundCheck(name, used, 0.0, "empty block", used >= 0)
    tp = psi.interval_fn(T)
    pv = psi.point_fn(T)
    syms = m.x + m.u

    def upper(box):
        v = tp(dict(zip(syms, box)))
        return norm_upper([v[r] for r in rows])

    def point(pt):
        return float(np.linalg.norm(pv(pt)[rows]))
    xs, us = _box(m)
    st, lo, up = prove_sup_le(upper, point, xs + us, used)
    return BoundCheck(name, used, up if st == "proved" else lo, f"interval branch and bound ({st})",
                      st == "proved", f"attained >= {lo:.6g}")


def check_k1(used, model):
    if not model.xi:
        return BoundCheck("k1", used, 0.0, "no xi", used >= 0)
    M = _linear(model.xi, model.x + model.u)
    if M is not None:
        Mx, Mu = M[:, :model.nx], M[:, model.nx:]
        if any(v != 0 for v in Mu):
            return BoundCheck("k1", used, INF, "linear xi (exact): depends on u", False)
        Ce = sp.Matrix(model.ny, model.nx, lambda i, j: exact(model.C[i, j]))
        L = Mx * Ce.T * (Ce * Ce.T).inv()
        if any(sp.simplify(v) != 0 for v in (Mx - L * Ce)):
            return BoundCheck("k1", used, INF, "linear xi (exact): not a function of y", False)
        val = float(np.linalg.norm(np.array(L, dtype=float), 2)) if L.shape[0] else 0.0
        return BoundCheck("k1", used, val, "linear xi (exact)", _ok_ge(used, val))
    # nonlinear: xi = g(y), g(0) = 0, k1 >= sup ||dg/dy|| on the hull of C(region)
    Ce = sp.Matrix(model.ny, model.nx, lambda i, j: exact(model.C[i, j]))
    Cp = Ce.T * (Ce * Ce.T).inv()
    ns = Ce.nullspace()
    ys = [sp.Symbol(f"y_{k}", real=True) for k in range(model.ny)]
    ws = [sp.Symbol(f"w_{k}", real=True) for k in range(len(ns))]
    xsub = Cp * sp.Matrix(ys) + sum((w * n for w, n in zip(ws, ns)), sp.zeros(model.nx, 1))
    g = [sp.simplify(e.subs(dict(zip(model.x, xsub)))) for e in model.xi]
    if any(s in e.free_symbols for e in g for s in ws + model.u):
        return BoundCheck("k1", used, INF, "nonlinear xi", False, "xi is not a function of y alone")
    if any(sp.simplify(e.subs({y: 0 for y in ys})) != 0 for e in g):
        return BoundCheck("k1", used, INF, "nonlinear xi", False, "xi(y = 0) != 0")
    J = [[compile_interval(sp.diff(e, y)) for y in ys] for e in g]
    Jp = sp.lambdify(ys, [[sp.diff(e, y) for y in ys] for e in g], "math")
    xs, _ = _box(model, with_u=False)
    ybox = []
    for r in range(model.ny):
        acc = I(0.0)
        for j in range(model.nx):
            acc = acc + I(model.C[r, j]) * xs[j]
        ybox.append(acc.hull(I(0.0)))

    def upper(box):
        env = dict(zip(ys, box))
        return _mat_norm_upper([[f(env).mag() for f in row] for row in J])

    def point(pt):
        return float(np.linalg.norm(np.array(Jp(*pt), dtype=float), 2))
    st, lo, up = prove_sup_le(upper, point, ybox, used)
    return BoundCheck("k1", used, up if st == "proved" else lo,
                      f"interval mean-value form in y ({st})", st == "proved")


def check_xi21(used, model):
    """sup ||C R xi|| <= used on region x region.u (exact at the box vertices for linear xi)."""
    if not model.xi:
        return BoundCheck("xi21", used, 0.0, "no xi", used >= 0)
    CR = sp.Matrix(model.ny, model.R.shape[1], lambda i, j: exact((model.C @ model.R)[i, j]))
    v = list(CR * sp.Matrix(model.xi))
    syms = model.x + model.u
    box = list(model.region_x) + list(model.region_u)
    M = _linear(v, syms)
    if M is not None:
        Mf = np.array(M, dtype=float)
        val = max(np.linalg.norm(Mf @ np.array(p)) for p in itertools.product(*box))
        return BoundCheck("xi21", used, val, "linear xi: box vertices (exact)", _ok_ge(used, val))
    fs = [compile_interval(e) for e in v]
    fp = sp.lambdify(syms, v, "math")

    def upper(b):
        env = dict(zip(syms, b))
        return norm_upper([f(env) for f in fs])

    def point(pt):
        return float(np.linalg.norm(np.array(fp(*pt), dtype=float)))
    st, lo, up = prove_sup_le(upper, point, [I(a, b) for a, b in box], used)
    return BoundCheck("xi21", used, up if st == "proved" else lo, f"interval branch and bound ({st})",
                      st == "proved")


def check_k8(used, model, psi):
    if model.f is None:
        return BoundCheck("k8", used, None, "none", False, "no [plant]")
    R = sp.Matrix(model.R.shape[0], model.R.shape[1], lambda i, j: exact(model.R[i, j]))
    xi = sp.Matrix(model.xi) if model.xi else sp.zeros(R.shape[1], 1)
    if psi.zero:
        M = _linear(list(R * xi), model.x + model.u)
        if M is not None:
            if any(v != 0 for v in M[:, model.nx:]):
                return BoundCheck("k8", used, INF, "psi == 0, linear xi (exact): R xi depends on u", False)
            val = float(np.linalg.norm(np.array(M[:, :model.nx], dtype=float), 2))
            return BoundCheck("k8", used, val, "symbolic psi == 0, linear xi (exact)", _ok_ge(used, val))
    if psi.expr is None:
        return BoundCheck("k8", used, INF, "unproved", False,
                          "memberships not proved in [0, 1]: no symbolic psi for the mean-value form")
    phi = [p + r for p, r in zip(psi.expr, R * xi)]
    at0 = [sp.simplify(e.subs({s: 0 for s in model.x})) for e in phi]
    if any(v != 0 for v in at0):
        return BoundCheck("k8", used, INF, "mean-value form", False, "psi + R xi != 0 at x = 0")
    Jx = [[sp.diff(e, s) for s in model.x] for e in phi]
    J = [[compile_interval(e) for e in row] for row in Jx]
    Jp = sp.lambdify(model.x + model.u, Jx, "math")
    xs, us = _box(model)
    xs = [b.hull(I(0.0)) for b in xs]
    syms = model.x + model.u

    def upper(box):
        env = dict(zip(syms, box))
        return _mat_norm_upper([[f(env).mag() for f in row] for row in J])

    def point(pt):
        return float(np.linalg.norm(np.array(Jp(*pt), dtype=float), 2))
    st, lo, up = prove_sup_le(upper, point, xs + us, used)
    return BoundCheck("k8", used, up if st == "proved" else lo,
                      f"interval mean-value form in x ({st})", st == "proved")


def all_bounds(model, T, used):
    """Checks every used bound. used: {k1..k8, y_max, CR_norm} -> list of BoundCheck, and the
    checker's own values (rigorous upper bounds, or None when not provable)."""
    out = []
    vc = vertex_constants(model, T)
    for k in ("k2", "k3", "k4", "k5"):
        out.append(BoundCheck(k, used[k], vc[k], "vertices (exact)", _ok_ge(used[k], vc[k])))
    ym = y_max(model)
    out.append(BoundCheck("y_max", used["y_max"], ym, "box vertices (exact)", _ok_ge(used["y_max"], ym)))
    cr = float(np.linalg.norm(model.C @ model.R, 2)) if model.R.size else 0.0
    if "CR_norm" in used:
        out.append(BoundCheck("CR_norm", used["CR_norm"], cr, "exact", _ok_ge(used["CR_norm"], cr)))
    if "xi21" in used:
        out.append(check_xi21(used["xi21"], model))
    psi = Psi(model)
    n1 = model.nx - model.ny
    out.append(check_k1(used["k1"], model))
    out.append(check_psi_bound("k6", used["k6"], psi, T, list(range(n1))))
    out.append(check_psi_bound("k7", used["k7"], psi, T, list(range(n1, model.nx))))
    out.append(check_k8(used["k8"], model, psi))
    return out, psi


def own_values(model, T):
    """The checker's own rigorous values of every bound (for certify_gains): exact where known,
    otherwise the smallest of (1.02, 1.1, 1.5) x the sampled maximum that the intervals prove."""
    vc = vertex_constants(model, T)
    vals = dict(vc)
    vals["y_max"] = y_max(model)
    vals["CR_norm"] = float(np.linalg.norm(model.C @ model.R, 2)) if model.R.size else 0.0
    psi = Psi(model)
    n1 = model.nx - model.ny

    def settle(fn, probe):
        b = fn(probe)
        if b.ok and not any(w in b.method for w in ("exact", "symbolic", "no xi", "empty")):
            return probe
        if b.value is None or not math.isfinite(b.value):
            return INF
        if any(w in b.method for w in ("exact", "symbolic", "no xi", "empty")):
            return b.value
        base = max(b.value, 1e-12)
        for f in (1.02, 1.1, 1.5):
            if fn(base * f).ok:
                return base * f
        return INF

    vals["k1"] = settle(lambda v: check_k1(v, model), 0.0)
    vals["k6"] = settle(lambda v: check_psi_bound("k6", v, psi, T, list(range(n1))), 0.0)
    vals["k7"] = settle(lambda v: check_psi_bound("k7", v, psi, T, list(range(n1, model.nx))), 0.0)
    vals["k8"] = settle(lambda v: check_k8(v, model, psi), 0.0)
    return vals
