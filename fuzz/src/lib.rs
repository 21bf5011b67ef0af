//! Helpers of the fuzz targets: an in-process host over `fmi2_export::shim` for either FMU model
//! (the shims are generic, so both FMUs live in one binary without symbol clashes).

use fmi2_export::shim;
use fmi2_export::sys::*;
use fmi2_export::Model;
use std::ffi::{c_char, c_void, CString};
use std::ptr;

pub use controller_model::ObserverController as Controller;
pub use plant_model::Plant;

pub const OK: fmi2Status = fmi2Status_fmi2OK;
pub const ERROR: fmi2Status = fmi2Status_fmi2Error;
pub const FATAL: fmi2Status = fmi2Status_fmi2Fatal;

// The layer always logs "%s" with the text as the one variadic argument, so a non-variadic
// function with one more pointer parameter can stand in for the variadic logger (SysV x86-64).
unsafe extern "C" fn record(
    env: *mut c_void,
    _name: *const c_char,
    _status: fmi2Status,
    _category: *const c_char,
    format: *const c_char,
    _text: *const c_char,
) {
    if !env.is_null() {
        *(env as *mut u64) += 1;
    }
    assert!(!format.is_null());
}

type Fixed = unsafe extern "C" fn(
    *mut c_void,
    *const c_char,
    fmi2Status,
    *const c_char,
    *const c_char,
    *const c_char,
);

/// A logger counting messages into the u64 at `count`.
pub fn callbacks(count: *mut u64) -> Box<fmi2CallbackFunctions> {
    Box::new(fmi2CallbackFunctions {
        // SAFETY: see `record`.
        logger: Some(unsafe {
            std::mem::transmute::<
                Fixed,
                unsafe extern "C" fn(
                    *mut c_void,
                    fmi2String,
                    fmi2Status,
                    fmi2String,
                    fmi2String,
                    ...
                ),
            >(record as Fixed)
        }),
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: count.cast(),
    })
}

/// The GUID of the built-in example of `M` (what a NULL resource location instantiates).
pub fn guid<M: Model>() -> String {
    let m = M::instantiate(None).expect("the built-in model instantiates");
    m.guid().to_string()
}

/// An instance of `M` with the built-in example; freed on drop.
pub struct Inst<M: Model> {
    pub c: fmi2Component,
    pub messages: Box<u64>,
    _cb: Box<fmi2CallbackFunctions>,
    _m: std::marker::PhantomData<M>,
}

impl<M: Model> Inst<M> {
    pub fn new(guid: &str) -> Option<Inst<M>> {
        let mut messages = Box::new(0u64);
        let cb = callbacks(&mut *messages);
        let name = CString::new("fuzz").unwrap();
        let g = CString::new(guid).unwrap();
        let c = unsafe {
            shim::instantiate::<M>(
                name.as_ptr(),
                fmi2Type_fmi2CoSimulation,
                g.as_ptr(),
                ptr::null(),
                &*cb,
                0,
                // loggingOn: errors are logged only when logging is on (FMI 2.0, 2.1.5).
                1,
            )
        };
        (!c.is_null()).then(|| Inst {
            c,
            messages,
            _cb: cb,
            _m: std::marker::PhantomData,
        })
    }

    /// Setup, enter and exit initialization, `steps` steps of 1e-3.
    pub fn running(guid: &str, steps: usize) -> Inst<M> {
        let i = Inst::<M>::new(guid).expect("instantiate");
        unsafe {
            assert_eq!(shim::setup_experiment::<M>(i.c, 0, 0.0, 0.0, 0, 0.0), OK);
            assert_eq!(shim::enter_initialization_mode::<M>(i.c), OK);
            assert_eq!(shim::exit_initialization_mode::<M>(i.c), OK);
            for k in 0..steps {
                assert_eq!(shim::do_step::<M>(i.c, k as f64 * 1e-3, 1e-3, 1), OK);
            }
        }
        i
    }

    pub fn serialize(&self, st: fmi2FMUstate) -> Vec<u8> {
        let mut n = 0usize;
        unsafe {
            assert_eq!(shim::serialized_fmu_state_size::<M>(self.c, st, &mut n), OK);
            let mut b = vec![0u8; n];
            assert_eq!(
                shim::serialize_fmu_state::<M>(self.c, st, b.as_mut_ptr().cast(), n),
                OK
            );
            b
        }
    }

    pub fn get_state(&self) -> fmi2FMUstate {
        let mut st: fmi2FMUstate = ptr::null_mut();
        assert_eq!(unsafe { shim::get_fmu_state::<M>(self.c, &mut st) }, OK);
        st
    }
}

impl<M: Model> Drop for Inst<M> {
    fn drop(&mut self) {
        unsafe { shim::free_instance::<M>(self.c) }
    }
}

/// FNV-1a 64, the checksum that ends the layer's serialized FMU states.
pub fn reseal(bytes: &mut [u8]) {
    if bytes.len() < 8 {
        return;
    }
    let n = bytes.len() - 8;
    let mut h: u64 = 0xcbf29ce484222325;
    for &b in &bytes[..n] {
        h ^= b as u64;
        h = h.wrapping_mul(0x100000001b3);
    }
    bytes[n..].copy_from_slice(&h.to_le_bytes());
}
