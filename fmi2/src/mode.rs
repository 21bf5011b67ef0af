//! The co-simulation state machine (FMI 2.0 spec 4.2.4) as bits, and each function's allowed set.

/// The states in their order (their `u8` in FMU state bytes), written once: the enum and
/// `Mode::ALL` come from this list.
macro_rules! modes {
    ($($(#[$doc:meta])* $m:ident,)*) => {
        /// One state of an instance; `bit()` is used against the `allowed` masks below.
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        pub enum Mode {
            $($(#[$doc])* $m,)*
        }

        impl Mode {
            const ALL: &'static [Mode] = &[$(Mode::$m),*];
        }
    };
}

modes! {
    Instantiated,
    InitializationMode,
    StepComplete,
    /// Never entered: fmi2DoStep is synchronous (never returns fmi2Pending).
    StepInProgress,
    StepFailed,
    /// Never entered, like StepInProgress.
    StepCanceled,
    Terminated,
    Error,
    /// After a panic inside the FMU: only fmi2FreeInstance is accepted.
    Fatal,
}

impl Mode {
    pub const fn bit(self) -> u32 {
        1 << self as u32
    }

    pub(crate) fn to_u8(self) -> u8 {
        self as u8
    }

    pub(crate) fn from_u8(b: u8) -> Option<Mode> {
        Mode::ALL.get(b as usize).copied()
    }
}

pub(crate) mod allowed {
    use super::Mode::*;

    const INST: u32 = Instantiated.bit();
    const INIT: u32 = InitializationMode.bit();
    const DONE: u32 = StepComplete.bit();
    const BUSY: u32 = StepInProgress.bit();
    const FAIL: u32 = StepFailed.bit();
    const CANC: u32 = StepCanceled.bit();
    const TERM: u32 = Terminated.bit();
    const ERR: u32 = Error.bit();

    pub const SET_DEBUG_LOGGING: u32 = INST | INIT | DONE | BUSY | FAIL | CANC | TERM | ERR;
    pub const SETUP_EXPERIMENT: u32 = INST;
    pub const ENTER_INITIALIZATION_MODE: u32 = INST;
    pub const EXIT_INITIALIZATION_MODE: u32 = INIT;
    pub const TERMINATE: u32 = DONE | FAIL;
    pub const RESET: u32 = INST | INIT | DONE | FAIL | CANC | TERM | ERR;
    pub const GET: u32 = INIT | DONE | FAIL | CANC | TERM | ERR;
    /// Which variables may be set in which of these states is checked per variable.
    pub const SET: u32 = INST | INIT | DONE;
    pub const FMU_STATE: u32 = RESET;
    pub const GET_DIRECTIONAL_DERIVATIVE: u32 = GET;
    pub const SET_REAL_INPUT_DERIVATIVES: u32 = INST | INIT | DONE;
    pub const GET_REAL_OUTPUT_DERIVATIVES: u32 = DONE | FAIL | CANC | TERM | ERR;
    pub const DO_STEP: u32 = DONE;
    pub const CANCEL_STEP: u32 = BUSY;
    pub const GET_STATUS: u32 = DONE | BUSY | FAIL | TERM;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn modes_round_trip_through_bytes_and_fatal_allows_nothing() {
        for b in 0..9u8 {
            assert_eq!(Mode::from_u8(b).unwrap().to_u8(), b);
        }
        assert_eq!(Mode::from_u8(9), None);
        for mask in [
            allowed::SET_DEBUG_LOGGING,
            allowed::RESET,
            allowed::GET,
            allowed::FMU_STATE,
        ] {
            assert_eq!(mask & Mode::Fatal.bit(), 0);
        }
        assert_eq!(allowed::DO_STEP & Mode::StepFailed.bit(), 0);
    }
}
