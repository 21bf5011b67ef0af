"""The Dask path of `tsfmu sweep` (python/tsfmu_dask): the same spec on a LocalCluster with 2 worker
processes gives the table `tsfmu sweep` writes, byte for byte, failed runs included."""
import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "python" / "tsfmu_dask"))

distributed = pytest.importorskip("distributed", reason="dask[distributed] is in tests/requirements.txt")

from tsfmu_dask import worker  # noqa: E402
from tsfmu_dask.sweep import run_sweep  # noqa: E402

SPEC = """
[export]
gains = ["published", "designed"]
[run]
step = 1e-3
stop = 1.0
[[vary]]
fmu = "plant"
name = "x0[1]"
values = [0.5, -1.5]
[[vary]]
fmu = "plant"
name = "x0[2]"
values = [1.0, 1e308]
[[vary]]
fmu = "controller"
name = "alpha"
values = [4.0, 16.0]
[[vary]]
fmu = "plant"
name = "c"
distribution = "uniform"
low = 0.0
high = 1.0
[sampling]
method = "grid"
seed = 11
[metrics]
tolerance = 0.5
"""


@pytest.fixture(scope="module")
def cluster():
    from dask.distributed import Client, LocalCluster
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as c:
        with Client(c) as client:
            yield client


def test_float_format_is_rusts(tsfmu_bin):
    # Rust's `{:?}` for the values the table can hold: the sweep's own rows check the rest.
    for x, want in [(0.0, "0.0"), (-0.0, "-0.0"), (1.0, "1.0"), (1e-4, "0.0001"), (5e-5, "5e-5"),
                    (1.5e-7, "1.5e-7"), (1e16, "1e16"), (1e15, "1000000000000000.0"), (1e308, "1e308"),
                    (0.1 + 0.2, "0.30000000000000004"), (float("inf"), "inf"), (float("nan"), "NaN")]:
        assert worker.fmt(x) == want, x
    assert worker.quote("controller.K1[1,2]") == '"controller.K1[1,2]"'


def test_dask_table_equals_tsfmu_sweep(tmp_path, tsfmu_bin, cluster):
    spec = tmp_path / "spec.toml"
    spec.write_text(SPEC)
    local = tmp_path / "local"
    res = subprocess.run([str(tsfmu_bin), "sweep", str(spec), "--out", str(local), "--threads", "2", "--quiet"],
                         capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    want = (local / "results.csv").read_text()
    rows = want.splitlines()[1:]
    assert len(rows) == 16
    assert sum(",ok," in r for r in rows) == 8
    assert sum(",discarded," in r or ",error," in r for r in rows) == 8, want
    # Chunks of 3: several tasks per worker, instances reset within a task and fresh across tasks.
    s = run_sweep(spec, tmp_path / "dask", client=cluster, chunk=3, tsfmu=str(tsfmu_bin))
    got = (tmp_path / "dask" / "results.csv").read_text()
    assert got == want
    assert s["tasks"] == 6 and s["scenarios"] == 16
    summary = json.loads((tmp_path / "dask" / "dask_summary.json").read_text())
    assert summary["busy_s"] > 0 and summary["empty_task_s"] > 0


def test_bad_spec_is_refused_by_the_planner(tmp_path, tsfmu_bin):
    spec = tmp_path / "bad.toml"
    spec.write_text('[export]\n[[vary]]\nfmu = "plant"\nname = "nope"\nvalues = [1.0]\n')
    res = subprocess.run([sys.executable, "-m", "tsfmu_dask", str(spec), "--out", str(tmp_path / "o"),
                          "--tsfmu", str(tsfmu_bin)], capture_output=True, text=True,
                         cwd=ROOT / "python" / "tsfmu_dask")
    assert res.returncode == 2, res.stderr
    assert "vary[1]" in res.stderr and "nope" in res.stderr
    assert not (tmp_path / "o" / "results.csv").exists()
