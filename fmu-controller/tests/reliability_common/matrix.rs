//! Interpreter of tests/reliability/MISUSE.md (the same tables tests/reliability/misuse.py runs
//! through ctypes): brings a fresh instance into a state, makes one call, checks the status, the
//! logged message and that a failed call had no effect.

use super::*;
use std::collections::HashMap;

pub const MATRIX: &str = include_str!("../../../tests/reliability/MISUSE.md");

/// States reachable through the FMI API (MISUSE.md, "States").
pub const STATES: [&str; 7] = [
    "instantiated",
    "init",
    "done",
    "done-stop",
    "failed",
    "terminated",
    "error",
];

/// The rows of the first table after the heading `## {section}`, header and rule dropped.
pub fn table(section: &str, nth: usize) -> Vec<Vec<String>> {
    let start = MATRIX
        .find(&format!("## {section}\n"))
        .unwrap_or_else(|| panic!("MISUSE.md has no section {section}"));
    let body = &MATRIX[start..];
    let body = &body[..body[3..].find("\n## ").map_or(body.len(), |e| e + 3)];
    let mut tables: Vec<Vec<Vec<String>>> = Vec::new();
    let mut in_table = false;
    for line in body.lines() {
        if line.starts_with('|') {
            if !in_table {
                tables.push(Vec::new());
                in_table = true;
            }
            let cells: Vec<String> = line
                .trim()
                .trim_matches('|')
                .split(" | ")
                .map(|c| c.trim().to_string())
                .collect();
            tables.last_mut().unwrap().push(cells);
        } else {
            in_table = false;
        }
    }
    let t = tables.into_iter().nth(nth).expect("table");
    t.into_iter().skip(2).collect()
}

/// One row of the "Arguments" table.
#[derive(Clone, Debug)]
pub struct Case {
    pub name: String,
    pub state: String,
    pub func: String,
    pub args: HashMap<String, String>,
    pub returns: String,
    pub logs: String,
    pub after: String,
}

pub fn cases() -> Vec<Case> {
    table("Arguments", 0)
        .into_iter()
        .map(|r| {
            let mut words = r[2].split_whitespace();
            let func = words.next().unwrap().to_string();
            let args = words
                .map(|w| {
                    let (k, v) = w
                        .split_once('=')
                        .unwrap_or_else(|| panic!("bad argument {w}"));
                    (k.to_string(), v.to_string())
                })
                .collect();
            Case {
                name: r[0].clone(),
                state: r[1].clone(),
                func,
                args,
                returns: r[3].clone(),
                logs: r[4].clone(),
                after: r[5].clone(),
            }
        })
        .collect()
}

/// (function, states where it is allowed) of the "Call sequence" table.
pub fn allowed() -> Vec<(String, Vec<String>)> {
    table("Call sequence", 0)
        .into_iter()
        .map(|r| {
            let states = r.get(1).map_or(vec![], |s| {
                s.split_whitespace().map(str::to_string).collect()
            });
            (r[0].clone(), states)
        })
        .collect()
}

/// The recipe that makes `state` reachable for `identifier`: (variable, value) pairs.
pub fn recipe(identifier: &str, state: &str) -> Option<Vec<(String, f64)>> {
    table("States", 1)
        .into_iter()
        .find(|r| r[0] == identifier && r[1] == state)
        .map(|r| {
            r[2].split(';')
                .map(|a| {
                    let (n, v) = a.split_once(" = ").expect("name = value");
                    (n.trim().to_string(), v.trim().parse().unwrap())
                })
                .collect()
        })
}

pub const H: f64 = 1e-3;

/// A fresh instance in `state`, or None if the state is not reachable for this FMU.
pub fn bring(t: &Target, state: &str) -> Option<Inst> {
    let mut i = t.instance("misuse");
    match state {
        "instantiated" => {}
        "init" => {
            assert_eq!(i.setup(0.0, None), OK);
            assert_eq!(i.enter_init(), OK);
        }
        "done" | "done-stop" | "failed" | "terminated" | "error" => {
            i.initialize((state == "done-stop").then_some(2.0 * H));
            assert_eq!(i.step(H), OK, "{:?}", i.messages());
            match state {
                "failed" => {
                    let ins = t.real_inputs();
                    assert_eq!(i.set_reals(&ins, &vec![f64::MAX; ins.len()]), OK);
                    assert_eq!(i.step(H), DISCARD, "{:?}", i.messages());
                }
                "terminated" => assert_eq!(i.terminate(), OK),
                "error" => {
                    let r = recipe(t.identifier, "error")?;
                    for (name, v) in r {
                        assert_eq!(
                            i.set_reals(&[t.vr_of(&name)], &[v]),
                            OK,
                            "{:?}",
                            i.messages()
                        );
                    }
                    assert_eq!(i.step(H), ERROR, "{:?}", i.messages());
                }
                _ => {}
            }
        }
        _ => panic!("unknown state {state}"),
    }
    i.clear();
    Some(i)
}

