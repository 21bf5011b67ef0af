//! A minimal in-process FMI 2.0 host over the C functions of the FMU crate under test (the test
//! crate root says `extern crate <fmu crate> as fmu_lib;`), shared by the controller and plant
//! tests. Raw calls, so that null pointers and wrong call orders can be tried too.
#![allow(dead_code)]

use crate::fmu_lib::*;
use fmi2_export::sys::*;
use std::ffi::{c_char, c_void, CStr, CString};
use std::ptr;
use std::sync::Mutex;

pub const OK: fmi2Status = fmi2Status_fmi2OK;
pub const WARNING: fmi2Status = fmi2Status_fmi2Warning;
pub const DISCARD: fmi2Status = fmi2Status_fmi2Discard;
pub const ERROR: fmi2Status = fmi2Status_fmi2Error;

/// The messages the FMU logged: (status, text).
#[derive(Default)]
pub struct Sink(pub Mutex<Vec<(fmi2Status, String)>>);

// The layer always logs with the format "%s" and the text as the one variadic argument; on the
// SysV x86-64 and AAPCS64 conventions a non-variadic function with one more `const char*`
// parameter receives it there, so it can stand in for the variadic logger.
unsafe extern "C" fn record(
    env: *mut c_void,
    _name: *const c_char,
    status: fmi2Status,
    _category: *const c_char,
    _format: *const c_char,
    text: *const c_char,
) {
    let text = if text.is_null() {
        String::new()
    } else {
        CStr::from_ptr(text).to_string_lossy().into_owned()
    };
    (*(env as *const Sink))
        .0
        .lock()
        .unwrap()
        .push((status, text));
}

type Fixed = unsafe extern "C" fn(
    *mut c_void,
    *const c_char,
    fmi2Status,
    *const c_char,
    *const c_char,
    *const c_char,
);

fn callbacks(sink: &Sink) -> fmi2CallbackFunctions {
    fmi2CallbackFunctions {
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
        componentEnvironment: sink as *const Sink as *mut c_void,
    }
}

/// One instance; freed on drop.
pub struct Inst {
    pub c: fmi2Component,
    pub sink: Box<Sink>,
    _callbacks: Box<fmi2CallbackFunctions>,
}

impl Inst {
    /// fmi2Instantiate (co-simulation); on NULL the logged messages.
    pub fn try_new(guid: &str, resources: Option<&str>) -> Result<Inst, Vec<String>> {
        let sink = Box::<Sink>::default();
        let cb = Box::new(callbacks(&sink));
        let name = CString::new("test").unwrap();
        let guid = CString::new(guid).unwrap();
        let res = resources.map(|r| CString::new(r).unwrap());
        let c = unsafe {
            fmi2Instantiate(
                name.as_ptr(),
                fmi2Type_fmi2CoSimulation,
                guid.as_ptr(),
                res.as_ref().map_or(ptr::null(), |r| r.as_ptr()),
                &*cb,
                0,
                // loggingOn: FMI 2.0 logs nothing through categories that are off.
                1,
            )
        };
        if c.is_null() {
            let msgs = sink.0.lock().unwrap().iter().map(|m| m.1.clone()).collect();
            return Err(msgs);
        }
        Ok(Inst {
            c,
            sink,
            _callbacks: cb,
        })
    }

    pub fn new(guid: &str, resources: Option<&str>) -> Inst {
        Self::try_new(guid, resources).unwrap_or_else(|m| panic!("instantiate failed: {m:?}"))
    }

    /// setupExperiment(0, no stop), enter and exit initialization mode.
    pub fn init(&self) {
        assert_eq!(self.setup(), OK, "{:?}", self.messages());
        assert_eq!(self.enter_init(), OK, "{:?}", self.messages());
        assert_eq!(self.exit_init(), OK, "{:?}", self.messages());
    }

    pub fn messages(&self) -> Vec<(fmi2Status, String)> {
        self.sink.0.lock().unwrap().clone()
    }
    pub fn last_message(&self) -> String {
        self.messages().pop().map(|m| m.1).unwrap_or_default()
    }

