//! The generic body of each FMI 2.0 function; `export_fmi2!` defines the C symbols as one-line
//! calls into these. All are `unsafe`: they trust the host's pointers as far as FMI requires
//! (non-null arrays of the stated length) and check everything else.

use crate::fmustate::Snapshot;
use crate::host::{call_logger, Host};
use crate::instance::{bad, call, model_failed, panic_text, CallResult, Inner, Instance, VarMeta};
use crate::mode::{allowed, Mode};
use crate::status::Status;
use crate::values::Values;
use crate::{sys, Model, StepOutcome};
use std::ffi::{c_char, CStr};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::ptr;

fn non_null<T>(p: *const T, what: &str) -> Result<(), crate::instance::Fail> {
    if p.is_null() {
        Err(bad(format!("argument {what} is NULL")))
    } else {
        Ok(())
    }
}

pub fn get_types_platform() -> *const c_char {
    sys::fmi2TypesPlatform.as_ptr().cast()
}

pub fn get_version() -> *const c_char {
    sys::fmi2Version.as_ptr().cast()
}

/// # Safety
/// See the module docs.
pub unsafe fn set_debug_logging<M: Model>(
    c: sys::fmi2Component,
    on: sys::fmi2Boolean,
    n: usize,
    cats: *const sys::fmi2String,
) -> sys::fmi2Status {
    call::<M>(
        c,
        "fmi2SetDebugLogging",
        allowed::SET_DEBUG_LOGGING,
        |host, _| {
            host.set_debug_logging(on != 0, n, cats).map_err(bad)?;
            Ok(Status::Ok)
        },
    )
}

/// # Safety
/// See the module docs.
pub unsafe fn instantiate<M: Model>(
    name: sys::fmi2String,
    kind: sys::fmi2Type,
    guid: sys::fmi2String,
    resources: sys::fmi2String,
    functions: *const sys::fmi2CallbackFunctions,
    _visible: sys::fmi2Boolean,
    logging_on: sys::fmi2Boolean,
) -> sys::fmi2Component {
    catch_unwind(AssertUnwindSafe(|| {
        instantiate_checked::<M>(name, kind, guid, resources, functions, logging_on)
    }))
    .unwrap_or(ptr::null_mut())
}

unsafe fn instantiate_checked<M: Model>(
    name: sys::fmi2String,
    kind: sys::fmi2Type,
    guid: sys::fmi2String,
    resources: sys::fmi2String,
    functions: *const sys::fmi2CallbackFunctions,
    logging_on: sys::fmi2Boolean,
) -> sys::fmi2Component {
    // Without callbacks there is nobody to tell why.
    let Some(functions) = functions.as_ref() else {
        return ptr::null_mut();
    };
    let Some(logger) = functions.logger else {
        return ptr::null_mut();
    };
    let env = functions.componentEnvironment;
    let fail = |who: *const c_char, message: String| {
        call_logger(
            logger,
            env,
            who,
            Status::Error,
            &format!("fmi2Instantiate: {message}"),
        );
        ptr::null_mut()
    };
    if name.is_null() || *name == 0 {
        return fail(c"?".as_ptr(), "instanceName is NULL or empty".into());
    }
    let instance_name = CStr::from_ptr(name).to_owned();
    if kind != sys::fmi2Type_fmi2CoSimulation {
        return fail(
            name,
            format!("fmuType {kind} is not supported: this FMU is co-simulation only"),
        );
    }
    if guid.is_null() {
        return fail(name, "fmuGUID is NULL".into());
    }
    let given_guid = CStr::from_ptr(guid).to_string_lossy().into_owned();
    let location = if resources.is_null() {
        None
    } else {
        match CStr::from_ptr(resources).to_str() {
            Ok(s) => Some(s),
            Err(_) => return fail(name, "fmuResourceLocation is not UTF-8".into()),
        }
    };
    let path = match crate::uri::resource_path(location) {
        Ok(p) => p,
        Err(e) => return fail(name, e),
    };
    let model = match catch_unwind(AssertUnwindSafe(|| M::instantiate(path.as_deref()))) {
        Ok(Ok(m)) => m,
        Ok(Err(e)) => return fail(name, format!("the model could not be built: {e}")),
        Err(p) => {
            return fail(
                name,
                format!(
                    "internal panic while building the model: {}",
                    panic_text(&*p)
                ),
            )
        }
    };
    if model.guid() != given_guid {
        if path.is_none() {
            // Without a resource location the model is the binary's built-in default, which is
            // not the FMU whose modelDescription.xml the host read when the GUIDs differ.
            return fail(
                name,
                format!(
                    "wrong GUID {given_guid}: fmuResourceLocation is {}, so the binary built its built-in default model (GUID {}); an FMU that reads its model and design from its resources folder needs the URI of the unpacked FMU's resources folder",
                    if resources.is_null() { "NULL" } else { "empty" },
                    model.guid()
                ),
            );
        }
        return fail(name, format!("wrong GUID {given_guid}: this FMU has {} (modelDescription.xml and binary differ?)", model.guid()));
    }
    if let Err(e) = model_description::validate_variables(model.variables()) {
        return fail(name, format!("the model's variable table is invalid: {e}"));
    }
    let host = Host::new(instance_name, env, logger, logging_on != 0);
    host.log(
        Status::Ok,
        &format!("fmi2Instantiate: instantiated, GUID {given_guid}"),
    );
    Instance::new_raw(host, Inner::new(model))
}

