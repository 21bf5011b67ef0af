"""Issue #10: every exported FMU passes the third-party FMI tools a user would try first.

The tools are the ones prebuilt in ../shared/tools/fmi-checkers (README there): FMUComplianceChecker
(FMI Library), fmusim (Reference FMUs) and OMSimulator, plus fmpy's validate_fmu/simulate_fmu.
Each is found through an environment variable, defaulting to that folder:

    FMI_CHECKERS   the folder (default: <repo>/../shared/tools/fmi-checkers)
    FMUCHECK       FMUComplianceChecker executable (default: $FMI_CHECKERS/bin/fmuCheck.linux64)
    FMUSIM         fmusim executable (default: $FMI_CHECKERS/bin/fmusim)
    OMSIMULATOR    OMSimulator executable (default: $FMI_CHECKERS/oms/bin/OMSimulator)

A test whose tool is absent skips and says which path it looked at. The FMUs: the paper example
with the published gains (controller.fmu, plant.fmu), the designed gains (controller.fmu of
`--design`), and the three-state example's pair.
"""
import csv
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

from conftest import ROOT, export, run_cli

CHECKERS = Path(os.environ.get("FMI_CHECKERS", ROOT.parent / "shared" / "tools" / "fmi-checkers"))
TOOLS = {
    "FMUCHECK": CHECKERS / "bin" / "fmuCheck.linux64",
    "FMUSIM": CHECKERS / "bin" / "fmusim",
    "OMSIMULATOR": CHECKERS / "oms" / "bin" / "OMSimulator",
}
# Each tool run is bounded: an FMU must never hang its host.
TIMEOUT = 300


def tool(var):
    path = Path(os.environ.get(var, TOOLS[var]))
    if not (path.is_file() and os.access(path, os.X_OK)):
        pytest.skip(f"{var}: no executable at {path} (set {var} or FMI_CHECKERS to run this test)")
    return path


def run(cmd, cwd):
    res = subprocess.run([str(c) for c in cmd], cwd=cwd, capture_output=True, text=True,
                         timeout=TIMEOUT)
    return res, res.stdout + res.stderr


@pytest.fixture(scope="session")
def three_state(tsfmu_bin, tmp_path_factory):
    return export(tsfmu_bin, tmp_path_factory.mktemp("export-three-state"),
                  ROOT / "examples" / "three_state.toml")


# (label, fixture, attribute)
FMUS = [
    ("controller-published", "exported", "controller"),
    ("controller-designed", "exported_designed", "controller"),
    ("plant", "exported", "plant"),
    ("three-state-controller", "three_state", "controller"),
    ("three-state-plant", "three_state", "plant"),
]
PAIRS = [("published", "exported"), ("designed", "exported_designed"), ("three-state", "three_state")]


@pytest.fixture(params=FMUS, ids=[f[0] for f in FMUS])
def fmu(request):
    label, fixture, which = request.param
    return label, getattr(request.getfixturevalue(fixture), which)


def default_experiment(path):
    e = read_model_description(path).defaultExperiment
    return float(e.startTime), float(e.stopTime), float(e.stepSize)


