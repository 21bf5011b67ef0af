//! design.json: written by `tsfmu design`, read by `tsfmu export` and by the controller FMU.

use serde::{Deserialize, Serialize};

/// Current format version of design.json.
pub const FORMAT: u32 = 1;

/// A dense matrix as a list of rows (readable JSON; rows must have equal length).
pub type Rows = Vec<Vec<f64>>;

/// Where a set of gains came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum GainSource {
    /// Computed by this design: G1, G2 by (32), K_i from the LMIs (55)-(58).
    Designed,
    /// Published with the model (the paper's (63)-(64)).
    Published,
}

/// Everything the observer (31) + controller (34) needs at run time.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerGains {
    /// Designed here or published with the model.
    pub source: GainSource,
    /// G1 (n_x x n_y) of (32).
    pub g1: Rows,
    /// G2 (n_x x n_y) of (32).
    pub g2: Rows,
    /// K_i (n_u x n_x), one per rule, of (34).
    pub k: Vec<Rows>,
    /// alpha of (19).
    pub alpha: f64,
    /// P^21 (n_y x n_y) of (19)-(20).
    pub p21: Rows,
}

/// The design file.
/// A misspelt field is an error, not silently ignored.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DesignFile {
    /// Must equal [`FORMAT`].
    pub format: u32,
    /// Name of the model the design was made for.
    pub model: String,
    /// Digest of the model file text; export refuses a design made for another model.
    pub model_digest: String,
    /// The gains the exported controller uses.
    pub gains: ControllerGains,
    /// The other gain sets (designed and/or published), for comparison runs.
    #[serde(default)]
    pub alternatives: Vec<ControllerGains>,
    /// The design report: each condition with its margin, the paper readings used.
    #[serde(default)]
    pub report: serde_json::Value,
}

impl DesignFile {
    /// `report.certificate.validity.h_max`: the largest communication step the design found
    /// the sampled loop stable for; None when absent, null or not a number.
    pub fn h_max(&self) -> Option<f64> {
        self.report
            .pointer("/certificate/validity/h_max")
            .and_then(serde_json::Value::as_f64)
    }
}

/// 64-bit FNV-1a digest as 16 hex digits: stable across platforms and Rust versions.
pub fn digest(bytes: &[u8]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// The gains published with `model` (the paper's (63)-(64)) as a runtime gain set, or `None`
/// if the file has no complete `[published]` G1, G2, K. alpha is the file's `design.alpha`.
/// The paper publishes no P21; P21 = I is used: for n_y = 1, alpha ||P21|| P21^-1 = alpha for
/// every P21 > 0, so the choice does not matter there.
pub fn published_gains(model: &crate::TsModel) -> Option<ControllerGains> {
    let p = model.published.as_ref()?;
    let rows = |m: &nalgebra::DMatrix<f64>| -> Vec<Vec<f64>> {
        (0..m.nrows())
            .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect())
            .collect()
    };
    if p.k.len() != model.s() {
        return None;
    }
    let ny = model.ny();
    Some(ControllerGains {
        source: GainSource::Published,
        g1: rows(p.g1.as_ref()?),
        g2: rows(p.g2.as_ref()?),
        k: p.k.iter().map(rows).collect(),
        alpha: model.design.alpha,
        p21: (0..ny)
            .map(|i| (0..ny).map(|j| if i == j { 1.0 } else { 0.0 }).collect())
            .collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unknown_field_in_design_file_is_an_error_naming_it() {
        let gains = ControllerGains {
            source: GainSource::Published,
            g1: vec![vec![1.0]],
            g2: vec![vec![1.0]],
            k: vec![vec![vec![1.0]]],
            alpha: 1.0,
            p21: vec![vec![1.0]],
        };
        let file = DesignFile {
            format: FORMAT,
            model: "m".into(),
            model_digest: digest(b"m"),
            gains,
            alternatives: vec![],
            report: serde_json::Value::Null,
        };
        let mut v = serde_json::to_value(&file).unwrap();
        assert!(serde_json::from_value::<DesignFile>(v.clone()).is_ok());
        v["gians"] = serde_json::json!(1);
        let e = serde_json::from_value::<DesignFile>(v)
            .unwrap_err()
            .to_string();
        assert!(e.contains("gians"), "{e}");
    }
}
