//! The CLI commands, one module each; `src/main.rs` only parses and dispatches.

mod certified;
pub mod design;
pub mod export;
pub mod fig1;
pub mod simulate;
pub mod sweep;

use anyhow::Result;
use std::path::PathBuf;

/// Read a model file, or the embedded paper example when none is given.
pub fn load_model(path: Option<&PathBuf>) -> Result<ts_model::TsModel> {
    match path {
        None => Ok(ts_model::TsModel::paper()),
        Some(p) => {
            // Regular files only, non-blocking, capped: a FIFO must not make tsfmu wait.
            let text = ts_model::regular_file::read_regular_to_string(
                p,
                ts_model::regular_file::MAX_FILE_BYTES,
            )
            .map_err(|e| anyhow::anyhow!("cannot read model file {}: {e}", p.display()))?;
            Ok(ts_model::file::parse_model(
                &text,
                &p.display().to_string(),
            )?)
        }
    }
}
