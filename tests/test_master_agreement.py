"""`tsfmu simulate` (the Rust master, src/cosim/master.rs) and the fmpy FMU2Slave master of
tests/cosim.py make the same calls in the same order on the same binaries, so their trajectories
must agree to round-off (asserted: 1e-12 relative; in practice they are bit-identical)."""
import numpy as np
import pytest

import cosim

CASES = [
    # (id, coupling, h, stop, controller start values, plant start values)
    ("gauss-seidel-1ms", "gauss-seidel", 1e-3, 10.0, {}, {}),
    ("jacobi-10ms-c=-0.5", "jacobi", 1e-2, 10.0, {}, {"c": -0.5}),
    ("gauss-seidel-overrides", "gauss-seidel", 2.5e-3, 3.0, {"alpha": 20.0, "dt": 1e-5, "x_hat0[1]": 0.2},
     {"x0[1]": -0.5, "x0[2]": 1.0}),
]
COLUMNS = {"x1": "x[1]", "x2": "x[2]", "xh1": "x_hat[1]", "xh2": "x_hat[2]", "u": "u[1]"}


@pytest.mark.parametrize("case", CASES, ids=[c[0] for c in CASES])
def test_rust_and_fmpy_masters_agree_to_round_off(case, exported, tsfmu, tmp_path):
    _, coupling, h, stop, set_c, set_p = case
    csv = tmp_path / "rust.csv"
    args = ["simulate", exported.controller, exported.plant, "--step", repr(h), "--stop", repr(stop),
            "--coupling", coupling, "--csv", csv, "--quiet"]
    for name, value in set_c.items():
        args += ["--set-controller", f"{name}={value!r}"]
    for name, value in set_p.items():
        args += ["--set-plant", f"{name}={value!r}"]
    tsfmu(*args)
    rust = cosim.read_tsfmu_csv(csv)
    py = cosim.run(exported.controller, exported.plant, h, stop, coupling=coupling,
                   set_controller=set_c, set_plant=set_p)

    assert sorted(rust) == sorted(["t", *COLUMNS]), f"CSV columns {sorted(rust)}"
    assert np.array_equal(rust["t"], py["t"]), "same communication grid"
    worst = 0.0
    for col, name in COLUMNS.items():
        scale = np.maximum(1.0, np.abs(py[name]))
        rel = np.abs(rust[col] - py[name]) / scale
        worst = max(worst, rel.max())
        assert rel.max() <= 1e-12, f"{col}: {rel.max():.2e} at t = {py['t'][rel.argmax()]}"
    print(f"{case[0]}: max relative difference {worst:.1e} over {len(py['t'])} rows")
    # The overrides did reach the FMUs (otherwise both would merely agree on the defaults).
    if "x0[1]" in set_p:
        assert rust["x1"][0] == set_p["x0[1]"] and rust["xh1"][0] == set_c["x_hat0[1]"]
