//! The one FMI 2.0 co-simulation export layer.
//!
//! A model implements [`Model`] (its variable table, the GUID it expects and its dynamics); the
//! FMU crate says `fmi2_export::export_fmi2!(MyModel);` once, which defines all 34 FMI 2.0
//! common and co-simulation C functions, each a one-line call into [`shim`]. The layer owns the
//! value arrays ([`Values`]), checks every call against the state machine and the table, never
//! lets a panic reach the host, and implements FMU state get/set/serialize generically.
//!
//! See README.md for what each misuse returns.

mod fmustate;
mod host;
mod instance;
mod mode;
pub mod shim;
mod status;
mod substeps;
mod uri;
mod values;

pub use fmi_sys::fmi2 as sys;
pub use mode::Mode;
pub use model_description;
pub use status::Status;
pub use substeps::{substeps, Substeps};
pub use uri::resource_path;
pub use values::Values;

use model_description::ScalarVariable;
use std::path::Path;

/// Errors a model reports; shown to the host through its logger, with fmi2Error.
pub type ModelError = Box<dyn std::error::Error + Send + Sync>;

/// How a communication step ended when it did not fail with an error.
#[derive(Clone, Debug, PartialEq)]
pub enum StepOutcome {
    /// The step reached `t + h`.
    Ok,
    /// The step reached `t + h`; the message is logged and fmi2DoStep returns fmi2Warning.
    Warning(String),
    /// The step could not be completed: fmi2DoStep returns fmi2Discard, the instance is in
    /// StepFailed with fmi2LastSuccessfulTime = `t`; `terminate` is reported as fmi2Terminated
    /// (true: the model cannot go on at all; false: the master may retry from a saved state).
    Discard { reason: String, terminate: bool },
}

/// A co-simulation model behind the layer. One value per FMU instance; calls are serialised by
/// the layer, so methods take `&mut self` and need no locking (but `Send`: hosts may move
/// instances between threads).
///
/// Call order: `instantiate`, then lazily (when a value is read and inputs or parameters
/// changed since the last computation, at fmi2ExitInitializationMode, after each step):
/// `parameters_changed` (if a parameter was set), `initialize` (only in Initialization Mode),
/// `calculate_values`. `do_step` advances. Any `Err` puts the instance into the Error state;
/// a panic makes it Fatal.
pub trait Model: Sized + Send + 'static {
    /// Builds the model; `resources` is the FMU's resources folder (None when the host passed a
    /// NULL or empty location). Errors make fmi2Instantiate return NULL with the message logged.
    fn instantiate(resources: Option<&Path>) -> Result<Self, ModelError>;

    /// The variable table (same as rendered into modelDescription.xml); read once at
    /// fmi2Instantiate. Start values in it are the values after instantiate and fmi2Reset.
    fn variables(&self) -> &[ScalarVariable];

    /// The GUID the host must pass to fmi2Instantiate (see `model_description::model_guid`).
    fn guid(&self) -> &str;

    /// A parameter was set (and at the first computation after instantiate/reset/state restore):
    /// precompute what depends on parameters, reject inconsistent ones.
    fn parameters_changed(&mut self, values: &mut Values) -> Result<(), ModelError> {
        let _ = values;
        Ok(())
    }

    /// Initialization Mode only: set the initial states from parameters and start values. Runs
    /// before every `calculate_values` in that mode, so it must only depend on `values`.
    fn initialize(&mut self, time: f64, values: &mut Values) -> Result<(), ModelError> {
        let _ = (time, values);
        Ok(())
    }

    /// Outputs (and calculated parameters) from the current state, parameters and inputs.
    fn calculate_values(&mut self, time: f64, values: &mut Values) -> Result<(), ModelError>;

    /// Advances the state from `t` to `t + h` (the layer has checked `h > 0`, `t` = the
    /// instance's time); read inputs from `values`, write states there. See [`substeps`].
    fn do_step(&mut self, values: &mut Values, t: f64, h: f64) -> Result<StepOutcome, ModelError>;

    /// State kept outside `values` (appended to `out`) for FMU states and fmi2Reset. Models that
    /// keep all their state in `values` need not implement this.
    fn save_state(&self, out: &mut Vec<u8>) {
        let _ = out;
    }

    /// Restores what `save_state` wrote; bytes come from this model's `save_state` (checked by
    /// checksum and GUID) but may be of an older instance.
    fn restore_state(&mut self, bytes: &[u8]) -> Result<(), ModelError> {
        if bytes.is_empty() {
            Ok(())
        } else {
            Err(format!(
                "{} bytes of model state, but this model keeps none",
                bytes.len()
            )
            .into())
        }
    }
}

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

