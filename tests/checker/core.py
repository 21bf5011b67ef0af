"""check(model, design.json): the independent verdict on a certificate."""
import json
from dataclasses import dataclass, field

import numpy as np

from . import conditions as cond
from .bounds import all_bounds
from .model import load

BOUND_NAMES = ("k1", "k2", "k3", "k4", "k5", "k6", "k7", "k8")


@dataclass
class Result:
    passed: bool
    failures: list = field(default_factory=list)     # one string per failed item, naming it
    items: list = field(default_factory=list)        # every Item checked (conditions, consistency)
    bounds: list = field(default_factory=list)       # every BoundCheck
    notes: list = field(default_factory=list)        # disagreements that do not decide the verdict
    reported: object = None                          # design.json's report.passed (check only)
    certificate: dict = None                         # certify_gains: the certificate it found

    def names(self):
        return " | ".join(self.failures)

    def __str__(self):
        lines = [f"verdict: {'CERTIFIED' if self.passed else 'NOT CERTIFIED'}"
                 + ("" if self.reported is None else f" (design.json says passed = {self.reported})")]
        lines += ["bounds:"] + [f"  {b}" for b in self.bounds]
        lines += ["conditions:"] + [f"  {i}" for i in self.items]
        if self.failures:
            lines += ["failed:"] + [f"  {f}" for f in self.failures]
        if self.notes:
            lines += ["notes:"] + [f"  {n}" for n in self.notes]
        return "\n".join(lines)


def _m(v):
    return np.atleast_2d(np.asarray(v, dtype=float))


def _rows(v, r, c):
    a = np.asarray(v, dtype=float)
    return a.reshape(r, c)


def verify(model, T, G1, G2, K, alpha, lam, E11, E21, delta, used, obs, ctrl, p21=None,
           check_bounds=True, result=None):
    """Assembles and checks every item; used: the bounds the certificate used (dict)."""
    res = result or Result(passed=True)
    items, st = cond.structure(model, T, G1, G2)
    res.items += items
    if check_bounds:
        bcs, _ = all_bounds(model, np.asarray(T, dtype=float), used)
        res.bounds += bcs
        for b in bcs:
            if not b.ok:
                res.failures.append(f"bound {b.name}: used {b.used:.6g} is not proved >= its supremum "
                                    f"(checker: {b.value} by {b.method}) {b.detail}".strip())
    if st is None:
        res.failures += [str(i) for i in res.items if not i.passed]
        res.passed = False
        return res
    W = cond.W_of(np.asarray(T, dtype=float), model.C)
    if obs is None:
        res.failures.append("observer certificate missing (P11, P21, Q~, Q21, p11): (20)/(25)/(46) not shown")
    else:
        res.items += cond.observer(model, st, used, obs, lam, alpha, E11, E21, delta)
        if p21 is not None:
            P21 = _m(obs["P21"])
            p = _m(p21)
            c = float(np.sum(p * P21) / np.sum(P21 * P21))
            err = float(np.linalg.norm(p - c * P21) / max(np.linalg.norm(p), 1e-300))
            res.items.append(cond.Item("gains.p21 = c P21, c > 0", min(c, 1 - err), "c > 0, residual <= 1e-9",
                                       c > 0 and err <= 1e-9, f"c = {c:.6g}, relative residual {err:.2g}"))
    if ctrl is None:
        res.failures.append("controller certificate missing (H, mu): (55) not shown")
    else:
        res.items += cond.controller(model, W, ctrl, K, lam, used["k8"], delta)
    res.failures += [str(i) for i in res.items if not i.passed]
    res.passed = not res.failures
    return res, st, W


