//! One call of the "Arguments" table: the valid default arguments of the function, overridden by
//! the case's, then one function per FMI function family makes the call.

use super::{class_vr, list, parse_f64, status_kind, ty_of, Outcome, Skip, H};
use crate::api::OK;
use crate::inst::Inst;
use crate::state_bytes::{reseal, with_other_guid};
use crate::target::{Target, Ty};
use fmi2_export::sys::*;
use std::collections::HashMap;
use std::ffi::{c_char, CString};
use std::ptr;

/// The case's arguments, and the valid defaults for the rest.
struct Args<'a> {
    a: &'a HashMap<String, String>,
    /// Value references: the classes given, else a valid default for the function's type.
    vrs: Vec<u32>,
    nvr: usize,
    /// `value=[...]` as written.
    values: Vec<String>,
    reals: Vec<f64>,
    ints: Vec<i32>,
    /// `value=NULL`.
    null_value: bool,
    time: f64,
}

impl<'a> Args<'a> {
    fn new(
        t: &Target,
        inst: &Inst,
        func: &str,
        a: &'a HashMap<String, String>,
    ) -> Result<Self, Skip> {
        let ty = ty_of(func);
        let get = |k: &str| a.get(k).map(String::as_str);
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
                let class = if ty == Ty::Real { default } else { "TUNABLE" };
                class_vr(t, class, ty).map(|v| vec![v]).unwrap_or_default()
            }
        };
        let nvr: usize = get("nvr").map_or(vrs.len(), |n| n.parse().unwrap());
        let n = nvr.max(1);
        let values: Vec<String> = get("value")
            .filter(|v| *v != "NULL")
            .map(list)
            .unwrap_or_default();
        let reals = if values.is_empty() || ty != Ty::Real {
            vec![0.0; n]
        } else {
            values
                .iter()
                .map(|v| parse_f64(v, inst.time.get()))
                .collect()
        };
        let ints = if values.is_empty() {
            vec![0; n]
        } else {
            values.iter().map(|v| v.parse().unwrap_or(1)).collect()
        };
        Ok(Args {
            a,
            vrs,
            nvr,
            values,
            reals,
            ints,
            null_value: get("value") == Some("NULL"),
            time: inst.time.get(),
        })
    }

    fn get(&self, k: &str) -> Option<&str> {
        self.a.get(k).map(String::as_str)
    }
    fn is_null(&self, k: &str) -> bool {
        self.get(k) == Some("NULL")
    }
    fn vr_ptr(&self) -> *const u32 {
        if self.is_null("vr") {
            ptr::null()
        } else {
            self.vrs.as_ptr()
        }
    }
    fn n(&self) -> usize {
        self.nvr.max(1)
    }
    fn flag(&self, k: &str, d: i32) -> i32 {
        self.get(k).map_or(d, |v| v.parse().unwrap())
    }
    fn num(&self, k: &str, d: f64) -> f64 {
        self.get(k).map_or(d, |v| parse_f64(v, self.time))
    }
    fn kind(&self, d: &str) -> fmi2StatusKind {
        status_kind(self.get("kind").unwrap_or(d))
    }
    /// `p` unless `value=NULL`.
    fn out<T>(&self, p: *mut T) -> *mut T {
        if self.null_value {
            ptr::null_mut()
        } else {
            p
        }
    }
    fn input<T>(&self, p: *const T) -> *const T {
        if self.null_value {
            ptr::null()
        } else {
            p
        }
    }
}

/// FMU states for the state cases: one valid, one freed, a pointer the FMU never handed out,
/// and the valid one's bytes.
struct States {
    valid: fmi2FMUstate,
    freed: fmi2FMUstate,
    foreign_cell: Box<[u64; 64]>,
    valid_bytes: Vec<u8>,
}

impl States {
    fn new(inst: &Inst) -> States {
        let valid = inst.get_state();
        let freed = inst.get_state();
        assert_eq!(inst.free_state(freed), OK);
        let valid_bytes = inst.serialize(valid);
        States {
            valid,
            freed,
            foreign_cell: Box::new([0u64; 64]),
            valid_bytes,
        }
    }

    fn pick(&mut self, which: Option<&str>) -> fmi2FMUstate {
        match which {
            Some("NULL") => ptr::null_mut(),
            Some("FOREIGN") => self.foreign_cell.as_mut_ptr().cast(),
            Some("FREED") => self.freed,
            _ => self.valid,
        }
    }
}