def read_csv(path):
    """Header names (quotes removed) and the rows as a float array."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    names = [n.strip().strip('"') for n in rows[0]]
    data = np.array([[float(x) for x in r] for r in rows[1:] if r], dtype=float)
    return names, data


# ---------------------------------------------------------------- FMUComplianceChecker

def fmucheck(path, tmp_path, *extra):
    exe = tool("FMUCHECK")
    _, stop, h = default_experiment(path)
    out = tmp_path / "fmucheck.csv"
    res, log = run([exe, "-h", h, "-s", stop, "-l", 3, *extra, "-o", out, "-t", tmp_path, path],
                   tmp_path)
    assert res.returncode == 0, f"fmuCheck exited with {res.returncode}:\n{log}"
    summary = log[log.find("FMU check summary:"):]
    assert summary, log
    assert "FMU reported:\n\t0 warning(s) and error(s)" in summary, log
    assert "Checker reported:\n\t0 Warning(s)\n\t0 Error(s)" in summary, log
    names, data = read_csv(out)
    assert data.shape[0] > 2 and np.isfinite(data).all(), f"fmuCheck output:\n{out.read_text()[:2000]}"
    assert abs(data[-1, 0] - stop) < 1e-9, f"the run stopped at {data[-1, 0]}, not {stop}"
    return names, data, log


def test_fmucheck_is_clean(fmu, tmp_path):
    label, path = fmu
    fmucheck(path, tmp_path)


@pytest.mark.parametrize("pair", ["exported", "exported_designed"])
def test_fmucheck_controller_with_constant_input_file(pair, request, tmp_path):
    path = request.getfixturevalue(pair).controller
    inp = tmp_path / "y.csv"
    inp.write_text("time,y[1]\n0,0.5\n10,0.5\n")
    names, data, _ = fmucheck(path, tmp_path, "-i", inp)
    # The input was used: with y = 0.5 held the observer's x_hat2 follows y.
    x2 = data[:, names.index("x_hat[2]")]
    assert abs(x2[-1] - 0.5) < 1e-6, f"x_hat[2](10) = {x2[-1]} with y = 0.5 held"


# ---------------------------------------------------------------- fmusim (Reference FMUs)

def test_fmusim_runs_the_default_experiment_every_call_ok(fmu, tmp_path):
    exe = tool("FMUSIM")
    label, path = fmu
    _, stop, h = default_experiment(path)
    out, calls = tmp_path / "fmusim.csv", tmp_path / "calls.log"
    res, log = run([exe, "--interface-type", "cs", "--stop-time", stop, "--output-interval", h,
                    "--log-fmi-calls", "--fmi-log-file", calls, "--output-file", out, path], tmp_path)
    assert res.returncode == 0, f"fmusim exited with {res.returncode}:\n{log}"
    lines = calls.read_text().splitlines()
    steps = [line for line in lines if line.startswith("fmi2DoStep(")]
    assert len(steps) == round(stop / h), f"{len(steps)} fmi2DoStep calls for {stop} s at {h}"
    bad = [line for line in lines if line.startswith("fmi2") and not line.endswith("-> OK")]
    assert bad == [], "FMI calls not OK:\n" + "\n".join(bad[:20])
    names, data = read_csv(out)
    assert abs(data[-1, 0] - stop) < 1e-9 and np.isfinite(data).all()


# ---------------------------------------------------------------- fmpy

def test_fmpy_validate_and_simulate_alone(fmu):
    label, path = fmu
    assert validate_fmu(str(path)) == [], label
    start, stop, h = default_experiment(path)
    res = simulate_fmu(str(path), fmi_type="CoSimulation", start_time=start, stop_time=stop,
                       output_interval=h)
    assert abs(res["time"][-1] - stop) < 1e-9, f"{label}: stopped at {res['time'][-1]}"
    for name in res.dtype.names:
        assert np.isfinite(res[name]).all(), f"{label}: {name} not finite"
    if label == "plant":
        # Alone (u = 0) the plant is open-loop unstable and integrates anyway: x grows by orders
        # of magnitude but stays finite (the paper's x reaches ~1e26 at t = 10 s).
        x = np.array([res[n] for n in res.dtype.names if n.startswith("x[")])
        assert np.abs(x[:, -1]).max() > 1e3 * np.abs(x[:, 0]).max(), label


def test_model_file_units_reach_both_fmus(three_state):
    """[units] of examples/three_state.toml: declared with SI base units and display units, and
    given to the variables of x, u, y in both FMUs (x_hat, x_hat0, e_y take those of x and y)."""
    want = {"x2": ("rad", "deg"), "x3": ("rad/s", "rpm"), "y1": ("rad", "deg"),
            "y2": ("rad/s", "rpm"), "u1": ("N.m", None), "u2": ("N.m", None)}
    names = {  # FMU variable -> model variable, per FMU
        "plant": {"x[2]": "x2", "x[3]": "x3", "x0[2]": "x2", "y[1]": "y1", "y[2]": "y2",
                  "u[1]": "u1", "u[2]": "u2", "x[1]": None},
        "controller": {"x_hat[2]": "x2", "x_hat0[3]": "x3", "y[1]": "y1", "e_y[2]": "y2",
                       "u[2]": "u2", "x_hat[1]": None, "dt": "time"},
    }
    for which, table in names.items():
        md = read_model_description(str(getattr(three_state, which)))
        units = {u.name: u for u in md.unitDefinitions}
        assert [b for b in (units["rad"].baseUnit.rad, units["N.m"].baseUnit.kg,
                            units["N.m"].baseUnit.m, units["N.m"].baseUnit.s)] == [1, 1, 2, -2]
        deg = units["rad"].displayUnits[0]
        assert deg.name == "deg" and abs(deg.factor * np.pi / 2 - 90) < 1e-12
        by_name = {v.name: v for v in md.modelVariables}
        for fmu_var, model_var in table.items():
            v = by_name[fmu_var]
            if model_var is None:
                assert v.unit is None, (which, fmu_var)
            elif model_var == "time":
                assert v.unit == "s", (which, fmu_var)
            else:
                unit, display = want[model_var]
                assert (v.unit, v.displayUnit) == (unit, display), (which, fmu_var)
        if which == "plant":
            assert by_name["c"].unit == "1/s"


# ---------------------------------------------------------------- OMSimulator

def omsimulator(path, tmp_path, stop, h):
    exe = tool("OMSIMULATOR")
    out = tmp_path / "oms.csv"
    n = round(stop / h)
    res, log = run([exe, f"--tempDir={tmp_path / 'oms-tmp'}", "--startTime=0", f"--stopTime={stop}",
                    f"--stepSize={h}", f"--intervals={n}", f"--resultFile={out}", path], tmp_path)
    assert res.returncode == 0, f"OMSimulator exited with {res.returncode}:\n{log}"
    errors = [line for line in log.splitlines() if line.startswith(("error:", "fatal:"))]
    assert errors == [], log
    assert out.is_file(), f"OMSimulator wrote no result file:\n{log}"
    names, data = read_csv(out)
    assert np.isfinite(data).all() and abs(data[-1, 0] - stop) < 1e-9, log
    # OMSimulator writes each communication point twice (before and after the outputs are
    # passed on through the connections): keep the last row of each time.
    last = np.append(data[1:, 0] != data[:-1, 0], True)
    return names, data[last], log


# OMSimulator's own installation problem, not the SSP's: it looks for the SSP schema next to its
# executable (oms/bin/schema), where this build has none, and says so once per run.
SCHEMA_MISSING = "could not load the ssd schema file"


def oms_warnings(log):
    return [line for line in log.splitlines()
            if line.startswith("warning:") and SCHEMA_MISSING not in line]


def test_omsimulator_runs_each_fmu_alone(fmu, tmp_path):
    label, path = fmu
    _, stop, h = default_experiment(path)
    names, data, log = omsimulator(path, tmp_path, stop, h)
    assert oms_warnings(log) == [], log


@pytest.mark.parametrize("pair", [p[1] for p in PAIRS], ids=[p[0] for p in PAIRS])
def test_omsimulator_runs_closed_loop_ssp_like_tsfmu_jacobi(pair, request, tmp_path, tsfmu):
    e = request.getfixturevalue(pair)
    _, stop, h = default_experiment(e.controller)
    names, data, log = omsimulator(e.ssp, tmp_path, stop, h)
    ref_csv = tmp_path / "tsfmu.csv"
    tsfmu("simulate", "--controller", e.controller, "--plant", e.plant, "--step", h, "--stop", stop,
          "--coupling", "jacobi", "--csv", ref_csv)
    assert oms_warnings(log) == [], log
    ref_names, ref = read_csv(ref_csv)
    # tsfmu's columns t, x<i>, xh<i>, u or u<k>, as OMSimulator names them.
    ssp_name = {f"x{i}": f"plant.x[{i}]" for i in range(1, 10)}
    ssp_name.update({f"xh{i}": f"controller.x_hat[{i}]" for i in range(1, 10)})
    ssp_name.update({f"u{k}": f"controller.u[{k}]" for k in range(1, 10)}, u="controller.u[1]")
    assert ref.shape[0] == data.shape[0], (ref.shape, data.shape)
    assert np.abs(ref[:, 0] - data[:, 0]).max() < 1e-9
    compared = []
    for col, name in enumerate(ref_names[1:], start=1):
        match = [i for i, n in enumerate(names) if n.endswith("." + ssp_name[name])]
        if not match:
            continue
        diff = np.abs(data[:, match[0]] - ref[:, col]).max()
        compared.append((name, diff))
    assert len(compared) == len(ref_names) - 1, (names, ref_names)
    worst = max(d for _, d in compared)
    print(f"OMSimulator vs tsfmu simulate --coupling jacobi ({pair}): max |diff| = {worst:.3e} "
          f"over {len(compared)} signals")
    assert worst < 1e-9, compared


# ---------------------------------------------------------------- what a host sees on misuse

NULL_LOCATION = """
import sys
sys.path.insert(0, sys.argv[1])
from reliability.fmi2 import CO_SIMULATION, Fmu, Instance
fmu = Fmu(sys.argv[2], sys.argv[3])
inst, msgs = Instance.create(fmu, b"null-location", CO_SIMULATION, fmu.guid.encode(), None)
print("NULL" if inst is None else "instance")
for m in msgs:
    print(m[3])
