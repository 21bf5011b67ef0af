"""Issue 9, item 3: `tsfmu design` on models beyond the paper's example, each design.json checked
by the independent checker (tests/checker, written from the paper and docs/certificate.md), the
refusals checked for the condition they name, and tampered certificates caught."""
import copy
import json
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

from checker import check, certify_gains
from checker.fixture import make_design

ROOT = Path(__file__).resolve().parent.parent
MODELS = ROOT / "tests" / "models"
EXAMPLES = ROOT / "examples"

# model -> None (must be certified) or the condition names of which one must be in the error
CASES = {
    "paper": (EXAMPLES / "paper.toml", None),
    "paper_reordered": (MODELS / "paper_reordered.toml", None),
    "paper_negated": (MODELS / "paper_negated.toml", None),
    "three_state": (EXAMPLES / "three_state.toml", None),
    "four_state_sound": (MODELS / "four_state_sound.toml", None),
    "paper_alpha_near": (MODELS / "paper_alpha_near.toml", None),
    "paper_psi": (MODELS / "paper_psi.toml", None),
    "linear_one_rule": (MODELS / "linear_one_rule.toml", None),
    "paper_wide_alpha": (MODELS / "paper_wide_alpha.toml", ["alpha"]),
    "four_state_paper_only": (MODELS / "four_state_paper_only.toml", ["(46)"]),
    "paper_k2_unstable": (MODELS / "paper_k2_unstable.toml", ["(25)", "(46)"]),
}
CERTIFIED = [k for k, v in CASES.items() if v[1] is None]
REFUSED = [k for k, v in CASES.items() if v[1] is not None]


@pytest.fixture(scope="session")
def cli(tsfmu_bin):
    return Path(os.environ["TSFMU"]) if os.environ.get("TSFMU") else tsfmu_bin


class Designs:
    """`tsfmu design MODEL --out design.json`, once per (model, extra args)."""

    def __init__(self, binary, workdir):
        self.binary, self.workdir, self.runs = binary, workdir, {}

    def __call__(self, name, *extra):
        key = (name, extra)
        if key not in self.runs:
            path = CASES[name][0]
            out = self.workdir / f"{name}{''.join(e.strip('-') for e in extra)}.json"
            res = subprocess.run([str(self.binary), "design", str(path), *extra, "--out", str(out)],
                                 capture_output=True, text=True, timeout=120)
            self.runs[key] = (res, out if out.is_file() else None)
        return self.runs[key]


@pytest.fixture(scope="session")
def designs(cli, tmp_path_factory):
    return Designs(cli, tmp_path_factory.mktemp("certificates"))


def _has_certificate(out):
    with open(out) as fh:
        d = json.load(fh)
    cert = d.get("report", {}).get("certificate")
    if cert is None:
        pytest.skip("design.json has no report.certificate yet (the Rust side of issue 9 has not landed)")
    return d


@pytest.mark.parametrize("name", CERTIFIED)
def test_certified_models_design_and_check(designs, name):
    res, out = designs(name)
    assert res.returncode == 0, f"tsfmu design {name} exited {res.returncode}:\n{res.stderr}"
    assert out is not None, "no design.json written"
    d = _has_certificate(out)
    assert d["report"]["passed"] is True
    r = check(CASES[name][0], out)
    assert r.passed == d["report"]["passed"], f"checker disagrees with design.json on {name}:\n{r}"
    assert r.passed, f"checker refuses {name}:\n{r}"


@pytest.mark.parametrize("name", REFUSED)
def test_refused_models_name_the_condition(designs, name):
    res, out = designs(name)
    names = CASES[name][1]
    assert res.returncode != 0, f"tsfmu design {name} certified a model that must be refused:\n{res.stdout}"
    err = res.stderr + res.stdout
    assert any(n in err for n in names), f"the error does not name {names}:\n{err}"
    if name == "paper_k2_unstable":
        assert "controller LMIs infeasible" not in res.stderr, err
    if out is not None:  # a refused design that still wrote its report: the checker refuses it too
        r = check(CASES[name][0], out)
        assert not r.passed, f"checker certifies {name}, which the design refuses:\n{r}"


def test_paper_reading_is_unsound_for_two_unmeasured_states(designs):
    """The printed (46) (2 k2 P11) certifies four_state_paper_only; the checker (sound) refuses it.
    The file's stated bounds are the true constants (k1 = k8 = 0.2, k2 = 0.5, k3..k7 = 0), so the
    only unsound step left is (46)'s 2 k2 P11 (and the printed alpha, which drops xi)."""
    res, out = designs("four_state_paper_only", "--reading", "paper", "--bounds", "stated")
    if res.returncode == 2 or "reading" in res.stderr and "unexpected" in res.stderr:
        pytest.skip(f"tsfmu design has no --reading paper: {res.stderr.strip()}")
    if out is None:
        pytest.skip(f"--reading paper did not write design.json (exit {res.returncode}): {res.stderr.strip()}")
    d = _has_certificate(out)
    r = check(CASES["four_state_paper_only"][0], out)
    assert not r.passed, f"the checker certifies the paper reading's design:\n{r}"
    if d["report"]["passed"]:
        assert "(46)" in r.names(), r.names()


