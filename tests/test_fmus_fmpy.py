"""Issue #3: the exported FMUs pass fmpy's and fmu-manipulation-toolbox's checks, and each FMU run
alone by fmpy.simulate_fmu does what the paper says: the plant follows (59), the controller runs
the observer (31) with injection (19) and outputs u = -K_z x_hat (34)."""
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from fmpy import dump, read_model_description, simulate_fmu
from fmpy.validation import validate_fmu
from scipy.integrate import solve_ivp

import cosim

REF = cosim.reference_module()
FMUTOOL = Path(sys.executable).parent / "fmutool"


@pytest.mark.parametrize("which", ["controller", "plant"])
def test_fmpy_validate_fmu_finds_no_problem(exported, which):
    # A str, not a Path: validate_fmu only checks the archive's entry names for a str.
    problems = validate_fmu(str(getattr(exported, which)))
    assert problems == [], f"{which}.fmu: {problems}"


@pytest.mark.parametrize("which", ["controller", "plant"])
def test_fmutool_check_finds_no_error(exported, which):
    assert FMUTOOL.is_file(), f"{FMUTOOL} missing: install fmu-manipulation-toolbox in the venv"
    res = subprocess.run([str(FMUTOOL), "-input", str(getattr(exported, which)), "-check"],
                         capture_output=True, text=True)
    log = res.stdout + res.stderr
    assert res.returncode == 0, f"fmutool -check exited with {res.returncode}:\n{log}"
    assert "seems to be compliant with FMI-2.0" in log, log
    assert "No semantic error against the FMI-2 standard" in log, log
    errors = [line for line in log.splitlines() if line.startswith(("ERROR", "CRITICAL", "FATAL"))]
    assert errors == [], log


@pytest.mark.parametrize("which", ["controller", "plant"])
def test_dump_shows_every_variable_with_unit_and_description(exported, which, capsys):
    path = getattr(exported, which)
    md = read_model_description(path)
    causalities = sorted({v.causality for v in md.modelVariables})
    dump(str(path), causalities=causalities)
    lines = capsys.readouterr().out.splitlines()
    rows = {line.split()[0]: line for line in lines if line.startswith("  ") and line.split()}
    assert md.modelVariables, "no variables"
    for v in md.modelVariables:
        assert v.description, f"{which}: variable {v.name} has no description"
        row = rows.get(v.name)
        assert row is not None, f"{which}: {v.name} missing from the dump:\n" + "\n".join(lines)
        assert v.causality in row and v.description in row, row
        if v.unit:
            assert f" {v.unit} " in row, f"unit {v.unit} of {v.name} not shown: {row}"
    # Times are in seconds; the step parameters say so.
    assert md.modelVariables and any(v.name == "dt" and v.unit == "s" for v in md.modelVariables)


def scipy_plant(x0, u, c, ts):
    """(59) with xi = c x2 under a constant u, by solve_ivp at tight tolerances."""
    sol = solve_ivp(lambda _t, x: REF.plant_rhs(x, u, c), (ts[0], ts[-1]), x0, t_eval=ts,
                    method="LSODA", rtol=1e-12, atol=1e-14)
    assert sol.success, sol.message
    return sol.y.T


@pytest.mark.parametrize("u, c", [(0.0, 0.5), (-0.5, 0.5), (0.0, -0.5), (0.3, 0.0)])
def test_plant_alone_follows_59(exported, u, c):
    # Open loop (59) is unstable (A2 has an eigenvalue near 8.2): ||x|| grows 7-12 fold in 0.5 s.
    # Later the terms sin(x2) x2 oscillate fast (their Jacobian ~ x2), and RK4 at dt = 1e-4 loses
    # digits (relative 1e-8 at t = 1 s, still 4th order).
    res = simulate_fmu(str(exported.plant), stop_time=0.5, output_interval=1e-3,
                       start_values={"u[1]": u, "c": c}, output=["x[1]", "x[2]", "y[1]"])
    x = np.c_[res["x[1]"], res["x[2]"]]
    assert np.allclose(res["time"], np.arange(len(res)) * 1e-3, atol=1e-12)
    ref = scipy_plant([1.0, 0.5], u, c, res["time"])
    err = np.abs(x - ref).max(axis=1) / np.maximum(1.0, np.abs(ref).max(axis=1))
    # RK4 at dt = 5e-4 (the plant's default sub-step): its relative error is ~1.5e-10 here.
    assert err.max() < 1e-9, f"max relative error {err.max():.2e} at t = {res['time'][err.argmax()]}"
    assert np.array_equal(res["y[1]"], res["x[2]"]), "y = C x = x2"
    assert np.linalg.norm(x[-1]) > 5 * np.linalg.norm(x[0]), "the open loop diverges, as (59) does"


def test_controller_alone_with_constant_y(exported):
    """y held at 0.5: the observer (31) is then exactly the reference's Filippov solution with
    u = -K_z x_hat held over each step, and u = -(h1(y) K1 + h2(y) K2) x_hat at every sample."""
    y, h, stop = 0.5, 1e-2, 2.0
    md = read_model_description(exported.controller)
    start = {v.name: float(v.start) for v in md.modelVariables if v.start is not None}
    dt = start["dt"]
    res = simulate_fmu(str(exported.controller), stop_time=stop, output_interval=h,
                       start_values={"y[1]": y}, output=["x_hat[1]", "x_hat[2]", "u[1]", "e_y[1]"])
    xh = np.c_[res["x_hat[1]"], res["x_hat[2]"]]

    G1 = np.array([start["G1[1,1]"], start["G1[2,1]"]])
    G2 = np.array([start["G2[1,1]"], start["G2[2,1]"]])
    K1 = np.array([start["K1[1,1]"], start["K1[1,2]"]])
    K2 = np.array([start["K2[1,1]"], start["K2[1,2]"]])
    m = start["alpha"] * np.sign(start["P21[1,1]"])
    w = REF.h1(y)
    Kz = w * K1 + (1 - w) * K2
    A, B = w * REF.A1 + (1 - w) * REF.A2, w * REF.B1 + (1 - w) * REF.B2
    stats = {"slide": 0, "reach": 0, "exit": 0}
    ref = [np.zeros(2)]
    for _ in range(len(res) - 1):
        u = -Kz @ ref[-1]
        ref.append(REF.observer_interval(ref[-1], y, A, B * u, G1, G2, m, h, stats))
    ref = np.array(ref)

    # (34) at every sample, with the premise z = y.
    assert np.abs(res["u[1]"] - (-(xh @ Kz))).max() < 1e-12
    # The observer's first-order sub-steps: error ~ dt
    # (ts-model/tests/runtime/closed_loop_reference.rs measured 1.2 dt on the closed loop).
    assert np.abs(xh - ref).max() < 3 * dt, np.abs(xh - ref).max()
    # Sliding: y_hat reaches y within 0.1 s (|e| / (alpha - |sigma|) ~ 0.05 s) and stays there.
    assert stats["reach"] == 1 and stats["exit"] == 0, stats
    on = np.abs(res["e_y[1]"]) < 1e-12
    first = int(np.argmax(on))
    assert on[first] and res["time"][first] <= 0.1, res["e_y[1]"][:12]
    assert on[first:].all(), "left the sliding surface"
    assert np.abs(res["e_y[1]"] - (y - xh[:, 1])).max() < 1e-12, "e_y = y - C x_hat"
