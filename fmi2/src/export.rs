//! The exported C symbols: [`export_fmi2!`] and the list of their names, [`FUNCTION_NAMES`].

/// The 34 function names `export_fmi2!` defines (FMI 2.0 common + co-simulation functions).
pub const FUNCTION_NAMES: [&str; 34] = [
    "fmi2GetTypesPlatform",
    "fmi2GetVersion",
    "fmi2SetDebugLogging",
    "fmi2Instantiate",
    "fmi2FreeInstance",
    "fmi2SetupExperiment",
    "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode",
    "fmi2Terminate",
    "fmi2Reset",
    "fmi2GetReal",
    "fmi2GetInteger",
    "fmi2GetBoolean",
    "fmi2GetString",
    "fmi2SetReal",
    "fmi2SetInteger",
    "fmi2SetBoolean",
    "fmi2SetString",
    "fmi2GetFMUstate",
    "fmi2SetFMUstate",
    "fmi2FreeFMUstate",
    "fmi2SerializedFMUstateSize",
    "fmi2SerializeFMUstate",
    "fmi2DeSerializeFMUstate",
    "fmi2GetDirectionalDerivative",
    "fmi2SetRealInputDerivatives",
    "fmi2GetRealOutputDerivatives",
    "fmi2DoStep",
    "fmi2CancelStep",
    "fmi2GetStatus",
    "fmi2GetRealStatus",
    "fmi2GetIntegerStatus",
    "fmi2GetBooleanStatus",
    "fmi2GetStringStatus",
];