def test_example_bounds_at_least_their_suprema(designs):
    res, out = designs("paper")
    assert res.returncode == 0, res.stderr
    d = _has_certificate(out)
    b = d["report"]["certificate"]["bounds"]
    for k, sup in (("k3", 0.5), ("k4", 0.5), ("k5", 2.0), ("k8", 0.5), ("k1", 0.5)):
        assert b[k]["value"] >= sup, f"{k} used {b[k]['value']} < supremum {sup}"
        assert b[k].get("method"), f"{k} has no method"
    r = check(CASES["paper"][0], out)
    mine = {x.name: x for x in r.bounds}
    assert mine["k5"].value == pytest.approx(2.0, abs=1e-12) and mine["k5"].method.startswith("vertices")
    assert mine["k6"].value == 0.0 and "symbolic" in mine["k6"].method


def test_reordered_and_negated_gains_certify_the_original(designs):
    """Gains designed for the transformed models, transformed back, certify the original example."""
    for name, P, s in (("paper_reordered", np.array([[0.0, 1.0], [1.0, 0.0]]), 1.0),
                       ("paper_negated", np.eye(2), -1.0)):
        res, out = designs(name)
        assert res.returncode == 0, res.stderr
        with open(out) as fh:
            g = json.load(fh)["gains"]
        lam = json.load(open(out))["report"].get("certificate", {}).get("lambda", 10.0)
        G1 = P.T @ np.array(g["g1"]) * s
        G2 = P.T @ np.array(g["g2"]) * s
        K = [np.array(k) @ P for k in g["k"]]
        r = certify_gains(CASES["paper"][0], G1, G2, K, g["alpha"], lam)
        assert r.passed, f"{name}'s gains do not certify the original example:\n{r}"


# --------------------------------------------------------------------------- tampering
def _tampered(src, tmp_path, edit, label):
    with open(src) as fh:
        d = json.load(fh)
    edit(d)
    p = tmp_path / f"tampered-{label}.json"
    with open(p, "w") as fh:
        json.dump(d, fh)
    return p


def _scale_k(d):
    for key in ("k",):
        d["gains"][key] = (-np.array(d["gains"][key])).tolist()
    ctrl = d["report"]["certificate"].get("controller") or {}
    if ctrl.get("K") is not None:
        ctrl["K"] = (-np.array(ctrl["K"])).tolist()


def _k5_down(d):
    d["report"]["certificate"]["bounds"]["k5"]["value"] *= 0.9


def _flip_h(d):
    H = np.array(d["report"]["certificate"]["controller"]["H"])
    H[0, 0] = -H[0, 0]
    d["report"]["certificate"]["controller"]["H"] = H.tolist()


def _flip_h_offdiag(d):
    H = np.array(d["report"]["certificate"]["controller"]["H"])
    H[0, 1], H[1, 0] = -H[0, 1], -H[1, 0]
    d["report"]["certificate"]["controller"]["H"] = H.tolist()


def _only_exported_k(d):
    d["gains"]["k"][0][0][0] *= 1.01


def _p21_sign(d):
    d["gains"]["p21"] = (-np.array(d["gains"]["p21"])).tolist()


TAMPERS = [("K negated (gains.k and controller.K)", _scale_k, "(55)"),
           ("k5 scaled down", _k5_down, "k5"),
           ("sign of H[0][0]", _flip_h, "H > 0"),
           ("sign of H's off-diagonal", _flip_h_offdiag, "(55)"),
           ("exported K differs from the certified", _only_exported_k, "gains.k[0]"),
           ("gains.p21 negated", _p21_sign, "p21")]


def _tamper_cases(src, model, tmp_path):
    base = check(model, src)
    assert base.passed, f"the untampered certificate must pass:\n{base}"
    for label, edit, name in TAMPERS:
        r = check(model, _tampered(src, tmp_path, edit, label.split()[0]))
        assert not r.passed, f"tampering ({label}) not caught"
        assert name in r.names(), f"tampering ({label}) caught but {name!r} not named: {r.names()}"


def test_tampered_rust_certificate_is_caught(designs, tmp_path):
    res, out = designs("paper")
    assert res.returncode == 0, res.stderr
    _has_certificate(out)
    _tamper_cases(out, CASES["paper"][0], tmp_path)


