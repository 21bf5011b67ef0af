"""What runs on a Dask worker: a chunk of scenarios on FMUs received as bytes.

The calls are those of tsfmu's built-in master (src/simulate/master.rs) and of the sweep's slave
(src/sweep/slave.rs, run.rs), call for call, and the metrics those of src/sweep/metrics.rs, operation
for operation, so that each row equals the one `tsfmu sweep` writes. Keep them in sync.
"""
import array
import ctypes
import hashlib
import io
import math
import os
import tempfile
import time
import zipfile
from collections import deque

from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (FMU2Slave, fmi2Boolean, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, fmi2Integer, fmi2Real, fmi2True,
                       fmi2ValueReference)

STATUS = {2: "discarded", 3: "error", 4: "fatal", 5: "pending"}
KEEP = 4  # messages kept per instance (src/simulate/fmu_log.rs)

# Per worker process: the FMUs unpacked once, by the SHA-256 of their bytes.
_UNPACKED = {}


def fmt(x):
    """Rust's `{:?}` of an f64: Python's shortest repr with the exponent written as Rust does."""
    if x != x:
        return "NaN"
    if x == math.inf:
        return "inf"
    if x == -math.inf:
        return "-inf"
    r = repr(float(x))
    if "e" in r:
        m, e = r.split("e")
        return f"{m}e{int(e)}"
    return r


def quote(s):
    """A CSV field as src/sweep/table.rs writes it: quoted only when it must be."""
    if any(c in s for c in ',"\n\r'):
        return '"' + s.replace('"', '""') + '"'
    return s


def unpack(data):
    """The FMU unpacked once per worker process, in a folder named by its SHA-256 (the worker code
    may arrive by value with each task, so an in-memory cache would not outlive the task)."""
    key = hashlib.sha256(data).hexdigest()
    if key not in _UNPACKED:
        d = os.path.join(tempfile.gettempdir(), f"tsfmu-dask-{os.getpid()}-{key[:20]}")
        if not os.path.isfile(os.path.join(d, "modelDescription.xml")):
            tmp = tempfile.mkdtemp(prefix=".tsfmu-dask-", dir=tempfile.gettempdir())
            with zipfile.ZipFile(io.BytesIO(data)) as z:
                z.extractall(tmp)
            os.replace(tmp, d) if not os.path.exists(d) else None
        _UNPACKED[key] = (d, read_model_description(d))
    return _UNPACKED[key]


class Failed(Exception):
    def __init__(self, status, message):
        super().__init__(message)
        self.status, self.message = status, message


