//! The export layer called as a host would, through the C symbols of a test model (`common`):
//! instantiation, call order, arguments and stepping (`lifecycle`); fmi2FreeInstance during a call
//! and calls from two threads (`registry`); panics, logging, threads and
//! the exported symbol set (`robustness`); fmi2Reset and FMU states (`state`). One test binary,
//! so that the shared model and host need no `#[path]` and no `allow(dead_code)`.
// The logger shim of fmi2-testkit needs the SysV x86-64 or AAPCS64 (Linux) convention.
#![cfg(not(target_vendor = "apple"))]

mod common;
mod lifecycle;
mod registry;
mod robustness;
mod state;
