//! Rules a table and its `ModelInfo` must satisfy (FMI 2.0 spec 2.2; fmpy's validate_fmu checks
//! are a subset of these).

use crate::info::{ModelInfo, NamingConvention, Unit};
use crate::names::{check_name, check_xml_text};
use crate::rules::{
    allowed_initials, is_initial_known, is_initial_unknown, is_output_known, legal_pair,
};
use crate::variable::{BaseType, Causality, Initial, Kind, ScalarVariable, Variability};
use std::collections::{HashMap, HashSet};
use std::fmt;

/// One problem found by validation; each names the variable (or model field) concerned.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum Problem {
    /// A causality/variability pair FMI 2.0 does not allow.
    #[error("variable {name:?}: causality=\"{causality}\" with variability=\"{variability}\" is not allowed (FMI 2.0 spec 2.2.7)")]
    IllegalPair {
        /// The variable's name.
        name: String,
        /// Its causality.
        causality: Causality,
        /// Its variability.
        variability: Variability,
    },
    /// An `initial` the pair does not allow.
    #[error("variable {name:?}: initial=\"{initial}\" is not allowed for causality=\"{causality}\", variability=\"{variability}\" (allowed: {allowed})")]
    IllegalInitial {
        /// The variable's name.
        name: String,
        /// The initial given.
        initial: Initial,
        /// Its causality.
        causality: Causality,
        /// Its variability.
        variability: Variability,
        /// The initials allowed for the pair.
        allowed: String,
    },
    /// A continuous Integer or Boolean.
    #[error("variable {name:?}: a {base} variable cannot be continuous")]
    ContinuousNonReal {
        /// The variable's name.
        name: String,
        /// The base type.
        base: BaseType,
    },
    /// A start value is required.
    #[error("variable {name:?}: a start value is required ({why})")]
    MissingStart {
        /// The variable's name.
        name: String,
        /// Why.
        why: String,
    },
    /// A start value is not allowed.
    #[error("variable {name:?}: must not have a start value ({why})")]
    UnexpectedStart {
        /// The variable's name.
        name: String,
        /// Why.
        why: String,
    },
    /// Two variables with one name.
    #[error("variable name {name:?} is used {count} times")]
    DuplicateName {
        /// The variable's name.
        name: String,
        /// How many.
        count: usize,
    },
    /// Two variables of one base type with one value reference.
    #[error("{base} value reference {vr} is used by both {first:?} and {second:?}")]
    DuplicateValueReference {
        /// The base type.
        base: BaseType,
        /// The value reference.
        vr: u32,
        /// The first variable with it.
        first: String,
        /// The second.
        second: String,
    },
    /// A name the naming convention refuses.
    #[error("variable name {name:?} is illegal: {reason}")]
    IllegalName {
        /// The variable's name.
        name: String,
        /// Why it is refused.
        reason: String,
    },
    /// A unit not in UnitDefinitions.
    #[error("variable {name:?}: unit {unit:?} is not defined in UnitDefinitions")]
    UndefinedUnit {
        /// The variable's name.
        name: String,
        /// The unit named.
        unit: String,
    },
    /// A display unit not defined for the unit.
    #[error(
        "variable {name:?}: displayUnit {display:?} is not a DisplayUnit of its unit {unit:?}"
    )]
    UndefinedDisplayUnit {
        /// The variable's name.
        name: String,
        /// The unit named.
        unit: String,
        /// The display unit named.
        display: String,
    },
    /// A NaN attribute.
    #[error("variable {name:?}: {what} is NaN")]
    NaN {
        /// The variable's name.
        name: String,
        /// Which attribute.
        what: &'static str,
    },
    /// A nominal that is not finite and > 0.
    #[error("variable {name:?}: nominal {value} must be finite and > 0")]
    BadNominal {
        /// The variable's name.
        name: String,
        /// The value given.
        value: f64,
    },
    /// min > max.
    #[error("variable {name:?}: min {min} > max {max}")]
    MinAboveMax {
        /// The variable's name.
        name: String,
        /// min as written.
        min: String,
        /// max as written.
        max: String,
    },
    /// A start outside [min, max].
    #[error("variable {name:?}: start {start} is outside [min, max] = [{min}, {max}]")]
    StartOutOfRange {
        /// The variable's name.
        name: String,
        /// start as written.
        start: String,
        /// min as written.
        min: String,
        /// max as written.
        max: String,
    },
    /// A dependency that names no variable.
    #[error("variable {name:?}: {list} dependency {dep:?} is not a variable of the table")]
    UnknownDependency {
        /// The variable's name.
        name: String,
        /// `Outputs` or `InitialUnknowns`.
        list: &'static str,
        /// The dependency named.
        dep: String,
    },
    /// A dependency that is not a known of the list.
    #[error("variable {name:?}: {list} dependency {dep:?} is not allowed: {why}")]
    IllegalDependency {
        /// The variable's name.
        name: String,
        /// `Outputs` or `InitialUnknowns`.
        list: &'static str,
        /// The dependency named.
        dep: String,
        /// Why.
        why: String,
    },
    /// A dependency listed twice.
    #[error("variable {name:?}: {list} dependency {dep:?} is listed twice")]
    DuplicateDependency {
        /// The variable's name.
        name: String,
        /// `Outputs` or `InitialUnknowns`.
        list: &'static str,
        /// The dependency named.
        dep: String,
    },
    /// Dependencies for a variable that is not in the list.
    #[error(
        "variable {name:?}: {list} dependencies are given but it is not in ModelStructure/{list}"
    )]
    DependenciesWithoutUnknown {
        /// The variable's name.
        name: String,
        /// `Outputs` or `InitialUnknowns`.
        list: &'static str,
    },
    /// More than one independent variable.
    #[error("{count} variables have causality=\"independent\"; at most one is allowed")]
    SeveralIndependent {
        /// How many.
        count: usize,
    },
    /// A ModelInfo field that is refused.
    #[error("model {field} {value:?}: {reason}")]
    BadModelInfo {
        /// The ModelInfo field.
        field: &'static str,
        /// The value given.
        value: String,
        /// Why it is refused.
        reason: String,
    },
}

