//! The model data of a plant FMU: `resources/model.toml`, or the embedded paper example (59)
//! when the host gives no resource location.

use std::path::{Path, PathBuf};
use ts_model::TsModel;

/// Name of the model file in the FMU's resources folder.
pub const MODEL_FILE: &str = "model.toml";

/// Model data that cannot be used for a plant FMU.
#[derive(Debug, thiserror::Error)]
pub enum DataError {
    #[error("cannot read {}: {source}", path.display())]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error(transparent)]
    Model(#[from] ts_model::file::ModelError),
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
        let path = dir.join(MODEL_FILE);
        // Regular files only, non-blocking, capped: a FIFO must not hang fmi2Instantiate.
        let bytes =
            ts_model::regular_file::read_regular(&path, ts_model::regular_file::MAX_FILE_BYTES)
                .map_err(|source| DataError::Read {
                    path: path.clone(),
                    source,
                })?;
        let text = String::from_utf8(bytes).map_err(|e| DataError::Read {
            path: path.clone(),
            source: std::io::Error::new(std::io::ErrorKind::InvalidData, e),
        })?;
        Self::from_text(&text, &path.display().to_string())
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