/// # Safety
/// `c` must be null or a live component of this FMU; it is invalid afterwards.
pub unsafe fn free_instance<M: Model>(c: sys::fmi2Component) {
    let _ = catch_unwind(AssertUnwindSafe(|| Instance::<M>::free(c)));
}

/// # Safety
/// See the module docs.
pub unsafe fn setup_experiment<M: Model>(
    c: sys::fmi2Component,
    tol_defined: sys::fmi2Boolean,
    tol: f64,
    start: f64,
    stop_defined: sys::fmi2Boolean,
    stop: f64,
) -> sys::fmi2Status {
    call::<M>(
        c,
        "fmi2SetupExperiment",
        allowed::SETUP_EXPERIMENT,
        |_, s| {
            if !start.is_finite() {
                return Err(bad(format!("startTime {start} is not finite")));
            }
            if stop_defined != 0 && !(stop.is_finite() && stop >= start) {
                return Err(bad(format!(
                    "stopTime {stop} must be finite and >= startTime {start}"
                )));
            }
            if tol_defined != 0 && !(tol.is_finite() && tol > 0.0) {
                return Err(bad(format!("tolerance {tol} must be finite and > 0")));
            }
            s.start_time = start;
            s.time = start;
            s.last_successful_time = start;
            s.stop_time = (stop_defined != 0).then_some(stop);
            s.tolerance = (tol_defined != 0).then_some(tol);
            Ok(Status::Ok)
        },
    )
}

/// # Safety
/// See the module docs.
pub unsafe fn enter_initialization_mode<M: Model>(c: sys::fmi2Component) -> sys::fmi2Status {
    call::<M>(
        c,
        "fmi2EnterInitializationMode",
        allowed::ENTER_INITIALIZATION_MODE,
        |_, s| {
            s.mode = Mode::InitializationMode;
            s.dirty = true;
            Ok(Status::Ok)
        },
    )
}

/// # Safety
/// See the module docs.
pub unsafe fn exit_initialization_mode<M: Model>(c: sys::fmi2Component) -> sys::fmi2Status {
    call::<M>(
        c,
        "fmi2ExitInitializationMode",
        allowed::EXIT_INITIALIZATION_MODE,
        |host, s| {
            if s.dirty || s.params_dirty {
                s.refresh()?;
            }
            s.mode = Mode::StepComplete;
            host.log(
                Status::Ok,
                &format!("fmi2ExitInitializationMode: initialized at t = {}", s.time),
            );
            Ok(Status::Ok)
        },
    )
}

