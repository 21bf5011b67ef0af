//! The FMU kinds tsfmu exports and their linux64 binaries. The list comes from build.rs
//! (`FMUS`, the only one), which builds each binary and writes `OUT_DIR/fmu_binaries.rs`.

use anyhow::{anyhow, Result};

/// One FMU kind: the cdylib's name (= the modelIdentifier) and its embedded binary.
#[derive(Clone, Copy, Debug)]
pub struct FmuKind {
    pub model_identifier: &'static str,
    pub binary: &'static [u8],
}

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
        assert_eq!(
            super::identifiers(),
            [
                controller_model::MODEL_IDENTIFIER,
                plant_model::MODEL_IDENTIFIER
            ]
        );
        assert!(super::binary("tsfmu_other").is_err());
        for k in super::FMU_KINDS {
            assert_eq!(&k.binary[..4], b"\x7fELF", "{}", k.model_identifier);
        }
    }
}
