#!/usr/bin/env python3
"""Independent reference for the paper's closed loop (59) + observer (31)/(19) + controller (34).

Written from the paper (and docs/readings.md) directly, sharing no code with the Rust runtime:

* Sampling as a co-simulation master: at t_k = k h read y_k = x2(t_k), z = y_k,
  u_k = -(h1(z) K1 + h2(z) K2) x_hat(t_k); then over [t_k, t_k + h] hold u_k and y_k.
* Plant (59) with xi = c x2, integrated by scipy's solve_ivp (LSODA, rtol 1e-12, atol 1e-14) per
  sample interval (u jumps at the samples, so each interval is a fresh smooth IVP).
* Observer (31) with the injection -G2 N = G2 m sign(e), m = alpha ||P21|| P21^-1 (n_y = 1), psi
  dropped. With y, u, z held the observer is piecewise affine in x_hat, so it is solved exactly
  in the Filippov sense: in each mode the affine ODE x' = F x + g is propagated by a matrix
  exponential, switching times (e = y - C x_hat crossing 0, or the equivalent injection of the
  sliding motion reaching +-m) are located by brentq to 1e-15 s, and on e = 0 the sliding motion
  x' = (I - G2 C)(A_z x + B_z u) (C G2 = 1) is used while its equivalent injection
  sigma = -C (A_z x + B_z u) satisfies |sigma| <= m.

Output: CSV t,x1,x2,x1_hat,x2_hat,u at the sample times (u: the input held after t).
"""
import argparse
import sys

import numpy as np
from scipy.integrate import solve_ivp
from scipy.linalg import expm
from scipy.optimize import brentq

# (61): rule matrices and memberships.
A1 = np.array([[-1.0, 2.0], [1.0, 4.0]])
A2 = np.array([[-1.0, 1.0], [2.0, 8.0]])
B1 = np.array([0.0, 1.0])
B2 = np.array([0.0, 3.0])
C = np.array([0.0, 1.0])


def h1(z):
    return (np.sin(z) + 1.0) / 2.0


def plant_rhs(x, u, c):
    """(59) with xi = c x2."""
    x1, x2 = x
    s = np.sin(x2)
    return np.array([
        -x1 + (3.0 + s) / 2.0 * x2,
        (3.0 - s) / 2.0 * x1 + 6.0 * x2 - 2.0 * s * x2 + 2.0 * u - s * u + c * x2,
    ])


def affine_flow(F, g, x0, tau):
    """x(tau) for x' = F x + g, x(0) = x0 (augmented matrix exponential)."""
    M = np.zeros((3, 3))
    M[:2, :2] = F
    M[:2, 2] = g
    E = expm(M * tau)
    return E[:2, :2] @ x0 + E[:2, 2]


def first_root(F, g, x0, fun, T, samples=16):
    """First root in (0, T] of fun(x(tau)) along x' = F x + g, x(0) = x0, or None.

    A sign change is looked for on a grid of `samples` intervals (the grid states by powers of
    one matrix exponential), then located by brentq on the exact flow.
    """
    M = np.zeros((3, 3))
    M[:2, :2] = F
    M[:2, 2] = g
    E = expm(M * (T / samples))
    z = np.append(x0, 1.0)
    f_prev = fun(x0)
    for j in range(1, samples + 1):
        z = E @ z
        f_b = fun(z[:2])
        a, b = (j - 1) * T / samples, j * T / samples
        if f_b == 0.0:
            return b
        if f_prev != 0.0 and np.sign(f_b) != np.sign(f_prev):
            return brentq(lambda tau: fun(affine_flow(F, g, x0, tau)), a, b,
                          xtol=1e-15, rtol=4 * np.finfo(float).eps)
        f_prev = f_b
    return None


