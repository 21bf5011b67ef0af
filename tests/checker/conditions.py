"""Every condition of the Theorem in the sound reading (docs/certificate.md sections 3-4),
assembled by the checker from the certificate's matrices and checked by eigenvalues."""
from dataclasses import dataclass

import numpy as np
from scipy.linalg import sqrtm

from .model import blocks


@dataclass
class Item:
    name: str
    value: float
    requirement: str
    passed: bool
    detail: str = ""

    def __str__(self):
        return (f"{self.name}: {'ok' if self.passed else 'FAILED'} (value {self.value:.6g}, "
                f"needs {self.requirement}){' ' + self.detail if self.detail else ''}")


def sym(M):
    M = np.asarray(M, dtype=float)
    return 0.5 * (M + M.T)


def emax(M):
    return float(np.linalg.eigvalsh(sym(M))[-1])


def emin(M):
    return float(np.linalg.eigvalsh(sym(M))[0])


def nrm(M):
    M = np.asarray(M, dtype=float)
    return float(np.linalg.norm(M, 2)) if M.size else 0.0


def omega_of(C):
    """Omega = (C C')^-1, the weight of e^21 in the observer's decay (docs/certificate.md)."""
    C = np.asarray(C, dtype=float)
    return sym(np.linalg.inv(C @ C.T))


def W_of(T, C):
    """W = (T' blkdiag(I, Omega) T)^(1/2)."""
    T = np.asarray(T, dtype=float)
    ny = np.asarray(C).shape[0]
    n1 = T.shape[0] - ny
    Wt = np.eye(T.shape[0])
    Wt[n1:, n1:] = omega_of(C)
    W = np.real(sqrtm(T.T @ Wt @ T))
    return sym(W)


def structure(model, T, G1, G2):
    """(10) for T, T G2 = [0; I], and D12, A_s from the exported G1."""
    items = []
    nx, ny = model.nx, model.ny
    n1 = nx - ny
    T = np.asarray(T, dtype=float)
    if T.shape != (nx, nx):
        return [Item("T (10)", float("nan"), f"{nx} x {nx}", False, f"shape {T.shape}")], None
    sv = np.linalg.svd(T, compute_uv=False)
    inv_ok = sv[-1] > 1e-10 * sv[0]
    items.append(Item("T invertible (10)", float(sv[-1] / sv[0]), "> 1e-10 (1/cond)", bool(inv_ok)))
    if not inv_ok:
        return items, None
    Ti = np.linalg.inv(T)
    target = np.hstack([np.zeros((ny, n1)), np.eye(ny)])
    e1 = float(np.max(np.abs(model.C @ Ti - target)))
    items.append(Item("C T^-1 = [0 I] (10)", e1, "<= 1e-9", e1 <= 1e-9))
    TR = T @ model.R
    e2 = float(np.max(np.abs(TR[:n1]))) if TR.size and n1 else 0.0
    items.append(Item("T R = [0; *] (10)", e2, "<= 1e-9 ||R||", e2 <= 1e-9 * max(1.0, nrm(model.R))))
    TG2 = T @ np.asarray(G2, dtype=float)
    e3 = float(np.max(np.abs(TG2 - np.vstack([np.zeros((n1, ny)), np.eye(ny)]))))
    items.append(Item("T G2 = [0; I]", e3, "<= 1e-9", e3 <= 1e-9))
    Ab = T @ model.Aj @ Ti
    a11, a12, a21, a22 = blocks(Ab, n1)
    gb = T @ np.asarray(G1, dtype=float)
    D12 = a12 - gb[:n1]
    As = a22 - gb[n1:]
    return items, dict(Ti=Ti, A11=a11, A12=a12, A21=a21, A22=a22, D12=D12, As=As, n1=n1)


