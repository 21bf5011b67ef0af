//! The reliability tests' in-process host, shared by fmu-controller/tests/reliability_*.rs and
//! fmu-plant/tests/reliability_*.rs (included with `#[path]`): the 34 FMI functions of one FMU
//! crate as a table of pointers, an instance with a recording logger, and the variable table.
#![allow(dead_code)]

pub mod checks;
pub mod matrix;

use fmi2_export::model_description::{BaseType, Causality, ScalarVariable, Variability};
pub use fmi2_export::sys::*;
use std::ffi::{c_char, c_void, CStr, CString};
use std::ptr;
use std::sync::Mutex;

pub const OK: fmi2Status = fmi2Status_fmi2OK;
pub const WARNING: fmi2Status = fmi2Status_fmi2Warning;
pub const DISCARD: fmi2Status = fmi2Status_fmi2Discard;
pub const ERROR: fmi2Status = fmi2Status_fmi2Error;
pub const FATAL: fmi2Status = fmi2Status_fmi2Fatal;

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

/// The FMI functions of one FMU, taken from the crate's exported symbols.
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

/// `Api` of the FMU crate `$k` (its exported `fmi2*` functions).
#[macro_export]
macro_rules! fmi_api {
    ($k:ident) => {
        $crate::reliability_common::Api {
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

/// Base type of a variable, as the matrix names it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ty {
    Real,
    Integer,
    Boolean,
    String,
}

/// What the tests need of one variable.
#[derive(Clone, Debug)]
pub struct Var {
    pub name: String,
    pub vr: u32,
    pub ty: Ty,
    pub causality: Causality,
    pub variability: Variability,
}

/// The FMU under test: its functions, model identifier, GUID and variables.
#[derive(Clone)]
pub struct Target {
    pub api: Api,
    pub identifier: &'static str,
    pub guid: String,
    pub vars: Vec<Var>,
}

impl Target {
    pub fn new(
        api: Api,
        identifier: &'static str,
        guid: String,
        table: &[ScalarVariable],
    ) -> Target {
        let vars = table
            .iter()
            .map(|v| Var {
                name: v.name.clone(),
                vr: v.value_reference,
                ty: match v.base_type() {
                    BaseType::Real => Ty::Real,
                    BaseType::Integer => Ty::Integer,
                    BaseType::Boolean => Ty::Boolean,
                },
                causality: v.causality,
                variability: v.variability,
            })
            .collect();
        Target {
            api,
            identifier,
            guid,
            vars,
        }
    }

    pub fn vrs(&self, ty: Ty, pred: impl Fn(&Var) -> bool) -> Vec<u32> {
        self.vars
            .iter()
            .filter(|v| v.ty == ty && pred(v))
            .map(|v| v.vr)
            .collect()
    }
    pub fn real_inputs(&self) -> Vec<u32> {
        self.vrs(Ty::Real, |v| v.causality == Causality::Input)
    }
    pub fn real_outputs(&self) -> Vec<u32> {
        self.vrs(Ty::Real, |v| v.causality == Causality::Output)
    }
    pub fn all_reals(&self) -> Vec<u32> {
        self.vrs(Ty::Real, |_| true)
    }
    pub fn vr_of(&self, name: &str) -> u32 {
        self.vars
            .iter()
            .find(|v| v.name == name)
            .unwrap_or_else(|| panic!("{}: no variable {name}", self.identifier))
            .vr
    }

    /// A fresh instance (NULL resource location: the built-in example).
    pub fn instance(&self, name: &str) -> Inst {
        self.try_instance(name, Some(&self.guid), None)
            .expect("fmi2Instantiate returned NULL")
    }

    pub fn try_instance(
        &self,
        name: &str,
        guid: Option<&str>,
        resources: Option<&str>,
    ) -> Option<Inst> {
        let (inst, _) = Inst::create(
            self,
            Some(name),
            fmi2Type_fmi2CoSimulation,
            guid,
            resources,
            true,
            true,
        );
        inst
    }
}

/// One logged message.
#[derive(Clone, Debug)]
pub struct Msg {
    pub status: fmi2Status,
    pub category: String,
    pub format: String,
    pub text: String,
}

/// Where an instance's logger writes; its address is the componentEnvironment.
#[derive(Default)]
pub struct Sink(pub Mutex<Vec<Msg>>);

// The layer always logs with the format "%s" and the text as the only variadic argument (the
// format is recorded and checked); on the SysV x86-64 and AAPCS64 conventions a non-variadic
// function with one more `const char*` parameter receives that argument there.
unsafe extern "C" fn record(
    env: *mut c_void,
    _name: *const c_char,
    status: fmi2Status,
    category: *const c_char,
    format: *const c_char,
    text: *const c_char,
) {
    let s = |p: *const c_char| {
        if p.is_null() {
            "<NULL>".to_string()
        } else {
            CStr::from_ptr(p).to_string_lossy().into_owned()
        }
    };
    if env.is_null() {
        return;
    }
    (*(env as *const Sink)).0.lock().unwrap().push(Msg {
        status,
        category: s(category),
        format: s(format),
        text: if s(format) == "%s" {
            s(text)
        } else {
            s(format)
        },
    });
}

type Fixed = unsafe extern "C" fn(
    *mut c_void,
    *const c_char,
    fmi2Status,
    *const c_char,
    *const c_char,
    *const c_char,
);

pub fn logger() -> fmi2CallbackLogger {
    // SAFETY: see `record`.
    Some(unsafe {
        std::mem::transmute::<
            Fixed,
            unsafe extern "C" fn(*mut c_void, fmi2String, fmi2Status, fmi2String, fmi2String, ...),
        >(record as Fixed)
    })
}

/// An instance with its logger; freed on drop.
pub struct Inst {
    pub api: Api,
    pub c: fmi2Component,
    pub sink: Box<Sink>,
    _callbacks: Box<fmi2CallbackFunctions>,
    /// The FMU's communication time as the tests track it.
    pub time: f64,
}

// Instances are moved to other threads by the thread tests; the layer serialises calls.
unsafe impl Send for Inst {}

impl Inst {
    /// fmi2Instantiate with each argument controllable; returns the instance (if any) and what
    /// was logged during the call.
    pub fn create(
        t: &Target,
        name: Option<&str>,
        kind: fmi2Type,
        guid: Option<&str>,
        resources: Option<&str>,
        with_functions: bool,
        with_logger: bool,
    ) -> (Option<Inst>, Vec<Msg>) {
        let sink = Box::<Sink>::default();
        let callbacks = Box::new(fmi2CallbackFunctions {
            logger: if with_logger { logger() } else { None },
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: &*sink as *const Sink as *mut c_void,
        });
        let cs = |s: Option<&str>| s.map(|s| CString::new(s).unwrap());
        let (name, guid, res) = (cs(name), cs(guid), cs(resources));
        let p = |s: &Option<CString>| s.as_ref().map_or(ptr::null(), |s| s.as_ptr());
        let c = unsafe {
            (t.api.instantiate.unwrap())(
                p(&name),
                kind,
                p(&guid),
                p(&res),
                if with_functions {
                    &*callbacks
                } else {
                    ptr::null()
                },
                0,
                1,
            )
        };
        let msgs = sink.0.lock().unwrap().clone();
        if c.is_null() {
            return (None, msgs);
        }
        (
            Some(Inst {
                api: t.api,
                c,
                sink,
                _callbacks: callbacks,
                time: 0.0,
            }),
            msgs,
        )
    }

    pub fn messages(&self) -> Vec<Msg> {
        self.sink.0.lock().unwrap().clone()
    }
    pub fn clear(&self) {
        self.sink.0.lock().unwrap().clear();
    }
    pub fn texts(&self, status: fmi2Status) -> Vec<String> {
        self.messages()
            .into_iter()
            .filter(|m| m.status == status)
            .map(|m| m.text)
            .collect()
    }

    pub fn setup(&mut self, start: f64, stop: Option<f64>) -> fmi2Status {
        self.time = start;
        unsafe {
            (self.api.setup_experiment.unwrap())(
                self.c,
                0,
                0.0,
                start,
                stop.is_some() as fmi2Boolean,
                stop.unwrap_or(0.0),
            )
        }
    }
    pub fn enter_init(&self) -> fmi2Status {
        unsafe { (self.api.enter_initialization_mode.unwrap())(self.c) }
    }
    pub fn exit_init(&self) -> fmi2Status {
        unsafe { (self.api.exit_initialization_mode.unwrap())(self.c) }
    }
    /// Setup from 0 (optional stop), enter and exit initialization: StepComplete at t = 0.
    pub fn initialize(&mut self, stop: Option<f64>) {
        assert_eq!(self.setup(0.0, stop), OK, "{:?}", self.messages());
        assert_eq!(self.enter_init(), OK, "{:?}", self.messages());
        assert_eq!(self.exit_init(), OK, "{:?}", self.messages());
    }
    /// fmi2DoStep(time, h); the tracked time advances on OK or Warning.
    pub fn step(&mut self, h: f64) -> fmi2Status {
        let s = unsafe { (self.api.do_step.unwrap())(self.c, self.time, h, 1) };
        if s == OK || s == WARNING {
            self.time += h;
        }
        s
    }
    pub fn terminate(&self) -> fmi2Status {
        unsafe { (self.api.terminate.unwrap())(self.c) }
    }
    pub fn reset(&mut self) -> fmi2Status {
        self.time = 0.0;
        unsafe { (self.api.reset.unwrap())(self.c) }
    }
    pub fn get_reals(&self, vrs: &[u32]) -> (fmi2Status, Vec<f64>) {
        let mut out = vec![f64::from_bits(0x7ff8_dead_beef_0000); vrs.len()];
        let s = unsafe {
            (self.api.get_real.unwrap())(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr())
        };
        (s, out)
    }
    /// Bits of the Reals `vrs`, or None if they cannot be read in this state.
    pub fn real_bits(&self, vrs: &[u32]) -> Option<Vec<u64>> {
        let (s, v) = self.get_reals(vrs);
        (s == OK).then(|| v.iter().map(|x| x.to_bits()).collect())
    }
    pub fn set_reals(&self, vrs: &[u32], values: &[f64]) -> fmi2Status {
        assert_eq!(vrs.len(), values.len());
        unsafe { (self.api.set_real.unwrap())(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }
    pub fn set_integers(&self, vrs: &[u32], values: &[i32]) -> fmi2Status {
        unsafe { (self.api.set_integer.unwrap())(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }
    pub fn last_successful_time(&self) -> (fmi2Status, f64) {
        let mut t = f64::NAN;
        let s = unsafe {
            (self.api.get_real_status.unwrap())(
                self.c,
                fmi2StatusKind_fmi2LastSuccessfulTime,
                &mut t,
            )
        };
        (s, t)
    }
    pub fn get_state(&self) -> fmi2FMUstate {
        let mut st: fmi2FMUstate = ptr::null_mut();
        let s = unsafe { (self.api.get_fmu_state.unwrap())(self.c, &mut st) };
        assert_eq!(s, OK, "fmi2GetFMUstate: {:?}", self.messages());
        st
    }
    pub fn set_state(&self, st: fmi2FMUstate) -> fmi2Status {
        unsafe { (self.api.set_fmu_state.unwrap())(self.c, st) }
    }
    pub fn free_state(&self, mut st: fmi2FMUstate) -> fmi2Status {
        unsafe { (self.api.free_fmu_state.unwrap())(self.c, &mut st) }
    }
    pub fn serialize(&self, st: fmi2FMUstate) -> Vec<u8> {
        let mut n = 0usize;
        let s = unsafe { (self.api.serialized_fmu_state_size.unwrap())(self.c, st, &mut n) };
        assert_eq!(s, OK, "{:?}", self.messages());
        let mut b = vec![0u8; n];
        let s = unsafe {
            (self.api.serialize_fmu_state.unwrap())(self.c, st, b.as_mut_ptr().cast(), n)
        };
        assert_eq!(s, OK, "{:?}", self.messages());
        b
    }
    pub fn deserialize(&self, bytes: &[u8]) -> (fmi2Status, fmi2FMUstate) {
        let mut st: fmi2FMUstate = ptr::null_mut();
        let s = unsafe {
            (self.api.deserialize_fmu_state.unwrap())(
                self.c,
                bytes.as_ptr().cast(),
                bytes.len(),
                &mut st,
            )
        };
        (s, st)
    }
}

impl Drop for Inst {
    fn drop(&mut self) {
        unsafe { (self.api.free_instance.unwrap())(self.c) }
    }
}

/// FNV-1a 64, the checksum of the layer's serialized FMU states (fmi2/src/fmustate.rs).
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf29ce484222325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x100000001b3);
    }
    h
}

/// Re-seals serialized FMU state bytes after an edit (recomputes the trailing checksum).
pub fn reseal(bytes: &mut [u8]) {
    let n = bytes.len() - 8;
    let sum = fnv1a64(&bytes[..n]);
    bytes[n..].copy_from_slice(&sum.to_le_bytes());
}

/// The same state bytes with the GUID replaced by another of the same length, checksum fixed.
pub fn with_other_guid(bytes: &[u8]) -> Vec<u8> {
    let mut b = bytes.to_vec();
    let len = u32::from_le_bytes(b[12..16].try_into().unwrap()) as usize;
    for x in &mut b[16..16 + len] {
        if x.is_ascii_hexdigit() {
            *x = if *x == b'0' { b'1' } else { b'0' };
        }
    }
    reseal(&mut b);
    b
}
