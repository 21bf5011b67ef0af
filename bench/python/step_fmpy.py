#!/usr/bin/env python3
"""Steps a controller FMU through fmpy over the recorded Fig. 1 y sequence, as a Python master
would per communication step: setReal(y_k), getReal(u_k), doStep(t_k, h).

Works for both the Rust FMU (tsfmu export) and the pythonfmu one (tsfmu_py_controller.py): same
variable names. Prints one JSON line: ns_per_step (fastest repetition), x_hat and sum of u at
the end (the bench binary checks that all peers computed the same thing).

Usage: step_fmpy.py --fmu F --y FILE [--injection 1] [--dt 1e-4] [--eps 1e-3] [--reps 3] [--steps N]
"""
import argparse
import json
import shutil
import time

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--fmu", required=True)
    ap.add_argument("--y", required=True, help="one y_k per line")
    ap.add_argument("--h", type=float, default=1e-3)
    ap.add_argument("--injection", type=int, default=1)
    ap.add_argument("--dt", type=float, default=1e-4)
    ap.add_argument("--eps", type=float, default=1e-3)
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--steps", type=int, default=0, help="replay only the first N steps")
    a = ap.parse_args()
    ys = [float(line) for line in open(a.y) if line.strip()]
    if a.steps:
        ys = ys[: a.steps]
    md = read_model_description(a.fmu)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    d = extract(a.fmu)
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=d,
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="bench")
    fmu.instantiate()
    vy, vu = [vr["y[1]"]], [vr["u[1]"]]
    vx = [vr["x_hat[1]"], vr["x_hat[2]"]]
    best, out = float("inf"), None
    for rep in range(a.reps):
        if rep:
            fmu.reset()
        fmu.setInteger([vr["injection"]], [a.injection])
        fmu.setReal([vr["dt"], vr["eps"]], [a.dt, a.eps])
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        h, acc = a.h, 0.0
        set_real, get_real, do_step = fmu.setReal, fmu.getReal, fmu.doStep
        t0 = time.perf_counter()
        for k, y in enumerate(ys):
            set_real(vy, [y])
            acc += get_real(vu)[0]
            do_step(k * h, h)
        dt = time.perf_counter() - t0
        best = min(best, dt)
        out = {"x_hat": fmu.getReal(vx), "sum_u": acc}
    fmu.terminate()
    fmu.freeInstance()
    shutil.rmtree(d, ignore_errors=True)
    out.update({"ns_per_step": best / len(ys) * 1e9, "steps": len(ys), "reps": a.reps})
    print(json.dumps(out))


if __name__ == "__main__":
    main()