/// # Safety
/// See the module docs.
pub unsafe fn terminate<M: Model>(c: sys::fmi2Component) -> sys::fmi2Status {
    call::<M>(c, "fmi2Terminate", allowed::TERMINATE, |host, s| {
        s.mode = Mode::Terminated;
        host.log(
            Status::Ok,
            &format!("fmi2Terminate: terminated at t = {}", s.time),
        );
        Ok(Status::Ok)
    })
}

/// # Safety
/// See the module docs.
pub unsafe fn reset<M: Model>(c: sys::fmi2Component) -> sys::fmi2Status {
    call::<M>(c, "fmi2Reset", allowed::RESET, |host, s| {
        s.reset()?;
        host.log(Status::Ok, "fmi2Reset: start values restored");
        Ok(Status::Ok)
    })
}

/// Per-base-type access to the value arrays and variable metadata.
trait Access {
    type T: Copy;
    const KIND: &'static str;
    fn slot(v: &Values, vr: u32) -> Option<usize>;
    fn array(v: &Values) -> &[Self::T];
    fn metas<M>(s: &Inner<M>) -> &[VarMeta];
}

struct RealAccess;
struct IntegerAccess;
struct BooleanAccess;

impl Access for RealAccess {
    type T = f64;
    const KIND: &'static str = "Real";
    fn slot(v: &Values, vr: u32) -> Option<usize> {
        v.real_slot(vr)
    }
    fn array(v: &Values) -> &[f64] {
        v.real_values()
    }
    fn metas<M>(s: &Inner<M>) -> &[VarMeta] {
        &s.real_meta
    }
}

impl Access for IntegerAccess {
    type T = i32;
    const KIND: &'static str = "Integer";
    fn slot(v: &Values, vr: u32) -> Option<usize> {
        v.integer_slot(vr)
    }
    fn array(v: &Values) -> &[i32] {
        v.integer_values()
    }
    fn metas<M>(s: &Inner<M>) -> &[VarMeta] {
        &s.integer_meta
    }
}

impl Access for BooleanAccess {
    type T = bool;
    const KIND: &'static str = "Boolean";
    fn slot(v: &Values, vr: u32) -> Option<usize> {
        v.boolean_slot(vr)
    }
    fn array(v: &Values) -> &[bool] {
        v.boolean_values()
    }
    fn metas<M>(s: &Inner<M>) -> &[VarMeta] {
        &s.boolean_meta
    }
}

/// Copies the values of `vr[..nvr]` out, after checking every reference (all or nothing).
unsafe fn get_values<M: Model, A: Access, U>(
    s: &mut Inner<M>,
    vr: *const sys::fmi2ValueReference,
    nvr: usize,
    out: *mut U,
    convert: fn(A::T) -> U,
) -> CallResult {
    if nvr == 0 {
        return Ok(Status::Ok);
    }
    non_null(vr, "vr[]")?;
    non_null(out, "value[]")?;
    let vrs = std::slice::from_raw_parts(vr, nvr);
    if let Some(&r) = vrs.iter().find(|&&r| A::slot(&s.values, r).is_none()) {
        return Err(bad(format!(
            "no {} variable has value reference {r}",
            A::KIND
        )));
    }
    if s.dirty && matches!(s.mode, Mode::InitializationMode | Mode::StepComplete) {
        s.refresh()?;
    }
    let a = A::array(&s.values);
    for (i, &r) in vrs.iter().enumerate() {
        *out.add(i) = convert(a[A::slot(&s.values, r).unwrap()]);
    }
    Ok(Status::Ok)
}

/// # Safety
/// See the module docs.
pub unsafe fn get_real<M: Model>(
    c: sys::fmi2Component,
    vr: *const u32,
    nvr: usize,
    value: *mut f64,
) -> sys::fmi2Status {
    call::<M>(c, "fmi2GetReal", allowed::GET, |_, s| {
        get_values::<M, RealAccess, _>(s, vr, nvr, value, |x| x)
    })
}

