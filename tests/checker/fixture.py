"""A certificate made by the checker itself, in design.json's layout (report.certificate), for
unit tests of `check` that do not depend on the Rust design: (32) gains, the observer SDP of
certify.py, and the controller LMIs (55) solved for H, S_l, mu (K_l = S_l H^-1)."""
import json

import cvxpy as cp
import numpy as np

from . import conditions as cond
from .bounds import own_values
from .certify import BIG, _solve, affine_lmi, f_il, observer_sdp, sym_basis
from .model import load, make_T


def controller_design(model, W, lam, k8):
    """(55) solved for H, S_l, mu with the largest margin t <= 1 (affine LMIs, fast to build)."""
    nx, nu, s = model.nx, model.nu, model.s
    basis = sym_basis(nx)
    nh, ns = len(basis), nu * nx
    nv = nh + s * ns + 2
    x = cp.Variable(nv)

    def unpack(v):
        H = sum(c * E for c, E in zip(v[:nh], basis))
        S = [v[nh + l * ns: nh + (l + 1) * ns].reshape(nu, nx) for l in range(s)]
        return H, S, v[-2], v[-1]

    cons = [x[-1] <= 1, x[-2] >= x[-1], x[-2] <= 1e3 * BIG,
            affine_lmi(lambda v: unpack(v)[0] - unpack(v)[3] * np.eye(nx), x, nv) >> 0,
            affine_lmi(lambda v: BIG * np.eye(nx) - unpack(v)[0], x, nv) >> 0]

    def G(v, i, l):
        H, S, mu, t = unpack(v)
        F = lambda a, b: f_il(model, H, S[b], mu, lam, k8, W, a, b)  # noqa: E731
        M = F(0, 0) if s == 1 else 2 / (s - 1) * F(i, i) + F(i, l) + F(l, i)
        return -M - t * np.eye(3 * nx)
    for i in range(s):
        for l in range(s):
            cons.append(affine_lmi(lambda v, i=i, l=l: G(v, i, l), x, nv) >> 0)
    prob = cp.Problem(cp.Maximize(x[-1]), cons)
    if not _solve(prob) or x.value is None or x.value[-1] <= 0:
        return None
    H, S, mu, t = unpack(x.value)
    return dict(H=H, mu=float(mu), K=[Sl @ np.linalg.inv(H) for Sl in S]), float(t)


def _rows(a):
    return np.atleast_2d(np.asarray(a, dtype=float)).tolist()


def make_design(model_path, out_path=None, lam=None, alpha=None):
    """design.json-like dict (and file) certified by the checker's own SDPs; None parts if infeasible."""
    m = load(model_path)
    lam = m.lam if lam is None else lam
    alpha = m.alpha if alpha is None else alpha
    T = make_T(m.C, m.R)
    n1 = m.nx - m.ny
    Ti = np.linalg.inv(T)
    Ab = T @ m.Aj @ Ti
    G1 = Ti @ np.vstack([Ab[:n1, n1:], Ab[n1:, n1:] - m.As_file])
    G2 = Ti @ np.vstack([np.zeros((n1, m.ny)), np.eye(m.ny)])
    _, st = cond.structure(m, T, G1, G2)
    vals = own_values(m, T)
    E11, E21 = float(m.stated["ev11"]), float(m.stated["ev21"])
    o, err = observer_sdp(m, st, vals, alpha, lam, E11, E21)
    W = cond.W_of(T, m.C)
    c = controller_design(m, W, lam, vals["k8"])
    obs, t_o = o if o else (None, 1.0)
    ctrl, t_c = c if c else (None, 1.0)
    delta = 0.99 * min(t_o, t_c)
    K = ctrl["K"] if ctrl else [np.zeros((m.nu, m.nx))] * m.s
    cert = {
        "reading": "sound", "guarantee": "asymptotic" if vals["k6"] == 0 else "ultimately-bounded",
        "first_failure": None if (obs and ctrl) else (err or "(55)"),
        "T": _rows(T), "W": _rows(W), "n1": n1, "lambda": lam, "alpha": alpha, "E11": E11, "E21": E21,
        "delta": delta, "A_s": _rows(st["As"]), "D12": _rows(st["D12"]),
        "bounds": {**{k: {"value": float(vals[k]), "method": "checker"} for k in
                      ("k1", "k2", "k3", "k4", "k5", "k6", "k7", "k8")},
                   "k3e": float(vals["k3"] + cond.nrm(st["D12"])), "y_max": float(vals["y_max"]),
                   "CR_norm": float(vals["CR_norm"])},
        "observer": None if obs is None else {
            "P11": _rows(obs["P11"]) if n1 else [], "P21": _rows(obs["P21"]),
            "Q_tilde": _rows(obs["Q_tilde"]) if n1 else [], "Q21": _rows(obs["Q21"]), "p11": obs["p11"]},
        "controller": None if ctrl is None else {"H": _rows(ctrl["H"]), "mu": ctrl["mu"],
                                                 "K": [_rows(k) for k in K]},
    }
    d = {"format": 1, "model": m.name,
         "gains": {"source": "designed", "g1": _rows(G1), "g2": _rows(G2), "k": [_rows(k) for k in K],
                   "alpha": alpha, "p21": _rows(obs["P21"] * 0.5) if obs else [[1.0]]},
         "report": {"passed": bool(obs and ctrl), "certificate": cert}}
    if out_path is not None:
        with open(out_path, "w") as fh:
            json.dump(d, fh, indent=1)
    return d