def observer(model, st, used, obs, lam, alpha, E11, E21, delta):
    """(O1)-(O5) in the proof's order."""
    items = []
    h = delta / 2
    P11, P21 = np.atleast_2d(obs["P11"]), np.atleast_2d(obs["P21"])
    Qt, Q21 = np.atleast_2d(obs["Q_tilde"]), np.atleast_2d(obs["Q21"])
    p11 = float(obs["p11"])
    n1, ny = st["n1"], model.ny
    P11 = P11.reshape(n1, n1) if n1 else np.zeros((0, 0))
    Qt = Qt.reshape(n1, n1) if n1 else np.zeros((0, 0))
    As, A11, A21 = st["As"], st["A11"], st["A21"]

    def ge(name, val, req_text, thr):
        items.append(Item(name, val, f"{req_text} {thr:.3g}", val >= thr and val > 0))

    # (O1) = (20)
    v = -emax(As.T @ P21 + P21 @ As + Q21)
    ge("(20)", v, "-lambda_max(A_s' P21 + P21 A_s + Q21) >=", h)
    ge("(20) P21 > 0", emin(P21), "lambda_min(P21) >=", h)
    ge("(20) Q21 > 0", emin(Q21), "lambda_min(Q21) >=", h)
    # (O2) = (25)
    if n1:
        v = -emax(A11.T @ P11 + P11 @ A11 + Qt)
        ge("(25)", v, "-lambda_max(A11' P11 + P11 A11 + Q~) >=", h)
        ge("(25) P11 > 0", emin(P11), "lambda_min(P11) >=", h)
        ge("(25) Q~ > 0", emin(Qt), "lambda_min(Q~) >=", h)
        pn = nrm(P11)
        items.append(Item("P11 <= p11 I", p11 - pn, ">= -1e-9 p11", p11 - pn >= -1e-9 * max(1.0, p11),
                          f"||P11|| = {pn:.6g}, p11 = {p11:.6g}"))
    else:
        pn = 0.0
    pe = max(p11, pn)   # the sound term uses ||P11|| <= pe
    # (O3) = (46), sound: 2 k2 ||P11|| I
    k2 = used["k2"]
    Om = omega_of(model.C)
    M = np.block([[Qt - (2 * k2 * pe + lam) * np.eye(n1), -A21.T @ P21],
                  [-P21 @ A21, Q21 - lam * Om]]) if n1 else Q21 - lam * Om
    ge("(46)", emin(M), "lambda_min([[Q~ - 2 k2 ||P11|| I - lambda I, -A21' P21], [*, Q21 - lambda Omega]]) >=", h)
    # (O4) alpha (47)
    p21n = nrm(P21)
    r = pn / p21n
    k3e = used["k3"] + nrm(st["D12"])
    xi21 = used["xi21"] if "xi21" in used else used["CR_norm"] * used["k1"] * used["y_max"]
    need = k3e * E11 * r + used["k4"] * E11 + used["k5"] * E21 + used["k7"] + xi21
    items.append(Item("alpha (47)", alpha - need, "> 0", alpha - need > 0,
                      f"alpha = {alpha:.6g} must exceed k3e E11 r + k4 E11 + k5 E21 + k7 + ||CR|| k1 y_max "
                      f"= {need:.6g} (r = {r:.6g}, k3e = {k3e:.6g}, xi21 = {xi21:.6g})"))
    # (O5) k6 ball
    k6 = used["k6"]
    rho = 2 * k6 * pe / lam if k6 > 0 else 0.0
    items.append(Item("k6 ball (30)", E11 - rho, "> 0", E11 - rho > 0 if k6 > 0 else True,
                      f"rho_e = 2 k6 p11 / lambda = {rho:.6g}, E11 = {E11:.6g}"))
    return items


def controller(model, W, ctrl, K, lam, k8, delta):
    """(C1) = (55) for every ordered (i, l), H > 0, mu > 0."""
    items = []
    h = delta / 2
    H = np.atleast_2d(np.asarray(ctrl["H"], dtype=float))
    mu = float(ctrl["mu"])
    nx, s = model.nx, model.s
    I = np.eye(nx)
    Z = np.zeros((nx, nx))
    F = {}
    for i in range(s):
        for l in range(s):
            S = np.asarray(K[l], dtype=float) @ H
            g = model.A[i] @ H - model.B[i] @ S
            F[i, l] = np.block([[g + g.T + mu * I, model.B[i] @ S, k8 * H],
                                [(model.B[i] @ S).T, -lam * (H @ W + W @ H) + lam * I, Z],
                                [k8 * H, Z, -mu * I]])
    for i in range(s):
        for l in range(s):
            if s == 1:
                G, name = F[0, 0], "(55) F_11"
            else:
                G, name = 2 / (s - 1) * F[i, i] + F[i, l] + F[l, i], f"(55) i={i + 1} l={l + 1}"
            v = -emax(G)
            items.append(Item(name, v, f"-lambda_max >= {h:.3g}", v >= h and v > 0))
            if s == 1:
                break
        if s == 1:
            break
    items.append(Item("H > 0", emin(H), f">= {h:.3g}", emin(H) >= h and emin(H) > 0))
    items.append(Item("mu > 0", mu, f">= {h:.3g}", mu >= h and mu > 0))
    return items