/// The outcome of one call.
#[derive(Debug, PartialEq)]
pub enum Outcome {
    Status(fmi2Status),
    Instance,
    Null,
    Void,
}

impl Outcome {
    pub fn describe(&self) -> String {
        match self {
            Outcome::Status(s) => status_name(*s).to_string(),
            Outcome::Instance => "instance".into(),
            Outcome::Null => "NULL".into(),
            Outcome::Void => "void".into(),
        }
    }
}

/// Why a case was not run for this FMU.
#[derive(Debug)]
pub struct Skip(pub String);

fn ty_of(func: &str) -> Ty {
    if func.contains("Real") {
        Ty::Real
    } else if func.contains("Integer") {
        Ty::Integer
    } else if func.contains("Boolean") {
        Ty::Boolean
    } else {
        Ty::String
    }
}

fn class_vr(t: &Target, class: &str, ty: Ty) -> Result<u32, Skip> {
    let max = t.vars.iter().map(|v| v.vr).max().unwrap_or(0);
    let of = |pred: &dyn Fn(&Var) -> bool| {
        t.vars
            .iter()
            .find(|v| v.ty == ty && pred(v))
            .map(|v| v.vr)
            .ok_or_else(|| Skip(format!("no {ty:?} variable of class {class}")))
    };
    match class {
        "INPUT" => of(&|v| v.causality == Causality::Input),
        "OUTPUT" => of(&|v| v.causality == Causality::Output),
        "TUNABLE" => {
            of(&|v| v.causality == Causality::Parameter && v.variability == Variability::Tunable)
        }
        "FIXED" => {
            of(&|v| v.causality == Causality::Parameter && v.variability == Variability::Fixed)
        }
        "UNKNOWN" => Ok(max + 1000),
        "OTHER_TYPE" => t
            .vars
            .iter()
            .find(|v| v.ty != ty && !t.vars.iter().any(|w| w.ty == ty && w.vr == v.vr))
            .map(|v| v.vr)
            .ok_or_else(|| Skip(format!("every value reference is also a {ty:?}"))),
        _ => panic!("unknown value reference class {class}"),
    }
}

fn parse_f64(s: &str, time: f64) -> f64 {
    match s {
        "nan" => f64::NAN,
        "inf" => f64::INFINITY,
        "-inf" => f64::NEG_INFINITY,
        _ => {
            if let Some(rest) = s.strip_prefix('T') {
                if rest.is_empty() {
                    return time;
                }
                return time + rest.parse::<f64>().unwrap();
            }
            s.parse().unwrap_or_else(|_| panic!("bad number {s}"))
        }
    }
}

fn list(s: &str) -> Vec<String> {
    s.trim_matches(|c| c == '[' || c == ']')
        .split(',')
        .map(|x| x.trim_matches('"').to_string())
        .collect()
}

fn status_kind(s: &str) -> fmi2StatusKind {
    match s {
        "DoStepStatus" => fmi2StatusKind_fmi2DoStepStatus,
        "PendingStatus" => fmi2StatusKind_fmi2PendingStatus,
        "LastSuccessfulTime" => fmi2StatusKind_fmi2LastSuccessfulTime,
        "Terminated" => fmi2StatusKind_fmi2Terminated,
        _ => panic!("unknown status kind {s}"),
    }
}