/// All problems of a table, in table order.
#[derive(Clone, Debug, PartialEq)]
pub struct ValidationErrors(pub Vec<Problem>);

impl fmt::Display for ValidationErrors {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} problem(s) in the model description:", self.0.len())?;
        for p in &self.0 {
            write!(f, "\n  - {p}")?;
        }
        Ok(())
    }
}

impl std::error::Error for ValidationErrors {}

fn done(problems: Vec<Problem>) -> Result<(), ValidationErrors> {
    if problems.is_empty() {
        Ok(())
    } else {
        Err(ValidationErrors(problems))
    }
}

/// Validates the table alone: legal causality/variability/initial triples, start values where
/// required and only where allowed, unique names and value references (per base type),
/// structured names, min <= start <= max, and resolvable, legal dependencies.
pub fn validate_variables(vars: &[ScalarVariable]) -> Result<(), ValidationErrors> {
    let mut p = Vec::new();
    check_variables(vars, NamingConvention::Structured, &mut p);
    done(p)
}

/// Validates the table together with `info` (naming convention, units, model fields).
pub fn validate(info: &ModelInfo, vars: &[ScalarVariable]) -> Result<(), ValidationErrors> {
    let mut p = Vec::new();
    check_info(info, &mut p);
    check_variables(vars, info.naming, &mut p);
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
    done(p)
}

fn bad_info(field: &'static str, value: &str, reason: &str) -> Problem {
    Problem::BadModelInfo {
        field,
        value: value.to_string(),
        reason: reason.to_string(),
    }
}

