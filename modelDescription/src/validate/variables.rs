//! The checks of the variable table: unique names and value references, at most one
//! independent variable, and per variable its name, causality/variability/initial triple, start
//! value, attributes and dependencies.

use super::{dependencies, Problem};
use crate::info::NamingConvention;
use crate::names::{check_name, check_xml_text};
use crate::rules::{allowed_initials, legal_pair};
use crate::variable::{BaseType, Causality, Initial, Kind, ScalarVariable, Variability};
use std::collections::{HashMap, HashSet};
use std::fmt;

pub(super) fn check_variables(
    vars: &[ScalarVariable],
    naming: NamingConvention,
    p: &mut Vec<Problem>,
) {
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
        dependencies::check_dependencies(v, &by_name, p);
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
