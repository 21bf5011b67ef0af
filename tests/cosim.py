"""Co-simulation of the exported controller and plant FMUs with fmpy's FMU2Slave.

`run` replicates the built-in master of src/cosim/master.rs call for call (keep them in sync):
communication grid t_k = k h (k = 0..N, N = ceil(stop / h) with a 1e-9 tolerance, t_N = stop),
start: both initialised (plant first), then the exchange y -> controller, u -> plant and row 0;
Gauss-Seidel step k: plant.doStep(t_k, h_k) with u(t_k); y(t_{k+1}) -> controller;
controller.doStep(t_k, h_k); u(t_{k+1}) -> plant; record. Jacobi: both step with the values of
t_k, then the exchange. Rows hold every Real output of the plant, then of the controller.
The exchange is six calls per step, as the master's: y -> controller reads every Real output of
the plant (the row's plant part, y among them) when its modelDescription.xml says no output
depends on an input (else y alone, and the plant's row after u is set); u -> plant reads every
Real output of the controller (the row's controller part, u among them).

`run_like_fmpy_ssp` replicates fmpy.ssp.simulate_ssp's loop instead (see there).
"""
import csv
import math
import shutil

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave


def grid(step, stop):
    q = stop / step
    n = round(q) if abs(q - round(q)) <= 1e-9 * max(q, 1.0) else math.ceil(q)
    n = max(int(n), 1)
    return [stop if k == n else k * step for k in range(n + 1)]


class Slave:
    """One instantiated FMU with its Real inputs/outputs by name."""

    def __init__(self, path, role):
        self.md = read_model_description(path)
        self.dir = extract(path)
        self.role = role
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.inputs = [v for v in self.md.modelVariables if v.causality == "input"]
        self.outputs = [v for v in self.md.modelVariables if v.causality == "output" and v.type == "Real"]
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.dir,
                             modelIdentifier=self.md.coSimulation.modelIdentifier,
                             instanceName=role)
        self.fmu.instantiate()

    def set_start_values(self, values):
        for name, value in values.items():
            if name not in self.vars:
                raise KeyError(f"{self.role} FMU has no variable {name!r}")
            v = self.vars[name]
            if v.type == "Integer":
                self.fmu.setInteger([v.valueReference], [int(value)])
            else:
                self.fmu.setReal([v.valueReference], [float(value)])

    def init(self, stop):
        self.fmu.setupExperiment(startTime=0.0, stopTime=stop)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def free(self):
        self.fmu.terminate()
        self.fmu.freeInstance()
        shutil.rmtree(self.dir, ignore_errors=True)