"""


def test_a_null_resource_location_is_named_not_a_wrong_guid(exported_designed, tmp_path):
    # The designed controller reads its gains from resources/: without the location it cannot be
    # the FMU whose GUID the host passes, and the message must say what is missing. In its own
    # process (ctypes), so that a crash fails the test instead of the run.
    res = subprocess.run([os.sys.executable, "-c", NULL_LOCATION, str(ROOT / "tests"),
                          str(exported_designed.controller), str(tmp_path / "x")],
                         capture_output=True, text=True, timeout=TIMEOUT)
    assert res.returncode == 0, res.stderr
    lines = res.stdout.splitlines()
    assert lines[0] == "NULL", lines
    assert len(lines) == 2 and "fmuResourceLocation is NULL" in lines[1], lines


@pytest.mark.parametrize("pair", [p[1] for p in PAIRS], ids=[p[0] for p in PAIRS])
def test_closed_loop_ssd_is_valid_ssp_1_0(pair, request):
    # The SSP 1.0 schema as OMSimulator ships it (its vendor annotation must keep the SSD valid).
    schema_file = Path(os.environ.get(
        "SSP_SCHEMA", CHECKERS / "oms" / "lib" / "x86_64-linux-gnu" / "OMSimulator" / "schema" / "ssp"
        / "SystemStructureDescription.xsd"))
    if not schema_file.is_file():
        pytest.skip(f"SSP_SCHEMA: no SSP 1.0 schema at {schema_file}")
    import zipfile
    from lxml import etree
    schema = etree.XMLSchema(etree.parse(str(schema_file)))
    with zipfile.ZipFile(request.getfixturevalue(pair).ssp) as z:
        doc = etree.fromstring(z.read("SystemStructure.ssd"))
    assert doc.find(".//{*}FixedStepMaster") is not None
    assert schema.validate(doc), schema.error_log
