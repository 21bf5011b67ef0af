#!/usr/bin/env python3
"""The Fig. 1 co-simulation of the two tsfmu FMUs with fmpy as the master, in the order of the
built-in master (src/cosim/master.rs, Gauss-Seidel), six calls per step as it makes them:
plant.doStep, every Real output of the plant read (y among them; the tsfmu plant's outputs
depend on no input) and y set on the controller, controller.doStep, every Real output of the
controller read (u among them) and u set on the plant; the two reads are the stored row.

Prints one JSON line: wall_s (fastest of --reps loops, instantiation excluded), fmi_s (time
inside the fmpy calls of that loop, measured in a separate instrumented loop), steps, final x.
Usage: fig1_fmpy.py --controller C.fmu --plant P.fmu [--reps 3] [--t-end 10] [--h 1e-3]
"""
import argparse
import json
import math
import pathlib
import sys
import time

# The FMU wrapper and the y/u links of the pytest master (tests/cosim.py).
sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "tests"))
from cosim import Slave, links, outputs_independent_of_inputs  # noqa: E402


def loop(p, c, t_end, h, timed):
    steps = int(math.ceil(t_end / h - 1e-9))
    # Each input fed by the output of the same name of the other FMU.
    y_from, y_to = links(c, p)
    u_from, u_to = links(p, c)
    p_out = [v.valueReference for v in p.outputs]
    c_out = [v.valueReference for v in c.outputs]
    assert outputs_independent_of_inputs(p.md), "the plant's outputs depend on its input"
    y_at = [p_out.index(vr) for vr in y_from]
    u_at = [c_out.index(vr) for vr in u_from]
    pf, cf = p.fmu, c.fmu
    rows = []
    fmi = [0.0]
    clock = time.perf_counter

    def call(fn, *args):
        if not timed:
            return fn(*args)
        t0 = clock()
        r = fn(*args)
        fmi[0] += clock() - t0
        return r

    def exchange():
        prow = call(pf.getReal, p_out)
        call(cf.setReal, y_to, [prow[i] for i in y_at])
        return prow

    def feed_back(prow):
        crow = call(cf.getReal, c_out)
        call(pf.setReal, u_to, [crow[i] for i in u_at])
        rows.append(prow + crow)

    feed_back(exchange())
    t0 = clock()
    for k in range(steps):
        t = min(k * h, t_end)
        hk = min((k + 1) * h, t_end) - t
        call(pf.doStep, t, hk)
        prow = exchange()
        call(cf.doStep, t, hk)
        feed_back(prow)
    wall = clock() - t0
    return wall, fmi[0], steps, rows[-1]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--controller", required=True)
    ap.add_argument("--plant", required=True)
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--t-end", type=float, default=10.0)
    ap.add_argument("--h", type=float, default=1e-3)
    a = ap.parse_args()
    t_open = time.perf_counter()
    p, c = Slave(a.plant, "plant"), Slave(a.controller, "controller")
    t_open = time.perf_counter() - t_open
    best, fmi_s, last = float("inf"), None, None
    for rep in range(a.reps + 1):
        if rep:
            p.fmu.reset()
            c.fmu.reset()
        p.init(a.t_end)
        c.init(a.t_end)
        timed = rep == a.reps  # the last loop is the instrumented one
        wall, fmi, steps, last = loop(p, c, a.t_end, a.h, timed)
        if timed:
            fmi_s, timed_wall = fmi, wall
        else:
            best = min(best, wall)
    x = [last[i] for i, v in enumerate(p.outputs) if v.name.startswith("x")]
    p.free()
    c.free()
    print(json.dumps({"wall_s": best, "fmi_s": fmi_s, "instrumented_wall_s": timed_wall,
                      "open_s": t_open, "steps": steps, "x": x}))


if __name__ == "__main__":
    main()
