"""Runs tests/reliability/MISUSE.md on a packaged FMU through ctypes (the Python twin of
fmi2/testkit/src/misuse/). Meant to run in a subprocess, so that a crash
is seen by the caller (tests/test_reliability_misuse.py) instead of killing it:

    python misuse.py FMU OTHER_FMU WORKDIR GROUP

GROUP is `sequence` (every function in every reachable state, and with a NULL component) or
`cases:I:J` (rows I..J of the Arguments table). Prints one JSON object: ran, failures, skipped."""
import ctypes as C
import json
import math
import re
import struct
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from fmi2 import (DISCARD, ERROR, KINDS, MODEL_EXCHANGE, CO_SIMULATION, OK, STATUS_NAMES, Fmu,  # noqa: E402
                  Instance, doubles, reseal, uints, with_other_guid)

MATRIX = (Path(__file__).resolve().parent / "MISUSE.md").read_text()
STATES = ["instantiated", "init", "done", "done-stop", "failed", "terminated", "error"]
H = 1e-3


class Skip(Exception):
    pass


def table(section, nth=0):
    start = MATRIX.index(f"## {section}\n")
    body = MATRIX[start:]
    end = body.find("\n## ", 3)
    body = body if end < 0 else body[:end]
    tables, cur = [], None
    for line in body.splitlines():
        if line.startswith("|"):
            if cur is None:
                cur = []
                tables.append(cur)
            cur.append([c.strip() for c in line.strip().strip("|").split(" | ")])
        else:
            cur = None
    return tables[nth][2:]


def cases():
    out = []
    for r in table("Arguments"):
        words = r[2].split()
        args = dict(w.split("=", 1) for w in words[1:])
        out.append(dict(name=r[0], state=r[1], func=words[0], args=args, returns=r[3],
                        logs=r[4], after=r[5]))
    return out


def allowed():
    return [(r[0], r[1].split() if len(r) > 1 else []) for r in table("Call sequence")]


def recipe(identifier, state):
    for r in table("States", 1):
        if r[0] == identifier and r[1] == state:
            return [(a.split(" = ")[0].strip(), float(a.split(" = ")[1])) for a in r[2].split(";")]
    return None


def bring(fmu, state):
    i = fmu.instance()
    if state == "init":
        assert i.setup() == OK and fmu.f["fmi2EnterInitializationMode"](i.c) == OK
    elif state != "instantiated":
        i.initialize(2 * H if state == "done-stop" else None)
        assert i.step(H) == OK, i.messages
        if state == "failed":
            ins = fmu.real_inputs()
            assert i.set_reals(ins, [sys.float_info.max] * len(ins)) == OK
            assert i.step(H) == DISCARD, i.messages
        elif state == "terminated":
            assert fmu.f["fmi2Terminate"](i.c) == OK
        elif state == "error":
            r = recipe(fmu.identifier, "error")
            if r is None:
                i.free()
                return None
            for name, v in r:
                assert i.set_reals([fmu.vr_of(name)], [v]) == OK, i.messages
            assert i.step(H) == ERROR, i.messages
    i.clear()
    return i


def ty_of(func):
    for t in ("Real", "Integer", "Boolean"):
        if t in func:
            return t
    return "String"


def class_vr(fmu, cls, ty):
    pred = {
        "INPUT": lambda v: v.causality == "input",
        "OUTPUT": lambda v: v.causality == "output",
        "TUNABLE": lambda v: v.causality == "parameter" and v.variability == "tunable",
        "FIXED": lambda v: v.causality == "parameter" and v.variability == "fixed",
    }
    if cls == "UNKNOWN":
        return max(v.vr for v in fmu.vars) + 1000
    if cls == "OTHER_TYPE":
        same = {v.vr for v in fmu.vars if v.ty == ty}
        for v in fmu.vars:
            if v.ty != ty and v.vr not in same:
                return v.vr
        raise Skip(f"every value reference is also a {ty}")
    for v in fmu.vars:
        if v.ty == ty and pred[cls](v):
            return v.vr
    raise Skip(f"no {ty} variable of class {cls}")


def num(s, time):
    if s == "nan":
        return math.nan
    if s in ("inf", "-inf"):
        return float(s)
    if s.startswith("T"):
        return time + (float(s[1:]) if len(s) > 1 else 0.0)
    return float(s)


def items(s):
    return [x.strip('"') for x in s.strip("[]").split(",")]


NULL = None