/// Defines the 34 FMI 2.0 co-simulation C functions for a [`Model`] type, at the invoking
/// module's level (put it in the FMU crate's lib.rs, once).
#[macro_export]
macro_rules! export_fmi2 {
    ($model:ty) => {
        /// FMI 2.0 C function (see the fmi2-export crate).
        #[no_mangle]
        pub extern "C" fn fmi2GetTypesPlatform() -> *const ::std::ffi::c_char {
            $crate::shim::get_types_platform()
        }
        /// FMI 2.0 C function.
        #[no_mangle]
        pub extern "C" fn fmi2GetVersion() -> *const ::std::ffi::c_char {
            $crate::shim::get_version()
        }
        /// FMI 2.0 C function.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SetDebugLogging(
            c: $crate::sys::fmi2Component,
            on: $crate::sys::fmi2Boolean,
            n: usize,
            cats: *const $crate::sys::fmi2String,
        ) -> $crate::sys::fmi2Status {
            $crate::shim::set_debug_logging::<$model>(c, on, n, cats)
        }
        /// FMI 2.0 C function.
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
        /// FMI 2.0 C function.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2FreeInstance(c: $crate::sys::fmi2Component) {
            $crate::shim::free_instance::<$model>(c)
        }
        /// FMI 2.0 C function.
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
        /// FMI 2.0 C function.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2EnterInitializationMode(
            c: $crate::sys::fmi2Component,
        ) -> $crate::sys::fmi2Status {
            $crate::shim::enter_initialization_mode::<$model>(c)
        }
        /// FMI 2.0 C function.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2ExitInitializationMode(
            c: $crate::sys::fmi2Component,
        ) -> $crate::sys::fmi2Status {
            $crate::shim::exit_initialization_mode::<$model>(c)
        }
        /// FMI 2.0 C function.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2Terminate(
            c: $crate::sys::fmi2Component,
        ) -> $crate::sys::fmi2Status {
            $crate::shim::terminate::<$model>(c)
        }
        /// FMI 2.0 C function.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2Reset(
            c: $crate::sys::fmi2Component,
        ) -> $crate::sys::fmi2Status {
            $crate::shim::reset::<$model>(c)
        }
        /// FMI 2.0 C function.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetReal(
            c: $crate::sys::fmi2Component,
            vr: *const $crate::sys::fmi2ValueReference,
            nvr: usize,
            value: *mut $crate::sys::fmi2Real,
        ) -> $crate::sys::fmi2Status {
            $crate::shim::get_real::<$model>(c, vr, nvr, value)
        }
        /// FMI 2.0 C function.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetInteger(
            c: $crate::sys::fmi2Component,
            vr: *const $crate::sys::fmi2ValueReference,
            nvr: usize,
            value: *mut $crate::sys::fmi2Integer,
        ) -> $crate::sys::fmi2Status {
            $crate::shim::get_integer::<$model>(c, vr, nvr, value)
        }
        /// FMI 2.0 C function.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetBoolean(
            c: $crate::sys::fmi2Component,
            vr: *const $crate::sys::fmi2ValueReference,
            nvr: usize,
            value: *mut $crate::sys::fmi2Boolean,
        ) -> $crate::sys::fmi2Status {
            $crate::shim::get_boolean::<$model>(c, vr, nvr, value)
        }
        /// FMI 2.0 C function.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetString(
            c: $crate::sys::fmi2Component,
            vr: *const $crate::sys::fmi2ValueReference,
            nvr: usize,
            value: *mut $crate::sys::fmi2String,
        ) -> $crate::sys::fmi2Status {
            $crate::shim::get_string::<$model>(c, vr, nvr, value)
        }
        /// FMI 2.0 C function.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SetReal(
            c: $crate::sys::fmi2Component,
            vr: *const $crate::sys::fmi2ValueReference,
            nvr: usize,
            value: *const $crate::sys::fmi2Real,
        ) -> $crate::sys::fmi2Status {
            $crate::shim::set_real::<$model>(c, vr, nvr, value)
        }
        /// FMI 2.0 C function.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SetInteger(
            c: $crate::sys::fmi2Component,
            vr: *const $crate::sys::fmi2ValueReference,
            nvr: usize,
            value: *const $crate::sys::fmi2Integer,
        ) -> $crate::sys::fmi2Status {
            $crate::shim::set_integer::<$model>(c, vr, nvr, value)
        }
        /// FMI 2.0 C function.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SetBoolean(
            c: $crate::sys::fmi2Component,
            vr: *const $crate::sys::fmi2ValueReference,
            nvr: usize,
            value: *const $crate::sys::fmi2Boolean,
        ) -> $crate::sys::fmi2Status {
            $crate::shim::set_boolean::<$model>(c, vr, nvr, value)
        }
        /// FMI 2.0 C function.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SetString(
            c: $crate::sys::fmi2Component,
            vr: *const $crate::sys::fmi2ValueReference,
            nvr: usize,
            value: *const $crate::sys::fmi2String,
        ) -> $crate::sys::fmi2Status {
            $crate::shim::set_string::<$model>(c, vr, nvr, value)
        }
        /// FMI 2.0 C function.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetFMUstate(
            c: $crate::sys::fmi2Component,
            state: *mut $crate::sys::fmi2FMUstate,
        ) -> $crate::sys::fmi2Status {
            $crate::shim::get_fmu_state::<$model>(c, state)
        }
        /// FMI 2.0 C function.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SetFMUstate(
            c: $crate::sys::fmi2Component,
            state: $crate::sys::fmi2FMUstate,
        ) -> $crate::sys::fmi2Status {
            $crate::shim::set_fmu_state::<$model>(c, state)
        }
        /// FMI 2.0 C function.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2FreeFMUstate(
            c: $crate::sys::fmi2Component,
            state: *mut $crate::sys::fmi2FMUstate,
        ) -> $crate::sys::fmi2Status {
            $crate::shim::free_fmu_state::<$model>(c, state)
        }
        /// FMI 2.0 C function.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
            c: $crate::sys::fmi2Component,
            state: $crate::sys::fmi2FMUstate,
            size: *mut usize,
        ) -> $crate::sys::fmi2Status {
            $crate::shim::serialized_fmu_state_size::<$model>(c, state, size)
        }
        /// FMI 2.0 C function.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SerializeFMUstate(
            c: $crate::sys::fmi2Component,
            state: $crate::sys::fmi2FMUstate,
            bytes: *mut $crate::sys::fmi2Byte,
            size: usize,
        ) -> $crate::sys::fmi2Status {
            $crate::shim::serialize_fmu_state::<$model>(c, state, bytes, size)
        }
        /// FMI 2.0 C function.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
            c: $crate::sys::fmi2Component,
            bytes: *const $crate::sys::fmi2Byte,
            size: usize,
            state: *mut $crate::sys::fmi2FMUstate,
        ) -> $crate::sys::fmi2Status {
            $crate::shim::deserialize_fmu_state::<$model>(c, bytes, size, state)
        }
        /// FMI 2.0 C function (not supported: fmi2Error).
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
        /// FMI 2.0 C function (not supported: fmi2Error).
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
        /// FMI 2.0 C function (not supported: fmi2Error).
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
        /// FMI 2.0 C function.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2DoStep(
            c: $crate::sys::fmi2Component,
            t: $crate::sys::fmi2Real,
            h: $crate::sys::fmi2Real,
            no_set_prior: $crate::sys::fmi2Boolean,
        ) -> $crate::sys::fmi2Status {
            $crate::shim::do_step::<$model>(c, t, h, no_set_prior)
        }
        /// FMI 2.0 C function (no step is ever pending: fmi2Error).
        #[no_mangle]
        pub unsafe extern "C" fn fmi2CancelStep(
            c: $crate::sys::fmi2Component,
        ) -> $crate::sys::fmi2Status {
            $crate::shim::cancel_step::<$model>(c)
        }
        /// FMI 2.0 C function.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetStatus(
            c: $crate::sys::fmi2Component,
            kind: $crate::sys::fmi2StatusKind,
            value: *mut $crate::sys::fmi2Status,
        ) -> $crate::sys::fmi2Status {
            $crate::shim::get_status::<$model>(c, kind, value)
        }
        /// FMI 2.0 C function.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetRealStatus(
            c: $crate::sys::fmi2Component,
            kind: $crate::sys::fmi2StatusKind,
            value: *mut $crate::sys::fmi2Real,
        ) -> $crate::sys::fmi2Status {
            $crate::shim::get_real_status::<$model>(c, kind, value)
        }
        /// FMI 2.0 C function.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetIntegerStatus(
            c: $crate::sys::fmi2Component,
            kind: $crate::sys::fmi2StatusKind,
            value: *mut $crate::sys::fmi2Integer,
        ) -> $crate::sys::fmi2Status {
            $crate::shim::get_integer_status::<$model>(c, kind, value)
        }
        /// FMI 2.0 C function.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetBooleanStatus(
            c: $crate::sys::fmi2Component,
            kind: $crate::sys::fmi2StatusKind,
            value: *mut $crate::sys::fmi2Boolean,
        ) -> $crate::sys::fmi2Status {
            $crate::shim::get_boolean_status::<$model>(c, kind, value)
        }
        /// FMI 2.0 C function.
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
