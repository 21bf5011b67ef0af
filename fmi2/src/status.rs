//! The FMI 2.0 status of a call, and its log category.

use crate::sys;

/// FMI 2.0 status, ordered from best to worst.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Status {
    /// fmi2OK
    Ok,
    /// fmi2Warning
    Warning,
    /// fmi2Discard
    Discard,
    /// fmi2Error
    Error,
    /// fmi2Fatal
    Fatal,
}

impl Status {
    /// The `fmi2Status` value.
    pub fn to_fmi2(self) -> sys::fmi2Status {
        match self {
            Status::Ok => sys::fmi2Status_fmi2OK,
            Status::Warning => sys::fmi2Status_fmi2Warning,
            Status::Discard => sys::fmi2Status_fmi2Discard,
            Status::Error => sys::fmi2Status_fmi2Error,
            Status::Fatal => sys::fmi2Status_fmi2Fatal,
        }
    }

    /// The standard log category of messages with this status.
    pub(crate) fn category(self) -> &'static str {
        match self {
            Status::Ok => "logEvents",
            Status::Warning => "logStatusWarning",
            Status::Discard => "logStatusDiscard",
            Status::Error => "logStatusError",
            Status::Fatal => "logStatusFatal",
        }
    }
}

impl From<Status> for sys::fmi2Status {
    fn from(s: Status) -> Self {
        s.to_fmi2()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn statuses_map_to_fmi2_and_order_best_to_worst() {
        assert_eq!(Status::Discard.to_fmi2(), sys::fmi2Status_fmi2Discard);
        assert_eq!(Status::Fatal.to_fmi2(), sys::fmi2Status_fmi2Fatal);
        assert!(Status::Ok < Status::Warning && Status::Error < Status::Fatal);
    }
}
