//! The one in-process FMI 2.0 test host of the workspace, for the FMUs built on `fmi2-export`.
//!
//! - [`Api`] (the 34 functions of one FMU crate as pointers, [`fmi_api!`]) and [`Inst`] (one
//!   instance with a recording [`Sink`] behind the one logger shim of [`logger`]);
//! - [`Target`]: an FMU under test with its variable table; [`misuse`] runs
//!   `tests/reliability/MISUSE.md` on it, [`checks`] the numerical, thread and FMU-state checks,
//!   and [`reliability_suite!`] makes the test functions of both in one line per FMU;
//! - [`state_bytes`]: edits of serialized FMU states that stay valid for the checksum;
//! - [`alloc`]: a counting global allocator for "no allocation per step" tests;
//! - [`shim_host`]: instances driven through the generic shims (several models in one binary).
//!
//! Calls are raw, so that NULL pointers, wrong call orders and damaged bytes can be tried.

// FMU state and component pointers are looked up by the layer in its own registries before any
// use, so passing any value is safe: the methods taking them need not be `unsafe`.
#![allow(clippy::not_unsafe_ptr_arg_deref)]

pub mod alloc;
pub mod api;
pub mod checks;
pub mod files;
pub mod inst;
pub mod logger;
pub mod misuse;
pub mod shim_host;
pub mod state_bytes;
pub mod suite;
pub mod target;

pub use api::{assert_fmi2_functions, status_name, Api, DISCARD, ERROR, FATAL, OK, WARNING};
pub use files::{
    assert_instantiate_refused, assert_resource_refused, assert_unchanged, file_uri,
    instantiate_on, mkfifo, one_line, snapshot, temp_dir, warning_lines, write_edited,
};
pub use fmi2_export;
pub use inst::{Callbacks, Inst, UNWRITTEN_BITS};
pub use logger::{Msg, Sink};
pub use target::{Target, Ty, Var};