/// # Safety
/// See the module docs.
pub unsafe fn get_integer<M: Model>(
    c: sys::fmi2Component,
    vr: *const u32,
    nvr: usize,
    value: *mut i32,
) -> sys::fmi2Status {
    call::<M>(c, "fmi2GetInteger", allowed::GET, |_, s| {
        get_values::<M, IntegerAccess, _>(s, vr, nvr, value, |x| x)
    })
}

/// # Safety
/// See the module docs.
pub unsafe fn get_boolean<M: Model>(
    c: sys::fmi2Component,
    vr: *const u32,
    nvr: usize,
    value: *mut i32,
) -> sys::fmi2Status {
    call::<M>(c, "fmi2GetBoolean", allowed::GET, |_, s| {
        get_values::<M, BooleanAccess, _>(s, vr, nvr, value, |b| b as sys::fmi2Boolean)
    })
}

/// There are no String variables: any value reference is unknown.
unsafe fn no_strings<T>(
    func_kind: &str,
    vr: *const u32,
    nvr: usize,
    value: *const T,
) -> CallResult {
    if nvr == 0 {
        return Ok(Status::Ok);
    }
    non_null(vr, "vr[]")?;
    non_null(value, "value[]")?;
    Err(bad(format!(
        "no String variable has value reference {} (this FMU {func_kind} no Strings)",
        *vr
    )))
}

/// # Safety
/// See the module docs.
pub unsafe fn get_string<M: Model>(
    c: sys::fmi2Component,
    vr: *const u32,
    nvr: usize,
    value: *mut sys::fmi2String,
) -> sys::fmi2Status {
    call::<M>(c, "fmi2GetString", allowed::GET, |_, _| {
        no_strings("has", vr, nvr, value)
    })
}

/// # Safety
/// See the module docs.
pub unsafe fn set_string<M: Model>(
    c: sys::fmi2Component,
    vr: *const u32,
    nvr: usize,
    value: *const sys::fmi2String,
) -> sys::fmi2Status {
    call::<M>(c, "fmi2SetString", allowed::SET, |_, _| {
        no_strings("has", vr, nvr, value)
    })
}

/// Checks every (vr, value) pair, then writes them all (all or nothing).
unsafe fn set_values<M: Model, A: Access, T: Copy + std::fmt::Display>(
    s: &mut Inner<M>,
    vr: *const u32,
    nvr: usize,
    value: *const T,
    check: impl Fn(&Inner<M>, usize, T) -> Result<(), String>,
    mut write: impl FnMut(&mut Values, usize, T),
) -> CallResult {
    if nvr == 0 {
        return Ok(Status::Ok);
    }
    non_null(vr, "vr[]")?;
    non_null(value, "value[]")?;
    let vrs = std::slice::from_raw_parts(vr, nvr);
    let xs = std::slice::from_raw_parts(value, nvr);
    let (kind, slot_of, metas) = (A::KIND, A::slot, A::metas(s));
    let mut any_parameter = false;
    for (&r, &x) in vrs.iter().zip(xs) {
        let slot = slot_of(&s.values, r)
            .ok_or_else(|| bad(format!("no {kind} variable has value reference {r}")))?;
        let m = &metas[slot];
        if m.settable & s.mode.bit() == 0 {
            return Err(bad(format!(
                "variable \"{}\" (vr {r}, {}) cannot be set in state {:?}",
                m.name, m.describe, s.mode
            )));
        }
        check(s, slot, x).map_err(|why| {
            bad(format!(
                "variable \"{}\" (vr {r}) = {x} rejected: {why}",
                m.name
            ))
        })?;
        any_parameter |= m.parameter;
    }
    for (&r, &x) in vrs.iter().zip(xs) {
        let slot = slot_of(&s.values, r).unwrap();
        write(&mut s.values, slot, x);
    }
    s.dirty = true;
    s.params_dirty |= any_parameter;
    Ok(Status::Ok)
}