/// Defines the 34 FMI 2.0 co-simulation C functions for a [`Model`](crate::Model) type, at the
/// invoking module's level (put it in the FMU crate's lib.rs, once). Each is a one-line call
/// into the generic function of the same name in [`shim`](crate::shim), with the signature of
/// `fmi2Functions.h`.
#[macro_export]
macro_rules! export_fmi2 {
    ($model:ty) => {
        #[no_mangle]
        pub extern "C" fn fmi2GetTypesPlatform() -> *const ::std::ffi::c_char {
            $crate::shim::get_types_platform()
        }
        #[no_mangle]
        pub extern "C" fn fmi2GetVersion() -> *const ::std::ffi::c_char {
            $crate::shim::get_version()
        }
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SetDebugLogging(
            c: $crate::sys::fmi2Component,
            on: $crate::sys::fmi2Boolean,
            n: usize,
            cats: *const $crate::sys::fmi2String,
        ) -> $crate::sys::fmi2Status {
            $crate::shim::set_debug_logging::<$model>(c, on, n, cats)
        }
        #[no_mangle]
        pub unsafe extern "C" fn fmi2Instantiate(
            name: $crate::sys::fmi2String,
            kind: $crate::sys::fmi2Type,
            guid: $crate::sys::fmi2String,
            resources: $crate::sys::fmi2String,
            functions: *const $crate::sys::fmi2CallbackFunctions,
            visible: $crate::sys::fmi2Boolean,
            logging_on: $crate::sys::fmi2Boolean,
        ) -> $crate::sys::fmi2Component {
            $crate::shim::instantiate::<$model>(
                name, kind, guid, resources, functions, visible, logging_on,
            )
        }
        #[no_mangle]
        pub unsafe extern "C" fn fmi2FreeInstance(c: $crate::sys::fmi2Component) {
            $crate::shim::free_instance::<$model>(c)
        }
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SetupExperiment(
            c: $crate::sys::fmi2Component,
            tol_defined: $crate::sys::fmi2Boolean,
            tol: $crate::sys::fmi2Real,
            start: $crate::sys::fmi2Real,
            stop_defined: $crate::sys::fmi2Boolean,
            stop: $crate::sys::fmi2Real,
        ) -> $crate::sys::fmi2Status {
            $crate::shim::setup_experiment::<$model>(c, tol_defined, tol, start, stop_defined, stop)
        }
        #[no_mangle]
        pub unsafe extern "C" fn fmi2EnterInitializationMode(
            c: $crate::sys::fmi2Component,
        ) -> $crate::sys::fmi2Status {
            $crate::shim::enter_initialization_mode::<$model>(c)
        }
        #[no_mangle]
        pub unsafe extern "C" fn fmi2ExitInitializationMode(
            c: $crate::sys::fmi2Component,
        ) -> $crate::sys::fmi2Status {
            $crate::shim::exit_initialization_mode::<$model>(c)
        }
        #[no_mangle]
        pub unsafe extern "C" fn fmi2Terminate(
            c: $crate::sys::fmi2Component,
        ) -> $crate::sys::fmi2Status {
            $crate::shim::terminate::<$model>(c)
        }
        #[no_mangle]
        pub unsafe extern "C" fn fmi2Reset(
            c: $crate::sys::fmi2Component,
        ) -> $crate::sys::fmi2Status {
            $crate::shim::reset::<$model>(c)
        }
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetReal(
            c: $crate::sys::fmi2Component,
            vr: *const $crate::sys::fmi2ValueReference,
            nvr: usize,
            value: *mut $crate::sys::fmi2Real,
        ) -> $crate::sys::fmi2Status {
            $crate::shim::get_real::<$model>(c, vr, nvr, value)
        }
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetInteger(
            c: $crate::sys::fmi2Component,
            vr: *const $crate::sys::fmi2ValueReference,
            nvr: usize,
            value: *mut $crate::sys::fmi2Integer,
        ) -> $crate::sys::fmi2Status {
            $crate::shim::get_integer::<$model>(c, vr, nvr, value)
        }
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetBoolean(
            c: $crate::sys::fmi2Component,
            vr: *const $crate::sys::fmi2ValueReference,
            nvr: usize,
            value: *mut $crate::sys::fmi2Boolean,
        ) -> $crate::sys::fmi2Status {
            $crate::shim::get_boolean::<$model>(c, vr, nvr, value)
        }
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetString(
            c: $crate::sys::fmi2Component,
            vr: *const $crate::sys::fmi2ValueReference,
            nvr: usize,
            value: *mut $crate::sys::fmi2String,
        ) -> $crate::sys::fmi2Status {
            $crate::shim::get_string::<$model>(c, vr, nvr, value)
        }
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SetReal(
            c: $crate::sys::fmi2Component,
            vr: *const $crate::sys::fmi2ValueReference,
            nvr: usize,
            value: *const $crate::sys::fmi2Real,
        ) -> $crate::sys::fmi2Status {
            $crate::shim::set_real::<$model>(c, vr, nvr, value)
        }
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SetInteger(
            c: $crate::sys::fmi2Component,
            vr: *const $crate::sys::fmi2ValueReference,
            nvr: usize,
            value: *const $crate::sys::fmi2Integer,
        ) -> $crate::sys::fmi2Status {
            $crate::shim::set_integer::<$model>(c, vr, nvr, value)
        }
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SetBoolean(
            c: $crate::sys::fmi2Component,
            vr: *const $crate::sys::fmi2ValueReference,
            nvr: usize,
            value: *const $crate::sys::fmi2Boolean,
        ) -> $crate::sys::fmi2Status {
            $crate::shim::set_boolean::<$model>(c, vr, nvr, value)
        }
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SetString(
            c: $crate::sys::fmi2Component,
            vr: *const $crate::sys::fmi2ValueReference,
            nvr: usize,
            value: *const $crate::sys::fmi2String,
        ) -> $crate::sys::fmi2Status {
            $crate::shim::set_string::<$model>(c, vr, nvr, value)
        }
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetFMUstate(
            c: $crate::sys::fmi2Component,
            state: *mut $crate::sys::fmi2FMUstate,
        ) -> $crate::sys::fmi2Status {
            $crate::shim::get_fmu_state::<$model>(c, state)
        }
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SetFMUstate(
            c: $crate::sys::fmi2Component,
            state: $crate::sys::fmi2FMUstate,
        ) -> $crate::sys::fmi2Status {
            $crate::shim::set_fmu_state::<$model>(c, state)
        }
        #[no_mangle]
        pub unsafe extern "C" fn fmi2FreeFMUstate(
            c: $crate::sys::fmi2Component,
            state: *mut $crate::sys::fmi2FMUstate,
        ) -> $crate::sys::fmi2Status {
            $crate::shim::free_fmu_state::<$model>(c, state)
        }
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
            c: $crate::sys::fmi2Component,
            state: $crate::sys::fmi2FMUstate,
            size: *mut usize,
        ) -> $crate::sys::fmi2Status {
            $crate::shim::serialized_fmu_state_size::<$model>(c, state, size)
        }
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SerializeFMUstate(
            c: $crate::sys::fmi2Component,
            state: $crate::sys::fmi2FMUstate,
            bytes: *mut $crate::sys::fmi2Byte,
            size: usize,
        ) -> $crate::sys::fmi2Status {
            $crate::shim::serialize_fmu_state::<$model>(c, state, bytes, size)
        }
        #[no_mangle]
        pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
            c: $crate::sys::fmi2Component,
            bytes: *const $crate::sys::fmi2Byte,
            size: usize,
            state: *mut $crate::sys::fmi2FMUstate,
        ) -> $crate::sys::fmi2Status {
            $crate::shim::deserialize_fmu_state::<$model>(c, bytes, size, state)
        }
        // Not supported: fmi2Error.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
            c: $crate::sys::fmi2Component,
            unknown: *const $crate::sys::fmi2ValueReference,
            n_unknown: usize,
            known: *const $crate::sys::fmi2ValueReference,
            n_known: usize,
            dv_known: *const $crate::sys::fmi2Real,
            dv_unknown: *mut $crate::sys::fmi2Real,
        ) -> $crate::sys::fmi2Status {
            $crate::shim::get_directional_derivative::<$model>(
                c, unknown, n_unknown, known, n_known, dv_known, dv_unknown,
            )
        }
        // Not supported: fmi2Error.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
            c: $crate::sys::fmi2Component,
            vr: *const $crate::sys::fmi2ValueReference,
            nvr: usize,
            order: *const $crate::sys::fmi2Integer,
            value: *const $crate::sys::fmi2Real,
        ) -> $crate::sys::fmi2Status {
            $crate::shim::set_real_input_derivatives::<$model>(c, vr, nvr, order, value)
        }
        // Not supported: fmi2Error.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
            c: $crate::sys::fmi2Component,
            vr: *const $crate::sys::fmi2ValueReference,
            nvr: usize,
            order: *const $crate::sys::fmi2Integer,
            value: *mut $crate::sys::fmi2Real,
        ) -> $crate::sys::fmi2Status {
            $crate::shim::get_real_output_derivatives::<$model>(c, vr, nvr, order, value)
        }
        #[no_mangle]
        pub unsafe extern "C" fn fmi2DoStep(
            c: $crate::sys::fmi2Component,
            t: $crate::sys::fmi2Real,
            h: $crate::sys::fmi2Real,
            no_set_prior: $crate::sys::fmi2Boolean,
        ) -> $crate::sys::fmi2Status {
            $crate::shim::do_step::<$model>(c, t, h, no_set_prior)
        }
        // No step is ever pending: fmi2Error.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2CancelStep(
            c: $crate::sys::fmi2Component,
        ) -> $crate::sys::fmi2Status {
            $crate::shim::cancel_step::<$model>(c)
        }
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetStatus(
            c: $crate::sys::fmi2Component,
            kind: $crate::sys::fmi2StatusKind,
            value: *mut $crate::sys::fmi2Status,
        ) -> $crate::sys::fmi2Status {
            $crate::shim::get_status::<$model>(c, kind, value)
        }
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetRealStatus(
            c: $crate::sys::fmi2Component,
            kind: $crate::sys::fmi2StatusKind,
            value: *mut $crate::sys::fmi2Real,
        ) -> $crate::sys::fmi2Status {
            $crate::shim::get_real_status::<$model>(c, kind, value)
        }
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetIntegerStatus(
            c: $crate::sys::fmi2Component,
            kind: $crate::sys::fmi2StatusKind,
            value: *mut $crate::sys::fmi2Integer,
        ) -> $crate::sys::fmi2Status {
            $crate::shim::get_integer_status::<$model>(c, kind, value)
        }
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetBooleanStatus(
            c: $crate::sys::fmi2Component,
            kind: $crate::sys::fmi2StatusKind,
            value: *mut $crate::sys::fmi2Boolean,
        ) -> $crate::sys::fmi2Status {
            $crate::shim::get_boolean_status::<$model>(c, kind, value)
        }
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetStringStatus(
            c: $crate::sys::fmi2Component,
            kind: $crate::sys::fmi2StatusKind,
            value: *mut $crate::sys::fmi2String,
        ) -> $crate::sys::fmi2Status {
            $crate::shim::get_string_status::<$model>(c, kind, value)
        }
    };
}

#[cfg(test)]
mod exports_map {
    /// fmi2/exports.map (the FMU crates' linker version script) lists exactly FUNCTION_NAMES.
    #[test]
    fn lists_exactly_the_34_functions() {
        let map = include_str!("../exports.map");
        let mut listed: Vec<&str> = map
            .lines()
            .map(|l| l.trim().trim_end_matches(';'))
            .filter(|l| l.starts_with("fmi2"))
            .collect();
        listed.sort_unstable();
        let mut names = super::FUNCTION_NAMES.to_vec();
        names.sort_unstable();
        assert_eq!(listed, names);
        assert!(map.contains("local:\n    *;"), "everything else is local");
    }
}
