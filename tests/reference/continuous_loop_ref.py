#!/usr/bin/env python3
"""The paper's continuous closed loop (59) + (31)/(19) + (34), without sampling: u = -K_z(y) x_hat
at every instant (what the Theorem is about), for measuring what sampling at h costs.

Same plant, memberships and gains as closed_loop_ref.py (imported from it); the observer's sign
term in the Filippov sense: while e = y - C x_hat != 0 the loop is a smooth ODE (the injection
G2 m sign(e) constant), integrated by solve_ivp (DOP853, rtol 1e-12) up to the event e = 0; on
e = 0 it slides, with the equivalent injection nu = y' - C (A_z x_hat + B_z u) (C G2 = 1), i.e.
x_hat' = P (A_z x_hat + B_z u) + G2 y' with P = I - G2 C, while |nu| <= m (an event ends the
sliding when |nu| reaches m; the run reports how often).

Output: CSV t,x1,x2,x1_hat,x2_hat,u at t = k * --h-out.
"""
import os
import sys

import numpy as np
from scipy.integrate import solve_ivp

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from closed_loop_ref import (  # noqa: E402
    A1, A2, B1, B2, C, h1, parse_loop_arguments, plant_rhs, vec,
)


def main():
    a, (G1, G2, K1, K2, m) = parse_loop_arguments(__doc__, "--h-out", "output grid")
    assert abs(C @ G2 - 1.0) < 1e-12, "C G2 must be 1"
    P = np.eye(2) - np.outer(G2, C)

    def parts(s):
        x, xh = s[:2], s[2:]
        y = C @ x
        w = h1(y)
        u = -(w * K1 + (1.0 - w) * K2) @ xh
        A = w * A1 + (1.0 - w) * A2
        b = (w * B1 + (1.0 - w) * B2) * u
        dx = plant_rhs(x, u, a.c)
        return x, xh, y, u, A, b, dx

    def reaching(sign):
        def f(_t, s):
            x, xh, y, u, A, b, dx = parts(s)
            return np.concatenate([dx, A @ xh + b + G1 * (y - C @ xh) + G2 * m * sign])
        return f

    def sliding(_t, s):
        x, xh, y, u, A, b, dx = parts(s)
        return np.concatenate([dx, P @ (A @ xh + b) + G2 * (C @ dx)])

    def nu_margin(_t, s):
        x, xh, y, u, A, b, dx = parts(s)
        return m - abs(C @ dx - C @ (A @ xh + b))

    def e_of(_t, s):
        return C @ s[:2] - C @ s[2:]

    e_of.terminal = True
    nu_margin.terminal = True
    nu_margin.direction = -1

    n = int(round(a.t_end / a.h_out))
    grid = np.arange(n + 1) * a.h_out
    grid[-1] = a.t_end
    s = np.concatenate([vec(a.x0, 2), vec(a.xhat0, 2)])
    t = 0.0
    out_t, out_s = [], []
    stats = {"reach": 0, "exit": 0}
    mode = "slide" if e_of(0.0, s) == 0.0 else "reach"
    while t < a.t_end - 1e-15:
        ev = grid[(grid >= t) & (grid <= a.t_end)]
        if mode == "reach":
            sign = np.sign(e_of(t, s))
            sol = solve_ivp(reaching(sign), (t, a.t_end), s, method="DOP853", rtol=1e-12,
                            atol=1e-14, events=e_of, t_eval=ev, dense_output=False)
        else:
            sol = solve_ivp(sliding, (t, a.t_end), s, method="DOP853", rtol=1e-12, atol=1e-14,
                            events=nu_margin, t_eval=ev)
        if sol.status < 0:
            sys.exit(f"solve_ivp failed at t = {t}: {sol.message}")
        for tt, ss in zip(sol.t, sol.y.T):
            if not out_t or tt > out_t[-1]:
                out_t.append(tt)
                out_s.append(ss)
        t, s = sol.t[-1], sol.y[:, -1]
        if sol.status == 1:  # an event ended the segment
            te = [e for e in sol.t_events if len(e)]
            t = te[0][0]
            s = [e for e in sol.y_events if len(e)][0][0]
            if mode == "reach":
                s = s.copy()
                s[2:] = s[2:] + G2 * (C @ s[:2] - C @ s[2:])  # exactly on e = 0
                mode = "slide"
                stats["reach"] += 1
            else:
                x, xh, y, u, A, b, dx = parts(s)
                nu = C @ dx - C @ (A @ xh + b)
                mode = "reach"
                s = s.copy()
                s[2:] = s[2:] - G2 * 1e-13 * np.sign(nu)  # leave on the side nu pushes to
                stats["exit"] += 1
    rows = []
    for tt, ss in zip(out_t, out_s):
        x, xh, y, u, A, b, dx = parts(ss)
        rows.append([tt, *ss, u])
    np.savetxt(a.out, np.array(rows), delimiter=",", header="t,x1,x2,x1_hat,x2_hat,u",
               comments="", fmt="%.17e")
    print(f"rows={len(rows)} reached={stats['reach']} exits={stats['exit']}", file=sys.stderr)


if __name__ == "__main__":
    main()
