"""A certificate made by the checker itself, in design.json's layout (report.certificate), for
unit tests of `check` that do not depend on the Rust design: (32) gains, the observer SDP of
certify.py, and the controller LMIs (55) solved for H, S_l, mu (K_l = S_l H^-1)."""
import json

import cvxpy as cp
import numpy as np

from . import conditions as cond
from .bounds import own_values
from .certify import BIG, _psd, _solve, observer_sdp
from .model import load, make_T


def controller_design(model, W, lam, k8):
    nx, nu, s = model.nx, model.nu, model.s
    t, mu = cp.Variable(), cp.Variable()
    H = cp.Variable((nx, nx), symmetric=True)
    S = [cp.Variable((nu, nx)) for _ in range(s)]
    I, Z = np.eye(nx), np.zeros((nx, nx))
    F = {}
    for i in range(s):
        for l in range(s):
            BS = model.B[i] @ S[l]
            g = model.A[i] @ H - BS
            F[i, l] = cp.bmat([[g + g.T + mu * I, BS, k8 * H],
                               [BS.T, -lam * (H @ W + W @ H) + lam * I, Z],
                               [k8 * H, Z, -mu * I]])
    cons = [t <= 1, H >> t * I, mu >= t, H << BIG * I, mu <= 1e3 * BIG]
    for i in range(s):
        for l in range(s):
            G = F[0, 0] if s == 1 else 2 / (s - 1) * F[i, i] + F[i, l] + F[l, i]
            cons.append(_psd(G) << -t * np.eye(3 * nx))
    prob = cp.Problem(cp.Maximize(t), cons)
    if not _solve(prob) or t.value is None or t.value <= 0:
        return None
    Hv = H.value
    return dict(H=Hv, mu=float(mu.value), K=[Sl.value @ np.linalg.inv(Hv) for Sl in S]), float(t.value)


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
    W = cond.W_of(T)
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