/// Makes one call of `func` on `inst` with the valid default arguments, overridden by `a`.
pub fn call(
    t: &Target,
    inst: &Inst,
    func: &str,
    a: &HashMap<String, String>,
) -> Result<Outcome, Skip> {
    let args = Args::new(t, inst, func, a)?;
    let mut states = States::new(inst);
    inst.clear();
    // SAFETY: every pointer passed is NULL where the case says so, else valid for its length.
    let s = unsafe {
        if let Some(s) = lifecycle(inst, func, &args) {
            s
        } else if let Some(s) = variables(inst, func, &args) {
            s
        } else if let Some(s) = fmu_state(inst, func, &args, &mut states)? {
            s
        } else if let Some(s) = step_and_unsupported(t, inst, func, &args) {
            s
        } else if let Some(s) = status(inst, func, &args) {
            s
        } else {
            panic!("unknown function {func}")
        }
    };
    let msgs = inst.messages();
    // Fails (and logs) when the case itself freed `valid`; the case's messages are restored.
    let _ = inst.free_state(states.valid);
    inst.clear();
    inst.sink.messages.lock().unwrap().extend(msgs);
    Ok(Outcome::Status(s))
}

/// fmi2SetDebugLogging, fmi2SetupExperiment, the initialization mode, fmi2Terminate, fmi2Reset.
unsafe fn lifecycle(inst: &Inst, func: &str, a: &Args) -> Option<fmi2Status> {
    let (api, c) = (&inst.api, inst.c);
    // SAFETY (all calls): the arguments are as `call` says.
    Some(unsafe {
        match func {
            "fmi2SetDebugLogging" => {
                let cats: Vec<CString> = a
                    .get("categories")
                    .filter(|v| *v != "NULL")
                    .map(list)
                    .unwrap_or_default()
                    .iter()
                    .map(|s| CString::new(s.as_str()).unwrap())
                    .collect();
                let ptrs: Vec<*const c_char> = cats.iter().map(|s| s.as_ptr()).collect();
                let p = if a.is_null("categories") || ptrs.is_empty() {
                    ptr::null()
                } else {
                    ptrs.as_ptr()
                };
                (api.set_debug_logging.unwrap())(c, a.flag("on", 1), a.flag("n", 0) as usize, p)
            }
            "fmi2SetupExperiment" => (api.setup_experiment.unwrap())(
                c,
                a.flag("toleranceDefined", 0),
                a.num("tolerance", 0.0),
                a.num("start", 0.0),
                a.flag("stopDefined", 0),
                a.num("stop", 0.0),
            ),
            "fmi2EnterInitializationMode" => (api.enter_initialization_mode.unwrap())(c),
            "fmi2ExitInitializationMode" => (api.exit_initialization_mode.unwrap())(c),
            "fmi2Terminate" => (api.terminate.unwrap())(c),
            "fmi2Reset" => (api.reset.unwrap())(c),
            _ => return None,
        }
    })
}

/// fmi2Get/fmi2Set of the four base types.
unsafe fn variables(inst: &Inst, func: &str, a: &Args) -> Option<fmi2Status> {
    let (api, c) = (&inst.api, inst.c);
    let (vr, nvr, n) = (a.vr_ptr(), a.nvr, a.n());
    let mut out_r = vec![0.0f64; n];
    let mut out_i = vec![0i32; n];
    let mut out_s: Vec<*const c_char> = vec![ptr::null(); n];
    let strings: Vec<CString> = a
        .values
        .iter()
        .map(|v| CString::new(v.as_str()).unwrap())
        .collect();
    let string_ptrs: Vec<*const c_char> = if strings.is_empty() {
        vec![ptr::null(); n]
    } else {
        strings.iter().map(|s| s.as_ptr()).collect()
    };
    // SAFETY (all calls): the arrays hold n >= nvr elements unless NULL by the case.
    Some(unsafe {
        match func {
            "fmi2GetReal" => (api.get_real.unwrap())(c, vr, nvr, a.out(out_r.as_mut_ptr())),
            "fmi2GetInteger" => (api.get_integer.unwrap())(c, vr, nvr, a.out(out_i.as_mut_ptr())),
            "fmi2GetBoolean" => (api.get_boolean.unwrap())(c, vr, nvr, a.out(out_i.as_mut_ptr())),
            "fmi2GetString" => (api.get_string.unwrap())(c, vr, nvr, a.out(out_s.as_mut_ptr())),
            "fmi2SetReal" => (api.set_real.unwrap())(c, vr, nvr, a.input(a.reals.as_ptr())),
            "fmi2SetInteger" => {
                // Default: the variable's own start value (valid in every settable state).
                let ints = if a.values.is_empty() && !a.vrs.is_empty() {
                    let mut cur = vec![0i32; a.vrs.len()];
                    let _ = (api.get_integer.unwrap())(
                        c,
                        a.vrs.as_ptr(),
                        a.vrs.len(),
                        cur.as_mut_ptr(),
                    );
                    inst.clear();
                    if cur.iter().all(|&x| x == 0) {
                        a.ints.clone()
                    } else {
                        cur
                    }
                } else {
                    a.ints.clone()
                };
                (api.set_integer.unwrap())(c, vr, nvr, a.input(ints.as_ptr()))
            }
            "fmi2SetBoolean" => (api.set_boolean.unwrap())(c, vr, nvr, a.input(a.ints.as_ptr())),
            "fmi2SetString" => (api.set_string.unwrap())(c, vr, nvr, a.input(string_ptrs.as_ptr())),
            _ => return None,
        }
    })
}

