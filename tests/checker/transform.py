"""Equivalent model files: x' = M x (M = permutation times diagonal scaling) and y' = S y
(S diagonal: output signs and scalings), with the premise rewritten so that z is unchanged;
and the gains designed for the transformed model mapped back to the original one."""
import re
import tomllib

import numpy as np


def _subst(expr, mapping):
    """Replaces whole identifiers (not function names) by the mapping's text."""
    def rep(m):
        name = m.group(0)
        nxt = expr[m.end():].lstrip()[:1]
        if nxt == "(":
            return name
        return mapping.get(name, name)
    return re.sub(r"[A-Za-z_][A-Za-z0-9_]*", rep, expr)


def _f(v):
    return repr(float(v))


def _val(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float, np.floating, np.integer)):
        return _f(v) if not isinstance(v, (int, np.integer)) else str(int(v))
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{k} = {_val(x)}" for k, x in v.items()) + " }"
    if isinstance(v, np.ndarray):
        v = v.tolist()
    return "[" + ", ".join(_val(x) for x in v) + "]"


def dumps(raw):
    """A TOML writer for the model-file format (tables, arrays of tables, inline tables)."""
    out, tables = [], []
    for k, v in raw.items():
        if isinstance(v, dict):
            tables.append((k, v))
        elif isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
            tables.append((k, v))
        else:
            out.append(f"{k} = {_val(v)}")
    for k, v in tables:
        items = v if isinstance(v, list) else [v]
        for it in items:
            out.append("")
            out.append(f"[[{k}]]" if isinstance(v, list) else f"[{k}]")
            for kk, vv in it.items():
                out.append(f"{kk} = {_val(vv)}")
    return "\n".join(out) + "\n"


def transform(path, perm=None, state_scale=None, out_scale=None, name=None):
    """The model file at `path` in coordinates x' = M x, M = P D (P: new state k is old state
    perm[k]; D = diag(state_scale)), outputs y' = S y (S = diag(out_scale)). Returns (text, M, S).
    E21 is scaled by max |s_j|, alpha by it too (the injection G2' N' is then the original's when
    all |s_j| are equal), As' = S As S^-1; the published gains are dropped."""
    with open(path, "rb") as fh:
        raw = tomllib.load(fh)
    nx, ny = len(raw["states"]), len(raw["outputs"])
    perm = list(range(nx)) if perm is None else list(perm)
    d = np.ones(nx) if state_scale is None else np.asarray(state_scale, dtype=float)
    s = np.ones(ny) if out_scale is None else np.asarray(out_scale, dtype=float)
    P = np.zeros((nx, nx))
    for k, j in enumerate(perm):
        P[k, j] = 1.0
    D = np.diag(d)
    M = P @ D
    Mi = np.linalg.inv(M)
    S = np.diag(s)
    Si = np.linalg.inv(S)
    old = raw["states"]
    scaled = state_scale is not None and not np.allclose(d, 1)
    new_names = [old[j] + ("_s" if scaled else "") for j in perm]
    # old state j = new state (P^-1) ... : x_j = x'_k / d_j with perm[k] = j
    back = {old[j]: (f"({new_names[k]} / {_f(d[j])})" if scaled else new_names[k]) for k, j in enumerate(perm)}
    r = dict(raw)
    r["name"] = name or (raw["name"] + "_t")
    r["states"] = new_names
    r["C"] = (S @ np.array(raw["C"], dtype=float) @ Mi).tolist()
    r["R"] = (M @ np.array(raw["R"], dtype=float)).tolist()
    r["rules"] = [{"A": (M @ np.array(ru["A"], dtype=float) @ Mi).tolist(),
                   "B": (M @ np.array(ru["B"], dtype=float)).tolist(),
                   "membership": ru["membership"]} for ru in raw["rules"]]
    if "premise" in raw:
        ymap = {yn: f"({yn} / {_f(s[j])})" for j, yn in enumerate(raw["outputs"]) if s[j] != 1}
        r["premise"] = {"names": raw["premise"]["names"],
                        "expressions": [_subst(e, ymap) for e in raw["premise"]["expressions"]]}
    if "plant" in raw:
        pl = dict(raw["plant"])
        f_old = [_subst(e, back) for e in raw["plant"]["f"]]
        pl["f"] = [(f"{_f(d[j])} * ({f_old[j]})" if scaled else f_old[j]) for j in perm]
        pl["xi"] = [_subst(e, back) for e in raw["plant"].get("xi", [])]
        pl["x0"] = (M @ np.array(raw["plant"]["x0"], dtype=float)).tolist()
        r["plant"] = pl
    smax = float(np.max(np.abs(s)))
    b = dict(raw["bounds"])
    b["ev21"] = float(b["ev21"]) * smax
    r["bounds"] = b
    des = dict(raw["design"])
    des["As"] = (S @ np.array(raw["design"]["As"], dtype=float) @ Si).tolist()
    des["alpha"] = float(des["alpha"]) * smax
    if isinstance(des.get("dominant"), dict):
        des["dominant"] = {"A": (M @ np.array(des["dominant"]["A"]) @ Mi).tolist(),
                           "B": (M @ np.array(des["dominant"]["B"])).tolist()}
    r["design"] = des
    r.pop("published", None)
    if "region" in raw:
        reg = dict(raw["region"])
        xs = np.array(raw["region"]["x"], dtype=float)
        reg["x"] = [sorted([d[j] * xs[j, 0], d[j] * xs[j, 1]]) for j in perm]
        r["region"] = reg
    return dumps(r), M, S


def gains_back(gains, M, S):
    """Gains of the transformed model in the original coordinates: K = K' M, G = M^-1 G' S,
    P21 = S P21' S, alpha = alpha' / max |s_j|."""
    Mi = np.linalg.inv(M)
    return dict(g1=Mi @ np.array(gains["g1"]) @ S, g2=Mi @ np.array(gains["g2"]) @ S,
                k=[np.array(k) @ M for k in gains["k"]],
                p21=S @ np.array(gains["p21"]) @ S, alpha=gains["alpha"] / float(np.max(np.abs(np.diag(S)))))