class Slave:
    """One instance, as src/sweep/slave.rs's SweepSlave: resets between runs, keeps the first failure."""

    _count = 0

    def __init__(self, data, role):
        self.role = role
        self.dir, md = unpack(data)
        self.vars = {v.name: v for v in md.modelVariables}
        reals = [v for v in md.modelVariables if v.type == "Real"]
        self.inputs = [(v.name, v.valueReference) for v in reals if v.causality == "input"]
        self.outputs = [(v.name, v.valueReference) for v in reals if v.causality == "output"]
        # src/cosim/structure.rs: every Real output listed with a `dependencies` naming no input.
        listed = {u.variable.name: u.dependencies for u in md.outputs}
        self.outputs_independent_of_inputs = all(
            listed.get(v.name) is not None and not any(d.causality == "input" for d in listed[v.name])
            for v in reals if v.causality == "output")
        Slave._count += 1
        name = f"sweep-{role}-{os.getpid()}-{Slave._count}"
        self.name = name
        self.log = deque(maxlen=KEEP)
        _LOGS[name.encode()] = self.log
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=self.dir,
                             modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        self.fmu.instantiate(visible=False, callbacks=_callbacks(), loggingOn=True)
        self.fresh = True
        # The per-step calls go to the C functions fmpy loaded (argtypes set), not through its
        # Python wrappers: same calls, a third of the interpreter's work per call.
        # Own function objects without argtypes: the arguments are ctypes objects made once.
        self._get_real, self._set_real, self._do_step = (_untyped(self.fmu.dll, n) for n in (
            "fmi2GetReal", "fmi2SetReal", "fmi2DoStep"))
        self._c = ctypes.c_void_p(self.fmu.component)

    def said(self):
        msgs = [m.replace("\n", " ").replace("\r", " ") for m in self.log]
        self.log.clear()
        return ": " + " | ".join(msgs) if msgs else ""

    def call(self, function, f, *args, t=None):
        try:
            res = f(*args)
        except FMICallException as e:
            self.failed(function, e.status, t)
        if res == 1:  # fmi2Warning: passes; what it logged is dropped
            self.log.clear()
        return res

    def failed(self, function, status, t=None):
        at = f" at t = {fmt(t)}" if t is not None else ""
        status = STATUS.get(status, "error")
        raise Failed(status, f"{self.role}: {function} returned {status}{at}{self.said()}") from None

    def raw(self, function, res, t=None):
        """The status of a direct C call, handled as `call` handles fmpy's."""
        if res == 1:
            self.log.clear()
        elif res > 1:
            self.failed(function, res, t)

    def prepare(self):
        if not self.fresh:
            self.call("fmi2Reset", self.fmu.fmi2Reset, self.fmu.component)
        self.fresh = False
        self.log.clear()  # a run's messages are its own (src/sweep/slave.rs prepare)

    def set_value(self, name, v):
        var = self.vars[name]
        vr = (fmi2ValueReference * 1)(var.valueReference)
        if var.type in ("Integer", "Enumeration"):
            self.call("fmi2SetInteger", self.fmu.fmi2SetInteger, self.fmu.component, vr, 1,
                      (fmi2Integer * 1)(int(v)))
        elif var.type == "Boolean":
            self.call("fmi2SetBoolean", self.fmu.fmi2SetBoolean, self.fmu.component, vr, 1,
                      (fmi2Boolean * 1)(1 if v != 0.0 else 0))
        else:
            self.call("fmi2SetReal", self.fmu.fmi2SetReal, self.fmu.component, vr, 1, (fmi2Real * 1)(v))

    def init(self, stop):
        c = self.fmu.component
        self.call("fmi2SetupExperiment", self.fmu.fmi2SetupExperiment, c, 0, 0.0, 0.0, 1, stop)
        self.call("fmi2EnterInitializationMode", self.fmu.fmi2EnterInitializationMode, c)
        self.call("fmi2ExitInitializationMode", self.fmu.fmi2ExitInitializationMode, c)

    def get(self, vrs, n, buf):
        res = self._get_real(self._c, vrs, n, buf)
        if res:
            self.raw("fmi2GetReal", res)
        return buf

    def set(self, vrs, n, buf):
        res = self._set_real(self._c, vrs, n, buf)
        if res:
            self.raw("fmi2SetReal", res)

    def step(self, t, h):
        res = self._do_step(self._c, fmi2Real(t), fmi2Real(h), _TRUE)
        if res:
            self.raw("fmi2DoStep", res, t)

    def terminate(self):
        self.call("fmi2Terminate", self.fmu.fmi2Terminate, self.fmu.component)

    def free(self):
        _LOGS.pop(self.name.encode(), None)
        try:
            self.fmu.fmi2FreeInstance(self.fmu.component)
            self.fmu.freeLibrary()
        except Exception:
            pass


# fmpy's logger proxy (it formats the variadic message in C) keeps one Python logger per process,
# so one callback serves every instance and routes each message by instance name.
_LOGS = {}
_CALLBACKS = []


def _log_message(env, instance, status, category, message):
    log = _LOGS.get(instance)
    if log is not None:
        log.append(message.decode("utf-8", "replace"))


