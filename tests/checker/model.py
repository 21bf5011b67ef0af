"""The model file (TOML) as the checker reads it: matrices, symbolic plant and memberships, the
dominant model A_j (given or the mean of the rules (62)) and a transformation T of (10)."""
import tomllib
from dataclasses import dataclass, field

import numpy as np
import sympy as sp

from .expr import exact, parse


def _mat(v, rows=None, cols=None, what="matrix"):
    a = np.array(v, dtype=float)
    if a.ndim != 2:
        raise ValueError(f"{what}: expected a matrix, got {v!r}")
    if rows is not None and a.shape[0] != rows or cols is not None and a.shape[1] != cols:
        raise ValueError(f"{what}: expected {rows} x {cols}, got {a.shape}")
    return a


@dataclass
class Model:
    path: str
    raw: dict
    name: str
    states: list
    inputs: list
    outputs: list
    C: np.ndarray
    R: np.ndarray
    A: list
    B: list
    Aj: np.ndarray
    Bj: np.ndarray
    As_file: np.ndarray
    lam: float
    alpha: float
    stated: dict
    region_x: np.ndarray = None
    region_u: np.ndarray = None
    x: list = field(default_factory=list)    # sympy symbols of the states
    u: list = field(default_factory=list)
    y_of_x: list = field(default_factory=list)  # y = C x (exact)
    z_of_x: list = field(default_factory=list)  # premise variables in terms of x
    m_of_x: list = field(default_factory=list)  # raw memberships (before clamp/renormalisation)
    f: list = None                              # plant f(x, u) or None
    xi: list = None                             # xi(x, u) or None

    # The sizes: n_x, n_y, n_u and the number of rules s.
    nx = property(lambda self: len(self.states))
    ny = property(lambda self: len(self.outputs))
    nu = property(lambda self: len(self.inputs))
    s = property(lambda self: len(self.A))


def load(path):
    with open(path, "rb") as fh:
        raw = tomllib.load(fh)
    states, inputs, outputs = raw["states"], raw["inputs"], raw["outputs"]
    nx, nu, ny = len(states), len(inputs), len(outputs)
    C = _mat(raw["C"], ny, nx, "C")
    Rm = _mat(raw["R"], nx, None, "R")
    A = [_mat(r["A"], nx, nx, f"rules[{k}].A") for k, r in enumerate(raw["rules"])]
    B = [_mat(r["B"], nx, nu, f"rules[{k}].B") for k, r in enumerate(raw["rules"])]
    des = raw["design"]
    dom = des.get("dominant", "mean")
    if dom == "mean":
        Aj, Bj = sum(A) / len(A), sum(B) / len(B)
    else:
        Aj, Bj = _mat(dom["A"], nx, nx, "design.dominant.A"), _mat(dom["B"], nx, nu, "design.dominant.B")
    reg = raw.get("region")
    m = Model(path=str(path), raw=raw, name=raw["name"], states=states, inputs=inputs,
              outputs=outputs, C=C, R=Rm, A=A, B=B, Aj=Aj, Bj=Bj,
              As_file=_mat(des["As"], ny, ny, "design.As"), lam=float(des["lambda"]),
              alpha=float(des["alpha"]), stated=dict(raw["bounds"]))
    if reg is not None:
        m.region_x = _mat(reg["x"], nx, 2, "region.x")
        m.region_u = _mat(reg["u"], nu, 2, "region.u") if nu else np.zeros((0, 2))
    m.x = [sp.Symbol(f"x_{k}", real=True) for k in range(nx)]
    m.u = [sp.Symbol(f"u_{k}", real=True) for k in range(nu)]
    Ce = sp.Matrix(ny, nx, lambda i, j: exact(C[i, j]))
    m.y_of_x = list(Ce * sp.Matrix(m.x))
    prem = raw.get("premise", {"names": [], "expressions": []})
    ysyms = {n: m.y_of_x[k] for k, n in enumerate(outputs)}
    m.z_of_x = [parse(e, ysyms) for e in prem.get("expressions", [])]
    zsyms = {n: m.z_of_x[k] for k, n in enumerate(prem.get("names", []))}
    m.m_of_x = [parse(r["membership"], zsyms) for r in raw["rules"]]
    plant = raw.get("plant")
    if plant is not None:
        env = {n: m.x[k] for k, n in enumerate(states)}
        env.update({n: m.u[k] for k, n in enumerate(inputs)})
        for n, v in plant.get("parameters", {}).items():
            env[n] = exact(v)
        m.f = [parse(e, env) for e in plant["f"]]
        m.xi = [parse(e, env) for e in plant.get("xi", [])]
        if m.xi and len(m.xi) != Rm.shape[1]:
            raise ValueError(f"plant.xi has {len(m.xi)} entries, R has {Rm.shape[1]} columns")
    return m


def make_T(C, R, tol=1e-10):
    """A T of (10): T = [N; C], N R = 0, rows of N orthonormal, T invertible; None if none exists."""
    nx, ny = C.shape[1], C.shape[0]
    n1 = nx - ny
    if R.shape[1] == 0 or np.allclose(R, 0):
        Z = np.eye(nx)
    else:
        u, sv, vt = np.linalg.svd(R.T)
        rank = int(np.sum(sv > tol * max(1.0, sv[0])))
        Z = vt[rank:].T                                  # basis of {w : R' w = 0}
    # component of Z outside the row space of C
    Qc, _ = np.linalg.qr(C.T)
    Pp = np.eye(nx) - Qc @ Qc.T
    if n1 == 0:
        N = np.zeros((0, nx))
    else:
        if Z.shape[1] < n1:
            return None
        _, sv, vt = np.linalg.svd(Pp @ Z)
        if len(sv) < n1 or sv[n1 - 1] < tol:
            return None
        N0 = (Z @ vt[:n1].T).T
        q, _ = np.linalg.qr(N0.T)
        N = q[:, :n1].T
    T = np.vstack([N, C])
    if abs(np.linalg.det(T)) < tol:
        return None
    return T


def blocks(M, n1):
    return M[:n1, :n1], M[:n1, n1:], M[n1:, :n1], M[n1:, n1:]
