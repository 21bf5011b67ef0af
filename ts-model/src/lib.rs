//! TS models of the paper and their runtime: everything an FMU needs, nothing that needs BLAS.
//!
//! - [`file`]: the TOML model file (serde) and its validation into a [`TsModel`].
//! - [`expr`]: expressions in model files, compiled once, evaluated without allocation.
//! - [`model`]: the validated TS model (2): rules (A_i, B_i), C, R, memberships h_i(z), plant f(x, u).
//! - [`design_file`]: the design.json written by `tsfmu design` and read by the export and the FMUs.
//! - [`regular_file`]: reading model and design files without blocking (regular files only, size cap).
//! - [`psi`]: the model error psi (3) of the TS model against the plant, on the region grid.
//! - [`runtime`]: observer (31) with injection (19), controller (34), plant integration.

pub mod design_file;
pub mod expr;
pub mod file;
pub mod model;
pub mod psi;
pub mod regular_file;
pub mod runtime;
#[cfg(feature = "synthetic")]
pub mod synthetic;

pub use model::TsModel;

/// The paper's example (59)-(62), embedded as the default model.
pub const PAPER_EXAMPLE_TOML: &str = include_str!("../../examples/paper.toml");