/// Runs `case` on `t`: the outcome and the messages logged during the call.
pub fn run(t: &Target, case: &Case) -> Result<(Outcome, Vec<Msg>), Skip> {
    if case.func == "fmi2Instantiate" {
        return Ok(instantiate(t, &case.args));
    }
    let inst =
        bring(t, &case.state).ok_or_else(|| Skip(format!("state {} not reachable", case.state)))?;
    let before = inst.real_bits(&t.all_reals());
    let outcome = call(t, &inst, &case.func, &case.args)?;
    let msgs = inst.messages();
    if case.after == "same" || case.after == "values" {
        let after = inst.real_bits(&t.all_reals());
        assert_eq!(
            before, after,
            "{}: values changed by a call that must have no effect",
            case.name
        );
        if case.after == "same" && case.state == "done" {
            let mut i = inst;
            let st = i.step(H);
            assert_eq!(
                st,
                OK,
                "{}: a valid step after the call: {:?}",
                case.name,
                i.messages()
            );
        }
    }
    Ok((outcome, msgs))
}

fn instantiate(t: &Target, a: &HashMap<String, String>) -> (Outcome, Vec<Msg>) {
    let unquote = |s: &str| s.trim_matches('"').to_string();
    let name = match a.get("name").map(String::as_str) {
        Some("NULL") => None,
        Some(s) => Some(unquote(s)),
        None => Some("misuse".to_string()),
    };
    let guid = match a.get("guid").map(String::as_str) {
        Some("NULL") => None,
        Some(s) => Some(unquote(s)),
        None => Some(t.guid.clone()),
    };
    let kind = match a.get("type").map(String::as_str) {
        Some("ModelExchange") => fmi2Type_fmi2ModelExchange,
        _ => fmi2Type_fmi2CoSimulation,
    };
    let res = a.get("resources").map(|s| unquote(s));
    let (inst, msgs) = Inst::create(
        t,
        name.as_deref(),
        kind,
        guid.as_deref(),
        res.as_deref(),
        a.get("functions").map(String::as_str) != Some("NULL"),
        a.get("logger").map(String::as_str) != Some("NULL"),
    );
    let outcome = if inst.is_some() {
        Outcome::Instance
    } else {
        Outcome::Null
    };
    (outcome, msgs)
}