/// # Safety
/// See the module docs.
pub unsafe fn set_real<M: Model>(
    c: sys::fmi2Component,
    vr: *const u32,
    nvr: usize,
    value: *const f64,
) -> sys::fmi2Status {
    call::<M>(c, "fmi2SetReal", allowed::SET, |_, s| {
        let check = |s: &Inner<M>, slot: usize, x: f64| {
            let (lo, hi) = s.real_range[slot];
            // No model here has a use for NaN or infinity; refusing them at the door keeps
            // them out of every integrator.
            if !x.is_finite() {
                Err(format!("{x} is not a finite number"))
            } else if x < lo || x > hi {
                Err(format!("outside [min, max] = [{lo}, {hi}]"))
            } else {
                Ok(())
            }
        };
        set_values::<M, RealAccess, _>(s, vr, nvr, value, check, |v, slot, x| {
            v.arrays_mut().0[slot] = x
        })
    })
}

/// # Safety
/// See the module docs.
pub unsafe fn set_integer<M: Model>(
    c: sys::fmi2Component,
    vr: *const u32,
    nvr: usize,
    value: *const i32,
) -> sys::fmi2Status {
    call::<M>(c, "fmi2SetInteger", allowed::SET, |_, s| {
        let check = |s: &Inner<M>, slot: usize, x: i32| {
            let (lo, hi) = s.integer_range[slot];
            if x < lo || x > hi {
                Err(format!("outside [min, max] = [{lo}, {hi}]"))
            } else {
                Ok(())
            }
        };
        set_values::<M, IntegerAccess, _>(s, vr, nvr, value, check, |v, slot, x| {
            v.arrays_mut().1[slot] = x
        })
    })
}

/// # Safety
/// See the module docs.
pub unsafe fn set_boolean<M: Model>(
    c: sys::fmi2Component,
    vr: *const u32,
    nvr: usize,
    value: *const i32,
) -> sys::fmi2Status {
    call::<M>(c, "fmi2SetBoolean", allowed::SET, |_, s| {
        // Any non-zero fmi2Boolean is true, as in C.
        set_values::<M, BooleanAccess, _>(
            s,
            vr,
            nvr,
            value,
            |_, _, _| Ok(()),
            |v, slot, x| v.arrays_mut().2[slot] = x != 0,
        )
    })
}

/// A state pointer this instance handed out and has not freed.
fn known_state<M>(s: &Inner<M>, p: sys::fmi2FMUstate) -> Result<&Snapshot, crate::instance::Fail> {
    if p.is_null() {
        return Err(bad("FMUstate is NULL"));
    }
    if !s.states.contains(&(p as usize)) {
        return Err(bad(format!(
            "FMUstate {p:?} is not a live FMU state of this instance"
        )));
    }
    // SAFETY: registered pointers come from Box<Snapshot>::into_raw and are not freed yet.
    Ok(unsafe { &*(p as *const Snapshot) })
}

/// Stores `snap` into `*state`: a new state for NULL, in place for one of ours.
unsafe fn store_state<M>(
    s: &mut Inner<M>,
    state: *mut sys::fmi2FMUstate,
    snap: Snapshot,
) -> CallResult {
    let p = *state;
    if p.is_null() {
        let b = Box::into_raw(Box::new(snap));
        s.states.insert(b as usize);
        *state = b.cast();
    } else {
        known_state(s, p).map_err(|_| {
            bad(format!(
                "*FMUstate {p:?} is neither NULL nor a live FMU state of this instance"
            ))
        })?;
        *(p as *mut Snapshot) = snap;
    }
    Ok(Status::Ok)
}

/// # Safety
/// See the module docs.
pub unsafe fn get_fmu_state<M: Model>(
    c: sys::fmi2Component,
    state: *mut sys::fmi2FMUstate,
) -> sys::fmi2Status {
    call::<M>(c, "fmi2GetFMUstate", allowed::FMU_STATE, |_, s| {
        non_null(state, "FMUstate")?;
        let snap = s.snapshot();
        store_state(s, state, snap)
    })
}

