#!/usr/bin/env python3
"""Solve one conic problem written by tsfmu (`design_point ... --conic F.json`) in Python.

The file is exactly what tsfmu hands to clarabel: minimise q'x subject to b - A x in K, K a
product of zero, nonnegative and PSD-triangle cones (svec: upper triangle column by column,
off-diagonals times sqrt(2)). So every peer solves the identical LMI set:
  clarabel      the clarabel Python wheel on the same (A, b, q, cones), default settings
                except max_iter = 500 (as tsfmu);
  cvxpy-clarabel, cvxpy-scs   the same constraints written as cvxpy LMIs M_k(x) >> 0 (cvxpy
                canonicalises them again), solved by Clarabel or SCS (eps 1e-6).
Re-check (every peer): the smallest eigenvalue of every cone's M_k(x) at the returned x is
>= -margin/2 (tsfmu's LMIs already carry the margin delta, the Rust re-check requires delta/2).
Prints one JSON line: peer, status, iterations, solve_s (solver's own time), total_s (build +
solve), min_eig, recheck, max_rss_kb.
Usage: conic_solve.py FILE.json clarabel|cvxpy-clarabel|cvxpy-scs [margin]
"""

import json
import resource
import sys
import time

import numpy as np
import scipy.sparse as sp


def load(path):
    with open(path) as f:
        d = json.load(f)
    a = sp.csc_matrix((d["a_vals"], (d["a_rows"], d["a_cols"])), shape=(d["rows"], d["vars"]))
    return d, a, np.array(d["b"]), np.array(d["q"])


def cone_blocks(d):
    """(kind, size, first row, rows) per cone."""
    out, r = [], 0
    for c in d["cones"]:
        kind, k = c["kind"], c["size"]
        n = k * (k + 1) // 2 if kind == "psd" else k
        out.append((kind, k, r, n))
        r += n
    return out


def unsvec(v, k):
    m = np.zeros((k, k))
    i = 0
    for c in range(k):
        for r in range(c + 1):
            w = 1.0 if r == c else 1.0 / np.sqrt(2.0)
            m[r, c] = m[c, r] = w * v[i]
            i += 1
    return m


def recheck(d, a, b, x, margin):
    s = b - a @ x
    worst = np.inf
    for kind, k, r, n in cone_blocks(d):
        v = s[r : r + n]
        if kind == "zero":
            worst = min(worst, -np.abs(v).max(initial=0.0))
        elif kind == "nonneg":
            worst = min(worst, v.min(initial=np.inf))
        else:
            worst = min(worst, np.linalg.eigvalsh(unsvec(v, k)).min())
    return float(worst), bool(worst >= -0.5 * margin)


def run_clarabel(d, a, b, q):
    import clarabel

    cones = []
    for kind, k, _, _ in cone_blocks(d):
        cones.append(
            {"zero": clarabel.ZeroConeT, "nonneg": clarabel.NonnegativeConeT, "psd": clarabel.PSDTriangleConeT}[kind](k)
        )
    st = clarabel.DefaultSettings()
    st.verbose = False
    st.max_iter = 500
    t0 = time.perf_counter()
    p = sp.csc_matrix((d["vars"], d["vars"]))
    solver = clarabel.DefaultSolver(p, q, a, b, cones, st)
    sol = solver.solve()
    total = time.perf_counter() - t0
    return str(sol.status), int(sol.iterations), float(sol.solve_time), total, np.array(sol.x)


def run_cvxpy(d, a, b, q, solver):
    import cvxpy as cp

    t0 = time.perf_counter()
    x = cp.Variable(d["vars"])
    cons = []
    for kind, k, r, n in cone_blocks(d):
        expr = b[r : r + n] - a[r : r + n, :] @ x
        if kind == "zero":
            cons.append(expr == 0)
        elif kind == "nonneg":
            cons.append(expr >= 0)
        else:
            # svec -> full symmetric matrix: vec(M) = T s, T sparse.
            rows, cols, vals, i = [], [], [], 0
            for c in range(k):
                for rr in range(c + 1):
                    w = 1.0 if rr == c else 1.0 / np.sqrt(2.0)
                    rows.append(rr + c * k)
                    cols.append(i)
                    vals.append(w)
                    if rr != c:
                        rows.append(c + rr * k)
                        cols.append(i)
                        vals.append(w)
                    i += 1
            t = sp.csc_matrix((vals, (rows, cols)), shape=(k * k, n))
            m = cp.reshape(t @ expr, (k, k), order="F")
            cons.append(0.5 * (m + m.T) >> 0)
    prob = cp.Problem(cp.Minimize(q @ x), cons)
    kw = {"eps": 1e-6, "max_iters": 100000} if solver == "SCS" else {"max_iter": 500}
    try:
        prob.solve(solver=solver, **kw)
    except cp.error.SolverError as e:
        return f"error: {e}", 0, 0.0, time.perf_counter() - t0, None
    total = time.perf_counter() - t0
    st = prob.solver_stats
    xv = None if x.value is None else np.array(x.value)
    return str(prob.status), int(st.num_iters or 0), float(st.solve_time or 0.0), total, xv


def main():
    path, peer = sys.argv[1], sys.argv[2]
    margin = float(sys.argv[3]) if len(sys.argv) > 3 else 1e-4
    d, a, b, q = load(path)
    if peer == "clarabel":
        status, it, solve_s, total_s, x = run_clarabel(d, a, b, q)
    elif peer == "cvxpy-clarabel":
        status, it, solve_s, total_s, x = run_cvxpy(d, a, b, q, "CLARABEL")
    elif peer == "cvxpy-scs":
        status, it, solve_s, total_s, x = run_cvxpy(d, a, b, q, "SCS")
    else:
        sys.exit(f"{sys.argv[0]}: unknown peer {peer!r} (clarabel, cvxpy-clarabel, cvxpy-scs)")
    worst, ok = (float("nan"), False) if x is None else recheck(d, a, b, x, margin)
    print(
        json.dumps(
            dict(
                peer=peer,
                status=status,
                iterations=it,
                solve_s=solve_s,
                total_s=total_s,
                min_eig=worst,
                recheck=ok,
                max_rss_kb=resource.getrusage(resource.RUSAGE_SELF).ru_maxrss,
            )
        )
    )


if __name__ == "__main__":
    main()
