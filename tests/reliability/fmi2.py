"""A raw ctypes host for the packaged tsfmu FMUs: loads binaries/linux64/<id>.so of an extracted
.fmu, reads its modelDescription.xml, and wraps instances with a recording logger. Raw calls, so
that NULL pointers and wrong call orders can be made too (tests/reliability/misuse.py)."""
import ctypes as C
import struct
import xml.etree.ElementTree as ET
import zipfile
from dataclasses import dataclass
from pathlib import Path

OK, WARNING, DISCARD, ERROR, FATAL = range(5)
STATUS_NAMES = ["OK", "Warning", "Discard", "Error", "Fatal", "Pending"]
MODEL_EXCHANGE, CO_SIMULATION = 0, 1
KINDS = {"DoStepStatus": 0, "PendingStatus": 1, "LastSuccessfulTime": 2, "Terminated": 3}

# The layer always logs with the format "%s" and the text as the one variadic argument: on SysV
# x86-64 a callback with one more `const char*` parameter receives it (the format is recorded and
# checked, so a different format would show).
LOGGER = C.CFUNCTYPE(None, C.c_void_p, C.c_char_p, C.c_int, C.c_char_p, C.c_char_p, C.c_char_p)
STEP_FINISHED = C.CFUNCTYPE(None, C.c_void_p, C.c_int)
ALLOCATE = C.CFUNCTYPE(C.c_void_p, C.c_size_t, C.c_size_t)
FREE = C.CFUNCTYPE(None, C.c_void_p)


class Callbacks(C.Structure):
    _fields_ = [("logger", LOGGER), ("allocateMemory", ALLOCATE), ("freeMemory", FREE),
                ("stepFinished", STEP_FINISHED), ("componentEnvironment", C.c_void_p)]


@dataclass
class Var:
    name: str
    vr: int
    ty: str  # Real, Integer, Boolean, String
    causality: str
    variability: str


P, D, I, U, SZ = C.c_void_p, C.c_double, C.c_int, C.c_uint, C.c_size_t
PU, PD, PI, PP = C.POINTER(C.c_uint), C.POINTER(C.c_double), C.POINTER(C.c_int), C.POINTER(C.c_void_p)
SIGNATURES = {
    "fmi2GetTypesPlatform": (C.c_char_p, []),
    "fmi2GetVersion": (C.c_char_p, []),
    "fmi2SetDebugLogging": (I, [P, I, SZ, PP]),
    "fmi2Instantiate": (P, [C.c_char_p, I, C.c_char_p, C.c_char_p, P, I, I]),
    "fmi2FreeInstance": (None, [P]),
    "fmi2SetupExperiment": (I, [P, I, D, D, I, D]),
    "fmi2EnterInitializationMode": (I, [P]),
    "fmi2ExitInitializationMode": (I, [P]),
    "fmi2Terminate": (I, [P]),
    "fmi2Reset": (I, [P]),
    "fmi2GetReal": (I, [P, PU, SZ, PD]),
    "fmi2GetInteger": (I, [P, PU, SZ, PI]),
    "fmi2GetBoolean": (I, [P, PU, SZ, PI]),
    "fmi2GetString": (I, [P, PU, SZ, PP]),
    "fmi2SetReal": (I, [P, PU, SZ, PD]),
    "fmi2SetInteger": (I, [P, PU, SZ, PI]),
    "fmi2SetBoolean": (I, [P, PU, SZ, PI]),
    "fmi2SetString": (I, [P, PU, SZ, PP]),
    "fmi2GetFMUstate": (I, [P, PP]),
    "fmi2SetFMUstate": (I, [P, P]),
    "fmi2FreeFMUstate": (I, [P, PP]),
    "fmi2SerializedFMUstateSize": (I, [P, P, C.POINTER(C.c_size_t)]),
    "fmi2SerializeFMUstate": (I, [P, P, C.c_char_p, SZ]),
    "fmi2DeSerializeFMUstate": (I, [P, C.c_char_p, SZ, PP]),
    "fmi2GetDirectionalDerivative": (I, [P, PU, SZ, PU, SZ, PD, PD]),
    "fmi2SetRealInputDerivatives": (I, [P, PU, SZ, PI, PD]),
    "fmi2GetRealOutputDerivatives": (I, [P, PU, SZ, PI, PD]),
    "fmi2DoStep": (I, [P, D, D, I]),
    "fmi2CancelStep": (I, [P]),
    "fmi2GetStatus": (I, [P, I, PI]),
    "fmi2GetRealStatus": (I, [P, I, PD]),
    "fmi2GetIntegerStatus": (I, [P, I, PI]),
    "fmi2GetBooleanStatus": (I, [P, I, PI]),
    "fmi2GetStringStatus": (I, [P, I, PP]),
}


