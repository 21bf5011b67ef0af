//! The plant FMU's model: the nonlinear plant x' = f(x, u) + R xi, y = C x (1) of a TS model
//! file (default: the paper's (59) with xi = c x2, c = 0.5), classic RK4 with sub-step `dt`.
//!
//! - [`data`]: resources/model.toml, or the embedded paper example without resources.
//! - [`table`]: [`variable_table`] (formerly `describe`), the one function that builds the variable table (FMU and
//!   `tsfmu export`), and [`guid`].
//! - [`model`]: [`PlantFmu`], the `fmi2_export::Model`.
//!
//! Variables: input `u[k]`; outputs `y[j]`, `x[i]` (no direct feedthrough); fixed `x0[i]`,
//! `dt`; the plant's named parameters (tunable).

#![forbid(unsafe_code)]

pub mod data;
pub mod docs;
pub mod kind;
pub mod model;
pub mod table;

pub use data::{DataError, PlantData, MODEL_FILE};
pub use model::PlantFmu;
pub use table::{describe, guid, variable_table, Layout, MODEL_IDENTIFIER, RESERVED};

/// What modelDescription.xml is rendered from (one type for every kind).
pub use model_description::Description;

impl PlantData {
    /// The table of [`variable_table`] with the GUID of [`guid`] filled in.
    pub fn description(&self) -> Result<Description, DataError> {
        let (mut info, variables, _) = variable_table(&self.model)?;
        info.guid = guid(&info, &variables, &self.model_toml).map_err(|e| DataError::Table {
            model: self.model.name.clone(),
            message: e.to_string(),
        })?;
        Ok(Description { info, variables })
    }
}