/// Makes one call of `func` on `inst` with the valid default arguments, overridden by `a`.
pub fn call(
    t: &Target,
    inst: &Inst,
    func: &str,
    a: &HashMap<String, String>,
) -> Result<Outcome, Skip> {
    let api = &t.api;
    let c = inst.c;
    let get = |k: &str| a.get(k).map(String::as_str);
    let is_null = |k: &str| get(k) == Some("NULL");
    let ty = ty_of(func);
    // Value references: the class list given, else a valid default for the function's type.
    let vrs: Vec<u32> = match get("vr") {
        Some("NULL") => vec![],
        Some(classes) => classes
            .split(',')
            .map(|cl| class_vr(t, cl, ty))
            .collect::<Result<_, _>>()?,
        None => {
            let default = if func.starts_with("fmi2Set") {
                "INPUT"
            } else {
                "OUTPUT"
            };
            let class = match ty {
                Ty::Real => default,
                _ => "TUNABLE",
            };
            class_vr(t, class, ty).map(|v| vec![v]).unwrap_or_default()
        }
    };
    let nvr: usize = get("nvr").map_or(vrs.len(), |n| n.parse().unwrap());
    let vr_ptr = if is_null("vr") {
        ptr::null()
    } else {
        vrs.as_ptr()
    };
    let n = nvr.max(1);
    let values: Vec<String> = get("value")
        .filter(|v| *v != "NULL")
        .map(list)
        .unwrap_or_default();
    let reals: Vec<f64> = if values.is_empty() || ty != Ty::Real {
        vec![0.0; n]
    } else {
        values.iter().map(|v| parse_f64(v, inst.time)).collect()
    };
    let ints: Vec<i32> = if values.is_empty() {
        vec![0; n]
    } else {
        values.iter().map(|v| v.parse().unwrap_or(1)).collect()
    };
    let strings: Vec<CString> = values
        .iter()
        .map(|v| CString::new(v.as_str()).unwrap())
        .collect();
    let string_ptrs: Vec<*const c_char> = if strings.is_empty() {
        vec![ptr::null(); n]
    } else {
        strings.iter().map(|s| s.as_ptr()).collect()
    };
    let mut out_r = vec![0.0f64; n];
    let mut out_i = vec![0i32; n];
    let mut out_s: Vec<*const c_char> = vec![ptr::null(); n];
    let null_value = is_null("value");
    macro_rules! vp {
        ($v:expr) => {
            if null_value {
                ptr::null_mut()
            } else {
                $v.as_mut_ptr()
            }
        };
    }
    macro_rules! cp {
        ($v:expr) => {
            if null_value {
                ptr::null()
            } else {
                $v.as_ptr()
            }
        };
    }
    // FMU states: a valid one made now, one freed, a foreign pointer.
    let valid = inst.get_state();
    let freed = inst.get_state();
    assert_eq!(inst.free_state(freed), OK);
    let mut foreign_cell = [0u64; 64];
    let foreign: fmi2FMUstate = foreign_cell.as_mut_ptr().cast();
    let pick = |k: &str| match get(k) {
        Some("NULL") => ptr::null_mut(),
        Some("FOREIGN") => foreign,
        Some("FREED") => freed,
        _ => valid,
    };
    let valid_bytes = inst.serialize(valid);
    inst.clear();
    let t_arg = get("t").map_or(inst.time, |s| parse_f64(s, inst.time));
    let h_arg = get("h").map_or(H, |s| parse_f64(s, inst.time));
    let kind = |d: &str| status_kind(get("kind").unwrap_or(d));
    let flag = |k: &str, d: i32| get(k).map_or(d, |v| v.parse().unwrap());
    let num = |k: &str, d: f64| get(k).map_or(d, |v| parse_f64(v, inst.time));
    let s = unsafe {
        match func {
            "fmi2SetDebugLogging" => {
                let cats: Vec<CString> = get("categories")
                    .filter(|v| *v != "NULL")
                    .map(list)
                    .unwrap_or_default()
                    .iter()
                    .map(|s| CString::new(s.as_str()).unwrap())
                    .collect();
                let ptrs: Vec<*const c_char> = cats.iter().map(|s| s.as_ptr()).collect();
                let p = if is_null("categories") || ptrs.is_empty() {
                    ptr::null()
                } else {
                    ptrs.as_ptr()
                };
                (api.set_debug_logging.unwrap())(c, flag("on", 1), flag("n", 0) as usize, p)
            }
            "fmi2SetupExperiment" => (api.setup_experiment.unwrap())(
                c,
                flag("toleranceDefined", 0),
                num("tolerance", 0.0),
                num("start", 0.0),
                flag("stopDefined", 0),
                num("stop", 0.0),
            ),
            "fmi2EnterInitializationMode" => (api.enter_initialization_mode.unwrap())(c),
            "fmi2ExitInitializationMode" => (api.exit_initialization_mode.unwrap())(c),
            "fmi2Terminate" => (api.terminate.unwrap())(c),
            "fmi2Reset" => (api.reset.unwrap())(c),
            "fmi2GetReal" => (api.get_real.unwrap())(c, vr_ptr, nvr, vp!(out_r)),
            "fmi2GetInteger" => (api.get_integer.unwrap())(c, vr_ptr, nvr, vp!(out_i)),
            "fmi2GetBoolean" => (api.get_boolean.unwrap())(c, vr_ptr, nvr, vp!(out_i)),
            "fmi2GetString" => (api.get_string.unwrap())(c, vr_ptr, nvr, vp!(out_s)),
            "fmi2SetReal" => (api.set_real.unwrap())(c, vr_ptr, nvr, cp!(reals)),
            "fmi2SetInteger" => {
                // Default: the variable's own start value (valid in every settable state).
                let ints = if values.is_empty() && !vrs.is_empty() {
                    let mut cur = vec![0i32; vrs.len()];
                    let _ =
                        (api.get_integer.unwrap())(c, vrs.as_ptr(), vrs.len(), cur.as_mut_ptr());
                    inst.clear();
                    if cur.iter().all(|&x| x == 0) {
                        ints
                    } else {
                        cur
                    }
                } else {
                    ints
                };
                (api.set_integer.unwrap())(c, vr_ptr, nvr, cp!(ints))
            }
            "fmi2SetBoolean" => (api.set_boolean.unwrap())(c, vr_ptr, nvr, cp!(ints)),
            "fmi2SetString" => (api.set_string.unwrap())(c, vr_ptr, nvr, cp!(string_ptrs)),
            "fmi2GetFMUstate" => {
                let mut st: fmi2FMUstate = ptr::null_mut();
                let p = if is_null("state") {
                    ptr::null_mut()
                } else {
                    &mut st as *mut _
                };
                let r = (api.get_fmu_state.unwrap())(c, p);
                if !st.is_null() {
                    inst.free_state(st);
                }
                r
            }
            "fmi2SetFMUstate" => (api.set_fmu_state.unwrap())(c, pick("state")),
            "fmi2FreeFMUstate" => {
                let mut st = pick("state");
                let p = if is_null("state") {
                    ptr::null_mut()
                } else {
                    &mut st as *mut _
                };
                (api.free_fmu_state.unwrap())(c, p)
            }
            "fmi2SerializedFMUstateSize" => {
                let mut size = 0usize;
                let p = if is_null("size") {
                    ptr::null_mut()
                } else {
                    &mut size as *mut _
                };
                (api.serialized_fmu_state_size.unwrap())(c, pick("state"), p)
            }
            "fmi2SerializeFMUstate" => {
                let mut buf = vec![0u8; valid_bytes.len() + 1];
                let size = match get("size") {
                    Some("SIZE-1") => valid_bytes.len() - 1,
                    _ => valid_bytes.len(),
                };
                let p = if is_null("bytes") {
                    ptr::null_mut()
                } else {
                    buf.as_mut_ptr().cast()
                };
                (api.serialize_fmu_state.unwrap())(c, pick("state"), p, size)
            }
            "fmi2DeSerializeFMUstate" => {
                let mut b = valid_bytes.clone();
                match get("bytes") {
                    Some("TRUNCATED") => {
                        b.pop();
                    }
                    Some("CORRUPT") => {
                        let m = b.len() / 2;
                        b[m] ^= 0x55;
                    }
                    Some("VERSION") => {
                        b[8..12].copy_from_slice(&99u32.to_le_bytes());
                        reseal(&mut b);
                    }
                    Some("OTHER_GUID") => b = with_other_guid(&b),
                    Some("OTHER_FMU") => {
                        return Err(Skip("needs the other FMU in the process".into()))
                    }
                    Some("EMPTY") => b.clear(),
                    _ => {}
                }
                let mut st: fmi2FMUstate = ptr::null_mut();
                let p = if is_null("state") {
                    ptr::null_mut()
                } else {
                    &mut st as *mut _
                };
                let bp = if is_null("bytes") {
                    ptr::null()
                } else {
                    b.as_ptr().cast()
                };
                let r = (api.deserialize_fmu_state.unwrap())(c, bp, b.len(), p);
                if !st.is_null() {
                    inst.free_state(st);
                }
                r
            }
            "fmi2GetDirectionalDerivative" => {
                let (u, k) = (t.real_outputs()[0], t.real_inputs()[0]);
                let (dk, mut du) = ([1.0f64], [0.0f64]);
                (api.get_directional_derivative.unwrap())(
                    c,
                    &u,
                    1,
                    &k,
                    1,
                    dk.as_ptr(),
                    du.as_mut_ptr(),
                )
            }
            "fmi2SetRealInputDerivatives" => {
                let (k, order, v) = (t.real_inputs()[0], [1i32], [0.0f64]);
                (api.set_real_input_derivatives.unwrap())(c, &k, 1, order.as_ptr(), v.as_ptr())
            }
            "fmi2GetRealOutputDerivatives" => {
                let (u, order, mut v) = (t.real_outputs()[0], [1i32], [0.0f64]);
                (api.get_real_output_derivatives.unwrap())(c, &u, 1, order.as_ptr(), v.as_mut_ptr())
            }
            "fmi2DoStep" => (api.do_step.unwrap())(c, t_arg, h_arg, 1),
            "fmi2CancelStep" => (api.cancel_step.unwrap())(c),
            "fmi2GetStatus" => {
                let mut v: fmi2Status = 0;
                let p = if null_value {
                    ptr::null_mut()
                } else {
                    &mut v as *mut _
                };
                (api.get_status.unwrap())(c, kind("DoStepStatus"), p)
            }
            "fmi2GetRealStatus" => {
                let mut v = 0.0;
                let p = if null_value {
                    ptr::null_mut()
                } else {
                    &mut v as *mut _
                };
                (api.get_real_status.unwrap())(c, kind("LastSuccessfulTime"), p)
            }
            "fmi2GetIntegerStatus" => {
                let mut v = 0;
                let p = if null_value {
                    ptr::null_mut()
                } else {
                    &mut v as *mut _
                };
                (api.get_integer_status.unwrap())(c, kind("DoStepStatus"), p)
            }
            "fmi2GetBooleanStatus" => {
                let mut v = 0;
                let p = if null_value {
                    ptr::null_mut()
                } else {
                    &mut v as *mut _
                };
                (api.get_boolean_status.unwrap())(c, kind("Terminated"), p)
            }
            "fmi2GetStringStatus" => {
                let mut v: fmi2String = ptr::null();
                let p = if null_value {
                    ptr::null_mut()
                } else {
                    &mut v as *mut _
                };
                (api.get_string_status.unwrap())(c, kind("PendingStatus"), p)
            }
            _ => panic!("unknown function {func}"),
        }
    };
    let msgs = inst.messages();
    // Fails (and logs) when the case itself freed `valid`; the case's messages are restored.
    let _ = inst.free_state(valid);
    inst.sink.0.lock().unwrap().clear();
    inst.sink.0.lock().unwrap().extend(msgs);
    Ok(Outcome::Status(s))
}