def call(fmu, other, inst, func, a):
    f, c = fmu.f, inst.c
    ty = ty_of(func)
    null = lambda k: a.get(k) == "NULL"  # noqa: E731
    if "vr" in a and a["vr"] != "NULL":
        vrs = [class_vr(fmu, cl, ty) for cl in a["vr"].split(",")]
    elif "vr" in a:
        vrs = []
    else:
        cls = ("INPUT" if func.startswith("fmi2Set") else "OUTPUT") if ty == "Real" else "TUNABLE"
        try:
            vrs = [class_vr(fmu, cls, ty)]
        except Skip:
            vrs = []
    nvr = int(a.get("nvr", len(vrs)))
    n = max(nvr, 1)
    vr_p = None if null("vr") else uints(vrs)
    values = items(a["value"]) if a.get("value") not in (None, "NULL") else []
    null_value = null("value")
    if ty == "Real":
        val = doubles([num(v, inst.time) for v in values] if values else [0.0] * n)
        out = (C.c_double * n)()
    elif ty == "String":
        keep = [v.encode() for v in values]
        val = (C.c_void_p * n)(*[C.cast(C.c_char_p(k), C.c_void_p).value for k in keep])
        out = (C.c_void_p * n)()
    else:
        ints = [int(v) for v in values] if values else [0] * n
        if func == "fmi2SetInteger" and not values and vrs:
            cur = (C.c_int * len(vrs))()
            f["fmi2GetInteger"](c, uints(vrs), len(vrs), cur)
            ints = list(cur) if any(cur) else ints
        val = (C.c_int * n)(*ints)
        out = (C.c_int * n)()
    valid = inst.get_state()
    freed = inst.get_state()
    assert inst.free_state(freed) == OK
    foreign_cell = (C.c_uint64 * 64)()
    foreign = C.c_void_p(C.addressof(foreign_cell))
    pick = {"NULL": C.c_void_p(), "FOREIGN": foreign, "FREED": freed}
    state = lambda: pick.get(a.get("state"), valid)  # noqa: E731
    vbytes = inst.serialize(valid)
    inst.clear()
    t = num(a["t"], inst.time) if "t" in a else inst.time
    h = num(a["h"], inst.time) if "h" in a else H
    kind = lambda d: KINDS[a.get("kind", d)]  # noqa: E731
    flag = lambda k, d: int(a.get(k, d))  # noqa: E731
    fl = lambda k, d: num(a[k], inst.time) if k in a else d  # noqa: E731
    if func == "fmi2SetDebugLogging":
        cats = [x.encode() for x in items(a["categories"])] if a.get("categories") not in (None, "NULL") else []
        arr = (C.c_void_p * max(len(cats), 1))(*[C.cast(C.c_char_p(x), C.c_void_p).value for x in cats])
        s = f[func](c, flag("on", 1), flag("n", 0), None if (null("categories") or not cats) else arr)
    elif func == "fmi2SetupExperiment":
        s = f[func](c, flag("toleranceDefined", 0), fl("tolerance", 0.0), fl("start", 0.0),
                    flag("stopDefined", 0), fl("stop", 0.0))
    elif func in ("fmi2EnterInitializationMode", "fmi2ExitInitializationMode", "fmi2Terminate",
                  "fmi2Reset", "fmi2CancelStep"):
        s = f[func](c)
    elif func.startswith("fmi2Get") and func[7:] in ("Real", "Integer", "Boolean", "String"):
        s = f[func](c, vr_p, nvr, None if null_value else out)
    elif func.startswith("fmi2Set") and func[7:] in ("Real", "Integer", "Boolean", "String"):
        s = f[func](c, vr_p, nvr, None if null_value else val)
    elif func == "fmi2GetFMUstate":
        st = C.c_void_p()
        s = f[func](c, None if null("state") else C.byref(st))
        if st.value:
            inst.free_state(st)
    elif func == "fmi2SetFMUstate":
        s = f[func](c, state())
    elif func == "fmi2FreeFMUstate":
        st = C.c_void_p(state().value)
        s = f[func](c, None if null("state") else C.byref(st))
    elif func == "fmi2SerializedFMUstateSize":
        size = C.c_size_t()
        s = f[func](c, state(), None if null("size") else C.byref(size))
    elif func == "fmi2SerializeFMUstate":
        buf = C.create_string_buffer(len(vbytes) + 1)
        size = len(vbytes) - 1 if a.get("size") == "SIZE-1" else len(vbytes)
        s = f[func](c, state(), None if null("bytes") else buf, size)
    elif func == "fmi2DeSerializeFMUstate":
        b = bytearray(vbytes)
        kind_b = a.get("bytes", "VALID")
        if kind_b == "TRUNCATED":
            b = b[:-1]
        elif kind_b == "CORRUPT":
            b[len(b) // 2] ^= 0x55
        elif kind_b == "VERSION":
            b[8:12] = struct.pack("<I", 99)
            b = bytearray(reseal(b))
        elif kind_b == "OTHER_GUID":
            b = bytearray(with_other_guid(b))
        elif kind_b == "OTHER_FMU":
            oi = bring(other, "done")
            ost = oi.get_state()
            b = bytearray(oi.serialize(ost))
            oi.free_state(ost)
            oi.free()
        elif kind_b == "EMPTY":
            b = bytearray()
        st = C.c_void_p()
        s = f[func](c, None if null("bytes") else bytes(b), len(b), None if null("state") else C.byref(st))
        if st.value:
            inst.free_state(st)
    elif func == "fmi2GetDirectionalDerivative":
        du = (C.c_double * 1)()
        s = f[func](c, uints(fmu.real_outputs()[:1]), 1, uints(fmu.real_inputs()[:1]), 1, doubles([1.0]), du)
    elif func == "fmi2SetRealInputDerivatives":
        s = f[func](c, uints(fmu.real_inputs()[:1]), 1, (C.c_int * 1)(1), doubles([0.0]))
    elif func == "fmi2GetRealOutputDerivatives":
        s = f[func](c, uints(fmu.real_outputs()[:1]), 1, (C.c_int * 1)(1), (C.c_double * 1)())
    elif func == "fmi2DoStep":
        s = f[func](c, t, h, 1)
    elif func in ("fmi2GetStatus", "fmi2GetIntegerStatus", "fmi2GetBooleanStatus"):
        v = C.c_int()
        d = "Terminated" if func == "fmi2GetBooleanStatus" else "DoStepStatus"
        s = f[func](c, kind(d), None if null_value else C.byref(v))
    elif func == "fmi2GetRealStatus":
        v = C.c_double()
        s = f[func](c, kind("LastSuccessfulTime"), None if null_value else C.byref(v))
    elif func == "fmi2GetStringStatus":
        v = C.c_void_p()
        s = f[func](c, kind("PendingStatus"), None if null_value else C.byref(v))
    else:
        raise AssertionError(f"unknown function {func}")
    msgs = list(inst.messages)
    inst.free_state(valid)  # may already be freed by the case itself
    inst.messages[:] = msgs
    return s


def call_null(fmu, func):
    f = fmu.f
    vr, v, i = uints([0]), (C.c_double * 1)(), (C.c_int * 1)()
    st, p = C.c_void_p(), (C.c_void_p * 1)()
    if func == "fmi2FreeInstance":
        f[func](None)
        return None
    args = {
        "fmi2SetDebugLogging": (1, 0, None), "fmi2SetupExperiment": (0, 0.0, 0.0, 0, 0.0),
        "fmi2GetReal": (vr, 1, v), "fmi2GetInteger": (vr, 1, i), "fmi2GetBoolean": (vr, 1, i),
        "fmi2GetString": (vr, 1, p), "fmi2SetReal": (vr, 1, v), "fmi2SetInteger": (vr, 1, i),
        "fmi2SetBoolean": (vr, 1, i), "fmi2SetString": (vr, 1, p), "fmi2GetFMUstate": (C.byref(st),),
        "fmi2SetFMUstate": (None,), "fmi2FreeFMUstate": (C.byref(st),),
        "fmi2SerializedFMUstateSize": (None, C.byref(C.c_size_t())),
        "fmi2SerializeFMUstate": (None, C.create_string_buffer(8), 8),
        "fmi2DeSerializeFMUstate": (b"12345678", 8, C.byref(st)),
        "fmi2GetDirectionalDerivative": (vr, 1, vr, 1, v, v),
        "fmi2SetRealInputDerivatives": (vr, 1, i, v), "fmi2GetRealOutputDerivatives": (vr, 1, i, v),
        "fmi2DoStep": (0.0, H, 1), "fmi2GetStatus": (0, i), "fmi2GetRealStatus": (2, v),
        "fmi2GetIntegerStatus": (0, i), "fmi2GetBooleanStatus": (3, i),
        "fmi2GetStringStatus": (1, p),
    }.get(func, ())
    return f[func](None, *args)


def run_sequence(fmu, other):
    ran, failures, skipped = 0, [], []
    for func, ok_states in allowed():
        for state in STATES:
            inst = bring(fmu, state)
            if inst is None:
                skipped.append(f"{func} in {state}: not reachable")
                continue
            try:
                s = call(fmu, other, inst, func, {})
            except Skip as e:
                skipped.append(f"{func} in {state}: {e}")
                continue
            ran += 1
            illegal = any(m[0] == ERROR and "Illegal call sequence" in m[3] for m in inst.messages)
            here = ("done" if state == "done-stop" else state) in ok_states
            if here and illegal:
                failures.append(f"{func} in {state}: refused as an illegal call sequence")
            if not here and not (s == ERROR and illegal):
                failures.append(f"{func} in {state}: returned {STATUS_NAMES[s]} without logging an "
                                f"illegal call sequence ({inst.messages})")
            inst.free()
        ran += 1
        s = call_null(fmu, func)
        if s != ERROR:
            failures.append(f"{func}(NULL): returned {s}")
    call_null(fmu, "fmi2FreeInstance")
    return ran, failures, skipped


def instantiate(fmu, a):
    q = lambda s: s.strip('"').encode()  # noqa: E731
    name = None if a.get("name") == "NULL" else q(a.get("name", "misuse"))
    guid = None if a.get("guid") == "NULL" else q(a.get("guid", fmu.guid))
    kind = MODEL_EXCHANGE if a.get("type") == "ModelExchange" else CO_SIMULATION
    res = q(a["resources"]) if "resources" in a else fmu.resources.encode()
    inst, msgs = Instance.create(fmu, name, kind, guid, res, a.get("functions") != "NULL",
                                 a.get("logger") != "NULL")
    if inst is not None:
        inst.free()
        return "instance", msgs
    return "NULL", msgs


def run_case(fmu, other, case):
    if case["func"] == "fmi2Instantiate":
        return instantiate(fmu, case["args"])
    inst = bring(fmu, case["state"])
    if inst is None:
        raise Skip(f"state {case['state']} not reachable")
    try:
        before = inst.real_bits(fmu.all_reals())
        s = call(fmu, other, inst, case["func"], case["args"])
        msgs = list(inst.messages)
        if case["after"] in ("same", "values"):
            assert inst.real_bits(fmu.all_reals()) == before, \
                f"{case['name']}: values changed by a call that must have no effect"
            if case["after"] == "same" and case["state"] == "done":
                st = inst.step(H)
                assert st == OK, f"{case['name']}: a valid step after the call: {inst.messages}"
        return STATUS_NAMES[s], msgs
    finally:
        inst.free()


def run_cases(fmu, other, lo, hi):
    ran, failures, skipped = 0, [], []
    for case in cases()[lo:hi]:
        try:
            got, msgs = run_case(fmu, other, case)
        except Skip as e:
            skipped.append(f"{case['name']}: {e}")
            continue
        except AssertionError as e:
            failures.append(str(e))
            continue
        ran += 1
        if got != case["returns"]:
            failures.append(f"{case['name']}: returned {got}, documented {case['returns']} ({msgs})")
            continue
        if any(m[2] != "%s" for m in msgs):
            failures.append(f"{case['name']}: logged with a format other than %s")
        want = {n: k for k, n in enumerate(STATUS_NAMES)}.get(got, ERROR)
        if case["logs"] != "-":
            if not any(m[0] == want and case["logs"] in m[3] for m in msgs):
                failures.append(f"{case['name']}: no {STATUS_NAMES[want]} message containing "
                                f"{case['logs']!r} ({msgs})")
        elif got == "Error" and not any(m[0] == ERROR for m in msgs):
            failures.append(f"{case['name']}: fmi2Error without a message")
    return ran, failures, skipped


def main():
    fmu_path, other_path, work, group = sys.argv[1:5]
    fmu = Fmu(fmu_path, Path(work) / "fmu")
    other = Fmu(other_path, Path(work) / "other")
    if group == "sequence":
        ran, failures, skipped = run_sequence(fmu, other)
    else:
        _, lo, hi = group.split(":")
        ran, failures, skipped = run_cases(fmu, other, int(lo), int(hi))
    print(json.dumps({"fmu": fmu.identifier, "group": group, "ran": ran, "failures": failures,
                      "skipped": skipped}))


if __name__ == "__main__":
    main()
