//! The host's side of an instance: its logger, componentEnvironment and instance name, and
//! which log categories are on.

use crate::status::Status;
use crate::sys;
use std::ffi::{c_char, CStr, CString};
use std::sync::atomic::{AtomicU32, Ordering};

pub(crate) type LoggerFn = unsafe extern "C" fn(
    sys::fmi2ComponentEnvironment,
    sys::fmi2String,
    sys::fmi2Status,
    sys::fmi2String,
    sys::fmi2String,
    ...
);

/// Bits of the enabled categories, in the order of `model_description::LOG_CATEGORIES` minus logAll.
const EVENTS: u32 = 1;
const WARNING: u32 = 2;
const DISCARD: u32 = 4;
const ERROR: u32 = 8;
const FATAL: u32 = 16;
const ALL: u32 = EVENTS | WARNING | DISCARD | ERROR | FATAL;

/// How deep logger calls of one instance may nest: a call made from inside the logger is refused
/// and that refusal is logged (depth 2); what the logger then calls is refused silently, so a
/// logger that calls into the FMU on every message cannot recurse without bound.
const MAX_LOGGER_DEPTH: u32 = 2;

pub(crate) struct Host {
    pub name: CString,
    env: sys::fmi2ComponentEnvironment,
    logger: LoggerFn,
    flags: AtomicU32,
    /// Logger calls of this instance now running (nested when the logger calls the FMU).
    depth: AtomicU32,
}

// SAFETY: `env` is the host's opaque componentEnvironment, never dereferenced here, only passed
// back to the host's logger (FMI 2.0 lets a host call an instance from any thread, one call at
// a time); every other field is Send + Sync.
unsafe impl Send for Host {}
// SAFETY: as for Send; the mutable fields are atomics.
unsafe impl Sync for Host {}

fn category_bits(name: &str) -> Option<u32> {
    match name {
        "logEvents" => Some(EVENTS),
        "logStatusWarning" => Some(WARNING),
        "logStatusDiscard" => Some(DISCARD),
        "logStatusError" => Some(ERROR),
        "logStatusFatal" => Some(FATAL),
        "logAll" => Some(ALL),
        _ => None,
    }
}

/// Calls a logger with the message as the argument of a "%s" format, so that '%' in the message
/// is never read as a conversion.
///
/// # Safety
/// `logger` must be a valid fmi2CallbackLogger.
pub(crate) unsafe fn call_logger(
    logger: LoggerFn,
    env: sys::fmi2ComponentEnvironment,
    name: *const c_char,
    status: Status,
    message: &str,
) {
    let category = CString::new(status.category()).unwrap_or_default();
    let text = CString::new(message.replace('\0', "\\0")).unwrap_or_default();
    // SAFETY: the caller passes a valid logger; every string argument lives until it returns,
    // and the message is the argument of "%s", never a format.
    unsafe {
        logger(
            env,
            name,
            status.to_fmi2(),
            category.as_ptr(),
            c"%s".as_ptr(),
            text.as_ptr(),
        )
    };
}

impl Host {
    pub fn new(
        name: CString,
        env: sys::fmi2ComponentEnvironment,
        logger: LoggerFn,
        logging_on: bool,
    ) -> Host {
        // FMI 2.0 (2.1.5): loggingOn = fmi2True enables every category, fmi2False none; the host
        // then enables the ones it wants with fmi2SetDebugLogging. Nothing is logged through a
        // category that is off, errors included (they go through logStatusError/logStatusFatal).
        let flags = if logging_on { ALL } else { 0 };
        Host {
            name,
            env,
            logger,
            flags: AtomicU32::new(flags),
            depth: AtomicU32::new(0),
        }
    }

    /// Logs unless the message's category (`Status::category`) is off.
    pub fn log(&self, status: Status, message: &str) {
        let bit = match status {
            Status::Ok => EVENTS,
            Status::Warning => WARNING,
            Status::Discard => DISCARD,
            Status::Error => ERROR,
            Status::Fatal => FATAL,
        };
        if self.flags.load(Ordering::Relaxed) & bit == 0 {
            return;
        }
        if self.depth.fetch_add(1, Ordering::AcqRel) < MAX_LOGGER_DEPTH {
            // SAFETY: the logger was checked non-null at fmi2Instantiate; the name lives in self.
            unsafe { call_logger(self.logger, self.env, self.name.as_ptr(), status, message) }
        }
        self.depth.fetch_sub(1, Ordering::AcqRel);
    }

    /// fmi2SetDebugLogging: all named categories must be known, else nothing changes.
    ///
    /// # Safety
    /// `categories` must point to `n` C strings (or be null, which is then reported).
    pub unsafe fn set_debug_logging(
        &self,
        on: bool,
        n: usize,
        categories: *const sys::fmi2String,
    ) -> Result<(), String> {
        let bits = if n == 0 {
            ALL
        } else {
            if categories.is_null() {
                return Err(format!("categories is NULL but nCategories = {n}"));
            }
            let mut bits = 0;
            for i in 0..n {
                // SAFETY: the caller guarantees n readable entries.
                let p = unsafe { *categories.add(i) };
                if p.is_null() {
                    return Err(format!("categories[{i}] is NULL"));
                }
                // SAFETY: a non-NULL category is a NUL-terminated C string (FMI 2.0).
                let name = unsafe { CStr::from_ptr(p) }.to_string_lossy();
                bits |= category_bits(&name).ok_or_else(|| {
                    let known: Vec<&str> = model_description::LOG_CATEGORIES
                        .iter()
                        .map(|c| c.0)
                        .collect();
                    format!(
                        "unknown log category \"{name}\" (known: {})",
                        known.join(", ")
                    )
                })?;
            }
            bits
        };
        if on {
            self.flags.fetch_or(bits, Ordering::Relaxed);
        } else {
            self.flags.fetch_and(!bits, Ordering::Relaxed);
        }
        Ok(())
    }
}
