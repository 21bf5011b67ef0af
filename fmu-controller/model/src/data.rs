//! The model data of a controller FMU: `resources/model.toml` and `resources/design.json`, or,
//! without resources, the embedded paper example with its published gains (63)-(64).

use std::path::Path;
use ts_model::design_file::{digest, ControllerGains, DesignFile, FORMAT};
use ts_model::regular_file::{read_resource, read_resource_text, ReadError};
use ts_model::runtime::closed_loop::published_gains;
use ts_model::runtime::{ObserverController, ParamError};
use ts_model::TsModel;

/// Name of the model file in the FMU's resources folder.
pub const MODEL_FILE: &str = "model.toml";
/// Name of the design file in the FMU's resources folder.
pub const DESIGN_FILE: &str = "design.json";

/// Model data that cannot be used; each names the file and the problem.
#[derive(Debug, thiserror::Error)]
pub enum DataError {
    #[error(transparent)]
    Read(#[from] ReadError),
    #[error(transparent)]
    Model(#[from] ts_model::file::ModelFileError),
    #[error("{origin}: not a design file: {message}")]
    Design { origin: String, message: String },
    #[error("{origin}: design file format {got}, this tsfmu reads format {expected}")]
    Format {
        origin: String,
        got: u32,
        expected: u32,
    },
    #[error("{0}")]
    Digest(Box<DigestMismatch>),
    #[error("{origin}: the gains do not fit model {model}: {source}")]
    Gains {
        origin: String,
        model: String,
        source: ParamError,
    },
    #[error("model {model}: {message}")]
    Table { model: String, message: String },
}

/// A design file made for another model file than the one it is paired with.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DigestMismatch {
    pub origin: String,
    pub design_model: String,
    pub design_digest: String,
    pub model_origin: String,
    pub model: String,
    pub model_digest: String,
}

impl std::fmt::Display for DigestMismatch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} was made for model {:?} (digest {}), but {} (model {:?}) has digest {}: \
             run `tsfmu design` on this model file",
            self.origin,
            self.design_model,
            self.design_digest,
            self.model_origin,
            self.model,
            self.model_digest
        )
    }
}

/// A validated pair of model file and design file, with the exact bytes the GUID is made of.
#[derive(Debug, Clone)]
pub struct ControllerData {
    pub model: TsModel,
    pub design: DesignFile,
    /// The model file text (shipped as resources/model.toml).
    pub model_toml: String,
    /// The design file bytes (shipped as resources/design.json).
    pub design_json: Vec<u8>,
}

impl ControllerData {
    /// Parses and cross-checks both files: design format, the design's model digest against the
    /// model text, and the gains' shapes and values against the model. `*_origin` name the files
    /// in errors.
    pub fn from_bytes(
        model_toml: &str,
        model_origin: &str,
        design_json: &[u8],
        design_origin: &str,
    ) -> Result<ControllerData, DataError> {
        let model = ts_model::file::parse_model(model_toml, model_origin)?;
        let design: DesignFile =
            serde_json::from_slice(design_json).map_err(|e| DataError::Design {
                origin: design_origin.to_string(),
                message: e.to_string(),
            })?;
        check_design(&model, model_origin, &design, design_origin)?;
        Ok(ControllerData {
            model,
            design,
            model_toml: model_toml.to_string(),
            design_json: design_json.to_vec(),
        })
    }

    /// Reads `dir/model.toml` and `dir/design.json`.
    pub fn from_resources(dir: &Path) -> Result<ControllerData, DataError> {
        let model_toml = read_resource_text(dir, MODEL_FILE)?;
        let design_json = read_resource(dir, DESIGN_FILE)?;
        Self::from_bytes(
            &model_toml,
            &dir.join(MODEL_FILE).display().to_string(),
            &design_json,
            &dir.join(DESIGN_FILE).display().to_string(),
        )
    }

    /// The paper example with its published gains: what an FMU instantiated without a resource
    /// location runs, and what `tsfmu export` ships for the default model.
    pub fn paper_default() -> ControllerData {
        let model = TsModel::paper();
        let design = published_design(&model).expect("the paper example publishes its gains");
        let design_json = design_json(&design);
        ControllerData::from_bytes(
            ts_model::PAPER_EXAMPLE_TOML,
            "examples/paper.toml",
            &design_json,
            "the built-in design (published gains)",
        )
        .expect("the built-in paper design is consistent")
    }

    /// From the resources folder, or [`ControllerData::paper_default`] without one.
    pub fn load(resources: Option<&Path>) -> Result<ControllerData, DataError> {
        match resources {
            Some(dir) => Self::from_resources(dir),
            None => Ok(Self::paper_default()),
        }
    }

    pub fn gains(&self) -> &ControllerGains {
        &self.design.gains
    }
}

/// Format, digest and gains of `design` against `model`.
pub fn check_design(
    model: &TsModel,
    model_origin: &str,
    design: &DesignFile,
    design_origin: &str,
) -> Result<(), DataError> {
    if design.format != FORMAT {
        return Err(DataError::Format {
            origin: design_origin.to_string(),
            got: design.format,
            expected: FORMAT,
        });
    }
    let model_digest = digest(model.source.as_bytes());
    if design.model_digest != model_digest {
        return Err(DataError::Digest(Box::new(DigestMismatch {
            origin: design_origin.to_string(),
            design_model: design.model.clone(),
            design_digest: design.model_digest.clone(),
            model_origin: model_origin.to_string(),
            model: model.name.clone(),
            model_digest,
        })));
    }
    ObserverController::new(model, &design.gains).map_err(|source| DataError::Gains {
        origin: design_origin.to_string(),
        model: model.name.clone(),
        source,
    })?;
    Ok(())
}

/// A design file holding the model's published gains (no design run), or `None` if the model
/// publishes no complete G1, G2, K. P21 = I (the paper publishes none; see `published_gains`).
pub fn published_design(model: &TsModel) -> Option<DesignFile> {
    let gains = published_gains(model)?;
    Some(DesignFile {
        format: FORMAT,
        model: model.name.clone(),
        model_digest: digest(model.source.as_bytes()),
        gains,
        alternatives: Vec::new(),
        report: serde_json::json!({
            "gains": "published",
            "note": "the model file's [published] G1, G2, K with alpha = design.alpha and \
                     P21 = I; no design was run, nothing was certified",
        }),
    })
}

/// The canonical bytes of a design file (pretty JSON and a final newline), deterministic.
pub fn design_json(design: &DesignFile) -> Vec<u8> {
    let mut s = serde_json::to_string_pretty(design).expect("a DesignFile serialises");
    s.push('\n');
    s.into_bytes()
}
