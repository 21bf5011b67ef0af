"""Fixtures of the fmpy tests: the built CLI exports the FMUs once per session; the scipy reference
(tests/reference/closed_loop_ref.py) runs in background processes, at most two at a time."""
import os
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description

ROOT = Path(__file__).resolve().parent.parent
ARTIFACTS = ROOT / "out" / "test-artifacts"
REFERENCE = ROOT / "tests" / "reference" / "closed_loop_ref.py"
# The reference is the slow part: 3 x 3 matrix exponentials gain nothing from threaded BLAS.
SINGLE_THREAD = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


@pytest.fixture(scope="session")
def tsfmu_bin():
    path = Path(os.environ.get("TSFMU_BIN", ROOT / "target" / "release" / "tsfmu"))
    if not path.is_file():
        pytest.fail(f"the tsfmu binary {path} does not exist: run `cargo build --release` first "
                    f"(scripts/test.sh does), or point TSFMU_BIN at it")
    return path


def run_cli(binary, *args):
    """Runs the CLI; a failure fails the test with its stderr."""
    cmd = [str(binary), *map(str, args)]
    res = subprocess.run(cmd, capture_output=True, text=True)
    if res.returncode != 0:
        pytest.fail(f"`{' '.join(cmd)}` exited with {res.returncode}:\n{res.stderr}\n{res.stdout}")
    return res


@pytest.fixture(scope="session")
def tsfmu(tsfmu_bin):
    """tsfmu("simulate", ...): runs the CLI, fails the test on a non-zero exit."""
    return lambda *args: run_cli(tsfmu_bin, *args)


@dataclass
class Export:
    dir: Path
    controller: Path
    plant: Path
    ssp: Path

    def gains(self):
        """The gains the controller FMU holds (its start values), as reference arguments (the
        paper's n_x = 2, n_y = n_u = 1, two rules: what the reference implements)."""
        md = read_model_description(self.controller)
        s = {v.name: float(v.start) for v in md.modelVariables if v.start is not None}
        return {
            "g1": [s["G1[1,1]"], s["G1[2,1]"]], "g2": [s["G2[1,1]"], s["G2[2,1]"]],
            "k1": [s["K1[1,1]"], s["K1[1,2]"]], "k2": [s["K2[1,1]"], s["K2[1,2]"]],
            "alpha": s["alpha"], "p21": s["P21[1,1]"],
        }


def export(binary, out, *extra):
    run_cli(binary, "export", *extra, "--out", out)
    e = Export(out, out / "controller.fmu", out / "plant.fmu", out / "closed_loop.ssp")
    for p in (e.controller, e.plant, e.ssp):
        assert p.is_file(), f"tsfmu export did not write {p}"
    return e


@pytest.fixture(scope="session")
def exported(tsfmu_bin, tmp_path_factory):
    """The paper's example with its published gains (the default export)."""
    return export(tsfmu_bin, tmp_path_factory.mktemp("export-published"))


@pytest.fixture(scope="session")
def design_json(tsfmu_bin, tmp_path_factory):
    path = tmp_path_factory.mktemp("design") / "design.json"
    run_cli(tsfmu_bin, "design", "--out", path)
    return path


@pytest.fixture(scope="session")
def exported_designed(tsfmu_bin, tmp_path_factory, design_json):
    return export(tsfmu_bin, tmp_path_factory.mktemp("export-designed"), "--design", design_json)


class References:
    """Reference runs by (label, h, t_end), computed once, two processes at a time."""

    def __init__(self, workdir):
        self.workdir = workdir
        self.pool = ThreadPoolExecutor(max_workers=2)
        self.jobs = {}

    def submit(self, label, gains, h, t_end, c=0.5):
        key = (label, h, t_end)
        if key not in self.jobs:
            self.jobs[key] = self.pool.submit(self._run, label, gains, h, t_end, c)
        return self.jobs[key]

    def get(self, label, gains, h, t_end, c=0.5):
        """Rows t, x1, x2, x1_hat, x2_hat, u at t_k = k h."""
        return self.submit(label, gains, h, t_end, c).result()

    def _run(self, label, g, h, t_end, c):
        out = self.workdir / f"{label}-h{h:g}-T{t_end:g}.csv"
        vec = lambda v: ",".join(repr(float(x)) for x in v)  # noqa: E731
        cmd = [sys.executable, str(REFERENCE), "--h", repr(h), "--t-end", repr(t_end),
               "--g1", vec(g["g1"]), "--g2", vec(g["g2"]), "--k1", vec(g["k1"]), "--k2", vec(g["k2"]),
               "--alpha", repr(g["alpha"]), "--p21", repr(g["p21"]), "--c", repr(c),
               "--x0", "1,0.5", "--xhat0", "0,0", "--out", str(out)]
        t0 = time.perf_counter()
        res = subprocess.run(cmd, capture_output=True, text=True, env={**os.environ, **SINGLE_THREAD})
        if res.returncode != 0:
            raise RuntimeError(f"reference {label} h={h} failed:\n{res.stderr}")
        rows = np.loadtxt(out, delimiter=",", skiprows=1)
        print(f"reference {label} h={h:g} T={t_end:g}: {time.perf_counter() - t0:.1f} s, {res.stderr.strip()}")
        return rows


@pytest.fixture(scope="session")
def references(tmp_path_factory):
    refs = References(tmp_path_factory.mktemp("reference"))
    yield refs
    refs.pool.shutdown(wait=False, cancel_futures=True)


@pytest.fixture(scope="session")
def artifacts():
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    return ARTIFACTS
