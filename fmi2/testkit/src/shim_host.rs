//! Instances driven through the layer's generic shims (`fmi2_export::shim::*::<M>`) instead of
//! an FMU crate's symbols, so that several models live in one binary (the fuzz targets).

use crate::api::OK;
use crate::logger::{callbacks, Sink};
use fmi2_export::shim;
use fmi2_export::sys::*;
use fmi2_export::Model;
use std::ffi::CString;
use std::ptr;

/// The GUID of the built-in example of `M` (what a NULL resource location instantiates).
pub fn guid<M: Model>() -> String {
    let m = M::instantiate(None).expect("the built-in model instantiates");
    m.guid().to_string()
}

/// An instance of `M` with the built-in example; freed on drop.
pub struct Inst<M: Model> {
    pub c: fmi2Component,
    /// Counts the messages logged (kept as a count only: fuzz runs are long).
    pub sink: Box<Sink>,
    _cb: Box<fmi2CallbackFunctions>,
    _m: std::marker::PhantomData<M>,
}

impl<M: Model> Inst<M> {
    pub fn new(guid: &str) -> Option<Inst<M>> {
        let sink = Box::new(Sink::counting());
        let cb = Box::new(callbacks(&sink));
        let name = CString::new("fuzz").unwrap();
        let g = CString::new(guid).unwrap();
        // SAFETY: NUL-terminated strings; the boxed callbacks and sink outlive the instance.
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
            sink,
            _cb: cb,
            _m: std::marker::PhantomData,
        })
    }

    /// Setup, enter and exit initialization, `steps` steps of 1e-3.
    pub fn running(guid: &str, steps: usize) -> Inst<M> {
        let i = Inst::<M>::new(guid).expect("instantiate");
        // SAFETY: a live instance; scalar arguments only.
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

    /// Messages logged so far.
    pub fn messages(&self) -> u64 {
        self.sink.count()
    }

    pub fn serialize(&self, st: fmi2FMUstate) -> Vec<u8> {
        let mut n = 0usize;
        // SAFETY: valid out-pointers; the buffer holds n bytes.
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
        // SAFETY: a valid out-pointer holding NULL.
        assert_eq!(unsafe { shim::get_fmu_state::<M>(self.c, &mut st) }, OK);
        st
    }
}

impl<M: Model> Drop for Inst<M> {
    fn drop(&mut self) {
        // SAFETY: the instance is freed once.
        unsafe { shim::free_instance::<M>(self.c) }
    }
}
