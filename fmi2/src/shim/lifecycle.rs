//! Creation, destruction and the initialization phase (FMI 2.0 sections 2.1.5, 2.1.6, 4.2.1).

use crate::fail::{bad, panic_text};
use crate::guard::call;
use crate::host::{call_logger, Host};
use crate::instance::InstanceState;
use crate::mode::{allowed, Mode};
use crate::registry::Instance;
use crate::status::Status;
use crate::{sys, Model};
use std::ffi::{c_char, CStr};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::ptr;

pub fn get_types_platform() -> *const c_char {
    sys::fmi2TypesPlatform.as_ptr().cast()
}

pub fn get_version() -> *const c_char {
    sys::fmi2Version.as_ptr().cast()
}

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
            // SAFETY: `cats` is NULL or holds n C strings (module docs).
            unsafe { host.set_debug_logging(on != 0, n, cats) }.map_err(bad)?;
            Ok(Status::Ok)
        },
    )
}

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
        // SAFETY: the pointers are as the module docs require.
        unsafe { instantiate_checked::<M>(name, kind, guid, resources, functions, logging_on) }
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
    // SAFETY: `functions` is NULL or points to the host's callbacks.
    let Some(functions) = (unsafe { functions.as_ref() }) else {
        return ptr::null_mut();
    };
    let Some(logger) = functions.logger else {
        return ptr::null_mut();
    };
    let env = functions.componentEnvironment;
    let fail = |who: *const c_char, message: String| {
        // SAFETY: `logger` is the host's non-NULL logger; `who` is NUL-terminated.
        unsafe {
            call_logger(
                logger,
                env,
                who,
                Status::Error,
                &format!("fmi2Instantiate: {message}"),
            )
        };
        ptr::null_mut()
    };
    // SAFETY (for the CStr reads below): non-NULL strings are NUL-terminated (module docs).
    if name.is_null() || unsafe { *name } == 0 {
        return fail(c"?".as_ptr(), "instanceName is NULL or empty".into());
    }
    let instance_name = unsafe { CStr::from_ptr(name) }.to_owned();
    if kind != sys::fmi2Type_fmi2CoSimulation {
        return fail(
            name,
            format!("fmuType {kind} is not supported: this FMU is co-simulation only"),
        );
    }
    if guid.is_null() {
        return fail(name, "fmuGUID is NULL".into());
    }
    let given_guid = unsafe { CStr::from_ptr(guid) }
        .to_string_lossy()
        .into_owned();
    let location = if resources.is_null() {
        None
    } else {
        match unsafe { CStr::from_ptr(resources) }.to_str() {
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
    Instance::register(host, InstanceState::new(model)).unwrap_or_else(|why| fail(name, why))
}

pub unsafe fn free_instance<M: Model>(c: sys::fmi2Component) {
    let _ = catch_unwind(AssertUnwindSafe(|| Instance::<M>::free(c)));
}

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
            s.clock.start_time = start;
            s.clock.time = start;
            s.clock.last_successful_time = start;
            s.clock.stop_time = (stop_defined != 0).then_some(stop);
            s.clock.tolerance = (tol_defined != 0).then_some(tol);
            Ok(Status::Ok)
        },
    )
}

pub unsafe fn enter_initialization_mode<M: Model>(c: sys::fmi2Component) -> sys::fmi2Status {
    call::<M>(
        c,
        "fmi2EnterInitializationMode",
        allowed::ENTER_INITIALIZATION_MODE,
        |_, s| {
            s.mode = Mode::InitializationMode;
            s.clock.dirty = true;
            Ok(Status::Ok)
        },
    )
}

pub unsafe fn exit_initialization_mode<M: Model>(c: sys::fmi2Component) -> sys::fmi2Status {
    call::<M>(
        c,
        "fmi2ExitInitializationMode",
        allowed::EXIT_INITIALIZATION_MODE,
        |host, s| {
            if s.clock.dirty || s.params_dirty {
                s.refresh()?;
            }
            s.mode = Mode::StepComplete;
            host.log(
                Status::Ok,
                &format!(
                    "fmi2ExitInitializationMode: initialized at t = {}",
                    s.clock.time
                ),
            );
            Ok(Status::Ok)
        },
    )
}

pub unsafe fn terminate<M: Model>(c: sys::fmi2Component) -> sys::fmi2Status {
    call::<M>(c, "fmi2Terminate", allowed::TERMINATE, |host, s| {
        s.mode = Mode::Terminated;
        host.log(
            Status::Ok,
            &format!("fmi2Terminate: terminated at t = {}", s.clock.time),
        );
        Ok(Status::Ok)
    })
}

pub unsafe fn reset<M: Model>(c: sys::fmi2Component) -> sys::fmi2Status {
    call::<M>(c, "fmi2Reset", allowed::RESET, |host, s| {
        s.reset()?;
        host.log(Status::Ok, "fmi2Reset: start values restored");
        Ok(Status::Ok)
    })
}
