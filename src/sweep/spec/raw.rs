//! The TOML schema of SPEC.toml as serde reads it, with its defaults (each table's `Default`,
//! used for the table and for each missing key); `super::parse` checks it field by field.

use serde::Deserialize;
use std::collections::BTreeMap;

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields, default)]
pub(super) struct RawSpec {
    pub(super) fmus: Option<RawFmus>,
    pub(super) export: Option<RawExport>,
    pub(super) run: RawRun,
    pub(super) set: RawSet,
    pub(super) vary: Vec<RawVary>,
    pub(super) sampling: RawSampling,
    pub(super) metrics: RawMetrics,
    pub(super) plots: RawPlots,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(super) struct RawFmus {
    pub(super) plant: String,
    pub(super) controller: RawControllers,
}

#[derive(Deserialize, Debug)]
#[serde(untagged)]
pub(super) enum RawControllers {
    One(String),
    /// label -> path, in the file's order of labels sorted (BTreeMap): labels are the column.
    Many(BTreeMap<String, String>),
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(super) struct RawExport {
    pub(super) model: Option<String>,
    pub(super) gains: Option<Vec<String>>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields, default)]
pub(super) struct RawRun {
    pub(super) step: f64,
    pub(super) stop: f64,
    pub(super) coupling: String,
}

impl Default for RawRun {
    fn default() -> Self {
        RawRun {
            step: 1e-3,
            stop: 10.0,
            coupling: "gauss-seidel".into(),
        }
    }
}

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields, default)]
pub(super) struct RawSet {
    pub(super) plant: BTreeMap<String, f64>,
    pub(super) controller: BTreeMap<String, f64>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(super) struct RawVary {
    pub(super) fmu: String,
    pub(super) name: String,
    pub(super) values: Option<Vec<f64>>,
    pub(super) range: Option<Vec<f64>>,
    pub(super) points: Option<i64>,
    pub(super) distribution: Option<String>,
    pub(super) low: Option<f64>,
    pub(super) high: Option<f64>,
    pub(super) mean: Option<f64>,
    pub(super) std: Option<f64>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields, default)]
pub(super) struct RawSampling {
    pub(super) method: String,
    pub(super) samples: Option<i64>,
    pub(super) seed: u64,
}

impl Default for RawSampling {
    fn default() -> Self {
        RawSampling {
            method: "grid".into(),
            samples: None,
            seed: 0,
        }
    }
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields, default)]
pub(super) struct RawMetrics {
    pub(super) tolerance: f64,
    pub(super) settling_band: f64,
    pub(super) sliding_tolerance: f64,
    pub(super) region: Option<Vec<[f64; 2]>>,
}

impl Default for RawMetrics {
    fn default() -> Self {
        RawMetrics {
            tolerance: 1e-3,
            settling_band: 0.02,
            sliding_tolerance: 1e-6,
            region: None,
        }
    }
}

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
pub(super) struct RawPlots {
    pub(super) map: Option<[String; 2]>,
    pub(super) panels: Option<String>,
    pub(super) title: Option<String>,
}