/// Calls `func` with a NULL component (fmi2FreeInstance too); must not crash.
pub fn call_null(t: &Target, func: &str) -> Option<fmi2Status> {
    let api = &t.api;
    let c: fmi2Component = ptr::null_mut();
    let mut v = [0.0f64; 1];
    let mut i = [0i32; 1];
    let vr = [0u32];
    let mut st: fmi2FMUstate = ptr::null_mut();
    let mut size = 0usize;
    let mut bytes = [0u8; 8];
    let mut s: fmi2String = ptr::null();
    let mut ss = [ptr::null::<c_char>(); 1];
    let o = [1i32];
    unsafe {
        Some(match func {
            "fmi2FreeInstance" => {
                (api.free_instance.unwrap())(c);
                return None;
            }
            "fmi2SetDebugLogging" => (api.set_debug_logging.unwrap())(c, 1, 0, ptr::null()),
            "fmi2SetupExperiment" => (api.setup_experiment.unwrap())(c, 0, 0.0, 0.0, 0, 0.0),
            "fmi2EnterInitializationMode" => (api.enter_initialization_mode.unwrap())(c),
            "fmi2ExitInitializationMode" => (api.exit_initialization_mode.unwrap())(c),
            "fmi2Terminate" => (api.terminate.unwrap())(c),
            "fmi2Reset" => (api.reset.unwrap())(c),
            "fmi2GetReal" => (api.get_real.unwrap())(c, vr.as_ptr(), 1, v.as_mut_ptr()),
            "fmi2GetInteger" => (api.get_integer.unwrap())(c, vr.as_ptr(), 1, i.as_mut_ptr()),
            "fmi2GetBoolean" => (api.get_boolean.unwrap())(c, vr.as_ptr(), 1, i.as_mut_ptr()),
            "fmi2GetString" => (api.get_string.unwrap())(c, vr.as_ptr(), 1, ss.as_mut_ptr()),
            "fmi2SetReal" => (api.set_real.unwrap())(c, vr.as_ptr(), 1, v.as_ptr()),
            "fmi2SetInteger" => (api.set_integer.unwrap())(c, vr.as_ptr(), 1, i.as_ptr()),
            "fmi2SetBoolean" => (api.set_boolean.unwrap())(c, vr.as_ptr(), 1, i.as_ptr()),
            "fmi2SetString" => (api.set_string.unwrap())(c, vr.as_ptr(), 1, ss.as_ptr()),
            "fmi2GetFMUstate" => (api.get_fmu_state.unwrap())(c, &mut st),
            "fmi2SetFMUstate" => (api.set_fmu_state.unwrap())(c, st),
            "fmi2FreeFMUstate" => (api.free_fmu_state.unwrap())(c, &mut st),
            "fmi2SerializedFMUstateSize" => {
                (api.serialized_fmu_state_size.unwrap())(c, st, &mut size)
            }
            "fmi2SerializeFMUstate" => {
                (api.serialize_fmu_state.unwrap())(c, st, bytes.as_mut_ptr().cast(), 8)
            }
            "fmi2DeSerializeFMUstate" => {
                (api.deserialize_fmu_state.unwrap())(c, bytes.as_ptr().cast(), 8, &mut st)
            }
            "fmi2GetDirectionalDerivative" => {
                let dk = [1.0];
                (api.get_directional_derivative.unwrap())(
                    c,
                    vr.as_ptr(),
                    1,
                    vr.as_ptr(),
                    1,
                    dk.as_ptr(),
                    v.as_mut_ptr(),
                )
            }
            "fmi2SetRealInputDerivatives" => {
                (api.set_real_input_derivatives.unwrap())(c, vr.as_ptr(), 1, o.as_ptr(), v.as_ptr())
            }
            "fmi2GetRealOutputDerivatives" => (api.get_real_output_derivatives.unwrap())(
                c,
                vr.as_ptr(),
                1,
                o.as_ptr(),
                v.as_mut_ptr(),
            ),
            "fmi2DoStep" => (api.do_step.unwrap())(c, 0.0, H, 1),
            "fmi2CancelStep" => (api.cancel_step.unwrap())(c),
            "fmi2GetStatus" => {
                let mut st: fmi2Status = 0;
                (api.get_status.unwrap())(c, 0, &mut st)
            }
            "fmi2GetRealStatus" => (api.get_real_status.unwrap())(c, 2, v.as_mut_ptr()),
            "fmi2GetIntegerStatus" => (api.get_integer_status.unwrap())(c, 0, i.as_mut_ptr()),
            "fmi2GetBooleanStatus" => (api.get_boolean_status.unwrap())(c, 3, i.as_mut_ptr()),
            "fmi2GetStringStatus" => (api.get_string_status.unwrap())(c, 1, &mut s),
            _ => panic!("unknown function {func}"),
        })
    }
}

