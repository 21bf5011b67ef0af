//! The one FMI 2.0 co-simulation export layer.
//!
//! A model implements [`Model`] (its variable table, the GUID it expects and its dynamics); the
//! FMU crate says `fmi2_export::export_fmi2!(MyModel);` once, which defines all 34 FMI 2.0
//! common and co-simulation C functions, each a one-line call into [`shim`]. The layer owns the
//! value arrays ([`Values`]), checks every call against the state machine and the table, never
//! lets a panic reach the host, and implements FMU state get/set/serialize generically.
//!
//! One call, from the C symbol to the model (README.md has the same list):
//! 1. `fmi2DoStep` ([`export_fmi2!`], `export.rs`) calls
//! 2. [`shim::do_step`] (`shim/step.rs`: the function's arguments and rules), which runs its body
//!    through
//! 3. `guard::call` (`guard.rs`: live-instance lookup, re-entrance bound, lock, state mask,
//!    catch_unwind, logging of failures), which hands the locked instance to the body, which calls
//! 4. [`Model::do_step`] (the model crate).
//!
//! See README.md for what each misuse returns. Only this crate of the workspace has `unsafe`.
#![deny(unsafe_op_in_unsafe_fn)]

mod clock;
mod export;
mod fail;
mod fmustate;
mod guard;
mod host;
mod instance;
mod mode;
mod model;
mod registry;
pub mod shim;
mod status;
mod uri;
mod values;

pub use export::FUNCTION_NAMES;
pub use fmi_sys::fmi2 as sys;
pub use mode::Mode;
pub use model::{Model, ModelError, StepOutcome};
pub use model_description;
pub use status::Status;
pub use uri::resource_path;
pub use values::Values;

/// Hooks for test hosts (the `testing` feature): what they need to build inputs the layer must
/// refuse, without a second copy of the layer's formats.
#[cfg(feature = "testing")]
pub mod testing {
    /// Recomputes the checksum that ends serialized FMU state bytes, after an edit (the bytes
    /// then pass the checksum test, so what is checked next is the edited content).
    pub fn reseal(bytes: &mut [u8]) {
        crate::fmustate::reseal(bytes)
    }
}