def outputs_independent_of_inputs(md):
    """Every Real output listed in ModelStructure/Outputs with a `dependencies` attribute naming no
    input (src/cosim/structure.rs real_outputs_independent: the master reads only Real outputs)."""
    listed = {u.variable.name: u for u in md.outputs}
    outs = [v for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
    return all(v.name in listed and listed[v.name].dependencies is not None
               and not any(d.causality == "input" for d in listed[v.name].dependencies) for v in outs)


def links(to, frm):
    """(source vrs in `frm`, destination vrs in `to`): every input of `to` from the same-named output."""
    outs = {v.name: v.valueReference for v in frm.outputs}
    missing = [v.name for v in to.inputs if v.name not in outs]
    if missing:
        raise ValueError(f"inputs {missing} of the {to.role} FMU have no output of that name in the {frm.role} FMU")
    return [outs[v.name] for v in to.inputs], [v.valueReference for v in to.inputs]


def run(controller, plant, step, stop, coupling="gauss-seidel", set_controller=None, set_plant=None):
    """The closed loop; returns {"t": array, "<name>": array} for every Real output of both FMUs."""
    p = Slave(plant, "plant")
    c = Slave(controller, "controller")
    try:
        p.set_start_values(set_plant or {})
        c.set_start_values(set_controller or {})
        ctrl_u, plant_u = links(p, c)
        plant_y, ctrl_y = links(c, p)
        ts = grid(step, stop)
        p.init(stop)
        c.init(stop)
        p_out = [v.valueReference for v in p.outputs]
        c_out = [v.valueReference for v in c.outputs]
        rows = np.empty((len(ts), len(p_out) + len(c_out)))
        n_p = len(p_out)
        y_at = [p_out.index(vr) for vr in plant_y]
        u_at = [c_out.index(vr) for vr in ctrl_u]
        y_with_row = outputs_independent_of_inputs(p.md)

        def y_to_c(k):
            if y_with_row:
                row = p.fmu.getReal(p_out)
                rows[k, :n_p] = row
                y = [row[i] for i in y_at]
            else:
                y = p.fmu.getReal(plant_y)
            c.fmu.setReal(ctrl_y, y)

        def u_to_p(k):
            row = c.fmu.getReal(c_out)
            rows[k, n_p:] = row
            p.fmu.setReal(plant_u, [row[i] for i in u_at])
            if not y_with_row:
                rows[k, :n_p] = p.fmu.getReal(p_out)

        y_to_c(0)
        u_to_p(0)
        gauss_seidel = coupling == "gauss-seidel"
        for k in range(len(ts) - 1):
            t, h = ts[k], ts[k + 1] - ts[k]
            if gauss_seidel:
                p.fmu.doStep(t, h)
                y_to_c(k + 1)
                c.fmu.doStep(t, h)
                u_to_p(k + 1)
            else:
                p.fmu.doStep(t, h)
                c.fmu.doStep(t, h)
                y_to_c(k + 1)
                u_to_p(k + 1)
        names = [v.name for v in p.outputs] + [v.name for v in c.outputs]
        out = {"t": np.array(ts)}
        out.update({n: rows[:, i] for i, n in enumerate(names)})
        return out
    finally:
        p.free()
        c.free()


def run_like_fmpy_ssp(controller, plant, step, stop, set_controller=None, set_plant=None):
    """fmpy.ssp.simulate_ssp's master, call for call, so its result can be checked to round-off.

    Its loop: every connector starts at 0.0 (the outputs of the initialised FMUs are never read, so
    the first step sees y = 0 and u = 0), time advances by accumulation (time += h while
    time < stop), each component sets its inputs from the connectors, steps and reads its outputs,
    then all connections are applied (Jacobi). Row k is labelled with the time *before* step k but
    holds the values after it. Parameters are set between setupExperiment and
    enterInitializationMode.
    """
    slaves = {"plant": Slave(plant, "plant"), "controller": Slave(controller, "controller")}
    p, c = slaves["plant"], slaves["controller"]
    try:
        for s, values in ((p, set_plant), (c, set_controller)):
            s.fmu.setupExperiment(startTime=0.0)
            s.set_start_values(values or {})
            s.fmu.enterInitializationMode()
            s.fmu.exitInitializationMode()
        value = {(s.role, v.name): 0.0 for s in (p, c) for v in s.inputs + s.outputs}
        rows, time = [], 0.0
        while time < stop:
            for role, s in slaves.items():  # the SSD's element order (the order does not matter)
                for v in s.inputs:
                    s.fmu.setReal([v.valueReference], [value[(role, v.name)]])
                s.fmu.doStep(currentCommunicationPoint=time, communicationStepSize=step)
                for v in s.outputs:
                    value[(role, v.name)] = s.fmu.getReal([v.valueReference])[0]
            for v in c.inputs:
                value[("controller", v.name)] = value[("plant", v.name)]
            for v in p.inputs:
                value[("plant", v.name)] = value[("controller", v.name)]
            rows.append((time, dict(value)))
            time += step
        out = {"t": np.array([r[0] for r in rows])}
        for key in rows[0][1]:
            out[f"{key[0]}.{key[1]}"] = np.array([r[1][key] for r in rows])
        return out
    finally:
        p.free()
        c.free()


def read_tsfmu_csv(path):
    """tsfmu simulate --csv: t, x1.., xh1.., u (or u1..)."""
    with open(path, newline="") as f:
        r = csv.reader(f)
        header = next(r)
        data = np.array([[float(v) for v in row] for row in r])
    return {name: data[:, i] for i, name in enumerate(header)}


def reference_module():
    """tests/reference/closed_loop_ref.py as a module (its plant (59) and exact observer (31))."""
    import importlib.util
    from pathlib import Path
    path = Path(__file__).resolve().parent / "reference" / "closed_loop_ref.py"
    spec = importlib.util.spec_from_file_location("closed_loop_ref", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod
