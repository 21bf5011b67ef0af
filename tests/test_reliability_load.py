"""Loading, unloading and coexistence of the packaged FMUs, each case in its own subprocess (a
crash fails it with its signal): fmpy loads/runs/unloads each FMU 1000 times in one process with
bounded memory; the controller and the plant in one process compute the same bits as each alone."""
import json
import signal
import subprocess
import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent / "reliability"


def run(*args, timeout=600):
    res = subprocess.run([sys.executable, *map(str, args)], capture_output=True, text=True, timeout=timeout)
    if res.returncode < 0:
        pytest.fail(f"{args[0]} died of {signal.Signals(-res.returncode).name}\n{res.stderr[-3000:]}")
    assert res.returncode == 0, f"{args}: exit {res.returncode}\n{res.stderr[-3000:]}"
    return json.loads(res.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize("which", ["controller", "plant"])
def test_fmpy_loads_and_unloads_1000_times_with_bounded_memory(exported, which):
    r = run(HERE / "load_unload.py", getattr(exported, which), 1000)
    growth = r["rss_kb_end"] - r["rss_kb_first_tenth"]
    print(f"{which}: 1000 loads, RSS {r['rss_kb_first_tenth']} KB after 100, {r['rss_kb_end']} KB after 1000")
    # A leak of the FMU's model data per load would be tens of KB each (the parsed model, tables).
    assert growth < 4096, f"{which}: resident memory grew by {growth} KB over 900 loads"


def test_two_fmus_in_one_process_do_not_interfere(exported, tmp_path):
    args = (HERE / "two_fmus.py", exported.controller, exported.plant)
    alone_c = run(*args, tmp_path / "c", "controller", 300)["controller"]
    alone_p = run(*args, tmp_path / "p", "plant", 300)["plant"]
    both = run(*args, tmp_path / "b", "both", 300)
    assert both["controller"] == alone_c, "the controller computed other bits next to the plant"
    assert both["plant"] == alone_p, "the plant computed other bits next to the controller"
    assert alone_c[0] != alone_c[-1] and alone_p[0] != alone_p[-1], "nothing moved: a vacuous comparison"
