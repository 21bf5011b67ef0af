//! The controller FMU's model: the sliding-mode observer (31) with injection (19) and the fuzzy
//! controller (34) of `ts_model::runtime`, described for the fmi2-export layer.
//!
//! - [`data`]: model.toml + design.json from the FMU's resources (or the embedded paper example
//!   with its published gains when the host gives no resource location), cross-checked.
//! - [`table`]: [`variable_table`] (formerly `describe`), the one function that builds the variable table, for the FMU at
//!   fmi2Instantiate and for `tsfmu export`; [`guid`] from the table and the data bytes.
//! - [`model`]: [`ControllerFmu`], the `fmi2_export::Model`.
//!
//! Variables: inputs `y[j]`; outputs `u[k]` (direct feedthrough from y through z), `x_hat[i]`,
//! `e_y[j]`; tunable `G1`, `G2`, `K1..Ks`, `alpha`, `P21`, `injection`; fixed `x_hat0`, `dt`, `eps`.

#![forbid(unsafe_code)]

pub mod data;
pub mod docs;
pub mod kind;
pub mod model;
pub mod table;

pub use data::{
    check_design, design_json, published_design, ControllerData, DataError, DigestMismatch,
    DESIGN_FILE, MODEL_FILE,
};
/// The 34 FMI 2.0 functions the FMU binaries export (for checks of a built binary).
pub use fmi2_export::FUNCTION_NAMES;
pub use model::ControllerFmu;
pub use table::{describe, guid, injection_codes, variable_table, Layout, MODEL_IDENTIFIER};

/// What modelDescription.xml is rendered from (one type for every kind).
pub use model_description::Description;

impl ControllerData {
    /// The table of [`variable_table`] with the GUID of [`guid`] filled in.
    pub fn description(&self) -> Result<Description, DataError> {
        let (mut info, variables) = variable_table(&self.model, self.gains())?;
        info.guid = guid(&info, &variables, &self.model_toml, &self.design_json).map_err(|e| {
            DataError::Table {
                model: self.model.name.clone(),
                message: e.to_string(),
            }
        })?;
        Ok(Description { info, variables })
    }
}
