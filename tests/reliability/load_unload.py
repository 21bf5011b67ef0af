"""fmpy loads, runs and unloads an FMU N times in this one process (the FMU's .so is dlopen-ed and
dlclose-d each time); prints JSON with the resident set size after the first and the last tenth.
Run in a subprocess by tests/test_reliability_load.py: a crash shows as a signal there.

    python load_unload.py FMU N"""
import json
import sys
import tempfile

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave


def rss_kb():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * 4


def main():
    path, n = sys.argv[1], int(sys.argv[2])
    md = read_model_description(path)
    unzipped = extract(path, unzipdir=tempfile.mkdtemp(prefix="tsfmu-load-"))
    inputs = [v.valueReference for v in md.modelVariables if v.causality == "input"]
    outputs = [v.valueReference for v in md.modelVariables if v.causality == "output"]
    rss, last = [], None
    for k in range(n):
        fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipped,
                        modelIdentifier=md.coSimulation.modelIdentifier, instanceName=f"load{k}")
        fmu.instantiate()
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        for s in range(5):
            fmu.setReal(inputs, [0.1 * (k % 7)] * len(inputs))
            fmu.doStep(currentCommunicationPoint=s * 1e-3, communicationStepSize=1e-3)
        y = fmu.getReal(outputs)
        assert last is None or k % 7 != 0 or y == last, "the same inputs gave different outputs"
        if k % 7 == 0:
            last = y
        fmu.terminate()
        fmu.freeInstance()
        fmu.freeLibrary()
        if k + 1 in (n // 10, n):
            rss.append(rss_kb())
    print(json.dumps({"loads": n, "rss_kb_first_tenth": rss[0], "rss_kb_end": rss[-1]}))


if __name__ == "__main__":
    main()
