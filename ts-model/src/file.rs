//! The TOML model file and its validation into a [`TsModel`].
// TODO(file helper): format, validation, errors naming file and field.

use crate::TsModel;

/// A model file that cannot be used, with the field and what is wrong.
#[derive(Debug, thiserror::Error)]
#[error("{file}: {field}: {message}")]
pub struct ModelError {
    pub file: String,
    pub field: String,
    pub message: String,
}

/// Parse and validate a model file's text; `file` names it in errors.
pub fn parse_model(text: &str, file: &str) -> Result<TsModel, ModelError> {
    let _ = text;
    Err(ModelError { file: file.into(), field: String::new(), message: "not implemented".into() })
}
