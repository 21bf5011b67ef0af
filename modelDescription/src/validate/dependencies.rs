//! The checks of `ModelStructure`'s dependency lists (Outputs, InitialUnknowns) of one variable.

use super::Problem;
use crate::rules::{is_initial_known, is_initial_unknown, is_output_known};
use crate::variable::{Causality, ScalarVariable};
use std::collections::{HashMap, HashSet};

/// One dependency list of a variable and the rule its entries must follow.
struct DepList<'a> {
    list: &'static str,
    deps: &'a Option<Vec<String>>,
    member: bool,
    known: fn(&ScalarVariable) -> bool,
    rule: &'static str,
}

pub(super) fn check_dependencies(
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