def check(model_toml_path, design_json_path, check_bounds=True):
    """The independent verdict on design.json for the model file. Returns a Result."""
    model = load(model_toml_path)
    with open(design_json_path) as fh:
        d = json.load(fh)
    rep = d.get("report", {})
    res = Result(passed=True, reported=rep.get("passed"))
    cert = rep.get("certificate")
    g = d.get("gains")
    if cert is None or g is None:
        res.passed = False
        res.failures.append("design.json has no report.certificate or gains")
        return res
    nx, ny, nu = model.nx, model.ny, model.nu
    T = _rows(cert["T"], nx, nx)
    G1, G2 = _rows(g["g1"], nx, ny), _rows(g["g2"], nx, ny)
    K = [_rows(k, nu, nx) for k in g["k"]]
    if len(K) != model.s:
        res.failures.append(f"gains.k has {len(K)} matrices, the model has {model.s} rules")
        res.passed = False
        return res
    alpha = float(g["alpha"])
    lam = float(cert["lambda"])
    E11, E21 = float(cert["E11"]), float(cert["E21"])
    delta = float(cert.get("delta") or 0.0)
    bnd = cert["bounds"]
    used = {k: float(bnd[k]["value"]) for k in BOUND_NAMES}
    used["y_max"] = float(bnd["y_max"])
    # docs/certificate.md: ||C R|| k1 y_max bounds ||xi^21||; the Rust writes CR_norm and/or xi21
    # (a bound of sup ||C R xi|| on the region, which the checker then proves itself)
    if "CR_norm" in bnd:
        used["CR_norm"] = float(bnd["CR_norm"])
    if "xi21" in bnd:
        used["xi21"] = float(bnd["xi21"])
    if "CR_norm" not in bnd and "xi21" not in bnd:
        res.failures.append("bounds: neither CR_norm nor xi21 in the certificate")
        res.passed = False
        return res
    obs, ctrl = cert.get("observer"), cert.get("controller")
    if cert.get("reading", "sound") != "sound":
        res.notes.append(f"certificate reading is {cert.get('reading')!r}: the checker checks the sound conditions")
    out = verify(model, T, G1, G2, K, alpha, lam, E11, E21, delta, used, obs, ctrl,
                 p21=g.get("p21"), check_bounds=check_bounds, result=res)
    if isinstance(out, Result):
        return out
    res, st, W = out
    # consistency of the certificate's own fields with what the checker computed (notes, and
    # failures where the exported controller would differ from the certified one)
    _consistency(res, model, cert, g, st, W, alpha, E11, E21, used)
    k6b = {b.name: b for b in res.bounds}.get("k6")
    if k6b is not None and k6b.value == 0.0 and "symbolic" in k6b.method and used["k6"] > 0:
        res.notes.append(f"psi == 0 exactly (symbolic) but the certificate uses k6 = {used['k6']:.3g} > 0: "
                         f"its guarantee is {cert.get('guarantee')!r} where k6 = 0 gives 'asymptotic'")
    res.passed = not res.failures
    return res


def _close(a, b, tol=1e-9):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return a.shape == b.shape and np.allclose(a, b, rtol=tol, atol=tol)