    pub fn setup(&self) -> fmi2Status {
        unsafe { fmi2SetupExperiment(self.c, 0, 0.0, 0.0, 0, 0.0) }
    }
    pub fn enter_init(&self) -> fmi2Status {
        unsafe { fmi2EnterInitializationMode(self.c) }
    }
    pub fn exit_init(&self) -> fmi2Status {
        unsafe { fmi2ExitInitializationMode(self.c) }
    }
    pub fn step(&self, t: f64, h: f64) -> fmi2Status {
        unsafe { fmi2DoStep(self.c, t, h, 1) }
    }
    pub fn reset(&self) -> fmi2Status {
        unsafe { fmi2Reset(self.c) }
    }
    pub fn terminate(&self) -> fmi2Status {
        unsafe { fmi2Terminate(self.c) }
    }

    pub fn get_reals(&self, vrs: &[u32]) -> (fmi2Status, Vec<f64>) {
        let mut out = vec![f64::NAN; vrs.len()];
        let s = unsafe { fmi2GetReal(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        (s, out)
    }
    /// The values, asserting fmi2OK.
    pub fn reals(&self, vrs: &[u32]) -> Vec<f64> {
        let (s, v) = self.get_reals(vrs);
        assert_eq!(s, OK, "fmi2GetReal {vrs:?}: {:?}", self.messages());
        v
    }
    pub fn set_reals(&self, vrs: &[u32], values: &[f64]) -> fmi2Status {
        assert_eq!(vrs.len(), values.len());
        unsafe { fmi2SetReal(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }
    pub fn get_integer(&self, vr: u32) -> (fmi2Status, i32) {
        let mut out = -1;
        let s = unsafe { fmi2GetInteger(self.c, &vr, 1, &mut out) };
        (s, out)
    }
    pub fn set_integer(&self, vr: u32, x: i32) -> fmi2Status {
        unsafe { fmi2SetInteger(self.c, &vr, 1, &x) }
    }

    pub fn get_state(&self) -> fmi2FMUstate {
        let mut s: fmi2FMUstate = ptr::null_mut();
        assert_eq!(unsafe { fmi2GetFMUstate(self.c, &mut s) }, OK);
        s
    }
    pub fn set_state(&self, s: fmi2FMUstate) -> fmi2Status {
        unsafe { fmi2SetFMUstate(self.c, s) }
    }
    pub fn free_state(&self, mut s: fmi2FMUstate) {
        assert_eq!(unsafe { fmi2FreeFMUstate(self.c, &mut s) }, OK);
    }
    pub fn serialize(&self, s: fmi2FMUstate) -> Vec<u8> {
        let mut n = 0usize;
        assert_eq!(unsafe { fmi2SerializedFMUstateSize(self.c, s, &mut n) }, OK);
        let mut bytes = vec![0u8; n];
        let st = unsafe { fmi2SerializeFMUstate(self.c, s, bytes.as_mut_ptr().cast(), n) };
        assert_eq!(st, OK);
        bytes
    }
    pub fn deserialize(&self, bytes: &[u8]) -> Result<fmi2FMUstate, String> {
        let mut s: fmi2FMUstate = ptr::null_mut();
        let st =
            unsafe { fmi2DeSerializeFMUstate(self.c, bytes.as_ptr().cast(), bytes.len(), &mut s) };
        if st == OK {
            Ok(s)
        } else {
            Err(self.last_message())
        }
    }

    /// `n` steps of `h` from `t0`, each followed by a read of `vrs`; all statuses must be OK.
    pub fn run(&self, t0: f64, h: f64, n: usize, vrs: &[u32]) -> Vec<Vec<f64>> {
        (0..n)
            .map(|k| {
                let t = t0 + k as f64 * h;
                assert_eq!(self.step(t, h), OK, "step at {t}: {:?}", self.messages());
                self.reals(vrs)
            })
            .collect()
    }
}

impl Drop for Inst {
    fn drop(&mut self) {
        unsafe { fmi2FreeInstance(self.c) }
    }
}

/// A fresh temporary folder for this test process and `tag`.
pub fn temp_dir(tag: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("tsfmu-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// file:// URI of an absolute path (no characters that need escaping in the test paths).
pub fn file_uri(p: &std::path::Path) -> String {
    format!("file://{}", p.display())
}