fn check_info(info: &ModelInfo, p: &mut Vec<Problem>) {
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

fn check_variables(vars: &[ScalarVariable], naming: NamingConvention, p: &mut Vec<Problem>) {
    let mut counts: HashMap<&str, usize> = HashMap::new();
    for v in vars {
        *counts.entry(v.name.as_str()).or_default() += 1;
    }
    let mut reported = HashSet::new();
    for v in vars {
        let n = counts[v.name.as_str()];
        if n > 1 && reported.insert(v.name.as_str()) {
            p.push(Problem::DuplicateName {
                name: v.name.clone(),
                count: n,
            });
        }
    }
    let mut by_vr: HashMap<(BaseType, u32), &str> = HashMap::new();
    for v in vars {
        if let Some(first) = by_vr.insert((v.base_type(), v.value_reference), &v.name) {
            p.push(Problem::DuplicateValueReference {
                base: v.base_type(),
                vr: v.value_reference,
                first: first.to_string(),
                second: v.name.clone(),
            });
        }
    }
    let independent = vars
        .iter()
        .filter(|v| v.causality == Causality::Independent)
        .count();
    if independent > 1 {
        p.push(Problem::SeveralIndependent { count: independent });
    }
    let by_name: HashMap<&str, &ScalarVariable> =
        vars.iter().map(|v| (v.name.as_str(), v)).collect();
    for v in vars {
        if let Err(reason) = check_name(&v.name, naming) {
            p.push(Problem::IllegalName {
                name: v.name.clone(),
                reason,
            });
        }
        if let Some(Err(reason)) = v.description.as_deref().map(check_xml_text) {
            p.push(Problem::IllegalName {
                name: v.name.clone(),
                reason: format!("description: {reason}"),
            });
        }
        check_triple(v, p);
        check_start(v, p);
        check_attributes(v, p);
        check_dependencies(v, &by_name, p);
    }
}

fn check_triple(v: &ScalarVariable, p: &mut Vec<Problem>) {
    let name = v.name.clone();
    if !legal_pair(v.causality, v.variability) {
        p.push(Problem::IllegalPair {
            name,
            causality: v.causality,
            variability: v.variability,
        });
        return;
    }
    if v.variability == Variability::Continuous && v.base_type() != BaseType::Real {
        p.push(Problem::ContinuousNonReal {
            name: name.clone(),
            base: v.base_type(),
        });
    }
    if let Some(initial) = v.initial {
        let allowed = allowed_initials(v.causality, v.variability)
            .map(|(_, a)| a)
            .unwrap_or(&[]);
        if !allowed.contains(&initial) {
            let allowed = if allowed.is_empty() {
                "none: initial must be omitted".to_string()
            } else {
                allowed
                    .iter()
                    .map(|i| i.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            p.push(Problem::IllegalInitial {
                name,
                initial,
                causality: v.causality,
                variability: v.variability,
                allowed,
            });
        }
    }
}

fn check_start(v: &ScalarVariable, p: &mut Vec<Problem>) {
    let has_start = v.start_value().is_some();
    let initial = v.effective_initial();
    let name = v.name.clone();
    if v.causality == Causality::Independent {
        if has_start {
            p.push(Problem::UnexpectedStart {
                name,
                why: "causality=\"independent\"".into(),
            });
        }
    } else if initial == Some(Initial::Calculated) {
        if has_start {
            p.push(Problem::UnexpectedStart {
                name,
                why: "initial=\"calculated\"".into(),
            });
        }
    } else if !has_start {
        let why = match (v.causality, initial) {
            (Causality::Input, _) => "causality=\"input\"".to_string(),
            (_, Some(i)) => format!("initial=\"{i}\""),
            _ => return, // illegal pair, reported already
        };
        p.push(Problem::MissingStart { name, why });
    }
}

fn check_attributes(v: &ScalarVariable, p: &mut Vec<Problem>) {
    let name = || v.name.clone();
    match &v.kind {
        Kind::Real(a) => {
            for (what, x) in [
                ("start", a.start),
                ("min", a.min),
                ("max", a.max),
                ("nominal", a.nominal),
            ] {
                if x.is_some_and(f64::is_nan) {
                    p.push(Problem::NaN { name: name(), what });
                }
            }
            if let Some(n) = a.nominal.filter(|n| !(n.is_finite() && *n > 0.0)) {
                p.push(Problem::BadNominal {
                    name: name(),
                    value: n,
                });
            }
            check_range(v, a.start, a.min, a.max, p);
        }
        Kind::Integer(a) => check_range(v, a.start, a.min, a.max, p),
        Kind::Boolean { .. } => {}
    }
}

fn check_range<T: PartialOrd + fmt::Display + Copy>(
    v: &ScalarVariable,
    start: Option<T>,
    min: Option<T>,
    max: Option<T>,
    p: &mut Vec<Problem>,
) {
    let show = |x: Option<T>| x.map_or("-".to_string(), |x| x.to_string());
    if let (Some(lo), Some(hi)) = (min, max) {
        if lo > hi {
            p.push(Problem::MinAboveMax {
                name: v.name.clone(),
                min: lo.to_string(),
                max: hi.to_string(),
            });
            return;
        }
    }
    if let Some(s) = start {
        if min.is_some_and(|lo| s < lo) || max.is_some_and(|hi| s > hi) {
            p.push(Problem::StartOutOfRange {
                name: v.name.clone(),
                start: s.to_string(),
                min: show(min),
                max: show(max),
            });
        }
    }
}

/// One dependency list of a variable and the rule its entries must follow.
struct DepList<'a> {
    list: &'static str,
    deps: &'a Option<Vec<String>>,
    member: bool,
    known: fn(&ScalarVariable) -> bool,
    rule: &'static str,
}

fn check_dependencies(
    v: &ScalarVariable,
    by_name: &HashMap<&str, &ScalarVariable>,
    p: &mut Vec<Problem>,
) {
    let lists = [
        DepList {
            list: "Outputs",
            deps: &v.output_dependencies,
            member: v.causality == Causality::Output,
            known: is_output_known,
            rule: "outputs may depend only on inputs (and the independent variable)",
        },
        DepList {
            list: "InitialUnknowns",
            deps: &v.initial_dependencies,
            member: is_initial_unknown(v),
            known: is_initial_known,
            rule: "initial unknowns may depend only on inputs and variables with initial=\"exact\"",
        },
    ];
    for DepList {
        list,
        deps,
        member,
        known,
        rule,
    } in lists
    {
        let Some(deps) = deps else { continue };
        if !member {
            p.push(Problem::DependenciesWithoutUnknown {
                name: v.name.clone(),
                list,
            });
            continue;
        }
        let mut seen = HashSet::new();
        for d in deps {
            if !seen.insert(d.as_str()) {
                p.push(Problem::DuplicateDependency {
                    name: v.name.clone(),
                    list,
                    dep: d.clone(),
                });
                continue;
            }
            match by_name.get(d.as_str()) {
                None => p.push(Problem::UnknownDependency {
                    name: v.name.clone(),
                    list,
                    dep: d.clone(),
                }),
                Some(dv) if !known(dv) || dv.name == v.name => p.push(Problem::IllegalDependency {
                    name: v.name.clone(),
                    list,
                    dep: d.clone(),
                    why: format!("it has causality=\"{}\"; {rule}", dv.causality),
                }),
                Some(_) => {}
            }
        }
    }
}