def _callbacks():
    if not _CALLBACKS:
        from fmpy.logging import addLoggerProxy
        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(_log_message)
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(_calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(_free)
        addLoggerProxy(ctypes.byref(cb))
        _CALLBACKS.append(cb)
    return _CALLBACKS[0]


_libc = ctypes.CDLL(None)
_libc.calloc.restype = ctypes.c_void_p
_libc.calloc.argtypes = [ctypes.c_size_t, ctypes.c_size_t]
_libc.free.argtypes = [ctypes.c_void_p]


def _calloc(n, size):
    return _libc.calloc(n, size)


def _free(p):
    _libc.free(p)


def grid(step, stop):
    """src/simulate/master.rs grid: t_k = k h, N = ceil(stop / h) within 1e-9, t_N = stop."""
    q = stop / step
    n = round(q) if abs(q - round(q)) <= 1e-9 * max(q, 1.0) else math.ceil(q)
    n = max(int(n), 1)
    return [stop if k == n else k * step for k in range(n + 1)]


def links(to, frm):
    outs = dict(frm.outputs)
    src = [outs[name] for name, _ in to.inputs]
    dst = [vr for _, vr in to.inputs]
    return src, dst


def _arr(vrs):
    return (fmi2ValueReference * len(vrs))(*vrs), ctypes.c_size_t(len(vrs))


_TRUE = ctypes.c_int(fmi2True)


def _untyped(dll, name):
    """A new function object for `name` (indexing makes one; fmpy's keeps its argtypes)."""
    f = dll[name]
    f.argtypes = None
    f.restype = ctypes.c_int
    return f


def master_run(plant, ctrl, step, stop, jacobi):
    """src/cosim/master.rs run: the same calls in the same order (six per step: each side's Real
    outputs read once, the linked values taken from them); returns (t, outputs by name)."""
    ts = grid(step, stop)
    ctrl_u, plant_u = links(plant, ctrl)
    plant_y, ctrl_y = links(ctrl, plant)
    (plant_y, ny), (ctrl_y, _), (ctrl_u, nu), (plant_u, _) = map(_arr, (plant_y, ctrl_y, ctrl_u, plant_u))
    y = (fmi2Real * ny.value)()
    u = (fmi2Real * nu.value)()
    p_out, np_ = _arr([vr for _, vr in plant.outputs])
    c_out, nc = _arr([vr for _, vr in ctrl.outputs])
    pb = (fmi2Real * np_.value)()
    cb = (fmi2Real * nc.value)()
    # The outputs of every step as raw doubles, plant's then controller's, read back as columns.
    rec = bytearray()
    plant.init(stop)
    ctrl.init(stop)

    p_vrs, c_vrs = [vr for _, vr in plant.outputs], [vr for _, vr in ctrl.outputs]
    y_at = [p_vrs.index(vr) for vr in plant_y]
    u_at = [c_vrs.index(vr) for vr in ctrl_u]
    y_with_row = plant.outputs_independent_of_inputs

    def p2c():
        if y_with_row:
            plant.get(p_out, np_, pb)
            for j, i in enumerate(y_at):
                y[j] = pb[i]
        else:
            plant.get(plant_y, ny, y)
        ctrl.set(ctrl_y, ny, y)

    def c2p():
        ctrl.get(c_out, nc, cb)
        for j, i in enumerate(u_at):
            u[j] = cb[i]
        plant.set(plant_u, nu, u)
        if not y_with_row:
            plant.get(p_out, np_, pb)

    def record():
        rec.extend(pb)
        rec.extend(cb)

    p2c()
    c2p()
    record()
    for k in range(len(ts) - 1):
        t, t1 = ts[k], ts[k + 1]
        h = t1 - t
        if jacobi:
            plant.step(t, h)
            ctrl.step(t, h)
            p2c()
            c2p()
        else:
            plant.step(t, h)
            p2c()
            ctrl.step(t, h)
            c2p()
        record()
    plant.terminate()
    ctrl.terminate()
    names = [("plant", n) for n, _ in plant.outputs] + [("controller", n) for n, _ in ctrl.outputs]
    values = array.array("d")
    values.frombytes(rec)
    return ts, names, [values[j::len(names)] for j in range(len(names))]


def _family(names, columns, source, base):
    """src/simulate/trajectory.rs family: base[i] of source, sorted by i."""
    found = []
    for j, (src, name) in enumerate(names):
        if src != source or not name.startswith(base + "[") or not name.endswith("]"):
            continue
        inner = name[len(base) + 1:-1]
        if inner.isdigit() and int(inner) >= 1:
            found.append((int(inner), j))
    found.sort()
    return [columns[j] for _, j in found]


def _norm(vals):
    s = 0.0
    for v in vals:
        s += v * v
    return math.sqrt(s)


def _norms(cols):
    """||.|| of every sample of a family: _norm of (c[k] for c in cols), for each k."""
    return [_norm(vals) for vals in zip(*cols)]


def _max_abs(cols):
    """The largest |v| over the columns, NaN never counting (Rust's `a > max` from 0.0)."""
    best = 0.0
    for col in cols:
        for a in map(abs, col):
            if a > best:
                best = a
    return best


def _entry_time(t, within):
    n = len(t)
    for k in range(n - 1, -1, -1):
        if not within(k):
            return None if k + 1 == n else t[k + 1]
    return t[0]


def metrics(ts, names, columns, m):
    """src/sweep/metrics.rs compute, operation for operation (same sums in the same order)."""
    x = _family(names, columns, "plant", "x")
    xh = _family(names, columns, "controller", "x_hat")
    u = _family(names, columns, "controller", "u")
    ey = _family(names, columns, "controller", "e_y")
    n = len(ts)
    xn = _norms(x)
    x_final = xn[n - 1]
    band = m["settling_band"] * xn[0]
    max_u = _max_abs(u)
    max_e = 0.0
    if len(xh) == len(x):
        diffs = [[a - b for a, b in zip(ca, cb)] for ca, cb in zip(x, xh)]
        for e in _norms(diffs):
            if e > max_e:
                max_e = e
    stol = m["sliding_tolerance"]
    eyn = _norms(ey) if ey else None
    sliding = None if not ey else _entry_time(ts, lambda k: eyn[k] <= stol)
    region = m["region"]

    def left(fam):
        if region is None or len(region) != len(fam):
            return None
        return any(not (lo <= v <= hi) for col, (lo, hi) in zip(fam, region) for v in col)

    settling = _entry_time(ts, lambda k: xn[k] <= band)
    opt = lambda v: "" if v is None else fmt(v)  # noqa: E731
    flag = lambda v: "" if v is None else ("true" if v else "false")  # noqa: E731
    return [
        "true" if x_final <= m["tolerance"] else "false", fmt(x_final), opt(settling), fmt(max_u), fmt(max_e),
        opt(sliding), flag(left(x)), flag(left(xh)),
    ]


N_METRICS = 8


def run_chunk(fmus, plan, scenarios):
    """Runs `scenarios` ([id, variant, v1, ...] rows of plan.json) and returns (rows, seconds, cpu):
    the table's lines, as src/sweep/table.rs writes them, and the time spent in this task (wall,
    and CPU of this worker process)."""
    started = time.perf_counter()
    cpu = time.process_time()
    labels = [c["label"] for c in plan["controllers"]]
    several = len(labels) > 1
    jacobi = plan["coupling"] == "jacobi"
    vary = plan["vary"]
    plant = None
    ctrls = {}
    out = []
    try:
        for sc in scenarios:
            sid, variant, values = sc[0], sc[1], sc[2:]
            fields = [str(sid)] + ([labels[variant]] if several else []) + [fmt(v) for v in values]
            try:
                if plant is None:
                    plant = Slave(fmus["plant"], "plant")
                if variant not in ctrls:
                    ctrls[variant] = Slave(fmus["controllers"][variant], "controller")
                ctrl = ctrls[variant]
                plant.prepare()
                ctrl.prepare()
                for name, v in plan["set"]["plant"]:
                    plant.set_value(name, v)
                for entry, v in zip(vary, values):
                    if entry["fmu"] == "plant":
                        plant.set_value(entry["name"], v)
                for name, v in plan["set"]["controller"]:
                    ctrl.set_value(name, v)
                for entry, v in zip(vary, values):
                    if entry["fmu"] == "controller":
                        ctrl.set_value(entry["name"], v)
                ts, names, rows = master_run(plant, ctrl, plan["step"], plan["stop"], jacobi)
                fields += ["ok"] + metrics(ts, names, rows, plan["metrics"]) + [""]
            except Failed as f:
                fields += [f.status] + [""] * N_METRICS + [f.message]
                # A failed instance is not reused (src/sweep/run.rs).
                if plant is not None:
                    plant.free()
                plant = None
                if variant in ctrls:
                    ctrls.pop(variant).free()
            out.append(",".join(quote(s) for s in fields) + "\n")
    finally:
        for s in [plant, *ctrls.values()]:
            if s is not None:
                s.free()
    return out, time.perf_counter() - started, time.process_time() - cpu


def noop(x):
    """An empty task, to measure Dask's per-task overhead."""
    return x
