//! The FMI functions of one FMU crate as a table of pointers, and the status constants.

use fmi2_export::sys::*;

pub const OK: fmi2Status = fmi2Status_fmi2OK;
pub const WARNING: fmi2Status = fmi2Status_fmi2Warning;
pub const DISCARD: fmi2Status = fmi2Status_fmi2Discard;
pub const ERROR: fmi2Status = fmi2Status_fmi2Error;
pub const FATAL: fmi2Status = fmi2Status_fmi2Fatal;

/// The name MISUSE.md uses for a status.
pub fn status_name(s: fmi2Status) -> &'static str {
    match s {
        0 => "OK",
        1 => "Warning",
        2 => "Discard",
        3 => "Error",
        4 => "Fatal",
        5 => "Pending",
        _ => "?",
    }
}

/// The FMI functions of one FMU (the crate's exported symbols, see [`fmi_api!`]). All are set:
/// the `Option`s are the types of `fmi2Functions.h`.
#[derive(Clone, Copy)]
pub struct Api {
    pub set_debug_logging: fmi2SetDebugLoggingTYPE,
    pub instantiate: fmi2InstantiateTYPE,
    pub free_instance: fmi2FreeInstanceTYPE,
    pub setup_experiment: fmi2SetupExperimentTYPE,
    pub enter_initialization_mode: fmi2EnterInitializationModeTYPE,
    pub exit_initialization_mode: fmi2ExitInitializationModeTYPE,
    pub terminate: fmi2TerminateTYPE,
    pub reset: fmi2ResetTYPE,
    pub get_real: fmi2GetRealTYPE,
    pub get_integer: fmi2GetIntegerTYPE,
    pub get_boolean: fmi2GetBooleanTYPE,
    pub get_string: fmi2GetStringTYPE,
    pub set_real: fmi2SetRealTYPE,
    pub set_integer: fmi2SetIntegerTYPE,
    pub set_boolean: fmi2SetBooleanTYPE,
    pub set_string: fmi2SetStringTYPE,
    pub get_fmu_state: fmi2GetFMUstateTYPE,
    pub set_fmu_state: fmi2SetFMUstateTYPE,
    pub free_fmu_state: fmi2FreeFMUstateTYPE,
    pub serialized_fmu_state_size: fmi2SerializedFMUstateSizeTYPE,
    pub serialize_fmu_state: fmi2SerializeFMUstateTYPE,
    pub deserialize_fmu_state: fmi2DeSerializeFMUstateTYPE,
    pub get_directional_derivative: fmi2GetDirectionalDerivativeTYPE,
    pub set_real_input_derivatives: fmi2SetRealInputDerivativesTYPE,
    pub get_real_output_derivatives: fmi2GetRealOutputDerivativesTYPE,
    pub do_step: fmi2DoStepTYPE,
    pub cancel_step: fmi2CancelStepTYPE,
    pub get_status: fmi2GetStatusTYPE,
    pub get_real_status: fmi2GetRealStatusTYPE,
    pub get_integer_status: fmi2GetIntegerStatusTYPE,
    pub get_boolean_status: fmi2GetBooleanStatusTYPE,
    pub get_string_status: fmi2GetStringStatusTYPE,
}

/// `Api` of the FMU crate `$k` (its exported `fmi2*` functions); usable in a `const`.
#[macro_export]
macro_rules! fmi_api {
    ($k:ident) => {
        $crate::Api {
            set_debug_logging: Some($k::fmi2SetDebugLogging),
            instantiate: Some($k::fmi2Instantiate),
            free_instance: Some($k::fmi2FreeInstance),
            setup_experiment: Some($k::fmi2SetupExperiment),
            enter_initialization_mode: Some($k::fmi2EnterInitializationMode),
            exit_initialization_mode: Some($k::fmi2ExitInitializationMode),
            terminate: Some($k::fmi2Terminate),
            reset: Some($k::fmi2Reset),
            get_real: Some($k::fmi2GetReal),
            get_integer: Some($k::fmi2GetInteger),
            get_boolean: Some($k::fmi2GetBoolean),
            get_string: Some($k::fmi2GetString),
            set_real: Some($k::fmi2SetReal),
            set_integer: Some($k::fmi2SetInteger),
            set_boolean: Some($k::fmi2SetBoolean),
            set_string: Some($k::fmi2SetString),
            get_fmu_state: Some($k::fmi2GetFMUstate),
            set_fmu_state: Some($k::fmi2SetFMUstate),
            free_fmu_state: Some($k::fmi2FreeFMUstate),
            serialized_fmu_state_size: Some($k::fmi2SerializedFMUstateSize),
            serialize_fmu_state: Some($k::fmi2SerializeFMUstate),
            deserialize_fmu_state: Some($k::fmi2DeSerializeFMUstate),
            get_directional_derivative: Some($k::fmi2GetDirectionalDerivative),
            set_real_input_derivatives: Some($k::fmi2SetRealInputDerivatives),
            get_real_output_derivatives: Some($k::fmi2GetRealOutputDerivatives),
            do_step: Some($k::fmi2DoStep),
            cancel_step: Some($k::fmi2CancelStep),
            get_status: Some($k::fmi2GetStatus),
            get_real_status: Some($k::fmi2GetRealStatus),
            get_integer_status: Some($k::fmi2GetIntegerStatus),
            get_boolean_status: Some($k::fmi2GetBooleanStatus),
            get_string_status: Some($k::fmi2GetStringStatus),
        }
    };
}

/// Asserts that the symbols `defined` (in any order) are exactly the 34 FMI 2.0 functions.
pub fn assert_fmi2_functions<'a>(defined: impl IntoIterator<Item = &'a str>, what: &str) {
    let mut got: Vec<&str> = defined.into_iter().collect();
    got.sort_unstable();
    let mut want = fmi2_export::FUNCTION_NAMES.to_vec();
    want.sort_unstable();
    assert_eq!(got, want, "{what}");
}
