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
        if let Some(t) = text {
            check_text(field, t, p);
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
        let unique = "category names must be non-empty and unique";
        check_name("LogCategories", &c.name, &mut seen, unique, p);
        if let Some(d) = &c.description {
            check_text("LogCategories", d, p);
        }
    }
}

fn check_unit_definitions(info: &ModelInfo, p: &mut Vec<Problem>) {
    let mut seen = HashSet::new();
    for u in &info.units {
        let unique = "unit names must be non-empty and unique";
        check_name("UnitDefinitions", &u.name, &mut seen, unique, p);
        let mut seen_display = HashSet::new();
        for d in &u.display_units {
            let unique = "display unit names must be non-empty and unique within their unit";
            check_name("UnitDefinitions", &d.name, &mut seen_display, unique, p);
            check_scale("DisplayUnit", &d.name, d.factor, d.offset, p);
        }
        if let Some(b) = &u.base {
            check_scale("BaseUnit", &u.name, b.factor, b.offset, p);
        }
    }
}

/// A name of `field`: non-empty and not in `seen` (else `unique`, the rule), and XML text.
fn check_name<'a>(
    field: &'static str,
    name: &'a str,
    seen: &mut HashSet<&'a str>,
    unique: &str,
    p: &mut Vec<Problem>,
) {
    if name.is_empty() || !seen.insert(name) {
        p.push(bad_info(field, name, unique));
    }
    check_text(field, name, p);
}

fn check_text(field: &'static str, text: &str, p: &mut Vec<Problem>) {
    if let Err(reason) = check_xml_text(text) {
        p.push(bad_info(field, text, &reason));
    }
}

/// value_SI = factor * value + offset of a `<BaseUnit>` or `<DisplayUnit>` (`element`).
fn check_scale(element: &str, name: &str, factor: f64, offset: f64, p: &mut Vec<Problem>) {
    if !(factor.is_finite() && factor != 0.0 && offset.is_finite()) {
        let reason = format!("{element} factor must be finite and non-zero, offset finite");
        p.push(bad_info("UnitDefinitions", name, &reason));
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
