//! The generic body of each FMI 2.0 function; `export_fmi2!` defines the C symbols as one-line
//! calls into these. Grouped as the FMI 2.0 standard groups them: [`lifecycle`] (2.1.5-2.1.6,
//! 4.2.1), [`variables`] (2.1.7), [`fmu_state`] (2.1.8), [`unsupported`] (2.1.9, 4.2.1),
//! [`step`] (4.2.2) and [`status`] (4.2.3).
//!
//! # Safety
//!
//! Every function here is `unsafe` because it trusts the host's pointers as far as FMI 2.0
//! requires, and no further:
//! - the component `c` may be anything (NULL, freed, of another FMU, never issued): it is looked
//!   up in the registry of live instances and never read through;
//! - array arguments (`vr[]`, `value[]`, `categories[]`, `serializedState`) must be NULL or
//!   point to at least `nvr` / `nCategories` / `size` valid elements (NULL with a non-zero
//!   length is refused; a shorter array breaks the FMI contract and cannot be detected);
//! - out-pointers (`value`, `size`, `FMUstate`) must be NULL (refused) or writable;
//! - strings (`instanceName`, `fmuGUID`, `fmuResourceLocation`, category names, String values)
//!   must be NULL or NUL-terminated;
//! - `functions` must be NULL or point to an `fmi2CallbackFunctions` whose `logger` stays
//!   callable and whose `componentEnvironment` stays valid while the instance lives;
//! - FMU state pointers are checked against the instance's own set before they are used.
// One `# Safety` section for the module instead of 34 copies of it:
#![allow(clippy::missing_safety_doc)]

pub mod fmu_state;
pub mod lifecycle;
pub mod status;
pub mod step;
pub mod unsupported;
pub mod variables;

pub use fmu_state::*;
pub use lifecycle::*;
pub use status::*;
pub use step::*;
pub use unsupported::*;
pub use variables::*;

use crate::guard::{bad, Fail};

/// Refuses a NULL pointer argument, naming it.
fn non_null<T>(p: *const T, what: &str) -> Result<(), Fail> {
    if p.is_null() {
        Err(bad(format!("argument {what} is NULL")))
    } else {
        Ok(())
    }
}