/// The serialized bytes a case names (`bytes=...`), made from the valid state's.
fn state_bytes(a: &Args, valid: &[u8]) -> Result<Vec<u8>, Skip> {
    let mut b = valid.to_vec();
    match a.get("bytes") {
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
        Some("OTHER_FMU") => return Err(Skip("needs the other FMU in the process".into())),
        Some("EMPTY") => b.clear(),
        _ => {}
    }
    Ok(b)
}

/// fmi2GetFMUstate and the other five FMU-state functions.
unsafe fn fmu_state(
    inst: &Inst,
    func: &str,
    a: &Args,
    states: &mut States,
) -> Result<Option<fmi2Status>, Skip> {
    let (api, c) = (&inst.api, inst.c);
    let state = states.pick(a.get("state"));
    // A pointer to `cell`, or NULL when the case says `state=NULL`.
    let out = |cell: &mut fmi2FMUstate| -> *mut fmi2FMUstate {
        if a.is_null("state") {
            ptr::null_mut()
        } else {
            cell
        }
    };
    // SAFETY (all calls): the pointers are valid unless NULL or FOREIGN by the case.
    let s = unsafe {
        match func {
            "fmi2GetFMUstate" => {
                let mut st: fmi2FMUstate = ptr::null_mut();
                let r = (api.get_fmu_state.unwrap())(c, out(&mut st));
                if !st.is_null() {
                    inst.free_state(st);
                }
                r
            }
            "fmi2SetFMUstate" => (api.set_fmu_state.unwrap())(c, state),
            "fmi2FreeFMUstate" => {
                let mut st = state;
                (api.free_fmu_state.unwrap())(c, out(&mut st))
            }
            "fmi2SerializedFMUstateSize" => {
                let mut size = 0usize;
                let p = if a.is_null("size") {
                    ptr::null_mut()
                } else {
                    &mut size as *mut _
                };
                (api.serialized_fmu_state_size.unwrap())(c, state, p)
            }
            "fmi2SerializeFMUstate" => {
                let n = states.valid_bytes.len();
                let mut buf = vec![0u8; n + 1];
                let size = if a.get("size") == Some("SIZE-1") {
                    n - 1
                } else {
                    n
                };
                let p = if a.is_null("bytes") {
                    ptr::null_mut()
                } else {
                    buf.as_mut_ptr().cast()
                };
                (api.serialize_fmu_state.unwrap())(c, state, p, size)
            }
            "fmi2DeSerializeFMUstate" => {
                let b = state_bytes(a, &states.valid_bytes)?;
                let mut st: fmi2FMUstate = ptr::null_mut();
                let bp = if a.is_null("bytes") {
                    ptr::null()
                } else {
                    b.as_ptr().cast()
                };
                let r = (api.deserialize_fmu_state.unwrap())(c, bp, b.len(), out(&mut st));
                if !st.is_null() {
                    inst.free_state(st);
                }
                r
            }
            _ => return Ok(None),
        }
    };
    Ok(Some(s))
}

/// fmi2DoStep, fmi2CancelStep and the three unsupported derivative functions.
unsafe fn step_and_unsupported(
    t: &Target,
    inst: &Inst,
    func: &str,
    a: &Args,
) -> Option<fmi2Status> {
    let (api, c) = (&inst.api, inst.c);
    // SAFETY (all calls): one-element arrays, valid out-pointers.
    Some(unsafe {
        match func {
            "fmi2DoStep" => (api.do_step.unwrap())(c, a.num("t", a.time), a.num("h", H), 1),
            "fmi2CancelStep" => (api.cancel_step.unwrap())(c),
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
            _ => return None,
        }
    })
}

/// The five status inquiries.
unsafe fn status(inst: &Inst, func: &str, a: &Args) -> Option<fmi2Status> {
    let (api, c) = (&inst.api, inst.c);
    let (mut st, mut r, mut i, mut s): (fmi2Status, f64, i32, fmi2String) =
        (0, 0.0, 0, ptr::null());
    // SAFETY (all calls): valid out-pointers unless NULL by the case.
    Some(unsafe {
        match func {
            "fmi2GetStatus" => (api.get_status.unwrap())(c, a.kind("DoStepStatus"), a.out(&mut st)),
            "fmi2GetRealStatus" => {
                (api.get_real_status.unwrap())(c, a.kind("LastSuccessfulTime"), a.out(&mut r))
            }
            "fmi2GetIntegerStatus" => {
                (api.get_integer_status.unwrap())(c, a.kind("DoStepStatus"), a.out(&mut i))
            }
            "fmi2GetBooleanStatus" => {
                (api.get_boolean_status.unwrap())(c, a.kind("Terminated"), a.out(&mut i))
            }
            "fmi2GetStringStatus" => {
                (api.get_string_status.unwrap())(c, a.kind("PendingStatus"), a.out(&mut s))
            }
            _ => return None,
        }
    })
}
