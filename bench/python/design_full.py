#!/usr/bin/env python3
"""The equivalent of `tsfmu design` for the paper example in Python (cvxpy + Clarabel): bounds
a posteriori on the region grid, observer gains (32) and conditions (47), controller LMIs
(55)-(58) min-gain, an eigenvalue re-check of every LMI at the solution, design.json written.

The LMIs are those of scripts/cvxpy_design.py (imported, so both Python numbers use the same
problems as the Rust bench `paper/lmis`); the bounds are computed here on the grid of
examples/paper.toml's [region] (x in [-2, 2]^2, u in [-20, 20], 21 points per axis) instead of
being typed in.

Usage: design_full.py --out design.json            (one design: for the whole-process time)
       design_full.py --out F --repeat N            (also prints the in-process median, JSON)
"""
import argparse
import json
import pathlib
import statistics
import sys
import time

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "scripts"))
import cvxpy_design as cd  # noqa: E402

ALPHA = 16.0
XI_C = 0.5


def bounds(points=21):
    """(22), k1 and k8 sampled on the region, as ts-design's bounds::compute does."""
    g = np.linspace(-2.0, 2.0, points)
    gu = np.linspace(-20.0, 20.0, points)
    A1, A2, B1, B2 = cd.A1, cd.A2, cd.B1[:, 0], cd.B2[:, 0]
    AJ = (A1 + A2) / 2
    x1, x2 = np.meshgrid(g, g, indexing="ij")
    h1 = (np.sin(x2) + 1) / 2
    # A_z - A_j blocks (T = I: the unmeasured state is x1, the measured x2).
    d = h1[..., None, None] * A1 + (1 - h1)[..., None, None] * A2 - AJ
    k = {"k2": np.abs(d[..., 0, 0]).max(), "k3": np.abs(d[..., 0, 1]).max(),
         "k4": np.abs(d[..., 1, 0]).max(), "k5": np.abs(d[..., 1, 1]).max()}
    X1, X2, U = np.meshgrid(g, g, gu, indexing="ij")
    s = np.sin(X2)
    f1 = -X1 + (3 + s) / 2 * X2
    f2 = (3 - s) / 2 * X1 + 6 * X2 - 2 * s * X2 + 2 * U - s * U
    H1 = (s + 1) / 2
    Az = H1[..., None, None] * A1 + (1 - H1)[..., None, None] * A2
    Bz = H1[..., None] * B1 + (1 - H1)[..., None] * B2
    psi1 = f1 - (Az[..., 0, 0] * X1 + Az[..., 0, 1] * X2 + Bz[..., 0] * U)
    psi2 = f2 - (Az[..., 1, 0] * X1 + Az[..., 1, 1] * X2 + Bz[..., 1] * U)
    xi = XI_C * X2
    nx = np.hypot(X1, X2)
    ok = nx > 0
    k["k6"], k["k7"] = np.abs(psi1).max(), np.abs(psi2).max()
    k["k1"] = (np.abs(xi)[X2 != 0] / np.abs(X2[X2 != 0])).max()
    k["k8"] = (np.hypot(psi1, psi2 + xi)[ok] / nx[ok]).max()
    return {n: float(v) for n, v in k.items()}


def recheck(prob):
    """Smallest eigenvalue of every matrix constraint (M >> 0) at the solution (numpy), and
    the largest violation of the scalar ones."""
    eig, viol = np.inf, 0.0
    for c in prob.constraints:
        if c.expr.ndim == 2:
            m = np.asarray(c.expr.value)
            eig = min(eig, float(np.linalg.eigvalsh((m + m.T) / 2).min()))
        else:
            viol = max(viol, float(np.max(c.violation())))
    return {"min_eig": eig, "max_violation": viol}


def design(out):
    k = bounds()
    cd.K = {n: k[n] for n in ("k2", "k3", "k4", "k5", "k6", "k7", "k8")}
    obs = cd.observer()
    ctl, K_l = cd.controller()
    if obs.status != "optimal" or ctl.status not in ("optimal", "optimal_inaccurate"):
        sys.exit(f"design failed: observer {obs.status}, controller {ctl.status}")
    margins = {"observer": recheck(obs), "controller": recheck(ctl)}
    if any(m["min_eig"] < -1e-7 or m["max_violation"] > 1e-7 for m in margins.values()):
        sys.exit(f"re-check failed: {margins}")
    g1 = np.vstack([cd.A12, cd.A22 - cd.AS])  # (32) with T = I
    p21 = [v for v in obs.variables() if v.shape == (1, 1)]
    doc = {
        "format": "tsfmu-design-py",
        "model": "paper",
        "bounds": k,
        "gains": {"G1": g1.tolist(), "G2": [[0.0], [1.0]], "K": [kl.tolist() for kl in K_l],
                  "alpha": ALPHA},
        "recheck_min_margin": margins,
        "p_candidates": [float(v.value[0, 0]) for v in p21],
    }
    pathlib.Path(out).write_text(json.dumps(doc, indent=1))
    return doc


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", required=True)
    ap.add_argument("--repeat", type=int, default=0)
    a = ap.parse_args()
    design(a.out)
    if a.repeat:
        times = []
        for _ in range(a.repeat):
            t0 = time.perf_counter()
            design(a.out)
            times.append(time.perf_counter() - t0)
        print(json.dumps({"design_ms_median": statistics.median(times) * 1e3,
                          "design_ms_min": min(times) * 1e3, "repeat": a.repeat}))


if __name__ == "__main__":
    main()
