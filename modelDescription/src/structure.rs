//! `<ModelStructure>` derived from the table (FMI 2.0 spec 2.2.8).

use crate::validate::{validate_variables, ValidationErrors};
use crate::variable::{Causality, Initial, ScalarVariable};
use std::collections::HashMap;

/// One `<Unknown>`: the 1-based `ModelVariables` index and the 1-based indices it depends on
/// (`None`: attribute omitted, i.e. depends on all knowns).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Unknown {
    pub index: usize,
    pub dependencies: Option<Vec<usize>>,
}

#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ModelStructure {
    pub outputs: Vec<Unknown>,
    pub initial_unknowns: Vec<Unknown>,
}

/// Whether a variable belongs in `ModelStructure/InitialUnknowns`: outputs with initial approx or
/// calculated, and every calculatedParameter. (Co-simulation FMUs here expose no state
/// derivatives, so the spec's third group is empty.)
pub fn is_initial_unknown(v: &ScalarVariable) -> bool {
    match v.causality {
        Causality::Output => matches!(
            v.effective_initial(),
            Some(Initial::Approx | Initial::Calculated)
        ),
        Causality::CalculatedParameter => true,
        _ => false,
    }
}

/// Whether `v` may appear in an output's `dependencies` (CS: the knowns at a communication point).
pub(crate) fn is_output_known(v: &ScalarVariable) -> bool {
    matches!(v.causality, Causality::Input | Causality::Independent)
}

/// Whether `v` may appear in an initial unknown's `dependencies`: inputs, the independent
/// variable and variables whose value is fixed by an exact start value.
pub(crate) fn is_initial_known(v: &ScalarVariable) -> bool {
    matches!(v.causality, Causality::Input | Causality::Independent)
        || (!is_initial_unknown(v) && v.effective_initial() == Some(Initial::Exact))
}

impl ModelStructure {
    /// Validates the table, then lists Outputs and InitialUnknowns in ModelVariables order.
    pub fn from_table(vars: &[ScalarVariable]) -> Result<ModelStructure, ValidationErrors> {
        validate_variables(vars)?;
        Ok(Self::build(vars))
    }

    /// For a table that passed validation (names of dependencies resolve).
    pub(crate) fn build(vars: &[ScalarVariable]) -> ModelStructure {
        let index: HashMap<&str, usize> = vars
            .iter()
            .enumerate()
            .map(|(i, v)| (v.name.as_str(), i + 1))
            .collect();
        let resolve = |deps: &Option<Vec<String>>| {
            deps.as_ref().map(|names| {
                let mut ix: Vec<usize> = names
                    .iter()
                    .filter_map(|n| index.get(n.as_str()).copied())
                    .collect();
                ix.sort_unstable();
                ix
            })
        };
        let mut s = ModelStructure::default();
        for (i, v) in vars.iter().enumerate() {
            if v.causality == Causality::Output {
                s.outputs.push(Unknown {
                    index: i + 1,
                    dependencies: resolve(&v.output_dependencies),
                });
            }
            if is_initial_unknown(v) {
                s.initial_unknowns.push(Unknown {
                    index: i + 1,
                    dependencies: resolve(&v.initial_dependencies),
                });
            }
        }
        s
    }
}
