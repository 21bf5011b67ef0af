"""closed_loop.ssp (src/ssp.rs) read and simulated by fmpy.ssp, and one FMU built from the two by
fmucontainer (fmu-manipulation-toolbox), both against the FMU2Slave master of tests/cosim.py.

fmpy.ssp.simulate_ssp's master differs from tsfmu's: Jacobi, every connector starts at 0 (the
controller's first step sees y = 0, not y(0) = 0.5, and drives x_hat2 the wrong way by ~alpha h),
time accumulated by `time += h`, each row labelled with the time before its step. So against the
Gauss-Seidel master it agrees only to O(h) (measured: x 7.8 h, x_hat 22 h, u 185 h, all at the
first steps), while tests/cosim.run_like_fmpy_ssp, the same loop written out, agrees to round-off.
It also does not apply the SSD's ParameterBindings itself: they are passed as its parameter_set.
fmucontainer -sequential steps the FMUs in the configuration's order with the values just
computed: plant first, that is tsfmu's Gauss-Seidel, and it agrees to round-off.
"""
import json
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.ssp.simulation import simulate_ssp
from fmpy.ssp.ssd import Parameter, ParameterSet, read_ssd, validate_tree
from lxml import etree

import cosim

BIN = Path(sys.executable).parent
SSV = "{http://ssp-standard.org/SSP1/SystemStructureParameterValues}"
SIGNALS = ["x[1]", "x[2]", "x_hat[1]", "x_hat[2]", "u[1]"]


def owner(name):
    return "plant" if name.startswith(("x[", "y[")) else "controller"


def bindings(ssd):
    """The SSD's parameter bindings as fmpy's parameter_set (names component.variable)."""
    ps = ParameterSet(name="bindings")
    for comp in ssd.system.elements:
        for b in comp.parameterBindings:
            for s in b.parameterValues:
                for p in s.parameters:
                    ps.parameters.append(Parameter(name=f"{comp.name}.{p.name}", type=p.type, value=p.value))
    return ps


def test_ssd_validates_and_describes_the_loop(exported):
    ssd = read_ssd(str(exported.ssp), validate=True)  # XSD of SSP 1.0
    comps = {c.name: c for c in ssd.system.elements}
    assert set(comps) == {"plant", "controller"}
    with zipfile.ZipFile(exported.ssp) as z:
        for name, comp in comps.items():
            assert comp.source == f"resources/{name}.fmu"
            assert z.read(comp.source) == getattr(exported, name).read_bytes(), f"{name}.fmu embedded unchanged"
        root = etree.fromstring(z.read("SystemStructure.ssd"))
    for ps in root.iter(f"{SSV}ParameterSet"):
        validate_tree(ps, "SystemStructureParameterValues.xsd")

    for name, comp in comps.items():
        md = read_model_description(getattr(exported, name))
        ports = {(v.name, v.causality) for v in md.modelVariables if v.causality in ("input", "output")}
        assert {(c.name, c.kind) for c in comp.connectors} == ports
        params = {v.name: v for v in md.modelVariables if v.causality == "parameter"}
        bound = {p.name: p for b in comp.parameterBindings for s in b.parameterValues for p in s.parameters}
        assert set(bound) == set(params), f"{name}: every parameter bound"
        for n, p in bound.items():
            assert p.type == params[n].type and float(p.value) == float(params[n].start), n
    conns = {(c.startElement, c.startConnector, c.endElement, c.endConnector) for c in ssd.system.connections}
    assert conns == {("plant", "y[1]", "controller", "y[1]"), ("controller", "u[1]", "plant", "u[1]")}


def test_export_is_deterministic(exported, tsfmu, tmp_path):
    tsfmu("export", "--out", tmp_path)
    for name in ("controller.fmu", "plant.fmu", "closed_loop.ssp"):
        assert (tmp_path / name).read_bytes() == (exported.dir / name).read_bytes(), name


@pytest.fixture(scope="module")
def ssp_runs(exported):
    ps = bindings(read_ssd(str(exported.ssp)))
    return {h: simulate_ssp(str(exported.ssp), stop_time=10.0, step_size=h, parameter_set=ps) for h in (1e-2, 1e-3)}


