//! The wrapper every FMI call goes through ([`call`]).

use crate::fail::{panic_text, CallResult};
use crate::host::Host;
use crate::instance::InstanceState;
use crate::mode::Mode;
use crate::registry::{Entry, Instance};
use crate::status::Status;
use crate::{sys, Model};
use std::panic::{catch_unwind, AssertUnwindSafe};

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
        let mut owned = match Instance::<M>::enter(c) {
            Some(Entry::Owner(o)) => o,
            Some(Entry::Busy(guest)) => {
                guest.host().log(
                    Status::Error,
                    &format!("{func}: called while another call on this instance is running"),
                );
                return Status::Error;
            }
            None => return Status::Error, // no instance, so no logger to tell
        };
        let (host, state) = owned.parts();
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
