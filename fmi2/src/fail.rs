//! The failures an FMI call reports ([`Fail`]), logged by [`crate::guard::call`].

use crate::status::Status;
use crate::ModelError;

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