def _consistency(res, model, cert, g, st, W, alpha, E11, E21, used):
    n1 = st["n1"]
    if "W" in cert and not _close(_m(cert["W"]).reshape(W.shape), W, 1e-7):
        res.notes.append("certificate W differs from sqrtm(T'T)")
    if "A_s" in cert and not _close(_m(cert["A_s"]).reshape(st["As"].shape), st["As"], 1e-7):
        res.notes.append(f"certificate A_s {cert['A_s']} differs from A_j^22 - g_2 = {st['As'].tolist()}")
    if "D12_norm" in cert and abs(float(cert["D12_norm"]) - cond.nrm(st["D12"])) > 1e-7 * max(1, cond.nrm(st["D12"])):
        res.notes.append(f"certificate D12_norm {cert['D12_norm']} differs from ||A_j^12 - g_1|| = {cond.nrm(st['D12'])}")
    if "D12" in cert and n1 and not _close(np.asarray(cert["D12"], dtype=float).reshape(st["D12"].shape), st["D12"], 1e-7):
        res.notes.append(f"certificate D12 {cert['D12']} differs from A_j^12 - g_1 = {st['D12'].tolist()}")
    if "n1" in cert and int(cert["n1"]) != n1:
        res.notes.append(f"certificate n1 = {cert['n1']}, checker {n1}")
    if "alpha" in cert and abs(float(cert["alpha"]) - alpha) > 1e-12 * max(1, abs(alpha)):
        res.notes.append(f"certificate alpha {cert['alpha']} differs from the exported gains.alpha {alpha}")
    k3e = cert.get("bounds", {}).get("k3e")
    if k3e is not None:
        mine = used["k3"] + cond.nrm(st["D12"])
        if float(k3e) < mine * (1 - 1e-9) - 1e-12:
            res.failures.append(f"bound k3e: certificate {k3e} < k3 + ||D12|| = {mine}")
    ctrl = cert.get("controller")
    if ctrl is not None and ctrl.get("K") is not None:
        for l, (kc, ke) in enumerate(zip(ctrl["K"], g["k"])):
            if not _close(kc, ke, 1e-9):
                res.failures.append(f"gains.k[{l}] differs from the certified controller.K[{l}]")
    _validity(res, model, cert, st)
    st_b = model.stated
    if abs(E11 - float(st_b["ev11"])) > 1e-12 or abs(E21 - float(st_b["ev21"])) > 1e-12:
        res.notes.append(f"certificate E11, E21 = {E11}, {E21}; model file ev11, ev21 = {st_b['ev11']}, {st_b['ev21']}")
    k6 = used["k6"]
    gt = cert.get("guarantee")
    expect = "asymptotic" if k6 == 0 else "ultimately-bounded"
    ub = cert.get("ultimate_bound")
    obs = cert.get("observer")
    if k6 > 0 and ub is not None and obs:
        pe = max(float(obs["p11"]), cond.nrm(_m(obs["P11"])) if st["n1"] else 0.0)
        rho = 2 * k6 * pe / float(cert["lambda"])
        if float(ub) < rho * (1 - 1e-9):
            res.notes.append(f"ultimate_bound {ub} < 2 k6 p11 / lambda = {rho}")
    if res.failures == [] and gt is not None and gt != expect:
        res.notes.append(f"guarantee {gt!r}, expected {expect!r} (k6 = {k6})")


def _validity(res, model, cert, st):
    """report.certificate.validity against docs/certificate.md section 5 (notes, not the verdict)."""
    val, obs, ctrl = cert.get("validity"), cert.get("observer"), cert.get("controller")
    if not val or not obs or not ctrl or model.region_x is None:
        return
    n1 = st["n1"]
    H = _m(ctrl["H"])
    P21 = _m(obs["P21"])
    E11, E21 = float(cert["E11"]), float(cert["E21"])
    lims = [min(lo * lo, hi * hi) / H[k, k] for k, (lo, hi) in enumerate(model.region_x)]
    lims.append(E21 ** 2 * cond.emin(P21))
    if n1:
        lims.append(E11 ** 2 * cond.emin(_m(obs["P11"]).reshape(n1, n1)))
    cmax = min(lims)
    level = val.get("level")
    if level is not None:
        if float(level) > cmax * (1 + 1e-7):
            res.notes.append(f"validity.level {level} exceeds the largest level inside the region and the "
                             f"E bounds, {cmax} (docs/certificate.md section 5)")
        axes = sorted(np.sqrt(float(level) * np.linalg.eigvalsh(cond.sym(H))))
        if val.get("semi_axes") is not None and not _close(sorted(val["semi_axes"]), axes, 1e-6):
            res.notes.append(f"validity.semi_axes {val['semi_axes']} differ from sqrt(c lambda_k(H)) = {axes}")
    if model.raw.get("plant", {}).get("x0") is not None:
        ev = np.asarray(cert["T"], dtype=float).reshape(model.nx, model.nx) @ np.asarray(model.raw["plant"]["x0"], dtype=float)
        e11, e21 = float(np.linalg.norm(ev[:n1])), float(np.linalg.norm(ev[n1:]))
        for key, mine in (("e0_v11", e11), ("e0_v21", e21)):
            if key in val and abs(float(val[key]) - mine) > 1e-9 * max(1.0, mine):
                res.notes.append(f"validity.{key} = {val[key]}, T (x0 - 0) gives {mine}")
        inside = e11 <= E11 and e21 <= E21
        flag = val.get("start_in_E", val.get("start_in_e"))
        if flag is not None and bool(flag) != inside:
            res.notes.append(f"validity start_in_E = {flag}, checker {inside}")
