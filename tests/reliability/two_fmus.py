"""Runs the controller and/or the plant FMU through ctypes with a fixed input schedule and prints
the bits of all Real values after every step (JSON). Run as `controller`, `plant` (one FMU in the
process) and `both` (both libraries loaded, instances interleaved step by step, a third instance
of the controller alive in between): tests/test_reliability_load.py compares them.

    python two_fmus.py CONTROLLER_FMU PLANT_FMU WORKDIR MODE STEPS"""
import json
import math
import struct
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from fmi2 import OK, Fmu  # noqa: E402


def schedule(which, k, m):
    return [0.4 * math.sin(0.01 * k + j + (1.7 if which == "plant" else 0.3)) for j in range(m)]


class Runner:
    def __init__(self, fmu, which):
        self.fmu, self.which = fmu, which
        self.inst = fmu.instance(which)
        self.inst.initialize()
        self.trace = []

    def step(self, k):
        ins = self.fmu.real_inputs()
        assert self.inst.set_reals(ins, schedule(self.which, k, len(ins))) == OK
        assert self.inst.step(1e-3) == OK, self.inst.messages
        s, v = self.inst.get_reals(self.fmu.all_reals())
        assert s == OK
        self.trace.append("".join(struct.pack("<d", x).hex() for x in v))


def main():
    cpath, ppath, work, mode, steps = sys.argv[1], sys.argv[2], Path(sys.argv[3]), sys.argv[4], int(sys.argv[5])
    runners = {}
    if mode in ("controller", "both"):
        runners["controller"] = Runner(Fmu(cpath, work / "c"), "controller")
    if mode in ("plant", "both"):
        runners["plant"] = Runner(Fmu(ppath, work / "p"), "plant")
    extra = None
    for k in range(steps):
        for r in runners.values():
            r.step(k)
        if mode == "both" and k == steps // 2:
            # Another instance of the controller, stepped with other inputs, then freed.
            extra = Runner(runners["controller"].fmu, "plant")
            for j in range(10):
                extra.step(j)
            extra.inst.free()
    print(json.dumps({name: r.trace for name, r in runners.items()}))


if __name__ == "__main__":
    main()