class Fmu:
    """An extracted .fmu: its library (loaded once per process), GUID, variables, resources."""

    def __init__(self, fmu_path, into):
        into = Path(into)
        with zipfile.ZipFile(fmu_path) as z:
            z.extractall(into)
        root = ET.parse(into / "modelDescription.xml").getroot()
        self.guid = root.get("guid")
        self.identifier = root.find("CoSimulation").get("modelIdentifier")
        self.vars = []
        for sv in root.find("ModelVariables"):
            ty = next(ch.tag for ch in sv if ch.tag in ("Real", "Integer", "Boolean", "String"))
            self.vars.append(Var(sv.get("name"), int(sv.get("valueReference")), ty,
                                 sv.get("causality", "local"), sv.get("variability", "continuous")))
        self.resources = (into / "resources").resolve().as_uri()
        self.lib = C.CDLL(str(into / "binaries" / "linux64" / f"{self.identifier}.so"))
        for name, (res, args) in SIGNATURES.items():
            f = getattr(self.lib, name)
            f.restype, f.argtypes = res, args
        self.f = {name: getattr(self.lib, name) for name in SIGNATURES}

    def vrs(self, ty, pred=lambda v: True):
        return [v.vr for v in self.vars if v.ty == ty and pred(v)]

    def real_inputs(self):
        return self.vrs("Real", lambda v: v.causality == "input")

    def real_outputs(self):
        return self.vrs("Real", lambda v: v.causality == "output")

    def all_reals(self):
        return self.vrs("Real")

    def vr_of(self, name):
        return next(v.vr for v in self.vars if v.name == name)

    def instance(self, name="misuse"):
        inst, _ = Instance.create(self, name.encode(), CO_SIMULATION, self.guid.encode(),
                                  self.resources.encode())
        assert inst is not None, "fmi2Instantiate returned NULL"
        return inst


def uints(xs):
    return (C.c_uint * max(len(xs), 1))(*xs)


def doubles(xs):
    return (C.c_double * max(len(xs), 1))(*xs)


class Instance:
    """One instance with its own logger; `messages` is [(status, category, format, text)]."""

    def __init__(self, fmu, c, messages, keep):
        self.fmu, self.c, self.messages, self._keep, self.time = fmu, c, messages, keep, 0.0
        self.f = fmu.f

    @staticmethod
    def create(fmu, name, kind, guid, resources, functions=True, logger=True):
        messages = []

        def log(env, inst, status, category, fmt, text):
            fmt = (fmt or b"").decode(errors="replace")
            messages.append((status, (category or b"").decode(errors="replace"), fmt,
                             (text or b"").decode(errors="replace") if fmt == "%s" else fmt))

        cb_logger = LOGGER(log) if logger else LOGGER()
        cbs = Callbacks(cb_logger, ALLOCATE(), FREE(), STEP_FINISHED(), None)
        c = fmu.f["fmi2Instantiate"](name, kind, guid, resources,
                                     C.cast(C.pointer(cbs), C.c_void_p) if functions else None, 0, 1)
        if not c:
            return None, list(messages)
        return Instance(fmu, c, messages, (cb_logger, cbs)), list(messages)

    def free(self):
        if self.c:
            self.f["fmi2FreeInstance"](self.c)
            self.c = None

    def clear(self):
        self.messages.clear()

    def setup(self, start=0.0, stop=None):
        self.time = start
        return self.f["fmi2SetupExperiment"](self.c, 0, 0.0, start, stop is not None, stop or 0.0)

    def initialize(self, stop=None):
        for st in (self.setup(0.0, stop), self.f["fmi2EnterInitializationMode"](self.c),
                   self.f["fmi2ExitInitializationMode"](self.c)):
            assert st == OK, self.messages

    def step(self, h):
        s = self.f["fmi2DoStep"](self.c, self.time, h, 1)
        if s in (OK, WARNING):
            self.time += h
        return s

    def get_reals(self, vrs):
        out = (C.c_double * max(len(vrs), 1))()
        s = self.f["fmi2GetReal"](self.c, uints(vrs), len(vrs), out)
        return s, list(out)[:len(vrs)]

    def real_bits(self, vrs):
        s, v = self.get_reals(vrs)
        return [struct.pack("<d", x) for x in v] if s == OK else None

    def set_reals(self, vrs, values):
        return self.f["fmi2SetReal"](self.c, uints(vrs), len(vrs), doubles(values))

    def get_state(self):
        st = C.c_void_p()
        assert self.f["fmi2GetFMUstate"](self.c, C.byref(st)) == OK, self.messages
        return st

    def free_state(self, st):
        p = C.c_void_p(st.value if isinstance(st, C.c_void_p) else st)
        return self.f["fmi2FreeFMUstate"](self.c, C.byref(p))

    def serialize(self, st):
        n = C.c_size_t()
        assert self.f["fmi2SerializedFMUstateSize"](self.c, st, C.byref(n)) == OK, self.messages
        buf = C.create_string_buffer(n.value)
        assert self.f["fmi2SerializeFMUstate"](self.c, st, buf, n.value) == OK, self.messages
        return buf.raw

    def deserialize(self, data):
        st = C.c_void_p()
        s = self.f["fmi2DeSerializeFMUstate"](self.c, data, len(data), C.byref(st))
        return s, st


def fnv1a64(data):
    h = 0xcbf29ce484222325
    for b in data:
        h = ((h ^ b) * 0x100000001b3) & 0xFFFFFFFFFFFFFFFF
    return h


def reseal(data):
    """Serialized FMU state bytes with the trailing checksum recomputed (fmi2/src/fmustate.rs)."""
    body = bytes(data[:-8])
    return body + struct.pack("<Q", fnv1a64(body))


def with_other_guid(data):
    b = bytearray(data)
    n = struct.unpack_from("<I", b, 12)[0]
    for i in range(16, 16 + n):
        if chr(b[i]) in "0123456789abcdefABCDEF":
            b[i] = ord("1") if b[i] == ord("0") else ord("0")
    return reseal(b)
