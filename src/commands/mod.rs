//! The CLI commands, one module each; `src/main.rs` only parses and dispatches.

mod certified;
pub mod design;
pub mod export;
pub mod fig1;
pub mod simulate;
pub mod sweep;

pub use crate::load_model;