/// # Safety
/// See the module docs.
pub unsafe fn set_fmu_state<M: Model>(
    c: sys::fmi2Component,
    state: sys::fmi2FMUstate,
) -> sys::fmi2Status {
    call::<M>(c, "fmi2SetFMUstate", allowed::FMU_STATE, |_, s| {
        let snap = known_state(s, state)?.clone();
        s.check_snapshot(&snap)
            .map_err(|e| bad(format!("refused: {e}")))?;
        s.restore(&snap)?;
        Ok(Status::Ok)
    })
}

/// # Safety
/// See the module docs.
pub unsafe fn free_fmu_state<M: Model>(
    c: sys::fmi2Component,
    state: *mut sys::fmi2FMUstate,
) -> sys::fmi2Status {
    call::<M>(c, "fmi2FreeFMUstate", allowed::FMU_STATE, |_, s| {
        non_null(state, "FMUstate")?;
        let p = *state;
        if p.is_null() {
            return Ok(Status::Ok);
        }
        known_state(s, p)?;
        s.states.remove(&(p as usize));
        drop(Box::from_raw(p as *mut Snapshot));
        *state = ptr::null_mut();
        Ok(Status::Ok)
    })
}

/// # Safety
/// See the module docs.
pub unsafe fn serialized_fmu_state_size<M: Model>(
    c: sys::fmi2Component,
    state: sys::fmi2FMUstate,
    size: *mut usize,
) -> sys::fmi2Status {
    call::<M>(
        c,
        "fmi2SerializedFMUstateSize",
        allowed::FMU_STATE,
        |_, s| {
            non_null(size, "size")?;
            *size = known_state(s, state)?.serialize(&s.guid).len();
            Ok(Status::Ok)
        },
    )
}

/// # Safety
/// See the module docs.
pub unsafe fn serialize_fmu_state<M: Model>(
    c: sys::fmi2Component,
    state: sys::fmi2FMUstate,
    bytes: *mut sys::fmi2Byte,
    size: usize,
) -> sys::fmi2Status {
    call::<M>(c, "fmi2SerializeFMUstate", allowed::FMU_STATE, |_, s| {
        let b = known_state(s, state)?.serialize(&s.guid);
        non_null(bytes, "serializedState")?;
        if size != b.len() {
            return Err(bad(format!(
                "size {size}, but the state has {} bytes (see fmi2SerializedFMUstateSize)",
                b.len()
            )));
        }
        ptr::copy_nonoverlapping(b.as_ptr(), bytes.cast(), b.len());
        Ok(Status::Ok)
    })
}

/// # Safety
/// See the module docs.
pub unsafe fn deserialize_fmu_state<M: Model>(
    c: sys::fmi2Component,
    bytes: *const sys::fmi2Byte,
    size: usize,
    state: *mut sys::fmi2FMUstate,
) -> sys::fmi2Status {
    call::<M>(c, "fmi2DeSerializeFMUstate", allowed::FMU_STATE, |_, s| {
        non_null(state, "FMUstate")?;
        if size == 0 {
            return Err(bad("size is 0"));
        }
        non_null(bytes, "serializedState")?;
        let data = std::slice::from_raw_parts(bytes.cast::<u8>(), size);
        let snap = Snapshot::deserialize(data, &s.guid, s.counts())
            .map_err(|e| bad(format!("rejected: {e}")))?;
        s.check_snapshot(&snap)
            .map_err(|e| bad(format!("rejected: {e}")))?;
        if snap.mode.bit() & allowed::FMU_STATE == 0 {
            return Err(bad(format!(
                "rejected: the state is in state {:?}",
                snap.mode
            )));
        }
        store_state(s, state, snap)
    })
}

