//! Rules a table and its `ModelInfo` must satisfy (FMI 2.0 spec 2.2; fmpy's validate_fmu checks
//! are a subset of these).

mod dependencies;
mod info;
mod variables;

use crate::info::{ModelInfo, NamingConvention};
use crate::variable::{BaseType, Causality, Initial, ScalarVariable, Variability};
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
    variables::check_variables(vars, NamingConvention::Structured, &mut p);
    done(p)
}

/// Validates the table together with `info` (naming convention, units, model fields).
pub fn validate(info: &ModelInfo, vars: &[ScalarVariable]) -> Result<(), ValidationErrors> {
    let mut p = Vec::new();
    info::check_info(info, &mut p);
    variables::check_variables(vars, info.naming, &mut p);
    info::check_units_used(info, vars, &mut p);
    done(p)
}
