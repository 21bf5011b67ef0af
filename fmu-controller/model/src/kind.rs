//! The controller as `tsfmu export` packages it ([`FmuPackage`]).
//!
//! Every method `#[inline]` (like `docs`): only `tsfmu export` compiles them, so the FMU binary,
//! which links this crate too, stays byte for byte what it was without this module.

use crate::{docs, ControllerData, DataError, DESIGN_FILE, MODEL_FILE, MODEL_IDENTIFIER};
use model_description::{ExportInputs, Exported, FmuPackage, ModelInfo, ScalarVariable};

impl FmuPackage for ControllerData {
    const MODEL_IDENTIFIER: &'static str = MODEL_IDENTIFIER;
    const READINGS: &'static [&'static str] = &docs::READINGS;
    type Error = DataError;

    #[inline]
    fn from_inputs(i: &ExportInputs) -> Result<Exported<Self>, DataError> {
        let data = ControllerData::from_bytes(
            i.model_toml,
            i.model_origin,
            i.design_json,
            i.design_origin,
        )?;
        Ok(Exported::Ready(data))
    }

    #[inline]
    fn table(&self) -> Result<(ModelInfo, Vec<ScalarVariable>), DataError> {
        self.description().map(|d| (d.info, d.variables))
    }

    #[inline]
    fn intro(&self, escape: fn(&str) -> String) -> String {
        docs::intro(self, escape)
    }

    #[inline]
    fn resources(&self) -> Vec<(&'static str, Vec<u8>)> {
        vec![
            (MODEL_FILE, self.model_toml.as_bytes().to_vec()),
            (DESIGN_FILE, self.design_json.clone()),
        ]
    }
}
