"""certify_gains: the checker's own SDP search (cvxpy, Clarabel then SCS) for a certificate of
given gains under the sound conditions, then the same eigenvalue checks as `check`."""
import numpy as np
import cvxpy as cp

from . import conditions as cond
from .bounds import own_values
from .core import Result, verify
from .model import load, make_T

BIG = 1e4


def _psd(M):
    return 0.5 * (M + M.T)


def _solve(prob):
    for solver in ("CLARABEL", "SCS"):
        try:
            prob.solve(solver=solver)
        except cp.error.SolverError:
            continue
        if prob.status in ("optimal", "optimal_inaccurate"):
            return True
    return False


def observer_sdp(model, st, vals, alpha, lam, E11, E21, p21=None):
    """Maximises the margin t of (20), (25), P11 <= p11 I, (46) (sound), with the alpha condition
    made linear by P21 >= q I (||P21|| >= q) and the k6 ball. None if infeasible."""
    n1, ny = st["n1"], model.ny
    As, A11, A21 = st["As"], st["A11"], st["A21"]
    c0 = vals["k4"] * E11 + vals["k5"] * E21 + vals["k7"] + vals["CR_norm"] * vals["k1"] * vals["y_max"]
    if not alpha > c0:
        return None, f"alpha (47): alpha = {alpha:.6g} <= k4 E11 + k5 E21 + k7 + ||CR|| k1 y_max = {c0:.6g}"
    k3e = vals["k3"] + cond.nrm(st["D12"])
    t = cp.Variable()
    q = cp.Variable()
    if p21 is None:
        P21 = cp.Variable((ny, ny), symmetric=True)
    else:  # the exported injection fixes P21 up to a positive factor
        c21 = cp.Variable()
        P21 = c21 * cp.Constant(cond.sym(np.asarray(p21, dtype=float).reshape(ny, ny)))
    Q21 = cp.Variable((ny, ny), symmetric=True)
    Iy = np.eye(ny)
    cons = [t <= 1, _psd(As.T @ P21 + P21 @ As + Q21) << -t * Iy, P21 >> t * Iy, Q21 >> t * Iy,
            P21 >> q * Iy, P21 << BIG * Iy, Q21 << BIG * Iy]
    if n1:
        In = np.eye(n1)
        P11 = cp.Variable((n1, n1), symmetric=True)
        Qt = cp.Variable((n1, n1), symmetric=True)
        p11 = cp.Variable()
        Om = cond.omega_of(model.C)
        M = cp.bmat([[Qt - (2 * vals["k2"] * p11 + lam) * In, -A21.T @ P21],
                     [-P21 @ A21, Q21 - lam * Om]])
        cons += [_psd(A11.T @ P11 + P11 @ A11 + Qt) << -t * In, P11 >> t * In, Qt >> t * In,
                 P11 << p11 * In, Qt << BIG * In, _psd(M) >> t * np.eye(n1 + ny),
                 k3e * E11 * p11 <= (alpha - c0) * q * (1 - 1e-6)]
        if vals["k6"] > 0:
            cons.append(2 * vals["k6"] * p11 <= lam * E11 * (1 - 1e-6))
    else:
        cons += [_psd(Q21 - lam * cond.omega_of(model.C)) >> t * Iy]
    prob = cp.Problem(cp.Maximize(t), cons)
    if not _solve(prob) or t.value is None or t.value <= 0:
        return None, f"observer SDP: no certificate with a positive margin (status {prob.status}, t = {t.value})"
    obs = dict(P21=cond.sym(P21.value), Q21=Q21.value,
               P11=P11.value if n1 else np.zeros((0, 0)), Q_tilde=Qt.value if n1 else np.zeros((0, 0)),
               p11=float(p11.value) if n1 else 0.0)
    if n1:  # tighten p11 to ||P11|| (the solver's p11 may sit above)
        obs["p11"] = max(cond.nrm(obs["P11"]), 1e-300) * (1 + 1e-12)
    return (obs, float(t.value)), None


def sym_basis(n):
    out = []
    for i in range(n):
        for j in range(i, n):
            E = np.zeros((n, n))
            E[i, j] = E[j, i] = 1.0
            out.append(E)
    return out


def affine_lmi(fn, x, nvars):
    """fn(v) -> symmetric matrix, affine in the numeric vector v: as a cvxpy expression of the
    variable vector x (one matrix-vector product: fast to canonicalise)."""
    z = np.zeros(nvars)
    G0 = fn(z)
    cols = []
    for k in range(nvars):
        e = z.copy()
        e[k] = 1.0
        cols.append((fn(e) - G0).ravel(order="F"))
    n = G0.shape[0]
    X = cp.reshape(np.array(cols).T @ x + G0.ravel(order="F"), (n, n), order="F")
    return 0.5 * (X + X.T)