# --------------------------------------------------------------------------- the checker alone
@pytest.fixture(scope="module")
def own_certificate(tmp_path_factory):
    """A certificate the checker's own SDPs produce, in design.json's layout (no Rust involved)."""
    p = tmp_path_factory.mktemp("own") / "paper.json"
    make_design(CASES["paper"][0], p)
    return p


def test_checker_accepts_its_own_certificate_and_catches_tampering(own_certificate, tmp_path):
    _tamper_cases(own_certificate, CASES["paper"][0], tmp_path)


def test_checker_refuses_a_certificate_for_the_wrong_model(own_certificate):
    """The example's certificate with the wide region's model: alpha and y_max no longer hold."""
    r = check(CASES["paper_wide_alpha"][0], own_certificate)
    assert not r.passed and "bound y_max" in r.names(), r.names()


def test_checker_necessary_conditions_of_the_refused_models():
    """What the checker itself can prove about the refused models, without the Rust design."""
    from checker.bounds import own_values
    from checker.model import load, make_T
    m = load(CASES["paper_k2_unstable"][0])
    T = make_T(m.C, m.R)
    v = own_values(m, T)
    a11 = (T @ m.Aj @ np.linalg.inv(T))[:1, :1]
    assert v["k2"] == pytest.approx(1.5) and np.max(np.linalg.eigvals(a11 + v["k2"] * np.eye(1)).real) > 0
    m = load(CASES["paper_wide_alpha"][0])
    v = own_values(m, make_T(m.C, m.R))
    c0 = v["k4"] * 1.5 + v["k5"] * 3.0 + v["k7"] + v["CR_norm"] * v["k1"] * v["y_max"]
    assert c0 == pytest.approx(16.75) and c0 > m.alpha


def test_checker_interval_bounds_prove_and_refute(tmp_path):
    """paper_psi (psi = (0.1 sin x1, 0)): the checker's own certificate, whose k6 its interval
    branch and bound proved, passes; the same certificate with k6 set to a sampled maximum
    below the supremum 0.1 (attained at x1 = pi/2) is refuted at a point, naming k6."""
    model = CASES["paper_psi"][0]
    src = tmp_path / "psi.json"
    make_design(model, src)
    r = check(model, src)
    assert r.passed, str(r)
    k6 = {b.name: b for b in r.bounds}["k6"]
    assert "interval" in k6.method and k6.value == pytest.approx(0.1, rel=1e-6)

    def low(d):
        d["report"]["certificate"]["bounds"]["k6"]["value"] = 0.09995
    r = check(model, _tampered(src, tmp_path, low, "k6"))
    assert not r.passed and "bound k6" in r.names() and "refuted" in r.names(), r.names()


def test_interval_arithmetic_encloses():
    """Random containment test of the checker's interval operations and functions."""
    import math
    from fractions import Fraction as Fr
    from checker.interval import I, isin, icos, _mono
    import mpmath
    rng = np.random.default_rng(3)
    tanh = _mono(mpmath.tanh)
    for _ in range(600):
        a, b, c = sorted(rng.uniform(-5, 5, 2)), sorted(rng.uniform(-5, 5, 2)), rng.uniform(0, 1)
        x, y = I(*a), I(*b)
        px, py = a[0] + c * (a[1] - a[0]), b[0] + c * (b[1] - b[0])
        for iv, val in ((x + y, Fr(px) + Fr(py)), (x - y, Fr(px) - Fr(py)), (x * y, Fr(px) * Fr(py))):
            assert Fr(iv.lo) <= val <= Fr(iv.hi)
        for f, g in ((isin, math.sin), (icos, math.cos), (tanh, math.tanh)):
            iv = f(x)
            assert iv.lo <= g(px) <= iv.hi
    assert isin(I(-2.0, 2.0)).hi == 1.0 and isin(I(-2.0, 2.0)).lo == -1.0
    assert (I(0.5) + I(0.5)).lo == 1.0  # exact results are not widened


def test_published_gains_certificate_checked(designs):
    """--use-published-gains exports G1 = [1.5; 11.5] (not (32)'s [1.5; 11]): the checker derives
    A_s = 6 - 11.5 = -5.5 from the exported G1 and agrees with design.json."""
    res, out = designs("paper", "--use-published-gains")
    assert res.returncode == 0, res.stderr
    d = _has_certificate(out)
    assert d["gains"]["source"] == "published"
    r = check(CASES["paper"][0], out)
    assert r.passed == d["report"]["passed"] and r.passed, str(r)
    assert not any("A_s" in n for n in r.notes), r.notes
