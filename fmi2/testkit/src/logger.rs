//! The one logger shim of the test hosts, and the [`Sink`] it records into.
//!
//! The layer always logs with the format "%s" and the text as the only variadic argument (the
//! format is recorded, so tests check that). On the SysV x86-64 and AAPCS64 (Linux) conventions
//! a non-variadic function with one more `const char*` parameter receives that argument there,
//! so `record` can stand in for the variadic fmi2CallbackLogger; Apple arm64 passes variadic
//! arguments on the stack, which is why the test files say `#![cfg(not(target_vendor = "apple"))]`.

use fmi2_export::sys::*;
use std::ffi::{c_char, c_void, CStr};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Mutex, OnceLock};

/// One logged message.
#[derive(Clone, Debug, PartialEq)]
pub struct Msg {
    /// The componentEnvironment it came with.
    pub env: usize,
    pub instance: String,
    pub status: fmi2Status,
    pub category: String,
    pub format: String,
    /// The "%s" argument (the format itself if the format was not "%s").
    pub text: String,
}

/// A hook called with each message, from inside the logger (e.g. to call the FMU again).
pub type Hook = Box<dyn Fn(&Msg) + Send + Sync>;

/// What the logger receives; its address is the componentEnvironment.
#[derive(Default)]
pub struct Sink {
    /// Every message (unless the sink only counts).
    pub messages: Mutex<Vec<Msg>>,
    /// Messages received.
    pub count: AtomicU64,
    only_count: bool,
    /// Called after each message is recorded; set once.
    pub hook: OnceLock<Hook>,
}

impl Sink {
    /// A sink that keeps only the count (long fuzz runs: no growing list).
    pub fn counting() -> Sink {
        Sink {
            only_count: true,
            ..Sink::default()
        }
    }

    /// Messages received so far.
    pub fn count(&self) -> u64 {
        self.count.load(Ordering::SeqCst)
    }
}

/// Reads a C string for the record ("<NULL>" for NULL).
///
/// # Safety
/// `p` is NULL or NUL-terminated.
unsafe fn text(p: *const c_char) -> String {
    if p.is_null() {
        "<NULL>".to_string()
    } else {
        // SAFETY: the caller's guarantee.
        unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
    }
}

/// The logger's fixed parameters plus the one variadic `const char*` (see the module docs).
unsafe extern "C" fn record(
    env: *mut c_void,
    name: *const c_char,
    status: fmi2Status,
    category: *const c_char,
    format: *const c_char,
    arg: *const c_char,
) {
    if env.is_null() {
        return;
    }
    // SAFETY: every componentEnvironment the test hosts pass is the address of a live Sink.
    let sink = unsafe { &*(env as *const Sink) };
    sink.count.fetch_add(1, Ordering::SeqCst);
    if sink.only_count {
        assert!(!format.is_null(), "the layer logged with a NULL format");
        return;
    }
    // SAFETY: the layer passes NUL-terminated strings (or NULL, recorded as such); `arg` is
    // read only when the format says there is one string argument.
    let msg = unsafe {
        let format = text(format);
        Msg {
            env: env as usize,
            instance: text(name),
            status,
            category: text(category),
            text: if format == "%s" {
                text(arg)
            } else {
                format.clone()
            },
            format,
        }
    };
    sink.messages.lock().unwrap().push(msg.clone());
    if let Some(hook) = sink.hook.get() {
        hook(&msg);
    }
}

type Fixed = unsafe extern "C" fn(
    *mut c_void,
    *const c_char,
    fmi2Status,
    *const c_char,
    *const c_char,
    *const c_char,
);

/// The recording logger as an fmi2CallbackLogger.
pub fn logger() -> fmi2CallbackLogger {
    // SAFETY: see the module docs: `record` receives the first variadic argument as `arg`.
    Some(unsafe {
        std::mem::transmute::<
            Fixed,
            unsafe extern "C" fn(*mut c_void, fmi2String, fmi2Status, fmi2String, fmi2String, ...),
        >(record as Fixed)
    })
}

/// Callbacks that log into `sink` (which must outlive every instance made with them).
pub fn callbacks(sink: &Sink) -> fmi2CallbackFunctions {
    fmi2CallbackFunctions {
        logger: logger(),
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: sink as *const Sink as *mut c_void,
    }
}