def f_il(model, H, S, mu, lam, k8, W, i, l):
    nx = model.nx
    I, Z = np.eye(nx), np.zeros((nx, nx))
    BS = model.B[i] @ S
    g = model.A[i] @ H - BS
    return np.block([[g + g.T + mu * I, BS, k8 * H],
                     [BS.T, -lam * (H @ W + W @ H) + lam * I, Z],
                     [k8 * H, Z, -mu * I]])


def controller_sdp(model, W, K, lam, k8):
    nx, s = model.nx, model.s
    basis = sym_basis(nx)
    nh = len(basis)
    nv = nh + 2                       # H coordinates, mu, t
    x = cp.Variable(nv)

    def unpack(v):
        H = sum(c * E for c, E in zip(v[:nh], basis))
        return H, v[nh], v[nh + 1]

    cons = [x[nh + 1] <= 1, x[nh] >= x[nh + 1], x[nh] <= 1e3 * BIG]
    cons.append(affine_lmi(lambda v: unpack(v)[0] - unpack(v)[2] * np.eye(nx), x, nv) >> 0)
    cons.append(affine_lmi(lambda v: BIG * np.eye(nx) - unpack(v)[0], x, nv) >> 0)

    def G(v, i, l):
        H, mu, t = unpack(v)
        F = lambda a, b: f_il(model, H, np.asarray(K[b]) @ H, mu, lam, k8, W, a, b)  # noqa: E731
        M = F(0, 0) if s == 1 else 2 / (s - 1) * F(i, i) + F(i, l) + F(l, i)
        return -M - t * np.eye(3 * nx)
    for i in range(s):
        for l in range(s):
            cons.append(affine_lmi(lambda v, i=i, l=l: G(v, i, l), x, nv) >> 0)
            if s == 1:
                break
        if s == 1:
            break
    prob = cp.Problem(cp.Maximize(x[nh + 1]), cons)
    if not _solve(prob) or x.value is None or x.value[nh + 1] <= 0:
        tv = None if x.value is None else x.value[nh + 1]
        return None, f"(55): no H, mu with a positive margin (status {prob.status}, t = {tv})"
    H, mu, t = unpack(x.value)
    return (dict(H=H, mu=float(mu)), float(t)), None


def certify_gains(model_toml_path, g1, g2, k_list, alpha, lam, p21=None, T=None, E11=None, E21=None):
    """Searches a certificate of the gains (G1 = g1, G2 = g2, K_l = k_list[l], alpha) on the model
    at lambda = lam, with the checker's own T (unless given) and its own bounds, then checks it.
    p21: the exported P21 of the injection (19), if given the certificate's P21 is a positive
    multiple of it (for n_y = 1 it is irrelevant)."""
    model = load(model_toml_path)
    T = make_T(model.C, model.R) if T is None else np.asarray(T, dtype=float)
    res = Result(passed=True)
    if T is None:
        res.passed = False
        res.failures.append("T (10): no T = [N; C] with N R = 0 exists")
        return res
    E11 = float(model.stated["ev11"]) if E11 is None else E11
    E21 = float(model.stated["ev21"]) if E21 is None else E21
    nx, ny, nu = model.nx, model.ny, model.nu
    G1 = np.asarray(g1, dtype=float).reshape(nx, ny)
    G2 = np.asarray(g2, dtype=float).reshape(nx, ny)
    K = [np.asarray(k, dtype=float).reshape(nu, nx) for k in k_list]
    items, st = cond.structure(model, T, G1, G2)
    if st is None or not all(i.passed for i in items):
        res.items = items
        res.failures = [str(i) for i in items if not i.passed]
        res.passed = False
        return res
    vals = own_values(model, T)
    res.notes.append("bounds (checker's own): " + ", ".join(f"{k} = {v:.6g}" for k, v in vals.items()))
    if any(not np.isfinite(v) for v in vals.values()):
        res.failures.append("bounds: " + ", ".join(k for k, v in vals.items() if not np.isfinite(v)) + " not provable")
        res.passed = False
        return res
    o, err = observer_sdp(model, st, vals, float(alpha), float(lam), E11, E21, p21)
    if err:
        res.failures.append(err)
    W = cond.W_of(T, model.C)
    c, err2 = controller_sdp(model, W, K, float(lam), vals["k8"])
    if err2:
        res.failures.append(err2)
    if err or err2:
        res.passed = False
        return res
    (obs, t_o), (ctrl, t_c) = o, c
    delta = 0.99 * min(t_o, t_c)
    out = verify(model, T, G1, G2, K, float(alpha), float(lam), E11, E21, delta, vals, obs, ctrl,
                 p21=p21, check_bounds=False, result=res)
    res = out if isinstance(out, Result) else out[0]
    res.certificate = dict(T=T, delta=delta, bounds=vals, observer=obs, controller=ctrl)
    return res
