//! The TOML model file and its validation into a [`TsModel`].
//!
//! Format: see `examples/paper.toml`. Every table rejects unknown keys; matrices are lists of
//! rows; sizes follow from the name lists (n_x = states, n_u = inputs, n_y = outputs). Fields in
//! errors use 0-based indices: `rules[1].A` is the second rule.

mod assemble;
mod checks;
mod convert;
mod locate;
mod raw;
mod text;
mod units;

pub use assemble::{MAX_GRID, MAX_POINTS};
pub use checks::{DEFAULT_Y_BOX, MEMBERSHIP_TOL};
pub use text::xml_illegal_char;

use crate::TsModel;
use std::path::Path;

/// A model file that cannot be used, with the field and what is wrong.
#[derive(Debug, thiserror::Error)]
#[error("{file}: {field}: {message}")]
pub struct ModelFileError {
    /// The file, as given.
    pub file: String,
    /// The field, with 0-based indices (`rules[1].A`).
    pub field: String,
    /// What is wrong, with the line where it can be found.
    pub message: String,
}

/// Parse and validate a model file's text; `file` names it in errors.
pub fn parse_model(text: &str, file: &str) -> Result<TsModel, ModelFileError> {
    // Errors found after parsing get the line of their field where it can be found.
    let wrap = |b: convert::Bad| {
        let message = match locate::line_of(text, &b.field) {
            Some(line) => format!("{} (line {line})", b.message),
            None => b.message,
        };
        ModelFileError {
            file: file.into(),
            field: b.field,
            message,
        }
    };
    let raw: raw::RawModel = toml::from_str(text).map_err(|e| toml_error(&e, text, file))?;
    text::check(text).map_err(wrap)?;
    let model = assemble::assemble(raw, text).map_err(wrap)?;
    checks::check(&model).map_err(wrap)?;
    Ok(model)
}

/// Read and validate a model file.
pub fn load_model(path: &Path) -> Result<TsModel, ModelFileError> {
    let file = path.display().to_string();
    let text =
        crate::regular_file::read_regular_to_string(path, crate::regular_file::MAX_FILE_BYTES)
            .map_err(|e| ModelFileError {
                file: file.clone(),
                field: "file".into(),
                message: e.to_string(),
            })?;
    parse_model(&text, &file)
}

/// TOML syntax and serde errors (unknown or missing fields, wrong types), keeping the position.
fn toml_error(e: &toml::de::Error, text: &str, file: &str) -> ModelFileError {
    let msg = e.message().trim().to_string();
    let missing = msg
        .strip_prefix("missing field `")
        .and_then(|m| m.split('`').next())
        .map(str::to_string);
    let field = locate::field_at(text, e.span(), missing.as_deref());
    let message = match e.span() {
        Some(span) => {
            let (line, col) = locate::line_col(text, span.start);
            format!("{msg} (line {line}, column {col})")
        }
        None => msg,
    };
    ModelFileError {
        file: file.into(),
        field,
        message,
    }
}