/// # Safety
/// See the module docs.
pub unsafe fn get_directional_derivative<M: Model>(
    c: sys::fmi2Component,
    _unknown: *const u32,
    _n_unknown: usize,
    _known: *const u32,
    _n_known: usize,
    _dv_known: *const f64,
    _dv_unknown: *mut f64,
) -> sys::fmi2Status {
    call::<M>(
        c,
        "fmi2GetDirectionalDerivative",
        allowed::GET_DIRECTIONAL_DERIVATIVE,
        |_, _| {
            Err(bad(
                "not supported (providesDirectionalDerivative=\"false\")",
            ))
        },
    )
}

/// # Safety
/// See the module docs.
pub unsafe fn set_real_input_derivatives<M: Model>(
    c: sys::fmi2Component,
    _vr: *const u32,
    _nvr: usize,
    _order: *const i32,
    _value: *const f64,
) -> sys::fmi2Status {
    call::<M>(
        c,
        "fmi2SetRealInputDerivatives",
        allowed::SET_REAL_INPUT_DERIVATIVES,
        |_, _| Err(bad("not supported (canInterpolateInputs=\"false\")")),
    )
}

/// # Safety
/// See the module docs.
pub unsafe fn get_real_output_derivatives<M: Model>(
    c: sys::fmi2Component,
    _vr: *const u32,
    _nvr: usize,
    _order: *const i32,
    _value: *mut f64,
) -> sys::fmi2Status {
    call::<M>(
        c,
        "fmi2GetRealOutputDerivatives",
        allowed::GET_REAL_OUTPUT_DERIVATIVES,
        |_, _| Err(bad("not supported (maxOutputDerivativeOrder=\"0\")")),
    )
}

/// # Safety
/// See the module docs.
pub unsafe fn do_step<M: Model>(
    c: sys::fmi2Component,
    t: f64,
    h: f64,
    _no_set_prior: sys::fmi2Boolean,
) -> sys::fmi2Status {
    call::<M>(c, "fmi2DoStep", allowed::DO_STEP, |host, s| {
        if !(h > 0.0 && h.is_finite()) {
            return Err(bad(format!(
                "communicationStepSize {h} must be finite and > 0"
            )));
        }
        // The master's time must be ours up to rounding of its own accumulation (written so
        // that a NaN time on either side is a mismatch).
        if !t.is_finite() || !((t - s.time).abs() <= 1e-9 * s.time.abs().max(1.0)) {
            return Err(bad(format!(
                "currentCommunicationPoint {t} is not the FMU's time {}",
                s.time
            )));
        }
        if !(t + h).is_finite() {
            return Err(bad(format!(
                "the step from {t:e} by {h:e} ends at {:e}, not a finite time",
                t + h
            )));
        }
        if let Some(stop) = s.stop_time {
            if t + h > stop + 1e-9 * stop.abs().max(1.0) {
                return Err(bad(format!(
                    "the step to {} passes the stop time {stop}",
                    t + h
                )));
            }
        }
        s.update_parameters()?;
        match s.model.do_step(&mut s.values, t, h).map_err(model_failed)? {
            StepOutcome::Discard { reason, terminate } => {
                s.mode = Mode::StepFailed;
                s.terminated = terminate;
                s.last_successful_time = t;
                host.log(
                    Status::Discard,
                    &format!("fmi2DoStep: step from {t} by {h} discarded: {reason}"),
                );
                Ok(Status::Discard)
            }
            outcome => {
                // t + h as the master gave them: no drift between FMU and master time.
                s.time = t + h;
                s.last_successful_time = s.time;
                s.model
                    .calculate_values(s.time, &mut s.values)
                    .map_err(model_failed)?;
                s.dirty = false;
                if let StepOutcome::Warning(w) = outcome {
                    host.log(Status::Warning, &format!("fmi2DoStep: {w}"));
                    return Ok(Status::Warning);
                }
                Ok(Status::Ok)
            }
        }
    })
}

