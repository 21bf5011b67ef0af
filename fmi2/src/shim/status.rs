//! Status inquiry (FMI 2.0 section 4.2.3): fmi2LastSuccessfulTime and fmi2Terminated are
//! provided; every other kind is fmi2Discard.

use super::non_null;
use crate::guard::{call, CallResult, Fail};
use crate::mode::allowed;
use crate::status::Status;
use crate::{sys, Model};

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
    Err(Fail {
        status: Status::Discard,
        message: format!(
            "status kind {} is not provided (fmi2DoStep never returns fmi2Pending; provided: fmi2GetRealStatus(fmi2LastSuccessfulTime), fmi2GetBooleanStatus(fmi2Terminated))",
            kind_name(kind)
        ),
        to_error_state: false,
    })
}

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
        // SAFETY: `value` is non-NULL (checked) and writable (module docs).
        unsafe { *value = s.clock.last_successful_time };
        Ok(Status::Ok)
    })
}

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
        // SAFETY: `value` is non-NULL (checked) and writable (module docs).
        unsafe { *value = s.clock.terminated as sys::fmi2Boolean };
        Ok(Status::Ok)
    })
}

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
