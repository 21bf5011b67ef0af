//! The checks of `ModelInfo`: its fields, log categories and unit definitions, and the units the
//! variables name.

use super::Problem;
use crate::info::{ModelInfo, Unit};
use crate::names::check_xml_text;
use crate::variable::{Kind, ScalarVariable};
use std::collections::{HashMap, HashSet};

fn bad_info(field: &'static str, value: &str, reason: &str) -> Problem {
    Problem::BadModelInfo {
        field,
        value: value.to_string(),
        reason: reason.to_string(),
    }
}

/// The model's own fields: names, texts, the default experiment, then the log categories and
/// the unit definitions.
pub(super) fn check_info(info: &ModelInfo, p: &mut Vec<Problem>) {
    if info.model_name.is_empty() {
        p.push(bad_info("modelName", "", "must not be empty"));
    }
    let id = &info.model_identifier;
    let c_ident = id
        .chars()
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && id.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
    if !c_ident {
        p.push(bad_info(
            "modelIdentifier",
            id,
            "must be a C identifier (it names the binary and its symbols)",
        ));
    }
    let texts = [
        ("modelName", Some(&info.model_name)),
        ("guid", Some(&info.guid)),
        ("description", info.description.as_ref()),
        ("author", info.author.as_ref()),
        ("version", info.version.as_ref()),
        ("generationTool", info.generation_tool.as_ref()),
    ];
    for (field, text) in texts {
        if let Some(Err(reason)) = text.map(|t| check_xml_text(t)) {
            p.push(bad_info(field, text.unwrap(), &reason));
        }
    }
    check_default_experiment(info, p);
    check_log_categories(info, p);
    check_unit_definitions(info, p);
}

fn check_default_experiment(info: &ModelInfo, p: &mut Vec<Problem>) {
    let de = &info.default_experiment;
    for (field, value) in [("startTime", de.start_time), ("stopTime", de.stop_time)] {
        if let Some(x) = value.filter(|x| !x.is_finite()) {
            p.push(bad_info(field, &x.to_string(), "must be finite"));
        }
    }
    for (field, value) in [("tolerance", de.tolerance), ("stepSize", de.step_size)] {
        if let Some(x) = value.filter(|x| !(x.is_finite() && *x > 0.0)) {
            p.push(bad_info(field, &x.to_string(), "must be finite and > 0"));
        }
    }
    if let (Some(a), Some(b)) = (de.start_time, de.stop_time) {
        if a > b {
            p.push(bad_info(
                "stopTime",
                &b.to_string(),
                &format!("is before startTime {a}"),
            ));
        }
    }
}

fn check_log_categories(info: &ModelInfo, p: &mut Vec<Problem>) {
    let mut seen = HashSet::new();
    for c in &info.log_categories {
        if c.name.is_empty() || !seen.insert(c.name.as_str()) {
            p.push(bad_info(
                "LogCategories",
                &c.name,
                "category names must be non-empty and unique",
            ));
        }
        for t in std::iter::once(&c.name).chain(c.description.as_ref()) {
            if let Err(reason) = check_xml_text(t) {
                p.push(bad_info("LogCategories", t, &reason));
            }
        }
    }
}

fn check_unit_definitions(info: &ModelInfo, p: &mut Vec<Problem>) {
    let mut seen = HashSet::new();
    for u in &info.units {
        if u.name.is_empty() || !seen.insert(u.name.as_str()) {
            p.push(bad_info(
                "UnitDefinitions",
                &u.name,
                "unit names must be non-empty and unique",
            ));
        }
        if let Err(reason) = check_xml_text(&u.name) {
            p.push(bad_info("UnitDefinitions", &u.name, &reason));
        }
        let mut seen_display = HashSet::new();
        for d in &u.display_units {
            if d.name.is_empty() || !seen_display.insert(d.name.as_str()) {
                p.push(bad_info(
                    "UnitDefinitions",
                    &d.name,
                    "display unit names must be non-empty and unique within their unit",
                ));
            }
            if let Err(reason) = check_xml_text(&d.name) {
                p.push(bad_info("UnitDefinitions", &d.name, &reason));
            }
            if !(d.factor.is_finite() && d.factor != 0.0 && d.offset.is_finite()) {
                p.push(bad_info(
                    "UnitDefinitions",
                    &d.name,
                    "DisplayUnit factor must be finite and non-zero, offset finite",
                ));
            }
        }
        if let Some(b) = &u.base {
            if !(b.factor.is_finite() && b.factor != 0.0 && b.offset.is_finite()) {
                p.push(bad_info(
                    "UnitDefinitions",
                    &u.name,
                    "BaseUnit factor must be finite and non-zero, offset finite",
                ));
            }
        }
    }
}

/// Every unit and display unit a variable names is defined.
pub(super) fn check_units_used(info: &ModelInfo, vars: &[ScalarVariable], p: &mut Vec<Problem>) {
    let units: HashMap<&str, &Unit> = info.units.iter().map(|u| (u.name.as_str(), u)).collect();
    for v in vars {
        if let Kind::Real(a) = &v.kind {
            let unit = a.unit.as_deref().unwrap_or("");
            if a.unit.is_some() && !units.contains_key(unit) {
                p.push(Problem::UndefinedUnit {
                    name: v.name.clone(),
                    unit: unit.to_string(),
                });
            }
            if let Some(d) = &a.display_unit {
                let known = units
                    .get(unit)
                    .is_some_and(|u| u.display_units.iter().any(|x| &x.name == d));
                if !known {
                    p.push(Problem::UndefinedDisplayUnit {
                        name: v.name.clone(),
                        unit: unit.to_string(),
                        display: d.clone(),
                    });
                }
            }
        }
    }
}
