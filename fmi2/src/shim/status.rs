//! Status inquiry (FMI 2.0 section 4.2.3): fmi2LastSuccessfulTime and fmi2Terminated are
//! provided; every other kind is fmi2Discard.

use super::non_null;
use crate::clock::Clock;
use crate::fail::{CallResult, Fail};
use crate::guard::call;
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

/// One status inquiry: `value` is checked, then `read` gives the value of `kind` if this
/// function provides it (else fmi2Discard, no effect).
unsafe fn inquire<M: Model, T>(
    c: sys::fmi2Component,
    name: &'static str,
    kind: sys::fmi2StatusKind,
    value: *mut T,
    read: impl Fn(sys::fmi2StatusKind, &Clock) -> Option<T>,
) -> sys::fmi2Status {
    call::<M>(c, name, allowed::GET_STATUS, |_, s| {
        non_null(value, "value")?;
        let Some(v) = read(kind, &s.clock) else {
            return unsupported_kind(kind);
        };
        // SAFETY: `value` is non-NULL (checked) and writable (module docs).
        unsafe { *value = v };
        Ok(Status::Ok)
    })
}

/// The five fmi2Get*Status functions, one line each: name, value type, what it provides.
macro_rules! status_functions {
    ($($f:ident, $name:literal, $t:ty, $read:expr;)*) => {$(
        pub unsafe fn $f<M: Model>(
            c: sys::fmi2Component,
            kind: sys::fmi2StatusKind,
            value: *mut $t,
        ) -> sys::fmi2Status {
            // SAFETY: the caller's pointer contract (shim/mod.rs), passed on.
            unsafe { inquire::<M, $t>(c, $name, kind, value, $read) }
        }
    )*};
}

status_functions! {
    get_status, "fmi2GetStatus", sys::fmi2Status, |_, _| None;
    get_real_status, "fmi2GetRealStatus", f64, |k, clock| {
        (k == sys::fmi2StatusKind_fmi2LastSuccessfulTime).then_some(clock.last_successful_time)
    };
    get_integer_status, "fmi2GetIntegerStatus", i32, |_, _| None;
    get_boolean_status, "fmi2GetBooleanStatus", i32, |k, clock| {
        (k == sys::fmi2StatusKind_fmi2Terminated).then_some(clock.terminated as sys::fmi2Boolean)
    };
    get_string_status, "fmi2GetStringStatus", sys::fmi2String, |_, _| None;
}