/// # Safety
/// See the module docs.
pub unsafe fn cancel_step<M: Model>(c: sys::fmi2Component) -> sys::fmi2Status {
    // Allowed only in StepInProgress, which this synchronous FMU never enters.
    call::<M>(c, "fmi2CancelStep", allowed::CANCEL_STEP, |_, _| {
        Err(bad("no step is in progress"))
    })
}

fn kind_name(kind: sys::fmi2StatusKind) -> String {
    match kind {
        sys::fmi2StatusKind_fmi2DoStepStatus => "fmi2DoStepStatus".into(),
        sys::fmi2StatusKind_fmi2PendingStatus => "fmi2PendingStatus".into(),
        sys::fmi2StatusKind_fmi2LastSuccessfulTime => "fmi2LastSuccessfulTime".into(),
        sys::fmi2StatusKind_fmi2Terminated => "fmi2Terminated".into(),
        k => format!("{k} (unknown)"),
    }
}

/// FMI 2.0.4 (4.2.3): a status the slave cannot provide is fmi2Discard, no effect; the message
/// names the kind asked for (the call wrapper prefixes the function's name).
fn unsupported_kind(kind: sys::fmi2StatusKind) -> CallResult {
    Err(crate::instance::Fail {
        status: Status::Discard,
        message: format!(
            "status kind {} is not provided (fmi2DoStep never returns fmi2Pending; provided: fmi2GetRealStatus(fmi2LastSuccessfulTime), fmi2GetBooleanStatus(fmi2Terminated))",
            kind_name(kind)
        ),
        to_error_state: false,
    })
}

/// # Safety
/// See the module docs.
pub unsafe fn get_status<M: Model>(
    c: sys::fmi2Component,
    kind: sys::fmi2StatusKind,
    value: *mut sys::fmi2Status,
) -> sys::fmi2Status {
    call::<M>(c, "fmi2GetStatus", allowed::GET_STATUS, |_, _| {
        non_null(value, "value")?;
        unsupported_kind(kind)
    })
}

/// # Safety
/// See the module docs.
pub unsafe fn get_real_status<M: Model>(
    c: sys::fmi2Component,
    kind: sys::fmi2StatusKind,
    value: *mut f64,
) -> sys::fmi2Status {
    call::<M>(c, "fmi2GetRealStatus", allowed::GET_STATUS, |_, s| {
        non_null(value, "value")?;
        if kind != sys::fmi2StatusKind_fmi2LastSuccessfulTime {
            return unsupported_kind(kind);
        }
        *value = s.last_successful_time;
        Ok(Status::Ok)
    })
}

/// # Safety
/// See the module docs.
pub unsafe fn get_integer_status<M: Model>(
    c: sys::fmi2Component,
    kind: sys::fmi2StatusKind,
    value: *mut i32,
) -> sys::fmi2Status {
    call::<M>(c, "fmi2GetIntegerStatus", allowed::GET_STATUS, |_, _| {
        non_null(value, "value")?;
        unsupported_kind(kind)
    })
}

/// # Safety
/// See the module docs.
pub unsafe fn get_boolean_status<M: Model>(
    c: sys::fmi2Component,
    kind: sys::fmi2StatusKind,
    value: *mut i32,
) -> sys::fmi2Status {
    call::<M>(c, "fmi2GetBooleanStatus", allowed::GET_STATUS, |_, s| {
        non_null(value, "value")?;
        if kind != sys::fmi2StatusKind_fmi2Terminated {
            return unsupported_kind(kind);
        }
        *value = s.terminated as sys::fmi2Boolean;
        Ok(Status::Ok)
    })
}

/// # Safety
/// See the module docs.
pub unsafe fn get_string_status<M: Model>(
    c: sys::fmi2Component,
    kind: sys::fmi2StatusKind,
    value: *mut sys::fmi2String,
) -> sys::fmi2Status {
    call::<M>(c, "fmi2GetStringStatus", allowed::GET_STATUS, |_, _| {
        non_null(value, "value")?;
        unsupported_kind(kind)
    })
}
