//! The model data of a plant FMU: `resources/model.toml`, or the embedded paper example (59)
//! when the host gives no resource location.

use std::path::Path;
use ts_model::regular_file::{read_resource_text, ReadError};
use ts_model::TsModel;

/// Name of the model file in the FMU's resources folder.
pub const MODEL_FILE: &str = "model.toml";

/// Model data that cannot be used for a plant FMU.
#[derive(Debug, thiserror::Error)]
pub enum DataError {
    #[error(transparent)]
    Read(#[from] ReadError),
    #[error(transparent)]
    Model(#[from] ts_model::file::ModelFileError),
    #[error("model {model}: {message}")]
    Table { model: String, message: String },
}

/// A parsed model file with its exact text (the GUID is made of it).
#[derive(Debug, Clone)]
pub struct PlantData {
    pub model: TsModel,
    pub model_toml: String,
}

impl PlantData {
    pub fn from_text(model_toml: &str, origin: &str) -> Result<PlantData, DataError> {
        Ok(PlantData {
            model: ts_model::file::parse_model(model_toml, origin)?,
            model_toml: model_toml.to_string(),
        })
    }

    /// Reads `dir/model.toml`.
    pub fn from_resources(dir: &Path) -> Result<PlantData, DataError> {
        let text = read_resource_text(dir, MODEL_FILE)?;
        Self::from_text(&text, &dir.join(MODEL_FILE).display().to_string())
    }

    /// The paper's plant (59), as embedded in ts-model.
    pub fn paper_default() -> PlantData {
        Self::from_text(ts_model::PAPER_EXAMPLE_TOML, "examples/paper.toml")
            .expect("the embedded paper example is valid")
    }

    /// From the resources folder, or [`PlantData::paper_default`] without one.
    pub fn load(resources: Option<&Path>) -> Result<PlantData, DataError> {
        match resources {
            Some(dir) => Self::from_resources(dir),
            None => Ok(Self::paper_default()),
        }
    }
}
