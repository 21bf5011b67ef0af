//! The FMU kinds tsfmu exports and their linux64 binaries. The list comes from build.rs
//! (`FMUS`, the only one), which builds each binary and writes `OUT_DIR/fmu_binaries.rs`.

use super::fmu::Packaged;
use anyhow::{anyhow, Result};
use model_description::ExportInputs;

/// One FMU kind: the cdylib's name (= the modelIdentifier), the archive's file stem (the
/// package folder without `fmu-`), its embedded binary and how its model crate packages it.
#[derive(Clone, Copy, Debug)]
pub struct FmuKind {
    pub model_identifier: &'static str,
    pub file_stem: &'static str,
    pub binary: &'static [u8],
    /// `MODEL_IDENTIFIER` of the model crate's `FmuPackage` (must be `model_identifier`).
    pub model_crate_identifier: &'static str,
    /// [`super::fmu::package_kind`] for the model crate's type: inputs, binary, binaries of
    /// other platforms -> the .fmu bytes, or why this kind has none for the inputs.
    pub package: PackageFn,
}

/// Inputs, the embedded binary, binaries of other platforms (archive name, bytes) -> the .fmu.
pub type PackageFn = fn(&ExportInputs, &[u8], Vec<(String, Vec<u8>)>) -> Result<Packaged>;

include!(concat!(env!("OUT_DIR"), "/fmu_binaries.rs"));

/// The model identifiers of every kind, in build.rs's order.
pub fn identifiers() -> Vec<&'static str> {
    FMU_KINDS.iter().map(|k| k.model_identifier).collect()
}

/// The embedded linux64 binary of the FMU kind `model_identifier`.
pub fn binary(model_identifier: &str) -> Result<&'static [u8]> {
    FMU_KINDS
        .iter()
        .find(|k| k.model_identifier == model_identifier)
        .map(|k| k.binary)
        .ok_or_else(|| {
            anyhow!(
                "no FMU binary for model identifier {model_identifier} (built: {})",
                identifiers().join(", ")
            )
        })
}

/// The controller FMU's binary.
pub fn controller() -> &'static [u8] {
    binary(controller_model::MODEL_IDENTIFIER).expect("build.rs builds the controller FMU")
}

/// The plant FMU's binary.
pub fn plant() -> &'static [u8] {
    binary(plant_model::MODEL_IDENTIFIER).expect("build.rs builds the plant FMU")
}

#[cfg(test)]
mod tests {
    #[test]
    fn every_model_crate_has_its_binary_and_nothing_else_is_built() {
        let ids = super::identifiers();
        assert!(ids.contains(&controller_model::MODEL_IDENTIFIER));
        assert!(ids.contains(&plant_model::MODEL_IDENTIFIER));
        for (i, k) in super::FMU_KINDS.iter().enumerate() {
            assert_eq!(k.model_identifier, k.model_crate_identifier);
            assert!(!ids[..i].contains(&k.model_identifier), "{ids:?}");
            assert_eq!(&k.binary[..4], b"\x7fELF", "{}", k.model_identifier);
        }
        assert!(super::binary("tsfmu_other").is_err());
    }
}
