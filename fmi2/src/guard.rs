//! The wrapper every FMI call goes through ([`call`]) and the failures it reports ([`Fail`]).

use crate::host::Host;
use crate::instance::{Instance, InstanceState};
use crate::mode::Mode;
use crate::status::Status;
use crate::{sys, Model, ModelError};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::TryLockError;

/// A failed call: logged by the wrapper with the function's name.
pub(crate) struct Fail {
    pub status: Status,
    pub message: String,
    /// The model failed: the instance enters the Error state. Argument and sequence errors
    /// leave the state unchanged (the call had no effect).
    pub to_error_state: bool,
}

pub(crate) type CallResult = Result<Status, Fail>;

/// A call with bad arguments: fmi2Error, no effect.
pub(crate) fn bad(message: impl Into<String>) -> Fail {
    Fail {
        status: Status::Error,
        message: message.into(),
        to_error_state: false,
    }
}

/// The model reported an error: fmi2Error and the Error state.
pub(crate) fn model_failed(e: ModelError) -> Fail {
    Fail {
        status: Status::Error,
        message: e.to_string(),
        to_error_state: true,
    }
}

/// The message of a caught panic.
pub(crate) fn panic_text(p: &(dyn std::any::Any + Send)) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "(no message)".into())
}

/// Runs `f` on the instance behind `c` if `c` is a live instance of `M` and its state is in
/// `allowed`; logs failures as "<func>: <message>"; a panic makes the instance Fatal. A call
/// while another call on the instance runs (from another thread, or from inside the logger) is
/// refused with fmi2Error, and the logger is never entered more than twice nested.
pub(crate) fn call<M: Model>(
    c: sys::fmi2Component,
    func: &'static str,
    allowed: u32,
    f: impl FnOnce(&Host, &mut InstanceState<M>) -> CallResult,
) -> sys::fmi2Status {
    let outcome = catch_unwind(AssertUnwindSafe(|| {
        let Some(inst) = Instance::<M>::lookup(c) else {
            return Status::Error; // no instance, so no logger to tell
        };
        let host = &inst.host;
        let mut guard = match inst.state.try_lock() {
            Ok(g) => g,
            Err(TryLockError::Poisoned(p)) => {
                let mut g = p.into_inner();
                g.mode = Mode::Fatal;
                g
            }
            Err(TryLockError::WouldBlock) => {
                host.log(
                    Status::Error,
                    &format!("{func}: called while another call on this instance is running"),
                );
                return Status::Error;
            }
        };
        let state = &mut *guard;
        if state.mode.bit() & allowed == 0 {
            let why = if state.mode == Mode::Fatal {
                " (an earlier call panicked; only fmi2FreeInstance is allowed)"
            } else {
                ""
            };
            host.log(
                Status::Error,
                &format!(
                    "{func}: Illegal call sequence: not allowed in state {:?}{why}",
                    state.mode
                ),
            );
            return Status::Error;
        }
        match catch_unwind(AssertUnwindSafe(|| f(host, &mut *state))) {
            Ok(Ok(status)) => status,
            Ok(Err(fail)) => {
                if fail.to_error_state {
                    state.mode = Mode::Error;
                }
                host.log(fail.status, &format!("{func}: {}", fail.message));
                fail.status
            }
            Err(p) => {
                state.mode = Mode::Fatal;
                host.log(
                    Status::Fatal,
                    &format!(
                        "{func}: internal panic: {}; the instance is unusable",
                        panic_text(&*p)
                    ),
                );
                Status::Fatal
            }
        }
    }));
    outcome.unwrap_or(Status::Fatal).to_fmi2()
}
