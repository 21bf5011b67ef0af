//! What `tsfmu export` asks of an FMU kind's model crate, so that packaging one more kind needs
//! no code outside its folder: build.rs's `FMUS` names the type that implements [`FmuPackage`].

use crate::{ModelInfo, ScalarVariable};

/// The files `tsfmu export` was given (or chose), as text and bytes with the names used in errors.
#[derive(Debug, Clone, Copy)]
pub struct ExportInputs<'a> {
    /// The model file's text.
    pub model_toml: &'a str,
    /// How errors name the model file.
    pub model_origin: &'a str,
    /// The design file's bytes.
    pub design_json: &'a [u8],
    /// How errors name the design file.
    pub design_origin: &'a str,
}

/// Whether a kind has an FMU for the inputs.
#[derive(Debug, Clone)]
pub enum Exported<T> {
    /// The kind's data, ready to package.
    Ready(T),
    /// No FMU of this kind for these inputs, and why (a sentence without the final stop,
    /// e.g. "model m has no [plant] section").
    Absent(String),
}

/// One FMU kind's data as `tsfmu export` packages it: modelDescription.xml from
/// [`FmuPackage::table`], documentation/index.html from [`FmuPackage::intro`] and
/// [`FmuPackage::READINGS`], `resources/` from [`FmuPackage::resources`].
pub trait FmuPackage: Sized {
    /// The modelIdentifier, the cdylib's `[lib] name`.
    const MODEL_IDENTIFIER: &'static str;
    /// The reading of the paper the FMU implements, one list item each (plain text).
    const READINGS: &'static [&'static str];
    /// Why the inputs or the table cannot make an FMU.
    type Error: std::error::Error + Send + Sync + 'static;
    /// The kind's data from the export's inputs.
    fn from_inputs(inputs: &ExportInputs) -> Result<Exported<Self>, Self::Error>;
    /// The model info with its GUID and the variable table.
    fn table(&self) -> Result<(ModelInfo, Vec<ScalarVariable>), Self::Error>;
    /// The documentation's opening paragraph (HTML); text from the inputs goes through `escape`.
    fn intro(&self, escape: fn(&str) -> String) -> String;
    /// The files of `resources/` (name, bytes), in archive order.
    fn resources(&self) -> Vec<(&'static str, Vec<u8>)>;
}