def test_simulate_ssp_is_the_jacobi_loop_it_documents(exported, ssp_runs):
    res = ssp_runs[1e-3]
    mine = cosim.run_like_fmpy_ssp(exported.controller, exported.plant, 1e-3, 10.0)
    assert len(res) == len(mine["t"])
    for name in res.dtype.names:
        ref = mine["t" if name == "time" else name]
        assert np.abs(res[name] - ref).max() <= 1e-12 * max(1.0, np.abs(ref).max()), name


def test_simulate_ssp_against_the_gauss_seidel_master(exported, ssp_runs):
    dev = {}
    for h, res in ssp_runs.items():
        gs = cosim.run(exported.controller, exported.plant, h, 10.0)
        n = len(gs["t"]) - 1
        # Row k of simulate_ssp holds the values after its step k, at t_{k+1}.
        assert np.abs(res["time"][:n] + h - gs["t"][1:]).max() < 1e-9
        dev[h] = {s: np.abs(res[f"{owner(s)}.{s}"][:n] - gs[s][1:]).max() for s in SIGNALS}
        print(f"simulate_ssp vs Gauss-Seidel, h = {h:g}: " + ", ".join(f"{s} {d / h:.1f} h" for s, d in dev[h].items()))
        x, xh = max(dev[h]["x[1]"], dev[h]["x[2]"]), max(dev[h]["x_hat[1]"], dev[h]["x_hat[2]"])
        assert x < 10 * h and xh < 30 * h and dev[h]["u[1]"] < 250 * h, dev[h]
        # Both masters converge to the same closed loop.
        assert np.hypot(res["plant.x[1]"][-1], res["plant.x[2]"][-1]) < 1e-3
    for s in SIGNALS:
        assert 7.0 < dev[1e-2][s] / dev[1e-3][s] < 14.0, f"{s}: first order in h"


@pytest.fixture(scope="module")
def container(exported, tmp_path_factory):
    """fmucontainer from a JSON description: plant first, sequential, c = -0.5 as a start value."""
    work = tmp_path_factory.mktemp("container")
    for name in ("plant.fmu", "controller.fmu"):
        (work / name).write_bytes((exported.dir / name).read_bytes())
    desc = {
        "name": "closed_loop_container.fmu", "step_size": 1e-3, "sequential": True,
        "auto_link": False, "auto_input": False, "auto_output": False,
        "fmu": ["plant.fmu", "controller.fmu"],
        "link": [["plant.fmu", "y[1]", "controller.fmu", "y[1]"], ["controller.fmu", "u[1]", "plant.fmu", "u[1]"]],
        "output": [[f"{owner(s)}.fmu", s, s] for s in SIGNALS],
        "start": [["plant.fmu", "c", "-0.5"]],
    }
    (work / "loop.json").write_text(json.dumps(desc, indent=1))
    res = subprocess.run([str(BIN / "fmucontainer"), "-container", "loop.json", "-fmu-directory", str(work)],
                         capture_output=True, text=True, cwd=work)
    out = work / "closed_loop_container.fmu"
    assert res.returncode == 0 and out.is_file(), res.stdout + res.stderr
    return out


def test_container_passes_the_checks(container):
    res = subprocess.run([str(BIN / "fmutool"), "-input", str(container), "-check"], capture_output=True, text=True)
    assert res.returncode == 0 and "No semantic error" in res.stdout + res.stderr, res.stdout + res.stderr


def test_container_equals_the_gauss_seidel_master(exported, container):
    res = simulate_fmu(str(container), stop_time=10.0, step_size=1e-3, output_interval=1e-3, output=SIGNALS)
    gs = cosim.run(exported.controller, exported.plant, 1e-3, 10.0, set_plant={"c": -0.5})
    assert len(res) == len(gs["t"]) and np.abs(res["time"] - gs["t"]).max() < 1e-9
    for s in SIGNALS:
        d = np.abs(res[s] - gs[s]).max()
        # Round-off only: the same calls in the same order (the container initialises the plant
        # with u = 0, which is u(0) here since x_hat(0) = 0).
        assert d <= 1e-12, f"{s}: {d:.2e}"
    # The start value reached the plant: c = 0.5 gives another trajectory.
    default = cosim.run(exported.controller, exported.plant, 1e-3, 1.0)
    assert np.abs(default["x[2]"] - gs["x[2]"][:1001]).max() > 1e-4
