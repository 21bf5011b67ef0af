#!/usr/bin/env python3
"""The Fig. 1 closed loop as a plain numpy simulation: what a Python user would write instead of
FMUs. Same discretisation as the Rust runtime's default (ts_model::runtime::closed_loop): at each
t_k = k h, y_k = x2, u_k = -K_z(y_k) x_hat_k (34); plant (59) with xi = 0.5 x2 by RK4 with
10 sub-steps of h, observer (31) with the implicit injection (19) in 10 sub-steps, y, u held.

Prints one JSON line: wall_s (fastest of --reps runs), steps, x and x_hat at t_end.
Usage: loop_numpy.py [--reps 3] [--t-end 10] [--h 1e-3]
"""
import argparse
import json
import math
import time

import numpy as np

A1 = np.array([[-1.0, 2.0], [1.0, 4.0]])
A2 = np.array([[-1.0, 1.0], [2.0, 8.0]])
B1 = np.array([0.0, 1.0])
B2 = np.array([0.0, 3.0])
C = np.array([0.0, 1.0])
G1 = np.array([1.5, 11.5])
G2 = np.array([0.0, 1.0])
K1 = np.array([3.21, 9.20])
K2 = np.array([1.87, 6.23])
ALPHA, XI_C = 16.0, 0.5


def f(x, u):
    s = math.sin(x[1])
    return np.array([
        -x[0] + (3.0 + s) / 2.0 * x[1],
        (3.0 - s) / 2.0 * x[0] + 6.0 * x[1] - 2.0 * s * x[1] + 2.0 * u - s * u + XI_C * x[1],
    ])


def rk4(x, u, h, n):
    d = h / n
    for _ in range(n):
        k1 = f(x, u)
        k2 = f(x + 0.5 * d * k1, u)
        k3 = f(x + 0.5 * d * k2, u)
        k4 = f(x + d * k3, u)
        x = x + d / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return x


def observer(xh, y, A, bu, h, n):
    d = h / n
    m = d * ALPHA
    for _ in range(n):
        e = y - C @ xh
        w = xh + d * (A @ xh + bu + G1 * e)
        r = y - C @ w
        en = 0.0 if abs(r) <= m else r - math.copysign(m, r)
        xh = w + G2 * (r - en)
    return xh


def run(t_end, h):
    steps = int(math.ceil(t_end / h - 1e-9))
    x, xh = np.array([1.0, 0.5]), np.zeros(2)
    for k in range(steps):
        hk = min((k + 1) * h, t_end) - min(k * h, t_end)
        y = C @ x
        w1 = (math.sin(y) + 1.0) / 2.0
        u = -(w1 * K1 + (1.0 - w1) * K2) @ xh
        A = w1 * A1 + (1.0 - w1) * A2
        bu = (w1 * B1 + (1.0 - w1) * B2) * u
        x = rk4(x, u, hk, 10)
        xh = observer(xh, y, A, bu, hk, 10)
    return steps, x, xh


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--t-end", type=float, default=10.0)
    ap.add_argument("--h", type=float, default=1e-3)
    a = ap.parse_args()
    best = float("inf")
    for _ in range(a.reps):
        t0 = time.perf_counter()
        steps, x, xh = run(a.t_end, a.h)
        best = min(best, time.perf_counter() - t0)
    print(json.dumps({"wall_s": best, "steps": steps, "x": x.tolist(), "x_hat": xh.tolist()}))


if __name__ == "__main__":
    main()
