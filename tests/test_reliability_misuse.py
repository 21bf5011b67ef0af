"""The misuse matrix (tests/reliability/MISUSE.md) on the packaged .so of both exported FMUs,
through ctypes. Each group of cases runs in its own Python subprocess: a crash (segfault, abort)
fails that group with its signal instead of taking the test run down."""
import json
import signal
import subprocess
import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent / "reliability"
sys.path.insert(0, str(HERE))
from misuse import cases  # noqa: E402

CHUNK = 24
GROUPS = ["sequence"] + [f"cases:{i}:{i + CHUNK}" for i in range(0, len(cases()), CHUNK)]


def run_group(fmu, other, group, work):
    res = subprocess.run([sys.executable, str(HERE / "misuse.py"), str(fmu), str(other), str(work), group],
                         capture_output=True, text=True, timeout=300)
    if res.returncode < 0:
        pytest.fail(f"{fmu.name} {group}: the process died of {signal.Signals(-res.returncode).name}\n"
                    f"{res.stderr[-3000:]}")
    assert res.returncode == 0, f"{fmu.name} {group}: exit {res.returncode}\n{res.stderr[-3000:]}"
    return json.loads(res.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize("which", ["controller", "plant"])
@pytest.mark.parametrize("group", GROUPS)
def test_misuse_matrix_group(exported, tmp_path, which, group):
    fmu, other = (exported.controller, exported.plant) if which == "controller" else (exported.plant, exported.controller)
    r = run_group(fmu, other, group, tmp_path)
    assert not r["failures"], f"{which} {group}: " + "\n".join(r["failures"])
    # Everything not run must be a state or a variable class this FMU does not have.
    for s in r["skipped"]:
        assert "not reachable" in s or "no Integer variable" in s, s
    assert r["ran"] >= (1 if group != "sequence" else 200), r
