//! The plant as `tsfmu export` packages it ([`FmuPackage`]): only for a model with a `[plant]`.
//!
//! Every method `#[inline]` (like `docs`): only `tsfmu export` compiles them, so the FMU binary,
//! which links this crate too, stays byte for byte what it was without this module.

use crate::{docs, DataError, PlantData, MODEL_FILE, MODEL_IDENTIFIER};
use model_description::{ExportInputs, Exported, FmuPackage, ModelInfo, ScalarVariable};

impl FmuPackage for PlantData {
    const MODEL_IDENTIFIER: &'static str = MODEL_IDENTIFIER;
    const READINGS: &'static [&'static str] = &docs::READINGS;
    type Error = DataError;

    #[inline]
    fn from_inputs(i: &ExportInputs) -> Result<Exported<Self>, DataError> {
        let data = PlantData::from_text(i.model_toml, i.model_origin)?;
        Ok(match data.model.plant {
            Some(_) => Exported::Ready(data),
            None => Exported::Absent(format!("model {} has no [plant] section", data.model.name)),
        })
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
        vec![(MODEL_FILE, self.model_toml.as_bytes().to_vec())]
    }
}
