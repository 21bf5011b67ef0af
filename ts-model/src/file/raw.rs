//! The model file as serde reads it. Matrices stay `toml::Value` so that their errors can name
//! the entry (ragged rows, non-numbers, NaN) and the expected size.

use crate::model::{Bounds, Objective};
use serde::Deserialize;
use std::collections::BTreeMap;
use toml::Value;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawModel {
    pub name: String,
    #[serde(default)]
    pub description: String,
    pub states: Vec<String>,
    pub inputs: Vec<String>,
    pub outputs: Vec<String>,
    #[serde(rename = "C")]
    pub c: Value,
    #[serde(rename = "R")]
    pub r: Value,
    /// Optional: a model whose memberships are constants needs no premise variables.
    #[serde(default)]
    pub premise: RawPremise,
    pub rules: Vec<RawRule>,
    pub plant: Option<RawPlant>,
    pub bounds: Bounds,
    pub design: RawDesign,
    pub published: Option<RawPublished>,
    pub region: Option<RawRegion>,
    /// Optional: units of states, inputs, outputs and plant parameters (`units.rs`).
    pub units: Option<toml::Table>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawPremise {
    pub names: Vec<String>,
    pub expressions: Vec<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawRule {
    #[serde(rename = "A")]
    pub a: Value,
    #[serde(rename = "B")]
    pub b: Value,
    pub membership: String,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawPlant {
    pub f: Vec<String>,
    #[serde(default)]
    pub xi: Vec<String>,
    /// Sorted by name: this is the order of the parameters after states and inputs.
    #[serde(default)]
    pub parameters: BTreeMap<String, f64>,
    pub x0: Vec<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawDesign {
    /// "mean" (62) or a table { A, B }.
    #[serde(default = "mean")]
    pub dominant: Value,
    #[serde(rename = "As")]
    pub a_s: Value,
    pub lambda: f64,
    pub alpha: f64,
    #[serde(default = "min_gain")]
    pub objective: Objective,
}

fn mean() -> Value {
    Value::String("mean".into())
}

fn min_gain() -> Objective {
    Objective::MinGain
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawPublished {
    #[serde(rename = "G1")]
    pub g1: Option<Value>,
    #[serde(rename = "G2")]
    pub g2: Option<Value>,
    #[serde(rename = "K")]
    pub k: Value,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawRegion {
    pub x: Value,
    pub u: Value,
    #[serde(default = "default_points")]
    pub points: i64,
}

fn default_points() -> i64 {
    21
}
