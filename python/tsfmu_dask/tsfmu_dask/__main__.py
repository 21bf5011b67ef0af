"""python -m tsfmu_dask SPEC.toml --out DIR [--scheduler tcp://HOST:8786] [--workers N] [--chunk N]"""
import argparse
import sys

from .sweep import PlanError, run_sweep


def main(argv=None):
    ap = argparse.ArgumentParser(prog="tsfmu-dask", description=__doc__)
    ap.add_argument("spec", help="the sweep specification (docs/sweeps.md)")
    ap.add_argument("--out", required=True, help="output folder: plan.json, fmus/, results.csv, dask_summary.json")
    ap.add_argument("--scheduler", help="address of a running Dask scheduler (default: a LocalCluster)")
    ap.add_argument("--workers", type=int, default=2, help="worker processes of the LocalCluster (default 2)")
    ap.add_argument("--chunk", type=int, help="scenarios per task (default: about 8 tasks per worker)")
    ap.add_argument("--limit", type=int, help="only the first N scenarios (for measurements)")
    ap.add_argument("--tsfmu", help="the tsfmu binary (default: $TSFMU_BIN, then tsfmu on PATH)")
    a = ap.parse_args(argv)
    if a.workers < 1 or (a.chunk is not None and a.chunk < 1):
        print("tsfmu-dask: error: --workers and --chunk must be at least 1", file=sys.stderr)
        return 2
    try:
        s = run_sweep(a.spec, a.out, scheduler=a.scheduler, workers=a.workers, chunk=a.chunk, tsfmu=a.tsfmu,
                      limit=a.limit)
    except PlanError as e:
        print(e, file=sys.stderr)
        return e.code
    print(f"{s['scenarios']} scenarios on {s['workers']} workers in {s['tasks']} tasks: {s['wall_s']:.2f} s wall, "
          f"{s['per_run_s'] * 1e3:.1f} ms per run ({s['per_run_cpu_s'] * 1e3:.1f} ms CPU), {s['overhead_per_task_s'] * 1e3:.1f} ms overhead per task "
          f"(an empty task: {s['empty_task_s'] * 1e3:.2f} ms)")
    print(f"table: {a.out}/results.csv")
    return 0


if __name__ == "__main__":
    sys.exit(main())
