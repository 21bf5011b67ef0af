//! The one place where statuses combine (worst wins) and become `fmi2Status`.

use crate::sys;

/// FMI 2.0 status, ordered from best to worst so that `max` combines them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Status {
    Ok,
    Warning,
    Discard,
    Error,
    Fatal,
}

impl Status {
    /// Worst of two statuses.
    pub fn worst(self, other: Status) -> Status {
        self.max(other)
    }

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
    fn worst_wins() {
        assert_eq!(Status::Ok.worst(Status::Warning), Status::Warning);
        assert_eq!(Status::Error.worst(Status::Discard), Status::Error);
        assert_eq!(Status::Fatal.worst(Status::Ok), Status::Fatal);
        assert_eq!(Status::Discard.to_fmi2(), sys::fmi2Status_fmi2Discard);
    }
}
