//! The TOML schema of SPEC.toml as serde reads it, with its defaults; `super::parse` checks it
//! field by field.

use serde::Deserialize;
use std::collections::BTreeMap;

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
pub(super) struct RawSpec {
    pub(super) fmus: Option<RawFmus>,
    pub(super) export: Option<RawExport>,
    #[serde(default)]
    pub(super) run: RawRun,
    #[serde(default)]
    pub(super) set: RawSet,
    #[serde(default)]
    pub(super) vary: Vec<RawVary>,
    #[serde(default)]
    pub(super) sampling: RawSampling,
    #[serde(default)]
    pub(super) metrics: RawMetrics,
    #[serde(default)]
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
#[serde(deny_unknown_fields)]
pub(super) struct RawRun {
    #[serde(default = "default_step")]
    pub(super) step: f64,
    #[serde(default = "default_stop")]
    pub(super) stop: f64,
    #[serde(default = "default_coupling")]
    pub(super) coupling: String,
}

fn default_step() -> f64 {
    1e-3
}
fn default_stop() -> f64 {
    10.0
}
fn default_coupling() -> String {
    "gauss-seidel".into()
}

impl Default for RawRun {
    fn default() -> Self {
        RawRun {
            step: default_step(),
            stop: default_stop(),
            coupling: default_coupling(),
        }
    }
}

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
pub(super) struct RawSet {
    #[serde(default)]
    pub(super) plant: BTreeMap<String, f64>,
    #[serde(default)]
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
#[serde(deny_unknown_fields)]
pub(super) struct RawSampling {
    #[serde(default = "default_method")]
    pub(super) method: String,
    pub(super) samples: Option<i64>,
    #[serde(default)]
    pub(super) seed: u64,
}

fn default_method() -> String {
    "grid".into()
}

impl Default for RawSampling {
    fn default() -> Self {
        RawSampling {
            method: default_method(),
            samples: None,
            seed: 0,
        }
    }
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(super) struct RawMetrics {
    #[serde(default = "default_tolerance")]
    pub(super) tolerance: f64,
    #[serde(default = "default_band")]
    pub(super) settling_band: f64,
    #[serde(default = "default_sliding")]
    pub(super) sliding_tolerance: f64,
    pub(super) region: Option<Vec<[f64; 2]>>,
}

fn default_tolerance() -> f64 {
    1e-3
}
fn default_band() -> f64 {
    0.02
}
fn default_sliding() -> f64 {
    1e-6
}

impl Default for RawMetrics {
    fn default() -> Self {
        RawMetrics {
            tolerance: default_tolerance(),
            settling_band: default_band(),
            sliding_tolerance: default_sliding(),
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
