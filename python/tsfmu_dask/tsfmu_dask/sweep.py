"""The client side: plan with `tsfmu sweep --plan-only`, ship the FMUs to the workers as bytes, run
chunks of scenarios, gather the rows into DIR/results.csv (the table `tsfmu sweep` writes)."""
import json
import os
import shutil
import subprocess
import time
from pathlib import Path

import cloudpickle

from . import worker


def find_tsfmu(explicit=None):
    for cand in (explicit, os.environ.get("TSFMU_BIN"), shutil.which("tsfmu")):
        if cand and Path(cand).is_file():
            return str(cand)
    raise SystemExit("tsfmu-dask: error: no tsfmu binary: pass --tsfmu PATH, set TSFMU_BIN, or put tsfmu on PATH")


def plan_sweep(tsfmu, spec, out):
    """`tsfmu sweep SPEC --out OUT --plan-only`: checks the spec, exports the FMUs if asked, writes
    OUT/plan.json; a bad spec exits 2 with tsfmu's one-line error."""
    res = subprocess.run([tsfmu, "sweep", str(spec), "--out", str(out), "--plan-only"],
                         capture_output=True, text=True)
    if res.returncode != 0:
        raise PlanError(res.returncode, res.stderr.strip())
    return json.loads((Path(out) / "plan.json").read_text())


class PlanError(Exception):
    def __init__(self, code, message):
        super().__init__(message)
        self.code = code


def header_line(plan):
    return ",".join(worker.quote(h) for h in plan["header"]) + "\n"


def write_atomic(path, text):
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def run_sweep(spec, out, scheduler=None, workers=2, chunk=None, tsfmu=None, client=None, limit=None):
    """Runs SPEC on a Dask cluster (an existing `client`, the scheduler at `scheduler`, or a
    LocalCluster of `workers` processes) and writes OUT/results.csv and OUT/dask_summary.json.
    `limit`: only the first `limit` scenarios (for measurements; the table is then partial)."""
    from dask.distributed import Client, LocalCluster, as_completed

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    plan = plan_sweep(find_tsfmu(tsfmu), spec, out)
    fmus = {
        "plant": Path(plan["plant"]).read_bytes(),
        "controllers": [Path(c["path"]).read_bytes() for c in plan["controllers"]],
    }
    # The workers need fmpy and dask, not this package: its worker module travels by value.
    cloudpickle.register_pickle_by_value(worker)
    own = None
    if client is None:
        if scheduler:
            client = own = Client(scheduler)
        else:
            cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                   dashboard_address=None)
            client = own = Client(cluster)
    try:
        n_workers = max(len(client.scheduler_info()["workers"]), 1)
        scenarios = plan["scenarios"][:limit] if limit else plan["scenarios"]
        if chunk is None:
            # About 8 tasks per worker: balance at the end without paying Dask's per-task cost often.
            chunk = max(1, -(-len(scenarios) // (8 * n_workers)))
        chunks = [scenarios[i:i + chunk] for i in range(0, len(scenarios), chunk)]
        light = {k: v for k, v in plan.items() if k != "scenarios"}
        started = time.perf_counter()
        [fmus_f] = client.scatter([fmus], broadcast=True)
        [plan_f] = client.scatter([light], broadcast=True)
        futures = [client.submit(worker.run_chunk, fmus_f, plan_f, c, pure=False) for c in chunks]
        rows, busy, cpu = {}, 0.0, 0.0
        for fut in as_completed(futures):
            lines, seconds, cpu_s = fut.result()
            busy += seconds
            cpu += cpu_s
            for line in lines:
                rows[int(line.split(",", 1)[0])] = line
        wall = time.perf_counter() - started
        text = header_line(plan) + "".join(rows[k] for k in sorted(rows))
        write_atomic(out / "results.csv", text)
        # Dask's own cost per task: the round trip of empty tasks.
        t0 = time.perf_counter()
        client.gather([client.submit(worker.noop, i, pure=False) for i in range(200)])
        noop_s = (time.perf_counter() - t0) / 200
        summary = {
            "scenarios": len(rows),
            "workers": n_workers,
            "tasks": len(chunks),
            "chunk": chunk,
            "wall_s": wall,
            "busy_s": busy,
            "runs_per_s": len(rows) / wall if wall > 0 else 0.0,
            "per_run_s": busy / max(len(rows), 1),
            "cpu_s": cpu,
            "per_run_cpu_s": cpu / max(len(rows), 1),
            # Time not spent running FMUs, per task: scheduling, transfer, gather, idle at the end.
            "overhead_per_task_s": (wall * n_workers - busy) / max(len(chunks), 1),
            "empty_task_s": noop_s,
        }
        write_atomic(out / "dask_summary.json", json.dumps(summary, indent=2) + "\n")
        return summary
    finally:
        if own is not None:
            cluster = getattr(own, "cluster", None)
            own.close()
            if cluster is not None and not scheduler:
                cluster.close()