def observer_interval(xh, y, A, b, G1, G2, m, T, stats):
    """Filippov solution of (31) over [0, T] with y, A = A_z, b = B_z u held (n_y = 1).

    Modes: s = +1 / -1 (e = y - C x_hat of that sign, injection G2 m s) and 0 (sliding on e = 0).
    In mode s, e' = sigma - (C G1) e - m s with sigma = -C (A x_hat + b); so at e = 0 the
    motion slides while |sigma| <= m and otherwise leaves into mode sign(sigma).
    """
    assert abs(C @ G2 - 1.0) < 1e-12, "C G2 must be 1"
    P = np.eye(2) - np.outer(G2, C)
    F = A - np.outer(G1, C)

    def sigma(x):
        return -(C @ (A @ x + b))

    def mode_on_surface(x):
        sg = sigma(x)
        return 0 if abs(sg) <= m else int(np.sign(sg))

    e = y - C @ xh
    mode = int(np.sign(e)) if e != 0.0 else mode_on_surface(xh)
    t = 0.0
    while T - t > 1e-15:
        rest = T - t
        if mode == 0:
            Fs, gs = P @ A, P @ b
            tau = first_root(Fs, gs, xh, lambda x: m - abs(sigma(x)), rest)
            tau = rest if tau is None else tau
            xh = affine_flow(Fs, gs, xh, tau)
            xh = xh + G2 * (y - C @ xh)  # exactly on e = 0 (removes rounding drift)
            stats["slide"] += 1
            if tau < rest:
                mode = int(np.sign(sigma(xh)))
                stats["exit"] += 1
        else:
            g = b + G1 * y + G2 * m * mode
            tau = first_root(F, g, xh, lambda x: y - C @ x, rest)
            if tau is None:
                tau = rest
                xh = affine_flow(F, g, xh, rest)
            else:
                xh = affine_flow(F, g, xh, tau)
                xh = xh + G2 * (y - C @ xh)  # land exactly on e = 0
                mode = mode_on_surface(xh)
                stats["reach"] += 1
        t += tau
    return xh


def vec(text, n=None):
    v = np.array([float(s) for s in text.split(",")])
    if n is not None and v.size != n:
        sys.exit(f"expected {n} comma-separated values, got {text!r}")
    return v


def parse_loop_arguments(doc, step, step_help):
    """The command line of both references: the step flag `step` (default 1e-3), horizon, gains
    (63)-(64), xi = c x2, start, output. Returns the arguments and their `loop_gains`."""
    ap = argparse.ArgumentParser(description=doc, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument(step, type=float, default=1e-3, help=step_help)
    ap.add_argument("--t-end", type=float, default=10.0)
    ap.add_argument("--g1", default="1.5,11.5")
    ap.add_argument("--g2", default="0,1")
    ap.add_argument("--k1", default="3.21,9.20")
    ap.add_argument("--k2", default="1.87,6.23")
    ap.add_argument("--alpha", type=float, default=16.0)
    ap.add_argument("--p21", type=float, default=1.0)
    ap.add_argument("--c", type=float, default=0.5, help="xi = c x2")
    ap.add_argument("--x0", default="1,0.5")
    ap.add_argument("--xhat0", default="0,0")
    ap.add_argument("--out", required=True)
    a = ap.parse_args()
    return a, loop_gains(a)


def loop_gains(a):
    """G1, G2, K1, K2 and the injection gain m = alpha ||P21|| P21^-1 (n_y = 1) of the arguments."""
    G1, G2 = vec(a.g1, 2), vec(a.g2, 2)
    K1, K2 = vec(a.k1, 2), vec(a.k2, 2)
    if a.p21 <= 0:
        sys.exit("P21 must be > 0")
    return G1, G2, K1, K2, a.alpha * abs(a.p21) / a.p21


def main():
    a, (G1, G2, K1, K2, m) = parse_loop_arguments(__doc__, "--h", "communication step")
    x, xh = vec(a.x0, 2), vec(a.xhat0, 2)
    steps = int(np.ceil(a.t_end / a.h - 1e-9))
    stats = {"slide": 0, "reach": 0, "exit": 0}
    rows = []
    for k in range(steps + 1):
        t = min(k * a.h, a.t_end)
        y = C @ x
        w = h1(y)
        u = -(w * K1 + (1.0 - w) * K2) @ xh
        rows.append([t, *x, *xh, u])
        if k == steps:
            break
        T = min((k + 1) * a.h, a.t_end) - t
        sol = solve_ivp(lambda _t, s: plant_rhs(s, u, a.c), (0.0, T), x,
                        method="LSODA", rtol=1e-12, atol=1e-14)
        if not sol.success:
            sys.exit(f"solve_ivp failed at t = {t}: {sol.message}")
        A = w * A1 + (1.0 - w) * A2
        b = (w * B1 + (1.0 - w) * B2) * u
        xh = observer_interval(xh, y, A, b, G1, G2, m, T, stats)
        x = sol.y[:, -1]
    np.savetxt(a.out, np.array(rows), delimiter=",", header="t,x1,x2,x1_hat,x2_hat,u",
               comments="", fmt="%.17e")
    print(f"steps={steps} sliding_segments={stats['slide']} reached={stats['reach']} exits={stats['exit']}",
          file=sys.stderr)


if __name__ == "__main__":
    main()
