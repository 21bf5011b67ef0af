//! TS models of the paper and their runtime: everything an FMU needs, nothing that needs BLAS.
//!
//! - [`file`]: the TOML model file (serde) and its validation into a [`TsModel`].
//! - [`expr`]: expressions in model files, compiled once, evaluated without allocation.
//! - [`model`]: the validated TS model (2): rules (A_i, B_i), C, R, memberships h_i(z), plant f(x, u),
//!   and the [`Schedule`] y -> z(y), h(z), A_z, B_z every run-time use shares.
//! - [`region`]: the region grid the file checks, psi and the bounds sample.
//! - [`design_file`]: the design.json written by `tsfmu design` and read by the export and the FMUs.
//! - [`regular_file`]: reading model and design files without blocking (regular files only, size cap).
//! - [`psi`]: the model error psi (3) of the TS model against the plant, on the region grid.
//! - [`runtime`]: observer (31) with injection (19), controller (34), plant integration.
//! - [`units`]: the units of the model's variables (`[units]`).
//!
//! Dependencies inside the crate run one way: `file -> {model, region, expr}`,
//! `psi -> {model, region}`, `runtime -> {model, design_file}`, `model -> expr`.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod design_file;
pub mod expr;
pub mod file;
pub mod model;
pub mod psi;
pub mod region;
pub mod regular_file;
pub mod runtime;
#[cfg(feature = "synthetic")]
pub mod synthetic;
pub mod units;

pub use model::{Schedule, TsModel};

/// The paper's example (59)-(62), embedded as the default model.
pub const PAPER_EXAMPLE_TOML: &str = include_str!("../../examples/paper.toml");

/// The paper's example (59)-(62), parsed from the embedded `examples/paper.toml`.
pub fn paper_example() -> TsModel {
    file::parse_model(PAPER_EXAMPLE_TOML, "examples/paper.toml")
        .expect("the embedded paper example is valid")
}

impl TsModel {
    /// The paper's example: the same as [`paper_example`], kept for the callers in other crates
    /// (design, bench, the CLI); new code calls [`paper_example`].
    pub fn paper() -> TsModel {
        paper_example()
    }
}
