#!/usr/bin/env python3
"""The paper example's LMIs in cvxpy with the CLARABEL solver, timed in-process.

Same problems as the Rust bench `paper/lmis (47) + (55)-(58) min-gain` (design/benches/design.rs):
- observer (47) (docs/readings.md R6-R10): P11, P21, Q~, Q21, p; P21 >= p I, p >= 1, margins delta,
  (46) with off-diagonal -A21' P21, (25), (20), P11 <= rho p I (alpha condition), min tr P11 + tr P21;
- controller (55)-(58), block (2,2) = -lambda H T' - lambda T H + lambda I, mu = 1/eps,
  min-gain: [[H, S_l'], [S_l, t I]] >= 0, H >= I, minimise t.
Bounds: computed on examples/paper.toml's region grid (x in [-2, 2]^2, 21 points per axis):
k2 = 0, k3 = k4 = max|sin x2| / 2, k5 = 2 max|sin x2|, k6 = k7 = 0, k8 = 0.5.

Each repetition builds and solves both problems (as the Rust code does). Prints the times:
  cvxpy_lmis_ms_median <ms>   (build + solve, both problems)
  cvxpy_solver_ms_median <ms> (clarabel's own solve time, both problems)
Usage: scripts/cvxpy_design.py [repetitions]
"""

import json
import pathlib
import statistics
import sys
import time

import cvxpy as cp
import numpy as np

ROOT = pathlib.Path(__file__).resolve().parent.parent

A1 = np.array([[-1.0, 2.0], [1.0, 4.0]])
A2 = np.array([[-1.0, 1.0], [2.0, 8.0]])
B1 = np.array([[0.0], [1.0]])
B2 = np.array([[0.0], [3.0]])
RULES = [(A1, B1), (A2, B2)]
AJ = (A1 + A2) / 2
A11, A12, A21, A22 = AJ[:1, :1], AJ[:1, 1:], AJ[1:, :1], AJ[1:, 1:]
AS = np.array([[-5.0]])
LAMBDA, ALPHA, DELTA = 10.0, 16.0, 1e-4
EV11, EV21 = 1.5, 3.0

x2 = np.linspace(-2.0, 2.0, 21)
SMAX = np.abs(np.sin(x2)).max()
K = dict(k2=0.0, k3=SMAX / 2, k4=SMAX / 2, k5=2 * SMAX, k6=0.0, k7=0.0, k8=0.5)


def observer():
    k = K
    # Largest ratio ||P11||/||P21|| both alpha readings allow (see design/src/observer.rs).
    rho = np.inf
    for c0, c1 in [
        (k["k3"] * EV11 + k["k4"] * EV21 + k["k6"] + k["k7"], k["k2"] * EV11),
        (k["k4"] * EV11 + k["k5"] * EV21 + k["k6"] + k["k7"], k["k3"] * EV11),
    ]:
        if c1 > 0:
            rho = min(rho, (ALPHA - c0) / c1)
    p11 = cp.Variable((1, 1), symmetric=True)
    p21 = cp.Variable((1, 1), symmetric=True)
    qt = cp.Variable((1, 1), symmetric=True)
    q21 = cp.Variable((1, 1), symmetric=True)
    p = cp.Variable()
    i1 = np.eye(1)
    m46 = cp.bmat(
        [
            [qt - 2 * k["k2"] * p11 - LAMBDA * i1, -A21.T @ p21],
            [-p21 @ A21, q21 - LAMBDA * i1],
        ]
    )
    cons = [
        p21 - p * i1 >> 0,
        p >= 1,
        p11 >> DELTA * i1,
        qt >> DELTA * i1,
        q21 >> DELTA * i1,
        m46 >> DELTA * np.eye(2),
        A11.T @ p11 + p11 @ A11 + qt << -DELTA * i1,
        AS.T @ p21 + p21 @ AS + q21 << -DELTA * i1,
    ]
    if np.isfinite(rho):
        cons.append(rho * (1 - 1e-6) * p * i1 - p11 >> 0)
    prob = cp.Problem(cp.Minimize(cp.trace(p11) + cp.trace(p21)), cons)
    prob.solve(solver=cp.CLARABEL)
    return prob


def controller():
    n, s = 2, len(RULES)
    h = cp.Variable((n, n), symmetric=True)
    mu = cp.Variable()
    t = cp.Variable()
    S = [cp.Variable((1, n)) for _ in range(s)]
    T = np.eye(n)
    I = np.eye(n)
    Z = np.zeros((n, n))
    x22 = -LAMBDA * (h @ T.T + T @ h) + LAMBDA * I

    def F(i, l):
        a, b = RULES[i]
        g = a @ h - b @ S[l]
        return cp.bmat(
            [
                [g + g.T + mu * I, b @ S[l], K["k8"] * h],
                [(b @ S[l]).T, x22, Z],
                [K["k8"] * h, Z, -mu * I],
            ]
        )

    cons = [h >> DELTA * I, mu >= DELTA, h >> I]
    for i in range(s):
        for l in range(s):
            m = 2 / (s - 1) * F(i, i) + F(i, l) + F(l, i)
            # cvxpy wants the expression symmetric: it is, up to rounding of the assembly.
            cons.append((m + m.T) / 2 << -DELTA * np.eye(3 * n))
    for l in range(s):
        cons.append(cp.bmat([[h, S[l].T], [S[l], t * np.eye(1)]]) >> 0)
    prob = cp.Problem(cp.Minimize(t), cons)
    prob.solve(solver=cp.CLARABEL)
    K_l = [S[l].value @ np.linalg.inv(h.value) for l in range(s)]
    return prob, K_l


def main():
    reps = int(sys.argv[1]) if len(sys.argv) > 1 else 50
    obs, (ctl, K_l) = observer(), controller()
    assert obs.status == "optimal", obs.status
    assert ctl.status in ("optimal", "optimal_inaccurate"), ctl.status
    print(f"observer status {obs.status}, tr P11 + tr P21 = {obs.value:.6f}")
    print(f"controller status {ctl.status}, t = {ctl.value:.6f}, K = {[k.round(6).tolist() for k in K_l]}")
    wall, solver = [], []
    for _ in range(reps):
        t0 = time.perf_counter()
        o = observer()
        c, _ = controller()
        wall.append(time.perf_counter() - t0)
        solver.append(o.solver_stats.solve_time + c.solver_stats.solve_time)
    print(f"repetitions {reps}")
    print(f"cvxpy_lmis_ms_median {statistics.median(wall) * 1e3:.3f}")
    print(f"cvxpy_lmis_ms_mean {statistics.mean(wall) * 1e3:.3f}")
    print(f"cvxpy_solver_ms_median {statistics.median(solver) * 1e3:.3f}")
    # The Rust side, if `cargo bench -p ts-design --bench design` has run.
    est = ROOT / "target/criterion/paper/lmis (47) + (55)-(58) min-gain/new/estimates.json"
    if est.exists():
        rust_ms = json.loads(est.read_text())["median"]["point_estimate"] / 1e6
        print(f"rust_lmis_ms_median {rust_ms:.3f}")
        print(f"ratio_cvxpy_over_rust {statistics.median(wall) * 1e3 / rust_ms:.1f}")


if __name__ == "__main__":
    main()
