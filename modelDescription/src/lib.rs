//! FMI 2.0 variable tables and the modelDescription.xml rendered from them.
//!
//! A model describes its variables once as a `Vec<ScalarVariable>`; the same table drives the
//! fmi2-export layer (value arrays, settable checks) and [`render`] (the XML), and
//! [`model_guid`] derives the GUID both sides agree on. The FMI rules about one variable are in
//! one place (`rules.rs`: [`legal_pair`], [`allowed_initials`], [`settable`], ...).
#![forbid(unsafe_code)]
#![warn(missing_docs)]

mod guid;
mod info;
mod kind;
mod names;
mod render;
mod rules;
mod structure;
pub mod units;
mod validate;
mod variable;

pub use guid::{guid, hash128, model_guid, GUID_PLACEHOLDER};
pub use info::{
    BaseUnit, CoSimulationCapabilities, DefaultExperiment, DisplayUnit, LogCategory, ModelInfo,
    NamingConvention, Unit, LOG_CATEGORIES,
};
pub use kind::{tsfmu_model_info, Description, ExportInputs, Exported, FmuPackage};
pub use render::{escape_attr, format_f64, render};
pub use rules::{
    allowed_initials, is_initial_known, is_initial_unknown, is_output_known, legal_pair, settable,
    Settable,
};
pub use structure::{ModelStructure, Unknown};
pub use validate::{validate, validate_variables, Problem, ValidationErrors};
pub use variable::{
    matrix_name, matrix_names, vector_name, BaseType, Causality, Initial, IntegerAttrs, Kind,
    RealAttrs, ScalarVariable, Start, Variability,
};