/// Runs the whole matrix on `t`; returns (cases run, cases skipped with reasons) and panics
/// with every failing case listed.
pub fn run_all(t: &Target) -> (usize, Vec<String>) {
    let mut failures = Vec::new();
    let mut skipped = Vec::new();
    let mut ran = 0;
    // Call sequence: every function in every reachable state.
    for (func, ok_states) in allowed() {
        for state in STATES {
            let Some(inst) = bring(t, state) else {
                skipped.push(format!("{func} in {state}: not reachable"));
                continue;
            };
            let outcome = call(t, &inst, &func, &HashMap::new());
            let Ok(Outcome::Status(s)) = outcome else {
                skipped.push(format!("{func} in {state}: {outcome:?}"));
                continue;
            };
            ran += 1;
            let illegal = inst
                .messages()
                .iter()
                .any(|m| m.status == ERROR && m.text.contains("Illegal call sequence"));
            // done-stop is StepComplete too.
            let fmi_state = if state == "done-stop" { "done" } else { state };
            let allowed_here = ok_states.iter().any(|s| s == fmi_state);
            if allowed_here && illegal {
                failures.push(format!(
                    "{func} in {state}: refused as an illegal call sequence"
                ));
            }
            if !allowed_here && (s != ERROR || !illegal) {
                failures.push(format!(
                    "{func} in {state}: returned {} without logging an illegal call sequence ({:?})",
                    status_name(s),
                    inst.messages()
                ));
            }
        }
        ran += 1;
        if let Some(s) = call_null(t, &func) {
            if s != ERROR {
                failures.push(format!("{func}(NULL): returned {}", status_name(s)));
            }
        }
    }
    call_null(t, "fmi2FreeInstance");
    for case in cases() {
        match run(t, &case) {
            Err(Skip(why)) => skipped.push(format!("{}: {why}", case.name)),
            Ok((outcome, msgs)) => {
                ran += 1;
                if outcome.describe() != case.returns {
                    failures.push(format!(
                        "{}: returned {}, documented {} ({msgs:?})",
                        case.name,
                        outcome.describe(),
                        case.returns
                    ));
                    continue;
                }
                if let Some(bad) = msgs.iter().find(|m| m.format != "%s") {
                    failures.push(format!(
                        "{}: logged with format {:?}",
                        case.name, bad.format
                    ));
                }
                if case.logs != "-" {
                    let want = match outcome {
                        Outcome::Status(s) => s,
                        _ => ERROR,
                    };
                    if !msgs
                        .iter()
                        .any(|m| m.status == want && m.text.contains(&case.logs))
                    {
                        failures.push(format!(
                            "{}: no {} message containing {:?} ({msgs:?})",
                            case.name,
                            status_name(want),
                            case.logs
                        ));
                    }
                } else if matches!(outcome, Outcome::Status(s) if s == ERROR)
                    && !msgs.iter().any(|m| m.status == ERROR)
                {
                    failures.push(format!("{}: fmi2Error without a message", case.name));
                }
            }
        }
    }
    assert!(
        failures.is_empty(),
        "{}: {} of {ran} misuse cases differ from tests/reliability/MISUSE.md:\n{}",
        t.identifier,
        failures.len(),
        failures.join("\n")
    );
    (ran, skipped)
}
